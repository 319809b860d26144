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
//! eliminated column. Both join private columns when the result fits the generator bound
//! (a strip's own column stays private to its row until that row is eliminated, so the
//! slack of the rows usually needs no new column; the x-space error needs up to n), else the
//! generator reduction absorbs them as the box B(0, (err, σ slack)) of the lifted space; so
//! the stored set has no pending error. Measured (benches/README.md, 2026-12-24): the
//! measurement update's lifted reduction only absorbed rounding; with n columns of room left
//! by the time update's reduction it is skipped, -39% instructions per step at the default
//! limits, mean / worst width ratio 1.057 / 1.251 -> 1.066 / 1.279.

use nalgebra::DMatrix;

use super::{CzLimits, CzWork};
use crate::lp::next_up;
use crate::rounding::gamma;
use crate::sets::constrained_zonotope::hull::{propagate, PROPAGATION_SWEEPS};
use crate::sets::zonotope::filter::reduce_generators_with_error;
use crate::{Error, Result};

impl CzWork {
    /// Both reductions (module doc) and the pending errors made generators: at most
    /// `limits.constraints` rows and `limits.generators` columns. With `margin` > 0 (the
    /// filter's updates pass n) and room for it (below), a generator reduction goes down to
    /// `limits.generators - margin`, and an update whose rounding columns fit within the
    /// bound joins them to private columns ([`Self::absorb_pending_within`]) instead of
    /// running the lifted reduction: one lifted reduction per filter step instead of two
    /// (the measurement update's only absorbed the rounding). Otherwise (and for
    /// `margin = 0`) the lifted reduction absorbs the pending errors, dropping generators only
    /// above the bound. [`Error::Empty`] when the propagation proves the set empty;
    /// [`Error::Overflow`] on non-finite values.
    pub(crate) fn reduce(&mut self, limits: CzLimits, margin: usize) -> Result<()> {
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
        // The room kept for the next update's rounding columns, and with it the cheap
        // absorption: only where the room is at most 1/8 of the free budget (measured: at
        // order 16, 8 n rows, n of the 42 free slots cost 1.12 -> 1.18 in the mean width
        // ratio; benches/README.md). Elsewhere the lifted reduction absorbs them.
        let upper = limits.generators;
        let frame = self.g.nrows() + self.a.nrows();
        let free = upper.saturating_sub(self.g.nrows() + limits.constraints);
        let room = if 8 * margin <= free { margin } else { 0 };
        if room > 0 && self.absorb_pending_within(upper)? {
            return Ok(());
        }
        let m = self.g.ncols();
        let target = if m <= upper {
            m
        } else {
            (upper - room).max(frame + 1)
        };
        self.reduce_generators(target)
    }

    /// The pending `err` and `slack` made generators without a reduction, when the result
    /// stays within `cap` columns: each joins a *private* column of its coordinate or row
    /// (an x-axis column `β e_i` with a zero constraint part, or a constraint column `β e_r`
    /// with a zero x part: its variable appears nowhere else), whose magnitude becomes
    /// `|β| + err_i` rounded up — exact, since {β s + t : |s| <= 1, |t| <= e} is the
    /// segment of half-length |β| + e; a coordinate or row without one gets a new private
    /// column. Returns `false` (nothing changed) when that would exceed `cap`. Cost O((n + k) m).
    pub(super) fn absorb_pending_within(&mut self, cap: usize) -> Result<bool> {
        self.propagation = None;
        let (n, m) = self.g.shape();
        let k = self.a.nrows();
        let mut x_private: Vec<Option<usize>> = vec![None; n];
        let mut row_private: Vec<Option<usize>> = vec![None; k];
        for j in 0..m {
            let single = |v: &[f64]| {
                let mut at = None;
                for (i, x) in v.iter().enumerate() {
                    if *x != 0.0 {
                        if at.is_some() {
                            return Err(());
                        }
                        at = Some(i);
                    }
                }
                Ok(at)
            };
            match (
                single(self.g.column(j).as_slice()),
                single(self.a.column(j).as_slice()),
            ) {
                (Ok(Some(i)), Ok(None)) => {
                    x_private[i].get_or_insert(j);
                }
                (Ok(None), Ok(Some(r))) => {
                    row_private[r].get_or_insert(j);
                }
                _ => {}
            }
        }
        let missing = |e: &[f64], p: &[Option<usize>]| {
            e.iter()
                .zip(p)
                .filter(|(e, p)| **e > 0.0 && p.is_none())
                .count()
        };
        let (new_x, new_rows) = (
            missing(&self.err, &x_private),
            missing(&self.slack, &row_private),
        );
        if m + new_x + new_rows > cap {
            return Ok(false);
        }
        let extra = new_x + new_rows;
        if extra > 0 {
            self.g = std::mem::take(&mut self.g).insert_columns(m, extra, 0.0);
            self.a = std::mem::take(&mut self.a).insert_columns(m, extra, 0.0);
        }
        let mut next = m;
        grow_private(&mut self.g, &self.err, &x_private, &mut next);
        grow_private(&mut self.a, &self.slack, &row_private, &mut next);
        if !v_finite(&self.g) || !v_finite(&self.a) {
            return Err(Error::Overflow {
                what: "constrained zonotope",
            });
        }
        self.err.iter_mut().for_each(|e| *e = 0.0);
        self.slack.iter_mut().for_each(|e| *e = 0.0);
        Ok(true)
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
    fn reduce_generators(&mut self, cap: usize) -> Result<()> {
        self.propagation = None;
        let (n, m) = self.g.shape();
        let k = self.a.nrows();
        let pending = self.err.iter().chain(&self.slack).any(|e| *e != 0.0);
        if m <= cap && !pending {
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
        let reduced = reduce_generators_with_error(&lifted, &err, cap)?;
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

/// Row i of `mat`: the bound `bounds[i]` added to the magnitude of its private column
/// (rounded up, the sign kept), or to a new column `*next` (counted up) when it has none.
fn grow_private(
    mat: &mut DMatrix<f64>,
    bounds: &[f64],
    private: &[Option<usize>],
    next: &mut usize,
) {
    for (i, (&e, p)) in bounds.iter().zip(private).enumerate() {
        if e > 0.0 {
            let j = p.unwrap_or_else(|| {
                *next += 1;
                *next - 1
            });
            let v = mat[(i, j)];
            mat[(i, j)] = next_up(v.abs() + e).copysign(if v < 0.0 { -1.0 } else { 1.0 });
        }
    }
}

fn v_finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}
