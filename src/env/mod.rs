//! The arm and its tasks as a batched environment for learners outside cqlarm (SPEC §10): what
//! the Python face (`python/`, `cqlarm.vector.ArmVectorEnv`) steps. It adds no rule of its own:
//! the commands, the kernel, the step's end, payoff and bits are [`TrialRules`]' and
//! [`LaneKernel`]'s, the start states [`crate::arm::sampler::start_state`]'s and the sensing
//! [`crate::engine::observe`]'s, the code that training runs.
//!
//! What it adds is what an outside learner needs: the observation as one f32 row
//! ([`OBS`] values: the sensed state, the task one-hot over [`task_list`], the bits), an
//! action index per joint from outside, gymnasium's autoreset modes ([`Autoreset`]), a seed
//! and a task choice per lane, and the step split over rayon's pool in shards of lanes.
//!
//! Lane i's draws (its task when sampled, its start states, its sensor noise) come from
//! `rng::stream(seed_i, [LANE])`, where `seed_i` is the seed of its last seeded reset: a lane's
//! trajectory depends only on its seed, its task choice and its actions — not on the other
//! lanes, the number of envs, the shards or the threads.

mod frames;
mod pool;
mod rules;
mod state;

pub use frames::{Frames, FramesError};
pub use rules::row_task_and_bits;
pub use state::{EnvState, LaneState, STATE_FORMAT};

use std::f32::consts::PI;
use std::sync::Arc;

use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::arm::lanes::{ArmBatch, LaneKernel};
use crate::arm::sampler::NoFreeStart;
use crate::arm::{ArmParams, World};
use crate::engine::rollout::{Trial, TrialRules};
use crate::experiment::{Experiment, ExperimentError};
use crate::memory::OutOfMemory;
use crate::rng::uniform;
use crate::tasks::{self, Task};

/// The stream id of a lane under its seed.
const LANE: u64 = 0x0065_6e76;

/// The tasks an environment knows, in the order of the observation's one-hot: T1–T3, then
/// the twelve composites (C1, C2, C3 first, as `tasks::all_composites`).
pub fn task_list() -> Vec<Task> {
    tasks::elemental().into_iter().chain(tasks::all_composites()).collect()
}

/// Tasks in [`task_list`].
pub const TASKS: usize = 15;
/// Values in an observation row: [θ1, θ̇1, θ2, θ̇2], the task one-hot ([`TASKS`]), the bits u
/// (bit 0 first).
pub const OBS: usize = 4 + TASKS + 3;
/// The bound on the sensed angles (rad) and speeds (rad/s) in an observation: values beyond are
/// clipped, and a non-finite one reads 0. The arm never comes near them (its joints stay in
/// their ranges, within (π/4, 7π/4) and (−3π/4, 3π/4) by default, and its speeds stayed under
/// 9 rad/s over 2,048 arms × 1,000 steps of random and bang-bang actions); they make the
/// observation space bounded.
pub const ANGLE_BOUND: f32 = 2.0 * PI;
pub const SPEED_BOUND: f32 = 100.0;

/// When a finished lane starts its next trial (gymnasium's `AutoresetMode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Autoreset {
    /// On the step after the one that finished it: that step ignores the lane's action and
    /// returns its start observation, reward 0, neither terminated nor truncated.
    NextStep,
    /// In the step that finished it: the step returns the start observation, the finished
    /// trial's last observation and info go to the `final` outputs.
    SameStep,
    /// Never: a finished lane must be reset ([`VecEnv::reset`]) before it steps again.
    Disabled,
}

/// How a lane's task is chosen at each reset.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskChoice {
    /// Always this task (an index into [`task_list`]).
    Fixed(u8),
    /// Drawn from the lane's stream with these weights (one per task of [`task_list`]),
    /// kept as cumulative sums.
    Sampled(Arc<[f64]>),
}

impl TaskChoice {
    /// A sampler over [`task_list`] with `weights` (non-negative, finite, not all 0).
    pub fn sampled(weights: &[f64]) -> Result<TaskChoice, EnvError> {
        if weights.len() != TASKS {
            return Err(EnvError::Argument(format!(
                "task weights: {} values, expected {TASKS} (one per task of task_list)",
                weights.len()
            )));
        }
        if let Some(w) = weights.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
            return Err(EnvError::Argument(format!("task weights must be finite and non-negative, got {w}")));
        }
        let mut total = 0.0;
        let cumulative: Vec<f64> = weights
            .iter()
            .map(|w| {
                total += w;
                total
            })
            .collect();
        if total <= 0.0 {
            return Err(EnvError::Argument("task weights are all 0".into()));
        }
        Ok(TaskChoice::Sampled(cumulative.into()))
    }

    /// A fixed task must be one of [`task_list`]'s.
    fn check(&self) -> Result<(), EnvError> {
        match self {
            TaskChoice::Fixed(t) if *t as usize >= TASKS => {
                Err(EnvError::Argument(format!("task index {t} out of range (there are {TASKS} tasks)")))
            }
            _ => Ok(()),
        }
    }

    fn draw(&self, rng: &mut Xoshiro256PlusPlus) -> u8 {
        match self {
            TaskChoice::Fixed(t) => *t,
            TaskChoice::Sampled(cumulative) => {
                let total = cumulative[TASKS - 1];
                let x = uniform(rng) * total;
                // The first task whose cumulative weight exceeds x; a zero-weight task never.
                cumulative.iter().position(|&c| x < c).unwrap_or(TASKS - 1) as u8
            }
        }
    }
}

/// What the environment refuses: one line naming the problem.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    #[error("{0}")]
    Argument(String),
    #[error(
        "env {lane} finished its trial and the autoreset mode is DISABLED: reset it (options={{\"reset_mask\": ...}}) before stepping it"
    )]
    Finished { lane: usize },
    #[error("env {lane} has not been reset: call reset() before step()")]
    NotReset { lane: usize },
    #[error(transparent)]
    NoFreeStart(#[from] NoFreeStart),
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    #[error(transparent)]
    Memory(#[from] OutOfMemory),
}

/// The per-lane info of a step: the event code (`arm::code`), the stage (subtasks done), the
/// task (index into [`task_list`]), whether the trial succeeded, and the labels: the
/// destinations the hand entered in the step, bit k for D_{k+1} (a reward machine's events;
/// the current subtask's arrival among them, passing through another's too).
pub struct Info<'a> {
    pub event: &'a mut [u8],
    pub stage: &'a mut [u8],
    pub task: &'a mut [u8],
    pub success: &'a mut [bool],
    pub labels: &'a mut [u8],
}

impl<'a> Info<'a> {
    fn split_at(self, mid: usize) -> (Info<'a>, Info<'a>) {
        let (ea, eb) = self.event.split_at_mut(mid);
        let (sa, sb) = self.stage.split_at_mut(mid);
        let (ta, tb) = self.task.split_at_mut(mid);
        let (ua, ub) = self.success.split_at_mut(mid);
        let (la, lb) = self.labels.split_at_mut(mid);
        (Info { event: ea, stage: sa, task: ta, success: ua, labels: la }, Info { event: eb, stage: sb, task: tb, success: ub, labels: lb })
    }

    fn set(&mut self, i: usize, event: u8, trial: &Trial, success: bool, labels: u8) {
        self.event[i] = event;
        self.stage[i] = trial.augm.count_ones() as u8;
        self.task[i] = trial.task as u8;
        self.success[i] = success;
        self.labels[i] = labels;
    }
}

/// Where a step or a reset writes, every array with one entry per lane (`obs` and `final_obs`
/// [`OBS`] per lane). The `final_*` outputs are written only under [`Autoreset::SameStep`]: a
/// lane whose trial ended in the step has `final_mask` set, its last observation and info there;
/// the other lanes' `final_obs` rows are 0.
pub struct Out<'a> {
    pub obs: &'a mut [f32],
    pub reward: &'a mut [f32],
    pub terminated: &'a mut [bool],
    pub truncated: &'a mut [bool],
    pub info: Info<'a>,
    pub final_obs: &'a mut [f32],
    pub final_mask: &'a mut [bool],
    pub final_info: Info<'a>,
}

impl<'a> Out<'a> {
    fn len(&self) -> usize {
        self.reward.len()
    }

    fn check(&self, n: usize) -> Result<(), EnvError> {
        let lens = [
            self.obs.len() / OBS,
            self.reward.len(),
            self.terminated.len(),
            self.truncated.len(),
            self.final_obs.len() / OBS,
            self.final_mask.len(),
        ];
        let infos = [&self.info, &self.final_info].map(|i| [i.event.len(), i.stage.len(), i.task.len(), i.success.len()]);
        if self.obs.len() != n * OBS || self.final_obs.len() != n * OBS || lens.iter().chain(infos.iter().flatten()).any(|&l| l != n) {
            return Err(EnvError::Argument(format!("output buffers must hold {n} envs")));
        }
        Ok(())
    }

    fn split_at(self, mid: usize) -> (Out<'a>, Out<'a>) {
        let (oa, ob) = self.obs.split_at_mut(mid * OBS);
        let (ra, rb) = self.reward.split_at_mut(mid);
        let (ta, tb) = self.terminated.split_at_mut(mid);
        let (ua, ub) = self.truncated.split_at_mut(mid);
        let (ia, ib) = self.info.split_at(mid);
        let (fa, fb) = self.final_obs.split_at_mut(mid * OBS);
        let (ma, mb) = self.final_mask.split_at_mut(mid);
        let (ja, jb) = self.final_info.split_at(mid);
        (
            Out { obs: oa, reward: ra, terminated: ta, truncated: ua, info: ia, final_obs: fa, final_mask: ma, final_info: ja },
            Out { obs: ob, reward: rb, terminated: tb, truncated: ub, info: ib, final_obs: fb, final_mask: mb, final_info: jb },
        )
    }

    /// Cuts the outputs into pieces of `len` lanes (the last may be shorter).
    fn pieces(self, len: usize) -> Vec<Out<'a>> {
        let mut pieces = Vec::new();
        let mut rest = self;
        while rest.len() > len {
            let (head, tail) = rest.split_at(len);
            pieces.push(head);
            rest = tail;
        }
        pieces.push(rest);
        pieces
    }
}

/// Where a lane stands between steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Never reset.
    New,
    /// In a trial.
    Running,
    /// Its trial ended in the last step: under [`Autoreset::NextStep`] the next step resets
    /// it, under [`Autoreset::Disabled`] stepping it is an error.
    Finished,
}

/// One lane's trial, stream and task choice.
#[derive(Clone, Debug)]
struct Lane {
    trial: Trial,
    choice: TaskChoice,
    rng: Xoshiro256PlusPlus,
    status: Status,
    /// Trials started so far (which trial a frame's trail belongs to).
    trials: u64,
}

/// A run of consecutive lanes stepped together on one thread.
#[derive(Clone, Debug)]
struct Shard {
    batch: ArmBatch,
    lanes: Vec<Lane>,
}

/// The rules and constants every shard reads.
struct Rules {
    experiment: Experiment,
    trial: TrialRules,
    kernel: LaneKernel,
    arm: ArmParams,
    world: World,
    noise: f32,
    autoreset: Autoreset,
}

/// `n` arms, each in a trial of its own task, stepped in lockstep.
pub struct VecEnv {
    rules: Rules,
    shards: Vec<Shard>,
    shard_len: usize,
    len: usize,
}

/// Output arrays owned in Rust, for a caller without buffers of its own (tests, a Rust
/// learner); the Python face writes into numpy arrays instead.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Buffers {
    pub obs: Vec<f32>,
    pub reward: Vec<f32>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    pub event: Vec<u8>,
    pub stage: Vec<u8>,
    pub task: Vec<u8>,
    pub success: Vec<bool>,
    pub labels: Vec<u8>,
    pub final_obs: Vec<f32>,
    pub final_mask: Vec<bool>,
    pub final_event: Vec<u8>,
    pub final_stage: Vec<u8>,
    pub final_task: Vec<u8>,
    pub final_success: Vec<bool>,
    pub final_labels: Vec<u8>,
}

impl Buffers {
    pub fn new(n: usize) -> Buffers {
        Buffers {
            obs: vec![0.0; n * OBS],
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            event: vec![0; n],
            stage: vec![0; n],
            task: vec![0; n],
            success: vec![false; n],
            labels: vec![0; n],
            final_obs: vec![0.0; n * OBS],
            final_mask: vec![false; n],
            final_event: vec![0; n],
            final_stage: vec![0; n],
            final_task: vec![0; n],
            final_success: vec![false; n],
            final_labels: vec![0; n],
        }
    }

    pub fn out(&mut self) -> Out<'_> {
        Out {
            obs: &mut self.obs,
            reward: &mut self.reward,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            info: Info {
                event: &mut self.event,
                stage: &mut self.stage,
                task: &mut self.task,
                success: &mut self.success,
                labels: &mut self.labels,
            },
            final_obs: &mut self.final_obs,
            final_mask: &mut self.final_mask,
            final_info: Info {
                event: &mut self.final_event,
                stage: &mut self.final_stage,
                task: &mut self.final_task,
                success: &mut self.final_success,
                labels: &mut self.final_labels,
            },
        }
    }

    /// Lane i's observation row.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.obs[i * OBS..(i + 1) * OBS]
    }
}
