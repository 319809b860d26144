//! Python classes for the sets: Box, Parallelotope, Zonotope, Strip.

use numpy::PyArray1;
use pyo3::prelude::*;
use smest_core::nalgebra::{DMatrix, DVector};
use smest_core::{
    IntervalBox as CoreBox, Parallelotope as CoreParallelotope, Strip as CoreStrip,
    Zonotope as CoreZonotope,
};

use crate::args::{flag, number, Matrix, Points, Vector};
use crate::convert::{mat_out, reduce_by, rows_out, vec_out, Array1Out, Array2Out, Reduced};
use crate::errors::{detached, guarded, or_none};
use crate::exceptions::{NegativeBoundError, ShapeError};
use crate::getters::pymethods_with_getters;

/// `contains` for one point (bool) or k points (bool array).
pub(crate) fn contains_any(
    py: Python<'_>,
    x: &Points<'_>,
    n: usize,
    f: impl Fn(&DVector<f64>) -> bool + Sync,
) -> PyResult<Py<PyAny>> {
    let (pts, single) = x.get("points", n)?;
    let inside: Vec<bool> = detached(py, || Ok(pts.iter().map(&f).collect()))?;
    if single {
        Ok(inside[0].into_pyobject(py)?.to_owned().into_any().unbind())
    } else {
        Ok(PyArray1::from_vec(py, inside).into_any().unbind())
    }
}

/// The core sets behind the Python set classes: what the shared methods need.
trait CoreSet: Sync {
    fn dim(&self) -> usize;
    fn contains(&self, x: &DVector<f64>) -> bool;
}

/// The core sets with a center and a bounding box.
trait CoreBounded: CoreSet {
    fn center(&self) -> &DVector<f64>;
    /// The minimum box containing the set (Lemma 6.1 for a parallelotope; exact).
    fn hull(&self) -> CoreBox;
}

macro_rules! core_set {
    ($t:ty) => {
        impl CoreSet for $t {
            fn dim(&self) -> usize {
                <$t>::dim(self)
            }
            fn contains(&self, x: &DVector<f64>) -> bool {
                <$t>::contains(self, x)
            }
        }
    };
    ($t:ty, hull = |$s:ident| $hull:expr) => {
        core_set!($t);
        impl CoreBounded for $t {
            fn center(&self) -> &DVector<f64> {
                <$t>::center(self)
            }
            fn hull(&self) -> CoreBox {
                let $s = self;
                $hull
            }
        }
    };
}

core_set!(CoreBox, hull = |b| b.clone());
core_set!(CoreParallelotope, hull = |p| p.bounding_box());
core_set!(CoreZonotope, hull = |z| z.bounding_box());
core_set!(CoreStrip);

/// The `#[pymethods]` block of a set class: the methods every set shares (`membership`:
/// `dim`, `contains`; `set`: also `center`, `lower`, `upper`, `bounding_box`; `closed`: also
/// `vertices`, `time_update`, `intersect_strip` and `linear_map`, documented by the class),
/// then the class's own getters (as in [`pymethods_with_getters`]) and methods.
macro_rules! set_class {
    (membership $class:ident; getters { $($getters:tt)* } $($own:tt)*) => {
        pymethods_with_getters! {
            $class;
            getters {
                /// Dimension n.
                dim(s) -> usize { CoreSet::dim(&s.inner) }
                $($getters)*
            }
            /// contains(points): whether a point (n,) is in the set, or which of k points
            /// (k, n) are (a bool array); up to a few ulps. Cost: see the class.
            fn contains(&self, py: Python<'_>, points: Points<'_>) -> PyResult<Py<PyAny>> {
                contains_any(py, &points, CoreSet::dim(&self.inner), |x| {
                    CoreSet::contains(&self.inner, x)
                })
            }
            $($own)*
        }
    };
    (set $class:ident; getters { $($getters:tt)* } $($own:tt)*) => {
        set_class! {
            membership $class;
            getters {
                /// Center c (the nominal estimate), shape (n,).
                center(s, py: 'py) -> Array1Out<'py> { vec_out(py, CoreBounded::center(&s.inner)) }
                /// Lower corner of the bounding box (Lemma 6.1), shape (n,).
                lower(s, py: 'py) -> Array1Out<'py> { vec_out(py, &s.inner.hull().lower()) }
                /// Upper corner of the bounding box (Lemma 6.1), shape (n,).
                upper(s, py: 'py) -> Array1Out<'py> { vec_out(py, &s.inner.hull().upper()) }
                $($getters)*
            }
            /// bounding_box(): the minimum box containing the set (Lemma 6.1; exact).
            fn bounding_box(&self) -> PyBox {
                PyBox {
                    inner: self.inner.hull(),
                }
            }
            $($own)*
        }
    };
    (closed $class:ident;
     $(#[$vertices:meta])* vertices;
     $(#[$time_update:meta])* time_update;
     $(#[$intersect_strip:meta])* intersect_strip;
     $(#[$linear_map:meta])* linear_map;
     getters { $($getters:tt)* }
     $($own:tt)*) => {
        set_class! {
            set $class;
            getters { $($getters)* }
            $(#[$vertices])*
            fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
                let v = detached(py, || self.inner.vertices())?;
                Ok(rows_out(py, &v, self.inner.dim()))
            }
            $(#[$time_update])*
            #[pyo3(signature = (A, drift=None, noise=None))]
            #[allow(non_snake_case)]
            fn time_update(
                &self,
                py: Python<'_>,
                A: Matrix<'_>,
                drift: Option<Vector<'_>>,
                noise: Option<Matrix<'_>>,
            ) -> PyResult<Self> {
                let n = self.inner.dim();
                let a = A.get("A", Some(n), Some(n))?;
                let d = drift_arg(drift, n)?;
                let w = match noise {
                    Some(w) => w.get("noise", Some(n), None)?,
                    None => DMatrix::zeros(n, 0),
                };
                let id = DMatrix::identity(n, n);
                guarded(py, || self.inner.time_update(&a, &id, &d, &w)).map(|inner| Self { inner })
            }
            $(#[$intersect_strip])*
            #[pyo3(signature = (strip, raise_on_empty=None))]
            fn intersect_strip(
                &self,
                py: Python<'_>,
                strip: &Bound<'_, PyAny>,
                raise_on_empty: Option<&Bound<'_, PyAny>>,
            ) -> PyResult<Option<Self>> {
                let strip = strip_arg(py, strip)?;
                let raise_on_empty = flag(raise_on_empty, "raise_on_empty", true)?;
                check_dim(py, strip.inner.dim(), self.inner.dim(), "strip")?;
                Ok(or_none(py, raise_on_empty, || {
                    self.inner.intersect_strip(&strip.inner)
                })?
                .map(|inner| Self { inner }))
            }
            $(#[$linear_map])*
            #[pyo3(signature = (A, drift=None))]
            #[allow(non_snake_case)]
            fn linear_map(
                &self,
                py: Python<'_>,
                A: Matrix<'_>,
                drift: Option<Vector<'_>>,
            ) -> PyResult<PyParallelotope> {
                let n = self.inner.dim();
                let a = A.get("A", Some(n), Some(n))?;
                let d = drift_arg(drift, n)?;
                guarded(py, || self.inner.linear_map(&a, &d)).map(|inner| PyParallelotope { inner })
            }
            $($own)*
        }
    };
}

/// A set needs at least one dimension: `what` is the argument that gives it.
fn check_nonempty(py: Python<'_>, v: &DVector<f64>, what: &str, set: &str) -> PyResult<()> {
    if v.is_empty() {
        Err(ShapeError::new_err(
            py,
            format!("{what}: a {set} needs at least one dimension"),
        ))
    } else {
        Ok(())
    }
}

fn drift_arg(drift: Option<Vector<'_>>, n: usize) -> PyResult<DVector<f64>> {
    match drift {
        Some(d) => d.get("drift", Some(n)),
        None => Ok(DVector::zeros(n)),
    }
}

/// Box(lower, upper): the axis-aligned box (orthotope) B(c, b) = [lower, upper].
///
/// Guarantees: every operation returns a box containing the exact result; the box kernels
/// (Proposition 2.1, Theorem 2.6 box variant, intersection) are exact up to outward rounding.
/// Zero widths are legal (a point is a box).
#[pyclass(module = "smest._core", name = "Box", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyBox {
    pub inner: CoreBox,
}

set_class! {
    closed PyBox;
    /// vertices(): the 2^n corners, shape (2^n, n), Gray-code order (n <= 16).
    vertices;
    /// time_update(A, drift=None, noise=None): Proposition 2.1, the minimum box containing
    /// A X + drift + W B_inf with W = noise (n x q, e.g. G diag(eps_w)). Exact. O(n (n + q)).
    time_update;
    /// intersect_strip(strip, raise_on_empty=True): Theorem 2.6 (box variant), the minimum box
    /// containing B ∩ S (exact). Empty: EmptySetError, or None if raise_on_empty is False.
    intersect_strip;
    /// linear_map(A, drift=None): the parallelotope A X + drift (exact).
    linear_map;
    getters {
        /// Half-widths b, shape (n,).
        half_widths(s, py: 'py) -> Array1Out<'py> { vec_out(py, s.inner.half_widths()) }
        /// Volume 2^n prod(b).
        volume(s) -> f64 { s.inner.volume() }
    }

    #[new]
    fn new(py: Python<'_>, lower: Vector<'_>, upper: Vector<'_>) -> PyResult<Self> {
        let lo = lower.get("lower", None)?;
        let up = upper.get("upper", Some(lo.len()))?;
        check_nonempty(py, &lo, "lower", "box")?;
        guarded(py, || CoreBox::new(lo, up)).map(|inner| PyBox { inner })
    }

    /// Box.from_center(center, half_widths): B(center, half_widths), half_widths >= 0.
    #[staticmethod]
    fn from_center(py: Python<'_>, center: Vector<'_>, half_widths: Vector<'_>) -> PyResult<Self> {
        let c = center.get("center", None)?;
        let b = half_widths.get("half_widths", Some(c.len()))?;
        check_nonempty(py, &c, "center", "box")?;
        guarded(py, || CoreBox::from_center(c, b)).map(|inner| PyBox { inner })
    }


    /// This box as the parallelotope P(diag(b), c) (exact).
    fn to_parallelotope(&self) -> PyParallelotope {
        PyParallelotope {
            inner: self.inner.to_parallelotope(),
        }
    }

    /// intersect(other, raise_on_empty=True): the exact intersection with another box.
    #[pyo3(signature = (other, raise_on_empty=None))]
    fn intersect(
        &self,
        py: Python<'_>,
        other: &Bound<'_, PyAny>,
        raise_on_empty: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Option<Self>> {
        let other = box_arg(py, other, "other")?;
        let raise_on_empty = flag(raise_on_empty, "raise_on_empty", true)?;
        check_dim(py, other.inner.dim(), self.inner.dim(), "other")?;
        Ok(
            or_none(py, raise_on_empty, || self.inner.intersect(&other.inner))?
                .map(|inner| PyBox { inner }),
        )
    }

    /// minkowski_sum(other): the Minkowski sum of two boxes (exact: a box).
    fn minkowski_sum(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        let other = box_arg(py, other, "other")?;
        check_dim(py, other.inner.dim(), self.inner.dim(), "other")?;
        guarded(py, || self.inner.minkowski_sum(&other.inner)).map(|inner| PyBox { inner })
    }

    fn __repr__(&self) -> String {
        format!(
            "Box(lower={:?}, upper={:?})",
            self.inner.lower().as_slice(),
            self.inner.upper().as_slice()
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> Reduced<'py, (Array1Out<'py>, Array1Out<'py>)> {
        let b = &self.inner;
        reduce_by(py, "_restore_box", (vec_out(py, b.center()), vec_out(py, b.half_widths())))
    }
}

fn strip_arg(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<PyStrip> {
    obj.cast::<PyStrip>()
        .map(|s| s.get().clone())
        .map_err(|_| ShapeError::new_err(py, "strip: expected a Strip"))
}

fn box_arg(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<PyBox> {
    obj.cast::<PyBox>()
        .map(|b| b.get().clone())
        .map_err(|_| ShapeError::new_err(py, format!("{what}: expected a Box")))
}

pub fn check_dim(py: Python<'_>, got: usize, expected: usize, what: &str) -> PyResult<()> {
    if got == expected {
        Ok(())
    } else {
        Err(ShapeError::new_err(
            py,
            format!("{what}: expected dimension {expected}, got {got}"),
        ))
    }
}

/// Parallelotope(center, generators): P(T, c) = { c + T a : |a|_inf <= 1 }, T square with the
/// generators as columns. A singular T (a degenerate set, e.g. a known start) is legal.
///
/// Guarantees: every operation returns a parallelotope containing the exact result. Theorem
/// 2.5 and 2.6 steps are the minimum-volume choice among their n + 1 candidates; Theorem 3.1
/// (planar sums) is the exact optimum. The strip form (rows of T^-1) is carried and updated in
/// O(n^2) per step.
#[pyclass(module = "smest._core", name = "Parallelotope", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyParallelotope {
    pub inner: CoreParallelotope,
}

set_class! {
    closed PyParallelotope;
    /// vertices(): the 2^n vertices c + T s, shape (2^n, n) (n <= 16).
    vertices;
    /// time_update(A, drift=None, noise=None): (2.20), a parallelotope containing
    /// A P + drift + W B_inf (W = noise, n x q): Theorem 2.5 absorption of each column of W,
    /// or the optimal Theorem 3.1 in the plane with q <= 2. O(n^3 + q n^2).
    time_update;
    /// intersect_strip(strip, raise_on_empty=True): Theorem 2.6, the minimum-volume
    /// parallelotope among n + 1 candidates containing P ∩ S. O(n^2).
    /// Empty: EmptySetError, or None if raise_on_empty is False.
    intersect_strip;
    /// linear_map(A, drift=None): A P + drift = P(A T, A c + drift) (exact).
    linear_map;
    getters {
        /// Generator matrix T, shape (n, n), columns are generators.
        generators(s, py: 'py) -> Array2Out<'py> { mat_out(py, s.inner.generators()) }
        /// Volume 2^n |det T|.
        volume(s) -> f64 { s.inner.volume() }
        /// Whether T is singular (zero volume, no strip form).
        is_degenerate(s) -> bool { s.inner.is_degenerate() }
    }

    #[new]
    fn new(py: Python<'_>, center: Vector<'_>, generators: Matrix<'_>) -> PyResult<Self> {
        let c = center.get("center", None)?;
        check_nonempty(py, &c, "center", "parallelotope")?;
        let t = generators.get("generators", Some(c.len()), Some(c.len()))?;
        guarded(py, || CoreParallelotope::new(c, t)).map(|inner| PyParallelotope { inner })
    }

    /// Parallelotope.from_box(box): the box as P(diag(b), c) (exact).
    #[staticmethod]
    fn from_box(py: Python<'_>, b: &Bound<'_, PyAny>) -> PyResult<Self> {
        let b = box_arg(py, b, "b")?;
        Ok(PyParallelotope {
            inner: b.inner.to_parallelotope(),
        })
    }


    /// strip_form(): (P, s) with P = T^-1 (rows p_i) and s = P c, so that the set is
    /// { x : |p_i x - s_i| <= 1 } (2.16); None for a degenerate set.
    fn strip_form<'py>(
        &self,
        py: Python<'py>,
    ) -> Option<(Bound<'py, numpy::PyArray2<f64>>, Bound<'py, PyArray1<f64>>)> {
        self.inner
            .strip_form()
            .map(|(p, s)| (mat_out(py, &p), vec_out(py, &s)))
    }

    /// strips(): n strips whose intersection contains the set (exactly the set when it is not
    /// degenerate).
    fn strips(&self) -> Vec<PyStrip> {
        self.inner
            .enclosing_strips()
            .into_iter()
            .map(|inner| PyStrip { inner })
            .collect()
    }

    /// absorb(segment): Theorem 2.5, the minimum-volume parallelotope among the n + 1 built
    /// from n of the n + 1 directions, containing P + seg(t). O(n^2).
    fn absorb(&self, py: Python<'_>, segment: Vector<'_>) -> PyResult<Self> {
        let t = segment.get("segment", Some(self.inner.dim()))?;
        guarded(py, || self.inner.absorb(&t)).map(|inner| PyParallelotope { inner })
    }

    /// intersect(other, raise_on_empty=True): a parallelotope containing P ∩ Q (Q a
    /// Parallelotope or a Box), by Theorem 2.6 with each of Q's strips. O(n^3).
    #[pyo3(signature = (other, raise_on_empty=None))]
    fn intersect(
        &self,
        py: Python<'_>,
        other: &Bound<'_, PyAny>,
        raise_on_empty: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Option<Self>> {
        let raise_on_empty = flag(raise_on_empty, "raise_on_empty", true)?;
        let q = as_parallelotope(py, other, "other")?;
        check_dim(py, q.dim(), self.inner.dim(), "other")?;
        Ok(or_none(py, raise_on_empty, || self.inner.intersect(&q))?
            .map(|inner| PyParallelotope { inner }))
    }

    /// tighten(points): Proposition 3.1, the fixed-shape tightening P_T{X} (3.22): the smallest
    /// parallelotope with P's strip directions containing the points X (k, n).
    fn tighten(&self, py: Python<'_>, points: Points<'_>) -> PyResult<Self> {
        let (pts, _) = points.get("points", self.inner.dim())?;
        guarded(py, || self.inner.tighten(&pts)).map(|inner| PyParallelotope { inner })
    }

    /// minkowski_sum(other): a parallelotope containing P + Q (Q a Parallelotope or Box):
    /// Theorem 3.1 (optimal) in the plane, Theorem 2.5 absorption otherwise.
    fn minkowski_sum(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        let q = as_parallelotope(py, other, "other")?;
        check_dim(py, q.dim(), self.inner.dim(), "other")?;
        guarded(py, || self.inner.minkowski_sum(&q)).map(|inner| PyParallelotope { inner })
    }

    fn __repr__(&self) -> String {
        format!(
            "Parallelotope(center={:?}, dim={}, volume={:e})",
            self.inner.center().as_slice(),
            self.inner.dim(),
            self.inner.volume()
        )
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> Reduced<'py, (Array1Out<'py>, Array2Out<'py>, Option<Array2Out<'py>>)> {
        let p = &self.inner;
        let strips = p.carried_strip_form().map(|t| mat_out(py, t));
        let args = (vec_out(py, p.center()), mat_out(py, p.generators()), strips);
        reduce_by(py, "_restore_parallelotope", args)
    }
}

/// A Parallelotope or a Box argument, as a parallelotope.
pub fn as_parallelotope(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<CoreParallelotope> {
    if let Ok(p) = obj.cast::<PyParallelotope>() {
        return Ok(p.get().inner.clone());
    }
    if let Ok(b) = obj.cast::<PyBox>() {
        return Ok(b.get().inner.to_parallelotope());
    }
    Err(ShapeError::new_err(
        py,
        format!("{what}: expected a Parallelotope or a Box"),
    ))
}

/// Zonotope(center, generators): Z(G, c) = { c + G a : |a|_inf <= 1 }, G of shape (n, m)
/// (a parpolygon in the plane).
#[pyclass(module = "smest._core", name = "Zonotope", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyZonotope {
    pub inner: CoreZonotope,
}

set_class! {
    set PyZonotope;
    getters {
        /// Generators G, shape (n, m).
        generators(s, py: 'py) -> Array2Out<'py> { mat_out(py, s.inner.generators()) }
        /// Volume, 2^n times the sum over n-subsets S of |det G_S| (exact; limited to 10^6 subsets).
        volume(s, py: 'py) -> PyResult<f64> { detached(py, || s.inner.volume()) }
    }
    #[new]
    fn new(py: Python<'_>, center: Vector<'_>, generators: Matrix<'_>) -> PyResult<Self> {
        let c = center.get("center", None)?;
        check_nonempty(py, &c, "center", "zonotope")?;
        let g = generators.get("generators", Some(c.len()), None)?;
        guarded(py, || CoreZonotope::new(c, g)).map(|inner| PyZonotope { inner })
    }
    /// vertices(): the polygon's vertices counter-clockwise, shape (k, 2) (plane only).
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let v = guarded(py, || self.inner.vertices())?;
        Ok(rows_out(py, &v, self.inner.dim()))
    }
    /// to_parallelotope(): Theorem 2.5 applied sequentially (parpolygon -> parallelotope);
    /// contains Z. O(m n^2).
    fn to_parallelotope(&self, py: Python<'_>) -> PyResult<PyParallelotope> {
        guarded(py, || self.inner.to_parallelotope()).map(|inner| PyParallelotope { inner })
    }
    fn __repr__(&self) -> String {
        format!(
            "Zonotope(center={:?}, generators={})",
            self.inner.center().as_slice(),
            self.inner.generators().ncols()
        )
    }
    fn __reduce__<'py>(&self, py: Python<'py>) -> Reduced<'py, (Array1Out<'py>, Array2Out<'py>)> {
        let z = &self.inner;
        let args = (vec_out(py, z.center()), mat_out(py, z.generators()));
        Ok((py.get_type::<PyZonotope>().into_any(), args))
    }
}

/// Strip(normal, value, half_width=1.0): { x : |normal . x - value| <= half_width }.
/// The SPEC's S(p, s) is Strip(p, s); a measurement |y - c x| <= eps is
/// Strip.from_measurement(c, y, eps). A zero half-width (a hyperplane) is legal.
#[pyclass(module = "smest._core", name = "Strip", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyStrip {
    pub inner: CoreStrip,
}

set_class! {
    membership PyStrip;
    getters {
        /// Normal vector, shape (n,).
        normal(s, py: 'py) -> Array1Out<'py> { vec_out(py, s.inner.normal()) }
        /// Value at the centre line.
        value(s) -> f64 { s.inner.value() }
        /// Half-width.
        half_width(s) -> f64 { s.inner.half_width() }
    }
    #[new]
    #[pyo3(signature = (normal, value, half_width=None))]
    fn new(
        py: Python<'_>,
        normal: Vector<'_>,
        value: &Bound<'_, PyAny>,
        half_width: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let p = normal.get("normal", None)?;
        let value = number(value, "value")?;
        let half_width = match half_width {
            Some(h) if !h.is_none() => number(h, "half_width")?,
            _ => 1.0,
        };
        check_nonempty(py, &p, "normal", "strip")?;
        guarded(py, || CoreStrip::new(p, value, half_width)).map(|inner| PyStrip { inner })
    }
    /// Strip.from_measurement(c, y, eps): the strip |y - c . x| <= eps of a scalar measurement.
    #[staticmethod]
    fn from_measurement(
        py: Python<'_>,
        c: Vector<'_>,
        y: &Bound<'_, PyAny>,
        eps: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let c = c.get("c", None)?;
        check_nonempty(py, &c, "c", "strip")?;
        let y = number(y, "y")?;
        let eps = number(eps, "eps")?;
        if eps < 0.0 {
            return Err(NegativeBoundError::new_err(py, "eps must be non-negative"));
        }
        guarded(py, || CoreStrip::from_measurement(c, y, eps)).map(|inner| PyStrip { inner })
    }
    fn __repr__(&self) -> String {
        format!(
            "Strip(normal={:?}, value={}, half_width={})",
            self.inner.normal().as_slice(),
            self.inner.value(),
            self.inner.half_width()
        )
    }
    fn __reduce__<'py>(&self, py: Python<'py>) -> Reduced<'py, (Array1Out<'py>, f64, f64)> {
        let s = &self.inner;
        let args = (vec_out(py, s.normal()), s.value(), s.half_width());
        Ok((py.get_type::<PyStrip>().into_any(), args))
    }
}

/// sum_parallelograms(p, q): Theorem 3.1, the exact minimum-area parallelogram containing
/// P + Q (both 2-D). O(1).
#[pyfunction]
pub fn sum_parallelograms(
    py: Python<'_>,
    p: &Bound<'_, PyAny>,
    q: &Bound<'_, PyAny>,
) -> PyResult<PyParallelotope> {
    let a = as_parallelotope(py, p, "p")?;
    let b = as_parallelotope(py, q, "q")?;
    check_dim(py, a.dim(), 2, "p (Theorem 3.1 sums parallelograms)")?;
    check_dim(py, b.dim(), 2, "q (Theorem 3.1 sums parallelograms)")?;
    guarded(py, || smest_core::sum_parallelograms(&a, &b)).map(|inner| PyParallelotope { inner })
}

/// Restore a pickled Box exactly.
#[pyfunction]
pub fn _restore_box(
    py: Python<'_>,
    center: Vector<'_>,
    half_widths: Vector<'_>,
) -> PyResult<PyBox> {
    PyBox::from_center(py, center, half_widths)
}

/// Restore a pickled Parallelotope exactly (including its carried strip form).
#[pyfunction]
#[pyo3(signature = (center, generators, strips=None))]
pub fn _restore_parallelotope(
    py: Python<'_>,
    center: Vector<'_>,
    generators: Matrix<'_>,
    strips: Option<Matrix<'_>>,
) -> PyResult<PyParallelotope> {
    let c = center.get("center", None)?;
    let n = c.len();
    let t = generators.get("generators", Some(n), Some(n))?;
    let p = strips
        .map(|s| s.get("strips", Some(n), Some(n)))
        .transpose()?;
    guarded(py, || CoreParallelotope::from_checkpoint(c, t, p))
        .map(|inner| PyParallelotope { inner })
}

/// A core parallelogram as a Python `Parallelotope` (exact).
pub(crate) fn parallelogram_out(p: &smest_core::Parallelogram) -> PyParallelotope {
    PyParallelotope {
        inner: CoreParallelotope::from(p),
    }
}

/// A planar core box (`Box2`) as a Python `Box` (exact).
pub(crate) fn box2_out(b: &smest_core::Box2) -> PyBox {
    PyBox {
        inner: CoreBox::from(b),
    }
}
