//! Helpers shared by the criterion benches: the criterion configuration, seeded random
//! systems and simulated range-and-bearing scans. Every generator draws from the caller's
//! seeded RNG in a fixed order, so each bench sees the same data on every run.
#![allow(dead_code)]

use std::time::Duration;

use criterion::Criterion;
use rand::rngs::StdRng;
use rand::Rng;
use smest_core::nalgebra::{DMatrix, Vector2};
use smest_core::slam::RangeBearingBatch;

/// The criterion configuration of the kernel, filter and ttc benches: 1 s warm-up, 2 s of
/// measurement per bench.
pub fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2))
}

/// A random n x n orthogonal matrix (Q of the QR factorisation of a uniform [-1, 1) matrix).
pub fn random_orthogonal(n: usize, rng: &mut StdRng) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0))
        .qr()
        .q()
}

/// A stable, dense n x n system matrix: rotation-like 2 x 2 blocks scaled by 0.98 (spectral
/// radius 0.98), expressed in a random orthonormal basis.
pub fn stable_matrix(n: usize, rng: &mut StdRng) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(n, n);
    let mut i = 0;
    while i + 1 < n {
        let th: f64 = rng.random_range(0.05..0.5);
        let (s, c) = th.sin_cos();
        a[(i, i)] = 0.98 * c;
        a[(i, i + 1)] = -0.98 * s;
        a[(i + 1, i)] = 0.98 * s;
        a[(i + 1, i + 1)] = 0.98 * c;
        i += 2;
    }
    if i < n {
        a[(i, i)] = 0.98;
    }
    let q = random_orthogonal(n, rng);
    &q * a * q.transpose()
}

/// `m` landmarks uniform (by area) in the annulus of radii `inner` and `inner + radius`
/// around the origin.
pub fn disc_landmarks(rng: &mut StdRng, m: usize, radius: f64, inner: f64) -> Vec<Vector2<f64>> {
    (0..m)
        .map(|_| {
            let r = radius * rng.random::<f64>().sqrt() + inner;
            let a: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            Vector2::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

/// The scan of the landmarks `ids` from `truth` at `heading`: range bound `er(d)` at range
/// d, bearing bound `eb`, noise uniform within 0.999 of the bounds (bearings relative to
/// `heading`; 0 gives absolute bearings).
pub fn scan(
    rng: &mut StdRng,
    lms: &[Vector2<f64>],
    ids: &[usize],
    truth: Vector2<f64>,
    heading: f64,
    er: impl Fn(f64) -> f64,
    eb: f64,
) -> RangeBearingBatch {
    let mut s = RangeBearingBatch::default();
    for &i in ids {
        let q = lms[i] - truth;
        let d = q.norm();
        let e = er(d);
        let range = d + rng.random_range(-e..e) * 0.999;
        let bearing = q.y.atan2(q.x) - heading + rng.random_range(-eb..eb) * 0.999;
        s.push(i, range, bearing, e, eb);
    }
    s
}
