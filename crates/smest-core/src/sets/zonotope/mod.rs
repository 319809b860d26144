//! Parpolygons / zonotopes Z(G, c) = { c + G a : |a|_inf <= 1 }, G is n x m.
//!
//! Kernels beside the type: [`membership`] (the certified membership test behind
//! [`Zonotope::contains`]) and [`filter`] (the bounded-order zonotope filter kernels of SPEC 2,
//! (2.20)-(2.21)).

pub(crate) mod filter;
mod membership;

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, Dyn, OMatrix, OVector};

use crate::check::{finite_vector, length};
use crate::linalg::in_zonotope;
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

    /// Whether `x` is in Z up to the tolerance `tol = 1e-9 (|x - c| + |G| + |c|)` (max
    /// norms): decided by the certified test of [`membership`] — `true` when coefficients
    /// `|a|_inf <= 1` with `|x - c - G a|_inf <= tol` are found, `false` when a direction
    /// proves the distance larger than `tol`; both are checked with rounding bounds, so no
    /// point of Z is rejected and no point farther than `tol` accepted. In the (unobserved)
    /// case where neither certificate holds, the interior-point test of the crate's linear
    /// algebra decides. Cost: one small dense simplex, O((n + m)^2 n) per iteration.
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
        match membership::decide(&g, &dv, 1e-9 * scale) {
            membership::Membership::Inside => true,
            membership::Membership::Outside => false,
            membership::Membership::Undecided => in_zonotope(&g, &dv, 1e-9 * scale),
        }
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
