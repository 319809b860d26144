//! The recursive set-membership filter of SPEC 2: x(k+1) = A x + B u + G w, y = C x + v,
//! |w_i| <= eps_w_i, |v_i| <= eps_v_i. Prediction (2.20), correction (2.21).

use nalgebra::{DMatrix, DVector};

mod state_set;

pub use state_set::StateSet;

use crate::check::{finite_vector, length, nonnegative_all, shape};
use crate::sets::constrained_zonotope::filter::{self as cz_filter, CzLimits};
use crate::sets::zonotope::filter::{self as zonotope_filter, ZonoWork};
use crate::{Error, Result, Shape};

/// The system matrices and noise bounds of one step (they may change from step to step).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    /// Process noise: G, its bounds eps_w and W = G diag(eps_w), the generators of its set.
    g: DMatrix<f64>,
    eps_w: DVector<f64>,
    w: DMatrix<f64>,
    /// Measurements: C, the rows of C (as strip normals) and the bounds eps_v.
    c: DMatrix<f64>,
    rows: Vec<DVector<f64>>,
    eps_v: DVector<f64>,
    /// A^-1 when A is invertible with an accurate computed inverse (`linalg::invert`): the
    /// parallelotope time update carries its strip form as T^-1 A^-1 instead of inverting
    /// A T every step (derived from `a`; an approximation no bound relies on uncertified).
    a_inv: Option<DMatrix<f64>>,
}

impl LinearModel {
    /// Validate and build: A n x n, B n x p, G n x q, C m x n, eps_w (q) >= 0, eps_v (m) >= 0,
    /// all finite. Singular A, zero bounds and p = 0 / m = 0 are legal.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        g: DMatrix<f64>,
        c: DMatrix<f64>,
        eps_w: DVector<f64>,
        eps_v: DVector<f64>,
    ) -> Result<Self> {
        let n = a.nrows();
        if n == 0 {
            return Err(Error::Invalid("A must be a non-empty square matrix".into()));
        }
        shape(&a, n, n, "A")?;
        shape(&b, n, b.ncols(), "B")?;
        shape(&g, n, g.ncols(), "G")?;
        shape(&c, c.nrows(), n, "C")?;
        length(eps_w.len(), g.ncols(), "eps_w")?;
        length(eps_v.len(), c.nrows(), "eps_v")?;
        for (m, what) in [(&a, "A"), (&b, "B"), (&g, "G"), (&c, "C")] {
            finite_vector(m, what)?;
        }
        finite_vector(&eps_w, "eps_w")?;
        finite_vector(&eps_v, "eps_v")?;
        nonnegative_all(&eps_w, "eps_w")?;
        nonnegative_all(&eps_v, "eps_v")?;
        let mut w = g.clone();
        for (j, e) in eps_w.iter().enumerate() {
            w.column_mut(j).scale_mut(*e);
        }
        let rows = (0..c.nrows()).map(|i| c.row(i).transpose()).collect();
        let a_inv = crate::linalg::invert(&a);
        Ok(LinearModel {
            a_inv,
            a,
            b,
            g,
            eps_w,
            w,
            c,
            rows,
            eps_v,
        })
    }

    /// State dimension n.
    pub fn state_dim(&self) -> usize {
        self.a.nrows()
    }
    /// Input dimension p.
    pub fn input_dim(&self) -> usize {
        self.b.ncols()
    }
    /// Measurement dimension m.
    pub fn output_dim(&self) -> usize {
        self.c.nrows()
    }
    /// A.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// B.
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// G.
    pub fn g(&self) -> &DMatrix<f64> {
        &self.g
    }
    /// C.
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }
    /// Process-noise bounds eps_w.
    pub fn eps_w(&self) -> &DVector<f64> {
        &self.eps_w
    }
    /// Measurement-noise bounds eps_v.
    pub fn eps_v(&self) -> &DVector<f64> {
        &self.eps_v
    }
}

/// The recursive set-membership estimator (2.20)-(2.21) with boxes, parallelotopes, zonotopes
/// or constrained zonotopes (Scott et al. 2016, [`ConstrainedZonotope`]).
///
/// Guarantee: if the true initial state is in the initial set and every noise sample respects
/// its bound, the true state is in [`LinearSetFilter::set`] after every call. Cost per step
/// O(n^2 (n + q + m)) for parallelotopes, O(n (n + p + q + m)) for boxes; for constrained
/// zonotopes O(d^2 r + d^3) with r = order n generators and d = n + constraints (the lifted
/// reduction), milliseconds at n = 6 (benches/README.md).
#[derive(Debug, Clone)]
pub struct LinearSetFilter {
    model: LinearModel,
    set: StateSet,
    shape: Shape,
    /// Zonotope order: at most `order * n` generators (zonotope shapes only).
    order: usize,
    /// Most constraint rows of a constrained zonotope (that shape only).
    constraints: usize,
    passes: usize,
    step: usize,
    /// Work buffers of the zonotope kernels (not part of the filter's state).
    zwork: ZonoWork,
    /// Scratch copy of the set before an update (restored when the update fails), kept so
    /// that an update does not allocate. Not part of the filter's state.
    backup: Option<StateSet>,
}

impl PartialEq for LinearSetFilter {
    fn eq(&self, other: &Self) -> bool {
        self.model == other.model
            && self.set == other.set
            && self.shape == other.shape
            && self.order == other.order
            && self.constraints == other.constraints
            && self.passes == other.passes
            && self.step == other.step
    }
}

/// `dst = src.clone()`, reusing the buffers of `dst` when the shapes agree (no allocation).
fn copy_set(dst: &mut Option<StateSet>, src: &StateSet) {
    match (dst.as_mut(), src) {
        (Some(StateSet::Box(d)), StateSet::Box(s)) if d.dim() == s.dim() => d.copy_from_set(s),
        (Some(StateSet::Parallelotope(d)), StateSet::Parallelotope(s)) if d.dim() == s.dim() => {
            d.copy_from_set(s)
        }
        _ => *dst = Some(src.clone()),
    }
}

impl LinearSetFilter {
    /// A filter with sets of class `shape`, starting from R{initial} (the initial set converted
    /// to the class, see [`StateSet::into_shape`]). `passes >= 1` sweeps of the measurement
    /// strips per update (further passes may tighten parallelotopes and zonotopes). Zonotopes
    /// have at most [`zonotope_filter::DEFAULT_ORDER`] `* n` generators, constrained
    /// zonotopes [`cz_filter::DEFAULT_ORDER`] `* n` generators and
    /// [`cz_filter::DEFAULT_CONSTRAINTS_PER_DIM`] `* n` constraints; see [`Self::with_order`]
    /// and [`Self::with_constraints`]. Constrained zonotopes intersect each strip exactly, so
    /// further passes would change nothing: they run one sweep whatever `passes` is.
    pub fn new(model: LinearModel, initial: StateSet, shape: Shape, passes: usize) -> Result<Self> {
        let constraints = cz_filter::DEFAULT_CONSTRAINTS_PER_DIM * model.state_dim();
        Self::build(
            model,
            initial,
            shape,
            (default_order(shape), constraints),
            passes,
        )
    }

    /// [`Self::new`] with the zonotope order and the constraint budget given (a zonotope
    /// or constrained zonotope reduced to them once).
    fn build(
        model: LinearModel,
        initial: StateSet,
        shape: Shape,
        (order, constraints): (usize, usize),
        passes: usize,
    ) -> Result<Self> {
        length(initial.dim(), model.state_dim(), "initial set")?;
        if passes == 0 {
            return Err(Error::Invalid("passes must be at least 1".into()));
        }
        LinearSetFilter {
            model,
            set: initial.into_shape(shape)?,
            shape,
            order: default_order(shape),
            constraints,
            passes,
            step: 0,
            zwork: ZonoWork::default(),
            backup: None,
        }
        .with_limits(order, constraints)
    }

    /// The zonotope order (`order >= 1`): the filter's zonotopes keep at most `order * n`
    /// generators; a zonotope set with more is reduced now (containing it). The order is kept,
    /// and ignored, by the other shapes.
    pub fn with_order(self, order: usize) -> Result<Self> {
        let constraints = self.constraints;
        self.with_limits(order, constraints)
    }

    /// [`Self::with_order`] and [`Self::with_constraints`] at once (validated together).
    pub fn with_limits(mut self, order: usize, constraints: usize) -> Result<Self> {
        if order == 0 {
            return Err(Error::Invalid("zonotope order must be at least 1".into()));
        }
        if let StateSet::ConstrainedZonotope(z) = &self.set {
            let limits = CzLimits::new(z.dim(), order, constraints)?;
            self.set = StateSet::ConstrainedZonotope(cz_filter::reduce_to(z, limits)?);
        }
        self.order = order;
        self.constraints = constraints;
        if let StateSet::Zonotope(z) = &self.set {
            self.set = StateSet::Zonotope(zonotope_filter::zonotope_reduce(z.clone(), order)?);
        }
        Ok(self)
    }

    /// The constraint budget of the constrained-zonotope shape: at most `constraints` rows
    /// (0: a zonotope filter with exact strips folded in by elimination); the set is reduced
    /// now. Errors unless `order * n >= n + constraints + 1` ([`CzLimits::new`]). Kept, and
    /// ignored, by the other shapes.
    pub fn with_constraints(self, constraints: usize) -> Result<Self> {
        let order = self.order;
        self.with_limits(order, constraints)
    }

    /// The constraint budget (constrained-zonotope shape).
    pub fn constraints(&self) -> usize {
        self.constraints
    }

    /// The complexity bound of the constrained-zonotope shape.
    fn cz_limits(&self) -> Result<CzLimits> {
        CzLimits::new(self.model.state_dim(), self.order, self.constraints)
    }

    /// The zonotope order (generators per dimension).
    pub fn order(&self) -> usize {
        self.order
    }

    /// The current guaranteed set.
    pub fn set(&self) -> &StateSet {
        &self.set
    }

    /// The current model.
    pub fn model(&self) -> &LinearModel {
        &self.model
    }

    /// The shape class of the filter's sets.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// Number of measurement passes per update.
    pub fn passes(&self) -> usize {
        self.passes
    }

    /// Number of completed predictions (the step counter used in error reports).
    pub fn step_count(&self) -> usize {
        self.step
    }

    /// Restore a filter exactly (checkpointing): the model, the set, the zonotope order, the
    /// constraint budget (constrained zonotopes), passes and step counter.
    pub fn from_parts(
        model: LinearModel,
        set: StateSet,
        (order, constraints): (usize, usize),
        passes: usize,
        step: usize,
    ) -> Result<Self> {
        let shape = set.shape();
        let mut f = Self::build(model, set, shape, (order, constraints), passes)?;
        f.step = step;
        Ok(f)
    }

    /// Replace the model (time-varying systems); the state dimension must not change.
    pub fn set_model(&mut self, model: LinearModel) -> Result<()> {
        length(
            model.state_dim(),
            self.model.state_dim(),
            "model state dimension",
        )?;
        self.model = model;
        Ok(())
    }

    /// Prediction (2.20): R(k|k-1) = R{A R + B u + G diag(eps_w) B_inf}.
    pub fn predict(&mut self, u: &DVector<f64>) -> Result<()> {
        length(u.len(), self.model.input_dim(), "u")?;
        finite_vector(u, "u")?;
        let m = &self.model;
        self.set = match &mut self.set {
            StateSet::Box(b) => StateSet::Box(b.time_update(&m.a, &m.b, u, &m.w)?),
            StateSet::Parallelotope(p) => StateSet::Parallelotope(p.time_update_with(
                &m.a,
                &m.b,
                u,
                &m.w,
                m.a_inv.as_ref(),
            )?),
            StateSet::ConstrainedZonotope(z) => {
                let limits = CzLimits::new(z.dim(), self.order, self.constraints)?;
                StateSet::ConstrainedZonotope(cz_filter::time_update(
                    z, limits, &m.a, &m.b, u, &m.w,
                )?)
            }
            StateSet::Zonotope(z) => {
                // In place: `z` changes only when the whole update succeeded.
                let order = self.order;
                self.zwork.load(z);
                zonotope_filter::time_update(&mut self.zwork, order, &m.a, &m.b, u, &m.w)?;
                self.zwork.store(z)?;
                self.step += 1;
                return Ok(());
            }
        };
        self.step += 1;
        Ok(())
    }

    /// Correction (2.21): intersect with the strips |y_i - C_i x| <= eps_v_i one at a time
    /// (Theorem 2.6), `passes` sweeps. An empty intersection returns [`Error::Empty`] naming the
    /// measurement and step, and leaves the set as it was before the call.
    pub fn update(&mut self, y: &DVector<f64>) -> Result<()> {
        length(y.len(), self.model.output_dim(), "y")?;
        finite_vector(y, "y")?;
        if let StateSet::ConstrainedZonotope(z) = &self.set {
            // Transactional: the new set replaces the old only on success.
            let (rows, eps_v, step) = (&self.model.rows, &self.model.eps_v, self.step);
            let next = cz_filter::measurement_update(z, self.cz_limits()?, rows, y, eps_v)
                .map_err(|e| e.at_step(step))?;
            self.set = StateSet::ConstrainedZonotope(next);
            return Ok(());
        }
        if let StateSet::Zonotope(z) = &mut self.set {
            // Transactional by construction: `z` is written only after every strip succeeded.
            let cap = self.order * z.dim();
            let (rows, eps_v, step) = (&self.model.rows, &self.model.eps_v, self.step);
            self.zwork.load(z);
            zonotope_filter::sweep(&mut self.zwork, cap, self.passes, rows, y, eps_v)
                .map_err(|e| e.at_step(step))?;
            return self.zwork.store(z);
        }
        copy_set(&mut self.backup, &self.set);
        let result = self.sweep(y);
        if result.is_err() {
            if let Some(b) = self.backup.as_mut() {
                std::mem::swap(&mut self.set, b);
            }
        }
        result
    }

    /// The `passes` sweeps of [`Self::update`], in place.
    fn sweep(&mut self, y: &DVector<f64>) -> Result<()> {
        let work = &mut self.set;
        for pass in 0..self.passes {
            let before = if self.passes > 1 { work.volume() } else { 0.0 };
            let (rows, eps_v, step) = (&self.model.rows, &self.model.eps_v, self.step);
            match &mut *work {
                StateSet::Box(b) => {
                    for (i, row) in rows.iter().enumerate() {
                        b.intersect_slab(row, y[i], eps_v[i])
                            .map_err(|e| e.at_measurement(i).at_step(step))?;
                    }
                }
                // All strips of the pass by Theorem 2.6 with one certified rounding absorption
                // (`Parallelotope::intersect_slabs`; errors name the measurement).
                StateSet::Parallelotope(p) => p
                    .intersect_slabs(
                        rows.iter()
                            .zip(y.iter().zip(eps_v.iter()))
                            .map(|(row, (yi, ei))| (row.as_slice(), *yi, *ei)),
                    )
                    .map_err(|e| e.at_step(step))?,
                StateSet::Zonotope(_) | StateSet::ConstrainedZonotope(_) => {
                    return Err(Error::Invalid(
                        "zonotope sets are updated by their own kernels".into(),
                    ))
                }
            }
            if pass + 1 < self.passes && work.volume() >= before * (1.0 - 1e-9) {
                break;
            }
        }
        Ok(())
    }

    /// One step: predict with `u`, then update with `y`.
    pub fn step(&mut self, u: &DVector<f64>, y: &DVector<f64>) -> Result<()> {
        self.predict(u)?;
        self.update(y)
    }

    /// Run a whole sequence: row k of `inputs` (K x p) and of `outputs` (K x m) drive step k.
    /// Returns the K sets R(k|k). Stops at the first error (reported with its step).
    pub fn run(&mut self, inputs: &DMatrix<f64>, outputs: &DMatrix<f64>) -> Result<Vec<StateSet>> {
        let mut out = Vec::with_capacity(inputs.nrows());
        self.run_with(inputs, outputs, |_, s| out.push(s.clone()))?;
        Ok(out)
    }

    /// [`LinearSetFilter::run`] without collecting the sets: `visit(k, R(k|k))` is called after
    /// step k (e.g. to copy centers and generators into preallocated arrays). Stops at the
    /// first error (reported with its step); the steps before it have been visited.
    pub fn run_with(
        &mut self,
        inputs: &DMatrix<f64>,
        outputs: &DMatrix<f64>,
        mut visit: impl FnMut(usize, &StateSet),
    ) -> Result<()> {
        let k = inputs.nrows();
        shape(inputs, k, self.model.input_dim(), "inputs")?;
        shape(outputs, k, self.model.output_dim(), "outputs")?;
        finite_vector(inputs, "inputs")?;
        finite_vector(outputs, "outputs")?;
        let mut u = DVector::zeros(self.model.input_dim());
        let mut y = DVector::zeros(self.model.output_dim());
        for s in 0..k {
            u.tr_copy_from(&inputs.row(s));
            y.tr_copy_from(&outputs.row(s));
            self.step(&u, &y)?;
            visit(s, &self.set);
        }
        Ok(())
    }
}

/// The default zonotope order of a shape (ignored by boxes and parallelotopes).
fn default_order(shape: Shape) -> usize {
    match shape {
        Shape::ConstrainedZonotope => cz_filter::DEFAULT_ORDER,
        _ => zonotope_filter::DEFAULT_ORDER,
    }
}
