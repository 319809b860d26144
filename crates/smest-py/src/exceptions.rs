//! The exception hierarchy of smest, declared here and registered in `smest._core` (the
//! `smest` package only re-exports it):
//!
//! ```text
//! SmestError(Exception)
//! ├── InvalidInputError(SmestError, ValueError)
//! │   ├── ShapeError, NonFiniteError, NegativeBoundError, SingularMatrixError
//! ├── EmptySetError (.measurement, .step)
//! │   └── MapInconsistencyError (.features, .axis, .gap)
//! ├── NumericalOverflowError(SmestError, ArithmeticError)
//! ├── SolverError
//! └── InternalError
//! ```
//!
//! The classes with Rust state (`SmestError`, `EmptySetError`, `MapInconsistencyError`) are
//! `#[pyclass(extends = ...)]`. A pyclass has one base, so the classes that are also a
//! `ValueError` / `ArithmeticError` (and their subclasses) are built once per interpreter by
//! `type(name, bases, namespace)` from the table in [`derived_exceptions!`]; each has a Rust
//! marker type, so every raise names its class in Rust and a typo does not compile.

use pyo3::exceptions::{PyArithmeticError, PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// Base class of every error raised by smest.
#[pyclass(extends = PyException, subclass, module = "smest._core", name = "SmestError")]
pub struct SmestError;

#[pymethods]
impl SmestError {
    #[new]
    #[pyo3(signature = (*_args))]
    fn new(_args: &Bound<'_, PyTuple>) -> Self {
        SmestError
    }
}

/// The intersection is empty: the data contradict the noise bounds or the model.
///
/// Attributes:
///     measurement: index of the scalar measurement (strip) that emptied the set, or None.
///     step: index of the filter step at which it happened, or None.
#[pyclass(extends = SmestError, subclass, module = "smest._core", name = "EmptySetError")]
pub struct EmptySetError {
    /// Index of the scalar measurement (strip) that emptied the set, or None.
    #[pyo3(get, set)]
    measurement: Option<usize>,
    /// Index of the filter step at which it happened, or None.
    #[pyo3(get, set)]
    step: Option<usize>,
}

#[pymethods]
impl EmptySetError {
    #[new]
    #[pyo3(signature = (message, measurement=None, step=None))]
    fn new(
        message: &Bound<'_, PyAny>,
        measurement: Option<usize>,
        step: Option<usize>,
    ) -> PyClassInitializer<Self> {
        let _ = message; // stored as `args` by `__init__`
        PyClassInitializer::from(SmestError).add_subclass(EmptySetError { measurement, step })
    }

    #[pyo3(signature = (message, measurement=None, step=None))]
    fn __init__(
        slf: &Bound<'_, Self>,
        message: Bound<'_, PyAny>,
        measurement: Option<usize>,
        step: Option<usize>,
    ) -> PyResult<()> {
        let _ = (measurement, step); // stored by `__new__`
        slf.setattr("args", (message,))
    }

    /// Pickling keeps the attributes (multiprocessing).
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyType>, (String, Option<usize>, Option<usize>))> {
        let me = slf.borrow();
        Ok((
            slf.get_type(),
            (slf.str()?.to_string(), me.measurement, me.step),
        ))
    }
}

/// Two maps (or a chain of maps) cannot both contain the truth up to a translation.
///
/// Attributes:
///     features: the feature pair ``(j, k)``, ``j < k``, whose offset bounds contradict.
///     axis: 0 (x) or 1 (y).
///     gap: by how much the offset bounds contradict (map units, > 0).
#[pyclass(
    extends = EmptySetError,
    subclass,
    module = "smest._core",
    name = "MapInconsistencyError"
)]
pub struct MapInconsistencyError {
    /// The feature pair (j, k), j < k, whose offset bounds contradict.
    #[pyo3(get)]
    features: (usize, usize),
    /// 0 (x) or 1 (y).
    #[pyo3(get)]
    axis: usize,
    /// By how much the offset bounds contradict (map units, > 0).
    #[pyo3(get)]
    gap: f64,
}

#[pymethods]
impl MapInconsistencyError {
    #[new]
    fn new(
        message: &Bound<'_, PyAny>,
        features: (usize, usize),
        axis: usize,
        gap: f64,
    ) -> PyClassInitializer<Self> {
        let _ = message; // stored as `args` by `__init__`
        PyClassInitializer::from(SmestError)
            .add_subclass(EmptySetError {
                measurement: None,
                step: None,
            })
            .add_subclass(MapInconsistencyError {
                features,
                axis,
                gap,
            })
    }

    fn __init__(
        slf: &Bound<'_, Self>,
        message: Bound<'_, PyAny>,
        features: (usize, usize),
        axis: usize,
        gap: f64,
    ) -> PyResult<()> {
        let _ = (features, axis, gap); // stored by `__new__`
        slf.setattr("args", (message,))
    }

    /// Pickling keeps the attributes (multiprocessing).
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyType>, (String, (usize, usize), usize, f64))> {
        let me = slf.borrow();
        Ok((
            slf.get_type(),
            (slf.str()?.to_string(), me.features, me.axis, me.gap),
        ))
    }
}

impl MapInconsistencyError {
    /// The Python exception for the core's map inconsistency (SPEC 6.2).
    pub fn new_err(message: String, features: (usize, usize), axis: usize, gap: f64) -> PyErr {
        PyErr::new::<MapInconsistencyError, _>((message, features, axis, gap))
    }
}

impl EmptySetError {
    /// The Python exception for an empty set, naming the measurement and step when known.
    pub fn new_err(message: String, measurement: Option<usize>, step: Option<usize>) -> PyErr {
        PyErr::new::<EmptySetError, _>((message, measurement, step))
    }
}

/// A class that can be a base of a derived exception class.
trait Base {
    fn class(py: Python<'_>) -> PyResult<Bound<'_, PyType>>;
}

impl Base for SmestError {
    fn class(py: Python<'_>) -> PyResult<Bound<'_, PyType>> {
        Ok(py.get_type::<SmestError>())
    }
}

impl Base for PyValueError {
    fn class(py: Python<'_>) -> PyResult<Bound<'_, PyType>> {
        Ok(py.get_type::<PyValueError>())
    }
}

impl Base for PyArithmeticError {
    fn class(py: Python<'_>) -> PyResult<Bound<'_, PyType>> {
        Ok(py.get_type::<PyArithmeticError>())
    }
}

/// `type(name, bases, {"__doc__": doc, "__module__": "smest._core"})`.
fn derive<'py>(
    py: Python<'py>,
    name: &str,
    doc: &str,
    bases: Vec<Bound<'py, PyType>>,
) -> PyResult<Py<PyType>> {
    let doc: Vec<&str> = doc
        .lines()
        .map(|l| l.strip_prefix(' ').unwrap_or(l))
        .collect();
    let namespace = PyDict::new(py);
    namespace.set_item("__doc__", doc.join("\n").trim())?;
    namespace.set_item("__module__", "smest._core")?;
    let cls = py
        .get_type::<PyType>()
        .call1((name, PyTuple::new(py, bases)?, namespace))?;
    Ok(cls.cast_into::<PyType>()?.unbind())
}

/// The exception classes built by `type(...)`: a marker type each, with `new_err`.
macro_rules! derived_exceptions {
    ($($(#[doc = $doc:literal])* $name:ident($($base:ty),+);)*) => {
        $(
            $(#[doc = $doc])*
            pub struct $name;

            impl $name {
                /// The class (built on first use, once per interpreter).
                pub fn class(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
                    static CLASS: PyOnceLock<Py<PyType>> = PyOnceLock::new();
                    CLASS
                        .get_or_try_init(py, || {
                            let bases = vec![$(<$base as Base>::class(py)?),+];
                            derive(py, stringify!($name), concat!($($doc, "\n"),*), bases)
                        })
                        .map(|c| c.bind(py))
                }

                /// The exception with `message`.
                pub fn new_err(py: Python<'_>, message: impl Into<String>) -> PyErr {
                    match Self::class(py) {
                        Ok(c) => PyErr::from_type(c.clone(), message.into()),
                        Err(e) => e,
                    }
                }
            }

            impl Base for $name {
                fn class(py: Python<'_>) -> PyResult<Bound<'_, PyType>> {
                    $name::class(py).cloned()
                }
            }
        )*

        fn add_derived(m: &Bound<'_, PyModule>) -> PyResult<()> {
            $(m.add(stringify!($name), $name::class(m.py())?)?;)*
            Ok(())
        }
    };
}

derived_exceptions! {
    /// An argument is invalid; the message names the argument.
    InvalidInputError(SmestError, PyValueError);
    /// An argument has the wrong shape, length or dimension, is not numeric, or is not one of
    /// the accepted options (e.g. an unknown ``shape`` string).
    ShapeError(InvalidInputError);
    /// An argument holds NaN or an infinite value.
    NonFiniteError(InvalidInputError);
    /// A bound or half-width is negative (or a lower bound exceeds an upper bound).
    NegativeBoundError(InvalidInputError);
    /// A matrix that must be nonsingular is singular (e.g. a degenerate shape to tighten).
    SingularMatrixError(InvalidInputError);
    /// A result would overflow double precision (inputs of extreme magnitude).
    NumericalOverflowError(SmestError, PyArithmeticError);
    /// An LP solver returned a status other than solved.
    SolverError(SmestError);
    /// A bug in smest (a Rust panic caught at the boundary). Please report it.
    InternalError(SmestError);
}

/// Adds every exception class to `smest._core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<SmestError>()?;
    m.add_class::<EmptySetError>()?;
    m.add_class::<MapInconsistencyError>()?;
    add_derived(m)
}
