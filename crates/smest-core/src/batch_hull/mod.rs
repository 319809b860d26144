//! The exact batch reference: the interval hull of the feasible state set given the whole
//! history, by LP (the exact counterpart of the recursive filter of SPEC 2).
//!
//! System (SPEC 2, constant matrices): `x(k+1) = A x(k) + B u(k) + G w(k)`,
//! `y(k) = C x(k+1) + v(k)` for row `k` of the data, `|w_i| <= eps_w_i`, `|v_i| <= eps_v_i`,
//! `x(0)` in the initial box or parallelotope. The step convention is
//! [`LinearSetFilter::run`]'s: step `s` (0-based row of `U` and `Y`) is the prediction with
//! `u(s)` followed by the correction with `y(s)`, so the hull at step `s` bounds `x(s+1)` given
//! `u(0..=s)`, `y(0..=s)` — the set the filter holds after step `s`.
//!
//! For each requested step the LP over the history (variables: the initial generator
//! coordinates `a`, the states `x_0..x_H` and the noises `w_0..w_{H-1}`, `H = s + 1`; equality
//! rows `x_0 - T a = c` and the dynamics, box rows `|a| <= 1`, `|w| <= eps_w` and the
//! measurement strips) is built once, sparse, and minimised / maximised for each coordinate of
//! `x_H` (2n solves sharing clarabel's symbolic factorisation).
//!
//! Guarantee (certified, outer): `lower <= min x_H,i` and `upper >= max x_H,i` over the exact
//! feasible set, under floating point. Each bound is a Neumaier–Shcherbina safe bound
//! ([`crate::lp::certificate`]): weak duality from the solver's dual point evaluated with
//! directed rounding, the rounded data `B u` enclosed in intervals, the strips' right-hand
//! sides rounded outward; the a-priori variable bounds it needs come from the box and
//! parallelotope filters (SPEC 2, sound). Those filter bounds also clip the result, so a solve
//! without a usable certificate falls back to the filters' bound (counted in
//! [`BatchHull::fallbacks`]), and a near-degenerate feasible set, where the solver's dual point
//! certifies only to ~1e-6 while the parallelotope filter is ~1e-10 wide, keeps the filter's
//! width (deep run seed 16564618880971383634 of `tests/batch_hull.rs`). `inner_lower` / `inner_upper` are the solver's primal values
//! (feasible up to its tolerance, not certified): the exact hull lies between the inner and
//! the outer bounds up to that tolerance, so `upper - inner_upper` shows what the certificate
//! costs. Infeasible data: [`Error::Empty`] (found by the box filter, or by the LP with a
//! Farkas certificate).
//!
//! Cost per requested step `s`: 2n interior-point solves of an LP with
//! `(s + 2) n + (s + 1) q` variables and about `(s + 1)(n + 2q + 2m)` rows (block-banded,
//! O(s) per factorisation); all K steps cost O(K^2).

mod history;

use nalgebra::{DMatrix, DVector};

use crate::check::{finite_vector, shape};
use crate::filter::{LinearModel, LinearSetFilter, StateSet};
use crate::lp::{next_down, next_up, CertifiedLp};
use crate::rounding::gamma;
use crate::{Error, IntervalBox, Result, Shape};
use history::{history_lp, Layout};

/// The result of [`batch_hull`]: one row per requested step.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchHull {
    /// The requested steps (0-based rows of the data), in the order given.
    pub steps: Vec<usize>,
    /// Certified lower bounds (len(steps) x n): below the exact hull.
    pub lower: DMatrix<f64>,
    /// Certified upper bounds (len(steps) x n): above the exact hull.
    pub upper: DMatrix<f64>,
    /// The solver's primal minima (inside `[lower, upper]`; not certified).
    pub inner_lower: DMatrix<f64>,
    /// The solver's primal maxima (inside `[lower, upper]`; not certified).
    pub inner_upper: DMatrix<f64>,
    /// How many of the `2 n len(steps)` bounds had no finite certificate and are the filters'
    /// bound instead (normally 0).
    pub fallbacks: usize,
}

/// The interval hull of the feasible set after each requested step (see the module doc):
/// `inputs` K x p (row k = u(k)), `outputs` K x m (row k = y(k)), `steps` 0-based rows
/// (`None`: all K). Errors: dimension mismatch, non-finite data, a step `>= K`
/// ([`Error::Invalid`]), [`Error::Empty`] for data inconsistent with the bounds (with the
/// filter's step counter, `s + 1`), [`Error::Solver`] when clarabel claims infeasibility
/// without a proof.
pub fn batch_hull(
    model: &LinearModel,
    initial: &StateSet,
    inputs: &DMatrix<f64>,
    outputs: &DMatrix<f64>,
    steps: Option<&[usize]>,
) -> Result<BatchHull> {
    let n = model.state_dim();
    let k_total = inputs.nrows();
    if initial.dim() != n {
        return Err(Error::Dimension {
            what: "initial set",
            expected: format!("dimension {n}"),
            got: format!("dimension {}", initial.dim()),
        });
    }
    shape(inputs, k_total, model.input_dim(), "inputs")?;
    shape(outputs, k_total, model.output_dim(), "outputs")?;
    finite_vector(inputs, "inputs")?;
    finite_vector(outputs, "outputs")?;
    let steps: Vec<usize> = match steps {
        Some(s) => s.to_vec(),
        None => (0..k_total).collect(),
    };
    if let Some(&bad) = steps.iter().find(|&&s| s >= k_total) {
        return Err(Error::Invalid(format!(
            "steps: step {bad} is out of range (the data have {k_total} steps)"
        )));
    }
    let mut out = BatchHull {
        lower: DMatrix::zeros(steps.len(), n),
        upper: DMatrix::zeros(steps.len(), n),
        inner_lower: DMatrix::zeros(steps.len(), n),
        inner_upper: DMatrix::zeros(steps.len(), n),
        steps,
        fallbacks: 0,
    };
    let Some(&last) = out.steps.iter().max() else {
        return Ok(out);
    };
    let (t, c) = generator_form(initial)?;
    let boxes = filter_boxes(model, initial, inputs, outputs, last, Shape::Box)?;
    let bounds = certificate_boxes(model, initial, inputs, outputs, &boxes)?;
    for (row, &s) in out.steps.clone().iter().enumerate() {
        let layout = Layout::new(model, s + 1);
        let lp = history_lp(model, &layout, &t, &c, &bounds, inputs, outputs);
        let mut solver = CertifiedLp::with_settings(lp, settings()?)?;
        let repair = |q: &[f64], z: &mut [f64]| layout.repair_duals(model, q, z);
        let x_h = n + (s + 1) * n; // offset of x_H in the variables
        let nvar = solver.problem().a.n;
        let (f_lo, f_hi) = &bounds[s + 1];
        for i in 0..n {
            let mut q = vec![0.0; nvar];
            q[x_h + i] = 1.0;
            let lo = solver
                .minimize_with(&q, repair)
                .map_err(|e| at_step(e, s))?;
            q[x_h + i] = -1.0;
            let hi = solver
                .minimize_with(&q, repair)
                .map_err(|e| at_step(e, s))?;
            let (cert_lo, cert_hi) = (lo.lower, -hi.lower);
            out.fallbacks += usize::from(!cert_lo.is_finite()) + usize::from(!cert_hi.is_finite());
            let l = if cert_lo > f_lo[i] { cert_lo } else { f_lo[i] };
            let u = if cert_hi < f_hi[i] { cert_hi } else { f_hi[i] };
            if l > u {
                // Only possible when the solver's dual point proves the set empty.
                return Err(Error::empty().at_step(s + 1));
            }
            out.lower[(row, i)] = l;
            out.upper[(row, i)] = u;
            out.inner_lower[(row, i)] = lo.primal.clamp(l, u);
            out.inner_upper[(row, i)] = (-hi.primal).clamp(l, u);
        }
    }
    Ok(out)
}

/// The solver settings of the history LPs: the defaults without iterative refinement (it
/// doubles the cost of every iteration; the certificate does not need the accuracy it buys,
/// the bounds move by about 1e-8 of the widths).
fn settings() -> Result<clarabel::solver::DefaultSettings<f64>> {
    let mut st = crate::lp::default_settings()?;
    st.iterative_refinement_enable = false;
    Ok(st)
}

/// An LP error of step `s` with the filter's step counter attached.
fn at_step(e: Error, s: usize) -> Error {
    match e {
        Error::Empty { .. } => Error::empty().at_step(s + 1),
        other => other,
    }
}

/// `(T, c)` with `initial = { c + T a : |a|_inf <= 1 }` (T = diag(b) for a box), exactly.
/// A zonotope initial set is not supported ([`Error::Invalid`]).
fn generator_form(initial: &StateSet) -> Result<(DMatrix<f64>, DVector<f64>)> {
    match initial {
        StateSet::Box(b) => Ok((DMatrix::from_diagonal(b.half_widths()), b.center().clone())),
        StateSet::Parallelotope(p) => Ok((p.generators().clone(), p.center().clone())),
        StateSet::Zonotope(_) => Err(Shape::Zonotope.unsupported("batch_hull (initial set)")),
        StateSet::ConstrainedZonotope(_) => {
            Err(Shape::ConstrainedZonotope.unsupported("batch_hull (initial set)"))
        }
    }
}

/// Outward-rounded corners of a box, widened by a few ulps of its magnitudes.
fn corners(b: &IntervalBox) -> (DVector<f64>, DVector<f64>) {
    let (c, h) = (b.center(), b.half_widths());
    let pad = |i: usize| gamma(4) * (c[i].abs() + h[i]);
    let lo = DVector::from_fn(c.len(), |i, _| next_down(c[i] - h[i] - pad(i)));
    let hi = DVector::from_fn(c.len(), |i, _| next_up(c[i] + h[i] + pad(i)));
    (lo, hi)
}

/// Sound bounds of every feasible `x_k`, k = 0..=last+1, from the filter of class `shape`
/// (R(0|0) is the bounding box of the initial set). The filter's empty set is the data's
/// inconsistency (the filter is sound).
fn filter_boxes(
    model: &LinearModel,
    initial: &StateSet,
    inputs: &DMatrix<f64>,
    outputs: &DMatrix<f64>,
    last: usize,
    shape: Shape,
) -> Result<Vec<(DVector<f64>, DVector<f64>)>> {
    let mut f = LinearSetFilter::new(model.clone(), initial.clone(), shape, 1)?;
    let mut boxes = Vec::with_capacity(last + 2);
    boxes.push(corners(&f.set().bounding_box()));
    let (u_rows, y_rows) = (inputs.rows(0, last + 1), outputs.rows(0, last + 1));
    f.run_with(&u_rows.into_owned(), &y_rows.into_owned(), |_, s| {
        boxes.push(corners(&s.bounding_box()));
    })?;
    Ok(boxes)
}

/// The a-priori bounds of the certificate: the box filter's boxes intersected with the
/// parallelotope filter's bounding boxes (both sound; the intersection keeps the certificate
/// strong when the box filter's sets grow large). A parallelotope run that fails for another
/// reason than an empty set is not used.
fn certificate_boxes(
    model: &LinearModel,
    initial: &StateSet,
    inputs: &DMatrix<f64>,
    outputs: &DMatrix<f64>,
    boxes: &[(DVector<f64>, DVector<f64>)],
) -> Result<Vec<(DVector<f64>, DVector<f64>)>> {
    let last = boxes.len() - 2;
    let par = match filter_boxes(model, initial, inputs, outputs, last, Shape::Parallelotope) {
        Ok(p) => p,
        Err(e @ Error::Empty { .. }) => return Err(e),
        Err(_) => return Ok(boxes.to_vec()),
    };
    Ok(boxes
        .iter()
        .zip(&par)
        .map(|((bl, bu), (pl, pu))| {
            let lo = bl.sup(pl);
            let hi = bu.inf(pu);
            if lo.iter().zip(hi.iter()).all(|(l, h)| l <= h) {
                (lo, hi)
            } else {
                (bl.clone(), bu.clone())
            }
        })
        .collect())
}
