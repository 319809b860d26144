//! The planar set classes SM-SLAM runs on, behind one trait: boxes (Table 4.1) and
//! parallelograms (Table 4.2). Every operation is on the stack (no allocation).

use nalgebra::{Matrix2, Vector2};

use crate::{AnnularSector, Box2, Parallelogram, Result, Shape};

mod sealed {
    pub trait Sealed {}
    impl Sealed for crate::Box2 {}
    impl Sealed for crate::Parallelogram {}
}

/// A planar set class of SM-SLAM: [`Box2`] (Table 4.1) or [`Parallelogram`] (Table 4.2).
///
/// Every method returns a set containing the exact result of the operation (outward rounding
/// included); none allocates. The trait is sealed: the SLAM engine's guarantees rest on these
/// two implementations.
pub trait SlamSet:
    Clone + std::fmt::Debug + PartialEq + Send + Sync + 'static + sealed::Sealed
{
    /// Which class this is.
    const SHAPE: Shape;
    /// Number of floats of one set in a checkpoint row ([`SlamSet::write_row`]).
    const STRIDE: usize;
    /// What a measurement's sector is turned into once per update ([`SlamSet::prepare`]):
    /// `B{M_L}` for boxes, the exact support data of `M_L` for parallelograms.
    type Offset: Clone + std::fmt::Debug + Send + Sync + 'static;

    /// The per-measurement data of the sector `s` used by [`SlamSet::intersect_sum`] and
    /// [`SlamSet::enclose_sum`].
    fn prepare(s: &AnnularSector) -> Self::Offset;
    /// [`SlamSet::prepare`] with `half = s.half_angle().sin_cos()` given (the measurements of
    /// a scan usually share their bearing bound, [`super::Slam::update`] reuses it): the same
    /// guarantee with one `sin_cos` per measurement (the ray directions by the angle-sum
    /// formulas, their rounding inside the sector's margin), equal to `prepare` up to ulps.
    fn prepare_with(s: &AnnularSector, half: (f64, f64)) -> Self::Offset;

    /// The degenerate set holding the single point `p` (e.g. the robot start, SPEC 5.3).
    fn point(p: &Vector2<f64>) -> Result<Self>;
    /// The set class's enclosure of a box (exact for both classes).
    fn from_box(b: &Box2) -> Self;
    /// The set class's enclosure of a parallelogram (a box takes its Lemma 6.1 bounding box).
    fn from_parallelogram(p: &Parallelogram) -> Self;
    /// `R{self + B}` for a box `B` (Proposition 2.1 / Theorem 3.1).
    fn add_box(&self, b: &Box2) -> Result<Self>;
    /// `R{self + P}` for a parallelogram `P` (box: `self + B{P}`; parallelogram: Theorem 3.1).
    fn add_parallelogram(&self, p: &Parallelogram) -> Result<Self>;
    /// `R{M_L}`: Proposition 4.2 (boxes, exact) or Proposition 4.3 (parallelograms).
    fn landmark_offset(s: &AnnularSector) -> Self;
    /// `R{M_L}` from the prepared data of `M_L` (the same set as [`SlamSet::landmark_offset`]
    /// of its sector; used by Table 4.2 taken literally).
    fn offset_set(offset: &Self::Offset) -> Self;
    /// `-self` (exact: `M_R = -M_L`, (4.20)).
    fn reflected(&self) -> Self;
    /// `R{self + other}`: exact for boxes, Theorem 3.1 for parallelograms.
    fn sum(&self, other: &Self) -> Result<Self>;
    /// `self <- R{self ∩ other}` (exact for boxes; two strips by Theorem 2.6 for
    /// parallelograms). An empty intersection gives [`crate::Error::Empty`] and leaves `self`
    /// unchanged.
    fn intersect_in_place(&mut self, other: &Self) -> Result<()>;
    /// `self <- R{self ∩ (base + M)}` with `M = M_L` (`robot_side` false: a landmark
    /// constrained by the robot, (4.23)) or `M = M_R = -M_L` (`robot_side` true: the robot
    /// constrained by a landmark, (4.19)); `offset` is [`SlamSet::prepare`] of `M_L`. Boxes:
    /// the exact box intersection with `base + B{M}` (Table 4.1). Parallelograms: Theorem 2.6
    /// with strips that contain `base + M` exactly (see `parallelotope_slam`). An empty
    /// intersection gives [`crate::Error::Empty`] and leaves `self` unchanged.
    fn intersect_sum(&mut self, base: &Self, offset: &Self::Offset, robot_side: bool)
        -> Result<()>;
    /// `R{base + M_L}` (the first sighting of a landmark, SPEC 5.3).
    fn enclose_sum(base: &Self, offset: &Self::Offset) -> Result<Self>;
    /// Area (SPEC 0: `4 b_x b_y` or `4 |det T|`).
    fn area(&self) -> f64;
    /// The minimum box containing the set (Lemma 6.1 for parallelograms).
    fn bounding_box(&self) -> Box2;
    /// The center (the nominal estimate).
    fn center(&self) -> Vector2<f64>;
    /// The generator matrix: the set is `center + generators [-1, 1]^2` (`diag(b)` for a box,
    /// `T` for a parallelogram).
    fn generators(&self) -> Matrix2<f64>;
    /// Whether `p` belongs to the set (up to a few ulps).
    fn contains_point(&self, p: &Vector2<f64>) -> bool;
    /// The set as [`SlamSet::STRIDE`] floats (checkpointing; restores bit for bit).
    fn write_row(&self, out: &mut [f64]);
    /// The set saved by [`SlamSet::write_row`] (validated: lengths, finiteness, signs).
    fn read_row(row: &[f64]) -> Result<Self>;
}
