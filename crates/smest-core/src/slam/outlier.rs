//! Robust mode of SM-SLAM (SPEC 5): measurements that contradict the current sets are flagged
//! and skipped. Outlier vocabulary of the crate: see the crate documentation.

/// Which step of Tables 4.1 / 4.2 flagged a measurement (which set it would have emptied).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SlamOutlierStage {
    /// The robot set: `R_p ∩ C_R^i` is empty (step 2 of Tables 4.1 / 4.2).
    Robot,
    /// The landmark's set: `R_li ∩ C_li` is empty (step 3).
    Landmark,
    /// The measurement itself is impossible (`range + eps_range < 0`).
    Range,
}

impl SlamOutlierStage {
    /// `"robot"`, `"landmark"` or `"range"`.
    pub fn name(self) -> &'static str {
        match self {
            SlamOutlierStage::Robot => "robot",
            SlamOutlierStage::Landmark => "landmark",
            SlamOutlierStage::Range => "range",
        }
    }

    /// Code used in checkpoints (0, 1, 2).
    pub fn code(self) -> u8 {
        match self {
            SlamOutlierStage::Robot => 0,
            SlamOutlierStage::Landmark => 1,
            SlamOutlierStage::Range => 2,
        }
    }

    /// The stage of a checkpoint code.
    pub fn from_code(c: u8) -> Option<Self> {
        match c {
            0 => Some(SlamOutlierStage::Robot),
            1 => Some(SlamOutlierStage::Landmark),
            2 => Some(SlamOutlierStage::Range),
            _ => None,
        }
    }
}

/// One measurement flagged as an outlier and skipped (robust mode).
///
/// A measurement is flagged when, with every measurement not yet flagged, it would empty the
/// robot's set or its landmark's set. The step is then recomputed without it, so a flagged
/// measurement never influences any set. Guarantee of robust mode: if every measurement that
/// is *not* flagged respects its bounds, the truth stays inside every set. (A gross outlier
/// that happens to be consistent with the sets is not detectable and is used.)
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SlamOutlier {
    /// The step (number of predictions made before the update).
    pub step: usize,
    /// Index of the measurement in its update call (0-based).
    pub measurement: usize,
    /// The landmark it names.
    pub landmark: usize,
    /// Which set it would have emptied.
    pub stage: SlamOutlierStage,
}

impl SlamOutlier {
    /// The record `[step, measurement, landmark, stage code]` (checkpoints, bindings).
    pub fn to_record(&self) -> [usize; 4] {
        [
            self.step,
            self.measurement,
            self.landmark,
            self.stage.code() as usize,
        ]
    }

    /// The outlier saved by [`SlamOutlier::to_record`]. Errors: a bad stage code
    /// ([`crate::Error::Invalid`]).
    pub fn from_record(r: [usize; 4]) -> crate::Result<Self> {
        let stage = u8::try_from(r[3])
            .ok()
            .and_then(SlamOutlierStage::from_code)
            .ok_or_else(|| {
                crate::Error::Invalid(format!("outlier record: bad stage code {}", r[3]))
            })?;
        Ok(SlamOutlier {
            step: r[0],
            measurement: r[1],
            landmark: r[2],
            stage,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_round_trip() {
        for stage in [
            SlamOutlierStage::Robot,
            SlamOutlierStage::Landmark,
            SlamOutlierStage::Range,
        ] {
            let o = SlamOutlier {
                step: 7,
                measurement: 2,
                landmark: 11,
                stage,
            };
            assert_eq!(SlamOutlier::from_record(o.to_record()).unwrap(), o);
        }
        assert!(SlamOutlier::from_record([0, 0, 0, 3]).is_err());
        assert!(SlamOutlier::from_record([0, 0, 0, 300]).is_err());
    }
}
