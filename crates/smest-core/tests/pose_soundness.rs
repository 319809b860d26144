//! SE(2) SM-SLAM soundness: on random worlds with unknown heading from the start
//! pose, bounded odometry and measurement noise, the true position, heading and every bounded
//! landmark stay inside their sets at every step — boxes and parallelograms, strict (with
//! and without the landmark pairs) and q-relaxed policies, and (with injected gross
//! outliers) the q-relaxed guarantee.

mod common;
mod slam_common;

use common::config;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use slam_common::pose::{pose_world, run_pose, strict, PoseParams, PoseWorld};
use smest_core::slam::{OutlierPolicy, PoseSet, PoseSlam, PoseSlamOptions};
use smest_core::{Box2, Parallelogram};

fn run<S: PoseSet>(w: &PoseWorld, options: PoseSlamOptions, what: &str) -> PoseSlam<S> {
    run_pose(w, options, &[], what)
}

proptest! {
    #![proptest_config(config(100))]

    /// Strict policy, every landmark seen or a random share of them.
    #[test]
    fn truth_inside_strict(seed in any::<u64>(), m in 0usize..=8, steps in 1usize..=25, vis in 0.3f64..=1.0) {
        let w = pose_world(seed, PoseParams { m, steps, visibility: vis });
        run::<Box2>(&w, strict(), "box");
        run::<Parallelogram>(&w, strict(), "parallelogram");
        let pairs = PoseSlamOptions { pairs: true, ..strict() };
        run::<Box2>(&w, pairs, "box, pairs");
        run::<Parallelogram>(&w, pairs, "parallelogram, pairs");
    }

    /// The reject policy never flags clean data; passes = 1 and 6 alike.
    #[test]
    fn truth_inside_reject(seed in any::<u64>(), m in 1usize..=8, steps in 1usize..=25, passes in 1usize..=6) {
        let w = pose_world(seed, PoseParams { m, steps, visibility: 0.8 });
        let o = PoseSlamOptions { passes, ..Default::default() };
        run::<Box2>(&w, o, "box");
        run::<Parallelogram>(&w, o, "parallelogram");
    }

    /// The cell phase (joint position-heading contraction) keeps the truth too, in both
    /// policies and shapes; the heading is checked as a direction (mod 2 pi).
    #[test]
    fn truth_inside_with_cells(seed in any::<u64>(), m in 1usize..=8, steps in 1usize..=25, vis in 0.3f64..=1.0) {
        let w = pose_world(seed, PoseParams { m, steps, visibility: vis });
        for outliers in [OutlierPolicy::Strict, OutlierPolicy::Reject] {
            let o = PoseSlamOptions { outliers, cells: true, ..Default::default() };
            run::<Box2>(&w, o, "box, cells");
            run::<Parallelogram>(&w, o, "parallelogram, cells");
        }
    }

    /// q-relaxed intersection with up to q gross outliers per step: the position and the
    /// heading keep the truth (the landmarks touched by an outlier are not checked).
    #[test]
    fn relaxed_keeps_truth_with_q_outliers(seed in any::<u64>(), m in 3usize..=8, steps in 1usize..=20, q in 1usize..=2) {
        let mut w = pose_world(seed, PoseParams { m, steps, visibility: 1.0 });
        let mut rng = StdRng::seed_from_u64(seed ^ 0xabc);
        // Every landmark gets an exact prior (a known map), so that an outlier cannot
        // corrupt a landmark set; then corrupt up to q measurements per step.
        for scan in &mut w.scans {
            for _ in 0..rng.random_range(0..=q) {
                let j = rng.random_range(0..scan.ids.len());
                scan.ranges[j] += rng.random_range(2.0..10.0);
                scan.bearings[j] += rng.random_range(0.5..2.5);
            }
        }
        for policy in [OutlierPolicy::Strict, OutlierPolicy::Reject] {
            let o = PoseSlamOptions { outliers: policy, q: q as f64, recovery: false, ..Default::default() };
            let mut s = PoseSlam::<Box2>::new(o).unwrap();
            for (i, l) in w.landmarks.iter().enumerate() {
                s.set_landmark(i, Box2::point(*l).unwrap()).unwrap();
            }
            for k in 0..w.odo.len() {
                let (od, b) = (w.odo[k], w.bounds[k]);
                s.predict(od[0], od[1], od[2], b[0], b[1], b[2]).unwrap();
                s.update(&w.scans[k].view()).unwrap();
                prop_assert!(s.position().contains(&w.path[k + 1]), "step {k}: {:?} outside {:?}", w.path[k + 1], s.position());
                prop_assert!(s.heading().contains(w.theta[k + 1]), "step {k}: heading {} outside {:?}", w.theta[k + 1], s.heading());
            }
        }
    }
}

/// Without any measurement the sets grow but keep the truth, over many turns (the heading
/// interval passes 2 pi; it is never wrapped).
#[test]
fn dead_reckoning_over_many_turns() {
    let mut s = PoseSlam::<Box2>::new(strict()).unwrap();
    let (mut p, mut th) = (smest_core::nalgebra::Vector2::zeros(), 0.0f64);
    for _ in 0..400 {
        let (c, sn) = (th.cos(), th.sin());
        p += smest_core::nalgebra::Vector2::new(c * 0.3, sn * 0.3);
        th += 0.1;
        s.predict(0.3, 0.0, 0.1, 0.01, 0.01, 0.01).unwrap();
        assert!(s.position().contains(&p));
        assert!(s.heading().contains(th));
    }
    assert!(s.heading().lower() > 30.0 && s.heading().width() < 8.1);
}
