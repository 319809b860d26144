//! Frames instead of contour points (SPEC 7.2, "From images").
//!
//! - [`ApproachScene`]: synthetic grayscale frames of a planar textured object (its outline a
//!   closed B-spline, a sinusoidal texture fixed on the object) in front of a textured background,
//!   seen by a pinhole camera that moves at constant speed towards a point of the object plane:
//!   its center (approach along the optical axis) or any other point (off-center). The plane is
//!   fronto-parallel, so each frame's contour is exactly the B-spline with the control points
//!   scaled by s(t) = 1 / (1 - t / tau0) about the image of the target point: the true time to
//!   contact is tau(t) = tau0 - t. Anti-aliased by exact horizontal coverage on 4 sub-rows.
//! - [`measure_edges`]: the measurement stage. At each parameter u_k the predicted contour point
//!   p_k and unit normal n_k are computed; the image is sampled along p_k + r n_k,
//!   |r| <= window_k, at quarter-pixel steps (bilinear), and the strongest intensity step
//!   (central difference, refined by a parabola) is the edge z_k. The stated bound `edge_bound`
//!   is on the distance from z_k to the true contour (the test verifies it on rendered frames);
//!   the tracker uses the normal component n_k . z_k = n_k . curve(u_k) +- bound, which neglects
//!   the tangential slip of the parameter (second order in the tracking error: it is covered by
//!   the bound's margin, not by a theorem). Points whose window leaves the image or whose
//!   strongest step is below `min_contrast` are dropped.
//!
//! Pixel (row i, column j) has its center at (x, y) = (j, i); y points down.

use super::kalman::KalmanTracker;
use super::shape_space::ShapeSpace;
use super::tracker::{ContourTracker, TtcEstimate};
use super::{ClosedBSpline, StateLayout};
use crate::check::finite_scalar;
use crate::{Error, Result, StateSet};

/// A grayscale image, row-major, `data[i * width + j]` = pixel (row i, column j).
#[derive(Debug, Clone, PartialEq)]
pub struct GrayImage {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Intensities (nominally in [0, 1]).
    pub data: Vec<f64>,
}

impl GrayImage {
    /// An image from its row-major data (finite values).
    pub fn new(width: usize, height: usize, data: Vec<f64>) -> Result<Self> {
        if width < 2 || height < 2 || data.len() != width * height {
            return Err(Error::Dimension {
                what: "image",
                expected: format!("width x height = {} values, at least 2 x 2", width * height),
                got: format!("{}", data.len()),
            });
        }
        if data.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "image" });
        }
        Ok(GrayImage {
            width,
            height,
            data,
        })
    }

    /// Bilinear sample at (x, y); `None` outside [0, width-1] x [0, height-1].
    pub fn sample(&self, x: f64, y: f64) -> Option<f64> {
        let (w, h) = (self.width as f64, self.height as f64);
        if !(x >= 0.0 && y >= 0.0 && x <= w - 1.0 && y <= h - 1.0) {
            return None;
        }
        let j = (x.floor() as usize).min(self.width - 2);
        let i = (y.floor() as usize).min(self.height - 2);
        let (fx, fy) = (x - j as f64, y - i as f64);
        let at = |i: usize, j: usize| self.data[i * self.width + j];
        let top = at(i, j) * (1.0 - fx) + at(i, j + 1) * fx;
        let bot = at(i + 1, j) * (1.0 - fx) + at(i + 1, j + 1) * fx;
        Some(top * (1.0 - fy) + bot * fy)
    }
}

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
        // Dense polygon of the contour (about 4 vertices per pixel of perimeter, >= 16 per span).
        let mut perim = 0.0;
        for i in 0..m {
            let j = (i + 1) % m;
            perim += (px[j] - px[i]).hypot(py[j] - py[i]);
        }
        let per_span = ((4.0 * perim / m as f64).ceil() as usize).clamp(16, 4096);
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
                let bg = 0.25 + 0.05 * (j as f64 / 23.0).sin() * (i as f64 / 17.0).sin();
                let c = coverage[i * w + j].min(1.0);
                let mut v = bg;
                if c > 0.0 {
                    let ox = (j as f64 - cx) / k + a * self.target.0;
                    let oy = (i as f64 - cy) / k + a * self.target.1;
                    let obj =
                        0.75 + 0.08 * (two_pi * ox / lambda).sin() * (two_pi * oy / lambda).sin();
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

/// One edge found by [`measure_edges`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeMeasurement {
    /// Curve parameter u_k.
    pub param: f64,
    /// The edge point z_k.
    pub point: (f64, f64),
    /// The unit normal n_k of the predicted contour at u_k.
    pub normal: (f64, f64),
    /// Signed distance along the normal from the predicted point.
    pub offset: f64,
    /// |intensity step| at the edge (per pixel).
    pub strength: f64,
}

/// Options of the measurement stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeSearch {
    /// Stated bound on the distance from a found edge to the true contour (pixels).
    pub edge_bound: f64,
    /// Largest half-length of a search window (pixels).
    pub max_window: f64,
    /// Smallest accepted intensity step per pixel.
    pub min_contrast: f64,
}

impl Default for EdgeSearch {
    fn default() -> Self {
        EdgeSearch {
            edge_bound: 1.0,
            max_window: 40.0,
            min_contrast: 0.05,
        }
    }
}

/// The edge search along the normals of the contour of shape `q` (full Q) at `params`, each
/// within its window half-length `windows[k]` (clamped to [1, max_window] pixels).
pub fn measure_edges(
    image: &GrayImage,
    space: &ShapeSpace,
    q: &[f64; 6],
    params: &[f64],
    windows: &[f64],
    opts: &EdgeSearch,
) -> Result<Vec<EdgeMeasurement>> {
    crate::check::length(windows.len(), params.len(), "windows")?;
    for (v, what) in [
        (opts.edge_bound, "edge_bound"),
        (opts.max_window, "max_window"),
        (opts.min_contrast, "min_contrast"),
    ] {
        finite_scalar(v, what)?;
        crate::check::nonnegative(v, what)?;
    }
    if params.iter().chain(windows).any(|v| !v.is_finite()) {
        return Err(Error::NonFinite {
            what: "params / windows",
        });
    }
    const STEP: f64 = 0.25;
    let mut out = Vec::with_capacity(params.len());
    let mut prof: Vec<f64> = Vec::new();
    for (u, win) in params.iter().zip(windows) {
        let Some(((x, y), (nx, ny))) = space.point_and_normal(q, *u) else {
            continue;
        };
        let win = win.clamp(1.0, opts.max_window.max(1.0));
        let count = (win / STEP).ceil() as usize + 1; // samples on each side, one extra
        prof.clear();
        let mut inside = true;
        for s in 0..=(2 * count) {
            let r = (s as f64 - count as f64) * STEP;
            match image.sample(x + r * nx, y + r * ny) {
                Some(v) => prof.push(v),
                None => {
                    inside = false;
                    break;
                }
            }
        }
        if !inside {
            continue;
        }
        // Central differences on the interior samples, strongest |step| within the window.
        let (mut best, mut at) = (0.0, 0usize);
        for s in 1..prof.len() - 1 {
            let g = ((prof[s + 1] - prof[s - 1]) / (2.0 * STEP)).abs();
            if g > best {
                best = g;
                at = s;
            }
        }
        if best < opts.min_contrast {
            continue;
        }
        let mut r = (at as f64 - count as f64) * STEP;
        if at >= 2 && at + 2 < prof.len() {
            let g = |s: usize| ((prof[s + 1] - prof[s - 1]) / (2.0 * STEP)).abs();
            let (gm, g0, gp) = (g(at - 1), g(at), g(at + 1));
            let den = gm - 2.0 * g0 + gp;
            if den < 0.0 {
                r += STEP * (0.5 * (gm - gp) / den).clamp(-0.5, 0.5);
            }
        }
        out.push(EdgeMeasurement {
            param: *u,
            point: (x + r * nx, y + r * ny),
            normal: (nx, ny),
            offset: r,
            strength: best,
        });
    }
    Ok(out)
}

/// Half-length of the range of n . curve(u) over a set of states (the window of the search):
/// the half-width of the linear functional `row` over the set, exact for boxes,
/// parallelotopes and zonotopes.
pub fn functional_half_width(set: &StateSet, row: &[f64]) -> f64 {
    match set {
        StateSet::Box(b) => b
            .half_widths()
            .iter()
            .zip(row)
            .map(|(h, r)| h * r.abs())
            .sum(),
        StateSet::Parallelotope(p) => {
            let t = p.generators();
            (0..t.ncols())
                .map(|j| {
                    (0..t.nrows())
                        .map(|i| row[i] * t[(i, j)])
                        .sum::<f64>()
                        .abs()
                })
                .sum()
        }
        StateSet::Zonotope(z) => {
            let t = z.generators();
            (0..t.ncols())
                .map(|j| {
                    (0..t.nrows())
                        .map(|i| row[i] * t[(i, j)])
                        .sum::<f64>()
                        .abs()
                })
                .sum()
        }
    }
}

/// The state row of the normal functional n . curve(u) (layout of the tracker).
pub(crate) fn normal_row(
    space: &ShapeSpace,
    layout: StateLayout,
    u: f64,
    n: (f64, f64),
) -> Vec<f64> {
    let (rx, ry) = space.point_rows(u);
    let (p, o) = (layout.shape_dim(), layout.offset());
    let mut row = vec![0.0; 2 * p];
    for i in 0..p {
        row[i] = n.0 * rx[o + i] + n.1 * ry[o + i];
    }
    row
}

/// The edge search of one frame: windows from the range of the normal functional over `set`
/// (plus the edge bound) along the normals of the center contour `q`, then the edges found
/// and their columns (x, y, nx, ny, param, bound) for `step_normals`.
fn search_edges(
    image: &GrayImage,
    space: &ShapeSpace,
    layout: StateLayout,
    q: &[f64; 6],
    set: &StateSet,
    params: &[f64],
    opts: &EdgeSearch,
) -> Result<(Vec<EdgeMeasurement>, [Vec<f64>; 6])> {
    let mut windows = Vec::with_capacity(params.len());
    for u in params {
        if !u.is_finite() {
            return Err(Error::NonFinite { what: "params" });
        }
        let w = match space.point_and_normal(q, *u) {
            Some((_, n)) => {
                let row = normal_row(space, layout, *u, n);
                functional_half_width(set, &row) + opts.edge_bound
            }
            None => 0.0,
        };
        windows.push(w);
    }
    let edges = measure_edges(image, space, q, params, &windows, opts)?;
    let mut cols: [Vec<f64>; 6] = Default::default();
    for e in &edges {
        cols[0].push(e.point.0);
        cols[1].push(e.point.1);
        cols[2].push(e.normal.0);
        cols[3].push(e.normal.1);
        cols[4].push(e.param);
        cols[5].push(opts.edge_bound);
    }
    Ok((edges, cols))
}

impl ContourTracker {
    /// One frame from an image: predict, search the edges along the normals of the predicted
    /// center contour with windows set by the predicted set (the range of the normal
    /// functional over it, plus the edge bound), then correct with the normal measurements
    /// (bound `opts.edge_bound`). Returns the estimate and the edges used.
    pub fn step_frame(
        &mut self,
        image: &GrayImage,
        params: &[f64],
        opts: &EdgeSearch,
    ) -> Result<(TtcEstimate, Vec<EdgeMeasurement>)> {
        if self.invalidated_at().is_none() {
            self.begin_frame()?;
        }
        if self.invalidated_at().is_some() {
            return Ok((self.step_normals(&[], &[], &[], &[], &[], &[])?, Vec::new()));
        }
        let (q, _) = self.center_shape();
        let layout = self.config().layout;
        let (edges, cols) = search_edges(
            image,
            self.shape_space(),
            layout,
            &q,
            self.set(),
            params,
            opts,
        )?;
        let est = self.step_normals(&cols[0], &cols[1], &cols[2], &cols[3], &cols[4], &cols[5])?;
        Ok((est, edges))
    }
}

impl KalmanTracker {
    /// One frame from an image, as [`ContourTracker::step_frame`], with windows from the box
    /// around the predicted confidence ellipsoid.
    pub fn step_frame(
        &mut self,
        image: &GrayImage,
        params: &[f64],
        opts: &EdgeSearch,
    ) -> Result<(TtcEstimate, Vec<EdgeMeasurement>)> {
        self.begin_frame()?;
        let layout = self.config().layout;
        let (q, _) = layout.expand(self.mean().as_slice())?;
        let set = StateSet::Box(self.confidence_box()?);
        let (edges, cols) =
            search_edges(image, self.shape_space(), layout, &q, &set, params, opts)?;
        let est = self.step_normals(&cols[0], &cols[1], &cols[2], &cols[3], &cols[4], &cols[5])?;
        Ok((est, edges))
    }
}
