//! An owned batch of range-and-bearing measurements: the storage behind a
//! [`RangeBearingScan`] (the borrowed form [`Slam::update`](super::Slam::update) reads).

use super::engine::RangeBearingScan;

/// One update's measurements (4.4)-(4.5), owned: parallel vectors, one entry per measurement
/// (landmark id, range, absolute bearing and their bounds). [`RangeBearingBatch::view`] lends
/// them as a [`RangeBearingScan`] without a copy.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RangeBearingBatch {
    /// Landmark ids (0-based); an id may repeat.
    pub ids: Vec<usize>,
    /// Measured ranges (m).
    pub ranges: Vec<f64>,
    /// Measured absolute bearings (rad).
    pub bearings: Vec<f64>,
    /// Range bounds (>= 0).
    pub eps_range: Vec<f64>,
    /// Bearing bounds (>= 0, rad).
    pub eps_bearing: Vec<f64>,
}

impl RangeBearingBatch {
    /// Append one measurement of landmark `id`.
    pub fn push(&mut self, id: usize, range: f64, bearing: f64, eps_range: f64, eps_bearing: f64) {
        self.ids.push(id);
        self.ranges.push(range);
        self.bearings.push(bearing);
        self.eps_range.push(eps_range);
        self.eps_bearing.push(eps_bearing);
    }

    /// Remove every measurement (the capacity is kept).
    pub fn clear(&mut self) {
        self.ids.clear();
        self.ranges.clear();
        self.bearings.clear();
        self.eps_range.clear();
        self.eps_bearing.clear();
    }

    /// Number of measurements (the length of `ids`).
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there is no measurement.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The batch as the borrowed scan the SLAM update reads (no copy; the update validates
    /// the lengths).
    pub fn view(&self) -> RangeBearingScan<'_> {
        RangeBearingScan {
            ids: &self.ids,
            ranges: &self.ranges,
            bearings: &self.bearings,
            eps_range: &self.eps_range,
            eps_bearing: &self.eps_bearing,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_and_view_keep_the_entries_in_order() {
        let mut b = RangeBearingBatch::default();
        assert!(b.is_empty());
        b.push(3, 10.0, 0.5, 0.1, 0.01);
        b.push(1, 4.0, -1.0, 0.2, 0.02);
        let v = b.view();
        assert_eq!((b.len(), v.len()), (2, 2));
        assert_eq!(v.ids, &[3, 1]);
        assert_eq!(v.ranges, &[10.0, 4.0]);
        assert_eq!(v.bearings, &[0.5, -1.0]);
        assert_eq!(v.eps_range, &[0.1, 0.2]);
        assert_eq!(v.eps_bearing, &[0.01, 0.02]);
    }
}
