//! Hostile inputs to SM-SLAM (SPEC 9): one test per bad input; each is an `Err` (never a
//! panic, never a NaN in a set) and leaves the filter unchanged.

use smest_core::nalgebra::Vector2;
use smest_core::slam::{odometry, RangeBearingScan, SlamCheckpoint};
use smest_core::{Box2, Error, Parallelogram, Slam, SlamOptions};

fn filter() -> Slam<Parallelogram> {
    let mut s = Slam::<Parallelogram>::new(3, SlamOptions::default()).unwrap();
    s.predict(&Vector2::new(1.0, 0.0), &Vector2::new(0.1, 0.1))
        .unwrap();
    s.update(&RangeBearingScan {
        ids: &[0, 1],
        ranges: &[2.0, 3.0],
        bearings: &[0.5, -1.0],
        eps_range: &[0.1, 0.1],
        eps_bearing: &[0.05, 0.05],
    })
    .unwrap();
    s
}

fn one(id: usize, r: f64, b: f64, er: f64, eb: f64) -> Result<usize, Error> {
    let mut s = filter();
    let before: SlamCheckpoint = s.checkpoint();
    let out = s.update(&RangeBearingScan {
        ids: &[id],
        ranges: &[r],
        bearings: &[b],
        eps_range: &[er],
        eps_bearing: &[eb],
    });
    if out.is_err() {
        assert_eq!(s.checkpoint(), before, "a failed update changed the filter");
    }
    out
}

#[test]
fn nan_range() {
    assert!(matches!(
        one(0, f64::NAN, 0.0, 0.1, 0.1),
        Err(Error::NonFinite { .. })
    ));
}

#[test]
fn infinite_bearing() {
    assert!(matches!(
        one(0, 1.0, f64::INFINITY, 0.1, 0.1),
        Err(Error::NonFinite { .. })
    ));
}

#[test]
fn negative_range_bound() {
    assert!(matches!(
        one(0, 1.0, 0.0, -0.1, 0.1),
        Err(Error::Negative { .. })
    ));
}

#[test]
fn negative_bearing_bound() {
    assert!(matches!(
        one(0, 1.0, 0.0, 0.1, -1e-300),
        Err(Error::Negative { .. })
    ));
}

#[test]
fn nan_bound() {
    assert!(matches!(
        one(0, 1.0, 0.0, f64::NAN, 0.1),
        Err(Error::NonFinite { .. })
    ));
}

#[test]
fn unknown_landmark() {
    assert!(matches!(one(3, 1.0, 0.0, 0.1, 0.1), Err(Error::Invalid(_))));
}

#[test]
fn impossible_range_is_empty() {
    assert!(matches!(
        one(2, -1.0, 0.0, 0.5, 0.1),
        Err(Error::Empty {
            measurement: Some(0),
            step: Some(1)
        })
    ));
}

#[test]
fn mismatched_lengths() {
    let mut s = filter();
    let e = s.update(&RangeBearingScan {
        ids: &[0, 1],
        ranges: &[1.0],
        bearings: &[0.0, 0.0],
        eps_range: &[0.1, 0.1],
        eps_bearing: &[0.1, 0.1],
    });
    assert!(matches!(e, Err(Error::Dimension { .. })));
}

#[test]
fn nan_displacement() {
    let mut s = filter();
    let before = s.checkpoint();
    assert!(s
        .predict(&Vector2::new(f64::NAN, 0.0), &Vector2::zeros())
        .is_err());
    assert_eq!(s.checkpoint(), before);
}

#[test]
fn negative_displacement_bound() {
    let mut s = filter();
    assert!(matches!(
        s.predict(&Vector2::zeros(), &Vector2::new(0.0, -1.0)),
        Err(Error::Negative { .. })
    ));
}

#[test]
fn overflowing_displacement() {
    let mut s = Slam::<Box2>::new(1, SlamOptions::default()).unwrap();
    assert!(s
        .predict(&Vector2::new(1e308, 0.0), &Vector2::new(1e308, 0.0))
        .is_err());
    assert!(s.robot().center().iter().all(|v| v.is_finite()));
}

#[test]
fn zero_nearest() {
    assert!(matches!(
        Slam::<Box2>::new(
            1,
            SlamOptions {
                robust: false,
                nearest: Some(0),
                ..Default::default()
            }
        ),
        Err(Error::Invalid(_))
    ));
}

#[test]
fn prior_out_of_range() {
    let mut s = Slam::<Box2>::new(1, SlamOptions::default()).unwrap();
    assert!(s
        .set_prior(1, Box2::point(Vector2::zeros()).unwrap())
        .is_err());
}

#[test]
fn landmark_on_the_robot_flows_through() {
    // Zero range, zero bounds: a degenerate sector at the robot; no NaN anywhere.
    let mut s = Slam::<Parallelogram>::new(1, SlamOptions::default()).unwrap();
    for _ in 0..3 {
        s.update(&RangeBearingScan {
            ids: &[0],
            ranges: &[0.0],
            bearings: &[1.0],
            eps_range: &[0.0],
            eps_bearing: &[0.0],
        })
        .unwrap();
        s.predict(&Vector2::zeros(), &Vector2::zeros()).unwrap();
    }
    let l = s.landmark(0).unwrap();
    assert!(l
        .center()
        .iter()
        .chain(l.generators().iter())
        .all(|v| v.is_finite()));
    assert!(l.contains(&Vector2::zeros()));
}

#[test]
fn odometry_bad_inputs() {
    let v = Vector2::new(0.1, 0.0);
    assert!(odometry::world_displacement(&v, &Vector2::new(-0.1, 0.0), 0.0, 0.1).is_err());
    assert!(odometry::world_displacement(&v, &v, f64::NAN, 0.1).is_err());
    assert!(odometry::world_displacement(&v, &v, 0.0, -0.1).is_err());
    assert!(odometry::world_displacement(&Vector2::new(1.7e308, 1.7e308), &v, 0.0, 0.1).is_err());
    if let Ok(p) = odometry::world_displacement(&Vector2::new(1e308, 1e308), &v, 0.0, 0.1) {
        assert!(p
            .center()
            .iter()
            .chain(p.generators().iter())
            .all(|x| x.is_finite()));
    }
    assert!(odometry::velocity_displacement(0.1, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0).is_err());
    assert!(odometry::velocity_displacement(0.1, f64::INFINITY, 1.0, 0.0, 0.0, 0.0, 0.0).is_err());
}

#[test]
fn run_with_bad_layout() {
    let mut s = Slam::<Box2>::new(1, SlamOptions::default()).unwrap();
    let u = [Vector2::zeros(); 2];
    let z = RangeBearingScan {
        ids: &[0],
        ranges: &[1.0],
        bearings: &[0.0],
        eps_range: &[0.1],
        eps_bearing: &[0.1],
    };
    for starts in [&[0usize, 1][..], &[1, 1, 1], &[0, 1, 0], &[0, 0, 2]] {
        let log = smest_core::slam::SlamLog {
            displacements: smest_core::slam::Displacements::Boxes { u: &u, eps_u: &u },
            starts,
            measurements: z,
        };
        assert!(s.run(&log, |_, _| {}).is_err(), "{starts:?}");
    }
    assert_eq!(s.step(), 0);
}

#[test]
fn set_robot_replaces_the_robot_set() {
    let mut s = Slam::<Box2>::new(1, SlamOptions::default()).unwrap();
    let b = Box2::from_center(Vector2::new(1.0, 2.0), Vector2::new(0.5, 0.5)).unwrap();
    s.set_robot(b.clone());
    assert_eq!(s.robot(), &b);
}
