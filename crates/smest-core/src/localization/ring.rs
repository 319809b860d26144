//! Thickened rings C_ij of signed visual angles (SPEC 3) and intervals on the circle.
//!
//! The signed visual angle of the landmark pair (l_i, l_j) seen from p is
//! `theta_ij(p) = wrap(atan2(l_j - p) - atan2(l_i - p))`. With `q_i = l_i - p`, `q_j = l_j - p`
//! it is the angle of `z(p) = (q_i . q_j, q_i x q_j)`. The level set `theta = a` lies on the zero
//! set of the quadratic
//! `F_a(p) = sin(a) (|p - m|^2 - h^2) - cos(a) (d x (p - m)) = |q_i| |q_j| sin(a - theta(p))`
//! (m the chord midpoint, d = l_j - l_i, h = |d|/2): a circle through l_i and l_j, or the line
//! through them when a is 0 or pi. That zero set is the union of the levels a and a + pi, so
//! every candidate point is checked against the feasible interval before it is used.

use nalgebra::Vector2;
use std::f64::consts::{PI, TAU};

use crate::check::{finite_scalar, nonnegative};
use crate::{wrap_angle, Error, Result};

/// A closed interval on the circle: the angles `lower + t`, `t in [0, width]`.
///
/// `lower` is wrapped to (-pi, pi]; `width` is in [0, 2 pi] (2 pi: the whole circle, reported
/// as lower = -pi, upper = pi). The interval may cross ±pi. Arithmetic is on the circle (SPEC 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleInterval {
    lower: f64,
    width: f64,
}

impl AngleInterval {
    /// The whole circle.
    pub const FULL: AngleInterval = AngleInterval {
        lower: -PI,
        width: TAU,
    };

    /// `[lower, lower + width]` on the circle. Errors on non-finite or negative width; a width
    /// of 2 pi or more is the whole circle.
    pub fn new(lower: f64, width: f64) -> Result<Self> {
        finite_scalar(lower, "interval lower")?;
        finite_scalar(width, "interval width")?;
        nonnegative(width, "interval width")?;
        Ok(Self::from_parts(lower, width))
    }

    /// `center ± half_width` on the circle.
    pub fn centered(center: f64, half_width: f64) -> Result<Self> {
        finite_scalar(center, "interval center")?;
        finite_scalar(half_width, "interval half-width")?;
        nonnegative(half_width, "interval half-width")?;
        Ok(Self::from_parts(center - half_width, 2.0 * half_width))
    }

    pub(crate) fn from_parts(lower: f64, width: f64) -> Self {
        if width >= TAU {
            Self::FULL
        } else {
            AngleInterval {
                lower: wrap_angle(lower),
                width: width.max(0.0),
            }
        }
    }

    /// Lower end, wrapped to (-pi, pi].
    pub fn lower(&self) -> f64 {
        self.lower
    }

    /// Upper end `lower + width`, wrapped to (-pi, pi] (so it may be below `lower` when the
    /// interval crosses ±pi).
    pub fn upper(&self) -> f64 {
        if self.is_full() {
            return PI;
        }
        wrap_angle(self.lower + self.width)
    }

    /// Center `lower + width / 2`, wrapped to (-pi, pi].
    pub fn center(&self) -> f64 {
        wrap_angle(self.lower + 0.5 * self.width)
    }

    /// Width in [0, 2 pi].
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Whether the interval is the whole circle.
    pub fn is_full(&self) -> bool {
        self.width >= TAU
    }

    /// Whether `angle` is in the interval, with an angular tolerance `tol >= 0`.
    pub fn contains(&self, angle: f64, tol: f64) -> bool {
        if self.is_full() {
            return true;
        }
        let mut d = wrap_angle(angle - self.lower);
        if d < -tol {
            d += TAU;
        }
        d <= self.width + tol || d >= TAU - tol
    }

    /// The interval widened by `pad` on both sides.
    pub fn widened(&self, pad: f64) -> Self {
        Self::from_parts(self.lower - pad, self.width + 2.0 * pad)
    }

    /// The interval shifted by `delta`.
    pub fn shifted(&self, delta: f64) -> Self {
        if self.is_full() {
            return *self;
        }
        Self::from_parts(self.lower + delta, self.width)
    }

    /// A single interval containing the intersection of `self` and `other` (the intersection
    /// of two arcs may be two arcs; then the narrower input contains both and is returned).
    /// `None` when the intersection is empty.
    pub fn intersect(&self, other: &Self) -> Option<Self> {
        if self.is_full() {
            return Some(*other);
        }
        if other.is_full() {
            return Some(*self);
        }
        // other's lower end relative to self's, in [0, 2 pi).
        let mut s = wrap_angle(other.lower - self.lower);
        if s < 0.0 {
            s += TAU;
        }
        let (a0, a1) = (0.0, self.width);
        let (b0, b1) = (s, s + other.width);
        // Pieces of [b0, b1] (and its copy shifted by -2 pi) inside [a0, a1].
        let p1 = (b0.max(a0), b1.min(a1));
        let p2 = ((b0 - TAU).max(a0), (b1 - TAU).min(a1));
        let ok1 = p1.0 <= p1.1;
        let ok2 = p2.0 <= p2.1;
        match (ok1, ok2) {
            (false, false) => None,
            (true, false) => Some(Self::from_parts(self.lower + p1.0, p1.1 - p1.0)),
            (false, true) => Some(Self::from_parts(self.lower + p2.0, p2.1 - p2.0)),
            (true, true) => Some(if self.width <= other.width {
                *self
            } else {
                *other
            }),
        }
    }
}

/// One end of a feasible angle interval: the zero set of `F_a` (a circle, or a line).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Level {
    pub sin: f64,
    pub cos: f64,
    /// Center and radius of the circle (sin != 0), with the a-priori error of the points
    /// `center ± r n` (|n| = 1).
    pub center: Vector2<f64>,
    pub radius: f64,
    pub extreme_err: f64,
}

/// The thickened ring C_ij = { p : theta_ij(p) in the feasible angle interval } (SPEC 3).
///
/// Precomputes what every update needs (chord, boundary levels, the unit vectors of the
/// interval ends) so that a ring costs no trigonometry when it is applied.
#[derive(Debug, Clone, Copy)]
pub struct Ring {
    pub(crate) li: Vector2<f64>,
    pub(crate) lj: Vector2<f64>,
    pub(crate) m: Vector2<f64>,
    pub(crate) d: Vector2<f64>,
    pub(crate) h2: f64,
    pub(crate) interval: AngleInterval,
    pub(crate) levels: [Level; 2],
    pub(crate) nlevels: usize,
    /// Unit vectors (cos, sin) of the lower end, upper end and center of the interval.
    pub(crate) e_lo: Vector2<f64>,
    pub(crate) e_hi: Vector2<f64>,
    pub(crate) e_mid: Vector2<f64>,
}

/// Relative angular tolerance of the membership test (loosens by < 1e-12 rad; covers rounding).
const ANGLE_TOL: f64 = 1e-12;

impl Ring {
    /// The ring of the angle interval `interval` for the landmarks `li`, `lj` (distinct).
    pub fn new(li: Vector2<f64>, lj: Vector2<f64>, interval: AngleInterval) -> Result<Self> {
        if !(li.iter().chain(lj.iter()).all(|v| v.is_finite())) {
            return Err(Error::NonFinite { what: "landmarks" });
        }
        if li == lj {
            return Err(Error::Invalid(
                "a visual angle needs two distinct landmarks".into(),
            ));
        }
        let d = lj - li;
        let m = li * 0.5 + lj * 0.5;
        let h2 = 0.25 * d.norm_squared();
        let lo = interval.lower();
        let hi = interval.lower() + interval.width();
        let level = |a: f64| {
            let (s, c) = a.sin_cos();
            let (center, radius) = if s != 0.0 {
                let perp = Vector2::new(-d.y, d.x) * 0.5;
                (m + perp * (c / s), h2.sqrt() / s.abs())
            } else {
                (m, f64::INFINITY)
            };
            let extreme_err =
                crate::rounding::gamma(16) * (radius + center.x.abs().max(center.y.abs()));
            Level {
                sin: s,
                cos: c,
                center,
                radius,
                extreme_err,
            }
        };
        let (levels, nlevels) = if interval.is_full() {
            ([level(0.0), level(0.0)], 0)
        } else if interval.width() == 0.0 {
            ([level(lo), level(lo)], 1)
        } else {
            ([level(lo), level(hi)], 2)
        };
        let unit = |a: f64| {
            let (s, c) = a.sin_cos();
            Vector2::new(c, s)
        };
        Ok(Ring {
            li,
            lj,
            m,
            d,
            h2,
            interval,
            levels,
            nlevels,
            e_lo: unit(lo),
            e_hi: unit(hi),
            e_mid: unit(lo + 0.5 * interval.width()),
        })
    }

    /// The ring of a measured angle `angle` with absolute bound `eps`: theta in
    /// `[angle - eps, angle + eps]` on the circle (crossing ±pi as needed).
    pub fn absolute(li: Vector2<f64>, lj: Vector2<f64>, angle: f64, eps: f64) -> Result<Self> {
        finite_scalar(angle, "angle")?;
        finite_scalar(eps, "eps")?;
        nonnegative(eps, "eps")?;
        Self::new(li, lj, AngleInterval::centered(angle, eps)?)
    }

    /// The ring of a measured angle `angle` = theta (1 + nu), |nu| <= rho (relative bound,
    /// 0 <= rho < 1): theta in `[angle / (1 + rho), angle / (1 - rho)]` for angle > 0,
    /// mirrored for angle < 0, clipped to [-pi, pi]. `angle` is the raw measured value (not
    /// wrapped); |angle| > (1 + rho) pi is inconsistent ([`Error::Empty`]).
    pub fn relative(li: Vector2<f64>, lj: Vector2<f64>, angle: f64, rho: f64) -> Result<Self> {
        Self::new(li, lj, relative_interval(angle, rho)?)
    }

    /// The feasible angle interval.
    pub fn interval(&self) -> AngleInterval {
        self.interval
    }

    /// The landmarks (l_i, l_j).
    pub fn landmarks(&self) -> (Vector2<f64>, Vector2<f64>) {
        (self.li, self.lj)
    }

    /// Whether the ring is the whole plane (the interval is the whole circle).
    pub fn is_full(&self) -> bool {
        self.interval.is_full()
    }

    /// The signed visual angle theta_ij(p) (0 at a landmark, by the atan2 convention).
    pub fn angle_at(&self, p: &Vector2<f64>) -> f64 {
        visual_angle(&self.li, &self.lj, p)
    }

    /// Whether `p` is in the ring, allowing an x-space error `delta` on `p` (the test is then
    /// widened so that every point within `delta` of the ring passes) plus a relative angular
    /// tolerance of 1e-12. Landmarks themselves are in the closure of every ring and pass.
    pub fn contains_with(&self, p: &Vector2<f64>, delta: f64) -> bool {
        if self.interval.is_full() {
            return true;
        }
        let qi = self.li - p;
        let qj = self.lj - p;
        let dot = qi.dot(&qj);
        let cross = qi.x * qj.y - qi.y * qj.x;
        let ni = qi.x.abs() + qi.y.abs();
        let nj = qj.x.abs() + qj.y.abs();
        let tol = ANGLE_TOL * (dot.abs() + cross.abs())
            + 4.0 * delta * (ni + nj)
            + 4.0 * delta * delta
            + 8.0 * f64::EPSILON * ni * nj;
        if dot.abs() + cross.abs() <= tol {
            return true; // at (or within delta of) a landmark
        }
        let side_lo = self.e_lo.x * cross - self.e_lo.y * dot;
        let side_hi = dot * self.e_hi.y - cross * self.e_hi.x;
        let along = dot * self.e_mid.x + cross * self.e_mid.y;
        if self.interval.width() <= PI {
            side_lo >= -tol && side_hi >= -tol && along >= -tol
        } else {
            side_lo >= -tol || side_hi >= -tol || along >= -tol
        }
    }

    /// Whether `p` is in the ring (up to rounding).
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        self.contains_with(p, 0.0)
    }
}

/// The signed visual angle `wrap(atan2(l_j - p) - atan2(l_i - p))`, computed as
/// `atan2(q_i x q_j, q_i . q_j)` (no wrap needed).
pub fn visual_angle(li: &Vector2<f64>, lj: &Vector2<f64>, p: &Vector2<f64>) -> f64 {
    let qi = li - p;
    let qj = lj - p;
    let cross = qi.x * qj.y - qi.y * qj.x;
    let dot = qi.dot(&qj);
    if cross == 0.0 && dot < 0.0 {
        return PI; // atan2(-0, x<0) would give -pi; the SPEC's range is (-pi, pi]
    }
    cross.atan2(dot)
}

/// The feasible interval of a relative bound (SPEC 3): see [`Ring::relative`].
pub fn relative_interval(angle: f64, rho: f64) -> Result<AngleInterval> {
    finite_scalar(angle, "angle")?;
    finite_scalar(rho, "rho")?;
    nonnegative(rho, "rho")?;
    if rho >= 1.0 {
        return Err(Error::Invalid(format!(
            "relative bound rho must be below 1 (got {rho}): the sign of the angle is then unknown"
        )));
    }
    let a = angle.abs();
    let lo = a / (1.0 + rho);
    if lo > PI * (1.0 + 4.0 * f64::EPSILON) {
        return Err(Error::empty());
    }
    // Round outward: the exact quotients lie within one ulp of the computed ones.
    let lo = (lo * (1.0 - 2.0 * f64::EPSILON)).min(PI);
    let hi = if rho == 0.0 {
        a
    } else {
        (a / (1.0 - rho)) * (1.0 + 2.0 * f64::EPSILON)
    }
    .min(PI);
    let lo = lo.min(hi);
    if angle >= 0.0 {
        Ok(AngleInterval::from_parts(lo, hi - lo))
    } else {
        Ok(AngleInterval::from_parts(-hi, hi - lo))
    }
}
