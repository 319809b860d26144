//! Outward-rounding policy: every computed set contains the exact result of the operation.
//!
//! Each kernel bounds its own floating-point error a priori with Higham's
//! `gamma_k = k u / (1 - k u)` (u = 2^-53, the unit roundoff) applied to the magnitudes that
//! enter a sum (e.g. `|A| |c| + |B| |u|` for a center, `sum_j |T_ij|` for a width):
//! - boxes add that bound to their half-widths (rigorous for every box kernel);
//! - parallelotopes accumulate the bound as a vector `e` (x-space) and absorb `B(0, e)` exactly
//!   into the generators using the strip form: column `i` is scaled by `1 + 2 (|T^-1| e)_i`
//!   (see [`crate::Parallelotope`]); coordinate intervals computed in the generator coordinates
//!   (Theorem 2.6) are widened by the error bound of the data they are computed from.
//!
//! The margins are a few ulps of the magnitudes involved, so the soundness tests check
//! containment with a tolerance of a few ulps only.
//!
//! Numerically singular parallelotopes (no certified strip form, e.g. a filter with zero
//! process noise whose set collapses) absorb the x-space bound across their collapsed
//! directions as axis segments by Theorem 2.5 (else into their bounding box), so the result is
//! full-dimensional where the bound is not 0. Their membership test (`contains`, an LP
//! certificate) accepts residuals up to 1e-9 of max(1, the magnitudes).
//! Known limits: the carried strip form is trusted to a factor 2 between certified inversions
//! (README, "Decisions"); subnormal underflow of tiny products is not covered by the a-priori
//! bounds.

/// Unit roundoff of f64 (2^-53).
pub const UNIT_ROUNDOFF: f64 = f64::EPSILON / 2.0;

/// Higham's `gamma_k = k u / (1 - k u)`: bounds the relative error of a k-term dot product.
#[inline]
pub fn gamma(k: usize) -> f64 {
    let ku = k as f64 * UNIT_ROUNDOFF;
    ku / (1.0 - ku)
}

/// Tolerance (in the unit of the set's own coordinates) used by `contains`: a few ulps.
#[inline]
pub fn containment_tolerance(n: usize) -> f64 {
    gamma(4 * n + 8)
}
