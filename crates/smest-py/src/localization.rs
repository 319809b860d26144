//! Bindings of visual-angle localization and pose estimation (SPEC 3-4, issue 3).

use pyo3::prelude::*;

/// Adds this module's classes and functions to `smest._core`.
pub(crate) fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
