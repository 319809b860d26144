//! Time to contact, tracking (SPEC 7.2-7.4): soundness of the guaranteed tracker when the model
//! is exact, the model-invalidation event on mis-tuned runs, the Kalman baseline, the image
//! measurement stage against rendered frames, and hostile inputs.

mod common;
mod ttc_common;

use common::soundness_config;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::ttc::chi2::{chi2_quantile, unit_ball_volume};
use smest_core::ttc::image::{measure_edges, ApproachScene, EdgeSearch, GrayImage};
use smest_core::ttc::kalman::{matched_variances, CovarianceMatching, KalmanTracker};
use smest_core::ttc::tracker::{
    default_initial_half_widths, DEFAULT_LINEAR_HALF_WIDTH, DEFAULT_TRANSLATION_HALF_WIDTH,
};
use smest_core::ttc::{
    ContourTracker, ModelError, MotionModel, NormalColumns, ShapeSpace, StateLayout, TrackerConfig,
};
use smest_core::Shape;
use ttc_common::{approach_config, scene};

const M: usize = 8;

fn template() -> (Vec<f64>, Vec<f64>) {
    (0..M)
        .map(|i| {
            let th = std::f64::consts::TAU * i as f64 / M as f64;
            let r = 1.0 + 0.15 * (3.0 * th + 0.3).sin();
            (320.0 + 30.0 * r * th.cos(), 240.0 + 21.0 * r * th.sin())
        })
        .unzip()
}

fn space() -> ShapeSpace {
    let (x, y) = template();
    ShapeSpace::new(&x, &y, 3).unwrap()
}

/// The shared configuration with the plain model, `eps_v`, translation rates +-15 px/s.
fn config_for(
    layout: StateLayout,
    model: MotionModel,
    shape: Shape,
    eps_w: f64,
    eps_v: f64,
) -> TrackerConfig {
    let mut cfg = approach_config(model, layout, shape, eps_w, ModelError::None);
    cfg.eps_v = eps_v;
    if layout.offset() == 0 {
        let p = layout.shape_dim();
        (cfg.initial_half_widths[p], cfg.initial_half_widths[p + 1]) = (15.0, 15.0);
    }
    cfg
}

fn params(l: usize) -> Vec<f64> {
    (0..l).map(|k| k as f64 * M as f64 / l as f64).collect()
}

/// Noisy points of the full shape q at the parameters.
fn points(
    sp: &ShapeSpace,
    q: &[f64; 6],
    u: &[f64],
    eps: f64,
    rng: &mut StdRng,
) -> (Vec<f64>, Vec<f64>) {
    let (cx, cy) = sp.control_points(q);
    u.iter()
        .map(|t| {
            let (a, b) = sp.spline().point(&cx, &cy, *t).unwrap();
            // The measurement is computed here in floating point (about 1e-13 px of rounding at
            // image coordinates ~300 px): the extreme noise stays that far inside its bound.
            let eps = eps * (1.0 - 1e-12) - 1e-12;
            let mut e = || {
                if rng.random_bool(0.3) {
                    eps * if rng.random_bool(0.5) { 1.0 } else { -1.0 }
                } else {
                    rng.random_range(-eps..=eps)
                }
            };
            (a + e(), b + e())
        })
        .unzip()
}

fn true_tau(sp: &ShapeSpace, q: &[f64; 6], qd: &[f64; 6]) -> f64 {
    2.0 * sp.area(q) / sp.area_rate(q, qd)
}

/// The truth follows the tracker's own (linearized, discretized) model with bounded noise:
/// the truth must stay in every set and its tau within every bound.
fn exact_model_run(
    seed: u64,
    layout: StateLayout,
    model: MotionModel,
    shape: Shape,
) -> Result<(), TestCaseError> {
    let mut rng = StdRng::seed_from_u64(seed);
    let sp = space();
    let (eps_w, eps_v) = (rng.random_range(1e-4..3e-3), rng.random_range(0.05..1.0));
    let cfg = config_for(layout, model, shape, eps_w, eps_v);
    let n = layout.state_dim();
    let mut xi: Vec<f64> = (0..n)
        .map(|i| cfg.initial_center[i] + cfg.initial_half_widths[i] * rng.random_range(-1.0..=1.0))
        .collect();
    let mut tr = ContourTracker::new(sp.clone(), cfg).unwrap();
    let u = params(rng.random_range(6..20));
    for k in 0..16 {
        if k > 0 {
            let (a, g) = tr.transition().unwrap();
            let w: Vec<f64> = (0..layout.shape_dim())
                .map(|_| eps_w * rng.random_range(-1.0..=1.0))
                .collect();
            let x = nalgebra::DVector::from_vec(xi.clone());
            let next = &a * x + &g * nalgebra::DVector::from_vec(w);
            xi = next.iter().cloned().collect();
        }
        let (q, qd) = layout.expand(&xi).unwrap();
        let (xs, ys) = points(&sp, &q, &u, eps_v, &mut rng);
        let est = tr.step_points(&xs, &ys, &u).unwrap();
        prop_assert!(
            est.consistent,
            "frame {k}: empty set although the model is exact"
        );
        if !tr.set().contains(&nalgebra::DVector::from_vec(xi.clone())) {
            if let smest_core::StateSet::Parallelotope(p) = tr.set() {
                match p.strip_form() {
                    Some((pm, sv)) => {
                        let a = &pm * nalgebra::DVector::from_vec(xi.clone()) - sv;
                        eprintln!(
                            "coords {:?} eps_v {eps_v} l {}",
                            a.iter().map(|v| v.abs()).fold(0.0, f64::max),
                            u.len()
                        );
                    }
                    None => eprintln!("degenerate set"),
                }
            }
            prop_assert!(false, "frame {k}: truth outside the set");
        }
        let tb = est.tau.unwrap();
        if sp.area_rate(&q, &qd) > 0.0 {
            let t = true_tau(&sp, &q, &qd);
            prop_assert!(
                tb.min <= t && t <= tb.max,
                "frame {k}: tau {t} outside {tb:?}"
            );
        }
        prop_assert!(!tb.min.is_nan() && !tb.max.is_nan() && est.volume.is_finite());
    }
    Ok(())
}

proptest! {
    #![proptest_config(soundness_config(100))]
    #[test]
    fn sound_when_model_exact(seed in any::<u64>(), full in any::<bool>(), uniform in any::<bool>(), par in any::<bool>()) {
        let layout = if full { StateLayout::Full12 } else { StateLayout::Reduced8 };
        let model = if uniform { MotionModel::UniformApproach { tau0_guess: 12.5 } } else { MotionModel::RandomWalk };
        let shape = if par { Shape::Parallelotope } else { Shape::Box };
        exact_model_run(seed, layout, model, shape)?;
    }
}

/// The uniform approach of E9 (tau(0) = 12.5 s, frames every 0.5 s) from points, 12-state.
fn approach_run(
    guess: f64,
    layout: StateLayout,
    seed: u64,
) -> (Option<usize>, Vec<(f64, f64, f64)>) {
    let mut rng = StdRng::seed_from_u64(seed);
    let sp = space();
    let model = MotionModel::UniformApproach { tau0_guess: guess };
    let cfg = config_for(layout, model, Shape::Parallelotope, 1e-3, 0.5);
    let mut tr = ContourTracker::new(sp.clone(), cfg).unwrap();
    let u = params(16);
    let mut out = Vec::new();
    for k in 0..21 {
        let t = 0.5 * k as f64;
        let s = 1.0 / (1.0 - t / 12.5);
        let q = [0.0, 0.0, s, s, 0.0, 0.0];
        let (xs, ys) = points(&sp, &q, &u, 0.5, &mut rng);
        let est = tr.step_points(&xs, &ys, &u).unwrap();
        if let Some(tb) = est.tau {
            out.push((tb.min, 12.5 - t, tb.max));
        }
    }
    (tr.invalidated_at(), out)
}

#[test]
fn invalidation_fires_on_mistuned_runs() {
    for layout in [StateLayout::Full12, StateLayout::Reduced8] {
        for seed in 0..3 {
            for guess in [9.5, 15.5] {
                let (inv, _) = approach_run(guess, layout, seed);
                assert!(
                    inv.is_some(),
                    "{layout:?}, guess {guess}, seed {seed}: never invalidated"
                );
            }
            let (inv, bounds) = approach_run(12.5, layout, seed);
            assert_eq!(
                inv, None,
                "{layout:?}, correct guess, seed {seed}: invalidated"
            );
            // The linearized model covers the true motion here (eps_w = 1e-3 over 10 s).
            for (k, (lo, t, hi)) in bounds.iter().enumerate() {
                assert!(lo <= t && t <= hi, "frame {k}: {lo} <= {t} <= {hi}");
            }
        }
    }
}

#[test]
fn after_invalidation_every_frame_is_inconsistent() {
    let sp = space();
    let cfg = config_for(
        StateLayout::Full12,
        MotionModel::RandomWalk,
        Shape::Parallelotope,
        1e-3,
        0.5,
    );
    let mut tr = ContourTracker::new(sp.clone(), cfg).unwrap();
    let u = params(8);
    let mut rng = StdRng::seed_from_u64(1);
    let q0 = [0.0, 0.0, 1.0, 1.0, 0.0, 0.0];
    let (xs, ys) = points(&sp, &q0, &u, 0.5, &mut rng);
    assert!(tr.step_points(&xs, &ys, &u).unwrap().consistent);
    let far: Vec<f64> = xs.iter().map(|x| x + 100.0).collect();
    let e = tr.step_points(&far, &ys, &u).unwrap();
    assert!(!e.consistent && e.tau.is_none() && e.volume == 0.0);
    assert_eq!(tr.invalidated_at(), Some(1));
    let e = tr.step_points(&xs, &ys, &u).unwrap();
    assert!(!e.consistent);
    assert_eq!(tr.frame_count(), 3);
    assert!(tr.set().volume() > 0.0, "the last consistent set is kept");
}

#[test]
fn chi2_and_matching() {
    // scipy.stats.chi2.ppf values.
    for (d, p, v) in [
        (12, 0.99, 26.216967305535853),
        (8, 0.99, 20.090235029663233),
        (12, 0.999, 32.90949040736021),
        (8, 0.999, 26.12448155837614),
        (1, 0.99, 6.6348966010212145),
        (64, 0.999, 104.71632526304057),
    ] {
        let q = chi2_quantile(d, p).unwrap();
        assert!((q - v).abs() < 1e-9 * v, "chi2({d}, {p}) = {q}, want {v}");
    }
    assert!((unit_ball_volume(2) - std::f64::consts::PI).abs() < 1e-14);
    assert!((unit_ball_volume(3) - 4.0 / 3.0 * std::f64::consts::PI).abs() < 1e-14);
    let eps = [0.5, 2.0, 1.0];
    let inner = matched_variances(&eps, CovarianceMatching::Inner).unwrap();
    let q = chi2_quantile(3, 0.99).unwrap();
    for (v, e) in inner.iter().zip(&eps) {
        assert!(
            (v * q - e * e).abs() < 1e-12,
            "99% ellipsoid semi-axes = eps"
        );
    }
    let eq = matched_variances(&eps, CovarianceMatching::EqualVolume).unwrap();
    let vol: f64 = unit_ball_volume(3) * eq.iter().map(|v| (v * q).sqrt()).product::<f64>();
    assert!((vol - 8.0 * 1.0).abs() < 1e-12, "equal volume: {vol}");
    assert!(
        chi2_quantile(0, 0.5).is_err()
            && chi2_quantile(3, 1.0).is_err()
            && chi2_quantile(3, f64::NAN).is_err()
    );
}

#[test]
fn kalman_tracks_the_approach() {
    let sp = space();
    for matching in [CovarianceMatching::Inner, CovarianceMatching::EqualVolume] {
        let model = MotionModel::UniformApproach { tau0_guess: 12.5 };
        let cfg = config_for(StateLayout::Full12, model, Shape::Box, 1e-3, 0.5);
        let mut kf = KalmanTracker::new(sp.clone(), cfg, matching, 0.999).unwrap();
        let u = params(16);
        let mut rng = StdRng::seed_from_u64(5);
        let mut last = None;
        for k in 0..21 {
            let t = 0.5 * k as f64;
            let s = 1.0 / (1.0 - t / 12.5);
            let (xs, ys) = points(&sp, &[0.0, 0.0, s, s, 0.0, 0.0], &u, 0.5, &mut rng);
            last = Some((kf.step_points(&xs, &ys, &u).unwrap(), 12.5 - t));
        }
        let (e, t) = last.unwrap();
        let tb = e.tau.unwrap();
        assert!(
            (tb.nominal - t).abs() < 0.2,
            "{matching:?}: nominal {} vs {t}",
            tb.nominal
        );
        assert!(tb.min < tb.max);
    }
}

#[test]
fn tracker_end_to_end_from_frames() {
    for target in [(0.0, 0.0), (0.63, 0.05)] {
        let sc = scene(target, 0.02);
        let (tx, ty) = sc.contour_control_points(0.0).unwrap();
        let sp = ShapeSpace::new(&tx, &ty, 3).unwrap();
        let model = MotionModel::UniformApproach { tau0_guess: 12.5 };
        let mut cfg = config_for(StateLayout::Full12, model, Shape::Parallelotope, 1e-3, 0.5);
        cfg.initial_half_widths[6] = 20.0;
        cfg.initial_half_widths[7] = 20.0;
        let mut tr = ContourTracker::new(sp, cfg).unwrap();
        let u = params(32);
        for k in 0..21 {
            let t = 0.5 * k as f64;
            let img = sc.render(t, k).unwrap();
            let (e, edges) = tr.step_frame(&img, &u, &EdgeSearch::default()).unwrap();
            assert!(e.consistent, "target {target:?}, frame {k}: invalidated");
            assert!(edges.len() >= 28);
            let tb = e.tau.unwrap();
            assert!(
                tb.min <= 12.5 - t && 12.5 - t <= tb.max,
                "frame {k}: {tb:?}"
            );
        }
    }
}

#[test]
fn hostile_inputs() {
    let sp = space();
    let model = MotionModel::UniformApproach { tau0_guess: 12.5 };
    let good = config_for(StateLayout::Full12, model, Shape::Parallelotope, 1e-3, 0.5);
    for bad in [
        TrackerConfig {
            delta: 0.0,
            ..good.clone()
        },
        TrackerConfig {
            delta: f64::NAN,
            ..good.clone()
        },
        TrackerConfig {
            eps_v: -1.0,
            ..good.clone()
        },
        TrackerConfig {
            eps_w: vec![1e-3; 4],
            ..good.clone()
        },
        TrackerConfig {
            eps_w: vec![-1e-3; 6],
            ..good.clone()
        },
        TrackerConfig {
            model: MotionModel::UniformApproach { tau0_guess: 0.0 },
            ..good.clone()
        },
        TrackerConfig {
            model: MotionModel::UniformApproach {
                tau0_guess: f64::INFINITY,
            },
            ..good.clone()
        },
        TrackerConfig {
            initial_center: vec![0.0; 8],
            ..good.clone()
        },
        TrackerConfig {
            initial_half_widths: vec![-1.0; 12],
            ..good.clone()
        },
    ] {
        assert!(
            ContourTracker::new(sp.clone(), bad.clone()).is_err(),
            "{bad:?}"
        );
    }
    let mut tr = ContourTracker::new(sp.clone(), good.clone()).unwrap();
    let u = params(4);
    assert!(tr.step_points(&[1.0; 4], &[1.0; 3], &u).is_err());
    assert!(tr.step_points(&[f64::NAN; 4], &[1.0; 4], &u).is_err());
    assert!(tr
        .step_points(&[1.0; 4], &[1.0; 4], &[f64::INFINITY; 4])
        .is_err());
    assert!(tr
        .step_normals(&NormalColumns {
            x: vec![1.0],
            y: vec![1.0],
            nx: vec![1.0],
            ny: vec![0.0],
            params: vec![0.0],
            bounds: vec![-1.0],
        })
        .is_err());
    // No measurements at all: prediction only, still consistent.
    let e = tr.step_points(&[], &[], &[]).unwrap();
    assert!(e.consistent);
    // A guess that predicts contact within the period: an error, not a NaN.
    let soon = TrackerConfig {
        model: MotionModel::UniformApproach { tau0_guess: 1e-3 },
        ..good.clone()
    };
    let mut tr = ContourTracker::new(sp.clone(), soon).unwrap();
    let _ = tr.step_points(&[], &[], &[]).unwrap();
    assert!(tr.step_points(&[], &[], &[]).is_err());
    // Images.
    assert!(GrayImage::new(1, 5, vec![0.0; 5]).is_err());
    assert!(GrayImage::new(3, 3, vec![0.0; 8]).is_err());
    assert!(GrayImage::new(2, 2, vec![0.0, 1.0, f64::NAN, 0.0]).is_err());
    let img = GrayImage::new(4, 4, vec![0.5; 16]).unwrap();
    let q = [0.0, 0.0, 1.0, 1.0, 0.0, 0.0];
    // Contour outside a tiny image: nothing found, no error.
    assert!(
        measure_edges(&img, &sp, &q, &params(8), &[5.0; 8], &EdgeSearch::default())
            .unwrap()
            .is_empty()
    );
    assert!(measure_edges(&img, &sp, &q, &params(8), &[5.0; 7], &EdgeSearch::default()).is_err());
    let sc = scene((0.0, 0.0), 0.0);
    assert!(sc.render(12.5, 0).is_err(), "at contact");
    assert!(ApproachScene {
        tau0: -1.0,
        ..sc.clone()
    }
    .render(0.0, 0)
    .is_err());
    assert!(ApproachScene {
        width: 1,
        ..sc.clone()
    }
    .render(0.0, 0)
    .is_err());
    assert!(ApproachScene {
        outline_y: vec![0.0; 3],
        ..sc
    }
    .render(0.0, 0)
    .is_err());
}

#[test]
fn default_half_widths_follow_the_template_radius() {
    // A circle of radius 10 about (5, -3): translation rates +-5 per second.
    let (x, y): (Vec<f64>, Vec<f64>) = (0..M)
        .map(|i| {
            let th = std::f64::consts::TAU * i as f64 / M as f64;
            (5.0 + 10.0 * th.cos(), -3.0 + 10.0 * th.sin())
        })
        .unzip();
    let space = ShapeSpace::new(&x, &y, 3).unwrap();
    let (cx, cy) = space.reference();
    let radius = x
        .iter()
        .zip(&y)
        .map(|(a, b)| (a - cx).hypot(b - cy))
        .fold(0.0, f64::max);
    assert!(radius > 9.0 && radius < 11.0, "{radius}");
    let (t, l) = (DEFAULT_TRANSLATION_HALF_WIDTH, DEFAULT_LINEAR_HALF_WIDTH);
    let full = default_initial_half_widths(&space, &x, &y, StateLayout::Full12);
    let r = radius / 2.0;
    assert_eq!(full, vec![t, t, l, l, l, l, r, r, l, l, l, l]);
    let reduced = default_initial_half_widths(&space, &x, &y, StateLayout::Reduced8);
    assert_eq!(reduced, vec![l; 8]);
}
