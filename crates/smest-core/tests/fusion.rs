//! Map fusion by LP (SPEC 6.2) and the containment helper: soundness over random worlds,
//! the LP optimum against each input, one / identical maps, missing features, inconsistency,
//! hostile inputs.

mod common;

use common::gen::Gen;
use common::soundness_config;
use nalgebra::Vector2;
use proptest::prelude::*;
use smest_core::fusion::{
    contains_up_to_translation, find_inconsistency, fuse_maps, fuse_maps_with, translation_to,
    BoxMap, FusionMethod,
};
use smest_core::{AnnularSector, Error};

/// A random true configuration of `n` features in a square of side `side`.
fn truth(g: &mut Gen, n: usize, side: f64) -> Vec<Vector2<f64>> {
    (0..n)
        .map(|_| Vector2::new(g.range(0.0, side), g.range(0.0, side)))
        .collect()
}

/// A width: often 0 (a point, e.g. the robot at its own origin), sometimes tiny or large.
fn width(g: &mut Gen) -> f64 {
    match g.index(8) {
        0 => 0.0,
        1 => 1e-9,
        2 => g.range(0.0, 20.0),
        _ => g.range(0.0, 3.0),
    }
}

/// A map containing `x` translated by a random `t`; the truth is often on an edge of its box.
/// With `p_missing`, a feature is not seen (all bounds infinite) or unbounded on one side.
fn random_map(g: &mut Gen, x: &[Vector2<f64>], p_missing: f64) -> BoxMap {
    let t = Vector2::new(g.range(-50.0, 50.0), g.range(-50.0, 50.0));
    let mut lo = Vec::new();
    let mut hi = Vec::new();
    for p in x {
        let mut l = [0.0; 2];
        let mut h = [0.0; 2];
        for a in 0..2 {
            let w = width(g);
            let f = match g.index(4) {
                0 => 0.0,
                1 => 1.0,
                _ => g.range(0.0, 1.0),
            };
            let v = p[a] + t[a];
            l[a] = v - f * w;
            h[a] = v + (1.0 - f) * w;
        }
        if g.bool(p_missing) {
            if g.bool(0.8) {
                l = [f64::NEG_INFINITY; 2];
                h = [f64::INFINITY; 2];
            } else {
                h[g.index(2)] = f64::INFINITY;
            }
        }
        lo.push(l);
        hi.push(h);
    }
    BoxMap::new(lo, hi).unwrap()
}

/// A self-centered map as in E7: the observer a point at 0, every other feature B{M_L} of one
/// range-and-bearing measurement with noise inside the bounds.
fn sensor_map(g: &mut Gen, x: &[Vector2<f64>], observer: usize) -> BoxMap {
    let mut lo = Vec::new();
    let mut hi = Vec::new();
    for (j, p) in x.iter().enumerate() {
        if j == observer {
            lo.push([0.0; 2]);
            hi.push([0.0; 2]);
            continue;
        }
        let d = p - x[observer];
        let r = d.norm();
        let (ed, et) = (0.002 * r * r + 1e-3, 3f64.to_radians());
        let s = AnnularSector::new(
            r + g.range(-ed, ed),
            ed,
            d.y.atan2(d.x) + g.range(-et, et),
            et,
        )
        .unwrap();
        let b = s.landmark_offset_box();
        lo.push([b.lower().x, b.lower().y]);
        hi.push([b.upper().x, b.upper().y]);
    }
    BoxMap::new(lo, hi).unwrap()
}

/// Up to `max_n` true landmarks and 1 to 6 random maps of them, each missing a landmark
/// with probability 0 or `p_missing` (half the cases each): (n, truth, maps).
fn random_maps(
    g: &mut Gen,
    max_n: usize,
    p_missing: f64,
) -> (usize, Vec<Vector2<f64>>, Vec<BoxMap>) {
    let n = 1 + g.index(max_n);
    let k = 1 + g.index(6);
    let x = truth(g, n, 20.0);
    let p_missing = if g.bool(0.5) { 0.0 } else { p_missing };
    let maps = (0..k).map(|_| random_map(g, &x, p_missing)).collect();
    (n, x, maps)
}

proptest! {
    #![proptest_config(soundness_config(8))]

    /// SPEC 9: the fused map contains the truth up to a translation in every trial, and its
    /// LP objective is no larger than any input's (each input is feasible).
    #[test]
    fn fused_maps_contain_the_truth(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        let (n, x, maps) = random_maps(&mut g, 12, 0.3);
        let f = fuse_maps(&maps).unwrap();
        prop_assert!(contains_up_to_translation(&f.map, &x).unwrap(), "{:?}", f.map);
        for axis in 0..2 {
            let fused_w = bounded_width(&f.map, axis);
            for m in &maps {
                if (0..n).all(|j| m.interval(j, axis).0.is_finite() && m.interval(j, axis).1.is_finite()) {
                    let w = m.total_width(axis);
                    prop_assert!(fused_w <= w + 1e-6 * (1.0 + w), "axis {axis}: {fused_w} > {w}");
                }
            }
        }
        for j in 0..n {
            prop_assert!(!f.stats.fused.is_nan() && f.map.area(j) >= 0.0);
        }
    }

    /// The two solvers of the LP agree on its optimal value (clarabel's interior point and the
    /// exact assignment dual), and both fused maps contain the truth.
    #[test]
    fn clarabel_and_assignment_agree(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        let (n, x, maps) = random_maps(&mut g, 15, 0.2);
        let a = fuse_maps_with(&maps, FusionMethod::Clarabel).unwrap();
        let b = fuse_maps_with(&maps, FusionMethod::Assignment).unwrap();
        prop_assert!(contains_up_to_translation(&b.map, &x).unwrap());
        for axis in 0..2 {
            let (wa, wb) = (bounded_width(&a.map, axis), bounded_width(&b.map, axis));
            prop_assert!((wa - wb).abs() <= 1e-6 * (1.0 + wa), "axis {axis}: {wa} vs {wb}");
        }
        for j in 0..n {
            prop_assert_eq!(a.map.is_bounded(j), b.map.is_bounded(j));
        }
    }

    /// E7 setting: sensor maps of n robots (robots first, then landmarks), all fused.
    #[test]
    fn fused_sensor_maps_contain_the_truth(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        let n = 2 + g.index(5);
        let m = g.index(6);
        let x = truth(&mut g, n + m, 20.0);
        let maps: Vec<BoxMap> = (0..n).map(|i| sensor_map(&mut g, &x, i)).collect();
        let f = fuse_maps(&maps).unwrap();
        prop_assert!(contains_up_to_translation(&f.map, &x).unwrap());
        prop_assert!(f.stats.fused <= f.stats.best * (1.0 + 1e-9) + 1e-9 || f.stats.reduction_vs_best_pct > -50.0);
        prop_assert!(f.stats.reduction_vs_average_pct >= f.stats.reduction_vs_best_pct - 1e-9);
    }

    /// Fusion of one map returns that map's implied relative constraints: every pair interval
    /// [m_j - M_k, M_j - m_k] of the fused map contains the input's, with the same total width
    /// (the LP optimum equals the input's width sum); identical copies give the same optimum.
    #[test]
    fn one_map_and_identical_maps(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        let n = 1 + g.index(10);
        let x = truth(&mut g, n, 20.0);
        let map = random_map(&mut g, &x, 0.0);
        let one = fuse_maps(std::slice::from_ref(&map)).unwrap();
        let copies = fuse_maps(&vec![map.clone(); 1 + g.index(5)]).unwrap();
        for axis in 0..2 {
            // A lone feature implies no relative constraint: the fusion gives it width 0.
            let w = if n == 1 { 0.0 } else { map.total_width(axis) };
            let tol = 1e-6 * (1.0 + w);
            prop_assert!((one.map.total_width(axis) - w).abs() <= tol);
            prop_assert!((copies.map.total_width(axis) - w).abs() <= tol);
            for j in 0..n {
                for k in 0..n {
                    if j == k { continue; }
                    let (lj, uj) = map.interval(j, axis);
                    let (lk, uk) = map.interval(k, axis);
                    let (fj, gj) = one.map.interval(j, axis);
                    let (fk, gk) = one.map.interval(k, axis);
                    prop_assert!(fj - gk <= lj - uk + 1e-12 * (1.0 + lj.abs() + uk.abs()));
                    prop_assert!(gj - fk >= uj - lk - 1e-12 * (1.0 + uj.abs() + lk.abs()));
                }
            }
        }
    }
}

fn bounded_width(m: &BoxMap, axis: usize) -> f64 {
    (0..m.len())
        .map(|j| m.interval(j, axis))
        .filter(|(l, h)| l.is_finite() && h.is_finite())
        .map(|(l, h)| h - l)
        .sum()
}

fn map(bounds: &[([f64; 2], [f64; 2])]) -> BoxMap {
    BoxMap::new(
        bounds.iter().map(|b| b.0).collect(),
        bounds.iter().map(|b| b.1).collect(),
    )
    .unwrap()
}

const INF: f64 = f64::INFINITY;

#[test]
fn the_lp_uses_the_anchor_width_when_it_pays() {
    // Features 1 and 2 are known exactly relative to each other (map B) but only roughly
    // relative to feature 0 (map A): the optimum widens feature 0 rather than both others.
    let a = map(&[
        ([0.0, 0.0], [0.0, 0.0]),
        ([-1.0, -1.0], [1.0, 1.0]),
        ([4.0, 4.0], [6.0, 6.0]),
    ]);
    let b = map(&[
        ([-INF, -INF], [INF, INF]),
        ([10.0, 10.0], [10.0, 10.0]),
        ([15.0, 15.0], [15.0, 15.0]),
    ]);
    let f = fuse_maps(&[a.clone(), b.clone()]).unwrap();
    for axis in 0..2 {
        assert!((f.map.total_width(axis) - 2.0).abs() < 1e-6, "{:?}", f.map);
    }
    let x = [
        Vector2::new(0.0, 0.0),
        Vector2::new(0.5, 0.5),
        Vector2::new(5.5, 5.5),
    ];
    assert!(contains_up_to_translation(&f.map, &x).unwrap());
    assert!(f.stats.reduction_vs_best_pct > 0.0);
}

#[test]
fn missing_features_give_no_constraint_and_chains_relate_features() {
    // Map A sees 0 and 1, map B sees 1 and 2: 0 and 2 are related only through 1.
    let a = map(&[
        ([0.0, 0.0], [1.0, 1.0]),
        ([3.0, 3.0], [4.0, 4.0]),
        ([-INF, -INF], [INF, INF]),
    ]);
    let b = map(&[
        ([-INF, -INF], [INF, INF]),
        ([0.0, 0.0], [0.0, 0.0]),
        ([2.0, 2.0], [2.5, 2.5]),
    ]);
    let f = fuse_maps(&[a, b]).unwrap();
    assert!(f.map.is_bounded(2));
    // x1 - x0 in [2, 4] (map A), x2 - x1 in [2, 2.5] (map B): x2 - x0 in [4, 6.5].
    assert!(f.map.interval(2, 0).1 - f.map.interval(0, 0).0 >= 6.5 - 1e-9);
    let x = [
        Vector2::new(0.5, 0.5),
        Vector2::new(3.5, 3.5),
        Vector2::new(5.75, 5.75),
    ];
    assert!(contains_up_to_translation(&f.map, &x).unwrap());
    // An isolated feature (seen only by a map that shares nothing) stays unknown.
    let c = map(&[
        ([0.0, 0.0], [0.0, 0.0]),
        ([-INF, -INF], [INF, INF]),
        ([-INF, -INF], [INF, INF]),
    ]);
    let d = map(&[
        ([-INF, -INF], [INF, INF]),
        ([-INF, -INF], [INF, INF]),
        ([7.0, 7.0], [8.0, 8.0]),
    ]);
    let f = fuse_maps(&[c, d]).unwrap();
    assert!(f.map.is_bounded(0) && f.map.is_unseen(1) && f.map.is_unseen(2));
    assert_eq!(f.map.total_uncertainty(), INF);
}

#[test]
fn contradictory_maps_name_the_pair() {
    let a = map(&[([0.0, 0.0], [0.0, 0.0]), ([5.0, 0.0], [6.0, 1.0])]);
    let b = map(&[([0.0, 0.0], [0.0, 0.0]), ([7.0, 0.0], [8.0, 1.0])]);
    let inc = find_inconsistency(&[a.clone(), b.clone()])
        .unwrap()
        .unwrap();
    assert_eq!((inc.axis, inc.features, inc.direct), (0, (0, 1), true));
    assert!((inc.gap - 1.0).abs() < 1e-12);
    match fuse_maps(&[a.clone(), b]) {
        Err(e @ Error::MapInconsistent { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("features 0 and 1") && msg.contains("x axis"),
                "{msg}"
            );
            assert_eq!(e, Error::from(inc));
        }
        r => panic!("{r:?}"),
    }
    // Touching maps (gap 0) are consistent.
    let c = map(&[([0.0, 0.0], [0.0, 0.0]), ([6.0, 0.0], [7.0, 1.0])]);
    assert!(find_inconsistency(&[a.clone(), c.clone()])
        .unwrap()
        .is_none());
    let f = fuse_maps(&[a, c]).unwrap();
    assert!(f.map.interval(1, 0).1 - f.map.interval(1, 0).0 < 1e-6);
}

#[test]
fn chain_inconsistency_is_found() {
    // Pairwise consistent, jointly impossible: x1 - x0 = 1, x2 - x1 = 1, x2 - x0 = 3.
    let p = |v: f64| ([v, 0.0], [v, 0.0]);
    let u = ([-INF, -INF], [INF, INF]);
    let a = map(&[p(0.0), p(1.0), u]);
    let b = map(&[u, p(0.0), p(1.0)]);
    let c = map(&[p(0.0), u, p(3.0)]);
    let inc = find_inconsistency(&[a.clone(), b.clone(), c.clone()])
        .unwrap()
        .unwrap();
    assert!(!inc.direct && inc.axis == 0 && inc.gap > 0.5, "{inc:?}");
    assert!(matches!(
        fuse_maps(&[a, b, c]),
        Err(Error::MapInconsistent {
            axis: 0,
            direct: false,
            ..
        })
    ));
}

#[test]
fn degenerate_maps_flow_through() {
    // No feature, one feature, exact points everywhere.
    let f = fuse_maps(&[BoxMap::unknown(0)]).unwrap();
    assert!(f.map.is_empty());
    let f = fuse_maps(&[map(&[([3.0, 4.0], [5.0, 9.0])])]).unwrap();
    assert_eq!(f.map.interval(0, 0), (0.0, 0.0));
    let pts = |t: f64| map(&[([t, t], [t, t]), ([t + 1.0, t - 2.0], [t + 1.0, t - 2.0])]);
    let f = fuse_maps(&[pts(0.0), pts(10.0), pts(-3.25)]).unwrap();
    let x = [Vector2::new(0.0, 0.0), Vector2::new(1.0, -2.0)];
    assert!(contains_up_to_translation(&f.map, &x).unwrap());
    assert!(f.map.total_width(0) < 1e-6 && f.map.total_width(1) < 1e-6);
    let f = fuse_maps(&[BoxMap::unknown(3), BoxMap::unknown(3)]).unwrap();
    assert_eq!(f.anchors, [None, None]);
    // Large coordinates.
    let big = |t: f64| {
        map(&[
            ([t, t], [t + 1.0, t + 1.0]),
            ([t + 1e6, t], [t + 1e6 + 2.0, t + 3.0]),
        ])
    };
    let f = fuse_maps(&[big(1e7), big(-4e7)]).unwrap();
    let x = [Vector2::new(0.5, 0.5), Vector2::new(1e6 + 1.0, 2.0)];
    assert!(contains_up_to_translation(&f.map, &x).unwrap());
}

#[test]
fn hostile_inputs_are_errors() {
    assert!(matches!(fuse_maps(&[]), Err(Error::Invalid(_))));
    assert!(matches!(
        fuse_maps(&[BoxMap::unknown(2), BoxMap::unknown(3)]),
        Err(Error::Dimension { .. })
    ));
    assert!(matches!(
        BoxMap::new(vec![[f64::NAN, 0.0]], vec![[1.0, 1.0]]),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        BoxMap::new(vec![[2.0, 0.0]], vec![[1.0, 1.0]]),
        Err(Error::Negative { .. })
    ));
    assert!(matches!(
        BoxMap::new(vec![[INF, 0.0]], vec![[INF, 1.0]]),
        Err(Error::Invalid(_))
    ));
    assert!(matches!(
        BoxMap::new(vec![[0.0, 0.0]], vec![[-INF, 1.0]]),
        Err(Error::Invalid(_))
    ));
    assert!(matches!(
        BoxMap::new(vec![[0.0, 0.0]], vec![]),
        Err(Error::Dimension { .. })
    ));
    let m = BoxMap::unknown(2);
    assert!(matches!(
        translation_to(&m, &[Vector2::zeros()]),
        Err(Error::Dimension { .. })
    ));
    assert!(matches!(
        translation_to(&m, &[Vector2::zeros(), Vector2::new(f64::NAN, 0.0)]),
        Err(Error::NonFinite { .. })
    ));
}

#[test]
fn containment_up_to_translation() {
    let m = map(&[([0.0, 0.0], [1.0, 1.0]), ([5.0, 5.0], [6.0, 6.0])]);
    let inside = [Vector2::new(100.0, 100.0), Vector2::new(105.5, 104.5)];
    let t = translation_to(&m, &inside).unwrap().unwrap();
    assert!(
        (t - Vector2::new(-100.0, -99.75)).norm() < 1e-9
            || contains_up_to_translation(&m, &inside).unwrap()
    );
    // Offset 6.5 > the largest possible 6.
    let outside = [Vector2::new(0.0, 0.0), Vector2::new(6.5, 5.0)];
    assert!(!contains_up_to_translation(&m, &outside).unwrap());
    // On the edge: offset exactly 6.
    let edge = [Vector2::new(0.0, 0.0), Vector2::new(6.0, 4.0)];
    assert!(contains_up_to_translation(&m, &edge).unwrap());
    // Unknown features constrain nothing.
    let u = map(&[([0.0, 0.0], [1.0, 1.0]), ([-INF, -INF], [INF, INF])]);
    assert!(contains_up_to_translation(&u, &outside).unwrap());
}

#[test]
fn extreme_magnitudes_never_panic_or_lie() {
    for t in [1e15, 1e100, 1e300, f64::MAX / 4.0] {
        let a = map(&[([t, t], [t, t]), ([t * 0.5, -t], [t * 0.75, t])]);
        let b = map(&[([0.0, 0.0], [0.0, 0.0]), ([-t * 0.5, -t], [-t * 0.25, t])]);
        match fuse_maps(&[a, b]) {
            Ok(f) => {
                let x = [Vector2::new(t, t), Vector2::new(t * 0.6, 0.0)];
                assert!(
                    contains_up_to_translation(&f.map, &x).unwrap(),
                    "{t}: {:?}",
                    f.map
                );
            }
            Err(e) => assert!(
                matches!(
                    e,
                    Error::Solver(_) | Error::Overflow { .. } | Error::Invalid(_)
                ),
                "{e:?}"
            ),
        }
    }
}
