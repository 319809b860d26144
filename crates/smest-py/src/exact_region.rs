//! Bindings of the certified reference of the exact visual-angle feasible set (SPEC 3, E1).

use pyo3::prelude::*;
use smest_core::localization::{exact_region_of_pairs, ExactRegion, RegionOptions};

use crate::args::{flag, positive_count, Ids, PerItem, PointList, Vector};
use crate::errors::detached;
use crate::getters::pymethods_with_getters;
use crate::localization::{box2_arg, box_out, landmarks_arg, pair_measurements};
use crate::sets::PyBox;

/// Adds this module's class and function to `smest._core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyExactRegion>()?;
    m.add_function(wrap_pyfunction!(exact_region, m)?)?;
    Ok(())
}

/// Certified outer and inner boxes of the exact feasible set of visual angles (SPEC 3), the
/// result of `exact_region`.
///
/// `outer`: a Box containing every point of the prior that satisfies every measurement (None:
/// that set is proven empty). `inner`: a Box spanned by proven members, so inside the minimum
/// box of the exact set (None when no member was proven at this depth). `cells_inside`,
/// `cells_undecided` (at the last level), `cells_examined`, `depth_reached`.
#[pyclass(module = "smest._core", name = "ExactRegion", frozen)]
pub struct PyExactRegion {
    inner: ExactRegion,
}

pymethods_with_getters! {
    PyExactRegion;
    getters {
        /// A Box containing the exact feasible set, or None when it is proven empty.
        outer(s) -> Option<PyBox> { s.inner.outer.as_ref().map(box_out) }
        /// A Box inside the minimum box of the exact feasible set, or None.
        inner(s) -> Option<PyBox> { s.inner.inner.as_ref().map(box_out) }
        cells_inside(s) -> usize { s.inner.cells_inside }
        cells_undecided(s) -> usize { s.inner.cells_undecided }
        cells_examined(s) -> usize { s.inner.cells_examined }
        depth_reached(s) -> usize { s.inner.depth_reached }
    }

    fn __repr__(&self) -> String {
        let r = &self.inner;
        format!(
            "ExactRegion(outer={:?}, inner={:?}, cells_inside={}, cells_undecided={}, depth_reached={})",
            r.outer.as_ref().map(|b| (b.lower().as_slice().to_vec(), b.upper().as_slice().to_vec())),
            r.inner.as_ref().map(|b| (b.lower().as_slice().to_vec(), b.upper().as_slice().to_vec())),
            r.cells_inside,
            r.cells_undecided,
            r.depth_reached
        )
    }
}

/// exact_region(landmarks, i, j, angles, eps, prior, relative=False, depth=16,
/// max_cells=200000)
///
/// Certified outer and inner boxes of { p in prior : theta_ij(p) feasible for every
/// measurement } (SPEC 3 rings, absolute bound eps or relative bound rho = eps with
/// relative=True), by a quadtree of `depth` levels over `prior` whose cells are decided by a
/// sound, outward-rounded enclosure of the visual angle on each cell (at most `max_cells` cells
/// per level). Arguments as VisualAngleLocalizer.update.
#[pyfunction]
#[pyo3(signature = (landmarks, i, j, angles, eps, prior, relative=None, depth=None, max_cells=None))]
#[allow(clippy::too_many_arguments)]
fn exact_region(
    py: Python<'_>,
    landmarks: PointList<'_>,
    i: Ids<'_>,
    j: Ids<'_>,
    angles: Vector<'_>,
    eps: PerItem<'_>,
    prior: &Bound<'_, PyAny>,
    relative: Option<&Bound<'_, PyAny>>,
    depth: Option<&Bound<'_, PyAny>>,
    max_cells: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyExactRegion> {
    let lm = landmarks_arg(&landmarks)?;
    let prior = box2_arg(py, prior, "prior")?;
    let relative = flag(relative, "relative", false)?;
    let options = RegionOptions {
        depth: positive_count(depth, "depth", RegionOptions::default().depth)?,
        max_cells: positive_count(max_cells, "max_cells", RegionOptions::default().max_cells)?,
    };
    let meas = pair_measurements(&i, &j, &angles, &eps, lm.len())?;
    let inner = detached(py, || {
        exact_region_of_pairs(&lm, &meas, relative, &prior, options)
    })?;
    Ok(PyExactRegion { inner })
}
