//! Brute-force references: vertex bounding boxes, the candidate volumes of Theorems 2.5 and
//! 2.6, minimum-area parallelograms over generator-direction pairs (Theorem 3.1), LPs.

use nalgebra::{DMatrix, DVector};
use smest_core::lp::DenseLp;
use smest_core::{IntervalBox as SBox, Parallelotope, Strip};

use super::exact::{cube_slab_argmax, slab_range, strip_slab, ExactZono};

/// |det M| (LU).
pub fn abs_det(m: &DMatrix<f64>) -> f64 {
    m.clone().lu().determinant().abs()
}

/// Componentwise (min, max) of a point set.
pub fn bbox(points: &[DVector<f64>]) -> (DVector<f64>, DVector<f64>) {
    let n = points[0].len();
    let mut lo = DVector::from_element(n, f64::INFINITY);
    let mut hi = DVector::from_element(n, f64::NEG_INFINITY);
    for p in points {
        for i in 0..n {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    (lo, hi)
}

/// |a - b| <= tol * scale, componentwise.
pub fn close_vec(a: &DVector<f64>, b: &DVector<f64>, tol: f64, scale: f64) -> bool {
    a.iter()
        .zip(b.iter())
        .all(|(x, y)| (x - y).abs() <= tol * scale)
}

/// Relative closeness of two non-negative quantities (volumes).
pub fn close_rel(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs())
}

/// Volume of the smallest parallelotope with generator directions `dirs` (columns) that
/// contains `points`: 2^n |det D| prod_j (max - min)_j / 2 of the coordinates D^-1 x.
/// Infinite when D is singular.
pub fn tight_volume(dirs: &DMatrix<f64>, points: &[DVector<f64>]) -> f64 {
    let n = dirs.nrows();
    let Some(inv) = dirs.clone().try_inverse() else {
        return f64::INFINITY;
    };
    let det = abs_det(dirs);
    if det == 0.0 || !inv.iter().all(|x| x.is_finite()) {
        return f64::INFINITY;
    }
    let coords: Vec<DVector<f64>> = points.iter().map(|p| &inv * p).collect();
    let (lo, hi) = bbox(&coords);
    let mut vol = 2f64.powi(n as i32) * det;
    for j in 0..n {
        vol *= 0.5 * (hi[j] - lo[j]);
    }
    vol
}

/// The exact set P(T, c) + seg(t) as an [`ExactZono`].
pub fn par_plus_segment(p: &Parallelotope, t: &DVector<f64>) -> ExactZono {
    let n = p.dim();
    ExactZono::new(n)
        .with_fixed(None, p.center())
        .with_block(None, p.generators())
        .with_block(None, &DMatrix::from_column_slice(n, 1, t.as_slice()))
}

/// Theorem 2.5 by brute force: the minimum over the n+1 choices of n directions among
/// {t_1..t_n, t} of the tight parallelotope volume (vertex enumeration of P + seg(t)).
pub fn thm25_min_volume(p: &Parallelotope, t: &DVector<f64>) -> f64 {
    let n = p.dim();
    let verts = par_plus_segment(p, t).all_vertices();
    let mut all = p.generators().clone().insert_column(n, 0.0);
    all.set_column(n, t);
    (0..=n)
        .map(|drop| tight_volume(&all.clone().remove_column(drop), &verts))
        .fold(f64::INFINITY, f64::min)
}

/// Theorem 3.1 by brute force: the minimum area, over the pairs of directions among the four
/// generators, of the tight parallelogram containing the sum (its 16 vertices).
pub fn thm31_min_area(p1: &Parallelotope, p2: &Parallelotope) -> f64 {
    let z = ExactZono::new(2)
        .with_fixed(None, p1.center())
        .with_fixed(None, p2.center())
        .with_block(None, p1.generators())
        .with_block(None, p2.generators());
    let verts = z.all_vertices();
    let g = z.gen_matrix();
    let mut best = f64::INFINITY;
    for i in 0..4 {
        for j in i + 1..4 {
            let d = DMatrix::from_columns(&[g.column(i), g.column(j)]);
            best = best.min(tight_volume(&d, &verts));
        }
    }
    best
}

/// The n+1 tightened strips of Theorem 2.6 in generator coordinates, by exact LP over
/// cube ∩ slab: half-widths w_i of each coordinate and w_g of g.a. None if empty.
pub fn thm26_widths(p: &Parallelotope, s: &Strip) -> Option<(DVector<f64>, f64, DVector<f64>)> {
    let n = p.dim();
    let (g, lo, hi) = strip_slab(p.center(), p.generators(), s);
    let (gl, gh) = slab_range(&g, lo, hi)?;
    let mut w = DVector::zeros(n);
    for i in 0..n {
        let mut e = DVector::zeros(n);
        e[i] = 1.0;
        let up = cube_slab_argmax(&e, &g, lo, hi)?[i];
        let dn = cube_slab_argmax(&(-e), &g, lo, hi)?[i];
        w[i] = 0.5 * (up - dn);
    }
    Some((w, 0.5 * (gh - gl), g))
}

/// Theorem 2.6 by brute force: the minimum over the n+1 candidates (drop one of the n+1
/// tightened strips) of the parallelotope volume, computed from the determinant of the
/// remaining strip rows.
pub fn thm26_min_volume(p: &Parallelotope, s: &Strip) -> Option<f64> {
    let n = p.dim();
    let (w, wg, g) = thm26_widths(p, s)?;
    let mut rows = DMatrix::zeros(n + 1, n);
    for i in 0..n {
        rows[(i, i)] = 1.0 / w[i];
    }
    for j in 0..n {
        rows[(n, j)] = g[j] / wg;
    }
    let det_t = abs_det(p.generators());
    let best = (0..=n)
        .map(|k| {
            let r = rows.clone().remove_row(k);
            let d = abs_det(&r);
            if d > 0.0 {
                det_t * 2f64.powi(n as i32) / d
            } else {
                f64::INFINITY
            }
        })
        .fold(f64::INFINITY, f64::min);
    Some(best)
}

/// min / max of x_i over B ∩ S by clarabel (DenseLp), for every i. The LP is posed in the
/// box coordinates a (x = c + diag(b) a, |a| <= 1, the strip row normalised), so that the
/// solver's absolute tolerances are relative to the box whatever its scale and position.
pub fn lp_box_strip_bounds(b: &SBox, s: &Strip) -> Option<(DVector<f64>, DVector<f64>)> {
    let n = b.dim();
    let (c, h) = (b.center(), b.half_widths());
    let mut lp = DenseLp::new(n);
    for i in 0..n {
        push_bound(&mut lp, i, -1.0, 1.0);
    }
    // |g . a + delta| <= e with g = d o b, delta = d . c - v; divided by |g|_1.
    let g: Vec<f64> = (0..n).map(|i| s.normal()[i] * h[i]).collect();
    let norm: f64 = g
        .iter()
        .map(|x| x.abs())
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    let delta = s.normal().dot(c) - s.value();
    let gn: Vec<f64> = g.iter().map(|x| x / norm).collect();
    push_interval(
        &mut lp,
        gn,
        -((s.half_width() + delta) / norm),
        (s.half_width() - delta) / norm,
    );
    let mut out_lo = DVector::zeros(n);
    let mut out_hi = DVector::zeros(n);
    for i in 0..n {
        for sign in [1.0, -1.0] {
            let mut q = lp.clone();
            q.objective = vec![0.0; n];
            q.objective[i] = sign;
            let sol = q.solve().ok()?;
            let x = c[i] + h[i] * sol.x[i];
            if sign > 0.0 {
                out_lo[i] = x;
            } else {
                out_hi[i] = x;
            }
        }
    }
    Some((out_lo, out_hi))
}

/// argmax f . x over P ∩ Q by clarabel, in the generator coordinates a of P (|a| <= 1,
/// Q given by its strip form). Returns the coordinates a (approximate, LP accuracy).
pub fn lp_argmax_par_par(
    p: &Parallelotope,
    q_rows: &DMatrix<f64>,
    q_s: &DVector<f64>,
    f: &DVector<f64>,
) -> Option<DVector<f64>> {
    let n = p.dim();
    let t = p.generators();
    let m = q_rows * t; // rows of the Q constraints in a
    let off = q_rows * p.center() - q_s;
    let mut lp = DenseLp::new(n);
    for i in 0..n {
        push_bound(&mut lp, i, -1.0, 1.0);
        let row: Vec<f64> = (0..n).map(|j| m[(i, j)]).collect();
        push_interval(&mut lp, row, -(1.0 + off[i]), 1.0 - off[i]);
    }
    let ft = t.transpose() * f;
    lp.objective = ft.iter().map(|x| -x).collect();
    lp.solve().ok().map(|s| DVector::from_vec(s.x))
}

/// Add `lo <= row . z <= hi` to `lp`: the rows `row . z <= hi` and `-row . z <= -lo`.
pub fn push_interval(lp: &mut DenseLp, row: Vec<f64>, lo: f64, hi: f64) {
    let neg = row.iter().map(|v| -v).collect();
    lp.inequalities.push((row, hi));
    lp.inequalities.push((neg, -lo));
}

/// Add `lo <= z_j <= hi` to `lp` (by [`push_interval`]).
pub fn push_bound(lp: &mut DenseLp, j: usize, lo: f64, hi: f64) {
    let mut row = vec![0.0; lp.objective.len()];
    row[j] = 1.0;
    push_interval(lp, row, lo, hi);
}

/// Calls `visit(M, r)` for every choice of `d` of the rows `g . z <= r` (in lexicographic
/// order of the row indices): M z = r are those rows made active, whose solutions are the
/// candidate vertices of the polytope.
pub fn for_each_active_set(
    rows: &[(DVector<f64>, f64)],
    d: usize,
    mut visit: impl FnMut(DMatrix<f64>, DVector<f64>),
) {
    let mut idx: Vec<usize> = (0..d).collect();
    loop {
        visit(
            DMatrix::from_fn(d, d, |i, j| rows[idx[i]].0[j]),
            DVector::from_fn(d, |i, _| rows[idx[i]].1),
        );
        if !next_combination(&mut idx, rows.len()) {
            return;
        }
    }
}

/// Step `idx` (strictly increasing indices below `total`) to the next combination in
/// lexicographic order; false after the last one (then `idx` is unspecified).
fn next_combination(idx: &mut [usize], total: usize) -> bool {
    let d = idx.len();
    let mut i = d;
    loop {
        if i == 0 {
            return false;
        }
        i -= 1;
        if idx[i] < total - d + i {
            break;
        }
    }
    idx[i] += 1;
    for j in i + 1..d {
        idx[j] = idx[j - 1] + 1;
    }
    true
}
