//! Time to contact, geometry (SPEC 7.1, 7.3): B-spline area matrix S against numerical
//! integration and polygon areas, the shape-space round trip, and Theorem 6.1 against brute
//! force (dense sampling of the box, full vertex enumeration).

mod common;

use common::config;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::ttc::bspline::{cardinal, ClosedBSpline};
use smest_core::ttc::{tau_bounds, ShapeSpace, TauEvaluator};
use smest_core::IntervalBox as SBox;

/// A random star-shaped template of m control points (counter-clockwise, y up).
fn template(rng: &mut StdRng, m: usize) -> (Vec<f64>, Vec<f64>) {
    let (cx, cy) = (rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0));
    (0..m)
        .map(|i| {
            let th = std::f64::consts::TAU * i as f64 / m as f64;
            let r = rng.random_range(20.0..40.0);
            (cx + r * th.cos(), cy + r * th.sin())
        })
        .unzip()
}

/// The first six entries as a shape vector.
fn a6(v: &[f64]) -> [f64; 6] {
    v[..6].try_into().unwrap()
}

/// Shoelace area of the curve sampled at k points per span.
fn polygon_area(sp: &ClosedBSpline, x: &[f64], y: &[f64], k: usize) -> f64 {
    let n = sp.count() * k;
    let pts: Vec<(f64, f64)> = (0..n)
        .map(|i| sp.point(x, y, i as f64 / k as f64).unwrap())
        .collect();
    (0..n)
        .map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum::<f64>()
        / 2.0
}

#[test]
fn cardinal_splines_partition_unity() {
    for h in 1..=7 {
        for s in 0..50 {
            let u = s as f64 / 50.0;
            let total: f64 = (0..=h).map(|k| cardinal(h, u + k as f64)).sum();
            assert!((total - 1.0).abs() < 1e-13, "h = {h}, u = {u}: {total}");
        }
    }
}

#[test]
fn area_matrix_matches_numerical_integration() {
    for h in 1..=5 {
        for m in [h + 1, h + 2, 2 * h + 1, 9, 12] {
            let sp = ClosedBSpline::new(h, m).unwrap();
            let s = sp.area_matrix();
            // Midpoint rule with 4000 points per span on B_i(u) B_j'(u).
            let k = 4000;
            let mut num = DMatrix::zeros(m, m);
            for t in 0..m * k {
                let u = (t as f64 + 0.5) / k as f64;
                let (i0, b) = sp.basis(u);
                let (j0, db) = sp.basis_derivative(u);
                for a in 0..=h {
                    for c in 0..=h {
                        num[((i0 + a) % m, (j0 + c) % m)] += b[a] * db[c] / k as f64;
                    }
                }
            }
            let err = (&s - &num).amax();
            assert!(err < 1e-6, "h = {h}, m = {m}: |S - numerical| = {err}");
            assert_eq!(
                s.clone() + s.transpose(),
                DMatrix::zeros(m, m),
                "S antisymmetric"
            );
            let h_metric = sp.metric();
            assert!(
                (h_metric.sum() - 1.0).abs() < 1e-12,
                "H sums to 1 (partition of unity)"
            );
        }
    }
}

proptest! {
    #![proptest_config(config(40))]
    /// X' S Y equals the shoelace area of the densely sampled curve.
    #[test]
    fn area_matches_polygon(seed in any::<u64>(), h in 1usize..=5, extra in 0usize..8) {
        let mut rng = StdRng::seed_from_u64(seed);
        let m = h + 1 + extra;
        let (x, y) = template(&mut rng, m);
        let sp = ClosedBSpline::new(h, m).unwrap();
        let s = sp.area_matrix();
        let a = DVector::from_column_slice(&x).dot(&(&s * DVector::from_column_slice(&y)));
        let poly = polygon_area(&sp, &x, &y, 2000);
        prop_assert!((a - poly).abs() <= 1e-5 * poly.abs().max(1.0), "{} vs {}", a, poly);
    }

    /// Shape space: control points of Q -> Q (round trip), A(Q) = polygon area, dA/dt by
    /// finite differences.
    #[test]
    fn shape_space_round_trip(seed in any::<u64>(), h in 1usize..=4) {
        let mut rng = StdRng::seed_from_u64(seed);
        let m = h + 3 + rng.random_range(0..6);
        let (x, y) = template(&mut rng, m);
        let space = ShapeSpace::new(&x, &y, h).unwrap();
        let q: Vec<f64> = (0..6).map(|i| if i < 2 { rng.random_range(-10.0..10.0) }
            else if i < 4 { rng.random_range(0.5..2.0) } else { rng.random_range(-0.3..0.3) }).collect();
        let (cx, cy) = space.control_points(&a6(&q));
        let back = space.shape_of(&cx, &cy).unwrap();
        for i in 0..6 {
            prop_assert!((back[i] - q[i]).abs() < 1e-9 * (1.0 + q[i].abs()), "{:?} vs {:?}", back, q);
        }
        let q0 = [0.0, 0.0, 1.0, 1.0, 0.0, 0.0];
        let (tx, ty) = space.control_points(&q0);
        for i in 0..m {
            prop_assert!((tx[i] - x[i]).abs() < 1e-12 * 100.0 && (ty[i] - y[i]).abs() < 1e-12 * 100.0);
        }
        let area = space.area(&a6(&q));
        let poly = polygon_area(space.spline(), &cx, &cy, 2000);
        prop_assert!((area - poly).abs() <= 1e-5 * poly.abs().max(1.0));
        let qd: Vec<f64> = (0..6).map(|_| rng.random_range(-0.1..0.1)).collect();
        let e = 1e-5;
        let plus: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + e * b).collect();
        let minus: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - e * b).collect();
        let fd = (space.area(&a6(&plus)) - space.area(&a6(&minus))) / (2.0 * e);
        let rate = space.area_rate(&a6(&q), &a6(&qd));
        prop_assert!((fd - rate).abs() <= 1e-6 * (1.0 + area.abs()));
    }

    /// Theorem 6.1: the bounds contain tau at every sampled point of the box and equal the
    /// vertex extremes (full enumeration of all 2^12 vertices, translations included).
    #[test]
    fn tau_bounds_contain_samples_and_equal_vertex_extremes(seed in any::<u64>(), wide in any::<bool>()) {
        let mut rng = StdRng::seed_from_u64(seed);
        let (x, y) = template(&mut rng, 8);
        let space = ShapeSpace::new(&x, &y, 3).unwrap();
        let k = space.area_form().clone();
        let s = rng.random_range(0.8..3.0);
        let rate = rng.random_range(0.02..0.3);
        let c = DVector::from_vec(vec![rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0),
            s, s, 0.0, 0.0, rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0),
            rate, rate, 0.0, 0.0]);
        let scale = if wide { 0.1 } else { 0.01 };
        let hw = DVector::from_fn(12, |i, _| rng.random_range(0.0..1.0) * scale * if i >= 6 { rate * 3.0 } else { 1.0 });
        let b = SBox::from_center(c.clone(), hw.clone()).unwrap();
        let tb = tau_bounds(&b, &k).unwrap();
        let tau = |xi: &[f64]| 2.0 * space.area(&a6(&xi[..6])) / space.area_rate(&a6(&xi[..6]), &a6(&xi[6..]));
        let verts = b.vertices().unwrap();
        let rates: Vec<f64> = verts.iter().map(|v| space.area_rate(&a6(&v.as_slice()[..6]), &a6(&v.as_slice()[6..]))).collect();
        let vanish = rates.iter().any(|r| *r <= 0.0);
        prop_assert_eq!(tb.rate_can_vanish, vanish);
        if !vanish {
            let taus: Vec<f64> = verts.iter().map(|v| tau(v.as_slice())).collect();
            let lo = taus.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = taus.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            prop_assert!(tb.min <= lo && tb.max >= hi);
            prop_assert!((tb.min - lo).abs() <= 1e-9 * lo.abs() && (tb.max - hi).abs() <= 1e-9 * hi.abs(),
                "bounds {:?} vs vertices [{}, {}]", tb, lo, hi);
        } else {
            prop_assert_eq!(tb.max, f64::INFINITY);
        }
        for _ in 0..300 {
            let xi: Vec<f64> = (0..12).map(|i| c[i] + hw[i] * rng.random_range(-1.0..=1.0)).collect();
            let r = space.area_rate(&a6(&xi[..6]), &a6(&xi[6..]));
            if r > 0.0 {
                let t = tau(&xi);
                prop_assert!(tb.min <= t && t <= tb.max, "tau {} outside {:?}", t, tb);
            }
        }
        let t0 = tau(c.as_slice());
        prop_assert!((tb.nominal - t0).abs() <= 1e-12 * t0.abs());
    }
}

#[test]
fn tau_infinite_cases() {
    let mut rng = StdRng::seed_from_u64(3);
    let (x, y) = template(&mut rng, 6);
    let space = ShapeSpace::new(&x, &y, 3).unwrap();
    let k = space.area_form().clone();
    // Rate straddles zero: tau_max = inf, tau_min = 1 / max rate ratio.
    let c = DVector::from_vec(vec![
        0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ]);
    let mut hw = DVector::from_element(12, 0.0);
    hw[8] = 0.1;
    let b = SBox::from_center(c.clone(), hw).unwrap();
    let tb = tau_bounds(&b, &k).unwrap();
    assert!(tb.rate_can_vanish && tb.max == f64::INFINITY);
    // max of A_dot / 2A at Q3_dot = 0.1: A_dot = 0.1 * (dA/dQ3) = 0.1 A (A linear in Q3) -> tau >= 20.
    assert!((tb.min - 20.0).abs() < 1e-9, "{tb:?}");
    // A point box: exact tau, zero width interval.
    let mut c2 = c.clone();
    c2[8] = 0.1;
    c2[9] = 0.1;
    let p = SBox::point(c2).unwrap();
    let tb = tau_bounds(&p, &k).unwrap();
    assert!(
        (tb.min - 10.0).abs() < 1e-9 && (tb.max - 10.0).abs() < 1e-9,
        "{tb:?}"
    );
    // A box so wide that A can vanish too: no bound.
    let wide = SBox::from_center(c, DVector::from_element(12, 5.0)).unwrap();
    let tb = tau_bounds(&wide, &k).unwrap();
    assert_eq!((tb.min, tb.max), (f64::NEG_INFINITY, f64::INFINITY));
}

#[test]
fn tau_hostile_inputs() {
    let k = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let bad_diag = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 0.0]);
    assert!(TauEvaluator::new(&bad_diag).is_err());
    assert!(TauEvaluator::new(&DMatrix::zeros(2, 3)).is_err());
    assert!(TauEvaluator::new(&DMatrix::from_element(2, 2, f64::NAN)).is_err());
    let mut ev = TauEvaluator::new(&k).unwrap();
    assert!(ev.bounds(&[0.0; 3], &[0.0; 4]).is_err());
    assert!(ev.bounds(&[f64::NAN; 4], &[0.0; 4]).is_err());
    assert!(ev.bounds(&[0.0; 4], &[-1.0; 4]).is_err());
    assert!(ev.bounds(&[1.0; 4], &[0.0; 4]).is_ok());
    let sp = ClosedBSpline::new(3, 4).unwrap();
    assert!(sp.point(&[0.0; 3], &[0.0; 4], 0.5).is_err());
    assert!(sp.point(&[0.0; 4], &[0.0; 4], f64::NAN).is_err());
    assert!(
        sp.tangent(&[0.0; 4], &[0.0; 4], 1e300).is_ok(),
        "huge parameters wrap"
    );
    let b3 = SBox::point(DVector::from_element(3, 1.0)).unwrap();
    assert!(tau_bounds(&b3, &k).is_err());
    let big = SBox::from_center(
        DVector::from_element(4, 1e200),
        DVector::from_element(4, 1e200),
    )
    .unwrap();
    let tb = tau_bounds(&big, &k).unwrap();
    assert!(!tb.min.is_nan() && !tb.max.is_nan());
    // K = 0: no area at all.
    let tb = tau_bounds(&b3.clone(), &DMatrix::zeros(3, 3));
    assert!(tb.is_err()); // dimension 3 is odd
    let z = SBox::point(DVector::from_element(4, 1.0)).unwrap();
    let tb = tau_bounds(&z, &DMatrix::zeros(2, 2)).unwrap();
    assert_eq!((tb.min, tb.max), (f64::NEG_INFINITY, f64::INFINITY));
}

#[test]
fn shape_space_hostile_inputs() {
    assert!(ShapeSpace::new(&[0.0, 1.0, 2.0], &[0.0, 1.0], 3).is_err());
    assert!(
        ShapeSpace::new(&[0.0, 1.0, 2.0, 3.0], &[0.0, 1.0, 2.0, 3.0], 3).is_err(),
        "collinear"
    );
    assert!(
        ShapeSpace::new(&[0.0, 1.0, 1.0], &[0.0, 0.0, 1.0], 3).is_err(),
        "too few points"
    );
    assert!(ShapeSpace::new(&[0.0, 1.0, 1.0, f64::NAN], &[0.0, 0.0, 1.0, 1.0], 3).is_err());
    assert!(ShapeSpace::new(&[0.0, 1.0, 1.0, 0.0], &[0.0, 0.0, 1.0, 1.0], 0).is_err());
    assert!(ShapeSpace::new(&[0.0, 1.0, 1.0, 0.0], &[0.0, 0.0, 1.0, 1.0], 9).is_err());
    assert!(ClosedBSpline::new(3, 3).is_err());
    let sp = ShapeSpace::new(&[0.0, 1.0, 1.0, 0.0], &[0.0, 0.0, 1.0, 1.0], 3).unwrap();
    assert!(sp.shape_of(&[0.0; 3], &[0.0; 4]).is_err());
    assert!(sp.shape_of(&[f64::INFINITY; 4], &[0.0; 4]).is_err());
    assert!(sp.template_area() > 0.0);
}
