//! Time to contact, the remainder bound of the guaranteed uniform-approach prediction
//! (`ttc::remainder::approach_step`, SPEC 7.2 (6.13)): for a true state xi whose true rate lies
//! in the step's rate enclosure, the exact next state of the uniform approach is in
//! A xi + W B_inf, in exact arithmetic for the returned floats A and W.
//!
//! The truth: an affine shape Q (Reduced8 layout, A(Q) = Q3 Q4 - Q5 Q6 > 0) with short dyadic
//! entries and rates Q_dot = rho Q (rho dyadic, so Q_dot and the true rate A_dot / (2 A) = rho
//! are exact); the exact flow is q(+) = q + beta(rho) q', q'(+) = alpha(rho) q' with beta =
//! delta / (1 - rho delta), alpha = (beta / delta)^2. The residuals q'(beta(rho) - beta_hat)
//! and q'(alpha(rho) - alpha_hat) are computed to about u of their own size (error-free
//! transformations), and the containment in A xi + W B_inf is decided exactly for eps_w = 0:
//! W is the shared rate column g plus one diagonal column per row, so the condition is that
//! the intervals { b : |d_r - g_r b| <= rem_r } of the rows and [-1, 1] intersect.
//!
//! - `point_rate_remainder_covers_rounded_coefficients`: a rate known exactly (the regression of
//!   the rounding of beta_hat and alpha_hat, which the remainder did not count).
//! - `exact_flow_inside_prediction`: random shapes, rates, boxes around the truth and known rate
//!   ranges from exact to wide.

mod common;

use common::soundness_config;
use proptest::prelude::*;
use smest_core::nalgebra::DMatrix;
use smest_core::ttc::remainder::{approach_step, BoundedStep};
use smest_core::ttc::{StateLayout, TauEvaluator};

const P: usize = 4;

/// The Reduced8 area form: A = q0 q1 - q2 q3.
fn evaluator() -> TauEvaluator {
    let mut k = DMatrix::<f64>::zeros(P, P);
    k[(0, 1)] = 1.0;
    k[(2, 3)] = -1.0;
    TauEvaluator::new(&k).unwrap()
}

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// s = 1 - rho delta as an unevaluated sum s1 + s2 (error u^2 |s|).
fn one_minus(rho: f64, delta: f64) -> (f64, f64) {
    let p = rho * delta;
    let e = rho.mul_add(delta, -p);
    let (s1, s2) = two_sum(1.0, -p);
    (s1, s2 - e)
}

/// beta(rho) - beta_hat and alpha(rho) - alpha_hat, each to about u of its size.
fn coefficient_errors(rho: f64, delta: f64, beta_hat: f64, alpha_hat: f64) -> (f64, f64) {
    let (s1, s2) = one_minus(rho, delta);
    // beta - beta_hat = (delta - beta_hat s) / s.
    let rb = (-beta_hat).mul_add(s1, delta) - beta_hat * s2;
    // alpha - alpha_hat = (1 - alpha_hat s^2) / s^2, s^2 = s1^2 + 2 s1 s2.
    let sq = s1 * s1;
    let sq_e = s1.mul_add(s1, -sq);
    let ra = (-alpha_hat).mul_add(sq, 1.0) - alpha_hat * (sq_e + 2.0 * s1 * s2);
    (rb / s1, ra / (s1 * s1))
}

/// Whether the residual `d` (per row) is in W B_inf for the step `st` (eps_w = 0: the rate
/// column and the diagonal remainder columns), decided by intersecting intervals of b.
fn residual_inside(st: &BoundedStep, d: &[f64]) -> Result<(), String> {
    let n = 2 * P;
    let rate_col = n + P;
    let (mut lo, mut hi) = (-1.0f64, 1.0f64);
    for (r, &dr) in d.iter().enumerate() {
        let g = st.w[(r, rate_col)];
        let rem: f64 = (0..st.w.ncols())
            .filter(|&j| j != rate_col)
            .map(|j| st.w[(r, j)].abs())
            .sum::<f64>()
            * (1.0 + 4.0 * f64::EPSILON);
        if g == 0.0 {
            if dr.abs() > rem {
                return Err(format!("row {r}: residual {dr:e} > remainder {rem:e}"));
            }
            continue;
        }
        let (a, b) = ((dr - rem) / g, (dr + rem) / g);
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        lo = lo.max(a - 4.0 * f64::EPSILON * a.abs());
        hi = hi.min(b + 4.0 * f64::EPSILON * b.abs());
    }
    if lo <= hi {
        Ok(())
    } else {
        Err(format!(
            "no rate coordinate fits every row: [{lo:e}, {hi:e}]"
        ))
    }
}

/// The check for one truth: shape q (A(q) > 0), dyadic rate rho, box B(c, h) around the
/// truth, known rate range `known` (containing rho).
fn check(
    q: [f64; P],
    rho: f64,
    delta: f64,
    off: [f64; 2 * P],
    h: [f64; 2 * P],
    known: (f64, f64),
) -> Result<(), String> {
    let xi: Vec<f64> = q.iter().copied().chain(q.iter().map(|v| rho * v)).collect();
    let c: Vec<f64> = xi
        .iter()
        .zip(&off)
        .zip(&h)
        .map(|((x, o), h)| x + o * h)
        .collect();
    // The box must contain the truth (the offsets are in [-1, 1] of h; a rounded center may
    // leave it by an ulp: widen h by that).
    let h: Vec<f64> = c
        .iter()
        .zip(&xi)
        .zip(&h)
        .map(|((c, x), h)| h.max((c - x).abs() * (1.0 + 4.0 * f64::EPSILON)))
        .collect();
    let mut ev = evaluator();
    let Some(st) = approach_step(
        StateLayout::Reduced8,
        delta,
        &[0.0; P],
        known,
        &mut ev,
        &c,
        &h,
    )
    .map_err(|e| format!("{e}"))?
    else {
        return Err("reported inconsistent on a true state".into());
    };
    let (beta_hat, alpha_hat) = (st.a[(0, P)], st.a[(P, P)]);
    let (eb, ea) = coefficient_errors(rho, delta, beta_hat, alpha_hat);
    // The exact residual minus A xi: rows q: q' (beta - beta_hat); rows q': q' (alpha - alpha_hat).
    let d: Vec<f64> = (0..2 * P)
        .map(|r| if r < P { xi[P + r] * eb } else { xi[r] * ea })
        .collect();
    residual_inside(&st, &d)
        .map_err(|e| format!("rho = {rho}, delta = {delta}, known = {known:?}: {e}"))
}

#[test]
fn point_rate_remainder_covers_rounded_coefficients() {
    // rho = 1/8, delta = 1/2: 1 - rho delta = 15/16 exact, beta = 8/15 and alpha = 256/225
    // are not doubles. A point state and the rate known exactly.
    let q = [300.0, 200.0, 12.0, -7.0];
    check(q, 0.125, 0.5, [0.0; 2 * P], [0.0; 2 * P], (0.125, 0.125)).unwrap();
    // A little spread of the set, rate still known exactly.
    check(q, 0.125, 0.5, [0.5; 2 * P], [1e-9; 2 * P], (0.125, 0.125)).unwrap();
}

fn dyadic(k: i32, bits: u32) -> f64 {
    k as f64 / (1u64 << bits) as f64
}

proptest! {
    #![proptest_config(soundness_config(1))]
    #[test]
    fn exact_flow_inside_prediction(
        qa in (64i32..4096, 64i32..4096, -50i32..50, -50i32..50),
        rho_k in 1i32..1000,
        delta_k in 0usize..3,
        off in proptest::array::uniform8(-1.0..1.0f64),
        h_exp in proptest::array::uniform8(-14i32..2),
        zero_h in any::<bool>(),
        known_w in (0usize..4, 0.0..1.0f64, 0.0..1.0f64),
    ) {
        let q = [qa.0 as f64, qa.1 as f64, qa.2 as f64, qa.3 as f64];
        let delta = [0.5, 0.25, 1.0 / 30.0][delta_k];
        // rho in (0, 0.9 / delta), dyadic with 10 bits below the unit.
        let rho = (dyadic(rho_k, 10) * 0.9 / delta * 1024.0).floor() / 1024.0;
        prop_assume!(rho > 0.0);
        let h: [f64; 8] = std::array::from_fn(|i| if zero_h { 0.0 } else { 2f64.powi(h_exp[i]) });
        let width = [0.0, 1e-12, 1e-6, 1e-2][known_w.0] * rho;
        let known = ((rho - width * known_w.1).max(0.0), (rho + width * known_w.2).min(0.99 / delta));
        let r = check(q, rho, delta, off, h, known);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }
}
