//! The fusion LP solved exactly through its dual, an assignment problem (an alternative to
//! clarabel, and an independent check of it).
//!
//! The LP (5.6)-(5.7) on one axis, `min sum_k M_k - sum_j m_j` s.t. `m_j - M_k <= L_jk`
//! (`j != k`), `m_j - M_j <= 0`, `m_anchor = 0`, is exactly the dual of the assignment problem
//! `min sum_j cost[j][sigma(j)]` over permutations `sigma` with `cost[j][k] = L_jk`,
//! `cost[j][j] = 0`: with Kuhn–Munkres potentials `u_j + v_k <= cost[j][k]`,
//! `m_j = u_j` and `M_k = -v_k` is feasible, and `sum (M - m) = -(sum u + sum v)` is the optimal
//! assignment cost with the sign changed, hence optimal (LP duality); the anchor fixes the
//! free translation. So the fused width sum is the maximum over cycle covers of the sum of the
//! pair-interval widths around the cycles. Cost O(N^3), no tolerance.

/// Kuhn–Munkres (Hungarian algorithm with potentials, O(c^3)) on the `c x c` row-major `cost`
/// (finite): returns the potentials `(u, v)`, `u_i + v_j <= cost[i][j]` (up to rounding), whose
/// sum is the minimum assignment cost.
pub(crate) fn assignment_potentials(c: usize, cost: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let inf = f64::INFINITY;
    // 1-based with a dummy column 0 (p[j] = row assigned to column j).
    let mut u = vec![0.0; c + 1];
    let mut v = vec![0.0; c + 1];
    let mut p = vec![0usize; c + 1];
    let mut way = vec![0usize; c + 1];
    let mut minv = vec![inf; c + 1];
    let mut used = vec![false; c + 1];
    for i in 1..=c {
        p[0] = i;
        let mut j0 = 0usize;
        minv.iter_mut().for_each(|x| *x = inf);
        used.iter_mut().for_each(|x| *x = false);
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = inf;
            let mut j1 = 0usize;
            for j in 1..=c {
                if !used[j] {
                    let cur = cost[(i0 - 1) * c + (j - 1)] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=c {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    (u[1..].to_vec(), v[1..].to_vec())
}

/// The LP point `[m, M]` (scaled like `lb`, `lb[j c + k] = L_jk`, diagonal 0) from the
/// assignment potentials, translated so that `m_0 = 0`.
pub(crate) fn solve_by_assignment(c: usize, lb: &[f64]) -> Vec<f64> {
    if c == 1 {
        return vec![0.0, 0.0];
    }
    let (u, v) = assignment_potentials(c, lb);
    let shift = u[0];
    u.iter()
        .map(|x| x - shift)
        .chain(v.iter().map(|x| -x - shift))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force over all permutations.
    fn brute(c: usize, cost: &[f64]) -> f64 {
        fn rec(c: usize, cost: &[f64], row: usize, used: &mut Vec<bool>) -> f64 {
            if row == c {
                return 0.0;
            }
            let mut best = f64::INFINITY;
            for j in 0..c {
                if !used[j] {
                    used[j] = true;
                    best = best.min(cost[row * c + j] + rec(c, cost, row + 1, used));
                    used[j] = false;
                }
            }
            best
        }
        rec(c, cost, 0, &mut vec![false; c])
    }

    #[test]
    fn hungarian_matches_brute_force() {
        let mut s = 12345u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 1000) as f64 / 37.0 - 10.0
        };
        for c in 1..=6 {
            for _ in 0..30 {
                let cost: Vec<f64> = (0..c * c).map(|_| rnd()).collect();
                let (u, v) = assignment_potentials(c, &cost);
                let total: f64 = u.iter().sum::<f64>() + v.iter().sum::<f64>();
                assert!((total - brute(c, &cost)).abs() < 1e-9);
                for i in 0..c {
                    for j in 0..c {
                        assert!(u[i] + v[j] <= cost[i * c + j] + 1e-9);
                    }
                }
            }
        }
    }
}
