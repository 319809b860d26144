//! nalgebra -> numpy conversion of results (the arguments are converted in [`crate::args`]).

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use smest_core::nalgebra::{DMatrix, DVector};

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
