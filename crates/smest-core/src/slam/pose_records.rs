//! Options and reports of [`super::PoseSlam`]: the outlier policy, the q-relaxation, the
//! recovery, and the records of every rejection and recovery.

use super::heading::HeadingInterval;
use crate::check::{finite_scalar, nonnegative};
use crate::{Box2, Error, Result};

/// What an inconsistency does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OutlierPolicy {
    /// An inconsistent step is an error ([`Error::Empty`]); the state is left unchanged.
    Strict,
    /// A measurement that contradicts the sets is flagged and skipped; a step whose position
    /// set is proven inconsistent triggers the recovery (when enabled).
    Reject,
}

impl OutlierPolicy {
    /// `"strict"` or `"reject"`.
    pub fn name(self) -> &'static str {
        match self {
            OutlierPolicy::Strict => "strict",
            OutlierPolicy::Reject => "reject",
        }
    }
}

/// Options of [`super::PoseSlam`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSlamOptions {
    /// The outlier policy (default [`OutlierPolicy::Reject`]).
    pub outliers: OutlierPolicy,
    /// Outliers tolerated per step by the q-relaxed intersection: a value in `[0, 1)` is a
    /// fraction of the step's measurements (`floor(q k)`), a value `>= 1` a count (a whole
    /// number). 0 (the default): plain intersections.
    pub q: f64,
    /// Maximum number of passes of (heading, robot, landmark) updates per step (>= 1; default
    /// 3). A pass runs only while the previous one shrank something by more than
    /// [`super::pose_slam::SHRINK`] (relative).
    pub passes: usize,
    /// Recovery of an inconsistent position set (reject policy only; default on).
    pub recovery: bool,
    /// First inflation of the position set in a recovery, metres (default 0.5).
    pub recovery_inflation: f64,
    /// First inflation of the heading interval in a recovery, radians (default 0.2).
    pub recovery_heading_inflation: f64,
    /// The joint position-heading contraction on a grid of cells after each pass (q = 0
    /// only; see `pose_cells`, which tolerates one out-of-bound measurement per step).
    pub cells: bool,
    /// The position-free heading from pairs of landmarks seen in the same step
    /// (`heading::pair_heading`; q = 0 only; default off: on MRCLAM it shrinks the sets,
    /// which then expose the measurements beyond their calibrated bounds, README "MRCLAM
    /// without a compass").
    pub pairs: bool,
}

impl Default for PoseSlamOptions {
    fn default() -> Self {
        PoseSlamOptions {
            outliers: OutlierPolicy::Reject,
            q: 0.0,
            passes: 3,
            recovery: true,
            recovery_inflation: 0.5,
            recovery_heading_inflation: 0.2,
            cells: false,
            pairs: false,
        }
    }
}

impl PoseSlamOptions {
    pub(crate) fn validate(&self) -> Result<()> {
        finite_scalar(self.q, "q")?;
        nonnegative(self.q, "q")?;
        if self.q >= 1.0 && self.q.fract() != 0.0 {
            return Err(Error::Invalid(format!(
                "q: expected a fraction in [0, 1) or a whole count, got {}",
                self.q
            )));
        }
        if self.passes == 0 {
            return Err(Error::Invalid("passes must be at least 1".into()));
        }
        finite_scalar(self.recovery_inflation, "recovery_inflation")?;
        nonnegative(self.recovery_inflation, "recovery_inflation")?;
        finite_scalar(
            self.recovery_heading_inflation,
            "recovery_heading_inflation",
        )?;
        nonnegative(
            self.recovery_heading_inflation,
            "recovery_heading_inflation",
        )?;
        Ok(())
    }

    /// The number of outliers tolerated among `k` measurements.
    pub fn tolerated(&self, k: usize) -> usize {
        if self.q < 1.0 {
            (self.q * k as f64).floor() as usize
        } else {
            (self.q as usize).min(k)
        }
    }
}

/// Why a measurement was flagged and skipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PoseOutlierStage {
    /// `range + eps_range < 0`: impossible by itself.
    Range,
    /// Its heading interval misses the heading set.
    Heading,
    /// It empties the robot's position set (or misses the q-relaxed one).
    Robot,
    /// It empties its landmark's set.
    Landmark,
    /// Part of a step that even the largest recovery inflation could not reconcile.
    Unresolved,
}

impl PoseOutlierStage {
    /// `"range"`, `"heading"`, `"robot"`, `"landmark"` or `"unresolved"`.
    pub fn name(self) -> &'static str {
        match self {
            PoseOutlierStage::Range => "range",
            PoseOutlierStage::Heading => "heading",
            PoseOutlierStage::Robot => "robot",
            PoseOutlierStage::Landmark => "landmark",
            PoseOutlierStage::Unresolved => "unresolved",
        }
    }

    /// Checkpoint code (0-4).
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The stage of a checkpoint code.
    pub fn from_code(c: u8) -> Option<Self> {
        [
            PoseOutlierStage::Range,
            PoseOutlierStage::Heading,
            PoseOutlierStage::Robot,
            PoseOutlierStage::Landmark,
            PoseOutlierStage::Unresolved,
        ]
        .get(c as usize)
        .copied()
    }
}

/// One measurement flagged and skipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PoseOutlier {
    /// The step (predictions made before the update).
    pub step: usize,
    /// Index of the measurement in its update call.
    pub measurement: usize,
    /// The landmark it names.
    pub landmark: usize,
    /// Why.
    pub stage: PoseOutlierStage,
}

/// What proved a step's position set inconsistent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RecoveryReason {
    /// The q-relaxed heading intersection is empty.
    Heading,
    /// The q-relaxed position intersection is empty.
    Position,
    /// At least 2 and more than half of the measurements that could constrain the robot were
    /// rejected (reject policy with q = 0).
    Majority,
}

impl RecoveryReason {
    /// `"heading"`, `"position"` or `"majority"`.
    pub fn name(self) -> &'static str {
        match self {
            RecoveryReason::Heading => "heading",
            RecoveryReason::Position => "position",
            RecoveryReason::Majority => "majority",
        }
    }

    /// Checkpoint code (0-2).
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The reason of a checkpoint code.
    pub fn from_code(c: u8) -> Option<Self> {
        [
            RecoveryReason::Heading,
            RecoveryReason::Position,
            RecoveryReason::Majority,
        ]
        .get(c as usize)
        .copied()
    }
}

/// One recovery.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recovery {
    /// The step.
    pub step: usize,
    /// What triggered it.
    pub reason: RecoveryReason,
    /// The position inflation used (metres): the one that reconciled the step, or the largest
    /// tried when `resolved` is false.
    pub inflation: f64,
    /// The heading inflation used (radians).
    pub heading_inflation: f64,
    /// Whether the inflated sets were reconciled with the step's measurements.
    pub resolved: bool,
}

/// Result of one [`super::PoseSlam::update`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PoseUpdate {
    /// Measurements flagged by this call.
    pub outliers: usize,
    /// Whether this call ran a recovery.
    pub recovered: bool,
}

impl PoseUpdate {
    /// Whether every measurement was used and no recovery was needed.
    pub fn clean(&self) -> bool {
        self.outliers == 0 && !self.recovered
    }
}

/// The outcome of the cell phase (`pose_cells.rs`).
pub(super) enum CellOutcome {
    /// The contracted position box and heading (to be intersected into the sets).
    Contracted(Box2, HeadingInterval),
    /// Nothing to contract (no measurement of a bounded landmark, or a point set).
    Skipped,
    /// No cell is consistent with the measurements.
    Inconsistent,
}

/// The per-cell working memory (grown once, then reused).
#[derive(Debug, Clone, Default)]
pub(super) struct CellScratch {
    /// Per measurement: its landmark's bounding box (`None`: not used).
    pub lbox: Vec<Option<Box2>>,
}
