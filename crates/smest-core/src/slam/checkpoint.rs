//! Save and restore a SLAM state exactly (a map is valuable: checkpoint and resume).
//!
//! The checkpoint is plain data (floats, flags, integers), so it can be written to any format
//! (the Python bindings pickle it as numpy arrays). A restored filter continues bit for bit:
//! parallelograms keep the strip form they carry (see `Parallelotope::from_checkpoint`).

use super::engine::{Slam, SlamOptions};
use super::map::{check_checkpoint_shape, checkpoint_row, LandmarkMap};
use super::outlier::{SlamOutlier, SlamOutlierStage};
use super::set::SlamSet;
use crate::{Error, Result, Shape};

/// Everything a [`Slam`] holds, as plain arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct SlamCheckpoint {
    /// The set class.
    pub shape: Shape,
    /// Predictions made so far.
    pub step: usize,
    /// The options.
    pub options: SlamOptions,
    /// The robot set ([`SlamSet::STRIDE`] floats).
    pub robot: Vec<f64>,
    /// Whether each landmark is bounded.
    pub bounded: Vec<bool>,
    /// `m * STRIDE` floats, row `i` the set of landmark `i` (zeros when unbounded).
    pub landmarks: Vec<f64>,
    /// The outliers flagged so far.
    pub outliers: Vec<SlamOutlier>,
}

impl<S: SlamSet> Slam<S> {
    /// The state as plain arrays (O(m)).
    pub fn checkpoint(&self) -> SlamCheckpoint {
        let (bounded, landmarks) = self.map.to_rows();
        SlamCheckpoint {
            shape: S::SHAPE,
            step: self.step,
            options: self.options,
            robot: checkpoint_row(&self.robot),
            bounded,
            landmarks,
            outliers: self.outliers.clone(),
        }
    }

    /// The filter saved by [`Slam::checkpoint`]; validates the class, the lengths and every
    /// set. Later calls give results bit-identical to those of the saved filter.
    pub fn restore(c: &SlamCheckpoint) -> Result<Self> {
        check_checkpoint_shape::<S>(c.shape, "SLAM")?;
        let m = c.bounded.len();
        let map = LandmarkMap::from_rows(&c.bounded, &c.landmarks)?;
        let robot = S::read_row(&c.robot)?;
        for o in &c.outliers {
            if o.landmark >= m {
                return Err(Error::Invalid(
                    "checkpoint outlier names an unknown landmark".into(),
                ));
            }
            // (stages are typed; the code round trip is checked here for completeness)
            debug_assert!(SlamOutlierStage::from_code(o.stage.code()).is_some());
        }
        Slam::from_parts(robot, map, c.step, c.options, c.outliers.clone())
    }
}
