//! Box SM-SLAM (SPEC 5.1, Table 4.1): the set operations on [`Box2`].
//!
//! 1. `B_p(k|k-1) = B_p(k-1|k-1) + u + B(0, |G| eps_w)` (Proposition 2.1).
//! 2. `B_CRi = B_li + B{M_R^i}` (Propositions 4.1, 4.2); `B_p(k|k) = B_p(k|k-1) ∩ (∩_i B_CRi)`.
//! 3. `B_Cli = B_p(k|k) + B{M_L^i}`; `B_li(k|k) = B_li(k|k-1) ∩ B_Cli`.
//!
//! Every operation is exact for boxes (sums and intersections of boxes are boxes, and
//! Proposition 4.2 is the exact minimum box of the sector), up to outward rounding.

use nalgebra::{Matrix2, Vector2};

use super::set::SlamSet;
use crate::{AnnularSector, Box2, Error, Parallelogram, Result, Shape};

/// Box SM-SLAM (Table 4.1).
pub type BoxSlam = super::Slam<Box2>;

impl SlamSet for Box2 {
    const SHAPE: Shape = Shape::Box;
    const STRIDE: usize = 4;
    type Offset = Box2;

    fn prepare(s: &AnnularSector) -> Box2 {
        s.landmark_offset_box()
    }

    fn prepare_with(s: &AnnularSector, half: (f64, f64)) -> Box2 {
        s.landmark_offset_box_with(half)
    }

    fn point(p: &Vector2<f64>) -> Result<Self> {
        Box2::point(*p)
    }

    fn from_box(b: &Box2) -> Self {
        b.clone()
    }

    fn from_parallelogram(p: &Parallelogram) -> Self {
        p.bounding_box()
    }

    fn add_box(&self, b: &Box2) -> Result<Self> {
        self.minkowski_sum(b)
    }

    fn add_parallelogram(&self, p: &Parallelogram) -> Result<Self> {
        // B{B + P} = B + B{P} (SPEC 1.5): exact.
        self.minkowski_sum(&p.bounding_box())
    }

    fn landmark_offset(s: &AnnularSector) -> Self {
        s.landmark_offset_box()
    }

    fn offset_set(offset: &Box2) -> Self {
        offset.clone()
    }

    fn reflected(&self) -> Self {
        Box2::from_parts(-self.center(), *self.half_widths())
    }

    fn sum(&self, other: &Self) -> Result<Self> {
        self.minkowski_sum(other)
    }

    fn intersect_in_place(&mut self, other: &Self) -> Result<()> {
        *self = self.intersect(other)?;
        Ok(())
    }

    fn intersect_sum(&mut self, base: &Self, offset: &Box2, robot_side: bool) -> Result<()> {
        // self ∩ (base + M), M = B{M_L} or its reflection: one fused pass.
        self.intersect_shifted_sum(base, offset, robot_side)
    }

    fn enclose_sum(base: &Self, offset: &Box2) -> Result<Self> {
        base.sum(offset)
    }

    fn area(&self) -> f64 {
        self.volume()
    }

    fn bounding_box(&self) -> Box2 {
        self.clone()
    }

    fn center(&self) -> Vector2<f64> {
        *self.center()
    }

    fn generators(&self) -> Matrix2<f64> {
        Matrix2::from_diagonal(self.half_widths())
    }

    fn contains_point(&self, p: &Vector2<f64>) -> bool {
        self.contains(p)
    }

    fn write_row(&self, out: &mut [f64]) {
        out[0] = self.center()[0];
        out[1] = self.center()[1];
        out[2] = self.half_widths()[0];
        out[3] = self.half_widths()[1];
    }

    fn read_row(row: &[f64]) -> Result<Self> {
        row_length::<Self>(row, "box checkpoint row")?;
        Box2::from_center(Vector2::new(row[0], row[1]), Vector2::new(row[2], row[3]))
    }
}

/// Checks that a checkpoint row holds exactly one set of class `S` ([`SlamSet::STRIDE`] floats).
pub(super) fn row_length<S: SlamSet>(row: &[f64], what: &'static str) -> Result<()> {
    if row.len() == S::STRIDE {
        Ok(())
    } else {
        Err(Error::Dimension {
            what,
            expected: format!("length {}", S::STRIDE),
            got: format!("length {}", row.len()),
        })
    }
}
