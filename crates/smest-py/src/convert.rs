//! nalgebra -> numpy conversion of results (the arguments are converted in [`crate::args`]),
//! and the log index of a whole-log call ([`step_offsets`]).

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use smest_core::nalgebra::{DMatrix, DVector};

use crate::exceptions::InvalidInputError;

/// A vector as a new numpy array.
pub fn vec_out<'py>(py: Python<'py>, v: &DVector<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// A matrix as a new numpy array (row-major).
pub fn mat_out<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let a = Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]);
    PyArray2::from_owned_array(py, a)
}

/// Rows of a k x n array from a list of points.
pub fn rows_out<'py>(py: Python<'py>, pts: &[DVector<f64>], n: usize) -> Bound<'py, PyArray2<f64>> {
    let a = Array2::from_shape_fn((pts.len(), n), |(i, j)| pts[i][j]);
    PyArray2::from_owned_array(py, a)
}

/// A float numpy array going out, 1-D.
pub type Array1Out<'py> = Bound<'py, PyArray1<f64>>;

/// A float numpy array going out, 2-D.
pub type Array2Out<'py> = Bound<'py, PyArray2<f64>>;

/// What `__reduce__` returns: the function that restores the object, and its arguments.
pub type Reduced<'py, Args> = PyResult<(Bound<'py, PyAny>, Args)>;

/// `__reduce__` by the restore function `restore` of `smest._core` (a `_restore_*`).
pub fn reduce_by<'py, Args>(py: Python<'py>, restore: &str, args: Args) -> Reduced<'py, Args> {
    Ok((crate::module_attr(py, restore)?, args))
}

/// The `k + 1` offsets of a log index: `steps[j]` (an integer in `[0, k)`, non-decreasing) is
/// the step of item `j`; step `i` holds items `offsets[i]..offsets[i + 1]`. A value outside
/// the domain is an [`InvalidInputError`] naming `what`.
pub fn step_offsets(py: Python<'_>, steps: &[f64], k: usize, what: &str) -> PyResult<Vec<usize>> {
    let mut starts = vec![0usize; k + 1];
    let mut prev = 0usize;
    for (j, s) in steps.iter().enumerate() {
        if s.fract() != 0.0 || *s < 0.0 || *s >= k as f64 {
            return Err(InvalidInputError::new_err(
                py,
                format!("{what}[{j}] = {s}: expected an integer step in [0, {k})"),
            ));
        }
        let s = *s as usize;
        if s < prev {
            return Err(InvalidInputError::new_err(
                py,
                format!("{what}: expected non-decreasing steps ({what}[{j}] = {s} < {prev})"),
            ));
        }
        prev = s;
        starts[s + 1] += 1;
    }
    for i in 0..k {
        starts[i + 1] += starts[i];
    }
    Ok(starts)
}
