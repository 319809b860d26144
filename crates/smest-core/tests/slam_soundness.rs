//! SM-SLAM soundness (SPEC 9): over thousands of random worlds and paths, the true robot
//! position and every bounded landmark stay inside their sets at every step — boxes (Table
//! 4.1) and parallelograms (Table 4.2), all landmarks seen and partial visibility, unbounded
//! initial landmarks and priors, every measurement and the m_bar nearest only.

mod common;
mod slam_common;

use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::SeedableRng;
use slam_common::{assert_truth_inside, prior_box, world, Params, World};
use smest_core::slam::SlamSet;
use smest_core::{Box2, BoxSlam, Parallelogram, ParallelotopeSlam, Slam, SlamOptions};

use common::soundness_config;

fn run<S: SlamSet>(w: &World, priors: Option<u64>, options: SlamOptions) -> Slam<S> {
    let mut s = Slam::<S>::new(w.landmarks.len(), options).unwrap();
    if let Some(seed) = priors {
        let mut rng = StdRng::seed_from_u64(seed);
        for (i, l) in w.landmarks.iter().enumerate() {
            if i % 2 == 0 {
                s.set_prior(i, S::from_box(&prior_box(&mut rng, l)))
                    .unwrap();
            }
        }
    }
    let what = S::SHAPE.name();
    assert_truth_inside(&s, w, 0, what);
    for k in 0..w.u.len() {
        s.predict(&w.u[k], &w.eps_u[k]).unwrap();
        let n = s.update(&w.scans[k].view()).unwrap();
        assert_eq!(n, 0, "{what}: no outlier may be flagged on clean data");
        assert_truth_inside(&s, w, k + 1, what);
        assert!(s.robot().area().is_finite());
    }
    s
}

fn both(w: &World, priors: Option<u64>, options: SlamOptions) {
    let b = run::<Box2>(w, priors, options);
    let p = run::<Parallelogram>(w, priors, options);
    // Seen landmarks are bounded after the run, in both classes alike.
    for i in 0..w.landmarks.len() {
        assert_eq!(b.landmark(i).is_some(), p.landmark(i).is_some());
    }
}

proptest! {
    #![proptest_config(soundness_config(4))]

    /// All landmarks seen at every step, unbounded at the start (E6's setting).
    #[test]
    fn all_seen_unbounded(seed in any::<u64>(), m in 1usize..=12, steps in 1usize..=30) {
        let w = world(seed, Params { m, steps, visibility: 1.0, zero_bounds: true });
        both(&w, None, SlamOptions::default());
    }

    /// Partial visibility (each landmark seen with probability 0.4 per step).
    #[test]
    fn partial_visibility(seed in any::<u64>(), m in 1usize..=15, steps in 1usize..=30) {
        let w = world(seed, Params { m, steps, visibility: 0.4, zero_bounds: false });
        both(&w, None, SlamOptions::default());
    }

    /// Every other landmark starts from a prior box (the others unbounded).
    #[test]
    fn priors(seed in any::<u64>(), m in 1usize..=12, steps in 1usize..=25) {
        let w = world(seed, Params { m, steps, visibility: 0.6, zero_bounds: true });
        both(&w, Some(seed ^ 0x5eed), SlamOptions::default());
    }

    /// Only the m_bar nearest measurements per step (and robust mode on clean data: nothing
    /// may be flagged).
    #[test]
    fn nearest_and_robust(seed in any::<u64>(), m in 1usize..=12, steps in 1usize..=25, m_bar in 1usize..=4) {
        let w = world(seed, Params { m, steps, visibility: 0.8, zero_bounds: false });
        both(&w, None, SlamOptions { robust: true, nearest: Some(m_bar), ..Default::default() });
    }
}

/// A long run (E6-like: 300 steps, 10 landmarks all seen): sets stay sound and bounded.
#[test]
fn long_run_stays_sound() {
    for seed in 0..3u64 {
        let w = world(
            seed,
            Params {
                m: 10,
                steps: 300,
                visibility: 1.0,
                zero_bounds: false,
            },
        );
        let b: BoxSlam = run(&w, None, SlamOptions::default());
        let p: ParallelotopeSlam = run(&w, None, SlamOptions::default());
        assert!(b.robot().area().is_finite() && p.robot().area().is_finite());
    }
}
