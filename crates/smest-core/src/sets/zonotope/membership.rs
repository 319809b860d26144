//! Certified zonotope membership: the distance `dist(d) = min { |G a - d|_inf : |a|_inf <= 1 }`
//! of a point `d` (relative to the center) to the zonotope Z(G, 0), decided against a tolerance
//! by two certificates that are checked in floating point with a-priori rounding bounds:
//!
//! - **inside**: coefficients `a` with `|a|_inf <= 1` and `|G a - d|_inf <= tol`, the residual
//!   evaluated with its rounding bound (so `dist(d) <= tol` exactly);
//! - **outside**: a direction `w` with `w'd - sum_j |w'g_j| > tol |w|_1`, evaluated rounded
//!   against the test. For every `|a|_inf <= 1`, Hölder gives
//!   `|w|_1 |G a - d|_inf >= w'(d - G a) >= w'd - sum_j |w'g_j|`, so `dist(d) > tol` exactly
//!   (weak duality of the LP below; the certificate idea of Neumaier and Shcherbina, "Safe
//!   bounds in linear and mixed-integer linear programming", Math. Program. 99, 2004).
//!
//! Both come from one exact-vertex solve of the LP `min s : -s <= (G a - d)_i <= s,
//! |a_j| <= 1` by a dense bounded-variable primal simplex (Dantzig pricing, Bland's rule after a
//! stall), the basic solution and the simplex multipliers recomputed from the final basis by
//! LU. An interior-point answer (clarabel's, 1e-8 accurate) could not separate points on the
//! boundary of Z from points `tol` outside; a vertex of the LP can. Measured (this crate's
//! `zonotope_filter` tests): the interior-point test rejected 58 of 4800 filter states whose
//! truth an independent simplex (HiGHS) places within 1e-15 of Z; this test accepts them all.

use nalgebra::{DMatrix, DVector};

use crate::rounding::gamma;

/// The outcome of [`decide`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Membership {
    /// `dist(d) <= tol`, certified by coefficients.
    Inside,
    /// `dist(d) > tol`, certified by a separating direction.
    Outside,
    /// Neither certificate held: `dist(d)` is within the rounding of the final basis of `tol`.
    Undecided,
}

/// Whether `|G a - d|_inf <= tol` is certified for the coefficients `a` (clamped to the cube):
/// every residual plus the a-priori bound of its rounding, `gamma_{m+1} (|d_i| + sum_j |g_ij a_j|)`.
fn certifies_inside(g: &DMatrix<f64>, d: &DVector<f64>, a: &[f64], tol: f64) -> bool {
    let (n, m) = g.shape();
    let gm = gamma(m + 2);
    (0..n).all(|i| {
        let (mut r, mut mag) = (d[i], d[i].abs());
        for j in 0..m {
            let v = g[(i, j)] * a[j];
            r -= v;
            mag += v.abs();
        }
        r.abs() + gm * mag <= tol
    })
}

/// Whether the direction `w` certifies `dist(d) > tol`: `w'd - sum_j |w'g_j|`, lowered by the
/// a-priori bound of its rounding, exceeds `tol |w|_1`, raised by its own.
fn certifies_outside(g: &DMatrix<f64>, d: &DVector<f64>, w: &[f64], tol: f64) -> bool {
    let (n, m) = g.shape();
    let (mut p, mut mag) = (0.0f64, 0.0f64);
    for i in 0..n {
        p += w[i] * d[i];
        mag += (w[i] * d[i]).abs();
    }
    let mut h = 0.0f64;
    for j in 0..m {
        let (mut s, mut sm) = (0.0f64, 0.0f64);
        for i in 0..n {
            let v = w[i] * g[(i, j)];
            s += v;
            sm += v.abs();
        }
        h += s.abs();
        mag += sm;
    }
    let norm1: f64 = w.iter().map(|v| v.abs()).sum();
    let err = 2.0 * gamma(n + m + 2) * (mag + h);
    norm1 > 0.0 && p - h - err > tol * norm1 * (1.0 + gamma(n + 1))
}

/// Decide `dist(d) <= tol` for `d` in R^n and the n x m generators `g` (module doc).
/// Cost: O((n + m)^2 n) per simplex iteration, a few dozen iterations for the filter's sets.
pub(crate) fn decide(g: &DMatrix<f64>, d: &DVector<f64>, tol: f64) -> Membership {
    let m = g.ncols();
    let zero = vec![0.0; m];
    if certifies_inside(g, d, &zero, tol) {
        return Membership::Inside;
    }
    // Scale the data to unit magnitude (exact: a power of two), the tolerance with it.
    let amax = g.amax().max(d.amax());
    if amax == 0.0 || !amax.is_finite() {
        return Membership::Undecided;
    }
    let scale = 2f64.powi(-(amax.log2().ceil() as i32));
    let gs = g * scale;
    let ds = d * scale;
    let tols = tol * scale;
    let lp = InfDistanceLp::new(&gs, &ds);
    let (a, w) = lp.solve();
    if certifies_inside(&gs, &ds, &a, tols) {
        return Membership::Inside;
    }
    if certifies_outside(&gs, &ds, &w, tols) {
        return Membership::Outside;
    }
    Membership::Undecided
}

/// Lower and upper bounds of the variables (upper may be +inf).
const INF: f64 = f64::INFINITY;

/// `min s : G a - s 1 + t+ = d, -G a - s 1 + t- = -d, -1 <= a <= 1, s, t+, t- >= 0` in a
/// dense tableau: variables `a` (0..m), `s` (m), `t+` (m+1..m+1+n), `t-` (then n more).
struct InfDistanceLp {
    n: usize,
    m: usize,
    /// The constraint matrix (2n x (m + 1 + 2n)) and right-hand side.
    a: DMatrix<f64>,
    b: DVector<f64>,
}

impl InfDistanceLp {
    fn new(g: &DMatrix<f64>, d: &DVector<f64>) -> Self {
        let (n, m) = g.shape();
        let cols = m + 1 + 2 * n;
        let mut a = DMatrix::zeros(2 * n, cols);
        let mut b = DVector::zeros(2 * n);
        for i in 0..n {
            for j in 0..m {
                a[(i, j)] = g[(i, j)];
                a[(n + i, j)] = -g[(i, j)];
            }
            a[(i, m)] = -1.0;
            a[(n + i, m)] = -1.0;
            a[(i, m + 1 + i)] = 1.0;
            a[(n + i, m + 1 + n + i)] = 1.0;
            b[i] = d[i];
            b[n + i] = -d[i];
        }
        InfDistanceLp { n, m, a, b }
    }

    fn bounds(&self, j: usize) -> (f64, f64) {
        if j < self.m {
            (-1.0, 1.0)
        } else {
            (0.0, INF)
        }
    }

    /// The simplex from the basis {s, all slacks but the tightest} with `a = 0`: returns the
    /// coefficients `a` and the direction `w = y+ - y-` (the multipliers of the two row
    /// blocks), both recomputed from the final basis.
    fn solve(&self) -> (Vec<f64>, Vec<f64>) {
        let (n, m) = (self.n, self.m);
        let rows = 2 * n;
        let cols = m + 1 + rows;
        let mut t = self.a.clone();
        let mut beta = self.b.clone(); // values of the basic variables
        let mut basis: Vec<usize> = (m + 1..cols).collect();
        let mut x = vec![0.0; cols]; // values of every variable (a = 0 to start)
                                     // Let s enter at the row of the most negative slack.
        let (r0, v0) = (0..rows).fold(
            (0, INF),
            |acc, i| if beta[i] < acc.1 { (i, beta[i]) } else { acc },
        );
        if v0 < 0.0 {
            pivot(&mut t, &mut beta, r0, m);
            basis[r0] = m;
        }
        for (i, &bv) in basis.iter().enumerate() {
            x[bv] = beta[i];
        }
        let cost = |j: usize| if j == m { 1.0 } else { 0.0 };
        let max_iter = 50 * (rows + cols);
        let mut stall = 0usize;
        for _ in 0..max_iter {
            // Reduced costs of the nonbasic variables.
            let mut in_basis = vec![false; cols];
            for &bv in &basis {
                in_basis[bv] = true;
            }
            let bland = stall > rows;
            let mut enter: Option<(usize, f64)> = None;
            let mut best = 0.0;
            for j in 0..cols {
                if in_basis[j] {
                    continue;
                }
                let mut dj = cost(j);
                for (i, &bv) in basis.iter().enumerate() {
                    dj -= cost(bv) * t[(i, j)];
                }
                let (lo, hi) = self.bounds(j);
                let dir = if dj < -1e-12 && x[j] < hi {
                    1.0
                } else if dj > 1e-12 && x[j] > lo {
                    -1.0
                } else {
                    continue;
                };
                if bland {
                    enter = Some((j, dir));
                    break;
                }
                if dj.abs() > best {
                    best = dj.abs();
                    enter = Some((j, dir));
                }
            }
            let Some((j, dir)) = enter else {
                break;
            };
            // Ratio test: the entering variable's own range, then every basic variable.
            let (lo, hi) = self.bounds(j);
            let mut theta = if dir > 0.0 { hi - x[j] } else { x[j] - lo };
            let mut leave: Option<(usize, f64)> = None;
            for i in 0..rows {
                let rate = -dir * t[(i, j)]; // d x_B(i) / d theta
                if rate.abs() <= 1e-11 {
                    continue;
                }
                let (blo, bhi) = self.bounds(basis[i]);
                let xb = x[basis[i]];
                let (room, bound) = if rate < 0.0 {
                    ((xb - blo).max(0.0) / -rate, blo)
                } else {
                    ((bhi - xb).max(0.0) / rate, bhi)
                };
                let better = match leave {
                    None => room < theta,
                    Some((li, _)) => {
                        room < theta || (bland && room == theta && basis[i] < basis[li])
                    }
                };
                if better {
                    theta = room;
                    leave = Some((i, bound));
                }
            }
            if !theta.is_finite() {
                break; // unbounded: impossible for s >= 0, so a numerical failure
            }
            stall = if theta == 0.0 { stall + 1 } else { 0 };
            for i in 0..rows {
                x[basis[i]] -= theta * dir * t[(i, j)];
            }
            x[j] += theta * dir;
            match leave {
                None => x[j] = if dir > 0.0 { hi } else { lo }, // bound flip
                Some((r, bound)) => {
                    x[basis[r]] = bound;
                    pivot(&mut t, &mut beta, r, j);
                    basis[r] = j;
                }
            }
        }
        self.recompute(&basis, &x)
    }

    /// The basic solution and the multipliers of `basis`, recomputed by LU from the data
    /// (the tableau's drift does not reach the certificates).
    fn recompute(&self, basis: &[usize], x: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (n, m) = (self.n, self.m);
        let rows = 2 * n;
        let cols = m + 1 + rows;
        let bmat = DMatrix::from_fn(rows, rows, |i, k| self.a[(i, basis[k])]);
        let mut rhs = self.b.clone();
        let mut is_basic = vec![false; cols];
        for &bv in basis {
            is_basic[bv] = true;
        }
        for j in (0..cols).filter(|&j| !is_basic[j] && x[j] != 0.0) {
            for i in 0..rows {
                rhs[i] -= self.a[(i, j)] * x[j];
            }
        }
        let lu = bmat.clone().lu();
        let mut xs = x.to_vec();
        if let Some(xb) = lu.solve(&rhs) {
            for (k, &bv) in basis.iter().enumerate() {
                xs[bv] = xb[k];
            }
        }
        let a: Vec<f64> = xs[..m].iter().map(|v| v.clamp(-1.0, 1.0)).collect();
        let cb = DVector::from_fn(rows, |k, _| if basis[k] == m { 1.0 } else { 0.0 });
        let y = bmat
            .transpose()
            .lu()
            .solve(&cb)
            .unwrap_or_else(|| DVector::zeros(rows));
        let w: Vec<f64> = (0..n).map(|i| y[i] - y[n + i]).collect();
        (a, w)
    }
}

/// Pivot the tableau `(t, beta)` on row `r`, column `j`.
fn pivot(t: &mut DMatrix<f64>, beta: &mut DVector<f64>, r: usize, j: usize) {
    let p = t[(r, j)];
    let cols = t.ncols();
    for k in 0..cols {
        t[(r, k)] /= p;
    }
    beta[r] /= p;
    for i in 0..t.nrows() {
        if i == r {
            continue;
        }
        let f = t[(i, j)];
        if f == 0.0 {
            continue;
        }
        for k in 0..cols {
            let v = t[(r, k)];
            t[(i, k)] -= f * v;
        }
        beta[i] -= f * beta[r];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square: inside, on the boundary, just outside by more than the tolerance.
    #[test]
    fn square_boundary_and_outside() {
        let g = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 1.0, 0.0, 1.0, 1.0]);
        let inside = DVector::from_vec(vec![2.0, 2.0]); // the vertex a = (1, 1, 1)
        assert_eq!(decide(&g, &inside, 1e-12), Membership::Inside);
        let out = DVector::from_vec(vec![2.0, 2.0 + 1e-9]);
        assert_eq!(decide(&g, &out, 1e-12), Membership::Outside);
        let far = DVector::from_vec(vec![-3.0, 5.0]);
        assert_eq!(decide(&g, &far, 1e-12), Membership::Outside);
        let mid = DVector::from_vec(vec![0.3, -1.2]);
        assert_eq!(decide(&g, &mid, 1e-12), Membership::Inside);
    }

    /// Degenerate generators (parallel, zero) in 3-D: a point of the plane they span, and one
    /// off it.
    #[test]
    fn degenerate_generators() {
        let g = DMatrix::from_row_slice(
            3,
            4,
            &[1.0, 2.0, 0.0, 0.0, 1.0, 2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        let on = DVector::from_vec(vec![3.0, 4.0, 0.0]);
        assert_eq!(decide(&g, &on, 1e-12), Membership::Inside);
        let off = DVector::from_vec(vec![0.0, 0.0, 1e-6]);
        assert_eq!(decide(&g, &off, 1e-12), Membership::Outside);
    }
}
