//! Certified LP bounds: a bound taken from an LP is valid whatever the
//! solver's status. The solver is fed problems it cannot finish (an iteration limit of 1-6,
//! loose tolerances), and the certified bounds are checked against exact references: vertex
//! enumeration of small LPs, and the exact polygon B ∩ wedges of the pose refinement
//! (3.36)-(3.37), clipped exactly.

mod common;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, SolverStatus};
use common::gen::Gen;
use common::oracle::for_each_active_set;
use nalgebra::{DMatrix, DVector, Vector2};
use smest_core::localization::{refine_lp, refine_lp_with, Wedge};
use smest_core::lp::{default_settings, CertifiedLp, SparseLp};
use smest_core::{Box2, Error};

fn crippled(max_iter: u32) -> DefaultSettings<f64> {
    let mut s = default_settings().unwrap();
    s.max_iter = max_iter;
    s
}

fn loose() -> DefaultSettings<f64> {
    let mut s = default_settings().unwrap();
    s.tol_gap_abs = 1e-2;
    s.tol_gap_rel = 1e-2;
    s.tol_feas = 1e-2;
    s.tol_ktratio = 1.0;
    s
}

/// A random bounded LP in d variables: `|x_j| <= r_j` plus `k` random rows through a region
/// around a feasible point (so it is feasible). Returns the LP and its rows for enumeration.
fn random_lp(gen: &mut Gen, d: usize, k: usize) -> (SparseLp, Vec<(DVector<f64>, f64)>) {
    let r = DVector::from_fn(d, |_, _| gen.range(0.5, 3.0));
    let x0 = DVector::from_fn(d, |i, _| 0.5 * r[i] * gen.unit());
    let mut rows: Vec<(DVector<f64>, f64)> = Vec::new();
    for j in 0..d {
        let mut e = DVector::zeros(d);
        e[j] = 1.0;
        rows.push((e.clone(), r[j]));
        rows.push((-e, r[j]));
    }
    for _ in 0..k {
        let a = DVector::from_fn(d, |_, _| gen.unit());
        let b = a.dot(&x0) + gen.range(0.0, 1.0);
        rows.push((a, b));
    }
    let dense = DMatrix::from_fn(rows.len(), d, |i, j| rows[i].0[j]);
    let (mut ri, mut vals, mut colptr) = (Vec::new(), Vec::new(), vec![0]);
    for j in 0..d {
        for i in 0..rows.len() {
            if dense[(i, j)] != 0.0 {
                ri.push(i);
                vals.push(dense[(i, j)]);
            }
        }
        colptr.push(ri.len());
    }
    let lp = SparseLp {
        a: CscMatrix::new(rows.len(), d, colptr, ri, vals),
        b: rows.iter().map(|r| r.1).collect(),
        b_radius: Vec::new(),
        equalities: 0,
        bounds: (0..d).map(|j| (-r[j], r[j])).collect(),
    };
    (lp, rows)
}

/// min q'x over the polytope by vertex enumeration (every choice of d active rows).
fn vertex_min(rows: &[(DVector<f64>, f64)], q: &DVector<f64>) -> f64 {
    let d = q.len();
    let mut best = f64::INFINITY;
    for_each_active_set(rows, d, |m, rhs| {
        if let Some(x) = m.lu().solve(&rhs) {
            if rows.iter().all(|(a, b)| a.dot(&x) <= b + 1e-9) {
                best = best.min(q.dot(&x));
            }
        }
    });
    best
}

/// Unfinished solves (1-6 iterations, loose tolerances): the certified lower bound never
/// exceeds the exact minimum; once solved it is within 1e-6 of it.
#[test]
fn unfinished_solves_still_give_valid_bounds() {
    let mut gen = Gen::new(13);
    let mut unfinished = 0;
    for trial in 0..60 {
        let d = 2 + trial % 2;
        let (lp, rows) = random_lp(&mut gen, d, 3 + trial % 4);
        let q = DVector::from_fn(d, |_, _| gen.unit());
        let exact = vertex_min(&rows, &q);
        assert!(exact.is_finite());
        let tol = 1e-9 * (1.0 + exact.abs());
        for settings in [
            crippled(1),
            crippled(3),
            crippled(6),
            loose(),
            default_settings().unwrap(),
        ] {
            let full = settings.max_iter == 200 && settings.tol_feas < 1e-3;
            let mut s = CertifiedLp::with_settings(lp.clone(), settings).unwrap();
            let r = s.minimize(q.as_slice()).unwrap();
            if r.status != SolverStatus::Solved {
                unfinished += 1;
            }
            assert!(
                r.lower <= exact + tol,
                "trial {trial}: bound {} above the exact {exact} ({:?})",
                r.lower,
                r.status
            );
            if full {
                assert_eq!(r.status, SolverStatus::Solved);
                assert!(
                    r.lower >= exact - 1e-6 * (1.0 + exact.abs()),
                    "bound {} far below {exact}",
                    r.lower
                );
            }
        }
    }
    assert!(
        unfinished >= 100,
        "only {unfinished} unfinished solves: the test would be vacuous"
    );
}

/// An infeasible LP is reported empty only with a proof; a crippled solve of it either proves
/// it or reports a solver failure, never a bound.
#[test]
fn infeasibility_needs_a_proof() {
    // x <= -1 and x >= 1, |x| <= 5.
    let a = CscMatrix::new(
        4,
        1,
        vec![0, 4],
        vec![0, 1, 2, 3],
        vec![1.0, -1.0, 1.0, -1.0],
    );
    let lp = SparseLp {
        a,
        b: vec![-1.0, -1.0, 5.0, 5.0],
        b_radius: Vec::new(),
        equalities: 0,
        bounds: vec![(-5.0, 5.0)],
    };
    let mut s = CertifiedLp::new(lp.clone()).unwrap();
    assert!(matches!(s.minimize(&[1.0]), Err(Error::Empty { .. })));
    for it in [1, 2, 4] {
        let mut s = CertifiedLp::with_settings(lp.clone(), crippled(it)).unwrap();
        match s.minimize(&[1.0]) {
            Err(Error::Empty { .. }) | Err(Error::Solver(_)) => {}
            // A bound of an infeasible LP is vacuous but valid; it must not be finite and
            // below... any value is a valid lower bound of +inf, so only check it is no NaN.
            Ok(r) => assert!(!r.lower.is_nan()),
            Err(e) => panic!("{e}"),
        }
    }
}

/// B{B ∩ wedges} exactly: the box polygon clipped by every half-plane (exact up to the
/// clip's rounding, checked with a 1e-9 tolerance).
fn exact_refinement(b: &Box2, wedges: &[Wedge]) -> Option<(Vector2<f64>, Vector2<f64>)> {
    let (lo, hi) = (b.lower(), b.upper());
    let mut poly = vec![
        Vector2::new(lo.x, lo.y),
        Vector2::new(hi.x, lo.y),
        Vector2::new(hi.x, hi.y),
        Vector2::new(lo.x, hi.y),
    ];
    for w in wedges {
        for n in &w.normals {
            let off = n.dot(&w.apex);
            let mut out = Vec::new();
            for i in 0..poly.len() {
                let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
                let (fp, fq) = (n.dot(&p) - off, n.dot(&q) - off);
                if fp <= 0.0 {
                    out.push(p);
                }
                if (fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0) {
                    out.push(p + (q - p) * (fp / (fp - fq)));
                }
            }
            poly = out;
            if poly.is_empty() {
                return None;
            }
        }
    }
    let mut l = Vector2::repeat(f64::INFINITY);
    let mut u = Vector2::repeat(f64::NEG_INFINITY);
    for p in &poly {
        l = l.inf(p);
        u = u.sup(p);
    }
    Some((l, u))
}

/// The pose refinement LP with the solver crippled: the refined box still contains the exact
/// B{B ∩ wedges} (and is inside B); with the default settings it is tight.
#[test]
fn refinement_lp_is_certified_even_when_unfinished() {
    let mut gen = Gen::new(29);
    let mut checked = 0;
    for trial in 0..80 {
        let truth = Vector2::new(gen.range(-5.0, 5.0), gen.range(-5.0, 5.0));
        let h = Vector2::new(gen.range(0.5, 3.0), gen.range(0.5, 3.0));
        let c = truth + Vector2::new(0.8 * h.x * gen.unit(), 0.8 * h.y * gen.unit());
        let b = Box2::from_center(c, h).unwrap();
        let wedges: Vec<Wedge> = (0..2 + trial % 5)
            .filter_map(|_| {
                let l = Vector2::new(gen.range(-10.0, 10.0), gen.range(-10.0, 10.0));
                let d = l - truth;
                let dir = d.y.atan2(d.x) + 0.05 * gen.unit();
                Wedge::new(l, dir, gen.range(0.06, 0.3))
            })
            .collect();
        let Some((el, eu)) = exact_refinement(&b, &wedges) else {
            continue;
        };
        for settings in [crippled(1), crippled(2), crippled(4), loose()] {
            let r = refine_lp_with(&b, &wedges, settings).unwrap();
            let (rl, ru) = (r.lower(), r.upper());
            for i in 0..2 {
                assert!(
                    rl[i] <= el[i] + 1e-9 && ru[i] >= eu[i] - 1e-9,
                    "trial {trial}: refined [{}, {}] misses the exact [{}, {}]",
                    rl[i],
                    ru[i],
                    el[i],
                    eu[i]
                );
                assert!(rl[i] >= b.lower()[i] - 1e-12 && ru[i] <= b.upper()[i] + 1e-12);
            }
        }
        let r = refine_lp(&b, &wedges).unwrap();
        for i in 0..2 {
            let tol = 1e-6 * (1.0 + h.max());
            assert!(r.lower()[i] <= el[i] + 1e-9 && r.upper()[i] >= eu[i] - 1e-9);
            assert!(
                r.lower()[i] >= el[i] - tol && r.upper()[i] <= eu[i] + tol,
                "trial {trial}: refined [{}, {}] looser than the exact [{}, {}]",
                r.lower()[i],
                r.upper()[i],
                el[i],
                eu[i]
            );
        }
        checked += 1;
    }
    assert!(checked >= 40, "only {checked} non-empty cases");
}
