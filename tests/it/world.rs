//! The default world meets SPEC §1.4's requirements, and start states are valid.

use cqlarm::arm::analysis::blocked_path_fraction;
use cqlarm::arm::world::{forward_kinematics, DESTINATIONS};
use cqlarm::arm::{sampler, ArmParams, World};
use cqlarm::rng::stream;

#[test]
fn every_destination_has_a_collision_free_ik_solution_and_two_have_two() {
    let arm = ArmParams::default();
    let world = World::default();
    let counts: Vec<usize> = world.destinations.iter().map(|&d| world.free_ik_solutions(&arm, d).len()).collect();
    assert!(counts.iter().all(|&n| n >= 1), "free solutions per destination: {counts:?}");
    assert!(counts.iter().filter(|&&n| n == 2).count() >= 2, "free solutions per destination: {counts:?}");
    for &d in &world.destinations {
        for [th1, th2] in world.free_ik_solutions(&arm, d) {
            let (_, p2) = forward_kinematics(&arm, th1, th2);
            assert!((p2[0] - d[0]).hypot(p2[1] - d[1]) < 1e-9);
            assert!(world.theta1_range[0] < th1 && th1 < world.theta1_range[1]);
        }
    }
}

#[test]
fn obstacles_block_some_but_not_all_straight_joint_space_paths() {
    let arm = ArmParams::default();
    let blocked = blocked_path_fraction(&arm, &World::default(), 300, 9).unwrap().unwrap();
    assert!((0.1..0.9).contains(&blocked), "blocked fraction {blocked}");
    let open = World { circles: vec![], ..World::default() };
    assert_eq!(blocked_path_fraction(&arm, &open, 50, 9).unwrap(), Some(0.0));
}

#[test]
fn start_states_are_at_rest_free_and_away_from_the_first_destination() {
    let arm = ArmParams::default();
    let world = World::default();
    let mut rng = stream(17, &[]);
    for first in 0..DESTINATIONS as u8 {
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for _ in 0..2000 {
            let z = sampler::start_state(&mut rng, &arm, &world, first).unwrap();
            assert_eq!((z[1], z[3]), (0.0, 0.0));
            assert!(world.collision(&arm, z[0], z[2]).is_none());
            let (_, p2) = forward_kinematics(&arm, z[0], z[2]);
            assert!(world.arrival(&p2, 1 << first).is_none());
            lo = lo.min(z[0]);
            hi = hi.max(z[0]);
        }
        // Uniform over the range: the samples come near both ends of θ1's range.
        assert!(lo < world.theta1_range[0] + 0.05 && hi > world.theta1_range[1] - 0.05, "θ1 in [{lo}, {hi}]");
    }
}
