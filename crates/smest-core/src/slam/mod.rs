//! Set-membership SLAM from range and bearing (SPEC 5).
//!
//! The robot has a compass; its position `p` moves by `p(k+1) = p(k) + u(k) + w(k)` (4.3) and
//! it measures the range and absolute bearing of the landmarks it sees (4.4)-(4.5), with
//! bounded errors. The joint set is decomposed ((4.14)-(4.25)) into one planar set for the
//! robot and one per landmark, linked through the annular sectors `M_L^i` (4.24) of
//! [`crate::AnnularSector`]:
//!
//! - [`BoxSlam`]: boxes, Table 4.1 (every operation exact for boxes);
//! - [`ParallelotopeSlam`]: parallelograms, Table 4.2 (Theorem 3.1 sums, Theorem 2.6
//!   intersections, Proposition 4.3 sectors), tighter than the table by default, the table
//!   itself with [`SlamMethod::Table42`].
//!
//! Both are [`Slam<S>`] over the [`SlamSet`] trait. The frame is the robot's start (SPEC 5.3):
//! the robot set starts as the point 0; a landmark with no prior is unbounded until its first
//! sighting. Per step O(landmarks seen) time and no allocation; O(m) memory. Robust mode
//! flags and skips measurements that contradict the sets ([`SlamOutlier`]); [`odometry`] turns
//! body-frame odometry and a heading interval into a world-frame displacement set;
//! [`SlamCheckpoint`] saves and restores a state exactly.
//!
//! Without a compass: [`PoseSlam`] (one robot, the heading as a state) and [`TeamPoseSlam`]
//! (a team in robot 0's start frame, no known starts).

mod batch;
mod box_slam;
mod checkpoint;
pub mod contract;
mod engine;
mod growth;
pub mod heading;
mod map;
pub mod odometry;
mod outlier;
mod parallelotope_slam;
mod pose_cells;
mod pose_checkpoint;
mod pose_pairs;
mod pose_records;
mod pose_slam;
mod pose_update;
mod relaxed;
mod set;
mod table42;
mod team_pose;
mod team_update;
pub mod turn_windows;

pub use batch::RangeBearingBatch;
pub use box_slam::BoxSlam;
pub use checkpoint::SlamCheckpoint;
pub use engine::{Displacements, RangeBearingScan, Slam, SlamLog, SlamMethod, SlamOptions};
pub use growth::SetSummary;
pub use heading::HeadingInterval;
pub use map::LandmarkMap;
pub use outlier::{SlamOutlier, SlamOutlierStage};
pub use parallelotope_slam::ParallelotopeSlam;
pub use pose_checkpoint::{PoseCheckpoint, TeamPoseCheckpoint};
pub use pose_records::{
    OutlierPolicy, PoseOutlier, PoseOutlierStage, PoseSlamOptions, PoseUpdate, Recovery,
    RecoveryReason,
};
pub use pose_slam::{PoseLog, PoseSet, PoseSlam, MAX_LANDMARKS, RECOVERY_ATTEMPTS, SHRINK};
pub use set::SlamSet;
pub use team_pose::{
    LinkKind, TeamBatch, TeamLink, TeamPoseLog, TeamPoseOutlier, TeamPoseSlam, TeamRecovery,
    TeamScan,
};
pub use turn_windows::{TurnRecord, TurnWindow, TurnWindows};
