//! What the SLAM classes (`Slam`, `PoseSlam`) share: a filter kept over boxes or over
//! parallelograms (their `shape`), and the conversion of its planar sets to and from the
//! Python set classes.

use numpy::ndarray::{Array1, Array2};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use smest_core::slam::{HeadingInterval, SlamSet};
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

/// Per-row bounding boxes and areas of planar sets, and optionally heading intervals: the
/// arrays a whole-log `run` returns.
pub(crate) struct SetRows {
    lower: Array2<f64>,
    upper: Array2<f64>,
    area: Array1<f64>,
    heading: Option<(Array1<f64>, Array1<f64>)>,
}

impl SetRows {
    /// `k` rows; a row never set keeps the bounds `bound` (`[bound.0, bound.1]` per
    /// coordinate), the area `area` and (with `heading`) the heading `[NaN, NaN]`.
    pub(crate) fn new(k: usize, bound: (f64, f64), area: f64, heading: bool) -> Self {
        let h = || Array1::from_elem(k, f64::NAN);
        SetRows {
            lower: Array2::from_elem((k, 2), bound.0),
            upper: Array2::from_elem((k, 2), bound.1),
            area: Array1::from_elem(k, area),
            heading: heading.then(|| (h(), h())),
        }
    }

    /// Row `i`: the bounding box and area of `s`, and the heading `h` (when kept).
    pub(crate) fn set<S: SlamSet>(&mut self, i: usize, s: &S, h: Option<HeadingInterval>) {
        let bb = s.bounding_box();
        let (l, u) = (bb.lower(), bb.upper());
        self.lower[(i, 0)] = l.x;
        self.lower[(i, 1)] = l.y;
        self.upper[(i, 0)] = u.x;
        self.upper[(i, 1)] = u.y;
        self.area[i] = s.area();
        if let (Some((lo, hi)), Some(h)) = (self.heading.as_mut(), h) {
            lo[i] = h.lower();
            hi[i] = h.upper();
        }
    }

    /// `{prefix}_lower`, `{prefix}_upper`, `{prefix}_area` (and `heading_lower`,
    /// `heading_upper`) into `d`.
    pub(crate) fn put(self, py: Python<'_>, d: &Bound<'_, PyDict>, prefix: &str) -> PyResult<()> {
        d.set_item(
            format!("{prefix}_lower"),
            PyArray2::from_owned_array(py, self.lower),
        )?;
        d.set_item(
            format!("{prefix}_upper"),
            PyArray2::from_owned_array(py, self.upper),
        )?;
        d.set_item(
            format!("{prefix}_area"),
            PyArray1::from_owned_array(py, self.area),
        )?;
        if let Some((lo, hi)) = self.heading {
            d.set_item("heading_lower", PyArray1::from_owned_array(py, lo))?;
            d.set_item("heading_upper", PyArray1::from_owned_array(py, hi))?;
        }
        Ok(())
    }
}

/// The six odometry arguments of `predict` (forward, lateral, turn and their bounds).
pub(crate) fn odometry_args(args: [(&Bound<'_, PyAny>, &str); 6]) -> PyResult<[f64; 6]> {
    let mut out = [0.0; 6];
    for (o, (a, what)) in out.iter_mut().zip(args) {
        *o = crate::args::number(a, what)?;
    }
    Ok(out)
}
