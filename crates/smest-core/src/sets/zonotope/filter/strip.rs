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

    /// The strip normal seen from the set: `a = G'd` into `self.a`, `d'c`, `|d|'err` and the
    /// magnitudes of their terms (for the rounding bounds): returns `(sum_jk |d_k g_kj|, d'c,
    /// sum_k |d_k c_k|, |d|'err)`. Cost O(n r).
    fn project(&mut self, d: &[f64]) -> (f64, f64, f64, f64) {
        let (n, r) = (self.n, self.r);
        self.a.clear();
        let mut mag_a = 0.0f64;
        for col in self.g[..n * r].chunks_exact(n) {
            let (mut s, mut m) = (0.0, 0.0);
            for (dv, x) in d.iter().zip(col) {
                let v = dv * x;
                s += v;
                m += v.abs();
            }
            self.a.push(s);
            mag_a += m;
        }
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
    fn tighten_generators(&mut self, d: &[f64], y: f64, e: f64) -> Result<()> {
        let (n, r) = (self.n, self.r);
        let (mag_a, dc, mag_c, de) = self.project(d);
        // The pending bound B(0, err) enters as one more coefficient (left untightened).
        self.a.push(de * (1.0 + gamma(n + 2)));
        let data_err = gamma(n + r + 4) * (mag_c + mag_a + y.abs());
        let mut mid = std::mem::take(&mut self.lam);
        let mut half = std::mem::take(&mut self.tmp);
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
            for ((col, &mk), &hk) in self.g[..n * r].chunks_exact_mut(n).zip(&mid).zip(&half) {
                for ((x, s), m) in col.iter_mut().zip(shift.iter_mut()).zip(mag.iter_mut()) {
                    let v = *x * mk;
                    *s += v;
                    *m += v.abs() + (*x * hk).abs();
                    *x *= hk;
                }
            }
            for i in 0..n {
                self.c[i] += shift[i];
                self.err[i] += g2 * mag[i];
            }
            self.rows = rows;
        }
        self.lam = mid;
        self.tmp = half;
        out.map(|_| ())
    }

    /// Step 2 of the module doc: the eliminating gain of the tightened strip, in place.
    fn eliminate(&mut self, d: &[f64], y: f64, e: f64) -> Result<()> {
        let (n, r) = (self.n, self.r);
        let (mag_a, dc, mag_c, mut de) = self.project(d);
        let sum_abs_a: f64 = self.a.iter().map(|v| v.abs()).sum();
        de *= 1.0 + gamma(n + 2);
        // The range of d'x over Z ⊕ B(0, err), widened by the rounding of dc and of sum |a_j|.
        let data_err = gamma(n + r + 4) * (mag_c + mag_a + de);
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
        // Row magnitudes sum_j |g_ij| before the shear.
        let mut row_mag = std::mem::take(&mut self.tmp);
        row_mag.clear();
        row_mag.resize(n, 0.0);
        for (col, aj) in self.g[..n * r].chunks_exact_mut(n).zip(&self.a) {
            for ((x, li), rm) in col.iter_mut().zip(&self.lam).zip(row_mag.iter_mut()) {
                *rm += x.abs();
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
        self.tmp = row_mag;
    }
}
