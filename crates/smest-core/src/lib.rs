//! # smest-core
//!
//! Guaranteed (set-membership) state estimation under unknown-but-bounded noise: every set this
//! crate returns contains the true state whenever the noise respects its bounds (see
//! `SPEC.md`, section 0). Pure Rust on nalgebra; no Python.
//!
//! - Sets: [`Box`] (orthotope), [`Parallelotope`], [`Strip`], [`Zonotope`] (parpolygon).
//! - Kernels: Proposition 2.1 ([`Box::time_update`]), Theorem 2.5 ([`Parallelotope::absorb`],
//!   [`Zonotope::to_parallelotope`]), Theorem 3.1 ([`sum_parallelograms`]), Theorem 2.6
//!   ([`Parallelotope::intersect_strip`], [`Box::intersect_strip`]), Lemma 6.1
//!   ([`Parallelotope::bounding_box`]), Proposition 3.1 ([`Parallelotope::tighten`]).
//! - The recursive filter (2.20)-(2.21): [`LinearSetFilter`].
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
//! Every type is generic over the nalgebra dimension `D`: `Dyn` for any n, `U2` for the
//! allocation-free planar fast path ([`Box2`], [`Parallelogram`]).
//! Floating point: see [`rounding`] for the outward-rounding policy.

// Index loops mirror the SPEC's formulas (sums over i, j); keep them readable.
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

mod boxset;
mod check;
mod checkpoint;
mod error;
pub mod filter;
pub mod fusion;
pub mod localization;
pub mod lp;
mod parallelotope;
mod planar;
pub mod rounding;
pub mod sector;
pub mod slam;
mod strip;
pub mod ttc;
mod zonotope;
pub mod zonotope_filter;

pub use boxset::{Box, Box2, MAX_VERTEX_DIM};
pub use error::{Error, Result};
pub use filter::{LinearModel, LinearSetFilter, SetShape, StateSet};
pub use fusion::{
    contains_up_to_translation, fuse_maps, BoxMap, Fusion, RangeBearing, Target, TeamSlam,
};
pub use localization::{
    box_ring_update, parallelogram_ring_update, AngleInterval, PoseEstimator, Ring,
    VisualAngleLocalizer,
};
pub use parallelotope::{Parallelogram, Parallelotope};
pub use planar::sum_parallelograms;
pub use sector::{wrap_angle, AnnularSector};
pub use slam::{BoxSlam, ParallelotopeSlam, Slam, SlamOptions};
pub use strip::Strip;
pub use ttc::{tau_bounds, ContourTracker, ShapeSpace, TauBounds};
pub use zonotope::Zonotope;
pub use zonotope_filter::{zonotope_intersect_strip, zonotope_time_update, DEFAULT_ORDER};

pub use nalgebra;
