//! Criterion benches of the recursive set filter (2.20)-(2.21) at n = 12.
//!
//! System: x(k+1) = A x + B u + G w, y = C x + v with a stable dense A (rotation blocks scaled
//! by 0.98, in a random orthonormal basis), p = 4 inputs, G = I (q = 12 noise columns),
//! m = 12 scalar measurements with C = I or a random dense (orthonormal) C, and bounded noise
//! |w_i| <= 0.01, |v_i| <= 0.1. The inputs and measurements come from a simulated true
//! trajectory whose noise respects the bounds, so the guaranteed filter never meets an empty
//! intersection. `STEPS` steps are pre-generated and cycled through; the filter is re-created
//! from the initial set whenever the sequence wraps.
//!
//! Benches: one `step` (predict + update) per iteration; `predict` and `update` alone (from a
//! clone of a filter after `WARM` steps); `run` over `RUN` steps (throughput in steps).
//! `zonotope_step`: one zonotope-filter step (default order 3) at n = 6 with 4 dense strips
//! (q = 6) and at n = 12 with the dense 12-strip system above. `constrained_zonotope_step`:
//! the constrained-zonotope filter (Scott et al. 2016) at its steady-state size, and its
//! certified LP hull.

mod common;

use std::hint::black_box;

use common::{config, random_orthogonal, stable_matrix};
use criterion::measurement::WallTime;
use criterion::{
    criterion_group, criterion_main, BatchSize, BenchmarkGroup, BenchmarkId, Criterion, Throughput,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::nalgebra::{DMatrix, DVector};
use smest_core::{IntervalBox, LinearModel, LinearSetFilter, Shape, StateSet};

const N: usize = 12;
const P: usize = 4;
const STEPS: usize = 10_000;
const RUN: usize = 1_000;
const WARM: usize = 100;
const EPS_W: f64 = 0.01;
const EPS_V: f64 = 0.1;

fn uniform(rng: &mut StdRng, eps: f64) -> f64 {
    rng.random_range(-eps..=eps)
}

#[derive(Clone, Copy, Debug)]
enum Sensor {
    Identity,
    Dense,
}

impl Sensor {
    fn name(self) -> &'static str {
        match self {
            Sensor::Identity => "C_identity",
            Sensor::Dense => "C_dense",
        }
    }
}

/// A system and a simulated run of it.
struct Scenario {
    model: LinearModel,
    initial: StateSet,
    inputs: Vec<DVector<f64>>,
    outputs: Vec<DVector<f64>>,
}

impl Scenario {
    /// An (n, m) system with C = I (n = m) or the first m rows of a random orthonormal
    /// matrix, simulated for `steps` steps from a truth inside the initial box.
    fn simulate(n: usize, m: usize, sensor: Sensor, seed: u64, steps: usize) -> Self {
        let mut rng = StdRng::seed_from_u64(seed);
        let a = stable_matrix(n, &mut rng);
        let b = DMatrix::from_fn(n, P, |_, _| 0.1 * rng.random_range(-1.0..1.0));
        let c = match sensor {
            Sensor::Identity => DMatrix::identity(n, n),
            Sensor::Dense => random_orthogonal(n, &mut rng).rows(0, m).into_owned(),
        };
        let model = LinearModel::new(
            a,
            b,
            DMatrix::identity(n, n),
            c,
            DVector::from_element(n, EPS_W),
            DVector::from_element(m, EPS_V),
        )
        .expect("valid model");

        let x0 = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
        // The initial box contains x0 (offset center, half-width 1).
        let c0 = x0.map(|v| v + 0.5 * rng.random_range(-1.0..1.0));
        let initial = StateSet::Box(
            IntervalBox::from_center(c0, DVector::from_element(n, 1.0)).expect("valid box"),
        );

        let mut x = x0;
        let mut inputs = Vec::with_capacity(steps);
        let mut outputs = Vec::with_capacity(steps);
        for k in 0..steps {
            let t = k as f64;
            let u = DVector::from_fn(P, |j, _| (0.01 * (j + 1) as f64 * t + j as f64).sin());
            let w = DVector::from_fn(n, |_, _| uniform(&mut rng, EPS_W));
            x = model.a() * &x + model.b() * &u + model.g() * w;
            let v = DVector::from_fn(m, |_, _| uniform(&mut rng, EPS_V));
            let y = model.c() * &x + v;
            inputs.push(u);
            outputs.push(y);
        }
        Scenario {
            model,
            initial,
            inputs,
            outputs,
        }
    }

    fn filter(&self, shape: Shape) -> LinearSetFilter {
        LinearSetFilter::new(self.model.clone(), self.initial.clone(), shape, 1)
            .expect("valid filter")
    }

    /// A filter after `steps` steps of the simulated run.
    fn filter_after(&self, shape: Shape, steps: usize) -> LinearSetFilter {
        let mut f = self.filter(shape);
        for k in 0..steps {
            f.step(&self.inputs[k], &self.outputs[k])
                .expect("consistent data");
        }
        f
    }

    fn rows(v: &[DVector<f64>]) -> DMatrix<f64> {
        DMatrix::from_fn(v.len(), v[0].len(), |i, j| v[i][j])
    }
}

/// The benchmarked (shape, sensor) cases. Boxes with a dense C are not benchmarked: with a
/// dense A the box filter's wrapping effect makes the half-widths grow geometrically (the row
/// sums of |A| are about 1.3 here, and a dense strip tightens each axis only a little), so that
/// sequence overflows (at step 2551 with this seed); it is not a realistic box workload.
const CASES: [(Shape, &str, Sensor); 3] = [
    (Shape::Box, "box", Sensor::Identity),
    (Shape::Parallelotope, "parallelotope", Sensor::Identity),
    (Shape::Parallelotope, "parallelotope", Sensor::Dense),
];

fn case_id(shape: &str, sensor: Sensor) -> BenchmarkId {
    BenchmarkId::new(shape, format!("n{N}_q{N}_m{N}_{}", sensor.name()))
}

fn scenario(sensor: Sensor) -> Scenario {
    match sensor {
        Sensor::Identity => Scenario::simulate(N, N, sensor, 2020, STEPS),
        Sensor::Dense => Scenario::simulate(N, N, sensor, 2021, STEPS),
    }
}

fn bench_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("filter_step");
    for (shape, name, sensor) in CASES {
        let sc = scenario(sensor);
        // The whole sequence must be consistent (this also checks the guarantee holds).
        sc.filter_after(shape, STEPS);
        g.bench_function(case_id(name, sensor), |b| {
            let mut f = sc.filter(shape);
            let mut k = 0;
            b.iter(|| {
                if k == STEPS {
                    f = sc.filter(shape);
                    k = 0;
                }
                f.step(black_box(&sc.inputs[k]), black_box(&sc.outputs[k]))
                    .expect("consistent data");
                k += 1;
            })
        });
    }
    g.finish();
}

/// `id`: `op` on a fresh clone of `f` per iteration (the clone is made outside the timing).
fn bench_on_clone<O>(
    g: &mut BenchmarkGroup<WallTime>,
    id: BenchmarkId,
    f: &LinearSetFilter,
    op: impl Fn(&mut LinearSetFilter) -> O,
) {
    g.bench_function(id, |b| {
        b.iter_batched_ref(|| f.clone(), &op, BatchSize::SmallInput)
    });
}

fn bench_parts(c: &mut Criterion) {
    let mut g = c.benchmark_group("filter_parts");
    for (shape, name, sensor) in CASES {
        let sc = scenario(sensor);
        let (u, y) = (&sc.inputs[WARM], &sc.outputs[WARM]);
        let f = sc.filter_after(shape, WARM);
        let mut predicted = f.clone();
        predicted.predict(u).expect("predict");
        assert!(predicted.clone().update(y).is_ok());
        let id = |part: &str| BenchmarkId::new(format!("{name}_{part}"), sensor.name());
        bench_on_clone(&mut g, id("predict"), &f, |q| q.predict(black_box(u)));
        bench_on_clone(&mut g, id("update"), &predicted, |q| q.update(black_box(y)));
    }
    g.finish();
}

fn bench_run(c: &mut Criterion) {
    let mut g = c.benchmark_group(format!("filter_run_{RUN}_steps"));
    g.throughput(Throughput::Elements(RUN as u64));
    g.sample_size(20);
    for (shape, name, sensor) in CASES {
        let sc = scenario(sensor);
        let inputs = Scenario::rows(&sc.inputs[..RUN]);
        let outputs = Scenario::rows(&sc.outputs[..RUN]);
        let f = sc.filter(shape);
        assert_eq!(
            f.clone()
                .run(&inputs, &outputs)
                .expect("consistent data")
                .len(),
            RUN
        );
        g.bench_function(case_id(name, sensor), |b| {
            b.iter_batched(
                || f.clone(),
                |mut f| f.run(black_box(&inputs), black_box(&outputs)),
                BatchSize::PerIteration,
            )
        });
    }
    g.finish();
}

fn bench_zonotope(c: &mut Criterion) {
    let mut g = c.benchmark_group("zonotope_step");
    for (n, m, seed) in [(6usize, 4usize, 2030u64), (N, N, 2021)] {
        let sc = if n == N {
            scenario(Sensor::Dense)
        } else {
            Scenario::simulate(n, m, Sensor::Dense, seed, STEPS)
        };
        sc.filter_after(Shape::Zonotope, STEPS);
        g.bench_function(
            BenchmarkId::new("zonotope_order3", format!("n{n}_m{m}")),
            |b| {
                let mut f = sc.filter(Shape::Zonotope);
                let mut k = 0;
                b.iter(|| {
                    if k == STEPS {
                        f = sc.filter(Shape::Zonotope);
                        k = 0;
                    }
                    f.step(black_box(&sc.inputs[k]), black_box(&sc.outputs[k]))
                        .expect("consistent data");
                    k += 1;
                })
            },
        );
    }
    g.finish();
}

/// One constrained-zonotope step (predict + update) at its steady-state size: the filter
/// after `CZ_WARM` steps (generators and constraints at their bounds), cloned per iteration.
/// Default limits (order 32, 12 n constraints) and order 16 with 8 n constraints; n = 6 with
/// 4 dense strips, n = 12 with the dense 12-strip system above. Also the certified LP hull.
fn bench_constrained_zonotope(c: &mut Criterion) {
    const CZ_WARM: usize = 40;
    let mut g = c.benchmark_group("constrained_zonotope_step");
    g.sample_size(10);
    for (n, m, seed) in [(6usize, 4usize, 2030u64), (N, N, 2021)] {
        let sc = if n == N {
            scenario(Sensor::Dense)
        } else {
            Scenario::simulate(n, m, Sensor::Dense, seed, STEPS)
        };
        for (order, per_dim) in [(32usize, 12usize), (16, 8)] {
            let f = sc
                .filter_after(Shape::ConstrainedZonotope, 0)
                .with_limits(order, per_dim * n)
                .expect("valid limits");
            let mut warm = f;
            for k in 0..CZ_WARM {
                warm.step(&sc.inputs[k], &sc.outputs[k])
                    .expect("consistent data");
            }
            let (u, y) = (&sc.inputs[CZ_WARM], &sc.outputs[CZ_WARM]);
            let label = format!("n{n}_m{m}_order{order}_c{}", per_dim * n);
            g.bench_function(BenchmarkId::new("step", &label), |b| {
                b.iter_batched(
                    || warm.clone(),
                    |mut f| f.step(black_box(u), black_box(y)).expect("consistent data"),
                    BatchSize::SmallInput,
                )
            });
            g.bench_function(BenchmarkId::new("lp_hull", &label), |b| {
                b.iter(|| black_box(warm.set()).bounding_box())
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = filter;
    config = config();
    targets = bench_step, bench_parts, bench_run, bench_zonotope, bench_constrained_zonotope
}
criterion_main!(filter);
