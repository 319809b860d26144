//! Time to contact, the image measurement stage (SPEC 7.2 "From images", issue 13): the stated
//! edge bound of [`EdgeSearch`] (1 px by default) is an assumption about the renderer and the
//! search, not a theorem; this property checks it on rendered frames of the E9 scene — random
//! times over the whole approach, both sequences and a random target, with and without pixel
//! noise, predicted contours off by a few pixels and a few percent — for both quantities the
//! tracker relies on: the distance from every detected edge point z_k to the true contour, and
//! the normal measurement |n_k . (z_k - c(u_k))| against the true curve point at the same
//! parameter u_k (this includes the tangential slip of the parameter).

mod common;
mod ttc_common;

use common::config;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::ttc::image::{measure_edges, EdgeSearch};
use smest_core::ttc::ShapeSpace;
use ttc_common::scene;

const M: usize = 8;

/// Distance from p to the densely sampled curve of control points (cx, cy).
fn distance_to_curve(sp: &ShapeSpace, cx: &[f64], cy: &[f64], p: (f64, f64)) -> f64 {
    let n = 4000;
    let pts: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            sp.spline()
                .point(cx, cy, i as f64 * M as f64 / n as f64)
                .unwrap()
        })
        .collect();
    let mut best = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
        best = best.min((p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy));
    }
    best
}

proptest! {
    #![proptest_config(config(250))]
    #[test]
    fn edges_within_the_stated_bound(seed in any::<u64>(), which in 0usize..3, noisy in any::<bool>()) {
        let mut rng = StdRng::seed_from_u64(seed);
        let target = match which {
            0 => (0.0, 0.0),
            1 => (0.63, 0.05),
            _ => (rng.random_range(-0.5..0.5), rng.random_range(-0.3..0.3)),
        };
        let sc = scene(target, if noisy { 0.02 } else { 0.0 });
        let t = rng.random_range(0.0..10.0);
        let (tx, ty) = sc.contour_control_points(0.0).unwrap();
        let sp = ShapeSpace::new(&tx, &ty, 3).unwrap();
        let img = sc.render(t, seed).unwrap();
        let (cx, cy) = sc.contour_control_points(t).unwrap();
        let q_true = sp.shape_of(&cx, &cy).unwrap();
        let mut q = q_true;
        q[0] += rng.random_range(-3.0..3.0);
        q[1] += rng.random_range(-3.0..3.0);
        for v in &mut q[2..4] {
            *v *= 1.0 + rng.random_range(-0.03..0.03);
        }
        for v in &mut q[4..6] {
            *v += rng.random_range(-0.01..0.01);
        }
        let u: Vec<f64> = (0..32).map(|k| k as f64 * M as f64 / 32.0).collect();
        let opts = EdgeSearch::default();
        let edges = measure_edges(&img, &sp, &q, &u, &vec![15.0; u.len()], &opts).unwrap();
        prop_assert!(edges.len() >= 28, "t = {t}: only {} edges", edges.len());
        for e in &edges {
            let d = distance_to_curve(&sp, &cx, &cy, e.point);
            prop_assert!(d <= opts.edge_bound, "t = {t}, u = {}: {d} px from the contour", e.param);
            let c = sp.spline().point(&cx, &cy, e.param).unwrap();
            let nd = (e.normal.0 * (e.point.0 - c.0) + e.normal.1 * (e.point.1 - c.1)).abs();
            prop_assert!(nd <= opts.edge_bound, "t = {t}, u = {}: normal error {nd} px", e.param);
        }
    }
}
