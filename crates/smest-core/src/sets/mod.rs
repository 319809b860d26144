//! The set layer: boxes, strips, parallelotopes (Theorems 2.5, 2.6, Proposition 3.1), the
//! planar sum (Theorem 3.1) and zonotopes, over the leaf [`crate::linalg`].
//!
//! Imports run one way (no two set files import each other): `strip` <- `interval_box` <-
//! `parallelotope` (which also uses `planar`) <- `zonotope`; every file may use `linalg`,
//! `check`, `rounding` and the error type.

pub(crate) mod interval_box;
pub(crate) mod parallelotope;
pub(crate) mod planar;
pub(crate) mod strip;
pub(crate) mod zonotope;
