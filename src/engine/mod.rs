//! The lockstep engine (SPEC §5): learners × arms in one structure-of-arrays batch. Each
//! control period every active arm observes, its learner chooses a module and actions, the
//! whole batch goes through the physics kernel, and each learner learns from its arms'
//! steps one arm after another, in arm order ([`rollout::period`] with the training policy).
//!
//! A learner's results depend only on (seed, configuration): its arms' lanes are stepped
//! independently of the others', and every random draw comes from its own streams —
//! `rng::stream(seed, [TASK_ORDER])` for the order of tasks, `rng::stream(seed, [ARM, a])`
//! for arm a's start states, sensor noise, module and action draws.
//!
//! A learner's cycle ends when its trials are over (an arm whose learner has no trial left
//! idles until its other arms are done): its boundary is the point where its state is
//! complete and a checkpoint is exact. Learners do not wait for each other's boundaries
//! ([`scheduler`]).
//!
//! By verb: `run` sets a learner's run up and keeps its place in the schedule ([`Run`]),
//! `lockstep` steps learners × arms in groups ([`Engine`]) under `training`'s policy, which
//! learns; [`eval`] evaluates greedily;
//! [`rollout`] is the loop all of them run, [`metrics`] what a cycle's end records.

pub mod eval;
pub mod floats;
mod lockstep;
pub mod metrics;
pub mod rollout;
mod run;
pub mod scheduler;
mod training;

use rand_core::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::arm::sampler::NoFreeStart;
use crate::cmac::index::LaneEncoder;
use crate::cmac::Encoder;
use crate::experiment::Experiment;

pub use lockstep::Engine;
pub use metrics::{arrival_column, arrival_columns, bias_column, bias_columns, gating_column, gating_columns, CycleMetrics, MetricsTable};
pub use run::{weight_stream, Run, RunState};
pub use scheduler::{run_engines, Alone, Boundary, Timing};

/// Why training cannot go on.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error(transparent)]
    NoFreeStart(#[from] NoFreeStart),
    #[error("the checkpoint does not match the experiment: {0}")]
    Mismatch(String),
}

/// The observation of true state z: z itself, or z + ε with ε ~ N(0, σ_N²) per component.
pub fn observe<R: Rng>(z: [f32; 4], noise: f32, rng: &mut R) -> [f32; 4] {
    if noise == 0.0 {
        return z;
    }
    z.map(|v| {
        let e: f64 = StandardNormal.sample(rng);
        v + noise * e as f32
    })
}

/// The CMAC coder of an experiment (its joint ranges and resolution), in f32 lanes.
pub fn encoder_of(exp: &Experiment) -> LaneEncoder {
    Encoder::with_resolution(exp.world.theta1_range, exp.world.theta2_range, &exp.cmac).lanes()
}

#[cfg(test)]
mod tests {
    use super::rollout::{Trial, TrialRules};
    use super::*;
    use crate::arm::lanes::ArmBatch;
    use crate::experiment::Scale;

    #[test]
    fn only_the_current_subtasks_destination_can_end_a_period() {
        // Out-of-order arrival does nothing: the kernel checks the current subtask only.
        let exp = Experiment::baseline(Scale::Quick);
        let rules = TrialRules::new(&exp);
        let mut batch = ArmBatch::new(1);
        let c1 = rules.tasks.iter().position(|t| t.name == "C1").unwrap();
        for (augm, mask) in [(0b000, 0b001), (0b001, 0b100)] {
            let trial = Trial { task: c1, augm, steps: 0, module: 0, actions: [0; 2] };
            rules.command(&mut batch, 0, &trial);
            assert_eq!(batch.arrival_mask[0], mask);
        }
    }
}
