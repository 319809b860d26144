//! Exact contraction of a range-and-bearing measurement on a robot box and a landmark box
//! (the candidate-point method of SPEC 3.2 applied to the annular sectors of
//! SPEC 5, (4.24)).
//!
//! With `P` the robot box, `L` the landmark box and `S` the annular sector `M_L` (the offset
//! `q = l - p` lies in `S`), the feasible pairs are `F = {(p, l) in P x L : l - p in S}`.
//! They are coupled only through `q`: `(p, l)` is feasible iff `q = l - p` lies in
//! `Q = S ∩ (L - P)` (`L - P` is the box `[L.lo - P.hi, L.hi - P.lo]`), `p in P ∩ (L - q)` and
//! `l = p + q`. For a fixed `q in Q` the feasible `p` form the non-empty box `P ∩ (L - q)`, so
//! per axis `min p_x = max(P.lo_x, L.lo_x - max_Q q_x)` and `max p_x = min(P.hi_x, L.hi_x -
//! min_Q q_x)`: the bounding box of the feasible robot positions is exactly
//! `P ∩ (L - hull(Q))`, and that of the feasible landmark positions `L ∩ (P + hull(Q))`, where
//! `hull(Q)` is the bounding box of `Q` ([`sector_box_hull`]). Both never exceed the Table
//! 4.1 result `P ∩ (L + B{M_R})` (`hull(Q) ⊂ B{S}`).

use nalgebra::Vector2;

use crate::rounding::gamma;
use crate::{wrap_angle, AnnularSector, Box2, Error, Result};

/// A box from its corners, rounded outward (centre and half-widths recomputed in floating
/// point: the half-width is padded so that `[lo, hi]` stays inside). `lo <= hi` is assumed.
pub(crate) fn box_from_bounds(lo: Vector2<f64>, hi: Vector2<f64>) -> Box2 {
    let c = lo * 0.5 + hi * 0.5;
    let h = Vector2::new((hi.x - c.x).max(c.x - lo.x), (hi.y - c.y).max(c.y - lo.y));
    let pad = (c.abs() + h) * gamma(2);
    Box2::from_parts(c, h + pad)
}

/// `|q|` by a square root when the squares neither overflow nor underflow (a few ulps, covered
/// by the tolerances of the callers), `hypot` otherwise (glibc's `hypot` is several times
/// slower).
#[inline]
pub(crate) fn norm(x: f64, y: f64) -> f64 {
    let s = x * x + y * y;
    if s.is_finite() && s > 1e-290 {
        s.sqrt()
    } else {
        x.hypot(y)
    }
}

/// `x` rounded down by a few ulps (and at least the smallest normal), for outward rounding.
#[inline]
pub(crate) fn down(x: f64) -> f64 {
    x - (x.abs() * gamma(2) + f64::MIN_POSITIVE)
}

/// `x` rounded up by a few ulps (and at least the smallest normal).
#[inline]
pub(crate) fn up(x: f64) -> f64 {
    x + (x.abs() * gamma(2) + f64::MIN_POSITIVE)
}

/// The exact bounding box of `S ∩ B` for an annular sector `S` and a box `B`, or `None` when
/// the intersection is empty (up to rounding: `None` is returned only when no point within a
/// few ulps of both sets exists).
///
/// Candidate-point method (SPEC 3.2, Lemma 3.2 transposed to sectors): the extremes of a
/// coordinate over the compact set `S ∩ B` are on its boundary, made of pieces of the box
/// edges, of the two arcs and of the two rays; on each piece they are at a piece end or at an
/// arc point of horizontal or vertical tangent. The candidates are therefore: the box
/// vertices inside `S`; the intersections of the box edges with both arcs and with both rays;
/// the arc points at the axis directions inside the angular range and inside `B`; the sector
/// corners inside `B`. Membership is tested with an outward tolerance of a few ulps (a kept
/// near-member loosens the result by that much at most), the result is padded by the
/// rounding of the candidates and clipped to `B` (exact: `S ∩ B ⊂ B`). A whole corona
/// (half-angle pi) has no rays and no corners. Cost: at most 36 candidates, 4 sin/cos pairs,
/// no allocation.
pub fn sector_box_hull(s: &AnnularSector, b: &Box2) -> Option<Box2> {
    use std::f64::consts::{FRAC_PI_2, PI};
    let (blo, bhi) = (b.lower(), b.upper());
    let (r0, r1) = (s.inner_radius(), s.outer_radius());
    let (t, a) = (s.bearing(), s.half_angle());
    let full = a >= PI;
    let scale = blo.abs().max() + bhi.abs().max() + r1;
    let tol = gamma(64) * scale + f64::MIN_POSITIVE;
    let atol = gamma(64) * (1.0 + t.abs() + a);
    let in_box = |q: &Vector2<f64>| {
        q.x >= blo.x - tol && q.x <= bhi.x + tol && q.y >= blo.y - tol && q.y <= bhi.y + tol
    };
    // Angular membership without atan2: with u the bearing direction, the angle between q
    // and u is at most a iff (a <= pi/2) q.u >= 0 and |u x q| <= |q| sin a, or (a > pi/2)
    // q.u >= 0 or |u x q| >= |q| sin a; tested with an outward slack of `atol` in angle.
    let (su, cu) = t.sin_cos();
    let sa = a.sin();
    let in_angle = |q: &Vector2<f64>| {
        if full {
            return true;
        }
        let r = norm(q.x, q.y);
        if r <= tol {
            return true;
        }
        let dot = cu * q.x + su * q.y;
        let cross = (cu * q.y - su * q.x).abs();
        let slack = r * (atol + gamma(8)) + tol;
        if a <= FRAC_PI_2 {
            dot >= -slack && cross <= r * sa + slack
        } else {
            dot >= 0.0 || cross >= r * sa - slack
        }
    };
    let in_sector = |q: &Vector2<f64>| {
        let r = norm(q.x, q.y);
        r >= r0 - tol && r <= r1 + tol && in_angle(q)
    };
    let mut lo = Vector2::repeat(f64::INFINITY);
    let mut hi = Vector2::repeat(f64::NEG_INFINITY);
    let mut add = |q: Vector2<f64>| {
        lo = lo.inf(&q);
        hi = hi.sup(&q);
    };
    // 1. Box vertices inside S.
    for v in [
        Vector2::new(blo.x, blo.y),
        Vector2::new(bhi.x, blo.y),
        Vector2::new(bhi.x, bhi.y),
        Vector2::new(blo.x, bhi.y),
    ] {
        if in_sector(&v) {
            add(v);
        }
    }
    // 2. Box edges with both arcs (x = c or y = c against the circle of radius r).
    for r in [r0, r1] {
        if r <= 0.0 {
            continue; // the inner "arc" is the apex, a corner (5.)
        }
        for (axis, c, lo_o, hi_o) in [
            (0usize, blo.x, blo.y, bhi.y),
            (0, bhi.x, blo.y, bhi.y),
            (1, blo.y, blo.x, bhi.x),
            (1, bhi.y, blo.x, bhi.x),
        ] {
            let disc = r * r - c * c;
            if disc < -gamma(8) * (r * r + c * c) {
                continue;
            }
            let w = disc.max(0.0).sqrt();
            for o in [-w, w] {
                if o < lo_o - tol || o > hi_o + tol {
                    continue;
                }
                let q = if axis == 0 {
                    Vector2::new(c, o)
                } else {
                    Vector2::new(o, c)
                };
                if in_angle(&q) {
                    add(q);
                }
            }
        }
    }
    // 3. and 5. Rays: their intersections with the box edges, and the sector corners.
    if !full {
        for ang in [t - a, t + a] {
            let (sn, cs) = ang.sin_cos();
            let u = Vector2::new(cs, sn);
            for r in [r0, r1] {
                let q = u * r;
                if in_box(&q) {
                    add(q);
                }
            }
            for (axis, c) in [(0usize, blo.x), (0, bhi.x), (1, blo.y), (1, bhi.y)] {
                let ui = u[axis];
                if ui == 0.0 {
                    continue;
                }
                let len = c / ui;
                if len < r0 - tol || len > r1 + tol {
                    continue;
                }
                let mut q = u * len;
                q[axis] = c;
                if in_box(&q) {
                    add(q);
                }
            }
        }
    }
    // 4. Arc points at the axis directions.
    for r in [r0, r1] {
        for (phi, dir) in [
            (0.0, Vector2::new(1.0, 0.0)),
            (FRAC_PI_2, Vector2::new(0.0, 1.0)),
            (PI, Vector2::new(-1.0, 0.0)),
            (-FRAC_PI_2, Vector2::new(0.0, -1.0)),
        ] {
            if !full && wrap_angle(phi - t).abs() > a + atol {
                continue;
            }
            let q = dir * r;
            if in_box(&q) {
                add(q);
            }
        }
    }
    if lo.x > hi.x {
        return None;
    }
    // Candidates carry a few ulps of `scale` of error (sin/cos, sqrt, the division).
    let pad = tol;
    let lo = Vector2::new((lo.x - pad).max(blo.x), (lo.y - pad).max(blo.y));
    let hi = Vector2::new((hi.x + pad).min(bhi.x), (hi.y + pad).min(bhi.y));
    Some(box_from_bounds(lo, hi.sup(&lo)))
}

/// Whether the whole box `d` lies inside the annular sector `s`, with an inward margin of a
/// few ulps (`false` when in doubt, and always for a half-angle in (pi/2, pi), where the
/// angular range is not convex). When `d` is the difference box `L - P` this proves that the
/// measurement cannot cut: `hull(S ∩ d) = d`, so [`contract_pair`] gives back `P` and `L`;
/// it stays true while `P`, `L` and `S` only shrink. The outer disk and a convex angular
/// range hold the box iff they hold its 4 vertices; the inner disk misses it iff its point
/// nearest to the origin is outside. First a necessary condition without trigonometry: the
/// chord of `d` through its centre along the radial direction, at least its smaller side
/// long, lies in one radial piece of S, at most `r1 - r0` long (unless S is a whole disc).
/// Squares only (no square root); one sin/cos pair and a cos. Cost: about 30 ns, a few ns
/// when the box is wider than the ring.
pub fn sector_contains_box(s: &AnnularSector, d: &Box2) -> bool {
    use std::f64::consts::{FRAC_PI_2, PI};
    let (r0, r1) = (s.inner_radius(), s.outer_radius());
    let (t, a) = (s.bearing(), s.half_angle());
    if wider_than_ring(s, d.half_widths()) {
        return false;
    }
    let (lo, hi) = (d.lower(), d.upper());
    let corners = [
        Vector2::new(lo.x, lo.y),
        Vector2::new(hi.x, lo.y),
        Vector2::new(hi.x, hi.y),
        Vector2::new(lo.x, hi.y),
    ];
    // Squares of sums of 2 products: relative error below gamma(3); margins of gamma(8).
    // Squares that overflow or fall below TINY2 (subnormal range) decide nothing: false.
    const TINY2: f64 = 1e-280;
    let outer2 = r1 * r1 * (1.0 - gamma(8));
    if !outer2.is_finite() || corners.iter().any(|q| q.x * q.x + q.y * q.y > outer2) {
        return false;
    }
    if r0 > 0.0 && r0 * r0 < TINY2 {
        return false;
    }
    if r0 > 0.0 {
        let near = Vector2::new(0.0f64.clamp(lo.x, hi.x), 0.0f64.clamp(lo.y, hi.y));
        if near.x * near.x + near.y * near.y < r0 * r0 * (1.0 + gamma(8)) {
            return false;
        }
    }
    if a >= PI {
        return true;
    }
    if a > FRAC_PI_2 {
        return false;
    }
    // Angle between q and u = (cos t, sin t) at most a iff q.u >= |q| cos a (a <= pi/2):
    // with m bounding the rounding of q.u (u within an ulp or two of the unit vector) and cos
    // a rounded up, (q.u - m) >= 0 and (q.u - m)^2 >= |q|^2 cos^2 a, both with margins.
    let (su, cu) = t.sin_cos();
    let ca = a.cos() + gamma(4);
    corners.iter().all(|q| {
        let n2 = q.x * q.x + q.y * q.y;
        let m = gamma(8) * (q.x.abs() + q.y.abs()) + f64::MIN_POSITIVE;
        let dot = cu * q.x + su * q.y - m;
        n2 >= TINY2 && dot >= 0.0 && dot * dot >= n2 * (ca * ca) * (1.0 + gamma(8))
    })
}

/// The necessary condition of [`sector_contains_box`] on the half-widths `h` of a box: `true`
/// when its smaller side exceeds the radial thickness of the sector (the box is then not
/// inside; `false` decides nothing).
fn wider_than_ring(s: &AnnularSector, h: &Vector2<f64>) -> bool {
    let (r0, r1) = (s.inner_radius(), s.outer_radius());
    (s.half_angle() <= std::f64::consts::FRAC_PI_2 || r0 > 0.0) && 2.0 * h.min() > r1 - r0
}

/// Whether the measurement of sector `s` cannot cut the robot box `p` nor the landmark box
/// `l`: [`sector_contains_box`] on `L - P`, after the necessary condition on its half-widths
/// `h_P + h_L` (a few ns, no box built, when the boxes are wider than the ring).
pub(crate) fn cannot_cut(s: &AnnularSector, p: &Box2, l: &Box2) -> bool {
    !wider_than_ring(s, &(p.half_widths() + l.half_widths()))
        && sector_contains_box(s, &difference_box(p, l))
}

/// The box `L - P = [L.lo - P.hi, L.hi - P.lo]` of the offsets from `P` to `L`, rounded outward.
pub(crate) fn difference_box(p: &Box2, l: &Box2) -> Box2 {
    let (plo, phi, llo, lhi) = (p.lower(), p.upper(), l.lower(), l.upper());
    let lo = Vector2::new(down(llo.x - phi.x), down(llo.y - phi.y));
    let hi = Vector2::new(up(lhi.x - plo.x), up(lhi.y - plo.y));
    box_from_bounds(lo, hi)
}

/// Exact contraction of one range-and-bearing measurement (module documentation): returns
/// `(P ∩ (L - hull(Q)), L ∩ (P + hull(Q)))` with `Q = S ∩ (L - P)`, the exact bounding boxes of
/// the robot and landmark positions compatible with `p in P`, `l in L`, `l - p in S`, rounded
/// outward. [`Error::Empty`] when no such pair exists. O(1), no allocation.
pub fn contract_pair(p: &Box2, l: &Box2, s: &AnnularSector) -> Result<(Box2, Box2)> {
    let empty = || Error::Empty {
        measurement: None,
        step: None,
    };
    let q = sector_box_hull(s, &difference_box(p, l)).ok_or_else(empty)?;
    let (plo, phi, llo, lhi) = (p.lower(), p.upper(), l.lower(), l.upper());
    let (qlo, qhi) = (q.lower(), q.upper());
    let mut out = [Vector2::zeros(); 4];
    for i in 0..2 {
        // Robot: P ∩ (L - hull(Q)).
        out[0][i] = plo[i].max(down(llo[i] - qhi[i]));
        out[1][i] = phi[i].min(up(lhi[i] - qlo[i]));
        // Landmark: L ∩ (P + hull(Q)).
        out[2][i] = llo[i].max(down(plo[i] + qlo[i]));
        out[3][i] = lhi[i].min(up(phi[i] + qhi[i]));
    }
    for (lo, hi) in [(0, 1), (2, 3)] {
        for i in 0..2 {
            if out[lo][i] > out[hi][i] {
                // Non-empty in exact arithmetic whenever Q is; a crossing is rounding only.
                let tol = gamma(64) * (out[lo][i].abs() + out[hi][i].abs()) + f64::MIN_POSITIVE;
                if out[lo][i] - out[hi][i] > tol {
                    return Err(empty());
                }
                let (a, b) = (out[hi][i], out[lo][i]);
                out[lo][i] = a;
                out[hi][i] = b;
            }
        }
    }
    Ok((
        box_from_bounds(out[0], out[1]),
        box_from_bounds(out[2], out[3]),
    ))
}
