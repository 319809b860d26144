//! Unit tests of the kernels' internals (the pending rounding bound).

use nalgebra::{DMatrix, DVector};

use super::ZonoWork;
use crate::Zonotope;

/// After a map, the pending bound is nonzero, and the reduction moves it into the generators.
#[test]
fn reduction_absorbs_the_pending_bound() {
    let z = Zonotope::new(
        DVector::from_vec(vec![1.0, 2.0, 3.0]),
        DMatrix::from_fn(3, 7, |i, j| ((i * 7 + j) as f64).sin()),
    )
    .unwrap();
    let mut w = ZonoWork::default();
    w.load(&z);
    let a = DMatrix::from_fn(3, 3, |i, j| 0.3 + (i as f64) - 0.7 * (j as f64));
    w.linear_map(&a, &[0.1, 0.2, 0.3], &[0.0; 3]);
    assert!(w.err.iter().all(|e| *e > 0.0));
    w.reduce(6).unwrap();
    assert!(w.err.iter().all(|e| *e == 0.0));
    assert!(w.ncols() <= 6);
    let mut out = z.clone();
    w.store(&mut out).unwrap();
    assert_eq!(out.generators().ncols(), w.ncols());
}
