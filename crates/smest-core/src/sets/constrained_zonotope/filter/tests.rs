//! Unit tests of the constrained-zonotope kernels (the soundness properties are in
//! `tests/constrained_zonotope.rs`).

use nalgebra::{DMatrix, DVector};

use super::*;

/// The square [-1, 1]^2 cut by the strip |x1 + x2| <= 0.5: the exact hull is [-1, 1]^2 (the
/// corners (1, -1), (-1, 1) stay), the strip adds one row and one column.
#[test]
fn strip_adds_one_row_and_column() {
    let z = ConstrainedZonotope::new(
        DVector::zeros(2),
        DMatrix::identity(2, 2),
        DMatrix::zeros(0, 2),
        DVector::zeros(0),
    )
    .unwrap();
    let limits = CzLimits::new(2, 4, 1).unwrap();
    let rows = [DVector::from_vec(vec![1.0, 1.0])];
    let out = measurement_update(
        &z,
        limits,
        &rows,
        &DVector::from_vec(vec![0.0]),
        &DVector::from_vec(vec![0.5]),
    )
    .unwrap();
    assert_eq!(out.constraints().nrows(), 1);
    assert_eq!(out.generators().ncols(), 3);
    assert!(out.contains(&DVector::from_vec(vec![1.0, -1.0])));
    assert!(!out.contains(&DVector::from_vec(vec![1.0, 1.0])));
    assert!(!out.contains(&DVector::from_vec(vec![0.5, 0.5])));
    assert!(out.contains(&DVector::from_vec(vec![0.25, 0.25])));
}

/// Limits need room for the lifted parallelotope part and one more generator.
#[test]
fn limits_are_validated() {
    // order * n >= n + constraints + 1.
    assert!(CzLimits::new(3, 2, 3).is_err());
    assert!(CzLimits::new(3, 2, 2).is_ok());
    assert!(CzLimits::new(3, 0, 0).is_err());
}
