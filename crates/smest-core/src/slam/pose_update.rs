//! The measurement update of [`PoseSlam`] and its robustness rules.
//!
//! Rules, per step with `k` measurements and `q_k = options.tolerated(k)`:
//! - A measurement with `range + eps_range < 0` is impossible: flagged `Range` (an error in
//!   the strict policy).
//! - q_k = 0: the constraints are intersected one after the other. A measurement whose
//!   constraint misses the current heading interval, position set or landmark set is flagged
//!   (`Heading`, `Robot`, `Landmark`) and skipped (reject policy) or gives [`Error::Empty`]
//!   (strict). A measurement flagged on its landmark restarts the step without it, so a
//!   flagged measurement never influences any set. Guarantee: if the measurements *not*
//!   flagged respect their bounds, the truth stays inside.
//! - q_k > 0 (q-relaxed intersection): each measurement's heading interval and robot box are
//!   computed against the same prior sets; the heading keeps the hull of the values allowed
//!   by at least `n - q'` of the `n` informative measurements, the position the per-axis hull
//!   likewise ([`super::relaxed`]), with `q' = q_k` minus the measurements already proven
//!   outliers in the step. Sound whenever at most `q_k` measurements of the step break their
//!   bounds: the truth is allowed by all the others. A measurement whose constraint misses the
//!   relaxed result is then a proven outlier: flagged and not used for its landmark. Landmark
//!   updates use the remaining measurements (an outlier consistent with the relaxed sets is
//!   undetectable; its landmark's guarantee needs that measurement to be within bounds).
//! - The position set is *proven inconsistent* when a relaxed intersection is empty (more
//!   than q_k measurements contradict it), or, with q_k = 0 and the reject policy, when at
//!   least 2 and more than half of the measurements of bounded landmarks were rejected on the
//!   heading or the robot (the data agree with each other against the set). Recovery (reject
//!   policy, `recovery` on): the predicted position set is inflated by `B(0, delta)` and the
//!   heading by `± delta_h` (`recovery_inflation`, `recovery_heading_inflation`) and the step
//!   is redone from them: re-localization from the map. The inflations double until the step
//!   is consistent, at most [`RECOVERY_ATTEMPTS`] times; if it never is, the largest inflated
//!   prediction is kept, every measurement of the step is flagged `Unresolved`, and the
//!   recovery is recorded as unresolved. Strict policy: an error. Recovery off: the step's
//!   measurements are flagged `Unresolved` and the predicted sets are kept.
//!
//! Every rejection is a [`PoseOutlier`], every recovery a [`Recovery`].
//!
//! With box sets and q = 0, a measurement whose difference box `L - P` lies inside its sector
//! (`contract::sector_contains_box`) cannot cut the robot nor its landmark, now or later in
//! the attempt (both only shrink; the sector is fixed while the heading is): it is marked
//! inert and skipped by the robot and landmark phases until the heading changes or the
//! attempt restarts. Static localization with many landmarks spends its later passes on the
//! few measurements that still bound the box.
//!
//! Two updates that cannot shrink anything are skipped: the heading correction when the
//! heading is exact (q = 0) and the update of a landmark known as a point; their only effect
//! would be a consistency test, which the robot update makes as well.

use nalgebra::Vector2;

use super::contract::{box_from_bounds, cannot_cut, contract_pair, difference_box};
use super::engine::RangeBearingScan;
use super::heading::{bearing_heading, HeadingInterval};
use super::pose_records::{
    CellOutcome, PoseOutlier, PoseOutlierStage, PoseUpdate, Recovery, RecoveryReason,
};
use super::pose_slam::{contract_into, PoseSet, PoseSlam, Scratch, RECOVERY_ATTEMPTS, SHRINK};
use super::relaxed::{relaxed_hull, Relaxed};
use crate::Shape;
use crate::{AnnularSector, Box2, Error, Result};

const NO_SLOT: u32 = u32::MAX;

/// Why an attempt stopped.
pub(super) enum Stop {
    /// A proof of inconsistency (reason, measurement).
    Inconsistent(RecoveryReason, Option<usize>),
    /// An error (overflow and the like), or the strict policy's emptiness.
    Fatal(Error),
}

impl From<Error> for Stop {
    fn from(e: Error) -> Self {
        Stop::Fatal(e)
    }
}

fn is_empty(e: &Error) -> bool {
    matches!(e, Error::Empty { .. })
}

/// The sector of measurement `j` of `z` (a robot-frame bearing `b`) seen with heading interval
/// `h`: absolute bearing `b + center(h)`, half-angle `eps_b + half_width(h)` (rounded up).
pub(super) fn absolute_sector(
    h: &HeadingInterval,
    z: &RangeBearingScan<'_>,
    j: usize,
) -> Result<AnnularSector> {
    let half = super::contract::up(z.eps_bearing[j] + h.half_width());
    let center = h.center() + z.bearings[j];
    // The rounding of `center` is covered by a few ulps more of half-angle.
    let half = half + crate::rounding::gamma(4) * (center.abs() + 1.0);
    AnnularSector::new(z.ranges[j], z.eps_range[j], center, half)
}

/// The headings (mod 2 pi) at which a robot anywhere in `p` (its corners `pc`, its bounding box
/// `pbox`) sees a point of `l` at the robot-frame bearing `b ± eps`: `directions(L - P) - b ±
/// eps` (SPEC 4 (3.32) with uncertain landmarks; boxes by the difference box, parallelograms
/// by the 16 vertex differences, exact for the difference set). `None` when the difference
/// set meets the origin (no constraint).
pub(super) fn bearing_constraint<S: PoseSet>(
    pc: &[Vector2<f64>; 4],
    pbox: &Box2,
    l: &S,
    b: f64,
    eps: f64,
) -> Option<(f64, f64)> {
    let mut pts = [Vector2::zeros(); 16];
    let npts = if S::SHAPE == Shape::Box {
        let d = difference_box(pbox, &l.bounding_box());
        pts[..4].copy_from_slice(&PoseSet::corners(&d));
        4
    } else {
        let lc = l.corners();
        for a in 0..4 {
            for c in 0..4 {
                pts[4 * a + c] = lc[a] - pc[c];
            }
        }
        16
    };
    let lb = l.bounding_box();
    let mag = pbox.lower().abs().max()
        + pbox.upper().abs().max()
        + lb.lower().abs().max()
        + lb.upper().abs().max();
    bearing_heading(&pts[..npts], mag, b, eps)
}

impl<S> Scratch<S> {
    /// The working set of measurement `j`'s landmark, unless `j` is flagged or the landmark
    /// is unbounded (the measurements a heading or robot phase uses).
    pub(super) fn usable_landmark(&self, j: usize) -> Option<&S> {
        if self.flags[j].is_some() {
            return None;
        }
        self.work[self.widx[j] as usize].as_ref()
    }
}

/// Flags with `stage` every informative measurement whose candidate `keep` rejects (the
/// proven outliers of a q-relaxed intersection).
fn flag_rejected(
    flags: &mut [Option<PoseOutlierStage>],
    informative: &[bool],
    stage: PoseOutlierStage,
    keep: impl Fn(usize) -> bool,
) {
    for (j, flag) in flags.iter_mut().enumerate() {
        if informative[j] && !keep(j) {
            *flag = Some(stage);
        }
    }
}

/// Sum of the widths of the position set, the heading and the working landmarks: the measure
/// of progress of a pass.
fn size<S: PoseSet>(p: &S, h: &HeadingInterval, work: &[Option<S>]) -> f64 {
    let w = |s: &S| {
        let b = s.bounding_box();
        b.half_widths().x + b.half_widths().y
    };
    w(p) + h.width() + work.iter().flatten().map(w).sum::<f64>()
}

impl<S: PoseSet> PoseSlam<S> {
    pub(super) fn update_validated(&mut self, z: &RangeBearingScan<'_>) -> Result<PoseUpdate> {
        let k = z.len();
        let step = self.step;
        self.prepare_scratch(z)?;
        let n_valid = self.scratch.sticky.iter().filter(|f| f.is_none()).count();
        let qk = self.options.tolerated(n_valid);
        let (p0, h0) = (self.robot.clone(), self.heading);
        let reason = match self.attempt(z, &p0, h0, qk) {
            Ok((p, h)) => match self.majority(z) {
                None => return Ok(self.commit(z, p, h, None)),
                Some(r) => r,
            },
            Err(Stop::Fatal(e)) => {
                self.reset_slots();
                return Err(e.at_step(step));
            }
            Err(Stop::Inconsistent(r, j)) => {
                if self.strict() {
                    self.reset_slots();
                    let e = Error::Empty {
                        measurement: j,
                        step: None,
                    };
                    return Err(e.at_step(step));
                }
                r
            }
        };
        if !self.options.recovery {
            return Ok(self.unresolved(z, p0, h0, None));
        }
        let (mut d, mut dh) = (
            self.options.recovery_inflation,
            self.options.recovery_heading_inflation,
        );
        let mut last = (p0.clone(), h0);
        for _ in 0..RECOVERY_ATTEMPTS {
            let pr = p0.add_box(&Box2::from_center(Vector2::zeros(), Vector2::repeat(d))?)?;
            let hr = h0.inflated(dh);
            match self.attempt(z, &pr, hr, qk) {
                Ok((p, h)) if self.majority(z).is_none() => {
                    let rec = Recovery {
                        step,
                        reason,
                        inflation: d,
                        heading_inflation: dh,
                        resolved: true,
                    };
                    return Ok(self.commit(z, p, h, Some(rec)));
                }
                Err(Stop::Fatal(e)) => {
                    self.reset_slots();
                    return Err(e.at_step(step));
                }
                _ => {}
            }
            last = (pr, hr);
            if k == 0 {
                break;
            }
            d *= 2.0;
            dh *= 2.0;
        }
        let rec = Recovery {
            step,
            reason,
            inflation: d,
            heading_inflation: dh,
            resolved: false,
        };
        Ok(self.unresolved(z, last.0, last.1, Some(rec)))
    }

    /// Sizes the scratch, flags impossible ranges, maps ids to working slots.
    fn prepare_scratch(&mut self, z: &RangeBearingScan<'_>) -> Result<()> {
        let k = z.len();
        let strict = self.strict();
        let sc = &mut self.scratch;
        sc.sticky.clear();
        sc.widx.clear();
        sc.work.clear();
        sc.work_id.clear();
        for j in 0..k {
            let impossible = z.ranges[j] + z.eps_range[j] < 0.0;
            if impossible && strict {
                for &id in &sc.work_id {
                    sc.slot[id] = NO_SLOT;
                }
                return Err(Error::Empty {
                    measurement: Some(j),
                    step: None,
                });
            }
            sc.sticky
                .push(impossible.then_some(PoseOutlierStage::Range));
            let id = z.ids[j];
            if sc.slot[id] == NO_SLOT {
                sc.slot[id] = sc.work.len() as u32;
                sc.work.push(None);
                sc.work_id.push(id);
            }
            sc.widx.push(sc.slot[id]);
        }
        sc.flags.clear();
        sc.flags.extend_from_slice(&sc.sticky);
        sc.heading_cand.clear();
        sc.heading_cand.resize(k, None);
        sc.box_cand.clear();
        sc.box_cand.resize(k, None);
        sc.informative.clear();
        sc.informative.resize(k, false);
        sc.inert.clear();
        sc.inert.resize(k, false);
        sc.inert_heading = None;
        Ok(())
    }

    fn reset_slots(&mut self) {
        let sc = &mut self.scratch;
        for &id in &sc.work_id {
            sc.slot[id] = NO_SLOT;
        }
    }

    /// The majority rule (q = 0, reject policy): `Some` when at least 2 and more than half of
    /// the measurements of landmarks bounded before the step were rejected on heading/robot.
    fn majority(&self, z: &RangeBearingScan<'_>) -> Option<RecoveryReason> {
        if self.strict() || self.options.tolerated(z.len()) > 0 {
            return None;
        }
        let sc = &self.scratch;
        let (mut n, mut r) = (0usize, 0usize);
        for j in 0..z.len() {
            if sc.sticky[j] == Some(PoseOutlierStage::Range) || self.map.get(z.ids[j]).is_none() {
                continue;
            }
            n += 1;
            if matches!(
                sc.flags[j],
                Some(PoseOutlierStage::Heading | PoseOutlierStage::Robot)
            ) {
                r += 1;
            }
        }
        (r >= 2 && 2 * r > n).then_some(RecoveryReason::Majority)
    }

    /// One try at the step from the prior sets `(p0, h0)`: passes of heading, robot and
    /// landmark updates on working copies (restarted when a landmark outlier is found).
    fn attempt(
        &mut self,
        z: &RangeBearingScan<'_>,
        p0: &S,
        h0: HeadingInterval,
        qk: usize,
    ) -> std::result::Result<(S, HeadingInterval), Stop> {
        // Landmark flags found in this attempt persist over its restarts (at most k).
        {
            let sc = &mut self.scratch;
            sc.restart_flags.clear();
            sc.restart_flags.extend_from_slice(&sc.sticky);
        }
        'restart: loop {
            {
                let sc = &mut self.scratch;
                sc.flags.clear();
                sc.flags.extend_from_slice(&sc.restart_flags);
                sc.inert_heading = None;
                for (w, &id) in sc.work.iter_mut().zip(&sc.work_id) {
                    *w = self.map.get(id).cloned();
                }
            }
            let mut p = p0.clone();
            let mut h = h0;
            for _ in 0..self.options.passes {
                let before = size(&p, &h, &self.scratch.work);
                h = self.heading_phase(z, &p, h, qk)?;
                p = self.robot_phase(z, p, &h, qk)?;
                if let Some(j) = self.landmark_phase(z, &p, &h, qk)? {
                    self.scratch.restart_flags[j] = Some(PoseOutlierStage::Landmark);
                    continue 'restart;
                }
                if qk == 0 && self.options.cells {
                    match self.cell_phase(z, &p, &h)? {
                        CellOutcome::Skipped => {}
                        CellOutcome::Inconsistent => {
                            return Err(Stop::Inconsistent(RecoveryReason::Position, None))
                        }
                        CellOutcome::Contracted(b, hc) => {
                            match p.intersect_in_place(&S::from_box(&b)) {
                                Ok(()) => {}
                                Err(e) if is_empty(&e) => {}
                                Err(e) => return Err(Stop::Fatal(e)),
                            }
                            h = hc;
                        }
                    }
                }
                let after = size(&p, &h, &self.scratch.work);
                // (finite sizes: a NaN cannot arise from validated input)
                if after >= before * (1.0 - SHRINK) {
                    break;
                }
            }
            return Ok((p, h));
        }
    }

    /// Outliers already proven in the step (they use up part of the budget q).
    fn proven(&self) -> usize {
        self.scratch.flags.iter().filter(|f| f.is_some()).count()
    }

    fn heading_phase(
        &mut self,
        z: &RangeBearingScan<'_>,
        p: &S,
        mut h: HeadingInterval,
        qk: usize,
    ) -> std::result::Result<HeadingInterval, Stop> {
        // An exact heading cannot shrink (the check would only test consistency, which the
        // robot phase does too): skipped with q = 0.
        if qk == 0 && h.width() == 0.0 {
            return Ok(h);
        }
        let strict = self.strict();
        let pc = p.corners();
        let pbox = p.bounding_box();
        let q_eff = qk.saturating_sub(self.proven());
        let sc = &mut self.scratch;
        let mut n = 0usize;
        for j in 0..z.len() {
            sc.informative[j] = false;
            let Some(l) = sc.usable_landmark(j) else {
                continue;
            };
            let Some((lo, hi)) = bearing_constraint(&pc, &pbox, l, z.bearings[j], z.eps_bearing[j])
            else {
                continue;
            };
            if qk == 0 {
                match h.intersect_direction(lo, hi) {
                    Some(h2) => h = h2,
                    None if strict => {
                        return Err(Stop::Inconsistent(RecoveryReason::Heading, Some(j)))
                    }
                    None => sc.flags[j] = Some(PoseOutlierStage::Heading),
                }
            } else {
                n += 1;
                sc.informative[j] = true;
                sc.heading_cand[j] = h.intersect_circular(lo, hi).map(|r| (r.lower(), r.upper()));
            }
        }
        if qk == 0 {
            if self.options.pairs {
                h = self.pair_phase(z, h)?;
            }
            return Ok(h);
        }
        let cand = sc
            .heading_cand
            .iter()
            .zip(&sc.informative)
            .filter(|(_, &i)| i)
            .filter_map(|(c, _)| *c);
        match relaxed_hull(cand, n, q_eff, &mut sc.events) {
            Relaxed::Unconstrained => return Ok(h),
            Relaxed::Empty => return Err(Stop::Inconsistent(RecoveryReason::Heading, None)),
            Relaxed::Hull(lo, hi) => {
                h = h
                    .intersect(&HeadingInterval::from_bounds_unchecked(lo, hi))
                    .ok_or(Stop::Inconsistent(RecoveryReason::Heading, None))?;
            }
        }
        let cand = &sc.heading_cand;
        flag_rejected(
            &mut sc.flags,
            &sc.informative,
            PoseOutlierStage::Heading,
            |j| cand[j].is_some_and(|(a, b)| b >= h.lower() && a <= h.upper()),
        );
        Ok(h)
    }

    fn robot_phase(
        &mut self,
        z: &RangeBearingScan<'_>,
        mut p: S,
        h: &HeadingInterval,
        qk: usize,
    ) -> std::result::Result<S, Stop> {
        let strict = self.strict();
        let q_eff = qk.saturating_sub(self.proven());
        let sc = &mut self.scratch;
        let mut n = 0usize;
        let pbox = p.bounding_box();
        // Inert marks (box sets, q = 0) hold while the heading, hence every sector, is the
        // one they were proven with; the robot and landmark sets only shrink meanwhile.
        let skip_inert = qk == 0 && S::SHAPE == Shape::Box;
        if skip_inert && sc.inert_heading != Some(*h) {
            sc.inert.fill(false);
            sc.inert_heading = Some(*h);
        }
        for j in 0..z.len() {
            sc.informative[j] = false;
            if skip_inert && sc.inert[j] {
                continue;
            }
            let Some(l) = sc.usable_landmark(j) else {
                continue;
            };
            let s = absolute_sector(h, z, j)?;
            if skip_inert && cannot_cut(&s, &p.bounding_box(), &l.bounding_box()) {
                // Cannot cut now nor later in the attempt (and is consistent): skipped.
                sc.inert[j] = true;
                continue;
            }
            if qk == 0 {
                let p0 = p.clone();
                match contract_into(&mut p, &p0, l, &s, true) {
                    Ok(()) => {}
                    Err(e) if is_empty(&e) && strict => {
                        return Err(Stop::Inconsistent(RecoveryReason::Position, Some(j)))
                    }
                    Err(e) if is_empty(&e) => sc.flags[j] = Some(PoseOutlierStage::Robot),
                    Err(e) => return Err(Stop::Fatal(e)),
                }
            } else {
                let lb = l.bounding_box();
                n += 1;
                sc.informative[j] = true;
                sc.box_cand[j] = match contract_pair(&pbox, &lb, &s) {
                    Ok((pb, _)) => Some(pb),
                    Err(e) if is_empty(&e) => None,
                    Err(e) => return Err(Stop::Fatal(e)),
                };
            }
        }
        if qk == 0 {
            return Ok(p);
        }
        let mut lo = Vector2::zeros();
        let mut hi = Vector2::zeros();
        for axis in 0..2 {
            let cand = sc
                .box_cand
                .iter()
                .zip(&sc.informative)
                .filter(|(_, &i)| i)
                .filter_map(|(c, _)| c.as_ref())
                .map(|b| (b.lower()[axis], b.upper()[axis]));
            match relaxed_hull(cand, n, q_eff, &mut sc.events) {
                Relaxed::Unconstrained => return Ok(p),
                Relaxed::Empty => return Err(Stop::Inconsistent(RecoveryReason::Position, None)),
                Relaxed::Hull(a, b) => {
                    lo[axis] = a;
                    hi[axis] = b;
                }
            }
        }
        let r = box_from_bounds(lo, hi);
        match p.intersect_in_place(&S::from_box(&r)) {
            Ok(()) => {}
            Err(e) if is_empty(&e) => {
                return Err(Stop::Inconsistent(RecoveryReason::Position, None))
            }
            Err(e) => return Err(Stop::Fatal(e)),
        }
        let pb = p.bounding_box();
        let cand = &sc.box_cand;
        flag_rejected(
            &mut sc.flags,
            &sc.informative,
            PoseOutlierStage::Robot,
            |j| cand[j].as_ref().is_some_and(|b| b.intersect(&pb).is_ok()),
        );
        Ok(p)
    }

    /// Landmark updates; returns the measurement to flag (and restart without) when one
    /// empties its landmark's set (reject policy, or q > 0).
    fn landmark_phase(
        &mut self,
        z: &RangeBearingScan<'_>,
        p: &S,
        h: &HeadingInterval,
        qk: usize,
    ) -> std::result::Result<Option<usize>, Stop> {
        // With q > 0 the robot set keeps the truth, so a measurement emptying its landmark's
        // set is a proven outlier in either policy.
        let strict = self.strict() && qk == 0;
        let sc = &mut self.scratch;
        // The robot phase's inert marks (`L - P` inside the sector, P and L shrunk since):
        // the landmark contraction gives `L` back as well.
        let skip_inert = qk == 0 && S::SHAPE == Shape::Box && sc.inert_heading == Some(*h);
        for j in 0..z.len() {
            if sc.flags[j].is_some() || (skip_inert && sc.inert[j]) {
                continue;
            }
            let s = absolute_sector(h, z, j)?;
            let w = sc.widx[j] as usize;
            if let Some(l) = &sc.work[w] {
                // A point (an exactly known landmark) cannot shrink; its consistency with the
                // measurement is the robot phase's test.
                if l.bounding_box().half_widths() == &Vector2::zeros() {
                    continue;
                }
            }
            match sc.work[w].as_mut() {
                None => sc.work[w] = Some(S::enclose_sum(p, &S::prepare(&s))?),
                Some(l) => {
                    let l0 = l.clone();
                    match contract_into(l, p, &l0, &s, false) {
                        Ok(()) => {}
                        Err(e) if is_empty(&e) && strict => {
                            return Err(Stop::Fatal(Error::Empty {
                                measurement: Some(j),
                                step: None,
                            }))
                        }
                        Err(e) if is_empty(&e) => return Ok(Some(j)),
                        Err(e) => return Err(Stop::Fatal(e)),
                    }
                }
            }
        }
        Ok(None)
    }

    /// Commit the working state and record the flags (and the recovery).
    fn commit(
        &mut self,
        z: &RangeBearingScan<'_>,
        p: S,
        h: HeadingInterval,
        recovery: Option<Recovery>,
    ) -> PoseUpdate {
        self.robot = p;
        self.heading = h;
        let sc = &mut self.scratch;
        for (w, &id) in sc.work.iter_mut().zip(&sc.work_id) {
            if let Some(s) = w.take() {
                *self.map.slot_mut(id) = Some(s);
            }
        }
        let mut count = 0;
        for j in 0..z.len() {
            if let Some(stage) = sc.flags[j] {
                count += 1;
                self.outliers.push(PoseOutlier {
                    step: self.step,
                    measurement: j,
                    landmark: z.ids[j],
                    stage,
                });
            }
        }
        let recovered = recovery.is_some();
        if let Some(r) = recovery {
            self.recoveries.push(r);
        }
        self.reset_slots();
        PoseUpdate {
            outliers: count,
            recovered,
        }
    }

    /// Keep `(p, h)`, use no measurement of the step (all flagged `Unresolved`).
    fn unresolved(
        &mut self,
        z: &RangeBearingScan<'_>,
        p: S,
        h: HeadingInterval,
        recovery: Option<Recovery>,
    ) -> PoseUpdate {
        let sc = &mut self.scratch;
        for w in sc.work.iter_mut() {
            *w = None;
        }
        for j in 0..z.len() {
            sc.flags[j] = Some(sc.sticky[j].unwrap_or(PoseOutlierStage::Unresolved));
        }
        self.commit(z, p, h, recovery)
    }
}
