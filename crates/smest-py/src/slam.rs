//! Bindings of set-membership SLAM (SPEC 5, issue 4).

use pyo3::prelude::*;

/// Adds this module's classes and functions to `smest._core`.
pub(crate) fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
