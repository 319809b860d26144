//! The guaranteed mode of the uniform-approach model (6.13): the error of the linear prediction
//! the filter uses is bounded over the current set at every step and added to the process noise,
//! so that no hand-picked `eps_w` has to cover it ([`approach_step`]).
//!
//! What is assumed (the model class and the physical bounds the user states):
//! - the contour is the image of a rigid planar object under a uniform approach: the linear part
//!   of the affine shape scales with one image scale, L(t) = s(t) L(0) (L = [[Q3, Q6], [Q5, Q4]];
//!   a fronto-parallel object, or weak perspective at a fixed attitude), every component of Q is
//!   affine in s, and s'' = 2 s'^2 / s (the camera closes in at constant speed, or is at rest);
//!   the translation may move (any constant-velocity direction towards the plane). Then the
//!   time to contact tau = 2 A / A_dot is positive and decreases by exactly delta per period;
//! - up to a bounded deviation: per period, an extra constant acceleration |w_i| <= eps_w_i of
//!   each shape component, entering as it does in (6.13) (0 for an exact uniform approach);
//! - the stated physical bounds [`ApproachBounds`]: tau(0) in `tau0_range`, and tau >= `min_tau`
//!   (> delta: no contact within a period) at every frame processed.
//!
//! When these hold and the prior contains the truth, the truth is in every set and tau in every
//! bound. When they do not, the data may contradict them: the set empties (the model
//! invalidation of SPEC 7.2), and so does the tau enclosure of a frame that misses what the
//! earlier frames imply (tau(k) = tau(k-1) - delta): an explicit inconsistency either way.

use nalgebra::{DMatrix, DVector};

use super::interval::{up, Iv};
use super::model::StateLayout;
use super::tau::TauEvaluator;
use crate::{Error, Result};

/// How the tracker accounts for the error of its linearized uniform-approach model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModelError {
    /// The plain linearized model (6.13): `eps_w` must cover the linearization error, which the
    /// method does not bound (the tau bounds are guaranteed only if it does).
    None,
    /// The guaranteed mode (the default): the remainder of the linear prediction is bounded over
    /// the current set at every step ([`approach_step`]), under the stated physical bounds.
    Bounded(ApproachBounds),
}

/// Physical bounds stated by the user for the guaranteed mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachBounds {
    /// The time to contact at frame 0 lies in [lo, hi] (s; 0 <= lo <= hi <= +inf).
    pub tau0_range: (f64, f64),
    /// The time to contact stays >= `min_tau` (s, > delta) at every frame processed.
    pub min_tau: f64,
}

impl ApproachBounds {
    /// The default statement for a sampling period delta: tau(0) anything positive, and at
    /// least two periods from contact at every frame.
    pub fn approaching(delta: f64) -> Self {
        ApproachBounds {
            tau0_range: (0.0, f64::INFINITY),
            min_tau: 2.0 * delta,
        }
    }

    /// Validate against the sampling period.
    pub fn validate(&self, delta: f64) -> Result<()> {
        let (lo, hi) = self.tau0_range;
        if !(lo.is_finite() && lo >= 0.0 && hi >= lo) || hi.is_nan() {
            return Err(Error::Invalid(format!(
                "tau0_range must satisfy 0 <= lo <= hi (hi may be +inf), got ({lo}, {hi})"
            )));
        }
        if !(self.min_tau.is_finite() && self.min_tau > delta) {
            return Err(Error::Invalid(format!(
                "min_tau must be finite and exceed delta = {delta}, got {}",
                self.min_tau
            )));
        }
        Ok(())
    }
}

/// The prediction of one period in the guaranteed mode: for every state xi of the current set X
/// (whose true rate lies in `rate`), the true next state is in A xi + drift + W B_inf, so the
/// prediction A X + drift + W B_inf of (2.20) contains it.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundedStep {
    /// The linear part A = [[I, beta_hat I], [0, alpha_hat I]] (2p x 2p).
    pub a: DMatrix<f64>,
    /// The constant part (2p; zero in this form).
    pub drift: DVector<f64>,
    /// Noise generators (2p x (3p + 1)): the disturbance G_mid diag(eps_w) (p columns), the
    /// diagonal remainder bound (2p columns), and the rate generator (one column).
    pub w: DMatrix<f64>,
    /// The enclosure [rho_lo, rho_hi] of the true rate rho = 1 / tau at the start of the period.
    pub rate: (f64, f64),
    /// Largest entry of the diagonal remainder bound.
    pub remainder: f64,
}

/// The guaranteed prediction over one period delta from the box B(c, h) = B{X} (Lemma 6.1) of
/// the current set X (layout `layout`; `evaluator` of that layout's area form), given an
/// enclosure `known_rate` of the true rate rho = 1 / tau at the start of the period from other
/// sources (the stated bounds and earlier frames; [rho_lo, rho_hi] with 0 <= rho_lo, rho_hi <
/// 1 / delta). Returns `Ok(None)` when the set's rate range misses `known_rate`: an explicit
/// inconsistency (the data contradict the model class or the stated bounds).
///
/// Derivation. Let q be a component of Q and s the image scale. In the model class (module
/// doc) q = a + b s with constants a, b, so q' = b s', q'' = b s'' and, with s'' = 2 s'^2 / s,
///     q'' = 2 (s'/s) q'                                                    (true dynamics)
/// for every affine shape component alike. Since L = s L(0), the area is A = s^2 A(0) (the area
/// of an affine image scales with det L), so the coefficient is a function of the state:
///     rho(xi) := s'/s = A_dot / (2 A) = 1 / tau(xi),  A = Q' K Q, A_dot = Q' J Q_dot.
/// For a uniform approach s(t) = 1 / (1 - rho0 t), so rho(t + r) = rho / (1 - rho r) and
/// s(t + r) / s(t) = 1 / (1 - rho r). Integrating q'' = 2 rho(t + r) q' over the period gives
/// the exact flow (valid for rho delta < 1), per component i:
///     q'_i(+) = alpha(rho) q'_i,          alpha(rho) = 1 / (1 - rho delta)^2,
///     q_i(+)  = q_i + beta(rho) q'_i,     beta(rho) = int_0^delta dr / (1 - rho r)^2
///                                                  = delta / (1 - rho delta),
/// and a constant extra acceleration w_i over the period adds (variation of constants with the
/// fundamental solution Phi(r) = 1 / (1 - rho r)^2) eta(rho) w_i to q'_i and gamma(rho) w_i to
/// q_i, eta = int_0^delta Phi(delta)/Phi(u) du, gamma = int_0^delta int_0^r Phi(r)/Phi(u) du dr.
/// For 0 <= u <= r <= delta and rho >= 0 the ratio Phi(r)/Phi(u) = ((1 - rho u)/(1 - rho r))^2
/// lies in [1, alpha(rho)], so gamma in (delta^2/2) [1, alpha(rho_hi)] and eta in
/// delta [1, alpha(rho_hi)]: the disturbance enters through the midpoint generators G_mid, its
/// half-spread goes to the remainder.
///
/// The filter's model is linear: the linearized, discretized (6.13) — the same flow with the
/// coefficient frozen (the plain mode freezes it at the guess, 2 s_hat / tau_hat0; here at
/// rho_hat, the midpoint of the rate enclosure [rho_lo, rho_hi] = rho over B{X} (a ratio of
/// multilinear functions with A > 0: extremes at vertices, the argument of Theorem 6.1)
/// intersected with `known_rate`): A = [[1, beta(rho_hat)], [0, alpha(rho_hat)]] per component.
/// The neglected terms, for a state xi of X with the true rate rho in [rho_lo, rho_hi], are
///     r_q  = q'_i (beta(rho) - beta_hat),  r_q' = q'_i (alpha(rho) - alpha_hat).
/// With q'_i = v_i + dv_i (v_i the center of B{X}, |dv_i| <= h_i) and the slopes b1 = beta'(rho_hat),
/// a1 = alpha'(rho_hat) (beta' = delta^2 alpha, alpha' = 2 delta / (1 - rho delta)^3):
///     r_q = v_i b1 (rho - rho_hat) + v_i e_beta(rho) + dv_i (beta(rho) - beta_hat),
/// with |e_beta| = |beta(rho) - beta_hat - b1 (rho - rho_hat)| bounded by the sum of
/// max |beta'(zeta) - b1| |rho - rho_hat| over zeta in the range (mean value theorem) and
/// |beta(rho_hat) - beta_hat| (the rounding of the float beta_hat the filter uses), and the same
/// for r_q'. The first term is one
/// generator column [v b1; v a1] (rho - rho_hat) shared by all components — the remainder is
/// mostly "all rates scaled alike", which the data constrain — and the others are bounded
/// componentwise: |v_i| max|e| + h_i max|beta - beta_hat| (resp. alpha). Every bound is computed
/// in outward-rounded interval arithmetic ([`super::interval`]), so the true next state is in
/// A X + W B_inf. Cost: one vertex walk (2^r, r = 8) and O(p) interval operations.
pub fn approach_step(
    layout: StateLayout,
    delta: f64,
    eps_w: &[f64],
    known_rate: (f64, f64),
    evaluator: &mut TauEvaluator,
    c: &[f64],
    h: &[f64],
) -> Result<Option<BoundedStep>> {
    let p = layout.shape_dim();
    crate::check::length(eps_w.len(), p, "eps_w")?;
    crate::check::length(c.len(), 2 * p, "box center")?;
    crate::check::length(h.len(), 2 * p, "box half-widths")?;
    crate::check::length(evaluator.state_dim(), 2 * p, "area rate evaluator")?;
    if !(known_rate.0 >= 0.0 && known_rate.1 * delta < 1.0 && delta > 0.0) {
        return Err(Error::Invalid(format!(
            "the known rate range must lie in [0, 1 / delta), got {known_rate:?}"
        )));
    }
    let (lo, hi) = match evaluator.rate_bounds(c, h) {
        Some(rb) => (rb.rate.0.max(known_rate.0), rb.rate.1.min(known_rate.1)),
        None => known_rate,
    };
    if lo.is_nan() || hi.is_nan() || lo > hi {
        return Ok(None);
    }
    let rate = Iv::new(lo, hi);
    let n = 2 * p;
    let rate_hat = rate.mid();
    let half = rate.dev(rate_hat);
    let beta_hat = delta / (1.0 - rate_hat * delta);
    let alpha_hat = (beta_hat / delta).powi(2);
    // Slopes of the generator (any floats: their error is covered by e_beta, e_alpha).
    let b1 = delta * delta * alpha_hat;
    let a1 = 2.0 * delta * alpha_hat / (1.0 - rate_hat * delta);
    let one = Iv::point(1.0);
    let gap = one.sub(rate.scale(delta));
    if gap.lo.is_nan() || gap.lo <= 0.0 {
        // 1 - rho delta not provably positive in floating point (rho within an ulp of 1/delta).
        return Err(Error::Overflow {
            what: "guaranteed uniform-approach prediction (rate too close to 1 / delta)",
        });
    }
    let inv = one.div_pos(gap);
    let alpha = inv.mul(inv);
    let beta = inv.scale(delta);
    let (dbeta, dalpha) = (
        alpha.scale(delta * delta),
        alpha.mul(inv).scale(2.0 * delta),
    );
    let (d_beta, d_alpha) = (beta.dev(beta_hat), alpha.dev(alpha_hat));
    // The exact coefficients at rho_hat against their rounded values beta_hat, alpha_hat.
    let inv_hat = one.div_pos(one.sub(Iv::point(rate_hat).scale(delta)));
    let (beta_at_hat, alpha_at_hat) = (inv_hat.scale(delta), inv_hat.mul(inv_hat));
    let e_beta = up(up(dbeta.dev(b1) * half) + beta_at_hat.dev(beta_hat));
    let e_alpha = up(up(dalpha.dev(a1) * half) + alpha_at_hat.dev(alpha_hat));
    // Disturbance response: midpoints and half-spreads over [1, alpha_hi].
    let m_hi = alpha.hi.max(1.0);
    let (g_mid, e_mid) = (
        0.25 * delta * delta * (1.0 + m_hi),
        0.5 * delta * (1.0 + m_hi),
    );
    let g_dev = Iv::new(1.0, m_hi).scale(0.5 * delta * delta).dev(g_mid);
    let e_dev = Iv::new(1.0, m_hi).scale(delta).dev(e_mid);
    let mut a = DMatrix::zeros(n, n);
    let mut w = DMatrix::zeros(n, 3 * p + 1);
    let mut remainder = 0.0f64;
    for i in 0..p {
        a[(i, i)] = 1.0;
        a[(i, p + i)] = beta_hat;
        a[(p + i, p + i)] = alpha_hat;
        let (v, dv, e) = (c[p + i], h[p + i], eps_w[i]);
        w[(i, i)] = g_mid * e;
        w[(p + i, i)] = e_mid * e;
        // The generator's entries v b1 half, v a1 half are rounded: their error goes to the box.
        let (gq, gv) = (v * b1 * half, v * a1 * half);
        w[(i, n + p)] = gq;
        w[(p + i, n + p)] = gv;
        let gq_err = Iv::point(v).scale(b1).scale(half).dev(gq);
        let gv_err = Iv::point(v).scale(a1).scale(half).dev(gv);
        let rq = up(up(v.abs() * e_beta) + up(dv * d_beta) + gq_err + up(g_dev * e));
        let rv = up(up(v.abs() * e_alpha) + up(dv * d_alpha) + gv_err + up(e_dev * e));
        w[(i, p + i)] = rq;
        w[(p + i, n + i)] = rv;
        remainder = remainder.max(rq).max(rv);
    }
    if !(a.iter().chain(w.iter()).all(|x| x.is_finite())) {
        return Err(Error::Overflow {
            what: "guaranteed uniform-approach prediction",
        });
    }
    Ok(Some(BoundedStep {
        a,
        drift: DVector::zeros(n),
        w,
        rate: (lo, hi),
        remainder,
    }))
}
