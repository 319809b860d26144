//! Criterion benches of time to contact (SPEC 7).
//!
//! Scene: the E9 object (8-control-point cubic outline, about 60 x 42 px at t = 0) approached
//! along the optical axis, tau(0) = 12.5 s, delta = 0.5 s, uniform-approach model with the right
//! guess, parallelotope sets. From points: 16 contour points per frame (32 scalar strips) with
//! errors within 0.5 px. Each iteration processes frame 6 (t = 3 s) from a clone of the tracker
//! after frames 0..5 (the clone is made outside the timed part).
//!
//! - `frame_points/12`, `frame_points/8`: one frame in the guaranteed mode =
//!   remainder bound (a rate walk over 256 vertices) + prediction (2.20) + 32 strips (2.21) +
//!   Theorem 6.1 on B{P} (Lemma 6.1); the target is <= 100 us for the 12-state.
//!   `frame_points/12/plain`, `frame_points/8/plain`: the same with the plain model (6.13).
//!   `frame_points/12/8points`: the same with 8 points (16 strips) per frame.
//! - `tau_bounds/12`: Theorem 6.1 alone on the bounding box of the set (256 vertices).
//! - `measure_edges/640x480`: the edge search along 32 normals (windows 15 px) on a 640 x 480 frame.
//! - `step_frame/640x480`: a whole frame from the image (prediction, windows, search, update,
//!   bounds) with the stated 1 px edge bound; `step_frame/640x480/certified`: the same with the
//!   certified edge bound (the certificate of every edge: derivative bounds over the set, the
//!   exclusion bisection, the pixel classes in a 3 px wide strip along the normal).

#[path = "../crates/smest-core/tests/ttc_common/mod.rs"]
mod ttc_common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use smest_core::ttc::image::{measure_edges, ApproachScene, EdgeSearch};
use smest_core::ttc::{
    ApproachBounds, ContourTracker, ModelError, MotionModel, ShapeSpace, StateLayout, TauEvaluator,
};
use smest_core::Shape;
use ttc_common::{approach_config, scene_and_space};

const M: usize = 8;
const WARM: usize = 6;

fn tracker(sp: &ShapeSpace, layout: StateLayout, model_error: ModelError) -> ContourTracker {
    let model = MotionModel::UniformApproach { tau0_guess: 12.5 };
    let cfg = approach_config(model, layout, Shape::Parallelotope, 1e-3, model_error);
    ContourTracker::new(sp.clone(), cfg).unwrap()
}

/// Contour points of frame k (deterministic errors within 0.5 px).
fn frame_points(sc: &ApproachScene, sp: &ShapeSpace, k: usize, u: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (cx, cy) = sc.contour_control_points(0.5 * k as f64).unwrap();
    u.iter()
        .enumerate()
        .map(|(j, t)| {
            let (a, b) = sp.spline().point(&cx, &cy, *t).unwrap();
            let e = 0.45 * ((j * 7 + k * 3) as f64).sin();
            (a + e, b - e)
        })
        .unzip()
}

fn bench_points(c: &mut Criterion) {
    let (sc, sp) = scene_and_space((0.0, 0.0), 0.02);
    let mut g = c.benchmark_group("ttc");
    let plain = ModelError::None;
    let bounded = ModelError::Bounded(ApproachBounds::approaching(0.5));
    for (name, layout, l, me) in [
        ("12", StateLayout::Full12, 16, bounded),
        ("12/plain", StateLayout::Full12, 16, plain),
        ("8", StateLayout::Reduced8, 16, bounded),
        ("8/plain", StateLayout::Reduced8, 16, plain),
        ("12/8points", StateLayout::Full12, 8, bounded),
    ] {
        let u: Vec<f64> = (0..l).map(|k| k as f64 * M as f64 / l as f64).collect();
        let frames: Vec<_> = (0..=WARM).map(|k| frame_points(&sc, &sp, k, &u)).collect();
        let mut tr = tracker(&sp, layout, me);
        for f in &frames[..WARM] {
            assert!(tr.step_points(&f.0, &f.1, &u).unwrap().consistent);
        }
        let next = &frames[WARM];
        g.bench_function(format!("frame_points/{name}"), |b| {
            b.iter_batched(
                || tr.clone(),
                |mut t| {
                    t.step_points(black_box(&next.0), black_box(&next.1), &u)
                        .unwrap()
                },
                BatchSize::SmallInput,
            )
        });
        if name == "12" {
            let bb = tr.set().bounding_box();
            let k = sp.area_form().clone();
            let mut ev = TauEvaluator::new(&k).unwrap();
            g.bench_function("tau_bounds/12", |b| {
                b.iter(|| {
                    ev.bounds(
                        black_box(bb.center().as_slice()),
                        bb.half_widths().as_slice(),
                    )
                })
            });
        }
    }
    g.finish();
}

fn bench_images(c: &mut Criterion) {
    let (sc, sp) = scene_and_space((0.0, 0.0), 0.02);
    let u: Vec<f64> = (0..4 * M)
        .map(|k| k as f64 * M as f64 / (4 * M) as f64)
        .collect();
    let imgs: Vec<_> = (0..=WARM)
        .map(|k| sc.render(0.5 * k as f64, k as u64).unwrap())
        .collect();
    let opts = EdgeSearch::default();
    let bounded = ModelError::Bounded(ApproachBounds::approaching(0.5));
    let mut tr = tracker(&sp, StateLayout::Full12, bounded);
    for img in &imgs[..WARM] {
        assert!(tr.step_frame(img, &u, &opts).unwrap().0.consistent);
    }
    let (cx, cy) = sc.contour_control_points(0.5 * WARM as f64).unwrap();
    let q = sp.shape_of(&cx, &cy).unwrap();
    let windows = vec![15.0; u.len()];
    let img = &imgs[WARM];
    let mut g = c.benchmark_group("ttc");
    g.bench_function("measure_edges/640x480", |b| {
        b.iter(|| measure_edges(black_box(img), &sp, &q, &u, &windows, &opts).unwrap())
    });
    let certified = EdgeSearch::certified(sc.scene_bounds());
    for (name, o) in [
        ("step_frame/640x480", &opts),
        ("step_frame/640x480/certified", &certified),
    ] {
        g.bench_function(name, |b| {
            b.iter_batched(
                || tr.clone(),
                |mut t| t.step_frame(black_box(img), &u, o).unwrap(),
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2))
}

criterion_group! {
    name = ttc;
    config = config();
    targets = bench_points, bench_images
}
criterion_main!(ttc);
