//! Bindings of time to contact (SPEC 7, issue 6).

use pyo3::prelude::*;

/// Adds this module's classes and functions to `smest._core`.
pub(crate) fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
