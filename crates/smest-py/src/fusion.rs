//! Bindings of map fusion (SPEC 6.2) and the team filter (SPEC 6.1).
//!
//! Map arrays are `(N, 2, 2)` (feature, axis, lower/upper) and stacks of maps `(k, N, 2, 2)`.
//! A NaN or infinite bound means "no information on that side"; a feature a map did not see has
//! all four bounds NaN (or -inf/+inf). Features are numbered robots first, then landmarks.

use numpy::ndarray::{Array2, Array3};
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use smest_core::fusion::{
    fuse_maps_with, translation_to, BoxMap, Fusion, FusionMethod, RangeBearing, Target,
    TeamOutlier, TeamOutlierStage, TeamSlam,
};
use smest_core::nalgebra::Vector2;
use smest_core::Box2;

use crate::args::{flag, Array, FusionMethodArg, Ids, PerItem, PerItemPair, PointList};
use crate::convert::{reduce_by, Array1Out, Array2Out, Reduced};
use crate::errors::{detached, guarded, prefixed};
use crate::exceptions::{InvalidInputError, ShapeError};
use crate::getters::pymethods_with_getters;
use crate::sets::PyBox;

/// One map from `N x 2 x 2` row-major values (NaN bounds: no information).
fn map_from_values(py: Python<'_>, v: &[f64], n: usize, what: &str) -> PyResult<BoxMap> {
    let mut lo = Vec::with_capacity(n);
    let mut hi = Vec::with_capacity(n);
    for j in 0..n {
        let b = &v[4 * j..4 * j + 4];
        let fix = |x: f64, inf: f64| if x.is_nan() { inf } else { x };
        lo.push([fix(b[0], f64::NEG_INFINITY), fix(b[2], f64::NEG_INFINITY)]);
        hi.push([fix(b[1], f64::INFINITY), fix(b[3], f64::INFINITY)]);
    }
    guarded(py, || BoxMap::new(lo, hi)).map_err(|e| prefixed(py, e, what))
}

fn check_map_shape(py: Python<'_>, shape: &[usize], what: &str) -> PyResult<()> {
    let tail = &shape[shape.len() - 2..];
    if tail != [2, 2] {
        return Err(ShapeError::new_err(
            py,
            format!(
                "{what}: expected shape (..., N, 2, 2) (feature, axis, lower/upper), got {shape:?}"
            ),
        ));
    }
    Ok(())
}

/// `(N, 2, 2)` bounds of a map (infinite where unbounded).
fn bounds_out<'py>(py: Python<'py>, m: &BoxMap) -> Bound<'py, PyArray3<f64>> {
    let a = Array3::from_shape_fn((m.len(), 2, 2), |(j, ax, s)| {
        if s == 0 {
            m.lower()[j][ax]
        } else {
            m.upper()[j][ax]
        }
    });
    PyArray3::from_owned_array(py, a)
}

/// `(N, 2)` lower or upper corners of a map's feature boxes.
fn corners_out<'py>(
    py: Python<'py>,
    m: &BoxMap,
    corners: fn(&BoxMap) -> &[[f64; 2]],
) -> Array2Out<'py> {
    let c = corners(m);
    PyArray2::from_owned_array(py, Array2::from_shape_fn((m.len(), 2), |(j, a)| c[j][a]))
}

/// `(n, 2, 2)` bounds of a list of sets, NaN for unknown sets.
fn sets_out<'py>(py: Python<'py>, sets: &[Option<Box2>]) -> Bound<'py, PyArray3<f64>> {
    let a = Array3::from_shape_fn((sets.len(), 2, 2), |(j, ax, s)| match &sets[j] {
        Some(b) if s == 0 => b.lower()[ax],
        Some(b) => b.upper()[ax],
        None => f64::NAN,
    });
    PyArray3::from_owned_array(py, a)
}

fn box_out(py: Python<'_>, b: Option<&Box2>) -> PyResult<Option<Py<PyBox>>> {
    b.map(|b| Py::new(py, crate::sets::box2_out(b))).transpose()
}

fn truth_arg(truth: &PointList<'_>, n: usize) -> PyResult<Vec<Vector2<f64>>> {
    truth.get("truth", Some(n))
}

/// fuse_map_bounds(maps, method="clarabel"): SPEC 6.2 fusion of a stack of box maps, shape
/// (k, N, 2, 2) (map, feature, axis, lower/upper); NaN/inf bounds = no information. Returns a
/// FusionResult. `method`: "clarabel" (interior point, the default) or "assignment" (exact,
/// through the LP's dual assignment problem, O(N^3)); same optimal value.
///
/// Raises MapInconsistencyError (an EmptySetError with `.features`, `.axis`, `.gap`) when the
/// maps contradict each other, SolverError if clarabel fails. The interpreter is released.
#[pyfunction]
#[pyo3(signature = (maps, method=None))]
pub fn fuse_map_bounds(
    py: Python<'_>,
    maps: Array<'_>,
    method: Option<FusionMethodArg>,
) -> PyResult<PyFusionResult> {
    let method = method.map_or(FusionMethod::Clarabel, |m| m.0);
    let (shape, v) = maps.get("maps", 4)?;
    check_map_shape(py, &shape, "maps")?;
    let (k, n) = (shape[0], shape[1]);
    let maps = (0..k)
        .map(|i| map_from_values(py, &v[4 * n * i..4 * n * (i + 1)], n, &format!("maps[{i}]")))
        .collect::<PyResult<Vec<_>>>()?;
    let f = detached(py, || fuse_maps_with(&maps, method))?;
    Ok(PyFusionResult { inner: f })
}

/// contains_up_to_translation(bounds, truth): whether the map (N, 2, 2) contains the
/// configuration truth (N, 2) up to a translation (per axis, the intersection over features of
/// [m_j - x_j, M_j - x_j] is non-empty, up to a few ulps).
#[pyfunction]
pub fn contains_up_to_translation(
    py: Python<'_>,
    bounds: Array<'_>,
    truth: PointList<'_>,
) -> PyResult<bool> {
    Ok(translation(py, bounds, truth)?.is_some())
}

fn translation(
    py: Python<'_>,
    bounds: Array<'_>,
    truth: PointList<'_>,
) -> PyResult<Option<Vector2<f64>>> {
    let (shape, v) = bounds.get("bounds", 3)?;
    check_map_shape(py, &shape, "bounds")?;
    let m = map_from_values(py, &v, shape[0], "bounds")?;
    let x = truth_arg(&truth, m.len())?;
    guarded(py, || translation_to(&m, &x))
}

/// The result of a map fusion (SPEC 6.2): the fused map and its uncertainty statistics.
///
/// Attributes: `bounds` (N, 2, 2) (infinite for features the fusion cannot place), `lower` /
/// `upper` (N, 2), `known` (N,) bool, `areas` (N,), `anchors` (the feature whose lower bound is
/// 0, per axis), `input_uncertainty` (k,) (sum of feature-box areas of each input, inf if one is
/// unbounded), `fused_uncertainty`, `average_input_uncertainty`, `best_input_uncertainty`,
/// `reduction_vs_average_pct`, `reduction_vs_best_pct` (100 (ref - fused) / ref).
#[pyclass(module = "smest._core", name = "FusionResult", frozen)]
pub struct PyFusionResult {
    inner: Fusion,
}

pymethods_with_getters! {
    PyFusionResult;
    getters {
        bounds(s, py: 'py) -> Bound<'py, PyArray3<f64>> { bounds_out(py, &s.inner.map) }
        lower(s, py: 'py) -> Array2Out<'py> { corners_out(py, &s.inner.map, BoxMap::lower) }
        upper(s, py: 'py) -> Array2Out<'py> { corners_out(py, &s.inner.map, BoxMap::upper) }
        known(s, py: 'py) -> Bound<'py, PyArray1<bool>> {
            let m = &s.inner.map;
            PyArray1::from_vec(py, (0..m.len()).map(|j| m.is_bounded(j)).collect())
        }
        areas(s, py: 'py) -> Array1Out<'py> {
            let m = &s.inner.map;
            PyArray1::from_vec(py, (0..m.len()).map(|j| m.area(j)).collect())
        }
        n_features(s) -> usize { s.inner.map.len() }
        anchors(s) -> (Option<usize>, Option<usize>) { (s.inner.anchors[0], s.inner.anchors[1]) }
        input_uncertainty(s, py: 'py) -> Array1Out<'py> {
            PyArray1::from_slice(py, &s.inner.stats.inputs)
        }
        fused_uncertainty(s) -> f64 { s.inner.stats.fused }
        average_input_uncertainty(s) -> f64 { s.inner.stats.average }
        best_input_uncertainty(s) -> f64 { s.inner.stats.best }
        reduction_vs_average_pct(s) -> f64 { s.inner.stats.reduction_vs_average_pct }
        reduction_vs_best_pct(s) -> f64 { s.inner.stats.reduction_vs_best_pct }
    }

    /// feature(j): feature j's fused box (a 2-D Box), or None if the fusion cannot place it.
    fn feature(&self, py: Python<'_>, j: usize) -> PyResult<Option<Py<PyBox>>> {
        box_out(py, self.inner.map.feature(j).as_ref())
    }
    /// contains(truth): whether the fused map contains the configuration truth (N, 2) up to a
    /// translation.
    fn contains(&self, py: Python<'_>, truth: PointList<'_>) -> PyResult<bool> {
        Ok(self.translation_to(py, truth)?.is_some())
    }
    /// translation_to(truth): a translation t (2,) with truth[j] + t in feature j's box for every
    /// j, or None.
    fn translation_to<'py>(
        &self,
        py: Python<'py>,
        truth: PointList<'_>,
    ) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        let x = truth_arg(&truth, self.inner.map.len())?;
        let t = guarded(py, || translation_to(&self.inner.map, &x))?;
        Ok(t.map(|t| PyArray1::from_slice(py, t.as_slice())))
    }
    fn __repr__(&self) -> String {
        let s = &self.inner.stats;
        format!(
            "FusionResult(n_features={}, maps={}, fused_uncertainty={:.6e}, \
             reduction_vs_average_pct={:.3}, reduction_vs_best_pct={:.3})",
            self.inner.map.len(),
            s.inputs.len(),
            s.fused,
            s.reduction_vs_average_pct,
            s.reduction_vs_best_pct
        )
    }
}

/// Who made the measurements of a call.
enum Observers<'a, 'py> {
    /// One robot made them all.
    One(usize),
    /// `observers[k]` made measurement k.
    Each(&'a Ids<'py>),
}

/// The measurement arguments of a call as given: targets, ranges, bearings, eps_range,
/// eps_bearing (the bounds scalars or one per measurement).
type Scan<'py> = (
    Ids<'py>,
    PerItem<'py>,
    PerItem<'py>,
    PerItem<'py>,
    PerItem<'py>,
);

/// The range-bearing measurements of a call, targets checked against the team's features.
fn measurements(
    team: &TeamSlam,
    observers: Observers<'_, '_>,
    (targets, ranges, bearings, eps_range, eps_bearing): Scan<'_>,
) -> PyResult<Vec<RangeBearing>> {
    let py = targets.py();
    let t = targets.get("targets")?;
    let len = t.len();
    let obs = match observers {
        Observers::Each(o) => {
            let o = o.get("observers")?;
            if o.len() != len {
                return Err(ShapeError::new_err(
                    py,
                    format!("observers: expected {len} values, got {}", o.len()),
                ));
            }
            o
        }
        Observers::One(j) => vec![j; len],
    };
    let r = ranges.get("ranges", len)?;
    let b = bearings.get("bearings", len)?;
    let er = eps_range.get("eps_range", len)?;
    let eb = eps_bearing.get("eps_bearing", len)?;
    let (n, m) = (team.n_robots(), team.n_landmarks());
    (0..len)
        .map(|i| {
            if t[i] >= n + m {
                return Err(InvalidInputError::new_err(
                    py,
                    format!(
                        "targets[{i}] = {} out of range: features are robots 0..{n} then \
                         landmarks {n}..{}",
                        t[i],
                        n + m
                    ),
                ));
            }
            Ok(RangeBearing {
                observer: obs[i],
                target: Target::from_feature(t[i], n),
                range: r[i],
                bearing: b[i],
                eps_range: er[i],
                eps_bearing: eb[i],
            })
        })
        .collect()
}

/// Initial sets (k, 2, 2), NaN (all four) = unknown.
fn initial_sets(
    obj: Option<Array<'_>>,
    what: &str,
    k: usize,
) -> PyResult<Option<Vec<Option<Box2>>>> {
    let Some(obj) = obj else {
        return Ok(None);
    };
    let py = obj.py();
    let (shape, v) = obj.get(what, 3)?;
    if shape != [k, 2, 2] {
        return Err(ShapeError::new_err(
            py,
            format!("{what}: expected shape ({k}, 2, 2), got {shape:?}"),
        ));
    }
    (0..k)
        .map(|j| {
            let b = &v[4 * j..4 * j + 4];
            if b.iter().all(|x| x.is_nan()) {
                return Ok(None);
            }
            let lo = Vector2::new(b[0], b[2]);
            let hi = Vector2::new(b[1], b[3]);
            guarded(py, || Box2::new(lo, hi)).map(Some)
        })
        .collect::<PyResult<Vec<_>>>()
        .map(Some)
}

/// `(k, 2, 2)` exact state of a list of sets: centre and half-widths per axis, NaN if unknown.
fn sets_state<'py>(py: Python<'py>, sets: &[Option<Box2>]) -> Bound<'py, PyArray3<f64>> {
    let a = Array3::from_shape_fn((sets.len(), 2, 2), |(j, ax, s)| match &sets[j] {
        Some(b) if s == 0 => b.center()[ax],
        Some(b) => b.half_widths()[ax],
        None => f64::NAN,
    });
    PyArray3::from_owned_array(py, a)
}

fn sets_from_state(obj: &Array<'_>, what: &str) -> PyResult<Vec<Option<Box2>>> {
    let py = obj.py();
    let (shape, v) = obj.get(what, 3)?;
    if shape.len() != 3 || shape[1..] != [2, 2] {
        return Err(ShapeError::new_err(
            py,
            format!("{what}: expected shape (k, 2, 2), got {shape:?}"),
        ));
    }
    (0..shape[0])
        .map(|j| {
            let b = &v[4 * j..4 * j + 4];
            if b.iter().all(|x| x.is_nan()) {
                return Ok(None);
            }
            let (c, h) = (Vector2::new(b[0], b[2]), Vector2::new(b[1], b[3]));
            guarded(py, || Box2::from_center(c, h)).map(Some)
        })
        .collect()
}

fn stage_from_name(py: Python<'_>, s: &str) -> PyResult<TeamOutlierStage> {
    Ok(match s {
        "measurement" => TeamOutlierStage::Measurement,
        "observer" => TeamOutlierStage::Observer,
        "target_robot" => TeamOutlierStage::TargetRobot,
        "landmark" => TeamOutlierStage::Landmark,
        other => {
            return Err(InvalidInputError::new_err(
                py,
                format!("unknown outlier stage {other:?}"),
            ))
        }
    })
}

/// Restore a pickled TeamSlam exactly (sets, mode, update count, outliers).
#[pyfunction]
pub fn _restore_team(
    py: Python<'_>,
    robots: Array<'_>,
    landmarks: Array<'_>,
    robust: bool,
    updates: usize,
    outliers: Vec<(usize, usize, usize, usize, String)>,
) -> PyResult<PyTeamSlam> {
    let r = sets_from_state(&robots, "robots")?;
    let l = sets_from_state(&landmarks, "landmarks")?;
    let n = r.len();
    let o = outliers
        .into_iter()
        .map(|(step, measurement, observer, target, stage)| {
            Ok(TeamOutlier {
                step,
                measurement,
                observer,
                target: Target::from_feature(target, n),
                stage: stage_from_name(py, &stage)?,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    guarded(py, || TeamSlam::restore(r, l, robust, updates, o)).map(|inner| PyTeamSlam { inner })
}

fn stage_name(s: TeamOutlierStage) -> &'static str {
    match s {
        TeamOutlierStage::Measurement => "measurement",
        TeamOutlierStage::Observer => "observer",
        TeamOutlierStage::TargetRobot => "target_robot",
        TeamOutlierStage::Landmark => "landmark",
    }
}

/// TeamSlam(n_robots, n_landmarks, robots=None, landmarks=None, robust=False)
///
/// The team filter of cooperative localization and mapping (SPEC 6.1) with boxes: n robots
/// measuring range and absolute bearing (shared compass) to landmarks and to each other.
/// Features are numbered robots first (0..n), then landmarks (n..n+m); measurement `targets`
/// use that numbering. Sets are given/returned as (k, 2, 2) bounds (axis, lower/upper), NaN
/// for unknown. Default initial sets: robot 0 is the point 0 (its start is the frame), every
/// other robot and landmark unknown; or call `initialize(...)` (self-centred maps + fusion).
///
/// Guarantee: if the initial sets contain the truth and every bound holds, every set contains
/// the truth after every call. Robust mode flags and skips a measurement that empties a set
/// (`outliers`); strict mode raises EmptySetError (`measurement` = index in the batch, `step` =
/// update index) and leaves the filter unchanged.
#[pyclass(module = "smest._core", name = "TeamSlam")]
pub struct PyTeamSlam {
    inner: TeamSlam,
}

pymethods_with_getters! {
    PyTeamSlam;
    getters {
        /// Number of robots n.
        n_robots(s) -> usize { s.inner.n_robots() }
        /// Number of landmarks m.
        n_landmarks(s) -> usize { s.inner.n_landmarks() }
        /// Number of successful updates (batches) so far.
        updates(s) -> usize { s.inner.updates() }
        /// Robot sets, (n, 2, 2) bounds (NaN: unknown).
        robots(s, py: 'py) -> Bound<'py, PyArray3<f64>> { sets_out(py, s.inner.robots()) }
        /// Landmark sets, (m, 2, 2) bounds (NaN: not seen yet).
        landmarks(s, py: 'py) -> Bound<'py, PyArray3<f64>> { sets_out(py, s.inner.landmarks()) }
        /// Flagged measurements: (update, index in batch, observer, target feature, stage) tuples.
        outliers(s) -> Vec<(usize, usize, usize, usize, &'static str)> {
            let n = s.inner.n_robots();
            let outlier = |o: &TeamOutlier| {
                let stage = stage_name(o.stage);
                (o.step, o.measurement, o.observer, o.target.feature(n), stage)
            };
            s.inner.outliers().iter().map(outlier).collect()
        }
        /// Sum of the robot box areas (inf if a robot is unknown).
        robot_uncertainty(s) -> f64 { s.inner.robot_uncertainty() }
        /// Sum of the landmark box areas (inf if a landmark is unknown).
        landmark_uncertainty(s) -> f64 { s.inner.landmark_uncertainty() }
    }

    #[new]
    #[pyo3(signature = (n_robots, n_landmarks, robots=None, landmarks=None, robust=None))]
    fn new(
        py: Python<'_>,
        n_robots: usize,
        n_landmarks: usize,
        robots: Option<Array<'_>>,
        landmarks: Option<Array<'_>>,
        robust: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let robust = flag(robust, "robust", false)?;
        let mut inner = guarded(py, || TeamSlam::new(n_robots, n_landmarks, robust))?;
        if let Some(r) = initial_sets(robots, "robots", n_robots)? {
            for (i, b) in r.into_iter().enumerate() {
                guarded(py, || inner.set_robot(i, b))?;
            }
        }
        if let Some(l) = initial_sets(landmarks, "landmarks", n_landmarks)? {
            for (h, b) in l.into_iter().enumerate() {
                guarded(py, || inner.set_landmark(h, b))?;
            }
        }
        Ok(PyTeamSlam { inner })
    }

    /// Whether inconsistent measurements are flagged and skipped.
    #[getter]
    fn get_robust(&self) -> bool {
        self.inner.robust()
    }
    #[setter]
    fn set_robust(&mut self, value: bool) {
        self.inner.set_robust(value)
    }
    /// robot(i): robot i's set (a 2-D Box) or None if unknown.
    fn robot(&self, py: Python<'_>, i: usize) -> PyResult<Option<Py<PyBox>>> {
        check_index(py, i, self.inner.n_robots(), "robot")?;
        box_out(py, self.inner.robot(i))
    }
    /// landmark(h): landmark h's set (a 2-D Box) or None if not seen yet.
    fn landmark(&self, py: Python<'_>, h: usize) -> PyResult<Option<Py<PyBox>>> {
        check_index(py, h, self.inner.n_landmarks(), "landmark")?;
        box_out(py, self.inner.landmark(h))
    }
    /// map_bounds(): the team's map (robots then landmarks), (n + m, 2, 2), infinite bounds for
    /// unknown sets (the format of fuse_maps).
    fn map_bounds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        bounds_out(py, &self.inner.map())
    }

    /// predict(robot, u, eps_u): step 1 (Prop. 2.1) for one robot: R + u + B(0, eps_u);
    /// eps_u is (2,) or a scalar (per axis). An unknown robot stays unknown.
    fn predict(
        &mut self,
        py: Python<'_>,
        robot: usize,
        u: PerItemPair<'_>,
        eps_u: PerItemPair<'_>,
    ) -> PyResult<()> {
        let u = u.get("u", 1)?[0];
        let e = eps_u.get("eps_u", 1)?[0];
        guarded(py, || self.inner.predict(robot, u, e))
    }

    /// update(robot, targets, ranges, bearings, eps_range, eps_bearing): steps 2-4 of SPEC 6.1
    /// on robot `robot`'s measurements of the features `targets` (robots 0..n, landmarks
    /// n..n+m). Bounds are scalars or one per measurement. Returns the number of outliers
    /// flagged (robust mode).
    #[allow(clippy::too_many_arguments)]
    fn update(
        &mut self,
        py: Python<'_>,
        robot: usize,
        targets: Ids<'_>,
        ranges: PerItem<'_>,
        bearings: PerItem<'_>,
        eps_range: PerItem<'_>,
        eps_bearing: PerItem<'_>,
    ) -> PyResult<usize> {
        let z = measurements(
            &self.inner,
            Observers::One(robot),
            (targets, ranges, bearings, eps_range, eps_bearing),
        )?;
        guarded(py, || self.inner.update(&z))
    }

    /// step(u, eps_u, observers, targets, ranges, bearings, eps_range, eps_bearing): one
    /// synchronous SPEC 6.1 step for the whole team: every robot's time update (u (n, 2),
    /// eps_u (n, 2) / (2,) / scalar), then steps 2-4 on the batch of measurements (observer
    /// robot, target feature, ...). Transactional. Returns the number of outliers flagged.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        py: Python<'_>,
        u: PerItemPair<'_>,
        eps_u: PerItemPair<'_>,
        observers: Ids<'_>,
        targets: Ids<'_>,
        ranges: PerItem<'_>,
        bearings: PerItem<'_>,
        eps_range: PerItem<'_>,
        eps_bearing: PerItem<'_>,
    ) -> PyResult<usize> {
        let n = self.inner.n_robots();
        let u = u.get("u", n)?;
        let e = eps_u.get("eps_u", n)?;
        let z = measurements(
            &self.inner,
            Observers::Each(&observers),
            (targets, ranges, bearings, eps_range, eps_bearing),
        )?;
        guarded(py, || self.inner.step(&u, &e, &z))
    }

    /// initialize(observers, targets, ranges, bearings, eps_range, eps_bearing): SPEC 6.1
    /// initialization: each robot's self-centred map from its own measurements (itself the
    /// point 0, each measured feature B{M_L}), fused by the LP (SPEC 6.2); the fused map
    /// replaces every set. Returns the FusionResult. Raises MapInconsistencyError on
    /// contradictory measurements.
    #[allow(clippy::too_many_arguments)]
    fn initialize(
        &mut self,
        py: Python<'_>,
        observers: Ids<'_>,
        targets: Ids<'_>,
        ranges: PerItem<'_>,
        bearings: PerItem<'_>,
        eps_range: PerItem<'_>,
        eps_bearing: PerItem<'_>,
    ) -> PyResult<PyFusionResult> {
        let z = measurements(
            &self.inner,
            Observers::Each(&observers),
            (targets, ranges, bearings, eps_range, eps_bearing),
        )?;
        let team = &mut self.inner;
        let f = detached(py, || team.initialize_by_fusion(&z))?;
        Ok(PyFusionResult { inner: f })
    }

    /// Pickling (exact): the sets as centres and half-widths, the mode, the update count and
    /// the outliers.
    fn __reduce__<'py>(&self, py: Python<'py>) -> Reduced<'py, Bound<'py, PyTuple>> {
        let args = (
            sets_state(py, self.inner.robots()),
            sets_state(py, self.inner.landmarks()),
            self.inner.robust(),
            self.inner.updates(),
            self.outliers(),
        )
            .into_pyobject(py)?;
        reduce_by(py, "_restore_team", args)
    }

    fn __repr__(&self) -> String {
        format!(
            "TeamSlam(n_robots={}, n_landmarks={}, robust={}, updates={}, outliers={})",
            self.inner.n_robots(),
            self.inner.n_landmarks(),
            if self.inner.robust() { "True" } else { "False" },
            self.inner.updates(),
            self.inner.outliers().len()
        )
    }
}

fn check_index(py: Python<'_>, i: usize, n: usize, what: &str) -> PyResult<()> {
    if i < n {
        Ok(())
    } else {
        Err(InvalidInputError::new_err(
            py,
            format!("{what} index {i} out of range (0..{n})"),
        ))
    }
}

/// self_centred_map(n_robots, n_landmarks, observer, targets, ranges, bearings, eps_range,
/// eps_bearing): robot `observer`'s self-centred box map (N, 2, 2): itself the point 0, each
/// measured feature B{M_L} (Prop. 4.2), others NaN-free infinite bounds (not seen).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn self_centred_map<'py>(
    py: Python<'py>,
    n_robots: usize,
    n_landmarks: usize,
    observer: usize,
    targets: Ids<'_>,
    ranges: PerItem<'_>,
    bearings: PerItem<'_>,
    eps_range: PerItem<'_>,
    eps_bearing: PerItem<'_>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let team = guarded(py, || TeamSlam::new(n_robots, n_landmarks, false))?;
    let z = measurements(
        &team,
        Observers::One(observer),
        (targets, ranges, bearings, eps_range, eps_bearing),
    )?;
    let m = guarded(py, || {
        smest_core::fusion::self_centered_map(n_robots, n_landmarks, observer, &z)
    })?;
    Ok(bounds_out(py, &m))
}

/// Adds this module's classes and functions to `smest._core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFusionResult>()?;
    m.add_class::<PyTeamSlam>()?;
    m.add_function(wrap_pyfunction!(fuse_map_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(contains_up_to_translation, m)?)?;
    m.add_function(wrap_pyfunction!(self_centred_map, m)?)?;
    m.add_function(wrap_pyfunction!(_restore_team, m)?)?;
    Ok(())
}
