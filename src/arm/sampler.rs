//! Start states of a trial (SPEC §1.4): θ uniform over the allowed ranges, θ̇ = 0, redrawn
//! while in collision or already within the first destination's radius.

use rand_core::Rng;

use super::reference::State;
use super::world::forward_kinematics;
use super::{ArmParams, World};
use crate::rng::uniform;

/// Draws a start state for a trial whose first subtask is destination `first` (0-based).
pub fn start_state<R: Rng>(rng: &mut R, arm: &ArmParams, world: &World, first: u8) -> State {
    let [lo1, hi1] = world.theta1_range;
    let [lo2, hi2] = world.theta2_range;
    loop {
        let th1 = lo1 + (hi1 - lo1) * uniform(rng);
        let th2 = lo2 + (hi2 - lo2) * uniform(rng);
        if world.collision(arm, th1, th2).is_some() {
            continue;
        }
        let (_, p2) = forward_kinematics(arm, th1, th2);
        if world.arrival(&p2, 1 << first).is_some() {
            continue;
        }
        return [th1, 0.0, th2, 0.0];
    }
}
