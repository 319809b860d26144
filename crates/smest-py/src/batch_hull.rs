//! Python face of the exact batch reference `batch_hull`.

use numpy::PyArray1;
use pyo3::prelude::*;
use smest_core::BatchHull;

use crate::args::{Matrix, Vector};
use crate::convert::{mat_out, Array2Out};
use crate::errors::detached;
use crate::exceptions::{InvalidInputError, ShapeError};
use crate::filter::{inputs_arg, ModelArgs};
use crate::getters::pymethods_with_getters;

/// The result of `batch_hull`: for each requested step (`steps`, 0-based rows of U and Y),
/// `lower` / `upper` (len(steps), n) — certified bounds that contain the exact interval hull
/// of the feasible set — and `inner_lower` / `inner_upper`, the LP solver's primal values
/// (feasible up to its tolerance, not certified; `upper - inner_upper` is what the certificate
/// costs). `fallbacks`: bounds without a finite certificate, replaced by the box and
/// parallelotope filters' bound (normally 0).
#[pyclass(module = "smest._core", name = "BatchHull", frozen)]
pub struct PyBatchHull {
    inner: BatchHull,
}

pymethods_with_getters! {
    PyBatchHull;
    getters {
        steps(s, py: 'py) -> Bound<'py, PyArray1<i64>> {
            PyArray1::from_vec(py, s.inner.steps.iter().map(|&k| k as i64).collect())
        }
        lower(s, py: 'py) -> Array2Out<'py> { mat_out(py, &s.inner.lower) }
        upper(s, py: 'py) -> Array2Out<'py> { mat_out(py, &s.inner.upper) }
        inner_lower(s, py: 'py) -> Array2Out<'py> { mat_out(py, &s.inner.inner_lower) }
        inner_upper(s, py: 'py) -> Array2Out<'py> { mat_out(py, &s.inner.inner_upper) }
        fallbacks(s) -> usize { s.inner.fallbacks }
    }

    fn __repr__(&self) -> String {
        format!(
            "BatchHull(steps={}, n={}, fallbacks={})",
            self.inner.steps.len(),
            self.inner.lower.ncols(),
            self.inner.fallbacks
        )
    }
}

/// Step indices: None (all) or a sequence of non-negative integers.
fn steps_arg(py: Python<'_>, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<usize>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    if obj.extract::<i64>().is_ok() {
        return Err(ShapeError::new_err(
            py,
            "steps: expected a sequence of step indices, got a single integer",
        ));
    }
    let values: Vec<i64> = obj.extract().map_err(|_| {
        ShapeError::new_err(py, "steps: expected a sequence of integer step indices")
    })?;
    values
        .into_iter()
        .map(|s| {
            usize::try_from(s).map_err(|_| {
                InvalidInputError::new_err(
                    py,
                    format!("steps: step indices must be non-negative, got {s}"),
                )
            })
        })
        .collect::<PyResult<Vec<usize>>>()
        .map(Some)
}

/// batch_hull(A, B, G, C, eps_w, eps_v, initial, U, Y, steps=None) -> BatchHull
///
/// The exact batch reference of the recursive filter (SPEC 2): for x(k+1) = A x + B u + G w,
/// y = C x + v with |w_i| <= eps_w[i], |v_i| <= eps_v[i] and x(0) in `initial` (a Box or a
/// Parallelotope), the interval hull of the feasible set of x after step s given all the data
/// up to step s (U (K, p), Y (K, m); step s = prediction with U[s], then correction with Y[s],
/// as LinearSetFilter.run), for the requested steps (default all K), by LP over the whole
/// history (clarabel, sparse, 2n LPs per step). The bounds are certified (Neumaier–Shcherbina
/// safe bounds from the solver's dual point with directed rounding): they contain the exact
/// hull under floating point. Raises EmptySetError when the data are inconsistent with the
/// bounds, ShapeError / NonFiniteError / NegativeBoundError / InvalidInputError for bad
/// arguments, SolverError when the solver fails without a proof. Cost O(s) per LP; all K
/// steps cost O(K^2). The interpreter is released.
#[pyfunction]
#[pyo3(signature = (A, B, G, C, eps_w, eps_v, initial, U, Y, steps=None))]
#[allow(clippy::too_many_arguments, non_snake_case)]
pub fn batch_hull(
    py: Python<'_>,
    A: Matrix<'_>,
    B: Option<Matrix<'_>>,
    G: Matrix<'_>,
    C: Matrix<'_>,
    eps_w: Vector<'_>,
    eps_v: Vector<'_>,
    initial: &Bound<'_, PyAny>,
    U: Option<Matrix<'_>>,
    Y: Matrix<'_>,
    steps: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyBatchHull> {
    let (model, initial) = ModelArgs::parse(py, (A, B, G, C, eps_w, eps_v), initial)?;
    let ys = Y.get("Y", None, Some(model.outputs()))?;
    let us = inputs_arg(py, U, ys.nrows(), model.inputs())?;
    let steps = steps_arg(py, steps)?;
    let model = model.build(py)?;
    let inner = detached(py, || {
        smest_core::batch_hull(&model, &initial, &us, &ys, steps.as_deref())
    })?;
    Ok(PyBatchHull { inner })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyBatchHull>()?;
    m.add_function(wrap_pyfunction!(batch_hull, m)?)?;
    Ok(())
}
