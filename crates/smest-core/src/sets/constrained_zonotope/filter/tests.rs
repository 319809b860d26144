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

/// The pending rounding bounds made private columns without a reduction
/// (`absorb_pending_within`): the result contains the set ⊕ B(0, err) with the rows relaxed
/// by `slack`, checked at the extreme points (|e| = err, |t| = slack), which are outside
/// when either bound is left out. x0 and row 0 have private columns (grown in place), x1
/// gets a new one.
#[test]
fn pending_errors_join_private_columns() {
    let g = DMatrix::from_row_slice(2, 5, &[1.0, 0.0, 0.5, 0.3, 0.0, 0.0, 1.0, 0.5, 0.0, 0.0]);
    let a = DMatrix::from_row_slice(1, 5, &[1.0, -1.0, 0.0, 0.0, 0.2]);
    let z =
        ConstrainedZonotope::new(DVector::zeros(2), g, a, DVector::from_element(1, 0.1)).unwrap();
    let (err, slack) = ([0.01, 0.02], 0.05);
    let mut work = CzWork::load(&z);
    work.err.copy_from_slice(&err);
    work.slack[0] = slack;
    assert!(
        !work.clone().absorb_pending_within(5).unwrap(),
        "needs one column"
    );
    assert!(work.absorb_pending_within(6).unwrap());
    let out = work.store().unwrap();
    assert_eq!(out.generators().ncols(), 6);
    let mut checked = 0;
    for k in 0..4000u32 {
        // Deterministic points: xi_0..3 on a grid of the cube, the rows' slack and the
        // x-space error at their extremes.
        let xi: Vec<f64> = (0..4)
            .map(|i| (((k / 4u32.pow(i)) % 5) as f64) * 0.5 - 1.0)
            .collect();
        let t = if k % 2 == 0 { slack } else { -slack };
        let xi4 = (0.1 + t - (xi[0] - xi[1])) / 0.2;
        if xi4.abs() > 1.0 {
            continue;
        }
        let e = [
            if k % 3 == 0 { err[0] } else { -err[0] },
            if k % 5 < 2 { err[1] } else { -err[1] },
        ];
        let x = DVector::from_vec(vec![
            xi[0] + 0.5 * xi[2] + 0.3 * xi[3] + e[0],
            xi[1] + 0.5 * xi[2] + e[1],
        ]);
        assert!(out.contains(&x), "lost {x:?}");
        checked += 1;
    }
    assert!(checked > 100);
}
