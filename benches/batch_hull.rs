//! Criterion bench of the exact batch reference `batch_hull`.
//!
//! n = 6 states, one input, G = I (6 noise inputs), 4 outputs, 350 steps of a random stable
//! system with simulated data; the hull at the last step (12 certified LPs over the whole
//! history, about 4200 variables and 9100 rows each). Target: <= 1 s. Also the hull at the
//! last step of a 50-step history (the cost is linear in the history length).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::nalgebra::{DMatrix, DVector};
use smest_core::{batch_hull, IntervalBox as SBox, LinearModel, StateSet};

struct Data {
    model: LinearModel,
    initial: StateSet,
    u: DMatrix<f64>,
    y: DMatrix<f64>,
}

fn data(steps: usize) -> Data {
    let (n, m) = (6, 4);
    let mut rng = StdRng::seed_from_u64(11);
    let mut unit = || rng.random_range(-1.0..1.0);
    let a: DMatrix<f64> = DMatrix::identity(n, n) + DMatrix::from_fn(n, n, |_, _| 0.1 * unit());
    let norm = a.clone().singular_values().max();
    let a = a * (0.98 / norm);
    let b = DMatrix::from_fn(n, 1, |_, _| unit());
    let c = DMatrix::from_fn(m, n, |_, _| unit());
    let (eps_w, eps_v) = (DVector::repeat(n, 0.05), DVector::repeat(m, 0.1));
    let model = LinearModel::new(
        a.clone(),
        b.clone(),
        DMatrix::identity(n, n),
        c.clone(),
        eps_w,
        eps_v,
    )
    .unwrap();
    let initial =
        StateSet::Box(SBox::from_center(DVector::zeros(n), DVector::repeat(n, 2.0)).unwrap());
    let mut x = DVector::from_fn(n, |_, _| unit());
    let mut u = DMatrix::zeros(steps, 1);
    let mut y = DMatrix::zeros(steps, m);
    for k in 0..steps {
        u[(k, 0)] = unit();
        let w = DVector::from_fn(n, |_, _| 0.05 * unit());
        x = &a * &x + &b * u[(k, 0)] + w;
        let v = DVector::from_fn(m, |_, _| 0.1 * unit());
        y.row_mut(k).copy_from(&(&c * &x + v).transpose());
    }
    Data {
        model,
        initial,
        u,
        y,
    }
}

fn bench_batch_hull(c: &mut Criterion) {
    let mut g = c.benchmark_group("batch_hull");
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(20));
    for steps in [50usize, 350] {
        let d = data(steps);
        g.bench_function(format!("n6_m4_last_of_{steps}_steps_12_lps"), |bch| {
            bch.iter(|| {
                black_box(batch_hull(&d.model, &d.initial, &d.u, &d.y, Some(&[steps - 1])).unwrap())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_batch_hull);
criterion_main!(benches);
