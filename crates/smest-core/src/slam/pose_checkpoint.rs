//! Save and restore a [`PoseSlam`] exactly, as plain data (the Python bindings pickle it).

use super::heading::HeadingInterval;
use super::map::{check_checkpoint_shape, checkpoint_row, LandmarkMap};
use super::pose_records::{PoseOutlier, PoseSlamOptions, Recovery};
use super::pose_slam::{PoseSet, PoseSlam};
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
}

impl<S: PoseSet> PoseSlam<S> {
    /// The state as plain arrays (O(m)).
    pub fn checkpoint(&self) -> PoseCheckpoint {
        let (bounded, landmarks) = self.map.to_rows();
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
        Ok(s)
    }
}
