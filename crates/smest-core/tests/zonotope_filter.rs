//! The zonotope filter: the truth is inside at every step of random runs
//! (stable and marginally stable, n up to 12, degenerate noise, zero-width strips); the
//! reduction contains its input (support functions in random directions, 2-D vertices);
//! strip intersection contains Z ∩ S (its extreme points); tightness against the exact hull
//! by LP over the history; empty data are reported and leave the filter unchanged.

mod common;

use common::gen::Gen;
use common::linsys::{degenerate_run, exact_hull, random_run, Run};
use common::{cases_for, config};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

use smest_core::{
    zonotope_intersect_strip, zonotope_reduce, zonotope_time_update, Error, IntervalBox as SBox,
    LinearSetFilter, Shape, StateSet, Zonotope,
};

/// Support function h_Z(v) = v'c + sum_j |v'g_j| (accurate enough for a relative test).
fn support(z: &Zonotope, v: &DVector<f64>) -> f64 {
    let g = z.generators();
    v.dot(z.center())
        + (0..g.ncols())
            .map(|j| v.dot(&g.column(j)).abs())
            .sum::<f64>()
}

fn random_zonotope(gen: &mut Gen, n: usize, m: usize) -> Zonotope {
    let s = gen.scale();
    let mut g = gen.mat(n, m) * s;
    if gen.bool(0.1) && m > 1 {
        let c0 = g.column(0).clone_owned();
        g.set_column(1, &(c0 * 0.5)); // parallel generators
    }
    Zonotope::new(gen.vec(n) * s, g).unwrap()
}

/// The zonotope filter of `order` on `run`'s model from its initial box.
fn zfilter(run: &Run, order: usize, passes: usize) -> smest_core::Result<LinearSetFilter> {
    LinearSetFilter::new(run.model.clone(), init_set(run), Shape::Zonotope, passes)?
        .with_order(order)
}

fn init_set(run: &Run) -> StateSet {
    StateSet::Box(SBox::from_center(run.c0.clone(), run.h0.clone()).unwrap())
}

/// Run the zonotope filter on `run`, asserting the truth inside R(k|k-1) and R(k|k) (the
/// bounding box at every step, the full (certified) membership test every `full`-th step and
/// at the end, for every n).
fn check_run(run: &Run, order: usize, passes: usize, full: usize) -> Result<(), TestCaseError> {
    let mut f = zfilter(run, order, passes).unwrap();
    let n = run.model.state_dim();
    let steps = run.inputs.nrows();
    for k in 0..steps {
        let u = run.inputs.row(k).transpose();
        let y = run.outputs.row(k).transpose();
        let x = &run.truth[k + 1];
        for (phase, r) in [("prediction", f.predict(&u)), ("update", f.update(&y))] {
            prop_assert!(r.is_ok(), "{phase} at step {k}: {r:?}");
            let StateSet::Zonotope(z) = f.set() else {
                return Err(TestCaseError::fail("not a zonotope"));
            };
            prop_assert!(z.generators().ncols() <= order * n, "too many generators");
            prop_assert!(
                common::all_finite(z.generators().iter().chain(z.center())),
                "non-finite set"
            );
            let bb = z.bounding_box();
            prop_assert!(bb.contains(x), "{phase} {k}: truth outside the hull");
            if k % full == 0 || k + 1 == steps {
                prop_assert!(z.contains(x), "{phase} {k}: truth {x:?} outside {z:?}");
            }
            // Support functions: the rows of C and pseudo-random directions (all n).
            let scale = z.center().amax() + z.generators().amax() + x.amax();
            let mut dirs: Vec<DVector<f64>> = (0..run.model.output_dim())
                .map(|i| run.model.c().row(i).transpose())
                .collect();
            for t in 0..40 {
                dirs.push(DVector::from_fn(n, |i, _| ((t * 31 + i * 17) as f64).sin()));
            }
            for v in &dirs {
                prop_assert!(
                    v.dot(x) <= support(z, v) + 1e-12 * scale * v.amax() * n as f64,
                    "{phase} {k}: truth beyond the support in {v:?}"
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(10))]
    /// Small n, stable or marginally stable, order 1..4, one or two passes.
    #[test]
    fn truth_inside_small(seed in any::<u64>(), n in 1usize..=4, m in 1usize..=4,
                          marginal in any::<bool>(), order in 1usize..=4, passes in 1usize..=2) {
        let mut gen = Gen::new(seed);
        let run = random_run(&mut gen, n, m, if marginal { 1.0 } else { 0.9 }, 12);
        check_run(&run, order, passes, 4)?;
    }
}

proptest! {
    #![proptest_config(config(20))]
    /// n up to 12 (fewer cases; the full membership test at every 8th step and the last).
    #[test]
    fn truth_inside_large(seed in any::<u64>(), n in 5usize..=12, m in 1usize..=6,
                          order in 1usize..=4) {
        let mut gen = Gen::new(seed);
        let run = random_run(&mut gen, n, m, 1.0, 8);
        check_run(&run, order, 1, 8)?;
    }
}

proptest! {
    #![proptest_config(config(10))]
    /// Degenerate data: zero process noise, zero-width strips (exact measurements), a point
    /// start, a singular A.
    #[test]
    fn truth_inside_degenerate(seed in any::<u64>(), n in 1usize..=4, kind in 0usize..4) {
        let mut gen = Gen::new(seed);
        let run = degenerate_run(&mut gen, n, kind, 10);
        check_run(&run, 2, 1, 1)?;
    }
}

proptest! {
    #![proptest_config(config(2))]
    /// Reduction contains its input: support function in random directions and the axes.
    #[test]
    fn reduction_contains(seed in any::<u64>(), n in 1usize..=6, extra in 0usize..20,
                          order in 1usize..=3) {
        let mut gen = Gen::new(seed);
        let z = random_zonotope(&mut gen, n, order * n + extra);
        let r = zonotope_reduce(z.clone(), order).unwrap();
        prop_assert!(r.generators().ncols() <= order * n);
        let scale = z.center().amax() + z.generators().amax();
        let mut dirs: Vec<DVector<f64>> = (0..n)
            .flat_map(|i| {
                let e = DVector::from_fn(n, |k, _| if k == i { 1.0 } else { 0.0 });
                [e.clone(), -e]
            })
            .collect();
        for _ in 0..20 {
            dirs.push(gen.generic_vec(n));
        }
        for v in &dirs {
            let (hz, hr) = (support(&z, v), support(&r, v));
            prop_assert!(hr >= hz - 1e-12 * scale * v.amax(), "direction {v:?}: {hr} < {hz}");
        }
    }
}

proptest! {
    #![proptest_config(config(10))]
    /// 2-D: every vertex of Z is in the reduced zonotope.
    #[test]
    fn reduction_contains_vertices(seed in any::<u64>(), m in 2usize..14) {
        let mut gen = Gen::new(seed);
        let z = random_zonotope(&mut gen, 2, m);
        let r = zonotope_reduce(z.clone(), 1 + gen.index(3)).unwrap();
        for v in z.vertices().unwrap() {
            prop_assert!(r.contains(&v), "vertex {v:?} of {z:?} outside {r:?}");
        }
    }
}

proptest! {
    #![proptest_config(config(4))]
    /// Z ∩ S: points of Z on the boundary of S (and random points of Z ∩ S) stay inside;
    /// an empty intersection errs and leaves Z unchanged.
    #[test]
    fn strip_contains_intersection(seed in any::<u64>(), n in 1usize..=5, m in 1usize..12,
                                   zero_width in any::<bool>()) {
        let mut gen = Gen::new(seed);
        let z = random_zonotope(&mut gen, n, m);
        let d = gen.generic_vec(n);
        let g = z.generators();
        let point = |xi: &DVector<f64>| z.center() + g * xi;
        // A vertex-like point of Z, and the strip with it on its boundary.
        let xi0 = DVector::from_fn(m, |_, _| if gen.bool(0.5) { 1.0 } else { -1.0 });
        let x0 = point(&xi0);
        let e = if zero_width { 0.0 } else { gen.range(0.0, 1.0) * (d.amax() + 1.0) };
        let y = d.dot(&x0) + if gen.bool(0.5) { e } else { -e };
        let mut out = z.clone();
        zonotope_intersect_strip(&mut out, 4, &d, y, e).unwrap();
        prop_assert!(out.contains(&x0), "boundary point {x0:?} lost");
        for _ in 0..20 {
            let xi = DVector::from_fn(m, |_, _| gen.unit());
            let x = point(&xi);
            if (d.dot(&x) - y).abs() <= e {
                prop_assert!(out.contains(&x), "point {x:?} of Z ∩ S lost");
            }
        }
        // Far away: empty, unchanged.
        let far = support(&z, &d) + 1.0 + e;
        let mut same = z.clone();
        let r = zonotope_intersect_strip(&mut same, 4, &d, far + e + 1.0, e);
        prop_assert!(matches!(r, Err(Error::Empty { .. })), "{r:?}");
        prop_assert_eq!(same, z);
    }
}

proptest! {
    #![proptest_config(config(4))]
    /// `Zonotope::contains` is certified both ways (n up to 12, up to 4n generators, some
    /// parallel or zero): boundary points c + G ξ (ξ with entries ±1 and some inside) are
    /// accepted, points 1e-6 (relative) beyond the support in a random direction are rejected
    /// (the zero zonotope included: deep run seed 6406032211203309811, n = 1).
    #[test]
    fn contains_is_certified(seed in any::<u64>(), n in 1usize..=12, k in 1usize..=4) {
        let mut gen = Gen::new(seed);
        let m = k * n;
        let mut z = random_zonotope(&mut gen, n, m);
        if gen.bool(0.2) {
            let mut g = z.generators().clone();
            g.set_column(m - 1, &DVector::zeros(n));
            z = Zonotope::new(z.center().clone(), g).unwrap();
        }
        let g = z.generators();
        let scale = z.center().amax() + g.amax();
        for _ in 0..4 {
            let xi = DVector::from_fn(m, |_, _| match gen.index(3) {
                0 => 1.0,
                1 => -1.0,
                _ => gen.unit(),
            });
            let x = z.center() + g * &xi;
            prop_assert!(z.contains(&x), "boundary point {x:?} of {z:?} rejected");
            let u = gen.generic_vec(n);
            let u = &u / u.norm();
            let top = z.center() + g * DVector::from_fn(m, |j, _| g.column(j).dot(&u).signum());
            // 1e-6 of the set's scale beyond the support (1e-6 when the set is the point 0,
            // where a relative offset would be no offset).
            let out = &top + &u * (1e-6 * if scale > 0.0 { scale } else { 1.0 });
            prop_assert!(!z.contains(&out), "point {out:?} beyond the support accepted");
        }
    }
}

/// Time update contains A Z + B u + W B_inf: the image of every vertex of Z plus the
/// noise corners (2-D, by membership).
#[test]
fn time_update_contains_image() {
    let mut gen = Gen::new(5);
    for _ in 0..cases_for(40) {
        let m = 2 + gen.index(6);
        let z = random_zonotope(&mut gen, 2, m);
        let a = gen.mat(2, 2);
        let b = gen.mat(2, 1);
        let u = gen.vec(1);
        let w = gen.mat(2, 2);
        let out = zonotope_time_update(&z, 2, &a, &b, &u, &w).unwrap();
        for v in z.vertices().unwrap() {
            for s in [[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]] {
                let x = &a * &v + &b * &u + &w * DVector::from_row_slice(&s);
                assert!(out.contains(&x), "{x:?} outside {out:?}");
            }
        }
    }
}

/// An inconsistent measurement: Error::Empty with measurement and step; the filter is
/// unchanged (transactional).
#[test]
fn empty_update_leaves_filter_unchanged() {
    let mut gen = Gen::new(11);
    let run = random_run(&mut gen, 3, 2, 0.9, 5);
    let mut f = zfilter(&run, 3, 1).unwrap();
    for k in 0..3 {
        let u = run.inputs.row(k).transpose();
        let y = run.outputs.row(k).transpose();
        f.step(&u, &y).unwrap();
    }
    let before = f.clone();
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
    assert_ne!(f, before);
    assert!(zfilter(&run, 0, 1).is_err());
}

/// Tightness against the exact hull (LP over the history) at the last step, on stable and
/// marginally stable systems: mean ratio and worst coordinate, asserted at the measured level
/// (see benches/README.md for the table), beside the parallelotope filter on the same data.
#[test]
fn tightness_against_exact_hull() {
    let cases: &[(usize, usize, f64)] = &[(2, 1, 0.9), (2, 1, 1.0), (4, 2, 0.9), (4, 2, 1.0)];
    let (mut zsum, mut psum, mut count, mut zworst) = (0.0, 0.0, 0.0, 0.0f64);
    for (t, &(n, m, radius)) in cases.iter().enumerate() {
        for s in 0..2u64 {
            let mut gen = Gen::new(100 * t as u64 + s);
            let steps = 25;
            let run = random_run(&mut gen, n, m, radius, steps);
            let (lo, hi) = exact_hull(&run, steps);
            let ratios = |sh: Shape| -> Vec<f64> {
                let f = LinearSetFilter::new(run.model.clone(), init_set(&run), sh, 1).unwrap();
                let mut f = f.with_order(3).unwrap();
                f.run_with(&run.inputs, &run.outputs, |_, _| {}).unwrap();
                let bb = f.set().bounding_box();
                (0..n)
                    .map(|i| 2.0 * bb.half_widths()[i] / (hi[i] - lo[i]))
                    .collect()
            };
            let rz = ratios(Shape::Zonotope);
            let rp = ratios(Shape::Parallelotope);
            for v in rz.iter() {
                assert!(
                    *v >= 1.0 - 1e-6,
                    "zonotope tighter than the exact hull: {v}"
                );
            }
            zsum += rz.iter().sum::<f64>() / n as f64;
            psum += rp.iter().sum::<f64>() / n as f64;
            zworst = zworst.max(rz.iter().cloned().fold(0.0, f64::max));
            count += 1.0;
        }
    }
    let (zmean, pmean) = (zsum / count, psum / count);
    eprintln!("zonotope mean {zmean:.3} worst {zworst:.3}; parallelotope mean {pmean:.3}");
    // Measured: zonotope mean 2.26, worst 3.67; parallelotope mean 2.03 (n = 2 favours the
    // parallelotope, n >= 4 the zonotope: see the table in benches/README.md).
    assert!(zmean <= 2.5, "zonotope mean ratio {zmean}");
    assert!(zworst <= 4.5, "zonotope worst ratio {zworst}");
    assert!(
        zmean <= pmean * 1.2,
        "zonotope {zmean} vs parallelotope {pmean}"
    );
}

/// The zero zonotope {0} holds 0 and nothing else (the deep-run case of
/// `contains_is_certified` whose "beyond" point had been 0 itself).
#[test]
fn zero_zonotope_is_a_point() {
    let z = Zonotope::new(DVector::zeros(1), DMatrix::zeros(1, 1)).unwrap();
    assert!(z.contains(&DVector::zeros(1)));
    for x in [1e-6, -1e-6, f64::MIN_POSITIVE] {
        assert!(
            !z.contains(&DVector::from_element(1, x)),
            "{x} inside {{0}}"
        );
    }
}
