//! Joint position-heading contraction of [`PoseSlam`] on a grid of cells.
//!
//! The decomposed update (heading, then robot, then landmarks, each against the whole of the
//! other sets) loses the coupling of position and heading: the heading allowed by a bearing
//! is that of *some* position of the set, and the position allowed by a range-bearing
//! measurement that of *some* heading of the interval. The cell phase splits the bounding box
//! of the position set into `CELLS x CELLS` cells `C` and, per cell: the heading `h_C` allowed
//! by all but [`TOLERATED`] of the bearings, each computed from `C` alone (SPEC 4 (3.32) with
//! the landmark a set, [`bearing_heading`]; q-relaxed, [`relaxed_hull`]); the box of `C`
//! allowed by all but [`TOLERATED`] of the measurements with the absolute bearing
//! `b + h_C ± eps_b` ([`contract_pair`], per axis); `h_C` again from the contracted cell. A
//! cell left empty cannot hold the robot. The new position set is `P ∩ hull(surviving
//! cells)`, the new heading `h ∩ hull(h_C)`.
//!
//! Sound whenever at most [`TOLERATED`] measurements of the step break their bounds: the true
//! pose `(p, theta)` lies in one cell `C`, every constraint of a measurement within its bounds
//! holds the truth given `C`, so the cell survives with the truth inside. No cell surviving
//! proves the step inconsistent (as an empty relaxed intersection does). Only measurements of
//! landmarks bounded before the step take part (a first sighting constrains nothing), and
//! only steps with at least 2 of them (with one, the tolerance leaves nothing); the landmark
//! sets are not contracted here (a tolerated outlier could be any of the step's
//! measurements), they gain from the smaller robot set and heading in the next pass.
//! Cost: O(CELLS^2 k log k) per call for k measurements.

use nalgebra::Vector2;

use super::contract::{box_from_bounds, contract_pair, difference_box};
use super::engine::RangeBearingScan;
use super::heading::{bearing_heading, HeadingInterval};
use super::pose_records::CellOutcome;
use super::pose_slam::{PoseSet, PoseSlam};
use super::relaxed::{relaxed_hull, Relaxed};
use crate::{Box2, Error, Result};

/// Cells per axis of the grid.
pub const CELLS: usize = 8;

/// Measurements per step that may break their bounds without losing the truth: each cell
/// keeps what all but this many of the measurements allow (q-relaxed, [`relaxed_hull`]).
pub const TOLERATED: usize = 1;

/// The heading of cell `c` allowed by all but `q` of the bearings (q-relaxed intersection of
/// their constraints from `c`, [`relaxed_hull`]), within `h`; `None` when empty.
fn cell_heading_relaxed(
    z: &RangeBearingScan<'_>,
    lbox: &[Option<Box2>],
    c: &Box2,
    h: HeadingInterval,
    q: usize,
    cand: &mut Vec<Option<(f64, f64)>>,
    events: &mut Vec<(f64, i8)>,
) -> Option<HeadingInterval> {
    cand.clear();
    for (j, l) in lbox.iter().enumerate() {
        let Some(l) = l else { continue };
        let d = difference_box(c, l);
        let pts = PoseSet::corners(&d);
        let mag = c.lower().abs().max()
            + c.upper().abs().max()
            + l.lower().abs().max()
            + l.upper().abs().max();
        cand.push(
            match bearing_heading(&pts, mag, z.bearings[j], z.eps_bearing[j]) {
                Some((lo, hi)) => h.intersect_circular(lo, hi).map(|r| (r.lower(), r.upper())),
                None => Some((h.lower(), h.upper())),
            },
        );
    }
    let n = cand.len();
    match relaxed_hull(cand.iter().flatten().copied(), n, q, events) {
        Relaxed::Unconstrained => Some(h),
        Relaxed::Empty => None,
        Relaxed::Hull(lo, hi) => h.intersect(&HeadingInterval::from_bounds_unchecked(lo, hi)),
    }
}

impl<S: PoseSet> PoseSlam<S> {
    /// The cell phase (module documentation) on the position set `p` and heading `h`, with
    /// the measurements not flagged of landmarks bounded before the step. Skipped with fewer
    /// than 2 such measurements.
    pub(super) fn cell_phase(
        &mut self,
        z: &RangeBearingScan<'_>,
        p: &S,
        h: &HeadingInterval,
    ) -> Result<CellOutcome> {
        let k = z.len();
        let map = &self.map;
        let sc = &mut self.scratch;
        let cs = &mut sc.cells;
        cs.lbox.clear();
        let mut used = 0usize;
        for j in 0..k {
            let l = if sc.flags[j].is_none() && map.get(z.ids[j]).is_some() {
                sc.work[sc.widx[j] as usize].as_ref()
            } else {
                None
            };
            let b = l.map(|l| l.bounding_box());
            used += usize::from(b.is_some());
            cs.lbox.push(b);
        }
        let pbox = p.bounding_box();
        if used < 2 || pbox.half_widths() == &Vector2::zeros() {
            return Ok(CellOutcome::Skipped);
        }
        let (plo, phi) = (pbox.lower(), pbox.upper());
        let edge = |i: usize, axis: usize| -> f64 {
            if i == 0 {
                plo[axis]
            } else if i == CELLS {
                phi[axis]
            } else {
                plo[axis] + (phi[axis] - plo[axis]) * (i as f64 / CELLS as f64)
            }
        };
        let mut box_lo = Vector2::repeat(f64::INFINITY);
        let mut box_hi = Vector2::repeat(f64::NEG_INFINITY);
        let (mut h_lo, mut h_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for ix in 0..CELLS {
            'cell: for iy in 0..CELLS {
                let mut c = box_from_bounds(
                    Vector2::new(edge(ix, 0), edge(iy, 1)),
                    Vector2::new(edge(ix + 1, 0), edge(iy + 1, 1)),
                );
                let Some(hc) = cell_heading_relaxed(
                    z,
                    &cs.lbox,
                    &c,
                    *h,
                    TOLERATED,
                    &mut sc.heading_cand,
                    &mut sc.events,
                ) else {
                    continue;
                };
                sc.box_cand.clear();
                for j in 0..k {
                    let Some(l) = &cs.lbox[j] else { continue };
                    let s = super::pose_update::absolute_sector(&hc, z, j)?;
                    sc.box_cand.push(match contract_pair(&c, l, &s) {
                        Ok((pc, _)) => Some(pc),
                        Err(Error::Empty { .. }) => None,
                        Err(e) => return Err(e),
                    });
                }
                let n = sc.box_cand.len();
                let (mut lo, mut hi) = (c.lower(), c.upper());
                for axis in 0..2 {
                    let cand = sc
                        .box_cand
                        .iter()
                        .flatten()
                        .map(|b| (b.lower()[axis], b.upper()[axis]));
                    match relaxed_hull(cand, n, TOLERATED, &mut sc.events) {
                        Relaxed::Unconstrained => {}
                        Relaxed::Empty => continue 'cell,
                        Relaxed::Hull(a, b) => {
                            lo[axis] = lo[axis].max(a);
                            hi[axis] = hi[axis].min(b);
                            if lo[axis] > hi[axis] {
                                continue 'cell;
                            }
                        }
                    }
                }
                c = box_from_bounds(lo, hi);
                let Some(hc) = cell_heading_relaxed(
                    z,
                    &cs.lbox,
                    &c,
                    hc,
                    TOLERATED,
                    &mut sc.heading_cand,
                    &mut sc.events,
                ) else {
                    continue;
                };
                box_lo = box_lo.inf(&c.lower());
                box_hi = box_hi.sup(&c.upper());
                h_lo = h_lo.min(hc.lower());
                h_hi = h_hi.max(hc.upper());
            }
        }
        if box_lo.x > box_hi.x {
            return Ok(CellOutcome::Inconsistent);
        }
        let heading = h
            .intersect(&HeadingInterval::from_bounds_unchecked(h_lo, h_hi))
            .unwrap_or(*h);
        Ok(CellOutcome::Contracted(
            box_from_bounds(box_lo, box_hi),
            heading,
        ))
    }
}
