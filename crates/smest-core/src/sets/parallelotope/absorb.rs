//! Theorem 2.5 (SPEC 1.2): a parallelotope absorbing a segment (the minimum-volume choice among
//! the n+1 generator subsets), the time update (2.20) and the Minkowski sum built from it, and
//! the absorption of each kernel's rounding error into the generators (see [`crate::rounding`]).

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, OMatrix, OVector};

use crate::check::{finite_vector, length};
use crate::linalg::{
    approximate_inverse, invert, invert_certified, robust_svd, with_scratch, InverseCertificate,
};
use crate::rounding::{gamma, UNIT_ROUNDOFF};
use crate::{Error, Result};

use super::{MappedParallelotope, Parallelotope};

/// Residual bound (`InverseCertificate::residual`) above which a carried strip form is
/// recomputed after its absorption: fresh inverses of the filter's sets certify at about
/// 1e-14, and Theorem 2.5 sends coordinates whose residual exceeds 1e-8 of the data down its
/// (costly) degenerate path.
const STRIP_FORM_REFRESH: f64 = 1e-10;

impl<D: Dim> Parallelotope<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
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
        self.time_update_with(a, b, u, w, None)
    }

    /// [`Self::time_update`] with `a_inv`, any approximate inverse of A: the strip form of the
    /// image is then the carried form times A^-1 (T'^-1 = T^-1 A^-1, one product) instead of
    /// a fresh inversion of A T. That form is an uncertified approximation until the final
    /// rounding absorption certifies it (Theorem 2.5 bounds the residual of every coordinate
    /// it takes from it). Always contains the exact sum. Cost O(n^2 (n + q)).
    pub(crate) fn time_update_with<P: Dim, Q: Dim>(
        &self,
        a: &OMatrix<f64, D, D>,
        b: &OMatrix<f64, D, P>,
        u: &OVector<f64, P>,
        w: &OMatrix<f64, D, Q>,
        a_inv: Option<&OMatrix<f64, D, D>>,
    ) -> Result<Self>
    where
        DefaultAllocator: Allocator<D, P> + Allocator<P> + Allocator<D, Q>,
    {
        crate::check::time_update_args(self.dim(), a, b, u, w)?;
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
            let (t, e) = crate::sets::planar::sum_generators(&out.generators, &w2);
            out.generators = t;
            for i in 0..2 {
                err[i] += e[i];
            }
            out.strips = approximate_inverse(&out.generators);
        } else {
            // No certificate here: Theorem 2.5 bounds the residual t - T h of the coordinates
            // it takes from this inverse (into `err`), and the final absorption certifies the
            // strip form before relying on it.
            out.strips = match (self.strips.as_ref(), a_inv) {
                (Some(p), Some(ai)) => Some(p * ai).filter(|q| q.iter().all(|v| v.is_finite())),
                _ => None,
            }
            .or_else(|| approximate_inverse(&out.generators));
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
    /// into `err`. Allocation-free on the strip-form path for n <= 102.
    pub(crate) fn absorb_column_slice(&mut self, t: &[f64], err: &mut [f64]) {
        let n = self.dim();
        if t.iter().all(|x| *x == 0.0) {
            return;
        }
        if self.strips.is_some() {
            let done = with_scratch(5 * n, |buf| {
                let (h, buf) = buf.split_at_mut(n);
                let (th, buf) = buf.split_at_mut(n);
                let (mag, buf) = buf.split_at_mut(n);
                let size = &mut buf[..];
                let p = self.strips.as_ref().expect("checked above");
                // h = T^-1 t (same summation order as nalgebra's gemv). A segment along an axis
                // (diagonal process noise: W = diag(eps_w)) takes one column of the strip form
                // (the other terms are zeros, so the values are the same).
                let mut support = t.iter().enumerate().filter(|(_, v)| **v != 0.0);
                let axis = match (support.next(), support.next()) {
                    (Some((j, _)), None) => Some(j),
                    _ => None,
                };
                match axis {
                    Some(j) => {
                        let col = &p.as_slice()[j * n..(j + 1) * n];
                        for (hi, pv) in h.iter_mut().zip(col) {
                            *hi = pv * t[j];
                        }
                    }
                    None => {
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
    /// already accounted in `err`). `work` is scratch of length 2n (its first n entries may
    /// hold anything on entry).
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
        let (inv_r, ratio) = work.split_at_mut(n);
        // The new columns and, in the same pass (the same order), the bound gamma(4) |T'| of
        // their rounding.
        let g4 = gamma(4);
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
                for ((cv, tv), ei) in col.iter_mut().zip(t.iter()).zip(err.iter_mut()) {
                    *cv = rk * tv;
                    *ei += g4 * cv.abs();
                }
            } else {
                for (cv, ei) in col.iter_mut().zip(err.iter_mut()) {
                    *cv *= rj;
                    *ei += g4 * cv.abs();
                }
            }
        }
        if let Some(p) = self.strips.as_mut() {
            if k < n {
                let hk = h[k];
                let rk = 1.0 + 1.0 / hs;
                let hk_rk = hk * rk;
                // The ratios h_j / h_k once (n divisions instead of n^2; the same roundings).
                for (f, hj) in ratio.iter_mut().zip(h.iter()) {
                    *f = hj / hk;
                }
                for col in p.as_mut_slice().chunks_exact_mut(n) {
                    let pk = col[k];
                    for ((pv, f), ir) in col.iter_mut().zip(ratio.iter()).zip(inv_r.iter()) {
                        *pv = (*pv - f * pk) * ir;
                    }
                    col[k] = pk / hk_rk;
                }
            } else {
                for col in p.as_mut_slice().chunks_exact_mut(n) {
                    for (pv, ir) in col.iter_mut().zip(inv_r.iter()) {
                        *pv *= ir;
                    }
                }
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
        let Some(svd) = robust_svd(&tm) else {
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
                // The rounding of t - T h: gamma_{n+2} (|t| + |T| |h|), row by row.
                let th: f64 = (0..n).map(|j| (tm[(i, j)] * hd[j]).abs()).sum();
                err[i] += res[i].abs() + gamma(n + 2) * (tv[i].abs() + th);
            }
            self.strips = None;
            let mut work = vec![0.0; 2 * n];
            self.apply_theorem_2_5(h.as_slice(), t.as_slice(), err.as_mut_slice(), &mut work);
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

    /// [`Self::finish`] with the certificate `cert` of the current strip form (the caller
    /// guarantees generators and strip form are exactly the pair `cert` was built from, e.g.
    /// by [`crate::linalg::invert_certified`] with nothing absorbed since): the rounding
    /// absorption without certifying the same pair twice. Cost O(n^2).
    pub(crate) fn finish_certified(
        mut self,
        err: OVector<f64, D>,
        cert: &InverseCertificate<D>,
    ) -> Result<Self> {
        if self.strips.is_none() {
            return self.finish(err);
        }
        self.absorb_with(cert, &err)?;
        Ok(self)
    }

    /// Absorb the x-space rounding bound `err` (a box B(0, err)) into the generators, and
    /// check the result is finite. The strip form is never trusted as carried: it is
    /// certified first ([`InverseCertificate`], O(n^3)), or, when the certificate fails,
    /// recomputed by the certified [`crate::linalg::invert`]; with a certificate, column i is
    /// scaled by `s_i = 1 + beta_i` (rounded up), where `beta` bounds `|T'^-1| (err + u |T| 1)`
    /// for the scaled `T' = fl(T diag s)` ([`InverseCertificate::absorption_bound`]), so
    /// `P(T, c) + B(0, err) ⊂ P(T', c)` exactly. Without one (numerically singular T) the
    /// degenerate absorption runs. Cost O(n^3).
    pub(super) fn absorb_rounding(&mut self, err: &OVector<f64, D>) -> Result<()> {
        let n = self.dim();
        let carried = self
            .strips
            .as_ref()
            .and_then(|p| InverseCertificate::new(p, &self.generators));
        let cert = match carried {
            Some(c) => c,
            None => {
                // No certified strip form (none carried: the set was degenerate when the
                // kernel started; or a stale one): the relative margin first, then the strip
                // form of the result, if it has one, absorbs the x-space bound as for any
                // nondegenerate set. `contains` recomputes exactly this inverse from exactly
                // these generators, so the two always agree on whether the set is degenerate.
                // fl((1 + g) T) = (1 + g) T + F with |F| <= u (1 + g) |T|, so
                // P(T, c) ⊂ P(fl((1 + g) T), c) + B(0, u |T| 1) (the rows of |F| / (1 + g)):
                // that bound joins err (rounded up; review of 2026-12-18: without it a T of
                // Skeel condition > 4n + 4 lost a vertex by 2.9e-7).
                let mut err = err.clone();
                let up = UNIT_ROUNDOFF * (1.0 + gamma(n + 2));
                for col in self.generators.as_slice().chunks_exact(n) {
                    for (ei, tv) in err.iter_mut().zip(col) {
                        *ei += up * tv.abs();
                    }
                }
                err.iter_mut().for_each(|v| *v *= 1.0 + gamma(n + 2));
                self.generators.scale_mut(1.0 + gamma(4 * n + 4));
                let cert = match invert_certified(&self.generators) {
                    Some((p, c)) => {
                        self.strips = Some(p);
                        c
                    }
                    None => {
                        self.strips = None;
                        return self.absorb_rounding_degenerate(&err);
                    }
                };
                return self.absorb_with(&cert, &err);
            }
        };
        // A carried form that has drifted (the filter no longer re-inverts at every time
        // update, see `time_update_with`) is used once more, certified, then replaced by a
        // fresh inverse of the result (certified in its turn before any later use).
        let drifted = cert.residual() > STRIP_FORM_REFRESH;
        self.absorb_with(&cert, err)?;
        if drifted {
            if let Some(p) = approximate_inverse(&self.generators) {
                self.strips = Some(p);
            }
        }
        Ok(())
    }

    /// Scale the columns so that `P(T, c) + B(0, err) ⊂ P(T', c)` exactly, by the certificate
    /// `cert` of the carried strip form (see [`Self::absorb_rounding`]).
    fn absorb_with(&mut self, cert: &InverseCertificate<D>, err: &OVector<f64, D>) -> Result<()> {
        let n = self.dim();
        if err.iter().all(|v| *v == 0.0) {
            // Nothing to absorb: no scaling (and no rounding of one).
            return self.scale_columns(&[]);
        }
        with_scratch(2 * n, |buf| {
            let (e, scale) = buf.split_at_mut(n);
            // e = err + u |T| 1: the rounding of the column scaling itself.
            e.copy_from_slice(err.as_slice());
            for col in self.generators.as_slice().chunks_exact(n) {
                for (ei, tv) in e.iter_mut().zip(col) {
                    *ei += UNIT_ROUNDOFF * tv.abs();
                }
            }
            let Some(p) = self.strips.as_ref() else {
                return Err(Error::Invalid(
                    "rounding absorption without the certified strip form".into(),
                ));
            };
            cert.absorption_bound(p, e, scale);
            for s in scale.iter_mut() {
                *s = (1.0 + *s) * (1.0 + 4.0 * UNIT_ROUNDOFF);
            }
            self.scale_columns(scale)
        })
    }

    /// [`Self::absorb_rounding`] for a set that stays degenerate: a relative margin cannot
    /// cover an absolute bound across a flat direction, so B(0, err) is absorbed as its n axis
    /// segments by Theorem 2.5 (whose degenerate path fills or frees a slot, making the set
    /// full-dimensional where err is not 0); the rounding of those absorptions then goes
    /// through the strip form of the result, or, if there is still none, into the bounding
    /// box (Lemma 6.1). Deep run seed 15746062852948548418 of `tests/filter.rs`: dropping
    /// the bound here lost a truth 1e-12 outside a set 2e-15 thin.
    fn absorb_rounding_degenerate(&mut self, err: &OVector<f64, D>) -> Result<()> {
        let finite = |s: &Self| {
            if s.center
                .iter()
                .chain(s.generators.iter())
                .all(|v| v.is_finite())
            {
                Ok(())
            } else {
                Err(Error::Overflow {
                    what: "parallelotope",
                })
            }
        };
        if err.iter().all(|v| *v == 0.0) {
            return finite(self);
        }
        let mut rest = self.center.map(|_| 0.0f64);
        let mut seg = self.center.map(|_| 0.0f64);
        for (i, ei) in err.iter().enumerate() {
            if *ei != 0.0 {
                seg.fill(0.0);
                seg[i] = *ei;
                self.absorb_column_slice(seg.as_slice(), rest.as_mut_slice());
            }
        }
        if self.strips.is_some() {
            return self.absorb_rounding(&rest);
        }
        // Sound: P + B(0, rest) is inside B(c, d + rest).
        self.enclose_in_bounding_box(&rest);
        finite(self)
    }

    /// The column scaling T diag(scale) of the rounding absorption, the strip form following
    /// it; checks that the result is finite (an empty `scale`: the check alone).
    pub(super) fn scale_columns(&mut self, scale: &[f64]) -> Result<()> {
        let n = self.dim();
        // The strip form follows the column scaling (rows divided by scale_i). A relative change
        // of about 1e-15 could be skipped, but the factors are large whenever the rounding
        // bound is large against the set (a tiny set far from the origin, a thin set): leaving
        // the rows unscaled there breaks P T = I and with it the next certificate. The rows
        // are multiplied by 1 / scale_i (n divisions instead of n^2; the strip form is only
        // an approximation, certified again before any absorption relies on it).
        if let Some(p) = self.strips.as_mut() {
            if scale.iter().any(|s| *s > 1.0 + 1e-12) {
                with_scratch(n, |inv| {
                    for (r, s) in inv.iter_mut().zip(scale.iter()) {
                        *r = 1.0 / s;
                    }
                    for col in p.as_mut_slice().chunks_exact_mut(n) {
                        for (pv, r) in col.iter_mut().zip(inv.iter()) {
                            *pv *= r;
                        }
                    }
                });
            }
        }
        let mut finite = self.center.iter().all(|v| v.is_finite());
        if scale.is_empty() {
            finite &= self.generators.iter().all(|v| v.is_finite());
        }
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
