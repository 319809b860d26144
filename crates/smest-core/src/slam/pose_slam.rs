//! SE(2) set-membership SLAM: the robot state is a planar position set (box
//! or parallelogram) and a heading interval, in the frame of the robot's start pose (position
//! 0, heading 0, known exactly); no compass.
//!
//! - Time update ([`PoseSlam::predict`]): body-frame odometry `(forward, lateral, turn)`,
//!   each with a bound. The displacement is expressed in the body frame at the start of the
//!   step; the world displacement set is the displacement box rotated by every heading of the
//!   interval, enclosed exactly ([`rotated_box_hull`]); then `heading += turn ± eps_turn`.
//! - Measurement update ([`PoseSlam::update`]): robot-frame range and bearing. Each pass does
//!   (1) the heading correction: every bearing to a bounded landmark gives the headings
//!   `directions(L - P) - b ± eps_b` (SPEC 4 (3.32) with the landmark a set), intersected with
//!   the heading interval; (2) the robot update of SPEC 5 with the absolute bearing
//!   `b + heading ± eps_b` (a sector of half-angle `eps_b + width/2` around `b + center`),
//!   by the exact contraction [`contract_pair`]; (3) the landmark updates, likewise. With
//!   `pairs` (q = 0), step (1) also intersects the position-free heading of each pair of
//!   landmarks seen in the step (`heading::pair_heading`). Passes
//!   repeat while one shrinks something by more than [`SHRINK`] (relative, of the sum of the
//!   widths), at most `passes` times.
//!
//! Parallelograms: the position and landmark sets keep their shape: the Table 4.2 strips of
//! the existing parallelogram SLAM are applied, then the exact contraction of their bounding
//! boxes is intersected with them (Theorem 2.6, two strips). The heading correction uses the
//! 16 vertex differences (exact for the difference set).
//!
//! Robustness ([`PoseSlamOptions`]): see `pose_update` for the exact rules.

use nalgebra::Vector2;

use super::contract::contract_pair;
use super::engine::RangeBearingScan;
use super::heading::{rotated_box_hull, HeadingInterval};
use super::map::LandmarkMap;
use super::pose_records::{
    OutlierPolicy, PoseOutlier, PoseOutlierStage, PoseSlamOptions, PoseUpdate, Recovery,
};
use super::set::SlamSet;
use super::turn_windows::{TurnWindow, TurnWindows};
use crate::check::{finite_scalar, nonnegative, scalars};
use crate::Shape;
use crate::{Box2, Error, Parallelogram, Result};

/// Relative shrink of the sum of the widths below which no further pass is made.
pub const SHRINK: f64 = 1e-6;

/// Largest landmark id + 1 the map may grow to (ids are dense indices).
pub const MAX_LANDMARKS: usize = 1 << 24;

/// Number of recovery attempts; the inflation doubles at each (so up to 32 x the first).
pub const RECOVERY_ATTEMPTS: usize = 6;

mod sealed {
    pub trait Sealed {}
    impl Sealed for crate::Box2 {}
    impl Sealed for crate::Parallelogram {}
}

/// The set classes of [`PoseSlam`]: [`Box2`] and [`Parallelogram`].
pub trait PoseSet: SlamSet + sealed::Sealed {
    /// The vertices (4 points; a box's corners).
    fn corners(&self) -> [Vector2<f64>; 4];
}

impl PoseSet for Box2 {
    fn corners(&self) -> [Vector2<f64>; 4] {
        let (lo, hi) = (self.lower(), self.upper());
        [lo, Vector2::new(hi.x, lo.y), hi, Vector2::new(lo.x, hi.y)]
    }
}

impl PoseSet for Parallelogram {
    fn corners(&self) -> [Vector2<f64>; 4] {
        let c = self.center();
        let g = self.generators();
        let (a, b) = (g.column(0).into_owned(), g.column(1).into_owned());
        [c - a - b, c + a - b, c + a + b, c - a + b]
    }
}

/// A whole log for [`PoseSlam::run`]: step `k` predicts with `odometry[k] ± bounds[k]`
/// (`[forward, lateral, turn]`) and then updates with measurements `starts[k]..starts[k+1]`.
#[derive(Debug, Clone, Copy)]
pub struct PoseLog<'a> {
    /// The K odometry readings.
    pub odometry: &'a [[f64; 3]],
    /// Their bounds.
    pub bounds: &'a [[f64; 3]],
    /// `K + 1` non-decreasing offsets from 0 to the number of measurements.
    pub starts: &'a [usize],
    /// Every measurement, grouped by step (robot-frame bearings).
    pub measurements: RangeBearingScan<'a>,
}

/// Per-step working memory (grown once, then reused).
#[derive(Debug, Clone)]
pub(super) struct Scratch<S> {
    /// Flags fixed for the step (range outliers, landmark outliers found so far).
    pub sticky: Vec<Option<PoseOutlierStage>>,
    /// Flags fixed for the current attempt (sticky ones and its landmark outliers).
    pub restart_flags: Vec<Option<PoseOutlierStage>>,
    /// Flags of the current attempt.
    pub flags: Vec<Option<PoseOutlierStage>>,
    /// Per measurement: index into `work`.
    pub widx: Vec<u32>,
    /// Working landmark sets of the step and their ids.
    pub work: Vec<Option<S>>,
    pub work_id: Vec<usize>,
    /// Per landmark id: index into `work` (u32::MAX: none).
    pub slot: Vec<u32>,
    /// Per measurement: q-relaxed candidates (heading interval or robot box).
    pub heading_cand: Vec<Option<(f64, f64)>>,
    pub box_cand: Vec<Option<Box2>>,
    /// Which measurements took part in the current relaxed intersection.
    pub informative: Vec<bool>,
    /// Sweep events of the relaxed intersection.
    pub events: Vec<(f64, i8)>,
    /// Per measurement (box sets, q = 0): proven unable to cut the robot or its landmark for
    /// the rest of the attempt (`contract::sector_contains_box`), valid while the heading
    /// interval is `inert_heading` (the sets only shrink within an attempt).
    pub inert: Vec<bool>,
    pub inert_heading: Option<super::heading::HeadingInterval>,
    /// Working memory of the cell phase.
    pub cells: super::pose_records::CellScratch,
}

impl<S> Default for Scratch<S> {
    fn default() -> Self {
        Scratch {
            sticky: Vec::new(),
            restart_flags: Vec::new(),
            flags: Vec::new(),
            widx: Vec::new(),
            work: Vec::new(),
            work_id: Vec::new(),
            slot: Vec::new(),
            heading_cand: Vec::new(),
            box_cand: Vec::new(),
            informative: Vec::new(),
            events: Vec::new(),
            inert: Vec::new(),
            inert_heading: None,
            cells: Default::default(),
        }
    }
}

/// SE(2) set-membership SLAM without a compass (module documentation).
///
/// Guarantee (strict policy, q = 0): if every odometry error and every measurement respects
/// its bound, every turn window bound holds ([`PoseSlam::set_turn_windows`]) and every prior
/// contains its landmark, the true position is in
/// [`PoseSlam::position`], the direction of the true heading (relative to the start) in
/// [`PoseSlam::heading`] ([`HeadingInterval::contains_direction`]: up to a multiple of
/// 2 pi, since the q = 0 heading correction keeps directions, not turn counts, which lets a
/// heading of width 2 pi or more be recovered) and every bounded landmark in its set, after
/// every call (with `cells` too: the cell phase is sound even with one out-of-bound
/// measurement per step, `pose_cells`). With q > 0 the position and heading guarantee needs only that at most q of each
/// step's measurements break their bounds; with the reject policy it holds for the
/// measurements not flagged (see `pose_update`). Cost per step O(k) for k measurements
/// (O(k log k) with q > 0), independent of the map size; no allocation except when a step
/// has more measurements than any before, the map grows, or a record is added.
#[derive(Debug, Clone)]
pub struct PoseSlam<S: PoseSet> {
    pub(super) robot: S,
    pub(super) heading: HeadingInterval,
    pub(super) map: LandmarkMap<S>,
    pub(super) prior: Option<S>,
    pub(super) step: usize,
    pub(super) options: PoseSlamOptions,
    pub(super) outliers: Vec<PoseOutlier>,
    pub(super) recoveries: Vec<Recovery>,
    pub(super) turns: TurnWindows,
    pub(super) scratch: Scratch<S>,
}

impl<S: PoseSet> PoseSlam<S> {
    /// The robot at its start pose (position 0, heading 0, exact), an empty map.
    pub fn new(options: PoseSlamOptions) -> Result<Self> {
        Self::with_start(
            S::point(&Vector2::zeros())?,
            HeadingInterval::point(0.0)?,
            options,
        )
    }

    /// As [`PoseSlam::new`] from a start set and heading interval containing the true start.
    pub fn with_start(
        robot: S,
        heading: HeadingInterval,
        options: PoseSlamOptions,
    ) -> Result<Self> {
        options.validate()?;
        Ok(PoseSlam {
            robot,
            heading,
            map: LandmarkMap::unbounded(0),
            prior: None,
            step: 0,
            options,
            outliers: Vec::new(),
            recoveries: Vec::new(),
            turns: TurnWindows::default(),
            scratch: Scratch::default(),
        })
    }

    /// The prior set of every landmark not bounded yet (e.g. the room); `None`: unbounded
    /// until first seen (SPEC 5.3). Applies to the landmarks already in the map that are
    /// still unbounded and to those the map grows to.
    pub fn set_landmark_prior(&mut self, prior: Option<S>) {
        if let Some(p) = &prior {
            self.map.fill_unbounded(p);
        }
        self.prior = prior;
    }

    /// Install the set of landmark `i` (a prior, or a set proven elsewhere); grows the map.
    pub fn set_landmark(&mut self, i: usize, set: S) -> Result<()> {
        self.grow(i + 1)?;
        *self.map.slot_mut(i) = Some(set);
        Ok(())
    }

    /// Bound the accumulated turn error over runs of steps ([`TurnWindow`], module
    /// `turn_windows`): from the next time update on, each window intersects the predicted
    /// heading with the heading of `steps` steps before plus the run's commanded turn and
    /// its bound. Replaces earlier windows; the history starts empty. Validated first.
    pub fn set_turn_windows(&mut self, windows: &[TurnWindow]) -> Result<()> {
        self.turns = TurnWindows::new(windows)?;
        Ok(())
    }

    /// The turn windows and their history.
    pub fn turn_windows(&self) -> &TurnWindows {
        &self.turns
    }

    /// Replace the robot's position set and heading interval (they must contain the truth).
    /// The turn-window history is kept: the new heading must be in the same frame (use
    /// [`PoseSlam::set_turn_windows`] to restart the history after a change of frame).
    pub fn set_pose(&mut self, robot: S, heading: HeadingInterval) {
        self.robot = robot;
        self.heading = heading;
    }

    pub(super) fn grow(&mut self, m: usize) -> Result<()> {
        if m > MAX_LANDMARKS {
            return Err(Error::Invalid(format!(
                "landmark id {} exceeds the limit {}",
                m - 1,
                MAX_LANDMARKS - 1
            )));
        }
        if m > self.map.len() {
            self.map.grow_with(m, self.prior.as_ref());
            self.scratch.slot.resize(m, u32::MAX);
        }
        Ok(())
    }

    /// The position set.
    pub fn position(&self) -> &S {
        &self.robot
    }

    /// The heading interval (relative to the start heading, `lower <= upper`; it holds the
    /// true heading's direction, [`HeadingInterval::contains_direction`]).
    pub fn heading(&self) -> HeadingInterval {
        self.heading
    }

    /// The set of landmark `i` (`None`: unbounded or unknown id).
    pub fn landmark(&self, i: usize) -> Option<&S> {
        self.map.get(i)
    }

    /// The landmark map.
    pub fn map(&self) -> &LandmarkMap<S> {
        &self.map
    }

    /// The prior given to new landmarks.
    pub fn landmark_prior(&self) -> Option<&S> {
        self.prior.as_ref()
    }

    /// Predictions made so far.
    pub fn step(&self) -> usize {
        self.step
    }

    /// The options.
    pub fn options(&self) -> PoseSlamOptions {
        self.options
    }

    /// Every measurement flagged so far, in order.
    pub fn outliers(&self) -> &[PoseOutlier] {
        &self.outliers
    }

    /// Every recovery so far, in order.
    pub fn recoveries(&self) -> &[Recovery] {
        &self.recoveries
    }

    /// Time update from body-frame odometry: the robot moves by `R(theta) d` with `d` in the
    /// box `(forward ± eps_forward, lateral ± eps_lateral)` (metres, body frame at the start
    /// of the step) and `theta` in the heading interval, then turns by `turn ± eps_turn`.
    /// Boxes: `P + B{R(H) D}` (exact, [`rotated_box_hull`]). Parallelograms: Theorem 3.1 with
    /// the smaller of that box and the heading-frame rectangle of
    /// [`super::odometry::world_displacement`]. O(1); all-or-nothing on error.
    pub fn predict(
        &mut self,
        forward: f64,
        lateral: f64,
        turn: f64,
        eps_forward: f64,
        eps_lateral: f64,
        eps_turn: f64,
    ) -> Result<()> {
        let bounds = [eps_forward, eps_lateral, eps_turn];
        let bound_names = ["eps_forward", "eps_lateral", "eps_turn"];
        scalars(
            finite_scalar,
            [forward, lateral, turn],
            ["forward", "lateral", "turn"],
        )?;
        scalars(finite_scalar, bounds, bound_names)?;
        scalars(nonnegative, bounds, bound_names)?;
        let d = Box2::from_center(
            Vector2::new(forward, lateral),
            Vector2::new(eps_forward, eps_lateral),
        )?;
        let world = rotated_box_hull(&d, &self.heading);
        let mut robot = self.robot.add_box(&world)?;
        if S::SHAPE == Shape::Parallelotope {
            let rect = super::odometry::world_displacement(
                d.center(),
                d.half_widths(),
                self.heading.center(),
                self.heading.half_width(),
            )?;
            let other = self.robot.add_parallelogram(&rect)?;
            if other.area() < robot.area() {
                robot = other;
            }
        }
        let heading = self.heading.turned(turn, eps_turn)?;
        let (heading, pending) = self
            .turns
            .advance(self.heading, turn, heading, self.strict())
            .map_err(|e| e.at_step(self.step))?;
        self.robot = robot;
        self.heading = heading;
        self.step += 1;
        self.turns.commit(pending);
        Ok(())
    }

    /// Measurement update with robot-frame ranges and bearings (`z.bearings` relative to the
    /// robot's heading). Landmark ids grow the map. Returns how many measurements were flagged
    /// and whether a recovery ran. Validation first: a bad argument changes nothing; in the
    /// strict policy an inconsistency gives [`Error::Empty`] (measurement and step named) and
    /// changes nothing either.
    pub fn update(&mut self, z: &RangeBearingScan<'_>) -> Result<PoseUpdate> {
        validate(z)?;
        let need = z.ids.iter().map(|&i| i + 1).max().unwrap_or(0);
        self.grow(need)?;
        self.update_validated(z)
    }

    /// A whole log: for each step, [`PoseSlam::predict`], [`PoseSlam::update`], then
    /// `record(k, self)`. Validates the layout first; each step is all-or-nothing (on an error
    /// the state is that after the previous step and the error names the step).
    pub fn run(&mut self, log: &PoseLog<'_>, mut record: impl FnMut(usize, &Self)) -> Result<()> {
        let steps = log.odometry.len();
        crate::check::length(log.bounds.len(), steps, "odometry_bounds")?;
        log.measurements.check_starts(log.starts, steps)?;
        for k in 0..steps {
            for i in 0..3 {
                finite_scalar(log.odometry[k][i], "odometry")?;
                finite_scalar(log.bounds[k][i], "odometry_bounds")?;
                nonnegative(log.bounds[k][i], "odometry_bounds")?;
            }
        }
        validate(&log.measurements)?;
        let need = log
            .measurements
            .ids
            .iter()
            .map(|&i| i + 1)
            .max()
            .unwrap_or(0);
        self.grow(need)?;
        for k in 0..steps {
            let (robot, heading, step) = (self.robot.clone(), self.heading, self.step);
            let (o, b) = (log.odometry[k], log.bounds[k]);
            let z = log.measurements.slice(log.starts[k]..log.starts[k + 1]);
            let mark = self.turns.mark();
            // `predict` is all-or-nothing; a failed update undoes the step's prediction.
            self.predict(o[0], o[1], o[2], b[0], b[1], b[2])
                .map_err(|e| e.at_step(step))?;
            if let Err(e) = self.update_validated(&z) {
                self.turns.rollback(mark);
                self.robot = robot;
                self.heading = heading;
                self.step = step;
                return Err(e.at_step(step));
            }
            record(k, self);
        }
        Ok(())
    }

    pub(super) fn strict(&self) -> bool {
        self.options.outliers == OutlierPolicy::Strict
    }
}

/// Lengths, finiteness, signs and the id limit of one batch of measurements.
fn validate(z: &RangeBearingScan<'_>) -> Result<()> {
    z.validate_with(|j, id| {
        (id >= MAX_LANDMARKS).then(|| {
            format!(
                "ids: landmark id {id} at measurement {j} exceeds the limit {}",
                MAX_LANDMARKS - 1
            )
        })
    })
}

/// The exact contraction on the bounding boxes, intersected into `target` (the robot side
/// when `robot_side`); parallelograms also take the Table 4.2 strips first.
pub(super) fn contract_into<S: PoseSet>(
    target: &mut S,
    robot: &S,
    landmark: &S,
    sector: &crate::AnnularSector,
    robot_side: bool,
) -> Result<()> {
    let (pb, lb) = contract_pair(&robot.bounding_box(), &landmark.bounding_box(), sector)?;
    let mut t = target.clone();
    if S::SHAPE == Shape::Parallelotope {
        let base = if robot_side { landmark } else { robot };
        t.intersect_sum(base, &S::prepare(sector), robot_side)?;
    }
    t.intersect_in_place(&S::from_box(if robot_side { &pb } else { &lb }))?;
    *target = t;
    Ok(())
}
