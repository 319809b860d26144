//! Exact save/restore of sets: the strip form a parallelotope carries is part of its state
//! (later kernels read it), so a checkpoint stores it too and a restore continues bit for bit.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OMatrix, OVector};

use crate::check::{finite_vector, shape};
use crate::{Parallelotope, Result};

impl<D: Dim> Parallelotope<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    /// The strip form as carried by the set (rows of T^-1 maintained by the kernels), for
    /// checkpointing. `None` when the set carries none (degenerate or not yet computed).
    pub fn carried_strip_form(&self) -> Option<&OMatrix<f64, D, D>> {
        self.strips.as_ref()
    }

    /// Restore a set saved with [`Parallelotope::carried_strip_form`]: the same center,
    /// generators and strip form, so every later operation gives bit-identical results.
    /// Validates shapes and finiteness; the strip form is trusted to be T^-1 up to rounding.
    pub fn from_checkpoint(
        center: OVector<f64, D>,
        generators: OMatrix<f64, D, D>,
        strips: Option<OMatrix<f64, D, D>>,
    ) -> Result<Self> {
        let n = center.len();
        finite_vector(&center, "center")?;
        shape(&generators, n, n, "generators")?;
        finite_vector(&generators, "generators")?;
        if let Some(p) = &strips {
            shape(p, n, n, "strip form")?;
            finite_vector(p, "strip form")?;
        }
        Ok(Parallelotope {
            center,
            generators,
            strips,
        })
    }
}
