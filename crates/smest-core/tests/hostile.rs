//! Hostile input (SPEC 9): NaN and infinities in every argument of every constructor and
//! kernel, wrong shapes, negative bounds. Each case returns the right `Err` variant (naming
//! the argument) and never panics. Extreme magnitudes: `tests/extreme.rs`.

mod common;

use std::fmt::Debug;

use common::check::box_finite;
use nalgebra::{DMatrix, DVector};
use smest_core::lp::DenseLp;
use smest_core::{
    sum_parallelograms, Error, IntervalBox as SBox, LinearModel, LinearSetFilter, Parallelotope,
    Shape, StateSet, Strip, Zonotope,
};

const BAD: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

#[track_caller]
fn non_finite<T: Debug>(r: smest_core::Result<T>, what: &str) {
    match r {
        Err(Error::NonFinite { what: w }) => assert_eq!(w, what),
        other => panic!("expected NonFinite {{ {what} }}, got {other:?}"),
    }
}

#[track_caller]
fn dimension<T: Debug>(r: smest_core::Result<T>, what: &str) {
    match r {
        Err(Error::Dimension { what: w, .. }) => assert_eq!(w, what),
        other => panic!("expected Dimension {{ {what} }}, got {other:?}"),
    }
}

#[track_caller]
fn negative<T: Debug>(r: smest_core::Result<T>, what: &str) {
    match r {
        Err(Error::Negative { what: w }) => assert_eq!(w, what),
        other => panic!("expected Negative {{ {what} }}, got {other:?}"),
    }
}

#[track_caller]
fn invalid<T: Debug>(r: smest_core::Result<T>) {
    assert!(
        matches!(r, Err(Error::Invalid(_))),
        "expected Invalid, got {r:?}"
    );
}

/// `v` with entry `k` (mod len) replaced by `bad`.
fn poison_v(v: &DVector<f64>, k: usize, bad: f64) -> DVector<f64> {
    let mut v = v.clone();
    let l = v.len();
    v[k % l] = bad;
    v
}

fn poison_m(m: &DMatrix<f64>, k: usize, bad: f64) -> DMatrix<f64> {
    let mut m = m.clone();
    let l = m.len();
    m[k % l] = bad;
    m
}

fn v(x: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(x)
}

#[test]
fn box_constructors() {
    let (lo, hi) = (v(&[-1.0, 0.0, 2.0]), v(&[1.0, 0.5, 3.0]));
    for bad in BAD {
        for k in 0..3 {
            non_finite(SBox::new(poison_v(&lo, k, bad), hi.clone()), "lower");
            non_finite(SBox::new(lo.clone(), poison_v(&hi, k, bad)), "upper");
            non_finite(
                SBox::from_center(poison_v(&lo, k, bad), hi.clone()),
                "center",
            );
            non_finite(
                SBox::from_center(lo.clone(), poison_v(&hi, k, bad)),
                "half_widths",
            );
            non_finite(SBox::point(poison_v(&lo, k, bad)), "center");
        }
    }
    dimension(SBox::new(lo.clone(), v(&[1.0, 2.0])), "upper");
    dimension(SBox::from_center(lo.clone(), v(&[1.0])), "half_widths");
    negative(SBox::new(hi.clone(), lo.clone()), "upper - lower");
    negative(
        SBox::from_center(lo.clone(), v(&[1.0, -1e-300, 0.0])),
        "half_widths",
    );
    // -0.0 and 0 widths are legal (degenerate boxes).
    let b = SBox::from_center(lo.clone(), v(&[-0.0, 0.0, 1.0])).unwrap();
    assert!(b.contains(&lo));
    // Bounds near the largest double: a representable box, not an overflow (lower + upper
    // and upper - lower overflow); at f64::MAX itself the outward rounding step overflows.
    let big = SBox::new(v(&[-1e308, -1e308]), v(&[1e308, 1.5e308])).unwrap();
    assert!(box_finite(&big) && big.contains(&v(&[1e308, -1e308])));
    assert!(matches!(
        SBox::new(v(&[-f64::MAX]), v(&[f64::MAX])),
        Err(Error::Overflow { .. })
    ));
    // Corners c ± b beyond f64 are refused at construction, as by `IntervalBox::new`.
    assert!(
        matches!(
            SBox::from_center(v(&[-1e308]), v(&[1e308])),
            Err(Error::Overflow { .. })
        ),
        "corners overflow"
    );
    // Too many vertices to enumerate.
    invalid(
        SBox::from_center(DVector::zeros(17), DVector::zeros(17))
            .unwrap()
            .vertices(),
    );
}

#[test]
fn strip_constructors() {
    let d = v(&[1.0, -2.0]);
    for bad in BAD {
        for k in 0..2 {
            non_finite(Strip::new(poison_v(&d, k, bad), 0.0, 1.0), "strip normal");
        }
        non_finite(Strip::new(d.clone(), bad, 1.0), "strip value");
        non_finite(Strip::new(d.clone(), 0.0, bad), "strip half_width");
        non_finite(Strip::from_measurement(d.clone(), bad, 1.0), "strip value");
    }
    negative(Strip::new(d.clone(), 0.0, -1.0), "strip half_width");
    negative(
        Strip::from_measurement(d.clone(), 0.0, -1e-300),
        "strip half_width",
    );
    assert!(
        Strip::new(d, 0.0, 0.0).is_ok(),
        "a zero half-width (exact measurement) is legal"
    );
}

#[test]
fn parallelotope_constructors() {
    let c = v(&[1.0, 2.0, 3.0]);
    let t = DMatrix::from_row_slice(3, 3, &[1.0, 0.5, 0.0, 0.0, 1.0, 0.2, 0.3, 0.0, 1.0]);
    for bad in BAD {
        for k in 0..9 {
            non_finite(
                Parallelotope::new(poison_v(&c, k, bad), t.clone()),
                "center",
            );
            non_finite(
                Parallelotope::new(c.clone(), poison_m(&t, k, bad)),
                "generators",
            );
            non_finite(
                Parallelotope::from_checkpoint(poison_v(&c, k, bad), t.clone(), None),
                "center",
            );
            non_finite(
                Parallelotope::from_checkpoint(c.clone(), poison_m(&t, k, bad), None),
                "generators",
            );
            non_finite(
                Parallelotope::from_checkpoint(c.clone(), t.clone(), Some(poison_m(&t, k, bad))),
                "strip form",
            );
        }
    }
    dimension(
        Parallelotope::new(c.clone(), DMatrix::zeros(3, 2)),
        "generators",
    );
    dimension(
        Parallelotope::new(c.clone(), DMatrix::zeros(2, 3)),
        "generators",
    );
    dimension(
        Parallelotope::from_checkpoint(c.clone(), t.clone(), Some(DMatrix::zeros(2, 2))),
        "strip form",
    );
    // Singular generators are legal.
    let p = Parallelotope::new(c.clone(), DMatrix::zeros(3, 3)).unwrap();
    assert!(p.is_degenerate() && p.volume() == 0.0 && p.contains(&c));
    invalid(
        Parallelotope::new(DVector::zeros(17), DMatrix::identity(17, 17))
            .unwrap()
            .vertices(),
    );
}

#[test]
fn zonotope_constructors() {
    let c = v(&[1.0, 2.0]);
    let g = DMatrix::from_row_slice(2, 3, &[1.0, 0.5, 0.0, 0.0, 1.0, 0.2]);
    for bad in BAD {
        for k in 0..6 {
            non_finite(Zonotope::new(poison_v(&c, k, bad), g.clone()), "center");
            non_finite(Zonotope::new(c.clone(), poison_m(&g, k, bad)), "generators");
        }
    }
    dimension(
        Zonotope::new(c.clone(), DMatrix::zeros(3, 2)),
        "generators (rows)",
    );
    let z = Zonotope::new(c.clone(), g).unwrap();
    assert!(!z.contains(&v(&[f64::NAN, 0.0])) && !z.contains(&v(&[1.0])));
    invalid(
        Zonotope::new(DVector::zeros(3), DMatrix::zeros(3, 2))
            .unwrap()
            .vertices(),
    );
    invalid(
        Zonotope::new(DVector::zeros(8), DMatrix::zeros(8, 60))
            .unwrap()
            .volume(),
    );
}

/// Time updates, linear maps, absorption: every argument poisoned in turn, every shape wrong.
#[test]
fn kernels_reject_bad_arguments() {
    let n = 3;
    let b0 = SBox::from_center(v(&[0.0, 1.0, 2.0]), v(&[1.0, 0.5, 0.25])).unwrap();
    let p0 = b0.to_parallelotope();
    let a = DMatrix::from_row_slice(n, n, &[0.9, 0.1, 0.0, 0.0, 0.9, 0.1, 0.1, 0.0, 0.9]);
    let bm = DMatrix::from_element(n, 2, 0.5);
    let u = v(&[1.0, -1.0]);
    let w = DMatrix::from_element(n, 4, 0.1);
    let drift = v(&[0.1, 0.2, 0.3]);
    type TimeUpdate<'a> = &'a dyn Fn(
        &DMatrix<f64>,
        &DMatrix<f64>,
        &DVector<f64>,
        &DMatrix<f64>,
    ) -> smest_core::Result<()>;
    let box_update = |a: &DMatrix<f64>, bm: &DMatrix<f64>, u: &DVector<f64>, w: &DMatrix<f64>| {
        b0.time_update(a, bm, u, w).map(|_| ())
    };
    let par_update = |a: &DMatrix<f64>, bm: &DMatrix<f64>, u: &DVector<f64>, w: &DMatrix<f64>| {
        p0.time_update(a, bm, u, w).map(|_| ())
    };
    for bad in BAD {
        for k in 0..12 {
            for update in [&box_update as TimeUpdate, &par_update] {
                for (name, r) in [
                    ("A", update(&poison_m(&a, k, bad), &bm, &u, &w)),
                    ("B", update(&a, &poison_m(&bm, k, bad), &u, &w)),
                    ("u", update(&a, &bm, &poison_v(&u, k, bad), &w)),
                    ("W", update(&a, &bm, &u, &poison_m(&w, k, bad))),
                ] {
                    non_finite(r, name);
                }
            }
            for (name, r) in [
                (
                    "A",
                    p0.linear_map(&poison_m(&a, k, bad), &drift).map(|_| ()),
                ),
                (
                    "drift",
                    p0.linear_map(&a, &poison_v(&drift, k, bad)).map(|_| ()),
                ),
                (
                    "A",
                    b0.linear_map(&poison_m(&a, k, bad), &drift).map(|_| ()),
                ),
                ("segment", p0.absorb(&poison_v(&drift, k, bad)).map(|_| ())),
                (
                    "points",
                    p0.tighten(&[drift.clone(), poison_v(&drift, k, bad)])
                        .map(|_| ()),
                ),
            ] {
                non_finite(r, name);
            }
        }
    }
    let a2 = DMatrix::<f64>::identity(2, 2);
    for update in [&box_update as TimeUpdate, &par_update] {
        dimension(update(&a2, &bm, &u, &w), "A");
        dimension(update(&a, &DMatrix::zeros(2, 2), &u, &w), "B");
        dimension(update(&a, &bm, &v(&[1.0]), &w), "B");
        dimension(update(&a, &bm, &u, &DMatrix::zeros(2, 4)), "W");
    }
    dimension(p0.linear_map(&a2, &drift), "A");
    dimension(p0.linear_map(&a, &v(&[1.0])), "drift");
    dimension(p0.absorb(&v(&[1.0])), "segment");
    dimension(p0.tighten(&[v(&[1.0])]), "point");
    assert_eq!(p0.tighten(&[]).unwrap_err(), Error::empty());
    let flat = Parallelotope::new(drift.clone(), DMatrix::zeros(n, n)).unwrap();
    assert!(matches!(
        flat.tighten(std::slice::from_ref(&drift)),
        Err(Error::Singular { .. })
    ));
    // Binary operations between sets of different dimensions.
    let b2 = SBox::point(v(&[0.0, 0.0])).unwrap();
    let p2 = b2.to_parallelotope();
    let s2 = Strip::new(v(&[1.0, 0.0]), 0.0, 1.0).unwrap();
    dimension(b0.intersect_strip(&s2), "strip normal");
    dimension(p0.intersect_strip(&s2), "strip normal");
    dimension(b0.intersect(&b2), "other box");
    dimension(b0.minkowski_sum(&b2), "other box");
    dimension(p0.intersect(&p2), "other parallelotope");
    dimension(p0.minkowski_sum(&p2), "other parallelotope");
    assert!(matches!(
        sum_parallelograms(&p0, &p0),
        Err(Error::Dimension { .. })
    ));
    assert!(matches!(
        sum_parallelograms(&p2, &p0),
        Err(Error::Dimension { .. })
    ));
    // Membership of bad points is false, never a panic.
    for x in [
        v(&[f64::NAN, 0.0, 0.0]),
        v(&[f64::INFINITY, 0.0, 0.0]),
        v(&[0.0, 1.0]),
    ] {
        assert!(!b0.contains(&x) && !p0.contains(&x) && !flat.contains(&x));
    }
    // LP rows of the wrong length.
    let mut lp = DenseLp::new(2);
    lp.inequalities.push((vec![1.0], 1.0));
    invalid(lp.solve());
}

#[test]
fn filter_rejects_bad_arguments() {
    let n = 2;
    let a = DMatrix::<f64>::identity(n, n);
    let b = DMatrix::from_element(n, 1, 1.0);
    let g = DMatrix::<f64>::identity(n, n);
    let c = DMatrix::from_row_slice(1, n, &[1.0, 0.5]);
    let ew = v(&[0.1, 0.1]);
    let ev = v(&[0.2]);
    let model = |a: &DMatrix<f64>,
                 b: &DMatrix<f64>,
                 g: &DMatrix<f64>,
                 c: &DMatrix<f64>,
                 ew: &DVector<f64>,
                 ev: &DVector<f64>| {
        LinearModel::new(
            a.clone(),
            b.clone(),
            g.clone(),
            c.clone(),
            ew.clone(),
            ev.clone(),
        )
    };
    for bad in BAD {
        for k in 0..4 {
            non_finite(model(&poison_m(&a, k, bad), &b, &g, &c, &ew, &ev), "A");
            non_finite(model(&a, &poison_m(&b, k, bad), &g, &c, &ew, &ev), "B");
            non_finite(model(&a, &b, &poison_m(&g, k, bad), &c, &ew, &ev), "G");
            non_finite(model(&a, &b, &g, &poison_m(&c, k, bad), &ew, &ev), "C");
            non_finite(model(&a, &b, &g, &c, &poison_v(&ew, k, bad), &ev), "eps_w");
            non_finite(model(&a, &b, &g, &c, &ew, &poison_v(&ev, k, bad)), "eps_v");
        }
    }
    invalid(model(
        &DMatrix::zeros(0, 0),
        &DMatrix::zeros(0, 1),
        &DMatrix::zeros(0, 0),
        &DMatrix::zeros(1, 0),
        &DVector::zeros(0),
        &ev,
    ));
    dimension(model(&DMatrix::zeros(2, 3), &b, &g, &c, &ew, &ev), "A");
    dimension(model(&a, &DMatrix::zeros(3, 1), &g, &c, &ew, &ev), "B");
    dimension(model(&a, &b, &DMatrix::zeros(3, 2), &c, &ew, &ev), "G");
    dimension(model(&a, &b, &g, &DMatrix::zeros(1, 3), &ew, &ev), "C");
    dimension(model(&a, &b, &g, &c, &v(&[0.1]), &ev), "eps_w");
    dimension(model(&a, &b, &g, &c, &ew, &v(&[0.1, 0.1])), "eps_v");
    negative(model(&a, &b, &g, &c, &v(&[0.1, -0.1]), &ev), "eps_w");
    negative(model(&a, &b, &g, &c, &ew, &v(&[-1.0])), "eps_v");

    let m = model(&a, &b, &g, &c, &ew, &ev).unwrap();
    let init = StateSet::Box(SBox::from_center(DVector::zeros(n), v(&[1.0, 1.0])).unwrap());
    let init3 = StateSet::Box(SBox::point(DVector::zeros(3)).unwrap());
    dimension(
        LinearSetFilter::new(m.clone(), init3.clone(), Shape::Box, 1),
        "initial set",
    );
    invalid(LinearSetFilter::new(m.clone(), init.clone(), Shape::Box, 0));
    for shape in [Shape::Box, Shape::Parallelotope] {
        let mut f = LinearSetFilter::new(m.clone(), init.clone(), shape, 1).unwrap();
        let before = f.clone();
        dimension(f.predict(&v(&[1.0, 2.0])), "u");
        non_finite(f.predict(&v(&[f64::NAN])), "u");
        dimension(f.update(&v(&[1.0, 2.0])), "y");
        for bad in BAD {
            non_finite(f.update(&v(&[bad])), "y");
            non_finite(
                f.run(&DMatrix::from_element(2, 1, bad), &DMatrix::zeros(2, 1)),
                "inputs",
            );
            non_finite(
                f.run(&DMatrix::zeros(2, 1), &DMatrix::from_element(2, 1, bad)),
                "outputs",
            );
        }
        dimension(
            f.run(&DMatrix::zeros(2, 2), &DMatrix::zeros(2, 1)),
            "inputs",
        );
        dimension(
            f.run(&DMatrix::zeros(2, 1), &DMatrix::zeros(3, 1)),
            "outputs",
        );
        assert_eq!(f, before, "a rejected call must leave the filter unchanged");
        let m3 = LinearModel::new(
            DMatrix::identity(3, 3),
            DMatrix::zeros(3, 0),
            DMatrix::zeros(3, 0),
            DMatrix::zeros(0, 3),
            DVector::zeros(0),
            DVector::zeros(0),
        )
        .unwrap();
        dimension(f.set_model(m3.clone()), "model state dimension");
        dimension(
            LinearSetFilter::from_parts(m3, init.clone(), (smest_core::DEFAULT_ORDER, 6), 1, 0),
            "initial set",
        );
    }
}
