//! `smest._core`: the Python bindings of smest-core. Thin: convert and validate arguments,
//! call the core (releasing the interpreter for long calls), map errors to the exception
//! classes of `smest._errors`. No algorithm lives here.

// pyo3 return types (tuples of bound numpy arrays for `__reduce__`) read best spelled out.
#![allow(clippy::type_complexity)]

use pyo3::prelude::*;

mod batch;
mod convert;
mod errors;
mod filter;
mod fusion;
mod localization;
mod pose_slam;
mod sets;
mod slam;
mod ttc;

/// The compiled core of smest (see the `smest` package for the documented public API).
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<sets::PyBox>()?;
    m.add_class::<sets::PyParallelotope>()?;
    m.add_class::<sets::PyZonotope>()?;
    m.add_class::<sets::PyStrip>()?;
    m.add_class::<filter::PyLinearSetFilter>()?;
    m.add_function(wrap_pyfunction!(sets::sum_parallelograms, m)?)?;
    m.add_function(wrap_pyfunction!(sets::_restore_box, m)?)?;
    m.add_function(wrap_pyfunction!(sets::_restore_parallelotope, m)?)?;
    m.add_function(wrap_pyfunction!(filter::_restore_filter, m)?)?;
    batch::register(m)?;
    localization::register(m)?;
    slam::register(m)?;
    pose_slam::register(m)?;
    fusion::register(m)?;
    ttc::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
