//! Box maps: N features (robots first, then landmarks), each an axis-aligned box in one frame.

use nalgebra::Vector2;

use crate::rounding::gamma;
use crate::{Box2, Error, Result};

/// A box map of `N` features in one frame (SPEC 6.2): feature `j` lies in
/// `[lower[j][0], upper[j][0]] x [lower[j][1], upper[j][1]]`.
///
/// A bound may be infinite: `-inf` / `+inf` means "no information on that side". A feature a map
/// did not see has all four bounds infinite ([`BoxMap::unknown`]); it constrains nothing in a
/// fusion. NaN is never stored (the constructors refuse it).
#[derive(Debug, Clone, PartialEq)]
pub struct BoxMap {
    lower: Vec<[f64; 2]>,
    upper: Vec<[f64; 2]>,
}

impl BoxMap {
    /// The map with the given bounds. Errors: different lengths ([`Error::Dimension`]), NaN
    /// ([`Error::NonFinite`]), `lower > upper`, `lower = +inf` or `upper = -inf`
    /// ([`Error::Negative`] / [`Error::Invalid`]).
    pub fn new(lower: Vec<[f64; 2]>, upper: Vec<[f64; 2]>) -> Result<Self> {
        if lower.len() != upper.len() {
            return Err(Error::Dimension {
                what: "map upper bounds",
                expected: format!("{} features", lower.len()),
                got: format!("{} features", upper.len()),
            });
        }
        for (j, (lo, hi)) in lower.iter().zip(upper.iter()).enumerate() {
            for a in 0..2 {
                if lo[a].is_nan() || hi[a].is_nan() {
                    return Err(Error::NonFinite { what: "map bounds" });
                }
                if lo[a] == f64::INFINITY || hi[a] == f64::NEG_INFINITY {
                    return Err(Error::Invalid(format!(
                        "map bounds: feature {j}, axis {a}: a lower bound of +inf or an upper \
                         bound of -inf is empty"
                    )));
                }
                if lo[a] > hi[a] {
                    return Err(Error::Negative {
                        what: "map bounds (upper - lower)",
                    });
                }
            }
        }
        Ok(BoxMap { lower, upper })
    }

    /// A map of `n` features, none of them seen (every bound infinite).
    pub fn unknown(n: usize) -> Self {
        BoxMap {
            lower: vec![[f64::NEG_INFINITY; 2]; n],
            upper: vec![[f64::INFINITY; 2]; n],
        }
    }

    /// The map of the given feature boxes (`None`: not seen).
    pub fn from_boxes(features: &[Option<Box2>]) -> Self {
        let mut m = Self::unknown(features.len());
        for (j, f) in features.iter().enumerate() {
            if let Some(b) = f {
                m.set(j, Some(b));
            }
        }
        m
    }

    /// Sets feature `j` to the box `b` (`None`: not seen). Panics if `j >= len()` (internal).
    pub(crate) fn set(&mut self, j: usize, b: Option<&Box2>) {
        match b {
            Some(b) => {
                let (lo, hi) = (b.lower(), b.upper());
                self.lower[j] = [lo.x, lo.y];
                self.upper[j] = [hi.x, hi.y];
            }
            None => {
                self.lower[j] = [f64::NEG_INFINITY; 2];
                self.upper[j] = [f64::INFINITY; 2];
            }
        }
    }

    /// Number of features N.
    pub fn len(&self) -> usize {
        self.lower.len()
    }

    /// Whether the map has no feature.
    pub fn is_empty(&self) -> bool {
        self.lower.is_empty()
    }

    /// Lower corners (may hold `-inf`).
    pub fn lower(&self) -> &[[f64; 2]] {
        &self.lower
    }

    /// Upper corners (may hold `+inf`).
    pub fn upper(&self) -> &[[f64; 2]] {
        &self.upper
    }

    /// The interval of feature `j` on `axis` (0 = x, 1 = y). Panics if out of range.
    pub fn interval(&self, j: usize, axis: usize) -> (f64, f64) {
        (self.lower[j][axis], self.upper[j][axis])
    }

    /// Whether every bound of feature `j` is finite.
    pub fn is_bounded(&self, j: usize) -> bool {
        self.lower[j]
            .iter()
            .chain(self.upper[j].iter())
            .all(|v| v.is_finite())
    }

    /// Whether no bound of feature `j` is finite (a feature the map did not see).
    pub fn is_unseen(&self, j: usize) -> bool {
        self.lower[j]
            .iter()
            .chain(self.upper[j].iter())
            .all(|v| v.is_infinite())
    }

    /// Feature `j` as a box, when it is bounded (`None` otherwise or out of range).
    pub fn feature(&self, j: usize) -> Option<Box2> {
        if j >= self.len() || !self.is_bounded(j) {
            return None;
        }
        let (lo, hi) = (self.lower[j], self.upper[j]);
        Box2::new(Vector2::new(lo[0], lo[1]), Vector2::new(hi[0], hi[1])).ok()
    }

    /// Area of feature `j`'s box: `+inf` when a bound is infinite (no information is infinite
    /// uncertainty), rounded up.
    pub fn area(&self, j: usize) -> f64 {
        if !self.is_bounded(j) {
            return f64::INFINITY;
        }
        let wx = self.upper[j][0] - self.lower[j][0];
        let wy = self.upper[j][1] - self.lower[j][1];
        wx * wy * (1.0 + gamma(4))
    }

    /// Total uncertainty (SPEC 6.2): the sum of the areas of the feature boxes (`+inf` if a
    /// feature is unbounded).
    pub fn total_uncertainty(&self) -> f64 {
        (0..self.len()).map(|j| self.area(j)).sum()
    }

    /// Sum of the interval widths on `axis` (the objective of the fusion LP), `+inf` if one is
    /// unbounded.
    pub fn total_width(&self, axis: usize) -> f64 {
        (0..self.len())
            .map(|j| self.upper[j][axis] - self.lower[j][axis])
            .sum()
    }
}
