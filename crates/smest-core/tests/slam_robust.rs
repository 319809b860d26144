//! Robust mode on injected gross outliers (the truth stays inside; the flagged measurements
//! are exactly the injected ones), strict mode's all-or-nothing errors, and exact
//! save/restore (a restored filter continues bit for bit).

mod common;
mod slam_common;

use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use slam_common::{assert_truth_inside, world, Params, World};
use smest_core::slam::{SlamOutlierStage, SlamSet};
use smest_core::{Box2, Error, Parallelogram, Slam, SlamOptions};

use common::soundness_config;

/// Gross outliers (range + 3..6 m + 4 eps_range, or bearing + pi ± 0.5) after step `first` (when every
/// landmark is bounded). Returns (step, index) pairs.
fn inject(w: &mut World, seed: u64, count: usize, first: usize) -> Vec<(usize, usize)> {
    let mut r = StdRng::seed_from_u64(seed);
    let mut out = Vec::new();
    for _ in 0..count {
        let k = r.random_range(first..w.scans.len());
        let scan = &mut w.scans[k];
        if scan.ids.is_empty() {
            continue;
        }
        let j = r.random_range(0..scan.ids.len());
        if out.contains(&(k, j)) {
            continue;
        }
        // Gross against the bounds: a range error of several times its bound, or a bearing
        // flipped for a landmark at least 2 m away.
        if r.random_bool(0.5) || scan.ranges[j] < 2.0 {
            scan.ranges[j] += r.random_range(3.0..6.0) + 4.0 * scan.eps_range[j];
        } else {
            scan.bearings[j] += std::f64::consts::PI + r.random_range(-0.5..0.5);
        }
        out.push((k, j));
    }
    out.sort();
    out
}

/// A world whose sets are small enough that a gross outlier never fits: E6-like bounds.
fn tight_world(seed: u64) -> World {
    let mut w = world(
        seed,
        Params {
            m: 8,
            steps: 60,
            visibility: 1.0,
            zero_bounds: false,
        },
    );
    let mut r = StdRng::seed_from_u64(seed ^ 1);
    for e in &mut w.eps_u {
        *e = e.map(|x| x.min(0.05));
    }
    // Keep the path consistent with the (possibly smaller) bounds: re-simulate it.
    let mut p = w.path[0];
    for k in 0..w.u.len() {
        let wk = smest_core::nalgebra::Vector2::new(
            slam_common::noise(&mut r, w.eps_u[k].x),
            slam_common::noise(&mut r, w.eps_u[k].y),
        );
        p += w.u[k] + wk;
        w.path[k + 1] = p;
    }
    // Measurements against the new path, with E6's bounds (0.002 d^2 + 1 cm, 0.05 rad).
    for (k, s) in w.scans.iter_mut().enumerate() {
        let p = w.path[k + 1];
        for j in 0..s.ids.len() {
            let q = w.landmarks[s.ids[j]] - p;
            let d = q.norm();
            s.eps_range[j] = 0.002 * d * d + 0.01;
            s.eps_bearing[j] = 0.05;
            s.ranges[j] = d + slam_common::noise(&mut r, s.eps_range[j]);
            s.bearings[j] = q.y.atan2(q.x) + slam_common::noise(&mut r, 0.05);
        }
    }
    w
}

fn robust_run<S: SlamSet>(seed: u64) {
    let mut w = tight_world(seed);
    let injected = inject(&mut w, seed ^ 7, 10, 5);
    let mut s = Slam::<S>::new(
        w.landmarks.len(),
        SlamOptions {
            robust: true,
            nearest: None,
            ..Default::default()
        },
    )
    .unwrap();
    for k in 0..w.u.len() {
        s.predict(&w.u[k], &w.eps_u[k]).unwrap();
        s.update(&w.scans[k].view()).unwrap();
        assert_truth_inside(&s, &w, k + 1, "robust");
    }
    let mut flagged: Vec<(usize, usize)> = s
        .outliers()
        .iter()
        .map(|o| (o.step - 1, o.measurement))
        .collect();
    flagged.sort();
    assert_eq!(
        flagged, injected,
        "flagged outliers differ from the injected ones"
    );
    assert!(s
        .outliers()
        .iter()
        .all(|o| o.stage != SlamOutlierStage::Range));
}

proptest! {
    #![proptest_config(soundness_config(40))]

    #[test]
    fn robust_flags_exactly_the_injected(seed in any::<u64>()) {
        robust_run::<Box2>(seed);
        robust_run::<Parallelogram>(seed);
    }

    /// Checkpoint mid-run, restore, continue: bit-identical to the uninterrupted filter.
    #[test]
    fn checkpoint_round_trip(seed in any::<u64>()) {
        round_trip::<Box2>(seed);
        round_trip::<Parallelogram>(seed);
    }
}

fn round_trip<S: SlamSet>(seed: u64) {
    let w = world(
        seed,
        Params {
            m: 7,
            steps: 40,
            visibility: 0.6,
            zero_bounds: true,
        },
    );
    let opts = SlamOptions {
        robust: true,
        nearest: Some(4),
        ..Default::default()
    };
    let mut a = Slam::<S>::new(7, opts).unwrap();
    for k in 0..20 {
        a.predict(&w.u[k], &w.eps_u[k]).unwrap();
        a.update(&w.scans[k].view()).unwrap();
    }
    let c = a.checkpoint();
    let mut b = Slam::<S>::restore(&c).unwrap();
    assert_eq!(b.checkpoint(), c);
    for k in 20..40 {
        for s in [&mut a, &mut b] {
            s.predict(&w.u[k], &w.eps_u[k]).unwrap();
            s.update(&w.scans[k].view()).unwrap();
        }
    }
    let (ca, cb) = (a.checkpoint(), b.checkpoint());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&ca.robot), bits(&cb.robot));
    assert_eq!(bits(&ca.landmarks), bits(&cb.landmarks));
    assert_eq!(ca, cb);
}

#[test]
fn strict_mode_names_the_measurement_and_changes_nothing() {
    let mut w = tight_world(3);
    let mut s = Slam::<Parallelogram>::new(w.landmarks.len(), SlamOptions::default()).unwrap();
    for k in 0..10 {
        s.predict(&w.u[k], &w.eps_u[k]).unwrap();
        s.update(&w.scans[k].view()).unwrap();
    }
    s.predict(&w.u[10], &w.eps_u[10]).unwrap();
    let before = s.checkpoint();
    w.scans[10].ranges[2] += 5.0;
    let e = s.update(&w.scans[10].view()).unwrap_err();
    assert_eq!(
        e,
        Error::Empty {
            measurement: Some(2),
            step: Some(11)
        }
    );
    assert_eq!(s.checkpoint(), before);
}

#[test]
fn restore_rejects_the_other_class_and_bad_rows() {
    let s = Slam::<Box2>::new(2, SlamOptions::default()).unwrap();
    let c = s.checkpoint();
    assert!(Slam::<Parallelogram>::restore(&c).is_err());
    let mut bad = c.clone();
    bad.robot[2] = -1.0;
    assert!(Slam::<Box2>::restore(&bad).is_err());
    let mut bad = c.clone();
    bad.landmarks.pop();
    assert!(Slam::<Box2>::restore(&bad).is_err());
    let mut bad = c;
    bad.robot[0] = f64::NAN;
    assert!(Slam::<Box2>::restore(&bad).is_err());
}
