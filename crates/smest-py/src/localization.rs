//! Bindings of visual-angle localization and pose estimation (SPEC 3-4).

use numpy::PyArray1;
use pyo3::prelude::*;
use smest_core::localization::{
    AngleInterval, AngleOutlier, LocalizerSet, PairMeasurement, RefineMode, RefineParams,
};
use smest_core::nalgebra::{DMatrix, Vector2};
use smest_core::{Box2, Error, PoseEstimator, Shape, VisualAngleLocalizer};

use crate::args::{
    flag, number, positive_count, Ids, PerItem, PointList, RefineArg, ShapeArg, Vector,
};
use crate::errors::{detached, guarded, to_py};
use crate::exceptions::{EmptySetError, InvalidInputError, NonFiniteError, ShapeError};
use crate::sets::{parallelogram_out, PyBox};

/// Adds this module's classes and functions to `smest._core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyVisualAngleLocalizer>()?;
    m.add_class::<PyPoseEstimator>()?;
    m.add_class::<PyHeadingInterval>()?;
    Ok(())
}

pub(crate) fn landmarks_arg(obj: &PointList<'_>) -> PyResult<Vec<Vector2<f64>>> {
    obj.get("landmarks", None)
}

fn landmarks_out<'py>(py: Python<'py>, l: &[Vector2<f64>]) -> Bound<'py, numpy::PyArray2<f64>> {
    crate::convert::mat_out(py, &DMatrix::from_fn(l.len(), 2, |i, k| l[i][k]))
}

pub(crate) fn box2_arg(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Box2> {
    let b = obj
        .cast::<PyBox>()
        .map_err(|_| ShapeError::new_err(py, format!("{what}: expected a smest.Box")))?;
    let inner = &b.get().inner;
    if inner.dim() != 2 {
        return Err(ShapeError::new_err(
            py,
            format!("{what}: expected a 2-D box, got dimension {}", inner.dim()),
        ));
    }
    guarded(py, || Box2::try_from(inner))
}

pub(crate) fn box_out(b: &Box2) -> PyBox {
    crate::sets::box2_out(b)
}

fn set_out(py: Python<'_>, s: &LocalizerSet) -> PyResult<Py<PyAny>> {
    Ok(match s {
        LocalizerSet::Box(b) => Py::new(py, box_out(b))?.into_any(),
        LocalizerSet::Parallelogram(p) => Py::new(py, parallelogram_out(p))?.into_any(),
    })
}

fn outliers_out(o: &[AngleOutlier]) -> Vec<(usize, usize, Option<usize>)> {
    o.iter().map(|x| (x.step, x.i, x.j)).collect()
}

/// The `#[pymethods]` block of a localization class: the getters both classes share
/// (`landmarks`, `robust`, `steps`, and `outliers` documented by the caller), then the
/// class's own methods.
macro_rules! estimator_class {
    ($class:ident; $(#[$outliers:meta])* outliers; $($own:tt)*) => {
        #[pymethods]
        impl $class {
            /// The landmarks, shape (m, 2).
            #[getter]
            fn landmarks<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
                landmarks_out(py, self.inner.landmarks())
            }
            /// Whether inconsistent measurements are skipped and recorded (robust mode).
            #[getter]
            fn robust(&self) -> bool {
                self.inner.robust()
            }
            /// Number of predictions made so far.
            #[getter]
            fn steps(&self) -> usize {
                self.inner.step()
            }
            $(#[$outliers])*
            #[getter]
            fn outliers(&self) -> Vec<(usize, usize, Option<usize>)> {
                outliers_out(self.inner.outliers())
            }
            $($own)*
        }
    };
}

/// An EmptySetError whose message names the inconsistent measurement.
fn empty_error(py: Python<'_>, e: Error, describe: impl Fn(usize) -> String) -> PyErr {
    match e {
        Error::Empty {
            measurement: Some(k),
            step,
        } => {
            let msg = format!(
                "empty set: {} is inconsistent with the current set (step {})",
                describe(k),
                step.unwrap_or(0)
            );
            EmptySetError::new_err(msg, Some(k), step)
        }
        e => to_py(py, e),
    }
}

fn pair_name(m: usize, k: usize) -> String {
    let mut idx = 0;
    for i in 0..m {
        for j in i + 1..m {
            if idx == k {
                return format!("the visual angle of landmarks ({i}, {j}) (pair {k})");
            }
            idx += 1;
        }
    }
    format!("the bearing of landmark {} (heading / wedge)", k - idx)
}

/// The visual-angle measurements (landmarks i[k], j[k], angle angles[k], bound eps[k]; eps a
/// scalar or one per angle) of a map of `m` landmarks.
pub(crate) fn pair_measurements(
    i: &Ids<'_>,
    j: &Ids<'_>,
    angles: &Vector<'_>,
    eps: &PerItem<'_>,
    m: usize,
) -> PyResult<Vec<PairMeasurement>> {
    let py = angles.py();
    let a = angles.get("angles", None)?;
    let n = a.len();
    let ii = i.get("i")?;
    let jj = j.get("j")?;
    if ii.len() != n || jj.len() != n {
        return Err(ShapeError::new_err(
            py,
            format!(
                "i, j: expected {n} indices each (one per angle), got {} and {}",
                ii.len(),
                jj.len()
            ),
        ));
    }
    let e = eps.get("eps", n)?;
    (0..n)
        .map(|k| {
            if ii[k] >= m || jj[k] >= m {
                return Err(InvalidInputError::new_err(
                    py,
                    format!(
                        "landmark index out of range: pair ({}, {}) with {m} landmarks",
                        ii[k], jj[k]
                    ),
                ));
            }
            Ok(PairMeasurement {
                i: ii[k],
                j: jj[k],
                angle: a[k],
                bound: e[k],
            })
        })
        .collect()
}

/// VisualAngleLocalizer(landmarks, prior, shape="box", robust=False, passes=1)
///
/// Set-membership localization in a known map from visual angles (SPEC 3). `landmarks` is
/// (m, 2); `prior` a 2-D Box (e.g. the room). `shape`: "box" (Lemma 3.2 / Theorem 3.2, exact
/// per ring) or "parallelotope" (Lemma 3.3 / Proposition 3.1 and the reshaping strip (3.24)).
///
/// Guarantee (robust=False): if the robot starts in `prior` and every bound holds, the true
/// position is in `.set` after every call; an inconsistent measurement raises EmptySetError
/// naming it (`.measurement`, `.step`) and leaves the set unchanged. robust=True (outlier
/// detection): an inconsistent ring is skipped and recorded in `.outliers` as
/// (step, i, j); the guarantee then holds for the inlier measurements only.
#[pyclass(module = "smest._core", name = "VisualAngleLocalizer")]
pub struct PyVisualAngleLocalizer {
    inner: VisualAngleLocalizer,
}

estimator_class! {
    PyVisualAngleLocalizer;
    /// Skipped inconsistent measurements (robust mode): list of (step, i, j).
    outliers;
    #[new]
    #[pyo3(signature = (landmarks, prior, shape=None, robust=None, passes=None))]
    fn new(
        py: Python<'_>,
        landmarks: PointList<'_>,
        prior: &Bound<'_, PyAny>,
        shape: Option<ShapeArg>,
        robust: Option<&Bound<'_, PyAny>>,
        passes: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let lm = landmarks_arg(&landmarks)?;
        let prior = box2_arg(py, prior, "prior")?;
        let shape = shape.map_or(Shape::Box, |s| s.0);
        let robust = flag(robust, "robust", false)?;
        let passes = positive_count(passes, "passes", 1)?;
        let inner = guarded(py, || {
            VisualAngleLocalizer::new(lm, prior, shape, robust, passes)
        })?;
        Ok(PyVisualAngleLocalizer { inner })
    }

    /// predict(u, eps_w): motion (3.1) p <- p + u + w, |w_i| <= eps_w (scalar or length 2).
    fn predict(&mut self, py: Python<'_>, u: Vector<'_>, eps_w: PerItem<'_>) -> PyResult<()> {
        let u = u.get("u", Some(2))?;
        let e = eps_w.get("eps_w", 2)?;
        let inner = &mut self.inner;
        guarded(py, || {
            inner.predict(Vector2::new(u[0], u[1]), Vector2::new(e[0], e[1]))
        })
    }

    /// update(i, j, angles, eps, relative=False): one ring per entry (arrays of equal length,
    /// or scalars): the signed visual angle theta_ij = wrap(atan2(l_j - p) - atan2(l_i - p))
    /// measured as `angles[k]` with absolute bound `eps[k]` (radians) or, with relative=True,
    /// relative bound rho = `eps[k]` (0 <= rho < 1; |v| <= rho |theta|).
    #[pyo3(signature = (i, j, angles, eps, relative=None))]
    fn update(
        &mut self,
        py: Python<'_>,
        i: Ids<'_>,
        j: Ids<'_>,
        angles: Vector<'_>,
        eps: PerItem<'_>,
        relative: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let relative = flag(relative, "relative", false)?;
        let meas = pair_measurements(&i, &j, &angles, &eps, self.inner.landmarks().len())?;
        let inner = &mut self.inner;
        let r = detached_empty(py, || inner.update(&meas, relative))?;
        r.map_err(|e| {
            empty_error(py, e, |k| {
                format!("measurement {k} (landmarks ({}, {}))", meas[k].i, meas[k].j)
            })
        })
    }

    /// update_bearings(bearings, eps): all pairs i < j of one panoramic scan (any common
    /// reference: the heading cancels): the angle wrap(b_j - b_i) with bound eps_i + eps_j.
    /// `eps` is a scalar or one bound per landmark. Measurement k of an EmptySetError is the
    /// k-th pair in the order (0,1), (0,2), ..., (1,2), ...
    fn update_bearings(
        &mut self,
        py: Python<'_>,
        bearings: Vector<'_>,
        eps: PerItem<'_>,
    ) -> PyResult<()> {
        let m = self.inner.landmarks().len();
        let b = bearings.get("bearings", Some(m))?;
        let e = eps.get("eps", m)?;
        let inner = &mut self.inner;
        let r = detached_empty(py, || inner.update_bearings(b.as_slice(), &e))?;
        r.map_err(|err| empty_error(py, err, |k| pair_name(m, k)))
    }

    /// The current position set (Box or Parallelotope).
    #[getter]
    fn set(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        set_out(py, self.inner.set())
    }
    /// Centre of the set (the nominal estimate, Remark 3.3), shape (2,).
    #[getter]
    fn center<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let c = self.inner.center();
        PyArray1::from_slice(py, c.as_slice())
    }
    /// Area of the set (m^2).
    #[getter]
    fn area(&self) -> f64 {
        self.inner.set().area()
    }
    /// The minimum box containing the set.
    fn bounding_box(&self) -> PyBox {
        box_out(&self.inner.set().bounding_box())
    }

    #[getter]
    fn shape(&self) -> &'static str {
        match self.inner.set() {
            LocalizerSet::Box(_) => "box",
            LocalizerSet::Parallelogram(_) => "parallelotope",
        }
    }
    fn __repr__(&self) -> String {
        let c = self.inner.center();
        format!(
            "VisualAngleLocalizer(m={}, shape={:?}, center=[{}, {}], area={})",
            self.inner.landmarks().len(),
            self.shape(),
            c.x,
            c.y,
            self.inner.set().area()
        )
    }
}

/// HeadingInterval(lower, upper): a closed interval on the circle, from `lower`
/// counter-clockwise to `upper` (radians; it may cross ±pi). `upper - lower >= 2 pi` is the
/// whole circle. Attributes are wrap-aware: `lower`, `upper`, `center` in (-pi, pi], `width`
/// in [0, 2 pi]. `HeadingInterval.unwrapped(lower, upper)` (e.g. `PoseSlam.heading`) is an
/// interval on the real line instead: `lower <= upper` kept as given (not wrapped, accumulated
/// turns included), `width = upper - lower`, `contains` tests on the line.
#[pyclass(module = "smest._core", name = "HeadingInterval", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyHeadingInterval {
    inner: AngleInterval,
    /// The unwrapped ends, for an interval on the line.
    line: Option<(f64, f64)>,
}

impl PyHeadingInterval {
    /// The unwrapped interval `[lower, upper]` (`lower <= upper`, finite).
    pub(crate) fn unwrapped_from(py: Python<'_>, lower: f64, upper: f64) -> PyResult<Self> {
        if !(lower.is_finite() && upper.is_finite()) {
            return Err(NonFiniteError::new_err(
                py,
                "heading bounds contain NaN or infinity",
            ));
        }
        if lower > upper {
            return Err(InvalidInputError::new_err(
                py,
                format!("heading: lower ({lower}) must not exceed upper ({upper})"),
            ));
        }
        Ok(PyHeadingInterval {
            inner: heading_from_bounds(py, lower, upper)?,
            line: Some((lower, upper)),
        })
    }
}

fn heading_from_bounds(py: Python<'_>, lower: f64, upper: f64) -> PyResult<AngleInterval> {
    let tau = std::f64::consts::TAU;
    let d = upper - lower;
    let width = if d >= tau { tau } else { d.rem_euclid(tau) };
    guarded(py, || AngleInterval::new(lower, width))
}

#[pymethods]
impl PyHeadingInterval {
    #[new]
    fn new(py: Python<'_>, lower: &Bound<'_, PyAny>, upper: &Bound<'_, PyAny>) -> PyResult<Self> {
        let lo = number(lower, "lower")?;
        let up = number(upper, "upper")?;
        Ok(PyHeadingInterval {
            inner: heading_from_bounds(py, lo, up)?,
            line: None,
        })
    }
    /// HeadingInterval.unwrapped(lower, upper): the interval [lower, upper] on the real line
    /// (not wrapped; lower <= upper).
    #[staticmethod]
    fn unwrapped(
        py: Python<'_>,
        lower: &Bound<'_, PyAny>,
        upper: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        Self::unwrapped_from(py, number(lower, "lower")?, number(upper, "upper")?)
    }
    /// HeadingInterval.full(): the whole circle (heading unknown).
    #[staticmethod]
    fn full() -> Self {
        PyHeadingInterval {
            inner: AngleInterval::FULL,
            line: None,
        }
    }
    /// Lower end, in (-pi, pi] (unwrapped: as given).
    #[getter]
    fn lower(&self) -> f64 {
        self.line.map_or(self.inner.lower(), |l| l.0)
    }
    /// Upper end (lower + width), wrapped to (-pi, pi] (unwrapped: as given).
    #[getter]
    fn upper(&self) -> f64 {
        self.line.map_or(self.inner.upper(), |l| l.1)
    }
    /// Center (lower + width / 2), wrapped to (-pi, pi] (unwrapped: the midpoint on the line):
    /// the nominal heading.
    #[getter]
    fn center(&self) -> f64 {
        self.line
            .map_or(self.inner.center(), |l| 0.5 * l.0 + 0.5 * l.1)
    }
    /// Whether this is an interval on the line (`HeadingInterval.unwrapped`).
    #[getter]
    fn is_unwrapped(&self) -> bool {
        self.line.is_some()
    }
    /// Deprecated alias of `center` (emits a DeprecationWarning).
    #[getter]
    fn centre(&self, py: Python<'_>) -> PyResult<f64> {
        PyErr::warn(
            py,
            &py.get_type::<pyo3::exceptions::PyDeprecationWarning>(),
            c"HeadingInterval.centre is deprecated; use HeadingInterval.center",
            1,
        )?;
        Ok(self.inner.center())
    }
    /// Width in [0, 2 pi] (unwrapped: upper - lower, any size).
    #[getter]
    fn width(&self) -> f64 {
        self.line.map_or(self.inner.width(), |l| l.1 - l.0)
    }
    /// Whether the interval is the whole circle.
    #[getter]
    fn is_full(&self) -> bool {
        self.line
            .map_or(self.inner.is_full(), |l| l.1 - l.0 >= std::f64::consts::TAU)
    }
    /// contains(angle): whether `angle` (any real, taken mod 2 pi) is in the interval (1e-12);
    /// unwrapped: whether `angle` is in [lower, upper] on the line (1e-12 relative).
    fn contains(&self, angle: &Bound<'_, PyAny>) -> PyResult<bool> {
        let a = number(angle, "angle")?;
        Ok(match self.line {
            Some((lo, hi)) => {
                let tol = 1e-12 * (1.0 + a.abs());
                a >= lo - tol && a <= hi + tol
            }
            None => self.inner.contains(a, 1e-12),
        })
    }
    fn __repr__(&self) -> String {
        if let Some((lo, hi)) = self.line {
            return format!("HeadingInterval.unwrapped(lower={lo}, upper={hi})");
        }
        format!(
            "HeadingInterval(lower={}, upper={}, width={})",
            self.inner.lower(),
            self.inner.upper(),
            self.inner.width()
        )
    }
}

fn heading_arg(py: Python<'_>, obj: Option<&Bound<'_, PyAny>>) -> PyResult<AngleInterval> {
    match obj {
        None => Ok(AngleInterval::FULL),
        Some(o) if o.is_none() => Ok(AngleInterval::FULL),
        Some(o) => {
            if let Ok(h) = o.cast::<PyHeadingInterval>() {
                return Ok(h.get().inner);
            }
            let v = o.extract::<Vector<'_>>()?.get("prior_heading", Some(2))?;
            heading_from_bounds(py, v[0], v[1])
        }
    }
}

/// PoseEstimator(landmarks, prior_position, prior_heading=None, robust=False)
///
/// Set-membership pose estimation [x, y, heading] from bearings relative to the heading
/// (SPEC 4). `prior_position` is a 2-D Box; `prior_heading` a HeadingInterval, a pair
/// (lower, upper) read counter-clockwise, or None (unknown: the whole circle).
///
/// Guarantee (robust=False): if the pose starts in the prior and every bound holds, the true
/// position is in `.position` and the true heading in `.heading` after every call; an
/// inconsistent measurement raises EmptySetError naming it and leaves the state unchanged.
/// robust=True: inconsistent measurements are skipped and recorded in `.outliers` as
/// (step, i, j) for a pair, (step, i, None) for a single bearing; the guarantee then holds
/// for the inlier measurements only.
#[pyclass(module = "smest._core", name = "PoseEstimator")]
pub struct PyPoseEstimator {
    inner: PoseEstimator,
}

estimator_class! {
    PyPoseEstimator;
    /// Skipped inconsistent measurements (robust mode): (step, i, j) for a pair,
    /// (step, i, None) for a single bearing.
    outliers;
    #[new]
    #[pyo3(signature = (landmarks, prior_position, prior_heading=None, robust=None))]
    fn new(
        py: Python<'_>,
        landmarks: PointList<'_>,
        prior_position: &Bound<'_, PyAny>,
        prior_heading: Option<&Bound<'_, PyAny>>,
        robust: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let lm = landmarks_arg(&landmarks)?;
        let pos = box2_arg(py, prior_position, "prior_position")?;
        let heading = heading_arg(py, prior_heading)?;
        let robust = flag(robust, "robust", false)?;
        let inner = guarded(py, || PoseEstimator::new(lm, pos, heading, robust))?;
        Ok(PyPoseEstimator { inner })
    }

    /// predict(u, eps): time update (3.11) of the pose box: world-frame increment
    /// u = [dx, dy, dtheta] with bounds eps = [ex, ey, etheta] (scalar or length 3).
    fn predict(&mut self, py: Python<'_>, u: Vector<'_>, eps: PerItem<'_>) -> PyResult<()> {
        let u = u.get("u", Some(3))?;
        let e = eps.get("eps", 3)?;
        let inner = &mut self.inner;
        guarded(py, || inner.predict([u[0], u[1], u[2]], [e[0], e[1], e[2]]))
    }

    /// update(bearings, eps, refine="sequential", max_iter=10, min_gain=1e-3): rings from the
    /// bearing differences (all pairs), heading interval (3.32), then the refinement loop
    /// (3.34)-(3.35): "lp" (exact LP (3.36)-(3.37), clarabel), "sequential" (one wedge at a
    /// time, O(m)) or None; it stops when an iteration reduces the area by less than
    /// `min_gain` (relative) or after `max_iter` iterations.
    #[pyo3(
        signature = (bearings, eps, refine=Some(RefineArg(RefineMode::Sequential)), max_iter=None, min_gain=None),
        text_signature = "($self, bearings, eps, refine='sequential', max_iter=None, min_gain=None)"
    )]
    fn update(
        &mut self,
        py: Python<'_>,
        bearings: Vector<'_>,
        eps: PerItem<'_>,
        refine: Option<RefineArg>,
        max_iter: Option<&Bound<'_, PyAny>>,
        min_gain: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let m = self.inner.landmarks().len();
        let b = bearings.get("bearings", Some(m))?;
        let e = eps.get("eps", m)?;
        let mode = refine.map_or(RefineMode::None, |r| r.0);
        let max_iter = positive_count(max_iter, "max_iter", 10)?;
        let min_gain = match min_gain {
            Some(g) if !g.is_none() => number(g, "min_gain")?,
            _ => 1e-3,
        };
        let params = RefineParams {
            mode,
            max_iter,
            min_gain,
        };
        let inner = &mut self.inner;
        let r = detached_empty(py, || inner.update(b.as_slice(), &e, params))?;
        r.map_err(|err| empty_error(py, err, |k| pair_name(m, k)))
    }

    /// The position box R_l.
    #[getter]
    fn position(&self) -> PyBox {
        box_out(self.inner.position())
    }
    /// The heading interval R_o (wrap-aware).
    #[getter]
    fn heading(&self) -> PyHeadingInterval {
        PyHeadingInterval {
            inner: self.inner.heading(),
            line: None,
        }
    }
    /// Nominal pose [x, y, heading]: the box centre and the interval centre.
    #[getter]
    fn center<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let c = self.inner.position().center();
        PyArray1::from_slice(py, &[c.x, c.y, self.inner.heading().center()])
    }
    /// Refinement iterations run by the last update.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.last_iterations()
    }
    fn __repr__(&self) -> String {
        let c = self.inner.position().center();
        format!(
            "PoseEstimator(m={}, center=[{}, {}], heading={})",
            self.inner.landmarks().len(),
            c.x,
            c.y,
            self.inner.heading().center()
        )
    }
}

/// Run with the interpreter released; core errors stay core errors (so that an empty set can
/// be described by the caller); a panic becomes `smest.InternalError` (through `detached`).
fn detached_empty(
    py: Python<'_>,
    f: impl FnOnce() -> smest_core::Result<()> + Send,
) -> PyResult<Result<(), Error>> {
    let mut out = Ok(());
    detached(py, || {
        out = f();
        Ok(())
    })?;
    Ok(out)
}
