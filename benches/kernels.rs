//! Criterion benches of the set-geometry kernels (SPEC sections 1.1-1.5).
//!
//! - Theorem 2.6: `Parallelotope::intersect_strip_mut` (Dyn at n = 2, 4, 8, 12, 24 and the
//!   stack path `Parallelogram`) and its box variant `IntervalBox::intersect_strip_mut`.
//! - Theorem 2.5: `Parallelotope::absorb`.
//! - Theorem 3.1: `sum_parallelograms` on `U2` and `Dyn`.
//! - Proposition 2.1: `IntervalBox::time_update` at n = 12 (and, for reference, the parallelotope time
//!   update (2.20) at n = 12, which is what a filter prediction costs).
//! - Lemma 6.1: `Parallelotope::bounding_box` at n = 12.
//!
//! The in-place strip kernels mutate their set, so every iteration starts from a clone of the
//! same prepared set (made outside the timed region by `iter_batched_ref`), which keeps the
//! strip consistent with the set and the work per iteration identical.

mod common;

use std::hint::black_box;

use common::{config, stable_matrix};
use criterion::measurement::WallTime;
use criterion::{
    criterion_group, criterion_main, BatchSize, BenchmarkGroup, BenchmarkId, Criterion,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use smest_core::nalgebra::{DMatrix, DVector, Matrix2, Vector2, U2};
use smest_core::{sum_parallelograms, Box2, IntervalBox, Parallelogram, Parallelotope, Strip};

const DIMS: [usize; 5] = [2, 4, 8, 12, 24];

fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

fn random_vector(n: usize, scale: f64, rng: &mut StdRng) -> DVector<f64> {
    DVector::from_fn(n, |_, _| scale * rng.random_range(-1.0..1.0))
}

/// A well-conditioned random parallelotope: T = I + 0.3 R / sqrt(n), |R_ij| <= 1.
fn random_parallelotope(n: usize, rng: &mut StdRng) -> Parallelotope {
    let s = 0.3 / (n as f64).sqrt();
    let t = DMatrix::from_fn(n, n, |i, j| {
        let r = s * rng.random_range(-1.0..1.0);
        if i == j {
            1.0 + r
        } else {
            r
        }
    });
    let c = random_vector(n, 5.0, rng);
    Parallelotope::new(c, t).expect("valid parallelotope")
}

fn random_box(n: usize, rng: &mut StdRng) -> IntervalBox {
    let c = random_vector(n, 5.0, rng);
    let b = DVector::from_fn(n, |_, _| rng.random_range(0.5..1.5));
    IntervalBox::from_center(c, b).expect("valid box")
}

/// A strip that cuts a set whose values `d . x` range over `d . c +- range`: off-center by 0.1
/// range and of half-width 0.3 range, so the intersection is non-empty and (for
/// parallelotopes) the new strip replaces one of the old ones (the general branch of 2.6).
fn cutting_strip(d: DVector<f64>, center: &DVector<f64>, range: f64) -> Strip {
    let value = d.dot(center) + 0.1 * range;
    Strip::new(d, value, 0.3 * range).expect("valid strip")
}

fn strip_for_parallelotope(p: &Parallelotope, rng: &mut StdRng) -> Strip {
    let d = random_vector(p.dim(), 1.0, rng);
    let range: f64 = (d.transpose() * p.generators())
        .iter()
        .map(|g| g.abs())
        .sum();
    cutting_strip(d, p.center(), range)
}

fn strip_for_box(b: &IntervalBox, rng: &mut StdRng) -> Strip {
    let d = random_vector(b.dim(), 1.0, rng);
    let range: f64 = d
        .component_mul(b.half_widths())
        .iter()
        .map(|g| g.abs())
        .sum();
    cutting_strip(d, b.center(), range)
}

fn to_u2_vector(v: &DVector<f64>) -> Vector2<f64> {
    Vector2::new(v[0], v[1])
}

fn to_u2_parallelogram(p: &Parallelotope) -> Parallelogram {
    let t = p.generators();
    let t = Matrix2::new(t[(0, 0)], t[(0, 1)], t[(1, 0)], t[(1, 1)]);
    Parallelogram::new(to_u2_vector(p.center()), t).expect("valid parallelogram")
}

fn to_u2_strip(s: &Strip) -> Strip<U2> {
    Strip::new(to_u2_vector(s.normal()), s.value(), s.half_width()).expect("valid strip")
}

fn to_u2_box(b: &IntervalBox) -> Box2 {
    Box2::from_center(to_u2_vector(b.center()), to_u2_vector(b.half_widths())).expect("valid box")
}

/// A set with an in-place Theorem 2.6 kernel (the benchmarked call).
trait CutByStrip: Clone {
    type Strip;
    fn cut(&mut self, s: &Self::Strip) -> smest_core::Result<()>;
}

/// `impl CutByStrip` by the set's own `intersect_strip_mut`.
macro_rules! cut_by_strip {
    ($($set:ty => $strip:ty),* $(,)?) => {$(
        impl CutByStrip for $set {
            type Strip = $strip;
            fn cut(&mut self, s: &$strip) -> smest_core::Result<()> {
                self.intersect_strip_mut(s)
            }
        }
    )*};
}

cut_by_strip!(
    Parallelotope => Strip,
    Parallelogram => Strip<U2>,
    IntervalBox => Strip,
    Box2 => Strip<U2>,
);

/// `id` at `n`: the in-place cut of a clone of `set` by `s` per iteration (the strip is
/// checked to give a non-empty intersection first).
fn bench_cut<S: CutByStrip>(
    g: &mut BenchmarkGroup<WallTime>,
    id: &str,
    n: usize,
    set: &S,
    s: &S::Strip,
) {
    assert!(set.clone().cut(s).is_ok());
    g.bench_function(BenchmarkId::new(id, n), |b| {
        b.iter_batched_ref(
            || set.clone(),
            |q| q.cut(black_box(s)),
            BatchSize::SmallInput,
        )
    });
}

/// The Theorem 2.6 group `group`: `dyn` at every n of `DIMS` (set and strip by `make`, seeded
/// `seed + n`) and `stack_U2` at n = 2 (the same set and strip by `to_u2`).
fn bench_strip<S: CutByStrip, U: CutByStrip>(
    c: &mut Criterion,
    group: &str,
    seed: u64,
    make: impl Fn(usize, &mut StdRng) -> (S, S::Strip),
    to_u2: impl Fn(&S, &S::Strip) -> (U, U::Strip),
) {
    let mut g = c.benchmark_group(group);
    for n in DIMS {
        let (set, s) = make(n, &mut rng(seed + n as u64));
        bench_cut(&mut g, "dyn", n, &set, &s);
        if n == 2 {
            let (set2, s2) = to_u2(&set, &s);
            bench_cut(&mut g, "stack_U2", n, &set2, &s2);
        }
    }
    g.finish();
}

fn bench_strip_parallelotope(c: &mut Criterion) {
    let make = |n, r: &mut StdRng| {
        let p = random_parallelotope(n, r);
        let s = strip_for_parallelotope(&p, r);
        (p, s)
    };
    let to_u2 = |p: &Parallelotope, s: &Strip| (to_u2_parallelogram(p), to_u2_strip(s));
    bench_strip(c, "thm2_6_strip_parallelotope", 26, make, to_u2);
}

/// Theorem 2.6 as the filter runs it: n = 12 strips in turn with one certified rounding
/// absorption (`Parallelotope::intersect_strips`); the per-strip cost is the median / 12.
fn bench_strip_sequence_parallelotope(c: &mut Criterion) {
    let mut g = c.benchmark_group("thm2_6_strip_sequence_parallelotope");
    let n = 12;
    let mut r = rng(27 + n as u64);
    let p = random_parallelotope(n, &mut r);
    let strips: Vec<Strip> = (0..n)
        .map(|_| strip_for_parallelotope(&p, &mut r))
        .collect();
    assert!(p.intersect_strips(&strips).is_ok());
    g.bench_function(BenchmarkId::new("dyn_12_strips", n), |b| {
        b.iter(|| black_box(&p).intersect_strips(black_box(&strips)))
    });
    g.finish();
}

fn bench_strip_box(c: &mut Criterion) {
    let make = |n, r: &mut StdRng| {
        let b = random_box(n, r);
        let s = strip_for_box(&b, r);
        (b, s)
    };
    let to_u2 = |b: &IntervalBox, s: &Strip| (to_u2_box(b), to_u2_strip(s));
    bench_strip(c, "thm2_6_strip_box", 126, make, to_u2);
}

fn bench_absorb(c: &mut Criterion) {
    let mut g = c.benchmark_group("thm2_5_absorb");
    for n in DIMS {
        let mut r = rng(25 + n as u64);
        let p = random_parallelotope(n, &mut r);
        let t = random_vector(n, 0.5, &mut r);
        assert!(p.absorb(&t).is_ok());
        g.bench_with_input(BenchmarkId::new("dyn", n), &n, |b, _| {
            b.iter(|| black_box(&p).absorb(black_box(&t)))
        });
    }
    g.finish();
}

fn bench_sum_parallelograms(c: &mut Criterion) {
    let mut g = c.benchmark_group("thm3_1_sum_parallelograms");
    let mut r = rng(31);
    let p1 = random_parallelotope(2, &mut r);
    let p2 = random_parallelotope(2, &mut r);
    assert!(sum_parallelograms(&p1, &p2).is_ok());
    let (q1, q2) = (to_u2_parallelogram(&p1), to_u2_parallelogram(&p2));
    g.bench_function("stack_U2", |b| {
        b.iter(|| sum_parallelograms(black_box(&q1), black_box(&q2)))
    });
    g.bench_function("dyn", |b| {
        b.iter(|| sum_parallelograms(black_box(&p1), black_box(&p2)))
    });
    g.finish();
}

fn bench_time_update(c: &mut Criterion) {
    let n = 12;
    let p_in = 4;
    let mut r = rng(21);
    let a = stable_matrix(n, &mut r);
    let bm = DMatrix::from_fn(n, p_in, |_, _| 0.1 * r.random_range(-1.0..1.0));
    let u = random_vector(p_in, 1.0, &mut r);
    let w = DMatrix::from_diagonal_element(n, n, 0.01);
    let bx = random_box(n, &mut r);
    let p = random_parallelotope(n, &mut r);
    assert!(bx.time_update(&a, &bm, &u, &w).is_ok());
    assert!(p.time_update(&a, &bm, &u, &w).is_ok());

    let mut g = c.benchmark_group("prop2_1_box_time_update");
    g.bench_function(BenchmarkId::new("dyn_p4_q12", n), |b| {
        b.iter(|| black_box(&bx).time_update(black_box(&a), &bm, black_box(&u), &w))
    });
    g.finish();

    let mut g = c.benchmark_group("eq2_20_parallelotope_time_update");
    g.bench_function(BenchmarkId::new("dyn_p4_q12", n), |b| {
        b.iter(|| black_box(&p).time_update(black_box(&a), &bm, black_box(&u), &w))
    });
    g.finish();
}

fn bench_bounding_box(c: &mut Criterion) {
    let n = 12;
    let mut r = rng(61);
    let p = random_parallelotope(n, &mut r);
    let mut g = c.benchmark_group("lemma6_1_bounding_box");
    g.bench_function(BenchmarkId::new("dyn", n), |b| {
        b.iter(|| black_box(&p).bounding_box())
    });
    g.finish();
}

criterion_group! {
    name = kernels;
    config = config();
    targets = bench_strip_parallelotope,
        bench_strip_sequence_parallelotope,
        bench_strip_box,
        bench_absorb,
        bench_sum_parallelograms,
        bench_time_update,
        bench_bounding_box
}
criterion_main!(kernels);
