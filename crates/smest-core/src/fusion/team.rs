//! The team filter of cooperative localization and mapping (SPEC 6.1), with boxes.
//!
//! `n` robots (motion (3.1): `p(k+1) = p(k) + u(k) + w(k)`, `|w_a| <= eps_a` per axis) and `m`
//! static landmarks. Robot `j` measures range and absolute bearing (shared compass) to other
//! robots and to landmarks; each measurement gives the annular sector `M_L` (4.24) of the
//! target's offset from the observer, so (Prop. 4.1) `target in observer + M_L` and
//! `observer in target + M_R`, `M_R = -M_L`; boxes use `B{M_L}` (Prop. 4.2, exact).
//!
//! One [`TeamSlam::update`] on a batch of measurements runs steps 2-4 of SPEC 6.1 (step 1 is
//! [`TeamSlam::predict`]; [`TeamSlam::step`] runs 1-4):
//! - step 2: `R^_pi = R_pi(k|k-1) ∩ A1,i ∩ A2`, over i's measurements of robots (their predicted
//!   sets) and of landmarks (their sets at k-1);
//! - step 3: `R_pi(k|k) = R^_pi ∩ A3,i`, over the other robots' measurements of i (their `R^`);
//! - step 4: `R_lh(k|k) = R_lh(k-1|k-1) ∩ A4`, over the robots that see h (their `R(k|k)`).
//!
//! Box ∩ box and box + box are exact, so each step's result is the minimum box of the SPEC's
//! intersection, rounded outward. Guarantee: if the initial sets contain the truth (in a common
//! frame) and every bound holds, every set contains the truth at every step.
//! Unknown sets (`None`) are unbounded: an unknown landmark takes `R_pj + B{M_L}` at its first
//! sighting (SPEC 5.3), an unknown robot `R_target + B{M_R}` when it sees a known feature (or is
//! seen by a known robot). Initialization by single-robot self-centered maps and fusion (SPEC 6.1):
//! [`TeamSlam::initialize_by_fusion`].
//!
//! Robust mode (as the SLAM filter of SPEC 5): a measurement that empties a set is flagged as an
//! outlier ([`TeamOutlier`]) and skipped in the remaining steps; strict mode returns
//! [`Error::Empty`] with the measurement's index in the batch and the update's index, leaving the
//! filter unchanged. (A wrong measurement that does not empty a set cannot be detected.)
//! Cost of an update: O(n + m + number of measurements), no allocation once the scratch buffers
//! have grown to the batch size (checked by `tests/team_alloc.rs`).

use nalgebra::Vector2;

use super::lp_fusion::{fuse_maps, Fusion};
use super::map::BoxMap;
use crate::check::{finite_scalar, nonnegative};
use crate::{AnnularSector, Box2, Error, Result};

/// What a measurement names: a robot or a landmark (0-based indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Target {
    /// Robot `i`.
    Robot(usize),
    /// Landmark `h`.
    Landmark(usize),
}

impl Target {
    /// The target as a feature index of the joint numbering (robots first, then landmarks).
    pub fn feature(self, n_robots: usize) -> usize {
        match self {
            Target::Robot(i) => i,
            Target::Landmark(h) => n_robots + h,
        }
    }

    /// The target named by feature index `f` of the joint numbering.
    pub fn from_feature(f: usize, n_robots: usize) -> Self {
        if f < n_robots {
            Target::Robot(f)
        } else {
            Target::Landmark(f - n_robots)
        }
    }
}

/// One range-and-absolute-bearing measurement of `target` by robot `observer` (4.4)-(4.5):
/// `|range - |target - observer|| <= eps_range`, `|wrap(bearing - atan2(target - observer))| <=
/// eps_bearing` (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeBearing {
    /// The measuring robot.
    pub observer: usize,
    /// The measured robot or landmark.
    pub target: Target,
    /// Measured range.
    pub range: f64,
    /// Measured absolute bearing (radians).
    pub bearing: f64,
    /// Range bound (>= 0).
    pub eps_range: f64,
    /// Bearing bound (>= 0, radians).
    pub eps_bearing: f64,
}

impl RangeBearing {
    /// The offset set `M_L` of this measurement (validated).
    pub fn sector(&self) -> Result<AnnularSector> {
        AnnularSector::new(self.range, self.eps_range, self.bearing, self.eps_bearing)
    }
}

/// Which step of SPEC 6.1 found a measurement inconsistent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TeamOutlierStage {
    /// The measurement alone is impossible (`range + eps_range < 0`).
    Measurement,
    /// Step 2: it emptied the observer's set.
    Observer,
    /// Step 3: it emptied the measured robot's set.
    TargetRobot,
    /// Step 4: it emptied the landmark's set.
    Landmark,
}

/// A measurement flagged (and skipped) in robust mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamOutlier {
    /// Index of the update (0-based count of successful [`TeamSlam::update`] calls before it).
    pub step: usize,
    /// Index of the measurement in its batch.
    pub measurement: usize,
    /// The measuring robot.
    pub observer: usize,
    /// The measured feature.
    pub target: Target,
    /// The step that found it.
    pub stage: TeamOutlierStage,
}

/// The team filter (SPEC 6.1) with boxes. See the module documentation.
#[derive(Debug, Clone)]
pub struct TeamSlam {
    robots: Vec<Option<Box2>>,
    landmarks: Vec<Option<Box2>>,
    robust: bool,
    updates: usize,
    outliers: Vec<TeamOutlier>,
    // Scratch buffers (reused: no allocation per update in steady state).
    offsets: Vec<Option<Box2>>,
    hat: Vec<Option<Box2>>,
    next_robots: Vec<Option<Box2>>,
    next_landmarks: Vec<Option<Box2>>,
    saved_robots: Vec<Option<Box2>>,
}

/// `set ∩= c` (an unknown set becomes `c`).
fn meet(set: &mut Option<Box2>, c: Box2) -> Result<()> {
    *set = Some(match set.take() {
        Some(s) => match s.intersect(&c) {
            Ok(b) => b,
            Err(e) => {
                *set = Some(s);
                return Err(e);
            }
        },
        None => c,
    });
    Ok(())
}

fn reflect(b: &Box2) -> Box2 {
    Box2::from_parts(-b.center(), *b.half_widths())
}

impl TeamSlam {
    /// A team of `n_robots >= 1` robots and `n_landmarks` landmarks in robot 0's start frame:
    /// robot 0 is the point 0 (SPEC 5.3), every other robot and every landmark unknown.
    pub fn new(n_robots: usize, n_landmarks: usize, robust: bool) -> Result<Self> {
        if n_robots == 0 {
            return Err(Error::Invalid("a team needs at least one robot".into()));
        }
        let mut robots = vec![None; n_robots];
        robots[0] = Some(Box2::point(Vector2::zeros())?);
        Self::with_sets(robots, vec![None; n_landmarks], robust)
    }

    /// A team with the given initial sets (`None`: unknown), all in one frame.
    pub fn with_sets(
        robots: Vec<Option<Box2>>,
        landmarks: Vec<Option<Box2>>,
        robust: bool,
    ) -> Result<Self> {
        if robots.is_empty() {
            return Err(Error::Invalid("a team needs at least one robot".into()));
        }
        Ok(TeamSlam {
            robots,
            landmarks,
            robust,
            updates: 0,
            outliers: Vec::new(),
            offsets: Vec::new(),
            hat: Vec::new(),
            next_robots: Vec::new(),
            next_landmarks: Vec::new(),
            saved_robots: Vec::new(),
        })
    }

    /// A filter restored from a checkpoint: its sets, mode, update count and outlier records
    /// (exactly as returned by the accessors). Errors: no robot, an outlier naming an index out
    /// of range.
    pub fn restore(
        robots: Vec<Option<Box2>>,
        landmarks: Vec<Option<Box2>>,
        robust: bool,
        updates: usize,
        outliers: Vec<TeamOutlier>,
    ) -> Result<Self> {
        let (n, m) = (robots.len(), landmarks.len());
        let mut t = Self::with_sets(robots, landmarks, robust)?;
        for o in &outliers {
            let bad = o.observer >= n
                || match o.target {
                    Target::Robot(i) => i >= n,
                    Target::Landmark(h) => h >= m,
                };
            if bad {
                return Err(Error::Invalid(format!("outlier record {o:?} out of range")));
            }
        }
        t.updates = updates;
        t.outliers = outliers;
        Ok(t)
    }

    /// Number of robots n.
    pub fn n_robots(&self) -> usize {
        self.robots.len()
    }
    /// Number of landmarks m.
    pub fn n_landmarks(&self) -> usize {
        self.landmarks.len()
    }
    /// Robot sets (`None`: unknown).
    pub fn robots(&self) -> &[Option<Box2>] {
        &self.robots
    }
    /// Landmark sets (`None`: not seen yet).
    pub fn landmarks(&self) -> &[Option<Box2>] {
        &self.landmarks
    }
    /// Robot `i`'s set (`None`: unknown or out of range).
    pub fn robot(&self, i: usize) -> Option<&Box2> {
        self.robots.get(i).and_then(|b| b.as_ref())
    }
    /// Landmark `h`'s set (`None`: unknown or out of range).
    pub fn landmark(&self, h: usize) -> Option<&Box2> {
        self.landmarks.get(h).and_then(|b| b.as_ref())
    }
    /// Whether inconsistent measurements are skipped (robust) or reported (strict).
    pub fn robust(&self) -> bool {
        self.robust
    }
    /// Switches robust mode.
    pub fn set_robust(&mut self, robust: bool) {
        self.robust = robust;
    }
    /// Number of successful updates so far.
    pub fn updates(&self) -> usize {
        self.updates
    }
    /// Every measurement flagged so far (robust mode).
    pub fn outliers(&self) -> &[TeamOutlier] {
        &self.outliers
    }

    /// Replaces robot `i`'s set. Errors: `i` out of range.
    pub fn set_robot(&mut self, i: usize, set: Option<Box2>) -> Result<()> {
        replace_set(&mut self.robots, i, set, "robot")
    }

    /// Replaces landmark `h`'s set. Errors: `h` out of range.
    pub fn set_landmark(&mut self, h: usize, set: Option<Box2>) -> Result<()> {
        replace_set(&mut self.landmarks, h, set, "landmark")
    }

    /// The team's map: robots then landmarks (unknown sets unbounded), e.g. for a fusion.
    pub fn map(&self) -> BoxMap {
        let all: Vec<Option<Box2>> = self
            .robots
            .iter()
            .chain(self.landmarks.iter())
            .cloned()
            .collect();
        BoxMap::from_boxes(&all)
    }

    /// Sum of the robot box areas (`+inf` if a robot is unknown).
    pub fn robot_uncertainty(&self) -> f64 {
        total_area(&self.robots)
    }

    /// Sum of the landmark box areas (`+inf` if a landmark is unknown).
    pub fn landmark_uncertainty(&self) -> f64 {
        total_area(&self.landmarks)
    }

    /// Step 1 of SPEC 6.1 for robot `robot` (Prop. 2.1): `R(k|k-1) = R(k-1|k-1) + u + B(0, eps)`.
    /// An unknown robot stays unknown. Errors: index, non-finite `u`, negative or non-finite
    /// `eps`; the set is unchanged on error.
    pub fn predict(&mut self, robot: usize, u: Vector2<f64>, eps: Vector2<f64>) -> Result<()> {
        let n = self.n_robots();
        if robot >= n {
            return Err(index_error("robot", robot, n));
        }
        let w = motion_box(u, eps)?;
        if let Some(b) = &self.robots[robot] {
            self.robots[robot] = Some(b.minkowski_sum(&w)?);
        }
        Ok(())
    }

    /// Steps 2-4 of SPEC 6.1 on one batch of measurements (any observers; a per-robot update is
    /// a batch with one observer). Returns the number of outliers flagged by this call (robust
    /// mode). Errors (the filter is then unchanged): an index out of range, a robot measuring
    /// itself, a non-finite or negative value; strict mode: [`Error::Empty`] at the measurement
    /// that emptied a set.
    pub fn update(&mut self, z: &[RangeBearing]) -> Result<usize> {
        let before = self.outliers.len();
        self.validate(z)?;
        let step = self.updates;
        // Offset boxes B{M_L} (Prop. 4.2); `None` marks a skipped measurement.
        self.offsets.clear();
        for (idx, m) in z.iter().enumerate() {
            match m.sector() {
                Ok(s) => self.offsets.push(Some(s.landmark_offset_box())),
                Err(Error::Empty { .. }) if self.robust => {
                    self.offsets.push(None);
                    self.flag(idx, m, TeamOutlierStage::Measurement);
                }
                Err(e) => return Err(self.fail(e, idx, before)),
            }
        }
        // Step 2: each observer against the predicted robots and the landmarks at k-1.
        self.hat.clone_from(&self.robots);
        self.meet_measured(z, TeamOutlierStage::Observer, before)?;
        // Step 3: each robot against the other robots' measurements of it (their R^).
        self.next_robots.clone_from(&self.hat);
        self.meet_measured(z, TeamOutlierStage::TargetRobot, before)?;
        // Step 4: each landmark against the robots that see it (their R(k|k)).
        self.next_landmarks.clone_from(&self.landmarks);
        self.meet_measured(z, TeamOutlierStage::Landmark, before)?;
        std::mem::swap(&mut self.robots, &mut self.next_robots);
        std::mem::swap(&mut self.landmarks, &mut self.next_landmarks);
        self.updates = step + 1;
        Ok(self.outliers.len() - before)
    }

    /// Steps 1-4 of SPEC 6.1: every robot's time update (`u[i]`, bound `eps[i]`), then
    /// [`TeamSlam::update`] on the batch `z`. Transactional: on error nothing changes.
    pub fn step(
        &mut self,
        u: &[Vector2<f64>],
        eps: &[Vector2<f64>],
        z: &[RangeBearing],
    ) -> Result<usize> {
        let n = self.n_robots();
        crate::check::length(u.len(), n, "odometry u")?;
        crate::check::length(eps.len(), n, "odometry bounds")?;
        for i in 0..n {
            motion_box(u[i], eps[i])?;
        }
        self.validate(z)?;
        self.saved_robots.clone_from(&self.robots);
        for i in 0..n {
            if let Err(e) = self.predict(i, u[i], eps[i]) {
                std::mem::swap(&mut self.robots, &mut self.saved_robots);
                return Err(e);
            }
        }
        match self.update(z) {
            Ok(k) => Ok(k),
            Err(e) => {
                std::mem::swap(&mut self.robots, &mut self.saved_robots);
                Err(e)
            }
        }
    }

    /// Initialization of SPEC 6.1: every robot builds its self-centered map from its own
    /// measurements in `z` ([`self_centered_map`]), the maps are fused (SPEC 6.2) and the fused
    /// map replaces every robot and landmark set (the frame becomes the fused one; features the
    /// fusion cannot place become unknown). Returns the fusion. Errors: as [`self_centered_map`]
    /// and [`fuse_maps`] (contradictory measurements); the filter is then unchanged.
    pub fn initialize_by_fusion(&mut self, z: &[RangeBearing]) -> Result<Fusion> {
        self.validate(z)?;
        let (n, m) = (self.n_robots(), self.n_landmarks());
        let maps = (0..n)
            .map(|j| self_centered_map(n, m, j, z))
            .collect::<Result<Vec<_>>>()?;
        let fusion = fuse_maps(&maps)?;
        for i in 0..n {
            self.robots[i] = fusion.map.feature(i);
        }
        for h in 0..m {
            self.landmarks[h] = fusion.map.feature(n + h);
        }
        Ok(fusion)
    }

    fn validate(&self, z: &[RangeBearing]) -> Result<()> {
        let (n, m) = (self.n_robots(), self.n_landmarks());
        for (idx, r) in z.iter().enumerate() {
            validate_measurement(r, n, m).map_err(|e| match e {
                Error::Invalid(s) => Error::Invalid(format!("measurement {idx}: {s}")),
                e => e,
            })?;
        }
        Ok(())
    }

    fn flag(&mut self, idx: usize, m: &RangeBearing, stage: TeamOutlierStage) {
        self.outliers.push(TeamOutlier {
            step: self.updates,
            measurement: idx,
            observer: m.observer,
            target: m.target,
            stage,
        });
    }

    /// One of steps 2-4 of SPEC 6.1, named by the stage it flags, over the measurements not
    /// skipped, in order: `dest <- dest ∩ (source + M)` (Prop. 4.1, boxes exact) with
    /// - `Observer` (step 2): `dest = R^_observer`, `source` the target's predicted set (a
    ///   robot) or its set at k-1 (a landmark), `M = B{M_R} = -B{M_L}`;
    /// - `TargetRobot` (step 3): `dest` the measured robot's `R(k|k)`, `source = R^_observer`,
    ///   `M = B{M_L}`;
    /// - `Landmark` (step 4): `dest` the landmark's `R(k|k)`, `source = R_observer(k|k)`,
    ///   `M = B{M_L}`.
    ///
    /// An unknown source gives no constraint; an emptied `dest` is [`Self::skip_or_fail`].
    fn meet_measured(
        &mut self,
        z: &[RangeBearing],
        stage: TeamOutlierStage,
        before: usize,
    ) -> Result<()> {
        for (idx, m) in z.iter().enumerate() {
            let Some(off) = self.offsets[idx].clone() else {
                continue;
            };
            let (source, dest) = match (stage, m.target) {
                (TeamOutlierStage::Observer, Target::Robot(i)) => {
                    (&self.robots[i], &mut self.hat[m.observer])
                }
                (TeamOutlierStage::Observer, Target::Landmark(h)) => {
                    (&self.landmarks[h], &mut self.hat[m.observer])
                }
                (TeamOutlierStage::TargetRobot, Target::Robot(i)) => {
                    (&self.hat[m.observer], &mut self.next_robots[i])
                }
                (TeamOutlierStage::Landmark, Target::Landmark(l)) => {
                    (&self.next_robots[m.observer], &mut self.next_landmarks[l])
                }
                _ => continue,
            };
            let Some(s) = source else { continue };
            let sum = if stage == TeamOutlierStage::Observer {
                s.minkowski_sum(&reflect(&off))
            } else {
                s.minkowski_sum(&off)
            };
            let c = match sum {
                Ok(c) => c,
                Err(e) => return Err(self.fail(e, idx, before)),
            };
            if let Err(e) = meet(dest, c) {
                self.skip_or_fail(e, idx, m, stage, before)?;
            }
        }
        Ok(())
    }

    /// Robust: flag `idx` and skip it in the later steps; strict: fail.
    fn skip_or_fail(
        &mut self,
        e: Error,
        idx: usize,
        m: &RangeBearing,
        stage: TeamOutlierStage,
        before: usize,
    ) -> Result<()> {
        if self.robust && matches!(e, Error::Empty { .. }) {
            self.flag(idx, m, stage);
            self.offsets[idx] = None;
            Ok(())
        } else {
            Err(self.fail(e, idx, before))
        }
    }

    /// Undo this call's outlier records and tag the error with its position.
    fn fail(&mut self, e: Error, idx: usize, before: usize) -> Error {
        self.outliers.truncate(before);
        e.at_measurement(idx).at_step(self.updates)
    }
}

fn index_error(what: &str, i: usize, n: usize) -> Error {
    Error::Invalid(format!("{what} index {i} out of range (0..{n})"))
}

/// `sets[i] = set` (the set of robot or landmark `i`, `what` naming which in the error).
fn replace_set(sets: &mut [Option<Box2>], i: usize, set: Option<Box2>, what: &str) -> Result<()> {
    let n = sets.len();
    *sets.get_mut(i).ok_or_else(|| index_error(what, i, n))? = set;
    Ok(())
}

fn motion_box(u: Vector2<f64>, eps: Vector2<f64>) -> Result<Box2> {
    crate::check::finite_vector(&u, "odometry u")?;
    crate::check::finite_vector(&eps, "odometry bounds")?;
    crate::check::nonnegative_all(&eps, "odometry bounds")?;
    Box2::from_center(u, eps)
}

fn validate_measurement(r: &RangeBearing, n: usize, m: usize) -> Result<()> {
    if r.observer >= n {
        return Err(index_error("observer robot", r.observer, n));
    }
    match r.target {
        Target::Robot(i) if i >= n => return Err(index_error("target robot", i, n)),
        Target::Robot(i) if i == r.observer => {
            return Err(Error::Invalid(format!("robot {i} cannot measure itself")))
        }
        Target::Landmark(h) if h >= m => return Err(index_error("target landmark", h, m)),
        _ => {}
    }
    finite_scalar(r.range, "range")?;
    finite_scalar(r.bearing, "bearing")?;
    finite_scalar(r.eps_range, "eps_range")?;
    finite_scalar(r.eps_bearing, "eps_bearing")?;
    nonnegative(r.eps_range, "eps_range")?;
    nonnegative(r.eps_bearing, "eps_bearing")
}

fn total_area(sets: &[Option<Box2>]) -> f64 {
    sets.iter()
        .map(|b| b.as_ref().map_or(f64::INFINITY, |b| b.volume()))
        .sum()
}

/// The self-centered box map of robot `observer` (SPEC 6.1 initialization, E7): features robots
/// then landmarks; the observer is the point 0, every feature it measured in `z` is
/// `B{M_L}` (Prop. 4.2; intersected over repeated measurements), every other feature unseen.
/// Measurements by other robots are ignored. Errors: invalid measurements; repeated
/// measurements of one feature that contradict ([`Error::Empty`] at the measurement).
pub fn self_centered_map(
    n_robots: usize,
    n_landmarks: usize,
    observer: usize,
    z: &[RangeBearing],
) -> Result<BoxMap> {
    if observer >= n_robots {
        return Err(index_error("observer robot", observer, n_robots));
    }
    let mut feats: Vec<Option<Box2>> = vec![None; n_robots + n_landmarks];
    feats[observer] = Some(Box2::point(Vector2::zeros())?);
    for (idx, r) in z.iter().enumerate() {
        validate_measurement(r, n_robots, n_landmarks)?;
        if r.observer != observer {
            continue;
        }
        let off = r.sector().map_err(|e| e.at_measurement(idx))?;
        let f = r.target.feature(n_robots);
        meet(&mut feats[f], off.landmark_offset_box()).map_err(|e| e.at_measurement(idx))?;
    }
    Ok(BoxMap::from_boxes(&feats))
}
