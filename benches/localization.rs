//! Criterion benches of visual-angle localization and pose estimation (SPEC 3-4).
//!
//! - One ring update: the box update of Theorem 3.2 (`box_ring_update`, target <= 200 ns) and
//!   the parallelogram update of Lemma 3.3 + (3.24) (`parallelogram_ring_update`, <= 1 us), on a
//!   set already localized to about 1 m (a typical mid-run set) and on the room-sized prior.
//! - A full localization step (all m(m-1)/2 pairs of one bearing scan, rings built inside) for
//!   m = 5, 10, 100, boxes and parallelograms.
//! - A pose step with 10 landmarks: rings, heading (3.32) and exactly 10 refinement iterations
//!   (min_gain = -inf), sequential (target <= 100 us) and LP.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::localization::{RefineMode, RefineParams};
use smest_core::nalgebra::Vector2;
use smest_core::{
    box_ring_update, parallelogram_ring_update, wrap_angle, AngleInterval, Box2, Parallelogram,
    PoseEstimator, Ring, Shape, VisualAngleLocalizer,
};

fn landmarks(m: usize, rng: &mut StdRng) -> Vec<Vector2<f64>> {
    (0..m)
        .map(|_| Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0)))
        .collect()
}

fn bearings(lm: &[Vector2<f64>], p: Vector2<f64>, heading: f64) -> Vec<f64> {
    lm.iter()
        .map(|l| {
            let d = l - p;
            wrap_angle(d.y.atan2(d.x) - heading)
        })
        .collect()
}

fn room() -> Box2 {
    Box2::new(Vector2::new(-10.0, -10.0), Vector2::new(10.0, 10.0)).unwrap()
}

fn ring_updates(c: &mut Criterion) {
    let mut rng = StdRng::seed_from_u64(1);
    let truth = Vector2::new(0.3, -0.2);
    let rings: Vec<Ring> = (0..64)
        .map(|_| {
            let lm = landmarks(2, &mut rng);
            let t = smest_core::localization::visual_angle(&lm[0], &lm[1], &truth);
            Ring::absolute(lm[0], lm[1], t + rng.random_range(-0.01..0.01), 0.02).unwrap()
        })
        .collect();
    let small = Box2::from_center(truth, Vector2::new(0.6, 0.5)).unwrap();
    let mut g = c.benchmark_group("ring");
    for (name, b) in [("box, 1 m set", small.clone()), ("box, room prior", room())] {
        g.bench_function(name, |bench| {
            let mut k = 0;
            bench.iter(|| {
                k = (k + 1) % rings.len();
                black_box(box_ring_update(black_box(&b), &rings[k]))
            })
        });
    }
    for (name, b) in [
        ("parallelogram, 1 m set", small),
        ("parallelogram, room prior", room()),
    ] {
        let p = Parallelogram::from_box(&b);
        g.bench_function(name, |bench| {
            let mut k = 0;
            bench.iter(|| {
                k = (k + 1) % rings.len();
                black_box(parallelogram_ring_update(black_box(&p), &rings[k]))
            })
        });
    }
    g.finish();
}

fn localization_steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("localization step");
    for m in [5usize, 10, 100] {
        let mut rng = StdRng::seed_from_u64(m as u64);
        let lm = landmarks(m, &mut rng);
        let truth = Vector2::new(0.5, 0.5);
        let eps = 0.5f64.to_radians() / 2.0;
        let b: Vec<f64> = bearings(&lm, truth, 0.3)
            .iter()
            .map(|x| x + rng.random_range(-eps..eps))
            .collect();
        let e = vec![eps; m];
        for (name, shape) in [("box", Shape::Box), ("parallelogram", Shape::Parallelotope)] {
            let loc = VisualAngleLocalizer::new(lm.clone(), room(), shape, false, 1).unwrap();
            g.bench_with_input(BenchmarkId::new(name, m), &m, |bench, _| {
                bench.iter(|| {
                    let mut l = loc.clone();
                    l.update_bearings(black_box(&b), &e).unwrap();
                    black_box(l.center())
                })
            });
        }
    }
    g.finish();
}

fn pose_steps(c: &mut Criterion) {
    let mut rng = StdRng::seed_from_u64(10);
    let lm = landmarks(10, &mut rng);
    let truth = Vector2::new(0.4, -0.3);
    let eps = 1f64.to_radians();
    let b: Vec<f64> = bearings(&lm, truth, 1.0)
        .iter()
        .map(|x| x + rng.random_range(-eps..eps))
        .collect();
    let e = vec![eps; 10];
    let est = PoseEstimator::new(lm, room(), AngleInterval::FULL, false).unwrap();
    let mut g = c.benchmark_group("pose step, 10 landmarks");
    for (name, mode) in [
        ("no refinement", RefineMode::None),
        ("sequential, 10 iterations", RefineMode::Sequential),
        ("LP, 10 iterations", RefineMode::Lp),
    ] {
        let params = RefineParams {
            mode,
            max_iter: 10,
            min_gain: f64::NEG_INFINITY,
        };
        g.bench_function(name, |bench| {
            bench.iter(|| {
                let mut p = est.clone();
                p.update(black_box(&b), &e, params).unwrap();
                black_box(p.position().center().x)
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = ring_updates, localization_steps, pose_steps
}
criterion_main!(benches);
