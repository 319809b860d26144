//! What the SLAM classes (`Slam`, `PoseSlam`) share: a filter kept over boxes or over
//! parallelograms (their `shape`), and the conversion of its planar sets to and from the
//! Python set classes.

use pyo3::prelude::*;
use smest_core::slam::SlamSet;
use smest_core::{Box2, Parallelogram};

use crate::errors::guarded;
use crate::sets::PyBox;

/// Conversion of the planar SLAM sets to and from the Python set classes.
pub(crate) trait PySet: SlamSet {
    fn to_py(&self, py: Python<'_>) -> PyResult<Py<PyAny>>;
    fn from_py(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self>;
}

/// A planar Parallelotope or Box argument as a parallelogram (exact, strip form kept).
pub(crate) fn planar(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<Parallelogram> {
    let p = crate::sets::as_parallelotope(py, obj, what)?;
    crate::sets::check_dim(py, p.dim(), 2, what)?;
    guarded(py, || Parallelogram::try_from(&p))
}

impl PySet for Box2 {
    fn to_py(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        Ok(Py::new(py, crate::sets::box2_out(self))?.into_any())
    }
    fn from_py(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self> {
        if let Ok(b) = obj.cast::<PyBox>() {
            let b = &b.get().inner;
            crate::sets::check_dim(py, b.dim(), 2, what)?;
            return guarded(py, || Box2::try_from(b));
        }
        Ok(planar(py, obj, what)?.bounding_box())
    }
}

impl PySet for Parallelogram {
    fn to_py(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        Ok(Py::new(py, crate::sets::parallelogram_out(self))?.into_any())
    }
    fn from_py(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self> {
        planar(py, obj, what)
    }
}

/// One value of either shape: `B` kept with boxes, `P` with parallelograms.
#[derive(Clone)]
pub(crate) enum ByShape<B, P> {
    /// shape="box".
    Box(B),
    /// shape="parallelotope".
    Par(P),
}

impl<B, P> ByShape<B, P> {
    /// "box" or "parallelotope".
    pub(crate) fn shape(&self) -> &'static str {
        match self {
            ByShape::Box(_) => "box",
            ByShape::Par(_) => "parallelotope",
        }
    }
}

/// `$body` with `$s` bound to the value of a [`ByShape`], whichever its shape.
macro_rules! dispatch {
    ($inner:expr, $s:ident => $body:expr) => {
        match $inner {
            $crate::planar::ByShape::Box($s) => $body,
            $crate::planar::ByShape::Par($s) => $body,
        }
    };
}
pub(crate) use dispatch;

/// The [`ByShape`] built by `$body` with the type `$S` set to the set of `$shape` (`Box2` or
/// `Parallelogram`); a zonotope returns the core's "unsupported by `$class`" error.
macro_rules! by_shape {
    ($py:expr, $shape:expr, $class:literal, $S:ident => $body:expr) => {
        match $shape {
            smest_core::Shape::Box => {
                type $S = smest_core::Box2;
                $crate::planar::ByShape::Box($body)
            }
            smest_core::Shape::Parallelotope => {
                type $S = smest_core::Parallelogram;
                $crate::planar::ByShape::Par($body)
            }
            s @ (smest_core::Shape::Zonotope | smest_core::Shape::ConstrainedZonotope) => {
                return Err($crate::errors::to_py($py, s.unsupported($class)))
            }
        }
    };
}
pub(crate) use by_shape;
