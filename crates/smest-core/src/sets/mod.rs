//! The set layer: boxes, strips, parallelotopes (Theorems 2.5, 2.6, Proposition 3.1), the
//! planar sum (Theorem 3.1), zonotopes and constrained zonotopes, over the leaf [`crate::linalg`].
//!
//! Imports run one way (no two set files import each other): `strip` <- `interval_box` <-
//! `parallelotope` (which also uses `planar`) <- `zonotope` <- `constrained_zonotope`; every
//! file may use `linalg`, `check`, `rounding`, `lp` and the error type.

pub(crate) mod constrained_zonotope;
pub(crate) mod interval_box;
pub(crate) mod parallelotope;
pub(crate) mod planar;
pub(crate) mod strip;
pub(crate) mod zonotope;
