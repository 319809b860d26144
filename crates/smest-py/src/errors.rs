//! Mapping of core errors (and caught panics) to the exception classes of `smest._errors`.

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;
use smest_core::Error;

macro_rules! exception_cells {
    ($($cell:ident => $name:literal),* $(,)?) => {
        $(static $cell: PyOnceLock<Py<PyType>> = PyOnceLock::new();)*

        fn class<'py>(py: Python<'py>, name: &str) -> PyResult<&'py Bound<'py, PyType>> {
            match name {
                $($name => $cell.import(py, "smest._errors", $name),)*
                _ => INTERNAL.import(py, "smest._errors", "InternalError"),
            }
        }
    };
}

exception_cells! {
    SHAPE => "ShapeError",
    NON_FINITE => "NonFiniteError",
    NEGATIVE => "NegativeBoundError",
    SINGULAR => "SingularMatrixError",
    INVALID => "InvalidInputError",
    EMPTY => "EmptySetError",
    OVERFLOW => "NumericalOverflowError",
    SOLVER => "SolverError",
    INTERNAL => "InternalError",
}

static INCONSISTENT: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// An exception of class `name` (from `smest._errors`) with `message`.
pub fn raise(py: Python<'_>, name: &str, message: String) -> PyErr {
    match class(py, name).and_then(|c| c.call1((message,))) {
        Ok(obj) => PyErr::from_value(obj),
        Err(e) => e,
    }
}

/// Bad input of the bindings' own checks (shape, type).
pub fn shape_error(py: Python<'_>, message: String) -> PyErr {
    raise(py, "ShapeError", message)
}

/// The Python exception for a core error.
pub fn to_py(py: Python<'_>, e: Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::Dimension { .. } => raise(py, "ShapeError", msg),
        Error::NonFinite { .. } => raise(py, "NonFiniteError", msg),
        Error::Negative { .. } => raise(py, "NegativeBoundError", msg),
        Error::Singular { .. } => raise(py, "SingularMatrixError", msg),
        Error::Invalid(_) => raise(py, "InvalidInputError", msg),
        Error::Overflow { .. } => raise(py, "NumericalOverflowError", msg),
        Error::Solver(_) => raise(py, "SolverError", msg),
        Error::MapInconsistent {
            axis,
            feature_a,
            feature_b,
            gap,
            ..
        } => match INCONSISTENT
            .import(py, "smest.fusion", "MapInconsistencyError")
            .and_then(|c| c.call1((msg, (feature_a, feature_b), axis, gap)))
        {
            Ok(obj) => PyErr::from_value(obj),
            Err(err) => err,
        },
        Error::Empty { measurement, step } => {
            match class(py, "EmptySetError").and_then(|c| c.call1((msg, measurement, step))) {
                Ok(obj) => PyErr::from_value(obj),
                Err(err) => err,
            }
        }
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
        Err(_) => Err(raise(
            py,
            "InternalError",
            "internal error (a Rust panic was caught); please report it".into(),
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
