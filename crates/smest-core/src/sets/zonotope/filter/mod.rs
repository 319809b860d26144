//! The bounded-order zonotope kernels of the set filter: the set class
//! Z(G, c) with at most `order * n` generators, for (2.20) and (2.21).
//!
//! - Time update (2.20): the exact image A Z + B u plus the noise generators W = G diag(eps_w),
//!   then the order reduction into the parallelotope part ([`reduce`]).
//! - Measurement update (2.21): each strip by Theorem 2.6 generalised to zonotopes
//!   ([`strip`]): the generator coefficients tightened to Z ∩ S, then the gain of the
//!   Alamo-Bravo-Camacho family that eliminates the generator most cut by the strip, the new
//!   generator taking its slot (the generator count does not grow); then the reduction, which
//!   only absorbs the rounding bound.
//!
//! Decision, on measurements (benches/README.md, "Zonotope filter"; the exact hull by LP over
//! the history as the reference, 30 steps, n <= 6): the loss is in the strip intersection, not
//! in the reduction — without any reduction (order 40 > the 31 n generators of 30 steps) the
//! mean width ratio is 4.3, at order 3 it is 2.8; the reduction's parallelotope part is
//! re-chosen before each reduction ([`reduce`]), which removed one-step hull spikes of 100x.
//! No enclosure of Z ∩ S by one zonotope tried here (this gain, the F-radius gain of Alamo et
//! al., the width-optimal gain) reaches the 1.15 / 1.3 targets; an exact intersection needs
//! constrained zonotopes (Scott, Raimondo, Marseglia, Braatz, Automatica 69, 2016), not built.
//!
//! Floating point (see [`crate::rounding`]): a set under update is `Z(c, G) ⊕ B(0, err)`; every
//! kernel adds the a-priori bound of its own rounding to `err`, the strip kernel carries `err`
//! through the gain exactly (|(I - λ d') e| <= err + |λ| |d|'err) and the reduction absorbs it
//! into its axis-aligned generators, so every stored zonotope contains the exact result.

mod reduce;
mod strip;

use nalgebra::{DMatrix, DMatrixView, DMatrixViewMut, DVector};

use crate::rounding::gamma;
use crate::{Error, Result, Zonotope};

/// Default order of the zonotope filter: at most `DEFAULT_ORDER * n` generators.
pub const DEFAULT_ORDER: usize = 3;

/// A zonotope being updated, with its pending rounding bound: the set `Z(c, G) ⊕ B(0, err)`.
/// Buffers are reused from call to call (no allocation in a steady-state filter step).
#[derive(Debug, Clone, Default)]
pub(crate) struct ZonoWork {
    n: usize,
    c: Vec<f64>,
    /// Generators, column-major n x r.
    g: Vec<f64>,
    r: usize,
    err: Vec<f64>,
    /// Scratch: a second generator buffer, and per-strip / per-reduction vectors.
    tmp: Vec<f64>,
    a: Vec<f64>,
    lam: Vec<f64>,
    /// The strip step's coefficient half-widths (hi_k - lo_k)/2.
    half: Vec<f64>,
    score: Vec<(f64, usize)>,
    kept: Vec<bool>,
    rows: Vec<f64>,
    /// Row magnitudes `sum_j |g_ij|` of the last strip projection.
    row_abs: Vec<f64>,
    drift: Vec<f64>,
    frame: FrameScratch,
    /// An approximate inverse of the first n generators (n x n), when `inv_valid`: the strip
    /// form of the last reduction's parallelotope part, carried through the strips (row
    /// scaling and row replacement, O(n^2) per strip). An approximation only: the reduction
    /// certifies it before use ([`crate::linalg::InverseCertificate`]).
    inv: DMatrix<f64>,
    inv_valid: bool,
}

/// Scratch of the frame choice of the reduction (reused, no allocation per step).
#[derive(Debug, Clone, Default)]
struct FrameScratch {
    resid: Vec<f64>,
    norms: Vec<f64>,
    order: Vec<usize>,
    q: Vec<f64>,
    dots: Vec<f64>,
}

impl ZonoWork {
    /// Start from `z` (no pending error).
    pub(crate) fn load(&mut self, z: &Zonotope) {
        let n = z.dim();
        let gens = z.generators();
        // The carried strip form stays with the same first n generators (the filter reloads
        // the set it stored): a cheap test, the form being certified before any use anyway.
        self.inv_valid &= self.n == n
            && self.r >= n
            && gens.ncols() >= n
            && self.g.len() >= n * n
            && gens.as_slice()[..n * n] == self.g[..n * n];
        self.n = n;
        self.r = gens.ncols();
        self.c.clear();
        self.c.extend_from_slice(z.center().as_slice());
        self.g.clear();
        self.g.extend_from_slice(gens.as_slice());
        // The first n columns are the parallelotope part of the reduction: pad with zeros.
        if self.r < n {
            self.g.resize(n * n, 0.0);
            self.r = n;
        }
        self.err.clear();
        self.err.resize(n, 0.0);
    }

    /// Number of generators.
    #[cfg(test)]
    pub(crate) fn ncols(&self) -> usize {
        self.r
    }

    /// The zonotope, once the pending error has been absorbed (by [`Self::reduce`]).
    /// Errors when a value overflowed.
    pub(crate) fn store(&self, into: &mut Zonotope) -> Result<()> {
        debug_assert!(self.err.iter().all(|e| *e == 0.0));
        let n = self.n;
        if !self
            .c
            .iter()
            .chain(&self.g[..n * self.r])
            .all(|v| v.is_finite())
        {
            return Err(Error::Overflow { what: "zonotope" });
        }
        into.assign(&self.c, &self.g[..n * self.r], self.r);
        Ok(())
    }

    /// `Z <- A Z + drift` (exact image, rounding bound added to `err`); `drift_err` is the
    /// caller's bound on the rounding of `drift` itself. Cost O(n^2 r).
    pub(crate) fn linear_map(&mut self, a: &DMatrix<f64>, drift: &[f64], drift_err: &[f64]) {
        let (n, r) = (self.n, self.r);
        self.inv_valid = false;
        // v = |c| + sum_j |g_j|; the rounding of A c, A G is within gamma_{n+1} |A| v.
        let mut rows = std::mem::take(&mut self.rows);
        rows.clear();
        rows.extend(self.c.iter().map(|x| x.abs()));
        rows.resize(2 * n, 0.0);
        rows.extend_from_slice(drift);
        let (v, rest) = rows.split_at_mut(n);
        let (err_new, c_new) = rest.split_at_mut(n);
        for col in self.g[..n * r].chunks_exact(n) {
            for (vi, x) in v.iter_mut().zip(col) {
                *vi += x.abs();
            }
        }
        let g_new = gamma(n + 2);
        for (j, acol) in a.as_slice().chunks_exact(n).enumerate() {
            let (cj, vj, ej) = (self.c[j], v[j], self.err[j]);
            for i in 0..n {
                let aij = acol[i];
                c_new[i] += aij * cj;
                err_new[i] += aij.abs() * (g_new * vj + (1.0 + g_new) * ej);
            }
        }
        for i in 0..n {
            err_new[i] += g_new * drift[i].abs() + drift_err[i];
        }
        self.c.copy_from_slice(c_new);
        self.err.copy_from_slice(err_new);
        self.rows = rows;
        self.tmp.clear();
        self.tmp.resize(n * r, 0.0);
        if r > 0 {
            let gv = DMatrixView::from_slice(&self.g[..n * r], n, r);
            let mut out = DMatrixViewMut::from_slice(&mut self.tmp[..n * r], n, r);
            out.gemm(1.0, a, &gv, 0.0);
        }
        std::mem::swap(&mut self.g, &mut self.tmp);
    }

    /// Sum of the half-widths of the interval hull (the size measure of repeated sweeps).
    pub(crate) fn hull_size(&self) -> f64 {
        let n = self.n;
        let g: f64 = self.g[..n * self.r].iter().map(|x| x.abs()).sum();
        g + self.err.iter().sum::<f64>()
    }

    /// Append the nonzero columns of `w` (n x q) as generators (exact).
    pub(crate) fn append(&mut self, w: &DMatrix<f64>) {
        let n = self.n;
        self.g.truncate(n * self.r);
        for col in w.as_slice().chunks_exact(n) {
            if col.iter().any(|x| *x != 0.0) {
                self.g.extend_from_slice(col);
                self.r += 1;
            }
        }
    }
}

/// `Z(c, G) -> Z(A c + B u, [A G, W])`, reduced to at most `order * n` generators (Girard):
/// the time update (2.20) of the zonotope filter. Contains the exact set (outward rounding).
/// Cost O(n^2 (r + p) + n q) with r <= order n.
pub(crate) fn time_update(
    work: &mut ZonoWork,
    order: usize,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    u: &DVector<f64>,
    w: &DMatrix<f64>,
) -> Result<()> {
    let n = work.n;
    map_and_add_noise(work, a, b, u, w);
    work.reduce(order * n)
}

/// `Z <- A Z + B u ⊕ Z(W, 0)` (exact image and Minkowski sum, rounding bound in `err`), not
/// reduced. Cost O(n^2 r + n p).
fn map_and_add_noise(
    work: &mut ZonoWork,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    u: &DVector<f64>,
    w: &DMatrix<f64>,
) {
    let n = work.n;
    let mut drift = std::mem::take(&mut work.drift);
    drift.clear();
    drift.resize(2 * n, 0.0);
    let (bu, bu_err) = drift.split_at_mut(n);
    let gp = gamma(u.len() + 1);
    for (j, bcol) in b.as_slice().chunks_exact(n).enumerate() {
        for i in 0..n {
            let v = bcol[i] * u[j];
            bu[i] += v;
            bu_err[i] += gp * v.abs();
        }
    }
    work.linear_map(a, bu, bu_err);
    work.drift = drift;
    work.append(w);
}

/// The measurement update (2.21) of the zonotope filter on `work`: `passes` sweeps over the
/// strips |y_i - C_i x| <= eps_v_i (the Alamo-family step of [`strip`] each), each sweep
/// followed by the reduction to `cap` generators; further sweeps stop when the interval hull
/// no longer shrinks. [`Error::Empty`] names the measurement; `work` is then partly updated
/// (the caller's set is not).
pub(crate) fn sweep(
    work: &mut ZonoWork,
    cap: usize,
    passes: usize,
    rows: &[DVector<f64>],
    y: &DVector<f64>,
    eps_v: &DVector<f64>,
) -> Result<()> {
    for pass in 0..passes {
        let before = if passes > 1 { work.hull_size() } else { 0.0 };
        for (i, row) in rows.iter().enumerate() {
            work.intersect_slab(row.as_slice(), y[i], eps_v[i])
                .map_err(|e| e.at_measurement(i))?;
        }
        work.reduce(cap)?;
        if pass + 1 < passes && work.hull_size() >= before * (1.0 - 1e-9) {
            break;
        }
    }
    Ok(())
}

/// `Z(G, 0) ⊕ B(0, err)` reduced to at most `cap >= n` generators by this module's reduction
/// (the parallelotope part absorbing the rest, containing the input): the free part of a
/// constrained zonotope (`sets/constrained_zonotope/filter/reduce.rs`). Errors on overflow.
pub(crate) fn reduce_generators_with_error(
    g: &DMatrix<f64>,
    err: &[f64],
    cap: usize,
) -> Result<DMatrix<f64>> {
    let n = g.nrows();
    let mut work = ZonoWork::default();
    work.load(&Zonotope::new(DVector::zeros(n), g.clone())?);
    work.err.copy_from_slice(err);
    work.reduce(cap.max(n))?;
    Ok(DMatrix::from_column_slice(n, work.r, &work.g[..n * work.r]))
}

/// `z` with at most `order * n` generators (Girard's reduction, containing `z`; unchanged when
/// it has no more). Errors on `order == 0` and on overflow.
pub fn zonotope_reduce(z: Zonotope, order: usize) -> Result<Zonotope> {
    if order == 0 {
        return Err(Error::Invalid("zonotope order must be at least 1".into()));
    }
    let cap = order * z.dim();
    if z.generators().ncols() <= cap && z.generators().ncols() >= z.dim() {
        return Ok(z);
    }
    let mut work = ZonoWork::default();
    work.load(&z);
    work.reduce(cap)?;
    let mut out = z;
    work.store(&mut out)?;
    Ok(out)
}

/// The zonotope filter's time update (2.20) of `z`: Z(A c + B u, [A G, W]) reduced to at most
/// `order * n` generators, containing the exact set. Validates shapes and finiteness.
pub fn zonotope_time_update(
    z: &Zonotope,
    order: usize,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    u: &DVector<f64>,
    w: &DMatrix<f64>,
) -> Result<Zonotope> {
    crate::check::time_update_args(z.dim(), a, b, u, w)?;
    if order == 0 {
        return Err(Error::Invalid("zonotope order must be at least 1".into()));
    }
    let mut work = ZonoWork::default();
    work.load(z);
    time_update(&mut work, order, a, b, u, w)?;
    let mut out = z.clone();
    work.store(&mut out)?;
    Ok(out)
}

/// `z` intersected with the strip |d'x - y| <= e by the width-optimal Alamo gain, then reduced
/// to at most `order * n` generators: contains z ∩ S. [`Error::Empty`] (z unchanged) when the
/// intersection is certainly empty. Validates shapes and finiteness.
pub fn zonotope_intersect_strip(
    z: &mut Zonotope,
    order: usize,
    d: &DVector<f64>,
    y: f64,
    e: f64,
) -> Result<()> {
    crate::check::length(d.len(), z.dim(), "strip normal")?;
    crate::check::finite_vector(d, "strip normal")?;
    crate::check::finite_scalar(y, "strip value")?;
    crate::check::finite_scalar(e, "strip half-width")?;
    crate::check::nonnegative(e, "strip half-width")?;
    if order == 0 {
        return Err(Error::Invalid("zonotope order must be at least 1".into()));
    }
    let mut work = ZonoWork::default();
    work.load(z);
    work.intersect_slab(d.as_slice(), y, e)?;
    work.reduce(order * z.dim())?;
    work.store(z)
}

#[cfg(test)]
mod tests;
