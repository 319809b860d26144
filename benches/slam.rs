//! Criterion benches of set-membership SLAM (SPEC 5): one step (predict + update) versus the
//! number of landmarks m, with every landmark seen and with 10 seen, boxes and parallelograms.
//!
//! World: m landmarks uniform in a disc of radius 50 m around a robot that stays put (u = 0,
//! |w_i| <= 0.05 m), so that pre-generated scans can be cycled through forever without ever
//! contradicting the filter. Range bound 0.01 + 0.001 d^2, bearing bound 0.02 rad, noise
//! uniform within the bounds. `SCANS` scans are generated per configuration; the filter is
//! warmed up on all of them (every landmark bounded) before timing.

mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::nalgebra::Vector2;
use smest_core::slam::{RangeBearingBatch, SlamSet};
use smest_core::{Box2, Parallelogram, Slam, SlamOptions};

const SCANS: usize = 4;

type Scan = RangeBearingBatch;

fn scans(m: usize, seen: Option<usize>, seed: u64) -> Vec<Scan> {
    let mut rng = StdRng::seed_from_u64(seed);
    let lms = common::disc_landmarks(&mut rng, m, 50.0, 0.5);
    let truth = Vector2::new(0.013, -0.021);
    (0..SCANS)
        .map(|_| {
            let ids: Vec<usize> = match seen {
                None => (0..m).collect(),
                Some(k) => (0..k).map(|_| rng.random_range(0..m)).collect(),
            };
            common::scan(
                &mut rng,
                &lms,
                &ids,
                truth,
                0.0,
                |d| 0.01 + 0.001 * d * d,
                0.02,
            )
        })
        .collect()
}

fn bench_shape<S: SlamSet>(c: &mut Criterion, name: &str) {
    let u = Vector2::zeros();
    let eps_u = Vector2::new(0.05, 0.05);
    for (label, seen) in [("all seen", None), ("10 seen", Some(10))] {
        let mut group = c.benchmark_group(format!("slam step {name}, {label}"));
        for m in [10usize, 100, 1_000, 10_000, 100_000] {
            if m >= 10_000 && seen.is_none() {
                group.sample_size(10);
            } else {
                group.sample_size(50);
            }
            let sc = scans(m, seen, m as u64);
            let mut slam = Slam::<S>::new(m, SlamOptions::default()).unwrap();
            // Warm up: every landmark of the scans bounded, the sets at their steady size.
            for _ in 0..3 {
                for s in &sc {
                    slam.predict(&u, &eps_u).unwrap();
                    slam.update(&s.view()).unwrap();
                }
            }
            group.throughput(Throughput::Elements(sc[0].ids.len() as u64));
            let mut k = 0;
            group.bench_with_input(BenchmarkId::from_parameter(m), &m, |b, _| {
                b.iter(|| {
                    slam.predict(&u, &eps_u).unwrap();
                    slam.update(black_box(&sc[k % SCANS].view())).unwrap();
                    k += 1;
                })
            });
        }
        group.finish();
    }
}

fn slam_steps(c: &mut Criterion) {
    bench_shape::<Box2>(c, "box");
    bench_shape::<Parallelogram>(c, "parallelogram");
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = slam_steps
}
criterion_main!(benches);
