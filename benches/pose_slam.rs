//! Criterion benches of SE(2) set-membership SLAM (`PoseSlam`, heading as a state) and of the
//! exact contraction on static localization.
//!
//! - `pose_slam_step/{box,parallelotope}/15`: one step (predict with body-frame odometry and
//!   a turn bound + update with 15 landmarks seen, heading correction included, default 3
//!   passes). The robot stays put (odometry 0 ± 0.05 m, turn 0 ± 0.01 rad) at a heading of
//!   0.3 rad, so that the pre-generated scans can be cycled through forever; 40 landmarks in
//!   a disc of radius 30 m, range bound 0.05 + 0.002 d, bearing bound 0.02 rad; the map is
//!   warmed up before timing.
//! - `pose_slam_step/box_windows/15`: as `box/15` with six turn windows (32 to 1024 steps,
//!   as a MRCLAM calibration gives), the history full.
//! - `localization/{100,1000}`: static range-bearing localization (known heading, exact
//!   landmarks, range ±0.1 m, bearing ±0.02 rad, a 40 x 40 m prior box, N landmarks uniform in
//!   it): one `PoseSlam::update` with passes until no pass shrinks the set (at most 20). The
//!   resulting box area is printed once per N (the comparison with Codac:
//!   `benches/codac_compare.py`).

mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::nalgebra::Vector2;
use smest_core::slam::{
    HeadingInterval, OutlierPolicy, PoseSet, PoseSlam, PoseSlamOptions, RangeBearingBatch,
    TurnWindow,
};
use smest_core::{Box2, Parallelogram};

type Scan = RangeBearingBatch;

fn bench_step<S: PoseSet>(c: &mut Criterion, name: &str, pairs: bool, windows: &[TurnWindow]) {
    let mut rng = StdRng::seed_from_u64(7);
    let lms = common::disc_landmarks(&mut rng, 40, 30.0, 1.0);
    let truth = Vector2::new(0.01, -0.02);
    let scans: Vec<Scan> = (0..6)
        .map(|_| {
            let mut ids: Vec<usize> = (0..40).collect();
            for i in 0..15 {
                let j = rng.random_range(i..40);
                ids.swap(i, j);
            }
            ids.truncate(15);
            common::scan(&mut rng, &lms, &ids, truth, 0.3, |d| 0.05 + 0.002 * d, 0.02)
        })
        .collect();
    let mut s = PoseSlam::<S>::with_start(
        S::from_box(&Box2::from_center(Vector2::zeros(), Vector2::repeat(0.1)).unwrap()),
        HeadingInterval::new(0.25, 0.35).unwrap(),
        PoseSlamOptions {
            outliers: OutlierPolicy::Strict,
            pairs,
            ..Default::default()
        },
    )
    .unwrap();
    s.set_turn_windows(windows).unwrap();
    for _ in 0..(1 + windows.iter().map(|w| w.steps).max().unwrap_or(0) / 6).max(5) {
        for sc in &scans {
            s.predict(0.0, 0.0, 0.0, 0.05, 0.05, 0.01).unwrap();
            s.update(&sc.view()).unwrap();
        }
    }
    let mut g = c.benchmark_group("pose_slam_step");
    g.measurement_time(Duration::from_secs(3));
    let mut k = 0;
    g.bench_function(BenchmarkId::new(name, 15), |b| {
        b.iter(|| {
            k = (k + 1) % scans.len();
            s.predict(0.0, 0.0, 0.0, 0.05, 0.05, 0.01).unwrap();
            black_box(s.update(black_box(&scans[k].view())).unwrap())
        })
    });
    g.finish();
}

fn steps(c: &mut Criterion) {
    bench_step::<Box2>(c, "box", false, &[]);
    bench_step::<Parallelogram>(c, "parallelotope", false, &[]);
    bench_step::<Box2>(c, "box_pairs", true, &[]);
    let windows: Vec<TurnWindow> = [32, 64, 128, 256, 512, 1024]
        .iter()
        .map(|&steps| TurnWindow {
            steps,
            a: 5e-4,
            b: 0.1,
        })
        .collect();
    bench_step::<Box2>(c, "box_windows", false, &windows);
}

/// The static localization setup of the Codac comparison.
fn localization_setup(n: usize, seed: u64) -> (PoseSlam<Box2>, Scan, Vector2<f64>) {
    let mut rng = StdRng::seed_from_u64(seed);
    let lms: Vec<Vector2<f64>> = (0..n)
        .map(|_| Vector2::new(rng.random_range(-20.0..20.0), rng.random_range(-20.0..20.0)))
        .collect();
    let truth = Vector2::new(rng.random_range(-15.0..15.0), rng.random_range(-15.0..15.0));
    let ids: Vec<usize> = (0..n).collect();
    let sc = common::scan(&mut rng, &lms, &ids, truth, 0.0, |_| 0.1, 0.02);
    let mut s = PoseSlam::<Box2>::with_start(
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
        s.set_landmark(i, Box2::point(*l).unwrap()).unwrap();
    }
    (s, sc, truth)
}

fn localization(c: &mut Criterion) {
    let mut g = c.benchmark_group("localization");
    g.measurement_time(Duration::from_secs(3));
    for n in [100usize, 1000] {
        let (s0, sc, truth) = localization_setup(n, 11);
        let mut s = s0.clone();
        s.update(&sc.view()).unwrap();
        eprintln!(
            "localization N = {n}: box area {:.6} m^2, truth inside: {}",
            s.position().volume(),
            s.position().contains(&truth)
        );
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter_batched(
                || s0.clone(),
                |mut s| black_box(s.update(&sc.view()).unwrap()),
                criterion::BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, steps, localization);
criterion_main!(benches);
