//! Time to contact, the image measurement stage (SPEC 7.2 "From images").
//!
//! - `certified_intervals_contain_the_true_crossing` (soundness of the certified edge bound):
//!   on rendered frames of the E9 scene — random times over the whole approach, both sequences
//!   and a random target, with and without pixel noise, predicted contours off by a few pixels
//!   and a few percent, the set a box around the prediction that contains the truth — every
//!   certified interval contains the crossing of the true contour with the searched normal, and
//!   the true curve point at the same parameter is inside the interval widened by the slip (the
//!   measurement the tracker uses): strict, on every edge of every case. 24 frames at random
//!   times are rendered once; each of the (at least 1,000) cases draws one, a random prediction
//!   and random parameters. How many of the 32 edges are certified is a measured quantile, not
//!   a guarantee: at `SMEST_CASES` = 10^5, 2 cases of 10^5 certify fewer than 16 (14 and 15)
//!   and 1.33% fewer than 24 (84% certify all 32); asserted: fewer than 16 on at most 10^-4 of
//!   the cases, fewer than 24 on at most 3% (at least one case allowed, so the claims hold at
//!   any depth and fail when the rate is exceeded). `certified_bound_tightness` reports
//!   (`--nocapture`) the distribution of the certified half-widths against the errors of the
//!   strongest step and asserts they are not absurdly loose (median <= 1.5 px, 95th percentile
//!   <= 4 px).
//! - `stated_bound_holds_on_rendered_frames`: the former stated 1 px bound (an explicit option,
//!   an assumption) on the same frames at full resolution, for both quantities it is used for
//!   (distance to the contour, normal error), as measured quantiles: at `SMEST_CASES` = 10^5
//!   (10^4 cases), the bound is exceeded on 5 frames of 10^4 (normal error: 99.9% quantile of
//!   the per-frame largest 0.97 px, 99.99% 1.06 px, max 1.14 px; distance to the contour max
//!   0.73 px) and every case finds all 32 edges; asserted: exceeded on at most 0.2% of the
//!   cases, fewer than 28 of 32 edges on at most 0.1%.

mod common;
mod ttc_common;

use common::{config, soundness_config};
use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, TestRunner};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::ttc::image::{measure_edges, search_edges, ApproachScene, EdgeSearch, GrayImage};
use smest_core::ttc::{ShapeSpace, StateLayout};
use smest_core::{IntervalBox, StateSet};
use std::cell::RefCell;
use std::sync::OnceLock;
use ttc_common::{distance_to_curve, scene};

const M: usize = 8;
/// Frames rendered for the properties (random times, the three targets, with and without
/// noise).
const FRAMES_RENDERED: u64 = 24;

/// A rendered frame of the E9 scene.
struct Frame {
    sc: ApproachScene,
    t: f64,
    sp: ShapeSpace,
    img: GrayImage,
    q_true: [f64; 6],
}

/// The frame of `seed`: a random time over the whole approach, target `which` (centered, a
/// point of the outline, random), with or without pixel noise.
fn render_frame(seed: u64, which: usize, noisy: bool) -> Frame {
    let mut rng = StdRng::seed_from_u64(seed);
    let target = match which {
        0 => (0.0, 0.0),
        1 => (0.63, 0.05),
        _ => (rng.random_range(-0.5..0.5), rng.random_range(-0.3..0.3)),
    };
    let sc = scene(target, if noisy { 0.02 } else { 0.0 });
    let t = rng.random_range(0.0..10.0);
    let (tx, ty) = sc.contour_control_points(0.0).unwrap();
    let sp = ShapeSpace::new(&tx, &ty, 3).unwrap();
    let (cx, cy) = sc.contour_control_points(t).unwrap();
    let q_true = sp.shape_of(&cx, &cy).unwrap();
    let img = sc.render(t, seed).unwrap();
    Frame {
        sc,
        t,
        sp,
        img,
        q_true,
    }
}

/// Frames rendered once and shared by the properties (a case varies the prediction and the
/// parameters; rendering is the costly part).
fn frames() -> &'static [Frame] {
    static FRAMES: OnceLock<Vec<Frame>> = OnceLock::new();
    FRAMES.get_or_init(|| {
        (0..FRAMES_RENDERED)
            .map(|k| render_frame(1000 + k, (k % 3) as usize, k % 2 == 0))
            .collect()
    })
}

/// A predicted shape off the truth by a few pixels and a few percent.
fn predicted(q_true: &[f64; 6], rng: &mut StdRng) -> [f64; 6] {
    let mut q = *q_true;
    q[0] += rng.random_range(-3.0..3.0);
    q[1] += rng.random_range(-3.0..3.0);
    for v in &mut q[2..4] {
        *v *= 1.0 + rng.random_range(-0.03..0.03);
    }
    for v in &mut q[4..6] {
        *v += rng.random_range(-0.01..0.01);
    }
    q
}

/// 32 parameters, evenly spaced from the phase `phase` (in spans).
fn params(phase: f64) -> Vec<f64> {
    (0..32)
        .map(|k| (k as f64 + phase) * M as f64 / 32.0)
        .collect()
}

/// A 12-state box around the predicted q that contains the true q (rates arbitrary).
fn set_around(q: &[f64; 6], q_true: &[f64; 6]) -> StateSet {
    let mut c = vec![0.0; 12];
    let mut h = vec![0.1; 12];
    for i in 0..6 {
        c[i] = q[i];
        let floor = if i < 2 { 0.5 } else { 0.005 };
        h[i] = (q[i] - q_true[i]).abs() * 1.2 + floor;
    }
    StateSet::Box(IntervalBox::from_center(c.into(), h.into()).unwrap())
}

/// The crossing of the true contour (control points cx, cy) with the line p + r n near the
/// parameter u: t . (c(xi) - p) = 0 by bisection on [u - 0.3, u + 0.3] (t = rot90(n)); the
/// offset r.
fn true_crossing(
    sp: &ShapeSpace,
    cx: &[f64],
    cy: &[f64],
    u: f64,
    p: (f64, f64),
    n: (f64, f64),
) -> f64 {
    let t = (-n.1, n.0);
    let s = |xi: f64| {
        let c = sp.spline().point(cx, cy, xi).unwrap();
        (
            t.0 * (c.0 - p.0) + t.1 * (c.1 - p.1),
            n.0 * (c.0 - p.0) + n.1 * (c.1 - p.1),
        )
    };
    let (mut a, mut b) = (u - 0.3, u + 0.3);
    assert!(
        s(a).0 < 0.0 && s(b).0 > 0.0,
        "no crossing bracketed at u = {u}"
    );
    for _ in 0..80 {
        let m = 0.5 * (a + b);
        if s(m).0 < 0.0 {
            a = m;
        } else {
            b = m;
        }
    }
    s(0.5 * (a + b)).1
}

/// [certified half-width, |strongest step - crossing|, |certified mid - crossing|, interval
/// half-width, slip] per edge of one frame and prediction, after asserting containment.
fn check_frame(
    f: &Frame,
    seed: u64,
    phase: f64,
    min_edges: usize,
) -> Result<Vec<[f64; 5]>, TestCaseError> {
    let mut rng = StdRng::seed_from_u64(seed);
    let q = predicted(&f.q_true, &mut rng);
    let (cx, cy) = f.sc.contour_control_points(f.t).unwrap();
    let set = set_around(&q, &f.q_true);
    let opts = EdgeSearch::certified(f.sc.scene_bounds());
    let u = params(phase);
    let edges = search_edges(&f.img, &f.sp, StateLayout::Full12, &q, &set, &u, &opts).unwrap();
    let t = f.t;
    prop_assert!(
        edges.len() >= min_edges,
        "t = {t}: only {} certified edges",
        edges.len()
    );
    let mut out = Vec::new();
    for e in &edges {
        let p = (
            e.point.0 - e.offset * e.normal.0,
            e.point.1 - e.offset * e.normal.1,
        );
        let r = true_crossing(&f.sp, &cx, &cy, e.param, p, e.normal);
        let (lo, hi) = e.interval;
        prop_assert!(
            lo <= r && r <= hi,
            "t = {t}, u = {}: crossing {r} outside [{lo}, {hi}]",
            e.param
        );
        let c = f.sp.spline().point(&cx, &cy, e.param).unwrap();
        let ((zx, zy), b) = e.normal_measurement();
        let nd = (e.normal.0 * (c.0 - zx) + e.normal.1 * (c.1 - zy)).abs();
        prop_assert!(nd <= b, "t = {t}, u = {}: normal error {nd} > {b}", e.param);
        out.push([
            b,
            (e.offset - r).abs(),
            (0.5 * (lo + hi) - r).abs(),
            0.5 * (hi - lo),
            e.slip,
        ]);
    }
    Ok(out)
}

/// Run `cases` proptest cases of `strategy` (seeded, shrinking on a failure as `proptest!`
/// does) and collect what each passing case returns, for the quantile claims.
fn run_collecting<S: Strategy, T>(
    config: ProptestConfig,
    strategy: S,
    case: impl Fn(S::Value) -> Result<T, TestCaseError>,
) -> Vec<T> {
    let out = RefCell::new(Vec::new());
    let mut runner = TestRunner::new(config);
    if let Err(e) = runner.run(&strategy, |v| {
        out.borrow_mut().push(case(v)?);
        Ok(())
    }) {
        panic!("{e}");
    }
    out.into_inner()
}

/// Assert the quantile claim "at most `rate` of the `n` cases are `what`" (`rare` of them) and
/// report the count. At least one case is always allowed, so the claim holds at any depth; it
/// fails as soon as the rate is exceeded on a sample that can show it.
fn assert_rare(what: &str, rare: usize, n: usize, rate: f64) {
    let allowed = ((rate * n as f64).ceil() as usize).max(1);
    eprintln!("{what}: {rare} of {n} cases (claim: at most {rate:e} of them, here {allowed})");
    assert!(
        rare <= allowed,
        "{what}: {rare} of {n} cases, more than {rate:e} of them"
    );
}

/// Cases with fewer than [`MIN_CERTIFIED`] of 32 certified edges: at most this share.
const FEW_CERTIFIED_RATE: f64 = 1e-4;
/// The count of [`FEW_CERTIFIED_RATE`].
const MIN_CERTIFIED: usize = 16;
/// Cases with fewer than [`TYPICAL_CERTIFIED`] certified edges: at most this share.
const UNTYPICAL_CERTIFIED_RATE: f64 = 0.03;
/// The count of [`UNTYPICAL_CERTIFIED_RATE`].
const TYPICAL_CERTIFIED: usize = 24;

#[test]
fn certified_intervals_contain_the_true_crossing() {
    let strategy = (0..FRAMES_RENDERED as usize, any::<u64>(), 0.0..1.0f64);
    // Soundness is asserted on every edge of every case (strict); the counts are collected.
    let counts = run_collecting(soundness_config(1), strategy, |(k, seed, phase)| {
        Ok(check_frame(&frames()[k], seed, phase, 0)?.len())
    });
    let n = counts.len();
    let mut hist = std::collections::BTreeMap::new();
    for &c in &counts {
        *hist.entry(c).or_insert(0usize) += 1;
    }
    eprintln!("{n} cases, certified edges per case (of 32): {hist:?}");
    let below = |k: usize| counts.iter().filter(|&&c| c < k).count();
    assert_rare(
        &format!("fewer than {MIN_CERTIFIED} certified edges"),
        below(MIN_CERTIFIED),
        n,
        FEW_CERTIFIED_RATE,
    );
    assert_rare(
        &format!("fewer than {TYPICAL_CERTIFIED} certified edges"),
        below(TYPICAL_CERTIFIED),
        n,
        UNTYPICAL_CERTIFIED_RATE,
    );
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

#[test]
fn certified_bound_tightness() {
    let mut rows = Vec::new();
    for (k, f) in frames().iter().enumerate() {
        rows.extend(check_frame(f, k as u64, 0.0, 24).unwrap());
    }
    let col = |k: usize| -> Vec<f64> { rows.iter().map(|r| r[k]).collect() };
    let qs = [0.05, 0.5, 0.95, 1.0];
    let line = |mut v: Vec<f64>| {
        qs.map(|q| format!("{:.3}", quantile(&mut v, q)))
            .join(" / ")
    };
    eprintln!("{} edges, quantiles 5% / 50% / 95% / max (px):", rows.len());
    eprintln!("  certified half-width (interval + slip): {}", line(col(0)));
    eprintln!("    of which the interval's half-width:  {}", line(col(3)));
    eprintln!("    of which the slip:                   {}", line(col(4)));
    eprintln!("  |strongest step - true crossing|:       {}", line(col(1)));
    eprintln!("  |certified center - true crossing|:    {}", line(col(2)));
    let mut b = col(0);
    assert!(quantile(&mut b, 0.5) <= 1.5 && quantile(&mut b, 0.95) <= 4.0);
}

/// Cases where the stated 1 px bound is exceeded by some edge (distance to the contour or
/// normal error): at most this share.
const STATED_BOUND_BROKEN_RATE: f64 = 2e-3;
/// Cases with fewer than 28 of 32 edges found by the plain search: at most this share.
const FEW_EDGES_RATE: f64 = 1e-3;

#[test]
fn stated_bound_holds_on_rendered_frames() {
    let strategy = (0..FRAMES_RENDERED as usize, any::<u64>());
    // Per case: (edges found, largest distance to the contour, largest normal error).
    let rows = run_collecting(config(10), strategy, |(k, seed)| {
        let f = &frames()[k];
        let q = predicted(&f.q_true, &mut StdRng::seed_from_u64(seed));
        let (cx, cy) = f.sc.contour_control_points(f.t).unwrap();
        let u = params(0.0);
        let opts = EdgeSearch::default();
        let edges = measure_edges(&f.img, &f.sp, &q, &u, &vec![15.0; u.len()], &opts).unwrap();
        let (mut d_max, mut nd_max) = (0.0f64, 0.0f64);
        for e in &edges {
            let c = f.sp.spline().point(&cx, &cy, e.param).unwrap();
            let nd = (e.normal.0 * (e.point.0 - c.0) + e.normal.1 * (e.point.1 - c.1)).abs();
            d_max = d_max.max(distance_to_curve(&f.sp, &cx, &cy, e.point));
            nd_max = nd_max.max(nd);
        }
        Ok((edges.len(), d_max, nd_max))
    });
    let n = rows.len();
    let mut d: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let mut nd: Vec<f64> = rows.iter().map(|r| r.2).collect();
    eprintln!("{n} cases; per case the largest error, quantiles 50% / 99% / 99.9% / max (px):");
    let line = |v: &mut Vec<f64>| {
        [0.5, 0.99, 0.999, 1.0]
            .map(|q| format!("{:.3}", quantile(v, q)))
            .join(" / ")
    };
    eprintln!("  distance to the contour: {}", line(&mut d));
    eprintln!("  normal error:            {}", line(&mut nd));
    let broken = rows.iter().filter(|r| r.1 > 1.0 || r.2 > 1.0).count();
    assert_rare(
        "the stated 1 px bound exceeded",
        broken,
        n,
        STATED_BOUND_BROKEN_RATE,
    );
    let few = rows.iter().filter(|r| r.0 < 28).count();
    assert_rare("fewer than 28 of 32 edges", few, n, FEW_EDGES_RATE);
}
