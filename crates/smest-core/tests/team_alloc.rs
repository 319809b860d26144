//! The team filter allocates nothing per step once its scratch buffers have grown (a counting
//! global allocator observes `TeamSlam::step` on batches no larger than the first one).

mod counting;

use counting::allocations_during;
use smest_core::fusion::{RangeBearing, Target, TeamSlam};
use smest_core::nalgebra::Vector2;

#[test]
fn team_steps_do_not_allocate() {
    let (n, m) = (3usize, 5usize);
    let robots: Vec<Vector2<f64>> = (0..n).map(|i| Vector2::new(i as f64 * 3.0, 1.0)).collect();
    let landmarks: Vec<Vector2<f64>> = (0..m)
        .map(|h| Vector2::new(h as f64 * 2.0 - 4.0, 6.0 + h as f64))
        .collect();
    let mut z = Vec::new();
    for j in 0..n {
        let targets = (0..n)
            .filter(|&i| i != j)
            .map(|i| (Target::Robot(i), robots[i]))
            .chain((0..m).map(|h| (Target::Landmark(h), landmarks[h])));
        for (t, p) in targets {
            let d = p - robots[j];
            z.push(RangeBearing {
                observer: j,
                target: t,
                range: d.norm(),
                bearing: d.y.atan2(d.x),
                eps_range: 0.1,
                eps_bearing: 0.02,
            });
        }
    }
    // Robot 0's start is the frame of TeamSlam::new.
    let start = robots[0];
    let mut team = TeamSlam::new(n, m, true).unwrap();
    let u = vec![Vector2::zeros(); n];
    let eps = vec![Vector2::repeat(0.05); n];
    team.step(&u, &eps, &z).unwrap(); // grows the scratch buffers
    let (allocated, ()) = allocations_during(|| {
        for _ in 0..50 {
            team.step(&u, &eps, &z).unwrap();
            team.update(&z[..4]).unwrap();
        }
    });
    assert_eq!(allocated, 0, "the team step allocated {allocated} times");
    assert!(team.robot(0).unwrap().contains(&(robots[0] - start)));
}
