//! Input validation shared by every constructor and kernel.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OMatrix};

use crate::{Error, Result};

pub(crate) fn finite_scalar(x: f64, what: &'static str) -> Result<()> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite { what })
    }
}

pub(crate) fn nonnegative(x: f64, what: &'static str) -> Result<()> {
    if x >= 0.0 {
        Ok(())
    } else {
        Err(Error::Negative { what })
    }
}

/// `check(values[i], names[i])` for every `i` in order (e.g. [`finite_scalar`] or
/// [`nonnegative`]); the first error.
pub(crate) fn scalars<const N: usize>(
    check: fn(f64, &'static str) -> Result<()>,
    values: [f64; N],
    names: [&'static str; N],
) -> Result<()> {
    values
        .into_iter()
        .zip(names)
        .try_for_each(|(x, what)| check(x, what))
}

/// A vector or matrix whose entries are one contiguous slice (column-major).
pub(crate) trait Entries {
    /// Every entry.
    fn entries(&self) -> &[f64];
}

impl<R: Dim, C: Dim> Entries for OMatrix<f64, R, C>
where
    DefaultAllocator: Allocator<R, C>,
{
    fn entries(&self) -> &[f64] {
        self.as_slice()
    }
}

impl<T: Entries + ?Sized> Entries for &T {
    fn entries(&self) -> &[f64] {
        (**self).entries()
    }
}

pub(crate) fn finite_vector(m: &impl Entries, what: &'static str) -> Result<()> {
    let ok = m.entries().iter().all(|x| x.is_finite());
    ok.then_some(()).ok_or(Error::NonFinite { what })
}

pub(crate) fn nonnegative_all(m: &impl Entries, what: &'static str) -> Result<()> {
    let ok = m.entries().iter().all(|x| *x >= 0.0);
    ok.then_some(()).ok_or(Error::Negative { what })
}

pub(crate) fn shape<R: Dim, C: Dim>(
    m: &OMatrix<f64, R, C>,
    rows: usize,
    cols: usize,
    what: &'static str,
) -> Result<()>
where
    DefaultAllocator: Allocator<R, C>,
{
    if m.nrows() == rows && m.ncols() == cols {
        Ok(())
    } else {
        Err(Error::Dimension {
            what,
            expected: format!("{rows}x{cols}"),
            got: format!("{}x{}", m.nrows(), m.ncols()),
        })
    }
}

pub(crate) fn length(got: usize, expected: usize, what: &'static str) -> Result<()> {
    if got == expected {
        Ok(())
    } else {
        Err(Error::Dimension {
            what,
            expected: format!("length {expected}"),
            got: format!("length {got}"),
        })
    }
}

/// Arguments of a time update B{A X + B u + W B_inf} on an n-dimensional set (Proposition 2.1,
/// (2.20)): A is n x n, B is n x p with p = len(u), W has n rows; all finite.
pub(crate) fn time_update_args<D: Dim, P: Dim, Q: Dim>(
    n: usize,
    a: &OMatrix<f64, D, D>,
    b: &OMatrix<f64, D, P>,
    u: &OMatrix<f64, P, nalgebra::U1>,
    w: &OMatrix<f64, D, Q>,
) -> Result<()>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D, P> + Allocator<P> + Allocator<D, Q>,
{
    shape(a, n, n, "A")?;
    shape(b, n, u.len(), "B")?;
    shape(w, n, w.ncols(), "W")?;
    finite_vector(a, "A")?;
    finite_vector(b, "B")?;
    finite_vector(u, "u")?;
    finite_vector(w, "W")
}
