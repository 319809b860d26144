//! Theorem 3.1 (SPEC 1.3): the minimum-area parallelogram containing the sum of two
//! parallelograms, on generator matrices (the set-level entry point is
//! [`crate::sum_parallelograms`]).

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OMatrix};

use crate::rounding::gamma;

/// det[a b] with a relative error of at most about 3u: the plain a0 b1 - a1 b0 when its two
/// products do not cancel (|p| + |q| <= 2 |p - q|), else Kahan's algorithm with fused
/// multiply-adds (at most 2u, Jeannerod, Louvet, Muller 2013). The plain form alone cancels
/// for nearly collinear columns, and Theorem 3.1's coefficients alpha / eta then lost all
/// accuracy: results 43% too short along nearly collinear generators (found by review).
fn det2(a: [f64; 2], b: [f64; 2]) -> f64 {
    let (p, q) = (a[0] * b[1], a[1] * b[0]);
    let d = p - q;
    if p.abs() + q.abs() <= 2.0 * d.abs() {
        return d;
    }
    let e = a[1].mul_add(b[0], -q);
    let f = a[0].mul_add(b[1], -q);
    f - e
}

/// Theorem 3.1 on generator matrices (both 2 x 2): the generators of the minimum-area
/// parallelogram containing P(T1, 0) + P(T2, 0), and a bound on the x-space rounding error of
/// the result (to be absorbed by the caller). Uses the normalisation eta_ij = |det[t_i t_j]|,
/// which also covers singular T1; collinear generators give a degenerate (segment) result.
pub(crate) fn sum_generators<D: Dim>(
    t1: &OMatrix<f64, D, D>,
    t2: &OMatrix<f64, D, D>,
) -> (OMatrix<f64, D, D>, [f64; 2])
where
    DefaultAllocator: Allocator<D, D>,
{
    // Work on generators scaled by a power of two near their largest entry (exact): the
    // determinants below would under- or overflow for sets of extreme size.
    let amax = t1
        .iter()
        .chain(t2.iter())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let scale = if amax > 0.0 {
        2f64.powi((amax.log2().round() as i32).clamp(-1000, 1000))
    } else {
        1.0
    };
    let inv = 1.0 / scale;
    let t = [
        [t1[(0, 0)] * inv, t1[(1, 0)] * inv],
        [t1[(0, 1)] * inv, t1[(1, 1)] * inv],
        [t2[(0, 0)] * inv, t2[(1, 0)] * inv],
        [t2[(0, 1)] * inv, t2[(1, 1)] * inv],
    ];
    let mut eta = [[0.0f64; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            eta[i][j] = det2(t[i], t[j]).abs();
        }
    }
    let alpha: [f64; 4] =
        std::array::from_fn(|i| (0..4).filter(|&k| k != i).map(|k| eta[i][k]).sum());
    let mut best: Option<(usize, usize, f64)> = None;
    for i in 0..4 {
        for j in i + 1..4 {
            if eta[i][j] > 0.0 {
                let nu = alpha[i] * alpha[j] / eta[i][j];
                if best.is_none_or(|b| nu < b.2) {
                    best = Some((i, j, nu));
                }
            }
        }
    }
    let mut out = t1.clone_owned();
    match best {
        Some((i, j, _)) => {
            let e = eta[i][j];
            for r in 0..2 {
                out[(r, 0)] = alpha[j] * t[i][r] / e;
                out[(r, 1)] = alpha[i] * t[j][r] / e;
            }
        }
        None => {
            // All generators collinear (or zero): the sum is a segment along the longest one.
            let (k, len) = (0..4)
                .map(|k| (k, t[k][0].hypot(t[k][1])))
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            let total: f64 = if len > 0.0 {
                (0..4)
                    .map(|m| (t[m][0] * t[k][0] + t[m][1] * t[k][1]).abs() / len)
                    .sum()
            } else {
                0.0
            };
            for r in 0..2 {
                out[(r, 0)] = if len > 0.0 {
                    t[k][r] / len * total
                } else {
                    0.0
                };
                out[(r, 1)] = 0.0;
            }
        }
    }
    out *= scale;
    let mut err = [0.0; 2];
    for (r, e) in err.iter_mut().enumerate() {
        *e = gamma(24) * (out[(r, 0)].abs() + out[(r, 1)].abs());
    }
    (out, err)
}
