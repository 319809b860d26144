//! Does a box map contain a configuration up to a translation? (SPEC 6.2, 9: the soundness
//! criterion of fused maps.)

use nalgebra::Vector2;

use super::map::BoxMap;
use crate::check::length;
use crate::rounding::containment_tolerance;
use crate::{Error, Result};

/// The translation `t` (midpoint of the feasible set) such that `truth[j] + t` lies in feature
/// `j`'s box for every feature, or `None` if there is none.
///
/// Per axis, the feasible translations are the intersection over features of
/// `[m_j - x_j, M_j - x_j]` (unbounded sides give no constraint); the map contains the
/// configuration up to a translation iff both intersections are non-empty. Accepts an
/// intersection that is empty by at most a few ulps of the magnitudes (the tolerance of
/// [`crate::IntervalBox::contains`]). Errors: `truth.len() != map.len()`, non-finite truth. O(N).
pub fn translation_to(map: &BoxMap, truth: &[Vector2<f64>]) -> Result<Option<Vector2<f64>>> {
    length(truth.len(), map.len(), "true configuration")?;
    if truth.iter().any(|p| !(p.x.is_finite() && p.y.is_finite())) {
        return Err(Error::NonFinite {
            what: "true configuration",
        });
    }
    let mut t = Vector2::zeros();
    let tol = containment_tolerance(1);
    for axis in 0..2 {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut mag = 0.0f64;
        for (j, p) in truth.iter().enumerate() {
            let (m, big_m) = map.interval(j, axis);
            let x = p[axis];
            if m.is_finite() {
                lo = lo.max(m - x);
                mag = mag.max(m.abs() + x.abs());
            }
            if big_m.is_finite() {
                hi = hi.min(big_m - x);
                mag = mag.max(big_m.abs() + x.abs());
            }
        }
        if lo > hi + tol * mag {
            return Ok(None);
        }
        t[axis] = match (lo.is_finite(), hi.is_finite()) {
            (true, true) => 0.5 * lo + 0.5 * hi,
            (true, false) => lo,
            (false, true) => hi,
            (false, false) => 0.0,
        };
    }
    Ok(Some(t))
}

/// Whether `map` contains the configuration `truth` (one point per feature) up to a translation.
/// See [`translation_to`].
pub fn contains_up_to_translation(map: &BoxMap, truth: &[Vector2<f64>]) -> Result<bool> {
    Ok(translation_to(map, truth)?.is_some())
}
