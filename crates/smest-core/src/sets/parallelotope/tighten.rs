//! Proposition 3.1 (SPEC 1.5): fixed-shape tightening P_T{X} (3.22) of a parallelotope to a
//! finite point set.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector};

use crate::check::{finite_vector, length};
use crate::rounding::{gamma, UNIT_ROUNDOFF};
use crate::{Error, Result};

use super::Parallelotope;

impl<D: Dim> Parallelotope<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    /// Proposition 3.1 (fixed-shape tightening P_T{X}, (3.22)): keep the strip directions of P
    /// and shrink each strip to the range of the points X. Contains X; the minimum among
    /// parallelotopes with P's directions. Errors: no points (empty), degenerate P (its
    /// directions are undefined: [`Error::Singular`]). Cost O(k n^2).
    pub fn tighten(&self, points: &[OVector<f64, D>]) -> Result<Self> {
        let n = self.dim();
        if points.is_empty() {
            return Err(Error::empty());
        }
        let p = self.strip_matrix().ok_or(Error::Singular {
            what: "parallelotope shape (generators)",
        })?;
        let mut lo = self.center.map(|_| f64::INFINITY);
        let mut hi = self.center.map(|_| f64::NEG_INFINITY);
        let mut err = self.center.map(|_| 0.0f64);
        for q in points {
            length(q.len(), n, "point")?;
            finite_vector(q, "points")?;
            let dq = q - &self.center;
            let mut a = &p * &dq;
            a += &p * (&dq - &self.generators * &a); // one step of iterative refinement
            let r = &dq - &self.generators * &a;
            for i in 0..n {
                lo[i] = lo[i].min(a[i]);
                hi[i] = hi[i].max(a[i]);
                let mag: f64 = (0..n)
                    .map(|j| (self.generators[(i, j)] * a[j]).abs())
                    .sum::<f64>()
                    + dq[i].abs();
                err[i] = err[i]
                    .max(r[i].abs() + gamma(n + 2) * (mag + q[i].abs() + self.center[i].abs()));
            }
        }
        let mut out = self.clone();
        let mut mid = lo.clone();
        for i in 0..n {
            mid[i] = 0.5 * (lo[i] + hi[i]);
            let w = 0.5 * (hi[i] - lo[i]);
            let w = w + 2.0 * UNIT_ROUNDOFF * (w + mid[i].abs());
            out.generators.column_mut(i).scale_mut(w);
            lo[i] = w;
        }
        out.center = &self.center + &self.generators * &mid;
        for i in 0..n {
            let mag: f64 = (0..n)
                .map(|j| (self.generators[(i, j)] * mid[j]).abs())
                .sum::<f64>()
                + self.center[i].abs();
            // The rounding of the scaled columns themselves (each entry by at most
            // gamma_1 of its value): an x-space error, not covered by the widths' margin.
            let scaled: f64 = (0..n).map(|j| out.generators[(i, j)].abs()).sum();
            err[i] += gamma(n + 3) * mag + gamma(1) * scaled;
        }
        out.strips = if lo.iter().all(|w| *w > 0.0) {
            let mut q = p;
            for i in 0..n {
                q.row_mut(i).scale_mut(1.0 / lo[i]);
            }
            Some(q)
        } else {
            None
        };
        out.finish(err)
    }
}
