//! Contour dynamics (SPEC 7.2): the random walk (6.12) and the uniform-approach model (6.13),
//! discretized with the sampling period delta, on the 12-state [Q; Q_dot] or the 8-state
//! variant (no translation, for motion along the optical axis).
//!
//! Both models act on every shape component q of Q alike, with the acceleration noise w
//! (|w_i| <= eps_w_i, constant over a sampling period) entering each component:
//! - random walk (6.12): q'' = w, so q+ = q + delta q', q'+ = q', G = [delta^2/2; delta];
//! - uniform approach (6.13): the camera closes in at constant speed nu from the distance d0,
//!   so the image scale is s(t) = d0 / (d0 - nu t) and s'' = 2 (nu / d0) s s'. Every affine shape
//!   component of a planar object approached at constant speed is affine in s, hence obeys
//!   q'' = 2 (nu / d0) s q' + w. With the guess tau_hat0 = d0 / nu this is linearized about the
//!   current estimate: the coefficient a(r) = (2 / tau_hat0) s(r) over the period, with
//!   s(r) = s_hat + s_hat' r + s_hat'' r^2 / 2 the scale predicted from the current center
//!   estimate (s_hat, s_hat' from [`super::ShapeSpace::scale_and_rate`], and the model's own
//!   s_hat'' = (2 / tau_hat0) s_hat s_hat'). In this plain form the linearization error (the
//!   scale's estimation error, the Taylor remainder, a wrong guess) is not bounded: `eps_w`
//!   must cover it; the guaranteed mode ([`super::remainder`]) bounds it instead. The
//!   resulting linear time-varying system is
//!   discretized exactly for that coefficient (Gauss-Legendre quadrature of the fundamental
//!   solution exp(integral a)): q+ = q + beta q', q'+ = alpha q', G = [gamma; eta].
//!
//! The scale is relative to the template, which must be the contour at t = 0 (where s = 1 and
//! tau_hat0 is the guess of the time to contact).

use nalgebra::DMatrix;

use super::bspline::gauss_legendre;
use crate::{Error, Result};

/// Which components of Q the state holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateLayout {
    /// xi = [Q; Q_dot], 12 states.
    Full12,
    /// xi = [Q3..Q6; Q3_dot..Q6_dot], 8 states (translation fixed at 0: approach along the
    /// optical axis towards the reference point).
    Reduced8,
}

impl StateLayout {
    /// Number p of shape components in the state.
    pub fn shape_dim(self) -> usize {
        match self {
            StateLayout::Full12 => 6,
            StateLayout::Reduced8 => 4,
        }
    }
    /// State dimension 2p.
    pub fn state_dim(self) -> usize {
        2 * self.shape_dim()
    }
    /// Index in Q (0..6) of the first shape component held.
    pub fn offset(self) -> usize {
        6 - self.shape_dim()
    }
    /// The full Q and Q_dot (6 each) of a state vector of this layout (length 2p; the
    /// translation of the 8-state layout is 0).
    pub fn expand(self, xi: &[f64]) -> Result<([f64; 6], [f64; 6])> {
        let (p, o) = (self.shape_dim(), self.offset());
        crate::check::length(xi.len(), 2 * p, "state vector")?;
        let (mut q, mut qd) = ([0.0; 6], [0.0; 6]);
        q[o..].copy_from_slice(&xi[..p]);
        qd[o..].copy_from_slice(&xi[p..2 * p]);
        Ok((q, qd))
    }
}

/// The motion model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MotionModel {
    /// (6.12): constant velocity driven by bounded acceleration noise.
    RandomWalk,
    /// (6.13): uniform approach with the guess `tau0_guess` (> 0, seconds) of the time to
    /// contact at t = 0.
    UniformApproach {
        /// tau_hat0 = d0 / nu.
        tau0_guess: f64,
    },
}

impl MotionModel {
    /// Validate the parameters.
    pub fn validate(&self) -> Result<()> {
        if let MotionModel::UniformApproach { tau0_guess } = self {
            if !(tau0_guess.is_finite() && *tau0_guess > 0.0) {
                return Err(Error::Invalid(format!(
                    "tau0_guess must be finite and positive, got {tau0_guess}"
                )));
            }
        }
        Ok(())
    }
}

/// The scalar per-component discretization: q+ = q + beta q' + gamma w, q'+ = alpha q' + eta w.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScalarTransition {
    /// Velocity gain alpha.
    pub alpha: f64,
    /// Position gain of the velocity beta.
    pub beta: f64,
    /// Position response to a unit constant acceleration over the period.
    pub gamma: f64,
    /// Velocity response to a unit constant acceleration over the period.
    pub eta: f64,
}

/// The discretized transition over `delta` (> 0) for the current scale estimate `s` and its
/// rate `s_dot` (used by the uniform-approach model only). Errors: non-positive or non-finite
/// delta, non-finite s, or an overflow (the guess predicts contact within the period).
pub fn scalar_transition(
    model: MotionModel,
    delta: f64,
    s: f64,
    s_dot: f64,
) -> Result<ScalarTransition> {
    model.validate()?;
    if !(delta.is_finite() && delta > 0.0) {
        return Err(Error::Invalid(format!(
            "delta must be finite and positive, got {delta}"
        )));
    }
    let tau = match model {
        MotionModel::RandomWalk => {
            return Ok(ScalarTransition {
                alpha: 1.0,
                beta: delta,
                gamma: 0.5 * delta * delta,
                eta: delta,
            })
        }
        MotionModel::UniformApproach { tau0_guess } => tau0_guess,
    };
    if !(s.is_finite() && s_dot.is_finite()) {
        return Err(Error::NonFinite {
            what: "scale estimate",
        });
    }
    // a(r) = (2 / tau) s(r) with s(r) = s + s_dot r + s_ddot r^2 / 2 (the model's own
    // s_ddot = (2 / tau) s s_dot); I(r) = integral_0^r a.
    let s_ddot = (2.0 / tau) * s * s_dot;
    let big_i = |r: f64| (2.0 / tau) * (s * r + 0.5 * s_dot * r * r + s_ddot * r * r * r / 6.0);
    let (xs, ws) = gauss_legendre(10);
    let i_d = big_i(delta);
    let alpha = i_d.exp();
    let (mut beta, mut eta, mut gamma) = (0.0, 0.0, 0.0);
    for (x, w) in xs.iter().zip(&ws) {
        let r = delta * x;
        let wr = delta * w;
        let ir = big_i(r);
        beta += wr * ir.exp();
        eta += wr * (i_d - ir).exp();
        // inner: integral_0^r exp(I(r) - I(rho)) d rho
        let mut inner = 0.0;
        for (y, v) in xs.iter().zip(&ws) {
            inner += r * v * (ir - big_i(r * y)).exp();
        }
        gamma += wr * inner;
    }
    let t = ScalarTransition {
        alpha,
        beta,
        gamma,
        eta,
    };
    if [t.alpha, t.beta, t.gamma, t.eta]
        .iter()
        .all(|v| v.is_finite())
    {
        Ok(t)
    } else {
        Err(Error::Overflow {
            what: "uniform-approach transition (the guess predicts contact within the period)",
        })
    }
}

/// The state matrices (A, G) of the layout: A = [[I, beta I], [0, alpha I]] (2p x 2p),
/// G = [[gamma I], [eta I]] (2p x p).
pub fn state_matrices(layout: StateLayout, t: &ScalarTransition) -> (DMatrix<f64>, DMatrix<f64>) {
    let p = layout.shape_dim();
    let mut a = DMatrix::zeros(2 * p, 2 * p);
    let mut g = DMatrix::zeros(2 * p, p);
    for i in 0..p {
        a[(i, i)] = 1.0;
        a[(i, p + i)] = t.beta;
        a[(p + i, p + i)] = t.alpha;
        g[(i, i)] = t.gamma;
        g[(p + i, i)] = t.eta;
    }
    (a, g)
}
