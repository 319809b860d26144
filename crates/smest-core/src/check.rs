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

pub(crate) fn finite_vector<R: Dim, C: Dim>(
    m: &OMatrix<f64, R, C>,
    what: &'static str,
) -> Result<()>
where
    DefaultAllocator: Allocator<R, C>,
{
    if m.as_slice().iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite { what })
    }
}

pub(crate) fn nonnegative_all<R: Dim, C: Dim>(
    m: &OMatrix<f64, R, C>,
    what: &'static str,
) -> Result<()>
where
    DefaultAllocator: Allocator<R, C>,
{
    if m.as_slice().iter().all(|x| *x >= 0.0) {
        Ok(())
    } else {
        Err(Error::Negative { what })
    }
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
