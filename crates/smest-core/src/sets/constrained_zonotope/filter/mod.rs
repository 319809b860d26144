//! The constrained-zonotope filter of SPEC 2: the recursion (2.20)-(2.21) on constrained
//! zonotopes (Scott, Raimondo, Marseglia, Braatz, Automatica 69, 2016), exact up to the
//! complexity bound.
//!
//! - Time update (2.20): the exact image A Z + B u (Scott et al., Proposition 1) plus the
//!   noise generators W = G diag(eps_w) with zero constraint columns (the Minkowski sum).
//! - Measurement update (2.21): each strip |d'x - y| <= e intersected exactly (Scott et al.,
//!   Proposition 1, generalized intersection): one new generator column (zero in G, -e in the
//!   new row) and one new constraint row d'G xi - e s = y - d'c.
//! - Complexity ([`CzLimits`]): at most `constraints` rows, by constraint elimination
//!   ([`reduce`]: Gauss-Jordan pivot, the variable chosen by interval propagation, Scott et al.
//!   4.2), and at most `generators` columns, by reducing the lifted zonotope [G; A] (Scott et
//!   al. 4.3) with the zonotope filter's parallelotope-frame reduction, then unlifted. Both
//!   contain their input.
//!
//! Floating point: a set under update is
//! `{c + G xi : |xi|_inf <= 1, |A xi - b| <= slack} ⊕ B(0, err)`. Every kernel adds the
//! a-priori bound of its own rounding to `err` (errors in c and G, x-space) or to `slack`
//! (errors in A and b: the exactly feasible xi then satisfies the computed rows only up to
//! `slack`). Before a set is stored both are absorbed by the lifted reduction ([`reduce`]) as
//! the box B(0, (err, slack)) of the lifted space: `err` as x-space noise, `slack` as
//! A xi + diag(slack) s = b with s free in the box. So every stored set contains the exact
//! result.

mod reduce;

use nalgebra::{DMatrix, DVector};

use super::hull::{propagate, Propagation, PROPAGATION_SWEEPS};
use super::ConstrainedZonotope;
use crate::rounding::gamma;
use crate::{Error, Result};

/// Default generator order: at most `DEFAULT_ORDER * n` generators (measured, benches/README.md).
pub const DEFAULT_ORDER: usize = 32;
/// Default constraint budget per state dimension: at most `DEFAULT_CONSTRAINTS_PER_DIM * n`
/// constraint rows (measured, benches/README.md).
pub const DEFAULT_CONSTRAINTS_PER_DIM: usize = 12;

/// The complexity bound of the filter's sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CzLimits {
    /// Most generators (columns of G).
    pub generators: usize,
    /// Most constraints (rows of A).
    pub constraints: usize,
}

impl CzLimits {
    /// The limits for dimension n: `order * n` generators and `constraints` rows. The
    /// lifted reduction keeps a parallelotope part of n + constraints generators and needs one
    /// more: errors unless `order * n >= n + constraints + 1`.
    pub fn new(n: usize, order: usize, constraints: usize) -> Result<Self> {
        let generators = order.saturating_mul(n);
        if order == 0 || generators < n + constraints + 1 {
            return Err(Error::Invalid(format!(
                "constrained zonotope: order * n = {generators} generators must be at least \
                 n + constraints + 1 = {} (n = {n}, constraints = {constraints})",
                n + constraints + 1
            )));
        }
        Ok(CzLimits {
            generators,
            constraints,
        })
    }
}

/// A constrained zonotope under update, with its pending rounding bounds (module doc).
#[derive(Debug, Clone)]
pub(crate) struct CzWork {
    c: DVector<f64>,
    g: DMatrix<f64>,
    a: DMatrix<f64>,
    b: DVector<f64>,
    err: Vec<f64>,
    slack: Vec<f64>,
    /// The propagation of the current rows, when [`Self::check_nonempty`] computed it and
    /// nothing changed since (the first pivot choice reuses it: identical results).
    propagation: Option<Propagation>,
}

impl CzWork {
    /// Start from `z` (no pending error).
    pub(crate) fn load(z: &ConstrainedZonotope) -> Self {
        CzWork {
            c: z.center.clone(),
            g: z.generators.clone(),
            a: z.constraints.clone(),
            b: z.rhs.clone(),
            err: vec![0.0; z.dim()],
            slack: vec![0.0; z.rhs.len()],
            propagation: None,
        }
    }

    /// The set, once the pending errors are generators ([`Self::reduce`] does it). Errors on
    /// overflow.
    pub(crate) fn store(self) -> Result<ConstrainedZonotope> {
        debug_assert!(self.err.iter().chain(&self.slack).all(|e| *e == 0.0));
        ConstrainedZonotope::new(self.c, self.g, self.a, self.b).map_err(|_| Error::Overflow {
            what: "constrained zonotope",
        })
    }

    fn dim(&self) -> usize {
        self.c.len()
    }

    /// `Z <- A Z + drift` (exact image, Scott et al. Proposition 1; constraints unchanged);
    /// the rounding of A c, A G (within gamma_{n+2} |A| (|c| + |G| 1)) and the image of the
    /// pending error go to `err`. Cost O(n^2 m).
    fn linear_map(&mut self, a: &DMatrix<f64>, drift: &[f64], drift_err: &[f64]) {
        let n = self.dim();
        let gn = gamma(n + 2);
        let mut v: Vec<f64> = self.c.iter().map(|x| x.abs()).collect();
        for col in self.g.column_iter() {
            for (vi, x) in v.iter_mut().zip(col.iter()) {
                *vi += x.abs();
            }
        }
        let mut err = vec![0.0; n];
        for i in 0..n {
            let mut e = 0.0;
            for j in 0..n {
                e += a[(i, j)].abs() * (gn * v[j] + self.err[j]);
            }
            err[i] = (e + gn * drift[i].abs() + drift_err[i]) * (1.0 + gamma(n + 4));
        }
        let mut c = a * &self.c;
        for i in 0..n {
            c[i] += drift[i];
        }
        self.c = c;
        self.g = a * &self.g;
        self.err = err;
    }

    /// Append the nonzero columns of `w` (n x q) as generators with zero constraint columns:
    /// the Minkowski sum with Z(W, 0) (exact).
    fn append_noise(&mut self, w: &DMatrix<f64>) {
        self.propagation = None;
        for col in w.column_iter() {
            if col.iter().any(|x| *x != 0.0) {
                let m = self.g.ncols();
                self.g = std::mem::take(&mut self.g).insert_column(m, 0.0);
                self.g.set_column(m, &col);
                self.a = std::mem::take(&mut self.a).insert_column(m, 0.0);
            }
        }
    }

    /// Intersect with the strip |d'x - y| <= e exactly (Scott et al., generalized
    /// intersection): the row `d'G xi - E s = y - d'c` with a new variable s, where
    /// `E = e + |d|'err + tau` covers the pending x-space error and the rounding `tau` of d'G and
    /// y - d'c, so the exactly feasible points satisfy the computed row. E = 0 (a zero-width
    /// strip without error) adds the row alone. With `check`, [`Error::Empty`] when the
    /// interval propagation then proves the set empty. Cost O(n m), plus O(sweeps k m) with
    /// `check`.
    fn intersect_strip(&mut self, d: &[f64], y: f64, e: f64, check: bool) -> Result<()> {
        self.propagation = None;
        let (n, m) = self.g.shape();
        let (mut row, mut mag) = (vec![0.0; m], 0.0f64);
        for (l, col) in self.g.column_iter().enumerate() {
            let mut s = 0.0;
            for i in 0..n {
                s += d[i] * col[i];
                mag += (d[i] * col[i]).abs();
            }
            row[l] = s;
        }
        let (mut rhs, mut derr) = (y, 0.0f64);
        mag += y.abs();
        for i in 0..n {
            rhs -= d[i] * self.c[i];
            mag += (d[i] * self.c[i]).abs();
            derr += d[i].abs() * self.err[i];
        }
        let tau = gamma(n + 2) * mag;
        let width = (e + derr + tau) * (1.0 + gamma(n + 4));
        if !width.is_finite() || !rhs.is_finite() || row.iter().any(|v| !v.is_finite()) {
            return Err(Error::Overflow {
                what: "constrained zonotope",
            });
        }
        let k = self.a.nrows();
        self.a = std::mem::take(&mut self.a).insert_row(k, 0.0);
        for (l, v) in row.iter().enumerate() {
            self.a[(k, l)] = *v;
        }
        self.b = std::mem::take(&mut self.b).insert_row(k, rhs);
        self.slack.push(0.0);
        if width > 0.0 {
            self.g = std::mem::take(&mut self.g).insert_column(m, 0.0);
            self.a = std::mem::take(&mut self.a).insert_column(m, 0.0);
            self.a[(k, m)] = -width;
        }
        if check {
            self.check_nonempty()?;
        }
        Ok(())
    }

    /// [`Error::Empty`] when interval propagation proves the set empty. Cost O(sweeps k m).
    /// Keeps the propagation for the next pivot choice.
    fn check_nonempty(&mut self) -> Result<()> {
        let p = propagate(&self.a, self.b.as_slice(), &self.slack, PROPAGATION_SWEEPS)?;
        self.propagation = Some(p);
        Ok(())
    }

    /// The strips |d_i'x - y_i| <= eps_v_i intersected exactly, one at a time, then one
    /// emptiness check by propagation over all the new rows (the check after the last strip
    /// sees every row, so it proves emptiness whenever a per-strip check would). Only when it
    /// fails are the strips redone from `redo()` with a check after each, to name the
    /// measurement whose strip made the set certifiably empty. Cost O(m n r + sweeps k r).
    fn intersect_strips(
        &mut self,
        rows: &[DVector<f64>],
        y: &DVector<f64>,
        eps_v: &DVector<f64>,
        redo: impl Fn() -> CzWork,
    ) -> Result<()> {
        for (i, d) in rows.iter().enumerate() {
            self.intersect_strip(d.as_slice(), y[i], eps_v[i], false)
                .map_err(|e| e.at_measurement(i))?;
        }
        if rows.is_empty() || self.check_nonempty().is_ok() {
            return Ok(());
        }
        let mut again = redo();
        for (i, d) in rows.iter().enumerate() {
            again
                .intersect_strip(d.as_slice(), y[i], eps_v[i], true)
                .map_err(|e| e.at_measurement(i))?;
        }
        Err(Error::empty().at_measurement(rows.len() - 1))
    }
}

/// The time update (2.20) on `z`: CZ(A G, A c + B u, A, b) ⊕ Z(W, 0), reduced to `limits`.
/// Contains the exact set. Cost O(n^2 (m + p) + n q) plus the reduction.
pub(crate) fn time_update(
    z: &ConstrainedZonotope,
    limits: CzLimits,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    u: &DVector<f64>,
    w: &DMatrix<f64>,
) -> Result<ConstrainedZonotope> {
    let mut work = CzWork::load(z);
    work.map_and_add_noise(a, b, u, w);
    work.reduce(limits)?;
    work.store()
}

impl CzWork {
    /// `Z <- A Z + B u ⊕ Z(W, 0)` (exact, rounding bounds pending), not reduced.
    fn map_and_add_noise(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        u: &DVector<f64>,
        w: &DMatrix<f64>,
    ) {
        let n = self.dim();
        let (mut bu, mut bu_err) = (vec![0.0; n], vec![0.0; n]);
        let gp = gamma(u.len() + 2);
        for i in 0..n {
            let mut mag = 0.0;
            for j in 0..u.len() {
                let v = b[(i, j)] * u[j];
                bu[i] += v;
                mag += v.abs();
            }
            bu_err[i] = gp * mag;
        }
        self.linear_map(a, &bu, &bu_err);
        self.append_noise(w);
    }
}

/// The measurement update (2.21) on `z`: the strips |y_i - d_i'x| <= eps_v_i intersected
/// exactly one at a time, then the reduction to `limits`. [`Error::Empty`] names the
/// measurement whose strip made the set certifiably empty (`z` is not changed).
pub(crate) fn measurement_update(
    z: &ConstrainedZonotope,
    limits: CzLimits,
    rows: &[DVector<f64>],
    y: &DVector<f64>,
    eps_v: &DVector<f64>,
) -> Result<ConstrainedZonotope> {
    let mut work = CzWork::load(z);
    work.intersect_strips(rows, y, eps_v, || CzWork::load(z))?;
    work.reduce(limits)
        .map_err(|e| e.at_measurement(rows.len().saturating_sub(1)))?;
    work.store()
}

/// `z` reduced to `limits` (constraint elimination, then the lifted generator reduction):
/// contains `z`.
pub(crate) fn reduce_to(z: &ConstrainedZonotope, limits: CzLimits) -> Result<ConstrainedZonotope> {
    if z.generators.ncols() <= limits.generators && z.constraints.nrows() <= limits.constraints {
        return Ok(z.clone());
    }
    let mut work = CzWork::load(z);
    work.reduce(limits)?;
    work.store()
}

#[cfg(test)]
mod tests;
