//! Greedy evaluation and the decomposition measure (SPEC §4.3).
//!
//! The greedy success rate of a task runs the argmax module of g(task, augm) and the argmax
//! actions from a fixed set of held-out start states — the same for every seed and
//! ablation (stream `EVAL_SEED`) — with sensor noise if the experiment has it.

use serde::{Deserialize, Serialize};

use super::{observe, park, step_end, ACTION_VALUES};
use crate::arm::lanes::{ArmBatch, LaneKernel};
use crate::arm::sampler;
use crate::cmac::Encoder;
use crate::experiment::Experiment;
use crate::learner::Learner;
use crate::rng::stream;
use crate::tasks::{self, Task};

/// Master seed of the held-out start states and the evaluation's sensor noise.
pub const EVAL_SEED: u64 = 0x5EED_E7A1_0000_0001;

/// A stable id of a task's stage sequence, for evaluation streams.
fn task_code(task: &Task) -> u64 {
    task.stages.iter().fold(1u64, |c, &s| c * 4 + s as u64)
}

/// Held-out start state k of trials whose first destination is `first`.
pub fn held_out_start(exp: &Experiment, first: u8, k: usize) -> [f64; 4] {
    sampler::start_state(&mut stream(EVAL_SEED, &[first as u64, k as u64]), &exp.arm, &exp.world, first)
}

/// Greedy success rate of each task of the experiment, over `exp.eval_starts` held-out starts.
pub fn greedy_success(exp: &Experiment, learner: &Learner) -> Vec<f64> {
    let kernel = LaneKernel::new(&exp.arm, Some(&exp.world));
    let encoder = Encoder::new(exp.world.theta1_range, exp.world.theta2_range).lanes();
    let n = exp.eval_starts;
    exp.tasks()
        .iter()
        .enumerate()
        .map(|(ti, task)| {
            let mut batch = ArmBatch::new(n);
            let mut noise: Vec<_> = (0..n).map(|k| stream(EVAL_SEED, &[1000 + task_code(task), k as u64])).collect();
            let mut augm = vec![0u8; n];
            let mut steps = vec![0u32; n];
            let mut done = vec![false; n];
            let mut successes = 0usize;
            for k in 0..n {
                batch.set_state(k, held_out_start(exp, task.stages[0], k).map(|v| v as f32));
            }
            while done.iter().any(|d| !d) {
                for k in 0..n {
                    if done[k] {
                        park(&mut batch, k);
                        continue;
                    }
                    let x = observe(batch.state(k), exp.learner.sensor_noise, &mut noise[k]);
                    let cells = encoder.cells_one(x);
                    let module = learner.greedy_module(ti, augm[k]);
                    let [a1, a2] = learner.greedy_actions(module, &cells);
                    batch.cmd1[k] = ACTION_VALUES[a1];
                    batch.cmd2[k] = ACTION_VALUES[a2];
                    batch.arrival_mask[k] = 1 << task.current(augm[k]).expect("in progress");
                }
                kernel.step(&mut batch);
                for k in 0..n {
                    if done[k] {
                        continue;
                    }
                    steps[k] += 1;
                    let o = tasks::advance(task, augm[k], step_end(batch.event[k]), steps[k]);
                    augm[k] = o.augm;
                    if o.terminated || o.truncated {
                        done[k] = true;
                        successes += o.success as usize;
                    }
                }
            }
            successes as f64 / n as f64
        })
        .collect()
}

/// The decomposition a learner has found (SPEC §4.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decomposition {
    /// m(T_i) = argmax g(T_i, 0), 1-based, per elemental task.
    pub module_of: Vec<usize>,
    /// Whether the m(T_i) are distinct.
    pub distinct: bool,
    /// Per composite task: argmax g(C, u_k) equals m(T of stage k) at every stage, and the
    /// m(T_i) are distinct.
    pub decomposed: Vec<bool>,
}

pub fn decomposition(exp: &Experiment, learner: &Learner) -> Decomposition {
    let module_of: Vec<usize> = (0..exp.elemental.len()).map(|i| learner.greedy_module(i, 0)).collect();
    let mut sorted = module_of.clone();
    sorted.sort_unstable();
    sorted.dedup();
    let distinct = sorted.len() == module_of.len();
    let elemental_index = |dest: u8| exp.elemental.iter().position(|t| t.stages == [dest]).expect("an elemental task per destination");
    let decomposed = exp
        .composite
        .iter()
        .enumerate()
        .map(|(ci, task)| {
            let ti = exp.elemental.len() + ci;
            distinct
                && task
                    .stages
                    .iter()
                    .zip(task.stage_augms())
                    .all(|(&dest, u)| learner.greedy_module(ti, u) == module_of[elemental_index(dest)])
        })
        .collect();
    Decomposition { module_of: module_of.iter().map(|m| m + 1).collect(), distinct, decomposed }
}
