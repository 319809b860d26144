//! Odometry helper: a guaranteed world-frame displacement set for robots whose odometry is in
//! the body frame, so that real logs can drive the compass SM-SLAM of SPEC 5
//! (motion (4.3) `p(k+1) = p(k) + u(k) + w(k)` needs a world-frame displacement).
//!
//! With the heading `theta` at the start of the move known to be in `[h - e, h + e]` (a
//! compass reading and its bound) and the body-frame displacement `b` in a box `B`, the world
//! displacement `R(theta) b` lies in `R(h) X`, `X = { R(delta) b : |delta| <= e, b in B }`.
//! The helper returns `R(h) B{X}`, a rectangle (a parallelogram) in the heading frame, where
//! `B{X}` is the exact bounding box of `X`: for a fixed `delta` a linear functional is
//! extreme at a corner of `B`, so `B{X}` is the bounding box of the arcs traced by the four
//! corners, i.e. of the arc end points and of the points where an arc crosses an axis
//! direction (as in Proposition 4.2). Rounded outward.

use nalgebra::{Matrix2, Vector2};

use crate::check::{finite_scalar, finite_vector, nonnegative, nonnegative_all, scalars};
use crate::rounding::gamma;
use crate::{wrap_angle, Error, Parallelogram, Result};

/// Bounding box (lo, hi) in the heading frame of `{ R(delta) b : |delta| <= beta, b in B }`.
fn rotated_box_bounds(
    body: &Vector2<f64>,
    eps: &Vector2<f64>,
    beta: f64,
) -> (Vector2<f64>, Vector2<f64>) {
    use std::f64::consts::{FRAC_PI_2, PI};
    let mut lo = Vector2::repeat(f64::INFINITY);
    let mut hi = -lo;
    let mut add = |p: Vector2<f64>| {
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    };
    let (sb, cb) = beta.sin_cos();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            let c = Vector2::new(body.x + sx * eps.x, body.y + sy * eps.y);
            // Arc end points R(-beta) c and R(beta) c.
            add(Vector2::new(cb * c.x + sb * c.y, -sb * c.x + cb * c.y));
            add(Vector2::new(cb * c.x - sb * c.y, sb * c.x + cb * c.y));
            let r = c.x.hypot(c.y); // (norm() would underflow for tiny c)
            if r == 0.0 {
                continue;
            }
            let phi = c.y.atan2(c.x);
            for (axis, dir) in [
                (0.0, Vector2::new(1.0, 0.0)),
                (FRAC_PI_2, Vector2::new(0.0, 1.0)),
                (PI, Vector2::new(-1.0, 0.0)),
                (-FRAC_PI_2, Vector2::new(0.0, -1.0)),
            ] {
                if wrap_angle(axis - phi).abs() <= beta + gamma(16) * (1.0 + beta) {
                    add(dir * r);
                }
            }
        }
    }
    (lo, hi)
}

/// The guaranteed world-frame displacement set of a body-frame displacement `body ± eps_body`
/// (forward, left; metres) made from a heading `heading ± eps_heading` (radians): the
/// rectangle `R(h) B{X}` described in the module documentation. Contains every `R(theta) b`
/// with `|theta - heading| <= eps_heading` and `|b_i - body_i| <= eps_body_i`; its width in
/// the heading frame is exact (the minimum among rectangles aligned with the heading).
/// An `eps_heading` of pi or more means the heading is unknown. Cost O(1), no allocation.
pub fn world_displacement(
    body: &Vector2<f64>,
    eps_body: &Vector2<f64>,
    heading: f64,
    eps_heading: f64,
) -> Result<Parallelogram> {
    finite_vector(body, "body")?;
    finite_vector(eps_body, "eps_body")?;
    scalars(
        finite_scalar,
        [heading, eps_heading],
        ["heading", "eps_heading"],
    )?;
    nonnegative_all(eps_body, "eps_body")?;
    nonnegative(eps_heading, "eps_heading")?;
    let beta = eps_heading.min(std::f64::consts::PI);
    let (lo, hi) = rotated_box_bounds(body, eps_body, beta);
    let far = body.abs() + eps_body;
    let radius = far.x.hypot(far.y);
    if !radius.is_finite() {
        return Err(Error::Overflow {
            what: "odometry displacement",
        });
    }
    let h = wrap_angle(heading);
    // Rounding: cos/sin (a few ulps, of the wrapped angle too) move a point by a few ulps of
    // its radius; the frame rotation below as well.
    let pad = gamma(48) * radius * (1.0 + h.abs() + beta) + f64::MIN_POSITIVE;
    let mid = lo * 0.5 + hi * 0.5;
    let half = (hi * 0.5 - lo * 0.5).add_scalar(pad);
    let (s, c) = h.sin_cos();
    let rot = Matrix2::new(c, -s, s, c);
    let center = rot * mid;
    let generators = Matrix2::from_columns(&[rot.column(0) * half.x, rot.column(1) * half.y]);
    Parallelogram::new(center, generators)
}

/// `sin(x)/x`, 1 at 0.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-8 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// Range of `sinc` over `[a, b]`.
fn sinc_range(a: f64, b: f64) -> (f64, f64) {
    use std::f64::consts::PI;
    let amax = a.abs().max(b.abs());
    let amin = if a <= 0.0 && b >= 0.0 {
        0.0
    } else {
        a.abs().min(b.abs())
    };
    let top = sinc(amin);
    // sinc decreases on [0, pi]; its global minimum is about -0.2172 (at 4.4934).
    let bottom = if amax <= PI { sinc(amax) } else { -0.2173 };
    // A few ulps of slack for the rounding of sin.
    let slack = gamma(8) * 2.0;
    (bottom - slack, (top + slack).min(1.0 + slack))
}

/// The guaranteed world-frame displacement of a unicycle driven at constant forward velocity
/// `v ± eps_v` (m/s) and turn rate `omega ± eps_omega` (rad/s) for `dt` seconds, from a
/// heading `heading ± eps_heading`. The exact move is the chord `v dt sinc(omega dt / 2)`
/// at angle `theta + omega dt / 2`; the chord length is bounded by interval arithmetic and
/// the angle by `heading + omega dt / 2 ± (eps_heading + eps_omega dt / 2)`, then the set is
/// [`world_displacement`] of that body segment. Errors on non-finite input, negative bounds
/// or `dt < 0`.
pub fn velocity_displacement(
    v: f64,
    omega: f64,
    dt: f64,
    eps_v: f64,
    eps_omega: f64,
    heading: f64,
    eps_heading: f64,
) -> Result<Parallelogram> {
    scalars(finite_scalar, [v, omega, dt], ["v", "omega", "dt"])?;
    scalars(finite_scalar, [eps_v, eps_omega], ["eps_v", "eps_omega"])?;
    scalars(
        finite_scalar,
        [heading, eps_heading],
        ["heading", "eps_heading"],
    )?;
    scalars(
        nonnegative,
        [dt, eps_v, eps_omega, eps_heading],
        ["dt", "eps_v", "eps_omega", "eps_heading"],
    )?;
    let half_turn = 0.5 * omega * dt;
    let (s0, s1) = sinc_range(
        0.5 * (omega - eps_omega) * dt,
        0.5 * (omega + eps_omega) * dt,
    );
    let (v0, v1) = ((v - eps_v) * dt, (v + eps_v) * dt);
    let prods = [v0 * s0, v0 * s1, v1 * s0, v1 * s1];
    let lmin = prods.iter().cloned().fold(f64::INFINITY, f64::min);
    let lmax = prods.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let pad = gamma(8) * (lmin.abs() + lmax.abs());
    let (lmin, lmax) = (lmin - pad, lmax + pad);
    let body = Vector2::new(0.5 * lmin + 0.5 * lmax, 0.0);
    let eps_body = Vector2::new(0.5 * lmax - 0.5 * lmin, 0.0);
    let beta = eps_heading + 0.5 * eps_omega * dt;
    let beta = beta + gamma(4) * beta;
    world_displacement(&body, &eps_body, heading + half_turn, beta)
}
