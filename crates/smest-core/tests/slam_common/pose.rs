//! Random SE(2) SLAM worlds: a robot starting at the origin with heading 0, body-frame
//! odometry with bounded noise, robot-frame range and bearing with bounded noise.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::nalgebra::Vector2;
use smest_core::slam::{OutlierPolicy, PoseSet, PoseSlam, PoseSlamOptions, TurnWindow};

use super::{assert_map_inside, measure, noise, square_landmarks, Scan};

#[derive(Debug, Clone)]
pub struct PoseWorld {
    pub landmarks: Vec<Vector2<f64>>,
    /// True positions p(0..=K) and headings theta(0..=K) (accumulated, not wrapped).
    pub path: Vec<Vector2<f64>>,
    pub theta: Vec<f64>,
    /// Odometry [forward, lateral, turn] and bounds per step.
    pub odo: Vec<[f64; 3]>,
    pub bounds: Vec<[f64; 3]>,
    pub scans: Vec<Scan>,
}

#[derive(Debug, Clone, Copy)]
pub struct PoseParams {
    pub m: usize,
    pub steps: usize,
    pub visibility: f64,
}

pub fn pose_world(seed: u64, p: PoseParams) -> PoseWorld {
    let mut rng = StdRng::seed_from_u64(seed);
    let half = rng.random_range(3.0..20.0);
    let landmarks = square_landmarks(&mut rng, p.m, half);
    let eps_b = match rng.random_range(0..5) {
        0 => 0.0,
        1 => rng.random_range(0.3..2.0),
        _ => rng.random_range(0.001..0.1),
    };
    let eps_r0 = rng.random_range(0.0..0.3);
    let kappa = rng.random_range(0.0..0.01);
    let (ef, el, et) = (
        rng.random_range(0.0..0.1),
        rng.random_range(0.0..0.05),
        rng.random_range(0.0..0.1),
    );
    let mut path = vec![Vector2::zeros()];
    let mut theta = vec![0.0f64];
    let (mut odo, mut bounds, mut scans) = (vec![], vec![], vec![]);
    for _ in 0..p.steps {
        let (f, l, t): (f64, f64, f64) = (
            rng.random_range(-0.2..1.5),
            rng.random_range(-0.2..0.2),
            rng.random_range(-0.8..0.8),
        );
        let bf = ef * f.abs() + 0.01;
        let bl = el * f.abs() + 0.005;
        let bt = et * t.abs() + 0.005;
        let (tf, tl, tt) = (
            f + noise(&mut rng, bf),
            l + noise(&mut rng, bl),
            t + noise(&mut rng, bt),
        );
        let th = *theta.last().unwrap();
        let prev = *path.last().unwrap();
        let (s, c) = th.sin_cos();
        path.push(prev + Vector2::new(c * tf - s * tl, s * tf + c * tl));
        theta.push(th + tt);
        odo.push([f, l, t]);
        bounds.push([bf, bl, bt]);
        let (pk, thk) = (*path.last().unwrap(), *theta.last().unwrap());
        let scan = measure(
            &mut rng,
            &landmarks,
            pk,
            thk,
            p.visibility,
            (eps_r0, kappa),
            eps_b,
        );
        scans.push(scan);
    }
    PoseWorld {
        landmarks,
        path,
        theta,
        odo,
        bounds,
        scans,
    }
}

/// Panics unless the true position, heading and every bounded landmark are inside.
pub fn assert_pose_inside<S: PoseSet>(s: &PoseSlam<S>, w: &PoseWorld, k: usize, what: &str) {
    assert_map_inside(
        s.position(),
        &w.path[k],
        |i| s.landmark(i),
        &w.landmarks,
        k,
        what,
    );
    assert!(
        s.heading().contains_direction(w.theta[k]),
        "{what}: step {k}: heading {} outside {:?}",
        w.theta[k],
        s.heading()
    );
}

/// Runs `w` step by step with `options` and `windows`, asserting after every step that no
/// clean measurement is flagged, no true window conflicts and the truth is inside.
pub fn run_pose<S: PoseSet>(
    w: &PoseWorld,
    options: PoseSlamOptions,
    windows: &[TurnWindow],
    what: &str,
) -> PoseSlam<S> {
    let mut s = PoseSlam::<S>::new(options).unwrap();
    s.set_turn_windows(windows).unwrap();
    assert_pose_inside(&s, w, 0, what);
    for k in 0..w.odo.len() {
        let (o, b) = (w.odo[k], w.bounds[k]);
        s.predict(o[0], o[1], o[2], b[0], b[1], b[2]).unwrap();
        let r = s.update(&w.scans[k].view()).unwrap();
        assert!(
            r.clean(),
            "{what}: step {k}: clean data flagged: {:?}",
            s.outliers()
        );
        assert_pose_inside(&s, w, k + 1, what);
    }
    assert_eq!(
        s.turn_windows().conflicts(),
        0,
        "{what}: a true window conflicted"
    );
    s
}

/// The default options with the strict policy.
pub fn strict() -> PoseSlamOptions {
    PoseSlamOptions {
        outliers: OutlierPolicy::Strict,
        ..Default::default()
    }
}
