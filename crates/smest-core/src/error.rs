//! The one error type of the core.

/// Everything that can go wrong in `smest-core`. Bad input is reported, never a panic.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// An argument has the wrong dimension or shape.
    #[error("{what}: expected {expected}, got {got}")]
    Dimension {
        /// The argument.
        what: &'static str,
        /// What was expected.
        expected: String,
        /// What was given.
        got: String,
    },
    /// An argument holds NaN or an infinite value.
    #[error("{what} contains a non-finite value (NaN or infinity)")]
    NonFinite {
        /// The argument.
        what: &'static str,
    },
    /// A bound, width or count that must be non-negative is negative (or lower > upper).
    #[error("{what} must be non-negative")]
    Negative {
        /// The argument.
        what: &'static str,
    },
    /// A matrix that must be nonsingular is singular (e.g. the shape of a fixed-shape tightening).
    #[error("{what} is singular")]
    Singular {
        /// The matrix.
        what: &'static str,
    },
    /// A result would overflow f64 (inputs of extreme magnitude).
    #[error("{what}: the result overflows double precision")]
    Overflow {
        /// The operation.
        what: &'static str,
    },
    /// Any other invalid argument.
    #[error("{0}")]
    Invalid(String),
    /// The intersection is empty: the data contradict the bounds or the model.
    /// `measurement` is the 0-based index of the strip (scalar measurement) that emptied the
    /// set; `step` the filter's step counter (predictions made so far), when known.
    #[error("{}", empty_message(*.measurement, *.step))]
    Empty {
        /// Index of the measurement (strip) that made the set empty, when known.
        measurement: Option<usize>,
        /// Index of the filter step at which it happened, when known.
        step: Option<usize>,
    },
    /// An LP solver returned a status other than solved.
    #[error("LP solver failed: {0}")]
    Solver(String),
    /// Map fusion (SPEC 6.2): two maps, or a chain of maps, cannot both contain the truth up
    /// to a translation: the offset bounds (5.5) of features `feature_a < feature_b` on `axis`
    /// contradict, `L_ab - U_ab = gap > 0`. An empty set, like [`Error::Empty`].
    #[error("{}", map_inconsistent_message(*.axis, *.feature_a, *.feature_b, *.gap, *.direct))]
    MapInconsistent {
        /// The axis (0 = x, 1 = y).
        axis: usize,
        /// The first feature of the contradictory pair (the smaller index).
        feature_a: usize,
        /// The second feature of the contradictory pair.
        feature_b: usize,
        /// By how much the bounds contradict (map units, > 0).
        gap: f64,
        /// `true` if two maps contradict directly on this pair; `false` if only a chain of
        /// pair bounds through other features does.
        direct: bool,
    },
}

fn map_inconsistent_message(axis: usize, a: usize, b: usize, gap: f64, direct: bool) -> String {
    let axis = ["x", "y"][axis.min(1)];
    format!(
        "inconsistent maps: the offset of features {a} and {b} on the {axis} axis is \
         contradictory by {gap:.6e}{}",
        if direct {
            ""
        } else {
            " (through a chain of other features)"
        }
    )
}

fn empty_message(measurement: Option<usize>, step: Option<usize>) -> String {
    let mut s = String::from("empty set: the data are inconsistent with the bounds or the model");
    if let Some(m) = measurement {
        s.push_str(&format!(" (measurement {m}"));
        match step {
            Some(k) => s.push_str(&format!(", step {k})")),
            None => s.push(')'),
        }
    } else if let Some(k) = step {
        s.push_str(&format!(" (step {k})"));
    }
    s
}

impl Error {
    /// An empty intersection with no index attached yet.
    pub fn empty() -> Self {
        Error::Empty {
            measurement: None,
            step: None,
        }
    }

    /// Attach the measurement index to an [`Error::Empty`]; other errors pass through.
    pub fn at_measurement(self, index: usize) -> Self {
        match self {
            Error::Empty { step, .. } => Error::Empty {
                measurement: Some(index),
                step,
            },
            e => e,
        }
    }

    /// Attach the step index to an [`Error::Empty`]; other errors pass through.
    pub fn at_step(self, index: usize) -> Self {
        match self {
            Error::Empty { measurement, .. } => Error::Empty {
                measurement,
                step: Some(index),
            },
            e => e,
        }
    }
}

/// The core's result type.
pub type Result<T> = std::result::Result<T, Error>;
