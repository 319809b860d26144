//! Accurate arithmetic for the oracles.
//!
//! [`Acc`] is the compensated dot product Dot2 (Ogita, Rump, Oishi 2005): the result is as
//! accurate as if computed in twice the working precision and rounded once, so a point
//! built with it is the exact point rounded to the nearest double (up to u^2 terms).
//! [`ExactZono`] describes the exact sets of the kernels (e.g. A P + B u + W B_inf) as
//! sums of products of the input doubles, and returns their vertices rounded once.
//! [`cube_slab_argmax`] solves max f.a over { |a|_inf <= 1, lo <= g.a <= hi } exactly
//! (a fractional knapsack), giving the exact extreme points of P ∩ S.

use nalgebra::{DMatrix, DVector};
use smest_core::Strip;

const U: f64 = f64::EPSILON / 2.0;

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// Compensated accumulator (Dot2).
#[derive(Debug, Clone, Copy, Default)]
pub struct Acc {
    s: f64,
    c: f64,
}

impl Acc {
    pub fn add(&mut self, x: f64) {
        let (s, e) = two_sum(self.s, x);
        self.s = s;
        self.c += e;
    }

    pub fn add_prod(&mut self, a: f64, b: f64) {
        let p = a * b;
        let e = a.mul_add(b, -p);
        self.add(p);
        self.c += e;
    }

    pub fn value(&self) -> f64 {
        self.s + self.c
    }
}

/// Accurate c + T a.
pub fn affine(c: &DVector<f64>, t: &DMatrix<f64>, a: &DVector<f64>) -> DVector<f64> {
    DVector::from_fn(c.len(), |i, _| {
        let mut acc = Acc::default();
        acc.add(c[i]);
        for j in 0..a.len() {
            acc.add_prod(t[(i, j)], a[j]);
        }
        acc.value()
    })
}

/// Accurate dot product.
pub fn dot(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    let mut acc = Acc::default();
    for (x, y) in a.iter().zip(b.iter()) {
        acc.add_prod(*x, *y);
    }
    acc.value()
}

/// The strip `|d.x - v| <= e` in the generator coordinates of P(T, c):
/// `lo <= g.a <= hi` with `g = T' d`, `lo = -e - (d.c - v)`, `hi = e - (d.c - v)` (accurate).
pub fn slab(
    c: &DVector<f64>,
    t: &DMatrix<f64>,
    d: &DVector<f64>,
    v: f64,
    e: f64,
) -> (DVector<f64>, f64, f64) {
    let n = c.len();
    let g = DVector::from_fn(n, |j, _| {
        let mut acc = Acc::default();
        for k in 0..n {
            acc.add_prod(d[k], t[(k, j)]);
        }
        acc.value()
    });
    let mut acc = Acc::default();
    for k in 0..n {
        acc.add_prod(d[k], c[k]);
    }
    acc.add(-v);
    let delta = acc.value();
    (g, -e - delta, e - delta)
}

/// [`slab`] for a crate strip.
pub fn strip_slab(c: &DVector<f64>, t: &DMatrix<f64>, s: &Strip) -> (DVector<f64>, f64, f64) {
    slab(c, t, s.normal(), s.value(), s.half_width())
}

/// The range of g.a over the cube intersected with [lo, hi], or None if empty.
/// `margin` is the safety margin used by [`cube_slab_argmax`].
pub fn slab_range(g: &DVector<f64>, lo: f64, hi: f64) -> Option<(f64, f64)> {
    let sg: f64 = g.iter().map(|x| x.abs()).sum();
    let (l, h) = (lo.max(-sg), hi.min(sg));
    (l <= h).then_some((l, h))
}

/// Safety margin (in units of g.a) for the test's own rounding of g, lo and hi.
pub fn slab_margin(g: &DVector<f64>, lo: f64, hi: f64) -> f64 {
    let sg: f64 = g.iter().map(|x| x.abs()).sum();
    16.0 * U * (sg + lo.abs() + hi.abs())
}

/// argmax f.a over { |a|_inf <= 1, lo <= g.a <= hi }, exactly, then pulled inside the slab by
/// [`slab_margin`] so that the point is certainly in the exact set. `None` when the
/// intersection is empty or thinner than the margin.
pub fn cube_slab_argmax(
    f: &DVector<f64>,
    g: &DVector<f64>,
    lo: f64,
    hi: f64,
) -> Option<DVector<f64>> {
    let n = g.len();
    let m = slab_margin(g, lo, hi);
    let (lo, hi) = (lo + m, hi - m); // aim inside the slab by m
    if lo > hi {
        return None;
    }
    // Unconstrained maximiser; free coordinates (f_j = 0) start at 0.
    let mut a = DVector::from_fn(n, |j, _| {
        if f[j] > 0.0 {
            1.0
        } else if f[j] < 0.0 {
            -1.0
        } else {
            0.0
        }
    });
    let s = dot(g, &a);
    let (excess, dir) = if s > hi {
        (s - hi, -1.0) // decrease g.a
    } else if s < lo {
        (lo - s, 1.0) // increase g.a
    } else {
        return Some(a);
    };
    // Coordinate j moves towards dir * sign(g_j); capacity = change of g.a available,
    // cost = loss of f.a per unit change of g.a.
    let mut moves: Vec<(f64, f64, usize)> = (0..n)
        .filter(|&j| g[j] != 0.0)
        .filter_map(|j| {
            let target = dir * g[j].signum();
            let cap = (target - a[j]).abs() * g[j].abs();
            (cap > 0.0).then(|| (f[j].abs() / g[j].abs(), cap, j))
        })
        .collect();
    moves.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut left = excess;
    for (_, cap, j) in moves {
        let target = dir * g[j].signum();
        if cap <= left {
            a[j] = target;
            left -= cap;
        } else {
            a[j] += (target - a[j]).signum() * (left / g[j].abs());
            a[j] = a[j].clamp(-1.0, 1.0);
            left = 0.0;
            break;
        }
    }
    if left > 0.0 {
        return None;
    }
    // The partial step is rounded; the margin absorbs that (verified accurately).
    let s = dot(g, &a);
    (s >= lo - 0.5 * m && s <= hi + 0.5 * m).then_some(a)
}

/// One block of generators of an [`ExactZono`]: the columns of `outer * gens`
/// (`outer = None` means the identity).
#[derive(Debug, Clone)]
pub struct Block {
    pub outer: Option<DMatrix<f64>>,
    pub gens: DMatrix<f64>,
}

/// The zonotope `sum_r M_r v_r + sum_b O_b G_b s_b` (|s_b|_inf <= 1), evaluated exactly at
/// sign vectors (each term is a product of two input doubles).
#[derive(Debug, Clone)]
pub struct ExactZono {
    pub n: usize,
    /// Fixed part: `M v` (`M = None` is the identity).
    pub fixed: Vec<(Option<DMatrix<f64>>, DVector<f64>)>,
    pub blocks: Vec<Block>,
}

impl ExactZono {
    pub fn new(n: usize) -> Self {
        ExactZono {
            n,
            fixed: Vec::new(),
            blocks: Vec::new(),
        }
    }

    pub fn with_fixed(mut self, m: Option<&DMatrix<f64>>, v: &DVector<f64>) -> Self {
        self.fixed.push((m.cloned(), v.clone()));
        self
    }

    pub fn with_block(mut self, outer: Option<&DMatrix<f64>>, gens: &DMatrix<f64>) -> Self {
        self.blocks.push(Block {
            outer: outer.cloned(),
            gens: gens.clone(),
        });
        self
    }

    /// Total number of generators.
    pub fn num_gens(&self) -> usize {
        self.blocks.iter().map(|b| b.gens.ncols()).sum()
    }

    /// The point for the coefficient vector `s` (one entry per generator, blocks in order).
    /// Blocks with an outer matrix need s in {-1, 0, 1} for exactness.
    pub fn point(&self, s: &[f64]) -> DVector<f64> {
        let n = self.n;
        let mut accs = vec![Acc::default(); n];
        for (m, v) in &self.fixed {
            for (i, acc) in accs.iter_mut().enumerate() {
                match m {
                    Some(m) => (0..v.len()).for_each(|j| acc.add_prod(m[(i, j)], v[j])),
                    None => acc.add(v[i]),
                }
            }
        }
        let mut off = 0;
        for b in &self.blocks {
            let m = b.gens.ncols();
            let sb = &s[off..off + m];
            for (i, acc) in accs.iter_mut().enumerate() {
                match &b.outer {
                    Some(o) => {
                        for j in 0..o.ncols() {
                            for (k, sk) in sb.iter().enumerate() {
                                if *sk != 0.0 {
                                    acc.add_prod(o[(i, j)], b.gens[(j, k)] * sk);
                                }
                            }
                        }
                    }
                    None => sb
                        .iter()
                        .enumerate()
                        .for_each(|(k, sk)| acc.add_prod(b.gens[(i, k)], *sk)),
                }
            }
            off += m;
        }
        DVector::from_iterator(n, accs.iter().map(|a| a.value()))
    }

    /// The center (all coefficients 0).
    pub fn center(&self) -> DVector<f64> {
        self.point(&vec![0.0; self.num_gens()])
    }

    /// All generators as columns (rounded; used only to choose signs).
    pub fn gen_matrix(&self) -> DMatrix<f64> {
        let cols: Vec<DMatrix<f64>> = self
            .blocks
            .iter()
            .map(|b| match &b.outer {
                Some(o) => o * &b.gens,
                None => b.gens.clone(),
            })
            .collect();
        let m = self.num_gens();
        let mut g = DMatrix::zeros(self.n, m);
        let mut off = 0;
        for c in cols {
            g.columns_mut(off, c.ncols()).copy_from(&c);
            off += c.ncols();
        }
        g
    }

    /// The vertex maximising `dir . x` (exact vertex, rounded once).
    pub fn extreme(&self, g: &DMatrix<f64>, dir: &DVector<f64>) -> DVector<f64> {
        let s: Vec<f64> = (0..g.ncols())
            .map(|k| {
                if dir.dot(&g.column(k)) >= 0.0 {
                    1.0
                } else {
                    -1.0
                }
            })
            .collect();
        self.point(&s)
    }

    /// Every sign combination (2^m points; only for small m).
    pub fn all_vertices(&self) -> Vec<DVector<f64>> {
        let m = self.num_gens();
        assert!(m <= 20);
        (0..1usize << m)
            .map(|mask| {
                let s: Vec<f64> = (0..m)
                    .map(|k| if mask >> k & 1 == 1 { 1.0 } else { -1.0 })
                    .collect();
                self.point(&s)
            })
            .collect()
    }

    /// The extreme points in the directions ±e_i (their coordinates are the exact bounding box).
    pub fn axis_extremes(&self) -> Vec<DVector<f64>> {
        let g = self.gen_matrix();
        let mut out = Vec::new();
        for i in 0..self.n {
            let mut e = DVector::zeros(self.n);
            e[i] = 1.0;
            out.push(self.extreme(&g, &e));
            out.push(self.extreme(&g, &(-e)));
        }
        out
    }
}

/// Row `i` of `sum m v` if every product and every partial sum is exact in f64, else None.
pub fn exact_row(parts: &[(&DMatrix<f64>, &DVector<f64>)], i: usize) -> Option<f64> {
    let mut s = 0.0f64;
    for (m, v) in parts {
        for j in 0..v.len() {
            let p = m[(i, j)] * v[j];
            let t = s + p;
            let bb = t - s;
            if m[(i, j)].mul_add(v[j], -p) != 0.0 || (s - (t - bb)) + (p - bb) != 0.0 {
                return None;
            }
            s = t;
        }
    }
    Some(s)
}

pub fn exact_sum(n: usize, parts: &[(&DMatrix<f64>, &DVector<f64>)]) -> Option<DVector<f64>> {
    (0..n)
        .map(|i| exact_row(parts, i))
        .collect::<Option<Vec<_>>>()
        .map(DVector::from_vec)
}
