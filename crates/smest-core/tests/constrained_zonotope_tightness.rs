//! Tightness of the constrained-zonotope filter against the exact hull (`batch_hull`, LP over
//! the whole history) at the last step, on random stable and marginally stable systems
//! n <= 6 (the systems of `tests/common/linsys.rs`): the mean width ratio and the worst
//! coordinate, asserted at the measured level, and the measurement of the complexity
//! limits (`SMEST_CZ_SWEEP=order:per_dim,...` prints the ratio for those orders and
//! constraint budgets per state dimension, `SMEST_CZ_STEPS` the horizon, default 30;
//! `SMEST_CZ_VERBOSE=1` per system; the table is in benches/README.md).

mod common;

use common::gen::Gen;
use common::linsys::{random_run, Run};
use smest_core::{batch_hull, IntervalBox as SBox, LinearSetFilter, Shape, StateSet};

fn init_set(run: &Run) -> StateSet {
    StateSet::Box(SBox::from_center(run.c0.clone(), run.h0.clone()).unwrap())
}

/// The filter with `order` and `constraints` (set in the order that keeps the limits valid).
fn cz_filter(run: &Run, order: usize, constraints: usize) -> LinearSetFilter {
    let f = LinearSetFilter::new(
        run.model.clone(),
        init_set(run),
        Shape::ConstrainedZonotope,
        1,
    )
    .unwrap();
    match f.clone().with_order(order) {
        Ok(g) => g.with_constraints(constraints).unwrap(),
        Err(_) => f
            .with_constraints(constraints)
            .unwrap()
            .with_order(order)
            .unwrap(),
    }
}

/// Width ratios (filter hull / exact hull) per coordinate at the last step.
fn ratios(run: &Run, order: usize, constraints: usize) -> Vec<f64> {
    let n = run.model.state_dim();
    let steps = run.inputs.nrows();
    let exact = batch_hull(
        &run.model,
        &init_set(run),
        &run.inputs,
        &run.outputs,
        Some(&[steps - 1]),
    )
    .unwrap();
    let mut f = cz_filter(run, order, constraints);
    f.run_with(&run.inputs, &run.outputs, |_, _| {}).unwrap();
    let bb = f.set().bounding_box();
    (0..n)
        .map(|i| {
            let w = exact.inner_upper[(0, i)] - exact.inner_lower[(0, i)];
            2.0 * bb.half_widths()[i] / w
        })
        .collect()
}

/// (mean, worst) over the systems of the configurations.
fn measure(
    cases: &[(usize, usize, f64)],
    seeds: u64,
    steps: usize,
    order: usize,
    cpd: usize,
) -> (f64, f64) {
    let (mut sum, mut count, mut worst) = (0.0, 0.0, 0.0f64);
    for (t, &(n, m, radius)) in cases.iter().enumerate() {
        for s in 0..seeds {
            let mut gen = Gen::new(1000 * t as u64 + s);
            let run = random_run(&mut gen, n, m, radius, steps);
            let r = ratios(&run, order, cpd * n);
            for v in &r {
                assert!(*v >= 1.0 - 1e-6, "tighter than the exact hull: {v}");
            }
            sum += r.iter().sum::<f64>() / n as f64;
            let w = r.iter().cloned().fold(0.0, f64::max);
            if std::env::var("SMEST_CZ_VERBOSE").is_ok() {
                eprintln!(
                    "  n {n} m {m} radius {radius} seed {s}: mean {:.3} worst {w:.3}",
                    r.iter().sum::<f64>() / n as f64
                );
            }
            worst = worst.max(w);
            count += 1.0;
        }
    }
    (sum / count, worst)
}

const CASES: &[(usize, usize, f64)] = &[
    (2, 1, 0.9),
    (2, 1, 1.0),
    (4, 2, 0.9),
    (4, 2, 1.0),
    (6, 2, 0.9),
    (6, 4, 1.0),
];

/// The targets of issue 11 at the default limits (order 32, 12 n constraints), 30 steps,
/// 3 systems of each of the 6 configurations (n = 2, 4, 6; stable and marginally stable):
/// measured mean 1.057, worst coordinate 1.251 (targets 1.15 / 1.3). At order 16 with 8 n
/// constraints (a quarter of the generators' cost): mean 1.112 / worst 1.573, asserted
/// at that level.
#[test]
fn tightness_against_batch_hull() {
    assert_eq!(
        (
            smest_core::CZ_DEFAULT_ORDER,
            smest_core::DEFAULT_CONSTRAINTS_PER_DIM
        ),
        (32, 12)
    );
    let (mean, worst) = measure(CASES, 3, 30, 32, 12);
    eprintln!("default limits: mean {mean:.3} worst {worst:.3}");
    assert!(mean <= 1.15 && worst <= 1.3, "mean {mean} worst {worst}");
    let (mean, worst) = measure(CASES, 3, 30, 16, 8);
    eprintln!("order 16, 8 n constraints: mean {mean:.3} worst {worst:.3}");
    assert!(mean <= 1.15 && worst <= 1.6, "mean {mean} worst {worst}");
}

#[test]
fn sweep_complexity() {
    if std::env::var("SMEST_CZ_SWEEP").is_err() {
        return;
    }
    let grid: Vec<(usize, usize)> = std::env::var("SMEST_CZ_SWEEP")
        .unwrap()
        .split(',')
        .filter_map(|p| p.split_once(':'))
        .map(|(a, b)| (a.parse().unwrap(), b.parse().unwrap()))
        .collect();
    let steps = std::env::var("SMEST_CZ_STEPS").map_or(30, |s| s.parse().unwrap());
    for (order, cpd) in grid {
        let (mean, worst) = measure(CASES, 3, steps, order, cpd);
        eprintln!("order {order} constraints {cpd} n: mean {mean:.3} worst {worst:.3}");
    }
}

/// Without reduction (limits above what 10 steps need) the filter is the exact recursion:
/// its certified hull equals the exact hull up to the LP tolerance (measured: within 1.2e-8).
#[test]
fn unreduced_is_exact() {
    for &(n, m, radius) in CASES {
        let mut gen = Gen::new(7);
        let run = random_run(&mut gen, n, m, radius, 10);
        let r = ratios(&run, 200, 100);
        let StateSet::ConstrainedZonotope(z) = cz_filter_after(&run, 200, 100).set().clone() else {
            panic!("not a constrained zonotope");
        };
        // Nothing was dropped: n + 10 (q + m) generators (the rounding columns merged), 10 m rows.
        assert_eq!(z.constraints().nrows(), 10 * m);
        for v in &r {
            assert!((v - 1.0).abs() <= 1e-6, "n {n} m {m}: ratio {v}");
        }
    }
}

fn cz_filter_after(run: &Run, order: usize, constraints: usize) -> LinearSetFilter {
    let mut f = cz_filter(run, order, constraints);
    f.run_with(&run.inputs, &run.outputs, |_, _| {}).unwrap();
    f
}
