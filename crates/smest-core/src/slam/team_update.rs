//! The measurement update of [`TeamPoseSlam`]: robot sightings, links, and each observer's
//! landmark measurements on the shared map.
//!
//! Rules, per batch (sightings first, in batch order; then the landmark measurements of each
//! observer, robots in index order):
//! - A measurement with `range + eps_range < 0` is impossible: flagged `Range` (strict: an
//!   error).
//! - **Sighting, both robots known**: (1) the observer's heading correction from the bearing to
//!   the target's set (the headings `directions(P_t - P_o) - b ± eps_b`, as a landmark bearing
//!   in `pose_update`); (2) the exact contraction of `slam::contract` with the absolute sector
//!   (`b + heading_o ± (eps_b + half-width)`), which is symmetric in its two sets: both the
//!   observer's and the target's positions shrink. A measurement whose heading constraint
//!   misses the heading interval is flagged `Heading`, one that empties the pair `Robot`
//!   (strict: an error); a flagged sighting changes nothing.
//! - **Link by a sighting**: a known observer sighting an unknown robot gives the target the
//!   set `P_o + hull(S)` (the first sighting of a landmark, SPEC 5.3, with the observer's
//!   absolute sector); an unknown observer sighting a known robot gets `P_t + B(0, r + eps_r)`
//!   (its heading is unknown, so only the range constrains it: the corona of the range, whose
//!   bounding box is exact). Either way the linked robot's heading is `[-pi, pi]` (every
//!   direction) until its own bearings bound it: [`PoseSlam`]'s heading correction replaces
//!   a heading of width `>= 2 pi` by the bearing's constraint. Recorded as a [`TeamLink`].
//! - **Link by a landmark**: an unknown observer whose batch holds a measurement of a bounded
//!   landmark gets `L + B(0, r + eps_r)` from the first such measurement (heading `[-pi, pi]`),
//!   then the batch is used as below.
//! - **Landmark measurements of a known observer**: [`PoseSlam::update`] of that robot with
//!   the shared map's sets of the landmarks it measures swapped in and the results swapped
//!   back (O(measurements), no copy of the map); every rule of `pose_update` (rejection,
//!   q-relaxed intersection, recovery) applies per observer and batch. Its flags and recoveries
//!   are copied to the team's records with the batch index of the measurement.
//! - A measurement whose observer stays unknown and whose target is unbounded is not used
//!   (counted by [`TeamPoseSlam::unlinked`]).

use std::f64::consts::PI;

use super::engine::RangeBearingScan;
use super::pose_records::{OutlierPolicy, PoseOutlierStage};
use super::pose_slam::{contract_into, PoseSet};
use super::pose_update::{absolute_sector, bearing_constraint};
use super::team_pose::{
    unknown_heading, LinkKind, TeamLink, TeamPoseOutlier, TeamPoseSlam, TeamRecovery, TeamScan,
};
use crate::{AnnularSector, Error, Result};

fn is_empty(e: &Error) -> bool {
    matches!(e, Error::Empty { .. })
}

impl<S: PoseSet> TeamPoseSlam<S> {
    pub(super) fn update_validated(&mut self, z: &TeamScan<'_>) -> Result<usize> {
        let before = self.outliers.len();
        let n = self.n_robots();
        for j in 0..z.len() {
            if z.target(j) < n {
                self.sighting(z, j)?;
            }
        }
        for o in 0..n {
            self.observer_landmarks(z, o)?;
        }
        self.updates += 1;
        Ok(self.outliers.len() - before)
    }

    /// Flags measurement `j` (reject policy) or fails (strict).
    fn flag(&mut self, z: &TeamScan<'_>, j: usize, stage: PoseOutlierStage) -> Result<()> {
        if self.options.outliers == OutlierPolicy::Strict {
            return Err(Error::Empty {
                measurement: Some(j),
                step: None,
            });
        }
        self.outliers.push(TeamPoseOutlier {
            step: self.updates,
            measurement: j,
            observer: z.observers[j],
            target: z.target(j),
            stage,
        });
        Ok(())
    }

    fn link(&mut self, robot: usize, position: S, kind: LinkKind, via: usize, j: usize) {
        self.robots[robot].set_pose(position, unknown_heading());
        self.known[robot] = true;
        self.links.push(TeamLink {
            step: self.updates,
            robot,
            kind,
            via,
            measurement: j,
        });
    }

    /// The range corona `{q : |q| in [r - eps, r + eps]}` of measurement `j` (any bearing).
    fn corona(z: &TeamScan<'_>, j: usize) -> Result<AnnularSector> {
        AnnularSector::new(
            z.measurements.ranges[j],
            z.measurements.eps_range[j],
            0.0,
            PI,
        )
    }

    /// A robot sighting (module documentation).
    fn sighting(&mut self, z: &TeamScan<'_>, j: usize) -> Result<()> {
        let (o, t) = (z.observers[j], z.target(j));
        if z.measurements.ranges[j] + z.measurements.eps_range[j] < 0.0 {
            return self.flag(z, j, PoseOutlierStage::Range);
        }
        let scan = z.measurements;
        match (self.known[o], self.known[t]) {
            (false, false) => {
                self.unlinked += 1;
                Ok(())
            }
            (true, false) => {
                let s = absolute_sector(&self.robots[o].heading(), &scan, j)?;
                let p = S::enclose_sum(self.robots[o].position(), &S::prepare(&s))?;
                self.link(t, p, LinkKind::Sighted, o, j);
                Ok(())
            }
            (false, true) => {
                let c = Self::corona(z, j)?;
                let p = S::enclose_sum(self.robots[t].position(), &S::prepare(&c))?;
                self.link(o, p, LinkKind::Sighting, t, j);
                Ok(())
            }
            (true, true) => self.sighting_known(z, &scan, j, o, t),
        }
    }

    fn sighting_known(
        &mut self,
        z: &TeamScan<'_>,
        scan: &RangeBearingScan<'_>,
        j: usize,
        o: usize,
        t: usize,
    ) -> Result<()> {
        let po = self.robots[o].position().clone();
        let pt = self.robots[t].position().clone();
        let mut h = self.robots[o].heading();
        if h.width() > 0.0 {
            let pbox = po.bounding_box();
            if let Some((lo, hi)) = bearing_constraint(
                &po.corners(),
                &pbox,
                &pt,
                z.measurements.bearings[j],
                z.measurements.eps_bearing[j],
            ) {
                match h.intersect_direction(lo, hi) {
                    Some(h2) => h = h2,
                    None => return self.flag(z, j, PoseOutlierStage::Heading),
                }
            }
        }
        let s = absolute_sector(&h, scan, j)?;
        let mut po2 = po.clone();
        let mut pt2 = pt.clone();
        let r = contract_into(&mut po2, &po, &pt, &s, true)
            .and_then(|_| contract_into(&mut pt2, &po, &pt, &s, false));
        match r {
            Ok(()) => {
                let ht = self.robots[t].heading();
                self.robots[o].set_pose(po2, h);
                self.robots[t].set_pose(pt2, ht);
                Ok(())
            }
            Err(e) if is_empty(&e) => self.flag(z, j, PoseOutlierStage::Robot),
            Err(e) => Err(e),
        }
    }

    /// Observer `o`'s landmark measurements of the batch (module documentation).
    fn observer_landmarks(&mut self, z: &TeamScan<'_>, o: usize) -> Result<()> {
        let n = self.n_robots();
        let g = &mut self.gather;
        g.index.clear();
        g.batch.clear();
        for j in 0..z.len() {
            let t = z.target(j);
            if z.observers[j] == o && t >= n {
                let m = &z.measurements;
                g.index.push(j);
                g.batch.push(
                    t - n,
                    m.ranges[j],
                    m.bearings[j],
                    m.eps_range[j],
                    m.eps_bearing[j],
                );
            }
        }
        if g.index.is_empty() {
            return Ok(());
        }
        if !self.known[o] {
            let b = &g.batch;
            let first = (0..g.index.len())
                .find(|&i| b.ranges[i] + b.eps_range[i] >= 0.0 && self.map.get(b.ids[i]).is_some());
            let Some(i) = first else {
                self.unlinked += g.index.len();
                return Ok(());
            };
            let (j, id) = (g.index[i], b.ids[i]);
            let c = Self::corona(z, j)?;
            let l = self.map.get(id).cloned();
            if let Some(l) = l {
                let p = S::enclose_sum(&l, &S::prepare(&c))?;
                self.link(o, p, LinkKind::Landmark, id, j);
            }
        }
        let g = &self.gather;
        let scan = g.batch.view();
        let robot = &mut self.robots[o];
        // Swap the shared sets in (once per id, duplicates included), update, swap back.
        for &id in &g.batch.ids {
            let slot = robot.map.slot_mut(id);
            if slot.is_none() {
                *slot = self.map.slot_mut(id).take();
            }
        }
        let (n_out, n_rec) = (robot.outliers().len(), robot.recoveries().len());
        let r = robot.update(&scan);
        for &id in &g.batch.ids {
            if let Some(s) = robot.map.slot_mut(id).take() {
                *self.map.slot_mut(id) = Some(s);
            }
        }
        if let Err(e) = r {
            // Name the measurement by its index in the team batch.
            return Err(match e {
                Error::Empty {
                    measurement: Some(m),
                    step,
                } => Error::Empty {
                    measurement: g.index.get(m).copied(),
                    step,
                },
                e => e,
            });
        }
        for rec in &robot.outliers()[n_out..] {
            self.outliers.push(TeamPoseOutlier {
                step: self.updates,
                measurement: g.index[rec.measurement],
                observer: o,
                target: n + rec.landmark,
                stage: rec.stage,
            });
        }
        for rec in &robot.recoveries()[n_rec..] {
            self.recoveries.push(TeamRecovery {
                team_step: self.updates,
                robot: o,
                recovery: *rec,
            });
        }
        Ok(())
    }
}
