//! Frames instead of contour points (SPEC 7.2, "From images"): [`GrayImage`] and the renderer
//! [`ApproachScene`]: synthetic grayscale frames of a planar textured object (its outline a
//! closed B-spline, a sinusoidal texture fixed on the object) in front of a textured background,
//! seen by a pinhole camera that moves at constant speed towards a point of the object plane:
//! its center (approach along the optical axis) or any other point (off-center). The plane is
//! fronto-parallel, so each frame's contour is exactly the B-spline with the control points
//! scaled by s(t) = 1 / (1 - t / tau0) about the image of the target point: the true time to
//! contact is tau(t) = tau0 - t. Anti-aliased by exact coverage of a dense inscribed polygon on
//! 4 sub-rows per pixel; the polygon is dense enough that it stays within
//! [`ApproachScene::CONTOUR_TOLERANCE`] of the B-spline at every parameter, so the renderer
//! satisfies the scene model of [`super::edge_certificate`] with [`ApproachScene::scene_bounds`].
//! The edge search is in [`super::edges`] (re-exported here).
//!
//! Pixel (row i, column j) has its center at (x, y) = (j, i); y points down.

pub use super::edge_certificate::SceneBounds;
pub use super::edges::{
    functional_half_width, measure_edges, search_edges, EdgeBound, EdgeMeasurement, EdgeSearch,
};
pub use super::gray_image::GrayImage;
use super::ClosedBSpline;
use crate::check::finite_scalar;
use crate::{Error, Result};

/// Background intensity: BACKGROUND.0 + BACKGROUND.1 sin(x / 23) sin(y / 17).
const BACKGROUND: (f64, f64) = (0.25, 0.05);
/// Object intensity: OBJECT.0 + OBJECT.1 sin(2 pi X / lambda) sin(2 pi Y / lambda).
const OBJECT: (f64, f64) = (0.75, 0.08);

/// The camera and the approached object.
#[derive(Debug, Clone, PartialEq)]
pub struct ApproachScene {
    /// Image size.
    pub width: usize,
    /// Image size.
    pub height: usize,
    /// Focal length (pixels).
    pub focal: f64,
    /// Initial distance d0 of the object plane (m).
    pub distance: f64,
    /// True time to contact at t = 0 (s): the camera speed is d0 / tau0.
    pub tau0: f64,
    /// Outline control points in the object plane (m), relative to the point on the optical
    /// axis at t = 0.
    pub outline_x: Vec<f64>,
    /// See `outline_x`.
    pub outline_y: Vec<f64>,
    /// B-spline degree of the outline.
    pub degree: usize,
    /// Point of the object plane the camera moves towards (m; (0, 0): along the optical axis).
    pub target: (f64, f64),
    /// Bounded pixel noise: uniform in [-noise, noise].
    pub noise: f64,
}

/// splitmix64: a small deterministic generator for the pixel noise.
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

impl ApproachScene {
    fn validate(&self) -> Result<ClosedBSpline> {
        for (v, what) in [
            (self.focal, "focal"),
            (self.distance, "distance"),
            (self.tau0, "tau0"),
            (self.noise, "noise"),
            (self.target.0, "target"),
            (self.target.1, "target"),
        ] {
            finite_scalar(v, what)?;
        }
        if !(self.focal > 0.0 && self.distance > 0.0 && self.tau0 > 0.0 && self.noise >= 0.0) {
            return Err(Error::Invalid(
                "focal, distance and tau0 must be positive, noise non-negative".into(),
            ));
        }
        if self.width < 2 || self.height < 2 || self.width * self.height > 1 << 26 {
            return Err(Error::Invalid("image size out of range".into()));
        }
        if self.outline_x.len() != self.outline_y.len()
            || self
                .outline_x
                .iter()
                .chain(&self.outline_y)
                .any(|v| !v.is_finite())
        {
            return Err(Error::Invalid(
                "outline: equal numbers of finite x and y values".into(),
            ));
        }
        ClosedBSpline::new(self.degree, self.outline_x.len())
    }

    /// Distance (px) between the rendered polygon and the B-spline contour at every parameter
    /// (the chord bound with 10% left for rounding).
    pub const CONTOUR_TOLERANCE: f64 = 1e-3;

    /// The scene bounds the renderer satisfies by construction (intensity ranges of the
    /// background and object textures, the noise bound, the contour tolerance), each widened by
    /// 1e-12 for rounding: what the certified edge bound of [`super::edges`] is stated under.
    pub fn scene_bounds(&self) -> SceneBounds {
        let w = |(c, a): (f64, f64)| (c - a - 1e-12, c + a + 1e-12);
        SceneBounds {
            background: w(BACKGROUND),
            object: w(OBJECT),
            noise: self.noise * (1.0 + 1e-12) + 1e-12,
            contour_tolerance: Self::CONTOUR_TOLERANCE,
        }
    }

    /// Image scale s(t) = 1 / (1 - t / tau0).
    pub fn scale(&self, t: f64) -> f64 {
        1.0 / (1.0 - t / self.tau0)
    }

    /// Object-plane point (X, Y) -> pixel at time t.
    fn project(&self, t: f64, x: f64, y: f64) -> (f64, f64) {
        let a = t / self.tau0;
        let (cx, cy) = self.principal();
        let k = self.focal * self.scale(t) / self.distance;
        (
            cx + k * (x - a * self.target.0),
            cy + k * (y - a * self.target.1),
        )
    }

    fn principal(&self) -> (f64, f64) {
        (
            0.5 * (self.width as f64 - 1.0),
            0.5 * (self.height as f64 - 1.0),
        )
    }

    /// The image control points of the contour at time t (exact: an affine image of the
    /// outline). Errors: invalid scene, t >= tau0 (contact).
    pub fn contour_control_points(&self, t: f64) -> Result<(Vec<f64>, Vec<f64>)> {
        self.validate()?;
        finite_scalar(t, "t")?;
        if t >= self.tau0 {
            return Err(Error::Invalid(format!(
                "t = {t} is at or after contact (tau0 = {})",
                self.tau0
            )));
        }
        Ok(self
            .outline_x
            .iter()
            .zip(&self.outline_y)
            .map(|(x, y)| self.project(t, *x, *y))
            .unzip())
    }

    /// Render the frame at time t (seed: the pixel noise).
    pub fn render(&self, t: f64, seed: u64) -> Result<GrayImage> {
        let spline = self.validate()?;
        let (px, py) = self.contour_control_points(t)?;
        let m = px.len();
        // Dense inscribed polygon: |P(u) - c(u)| <= (du^2 / 8) max |c''| and |c''| <= max_i
        // |second difference of the control points| (unit knot spacing), so per_span vertices
        // per span keep the polygon within 0.9 CONTOUR_TOLERANCE (the rest covers rounding).
        let k2 = (0..m)
            .map(|i| {
                let (a, b, c) = (i, (i + 1) % m, (i + 2) % m);
                (px[c] - 2.0 * px[b] + px[a]).hypot(py[c] - 2.0 * py[b] + py[a])
            })
            .fold(0.0, f64::max);
        let per_span = (k2 / (8.0 * 0.9 * Self::CONTOUR_TOLERANCE))
            .sqrt()
            .ceil()
            .max(16.0);
        if per_span.is_nan() || per_span > 65536.0 {
            return Err(Error::Invalid(format!(
                "the contour at t = {t} is too large to render within the contour tolerance"
            )));
        }
        let per_span = per_span as usize;
        let total = per_span * m;
        let poly: Vec<(f64, f64)> = (0..total)
            .map(|k| spline.point(&px, &py, k as f64 / per_span as f64))
            .collect::<Result<_>>()?;
        let (w, h) = (self.width, self.height);
        let mut coverage = vec![0.0f64; w * h];
        const SUB: usize = 4;
        let mut xs: Vec<f64> = Vec::new();
        for i in 0..h {
            for sr in 0..SUB {
                let y = i as f64 - 0.5 + (sr as f64 + 0.5) / SUB as f64;
                xs.clear();
                for e in 0..total {
                    let (x0, y0) = poly[e];
                    let (x1, y1) = poly[(e + 1) % total];
                    if (y0 <= y && y < y1) || (y1 <= y && y < y0) {
                        xs.push(x0 + (y - y0) * (x1 - x0) / (y1 - y0));
                    }
                }
                xs.sort_by(|a, b| a.total_cmp(b));
                for pair in xs.chunks_exact(2) {
                    let (a, b) = (pair[0] + 0.5, pair[1] + 0.5); // pixel j covers [j, j+1) here
                    let (a, b) = (a.max(0.0), b.min(w as f64));
                    if a >= b {
                        continue;
                    }
                    let (ja, jb) = (a.floor() as usize, (b.ceil() as usize).min(w));
                    for j in ja..jb {
                        let lo = a.max(j as f64);
                        let hi = b.min(j as f64 + 1.0);
                        if hi > lo {
                            coverage[i * w + j] += (hi - lo) / SUB as f64;
                        }
                    }
                }
            }
        }
        let a = t / self.tau0;
        let (cx, cy) = self.principal();
        let k = self.focal * self.scale(t) / self.distance;
        // Texture wavelength: a third of the outline's mean radius (object plane).
        let radius = self
            .outline_x
            .iter()
            .zip(&self.outline_y)
            .map(|(x, y)| x.hypot(*y))
            .sum::<f64>()
            / m as f64;
        let lambda = (radius / 3.0).max(1e-12);
        let two_pi = std::f64::consts::TAU;
        let mut state = seed ^ 0x5eed_7cc0_u64;
        let mut data = vec![0.0; w * h];
        for i in 0..h {
            for j in 0..w {
                let bg =
                    BACKGROUND.0 + BACKGROUND.1 * (j as f64 / 23.0).sin() * (i as f64 / 17.0).sin();
                let c = coverage[i * w + j].min(1.0);
                let mut v = bg;
                if c > 0.0 {
                    let ox = (j as f64 - cx) / k + a * self.target.0;
                    let oy = (i as f64 - cy) / k + a * self.target.1;
                    let obj = OBJECT.0
                        + OBJECT.1 * (two_pi * ox / lambda).sin() * (two_pi * oy / lambda).sin();
                    v = bg + c * (obj - bg);
                }
                if self.noise > 0.0 {
                    v += self.noise * (2.0 * splitmix(&mut state) - 1.0);
                }
                data[i * w + j] = v;
            }
        }
        GrayImage::new(w, h, data)
    }
}
