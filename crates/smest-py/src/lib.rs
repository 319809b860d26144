//! `smest._core`: the Python bindings of smest-core. Thin: convert and validate arguments,
//! call the core (releasing the interpreter for long calls), map errors to the exception
//! classes declared in [`exceptions`]. No algorithm lives here, and nothing here imports the
//! `smest` package above it.

// pyo3 return types (tuples of bound numpy arrays for `__reduce__`) read best spelled out.
#![allow(clippy::type_complexity)]
#![deny(missing_docs)]

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;

mod args;
mod batch_hull;
mod constrained_zonotope;
mod convert;
mod errors;
mod exact_region;
mod exceptions;
mod filter;
mod fusion;
mod getters;
mod localization;
mod planar;
mod pose_slam;
mod sets;
mod slam;
mod team_pose;
mod ttc;

/// This module, kept at initialisation so that `__reduce__` can name its restore functions
/// without importing anything.
static MODULE: PyOnceLock<Py<PyModule>> = PyOnceLock::new();

/// The attribute `name` of `smest._core` (a restore function for pickling).
pub(crate) fn module_attr<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    match MODULE.get(py) {
        Some(m) => m.bind(py).getattr(name),
        None => Err(exceptions::InternalError::new_err(
            py,
            "smest._core is not initialised",
        )),
    }
}

/// The compiled core of smest (see the `smest` package for the documented public API).
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    exceptions::register(m)?;
    m.add_class::<sets::PyBox>()?;
    m.add_class::<sets::PyParallelotope>()?;
    m.add_class::<sets::PyZonotope>()?;
    m.add_class::<constrained_zonotope::PyConstrainedZonotope>()?;
    m.add_class::<sets::PyStrip>()?;
    m.add_class::<filter::PyLinearSetFilter>()?;
    m.add_function(wrap_pyfunction!(sets::sum_parallelograms, m)?)?;
    m.add_function(wrap_pyfunction!(sets::_restore_box, m)?)?;
    m.add_function(wrap_pyfunction!(sets::_restore_parallelotope, m)?)?;
    m.add_function(wrap_pyfunction!(filter::_restore_filter, m)?)?;
    batch_hull::register(m)?;
    localization::register(m)?;
    exact_region::register(m)?;
    slam::register(m)?;
    pose_slam::register(m)?;
    team_pose::register(m)?;
    fusion::register(m)?;
    ttc::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    let _ = MODULE.set(m.py(), m.clone().unbind());
    Ok(())
}
