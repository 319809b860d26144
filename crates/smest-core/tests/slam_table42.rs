//! Table 4.2 taken literally (`SlamMethod::Table42`, SPEC 5.2): sound on random worlds (truth
//! inside at every step), and one step equal to the table computed by hand from the kernels
//! called directly (Theorem 3.1 `sum_parallelograms`, Proposition 4.3
//! `landmark_offset_parallelogram`, Theorem 2.6 `intersect_strip` with the two strips of the
//! other set).

mod common;
mod slam_common;

use proptest::prelude::*;
use slam_common::{assert_truth_inside, world, Params, World};
use smest_core::nalgebra::Vector2;
use smest_core::slam::RangeBearingBatch;
use smest_core::{
    sum_parallelograms, AnnularSector, Box2, BoxSlam, Parallelogram, ParallelotopeSlam, SlamMethod,
    SlamOptions, Strip,
};

use common::config;

fn table42(robust: bool, nearest: Option<usize>) -> SlamOptions {
    SlamOptions {
        robust,
        nearest,
        method: SlamMethod::Table42,
        ..Default::default()
    }
}

fn run(w: &World, options: SlamOptions) {
    let mut s = ParallelotopeSlam::new(w.landmarks.len(), options).unwrap();
    assert_truth_inside(&s, w, 0, "table-4.2");
    for k in 0..w.u.len() {
        s.predict(&w.u[k], &w.eps_u[k]).unwrap();
        let n = s.update(&w.scans[k].view()).unwrap();
        assert_eq!(n, 0, "no outlier may be flagged on clean data");
        assert_truth_inside(&s, w, k + 1, "table-4.2");
        assert!(s.robot().volume().is_finite());
    }
}

proptest! {
    #![proptest_config(config(4))]

    /// Every landmark seen at every step, unbounded at the start (E6's setting).
    #[test]
    fn literal_all_seen(seed in any::<u64>(), m in 1usize..=12, steps in 1usize..=30) {
        run(&world(seed, Params { m, steps, visibility: 1.0, zero_bounds: true }), table42(false, None));
    }

    /// Partial visibility, robust mode and the m_bar nearest.
    #[test]
    fn literal_partial_nearest(seed in any::<u64>(), m in 1usize..=12, steps in 1usize..=30, m_bar in 1usize..=4) {
        run(&world(seed, Params { m, steps, visibility: 0.4, zero_bounds: false }), table42(true, Some(m_bar)));
    }
}

/// `P{a ∩ b}`: `a` cut by the two strips `|p_i x - s_i| <= 1` of `b` (Theorem 2.6).
fn cap(a: &Parallelogram, b: &Parallelogram) -> Parallelogram {
    let (p, s) = b.strip_form().unwrap();
    let mut out = a.clone();
    for i in 0..2 {
        let strip = Strip::new(p.row(i).transpose(), s[i], 1.0).unwrap();
        out = out.intersect_strip(&strip).unwrap();
    }
    out
}

fn reflect(p: &Parallelogram) -> Parallelogram {
    Parallelogram::new(-*p.center(), *p.generators()).unwrap()
}

/// Same set up to rounding: every vertex of one is within `tol` of a vertex of the other.
fn assert_same(a: &Parallelogram, b: &Parallelogram, what: &str) {
    let (va, vb) = (a.vertices().unwrap(), b.vertices().unwrap());
    let scale = 1.0 + va.iter().map(|v| v.norm()).fold(0.0, f64::max);
    for (x, y) in [(&va, &vb), (&vb, &va)] {
        for v in x {
            let d = y
                .iter()
                .map(|u| (u - v).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                d <= 1e-9 * scale,
                "{what}: vertex {v:?} is {d:e} from the other set"
            );
        }
    }
    assert!(
        (a.volume() - b.volume()).abs() <= 1e-9 * (1.0 + b.volume()),
        "{what}: areas"
    );
}

/// One step of the literal method equals Table 4.2 computed by hand, and differs from the
/// tight default (so the option really switches the method).
#[test]
fn one_step_is_the_table() {
    let start = Box2::from_center(Vector2::new(0.1, -0.2), Vector2::new(0.3, 0.2)).unwrap();
    let priors = [
        Box2::from_center(Vector2::new(4.0, 1.0), Vector2::new(0.5, 0.4)).unwrap(),
        Box2::from_center(Vector2::new(-1.0, 3.5), Vector2::new(0.3, 0.6)).unwrap(),
    ];
    let (u, eps_u) = (Vector2::new(0.5, 0.2), Vector2::new(0.1, 0.15));
    // Measurements of the two landmarks from the true position (0.6, 0.0).
    let meas = [(3.55, 0.29, 0.2, 0.04), (3.8, 1.97, 0.15, 0.05)];
    let mut z = RangeBearingBatch::default();
    for (i, &(d, t, ed, et)) in meas.iter().enumerate() {
        z.push(i, d, t, ed, et);
    }
    let make = |method| {
        let opts = SlamOptions {
            method,
            ..Default::default()
        };
        let mut s =
            ParallelotopeSlam::with_start(Parallelogram::from_box(&start), 2, opts).unwrap();
        for (i, b) in priors.iter().enumerate() {
            s.set_prior(i, Parallelogram::from_box(b)).unwrap();
        }
        s.predict(&u, &eps_u).unwrap();
        s.update(&z.view()).unwrap();
        s
    };
    let lit = make(SlamMethod::Table42);
    let tight = make(SlamMethod::Tight);

    // By hand. Step 1: P_p(k|k-1) = P{P_p + u + diag(eps_u) B_inf} (Theorem 3.1).
    let disp = Box2::from_center(u, eps_u).unwrap();
    let mut pp = sum_parallelograms(
        &Parallelogram::from_box(&start),
        &Parallelogram::from_box(&disp),
    )
    .unwrap();
    let rects: Vec<Parallelogram> = meas
        .iter()
        .map(|&(d, t, ed, et)| {
            AnnularSector::new(d, ed, t, et)
                .unwrap()
                .landmark_offset_parallelogram()
        })
        .collect();
    let ls: Vec<Parallelogram> = priors.iter().map(Parallelogram::from_box).collect();
    // Step 2: P_CRi = P{P_li + P{M_R^i}}; P_CR = P{P_CR1 ∩ P_CR2}; P_p = P{P_p ∩ P_CR}.
    let cr: Vec<Parallelogram> = (0..2)
        .map(|i| sum_parallelograms(&ls[i], &reflect(&rects[i])).unwrap())
        .collect();
    let p_cr = cap(&cr[0], &cr[1]);
    pp = cap(&pp, &p_cr);
    assert_same(lit.robot(), &pp, "robot");
    // Step 3: P_Cli = P{P_p(k|k) + P{M_L^i}}; P_li = P{P_li ∩ P_Cli}.
    for i in 0..2 {
        let cl = sum_parallelograms(&pp, &rects[i]).unwrap();
        assert_same(lit.landmark(i).unwrap(), &cap(&ls[i], &cl), "landmark");
    }
    // The default computes a different set.
    let total = |s: &ParallelotopeSlam| {
        s.robot().volume() + (0..2).map(|i| s.landmark(i).unwrap().volume()).sum::<f64>()
    };
    assert!(
        (total(&tight) - total(&lit)).abs() > 1e-6 * total(&lit),
        "tight {} vs table {}",
        total(&tight),
        total(&lit)
    );
}

/// Boxes have one method (Table 4.1): asking them for Table 4.2 is an error.
#[test]
fn boxes_reject_table42() {
    assert!(BoxSlam::new(2, table42(false, None)).is_err());
}
