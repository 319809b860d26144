//! The guaranteed contour tracker (SPEC 7.2-7.3): the recursive set filter (2.20)-(2.21) with
//! box or parallelotope sets on the contour models of [`super::model`], contour-point
//! measurements (6.9), and Theorem 6.1 on B{P(k|k)} (Lemma 6.1) at every frame.
//!
//! Frame 0 is a correction of the prior set only; every later frame is a prediction over delta
//! (with the model linearized about the current center) followed by the correction. An empty
//! intersection is not an error: it is the model-validation event of the method ("model
//! invalidated at frame k", [`ContourTracker::invalidated_at`]); the tracker then keeps its last
//! consistent set and reports every later frame as inconsistent.

use nalgebra::{DMatrix, DVector};

use super::model::{scalar_transition, state_matrices, MotionModel, StateLayout};
use super::remainder::{approach_step, ModelError};
use super::shape_space::{ShapeSpace, SHAPE_DIM};
use super::tau::{TauBounds, TauEvaluator};
use crate::check::{finite_scalar, nonnegative};
use crate::lp::{next_down, next_up};
use crate::{Error, IntervalBox, Result, Shape, StateSet};

/// Configuration of a tracker.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerConfig {
    /// 12- or 8-state.
    pub layout: StateLayout,
    /// Random walk or uniform approach.
    pub model: MotionModel,
    /// How the linearization error of the uniform-approach model is accounted for: bounded at
    /// every step under stated physical bounds (the guaranteed mode, the default) or left to
    /// `eps_w` (the plain model). The random walk (6.12) is exact: no remainder either way.
    pub model_error: ModelError,
    /// Sampling period (s), > 0.
    pub delta: f64,
    /// Bounds on the acceleration noise of each shape component (length p). In the guaranteed
    /// mode: the bounded deviation from a uniform approach per period (0 for an exact uniform
    /// approach; see [`super::remainder`]); in the plain model it must also cover the
    /// linearization error.
    pub eps_w: Vec<f64>,
    /// Bound on each coordinate of a measured contour point (image units).
    pub eps_v: f64,
    /// Boxes or parallelotopes.
    pub shape: Shape,
    /// Center of the prior set at frame 0 (length 2p).
    pub initial_center: Vec<f64>,
    /// Half-widths of the prior box at frame 0 (length 2p).
    pub initial_half_widths: Vec<f64>,
}

/// What a frame yields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TtcEstimate {
    /// Frame index (0-based).
    pub frame: usize,
    /// Theorem 6.1 on B{set}; `None` once the model has been invalidated.
    pub tau: Option<TauBounds>,
    /// Volume of the set (0 once invalidated).
    pub volume: f64,
    /// False from the frame whose measurements emptied the set on.
    pub consistent: bool,
}

/// The tracker.
#[derive(Debug, Clone)]
pub struct ContourTracker {
    space: ShapeSpace,
    cfg: TrackerConfig,
    set: StateSet,
    frame: usize,
    predicted: bool,
    invalidated_at: Option<usize>,
    evaluator: TauEvaluator,
    /// Guaranteed mode: the enclosure of the true tau at the current frame implied by the stated
    /// bounds and every earlier frame (tau(k) = tau(k-1) - delta in the model class).
    tau_known: Option<(f64, f64)>,
}

/// The area form of a layout (the 8-state drops the translation rows and columns).
pub(crate) fn layout_area_form(space: &ShapeSpace, layout: StateLayout) -> DMatrix<f64> {
    let o = layout.offset();
    let p = layout.shape_dim();
    space.area_form().view((o, o), (p, p)).clone_owned()
}

/// Validate a configuration against its layout.
pub(crate) fn validate_config(cfg: &TrackerConfig) -> Result<()> {
    cfg.model.validate()?;
    let p = cfg.layout.shape_dim();
    if !(cfg.delta.is_finite() && cfg.delta > 0.0) {
        return Err(Error::Invalid(format!(
            "delta must be finite and positive, got {}",
            cfg.delta
        )));
    }
    crate::check::length(cfg.eps_w.len(), p, "eps_w")?;
    crate::check::length(cfg.initial_center.len(), 2 * p, "initial center")?;
    crate::check::length(cfg.initial_half_widths.len(), 2 * p, "initial half-widths")?;
    for v in &cfg.eps_w {
        finite_scalar(*v, "eps_w")?;
        nonnegative(*v, "eps_w")?;
    }
    finite_scalar(cfg.eps_v, "eps_v")?;
    nonnegative(cfg.eps_v, "eps_v")?;
    if let ModelError::Bounded(b) = &cfg.model_error {
        b.validate(cfg.delta)?;
    }
    Ok(())
}

impl ContourTracker {
    /// A tracker of the contour of `space` (whose template is the contour at t = 0).
    pub fn new(space: ShapeSpace, cfg: TrackerConfig) -> Result<Self> {
        validate_config(&cfg)?;
        let prior = IntervalBox::from_center(
            DVector::from_vec(cfg.initial_center.clone()),
            DVector::from_vec(cfg.initial_half_widths.clone()),
        )?;
        if matches!(cfg.shape, Shape::Zonotope | Shape::ConstrainedZonotope) {
            return Err(cfg.shape.unsupported("ContourTracker"));
        }
        let set = StateSet::Box(prior).into_shape(cfg.shape)?;
        let evaluator = TauEvaluator::new(&layout_area_form(&space, cfg.layout))?;
        let tau_known = match (cfg.model, &cfg.model_error) {
            (MotionModel::UniformApproach { .. }, ModelError::Bounded(b)) => {
                Some((b.tau0_range.0.max(b.min_tau), b.tau0_range.1))
            }
            _ => None,
        };
        Ok(ContourTracker {
            space,
            cfg,
            set,
            frame: 0,
            predicted: false,
            invalidated_at: None,
            evaluator,
            tau_known,
        })
    }

    /// The shape space.
    pub fn shape_space(&self) -> &ShapeSpace {
        &self.space
    }
    /// The configuration.
    pub fn config(&self) -> &TrackerConfig {
        &self.cfg
    }
    /// The current set: R(k|k) after a frame, R(k|k-1) between [`Self::begin_frame`] and the
    /// update; the last consistent set once invalidated.
    pub fn set(&self) -> &StateSet {
        &self.set
    }
    /// Frames processed so far.
    pub fn frame_count(&self) -> usize {
        self.frame
    }
    /// The frame at which the feasible set became empty, if it did.
    pub fn invalidated_at(&self) -> Option<usize> {
        self.invalidated_at
    }

    /// Full Q and Q_dot of the current center.
    pub fn center_shape(&self) -> ([f64; SHAPE_DIM], [f64; SHAPE_DIM]) {
        let c = self.set.center();
        // The set's dimension is the layout's, so the expansion cannot fail.
        self.cfg
            .layout
            .expand(c.as_slice())
            .unwrap_or(([0.0; SHAPE_DIM], [0.0; SHAPE_DIM]))
    }

    /// The transition (A, G) of the next prediction, linearized about the current center.
    pub fn transition(&self) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        transition_about(&self.cfg, self.set.center().as_slice())
    }

    /// The linear prediction model (A, drift, W) of the next period from the current set: in the
    /// guaranteed mode of the uniform approach [`approach_step`] (A at the set's rate estimate,
    /// W with the bounded remainder; `None` when the set contradicts the stated bounds),
    /// otherwise the plain linearization about the center with W = G diag(eps_w).
    #[allow(clippy::type_complexity)]
    pub fn prediction_model(
        &mut self,
    ) -> Result<Option<(DMatrix<f64>, DVector<f64>, DMatrix<f64>)>> {
        if let (Some((lo, hi)), ModelError::Bounded(b)) = (self.tau_known, &self.cfg.model_error) {
            // rho = 1 / tau with tau in [max(lo, min_tau), hi], rounded outward.
            let t_lo = lo.max(b.min_tau);
            let known = (
                if hi.is_infinite() {
                    0.0
                } else {
                    (1.0 / hi) * (1.0 - 4.0 * f64::EPSILON)
                },
                (1.0 / t_lo) * (1.0 + 4.0 * f64::EPSILON),
            );
            let bb = self.set.bounding_box();
            let step = approach_step(
                self.cfg.layout,
                self.cfg.delta,
                &self.cfg.eps_w,
                known,
                &mut self.evaluator,
                bb.center().as_slice(),
                bb.half_widths().as_slice(),
            )?;
            let d = self.cfg.delta;
            // tau decreases by exactly delta: the range shifted, rounded outward.
            self.tau_known = Some((next_down(lo - d), next_up(hi - d)));
            return Ok(step.map(|s| (s.a, s.drift, s.w)));
        }
        let (a, g) = self.transition()?;
        let mut w = g;
        for (j, e) in self.cfg.eps_w.iter().enumerate() {
            w.column_mut(j).scale_mut(*e);
        }
        let n = a.nrows();
        Ok(Some((a, DVector::zeros(n), w)))
    }

    /// Start a frame: the prediction (2.20) over delta, except at frame 0. Idempotent until the
    /// next update. No-op once invalidated.
    pub fn begin_frame(&mut self) -> Result<()> {
        if self.predicted || self.invalidated_at.is_some() {
            return Ok(());
        }
        if self.frame > 0 {
            let Some((a, drift, w)) = self.prediction_model()? else {
                // The set's rate range misses the stated one: the data contradict the model
                // class or the stated bounds (an explicit inconsistency).
                self.invalidated_at = Some(self.frame);
                return Ok(());
            };
            let n = a.nrows();
            let (b0, u0) = (
                DMatrix::from_column_slice(n, 1, drift.as_slice()),
                DVector::from_element(1, 1.0),
            );
            self.set = match &self.set {
                StateSet::Box(b) => StateSet::Box(b.time_update(&a, &b0, &u0, &w)?),
                StateSet::Parallelotope(p) => {
                    StateSet::Parallelotope(p.time_update(&a, &b0, &u0, &w)?)
                }
                StateSet::Zonotope(_) | StateSet::ConstrainedZonotope(_) => {
                    return Err(Shape::Zonotope.unsupported("ContourTracker"))
                }
            };
        }
        self.predicted = true;
        Ok(())
    }

    /// One frame of contour points (6.9): the point `(xs[k], ys[k])` is the curve at parameter
    /// `params[k]`, each coordinate within `eps_v`. Returns the frame's estimate.
    pub fn step_points(&mut self, xs: &[f64], ys: &[f64], params: &[f64]) -> Result<TtcEstimate> {
        let strips = point_strips(&self.space, xs, ys, params, self.cfg.eps_v)?;
        self.step_strips(&strips)
    }

    /// One frame of normal-displacement measurements (the image stage, [`NormalColumns`]).
    pub fn step_normals(&mut self, cols: &NormalColumns) -> Result<TtcEstimate> {
        let strips = normal_strips(&self.space, cols)?;
        self.step_strips(&strips)
    }

    /// Predict (if not yet done) and intersect with the strips |row . Q - y| <= e.
    fn step_strips(&mut self, strips: &[Measurement]) -> Result<TtcEstimate> {
        if self.invalidated_at.is_none() {
            self.begin_frame()?;
        }
        if self.invalidated_at.is_some() {
            self.predicted = false;
            self.frame += 1;
            return Ok(self.invalid_estimate());
        }
        let outcome = self.intersected(strips);
        self.predicted = false;
        match outcome {
            Ok(work) => {
                self.set = work;
                let mut est = self.estimate();
                if let (Some(tb), Some(known)) = (est.tau.as_mut(), self.tau_known) {
                    // Guaranteed mode: tau also lies in what the earlier frames imply; an empty
                    // intersection contradicts the model class or the stated bounds.
                    let floor = match &self.cfg.model_error {
                        ModelError::Bounded(b) => b.min_tau,
                        ModelError::None => f64::NEG_INFINITY,
                    };
                    let (lo, hi) = (tb.min.max(known.0).max(floor), tb.max.min(known.1));
                    if lo.is_nan() || hi.is_nan() || lo > hi {
                        self.invalidated_at = Some(self.frame);
                        self.frame += 1;
                        return Ok(self.invalid_estimate());
                    }
                    self.tau_known = Some((lo, hi));
                    (tb.min, tb.max) = (lo, hi);
                }
                self.frame += 1;
                Ok(est)
            }
            Err(Error::Empty { .. }) => {
                self.invalidated_at = Some(self.frame);
                self.frame += 1;
                Ok(self.invalid_estimate())
            }
            Err(e) => Err(e),
        }
    }

    /// The current set intersected with the strips |row . Q - y| <= e (errors tagged with the
    /// measurement index and the frame; an empty intersection is `Error::Empty`).
    fn intersected(&self, strips: &[Measurement]) -> Result<StateSet> {
        let layout = self.cfg.layout;
        let (p, o) = (layout.shape_dim(), layout.offset());
        let mut work = self.set.clone();
        let mut d = DVector::zeros(layout.state_dim());
        for (idx, (row, y, e)) in strips.iter().enumerate() {
            for i in 0..p {
                d[i] = row[o + i];
            }
            let r = match &mut work {
                StateSet::Box(b) => b.intersect_slab(&d, *y, *e),
                StateSet::Parallelotope(q) => q.intersect_slab(&d, *y, *e),
                StateSet::Zonotope(_) | StateSet::ConstrainedZonotope(_) => {
                    Err(Shape::Zonotope.unsupported("ContourTracker"))
                }
            };
            r.map_err(|err| err.at_measurement(idx).at_step(self.frame))?;
        }
        Ok(work)
    }

    /// Within a frame (after [`Self::begin_frame`]): narrow the predicted set with normal
    /// measurements before the update (sound: the truth satisfies them). Returns false, leaving
    /// the set unchanged, when the intersection is empty (the update then reports it).
    pub fn narrow(&mut self, cols: &NormalColumns) -> Result<bool> {
        if self.invalidated_at.is_some() || !self.predicted {
            return Ok(false);
        }
        match self.intersected(&normal_strips(&self.space, cols)?) {
            Ok(set) => {
                self.set = set;
                Ok(true)
            }
            Err(Error::Empty { .. }) => Ok(false),
            Err(e) => Err(e),
        }
    }

    fn invalid_estimate(&self) -> TtcEstimate {
        TtcEstimate {
            frame: self.frame - 1,
            tau: None,
            volume: 0.0,
            consistent: false,
        }
    }

    /// Theorem 6.1 on the bounding box of the current set (frame index: the current frame); in
    /// the guaranteed mode intersected with the enclosure of tau the earlier frames and the
    /// stated bounds imply (sound in the model class: tau decreases by delta per period).
    pub fn estimate(&mut self) -> TtcEstimate {
        if self.invalidated_at.is_some() {
            return TtcEstimate {
                frame: self.frame,
                tau: None,
                volume: 0.0,
                consistent: false,
            };
        }
        let bb = self.set.bounding_box();
        let mut tau = self
            .evaluator
            .bounds_unchecked(bb.center().as_slice(), bb.half_widths().as_slice());
        if let Some((lo, hi)) = self.tau_known {
            tau.min = tau.min.max(lo);
            tau.max = tau.max.min(hi);
        }
        TtcEstimate {
            frame: self.frame,
            tau: Some(tau),
            volume: self.set.volume(),
            consistent: true,
        }
    }
}

/// The transition (A, G) of `cfg` linearized about the state `center` (layout of `cfg`).
pub(crate) fn transition_about(
    cfg: &TrackerConfig,
    center: &[f64],
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let (s, s_dot) = match cfg.model {
        MotionModel::RandomWalk => (1.0, 0.0),
        MotionModel::UniformApproach { .. } => {
            let (q, qd) = cfg.layout.expand(center)?;
            ShapeSpace::scale_and_rate(&q, &qd).ok_or_else(|| {
                Error::Invalid(
                    "the center estimate has a non-positive area ratio (degenerate shape): \
                     the uniform-approach model cannot be linearized there"
                        .into(),
                )
            })?
        }
    };
    let t = scalar_transition(cfg.model, cfg.delta, s, s_dot)?;
    Ok(state_matrices(cfg.layout, &t))
}

/// The default prior of a layout: center at the template Q0 with rates (0, 0, r, r, 0, 0),
/// r = 1 / tau0_guess (0 for the random walk).
pub fn default_initial_center(layout: StateLayout, model: MotionModel) -> Vec<f64> {
    let r = match model {
        MotionModel::UniformApproach { tau0_guess } => 1.0 / tau0_guess,
        MotionModel::RandomWalk => 0.0,
    };
    let q0 = [0.0, 0.0, 1.0, 1.0, 0.0, 0.0];
    let qd0 = [0.0, 0.0, r, r, 0.0, 0.0];
    let o = layout.offset();
    q0[o..].iter().chain(qd0[o..].iter()).cloned().collect()
}

/// Default prior half-width of the translation `Q1, Q2` (image units).
pub const DEFAULT_TRANSLATION_HALF_WIDTH: f64 = 2.0;
/// Default prior half-width of the linear part `Q3..Q6` and of its rates (per second).
pub const DEFAULT_LINEAR_HALF_WIDTH: f64 = 0.05;

/// The default prior half-widths of a layout (length 2p), beside [`default_initial_center`]:
/// translation `+-DEFAULT_TRANSLATION_HALF_WIDTH`, linear part `+-DEFAULT_LINEAR_HALF_WIDTH`;
/// rates: translation `+-(radius / 2)` per second, with `radius` the largest distance of the
/// template control points `(x, y)` to the reference point of `space`, linear part
/// `+-DEFAULT_LINEAR_HALF_WIDTH` per second. A modelling default, not a guarantee: the
/// tracker's sets contain the truth only if this prior does.
pub fn default_initial_half_widths(
    space: &ShapeSpace,
    x: &[f64],
    y: &[f64],
    layout: StateLayout,
) -> Vec<f64> {
    let (cx, cy) = space.reference();
    let radius = x
        .iter()
        .zip(y)
        .map(|(a, b)| (a - cx).hypot(b - cy))
        .fold(0.0, f64::max);
    let (t, l) = (DEFAULT_TRANSLATION_HALF_WIDTH, DEFAULT_LINEAR_HALF_WIDTH);
    let qw = [t, t, l, l, l, l];
    let rw = [radius / 2.0, radius / 2.0, l, l, l, l];
    let o = layout.offset();
    qw[o..].iter().chain(rw[o..].iter()).cloned().collect()
}

/// One scalar measurement |row . Q - y| <= e (row over the full Q).
pub(crate) type Measurement = ([f64; SHAPE_DIM], f64, f64);

/// The 2l measurements of contour points at known parameters (6.9).
pub(crate) fn point_strips(
    space: &ShapeSpace,
    xs: &[f64],
    ys: &[f64],
    params: &[f64],
    eps_v: f64,
) -> Result<Vec<Measurement>> {
    let l = params.len();
    crate::check::length(xs.len(), l, "point x coordinates")?;
    crate::check::length(ys.len(), l, "point y coordinates")?;
    for (what, v) in [("points", xs), ("points", ys), ("params", params)] {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(Error::NonFinite { what });
        }
    }
    let (cx, cy) = space.reference();
    let mut strips = Vec::with_capacity(2 * l);
    for k in 0..l {
        let (rx, ry) = space.point_rows(params[k]);
        strips.push((rx, xs[k] - cx, eps_v));
        strips.push((ry, ys[k] - cy, eps_v));
    }
    Ok(strips)
}

/// Normal-displacement measurements of one frame: at parameter `params[k]` the point
/// `(x[k], y[k])` on the line through the predicted point along the unit normal
/// `(nx[k], ny[k])` satisfies |n . (point - curve(u_k))| <= bounds[k].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NormalColumns {
    /// Point x coordinates.
    pub x: Vec<f64>,
    /// Point y coordinates.
    pub y: Vec<f64>,
    /// Normal x components.
    pub nx: Vec<f64>,
    /// Normal y components.
    pub ny: Vec<f64>,
    /// Curve parameters.
    pub params: Vec<f64>,
    /// Half-widths (>= 0).
    pub bounds: Vec<f64>,
}

impl NormalColumns {
    /// Append one measurement.
    pub fn push(&mut self, x: f64, y: f64, n: (f64, f64), param: f64, bound: f64) {
        self.x.push(x);
        self.y.push(y);
        self.nx.push(n.0);
        self.ny.push(n.1);
        self.params.push(param);
        self.bounds.push(bound);
    }
}

/// The l normal-displacement measurements n_k . z_k = n_k . curve(u_k) +- bounds[k].
pub(crate) fn normal_strips(space: &ShapeSpace, c: &NormalColumns) -> Result<Vec<Measurement>> {
    let l = c.params.len();
    for (v, what) in [
        (&c.x, "x"),
        (&c.y, "y"),
        (&c.nx, "nx"),
        (&c.ny, "ny"),
        (&c.bounds, "bounds"),
        (&c.params, "params"),
    ] {
        crate::check::length(v.len(), l, what)?;
        if v.iter().any(|x| !x.is_finite()) {
            return Err(Error::NonFinite { what });
        }
    }
    if c.bounds.iter().any(|b| *b < 0.0) {
        return Err(Error::Negative { what: "bounds" });
    }
    let (cx, cy) = space.reference();
    let mut strips = Vec::with_capacity(l);
    for k in 0..l {
        let (rx, ry) = space.point_rows(c.params[k]);
        let mut row = [0.0; SHAPE_DIM];
        for i in 0..SHAPE_DIM {
            row[i] = c.nx[k] * rx[i] + c.ny[k] * ry[i];
        }
        let y = c.nx[k] * (c.x[k] - cx) + c.ny[k] * (c.y[k] - cy);
        strips.push((row, y, c.bounds[k]));
    }
    Ok(strips)
}
