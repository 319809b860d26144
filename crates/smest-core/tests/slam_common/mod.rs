//! Random SLAM worlds for the SLAM tests: landmarks, a path with bounded displacement noise,
//! range-and-bearing measurements with bounded noise (a share at the bounds), as in SPEC 8 E6;
//! [`pose`]: the same for SE(2) SLAM (heading as a state).
#![allow(dead_code)]

pub mod pose;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::nalgebra::Vector2;
use smest_core::slam::SlamSet;
use smest_core::{Box2, Slam};

/// Noise `eps * a` with `|a| <= 1 - 1e-9` (a third at the bounds): the f64 truth then
/// respects the bound in exact arithmetic despite the rounding of the simulation itself.
pub fn noise(rng: &mut StdRng, eps: f64) -> f64 {
    let a: f64 = match rng.random_range(0..3) {
        0 => {
            if rng.random_bool(0.5) {
                1.0
            } else {
                -1.0
            }
        }
        _ => rng.random_range(-1.0..=1.0),
    };
    eps * a * (1.0 - 1e-9)
}

/// One step's measurements (owned).
pub type Scan = smest_core::slam::RangeBearingBatch;

/// A simulated world and log.
#[derive(Debug, Clone)]
pub struct World {
    pub landmarks: Vec<Vector2<f64>>,
    /// Truth p(0..=K), p(0) = 0.
    pub path: Vec<Vector2<f64>>,
    pub u: Vec<Vector2<f64>>,
    pub eps_u: Vec<Vector2<f64>>,
    pub scans: Vec<Scan>,
}

/// World parameters.
#[derive(Debug, Clone, Copy)]
pub struct Params {
    pub m: usize,
    pub steps: usize,
    /// Probability that a landmark is seen at a step (1: all seen).
    pub visibility: f64,
    /// Scale of the bounds (0 gives exact data sometimes).
    pub zero_bounds: bool,
}

pub fn world(seed: u64, p: Params) -> World {
    let mut rng = StdRng::seed_from_u64(seed);
    let half = rng.random_range(2.0..20.0);
    let mut landmarks = square_landmarks(&mut rng, p.m, half);
    if p.m > 0 && rng.random_bool(0.1) {
        landmarks[0] = Vector2::zeros(); // a landmark on the robot's start
    }
    let exact = p.zero_bounds && rng.random_bool(0.3);
    let eps_theta = if exact {
        0.0
    } else {
        match rng.random_range(0..6) {
            0 => rng.random_range(1.6..3.5), // wider than pi/2 (Prop 4.3 falls back to a box)
            _ => rng.random_range(0.001..0.2),
        }
    };
    let kappa = if exact {
        0.0
    } else {
        rng.random_range(0.0..0.02)
    };
    let eps_d0 = if exact {
        0.0
    } else {
        rng.random_range(0.0..0.5)
    };
    let rho = if exact {
        0.0
    } else {
        rng.random_range(0.0..0.2)
    };
    let mut path = vec![Vector2::zeros()];
    let (mut u, mut eps_u, mut scans) = (vec![], vec![], vec![]);
    let mut heading: f64 = rng.random_range(-3.0..3.0);
    for _ in 0..p.steps {
        heading += rng.random_range(-0.5..0.5);
        let len = rng.random_range(0.0..2.0);
        let uk = Vector2::new(len * heading.cos(), len * heading.sin());
        let e = Vector2::new(rho * len + 0.01 * (!exact as u8 as f64), rho * len);
        let w = Vector2::new(noise(&mut rng, e.x), noise(&mut rng, e.y));
        let prev = *path.last().unwrap();
        path.push(prev + uk + w);
        u.push(uk);
        eps_u.push(e);
        let pk = *path.last().unwrap();
        let scan = measure(
            &mut rng,
            &landmarks,
            pk,
            0.0,
            p.visibility,
            (eps_d0, kappa),
            eps_theta,
        );
        scans.push(scan);
    }
    World {
        landmarks,
        path,
        u,
        eps_u,
        scans,
    }
}

/// Panics unless the truth is inside the robot set and every bounded landmark set.
pub fn assert_truth_inside<S: SlamSet>(s: &Slam<S>, w: &World, k: usize, what: &str) {
    assert_map_inside(
        s.robot(),
        &w.path[k],
        |i| s.landmark(i),
        &w.landmarks,
        k,
        what,
    );
}

/// Panics unless the robot's true position `p` is in `robot` and every landmark that
/// `landmark` bounds is inside its set (`k`, `what`: the step and case in the message).
pub fn assert_map_inside<'a, S: SlamSet + 'a>(
    robot: &S,
    p: &Vector2<f64>,
    landmark: impl Fn(usize) -> Option<&'a S>,
    landmarks: &[Vector2<f64>],
    k: usize,
    what: &str,
) {
    assert!(
        robot.contains_point(p),
        "{what}: step {k}: robot {p:?} outside {robot:?}"
    );
    for (i, l) in landmarks.iter().enumerate() {
        if let Some(set) = landmark(i) {
            assert!(
                set.contains_point(l),
                "{what}: step {k}: landmark {i} {l:?} outside {set:?}"
            );
        }
    }
}

/// `m` landmarks uniform in the square [-half, half]^2.
pub fn square_landmarks(rng: &mut StdRng, m: usize, half: f64) -> Vec<Vector2<f64>> {
    (0..m)
        .map(|_| {
            Vector2::new(
                rng.random_range(-half..=half),
                rng.random_range(-half..=half),
            )
        })
        .collect()
}

/// The scan from `pk` at heading `heading` of each landmark seen (probability `visibility`):
/// range bound `eps_r0 + kappa d^2` at range d, bearing bound `eps_b`, bearings relative to
/// `heading` (0: absolute), noise by [`noise`].
pub fn measure(
    rng: &mut StdRng,
    landmarks: &[Vector2<f64>],
    pk: Vector2<f64>,
    heading: f64,
    visibility: f64,
    (eps_r0, kappa): (f64, f64),
    eps_b: f64,
) -> Scan {
    let mut scan = Scan::default();
    for (i, l) in landmarks.iter().enumerate() {
        if !rng.random_bool(visibility) {
            continue;
        }
        let q = l - pk;
        let d = q.norm();
        let er = eps_r0 + kappa * d * d;
        let range = d + noise(rng, er);
        let bearing = q.y.atan2(q.x) - heading + noise(rng, eps_b);
        scan.push(i, range, bearing, er, eps_b);
    }
    scan
}

/// A prior box around each landmark (the truth inside, off-center).
pub fn prior_box(rng: &mut StdRng, l: &Vector2<f64>) -> Box2 {
    let h = Vector2::new(rng.random_range(0.0..5.0), rng.random_range(0.0..5.0));
    let off = Vector2::new(noise(rng, h.x), noise(rng, h.y));
    Box2::from_center(l + off, h).unwrap()
}
