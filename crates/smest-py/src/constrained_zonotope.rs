//! Python class for constrained zonotopes (Scott et al. 2016): convert, call the core.

use pyo3::prelude::*;
use smest_core::ConstrainedZonotope as CoreCz;

use crate::args::{Matrix, Points, Vector};
use crate::convert::{mat_out, vec_out, Array1Out, Array2Out, Reduced};
use crate::errors::{detached, guarded};
use crate::getters::pymethods_with_getters;
use crate::sets::{contains_any, PyBox};

/// ConstrainedZonotope(center, generators, A, b): { c + G xi : |xi|_inf <= 1, A xi = b }
/// (Scott, Raimondo, Marseglia, Braatz, Automatica 2016); G of shape (n, m), A (k, m), b (k,).
/// The set class of LinearSetFilter(shape="constrained_zonotope"). `bounding_box()` is the
/// interval hull by 2n LPs whose bounds are certified by weak duality (it contains the set and
/// is within the solver's accuracy of the exact hull); `propagated_hull()` a cheaper box
/// containing the set; `contains` is certified on the lifted zonotope.
#[pyclass(module = "smest._core", name = "ConstrainedZonotope", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyConstrainedZonotope {
    pub inner: CoreCz,
}

pymethods_with_getters! {
    PyConstrainedZonotope;
    getters {
        /// Dimension n.
        dim(s) -> usize { s.inner.dim() }
        /// Center c of the generators, shape (n,) (not necessarily a point of the set).
        center(s, py: 'py) -> Array1Out<'py> { vec_out(py, s.inner.center()) }
        /// Generators G, shape (n, m).
        generators(s, py: 'py) -> Array2Out<'py> { mat_out(py, s.inner.generators()) }
        /// Constraint matrix A, shape (k, m).
        a_matrix as A(s, py: 'py) -> Array2Out<'py> { mat_out(py, s.inner.constraints()) }
        /// Constraint right-hand side b, shape (k,).
        b_vector as b(s, py: 'py) -> Array1Out<'py> { vec_out(py, s.inner.rhs()) }
    }
    #[new]
    #[allow(non_snake_case)]
    fn new(
        py: Python<'_>,
        center: Vector<'_>,
        generators: Matrix<'_>,
        A: Matrix<'_>,
        b: Vector<'_>,
    ) -> PyResult<Self> {
        let c = center.get("center", None)?;
        let g = generators.get("generators", Some(c.len()), None)?;
        let a = A.get("A", None, Some(g.ncols()))?;
        let b = b.get("b", Some(a.nrows()))?;
        guarded(py, || CoreCz::new(c, g, a, b)).map(|inner| PyConstrainedZonotope { inner })
    }
    /// contains(points): whether a point (n,) is in the set, or which of k points (k, n)
    /// are (a bool array); certified on the lifted zonotope up to a relative 1e-9.
    fn contains(&self, py: Python<'_>, points: Points<'_>) -> PyResult<Py<PyAny>> {
        contains_any(py, &points, self.inner.dim(), |x| self.inner.contains(x))
    }
    /// bounding_box(): the interval hull (certified LP bounds, 2n LPs; never smaller than
    /// the exact hull). Raises EmptySetError when the set is certified empty.
    fn bounding_box(&self, py: Python<'_>) -> PyResult<PyBox> {
        detached(py, || self.inner.interval_hull()).map(|inner| PyBox { inner })
    }
    /// propagated_hull(): a box containing the set by interval constraint propagation
    /// (cheap, looser than bounding_box). Raises EmptySetError when the set is certified empty.
    fn propagated_hull(&self, py: Python<'_>) -> PyResult<PyBox> {
        guarded(py, || self.inner.propagated_hull()).map(|inner| PyBox { inner })
    }
    fn __repr__(&self) -> String {
        format!(
            "ConstrainedZonotope(dim={}, generators={}, constraints={})",
            self.inner.dim(),
            self.inner.generators().ncols(),
            self.inner.constraints().nrows()
        )
    }
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> Reduced<'py, (Array1Out<'py>, Array2Out<'py>, Array2Out<'py>, Array1Out<'py>)> {
        let z = &self.inner;
        let args = (
            vec_out(py, z.center()),
            mat_out(py, z.generators()),
            mat_out(py, z.constraints()),
            vec_out(py, z.rhs()),
        );
        Ok((py.get_type::<PyConstrainedZonotope>().into_any(), args))
    }
}
