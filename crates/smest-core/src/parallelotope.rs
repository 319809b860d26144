//! Parallelotopes P(T, c) = { c + T a : |a|_inf <= 1 } and their kernels (SPEC 1.2, 1.4, 1.5).
//!
//! The generator form (T, c) is primary: it represents degenerate sets (singular T, e.g. a
//! start position known exactly) without NaN. The strip form (2.16) — the rows of T^-1 — is
//! kept alongside whenever T is nonsingular and is updated in O(n^2) by every kernel that
//! changes T (Theorem 2.5: Sherman–Morrison on one column; Theorem 2.6: row scaling and one row
//! replaced by the new strip's normal). It is also what absorbs each kernel's rounding error
//! (see [`crate::rounding`]).

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, OMatrix, OVector};

use crate::boxset::MAX_VERTEX_DIM;
use crate::check::{finite_vector, length, shape};
use crate::rounding::{containment_tolerance, gamma, UNIT_ROUNDOFF};
use crate::strip::{dot_with_magnitude, tighten_into, with_scratch, Strip};
use crate::{Error, IntervalBox, Result};

/// A parallelotope P(T, c): center `c`, square generator matrix `T` (columns = generators).
#[derive(Debug, Clone)]
pub struct Parallelotope<D: Dim = nalgebra::Dyn>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    pub(crate) center: OVector<f64, D>,
    pub(crate) generators: OMatrix<f64, D, D>,
    /// Rows of T^-1 (the strip form), when T is nonsingular.
    pub(crate) strips: Option<OMatrix<f64, D, D>>,
}

/// A parallelogram on the stack (the allocation-free fast path of the planar chapters).
pub type Parallelogram = Parallelotope<nalgebra::U2>;

impl<D: Dim> PartialEq for Parallelotope<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    fn eq(&self, other: &Self) -> bool {
        self.center == other.center && self.generators == other.generators
    }
}

/// Largest accepted column-equilibrated residual `max |(P T - I)_jl| |t_j|_1 / |t_l|_1` of a
/// computed inverse P. Beyond it T is numerically singular: its computed inverse is not a
/// reliable strip form (it would mis-size the rounding margins and `contains`), and the set is
/// handled as degenerate. The measure is invariant under column scaling of T, so a badly
/// scaled but well-conditioned T (a box with widths 1 and 1e-12) keeps its strip form.
const INVERSE_TOLERANCE: f64 = 1e-6;

/// T^-1 when it exists, is finite and is accurate (see [`INVERSE_TOLERANCE`]).
pub(crate) fn invert<D: Dim>(t: &OMatrix<f64, D, D>) -> Option<OMatrix<f64, D, D>>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = t.nrows();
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
    // Invert T / s for a power of two s near its largest entry (exact scaling): the small-n
    // closed forms go through det T, which would under- or overflow for sets of extreme size.
    let amax = t.as_slice().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let s = 2f64.powi((amax.log2().round() as i32).clamp(-1000, 1000));
    let inv = (t * (1.0 / s))
        .try_inverse()
        .map(|m| m * (1.0 / s))
        .filter(|inv| inv.as_slice().iter().all(|x| x.is_finite()))?;
    let e = &inv * t;
    for l in 0..n {
        for j in 0..n {
            let target = if j == l { 1.0 } else { 0.0 };
            let r = (e[(j, l)] - target).abs() * (colnorm[j] / colnorm[l]);
            if r.is_nan() || r > INVERSE_TOLERANCE {
                return None;
            }
        }
    }
    Some(inv)
}

/// |det T| by Gaussian elimination with partial pivoting (0 for singular T).
fn abs_det<D: Dim>(t: &OMatrix<f64, D, D>) -> f64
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

impl<D: Dim> Parallelotope<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    /// P(generators, center). Errors on non-finite entries or mismatched shapes; a singular
    /// generator matrix is legal (a degenerate set).
    pub fn new(center: OVector<f64, D>, generators: OMatrix<f64, D, D>) -> Result<Self> {
        let n = center.len();
        finite_vector(&center, "center")?;
        shape(&generators, n, n, "generators")?;
        finite_vector(&generators, "generators")?;
        let strips = invert(&generators);
        Ok(Parallelotope {
            center,
            generators,
            strips,
        })
    }

    /// The box B(c, b) as P(diag(b), c) (exact).
    pub fn from_box(b: &IntervalBox<D>) -> Self {
        let generators = OMatrix::<f64, D, D>::from_diagonal(b.half_widths());
        let strips = if b.half_widths().iter().all(|h| *h > 0.0) {
            Some(OMatrix::<f64, D, D>::from_diagonal(
                &b.half_widths().map(|h| 1.0 / h),
            ))
        } else {
            None
        };
        Parallelotope {
            center: b.center().clone_owned(),
            generators,
            strips,
        }
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.center.len()
    }

    /// `*self = other.clone()` reusing this set's buffers (same dimension; no allocation
    /// unless the strip form appears).
    pub(crate) fn copy_from_set(&mut self, other: &Self) {
        self.center.copy_from(&other.center);
        self.generators.copy_from(&other.generators);
        match (self.strips.as_mut(), other.strips.as_ref()) {
            (Some(p), Some(q)) => p.copy_from(q),
            (_, q) => self.strips = q.cloned(),
        }
    }

    /// Center c (the nominal estimate).
    pub fn center(&self) -> &OVector<f64, D> {
        &self.center
    }

    /// Generator matrix T (columns are generators).
    pub fn generators(&self) -> &OMatrix<f64, D, D> {
        &self.generators
    }

    /// Whether T is singular or numerically singular (no reliable strip form; the set has
    /// zero or nearly zero volume).
    pub fn is_degenerate(&self) -> bool {
        self.strip_matrix().is_none()
    }

    /// The carried strip form T^-1, if any (no copy).
    pub(crate) fn strips_ref(&self) -> Option<&OMatrix<f64, D, D>> {
        self.strips.as_ref()
    }

    fn strip_matrix(&self) -> Option<OMatrix<f64, D, D>> {
        self.strips.clone().or_else(|| invert(&self.generators))
    }

    /// The strip form (2.16): rows p_i of T^-1 and s = T^-1 c, so that
    /// P = { x : |p_i x - s_i| <= 1 }. `None` for a degenerate set.
    pub fn strip_form(&self) -> Option<(OMatrix<f64, D, D>, OVector<f64, D>)> {
        self.strip_matrix().map(|p| {
            let s = &p * &self.center;
            (p, s)
        })
    }

    /// Volume 2^n |det T| (SPEC 0). 0 for degenerate sets; may overflow for large n.
    pub fn volume(&self) -> f64 {
        2f64.powi(self.dim() as i32) * abs_det(&self.generators)
    }

    /// Lemma 6.1: the minimum box containing P(T, c) is B(c, d) with `d_i = sum_j |T_ij|`
    /// (exact, rounded outward). Cost O(n^2).
    pub fn bounding_box(&self) -> IntervalBox<D> {
        let n = self.dim();
        let mut half = self.center.map(|_| 0.0f64);
        for i in 0..n {
            let s: f64 = (0..n).map(|j| self.generators[(i, j)].abs()).sum();
            half[i] = s * (1.0 + gamma(n + 1));
        }
        // Finite inputs give finite sums unless they overflow; saturate to keep the box valid.
        let half = half.map(|h| if h.is_finite() { h } else { f64::MAX });
        IntervalBox::from_parts(self.center.clone_owned(), half)
    }

    /// Whether `x` belongs to P, up to a few ulps of the magnitudes involved (as
    /// [`IntervalBox::contains`]). Nonsingular T: the coordinates a = T^-1 (x - c), iteratively refined,
    /// satisfy |a_i| <= 1 + tol + (|T^-1| m)_i, where m = tol' (|x| + |c| + |T| |a|) bounds the
    /// rounding of x - c - T a in x-space (so the double nearest to a boundary point of P far
    /// from the origin is accepted). Degenerate T: an LP (polished to a certificate) decides
    /// whether |x - c - T a|_inf <= 1e-9 (1 + |x - c| + |T| + |c|) for some |a|_inf <= 1.
    pub fn contains(&self, x: &OVector<f64, D>) -> bool {
        let n = self.dim();
        if x.len() != n || x.iter().any(|v| !v.is_finite()) {
            return false;
        }
        let d = x - &self.center;
        match self.strip_matrix() {
            Some(p) => {
                let mut a = &p * &d;
                for _ in 0..3 {
                    let r = &d - &self.generators * &a;
                    a += &p * r;
                }
                let tol = containment_tolerance(n);
                let tol1 = containment_tolerance(1);
                let mut mag = x.map(|v| v.abs()) + self.center.map(|v| v.abs());
                for i in 0..n {
                    mag[i] += (0..n)
                        .map(|j| (self.generators[(i, j)] * a[j]).abs())
                        .sum::<f64>();
                }
                (0..n).all(|i| {
                    let slack: f64 = (0..n).map(|j| p[(i, j)].abs() * mag[j]).sum();
                    a[i].abs() <= 1.0 + tol + tol1 * slack
                })
            }
            None => self.contains_degenerate(&d),
        }
    }

    fn contains_degenerate(&self, d: &OVector<f64, D>) -> bool {
        let n = self.dim();
        // Numerically singular sets are decided to 1e-9 of max(1, their magnitudes): see
        // crate::rounding (their collapsed directions carry no x-space margin).
        let scale = 1.0 + d.amax() + self.generators.amax() + self.center.amax();
        let g = DMatrix::from_iterator(n, n, self.generators.iter().cloned());
        let dv = DVector::from_iterator(n, d.iter().cloned());
        crate::zonotope::in_zonotope(&g, &dv, 1e-9 * scale)
    }

    /// The 2^n vertices c + T s (n <= 16), in Gray-code order.
    pub fn vertices(&self) -> Result<Vec<OVector<f64, D>>> {
        enumerate_vertices(&self.center, &self.generators)
    }

    /// The image A P + drift = P(A T, A c + drift) (exact, rounded outward). Cost O(n^3)
    /// (the strip form of the image is recomputed).
    pub fn linear_map(&self, a: &OMatrix<f64, D, D>, drift: &OVector<f64, D>) -> Result<Self> {
        let n = self.dim();
        shape(a, n, n, "A")?;
        length(drift.len(), n, "drift")?;
        finite_vector(a, "A")?;
        finite_vector(drift, "drift")?;
        let MappedParallelotope { set: mut out, err } = self.mapped(a, drift, None);
        out.strips = invert(&out.generators);
        out.finish(err)
    }

    /// A P + B-term, accumulating the rounding bound into `self`'s scratch error.
    fn mapped(
        &self,
        a: &OMatrix<f64, D, D>,
        drift: &OVector<f64, D>,
        drift_mag: Option<&OVector<f64, D>>,
    ) -> MappedParallelotope<D> {
        let n = self.dim();
        let generators = a * &self.generators;
        let center = a * &self.center + drift;
        // Row sums of |A| |T| equal |A| (row sums of |T|): one matrix-vector product (no
        // n x n temporaries).
        let mut v = self.center.abs();
        for col in self.generators.as_slice().chunks_exact(n) {
            for (vi, tv) in v.iter_mut().zip(col) {
                *vi += tv.abs();
            }
        }
        let mut mag = drift.abs();
        for (col, vj) in a.as_slice().chunks_exact(n).zip(v.iter()) {
            for (mi, av) in mag.iter_mut().zip(col) {
                *mi += av.abs() * vj;
            }
        }
        if let Some(m) = drift_mag {
            mag += m;
        }
        let err = mag * gamma(n + 2);
        MappedParallelotope {
            set: Parallelotope {
                center,
                generators,
                strips: None,
            },
            err,
        }
    }

    /// Time update (2.20): P{A P + B u + W B_inf}, W = G diag(eps_w) (n x q). The image
    /// P(A T, A c + B u) absorbs the columns of W one at a time by Theorem 2.5 (O(n^2) each,
    /// plus one O(n^3) inversion); for n = 2 with q <= 2 the optimal Theorem 3.1 is used.
    /// Always contains the exact sum (outward rounding included).
    pub fn time_update<P: Dim, Q: Dim>(
        &self,
        a: &OMatrix<f64, D, D>,
        b: &OMatrix<f64, D, P>,
        u: &OVector<f64, P>,
        w: &OMatrix<f64, D, Q>,
    ) -> Result<Self>
    where
        DefaultAllocator: Allocator<D, P> + Allocator<P> + Allocator<D, Q>,
    {
        crate::check::time_update_args(self.dim(), a, b, u, w)?;
        self.time_update_validated(a, b, u, w)
    }

    /// [`Self::time_update`] on arguments already validated (shapes and finite matrices; the
    /// filter validates its model once, and each input as it comes).
    pub(crate) fn time_update_validated<P: Dim, Q: Dim>(
        &self,
        a: &OMatrix<f64, D, D>,
        b: &OMatrix<f64, D, P>,
        u: &OVector<f64, P>,
        w: &OMatrix<f64, D, Q>,
    ) -> Result<Self>
    where
        DefaultAllocator: Allocator<D, P> + Allocator<P> + Allocator<D, Q>,
    {
        let n = self.dim();
        let bu = b * u;
        let mut bu_mag = self.center.map(|_| 0.0f64);
        for i in 0..n {
            bu_mag[i] =
                (0..u.len()).map(|j| (b[(i, j)] * u[j]).abs()).sum::<f64>() * gamma(u.len() + 1);
        }
        let MappedParallelotope {
            set: mut out,
            mut err,
        } = self.mapped(a, &bu, Some(&bu_mag));
        if n == 2 && w.ncols() <= 2 {
            let mut w2 = self.generators.map(|_| 0.0f64);
            for j in 0..w.ncols() {
                for i in 0..2 {
                    w2[(i, j)] = w[(i, j)];
                }
            }
            let (t, e) = crate::planar::sum_generators(&out.generators, &w2);
            out.generators = t;
            for i in 0..2 {
                err[i] += e[i];
            }
            out.strips = invert(&out.generators);
        } else {
            out.strips = invert(&out.generators);
            let e = err.as_mut_slice();
            for col in w.as_slice().chunks_exact(n) {
                out.absorb_column_slice(col, e);
            }
        }
        out.finish(err)
    }

    /// Theorem 2.5 for one segment: the minimum-volume parallelotope, among those built from
    /// n of the n+1 generator directions, containing P(T, c) + seg(t). Cost O(n^2) with a
    /// strip form; degenerate T is handled by filling a zero column or freeing a dependent one.
    pub fn absorb(&self, t: &OVector<f64, D>) -> Result<Self> {
        length(t.len(), self.dim(), "segment")?;
        finite_vector(t, "segment")?;
        let mut out = self.clone();
        let mut err = self.center.map(|_| 0.0f64);
        out.absorb_column(t, &mut err);
        out.finish(err)
    }

    fn absorb_column(&mut self, t: &OVector<f64, D>, err: &mut OVector<f64, D>) {
        self.absorb_column_slice(t.as_slice(), err.as_mut_slice());
    }

    /// Theorem 2.5 for the segment `t` (a slice of length n), accumulating the rounding bound
    /// into `err`. Allocation-free on the strip-form path for n <= 128.
    pub(crate) fn absorb_column_slice(&mut self, t: &[f64], err: &mut [f64]) {
        let n = self.dim();
        if t.iter().all(|x| *x == 0.0) {
            return;
        }
        if self.strips.is_some() {
            let done = with_scratch(4 * n, |buf| {
                let (h, buf) = buf.split_at_mut(n);
                let (th, buf) = buf.split_at_mut(n);
                let (mag, size) = buf.split_at_mut(n);
                let p = self.strips.as_ref().expect("checked above");
                // h = T^-1 t (same summation order as nalgebra's gemv).
                for (j, (col, tj)) in p.as_slice().chunks_exact(n).zip(t).enumerate() {
                    if j == 0 {
                        for (hi, pv) in h.iter_mut().zip(col) {
                            *hi = pv * tj;
                        }
                    } else {
                        for (hi, pv) in h.iter_mut().zip(col) {
                            *hi += pv * tj;
                        }
                    }
                }
                // One pass down the columns of T: T h, |T| |h| and the row sums of |T|.
                for ((mi, si), tv) in mag.iter_mut().zip(size.iter_mut()).zip(t) {
                    *mi = tv.abs();
                    *si = tv.abs();
                }
                for (col, hj) in self.generators.as_slice().chunks_exact(n).zip(h.iter()) {
                    for (((tv, thi), mi), si) in col
                        .iter()
                        .zip(th.iter_mut())
                        .zip(mag.iter_mut())
                        .zip(size.iter_mut())
                    {
                        let v = tv * hj;
                        *thi += v;
                        *mi += v.abs();
                        *si += tv.abs();
                    }
                }
                let mut reliable = true;
                for i in 0..n {
                    let r = (t[i] - th[i]).abs();
                    th[i] = r + gamma(n + 2) * mag[i];
                    // The coordinates h must be accurate relative to the size of the data: for
                    // a T that is nearly singular across t (|T| |h| >> |t| + |T|), the rounding
                    // of T h alone would dwarf the set, and the Sherman-Morrison update of the
                    // strip form would cancel catastrophically; the SVD path handles that case.
                    // (A residual below that is absorbed exactly with the rest of `err`,
                    // however small t is against T: a segment far below the set's ulp must not
                    // send a nonsingular T down the degenerate path.)
                    if r > 1e-8 * size[i] || gamma(n + 2) * mag[i] > 1e-8 * size[i] {
                        reliable = false;
                    }
                }
                if reliable {
                    for (ei, ri) in err.iter_mut().zip(th.iter()) {
                        *ei += ri;
                    }
                    self.apply_theorem_2_5(h, t, err, size);
                }
                reliable
            });
            if done {
                return;
            }
        }
        let tv = OVector::<f64, D>::from_column_slice_generic(
            self.center.shape_generic().0,
            nalgebra::U1,
            t,
        );
        let mut e = OVector::<f64, D>::from_column_slice_generic(
            self.center.shape_generic().0,
            nalgebra::U1,
            err,
        );
        self.absorb_degenerate(&tv, &mut e);
        err.copy_from_slice(e.as_slice());
    }

    /// Theorem 2.5 with the coordinates h of t in the basis T (t = T h up to the residual
    /// already accounted in `err`). `work` is scratch of length n.
    fn apply_theorem_2_5(&mut self, h: &[f64], t: &[f64], err: &mut [f64], work: &mut [f64]) {
        let n = self.dim();
        let mut star = None;
        let mut best = 1.0;
        for i in 0..n {
            if h[i].abs() > best {
                best = h[i].abs();
                star = Some(i);
            }
        }
        // Column factors r_j (Theorem 2.5) and, for the strip form, the row update
        // p_j <- (p_j - f_j p_k) / r_j (Sherman-Morrison on the replaced column k).
        let (hs, k) = match star {
            Some(k) => (h[k].abs(), k),
            None => (1.0, n),
        };
        let inv_r = work;
        for (j, col) in self
            .generators
            .as_mut_slice()
            .chunks_exact_mut(n)
            .enumerate()
        {
            let rj = 1.0 + h[j].abs() / hs;
            inv_r[j] = 1.0 / rj;
            if j == k {
                let rk = 1.0 + 1.0 / hs;
                for (cv, tv) in col.iter_mut().zip(t.iter()) {
                    *cv = rk * tv;
                }
            } else {
                for cv in col.iter_mut() {
                    *cv *= rj;
                }
            }
        }
        if let Some(p) = self.strips.as_mut() {
            if k < n {
                let hk = h[k];
                let rk = 1.0 + 1.0 / hs;
                for col in p.as_mut_slice().chunks_exact_mut(n) {
                    let pk = col[k];
                    for ((pv, hj), ir) in col.iter_mut().zip(h.iter()).zip(inv_r.iter()) {
                        *pv = (*pv - (hj / hk) * pk) * ir;
                    }
                    col[k] = pk / (hk * rk);
                }
            } else {
                for col in p.as_mut_slice().chunks_exact_mut(n) {
                    for (pv, ir) in col.iter_mut().zip(inv_r.iter()) {
                        *pv *= ir;
                    }
                }
            }
        }
        let g4 = gamma(4);
        for col in self.generators.as_slice().chunks_exact(n) {
            for (ei, cv) in err.iter_mut().zip(col) {
                *ei += g4 * cv.abs();
            }
        }
    }

    /// Theorem 2.5 when T is singular or too ill-conditioned for its strip form.
    fn absorb_degenerate(&mut self, t: &OVector<f64, D>, err: &mut OVector<f64, D>) {
        let n = self.dim();
        if let Some(k) = (0..n).find(|&k| (0..n).all(|i| self.generators[(i, k)] == 0.0)) {
            // An empty slot: P + seg(t) is exactly the parallelotope with t in that slot.
            for i in 0..n {
                self.generators[(i, k)] = t[i];
            }
            self.strips = invert(&self.generators);
            return;
        }
        let tm = DMatrix::from_iterator(n, n, self.generators.iter().cloned());
        let tv = DVector::from_iterator(n, t.iter().cloned());
        let Some(svd) = crate::zonotope::robust_svd(&tm) else {
            self.enclose_in_bounding_box(t);
            return;
        };
        let smax = svd.singular_values.max();
        let tol = 1e-12 * smax * n as f64;
        let in_range = svd
            .solve(&tv, tol)
            .ok()
            .filter(|h| (&tv - &tm * h).amax() <= 1e-10 * (tv.amax() + smax * h.amax()));
        if let Some(hd) = in_range {
            let mut h = self.center.map(|_| 0.0f64);
            for i in 0..n {
                h[i] = hd[i];
            }
            let res = &tv - &tm * &hd;
            for i in 0..n {
                err[i] += res[i].abs() + gamma(n + 2) * (tv[i].abs() + smax * hd.amax());
            }
            self.strips = None;
            let mut work = h.clone();
            self.apply_theorem_2_5(
                h.as_slice(),
                t.as_slice(),
                err.as_mut_slice(),
                work.as_mut_slice(),
            );
            self.strips = invert(&self.generators);
            return;
        }
        // t leaves the span of T: free the slot of a dependent column (T z = 0), enclosing
        // its segment in the others (factors 1 + |z_j|), and put t there.
        let (imin, _) =
            svd.singular_values
                .iter()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |acc, (i, s)| if *s < acc.1 { (i, *s) } else { acc },
                );
        let Some(vt) = svd.v_t.as_ref() else {
            self.enclose_in_bounding_box(t);
            return;
        };
        if svd.singular_values[imin] > 1e-10 * smax {
            // T is not singular after all (t was merely out of scale with it): no column is
            // dependent, so enclose the sum in its bounding box instead (sound, rare).
            self.enclose_in_bounding_box(t);
            return;
        }
        let mut z: Vec<f64> = (0..n).map(|j| vt[(imin, j)]).collect();
        let (k, zk) = z.iter().enumerate().fold((0, 0.0f64), |acc, (i, v)| {
            if v.abs() > acc.1.abs() {
                (i, *v)
            } else {
                acc
            }
        });
        for v in z.iter_mut() {
            *v /= zk;
        }
        for i in 0..n {
            let resid: f64 = (0..n).map(|j| self.generators[(i, j)] * z[j]).sum::<f64>();
            err[i] += resid.abs()
                + gamma(n + 2)
                    * (0..n)
                        .map(|j| (self.generators[(i, j)] * z[j]).abs())
                        .sum::<f64>();
        }
        for j in 0..n {
            if j != k {
                self.generators.column_mut(j).scale_mut(1.0 + z[j].abs());
            }
        }
        for i in 0..n {
            self.generators[(i, k)] = t[i];
        }
        self.strips = invert(&self.generators);
    }

    /// Fallback of Theorem 2.5 when no reliable decomposition of T exists (extreme
    /// magnitudes): P + seg(t) is inside its bounding box B(c, d + |t|) (Lemma 6.1), taken
    /// as the parallelotope P(diag(d + |t|), c). Sound; non-finite widths are reported as
    /// an overflow by `finish`.
    fn enclose_in_bounding_box(&mut self, t: &OVector<f64, D>) {
        let n = self.dim();
        let mut d = self.center.map(|_| 0.0f64);
        for i in 0..n {
            let s: f64 = (0..n).map(|j| self.generators[(i, j)].abs()).sum::<f64>() + t[i].abs();
            d[i] = s * (1.0 + gamma(n + 2));
        }
        self.generators = OMatrix::<f64, D, D>::from_diagonal(&d);
        self.strips = invert(&self.generators);
    }

    pub(crate) fn finish(mut self, err: OVector<f64, D>) -> Result<Self> {
        self.absorb_rounding(&err)?;
        Ok(self)
    }

    /// Absorb the x-space rounding bound `err` (a box B(0, err)) exactly into the generators
    /// through the strip form, and check the result is finite.
    fn absorb_rounding(&mut self, err: &OVector<f64, D>) -> Result<()> {
        let n = self.dim();
        if self.strips.is_none() {
            // No carried strip form (the set was degenerate when the kernel started): the
            // relative margin first, then the strip form of the result, if it has one, absorbs
            // the x-space bound as for any nondegenerate set. `contains` recomputes exactly
            // this inverse from exactly these generators, so the two always agree on whether
            // the set is degenerate (the x-space bound would otherwise be dropped for a set
            // that `contains` then tests to a few ulps).
            self.generators.scale_mut(1.0 + gamma(4 * n + 4));
            self.strips = invert(&self.generators);
            if self.strips.is_none() {
                return if self
                    .center
                    .iter()
                    .chain(self.generators.iter())
                    .all(|v| v.is_finite())
                {
                    Ok(())
                } else {
                    Err(Error::Overflow {
                        what: "parallelotope",
                    })
                };
            }
        }
        let mut scale = self.center.map(|_| 1.0 + 4.0 * UNIT_ROUNDOFF);
        match self.strips.as_ref() {
            Some(p) => {
                // scale_i = 1 + 2 (|T^-1| err)_i: B(0, err) ⊂ P(T diag(scale - 1), 0).
                for (col, ej) in p.as_slice().chunks_exact(n).zip(err.iter()) {
                    for (si, pv) in scale.iter_mut().zip(col) {
                        *si += 2.0 * (pv * ej).abs();
                    }
                }
            }
            None => scale.fill(1.0 + gamma(4 * n + 4)),
        }
        self.scale_columns(scale.as_mut_slice())
    }

    /// The column scaling T diag(scale) of the rounding absorption, the strip form following
    /// it; checks that the result is finite.
    fn scale_columns(&mut self, scale: &[f64]) -> Result<()> {
        let n = self.dim();
        // The strip form follows the column scaling (rows divided by scale_i). A relative change
        // of about 1e-15 could be skipped, but the factors are large whenever the rounding
        // bound is large against the set (a tiny set far from the origin, a thin set): leaving
        // the rows unscaled there breaks P T = I and with it `contains` and later margins.
        if let Some(p) = self.strips.as_mut() {
            if scale.iter().any(|s| *s > 1.0 + 1e-12) {
                for col in p.as_mut_slice().chunks_exact_mut(n) {
                    for (pv, s) in col.iter_mut().zip(scale.iter()) {
                        *pv /= s;
                    }
                }
            }
        }
        let mut finite = self.center.iter().all(|v| v.is_finite());
        for (col, s) in self
            .generators
            .as_mut_slice()
            .chunks_exact_mut(n)
            .zip(scale.iter())
        {
            for v in col.iter_mut() {
                *v *= s;
                finite &= v.is_finite();
            }
        }
        if finite {
            Ok(())
        } else {
            Err(Error::Overflow {
                what: "parallelotope",
            })
        }
    }

    /// Theorem 2.6: the minimum-volume parallelotope, among the n+1 made of n of the strips of
    /// P and the new strip (all tightened to P ∩ S), containing P ∩ S. Empty gives
    /// [`Error::Empty`]. Works in generator coordinates, so degenerate P and zero-width
    /// strips are handled. Cost O(n^2).
    pub fn intersect_strip(&self, strip: &Strip<D>) -> Result<Self> {
        let mut out = self.clone();
        out.intersect_strip_mut(strip)?;
        Ok(out)
    }

    /// In-place [`Parallelotope::intersect_strip`]; on [`Error::Empty`] the set is unchanged.
    pub fn intersect_strip_mut(&mut self, strip: &Strip<D>) -> Result<()> {
        length(strip.dim(), self.dim(), "strip normal")?;
        self.intersect_slab(strip.normal(), strip.value(), strip.half_width())
    }

    /// Theorem 2.6 with the strip `|d . x - y| <= e` given by parts (validated by the caller).
    ///
    /// Allocation-free for n <= 64 (stack scratch); four passes over n x n data: g = d'T, the
    /// center, the new generators, and the strip-form update fused with the rounding
    /// absorption's |T^-1| err (then the column scaling of T).
    pub(crate) fn intersect_slab(&mut self, d: &OVector<f64, D>, y: f64, e: f64) -> Result<()> {
        let n = self.dim();
        with_scratch(8 * n, |buf| self.intersect_slab_in(d.as_slice(), y, e, buf))
    }

    fn intersect_slab_in(&mut self, d: &[f64], y: f64, e: f64, buf: &mut [f64]) -> Result<()> {
        let n = self.dim();
        let (g, buf) = buf.split_at_mut(n);
        let (err, buf) = buf.split_at_mut(n);
        let (mag, buf) = buf.split_at_mut(n);
        let (row_scale, buf) = buf.split_at_mut(n);
        let (tk, buf) = buf.split_at_mut(n);
        let (mid, buf) = buf.split_at_mut(n);
        let (half, scale) = buf.split_at_mut(n);
        // g = d' T (in generator coordinates), with the magnitude of its terms.
        let mut mag_g = 0.0;
        for (gj, col) in g.iter_mut().zip(self.generators.as_slice().chunks_exact(n)) {
            let (mut s, mut m) = (0.0, 0.0);
            for (dv, tv) in d.iter().zip(col) {
                let v = dv * tv;
                s += v;
                m += v.abs();
            }
            *gj = s;
            mag_g += m;
        }
        let (mut dc, mut mag_c) = (0.0, 0.0);
        for (x, c) in d.iter().zip(self.center.iter()) {
            dc += x * c;
            mag_c += (x * c).abs();
        }
        let delta = dc - y;
        let data_err = gamma(n + 2) * (mag_c + y.abs() + mag_g);
        let (h_mid, h_half) = tighten_into(g, delta, e, data_err, mid, half)?;

        let mut star = None;
        let mut best = h_half;
        for i in 0..n {
            let sc = g[i].abs() * half[i];
            if sc > best {
                best = sc;
                star = Some(i);
            }
        }
        // err accumulates the x-space rounding bound (see crate::rounding).
        if let Some(k) = star {
            let gk = g[k];
            let (mut sum, mut m) = (h_mid, h_mid.abs());
            for j in 0..n {
                if j != k {
                    sum -= g[j] * mid[j];
                    m += (g[j] * mid[j]).abs();
                }
            }
            mid[k] = sum / gk;
            let rel = gamma(n + 3) * m / gk.abs();
            let col = &self.generators.as_slice()[k * n..(k + 1) * n];
            for ((ei, ti), tki) in err.iter_mut().zip(col).zip(tk.iter_mut()) {
                *ei += ti.abs() * rel;
                *tki = *ti;
            }
        }
        // Center c' = c + T a0.
        {
            let c = self.center.as_mut_slice();
            for (mi, ci) in mag.iter_mut().zip(c.iter()) {
                *mi = ci.abs();
            }
            for (col, aj) in self.generators.as_slice().chunks_exact(n).zip(mid.iter()) {
                for ((ci, mi), ti) in c.iter_mut().zip(mag.iter_mut()).zip(col) {
                    let v = ti * aj;
                    *ci += v;
                    *mi += v.abs();
                }
            }
            for (ei, mi) in err.iter_mut().zip(mag.iter()) {
                *ei += gamma(n + 2) * mi;
            }
        }
        // New generators, and the row factors of the strip form (row k: the new strip).
        for (r, w) in row_scale.iter_mut().zip(half.iter()) {
            *r = 1.0 / w;
        }
        let g4 = gamma(4);
        let t = self.generators.as_mut_slice();
        match star {
            Some(k) => {
                let gk = g[k];
                for (j, col) in t.chunks_exact_mut(n).enumerate() {
                    if j == k {
                        let fk = h_half / gk;
                        for ((ci, tv), ei) in col.iter_mut().zip(tk.iter()).zip(err.iter_mut()) {
                            *ci = fk * tv;
                            *ei += g4 * ci.abs();
                        }
                    } else {
                        let f = g[j] / gk;
                        let w = half[j];
                        for ((ci, tv), ei) in col.iter_mut().zip(tk.iter()).zip(err.iter_mut()) {
                            let ft = f * tv;
                            *ei += g4 * w * (ci.abs() + ft.abs());
                            *ci = w * (*ci - ft);
                        }
                    }
                }
                row_scale[k] = 1.0 / h_half;
            }
            None => {
                for (col, w) in t.chunks_exact_mut(n).zip(half.iter()) {
                    for (ci, ei) in col.iter_mut().zip(err.iter_mut()) {
                        *ci *= w;
                        *ei += UNIT_ROUNDOFF * ci.abs();
                    }
                }
            }
        }
        // Strip form: rows scaled by 1/w_j, row k replaced by d / h_half (exact update), in the
        // same pass as scale_i = 1 + 2 (|T^-1| err)_i of the rounding absorption.
        if !row_scale.iter().all(|r| r.is_finite()) {
            self.strips = None;
        }
        let Some(p) = self.strips.as_mut() else {
            let err = OVector::<f64, D>::from_column_slice_generic(
                self.center.shape_generic().0,
                nalgebra::U1,
                err,
            );
            return self.absorb_rounding(&err);
        };
        scale.fill(1.0 + 4.0 * UNIT_ROUNDOFF);
        for ((col, dl), el) in p.as_mut_slice().chunks_exact_mut(n).zip(d).zip(err.iter()) {
            for (pv, r) in col.iter_mut().zip(row_scale.iter()) {
                *pv *= r;
            }
            if let Some(k) = star {
                col[k] = dl * row_scale[k];
            }
            for (si, pv) in scale.iter_mut().zip(col.iter()) {
                *si += 2.0 * (pv * el).abs();
            }
        }
        self.scale_columns(scale)
    }

    /// The strips of another parallelotope that contain it: the rows of its T^-1 when it is
    /// nonsingular (exactly its faces), or its left singular directions when it is degenerate
    /// (zero width across its collapsed directions). Widths are computed from the directions
    /// used, so the strips contain the set whatever the rounding of the inverse.
    pub fn enclosing_strips(&self) -> Vec<Strip<D>> {
        let n = self.dim();
        let dirs: Vec<OVector<f64, D>> = match self.strip_matrix() {
            Some(p) => (0..n).map(|i| p.row(i).transpose().clone_owned()).collect(),
            None => {
                let tm = DMatrix::from_iterator(n, n, self.generators.iter().cloned());
                match crate::zonotope::robust_svd(&tm).and_then(|svd| svd.u) {
                    Some(u) => (0..n)
                        .map(|k| {
                            let mut v = self.center.map(|_| 0.0f64);
                            for i in 0..n {
                                v[i] = u[(i, k)];
                            }
                            v
                        })
                        .collect(),
                    // No decomposition: the axis directions (the bounding box) are sound.
                    None => (0..n)
                        .map(|k| {
                            let mut v = self.center.map(|_| 0.0f64);
                            v[k] = 1.0;
                            v
                        })
                        .collect(),
                }
            }
        };
        dirs.into_iter()
            .filter_map(|p| {
                let mut width = 0.0;
                for j in 0..n {
                    let (v, m) = dot_with_magnitude(&p, &self.generators.column(j).clone_owned());
                    width += v.abs() + gamma(n + 1) * m;
                }
                let (value, mag) = dot_with_magnitude(&p, &self.center);
                let width = width * (1.0 + gamma(n + 2)) + gamma(n + 2) * mag;
                Strip::new(p, value, width).ok()
            })
            .collect()
    }

    /// Parallelotope ∩ parallelotope: intersect with the other's n strips, one at a time, by
    /// Theorem 2.6 (contains the intersection; O(n^3)). Empty gives [`Error::Empty`] with the
    /// index of the strip that emptied it.
    pub fn intersect(&self, other: &Self) -> Result<Self> {
        length(other.dim(), self.dim(), "other parallelotope")?;
        let mut out = self.clone();
        for (i, s) in other.enclosing_strips().iter().enumerate() {
            out.intersect_strip_mut(s)
                .map_err(|e| e.at_measurement(i))?;
        }
        Ok(out)
    }

    /// Proposition 3.1 (fixed-shape tightening P_T{X}, (3.22)): keep the strip directions of P
    /// and shrink each strip to the range of the points X. Contains X; the minimum among
    /// parallelotopes with P's directions. Errors: no points (empty), degenerate P (its
    /// directions are undefined: [`Error::Singular`]). Cost O(k n^2).
    pub fn tighten(&self, points: &[OVector<f64, D>]) -> Result<Self> {
        let n = self.dim();
        if points.is_empty() {
            return Err(Error::empty());
        }
        let p = self.strip_matrix().ok_or(Error::Singular {
            what: "parallelotope shape (generators)",
        })?;
        let mut lo = self.center.map(|_| f64::INFINITY);
        let mut hi = self.center.map(|_| f64::NEG_INFINITY);
        let mut err = self.center.map(|_| 0.0f64);
        for q in points {
            length(q.len(), n, "point")?;
            finite_vector(q, "points")?;
            let dq = q - &self.center;
            let mut a = &p * &dq;
            a += &p * (&dq - &self.generators * &a); // one step of iterative refinement
            let r = &dq - &self.generators * &a;
            for i in 0..n {
                lo[i] = lo[i].min(a[i]);
                hi[i] = hi[i].max(a[i]);
                let mag: f64 = (0..n)
                    .map(|j| (self.generators[(i, j)] * a[j]).abs())
                    .sum::<f64>()
                    + dq[i].abs();
                err[i] = err[i]
                    .max(r[i].abs() + gamma(n + 2) * (mag + q[i].abs() + self.center[i].abs()));
            }
        }
        let mut out = self.clone();
        let mut mid = lo.clone();
        for i in 0..n {
            mid[i] = 0.5 * (lo[i] + hi[i]);
            let w = 0.5 * (hi[i] - lo[i]);
            let w = w + 2.0 * UNIT_ROUNDOFF * (w + mid[i].abs());
            out.generators.column_mut(i).scale_mut(w);
            lo[i] = w;
        }
        out.center = &self.center + &self.generators * &mid;
        for i in 0..n {
            let mag: f64 = (0..n)
                .map(|j| (self.generators[(i, j)] * mid[j]).abs())
                .sum::<f64>()
                + self.center[i].abs();
            err[i] += gamma(n + 3) * mag;
        }
        out.strips = if lo.iter().all(|w| *w > 0.0) {
            let mut q = p;
            for i in 0..n {
                q.row_mut(i).scale_mut(1.0 / lo[i]);
            }
            Some(q)
        } else {
            None
        };
        out.finish(err)
    }

    /// Minkowski sum P + Q: Theorem 3.1 (optimal) in the plane, otherwise Q's generators
    /// absorbed one at a time by Theorem 2.5. Contains the exact sum.
    pub fn minkowski_sum(&self, other: &Self) -> Result<Self> {
        let n = self.dim();
        length(other.dim(), n, "other parallelotope")?;
        let id = OMatrix::<f64, D, D>::identity_generic(
            self.center.shape_generic().0,
            self.center.shape_generic().0,
        );
        let u = other.center.clone_owned();
        self.time_update(&id, &id, &u, &other.generators)
    }
}

struct MappedParallelotope<D: Dim>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    set: Parallelotope<D>,
    err: OVector<f64, D>,
}
