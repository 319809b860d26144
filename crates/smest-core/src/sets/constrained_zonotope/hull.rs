//! Interval hulls of a constrained zonotope CZ(G, c, A, b), both containing the set under
//! floating point:
//!
//! - [`propagate`]: interval constraint propagation on |A xi - b| <= slack, |xi|_inf <= 1
//!   (the bounds E_j of Scott et al. 2016, section 4.2, used there to choose the constraint to
//!   eliminate), every operation widened by an a-priori bound of its rounding (Higham's
//!   gamma, [`crate::rounding`]), so the bounds contain every feasible xi; an empty bound
//!   certifies an empty set. The hull c + G E is [`propagated_hull`].
//! - [`interval_hull`]: per coordinate, min and max of G_i' xi over the feasible xi by LP
//!   (clarabel). The bound returned is not the solver's value but the weak-duality bound at
//!   its dual point y: for every feasible xi, G_i' xi >= y'b - |G_i - A'y|_1-type terms, i.e.
//!   `min >= c_i + min_{xi in E} (G_i - A'y)' xi + y'b`, evaluated with directed rounding by
//!   [`crate::lp::safe_lower_bound`] (Neumaier–Shcherbina). No dual feasibility is needed,
//!   because the box on xi is explicit: a poor or missing dual point (y = 0, a failed solve)
//!   gives the zonotope bound, never a wrong one.

use clarabel::algebra::CscMatrix;
use nalgebra::{DMatrix, DVector};

use super::ConstrainedZonotope;
use crate::lp::{next_down, next_up, CertifiedLp, SparseLp};
use crate::rounding::{gamma, UNIT_ROUNDOFF};
use crate::{Error, IntervalBox, Result};

/// Sweeps of the propagation over all rows (each can only shrink the bounds).
pub(crate) const PROPAGATION_SWEEPS: usize = 3;

/// The bounds of a propagation: every feasible xi has `lo <= xi <= hi`; `implied[j]` is the
/// interval of xi_j implied by the rows alone (not intersected with [-1, 1]; the radius
/// `max |implied_j|` is Scott et al.'s R_j, which is <= 1 when |xi_j| <= 1 is redundant).
#[derive(Debug, Clone, Default)]
pub(crate) struct Propagation {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    pub implied: Vec<(f64, f64)>,
}

/// `v` widened outward by the rounding of one division: the exact quotient is within `u |v|`
/// of the rounded one (plus an underflow margin).
#[inline]
fn widen(v: f64, up: bool) -> f64 {
    let d = 2.0 * UNIT_ROUNDOFF * v.abs() + f64::MIN_POSITIVE;
    if up {
        v + d
    } else {
        v - d
    }
}

/// Interval constraint propagation on `|A xi - b| <= slack`, `|xi|_inf <= 1` (`sweeps` passes
/// over the rows, module doc): bounds containing every feasible xi, outward rounded.
/// [`Error::Empty`] when a bound becomes empty (a certificate that no xi is feasible).
/// Cost O(sweeps k m).
pub(crate) fn propagate(
    a: &DMatrix<f64>,
    b: &[f64],
    slack: &[f64],
    sweeps: usize,
) -> Result<Propagation> {
    let (k, m) = a.shape();
    let mut p = Propagation {
        lo: vec![-1.0; m],
        hi: vec![1.0; m],
        implied: vec![(f64::NEG_INFINITY, f64::INFINITY); m],
    };
    let g = gamma(2 * m + 16);
    for _ in 0..sweeps {
        let mut moved = false;
        for r in 0..k {
            let (mut s_lo, mut s_hi) = (0.0f64, 0.0f64);
            let sl = slack.get(r).copied().unwrap_or(0.0);
            let mut mag = b[r].abs() + sl;
            for l in 0..m {
                let v = a[(r, l)];
                if v != 0.0 {
                    let (x, y) = (v * p.lo[l], v * p.hi[l]);
                    s_lo += x.min(y);
                    s_hi += x.max(y);
                    mag += v.abs() * p.lo[l].abs().max(p.hi[l].abs());
                }
            }
            let tol = g * mag;
            if s_lo > b[r] + sl + tol || s_hi < b[r] - sl - tol {
                // No xi in the current bounds meets this row (e.g. a zero row with b != 0).
                return Err(Error::empty());
            }
            for j in 0..m {
                let v = a[(r, j)];
                if v == 0.0 {
                    continue;
                }
                let (x, y) = (v * p.lo[j], v * p.hi[j]);
                let (rest_lo, rest_hi) = (s_lo - x.min(y), s_hi - x.max(y));
                let num_lo = b[r] - sl - rest_hi - tol;
                let num_hi = b[r] + sl - rest_lo + tol;
                let (q_lo, q_hi) = if v > 0.0 {
                    (num_lo / v, num_hi / v)
                } else {
                    (num_hi / v, num_lo / v)
                };
                let (q_lo, q_hi) = (widen(q_lo, false), widen(q_hi, true));
                let imp = &mut p.implied[j];
                imp.0 = imp.0.max(q_lo);
                imp.1 = imp.1.min(q_hi);
                if q_lo > p.lo[j] {
                    p.lo[j] = q_lo;
                    moved = true;
                }
                if q_hi < p.hi[j] {
                    p.hi[j] = q_hi;
                    moved = true;
                }
                if p.lo[j] > p.hi[j] || p.lo[j].is_nan() || p.hi[j].is_nan() {
                    return Err(Error::empty());
                }
            }
        }
        if !moved {
            break;
        }
    }
    Ok(p)
}

/// `c + G E` for the bounds E of a propagation, rounded outward: (lower, upper).
fn box_of(
    c: &DVector<f64>,
    g: &DMatrix<f64>,
    lo: &[f64],
    hi: &[f64],
) -> (DVector<f64>, DVector<f64>) {
    let (n, m) = g.shape();
    let gm = gamma(m + 4);
    let mut lower = DVector::zeros(n);
    let mut upper = DVector::zeros(n);
    for i in 0..n {
        let (mut l, mut u, mut mag) = (c[i], c[i], c[i].abs());
        for j in 0..m {
            let v = g[(i, j)];
            if v != 0.0 {
                let (x, y) = (v * lo[j], v * hi[j]);
                l += x.min(y);
                u += x.max(y);
                mag += v.abs() * lo[j].abs().max(hi[j].abs());
            }
        }
        lower[i] = next_down(l - gm * mag);
        upper[i] = next_up(u + gm * mag);
    }
    (lower, upper)
}

/// The propagated hull of `z` (module doc): contains the set; [`Error::Empty`] when the
/// propagation proves it empty. Cost O(sweeps k m + n m).
pub(crate) fn propagated_hull(z: &ConstrainedZonotope) -> Result<IntervalBox> {
    let p = propagate(&z.constraints, z.rhs.as_slice(), &[], PROPAGATION_SWEEPS)?;
    let (lower, upper) = box_of(&z.center, &z.generators, &p.lo, &p.hi);
    IntervalBox::new(lower, upper)
}

/// The LP `min q'xi` s.t. `A xi = b`, `-1 <= xi <= 1` in clarabel's form, with the
/// propagated bounds as the a-priori box of the certificate.
fn hull_lp(z: &ConstrainedZonotope, p: &Propagation) -> SparseLp {
    let (k, m) = z.constraints.shape();
    let mut colptr = Vec::with_capacity(m + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..m {
        for r in 0..k {
            let v = z.constraints[(r, j)];
            if v != 0.0 {
                rowval.push(r);
                nzval.push(v);
            }
        }
        rowval.extend([k + j, k + m + j]);
        nzval.extend([1.0, -1.0]);
        colptr.push(rowval.len());
    }
    let mut b = z.rhs.as_slice().to_vec();
    b.extend(std::iter::repeat_n(1.0, 2 * m));
    SparseLp {
        a: CscMatrix::new(k + 2 * m, m, colptr, rowval, nzval),
        b,
        b_radius: Vec::new(),
        equalities: k,
        bounds: p.lo.iter().zip(&p.hi).map(|(l, h)| (*l, *h)).collect(),
    }
}

/// The interval hull of `z` by certified LP bounds (module doc), intersected with the
/// propagated hull. [`Error::Empty`] when the set is certified empty (propagation, a Farkas
/// certificate, or certified bounds that cross).
pub(crate) fn interval_hull(z: &ConstrainedZonotope) -> Result<IntervalBox> {
    let p = propagate(&z.constraints, z.rhs.as_slice(), &[], PROPAGATION_SWEEPS)?;
    let (mut lower, mut upper) = box_of(&z.center, &z.generators, &p.lo, &p.hi);
    let (n, m) = z.generators.shape();
    if z.constraints.nrows() > 0 && m > 0 {
        let mut lp = CertifiedLp::new(hull_lp(z, &p))?;
        let mut q = vec![0.0; m];
        for i in 0..n {
            for sign in [1.0, -1.0] {
                for j in 0..m {
                    q[j] = sign * z.generators[(i, j)];
                }
                let bound = match lp.minimize(&q) {
                    Ok(r) => r.lower,
                    Err(Error::Empty { .. }) => return Err(Error::empty()),
                    Err(_) => f64::NEG_INFINITY,
                };
                if !bound.is_finite() {
                    continue;
                }
                if sign > 0.0 {
                    lower[i] = lower[i].max(next_down(z.center[i] + bound));
                } else {
                    upper[i] = upper[i].min(next_up(z.center[i] - bound));
                }
            }
            if lower[i] > upper[i] {
                return Err(Error::empty());
            }
        }
    }
    IntervalBox::new(lower, upper)
}
