//! The visual-angle localizer (SPEC 3): motion (3.1) and the pair-by-pair update (3.12).

use nalgebra::{Matrix2, Vector2};

use super::box_update::box_ring_update;
use super::parallelotope_update::parallelogram_ring_update;
use super::ring::Ring;
use crate::check::{finite_scalar, nonnegative};
use crate::rounding::gamma;
use crate::{wrap_angle, Box2, Error, Parallelogram, Result, Shape};

/// The position set held by a [`VisualAngleLocalizer`].
#[derive(Debug, Clone, PartialEq)]
pub enum LocalizerSet {
    /// A box (Lemma 3.2 / Theorem 3.2 updates).
    Box(Box2),
    /// A parallelogram (Lemma 3.3 / Proposition 3.1 and (3.24) updates).
    Parallelogram(Parallelogram),
}

impl LocalizerSet {
    /// Center of the set (the nominal estimate, Remark 3.3).
    pub fn center(&self) -> Vector2<f64> {
        match self {
            LocalizerSet::Box(b) => *b.center(),
            LocalizerSet::Parallelogram(p) => *p.center(),
        }
    }

    /// Area of the set.
    pub fn area(&self) -> f64 {
        match self {
            LocalizerSet::Box(b) => b.volume(),
            LocalizerSet::Parallelogram(p) => p.volume(),
        }
    }

    /// The minimum box containing the set (Lemma 6.1 for a parallelogram).
    pub fn bounding_box(&self) -> Box2 {
        match self {
            LocalizerSet::Box(b) => b.clone(),
            LocalizerSet::Parallelogram(p) => p.bounding_box(),
        }
    }

    /// Whether `p` is in the set (up to a few ulps).
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        match self {
            LocalizerSet::Box(b) => b.contains(p),
            LocalizerSet::Parallelogram(q) => q.contains(p),
        }
    }

    /// `R{S ∩ C}` with the update of the set's class.
    pub fn intersect_ring(&self, ring: &Ring) -> Result<Self> {
        Ok(match self {
            LocalizerSet::Box(b) => LocalizerSet::Box(box_ring_update(b, ring)?),
            LocalizerSet::Parallelogram(p) => {
                LocalizerSet::Parallelogram(parallelogram_ring_update(p, ring)?)
            }
        })
    }
}

/// An inconsistent measurement skipped in robust mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AngleOutlier {
    /// The step (number of predictions made before it).
    pub step: usize,
    /// The first landmark (the only one for a heading constraint).
    pub i: usize,
    /// The second landmark of a visual angle (None for a single-landmark constraint).
    pub j: Option<usize>,
}

/// One visual-angle measurement: landmarks (i, j), measured angle and its bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairMeasurement {
    /// First landmark index.
    pub i: usize,
    /// Second landmark index.
    pub j: usize,
    /// Measured signed angle theta~_ij (radians).
    pub angle: f64,
    /// Absolute bound eps (radians), or the relative bound rho in relative mode.
    pub bound: f64,
}

/// Set-membership localization in a known map from visual angles (SPEC 3).
///
/// Guarantee (strict mode): if the robot starts in the prior, every motion noise respects its
/// bound and every angle error respects its bound, the true position is in [`Self::set`] after
/// every call. Robust mode (`robust = true`, outlier detection): a measurement whose ring does
/// not meet the current set is skipped and recorded in [`Self::outliers`]; the guarantee then
/// holds for the inlier measurements only (the set contains every position consistent with the
/// prior, the motions and the measurements that were kept). A ring that meets the set is always
/// used, even if it is an outlier that happens to be compatible.
#[derive(Debug, Clone)]
pub struct VisualAngleLocalizer {
    landmarks: Vec<Vector2<f64>>,
    set: LocalizerSet,
    robust: bool,
    passes: usize,
    step: usize,
    outliers: Vec<AngleOutlier>,
}

impl VisualAngleLocalizer {
    /// A localizer with the landmark map, the prior box and the set class; `passes` >= 1 is the
    /// number of passes over the rings of one update (repeated passes may tighten further).
    pub fn new(
        landmarks: Vec<Vector2<f64>>,
        prior: Box2,
        shape: Shape,
        robust: bool,
        passes: usize,
    ) -> Result<Self> {
        check_landmarks(&landmarks)?;
        if passes == 0 {
            return Err(Error::Invalid("passes must be at least 1".into()));
        }
        let set = match shape {
            Shape::Box => LocalizerSet::Box(prior),
            Shape::Parallelotope => LocalizerSet::Parallelogram(Parallelogram::from_box(&prior)),
            Shape::Zonotope | Shape::ConstrainedZonotope => {
                return Err(shape.unsupported("VisualAngleLocalizer"))
            }
        };
        Ok(VisualAngleLocalizer {
            landmarks,
            set,
            robust,
            passes,
            step: 0,
            outliers: Vec::new(),
        })
    }

    /// The landmarks.
    pub fn landmarks(&self) -> &[Vector2<f64>] {
        &self.landmarks
    }

    /// The current position set.
    pub fn set(&self) -> &LocalizerSet {
        &self.set
    }

    /// The center of the set (nominal estimate).
    pub fn center(&self) -> Vector2<f64> {
        self.set.center()
    }

    angle_bookkeeping_getters!("The measurements skipped in robust mode, in order.");

    /// Replace the set (e.g. to restart from a new prior).
    pub fn set_set(&mut self, set: LocalizerSet) {
        self.set = set;
    }

    /// Motion (3.1): p(k+1) = p(k) + u + w, |w_i| <= eps_w[i] (G = I), by Proposition 2.1 for
    /// boxes and Theorem 3.1 for parallelograms. Exact for boxes.
    pub fn predict(&mut self, u: Vector2<f64>, eps_w: Vector2<f64>) -> Result<()> {
        crate::check::finite_vector(&u, "u")?;
        crate::check::finite_vector(&eps_w, "eps_w")?;
        crate::check::nonnegative_all(&eps_w, "eps_w")?;
        let id = Matrix2::identity();
        let w = Matrix2::from_diagonal(&eps_w);
        self.set = match &self.set {
            LocalizerSet::Box(b) => LocalizerSet::Box(b.time_update(&id, &id, &u, &w)?),
            LocalizerSet::Parallelogram(p) => {
                LocalizerSet::Parallelogram(p.time_update(&id, &id, &u, &w)?)
            }
        };
        self.step += 1;
        Ok(())
    }

    /// The measurement update (3.12), ring by ring, `passes` times. `relative`: the bounds are
    /// relative (rho) rather than absolute (eps). Transactional: on an error the state is
    /// unchanged. Strict mode: an inconsistent ring is [`Error::Empty`] with `measurement` =
    /// its index in `meas` and `step`. Robust mode: it is skipped and recorded.
    pub fn update(&mut self, meas: &[PairMeasurement], relative: bool) -> Result<()> {
        let m = self.landmarks.len();
        let mut rings = Vec::with_capacity(meas.len());
        for k in meas {
            if k.i >= m || k.j >= m {
                return Err(Error::Invalid(format!(
                    "landmark index out of range: pair ({}, {}) with {m} landmarks",
                    k.i, k.j
                )));
            }
            if k.i == k.j {
                return Err(Error::Invalid(format!(
                    "a visual angle needs two landmarks: pair ({}, {})",
                    k.i, k.j
                )));
            }
            let (li, lj) = (self.landmarks[k.i], self.landmarks[k.j]);
            let ring = if relative {
                match Ring::relative(li, lj, k.angle, k.bound) {
                    Ok(r) => Some(r),
                    // An angle beyond (1 + rho) pi cannot be explained: inconsistent.
                    Err(Error::Empty { .. }) => None,
                    Err(e) => return Err(e),
                }
            } else {
                Some(Ring::absolute(li, lj, k.angle, k.bound)?)
            };
            rings.push(ring);
        }
        let (set, outliers) = apply_rings(
            &self.set,
            meas.iter()
                .zip(rings.iter())
                .map(|(k, r)| (k.i, k.j, r.as_ref())),
            self.passes,
            self.robust,
            self.step,
        )?;
        self.set = set;
        self.outliers.extend(outliers);
        Ok(())
    }

    /// All pairs i < j of one panoramic scan: the bearing of each landmark (any common
    /// reference, so the unknown heading cancels) and its bound; each pair gives the visual
    /// angle wrap(b_j - b_i) with bound eps_i + eps_j. Pair k is the k-th pair in the order
    /// (0,1), (0,2), ..., (1,2), ... (the `measurement` index of an [`Error::Empty`]).
    pub fn update_bearings(&mut self, bearings: &[f64], eps: &[f64]) -> Result<()> {
        let meas = bearing_pairs(&self.landmarks, bearings, eps)?;
        self.update(&meas, false)
    }
}

pub(crate) fn check_landmarks(landmarks: &[Vector2<f64>]) -> Result<()> {
    if landmarks.len() < 2 {
        return Err(Error::Invalid(format!(
            "at least two landmarks are needed, got {}",
            landmarks.len()
        )));
    }
    if landmarks
        .iter()
        .any(|l| !(l.x.is_finite() && l.y.is_finite()))
    {
        return Err(Error::NonFinite { what: "landmarks" });
    }
    for a in 0..landmarks.len() {
        for b in a + 1..landmarks.len() {
            if landmarks[a] == landmarks[b] {
                return Err(Error::Invalid(format!("landmarks {a} and {b} coincide")));
            }
        }
    }
    Ok(())
}

/// The visual angles of all pairs i < j of one bearing scan (see
/// [`VisualAngleLocalizer::update_bearings`]).
pub(crate) fn bearing_pairs(
    landmarks: &[Vector2<f64>],
    bearings: &[f64],
    eps: &[f64],
) -> Result<Vec<PairMeasurement>> {
    let m = landmarks.len();
    crate::check::length(bearings.len(), m, "bearings")?;
    crate::check::length(eps.len(), m, "eps")?;
    for k in 0..m {
        finite_scalar(bearings[k], "bearings")?;
        finite_scalar(eps[k], "eps")?;
        nonnegative(eps[k], "eps")?;
    }
    let mut out = Vec::with_capacity(m * (m - 1) / 2);
    for i in 0..m {
        for j in i + 1..m {
            let bound = eps[i] + eps[j];
            out.push(PairMeasurement {
                i,
                j,
                angle: wrap_angle(bearings[j] - bearings[i]),
                // Outward: the rounding of the difference and of its wrap.
                bound: bound * (1.0 + gamma(2))
                    + gamma(4) * (bearings[i].abs() + bearings[j].abs() + std::f64::consts::TAU),
            });
        }
    }
    Ok(out)
}

/// Apply rings pair by pair, `passes` times. `None` rings are inconsistent by construction.
/// Returns the new set and the outliers (robust) or the first inconsistency (strict).
pub(crate) fn apply_rings<'a>(
    set: &LocalizerSet,
    rings: impl Iterator<Item = (usize, usize, Option<&'a Ring>)> + Clone,
    passes: usize,
    robust: bool,
    step: usize,
) -> Result<(LocalizerSet, Vec<AngleOutlier>)> {
    let mut s = set.clone();
    let mut outliers: Vec<AngleOutlier> = Vec::new();
    let mut skipped: Vec<usize> = Vec::new();
    for _ in 0..passes {
        for (k, (i, j, ring)) in rings.clone().enumerate() {
            if skipped.contains(&k) {
                continue;
            }
            let r = match ring {
                Some(r) => s.intersect_ring(r),
                None => Err(Error::empty()),
            };
            match r {
                Ok(n) => s = n,
                Err(Error::Empty { .. }) if robust => {
                    skipped.push(k);
                    outliers.push(AngleOutlier {
                        step,
                        i,
                        j: Some(j),
                    });
                }
                Err(e) => return Err(e.at_measurement(k).at_step(step)),
            }
        }
    }
    Ok((s, outliers))
}
