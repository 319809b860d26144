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

/// The reduction after the strips keeps the frame when the strip form carried through them
/// passes its certificate, and its result contains `Z ⊕ B(0, err)` (support functions in
/// random directions, with a tolerance below the pending bound).
#[test]
fn carried_frame_reduction_contains_the_set() {
    let n = 4;
    let z = Zonotope::new(
        DVector::from_vec(vec![0.5, -0.2, 0.1, 0.3]),
        DMatrix::from_fn(n, 3 * n, |i, j| ((i * 13 + j * 7) as f64).sin()),
    )
    .unwrap();
    let a = DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            0.9
        } else {
            0.05 * (i + 2 * j) as f64
        }
    });
    let (b, u) = (DMatrix::zeros(n, 1), DVector::zeros(1));
    let w = DMatrix::from_diagonal_element(n, n, 0.01);
    let mut carried = 0;
    for step in 0..20 {
        let mut work = ZonoWork::default();
        work.load(&z);
        super::time_update(&mut work, 3, &a, &b, &u, &w).unwrap();
        for k in 0..2 {
            let d: Vec<f64> = (0..n)
                .map(|i| ((step * 5 + k * 3 + i) as f64).cos())
                .collect();
            let y: f64 = d.iter().zip(&work.c).map(|(di, ci)| di * ci).sum();
            work.intersect_slab(&d, y + 0.05, 0.3).unwrap();
        }
        // A pending bound well above the supports' own rounding (so that losing it fails the
        // test) and below the frame-keeping limit of a 1e-9 relative widening.
        work.err.iter_mut().for_each(|e| *e += 1e-12);
        let before = work.clone();
        if work.absorb_in_carried_frame() {
            carried += 1;
        } else {
            work.reduce(3 * n).unwrap();
        }
        assert!(work.err.iter().all(|e| *e == 0.0));
        for t in 0..50 {
            let v: Vec<f64> = (0..n)
                .map(|i| ((t * 11 + i * 3 + step) as f64).sin())
                .collect();
            let support = |z: &ZonoWork, with_err: bool| {
                let c: f64 = v.iter().zip(&z.c).map(|(a, b)| a * b).sum();
                let g: f64 = z.g[..n * z.r]
                    .chunks_exact(n)
                    .map(|col| col.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>().abs())
                    .sum();
                let e: f64 = if with_err {
                    v.iter().zip(&z.err).map(|(a, b)| a.abs() * b).sum()
                } else {
                    0.0
                };
                c + g + e
            };
            let (hb, ha) = (support(&before, true), support(&work, false));
            assert!(ha >= hb - 1e-14, "step {step} direction {t}: {ha} < {hb}");
        }
    }
    assert!(carried > 0, "the carried frame was never used");
}
