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
