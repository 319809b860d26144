//! `SlamOptions::contract` (the exact contraction added to Tables 4.1 / 4.2): the truth stays
//! inside on random worlds, and the box sets are never larger than without it.

mod common;
mod slam_common;

use common::config;
use proptest::prelude::*;
use slam_common::{assert_truth_inside, world, Params};
use smest_core::slam::SlamSet;
use smest_core::{Box2, Parallelogram, Slam, SlamOptions};

fn options(contract: bool) -> SlamOptions {
    SlamOptions {
        contract,
        ..Default::default()
    }
}

proptest! {
    #![proptest_config(config(100))]

    #[test]
    fn contraction_is_sound_and_never_looser(seed in any::<u64>(), m in 1usize..=8, steps in 1usize..=20) {
        let w = world(seed, Params { m, steps, visibility: 0.8, zero_bounds: true });
        let mut plain = Slam::<Box2>::new(m, options(false)).unwrap();
        let mut tight = Slam::<Box2>::new(m, options(true)).unwrap();
        let mut par = Slam::<Parallelogram>::new(m, options(true)).unwrap();
        for k in 0..w.u.len() {
            for s in [&mut plain, &mut tight] {
                s.predict(&w.u[k], &w.eps_u[k]).unwrap();
                s.update(&w.scans[k].view()).unwrap();
            }
            par.predict(&w.u[k], &w.eps_u[k]).unwrap();
            par.update(&w.scans[k].view()).unwrap();
            assert_truth_inside(&tight, &w, k + 1, "box, contract");
            assert_truth_inside(&par, &w, k + 1, "parallelogram, contract");
            let slack = 1e-9 * (1.0 + plain.robot().bounding_box().center().amax());
            prop_assert!(tight.robot().area() <= plain.robot().area() * (1.0 + 1e-9) + slack);
        }
    }
}
