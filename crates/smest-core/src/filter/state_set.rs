//! The set a filter holds ([`StateSet`]: the class R of SPEC 2) and the conversions between
//! the classes.

use nalgebra::{DMatrix, DVector};

use crate::{ConstrainedZonotope, Error, IntervalBox, Parallelotope, Result, Shape, Zonotope};

/// A set held by the filter.
#[derive(Debug, Clone, PartialEq)]
pub enum StateSet {
    /// A box.
    Box(IntervalBox),
    /// A parallelotope.
    Parallelotope(Parallelotope),
    /// A zonotope.
    Zonotope(Zonotope),
    /// A constrained zonotope (Scott et al. 2016).
    ConstrainedZonotope(ConstrainedZonotope),
}

impl StateSet {
    /// Dimension n.
    pub fn dim(&self) -> usize {
        match self {
            StateSet::Box(b) => b.dim(),
            StateSet::Parallelotope(p) => p.dim(),
            StateSet::Zonotope(z) => z.dim(),
            StateSet::ConstrainedZonotope(z) => z.dim(),
        }
    }

    /// Center (the nominal estimate; for a constrained zonotope the center c of its
    /// generators, which need not lie in the set).
    pub fn center(&self) -> &DVector<f64> {
        match self {
            StateSet::Box(b) => b.center(),
            StateSet::Parallelotope(p) => p.center(),
            StateSet::Zonotope(z) => z.center(),
            StateSet::ConstrainedZonotope(z) => z.center(),
        }
    }

    /// Volume. For a zonotope the exact sum over generator subsets ([`Zonotope::volume`],
    /// cost C(m, n)); +infinity when it has more than
    /// [`crate::MAX_VOLUME_SUBSETS`] subsets. For a constrained zonotope the volume of its
    /// interval hull (an upper bound).
    pub fn volume(&self) -> f64 {
        match self {
            StateSet::Box(b) => b.volume(),
            StateSet::Parallelotope(p) => p.volume(),
            StateSet::Zonotope(z) => z.volume().unwrap_or(f64::INFINITY),
            StateSet::ConstrainedZonotope(z) => z.bounding_box().volume(),
        }
    }

    /// The minimum box containing the set (Lemma 6.1 for parallelotopes; for a constrained
    /// zonotope the certified LP hull of [`ConstrainedZonotope::bounding_box`], 2n LPs).
    pub fn bounding_box(&self) -> IntervalBox {
        match self {
            StateSet::Box(b) => b.clone(),
            StateSet::Parallelotope(p) => p.bounding_box(),
            StateSet::Zonotope(z) => z.bounding_box(),
            StateSet::ConstrainedZonotope(z) => z.bounding_box(),
        }
    }

    /// Whether the set contains `x` (up to a few ulps).
    pub fn contains(&self, x: &DVector<f64>) -> bool {
        match self {
            StateSet::Box(b) => b.contains(x),
            StateSet::Parallelotope(p) => p.contains(x),
            StateSet::Zonotope(z) => z.contains(x),
            StateSet::ConstrainedZonotope(z) => z.contains(x),
        }
    }

    /// The shape class.
    pub fn shape(&self) -> Shape {
        match self {
            StateSet::Box(_) => Shape::Box,
            StateSet::Parallelotope(_) => Shape::Parallelotope,
            StateSet::Zonotope(_) => Shape::Zonotope,
            StateSet::ConstrainedZonotope(_) => Shape::ConstrainedZonotope,
        }
    }

    /// This set as a member of `shape`, containing it: a box becomes P(diag b, c) or
    /// Z(diag b, c) (exact); a parallelotope P(T, c) becomes its bounding box (Lemma 6.1, the
    /// minimum box containing it) or Z(T, c) (exact); a zonotope becomes its bounding box,
    /// the parallelotope of Theorem 2.5 applied to its generators in turn, or itself (the
    /// filter then reduces it to its order). Every set becomes a constrained zonotope exactly
    /// (no constraints); a constrained zonotope becomes its interval hull (box), its zonotope
    /// Z(G, c) without the constraints, or the parallelotope of that. Errors on overflow.
    pub fn into_shape(self, shape: Shape) -> Result<StateSet> {
        if let StateSet::ConstrainedZonotope(z) = &self {
            let zono = || Zonotope::new(z.center().clone(), z.generators().clone());
            return Ok(match shape {
                Shape::ConstrainedZonotope => self,
                Shape::Box => StateSet::Box(z.bounding_box()),
                Shape::Zonotope => StateSet::Zonotope(zono()?),
                Shape::Parallelotope => StateSet::Parallelotope(zono()?.to_parallelotope()?),
            });
        }
        if shape == Shape::ConstrainedZonotope {
            let StateSet::Zonotope(z) = self.into_shape(Shape::Zonotope)? else {
                return Err(Error::Invalid("conversion to a zonotope failed".into()));
            };
            return Ok(StateSet::ConstrainedZonotope(
                ConstrainedZonotope::from_zonotope(&z),
            ));
        }
        Ok(match (self, shape) {
            (StateSet::Box(b), Shape::Parallelotope) => {
                StateSet::Parallelotope(b.to_parallelotope())
            }
            (StateSet::Parallelotope(p), Shape::Box) => StateSet::Box(p.bounding_box()),
            (StateSet::Zonotope(z), Shape::Box) => StateSet::Box(z.bounding_box()),
            (StateSet::Zonotope(z), Shape::Parallelotope) => {
                StateSet::Parallelotope(z.to_parallelotope()?)
            }
            (s, Shape::Zonotope) => {
                let z = match s {
                    StateSet::Box(b) => {
                        Zonotope::new(b.center().clone(), DMatrix::from_diagonal(b.half_widths()))?
                    }
                    StateSet::Parallelotope(p) => {
                        Zonotope::new(p.center().clone(), p.generators().clone())?
                    }
                    StateSet::Zonotope(z) => z,
                    StateSet::ConstrainedZonotope(z) => {
                        Zonotope::new(z.center().clone(), z.generators().clone())?
                    }
                };
                StateSet::Zonotope(z)
            }
            (s, _) => s,
        })
    }
}
