//! Bindings of time to contact (SPEC 7). The documented Python face is the
//! `smest.ttc` package; these classes are its engine.

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use smest_core::nalgebra::DMatrix;
use smest_core::ttc::image::{
    measure_edges, ApproachScene, EdgeBound, EdgeMeasurement, EdgeSearch, GrayImage, SceneBounds,
};
use smest_core::ttc::kalman::{CovarianceMatching, KalmanTracker};
use smest_core::ttc::tracker::{default_initial_center, default_initial_half_widths};
use smest_core::ttc::{
    chi2, tau_bounds as core_tau_bounds, ApproachBounds, ContourTracker, ModelError, MotionModel,
    ShapeSpace, StateLayout, TrackerConfig, TtcEstimate,
};
use smest_core::Shape;

use crate::args::{
    number, LayoutArg, MatchingArg, Matrix, ModelErrorArg, ModelErrorKind, Motion, MotionArg,
    PerItem, PointList, ShapeArg, Vector,
};
use crate::convert::{mat_out, vec_out};
use crate::errors::{detached, guarded};
use crate::exceptions::{InternalError, InvalidInputError, ShapeError};
use crate::filter::set_to_py;
use crate::sets::PyBox;

type Estimate = (f64, f64, f64, f64, bool);

fn estimate_tuple(e: &TtcEstimate) -> Estimate {
    match e.tau {
        Some(t) => (t.min, t.nominal, t.max, e.volume, e.consistent),
        None => (f64::NAN, f64::NAN, f64::NAN, 0.0, false),
    }
}

fn xy_out<'py>(py: Python<'py>, x: &[f64], y: &[f64]) -> Bound<'py, PyArray2<f64>> {
    let a = Array2::from_shape_fn((x.len(), 2), |(i, j)| if j == 0 { x[i] } else { y[i] });
    PyArray2::from_owned_array(py, a)
}

fn image_arg(obj: &Bound<'_, PyAny>) -> PyResult<GrayImage> {
    let py = obj.py();
    // Fast path: a float64 2-D array (one copy, no per-element conversion).
    if let Ok(a) = obj.cast::<PyArray2<f64>>() {
        let ro = a.readonly();
        let (h, w) = (ro.shape()[0], ro.shape()[1]);
        let data: Vec<f64> = match ro.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => ro.as_array().iter().cloned().collect(),
        };
        return guarded(py, || GrayImage::new(w, h, data));
    }
    let m = obj.extract::<Matrix<'_>>()?.get("image", None, None)?;
    let (h, w) = (m.nrows(), m.ncols());
    let data: Vec<f64> = (0..h)
        .flat_map(|i| (0..w).map(move |j| (i, j)))
        .map(|(i, j)| m[(i, j)])
        .collect();
    guarded(py, || GrayImage::new(w, h, data))
}

fn params_arg(obj: Option<Vector<'_>>, default_count: usize, m: usize) -> PyResult<Vec<f64>> {
    match obj {
        Some(o) => Ok(o.get("params", None)?.iter().cloned().collect()),
        None => Ok((0..default_count)
            .map(|k| k as f64 * m as f64 / default_count as f64)
            .collect()),
    }
}

fn edges_out<'py>(py: Python<'py>, e: &[EdgeMeasurement]) -> Bound<'py, PyArray2<f64>> {
    let a = Array2::from_shape_fn((e.len(), 10), |(i, j)| {
        let m = &e[i];
        [
            m.param,
            m.point.0,
            m.point.1,
            m.normal.0,
            m.normal.1,
            m.offset,
            m.strength,
            m.interval.0,
            m.interval.1,
            m.slip,
        ][j]
    });
    PyArray2::from_owned_array(py, a)
}

fn shape_q(q: &Vector<'_>, what: &str) -> PyResult<[f64; 6]> {
    let v = q.get(what, Some(6))?;
    Ok([v[0], v[1], v[2], v[3], v[4], v[5]])
}

/// The arguments of `step`: x, y and the parameters (default: l evenly spaced).
fn points_args(
    points: PointList<'_>,
    params: Option<Vector<'_>>,
    m: usize,
) -> PyResult<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let (x, y) = points.xy("points")?;
    let params = params_arg(params, x.len(), m)?;
    Ok((x, y, params))
}

/// The frame arguments of `step_frame`: the image, the parameters (default 4 m evenly spaced)
/// and the search options. The bound: `edge_bound` (stated) or `scene` (certified), not both;
/// neither: the stated 1 px where `stated_default`, else an error (the guaranteed mode needs the
/// scene bounds).
#[allow(clippy::too_many_arguments)]
fn frame_args(
    py: Python<'_>,
    image: &Bound<'_, PyAny>,
    params: Option<Vector<'_>>,
    m: usize,
    edge_bound: Option<f64>,
    max_window: f64,
    min_contrast: f64,
    scene: Option<&PySceneBounds>,
    stated_default: bool,
) -> PyResult<(GrayImage, Vec<f64>, EdgeSearch)> {
    let (img, params) = (image_arg(image)?, params_arg(params, 4 * m, m)?);
    let bound = match (edge_bound, scene) {
        (Some(_), Some(_)) => {
            return Err(InvalidInputError::new_err(
                py,
                "give edge_bound (a stated bound) or scene (the certified bound), not both",
            ))
        }
        (Some(b), None) => EdgeBound::Stated(b),
        (None, Some(s)) => EdgeBound::Certified(s.inner),
        (None, None) if stated_default => EdgeBound::Stated(1.0),
        (None, None) => {
            return Err(InvalidInputError::new_err(
                py,
                "the guaranteed mode certifies its edges: pass scene=SceneBounds(...) (or an \
                 explicit edge_bound for the stated, unproven bound)",
            ))
        }
    };
    let opts = EdgeSearch {
        bound,
        max_window,
        min_contrast,
    };
    Ok((img, params, opts))
}

/// SceneBounds(background, object, noise=0.0, contour_tolerance=0.0)
///
/// Stated scene bounds of the certified edge bound (see `smest.ttc.SceneBounds`).
#[pyclass(module = "smest._core", name = "SceneBounds", frozen)]
pub struct PySceneBounds {
    inner: SceneBounds,
}

#[pymethods]
impl PySceneBounds {
    #[new]
    #[pyo3(signature = (background, object, noise=0.0, contour_tolerance=0.0))]
    fn new(
        py: Python<'_>,
        background: (f64, f64),
        object: (f64, f64),
        noise: f64,
        contour_tolerance: f64,
    ) -> PyResult<Self> {
        let inner = SceneBounds {
            background,
            object,
            noise,
            contour_tolerance,
        };
        guarded(py, || inner.validate())?;
        Ok(PySceneBounds { inner })
    }
    #[getter]
    fn background(&self) -> (f64, f64) {
        self.inner.background
    }
    #[getter]
    fn object(&self) -> (f64, f64) {
        self.inner.object
    }
    #[getter]
    fn noise(&self) -> f64 {
        self.inner.noise
    }
    #[getter]
    fn contour_tolerance(&self) -> f64 {
        self.inner.contour_tolerance
    }
    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "SceneBounds(background={:?}, object={:?}, noise={}, contour_tolerance={})",
            s.background, s.object, s.noise, s.contour_tolerance
        )
    }
}

/// ShapeSpace(template_control_points, degree=3)
///
/// The affine shape space (SPEC 7.1) of a closed uniform B-spline template.
#[pyclass(module = "smest._core", name = "ShapeSpace", frozen)]
pub struct PyShapeSpace {
    inner: ShapeSpace,
}

#[pymethods]
impl PyShapeSpace {
    #[new]
    #[pyo3(signature = (template_control_points, degree=3))]
    fn new(
        py: Python<'_>,
        template_control_points: PointList<'_>,
        degree: usize,
    ) -> PyResult<Self> {
        let (x, y) = template_control_points.xy("template_control_points")?;
        let inner = guarded(py, || ShapeSpace::new(&x, &y, degree))?;
        Ok(PyShapeSpace { inner })
    }
    #[getter]
    fn degree(&self) -> usize {
        self.inner.spline().degree()
    }
    #[getter]
    fn count(&self) -> usize {
        self.inner.count()
    }
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let (a, b) = self.inner.reference();
        PyArray1::from_slice(py, &[a, b])
    }
    #[getter]
    fn area_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_out(py, self.inner.area_matrix())
    }
    #[getter]
    fn metric<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_out(py, self.inner.metric())
    }
    #[getter]
    #[allow(non_snake_case)]
    fn W<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_out(py, self.inner.w())
    }
    #[getter]
    #[allow(non_snake_case)]
    fn M<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_out(py, self.inner.pseudo_inverse())
    }
    #[getter]
    fn area_form<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_out(py, self.inner.area_form())
    }
    #[getter]
    fn template_area(&self) -> f64 {
        self.inner.template_area()
    }
    /// Control points (m, 2) of the shape Q.
    #[allow(non_snake_case)]
    fn control_points<'py>(
        &self,
        py: Python<'py>,
        Q: Vector<'_>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = shape_q(&Q, "Q")?;
        let (x, y) = self.inner.control_points(&q);
        Ok(xy_out(py, &x, &y))
    }
    /// Q of the control points (m, 2) (H-weighted projection).
    fn shape_of<'py>(
        &self,
        py: Python<'py>,
        points: PointList<'_>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (x, y) = points.xy("points")?;
        let q = guarded(py, || self.inner.shape_of(&x, &y))?;
        Ok(PyArray1::from_slice(py, &q))
    }
    /// A(Q) (6.20).
    #[allow(non_snake_case)]
    fn area(&self, Q: Vector<'_>) -> PyResult<f64> {
        Ok(self.inner.area(&shape_q(&Q, "Q")?))
    }
    /// dA/dt (6.21).
    #[allow(non_snake_case)]
    fn area_rate(&self, Q: Vector<'_>, Q_dot: Vector<'_>) -> PyResult<f64> {
        Ok(self
            .inner
            .area_rate(&shape_q(&Q, "Q")?, &shape_q(&Q_dot, "Q_dot")?))
    }
    /// Curve points (k, 2) of shape Q at the parameters u.
    #[allow(non_snake_case)]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        Q: Vector<'_>,
        u: Vector<'_>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = shape_q(&Q, "Q")?;
        let u = u.get("u", None)?;
        let (x, y) = self.inner.control_points(&q);
        let pts = guarded(py, || {
            u.iter()
                .map(|t| self.inner.spline().point(&x, &y, *t))
                .collect::<smest_core::Result<Vec<_>>>()
        })?;
        let (px, py_): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
        Ok(xy_out(py, &px, &py_))
    }
    /// Edge search along the normals of the contour of Q (see `smest.ttc.measure_edges`).
    #[allow(non_snake_case, clippy::too_many_arguments)]
    #[pyo3(signature = (image, Q, params, windows, edge_bound=1.0, max_window=40.0, min_contrast=0.05))]
    fn measure_edges<'py>(
        &self,
        py: Python<'py>,
        image: &Bound<'_, PyAny>,
        Q: Vector<'_>,
        params: Vector<'_>,
        windows: Vector<'_>,
        edge_bound: f64,
        max_window: f64,
        min_contrast: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let img = image_arg(image)?;
        let q = shape_q(&Q, "Q")?;
        let params: Vec<f64> = params.get("params", None)?.iter().cloned().collect();
        let windows: Vec<f64> = windows
            .get("windows", Some(params.len()))?
            .iter()
            .cloned()
            .collect();
        let opts = EdgeSearch {
            bound: EdgeBound::Stated(edge_bound),
            max_window,
            min_contrast,
        };
        let e = detached(py, || {
            measure_edges(&img, &self.inner, &q, &params, &windows, &opts)
        })?;
        Ok(edges_out(py, &e))
    }
}

/// Common constructor arguments of the two trackers.
struct Setup {
    space: ShapeSpace,
    cfg: TrackerConfig,
}

#[allow(clippy::too_many_arguments)]
fn setup(
    py: Python<'_>,
    template: PointList<'_>,
    degree: usize,
    model: MotionArg,
    tau0_guess: Option<&Bound<'_, PyAny>>,
    delta: &Bound<'_, PyAny>,
    eps_w: PerItem<'_>,
    eps_v: &Bound<'_, PyAny>,
    state: LayoutArg,
    shape: ShapeArg,
    initial_center: Option<Vector<'_>>,
    initial_half_widths: Option<PerItem<'_>>,
) -> PyResult<Setup> {
    let (x, y) = template.xy("template_control_points")?;
    let space = guarded(py, || ShapeSpace::new(&x, &y, degree))?;
    let layout = state.0;
    let guess = tau0_guess
        .filter(|o| !o.is_none())
        .map(|o| number(o, "tau0_guess"))
        .transpose()?;
    let model = match (model.0, guess) {
        (Motion::Uniform, Some(g)) => MotionModel::UniformApproach { tau0_guess: g },
        (Motion::Uniform, None) => {
            return Err(InvalidInputError::new_err(
                py,
                "model='uniform' needs tau0_guess",
            ))
        }
        (Motion::RandomWalk, _) => MotionModel::RandomWalk,
    };
    let shape = shape.0;
    let p = layout.shape_dim();
    let n = layout.state_dim();
    let initial_center = match initial_center {
        Some(o) => o.get("initial_center", Some(n))?.iter().cloned().collect(),
        None => default_initial_center(layout, model),
    };
    let initial_half_widths = match initial_half_widths {
        Some(o) => o.get("initial_half_widths", n)?,
        None => default_initial_half_widths(&space, &x, &y, layout),
    };
    let cfg = TrackerConfig {
        layout,
        model,
        model_error: ModelError::None,
        delta: number(delta, "delta")?,
        eps_w: eps_w.get("eps_w", p)?,
        eps_v: number(eps_v, "eps_v")?,
        shape,
        initial_center,
        initial_half_widths,
    };
    Ok(Setup { space, cfg })
}

/// The guaranteed contour tracker (see `smest.ttc.ContourTracker`).
#[pyclass(module = "smest._core", name = "ContourTracker")]
pub struct PyContourTracker {
    inner: ContourTracker,
    last_edges: Vec<EdgeMeasurement>,
}

#[pymethods]
impl PyContourTracker {
    #[new]
    #[pyo3(
        signature = (template_control_points, degree=3, model=MotionArg(Motion::Uniform), tau0_guess=None, *, delta, eps_w, eps_v, state=LayoutArg(StateLayout::Full12), shape=ShapeArg(Shape::Parallelotope), initial_center=None, initial_half_widths=None, model_error=ModelErrorArg(ModelErrorKind::Bounded), tau0_range=(0.0, f64::INFINITY), min_tau=None),
        text_signature = "(template_control_points, degree=3, model='uniform', tau0_guess=None, *, delta, eps_w, eps_v, state='12', shape='parallelotope', initial_center=None, initial_half_widths=None, model_error='bounded', tau0_range=(0.0, inf), min_tau=None)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        template_control_points: PointList<'_>,
        degree: usize,
        model: MotionArg,
        tau0_guess: Option<&Bound<'_, PyAny>>,
        delta: &Bound<'_, PyAny>,
        eps_w: PerItem<'_>,
        eps_v: &Bound<'_, PyAny>,
        state: LayoutArg,
        shape: ShapeArg,
        initial_center: Option<Vector<'_>>,
        initial_half_widths: Option<PerItem<'_>>,
        model_error: ModelErrorArg,
        tau0_range: (f64, f64),
        min_tau: Option<f64>,
    ) -> PyResult<Self> {
        let mut s = setup(
            py,
            template_control_points,
            degree,
            model,
            tau0_guess,
            delta,
            eps_w,
            eps_v,
            state,
            shape,
            initial_center,
            initial_half_widths,
        )?;
        s.cfg.model_error = match model_error.0 {
            ModelErrorKind::Bounded => ModelError::Bounded(ApproachBounds {
                tau0_range,
                min_tau: min_tau.unwrap_or(2.0 * s.cfg.delta),
            }),
            ModelErrorKind::None => ModelError::None,
        };
        let inner = guarded(py, || ContourTracker::new(s.space, s.cfg))?;
        Ok(PyContourTracker {
            inner,
            last_edges: Vec::new(),
        })
    }

    /// One frame of contour points (l, 2) at `params` (default: l evenly spaced parameters).
    #[pyo3(signature = (points, params=None))]
    fn step(
        &mut self,
        py: Python<'_>,
        points: PointList<'_>,
        params: Option<Vector<'_>>,
    ) -> PyResult<Estimate> {
        let (x, y, u) = points_args(points, params, self.inner.shape_space().count())?;
        let inner = &mut self.inner;
        Ok(estimate_tuple(&detached(py, || {
            inner.step_points(&x, &y, &u)
        })?))
    }

    /// One frame from a grayscale image (H, W).
    #[pyo3(signature = (image, params=None, edge_bound=None, max_window=40.0, min_contrast=0.05, scene=None))]
    #[allow(clippy::too_many_arguments)]
    fn step_frame(
        &mut self,
        py: Python<'_>,
        image: &Bound<'_, PyAny>,
        params: Option<Vector<'_>>,
        edge_bound: Option<f64>,
        max_window: f64,
        min_contrast: f64,
        scene: Option<PyRef<'_, PySceneBounds>>,
    ) -> PyResult<Estimate> {
        let m = self.inner.shape_space().count();
        let guaranteed = matches!(self.inner.config().model_error, ModelError::Bounded(_));
        let (img, params, opts) = frame_args(
            py,
            image,
            params,
            m,
            edge_bound,
            max_window,
            min_contrast,
            scene.as_deref(),
            !guaranteed,
        )?;
        let inner = &mut self.inner;
        let (e, edges) = detached(py, || inner.step_frame(&img, &params, &opts))?;
        self.last_edges = edges;
        Ok(estimate_tuple(&e))
    }

    /// The current set (Box or Parallelotope).
    #[getter]
    fn set(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        set_to_py(py, self.inner.set())
    }
    #[getter]
    fn invalidated_at(&self) -> Option<usize> {
        self.inner.invalidated_at()
    }
    #[getter]
    fn frame_count(&self) -> usize {
        self.inner.frame_count()
    }
    #[getter]
    fn last_edges<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        edges_out(py, &self.last_edges)
    }
    #[getter]
    fn shape_space(&self) -> PyShapeSpace {
        PyShapeSpace {
            inner: self.inner.shape_space().clone(),
        }
    }
    /// (A, G) of the next prediction.
    fn transition<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        let (a, g) = guarded(py, || self.inner.transition())?;
        Ok((mat_out(py, &a), mat_out(py, &g)))
    }
}

/// The Kalman baseline (see `smest.ttc.KalmanTracker`).
#[pyclass(module = "smest._core", name = "KalmanTracker")]
pub struct PyKalmanTracker {
    inner: KalmanTracker,
    last_edges: Vec<EdgeMeasurement>,
}

#[pymethods]
impl PyKalmanTracker {
    #[new]
    #[pyo3(
        signature = (template_control_points, degree=3, model=MotionArg(Motion::Uniform), tau0_guess=None, *, delta, eps_w, eps_v, state=LayoutArg(StateLayout::Full12), matching=MatchingArg(CovarianceMatching::Inner), confidence=0.99, initial_center=None, initial_half_widths=None),
        text_signature = "(template_control_points, degree=3, model='uniform', tau0_guess=None, *, delta, eps_w, eps_v, state='12', matching='inner', confidence=0.99, initial_center=None, initial_half_widths=None)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        template_control_points: PointList<'_>,
        degree: usize,
        model: MotionArg,
        tau0_guess: Option<&Bound<'_, PyAny>>,
        delta: &Bound<'_, PyAny>,
        eps_w: PerItem<'_>,
        eps_v: &Bound<'_, PyAny>,
        state: LayoutArg,
        matching: MatchingArg,
        confidence: f64,
        initial_center: Option<Vector<'_>>,
        initial_half_widths: Option<PerItem<'_>>,
    ) -> PyResult<Self> {
        let s = setup(
            py,
            template_control_points,
            degree,
            model,
            tau0_guess,
            delta,
            eps_w,
            eps_v,
            state,
            ShapeArg(Shape::Box),
            initial_center,
            initial_half_widths,
        )?;
        let matching = matching.0;
        let inner = guarded(py, || {
            KalmanTracker::new(s.space, s.cfg, matching, confidence)
        })?;
        Ok(PyKalmanTracker {
            inner,
            last_edges: Vec::new(),
        })
    }

    #[pyo3(signature = (points, params=None))]
    fn step(
        &mut self,
        py: Python<'_>,
        points: PointList<'_>,
        params: Option<Vector<'_>>,
    ) -> PyResult<Estimate> {
        let (x, y, u) = points_args(points, params, self.inner.shape_space().count())?;
        let inner = &mut self.inner;
        Ok(estimate_tuple(&detached(py, || {
            inner.step_points(&x, &y, &u)
        })?))
    }

    #[pyo3(signature = (image, params=None, edge_bound=None, max_window=40.0, min_contrast=0.05, scene=None))]
    #[allow(clippy::too_many_arguments)]
    fn step_frame(
        &mut self,
        py: Python<'_>,
        image: &Bound<'_, PyAny>,
        params: Option<Vector<'_>>,
        edge_bound: Option<f64>,
        max_window: f64,
        min_contrast: f64,
        scene: Option<PyRef<'_, PySceneBounds>>,
    ) -> PyResult<Estimate> {
        let m = self.inner.shape_space().count();
        let (img, params, opts) = frame_args(
            py,
            image,
            params,
            m,
            edge_bound,
            max_window,
            min_contrast,
            scene.as_deref(),
            true,
        )?;
        let inner = &mut self.inner;
        let (e, edges) = detached(py, || inner.step_frame(&img, &params, &opts))?;
        self.last_edges = edges;
        Ok(estimate_tuple(&e))
    }

    #[getter]
    fn mean<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.inner.mean())
    }
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_out(py, self.inner.covariance())
    }
    /// The box around the confidence ellipsoid.
    fn confidence_box(&self, py: Python<'_>) -> PyResult<PyBox> {
        Ok(PyBox {
            inner: guarded(py, || self.inner.confidence_box())?,
        })
    }
    #[getter]
    fn frame_count(&self) -> usize {
        self.inner.frame_count()
    }
    #[getter]
    fn last_edges<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        edges_out(py, &self.last_edges)
    }
}

/// Theorem 6.1 on a box of states [Q; Q_dot] for the area form K:
/// (tau_min, tau_nominal, tau_max, rate_can_vanish).
#[pyfunction]
#[pyo3(signature = (b, area_form))]
fn tau_bounds(
    py: Python<'_>,
    b: &Bound<'_, PyAny>,
    area_form: Matrix<'_>,
) -> PyResult<(f64, f64, f64, bool)> {
    let b = b
        .cast::<PyBox>()
        .map_err(|_| ShapeError::new_err(py, "box: expected a smest.Box"))?
        .get()
        .inner
        .clone();
    let k: DMatrix<f64> = area_form.get("area_form", None, None)?;
    let t = guarded(py, || core_tau_bounds(&b, &k))?;
    Ok((t.min, t.nominal, t.max, t.rate_can_vanish))
}

/// The chi-square quantile with `dof` degrees of freedom at `prob`.
#[pyfunction]
fn chi2_quantile(py: Python<'_>, dof: usize, prob: f64) -> PyResult<f64> {
    guarded(py, || chi2::chi2_quantile(dof, prob))
}

/// ApproachScene: synthetic frames of an approached planar object (see `smest.ttc`).
#[pyclass(module = "smest._core", name = "ApproachScene", frozen)]
pub struct PyApproachScene {
    inner: ApproachScene,
}

#[pymethods]
impl PyApproachScene {
    #[new]
    #[pyo3(signature = (outline, width=640, height=480, focal=500.0, distance=10.0, tau0=12.5, degree=3, target=(0.0, 0.0), noise=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        outline: PointList<'_>,
        width: usize,
        height: usize,
        focal: f64,
        distance: f64,
        tau0: f64,
        degree: usize,
        target: (f64, f64),
        noise: f64,
    ) -> PyResult<Self> {
        let (x, y) = outline.xy("outline")?;
        let inner = ApproachScene {
            width,
            height,
            focal,
            distance,
            tau0,
            outline_x: x,
            outline_y: y,
            degree,
            target,
            noise,
        };
        // Validate now (render of a 2x2 dummy would be wasteful): contour at t = 0.
        guarded(py, || inner.contour_control_points(0.0).map(|_| ()))?;
        Ok(PyApproachScene { inner })
    }
    /// The frame at time t, (height, width) float64.
    #[pyo3(signature = (t, seed=0))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        seed: u64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let img = detached(py, || self.inner.render(t, seed))?;
        let a = Array2::from_shape_vec((img.height, img.width), img.data)
            .map_err(|e| InternalError::new_err(py, e.to_string()))?;
        Ok(PyArray2::from_owned_array(py, a))
    }
    /// Image control points (m, 2) of the contour at time t.
    fn contour_control_points<'py>(
        &self,
        py: Python<'py>,
        t: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (x, y) = guarded(py, || self.inner.contour_control_points(t))?;
        Ok(xy_out(py, &x, &y))
    }
    /// True time to contact tau0 - t.
    fn true_tau(&self, t: f64) -> f64 {
        self.inner.tau0 - t
    }
    #[getter]
    fn shape(&self) -> (usize, usize) {
        (self.inner.height, self.inner.width)
    }
    /// The scene bounds the renderer satisfies (for the certified edge bound).
    #[getter]
    fn scene_bounds(&self) -> PySceneBounds {
        PySceneBounds {
            inner: self.inner.scene_bounds(),
        }
    }
}

/// Adds this module's classes and functions to `smest._core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyShapeSpace>()?;
    m.add_class::<PyContourTracker>()?;
    m.add_class::<PyKalmanTracker>()?;
    m.add_class::<PyApproachScene>()?;
    m.add_class::<PySceneBounds>()?;
    m.add_function(wrap_pyfunction!(tau_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(chi2_quantile, m)?)?;
    Ok(())
}
