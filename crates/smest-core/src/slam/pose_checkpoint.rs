//! Save and restore a [`PoseSlam`] exactly, as plain data (the Python bindings pickle it).

use super::heading::HeadingInterval;
use super::map::LandmarkMap;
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
        let m = self.map.len();
        let mut robot = vec![0.0; S::STRIDE];
        self.robot.write_row(&mut robot);
        let mut landmarks = vec![0.0; m * S::STRIDE];
        let mut bounded = vec![false; m];
        for (i, s) in self.map.sets().iter().enumerate() {
            if let Some(s) = s {
                s.write_row(&mut landmarks[i * S::STRIDE..(i + 1) * S::STRIDE]);
                bounded[i] = true;
            }
        }
        let prior = self.prior.as_ref().map(|p| {
            let mut row = vec![0.0; S::STRIDE];
            p.write_row(&mut row);
            row
        });
        PoseCheckpoint {
            shape: S::SHAPE,
            step: self.step,
            options: self.options,
            robot,
            heading: (self.heading.lower(), self.heading.upper()),
            bounded,
            landmarks,
            prior,
            outliers: self.outliers.clone(),
            recoveries: self.recoveries.clone(),
        }
    }

    /// The filter saved by [`PoseSlam::checkpoint`] (validated: class, lengths, every set, the
    /// options). It continues bit for bit like the saved one.
    pub fn restore(c: &PoseCheckpoint) -> Result<Self> {
        if c.shape != S::SHAPE {
            return Err(Error::Invalid(format!(
                "checkpoint of a {} PoseSlam restored as a {} PoseSlam",
                c.shape.name(),
                S::SHAPE.name()
            )));
        }
        let m = c.bounded.len();
        crate::check::length(c.landmarks.len(), m * S::STRIDE, "checkpoint landmarks")?;
        let robot = S::read_row(&c.robot)?;
        let heading = HeadingInterval::new(c.heading.0, c.heading.1)?;
        let mut s = PoseSlam::with_start(robot, heading, c.options)?;
        if let Some(p) = &c.prior {
            s.prior = Some(S::read_row(p)?);
        }
        let mut map = LandmarkMap::unbounded(m);
        for i in 0..m {
            if c.bounded[i] {
                *map.slot_mut(i) = Some(S::read_row(
                    &c.landmarks[i * S::STRIDE..(i + 1) * S::STRIDE],
                )?);
            }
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
