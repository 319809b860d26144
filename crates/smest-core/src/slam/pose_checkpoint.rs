//! Save and restore a [`PoseSlam`] or a [`TeamPoseSlam`] exactly, as plain data (the Python
//! bindings pickle them).

use super::heading::HeadingInterval;
use super::map::{check_checkpoint_shape, checkpoint_row, LandmarkMap};
use super::pose_records::{PoseOutlier, PoseSlamOptions, Recovery};
use super::pose_slam::{PoseSet, PoseSlam};
use super::team_pose::{TeamLink, TeamPoseOutlier, TeamPoseSlam, TeamRecovery};
use super::turn_windows::{TurnRecord, TurnWindow, TurnWindows};
use crate::{Error, Result, Shape};

/// Everything a [`PoseSlam`] holds, as plain arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseCheckpoint {
    /// The set class.
    pub shape: Shape,
    /// Predictions made so far.
    pub step: usize,
    /// The options.
    pub options: PoseSlamOptions,
    /// The position set (`STRIDE` floats, [`crate::slam::SlamSet::write_row`]).
    pub robot: Vec<f64>,
    /// The heading interval.
    pub heading: (f64, f64),
    /// Whether each landmark is bounded.
    pub bounded: Vec<bool>,
    /// `m * STRIDE` floats, row `i` the set of landmark `i` (zeros when unbounded).
    pub landmarks: Vec<f64>,
    /// The prior of new landmarks.
    pub prior: Option<Vec<f64>>,
    /// The records.
    pub outliers: Vec<PoseOutlier>,
    /// The recoveries.
    pub recoveries: Vec<Recovery>,
    /// The turn windows (empty: none).
    pub turn_windows: Vec<TurnWindow>,
    /// Their history, oldest first (at most the longest window's length).
    pub turn_history: Vec<TurnRecord>,
    /// The running sum of the commanded turns and its rounding bound.
    pub turn_sum: (f64, f64),
    /// Windows skipped because they missed the predicted heading.
    pub turn_conflicts: usize,
}

impl<S: PoseSet> PoseSlam<S> {
    /// The state as plain arrays (O(m)).
    pub fn checkpoint(&self) -> PoseCheckpoint {
        let (bounded, landmarks) = self.map.to_rows();
        let (turn_history, sum, err, turn_conflicts) = self.turns.history();
        PoseCheckpoint {
            shape: S::SHAPE,
            step: self.step,
            options: self.options,
            robot: checkpoint_row(&self.robot),
            heading: (self.heading.lower(), self.heading.upper()),
            bounded,
            landmarks,
            prior: self.prior.as_ref().map(checkpoint_row),
            outliers: self.outliers.clone(),
            recoveries: self.recoveries.clone(),
            turn_windows: self.turns.windows().to_vec(),
            turn_history,
            turn_sum: (sum, err),
            turn_conflicts,
        }
    }

    /// The filter saved by [`PoseSlam::checkpoint`] (validated: class, lengths, every set, the
    /// options). It continues bit for bit like the saved one.
    pub fn restore(c: &PoseCheckpoint) -> Result<Self> {
        check_checkpoint_shape::<S>(c.shape, "PoseSlam")?;
        let m = c.bounded.len();
        let map = LandmarkMap::from_rows(&c.bounded, &c.landmarks)?;
        let robot = S::read_row(&c.robot)?;
        let heading = HeadingInterval::new(c.heading.0, c.heading.1)?;
        let mut s = PoseSlam::with_start(robot, heading, c.options)?;
        if let Some(p) = &c.prior {
            s.prior = Some(S::read_row(p)?);
        }
        s.map = map;
        s.scratch.slot = vec![u32::MAX; m];
        if c.outliers.iter().any(|o| o.landmark >= m) {
            return Err(Error::Invalid(
                "checkpoint outlier names an unknown landmark".into(),
            ));
        }
        s.step = c.step;
        s.outliers = c.outliers.clone();
        s.recoveries = c.recoveries.clone();
        s.turns = TurnWindows::with_history(
            &c.turn_windows,
            &c.turn_history,
            c.turn_sum.0,
            c.turn_sum.1,
            c.turn_conflicts,
        )?;
        Ok(s)
    }
}

/// Everything a [`TeamPoseSlam`] holds, as plain data (the per-robot filters as
/// [`PoseCheckpoint`]s; their own maps hold no set between updates, the shared map is here).
#[derive(Debug, Clone, PartialEq)]
pub struct TeamPoseCheckpoint {
    /// The set class.
    pub shape: Shape,
    /// The options.
    pub options: PoseSlamOptions,
    /// Each robot's filter, its own map empty (it holds no set between updates; restored at
    /// the length of the shared map).
    pub robots: Vec<PoseCheckpoint>,
    /// Which robots are known (linked).
    pub known: Vec<bool>,
    /// Whether each landmark of the shared map is bounded.
    pub bounded: Vec<bool>,
    /// `m * STRIDE` floats: the shared map.
    pub landmarks: Vec<f64>,
    /// The prior of new landmarks.
    pub prior: Option<Vec<f64>>,
    /// Updates made so far.
    pub updates: usize,
    /// The links.
    pub links: Vec<TeamLink>,
    /// The outliers.
    pub outliers: Vec<TeamPoseOutlier>,
    /// The recoveries.
    pub recoveries: Vec<TeamRecovery>,
    /// Measurements that named a robot or landmark not known yet.
    pub unlinked: usize,
}

impl<S: PoseSet> TeamPoseSlam<S> {
    /// The state as plain data (O(n m) for n robots and m landmarks).
    pub fn checkpoint(&self) -> TeamPoseCheckpoint {
        let (bounded, landmarks) = self.map.to_rows();
        TeamPoseCheckpoint {
            shape: S::SHAPE,
            options: self.options,
            robots: self
                .robots
                .iter()
                .map(|r| {
                    let mut c = r.checkpoint();
                    // A robot's own map holds no set between updates: saved empty.
                    c.bounded.clear();
                    c.landmarks.clear();
                    c
                })
                .collect(),
            known: self.known.clone(),
            bounded,
            landmarks,
            prior: self.prior.as_ref().map(checkpoint_row),
            updates: self.updates,
            links: self.links.clone(),
            outliers: self.outliers.clone(),
            recoveries: self.recoveries.clone(),
            unlinked: self.unlinked,
        }
    }

    /// The filter saved by [`TeamPoseSlam::checkpoint`] (validated: class, counts, every set,
    /// the options, record indices). It continues bit for bit like the saved one.
    pub fn restore(c: &TeamPoseCheckpoint) -> Result<Self> {
        check_checkpoint_shape::<S>(c.shape, "TeamPoseSlam")?;
        let n = c.robots.len();
        let bad = |what: &str| Err(Error::Invalid(format!("team checkpoint: bad {what}")));
        if n == 0 || c.known.len() != n || !c.known[0] {
            return bad("robot count or known flags");
        }
        let mut s = TeamPoseSlam::new(n, c.options)?;
        s.map = LandmarkMap::from_rows(&c.bounded, &c.landmarks)?;
        let m = s.map.len();
        for (slot, r) in s.robots.iter_mut().zip(&c.robots) {
            if !r.bounded.is_empty() || r.options != c.options {
                return bad("robot filter");
            }
            let mut r = r.clone();
            r.bounded = vec![false; m];
            r.landmarks = vec![0.0; m * S::STRIDE];
            *slot = PoseSlam::restore(&r)?;
        }
        if let Some(p) = &c.prior {
            s.prior = Some(S::read_row(p)?);
        }
        let robot_ok = |i: usize| i < n;
        if c.links.iter().any(|l| !robot_ok(l.robot))
            || c.outliers
                .iter()
                .any(|o| !robot_ok(o.observer) || o.target >= n + m)
            || c.recoveries.iter().any(|r| !robot_ok(r.robot))
        {
            return bad("record index");
        }
        s.known = c.known.clone();
        s.updates = c.updates;
        s.links = c.links.clone();
        s.outliers = c.outliers.clone();
        s.recoveries = c.recoveries.clone();
        s.unlinked = c.unlinked;
        Ok(s)
    }
}
