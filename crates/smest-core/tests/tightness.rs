//! Tightness and optimality against brute force (SPEC 9): Prop 2.1, Theorem 3.1, the box
//! variant of Theorem 2.6 and Lemma 6.1 are exact; Theorems 2.5 and 2.6 are optimal among
//! their n+1 candidates; Prop 3.1 is tight on the points. Also: `contains` rejects points
//! just outside (the soundness oracle is not vacuous).
//!
//! Data are in general position (no special values, well-conditioned generators); the
//! comparisons allow 1e-9 relative (the kernels' outward rounding is about 1e-15).

mod common;

use common::exact::{affine, cube_slab_argmax, strip_slab, ExactZono};
use common::gen::Gen;
use common::oracle::{self, close_rel};
use common::{cases_for, config};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use smest_core::{sum_parallelograms, IntervalBox as SBox, Parallelotope, Strip};

const REL: f64 = 1e-9;

/// A strip that cuts the set P(T, c) through its interior, with a positive half-width.
fn cutting_strip(g: &mut Gen, c: &DVector<f64>, t: &DMatrix<f64>) -> Strip {
    let n = c.len();
    let d = g.generic_vec(n);
    let x = affine(c, t, &(g.generic_vec(n) * 0.8));
    let (gv, _, _) = common::exact::slab(c, t, &d, 0.0, 0.0);
    let sg: f64 = gv.iter().map(|v| v.abs()).sum();
    Strip::new(d.clone(), d.dot(&x), g.range(0.05, 0.9) * sg).unwrap()
}

/// A box B(c, b) in general position, T = diag(b), and a strip cutting it.
fn box_and_cutting_strip(g: &mut Gen, n: usize) -> (SBox, DMatrix<f64>, Strip) {
    let b = g.good_box(n);
    let t = DMatrix::from_diagonal(b.half_widths());
    let s = cutting_strip(g, b.center(), &t);
    (b, t, s)
}

/// Exact coordinate bounds of P(T, c) ∩ S along the axes (exact LP over cube ∩ slab).
fn exact_axis_bounds(
    c: &DVector<f64>,
    t: &DMatrix<f64>,
    s: &Strip,
) -> (DVector<f64>, DVector<f64>) {
    let n = c.len();
    let (gv, lo, hi) = strip_slab(c, t, s);
    let mut l = DVector::zeros(n);
    let mut h = DVector::zeros(n);
    for i in 0..n {
        let mut e = DVector::zeros(n);
        e[i] = 1.0;
        let f = t.transpose() * &e;
        h[i] = affine(c, t, &cube_slab_argmax(&f, &gv, lo, hi).unwrap())[i];
        l[i] = affine(c, t, &cube_slab_argmax(&(-f), &gv, lo, hi).unwrap())[i];
    }
    (l, h)
}

fn scale_of(b: &SBox) -> f64 {
    b.center().amax() + b.half_widths().amax()
}

/// The bounds of `r` equal `(lo, hi)` (the `what` reference) up to `rel` of `scale`.
fn box_matches(
    what: &str,
    r: &SBox,
    (lo, hi): &(DVector<f64>, DVector<f64>),
    rel: f64,
    scale: f64,
) -> Result<(), TestCaseError> {
    prop_assert!(
        oracle::close_vec(&r.lower(), lo, rel, scale),
        "lower {:?} vs {what} {lo:?}",
        r.lower()
    );
    prop_assert!(
        oracle::close_vec(&r.upper(), hi, rel, scale),
        "upper {:?} vs {what} {hi:?}",
        r.upper()
    );
    Ok(())
}

proptest! {
    #![proptest_config(config(2))]

    /// Prop 2.1 is exact: the result is the bounding box of the vertices of A B + B u + W B_inf.
    #[test]
    fn prop21_exact(seed in any::<u64>(), n in 1usize..=5, p in 0usize..=2, q in 0usize..=5) {
        let mut g = Gen::new(seed);
        let b0 = g.good_box(n);
        let a = g.generic_mat(n, n);
        let bm = g.generic_mat(n, p);
        let u = g.generic_vec(p);
        let w = g.generic_mat(n, q) * g.scale();
        let r = b0.time_update(&a, &bm, &u, &w).unwrap();
        let z = ExactZono::new(n)
            .with_fixed(Some(&a), b0.center()).with_fixed(Some(&bm), &u)
            .with_block(Some(&a), &DMatrix::from_diagonal(b0.half_widths()))
            .with_block(None, &w);
        box_matches("exact", &r, &oracle::bbox(&z.axis_extremes()), REL, scale_of(&r))?;
    }

    /// Lemma 6.1 is exact: the bounding box of P is the bounding box of its vertices.
    #[test]
    fn lemma61_exact(seed in any::<u64>(), n in 1usize..=6) {
        let mut g = Gen::new(seed);
        let p = g.good_parallelotope(n);
        let r = p.bounding_box();
        let z = ExactZono::new(n).with_fixed(None, p.center()).with_block(None, p.generators());
        box_matches("exact", &r, &oracle::bbox(&z.all_vertices()), REL, scale_of(&r))?;
    }

    /// Theorem 3.1 is optimal: the area equals the minimum over the 6 pairs of generator
    /// directions of the tight parallelogram around the sum, and never exceeds two
    /// Theorem 2.5 absorptions. Same for the planar time update with q = 2.
    #[test]
    fn thm31_optimal(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        let p1 = g.good_parallelotope(2);
        let p2 = g.good_parallelotope(2);
        let r = sum_parallelograms(&p1, &p2).unwrap();
        let best = oracle::thm31_min_area(&p1, &p2);
        prop_assert!(close_rel(r.volume(), best, REL), "area {} vs brute-force minimum {best}", r.volume());
        let t3 = p2.generators().column(0).clone_owned();
        let t4 = p2.generators().column(1).clone_owned();
        let two = p1.absorb(&t3).unwrap().absorb(&t4).unwrap();
        prop_assert!(r.volume() <= two.volume() * (1.0 + REL), "{} > two Theorem 2.5 steps {}", r.volume(), two.volume());
        // The same optimum through the time update (2.20) in the plane.
        let id = DMatrix::<f64>::identity(2, 2);
        let tu = p1.time_update(&id, &DMatrix::zeros(2, 0), &DVector::zeros(0), p2.generators()).unwrap();
        prop_assert!(close_rel(tu.volume(), best, REL));
    }

    /// Theorem 2.6, box variant, is exact: each interval is the projection of B ∩ S.
    #[test]
    fn thm26_box_exact(seed in any::<u64>(), n in 1usize..=6) {
        let mut g = Gen::new(seed);
        let (b, t, s) = box_and_cutting_strip(&mut g, n);
        let r = b.intersect_strip(&s).unwrap();
        box_matches("exact", &r, &exact_axis_bounds(b.center(), &t, &s), REL, scale_of(&b))?;
    }

    /// Theorem 2.5 is optimal among its n+1 candidates (each drops one of the n+1
    /// directions; its tight parallelotope is computed from the vertices of P + seg(t)).
    #[test]
    fn thm25_minimal(seed in any::<u64>(), n in 1usize..=5) {
        let mut g = Gen::new(seed);
        let p = g.good_parallelotope(n);
        // Segments from 1/10 to 10 times the size of P: much longer ones make P + seg(t)
        // needle-shaped, and the (sound) outward rounding of the needle's thin width alone
        // then exceeds 1e-9 of the volume.
        let size = p.generators().amax();
        let t = g.generic_vec(n) * (size * g.range(0.1, 10.0));
        let r = p.absorb(&t).unwrap();
        let best = oracle::thm25_min_volume(&p, &t);
        prop_assert!(close_rel(r.volume(), best, REL), "volume {} vs best candidate {best}", r.volume());
    }

    /// Theorem 2.6 is optimal among its n+1 candidates (the n+1 strips tightened to P ∩ S by
    /// exact LP, one dropped; volume from the determinant of the remaining strip rows).
    #[test]
    fn thm26_minimal(seed in any::<u64>(), n in 1usize..=5) {
        let mut g = Gen::new(seed);
        let p = g.good_parallelotope(n);
        let s = cutting_strip(&mut g, p.center(), p.generators());
        let r = p.intersect_strip(&s).unwrap();
        let best = oracle::thm26_min_volume(&p, &s).unwrap();
        prop_assert!(close_rel(r.volume(), best, REL), "volume {} vs best candidate {best}", r.volume());
    }

    /// Prop 3.1 is tight: P's directions are kept and every face of the result touches a point.
    #[test]
    fn prop31_tight(seed in any::<u64>(), n in 1usize..=5, k in 2usize..=12) {
        let mut g = Gen::new(seed);
        let p = g.good_parallelotope(n);
        let pts: Vec<DVector<f64>> = (0..k)
            .map(|_| affine(p.center(), p.generators(), &(g.generic_vec(n) * 1.5)))
            .collect();
        let r = p.tighten(&pts).unwrap();
        let lu = r.generators().clone().lu();
        let coords: Vec<DVector<f64>> = pts.iter().map(|x| lu.solve(&(x - r.center())).unwrap()).collect();
        let (lo, hi) = oracle::bbox(&coords);
        // The spread of the points along each of P's coordinates: the (sound) rounding margin
        // is relative to it, so only faces with a spread of at least 1/20 of P are compared.
        let plu = p.generators().clone().lu();
        let pc: Vec<DVector<f64>> = pts.iter().map(|x| plu.solve(&(x - p.center())).unwrap()).collect();
        let (plo, phi) = oracle::bbox(&pc);
        for i in 0..n {
            if phi[i] - plo[i] >= 0.05 {
                prop_assert!((hi[i] - 1.0).abs() <= REL && (lo[i] + 1.0).abs() <= REL, "face {i}: [{}, {}]", lo[i], hi[i]);
            }
            // Same direction as P's generator i.
            let (a, b) = (r.generators().column(i), p.generators().column(i));
            let cos = a.dot(&b) / (a.norm() * b.norm());
            prop_assert!(cos > 1.0 - REL, "generator {i} turned (cos = {cos})");
        }
    }

    /// The oracle is not vacuous: points pushed 1e-7 (relative) outside a face are rejected,
    /// points pulled 1e-7 inside are accepted (boxes, parallelotopes, degenerate sets).
    #[test]
    fn contains_is_sharp(seed in any::<u64>(), n in 1usize..=5) {
        let mut g = Gen::new(seed);
        let p = g.good_parallelotope(n);
        let s = g.signs(n);
        let k = g.index(n);
        let mut out = s.clone();
        out[k] *= 1.0 + 1e-7;
        let mut inn = s.clone();
        inn[k] *= 1.0 - 1e-7;
        prop_assert!(!p.contains(&affine(p.center(), p.generators(), &out)));
        prop_assert!(p.contains(&affine(p.center(), p.generators(), &inn)));
        let b = g.good_box(n);
        let t = DMatrix::from_diagonal(b.half_widths());
        prop_assert!(!b.contains(&affine(b.center(), &t, &out)));
        prop_assert!(b.contains(&affine(b.center(), &t, &inn)));
        // A flat set (generator k removed): the degenerate test is an LP with the absolute
        // tolerance 1e-9 (1 + |x - c| + |T| + |c|); 1e-7 of that scale off the plane is outside.
        let mut tf = p.generators().clone();
        tf.column_mut(k).fill(0.0);
        let flat = Parallelotope::new(p.center().clone(), tf.clone()).unwrap();
        prop_assert!(flat.is_degenerate());
        let on = affine(p.center(), &tf, &(g.generic_vec(n) * 0.9));
        prop_assert!(flat.contains(&on));
        let normal = p.strip_form().unwrap().0.row(k).transpose();
        let sc = 1.0 + p.center().amax() + 2.0 * p.generators().amax();
        let off = &on + &normal * (1e-7 * sc / normal.amax());
        prop_assert!(!flat.contains(&off), "{off:?} is {:e} off the plane of {flat:?}", 1e-7 * sc);
    }
}

proptest! {
    #![proptest_config(config(25))]

    /// Theorem 2.6, box variant, against clarabel (DenseLp): min / max of every coordinate
    /// over B ∩ S (LP accuracy, 1e-6 relative).
    #[test]
    fn thm26_box_vs_lp(seed in any::<u64>(), n in 1usize..=4) {
        let mut g = Gen::new(seed);
        let (b, _, s) = box_and_cutting_strip(&mut g, n);
        let r = b.intersect_strip(&s).unwrap();
        box_matches("LP", &r, &oracle::lp_box_strip_bounds(&b, &s).unwrap(), 1e-6, scale_of(&b))?;
    }
}

/// The exact LP of the oracles agrees with clarabel (cross-check of the test machinery).
#[test]
fn exact_lp_agrees_with_clarabel() {
    let mut g = Gen::new(7);
    for _ in 0..cases_for(100) {
        let n = 1 + g.index(4);
        let (b, t, s) = box_and_cutting_strip(&mut g, n);
        let (lo, hi) = exact_axis_bounds(b.center(), &t, &s);
        let (llo, lhi) = oracle::lp_box_strip_bounds(&b, &s).unwrap();
        let sc = scale_of(&b);
        assert!(oracle::close_vec(&lo, &llo, 1e-6, sc) && oracle::close_vec(&hi, &lhi, 1e-6, sc));
    }
}
