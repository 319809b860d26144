//! Python class for the recursive set-membership filter.

use numpy::ndarray::{Array2, Array3};
use numpy::{PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use smest_core::nalgebra::{DMatrix, DVector};
use smest_core::{Error, LinearModel, LinearSetFilter, Shape, StateSet};

use crate::args::{flag, positive_count, shape_name, FilterShapeArg, Matrix, Vector};
use crate::constrained_zonotope::PyConstrainedZonotope;
use crate::convert::{mat_out, reduce_by, vec_out, Array1Out, Array2Out, Reduced};
use crate::errors::{detached, guarded};
use crate::exceptions::ShapeError;
use crate::getters::pymethods_with_getters;
use crate::sets::{PyBox, PyParallelotope, PyZonotope};

pub fn set_to_py(py: Python<'_>, s: &StateSet) -> PyResult<Py<PyAny>> {
    Ok(match s {
        StateSet::Box(b) => Py::new(py, PyBox { inner: b.clone() })?.into_any(),
        StateSet::Parallelotope(p) => Py::new(py, PyParallelotope { inner: p.clone() })?.into_any(),
        StateSet::Zonotope(z) => Py::new(py, PyZonotope { inner: z.clone() })?.into_any(),
        StateSet::ConstrainedZonotope(z) => {
            Py::new(py, PyConstrainedZonotope { inner: z.clone() })?.into_any()
        }
    })
}

pub(crate) fn set_from_py(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<StateSet> {
    if let Ok(b) = obj.cast::<PyBox>() {
        return Ok(StateSet::Box(b.get().inner.clone()));
    }
    if let Ok(p) = obj.cast::<PyParallelotope>() {
        return Ok(StateSet::Parallelotope(p.get().inner.clone()));
    }
    if let Ok(z) = obj.cast::<PyZonotope>() {
        return Ok(StateSet::Zonotope(z.get().inner.clone()));
    }
    if let Ok(z) = obj.cast::<PyConstrainedZonotope>() {
        return Ok(StateSet::ConstrainedZonotope(z.get().inner.clone()));
    }
    Err(ShapeError::new_err(
        py,
        "initial: expected a Box, a Parallelotope, a Zonotope or a ConstrainedZonotope",
    ))
}

/// Optional B: None means no input (n x 0).
fn b_arg(b: Option<&Matrix<'_>>, n: usize) -> PyResult<DMatrix<f64>> {
    match b {
        Some(b) => b.get("B", Some(n), None),
        None => Ok(DMatrix::zeros(n, 0)),
    }
}

/// The model arguments as given: A, B (None: no input), G, C, eps_w, eps_v.
pub(crate) type RawModel<'py> = (
    Matrix<'py>,
    Option<Matrix<'py>>,
    Matrix<'py>,
    Matrix<'py>,
    Vector<'py>,
    Vector<'py>,
);

/// The model arrays of the constructor, checked against each other (A square and
/// non-empty, B n x p or None, G n x q, C m x n, eps_w (q,), eps_v (m,)); `build` makes the
/// core model (which checks the bounds).
pub(crate) struct ModelArgs {
    /// A, B, G, C, eps_w, eps_v.
    parts: ModelParts,
}

type ModelParts = (
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DVector<f64>,
    DVector<f64>,
);

impl ModelArgs {
    /// The model arrays (A, B, G, C, eps_w, eps_v), then the initial set (of dimension n), in
    /// this order.
    pub(crate) fn parse(
        py: Python<'_>,
        (a, b, g, c, eps_w, eps_v): RawModel<'_>,
        initial: &Bound<'_, PyAny>,
    ) -> PyResult<(Self, StateSet)> {
        let a = a.get("A", None, None)?;
        let n = a.nrows();
        if n == 0 || a.ncols() != n {
            return Err(ShapeError::new_err(
                py,
                format!(
                    "A: expected a non-empty square matrix, got ({}, {})",
                    a.nrows(),
                    a.ncols()
                ),
            ));
        }
        let b = b_arg(b.as_ref(), n)?;
        let g = g.get("G", Some(n), None)?;
        let c = c.get("C", None, Some(n))?;
        let eps_w = eps_w.get("eps_w", Some(g.ncols()))?;
        let eps_v = eps_v.get("eps_v", Some(c.nrows()))?;
        let initial = set_from_py(py, initial)?;
        if initial.dim() != n {
            return Err(ShapeError::new_err(
                py,
                format!("initial: expected dimension {n}, got {}", initial.dim()),
            ));
        }
        let parts = (a, b, g, c, eps_w, eps_v);
        Ok((ModelArgs { parts }, initial))
    }

    /// The number of outputs m.
    pub(crate) fn outputs(&self) -> usize {
        self.parts.3.nrows()
    }

    /// The number of inputs p.
    pub(crate) fn inputs(&self) -> usize {
        self.parts.1.ncols()
    }

    /// The core model.
    pub(crate) fn build(self, py: Python<'_>) -> PyResult<LinearModel> {
        let (a, b, g, c, eps_w, eps_v) = self.parts;
        guarded(py, || LinearModel::new(a, b, g, c, eps_w, eps_v))
    }
}

/// The converted argument if it was given, else the model's current value.
fn given<T: Clone>(arg: Option<PyResult<T>>, current: &T) -> PyResult<T> {
    arg.unwrap_or_else(|| Ok(current.clone()))
}

/// The input u (None: only if the model has no input).
fn input_arg(py: Python<'_>, u: Option<Vector<'_>>, p: usize) -> PyResult<DVector<f64>> {
    match u {
        Some(u) => u.get("u", Some(p)),
        None if p == 0 => Ok(DVector::zeros(0)),
        None => Err(ShapeError::new_err(
            py,
            format!("u: the model has {p} inputs; pass u"),
        )),
    }
}

/// The inputs U of a run of `k` steps (None: only if the model has no input).
pub(crate) fn inputs_arg(
    py: Python<'_>,
    u: Option<Matrix<'_>>,
    k: usize,
    p: usize,
) -> PyResult<DMatrix<f64>> {
    match u {
        Some(u) => u.get("U", Some(k), Some(p)),
        None if p == 0 => Ok(DMatrix::zeros(k, 0)),
        None => Err(ShapeError::new_err(
            py,
            format!("U: the model has {p} inputs; pass U"),
        )),
    }
}

/// LinearSetFilter(A, B, G, C, eps_w, eps_v, initial, shape="parallelotope", passes=1, order=None,
/// constraints=None)
///
/// The recursive set-membership estimator of SPEC 2 for x(k+1) = A x + B u + G w,
/// y = C x + v, |w_i| <= eps_w[i], |v_i| <= eps_v[i]: prediction (2.20) and correction (2.21)
/// with boxes (Proposition 2.1, Theorem 2.6 box variant), parallelotopes (Theorem 2.5 /
/// Theorem 3.1, Theorem 2.6) or zonotopes with at most `order * n` generators (exact image
/// plus noise generators, reduction into a parallelotope part by Theorem 2.5; each strip by
/// Theorem 2.6 generalised to zonotopes: see smest_core::sets::zonotope::filter), or
/// constrained zonotopes (shape="constrained_zonotope", Scott et al. 2016: exact time update
/// and exact strip intersections, then at most `order * n` generators and `constraints` rows
/// by constraint elimination and a lifted reduction; its `bounding_box()` is a certified LP
/// hull). `order` (default 3 for zonotopes, 32 for constrained zonotopes) is used by those two
/// shapes only; `constraints` (default 12 n) by the constrained zonotope only.
///
/// Guarantee: if the initial state is in `initial` and every noise sample respects its bound,
/// the true state is in `.set` after every call. B may be None (no input). Matrices may change
/// from step to step (keyword arguments of predict / update replace the model's from then on).
/// Cost per step O(n^2 (n + q + m)) for parallelotopes, O(n (n + q + m)) for boxes.
#[pyclass(module = "smest._core", name = "LinearSetFilter")]
pub struct PyLinearSetFilter {
    inner: LinearSetFilter,
}

impl PyLinearSetFilter {
    /// The model with A, B, G and eps_w replaced where given (None: none is given).
    fn with_dynamics(
        &self,
        py: Python<'_>,
        (a, b, g, eps_w): (
            Option<Matrix<'_>>,
            Option<Matrix<'_>>,
            Option<Matrix<'_>>,
            Option<Vector<'_>>,
        ),
    ) -> PyResult<Option<LinearModel>> {
        if a.is_none() && b.is_none() && g.is_none() && eps_w.is_none() {
            return Ok(None);
        }
        let m = self.inner.model();
        let n = m.state_dim();
        let a = given(a.map(|x| x.get("A", Some(n), Some(n))), m.a())?;
        let b = given(b.map(|x| b_arg(Some(&x), n)), m.b())?;
        let g = given(g.map(|x| x.get("G", Some(n), None)), m.g())?;
        let eps_w = given(eps_w.map(|x| x.get("eps_w", Some(g.ncols()))), m.eps_w())?;
        let (c, eps_v) = (m.c().clone(), m.eps_v().clone());
        guarded(py, || LinearModel::new(a, b, g, c, eps_w, eps_v)).map(Some)
    }

    /// The model with C and eps_v replaced where given (None: none is given).
    fn with_output(
        &self,
        py: Python<'_>,
        c: Option<Matrix<'_>>,
        eps_v: Option<Vector<'_>>,
    ) -> PyResult<Option<LinearModel>> {
        if c.is_none() && eps_v.is_none() {
            return Ok(None);
        }
        let m = self.inner.model();
        let c = given(c.map(|x| x.get("C", None, Some(m.state_dim()))), m.c())?;
        let eps_v = given(eps_v.map(|x| x.get("eps_v", Some(c.nrows()))), m.eps_v())?;
        let (a, b, g, eps_w) = (
            m.a().clone(),
            m.b().clone(),
            m.g().clone(),
            m.eps_w().clone(),
        );
        guarded(py, || LinearModel::new(a, b, g, c, eps_w, eps_v)).map(Some)
    }

    /// Run `f` on the filter; an empty set becomes `False` unless `raise_on_empty`.
    fn apply(
        &mut self,
        py: Python<'_>,
        raise_on_empty: bool,
        f: impl FnOnce(&mut LinearSetFilter) -> smest_core::Result<()> + Send,
    ) -> PyResult<bool> {
        let inner = &mut self.inner;
        detached(py, || match f(inner) {
            Err(Error::Empty { .. }) if !raise_on_empty => Ok(false),
            Err(e) => Err(e),
            Ok(()) => Ok(true),
        })
    }
}

pymethods_with_getters! {
    PyLinearSetFilter;
    getters {
        /// The current guaranteed set (Box, Parallelotope or Zonotope).
        set(s, py: 'py) -> PyResult<Py<PyAny>> { set_to_py(py, s.inner.set()) }
        /// Centre of the current set (the nominal estimate), shape (n,).
        center(s, py: 'py) -> Array1Out<'py> { vec_out(py, s.inner.set().center()) }
        /// "box", "parallelotope" or "zonotope".
        shape(s) -> &'static str { shape_name(s.inner.set().shape()) }
        /// Zonotope order: at most order * n generators (zonotope shapes; kept by the others).
        order(s) -> usize { s.inner.order() }
        /// Most constraint rows (constrained_zonotope shape; kept by the others).
        constraints(s) -> usize { s.inner.constraints() }
        /// Measurement passes per update.
        passes(s) -> usize { s.inner.passes() }
        /// Number of predictions made so far.
        steps(s) -> usize { s.inner.step_count() }
        /// State dimension n.
        dim(s) -> usize { s.inner.model().state_dim() }
        /// The current A.
        a_matrix as A(s, py: 'py) -> Array2Out<'py> { mat_out(py, s.inner.model().a()) }
        /// The current B (n x p).
        b_matrix as B(s, py: 'py) -> Array2Out<'py> { mat_out(py, s.inner.model().b()) }
        /// The current G (n x q).
        g_matrix as G(s, py: 'py) -> Array2Out<'py> { mat_out(py, s.inner.model().g()) }
        /// The current C (m x n).
        c_matrix as C(s, py: 'py) -> Array2Out<'py> { mat_out(py, s.inner.model().c()) }
        /// The current process-noise bounds eps_w.
        eps_w(s, py: 'py) -> Array1Out<'py> { vec_out(py, s.inner.model().eps_w()) }
        /// The current measurement-noise bounds eps_v.
        eps_v(s, py: 'py) -> Array1Out<'py> { vec_out(py, s.inner.model().eps_v()) }
    }

    #[new]
    #[pyo3(signature = (A, B, G, C, eps_w, eps_v, initial, shape=None, passes=None, order=None, constraints=None))]
    #[allow(clippy::too_many_arguments, non_snake_case)]
    fn new(
        py: Python<'_>,
        A: Matrix<'_>,
        B: Option<Matrix<'_>>,
        G: Matrix<'_>,
        C: Matrix<'_>,
        eps_w: Vector<'_>,
        eps_v: Vector<'_>,
        initial: &Bound<'_, PyAny>,
        shape: Option<FilterShapeArg>,
        passes: Option<&Bound<'_, PyAny>>,
        order: Option<&Bound<'_, PyAny>>,
        constraints: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let shape = shape.map_or(Shape::Parallelotope, |s| s.0);
        let passes = positive_count(passes, "passes", 1)?;
        let order = positive_count(order, "order", 0)?;
        let constraints = positive_count(constraints, "constraints", 0)?;
        let (model, initial) = ModelArgs::parse(py, (A, B, G, C, eps_w, eps_v), initial)?;
        let model = model.build(py)?;
        let inner = guarded(py, || {
            // 0: the core's default for the shape.
            let f = LinearSetFilter::new(model, initial, shape, passes)?;
            let order = if order == 0 { f.order() } else { order };
            let constraints = if constraints == 0 { f.constraints() } else { constraints };
            f.with_limits(order, constraints)
        })?;
        Ok(PyLinearSetFilter { inner })
    }

    /// predict(u=None, *, A=None, B=None, G=None, eps_w=None): the prediction (2.20).
    /// Given matrices replace the model's from this step on.
    #[pyo3(signature = (u=None, *, A=None, B=None, G=None, eps_w=None))]
    #[allow(non_snake_case)]
    fn predict(
        &mut self,
        py: Python<'_>,
        u: Option<Vector<'_>>,
        A: Option<Matrix<'_>>,
        B: Option<Matrix<'_>>,
        G: Option<Matrix<'_>>,
        eps_w: Option<Vector<'_>>,
    ) -> PyResult<()> {
        // Validate everything before changing the model: a failed call changes nothing.
        let model = self.with_dynamics(py, (A, B, G, eps_w))?;
        let p = model
            .as_ref()
            .map_or(self.inner.model().input_dim(), |m| m.input_dim());
        let u = input_arg(py, u, p)?;
        if let Some(m) = model {
            guarded(py, || self.inner.set_model(m))?;
        }
        self.apply(py, true, move |f| f.predict(&u)).map(|_| ())
    }

    /// update(y, *, C=None, eps_v=None, raise_on_empty=True) -> bool: the correction (2.21),
    /// one strip per scalar measurement (Theorem 2.6), `passes` sweeps. If the data empty the
    /// set, raises EmptySetError (with .measurement and .step) or, with raise_on_empty=False,
    /// returns False; the set is then left as it was.
    #[pyo3(signature = (y, *, C=None, eps_v=None, raise_on_empty=None))]
    #[allow(non_snake_case)]
    fn update(
        &mut self,
        py: Python<'_>,
        y: Vector<'_>,
        C: Option<Matrix<'_>>,
        eps_v: Option<Vector<'_>>,
        raise_on_empty: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        let raise_on_empty = flag(raise_on_empty, "raise_on_empty", true)?;
        let model = self.with_output(py, C, eps_v)?;
        let m_out = model
            .as_ref()
            .map_or(self.inner.model().output_dim(), |m| m.output_dim());
        let y = y.get("y", Some(m_out))?;
        if let Some(m) = model {
            guarded(py, || self.inner.set_model(m))?;
        }
        self.apply(py, raise_on_empty, move |f| f.update(&y))
    }

    /// step(u, y, raise_on_empty=True) -> bool: predict(u) then update(y) (the interpreter
    /// released). As the two calls: `raise_on_empty` applies to the update; an empty set
    /// proven by the prediction always raises.
    #[pyo3(signature = (u, y, raise_on_empty=None))]
    fn step(
        &mut self,
        py: Python<'_>,
        u: Option<Vector<'_>>,
        y: Vector<'_>,
        raise_on_empty: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        let raise_on_empty = flag(raise_on_empty, "raise_on_empty", true)?;
        let u = input_arg(py, u, self.inner.model().input_dim())?;
        let y = y.get("y", Some(self.inner.model().output_dim()))?;
        let inner = &mut self.inner;
        detached(py, || inner.predict(&u))?;
        self.apply(py, raise_on_empty, move |f| f.update(&y))
    }

    /// run(U, Y) -> list of sets: step k uses U[k] (shape (K, p); None when p = 0) and Y[k]
    /// (shape (K, m)); returns the K sets R(k|k). One call for a whole sequence (the
    /// interpreter is released). Raises EmptySetError at the first inconsistent step.
    #[pyo3(signature = (U, Y))]
    #[allow(non_snake_case)]
    fn run(
        &mut self,
        py: Python<'_>,
        U: Option<Matrix<'_>>,
        Y: Matrix<'_>,
    ) -> PyResult<Vec<Py<PyAny>>> {
        let m = self.inner.model();
        let ys = Y.get("Y", None, Some(m.output_dim()))?;
        let us = inputs_arg(py, U, ys.nrows(), m.input_dim())?;
        let inner = &mut self.inner;
        let sets = detached(py, || inner.run(&us, &ys))?;
        sets.iter().map(|s| set_to_py(py, s)).collect()
    }

    /// run_arrays(U, Y) -> (centers, generators): as `run`, but the K sets come back as two
    /// arrays instead of K Python objects: centers (K, n) and generators (K, n, n) (for boxes
    /// diag(half-widths), the exact parallelotope P(diag b, c)), or (K, n, order * n) for
    /// zonotopes (unused columns zero). Step k's set is P(generators[k], centers[k]) (Z(...)
    /// for zonotopes). For constrained zonotopes the arrays hold the propagated hull
    /// (ConstrainedZonotope.propagated_hull, a box containing the set: center and
    /// diag(half-widths)); `run` returns the sets themselves. Raises EmptySetError at the
    /// first inconsistent step.
    #[pyo3(signature = (U, Y))]
    #[allow(non_snake_case)]
    fn run_arrays<'py>(
        &mut self,
        py: Python<'py>,
        U: Option<Matrix<'py>>,
        Y: Matrix<'py>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray3<f64>>)> {
        let m = self.inner.model();
        let n = m.state_dim();
        let ys = Y.get("Y", None, Some(m.output_dim()))?;
        let us = inputs_arg(py, U, ys.nrows(), m.input_dim())?;
        let k = ys.nrows();
        let mut centers = Array2::<f64>::zeros((k, n));
        let width = match self.inner.shape() {
            Shape::Zonotope => self.inner.order() * n,
            _ => n,
        };
        let mut failed: Option<smest_core::Error> = None;
        let mut gens = Array3::<f64>::zeros((k, n, width));
        let inner = &mut self.inner;
        detached(py, || {
            inner.run_with(&us, &ys, |s, set| {
                let c = set.center();
                for i in 0..n {
                    centers[(s, i)] = c[i];
                }
                match set {
                    StateSet::Box(b) => {
                        for i in 0..n {
                            gens[(s, i, i)] = b.half_widths()[i];
                        }
                    }
                    StateSet::Parallelotope(p) => {
                        let t = p.generators();
                        for i in 0..n {
                            for j in 0..n {
                                gens[(s, i, j)] = t[(i, j)];
                            }
                        }
                    }
                    StateSet::Zonotope(z) => {
                        let t = z.generators();
                        for j in 0..t.ncols().min(width) {
                            for i in 0..n {
                                gens[(s, i, j)] = t[(i, j)];
                            }
                        }
                    }
                    StateSet::ConstrainedZonotope(z) => match z.propagated_hull() {
                        Ok(b) => {
                            for i in 0..n {
                                centers[(s, i)] = b.center()[i];
                                gens[(s, i, i)] = b.half_widths()[i];
                            }
                        }
                        Err(e) => {
                            failed.get_or_insert(e.at_step(s + 1));
                        }
                    },
                }
            })?;
            failed.map_or(Ok(()), Err)
        })?;
        Ok((
            PyArray2::from_owned_array(py, centers),
            PyArray3::from_owned_array(py, gens),
        ))
    }

    fn __repr__(&self) -> String {
        let (n, shape, steps) = (
            self.inner.model().state_dim(),
            shape_name(self.inner.set().shape()),
            self.inner.step_count(),
        );
        match self.inner.set() {
            // The exact zonotope volume costs C(m, n) determinants: show the size instead.
            StateSet::Zonotope(z) => format!(
                "LinearSetFilter(dim={n}, shape={shape:?}, order={}, steps={steps}, generators={})",
                self.inner.order(),
                z.generators().ncols()
            ),
            StateSet::ConstrainedZonotope(z) => format!(
                "LinearSetFilter(dim={n}, shape={shape:?}, order={}, constraints={}, \
                 steps={steps}, generators={}, rows={})",
                self.inner.order(),
                self.inner.constraints(),
                z.generators().ncols(),
                z.constraints().nrows()
            ),
            set => format!(
                "LinearSetFilter(dim={n}, shape={shape:?}, steps={steps}, volume={:e})",
                set.volume()
            ),
        }
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> Reduced<'py, Bound<'py, PyTuple>> {
        let m = self.inner.model();
        let args = PyTuple::new(
            py,
            [
                mat_out(py, m.a()).into_any(),
                mat_out(py, m.b()).into_any(),
                mat_out(py, m.g()).into_any(),
                mat_out(py, m.c()).into_any(),
                vec_out(py, m.eps_w()).into_any(),
                vec_out(py, m.eps_v()).into_any(),
                set_to_py(py, self.inner.set())?.into_bound(py),
                self.inner.passes().into_pyobject(py)?.into_any(),
                self.inner.step_count().into_pyobject(py)?.into_any(),
                self.inner.order().into_pyobject(py)?.into_any(),
                self.inner.constraints().into_pyobject(py)?.into_any(),
            ],
        )?;
        reduce_by(py, "_restore_filter", args)
    }
}

/// Restore a pickled LinearSetFilter exactly.
#[pyfunction]
#[allow(clippy::too_many_arguments, non_snake_case)]
pub fn _restore_filter(
    py: Python<'_>,
    A: Matrix<'_>,
    B: Matrix<'_>,
    G: Matrix<'_>,
    C: Matrix<'_>,
    eps_w: Vector<'_>,
    eps_v: Vector<'_>,
    set: &Bound<'_, PyAny>,
    passes: usize,
    step: usize,
    order: usize,
    constraints: usize,
) -> PyResult<PyLinearSetFilter> {
    let (model, set) = ModelArgs::parse(py, (A, Some(B), G, C, eps_w, eps_v), set)?;
    let model = model.build(py)?;
    let inner = guarded(py, || {
        LinearSetFilter::from_parts(model, set, (order, constraints), passes, step)
    })?;
    Ok(PyLinearSetFilter { inner })
}
