//! The certified rounding absorption of parallelotopes (`rounding.rs`, the strip form (2.16)),
//! checked in exact rational arithmetic: every vertex of the exact set is inside the computed
//! parallelotope, decided exactly (the vertices and the coordinates `T'^-1 (x - c')` are
//! rationals; no floating-point tolerance at all).
//!
//! The adversarial cases carry a wrong strip form into a kernel (a checkpoint restored with a
//! stale inverse, an ill-conditioned T whose inverse has lost its digits): trusting the carried
//! form, as the absorption did before its certificate (its margin `1 + 2 (|P| e)_i`), loses
//! exact vertices by about 1e-8 of the set's size (the rounding of a center near 1e9); the
//! certificate detects the stale form, re-inverts, and keeps them.

mod common;

use nalgebra::{DMatrix, DVector};
use num_rational::BigRational;
use num_traits::{One, Signed, Zero};
use proptest::prelude::*;
use smest_core::{LinearModel, LinearSetFilter, Parallelotope, Shape, StateSet, Strip};

use common::gen::Gen;
use common::{config, sized};

type Q = BigRational;

fn q(x: f64) -> Q {
    Q::from_float(x).expect("finite")
}

/// Exact solution of `m z = b` (Gauss with exact pivots), `None` if m is singular.
fn solve(m: &[Vec<Q>], b: &[Q]) -> Option<Vec<Q>> {
    let n = b.len();
    let mut a: Vec<Vec<Q>> = m
        .iter()
        .zip(b)
        .map(|(r, bi)| r.iter().cloned().chain([bi.clone()]).collect())
        .collect();
    for k in 0..n {
        let p = (k..n).find(|&i| !a[i][k].is_zero())?;
        a.swap(k, p);
        let pivot = a[k].clone();
        for (i, row) in a.iter_mut().enumerate() {
            if i != k && !row[k].is_zero() {
                let f = &row[k] / &pivot[k];
                for (x, pv) in row.iter_mut().zip(&pivot).skip(k) {
                    *x -= &f * pv;
                }
            }
        }
    }
    Some((0..n).map(|i| &a[i][n] / &a[i][i]).collect())
}

/// The exact polytope { c + T a : |a|_inf <= 1, |d_k . (c + T a) - y_k| <= e_k }, in the
/// generator coordinates a: rows `g_k = d_k T`, offsets `h_k = y_k - d_k . c` (exact).
struct ExactCut {
    c: Vec<Q>,
    t: Vec<Vec<Q>>,
    g: Vec<Vec<Q>>,
    lo: Vec<Q>,
    hi: Vec<Q>,
}

impl ExactCut {
    fn new(p: &Parallelotope, strips: &[Strip]) -> Self {
        let n = p.dim();
        let c: Vec<Q> = p.center().iter().map(|v| q(*v)).collect();
        let t: Vec<Vec<Q>> = (0..n)
            .map(|i| (0..n).map(|j| q(p.generators()[(i, j)])).collect())
            .collect();
        Self::from_exact(c, t, strips)
    }

    /// P(t, c) ∩ strips for an exact (rational) center and generator matrix (rows of `t`).
    fn from_exact(c: Vec<Q>, t: Vec<Vec<Q>>, strips: &[Strip]) -> Self {
        let n = c.len();
        let (mut g, mut lo, mut hi) = (vec![], vec![], vec![]);
        for s in strips {
            let d: Vec<Q> = s.normal().iter().map(|v| q(*v)).collect();
            let gk: Vec<Q> = (0..n)
                .map(|j| (0..n).fold(Q::zero(), |acc, i| acc + &d[i] * &t[i][j]))
                .collect();
            let dc = (0..n).fold(Q::zero(), |acc, i| acc + &d[i] * &c[i]);
            let h = q(s.value()) - dc;
            let e = q(s.half_width());
            lo.push(&h - &e);
            hi.push(h + e);
            g.push(gk);
        }
        ExactCut { c, t, g, lo, hi }
    }

    /// The vertices (x-space, exact) of the polytope: every n-subset of its 2n + 2m bounding
    /// hyperplanes with a unique feasible intersection point.
    fn vertices(&self) -> Vec<Vec<Q>> {
        let n = self.c.len();
        let m = self.g.len();
        // Hyperplanes (row, value): a_j = +-1, g_k . a = lo_k / hi_k.
        let mut planes: Vec<(Vec<Q>, Q)> = Vec::new();
        for j in 0..n {
            let mut e = vec![Q::zero(); n];
            e[j] = Q::one();
            planes.push((e.clone(), Q::one()));
            planes.push((e, -Q::one()));
        }
        for k in 0..m {
            planes.push((self.g[k].clone(), self.lo[k].clone()));
            planes.push((self.g[k].clone(), self.hi[k].clone()));
        }
        let mut out: Vec<Vec<Q>> = Vec::new();
        let total = planes.len();
        let mut idx: Vec<usize> = (0..n).collect();
        loop {
            let rows: Vec<Vec<Q>> = idx.iter().map(|&i| planes[i].0.clone()).collect();
            let rhs: Vec<Q> = idx.iter().map(|&i| planes[i].1.clone()).collect();
            if let Some(a) = solve(&rows, &rhs) {
                if self.feasible(&a) {
                    let x = self.point(&a);
                    if !out.contains(&x) {
                        out.push(x);
                    }
                }
            }
            // Next n-subset in lexicographic order.
            let mut i = n;
            loop {
                if i == 0 {
                    return out;
                }
                i -= 1;
                if idx[i] < total - n + i {
                    idx[i] += 1;
                    for j in i + 1..n {
                        idx[j] = idx[j - 1] + 1;
                    }
                    break;
                }
            }
        }
    }

    fn feasible(&self, a: &[Q]) -> bool {
        a.iter().all(|v| v.abs() <= Q::one())
            && self
                .g
                .iter()
                .zip(&self.lo)
                .zip(&self.hi)
                .all(|((gk, lo), hi)| {
                    let v = gk.iter().zip(a).fold(Q::zero(), |acc, (x, y)| acc + x * y);
                    &v >= lo && &v <= hi
                })
    }

    fn point(&self, a: &[Q]) -> Vec<Q> {
        (0..self.c.len())
            .map(|i| {
                self.t[i]
                    .iter()
                    .zip(a)
                    .fold(self.c[i].clone(), |acc, (x, y)| acc + x * y)
            })
            .collect()
    }
}

/// The largest exact coordinate `|T'^-1 (x - c')|_inf` of the exact points `xs` in the
/// computed `r` (> 1: a point outside), `None` when `r` is singular.
fn exact_excess(r: &Parallelotope, xs: &[Vec<Q>]) -> Option<Q> {
    let n = r.dim();
    let t: Vec<Vec<Q>> = (0..n)
        .map(|i| (0..n).map(|j| q(r.generators()[(i, j)])).collect())
        .collect();
    let c: Vec<Q> = r.center().iter().map(|v| q(*v)).collect();
    let mut worst = Q::zero();
    for x in xs {
        let b: Vec<Q> = x.iter().zip(&c).map(|(a, b)| a - b).collect();
        let a = solve(&t, &b)?;
        for v in a {
            if v.abs() > worst {
                worst = v.abs();
            }
        }
    }
    Some(worst)
}

fn assert_inside(what: &str, r: &Parallelotope, xs: &[Vec<Q>]) -> Result<(), TestCaseError> {
    prop_assert!(!xs.is_empty(), "{what}: no exact vertex");
    if let Some(w) = exact_excess(r, xs) {
        let over: f64 = num_traits::ToPrimitive::to_f64(&(&w - Q::one())).unwrap_or(f64::NAN);
        prop_assert!(
            w <= Q::one(),
            "{what}: an exact vertex has |a|_inf = 1 + {over:e} in the result {r:?}"
        );
    } else {
        prop_assert!(
            r.is_degenerate(),
            "{what}: singular generators, not degenerate"
        );
    }
    Ok(())
}

/// A set far from the origin (center ~ 1e9, generators ~ 1): the kernels' x-space rounding
/// bound (~ 1e-7) is large against the set, so a margin sized by a wrong strip form loses
/// exact vertices by ~ 1e-8 of the set.
fn far_set(gen: &mut Gen, n: usize) -> (DVector<f64>, DMatrix<f64>) {
    let c = DVector::from_fn(n, |_, _| 1e9 * gen.range(0.5, 1.0) + gen.range(0.0, 1.0));
    let t = gen.conditioned(n, 20.0);
    (c, t)
}

/// A strip through the middle of the set, cutting about half of it.
fn cutting_strip(gen: &mut Gen, c: &DVector<f64>, t: &DMatrix<f64>) -> Strip {
    let n = c.len();
    let d = gen.generic_vec(n);
    let width: f64 = (d.transpose() * t).iter().map(|v| v.abs()).sum();
    let y = d.dot(c) + gen.range(-0.3, 0.3) * width;
    Strip::new(d, y, gen.range(0.2, 0.5) * width).unwrap()
}

#[test]
fn stale_strip_form_is_not_trusted() {
    // A checkpoint whose strip form is the inverse of another set (T scaled by 1e4): the old
    // absorption sized its margin by |P| e with this P, 1e-4 of the true one. Deterministic
    // seeds; each case must keep every exact vertex of P ∩ S.
    for seed in 0..40u64 {
        let mut gen = Gen::new(0xc0ffee + seed);
        let n = 2 + (seed as usize % 3);
        let (c, t) = far_set(&mut gen, n);
        let stale = (&t * 1e4).try_inverse().unwrap();
        let p = Parallelotope::from_checkpoint(c.clone(), t.clone(), Some(stale)).unwrap();
        let s = cutting_strip(&mut gen, &c, &t);
        let exact = ExactCut::new(&p, std::slice::from_ref(&s)).vertices();
        let r = p.intersect_strip(&s).unwrap();
        assert_inside("Theorem 2.6, stale strip form", &r, &exact).unwrap();
        let r = p.intersect_strips(std::slice::from_ref(&s)).unwrap();
        assert_inside("Theorem 2.6 (sequence), stale strip form", &r, &exact).unwrap();
    }
}

#[test]
fn ill_conditioned_strip_form_is_certified() {
    // T with cond ~ 1e11 (two nearly parallel generators): its computed inverse is accurate
    // to about 1e-5 only, at the edge of the certificate (a sanity case: both the certified
    // form and a fresh degenerate path must keep the exact vertices).
    for seed in 0..10u64 {
        let mut gen = Gen::new(0xbad + seed);
        let n = 3;
        let (c, mut t) = far_set(&mut gen, n);
        for i in 0..n {
            t[(i, 1)] = t[(i, 0)] * (1.0 + 1e-11 * gen.range(1.0, 2.0)) + 1e-11 * gen.unit();
        }
        let Ok(p) = Parallelotope::new(c.clone(), t.clone()) else {
            continue;
        };
        let strips: Vec<Strip> = (0..2).map(|_| cutting_strip(&mut gen, &c, &t)).collect();
        let exact = ExactCut::new(&p, &strips).vertices();
        if exact.is_empty() {
            continue;
        }
        let r = p.intersect_strips(&strips).unwrap();
        assert_inside("Theorem 2.6 (sequence), ill-conditioned", &r, &exact).unwrap();
    }
}

proptest! {
    #![proptest_config(config(16))]

    /// Theorem 2.6, one strip and a sequence of up to three (four dimensions and four strips
    /// in the deep run), from a set that may carry a stale or perturbed strip form (a
    /// checkpoint): every exact vertex of P ∩ S_1 ∩ ... stays inside. 125 cases by default.
    #[test]
    fn strips_keep_exact_vertices(seed in any::<u64>(), n in 1usize..=4, m in 1usize..=4, kind in 0usize..4) {
        let (n, m) = (n.min(sized(3, 4)), m.min(sized(3, 4)));
        let mut gen = Gen::new(seed);
        let (c, t) = if kind == 0 { far_set(&mut gen, n) } else {
            let p = gen.good_parallelotope(n);
            (p.center().clone(), p.generators().clone())
        };
        let carried = match kind {
            0 | 1 => (&t * gen.range(0.5, 2e4)).try_inverse(),
            2 => t.clone().try_inverse().map(|p| p.map(|v| v * (1.0 + 1e-6 * gen.range(-1.0, 1.0)))),
            _ => None,
        };
        let p = Parallelotope::from_checkpoint(c.clone(), t.clone(), carried).unwrap();
        let strips: Vec<Strip> = (0..m).map(|_| cutting_strip(&mut gen, &c, &t)).collect();
        let exact = ExactCut::new(&p, &strips).vertices();
        match p.intersect_strips(&strips) {
            Ok(r) => assert_inside("Theorem 2.6 (sequence)", &r, &exact)?,
            Err(smest_core::Error::Empty { .. }) => prop_assert!(exact.is_empty(), "empty, but exact vertices exist"),
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        }
        let mut one = p.clone();
        for s in &strips {
            match one.intersect_strip(s) {
                Ok(r) => one = r,
                Err(_) => return Ok(()),
            }
        }
        assert_inside("Theorem 2.6 (one by one)", &one, &exact)?;
    }
}

#[test]
fn fallback_margin_keeps_the_vertices_of_an_ill_conditioned_set() {
    // Review of 2026-12-18: with no (or a stale) strip form, the absorption first scales T by
    // 1 + gamma and certifies the scaled matrix; for a T of Skeel condition ~ 1e8 that scaling
    // alone moved a vertex 2.9e-7 outside. Every exact vertex of P(T, 0) must stay inside.
    let t = DMatrix::from_row_slice(
        2,
        2,
        &[
            0.5464704040521288,
            0.5464704057128859,
            0.5354101733206795,
            0.5354101742927068,
        ],
    );
    let c = DVector::zeros(2);
    let vertices: Vec<Vec<Q>> = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
        .iter()
        .map(|&(a, b)| {
            (0..2)
                .map(|i| q(t[(i, 0)]) * q(a) + q(t[(i, 1)]) * q(b))
                .collect()
        })
        .collect();
    let stale = (&t * 3.0).try_inverse();
    for strips in [None, stale] {
        let p = Parallelotope::from_checkpoint(c.clone(), t.clone(), strips).unwrap();
        let r = p.absorb(&DVector::zeros(2)).unwrap();
        assert_inside("absorb(0), fallback margin", &r, &vertices).unwrap();
    }
}

#[test]
fn filter_step_keeps_exact_vertices() {
    // `LinearSetFilter::step` on a parallelotope: the time update (strip form carried as
    // T^-1 A^-1) absorbs its rounding bound E, then the strips. Here A c + B u cancels to
    // about 1e-7 while |A| |c| + |B| |u| is about 1e9: the predicted center's rounding (about
    // 1e-7, all of it in E) is large against the set (size about 1), and the strips' own
    // bounds are tiny (their data is near 0). Dropping E loses exact vertices (by 4e-7).
    // Exact reference: P(A T, A c + B u) ∩ S_1 ∩ ... in rationals (no process noise).
    for seed in 0..30u64 {
        let mut gen = Gen::new(0xf05ed + seed);
        let n = 2 + (seed as usize % 2);
        let m = 1 + (seed as usize % 3);
        let (c, t) = far_set(&mut gen, n);
        let a = gen.conditioned(n, 10.0);
        let ac = &a * &c;
        let b = DMatrix::from_fn(n, 1, |i, _| -ac[i]);
        let u = DVector::from_element(1, 1.0);
        let (c1, t1) = (&ac + &b * &u, &a * &t);
        let strips: Vec<Strip> = (0..m).map(|_| cutting_strip(&mut gen, &c1, &t1)).collect();
        let cm = DMatrix::from_fn(m, n, |i, j| strips[i].normal()[j]);
        let y = DVector::from_fn(m, |i, _| strips[i].value());
        let ev = DVector::from_fn(m, |i, _| strips[i].half_width());
        let model = LinearModel::new(
            a.clone(),
            b.clone(),
            DMatrix::identity(n, n),
            cm,
            DVector::zeros(n),
            ev,
        )
        .unwrap();
        let initial = StateSet::Parallelotope(Parallelotope::new(c.clone(), t.clone()).unwrap());
        let mut f = LinearSetFilter::new(model, initial, Shape::Parallelotope, 1).unwrap();
        // Exact image: center A c + B u, generators A T.
        let (qa, qc, qt) = (
            |i: usize, k: usize| q(a[(i, k)]),
            |k: usize| q(c[k]),
            |k: usize, j: usize| q(t[(k, j)]),
        );
        let center: Vec<Q> = (0..n)
            .map(|i| (0..n).fold(q(b[(i, 0)]), |acc, k| acc + qa(i, k) * qc(k)))
            .collect();
        let gens: Vec<Vec<Q>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| (0..n).fold(Q::zero(), |acc, k| acc + qa(i, k) * qt(k, j)))
                    .collect()
            })
            .collect();
        let exact = ExactCut::from_exact(center, gens, &strips).vertices();
        match f.step(&u, &y) {
            Ok(()) => {
                let StateSet::Parallelotope(r) = f.set() else {
                    panic!("not a parallelotope")
                };
                assert_inside("filter step", r, &exact).unwrap();
            }
            Err(smest_core::Error::Empty { .. }) => {
                assert!(exact.is_empty(), "empty, but exact vertices exist")
            }
            Err(e) => panic!("{e}"),
        }
    }
}

#[test]
fn drifted_strip_form_is_refreshed() {
    // A carried strip form accurate to 1e-8 only (as a long run without re-inversion could
    // leave it) passes the certificate, is used once, and is then replaced by a fresh
    // inverse: the result's carried form is accurate to about the unit roundoff again.
    for seed in 0..10u64 {
        let mut gen = Gen::new(0xd41f7 + seed);
        let n = 2 + (seed as usize % 4);
        let p = gen.good_parallelotope(n);
        let t = p.generators().clone();
        let drifted = t
            .clone()
            .try_inverse()
            .unwrap()
            .map(|v| v * (1.0 + 1e-8 * gen.range(-1.0, 1.0)));
        let p = Parallelotope::from_checkpoint(p.center().clone(), t, Some(drifted)).unwrap();
        let r = p.intersect_strips(&[]).unwrap();
        let (form, _) = r.strip_form().unwrap();
        let residual = (&form * r.generators() - DMatrix::identity(n, n)).amax();
        assert!(
            residual < 1e-12,
            "the drifted form was kept: residual {residual:e}"
        );
    }
}
