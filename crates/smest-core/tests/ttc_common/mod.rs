//! The approach scene shared by the TTC tracker tests and the TTC benches: the E9 object
//! (8-control-point cubic outline) on a 640 x 480 frame, tau(0) = 12.5 s.

use smest_core::ttc::image::ApproachScene;
use smest_core::ttc::tracker::default_initial_center;
use smest_core::ttc::{ModelError, MotionModel, ShapeSpace, StateLayout, TrackerConfig};
use smest_core::Shape;

/// Control points of the outline.
const M: usize = 8;

/// The scene, the object centered on `target`, pixel noise `noise`.
pub fn scene(target: (f64, f64), noise: f64) -> ApproachScene {
    let (x, y): (Vec<f64>, Vec<f64>) = (0..M)
        .map(|i| {
            let th = std::f64::consts::TAU * i as f64 / M as f64;
            let r = 1.0 + 0.15 * (3.0 * th + 0.3).sin();
            (0.6 * r * th.cos(), 0.42 * r * th.sin())
        })
        .unzip();
    ApproachScene {
        width: 640,
        height: 480,
        focal: 500.0,
        distance: 10.0,
        tau0: 12.5,
        outline_x: x,
        outline_y: y,
        degree: 3,
        target,
        noise,
    }
}

/// Distance from p to the densely sampled curve of control points (cx, cy).
#[allow(dead_code)]
pub fn distance_to_curve(sp: &ShapeSpace, cx: &[f64], cy: &[f64], p: (f64, f64)) -> f64 {
    let n = 4000;
    let m = sp.count() as f64;
    let pts: Vec<(f64, f64)> = (0..n)
        .map(|i| sp.spline().point(cx, cy, i as f64 * m / n as f64).unwrap())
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

/// The scene and the shape space of its contour at t = 0 (the tracker's template).
#[allow(dead_code)]
pub fn scene_and_space(target: (f64, f64), noise: f64) -> (ApproachScene, ShapeSpace) {
    let sc = scene(target, noise);
    let (tx, ty) = sc.contour_control_points(0.0).unwrap();
    let sp = ShapeSpace::new(&tx, &ty, 3).unwrap();
    (sc, sp)
}

/// The tracker configuration of the E9 tests and benches (model `model`): delta = 0.5 s,
/// eps_v = 0.5 px, the default prior center with half-widths 2 px / 0.05 (shape) and 20 px/s /
/// 0.05 per s (rates).
#[allow(dead_code)]
pub fn approach_config(
    model: MotionModel,
    layout: StateLayout,
    shape: Shape,
    eps_w: f64,
    model_error: ModelError,
) -> TrackerConfig {
    let o = layout.offset();
    let qw = [2.0, 2.0, 0.05, 0.05, 0.05, 0.05];
    let rw = [20.0, 20.0, 0.05, 0.05, 0.05, 0.05];
    TrackerConfig {
        layout,
        model,
        model_error,
        delta: 0.5,
        eps_w: vec![eps_w; layout.shape_dim()],
        eps_v: 0.5,
        shape,
        initial_center: default_initial_center(layout, model),
        initial_half_widths: qw[o..].iter().chain(rw[o..].iter()).cloned().collect(),
    }
}
