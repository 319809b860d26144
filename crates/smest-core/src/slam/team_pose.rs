//! SE(2) set-membership SLAM for a team of robots without a compass and without known
//! starts (the blind team; SPEC 6.1 with the heading of every robot as a state, SPEC 5 per
//! robot through [`PoseSlam`]).
//!
//! - **Frame**: robot 0's own start pose (position 0, heading 0, exact), as [`PoseSlam`].
//!   Every other robot is *unknown* (no set) until a measurement links it to that frame.
//! - **State**: per robot a [`PoseSlam`] (position set and heading interval in the team
//!   frame, its outlier and recovery records), and one landmark map shared by the team.
//! - **Time update** ([`TeamPoseSlam::predict`]): [`PoseSlam::predict`] of that robot (the
//!   exact rotated-displacement enclosure). An unknown robot's stand-in state is predicted too
//!   (so that its step count is its own number of steps) and replaced when it is linked.
//! - **Measurement update** ([`TeamPoseSlam::update`], `team_update`): first the robot
//!   sightings, in batch order, then each observer's landmark measurements (robots in index
//!   order) by [`PoseSlam::update`] on the shared map (the heading correction, the exact
//!   contraction of `slam::contract`, rejection, q-relaxed intersection and recovery of
//!   `pose_update`, unchanged). The rules of a sighting and of a link are in `team_update`.
//!
//! Guarantee (reject policy, q = 0): if every odometry error and every measurement that is not
//! flagged respects its bound, then after every call each known robot's true position (in
//! robot 0's start frame) is in its set, the direction of its true heading relative to robot
//! 0's start heading is in its heading interval ([`HeadingInterval::contains_direction`]), and
//! every bounded landmark is in its set. The sequential intersections of one batch are each
//! sound, so their order changes the size of the sets, never the guarantee. Cost per step:
//! O(n + k) for k measurements (O(k log k) with q > 0), independent of the map size; no
//! allocation once the buffers have grown, except the records.

use std::f64::consts::PI;

use super::batch::RangeBearingBatch;
use super::engine::RangeBearingScan;
use super::heading::HeadingInterval;
use super::map::LandmarkMap;
use super::pose_records::{OutlierPolicy, PoseOutlierStage, PoseSlamOptions, Recovery};
use super::pose_slam::{PoseSet, PoseSlam, MAX_LANDMARKS};
use crate::check::{finite_scalar, nonnegative};
use crate::{Error, Result};

/// One batch of team measurements (robot-frame range and bearing): the observers, and the
/// measurements as a [`RangeBearingScan`] whose `ids` are the targets in the joint numbering of
/// SPEC 6 (robots first): `t < n_robots` is robot `t`, `t >= n_robots` landmark `t - n_robots`.
#[derive(Debug, Clone, Copy)]
pub struct TeamScan<'a> {
    /// The measuring robot of each measurement (`< n_robots`).
    pub observers: &'a [usize],
    /// Targets (joint numbering), ranges (m), bearings relative to the observer's heading
    /// (rad) and their bounds.
    pub measurements: RangeBearingScan<'a>,
}

impl<'a> TeamScan<'a> {
    /// Number of measurements.
    pub fn len(&self) -> usize {
        self.observers.len()
    }

    /// Whether there is no measurement.
    pub fn is_empty(&self) -> bool {
        self.observers.is_empty()
    }

    /// The target of measurement `j` (joint numbering).
    pub fn target(&self, j: usize) -> usize {
        self.measurements.ids[j]
    }

    /// The measurements `r` (a sub-slice of every field).
    pub fn slice(&self, r: std::ops::Range<usize>) -> TeamScan<'a> {
        TeamScan {
            observers: &self.observers[r.clone()],
            measurements: self.measurements.slice(r),
        }
    }

    /// Lengths, indices (observer `< n`, target `< n + MAX_LANDMARKS`, no self-sighting),
    /// finiteness and signs; the first failure is the error. O(k).
    pub fn validate(&self, n: usize) -> Result<()> {
        crate::check::length(self.measurements.len(), self.len(), "targets")?;
        let obs = self.observers;
        self.measurements.validate_with(|j, t| {
            let o = obs[j];
            if o >= n {
                Some(format!(
                    "measurement {j}: observer robot {o} out of range (0..{n})"
                ))
            } else if t == o {
                Some(format!("measurement {j}: robot {o} cannot measure itself"))
            } else if t >= n && t - n >= MAX_LANDMARKS {
                Some(format!(
                    "measurement {j}: landmark id {} exceeds the limit {}",
                    t - n,
                    MAX_LANDMARKS - 1
                ))
            } else {
                None
            }
        })
    }
}

/// One batch of team measurements, owned ([`TeamBatch::view`] lends it as a [`TeamScan`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TeamBatch {
    /// The measuring robots.
    pub observers: Vec<usize>,
    /// The measurements (`ids`: the targets, joint numbering).
    pub measurements: RangeBearingBatch,
}

impl TeamBatch {
    /// Append one measurement of `target` by robot `observer`.
    pub fn push(
        &mut self,
        observer: usize,
        target: usize,
        range: f64,
        bearing: f64,
        eps_range: f64,
        eps_bearing: f64,
    ) {
        self.observers.push(observer);
        self.measurements
            .push(target, range, bearing, eps_range, eps_bearing);
    }

    /// The batch as a [`TeamScan`] (no copy).
    pub fn view(&self) -> TeamScan<'_> {
        TeamScan {
            observers: &self.observers,
            measurements: self.measurements.view(),
        }
    }
}

/// A whole team log for [`TeamPoseSlam::run`]. Team step `k` predicts the robot steps
/// `step_starts[k]..step_starts[k + 1]` (robot `robots[s]` by `odometry[s] ± bounds[s]`,
/// `[forward, lateral, turn]`) and then updates with the measurements `starts[k]..starts[k +
/// 1]`. A robot that does not step at `k` keeps its set: it then describes the robot at its
/// own last step time (the caller assigns each measurement to the steps it refers to).
#[derive(Debug, Clone, Copy)]
pub struct TeamPoseLog<'a> {
    /// The robot of each robot step.
    pub robots: &'a [usize],
    /// The odometry of each robot step.
    pub odometry: &'a [[f64; 3]],
    /// Its bounds.
    pub bounds: &'a [[f64; 3]],
    /// `K + 1` non-decreasing offsets into the robot steps.
    pub step_starts: &'a [usize],
    /// Every measurement, grouped by team step.
    pub measurements: TeamScan<'a>,
    /// `K + 1` non-decreasing offsets into the measurements.
    pub starts: &'a [usize],
}

/// How an unknown robot became known.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LinkKind {
    /// A known robot (`via`) sighted it: its position from the observer's set and heading.
    Sighted,
    /// It sighted a known robot (`via`): its position within the range of that robot's set.
    Sighting,
    /// It ranged a bounded landmark (`via`, the landmark id): its position within the range
    /// of the landmark's set.
    Landmark,
}

impl LinkKind {
    /// `"sighted"`, `"sighting"` or `"landmark"`.
    pub fn name(self) -> &'static str {
        match self {
            LinkKind::Sighted => "sighted",
            LinkKind::Sighting => "sighting",
            LinkKind::Landmark => "landmark",
        }
    }

    /// The kind of a [`LinkKind::name`] (`None` for another string).
    pub fn from_name(name: &str) -> Option<Self> {
        [LinkKind::Sighted, LinkKind::Sighting, LinkKind::Landmark]
            .into_iter()
            .find(|k| k.name() == name)
    }
}

/// The moment a robot became known (its heading then starts as `[-pi, pi]`: unknown).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TeamLink {
    /// Team step (updates before it).
    pub step: usize,
    /// The robot linked.
    pub robot: usize,
    /// How.
    pub kind: LinkKind,
    /// The other robot, or the landmark id.
    pub via: usize,
    /// Index of the measurement in its batch.
    pub measurement: usize,
}

/// A measurement flagged and skipped (a sighting, or a landmark measurement flagged by the
/// observer's [`PoseSlam`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TeamPoseOutlier {
    /// Team step (updates before it).
    pub step: usize,
    /// Index of the measurement in its batch.
    pub measurement: usize,
    /// The measuring robot.
    pub observer: usize,
    /// The target (joint numbering).
    pub target: usize,
    /// Why (for a sighting: `Range`, `Heading` of the observer, or `Robot`: the pair of
    /// positions is emptied).
    pub stage: PoseOutlierStage,
}

/// A recovery of one robot's [`PoseSlam`] (its `step` is that robot's own step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamRecovery {
    /// Team step.
    pub team_step: usize,
    /// The robot.
    pub robot: usize,
    /// The recovery.
    pub recovery: Recovery,
}

/// The blind team filter (module documentation).
#[derive(Debug, Clone)]
pub struct TeamPoseSlam<S: PoseSet> {
    pub(super) robots: Vec<PoseSlam<S>>,
    pub(super) known: Vec<bool>,
    pub(super) map: LandmarkMap<S>,
    pub(super) prior: Option<S>,
    pub(super) options: PoseSlamOptions,
    pub(super) updates: usize,
    pub(super) links: Vec<TeamLink>,
    pub(super) outliers: Vec<TeamPoseOutlier>,
    pub(super) recoveries: Vec<TeamRecovery>,
    pub(super) unlinked: usize,
    /// Per-observer gathering of landmark measurements (indices into the batch, fields).
    pub(super) gather: Gather,
}

/// Reused buffers of one observer's landmark measurements: their indices in the batch, and
/// the measurements with the landmark ids.
#[derive(Debug, Clone, Default)]
pub(super) struct Gather {
    pub index: Vec<usize>,
    pub batch: RangeBearingBatch,
}

/// The unknown heading `[-pi, pi]` of a robot just linked (width 2 pi: every direction).
pub(super) fn unknown_heading() -> HeadingInterval {
    HeadingInterval::from_bounds_unchecked(-PI, PI)
}

impl<S: PoseSet> TeamPoseSlam<S> {
    /// `n_robots >= 1` robots; robot 0 at its start pose (position 0, heading 0, exact), the
    /// others unknown; an empty map.
    pub fn new(n_robots: usize, options: PoseSlamOptions) -> Result<Self> {
        if n_robots == 0 {
            return Err(Error::Invalid("a team needs at least one robot".into()));
        }
        options.validate()?;
        let robots = (0..n_robots)
            .map(|_| PoseSlam::new(options))
            .collect::<Result<Vec<_>>>()?;
        let mut known = vec![false; n_robots];
        known[0] = true;
        Ok(TeamPoseSlam {
            robots,
            known,
            map: LandmarkMap::unbounded(0),
            prior: None,
            options,
            updates: 0,
            links: Vec::new(),
            outliers: Vec::new(),
            recoveries: Vec::new(),
            unlinked: 0,
            gather: Gather::default(),
        })
    }

    /// Make robot `i` known with the given position set and heading interval (they must
    /// contain the truth in robot 0's start frame), e.g. a known start. Errors: index.
    pub fn set_robot(&mut self, i: usize, position: S, heading: HeadingInterval) -> Result<()> {
        self.check_robot(i)?;
        self.robots[i].set_pose(position, heading);
        self.known[i] = true;
        Ok(())
    }

    /// The prior set of every landmark not bounded yet (as [`PoseSlam::set_landmark_prior`]).
    pub fn set_landmark_prior(&mut self, prior: Option<S>) {
        if let Some(p) = &prior {
            self.map.fill_unbounded(p);
        }
        self.prior = prior;
    }

    /// Grows the shared map (and every robot's slot table) to `m` landmarks.
    pub(super) fn grow(&mut self, m: usize) -> Result<()> {
        if m > self.map.len() {
            for r in &mut self.robots {
                r.grow(m)?;
            }
            self.map.grow_with(m, self.prior.as_ref());
        }
        Ok(())
    }

    fn check_robot(&self, i: usize) -> Result<()> {
        let n = self.robots.len();
        if i >= n {
            return Err(Error::Invalid(format!(
                "robot index {i} out of range (0..{n})"
            )));
        }
        Ok(())
    }

    /// Number of robots.
    pub fn n_robots(&self) -> usize {
        self.robots.len()
    }

    /// Whether robot `i` is known (linked to the team frame); false out of range.
    pub fn is_known(&self, i: usize) -> bool {
        self.known.get(i).copied().unwrap_or(false)
    }

    /// Robot `i`'s position set (`None`: unknown or out of range).
    pub fn position(&self, i: usize) -> Option<&S> {
        self.is_known(i).then(|| self.robots[i].position())
    }

    /// Robot `i`'s heading interval relative to robot 0's start heading (`None`: unknown).
    pub fn heading(&self, i: usize) -> Option<HeadingInterval> {
        self.is_known(i).then(|| self.robots[i].heading())
    }

    /// The number of predictions of robot `i` (its own steps); 0 out of range.
    pub fn robot_steps(&self, i: usize) -> usize {
        self.robots.get(i).map_or(0, |r| r.step())
    }

    /// The set of landmark `h` (`None`: unbounded or unknown id).
    pub fn landmark(&self, h: usize) -> Option<&S> {
        self.map.get(h)
    }

    /// The shared landmark map.
    pub fn map(&self) -> &LandmarkMap<S> {
        &self.map
    }

    /// The options (shared by every robot).
    pub fn options(&self) -> PoseSlamOptions {
        self.options
    }

    /// Successful updates so far (the team step).
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// Every link, in order.
    pub fn links(&self) -> &[TeamLink] {
        &self.links
    }

    /// Every measurement flagged so far, in order.
    pub fn outliers(&self) -> &[TeamPoseOutlier] {
        &self.outliers
    }

    /// Every recovery so far, in order.
    pub fn recoveries(&self) -> &[TeamRecovery] {
        &self.recoveries
    }

    /// Measurements that could not be used because their observer was unknown and their
    /// target unbounded (neither flagged nor used).
    pub fn unlinked(&self) -> usize {
        self.unlinked
    }

    /// Time update of robot `i` from body-frame odometry ([`PoseSlam::predict`]).
    #[allow(clippy::too_many_arguments)]
    pub fn predict(
        &mut self,
        i: usize,
        forward: f64,
        lateral: f64,
        turn: f64,
        eps_forward: f64,
        eps_lateral: f64,
        eps_turn: f64,
    ) -> Result<()> {
        self.check_robot(i)?;
        self.robots[i].predict(forward, lateral, turn, eps_forward, eps_lateral, eps_turn)
    }

    /// One batch of measurements (module documentation; rules in `team_update`). Returns the
    /// number of measurements flagged. Validation first: a bad argument changes nothing. In
    /// the strict policy an inconsistency gives [`Error::Empty`] (measurement and step named)
    /// and changes nothing (the state is saved first: O(n + m) and the records). In the
    /// reject policy the only errors left after validation are numeric overflows, after which
    /// the batch may be partly applied.
    pub fn update(&mut self, z: &TeamScan<'_>) -> Result<usize> {
        let n = self.n_robots();
        z.validate(n)?;
        let need = z
            .measurements
            .ids
            .iter()
            .filter(|&&t| t >= n)
            .map(|&t| t - n + 1)
            .max()
            .unwrap_or(0);
        self.grow(need)?;
        if self.options.outliers == OutlierPolicy::Strict {
            let saved = self.clone();
            let r = self.update_validated(z);
            if r.is_err() {
                *self = saved;
            }
            return r.map_err(|e| e.at_step(self.updates));
        }
        self.update_validated(z)
            .map_err(|e| e.at_step(self.updates))
    }

    /// A whole log: per team step its robot predictions, then [`TeamPoseSlam::update`], then
    /// `record(k, self)`. Validates the layout and every value first; on an error the error
    /// names the team step.
    pub fn run(
        &mut self,
        log: &TeamPoseLog<'_>,
        mut record: impl FnMut(usize, &Self),
    ) -> Result<()> {
        let n = self.n_robots();
        let rs = log.robots.len();
        crate::check::length(log.odometry.len(), rs, "odometry")?;
        crate::check::length(log.bounds.len(), rs, "odometry_bounds")?;
        let steps = log.step_starts.len().saturating_sub(1);
        check_offsets(log.step_starts, rs, "step_starts")?;
        crate::check::length(log.starts.len(), steps + 1, "starts")?;
        check_offsets(log.starts, log.measurements.len(), "starts")?;
        for s in 0..rs {
            self.check_robot(log.robots[s])?;
            for i in 0..3 {
                finite_scalar(log.odometry[s][i], "odometry")?;
                finite_scalar(log.bounds[s][i], "odometry_bounds")?;
                nonnegative(log.bounds[s][i], "odometry_bounds")?;
            }
        }
        log.measurements.validate(n)?;
        for k in 0..steps {
            for s in log.step_starts[k]..log.step_starts[k + 1] {
                let (o, b) = (log.odometry[s], log.bounds[s]);
                self.predict(log.robots[s], o[0], o[1], o[2], b[0], b[1], b[2])
                    .map_err(|e| e.at_step(k))?;
            }
            let z = log.measurements.slice(log.starts[k]..log.starts[k + 1]);
            self.update(&z).map_err(|e| e.at_step(k))?;
            record(k, self);
        }
        Ok(())
    }
}

/// `offsets` starts at 0, ends at `total` and never decreases (at least one entry).
fn check_offsets(offsets: &[usize], total: usize, what: &str) -> Result<()> {
    let ok = offsets.first() == Some(&0)
        && offsets.last() == Some(&total)
        && offsets.windows(2).all(|w| w[0] <= w[1]);
    if !ok {
        return Err(Error::Invalid(format!(
            "{what}: expected non-decreasing offsets from 0 to {total}"
        )));
    }
    Ok(())
}
