//! Strips S(p, s) = { x : |p x - s| <= 1 } and the coordinate tightening shared by the
//! box and parallelotope variants of Theorem 2.6.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector};

use crate::check::{finite_scalar, finite_vector, nonnegative};
use crate::linalg::dot_with_magnitude;
use crate::rounding::{gamma, UNIT_ROUNDOFF};
use crate::{Error, Result};

/// A strip `{ x : |normal . x - value| <= half_width }`.
///
/// The SPEC's normalized form S(p, s) is `half_width = 1`, `p = normal`, `s = value`; a scalar
/// measurement `|y - c x| <= eps` is [`Strip::from_measurement`]. A zero half-width (an exact
/// measurement, a hyperplane) is legal.
#[derive(Debug, Clone, PartialEq)]
pub struct Strip<D: Dim = nalgebra::Dyn>
where
    DefaultAllocator: Allocator<D>,
{
    normal: OVector<f64, D>,
    value: f64,
    half_width: f64,
}

impl<D: Dim> Strip<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// The strip `{ x : |normal . x - value| <= half_width }`. Errors on non-finite input or a
    /// negative half-width.
    pub fn new(normal: OVector<f64, D>, value: f64, half_width: f64) -> Result<Self> {
        finite_vector(&normal, "strip normal")?;
        finite_scalar(value, "strip value")?;
        finite_scalar(half_width, "strip half_width")?;
        nonnegative(half_width, "strip half_width")?;
        Ok(Strip {
            normal,
            value,
            half_width,
        })
    }

    /// The measurement strip `{ x : |y - c . x| <= eps }` (SPEC 0: S(c/eps, y/eps)).
    pub fn from_measurement(c: OVector<f64, D>, y: f64, eps: f64) -> Result<Self> {
        Self::new(c, y, eps)
    }

    /// The normal vector (row `p` of the SPEC, up to the scale `half_width`).
    pub fn normal(&self) -> &OVector<f64, D> {
        &self.normal
    }

    /// The value `s` at the center line.
    pub fn value(&self) -> f64 {
        self.value
    }

    /// The half-width (1 in the SPEC's normalized form).
    pub fn half_width(&self) -> f64 {
        self.half_width
    }

    /// Dimension of the space.
    pub fn dim(&self) -> usize {
        self.normal.len()
    }

    /// Whether `x` satisfies the strip inequality (up to a few ulps of the magnitudes involved).
    pub fn contains(&self, x: &OVector<f64, D>) -> bool {
        let n = self.dim();
        let (v, mag) = dot_with_magnitude(&self.normal, x);
        (v - self.value).abs() <= self.half_width + gamma(n + 4) * (mag + self.value.abs())
    }
}

/// Result of tightening the generator coordinates `a` of a set `{ c + T a : |a|_inf <= 1 }` by
/// a strip, written `|g . a + delta| <= e` in those coordinates (Theorem 2.6).
#[derive(Debug, Clone)]
pub(crate) struct Tightened<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// Midpoints of the tightened coordinate intervals.
    pub mid: OVector<f64, D>,
    /// Half-widths of the tightened coordinate intervals.
    pub half: OVector<f64, D>,
}

/// Theorem 2.6, in generator coordinates: the exact coordinate intervals of
/// `{ |a|_inf <= 1 } ∩ { |g . a + delta| <= e }`, widened outward by `data_err` (the a-priori
/// error bound of `g` and `delta`) and by the rounding of this computation.
/// Empty (certainly, after the widening) gives [`Error::Empty`].
pub(crate) fn tighten_coordinates<D: Dim>(
    g: &OVector<f64, D>,
    delta: f64,
    e: f64,
    data_err: f64,
) -> Result<Tightened<D>>
where
    DefaultAllocator: Allocator<D>,
{
    let mut mid = g.clone_owned();
    let mut half = g.clone_owned();
    tighten_into(
        g.as_slice(),
        delta,
        e,
        data_err,
        mid.as_mut_slice(),
        half.as_mut_slice(),
    )?;
    Ok(Tightened { mid, half })
}

/// [`tighten_coordinates`] on slices: writes the midpoints and half-widths of the tightened
/// coordinate intervals into `mid` and `half` (left untouched on [`Error::Empty`]) and returns
/// `(h_mid, h_half)`. No allocation.
#[inline]
pub(crate) fn tighten_into(
    g: &[f64],
    delta: f64,
    e: f64,
    data_err: f64,
    mid: &mut [f64],
    half: &mut [f64],
) -> Result<(f64, f64)> {
    let n = g.len();
    let sg: f64 = g.iter().map(|x| x.abs()).sum();
    let slack = gamma(n + 2) * (sg + delta.abs());
    let err = data_err + slack;
    let eps_plus = delta + sg + err;
    let eps_minus = delta - sg - err;
    if eps_minus > e || eps_plus < -e {
        return Err(Error::empty());
    }
    let r_plus = eps_plus.min(e);
    let r_minus = eps_minus.max(-e);
    let h_mid = 0.5 * (r_plus + r_minus) - delta;
    let h_half = 0.5 * (r_plus - r_minus) + 2.0 * err + 4.0 * UNIT_ROUNDOFF * (h_mid.abs() + e);

    for ((gv, mv), hv) in g.iter().zip(mid.iter_mut()).zip(half.iter_mut()) {
        let gi = gv.abs() - err;
        let (lo, hi) = if gi <= 0.0 {
            (-1.0, 1.0)
        } else {
            let up = -1.0 + (e - eps_minus) / gi;
            let dn = 1.0 - (e + eps_plus) / gi;
            let up = (up + 4.0 * UNIT_ROUNDOFF * (up.abs() + 1.0)).min(1.0);
            let dn = (dn - 4.0 * UNIT_ROUNDOFF * (dn.abs() + 1.0)).max(-1.0);
            if *gv >= 0.0 {
                (dn, up)
            } else {
                (-up, -dn)
            }
        };
        let m = 0.5 * (lo + hi);
        let w = 0.5 * (hi - lo);
        *mv = m;
        *hv = (w + 2.0 * UNIT_ROUNDOFF * (m.abs() + w)).max(0.0);
    }
    Ok((h_mid, h_half))
}
