//! Bindings of map fusion and the team filter (SPEC 6, issue 5).

use pyo3::prelude::*;

/// Adds this module's classes and functions to `smest._core`.
pub(crate) fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
