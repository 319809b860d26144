//! The constrained-zonotope filter (Scott et al. 2016) and its set type:
//! - soundness: the truth is inside after every prediction and correction of random runs
//!   (stable and marginally stable, n up to 12, degenerate noise, zero-width strips, small
//!   complexity limits that force elimination and reduction at every step);
//! - reduction and strip intersection contain their input (feasible points of the input,
//!   sampled on the boundary of the box of xi, stay inside);
//! - the certified interval hull contains sampled points and is never looser than the
//!   propagated hull, and both report certified emptiness;
//! - hostile inputs: bad shapes, non-finite data, limits without room, inconsistent data
//!   (transactional: the filter is unchanged).
//!
//! The tightness against `batch_hull` is in `constrained_zonotope_tightness.rs`.

mod common;

use common::exact::exact_sum;
use common::gen::Gen;
use common::linsys::{degenerate_run, random_run, Run};
use common::{config, sized, soundness_config};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::Rng;

use smest_core::{
    ConstrainedZonotope, CzLimits, Error, IntervalBox as SBox, LinearSetFilter, Shape, StateSet,
};

fn init_set(run: &Run) -> StateSet {
    StateSet::Box(SBox::from_center(run.c0.clone(), run.h0.clone()).unwrap())
}

/// Run the filter with `order` / `constraints` on `run`, asserting the truth inside after
/// every phase: the propagated hull always, the certified membership test every `full`-th
/// step and at the end, the certified interval hull at the end.
fn check_run(
    run: &Run,
    order: usize,
    constraints: usize,
    full: usize,
) -> Result<(), TestCaseError> {
    let mut f = LinearSetFilter::new(
        run.model.clone(),
        init_set(run),
        Shape::ConstrainedZonotope,
        1,
    )
    .unwrap()
    .with_limits(order, constraints)
    .unwrap();
    let n = run.model.state_dim();
    let steps = run.inputs.nrows();
    for k in 0..steps {
        let u = run.inputs.row(k).transpose();
        let y = run.outputs.row(k).transpose();
        let x = &run.truth[k + 1];
        for (phase, r) in [("prediction", f.predict(&u)), ("update", f.update(&y))] {
            prop_assert!(r.is_ok(), "{phase} at step {k}: {r:?}");
            let StateSet::ConstrainedZonotope(z) = f.set() else {
                return Err(TestCaseError::fail("not a constrained zonotope"));
            };
            prop_assert!(z.generators().ncols() <= order * n, "too many generators");
            prop_assert!(
                z.constraints().nrows() <= constraints,
                "too many constraints"
            );
            let hull = z.propagated_hull();
            prop_assert!(
                hull.as_ref().is_ok_and(|b| b.contains(x)),
                "{phase} {k}: truth outside the propagated hull {hull:?}"
            );
            if k % full == 0 || k + 1 == steps {
                prop_assert!(z.contains(x), "{phase} {k}: truth {x:?} outside {z:?}");
            }
        }
    }
    let lp = f.set().bounding_box();
    prop_assert!(
        lp.contains(&run.truth[steps]),
        "truth outside the LP hull {lp:?}"
    );
    Ok(())
}

proptest! {
    #![proptest_config(soundness_config(10))]
    /// n <= 4, stable or marginally stable, limits from tight (elimination and reduction at
    /// every step) to loose.
    #[test]
    fn truth_inside_small(seed in any::<u64>(), n in 1usize..=4, m in 1usize..=3,
                          marginal in any::<bool>(), cpd in 1usize..=3) {
        let mut gen = Gen::new(seed);
        let steps = sized(6, 15);
        let run = random_run(&mut gen, n, m, if marginal { 1.0 } else { 0.9 }, steps);
        let constraints = cpd * n;
        let order = 2 + cpd + gen.index(3);
        check_run(&run, order, constraints, 3)?;
    }
}

proptest! {
    #![proptest_config(config(40))]
    /// n up to 12 (fewer cases; the full membership test at the end).
    #[test]
    fn truth_inside_large(seed in any::<u64>(), n in 5usize..=12, m in 1usize..=6) {
        let mut gen = Gen::new(seed);
        let run = random_run(&mut gen, n, m, 1.0, sized(4, 8));
        check_run(&run, 4, n, 100)?;
    }
}

proptest! {
    #![proptest_config(soundness_config(10))]
    /// Degenerate data: zero process noise, zero-width strips (exact measurements), a point
    /// start, a singular A.
    #[test]
    fn truth_inside_degenerate(seed in any::<u64>(), n in 1usize..=4, kind in 0usize..4) {
        let mut gen = Gen::new(seed);
        let run = degenerate_run(&mut gen, n, kind, sized(6, 12));
        check_run(&run, 4, 2 * n, 1)?;
    }
}

/// A multiple of 2^-`bits` in [-1, 1].
fn dyadic(gen: &mut Gen, bits: i32) -> f64 {
    let steps = 1i64 << bits;
    (gen.rng.random_range(-steps..=steps) as f64) / steps as f64
}

/// A random constrained zonotope (n x m generators, k constraint rows) and `count` + 1 of its
/// points, every one exactly in the set: short dyadic data and A = [I_k | A2] with its columns
/// permuted, so that the dependent part xi_d = b - A2 xi_f of a dyadic free part is exact, as
/// are b and c + G xi (checked; a sample with |xi_d| > 1 is drawn again). Points computed in
/// floating point from an approximately feasible xi would lie up to 1e-11 outside the set
/// (deep run seed 7718816253425076121 of `hull_contains_points`).
fn random_cz(
    gen: &mut Gen,
    n: usize,
    m: usize,
    k: usize,
    count: usize,
) -> (ConstrainedZonotope, Vec<DVector<f64>>) {
    let s = gen.scale();
    let g = DMatrix::from_fn(n, m, |_, _| dyadic(gen, 4) * s);
    let c = DVector::from_fn(n, |_, _| 4.0 * dyadic(gen, 4) * s);
    let mut perm: Vec<usize> = (0..m).collect();
    for i in (1..m).rev() {
        perm.swap(i, gen.index(i + 1));
    }
    let a2 = DMatrix::from_fn(k, m - k, |_, _| dyadic(gen, 3));
    let mut a = DMatrix::zeros(k, m);
    for j in 0..m {
        for r in 0..k {
            a[(r, perm[j])] = if j < k {
                f64::from(u8::from(r == j))
            } else {
                a2[(r, j - k)]
            };
        }
    }
    let free = |gen: &mut Gen| {
        DVector::from_fn(m - k, |_, _| match gen.index(4) {
            0 => 1.0,
            1 => -1.0,
            _ => dyadic(gen, 4),
        })
    };
    // xi in the permuted layout from its dependent and free parts.
    let assemble = |d: &DVector<f64>, f: &DVector<f64>| {
        let mut xi = DVector::zeros(m);
        for j in 0..m {
            xi[perm[j]] = if j < k { d[j] } else { f[j - k] };
        }
        xi
    };
    let id = DMatrix::identity(k, k);
    let d0 = DVector::from_fn(k, |_, _| 0.5 * dyadic(gen, 4));
    let f0 = free(gen).map(|v| 0.5 * v);
    let b = exact_sum(k, &[(&id, &d0), (&a2, &f0)]).expect("short dyadics are exact");
    let z = ConstrainedZonotope::new(c.clone(), g.clone(), a, b.clone()).unwrap();
    let id_n = DMatrix::identity(n, n);
    let point = |xi: &DVector<f64>| {
        exact_sum(n, &[(&id_n, &c), (&g, xi)]).expect("short dyadics are exact")
    };
    let mut pts = vec![point(&assemble(&d0, &f0))];
    let minus_a2 = -&a2;
    let mut tries = 0;
    while pts.len() <= count && tries < 50 * (count + 1) {
        tries += 1;
        let f = free(gen);
        let d = exact_sum(k, &[(&id, &b), (&minus_a2, &f)]).expect("short dyadics are exact");
        if d.amax() <= 1.0 {
            pts.push(point(&assemble(&d, &f)));
        }
    }
    (z, pts)
}

proptest! {
    #![proptest_config(config(8))]
    /// The reduction contains its input: feasible boundary points stay inside (certified
    /// membership), for limits that force elimination and generator reduction.
    #[test]
    fn reduction_contains(seed in any::<u64>(), n in 1usize..=5, k in 1usize..=6, extra in 0usize..12) {
        let mut gen = Gen::new(seed);
        let m = k + n + extra + 1;
        let (z, pts) = random_cz(&mut gen, n, m, k, 6);
        let ck = gen.index(k);
        let order = ((n + ck + 1).div_ceil(n)).max(1);
        let limits = CzLimits::new(n, order, ck).unwrap();
        let r = z.reduce(limits).unwrap();
        prop_assert!(r.generators().ncols() <= order * n && r.constraints().nrows() <= ck);
        for x in &pts {
            prop_assert!(z.contains(x), "sample {x:?} not in the input");
            prop_assert!(r.contains(x), "point {x:?} of the input lost by the reduction");
        }
    }
}

proptest! {
    #![proptest_config(config(8))]
    /// Exact strip intersection: a feasible point on the strip's boundary stays inside, and
    /// points of the set outside the strip are removed (the intersection is exact when no
    /// reduction is needed).
    #[test]
    fn strip_is_exact(seed in any::<u64>(), n in 1usize..=5, k in 0usize..=3, zero_width in any::<bool>()) {
        let mut gen = Gen::new(seed);
        let m = n + k + 2;
        let (z, pts) = random_cz(&mut gen, n, m, k.max(1), 4);
        let d = gen.generic_vec(n);
        let x0 = &pts[0];
        let e = if zero_width { 0.0 } else { gen.range(0.01, 1.0) * (d.amax() + 1.0) };
        let y = d.dot(x0) + if gen.bool(0.5) { e } else { -e };
        let limits = CzLimits::new(n, 40, 10).unwrap();
        let out = z.intersect_strip(&d, y, e, limits).unwrap();
        prop_assert!(out.contains(x0), "boundary point {x0:?} lost");
        for x in &pts[1..] {
            let dist = (d.dot(x) - y).abs() - e;
            if dist > 1e-6 * (1.0 + x.amax() + d.amax()) * d.amax() {
                prop_assert!(!out.contains(x), "point {x:?} outside the strip kept");
            }
        }
        // Far away: certified empty.
        let far = d.dot(z.center()).abs()
            + (z.generators().transpose() * &d).iter().map(|v| v.abs()).sum::<f64>();
        let r = z.intersect_strip(&d, far + e + 1.0, e, limits);
        prop_assert!(matches!(r, Err(Error::Empty { .. })), "{r:?}");
    }
}

proptest! {
    #![proptest_config(config(8))]
    /// The certified LP hull contains the sampled points and lies inside the propagated hull.
    #[test]
    fn hull_contains_points(seed in any::<u64>(), n in 1usize..=6, k in 1usize..=5) {
        let mut gen = Gen::new(seed);
        let m = n + k + gen.index(6);
        let (z, pts) = random_cz(&mut gen, n, m, k, 8);
        let lp = z.interval_hull().unwrap();
        let prop = z.propagated_hull().unwrap();
        for x in &pts {
            prop_assert!(lp.contains(x), "{x:?} outside the LP hull {lp:?}");
            prop_assert!(prop.contains(x), "{x:?} outside the propagated hull");
        }
        // Inside the propagated hull, up to the outward rounding of the box's own form.
        let tol = 1e-14 * (1.0 + prop.lower().amax() + prop.upper().amax());
        for i in 0..n {
            prop_assert!(lp.lower()[i] >= prop.lower()[i] - tol && lp.upper()[i] <= prop.upper()[i] + tol);
        }
    }
}

/// Hostile inputs: shapes, non-finite values, limits without room, empty sets.
#[test]
fn hostile_inputs() {
    let c = DVector::zeros(2);
    let g = DMatrix::identity(2, 2);
    let ok =
        |a: DMatrix<f64>, b: DVector<f64>| ConstrainedZonotope::new(c.clone(), g.clone(), a, b);
    assert!(matches!(
        ok(DMatrix::zeros(1, 3), DVector::zeros(1)),
        Err(Error::Dimension { .. })
    ));
    assert!(matches!(
        ok(DMatrix::zeros(1, 2), DVector::zeros(2)),
        Err(Error::Dimension { .. })
    ));
    assert!(matches!(
        ok(DMatrix::from_element(1, 2, f64::NAN), DVector::zeros(1)),
        Err(Error::NonFinite { .. })
    ));
    assert!(ConstrainedZonotope::new(
        DVector::zeros(0),
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 0),
        DVector::zeros(0)
    )
    .is_err());
    // x1 = 2 is outside [-1, 1]: certified empty by both hulls.
    let empty = ok(
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DVector::from_element(1, 2.0),
    )
    .unwrap();
    assert!(matches!(empty.propagated_hull(), Err(Error::Empty { .. })));
    assert!(matches!(empty.interval_hull(), Err(Error::Empty { .. })));
    assert!(!empty.contains(&DVector::zeros(2)));
    // The bounding box of an empty set still contains it (the zonotope's hull).
    assert!(empty.bounding_box().half_widths()[0] >= 1.0);
    // A zero row with b = 0 is no constraint; with b != 0 it is empty.
    let zero_row = ok(DMatrix::zeros(1, 2), DVector::zeros(1)).unwrap();
    assert!(zero_row.interval_hull().is_ok());
    let bad_row = ok(DMatrix::zeros(1, 2), DVector::from_element(1, 1e-3)).unwrap();
    assert!(matches!(
        bad_row.propagated_hull(),
        Err(Error::Empty { .. })
    ));
    // Limits need room; strip arguments are validated.
    assert!(CzLimits::new(2, 1, 1).is_err());
    let lim = CzLimits::new(2, 4, 2).unwrap();
    assert!(zero_row
        .intersect_strip(&DVector::zeros(3), 0.0, 1.0, lim)
        .is_err());
    assert!(zero_row
        .intersect_strip(&DVector::zeros(2), f64::NAN, 1.0, lim)
        .is_err());
    assert!(zero_row
        .intersect_strip(&DVector::zeros(2), 0.0, -1.0, lim)
        .is_err());
    assert!(!zero_row.contains(&DVector::from_element(2, f64::NAN)));
    assert!(!zero_row.contains(&DVector::zeros(3)));
}

/// A constrained-zonotope filter on a random run (n = 3, m = 2) after 3 steps, and the run.
fn filter_after_three_steps() -> (LinearSetFilter, Run) {
    let mut gen = Gen::new(11);
    let run = random_run(&mut gen, 3, 2, 0.9, 5);
    let mut f = LinearSetFilter::new(
        run.model.clone(),
        init_set(&run),
        Shape::ConstrainedZonotope,
        1,
    )
    .unwrap();
    for k in 0..3 {
        f.step(
            &run.inputs.row(k).transpose(),
            &run.outputs.row(k).transpose(),
        )
        .unwrap();
    }
    (f, run)
}

/// An inconsistent measurement: Error::Empty with measurement and step; the filter is
/// unchanged (transactional). Bad limits are refused.
#[test]
fn empty_update_leaves_filter_unchanged() {
    let (mut f, run) = filter_after_three_steps();
    let mut y = run.outputs.row(3).transpose();
    y[1] += 1e6;
    f.predict(&run.inputs.row(3).transpose()).unwrap();
    let predicted = f.clone();
    let r = f.update(&y);
    assert_eq!(
        r,
        Err(Error::Empty {
            measurement: Some(1),
            step: Some(4)
        })
    );
    assert_eq!(f, predicted);
    assert!(f.clone().with_limits(1, 1).is_err());
    assert!(f.clone().with_limits(0, 1).is_err());
    assert!(f.clone().with_constraints(100).is_err());
    // Conversions: the set as a box, a zonotope, a parallelotope (each containing it).
    let x = f.set().bounding_box().center().clone();
    for shape in [Shape::Box, Shape::Zonotope, Shape::Parallelotope] {
        let s = f.set().clone().into_shape(shape).unwrap();
        assert_eq!(s.shape(), shape);
        assert!(s.bounding_box().contains(&x));
    }
}

/// The measurement update proves emptiness once after all its strips; the error still names
/// the first strip that made the set certifiably empty (here the first of two, a later strip
/// consistent), and the set is unchanged.
#[test]
fn empty_update_names_the_first_inconsistent_strip() {
    let (mut f, run) = filter_after_three_steps();
    f.predict(&run.inputs.row(3).transpose()).unwrap();
    let predicted = f.clone();
    let mut y = run.outputs.row(3).transpose();
    y[0] -= 1e6;
    assert_eq!(
        f.update(&y),
        Err(Error::Empty {
            measurement: Some(0),
            step: Some(4)
        })
    );
    assert_eq!(f, predicted);
    // Both strips consistent: the update succeeds and keeps the truth.
    f.update(&run.outputs.row(3).transpose()).unwrap();
    assert!(f.set().contains(&run.truth[4]));
}
