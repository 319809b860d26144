//! Turn windows of SE(2) SM-SLAM (`slam::turn_windows`): with window bounds that hold (the
//! largest summed turn error of any run of the world, the tightest true bound), the truth
//! stays inside at every step; the windows tighten the heading; a window that contradicts the
//! prediction is an error in the strict policy and a counted conflict otherwise; checkpoints
//! continue bit for bit; hostile windows are refused.

mod common;
mod slam_common;

use common::config;
use proptest::prelude::*;
use slam_common::pose::{pose_world, run_pose, strict, PoseParams, PoseWorld};
use smest_core::slam::{HeadingInterval, OutlierPolicy, PoseSlam, PoseSlamOptions, TurnWindow};
use smest_core::{Box2, Error, Parallelogram};

/// The tightest windows that hold on `w`: for each length, the largest |summed true turn -
/// summed commanded turn| over the runs (a tiny relative margin for the generator's own
/// rounding), as `a = max / steps`, `b = 0`; and one with the proportional part.
fn true_windows(w: &PoseWorld, lengths: &[usize]) -> Vec<TurnWindow> {
    let k = w.odo.len();
    let mut out = vec![];
    for &n in lengths {
        if n > k {
            continue;
        }
        let mut worst = 0.0f64;
        for i in 0..=k - n {
            let true_turn = w.theta[i + n] - w.theta[i];
            let cmd: f64 = w.odo[i..i + n].iter().map(|o| o[2]).sum();
            worst = worst.max((true_turn - cmd).abs());
        }
        let a = (worst * (1.0 + 1e-9) + 1e-12) / n as f64;
        out.push(TurnWindow {
            steps: n,
            a,
            b: 0.0,
        });
    }
    out
}

proptest! {
    #![proptest_config(config(100))]

    /// Strict and reject policies, boxes and parallelograms: the truth stays inside with the
    /// tightest true windows.
    #[test]
    fn truth_inside_with_true_windows(seed in any::<u64>(), m in 0usize..=6, steps in 1usize..=30, vis in 0.0f64..=1.0) {
        let w = pose_world(seed, PoseParams { m, steps, visibility: vis });
        let win = true_windows(&w, &[1, 2, 3, 5, 8, 13]);
        for o in [strict(), PoseSlamOptions::default()] {
            run_pose::<Box2>(&w, o, &win, "box");
            run_pose::<Parallelogram>(&w, o, &win, "parallelogram");
        }
    }
}

/// Dead reckoning over many turns: the true windows keep the truth and the heading much
/// narrower than the per-step bounds alone.
#[test]
fn windows_tighten_dead_reckoning() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let (mut th, mut thetas, mut odo) = (0.0f64, vec![0.0f64], vec![]);
    for _ in 0..400 {
        let t = rng.random_range(-0.3..0.3);
        th += t + rng.random_range(-0.02..0.02);
        thetas.push(th);
        odo.push(t);
    }
    let w = PoseWorld {
        landmarks: vec![],
        path: vec![],
        theta: thetas.clone(),
        odo: odo.iter().map(|&t| [0.0, 0.0, t]).collect(),
        bounds: vec![],
        scans: vec![],
    };
    let win = true_windows(&w, &[16, 64, 256]);
    let mut plain = PoseSlam::<Box2>::new(strict()).unwrap();
    let mut with = PoseSlam::<Box2>::new(strict()).unwrap();
    with.set_turn_windows(&win).unwrap();
    for (k, &t) in odo.iter().enumerate() {
        plain.predict(0.0, 0.0, t, 0.0, 0.0, 0.02).unwrap();
        with.predict(0.0, 0.0, t, 0.0, 0.0, 0.02).unwrap();
        assert!(with.heading().contains(thetas[k + 1]), "step {k}");
        assert!(with.heading().width() <= plain.heading().width());
    }
    // The per-step bounds sum to 16 rad over 400 steps; uniform errors cancel over runs.
    assert!(plain.heading().width() > 15.9);
    assert!(
        with.heading().width() < 0.5 * plain.heading().width(),
        "{:?}",
        with.heading()
    );
}

/// A window that contradicts the prediction: Error::Empty when strict (state unchanged), a
/// counted conflict and the window skipped in the reject policy.
#[test]
fn contradicting_window() {
    // "Over any 2 steps the turn is exactly the commanded one."
    let win = [TurnWindow {
        steps: 2,
        a: 0.0,
        b: 0.0,
    }];
    for policy in [OutlierPolicy::Strict, OutlierPolicy::Reject] {
        let o = PoseSlamOptions {
            outliers: policy,
            ..Default::default()
        };
        let mut s = PoseSlam::<Box2>::new(o).unwrap();
        s.set_turn_windows(&win).unwrap();
        s.predict(0.0, 0.0, 0.1, 0.0, 0.0, 0.01).unwrap();
        s.predict(0.0, 0.0, 0.1, 0.0, 0.0, 0.01).unwrap();
        // the window from the start heading 0: exactly 0.2 (up to rounding)
        assert!(
            s.heading().contains(0.2) && s.heading().width() < 1e-12,
            "{:?}",
            s.heading()
        );
        // the pose is moved away from what the window allows (from the heading after step 1)
        let p = s.position().clone();
        s.set_pose(p, HeadingInterval::new(3.0, 3.05).unwrap());
        let step = s.step();
        let r = s.predict(0.0, 0.0, 0.1, 0.0, 0.0, 0.01);
        match policy {
            OutlierPolicy::Strict => {
                assert!(matches!(r, Err(Error::Empty { .. })), "{r:?}");
                assert_eq!(s.heading(), HeadingInterval::new(3.0, 3.05).unwrap());
                assert_eq!(s.step(), step);
                assert_eq!(s.turn_windows().history().0.len(), 2);
            }
            OutlierPolicy::Reject => {
                r.unwrap();
                assert_eq!(s.turn_windows().conflicts(), 1);
                assert!(s.heading().contains(3.1) && s.heading().contains(3.16 - 1e-9));
            }
        }
    }
}

/// A checkpoint holds the windows and their history: the restored filter continues bit for
/// bit; a run whose later step fails leaves the history as after the step before.
#[test]
fn checkpoint_and_rollback() {
    let w = pose_world(
        11,
        PoseParams {
            m: 4,
            steps: 30,
            visibility: 0.7,
        },
    );
    let win = true_windows(&w, &[2, 5, 9]);
    let mut s = PoseSlam::<Box2>::new(PoseSlamOptions::default()).unwrap();
    s.set_turn_windows(&win).unwrap();
    for k in 0..12 {
        let (o, b) = (w.odo[k], w.bounds[k]);
        s.predict(o[0], o[1], o[2], b[0], b[1], b[2]).unwrap();
        s.update(&w.scans[k].view()).unwrap();
    }
    let c = s.checkpoint();
    assert_eq!(c.turn_windows, win);
    assert_eq!(c.turn_history.len(), 9);
    let mut r = PoseSlam::<Box2>::restore(&c).unwrap();
    assert_eq!(r.checkpoint(), c);
    for k in 12..30 {
        let (o, b) = (w.odo[k], w.bounds[k]);
        s.predict(o[0], o[1], o[2], b[0], b[1], b[2]).unwrap();
        r.predict(o[0], o[1], o[2], b[0], b[1], b[2]).unwrap();
        s.update(&w.scans[k].view()).unwrap();
        r.update(&w.scans[k].view()).unwrap();
        assert_eq!(s.checkpoint(), r.checkpoint(), "step {k}");
    }
    // Rollback: a strict run whose second step contradicts the map fails there.
    let o = PoseSlamOptions {
        outliers: OutlierPolicy::Strict,
        ..Default::default()
    };
    let mut f = PoseSlam::<Box2>::new(o).unwrap();
    f.set_turn_windows(&win).unwrap();
    f.set_landmark(
        0,
        Box2::point(smest_core::nalgebra::Vector2::new(5.0, 0.0)).unwrap(),
    )
    .unwrap();
    let odo = [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
    let bnd = [[0.01, 0.01, 0.01], [0.01, 0.01, 0.01]];
    let ids = [0usize, 0];
    let ranges = [4.0, 1.0];
    let bearings = [0.0, 0.0];
    let eps = [0.05, 0.05];
    let log = smest_core::slam::PoseLog {
        odometry: &odo,
        bounds: &bnd,
        starts: &[0, 1, 2],
        measurements: smest_core::slam::RangeBearingScan {
            ids: &ids,
            ranges: &ranges,
            bearings: &bearings,
            eps_range: &eps,
            eps_bearing: &eps,
        },
    };
    let mut after_first = None;
    let e = f.run(&log, |k, s| {
        if k == 0 {
            after_first = Some(s.checkpoint());
        }
    });
    assert!(matches!(e, Err(Error::Empty { .. })), "{e:?}");
    assert_eq!(Some(f.checkpoint()), after_first);
}

#[test]
fn hostile_windows_are_refused() {
    let mut s = PoseSlam::<Box2>::new(PoseSlamOptions::default()).unwrap();
    let ok = TurnWindow {
        steps: 4,
        a: 0.01,
        b: 0.1,
    };
    for bad in [
        TurnWindow { steps: 0, ..ok },
        TurnWindow {
            steps: (1 << 16) + 1,
            ..ok
        },
        TurnWindow { a: f64::NAN, ..ok },
        TurnWindow { a: -0.1, ..ok },
        TurnWindow {
            b: f64::INFINITY,
            ..ok
        },
        TurnWindow { b: -1e-9, ..ok },
    ] {
        assert!(
            matches!(
                s.set_turn_windows(&[ok, bad]),
                Err(Error::Invalid(_) | Error::NonFinite { .. } | Error::Negative { .. })
            ),
            "{bad:?}"
        );
        assert!(
            s.turn_windows().is_empty(),
            "a refused set must change nothing"
        );
    }
    assert!(matches!(
        s.set_turn_windows(&[ok; 17]),
        Err(Error::Invalid(_))
    ));
    s.set_turn_windows(&[ok; 16]).unwrap();
    // a checkpoint whose history is longer than the longest window is refused
    let mut c = s.checkpoint();
    c.turn_history = vec![
        smest_core::slam::TurnRecord {
            heading: HeadingInterval::point(0.0).unwrap(),
            sum: 0.0,
            err: 0.0
        };
        5
    ];
    assert!(PoseSlam::<Box2>::restore(&c).is_err());
    c.turn_history.truncate(4);
    c.turn_history[0].err = -1.0;
    assert!(PoseSlam::<Box2>::restore(&c).is_err());
}
