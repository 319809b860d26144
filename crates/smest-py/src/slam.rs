//! Bindings of set-membership SLAM (SPEC 5): the `Slam` class and the odometry
//! helpers. Thin: convert, validate, call `smest_core::slam`, map errors.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use smest_core::nalgebra::{Matrix2, Vector2};
use smest_core::slam::{
    odometry, Displacements, RangeBearingBatch, SetSummary, SlamCheckpoint, SlamLog, SlamOutlier,
    SlamSet,
};
use smest_core::{Box2, Parallelogram, Shape, Slam, SlamMethod, SlamOptions};

use crate::args::{
    flag, number, positive_count, Array, Ids, PerItem, PerItemPair, PointList, ShapeArg,
    SlamMethodArg, Vector,
};
use crate::convert::{reduce_by, Reduced};
use crate::errors::{detached, guarded};
use crate::exceptions::{
    InternalError, InvalidInputError, NegativeBoundError, NonFiniteError, ShapeError,
};
use crate::planar::{by_shape, dispatch, planar, ByShape, PySet};
use crate::sets::{parallelogram_out, PyBox, PyParallelotope};

/// The filter of either shape.
type Inner = ByShape<Slam<Box2>, Slam<Parallelogram>>;

/// Slam(shape="box", n_landmarks=None, landmark_priors=None, robust=False, nearest=None,
/// start=None, method="tight", contract=False)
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
/// `contract=True` adds the exact contraction after each intersection: the robot and the
/// landmark are cut to the bounding boxes of their feasible parts given the annular sector
/// (`smest_core::slam::contract`), never larger than the Table 4.1 / 4.2 sets.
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
        Some(o) => positive_count(Some(o), "nearest", 1).map(Some),
    }
}

/// A (k, 2, 2) array of generator matrices.
fn generators3(obj: &Array<'_>, what: &str, k: usize) -> PyResult<Vec<Matrix2<f64>>> {
    let (shape, flat) = obj.get(what, 3)?;
    if shape != [k, 2, 2] {
        return Err(ShapeError::new_err(
            obj.py(),
            format!("{what}: expected shape ({k}, 2, 2), got {shape:?}"),
        ));
    }
    if flat.iter().any(|v| !v.is_finite()) {
        return Err(NonFiniteError::new_err(
            obj.py(),
            format!("{what} contains NaN or infinity"),
        ));
    }
    Ok(flat
        .chunks_exact(4)
        .map(|f| Matrix2::new(f[0], f[1], f[2], f[3])) // row-major (k, 2, 2)
        .collect())
}

/// The measurement arrays of one call as the core's owned batch.
fn parse_meas(
    ids: &Ids<'_>,
    ranges: &PerItem<'_>,
    bearings: &PerItem<'_>,
    eps_range: &PerItem<'_>,
    eps_bearing: &PerItem<'_>,
) -> PyResult<RangeBearingBatch> {
    let ids = ids.get("ids")?;
    let k = ids.len();
    Ok(RangeBearingBatch {
        ranges: ranges.get("ranges", k)?,
        bearings: bearings.get("bearings", k)?,
        eps_range: eps_range.get("eps_range", k)?,
        eps_bearing: eps_bearing.get("eps_bearing", k)?,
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

/// Row-major entries of a 2 x 2 matrix.
fn row_major(g: &Matrix2<f64>) -> [f64; 4] {
    [g[(0, 0)], g[(0, 1)], g[(1, 0)], g[(1, 1)]]
}

fn record<S: SlamSet>(t: &mut Trace, s: &Slam<S>, before: usize) {
    let r = SetSummary::of(s.robot());
    t.center.extend_from_slice(r.center.as_slice());
    t.lower.extend_from_slice(r.lower.as_slice());
    t.upper.extend_from_slice(r.upper.as_slice());
    t.area.push(r.area);
    t.generators.extend_from_slice(&row_major(&r.generators));
    t.outliers.push((s.outliers().len() - before) as i64);
}

impl PySlam {
    /// Grow a map built without `n_landmarks` for the ids of a scan (SPEC 5.3, in the core).
    fn grow_for(&mut self, ids: &[usize]) {
        if self.growable {
            let prior = self.default_prior.as_ref();
            dispatch!(&mut self.inner, s => {
                s.grow_for(ids, prior.map(SlamSet::from_parallelogram).as_ref());
            });
        }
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
                let l = SetSummary::of(l);
                for j in 0..2 {
                    center[(i, j)] = l.center[j];
                    lower[(i, j)] = l.lower[j];
                    upper[(i, j)] = l.upper[j];
                    gens[(i, j, 0)] = l.generators[(j, 0)];
                    gens[(i, j, 1)] = l.generators[(j, 1)];
                }
                area[i] = l.area;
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
        let priors: Vec<Option<S>> = priors
            .iter()
            .map(|p| p.as_ref().map(S::from_parallelogram))
            .collect();
        let default = default_prior.as_ref().map(S::from_parallelogram);
        guarded(py, || s.set_priors(&priors, default.as_ref()))?;
        Ok(s)
    }
}

#[pymethods]
impl PySlam {
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (shape=None, n_landmarks=None, landmark_priors=None, robust=None, nearest=None, start=None, method=None, contract=None))]
    fn new(
        py: Python<'_>,
        shape: Option<ShapeArg>,
        n_landmarks: Option<&Bound<'_, PyAny>>,
        landmark_priors: Option<&Bound<'_, PyAny>>,
        robust: Option<&Bound<'_, PyAny>>,
        nearest: Option<&Bound<'_, PyAny>>,
        start: Option<&Bound<'_, PyAny>>,
        method: Option<SlamMethodArg>,
        contract: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let shape = shape.map_or(Shape::Box, |s| s.0);
        let method = method.map_or(SlamMethod::Tight, |m| m.0);
        let robust = flag(robust, "robust", false)?;
        let nearest = nearest_arg(nearest)?;
        let contract = flag(contract, "contract", false)?;
        let options = SlamOptions {
            robust,
            nearest,
            method,
            contract,
        };
        let n_given = match n_landmarks {
            Some(o) if !o.is_none() => {
                if o.is_instance_of::<pyo3::types::PyBool>() {
                    return Err(ShapeError::new_err(py, "n_landmarks: expected an integer"));
                }
                let v: i64 = o
                    .extract()
                    .map_err(|_| ShapeError::new_err(py, "n_landmarks: expected an integer"))?;
                if v < 0 {
                    return Err(NegativeBoundError::new_err(
                        py,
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
                        ShapeError::new_err(
                            py,
                            "landmark_priors: expected a Box, a Parallelotope or a sequence of them (or None)"
                                ,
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
                        return Err(ShapeError::new_err(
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
        let inner = by_shape!(py, shape, "Slam", S => {
            Self::build::<S>(py, n, options, start, &per, &default_prior)?
        });
        Ok(PySlam {
            inner,
            growable: n_given.is_none(),
            default_prior,
        })
    }

    /// predict(u, eps_u): step 1 of Tables 4.1 / 4.2, p <- p + u + w with |w_i| <= eps_u[i]
    /// (u in the world frame; eps_u a scalar or a pair).
    fn predict(&mut self, py: Python<'_>, u: Vector<'_>, eps_u: PerItemPair<'_>) -> PyResult<()> {
        let u = u.get("u", Some(2))?;
        let e = eps_u.get("eps_u", 1)?[0];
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
        ids: Ids<'_>,
        ranges: PerItem<'_>,
        bearings: PerItem<'_>,
        eps_range: PerItem<'_>,
        eps_bearing: PerItem<'_>,
    ) -> PyResult<usize> {
        let z = parse_meas(&ids, &ranges, &bearings, &eps_range, &eps_bearing)?;
        self.grow_for(&z.ids);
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
        u: PointList<'py>,
        eps_u: Option<PerItemPair<'py>>,
        steps: Ids<'py>,
        ids: Ids<'py>,
        ranges: PerItem<'py>,
        bearings: PerItem<'py>,
        eps_range: PerItem<'py>,
        eps_bearing: PerItem<'py>,
        generators: Option<Array<'py>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let us = u.get("u", None)?;
        let k_steps = us.len();
        let sets: Option<Vec<Parallelogram>> = match (&generators, &eps_u) {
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
                return Err(InvalidInputError::new_err(
                    py,
                    "run: give exactly one of eps_u and generators",
                ))
            }
        };
        let eps = match &eps_u {
            Some(e) => e.get("eps_u", k_steps)?,
            None => Vec::new(),
        };
        let z = parse_meas(&ids, &ranges, &bearings, &eps_range, &eps_bearing)?;
        let step_of = steps.get("steps")?;
        if step_of.len() != z.ids.len() {
            return Err(ShapeError::new_err(
                py,
                format!(
                    "steps: expected length {}, got {}",
                    z.ids.len(),
                    step_of.len()
                ),
            ));
        }
        let starts = guarded(py, || SlamLog::starts_from_steps(&step_of, k_steps))?;
        self.grow_for(&z.ids);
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
        let shape_err = |e: numpy::ndarray::ShapeError| InternalError::new_err(py, e.to_string());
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
    fn landmark(&self, py: Python<'_>, i: Ids<'_>) -> PyResult<Option<Py<PyAny>>> {
        let i = i.get("i")?;
        let m = dispatch!(&self.inner, s => s.n_landmarks());
        if i.len() != 1 || i[0] >= m {
            return Err(InvalidInputError::new_err(
                py,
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
        self.inner.shape()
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

    /// Whether the exact contraction follows each intersection.
    #[getter]
    fn contract(&self) -> bool {
        dispatch!(&self.inner, s => s.options().contract)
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

    fn __reduce__<'py>(&self, py: Python<'py>) -> Reduced<'py, Bound<'py, PyTuple>> {
        let c: SlamCheckpoint = dispatch!(&self.inner, s => s.checkpoint());
        let stride = c.robot.len();
        let m = c.bounded.len();
        let lm = Array2::from_shape_vec((m, stride), c.landmarks)
            .map_err(|e| InternalError::new_err(py, e.to_string()))?;
        let out = Array2::from_shape_fn((c.outliers.len(), 4), |(i, j)| {
            c.outliers[i].to_record()[j] as i64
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
                c.options.contract.into_pyobject(py)?.to_owned().into_any(),
            ],
        )?;
        reduce_by(py, "_restore_slam", args)
    }
}

/// Restore a pickled Slam exactly (`method` / `contract` absent in pickles made before they
/// existed: "tight" / False).
#[pyfunction]
#[pyo3(signature = (shape, step, robust, nearest, growable, robot, bounded, landmarks, outliers, default_prior, method=None, contract=false))]
#[allow(clippy::too_many_arguments)]
pub fn _restore_slam(
    py: Python<'_>,
    shape: ShapeArg,
    step: usize,
    robust: bool,
    nearest: Option<usize>,
    growable: bool,
    robot: Vec<f64>,
    bounded: Vec<bool>,
    landmarks: Vec<Vec<f64>>,
    outliers: Vec<Vec<i64>>,
    default_prior: Option<Vec<f64>>,
    method: Option<SlamMethodArg>,
    contract: bool,
) -> PyResult<PySlam> {
    let shape = shape.0;
    let method = method.map_or(SlamMethod::Tight, |m| m.0);
    let mut outs = Vec::with_capacity(outliers.len());
    for o in &outliers {
        let record: [i64; 4] = o
            .as_slice()
            .try_into()
            .ok()
            .filter(|r: &[i64; 4]| r.iter().all(|v| *v >= 0))
            .ok_or_else(|| InvalidInputError::new_err(py, "outliers: bad record"))?;
        outs.push(guarded(py, || {
            SlamOutlier::from_record(record.map(|v| v as usize))
        })?);
    }
    let c = SlamCheckpoint {
        shape,
        step,
        options: SlamOptions {
            robust,
            nearest,
            method,
            contract,
        },
        robot,
        bounded,
        landmarks: landmarks.concat(),
        outliers: outs,
    };
    let default_prior = default_prior
        .map(|r| guarded(py, || <Parallelogram as SlamSet>::read_row(&r)))
        .transpose()?;
    let inner = by_shape!(py, shape, "Slam", S => guarded(py, || Slam::<S>::restore(&c))?);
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
    body: Vector<'_>,
    eps_body: PerItemPair<'_>,
    heading: &Bound<'_, PyAny>,
    eps_heading: &Bound<'_, PyAny>,
) -> PyResult<PyParallelotope> {
    let b = body.get("body", Some(2))?;
    let e = eps_body.get("eps_body", 1)?[0];
    let h = number(heading, "heading")?;
    let eh = number(eps_heading, "eps_heading")?;
    let p = guarded(py, || {
        odometry::world_displacement(&Vector2::new(b[0], b[1]), &e, h, eh)
    })?;
    Ok(parallelogram_out(&p))
}

/// world_displacements(body, eps_body, heading, eps_heading) -> (centers, generators): the
/// same for a whole log, body (K, 2), eps_body a scalar, pair or (K, 2), heading (K,),
/// eps_heading a scalar or (K,). Returns centers (K, 2) and generators (K, 2, 2), ready for
/// Slam.run(centers, None, ..., generators=generators).
#[pyfunction]
pub fn world_displacements<'py>(
    py: Python<'py>,
    body: PointList<'py>,
    eps_body: PerItemPair<'py>,
    heading: Vector<'py>,
    eps_heading: PerItem<'py>,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray3<f64>>)> {
    let h = heading.get("heading", None)?;
    let k = h.len();
    let b = body.get("body", Some(k))?;
    let e = eps_body.get("eps_body", k)?;
    let eh = eps_heading.get("eps_heading", k)?;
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
    Ok(parallelogram_out(&p))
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
