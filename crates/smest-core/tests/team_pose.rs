//! The blind team filter (`TeamPoseSlam`): on random multi-robot worlds with unknown
//! headings and unknown relative starts (only robot 0's start pose is the frame), bounded
//! odometry and measurement noise, every known robot's true position and heading direction
//! and every bounded landmark stay inside their sets after every step, in both policies and
//! shapes; hostile inputs are refused without changing the state.

mod common;
mod slam_common;

use common::{config, sized, soundness_config};
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use slam_common::{noise, square_landmarks};
use smest_core::nalgebra::Vector2;
use smest_core::slam::{
    HeadingInterval, LinkKind, OutlierPolicy, PoseSet, PoseSlamOptions, SlamSet, TeamBatch,
    TeamPoseLog, TeamPoseSlam,
};
use smest_core::{Box2, Error, Parallelogram};

type Batch = TeamBatch;

/// One robot's motion in a step: (robot, odometry, bounds).
type Move = (usize, [f64; 3], [f64; 3]);

/// A team world: truth per robot and step (robot 0 starts at 0 with heading 0).
struct TeamWorld {
    n: usize,
    landmarks: Vec<Vector2<f64>>,
    /// path[k][i], theta[k][i]: after team step k (index 0: the start).
    path: Vec<Vec<Vector2<f64>>>,
    theta: Vec<Vec<f64>>,
    /// Per step: (robot, odometry, bounds) of the robots that step.
    moves: Vec<Vec<Move>>,
    batches: Vec<Batch>,
}

fn team_world(seed: u64, n: usize, m: usize, steps: usize, vis: f64) -> TeamWorld {
    let mut rng = StdRng::seed_from_u64(seed);
    let half = rng.random_range(3.0..15.0);
    let landmarks = square_landmarks(&mut rng, m, half);
    let eps_b = rng.random_range(0.001..0.1);
    let eps_r = rng.random_range(0.0..0.3);
    let mut p: Vec<Vector2<f64>> = (0..n)
        .map(|i| {
            if i == 0 {
                Vector2::zeros()
            } else {
                Vector2::new(rng.random_range(-half..half), rng.random_range(-half..half))
            }
        })
        .collect();
    let mut th: Vec<f64> = (0..n)
        .map(|i| {
            if i == 0 {
                0.0
            } else {
                rng.random_range(-4.0..4.0)
            }
        })
        .collect();
    let (mut path, mut theta) = (vec![p.clone()], vec![th.clone()]);
    let (mut moves, mut batches) = (vec![], vec![]);
    for _ in 0..steps {
        let mut mv = vec![];
        for i in 0..n {
            if !rng.random_bool(0.8) {
                continue;
            }
            let (f, l, t): (f64, f64, f64) = (
                rng.random_range(-0.2..1.0),
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.6..0.6),
            );
            let b = [0.02 * f.abs() + 0.01, 0.005, 0.02 * t.abs() + 0.005];
            let (tf, tl, tt) = (
                f + noise(&mut rng, b[0]),
                l + noise(&mut rng, b[1]),
                t + noise(&mut rng, b[2]),
            );
            let (s, c) = th[i].sin_cos();
            p[i] += Vector2::new(c * tf - s * tl, s * tf + c * tl);
            th[i] += tt;
            mv.push((i, [f, l, t], b));
        }
        let mut z = Batch::default();
        let sight = |z: &mut Batch, rng: &mut StdRng, o: usize, t: usize, q: Vector2<f64>| {
            let d = q.norm();
            let r = d + noise(rng, eps_r);
            let b = q.y.atan2(q.x) - th[o] + noise(rng, eps_b);
            z.push(o, t, r, b, eps_r, eps_b);
        };
        for o in 0..n {
            for (h, l) in landmarks.iter().enumerate() {
                if rng.random_bool(vis) {
                    sight(&mut z, &mut rng, o, n + h, l - p[o]);
                }
            }
            for t in 0..n {
                if t != o && rng.random_bool(0.3) {
                    sight(&mut z, &mut rng, o, t, p[t] - p[o]);
                }
            }
        }
        moves.push(mv);
        batches.push(z);
        path.push(p.clone());
        theta.push(th.clone());
    }
    TeamWorld {
        n,
        landmarks,
        path,
        theta,
        moves,
        batches,
    }
}

fn check_inside<S: PoseSet>(s: &TeamPoseSlam<S>, w: &TeamWorld, k: usize, what: &str) {
    for i in 0..w.n {
        let (Some(p), Some(h)) = (s.position(i), s.heading(i)) else {
            continue;
        };
        assert!(
            p.contains_point(&w.path[k][i]),
            "{what}: step {k}: robot {i} at {:?} outside {:?}",
            w.path[k][i],
            p.bounding_box()
        );
        assert!(
            h.contains_direction(w.theta[k][i]),
            "{what}: step {k}: robot {i} heading {} outside {h:?}",
            w.theta[k][i]
        );
    }
    for (h, l) in w.landmarks.iter().enumerate() {
        if let Some(set) = s.landmark(h) {
            assert!(
                set.contains_point(l),
                "{what}: step {k}: landmark {h} at {l:?} outside {:?}",
                set.bounding_box()
            );
        }
    }
}

fn run<S: PoseSet>(w: &TeamWorld, options: PoseSlamOptions, what: &str) -> TeamPoseSlam<S> {
    let mut s = TeamPoseSlam::<S>::new(w.n, options).unwrap();
    check_inside(&s, w, 0, what);
    for k in 0..w.moves.len() {
        for &(i, o, b) in &w.moves[k] {
            s.predict(i, o[0], o[1], o[2], b[0], b[1], b[2]).unwrap();
        }
        let flagged = s.update(&w.batches[k].view()).unwrap();
        assert_eq!(
            flagged,
            0,
            "{what}: step {k}: clean data flagged: {:?}",
            s.outliers()
        );
        check_inside(&s, w, k + 1, what);
    }
    s
}

fn strict() -> PoseSlamOptions {
    PoseSlamOptions {
        outliers: OutlierPolicy::Strict,
        ..Default::default()
    }
}

proptest! {
    #![proptest_config(soundness_config(200))]

    /// Truth inside for every known robot, both policies and shapes.
    #[test]
    fn team_truth_inside(seed in any::<u64>(), n in 1usize..=4, m in 0usize..=6,
                         steps in 1usize..=sized(12, 60), vis in 0.2f64..=1.0) {
        let w = team_world(seed, n, m, steps, vis);
        for o in [strict(), PoseSlamOptions::default()] {
            run::<Box2>(&w, o, "box");
            run::<Parallelogram>(&w, o, "parallelogram");
        }
    }
}

proptest! {
    #![proptest_config(config(100))]

    /// `run` gives the same sets as the step-by-step calls.
    #[test]
    fn run_matches_steps(seed in any::<u64>(), n in 1usize..=3, steps in 1usize..=10) {
        let w = team_world(seed, n, 4, steps, 0.7);
        let a = run::<Box2>(&w, PoseSlamOptions::default(), "steps");
        let mut b = TeamPoseSlam::<Box2>::new(n, PoseSlamOptions::default()).unwrap();
        let log = Log::of(&w);
        b.run(&log.view(), |_, _| {}).unwrap();
        for i in 0..n {
            prop_assert_eq!(a.position(i), b.position(i));
            prop_assert_eq!(a.heading(i), b.heading(i));
        }
        for h in 0..4 {
            prop_assert_eq!(a.landmark(h), b.landmark(h));
        }
    }
}

/// The owned flat log of a world.
struct Log {
    robots: Vec<usize>,
    odo: Vec<[f64; 3]>,
    bounds: Vec<[f64; 3]>,
    step_starts: Vec<usize>,
    all: Batch,
    starts: Vec<usize>,
}

impl Log {
    fn of(w: &TeamWorld) -> Log {
        let mut l = Log {
            robots: vec![],
            odo: vec![],
            bounds: vec![],
            step_starts: vec![0],
            all: Batch::default(),
            starts: vec![0],
        };
        for (mv, z) in w.moves.iter().zip(&w.batches) {
            for &(i, o, b) in mv {
                l.robots.push(i);
                l.odo.push(o);
                l.bounds.push(b);
            }
            l.step_starts.push(l.robots.len());
            for j in 0..z.observers.len() {
                let m = &z.measurements;
                let (r, b, er, eb) = (m.ranges[j], m.bearings[j], m.eps_range[j], m.eps_bearing[j]);
                l.all.push(z.observers[j], m.ids[j], r, b, er, eb);
            }
            l.starts.push(l.all.observers.len());
        }
        l
    }
    fn view(&self) -> TeamPoseLog<'_> {
        TeamPoseLog {
            robots: &self.robots,
            odometry: &self.odo,
            bounds: &self.bounds,
            step_starts: &self.step_starts,
            measurements: self.all.view(),
            starts: &self.starts,
        }
    }
}

/// A robot becomes known when a known robot sights it, with the truth inside and an
/// unknown heading, which its own bearings then bound.
#[test]
fn sighting_links_an_unknown_robot() {
    let mut s = TeamPoseSlam::<Box2>::new(2, strict()).unwrap();
    assert!(!s.is_known(1) && s.position(1).is_none());
    // Robot 1 at (3, 0) with heading pi/2; landmark 0 at (3, 4).
    let mut z = Batch::default();
    z.push(0, 1, 3.0, 0.0, 0.01, 0.01);
    z.push(0, 2, 5.0, (4.0f64).atan2(3.0), 0.01, 0.01);
    s.update(&z.view()).unwrap();
    assert!(s.is_known(1));
    assert!(s
        .position(1)
        .unwrap()
        .contains_point(&Vector2::new(3.0, 0.0)));
    assert!(s.heading(1).unwrap().width() >= std::f64::consts::TAU);
    assert_eq!(s.links()[0].kind, LinkKind::Sighted);
    let mut z = Batch::default();
    z.push(1, 2, 4.0, 0.0, 0.01, 0.01);
    s.update(&z.view()).unwrap();
    let h = s.heading(1).unwrap();
    assert!(h.width() < 0.2, "{h:?}");
    assert!(h.contains_direction(std::f64::consts::FRAC_PI_2));
}

/// An unknown robot is linked by ranging a bounded landmark (heading unknown).
#[test]
fn landmark_links_an_unknown_robot() {
    let mut s = TeamPoseSlam::<Box2>::new(2, PoseSlamOptions::default()).unwrap();
    let mut z = Batch::default();
    z.push(1, 2, 2.0, 0.3, 0.01, 0.01); // robot 1 sees landmark 0 first: not usable
    s.update(&z.view()).unwrap();
    assert_eq!(s.unlinked(), 1);
    let mut z = Batch::default();
    z.push(0, 2, 5.0, 0.0, 0.01, 0.01); // landmark 0 at (5, 0)
    z.push(1, 2, 2.0, 0.3, 0.01, 0.01); // robot 1 2 m from it
    s.update(&z.view()).unwrap();
    assert!(s.is_known(1));
    assert_eq!(s.links()[0].kind, LinkKind::Landmark);
    let b = s.position(1).unwrap().bounding_box();
    assert!(b.half_widths().x >= 2.0 && b.half_widths().x < 2.1);
}

/// Hostile inputs: unknown robot ids, self-sighting, landmark ids past the limit, NaN, bad
/// layouts; each refused, the state unchanged. Duplicate ids are fine.
#[test]
fn hostile_inputs_are_refused() {
    let mut s = TeamPoseSlam::<Box2>::new(3, strict()).unwrap();
    let mut ok = Batch::default();
    ok.push(0, 3, 5.0, 0.0, 0.1, 0.01);
    ok.push(0, 3, 5.0, 0.0, 0.1, 0.01); // duplicate id
    s.update(&ok.view()).unwrap();
    let before = (s.landmark(0).cloned(), s.updates());
    let bad: Vec<(usize, usize, f64)> = vec![
        (3, 0, 1.0),             // observer out of range
        (1, 1, 1.0),             // self-sighting
        (0, 3 + (1 << 24), 1.0), // landmark id past the limit
        (0, 3, f64::NAN),        // NaN range
    ];
    for (o, t, r) in bad {
        let mut z = Batch::default();
        z.push(o, t, r, 0.0, 0.1, 0.01);
        let e = s.update(&z.view());
        assert!(
            matches!(e, Err(Error::Invalid(_) | Error::NonFinite { .. })),
            "{o} {t} {r}: {e:?}"
        );
        assert_eq!((s.landmark(0).cloned(), s.updates()), before);
    }
    let mut z = Batch::default();
    z.push(0, 3, 5.0, 0.0, -0.1, 0.01);
    assert!(s.update(&z.view()).is_err());
    let mut z = ok.clone();
    z.measurements.eps_bearing.pop();
    assert!(s.update(&z.view()).is_err());
    assert!(TeamPoseSlam::<Box2>::new(0, strict()).is_err());
    assert!(s.predict(3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0).is_err());
    assert!(s
        .set_robot(
            5,
            Box2::point(Vector2::zeros()).unwrap(),
            HeadingInterval::point(0.0).unwrap()
        )
        .is_err());
    // Strict: a contradicting measurement is an error naming it; nothing changes.
    let mut z = Batch::default();
    z.push(0, 3, 50.0, 0.0, 0.1, 0.01);
    match s.update(&z.view()) {
        Err(Error::Empty { measurement, .. }) => assert_eq!(measurement, Some(0)),
        r => panic!("expected Empty, got {r:?}"),
    }
    assert_eq!((s.landmark(0).cloned(), s.updates()), before);
    // Reject: the same measurement is flagged; a contradicting sighting too.
    let mut s = TeamPoseSlam::<Box2>::new(2, PoseSlamOptions::default()).unwrap();
    s.set_robot(
        1,
        Box2::point(Vector2::new(3.0, 0.0)).unwrap(),
        HeadingInterval::point(0.0).unwrap(),
    )
    .unwrap();
    let mut z = Batch::default();
    z.push(0, 1, 10.0, 0.0, 0.1, 0.01);
    assert_eq!(s.update(&z.view()).unwrap(), 1);
    assert_eq!(s.outliers()[0].target, 1);
    // Bad log layouts.
    let none = Batch::default();
    let l = TeamPoseLog {
        robots: &[0],
        odometry: &[[0.0; 3]],
        bounds: &[[0.0; 3]],
        step_starts: &[0, 2],
        measurements: none.view(),
        starts: &[0, 0],
    };
    assert!(s.run(&l, |_, _| {}).is_err());
}
