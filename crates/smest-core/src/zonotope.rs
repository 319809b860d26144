//! Parpolygons / zonotopes Z(G, c) = { c + G a : |a|_inf <= 1 }, G is n x m.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, Dyn, OMatrix, OVector};

use crate::check::{finite_vector, length};
use crate::lp::DenseLp;
use crate::rounding::{containment_tolerance, gamma};
use crate::{Error, IntervalBox, Parallelotope, Result};

/// A zonotope (parpolygon in the plane): center `c`, generators the m columns of `G`.
#[derive(Debug, Clone, PartialEq)]
pub struct Zonotope<D: Dim = Dyn>
where
    DefaultAllocator: Allocator<D> + Allocator<D, Dyn>,
{
    center: OVector<f64, D>,
    generators: OMatrix<f64, D, Dyn>,
}

/// Largest number of n-subsets of generators summed by [`Zonotope::volume`].
pub const MAX_VOLUME_SUBSETS: usize = 1_000_000;

impl<D: Dim> Zonotope<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, Dyn> + Allocator<D, D>,
{
    /// Z(G, c). Errors on non-finite entries or mismatched shapes; m = 0 is a point.
    pub fn new(center: OVector<f64, D>, generators: OMatrix<f64, D, Dyn>) -> Result<Self> {
        finite_vector(&center, "center")?;
        finite_vector(&generators, "generators")?;
        length(generators.nrows(), center.len(), "generators (rows)")?;
        Ok(Zonotope { center, generators })
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.center.len()
    }

    /// Center c.
    pub fn center(&self) -> &OVector<f64, D> {
        &self.center
    }

    /// Generators G (n x m).
    pub fn generators(&self) -> &OMatrix<f64, D, Dyn> {
        &self.generators
    }

    /// The minimum box containing Z: B(c, d), `d_i = sum_j |G_ij|` (exact, rounded outward).
    pub fn bounding_box(&self) -> IntervalBox<D> {
        let m = self.generators.ncols();
        let half = self.center.map(|_| 0.0f64);
        let mut half = half;
        for i in 0..self.dim() {
            let s: f64 = (0..m).map(|j| self.generators[(i, j)].abs()).sum();
            half[i] = (s * (1.0 + gamma(m + 1))).min(f64::MAX);
        }
        IntervalBox::from_parts(self.center.clone_owned(), half)
    }

    /// Volume: 2^n sum over n-subsets S of the generators of |det G_S| (exact). Errors when
    /// there are more than [`MAX_VOLUME_SUBSETS`] subsets.
    pub fn volume(&self) -> Result<f64> {
        let (n, m) = (self.dim(), self.generators.ncols());
        if m < n {
            return Ok(0.0);
        }
        let mut count = 1f64;
        for k in 0..n {
            count = count * (m - k) as f64 / (k + 1) as f64;
        }
        if count > MAX_VOLUME_SUBSETS as f64 {
            return Err(Error::Invalid(format!(
                "zonotope volume: {count:.0} generator subsets exceed the limit"
            )));
        }
        let amax = self.generators.amax();
        if amax == 0.0 {
            return Ok(0.0);
        }
        // Exact power-of-two scaling keeps the subset determinants finite.
        let scale = 2f64.powi((amax.log2().round() as i32).clamp(-1000, 1000));
        let inv = 1.0 / scale;
        let mut idx: Vec<usize> = (0..n).collect();
        let mut total = 0.0;
        loop {
            let sub = nalgebra::DMatrix::from_fn(n, n, |i, j| self.generators[(i, idx[j])] * inv);
            total += sub.determinant().abs();
            // next combination
            let mut k = n;
            loop {
                if k == 0 {
                    // 2^n sum |det G_S| with G = scale G' (may overflow to infinity, never NaN).
                    if total == 0.0 {
                        return Ok(0.0);
                    }
                    return Ok(2f64.powi(n as i32) * total * scale.powi(n as i32));
                }
                k -= 1;
                if idx[k] < m - n + k {
                    idx[k] += 1;
                    for l in k + 1..n {
                        idx[l] = idx[l - 1] + 1;
                    }
                    break;
                }
            }
        }
    }

    /// Whether `x` is in Z: some |a|_inf <= 1 has |x - c - G a|_inf <= 1e-9 (1 + |x - c| + |G| + |c|)
    /// (least squares, else an LP polished to a certificate).
    pub fn contains(&self, x: &OVector<f64, D>) -> bool {
        let (n, m) = (self.dim(), self.generators.ncols());
        if x.len() != n || x.iter().any(|v| !v.is_finite()) {
            return false;
        }
        let d = x - &self.center;
        if m == 0 {
            return d
                .iter()
                .all(|v| v.abs() <= containment_tolerance(n) * (1.0 + self.center.amax()));
        }
        // Relative to the magnitudes of the data: membership does not depend on the unit.
        let scale = d.amax() + self.generators.amax() + self.center.amax();
        let g = DMatrix::from_iterator(n, m, self.generators.iter().cloned());
        let dv = DVector::from_iterator(n, d.iter().cloned());
        in_zonotope(&g, &dv, 1e-9 * scale)
    }

    /// Vertices of a 2-D zonotope (a convex polygon with at most 2m vertices), counter-clockwise.
    pub fn vertices(&self) -> Result<Vec<OVector<f64, D>>> {
        if self.dim() != 2 {
            return Err(Error::Invalid(
                "zonotope vertices are available in the plane (n = 2) only".into(),
            ));
        }
        let m = self.generators.ncols();
        // Generators pointing to the upper half-plane, sorted by angle.
        let mut g: Vec<[f64; 2]> = (0..m)
            .map(|j| [self.generators[(0, j)], self.generators[(1, j)]])
            .filter(|v| v[0] != 0.0 || v[1] != 0.0)
            .map(|v| {
                if v[1] < 0.0 || (v[1] == 0.0 && v[0] < 0.0) {
                    [-v[0], -v[1]]
                } else {
                    v
                }
            })
            .collect();
        g.sort_by(|a, b| a[1].atan2(a[0]).total_cmp(&b[1].atan2(b[0])));
        let mut p = [self.center[0], self.center[1]];
        for v in &g {
            p[0] += v[0];
            p[1] += v[1];
        }
        let mut out = Vec::with_capacity(2 * g.len().max(1));
        for v in g.iter().chain(g.iter()).take(2 * g.len()).enumerate() {
            let (k, v) = v;
            let mut x = self.center.clone_owned();
            x[0] = p[0];
            x[1] = p[1];
            out.push(x);
            let s = if k < g.len() { -2.0 } else { 2.0 };
            p[0] += s * v[0];
            p[1] += s * v[1];
        }
        if out.is_empty() {
            out.push(self.center.clone_owned());
        }
        Ok(out)
    }

    /// Theorem 2.5 applied sequentially (parpolygon -> parallelotope): start from the first n
    /// generators (a degenerate start is allowed) and absorb the others one at a time.
    /// Contains Z; O(m n^2). Not the global optimum for m > n + 1 (the SPEC's recursion).
    pub fn to_parallelotope(&self) -> Result<Parallelotope<D>> {
        let (n, m) = (self.dim(), self.generators.ncols());
        let mut t = OMatrix::<f64, D, D>::zeros_generic(
            self.center.shape_generic().0,
            self.center.shape_generic().0,
        );
        for j in 0..m.min(n) {
            for i in 0..n {
                t[(i, j)] = self.generators[(i, j)];
            }
        }
        let start = Parallelotope::new(self.center.clone_owned(), t)?;
        if m <= n {
            return Ok(start);
        }
        let id = OMatrix::<f64, D, D>::identity_generic(
            self.center.shape_generic().0,
            self.center.shape_generic().0,
        );
        let zero = self.center.map(|_| 0.0f64);
        let rest = self.generators.columns(n, m - n).clone_owned();
        start.time_update(&id, &id, &zero, &rest)
    }
}

impl Zonotope<Dyn> {
    /// Overwrite with centre `c` and the n x r generators `g` (column-major), reusing the
    /// buffers when the shape is unchanged. The caller guarantees finite values.
    pub(crate) fn assign(&mut self, c: &[f64], g: &[f64], r: usize) {
        self.center.copy_from_slice(c);
        if self.generators.ncols() == r {
            self.generators.copy_from_slice(g);
        } else {
            self.generators = DMatrix::from_column_slice(c.len(), r, g);
        }
    }
}

/// Whether `d = G a + r` for some |a|_inf <= 1 and |r|_inf <= tol (G is n x m).
///
/// The interior-point LP alone is not accurate enough for a tolerance of 1e-9 (it stops a
/// few 1e-9 away from the optimum, even for d = 0), so the answer is a certificate: a feasible
/// `a` whose residual is computed directly. Candidates: the least-squares solution, then the
/// LP solution polished by least-squares steps on its unsaturated coordinates. A point whose
/// distance to the span of G exceeds the tolerance is rejected without an LP.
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
    let Ok(sol) = lp.solve() else {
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
    sol.objective <= tol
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
