//! Parallelotopes P(T, c) = { c + T a : |a|_inf <= 1 } and their kernels (SPEC 1.2, 1.4, 1.5).
//!
//! The generator form (T, c) is primary: it represents degenerate sets (singular T, e.g. a
//! start position known exactly) without NaN. The strip form (2.16) — the rows of T^-1 — is
//! kept alongside whenever T is nonsingular and is updated in O(n^2) by every kernel that
//! changes T (Theorem 2.5: Sherman–Morrison on one column; Theorem 2.6: row scaling and one row
//! replaced by the new strip's normal). It is also what absorbs each kernel's rounding error
//! (see [`crate::rounding`]), after a certificate of its accuracy: the carried form is an
//! approximation that no bound relies on uncertified.
//!
//! Files: this one holds the type, its accessors, membership, the bounding box (Lemma 6.1) and
//! the linear image; `absorb.rs` Theorem 2.5 and the time update (2.20); `intersect.rs`
//! Theorem 2.6; `tighten.rs` Proposition 3.1; `convert.rs` checkpoints and the planar
//! conversions.

mod absorb;
mod convert;
mod intersect;
mod tighten;

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, OMatrix, OVector};

use crate::check::{finite_vector, length, shape};
use crate::linalg::{abs_det, enumerate_vertices, invert};
use crate::rounding::{containment_tolerance, gamma};
use crate::{Error, IntervalBox, Result};

/// A parallelotope P(T, c): center `c`, square generator matrix `T` (columns = generators).
#[derive(Debug, Clone)]
pub struct Parallelotope<D: Dim = nalgebra::Dyn>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    pub(crate) center: OVector<f64, D>,
    pub(crate) generators: OMatrix<f64, D, D>,
    /// Rows of T^-1 (the strip form), when T is nonsingular.
    pub(crate) strips: Option<OMatrix<f64, D, D>>,
}

/// A parallelogram on the stack (the allocation-free fast path of the planar chapters).
pub type Parallelogram = Parallelotope<nalgebra::U2>;

impl<D: Dim> PartialEq for Parallelotope<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    fn eq(&self, other: &Self) -> bool {
        self.center == other.center && self.generators == other.generators
    }
}
impl<D: Dim> Parallelotope<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    /// P(generators, center). Errors on non-finite entries or mismatched shapes; a singular
    /// generator matrix is legal (a degenerate set).
    pub fn new(center: OVector<f64, D>, generators: OMatrix<f64, D, D>) -> Result<Self> {
        let n = center.len();
        finite_vector(&center, "center")?;
        shape(&generators, n, n, "generators")?;
        finite_vector(&generators, "generators")?;
        let strips = invert(&generators);
        Ok(Parallelotope {
            center,
            generators,
            strips,
        })
    }

    /// The box B(c, b) as P(diag(b), c) (exact).
    pub fn from_box(b: &IntervalBox<D>) -> Self {
        let generators = OMatrix::<f64, D, D>::from_diagonal(b.half_widths());
        let strips = if b.half_widths().iter().all(|h| *h > 0.0) {
            Some(OMatrix::<f64, D, D>::from_diagonal(
                &b.half_widths().map(|h| 1.0 / h),
            ))
        } else {
            None
        };
        Parallelotope {
            center: b.center().clone_owned(),
            generators,
            strips,
        }
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.center.len()
    }

    /// `*self = other.clone()` reusing this set's buffers (same dimension; no allocation
    /// unless the strip form appears).
    pub(crate) fn copy_from_set(&mut self, other: &Self) {
        self.center.copy_from(&other.center);
        self.generators.copy_from(&other.generators);
        match (self.strips.as_mut(), other.strips.as_ref()) {
            (Some(p), Some(q)) => p.copy_from(q),
            (_, q) => self.strips = q.cloned(),
        }
    }

    /// Center c (the nominal estimate).
    pub fn center(&self) -> &OVector<f64, D> {
        &self.center
    }

    /// Generator matrix T (columns are generators).
    pub fn generators(&self) -> &OMatrix<f64, D, D> {
        &self.generators
    }

    /// Whether T is singular or numerically singular (no reliable strip form; the set has
    /// zero or nearly zero volume).
    pub fn is_degenerate(&self) -> bool {
        self.strip_matrix().is_none()
    }

    pub(crate) fn strip_matrix(&self) -> Option<OMatrix<f64, D, D>> {
        self.strips.clone().or_else(|| invert(&self.generators))
    }

    /// The strip form (2.16): rows p_i of T^-1 and s = T^-1 c, so that
    /// P = { x : |p_i x - s_i| <= 1 }. `None` for a degenerate set.
    pub fn strip_form(&self) -> Option<(OMatrix<f64, D, D>, OVector<f64, D>)> {
        self.strip_matrix().map(|p| {
            let s = &p * &self.center;
            (p, s)
        })
    }

    /// Volume 2^n |det T| (SPEC 0). 0 for degenerate sets; may overflow for large n.
    pub fn volume(&self) -> f64 {
        2f64.powi(self.dim() as i32) * abs_det(&self.generators)
    }

    /// Lemma 6.1: the minimum box containing P(T, c) is B(c, d) with `d_i = sum_j |T_ij|`
    /// (exact, rounded outward). Cost O(n^2).
    pub fn bounding_box(&self) -> IntervalBox<D> {
        let n = self.dim();
        let mut half = self.center.map(|_| 0.0f64);
        for i in 0..n {
            let s: f64 = (0..n).map(|j| self.generators[(i, j)].abs()).sum();
            half[i] = s * (1.0 + gamma(n + 1));
        }
        // Finite inputs give finite sums unless they overflow; saturate to keep the box valid.
        let half = half.map(|h| if h.is_finite() { h } else { f64::MAX });
        IntervalBox::from_parts(self.center.clone_owned(), half)
    }

    /// Whether `x` belongs to P, up to a few ulps of the magnitudes involved (as
    /// [`IntervalBox::contains`]). Nonsingular T: the coordinates a = T^-1 (x - c), iteratively refined,
    /// satisfy |a_i| <= 1 + tol + (|T^-1| m)_i, where m = tol' (|x| + |c| + |T| |a|) bounds the
    /// rounding of x - c - T a in x-space (so the double nearest to a boundary point of P far
    /// from the origin is accepted). Degenerate T (no inverse passing the certified test of
    /// `linalg::invert`, the carried one included): an LP (polished to a certificate) decides
    /// whether |x - c - T a|_inf <= 1e-9 (1 + |x - c| + |T| + |c|) for some |a|_inf <= 1.
    /// Cost O(n^3).
    pub fn contains(&self, x: &OVector<f64, D>) -> bool {
        let n = self.dim();
        if x.len() != n || x.iter().any(|v| !v.is_finite()) {
            return false;
        }
        let d = x - &self.center;
        // The carried strip form is updated in O(n^2) by the kernels; membership trusts it
        // only after the certified test of a fresh inverse (deep run seed 9456762100400609107
        // of tests/filter.rs: an inaccurate carried form rejected a truth at |a| = 1 - 8e-9).
        match crate::linalg::certified_inverse(self.strips.as_ref(), &self.generators) {
            Some(p) => {
                let mut a = &p * &d;
                for _ in 0..3 {
                    let r = &d - &self.generators * &a;
                    a += &p * r;
                }
                let tol = containment_tolerance(n);
                let tol1 = containment_tolerance(1);
                let mut mag = x.map(|v| v.abs()) + self.center.map(|v| v.abs());
                for i in 0..n {
                    mag[i] += (0..n)
                        .map(|j| (self.generators[(i, j)] * a[j]).abs())
                        .sum::<f64>();
                }
                (0..n).all(|i| {
                    let slack: f64 = (0..n).map(|j| p[(i, j)].abs() * mag[j]).sum();
                    a[i].abs() <= 1.0 + tol + tol1 * slack
                })
            }
            None => self.contains_degenerate(&d),
        }
    }

    fn contains_degenerate(&self, d: &OVector<f64, D>) -> bool {
        let n = self.dim();
        // Numerically singular sets are decided to 1e-9 of max(1, their magnitudes): see
        // crate::rounding.
        let scale = 1.0 + d.amax() + self.generators.amax() + self.center.amax();
        let g = DMatrix::from_iterator(n, n, self.generators.iter().cloned());
        let dv = DVector::from_iterator(n, d.iter().cloned());
        crate::linalg::in_zonotope(&g, &dv, 1e-9 * scale)
    }

    /// The 2^n vertices c + T s (n <= 16), in Gray-code order.
    pub fn vertices(&self) -> Result<Vec<OVector<f64, D>>> {
        enumerate_vertices(&self.center, &self.generators)
    }

    /// The image A P + drift = P(A T, A c + drift) (exact, rounded outward). Cost O(n^3)
    /// (the strip form of the image is recomputed).
    pub fn linear_map(&self, a: &OMatrix<f64, D, D>, drift: &OVector<f64, D>) -> Result<Self> {
        let n = self.dim();
        shape(a, n, n, "A")?;
        length(drift.len(), n, "drift")?;
        finite_vector(a, "A")?;
        finite_vector(drift, "drift")?;
        let MappedParallelotope { set: mut out, err } = self.mapped(a, drift, None);
        out.strips = invert(&out.generators);
        out.finish(err)
    }

    /// A P + B-term, accumulating the rounding bound into `self`'s scratch error.
    pub(super) fn mapped(
        &self,
        a: &OMatrix<f64, D, D>,
        drift: &OVector<f64, D>,
        drift_mag: Option<&OVector<f64, D>>,
    ) -> MappedParallelotope<D> {
        let n = self.dim();
        let generators = a * &self.generators;
        let center = a * &self.center + drift;
        // Row sums of |A| |T| equal |A| (row sums of |T|): one matrix-vector product (no
        // n x n temporaries).
        let mut v = self.center.abs();
        for col in self.generators.as_slice().chunks_exact(n) {
            for (vi, tv) in v.iter_mut().zip(col) {
                *vi += tv.abs();
            }
        }
        let mut mag = drift.abs();
        for (col, vj) in a.as_slice().chunks_exact(n).zip(v.iter()) {
            for (mi, av) in mag.iter_mut().zip(col) {
                *mi += av.abs() * vj;
            }
        }
        let mut err = mag * gamma(n + 2);
        // The drift's own rounding bound (already a bound: not scaled again).
        if let Some(m) = drift_mag {
            err += m;
        }
        MappedParallelotope {
            set: Parallelotope {
                center,
                generators,
                strips: None,
            },
            err,
        }
    }
}

pub(super) struct MappedParallelotope<D: Dim>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    pub(super) set: Parallelotope<D>,
    pub(super) err: OVector<f64, D>,
}

/// The box's parallelotope forms (kept beside the parallelotope so that the box file does not
/// import it).
impl<D: Dim> IntervalBox<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    /// This box as the parallelotope P(diag(b), c).
    pub fn to_parallelotope(&self) -> Parallelotope<D> {
        Parallelotope::from_box(self)
    }

    /// The image `A B + drift` (exact: a parallelotope P(A diag b, A c + drift)).
    pub fn linear_map(
        &self,
        a: &OMatrix<f64, D, D>,
        drift: &OVector<f64, D>,
    ) -> Result<Parallelotope<D>> {
        self.to_parallelotope().linear_map(a, drift)
    }
}

/// Theorem 3.1: P{P(T1, c1) + P(T2, c2)}, the exact minimum-area parallelogram containing the
/// sum (never worse than two Theorem 2.5 steps). Both sets must be 2-D. Cost O(1).
pub fn sum_parallelograms<D: Dim>(
    p1: &Parallelotope<D>,
    p2: &Parallelotope<D>,
) -> Result<Parallelotope<D>>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    if p1.dim() != 2 || p2.dim() != 2 {
        return Err(Error::Dimension {
            what: "parallelograms (Theorem 3.1)",
            expected: "dimension 2".into(),
            got: format!("dimensions {} and {}", p1.dim(), p2.dim()),
        });
    }
    p1.minkowski_sum(p2)
}
