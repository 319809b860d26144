//! The landmark map of SM-SLAM: one planar set per landmark, or nothing yet (SPEC 5.3).

use super::set::SlamSet;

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

    pub(crate) fn slot_mut(&mut self, i: usize) -> &mut Option<S> {
        &mut self.sets[i]
    }
}
