//! The geometry SM-SLAM rests on, against dense sampling (SPEC 9): Proposition 4.2 (the box of
//! an annular sector) is exact, Proposition 4.3 (its parallelogram) contains it, sectors
//! crossing ±pi and wider than pi/2 included; the odometry helper contains every true move and
//! is exact in the heading frame.

mod common;

use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::nalgebra::{Matrix2, Vector2};
use smest_core::slam::odometry::{velocity_displacement, world_displacement};
use smest_core::{AnnularSector, Box2};

use common::soundness_config;

/// Dense samples of the sector (its boundary included).
fn sector_samples(d: f64, ed: f64, t: f64, et: f64, k: usize) -> Vec<Vector2<f64>> {
    let inner = (d - ed).max(0.0);
    let outer = d + ed;
    let half = et.min(std::f64::consts::PI);
    let mut out = Vec::new();
    for i in 0..=k {
        let r = inner + (outer - inner) * i as f64 / k as f64;
        for j in 0..=4 * k {
            let a = t - half + 2.0 * half * j as f64 / (4 * k) as f64;
            out.push(Vector2::new(r * a.cos(), r * a.sin()));
        }
    }
    out
}

fn bbox(pts: &[Vector2<f64>]) -> (Vector2<f64>, Vector2<f64>) {
    let mut lo = Vector2::repeat(f64::INFINITY);
    let mut hi = -lo;
    for p in pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

fn sector_params(seed: u64) -> (f64, f64, f64, f64) {
    let mut r = StdRng::seed_from_u64(seed);
    let d: f64 = r.random_range(0.0..20.0);
    let ed = match r.random_range(0..4) {
        0 => 0.0,
        1 => d + r.random_range(0.0..2.0), // inner radius clipped at 0
        _ => r.random_range(0.0..d.max(0.1)),
    };
    // Bearings all around, often right at ±pi (crossing the cut).
    let t = if r.random_bool(0.3) {
        std::f64::consts::PI * if r.random_bool(0.5) { 1.0 } else { -1.0 }
            + r.random_range(-0.1..0.1)
    } else {
        r.random_range(-10.0..10.0)
    };
    let et = match r.random_range(0..5) {
        0 => 0.0,
        1 => r.random_range(1.5..4.0),
        _ => r.random_range(0.0..0.5),
    };
    (d, ed, t, et)
}

proptest! {
    #![proptest_config(soundness_config(10))]

    /// Proposition 4.2: the box contains every sample and no face is farther than the
    /// sampling resolution from the samples' extent (exact), for M_L and M_R = -M_L.
    #[test]
    fn prop42_exact(seed in any::<u64>()) {
        let (d, ed, t, et) = sector_params(seed);
        let s = AnnularSector::new(d, ed, t, et).unwrap();
        let pts = sector_samples(d, ed, t, et, 30);
        let b: Box2 = s.landmark_offset_box();
        let r: Box2 = s.robot_offset_box();
        for p in &pts {
            prop_assert!(b.contains(p), "{p:?} outside {b:?}");
            prop_assert!(r.contains(&-p));
        }
        let (lo, hi) = bbox(&pts);
        // Angular resolution 2 et / 240 at radius <= d + ed.
        let res = (d + ed) * (2.0 * et.min(std::f64::consts::PI) / 120.0).powi(2) + 1e-9 * (1.0 + d + ed);
        prop_assert!((b.lower() - lo).amax() <= res && (hi - b.upper()).amax() <= res,
            "not tight: box [{:?}, {:?}] samples [{lo:?}, {hi:?}]", b.lower(), b.upper());
    }

    /// Proposition 4.3: the parallelogram contains every sample (and M_R's contains -M_L).
    #[test]
    fn prop43_contains(seed in any::<u64>()) {
        let (d, ed, t, et) = sector_params(seed);
        let s = AnnularSector::new(d, ed, t, et).unwrap();
        let p = s.landmark_offset_parallelogram();
        let m = s.robot_offset_parallelogram();
        for q in sector_samples(d, ed, t, et, 16) {
            prop_assert!(p.contains(&q), "{q:?} outside {p:?}");
            prop_assert!(m.contains(&-q));
        }
        // Its area is that of the rectangle of Proposition 4.3 (below pi/2).
        if et > 0.0 && et < std::f64::consts::FRAC_PI_2 && ed > 0.0 {
            let dmax = d + ed;
            let dmin = (d - ed).max(0.0) * et.cos();
            let area = 4.0 * 0.5 * (dmax - dmin) * dmax * et.sin();
            prop_assert!((p.volume() - area).abs() <= 1e-9 * (1.0 + area));
        }
    }

    /// The odometry helper contains R(theta) b for every sampled theta and body-box point b,
    /// and its extent in the heading frame is exact (the samples reach it).
    #[test]
    fn odometry_contains_and_is_tight(seed in any::<u64>()) {
        let mut r = StdRng::seed_from_u64(seed);
        let body = Vector2::new(r.random_range(-2.0..2.0), r.random_range(-1.0..1.0));
        let eps = Vector2::new(r.random_range(0.0..0.3), r.random_range(0.0..0.3));
        let h = r.random_range(-7.0..7.0);
        let eh = [0.0, 0.01, 0.2, 1.0, 3.5][r.random_range(0..5)];
        let p = world_displacement(&body, &eps, h, eh).unwrap();
        let rot = |a: f64| Matrix2::new(a.cos(), -a.sin(), a.sin(), a.cos());
        let mut frame = Vec::new();
        let n = 10;
        for i in 0..=n {
            for j in 0..=n {
                let b = body + Vector2::new(
                    eps.x * (2.0 * i as f64 / n as f64 - 1.0),
                    eps.y * (2.0 * j as f64 / n as f64 - 1.0),
                );
                for k in 0..=n {
                    let dl = eh.min(std::f64::consts::PI) * (2.0 * k as f64 / n as f64 - 1.0);
                    let x = rot(h + dl) * b;
                    prop_assert!(p.contains(&x), "{x:?} outside {p:?}");
                    frame.push(rot(dl) * b);
                }
            }
        }
        // Heading frame: p = R(h) rectangle; its half-widths against the samples' extent.
        let g = rot(-h) * p.generators();
        let half = Vector2::new(g[(0, 0)].abs() + g[(0, 1)].abs(), g[(1, 0)].abs() + g[(1, 1)].abs());
        let (lo, hi) = bbox(&frame);
        let res = 0.5 * (body.norm() + eps.norm()) * (2.0 * eh.min(3.2) / n as f64).powi(2) + 1e-9;
        prop_assert!(2.0 * half.x <= hi.x - lo.x + 2.0 * res && 2.0 * half.y <= hi.y - lo.y + 2.0 * res,
            "not tight: half {half:?}, samples [{lo:?}, {hi:?}]");
    }

    /// velocity_displacement contains the exact unicycle move (64 exact sub-chords) for
    /// sampled v, omega and initial heading within their bounds.
    #[test]
    fn velocity_odometry_contains(seed in any::<u64>()) {
        let mut r = StdRng::seed_from_u64(seed);
        let (v, w, dt) = (r.random_range(-1.0..1.0), r.random_range(-3.0..3.0), r.random_range(0.0..2.0));
        let (ev, ew, h, eh) = (r.random_range(0.0..0.2), r.random_range(0.0..0.5), r.random_range(-4.0..4.0), r.random_range(0.0..0.3));
        let p = velocity_displacement(v, w, dt, ev, ew, h, eh).unwrap();
        for _ in 0..30 {
            let pick = |r: &mut StdRng| [-1.0, 1.0, r.random_range(-1.0..1.0)][r.random_range(0..3)];
            let (vv, ww, th) = (v + ev * pick(&mut r), w + ew * pick(&mut r), h + eh * pick(&mut r));
            let n = 64;
            let step = dt / n as f64;
            let x = (0..n).fold(Vector2::zeros(), |acc, i| {
                let a = th + ww * step * (i as f64 + 0.5);
                let half = 0.5 * ww * step;
                let chord = vv * step * if half.abs() < 1e-12 { 1.0 } else { half.sin() / half };
                acc + Vector2::new(a.cos(), a.sin()) * chord
            });
            // The reference's own rounding (64 terms) against a set that may be a segment.
            let tol = 1e-12;
            let inside = p.contains(&x) || {
                let t = p.generators();
                let c = p.center();
                // Nearest point of the (possibly thin) rectangle, by clamping in its frame.
                let cols = [t.column(0).into_owned(), t.column(1).into_owned()];
                let mut y = *c;
                for col in cols {
                    let n2 = col.norm_squared();
                    if n2 > 0.0 {
                        let a = ((x - c).dot(&col) / n2).clamp(-1.0, 1.0);
                        y += col * a;
                    }
                }
                (y - x).norm() <= tol
            };
            prop_assert!(inside, "{x:?} outside {p:?}");
        }
    }
}
