//! The position-free heading from pairs of landmarks seen in one step (`PoseSlamOptions::
//! pairs`, `heading::pair_heading`): sound on random scenes (uncertain landmark sets,
//! a wide position set, an unknown heading, bounded noise: the truth stays inside, boxes and
//! parallelograms, strict and reject), and tighter than the bearings alone when the
//! position is poorly known.

mod common;

use common::config;
use nalgebra::Vector2;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::slam::{
    HeadingInterval, OutlierPolicy, PoseSet, PoseSlam, PoseSlamOptions, RangeBearingBatch,
};
use smest_core::{Box2, Parallelogram};

/// A scene: true pose, landmark sets (boxes around the truth), one step's measurements.
struct Scene {
    p: Vector2<f64>,
    theta: f64,
    sets: Vec<Box2>,
    batch: RangeBearingBatch,
    start: Box2,
}

fn scene(seed: u64, m: usize, lm_half: f64, p_half: f64, eps_r: f64, eps_b: f64) -> Scene {
    let mut rng = StdRng::seed_from_u64(seed);
    let p = Vector2::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
    let theta = rng.random_range(-10.0..10.0);
    let mut sets = Vec::new();
    let mut batch = RangeBearingBatch::default();
    for i in 0..m {
        let l = Vector2::new(rng.random_range(-8.0..8.0), rng.random_range(-8.0..8.0));
        let off = Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)) * lm_half;
        sets.push(Box2::from_center(l + off, Vector2::repeat(lm_half)).unwrap());
        let d = l - p;
        let r = d.norm() + rng.random_range(-1.0..1.0) * eps_r * 0.999;
        let b = d.y.atan2(d.x) - theta + rng.random_range(-1.0..1.0) * eps_b * 0.999;
        batch.push(i, r, b, eps_r, eps_b);
    }
    let c = p + Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)) * p_half;
    let start = Box2::from_center(c, Vector2::repeat(p_half)).unwrap();
    Scene {
        p,
        theta,
        sets,
        batch,
        start,
    }
}

/// The filter after one update of `s` from the start set and an unknown heading.
fn updated<S: PoseSet>(s: &Scene, options: PoseSlamOptions) -> PoseSlam<S> {
    let h = HeadingInterval::new(-4.0, 4.0).unwrap();
    let mut f = PoseSlam::<S>::with_start(S::from_box(&s.start), h, options).unwrap();
    for (i, b) in s.sets.iter().enumerate() {
        f.set_landmark(i, S::from_box(b)).unwrap();
    }
    f.update(&s.batch.view()).unwrap();
    f
}

fn check<S: PoseSet>(s: &Scene, options: PoseSlamOptions, what: &str) {
    let f = updated::<S>(s, options);
    assert!(
        f.heading().contains_direction(s.theta),
        "{what}: heading {:?} misses {}",
        f.heading(),
        s.theta
    );
    assert!(f.position().contains_point(&s.p), "{what}: position lost");
}

fn options(outliers: OutlierPolicy, pairs: bool) -> PoseSlamOptions {
    PoseSlamOptions {
        outliers,
        pairs,
        ..Default::default()
    }
}

proptest! {
    #![proptest_config(config(20))]

    #[test]
    fn pairs_keep_the_truth(seed in any::<u64>(), m in 2usize..=6, lm_half in 0.0f64..0.8, p_half in 0.0f64..4.0) {
        let s = scene(seed, m, lm_half, p_half, 0.3, 0.04);
        for policy in [OutlierPolicy::Strict, OutlierPolicy::Reject] {
            check::<Box2>(&s, options(policy, true), "box");
            check::<Parallelogram>(&s, options(policy, true), "parallelogram");
        }
    }
}

/// A wide position set (4 x 4 m) and exact landmarks: the bearings alone bound the heading
/// only to the angle the set subtends; the pairs cut it (median width ratio 0.63 over these
/// 20 scenes; never wider).
#[test]
fn pairs_bound_the_heading_without_the_position() {
    let mut ratios = Vec::new();
    for seed in 0..20 {
        let s = scene(seed, 4, 0.0, 2.0, 0.1, 0.02);
        let with = updated::<Box2>(&s, options(OutlierPolicy::Strict, true));
        let without = updated::<Box2>(&s, options(OutlierPolicy::Strict, false));
        assert!(with.heading().contains_direction(s.theta));
        assert!(with.heading().width() <= without.heading().width() + 1e-9);
        ratios.push(with.heading().width() / without.heading().width());
    }
    ratios.sort_by(f64::total_cmp);
    let median = ratios[ratios.len() / 2];
    assert!(median < 0.7, "median width ratio {median}: {ratios:?}");
}
