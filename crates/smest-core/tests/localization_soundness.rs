//! Soundness of visual-angle localization and pose estimation (SPEC 3-4, SPEC 9): over many
//! seeded random configurations per mode, the truth is inside every returned set.

mod common;

use nalgebra::Vector2;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::localization::{visual_angle, PairMeasurement, RefineMode, RefineParams};
use smest_core::{wrap_angle, AngleInterval, Box2, PoseEstimator, Shape, VisualAngleLocalizer};
use std::f64::consts::PI;

fn landmarks(rng: &mut StdRng, m: usize, half: f64) -> Vec<Vector2<f64>> {
    let mut out: Vec<Vector2<f64>> = Vec::new();
    while out.len() < m {
        let l = Vector2::new(rng.random_range(-half..half), rng.random_range(-half..half));
        if out.iter().all(|o| (o - l).norm() > 1e-3) {
            out.push(l);
        }
    }
    out
}

fn room(half: f64) -> Box2 {
    Box2::new(Vector2::new(-half, -half), Vector2::new(half, half)).unwrap()
}

fn noisy(rng: &mut StdRng, v: f64, eps: f64) -> f64 {
    if eps == 0.0 {
        v
    } else {
        // Mostly uniform, sometimes at the bound (the worst case for soundness).
        match rng.random_range(0..4) {
            0 => v + eps,
            1 => v - eps,
            _ => v + rng.random_range(-eps..=eps),
        }
    }
}

fn shape_of(k: u64) -> Shape {
    if k % 2 == 0 {
        Shape::Box
    } else {
        Shape::Parallelotope
    }
}

/// One measurement per landmark pair i < j (in that order): `angle(t)` of the true visual
/// angle t at `truth`, with the given bound.
fn pair_measurements(
    lm: &[Vector2<f64>],
    truth: &Vector2<f64>,
    bound: f64,
    mut angle: impl FnMut(f64) -> f64,
) -> Vec<PairMeasurement> {
    let mut meas = Vec::new();
    for i in 0..lm.len() {
        for j in i + 1..lm.len() {
            let t = visual_angle(&lm[i], &lm[j], truth);
            meas.push(PairMeasurement {
                i,
                j,
                angle: angle(t),
                bound,
            });
        }
    }
    meas
}

/// Static localization in the room from `meas` (bounds relative or absolute, `passes`) by the
/// shape of `seed`: no error, and the truth inside.
fn assert_localized(
    seed: u64,
    lm: &[Vector2<f64>],
    meas: &[PairMeasurement],
    (relative, passes): (bool, usize),
    truth: &Vector2<f64>,
    what: &str,
) {
    let mut loc =
        VisualAngleLocalizer::new(lm.to_vec(), room(10.0), shape_of(seed), false, passes).unwrap();
    loc.update(meas, relative)
        .unwrap_or_else(|e| panic!("seed {seed}: {e} {lm:?} {truth:?} {what}"));
    assert!(
        loc.set().contains(truth),
        "seed {seed}: truth {truth:?} outside {:?} ({what}, lm {lm:?})",
        loc.set()
    );
}

#[test]
fn static_absolute_bound_is_sound() {
    let n = common::soundness_cases(2);
    for seed in 0..n as u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let m = rng.random_range(2..8);
        let lm = landmarks(&mut rng, m, 10.0);
        let truth = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        let eps = [0.0, 1e-6, 0.01, 0.05, 0.3, 1.5, 3.5][rng.random_range(0..7)];
        let meas = pair_measurements(&lm, &truth, eps, |t| wrap_angle(noisy(&mut rng, t, eps)));
        let passes = 1 + (seed % 3) as usize;
        assert_localized(
            seed,
            &lm,
            &meas,
            (false, passes),
            &truth,
            &format!("eps {eps}"),
        );
    }
}

#[test]
fn static_relative_bound_is_sound() {
    let n = common::soundness_cases(2);
    for seed in 0..n as u64 {
        let mut rng = StdRng::seed_from_u64(1_000_000 + seed);
        let m = rng.random_range(2..7);
        let lm = landmarks(&mut rng, m, 10.0);
        let truth = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        let rho = [0.0, 0.01, 0.2, 0.5, 0.9][rng.random_range(0..5)];
        let meas = pair_measurements(&lm, &truth, rho, |t| t * (1.0 + noisy(&mut rng, 0.0, rho)));
        assert_localized(seed, &lm, &meas, (true, 1), &truth, &format!("rho {rho}"));
    }
}

#[test]
fn dynamic_localization_is_sound() {
    let n = common::soundness_cases(20);
    for seed in 0..n as u64 {
        let mut rng = StdRng::seed_from_u64(2_000_000 + seed);
        let m = rng.random_range(3..7);
        let lm = landmarks(&mut rng, m, 10.0);
        let mut truth = Vector2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
        let eps = [0.01, 0.05, 0.1][rng.random_range(0..3)];
        let ew = 0.2;
        let mut loc =
            VisualAngleLocalizer::new(lm.clone(), room(10.0), shape_of(seed), false, 1).unwrap();
        for step in 0..16 {
            let u = Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            truth += u + Vector2::new(noisy(&mut rng, 0.0, ew), noisy(&mut rng, 0.0, ew));
            loc.predict(u, Vector2::new(ew, ew)).unwrap();
            assert!(
                loc.set().contains(&truth),
                "seed {seed} step {step}: predict"
            );
            let bearings: Vec<f64> = lm
                .iter()
                .map(|l| {
                    noisy(
                        &mut rng,
                        (l - truth).y.atan2((l - truth).x) + 0.7,
                        eps / 2.0,
                    )
                })
                .collect();
            loc.update_bearings(&bearings, &vec![eps / 2.0; m])
                .unwrap_or_else(|e| panic!("seed {seed} step {step}: {e}"));
            assert!(
                loc.set().contains(&truth),
                "seed {seed} step {step}: truth outside {:?}",
                loc.set()
            );
        }
    }
}

/// Landmarks, true position, true heading, bearings, bounds.
type PoseCase = (Vec<Vector2<f64>>, Vector2<f64>, f64, Vec<f64>, Vec<f64>);

fn pose_case(seed: u64) -> PoseCase {
    let mut rng = StdRng::seed_from_u64(3_000_000 + seed);
    let m = rng.random_range(2..11);
    let lm = landmarks(&mut rng, m, 10.0);
    let truth = Vector2::new(rng.random_range(-9.0..9.0), rng.random_range(-9.0..9.0));
    let heading = rng.random_range(-PI..PI);
    let eps = [0.0, 0.002, 0.01, 0.02, 0.05][rng.random_range(0..5)];
    let bearings = lm
        .iter()
        .map(|l| {
            let d = l - truth;
            wrap_angle(noisy(&mut rng, d.y.atan2(d.x) - heading, eps))
        })
        .collect();
    (lm, truth, heading, bearings, vec![eps; m])
}

#[test]
fn pose_estimation_is_sound_with_and_without_refinement() {
    let n = common::soundness_cases(4);
    for seed in 0..n as u64 {
        let (lm, truth, heading, bearings, eps) = pose_case(seed);
        for mode in [RefineMode::None, RefineMode::Sequential, RefineMode::Lp] {
            if mode == RefineMode::Lp && seed % 8 != 0 {
                continue; // the LP is slower: every 8th case
            }
            let mut est =
                PoseEstimator::new(lm.clone(), room(10.0), AngleInterval::FULL, false).unwrap();
            let params = RefineParams {
                mode,
                max_iter: 10,
                min_gain: 1e-3,
            };
            est.update(&bearings, &eps, params)
                .unwrap_or_else(|e| panic!("seed {seed} {mode:?}: {e}"));
            assert!(
                est.position().contains(&truth),
                "seed {seed} {mode:?}: position {truth:?} outside {:?}",
                est.position()
            );
            assert!(
                est.heading().contains(heading, 1e-12),
                "seed {seed} {mode:?}: heading {heading} outside {:?}",
                est.heading()
            );
        }
    }
}

#[test]
fn dynamic_pose_is_sound() {
    let n = common::soundness_cases(40);
    for seed in 0..n as u64 {
        let mut rng = StdRng::seed_from_u64(4_000_000 + seed);
        let m = 5;
        let lm = landmarks(&mut rng, m, 10.0);
        let mut p = Vector2::new(5.0, -5.0);
        let mut th: f64 = rng.random_range(-PI..PI);
        let prior = Box2::from_center(Vector2::new(5.0, -5.0), Vector2::new(5.0, 5.0)).unwrap();
        let mut est = PoseEstimator::new(lm.clone(), prior, AngleInterval::FULL, false).unwrap();
        let eps = 2f64.to_radians();
        let ew = [0.2, 0.2, 2f64.to_radians()];
        for step in 0..30 {
            let u = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                0.1,
            ];
            p += Vector2::new(
                u[0] + noisy(&mut rng, 0.0, ew[0]),
                u[1] + noisy(&mut rng, 0.0, ew[1]),
            );
            th = wrap_angle(th + u[2] + noisy(&mut rng, 0.0, ew[2]));
            est.predict(u, ew).unwrap();
            let b: Vec<f64> = lm
                .iter()
                .map(|l| wrap_angle(noisy(&mut rng, (l - p).y.atan2((l - p).x) - th, eps)))
                .collect();
            let mode = if seed % 2 == 0 {
                RefineMode::Sequential
            } else {
                RefineMode::None
            };
            est.update(
                &b,
                &vec![eps; m],
                RefineParams {
                    mode,
                    ..Default::default()
                },
            )
            .unwrap_or_else(|e| panic!("seed {seed} step {step}: {e}"));
            assert!(est.position().contains(&p), "seed {seed} step {step}");
            assert!(
                est.heading().contains(th, 1e-12),
                "seed {seed} step {step}: heading"
            );
        }
    }
}

/// Hostile geometry: priors from a point to the room around the truth, the truth near a
/// landmark or on the line through two landmarks, zero and tiny bounds, repeated rings.
#[test]
fn hostile_configurations_are_sound() {
    use smest_core::{box_ring_update, parallelogram_ring_update, Parallelogram, Ring};
    let n = common::soundness_cases(1);
    for seed in 0..n as u64 {
        let mut rng = StdRng::seed_from_u64(5_000_000 + seed);
        let m = rng.random_range(2..6);
        let mut lm = landmarks(&mut rng, m, 10.0);
        let mut truth = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        match rng.random_range(0..4) {
            0 => {
                truth = lm[0]
                    + Vector2::new(rng.random_range(-1e-6..1e-6), rng.random_range(-1e-6..1e-6))
            }
            1 => {
                // On the line through l0 and l1 (inside or outside the segment).
                let t = rng.random_range(-2.0..3.0);
                truth = lm[0] + (lm[1] - lm[0]) * t;
            }
            2 => {
                // Axis-aligned landmarks (chord parallel to the box edges).
                lm[1] = Vector2::new(lm[1].x, lm[0].y);
            }
            _ => {}
        }
        if lm[1] == lm[0] || lm.contains(&truth) {
            continue;
        }
        let size = [0.0, 1e-9, 1e-3, 0.5, 5.0, 20.0][rng.random_range(0..6)];
        let half = Vector2::new(
            size * rng.random_range(0.0..1.0),
            size * rng.random_range(0.0..1.0),
        );
        let off = Vector2::new(
            half.x * rng.random_range(-1.0..1.0),
            half.y * rng.random_range(-1.0..1.0),
        );
        let mut b = Box2::from_center(truth + off, half).unwrap();
        if !b.contains(&truth) {
            continue;
        }
        let mut p = Parallelogram::from_box(&b);
        let eps = [0.0, 1e-12, 1e-6, 0.01, 0.5][rng.random_range(0..5)];
        for _pass in 0..2 {
            for i in 0..m {
                for j in 0..m {
                    if i == j {
                        continue;
                    }
                    let t = visual_angle(&lm[i], &lm[j], &truth);
                    let ring = if rng.random_range(0..2) == 0 {
                        Ring::absolute(lm[i], lm[j], noisy(&mut rng, t, eps), eps).unwrap()
                    } else {
                        let rho = eps.min(0.5);
                        Ring::relative(lm[i], lm[j], t * (1.0 + noisy(&mut rng, 0.0, rho)), rho)
                            .unwrap()
                    };
                    b = box_ring_update(&b, &ring).unwrap_or_else(|e| {
                        panic!("seed {seed} ({i},{j}): box {e}; truth {truth:?} lm {lm:?}")
                    });
                    assert!(
                        b.contains(&truth),
                        "seed {seed} ({i},{j}): box {b:?} truth {truth:?} lm {lm:?} eps {eps}"
                    );
                    p = parallelogram_ring_update(&p, &ring)
                        .unwrap_or_else(|e| panic!("seed {seed} ({i},{j}): parallelogram {e}"));
                    assert!(p.contains(&truth), "seed {seed} ({i},{j}): parallelogram {p:?} truth {truth:?} lm {lm:?} eps {eps}");
                }
            }
        }
    }
}

/// Review of 2026-12-18: the ring update took the carried strip form as T^-1 exactly. A
/// restored checkpoint with a stale form (here 2 T^-1) then clipped the true coordinates
/// [0.4, 0.9] to [0.8, 1] and lost points; the form is now certified (or recomputed).
#[test]
fn ring_update_does_not_trust_a_stale_strip_form() {
    use nalgebra::{Matrix2, Vector2};
    use smest_core::{parallelogram_ring_update, Parallelogram, Ring};
    let (li, lj) = (Vector2::new(-3.0, 5.0), Vector2::new(4.0, 6.0));
    let c = Vector2::new(0.0, 0.0);
    let t = Matrix2::new(1.0, 0.3, -0.2, 0.8);
    let stale = t.try_inverse().unwrap() * 2.0;
    for fresh in [false, true] {
        let strips = (!fresh).then_some(stale);
        let p = Parallelogram::from_checkpoint(c, t, strips).unwrap();
        for k in 0..41 {
            for l in 0..41 {
                let a = Vector2::new(-1.0 + k as f64 / 20.0, -1.0 + l as f64 / 20.0);
                let truth = c + t * a;
                let ring = Ring::absolute(li, lj, visual_angle(&li, &lj, &truth), 1e-3).unwrap();
                let r = parallelogram_ring_update(&p, &ring).unwrap();
                assert!(
                    r.contains(&truth),
                    "fresh {fresh}: a = {a:?} lost by {r:?} (stale strip form)"
                );
            }
        }
    }
}
