//! numpy <-> nalgebra conversion with the boundary checks (shape, finiteness) that name the
//! offending argument.

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;
use smest_core::nalgebra::{DMatrix, DVector};

use crate::exceptions::{InvalidInputError, NonFiniteError, ShapeError};

static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// `obj` as a float64 numpy array (lists, tuples, ints and other dtypes are converted).
fn as_array<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    let py = obj.py();
    if obj.is_none() {
        return Err(ShapeError::new_err(
            py,
            format!("{what}: expected an array of numbers, got None"),
        ));
    }
    let asarray = ASARRAY.import(py, "numpy", "asarray")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    let converted = asarray
        .call((obj,), Some(&kwargs))
        .map_err(|_| ShapeError::new_err(py, format!("{what}: expected an array of numbers")))?;
    converted
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| ShapeError::new_err(py, format!("{what}: expected an array of numbers")))
}

fn check_finite(py: Python<'_>, values: &[f64], what: &str) -> PyResult<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(NonFiniteError::new_err(
            py,
            format!("{what} contains NaN or infinity"),
        ))
    }
}

fn values(a: &Bound<'_, PyArrayDyn<f64>>) -> PyResult<Vec<f64>> {
    // Row-major copy (works for any strides).
    Ok(a.readonly().as_array().iter().cloned().collect())
}

/// A 1-D float vector; `len` is checked when given. A scalar is accepted as a length-1 vector.
pub fn vector(obj: &Bound<'_, PyAny>, what: &str, len: Option<usize>) -> PyResult<DVector<f64>> {
    let py = obj.py();
    let a = as_array(obj, what)?;
    let v = match a.ndim() {
        0 | 1 => values(&a)?,
        d => {
            return Err(ShapeError::new_err(
                py,
                format!("{what}: expected a 1-D array, got {d}-D"),
            ))
        }
    };
    if let Some(n) = len {
        if v.len() != n {
            return Err(ShapeError::new_err(
                py,
                format!("{what}: expected length {n}, got {}", v.len()),
            ));
        }
    }
    check_finite(py, &v, what)?;
    Ok(DVector::from_vec(v))
}

/// A 2-D float matrix; `rows` / `cols` are checked when given.
pub fn matrix(
    obj: &Bound<'_, PyAny>,
    what: &str,
    rows: Option<usize>,
    cols: Option<usize>,
) -> PyResult<DMatrix<f64>> {
    let py = obj.py();
    let a = as_array(obj, what)?;
    if a.ndim() != 2 {
        return Err(ShapeError::new_err(
            py,
            format!("{what}: expected a 2-D array, got {}-D", a.ndim()),
        ));
    }
    let (r, c) = (a.shape()[0], a.shape()[1]);
    let ok_r = rows.is_none_or(|x| x == r);
    let ok_c = cols.is_none_or(|x| x == c);
    if !(ok_r && ok_c) {
        let fmt = |x: Option<usize>| x.map_or("any".to_string(), |v| v.to_string());
        return Err(ShapeError::new_err(
            py,
            format!(
                "{what}: expected shape ({}, {}), got ({r}, {c})",
                fmt(rows),
                fmt(cols)
            ),
        ));
    }
    let v = values(&a)?;
    check_finite(py, &v, what)?;
    Ok(DMatrix::from_row_slice(r, c, &v))
}

/// One point (1-D, length n) or k points (2-D, k x n). Returns the points and whether a
/// single point was given.
pub fn points(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<(Vec<DVector<f64>>, bool)> {
    let py = obj.py();
    let a = as_array(obj, what)?;
    match a.ndim() {
        1 => Ok((vec![vector(a.as_any(), what, Some(n))?], true)),
        2 => {
            let m = matrix(a.as_any(), what, None, Some(n))?;
            Ok((
                (0..m.nrows()).map(|i| m.row(i).transpose()).collect(),
                false,
            ))
        }
        d => Err(ShapeError::new_err(
            py,
            format!("{what}: expected a point (n,) or points (k, n), got {d}-D"),
        )),
    }
}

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

/// A finite float scalar (ints and numpy scalars accepted).
pub fn number(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    let py = obj.py();
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(ShapeError::new_err(
            py,
            format!("{what}: expected a number, got a bool"),
        ));
    }
    let v: f64 = obj
        .extract()
        .map_err(|_| ShapeError::new_err(py, format!("{what}: expected a number")))?;
    if !v.is_finite() {
        return Err(NonFiniteError::new_err(
            py,
            format!("{what} contains NaN or infinity"),
        ));
    }
    Ok(v)
}

/// An optional bool flag (None: the default).
pub fn flag(obj: Option<&Bound<'_, PyAny>>, what: &str, default: bool) -> PyResult<bool> {
    match obj {
        None => Ok(default),
        Some(o) if o.is_none() => Ok(default),
        Some(o) => o
            .cast::<pyo3::types::PyBool>()
            .map(|b| b.is_true())
            .map_err(|_| ShapeError::new_err(o.py(), format!("{what}: expected True or False"))),
    }
}

/// An optional positive integer (None: the default).
pub fn positive_count(
    obj: Option<&Bound<'_, PyAny>>,
    what: &str,
    default: usize,
) -> PyResult<usize> {
    match obj {
        None => Ok(default),
        Some(o) if o.is_none() => Ok(default),
        Some(o) => {
            let py = o.py();
            if o.is_instance_of::<pyo3::types::PyBool>() {
                return Err(ShapeError::new_err(
                    py,
                    format!("{what}: expected a positive integer"),
                ));
            }
            let v: i64 = o.extract().map_err(|_| {
                ShapeError::new_err(py, format!("{what}: expected a positive integer"))
            })?;
            if v < 1 {
                return Err(InvalidInputError::new_err(
                    py,
                    format!("{what} must be at least 1, got {v}"),
                ));
            }
            Ok(v as usize)
        }
    }
}

/// An optional string (None: the default).
pub fn text(obj: Option<&Bound<'_, PyAny>>, what: &str, default: &str) -> PyResult<String> {
    match obj {
        None => Ok(default.to_string()),
        Some(o) if o.is_none() => Ok(default.to_string()),
        Some(o) => o
            .extract::<String>()
            .map_err(|_| ShapeError::new_err(o.py(), format!("{what}: expected a string"))),
    }
}
