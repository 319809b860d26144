//! Set-valued map fusion by LP (SPEC 6.2) and the team filter (SPEC 6.1).
//!
//! - [`BoxMap`]: N features (robots first, then landmarks), each a box; infinite bounds mean
//!   "not seen".
//! - [`fuse_maps`]: the two LPs (5.5)-(5.7) with clarabel (or exactly through their dual, an
//!   assignment problem: [`fuse_maps_with`], [`FusionMethod`]); [`find_inconsistency`] names the
//!   contradictory feature pair; [`fusion_statistics`] the total uncertainty and reductions.
//! - [`contains_up_to_translation`] / [`translation_to`]: the soundness criterion of a map.
//! - [`TeamSlam`]: the team filter (steps 1-4) with boxes; [`self_centered_map`] builds the
//!   single-robot maps the team is initialized from.

mod assignment;
mod containment;
mod lp_fusion;
mod map;
mod team;

pub use containment::{contains_up_to_translation, translation_to};
pub use lp_fusion::{
    find_inconsistency, fuse_maps, fuse_maps_with, fusion_statistics, reduction_pct, Fusion,
    FusionMethod, FusionStats, Inconsistency,
};
pub use map::BoxMap;
pub use team::{self_centered_map, RangeBearing, Target, TeamOutlier, TeamOutlierStage, TeamSlam};
