//! The team filter (SPEC 6.1): soundness over random runs (robot 0's frame and the fused
//! frame), robust mode on injected outliers, strict mode, one robot = box SM-SLAM, hostile
//! inputs.

mod common;

use common::gen::Gen;
use common::soundness_config;
use nalgebra::Vector2;
use proptest::prelude::*;
use smest_core::fusion::{RangeBearing, Target, TeamOutlierStage, TeamSlam};
use smest_core::{Box2, Error};

struct World {
    robots: Vec<Vector2<f64>>,
    landmarks: Vec<Vector2<f64>>,
}

fn measure(
    g: &mut Gen,
    from: Vector2<f64>,
    to: Vector2<f64>,
    observer: usize,
    target: Target,
) -> RangeBearing {
    let d = to - from;
    let r = d.norm();
    let eps_range = match g.index(4) {
        0 => 0.0,
        _ => 0.002 * r * r + g.range(0.0, 0.2),
    };
    let eps_bearing = match g.index(5) {
        0 => 0.0,
        1 => g.range(0.0, 3.5), // wide, up to the whole circle
        _ => g.range(0.0, 0.1),
    };
    let edge = |g: &mut Gen, e: f64| match g.index(4) {
        0 => e,
        1 => -e,
        _ => g.range(-e, e),
    };
    RangeBearing {
        observer,
        target,
        range: r + edge(g, eps_range),
        bearing: d.y.atan2(d.x) + edge(g, eps_bearing),
        eps_range,
        eps_bearing,
    }
}

/// All measurements of one step: each robot sees each other feature with probability `p`.
fn measurements(g: &mut Gen, w: &World, p: f64) -> Vec<RangeBearing> {
    let mut z = Vec::new();
    for (j, &pj) in w.robots.iter().enumerate() {
        for (i, &pi) in w.robots.iter().enumerate() {
            if i != j && g.bool(p) {
                z.push(measure(g, pj, pi, j, Target::Robot(i)));
            }
        }
        for (h, &lh) in w.landmarks.iter().enumerate() {
            if g.bool(p) {
                z.push(measure(g, pj, lh, j, Target::Landmark(h)));
            }
        }
    }
    z
}

/// Moves every robot; returns the odometry readings and their bounds.
fn motion(g: &mut Gen, w: &mut World) -> (Vec<Vector2<f64>>, Vec<Vector2<f64>>) {
    let mut us = Vec::new();
    let mut es = Vec::new();
    for p in w.robots.iter_mut() {
        let u = Vector2::new(g.range(-2.0, 2.0), g.range(-2.0, 2.0));
        let e = Vector2::repeat(0.1 * u.norm() * g.range(0.0, 1.0));
        let noise = Vector2::new(g.range(-e.x, e.x), g.range(-e.y, e.y));
        *p += u - noise;
        us.push(u);
        es.push(e);
    }
    (us, es)
}

fn world(g: &mut Gen, n: usize, m: usize) -> World {
    let pt = |g: &mut Gen| Vector2::new(g.range(-15.0, 15.0), g.range(-15.0, 15.0));
    let mut robots: Vec<_> = (0..n).map(|_| pt(g)).collect();
    let mut landmarks: Vec<_> = (0..m).map(|_| pt(g)).collect();
    // Robot 0's start is the frame of TeamSlam::new.
    let o = robots[0];
    robots.iter_mut().for_each(|p| *p -= o);
    landmarks.iter_mut().for_each(|p| *p -= o);
    World { robots, landmarks }
}

fn inside(set: Option<&Box2>, x: Vector2<f64>, shift: Vector2<f64>) -> bool {
    set.is_none_or(|b| b.contains(&(x + shift)))
}

proptest! {
    #![proptest_config(soundness_config(40))]

    /// Soundness in robot 0's frame: every known set contains the truth at every step.
    #[test]
    fn team_filter_is_sound(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        let (n, m) = (1 + g.index(5), g.index(9));
        let mut w = world(&mut g, n, m);
        let p = [1.0, 0.5, 0.2][g.index(3)];
        let mut team = TeamSlam::new(n, m, false).unwrap();
        for _ in 0..25 {
            let (u, e) = motion(&mut g, &mut w);
            let z = measurements(&mut g, &w, p);
            prop_assert_eq!(team.step(&u, &e, &z).unwrap(), 0);
            for i in 0..n {
                prop_assert!(inside(team.robot(i), w.robots[i], Vector2::zeros()), "robot {}", i);
            }
            for h in 0..m {
                prop_assert!(inside(team.landmark(h), w.landmarks[h], Vector2::zeros()));
            }
        }
    }

    /// Initialization by self-centered maps and fusion: the team then lives in the fused
    /// frame, which contains the truth up to one translation for the whole run.
    #[test]
    fn fused_initialization_is_sound(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        let (n, m) = (2 + g.index(4), g.index(8));
        let mut w = world(&mut g, n, m);
        let mut team = TeamSlam::new(n, m, false).unwrap();
        let z0 = measurements(&mut g, &w, 1.0);
        team.initialize_by_fusion(&z0).unwrap();
        let (mut lo, mut hi) = (Vector2::repeat(f64::NEG_INFINITY), Vector2::repeat(f64::INFINITY));
        let mut track = |team: &TeamSlam, w: &World| {
            let sets = team.robots().iter().chain(team.landmarks().iter());
            let xs = w.robots.iter().chain(w.landmarks.iter());
            for (s, x) in sets.zip(xs) {
                if let Some(b) = s {
                    lo = lo.sup(&(b.lower() - x));
                    hi = hi.inf(&(b.upper() - x));
                }
            }
            (lo, hi)
        };
        for _ in 0..15 {
            let (l, h) = track(&team, &w);
            prop_assert!((l - h).max() <= 1e-9 * (1.0 + l.amax()), "{:?} {:?}", l, h);
            let (u, e) = motion(&mut g, &mut w);
            let z = measurements(&mut g, &w, 0.7);
            team.step(&u, &e, &z).unwrap();
        }
        let (l, h) = track(&team, &w);
        prop_assert!((l - h).max() <= 1e-9 * (1.0 + l.amax()));
    }

    /// Robust mode: injected gross outliers are flagged (only injected ones) and the truth
    /// stays inside every set.
    #[test]
    fn robust_mode_flags_injected_outliers(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        let (n, m) = (2 + g.index(3), 1 + g.index(6));
        let mut w = world(&mut g, n, m);
        let mut team = TeamSlam::new(n, m, true).unwrap();
        let mut injected = std::collections::HashSet::new();
        for k in 0..20 {
            let (u, e) = motion(&mut g, &mut w);
            let mut z = measurements(&mut g, &w, 1.0);
            for (idx, r) in z.iter_mut().enumerate() {
                if k > 2 && g.bool(0.05) {
                    r.range += 40.0 + r.eps_range;
                    r.eps_bearing = r.eps_bearing.min(0.1);
                    injected.insert((k, idx));
                }
            }
            team.step(&u, &e, &z).unwrap();
            for i in 0..n {
                prop_assert!(inside(team.robot(i), w.robots[i], Vector2::zeros()));
            }
            for h in 0..m {
                prop_assert!(inside(team.landmark(h), w.landmarks[h], Vector2::zeros()));
            }
        }
        for o in team.outliers() {
            prop_assert!(injected.contains(&(o.step, o.measurement)), "{:?}", o);
        }
    }
}

/// The measurement by `observer` of `target`: [range, absolute bearing, range bound,
/// bearing bound].
fn measurement(
    observer: usize,
    target: Target,
    [range, bearing, eps_range, eps_bearing]: [f64; 4],
) -> RangeBearing {
    RangeBearing {
        observer,
        target,
        range,
        bearing,
        eps_range,
        eps_bearing,
    }
}

#[test]
fn strict_mode_reports_and_leaves_the_filter_unchanged() {
    let mut team = TeamSlam::new(2, 1, false).unwrap();
    let z = [
        measurement(0, Target::Landmark(0), [10.0, 0.0, 0.1, 0.01]),
        measurement(0, Target::Robot(1), [5.0, 1.0, 0.1, 0.01]),
    ];
    team.update(&z).unwrap();
    let before = (team.robots().to_vec(), team.landmarks().to_vec());
    let bad = [RangeBearing {
        range: 30.0,
        ..z[0]
    }];
    let zero = [Vector2::zeros(); 2];
    match team.step(&[Vector2::new(0.5, 0.0); 2], &zero, &bad) {
        Err(Error::Empty { measurement, step }) => {
            assert_eq!((measurement, step), (Some(0), Some(1)))
        }
        r => panic!("{r:?}"),
    }
    assert_eq!((team.robots().to_vec(), team.landmarks().to_vec()), before);
    assert_eq!(team.updates(), 1);
    // The same in robust mode: flagged at step 2 (the observer), skipped.
    team.set_robust(true);
    assert_eq!(team.update(&bad).unwrap(), 1);
    let o = team.outliers()[0];
    assert_eq!(
        (o.step, o.measurement, o.stage),
        (1, 0, TeamOutlierStage::Observer)
    );
    assert_eq!(team.robots(), &before.0[..]);
}

#[test]
fn one_robot_is_box_slam() {
    // Table 4.1 by hand: landmark = robot + B{M_L}, robot ∩ landmark + B{M_R}.
    let mut team = TeamSlam::new(1, 1, false).unwrap();
    let z = measurement(0, Target::Landmark(0), [10.0, 0.5, 0.5, 0.05]);
    team.update(&[z]).unwrap();
    let off = z.sector().unwrap().landmark_offset_box();
    let l = team.landmark(0).unwrap().clone();
    assert!((l.center() - off.center()).norm() < 1e-12);
    team.predict(0, Vector2::new(1.0, 0.0), Vector2::new(0.3, 0.3))
        .unwrap();
    team.update(&[RangeBearing { range: 9.2, ..z }]).unwrap();
    let r = team.robot(0).unwrap();
    assert!(r.half_widths().x <= 0.3 + 1e-12 && r.half_widths().y <= 0.3 + 1e-12);
    assert!(team.robot_uncertainty().is_finite() && team.landmark_uncertainty().is_finite());
}

#[test]
fn unknown_robots_are_initialized_when_seen() {
    let mut team = TeamSlam::new(3, 0, false).unwrap();
    assert!(team.robot(1).is_none() && team.robot_uncertainty().is_infinite());
    let z = [measurement(0, Target::Robot(2), [3.0, 0.0, 0.1, 0.1])];
    team.update(&z).unwrap();
    assert!(team.robot(2).is_some() && team.robot(1).is_none());
    // Robot 1 sees robot 2: it becomes known too.
    let z = [RangeBearing {
        observer: 1,
        target: Target::Robot(2),
        ..z[0]
    }];
    team.update(&z).unwrap();
    assert!(team.robot(1).is_some());
}

#[test]
fn hostile_inputs_are_errors() {
    assert!(TeamSlam::new(0, 3, false).is_err());
    let mut team = TeamSlam::new(2, 2, false).unwrap();
    let ok = measurement(0, Target::Landmark(1), [3.0, 0.0, 0.1, 0.1]);
    let cases = [
        RangeBearing { observer: 2, ..ok },
        RangeBearing {
            target: Target::Landmark(2),
            ..ok
        },
        RangeBearing {
            target: Target::Robot(0),
            ..ok
        },
        RangeBearing {
            target: Target::Robot(5),
            ..ok
        },
        RangeBearing {
            range: f64::NAN,
            ..ok
        },
        RangeBearing {
            bearing: f64::INFINITY,
            ..ok
        },
        RangeBearing {
            eps_range: -1.0,
            ..ok
        },
        RangeBearing {
            eps_bearing: f64::NAN,
            ..ok
        },
    ];
    for bad in cases {
        assert!(team.update(&[ok, bad]).is_err(), "{bad:?}");
        assert!(team.landmark(1).is_none(), "partial update on {bad:?}");
    }
    let z = Vector2::zeros();
    assert!(team.predict(2, z, z).is_err());
    assert!(team.predict(0, Vector2::new(f64::NAN, 0.0), z).is_err());
    assert!(team.predict(0, z, Vector2::new(-1.0, 0.0)).is_err());
    assert!(team.step(&[z], &[z, z], &[]).is_err());
    assert!(team
        .step(&[z, z], &[z, Vector2::new(0.0, f64::INFINITY)], &[])
        .is_err());
    assert!(team.set_robot(7, None).is_err() && team.set_landmark(2, None).is_err());
    // A negative range beyond its bound is an impossible measurement: Empty (strict).
    let neg = RangeBearing { range: -1.0, ..ok };
    assert!(matches!(team.update(&[neg]), Err(Error::Empty { .. })));
    // Degenerate: zero bounds, a landmark on the robot.
    let exact = RangeBearing {
        range: 0.0,
        eps_range: 0.0,
        eps_bearing: 0.0,
        ..ok
    };
    team.update(&[exact]).unwrap();
    assert!(team.landmark(1).unwrap().contains(&Vector2::zeros()));
}
