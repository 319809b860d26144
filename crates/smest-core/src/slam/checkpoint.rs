//! Save and restore a SLAM state exactly (a map is valuable: checkpoint and resume).
//!
//! The checkpoint is plain data (floats, flags, integers), so it can be written to any format
//! (the Python bindings pickle it as numpy arrays). A restored filter continues bit for bit:
//! parallelograms keep the strip form they carry (see `Parallelotope::from_checkpoint`).

use super::engine::{Slam, SlamOptions};
use super::map::LandmarkMap;
use super::outlier::{SlamOutlier, SlamOutlierStage};
use super::set::SlamSet;
use crate::Shape;
use crate::{Error, Result};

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
        SlamCheckpoint {
            shape: S::SHAPE,
            step: self.step,
            options: self.options,
            robot,
            bounded,
            landmarks,
            outliers: self.outliers.clone(),
        }
    }

    /// The filter saved by [`Slam::checkpoint`]; validates the class, the lengths and every
    /// set. Later calls give results bit-identical to those of the saved filter.
    pub fn restore(c: &SlamCheckpoint) -> Result<Self> {
        if c.shape != S::SHAPE {
            return Err(Error::Invalid(format!(
                "checkpoint of a {} SLAM restored as a {} SLAM",
                c.shape.name(),
                S::SHAPE.name()
            )));
        }
        let m = c.bounded.len();
        crate::check::length(c.landmarks.len(), m * S::STRIDE, "checkpoint landmarks")?;
        let robot = S::read_row(&c.robot)?;
        let mut map = LandmarkMap::unbounded(m);
        for i in 0..m {
            if c.bounded[i] {
                *map.slot_mut(i) = Some(S::read_row(
                    &c.landmarks[i * S::STRIDE..(i + 1) * S::STRIDE],
                )?);
            }
        }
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
