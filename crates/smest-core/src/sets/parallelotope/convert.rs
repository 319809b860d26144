//! Exact save/restore of sets: the strip form a parallelotope carries is part of its state
//! (later kernels read it), so a checkpoint stores it too and a restore continues bit for bit.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OMatrix, OVector};

use super::Parallelotope;
use crate::check::{finite_vector, shape};
use crate::Result;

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
    /// Validates shapes and finiteness. The strip form is not trusted: every absorption
    /// certifies it first (a stale one is replaced by a fresh inverse), so a wrong one costs
    /// time, never soundness.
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

/// The planar parallelogram as a dynamic-dimension parallelotope: the same center, generators
/// and carried strip form (exact; later kernels give the same results on both).
impl From<&crate::Parallelogram> for Parallelotope {
    fn from(p: &crate::Parallelogram) -> Self {
        Parallelotope {
            center: nalgebra::DVector::from_column_slice(p.center.as_slice()),
            generators: nalgebra::DMatrix::from_column_slice(2, 2, p.generators.as_slice()),
            strips: p
                .strips
                .map(|s| nalgebra::DMatrix::from_column_slice(2, 2, s.as_slice())),
        }
    }
}

impl From<crate::Parallelogram> for Parallelotope {
    fn from(p: crate::Parallelogram) -> Self {
        Parallelotope::from(&p)
    }
}

impl TryFrom<&Parallelotope> for crate::Parallelogram {
    type Error = crate::Error;

    /// The planar fast-path form of a 2-D parallelotope (exact, strip form included).
    /// Errors: a dimension other than 2 ([`crate::Error::Dimension`]).
    fn try_from(p: &Parallelotope) -> Result<Self> {
        crate::check::length(p.dim(), 2, "parallelogram dimension")?;
        Ok(crate::Parallelogram {
            center: nalgebra::Vector2::new(p.center[0], p.center[1]),
            generators: nalgebra::Matrix2::from_column_slice(p.generators.as_slice()),
            strips: p
                .strips
                .as_ref()
                .map(|s| nalgebra::Matrix2::from_column_slice(s.as_slice())),
        })
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DVector, Matrix2, Vector2};

    use crate::{Box2, IntervalBox, Parallelogram, Parallelotope, Strip};

    #[test]
    fn planar_conversions_are_exact_round_trips() {
        let mut p =
            Parallelogram::new(Vector2::new(0.3, -1.0), Matrix2::new(1.0, 0.2, -0.1, 0.7)).unwrap();
        // Carry a strip form computed by a kernel, so that it must survive the conversion.
        let s = Strip::new(Vector2::new(1.0, 1.0), -0.5, 0.4).unwrap();
        p = p.intersect_strip(&s).unwrap();
        let d = Parallelotope::from(&p);
        assert_eq!(d.dim(), 2);
        assert_eq!(d.center().as_slice(), p.center().as_slice());
        assert_eq!(d.generators().as_slice(), p.generators().as_slice());
        assert_eq!(
            d.carried_strip_form().map(|m| m.as_slice().to_vec()),
            p.carried_strip_form().map(|m| m.as_slice().to_vec())
        );
        let back = Parallelogram::try_from(&d).unwrap();
        assert_eq!(back, p);
        assert_eq!(back.carried_strip_form(), p.carried_strip_form());
        let three = Parallelotope::from_box(
            &IntervalBox::from_center(DVector::zeros(3), DVector::from_element(3, 1.0)).unwrap(),
        );
        assert!(Parallelogram::try_from(&three).is_err());

        let b = Box2::from_center(Vector2::new(1.0, 2.0), Vector2::new(0.5, 0.0)).unwrap();
        let db = IntervalBox::from(&b);
        assert_eq!(Box2::try_from(&db).unwrap(), b);
        assert!(Box2::try_from(&IntervalBox::point(DVector::zeros(3)).unwrap()).is_err());
    }
}
