//! SE(2) SM-SLAM on hostile input: bearings at ±pi, zero range, duplicate ids in a
//! step, a landmark seen once, NaN and negative bounds, impossible ranges, huge ids; and the
//! recovery path (a violated odometry bound, re-localization from the map), with every
//! rejection and recovery reported.

use smest_core::nalgebra::Vector2;
use smest_core::slam::{
    OutlierPolicy, PoseOutlierStage, PoseSlam, PoseSlamOptions, RangeBearingScan, RecoveryReason,
    SlamSet,
};
use smest_core::{Box2, Error, Parallelogram};
use std::f64::consts::PI;

struct Meas {
    ids: Vec<usize>,
    r: Vec<f64>,
    b: Vec<f64>,
    er: Vec<f64>,
    eb: Vec<f64>,
}

impl Meas {
    fn view(&self) -> RangeBearingScan<'_> {
        RangeBearingScan {
            ids: &self.ids,
            ranges: &self.r,
            bearings: &self.b,
            eps_range: &self.er,
            eps_bearing: &self.eb,
        }
    }
}

/// Exact range-and-bearing of `landmarks` seen from pose `(p, th)`.
fn see(landmarks: &[Vector2<f64>], p: Vector2<f64>, th: f64, er: f64, eb: f64) -> Meas {
    let mut m = Meas {
        ids: vec![],
        r: vec![],
        b: vec![],
        er: vec![],
        eb: vec![],
    };
    for (i, l) in landmarks.iter().enumerate() {
        let q = l - p;
        m.ids.push(i);
        m.r.push(q.norm());
        m.b.push(q.y.atan2(q.x) - th);
        m.er.push(er);
        m.eb.push(eb);
    }
    m
}

fn strict() -> PoseSlamOptions {
    PoseSlamOptions {
        outliers: OutlierPolicy::Strict,
        ..Default::default()
    }
}

fn map() -> Vec<Vector2<f64>> {
    vec![
        Vector2::new(5.0, 0.0),
        Vector2::new(0.0, 6.0),
        Vector2::new(-4.0, -3.0),
        Vector2::new(3.0, -5.0),
    ]
}

fn with_map<S: smest_core::slam::PoseSet>(o: PoseSlamOptions) -> PoseSlam<S> {
    let mut s = PoseSlam::<S>::new(o).unwrap();
    for (i, l) in map().iter().enumerate() {
        s.set_landmark(i, S::from_box(&Box2::point(*l).unwrap()))
            .unwrap();
    }
    s
}

#[test]
fn bearings_at_plus_and_minus_pi() {
    for sign in [1.0, -1.0] {
        let mut s = PoseSlam::<Box2>::new(strict()).unwrap();
        let m = Meas {
            ids: vec![0],
            r: vec![4.0],
            b: vec![sign * PI],
            er: vec![0.1],
            eb: vec![0.05],
        };
        s.update(&m.view()).unwrap();
        let l = s.landmark(0).unwrap();
        assert!(l.contains(&Vector2::new(-4.0, 0.0)), "{l:?}");
        // Seen again from the same place: consistent.
        assert!(s.update(&m.view()).unwrap().clean());
    }
}

#[test]
fn zero_range_and_duplicates_and_a_landmark_seen_once() {
    let mut s = PoseSlam::<Parallelogram>::new(strict()).unwrap();
    let m = Meas {
        ids: vec![0, 1, 1, 2],
        r: vec![0.0, 3.0, 3.05, 2.0],
        b: vec![0.0, 0.5, 0.52, -2.0],
        er: vec![0.0, 0.1, 0.1, 0.2],
        eb: vec![0.0, 0.05, 0.05, 0.1],
    };
    assert!(s.update(&m.view()).unwrap().clean());
    assert!(s.landmark(0).unwrap().contains_point(&Vector2::zeros()));
    let truth1 = Vector2::new(3.02 * 0.51f64.cos(), 3.02 * 0.51f64.sin());
    assert!(s.landmark(1).unwrap().contains_point(&truth1));
    assert!(s.landmark(2).is_some() && s.landmark(3).is_none());
    s.predict(1.0, 0.0, 0.1, 0.05, 0.05, 0.02).unwrap();
    // Landmark 2 never seen again: its set stays; the map lists 3 landmarks.
    assert_eq!(s.map().len(), 3);
}

#[test]
fn bad_input_changes_nothing() {
    let mut s = PoseSlam::<Box2>::new(PoseSlamOptions::default()).unwrap();
    let good = see(&map(), Vector2::zeros(), 0.0, 0.1, 0.02);
    s.update(&good.view()).unwrap();
    let (p, h) = (s.position().clone(), s.heading());
    for (r, er, eb) in [
        (f64::NAN, 0.1, 0.02),
        (1.0, f64::INFINITY, 0.02),
        (1.0, -0.1, 0.02),
        (1.0, 0.1, -0.02),
    ] {
        let m = Meas {
            ids: vec![0],
            r: vec![r],
            b: vec![0.0],
            er: vec![er],
            eb: vec![eb],
        };
        assert!(s.update(&m.view()).is_err());
    }
    let m = Meas {
        ids: vec![usize::MAX],
        r: vec![1.0],
        b: vec![0.0],
        er: vec![0.1],
        eb: vec![0.1],
    };
    assert!(matches!(s.update(&m.view()), Err(Error::Invalid(_))));
    let short = RangeBearingScan {
        ids: &[0, 1],
        ranges: &[1.0],
        bearings: &[0.0, 0.0],
        eps_range: &[0.1, 0.1],
        eps_bearing: &[0.1, 0.1],
    };
    assert!(s.update(&short).is_err());
    assert!(s.predict(f64::NAN, 0.0, 0.0, 0.1, 0.1, 0.1).is_err());
    assert!(s.predict(1.0, 0.0, 0.0, -0.1, 0.1, 0.1).is_err());
    assert_eq!((s.position(), s.heading()), (&p, h));
    assert_eq!(s.step(), 0);
    for bad in [
        PoseSlamOptions {
            passes: 0,
            ..Default::default()
        },
        PoseSlamOptions {
            q: 1.5,
            ..Default::default()
        },
        PoseSlamOptions {
            q: f64::NAN,
            ..Default::default()
        },
        PoseSlamOptions {
            recovery_inflation: -1.0,
            ..Default::default()
        },
    ] {
        assert!(PoseSlam::<Box2>::new(bad).is_err());
    }
}

#[test]
fn impossible_range_is_flagged_or_an_error() {
    let m = Meas {
        ids: vec![0],
        r: vec![-1.0],
        b: vec![0.0],
        er: vec![0.5],
        eb: vec![0.1],
    };
    let mut s = PoseSlam::<Box2>::new(strict()).unwrap();
    assert!(matches!(s.update(&m.view()), Err(Error::Empty { .. })));
    assert!(s.landmark(0).is_none());
    let mut s = PoseSlam::<Box2>::new(PoseSlamOptions::default()).unwrap();
    let r = s.update(&m.view()).unwrap();
    assert_eq!(r.outliers, 1);
    assert_eq!(s.outliers()[0].stage, PoseOutlierStage::Range);
    assert!(s.landmark(0).is_none());
}

/// The robot is kidnapped by 3 m while the odometry says it stood still (its bound is
/// violated): the measurements to the known map contradict the position set. Reject policy:
/// a majority recovery inflates the set and re-localizes from the map (truth inside again);
/// strict: an error and no change; recovery off: the step's data are flagged unresolved.
#[test]
fn recovery_after_a_violated_odometry_bound() {
    let truth = Vector2::new(3.0, 0.5);
    let m = see(&map(), truth, 0.0, 0.05, 0.01);
    // Reject + recovery (default).
    let mut s = with_map::<Box2>(PoseSlamOptions::default());
    s.predict(0.0, 0.0, 0.0, 0.01, 0.01, 0.01).unwrap();
    let r = s.update(&m.view()).unwrap();
    assert!(r.recovered && !r.clean());
    let rec = s.recoveries()[0];
    assert_eq!(
        (rec.step, rec.reason, rec.resolved),
        (1, RecoveryReason::Majority, true)
    );
    assert!(rec.inflation >= 2.5, "{rec:?}");
    assert!(s.position().contains(&truth), "{:?}", s.position());
    assert!(s.position().volume() < 1.0);
    assert!(s.heading().contains(0.0));
    // Then a clean step from there.
    s.predict(0.0, 0.0, 0.0, 0.01, 0.01, 0.01).unwrap();
    assert!(s.update(&m.view()).unwrap().clean());
    // Parallelograms too.
    let mut s = with_map::<Parallelogram>(PoseSlamOptions::default());
    s.predict(0.0, 0.0, 0.0, 0.01, 0.01, 0.01).unwrap();
    assert!(s.update(&m.view()).unwrap().recovered);
    assert!(s.position().contains_point(&truth));
    // Strict: an error, nothing changed.
    let mut s = with_map::<Box2>(strict());
    s.predict(0.0, 0.0, 0.0, 0.01, 0.01, 0.01).unwrap();
    let before = s.position().clone();
    assert!(matches!(s.update(&m.view()), Err(Error::Empty { .. })));
    assert_eq!(s.position(), &before);
    // Recovery off: every measurement flagged unresolved, the prediction kept.
    let mut s = with_map::<Box2>(PoseSlamOptions {
        recovery: false,
        ..Default::default()
    });
    s.predict(0.0, 0.0, 0.0, 0.01, 0.01, 0.01).unwrap();
    let before = s.position().clone();
    let r = s.update(&m.view()).unwrap();
    assert_eq!(r.outliers, 4);
    assert!(s
        .outliers()
        .iter()
        .all(|o| o.stage == PoseOutlierStage::Unresolved));
    assert_eq!(s.position(), &before);
}

/// q-relaxed: more than q contradicting measurements empty the relaxed intersection; the
/// recovery records reason "position" (or "heading") and re-localizes.
#[test]
fn relaxed_recovery() {
    let truth = Vector2::new(-2.0, 1.0);
    let m = see(&map(), truth, 0.0, 0.05, 0.01);
    let mut s = with_map::<Box2>(PoseSlamOptions {
        q: 1.0,
        ..Default::default()
    });
    s.predict(0.0, 0.0, 0.0, 0.01, 0.01, 0.01).unwrap();
    let r = s.update(&m.view()).unwrap();
    assert!(r.recovered);
    let rec = s.recoveries()[0];
    assert!(matches!(
        rec.reason,
        RecoveryReason::Position | RecoveryReason::Heading
    ));
    assert!(rec.resolved);
    assert!(s.position().contains(&truth));
    // A single gross outlier among 4 with q = 1: no recovery, the outlier flagged.
    let mut m2 = see(&map(), truth, 0.0, 0.05, 0.01);
    m2.r[2] += 4.0;
    s.predict(0.0, 0.0, 0.0, 0.01, 0.01, 0.01).unwrap();
    let r = s.update(&m2.view()).unwrap();
    assert!(!r.recovered && r.outliers == 1, "{r:?} {:?}", s.outliers());
    assert!(s.position().contains(&truth));
}

/// A wholly unknown heading (width > 2 pi, one copy of the truth) is recovered from the map by the heading
/// correction, the 2 pi shift chosen per measurement.
#[test]
fn unknown_heading_is_found_from_the_map() {
    let th = 2.5;
    let p = Vector2::new(0.5, -0.5);
    let mut s = with_map::<Box2>(strict());
    s.set_pose(
        Box2::from_center(Vector2::zeros(), Vector2::new(1.0, 1.0)).unwrap(),
        smest_core::slam::heading::HeadingInterval::new(-3.0, 3.5).unwrap(),
    );
    let m = see(&map(), p, th, 0.05, 0.01);
    s.update(&m.view()).unwrap();
    assert!(s.heading().contains(th), "{:?}", s.heading());
    assert!(s.heading().width() < 0.5, "{:?}", s.heading());
    assert!(s.position().contains(&p));
}

/// Regression (MRCLAM robot 1, first update): an exact start pose, a zero-bound prediction,
/// then one range-and-bearing sighting of a new landmark must not overflow.
#[test]
fn exact_start_then_first_sighting_parallelotope() {
    let mut s = PoseSlam::<Parallelogram>::new(PoseSlamOptions::default()).unwrap();
    s.predict(0.0, 0.0, 0.0, 0.0, 0.0, 0.0).unwrap();
    let m = Meas {
        ids: vec![9],
        r: vec![6.76],
        b: vec![-0.005],
        er: vec![0.5],
        eb: vec![0.025],
    };
    let r = s.update(&m.view()).unwrap();
    assert!(r.clean());
    let h = s.heading();
    assert!(h.width() == 0.0 || h.width() >= f64::MIN_POSITIVE);
}
