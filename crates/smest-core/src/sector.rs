//! Annular sectors: the offset set of one range-and-bearing measurement (SPEC 5, (4.24)).
//!
//! A landmark seen at range `D` (bound `eps_d`) and absolute bearing `T` (bound `eps_theta`) lies
//! at an offset `q` from the robot in the landmark offset set
//! `M_L = { q : |D - |q|| <= eps_d, |wrap(T - atan2 q)| <= eps_theta }`, a sector of a circular
//! corona with inner radius `max(D - eps_d, 0)` and outer radius `D + eps_d`. The robot offset set
//! (4.20) is `M_R = -M_L`. This module gives their minimum box (Proposition 4.2, exact) and their
//! minimum parallelogram (Proposition 4.3), both rounded outward.

use nalgebra::{Matrix2, Vector2};

use crate::check::{finite_scalar, nonnegative};
use crate::rounding::gamma;
use crate::{Box2, Error, Parallelogram, Result};

/// Wraps an angle to (-pi, pi].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        return a; // already wrapped (the common case): skip the costly remainder
    }
    // |a| < 2 pi: the remainder is `a` itself (fmod is exact), so skip it (bit for bit the same).
    let mut r = if a.abs() < TAU { a } else { a % TAU };
    if r > PI {
        r -= TAU;
    } else if r <= -PI {
        r += TAU;
    }
    r
}

/// The directions of the offsets `d`, each given with the magnitude `mag` of the coordinates
/// it was computed from: `(dmin, dmax, tol)`, the extremes of `wrap(atan2 d - reference)`
/// joined to the range `start` (`(INF, -INF)`: none, `(0, 0)`: the reference direction), and
/// the largest rounding tolerance `gamma(16) (1 + mag / |d|_inf)` of those angles. `None` when
/// an offset is 0 (it has no direction). Shared by the heading interval (3.32) of
/// `localization::pose` and the bearing constraint of `slam::heading`; O(number of offsets).
pub(crate) fn direction_spread(
    offsets: impl IntoIterator<Item = (Vector2<f64>, f64)>,
    reference: f64,
    start: (f64, f64),
) -> Option<(f64, f64, f64)> {
    let (mut dmin, mut dmax) = start;
    let mut tol = 0.0f64;
    for (d, mag) in offsets {
        let n = d.x.abs().max(d.y.abs());
        if n == 0.0 {
            return None;
        }
        let a = wrap_angle(d.y.atan2(d.x) - reference);
        dmin = dmin.min(a);
        dmax = dmax.max(a);
        tol = tol.max(gamma(16) * (1.0 + mag / n));
    }
    Some((dmin, dmax, tol))
}

/// One range-and-bearing measurement as a set of offsets: the annular sector `M_L` (4.24).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnnularSector {
    inner: f64,
    outer: f64,
    bearing: f64,
    half_angle: f64,
}

impl AnnularSector {
    /// The sector reduced to the origin (range 0, all bounds 0).
    pub const POINT: AnnularSector = AnnularSector {
        inner: 0.0,
        outer: 0.0,
        bearing: 0.0,
        half_angle: 0.0,
    };

    /// The sector of range `range ± eps_range` and absolute bearing `bearing ± eps_bearing`.
    /// The inner radius is clipped at 0; an angular half-width of pi or more is the whole
    /// corona. Errors: non-finite or negative bounds, or `range + eps_range < 0` (no offset
    /// has a negative length: the measurement is inconsistent, [`Error::Empty`]).
    pub fn new(range: f64, eps_range: f64, bearing: f64, eps_bearing: f64) -> Result<Self> {
        finite_scalar(range, "range")?;
        finite_scalar(eps_range, "eps_range")?;
        finite_scalar(bearing, "bearing")?;
        finite_scalar(eps_bearing, "eps_bearing")?;
        nonnegative(eps_range, "eps_range")?;
        nonnegative(eps_bearing, "eps_bearing")?;
        Self::from_checked(range, eps_range, bearing, eps_bearing)
    }

    /// [`AnnularSector::new`] for values already checked finite with non-negative bounds
    /// (e.g. a validated [`crate::slam::RangeBearingScan`]); the same sector and errors.
    pub(crate) fn from_checked(
        range: f64,
        eps_range: f64,
        bearing: f64,
        eps_bearing: f64,
    ) -> Result<Self> {
        let outer = range + eps_range;
        if outer < 0.0 {
            return Err(Error::Empty {
                measurement: None,
                step: None,
            });
        }
        if !outer.is_finite() {
            return Err(Error::Overflow {
                what: "sector radius",
            });
        }
        Ok(AnnularSector {
            inner: (range - eps_range).max(0.0),
            outer,
            bearing: wrap_angle(bearing),
            half_angle: eps_bearing.min(std::f64::consts::PI),
        })
    }

    /// Inner radius `max(D - eps_d, 0)`.
    pub fn inner_radius(&self) -> f64 {
        self.inner
    }

    /// Outer radius `D + eps_d`.
    pub fn outer_radius(&self) -> f64 {
        self.outer
    }

    /// Central bearing `T`, wrapped to (-pi, pi].
    pub fn bearing(&self) -> f64 {
        self.bearing
    }

    /// Angular half-width `eps_theta` (at most pi).
    pub fn half_angle(&self) -> f64 {
        self.half_angle
    }

    /// Whether the offset `q` belongs to the sector (up to a few ulps).
    pub fn contains(&self, q: &Vector2<f64>) -> bool {
        let r = q.norm();
        let tol = gamma(16) * (1.0 + self.outer);
        if r < self.inner - tol || r > self.outer + tol {
            return false;
        }
        if r <= tol || self.half_angle >= std::f64::consts::PI {
            return true;
        }
        let off = wrap_angle(q.y.atan2(q.x) - self.bearing).abs();
        off <= self.half_angle + gamma(16) * (1.0 + tol / r.max(tol))
    }

    /// Margin covering the rounding of cos/sin and of the wrapped bearing (absolute, metres).
    fn margin(&self) -> f64 {
        gamma(32) * self.outer * (1.0 + self.bearing.abs() + self.half_angle)
    }

    /// Proposition 4.2: `B{M_L}`, the bounding box of the 4 corners and of the outer-arc points
    /// at the axis directions inside the angular range. Exact up to outward rounding.
    /// Cost: 4 cos/sin pairs, no allocation.
    pub fn landmark_offset_box(&self) -> Box2 {
        let (a0, a1) = (
            self.bearing - self.half_angle,
            self.bearing + self.half_angle,
        );
        self.box_from_ends(a0.sin_cos(), a1.sin_cos())
    }

    /// [`AnnularSector::landmark_offset_box`] with the directions of the two bounding rays
    /// taken from `half = half_angle.sin_cos()` (shared by the measurements of a scan with one
    /// bearing bound) by the angle-sum formulas: one `sin_cos` instead of two. Their rounding
    /// (at most about 4u each, the subtraction `T -/+ eps_theta` being avoided) is inside
    /// [`AnnularSector::margin`] (32u); the box contains `M_L` like the two-`sin_cos` one,
    /// which it equals up to a few ulps.
    pub(crate) fn landmark_offset_box_with(&self, half: (f64, f64)) -> Box2 {
        let [e0, e1] = self.ends_with(half);
        self.box_from_ends((e0.y, e0.x), (e1.y, e1.x))
    }

    /// The directions `(cos, sin)` of the rays `T - eps_theta` and `T + eps_theta` from
    /// `half = eps_theta.sin_cos()` and one `sin_cos` of the bearing (angle-sum formulas).
    fn ends_with(&self, (sh, ch): (f64, f64)) -> [Vector2<f64>; 2] {
        let (sb, cb) = self.bearing.sin_cos();
        [
            Vector2::new(cb * ch + sb * sh, sb * ch - cb * sh),
            Vector2::new(cb * ch - sb * sh, sb * ch + cb * sh),
        ]
    }

    /// Proposition 4.2 from the `(sin, cos)` of the two bounding rays.
    fn box_from_ends(&self, (s0, c0): (f64, f64), (s1, c1): (f64, f64)) -> Box2 {
        let mut lo = Vector2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = -lo;
        let mut add = |p: Vector2<f64>| {
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        };
        for r in [self.inner, self.outer] {
            add(Vector2::new(r * c0, r * s0));
            add(Vector2::new(r * c1, r * s1));
        }
        use std::f64::consts::FRAC_PI_2;
        let axes = [
            (0.0, Vector2::new(1.0, 0.0)),
            (FRAC_PI_2, Vector2::new(0.0, 1.0)),
            (std::f64::consts::PI, Vector2::new(-1.0, 0.0)),
            (-FRAC_PI_2, Vector2::new(0.0, -1.0)),
        ];
        // Including an axis point on the boundary of the range is harmless (it is in the set up
        // to rounding), so the test is taken with a small outward slack.
        let slack = gamma(16) * (1.0 + self.bearing.abs());
        for (phi, dir) in axes {
            if wrap_angle(phi - self.bearing).abs() <= self.half_angle + slack {
                add(dir * self.outer);
            }
        }
        let pad = self.margin();
        let center = lo * 0.5 + hi * 0.5;
        let half = (hi * 0.5 - lo * 0.5).add_scalar(pad);
        Box2::from_parts(center, half)
    }

    /// `B{M_R}` for the robot offset set `M_R = -M_L` (4.20): the reflected box (exact).
    pub fn robot_offset_box(&self) -> Box2 {
        let b = self.landmark_offset_box();
        Box2::from_parts(-b.center(), *b.half_widths())
    }

    /// Proposition 4.3 (for `eps_theta < pi/2`): `P{M_L}`, the rectangle with center
    /// `((dmax + dmin)/2) u` and generators `((dmax - dmin)/2) u` and `dmax sin(eps_theta) v`
    /// (`u` the bearing direction, `v` its normal, `dmin = inner cos(eps_theta)`), rounded
    /// outward. For wider sectors the minimum box of Proposition 4.2 is returned instead.
    /// Degenerate (a zero generator) when a bound is zero; never fails.
    pub fn landmark_offset_parallelogram(&self) -> Parallelogram {
        if self.half_angle >= std::f64::consts::FRAC_PI_2 {
            return Parallelogram::from_box(&self.landmark_offset_box());
        }
        let (s, c) = self.bearing.sin_cos();
        let u = Vector2::new(c, s);
        let v = Vector2::new(-s, c);
        let (se, ce) = self.half_angle.sin_cos();
        let dmax = self.outer;
        let dmin = self.inner * ce;
        let pad = 2.0 * self.margin();
        let along = (0.5 * (dmax - dmin)) * (1.0 + gamma(8)) + pad;
        let across = (dmax * se) * (1.0 + gamma(8)) + pad;
        let center = u * (0.5 * (dmax + dmin));
        let generators = Matrix2::from_columns(&[u * along, v * across]);
        Parallelogram::new(center, generators).unwrap_or_else(|_| {
            // Unreachable for finite radii; stay sound rather than fail.
            Parallelogram::from_box(&self.landmark_offset_box())
        })
    }

    /// The data of the exact support function of `M_L` ([`SectorSupport`]): two cos/sin
    /// pairs, computed once per measurement.
    pub fn support(&self) -> SectorSupport {
        let (s, c) = self.bearing.sin_cos();
        let (s0, c0) = (self.bearing - self.half_angle).sin_cos();
        let (s1, c1) = (self.bearing + self.half_angle).sin_cos();
        SectorSupport {
            sector: *self,
            inner: self.inner,
            outer: self.outer,
            u: Vector2::new(c, s),
            cos_half: self.half_angle.cos(),
            ends: [Vector2::new(c0, s0), Vector2::new(c1, s1)],
            pad: 2.0 * self.margin(),
        }
    }

    /// [`AnnularSector::support`] with `half = half_angle.sin_cos()` given (shared by the
    /// measurements of a scan with one bearing bound): the ray directions by the angle-sum
    /// formulas ([`AnnularSector::landmark_offset_box_with`]), one `sin_cos` instead of three
    /// and a `cos`. Their rounding (about 4u) is inside the support's `pad` (64u).
    pub(crate) fn support_with(&self, half: (f64, f64)) -> SectorSupport {
        let (s, c) = self.bearing.sin_cos();
        SectorSupport {
            sector: *self,
            inner: self.inner,
            outer: self.outer,
            u: Vector2::new(c, s),
            cos_half: half.1,
            ends: self.ends_with(half),
            pad: 2.0 * self.margin(),
        }
    }

    /// `P{M_R}` for `M_R = -M_L`: the reflected parallelogram (exact).
    pub fn robot_offset_parallelogram(&self) -> Parallelogram {
        let p = self.landmark_offset_parallelogram();
        Parallelogram::new(-p.center(), *p.generators())
            .unwrap_or_else(|_| Parallelogram::from_box(&self.robot_offset_box()))
    }
}

/// The exact support function of an annular sector `M_L` (4.24): for a direction `d`, the
/// interval `[min, max]` of `d . q` over `q in M_L`, rounded outward. `d . q = r |d| cos(phi -
/// psi)` is linear in the radius and unimodal in the angle, so the extremes are at the four
/// corners, or on the outer arc at `psi` (resp. `psi + pi`) when that direction is inside the
/// angular range. Exact (up to rounding) for every half-angle, the whole corona included.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectorSupport {
    sector: AnnularSector,
    inner: f64,
    outer: f64,
    /// The bearing direction.
    u: Vector2<f64>,
    cos_half: f64,
    /// The directions of the two bounding rays.
    ends: [Vector2<f64>; 2],
    /// Absolute margin per unit of `|d|_1` (cos/sin and bearing rounding).
    pad: f64,
}

impl SectorSupport {
    /// The sector.
    pub fn sector(&self) -> &AnnularSector {
        &self.sector
    }

    /// The bearing direction `u = (cos T, sin T)`.
    pub fn direction(&self) -> Vector2<f64> {
        self.u
    }

    /// `[min, max]` of `d . q` over the sector, rounded outward.
    ///
    /// `|d|` is `sqrt(d.x^2 + d.y^2)` (relative error at most 2.5u, inside the `gamma(8)`
    /// slack below) when the squares neither overflow nor lose precision to underflow, and
    /// libm's `hypot` otherwise: the SLAM strips are unit directions, where `hypot` was 10% of
    /// the parallelogram step.
    #[inline]
    pub fn interval(&self, d: &Vector2<f64>) -> (f64, f64) {
        let n2 = d.x * d.x + d.y * d.y;
        let norm = if (1e-280..=1e280).contains(&n2) {
            n2.sqrt()
        } else {
            d.x.hypot(d.y)
        };
        let du = d.dot(&self.u);
        let mut hi = f64::NEG_INFINITY;
        let mut lo = f64::INFINITY;
        for e in &self.ends {
            let c = d.dot(e);
            for r in [self.inner, self.outer] {
                hi = hi.max(r * c);
                lo = lo.min(r * c);
            }
        }
        // Inside the angular range when the angle between d (or -d) and u is at most the
        // half-angle; a wrong answer at the boundary costs a second-order term, inside `pad`.
        if du >= norm * self.cos_half {
            hi = hi.max(self.outer * norm);
        }
        if -du >= norm * self.cos_half {
            lo = lo.min(-self.outer * norm);
        }
        let slack = self.pad * (d.x.abs() + d.y.abs()) + gamma(8) * self.outer * norm;
        (lo - slack, hi + slack)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn samples(s: &AnnularSector, k: usize) -> Vec<Vector2<f64>> {
        let mut out = Vec::new();
        for i in 0..=k {
            let r = s.inner + (s.outer - s.inner) * i as f64 / k as f64;
            for j in 0..=k {
                let a = s.bearing - s.half_angle + 2.0 * s.half_angle * j as f64 / k as f64;
                out.push(Vector2::new(r * a.cos(), r * a.sin()));
            }
        }
        out
    }

    /// Sectors `(range, eps_range, bearing, eps_bearing)`: thin and thick, at pi, clipped at
    /// the origin, wider than pi/2, the whole corona, a point, a far landmark on an axis.
    const CASES: [(f64, f64, f64, f64); 7] = [
        (5.0, 0.5, 0.3, 0.1),
        (5.0, 0.5, PI, 0.2),
        (5.0, 6.0, -3.0, 0.5),
        (2.0, 0.1, 1.0, 2.5),
        (2.0, 0.0, 0.0, 0.0),
        (3.0, 1.0, 0.7, 4.0),
        (40.0, 1.6, -FRAC_PI_2, 0.02),
    ];

    #[test]
    fn box_contains_and_is_tight() {
        for &(d, ed, t, et) in &CASES {
            let s = AnnularSector::new(d, ed, t, et).unwrap();
            let b = s.landmark_offset_box();
            let pts = samples(&s, 150);
            let (mut lo, mut hi) = (
                Vector2::repeat(f64::INFINITY),
                Vector2::repeat(-f64::INFINITY),
            );
            for p in &pts {
                assert!(b.contains(p), "{p:?} outside {b:?}");
                assert!(s.contains(p));
                lo = lo.inf(p);
                hi = hi.sup(p);
            }
            let grid = 2.0 * s.outer * (PI / 150.0) + 1e-12;
            assert!((b.lower() - lo).amax() <= grid && (hi - b.upper()).amax() <= grid);
            let r = s.robot_offset_box();
            assert!(pts.iter().all(|p| r.contains(&-p)));
            let p = s.landmark_offset_parallelogram();
            assert!(pts.iter().all(|q| p.contains(q)));
            let m = s.robot_offset_parallelogram();
            assert!(pts.iter().all(|q| m.contains(&-q)));
        }
    }

    /// The one-`sin_cos` forms (angle-sum ray directions) contain the sector and agree with
    /// the two-`sin_cos` forms to a few ulps of the radius.
    #[test]
    fn shared_half_angle_forms_contain_the_sector() {
        for &(d, ed, t, et) in &CASES {
            let s = AnnularSector::new(d, ed, t, et).unwrap();
            let half = s.half_angle().sin_cos();
            let (b, bw) = (s.landmark_offset_box(), s.landmark_offset_box_with(half));
            let pts = samples(&s, 150);
            assert!(pts.iter().all(|p| bw.contains(p)));
            let tol = 1e-14 * s.outer_radius();
            assert!((b.lower() - bw.lower()).amax() <= tol);
            assert!((b.upper() - bw.upper()).amax() <= tol);
            let (sp, sw) = (s.support(), s.support_with(half));
            for k in 0..64 {
                let a = k as f64 * PI / 32.0;
                let dir = Vector2::new(a.cos(), a.sin());
                let (lo, hi) = sw.interval(&dir);
                assert!(pts.iter().all(|p| (lo..=hi).contains(&dir.dot(p))));
                let (lo0, hi0) = sp.interval(&dir);
                assert!((lo - lo0).abs() <= tol && (hi - hi0).abs() <= tol);
            }
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(AnnularSector::new(f64::NAN, 0.1, 0.0, 0.1).is_err());
        assert!(AnnularSector::new(1.0, -0.1, 0.0, 0.1).is_err());
        assert!(AnnularSector::new(1.0, 0.1, 0.0, -0.1).is_err());
        assert!(matches!(
            AnnularSector::new(-1.0, 0.5, 0.0, 0.1),
            Err(Error::Empty { .. })
        ));
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
    }
}
