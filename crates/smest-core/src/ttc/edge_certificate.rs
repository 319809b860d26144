//! The certified edge bound (SPEC 7.2 "From images"): per searched normal, an interval
//! along the normal that provably contains the crossing of the true contour, and a bound on the
//! tangential slip of the parameter, both computed from the image, the current set and the stated
//! scene bounds ([`SceneBounds`]) — no fixed edge bound. Decision: the search
//! certifies its own result; an edge whose certificate fails is dropped.
//!
//! What is assumed (the scene, [`SceneBounds`]):
//! - the object's outline is a simple closed curve and the true contour is the B-spline of the
//!   shape space at the true Q, oriented as the template (det L > 0: the object is not seen from
//!   behind), up to `contour_tolerance` px: the imaged region is the interior of a curve P with
//!   |P(xi) - c(xi)| <= tol at every parameter xi;
//! - every pixel value is v = b + c (o - b) + e, with c in [0, 1] the object's coverage of the
//!   pixel square (c = 0 when the square holds no point of the imaged region, c = 1 when it holds
//!   no point outside), b in `background`, o in `object` and |e| <= `noise`;
//! - the true state is in the set handed to [`certify_edge`] (the tracker's predicted set).
//!
//! Then, per pixel: v outside [b_lo - nu, b_hi + nu] proves c > 0 ("object-touching": the
//! square holds an object point), v outside [o_lo - nu, o_hi + nu] proves c < 1 ("background-
//! touching"). No contrast, texture gradient or minimum step is needed for soundness (contrast
//! only makes the certificate informative).
//!
//! The geometry (local frame at the predicted point p: s along the tangent t = rot90(n), r along
//! the normal n). With U = [u - delta, u + delta] and bounds over U and the set (linear functionals
//! of Q: exact ranges over the set; B-spline derivatives are convex combinations of the control
//! differences, so |d . c'| <= max_i |d . dV_i| and |d . c''| <= max_i |d . d2V_i|):
//!   t . c'(xi) >= G > 0 and |n . c'(xi)| <= N on U, so the U-piece of the contour is a graph
//!   r = f(s) with |f'| <= sigma = N / G, and s(u +- delta) reaches beyond +-2 s_use;
//!   no other piece of the contour enters the rectangle R = [-s_use, s_use] x [-r_use, r_use]
//!   (bisection of the rest of the parameter range with Lipschitz bounds), and |f| < r_use.
//! So in R the contour is exactly the graph, R minus the graph has two connected parts, and the
//! interior is the part on the side rot90(t) . sign(area) (Green: the interior lies to the left
//! of a positively oriented curve). An object point x in R then lies on the interior side of the
//! graph: f(0) >= r(x) - |f(s(x)) - f(0)| (interior below), and a background point the other way.
//! The crossing f(0) of the normal line is bounded by the best such pixels (squares dilated by
//! the contour tolerance), intersected with the prior range from the set. The tracker's
//! measurement is at the same parameter u: n . (c(u) - p) = f(s(u)) with |s(u)| <= T (the
//! tangential range of c(u) over the set), so it lies in the interval widened by the slip
//! |f(s(u)) - f(0)| <= min(sigma T, |f'(s(u))| T + f2 T^2 / 2) (Taylor about s(u); |f'(s(u))| <=
//! max |n . c'(u)| / min t . c'(u), f2 >= |f''| = |r'' s' - r' s''| / s'^3 over the shorter piece
//! of U the slip spans; the pixel terms likewise). Cost per edge: O(m) range evaluations of
//! linear functionals over the set, the exclusion bisection (at most 4096 evaluations), and the
//! pixels of a 3 px wide strip along the normal.
//! Every computed bound carries an a-priori rounding pad (all quantities are sums of at most a
//! few hundred products of pixel-sized numbers).

use super::gray_image::GrayImage;
use super::shape_space::{ShapeSpace, SHAPE_DIM};
use super::StateLayout;
use crate::check::finite_scalar;
use crate::{Error, Result, StateSet};

/// Half-length (px) of the certificate's rectangle along the tangent.
pub const TANGENT_HALF_LENGTH: f64 = 1.5;
/// Margin (px) of the rectangle beyond the range of the crossing along the normal.
const NORMAL_MARGIN: f64 = 2.0;
/// Relative rounding pad of computed ranges (covers sums of a few hundred products).
const PAD: f64 = 1e-12;
/// Absolute pad (px and intensity units) on the final interval and the pixel classes.
const ABS_PAD: f64 = 1e-9;
/// Largest number of interval evaluations of the exclusion test per edge.
const EXCLUSION_BUDGET: usize = 4096;

/// Stated bounds of the scene for the certified edge bound (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneBounds {
    /// Range [lo, hi] of the background intensity.
    pub background: (f64, f64),
    /// Range [lo, hi] of the object intensity.
    pub object: (f64, f64),
    /// Bound on the pixel noise (|e| <= noise).
    pub noise: f64,
    /// Distance (px) between the imaged outline and the B-spline contour at the same parameter.
    pub contour_tolerance: f64,
}

impl SceneBounds {
    /// Finite, ordered ranges and non-negative bounds.
    pub fn validate(&self) -> Result<()> {
        for (lo, hi) in [self.background, self.object] {
            finite_scalar(lo, "scene intensity range")?;
            finite_scalar(hi, "scene intensity range")?;
            if lo > hi {
                return Err(Error::Invalid(format!(
                    "scene intensity range must satisfy lo <= hi, got ({lo}, {hi})"
                )));
            }
        }
        for (v, what) in [
            (self.noise, "noise"),
            (self.contour_tolerance, "contour_tolerance"),
        ] {
            finite_scalar(v, what)?;
            crate::check::nonnegative(v, what)?;
        }
        Ok(())
    }

    /// (object-touching, background-touching) for a pixel value (module doc).
    fn classify(&self, v: f64) -> (bool, bool) {
        let e = self.noise + ABS_PAD;
        let outside = |(lo, hi): (f64, f64)| v > hi + e || v < lo - e;
        (outside(self.background), outside(self.object))
    }
}

/// A certified edge: offsets along the normal n from the predicted point p.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeCertificate {
    /// [lo, hi] containing the crossing of the true contour with the line p + r n.
    pub interval: (f64, f64),
    /// Bound on |n . (c(u) - crossing)|: the true curve point at the same parameter u is within
    /// the interval widened by `slip` along n.
    pub slip: f64,
}

/// Ranges of affine functionals a + row . Q of the true shape over a set of states.
pub(crate) struct SetRanges<'a> {
    set: &'a StateSet,
    layout: StateLayout,
    q: [f64; SHAPE_DIM],
}

impl<'a> SetRanges<'a> {
    pub(crate) fn new(set: &'a StateSet, layout: StateLayout) -> Result<Self> {
        let (q, _) = layout.expand(set.center().as_slice())?;
        Ok(SetRanges { set, layout, q })
    }

    /// [lo, hi] of a + row . Q over the set (exact up to the rounding pad).
    pub(crate) fn range(&self, row: &[f64; SHAPE_DIM], a: f64) -> (f64, f64) {
        let (p, o) = (self.layout.shape_dim(), self.layout.offset());
        let mut state_row = vec![0.0; 2 * p];
        state_row[..p].copy_from_slice(&row[o..]);
        let hw = functional_half_width(self.set, &state_row);
        let mut mag = a.abs() + hw;
        let mut v = a;
        for i in 0..SHAPE_DIM {
            v += row[i] * self.q[i];
            mag += (row[i] * self.q[i]).abs();
        }
        let pad = PAD * mag + f64::MIN_POSITIVE;
        (v - hw - pad, v + hw + pad)
    }

    /// max |row . Q| over the set.
    fn abs_max(&self, row: &[f64; SHAPE_DIM]) -> f64 {
        let (lo, hi) = self.range(row, 0.0);
        lo.abs().max(hi.abs())
    }
}

/// d . (x-row, y-row) of a control-point combination.
fn along(d: (f64, f64), rows: &([f64; SHAPE_DIM], [f64; SHAPE_DIM])) -> [f64; SHAPE_DIM] {
    let mut r = [0.0; SHAPE_DIM];
    for i in 0..SHAPE_DIM {
        r[i] = d.0 * rows.0[i] + d.1 * rows.1[i];
    }
    r
}

/// Rows of the k-th cyclic differences of the control points (k = 1, 2).
fn difference_rows(space: &ShapeSpace, k: usize) -> Vec<([f64; SHAPE_DIM], [f64; SHAPE_DIM])> {
    let (w, m) = (space.w(), space.count());
    let row = |i: usize, y: usize| -> [f64; SHAPE_DIM] {
        let mut r = [0.0; SHAPE_DIM];
        for (j, v) in r.iter_mut().enumerate() {
            *v = w[(y * m + i % m, j)];
        }
        r
    };
    let diff = |a: [f64; SHAPE_DIM], b: [f64; SHAPE_DIM], c: Option<[f64; SHAPE_DIM]>| {
        let mut r = [0.0; SHAPE_DIM];
        for j in 0..SHAPE_DIM {
            r[j] = match c {
                None => a[j] - b[j],
                Some(c) => a[j] - 2.0 * b[j] + c[j],
            };
        }
        r
    };
    (0..m)
        .map(|i| {
            let d = |y| match k {
                1 => diff(row(i + 1, y), row(i, y), None),
                _ => diff(row(i + 2, y), row(i + 1, y), Some(row(i, y))),
            };
            (d(0), d(1))
        })
        .collect()
}

/// Bounds over U and the set: t . c' in [g, g_max], |n . c'| <= n_max, |t . c''| <= k2t,
/// |n . c''| <= k2n.
struct Speeds {
    g: f64,
    g_max: f64,
    n_max: f64,
    k2t: f64,
    k2n: f64,
}

impl Speeds {
    /// |f'| <= n_max / g for the graph r = f(s) of the piece.
    fn sigma(&self) -> f64 {
        self.n_max / self.g * (1.0 + 1e-12)
    }
    /// |f''| <= (|n.c''| |t.c'| + |n.c'| |t.c''|) / (t.c')^3 (f'' = (r'' s' - r' s'') / s'^3).
    fn f2(&self) -> f64 {
        let g = self.g;
        (self.k2n * self.g_max + self.n_max * self.k2t) / (g * g * g) * (1.0 + 1e-12)
    }
}

/// Per-frame data of the certificate: the control differences (the derivative bounds).
pub(crate) struct Certifier<'a> {
    space: &'a ShapeSpace,
    ranges: SetRanges<'a>,
    scene: SceneBounds,
    first: Vec<([f64; SHAPE_DIM], [f64; SHAPE_DIM])>,
    second: Vec<([f64; SHAPE_DIM], [f64; SHAPE_DIM])>,
    /// +1: the interior lies on the +n side; -1: on the -n side.
    interior: f64,
}

impl<'a> Certifier<'a> {
    /// Errors: invalid scene bounds, a spline of degree < 2 (no second derivative), a layout
    /// that does not match the set.
    pub(crate) fn new(
        space: &'a ShapeSpace,
        layout: StateLayout,
        set: &'a StateSet,
        scene: &SceneBounds,
    ) -> Result<Self> {
        scene.validate()?;
        if space.spline().degree() < 2 {
            return Err(Error::Invalid(
                "the certified edge bound needs a B-spline of degree >= 2".into(),
            ));
        }
        crate::check::length(set.dim(), layout.state_dim(), "set")?;
        // n = rot(-90) t is outward for a positive area: the interior is on -n.
        let interior = if space.template_area() > 0.0 {
            -1.0
        } else {
            1.0
        };
        Ok(Certifier {
            space,
            ranges: SetRanges::new(set, layout)?,
            scene: *scene,
            first: difference_rows(space, 1),
            second: difference_rows(space, 2),
            interior,
        })
    }

    /// max |d . c^(k)(xi)| over xi in [a, b] and the set (k = 1, 2): on a span j the k-th
    /// derivative is a convex combination of the k-th differences i0(j) .. i0(j) + h - k, with
    /// i0(j) = j - h (the first index of [`super::bspline::ClosedBSpline::basis`]).
    fn derivative_bound(&self, k: usize, a: f64, b: f64, d: (f64, f64)) -> f64 {
        let rows = if k == 1 { &self.first } else { &self.second };
        let (m, h) = (
            self.space.count() as i64,
            self.space.spline().degree() as i64,
        );
        let (ja, jb) = (a.floor() as i64, b.floor() as i64);
        if jb - ja + 1 >= m {
            return rows
                .iter()
                .map(|r| self.ranges.abs_max(&along(d, r)))
                .fold(0.0, f64::max);
        }
        let mut best = 0.0f64;
        for i in (ja - h)..=(jb - k as i64) {
            let r = &rows[i.rem_euclid(m) as usize];
            best = best.max(self.ranges.abs_max(&along(d, r)));
        }
        best
    }

    /// Bounds of the curve's speeds over U = [u - delta, u + delta] and the set: U in 8 pieces,
    /// on each the exact range of t . c' and n . c' at its center widened by the second-
    /// derivative bound times its half-length.
    fn speeds(&self, u: f64, delta: f64, t: (f64, f64), n: (f64, f64)) -> Speeds {
        const PIECES: usize = 8;
        let rad = delta / PIECES as f64;
        let mut sp = Speeds {
            g: f64::INFINITY,
            g_max: 0.0,
            n_max: 0.0,
            k2t: 0.0,
            k2n: 0.0,
        };
        for k in 0..PIECES {
            let xi = u - delta + (2 * k + 1) as f64 * rad;
            let (a, b) = (xi - rad, xi + rad);
            let (k2t, k2n) = (
                self.derivative_bound(2, a, b, t),
                self.derivative_bound(2, a, b, n),
            );
            let rows = self.space.tangent_rows(xi);
            let (lo, hi) = self.ranges.range(&along(t, &rows), 0.0);
            let nm = self.ranges.abs_max(&along(n, &rows));
            let wid = rad * (1.0 + 1e-12);
            sp.g = sp.g.min(lo - k2t * wid);
            sp.g_max = sp.g_max.max(hi + k2t * wid);
            sp.n_max = sp.n_max.max(nm + k2n * wid);
            sp.k2t = sp.k2t.max(k2t);
            sp.k2n = sp.k2n.max(k2n);
        }
        sp
    }

    /// The piece U = [u - delta, u + delta] on which the contour is a graph over the tangent
    /// reaching |s - s(u)| >= need (delta G >= need, G = min t . c' over U > 0), and its bounds.
    fn graph_piece(
        &self,
        u: f64,
        need: f64,
        g_lo: f64,
        t: (f64, f64),
        n: (f64, f64),
    ) -> Option<(f64, Speeds)> {
        [1.1, 1.5, 2.5, 4.0].iter().find_map(|f| {
            let delta = (f * need / g_lo).min(1.0);
            let sp = self.speeds(u, delta, t, n);
            (sp.g > 0.0 && delta * sp.g >= need).then_some((delta, sp))
        })
    }

    /// Range of (s, r) of the true curve point at xi (frame at p with tangent t, normal n).
    fn local_range(&self, xi: f64, p: (f64, f64), t: (f64, f64), n: (f64, f64)) -> [(f64, f64); 2] {
        let rows = self.space.point_rows(xi);
        let (cx, cy) = self.space.reference();
        let (dx, dy) = (cx - p.0, cy - p.1);
        [
            self.ranges.range(&along(t, &rows), t.0 * dx + t.1 * dy),
            self.ranges.range(&along(n, &rows), n.0 * dx + n.1 * dy),
        ]
    }

    /// The certificate at parameter u for the predicted point p and unit normal n, or `None`
    /// when a condition of the module doc cannot be established (the edge is then dropped).
    pub(crate) fn certify(
        &self,
        image: &GrayImage,
        u: f64,
        p: (f64, f64),
        n: (f64, f64),
    ) -> Option<EdgeCertificate> {
        let t = (-n.1, n.0);
        let eps = self.scene.contour_tolerance;
        let tan_rows = self.space.tangent_rows(u);
        let (g_lo, _) = self.ranges.range(&along(t, &tan_rows), 0.0);
        let n1 = self.ranges.abs_max(&along(n, &tan_rows));
        let [s_u, r_u] = self.local_range(u, p, t, n);
        let tt = s_u.0.abs().max(s_u.1.abs());
        let w0 = r_u.0.abs().max(r_u.1.abs());
        let s_use = TANGENT_HALF_LENGTH;
        if g_lo.is_nan() || g_lo <= 0.0 {
            return None;
        }
        // U = [u - delta, u + delta] with delta G >= need, G = min t . c' over U: on U the
        // U-piece is a graph and reaches 1 px beyond s = +-s_use.
        let need = tt + s_use + 1.0 + eps;
        let (delta, sp) = self.graph_piece(u, need, g_lo, t, n)?;
        // The graph over the parts of U the pixels (|s| <= s_use) and the slip (s between 0
        // and s(u), |s(u)| <= tt) use: the same bounds over shorter pieces, tighter.
        let (_, sp_pix) = self.graph_piece(u, tt + s_use + eps, g_lo, t, n)?;
        let (_, sp_slip) = self.graph_piece(u, tt + eps, g_lo, t, n)?;
        let slope_u = n1 / g_lo * (1.0 + 1e-12);
        // |f(s(u)) - f(0)| (Taylor about s(u)), |f'(0)|, and |f(s) - f(0)| for |s| <= a.
        let slip = (sp_slip.sigma() * tt).min(slope_u * tt + 0.5 * sp_slip.f2() * tt * tt);
        let slope_0 = sp_slip.sigma().min(slope_u + sp_slip.f2() * tt);
        let (s_pix, f2_pix) = (sp_pix.sigma(), sp_pix.f2());
        let from_0 = |a: f64| (s_pix * a).min(slope_0 * a + 0.5 * f2_pix * a * a);
        let n_max = sp.n_max;
        let r_use = w0 + delta * n_max + NORMAL_MARGIN + eps;
        if !self.excluded(u, delta, p, t, n, s_use + eps, r_use + eps) {
            return None;
        }
        // Prior from the set: f(0) = n . (c(u) - p) -+ slip.
        let slip = slip * (1.0 + 1e-12);
        let (mut lo, mut hi) = (r_u.0 - slip, r_u.1 + slip);
        let (a_s, a_r) = (
            0.5 * (t.0.abs() + t.1.abs()) + eps,
            0.5 * (n.0.abs() + n.1.abs()) + eps,
        );
        for (i, j) in pixels_near(image, p, t, n, s_use, r_use) {
            let (dx, dy) = (j as f64 - p.0, i as f64 - p.1);
            let (sc, rc) = (t.0 * dx + t.1 * dy, n.0 * dx + n.1 * dy);
            let smax = sc.abs() + a_s;
            if smax > s_use || rc.abs() + a_r > r_use {
                continue;
            }
            let (obj, bg) = self.scene.classify(image.data[i * image.width + j]);
            let below = rc - a_r - from_0(smax); // f(0) >= this for a point below the graph
            let above = rc + a_r + from_0(smax);
            // Interior on -n: an object point is below the graph, a background point above.
            let (low_ev, high_ev) = if self.interior < 0.0 {
                (obj, bg)
            } else {
                (bg, obj)
            };
            if low_ev {
                lo = lo.max(below);
            }
            if high_ev {
                hi = hi.min(above);
            }
        }
        let pad = ABS_PAD + PAD * (p.0.abs() + p.1.abs() + r_use);
        let (lo, hi) = (lo - pad, hi + pad);
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return None;
        }
        Some(EdgeCertificate {
            interval: (lo, hi),
            slip: slip + pad,
        })
    }

    /// No part of the contour with parameter outside [u - delta, u + delta] enters the rectangle
    /// |s| <= s_max, |r| <= r_max (bisection with the first-derivative bounds).
    #[allow(clippy::too_many_arguments)]
    fn excluded(
        &self,
        u: f64,
        delta: f64,
        p: (f64, f64),
        t: (f64, f64),
        n: (f64, f64),
        s_max: f64,
        r_max: f64,
    ) -> bool {
        let m = self.space.count() as f64;
        let (a0, b0) = (u + delta, u - delta + m);
        let pieces = (4.0 * (b0 - a0)).ceil().max(1.0) as usize;
        let step = (b0 - a0) / pieces as f64;
        let mut stack: Vec<(f64, f64)> = (0..pieces)
            .map(|k| (a0 + k as f64 * step, a0 + (k + 1) as f64 * step))
            .collect();
        let mut budget = EXCLUSION_BUDGET;
        while let Some((a, b)) = stack.pop() {
            if budget == 0 {
                return false;
            }
            budget -= 1;
            let mid = 0.5 * (a + b);
            let rad = (0.5 * (b - a)).max(b - mid).max(mid - a);
            let [s, r] = self.local_range(mid, p, t, n);
            let (l_s, l_r) = (
                self.derivative_bound(1, a, b, t),
                self.derivative_bound(1, a, b, n),
            );
            let (ds, dr) = (l_s * rad * (1.0 + 1e-12), l_r * rad * (1.0 + 1e-12));
            let out =
                s.0 - ds > s_max || s.1 + ds < -s_max || r.0 - dr > r_max || r.1 + dr < -r_max;
            if !out {
                if b - a < 1e-6 {
                    return false;
                }
                stack.push((a, mid));
                stack.push((mid, b));
            }
        }
        true
    }
}

/// Pixels (row, column) of the image whose centers lie within the bounding box of the rectangle
/// |s| <= s_max, |r| <= r_max around p.
fn pixels_near(
    image: &GrayImage,
    p: (f64, f64),
    t: (f64, f64),
    n: (f64, f64),
    s_max: f64,
    r_max: f64,
) -> impl Iterator<Item = (usize, usize)> {
    let ex = s_max * t.0.abs() + r_max * n.0.abs() + 1.0;
    let ey = s_max * t.1.abs() + r_max * n.1.abs() + 1.0;
    let clamp = |v: f64, hi: usize| v.max(0.0).min(hi as f64 - 1.0) as usize;
    let (j0, j1) = (
        clamp((p.0 - ex).floor(), image.width),
        clamp((p.0 + ex).ceil(), image.width),
    );
    let (i0, i1) = (
        clamp((p.1 - ey).floor(), image.height),
        clamp((p.1 + ey).ceil(), image.height),
    );
    (i0..=i1).flat_map(move |i| (j0..=j1).map(move |j| (i, j)))
}

/// Half-length of the range of n . curve(u) over a set of states (the window of the search):
/// the half-width of the linear functional `row` over the set, exact for boxes,
/// parallelotopes and zonotopes.
pub fn functional_half_width(set: &StateSet, row: &[f64]) -> f64 {
    let generators = |t: &nalgebra::DMatrix<f64>| -> f64 {
        t.column_iter()
            .map(|c| c.iter().zip(row).map(|(a, r)| a * r).sum::<f64>().abs())
            .sum()
    };
    match set {
        StateSet::Box(b) => b
            .half_widths()
            .iter()
            .zip(row)
            .map(|(h, r)| h * r.abs())
            .sum(),
        StateSet::Parallelotope(p) => generators(p.generators()),
        StateSet::Zonotope(z) => generators(z.generators()),
        // Of the zonotope Z(G, c) without the constraints: a superset (never used by the
        // tracker, which refuses that shape).
        StateSet::ConstrainedZonotope(z) => generators(z.generators()),
    }
}
