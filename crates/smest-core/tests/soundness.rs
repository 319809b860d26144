//! Soundness (SPEC 9): every point of the exact set is inside the set each kernel returns.
//!
//! The exact sets are described exactly (`ExactZono`, exact LP over cube ∩ slab) and their
//! vertices are rounded once, so the only tolerance is the few ulps built into `contains`.
//! For a nondegenerate result the check is complete: the exact set's extreme point in the
//! direction of every face of the result is tested.

mod common;

use common::check::{
    box_directions, check_directions, par_strip_nonempty, par_strip_points, zono_in_box,
    zono_in_par,
};
use common::exact::{affine, ExactZono};
use common::gen::Gen;
use common::{oracle, soundness_config};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use smest_core::{sum_parallelograms, Error, IntervalBox, Parallelotope, Strip, Zonotope};

/// A strip for Theorem 2.6: usually through P, sometimes nearly tangent or disjoint.
fn strip_for(g: &mut Gen, c: &DVector<f64>, t: &DMatrix<f64>) -> Strip {
    let s = g.strip_near(c, t, 1.5);
    if g.bool(0.2) {
        // Nearly tangent: the center line at the support value ± (1 ± 1e-12) half-widths.
        let (gv, lo, hi) = common::exact::strip_slab(c, t, &s);
        let sg: f64 = gv.iter().map(|x| x.abs()).sum();
        let _ = (lo, hi);
        let e = s.half_width();
        let dc = common::exact::dot(s.normal(), c);
        let side = if g.bool(0.5) { 1.0 } else { -1.0 };
        let v = dc + side * (sg + e * (1.0 + 1e-12 * g.unit()) + 1e-13 * g.unit() * sg);
        return Strip::new(s.normal().clone(), v, e).unwrap();
    }
    s
}

/// The time-update matrices (A, B, u, W) of (2.20) / Prop 2.1.
type TimeUpdate<'a> = (
    &'a DMatrix<f64>,
    &'a DMatrix<f64>,
    &'a DVector<f64>,
    &'a DMatrix<f64>,
);

/// The exact set A P + B u + W B_inf of a time update of P(T, c).
fn time_update_zono(c: &DVector<f64>, t: &DMatrix<f64>, (a, bm, u, w): TimeUpdate) -> ExactZono {
    ExactZono::new(c.len())
        .with_fixed(Some(a), c)
        .with_fixed(Some(bm), u)
        .with_block(Some(a), t)
        .with_block(None, w)
}

/// Prop 2.1: the exact image of the box `b0` is inside its box time update; returns the
/// exact set and the result.
fn box_time_update_sound(
    what: &str,
    b0: &IntervalBox,
    tu: TimeUpdate,
) -> Result<(ExactZono, IntervalBox), TestCaseError> {
    let r = b0.time_update(tu.0, tu.1, tu.2, tu.3).unwrap();
    let z = time_update_zono(b0.center(), &DMatrix::from_diagonal(b0.half_widths()), tu);
    zono_in_box(what, &z, &r)?;
    Ok((z, r))
}

/// (2.20): the exact image of `p0` is inside its parallelotope time update.
fn par_time_update_sound(
    what: &str,
    p0: &Parallelotope,
    tu: TimeUpdate,
    g: &mut Gen,
) -> Result<(), TestCaseError> {
    let r = p0.time_update(tu.0, tu.1, tu.2, tu.3).unwrap();
    let z = time_update_zono(p0.center(), p0.generators(), tu);
    let (a, w) = (tu.0, tu.3);
    zono_in_par(
        &format!("{what}, P = {p0:?}, A = {a:?}, W = {w:?}"),
        &z,
        &r,
        g,
    )
}

/// Theorem 2.6 on `p` and a [`strip_for`] strip: P ∩ S is inside the result; Empty only
/// when the intersection is empty.
fn thm26_sound(p: &Parallelotope, g: &mut Gen) -> Result<(), TestCaseError> {
    let s = strip_for(g, p.center(), p.generators());
    match p.intersect_strip(&s) {
        Ok(r) => {
            let dirs = check_directions(&r, g);
            for x in par_strip_points(p.center(), p.generators(), &s, &dirs, g) {
                prop_assert!(
                    r.contains(&x),
                    "point {x:?} of P ∩ S outside {r:?}\nP = {p:?}\nS = {s:?}"
                );
            }
        }
        Err(Error::Empty { .. }) => {
            let w = par_strip_nonempty(p.center(), p.generators(), &s);
            prop_assert!(
                w.is_none(),
                "Empty, but {w:?} is in P ∩ S\nP = {p:?}\nS = {s:?}"
            );
        }
        Err(e) => prop_assert!(false, "unexpected error {e:?}"),
    }
    Ok(())
}

/// The case of `par_time_update_small` (replayable).
fn par_time_update_small_case(
    seed: u64,
    n: usize,
    p: usize,
    q: usize,
) -> Result<(), TestCaseError> {
    let mut g = Gen::new(seed);
    let p0 = g.parallelotope(n);
    let a = g.generators(n);
    let bm = g.mat(n, p);
    let u = g.vec(p) * g.scale();
    let w = g.mat(n, q) * g.scale();
    par_time_update_sound("time update (2.20)", &p0, (&a, &bm, &u, &w), &mut g)
}

/// The case of `par_time_update_large` (replayable).
fn par_time_update_large_case(seed: u64, n: usize, q: usize) -> Result<(), TestCaseError> {
    let mut g = Gen::new(seed);
    let p0 = g.parallelotope(n);
    let a = g.generators(n);
    let bm = g.mat(n, 2);
    let u = g.vec(2);
    let w = g.mat(n, q) * g.scale();
    par_time_update_sound(
        "time update (2.20, large n)",
        &p0,
        (&a, &bm, &u, &w),
        &mut g,
    )
}

/// Theorem 2.6 on `Gen::new(seed).parallelotope(n)` (the properties' case, replayable).
fn thm26_case(seed: u64, n: usize) -> Result<(), TestCaseError> {
    let mut g = Gen::new(seed);
    let p = g.parallelotope(n);
    thm26_sound(&p, &mut g)
}

/// Theorem 2.5 at large n: P + seg(t) is inside the result.
fn thm25_large_case(seed: u64, n: usize) -> Result<(), TestCaseError> {
    let mut g = Gen::new(seed);
    let p = g.parallelotope(n);
    let t = if g.bool(0.3) {
        p.generators() * g.vec(n)
    } else {
        g.vec(n) * g.scale()
    };
    let r = p.absorb(&t).unwrap();
    zono_in_par(
        "Theorem 2.5 (large n)",
        &oracle::par_plus_segment(&p, &t),
        &r,
        &mut g,
    )
}

/// Zonotope::contains (an LP) accepts an exact vertex of Z.
fn zonotope_vertex_case(seed: u64, n: usize, m: usize) -> Result<(), TestCaseError> {
    let mut g = Gen::new(seed);
    let c = g.vec(n) * g.scale();
    let gm = g.mat(n, m) * g.scale();
    let zt = Zonotope::new(c.clone(), gm.clone()).unwrap();
    let z = ExactZono::new(n).with_fixed(None, &c).with_block(None, &gm);
    let gmat = z.gen_matrix();
    let v = z.extreme(&gmat, &g.generic_vec(n));
    prop_assert!(
        zt.contains(&v),
        "Zonotope::contains rejects its own vertex {v:?}"
    );
    Ok(())
}

proptest! {
    #![proptest_config(soundness_config(1))]

    /// Prop 2.1: A B(c, b) + B u + W B_inf is inside the box time update.
    #[test]
    fn prop21_box_time_update(seed in any::<u64>(), n in 1usize..=4, p in 0usize..=2, q in 0usize..=4) {
        let mut g = Gen::new(seed);
        let b0 = g.boxset(n);
        let a = g.mat(n, n) * g.scale();
        let bm = g.mat(n, p);
        let u = g.vec(p) * g.scale();
        let w = g.mat(n, q) * g.scale();
        let (z, r) = box_time_update_sound("Prop 2.1", &b0, (&a, &bm, &u, &w))?;
        for v in z.all_vertices() {
            prop_assert!(r.contains(&v), "vertex {v:?} outside {r:?}");
        }
    }

    /// Theorem 3.1 (sum_parallelograms, n = 2): P1 + P2 is inside the result.
    #[test]
    fn thm31_sum(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        let (p1, p2) = (g.parallelotope(2), g.parallelotope(2));
        let r = sum_parallelograms(&p1, &p2).unwrap();
        let z = ExactZono::new(2)
            .with_fixed(None, p1.center()).with_fixed(None, p2.center())
            .with_block(None, p1.generators()).with_block(None, p2.generators());
        zono_in_par("Theorem 3.1", &z, &r, &mut g)?;
    }

    /// Lemma 6.1: every vertex of P is in its bounding box.
    #[test]
    fn lemma61_bounding_box(seed in any::<u64>(), n in 1usize..=6) {
        let mut g = Gen::new(seed);
        let p = g.parallelotope(n);
        let z = ExactZono::new(n).with_fixed(None, p.center()).with_block(None, p.generators());
        zono_in_box("Lemma 6.1", &z, &p.bounding_box())?;
    }

    /// Theorem 2.6, box variant.
    #[test]
    fn thm26_box_intersect_strip(seed in any::<u64>(), n in 1usize..=5) {
        let mut g = Gen::new(seed);
        let b = g.boxset(n);
        let t = DMatrix::from_diagonal(b.half_widths());
        let s = strip_for(&mut g, b.center(), &t);
        match b.intersect_strip(&s) {
            Ok(r) => {
                let dirs = box_directions(n, &mut g);
                for x in par_strip_points(b.center(), &t, &s, &dirs, &mut g) {
                    prop_assert!(r.contains(&x), "point {x:?} of B ∩ S outside {r:?}\nB = {b:?}\nS = {s:?}");
                }
            }
            Err(Error::Empty { .. }) => {
                let w = par_strip_nonempty(b.center(), &t, &s);
                prop_assert!(w.is_none(), "Empty, but {w:?} is in B ∩ S\nB = {b:?}\nS = {s:?}");
            }
            Err(e) => prop_assert!(false, "unexpected error {e:?}"),
        }
    }

    /// Proposition 3.1: the tightened parallelotope contains every point (which are doubles,
    /// so here the exact set is exactly representable).
    #[test]
    fn prop31_tighten(seed in any::<u64>(), n in 1usize..=5, k in 1usize..=12) {
        let mut g = Gen::new(seed);
        let p = g.parallelotope(n);
        let pts: Vec<DVector<f64>> = (0..k)
            .map(|_| {
                let a = g.cube_point(n) * g.range(0.0, 2.0);
                affine(p.center(), p.generators(), &a) + g.vec(n) * 0.1
            })
            .collect();
        match p.tighten(&pts) {
            Ok(r) => {
                for x in &pts {
                    prop_assert!(r.contains(x), "point {x:?} outside tighten result {r:?}");
                }
            }
            Err(Error::Singular { .. }) => prop_assert!(p.is_degenerate()),
            Err(e) => prop_assert!(false, "unexpected error {e:?}"),
        }
    }

    /// Box ∩ box and box + box.
    #[test]
    fn box_intersect_and_sum(seed in any::<u64>(), n in 1usize..=5) {
        let mut g = Gen::new(seed);
        let b1 = g.boxset(n);
        let b2 = g.boxset(n);
        let z = ExactZono::new(n)
            .with_fixed(None, b1.center()).with_fixed(None, b2.center())
            .with_block(None, &DMatrix::from_diagonal(b1.half_widths()))
            .with_block(None, &DMatrix::from_diagonal(b2.half_widths()));
        zono_in_box("IntervalBox::minkowski_sum", &z, &b1.minkowski_sum(&b2).unwrap())?;
        // Points of the intersection: coordinates picked among the four bounds and b1's center.
        let cand: Vec<DVector<f64>> = (0..16)
            .map(|_| DVector::from_fn(n, |i, _| match g.index(5) {
                0 => b1.lower()[i], 1 => b1.upper()[i], 2 => b2.lower()[i], 3 => b2.upper()[i], _ => b1.center()[i],
            }))
            .collect();
        let inside = |b: &smest_core::IntervalBox, x: &DVector<f64>| {
            (0..n).all(|i| {
                let mut acc = common::exact::Acc::default();
                acc.add(x[i]);
                acc.add(-b.center()[i]);
                acc.value().abs() <= b.half_widths()[i]
            })
        };
        match b1.intersect(&b2) {
            Ok(r) => {
                for x in cand.iter().filter(|x| inside(&b1, x) && inside(&b2, x)) {
                    prop_assert!(r.contains(x), "point {x:?} of B1 ∩ B2 outside {r:?}");
                }
            }
            Err(Error::Empty { .. }) => {
                for x in &cand {
                    prop_assert!(!(inside(&b1, x) && inside(&b2, x)), "Empty but {x:?} is in both");
                }
            }
            Err(e) => prop_assert!(false, "unexpected error {e:?}"),
        }
    }
}

// Properties whose degenerate cases need the LP membership test (slow in debug builds).
proptest! {
    #![proptest_config(soundness_config(2))]

    /// Theorem 2.5 (absorb): P + seg(t) is inside the result, including degenerate P and
    /// segments in or out of the span of a degenerate T.
    #[test]
    fn thm25_absorb(seed in any::<u64>(), n in 1usize..=5) {
        let mut g = Gen::new(seed);
        let p = g.parallelotope(n);
        let t = match g.index(4) {
            0 => p.generators() * g.vec(n), // in the span (also for degenerate T)
            1 => p.generators().column(g.index(n)) * g.real(), // collinear with a generator
            _ => g.vec(n) * g.scale(),
        };
        let r = p.absorb(&t).unwrap();
        zono_in_par(&format!("Theorem 2.5, P = {p:?}, t = {t:?}"), &oracle::par_plus_segment(&p, &t), &r, &mut g)?;
    }

    /// Minkowski sum of parallelotopes (Theorem 3.1 in 2-D, Theorem 2.5 otherwise).
    #[test]
    fn par_minkowski_sum(seed in any::<u64>(), n in 1usize..=4) {
        let mut g = Gen::new(seed);
        let (p1, p2) = (g.parallelotope(n), g.parallelotope(n));
        let r = p1.minkowski_sum(&p2).unwrap();
        let z = ExactZono::new(n)
            .with_fixed(None, p1.center()).with_fixed(None, p2.center())
            .with_block(None, p1.generators()).with_block(None, p2.generators());
        zono_in_par("minkowski_sum", &z, &r, &mut g)?;
    }

    /// Time update (2.20) for parallelotopes at n = 2, 3, 4 (all vertices when few).
    #[test]
    fn par_time_update_small(seed in any::<u64>(), n in 2usize..=4, p in 0usize..=2, q in 0usize..=4) {
        par_time_update_small_case(seed, n, p, q)?;
    }

    /// The linear image A P + drift.
    #[test]
    fn par_linear_map(seed in any::<u64>(), n in 1usize..=4) {
        let mut g = Gen::new(seed);
        let p0 = g.parallelotope(n);
        let a = g.generators(n);
        let drift = g.vec(n) * g.scale();
        let r = p0.linear_map(&a, &drift).unwrap();
        let z = ExactZono::new(n)
            .with_fixed(Some(&a), p0.center()).with_fixed(None, &drift)
            .with_block(Some(&a), p0.generators());
        zono_in_par("linear_map", &z, &r, &mut g)?;
    }

    /// Parpolygon -> parallelotope (Theorem 2.5 applied sequentially).
    #[test]
    fn zonotope_to_parallelotope(seed in any::<u64>(), n in 1usize..=4, m in 0usize..=7) {
        let mut g = Gen::new(seed);
        let c = g.vec(n) * g.scale();
        let gm = g.mat(n, m) * g.scale();
        let zt = Zonotope::new(c.clone(), gm.clone()).unwrap();
        let r = zt.to_parallelotope().unwrap();
        let z = ExactZono::new(n).with_fixed(None, &c).with_block(None, &gm);
        zono_in_par("Zonotope::to_parallelotope", &z, &r, &mut g)?;
        let bb = zt.bounding_box();
        zono_in_box("Zonotope::bounding_box", &z, &bb)?;

    }

    /// Theorem 2.6: P ∩ S is inside the result; Empty only when the intersection is empty.
    #[test]
    fn thm26_intersect_strip(seed in any::<u64>(), n in 1usize..=5) {
        thm26_case(seed, n)?;
    }
}

proptest! {
    #![proptest_config(soundness_config(40))]

    /// Prop 2.1 up to n = 24 (complete check through the axis extremes).
    #[test]
    fn prop21_box_time_update_large(seed in any::<u64>(), n in 5usize..=24, q in 0usize..=24) {
        let mut g = Gen::new(seed);
        let b0 = g.boxset(n);
        let a = g.mat(n, n);
        let bm = g.mat(n, 2);
        let u = g.vec(2);
        let w = g.mat(n, q) * g.scale();
        box_time_update_sound("Prop 2.1 (large n)", &b0, (&a, &bm, &u, &w))?;
    }

    /// Time update (2.20) up to n = 24 (extreme vertices in the result's face directions).
    #[test]
    fn par_time_update_large(seed in any::<u64>(), n in 5usize..=24, q in 0usize..=24) {
        par_time_update_large_case(seed, n, q)?;
    }

    /// Theorem 2.6 up to n = 24.
    #[test]
    fn thm26_intersect_strip_large(seed in any::<u64>(), n in 5usize..=24) {
        thm26_case(seed, n)?;
    }

    /// Theorem 2.5 up to n = 24.
    #[test]
    fn thm25_absorb_large(seed in any::<u64>(), n in 6usize..=24) {
        thm25_large_case(seed, n)?;
    }

    /// Parallelotope ∩ parallelotope: points of P ∩ Q (LP maximisers in the result's face
    /// directions, pulled 1e-6 towards a common interior point, plus samples) are inside.
    #[test]
    fn par_intersect(seed in any::<u64>(), n in 1usize..=5) {
        let mut g = Gen::new(seed);
        let p = g.good_parallelotope(n);
        let az = g.generic_vec(n) * 0.5;
        let z = affine(p.center(), p.generators(), &az);
        let t2 = g.conditioned(n, 1e3) * g.scale();
        let c2 = &z + &t2 * (g.generic_vec(n) * 0.5);
        let q = Parallelotope::new(c2.clone(), t2.clone()).unwrap();
        let r = p.intersect(&q).unwrap();
        let q_inv = t2.clone().try_inverse().unwrap();
        let q_s = &q_inv * &c2;
        let in_q = |x: &DVector<f64>| {
            let b = t2.clone().lu().solve(&(x - &c2)).unwrap();
            b.amax() <= 1.0 - 1e-9
        };
        let mut pts = vec![z.clone()];
        for d in check_directions(&r, &mut g) {
            if let Some(a) = oracle::lp_argmax_par_par(&p, &q_inv, &q_s, &d) {
                let a = &az + (a - &az) * (1.0 - 1e-6);
                if a.amax() <= 1.0 {
                    pts.push(affine(p.center(), p.generators(), &a));
                }
            }
        }
        for _ in 0..16 {
            pts.push(affine(p.center(), p.generators(), &g.cube_point(n)));
        }
        for x in pts.iter().filter(|x| in_q(x)) {
            prop_assert!(r.contains(x), "point {x:?} of P ∩ Q outside {r:?}");
        }
    }
}

proptest! {
    #![proptest_config(soundness_config(4))]

    /// Zonotope::contains (an LP) accepts the exact vertices of Z.
    #[test]
    fn zonotope_contains_vertices(seed in any::<u64>(), n in 1usize..=4, m in 0usize..=7) {
        zonotope_vertex_case(seed, n, m)?;
    }

    /// The allocation-free planar types (U2) give the same sets as Dyn, and are sound.
    #[test]
    fn planar_fast_path(seed in any::<u64>()) {
        use nalgebra::{Matrix2, Vector2, U2};
        let mut g = Gen::new(seed);
        let p = g.parallelotope(2);
        let q = g.parallelotope(2);
        let a = g.generators(2);
        let w = g.mat(2, 2) * g.scale();
        let s = strip_for(&mut g, p.center(), p.generators());
        let v2 = |v: &DVector<f64>| Vector2::new(v[0], v[1]);
        let m2 = |m: &DMatrix<f64>| Matrix2::new(m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
        let p2 = smest_core::Parallelogram::new(v2(p.center()), m2(p.generators())).unwrap();
        let q2 = smest_core::Parallelogram::new(v2(q.center()), m2(q.generators())).unwrap();
        let s2 = Strip::<U2>::new(v2(s.normal()), s.value(), s.half_width()).unwrap();
        let back = |r: &smest_core::Parallelogram| {
            Parallelotope::new(
                DVector::from_column_slice(r.center().as_slice()),
                DMatrix::from_column_slice(2, 2, r.generators().as_slice()),
            ).unwrap()
        };
        let close = |x: &Parallelotope, y: &Parallelotope| {
            let sc = 1.0 + x.center().amax() + x.generators().amax();
            oracle::close_vec(x.center(), y.center(), 1e-12, sc)
                && x.generators().iter().zip(y.generators().iter()).all(|(u, v)| (u - v).abs() <= 1e-12 * sc)
        };
        // Theorem 3.1 on U2.
        let r2 = back(&sum_parallelograms(&p2, &q2).unwrap());
        prop_assert!(close(&r2, &sum_parallelograms(&p, &q).unwrap()));
        // Time update on U2 (Theorem 3.1 path).
        let u0 = nalgebra::DVector::<f64>::zeros(0);
        let bm0 = nalgebra::OMatrix::<f64, U2, nalgebra::Dyn>::zeros(0);
        let w2 = nalgebra::OMatrix::<f64, U2, nalgebra::Dyn>::from_column_slice(w.as_slice());
        let r2 = back(&p2.time_update(&m2(&a), &bm0, &u0, &w2).unwrap());
        let z = ExactZono::new(2)
            .with_fixed(Some(&a), p.center())
            .with_block(Some(&a), p.generators())
            .with_block(None, &w);
        zono_in_par("time update (U2)", &z, &r2, &mut g)?;
        // Theorem 2.6 on U2.
        match (p2.intersect_strip(&s2), p.intersect_strip(&s)) {
            (Ok(r2), Ok(r)) => {
                let r2 = back(&r2);
                prop_assert!(close(&r2, &r));
                let dirs = check_directions(&r2, &mut g);
                for x in par_strip_points(p.center(), p.generators(), &s, &dirs, &mut g) {
                    prop_assert!(r2.contains(&x));
                }
            }
            (Err(e2), Err(e)) => prop_assert_eq!(e2, e),
            (x, y) => prop_assert!(false, "U2 and Dyn disagree: {x:?} vs {y:?}"),
        }
        // Box2 variant.
        let b = g.boxset(2);
        let b2 = smest_core::Box2::from_center(v2(b.center()), v2(b.half_widths())).unwrap();
        let t = DMatrix::from_diagonal(b.half_widths());
        let s = strip_for(&mut g, b.center(), &t);
        let s2 = Strip::<U2>::new(v2(s.normal()), s.value(), s.half_width()).unwrap();
        if let Ok(r2) = b2.intersect_strip(&s2) {
            let r = smest_core::IntervalBox::from_center(
                DVector::from_column_slice(r2.center().as_slice()),
                DVector::from_column_slice(r2.half_widths().as_slice()),
            ).unwrap();
            for x in par_strip_points(b.center(), &t, &s, &box_directions(2, &mut g), &mut g) {
                prop_assert!(r.contains(&x));
            }
        }
    }
}

/// Cases found by the deep run (`SMEST_CASES=1000000`), replayed exactly.
mod deep_regressions {
    use super::*;

    /// Theorem 3.1 on four nearly collinear generators (a review's exact-arithmetic repro):
    /// the naive determinants cancelled and the sum lost 43% of its extent.
    #[test]
    fn thm31_nearly_collinear_generators() {
        let t = [
            [0.1378168285431361, -0.10185717762446922],
            [-0.6155837979168344, 0.4549635114229538],
            [0.20152687953207643, -0.14894377835852513],
            [0.6306009101623232, -0.4660623060009802],
        ];
        let par = |a: [f64; 2], b: [f64; 2]| {
            Parallelotope::new(
                DVector::zeros(2),
                DMatrix::from_column_slice(2, 2, &[a[0], a[1], b[0], b[1]]),
            )
            .unwrap()
        };
        let r = smest_core::sum_parallelograms(&par(t[0], t[1]), &par(t[2], t[3])).unwrap();
        for s in 0..16 {
            let v = DVector::from_fn(2, |i, _| {
                (0..4)
                    .map(|k| if s >> k & 1 == 1 { t[k][i] } else { -t[k][i] })
                    .sum::<f64>()
            });
            assert!(r.contains(&v), "vertex {v:?} of the sum outside {r:?}");
        }
    }

    /// A = 0 (the image is the drift B u plus the noise segment, a flat set): the rounding bound
    /// of B u had been scaled by gamma twice and, the result being degenerate, then dropped;
    /// both hid behind the degenerate membership test's 1e-9 tolerance until the flat
    /// directions absorbed their bound and the precise test applied.
    #[test]
    fn par_time_update_small_seed_15963024205838664495() {
        par_time_update_small_case(15963024205838664495, 2, 2, 1).unwrap();
    }

    /// The same at n = 8, q = 0 (no noise: the image A P of a set with a power-of-two center).
    #[test]
    fn par_time_update_large_seed_14337907566988236180() {
        par_time_update_large_case(14337907566988236180, 8, 0).unwrap();
    }

    /// Result numerically singular (exactly nonsingular): the LP of `in_zonotope` stopped `AlmostSolved`
    /// without a certified gap and `contains` answered "outside" without trying its
    /// certificate (the point is 1.9e-12 from the set in exact arithmetic; now accepted by the polished certificate).
    #[test]
    fn thm25_absorb_large_seed_8044522087064011196() {
        thm25_large_case(8044522087064011196, 21).unwrap();
    }

    /// P with cond(T) ~ 1e17: its computed inverse had a floating-point residual of exactly 0
    /// but wrong leading digits, so the strip form mis-sized the rounding margin (fixed by the
    /// certified residual bound in `linalg::invert`).
    #[test]
    fn thm26_intersect_strip_seed_5011082297079032061() {
        thm26_case(5011082297079032061, 2).unwrap();
    }

    /// Degenerate P (no strip form): the LP of `in_zonotope` stopped `AlmostSolved`
    /// without a certified gap and `contains` answered "outside" without trying its
    /// certificate (a false negative of the membership test; now accepted by the polished certificate).
    #[test]
    fn thm26_intersect_strip_large_seed_9411088101697344457() {
        thm26_case(9411088101697344457, 13).unwrap();
    }

    /// An exact vertex of Z (n = 4, m = 6): the LP of `in_zonotope` stopped `AlmostSolved`
    /// without a certified gap and `contains` answered "outside" without trying its
    /// certificate (a false negative of the membership test; now accepted by the polished certificate).
    #[test]
    fn zonotope_contains_vertices_seed_11909052546428046710() {
        zonotope_vertex_case(11909052546428046710, 4, 6).unwrap();
    }
}
