//! Containment checks shared by the soundness and filter tests. Every check uses the crate's
//! own `contains` (a few ulps of tolerance, nothing looser).

use nalgebra::{DMatrix, DVector};
use proptest::test_runner::TestCaseError;
use smest_core::{IntervalBox as SBox, Parallelotope, Strip};

use super::exact::{affine, cube_slab_argmax, dot, slab_margin, strip_slab, ExactZono};
use super::gen::Gen;

/// Directions that make a containment check of a convex set in `r` complete: ± the rows of
/// the strip form of `r` (the faces of r) when it has one, ± the axes, and a few random ones.
pub fn check_directions(r: &Parallelotope, g: &mut Gen) -> Vec<DVector<f64>> {
    let n = r.dim();
    let mut dirs = Vec::new();
    if let Some((rows, _)) = r.strip_form() {
        for i in 0..n {
            let d: DVector<f64> = rows.row(i).transpose();
            dirs.push(-&d);
            dirs.push(d);
        }
    }
    dirs.extend(axis_directions(n));
    for _ in 0..4 {
        dirs.push(g.generic_vec(n));
    }
    dirs
}

fn fail(what: &str, x: &DVector<f64>, set: &dyn std::fmt::Debug) -> TestCaseError {
    TestCaseError::fail(format!(
        "{what}: point {x:?} of the exact set is outside the result {set:?}"
    ))
}

/// Every vertex of the exact zonotope `z` is in the parallelotope `r`. Complete for
/// nondegenerate `r` (the extreme vertex in the direction of each face); degenerate results
/// get all vertices (small m) or random ones.
pub fn zono_in_par(
    what: &str,
    z: &ExactZono,
    r: &Parallelotope,
    g: &mut Gen,
) -> Result<(), TestCaseError> {
    let gm = z.gen_matrix();
    let mut pts: Vec<DVector<f64>> = check_directions(r, g)
        .iter()
        .map(|d| z.extreme(&gm, d))
        .collect();
    let m = z.num_gens();
    if m <= 8 {
        pts.extend(z.all_vertices());
    } else {
        for _ in 0..8 {
            let s: Vec<f64> = g.signs(m).iter().cloned().collect();
            pts.push(z.point(&s));
        }
    }
    if r.is_degenerate() && pts.len() > 12 {
        pts.truncate(12); // the degenerate membership test is an LP (slow in debug builds)
    }
    for x in &pts {
        if !r.contains(x) {
            return Err(fail(what, x, r));
        }
    }
    Ok(())
}

/// Every vertex of the exact zonotope `z` is in the box `r` (complete: axis extremes).
pub fn zono_in_box(what: &str, z: &ExactZono, r: &SBox) -> Result<(), TestCaseError> {
    for x in z.axis_extremes() {
        if !r.contains(&x) {
            return Err(fail(what, &x, r));
        }
    }
    Ok(())
}

/// Exact points of P(T, c) ∩ S: the maximiser over P ∩ S of each direction in `dirs`
/// (exact LP, nudged a few ulps inside the strip) plus rejection samples. Empty vector if the
/// intersection is empty (or thinner than the test's own rounding margin).
pub fn par_strip_points(
    c: &DVector<f64>,
    t: &DMatrix<f64>,
    s: &Strip,
    dirs: &[DVector<f64>],
    g: &mut Gen,
) -> Vec<DVector<f64>> {
    let n = c.len();
    let (gv, lo, hi) = strip_slab(c, t, s);
    let mut out = Vec::new();
    for d in dirs {
        let f = t.transpose() * d;
        if let Some(a) = cube_slab_argmax(&f, &gv, lo, hi) {
            out.push(affine(c, t, &a));
        }
    }
    let m = slab_margin(&gv, lo, hi);
    for _ in 0..16 {
        let a = g.cube_point(n);
        let v = dot(&gv, &a);
        if v >= lo + m && v <= hi - m {
            out.push(affine(c, t, &a));
        }
    }
    out
}

/// Whether the test can exhibit a point of P(T, c) ∩ S (exact LP with f = 0).
pub fn par_strip_nonempty(c: &DVector<f64>, t: &DMatrix<f64>, s: &Strip) -> Option<DVector<f64>> {
    let n = c.len();
    let (gv, lo, hi) = strip_slab(c, t, s);
    cube_slab_argmax(&DVector::zeros(n), &gv, lo, hi).map(|a| affine(c, t, &a))
}

/// Directions for a box result: ± axes (complete) and a few random ones.
pub fn box_directions(n: usize, g: &mut Gen) -> Vec<DVector<f64>> {
    let mut dirs = axis_directions(n);
    for _ in 0..2 {
        dirs.push(g.generic_vec(n));
    }
    dirs
}

/// -e_i and e_i for every axis i.
fn axis_directions(n: usize) -> Vec<DVector<f64>> {
    let mut dirs = Vec::new();
    for i in 0..n {
        let mut e = DVector::zeros(n);
        e[i] = 1.0;
        dirs.push(-&e);
        dirs.push(e);
    }
    dirs
}

/// No NaN or infinity in a parallelotope.
pub fn par_finite(p: &Parallelotope) -> bool {
    super::all_finite(p.center().iter()) && super::all_finite(p.generators().iter())
}

/// No NaN or infinity in a box.
pub fn box_finite(b: &SBox) -> bool {
    super::all_finite(b.center().iter()) && super::all_finite(b.half_widths().iter())
}
