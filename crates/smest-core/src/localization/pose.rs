//! Pose estimation from relative bearings (SPEC 4): pose box R_l x R_o, rings from bearing
//! differences, heading interval (3.32), refinement (3.34)-(3.37).

use nalgebra::{Matrix2, Vector2};

use super::box_update::box_ring_update;
use super::localizer::{bearing_pairs, check_landmarks, AngleOutlier};
use super::refine::{box_corners, refine_lp, refine_sequential, RefineMode, RefineParams, Wedge};
use super::ring::{AngleInterval, Ring};
use crate::check::{finite_scalar, nonnegative};
use crate::rounding::gamma;
use crate::sector::direction_spread;
use crate::{Box2, Error, Result};

/// (3.32) for one landmark: the headings compatible with bearing `c` (bound `eps`) of landmark
/// `l` seen from some point of `b`: `[phi_min - c - eps, phi_max - c + eps]`, phi the direction
/// from the points of `b` to `l` (its extremes are attained at vertices). `None` when `l` is
/// in `b` (every direction is possible). Rounded outward.
pub fn heading_interval(b: &Box2, l: &Vector2<f64>, c: f64, eps: f64) -> Option<AngleInterval> {
    if b.contains(l) {
        return None;
    }
    let center = b.center();
    let d0 = l - center;
    let reference = d0.y.atan2(d0.x);
    let offsets = box_corners(b).map(|v| (l - v, l.abs().max() + v.abs().max()));
    let (dmin, dmax, tol) =
        direction_spread(offsets, reference, (f64::INFINITY, f64::NEG_INFINITY))?;
    if dmax - dmin >= std::f64::consts::PI {
        return None; // only when l is on the boundary of b up to rounding
    }
    let pad = tol + gamma(8) * (c.abs() + eps + reference.abs() + 1.0);
    Some(AngleInterval::from_parts(
        reference + dmin - c - eps - pad,
        dmax - dmin + 2.0 * eps + 2.0 * pad,
    ))
}

/// Set-membership pose estimation [x, y, heading] from relative bearings (SPEC 4).
///
/// Guarantee (strict mode): if the pose starts in the prior (position box x heading interval),
/// every motion noise and every bearing error respects its bound, the true position is in
/// [`Self::position`] and the true heading in [`Self::heading`] after every call. Robust mode:
/// inconsistent measurements (a ring that misses the position box, a landmark whose heading
/// interval misses the current one, a wedge that misses the box) are skipped and recorded in
/// [`Self::outliers`]; the guarantee then holds for the inlier measurements only.
#[derive(Debug, Clone)]
pub struct PoseEstimator {
    landmarks: Vec<Vector2<f64>>,
    position: Box2,
    heading: AngleInterval,
    robust: bool,
    step: usize,
    outliers: Vec<AngleOutlier>,
    last_iterations: usize,
}

impl PoseEstimator {
    /// An estimator with the landmark map and the prior pose box R_l x R_o.
    pub fn new(
        landmarks: Vec<Vector2<f64>>,
        prior_position: Box2,
        prior_heading: AngleInterval,
        robust: bool,
    ) -> Result<Self> {
        check_landmarks(&landmarks)?;
        Ok(PoseEstimator {
            landmarks,
            position: prior_position,
            heading: prior_heading,
            robust,
            step: 0,
            outliers: Vec::new(),
            last_iterations: 0,
        })
    }

    /// The landmarks.
    pub fn landmarks(&self) -> &[Vector2<f64>] {
        &self.landmarks
    }

    /// The position box R_l.
    pub fn position(&self) -> &Box2 {
        &self.position
    }

    /// The heading interval R_o.
    pub fn heading(&self) -> AngleInterval {
        self.heading
    }

    angle_bookkeeping_getters!(
        "Measurements skipped in robust mode (pairs from rings, single landmarks from (3.32) \
         or the wedges)."
    );

    /// Refinement iterations run by the last update.
    pub fn last_iterations(&self) -> usize {
        self.last_iterations
    }

    /// Time update (3.11) of the pose box by Proposition 2.1 with A = I, G = I: the world-frame
    /// increment `u = [dx, dy, dtheta]` with bounds `eps = [ex, ey, etheta]`.
    pub fn predict(&mut self, u: [f64; 3], eps: [f64; 3]) -> Result<()> {
        for k in 0..3 {
            finite_scalar(u[k], "u")?;
            finite_scalar(eps[k], "eps")?;
            nonnegative(eps[k], "eps")?;
        }
        let id = Matrix2::identity();
        let w = Matrix2::from_diagonal(&Vector2::new(eps[0], eps[1]));
        let position = self
            .position
            .time_update(&id, &id, &Vector2::new(u[0], u[1]), &w)?;
        let pad = gamma(4) * (u[2].abs() + eps[2] + std::f64::consts::PI);
        self.heading = self.heading.shifted(u[2]).widened(eps[2] + pad);
        self.position = position;
        self.step += 1;
        Ok(())
    }

    /// Measurement update (SPEC 4, steps 2-4) from the bearings `c_i` of every landmark
    /// (relative to the heading) with bounds `eps_i`. Transactional: on an error the state is
    /// unchanged. Strict: [`Error::Empty`] with `measurement` = the pair index (rings, order
    /// (0,1), (0,2), ...), or m(m-1)/2 + i for landmark i (heading or wedge).
    pub fn update(&mut self, bearings: &[f64], eps: &[f64], params: RefineParams) -> Result<()> {
        let m = self.landmarks.len();
        let pairs = bearing_pairs(&self.landmarks, bearings, eps)?;
        let npairs = pairs.len();
        let mut rings = Vec::with_capacity(npairs);
        for k in &pairs {
            rings.push(Ring::absolute(
                self.landmarks[k.i],
                self.landmarks[k.j],
                k.angle,
                k.bound,
            )?);
        }
        let mut outliers = Vec::new();
        let fail = |e: Error, k: usize, step: usize| e.at_measurement(k).at_step(step);
        // Step 2: position rings.
        let mut pos = self.position.clone();
        for (k, (pm, ring)) in pairs.iter().zip(rings.iter()).enumerate() {
            match box_ring_update(&pos, ring) {
                Ok(b) => pos = b,
                Err(Error::Empty { .. }) if self.robust => outliers.push(AngleOutlier {
                    step: self.step,
                    i: pm.i,
                    j: Some(pm.j),
                }),
                Err(e) => return Err(fail(e, k, self.step)),
            }
        }
        // Step 3: heading (3.32).
        let mut skip = vec![false; m];
        let mut heading = self.heading;
        let heading_step = |pos: &Box2, heading: &mut _, skip: &mut _, outliers: &mut _| {
            self.heading_step(pos, heading, bearings, eps, skip, outliers, npairs)
        };
        heading_step(&pos, &mut heading, &mut skip, &mut outliers)?;
        // Step 4: refinement loop.
        let mut iterations = 0;
        if params.mode != RefineMode::None {
            for _ in 0..params.max_iter {
                let a = 0.5 * heading.width();
                let theta_hat = heading.center();
                let mut wedges = Vec::with_capacity(m);
                let mut owners = Vec::with_capacity(m);
                for i in 0..m {
                    if skip[i] {
                        continue;
                    }
                    if let Some(w) =
                        Wedge::new(self.landmarks[i], bearings[i] + theta_hat, eps[i] + a)
                    {
                        wedges.push(w);
                        owners.push(i);
                    }
                }
                if wedges.is_empty() {
                    break;
                }
                let before = pos.volume();
                let refined = match params.mode {
                    RefineMode::Lp => refine_lp(&pos, &wedges),
                    _ => refine_sequential(&pos, &wedges),
                };
                iterations += 1;
                let new_pos = match refined {
                    Ok(b) => b,
                    Err(Error::Empty { measurement, .. }) if self.robust => {
                        // Drop the wedge that emptied the box (the LP cannot tell: drop all).
                        match measurement {
                            Some(k) => {
                                let i = owners[k];
                                skip[i] = true;
                                outliers.push(AngleOutlier {
                                    step: self.step,
                                    i,
                                    j: None,
                                });
                                continue;
                            }
                            None => break,
                        }
                    }
                    Err(Error::Empty { measurement, .. }) => {
                        let i = measurement.map(|k| owners[k]).unwrap_or(0);
                        return Err(Error::Empty {
                            measurement: Some(npairs + i),
                            step: Some(self.step),
                        });
                    }
                    Err(e) => return Err(e),
                };
                pos = new_pos;
                heading_step(&pos, &mut heading, &mut skip, &mut outliers)?;
                let after = pos.volume();
                let gain = if before > 0.0 {
                    1.0 - after / before
                } else {
                    0.0
                };
                if gain < params.min_gain {
                    break;
                }
            }
        }
        self.position = pos;
        self.heading = heading;
        self.outliers.extend(outliers);
        self.last_iterations = iterations;
        Ok(())
    }

    /// Intersect `heading` with (3.32) of every landmark (skipping those marked).
    #[allow(clippy::too_many_arguments)]
    fn heading_step(
        &self,
        pos: &Box2,
        heading: &mut AngleInterval,
        bearings: &[f64],
        eps: &[f64],
        skip: &mut [bool],
        outliers: &mut Vec<AngleOutlier>,
        npairs: usize,
    ) -> Result<()> {
        for (i, l) in self.landmarks.iter().enumerate() {
            if skip[i] {
                continue;
            }
            let Some(h) = heading_interval(pos, l, bearings[i], eps[i]) else {
                continue;
            };
            match heading.intersect(&h) {
                Some(n) => *heading = n,
                None if self.robust => {
                    skip[i] = true;
                    outliers.push(AngleOutlier {
                        step: self.step,
                        i,
                        j: None,
                    });
                }
                None => {
                    return Err(Error::Empty {
                        measurement: Some(npairs + i),
                        step: Some(self.step),
                    })
                }
            }
        }
        Ok(())
    }
}
