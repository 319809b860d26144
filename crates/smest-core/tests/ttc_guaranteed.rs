//! Time to contact, guaranteed mode (SPEC 7.2-7.3): the linearization remainder of the
//! uniform-approach model (6.13) bounded over the set (`ModelError::Bounded`). On the E9
//! approach (tau(0) = 12.5 s, delta = 0.5 s, 21 frames) with right and wrong guesses, both
//! sequences, from contour points and from rendered frames: at every frame the true tau is inside
//! the bounds or the set is empty (an explicit inconsistency) — never a wrong interval. The plain
//! model (`ModelError::None`) is shown to fail exactly that way on the same data (the hole).

mod common;
mod ttc_common;

use common::config;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::ttc::image::{ApproachScene, EdgeSearch};
use smest_core::ttc::remainder::approach_step;
use smest_core::ttc::tracker::default_initial_center;
use smest_core::ttc::{
    ApproachBounds, ContourTracker, ModelError, MotionModel, ShapeSpace, StateLayout, TauEvaluator,
    TrackerConfig,
};
use smest_core::Shape;
use ttc_common::{approach_config, scene_and_space};

const M: usize = 8;
const FRAMES: usize = 21;
const OFF_CENTRE: (f64, f64) = (0.63, 0.05);

fn params(l: usize) -> Vec<f64> {
    (0..l).map(|k| k as f64 * M as f64 / l as f64).collect()
}

fn bounded() -> ModelError {
    ModelError::Bounded(ApproachBounds::approaching(0.5))
}

fn tracker(
    sp: &ShapeSpace,
    guess: f64,
    layout: StateLayout,
    shape: Shape,
    eps_w: f64,
    model_error: ModelError,
) -> ContourTracker {
    let model = MotionModel::UniformApproach { tau0_guess: guess };
    let cfg = approach_config(model, layout, shape, eps_w, model_error);
    ContourTracker::new(sp.clone(), cfg).unwrap()
}

/// Per frame: `Some((tau_min, true tau, tau_max))` while consistent, `None` once inconsistent.
type Run = Vec<Option<(f64, f64, f64)>>;

/// One run from contour points (errors i.u.d. within 0.5 px, a third of them at the bound)
/// of the scene whose true contour at frame k is `contour(k)`, true tau `truth(k)`.
fn points_run(
    sc: &ApproachScene,
    times: &dyn Fn(usize) -> f64,
    truth: &dyn Fn(usize) -> f64,
    tr: &mut ContourTracker,
    seed: u64,
) -> Run {
    let mut rng = StdRng::seed_from_u64(seed);
    let sp = tr.shape_space().clone();
    let u = params(16);
    let mut out = Vec::new();
    for k in 0..FRAMES {
        let (cx, cy) = sc.contour_control_points(times(k)).unwrap();
        // The points are computed in floating point (about 1e-13 px of rounding at ~300 px):
        // the extreme errors stay that far inside the bound.
        let e = 0.5 * (1.0 - 1e-12) - 1e-12;
        let err = |rng: &mut StdRng| {
            if rng.random_bool(0.3) {
                if rng.random_bool(0.5) {
                    e
                } else {
                    -e
                }
            } else {
                rng.random_range(-e..=e)
            }
        };
        let (xs, ys): (Vec<f64>, Vec<f64>) = u
            .iter()
            .map(|p| {
                let (a, b) = sp.spline().point(&cx, &cy, *p).unwrap();
                (a + err(&mut rng), b + err(&mut rng))
            })
            .unzip();
        let est = tr.step_points(&xs, &ys, &u).unwrap();
        out.push(est.tau.map(|tb| (tb.min, truth(k), tb.max)));
    }
    out
}

/// Frames whose true tau is outside a non-empty bound.
fn wrong_frames(run: &Run) -> Vec<usize> {
    run.iter()
        .enumerate()
        .filter_map(|(k, b)| match b {
            Some((lo, t, hi)) if !(lo <= t && t <= hi) => Some(k),
            _ => None,
        })
        .collect()
}

fn e9_run(
    target: (f64, f64),
    guess: f64,
    layout: StateLayout,
    shape: Shape,
    me: ModelError,
    seed: u64,
) -> Run {
    let (sc, sp) = scene_and_space(target, 0.0);
    let mut tr = tracker(&sp, guess, layout, shape, 0.0, me);
    points_run(
        &sc,
        &|k| 0.5 * k as f64,
        &|k| 12.5 - 0.5 * k as f64,
        &mut tr,
        seed,
    )
}

proptest! {
    #![proptest_config(config(20))]
    /// E9 from points, guaranteed mode: tau inside at every consistent frame, for the three
    /// guesses, both sequences, both set shapes, 12 states (and 8 for the centred approach).
    #[test]
    fn guaranteed_tau_inside_or_empty(
        seed in any::<u64>(),
        g in 0usize..3,
        off in any::<bool>(),
        par in any::<bool>(),
        full in any::<bool>(),
    ) {
        let guess = [12.5, 9.5, 15.5][g];
        let target = if off { OFF_CENTRE } else { (0.0, 0.0) };
        let layout = if full || off { StateLayout::Full12 } else { StateLayout::Reduced8 };
        let shape = if par { Shape::Parallelotope } else { Shape::Box };
        let run = e9_run(target, guess, layout, shape, bounded(), seed);
        let wrong = wrong_frames(&run);
        prop_assert!(wrong.is_empty(), "guess {guess}, {target:?}: wrong at frames {wrong:?}: {run:?}");
        // Informative: a finite upper bound at every frame (the prior's, carried forward).
        for (k, b) in run.iter().enumerate() {
            if let Some((lo, _, hi)) = b {
                prop_assert!(*lo >= 1.0 && hi.is_finite(), "frame {k}: [{lo}, {hi}]");
            }
        }
    }
}

/// The hole the guaranteed mode closes: the plain model with wrong guesses returns confident
/// intervals that miss the true tau before the set empties, on the same data.
#[test]
fn plain_model_gives_wrong_intervals_on_wrong_guesses() {
    let mut wrong = 0;
    for seed in 0..4 {
        for guess in [9.5, 15.5] {
            let run = e9_run(
                (0.0, 0.0),
                guess,
                StateLayout::Full12,
                Shape::Parallelotope,
                ModelError::None,
                seed,
            );
            wrong += wrong_frames(&run).len();
        }
    }
    assert!(
        wrong > 0,
        "the plain model never missed: the test lost its point"
    );
}

/// Outside the model class: the camera doubles its speed at t = 4 s (frame 8; an impulsive
/// change of the approach, far beyond eps_w = 0). Before the change every interval holds; after
/// it the true state has left the set, and the data contradict the model only once the sets
/// have shrunk past it — the limit of any set-membership estimator whose stated bounds fail.
/// How fast that happens depends on the noise and on ulp-level choices of Theorem 2.6 (a
/// rounding margin half as large moved seed 2 from frame 10 to 12), so the claims are measured
/// over 40 seeds (2026-12-18: invalidated at frame 9 / 10 / 11 / 12-15 on 24 / 7 / 6 / 3 seeds,
/// with the former factor-2 absorption 24 / 8 / 6 / 2): every run is invalidated by frame 16,
/// at least 70% by frame 10, and the truth is outside only on frames 9.. before invalidation.
#[test]
fn accelerating_camera_is_an_explicit_inconsistency() {
    let (sc, sp) = scene_and_space((0.0, 0.0), 0.0);
    // Depth d(t) = d0 (1 - t / 12.5) until 4 s, then twice as fast: the scene's time axis is
    // re-parametrized so that its contour is the one at that depth.
    let time = |k: usize| {
        let t = 0.5 * k as f64;
        if t <= 4.0 {
            t
        } else {
            4.0 + 2.0 * (t - 4.0)
        }
    };
    let truth = |k: usize| {
        let t = 0.5 * k as f64;
        if t <= 4.0 {
            12.5 - t
        } else {
            (12.5 - time(k)) / 2.0
        }
    };
    let times = |k: usize| time(k).min(11.9);
    let seeds = 40;
    let mut by_ten = 0;
    for seed in 0..seeds {
        let mut tr = tracker(
            &sp,
            12.5,
            StateLayout::Full12,
            Shape::Parallelotope,
            0.0,
            bounded(),
        );
        let run = points_run(&sc, &times, &truth, &mut tr, seed);
        let inv = tr.invalidated_at();
        assert!(
            inv.is_some_and(|k| (9..=16).contains(&k)),
            "seed {seed}: invalidated at {inv:?}: {run:?}"
        );
        let k = inv.unwrap_or(0);
        by_ten += usize::from(k <= 10);
        let wrong = wrong_frames(&run);
        assert!(
            wrong.iter().all(|w| (9..k).contains(w)),
            "seed {seed}: wrong at {wrong:?} (invalidated at {inv:?}): {run:?}"
        );
    }
    assert!(
        10 * by_ten >= 7 * seeds as usize,
        "invalidated by frame 10 on only {by_ten} of {seeds} seeds"
    );
}

/// End to end from rendered frames (edge search, 32 normals), guaranteed mode with the certified
/// edge bound under the renderer's scene bounds (no stated pixel bound left). Frame 0 certifies
/// most edges; later the predicted set's tangential range can defeat the certificate (dropped
/// edges: wide, never wrong bounds).
#[test]
fn guaranteed_from_frames() {
    for (target, guess) in [((0.0, 0.0), 9.5), (OFF_CENTRE, 15.5)] {
        let (sc, sp) = scene_and_space(target, 0.02);
        let mut tr = tracker(
            &sp,
            guess,
            StateLayout::Full12,
            Shape::Parallelotope,
            0.0,
            bounded(),
        );
        let u = params(32);
        for k in 0..FRAMES {
            let t = 0.5 * k as f64;
            let img = sc.render(t, k as u64).unwrap();
            let opts = EdgeSearch::certified(sc.scene_bounds());
            let (e, edges) = tr.step_frame(&img, &u, &opts).unwrap();
            assert!(
                edges.len() >= 16 || k > 0,
                "frame {k}: {} edges",
                edges.len()
            );
            if let Some(tb) = e.tau {
                assert!(
                    tb.min <= 12.5 - t && 12.5 - t <= tb.max,
                    "{target:?}, guess {guess}, frame {k}: {tb:?}"
                );
            }
        }
    }
}

#[test]
fn hostile_bounds() {
    let (sc, sp) = scene_and_space((0.0, 0.0), 0.0);
    let model = MotionModel::UniformApproach { tau0_guess: 12.5 };
    let layout = StateLayout::Full12;
    let good = TrackerConfig {
        layout,
        model,
        model_error: bounded(),
        delta: 0.5,
        eps_w: vec![0.0; 6],
        eps_v: 0.5,
        shape: Shape::Parallelotope,
        initial_center: default_initial_center(layout, model),
        initial_half_widths: vec![0.1; 12],
    };
    assert!(ContourTracker::new(sp.clone(), good.clone()).is_ok());
    for b in [
        ApproachBounds {
            tau0_range: (0.0, f64::INFINITY),
            min_tau: 0.5,
        },
        ApproachBounds {
            tau0_range: (0.0, f64::INFINITY),
            min_tau: f64::NAN,
        },
        ApproachBounds {
            tau0_range: (5.0, 4.0),
            min_tau: 1.0,
        },
        ApproachBounds {
            tau0_range: (f64::NAN, 4.0),
            min_tau: 1.0,
        },
        ApproachBounds {
            tau0_range: (-1.0, 4.0),
            min_tau: 1.0,
        },
    ] {
        let cfg = TrackerConfig {
            model_error: ModelError::Bounded(b),
            ..good.clone()
        };
        assert!(ContourTracker::new(sp.clone(), cfg).is_err(), "{b:?}");
    }
    // A stated tau(0) range that the data contradict: an explicit inconsistency at frame 0.
    let cfg = TrackerConfig {
        model_error: ModelError::Bounded(ApproachBounds {
            tau0_range: (30.0, 40.0),
            min_tau: 1.0,
        }),
        initial_half_widths: vec![
            0.5, 0.5, 0.01, 0.01, 0.01, 0.01, 0.5, 0.5, 0.005, 0.005, 0.005, 0.005,
        ],
        ..good.clone()
    };
    let mut tr = ContourTracker::new(sp.clone(), cfg).unwrap();
    let u = params(16);
    let (cx, cy) = sc.contour_control_points(0.0).unwrap();
    let (xs, ys): (Vec<f64>, Vec<f64>) = u
        .iter()
        .map(|p| sp.spline().point(&cx, &cy, *p).unwrap())
        .unzip();
    let e = tr.step_points(&xs, &ys, &u).unwrap();
    assert!(!e.consistent && tr.invalidated_at() == Some(0));
    // approach_step: a known rate range reaching 1 / delta, wrong lengths.
    let k = smest_core::nalgebra::DMatrix::<f64>::from_row_slice(
        4,
        4,
        &[
            0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0,
        ],
    );
    let mut ev = TauEvaluator::new(&k).unwrap();
    let (c, h) = (vec![1.0, 1.0, 0.0, 0.0, 0.1, 0.1, 0.0, 0.0], vec![0.01; 8]);
    let layout8 = StateLayout::Reduced8;
    assert!(approach_step(layout8, 0.5, &[0.0; 4], (0.0, 2.0), &mut ev, &c, &h).is_err());
    assert!(approach_step(layout8, 0.5, &[0.0; 3], (0.0, 1.0), &mut ev, &c, &h).is_err());
    assert!(approach_step(layout8, 0.5, &[0.0; 4], (0.0, 1.0), &mut ev, &c, &h[..7]).is_err());
    let ok = approach_step(layout8, 0.5, &[0.0; 4], (0.0, 1.0), &mut ev, &c, &h).unwrap();
    assert!(ok.is_some());
    // The set's rate (about 0.1) misses a known range [1.5, 1.9]: inconsistent.
    let none = approach_step(layout8, 0.5, &[0.0; 4], (1.5, 1.9), &mut ev, &c, &h).unwrap();
    assert!(none.is_none());
}

/// tau(0) stated exactly (a point range) and a period that is not a dyadic number (delta =
/// 0.1): every reported bound contains the exact true tau 12.5 - k delta (decided with an
/// error-free transformation). Regression: the propagated range tau(k) = tau(k-1) - delta was
/// rounded to nearest, so a point range drifted off the exact value by ulps.
#[test]
fn stated_point_tau_propagates_outward() {
    let (sc, sp) = scene_and_space((0.0, 0.0), 0.0);
    let delta = 0.1;
    let me = ModelError::Bounded(ApproachBounds {
        tau0_range: (12.5, 12.5),
        min_tau: 2.0 * delta,
    });
    let model = MotionModel::UniformApproach { tau0_guess: 12.5 };
    let mut cfg = approach_config(model, StateLayout::Full12, Shape::Parallelotope, 0.0, me);
    cfg.delta = delta;
    let mut tr = ContourTracker::new(sp.clone(), cfg).unwrap();
    // Points of the contour at the rounded times k delta: within 1e-13 px of the contour at the
    // exact times, far inside the 0.5 px bound.
    let run = points_run(
        &sc,
        &|k| delta * k as f64,
        &|k| 12.5 - delta * k as f64,
        &mut tr,
        7,
    );
    for (k, b) in run.iter().enumerate() {
        let (lo, _, hi) = b.expect("the exact data are consistent");
        // 12.5 - k delta = s + tail exactly (TwoProduct and TwoSum; the tail's own rounding is
        // of order u^2 and cannot reach a float boundary).
        let p = k as f64 * delta;
        let pe = (k as f64).mul_add(delta, -p);
        let s = 12.5 - p;
        let bb = s - 12.5;
        let s2 = (12.5 - (s - bb)) + (-p - bb);
        let tail = s2 - pe;
        assert!(
            lo - s <= tail && tail <= hi - s,
            "frame {k}: [{lo}, {hi}] misses 12.5 - k delta = {s} + {tail:e}"
        );
    }
}
