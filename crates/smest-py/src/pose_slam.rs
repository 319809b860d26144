//! Bindings of SE(2) set-membership SLAM (`smest_core::slam::PoseSlam`): the `PoseSlam`
//! class. Thin: convert, validate, call the core, map errors. Landmark ids are any integers;
//! the bindings map them to the core's dense indices (first-seen order).

use std::collections::HashMap;

use numpy::ndarray::{Array1, Array2};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use smest_core::nalgebra::{DMatrix, Vector2};
use smest_core::slam::{
    HeadingInterval, OutlierPolicy, PoseCheckpoint, PoseLog, PoseOutlier, PoseOutlierStage,
    PoseSet, PoseSlam, PoseSlamOptions, RangeBearingScan, Recovery, RecoveryReason, TurnRecord,
    TurnWindow,
};
use smest_core::{Box2, Parallelogram, Shape};

use crate::args::{flag, number, positive_count, Matrix, PerItem, ShapeArg, Vector};
use crate::convert::{reduce_by, step_offsets, Reduced};
use crate::errors::{detached, guarded};
use crate::exceptions::{InternalError, InvalidInputError, ShapeError};
use crate::localization::PyHeadingInterval;
use crate::planar::{by_shape, dispatch, odometry_args, ByShape, PySet, SetRows};

/// The filter of either shape.
type Inner = ByShape<PoseSlam<Box2>, PoseSlam<Parallelogram>>;

/// PoseSlam(shape="box", landmark_prior=None, outliers="reject", q=0.0, passes=3,
/// recovery=True, recovery_inflation=0.5, recovery_heading_inflation=0.2, start=None,
/// start_heading=None, cells=False, pairs=False, turn_windows=None)
///
/// SE(2) set-membership SLAM without a compass: the robot's position set (a box or a
/// parallelogram) and heading interval, and one set per landmark, in the frame of the robot's
/// start pose (position 0 and heading 0, exact, unless `start` / `start_heading` are given).
/// `predict` takes body-frame odometry with bounds; `update` robot-frame ranges and bearings.
/// Each update runs up to `passes` passes of heading correction, robot and landmark updates by
/// exact contraction. `outliers="reject"` flags measurements that contradict the sets (see
/// `.outliers`); `q` tolerates that many outliers per step by a q-relaxed intersection (a
/// fraction when below 1); `recovery` inflates and re-localizes a position set proven
/// inconsistent (see `.recoveries`). `outliers="strict"` raises EmptySetError instead.
/// `pairs` adds the position-free heading of two landmarks seen in the same step (q = 0).
/// `turn_windows` (rows `[steps, a, b]`) bounds the turn error accumulated over any `steps`
/// consecutive predictions by `steps * a + b * |summed commanded turn|`; each window
/// intersects the predicted heading with the heading `steps` predictions before plus the
/// run's turn and bound (a window that misses it raises EmptySetError when strict, else is
/// skipped and counted in `.turn_window_conflicts`).
///
/// Guarantee (strict, q = 0): if every odometry error and measurement respects its bound,
/// every turn window holds and the prior contains every landmark, the true position, the true
/// heading's direction (relative to the start; the interval is not wrapped, but holds the
/// heading up to a multiple of 2 pi) and every bounded landmark are inside their sets after
/// every call. Cost O(k) per
/// update of k measurements.
#[pyclass(module = "smest._core", name = "PoseSlam")]
#[derive(Clone)]
pub struct PyPoseSlam {
    inner: Inner,
    /// Dense index -> user id, and back.
    ids: Vec<i64>,
    index: HashMap<i64, usize>,
}

fn policy_of(py: Python<'_>, s: &str) -> PyResult<OutlierPolicy> {
    match s {
        "strict" => Ok(OutlierPolicy::Strict),
        "reject" => Ok(OutlierPolicy::Reject),
        other => Err(InvalidInputError::new_err(
            py,
            format!("outliers: expected 'strict' or 'reject', got {other:?}"),
        )),
    }
}

/// `outliers`: "strict" or "reject" (an unknown string is an [`InvalidInputError`], a
/// non-string a [`ShapeError`]).
pub(crate) struct PolicyArg(pub(crate) OutlierPolicy);

impl<'a, 'py> FromPyObject<'a, 'py> for PolicyArg {
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let py = obj.py();
        let s: String = obj
            .extract()
            .map_err(|_| ShapeError::new_err(py, "outliers: expected a string"))?;
        policy_of(py, &s).map(PolicyArg)
    }
}

fn float_or(obj: Option<&Bound<'_, PyAny>>, what: &str, default: f64) -> PyResult<f64> {
    match obj {
        Some(o) if !o.is_none() => number(o, what),
        _ => Ok(default),
    }
}

/// The options of `PoseSlam` / `TeamPoseSlam` from their keyword arguments (`None`: the
/// default): `outliers`, then `[q, passes, recovery, recovery_inflation,
/// recovery_heading_inflation, cells, pairs]`.
pub(crate) fn options_arg(
    outliers: Option<PolicyArg>,
    [q, passes, recovery, inflation, heading_inflation, cells, pairs]: [Option<&Bound<'_, PyAny>>;
        7],
) -> PyResult<PoseSlamOptions> {
    let d = PoseSlamOptions::default();
    Ok(PoseSlamOptions {
        outliers: outliers.map_or(OutlierPolicy::Reject, |o| o.0),
        q: float_or(q, "q", d.q)?,
        passes: positive_count(passes, "passes", d.passes)?,
        recovery: flag(recovery, "recovery", d.recovery)?,
        recovery_inflation: float_or(inflation, "recovery_inflation", d.recovery_inflation)?,
        recovery_heading_inflation: float_or(
            heading_inflation,
            "recovery_heading_inflation",
            d.recovery_heading_inflation,
        )?,
        cells: flag(cells, "cells", d.cells)?,
        pairs: flag(pairs, "pairs", d.pairs)?,
    })
}

/// Integer ids, any sign (any integers representable exactly; `Ids` takes non-negative ids
/// only).
fn ids_arg(obj: &Vector<'_>, what: &str) -> PyResult<Vec<i64>> {
    let v = obj.get(what, None)?;
    v.iter()
        .enumerate()
        .map(|(j, x)| {
            if x.fract() != 0.0 || x.abs() > 9.0e15 {
                Err(InvalidInputError::new_err(
                    obj.py(),
                    format!("{what}[{j}] = {x}: expected an integer"),
                ))
            } else {
                Ok(*x as i64)
            }
        })
        .collect()
}

/// Exactly one integer id.
fn one_id(obj: &Vector<'_>, what: &str) -> PyResult<i64> {
    match ids_arg(obj, what)?.as_slice() {
        [id] => Ok(*id),
        _ => Err(ShapeError::new_err(
            obj.py(),
            format!("{what}: expected one integer"),
        )),
    }
}

fn outlier_dict<'py>(py: Python<'py>, o: &PoseOutlier, id: i64) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("step", o.step)?;
    d.set_item("id", id)?;
    d.set_item("kind", o.stage.name())?;
    d.set_item("stage", o.stage.name())?;
    d.set_item("measurement", o.measurement)?;
    Ok(d)
}

pub(crate) fn recovery_dict<'py>(py: Python<'py>, r: &Recovery) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("step", r.step)?;
    d.set_item("reason", r.reason.name())?;
    d.set_item("inflation", r.inflation)?;
    d.set_item("heading_inflation", r.heading_inflation)?;
    d.set_item("resolved", r.resolved)?;
    Ok(d)
}

impl PyPoseSlam {
    /// Dense indices of `ids`, registering new ones (allocates only for new ids).
    fn dense(&mut self, ids: &[i64]) -> Vec<usize> {
        ids.iter()
            .map(|id| {
                *self.index.entry(*id).or_insert_with(|| {
                    self.ids.push(*id);
                    self.ids.len() - 1
                })
            })
            .collect()
    }

    fn build<S: PySet + PoseSet>(
        py: Python<'_>,
        options: PoseSlamOptions,
        prior: Option<&Bound<'_, PyAny>>,
        start: Option<&Bound<'_, PyAny>>,
        heading: HeadingInterval,
    ) -> PyResult<PoseSlam<S>> {
        let robot = match start {
            Some(s) if !s.is_none() => S::from_py(py, s, "start")?,
            _ => guarded(py, || S::point(&Vector2::zeros()))?,
        };
        let mut s = guarded(py, || PoseSlam::with_start(robot, heading, options))?;
        if let Some(p) = prior.filter(|p| !p.is_none()) {
            s.set_landmark_prior(Some(S::from_py(py, p, "landmark_prior")?));
        }
        Ok(s)
    }

    fn landmark_set<S: PySet + PoseSet>(
        py: Python<'_>,
        s: &PoseSlam<S>,
        i: usize,
    ) -> PyResult<Option<Py<PyAny>>> {
        s.landmark(i).map(|l| l.to_py(py)).transpose()
    }

    /// Ids in ascending order with their dense index.
    fn sorted_ids(&self) -> Vec<(i64, usize)> {
        let mut v: Vec<(i64, usize)> = self.ids.iter().cloned().zip(0..).collect();
        v.sort_unstable();
        v
    }
}

#[pymethods]
impl PyPoseSlam {
    #[new]
    #[pyo3(signature = (shape=None, landmark_prior=None, outliers=None, q=None, passes=None, recovery=None, recovery_inflation=None, recovery_heading_inflation=None, start=None, start_heading=None, cells=None, pairs=None, turn_windows=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        shape: Option<ShapeArg>,
        landmark_prior: Option<&Bound<'_, PyAny>>,
        outliers: Option<PolicyArg>,
        q: Option<&Bound<'_, PyAny>>,
        passes: Option<&Bound<'_, PyAny>>,
        recovery: Option<&Bound<'_, PyAny>>,
        recovery_inflation: Option<&Bound<'_, PyAny>>,
        recovery_heading_inflation: Option<&Bound<'_, PyAny>>,
        start: Option<&Bound<'_, PyAny>>,
        start_heading: Option<Vector<'_>>,
        cells: Option<&Bound<'_, PyAny>>,
        pairs: Option<&Bound<'_, PyAny>>,
        turn_windows: Option<Matrix<'_>>,
    ) -> PyResult<Self> {
        let shape = shape.map_or(Shape::Box, |s| s.0);
        let windows = match turn_windows {
            Some(m) => turn_windows_arg(py, &m.get("turn_windows", None, Some(3))?)?,
            None => Vec::new(),
        };
        let options = options_arg(
            outliers,
            [
                q,
                passes,
                recovery,
                recovery_inflation,
                recovery_heading_inflation,
                cells,
                pairs,
            ],
        )?;
        let heading = match start_heading {
            Some(h) => {
                let v = h.get("start_heading", Some(2))?;
                guarded(py, || HeadingInterval::new(v[0], v[1]))?
            }
            None => guarded(py, || HeadingInterval::point(0.0))?,
        };
        let inner = by_shape!(py, shape, "PoseSlam", S => {
            let mut f = Self::build::<S>(py, options, landmark_prior, start, heading)?;
            guarded(py, || f.set_turn_windows(&windows))?;
            f
        });
        Ok(PyPoseSlam {
            inner,
            ids: Vec::new(),
            index: HashMap::new(),
        })
    }

    /// predict(forward, lateral, turn, eps_forward, eps_lateral, eps_turn): body-frame
    /// odometry (metres, radians; the displacement in the body frame at the start of the
    /// step), each with its bound. The displacement box rotated by every heading of the
    /// interval is enclosed exactly; then heading += turn ± eps_turn.
    #[allow(clippy::too_many_arguments)]
    fn predict(
        &mut self,
        py: Python<'_>,
        forward: &Bound<'_, PyAny>,
        lateral: &Bound<'_, PyAny>,
        turn: &Bound<'_, PyAny>,
        eps_forward: &Bound<'_, PyAny>,
        eps_lateral: &Bound<'_, PyAny>,
        eps_turn: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let a = odometry_args([
            (forward, "forward"),
            (lateral, "lateral"),
            (turn, "turn"),
            (eps_forward, "eps_forward"),
            (eps_lateral, "eps_lateral"),
            (eps_turn, "eps_turn"),
        ])?;
        dispatch!(&mut self.inner, s => guarded(py, || s.predict(a[0], a[1], a[2], a[3], a[4], a[5])))
    }

    /// update(ids, ranges, bearings, eps_range, eps_bearing) -> bool: robot-frame range and
    /// bearing measurements (bounds scalar or per measurement). False when a measurement was
    /// flagged or a recovery ran (see `.outliers`, `.recoveries`).
    fn update(
        &mut self,
        py: Python<'_>,
        ids: Vector<'_>,
        ranges: Vector<'_>,
        bearings: Vector<'_>,
        eps_range: PerItem<'_>,
        eps_bearing: PerItem<'_>,
    ) -> PyResult<bool> {
        let raw = ids_arg(&ids, "ids")?;
        let k = raw.len();
        let r = ranges.get("ranges", Some(k))?;
        let b = bearings.get("bearings", Some(k))?;
        let er = eps_range.get("eps_range", k)?;
        let eb = eps_bearing.get("eps_bearing", k)?;
        let (n_ids, n_index) = (self.ids.len(), self.index.clone());
        let dense = self.dense(&raw);
        let z = RangeBearingScan {
            ids: &dense,
            ranges: r.as_slice(),
            bearings: b.as_slice(),
            eps_range: &er,
            eps_bearing: &eb,
        };
        let res = dispatch!(&mut self.inner, s => guarded(py, || s.update(&z)));
        if res.is_err() {
            // A rejected call registers no id.
            self.ids.truncate(n_ids);
            self.index = n_index;
        }
        Ok(res?.clean())
    }

    /// set_landmark(id, set): install a set (Box or Parallelotope) known to contain landmark
    /// `id` (a surveyed map, a prior).
    fn set_landmark(
        &mut self,
        py: Python<'_>,
        id: Vector<'_>,
        set: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let raw = [one_id(&id, "id")?];
        let given = match &self.inner {
            ByShape::Box(_) => ByShape::Box(<Box2 as PySet>::from_py(py, set, "set")?),
            ByShape::Par(_) => ByShape::Par(<Parallelogram as PySet>::from_py(py, set, "set")?),
        };
        let i = self.dense(&raw)[0];
        match (&mut self.inner, given) {
            (ByShape::Box(s), ByShape::Box(b)) => guarded(py, || s.set_landmark(i, b)),
            (ByShape::Par(s), ByShape::Par(p)) => guarded(py, || s.set_landmark(i, p)),
            _ => Err(InternalError::new_err(py, "set class mismatch")),
        }
    }

    /// The position set (Box or Parallelotope).
    #[getter]
    fn position(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        dispatch!(&self.inner, s => s.position().to_py(py))
    }

    /// The heading interval (radians, relative to the start heading, not wrapped).
    #[getter]
    fn heading(&self, py: Python<'_>) -> PyResult<PyHeadingInterval> {
        let h = dispatch!(&self.inner, s => s.heading());
        PyHeadingInterval::unwrapped_from(py, h.lower(), h.upper())
    }

    /// landmark(id): the set of landmark `id`, or None (never seen / unbounded).
    fn landmark(&self, py: Python<'_>, id: Vector<'_>) -> PyResult<Option<Py<PyAny>>> {
        let id = one_id(&id, "id")?;
        match self.index.get(&id) {
            None => Ok(None),
            Some(&i) => dispatch!(&self.inner, s => Self::landmark_set(py, s, i)),
        }
    }

    /// Every bounded landmark: {id: set}.
    #[getter]
    fn landmarks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (id, i) in self.sorted_ids() {
            if let Some(set) = dispatch!(&self.inner, s => Self::landmark_set(py, s, i))? {
                d.set_item(id, set)?;
            }
        }
        Ok(d)
    }

    /// Every flagged measurement: dicts with keys step, id, kind (also stage, measurement).
    #[getter]
    fn outliers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let id = |o: &PoseOutlier| self.ids.get(o.landmark).copied().unwrap_or(-1);
        let outs = dispatch!(&self.inner, s => s.outliers().iter()
            .map(|o| outlier_dict(py, o, id(o)))
            .collect::<PyResult<Vec<_>>>())?;
        PyList::new(py, outs)
    }

    /// Every recovery: dicts with keys step, reason, inflation (also heading_inflation,
    /// resolved).
    #[getter]
    fn recoveries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let recs = dispatch!(&self.inner, s => s.recoveries().iter()
            .map(|r| recovery_dict(py, r))
            .collect::<PyResult<Vec<_>>>())?;
        PyList::new(py, recs)
    }

    /// Number of predictions made.
    #[getter]
    fn step_count(&self) -> usize {
        dispatch!(&self.inner, s => s.step())
    }

    /// "box" or "parallelotope".
    #[getter]
    fn shape(&self) -> &'static str {
        self.inner.shape()
    }

    /// The options, as a dict.
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o = dispatch!(&self.inner, s => s.options());
        let d = PyDict::new(py);
        d.set_item("outliers", o.outliers.name())?;
        d.set_item("q", o.q)?;
        d.set_item("passes", o.passes)?;
        d.set_item("recovery", o.recovery)?;
        d.set_item("recovery_inflation", o.recovery_inflation)?;
        d.set_item("recovery_heading_inflation", o.recovery_heading_inflation)?;
        d.set_item("cells", o.cells)?;
        d.set_item("pairs", o.pairs)?;
        Ok(d)
    }

    /// The turn windows, rows `[steps, a, b]` (shape (W, 3); empty: none).
    #[getter]
    fn turn_windows<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let w = dispatch!(&self.inner, s => s.turn_windows().windows().to_vec());
        let a = Array2::from_shape_fn((w.len(), 3), |(i, j)| match j {
            0 => w[i].steps as f64,
            1 => w[i].a,
            _ => w[i].b,
        });
        PyArray2::from_owned_array(py, a)
    }

    /// Windows skipped so far because they missed the predicted heading (reject policy).
    #[getter]
    fn turn_window_conflicts(&self) -> usize {
        dispatch!(&self.inner, s => s.turn_windows().conflicts())
    }

    /// run(odometry, odometry_bounds, meas_step, meas_id, meas_range, meas_bearing, eps_range,
    /// eps_bearing) -> dict: a whole log (K steps, N measurements; measurement j is applied
    /// after the prediction of step meas_step[j], non-decreasing). The interpreter is released.
    /// Returns robot_lower/robot_upper (K, 2) (bounding boxes), robot_area (K,) (area of the
    /// set), heading_lower/heading_upper (K,), landmark_ids (M,) ascending, landmark_lower /
    /// landmark_upper (M, 2), landmark_area (M,), outliers and recoveries (counts, this run).
    #[allow(clippy::too_many_arguments)]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        odometry: Matrix<'py>,
        odometry_bounds: Matrix<'py>,
        meas_step: Vector<'py>,
        meas_id: Vector<'py>,
        meas_range: Vector<'py>,
        meas_bearing: Vector<'py>,
        eps_range: Vector<'py>,
        eps_bearing: Vector<'py>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let odo = odometry.get("odometry", None, Some(3))?;
        let k = odo.nrows();
        let bnd = odometry_bounds.get("odometry_bounds", Some(k), Some(3))?;
        let steps = meas_step.get("meas_step", None)?;
        let n = steps.len();
        let raw = ids_arg(&meas_id, "meas_id")?;
        if raw.len() != n {
            return Err(ShapeError::new_err(
                py,
                format!("meas_id: expected length {n}, got {}", raw.len()),
            ));
        }
        let r = meas_range.get("meas_range", Some(n))?;
        let b = meas_bearing.get("meas_bearing", Some(n))?;
        let er = eps_range.get("eps_range", Some(n))?;
        let eb = eps_bearing.get("eps_bearing", Some(n))?;
        let starts = step_offsets(py, steps.as_slice(), k, "meas_step")?;
        let odometry: Vec<[f64; 3]> = (0..k)
            .map(|i| [odo[(i, 0)], odo[(i, 1)], odo[(i, 2)]])
            .collect();
        let bounds: Vec<[f64; 3]> = (0..k)
            .map(|i| [bnd[(i, 0)], bnd[(i, 1)], bnd[(i, 2)]])
            .collect();
        let (n_ids, n_index) = (self.ids.len(), self.index.clone());
        let dense = self.dense(&raw);
        let log = PoseLog {
            odometry: &odometry,
            bounds: &bounds,
            starts: &starts,
            measurements: RangeBearingScan {
                ids: &dense,
                ranges: r.as_slice(),
                bearings: b.as_slice(),
                eps_range: er.as_slice(),
                eps_bearing: eb.as_slice(),
            },
        };
        let mut rows = SetRows::new(k, (0.0, 0.0), 0.0, true);
        let (o0, r0) = dispatch!(&self.inner, s => (s.outliers().len(), s.recoveries().len()));
        let step0 = dispatch!(&self.inner, s => s.step());
        let res = dispatch!(&mut self.inner, s => detached(py, || {
            s.run(&log, |i, s| rows.set(i, s.position(), Some(s.heading())))
        }));
        if let Err(e) = res {
            // Validation errors change nothing; a later step's error keeps the earlier steps.
            if dispatch!(&self.inner, s => s.step()) == step0 {
                self.ids.truncate(n_ids);
                self.index = n_index;
            }
            return Err(e);
        }
        let (o1, r1) = dispatch!(&self.inner, s => (s.outliers().len(), s.recoveries().len()));
        let ids = self.sorted_ids();
        let m = ids.len();
        let mut lid = Array1::<i64>::zeros(m);
        let mut lms = SetRows::new(m, (f64::NEG_INFINITY, f64::INFINITY), f64::INFINITY, false);
        for (row, (id, i)) in ids.iter().enumerate() {
            lid[row] = *id;
            dispatch!(&self.inner, s => if let Some(l) = s.landmark(*i) {
                lms.set(row, l, None);
            });
        }
        let d = PyDict::new(py);
        rows.put(py, &d, "robot")?;
        d.set_item("landmark_ids", PyArray1::from_owned_array(py, lid))?;
        lms.put(py, &d, "landmark")?;
        d.set_item("outliers", o1 - o0)?;
        d.set_item("recoveries", r1 - r0)?;
        Ok(d)
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    fn __repr__(&self) -> String {
        let (h, st) = dispatch!(&self.inner, s => (s.heading(), s.step()));
        format!(
            "PoseSlam(shape={:?}, step={st}, heading=[{}, {}], landmarks={})",
            self.shape(),
            h.lower(),
            h.upper(),
            self.ids.len()
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> Reduced<'py, Bound<'py, PyTuple>> {
        let c: PoseCheckpoint = dispatch!(&self.inner, s => s.checkpoint());
        let args = PyTuple::new(
            py,
            [
                self.shape().into_pyobject(py)?.into_any(),
                options_tuple(&c.options).into_pyobject(py)?.into_any(),
                c.step.into_pyobject(py)?.into_any(),
                c.robot.into_pyobject(py)?.into_any(),
                c.heading.into_pyobject(py)?.into_any(),
                c.bounded.into_pyobject(py)?.into_any(),
                c.landmarks.into_pyobject(py)?.into_any(),
                c.prior.into_pyobject(py)?.into_any(),
                outlier_rows(&c.outliers).into_pyobject(py)?.into_any(),
                recovery_rows(&c.recoveries).into_pyobject(py)?.into_any(),
                self.ids.clone().into_pyobject(py)?.into_any(),
                turn_window_rows(&c.turn_windows)
                    .into_pyobject(py)?
                    .into_any(),
                c.turn_history
                    .iter()
                    .map(|r| (r.heading.lower(), r.heading.upper(), r.sum, r.err))
                    .collect::<Vec<_>>()
                    .into_pyobject(py)?
                    .into_any(),
                (c.turn_sum.0, c.turn_sum.1, c.turn_conflicts)
                    .into_pyobject(py)?
                    .into_any(),
            ],
        )?;
        reduce_by(py, "_restore_pose_slam", args)
    }
}

/// The pickled options: `(outliers, q, passes, recovery, recovery_inflation,
/// recovery_heading_inflation, cells, pairs)`.
pub(crate) type OptionsRow = (String, f64, usize, bool, f64, f64, bool, bool);
/// A pickled outlier `(step, measurement, landmark, stage code)`.
pub(crate) type OutlierRow = (usize, usize, usize, u8);
/// A pickled recovery `(step, reason code, inflation, heading_inflation, resolved)`.
pub(crate) type RecoveryRow = (usize, u8, f64, f64, bool);

pub(crate) fn options_tuple(o: &PoseSlamOptions) -> OptionsRow {
    (
        o.outliers.name().to_string(),
        o.q,
        o.passes,
        o.recovery,
        o.recovery_inflation,
        o.recovery_heading_inflation,
        o.cells,
        o.pairs,
    )
}

pub(crate) fn outlier_rows(v: &[PoseOutlier]) -> Vec<OutlierRow> {
    v.iter()
        .map(|x| (x.step, x.measurement, x.landmark, x.stage.code()))
        .collect()
}

pub(crate) fn recovery_rows(v: &[Recovery]) -> Vec<RecoveryRow> {
    v.iter().map(recovery_row).collect()
}

pub(crate) fn recovery_row(r: &Recovery) -> RecoveryRow {
    (
        r.step,
        r.reason.code(),
        r.inflation,
        r.heading_inflation,
        r.resolved,
    )
}

/// A pickled turn window `(steps, a, b)`.
type TurnWindowRow = (usize, f64, f64);

fn turn_window_rows(v: &[TurnWindow]) -> Vec<TurnWindowRow> {
    v.iter().map(|w| (w.steps, w.a, w.b)).collect()
}

/// The windows of a `(W, 3)` array `[steps, a, b]` (steps a whole number >= 1; the core
/// checks the ranges).
fn turn_windows_arg(py: Python<'_>, m: &DMatrix<f64>) -> PyResult<Vec<TurnWindow>> {
    (0..m.nrows())
        .map(|i| {
            let steps = m[(i, 0)];
            if !(steps >= 1.0 && steps.fract() == 0.0) {
                return Err(InvalidInputError::new_err(
                    py,
                    format!(
                        "turn_windows: steps must be a whole number >= 1, got {steps} (row {i})"
                    ),
                ));
            }
            Ok(TurnWindow {
                steps: steps as usize, // saturates; the core refuses beyond its limit
                a: m[(i, 1)],
                b: m[(i, 2)],
            })
        })
        .collect()
}

pub(crate) fn bad_pickle(py: Python<'_>, class: &str, what: &str) -> PyErr {
    InvalidInputError::new_err(py, format!("pickled {class}: bad {what}"))
}

pub(crate) fn options_of(py: Python<'_>, o: &OptionsRow) -> PyResult<PoseSlamOptions> {
    Ok(PoseSlamOptions {
        outliers: policy_of(py, &o.0)?,
        q: o.1,
        passes: o.2,
        recovery: o.3,
        recovery_inflation: o.4,
        recovery_heading_inflation: o.5,
        cells: o.6,
        pairs: o.7,
    })
}

pub(crate) fn outliers_of(py: Python<'_>, rows: Vec<OutlierRow>) -> PyResult<Vec<PoseOutlier>> {
    rows.into_iter()
        .map(|(s, m, l, c)| {
            Ok(PoseOutlier {
                step: s,
                measurement: m,
                landmark: l,
                stage: PoseOutlierStage::from_code(c)
                    .ok_or_else(|| bad_pickle(py, "PoseSlam", "outlier stage"))?,
            })
        })
        .collect()
}

pub(crate) fn recovery_of(py: Python<'_>, (s, c, d, dh, ok): RecoveryRow) -> PyResult<Recovery> {
    Ok(Recovery {
        step: s,
        reason: RecoveryReason::from_code(c)
            .ok_or_else(|| bad_pickle(py, "PoseSlam", "recovery reason"))?,
        inflation: d,
        heading_inflation: dh,
        resolved: ok,
    })
}

/// The shape named in a pickle.
pub(crate) fn shape_of(py: Python<'_>, shape: &str, class: &str) -> PyResult<Shape> {
    match shape {
        "box" => Ok(Shape::Box),
        "parallelotope" => Ok(Shape::Parallelotope),
        _ => Err(bad_pickle(py, class, "shape")),
    }
}

/// Unpickling of `PoseSlam` (validated by the core).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn _restore_pose_slam(
    py: Python<'_>,
    shape: &str,
    options: OptionsRow,
    step: usize,
    robot: Vec<f64>,
    heading: (f64, f64),
    bounded: Vec<bool>,
    landmarks: Vec<f64>,
    prior: Option<Vec<f64>>,
    outliers: Vec<OutlierRow>,
    recoveries: Vec<RecoveryRow>,
    ids: Vec<i64>,
    turn_windows: Vec<TurnWindowRow>,
    turn_history: Vec<(f64, f64, f64, f64)>,
    turn_sum: (f64, f64, usize),
) -> PyResult<PyPoseSlam> {
    let shape = shape_of(py, shape, "PoseSlam")?;
    let turn_history = turn_history
        .into_iter()
        .map(|(lo, hi, sum, err)| {
            let heading = guarded(py, || HeadingInterval::new(lo, hi))?;
            Ok(TurnRecord { heading, sum, err })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let c = PoseCheckpoint {
        shape,
        step,
        options: options_of(py, &options)?,
        robot,
        heading,
        bounded,
        landmarks,
        prior,
        outliers: outliers_of(py, outliers)?,
        recoveries: recoveries
            .into_iter()
            .map(|r| recovery_of(py, r))
            .collect::<PyResult<_>>()?,
        turn_windows: turn_windows
            .into_iter()
            .map(|(steps, a, b)| TurnWindow { steps, a, b })
            .collect(),
        turn_history,
        turn_sum: (turn_sum.0, turn_sum.1),
        turn_conflicts: turn_sum.2,
    };
    if ids.len() > c.bounded.len() {
        return Err(bad_pickle(py, "PoseSlam", "ids"));
    }
    let inner = by_shape!(py, shape, "PoseSlam", S => guarded(py, || PoseSlam::<S>::restore(&c))?);
    let index = ids.iter().cloned().zip(0..).collect();
    Ok(PyPoseSlam { inner, ids, index })
}

/// Adds this module's class and functions to `smest._core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPoseSlam>()?;
    m.add_function(wrap_pyfunction!(_restore_pose_slam, m)?)?;
    Ok(())
}
