//! Bindings of set-membership SLAM (SPEC 5, issue 4): the `Slam` class and the odometry
//! helpers. Thin: convert, validate, call `smest_core::slam`, map errors.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use smest_core::nalgebra::{Matrix2, Vector2};
use smest_core::slam::{
    odometry, Displacements, RangeBearingBatch, SlamCheckpoint, SlamLog, SlamOutlier,
    SlamOutlierStage, SlamSet,
};
use smest_core::{
    Box2, Parallelogram, Parallelotope as CoreParallelotope, Shape, Slam, SlamMethod, SlamOptions,
};

use crate::convert::{flag, number, text, vector};
use crate::errors::{detached, guarded, raise, shape_error, to_py};
use crate::sets::{PyBox, PyParallelotope};

/// Conversion of the planar SLAM sets to and from the Python set classes.
trait PySet: SlamSet {
    fn to_py(&self, py: Python<'_>) -> PyResult<Py<PyAny>>;
    fn from_py(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self>;
}

fn par_to_core(p: &Parallelogram) -> smest_core::Result<CoreParallelotope> {
    Ok(CoreParallelotope::from(p))
}

fn planar(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Parallelogram> {
    let p = crate::sets::as_parallelotope(py, obj, what)?;
    crate::sets::check_dim(py, p.dim(), 2, what)?;
    let c = Vector2::new(p.center()[0], p.center()[1]);
    let t = Matrix2::from_column_slice(p.generators().as_slice());
    let s = p
        .carried_strip_form()
        .map(|s| Matrix2::from_column_slice(s.as_slice()));
    guarded(py, || Parallelogram::from_checkpoint(c, t, s))
}

impl PySet for Box2 {
    fn to_py(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        Ok(Py::new(py, crate::sets::box2_out(py, self)?)?.into_any())
    }
    fn from_py(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self> {
        if let Ok(b) = obj.cast::<PyBox>() {
            let b = &b.get().inner;
            crate::sets::check_dim(py, b.dim(), 2, what)?;
            let (c, h) = (b.center(), b.half_widths());
            return guarded(py, || {
                Box2::from_center(Vector2::new(c[0], c[1]), Vector2::new(h[0], h[1]))
            });
        }
        Ok(planar(py, obj, what)?.bounding_box())
    }
}

impl PySet for Parallelogram {
    fn to_py(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let inner = guarded(py, || par_to_core(self))?;
        Ok(Py::new(py, PyParallelotope { inner })?.into_any())
    }
    fn from_py(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self> {
        planar(py, obj, what)
    }
}

/// The filter of either class.
#[derive(Clone)]
enum Inner {
    Box(Slam<Box2>),
    Par(Slam<Parallelogram>),
}

macro_rules! dispatch {
    ($inner:expr, $s:ident => $body:expr) => {
        match $inner {
            Inner::Box($s) => $body,
            Inner::Par($s) => $body,
        }
    };
}

/// Slam(shape="box", n_landmarks=None, landmark_priors=None, robust=False, nearest=None,
/// start=None, method="tight")
///
/// Set-membership SLAM with a compass (SPEC 5): the robot position and each landmark are
/// kept as planar sets, boxes (Table 4.1) or parallelograms (Table 4.2). The frame is the
/// robot's start: the robot set starts as the point (0, 0) unless `start` (a Box or
/// Parallelotope containing the true start) is given. Landmarks are unbounded until first
/// seen, unless `landmark_priors` gives a prior: one set for every landmark (a bounded
/// environment) or a sequence of sets / None, one per landmark.
///
/// `n_landmarks=None` lets the map grow as new ids appear (ids are 0-based integers).
/// `robust=True` flags and skips a measurement that would empty the robot's or its
/// landmark's set (see `.outliers`); otherwise such data raise EmptySetError and change
/// nothing. `nearest=m_bar` uses only the m_bar measurements of smallest range per update.
/// `method` (parallelotopes only): "tight" (the default: exact-support strips, tighter than
/// the source's table) or "table-4.2" (Table 4.2 literally: Proposition 4.3 rectangles,
/// Theorem 3.1 sums, two-strip Theorem 2.6 intersections).
///
/// Guarantee: if the start is in the start set, every displacement error and every
/// measurement used respects its bound and every prior contains its landmark, the true robot
/// position is in `.robot` and every bounded landmark in its set after every call.
/// Cost O(measurements) per update, independent of the number of landmarks.
#[pyclass(module = "smest._core", name = "Slam")]
#[derive(Clone)]
pub struct PySlam {
    inner: Inner,
    growable: bool,
    /// The prior given to every landmark (also to those added by growing the map).
    default_prior: Option<Parallelogram>,
}

fn shape_of(py: Python<'_>, s: &str) -> PyResult<Shape> {
    match s {
        "box" => Ok(Shape::Box),
        "parallelotope" => Ok(Shape::Parallelotope),
        other => Err(shape_error(
            py,
            format!("shape: expected 'box' or 'parallelotope', got {other:?}"),
        )),
    }
}

/// The parallelogram method (SPEC 5.2): "tight" (the default) or "table-4.2" (Table 4.2
/// literally).
fn method_of(py: Python<'_>, s: &str) -> PyResult<SlamMethod> {
    match s {
        "tight" => Ok(SlamMethod::Tight),
        "table-4.2" => Ok(SlamMethod::Table42),
        other => Err(raise(
            py,
            "InvalidInputError",
            format!("method: expected 'tight' or 'table-4.2', got {other:?}"),
        )),
    }
}

fn method_name(m: SlamMethod) -> &'static str {
    match m {
        SlamMethod::Tight => "tight",
        SlamMethod::Table42 => "table-4.2",
    }
}

fn nearest_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => crate::convert::positive_count(Some(o), "nearest", 1).map(Some),
    }
}

/// Non-negative integer ids (given as any numeric array; each must be an exact integer).
fn ids_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<usize>> {
    let py = obj.py();
    let v = vector(obj, what, None)?;
    v.iter()
        .enumerate()
        .map(|(j, x)| {
            if *x < 0.0 || x.fract() != 0.0 || *x > u32::MAX as f64 {
                Err(raise(
                    py,
                    "InvalidInputError",
                    format!("{what}[{j}] = {x}: expected a non-negative integer"),
                ))
            } else {
                Ok(*x as usize)
            }
        })
        .collect()
}

/// A per-measurement array: a scalar is broadcast to `k` values.
fn per_item(obj: &Bound<'_, PyAny>, what: &str, k: usize) -> PyResult<Vec<f64>> {
    let v = vector(obj, what, None)?;
    let scalar = numpy_ndim(obj)? == 0;
    if scalar {
        Ok(vec![v[0]; k])
    } else if v.len() == k {
        Ok(v.as_slice().to_vec())
    } else {
        Err(shape_error(
            obj.py(),
            format!(
                "{what}: expected a scalar or length {k}, got length {}",
                v.len()
            ),
        ))
    }
}

fn numpy_ndim(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    let np = obj.py().import("numpy")?;
    np.call_method1("ndim", (obj,))?.extract()
}

/// A (k, 2) array (a (2,) array is broadcast when `broadcast`).
fn points2(
    obj: &Bound<'_, PyAny>,
    what: &str,
    k: usize,
    broadcast: bool,
) -> PyResult<Vec<Vector2<f64>>> {
    let py = obj.py();
    let nd = numpy_ndim(obj)?;
    if broadcast && nd <= 1 {
        let v = if nd == 0 {
            let x = vector(obj, what, Some(1))?[0];
            Vector2::new(x, x)
        } else {
            let v = vector(obj, what, Some(2))?;
            Vector2::new(v[0], v[1])
        };
        return Ok(vec![v; k]);
    }
    let m = crate::convert::matrix(obj, what, Some(k), Some(2)).map_err(|e| {
        if nd == 2 {
            e
        } else {
            shape_error(py, format!("{what}: expected shape ({k}, 2)"))
        }
    })?;
    Ok((0..k).map(|i| Vector2::new(m[(i, 0)], m[(i, 1)])).collect())
}

/// A (k, 2, 2) array of generator matrices.
fn generators3(obj: &Bound<'_, PyAny>, what: &str, k: usize) -> PyResult<Vec<Matrix2<f64>>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let a = np
        .call_method1("asarray", (obj, "float64"))
        .map_err(|_| shape_error(py, format!("{what}: expected an array of numbers")))?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if shape != [k, 2, 2] {
        return Err(shape_error(
            py,
            format!("{what}: expected shape ({k}, 2, 2), got {shape:?}"),
        ));
    }
    let flat = vector(&a.call_method1("reshape", (-1,))?, what, Some(4 * k))?;
    Ok((0..k)
        .map(|i| {
            let f = &flat.as_slice()[4 * i..4 * i + 4];
            Matrix2::new(f[0], f[1], f[2], f[3]) // row-major (k, 2, 2)
        })
        .collect())
}

/// The measurement arrays of one call as the core's owned batch.
fn parse_meas(
    ids: &Bound<'_, PyAny>,
    ranges: &Bound<'_, PyAny>,
    bearings: &Bound<'_, PyAny>,
    eps_range: &Bound<'_, PyAny>,
    eps_bearing: &Bound<'_, PyAny>,
) -> PyResult<RangeBearingBatch> {
    let ids = ids_arg(ids, "ids")?;
    let k = ids.len();
    Ok(RangeBearingBatch {
        ranges: per_item(ranges, "ranges", k)?,
        bearings: per_item(bearings, "bearings", k)?,
        eps_range: per_item(eps_range, "eps_range", k)?,
        eps_bearing: per_item(eps_bearing, "eps_bearing", k)?,
        ids,
    })
}

fn outlier_dict<'py>(py: Python<'py>, o: &SlamOutlier) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("step", o.step)?;
    d.set_item("measurement", o.measurement)?;
    d.set_item("landmark", o.landmark)?;
    d.set_item("kind", o.stage.name())?;
    Ok(d)
}

/// Per-step records of `run`.
#[derive(Default)]
struct Trace {
    center: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    area: Vec<f64>,
    generators: Vec<f64>,
    outliers: Vec<i64>,
}

fn record<S: SlamSet>(t: &mut Trace, s: &Slam<S>, before: usize) {
    let r = s.robot();
    let c = r.center();
    let b = r.bounding_box();
    let (lo, hi) = (b.lower(), b.upper());
    t.center.extend_from_slice(&[c.x, c.y]);
    t.lower.extend_from_slice(&[lo.x, lo.y]);
    t.upper.extend_from_slice(&[hi.x, hi.y]);
    t.area.push(r.area());
    let mut row = [0.0; 11];
    r.write_row(&mut row);
    let g = if S::STRIDE == 4 {
        [row[2], 0.0, 0.0, row[3]]
    } else {
        [row[2], row[4], row[3], row[5]] // column-major T -> row-major
    };
    t.generators.extend_from_slice(&g);
    t.outliers.push((s.outliers().len() - before) as i64);
}

impl PySlam {
    fn grow_for(&mut self, py: Python<'_>, ids: &[usize]) -> PyResult<()> {
        let need = ids.iter().map(|i| i + 1).max().unwrap_or(0);
        let have = dispatch!(&self.inner, s => s.n_landmarks());
        if need <= have || !self.growable {
            return Ok(());
        }
        let prior = self.default_prior.clone();
        dispatch!(&mut self.inner, s => {
            let mut t = s.clone();
            t.grow_landmarks(need);
            if let Some(p) = &prior {
                for i in have..need {
                    guarded(py, || t.set_prior(i, SlamSet::from_parallelogram(p)))?;
                }
            }
            *s = t;
        });
        Ok(())
    }

    fn landmarks_dict<'py, S: PySet>(py: Python<'py>, s: &Slam<S>) -> PyResult<Bound<'py, PyDict>> {
        let m = s.n_landmarks();
        let mut bounded = Vec::with_capacity(m);
        let mut center = Array2::<f64>::from_elem((m, 2), f64::NAN);
        let mut lower = Array2::<f64>::from_elem((m, 2), f64::NEG_INFINITY);
        let mut upper = Array2::<f64>::from_elem((m, 2), f64::INFINITY);
        let mut area = Array1::<f64>::from_elem(m, f64::INFINITY);
        let mut gens = Array3::<f64>::from_elem((m, 2, 2), f64::NAN);
        for i in 0..m {
            let set = s.landmark(i);
            bounded.push(set.is_some());
            if let Some(l) = set {
                let c = l.center();
                let b = l.bounding_box();
                let mut row = [0.0; 11];
                l.write_row(&mut row);
                let g = if S::STRIDE == 4 {
                    [row[2], 0.0, 0.0, row[3]]
                } else {
                    [row[2], row[4], row[3], row[5]]
                };
                for j in 0..2 {
                    center[(i, j)] = c[j];
                    lower[(i, j)] = b.lower()[j];
                    upper[(i, j)] = b.upper()[j];
                    gens[(i, j, 0)] = g[2 * j];
                    gens[(i, j, 1)] = g[2 * j + 1];
                }
                area[i] = l.area();
            }
        }
        let d = PyDict::new(py);
        d.set_item("bounded", PyArray1::from_vec(py, bounded))?;
        d.set_item("center", PyArray2::from_owned_array(py, center))?;
        d.set_item("lower", PyArray2::from_owned_array(py, lower))?;
        d.set_item("upper", PyArray2::from_owned_array(py, upper))?;
        d.set_item("generators", PyArray3::from_owned_array(py, gens))?;
        d.set_item("area", PyArray1::from_owned_array(py, area))?;
        Ok(d)
    }

    fn build<S: PySet>(
        py: Python<'_>,
        n: usize,
        options: SlamOptions,
        start: Option<&Bound<'_, PyAny>>,
        priors: &[Option<Parallelogram>],
        default_prior: &Option<Parallelogram>,
    ) -> PyResult<Slam<S>> {
        let mut s = match start {
            Some(st) if !st.is_none() => {
                let set = S::from_py(py, st, "start")?;
                guarded(py, || Slam::with_start(set, n, options))?
            }
            _ => guarded(py, || Slam::new(n, options))?,
        };
        for i in 0..n {
            let p = priors
                .get(i)
                .cloned()
                .flatten()
                .or_else(|| default_prior.clone());
            if let Some(p) = p {
                guarded(py, || s.set_prior(i, S::from_parallelogram(&p)))?;
            }
        }
        Ok(s)
    }
}

#[pymethods]
impl PySlam {
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (shape=None, n_landmarks=None, landmark_priors=None, robust=None, nearest=None, start=None, method=None))]
    fn new(
        py: Python<'_>,
        shape: Option<&Bound<'_, PyAny>>,
        n_landmarks: Option<&Bound<'_, PyAny>>,
        landmark_priors: Option<&Bound<'_, PyAny>>,
        robust: Option<&Bound<'_, PyAny>>,
        nearest: Option<&Bound<'_, PyAny>>,
        start: Option<&Bound<'_, PyAny>>,
        method: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let shape = shape_of(py, &text(shape, "shape", "box")?)?;
        let method = method_of(py, &text(method, "method", "tight")?)?;
        let robust = flag(robust, "robust", false)?;
        let nearest = nearest_arg(nearest)?;
        let options = SlamOptions {
            robust,
            nearest,
            method,
        };
        let n_given = match n_landmarks {
            Some(o) if !o.is_none() => {
                if o.is_instance_of::<pyo3::types::PyBool>() {
                    return Err(shape_error(py, "n_landmarks: expected an integer".into()));
                }
                let v: i64 = o
                    .extract()
                    .map_err(|_| shape_error(py, "n_landmarks: expected an integer".into()))?;
                if v < 0 {
                    return Err(raise(
                        py,
                        "NegativeBoundError",
                        format!("n_landmarks must be non-negative, got {v}"),
                    ));
                }
                Some(v as usize)
            }
            _ => None,
        };
        // Priors: one set for all, or one entry (set or None) per landmark.
        let mut per: Vec<Option<Parallelogram>> = Vec::new();
        let mut default_prior = None;
        if let Some(p) = landmark_priors.filter(|p| !p.is_none()) {
            if p.cast::<PyBox>().is_ok() || p.cast::<PyParallelotope>().is_ok() {
                default_prior = Some(planar(py, p, "landmark_priors")?);
            } else {
                let items: Vec<Bound<'_, PyAny>> = p
                    .try_iter()
                    .map_err(|_| {
                        shape_error(
                            py,
                            "landmark_priors: expected a Box, a Parallelotope or a sequence of them (or None)"
                                .into(),
                        )
                    })?
                    .collect::<PyResult<_>>()?;
                for (i, it) in items.iter().enumerate() {
                    per.push(if it.is_none() {
                        None
                    } else {
                        Some(planar(py, it, &format!("landmark_priors[{i}]"))?)
                    });
                }
                if let Some(n) = n_given {
                    if n != per.len() {
                        return Err(shape_error(
                            py,
                            format!(
                                "landmark_priors: expected {n} entries (n_landmarks), got {}",
                                per.len()
                            ),
                        ));
                    }
                }
            }
        }
        let n = n_given.unwrap_or(per.len());
        let inner = match shape {
            Shape::Box => Inner::Box(Self::build(py, n, options, start, &per, &default_prior)?),
            Shape::Parallelotope => {
                Inner::Par(Self::build(py, n, options, start, &per, &default_prior)?)
            }
            Shape::Zonotope => return Err(to_py(py, shape.unsupported("Slam"))),
        };
        Ok(PySlam {
            inner,
            growable: n_given.is_none(),
            default_prior,
        })
    }

    /// predict(u, eps_u): step 1 of Tables 4.1 / 4.2, p <- p + u + w with |w_i| <= eps_u[i]
    /// (u in the world frame; eps_u a scalar or a pair).
    fn predict(
        &mut self,
        py: Python<'_>,
        u: &Bound<'_, PyAny>,
        eps_u: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let u = vector(u, "u", Some(2))?;
        let e = points2(eps_u, "eps_u", 1, true)?[0];
        let u = Vector2::new(u[0], u[1]);
        dispatch!(&mut self.inner, s => guarded(py, || s.predict(&u, &e)))
    }

    /// predict_set(displacement): step 1 with a displacement set (a Parallelotope or Box in
    /// the world frame, e.g. from `world_displacement`).
    fn predict_set(&mut self, py: Python<'_>, displacement: &Bound<'_, PyAny>) -> PyResult<()> {
        let d = planar(py, displacement, "displacement")?;
        dispatch!(&mut self.inner, s => guarded(py, || s.predict_set(&d)))
    }

    /// update(ids, ranges, bearings, eps_range, eps_bearing) -> int: steps 2-3 for one scan.
    /// Bearings are absolute (compass frame), radians. The bounds are scalars or one per
    /// measurement. Returns the number of outliers flagged (robust mode). Strict mode: data
    /// that empty a set raise EmptySetError (with .measurement and .step); nothing changes.
    fn update(
        &mut self,
        py: Python<'_>,
        ids: &Bound<'_, PyAny>,
        ranges: &Bound<'_, PyAny>,
        bearings: &Bound<'_, PyAny>,
        eps_range: &Bound<'_, PyAny>,
        eps_bearing: &Bound<'_, PyAny>,
    ) -> PyResult<usize> {
        let z = parse_meas(ids, ranges, bearings, eps_range, eps_bearing)?;
        self.grow_for(py, &z.ids)?;
        dispatch!(&mut self.inner, s => detached(py, || s.update(&z.view())))
    }

    /// run(u, eps_u, steps, ids, ranges, bearings, eps_range, eps_bearing, *, generators=None)
    /// -> dict: a whole log in one call (the interpreter is released).
    ///
    /// Step k predicts with u[k] (shape (K, 2)) and eps_u (a scalar, a pair or (K, 2)) — or,
    /// with `generators` (K, 2, 2) and eps_u=None, with the set P(generators[k], u[k]) —
    /// then updates with the measurements j whose steps[j] == k (`steps` non-decreasing).
    /// Returns per-step arrays of the robot set: "center", "lower", "upper" (K, 2), "area"
    /// (K,), "generators" (K, 2, 2) and "outliers" (K,) flagged at that step. At the first
    /// inconsistent step (strict mode) raises EmptySetError; the state is then that after
    /// the previous step.
    #[pyo3(signature = (u, eps_u, steps, ids, ranges, bearings, eps_range, eps_bearing, *, generators=None))]
    #[allow(clippy::too_many_arguments)]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        eps_u: Option<&Bound<'py, PyAny>>,
        steps: &Bound<'py, PyAny>,
        ids: &Bound<'py, PyAny>,
        ranges: &Bound<'py, PyAny>,
        bearings: &Bound<'py, PyAny>,
        eps_range: &Bound<'py, PyAny>,
        eps_bearing: &Bound<'py, PyAny>,
        generators: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let nd = numpy_ndim(u)?;
        if nd != 2 {
            return Err(shape_error(
                py,
                format!("u: expected shape (K, 2), got {nd}-D"),
            ));
        }
        let k_steps = vector(&u.call_method1("reshape", (-1,))?, "u", None)?.len() / 2;
        let us = points2(u, "u", k_steps, false)?;
        let generators = generators.filter(|g| !g.is_none());
        let eps_u = eps_u.filter(|e| !e.is_none());
        let sets: Option<Vec<Parallelogram>> = match (generators, eps_u) {
            (Some(g), None) => {
                let gs = generators3(g, "generators", k_steps)?;
                let mut out = Vec::with_capacity(k_steps);
                for (c, t) in us.iter().zip(gs) {
                    out.push(guarded(py, || Parallelogram::new(*c, t))?);
                }
                Some(out)
            }
            (None, Some(_)) => None,
            _ => {
                return Err(raise(
                    py,
                    "InvalidInputError",
                    "run: give exactly one of eps_u and generators".into(),
                ))
            }
        };
        let eps = match eps_u {
            Some(e) => points2(e, "eps_u", k_steps, true)?,
            None => Vec::new(),
        };
        let z = parse_meas(ids, ranges, bearings, eps_range, eps_bearing)?;
        let step_of = ids_arg(steps, "steps")?;
        if step_of.len() != z.ids.len() {
            return Err(shape_error(
                py,
                format!(
                    "steps: expected length {}, got {}",
                    z.ids.len(),
                    step_of.len()
                ),
            ));
        }
        let mut starts = vec![0usize; k_steps + 1];
        for (j, &k) in step_of.iter().enumerate() {
            if k >= k_steps || (j > 0 && k < step_of[j - 1]) {
                return Err(raise(
                    py,
                    "InvalidInputError",
                    format!(
                        "steps[{j}] = {k}: expected non-decreasing step indices below {k_steps}"
                    ),
                ));
            }
            starts[k + 1] += 1;
        }
        for k in 0..k_steps {
            starts[k + 1] += starts[k];
        }
        self.grow_for(py, &z.ids)?;
        let log = SlamLog {
            displacements: match &sets {
                Some(s) => Displacements::Sets(s),
                None => Displacements::Boxes {
                    u: &us,
                    eps_u: &eps,
                },
            },
            starts: &starts,
            measurements: z.view(),
        };
        let mut trace = Trace::default();
        let t = &mut trace;
        dispatch!(&mut self.inner, s => detached(py, || {
            let mut before = s.outliers().len();
            s.run(&log, |_, f| {
                record(t, f, before);
                before = f.outliers().len();
            })
        }))?;
        let k = trace.area.len();
        let d = PyDict::new(py);
        let shape_err = |e: numpy::ndarray::ShapeError| raise(py, "InternalError", e.to_string());
        let arr2 = |v: Vec<f64>| Array2::from_shape_vec((k, 2), v).map_err(shape_err);
        d.set_item(
            "center",
            PyArray2::from_owned_array(py, arr2(trace.center)?),
        )?;
        d.set_item("lower", PyArray2::from_owned_array(py, arr2(trace.lower)?))?;
        d.set_item("upper", PyArray2::from_owned_array(py, arr2(trace.upper)?))?;
        d.set_item("area", PyArray1::from_vec(py, trace.area))?;
        d.set_item(
            "generators",
            PyArray3::from_owned_array(
                py,
                Array3::from_shape_vec((k, 2, 2), trace.generators).map_err(shape_err)?,
            ),
        )?;
        d.set_item("outliers", PyArray1::from_vec(py, trace.outliers))?;
        Ok(d)
    }

    /// The robot position set R_p(k|k) (Box or Parallelotope).
    #[getter]
    fn robot(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        dispatch!(&self.inner, s => s.robot().to_py(py))
    }

    /// landmark(i): the set of landmark i, or None while it is unbounded.
    fn landmark(&self, py: Python<'_>, i: &Bound<'_, PyAny>) -> PyResult<Option<Py<PyAny>>> {
        let i = ids_arg(i, "i")?;
        let m = dispatch!(&self.inner, s => s.n_landmarks());
        if i.len() != 1 || i[0] >= m {
            return Err(raise(
                py,
                "InvalidInputError",
                format!("i: expected one landmark id below {m}"),
            ));
        }
        dispatch!(&self.inner, s => s.landmark(i[0]).map(|l| l.to_py(py)).transpose())
    }

    /// Every landmark at once, as arrays: "bounded" (m,) bool, "center" (m, 2) (NaN when
    /// unbounded), "lower" / "upper" (m, 2) bounding boxes (-inf / +inf when unbounded),
    /// "generators" (m, 2, 2) (diagonal for boxes; NaN when unbounded), "area" (m,)
    /// (inf when unbounded).
    #[getter]
    fn landmarks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        dispatch!(&self.inner, s => Self::landmarks_dict(py, s))
    }

    /// The outliers flagged so far (robust mode): dicts with "step" (predictions made before
    /// the update), "measurement" (index in its update / step), "landmark" and "kind"
    /// ("robot", "landmark" or "range": which set it would have emptied).
    #[getter]
    fn outliers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for o in dispatch!(&self.inner, s => s.outliers()) {
            list.append(outlier_dict(py, o)?)?;
        }
        Ok(list)
    }

    /// "box" or "parallelotope".
    #[getter]
    fn shape(&self) -> &'static str {
        match self.inner {
            Inner::Box(_) => "box",
            Inner::Par(_) => "parallelotope",
        }
    }

    /// Number of landmarks in the map.
    #[getter]
    fn n_landmarks(&self) -> usize {
        dispatch!(&self.inner, s => s.n_landmarks())
    }

    /// Number of predictions made so far.
    #[getter]
    fn steps(&self) -> usize {
        dispatch!(&self.inner, s => s.step())
    }

    /// Whether robust mode is on.
    #[getter]
    fn robust(&self) -> bool {
        dispatch!(&self.inner, s => s.options().robust)
    }

    /// The parallelogram method: "tight" (default) or "table-4.2" (Table 4.2 literally).
    #[getter]
    fn method(&self) -> &'static str {
        dispatch!(&self.inner, s => method_name(s.options().method))
    }

    /// m_bar (None: every measurement is used).
    #[getter]
    fn nearest(&self) -> Option<usize> {
        dispatch!(&self.inner, s => s.options().nearest)
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    fn __repr__(&self) -> String {
        let (m, b, k, a) = dispatch!(&self.inner, s => (
            s.n_landmarks(), s.map().bounded_count(), s.step(), s.robot().area()
        ));
        format!(
            "Slam(shape={:?}, landmarks={m} ({b} bounded), steps={k}, robot_area={a:e})",
            self.shape()
        )
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let f = py.import("smest._core")?.getattr("_restore_slam")?;
        let c: SlamCheckpoint = dispatch!(&self.inner, s => s.checkpoint());
        let stride = c.robot.len();
        let m = c.bounded.len();
        let lm = Array2::from_shape_vec((m, stride), c.landmarks)
            .map_err(|e| raise(py, "InternalError", e.to_string()))?;
        let out = Array2::from_shape_fn((c.outliers.len(), 4), |(i, j)| {
            let o = &c.outliers[i];
            [o.step, o.measurement, o.landmark, o.stage.code() as usize][j] as i64
        });
        let prior = match &self.default_prior {
            Some(p) => {
                let mut row = vec![0.0; 11];
                p.write_row(&mut row);
                PyArray1::from_vec(py, row).into_any()
            }
            None => py.None().into_bound(py),
        };
        let args = PyTuple::new(
            py,
            [
                self.shape().into_pyobject(py)?.into_any(),
                c.step.into_pyobject(py)?.into_any(),
                c.options.robust.into_pyobject(py)?.to_owned().into_any(),
                c.options.nearest.into_pyobject(py)?.into_any(),
                self.growable.into_pyobject(py)?.to_owned().into_any(),
                PyArray1::from_vec(py, c.robot).into_any(),
                PyArray1::from_vec(py, c.bounded).into_any(),
                PyArray2::from_owned_array(py, lm).into_any(),
                PyArray2::from_owned_array(py, out).into_any(),
                prior,
                method_name(c.options.method).into_pyobject(py)?.into_any(),
            ],
        )?;
        Ok((f, args))
    }
}

/// Restore a pickled Slam exactly.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn _restore_slam(
    py: Python<'_>,
    shape: &str,
    step: usize,
    robust: bool,
    nearest: Option<usize>,
    growable: bool,
    robot: Vec<f64>,
    bounded: Vec<bool>,
    landmarks: Vec<Vec<f64>>,
    outliers: Vec<Vec<i64>>,
    default_prior: Option<Vec<f64>>,
    method: &str,
) -> PyResult<PySlam> {
    let shape = shape_of(py, shape)?;
    let method = method_of(py, method)?;
    let mut outs = Vec::with_capacity(outliers.len());
    for o in &outliers {
        let stage = (o.len() == 4 && o.iter().all(|v| *v >= 0))
            .then(|| SlamOutlierStage::from_code(o[3] as u8))
            .flatten()
            .ok_or_else(|| raise(py, "InvalidInputError", "outliers: bad record".into()))?;
        outs.push(SlamOutlier {
            step: o[0] as usize,
            measurement: o[1] as usize,
            landmark: o[2] as usize,
            stage,
        });
    }
    let c = SlamCheckpoint {
        shape,
        step,
        options: SlamOptions {
            robust,
            nearest,
            method,
        },
        robot,
        bounded,
        landmarks: landmarks.concat(),
        outliers: outs,
    };
    let default_prior = default_prior
        .map(|r| guarded(py, || <Parallelogram as SlamSet>::read_row(&r)))
        .transpose()?;
    let inner = match shape {
        Shape::Box => Inner::Box(guarded(py, || Slam::restore(&c))?),
        Shape::Parallelotope => Inner::Par(guarded(py, || Slam::restore(&c))?),
        Shape::Zonotope => return Err(to_py(py, shape.unsupported("Slam"))),
    };
    Ok(PySlam {
        inner,
        growable,
        default_prior,
    })
}

/// world_displacement(body, eps_body, heading, eps_heading) -> Parallelotope: the guaranteed
/// world-frame displacement of a body-frame displacement body ± eps_body (forward, left)
/// made from a heading in heading ± eps_heading (a compass reading and its bound). The
/// rectangle R(heading) B{X}, X = { R(d) b : |d| <= eps_heading, b in the body box }, whose
/// extent in the heading frame is exact. For Slam.predict_set.
#[pyfunction]
pub fn world_displacement(
    py: Python<'_>,
    body: &Bound<'_, PyAny>,
    eps_body: &Bound<'_, PyAny>,
    heading: &Bound<'_, PyAny>,
    eps_heading: &Bound<'_, PyAny>,
) -> PyResult<PyParallelotope> {
    let b = vector(body, "body", Some(2))?;
    let e = points2(eps_body, "eps_body", 1, true)?[0];
    let h = number(heading, "heading")?;
    let eh = number(eps_heading, "eps_heading")?;
    let p = guarded(py, || {
        odometry::world_displacement(&Vector2::new(b[0], b[1]), &e, h, eh)
    })?;
    Ok(PyParallelotope {
        inner: guarded(py, || par_to_core(&p))?,
    })
}

/// world_displacements(body, eps_body, heading, eps_heading) -> (centers, generators): the
/// same for a whole log, body (K, 2), eps_body a scalar, pair or (K, 2), heading (K,),
/// eps_heading a scalar or (K,). Returns centers (K, 2) and generators (K, 2, 2), ready for
/// Slam.run(centers, None, ..., generators=generators).
#[pyfunction]
pub fn world_displacements<'py>(
    py: Python<'py>,
    body: &Bound<'py, PyAny>,
    eps_body: &Bound<'py, PyAny>,
    heading: &Bound<'py, PyAny>,
    eps_heading: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray3<f64>>)> {
    let h = vector(heading, "heading", None)?;
    let k = h.len();
    let b = points2(body, "body", k, false)?;
    let e = points2(eps_body, "eps_body", k, true)?;
    let eh = per_item(eps_heading, "eps_heading", k)?;
    let sets = detached(py, || {
        (0..k)
            .map(|i| odometry::world_displacement(&b[i], &e[i], h[i], eh[i]))
            .collect::<smest_core::Result<Vec<_>>>()
    })?;
    let c = Array2::from_shape_fn((k, 2), |(i, j)| sets[i].center()[j]);
    let g = Array3::from_shape_fn((k, 2, 2), |(i, r, col)| sets[i].generators()[(r, col)]);
    Ok((
        PyArray2::from_owned_array(py, c),
        PyArray3::from_owned_array(py, g),
    ))
}

/// velocity_displacement(v, omega, dt, eps_v, eps_omega, heading, eps_heading) ->
/// Parallelotope: the guaranteed world-frame displacement of a unicycle at forward speed
/// v ± eps_v and turn rate omega ± eps_omega for dt seconds, from a heading in
/// heading ± eps_heading (the chord v dt sinc(omega dt/2) at angle heading + omega dt/2).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn velocity_displacement(
    py: Python<'_>,
    v: &Bound<'_, PyAny>,
    omega: &Bound<'_, PyAny>,
    dt: &Bound<'_, PyAny>,
    eps_v: &Bound<'_, PyAny>,
    eps_omega: &Bound<'_, PyAny>,
    heading: &Bound<'_, PyAny>,
    eps_heading: &Bound<'_, PyAny>,
) -> PyResult<PyParallelotope> {
    let args = [
        number(v, "v")?,
        number(omega, "omega")?,
        number(dt, "dt")?,
        number(eps_v, "eps_v")?,
        number(eps_omega, "eps_omega")?,
        number(heading, "heading")?,
        number(eps_heading, "eps_heading")?,
    ];
    let p = guarded(py, || {
        odometry::velocity_displacement(
            args[0], args[1], args[2], args[3], args[4], args[5], args[6],
        )
    })?;
    Ok(PyParallelotope {
        inner: guarded(py, || par_to_core(&p))?,
    })
}

/// Adds this module's classes and functions to `smest._core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySlam>()?;
    m.add_function(wrap_pyfunction!(_restore_slam, m)?)?;
    m.add_function(wrap_pyfunction!(world_displacement, m)?)?;
    m.add_function(wrap_pyfunction!(world_displacements, m)?)?;
    m.add_function(wrap_pyfunction!(velocity_displacement, m)?)?;
    Ok(())
}
