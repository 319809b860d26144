//! Robust mode (issue 4): measurements that contradict the current sets are flagged and skipped.

/// Which set a flagged measurement would have emptied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OutlierKind {
    /// The robot set: `R_p ∩ C_R^i` is empty (step 2 of Tables 4.1 / 4.2).
    Robot,
    /// The landmark's set: `R_li ∩ C_li` is empty (step 3).
    Landmark,
    /// The measurement itself is impossible (`range + eps_range < 0`).
    Range,
}

impl OutlierKind {
    /// `"robot"`, `"landmark"` or `"range"`.
    pub fn name(self) -> &'static str {
        match self {
            OutlierKind::Robot => "robot",
            OutlierKind::Landmark => "landmark",
            OutlierKind::Range => "range",
        }
    }

    /// Code used in checkpoints (0, 1, 2).
    pub fn code(self) -> u8 {
        match self {
            OutlierKind::Robot => 0,
            OutlierKind::Landmark => 1,
            OutlierKind::Range => 2,
        }
    }

    /// The kind of a checkpoint code.
    pub fn from_code(c: u8) -> Option<Self> {
        match c {
            0 => Some(OutlierKind::Robot),
            1 => Some(OutlierKind::Landmark),
            2 => Some(OutlierKind::Range),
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
pub struct Outlier {
    /// The step (number of predictions made before the update).
    pub step: usize,
    /// Index of the measurement in its update call (0-based).
    pub measurement: usize,
    /// The landmark it names.
    pub landmark: usize,
    /// Which set it would have emptied.
    pub kind: OutlierKind,
}
