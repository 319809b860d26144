//! Complexity reduction of a constrained zonotope (Scott et al. 2016, sections 4.2-4.3), both
//! steps containing their input:
//!
//! - **Constraint elimination**: a Gauss-Jordan pivot on row i, column j removes the row and
//!   the variable xi_j (x = c + G xi - λ (a_i'xi - b_i), λ = G_j / a_ij, and the same for the
//!   other rows). Dropping the bound |xi_j| <= 1 can only enlarge the set; it is exact when the
//!   bound is implied by the constraints. The variable is the one of least estimated loss
//!   `r_j |G_j|_2`, with `r_j = max(0, R_j - 1)` the excess of the interval of xi_j implied by
//!   the constraints (interval propagation, Scott et al.'s R_j: `r_j = 0` means an exact
//!   elimination); a column with G_j = 0 (a strip's own column, whose elimination drops the
//!   strip) by `r_j |[G_j; σ A_j]|_2`, σ the row scale below. Measured against the lifted size
//!   for every column: mean ratio 1.72 against 4.43 (benches/README.md). The pivot row is the
//!   one where |a_ij| is largest relative to the row.
//! - **Generator reduction**: the lifted zonotope Z([G; σA], (c, -σb)) (Scott et al.,
//!   Proposition 6: x is in the set iff (x, 0) is in it), rows of A scaled by σ_r, a power of
//!   two near `max_i |G_i|_1 / |A_r|_1` (exact, so that a constraint counts in units of the
//!   set's width), is reduced by the zonotope filter's reduction (the parallelotope part of
//!   n + k generators chosen as a well-conditioned frame absorbs the others by Theorem 2.5,
//!   [`crate::sets::zonotope::filter`]), then split back. It contains the lifted zonotope, so
//!   the result contains the set. Measured against Girard's box ("Reachability of uncertain
//!   linear systems using zonotopes", HSCC 2005) in the lifted space, which wraps on rotations:
//!   mean ratio 1.23 against 6.23 (order 16, 4 n rows).
//!
//! Rounding: each pivot's error goes to `err` (x rows) and `slack` (constraint rows), with
//! the a-priori bound `gamma_2 (|g| + |λ a|)` per updated entry, and the residual of the
//! eliminated column; the reduction absorbs both as the box B(0, (err, σ slack)) of the
//! lifted space, so the stored set has no pending error.

use nalgebra::DMatrix;

use super::{CzLimits, CzWork};
use crate::rounding::gamma;
use crate::sets::constrained_zonotope::hull::{propagate, PROPAGATION_SWEEPS};
use crate::sets::zonotope::filter::reduce_generators_with_error;
use crate::{Error, Result};

impl CzWork {
    /// Both reductions (module doc) and the pending errors made generators: at most
    /// `limits.constraints` rows and `limits.generators` columns. [`Error::Empty`] when the
    /// propagation proves the set empty; [`Error::Overflow`] on non-finite values.
    pub(crate) fn reduce(&mut self, limits: CzLimits) -> Result<()> {
        let finite = |m: &DMatrix<f64>| m.iter().all(|v| v.is_finite());
        let ok = finite(&self.g)
            && finite(&self.a)
            && self.c.iter().chain(self.b.iter()).all(|v| v.is_finite())
            && self.err.iter().chain(&self.slack).all(|v| v.is_finite());
        if !ok {
            return Err(Error::Overflow {
                what: "constrained zonotope",
            });
        }
        while self.a.nrows() > limits.constraints {
            let (i, j) = self.choose_pivot()?;
            self.eliminate(i, j);
        }
        self.reduce_generators(limits)
    }

    /// σ_r of the module doc: the scale of constraint row r in the lifted space.
    fn row_scales(&self) -> Vec<f64> {
        let width = self
            .g
            .row_iter()
            .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        self.a
            .row_iter()
            .map(|r| {
                let s: f64 = r.iter().map(|v| v.abs()).sum();
                if s > 0.0 {
                    width / s
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// The pivot (row, column) of least estimated loss (module doc).
    fn choose_pivot(&mut self) -> Result<(usize, usize)> {
        let p = match self.propagation.take() {
            Some(p) => p,
            None => propagate(&self.a, self.b.as_slice(), &self.slack, PROPAGATION_SWEEPS)?,
        };
        // The row scales only for columns with no x part (computed on first use).
        let mut sigma: Option<Vec<f64>> = None;
        let (k, m) = self.a.shape();
        let row_max: Vec<f64> = self.a.row_iter().map(|r| r.amax()).collect();
        let mut best: Option<(f64, f64, usize, usize)> = None;
        for j in 0..m {
            // The pivot row: largest |a_ij| relative to its row.
            let mut piv: Option<(f64, usize)> = None;
            for i in 0..k {
                let v = self.a[(i, j)].abs();
                if v > 0.0 && row_max[i] > 0.0 {
                    let rel = v / row_max[i];
                    if piv.is_none_or(|(r, _)| rel > r) {
                        piv = Some((rel, i));
                    }
                }
            }
            let Some((rel, i)) = piv else { continue };
            let (lo, hi) = p.implied[j];
            let excess = ((-lo).max(hi) - 1.0).max(0.0);
            // Loss of dropping |xi_j| <= 1: the excess times the x-space size of the
            // generator; a column with no x part (a strip's own column) by its lifted size.
            let gn = self.g.column(j).norm();
            let size = if gn > 0.0 {
                gn
            } else {
                let sigma = sigma.get_or_insert_with(|| self.row_scales());
                (0..k)
                    .map(|r| (sigma[r] * self.a[(r, j)]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            };
            let cost = if excess == 0.0 { 0.0 } else { excess * size };
            let better = match best {
                None => true,
                Some((c, r, _, _)) => cost < c || (cost == c && rel > r),
            };
            if better && cost.is_finite() {
                best = Some((cost, rel, i, j));
            }
        }
        match best {
            Some((_, _, i, j)) => Ok((i, j)),
            // Every row is zero: drop the last one (it constrains no variable; its slack
            // or right-hand side was checked by the propagation), through any column.
            None => Ok((k - 1, usize::MAX)),
        }
    }

    /// Eliminate row `i` through column `j` (module doc), rounding into `err` and `slack`.
    /// `j == usize::MAX`: row `i` is zero and is dropped alone (exact: the propagation
    /// accepted it).
    fn eliminate(&mut self, i: usize, j: usize) {
        self.propagation = None;
        if j != usize::MAX {
            let (n, m) = self.g.shape();
            let k = self.a.nrows();
            let pivot: Vec<f64> = self.a.row(i).iter().copied().collect();
            let (bi, si) = (self.b[i], self.slack[i]);
            let fix = 1.0 + gamma(m + 8);
            for r in 0..n {
                let lam = self.g[(r, j)] / pivot[j];
                if lam != 0.0 {
                    let e = subtract_pivot_row(
                        &mut self.g,
                        r,
                        &pivot,
                        j,
                        lam,
                        &mut self.c[r],
                        lam * bi,
                    );
                    self.err[r] = (self.err[r] + lam.abs() * si + e) * fix;
                }
            }
            for q in (0..k).filter(|&q| q != i) {
                let mu = self.a[(q, j)] / pivot[j];
                if mu != 0.0 {
                    let e =
                        subtract_pivot_row(&mut self.a, q, &pivot, j, mu, &mut self.b[q], -mu * bi);
                    self.slack[q] = (self.slack[q] + mu.abs() * si + e) * fix;
                }
            }
            self.g = std::mem::take(&mut self.g).remove_column(j);
            self.a = std::mem::take(&mut self.a).remove_column(j);
        }
        self.a = std::mem::take(&mut self.a).remove_row(i);
        self.b = std::mem::take(&mut self.b).remove_row(i);
        self.slack.remove(i);
    }

    /// The generator reduction to `limits.generators` columns (module doc), the pending `err`
    /// and `slack` joining it. Exact when nothing is dropped.
    fn reduce_generators(&mut self, limits: CzLimits) -> Result<()> {
        self.propagation = None;
        let (n, m) = self.g.shape();
        let k = self.a.nrows();
        let pending = self.err.iter().chain(&self.slack).any(|e| *e != 0.0);
        if m <= limits.generators && !pending {
            return Ok(());
        }
        // Row scales rounded to powers of two: scaling and unscaling are exact.
        let scale: Vec<f64> = self
            .row_scales()
            .iter()
            .map(|&s| {
                if s > 0.0 && s.is_finite() {
                    2f64.powi(s.log2().round() as i32)
                } else {
                    1.0
                }
            })
            .collect();
        let mut lifted = DMatrix::zeros(n + k, m);
        lifted.rows_mut(0, n).copy_from(&self.g);
        for r in 0..k {
            for j in 0..m {
                lifted[(n + r, j)] = self.a[(r, j)] * scale[r];
            }
        }
        let mut err: Vec<f64> = self.err.clone();
        err.extend(self.slack.iter().zip(&scale).map(|(s, f)| s * f));
        let reduced = reduce_generators_with_error(&lifted, &err, limits.generators)?;
        let r = reduced.ncols();
        let mut g = reduced.rows(0, n).clone_owned();
        let mut a = DMatrix::zeros(k, r);
        for row in 0..k {
            for j in 0..r {
                a[(row, j)] = reduced[(n + row, j)] / scale[row];
            }
        }
        // Zero columns (padding of the parallelotope part) carry nothing.
        let keep: Vec<usize> = (0..r)
            .filter(|&j| {
                g.column(j)
                    .iter()
                    .chain(a.column(j).iter())
                    .any(|v| *v != 0.0)
            })
            .collect();
        if keep.len() < r {
            g = g.select_columns(&keep);
            a = a.select_columns(&keep);
        }
        if !v_finite(&g) || !v_finite(&a) {
            return Err(Error::Overflow {
                what: "constrained zonotope",
            });
        }
        self.g = g;
        self.a = a;
        self.err.iter_mut().for_each(|e| *e = 0.0);
        self.slack.iter_mut().for_each(|e| *e = 0.0);
        Ok(())
    }
}

/// Row `r` of `m` minus `mult` times the pivot row (column `j`, the eliminated one, left as
/// it is: the caller drops it), and `rhs += rhs_delta` (the matching move of c or b). Returns
/// the bound of what this leaves unaccounted for: the rounding of every updated entry and of
/// `rhs` (`gamma_2 (|old| + |mult a|)` each) and the exact residual `|m_rj - mult a_ij|` of
/// the dropped column (rounded up by the same bound). Cost O(m).
fn subtract_pivot_row(
    m: &mut DMatrix<f64>,
    r: usize,
    pivot: &[f64],
    j: usize,
    mult: f64,
    rhs: &mut f64,
    rhs_delta: f64,
) -> f64 {
    let g2 = gamma(2);
    let mut mag = rhs.abs() + rhs_delta.abs();
    *rhs += rhs_delta;
    for (l, &al) in pivot.iter().enumerate() {
        if l != j && al != 0.0 {
            let old = m[(r, l)];
            mag += old.abs() + (mult * al).abs();
            m[(r, l)] = old - mult * al;
        }
    }
    let mj = m[(r, j)];
    let resid = (mj - mult * pivot[j]).abs() + g2 * (mj.abs() + (mult * pivot[j]).abs());
    g2 * mag + resid
}

fn v_finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}
