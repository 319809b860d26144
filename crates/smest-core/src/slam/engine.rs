//! The SM-SLAM recursion (SPEC 5, Tables 4.1 and 4.2), generic over the set class.

use nalgebra::Vector2;

use super::map::LandmarkMap;
use super::outlier::{SlamOutlier, SlamOutlierStage};
use super::set::SlamSet;
use super::table42;
use crate::check::{finite_scalar, nonnegative};
use crate::{AnnularSector, Box2, Error, Parallelogram, Result};

/// Options of [`Slam`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SlamOptions {
    /// Robust mode: a measurement that would empty the robot's or its landmark's set is
    /// flagged ([`SlamOutlier`]) and skipped; strict mode (the default) reports
    /// [`Error::Empty`] and leaves the state unchanged.
    pub robust: bool,
    /// Use only the `m_bar` measurements of smallest range at each update (SPEC 5.3: constant
    /// time per step). `None`: every measurement.
    pub nearest: Option<usize>,
    /// Exact contraction: after each Table 4.1 / 4.2 intersection, the robot and
    /// landmark sets are also intersected with the exact bounding boxes of their feasible
    /// parts ([`super::contract::contract_pair`]), which are never larger than the Table 4.1
    /// boxes. Off by default: Tables 4.1 and 4.2 exactly as specified.
    pub contract: bool,
    /// Which parallelogram SM-SLAM runs ([`SlamMethod`]); boxes accept only the default.
    pub method: SlamMethod,
}

/// The parallelogram SM-SLAM variant (SPEC 5.2). Both contain the truth under the same
/// hypotheses; they differ in tightness. Boxes (Table 4.1) have one method, [`SlamMethod::Tight`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SlamMethod {
    /// The default: each intersection with `P_l + M` uses strips that contain the exact sum
    /// (support of the parallelogram plus the exact support of the annular sector) in six
    /// directions, and keeps the smaller of that and the box step (see `parallelotope_slam`).
    /// Tighter than Table 4.2.
    #[default]
    Tight,
    /// Table 4.2 literally: `P_CRi = P{P_li + P{M_R^i}}` (Proposition 4.3 rectangle, then
    /// Theorem 3.1), `P_CR = P{P_CR ∩ P_CRi}` for i = 2..m and `P_p(k|k) = P{P_p(k|k-1) ∩ P_CR}`
    /// (two strips each, Theorem 2.6); `P_Cli = P{P_p(k|k) + P{M_L^i}}`, `P_li(k|k) =
    /// P{P_li(k|k-1) ∩ P_Cli}`. The comparison the source's experiment (E6) makes.
    Table42,
}

/// One update's range-and-bearing measurements (4.4)-(4.5) of the robot to landmarks (the batch
/// form of [`crate::RangeBearing`], as parallel slices), one entry per measurement:
/// landmark id, range `D_i`, absolute bearing `T_i` (compass frame, radians) and their bounds
/// `|v_d| <= eps_range`, `|v_theta| <= eps_bearing`. All slices have the same length.
#[derive(Debug, Clone, Copy)]
pub struct RangeBearingScan<'a> {
    /// Landmark ids (0-based, `< n_landmarks`); an id may repeat.
    pub ids: &'a [usize],
    /// Measured ranges (m).
    pub ranges: &'a [f64],
    /// Measured absolute bearings (rad).
    pub bearings: &'a [f64],
    /// Range bounds (>= 0).
    pub eps_range: &'a [f64],
    /// Bearing bounds (>= 0, rad).
    pub eps_bearing: &'a [f64],
}

impl<'a> RangeBearingScan<'a> {
    /// Number of measurements.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there is no measurement.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The measurements `range` (a sub-slice of every field).
    pub fn slice(&self, range: std::ops::Range<usize>) -> RangeBearingScan<'a> {
        RangeBearingScan {
            ids: &self.ids[range.clone()],
            ranges: &self.ranges[range.clone()],
            bearings: &self.bearings[range.clone()],
            eps_range: &self.eps_range[range.clone()],
            eps_bearing: &self.eps_bearing[range],
        }
    }

    fn validate(&self, n_landmarks: usize) -> Result<()> {
        self.validate_with(|j, id| {
            (id >= n_landmarks).then(|| {
                format!("ids: landmark id {id} at measurement {j} is out of range (the map has {n_landmarks} landmarks)")
            })
        })
    }

    /// Checks that `starts` splits the scan into `steps` steps (a log index, SPEC 5.3): one
    /// offset more than steps, non-decreasing from 0 to the number of measurements (step `k`
    /// is `starts[k]..starts[k + 1]`).
    pub(super) fn check_starts(&self, starts: &[usize], steps: usize) -> Result<()> {
        crate::check::length(starts.len(), steps + 1, "starts")?;
        if starts[0] != 0 || starts[steps] != self.len() || starts.windows(2).any(|w| w[0] > w[1]) {
            return Err(Error::Invalid(
                "starts: expected non-decreasing offsets from 0 to the number of measurements"
                    .into(),
            ));
        }
        Ok(())
    }

    /// Validates the lengths, then per measurement `j` its landmark id (`id_error(j, id)`:
    /// the message refusing it, [`Error::Invalid`]), the finiteness of its values and the
    /// signs of its bounds; the first failure in that order is the error. O(k).
    pub(super) fn validate_with(
        &self,
        id_error: impl Fn(usize, usize) -> Option<String>,
    ) -> Result<()> {
        let k = self.ids.len();
        for (len, what) in [
            (self.ranges.len(), "ranges"),
            (self.bearings.len(), "bearings"),
            (self.eps_range.len(), "eps_range"),
            (self.eps_bearing.len(), "eps_bearing"),
        ] {
            crate::check::length(len, k, what)?;
        }
        for j in 0..k {
            if let Some(message) = id_error(j, self.ids[j]) {
                return Err(Error::Invalid(message));
            }
            finite_scalar(self.ranges[j], "ranges")?;
            finite_scalar(self.bearings[j], "bearings")?;
            finite_scalar(self.eps_range[j], "eps_range")?;
            finite_scalar(self.eps_bearing[j], "eps_bearing")?;
            nonnegative(self.eps_range[j], "eps_range")?;
            nonnegative(self.eps_bearing[j], "eps_bearing")?;
        }
        Ok(())
    }
}

/// The displacements of a log: boxes `u(k) ± eps_u(k)` (G = I) or sets (e.g. from
/// [`super::odometry`]).
#[derive(Debug, Clone, Copy)]
pub enum Displacements<'a> {
    /// `u(k)` and its per-axis bounds `|w_i| <= eps_u_i`.
    Boxes {
        /// Displacements (world frame).
        u: &'a [Vector2<f64>],
        /// Their bounds.
        eps_u: &'a [Vector2<f64>],
    },
    /// One displacement set per step.
    Sets(&'a [Parallelogram]),
}

impl Displacements<'_> {
    fn len(&self) -> usize {
        match self {
            Displacements::Boxes { u, .. } => u.len(),
            Displacements::Sets(s) => s.len(),
        }
    }
}

/// A whole log for [`Slam::run`]: step `k` predicts with displacement `k` and then updates
/// with the measurements `starts[k]..starts[k+1]` of `measurements`.
#[derive(Debug, Clone, Copy)]
pub struct SlamLog<'a> {
    /// The K displacements.
    pub displacements: Displacements<'a>,
    /// `K + 1` non-decreasing offsets into `measurements`, from 0 to its length.
    pub starts: &'a [usize],
    /// Every measurement of the log, grouped by step.
    pub measurements: RangeBearingScan<'a>,
}

const NO_SLOT: u32 = u32::MAX;

/// A sector standing in for a measurement flagged before use.
const PLACEHOLDER: AnnularSector = AnnularSector::POINT;

/// Per-step working memory, sized once (no allocation per step).
#[derive(Debug, Clone)]
struct Scratch<S: SlamSet> {
    /// [`SlamSet::prepare`] of `M_L^j` per measurement.
    offsets: Vec<S::Offset>,
    /// The sectors `M_L^j` (filled only with the exact contraction on, its only reader).
    sectors: Vec<AnnularSector>,
    /// The measurements processed this step (all, or the `m_bar` nearest).
    order: Vec<usize>,
    /// SlamOutlier flag per measurement.
    flags: Vec<Option<SlamOutlierStage>>,
    /// The landmark set after measurement j (the latest one per landmark is committed).
    pending: Vec<Option<S>>,
    /// Per landmark: the measurement holding its latest pending set this step.
    slot: Vec<u32>,
}

impl<S: SlamSet> Scratch<S> {
    fn with_capacity(m: usize) -> Self {
        let cap = m.clamp(16, 1 << 20);
        Scratch {
            offsets: Vec::with_capacity(cap),
            sectors: Vec::with_capacity(cap),
            order: Vec::with_capacity(cap),
            flags: Vec::with_capacity(cap),
            pending: Vec::with_capacity(cap),
            slot: vec![NO_SLOT; m],
        }
    }

    /// Empties the per-measurement buffers for a new step (keeping their capacity).
    fn clear_measurements(&mut self) {
        self.offsets.clear();
        self.sectors.clear();
        self.flags.clear();
        self.order.clear();
    }
}

/// Set-membership SLAM with compass (SPEC 5): one planar set for the robot position and one
/// per landmark ((4.14)-(4.25)), boxes ([`super::BoxSlam`], Table 4.1) or parallelograms
/// ([`super::ParallelotopeSlam`], Table 4.2).
///
/// Guarantee: if the start is in the start set (the origin by default, SPEC 5.3), every
/// displacement error respects its bound, every prior contains its landmark and every
/// measurement used respects its bounds, then after every call the true robot position is in
/// [`Slam::robot`] and every bounded landmark is in its set.
///
/// Cost per update O(k) for k measurements (O(k log k) with `nearest`), independent of the
/// number of landmarks m; landmarks not seen cost nothing. Memory O(m). After construction
/// no call allocates, except a step with more measurements than ever before (the scratch
/// grows once), growing the map, and recording outliers.
#[derive(Debug, Clone)]
pub struct Slam<S: SlamSet> {
    pub(super) robot: S,
    pub(super) map: LandmarkMap<S>,
    pub(super) step: usize,
    pub(super) options: SlamOptions,
    pub(super) outliers: Vec<SlamOutlier>,
    scratch: Scratch<S>,
}

impl<S: SlamSet> Slam<S> {
    /// `n_landmarks` unbounded landmarks, the robot at the origin (SPEC 5.3).
    pub fn new(n_landmarks: usize, options: SlamOptions) -> Result<Self> {
        let origin = S::point(&Vector2::zeros())?;
        Self::with_start(origin, n_landmarks, options)
    }

    /// As [`Slam::new`] with the start set `start` (any set containing the true start).
    pub fn with_start(start: S, n_landmarks: usize, options: SlamOptions) -> Result<Self> {
        if options.nearest == Some(0) {
            return Err(Error::Invalid("nearest (m_bar) must be at least 1".into()));
        }
        if S::SHAPE == crate::Shape::Box && options.method != SlamMethod::Tight {
            return Err(Error::Invalid(
                "method: Table 4.2 is the parallelotope method (boxes run Table 4.1)".into(),
            ));
        }
        Ok(Slam {
            robot: start,
            map: LandmarkMap::unbounded(n_landmarks),
            step: 0,
            options,
            outliers: Vec::new(),
            scratch: Scratch::with_capacity(n_landmarks),
        })
    }

    pub(super) fn from_parts(
        robot: S,
        map: LandmarkMap<S>,
        step: usize,
        options: SlamOptions,
        outliers: Vec<SlamOutlier>,
    ) -> Result<Self> {
        let mut s = Self::with_start(robot, map.len(), options)?;
        s.map = map;
        s.step = step;
        s.outliers = outliers;
        Ok(s)
    }

    /// Give landmark `i` the prior set `prior` (replaces its current set; also the way to
    /// install a set obtained elsewhere, e.g. by map fusion).
    pub fn set_prior(&mut self, i: usize, prior: S) -> Result<()> {
        if i >= self.map.len() {
            return Err(Error::Invalid(format!(
                "landmark {i} is out of range (the map has {} landmarks)",
                self.map.len()
            )));
        }
        *self.map.slot_mut(i) = Some(prior);
        Ok(())
    }

    /// Replace the robot set (e.g. by a set that a team filter or a map fusion proved to
    /// contain the robot). The guarantee then rests on `robot` containing the true position.
    pub fn set_robot(&mut self, robot: S) {
        self.robot = robot;
    }

    /// Grow the map to `m` landmarks (new ones unbounded). Allocates; never shrinks.
    pub fn grow_landmarks(&mut self, m: usize) {
        self.map.grow(m);
        if self.scratch.slot.len() < m {
            self.scratch.slot.resize(m, NO_SLOT);
        }
    }

    /// The robot position set `R_p(k|k)`.
    pub fn robot(&self) -> &S {
        &self.robot
    }

    /// The set of landmark `i`, `None` when unbounded (or out of range).
    pub fn landmark(&self, i: usize) -> Option<&S> {
        self.map.get(i)
    }

    /// The landmark map.
    pub fn map(&self) -> &LandmarkMap<S> {
        &self.map
    }

    /// Number of landmarks m.
    pub fn n_landmarks(&self) -> usize {
        self.map.len()
    }

    /// Number of predictions made so far.
    pub fn step(&self) -> usize {
        self.step
    }

    /// The options.
    pub fn options(&self) -> SlamOptions {
        self.options
    }

    /// Every measurement flagged so far (robust mode), in order.
    pub fn outliers(&self) -> &[SlamOutlier] {
        &self.outliers
    }

    /// Step 1 of Tables 4.1 / 4.2 with G = I: `R_p <- R{R_p + u + B(0, eps_u)}` (Proposition
    /// 2.1 / Theorem 3.1, exact for both classes); landmarks unchanged (4.29). O(1).
    pub fn predict(&mut self, u: &Vector2<f64>, eps_u: &Vector2<f64>) -> Result<()> {
        let d = displacement_box(u, eps_u)?;
        self.robot = self.robot.add_box(&d)?;
        self.step += 1;
        Ok(())
    }

    /// Step 1 with a displacement set `P` (e.g. from [`super::odometry`]): `R_p <- R{R_p + P}`.
    pub fn predict_set(&mut self, displacement: &Parallelogram) -> Result<()> {
        self.robot = self.robot.add_parallelogram(displacement)?;
        self.step += 1;
        Ok(())
    }

    /// Steps 2-3 of Tables 4.1 / 4.2 for the measurements `z`. Returns the number of
    /// measurements flagged as outliers by this call (robust mode; always 0 in strict mode).
    ///
    /// Validation first (lengths, ids, finiteness, signs): a bad argument changes nothing. In
    /// strict mode an inconsistency gives [`Error::Empty`] (with the measurement's index and
    /// the step) and changes nothing either. Cost O(k) for k measurements.
    pub fn update(&mut self, z: &RangeBearingScan<'_>) -> Result<usize> {
        z.validate(self.map.len())?;
        let k = z.len();
        let robust = self.options.robust;
        let step = self.step;
        let fail = |e: Error, j: usize| e.at_measurement(j).at_step(step);
        let sc = &mut self.scratch;
        sc.clear_measurements();
        let contract = self.options.contract;
        // The sin_cos of the last half-angle (a scan's bearing bounds are usually equal).
        let mut half = (f64::NAN, (0.0, 0.0));
        for j in 0..k {
            // `z` is validated: only the sector's own checks (range + eps_range) remain.
            let (r, er) = (z.ranges[j], z.eps_range[j]);
            let sector = AnnularSector::from_checked(r, er, z.bearings[j], z.eps_bearing[j]);
            let (s, flag) = match sector {
                Ok(s) => (s, None),
                // Never read (flagged): any valid sector.
                Err(Error::Empty { .. }) if robust => (PLACEHOLDER, Some(SlamOutlierStage::Range)),
                Err(e) => return Err(fail(e, j)),
            };
            let h = s.half_angle();
            if h != half.0 {
                half = (h, h.sin_cos());
            }
            sc.offsets.push(S::prepare_with(&s, half.1));
            if contract {
                sc.sectors.push(s);
            }
            sc.flags.push(flag);
            sc.order.push(j);
        }
        if let Some(m_bar) = self.options.nearest {
            if k > m_bar {
                let r = z.ranges;
                sc.order.select_nth_unstable_by(m_bar - 1, |&a, &b| {
                    r[a].total_cmp(&r[b]).then(a.cmp(&b))
                });
                sc.order.truncate(m_bar);
                sc.order.sort_unstable();
            }
        }
        let robot = loop {
            // Step 2: R_p(k|k) = R_p(k|k-1) ∩ (∩_i R{R_li + R{M_R^i}}).
            let mut robot = self.robot.clone();
            if self.options.method == SlamMethod::Table42 {
                // Literally: P_CR accumulated over the landmarks, then one intersection. The
                // robot set is recomputed after each accepted P_CRi so that the measurement
                // that empties it is the one flagged (the final value is that of the table).
                let mut cr: Option<S> = None;
                for &j in &sc.order {
                    if sc.flags[j].is_some() {
                        continue;
                    }
                    let Some(l) = self.map.get(z.ids[j]) else {
                        continue;
                    };
                    let r = table42::robot_constraint(l, &sc.offsets[j]).and_then(|cri| {
                        let acc = match &cr {
                            None => cri,
                            Some(c) => table42::intersect(c, &cri)?,
                        };
                        let p = table42::intersect(&self.robot, &acc)?;
                        Ok((acc, p))
                    });
                    match r {
                        Ok((acc, p)) => {
                            cr = Some(acc);
                            robot = p;
                        }
                        Err(Error::Empty { .. }) if robust => {
                            sc.flags[j] = Some(SlamOutlierStage::Robot)
                        }
                        Err(e) => return Err(fail(e, j)),
                    }
                }
            }
            let tight = self.options.method == SlamMethod::Tight;
            for &j in sc.order.iter().filter(|_| tight) {
                if sc.flags[j].is_some() {
                    continue;
                }
                let Some(l) = self.map.get(z.ids[j]) else {
                    continue; // unbounded landmark: no constraint on the robot
                };
                let r = if contract {
                    // Transactional: the contraction may fail after the intersection.
                    let mut next = robot.clone();
                    next.intersect_sum(l, &sc.offsets[j], true)
                        .and_then(|_| contract_robot(&mut next, l, &sc.sectors[j]))
                        .map(|()| robot = next)
                } else {
                    // On error the robot set is unchanged (`SlamSet::intersect_sum`).
                    robot.intersect_sum(l, &sc.offsets[j], true)
                };
                match r {
                    Ok(()) => {}
                    Err(Error::Empty { .. }) if robust => {
                        sc.flags[j] = Some(SlamOutlierStage::Robot)
                    }
                    Err(e) => return Err(fail(e, j)),
                }
            }
            // Step 3: R_li(k|k) = R_li(k|k-1) ∩ R{R_p(k|k) + R{M_L^i}} (the first sighting of
            // an unbounded landmark gives R_p(k|k) + R{M_L^i}, SPEC 5.3).
            // Entry j is written before it is read (through `slot`, set this step): grow
            // only, no per-step clearing.
            if sc.pending.len() < k {
                sc.pending.resize(k, None);
            }
            let mut flagged = false;
            for &j in &sc.order {
                if sc.flags[j].is_some() {
                    continue;
                }
                let id = z.ids[j];
                let prev = match sc.slot[id] {
                    NO_SLOT => self.map.get(id).cloned(),
                    p => sc.pending[p as usize].clone(),
                };
                let offset = &sc.offsets[j];
                let first = prev.is_none();
                let res = match (self.options.method, prev) {
                    (SlamMethod::Tight, None) => S::enclose_sum(&robot, offset),
                    (SlamMethod::Tight, Some(mut l)) => {
                        l.intersect_sum(&robot, offset, false).map(|()| l)
                    }
                    (SlamMethod::Table42, prev) => {
                        table42::landmark_update(prev.as_ref(), &robot, offset)
                    }
                }
                .and_then(|mut l| {
                    if contract && !first {
                        contract_landmark(&mut l, &robot, &sc.sectors[j])?;
                    }
                    Ok(l)
                });
                let new = match res {
                    Ok(c) => c,
                    Err(Error::Empty { .. }) if robust && !first => {
                        sc.flags[j] = Some(SlamOutlierStage::Landmark);
                        flagged = true;
                        continue;
                    }
                    Err(e) => {
                        Self::reset_slots(sc, z);
                        return Err(fail(e, j));
                    }
                };
                sc.pending[j] = Some(new);
                sc.slot[id] = j as u32;
            }
            if !flagged {
                break robot;
            }
            // A measurement that empties a landmark's set must not constrain the robot
            // either: redo the step without it.
            Self::reset_slots(sc, z);
        };
        // Commit.
        self.robot = robot;
        let mut count = 0;
        for &j in &sc.order {
            let id = z.ids[j];
            if sc.slot[id] == j as u32 {
                *self.map.slot_mut(id) = sc.pending[j].take();
            }
        }
        Self::reset_slots(sc, z);
        for j in 0..k {
            if let Some(stage) = sc.flags[j] {
                count += 1;
                self.outliers.push(SlamOutlier {
                    step,
                    measurement: j,
                    landmark: z.ids[j],
                    stage,
                });
            }
        }
        Ok(count)
    }

    fn reset_slots(sc: &mut Scratch<S>, z: &RangeBearingScan<'_>) {
        for &j in &sc.order {
            sc.slot[z.ids[j]] = NO_SLOT;
        }
    }

    /// A whole log: for each step k, [`Slam::predict`] then [`Slam::update`], then
    /// `record(k, self)`. Validates the log's layout first. Each step is all-or-nothing: on
    /// an error the state is that after step k-1 and the error names step and measurement.
    pub fn run(&mut self, log: &SlamLog<'_>, mut record: impl FnMut(usize, &Self)) -> Result<()> {
        let steps = log.displacements.len();
        if let Displacements::Boxes { eps_u, .. } = log.displacements {
            crate::check::length(eps_u.len(), steps, "eps_u")?;
        }
        log.measurements.check_starts(log.starts, steps)?;
        log.measurements.validate(self.map.len())?;
        for k in 0..steps {
            let (robot, step) = (self.robot.clone(), self.step);
            let z = log.measurements.slice(log.starts[k]..log.starts[k + 1]);
            let r = match log.displacements {
                Displacements::Boxes { u, eps_u } => self.predict(&u[k], &eps_u[k]),
                Displacements::Sets(d) => self.predict_set(&d[k]),
            }
            .and_then(|_| self.update(&z));
            if let Err(e) = r {
                self.robot = robot;
                self.step = step;
                return Err(e.at_step(step));
            }
            record(k, self);
        }
        Ok(())
    }
}

/// `robot <- R{robot ∩ (P ∩ (L - hull(Q)))}` (the exact contraction on bounding boxes).
fn contract_robot<S: SlamSet>(robot: &mut S, l: &S, s: &AnnularSector) -> Result<()> {
    let (pb, _) = super::contract::contract_pair(&robot.bounding_box(), &l.bounding_box(), s)?;
    robot.intersect_in_place(&S::from_box(&pb))
}

/// `l <- R{l ∩ (L ∩ (P + hull(Q)))}`.
fn contract_landmark<S: SlamSet>(l: &mut S, robot: &S, s: &AnnularSector) -> Result<()> {
    let (_, lb) = super::contract::contract_pair(&robot.bounding_box(), &l.bounding_box(), s)?;
    l.intersect_in_place(&S::from_box(&lb))
}

/// The box `B(u, eps_u)` of a displacement and its per-axis bounds (validated).
pub(crate) fn displacement_box(u: &Vector2<f64>, eps_u: &Vector2<f64>) -> Result<Box2> {
    finite_scalar(u.x, "u")?;
    finite_scalar(u.y, "u")?;
    finite_scalar(eps_u.x, "eps_u")?;
    finite_scalar(eps_u.y, "eps_u")?;
    nonnegative(eps_u.x, "eps_u")?;
    nonnegative(eps_u.y, "eps_u")?;
    Box2::from_center(*u, *eps_u)
}
