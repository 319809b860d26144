//! Boxes (orthotopes) B(c, b) = { c + diag(b) a : |a|_inf <= 1 }.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OMatrix, OVector};

use crate::check::{finite_vector, length, nonnegative_all};
use crate::linalg::{dot_with_magnitude, enumerate_vertices};
use crate::rounding::{containment_tolerance, gamma, UNIT_ROUNDOFF};
use crate::sets::strip::{tighten_coordinates, Strip};
use crate::{Error, Result};

/// A box (orthotope) B(c, b): center `c`, half-widths `b >= 0` (zero widths are legal).
#[derive(Debug, Clone, PartialEq)]
pub struct IntervalBox<D: Dim = nalgebra::Dyn>
where
    DefaultAllocator: Allocator<D>,
{
    center: OVector<f64, D>,
    half: OVector<f64, D>,
}

/// A 2-D box on the stack (the allocation-free fast path of the planar chapters).
pub type Box2 = IntervalBox<nalgebra::U2>;

impl<D: Dim> IntervalBox<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    /// The box `[lower, upper]`. Errors on non-finite bounds, mismatched lengths or lower > upper.
    pub fn new(lower: OVector<f64, D>, upper: OVector<f64, D>) -> Result<Self> {
        finite_vector(&lower, "lower")?;
        finite_vector(&upper, "upper")?;
        length(upper.len(), lower.len(), "upper")?;
        if lower.iter().zip(upper.iter()).any(|(l, u)| l > u) {
            return Err(Error::Negative {
                what: "upper - lower",
            });
        }
        // Halve first: lower + upper (or upper - lower) overflows for bounds near f64::MAX
        // although the box itself is representable. (Halving is exact for normal numbers;
        // the outward step below covers the subnormal case.)
        let center = &lower * 0.5 + &upper * 0.5;
        let mut half = &upper * 0.5 - &lower * 0.5;
        // Round outward: [c - b, c + b] must contain [lower, upper].
        for i in 0..half.len() {
            let need = (upper[i] - center[i]).max(center[i] - lower[i]);
            half[i] = half[i].max(need) + UNIT_ROUNDOFF * (center[i].abs() + half[i]);
        }
        Self::check_finite(center, half, "box")
    }

    /// The box B(center, half_widths). Errors on non-finite input or negative half-widths.
    pub fn from_center(center: OVector<f64, D>, half_widths: OVector<f64, D>) -> Result<Self> {
        finite_vector(&center, "center")?;
        finite_vector(&half_widths, "half_widths")?;
        length(half_widths.len(), center.len(), "half_widths")?;
        nonnegative_all(&half_widths, "half_widths")?;
        // The corners c ± b must be representable (`lower`/`upper` never return infinity).
        if center
            .iter()
            .zip(half_widths.iter())
            .any(|(c, b)| !(c.abs() + b).is_finite())
        {
            return Err(Error::Overflow {
                what: "box corners",
            });
        }
        Ok(IntervalBox {
            center,
            half: half_widths,
        })
    }

    /// The degenerate box holding the single point `x`.
    pub fn point(x: OVector<f64, D>) -> Result<Self> {
        let half = x.map(|_| 0.0f64);
        Self::from_center(x, half)
    }

    pub(crate) fn from_parts(center: OVector<f64, D>, half: OVector<f64, D>) -> Self {
        IntervalBox { center, half }
    }

    fn check_finite(
        center: OVector<f64, D>,
        half: OVector<f64, D>,
        what: &'static str,
    ) -> Result<Self> {
        if center.iter().chain(half.iter()).all(|x| x.is_finite()) {
            Ok(IntervalBox { center, half })
        } else {
            Err(Error::Overflow { what })
        }
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.center.len()
    }

    /// `*self = other.clone()` reusing this box's buffers (same dimension; no allocation).
    pub(crate) fn copy_from_set(&mut self, other: &Self) {
        self.center.copy_from(&other.center);
        self.half.copy_from(&other.half);
    }

    /// Center c (the nominal estimate).
    pub fn center(&self) -> &OVector<f64, D> {
        &self.center
    }

    /// Half-widths b.
    pub fn half_widths(&self) -> &OVector<f64, D> {
        &self.half
    }

    /// Lower corner c - b.
    pub fn lower(&self) -> OVector<f64, D> {
        &self.center - &self.half
    }

    /// Upper corner c + b.
    pub fn upper(&self) -> OVector<f64, D> {
        &self.center + &self.half
    }

    /// Volume 2^n prod(b) (SPEC 0). May be 0 (degenerate) or overflow to infinity for large n.
    pub fn volume(&self) -> f64 {
        self.half.iter().map(|b| 2.0 * b).product()
    }

    /// Whether `x` is in the box, up to a few ulps of the magnitudes involved.
    pub fn contains(&self, x: &OVector<f64, D>) -> bool {
        if x.len() != self.dim() {
            return false;
        }
        let tol = containment_tolerance(1);
        (0..self.dim()).all(|i| {
            (x[i] - self.center[i]).abs()
                <= self.half[i] + tol * (self.half[i] + self.center[i].abs() + x[i].abs())
        })
    }

    /// The 2^n vertices (n <= [`crate::MAX_VERTEX_DIM`]), in Gray-code order.
    pub fn vertices(&self) -> Result<Vec<OVector<f64, D>>> {
        let t = OMatrix::<f64, D, D>::from_diagonal(&self.half);
        enumerate_vertices(&self.center, &t)
    }

    /// Proposition 2.1 (box time update): the smallest box containing
    /// `A B(c, b) + B u + W B_inf`, where `W = G diag(eps_w)` (n x q).
    /// Exact: `c' = A c + B u`, `b'_i = sum_j |(A diag b)_ij| + sum_j |W_ij|`, rounded outward.
    /// Cost O(n (n + p + q)).
    pub fn time_update<P: Dim, Q: Dim>(
        &self,
        a: &OMatrix<f64, D, D>,
        b: &OMatrix<f64, D, P>,
        u: &OVector<f64, P>,
        w: &OMatrix<f64, D, Q>,
    ) -> Result<Self>
    where
        DefaultAllocator: Allocator<D, P> + Allocator<P> + Allocator<D, Q>,
    {
        crate::check::time_update_args(self.dim(), a, b, u, w)?;
        let n = self.dim();
        let (p, q) = (u.len(), w.ncols());
        let mut center = self.center.clone_owned();
        let mut half = self.half.clone_owned();
        for i in 0..n {
            let (mut ci, mut mag, mut bi) = (0.0, 0.0, 0.0);
            for j in 0..n {
                let t = a[(i, j)] * self.center[j];
                ci += t;
                mag += t.abs();
                bi += (a[(i, j)] * self.half[j]).abs();
            }
            for j in 0..p {
                let t = b[(i, j)] * u[j];
                ci += t;
                mag += t.abs();
            }
            for j in 0..q {
                bi += w[(i, j)].abs();
            }
            center[i] = ci;
            half[i] = bi + gamma(n + p + q + 2) * (mag + bi);
        }
        Self::check_finite(center, half, "box time update")
    }

    /// The exact intersection with another box. Empty gives [`Error::Empty`].
    pub fn intersect(&self, other: &Self) -> Result<Self> {
        length(other.dim(), self.dim(), "other box")?;
        let mut lo = self.lower();
        let mut hi = self.upper();
        let (olo, ohi) = (other.lower(), other.upper());
        if lo
            .iter()
            .chain(hi.iter())
            .chain(olo.iter())
            .chain(ohi.iter())
            .any(|v| !v.is_finite())
        {
            // c ± b overflows: the corners of a box this large are not representable.
            return Err(Error::Overflow {
                what: "box intersection",
            });
        }
        for i in 0..self.dim() {
            // Widen by the rounding of lower()/upper() before deciding emptiness.
            let mag = self.center[i].abs() + self.half[i] + other.center[i].abs() + other.half[i];
            let (l, h, slack) = meet(lo[i], hi[i], olo[i], ohi[i], mag);
            if l > h + slack {
                return Err(Error::empty());
            }
            (lo[i], hi[i]) = widen(l, h, slack);
            if !(lo[i].is_finite() && hi[i].is_finite()) {
                return Err(Error::Overflow {
                    what: "box intersection",
                });
            }
        }
        Self::new(lo, hi)
    }

    /// `self <- self ∩ (base + sign * offset)` for `sign = ±1` (SM-SLAM steps (4.19), (4.23)):
    /// the same roundings as [`Self::minkowski_sum`] then [`Self::intersect`] (so the same
    /// box, bit for bit), in one pass without the intermediate box. Empty gives
    /// [`Error::Empty`], overflow [`Error::Overflow`]; on error `self` is unchanged.
    pub(crate) fn intersect_shifted_sum(
        &mut self,
        base: &Self,
        offset: &Self,
        negate: bool,
    ) -> Result<()> {
        let n = self.dim();
        length(base.dim(), n, "base box")?;
        length(offset.dim(), n, "offset box")?;
        if let Some((center, half)) = self.shifted_sum_unchecked(base, offset, negate) {
            self.center = center;
            self.half = half;
            return Ok(());
        }
        // A check fails: the checked pass, each check where it belongs (the error of the
        // first failing one). The sum, as minkowski_sum (its overflow check first).
        let mut sc = self.center.clone_owned();
        let mut sh = self.half.clone_owned();
        for i in 0..n {
            let oc = if negate {
                -offset.center[i]
            } else {
                offset.center[i]
            };
            sc[i] = base.center[i] + oc;
            let h = base.half[i] + offset.half[i];
            sh[i] = h + gamma(2) * (sc[i].abs() + h);
        }
        if !sc.iter().chain(sh.iter()).all(|v| v.is_finite()) {
            return Err(Error::Overflow { what: "box sum" });
        }
        // The intersection, as intersect then new (the same checks in the same order).
        let corners_finite = (0..n).all(|i| {
            let (c1, h1) = (self.center[i], self.half[i]);
            [c1 - h1, c1 + h1, sc[i] - sh[i], sc[i] + sh[i]]
                .iter()
                .all(|v| v.is_finite())
        });
        if !corners_finite {
            return Err(Error::Overflow {
                what: "box intersection",
            });
        }
        let mut center = sc.clone_owned();
        let mut half = sh.clone_owned();
        for i in 0..n {
            let (c1, h1, c2, h2) = (self.center[i], self.half[i], sc[i], sh[i]);
            let mag = c1.abs() + h1 + c2.abs() + h2;
            let (lo, hi, slack) = meet(c1 - h1, c1 + h1, c2 - h2, c2 + h2, mag);
            if lo > hi + slack {
                return Err(Error::empty());
            }
            let (lo, hi) = widen(lo, hi, slack);
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(Error::Overflow {
                    what: "box intersection",
                });
            }
            (center[i], half[i]) = outward_center_half(lo, hi);
        }
        if !center.iter().chain(half.iter()).all(|v| v.is_finite()) {
            return Err(Error::Overflow { what: "box" });
        }
        self.center = center;
        self.half = half;
        Ok(())
    }

    /// The arithmetic of the checked pass of [`Self::intersect_shifted_sum`] (the same
    /// operations in the same order, so the same box bit for bit) with its checks folded into
    /// one test at the end: `None` if the intersection is empty or any value a check reads is
    /// not finite (their running sum is then not finite; an overflow of the sum alone also
    /// gives `None`), in which case the checked pass runs and reports the error.
    #[inline]
    fn shifted_sum_unchecked(
        &self,
        base: &Self,
        offset: &Self,
        negate: bool,
    ) -> Option<(OVector<f64, D>, OVector<f64, D>)> {
        let mut center = self.center.clone_owned();
        let mut half = self.half.clone_owned();
        let mut checked = 0.0;
        let mut empty = false;
        for i in 0..self.dim() {
            let oc = if negate {
                -offset.center[i]
            } else {
                offset.center[i]
            };
            let c2 = base.center[i] + oc;
            let h = base.half[i] + offset.half[i];
            let h2 = h + gamma(2) * (c2.abs() + h);
            let (c1, h1) = (self.center[i], self.half[i]);
            let (lo1, hi1, lo2, hi2) = (c1 - h1, c1 + h1, c2 - h2, c2 + h2);
            let (lo, hi, slack) = meet(lo1, hi1, lo2, hi2, c1.abs() + h1 + c2.abs() + h2);
            empty |= lo > hi + slack;
            let (lo, hi) = widen(lo, hi, slack);
            let (c, b) = outward_center_half(lo, hi);
            checked += c2 + h2 + lo1 + hi1 + lo2 + hi2 + lo + hi + c + b;
            center[i] = c;
            half[i] = b;
        }
        (!empty && checked.is_finite()).then_some((center, half))
    }

    /// Theorem 2.6, box variant: the minimum box containing `B ∩ S` (orientation kept).
    /// Exact: each interval is the projection of `B ∩ S` on its axis. Empty gives
    /// [`Error::Empty`]. Cost O(n), no allocation for fixed dimensions.
    pub fn intersect_strip(&self, strip: &Strip<D>) -> Result<Self> {
        let mut out = self.clone();
        out.intersect_strip_mut(strip).map(|()| out)
    }

    /// In-place [`IntervalBox::intersect_strip`]; on error the box is unchanged.
    pub fn intersect_strip_mut(&mut self, strip: &Strip<D>) -> Result<()> {
        cut_in_place(self.dim(), strip, |d, y, e| self.intersect_slab(d, y, e))
    }

    /// Theorem 2.6 (box variant) with the strip `|d . x - y| <= e` given by parts.
    pub(crate) fn intersect_slab(&mut self, d: &OVector<f64, D>, y: f64, e: f64) -> Result<()> {
        let n = self.dim();
        let g = d.component_mul(&self.half);
        let (dc, mag_c) = dot_with_magnitude(d, &self.center);
        let delta = dc - y;
        let mag_g: f64 = g.iter().map(|x| x.abs()).sum();
        let data_err = gamma(n + 2) * (mag_c + y.abs() + mag_g);
        let t = tighten_coordinates(&g, delta, e, data_err)?;
        let mut center = self.center.clone_owned();
        let mut half = self.half.clone_owned();
        for i in 0..n {
            let b = self.half[i];
            let c = self.center[i] + b * t.mid[i];
            let h = b * t.half[i];
            center[i] = c;
            half[i] = h + gamma(3) * (c.abs() + h + b);
        }
        // Huge inputs (half-widths near f64::MAX) can overflow here: report it, never return
        // an infinite (or NaN) box; the box is left unchanged.
        if center.iter().chain(half.iter()).all(|v| v.is_finite()) {
            self.center = center;
            self.half = half;
            Ok(())
        } else {
            Err(Error::Overflow {
                what: "box ∩ strip",
            })
        }
    }

    /// Minkowski sum of two boxes (exact: a box).
    pub fn minkowski_sum(&self, other: &Self) -> Result<Self> {
        length(other.dim(), self.dim(), "other box")?;
        let center = &self.center + &other.center;
        let mut half = &self.half + &other.half;
        for i in 0..self.dim() {
            half[i] += gamma(2) * (center[i].abs() + half[i]);
        }
        Self::check_finite(center, half, "box sum")
    }
}

/// One coordinate of a box intersection: `[max(lo1, lo2), min(hi1, hi2)]` and the slack
/// `2 u mag` covering the rounding of the four corners (`mag = |c1| + b1 + |c2| + b2`).
#[inline(always)]
fn meet(lo1: f64, hi1: f64, lo2: f64, hi2: f64, mag: f64) -> (f64, f64, f64) {
    (lo1.max(lo2), hi1.min(hi2), 2.0 * UNIT_ROUNDOFF * mag)
}

/// `[lo - slack, hi + slack]`, collapsed to its midpoint if still crossed (a non-empty
/// intersection within the slack).
#[inline(always)]
fn widen(lo: f64, hi: f64, slack: f64) -> (f64, f64) {
    let (lo, hi) = (lo - slack, hi + slack);
    if lo > hi {
        let m = 0.5 * lo + 0.5 * hi;
        (m, m)
    } else {
        (lo, hi)
    }
}

/// Center and half-width of `[lo, hi]`, rounded outward as [`IntervalBox::new`] does
/// (`[c - b, c + b]` contains `[lo, hi]`).
#[inline(always)]
fn outward_center_half(lo: f64, hi: f64) -> (f64, f64) {
    let c = lo * 0.5 + hi * 0.5;
    let h = hi * 0.5 - lo * 0.5;
    let need = (hi - c).max(c - lo);
    (c, h.max(need) + UNIT_ROUNDOFF * (c.abs() + h))
}

/// The public `intersect_strip_mut` of boxes and parallelotopes: checks the strip's dimension
/// against the set's `n`, then runs the set's Theorem 2.6 `kernel` on the strip's parts.
pub(crate) fn cut_in_place<D: Dim>(
    n: usize,
    strip: &Strip<D>,
    kernel: impl FnOnce(&OVector<f64, D>, f64, f64) -> Result<()>,
) -> Result<()>
where
    DefaultAllocator: Allocator<D>,
{
    length(strip.dim(), n, "strip normal")?;
    kernel(strip.normal(), strip.value(), strip.half_width())
}

/// The planar box as a dynamic-dimension box (exact).
impl From<&crate::Box2> for crate::IntervalBox {
    fn from(b: &crate::Box2) -> Self {
        crate::IntervalBox::from_parts(
            nalgebra::DVector::from_column_slice(b.center().as_slice()),
            nalgebra::DVector::from_column_slice(b.half_widths().as_slice()),
        )
    }
}

impl TryFrom<&crate::IntervalBox> for crate::Box2 {
    type Error = crate::Error;

    /// The planar form of a 2-D box (exact). Errors: a dimension other than 2.
    fn try_from(b: &crate::IntervalBox) -> Result<Self> {
        crate::check::length(b.dim(), 2, "box dimension")?;
        let (c, h) = (b.center(), b.half_widths());
        Ok(crate::Box2::from_parts(
            nalgebra::Vector2::new(c[0], c[1]),
            nalgebra::Vector2::new(h[0], h[1]),
        ))
    }
}
