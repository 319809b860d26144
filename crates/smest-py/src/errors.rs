//! Mapping of core errors (and caught panics) to the exception classes of [`crate::exceptions`].

use pyo3::prelude::*;
use smest_core::Error;

use crate::exceptions::{
    EmptySetError, InternalError, InvalidInputError, MapInconsistencyError, NegativeBoundError,
    NonFiniteError, NumericalOverflowError, ShapeError, SingularMatrixError, SolverError,
};

/// The Python exception for a core error.
pub fn to_py(py: Python<'_>, e: Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::Dimension { .. } => ShapeError::new_err(py, msg),
        Error::NonFinite { .. } => NonFiniteError::new_err(py, msg),
        Error::Negative { .. } => NegativeBoundError::new_err(py, msg),
        Error::Singular { .. } => SingularMatrixError::new_err(py, msg),
        Error::Invalid(_) => InvalidInputError::new_err(py, msg),
        Error::Overflow { .. } => NumericalOverflowError::new_err(py, msg),
        Error::Solver(_) => SolverError::new_err(py, msg),
        Error::Empty { measurement, step } => EmptySetError::new_err(msg, measurement, step),
        Error::MapInconsistent {
            axis,
            feature_a,
            feature_b,
            gap,
            ..
        } => MapInconsistencyError::new_err(msg, (feature_a, feature_b), axis, gap),
    }
}

/// The same exception class as `e` with the message prefixed by `what: ` (an error of one
/// element of an argument, e.g. `maps[3]`).
pub fn prefixed(py: Python<'_>, e: PyErr, what: &str) -> PyErr {
    let value = e.value(py);
    let msg = format!("{what}: {value}");
    match value.get_type().call1((msg,)) {
        Ok(obj) => PyErr::from_value(obj),
        Err(_) => e,
    }
}

/// Run a core call, turning its error into the Python exception and a panic (a bug) into
/// `smest.InternalError`: no Rust panic ever reaches Python.
pub fn guarded<T>(py: Python<'_>, f: impl FnOnce() -> smest_core::Result<T>) -> PyResult<T> {
    settle(
        py,
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)),
    )
}

/// The Python outcome of a core call run under `catch_unwind`.
fn settle<T>(py: Python<'_>, r: std::thread::Result<smest_core::Result<T>>) -> PyResult<T> {
    match r {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_py(py, e)),
        Err(_) => Err(InternalError::new_err(
            py,
            "internal error (a Rust panic was caught); please report it",
        )),
    }
}

/// [`guarded`], with the interpreter released during the call (long computations).
pub fn detached<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> smest_core::Result<T> + Send,
) -> PyResult<T> {
    let r = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
    settle(py, r)
}

/// [`guarded`], with an empty set turned into `None` when the caller asked for a non-raising
/// result (`raise_on_empty=False`).
pub fn or_none<T>(
    py: Python<'_>,
    raise_on_empty: bool,
    f: impl FnOnce() -> smest_core::Result<T>,
) -> PyResult<Option<T>> {
    guarded(py, || match f() {
        Ok(v) => Ok(Some(v)),
        Err(Error::Empty { .. }) if !raise_on_empty => Ok(None),
        Err(e) => Err(e),
    })
}
