//! # smest-core
//!
//! Guaranteed (set-membership) state estimation under unknown-but-bounded noise: every set this
//! crate returns contains the true state whenever the noise respects its bounds (see
//! `SPEC.md`, section 0). Pure Rust on nalgebra; no Python.
//!
//! - Sets: [`IntervalBox`] (orthotope), [`Parallelotope`], [`Strip`], [`Zonotope`] (parpolygon).
//! - Kernels: Proposition 2.1 ([`IntervalBox::time_update`]), Theorem 2.5 ([`Parallelotope::absorb`],
//!   [`Zonotope::to_parallelotope`]), Theorem 3.1 ([`sum_parallelograms`]), Theorem 2.6
//!   ([`Parallelotope::intersect_strip`], [`IntervalBox::intersect_strip`]), Lemma 6.1
//!   ([`Parallelotope::bounding_box`]), Proposition 3.1 ([`Parallelotope::tighten`]).
//! - The recursive filter (2.20)-(2.21): [`LinearSetFilter`]; its exact batch reference, the
//!   certified interval hull of the feasible set by LP over the whole history: [`batch_hull`].
//! - Time to contact (SPEC 7): [`ttc`] — closed B-splines and the shape space, the contour
//!   models, the guaranteed [`ContourTracker`], Theorem 6.1 ([`tau_bounds`]), the Kalman
//!   baseline, synthetic frames and the edge search.
//! - Map fusion by LP (SPEC 6.2, [`fuse_maps`]) and the team filter (SPEC 6.1, [`TeamSlam`]):
//!   module [`fusion`].
//! - Set-membership SLAM (SPEC 5, Tables 4.1-4.2): [`BoxSlam`], [`ParallelotopeSlam`]
//!   ([`slam`]: robust mode, odometry helper, checkpoints).
//! - Localization from visual angles and pose estimation (SPEC 3-4): [`localization`]
//!   ([`VisualAngleLocalizer`], [`PoseEstimator`], [`box_ring_update`]).
//!
//! ## Vocabulary
//!
//! - Sets: [`IntervalBox`] (named so that it does not shadow `std::boxed::Box`; [`Box2`] is the
//!   planar one), [`Parallelotope`] ([`Parallelogram`] in the plane), [`Zonotope`], [`Strip`];
//!   every set has `center()`. The class R a method keeps is one [`Shape`].
//! - Measurements: [`RangeBearing`] is one range-bearing measurement (observer, target, range,
//!   bearing and their bounds; SPEC 5-6). [`slam::RangeBearingScan`] is the batch of one SLAM
//!   step (the one robot to landmarks) as parallel slices, so that numpy arrays pass without a
//!   copy.
//! - Outliers (robust modes): one record per method, since they name different things, with
//!   the same field names — `step` (the filter's step or update count), `measurement` (index in
//!   the batch) and `stage` (which step of the method flagged it):
//!   [`slam::SlamOutlier`] / [`slam::SlamOutlierStage`] (Tables 4.1-4.2, a landmark),
//!   [`fusion::TeamOutlier`] / [`fusion::TeamOutlierStage`] (SPEC 6.1, observer and target),
//!   [`localization::AngleOutlier`] (SPEC 3, a landmark pair, no stage: it always emptied the
//!   position set).
//!
//! Every type is generic over the nalgebra dimension `D`: `Dyn` for any n, `U2` for the
//! allocation-free planar fast path ([`Box2`], [`Parallelogram`]).
//! Floating point: see [`rounding`] for the outward-rounding policy.

// Index loops mirror the SPEC's formulas (sums over i, j); keep them readable.
#![deny(missing_docs)]
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

pub mod batch_hull;
mod check;
mod error;
pub mod filter;
pub mod fusion;
mod linalg;
pub mod localization;
pub mod lp;
pub mod rounding;
pub mod sector;
mod sets;
mod shape;
pub mod slam;
pub mod ttc;

pub use batch_hull::{batch_hull, BatchHull};
pub use error::{Error, Result};
pub use filter::{LinearModel, LinearSetFilter, StateSet};
pub use fusion::{
    contains_up_to_translation, fuse_maps, BoxMap, Fusion, RangeBearing, Target, TeamSlam,
};
pub use linalg::MAX_VERTEX_DIM;
pub use localization::{
    box_ring_update, parallelogram_ring_update, AngleInterval, PoseEstimator, Ring,
    VisualAngleLocalizer,
};
pub use sector::{wrap_angle, AnnularSector};
pub use sets::constrained_zonotope::filter::{
    CzLimits, DEFAULT_CONSTRAINTS_PER_DIM, DEFAULT_ORDER as CZ_DEFAULT_ORDER,
};
pub use sets::constrained_zonotope::ConstrainedZonotope;
pub use sets::interval_box::{Box2, IntervalBox};
pub use sets::parallelotope::{sum_parallelograms, Parallelogram, Parallelotope};
pub use sets::strip::Strip;
pub use sets::zonotope::filter::{
    zonotope_intersect_strip, zonotope_reduce, zonotope_time_update, DEFAULT_ORDER,
};
pub use sets::zonotope::{Zonotope, MAX_VOLUME_SUBSETS};
pub use shape::Shape;
pub use slam::{BoxSlam, ParallelotopeSlam, Slam, SlamMethod, SlamOptions};
pub use ttc::{tau_bounds, ContourTracker, ShapeSpace, TauBounds};

pub use nalgebra;
