//! Start states of a trial (SPEC §1.4): θ uniform over the allowed ranges, θ̇ = 0, redrawn
//! while in collision or already within the first destination's radius — at most
//! [`MAX_DRAWS`] times, so that a world with no free start is an error, never a hang.

use rand_core::Rng;

use super::reference::State;
use super::world::forward_kinematics;
use super::{ArmParams, World};
use crate::rng::uniform;

/// Poses drawn before the sampler gives up. A valid training world is checked up front for
/// free starts (`arm::analysis::check_for_training`), so this bound is a guard, not a rule
/// met in practice: at a free fraction of 1 % the chance of exhausting it is e^−10,000.
pub const MAX_DRAWS: u32 = 1_000_000;

/// No collision-free start state was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the world leaves no collision-free start away from D{} ({draws} random poses tried): check its obstacles, tolerance \
    and joint ranges", destination + 1)]
pub struct NoFreeStart {
    /// The first subtask's destination (0-based).
    pub destination: u8,
    pub draws: u32,
}

/// Draws a start state for a trial whose first subtask is destination `first` (0-based).
pub fn start_state<R: Rng>(rng: &mut R, arm: &ArmParams, world: &World, first: u8) -> Result<State, NoFreeStart> {
    let [lo1, hi1] = world.theta1_range;
    let [lo2, hi2] = world.theta2_range;
    for _ in 0..MAX_DRAWS {
        let th1 = lo1 + (hi1 - lo1) * uniform(rng);
        let th2 = lo2 + (hi2 - lo2) * uniform(rng);
        if world.collision(arm, th1, th2).is_some() {
            continue;
        }
        let (_, p2) = forward_kinematics(arm, th1, th2);
        if world.arrival(&p2, 1 << first).is_some() {
            continue;
        }
        return Ok([th1, 0.0, th2, 0.0]);
    }
    Err(NoFreeStart { destination: first, draws: MAX_DRAWS })
}
