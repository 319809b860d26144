//! The Kalman-filter baseline of SPEC 7.4 (section 7.4.1): the same linearized contour model
//! and measurements, with Gaussian noise whose covariances are matched to the UBB boxes.
//!
//! Matching of a box with half-widths eps (dimension d) to a covariance, with the 99% level:
//! - [`CovarianceMatching::Inner`]: the 99% confidence ellipsoid is the largest ellipsoid inside
//!   the box (semi-axes eps_i): Sigma = diag(eps_i^2) / chi2_{d,0.99};
//! - [`CovarianceMatching::EqualVolume`]: the 99% ellipsoid has the box's axis ratios and the
//!   box's volume: semi-axes kappa eps_i with kappa = 2 / V_d^(1/d) (V_d the unit-ball volume).
//!
//! Applied to the process noise (d = p), to the measurement noise of each frame (d = number of
//! scalar measurements) and to the prior box (d = n). The tau bounds of the filter: the box
//! around its confidence ellipsoid at `confidence` (0.99 or 0.999 in E9),
//! b_i = sqrt(chi2_{n,confidence} P_ii), and Theorem 6.1 on that box. They are NOT guaranteed:
//! the Gaussian assumption is a model of the bounded noise, not a property of it.
//! `consistent` reports the innovation gate nu' S^-1 nu <= chi2_{m,confidence}.

use nalgebra::{DMatrix, DVector};

use super::chi2::{chi2_quantile, unit_ball_volume};
use super::shape_space::ShapeSpace;
use super::tau::TauEvaluator;
use super::tracker::{
    layout_area_form, normal_strips, point_strips, transition_about, validate_config, Measurement,
    NormalColumns, TrackerConfig, TtcEstimate,
};
use crate::{Error, Result};

/// Level at which the noise boxes are matched (SPEC 7.4).
pub const MATCHING_LEVEL: f64 = 0.99;

/// How a noise box becomes a covariance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CovarianceMatching {
    /// The 99% ellipsoid is inscribed in the box.
    Inner,
    /// The 99% ellipsoid has the box's axis ratios and volume.
    EqualVolume,
}

/// Variances matched to a box with half-widths `eps` (see the module doc).
pub fn matched_variances(eps: &[f64], matching: CovarianceMatching) -> Result<Vec<f64>> {
    let d = eps.len();
    if d == 0 {
        return Ok(Vec::new());
    }
    let q = chi2_quantile(d, MATCHING_LEVEL)?;
    let kappa = match matching {
        CovarianceMatching::Inner => 1.0,
        CovarianceMatching::EqualVolume => 2.0 / unit_ball_volume(d).powf(1.0 / d as f64),
    };
    Ok(eps.iter().map(|e| (kappa * e).powi(2) / q).collect())
}

/// The Kalman tracker.
#[derive(Debug, Clone)]
pub struct KalmanTracker {
    space: ShapeSpace,
    cfg: TrackerConfig,
    matching: CovarianceMatching,
    confidence: f64,
    chi2_state: f64,
    process_var: Vec<f64>,
    mean: DVector<f64>,
    cov: DMatrix<f64>,
    frame: usize,
    predicted: bool,
    evaluator: TauEvaluator,
}

impl KalmanTracker {
    /// A Kalman tracker with the same configuration as [`super::ContourTracker`] (the set shape
    /// is ignored), the matching and the output confidence level in (0, 1).
    pub fn new(
        space: ShapeSpace,
        cfg: TrackerConfig,
        matching: CovarianceMatching,
        confidence: f64,
    ) -> Result<Self> {
        validate_config(&cfg)?;
        if cfg
            .initial_half_widths
            .iter()
            .any(|h| *h < 0.0 || !h.is_finite())
        {
            return Err(Error::Negative {
                what: "initial half-widths",
            });
        }
        let n = cfg.layout.state_dim();
        let chi2_state = chi2_quantile(n, confidence)?;
        let var0 = matched_variances(&cfg.initial_half_widths, matching)?;
        let process_var = matched_variances(&cfg.eps_w, matching)?;
        let evaluator = TauEvaluator::new(&layout_area_form(&space, cfg.layout))?;
        Ok(KalmanTracker {
            mean: DVector::from_vec(cfg.initial_center.clone()),
            cov: DMatrix::from_diagonal(&DVector::from_vec(var0)),
            space,
            cfg,
            matching,
            confidence,
            chi2_state,
            process_var,
            frame: 0,
            predicted: false,
            evaluator,
        })
    }

    /// Mean (the nominal estimate).
    pub fn mean(&self) -> &DVector<f64> {
        &self.mean
    }
    /// Covariance.
    pub fn covariance(&self) -> &DMatrix<f64> {
        &self.cov
    }
    /// The shape space.
    pub fn shape_space(&self) -> &ShapeSpace {
        &self.space
    }
    /// Frames processed.
    pub fn frame_count(&self) -> usize {
        self.frame
    }

    /// One frame of contour points (as [`super::ContourTracker::step_points`]).
    pub fn step_points(&mut self, xs: &[f64], ys: &[f64], params: &[f64]) -> Result<TtcEstimate> {
        let m = point_strips(&self.space, xs, ys, params, self.cfg.eps_v)?;
        self.step(&m)
    }

    /// One frame of normal measurements (as [`super::ContourTracker::step_normals`]).
    pub fn step_normals(&mut self, cols: &NormalColumns) -> Result<TtcEstimate> {
        let m = normal_strips(&self.space, cols)?;
        self.step(&m)
    }

    /// The configuration.
    pub fn config(&self) -> &TrackerConfig {
        &self.cfg
    }

    /// The box around the confidence ellipsoid at the output level:
    /// B(mean, sqrt(chi2_{n,confidence} diag P)).
    pub fn confidence_box(&self) -> Result<crate::IntervalBox> {
        let half = self
            .cov
            .diagonal()
            .map(|v| (self.chi2_state * v.max(0.0)).sqrt());
        crate::IntervalBox::from_center(self.mean.clone(), half)
    }

    /// Start a frame: the prediction over delta, except at frame 0 (idempotent until the next
    /// update).
    pub fn begin_frame(&mut self) -> Result<()> {
        if self.predicted {
            return Ok(());
        }
        if self.frame > 0 {
            let (a, g) = transition_about(&self.cfg, self.mean.as_slice())?;
            let qw = DMatrix::from_diagonal(&DVector::from_vec(self.process_var.clone()));
            self.mean = &a * &self.mean;
            self.cov = &a * &self.cov * a.transpose() + &g * qw * g.transpose();
        }
        self.predicted = true;
        Ok(())
    }

    pub(crate) fn step(&mut self, meas: &[Measurement]) -> Result<TtcEstimate> {
        let layout = self.cfg.layout;
        let (p, o, n) = (layout.shape_dim(), layout.offset(), layout.state_dim());
        self.begin_frame()?;
        self.predicted = false;
        let m = meas.len();
        let mut consistent = true;
        if m > 0 {
            let mut c = DMatrix::zeros(m, n);
            let mut y = DVector::zeros(m);
            let eps: Vec<f64> = meas.iter().map(|t| t.2).collect();
            for (k, (row, yk, _)) in meas.iter().enumerate() {
                for i in 0..p {
                    c[(k, i)] = row[o + i];
                }
                y[k] = *yk;
            }
            let r =
                DMatrix::from_diagonal(&DVector::from_vec(matched_variances(&eps, self.matching)?));
            let nu = &y - &c * &self.mean;
            let s = &c * &self.cov * c.transpose() + &r;
            let chol = s.clone().cholesky().ok_or(Error::Singular {
                what: "innovation covariance",
            })?;
            let pct = &self.cov * c.transpose();
            let gain = chol.solve(&pct.transpose()).transpose();
            let nis = nu.dot(&chol.solve(&nu));
            consistent = nis <= chi2_quantile(m, self.confidence)?;
            self.mean += &gain * nu;
            let ikc = DMatrix::identity(n, n) - &gain * &c;
            self.cov = &ikc * &self.cov * ikc.transpose() + &gain * r * gain.transpose();
            self.cov = (&self.cov + self.cov.transpose()) * 0.5;
        }
        if self
            .mean
            .iter()
            .chain(self.cov.iter())
            .any(|v| !v.is_finite())
        {
            return Err(Error::Overflow {
                what: "Kalman filter",
            });
        }
        let half: Vec<f64> = (0..n)
            .map(|i| (self.chi2_state * self.cov[(i, i)].max(0.0)).sqrt())
            .collect();
        let tau = self.evaluator.bounds_unchecked(self.mean.as_slice(), &half);
        let det = self.cov.clone().cholesky().map_or(0.0, |ch| {
            ch.l().diagonal().iter().map(|v| v * v).product::<f64>()
        });
        let volume = unit_ball_volume(n) * self.chi2_state.powf(n as f64 / 2.0) * det.sqrt();
        let est = TtcEstimate {
            frame: self.frame,
            tau: Some(tau),
            volume,
            consistent,
        };
        self.frame += 1;
        Ok(est)
    }
}
