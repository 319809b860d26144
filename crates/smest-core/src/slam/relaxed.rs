//! The q-relaxed intersection of intervals (robustness).
//!
//! Given `n` measurements, each either an interval `X_i` (the values it allows) or nothing (it
//! contradicts the prior), the q-relaxed intersection is the set of values allowed by at
//! least `n - q` of them. If at most `q` measurements break their bounds, the truth is allowed
//! by the `>= n - q` others, so it lies in that set: the rule is sound for any `q` outliers,
//! whichever they are. [`relaxed_hull`] returns its exact hull (a sweep over the sorted ends).
//! Applied per axis to boxes it encloses the q-relaxed intersection of the boxes (a point in
//! `>= n - q` boxes has each coordinate in `>= n - q` intervals).

/// Result of [`relaxed_hull`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Relaxed {
    /// `n - q <= 0`: every value is allowed.
    Unconstrained,
    /// No value is allowed by `n - q` measurements: more than `q` are outliers.
    Empty,
    /// The hull `[lo, hi]` of the values allowed by at least `n - q` measurements.
    Hull(f64, f64),
}

/// The exact hull of the values covered by at least `n - q` of the closed intervals
/// `intervals` (`n` counts the contradicting measurements too, which cover nothing). `events`
/// is scratch (grown once, then reused: no allocation). O(k log k) for k intervals.
pub(crate) fn relaxed_hull(
    intervals: impl Iterator<Item = (f64, f64)>,
    n: usize,
    q: usize,
    events: &mut Vec<(f64, i8)>,
) -> Relaxed {
    if n <= q {
        return Relaxed::Unconstrained;
    }
    let need = (n - q) as i64;
    events.clear();
    for (lo, hi) in intervals {
        events.push((lo, 1));
        events.push((hi, -1));
    }
    // Closed intervals: at equal values, openings before closings.
    events.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
    let mut count = 0i64;
    let mut lo = None;
    let mut hi = f64::NAN;
    for &(v, e) in events.iter() {
        if e > 0 {
            count += 1;
            if count >= need && lo.is_none() {
                lo = Some(v);
            }
        } else {
            if count >= need {
                hi = v;
            }
            count -= 1;
        }
    }
    match lo {
        Some(lo) => Relaxed::Hull(lo, hi),
        None => Relaxed::Empty,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_the_covered_values() {
        let mut ev = Vec::new();
        let iv = [(0.0, 2.0), (1.0, 3.0), (10.0, 11.0)];
        assert_eq!(
            relaxed_hull(iv.iter().copied(), 3, 0, &mut ev),
            Relaxed::Empty
        );
        assert_eq!(
            relaxed_hull(iv.iter().copied(), 3, 1, &mut ev),
            Relaxed::Hull(1.0, 2.0)
        );
        assert_eq!(
            relaxed_hull(iv.iter().copied(), 3, 2, &mut ev),
            Relaxed::Hull(0.0, 11.0)
        );
        assert_eq!(
            relaxed_hull(iv.iter().copied(), 3, 3, &mut ev),
            Relaxed::Unconstrained
        );
        // A contradicting measurement counts in n.
        assert_eq!(
            relaxed_hull(iv[..2].iter().copied(), 3, 1, &mut ev),
            Relaxed::Hull(1.0, 2.0)
        );
        // Touching closed intervals.
        assert_eq!(
            relaxed_hull([(0.0, 1.0), (1.0, 2.0)].into_iter(), 2, 0, &mut ev),
            Relaxed::Hull(1.0, 1.0)
        );
    }

    #[test]
    fn matches_a_brute_force_count() {
        let mut ev = Vec::new();
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) as f64) / (1u64 << 31) as f64 * 10.0
        };
        for _ in 0..300 {
            let k = 1 + (rnd() as usize) % 6;
            let iv: Vec<(f64, f64)> = (0..k)
                .map(|_| {
                    let a = rnd().round();
                    (a, a + (rnd() / 3.0).round())
                })
                .collect();
            let n = k + (rnd() as usize % 2);
            let q = rnd() as usize % (n + 1);
            let r = relaxed_hull(iv.iter().copied(), n, q, &mut ev);
            let covered: Vec<f64> = (0..=280)
                .map(|i| i as f64 / 20.0)
                .filter(|x| iv.iter().filter(|(a, b)| a <= x && x <= b).count() + q >= n)
                .collect();
            match r {
                Relaxed::Unconstrained => assert!(n <= q),
                Relaxed::Empty => assert!(covered.is_empty()),
                Relaxed::Hull(lo, hi) => {
                    assert_eq!(covered.first().copied(), Some(lo));
                    assert_eq!(covered.last().copied(), Some(hi));
                }
            }
        }
    }
}
