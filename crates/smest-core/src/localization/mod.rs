//! Localization in a known map from visual angles (SPEC 3) and pose estimation (SPEC 4).
//!
//! - [`ring`]: thickened rings C_ij of signed visual angles (absolute and relative bounds) and
//!   [`AngleInterval`] (intervals on the circle).
//! - [`box_ring_update`]: Lemma 3.2 / Theorem 3.2, the exact B{B ∩ C}.
//! - [`parallelogram_ring_update`]: Lemma 3.3 / Proposition 3.1 fixed-shape tightening and the
//!   reshaping strip (3.24) combined by Theorem 2.6.
//! - [`exact_region`]: certified outer and inner boxes of the exact feasible set (the E1
//!   reference) by interval evaluation of the visual angle on quadtree cells.
//! - [`VisualAngleLocalizer`]: motion (3.1), all pairs per step (3.12), strict or robust
//!   (outlier-skipping) mode.
//! - [`PoseEstimator`]: SPEC 4, pose box, heading interval (3.32), refinement (3.34)-(3.37).

/// The getters `step`, `robust` and `outliers` of an angle estimator, read from its fields of
/// those names (the bookkeeping [`VisualAngleLocalizer`] and [`PoseEstimator`] share); the
/// argument is the documentation of `outliers`.
macro_rules! angle_bookkeeping_getters {
    ($outliers_doc:literal) => {
        /// Predictions made so far.
        pub fn step(&self) -> usize {
            self.step
        }

        /// Whether inconsistent measurements are skipped (robust) rather than reported
        /// (strict).
        pub fn robust(&self) -> bool {
            self.robust
        }

        #[doc = $outliers_doc]
        pub fn outliers(&self) -> &[AngleOutlier] {
            &self.outliers
        }
    };
}

mod box_update;
pub mod exact_region;
mod extent;
mod localizer;
mod parallelotope_update;
mod pose;
mod refine;
pub mod ring;

pub use box_update::box_ring_update;
pub use exact_region::{
    classify_cell, exact_region, exact_region_of_pairs, Cell, CellVerdict, ExactRegion,
    RegionOptions,
};
pub use localizer::{AngleOutlier, LocalizerSet, PairMeasurement, VisualAngleLocalizer};
pub use parallelotope_update::parallelogram_ring_update;
pub use pose::{heading_interval, PoseEstimator};
pub use refine::{refine_lp, refine_lp_with, refine_sequential, RefineMode, RefineParams, Wedge};
pub use ring::{relative_interval, visual_angle, AngleInterval, Ring};
