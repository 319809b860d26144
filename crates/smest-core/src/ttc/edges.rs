//! The measurement stage from images (SPEC 7.2, "From images"): the edge search along the normals
//! of the predicted contour, and the frame step of both trackers.
//!
//! At each parameter u_k the predicted contour point p_k and unit normal n_k are computed; the
//! image is sampled along p_k + r n_k, |r| <= window_k, at quarter-pixel steps (bilinear), and the
//! strongest intensity step (central difference, refined by a parabola) is the edge z_k. Points
//! whose window leaves the image or whose strongest step is below `min_contrast` are dropped.
//!
//! What the tracker is told about each edge is its [`EdgeBound`]:
//! - [`EdgeBound::Certified`] (the guaranteed mode): the search also certifies, from the pixels,
//!   the predicted set and the stated [`SceneBounds`], an interval along n_k containing the true
//!   crossing, and the tangential slip of the parameter ([`super::edge_certificate`]); the
//!   tracker measures n_k . curve(u_k) in that interval widened by the slip. Edges whose
//!   certificate fails are dropped. Nothing is left to a margin.
//! - [`EdgeBound::Stated`] (the former fixed bound, an explicit option): |n_k . (z_k -
//!   curve(u_k))| <= bound is assumed, not proven (it neglects the slip; checked on rendered
//!   frames by `ttc_edges.rs`).

pub use super::edge_certificate::functional_half_width;
use super::edge_certificate::{Certifier, SceneBounds};
use super::gray_image::GrayImage;
use super::kalman::KalmanTracker;
use super::shape_space::ShapeSpace;
use super::tracker::{ContourTracker, NormalColumns, TtcEstimate};
use super::StateLayout;
use crate::check::finite_scalar;
use crate::{Error, Result, StateSet};

/// Search-and-narrow passes of a frame in the certified mode.
const CERTIFIED_PASSES: usize = 4;

/// One edge found along a normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeMeasurement {
    /// Curve parameter u_k.
    pub param: f64,
    /// The edge point z_k (the strongest step).
    pub point: (f64, f64),
    /// The unit normal n_k of the predicted contour at u_k.
    pub normal: (f64, f64),
    /// Signed distance of z_k along the normal from the predicted point p_k.
    pub offset: f64,
    /// |intensity step| at the edge (per pixel).
    pub strength: f64,
    /// Offsets [lo, hi] along n_k from p_k of the crossing of the true contour: certified in the
    /// certified mode, `offset +- bound` (stated) otherwise.
    pub interval: (f64, f64),
    /// Bound on the tangential slip: n_k . (curve(u_k) - p_k) lies in `interval` widened by it
    /// (0 in the stated mode, which neglects it).
    pub slip: f64,
}

impl EdgeMeasurement {
    /// The normal measurement: (center point, half-width) with |n . (curve(u) - center)| <=
    /// half-width.
    pub fn normal_measurement(&self) -> ((f64, f64), f64) {
        let (lo, hi) = self.interval;
        let mid = 0.5 * (lo + hi);
        let half = ((hi - mid).max(mid - lo) + self.slip) * (1.0 + 4.0 * f64::EPSILON);
        let p = (
            self.point.0 - self.offset * self.normal.0,
            self.point.1 - self.offset * self.normal.1,
        );
        ((p.0 + mid * self.normal.0, p.1 + mid * self.normal.1), half)
    }
}

/// What bounds an edge (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EdgeBound {
    /// A stated bound (pixels) on |n . (z - curve(u))|: an assumption.
    Stated(f64),
    /// The certificate under the stated scene bounds: a guarantee.
    Certified(SceneBounds),
}

/// Options of the measurement stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeSearch {
    /// The bound of each edge.
    pub bound: EdgeBound,
    /// Largest half-length of a search window (pixels).
    pub max_window: f64,
    /// Smallest accepted intensity step per pixel.
    pub min_contrast: f64,
}

impl Default for EdgeSearch {
    /// The stated 1 px bound (the former default), windows up to 40 px, contrast 0.05.
    fn default() -> Self {
        EdgeSearch {
            bound: EdgeBound::Stated(1.0),
            max_window: 40.0,
            min_contrast: 0.05,
        }
    }
}

impl EdgeSearch {
    /// The certified bound under `scene`, the default window and contrast.
    pub fn certified(scene: SceneBounds) -> Self {
        EdgeSearch {
            bound: EdgeBound::Certified(scene),
            ..EdgeSearch::default()
        }
    }

    fn validate(&self) -> Result<()> {
        let stated = match self.bound {
            EdgeBound::Stated(b) => b,
            EdgeBound::Certified(s) => {
                s.validate()?;
                0.0
            }
        };
        for (v, what) in [
            (stated, "edge_bound"),
            (self.max_window, "max_window"),
            (self.min_contrast, "min_contrast"),
        ] {
            finite_scalar(v, what)?;
            crate::check::nonnegative(v, what)?;
        }
        Ok(())
    }

    /// The stated bound, 0 for the certified mode (used for the window margin).
    fn stated(&self) -> f64 {
        match self.bound {
            EdgeBound::Stated(b) => b,
            EdgeBound::Certified(_) => 0.0,
        }
    }
}

/// The strongest-step search along the normals of the contour of shape `q` (full Q) at `params`,
/// each within its window half-length `windows[k]` (clamped to [1, max_window] pixels), with the
/// stated bound of `opts` (the certified bound needs the set: [`search_edges`]).
pub fn measure_edges(
    image: &GrayImage,
    space: &ShapeSpace,
    q: &[f64; 6],
    params: &[f64],
    windows: &[f64],
    opts: &EdgeSearch,
) -> Result<Vec<EdgeMeasurement>> {
    if let EdgeBound::Certified(_) = opts.bound {
        return Err(Error::Invalid(
            "the certified edge bound needs the predicted set: use search_edges or step_frame"
                .into(),
        ));
    }
    crate::check::length(windows.len(), params.len(), "windows")?;
    opts.validate()?;
    if params.iter().chain(windows).any(|v| !v.is_finite()) {
        return Err(Error::NonFinite {
            what: "params / windows",
        });
    }
    let bound = opts.stated();
    let mut out = Vec::with_capacity(params.len());
    let mut prof: Vec<f64> = Vec::new();
    for (u, win) in params.iter().zip(windows) {
        let Some((p, n)) = space.point_and_normal(q, *u) else {
            continue;
        };
        let win = win.clamp(1.0, opts.max_window.max(1.0));
        if let Some((r, strength)) = strongest_step(image, p, n, win, &mut prof) {
            if strength < opts.min_contrast {
                continue;
            }
            out.push(EdgeMeasurement {
                param: *u,
                point: (p.0 + r * n.0, p.1 + r * n.1),
                normal: n,
                offset: r,
                strength,
                interval: (r - bound, r + bound),
                slip: 0.0,
            });
        }
    }
    Ok(out)
}

/// Offset and strength of the strongest step along p + r n, |r| <= win; `None` when the
/// profile leaves the image.
fn strongest_step(
    image: &GrayImage,
    (x, y): (f64, f64),
    (nx, ny): (f64, f64),
    win: f64,
    prof: &mut Vec<f64>,
) -> Option<(f64, f64)> {
    const STEP: f64 = 0.25;
    let count = (win / STEP).ceil() as usize + 1; // samples on each side, one extra
    prof.clear();
    for s in 0..=(2 * count) {
        let r = (s as f64 - count as f64) * STEP;
        prof.push(image.sample(x + r * nx, y + r * ny)?);
    }
    // Central differences on the interior samples, strongest |step| within the window.
    let g = |s: usize| ((prof[s + 1] - prof[s - 1]) / (2.0 * STEP)).abs();
    let (mut best, mut at) = (0.0, 0usize);
    for s in 1..prof.len() - 1 {
        if g(s) > best {
            (best, at) = (g(s), s);
        }
    }
    let mut r = (at as f64 - count as f64) * STEP;
    if at >= 2 && at + 2 < prof.len() {
        let (gm, g0, gp) = (g(at - 1), g(at), g(at + 1));
        let den = gm - 2.0 * g0 + gp;
        if den < 0.0 {
            r += STEP * (0.5 * (gm - gp) / den).clamp(-0.5, 0.5);
        }
    }
    Some((r, best))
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

/// The edge search of one frame along the normals of the center contour `q` (full Q) of the
/// set `set` (layout `layout`): windows from the range of the normal functional over the set
/// (plus the stated bound, or 1 px), the strongest steps, and in the certified mode the
/// certificate of each edge (edges whose certificate fails are dropped). The certificate is
/// sound whenever the true state is in `set` and the stated scene bounds hold.
pub fn search_edges(
    image: &GrayImage,
    space: &ShapeSpace,
    layout: StateLayout,
    q: &[f64; 6],
    set: &StateSet,
    params: &[f64],
    opts: &EdgeSearch,
) -> Result<Vec<EdgeMeasurement>> {
    opts.validate()?;
    if params.iter().any(|u| !u.is_finite()) {
        return Err(Error::NonFinite { what: "params" });
    }
    let margin = match opts.bound {
        EdgeBound::Stated(b) => b,
        EdgeBound::Certified(_) => 1.0,
    };
    let windows: Vec<f64> = params
        .iter()
        .map(|u| match space.point_and_normal(q, *u) {
            Some((_, n)) => functional_half_width(set, &normal_row(space, layout, *u, n)) + margin,
            None => 0.0,
        })
        .collect();
    let stated = EdgeSearch {
        bound: EdgeBound::Stated(opts.stated()),
        ..*opts
    };
    let mut edges = measure_edges(image, space, q, params, &windows, &stated)?;
    if let EdgeBound::Certified(scene) = opts.bound {
        let cert = Certifier::new(space, layout, set, &scene)?;
        edges.retain_mut(|e| {
            let p = (
                e.point.0 - e.offset * e.normal.0,
                e.point.1 - e.offset * e.normal.1,
            );
            match cert.certify(image, e.param, p, e.normal) {
                Some(c) => {
                    (e.interval, e.slip) = (c.interval, c.slip);
                    true
                }
                None => false,
            }
        });
    }
    Ok(edges)
}

/// The measurement columns of the edges for `step_normals`.
fn columns(edges: &[EdgeMeasurement]) -> NormalColumns {
    let mut cols = NormalColumns::default();
    for e in edges {
        let ((x, y), b) = e.normal_measurement();
        cols.push(x, y, e.normal, e.param, b);
    }
    cols
}

impl ContourTracker {
    /// One frame from an image: predict, search the edges along the normals of the predicted
    /// center contour with windows set by the predicted set ([`search_edges`]), then correct
    /// with the normal measurements of the edges ([`EdgeMeasurement::normal_measurement`]).
    /// Returns the estimate and the edges used.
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
            return Ok((self.step_normals(&NormalColumns::default())?, Vec::new()));
        }
        // Certified mode: passes of search and narrowing — edges certified against the
        // predicted set narrow it, so that more certify against the narrowed set (a smaller
        // tangential range); the update then uses all of them.
        let passes = match opts.bound {
            EdgeBound::Stated(_) => 1,
            EdgeBound::Certified(_) => CERTIFIED_PASSES,
        };
        let mut used: Vec<EdgeMeasurement> = Vec::new();
        let mut open: Vec<f64> = params.to_vec();
        for pass in 0..passes {
            let (q, _) = self.center_shape();
            let layout = self.config().layout;
            let found = search_edges(
                image,
                self.shape_space(),
                layout,
                &q,
                self.set(),
                &open,
                opts,
            )?;
            if found.is_empty() {
                break;
            }
            open.retain(|u| !found.iter().any(|e| e.param == *u));
            used.extend(found);
            if pass + 1 < passes && (open.is_empty() || !self.narrow(&columns(&used))?) {
                break;
            }
        }
        Ok((self.step_normals(&columns(&used))?, used))
    }
}

impl KalmanTracker {
    /// One frame from an image, as [`ContourTracker::step_frame`], with windows (and the
    /// certificate's set) from the box around the predicted confidence ellipsoid: a confidence
    /// statement, not a guarantee.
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
        let edges = search_edges(image, self.shape_space(), layout, &q, &set, params, opts)?;
        Ok((self.step_normals(&columns(&edges))?, edges))
    }
}
