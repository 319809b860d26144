//! The history LP of [`super::batch_hull`]: its variables and rows ([`Layout`]), its sparse
//! construction ([`history_lp`]) and the dual repair of its certificate
//! ([`Layout::repair_duals`]).

use clarabel::algebra::CscMatrix;
use nalgebra::{DMatrix, DVector};

use crate::filter::LinearModel;
use crate::lp::{next_up, SparseLp};
use crate::rounding::gamma;

/// Triplets of a sparse matrix under construction (exact zeros skipped; no duplicates).
#[derive(Default)]
struct Triplets {
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    b: Vec<f64>,
    b_radius: Vec<f64>,
    m: usize,
}

impl Triplets {
    fn row(&mut self, entries: impl IntoIterator<Item = (usize, f64)>, b: f64, radius: f64) {
        for (j, v) in entries {
            if v != 0.0 {
                self.rows.push(self.m);
                self.cols.push(j);
                self.vals.push(v);
            }
        }
        self.b.push(b);
        self.b_radius.push(radius);
        self.m += 1;
    }
}

/// Where the variables and rows of the history LP of `h` steps live.
/// Variables: `a` (n), `x_0..x_h` (n each), `w_0..w_{h-1}` (the noise inputs with
/// `eps_w > 0`). Equality rows: `x_0 - T a = c` (n); per step the dynamics (n) and the
/// zero-width measurements. Inequality rows: `|a| <= 1` (2n); per step `|w| <= eps_w` (two
/// rows per noise input) and the strips (two rows per measurement of positive width).
pub(super) struct Layout {
    pub(super) n: usize,
    pub(super) h: usize,
    /// Noise inputs kept (eps_w > 0).
    noise: Vec<usize>,
    /// Measurements of zero width (equality rows) and of positive width (two inequalities).
    eq_meas: Vec<usize>,
    ineq_meas: Vec<usize>,
}

impl Layout {
    pub(super) fn new(model: &LinearModel, h: usize) -> Self {
        let (eps_w, eps_v) = (model.eps_w(), model.eps_v());
        Layout {
            n: model.state_dim(),
            h,
            noise: (0..eps_w.len()).filter(|&l| eps_w[l] > 0.0).collect(),
            eq_meas: (0..eps_v.len()).filter(|&r| eps_v[r] == 0.0).collect(),
            ineq_meas: (0..eps_v.len()).filter(|&r| eps_v[r] > 0.0).collect(),
        }
    }
    fn x(&self, k: usize, i: usize) -> usize {
        self.n + k * self.n + i
    }
    fn w(&self, k: usize, l: usize) -> usize {
        self.n + (self.h + 1) * self.n + k * self.noise.len() + l
    }
    fn vars(&self) -> usize {
        self.w(self.h, 0)
    }
    /// First equality row of step k (its n dynamics rows, then its zero-width measurements).
    fn dyn_row(&self, k: usize) -> usize {
        self.n + k * (self.n + self.eq_meas.len())
    }
    fn equalities(&self) -> usize {
        self.dyn_row(self.h)
    }
    /// First inequality row of step k (noise rows, then strip rows).
    fn ineq_row(&self, k: usize) -> usize {
        self.equalities() + 2 * self.n + k * 2 * (self.noise.len() + self.ineq_meas.len())
    }

    /// The dual repair of the certificate: keep the strips' duals (projected on `>= 0`),
    /// drop the duals of the box rows `|a| <= 1`, `|w| <= eps_w` (the certificate minimises
    /// over those boxes exactly), and recompute the equality duals backwards (the adjoint
    /// recursion `lambda_{k-1} = -q_{x_k} + A' lambda_k - C' mu_{k-1}`) so that the dual
    /// residual vanishes on every state variable. The certificate is then the exact dual
    /// function of the LP at the strips' duals (up to rounding, which it encloses).
    pub(super) fn repair_duals(&self, model: &LinearModel, q: &[f64], z: &mut [f64]) {
        let (n, h) = (self.n, self.h);
        let (a, c) = (model.a(), model.c());
        if q.len() != self.vars() || z.len() < self.ineq_row(h) {
            return;
        }
        let e = self.equalities();
        for v in &mut z[e..e + 2 * n] {
            *v = 0.0;
        }
        // zeta_k = C' mu_k (net strip duals of step k, which measures x_{k+1}).
        let mut zeta = vec![DVector::<f64>::zeros(n); h];
        for k in 0..h {
            let base = self.ineq_row(k);
            let nq = self.noise.len();
            for v in &mut z[base..base + 2 * nq] {
                *v = 0.0;
            }
            let mut mu = DVector::<f64>::zeros(c.nrows());
            for (idx, &r) in self.ineq_meas.iter().enumerate() {
                let row = base + 2 * nq + 2 * idx;
                z[row] = z[row].max(0.0);
                z[row + 1] = z[row + 1].max(0.0);
                mu[r] = z[row] - z[row + 1];
            }
            for (idx, &r) in self.eq_meas.iter().enumerate() {
                mu[r] = z[self.dyn_row(k) + n + idx];
            }
            zeta[k] = c.tr_mul(&mu);
        }
        let qx = |k: usize| DVector::from_fn(n, |i, _| q[self.x(k, i)]);
        let mut lambda = -qx(h) - &zeta[h - 1];
        for k in (1..h).rev() {
            z[self.dyn_row(k)..self.dyn_row(k) + n].copy_from_slice(lambda.as_slice());
            lambda = -qx(k) + a.tr_mul(&lambda) - &zeta[k - 1];
        }
        z[self.dyn_row(0)..self.dyn_row(0) + n].copy_from_slice(lambda.as_slice());
        let nu = -qx(0) + a.tr_mul(&lambda);
        z[..n].copy_from_slice(nu.as_slice());
    }
}

/// The LP over the history of `layout.h` steps (see [`Layout`]).
pub(super) fn history_lp(
    model: &LinearModel,
    layout: &Layout,
    t: &DMatrix<f64>,
    c: &DVector<f64>,
    boxes: &[(DVector<f64>, DVector<f64>)],
    inputs: &DMatrix<f64>,
    outputs: &DMatrix<f64>,
) -> SparseLp {
    let (n, h) = (layout.n, layout.h);
    let (a_mat, b_mat, g_mat, c_mat) = (model.a(), model.b(), model.g(), model.c());
    let (eps_w, eps_v) = (model.eps_w(), model.eps_v());
    let noise = &layout.noise;
    let x = |k: usize, i: usize| layout.x(k, i);
    let w = |k: usize, l: usize| layout.w(k, l);
    let nvar = layout.vars();
    let mut tr = Triplets::default();
    // Equalities: x_0 - T a = c; dynamics; zero-width measurements.
    for i in 0..n {
        let e = std::iter::once((x(0, i), 1.0)).chain((0..n).map(|j| (j, -t[(i, j)])));
        tr.row(e, c[i], 0.0);
    }
    for k in 0..h {
        let u = inputs.row(k);
        for i in 0..n {
            // (B u)_i enclosed: value and a bound on its rounding error.
            let (mut s, mut mag) = (0.0, 0.0);
            for j in 0..b_mat.ncols() {
                let p = b_mat[(i, j)] * u[j];
                s += p;
                mag += p.abs();
            }
            let rad = next_up(gamma(b_mat.ncols() + 2) * mag);
            let e = std::iter::once((x(k + 1, i), 1.0))
                .chain((0..n).map(|j| (x(k, j), -a_mat[(i, j)])))
                .chain(
                    noise
                        .iter()
                        .enumerate()
                        .map(|(l, &g)| (w(k, l), -g_mat[(i, g)])),
                );
            tr.row(e, s, rad);
        }
        for r in 0..c_mat.nrows() {
            if eps_v[r] == 0.0 {
                let e = (0..n).map(|j| (x(k + 1, j), c_mat[(r, j)]));
                tr.row(e, outputs[(k, r)], 0.0);
            }
        }
    }
    let equalities = tr.m;
    // Inequalities: |a| <= 1, |w| <= eps_w, the strips |y - C x| <= eps_v (rounded outward).
    for j in 0..n {
        tr.row([(j, 1.0)], 1.0, 0.0);
        tr.row([(j, -1.0)], 1.0, 0.0);
    }
    for k in 0..h {
        for (l, &g) in noise.iter().enumerate() {
            tr.row([(w(k, l), 1.0)], eps_w[g], 0.0);
            tr.row([(w(k, l), -1.0)], eps_w[g], 0.0);
        }
        for r in 0..c_mat.nrows() {
            let (y, e) = (outputs[(k, r)], eps_v[r]);
            if e > 0.0 {
                let row = |sign: f64| (0..n).map(move |j| (x(k + 1, j), sign * c_mat[(r, j)]));
                tr.row(row(1.0), next_up(y + e), 0.0);
                tr.row(row(-1.0), next_up(e - y), 0.0);
            }
        }
    }
    let mut bounds = vec![(-1.0, 1.0); n];
    for (lo, hi) in boxes.iter().take(h + 1) {
        bounds.extend((0..n).map(|i| (lo[i], hi[i])));
    }
    for _ in 0..h {
        bounds.extend(noise.iter().map(|&g| (-eps_w[g], eps_w[g])));
    }
    let a = CscMatrix::new_from_triplets(tr.m, nvar, tr.rows, tr.cols, tr.vals);
    SparseLp {
        a,
        b: tr.b,
        b_radius: tr.b_radius,
        equalities,
        bounds,
    }
}
