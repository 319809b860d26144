//! The one shape enum: the class R of sets a method runs on (SPEC 2, "the class R").

use std::fmt;
use std::str::FromStr;

use crate::{Error, Result};

/// The class R of the sets a filter, localizer, SLAM engine or tracker keeps.
///
/// Not every method supports every class: a method given a shape it does not support returns
/// [`Error::Invalid`] naming the shape (see [`Shape::unsupported`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shape {
    /// Boxes (orthotopes): Proposition 2.1 and the box variant of Theorem 2.6; Table 4.1.
    Box,
    /// Parallelotopes (parallelograms in the plane): Theorem 2.5 (Theorem 3.1 in the plane),
    /// Theorem 2.6, Proposition 3.1; Table 4.2.
    Parallelotope,
    /// Zonotopes (parpolygons): the exact Minkowski sums of SPEC 2.3.
    Zonotope,
    /// Constrained zonotopes (Scott et al. 2016): exact under (2.20) and (2.21) up to their
    /// complexity bound.
    ConstrainedZonotope,
}

impl Shape {
    /// The lower-case name: `"box"`, `"parallelotope"`, `"zonotope"` or
    /// `"constrained_zonotope"`.
    pub fn name(self) -> &'static str {
        match self {
            Shape::Box => "box",
            Shape::Parallelotope => "parallelotope",
            Shape::Zonotope => "zonotope",
            Shape::ConstrainedZonotope => "constrained_zonotope",
        }
    }

    /// The error a method returns for a shape it does not support: [`Error::Invalid`] naming
    /// the method (`what`) and the shape.
    pub fn unsupported(self, what: &str) -> Error {
        Error::Invalid(format!("{what} does not support the {} shape", self.name()))
    }
}

impl fmt::Display for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Shape {
    type Err = Error;

    /// Parse `"box"`, `"parallelotope"` (or its planar name `"parallelogram"`), `"zonotope"`
    /// or `"constrained_zonotope"`.
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "box" => Ok(Shape::Box),
            "parallelotope" | "parallelogram" => Ok(Shape::Parallelotope),
            "zonotope" => Ok(Shape::Zonotope),
            "constrained_zonotope" => Ok(Shape::ConstrainedZonotope),
            other => Err(Error::Invalid(format!(
                "shape must be 'box', 'parallelotope', 'zonotope' or 'constrained_zonotope', \
                 got {other:?}"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for s in [
            Shape::Box,
            Shape::Parallelotope,
            Shape::Zonotope,
            Shape::ConstrainedZonotope,
        ] {
            assert_eq!(s.name().parse::<Shape>().unwrap(), s);
            assert_eq!(s.to_string(), s.name());
        }
        assert_eq!(
            "parallelogram".parse::<Shape>().unwrap(),
            Shape::Parallelotope
        );
        assert!(matches!("ball".parse::<Shape>(), Err(Error::Invalid(m)) if m.contains("ball")));
    }

    #[test]
    fn unsupported_names_the_shape() {
        let e = Shape::Zonotope.unsupported("LinearSetFilter");
        assert_eq!(
            e,
            Error::Invalid("LinearSetFilter does not support the zonotope shape".into())
        );
    }
}
