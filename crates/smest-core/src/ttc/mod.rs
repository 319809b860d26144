//! Guaranteed time to contact from a tracked contour (SPEC 7).
//!
//! - [`bspline`]: closed uniform B-splines of degree h, the area matrix S (6.17), the metric H.
//! - [`shape_space`]: the affine shape space W, its H-weighted pseudo-inverse M, the area and
//!   area rate (6.17)-(6.21).
//! - [`model`]: the random walk (6.12) and the uniform-approach model (6.13), discretized.
//! - [`remainder`]: the guaranteed mode of (6.13), its linearization remainder bounded over the
//!   current set under stated physical bounds.
//! - [`tracker`]: the guaranteed tracker (box / parallelotope filter, contour-point or normal
//!   measurements, model invalidation).
//! - [`tau`]: Theorem 6.1 bounds on tau = 2 A / A_dot over B{P} (Lemma 6.1), Gray-code vertices.
//! - [`kalman`]: the Kalman baseline of SPEC 7.4 (two covariance matchings).
//! - [`image`]: synthetic frames of an approached planar object.
//! - [`edges`]: the edge search along the normals and the frame step of both trackers.
//! - [`edge_certificate`]: the certified edge bound (crossing interval and tangential slip).

pub mod bspline;
pub mod chi2;
pub mod edge_certificate;
pub mod edges;
mod gray_image;
pub mod image;
mod interval;
pub mod kalman;
pub mod model;
pub mod remainder;
pub mod shape_space;
pub mod tau;
pub mod tracker;

pub use bspline::ClosedBSpline;
pub use edge_certificate::SceneBounds;
pub use edges::{EdgeBound, EdgeSearch};
pub use model::{MotionModel, StateLayout};
pub use remainder::{ApproachBounds, ModelError};
pub use shape_space::ShapeSpace;
pub use tau::{tau_bounds, TauBounds, TauEvaluator};
pub use tracker::{ContourTracker, NormalColumns, TrackerConfig, TtcEstimate};
