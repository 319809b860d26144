//! The recursive filter (SPEC 2): the truth is inside R(k|k-1) and R(k|k) at every step of
//! long random runs, for boxes and parallelotopes; degenerate starts; empty intersections are
//! reported with the measurement and step; the parallelotope / box volume comparison.

mod common;

use common::gen::Gen;
use common::linsys;
use common::{cases_for, sized, soundness_config};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use smest_core::{
    Error, IntervalBox as SBox, LinearModel, LinearSetFilter, Parallelotope, Shape, StateSet,
};

/// A random system with bounded noise and its simulated truth.
struct Sim {
    model: LinearModel,
    x: DVector<f64>,
}

impl Sim {
    /// Stable-ish A = I + dt M (M random, dt in [0.1, 0.3], scaled to a spectral norm
    /// <= 0.99), random B and G, and a random C with m = n rows close to a permutation of
    /// the axes (each coordinate observed; boxes blow up through the wrapping effect when
    /// the measurement directions are generic, which would make their runs vacuous).
    fn new(gen: &mut Gen, n: usize) -> Self {
        Self::with_c(gen, n, false)
    }

    /// As [`Sim::new`]; `generic_c` draws C with generic rows instead (for the volume study).
    fn with_c(gen: &mut Gen, n: usize, generic_c: bool) -> Self {
        let dt = gen.range(0.1, 0.3);
        let a = DMatrix::identity(n, n) + gen.generic_mat(n, n) * (dt / (n as f64).sqrt());
        let norm = a.clone().singular_values().max();
        let a = a * (0.99 / norm.max(0.99));
        let p = 1 + gen.index(2);
        let nq = 1 + gen.index(n);
        let m = n;
        let b = gen.generic_mat(n, p);
        let g = gen.generic_mat(n, nq);
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            perm.swap(i, gen.index(i + 1));
        }
        let mut c = gen.generic_mat(m, n) * (0.3 / (n as f64).sqrt());
        for (i, &j) in perm.iter().enumerate().take(m) {
            c[(i, j)] += 1.0;
        }
        if generic_c {
            c = gen.generic_mat(m, n);
        }
        let eps_w = DVector::from_fn(nq, |_, _| gen.range(0.01, 0.2));
        let eps_v = gen.bounds_or_zero(m, 0.05, 0.05, 0.5);
        let model = LinearModel::new(a, b, g, c, eps_w, eps_v).unwrap();
        let x = gen.generic_vec(n) * 5.0;
        Sim { model, x }
    }

    fn n(&self) -> usize {
        self.x.len()
    }

    /// Advance the truth with input u; returns the measurement of the new state.
    fn advance(&mut self, gen: &mut Gen, u: &DVector<f64>) -> DVector<f64> {
        self.x = linsys::advance(gen, &self.model, &self.x, u, 5);
        self.measure(gen)
    }

    fn measure(&self, gen: &mut Gen) -> DVector<f64> {
        linsys::measure(gen, &self.model, &self.x, 5)
    }

    /// An initial box containing the truth (off-center).
    fn initial(&self, gen: &mut Gen) -> SBox {
        let n = self.n();
        let half = DVector::from_fn(n, |_, _| gen.range(0.5, 2.0));
        let center = DVector::from_fn(n, |i, _| self.x[i] + 0.9 * half[i] * gen.unit());
        SBox::from_center(center, half).unwrap()
    }
}

fn no_nan(s: &StateSet) -> bool {
    match s {
        StateSet::Box(b) => common::check::box_finite(b),
        StateSet::Parallelotope(p) => common::check::par_finite(p),
        StateSet::Zonotope(z) => common::all_finite(z.generators().iter().chain(z.center())),
        StateSet::ConstrainedZonotope(z) => {
            common::all_finite(z.generators().iter().chain(z.center()))
        }
    }
}

/// Runs both shapes on the same data for `steps` steps, checking the truth after every
/// prediction and correction. Returns the number of steps with vol(P) > vol(B).
fn run_both(seed: u64, n: usize, steps: usize) -> Result<(usize, Vec<f64>), TestCaseError> {
    run_both_c(seed, n, steps, false)
}

/// [`run_both`]; also returns log10(vol P / vol B) at every step.
fn run_both_c(
    seed: u64,
    n: usize,
    steps: usize,
    generic_c: bool,
) -> Result<(usize, Vec<f64>), TestCaseError> {
    let mut gen = Gen::new(seed);
    let mut sim = Sim::with_c(&mut gen, n, generic_c);
    let init = StateSet::Box(sim.initial(&mut gen));
    let mut fb = LinearSetFilter::new(sim.model.clone(), init.clone(), Shape::Box, 1).unwrap();
    let mut fp = LinearSetFilter::new(sim.model.clone(), init, Shape::Parallelotope, 1).unwrap();
    let p = sim.model.input_dim();
    let mut worse = 0;
    let mut log_ratio = Vec::with_capacity(steps);
    for k in 0..steps {
        let u = DVector::from_fn(p, |_, _| gen.unit());
        let y = sim.advance(&mut gen, &u);
        for (name, f) in [("box", &mut fb), ("parallelotope", &mut fp)] {
            f.predict(&u).unwrap();
            prop_assert!(no_nan(f.set()), "{name}: NaN after prediction {k}");
            prop_assert!(
                f.set().contains(&sim.x),
                "{name}: truth {:?} outside R({k}|{}) = {:?}",
                sim.x,
                k.wrapping_sub(1),
                f.set()
            );
            f.update(&y)
                .map_err(|e| TestCaseError::fail(format!("{name}: update at step {k}: {e}")))?;
            prop_assert!(no_nan(f.set()), "{name}: NaN after correction {k}");
            prop_assert!(
                f.set().contains(&sim.x),
                "{name}: truth {:?} outside R({k}|{k}) = {:?}",
                sim.x,
                f.set()
            );
        }
        let (vp, vb) = (fp.set().volume(), fb.set().volume());
        if vp > vb {
            worse += 1;
        }
        log_ratio.push((vp / vb).log10());
    }
    Ok((worse, log_ratio))
}

proptest! {
    #![proptest_config(soundness_config(100))]
    /// n = 2, boxes and parallelotopes: 100 steps by default, 1000 in the deep run.
    #[test]
    fn truth_inside_n2(seed in any::<u64>()) {
        run_both(seed, 2, sized(100, 1000))?;
    }
}

proptest! {
    #![proptest_config(soundness_config(250))]
    /// n = 4: 50 steps by default, 1000 in the deep run.
    #[test]
    fn truth_inside_n4(seed in any::<u64>()) {
        run_both(seed, 4, sized(50, 1000))?;
    }
}

proptest! {
    #![proptest_config(soundness_config(1000))]
    /// n = 12: 20 steps by default, 1000 in the deep run (1000 cases of 1000 steps).
    #[test]
    fn truth_inside_n12(seed in any::<u64>()) {
        run_both(seed, 12, sized(20, 1000))?;
    }
}

/// Cases the deep run (`make deep`, 1000 steps) found: the truth reported outside the
/// parallelotope after a correction (R(164|164) at n = 12, R(787|787) and R(978|978) at n = 4), with
/// near-degenerate generators. Replayed at full length in every gate run.
#[test]
fn deep_run_filter_cases() {
    for (seed, n) in [
        (9_456_762_100_400_609_107_u64, 12),
        (11_239_965_387_954_994_565, 4),
        // A set 2e-15 thin across a zero-width strip whose rounding bound was dropped.
        (15_746_062_852_948_548_418, 4),
    ] {
        if let Err(e) = run_both(seed, n, 1000) {
            panic!("seed {seed}, n = {n}: {e}");
        }
    }
}

/// How often the parallelotope is larger than the box on the same data. Reported with
/// `--nocapture`. What the runs show (SMEST_CASES = 50000): with near-axis measurement rows
/// (C close to a permutation, the systems of the soundness runs) the box is often the smaller
/// set at low dimension (38% of the steps at n = 2, 16% at n = 4, never at n = 12); with
/// generic measurement rows the parallelotope is larger in 13% of the steps at n = 2, 0.3% at
/// n = 4 and never at n = 12. Only the generic case at n >= 4 is asserted (below 2%).
#[test]
fn parallelotope_vs_box_volume() {
    for generic_c in [false, true] {
        let steps = if generic_c { 60 } else { 300 };
        for (n, runs) in [
            (2usize, cases_for(200)),
            (4, cases_for(400)),
            (12, cases_for(1000)),
        ] {
            let (mut worse, mut total, mut lr) = (0usize, 0usize, Vec::new());
            for r in 0..runs {
                let (w, l) = run_both_c(1000 + r as u64, n, steps, generic_c).unwrap();
                worse += w;
                total += steps;
                lr.extend(l);
            }
            lr.sort_by(f64::total_cmp);
            let (median, p90) = (lr[lr.len() / 2], lr[lr.len() * 9 / 10]);
            let ratio = worse as f64 / total as f64;
            eprintln!(
                "{} C, n = {n}: vol(parallelotope) > vol(box) in {worse} of {total} steps ({:.1}%), \
                 log10(vol P / vol B): median {median:.2}, 90th percentile {p90:.2}",
                if generic_c { "generic" } else { "near-axis" },
                100.0 * ratio
            );
            if generic_c && n >= 4 {
                assert!(
                    ratio < 0.02,
                    "n = {n}: the parallelotope should be smaller in nearly every step"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(soundness_config(20))]

    /// Degenerate start: the initial set is a point (box with zero widths, P with T = 0),
    /// some measurements exact (eps_v = 0): no NaN, the truth stays inside.
    #[test]
    fn degenerate_start(seed in any::<u64>(), n in 1usize..=4, shape_is_box in any::<bool>()) {
        let mut gen = Gen::new(seed);
        let mut sim = Sim::new(&mut gen, n);
        let init = if shape_is_box {
            StateSet::Box(SBox::point(sim.x.clone()).unwrap())
        } else {
            StateSet::Parallelotope(Parallelotope::new(sim.x.clone(), DMatrix::zeros(n, n)).unwrap())
        };
        let shape = if shape_is_box { Shape::Box } else { Shape::Parallelotope };
        let mut f = LinearSetFilter::new(sim.model.clone(), init, shape, 2).unwrap();
        prop_assert!(f.set().contains(&sim.x));
        let y0 = sim.measure(&mut gen);
        f.update(&y0).unwrap();
        prop_assert!(no_nan(f.set()) && f.set().contains(&sim.x));
        let p = sim.model.input_dim();
        for k in 0..20 {
            let u = DVector::from_fn(p, |_, _| gen.unit());
            let y = sim.advance(&mut gen, &u);
            f.step(&u, &y).unwrap();
            prop_assert!(no_nan(f.set()), "NaN at step {k}");
            prop_assert!(f.set().contains(&sim.x), "truth outside at step {k}: {:?}", f.set());
        }
    }

    /// Several passes over the measurement strips stay sound.
    #[test]
    fn multiple_passes(seed in any::<u64>(), n in 2usize..=5) {
        let mut gen = Gen::new(seed);
        let mut sim = Sim::new(&mut gen, n);
        let init = StateSet::Box(sim.initial(&mut gen));
        let mut f = LinearSetFilter::new(sim.model.clone(), init, Shape::Parallelotope, 3).unwrap();
        let p = sim.model.input_dim();
        for k in 0..50 {
            let u = DVector::from_fn(p, |_, _| gen.unit());
            let y = sim.advance(&mut gen, &u);
            f.step(&u, &y).unwrap();
            prop_assert!(f.set().contains(&sim.x), "truth outside at step {k}");
        }
    }
}

/// An inconsistent measurement gives Error::Empty naming the measurement and the step, and
/// leaves the set as it was; `run` stops there with the same report.
#[test]
fn empty_intersection_reports_measurement_and_step() {
    let n = 3;
    let a = DMatrix::<f64>::identity(n, n);
    let b = DMatrix::<f64>::zeros(n, 1);
    let g = DMatrix::<f64>::identity(n, n);
    let c = DMatrix::<f64>::identity(n, n);
    let eps_w = DVector::from_element(n, 0.1);
    let eps_v = DVector::from_element(n, 0.1);
    let model = LinearModel::new(a, b, g, c, eps_w, eps_v).unwrap();
    let init =
        StateSet::Box(SBox::from_center(DVector::zeros(n), DVector::from_element(n, 1.0)).unwrap());
    for shape in [Shape::Box, Shape::Parallelotope] {
        for bad in 0..n {
            let mut f = LinearSetFilter::new(model.clone(), init.clone(), shape, 1).unwrap();
            let u = DVector::zeros(1);
            for _ in 0..2 {
                f.step(&u, &DVector::zeros(n)).unwrap();
            }
            f.predict(&u).unwrap();
            let before = f.set().clone();
            let mut y = DVector::zeros(n);
            y[bad] = 5.0; // the set is within [-1.4, 1.4]^3 after 3 predictions
            let err = f.update(&y).unwrap_err();
            assert_eq!(
                err,
                Error::Empty {
                    measurement: Some(bad),
                    step: Some(f.step_count())
                },
                "{shape:?}"
            );
            assert_eq!(f.step_count(), 3);
            assert_eq!(
                f.set(),
                &before,
                "the set must be unchanged after an empty update"
            );
            // The same through step(): the error and the set `predict` alone leaves, bit for
            // bit.
            let mut f = LinearSetFilter::new(model.clone(), init.clone(), shape, 1).unwrap();
            for _ in 0..2 {
                f.step(&u, &DVector::zeros(n)).unwrap();
            }
            let mut predicted = f.clone();
            predicted.predict(&u).unwrap();
            let err = f.step(&u, &y).unwrap_err();
            assert_eq!(
                err,
                Error::Empty {
                    measurement: Some(bad),
                    step: Some(3)
                },
                "{shape:?}"
            );
            assert_eq!(f.step_count(), 3);
            assert_eq!(
                f.set(),
                predicted.set(),
                "a failed step leaves the prediction"
            );
            // The same through run(): rows are steps; step 2 (the third row) is inconsistent.
            let mut f = LinearSetFilter::new(model.clone(), init.clone(), shape, 1).unwrap();
            let inputs = DMatrix::zeros(3, 1);
            let mut outputs = DMatrix::zeros(3, n);
            outputs[(2, bad)] = 5.0;
            match f.run(&inputs, &outputs) {
                Err(Error::Empty { measurement, step }) => {
                    assert_eq!(measurement, Some(bad));
                    assert_eq!(step, Some(3), "step counter = completed predictions");
                }
                other => panic!("expected Empty, got {other:?}"),
            }
        }
    }
}
