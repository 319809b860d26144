//! SM-SLAM steps allocate nothing (SPEC 5): a counting global allocator observes predict and
//! update of both classes once the filter is built (scratch sized at construction).

mod counting;
mod slam_common;

use counting::allocations_during;
use slam_common::{world, Params};
use smest_core::nalgebra::Vector2;
use smest_core::slam::{odometry, SlamSet};
use smest_core::{Box2, Parallelogram, Slam, SlamOptions};

fn steps_allocate<S: SlamSet>(options: SlamOptions) -> usize {
    let w = world(
        7,
        Params {
            m: 40,
            steps: 60,
            visibility: 0.7,
            zero_bounds: false,
        },
    );
    let mut s = Slam::<S>::new(w.landmarks.len(), options).unwrap();
    let (n, ()) = allocations_during(|| {
        for k in 0..w.u.len() {
            s.predict(&w.u[k], &w.eps_u[k]).unwrap();
            s.update(&w.scans[k].view()).unwrap();
            let d = odometry::world_displacement(
                &Vector2::new(0.1, 0.0),
                &Vector2::new(0.01, 0.01),
                0.3,
                0.02,
            )
            .unwrap();
            s.predict_set(&d).unwrap();
            std::hint::black_box(s.robot());
        }
    });
    n
}

#[test]
fn slam_steps_do_not_allocate() {
    for options in [
        SlamOptions::default(),
        SlamOptions {
            robust: true,
            nearest: None,
            ..Default::default()
        },
        SlamOptions {
            robust: false,
            nearest: Some(5),
            ..Default::default()
        },
    ] {
        assert_eq!(
            steps_allocate::<Box2>(options),
            0,
            "box SLAM allocated ({options:?})"
        );
        assert_eq!(
            steps_allocate::<Parallelogram>(options),
            0,
            "parallelogram SLAM allocated ({options:?})"
        );
    }
}
