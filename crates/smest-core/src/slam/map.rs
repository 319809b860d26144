//! The landmark map of SM-SLAM: one planar set per landmark, or nothing yet (SPEC 5.3).

use super::set::SlamSet;
use crate::{Error, Result, Shape};

/// Landmark sets `R_li` (O(m) memory). A landmark with no prior is unbounded until its first
/// sighting, which sets `R_li = R_p(k|k) + R{M_L^i}`; a prior is any bounded set the
/// environment guarantees (e.g. the room).
#[derive(Debug, Clone, PartialEq)]
pub struct LandmarkMap<S: SlamSet> {
    sets: Vec<Option<S>>,
}

impl<S: SlamSet> LandmarkMap<S> {
    /// `m` landmarks, all unbounded.
    pub fn unbounded(m: usize) -> Self {
        LandmarkMap {
            sets: vec![None; m],
        }
    }

    /// Number of landmarks m.
    pub fn len(&self) -> usize {
        self.sets.len()
    }

    /// Whether the map has no landmark.
    pub fn is_empty(&self) -> bool {
        self.sets.is_empty()
    }

    /// The set of landmark `i` (`None`: unbounded, not seen yet and no prior; or `i >= m`).
    pub fn get(&self, i: usize) -> Option<&S> {
        self.sets.get(i).and_then(|s| s.as_ref())
    }

    /// Every landmark's set, in id order (`None`: unbounded).
    pub fn sets(&self) -> &[Option<S>] {
        &self.sets
    }

    /// Number of bounded landmarks.
    pub fn bounded_count(&self) -> usize {
        self.sets.iter().filter(|s| s.is_some()).count()
    }

    /// Grow to `m` landmarks (new ones unbounded); never shrinks.
    pub fn grow(&mut self, m: usize) {
        if m > self.sets.len() {
            self.sets.resize(m, None);
        }
    }

    /// Give every unbounded landmark the set `prior` (SPEC 5.3 priors). O(m).
    pub(crate) fn fill_unbounded(&mut self, prior: &S) {
        for slot in self.sets.iter_mut().filter(|s| s.is_none()) {
            *slot = Some(prior.clone());
        }
    }

    /// Grow to `m` landmarks, the new ones set to `prior` (unbounded when `None`).
    pub(crate) fn grow_with(&mut self, m: usize, prior: Option<&S>) {
        if m > self.sets.len() {
            self.sets.resize(m, prior.cloned());
        }
    }

    pub(crate) fn slot_mut(&mut self, i: usize) -> &mut Option<S> {
        &mut self.sets[i]
    }

    /// The map as checkpoint rows: whether each landmark is bounded, and `m * STRIDE` floats
    /// (row `i` the set of landmark `i` by [`SlamSet::write_row`], zeros when unbounded). O(m).
    pub(crate) fn to_rows(&self) -> (Vec<bool>, Vec<f64>) {
        let m = self.len();
        let mut landmarks = vec![0.0; m * S::STRIDE];
        let mut bounded = vec![false; m];
        for (i, s) in self.sets.iter().enumerate() {
            if let Some(s) = s {
                s.write_row(&mut landmarks[i * S::STRIDE..(i + 1) * S::STRIDE]);
                bounded[i] = true;
            }
        }
        (bounded, landmarks)
    }

    /// The map saved by [`LandmarkMap::to_rows`] (validated: the length of `landmarks`, and
    /// every bounded row by [`SlamSet::read_row`]); restores bit for bit.
    pub(crate) fn from_rows(bounded: &[bool], landmarks: &[f64]) -> Result<Self> {
        let m = bounded.len();
        crate::check::length(landmarks.len(), m * S::STRIDE, "checkpoint landmarks")?;
        let mut map = LandmarkMap::unbounded(m);
        for i in 0..m {
            if bounded[i] {
                map.sets[i] = Some(S::read_row(&landmarks[i * S::STRIDE..(i + 1) * S::STRIDE])?);
            }
        }
        Ok(map)
    }
}

/// The checkpoint row of one set ([`SlamSet::STRIDE`] floats by [`SlamSet::write_row`]).
pub(crate) fn checkpoint_row<S: SlamSet>(s: &S) -> Vec<f64> {
    let mut row = vec![0.0; S::STRIDE];
    s.write_row(&mut row);
    row
}

/// Refuses a checkpoint of another set class: `saved` must be `S::SHAPE` (`filter` names the
/// filter in the message, e.g. "SLAM").
pub(crate) fn check_checkpoint_shape<S: SlamSet>(saved: Shape, filter: &str) -> Result<()> {
    if saved != S::SHAPE {
        return Err(Error::Invalid(format!(
            "checkpoint of a {} {filter} restored as a {} {filter}",
            saved.name(),
            S::SHAPE.name()
        )));
    }
    Ok(())
}
