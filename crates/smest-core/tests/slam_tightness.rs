//! Tightness oracle for one SM-SLAM update (SPEC 5, Tables 4.1 and 4.2) against the exact set
//! computed by polygon clipping: the robot update `R_p ∩ (R_l + M_R)` and the landmark update
//! `R_l ∩ (R_p(k|k) + M_L)`, where the sum with the annular sector is taken through its convex
//! hull (a fine polygon of the outer arc and the two inner corners). Every convex set
//! containing the exact result contains this hull-based set, so the ratio of areas
//! result / reference is at least 1 (up to the arc polygon) and measures the loss of the
//! set method alone.
//!
//! Guards against a regression of the parallelogram method: on 300 E6-like steps the median
//! ratio of the parallelogram sets (1.11 for the robot, 1.08 for the landmark when written)
//! must stay at most 1.25, at most that of the former Proposition 4.3 + Theorem 3.1 +
//! two-strip path (1.13 / 1.11), and below that of the boxes of the same sets.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::nalgebra::{Matrix2, Vector2};
use smest_core::slam::{RangeBearingScan, SlamOptions, SlamSet};
use smest_core::{sum_parallelograms, AnnularSector, Box2, Parallelogram, Slam};

type P2 = Vector2<f64>;

fn cross(o: &P2, a: &P2, b: &P2) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// Convex hull (counter-clockwise), Andrew's monotone chain.
fn hull(mut pts: Vec<P2>) -> Vec<P2> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let mut h: Vec<P2> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let it: Box<dyn Iterator<Item = &P2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for p in it {
            while h.len() >= start + 2 && cross(&h[h.len() - 2], &h[h.len() - 1], p) <= 0.0 {
                h.pop();
            }
            h.push(*p);
        }
        h.pop();
    }
    h
}

/// Sutherland-Hodgman: the convex polygon `subject` clipped by the convex CCW polygon `clip`.
fn clip(subject: &[P2], clip: &[P2]) -> Vec<P2> {
    let mut out = subject.to_vec();
    for i in 0..clip.len() {
        let (a, b) = (clip[i], clip[(i + 1) % clip.len()]);
        let input = std::mem::take(&mut out);
        for j in 0..input.len() {
            let (p, q) = (input[j], input[(j + 1) % input.len()]);
            let (sp, sq) = (cross(&a, &b, &p), cross(&a, &b, &q));
            if sp >= 0.0 {
                out.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                out.push(p + (q - p) * (sp / (sp - sq)));
            }
        }
        if out.is_empty() {
            break;
        }
    }
    out
}

fn area(poly: &[P2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| poly[i].x * poly[(i + 1) % n].y - poly[(i + 1) % n].x * poly[i].y)
        .sum::<f64>()
        .abs()
        / 2.0
}

fn polygon(p: &Parallelogram) -> Vec<P2> {
    hull(p.vertices().unwrap())
}

/// Polygon of the convex hull of the sector `M_L` (or `M_R = -M_L` with `sign = -1`).
fn sector_polygon(d: f64, ed: f64, t: f64, et: f64, sign: f64) -> Vec<P2> {
    let (inner, outer) = ((d - ed).max(0.0), d + ed);
    let mut pts = Vec::new();
    for j in 0..=200 {
        let a = t - et + 2.0 * et * j as f64 / 200.0;
        pts.push(P2::new(a.cos(), a.sin()) * outer * sign);
    }
    for a in [t - et, t + et] {
        pts.push(P2::new(a.cos(), a.sin()) * inner * sign);
    }
    hull(pts)
}

/// Polygon of the Minkowski sum of two convex polygons.
fn minkowski(a: &[P2], b: &[P2]) -> Vec<P2> {
    let mut pts = Vec::with_capacity(a.len() * b.len());
    for p in a {
        for q in b {
            pts.push(p + q);
        }
    }
    hull(pts)
}

fn random_parallelogram(rng: &mut StdRng, center: P2, size: f64, elong: f64) -> Parallelogram {
    let a: f64 = rng.random_range(-3.2..3.2);
    let b = a + rng.random_range(0.3..2.8);
    let (l1, l2) = (size * rng.random_range(0.3..1.0), size * elong);
    let t = Matrix2::new(l1 * a.cos(), l2 * b.cos(), l1 * a.sin(), l2 * b.sin());
    Parallelogram::new(center, t).unwrap()
}

struct Case {
    robot: Parallelogram,
    landmark: Parallelogram,
    z: (f64, f64, f64, f64),
}

/// An E6-like single step: a robot set of a few decimetres, a landmark 2-15 m away known to a
/// set elongated across or along the line of sight, a stereo-like measurement
/// (`eps_d = 0.002 d^2`, `eps_theta` 3-4 degrees) of the truth with bounded noise.
fn case(rng: &mut StdRng) -> Case {
    let rs = rng.random_range(0.05..1.0);
    let robot = random_parallelogram(rng, P2::zeros(), rs, 1.0);
    let dist: f64 = rng.random_range(2.0..15.0);
    let dir: f64 = rng.random_range(-3.2..3.2);
    let lc = P2::new(dir.cos(), dir.sin()) * dist;
    let ls = rng.random_range(0.05..0.5);
    let landmark = random_parallelogram(rng, lc, ls, 2.5);
    let pick = |rng: &mut StdRng, s: &Parallelogram| {
        s.center()
            + s.generators() * P2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
    };
    let (p, l) = (pick(rng, &robot), pick(rng, &landmark));
    let q = l - p;
    let d = q.norm();
    let (ed, et) = (0.002 * d * d, rng.random_range(3.0f64..4.0).to_radians());
    let range = d + ed * rng.random_range(-0.999..0.999);
    let bearing = q.y.atan2(q.x) + et * rng.random_range(-0.999..0.999);
    Case {
        robot,
        landmark,
        z: (range, ed, bearing, et),
    }
}

/// One update of `Slam<S>` started from the two sets; returns (robot, landmark) areas.
fn step<S: SlamSet>(robot: S, landmark: S, z: (f64, f64, f64, f64)) -> (S, S) {
    let mut slam = Slam::<S>::with_start(robot, 1, SlamOptions::default()).unwrap();
    slam.set_prior(0, landmark).unwrap();
    let zz = RangeBearingScan {
        ids: &[0],
        ranges: &[z.0],
        bearings: &[z.2],
        eps_range: &[z.1],
        eps_bearing: &[z.3],
    };
    slam.update(&zz).unwrap();
    (slam.robot().clone(), slam.landmark(0).unwrap().clone())
}

/// The former Table 4.2 path (kept as the yardstick): `P{R ∩ P{base + P{M}}}` with
/// Proposition 4.3, Theorem 3.1 and the two strips of the sum (Theorem 2.6).
fn former(
    set: &Parallelogram,
    base: &Parallelogram,
    s: &AnnularSector,
    robot: bool,
) -> Parallelogram {
    let m = if robot {
        s.robot_offset_parallelogram()
    } else {
        s.landmark_offset_parallelogram()
    };
    let c = sum_parallelograms(base, &m).unwrap();
    let mut out = set.clone();
    for strip in c.enclosing_strips() {
        out = out.intersect_strip(&strip).unwrap();
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn parallelogram_update_is_close_to_the_exact_set() {
    let mut rng = StdRng::seed_from_u64(0x5eed_0004);
    let (mut pr, mut pl, mut br, mut bl) = (vec![], vec![], vec![], vec![]);
    let (mut fr, mut fl) = (vec![], vec![]);
    for _ in 0..300 {
        let c = case(&mut rng);
        let (d, ed, t, et) = c.z;
        // Exact (hull-based) robot update, then the landmark update from the exact robot set.
        let (rp, lp) = (polygon(&c.robot), polygon(&c.landmark));
        let exact_r = clip(&rp, &minkowski(&lp, &sector_polygon(d, ed, t, et, -1.0)));
        let exact_l = clip(
            &lp,
            &minkowski(&exact_r, &sector_polygon(d, ed, t, et, 1.0)),
        );
        let (ar, al) = (area(&exact_r), area(&exact_l));
        assert!(ar > 0.0 && al > 0.0);
        let (r, l) = step(c.robot.clone(), c.landmark.clone(), c.z);
        // Sound: the result contains the exact set (its vertices, to a relative 1e-9).
        for v in &exact_r {
            let tol = 1e-9 * (1.0 + v.norm());
            // Within `tol` of r: v itself, or v moved by `tol` towards r's center (the exact
            // vertices are computed in floating point and may sit an ulp outside a boundary
            // that the step left unchanged).
            let to_center = r.center() - v;
            let inward = to_center * (tol / to_center.norm().max(tol));
            assert!(
                r.contains(v) || r.contains(&(v + inward)),
                "{v:?} outside {r:?}"
            );
        }
        pr.push(r.volume() / ar);
        pl.push(l.volume() / al);
        // The box method on the bounding boxes of the same sets.
        let (rb, lb) = step::<Box2>(c.robot.bounding_box(), c.landmark.bounding_box(), c.z);
        br.push(rb.volume() / ar);
        let sec = AnnularSector::new(d, ed, t, et).unwrap();
        let old_r = former(&c.robot, &c.landmark, &sec, true);
        fr.push(old_r.volume() / ar);
        fl.push(former(&c.landmark, &old_r, &sec, false).volume() / al);
        bl.push(lb.volume() / al);
    }
    let (mpr, mpl, mbr, mbl) = (
        median(pr.clone()),
        median(pl.clone()),
        median(br),
        median(bl),
    );
    let (mfr, mfl) = (median(fr), median(fl));
    eprintln!("median area / exact: parallelogram robot {mpr:.3} landmark {mpl:.3}; box robot {mbr:.3} landmark {mbl:.3}; former parallelogram path robot {mfr:.3} landmark {mfl:.3}");
    assert!(
        pr.iter().chain(&pl).all(|&x| x >= 1.0 - 1e-6),
        "smaller than the exact set"
    );
    // The promises of the module docs (measured 1.112 / 1.081, former path 1.132 / 1.106).
    assert!(
        mpr <= 1.25,
        "parallelogram robot update: median ratio {mpr}"
    );
    assert!(
        mpl <= 1.25,
        "parallelogram landmark update: median ratio {mpl}"
    );
    assert!(
        mpr <= mfr && mpl <= mfl,
        "looser than the former Table 4.2 path: {mpr} > {mfr} or {mpl} > {mfl}"
    );
    assert!(mpr <= mbr && mpl <= mbl, "parallelograms looser than boxes");
}
