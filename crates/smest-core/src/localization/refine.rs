//! Position refinement of the pose estimator (3.34)-(3.37): the bearing wedges.
//!
//! With the heading in [theta_hat - a, theta_hat + a], the bearing c_i of landmark l_i (bound
//! eps_i) puts the robot in the wedge (3.34) `{ p : |wrap(c_i + theta_hat - atan2(l_i - p))| <=
//! eps_i + a }` with apex l_i. For a half-angle below pi/2 it is the intersection of two
//! half-planes through l_i, so B{R_l ∩ wedges} is an LP (3.36)-(3.37) — four of them, with
//! 2m + 4 constraints — or, one wedge at a time, an exact clip of the box (O(m) per pass).

use nalgebra::Vector2;

use clarabel::algebra::CscMatrix;

use super::box_update::clip_to_box;
use crate::lp::{next_down, next_up, CertifiedLp, SparseLp};
use crate::rounding::gamma;
use crate::{Box2, Error, Result};

/// A convex wedge `{ p : n_k . (p - apex) <= 0, k = 0, 1 }` (half-angle < pi/2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wedge {
    /// The apex (the landmark).
    pub apex: Vector2<f64>,
    /// Outward normals of the two bounding half-planes.
    pub normals: [Vector2<f64>; 2],
}

impl Wedge {
    /// The wedge of the positions from which `apex` is seen in the absolute direction
    /// `direction ± half_angle` (radians). `None` when `half_angle >= pi/2` (the set is not a
    /// convex wedge, so it is not used). The half-angle is padded by its rounding.
    pub fn new(apex: Vector2<f64>, direction: f64, half_angle: f64) -> Option<Self> {
        if !(direction.is_finite() && half_angle.is_finite()) || half_angle < 0.0 {
            return None;
        }
        let beta = half_angle + gamma(8) * (1.0 + direction.abs() + half_angle);
        if beta >= std::f64::consts::FRAC_PI_2 {
            return None;
        }
        let (s1, c1) = (direction - beta).sin_cos();
        let (s2, c2) = (direction + beta).sin_cos();
        Some(Wedge {
            apex,
            normals: [Vector2::new(-s1, c1), Vector2::new(s2, -c2)],
        })
    }

    /// Whether `p` is in the wedge (up to rounding).
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        let d = p - self.apex;
        let tol = gamma(8) * (p.abs().max() + self.apex.abs().max());
        self.normals.iter().all(|n| n.dot(&d) <= tol)
    }
}

/// How the refinement computes B{R_l ∩ wedges}.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefineMode {
    /// No refinement.
    None,
    /// The exact LP (3.36)-(3.37) solved by clarabel (4 LPs of 2m + 4 constraints), each
    /// bound certified by weak duality.
    Lp,
    /// One wedge at a time, each an exact clip of the box (O(m) per iteration).
    Sequential,
}

/// Parameters of the refinement loop (3.34)-(3.35).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineParams {
    /// LP or sequential (or none).
    pub mode: RefineMode,
    /// Iteration cap (each iteration: position refinement, then heading (3.32)).
    pub max_iter: usize,
    /// Stop when the relative area reduction of an iteration is below this.
    pub min_gain: f64,
}

impl Default for RefineParams {
    fn default() -> Self {
        RefineParams {
            mode: RefineMode::Sequential,
            max_iter: 10,
            min_gain: 1e-3,
        }
    }
}

/// Half-plane `n . p <= b` of a wedge, loosened by the rounding of `n . apex`.
fn half_plane(n: &Vector2<f64>, apex: &Vector2<f64>) -> f64 {
    n.dot(apex) + gamma(4) * (n.x.abs() * apex.x.abs() + n.y.abs() * apex.y.abs())
}

/// Sutherland–Hodgman clip of a convex polygon (at most 8 vertices) by `n . p <= b`.
fn clip(poly: &[Vector2<f64>], n: &Vector2<f64>, b: f64, out: &mut [Vector2<f64>; 8]) -> usize {
    let mut k = 0;
    let len = poly.len();
    for idx in 0..len {
        let p = poly[idx];
        let q = poly[(idx + 1) % len];
        let fp = n.dot(&p) - b;
        let fq = n.dot(&q) - b;
        if fp <= 0.0 && k < 8 {
            out[k] = p;
            k += 1;
        }
        if (fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0) {
            let t = fp / (fp - fq);
            if k < 8 {
                out[k] = p + (q - p) * t;
                k += 1;
            }
        }
    }
    k
}

/// The 4 vertices of the box `b`, counter-clockwise from its lower corner (exact).
pub(super) fn box_corners(b: &Box2) -> [Vector2<f64>; 4] {
    let (lo, hi) = (b.lower(), b.upper());
    [
        Vector2::new(lo.x, lo.y),
        Vector2::new(hi.x, lo.y),
        Vector2::new(hi.x, hi.y),
        Vector2::new(lo.x, hi.y),
    ]
}

/// B{B ∩ W} for one wedge: the bounding box of the box polygon clipped by both half-planes
/// (exact, rounded outward, never larger than `b`). [`Error::Empty`] when they do not meet.
pub fn box_wedge_update(b: &Box2, w: &Wedge) -> Result<Box2> {
    let (lo, hi) = (b.lower(), b.upper());
    let poly = box_corners(b);
    let scale = lo.abs().max().max(hi.abs().max()) + w.apex.abs().max();
    // Loosen each half-plane by the rounding of the clip (a few ulps of the scale).
    let slack = gamma(16) * scale;
    let mut a = [Vector2::zeros(); 8];
    let mut c = [Vector2::zeros(); 8];
    let k1 = clip(
        &poly,
        &w.normals[0],
        half_plane(&w.normals[0], &w.apex) + slack,
        &mut a,
    );
    if k1 == 0 {
        return Err(Error::empty());
    }
    let k2 = clip(
        &a[..k1],
        &w.normals[1],
        half_plane(&w.normals[1], &w.apex) + slack,
        &mut c,
    );
    if k2 == 0 {
        return Err(Error::empty());
    }
    let mut l = Vector2::repeat(f64::INFINITY);
    let mut u = Vector2::repeat(f64::NEG_INFINITY);
    for p in &c[..k2] {
        l = l.inf(p);
        u = u.sup(p);
    }
    let pad = gamma(32) * scale;
    clip_to_box(b, l.add_scalar(-pad), u.add_scalar(pad))
}

/// Sequential refinement: the wedges one at a time (each exact), O(m).
pub fn refine_sequential(b: &Box2, wedges: &[Wedge]) -> Result<Box2> {
    let mut out = b.clone();
    for (k, w) in wedges.iter().enumerate() {
        out = box_wedge_update(&out, w).map_err(|e| e.at_measurement(k))?;
    }
    Ok(out)
}

/// The exact LP (3.36)-(3.37): min and max of x and y over B ∩ all wedges (4 LPs, 2m + 4
/// constraints, clarabel), each bound certified by weak duality (a Neumaier–Shcherbina safe
/// bound from the solver's dual point, directed rounding, see [`crate::lp::certificate`]):
/// the result contains B{B ∩ wedges} whatever the solver's status. A bound without a finite
/// certificate, or a solver failure, leaves that side of `b` unrefined; the result is clipped
/// to `b` (never larger). [`Error::Empty`] only when infeasibility is proved (a Farkas
/// certificate). Cost: 4 interior-point solves sharing one symbolic factorisation.
pub fn refine_lp(b: &Box2, wedges: &[Wedge]) -> Result<Box2> {
    refine_lp_with(b, wedges, crate::lp::default_settings()?)
}

/// [`refine_lp`] with explicit clarabel settings (e.g. a tiny iteration limit: the bounds stay
/// valid, only less tight).
pub fn refine_lp_with(
    b: &Box2,
    wedges: &[Wedge],
    settings: clarabel::solver::DefaultSettings<f64>,
) -> Result<Box2> {
    if wedges.is_empty() {
        return Ok(b.clone());
    }
    // Variables d = p - c (coordinates centered on the box, for conditioning): the box is
    // exactly |d| <= h, which also bounds every feasible point for the certificate.
    let c = *b.center();
    let h = *b.half_widths();
    let mut rows: Vec<([f64; 2], f64)> = vec![
        ([1.0, 0.0], h.x),
        ([-1.0, 0.0], h.x),
        ([0.0, 1.0], h.y),
        ([0.0, -1.0], h.y),
    ];
    for w in wedges {
        for n in &w.normals {
            // n . d <= n . apex - n . c, rounded up (a relaxation of the exact wedge).
            let rhs = half_plane(n, &w.apex) - n.dot(&c)
                + gamma(8) * (n.x.abs() * c.x.abs() + n.y.abs() * c.y.abs());
            rows.push(([n.x, n.y], next_up(rhs)));
        }
    }
    let (mut ri, mut vals) = (Vec::new(), Vec::new());
    let mut colptr = vec![0];
    for j in 0..2 {
        for (i, (a, _)) in rows.iter().enumerate() {
            if a[j] != 0.0 {
                ri.push(i);
                vals.push(a[j]);
            }
        }
        colptr.push(ri.len());
    }
    let lp = SparseLp {
        a: CscMatrix::new(rows.len(), 2, colptr, ri, vals),
        b: rows.iter().map(|r| r.1).collect(),
        b_radius: Vec::new(),
        equalities: 0,
        bounds: vec![(-h.x, h.x), (-h.y, h.y)],
    };
    let mut solver = CertifiedLp::with_settings(lp, settings)?;
    // ext = [min x, max x, min y, max y] (relative to c), each certified or infinite.
    let mut ext = [
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
    ];
    for (k, obj) in [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]
        .iter()
        .enumerate()
    {
        match solver.minimize(obj) {
            Ok(r) => ext[k] = if k % 2 == 0 { r.lower } else { -r.lower },
            Err(Error::Empty { .. }) => return Err(Error::empty()),
            // No certificate: this side stays unrefined (the box bound is sound).
            Err(_) => {}
        }
    }
    // c + ext rounded outward.
    let l = Vector2::new(next_down(c.x + ext[0]), next_down(c.y + ext[2]));
    let u = Vector2::new(next_up(c.x + ext[1]), next_up(c.y + ext[3]));
    if l.x > u.x || l.y > u.y {
        // Crossed certified bounds prove B ∩ wedges empty.
        return Err(Error::empty());
    }
    clip_to_box(b, l, u)
}
