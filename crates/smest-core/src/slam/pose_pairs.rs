//! The position-free heading of two landmarks seen in the same step (`PoseSlamOptions::pairs`,
//! [`pair_heading`]): a pass of [`PoseSlam`]'s heading phase (q = 0).

use nalgebra::Vector2;

use super::contract::difference_box;
use super::engine::RangeBearingScan;
use super::heading::{pair_heading, HeadingInterval};
use super::pose_records::RecoveryReason;
use super::pose_slam::{PoseSet, PoseSlam};
use super::pose_update::Stop;
use crate::Shape;
use crate::{AnnularSector, Box2, Result};

/// How many later measurements of the step each measurement is paired with.
pub(super) const PAIR_PARTNERS: usize = 3;

/// The heading constraint of measurements `j1`, `j2` of `z` to the landmark sets `l1`, `l2`
/// ([`pair_heading`]): the world offsets are the vertex differences of the two sets (4 corners
/// of the difference box for boxes, 16 for parallelograms), the robot-frame offsets the 16
/// vertex differences of the two sectors' rectangles (Proposition 4.3; `landmark_offset_parallelogram`).
fn pair_constraint<S: PoseSet>(
    l1: &S,
    l2: &S,
    z: &RangeBearingScan<'_>,
    j1: usize,
    j2: usize,
) -> Result<Option<(f64, f64)>> {
    let mut world = [Vector2::zeros(); 16];
    let nw = if S::SHAPE == Shape::Box {
        let d = difference_box(&l1.bounding_box(), &l2.bounding_box());
        world[..4].copy_from_slice(&PoseSet::corners(&d));
        4
    } else {
        vertex_differences(&l1.corners(), &l2.corners(), &mut world);
        16
    };
    let sector = |j: usize| {
        AnnularSector::new(z.ranges[j], z.eps_range[j], z.bearings[j], z.eps_bearing[j])
            .map(|s| s.landmark_offset_parallelogram())
    };
    let (m1, m2) = (sector(j1)?, sector(j2)?);
    let mut body = [Vector2::zeros(); 16];
    vertex_differences(&m1.corners(), &m2.corners(), &mut body);
    let mag = |a: &Box2, b: &Box2| {
        a.lower().abs().max()
            + a.upper().abs().max()
            + b.lower().abs().max()
            + b.upper().abs().max()
    };
    let wm = mag(&l1.bounding_box(), &l2.bounding_box());
    let bm = mag(&m1.bounding_box(), &m2.bounding_box());
    Ok(pair_heading(&world[..nw], wm, &body, bm))
}

/// `out[4 a + c] = b[a] - a_[c]`: the 16 vertex differences `B - A` of two quadrilaterals.
fn vertex_differences(a: &[Vector2<f64>; 4], b: &[Vector2<f64>; 4], out: &mut [Vector2<f64>; 16]) {
    for (i, bv) in b.iter().enumerate() {
        for (c, av) in a.iter().enumerate() {
            out[4 * i + c] = bv - av;
        }
    }
}

impl<S: PoseSet> PoseSlam<S> {
    /// The heading from pairs of landmarks seen in the step ([`pair_heading`], position-free):
    /// each usable measurement with the next [`PAIR_PARTNERS`] ones, so O(k). q = 0 only. A pair
    /// whose constraint misses the heading proves that one of its two measurements (or a
    /// landmark set) is wrong without saying which: strict policy, inconsistency; reject policy,
    /// the pair is skipped (nothing flagged; the single-measurement phases judge each).
    pub(super) fn pair_phase(
        &mut self,
        z: &RangeBearingScan<'_>,
        mut h: HeadingInterval,
    ) -> std::result::Result<HeadingInterval, Stop> {
        let strict = self.strict();
        let sc = &self.scratch;
        for j in 0..z.len() {
            let Some(l1) = sc.usable_landmark(j) else {
                continue;
            };
            let mut partners = 0;
            for j2 in j + 1..z.len() {
                if partners == PAIR_PARTNERS {
                    break;
                }
                if sc.widx[j2] == sc.widx[j] {
                    continue;
                }
                let Some(l2) = sc.usable_landmark(j2) else {
                    continue;
                };
                partners += 1;
                let Some((lo, hi)) = pair_constraint(l1, l2, z, j, j2)? else {
                    continue;
                };
                match h.intersect_direction(lo, hi) {
                    Some(h2) => h = h2,
                    None if strict => {
                        return Err(Stop::Inconsistent(RecoveryReason::Heading, Some(j2)))
                    }
                    None => {}
                }
            }
        }
        Ok(h)
    }
}
