//! The map's growth and priors (SPEC 5.3), the log index of [`Slam::run`] and a per-set
//! summary for reporting: the policy a caller (e.g. the Python bindings) would otherwise
//! re-implement.

use nalgebra::{Matrix2, Vector2};

use super::engine::{Slam, SlamLog};
use super::set::SlamSet;
use crate::{Error, Result};

/// What a report of a SLAM set holds: its center, its bounding box (Lemma 6.1), its area
/// (SPEC 0) and its generator matrix (`diag(b)` for a box, `T` for a parallelogram).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetSummary {
    /// The center (the nominal estimate).
    pub center: Vector2<f64>,
    /// Lower corner of the bounding box.
    pub lower: Vector2<f64>,
    /// Upper corner of the bounding box.
    pub upper: Vector2<f64>,
    /// Area.
    pub area: f64,
    /// Generators: the set is `center + generators [-1, 1]^2`.
    pub generators: Matrix2<f64>,
}

impl SetSummary {
    /// The summary of `s`. O(1), no allocation.
    pub fn of<S: SlamSet>(s: &S) -> Self {
        let b = s.bounding_box();
        SetSummary {
            center: s.center(),
            lower: b.lower(),
            upper: b.upper(),
            area: s.area(),
            generators: s.generators(),
        }
    }
}

impl<S: SlamSet> Slam<S> {
    /// Install the landmark priors (SPEC 5.3): landmark `i < priors.len()` gets `priors[i]` if
    /// it is `Some`, every other landmark `default` (if given); a landmark with neither keeps
    /// its set. Errors: more priors than landmarks ([`Error::Dimension`]); the filter is then
    /// unchanged.
    pub fn set_priors(&mut self, priors: &[Option<S>], default: Option<&S>) -> Result<()> {
        let m = self.n_landmarks();
        if priors.len() > m {
            return Err(Error::Dimension {
                what: "landmark priors",
                expected: format!("at most {m} entries (n_landmarks)"),
                got: format!("{}", priors.len()),
            });
        }
        for i in 0..m {
            let p = priors.get(i).and_then(|p| p.as_ref()).or(default);
            if let Some(p) = p {
                self.set_prior(i, p.clone())?;
            }
        }
        Ok(())
    }

    /// Grow the map so that every id in `ids` names a landmark (a map built without a fixed
    /// number of landmarks, SPEC 5.3): the new landmarks get `prior`, or stay unbounded until
    /// their first sighting when it is `None`. Never shrinks; allocates only when it grows.
    /// Returns the number of landmarks added.
    pub fn grow_for(&mut self, ids: &[usize], prior: Option<&S>) -> usize {
        let have = self.n_landmarks();
        let need = ids.iter().map(|&i| i.saturating_add(1)).max().unwrap_or(0);
        if need <= have {
            return 0;
        }
        self.grow_landmarks(need);
        if let Some(p) = prior {
            for i in have..need {
                // In range by construction: the map now has `need` landmarks.
                let _ = self.set_prior(i, p.clone());
            }
        }
        need - have
    }
}

impl SlamLog<'_> {
    /// The `K + 1` offsets [`SlamLog::starts`] of a log whose measurement `j` belongs to step
    /// `steps[j]` (measurements grouped by step, `steps` non-decreasing, every entry below
    /// `k_steps`). O(K + len(steps)). Errors: a decreasing or out-of-range entry
    /// ([`Error::Invalid`], naming it).
    pub fn starts_from_steps(steps: &[usize], k_steps: usize) -> Result<Vec<usize>> {
        let mut starts = vec![0usize; k_steps + 1];
        for (j, &k) in steps.iter().enumerate() {
            if k >= k_steps || (j > 0 && k < steps[j - 1]) {
                return Err(Error::Invalid(format!(
                    "steps[{j}] = {k}: expected non-decreasing step indices below {k_steps}"
                )));
            }
            starts[k + 1] += 1;
        }
        for k in 0..k_steps {
            starts[k + 1] += starts[k];
        }
        Ok(starts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::SlamOptions;
    use crate::{Box2, Parallelogram};

    fn prior() -> Box2 {
        Box2::from_center(Vector2::new(1.0, 2.0), Vector2::new(3.0, 4.0)).unwrap()
    }

    #[test]
    fn grow_for_adds_landmarks_with_the_prior() {
        let mut s: Slam<Box2> = Slam::new(2, SlamOptions::default()).unwrap();
        assert_eq!(s.grow_for(&[0, 1], Some(&prior())), 0);
        assert_eq!(s.grow_for(&[4, 1], Some(&prior())), 3);
        assert_eq!(s.n_landmarks(), 5);
        assert!(s.landmark(1).is_none(), "existing landmarks keep their set");
        for i in 2..5 {
            assert_eq!(s.landmark(i), Some(&prior()));
        }
        assert_eq!(s.grow_for(&[6], None), 2);
        assert!(s.landmark(6).is_none());
        assert_eq!(s.grow_for(&[], None), 0);
    }

    #[test]
    fn set_priors_uses_the_default_where_none_is_given() {
        let mut s: Slam<Parallelogram> = Slam::new(3, SlamOptions::default()).unwrap();
        let own = Parallelogram::from_box(
            &Box2::from_center(Vector2::zeros(), Vector2::new(1.0, 1.0)).unwrap(),
        );
        let dflt = Parallelogram::from_box(&prior());
        s.set_priors(&[Some(own.clone()), None], Some(&dflt))
            .unwrap();
        assert_eq!(s.landmark(0), Some(&own));
        assert_eq!(s.landmark(1), Some(&dflt));
        assert_eq!(s.landmark(2), Some(&dflt));
        let e = s.set_priors(&[None, None, None, None], None).unwrap_err();
        assert!(matches!(e, Error::Dimension { .. }), "{e:?}");
    }

    #[test]
    fn starts_index_the_measurements_by_step() {
        assert_eq!(
            SlamLog::starts_from_steps(&[0, 0, 2, 2, 2], 4).unwrap(),
            vec![0, 2, 2, 5, 5]
        );
        assert_eq!(SlamLog::starts_from_steps(&[], 2).unwrap(), vec![0, 0, 0]);
        for bad in [&[1usize, 0][..], &[0, 3][..]] {
            let e = SlamLog::starts_from_steps(bad, 3).unwrap_err();
            assert!(
                matches!(&e, Error::Invalid(m) if m.contains("non-decreasing")),
                "{e:?}"
            );
        }
    }

    #[test]
    fn summaries_report_center_box_area_and_generators() {
        let b = prior();
        let s = SetSummary::of(&b);
        assert_eq!(s.generators, Matrix2::new(3.0, 0.0, 0.0, 4.0));
        assert_eq!((s.lower, s.upper), (b.lower(), b.upper()));
        assert_eq!(s.area, 48.0);
        let t = Matrix2::new(1.0, 0.5, -0.25, 2.0);
        let p = Parallelogram::new(Vector2::new(0.5, -0.5), t).unwrap();
        let s = SetSummary::of(&p);
        assert_eq!(s.generators, t);
        assert_eq!(s.center, Vector2::new(0.5, -0.5));
        assert!((s.area - 4.0 * t.determinant().abs()).abs() < 1e-12);
    }
}
