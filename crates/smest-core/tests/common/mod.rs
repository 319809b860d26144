//! Shared helpers of the smest-core integration tests (SPEC section 9).
//!
//! - [`gen`]: seeded random data (systems, sets, strips) with a mixture of "special" values.
//! - [`exact`]: compensated arithmetic, exact zonotope points and an exact LP over
//!   cube ∩ slab, so that the points the tests feed to `contains` are the exact points of
//!   the exact set, rounded once (no test-side rounding can be blamed on the crate).
//! - [`oracle`]: brute-force references (vertex bounding boxes, candidate volumes, LPs).
//! - [`check`]: the containment checks (complete for nondegenerate results: the exact set's
//!   extreme point in the direction of every face of the result).
//!
//! # Case counts
//!
//! Every property runs `cases_for(cost)` = `SMEST_CASES / cost` cases (at least 1), where
//! `SMEST_CASES` is an environment variable (default [`DEFAULT_CASES`] = 2000) and `cost` is
//! the relative cost of one case of that property (1 for cheap kernels, more for vertex
//! enumeration in high dimension, LPs and long filter runs). A soundness property runs
//! `soundness_cases(cost)`: the same, but at least [`MIN_SOUNDNESS_CASES`] = 1000 (or
//! `SMEST_CASES` when that is smaller), and a costly one runs at a smaller size by default
//! (`sized(default, deep)`: e.g. 40 filter steps instead of 1000) and at its full size in the
//! deep run. The gate runs the tests in release (`cargo test --workspace --release`).
//!
//! The deep run is `make deep`: `SMEST_CASES=1000000 cargo test -p smest-core --release`
//! ([`deep`] is true from [`DEEP_CASES`] cases on).
//!
//! The proptest RNG seed is fixed (`SMEST_SEED`, default [`DEFAULT_SEED`]), so every run is
//! reproducible; set `SMEST_SEED` to explore other cases.
#![allow(dead_code)]

pub mod check;
pub mod exact;
pub mod gen;
pub mod linsys;
pub mod oracle;

use proptest::test_runner::{Config as ProptestConfig, RngSeed};

/// Default base number of cases (the cheap properties run this many).
pub const DEFAULT_CASES: u32 = 2000;
/// Default proptest seed.
pub const DEFAULT_SEED: u64 = 0x5e7_e571;

/// Least default number of cases of a soundness property (SPEC 9: thousands of cases).
pub const MIN_SOUNDNESS_CASES: u32 = 1000;
/// From this `SMEST_CASES` on, costly properties run at their full size ([`sized`]).
pub const DEEP_CASES: u32 = 100_000;

/// The base number of cases: `SMEST_CASES` or [`DEFAULT_CASES`].
pub fn cases() -> u32 {
    std::env::var("SMEST_CASES")
        .ok()
        .and_then(|s| s.trim().parse::<u32>().ok())
        .unwrap_or(DEFAULT_CASES)
}

/// Number of cases of a property whose cases cost `cost` times a cheap one.
pub fn cases_for(cost: u32) -> u32 {
    (cases() / cost.max(1)).max(1)
}

/// Number of cases of a soundness property of relative cost `cost`: [`cases_for`], but at
/// least [`MIN_SOUNDNESS_CASES`] (or `SMEST_CASES`, when that is smaller).
pub fn soundness_cases(cost: u32) -> u32 {
    cases_for(cost).max(cases().min(MIN_SOUNDNESS_CASES))
}

/// Whether this is a deep run (`SMEST_CASES` >= [`DEEP_CASES`]).
pub fn deep() -> bool {
    cases() >= DEEP_CASES
}

/// The size of a costly case: `default` normally, `full` in the deep run.
pub fn sized(default: usize, full: usize) -> usize {
    if deep() {
        full
    } else {
        default
    }
}

/// The proptest configuration of a property of relative cost `cost` (seeded, no
/// failure-persistence files in the source tree).
pub fn config(cost: u32) -> ProptestConfig {
    with_cases(cases_for(cost))
}

/// [`config`] of a soundness property: [`soundness_cases`] cases.
pub fn soundness_config(cost: u32) -> ProptestConfig {
    with_cases(soundness_cases(cost))
}

fn with_cases(cases: u32) -> ProptestConfig {
    let mut c = ProptestConfig::with_cases(cases);
    let seed = std::env::var("SMEST_SEED")
        .ok()
        .and_then(|s| s.trim().parse::<u64>().ok())
        .unwrap_or(DEFAULT_SEED);
    c.rng_seed = RngSeed::Fixed(seed);
    c.failure_persistence = None;
    c.max_shrink_iters = 64;
    c
}

/// Whether every entry is finite (no NaN may escape an `Ok`).
pub fn all_finite<'a>(it: impl IntoIterator<Item = &'a f64>) -> bool {
    it.into_iter().all(|x| x.is_finite())
}
