//! Zonotope ∩ strip (the measurement update (2.21) of the zonotope filter): Theorem 2.6
//! generalised from parallelotopes to zonotopes, in two steps.
//!
//! 1. Tightening in generator coordinates (Theorem 2.6's intervals): over
//!    Z ∩ S = { c + G ξ : |ξ|_inf <= 1, |a'ξ + d'c - y| <= σ } (a = G'd), each coefficient ξ_k
//!    ranges over an exact interval [lo_k, hi_k]; the zonotope with centre
//!    c + sum_k g_k (lo_k + hi_k)/2 and generators g_k (hi_k - lo_k)/2 lies between Z ∩ S and Z.
//! 2. One step of the gain family of Alamo, Bravo and Camacho ("Guaranteed state estimation
//!    by zonotopes", Automatica 41(6), 2005, Property 1): for every gain λ,
//!    Z ∩ S ⊂ Z(c + λ (y' - d'c), [(I - λ d') G, λ σ']) (S tightened to its range over Z,
//!    S' = (y', σ')). The gain λ = g_k / a_k eliminates generator k, whose slot takes the new
//!    generator λ σ', so the number of generators does not grow; k is the generator of largest
//!    |a_k| (Theorem 2.6's drop rule argmax |g_i| w_i, the strips being already tightened),
//!    and no step is taken when σ' >= max |a_k| (the new strip is the one Theorem 2.6 would
//!    drop). This is also the constraint elimination of constrained zonotopes (Scott,
//!    Raimondo, Marseglia, Braatz, Automatica 69, 2016) after their interval rescaling.
//!    For a parallelotope (order 1) the result is the parallelotope of Theorem 2.6.
//!
//! Measured (benches/README.md, E10): on random systems this choice was tighter than the
//! F-radius gain (Alamo et al.), the gain minimising every interval-hull width (a weighted
//! median per coordinate), the F-radius gain constrained to d'λ = 1 and an elimination
//! restricted to the parallelotope part.

use super::ZonoWork;
use crate::rounding::{gamma, UNIT_ROUNDOFF};
use crate::{Error, Result};

impl ZonoWork {
    /// `Z ⊕ B(0, err) <- an enclosure of (Z ⊕ B(0, err)) ∩ { |d'x - y| <= e }` (module
    /// doc; the generator count is unchanged). [`Error::Empty`] when the intersection is
    /// certainly empty. Cost O(n r).
    pub(crate) fn intersect_slab(&mut self, d: &[f64], y: f64, e: f64) -> Result<()> {
        self.tighten_generators(d, y, e)?;
        self.eliminate(d, y, e)
    }

    /// The strip normal seen from the set: `a = G'd` into `self.a`, the row magnitudes
    /// `sum_j |g_ij|` into `self.row_abs`, `d'c`, `|d|'err` and the magnitudes of their terms
    /// (for the rounding bounds): returns `(sum_jk |d_k g_kj|, d'c, sum_k |d_k c_k|, |d|'err)`.
    /// Cost O(n r).
    fn project(&mut self, d: &[f64]) -> (f64, f64, f64, f64) {
        let (n, r) = (self.n, self.r);
        self.a.clear();
        let mut row_abs = std::mem::take(&mut self.row_abs);
        row_abs.clear();
        row_abs.resize(n, 0.0);
        for col in self.g[..n * r].chunks_exact(n) {
            self.a.push(dot_adding_abs(d, col, &mut row_abs));
        }
        self.row_abs = row_abs;
        self.center_terms(d)
    }

    /// [`Self::project`] from its O(n) part, with `self.a` and `self.row_abs` already
    /// describing the current generators: `(sum_jk |d_k g_kj|, d'c, sum_k |d_k c_k|, |d|'err)`.
    fn center_terms(&self, d: &[f64]) -> (f64, f64, f64, f64) {
        // sum_jk |d_k g_kj| as |d|' (sum_j |g_j|) (the same sum, grouped by rows).
        let mag_a: f64 = d
            .iter()
            .zip(&self.row_abs)
            .map(|(dv, ra)| dv.abs() * ra)
            .sum();
        let (mut dc, mut mag_c, mut de) = (0.0f64, 0.0f64, 0.0f64);
        for ((dv, cv), ev) in d.iter().zip(&self.c).zip(&self.err) {
            dc += dv * cv;
            mag_c += (dv * cv).abs();
            de += dv.abs() * ev;
        }
        (mag_a, dc, mag_c, de)
    }

    /// Theorem 2.6 in generator coordinates: the coefficient of each generator ranges over
    /// the exact interval [lo_k, hi_k] of { |ξ|_inf <= 1, |a'ξ + d'c - y| <= e }; the zonotope
    /// with generators g_k (hi_k - lo_k)/2 and centre c + sum_k g_k (hi_k + lo_k)/2 contains
    /// Z ∩ S and is contained in Z (so its intersection with S is Z ∩ S).
    ///
    /// Leaves the projection of the result for [`Self::eliminate`]: `self.a` = a_k h_k
    /// (h_k = (hi_k - lo_k)/2; `fl(fl(d'g_k) h_k)` is within gamma_{n+3} of d'fl(g_k h_k)
    /// times sum_i |d_i fl(g_ik h_k)|; [`Self::eliminate`] budgets it) and `self.row_abs` the
    /// row sums of |fl(g_k h_k)|.
    fn tighten_generators(&mut self, d: &[f64], y: f64, e: f64) -> Result<()> {
        let (n, r) = (self.n, self.r);
        let (mag_a, dc, mag_c, de) = self.project(d);
        // The pending bound B(0, err) enters as one more coefficient (left untightened).
        self.a.push(de * (1.0 + gamma(n + 2)));
        let data_err = gamma(n + r + 4) * (mag_c + mag_a + y.abs());
        let mut mid = std::mem::take(&mut self.lam);
        let mut half = std::mem::take(&mut self.half);
        mid.clear();
        mid.resize(r + 1, 0.0);
        half.clear();
        half.resize(r + 1, 1.0);
        let out =
            crate::sets::strip::tighten_into(&self.a, dc - y, e, data_err, &mut mid, &mut half);
        if out.is_ok() {
            // Column by column (contiguous); per coordinate the sums run over k in order.
            let g2 = gamma(r + 3);
            let mut rows = std::mem::take(&mut self.rows);
            rows.clear();
            rows.resize(2 * n, 0.0);
            let (shift, mag) = rows.split_at_mut(n);
            mag.iter_mut().zip(&self.c).for_each(|(m, c)| *m = c.abs());
            let row_abs = &mut self.row_abs;
            row_abs.iter_mut().for_each(|v| *v = 0.0);
            for ((col, &mk), &hk) in self.g[..n * r].chunks_exact_mut(n).zip(&mid).zip(&half) {
                for (((x, s), m), ra) in col
                    .iter_mut()
                    .zip(shift.iter_mut())
                    .zip(mag.iter_mut())
                    .zip(row_abs.iter_mut())
                {
                    let v = *x * mk;
                    *s += v;
                    let xh = *x * hk;
                    *m += v.abs() + xh.abs();
                    *ra += xh.abs();
                    *x = xh;
                }
            }
            self.a.truncate(r);
            self.a.iter_mut().zip(&half).for_each(|(a, h)| *a *= h);
            for i in 0..n {
                self.c[i] += shift[i];
                self.err[i] += g2 * mag[i];
            }
            // The carried strip form follows the column scaling of the parallelotope part.
            if self.inv_valid {
                if half[..n].iter().all(|h| *h > 0.0) {
                    shift.iter_mut().zip(&half).for_each(|(s, h)| *s = 1.0 / h);
                    for col in self.inv.as_mut_slice().chunks_exact_mut(n) {
                        col.iter_mut().zip(shift.iter()).for_each(|(p, s)| *p *= s);
                    }
                } else {
                    self.inv_valid = false;
                }
            }
            self.rows = rows;
        }
        self.lam = mid;
        self.half = half;
        out.map(|_| ())
    }

    /// Step 2 of the module doc: the eliminating gain of the tightened strip, in place.
    fn eliminate(&mut self, d: &[f64], y: f64, e: f64) -> Result<()> {
        let (n, r) = (self.n, self.r);
        let (mag_a, dc, mag_c, mut de) = self.center_terms(d);
        let sum_abs_a: f64 = self.a.iter().map(|v| v.abs()).sum();
        de *= 1.0 + gamma(n + 2);
        // The range of d'x over Z ⊕ B(0, err), widened by the rounding of dc and of sum |a_j|:
        // per unit of mag_a, the carried a_k (n + 3), the sum of |a_j| (r - 1), the additions
        // of `reach` (2) and of `dc + reach` (1), i.e. gamma_{n+r+5}; gamma_{n+r+7} is taken.
        let data_err = gamma(n + r + 7) * (mag_c + mag_a + de);
        let reach = sum_abs_a + de + data_err;
        let range = (dc - reach, dc + reach);
        let strip_err = 2.0 * UNIT_ROUNDOFF * (y.abs() + e);
        let strip = (y - e - strip_err, y + e + strip_err);
        if range.0 > strip.1 || range.1 < strip.0 {
            return Err(Error::empty());
        }
        if strip.0 <= range.0 && strip.1 >= range.1 {
            return Ok(()); // the strip contains Z: no information
        }
        let (lo, hi) = (range.0.max(strip.0), range.1.min(strip.1));
        let yt = 0.5 * (lo + hi);
        let st = (hi - yt).max(yt - lo) * (1.0 + 4.0 * UNIT_ROUNDOFF);
        // The generator to eliminate: largest |a_k|, if it exceeds the tightened strip.
        let mut best = None;
        let mut size = st;
        for (k, ak) in self.a.iter().enumerate() {
            if ak.abs() > size {
                size = ak.abs();
                best = Some(k);
            }
        }
        let Some(k) = best else {
            return Ok(());
        };
        let ak = self.a[k];
        self.lam.clear();
        for i in 0..n {
            let l = self.g[k * n + i] / ak;
            self.lam.push(if l.is_finite() { l } else { 0.0 });
        }
        self.apply_gain(k, dc, mag_c + mag_a, sum_abs_a, de, yt, st);
        // The carried strip form: eliminating a column k of the parallelotope part T maps
        // T to (I - λ d') T with column k replaced by λ st, whose inverse is T^-1 with row k
        // replaced by d' / st (the other rows r_j satisfy r_j λ = 0, and d'λ = 1). Eliminating
        // any other generator flattens T into d'x = 0: no strip form.
        if self.inv_valid {
            if k < n && st > 0.0 {
                let inv_st = 1.0 / st;
                for (col, dj) in self.inv.as_mut_slice().chunks_exact_mut(n).zip(d) {
                    col[k] = dj * inv_st;
                }
            } else {
                self.inv_valid = false;
            }
        }
        Ok(())
    }

    /// Apply the gain in `self.lam` to the tightened strip (yt, st): centre shift, generator
    /// shear, the new generator λ st in slot `k`, and the rounding bound (data error of a and
    /// dc included, and what remains of the eliminated generator) added to `err`; the pending
    /// `err` is carried through (I - λ d'): |(I - λ d') e| <= err + |λ| |d|'err.
    #[allow(clippy::too_many_arguments)]
    fn apply_gain(
        &mut self,
        k: usize,
        dc: f64,
        mag_data: f64,
        sum_abs_a: f64,
        de: f64,
        yt: f64,
        st: f64,
    ) {
        let (n, r) = (self.n, self.r);
        let delta = yt - dc;
        let gk = gamma(n + r + 4);
        let g2 = gamma(3);
        // Row magnitudes sum_j |g_ij| before the shear: from the projection of `eliminate`.
        let row_mag = std::mem::take(&mut self.row_abs);
        for (col, aj) in self.g[..n * r].chunks_exact_mut(n).zip(&self.a) {
            for (x, li) in col.iter_mut().zip(&self.lam) {
                *x -= li * aj;
            }
        }
        for i in 0..n {
            let l = self.lam[i];
            let la = l.abs();
            let c_old = self.c[i];
            self.c[i] = c_old + l * delta;
            // The eliminated column is (nearly) zero; what is left of it joins the bound.
            let left = self.g[k * n + i].abs();
            self.g[k * n + i] = l * st;
            self.err[i] = (self.err[i] + la * de) * (1.0 + gk)
                + gk * la * (mag_data + yt.abs() + st)
                + g2 * (c_old.abs() + la * (delta.abs() + sum_abs_a) + row_mag[i])
                + left * (1.0 + gk);
        }
        self.row_abs = row_mag;
    }
}

/// `d'x` by two interleaved partial sums (even and odd i, then the last odd coordinate),
/// adding `|x_i|` to `row_abs[i]` on the way; vectorises. Any summation order keeps the
/// callers' bounds: the rounding of a sum of k products is within gamma_k of the sum of their
/// magnitudes whatever the order ([`crate::rounding`]).
#[inline]
fn dot_adding_abs(d: &[f64], x: &[f64], row_abs: &mut [f64]) -> f64 {
    let n = x.len();
    let h = n / 2 * 2;
    let mut s = [0.0f64; 2];
    for ((dc, xc), rc) in d[..h]
        .chunks_exact(2)
        .zip(x[..h].chunks_exact(2))
        .zip(row_abs[..h].chunks_exact_mut(2))
    {
        for t in 0..2 {
            s[t] += dc[t] * xc[t];
            rc[t] += xc[t].abs();
        }
    }
    let mut dot = s[0] + s[1];
    if h < n {
        dot += d[h] * x[h];
        row_abs[h] += x[h].abs();
    }
    dot
}
