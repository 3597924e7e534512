//! Greedy evaluation and the decomposition measure (SPEC §4.3).
//!
//! The greedy success rate of a task runs the argmax module of g(task, augm) and the argmax
//! actions from a fixed set of held-out start states — the same for every seed and
//! ablation (stream `EVAL_SEED`) — with sensor noise if the experiment has it.

use serde::{Deserialize, Serialize};

use super::{observe, park, step_end, ACTION_VALUES};
use crate::arm::lanes::{ArmBatch, LaneKernel};
use crate::arm::sampler;
use crate::cmac::index::LaneEncoder;
use crate::cmac::{q_values_batch, Encoder, ACTIONS, OUT_STRIDE};
use crate::experiment::Experiment;
use crate::learner::{argmax, Learner};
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

/// Where greedy evaluation gets its Q-values: every module, joint and action for a batch of
/// observations, laid out `[state][module][joint][16]` (`cmac::q_values_batch`).
pub trait QSource {
    /// Makes `learner`'s weights the ones evaluated (a GPU uploads them).
    fn load(&mut self, learner: &Learner) -> Result<(), String>;
    fn q_values(&mut self, learner: &Learner, states: &[[f32; 4]]) -> Result<Vec<f32>, String>;
}

/// The CPU source: the SIMD CMAC path.
pub struct CpuQ {
    encoder: LaneEncoder,
}

impl CpuQ {
    pub fn new(exp: &Experiment) -> Self {
        CpuQ { encoder: Encoder::new(exp.world.theta1_range, exp.world.theta2_range).lanes() }
    }
}

impl QSource for CpuQ {
    fn load(&mut self, _: &Learner) -> Result<(), String> {
        Ok(())
    }
    fn q_values(&mut self, learner: &Learner, states: &[[f32; 4]]) -> Result<Vec<f32>, String> {
        Ok(q_values_batch(&self.encoder, &learner.q, states))
    }
}

#[cfg(feature = "gpu")]
impl QSource for crate::gpu::GpuQ {
    fn load(&mut self, learner: &Learner) -> Result<(), String> {
        self.update(&learner.q, 0..learner.q.as_slice().len());
        Ok(())
    }
    fn q_values(&mut self, _: &Learner, states: &[[f32; 4]]) -> Result<Vec<f32>, String> {
        crate::gpu::GpuQ::q_values(self, states).map_err(|e| e.to_string())
    }
}

/// Which device greedy evaluation runs its Q-values on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The SIMD CPU path (the default).
    #[default]
    Cpu,
    /// The WGSL kernel through wgpu (a build with `--features gpu` and an adapter).
    Gpu,
}

impl Backend {
    /// Whether this build can run the backend (gpu needs the `gpu` feature), so that a
    /// sweep can refuse `--backend gpu` before training rather than after.
    pub fn check(self) -> Result<(), String> {
        match self {
            Backend::Gpu if !cfg!(feature = "gpu") => {
                Err("--backend gpu: this cqlarm was built without the gpu feature (cargo build --release --features gpu)".into())
            }
            _ => Ok(()),
        }
    }
}

/// A Q-value source of `backend` for `learner` of `exp`.
pub fn source(backend: Backend, exp: &Experiment, learner: &Learner) -> Result<Box<dyn QSource>, String> {
    backend.check()?;
    match backend {
        Backend::Cpu => Ok(Box::new(CpuQ::new(exp))),
        #[cfg(feature = "gpu")]
        Backend::Gpu => {
            let encoder = Encoder::new(exp.world.theta1_range, exp.world.theta2_range).lanes();
            Ok(Box::new(crate::gpu::GpuQ::new(&encoder, &learner.q).map_err(|e| e.to_string())?))
        }
        #[cfg(not(feature = "gpu"))]
        Backend::Gpu => {
            let _ = learner;
            unreachable!("refused by Backend::check")
        }
    }
}

/// Greedy success rate of each task of the experiment, over `exp.eval_starts` held-out
/// starts, with Q-values from the CPU.
pub fn greedy_success(exp: &Experiment, learner: &Learner) -> Vec<f64> {
    greedy_success_with(exp, learner, &mut CpuQ::new(exp)).expect("the CPU source does not fail")
}

/// Greedy success rate of each task, with Q-values from `source`: every period the
/// observations of all unfinished trials are evaluated in one batch, then each arm takes
/// the argmax actions of the argmax module of g(task, augm).
pub fn greedy_success_with(exp: &Experiment, learner: &Learner, source: &mut dyn QSource) -> Result<Vec<f64>, String> {
    source.load(learner)?;
    let kernel = LaneKernel::new(&exp.arm, Some(&exp.world));
    let n = exp.eval_starts;
    let m = learner.config.modules;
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
                let active: Vec<usize> = (0..n).filter(|&k| !done[k]).collect();
                let observations: Vec<[f32; 4]> =
                    active.iter().map(|&k| observe(batch.state(k), exp.learner.sensor_noise, &mut noise[k])).collect();
                let q = source.q_values(learner, &observations)?;
                for k in (0..n).filter(|&k| done[k]) {
                    park(&mut batch, k);
                }
                for (i, &k) in active.iter().enumerate() {
                    let module = learner.greedy_module(ti, augm[k]);
                    let at = |j: usize| ((i * m + module) * 2 + j) * OUT_STRIDE;
                    let a1 = argmax(&q[at(0)..at(0) + ACTIONS]);
                    let a2 = argmax(&q[at(1)..at(1) + ACTIONS]);
                    batch.cmd1[k] = ACTION_VALUES[a1];
                    batch.cmd2[k] = ACTION_VALUES[a2];
                    batch.arrival_mask[k] = 1 << task.current(augm[k]).expect("in progress");
                }
                kernel.step(&mut batch);
                for &k in &active {
                    steps[k] += 1;
                    let o = tasks::advance(task, augm[k], step_end(batch.event[k]), steps[k]);
                    augm[k] = o.augm;
                    if o.terminated || o.truncated {
                        done[k] = true;
                        successes += o.success as usize;
                    }
                }
            }
            Ok(successes as f64 / n as f64)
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
