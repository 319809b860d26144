//! Theorem 2.6 for n = 2 (parallelograms, the planar SLAM and localization): the generic
//! kernel of `intersect.rs` written out for 2 x 2 data on the stack, with the same operations
//! in the same order (so bit for bit the same set, strip form and rounding bound: the unit test
//! below checks it against the generic kernel) and its gamma constants folded. Its rounding
//! bound is therefore the generic kernel's, derived there and checked in exact rational
//! arithmetic by `tests/strip_certificate.rs` (n = 2 runs through this kernel).

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector};

use crate::rounding::{gamma, UNIT_ROUNDOFF};
use crate::sets::strip::tighten_into;
use crate::Result;

use super::Parallelotope;

impl<D: Dim> Parallelotope<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    /// `intersect_slab_deferred` for `n = 2` (the caller checks the dimension): Theorem 2.6 on
    /// P ∩ S, S widened by `|d| . err`, this kernel's rounding bound added to `err`. No
    /// scratch, no runtime-length loops. Errors as the generic kernel (empty: the set and
    /// `err` unchanged).
    pub(super) fn intersect_slab_planar(
        &mut self,
        d: &[f64],
        y: f64,
        e: f64,
        err: &mut [f64],
    ) -> Result<()> {
        let (d, err): (&[f64; 2], &mut [f64; 2]) = match (d.try_into(), err.try_into()) {
            (Ok(d), Ok(err)) => (d, err),
            _ => {
                return Err(crate::Error::Invalid(
                    "planar Theorem 2.6 on a set that is not 2-D".into(),
                ))
            }
        };
        // The strip widened by |d| . err (rounded up: n + 1 nonnegative terms).
        let mut widen = 0.0;
        widen += d[0].abs() * err[0];
        widen += d[1].abs() * err[1];
        let e = if widen > 0.0 {
            (e + widen) * (1.0 + gamma(5))
        } else {
            e
        };
        let t: [f64; 4] = match self.generators.as_slice().try_into() {
            Ok(t) => t,
            Err(_) => {
                return Err(crate::Error::Invalid(
                    "planar Theorem 2.6 on a set that is not 2-D".into(),
                ))
            }
        };
        // g = d' T with the magnitude of its terms (the generic order: 0 + first + second).
        let mut g = [0.0f64; 2];
        let mut mag_g = 0.0;
        for j in 0..2 {
            let v = [d[0] * t[2 * j], d[1] * t[2 * j + 1]];
            let (mut s, mut m) = (0.0, 0.0);
            s += v[0];
            m += v[0].abs();
            s += v[1];
            m += v[1].abs();
            g[j] = s;
            mag_g += m;
        }
        let c = [self.center[0], self.center[1]];
        let (mut dc, mut mag_c) = (0.0, 0.0);
        for i in 0..2 {
            dc += d[i] * c[i];
            mag_c += (d[i] * c[i]).abs();
        }
        let delta = dc - y;
        let data_err = gamma(4) * (mag_c + y.abs() + mag_g);
        let (mut mid, mut half) = ([0.0f64; 2], [0.0f64; 2]);
        let (h_mid, h_half) = tighten_into(&g, delta, e, data_err, &mut mid, &mut half)?;

        let mut star = None;
        let mut best = h_half;
        for i in 0..2 {
            let sc = g[i].abs() * half[i];
            if sc > best {
                best = sc;
                star = Some(i);
            }
        }
        let mut tk = [0.0f64; 2];
        if let Some(k) = star {
            let (gk, j) = (g[k], 1 - k);
            let mut sum = h_mid;
            let mut m = h_mid.abs();
            sum -= g[j] * mid[j];
            m += (g[j] * mid[j]).abs();
            mid[k] = sum / gk;
            let rel = gamma(5) * m / gk.abs();
            for i in 0..2 {
                let ti = t[2 * k + i];
                err[i] += ti.abs() * rel;
                tk[i] = ti;
            }
        }
        let mut row_scale = [1.0 / half[0], 1.0 / half[1]];
        let g4 = gamma(4);
        let mut cn = c;
        let mut mag = [c[0].abs(), c[1].abs()];
        let mut tn = t;
        match star {
            Some(k) => {
                let gk = g[k];
                for j in 0..2 {
                    let aj = mid[j];
                    if j == k {
                        let fk = h_half / gk;
                        for i in 0..2 {
                            let v = t[2 * j + i] * aj;
                            cn[i] += v;
                            mag[i] += v.abs();
                            let s = fk * tk[i];
                            tn[2 * j + i] = s;
                            err[i] += g4 * s.abs();
                        }
                    } else {
                        let f = g[j] / gk;
                        let w = half[j];
                        for i in 0..2 {
                            let old = t[2 * j + i];
                            let v = old * aj;
                            cn[i] += v;
                            mag[i] += v.abs();
                            let ft = f * tk[i];
                            err[i] += g4 * w * (old.abs() + ft.abs());
                            tn[2 * j + i] = w * (old - ft);
                        }
                    }
                }
                row_scale[k] = 1.0 / h_half;
            }
            None => {
                for j in 0..2 {
                    let (w, aj) = (half[j], mid[j]);
                    for i in 0..2 {
                        let old = t[2 * j + i];
                        let v = old * aj;
                        cn[i] += v;
                        mag[i] += v.abs();
                        let s = old * w;
                        tn[2 * j + i] = s;
                        err[i] += UNIT_ROUNDOFF * s.abs();
                    }
                }
            }
        }
        self.center[0] = cn[0];
        self.center[1] = cn[1];
        self.generators.as_mut_slice().copy_from_slice(&tn);
        for i in 0..2 {
            err[i] += gamma(4) * mag[i];
        }
        if !err.iter().all(|v| v.is_finite()) {
            // Every new generator and center entry entered `err` through its magnitude.
            return Err(crate::Error::Overflow {
                what: "parallelotope",
            });
        }
        // Strip form: rows scaled by 1/w_j, row k replaced by d / h_half (certified before any
        // absorption relies on it).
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
        for (l, col) in p.as_mut_slice().chunks_exact_mut(2).enumerate() {
            if let Some(k) = star {
                col[k] = d[l]; // times row_scale[k] below: d_l / h_half
            }
            col[0] *= row_scale[0];
            col[1] *= row_scale[1];
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix2, Vector2};

    use crate::linalg::with_scratch;
    use crate::Parallelogram;

    /// The planar kernel gives bit for bit the generic kernel's set, strip form, carried bound
    /// and error, over random, thin, far, degenerate sets and cutting, missing, zero-width and
    /// widened strips (the generic kernel's soundness is checked exactly in
    /// `tests/strip_certificate.rs`).
    #[test]
    fn planar_kernel_is_the_generic_kernel() {
        let mut x = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % 2_000_001) as f64 / 1_000_000.0 - 1.0
        };
        let mut outcomes = [0usize; 3];
        for case in 0..20_000 {
            let scale = [1.0, 1e-9, 1e6, 3.0][case % 4];
            let mut t = Matrix2::new(next(), next(), next(), next()) * scale;
            match case % 7 {
                0 => t.set_column(1, &(t.column(0) * 0.5)), // singular
                1 => t[(1, 1)] = t[(0, 1)] * t[(1, 0)] / t[(0, 0)] * (1.0 + 1e-12), // thin
                2 => t.fill(0.0),
                _ => {}
            }
            let far = if case % 5 == 0 { 1e8 } else { 1.0 };
            let c = Vector2::new(next(), next()) * far;
            let p = Parallelogram::new(c, t).unwrap();
            let d = Vector2::new(next(), next());
            let y = d.dot(&c) + next() * scale * 1.5;
            let e = match case % 3 {
                0 => 0.0,
                _ => next().abs() * scale,
            };
            let pending0 = if case % 2 == 0 {
                [0.0, 0.0]
            } else {
                [next().abs() * 1e-12 * scale, next().abs() * 1e-12 * scale]
            };
            let (mut a, mut b) = (p.clone(), p);
            let (mut ea, mut eb) = (pending0, pending0);
            let ra = a.intersect_slab_planar(d.as_slice(), y, e, &mut ea);
            let rb = with_scratch(14, |buf| {
                b.intersect_slab_generic(d.as_slice(), y, e, &mut eb, buf)
            });
            let same =
                |u: &[f64], v: &[f64]| u.iter().zip(v).all(|(p, q)| p.to_bits() == q.to_bits());
            match (&ra, &rb) {
                (Ok(()), Ok(())) => outcomes[0] += 1,
                (Err(crate::Error::Empty { .. }), Err(crate::Error::Empty { .. })) => {
                    outcomes[1] += 1
                }
                (Err(_), Err(_)) => outcomes[2] += 1,
                _ => panic!("case {case}: {ra:?} against {rb:?}"),
            }
            assert!(same(&ea, &eb), "case {case}: bound {ea:?} against {eb:?}");
            assert!(
                same(a.center.as_slice(), b.center.as_slice()),
                "case {case}"
            );
            assert!(
                same(a.generators.as_slice(), b.generators.as_slice()),
                "case {case}"
            );
            match (&a.strips, &b.strips) {
                (Some(p), Some(q)) => assert!(same(p.as_slice(), q.as_slice()), "case {case}"),
                (None, None) => {}
                _ => panic!("case {case}: strip forms differ"),
            }
        }
        // Both outcomes are exercised.
        assert!(outcomes[0] > 1000 && outcomes[1] > 1000, "{outcomes:?}");
    }
}
