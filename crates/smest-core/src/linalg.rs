//! The linear-algebra leaf of the set layer: accurate inverses (the strip form (2.16)),
//! determinants, vertex enumeration, a robust SVD, and the small dot-product and scratch helpers
//! every kernel shares, and the exact membership test of a point in a zonotope (by the dense LP
//! of [`crate::lp`]). Imports nothing from the sets (only `nalgebra`, the error type and the
//! leaf [`crate::lp`]), so that every set file can build on it.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, Dyn, OMatrix, OVector};

use crate::lp::DenseLp;
use crate::{Error, Result};

/// Largest dimension for which [`crate::IntervalBox::vertices`] and `Parallelotope::vertices` enumerate.
pub const MAX_VERTEX_DIM: usize = 16;

/// Largest accepted column-equilibrated residual bound
/// `max (|(P T - I)_jl| + gamma_{n+3} (|P| |T|)_jl) |t_j|_1 / |t_l|_1` of a computed inverse P
/// (the computed residual plus the bound on its own rounding, so the test is certified). Beyond it T is numerically singular: its computed inverse is not a
/// reliable strip form (it would mis-size the rounding margins and `contains`), and the set is
/// handled as degenerate. The measure is invariant under column scaling of T, so a badly
/// scaled but well-conditioned T (a box with widths 1 and 1e-12) keeps its strip form.
const INVERSE_TOLERANCE: f64 = 1e-6;

/// T^-1 when it exists, is finite and is accurate (see [`INVERSE_TOLERANCE`]).
pub(crate) fn invert<D: Dim>(t: &OMatrix<f64, D, D>) -> Option<OMatrix<f64, D, D>>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    invert_certified(t).map(|(p, _)| p)
}

/// [`invert`] with the certificate of the result (see [`InverseCertificate`]).
pub(crate) fn invert_certified<D: Dim>(
    t: &OMatrix<f64, D, D>,
) -> Option<(OMatrix<f64, D, D>, InverseCertificate<D>)>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let inv = approximate_inverse(t)?;
    let cert = InverseCertificate::new(&inv, t)?;
    Some((inv, cert))
}

/// A finite computed inverse of T, without a certificate (an approximation: for coordinates
/// whose residual the caller bounds itself, or a strip form certified before use). Cost O(n^3).
pub(crate) fn approximate_inverse<D: Dim>(t: &OMatrix<f64, D, D>) -> Option<OMatrix<f64, D, D>>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    if t.as_slice().iter().any(|v| !v.is_finite()) {
        return None;
    }
    // Invert T / s for a power of two s near its largest entry (exact scaling): the small-n
    // closed forms go through det T, which would under- or overflow for sets of extreme size.
    let amax = t.as_slice().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if amax == 0.0 {
        return None;
    }
    let s = 2f64.powi((amax.log2().round() as i32).clamp(-1000, 1000));
    (t * (1.0 / s))
        .try_inverse()
        .map(|m| m * (1.0 / s))
        .filter(|inv| inv.as_slice().iter().all(|x| x.is_finite()))
}

/// A certified bound on the exact inverse of T obtained from an approximate inverse P (the
/// strip form (2.16), whatever its history): built in O(n^3) from the residual P T - I, it
/// bounds `|T'^-1| e` in O(n^2) for the column-scaled matrix `T' = fl(T diag s)` of the
/// rounding absorption (see [`InverseCertificate::absorption_bound`]).
///
/// Derivation (cn_l = column 1-norms of T; any positive weights would do). Computed
/// `C = fl(P T)` and `M = fl(|P| |T|)` give the rigorous entrywise bound
/// `r_il = |C_il - delta_il| + gamma_{n+3} M_il >= |(P T - I)_il| + u (|P| |T|)_il` (the
/// `u |P| |T|` term covers the rounding F of the later column scaling, |F| <= u |T| diag s).
/// For `P' = diag(1/s) P` and `T' = fl(T diag s)`: `|P' T' - I| <= diag(1/s) r diag(s)`, whose
/// rows weighted by `D = diag(cn s)` sum to `rho_i = cn_i sum_l r_il / cn_l` (s cancels).
/// With `rho = max rho_i < 1` and `z = T'^-1 x`, `z = P' x - (P' T' - I) z` gives
/// `|D z|_inf <= max_j cn_j (|P| |x|)_j / (1 - rho)` and
/// `|z_i| <= ((|P| |x|)_i + (rho_i / cn_i) max_j cn_j (|P| |x|)_j / (1 - rho)) / s_i`.
/// Checked in exact rational arithmetic by `tests/strip_certificate.rs`.
#[derive(Debug, Clone)]
pub(crate) struct InverseCertificate<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// Column 1-norms cn of T.
    colnorm: OVector<f64, D>,
    /// rho_i / cn_i = sum_l r_il / cn_l, rounded up.
    spill: OVector<f64, D>,
    /// 1 / (1 - rho), rounded up.
    amplify: f64,
    /// rho, the weighted bound of the residual P T - I (at most 1/2).
    rho: f64,
}

impl<D: Dim> InverseCertificate<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// The certificate of `p` as an inverse of `t`, or `None` when `p` is not accurate in the
    /// sense of [`INVERSE_TOLERANCE`] (then T is numerically singular or `p` is stale), has
    /// `rho > 1/2`, or anything is non-finite. Cost O(n^3) (two n x n products, fused, no
    /// allocation beyond 2n scratch).
    pub(crate) fn new(p: &OMatrix<f64, D, D>, t: &OMatrix<f64, D, D>) -> Option<Self>
    where
        DefaultAllocator: Allocator<D, D>,
    {
        let n = t.nrows();
        if p.as_slice().iter().any(|x| !x.is_finite()) {
            return None;
        }
        // Column 1-norms (no allocation for fixed dimensions).
        let colnorm: OVector<f64, D> = OVector::from_iterator_generic(
            t.shape_generic().1,
            nalgebra::U1,
            t.as_slice()
                .chunks_exact(n.max(1))
                .map(|c| c.iter().map(|v| v.abs()).sum::<f64>()),
        );
        if colnorm.iter().any(|c| !(c.is_finite() && *c > 0.0)) {
            return None;
        }
        // gamma_{n+1} |P| |T| bounds the rounding of the computed residual (without it an
        // inverse of an ill-conditioned T, cond ~ 1/u, can show a residual of exactly 0 while
        // being wrong in its leading digits); two more u cover M's own rounding and the
        // column scaling's.
        let g = crate::rounding::gamma(n + 3);
        let mut spill = colnorm.map(|_| 0.0f64);
        let ok = with_scratch(2 * n, |buf| {
            let (col, mag) = buf.split_at_mut(n);
            let ps = p.as_slice();
            for (l, tl) in t.as_slice().chunks_exact(n).enumerate() {
                col.fill(0.0);
                mag.fill(0.0);
                for (pk, tkl) in ps.chunks_exact(n).zip(tl) {
                    let at = tkl.abs();
                    for ((ci, mi), pv) in col.iter_mut().zip(mag.iter_mut()).zip(pk) {
                        *ci += pv * tkl;
                        *mi += pv.abs() * at;
                    }
                }
                let cl = colnorm[l];
                for i in 0..n {
                    let target = if i == l { 1.0 } else { 0.0 };
                    let r = (col[i] - target).abs() + g * mag[i];
                    // The column-equilibrated entry: the test of `invert`.
                    if r.is_nan() || r * (colnorm[i] / cl) > INVERSE_TOLERANCE {
                        return false;
                    }
                    spill[i] += r / cl;
                }
            }
            true
        });
        if !ok {
            return None;
        }
        let up = 1.0 + crate::rounding::gamma(n + 4);
        let mut rho = 0.0f64;
        for (s, c) in spill.iter_mut().zip(colnorm.iter()) {
            *s *= up;
            rho = rho.max(*s * c);
        }
        let rho = rho * (1.0 + crate::rounding::gamma(2));
        if rho.is_nan() || rho > 0.5 {
            return None;
        }
        let amplify = (1.0 / (1.0 - rho)) * (1.0 + crate::rounding::gamma(3));
        Some(InverseCertificate {
            colnorm,
            spill,
            amplify,
            rho,
        })
    }

    /// rho: a bound of the residual P T - I, rows weighted by the column norms of T (the
    /// strip form's accuracy; 0 for an exact inverse, at most 1/2).
    pub(crate) fn residual(&self) -> f64 {
        self.rho
    }

    /// Overwrite `y = |P| e` (x-space bound `e >= 0`, computed here) with `beta`, the
    /// rigorous bound `(1 + beta_i) / s_i >= 1 / s_i + |T'^-1 e|_i` for every scaling
    /// `s >= 1` of the columns: absorbing B(0, e) into P(T, c) takes `s_i >= 1 + beta_i`
    /// (see the type's derivation; `e` must already contain `u |T| 1`, the scaling's own
    /// rounding). Cost O(n^2).
    pub(crate) fn absorption_bound(&self, p: &OMatrix<f64, D, D>, e: &[f64], beta: &mut [f64])
    where
        DefaultAllocator: Allocator<D, D>,
    {
        let n = self.colnorm.len();
        beta.fill(0.0);
        for (col, ej) in p.as_slice().chunks_exact(n).zip(e) {
            for (bi, pv) in beta.iter_mut().zip(col) {
                *bi += pv.abs() * ej;
            }
        }
        let mut m = 0.0f64;
        for (bi, c) in beta.iter().zip(self.colnorm.iter()) {
            m = m.max(bi * c);
        }
        let spread = m * self.amplify;
        // The rounding of |P| e (gamma_n), of e itself and of these few operations.
        let up = 1.0 + crate::rounding::gamma(2 * n + 8);
        for (bi, si) in beta.iter_mut().zip(self.spill.iter()) {
            *bi = (*bi + si * spread) * up;
        }
    }
}

/// `inv` if it passes the certified test of [`invert`] for `t`, else [`invert`] of `t`: a
/// carried strip form is only trusted after the same check as a fresh inverse (cost O(n^3)).
pub(crate) fn certified_inverse<D: Dim>(
    inv: Option<&OMatrix<f64, D, D>>,
    t: &OMatrix<f64, D, D>,
) -> Option<OMatrix<f64, D, D>>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    if let Some(p) = inv {
        if InverseCertificate::new(p, t).is_some() {
            return Some(p.clone());
        }
    }
    invert(t)
}

/// |det T| by Gaussian elimination with partial pivoting (0 for singular T).
pub(crate) fn abs_det<D: Dim>(t: &OMatrix<f64, D, D>) -> f64
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = t.nrows();
    let mut m = t.clone();
    let mut det = 1.0;
    for k in 0..n {
        let (mut p, mut best) = (k, m[(k, k)].abs());
        for i in k + 1..n {
            if m[(i, k)].abs() > best {
                best = m[(i, k)].abs();
                p = i;
            }
        }
        if best == 0.0 {
            return 0.0;
        }
        m.swap_rows(k, p);
        let pivot = m[(k, k)];
        det *= pivot.abs();
        for i in k + 1..n {
            let f = m[(i, k)] / pivot;
            for j in k..n {
                let v = m[(k, j)];
                m[(i, j)] -= f * v;
            }
        }
    }
    det
}

/// Vertices c + T s, s in {-1, 1}^n, in Gray-code order (n <= MAX_VERTEX_DIM).
pub(crate) fn enumerate_vertices<D: Dim>(
    c: &OVector<f64, D>,
    t: &OMatrix<f64, D, D>,
) -> Result<Vec<OVector<f64, D>>>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    let n = c.len();
    if n > MAX_VERTEX_DIM {
        return Err(Error::Invalid(format!(
            "vertex enumeration is limited to dimension {MAX_VERTEX_DIM} (2^n vertices); got {n}"
        )));
    }
    let count = 1usize << n;
    let mut out = Vec::with_capacity(count);
    for k in 0..count {
        let gray = k ^ (k >> 1);
        let mut v = c.clone_owned();
        for j in 0..n {
            let s = if gray & (1 << j) != 0 { 1.0 } else { -1.0 };
            for i in 0..n {
                v[i] += s * t[(i, j)];
            }
        }
        out.push(v);
    }
    Ok(out)
}

/// `(a . b, |a| . |b|)`.
#[inline]
pub(crate) fn dot_with_magnitude<D: Dim>(a: &OVector<f64, D>, b: &OVector<f64, D>) -> (f64, f64)
where
    DefaultAllocator: Allocator<D>,
{
    let mut s = 0.0;
    let mut m = 0.0;
    for (x, y) in a.iter().zip(b.iter()) {
        s += x * y;
        m += (x * y).abs();
    }
    (s, m)
}

/// Run `f` on a zeroed scratch slice of `len` doubles: on the stack for the sizes of the
/// real-time kernels (no heap allocation per call), on the heap beyond them.
#[inline]
pub(crate) fn with_scratch<R>(len: usize, f: impl FnOnce(&mut [f64]) -> R) -> R {
    if len <= 16 {
        f(&mut [0.0f64; 16][..len])
    } else if len <= 128 {
        f(&mut [0.0f64; 128][..len])
    } else if len <= 512 {
        f(&mut [0.0f64; 512][..len])
    } else {
        f(&mut vec![0.0f64; len])
    }
}

/// max |U S V' - M| of a decomposition.
pub(crate) fn svd_error(m: &DMatrix<f64>, svd: &nalgebra::SVD<f64, Dyn, Dyn>) -> f64 {
    match svd.clone().recompose() {
        Ok(r) => (r - m).amax(),
        Err(_) => f64::INFINITY,
    }
}

/// A full SVD (U and V') of `m`, checked by recomposition; `None` for non-finite input or
/// when no decomposition converges. nalgebra's default convergence threshold (machine
/// epsilon) occasionally returns a wrong decomposition of a rank-deficient matrix
/// (dimforge/nalgebra#1172: |U S V' - M| of order 1e-2 for a 5 x 5 matrix of rank 4), exactly
/// the matrices the degenerate paths decompose, so looser thresholds are tried in turn and
/// the most accurate decomposition is returned. The matrix is first scaled by a power of two
/// (exact) so that entries near 1e300 do not overflow inside the iteration, and the number of
/// iterations is bounded (nalgebra's unbounded default never returns when the iteration
/// breaks down).
pub(crate) fn robust_svd(m: &DMatrix<f64>) -> Option<nalgebra::SVD<f64, Dyn, Dyn>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let amax = m.amax();
    let s = if amax > 0.0 {
        2f64.powi(amax.log2().round() as i32)
    } else {
        1.0
    };
    let ms = m / s;
    if !ms.iter().all(|v| v.is_finite()) {
        return None;
    }
    let size = m.nrows().max(m.ncols());
    let max_iter = 200 * (m.nrows() + m.ncols()) + 100;
    let mut best: Option<(f64, nalgebra::SVD<f64, Dyn, Dyn>)> = None;
    for eps in [f64::EPSILON, 1e-13, 1e-11] {
        if let Some(svd) = ms.clone().try_svd(true, true, eps, max_iter) {
            let e = svd_error(&ms, &svd);
            let good = e <= 1e-13 * (1.0 + ms.amax()) * size as f64;
            if best.as_ref().is_none_or(|b| e < b.0) {
                best = Some((e, svd));
            }
            if good {
                break;
            }
        }
    }
    let (e, mut svd) = best?;
    if !e.is_finite() {
        return None;
    }
    svd.singular_values *= s;
    Some(svd)
}

/// Whether `d = G a + r` for some |a|_inf <= 1 and |r|_inf <= tol (G is n x m).
///
/// The interior-point LP alone is not accurate enough for a tolerance of 1e-9 (it stops a
/// few 1e-9 away from the optimum, even for d = 0), so the answer is a certificate: a feasible
/// `a` whose residual is computed directly. Candidates: the least-squares solution, then the
/// LP solution polished by least-squares steps on its unsaturated coordinates. A point whose
/// distance to the span of G exceeds the tolerance is rejected without an LP.
/// "Inside" is answered only with such a point (never from the solver's objective alone), so
/// the test cannot certify a point that is not in the set; a point the solver stopped at
/// uncertified (`AlmostSolved` without a gap) is only a start for the certificate.
pub(crate) fn in_zonotope(g: &DMatrix<f64>, d: &DVector<f64>, tol: f64) -> bool {
    // Zero generators contribute nothing.
    let nonzero: Vec<usize> = (0..g.ncols())
        .filter(|&j| g.column(j).iter().any(|v| *v != 0.0))
        .collect();
    if nonzero.is_empty() {
        return d.amax() <= tol;
    }
    let g = &g.select_columns(&nonzero);
    let (n, m) = g.shape();
    let residual = |a: &DVector<f64>| (d - g * a).amax();
    let svd = robust_svd(g);
    let smax = svd.as_ref().map_or(g.amax(), |s| s.singular_values.max());
    let cut = smax * 1e-13 * (n.max(m) as f64);
    if let Some(svd) = &svd {
        if let Ok(a0) = svd.solve(d, cut) {
            let r0 = d - g * &a0;
            let accurate = svd_error(g, svd) <= 1e-12 * (1.0 + g.amax());
            let slack = (n as f64).sqrt() * tol + 2.0 * (m as f64).sqrt() * cut;
            if accurate && r0.norm() > slack {
                return false; // too far from the span of G for any coefficients
            }
            if a0.amax() <= 1.0 && r0.amax() <= tol {
                return true;
            }
            // Independent generators: a0 is the only exact representation, and
            // |G a - d|_2 >= smin |a - a0|_2 - |r0|_2 for every a; if that exceeds the
            // tolerance for the nearest point of the cube, x is outside (no LP needed).
            let smin = svd.singular_values.min();
            if accurate && m <= n && smin > cut {
                let dist = (&a0 - a0.map(|v| v.clamp(-1.0, 1.0))).norm();
                if smin * dist - r0.norm() > slack {
                    return false;
                }
                let a = a0.map(|v| v.clamp(-1.0, 1.0));
                if residual(&a) <= tol {
                    return true;
                }
            }
        }
    }
    // minimize s  s.t.  |G a - d|_inf <= s, |a|_inf <= 1  (variables a_1..a_m, s)
    let mut lp = DenseLp::new(m + 1);
    lp.objective[m] = 1.0;
    for i in 0..n {
        let mut row: Vec<f64> = (0..m).map(|j| g[(i, j)]).collect();
        row.push(-1.0);
        let neg: Vec<f64> = row[..m]
            .iter()
            .map(|v| -v)
            .chain(std::iter::once(-1.0))
            .collect();
        lp.inequalities.push((row, d[i]));
        lp.inequalities.push((neg, -d[i]));
    }
    for j in 0..m {
        let mut b = vec![0.0; m + 1];
        b[j] = 1.0;
        lp.inequalities.push((b.clone(), 1.0));
        b[j] = -1.0;
        lp.inequalities.push((b, 1.0));
    }
    // A point the solver stopped at without its optimality certificate (e.g. `AlmostSolved`
    // on a numerically singular G) is still a start for the polished certificate below.
    let Ok((sol, _)) = lp.solve_point() else {
        return false;
    };
    let a_lp = DVector::from_iterator(m, sol.x[..m].iter().map(|v| v.clamp(-1.0, 1.0)));
    if residual(&a_lp) <= tol {
        return true;
    }
    // Polish: snap the (nearly) saturated coordinates to their bound, then least-squares
    // steps on the free ones (a coordinate that hits a bound becomes fixed).
    for snap in [0.0, 1e-8, 1e-6, 1e-4] {
        let mut a = a_lp.map(|v| if v.abs() >= 1.0 - snap { v.signum() } else { v });
        for _ in 0..(m + 2) {
            let r = d - g * &a;
            if r.amax() <= tol {
                return true;
            }
            let free: Vec<usize> = (0..m).filter(|&j| a[j].abs() < 1.0).collect();
            if free.is_empty() {
                break;
            }
            let gf = g.select_columns(&free);
            let Some(Ok(delta)) = robust_svd(&gf).map(|s| s.solve(&r, cut)) else {
                break;
            };
            // Step as far as possible towards the least-squares correction within the bounds.
            let mut step = 1.0f64;
            for (k, &j) in free.iter().enumerate() {
                let target = a[j] + delta[k];
                if target.abs() > 1.0 && delta[k] != 0.0 {
                    step = step.min(((target.signum() - a[j]) / delta[k]).abs());
                }
            }
            for (k, &j) in free.iter().enumerate() {
                let v = a[j] + step * delta[k];
                a[j] = if (v.abs() - 1.0).abs() <= 1e-15 || v.abs() > 1.0 {
                    v.signum()
                } else {
                    v
                };
            }
            if step == 0.0 {
                break;
            }
        }
    }
    // No coefficient vector within the tolerance was found: the solver's objective alone is
    // not a certificate of membership (its point failed the residual check above).
    false
}
