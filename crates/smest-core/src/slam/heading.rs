//! The heading state of SE(2) set-membership SLAM: an interval on the real
//! line (not wrapped; relative to the start heading), its time update, the exact enclosure of
//! a body-frame displacement box rotated by every heading of the interval, and the heading
//! constraint of a robot-frame bearing to an uncertain landmark (SPEC 4, (3.32), with the
//! landmark a set).

use nalgebra::Vector2;

use super::contract::{box_from_bounds, down, up};
use crate::check::finite_scalar;
use crate::rounding::gamma;
use crate::sector::direction_spread;
use crate::{Box2, Error, Result};

use std::f64::consts::TAU;

/// A closed heading interval `[lower, upper]` on the real line (radians, relative to the start
/// heading, never wrapped: `lower <= upper`; a width of `2 pi` or more means the direction is
/// unknown). The true heading `theta` is in it, as a real number that accumulates the turns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingInterval {
    lower: f64,
    upper: f64,
}

impl HeadingInterval {
    /// `[lower, upper]` (finite, `lower <= upper`).
    pub fn new(lower: f64, upper: f64) -> Result<Self> {
        finite_scalar(lower, "heading lower")?;
        finite_scalar(upper, "heading upper")?;
        if lower > upper {
            return Err(Error::Invalid(format!(
                "heading: lower ({lower}) must not exceed upper ({upper})"
            )));
        }
        Ok(HeadingInterval { lower, upper })
    }

    /// The exact heading `h` (e.g. the start heading 0).
    pub fn point(h: f64) -> Result<Self> {
        Self::new(h, h)
    }

    /// Lower end.
    pub fn lower(&self) -> f64 {
        self.lower
    }

    /// Upper end.
    pub fn upper(&self) -> f64 {
        self.upper
    }

    /// Midpoint (the nominal heading).
    pub fn center(&self) -> f64 {
        0.5 * self.lower + 0.5 * self.upper
    }

    /// Width `upper - lower`.
    pub fn width(&self) -> f64 {
        self.upper - self.lower
    }

    /// A half-width `a` such that `[center - a, center + a]` contains the interval (rounded up).
    pub fn half_width(&self) -> f64 {
        let c = self.center();
        up((self.upper - c).max(c - self.lower))
    }

    /// Whether `theta` (on the line, not taken mod 2 pi) is inside, up to a few ulps.
    pub fn contains(&self, theta: f64) -> bool {
        let tol = gamma(8) * (1.0 + theta.abs());
        theta >= self.lower - tol && theta <= self.upper + tol
    }

    /// Time update: `[lower + turn - eps, upper + turn + eps]`, rounded outward.
    pub(crate) fn turned(&self, turn: f64, eps: f64) -> Result<Self> {
        let lo = down(down(self.lower + turn) - eps);
        let hi = up(up(self.upper + turn) + eps);
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(Error::Overflow { what: "heading" });
        }
        Ok(HeadingInterval {
            lower: lo,
            upper: hi,
        })
    }

    /// The interval widened by `d >= 0` on both sides (recovery), rounded outward.
    pub(crate) fn inflated(&self, d: f64) -> Self {
        HeadingInterval {
            lower: down(self.lower - d),
            upper: up(self.upper + d),
        }
    }

    /// The hull of `self ∩ ⋃_k [lo + 2 pi k, hi + 2 pi k]`: the headings of `self` whose
    /// direction is in the circular interval `[lo, hi]` (`lo <= hi`, given mod 2 pi). Exact up
    /// to outward rounding; every shift meeting `self` is taken, so the result stays sound when
    /// `self` is wider than `2 pi - (hi - lo)`. `None` when no shift meets `self`.
    pub(crate) fn intersect_circular(&self, lo: f64, hi: f64) -> Option<Self> {
        if hi - lo >= TAU {
            return Some(*self);
        }
        let k_min = ((self.lower - hi) / TAU).ceil() - 1.0;
        let k_max = ((self.upper - lo) / TAU).floor() + 1.0;
        // The first and last shifts that meet `self` (a margin of one shift above absorbs
        // the rounding of the divisions; each candidate is tested).
        let shift = |k: f64| {
            let s = TAU * k;
            let e = gamma(4) * s.abs();
            (down(lo + s) - e, up(hi + s) + e)
        };
        let mut first = None;
        let mut k = k_min;
        while k <= k_max {
            let (a, b) = shift(k);
            if b >= self.lower && a <= self.upper {
                first = Some(a);
                break;
            }
            k += 1.0;
        }
        let a = first?;
        let mut k = k_max;
        let mut last = None;
        while k >= k_min {
            let (a2, b2) = shift(k);
            if b2 >= self.lower && a2 <= self.upper {
                last = Some(b2);
                break;
            }
            k -= 1.0;
        }
        let b = last?;
        Some(HeadingInterval {
            lower: self.lower.max(a),
            upper: self.upper.min(b),
        })
    }

    /// Whether the direction `theta` (taken mod 2 pi) is inside: some `theta + 2 pi k` is in
    /// the interval, up to a few ulps. The guarantee of [`super::PoseSlam::heading`].
    pub fn contains_direction(&self, theta: f64) -> bool {
        if self.width() >= TAU {
            return true;
        }
        let k = ((self.center() - theta) / TAU).round();
        [k - 1.0, k, k + 1.0]
            .iter()
            .any(|&kk| self.contains(theta + TAU * kk))
    }

    /// The smallest interval holding every direction of `self` (mod 2 pi) that lies in the
    /// circular interval `[lo, hi]` (`lo <= hi`, mod 2 pi), as one interval on the line, or
    /// `None` when there is none: the heading correction once the number of turns is
    /// irrelevant (direction semantics, [`HeadingInterval::contains_direction`]).
    ///
    /// - `self` of width `2 pi` or more holds every direction: the result is `[lo, hi]` itself,
    ///   shifted by the multiple of `2 pi` that brings it nearest `self`'s centre. This is how
    ///   a lost heading is recovered.
    /// - Otherwise the pieces of `self` meeting a shift of `[lo, hi]` are at most two; with
    ///   two, `[lower, b1]` and `[a2, upper]`, the directions they hold are covered either by
    ///   their hull (the [`HeadingInterval::intersect_circular`] result) or by the arc from
    ///   `a2` to `b1 + 2 pi` across the gap `(upper, lower + 2 pi)` of directions not in
    ///   `self`; the shorter is returned. Rounded outward.
    pub(crate) fn intersect_direction(&self, lo: f64, hi: f64) -> Option<Self> {
        if hi - lo >= TAU {
            return Some(*self);
        }
        if self.width() >= TAU {
            let k = ((self.center() - (0.5 * lo + 0.5 * hi)) / TAU).round();
            let s = TAU * k;
            let e = gamma(4) * s.abs();
            return Some(HeadingInterval {
                lower: down(lo + s) - e,
                upper: up(hi + s) + e,
            });
        }
        let hull = self.intersect_circular(lo, hi)?;
        // Two pieces: the shift of [lo, hi] holding `self.lower` and the next one.
        let k = ((self.lower - lo) / TAU).floor();
        for kk in [k - 1.0, k, k + 1.0] {
            let s = TAU * kk;
            let e = gamma(4) * s.abs();
            let (a1, b1) = (down(lo + s) - e, up(hi + s) + e);
            let s2 = TAU * (kk + 1.0);
            let e2 = gamma(4) * s2.abs();
            let a2 = down(lo + s2) - e2;
            if a1 <= self.lower && b1 >= self.lower && a2 <= self.upper && b1 < a2 {
                // pieces [lower, b1] and [a2, upper]; the arc [a2, b1 + 2 pi]
                let arc_hi = up(b1 + TAU) + gamma(4) * (b1.abs() + TAU);
                if arc_hi - a2 < hull.width() {
                    return Some(HeadingInterval {
                        lower: a2,
                        upper: arc_hi,
                    });
                }
                break;
            }
        }
        Some(hull)
    }

    /// The intersection with another interval on the line, `None` when empty.
    pub(crate) fn intersect(&self, other: &Self) -> Option<Self> {
        let lo = self.lower.max(other.lower);
        let hi = self.upper.min(other.upper);
        (lo <= hi).then_some(HeadingInterval {
            lower: lo,
            upper: hi,
        })
    }

    pub(crate) fn from_bounds_unchecked(lower: f64, upper: f64) -> Self {
        HeadingInterval { lower, upper }
    }
}

/// The exact bounding box of `{ R(theta) d : theta in h, d in D }` (a body-frame displacement
/// box rotated by every heading of the interval), rounded outward.
///
/// For a fixed `theta` a coordinate of `R(theta) d` is linear in `d`, so its extremes over the
/// box are at a corner `c`; over `theta` the corner traces the arc `|c| (cos, sin)(theta +
/// atan2(c_y, c_x))`, whose coordinate extremes are at the arc ends and where the arc crosses
/// an axis direction (angles `theta + phi_c` equal to a multiple of `pi / 2` inside the
/// interval). The bounding box of these at most 4 x 6 points is exact; an interval of width
/// `2 pi` or more gives the whole circles. Cost: 4 atan2 and at most 4 sin/cos pairs.
pub fn rotated_box_hull(d: &Box2, h: &HeadingInterval) -> Box2 {
    use std::f64::consts::FRAC_PI_2;
    let (dlo, dhi) = (d.lower(), d.upper());
    let mut lo = Vector2::repeat(f64::INFINITY);
    let mut hi = -lo;
    let mut add = |p: Vector2<f64>| {
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    };
    let full = h.width() >= TAU;
    let atol = gamma(16) * (1.0 + h.lower.abs() + h.upper.abs());
    let (s0, c0) = h.lower.sin_cos();
    let (s1, c1) = h.upper.sin_cos();
    let mut radius = 0.0f64;
    for c in [
        Vector2::new(dlo.x, dlo.y),
        Vector2::new(dhi.x, dlo.y),
        Vector2::new(dhi.x, dhi.y),
        Vector2::new(dlo.x, dhi.y),
    ] {
        let r = c.x.hypot(c.y);
        radius = radius.max(r);
        // Arc ends R(lower) c and R(upper) c.
        add(Vector2::new(c0 * c.x - s0 * c.y, s0 * c.x + c0 * c.y));
        add(Vector2::new(c1 * c.x - s1 * c.y, s1 * c.x + c1 * c.y));
        if r == 0.0 {
            continue;
        }
        let phi = c.y.atan2(c.x);
        // Arc angles alpha in [lower + phi, upper + phi]; axis crossings at alpha = j pi / 2.
        let (a0, a1) = (h.lower + phi - atol, h.upper + phi + atol);
        for (j, dir) in [
            (0.0, Vector2::new(1.0, 0.0)),
            (1.0, Vector2::new(0.0, 1.0)),
            (2.0, Vector2::new(-1.0, 0.0)),
            (3.0, Vector2::new(0.0, -1.0)),
        ] {
            let target = j * FRAC_PI_2;
            // Some target + 2 pi k in [a0, a1]: k = ceil((a0 - target) / 2 pi), give or take
            // the rounding of the division.
            let k = ((a0 - target) / TAU).ceil();
            let hit = full
                || [k - 1.0, k, k + 1.0].iter().any(|&kk| {
                    let v = target + TAU * kk;
                    v >= a0 && v <= a1
                });
            if hit {
                add(dir * r);
            }
        }
    }
    // sin/cos of the (possibly large, unwrapped) ends and the products: a few ulps of radius.
    let pad = gamma(32) * radius + f64::MIN_POSITIVE;
    box_from_bounds(lo.add_scalar(-pad), hi.add_scalar(pad))
}

/// The heading constraint of one robot-frame bearing `b ± eps` to a landmark, from the offsets
/// `points` (points of the difference set `L - P` whose convex hull contains it, e.g. the 4
/// corners of the box `L - P`, or the 16 vertex differences of two parallelograms).
///
/// The direction of the true offset `l - p` is `theta + b + v`, `|v| <= eps`, so `theta` is in
/// `[phi_min - b - eps, phi_max - b + eps]` (mod 2 pi), `phi` ranging over the directions of
/// the hull. When every point lies within an angular range narrower than pi (measured from
/// the first point) the hull lies in a cone of that aperture that excludes the origin, and
/// its directions are exactly that range (attained at the points). Otherwise (the hull may
/// contain the origin, or a point is 0) the bearing says nothing: `None`. Returns `(lo, hi)`
/// with `lo <= hi`, to be read mod 2 pi; rounded outward.
pub(crate) fn bearing_heading(
    points: &[Vector2<f64>],
    magnitude: f64,
    b: f64,
    eps: f64,
) -> Option<(f64, f64)> {
    let first = points.first()?;
    if first.x == 0.0 && first.y == 0.0 {
        return None;
    }
    let reference = first.y.atan2(first.x);
    // The offsets carry a few ulps of `magnitude` (the differences of the sets' corners).
    let offsets = points.iter().map(|p| (*p, magnitude));
    let (dmin, dmax, tol) = direction_spread(offsets, reference, (0.0, 0.0))?;
    if dmax - dmin >= std::f64::consts::PI - 2.0 * tol {
        return None;
    }
    let pad = tol + gamma(16) * (1.0 + reference.abs() + b.abs() + eps);
    let lo = reference + dmin - b - eps - pad;
    let hi = reference + dmax - b + eps + pad;
    Some((down(lo), up(hi)))
}

/// The heading constraint of two landmarks seen in the same step, independent of the robot
/// position (the rigid-transform form of the visual angle, SPEC 3): the world offset `l2 - l1`
/// between the landmarks is the robot-frame offset `m2 - m1` between the measured points
/// turned by the heading, `l2 - l1 = R(theta) (m2 - m1)`, so `theta` is in
/// `directions(L2 - L1) - directions(M2 - M1)` (mod 2 pi). `world` are points of `L2 - L1`
/// whose convex hull contains it, `body` points of `M2 - M1` likewise (e.g. the 16 vertex
/// differences of the two sectors' enclosing rectangles, Proposition 4.3), each with the
/// magnitude of its coordinates (for rounding). Exact for the two hulls; `None` when either
/// hull may contain the origin (no constraint). Returns `(lo, hi)`, `lo <= hi`, read mod 2 pi,
/// rounded outward.
pub(crate) fn pair_heading(
    world: &[Vector2<f64>],
    world_magnitude: f64,
    body: &[Vector2<f64>],
    body_magnitude: f64,
) -> Option<(f64, f64)> {
    let (wlo, whi) = bearing_heading(world, world_magnitude, 0.0, 0.0)?;
    let (blo, bhi) = bearing_heading(body, body_magnitude, 0.0, 0.0)?;
    Some((down(wlo - bhi), up(whi - blo)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn rotated_hull_contains_samples_and_is_tight() {
        for &(c, e, lo, hi) in &[
            ([1.0, 0.2], [0.1, 0.05], -0.3, 0.4),
            ([0.0, 0.0], [0.1, 0.1], 0.0, 0.0),
            ([2.0, -1.0], [0.0, 0.3], 5.0, 9.0),
            ([0.5, 0.5], [0.2, 0.1], -20.0, -18.5),
            ([1.0, 0.0], [0.5, 0.5], 0.0, 7.0),
        ] {
            let d = Box2::from_center(Vector2::new(c[0], c[1]), Vector2::new(e[0], e[1])).unwrap();
            let h = HeadingInterval::new(lo, hi).unwrap();
            let b = rotated_box_hull(&d, &h);
            let (mut slo, mut shi) = (
                Vector2::repeat(f64::INFINITY),
                Vector2::repeat(-f64::INFINITY),
            );
            let n = 60;
            for i in 0..=n {
                let th = lo + (hi - lo) * i as f64 / n as f64;
                let (s, co) = th.sin_cos();
                for jx in 0..=4 {
                    for jy in 0..=4 {
                        let dx = c[0] - e[0] + 2.0 * e[0] * jx as f64 / 4.0;
                        let dy = c[1] - e[1] + 2.0 * e[1] * jy as f64 / 4.0;
                        let p = Vector2::new(co * dx - s * dy, s * dx + co * dy);
                        assert!(b.contains(&p), "{p:?} not in {b:?}");
                        slo = slo.inf(&p);
                        shi = shi.sup(&p);
                    }
                }
            }
            let r = (c[0].abs() + e[0]).hypot(c[1].abs() + e[1]);
            let grid = r * (1.0 - (PI / n as f64).cos()) * 4.0 + 1e-12;
            assert!((slo - b.lower()).amax() <= grid && (b.upper() - shi).amax() <= grid);
        }
    }

    #[test]
    fn circular_intersection_takes_every_shift() {
        let h = HeadingInterval::new(0.0, 7.0).unwrap();
        let r = h.intersect_circular(0.5, 0.7).unwrap();
        assert!(r.contains(0.6) && r.contains(0.6 + TAU));
        let h = HeadingInterval::new(6.0, 6.5).unwrap();
        let r = h.intersect_circular(-0.1, 0.1).unwrap();
        assert!(r.contains(TAU) && r.width() < 0.21);
        assert!(HeadingInterval::new(1.0, 2.0)
            .unwrap()
            .intersect_circular(3.0, 4.0)
            .is_none());
        let r = HeadingInterval::new(-40.0, -39.0)
            .unwrap()
            .intersect_circular(-39.5 + 6.0 * TAU, -39.4 + 6.0 * TAU)
            .unwrap();
        assert!(r.contains(-39.45) && r.width() < 0.11);
    }

    #[test]
    fn direction_intersection_recovers_and_keeps_directions() {
        // Wider than 2 pi: the constraint itself, next to the centre.
        let h = HeadingInterval::new(-1.0, 9.0).unwrap();
        let r = h.intersect_direction(0.5, 0.7).unwrap();
        assert!(r.width() < 0.21 && r.contains_direction(0.6) && r.contains_direction(0.6 + TAU));
        assert!(!r.contains_direction(2.0));
        // Two pieces [0, 0.5] and [2 pi - 0.5, 6]: the arc across 2 pi, not the hull [0, 6].
        let h = HeadingInterval::new(0.0, 6.0).unwrap();
        let r = h.intersect_direction(-0.5, 0.5).unwrap();
        assert!(r.width() < 1.01, "{r:?}");
        for t in [0.0, 0.25, 0.5, TAU - 0.5, 6.0] {
            assert!(r.contains_direction(t), "{t} not in {r:?}");
        }
        assert!(!r.contains_direction(3.0));
        // One piece: the hull, inside the interval.
        let r = HeadingInterval::new(1.0, 2.0)
            .unwrap()
            .intersect_direction(1.5, 4.0)
            .unwrap();
        assert!(r.lower() >= 1.5 - 1e-12 && r.upper() <= 2.0);
        assert!(HeadingInterval::new(1.0, 2.0)
            .unwrap()
            .intersect_direction(3.0, 4.0)
            .is_none());
    }
}
