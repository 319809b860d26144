//! The candidate points of Lemma 3.2 / Theorem 3.2 (and their parallelogram form, Lemma 3.3)
//! and the exact extent of P ∩ C along given directions.
//!
//! For a parallelogram P = { c + T a : |a|_inf <= 1 } (a box when T is diagonal) and a ring C,
//! the maximum of `n . x` over the compact set P ∩ C is attained at one of
//! - E1: the vertices of P that are in C;
//! - E2: the intersections of the edges of P with the two boundary levels of C;
//! - E3: the landmarks l_i, l_j inside P (the corners of the ring);
//! - E4: the points of the boundary circles inside P where the tangent is orthogonal to `n`
//!   (horizontal or vertical tangents for a box).
//!
//! Each candidate is kept only if it passes the membership test of C (allowing for its own
//! rounding error), so the extent is exact up to the outward padding, which covers the rounding
//! of every candidate (a-priori bounds, see [`crate::rounding`]).

use nalgebra::{Matrix2, Vector2};

use super::ring::Ring;
use crate::rounding::gamma;
use crate::{Error, Result};

/// At most three directions are tracked (two strip directions, or one reshaping direction).
const MAX_DIRS: usize = 3;

/// The running extents of the candidate points of P ∩ C along the requested directions, with
/// one common error radius (x-space, infinity norm). No point is stored (no allocation).
pub(crate) struct Candidates {
    dirs: [Vector2<f64>; MAX_DIRS],
    nd: usize,
    lo: [f64; MAX_DIRS],
    hi: [f64; MAX_DIRS],
    mag: [f64; MAX_DIRS],
    count: usize,
    /// Error radius of the candidates (each computed point is within it of an exact candidate).
    pub err: f64,
}

impl Candidates {
    fn new(dirs: &[Vector2<f64>], err: f64) -> Self {
        let mut d = [Vector2::zeros(); MAX_DIRS];
        let nd = dirs.len().min(MAX_DIRS);
        d[..nd].copy_from_slice(&dirs[..nd]);
        Candidates {
            dirs: d,
            nd,
            lo: [f64::INFINITY; MAX_DIRS],
            hi: [f64::NEG_INFINITY; MAX_DIRS],
            mag: [0.0; MAX_DIRS],
            count: 0,
            err,
        }
    }

    fn push(&mut self, p: Vector2<f64>) {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return;
        }
        self.count += 1;
        for k in 0..self.nd {
            let n = self.dirs[k];
            let v = n.x * p.x + n.y * p.y;
            self.lo[k] = self.lo[k].min(v);
            self.hi[k] = self.hi[k].max(v);
            self.mag[k] = self.mag[k].max((n.x * p.x).abs() + (n.y * p.y).abs());
        }
    }

    /// Exact range `[min, max]` of `n_k . x` over P ∩ C (padded outward), for the k-th
    /// direction given to [`candidates`]. `Error::Empty` when no candidate survived (P ∩ C is
    /// empty).
    pub fn range(&self, k: usize) -> Result<(f64, f64)> {
        if self.count == 0 {
            return Err(Error::empty());
        }
        let n = self.dirs[k];
        let (lo, hi) = (self.lo[k], self.hi[k]);
        let pad = (n.x.abs() + n.y.abs()) * self.err + gamma(4) * self.mag[k];
        if !(pad.is_finite() && lo.is_finite() && hi.is_finite()) {
            return Err(Error::Overflow {
                what: "ring update extent",
            });
        }
        Ok((lo - pad, hi + pad))
    }
}

/// Sign-aware stable roots of `A s^2 + B s + C = 0` in [-1 - slack, 1 + slack], each with an
/// a-priori error bound. `mags` = (|A|, sum of |terms| of B, sum of |terms| of C) bound the
/// coefficients' rounding: a root moves by at most |dF| / |F'(s)| = |dF| / sqrt(disc) or, near a
/// double root, by 2 sqrt(|dF| / |A|) + sqrt(disc_err) / |A|.
fn quadratic_roots(
    a: f64,
    b: f64,
    c: f64,
    mags: (f64, f64, f64),
    out: &mut [(f64, f64); 2],
) -> usize {
    let g = gamma(16);
    let disc = b * b - 4.0 * a * c;
    let disc_err = g * (b * b + 4.0 * (a * c).abs() + mags.1 * mags.1 + 4.0 * mags.0 * mags.2);
    if disc < -disc_err {
        return 0;
    }
    let sq = disc.max(0.0).sqrt();
    let q = -0.5 * (b + if b >= 0.0 { sq } else { -sq });
    // |dF| at |s| <= 1 (the only roots kept).
    let df = g * (mags.0 + mags.1 + mags.2);
    let aa = a.abs();
    let e = if disc >= 4.0 * (disc_err + aa * df) && sq > 0.0 {
        2.0 * df / sq + g
    } else if aa > 0.0 {
        2.0 * (df / aa).sqrt() + disc_err.sqrt() / aa + g
    } else {
        f64::INFINITY
    };
    let lim = 1.0 + 1e-9 + e;
    let mut k = 0;
    let mut push = |s: f64| {
        if s.is_finite() && s.abs() <= lim {
            out[k] = (s, e);
            k += 1;
        }
    };
    if q != 0.0 {
        push(c / q);
        if a != 0.0 {
            push(q / a);
        }
    } else if a != 0.0 {
        // b = 0 and disc = 0 (up to its error): a double root at 0.
        push(0.0);
    }
    k
}

/// `F_a(x0 + s g) = A s^2 + B s + C` on an edge (SPEC 3, the level quadratic of `ring.rs`):
/// the parts that do not depend on the level, computed once per edge for both levels.
struct EdgeQuadratic {
    /// |g|^2, 2 (x0 - m) . g, d x g, |x0 - m|^2 - h^2, d x (x0 - m).
    gg: f64,
    qg2: f64,
    dxg: f64,
    qqh: f64,
    dxq: f64,
    /// |g|_1 and the magnitudes of the coefficients' terms (for [`quadratic_roots`]).
    gm: f64,
    mags: (f64, f64, f64),
}

impl EdgeQuadratic {
    fn new(x0: &Vector2<f64>, g: &Vector2<f64>, ring: &Ring) -> Self {
        let q0 = x0 - ring.m;
        let gm = g.x.abs() + g.y.abs();
        let qm = q0.x.abs() + q0.y.abs();
        let dm = ring.d.x.abs() + ring.d.y.abs();
        let gg = g.norm_squared();
        EdgeQuadratic {
            gg,
            qg2: 2.0 * q0.dot(g),
            dxg: ring.d.x * g.y - ring.d.y * g.x,
            qqh: q0.norm_squared() - ring.h2,
            dxq: ring.d.x * q0.y - ring.d.y * q0.x,
            gm,
            mags: (gg, 2.0 * qm * gm + dm * gm, qm * qm + ring.h2 + dm * qm),
        }
    }

    /// (A, B, C) for the level `lv` (the same floating-point values as the direct formulas:
    /// the factor 2 is exact).
    fn coefficients(&self, lv: &super::ring::Level) -> (f64, f64, f64) {
        (
            lv.sin * self.gg,
            lv.sin * self.qg2 - lv.cos * self.dxg,
            lv.sin * self.qqh - lv.cos * self.dxq,
        )
    }
}

/// The parallelogram P = { c + T a : |a|_inf <= 1 } (a box: T diagonal).
pub(crate) struct Quad {
    pub c: Vector2<f64>,
    pub t: Matrix2<f64>,
}

impl Quad {
    /// Whether `x` is in P up to `tol` in each generator coordinate (T^-1 given as `inv`),
    /// or, for a degenerate P, `x` is accepted (the caller filters by C; extra points are
    /// members of a tiny superset and only loosen by the rounding).
    fn contains(&self, inv: &Option<Matrix2<f64>>, x: &Vector2<f64>, tol: f64) -> bool {
        match inv {
            Some(p) => {
                let a = p * (x - self.c);
                a.x.abs() <= 1.0 + tol && a.y.abs() <= 1.0 + tol
            }
            None => {
                // Degenerate: test against the bounding box of P.
                let d = x - self.c;
                let hx = self.t[(0, 0)].abs() + self.t[(0, 1)].abs();
                let hy = self.t[(1, 0)].abs() + self.t[(1, 1)].abs();
                d.x.abs() <= hx * (1.0 + tol) + tol * (self.c.x.abs() + x.x.abs())
                    && d.y.abs() <= hy * (1.0 + tol) + tol * (self.c.y.abs() + x.y.abs())
            }
        }
    }
}

/// The candidate points of P ∩ C and their extents along `dirs` (at most 3; Lemma 3.2 / 3.3).
/// `inv` is T^-1 (None for a degenerate P). Cost: 4 vertices, 4 edges x 2 levels (one square
/// root each), 2 landmarks, 2 levels x 2 signs per direction; no allocation.
pub(crate) fn candidates(
    quad: &Quad,
    inv: &Option<Matrix2<f64>>,
    ring: &Ring,
    dirs: &[Vector2<f64>],
) -> Candidates {
    candidates_on(quad, &QuadEdges::new(quad, ring), inv, ring, dirs)
}

/// The vertices and edges of P with their ring data (the level-independent parts of each
/// edge's quadratic, the circle rejection per level), computed once for [`candidates_on`]
/// and [`level_edge_points`] on the same P and ring.
pub(crate) struct QuadEdges {
    verts: [Vector2<f64>; 4],
    edges: [(Vector2<f64>, Vector2<f64>); 4],
    quads: [EdgeQuadratic; 4],
    /// Per level: `None` when its circle misses P, else the edges that miss it.
    misses: [Option<[bool; 4]>; 2],
    scale: f64,
}

impl QuadEdges {
    #[inline(always)]
    pub(crate) fn new(quad: &Quad, ring: &Ring) -> Self {
        let c = quad.c;
        let t0 = quad.t.column(0).into_owned();
        let t1 = quad.t.column(1).into_owned();
        let verts = [c - t0 - t1, c + t0 - t1, c + t0 + t1, c - t0 + t1];
        // Edges x(s) = x0 + s g, s in [-1, 1].
        let edges = [
            (c - t1, t0), // a1 = -1, a0 = s
            (c + t1, t0), // a1 = +1
            (c - t0, t1), // a0 = -1, a1 = s
            (c + t0, t1), // a0 = +1
        ];
        let scale = quad_scale(quad, ring);
        let mut misses = [None; 2];
        for (m, lv) in misses.iter_mut().zip(&ring.levels[..ring.nlevels]) {
            *m = circle_misses(lv, quad, &verts, &edges, scale);
        }
        QuadEdges {
            verts,
            edges,
            quads: edges.map(|(x0, g)| EdgeQuadratic::new(&x0, &g, ring)),
            misses,
            scale,
        }
    }
}

/// [`candidates`] with the edge data `qe` of `quad` (from [`QuadEdges::new`] on the same ring).
pub(crate) fn candidates_on(
    quad: &Quad,
    qe: &QuadEdges,
    inv: &Option<Matrix2<f64>>,
    ring: &Ring,
    dirs: &[Vector2<f64>],
) -> Candidates {
    let t0 = quad.t.column(0).into_owned();
    let t1 = quad.t.column(1).into_owned();
    let scale = qe.scale;
    let mut out = Candidates::new(dirs, gamma(8) * scale);
    // Unit directions for the tangent points (E4).
    let mut unit = [Vector2::zeros(); MAX_DIRS];
    for (u, n) in unit.iter_mut().zip(dirs.iter()) {
        let nn = n.norm();
        *u = if nn > 0.0 && nn.is_finite() {
            n / nn
        } else {
            Vector2::zeros()
        };
    }
    let in_tol = 1e-9;
    // E1: vertices.
    let verts = &qe.verts;
    let vert_err = gamma(4) * scale;
    for v in verts {
        if ring.contains_with(v, vert_err) {
            out.push(*v);
        }
    }
    if ring.is_full() {
        return out;
    }
    // E3: landmarks in P.
    for l in [ring.li, ring.lj] {
        if quad.contains(inv, &l, in_tol) {
            out.push(l);
        }
    }
    // E2: the edges of P against the zero set of each level.
    let mut max_err = out.err;
    for (lv, misses) in ring.levels[..ring.nlevels].iter().zip(&qe.misses) {
        let Some(misses) = misses else {
            continue; // the circle does not meet P: no E2, no E4
        };
        for (k, (x0, g)) in qe.edges.iter().enumerate() {
            if misses[k] || (g.x == 0.0 && g.y == 0.0) {
                continue; // misses the circle, or a degenerate edge (a vertex: E1)
            }
            let eq = &qe.quads[k];
            let (a, b, cc) = eq.coefficients(lv);
            let gm = eq.gm;
            let mut roots = [(0.0, 0.0); 2];
            let k = quadratic_roots(a, b, cc, eq.mags, &mut roots);
            for &(s, es) in &roots[..k] {
                if es.is_nan() || es > 1.0 {
                    // The edge is (nearly) on the zero set: the root is ill-determined, so the
                    // whole edge is taken as a candidate (its endpoints; sound, loosens only
                    // by that edge).
                    out.push(x0 - g);
                    out.push(x0 + g);
                    continue;
                }
                let s = s.clamp(-1.0, 1.0);
                let p = x0 + g * s;
                let e = es * gm + gamma(4) * (x0.x.abs().max(x0.y.abs()) + gm);
                if ring.contains_with(&p, e + out.err) {
                    out.push(p);
                    max_err = max_err.max(e + out.err);
                }
            }
        }
        // E4: points of the circle with normal along each (unit) direction.
        if lv.sin != 0.0 {
            // Beyond this radius the arc inside P is straighter than its rounding error:
            // pad by the sagitta bound instead (diam^2 / (8 r)).
            let diam = 2.0 * (t0.x.abs() + t1.x.abs() + t0.y.abs() + t1.y.abs());
            let sagitta = diam * diam / (8.0 * lv.radius);
            if lv.extreme_err > sagitta {
                max_err = max_err.max(sagitta + out.err);
                continue;
            }
            let e4 = lv.extreme_err + out.err;
            for n in &unit[..dirs.len().min(MAX_DIRS)] {
                for sign in [-1.0, 1.0] {
                    let p = lv.center + n * (sign * lv.radius);
                    if quad.contains(inv, &p, in_tol) && ring.contains_with(&p, e4) {
                        out.push(p);
                        max_err = max_err.max(e4);
                    }
                }
            }
        }
    }
    out.err = max_err;
    out
}

/// Quick rejection for the level `lv` against P (vertices `verts`, `edges` as in
/// [`candidates`]; edge k joins the vertices `ends[k]`): `None` when the circle certainly
/// misses P (P inside the open disc, or the circle's bounding box misses P's), else per edge
/// whether the segment certainly misses the circle (both ends inside the disc, or its point
/// nearest to the centre outside). A line level rejects nothing. The margin (1e-9 relative)
/// is far above the rounding, so a rejected edge has no root in [-1, 1] either.
#[inline(always)]
fn circle_misses(
    lv: &super::ring::Level,
    quad: &Quad,
    verts: &[Vector2<f64>; 4],
    edges: &[(Vector2<f64>, Vector2<f64>); 4],
    scale: f64,
) -> Option<[bool; 4]> {
    if !lv.radius.is_finite() {
        return Some([false; 4]);
    }
    let (c, t0, t1) = (quad.c, quad.t.column(0), quad.t.column(1));
    let margin = 1e-9 * (lv.radius + scale + lv.center.x.abs().max(lv.center.y.abs()));
    let (r_in, r_out) = ((lv.radius - margin).max(0.0), lv.radius + margin);
    let vd = verts.map(|v| (v - lv.center).norm_squared());
    if vd.iter().all(|d| *d < r_in * r_in) {
        return None;
    }
    let hx = t0.x.abs() + t1.x.abs();
    let hy = t0.y.abs() + t1.y.abs();
    if (lv.center.x - c.x).abs() > r_out + hx || (lv.center.y - c.y).abs() > r_out + hy {
        return None;
    }
    let ends = [(0, 1), (3, 2), (0, 3), (1, 2)];
    let mut out = [false; 4];
    for (k, (x0, g)) in edges.iter().enumerate() {
        let (v0, v1) = ends[k];
        if vd[v0] < r_in * r_in && vd[v1] < r_in * r_in {
            out[k] = true;
            continue;
        }
        let gg = g.norm_squared();
        if gg > 0.0 {
            let t = ((lv.center - x0).dot(g) / gg).clamp(-1.0, 1.0);
            out[k] = (x0 + g * t - lv.center).norm_squared() > r_out * r_out;
        }
    }
    Some(out)
}

/// The scale of [`candidates`]' error terms: |c| + the half-extent of P + |m| + |d|.
fn quad_scale(quad: &Quad, ring: &Ring) -> f64 {
    let (c, t0, t1) = (quad.c, quad.t.column(0), quad.t.column(1));
    c.x.abs().max(c.y.abs())
        + (t0.x.abs() + t1.x.abs()).max(t0.y.abs() + t1.y.abs())
        + ring.m.x.abs().max(ring.m.y.abs())
        + ring.d.x.abs().max(ring.d.y.abs())
}

/// The points where the edges of P cross the level `level` of the ring itself (not its
/// antipodal level a + pi): the intersections used by the reshaping step of (3.24).
/// Returns how many were written into `out` (at most 8).
pub(crate) fn level_edge_points(
    qe: &QuadEdges,
    ring: &Ring,
    level: usize,
    out: &mut [Vector2<f64>; 8],
) -> usize {
    let lv = ring.levels[level];
    // Edges that certainly miss the level's circle have no crossing (the rejection of E2).
    let Some(misses) = qe.misses[level] else {
        return 0;
    };
    let mut k = 0;
    for (e, (x0, g)) in qe.edges.iter().enumerate() {
        if misses[e] || (g.x == 0.0 && g.y == 0.0) {
            continue;
        }
        let eq = &qe.quads[e];
        let (a, b, cc) = eq.coefficients(&lv);
        let mut roots = [(0.0, 0.0); 2];
        let n = quadratic_roots(a, b, cc, eq.mags, &mut roots);
        for &(s, _) in &roots[..n] {
            if s.abs() > 1.0 {
                continue;
            }
            let p = x0 + g * s;
            let qi = ring.li - p;
            let qj = ring.lj - p;
            let dot = qi.dot(&qj);
            let cross = qi.x * qj.y - qi.y * qj.x;
            if cross * lv.sin + dot * lv.cos > 0.0 && k < out.len() {
                out[k] = p;
                k += 1;
            }
        }
    }
    k
}
