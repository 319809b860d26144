//! Safe LP bounds by weak duality (Neumaier & Shcherbina, "Safe bounds in linear and
//! mixed-integer linear programming", Math. Program. 99, 2004).
//!
//! For the LP `minimize q'x` subject to `A x + s = b`, `s` in `{0}^e x R_+^(m-e)` (clarabel's
//! form: `e` equality rows, then rows `a_i x <= b_i`) and any `z` with `z_i >= 0` on the
//! inequality rows (every other `z` is projected there), every feasible `x` satisfies
//! `z'(b - A x) >= 0`, hence
//!
//! `q'x >= -b'z + (q + A'z)'x >= -b'z + sum_j min over x_j in [l_j, u_j] of r_j x_j`,
//!
//! with `r = q + A'z` and `[l, u]` any box known to contain every feasible point (the
//! variables' a-priori bounds). The right-hand side is evaluated with directed rounding (a
//! rounded operation is moved one ulp outward when its exact error term — TwoSum, fused
//! multiply-add — shows it rounded inward, which brackets the exact result under
//! round-to-nearest, so the bound holds for the exact LP), and the right-hand sides may be intervals (data that were
//! rounded when the LP was built). No assumption on the quality of `z`: a poor dual point gives
//! a poor bound, never a wrong one. With `q = 0`, a bound `> 0` proves the LP infeasible (a
//! Farkas certificate).

use clarabel::algebra::CscMatrix;

/// The next float above `x` (`+inf` stays, NaN stays).
#[inline]
pub fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1); // smallest positive subnormal (also for -0.0)
    }
    let bits = x.to_bits();
    if x > 0.0 {
        f64::from_bits(bits + 1)
    } else {
        f64::from_bits(bits - 1)
    }
}

/// The next float below `x`.
#[inline]
pub fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// A lower bound of the exact `a + b` (for floats `a`, `b`): the rounded sum, moved one ulp
/// down only when it rounded up (the sign of the TwoSum error term, exact under
/// round-to-nearest); an overflow to `+inf` gives `f64::MAX`.
#[inline]
fn add_down(a: f64, b: f64) -> f64 {
    let s = a + b;
    if !s.is_finite() {
        return if s == f64::INFINITY && a.is_finite() && b.is_finite() {
            f64::MAX
        } else {
            s
        };
    }
    let bb = s - a;
    let err = (a - (s - bb)) + (b - bb);
    if err < 0.0 {
        next_down(s)
    } else {
        s
    }
}

/// An upper bound of the exact `a + b`.
#[inline]
fn add_up(a: f64, b: f64) -> f64 {
    -add_down(-a, -b)
}

/// A lower bound of the exact `a b`; exact 0 when a factor is 0 (also against infinity). The
/// rounded product, moved one ulp down only when it rounded up (the sign of the fused
/// multiply-add error; near underflow, where that error may not be representable, always).
#[inline]
fn mul_down(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 {
        return 0.0;
    }
    let p = a * b;
    if !p.is_finite() {
        return if p == f64::INFINITY && a.is_finite() && b.is_finite() {
            f64::MAX
        } else {
            p
        };
    }
    if p.abs() < 1e-290 {
        return next_down(p);
    }
    if a.mul_add(b, -p) < 0.0 {
        next_down(p)
    } else {
        p
    }
}

/// An upper bound of the exact `a b`.
#[inline]
fn mul_up(a: f64, b: f64) -> f64 {
    -mul_down(-a, b)
}

/// A lower bound of `min { r x : r in [r_lo, r_hi], x in [l, u] }` (a bilinear function over
/// a rectangle takes its minimum at a corner).
#[inline]
fn min_product(r_lo: f64, r_hi: f64, l: f64, u: f64) -> f64 {
    mul_down(r_lo, l)
        .min(mul_down(r_lo, u))
        .min(mul_down(r_hi, l))
        .min(mul_down(r_hi, u))
}

/// The LP data a certificate is checked against (clarabel's form, see the module doc).
#[derive(Debug, Clone)]
pub struct LpRows<'a> {
    /// The constraint matrix `A` (m x n, CSC).
    pub a: &'a CscMatrix<f64>,
    /// The right-hand side as given to the solver.
    pub b: &'a [f64],
    /// Per row, a bound on `|b_exact - b|` (the rounding of the data; empty = all zero).
    pub b_radius: &'a [f64],
    /// Number of leading equality rows.
    pub equalities: usize,
    /// A-priori bounds `[l_j, u_j]` containing every feasible point (may be infinite).
    pub bounds: &'a [(f64, f64)],
}

/// A rigorous lower bound of `min q'x` over the exact LP `rows`, from the (approximate)
/// dual point `z` (Neumaier–Shcherbina). `-inf` when no finite bound follows (non-finite
/// data, a residual against an unbounded variable, or wrong lengths). Cost O(nnz(A) + m + n).
pub fn safe_lower_bound(rows: &LpRows<'_>, q: &[f64], z: &[f64]) -> f64 {
    let a = rows.a;
    let (m, n) = (a.m, a.n);
    if q.len() != n
        || z.len() != m
        || rows.b.len() != m
        || rows.bounds.len() != n
        || !(rows.b_radius.is_empty() || rows.b_radius.len() == m)
        || rows.equalities > m
    {
        return f64::NEG_INFINITY;
    }
    let dual = |i: usize| -> f64 {
        let zi = z[i];
        if i >= rows.equalities {
            zi.max(0.0)
        } else {
            zi
        }
    };
    if (0..m).any(|i| !dual(i).is_finite()) || q.iter().any(|v| !v.is_finite()) {
        return f64::NEG_INFINITY;
    }
    // -b'z, each term -max over b in [b - rad, b + rad] of b z_i, rounded down.
    let mut total = 0.0f64;
    for i in 0..m {
        let zi = dual(i);
        if zi == 0.0 {
            continue;
        }
        let rad = rows.b_radius.get(i).copied().unwrap_or(0.0);
        let (b_lo, b_hi) = (add_down(rows.b[i], -rad), add_up(rows.b[i], rad));
        let worst = mul_up(b_lo, zi).max(mul_up(b_hi, zi));
        total = add_down(total, -worst);
    }
    // + sum_j min r_j x_j with r = q + A'z enclosed in [r_lo, r_hi].
    for j in 0..n {
        let (mut r_lo, mut r_hi) = (q[j], q[j]);
        for k in a.colptr[j]..a.colptr[j + 1] {
            let zi = dual(a.rowval[k]);
            let v = a.nzval[k];
            r_lo = add_down(r_lo, mul_down(v, zi));
            r_hi = add_up(r_hi, mul_up(v, zi));
        }
        let (l, u) = rows.bounds[j];
        if r_lo == 0.0 && r_hi == 0.0 {
            continue;
        }
        total = add_down(total, min_product(r_lo, r_hi, l, u));
    }
    if total.is_nan() {
        f64::NEG_INFINITY
    } else {
        total
    }
}

/// Whether `z` proves the exact LP `rows` infeasible (Farkas: the safe bound of `min 0'x` is
/// positive).
pub fn proves_infeasible(rows: &LpRows<'_>, z: &[f64]) -> bool {
    let q = vec![0.0; rows.a.n];
    safe_lower_bound(rows, &q, z) > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_up_and_down_bracket() {
        for x in [0.0, -0.0, 1.0, -1.0, 1e-310, -1e-310, f64::MAX, -f64::MAX] {
            assert!(next_up(x) > x);
            assert!(next_down(x) < x);
        }
        assert_eq!(next_up(f64::INFINITY), f64::INFINITY);
        assert_eq!(next_up(-f64::INFINITY), -f64::MAX);
        assert_eq!(next_up(1.0), 1.0 + f64::EPSILON);
    }

    /// min x s.t. x >= 1 (row -x <= -1), x in [-10, 10]: any z >= 0 gives a bound <= 1, and
    /// the exact dual z = 1 gives (a number just below) 1.
    #[test]
    fn bound_is_valid_for_any_dual_point() {
        let a = CscMatrix::new(1, 1, vec![0, 1], vec![0], vec![-1.0]);
        let rows = LpRows {
            a: &a,
            b: &[-1.0],
            b_radius: &[],
            equalities: 0,
            bounds: &[(-10.0, 10.0)],
        };
        let exact = safe_lower_bound(&rows, &[1.0], &[1.0]);
        assert!(exact <= 1.0 && exact > 1.0 - 1e-12);
        for z in [-5.0, 0.0, 0.3, 0.999_999, 1.000_001, 2.0, 1e6] {
            assert!(safe_lower_bound(&rows, &[1.0], &[z]) <= 1.0, "z = {z}");
        }
        // An unbounded variable with a residual: no finite bound.
        let open = LpRows {
            bounds: &[(f64::NEG_INFINITY, 10.0)],
            ..rows.clone()
        };
        assert_eq!(safe_lower_bound(&open, &[1.0], &[0.5]), f64::NEG_INFINITY);
        assert!(safe_lower_bound(&open, &[1.0], &[1.0]) > 1.0 - 1e-12);
    }

    /// x <= -1 and x >= 1 is infeasible; z = (1, 1) proves it, z = (1, 0) does not.
    #[test]
    fn farkas_certificate() {
        let a = CscMatrix::new(2, 1, vec![0, 2], vec![0, 1], vec![1.0, -1.0]);
        let rows = LpRows {
            a: &a,
            b: &[-1.0, -1.0],
            b_radius: &[],
            equalities: 0,
            bounds: &[(-5.0, 5.0)],
        };
        assert!(proves_infeasible(&rows, &[1.0, 1.0]));
        assert!(!proves_infeasible(&rows, &[1.0, 0.0]));
    }

    /// The directed operations bracket the exact result (checked in exact rational terms by
    /// the error-free transformations themselves) and are exact when the operation is.
    #[test]
    fn directed_operations_bracket() {
        let vals = [0.1, -0.3, 1.0 / 3.0, 1e300, -1e300, 7.0, 1e-300, 2.5e-320];
        for &a in &vals {
            for &b in &vals {
                assert!(add_down(a, b) <= a + b && a + b <= add_up(a, b));
                assert!(mul_down(a, b) <= mul_up(a, b));
                // Exact error terms: the true sum is s + err.
                let s = a + b;
                let bb = s - a;
                let err = (a - (s - bb)) + (b - bb);
                if err > 0.0 {
                    assert!(add_up(a, b) > s);
                } else if err < 0.0 {
                    assert!(add_down(a, b) < s);
                } else {
                    assert_eq!(add_down(a, b), s);
                }
            }
        }
        assert_eq!(add_down(1.0, 2.0), 3.0);
        assert_eq!(mul_down(3.0, -2.0), -6.0);
        assert_eq!(mul_up(0.5, 0.5), 0.25);
        assert!(mul_down(0.1, 0.1) <= 0.1 * 0.1 && 0.1 * 0.1 <= mul_up(0.1, 0.1));
        assert!(mul_down(0.1, 0.1) < mul_up(0.1, 0.1));
        assert_eq!(add_down(f64::MAX, f64::MAX), f64::MAX);
        assert_eq!(add_up(f64::MAX, f64::MAX), f64::INFINITY);
        assert_eq!(mul_down(1e200, 1e200), f64::MAX);
    }

    /// A right-hand side known only to lie in an interval: the bound covers every value.
    #[test]
    fn interval_right_hand_side() {
        // min x s.t. x = b, b in [0.9, 1.1], x in [-3, 3]: the true minimum is 0.9.
        let a = CscMatrix::new(1, 1, vec![0, 1], vec![0], vec![1.0]);
        let rows = LpRows {
            a: &a,
            b: &[1.0],
            b_radius: &[0.1],
            equalities: 1,
            bounds: &[(-3.0, 3.0)],
        };
        // Equality dual z = -1 (r = q + z = 0): bound = -b z over the interval = 0.9.
        let lb = safe_lower_bound(&rows, &[1.0], &[-1.0]);
        assert!(lb <= 0.9 && lb > 0.9 - 1e-12, "{lb}");
    }
}
