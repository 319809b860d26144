//! The exact batch reference `batch_hull`: the certified interval hull of the
//! feasible set by LP over the history.
//! - soundness: the simulated truth is inside at every step;
//! - it is inside every sound filter's set (box and parallelotope filters), and its inner
//!   (primal) values lie within a solver tolerance of the certified outer bounds;
//! - exactness against brute force: n = 1 (where the interval recursion is exact) and n = 2 by
//!   vertex enumeration of the feasible polytope of (initial coordinates, noises);
//! - infeasible data (also data only the LP sees to be inconsistent) and bad arguments.

mod common;

use common::config;
use common::exact::exact_sum;
use common::gen::Gen;
use common::linsys::{acc_sum, trajectory};
use common::oracle::for_each_active_set;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::Rng;
use smest_core::{
    batch_hull, Error, IntervalBox as SBox, LinearModel, LinearSetFilter, Parallelotope, Shape,
    StateSet,
};

/// A random system, its data and simulated truth for `k` steps: generic ([`case`], the exact
/// trajectory rounded once per step) or exact ([`exact_case`]).
struct Case {
    model: LinearModel,
    initial: StateSet,
    u: DMatrix<f64>,
    y: DMatrix<f64>,
    truth: Vec<DVector<f64>>,
}

/// `q` noise inputs, `m` outputs; zero bounds appear now and then.
fn case(gen: &mut Gen, n: usize, q: usize, m: usize, k: usize, parallelotope: bool) -> Case {
    let a = DMatrix::identity(n, n) + DMatrix::from_fn(n, n, |_, _| 0.3 * gen.unit());
    let norm = a.clone().singular_values().max();
    let a = a * (1.0 / norm.max(1.0));
    let b = DMatrix::from_fn(n, 1, |_, _| gen.unit());
    let g = DMatrix::from_fn(n, q, |_, _| gen.unit());
    let c = DMatrix::from_fn(m, n, |_, _| gen.unit());
    let eps_w = gen.bounds_or_zero(q, 0.1, 0.02, 0.3);
    let eps_v = gen.bounds_or_zero(m, 0.1, 0.05, 0.5);
    let model = LinearModel::new(a, b, g, c, eps_w, eps_v).unwrap();
    let mut x = DVector::from_fn(n, |_, _| gen.unit());
    let half = gen.bounds_or_zero(n, 0.1, 0.3, 2.0);
    let center = DVector::from_fn(n, |i, _| x[i] + 0.8 * half[i] * gen.unit());
    let initial = if parallelotope {
        // A sheared box around the truth: x = center + T a with a chosen inside the cube.
        let t = DMatrix::from_fn(n, n, |i, j| if i == j { half[i] } else { 0.3 * gen.unit() });
        let a0 = DVector::from_fn(n, |_, _| 0.8 * gen.unit());
        x = acc_sum(n, &[(&t, &a0)]) + &center;
        StateSet::Parallelotope(Parallelotope::new(center, t).unwrap())
    } else {
        StateSet::Box(SBox::from_center(center, half).unwrap())
    };
    let (u, y, mut truth) = trajectory(gen, &model, x, k, 4);
    truth.remove(0);
    Case {
        model,
        initial,
        u,
        y,
        truth,
    }
}

/// A multiple of 2^-`bits` in [-1, 1].
fn dyadic(gen: &mut Gen, bits: i32) -> f64 {
    let steps = 1i64 << bits;
    (gen.rng.random_range(-steps..=steps) as f64) / steps as f64
}

fn dyadic_mat(gen: &mut Gen, r: usize, c: usize, bits: i32) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| dyadic(gen, bits))
}

/// A bound: 0 with probability `p_zero`, else a multiple of 1/64 in [lo, hi].
fn dyadic_bounds(gen: &mut Gen, n: usize, p_zero: f64, lo: f64, hi: f64) -> DVector<f64> {
    DVector::from_fn(n, |_, _| {
        if gen.bool(p_zero) {
            0.0
        } else {
            (gen.range(lo, hi) * 64.0).round().max(1.0) / 64.0
        }
    })
}

/// Like [`case`], but every number is a short dyadic and the simulation is checked to be
/// exact in f64, so the data are an exact trajectory of the model and the truth is exactly
/// feasible — also with zero-width bounds, where data rounded once can be inconsistent in exact
/// arithmetic (then a certified `Empty` would be right; deep run seed 14283272769760625770).
/// None when some step would round (the caller draws again).
fn exact_case(gen: &mut Gen, n: usize, q: usize, m: usize, k: usize, par: bool) -> Option<Case> {
    // A = 3/4 I + D / 8 with D a multiple of 1/4: |A|_inf <= 3/4 + n / 8.
    let a = DMatrix::identity(n, n) * 0.75 + dyadic_mat(gen, n, n, 2) * 0.125;
    let b = dyadic_mat(gen, n, 1, 4);
    let g = dyadic_mat(gen, n, q, 4);
    let c = dyadic_mat(gen, m, n, 4);
    let eps_w = dyadic_bounds(gen, q, 0.1, 0.02, 0.3);
    let eps_v = dyadic_bounds(gen, m, 0.1, 0.05, 0.5);
    let model = LinearModel::new(a, b, g, c, eps_w.clone(), eps_v.clone()).unwrap();
    let half = dyadic_bounds(gen, n, 0.1, 0.3, 2.0);
    let mut x = DVector::from_fn(n, |_, _| dyadic(gen, 4));
    let shift = DVector::from_fn(n, |i, _| half[i] * 0.75 * dyadic(gen, 4));
    let center = exact_sum(
        n,
        &[
            (&DMatrix::identity(n, n), &x),
            (&DMatrix::identity(n, n), &shift),
        ],
    )?;
    let initial = if par {
        let t = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                half[i]
            } else {
                0.25 * dyadic(gen, 4)
            }
        });
        let a0 = DVector::from_fn(n, |_, _| 0.75 * dyadic(gen, 4));
        x = exact_sum(n, &[(&DMatrix::identity(n, n), &center), (&t, &a0)])?;
        StateSet::Parallelotope(Parallelotope::new(center, t).unwrap())
    } else {
        StateSet::Box(SBox::from_center(center, half).unwrap())
    };
    let noise = |gen: &mut Gen, eps: &DVector<f64>| {
        DVector::from_fn(eps.len(), |i, _| match gen.index(4) {
            0 => eps[i],
            1 => -eps[i],
            _ => eps[i] * dyadic(gen, 4),
        })
    };
    let (mut u, mut y, mut truth) = (DMatrix::zeros(k, 1), DMatrix::zeros(k, m), Vec::new());
    let id_m = DMatrix::identity(m, m);
    for s in 0..k {
        let uk = DVector::from_element(1, dyadic(gen, 4));
        let w = noise(gen, &eps_w);
        x = exact_sum(n, &[(model.a(), &x), (model.b(), &uk), (model.g(), &w)])?;
        let v = noise(gen, &eps_v);
        let ys = exact_sum(m, &[(model.c(), &x), (&id_m, &v)])?;
        u.set_row(s, &uk.transpose());
        y.set_row(s, &ys.transpose());
        truth.push(x.clone());
    }
    Some(Case {
        model,
        initial,
        u,
        y,
        truth,
    })
}

/// An exact case (drawn again until the simulation is exact; it almost always is at once).
fn exact_case_retry(gen: &mut Gen, n: usize, q: usize, m: usize, k: usize, par: bool) -> Case {
    (0..100)
        .find_map(|_| exact_case(gen, n, q, m, k, par))
        .expect("no exact dyadic simulation in 100 draws")
}

/// How far apart the solver's primal values may be: it is feasible up to its tolerance
/// (clarabel's default 1e-8, relative), checked at 100 times that, as the certificate gap.
fn inner_tol(width: f64) -> f64 {
    1e-6 * (1.0 + width)
}

proptest! {
    #![proptest_config(config(40))]
    /// Truth inside at every step (exact dyadic data, so exactly inside); the hull inside both
    /// filters' sets (they clip it: a check of the clipping); the inner values ordered and
    /// within 1e-6 of the widths of the certified bounds.
    #[test]
    fn truth_inside_and_inside_the_filters(seed in any::<u64>()) {
        let mut gen = Gen::new(seed);
        let n = 1 + gen.index(3);
        let (q, m) = (1 + gen.index(n), 1 + gen.index(n));
        let k = 1 + gen.index(6);
        let par = gen.bool(0.3);
        let cs = exact_case_retry(&mut gen, n, q, m, k, par);
        let h = batch_hull(&cs.model, &cs.initial, &cs.u, &cs.y, None).unwrap();
        prop_assert_eq!(h.steps.clone(), (0..k).collect::<Vec<_>>());
        prop_assert_eq!(h.fallbacks, 0);
        let mut boxes = Vec::new();
        for shape in [Shape::Box, Shape::Parallelotope] {
            let mut f = LinearSetFilter::new(cs.model.clone(), cs.initial.clone(), shape, 1).unwrap();
            boxes.push(f.run(&cs.u, &cs.y).unwrap());
        }
        for s in 0..k {
            for i in 0..n {
                let (lo, hi) = (h.lower[(s, i)], h.upper[(s, i)]);
                let x = cs.truth[s][i];
                prop_assert!(lo <= x && x <= hi,
                    "step {s} coordinate {i}: truth {x} outside [{lo}, {hi}]");
                let (il, iu) = (h.inner_lower[(s, i)], h.inner_upper[(s, i)]);
                let width = hi - lo;
                // Deep run seed 3870943790573987165: a hull 5e-9 wide whose primal minimum
                // came out 1.1e-9 above its primal maximum (both within the solver tolerance).
                prop_assert!(lo <= il && il <= iu + inner_tol(width) && iu <= hi,
                    "inner [{il}, {iu}] of [{lo}, {hi}]");
                prop_assert!((il - lo) + (hi - iu) <= 1e-6 * (1.0 + width),
                    "certificate gap {} at width {width}", (il - lo) + (hi - iu));
                for sets in &boxes {
                    let bb = sets[s].bounding_box();
                    // The certified bounds are outer by the solver's tolerance.
                    let tol = 1e-6 * (1.0 + width);
                    prop_assert!(lo >= bb.lower()[i] - tol && hi <= bb.upper()[i] + tol,
                        "hull [{lo}, {hi}] not inside the filter's [{}, {}]",
                        bb.lower()[i], bb.upper()[i]);
                }
            }
        }
    }

    /// n = 1: the interval recursion (the box filter) is exact, so the hull equals it.
    #[test]
    fn one_dimension_equals_the_exact_recursion(seed in any::<u64>()) {
        let mut gen = Gen::new(seed);
        let k = 1 + gen.index(8);
        let cs = exact_case_retry(&mut gen, 1, 1, 1, k, false);
        let h = batch_hull(&cs.model, &cs.initial, &cs.u, &cs.y, None).unwrap();
        let mut f = LinearSetFilter::new(cs.model.clone(), cs.initial.clone(), Shape::Box, 1).unwrap();
        let sets = f.run(&cs.u, &cs.y).unwrap();
        for (s, set) in sets.iter().enumerate() {
            let bb = set.bounding_box();
            let tol = 1e-6 * (1.0 + bb.half_widths()[0]);
            prop_assert!((h.lower[(s, 0)] - bb.lower()[0]).abs() <= tol
                && (h.upper[(s, 0)] - bb.upper()[0]).abs() <= tol,
                "step {s}: hull [{}, {}] vs exact [{}, {}]", h.lower[(s, 0)], h.upper[(s, 0)],
                bb.lower()[0], bb.upper()[0]);
        }
    }
}

/// Solve the square system `m z = r` (None if singular).
fn solve(m: &DMatrix<f64>, r: &DVector<f64>) -> Option<DVector<f64>> {
    let lu = m.clone().lu();
    let z = lu.solve(r)?;
    let back = m * &z - r;
    (z.iter().all(|v| v.is_finite()) && back.amax() <= 1e-9 * (1.0 + r.amax())).then_some(z)
}

/// The exact hull of x_H by vertex enumeration: x_H is affine in z = (a, w_0..w_{H-1})
/// (x_H = x0(a) rolled through the dynamics), the feasible z form a polytope, and the extreme
/// values of each coordinate are attained at its vertices (every choice of dim(z) active
/// constraints, solved and kept if feasible).
fn vertex_hull(cs: &Case, hsteps: usize) -> (DVector<f64>, DVector<f64>) {
    let m = &cs.model;
    let n = m.state_dim();
    let q = m.g().ncols();
    let (t, c0) = match &cs.initial {
        StateSet::Box(b) => (DMatrix::from_diagonal(b.half_widths()), b.center().clone()),
        StateSet::Parallelotope(p) => (p.generators().clone(), p.center().clone()),
        StateSet::Zonotope(z) => (z.generators().clone(), z.center().clone()),
        StateSet::ConstrainedZonotope(_) => {
            unreachable!("cases start from boxes or parallelotopes")
        }
    };
    let d = n + q * hsteps;
    // x_k = M_k z + o_k.
    let mut mk = DMatrix::zeros(n, d);
    mk.columns_mut(0, n).copy_from(&t);
    let mut ok = c0.clone();
    // Constraints g . z <= r.
    let mut rows: Vec<(DVector<f64>, f64)> = Vec::new();
    for j in 0..d {
        let bound = if j < n { 1.0 } else { m.eps_w()[(j - n) % q] };
        let mut e = DVector::zeros(d);
        e[j] = 1.0;
        rows.push((e.clone(), bound));
        rows.push((-e, bound));
    }
    for k in 0..hsteps {
        let mut next = m.a() * &mk;
        next.columns_mut(n + k * q, q).copy_from(m.g());
        ok = m.a() * &ok + m.b() * cs.u.row(k).transpose();
        mk = next;
        for r in 0..m.c().nrows() {
            let g = (m.c().row(r) * &mk).transpose();
            let co = (m.c().row(r) * &ok)[0];
            let (y, e) = (cs.y[(k, r)], m.eps_v()[r]);
            rows.push((g.clone(), y + e - co));
            rows.push((-g, e - y + co));
        }
    }
    let mut lo = DVector::repeat(n, f64::INFINITY);
    let mut hi = DVector::repeat(n, f64::NEG_INFINITY);
    for_each_active_set(&rows, d, |mat, rhs| {
        if let Some(z) = solve(&mat, &rhs) {
            if rows
                .iter()
                .all(|(g, r)| g.dot(&z) <= r + 1e-9 * (1.0 + r.abs()))
            {
                let x = &mk * &z + &ok;
                lo = lo.inf(&x);
                hi = hi.sup(&x);
            }
        }
    });
    (lo, hi)
}

/// n = 2, one noise input, one or two steps: the hull equals the vertex-enumeration hull.
#[test]
fn two_dimensions_match_vertex_enumeration() {
    let mut gen = Gen::new(7);
    let mut checked = 0;
    for trial in 0..40 {
        let hsteps = 1 + trial % 2;
        let mut cs = case(&mut gen, 2, 1, 1, hsteps, trial % 3 == 0);
        // Generic data (no zero-width bound: the vertex test needs general position).
        let (a, b, g, c) = (
            cs.model.a().clone(),
            cs.model.b().clone(),
            cs.model.g().clone(),
            cs.model.c().clone(),
        );
        cs.model = LinearModel::new(
            a,
            b,
            g,
            c,
            DVector::from_element(1, 0.2),
            DVector::from_element(1, 0.3),
        )
        .unwrap();
        if let StateSet::Box(bx) = &cs.initial {
            cs.initial = StateSet::Box(
                SBox::from_center(bx.center().clone(), DVector::from_element(2, 1.0)).unwrap(),
            );
        }
        let h = match batch_hull(&cs.model, &cs.initial, &cs.u, &cs.y, Some(&[hsteps - 1])) {
            Ok(h) => h,
            Err(Error::Empty { .. }) => continue, // re-drawn bounds made the data inconsistent
            Err(e) => panic!("{e}"),
        };
        let (lo, hi) = vertex_hull(&cs, hsteps);
        assert!(
            lo.iter().all(|v| v.is_finite()),
            "the vertex enumeration found no vertex"
        );
        for i in 0..2 {
            let tol = 1e-6 * (1.0 + hi[i] - lo[i]);
            assert!(
                h.lower[(0, i)] <= lo[i] + 1e-9 && h.upper[(0, i)] >= hi[i] - 1e-9,
                "trial {trial}: hull [{}, {}] misses the vertices' [{}, {}]",
                h.lower[(0, i)],
                h.upper[(0, i)],
                lo[i],
                hi[i]
            );
            assert!(
                h.lower[(0, i)] >= lo[i] - tol && h.upper[(0, i)] <= hi[i] + tol,
                "trial {trial}: hull [{}, {}] looser than the exact [{}, {}]",
                h.lower[(0, i)],
                h.upper[(0, i)],
                lo[i],
                hi[i]
            );
        }
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} consistent trials");
}

fn simple_model(eps_w: f64, eps_v: f64, c: DMatrix<f64>) -> LinearModel {
    let m = c.nrows();
    LinearModel::new(
        DMatrix::identity(2, 2),
        DMatrix::zeros(2, 0),
        DMatrix::identity(2, 2),
        c,
        DVector::repeat(2, eps_w),
        DVector::repeat(m, eps_v),
    )
    .unwrap()
}

fn unit_box() -> StateSet {
    StateSet::Box(SBox::from_center(DVector::zeros(2), DVector::repeat(2, 1.0)).unwrap())
}

/// Data the box filter already finds inconsistent, and data only the LP finds inconsistent:
/// no process noise, strips in three directions at two steps; both filters stay non-empty
/// (their sets over-approximate the hexagon of step 0), the six strips together miss by 0.02.
#[test]
fn inconsistent_data_is_an_empty_set() {
    let sum = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
    let model = simple_model(0.0, 0.01, sum);
    let u = DMatrix::zeros(2, 0);
    let far = DMatrix::from_row_slice(2, 1, &[5.0, 5.0]);
    assert!(matches!(
        batch_hull(&model, &unit_box(), &u, &far, None),
        Err(Error::Empty { .. })
    ));
    let c = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    let model = LinearModel::new(
        DMatrix::identity(2, 2),
        DMatrix::zeros(2, 0),
        DMatrix::identity(2, 2),
        c,
        DVector::zeros(2),
        DVector::from_vec(vec![0.3, 0.3, 0.05]),
    )
    .unwrap();
    let y = DMatrix::from_row_slice(2, 3, &[0.16, 0.83, 0.40, -0.07, 0.52, 0.54]);
    for shape in [Shape::Box, Shape::Parallelotope] {
        let mut f = LinearSetFilter::new(model.clone(), unit_box(), shape, 1).unwrap();
        assert!(
            f.run(&u, &y).is_ok(),
            "the {shape:?} filter should not see it"
        );
    }
    match batch_hull(&model, &unit_box(), &u, &y, Some(&[1])) {
        Err(Error::Empty { step, .. }) => assert_eq!(step, Some(2)),
        other => panic!("expected Empty, got {other:?}"),
    }
    // The first step alone is consistent.
    let h = batch_hull(&model, &unit_box(), &u, &y, Some(&[0])).unwrap();
    assert!(h.lower[(0, 0)] <= h.upper[(0, 0)]);
}

/// Degenerate data: a point start, zero process noise, zero-width measurements (equality
/// rows), steps in any order with repeats, no steps.
#[test]
fn degenerate_inputs() {
    let c = DMatrix::from_row_slice(1, 2, &[1.0, -1.0]);
    let model = simple_model(0.0, 0.0, c);
    let start = StateSet::Box(SBox::point(DVector::from_vec(vec![0.5, 0.25])).unwrap());
    let u = DMatrix::zeros(3, 0);
    let y = DMatrix::from_row_slice(3, 1, &[0.25, 0.25, 0.25]);
    let h = batch_hull(&model, &start, &u, &y, Some(&[2, 0, 2])).unwrap();
    assert_eq!(h.steps, vec![2, 0, 2]);
    for r in 0..3 {
        assert!((h.lower[(r, 0)] - 0.5).abs() <= 1e-7 && (h.upper[(r, 0)] - 0.5).abs() <= 1e-7);
        assert!(h.lower[(r, 1)] <= 0.25 && h.upper[(r, 1)] >= 0.25);
    }
    let none = batch_hull(&model, &start, &u, &y, Some(&[])).unwrap();
    assert_eq!(none.lower.nrows(), 0);
    // Zero-width measurement of a free state: pins x1 - x2 exactly.
    let free = simple_model(0.1, 0.0, DMatrix::from_row_slice(1, 2, &[1.0, -1.0]));
    let h = batch_hull(
        &free,
        &unit_box(),
        &DMatrix::zeros(1, 0),
        &DMatrix::from_element(1, 1, 0.0),
        None,
    )
    .unwrap();
    assert!(h.upper[(0, 0)] - h.lower[(0, 0)] <= 2.2 + 1e-6);
}

#[test]
fn bad_arguments_are_errors() {
    let model = simple_model(0.1, 0.1, DMatrix::identity(2, 2));
    let u = DMatrix::zeros(2, 0);
    let y = DMatrix::zeros(2, 2);
    let one = StateSet::Box(SBox::point(DVector::zeros(1)).unwrap());
    assert!(matches!(
        batch_hull(&model, &one, &u, &y, None),
        Err(Error::Dimension { .. })
    ));
    assert!(matches!(
        batch_hull(&model, &unit_box(), &DMatrix::zeros(3, 0), &y, None),
        Err(Error::Dimension { .. })
    ));
    assert!(matches!(
        batch_hull(&model, &unit_box(), &u, &DMatrix::zeros(2, 3), None),
        Err(Error::Dimension { .. })
    ));
    let mut bad = y.clone();
    bad[(1, 0)] = f64::NAN;
    assert!(matches!(
        batch_hull(&model, &unit_box(), &u, &bad, None),
        Err(Error::NonFinite { .. })
    ));
    bad[(1, 0)] = f64::INFINITY;
    assert!(matches!(
        batch_hull(&model, &unit_box(), &u, &bad, None),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        batch_hull(&model, &unit_box(), &u, &y, Some(&[2])),
        Err(Error::Invalid(_))
    ));
}
