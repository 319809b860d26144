//! The exact contraction: `sector_box_hull` against a dense sampling of
//! the sector inside the box (containment and tightness), and `contract_pair` against a
//! brute-force feasibility grid (containment, tightness, never looser than Table 4.1);
//! `sector_contains_box` (the test that a measurement cannot cut) against sampling and
//! `contract_pair`, and the localization fixed point it shortens against a full pass.

mod common;

use common::config;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::nalgebra::Vector2;
use smest_core::slam::contract::{contract_pair, sector_box_hull, sector_contains_box};
use smest_core::slam::{
    HeadingInterval, OutlierPolicy, PoseSlam, PoseSlamOptions, RangeBearingBatch,
};
use smest_core::{AnnularSector, Box2};

fn random_box(rng: &mut StdRng, span: f64) -> Box2 {
    let c = Vector2::new(rng.random_range(-span..span), rng.random_range(-span..span));
    let h = if rng.random_bool(0.1) {
        Vector2::zeros()
    } else {
        Vector2::new(rng.random_range(0.0..span), rng.random_range(0.0..span))
    };
    Box2::from_center(c, h).unwrap()
}

fn random_sector(rng: &mut StdRng) -> AnnularSector {
    let d = rng.random_range(0.0..8.0);
    let ed = match rng.random_range(0..4) {
        0 => 0.0,
        1 => d + 1.0, // inner radius clipped at 0
        _ => rng.random_range(0.0..2.0),
    };
    let t = rng.random_range(-4.0..4.0);
    let et = match rng.random_range(0..5) {
        0 => 0.0,
        1 => rng.random_range(1.6..3.5),
        _ => rng.random_range(0.0..0.6),
    };
    AnnularSector::new(d, ed, t, et).unwrap()
}

/// Polar samples of the sector, boundary included.
fn sector_samples(s: &AnnularSector, n: usize) -> Vec<Vector2<f64>> {
    let (r0, r1, t, a) = (
        s.inner_radius(),
        s.outer_radius(),
        s.bearing(),
        s.half_angle(),
    );
    let mut out = Vec::with_capacity((n + 1) * (n + 1));
    for i in 0..=n {
        let r = r0 + (r1 - r0) * i as f64 / n as f64;
        for j in 0..=n {
            let ang = t - a + 2.0 * a * j as f64 / n as f64;
            out.push(Vector2::new(r * ang.cos(), r * ang.sin()));
        }
    }
    out
}

fn spacing(s: &AnnularSector, n: usize) -> f64 {
    let dr = (s.outer_radius() - s.inner_radius()) / n as f64;
    dr + s.outer_radius() * 2.0 * s.half_angle() / n as f64 + 1e-9
}

proptest! {
    #![proptest_config(config(200))]

    /// hull(S ∩ B) contains every sample of S inside B and is no wider than the samples by
    /// more than the sampling step (or the box is clipped through a region the samples miss).
    #[test]
    fn sector_box_hull_is_exact(seed in any::<u64>()) {
        let mut rng = StdRng::seed_from_u64(seed);
        let s = random_sector(&mut rng);
        let b = random_box(&mut rng, 6.0);
        let n = 160;
        let inside: Vec<_> = sector_samples(&s, n).into_iter().filter(|q| b.contains(q)).collect();
        match sector_box_hull(&s, &b) {
            None => prop_assert!(inside.is_empty(), "empty hull but {} samples inside", inside.len()),
            Some(h) => {
                for q in &inside {
                    prop_assert!(h.contains(q), "{q:?} outside {h:?}");
                }
                if !inside.is_empty() {
                    let (mut lo, mut hi) = (Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY));
                    for q in &inside {
                        lo = lo.inf(q);
                        hi = hi.sup(q);
                    }
                    // Box samples also belong to S ∩ B: use them as extra witnesses.
                    let g = 60;
                    let (bl, bu) = (b.lower(), b.upper());
                    for i in 0..=g {
                        for j in 0..=g {
                            let q = Vector2::new(
                                bl.x + (bu.x - bl.x) * i as f64 / g as f64,
                                bl.y + (bu.y - bl.y) * j as f64 / g as f64,
                            );
                            if s.contains(&q) {
                                lo = lo.inf(&q);
                                hi = hi.sup(&q);
                            }
                        }
                    }
                    // Fine samples along the box edges (the extremes on an edge).
                    let e = 2000;
                    for i in 0..=e {
                        let f = i as f64 / e as f64;
                        for q in [
                            Vector2::new(bl.x + (bu.x - bl.x) * f, bl.y),
                            Vector2::new(bl.x + (bu.x - bl.x) * f, bu.y),
                            Vector2::new(bl.x, bl.y + (bu.y - bl.y) * f),
                            Vector2::new(bu.x, bl.y + (bu.y - bl.y) * f),
                        ] {
                            if s.contains(&q) {
                                lo = lo.inf(&q);
                                hi = hi.sup(&q);
                            }
                        }
                    }
                    let tol = spacing(&s, n) + (bu - bl).amax() / e as f64;
                    prop_assert!((lo - h.lower()).max() <= tol && (h.upper() - hi).max() <= tol,
                        "hull {h:?} looser than samples [{lo:?}, {hi:?}] by more than {tol}");
                }
            }
        }
    }

    /// contract_pair keeps every feasible (p, l) pair, is within the sampling step of the
    /// feasible extremes, and never exceeds the Table 4.1 boxes.
    #[test]
    fn contract_pair_is_exact(seed in any::<u64>()) {
        let mut rng = StdRng::seed_from_u64(seed);
        let s = random_sector(&mut rng);
        let p = random_box(&mut rng, 3.0);
        // A landmark box near a feasible offset most of the time.
        let q0 = sector_samples(&s, 4)[rng.random_range(0..25)];
        let l = Box2::from_center(
            p.center() + q0 + Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)),
            Vector2::new(rng.random_range(0.0..2.0), rng.random_range(0.0..2.0)),
        ).unwrap();
        // Containment witnesses: sampled feasible pairs (p on a grid of P, q in S).
        let qs = sector_samples(&s, 24);
        let g = 12;
        let (pl, pu) = (p.lower(), p.upper());
        let mut pairs = Vec::new();
        for i in 0..=g {
            for j in 0..=g {
                let pp = Vector2::new(
                    pl.x + (pu.x - pl.x) * i as f64 / g as f64,
                    pl.y + (pu.y - pl.y) * j as f64 / g as f64,
                );
                for q in &qs {
                    if l.contains(&(pp + q)) {
                        pairs.push((pp, pp + q));
                    }
                }
            }
        }
        // Tightness oracle: for offsets q of S ∩ (L - P) (dense polar samples, plus fine
        // samples of the edges of L - P that lie in S), the feasible p form the box
        // P ∩ (L - q) and the feasible l the box L ∩ (P + q), computed exactly.
        let n = 200;
        let (dl, du) = (l.lower() - pu, l.upper() - pl);
        let mut offsets: Vec<Vector2<f64>> = sector_samples(&s, n);
        let e = 2000;
        for i in 0..=e {
            let f = i as f64 / e as f64;
            offsets.push(Vector2::new(dl.x + (du.x - dl.x) * f, dl.y));
            offsets.push(Vector2::new(dl.x + (du.x - dl.x) * f, du.y));
            offsets.push(Vector2::new(dl.x, dl.y + (du.y - dl.y) * f));
            offsets.push(Vector2::new(du.x, dl.y + (du.y - dl.y) * f));
        }
        let (mut lo, mut hi) = (Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY));
        let (mut llo, mut lhi) = (lo, hi);
        for q in &offsets {
            if !s.contains(q) {
                continue;
            }
            let a = pl.sup(&(l.lower() - q));
            let b = pu.inf(&(l.upper() - q));
            if a.x > b.x || a.y > b.y {
                continue;
            }
            lo = lo.inf(&a);
            hi = hi.sup(&b);
            llo = llo.inf(&(a + q));
            lhi = lhi.sup(&(b + q));
        }
        match contract_pair(&p, &l, &s) {
            Err(_) => prop_assert!(pairs.is_empty() && lo.x.is_infinite(), "empty but feasible pairs exist"),
            Ok((rp, rl)) => {
                for (pp, ll) in &pairs {
                    prop_assert!(rp.contains(pp) && rl.contains(ll), "feasible pair {pp:?} {ll:?} outside {rp:?} {rl:?}");
                }
                if lo.x.is_finite() {
                    let tol = 2.0 * spacing(&s, n) + (du - dl).amax() / e as f64 + 1e-9;
                    prop_assert!((lo - rp.lower()).max() <= tol && (rp.upper() - hi).max() <= tol,
                        "robot {rp:?} looser than feasible [{lo:?}, {hi:?}] by more than {tol}");
                    prop_assert!((llo - rl.lower()).max() <= tol && (rl.upper() - lhi).max() <= tol,
                        "landmark {rl:?} looser than feasible [{llo:?}, {lhi:?}] by more than {tol}");
                }
                // Never looser than Table 4.1: P ∩ (L + B{M_R}) and L ∩ (P + B{M_L}).
                let t41p = p.intersect(&l.minkowski_sum(&s.robot_offset_box()).unwrap());
                let t41l = l.intersect(&p.minkowski_sum(&s.landmark_offset_box()).unwrap());
                let slack = 1e-9 * (1.0 + s.outer_radius() + p.center().amax().abs() + l.center().amax().abs());
                if let Ok(t) = t41p {
                    prop_assert!((t.lower() - rp.lower()).max() <= slack && (rp.upper() - t.upper()).max() <= slack);
                }
                if let Ok(t) = t41l {
                    prop_assert!((t.lower() - rl.lower()).max() <= slack && (rl.upper() - t.upper()).max() <= slack,
                        "landmark {rl:?} vs Table 4.1 {t:?}; sector {s:?} p {p:?} l {l:?}");
                }
            }
        }
    }

    /// `sector_contains_box` says true only for boxes inside the sector (a dense grid of the
    /// box, boundary included, is in it; `contract_pair` on such a difference box gives the
    /// robot and landmark boxes back), and says true for a small box well inside a sector of
    /// half-angle at most pi/2 (the skip is not vacuous).
    #[test]
    fn sector_contains_box_is_exact(seed in any::<u64>()) {
        let mut rng = StdRng::seed_from_u64(seed);
        let s = random_sector(&mut rng);
        // A box around a sector sample (inside, straddling or outside the boundary).
        let q0 = sector_samples(&s, 8)[rng.random_range(0..81)];
        let w = rng.random_range(0.0..0.5) * (1.0 + s.outer_radius() - s.inner_radius());
        let d = Box2::from_center(
            q0 + Vector2::new(rng.random_range(-w..w), rng.random_range(-w..w)),
            Vector2::new(rng.random_range(0.0..w + 1e-12), rng.random_range(0.0..w + 1e-12)),
        ).unwrap();
        if sector_contains_box(&s, &d) {
            let (lo, hi) = (d.lower(), d.upper());
            let g = 40;
            for i in 0..=g {
                for j in 0..=g {
                    let q = Vector2::new(
                        lo.x + (hi.x - lo.x) * i as f64 / g as f64,
                        lo.y + (hi.y - lo.y) * j as f64 / g as f64,
                    );
                    prop_assert!(s.contains(&q), "{q:?} of {d:?} outside {s:?}");
                }
            }
            // d as L - P: P a random box, L = P + d (the exact difference box is P-width
            // wider than d, so take L of d's width minus P's where it fits: a point P).
            let p = Box2::point(Vector2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0))).unwrap();
            let l = Box2::new(p.center() + lo, p.center() + hi).unwrap();
            let (rp, rl) = contract_pair(&p, &l, &s).unwrap();
            prop_assert!(rp.contains(p.center()));
            for c in [l.lower(), l.upper(), Vector2::new(l.lower().x, l.upper().y), Vector2::new(l.upper().x, l.lower().y)] {
                let slack = 1e-9 * (1.0 + c.amax());
                prop_assert!((rl.lower() - c).max() <= slack && (c - rl.upper()).max() <= slack,
                    "landmark corner {c:?} cut by {rl:?} although {d:?} is inside {s:?}");
            }
        }
        // Well inside: radius and angle 1e-3 (relative) from every edge, width 1e-6.
        let a = s.half_angle();
        if a > 1e-2 && a <= std::f64::consts::FRAC_PI_2 && s.outer_radius() - s.inner_radius() > 1e-2 {
            let r = s.inner_radius() + (s.outer_radius() - s.inner_radius()) * rng.random_range(0.1..0.9);
            let ang = s.bearing() + a * rng.random_range(-0.9..0.9);
            let c = Vector2::new(r * ang.cos(), r * ang.sin());
            let h = 1e-6 * r.min(a * r).max(1e-300);
            if r > 1e-3 {
                let inside = Box2::from_center(c, Vector2::repeat(h)).unwrap();
                prop_assert!(sector_contains_box(&s, &inside), "{inside:?} well inside {s:?} not proven");
            }
        }
    }

}

/// A box vertex exactly on the outer arc and a box tangent to the inner arc: the hull is
/// found (no candidate lost to rounding).
#[test]
fn tangent_and_vertex_cases() {
    let s = AnnularSector::new(5.0, 0.0, 0.0, 1.0).unwrap();
    let b = Box2::new(Vector2::new(3.0, 4.0), Vector2::new(4.0, 5.0)).unwrap();
    let h = sector_box_hull(&s, &b).unwrap();
    assert!(h.contains(&Vector2::new(3.0, 4.0)));
    let s = AnnularSector::new(2.0, 1.0, 0.0, 0.5).unwrap();
    let b = Box2::new(Vector2::new(1.0, -0.1), Vector2::new(1.5, 0.1)).unwrap();
    let h = sector_box_hull(&s, &b).unwrap();
    assert!(h.contains(&Vector2::new(1.0, 0.0)));
    // Whole corona, box inside the hole: empty.
    let s = AnnularSector::new(5.0, 1.0, 0.0, 4.0).unwrap();
    let b = Box2::new(Vector2::new(-1.0, -1.0), Vector2::new(1.0, 1.0)).unwrap();
    assert!(sector_box_hull(&s, &b).is_none());
}

/// Static localization (known heading, exact landmarks, the Codac comparison's setup): the
/// update skips the measurements proven unable to cut, so its fixed point is checked against
/// a full pass of `contract_pair` over every measurement (which must not shrink it by more
/// than the stopping rule's relative 1e-6 per pass, with margin), and contains the truth.
#[test]
fn localization_fixed_point_survives_a_full_pass() {
    for (n, seed) in [(60usize, 1u64), (200, 2), (400, 3)] {
        let mut rng = StdRng::seed_from_u64(seed);
        let lms: Vec<Vector2<f64>> = (0..n)
            .map(|_| Vector2::new(rng.random_range(-20.0..20.0), rng.random_range(-20.0..20.0)))
            .collect();
        let truth = Vector2::new(rng.random_range(-15.0..15.0), rng.random_range(-15.0..15.0));
        let mut z = RangeBearingBatch::default();
        for (i, l) in lms.iter().enumerate() {
            let q = l - truth;
            let range = q.norm() + rng.random_range(-0.1..0.1) * 0.999;
            let bearing = q.y.atan2(q.x) + rng.random_range(-0.02..0.02) * 0.999;
            z.push(i, range, bearing, 0.1, 0.02);
        }
        let mut slam = PoseSlam::<Box2>::with_start(
            Box2::from_center(Vector2::zeros(), Vector2::repeat(20.0)).unwrap(),
            HeadingInterval::point(0.0).unwrap(),
            PoseSlamOptions {
                outliers: OutlierPolicy::Strict,
                passes: 20,
                ..Default::default()
            },
        )
        .unwrap();
        for (i, l) in lms.iter().enumerate() {
            slam.set_landmark(i, Box2::point(*l).unwrap()).unwrap();
        }
        slam.update(&z.view()).unwrap();
        let p = slam.position().clone();
        assert!(p.contains(&truth), "N = {n}: truth {truth:?} outside {p:?}");
        let mut full = p.clone();
        for (i, l) in lms.iter().enumerate() {
            let s = AnnularSector::new(z.ranges[i], 0.1, z.bearings[i], 0.02).unwrap();
            full = contract_pair(&full, &Box2::point(*l).unwrap(), &s)
                .unwrap()
                .0;
        }
        let (w, wf) = (p.half_widths().sum(), full.half_widths().sum());
        assert!(
            wf >= w * (1.0 - 1e-5),
            "N = {n}: a full pass shrinks {p:?} to {full:?}"
        );
    }
}

/// `sector_contains_box` says false when its squares overflow or underflow (it decides only
/// what it can prove): a far box in a huge sector, a box of tiny corners one of which lies
/// at about 90 degrees from the bearing.
#[test]
fn sector_contains_box_refuses_out_of_range_magnitudes() {
    // range 1e155 +- 1e154 about +x: r1^2 overflows; the box at 1e200 is far outside.
    let huge = AnnularSector::new(1e155, 1e154, 0.0, 0.1).unwrap();
    let far = Box2::new(Vector2::new(1e200, 0.0), Vector2::new(1.1e200, 1.0)).unwrap();
    assert!(!sector_contains_box(&huge, &far));
    // range 0.5 +- 0.5 (inner radius 0) about +x, half-angle 0.1: the corner (1e-170, 1e-165)
    // is at about 90 degrees from the bearing; its square underflows.
    let apex = AnnularSector::new(0.5, 0.5, 0.0, 0.1).unwrap();
    let tiny = Box2::new(Vector2::new(1e-170, 1e-170), Vector2::new(1e-169, 1e-165)).unwrap();
    assert!(!sector_contains_box(&apex, &tiny));
}
