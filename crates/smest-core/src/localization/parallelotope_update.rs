//! Parallelogram update (Lemma 3.3 / Proposition 3.1 and the reshaping strip of (3.24)).

use nalgebra::{Matrix2, Vector2};

use super::box_update::box_ring_update;
use super::extent::{candidates, candidates_on, level_edge_points, Quad, QuadEdges};
use super::ring::Ring;
use crate::rounding::gamma;
use crate::{Parallelogram, Result, Strip};

/// P{P ∩ C} for a parallelogram P and a ring C (SPEC 3):
/// 1. fixed-shape tightening P_T{P ∩ C} (Lemma 3.3, Proposition 3.1): the exact range of each
///    strip direction of P over P ∩ C, from the candidate points E1-E4 taken in those
///    directions;
/// 2. reshaping (3.24): Fs = the landmarks in P_T and the crossings of the inner arc (the level
///    of larger |angle|) with the boundary of P_T. When Fs has exactly two points q1, q2, the
///    strip parallel to q1 - q2 bounded by the exact support lines of P_T ∩ C in that direction
///    is combined with P_T by Theorem 2.6 (which keeps the smaller of the candidate shapes).
///
/// Contains P ∩ C (rounded outward); never larger than P in P's own strip coordinates.
/// A degenerate P (no strip form) falls back to the box update of its bounding box.
/// [`crate::Error::Empty`] when P ∩ C is empty. Cost O(1), no allocation.
pub fn parallelogram_ring_update(p: &Parallelogram, ring: &Ring) -> Result<Parallelogram> {
    if ring.is_full() {
        return Ok(p.clone());
    }
    let Some((rows, resid, entry)) = p
        .strip_matrix()
        .and_then(|r| certified_rows(r, p.generators()))
    else {
        let b = box_ring_update(&p.bounding_box(), ring)?;
        return Ok(Parallelogram::from_box(&b));
    };
    let quad = Quad {
        c: *p.center(),
        t: *p.generators(),
    };
    let inv = Some(rows);
    let dirs = [
        rows.row(0).transpose().into_owned(),
        rows.row(1).transpose().into_owned(),
    ];
    let cand = candidates(&quad, &inv, ring, &dirs);
    // Ranges in generator coordinates a_i = p_i . (x - c), clipped to [-1, 1].
    let c = quad.c;
    let mut mid = Vector2::zeros();
    let mut w = Vector2::zeros();
    for i in 0..2 {
        let (lo, hi) = cand.range(i)?;
        let s = dirs[i].dot(&c);
        let es = gamma(3) * (dirs[i].x.abs() * c.x.abs() + dirs[i].y.abs() * c.y.abs());
        let lo = (lo - s - es).max(-1.0);
        let hi = (hi - s + es).min(1.0);
        let (lo, hi) = if lo > hi { (hi, hi) } else { (lo, hi) };
        mid[i] = 0.5 * (lo + hi);
        w[i] = 0.5 * (hi - lo);
    }
    let t = quad.t;
    // Outward rounding of c + T mid and T diag(w), mapped to generator coordinates.
    let at = t.abs();
    let err_x = (c.abs() + at * (mid.abs() + w)) * gamma(6);
    // ... plus the strip form's own error: |a - rows (x - c)| <= resid for |a|_inf <= 1.
    let pad = (rows.abs() * err_x + resid) * (1.0 + gamma(3));
    let mut w = w + pad;
    for i in 0..2 {
        if w[i] >= 1.0 {
            // Not tightened along this direction: keep P's own strip (never larger than P).
            w[i] = 1.0;
            mid[i] = 0.0;
        }
    }
    let center = c + t * mid;
    let tt = Matrix2::from_columns(&[t.column(0) * w[0], t.column(1) * w[1]]);
    if !(center.iter().chain(tt.iter()).all(|v| v.is_finite())) {
        return Err(crate::Error::Overflow {
            what: "parallelogram ring update",
        });
    }
    // The strip form of T diag(w) is diag(1/w) T^-1 (as in Proposition 3.1): no inversion.
    let strips = if w[0] > 0.0 && w[1] > 0.0 {
        let mut q = rows;
        q.row_mut(0).scale_mut(1.0 / w[0]);
        q.row_mut(1).scale_mut(1.0 / w[1]);
        Some(q).filter(|q| q.iter().all(|v| v.is_finite()))
    } else {
        None
    };
    let certified = strips.and_then(|q| rescaled_certificate(&entry, &w).map(|_| q));
    let pt = Parallelogram {
        center,
        generators: tt,
        strips,
    };
    reshape(pt, ring, certified)
}

/// The certificate of the rescaled strip form `R' = fl(diag(1/w) R)` of `T' = fl(T diag(w))`
/// from that of `R` (entrywise bound `entry`, see [`certified_rows`]), without a product:
/// exactly, `(R' T')_il = (w_l / w_i) sum_k R_ik T_kl (1 + theta_3)` (two roundings in R', one
/// in T'; the ratio is 1 on the diagonal), so `|R' T' - I|_il <= (w_l / w_i) (|R T - I|_il +
/// gamma_3 (|R| |T|)_il) <= (w_l / w_i) entry_il`. Returns the residual bound per row (rounded
/// up), `None` when it exceeds the 1e-10 of [`certified_rows`] (the caller certifies afresh).
fn rescaled_certificate(entry: &Matrix2<f64>, w: &Vector2<f64>) -> Option<Vector2<f64>> {
    let res = Vector2::new(
        (entry[(0, 0)] + entry[(0, 1)] * (w[1] / w[0])) * (1.0 + gamma(4)),
        (entry[(1, 0)] * (w[0] / w[1]) + entry[(1, 1)]) * (1.0 + gamma(4)),
    );
    (res.iter().all(|v| v.is_finite() && *v <= 1e-10)).then_some(res)
}

/// The reshaping step of (3.24) on the fixed-shape result `pt` (see
/// [`parallelogram_ring_update`]); returns `pt` itself when Fs does not have two points.
/// `certified`: `pt`'s strip form when already certified ([`rescaled_certificate`]).
fn reshape(
    pt: Parallelogram,
    ring: &Ring,
    certified: Option<Matrix2<f64>>,
) -> Result<Parallelogram> {
    let Some(rows) = certified.or_else(|| {
        pt.strip_matrix()
            .and_then(|r| certified_rows(r, pt.generators()))
            .map(|(r, _, _)| r)
    }) else {
        return Ok(pt);
    };
    let quad = Quad {
        c: *pt.center(),
        t: *pt.generators(),
    };
    let inv = Some(rows);
    // The inner arc: the level of larger |angle| (smaller cosine).
    let inner = if ring.nlevels == 2 && ring.levels[1].cos < ring.levels[0].cos {
        1
    } else {
        0
    };
    let mut fs = [Vector2::zeros(); 8];
    let qe = QuadEdges::new(&quad, ring);
    let mut k = level_edge_points(&qe, ring, inner, &mut fs);
    for l in [ring.li, ring.lj] {
        let a = rows * (l - quad.c);
        if a.x.abs() <= 1.0 && a.y.abs() <= 1.0 && k < fs.len() {
            fs[k] = l;
            k += 1;
        }
    }
    if k != 2 {
        return Ok(pt);
    }
    let d = fs[0] - fs[1];
    let n = Vector2::new(-d.y, d.x);
    let scale = n.norm();
    if !(scale > 0.0 && scale.is_finite()) {
        return Ok(pt);
    }
    let n = n / scale;
    let cand = candidates_on(&quad, &qe, &inv, ring, &[n]);
    let Ok((lo, hi)) = cand.range(0) else {
        return Ok(pt); // the reshaping is optional: keep P_T
    };
    let strip = Strip::new(n, 0.5 * (lo + hi), 0.5 * (hi - lo) * (1.0 + gamma(2)))?;
    match pt.intersect_strip(&strip) {
        // Theorem 2.6 keeps the smallest candidate up to its outward rounding: never return a
        // set larger than P_T itself.
        Ok(r) if r.volume() < pt.volume() => Ok(r),
        Ok(_) => Ok(pt),
        // The strip holds P_T ∩ C, which is not empty: only rounding can get here.
        Err(_) => Ok(pt),
    }
}

/// The strip form `rows` of a parallelogram with generators `t`, certified: with
/// `resid_i >= sum_l |(rows t - I)_il|` (rounding of the product included), the exact
/// coordinates `a = t^-1 (x - c)` of a point of the set (|a|_inf <= 1) satisfy
/// `|a_i - rows_i (x - c)| <= resid_i`. A carried form whose residual exceeds 1e-10 (inside the
/// 1e-9 membership tolerance of the candidate method) is replaced by a fresh inverse; `None`
/// when neither qualifies (the caller takes the degenerate path). Also returns the entrywise
/// bound `entry_il >= |R T - I|_il + gamma_3 (|R| |T|)_il` for [`rescaled_certificate`]:
/// `|fl(R T) - I - (R T - I)| <= gamma_3 |R| |T|` (plus u of the entry, below u |R| |T| off the
/// diagonal and below 1e-10 u on it) and `fl(|R| |T|) >= (1 - gamma_2) |R| |T|`, so
/// `|e| + gamma_12 m` covers both with room for its own two roundings.
fn certified_rows(
    rows: Matrix2<f64>,
    t: &Matrix2<f64>,
) -> Option<(Matrix2<f64>, Vector2<f64>, Matrix2<f64>)> {
    let bound = |r: &Matrix2<f64>| {
        let e = r * t - Matrix2::identity();
        let m = r.abs() * t.abs();
        let res = (e.abs() + m * gamma(4)) * Vector2::new(1.0, 1.0) * (1.0 + gamma(3));
        let entry = e.abs() + m * gamma(12);
        (res.iter().all(|v| v.is_finite() && *v <= 1e-10)).then_some((res, entry))
    };
    if let Some((res, entry)) = bound(&rows) {
        return Some((rows, res, entry));
    }
    let fresh = t.try_inverse()?;
    bound(&fresh).map(|(res, entry)| (fresh, res, entry))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `sum_k a_k b_k - delta` nearly exactly (products split by fma, then summed in order of
    /// magnitude in double-double): an oracle for the residual, ~1e-30 relative.
    fn exact_entry(a: [f64; 2], b: [f64; 2], delta: f64) -> f64 {
        let mut terms = vec![-delta];
        for k in 0..2 {
            let p = a[k] * b[k];
            terms.push(p);
            terms.push(a[k].mul_add(b[k], -p));
        }
        terms.sort_by(|x, y| x.abs().total_cmp(&y.abs()));
        let (mut hi, mut lo) = (0.0f64, 0.0f64);
        for t in terms {
            let s = hi + t;
            let bb = s - hi;
            lo += (hi - (s - bb)) + (t - bb);
            hi = s;
        }
        hi + lo
    }

    /// The rescaled certificate bounds the exact residual `|R' T' - I|` row sums of the
    /// rescaled strip form, for stale forms (R = T^-1 perturbed by up to 1e-13 relative) and
    /// axis ratios w_1 / w_0 up to 1e3; without the ratios (or with the plain entrywise
    /// residual) it would not.
    #[test]
    fn rescaled_certificate_bounds_the_exact_residual() {
        let mut state = 0x2545f4914f6cdd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut checked = 0;
        let mut tight = 0;
        for _ in 0..20000 {
            let t = Matrix2::from_fn(|_, _| (next() - 0.5) * 10f64.powf(4.0 * next() - 2.0));
            let Some(inv) = t.try_inverse() else { continue };
            let r = inv.map(|v| v * (1.0 + (next() - 0.5) * 2e-13));
            let Some((r, _, entry)) = certified_rows(r, &t) else {
                continue;
            };
            let w = Vector2::new(10f64.powf(-3.0 * next()), 10f64.powf(-3.0 * next()));
            let Some(res) = rescaled_certificate(&entry, &w) else {
                continue;
            };
            let mut q = r;
            q.row_mut(0).scale_mut(1.0 / w[0]);
            q.row_mut(1).scale_mut(1.0 / w[1]);
            let tt = Matrix2::from_columns(&[t.column(0) * w[0], t.column(1) * w[1]]);
            for i in 0..2 {
                let mut sum = 0.0;
                for l in 0..2 {
                    let a = [q[(i, 0)], q[(i, 1)]];
                    let b = [tt[(0, l)], tt[(1, l)]];
                    sum += exact_entry(a, b, if i == l { 1.0 } else { 0.0 }).abs();
                }
                assert!(
                    sum <= res[i],
                    "row {i}: exact residual {sum:e} above {:e}",
                    res[i]
                );
                if sum > 0.5 * res[i] {
                    tight += 1;
                }
            }
            checked += 1;
        }
        assert!(checked > 5000, "only {checked} cases certified");
        assert!(
            tight > 0,
            "the bound is never within 2x of the residual: the test is vacuous"
        );
    }
}
