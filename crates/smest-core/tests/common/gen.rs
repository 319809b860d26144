//! Seeded random data. Entries mix uniform reals with special values (0, ±1, short dyadics)
//! and random binary scales, so that degenerate and badly scaled cases appear regularly.

use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::{IntervalBox as SBox, Parallelotope, Strip};

use super::exact::{slab, Acc};

/// A seeded generator of test data.
pub struct Gen {
    pub rng: StdRng,
}

impl Gen {
    pub fn new(seed: u64) -> Self {
        Gen {
            rng: StdRng::seed_from_u64(seed),
        }
    }

    /// Uniform in [-1, 1].
    pub fn unit(&mut self) -> f64 {
        self.rng.random_range(-1.0..=1.0)
    }

    /// Uniform in [lo, hi].
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.rng.random_range(lo..=hi)
    }

    pub fn bool(&mut self, p: f64) -> bool {
        self.rng.random_bool(p)
    }

    pub fn index(&mut self, n: usize) -> usize {
        self.rng.random_range(0..n)
    }

    /// A "flavoured" real in [-1, 1]: mostly uniform, sometimes 0, ±1 or k/32.
    pub fn real(&mut self) -> f64 {
        match self.rng.random_range(0..20) {
            0 => 0.0,
            1 => {
                if self.bool(0.5) {
                    1.0
                } else {
                    -1.0
                }
            }
            2 | 3 => self.rng.random_range(-32i32..=32) as f64 / 32.0,
            _ => self.unit(),
        }
    }

    /// A real without the special values (for tightness tests that need general position).
    pub fn generic(&mut self) -> f64 {
        self.unit()
    }

    /// A random binary scale: 1 most of the time, else 2^k, |k| <= 12.
    pub fn scale(&mut self) -> f64 {
        if self.bool(0.7) {
            1.0
        } else {
            2f64.powi(self.rng.random_range(-12..=12))
        }
    }

    /// A vector of `n` entries, each 0 with probability `p_zero`, else uniform in [lo, hi].
    pub fn bounds_or_zero(&mut self, n: usize, p_zero: f64, lo: f64, hi: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| {
            if self.bool(p_zero) {
                0.0
            } else {
                self.range(lo, hi)
            }
        })
    }

    pub fn vec(&mut self, n: usize) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.real())
    }

    pub fn generic_vec(&mut self, n: usize) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.generic())
    }

    /// Non-negative entries (some zero).
    pub fn nonneg(&mut self, n: usize) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.real().abs())
    }

    pub fn mat(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.real())
    }

    pub fn generic_mat(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.generic())
    }

    /// A square matrix with condition number at most `max_cond` (general-position entries).
    pub fn conditioned(&mut self, n: usize, max_cond: f64) -> DMatrix<f64> {
        loop {
            let m = self.generic_mat(n, n);
            if cond(&m) <= max_cond {
                return m;
            }
        }
    }

    /// Generator matrix for soundness tests: usually nonsingular (cond <= 1e6) with flavoured
    /// entries, sometimes degenerate (a zero column, a dependent column, all zero).
    pub fn generators(&mut self, n: usize) -> DMatrix<f64> {
        let s = self.scale();
        let mut t = match self.rng.random_range(0..20) {
            0 => DMatrix::zeros(n, n),
            1 | 2 => {
                let mut t = self.mat(n, n);
                let k = self.index(n);
                t.column_mut(k).fill(0.0);
                t
            }
            3 | 4 if n >= 2 => {
                let mut t = self.mat(n, n);
                let (k, l) = (self.index(n), self.index(n));
                if k != l {
                    let f = self.real();
                    let col = t.column(l) * f;
                    t.set_column(k, &col);
                }
                t
            }
            _ => loop {
                let t = self.mat(n, n);
                if cond(&t) <= 1e6 {
                    break t;
                }
            },
        };
        t *= s;
        t
    }

    /// A parallelotope for soundness tests (may be degenerate).
    pub fn parallelotope(&mut self, n: usize) -> Parallelotope {
        let c = self.vec(n) * (4.0 * self.scale());
        Parallelotope::new(c, self.generators(n)).unwrap()
    }

    /// A nonsingular, well-conditioned parallelotope (cond(T) <= 1e2) in general position.
    /// Center and generators share one random scale, so the outward rounding (a few ulps of
    /// |c| and |T|) stays far below the 1e-9 of the tightness comparisons.
    pub fn good_parallelotope(&mut self, n: usize) -> Parallelotope {
        let s = self.range(0.5, 2.0) * self.scale();
        let c = self.generic_vec(n) * (3.0 * s);
        let t = self.conditioned(n, 1e2);
        let t = &t * (s / t.amax());
        Parallelotope::new(c, t).unwrap()
    }

    /// A box for soundness tests (some zero half-widths).
    pub fn boxset(&mut self, n: usize) -> SBox {
        let c = self.vec(n) * (4.0 * self.scale());
        let b = self.nonneg(n) * self.scale();
        SBox::from_center(c, b).unwrap()
    }

    /// A box in general position (all half-widths positive; center on the same scale).
    pub fn good_box(&mut self, n: usize) -> SBox {
        let s = self.scale();
        let c = self.generic_vec(n) * (3.0 * s);
        let b = DVector::from_fn(n, |_, _| self.range(0.05, 1.0)) * s;
        SBox::from_center(c, b).unwrap()
    }

    /// A strip that usually meets P(T, c): its center line passes through a random point of P
    /// shifted by up to `shift` half-widths. Sometimes the half-width is zero (a hyperplane).
    pub fn strip_near(&mut self, c: &DVector<f64>, t: &DMatrix<f64>, shift: f64) -> Strip {
        let n = c.len();
        let d = self.vec(n) * self.scale();
        let (g, _, _) = slab(c, t, &d, 0.0, 0.0);
        let sg: f64 = g.iter().map(|x| x.abs()).sum();
        let e = if self.bool(0.1) {
            0.0
        } else {
            self.range(0.0, 1.0) * sg.max(1e-3 * d.amax())
        };
        let a = DVector::from_fn(n, |_, _| self.unit());
        let mut acc = Acc::default();
        for k in 0..n {
            acc.add_prod(d[k], c[k]);
            for j in 0..n {
                acc.add_prod(d[k], t[(k, j)] * a[j]);
            }
        }
        let v = acc.value() + shift * self.unit() * e;
        Strip::new(d, v, e).unwrap()
    }

    /// A random sign vector.
    pub fn signs(&mut self, n: usize) -> DVector<f64> {
        DVector::from_fn(n, |_, _| if self.bool(0.5) { 1.0 } else { -1.0 })
    }

    /// A random point of the cube [-1, 1]^n, often on its boundary.
    pub fn cube_point(&mut self, n: usize) -> DVector<f64> {
        DVector::from_fn(n, |_, _| match self.rng.random_range(0..4) {
            0 => 1.0,
            1 => -1.0,
            _ => self.unit(),
        })
    }
}

/// 2-norm condition number (infinite for singular matrices).
pub fn cond(m: &DMatrix<f64>) -> f64 {
    let s = m.clone().singular_values();
    let (mx, mn) = (s.max(), s.min());
    if mn > 0.0 {
        mx / mn
    } else {
        f64::INFINITY
    }
}
