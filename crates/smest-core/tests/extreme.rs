//! Extreme magnitudes (SPEC 9): data of size 1e±150 .. 1e±320 in every argument of the
//! kernels and the filter. Each result is `Ok` without NaN or infinity, or `Overflow` (or
//! `Empty` for intersections); never a panic or a hang. Tiny data keep their reference points.

mod common;

use common::check::{box_finite, par_finite};
use common::gen::Gen;
use common::soundness_config;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use smest_core::{
    sum_parallelograms, Error, IntervalBox as SBox, LinearModel, LinearSetFilter, Parallelotope,
    Shape, StateSet, Strip,
};

/// A result of a kernel on extreme data: Ok and finite, or Overflow (or Empty for
/// intersections); nothing else, no panic.
fn acceptable<T>(
    r: &smest_core::Result<T>,
    finite: impl Fn(&T) -> bool,
    what: &str,
) -> Result<(), TestCaseError> {
    match r {
        Ok(x) => prop_assert!(finite(x), "{what}: Ok with a non-finite entry"),
        Err(Error::Overflow { .. }) | Err(Error::Empty { .. }) => {}
        Err(e) => prop_assert!(false, "{what}: unexpected error {e:?}"),
    }
    Ok(())
}

proptest! {
    #![proptest_config(soundness_config(4))]

    /// Magnitudes 1e±150 .. 1e±308 in every argument: Ok without NaN/inf, or Overflow/Empty.
    /// At tiny magnitudes the sets must still contain their (rounded) reference points.
    #[test]
    fn extreme_magnitudes(seed in any::<u64>(), n in 1usize..=4, e in prop::sample::select(vec![300, -300, 150, -150, 307, -307, 308, -320])) {
        let mut g = Gen::new(seed);
        let s = 10f64.powi(e);
        // Which arguments are extreme.
        let (sc, st, sa, sw) = (
            if g.bool(0.5) { s } else { 1.0 },
            if g.bool(0.5) { s } else { 1.0 },
            if g.bool(0.5) { s } else { 1.0 },
            if g.bool(0.5) { s } else { 1.0 },
        );
        // Entries of magnitude at most 1 before scaling (the inputs themselves are finite).
        let unit = |m: DMatrix<f64>| { let a = m.amax().max(1.0); m / a };
        let c = g.vec(n) * sc;
        let t = unit(g.generators(n)) * st;
        let a = unit(g.generators(n)) * sa;
        let w = g.mat(n, 2) * sw;
        let bm = g.mat(n, 1);
        let u = g.vec(1) * sc;
        let Ok(p) = Parallelotope::new(c.clone(), t.clone()) else { return Ok(()); };
        let half = t.column(0).abs();
        // Corners c ± b beyond f64 are refused at construction (Overflow), as for `p` above.
        let Ok(b) = SBox::from_center(c.clone(), half) else { return Ok(()); };
        let strip = Strip::new(g.vec(n) * sa, g.unit() * sc.max(sa), g.range(0.0, 1.0) * st.max(sa)).unwrap();
        acceptable(&b.time_update(&a, &bm, &u, &w), box_finite, "IntervalBox::time_update")?;
        acceptable(&p.time_update(&a, &bm, &u, &w), par_finite, "Parallelotope::time_update")?;
        acceptable(&p.linear_map(&a, &c), par_finite, "linear_map")?;
        acceptable(&p.absorb(&w.column(0).clone_owned()), par_finite, "absorb")?;
        acceptable(&b.intersect_strip(&strip), box_finite, "IntervalBox::intersect_strip")?;
        acceptable(&p.intersect_strip(&strip), par_finite, "Parallelotope::intersect_strip")?;
        acceptable(&p.intersect(&p.absorb(&w.column(1).clone_owned()).unwrap_or(p.clone())), par_finite, "intersect")?;
        acceptable(&p.minkowski_sum(&p), par_finite, "minkowski_sum")?;
        acceptable(&b.minkowski_sum(&b), box_finite, "IntervalBox::minkowski_sum")?;
        acceptable(&b.intersect(&b), box_finite, "IntervalBox::intersect")?;
        let q = &c + w.column(0);
        match p.tighten(&[c.clone(), q.clone()]) {
            Err(Error::Singular { .. }) => prop_assert!(p.is_degenerate()),
            Err(Error::NonFinite { .. }) => prop_assert!(!common::all_finite(q.iter())),
            r => acceptable(&r, par_finite, "tighten")?,
        }
        prop_assert!(box_finite(&p.bounding_box()));
        if n == 2 {
            acceptable(&sum_parallelograms(&p, &p), par_finite, "sum_parallelograms")?;
        }
        // Tiny data: the center and a vertex of the input stay inside the images.
        if e < 0 {
            if let Ok(r) = p.absorb(&w.column(0).clone_owned()) {
                prop_assert!(r.contains(&c), "absorb lost the center at 1e{e}");
            }
            if let Ok(r) = b.time_update(&DMatrix::identity(n, n), &DMatrix::zeros(n, 0), &DVector::zeros(0), &w) {
                prop_assert!(r.contains(&b.upper()) && r.contains(&c), "IntervalBox::time_update lost a point at 1e{e}");
            }
        }
    }

    /// The filter on extreme data: Ok and finite, or Overflow/Empty, never a panic or a NaN set.
    #[test]
    fn filter_extreme_magnitudes(seed in any::<u64>(), n in 1usize..=3, e in prop::sample::select(vec![300, -300, 200, -200, 308, -308])) {
        let mut g = Gen::new(seed);
        let s = 10f64.powi(e);
        let a = DMatrix::identity(n, n) + g.mat(n, n) * 0.1;
        let model = LinearModel::new(
            a * if g.bool(0.5) { s } else { 1.0 }, g.mat(n, 1), g.mat(n, n), g.mat(n, n),
            g.nonneg(n) * s, g.nonneg(n) * if g.bool(0.5) { s } else { 1.0 },
        ).unwrap();
        // Corners beyond f64 are refused at construction (Overflow); nothing to run then.
        let Ok(init) = SBox::from_center(g.vec(n) * s, g.nonneg(n) * s) else {
            return Ok(());
        };
        for shape in [Shape::Box, Shape::Parallelotope, Shape::Zonotope] {
            let mut f = LinearSetFilter::new(model.clone(), StateSet::Box(init.clone()), shape, 2).unwrap();
            for _ in 0..5 {
                let r = f.step(&(g.vec(1) * s), &(g.vec(n) * s));
                match r {
                    Ok(()) => {}
                    Err(Error::Overflow { .. }) | Err(Error::Empty { .. }) => break,
                    Err(e) => prop_assert!(false, "unexpected {e:?}"),
                }
                let ok = match f.set() {
                    StateSet::Box(b) => box_finite(b),
                    StateSet::Parallelotope(p) => par_finite(p),
                    StateSet::Zonotope(z) => common::all_finite(z.generators().iter().chain(z.center())),
                    StateSet::ConstrainedZonotope(z) => common::all_finite(z.generators().iter().chain(z.constraints().iter())),
                };
                prop_assert!(ok, "non-finite set {:?}", f.set());
            }
        }
    }
}
