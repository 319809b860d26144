//! Turn windows under floating point: turn errors exactly at the window bound,
//! large running sums (rounding far above the window's constant part), the truth checked in
//! exact fixed-point arithmetic (units of 2^-64 rad in i128), not with `contains`' tolerance.

use rand::{Rng, SeedableRng};
use smest_core::slam::{HeadingInterval, OutlierPolicy, PoseSlam, PoseSlamOptions, TurnWindow};
use smest_core::Box2;

const FRAC: i32 = 64;

/// floor(x * 2^64) as an exact integer.
fn floor_units(x: f64) -> i128 {
    if x == 0.0 {
        return 0;
    }
    let bits = x.to_bits();
    let neg = bits >> 63 == 1;
    let exp = ((bits >> 52) & 0x7ff) as i32;
    let frac = (bits & ((1u64 << 52) - 1)) as i128;
    let (m, e) = if exp == 0 {
        (frac, -1074)
    } else {
        (frac | (1i128 << 52), exp - 1075)
    };
    let m = if neg { -m } else { m };
    let sh = e + FRAC;
    if sh >= 0 {
        m << sh
    } else if -sh >= 127 {
        if m < 0 {
            -1
        } else {
            0
        }
    } else {
        m >> (-sh)
    }
}

fn ceil_units(x: f64) -> i128 {
    -floor_units(-x)
}

fn check(h: HeadingInterval, truth: i128, what: &str) {
    assert!(
        ceil_units(h.lower()) <= truth && truth <= floor_units(h.upper()),
        "{what}: truth {} not in {h:?}",
        truth as f64 / 2f64.powi(FRAC)
    );
}

/// Turns of up to 2^13 rad (multiples of 2^-40, exact in units), errors at the window edge.
fn edge_run(seed: u64, steps: usize, windows: &[usize], prop: bool, sign: i128, mixed: bool) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let a = 2f64.powi(-20);
    let b = if prop { 0.125 } else { 0.0 };
    let win: Vec<TurnWindow> = windows
        .iter()
        .map(|&w| TurnWindow { steps: w, a, b })
        .collect();
    let o = PoseSlamOptions {
        outliers: OutlierPolicy::Strict,
        ..Default::default()
    };
    let mut s = PoseSlam::<Box2>::new(o).unwrap();
    s.set_turn_windows(&win).unwrap();
    let mut theta: i128 = 0;
    // Mutation check of this test: SMEST_TURN_WINDOW_EXCESS=16777216 (2^-40 rad per step
    // beyond the bound) must make it fail.
    let excess: i128 = std::env::var("SMEST_TURN_WINDOW_EXCESS")
        .ok()
        .map_or(0, |v| v.parse().unwrap());
    for k in 0..steps {
        let mut m: i64 = rng.random_range(0..(1i64 << 53));
        if mixed && !prop && rng.random_bool(0.5) {
            m = -m;
        }
        let t = m as f64 * 2f64.powi(-40);
        // the true error: a + b |t| (the window sums are then exactly W a + b |S| when all
        // turns share a sign), towards `sign`
        let v_units = (1i128 << 44) + excess + if prop { (m as i128).abs() << 21 } else { 0 };
        theta += ((m as i128) << 24) + sign * v_units;
        let eps = 2.0 * (a + b * t.abs());
        s.predict(0.0, 0.0, t, 0.0, 0.0, eps)
            .unwrap_or_else(|e| panic!("seed {seed} step {k}: {e:?}"));
        check(s.heading(), theta, &format!("seed {seed} step {k}"));
    }
}

#[test]
fn truth_inside_at_the_window_edge_with_large_sums() {
    for seed in 0..40u64 {
        for &(prop, sign, mixed) in &[
            (false, 1, false),
            (false, -1, false),
            (false, 1, true),
            (false, -1, true),
            (true, 1, false),
            (true, -1, false),
        ] {
            edge_run(seed, 300, &[1, 2, 7, 64], prop, sign, mixed);
        }
    }
}

/// The window of `steps` W uses the heading W predictions before: a reference on the line
/// (exact windows a = b = 0, so every window is binding), with the ring wrapped many times and
/// a checkpoint restored mid-way.
#[test]
fn ring_matches_a_full_history_reference() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let lens = [3usize, 5];
    let win: Vec<TurnWindow> = lens
        .iter()
        .map(|&w| TurnWindow {
            steps: w,
            a: 0.0,
            b: 0.0,
        })
        .collect();
    let mut s = PoseSlam::<Box2>::new(PoseSlamOptions::default()).unwrap();
    s.set_turn_windows(&win).unwrap();
    // reference: full history of (lo, hi) and running sums
    let mut hist = vec![(0.0f64, 0.0f64)];
    let mut sums = vec![0.0f64];
    for k in 1..=60usize {
        if k == 23 {
            s = PoseSlam::<Box2>::restore(&s.checkpoint()).unwrap();
        }
        let t: f64 = rng.random_range(-0.3..0.3);
        let eps: f64 = rng.random_range(0.0..0.2);
        s.predict(0.0, 0.0, t, 0.0, 0.0, eps).unwrap();
        sums.push(sums[k - 1] + t);
        let (plo, phi) = hist[k - 1];
        let (mut lo, mut hi) = (plo + t - eps, phi + t + eps);
        for &w in &lens {
            if k >= w {
                let (olo, ohi) = hist[k - w];
                let d = sums[k] - sums[k - w];
                lo = lo.max(olo + d);
                hi = hi.min(ohi + d);
            }
        }
        hist.push((lo, hi));
        let h = s.heading();
        assert!(
            (h.lower() - lo).abs() < 1e-9 && (h.upper() - hi).abs() < 1e-9,
            "step {k}: {h:?} vs reference [{lo}, {hi}]"
        );
    }
}

/// A run whose last step fails (strict) after the ring has wrapped leaves the filter as after
/// the step before, and it then continues as a filter that never saw the failed step.
#[test]
fn rollback_with_a_wrapped_ring() {
    use smest_core::nalgebra::Vector2;
    use smest_core::slam::{PoseLog, RangeBearingScan};
    let win = [
        TurnWindow {
            steps: 4,
            a: 0.001,
            b: 0.0,
        },
        TurnWindow {
            steps: 2,
            a: 0.002,
            b: 0.1,
        },
    ];
    let o = PoseSlamOptions {
        outliers: OutlierPolicy::Strict,
        ..Default::default()
    };
    let n = 11;
    let odo: Vec<[f64; 3]> = (0..n).map(|k| [0.0, 0.0, 0.05 * k as f64]).collect();
    let bnd = vec![[0.0, 0.0, 0.01]; n];
    let mk = || {
        let mut f = PoseSlam::<Box2>::new(o).unwrap();
        f.set_turn_windows(&win).unwrap();
        f.set_landmark(0, Box2::point(Vector2::new(5.0, 0.0)).unwrap())
            .unwrap();
        f
    };
    let mut starts: Vec<usize> = vec![0; n];
    starts.push(1); // the one measurement is in the last step
    let (ids, ranges, bearings, eps) = ([0usize], [1.0], [0.0], [0.05]);
    let log = PoseLog {
        odometry: &odo,
        bounds: &bnd,
        starts: &starts,
        measurements: RangeBearingScan {
            ids: &ids,
            ranges: &ranges,
            bearings: &bearings,
            eps_range: &eps,
            eps_bearing: &eps,
        },
    };
    let mut f = mk();
    let mut before_last = None;
    let e = f.run(&log, |k, s| {
        if k == n - 2 {
            before_last = Some(s.checkpoint());
        }
    });
    assert!(e.is_err(), "{e:?}");
    assert_eq!(Some(f.checkpoint()), before_last);
    let mut g = mk();
    for o in &odo[..n - 1] {
        g.predict(0.0, 0.0, o[2], 0.0, 0.0, 0.01).unwrap();
    }
    for _ in 0..6 {
        f.predict(0.0, 0.0, 0.2, 0.0, 0.0, 0.01).unwrap();
        g.predict(0.0, 0.0, 0.2, 0.0, 0.0, 0.01).unwrap();
        assert_eq!(f.checkpoint(), g.checkpoint());
    }
}

/// Direction semantics: a window two pieces of whose shifts meet the predicted heading (the
/// arc across the gap is returned) and a lost predicted heading (width >= 2 pi) keep every
/// direction the two intervals share.
#[test]
fn shifts_keep_directions() {
    use std::f64::consts::TAU;
    let win = [TurnWindow {
        steps: 2,
        a: 0.0,
        b: 0.0,
    }];
    for (first, second, truths) in [
        // pieces [4, 5] and [0, 0.717] of [0, 5]: the arc [4, 7]
        ((4.0, 7.0), (0.0, 5.0), vec![0.1, 0.5, 0.7, 4.2, 4.9]),
        // lost predicted heading: the window interval itself
        ((1.0, 1.5), (-10.0, 10.0), vec![1.0, 1.2, 1.5]),
        // far branches: the window from heading ~ +40 rad, the prediction near -40 rad
        (
            (40.0, 41.0),
            (-41.5, -41.0),
            vec![-41.45, -41.3, -41.05, 40.4 - 13.0 * TAU],
        ),
    ] {
        let mut s = PoseSlam::<Box2>::new(PoseSlamOptions::default()).unwrap();
        s.set_turn_windows(&win).unwrap();
        let p = s.position().clone();
        s.set_pose(p.clone(), HeadingInterval::new(first.0, first.1).unwrap());
        s.predict(0.0, 0.0, 0.0, 0.0, 0.0, 0.0).unwrap();
        s.set_pose(p, HeadingInterval::new(second.0, second.1).unwrap());
        s.predict(0.0, 0.0, 0.0, 0.0, 0.0, 0.0).unwrap();
        let h = s.heading();
        for t in truths {
            let in_both = HeadingInterval::new(first.0, first.1)
                .unwrap()
                .contains_direction(t)
                && HeadingInterval::new(second.0, second.1)
                    .unwrap()
                    .contains_direction(t);
            if in_both {
                assert!(h.contains_direction(t), "{t} lost: {h:?}");
            }
        }
        assert_eq!(s.turn_windows().conflicts(), 0);
    }
}
