//! Bindings of the blind team filter (`smest_core::slam::TeamPoseSlam`): the `TeamPoseSlam`
//! class. Thin: convert, validate, call the core, map errors. Targets use the joint numbering
//! of the core (robots `0..n`, then landmark `h` as `n + h`).

use numpy::ndarray::Array1;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use smest_core::slam::{
    LinkKind, PoseCheckpoint, PoseOutlierStage, PoseSet, PoseSlamOptions, RangeBearingBatch,
    TeamBatch, TeamLink, TeamPoseCheckpoint, TeamPoseLog, TeamPoseOutlier, TeamPoseSlam,
    TeamRecovery,
};
use smest_core::{Box2, Parallelogram, Shape};

use crate::args::{number, Ids, Matrix, PerItem, ShapeArg, Vector};
use crate::convert::{reduce_by, step_offsets, Reduced};
use crate::errors::{detached, guarded};
use crate::exceptions::ShapeError;
use crate::localization::PyHeadingInterval;
use crate::planar::{by_shape, dispatch, odometry_args, ByShape, PySet, SetRows};
use crate::pose_slam::{
    bad_pickle, options_arg, options_of, options_tuple, outlier_rows, outliers_of, recovery_dict,
    recovery_of, recovery_row, recovery_rows, shape_of, OptionsRow, OutlierRow, PolicyArg,
    RecoveryRow,
};

type Inner = ByShape<TeamPoseSlam<Box2>, TeamPoseSlam<Parallelogram>>;

/// TeamPoseSlam(n_robots, shape="box", landmark_prior=None, outliers="reject", q=0.0,
/// passes=3, recovery=True, recovery_inflation=0.5, recovery_heading_inflation=0.2,
/// cells=False, pairs=False)
///
/// SE(2) set-membership SLAM for a team without a compass and without known starts: the
/// frame is robot 0's start pose (position 0, heading 0, exact); every other robot is unknown
/// until a measurement links it (sighted by a known robot, sighting a known robot, or ranging
/// a bounded landmark), then has a position set and a heading interval (first [-pi, pi]) in
/// that frame. One landmark map for the team. Robot sightings contract both robots' positions
/// and the observer's heading; landmark measurements run PoseSlam's update (heading correction,
/// exact contraction, rejection, q-relaxed intersection, recovery) per observer.
///
/// Guarantee (q = 0): if every odometry error and every measurement not flagged respects its
/// bound, every known robot's true position and heading direction (relative to robot 0's start
/// heading) and every bounded landmark are inside their sets after every call.
#[pyclass(module = "smest._core", name = "TeamPoseSlam")]
#[derive(Clone)]
pub struct PyTeamPoseSlam {
    inner: Inner,
}

fn build<S: PySet + PoseSet>(
    py: Python<'_>,
    n: usize,
    options: PoseSlamOptions,
    prior: Option<&Bound<'_, PyAny>>,
) -> PyResult<TeamPoseSlam<S>> {
    let mut s = guarded(py, || TeamPoseSlam::<S>::new(n, options))?;
    if let Some(p) = prior.filter(|p| !p.is_none()) {
        s.set_landmark_prior(Some(S::from_py(py, p, "landmark_prior")?));
    }
    Ok(s)
}

/// The robot index of a Python argument.
fn robot_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    let x = number(obj, what)?;
    if x < 0.0 || x.fract() != 0.0 || x > u32::MAX as f64 {
        return Err(crate::exceptions::InvalidInputError::new_err(
            obj.py(),
            format!("{what} = {x}: expected a non-negative integer"),
        ));
    }
    Ok(x as usize)
}

fn set_or_none<S: PySet>(py: Python<'_>, s: Option<&S>) -> PyResult<Option<Py<PyAny>>> {
    s.map(|x| x.to_py(py)).transpose()
}

/// One batch of measurements from its arrays (lengths checked against `observers`).
fn batch(
    observers: Ids<'_>,
    targets: Ids<'_>,
    ranges: Vector<'_>,
    bearings: Vector<'_>,
    eps_range: PerItem<'_>,
    eps_bearing: PerItem<'_>,
) -> PyResult<TeamBatch> {
    let observers = observers.get("observers")?;
    let k = observers.len();
    let targets = targets.get("targets")?;
    if targets.len() != k {
        return Err(ShapeError::new_err(
            ranges.py(),
            format!("targets: expected length {k}, got {}", targets.len()),
        ));
    }
    Ok(TeamBatch {
        observers,
        measurements: RangeBearingBatch {
            ids: targets,
            ranges: ranges.get("ranges", Some(k))?.as_slice().to_vec(),
            bearings: bearings.get("bearings", Some(k))?.as_slice().to_vec(),
            eps_range: eps_range.get("eps_range", k)?,
            eps_bearing: eps_bearing.get("eps_bearing", k)?,
        },
    })
}

#[pymethods]
impl PyTeamPoseSlam {
    #[new]
    #[pyo3(signature = (n_robots, shape=None, landmark_prior=None, outliers=None, q=None, passes=None, recovery=None, recovery_inflation=None, recovery_heading_inflation=None, cells=None, pairs=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        n_robots: &Bound<'_, PyAny>,
        shape: Option<ShapeArg>,
        landmark_prior: Option<&Bound<'_, PyAny>>,
        outliers: Option<PolicyArg>,
        q: Option<&Bound<'_, PyAny>>,
        passes: Option<&Bound<'_, PyAny>>,
        recovery: Option<&Bound<'_, PyAny>>,
        recovery_inflation: Option<&Bound<'_, PyAny>>,
        recovery_heading_inflation: Option<&Bound<'_, PyAny>>,
        cells: Option<&Bound<'_, PyAny>>,
        pairs: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let n = robot_arg(n_robots, "n_robots")?;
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
        let shape = shape.map_or(Shape::Box, |s| s.0);
        let inner =
            by_shape!(py, shape, "TeamPoseSlam", S => build::<S>(py, n, options, landmark_prior)?);
        Ok(PyTeamPoseSlam { inner })
    }

    /// predict(robot, forward, lateral, turn, eps_forward, eps_lateral, eps_turn): robot
    /// `robot`'s body-frame odometry with bounds (PoseSlam.predict).
    #[allow(clippy::too_many_arguments)]
    fn predict(
        &mut self,
        py: Python<'_>,
        robot: &Bound<'_, PyAny>,
        forward: &Bound<'_, PyAny>,
        lateral: &Bound<'_, PyAny>,
        turn: &Bound<'_, PyAny>,
        eps_forward: &Bound<'_, PyAny>,
        eps_lateral: &Bound<'_, PyAny>,
        eps_turn: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let i = robot_arg(robot, "robot")?;
        let a = odometry_args([
            (forward, "forward"),
            (lateral, "lateral"),
            (turn, "turn"),
            (eps_forward, "eps_forward"),
            (eps_lateral, "eps_lateral"),
            (eps_turn, "eps_turn"),
        ])?;
        dispatch!(&mut self.inner, s => guarded(py, || s.predict(i, a[0], a[1], a[2], a[3], a[4], a[5])))
    }

    /// update(observers, targets, ranges, bearings, eps_range, eps_bearing) -> int: one batch
    /// of robot-frame measurements (targets: robot `t < n_robots`, landmark `h` as
    /// `n_robots + h`; bounds scalar or per measurement). Returns the number flagged.
    #[allow(clippy::too_many_arguments)]
    fn update(
        &mut self,
        py: Python<'_>,
        observers: Ids<'_>,
        targets: Ids<'_>,
        ranges: Vector<'_>,
        bearings: Vector<'_>,
        eps_range: PerItem<'_>,
        eps_bearing: PerItem<'_>,
    ) -> PyResult<usize> {
        let f = batch(observers, targets, ranges, bearings, eps_range, eps_bearing)?;
        dispatch!(&mut self.inner, s => guarded(py, || s.update(&f.view())))
    }

    /// run(robot_step, robot, odometry, odometry_bounds, meas_step, observers, targets,
    /// ranges, bearings, eps_range, eps_bearing, steps) -> dict: a whole team log of `steps`
    /// team steps. Robot step r (rows of `robot`, `odometry`, `odometry_bounds` (R, 3)) is
    /// predicted at team step `robot_step[r]`, measurement j applied at team step
    /// `meas_step[j]` (both non-decreasing, in [0, steps)). The interpreter is released.
    /// Returns, per robot step (R rows, the robot's state after its team step): known (R,)
    /// bool, robot_lower / robot_upper (R, 2) (bounding boxes; NaN while unknown), robot_area
    /// (R,), heading_lower / heading_upper (R,); the final map landmark_ids (M,),
    /// landmark_lower / landmark_upper (M, 2), landmark_area (M,) (inf when unbounded); the
    /// counts outliers, recoveries, links of this run.
    #[allow(clippy::too_many_arguments)]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        robot_step: Vector<'py>,
        robot: Ids<'py>,
        odometry: Matrix<'py>,
        odometry_bounds: Matrix<'py>,
        meas_step: Vector<'py>,
        observers: Ids<'py>,
        targets: Ids<'py>,
        ranges: Vector<'py>,
        bearings: Vector<'py>,
        eps_range: PerItem<'py>,
        eps_bearing: PerItem<'py>,
        steps: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let robots = robot.get("robot")?;
        let r = robots.len();
        let odo = odometry.get("odometry", Some(r), Some(3))?;
        let bnd = odometry_bounds.get("odometry_bounds", Some(r), Some(3))?;
        let rs = robot_step.get("robot_step", Some(r))?;
        let step_starts = step_offsets(py, rs.as_slice(), steps, "robot_step")?;
        let f = batch(observers, targets, ranges, bearings, eps_range, eps_bearing)?;
        let ms = meas_step.get("meas_step", Some(f.observers.len()))?;
        let starts = step_offsets(py, ms.as_slice(), steps, "meas_step")?;
        let row =
            |m: &smest_core::nalgebra::DMatrix<f64>, i: usize| [m[(i, 0)], m[(i, 1)], m[(i, 2)]];
        let odometry: Vec<[f64; 3]> = (0..r).map(|i| row(&odo, i)).collect();
        let bounds: Vec<[f64; 3]> = (0..r).map(|i| row(&bnd, i)).collect();
        let log = TeamPoseLog {
            robots: &robots,
            odometry: &odometry,
            bounds: &bounds,
            step_starts: &step_starts,
            measurements: f.view(),
            starts: &starts,
        };
        let mut known = Array1::<bool>::from_elem(r, false);
        let mut rows = SetRows::new(r, (f64::NAN, f64::NAN), f64::INFINITY, true);
        let before = dispatch!(&self.inner, s => (s.outliers().len(), s.recoveries().len(), s.links().len()));
        dispatch!(&mut self.inner, s => detached(py, || {
            s.run(&log, |k, s| {
                for x in step_starts[k]..step_starts[k + 1] {
                    let i = robots[x];
                    let (Some(p), Some(h)) = (s.position(i), s.heading(i)) else { continue };
                    known[x] = true;
                    rows.set(x, p, Some(h));
                }
            })
        }))?;
        let after = dispatch!(&self.inner, s => (s.outliers().len(), s.recoveries().len(), s.links().len()));
        let m = dispatch!(&self.inner, s => s.map().len());
        let mut lms = SetRows::new(m, (f64::NEG_INFINITY, f64::INFINITY), f64::INFINITY, false);
        for h in 0..m {
            dispatch!(&self.inner, s => if let Some(l) = s.landmark(h) {
                lms.set(h, l, None);
            });
        }
        let d = PyDict::new(py);
        d.set_item("known", PyArray1::from_owned_array(py, known))?;
        rows.put(py, &d, "robot")?;
        let ids = Array1::from_iter(0..m as i64);
        d.set_item("landmark_ids", PyArray1::from_owned_array(py, ids))?;
        lms.put(py, &d, "landmark")?;
        d.set_item("outliers", after.0 - before.0)?;
        d.set_item("recoveries", after.1 - before.1)?;
        d.set_item("links", after.2 - before.2)?;
        Ok(d)
    }

    /// Whether robot `i` is linked to the team frame.
    fn is_known(&self, i: &Bound<'_, PyAny>) -> PyResult<bool> {
        let i = robot_arg(i, "i")?;
        Ok(dispatch!(&self.inner, s => s.is_known(i)))
    }

    /// position(i): robot `i`'s position set (Box or Parallelotope), None while unknown.
    fn position(&self, py: Python<'_>, i: &Bound<'_, PyAny>) -> PyResult<Option<Py<PyAny>>> {
        let i = robot_arg(i, "i")?;
        dispatch!(&self.inner, s => set_or_none(py, s.position(i)))
    }

    /// heading(i): robot `i`'s heading interval (rad, relative to robot 0's start heading, not
    /// wrapped), None while unknown.
    fn heading(&self, py: Python<'_>, i: &Bound<'_, PyAny>) -> PyResult<Option<PyHeadingInterval>> {
        let i = robot_arg(i, "i")?;
        let h = dispatch!(&self.inner, s => s.heading(i));
        h.map(|h| PyHeadingInterval::unwrapped_from(py, h.lower(), h.upper()))
            .transpose()
    }

    /// landmark(h): the set of landmark `h`, or None (unbounded).
    fn landmark(&self, py: Python<'_>, h: &Bound<'_, PyAny>) -> PyResult<Option<Py<PyAny>>> {
        let h = robot_arg(h, "h")?;
        dispatch!(&self.inner, s => set_or_none(py, s.landmark(h)))
    }

    /// Every bounded landmark: {h: set}.
    #[getter]
    fn landmarks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let m = dispatch!(&self.inner, s => s.map().len());
        for h in 0..m {
            if let Some(x) = dispatch!(&self.inner, s => set_or_none(py, s.landmark(h)))? {
                d.set_item(h, x)?;
            }
        }
        Ok(d)
    }

    /// Number of robots.
    #[getter]
    fn n_robots(&self) -> usize {
        dispatch!(&self.inner, s => s.n_robots())
    }

    /// Successful updates (team steps) so far.
    #[getter]
    fn updates(&self) -> usize {
        dispatch!(&self.inner, s => s.updates())
    }

    /// Measurements not used: observer unknown and target unbounded.
    #[getter]
    fn unlinked(&self) -> usize {
        dispatch!(&self.inner, s => s.unlinked())
    }

    /// "box" or "parallelotope".
    #[getter]
    fn shape(&self) -> &'static str {
        self.inner.shape()
    }

    /// Every link: dicts with keys step, robot, kind ("sighted", "sighting", "landmark"), via,
    /// measurement.
    #[getter]
    fn links<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let v = dispatch!(&self.inner, s => s.links().to_vec());
        let out = v
            .iter()
            .map(|l| {
                let d = PyDict::new(py);
                d.set_item("step", l.step)?;
                d.set_item("robot", l.robot)?;
                d.set_item("kind", l.kind.name())?;
                d.set_item("via", l.via)?;
                d.set_item("measurement", l.measurement)?;
                Ok(d)
            })
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, out)
    }

    /// Every flagged measurement: dicts with keys step, measurement, observer, target, stage.
    #[getter]
    fn outliers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let v = dispatch!(&self.inner, s => s.outliers().to_vec());
        let out = v
            .iter()
            .map(|o| {
                let d = PyDict::new(py);
                d.set_item("step", o.step)?;
                d.set_item("measurement", o.measurement)?;
                d.set_item("observer", o.observer)?;
                d.set_item("target", o.target)?;
                d.set_item("stage", o.stage.name())?;
                Ok(d)
            })
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, out)
    }

    /// Every recovery: dicts with keys team_step, robot, and those of PoseSlam.recoveries
    /// (step: the robot's own step).
    #[getter]
    fn recoveries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let v = dispatch!(&self.inner, s => s.recoveries().to_vec());
        let out = v
            .iter()
            .map(|r| {
                let d = recovery_dict(py, &r.recovery)?;
                d.set_item("team_step", r.team_step)?;
                d.set_item("robot", r.robot)?;
                Ok(d)
            })
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, out)
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> Reduced<'py, Bound<'py, PyTuple>> {
        let c: TeamPoseCheckpoint = dispatch!(&self.inner, s => s.checkpoint());
        let robots: Vec<RobotRow> = c
            .robots
            .iter()
            .map(|r| {
                (
                    r.step,
                    r.robot.clone(),
                    r.heading,
                    r.prior.clone(),
                    outlier_rows(&r.outliers),
                    recovery_rows(&r.recoveries),
                )
            })
            .collect();
        let links: Vec<LinkRow> = c
            .links
            .iter()
            .map(|l| {
                (
                    l.step,
                    l.robot,
                    l.kind.name().to_string(),
                    l.via,
                    l.measurement,
                )
            })
            .collect();
        let outs: Vec<TeamOutlierRow> = c
            .outliers
            .iter()
            .map(|o| (o.step, o.measurement, o.observer, o.target, o.stage.code()))
            .collect();
        let recs: Vec<(usize, usize, RecoveryRow)> = c
            .recoveries
            .iter()
            .map(|r| (r.team_step, r.robot, recovery_row(&r.recovery)))
            .collect();
        let args = PyTuple::new(
            py,
            [
                self.shape().into_pyobject(py)?.into_any(),
                options_tuple(&c.options).into_pyobject(py)?.into_any(),
                robots.into_pyobject(py)?.into_any(),
                c.known.into_pyobject(py)?.into_any(),
                c.bounded.into_pyobject(py)?.into_any(),
                c.landmarks.into_pyobject(py)?.into_any(),
                c.prior.into_pyobject(py)?.into_any(),
                (c.updates, c.unlinked).into_pyobject(py)?.into_any(),
                links.into_pyobject(py)?.into_any(),
                outs.into_pyobject(py)?.into_any(),
                recs.into_pyobject(py)?.into_any(),
            ],
        )?;
        reduce_by(py, "_restore_team_pose_slam", args)
    }

    fn __repr__(&self) -> String {
        let (n, k, u) = dispatch!(&self.inner, s => (s.n_robots(), (0..s.n_robots()).filter(|&i| s.is_known(i)).count(), s.updates()));
        format!(
            "TeamPoseSlam(shape={:?}, n_robots={n}, known={k}, updates={u})",
            self.shape()
        )
    }
}

/// A pickled robot filter `(step, position row, heading, prior row, outliers, recoveries)`
/// (its own map holds no set between updates).
type RobotRow = (
    usize,
    Vec<f64>,
    (f64, f64),
    Option<Vec<f64>>,
    Vec<OutlierRow>,
    Vec<RecoveryRow>,
);
/// A pickled link `(step, robot, kind name, via, measurement)`.
type LinkRow = (usize, usize, String, usize, usize);
/// A pickled team outlier `(step, measurement, observer, target, stage code)`.
type TeamOutlierRow = (usize, usize, usize, usize, u8);

/// Unpickling of `TeamPoseSlam` (validated by the core).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn _restore_team_pose_slam(
    py: Python<'_>,
    shape: &str,
    options: OptionsRow,
    robots: Vec<RobotRow>,
    known: Vec<bool>,
    bounded: Vec<bool>,
    landmarks: Vec<f64>,
    prior: Option<Vec<f64>>,
    counts: (usize, usize),
    links: Vec<LinkRow>,
    outliers: Vec<TeamOutlierRow>,
    recoveries: Vec<(usize, usize, RecoveryRow)>,
) -> PyResult<PyTeamPoseSlam> {
    let bad = |what: &str| bad_pickle(py, "TeamPoseSlam", what);
    let shape = shape_of(py, shape, "TeamPoseSlam")?;
    let options = options_of(py, &options)?;
    let robots = robots
        .into_iter()
        .map(|(step, robot, heading, prior, outs, recs)| {
            Ok(PoseCheckpoint {
                shape,
                step,
                options,
                robot,
                heading,
                bounded: Vec::new(),
                landmarks: Vec::new(),
                prior,
                outliers: outliers_of(py, outs)?,
                recoveries: recs
                    .into_iter()
                    .map(|r| recovery_of(py, r))
                    .collect::<PyResult<_>>()?,
                turn_windows: Vec::new(),
                turn_history: Vec::new(),
                turn_sum: (0.0, 0.0),
                turn_conflicts: 0,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let links = links
        .into_iter()
        .map(|(step, robot, kind, via, measurement)| {
            Ok(TeamLink {
                step,
                robot,
                kind: LinkKind::from_name(&kind).ok_or_else(|| bad("link kind"))?,
                via,
                measurement,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let outliers = outliers
        .into_iter()
        .map(|(step, measurement, observer, target, c)| {
            Ok(TeamPoseOutlier {
                step,
                measurement,
                observer,
                target,
                stage: PoseOutlierStage::from_code(c).ok_or_else(|| bad("outlier stage"))?,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let recoveries = recoveries
        .into_iter()
        .map(|(team_step, robot, r)| {
            Ok(TeamRecovery {
                team_step,
                robot,
                recovery: recovery_of(py, r)?,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let c = TeamPoseCheckpoint {
        shape,
        options,
        robots,
        known,
        bounded,
        landmarks,
        prior,
        updates: counts.0,
        links,
        outliers,
        recoveries,
        unlinked: counts.1,
    };
    let inner =
        by_shape!(py, shape, "TeamPoseSlam", S => guarded(py, || TeamPoseSlam::<S>::restore(&c))?);
    Ok(PyTeamPoseSlam { inner })
}

/// Adds this module's class to `smest._core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTeamPoseSlam>()?;
    m.add_function(wrap_pyfunction!(_restore_team_pose_slam, m)?)
}
