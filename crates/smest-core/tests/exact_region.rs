//! The certified reference of the exact visual-angle feasible set (SPEC 3, SPEC 8 E1, SPEC 9):
//! the cell verdicts are sound against dense sampling, the truth is never excluded, and the
//! inner box lies in both the outer box and the box localizer's estimate (which contains the
//! exact set), over thousands of seeded configurations at a small depth.

mod common;

use nalgebra::Vector2;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::localization::exact_region::visual_angle_enclosure;
use smest_core::localization::{
    classify_cell, exact_region, visual_angle, Cell, CellVerdict, PairMeasurement, RegionOptions,
};
use smest_core::{wrap_angle, Box2, Ring, Shape, VisualAngleLocalizer};

fn landmarks(rng: &mut StdRng, m: usize) -> Vec<Vector2<f64>> {
    let mut out: Vec<Vector2<f64>> = Vec::new();
    while out.len() < m {
        let l = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        if out.iter().all(|o| (o - l).norm() > 1e-3) {
            out.push(l);
        }
    }
    out
}

fn noisy(rng: &mut StdRng, v: f64, eps: f64) -> f64 {
    match rng.random_range(0..4) {
        0 => v + eps,
        1 => v - eps,
        _ => v + rng.random_range(-eps..=eps),
    }
}

/// Rings of every pair for a position `truth` (absolute or relative bounds).
fn rings_for(
    rng: &mut StdRng,
    lm: &[Vector2<f64>],
    truth: &Vector2<f64>,
    bound: f64,
    relative: bool,
) -> Vec<Ring> {
    let mut out = Vec::new();
    for i in 0..lm.len() {
        for j in i + 1..lm.len() {
            let t = visual_angle(&lm[i], &lm[j], truth);
            out.push(if relative {
                Ring::relative(lm[i], lm[j], t * (1.0 + noisy(rng, 0.0, bound)), bound).unwrap()
            } else {
                Ring::absolute(lm[i], lm[j], wrap_angle(noisy(rng, t, bound)), bound).unwrap()
            });
        }
    }
    out
}

fn in_ring_exactly(r: &Ring, p: &Vector2<f64>) -> bool {
    let (li, lj) = r.landmarks();
    r.interval().contains(visual_angle(&li, &lj, p), 0.0)
}

/// Exclusion and inclusion are sound against a 13 x 13 sample of each cell (corners and edges
/// included); each pair's enclosure holds every sampled angle. Cells of every size, near and on
/// landmarks and across the rays behind them.
#[test]
fn cell_verdicts_are_sound_against_dense_sampling() {
    let n = common::soundness_cases(1);
    let mut seen = [0usize; 3];
    for seed in 0..n as u64 {
        let mut rng = StdRng::seed_from_u64(7_000_000 + seed);
        let m = rng.random_range(2..7);
        let lm = landmarks(&mut rng, m);
        let truth = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        let bound = [0.001, 0.01, 0.05, 0.3][rng.random_range(0..4)];
        let rings = rings_for(&mut rng, &lm, &truth, bound, seed % 3 == 0);
        let size = [1e-6, 1e-3, 0.05, 0.5, 3.0][rng.random_range(0..5)];
        let anchor = match rng.random_range(0..3) {
            0 => truth,
            1 => lm[rng.random_range(0..m)],
            _ => Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0)),
        };
        let x0 = anchor.x - size * rng.random_range(0.0..1.0);
        let y0 = anchor.y - size * rng.random_range(0.0..1.0);
        let cell = Cell::new(x0, x0 + size, y0, y0 + size * rng.random_range(0.2..1.0)).unwrap();
        let verdict = classify_cell(&rings, &cell);
        seen[verdict as usize] += 1;
        for a in 0..=12 {
            for b in 0..=12 {
                let p = Vector2::new(
                    cell.x0 + (cell.x1 - cell.x0) * a as f64 / 12.0,
                    cell.y0 + (cell.y1 - cell.y0) * b as f64 / 12.0,
                );
                let ok = rings.iter().all(|r| in_ring_exactly(r, &p));
                match verdict {
                    CellVerdict::Excluded => {
                        assert!(!ok, "seed {seed}: {p:?} feasible in {cell:?}")
                    }
                    CellVerdict::Inside => assert!(ok, "seed {seed}: {p:?} infeasible in {cell:?}"),
                    CellVerdict::Undecided => {}
                }
                for r in &rings {
                    let (li, lj) = r.landmarks();
                    if li == p || lj == p {
                        continue;
                    }
                    let enc = visual_angle_enclosure(&li, &lj, &cell);
                    assert!(
                        enc.contains(visual_angle(&li, &lj, &p), 0.0),
                        "seed {seed}: {p:?} in {cell:?}, {enc:?}"
                    );
                }
            }
        }
    }
    // The property must exercise all three verdicts.
    assert!(seen.iter().all(|&k| k > 0) || n < 100, "{seen:?}");
}

/// Over many configurations (the E1 setting: room 20 m, absolute and relative bounds), the
/// truth is in the outer box, its point cell is never excluded, and inner ⊂ outer and inner ⊂
/// the box localizer's estimate (which contains the exact set).
#[test]
fn truth_is_never_excluded_and_bounds_nest() {
    let n = common::soundness_cases(2);
    let room = Box2::new(Vector2::new(-10.0, -10.0), Vector2::new(10.0, 10.0)).unwrap();
    let options = RegionOptions {
        depth: 9,
        max_cells: 20_000,
    };
    let mut with_inner = 0;
    for seed in 0..n as u64 {
        let mut rng = StdRng::seed_from_u64(8_000_000 + seed);
        let m = rng.random_range(3..9);
        let lm = landmarks(&mut rng, m);
        let truth = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        let relative = seed % 4 == 3;
        let bound = if relative {
            0.2
        } else {
            [0.5f64, 1.0, 2.0, 5.0][rng.random_range(0..4)].to_radians()
        };
        let rings = rings_for(&mut rng, &lm, &truth, bound, relative);
        assert_ne!(
            classify_cell(&rings, &Cell::point(truth)),
            CellVerdict::Excluded,
            "seed {seed}"
        );
        let r = exact_region(&rings, &room, options).unwrap();
        let outer = r.outer.clone().expect("the truth is feasible");
        assert!(
            outer.contains(&truth),
            "seed {seed}: {truth:?} outside {r:?}"
        );
        let mut loc =
            VisualAngleLocalizer::new(lm.clone(), room.clone(), Shape::Box, false, 1).unwrap();
        let meas: Vec<PairMeasurement> = rings
            .iter()
            .enumerate()
            .map(|(k, _)| k)
            .zip((0..m).flat_map(|i| (i + 1..m).map(move |j| (i, j))))
            .map(|(k, (i, j))| PairMeasurement {
                i,
                j,
                angle: rings[k].interval().center(),
                bound: 0.5 * rings[k].interval().width(),
            })
            .collect();
        loc.update(&meas, false).unwrap();
        let est = loc.set().bounding_box();
        if let Some(inner) = &r.inner {
            with_inner += 1;
            for k in 0..2 {
                assert!(
                    outer.lower()[k] <= inner.lower()[k] && inner.upper()[k] <= outer.upper()[k]
                );
                assert!(
                    est.lower()[k] <= inner.lower()[k] + 1e-12
                        && inner.upper()[k] <= est.upper()[k] + 1e-12,
                    "seed {seed}: inner {inner:?} outside the box estimate {est:?}"
                );
            }
        }
    }
    // At 4 cm cells a third of the sets (the thinnest are a few mm) have a proven member.
    assert!(
        with_inner * 4 > n as usize,
        "{with_inner} of {n} with an inner box"
    );
}
