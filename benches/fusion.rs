//! Criterion benches of map fusion (SPEC 6.2) and the team filter (SPEC 6.1).
//!
//! - `fuse_maps` for N = 5, 10, 50, 200 features and k = 2..6 self-centered sensor maps (the E7
//!   setting: every robot measures every feature; the first k features are the robots).
//!   Target: N = 50 in <= 20 ms. For k = 4 also the exact assignment-dual solver.
//! - One team step (`TeamSlam::step`: 4 time updates + steps 2-4) with 4 robots and 10 / 100
//!   landmarks, every robot measuring every other feature. Each iteration starts from a clone
//!   of the same prepared filter (outside the timed part), with consistent measurements.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::fuse_maps;
use smest_core::fusion::{
    fuse_maps_with, self_centered_map, BoxMap, FusionMethod, RangeBearing, Target, TeamSlam,
};
use smest_core::nalgebra::Vector2;

fn features(rng: &mut StdRng, n: usize, side: f64) -> Vec<Vector2<f64>> {
    (0..n)
        .map(|_| Vector2::new(rng.random_range(0.0..side), rng.random_range(0.0..side)))
        .collect()
}

/// Every robot `0..n_robots` measures every other feature, noise inside the bounds.
fn measurements(rng: &mut StdRng, x: &[Vector2<f64>], n_robots: usize) -> Vec<RangeBearing> {
    let mut z = Vec::new();
    let eps_t = 3f64.to_radians();
    for j in 0..n_robots {
        for (f, p) in x.iter().enumerate() {
            if f == j {
                continue;
            }
            let d = p - x[j];
            let r = d.norm();
            let e = 0.002 * r * r + 0.01;
            z.push(RangeBearing {
                observer: j,
                target: Target::from_feature(f, n_robots),
                range: r + e * rng.random_range(-0.9..0.9),
                bearing: d.y.atan2(d.x) + eps_t * rng.random_range(-0.9..0.9),
                eps_range: e,
                eps_bearing: eps_t,
            });
        }
    }
    z
}

fn bench_fusion(c: &mut Criterion) {
    let mut g = c.benchmark_group("fuse_maps");
    g.warm_up_time(Duration::from_secs(1));
    for &n in &[5usize, 10, 50, 200] {
        for k in 2..=6usize {
            if n == 200 && k % 2 == 1 {
                continue; // the N = 200 LPs are slow; k = 2, 4, 6 show the trend
            }
            let mut rng = StdRng::seed_from_u64((n * 10 + k) as u64);
            let x = features(&mut rng, n.max(k), 20.0);
            let z = measurements(&mut rng, &x, k);
            let maps: Vec<BoxMap> = (0..k)
                .map(|j| self_centered_map(k, n.max(k) - k, j, &z).unwrap())
                .collect();
            if n >= 200 {
                g.sample_size(10);
            } else {
                g.sample_size(20);
            }
            g.bench_with_input(BenchmarkId::new(format!("N{n}"), k), &maps, |b, maps| {
                b.iter(|| black_box(fuse_maps(black_box(maps)).unwrap()))
            });
            if k == 4 {
                let id = BenchmarkId::new(format!("assignment_N{n}"), k);
                g.bench_with_input(id, &maps, |b, maps| {
                    b.iter(|| {
                        black_box(
                            fuse_maps_with(black_box(maps), FusionMethod::Assignment).unwrap(),
                        )
                    })
                });
            }
        }
    }
    g.finish();
}

fn bench_team(c: &mut Criterion) {
    let mut g = c.benchmark_group("team_step");
    for &m in &[10usize, 100] {
        let n = 4;
        let mut rng = StdRng::seed_from_u64(m as u64);
        let x = features(&mut rng, n + m, 40.0);
        let z0 = measurements(&mut rng, &x, n);
        let mut team = TeamSlam::new(n, m, true).unwrap();
        team.initialize_by_fusion(&z0).unwrap();
        // The robots stay put (zero odometry, small bound): measurements stay consistent.
        let u = vec![Vector2::zeros(); n];
        let eps = vec![Vector2::repeat(0.1); n];
        let z = measurements(&mut rng, &x, n);
        team.step(&u, &eps, &z).unwrap();
        g.bench_function(BenchmarkId::new("robots4_landmarks", m), |b| {
            b.iter_batched_ref(
                || team.clone(),
                |t| black_box(t.step(&u, &eps, &z).unwrap()),
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, bench_fusion, bench_team);
criterion_main!(benches);
