//! Outward-rounding policy: every computed set contains the exact result of the operation.
//!
//! Each kernel bounds its own floating-point error a priori with Higham's
//! `gamma_k = k u / (1 - k u)` (u = 2^-53, the unit roundoff) applied to the magnitudes that
//! enter a sum (e.g. `|A| |c| + |B| |u|` for a center, `sum_j |T_ij|` for a width):
//! - boxes add that bound to their half-widths (rigorous for every box kernel);
//! - parallelotopes accumulate the bound as a vector `e` (x-space) and absorb `B(0, e)` into
//!   the generators through a *certified* strip form: the carried T^-1 (updated in O(n^2) by
//!   the kernels) is never trusted as it is; `linalg::InverseCertificate` bounds the residual
//!   `P T - I` rigorously (O(n^3), the computed residual plus gamma_{n+3} |P| |T|), or, when
//!   that fails, a fresh certified inverse replaces it, or the degenerate absorption runs.
//!   Column `i` is then scaled by `1 + beta_i`, where `beta` bounds `|T'^-1| (e + u |T| 1)`
//!   for the scaled `T'` itself (the scaling's own rounding included), so
//!   `P(T, c) + B(0, e) ⊂ P(T', c)` holds exactly. Coordinate intervals computed in the
//!   generator coordinates (Theorem 2.6) are widened by the error bound of their data.
//! - a sequence of Theorem 2.6 strips (the filter's measurement update,
//!   `Parallelotope::intersect_strips`) carries the bound `E` beside the set (the truth is in
//!   P + B(0, E)), widens each next strip by `|d| . E`, and absorbs `E` once at the end: one
//!   O(n^3) certificate per update, not one per strip.
//!
//! The margins are a few ulps of the magnitudes involved, so the soundness tests check
//! containment with a tolerance of a few ulps only.
//!
//! Numerically singular parallelotopes (no certified strip form, e.g. a filter with zero
//! process noise whose set collapses) absorb the x-space bound across their collapsed
//! directions as axis segments by Theorem 2.5 (else into their bounding box), so the result is
//! full-dimensional where the bound is not 0. Their membership test (`contains`, an LP
//! certificate) accepts residuals up to 1e-9 of max(1, the magnitudes).
//! Guarantee: every absorption rests on a certificate computed from the very matrices it
//! scales (checked in exact rational arithmetic by `tests/strip_certificate.rs`, including
//! stale and perturbed carried forms). Known limit: subnormal underflow of tiny products is not
//! covered by the a-priori bounds.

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
