//! Joint position-heading contraction of [`PoseSlam`] on a grid of cells (issue 10).
//!
//! The decomposed update (heading, then robot, then landmarks, each against the whole of the
//! other sets) loses the coupling of position and heading: the heading allowed by a bearing
//! is that of *some* position of the set, and the position allowed by a range-bearing
//! measurement that of *some* heading of the interval. The cell phase splits the bounding box
//! of the position set into `CELLS x CELLS` cells `C` and, per cell, intersects the heading
//! constraints of every bearing computed from `C` alone (SPEC 4 (3.32) with the landmark a
//! set, [`bearing_heading`]) into `h_C`, then contracts `C` by every measurement with the
//! absolute bearing `b + h_C ± eps_b` ([`contract_pair`]), then recomputes `h_C` from the
//! contracted cell. A cell that becomes empty cannot hold the robot. The new position set is
//! `P ∩ hull(surviving cells)`, the new heading the circular hull of their `h_C`, and each
//! landmark seen gets `L ∩ hull over the cells of L ∩ (C + hull(Q_C))` (the landmark box of
//! the contraction in the cell). Sound: the true pose `(p, theta)` lies in one cell `C` with
//! `theta` in `h_C` (every constraint is a superset of the feasible set given `C`), so that
//! cell survives with the true values inside. No cell surviving proves the step inconsistent
//! (as an empty relaxed intersection does). Cost: O(CELLS^2 k) per call for k measurements.
//!
//! Heading semantics: the direction (mod 2 pi) of the true heading is in the interval
//! ([`HeadingInterval::contains_direction`]); the circular hull picks the representative
//! nearest the first surviving cell's.

use nalgebra::Vector2;

use super::contract::{box_from_bounds, contract_pair, difference_box};
use super::engine::RangeBearingScan;
use super::heading::{bearing_heading, HeadingInterval};
use super::pose_slam::{PoseSet, PoseSlam};
use crate::{Box2, Error, Result};

use std::f64::consts::{PI, TAU};

/// Cells per axis of the grid.
pub const CELLS: usize = 8;

/// The outcome of [`PoseSlam::cell_phase`].
pub(super) enum CellOutcome {
    /// The contracted position box and heading (to be intersected into the sets).
    Contracted(Box2, HeadingInterval),
    /// Nothing to contract (no measurement of a bounded landmark, or a point set).
    Skipped,
    /// No cell is consistent with the measurements.
    Inconsistent,
}

/// The per-cell working memory (grown once, then reused).
#[derive(Debug, Clone, Default)]
pub(super) struct CellScratch {
    /// Per measurement: its landmark's bounding box (`None`: not used).
    pub lbox: Vec<Option<Box2>>,
    /// Per measurement: the landmark box of the contraction in the current cell.
    pub cell_lb: Vec<Option<Box2>>,
    /// Per working landmark: hull over the surviving cells of its box, `(lo, hi)`.
    pub hull: Vec<Option<(Vector2<f64>, Vector2<f64>)>>,
    /// Per working landmark: its box in the current cell (intersection over its measurements).
    pub in_cell: Vec<Option<Box2>>,
}

/// The heading of cell `c`: `h` intersected (direction semantics) with every bearing's
/// constraint from `c`; `None` when empty.
fn cell_heading(
    z: &RangeBearingScan<'_>,
    lbox: &[Option<Box2>],
    c: &Box2,
    mut h: HeadingInterval,
) -> Option<HeadingInterval> {
    for (j, l) in lbox.iter().enumerate() {
        let Some(l) = l else { continue };
        let d = difference_box(c, l);
        let pts = PoseSet::corners(&d);
        let mag = c.lower().abs().max()
            + c.upper().abs().max()
            + l.lower().abs().max()
            + l.upper().abs().max();
        if let Some((lo, hi)) = bearing_heading(&pts, mag, z.bearings[j], z.eps_bearing[j]) {
            h = h.intersect_direction(lo, hi)?;
        }
    }
    Some(h)
}

/// `(lo, hi)` of `h` shifted by the multiple of 2 pi bringing its centre within pi of `r`.
fn near(h: &HeadingInterval, r: f64) -> (f64, f64) {
    let k = ((r - h.center()) / TAU).round();
    let s = TAU * k;
    let e = crate::rounding::gamma(4) * s.abs();
    (
        super::contract::down(h.lower() + s) - e,
        super::contract::up(h.upper() + s) + e,
    )
}

impl<S: PoseSet> PoseSlam<S> {
    /// The cell phase (module documentation) on the position set `p` and heading `h`, with
    /// the measurements not flagged and their working landmark sets; landmark contractions
    /// are written into the working sets.
    pub(super) fn cell_phase(
        &mut self,
        z: &RangeBearingScan<'_>,
        p: &S,
        h: &HeadingInterval,
    ) -> Result<CellOutcome> {
        let k = z.len();
        let sc = &mut self.scratch;
        let cs = &mut sc.cells;
        cs.lbox.clear();
        cs.cell_lb.clear();
        cs.cell_lb.resize(k, None);
        cs.hull.clear();
        cs.hull.resize(sc.work.len(), None);
        cs.in_cell.clear();
        cs.in_cell.resize(sc.work.len(), None);
        let mut used = 0usize;
        for j in 0..k {
            let l = if sc.flags[j].is_none() {
                sc.work[sc.widx[j] as usize].as_ref()
            } else {
                None
            };
            let b = l.map(|l| l.bounding_box());
            used += usize::from(b.is_some());
            cs.lbox.push(b);
        }
        let pbox = p.bounding_box();
        if used == 0 || pbox.half_widths() == &Vector2::zeros() {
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
        let mut reference: Option<f64> = None;
        let (mut h_lo, mut h_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for ix in 0..CELLS {
            'cell: for iy in 0..CELLS {
                let mut c = box_from_bounds(
                    Vector2::new(edge(ix, 0), edge(iy, 1)),
                    Vector2::new(edge(ix + 1, 0), edge(iy + 1, 1)),
                );
                let Some(mut hc) = cell_heading(z, &cs.lbox, &c, *h) else {
                    continue;
                };
                for j in 0..k {
                    let Some(l) = &cs.lbox[j] else { continue };
                    let s = super::pose_update::absolute_sector(
                        &hc,
                        z.ranges[j],
                        z.eps_range[j],
                        z.bearings[j],
                        z.eps_bearing[j],
                    )?;
                    match contract_pair(&c, l, &s) {
                        Ok((pc, lc)) => {
                            c = pc;
                            cs.cell_lb[j] = Some(lc);
                        }
                        Err(Error::Empty { .. }) => continue 'cell,
                        Err(e) => return Err(e),
                    }
                }
                let Some(h2) = cell_heading(z, &cs.lbox, &c, hc) else {
                    continue;
                };
                hc = h2;
                // The landmark boxes of the cell: per landmark, the intersection over its
                // measurements (each holds the landmark whenever the robot is in the cell).
                for w in cs.in_cell.iter_mut() {
                    *w = None;
                }
                for j in 0..k {
                    let Some(lc) = cs.cell_lb[j].clone() else { continue };
                    let w = sc.widx[j] as usize;
                    cs.in_cell[w] = match cs.in_cell[w].take() {
                        None => Some(lc),
                        Some(prev) => match prev.intersect(&lc) {
                            Ok(b) => Some(b),
                            Err(Error::Empty { .. }) => continue 'cell,
                            Err(e) => return Err(e),
                        },
                    };
                }
                for (w, b) in cs.in_cell.iter().enumerate() {
                    if let Some(b) = b {
                        let (lo, hi) = (b.lower(), b.upper());
                        cs.hull[w] = Some(match cs.hull[w] {
                            None => (lo, hi),
                            Some((a, bb)) => (a.inf(&lo), bb.sup(&hi)),
                        });
                    }
                }
                box_lo = box_lo.inf(&c.lower());
                box_hi = box_hi.sup(&c.upper());
                if hc.width() >= TAU {
                    h_lo = f64::NEG_INFINITY;
                } else {
                    let r = *reference.get_or_insert(hc.center());
                    let (a, b) = near(&hc, r);
                    h_lo = h_lo.min(a);
                    h_hi = h_hi.max(b);
                }
            }
        }
        if box_lo.x > box_hi.x {
            return Ok(CellOutcome::Inconsistent);
        }
        for (w, hull) in cs.hull.iter().enumerate() {
            let (Some((lo, hi)), Some(l)) = (hull, sc.work[w].as_mut()) else {
                continue;
            };
            match l.intersect_in_place(&S::from_box(&box_from_bounds(*lo, *hi))) {
                Ok(()) | Err(Error::Empty { .. }) => {}
                Err(e) => return Err(e),
            }
        }
        let heading = if h_lo.is_finite() && h_hi - h_lo < h.width().min(TAU - PI * 1e-9) {
            HeadingInterval::from_bounds_unchecked(h_lo, h_hi)
        } else {
            *h
        };
        Ok(CellOutcome::Contracted(
            box_from_bounds(box_lo, box_hi),
            heading,
        ))
    }
}
