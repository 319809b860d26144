//! Tightness and edge cases of the ring updates (SPEC 3, SPEC 9): the box update equals the
//! bounding box of B ∩ C found by dense gridding; refinement never enlarges; LP at least as
//! tight as sequential; pairs across ±pi, collinear robot, landmark in the box, zero bounds,
//! tiny relative angles, inconsistent data in strict and robust mode.

mod common;

use nalgebra::Vector2;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::localization::{
    box_ring_update, parallelogram_ring_update, refine_lp, refine_sequential, relative_interval,
    visual_angle, AngleInterval, PairMeasurement, RefineMode, RefineParams, Ring, Wedge,
};
use smest_core::{
    wrap_angle, Box2, Error, Parallelogram, PoseEstimator, Shape, VisualAngleLocalizer,
};
use std::f64::consts::PI;

fn bx(lo: (f64, f64), hi: (f64, f64)) -> Box2 {
    Box2::new(Vector2::new(lo.0, lo.1), Vector2::new(hi.0, hi.1)).unwrap()
}

/// Bounding box of the grid points of `b` in `ring` (k x k grid) plus the grid spacing.
fn grid_bbox(
    b: &Box2,
    ring: &Ring,
    k: usize,
) -> Option<(Vector2<f64>, Vector2<f64>, Vector2<f64>)> {
    let (lo, hi) = (b.lower(), b.upper());
    let step = (hi - lo) / (k as f64);
    let (mut l, mut u) = (
        Vector2::repeat(f64::INFINITY),
        Vector2::repeat(f64::NEG_INFINITY),
    );
    let iv = ring.interval();
    for a in 0..=k {
        for c in 0..=k {
            let p = Vector2::new(lo.x + step.x * a as f64, lo.y + step.y * c as f64);
            let (li, lj) = ring.landmarks();
            if p == li || p == lj {
                continue;
            }
            if iv.contains(visual_angle(&li, &lj, &p), 0.0) {
                l = l.inf(&p);
                u = u.sup(&p);
            }
        }
    }
    // Arc samples (exact boundary members, resolving the thin tips near the landmarks) and the
    // landmarks in B (in the closure of every ring).
    let (li, lj) = ring.landmarks();
    for a in [iv.lower(), iv.upper()] {
        let (m, d) = ((li + lj) * 0.5, lj - li);
        if a.sin().abs() < 1e-9 {
            continue;
        }
        let center = m + Vector2::new(-d.y, d.x) * (0.5 * a.cos() / a.sin());
        let r = 0.5 * d.norm() / a.sin().abs();
        for t in 0..20000 {
            let phi = t as f64 * std::f64::consts::TAU / 20000.0;
            let q = center + Vector2::new(phi.cos(), phi.sin()) * r;
            if b.contains(&q) && ring.contains(&q) {
                l = l.inf(&q);
                u = u.sup(&q);
            }
        }
    }
    for q in [li, lj] {
        if b.contains(&q) {
            l = l.inf(&q);
            u = u.sup(&q);
        }
    }
    if l.x.is_finite() {
        Some((l, u, step))
    } else {
        None
    }
}

#[test]
fn box_update_equals_the_gridded_bounding_box() {
    let n = common::cases_for(100).max(20);
    let k = 400;
    let mut checked = 0;
    for seed in 0..n as u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let li = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        let lj = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        let c = Vector2::new(rng.random_range(-6.0..6.0), rng.random_range(-6.0..6.0));
        let h = Vector2::new(rng.random_range(0.5..6.0), rng.random_range(0.5..6.0));
        let b = Box2::from_center(c, h).unwrap();
        let p = Vector2::new(
            rng.random_range(c.x - h.x..c.x + h.x),
            rng.random_range(c.y - h.y..c.y + h.y),
        );
        let eps = rng.random_range(0.01..0.6);
        let ring = Ring::absolute(li, lj, visual_angle(&li, &lj, &p), eps).unwrap();
        let r = box_ring_update(&b, &ring).unwrap();
        assert!(r.contains(&p));
        if let Some((l, u, step)) = grid_bbox(&b, &ring, k) {
            // Sound: every grid point inside. Tight: within the grid spacing.
            let (rl, ru) = (r.lower(), r.upper());
            assert!(
                rl.x <= l.x + 1e-9
                    && rl.y <= l.y + 1e-9
                    && ru.x >= u.x - 1e-9
                    && ru.y >= u.y - 1e-9,
                "seed {seed}: unsound"
            );
            let tol = step * 1.01;
            assert!(
                l.x - rl.x <= tol.x
                    && l.y - rl.y <= tol.y
                    && ru.x - u.x <= tol.x
                    && ru.y - u.y <= tol.y,
                "seed {seed}: not tight: {rl:?} {ru:?} vs grid {l:?} {u:?}"
            );
            checked += 1;
        }
    }
    assert!(checked > 0);
}

#[test]
fn parallelogram_update_contains_the_gridded_set_and_is_not_larger_than_the_box() {
    let n = common::cases_for(100).max(20);
    for seed in 0..n as u64 {
        let mut rng = StdRng::seed_from_u64(50_000 + seed);
        let li = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        let lj = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        let b = bx((-10.0, -10.0), (10.0, 10.0));
        let p = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        let ring = Ring::absolute(
            li,
            lj,
            visual_angle(&li, &lj, &p),
            rng.random_range(0.01..0.3),
        )
        .unwrap();
        let par = parallelogram_ring_update(&Parallelogram::from_box(&b), &ring).unwrap();
        let bb = box_ring_update(&b, &ring).unwrap();
        assert!(par.contains(&p) && bb.contains(&p));
        // Fixed-shape from a box = the exact box; reshaping only shrinks (Theorem 2.6 keeps the
        // smallest candidate).
        assert!(
            par.volume() <= bb.volume() * (1.0 + 1e-9) + 1e-12,
            "seed {seed}"
        );
        let (lo, hi) = (b.lower(), b.upper());
        for a in 0..=150 {
            for c in 0..=150 {
                let q = lo + (hi - lo).component_mul(&Vector2::new(a as f64, c as f64)) / 150.0;
                if q != li && q != lj && ring.contains(&q) {
                    assert!(par.contains(&q), "seed {seed}: {q:?} lost");
                }
            }
        }
    }
}

#[test]
fn intervals_on_the_circle() {
    let a = AngleInterval::centered(PI - 0.1, 0.2).unwrap(); // crosses pi
    assert!(a.contains(PI, 0.0) && a.contains(-PI + 0.05, 0.0) && !a.contains(0.0, 0.0));
    assert!((a.center() - (PI - 0.1)).abs() < 1e-12);
    let b = AngleInterval::centered(-PI + 0.05, 0.1).unwrap();
    let c = a.intersect(&b).unwrap();
    assert!((c.width() - 0.15).abs() < 1e-12 && c.contains(-PI + 0.02, 0.0));
    assert!(a
        .intersect(&AngleInterval::centered(0.0, 0.5).unwrap())
        .is_none());
    assert!(AngleInterval::FULL.is_full() && AngleInterval::centered(0.0, 4.0).unwrap().is_full());
    // Two pieces: the narrower input.
    let x = AngleInterval::new(0.0, 1.5 * PI).unwrap();
    let y = AngleInterval::new(PI, 1.5 * PI).unwrap();
    assert_eq!(x.intersect(&y).unwrap().width(), 1.5 * PI);
    assert!(AngleInterval::new(0.0, -1.0).is_err() && AngleInterval::new(f64::NAN, 1.0).is_err());
}

#[test]
fn pairs_across_pi_and_collinear_robot() {
    // Robot between the landmarks: the angle is pi; noise takes the measurement across ±pi.
    let li = Vector2::new(-5.0, 0.0);
    let lj = Vector2::new(5.0, 0.0);
    let truth = Vector2::new(1.0, 0.0);
    assert_eq!(visual_angle(&li, &lj, &truth), PI);
    for meas in [PI - 0.01, -PI + 0.01, PI] {
        let ring = Ring::absolute(li, lj, meas, 0.02).unwrap();
        let b = box_ring_update(&bx((-10.0, -10.0), (10.0, 10.0)), &ring).unwrap();
        assert!(b.contains(&truth), "{meas}");
        assert!(b.half_widths().y < 1.0);
    }
    // Robot on the line outside the segment: angle 0, a line as the boundary.
    let truth = Vector2::new(8.0, 0.0);
    assert_eq!(visual_angle(&li, &lj, &truth), 0.0);
    let ring = Ring::absolute(li, lj, 0.0, 0.0).unwrap();
    let b = box_ring_update(&bx((6.0, -3.0), (9.0, 3.0)), &ring).unwrap();
    assert!(b.contains(&truth) && b.half_widths().y < 1e-9, "{b:?}");
    let par = parallelogram_ring_update(
        &Parallelogram::from_box(&bx((6.0, -3.0), (9.0, 3.0))),
        &ring,
    )
    .unwrap();
    assert!(par.contains(&truth));
}

#[test]
fn landmark_inside_the_box_and_zero_bound() {
    let li = Vector2::new(0.0, 0.0);
    let lj = Vector2::new(4.0, 3.0);
    let truth = Vector2::new(1.0, 2.0);
    let t = visual_angle(&li, &lj, &truth);
    let ring = Ring::absolute(li, lj, t, 0.0).unwrap();
    let b = box_ring_update(&bx((-2.0, -2.0), (3.0, 3.0)), &ring).unwrap();
    assert!(b.contains(&truth) && b.contains(&li), "{b:?}");
    // The zero-bound ring is an arc through li: the box is its bounding box within B.
    let par = parallelogram_ring_update(
        &Parallelogram::from_box(&bx((-2.0, -2.0), (3.0, 3.0))),
        &ring,
    )
    .unwrap();
    assert!(par.contains(&truth));
    // A point box exactly at the truth survives a zero bound.
    let pt = Box2::point(truth).unwrap();
    assert!(box_ring_update(&pt, &ring).unwrap().contains(&truth));
}

#[test]
fn relative_bounds_including_tiny_angles() {
    let iv = relative_interval(0.5, 0.2).unwrap();
    assert!((iv.lower() - 0.5 / 1.2).abs() < 1e-12 && (iv.upper() - 0.5 / 0.8).abs() < 1e-12);
    let iv = relative_interval(-0.5, 0.2).unwrap();
    assert!((iv.upper() + 0.5 / 1.2).abs() < 1e-12);
    let iv = relative_interval(3.0, 0.2).unwrap();
    assert!(iv.contains(PI, 0.0) && !iv.contains(-3.0, 0.0));
    assert!(matches!(
        relative_interval(4.0, 0.2),
        Err(Error::Empty { .. })
    ));
    assert!(relative_interval(0.1, 1.0).is_err() && relative_interval(0.1, -0.1).is_err());
    // A tiny angle: robot nearly on the line, outside the segment.
    let li = Vector2::new(-5.0, 0.0);
    let lj = Vector2::new(5.0, 0.0);
    let truth = Vector2::new(8.0, 1e-9);
    let t = visual_angle(&li, &lj, &truth);
    assert!(t.abs() < 1e-8);
    for theta in [t, 0.0, 1e-300] {
        let ring = Ring::relative(li, lj, theta, 0.2).unwrap();
        let b = box_ring_update(&bx((6.0, -3.0), (9.0, 3.0)), &ring);
        if theta == t {
            assert!(b.unwrap().contains(&truth));
        } else {
            assert!(b.is_ok());
        }
    }
}

#[test]
fn refinement_never_enlarges_and_lp_is_at_least_as_tight() {
    let n = common::cases_for(40).max(10);
    for seed in 0..n as u64 {
        let mut rng = StdRng::seed_from_u64(70_000 + seed);
        let b = bx((-10.0, -10.0), (10.0, 10.0));
        let p = Vector2::new(rng.random_range(-9.0..9.0), rng.random_range(-9.0..9.0));
        let mut wedges = Vec::new();
        for _ in 0..rng.random_range(1..8) {
            let l = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
            let d: Vector2<f64> = l - p;
            let dir = d.y.atan2(d.x) + rng.random_range(-0.05..0.05);
            if let Some(w) = Wedge::new(l, dir, 0.06) {
                assert!(w.contains(&p));
                wedges.push(w);
            }
        }
        let s = refine_sequential(&b, &wedges).unwrap();
        let l = refine_lp(&b, &wedges).unwrap();
        assert!(
            s.contains(&p) && l.contains(&p),
            "seed {seed}: {p:?} {s:?} {l:?} {wedges:?}"
        );
        assert!(s.volume() <= b.volume() && l.volume() <= b.volume());
        let (sl, su, ll, lu) = (s.lower(), s.upper(), l.lower(), l.upper());
        // Up to the LP's padding (1e-7 of the scale).
        let tol = 1e-5;
        assert!(
            ll.x >= sl.x - tol && ll.y >= sl.y - tol && lu.x <= su.x + tol && lu.y <= su.y + tol,
            "seed {seed}: {s:?} {l:?}"
        );
    }
}

fn two_landmark_data() -> (Vec<Vector2<f64>>, Vec<PairMeasurement>) {
    let lm = vec![
        Vector2::new(-5.0, 5.0),
        Vector2::new(5.0, 5.0),
        Vector2::new(0.0, -6.0),
    ];
    let truth = Vector2::new(0.5, 0.5);
    let mut meas = Vec::new();
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        meas.push(PairMeasurement {
            i,
            j,
            angle: visual_angle(&lm[i], &lm[j], &truth),
            bound: 0.01,
        });
    }
    // An outlier: pair (0, 1) seen at a wildly wrong angle.
    meas.push(PairMeasurement {
        i: 0,
        j: 1,
        angle: wrap_angle(meas[0].angle + 1.5),
        bound: 0.01,
    });
    (lm, meas)
}

#[test]
fn inconsistent_measurements_strict_and_robust() {
    let (lm, meas) = two_landmark_data();
    for shape in [Shape::Box, Shape::Parallelotope] {
        let mut strict = VisualAngleLocalizer::new(
            lm.clone(),
            bx((-10.0, -10.0), (10.0, 10.0)),
            shape,
            false,
            1,
        )
        .unwrap();
        let before = strict.set().clone();
        match strict.update(&meas, false) {
            Err(Error::Empty { measurement, step }) => {
                assert_eq!(measurement, Some(3));
                assert_eq!(step, Some(0));
            }
            r => panic!("expected an empty set, got {r:?}"),
        }
        assert_eq!(strict.set(), &before, "strict update is transactional");
        let mut robust =
            VisualAngleLocalizer::new(lm.clone(), bx((-10.0, -10.0), (10.0, 10.0)), shape, true, 2)
                .unwrap();
        robust.update(&meas, false).unwrap();
        assert_eq!(robust.outliers().len(), 1);
        assert_eq!(
            (robust.outliers()[0].i, robust.outliers()[0].j),
            (0, Some(1))
        );
        assert!(robust.set().contains(&Vector2::new(0.5, 0.5)));
    }
    // Pose: one bearing badly off.
    let lm = vec![
        Vector2::new(-5.0, 5.0),
        Vector2::new(5.0, 5.0),
        Vector2::new(0.0, -6.0),
        Vector2::new(8.0, -2.0),
    ];
    let truth: Vector2<f64> = Vector2::new(0.5, 0.5);
    let mut b: Vec<f64> = lm
        .iter()
        .map(|l: &Vector2<f64>| {
            let d: Vector2<f64> = l - truth;
            d.y.atan2(d.x) - 0.3
        })
        .collect();
    b[2] += 1.0;
    let eps = vec![0.01; 4];
    let mut strict = PoseEstimator::new(
        lm.clone(),
        bx((-10.0, -10.0), (10.0, 10.0)),
        AngleInterval::FULL,
        false,
    )
    .unwrap();
    assert!(matches!(
        strict.update(&b, &eps, RefineParams::default()),
        Err(Error::Empty { .. })
    ));
    assert!(strict.heading().is_full());
    let mut robust = PoseEstimator::new(
        lm,
        bx((-10.0, -10.0), (10.0, 10.0)),
        AngleInterval::FULL,
        true,
    )
    .unwrap();
    robust
        .update(
            &b,
            &eps,
            RefineParams {
                mode: RefineMode::Sequential,
                ..Default::default()
            },
        )
        .unwrap();
    assert!(!robust.outliers().is_empty());
}

#[test]
fn bad_input_is_an_error() {
    let l = Vector2::new(0.0, 0.0);
    assert!(Ring::absolute(l, l, 0.1, 0.1).is_err());
    assert!(Ring::absolute(l, Vector2::new(1.0, 0.0), f64::NAN, 0.1).is_err());
    assert!(Ring::absolute(l, Vector2::new(1.0, 0.0), 0.1, -0.1).is_err());
    assert!(Ring::absolute(Vector2::new(f64::INFINITY, 0.0), l, 0.1, 0.1).is_err());
    let prior = bx((-1.0, -1.0), (1.0, 1.0));
    assert!(VisualAngleLocalizer::new(vec![l], prior.clone(), Shape::Box, false, 1).is_err());
    assert!(VisualAngleLocalizer::new(vec![l, l], prior.clone(), Shape::Box, false, 1).is_err());
    assert!(VisualAngleLocalizer::new(
        vec![l, Vector2::new(1.0, 0.0)],
        prior.clone(),
        Shape::Box,
        false,
        0
    )
    .is_err());
    let mut loc = VisualAngleLocalizer::new(
        vec![l, Vector2::new(1.0, 0.0)],
        prior.clone(),
        Shape::Box,
        false,
        1,
    )
    .unwrap();
    assert!(loc
        .update(
            &[PairMeasurement {
                i: 0,
                j: 5,
                angle: 0.1,
                bound: 0.1
            }],
            false
        )
        .is_err());
    assert!(loc
        .update(
            &[PairMeasurement {
                i: 1,
                j: 1,
                angle: 0.1,
                bound: 0.1
            }],
            false
        )
        .is_err());
    assert!(loc.update_bearings(&[0.1], &[0.1]).is_err());
    assert!(loc.update_bearings(&[0.1, 0.2], &[0.1, -0.1]).is_err());
    assert!(loc
        .predict(Vector2::new(f64::NAN, 0.0), Vector2::new(0.1, 0.1))
        .is_err());
    assert!(loc
        .predict(Vector2::new(0.0, 0.0), Vector2::new(-0.1, 0.1))
        .is_err());
    let mut est = PoseEstimator::new(
        vec![l, Vector2::new(1.0, 0.0)],
        prior,
        AngleInterval::FULL,
        false,
    )
    .unwrap();
    assert!(est
        .update(&[0.1, f64::NAN], &[0.1, 0.1], RefineParams::default())
        .is_err());
    assert!(est.predict([0.0, 0.0, 0.0], [0.0, -1.0, 0.0]).is_err());
}
