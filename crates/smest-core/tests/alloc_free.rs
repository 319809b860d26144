//! The planar fast path (nalgebra::U2: `Box2`, `Parallelogram`) allocates nothing per step:
//! a counting global allocator observes every kernel the SLAM and localization chapters use.

mod counting;

use counting::allocations_during;
use smest_core::nalgebra::{Matrix2, Vector2};
use smest_core::{sum_parallelograms, Box2, Parallelogram, Strip};

#[test]
fn planar_kernels_do_not_allocate() {
    let b = Box2::from_center(Vector2::new(1.0, -2.0), Vector2::new(0.5, 0.25)).unwrap();
    let p = Parallelogram::new(Vector2::new(0.0, 1.0), Matrix2::new(1.0, 0.3, -0.2, 0.8)).unwrap();
    let q = Parallelogram::new(Vector2::new(0.5, 0.0), Matrix2::new(0.2, 0.0, 0.1, 0.4)).unwrap();
    let strip = Strip::new(Vector2::new(1.0, 1.0), -0.3, 0.5).unwrap();
    let a = Matrix2::new(0.99, -0.1, 0.1, 0.99);
    let id = Matrix2::identity();
    let u = Vector2::new(0.1, 0.2);
    let w = Matrix2::new(0.05, 0.0, 0.0, 0.05);
    let (n, ()) = allocations_during(|| {
        for _ in 0..100 {
            let b1 = b.time_update(&a, &id, &u, &w).unwrap();
            let mut b2 = b1.clone();
            b2.intersect_strip_mut(&strip).unwrap();
            let _ = b2.intersect(&b1).expect("box intersect");
            let p1 = p.time_update(&a, &id, &u, &w).unwrap();
            let mut p2 = p1.clone();
            p2.intersect_strip_mut(&strip).unwrap();
            let _ = sum_parallelograms(&p2, &q).unwrap();
            let _ = p2.bounding_box();
            let _ = p2.absorb(&u).unwrap();
            let _ = p2.contains(&u);
            std::hint::black_box(p2);
        }
    });
    assert_eq!(n, 0, "the U2 fast path allocated {n} times");
}
