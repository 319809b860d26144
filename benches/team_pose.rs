//! Criterion bench of the blind team filter (`TeamPoseSlam`, boxes).
//!
//! `team_pose_step/box/5x15`: one team step of 5 robots: each predicts (body-frame odometry 0
//! ± 0.05 m, turn 0 ± 0.01 rad) and sees 15 of 40 landmarks (disc of radius 30 m, range bound
//! 0.05 + 0.002 d, bearing bound 0.02 rad), and robots 0-3 each sight the next robot (4
//! sightings: heading correction and the exact two-sided contraction); default options (reject,
//! 3 passes). The robots stay put at known headings so that the pre-generated batches can be
//! cycled through; every robot is linked and the map warmed up before timing.

mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::nalgebra::Vector2;
use smest_core::slam::{HeadingInterval, PoseSlamOptions, TeamBatch, TeamPoseSlam};
use smest_core::Box2;

const N: usize = 5;

type Batch = TeamBatch;

fn bench_step(c: &mut Criterion) {
    let mut rng = StdRng::seed_from_u64(11);
    let lms = common::disc_landmarks(&mut rng, 40, 30.0, 1.0);
    let pos: Vec<Vector2<f64>> = (0..N)
        .map(|i| Vector2::new(2.0 * i as f64, 1.0 - i as f64))
        .collect();
    let head: Vec<f64> = (0..N).map(|i| 0.3 * i as f64).collect();
    let measure = |b: &mut Batch, rng: &mut StdRng, o: usize, t: usize, q: Vector2<f64>| {
        let d = q.norm();
        let er = 0.05 + 0.002 * d;
        let r = d + rng.random_range(-er..er);
        let bearing = q.y.atan2(q.x) - head[o] + rng.random_range(-0.02..0.02);
        b.push(o, t, r, bearing, er, 0.02);
    };
    let batches: Vec<Batch> = (0..6)
        .map(|_| {
            let mut b = Batch::default();
            for o in 0..N {
                let mut ids: Vec<usize> = (0..40).collect();
                for i in 0..15 {
                    let j = rng.random_range(i..40);
                    ids.swap(i, j);
                }
                for &h in &ids[..15] {
                    measure(&mut b, &mut rng, o, N + h, lms[h] - pos[o]);
                }
                if o + 1 < N {
                    measure(&mut b, &mut rng, o, o + 1, pos[o + 1] - pos[o]);
                }
            }
            b
        })
        .collect();
    let mut s = TeamPoseSlam::<Box2>::new(N, PoseSlamOptions::default()).unwrap();
    for i in 1..N {
        let b = Box2::from_center(pos[i], Vector2::repeat(0.1)).unwrap();
        let h = HeadingInterval::new(head[i] - 0.05, head[i] + 0.05).unwrap();
        s.set_robot(i, b, h).unwrap();
    }
    let step = |s: &mut TeamPoseSlam<Box2>, b: &Batch| {
        for i in 0..N {
            s.predict(i, 0.0, 0.0, 0.0, 0.05, 0.05, 0.01).unwrap();
        }
        s.update(&b.view()).unwrap()
    };
    for _ in 0..5 {
        for b in &batches {
            step(&mut s, b);
        }
    }
    let mut g = c.benchmark_group("team_pose_step");
    g.measurement_time(Duration::from_secs(3));
    let mut k = 0;
    g.bench_function(BenchmarkId::new("box", "5x15"), |bch| {
        bch.iter(|| {
            k = (k + 1) % batches.len();
            black_box(step(&mut s, black_box(&batches[k])))
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = bench_step
}
criterion_main!(benches);
