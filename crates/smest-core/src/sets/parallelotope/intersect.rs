//! Theorem 2.6 (SPEC 1.4): a parallelotope intersected with a strip (the minimum-volume choice
//! among the n+1 strip subsets), and parallelotope ∩ parallelotope through the enclosing strips.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DefaultAllocator, Dim, OVector};

use crate::check::length;
use crate::linalg::{dot_with_magnitude, robust_svd, with_scratch};
use crate::rounding::{gamma, UNIT_ROUNDOFF};
use crate::sets::interval_box::cut_in_place;
use crate::sets::strip::{tighten_into, Strip};
use crate::Result;

use super::Parallelotope;

impl<D: Dim> Parallelotope<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    /// Theorem 2.6 with the strip `|d . x - y| <= e` given by parts (validated by the caller),
    /// its rounding bound absorbed at once (certified, O(n^3): see
    /// [`Parallelotope::intersect_slabs`] for the O(n^2)-per-strip sequence).
    pub(crate) fn intersect_slab(&mut self, d: &OVector<f64, D>, y: f64, e: f64) -> Result<()> {
        let n = self.dim();
        with_scratch(8 * n, |buf| {
            let (pending, buf) = buf.split_at_mut(n);
            self.intersect_slab_deferred(d.as_slice(), y, e, pending, buf)?;
            self.absorb_pending(pending)
        })
    }

    /// Theorem 2.6 with the strips `(d_i, y_i, e_i)` in turn (validated by the caller), with one
    /// certified rounding absorption at the end instead of one per strip. Between strips the
    /// kernels' rounding bounds are carried as an x-space box: the truth is in P + B(0, E), so
    /// the next strip is widened by |d| . E (x = p + b with |b| <= E and |d . x - y| <= e gives
    /// |d . p - y| <= e + |d| . E), and (P + B(0, E)) ∩ S ⊂ (P ∩ S_widened) + B(0, E): the
    /// bounds add up, and B(0, E) is absorbed once at the end through a certified strip form
    /// ([`Self::absorb_rounding`]). A set that loses its strip form on the way absorbs its bound
    /// at once. Cost O(n^2) per strip plus one O(n^3) certificate. An error names the strip
    /// (`at_measurement`); the set is then partly updated (callers keep a copy).
    pub(crate) fn intersect_slabs<'a>(
        &mut self,
        strips: impl IntoIterator<Item = (&'a [f64], f64, f64)>,
    ) -> Result<()> {
        let n = self.dim();
        with_scratch(8 * n, |buf| {
            let (pending, buf) = buf.split_at_mut(n);
            for (i, (d, y, e)) in strips.into_iter().enumerate() {
                buf.fill(0.0);
                self.intersect_slab_deferred(d, y, e, pending, buf)
                    .map_err(|err| err.at_measurement(i))?;
            }
            self.absorb_pending(pending)
        })
    }

    /// [`Parallelotope::intersect_strip`] for several strips in turn, with one certified
    /// rounding absorption (see `intersect_slabs`): the result contains P ∩ S_1 ∩ ... ∩ S_m.
    /// Empty gives [`crate::Error::Empty`] naming the strip. Cost O(n^2 m + n^3).
    pub fn intersect_strips(&self, strips: &[Strip<D>]) -> Result<Self> {
        for s in strips {
            length(s.dim(), self.dim(), "strip normal")?;
        }
        let mut out = self.clone();
        out.intersect_slabs(
            strips
                .iter()
                .map(|s| (s.normal().as_slice(), s.value(), s.half_width())),
        )?;
        Ok(out)
    }

    /// One step of a deferred Theorem 2.6 sequence driven by the caller (as
    /// [`Self::intersect_slabs`], for callers that decide strip by strip, e.g. from the current
    /// set): the strip `|d . x - y| <= e` widened by `|d| . pending`, this kernel's rounding
    /// bound added to `pending` (length n) instead of absorbed. The truth stays in
    /// `self + B(0, pending)`; [`Self::absorb_pending`] ends the sequence (one certificate).
    /// Errors as `intersect_slabs` (empty: the set and `pending` unchanged). Cost O(n^2).
    pub(crate) fn intersect_slab_pending(
        &mut self,
        d: &[f64],
        y: f64,
        e: f64,
        pending: &mut [f64],
    ) -> Result<()> {
        let n = self.dim();
        with_scratch(7 * n, |buf| {
            self.intersect_slab_deferred(d, y, e, pending, buf)
        })
    }

    /// Absorb the carried bound `pending` (certified, O(n^3)) and clear it.
    pub(crate) fn absorb_pending(&mut self, pending: &mut [f64]) -> Result<()> {
        let e = OVector::<f64, D>::from_column_slice_generic(
            self.center.shape_generic().0,
            nalgebra::U1,
            pending,
        );
        pending.fill(0.0);
        self.absorb_rounding(&e)
    }

    /// Theorem 2.6: the minimum-volume parallelotope, among the n+1 made of n of the strips of
    /// P and the new strip (all tightened to P ∩ S), containing P ∩ S. Empty gives
    /// [`crate::Error::Empty`]. Works in generator coordinates, so degenerate P and zero-width
    /// strips are handled. Cost O(n^2).
    pub fn intersect_strip(&self, strip: &Strip<D>) -> Result<Self> {
        let mut out = self.clone();
        out.intersect_strip_mut(strip).map(|()| out)
    }

    /// In-place [`Parallelotope::intersect_strip`]; on [`crate::Error::Empty`] the set is unchanged.
    pub fn intersect_strip_mut(&mut self, strip: &Strip<D>) -> Result<()> {
        cut_in_place(self.dim(), strip, |d, y, e| self.intersect_slab(d, y, e))
    }

    /// Theorem 2.6 on P ∩ S, S widened by the carried bound `err` (x-space, see
    /// `intersect_slabs`), adding this kernel's rounding bound to `err` (not absorbed). Three
    /// passes over n x n data: g = d'T (four columns at a time), the new generators with the
    /// center, the strip-form update. `buf`: zeroed scratch of 7n. Errors: empty (the set and
    /// `err` unchanged), non-finite results ([`crate::Error::Overflow`]).
    fn intersect_slab_deferred(
        &mut self,
        d: &[f64],
        y: f64,
        e: f64,
        err: &mut [f64],
        buf: &mut [f64],
    ) -> Result<()> {
        let n = self.dim();
        let (g, buf) = buf.split_at_mut(n);
        let (mag, buf) = buf.split_at_mut(n);
        let (row_scale, buf) = buf.split_at_mut(n);
        let (tk, buf) = buf.split_at_mut(n);
        let (mid, half) = buf.split_at_mut(n);
        let half = &mut half[..n];
        // The strip widened by |d| . err (rounded up: n + 1 nonnegative terms).
        let mut widen = 0.0;
        for (dv, ev) in d.iter().zip(err.iter()) {
            widen += dv.abs() * ev;
        }
        let e = if widen > 0.0 {
            (e + widen) * (1.0 + gamma(n + 3))
        } else {
            e
        };
        // g = d' T (in generator coordinates), with the magnitude of its terms.
        let mag_g = row_times_columns(d, self.generators.as_slice(), g);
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
        // New generators, and the row factors of the strip form (row k: the new strip).
        for (r, w) in row_scale.iter_mut().zip(half.iter()) {
            *r = 1.0 / w;
        }
        // Center c' = c + T a0, accumulated from each old column in the same pass that
        // replaces it (the same sum in the same order as a separate pass).
        let g4 = gamma(4);
        let c = self.center.as_mut_slice();
        for (mi, ci) in mag.iter_mut().zip(c.iter()) {
            *mi = ci.abs();
        }
        let t = self.generators.as_mut_slice();
        match star {
            Some(k) => {
                let gk = g[k];
                // Per entry: the center term of the old column, then its replacement (the
                // entries are independent, so one loop gives the same values as two passes).
                let (c, mag, err, tk) = (&mut c[..n], &mut mag[..n], &mut err[..n], &tk[..n]);
                for (j, col) in t.chunks_exact_mut(n).enumerate() {
                    let col = &mut col[..n];
                    let aj = mid[j];
                    if j == k {
                        let fk = h_half / gk;
                        for i in 0..n {
                            let v = col[i] * aj;
                            c[i] += v;
                            mag[i] += v.abs();
                            let s = fk * tk[i];
                            col[i] = s;
                            err[i] += g4 * s.abs();
                        }
                    } else {
                        let f = g[j] / gk;
                        let w = half[j];
                        for i in 0..n {
                            let old = col[i];
                            let v = old * aj;
                            c[i] += v;
                            mag[i] += v.abs();
                            let ft = f * tk[i];
                            err[i] += g4 * w * (old.abs() + ft.abs());
                            col[i] = w * (old - ft);
                        }
                    }
                }
                row_scale[k] = 1.0 / h_half;
            }
            None => {
                // Per entry: the center term of the old column, then the column scaling (the
                // entries are independent, so one loop gives the same values as two passes).
                let (c, mag, err) = (&mut c[..n], &mut mag[..n], &mut err[..n]);
                for (j, col) in t.chunks_exact_mut(n).enumerate() {
                    let col = &mut col[..n];
                    let (w, aj) = (half[j], mid[j]);
                    for i in 0..n {
                        let v = col[i] * aj;
                        c[i] += v;
                        mag[i] += v.abs();
                        let s = col[i] * w;
                        col[i] = s;
                        err[i] += UNIT_ROUNDOFF * s.abs();
                    }
                }
            }
        }
        for (ei, mi) in err.iter_mut().zip(mag.iter()) {
            *ei += gamma(n + 2) * mi;
        }
        if !err.iter().all(|v| v.is_finite()) {
            // Every new generator and center entry entered `err` through its magnitude.
            return Err(crate::Error::Overflow {
                what: "parallelotope",
            });
        }
        // Strip form: rows scaled by 1/w_j, row k replaced by d / h_half (exact update of the
        // exact inverse; the computed one is certified before any absorption relies on it).
        if !row_scale.iter().all(|r| r.is_finite()) {
            self.strips = None;
        }
        let Some(p) = self.strips.as_mut() else {
            let e = OVector::<f64, D>::from_column_slice_generic(
                self.center.shape_generic().0,
                nalgebra::U1,
                err,
            );
            err.fill(0.0);
            return self.absorb_rounding(&e);
        };
        for (l, col) in p.as_mut_slice().chunks_exact_mut(n).enumerate() {
            let col = &mut col[..n];
            if let Some(k) = star {
                col[k] = d[l]; // times row_scale[k] below: d_l / h_half
            }
            for (pv, r) in col.iter_mut().zip(row_scale.iter()) {
                *pv *= r;
            }
        }
        Ok(())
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
                match robust_svd(&tm).and_then(|svd| svd.u) {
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
    /// Theorem 2.6 (contains the intersection; O(n^3)). Empty gives [`crate::Error::Empty`] with the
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
}

/// `g_j = d . t_j` for the columns `t_j` of the column-major n x n slice `t`; returns the sum
/// over j of `|d| . |t_j|` (added column by column). Four columns run at a time with their own
/// accumulators: each sum is formed in the same order (the same roundings) as one column at a
/// time, without one long dependency chain.
#[inline]
fn row_times_columns(d: &[f64], t: &[f64], g: &mut [f64]) -> f64 {
    let n = d.len();
    let mut mag = 0.0;
    let quads = n / 4;
    for (q4, gq) in g.chunks_exact_mut(4).take(quads).enumerate() {
        let base = 4 * q4 * n;
        let (c0, rest) = t[base..base + 4 * n].split_at(n);
        let (c1, rest) = rest.split_at(n);
        let (c2, c3) = rest.split_at(n);
        let (mut s, mut m) = ([0.0f64; 4], [0.0f64; 4]);
        for ((((dv, a), b), c), e) in d.iter().zip(c0).zip(c1).zip(c2).zip(c3) {
            let v = [dv * a, dv * b, dv * c, dv * e];
            for q in 0..4 {
                s[q] += v[q];
                m[q] += v[q].abs();
            }
        }
        gq.copy_from_slice(&s);
        for mq in m {
            mag += mq;
        }
    }
    let cols = t.chunks_exact(n).skip(4 * quads);
    for (gj, col) in g[4 * quads..].iter_mut().zip(cols) {
        let (mut s, mut m) = (0.0, 0.0);
        for (dv, tv) in d.iter().zip(col) {
            let v = dv * tv;
            s += v;
            m += v.abs();
        }
        *gj = s;
        mag += m;
    }
    mag
}
