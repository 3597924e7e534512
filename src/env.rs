//! The arm and its tasks as a batched environment for learners outside cqlarm (SPEC §10): what
//! the Python face (`python/`, `cqlarm.vector.ArmVectorEnv`) steps. It adds no rule of its own:
//! the commands, the kernel, the step's end, payoff and bits are [`TrialRules`]' and
//! [`LaneKernel`]'s, the start states [`sampler::start_state`]'s and the sensing
//! [`observe`]'s, the code that training runs.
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

use std::f32::consts::PI;
use std::sync::Arc;

use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::arm::lanes::{ArmBatch, LaneKernel};
use crate::arm::sampler::{self, NoFreeStart};
use crate::arm::{code, ArmParams, World};
use crate::cmac::ACTIONS;
use crate::engine::rollout::{park, Trial, TrialRules};
use crate::engine::{eval, observe};
use crate::experiment::{value_differences, Experiment, ExperimentError};
use crate::memory::{filled, OutOfMemory};
use crate::render::{Painter, Style, StyleError, TrailPoint, View};
use crate::rng::{stream, uniform};
use crate::simd::W16;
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
/// task (index into [`task_list`]) and whether the trial succeeded.
pub struct Info<'a> {
    pub event: &'a mut [u8],
    pub stage: &'a mut [u8],
    pub task: &'a mut [u8],
    pub success: &'a mut [bool],
}

impl<'a> Info<'a> {
    fn split_at(self, mid: usize) -> (Info<'a>, Info<'a>) {
        let (ea, eb) = self.event.split_at_mut(mid);
        let (sa, sb) = self.stage.split_at_mut(mid);
        let (ta, tb) = self.task.split_at_mut(mid);
        let (ua, ub) = self.success.split_at_mut(mid);
        (Info { event: ea, stage: sa, task: ta, success: ua }, Info { event: eb, stage: sb, task: tb, success: ub })
    }

    fn set(&mut self, i: usize, event: u8, trial: &Trial, success: bool) {
        self.event[i] = event;
        self.stage[i] = trial.augm.count_ones() as u8;
        self.task[i] = trial.task as u8;
        self.success[i] = success;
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

/// The format of [`EnvState`]; a state of another format is refused.
pub const STATE_FORMAT: u32 = 2;

/// Everything an environment's future depends on besides the actions it is given: per lane,
/// the true state, the trial, the task choice, the stream and where it stands
/// ([`VecEnv::snapshot`], [`VecEnv::restore`]). Serialised as JSON, the floats of the arm's
/// state as their bits so that a state restores to the last bit.
///
/// It also records where it came from, so that it only restores into an environment that
/// runs the same rules: the experiment's parts the lanes run ([`EnvState::rules`]) and the
/// autoreset mode. (The number of envs is the number of lanes.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvState {
    /// [`STATE_FORMAT`].
    pub format: u32,
    /// The cqlarm version that wrote it.
    pub version: String,
    /// The arm, world, rewards, step limits, action set and sensor noise of the experiment
    /// the lanes ran ([`VecEnv::rules`]).
    pub rules: serde_json::Value,
    pub autoreset: Autoreset,
    pub lanes: Vec<LaneState>,
}

/// One lane's part of an [`EnvState`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LaneState {
    /// [θ1, θ̇1, θ2, θ̇2] as `f32::to_bits`.
    pub state_bits: [u32; 4],
    /// The trial: its task (an index into [`task_list`]), bits and steps so far.
    pub task: usize,
    pub augm: u8,
    pub steps: u32,
    /// The task choice: `Some(index)` for a fixed task, else the sampler's cumulative weights.
    pub fixed_task: Option<u8>,
    pub cumulative_weights: Vec<f64>,
    pub rng: Xoshiro256PlusPlus,
    pub status: Status,
    pub trials: u64,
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

impl VecEnv {
    /// `num_envs` lanes under `exp`'s arm, world, rewards, step limits, action set and sensor
    /// noise (its learner and schedule are not used), all with task `choice`, cut into shards
    /// for `threads` threads. Every lane must be reset before its first step.
    pub fn new(exp: &Experiment, num_envs: usize, choice: TaskChoice, autoreset: Autoreset, threads: usize) -> Result<VecEnv, EnvError> {
        if num_envs == 0 {
            return Err(EnvError::Argument("num_envs must be at least 1".into()));
        }
        choice.check()?;
        let mut exp = exp.clone();
        exp.composite = tasks::all_composites();
        exp.validate()?;
        let trial = TrialRules::new(&exp);
        debug_assert_eq!(trial.tasks, task_list());
        let kernel = LaneKernel::new(&exp.arm, Some(&exp.world));
        // About four shards a thread (a shard is a multiple of the widest chunk), so that the
        // pool balances lanes that finish their periods early.
        let shard_len = num_envs.div_ceil(4 * threads.max(1)).div_ceil(W16).max(1) * W16;
        let lane = Lane { trial: Trial::new(0, 0), choice, rng: stream(0, &[LANE]), status: Status::New, trials: 0 };
        // Fallibly: a number of envs the machine cannot hold is an error naming the whole
        // request (every lane's state and arm), not an abort.
        let too_many = || OutOfMemory {
            what: format!("{num_envs} envs"),
            bytes: num_envs as u128 * (size_of::<Lane>() + ArmBatch::BYTES_PER_LANE) as u128,
        };
        let mut shards = Vec::new();
        shards.try_reserve_exact(num_envs.div_ceil(shard_len)).map_err(|_| too_many())?;
        for start in (0..num_envs).step_by(shard_len) {
            let n = shard_len.min(num_envs - start);
            let batch = ArmBatch::try_new(n).map_err(|_| too_many())?;
            let lanes = filled("", n, lane.clone()).map_err(|_| too_many())?;
            shards.push(Shard { batch, lanes });
        }
        let rules = Rules {
            experiment: exp.clone(),
            trial,
            kernel,
            arm: exp.arm.clone(),
            world: exp.world.clone(),
            noise: exp.learner.sensor_noise,
            autoreset,
        };
        Ok(VecEnv { rules, shards, shard_len, len: num_envs })
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn autoreset(&self) -> Autoreset {
        self.rules.autoreset
    }

    /// The experiment whose arm, world, rewards, step limits, actions and sensor noise the
    /// lanes run (its composites the twelve of [`task_list`]).
    pub fn experiment(&self) -> &Experiment {
        &self.rules.experiment
    }

    /// The action set of each joint (rad): action index k commands `actions()[k]`.
    pub fn actions(&self) -> [f32; ACTIONS] {
        self.rules.trial.actions()
    }

    fn lane(&self, i: usize) -> &Lane {
        &self.shards[i / self.shard_len].lanes[i % self.shard_len]
    }

    /// The true state [θ1, θ̇1, θ2, θ̇2] of lane `i` (not the sensed one).
    pub fn state(&self, i: usize) -> [f32; 4] {
        self.shards[i / self.shard_len].batch.state(i % self.shard_len)
    }

    /// The augmenting bits of lane `i`'s trial.
    pub fn augm(&self, i: usize) -> u8 {
        self.lane(i).trial.augm
    }

    /// Sets the task choice of the lanes in `mask` (all when `None`); it applies from their
    /// next reset.
    pub fn set_task(&mut self, mask: Option<&[bool]>, choice: impl Fn(usize) -> TaskChoice) -> Result<(), EnvError> {
        self.check_mask(mask)?;
        for i in 0..self.len {
            if mask.is_none_or(|m| m[i]) {
                let c = choice(i);
                c.check()?;
                self.shards[i / self.shard_len].lanes[i % self.shard_len].choice = c;
            }
        }
        Ok(())
    }

    /// The environment's full state (see [`EnvState`]).
    pub fn snapshot(&self) -> EnvState {
        let lanes = (0..self.len)
            .map(|i| {
                let lane = self.lane(i);
                let (fixed_task, cumulative_weights) = match &lane.choice {
                    TaskChoice::Fixed(t) => (Some(*t), Vec::new()),
                    TaskChoice::Sampled(c) => (None, c.to_vec()),
                };
                LaneState {
                    state_bits: self.state(i).map(f32::to_bits),
                    task: lane.trial.task,
                    augm: lane.trial.augm,
                    steps: lane.trial.steps,
                    fixed_task,
                    cumulative_weights,
                    rng: lane.rng.clone(),
                    status: lane.status,
                    trials: lane.trials,
                }
            })
            .collect();
        EnvState {
            format: STATE_FORMAT,
            version: env!("CARGO_PKG_VERSION").to_string(),
            rules: self.rules(),
            autoreset: self.rules.autoreset,
            lanes,
        }
    }

    /// What of the experiment the lanes run, as a state records it: the arm, the world, the
    /// rewards, the step limits, the action set and the sensor noise (its floats as the short
    /// decimals files show).
    pub fn rules(&self) -> serde_json::Value {
        #[derive(Serialize)]
        struct Parts<'a> {
            arm: &'a ArmParams,
            world: &'a World,
            rewards: &'a tasks::Rewards,
            step_limits: &'a tasks::StepLimits,
            actions: &'a [f32; ACTIONS],
            sensor_noise: f32,
        }
        let e = &self.rules.experiment;
        let parts = Parts {
            arm: &e.arm,
            world: &e.world,
            rewards: &e.rewards,
            step_limits: &e.step_limits,
            actions: &e.actions,
            sensor_noise: e.learner.sensor_noise,
        };
        // Through text, so that an f32 reads back as the decimal it was written as.
        serde_json::from_str(&serde_json::to_string(&parts).expect("serialisable")).expect("JSON parses back")
    }

    /// Puts every lane in the state `state` recorded: from here the environment runs as the
    /// one that recorded it, under the same actions. Refuses in one line, changing nothing, a
    /// state of another format or version, of another experiment (naming a field that
    /// differs), autoreset mode or number of envs, and a lane whose task, bits or task choice
    /// are not the environment's, whose steps pass its task's step limit, whose trial count
    /// disagrees with its status or cannot grow, or whose random stream is all zeros (a
    /// xoshiro stream that stays zero for ever).
    pub fn restore(&mut self, state: &EnvState) -> Result<(), EnvError> {
        let bad = |why: String| Err(EnvError::Argument(why));
        let version = env!("CARGO_PKG_VERSION");
        if state.format != STATE_FORMAT || state.version != version {
            return bad(format!(
                "a state of format {} from cqlarm {}: this environment reads format {STATE_FORMAT} of cqlarm {version}",
                state.format, state.version
            ));
        }
        if let Some((field, theirs, ours)) = value_differences(&state.rules, &self.rules()).into_iter().next() {
            return bad(format!("a state of another experiment: its {field} is {theirs}, this environment's {ours}"));
        }
        if state.autoreset != self.rules.autoreset {
            return bad(format!("a state of autoreset mode {:?}, for an environment of mode {:?}", state.autoreset, self.rules.autoreset));
        }
        if state.lanes.len() != self.len {
            return bad(format!("a state of {} envs, for {} envs", state.lanes.len(), self.len));
        }
        let zero_stream: Xoshiro256PlusPlus = serde_json::from_str(r#"{"s":[0,0,0,0]}"#).expect("a xoshiro state");
        for (i, l) in state.lanes.iter().enumerate() {
            let limit = self.rules.trial.tasks.get(l.task).map(|t| self.rules.experiment.step_limits.of(t));
            if limit.is_some_and(|limit| l.steps > limit) {
                return bad(format!("env {i} of the state: {} steps, past its task's step limit of {}", l.steps, limit.unwrap_or(0)));
            }
            if (l.status == Status::New) != (l.trials == 0) || l.trials == u64::MAX {
                return bad(format!("env {i} of the state: {} trials started does not fit its status {:?}", l.trials, l.status));
            }
            if l.rng == zero_stream {
                return bad(format!("env {i} of the state: its random stream is all zeros (it would never change)"));
            }
        }
        for (i, l) in state.lanes.iter().enumerate() {
            let weights_ok = l.cumulative_weights.len() == TASKS
                && l.cumulative_weights.windows(2).all(|w| w[0] <= w[1])
                && l.cumulative_weights.iter().all(|w| w.is_finite())
                && l.cumulative_weights[TASKS - 1] > 0.0;
            let choice_ok = match l.fixed_task {
                Some(t) => (t as usize) < TASKS && l.cumulative_weights.is_empty(),
                None => weights_ok,
            };
            let stages = self.rules.trial.tasks.get(l.task).map(|t| t.stages.len());
            if !choice_ok || stages.is_none() || l.augm >= 1 << stages.unwrap_or(0) {
                return bad(format!("env {i} of the state: its task, bits or task choice are not this environment's"));
            }
        }
        let len = self.shard_len;
        for (i, l) in state.lanes.iter().enumerate() {
            let shard = &mut self.shards[i / len];
            shard.batch.set_state(i % len, l.state_bits.map(f32::from_bits));
            let lane = &mut shard.lanes[i % len];
            lane.trial = Trial { task: l.task, augm: l.augm, steps: l.steps, module: 0, actions: [0; 2] };
            lane.choice = match l.fixed_task {
                Some(t) => TaskChoice::Fixed(t),
                None => TaskChoice::Sampled(l.cumulative_weights.clone().into()),
            };
            lane.rng = l.rng.clone();
            lane.status = l.status;
            lane.trials = l.trials;
        }
        Ok(())
    }

    fn check_mask(&self, mask: Option<&[bool]>) -> Result<(), EnvError> {
        match mask {
            Some(m) if m.len() != self.len => Err(EnvError::Argument(format!("reset_mask has {} entries for {} envs", m.len(), self.len))),
            _ => Ok(()),
        }
    }

    /// Starts a new trial on every lane in `mask` (all when `None`): lane i is seeded with
    /// `seeds[i]` when `seeds` is given (otherwise its stream goes on), draws its task and its
    /// start state, and senses it. Writes their observations and infos into `out` (reward 0,
    /// neither terminated nor truncated); the other lanes' entries are left as they are.
    pub fn reset(&mut self, seeds: Option<&[u64]>, mask: Option<&[bool]>, out: Out<'_>) -> Result<(), EnvError> {
        if let Some(s) = seeds {
            if s.len() != self.len {
                return Err(EnvError::Argument(format!("{} seeds for {} envs", s.len(), self.len)));
            }
        }
        self.reset_each(mask, out, |rules, lane, batch, i, k| {
            if let Some(s) = seeds {
                lane.rng = stream(s[i], &[LANE]);
            }
            start(rules, lane, batch, k)
        })
    }

    /// Starts a new trial on every lane in `mask` (all when `None`) from `cqlarm eval`'s
    /// held-out starts: lane i draws its task (a fixed task: no draw), then takes that task's
    /// held-out start `first + i` and its sensor-noise stream from there on
    /// ([`eval::held_out_start`], [`eval::held_out_noise`]). A learner's greedy actions on
    /// these trials are the trials of its greedy evaluation, step for step.
    pub fn reset_held_out(&mut self, first: usize, mask: Option<&[bool]>, out: Out<'_>) -> Result<(), EnvError> {
        if first.checked_add(self.len).is_none() {
            return Err(EnvError::Argument(format!("held-out start {first} for {} envs is out of range", self.len)));
        }
        self.reset_each(mask, out, |rules, lane, batch, i, k| {
            let t = lane.choice.draw(&mut lane.rng) as usize;
            let task = &rules.trial.tasks[t];
            let z = eval::held_out_start(&rules.experiment, task.stages[0], first + i)?;
            lane.rng = eval::held_out_noise(task, first + i);
            Ok(begin(rules, lane, batch, k, t, z))
        })
    }

    /// Starts the trial of every lane `i` in `mask` (all when `None`) with `start(rules, lane,
    /// its shard's batch, i, its index k there)`, which returns its observation, and writes the
    /// reset's outputs; checks the outputs and the mask first.
    fn reset_each(
        &mut self,
        mask: Option<&[bool]>,
        mut out: Out<'_>,
        mut start: impl FnMut(&Rules, &mut Lane, &mut ArmBatch, usize, usize) -> Result<[f32; OBS], EnvError>,
    ) -> Result<(), EnvError> {
        out.check(self.len)?;
        self.check_mask(mask)?;
        let len = self.shard_len;
        for i in 0..self.len {
            if mask.is_some_and(|m| !m[i]) {
                continue;
            }
            let shard = &mut self.shards[i / len];
            let lane = &mut shard.lanes[i % len];
            let obs = start(&self.rules, lane, &mut shard.batch, i, i % len)?;
            write_start(&mut out, i, &obs, &lane.trial);
        }
        Ok(())
    }

    /// One control period of every lane with `actions[2i]`, `actions[2i+1]` the action indices
    /// of lane i's joints, written into `out` (see [`Autoreset`] for a lane that had finished).
    /// Checks every lane first: on an error nothing has moved.
    pub fn step(&mut self, actions: &[i64], out: Out<'_>) -> Result<(), EnvError> {
        out.check(self.len)?;
        if actions.len() != 2 * self.len {
            return Err(EnvError::Argument(format!("{} action values for {} envs (2 a env)", actions.len(), self.len)));
        }
        if let Some(k) = actions.iter().position(|&a| !(0..ACTIONS as i64).contains(&a)) {
            return Err(EnvError::Argument(format!("env {}: action {} out of range 0..{ACTIONS}", k / 2, actions[k])));
        }
        for (i, lane) in self.shards.iter().flat_map(|s| &s.lanes).enumerate() {
            match lane.status {
                Status::New => return Err(EnvError::NotReset { lane: i }),
                Status::Finished if self.rules.autoreset == Autoreset::Disabled => return Err(EnvError::Finished { lane: i }),
                _ => {}
            }
        }
        let rules = &self.rules;
        let len = self.shard_len;
        let pieces = out.pieces(len);
        if self.shards.len() == 1 {
            let out = pieces.into_iter().next().expect("one piece a shard");
            return step_shard(rules, &mut self.shards[0], actions, out);
        }
        let work = self.shards.par_iter_mut().zip(pieces).zip(actions.par_chunks(2 * len));
        work.map(|((shard, out), actions)| step_shard(rules, shard, actions, out)).collect::<Result<(), EnvError>>()
    }
}

/// What [`Frames::new`] refuses: a style out of range, or trails the machine cannot hold.
#[derive(Debug, thiserror::Error)]
pub enum FramesError {
    #[error(transparent)]
    Style(#[from] StyleError),
    #[error(transparent)]
    Memory(#[from] OutOfMemory),
}

/// Frames of the lanes (`render_mode="rgb_array"`): the arm, the world, the trial's current
/// destination ringed, its task and stage, and the end effector's trail over the frames
/// rendered since the trial began (a learner outside cqlarm has no module to colour).
pub struct Frames {
    painter: Painter,
    /// Per lane: the trial (its count) the trail belongs to, and the trail.
    trails: Vec<(u64, Vec<TrailPoint>)>,
}

impl Frames {
    pub fn new(env: &VecEnv, style: Style) -> Result<Frames, FramesError> {
        let trails = filled(&format!("the frame trails of {} envs", env.len()), env.len(), (0, Vec::new()))?;
        Ok(Frames { painter: Painter::new(&env.rules.arm, &env.rules.world, style)?, trails })
    }

    /// The frames' width and height, pixels.
    pub fn size(&self) -> [u32; 2] {
        self.painter.style().size
    }

    /// Lane `i`'s frame now, as `height × width × 3` RGB bytes written into `out`; the
    /// end effector joins lane i's trail.
    pub fn rgb(&mut self, env: &VecEnv, i: usize, out: &mut [u8]) {
        let lane = env.lane(i);
        let z = env.state(i);
        let task = &env.rules.trial.tasks[lane.trial.task];
        let (count, trail) = &mut self.trails[i];
        if *count != lane.trials {
            *count = lane.trials;
            trail.clear();
        }
        let hand = crate::arm::world::forward_kinematics(&env.rules.arm, z[0] as f64, z[2] as f64).1;
        if trail.last().is_none_or(|p| p.0 != hand) {
            trail.push((hand, None));
        }
        let lines = match lane.status {
            Status::New => vec!["not reset".to_string()],
            _ => vec![
                format!("{}  stage {}/{}", task.name, task.stage(lane.trial.augm).min(task.stages.len() - 1) + 1, task.stages.len()),
                format!("step {}", lane.trial.steps),
            ],
        };
        let footer = [format!("env {i}")];
        let target = if lane.status == Status::Running { task.current(lane.trial.augm).map(usize::from) } else { None };
        let view = View { state: z, target, module: None, trail, lines: &lines, footer: &footer };
        let mut frame = self.painter.blank();
        self.painter.draw(&view, &mut frame);
        frame.write_rgb(out);
    }
}

/// Starts lane `lane`'s next trial: its task drawn, its start state in `batch` lane `k`;
/// returns its observation.
fn start(rules: &Rules, lane: &mut Lane, batch: &mut ArmBatch, k: usize) -> Result<[f32; OBS], EnvError> {
    let task = lane.choice.draw(&mut lane.rng) as usize;
    let first = rules.trial.tasks[task].stages[0];
    let z = sampler::start_state(&mut lane.rng, &rules.arm, &rules.world, first)?;
    Ok(begin(rules, lane, batch, k, task, z))
}

/// Starts a trial of task `task` on `lane` at state `z` (in `batch` lane `k`); returns its
/// observation.
fn begin(rules: &Rules, lane: &mut Lane, batch: &mut ArmBatch, k: usize, task: usize, z: [f64; 4]) -> [f32; OBS] {
    batch.set_state(k, z.map(|v| v as f32));
    lane.trial = Trial::new(task, 0);
    lane.status = Status::Running;
    lane.trials += 1;
    observation(rules, lane, batch.state(k))
}

/// A reset's outputs for lane `i`: its start observation, reward 0, neither terminated nor
/// truncated, no event.
fn write_start(out: &mut Out<'_>, i: usize, obs: &[f32; OBS], trial: &Trial) {
    out.obs[i * OBS..(i + 1) * OBS].copy_from_slice(obs);
    out.reward[i] = 0.0;
    out.terminated[i] = false;
    out.truncated[i] = false;
    out.info.set(i, code::NONE, trial, false);
}

/// The observation row of `lane` at true state `z`: sensed (its noise drawn from the lane's
/// stream), bounded, then the task one-hot and the bits.
fn observation(rules: &Rules, lane: &mut Lane, z: [f32; 4]) -> [f32; OBS] {
    let x = observe(z, rules.noise, &mut lane.rng);
    let mut row = [0.0; OBS];
    for (j, v) in x.into_iter().enumerate() {
        let bound = if j % 2 == 0 { ANGLE_BOUND } else { SPEED_BOUND };
        row[j] = if v.is_finite() { v.clamp(-bound, bound) } else { 0.0 };
    }
    row[4 + lane.trial.task] = 1.0;
    for b in 0..3 {
        row[4 + TASKS + b] = f32::from((lane.trial.augm >> b) & 1);
    }
    row
}

/// The task (its index in [`task_list`]) and the bits u of an observation row as
/// [`VecEnv`] writes it; refuses a row whose one-hot is not a single 1 among 0s, whose bits
/// are not 0 or 1, or whose sensed values are not finite (naming what is wrong).
pub fn row_task_and_bits(row: &[f32]) -> Result<(usize, u8), &'static str> {
    if row.len() != OBS {
        return Err("not a row of OBS values");
    }
    let one_hot = &row[4..4 + TASKS];
    if one_hot.iter().any(|&v| v != 0.0 && v != 1.0) || one_hot.iter().filter(|&&v| v == 1.0).count() != 1 {
        return Err("the task one-hot is not a single 1 among 0s");
    }
    let task = one_hot.iter().position(|&v| v == 1.0).expect("one 1");
    let bits = &row[4 + TASKS..];
    if bits.iter().any(|&v| v != 0.0 && v != 1.0) {
        return Err("the bits u are not 0 or 1");
    }
    if row[..4].iter().any(|v| !v.is_finite()) {
        return Err("a sensed value is not finite");
    }
    Ok((task, bits.iter().enumerate().fold(0u8, |u, (b, &v)| u | (u8::from(v == 1.0) << b))))
}

/// One period of a shard's lanes: command (or park) every lane, the kernel, then each lane's
/// step, outputs and autoreset.
fn step_shard(rules: &Rules, shard: &mut Shard, actions: &[i64], mut out: Out<'_>) -> Result<(), EnvError> {
    let Shard { batch, lanes } = shard;
    // A finished lane under NEXT_STEP restarts now and does not move: it is parked for the
    // period and its start state put back after.
    let mut restarts: Vec<(usize, [f32; 4])> = Vec::new();
    for (k, lane) in lanes.iter_mut().enumerate() {
        if lane.status == Status::Finished {
            let obs = start(rules, lane, batch, k)?;
            out.obs[k * OBS..(k + 1) * OBS].copy_from_slice(&obs);
            restarts.push((k, batch.state(k)));
            park(batch, k);
        } else {
            lane.trial.actions = [actions[2 * k] as usize, actions[2 * k + 1] as usize];
            rules.trial.command(batch, k, &lane.trial);
        }
    }
    rules.kernel.step(batch);
    let mut restarted = restarts.iter().peekable();
    for (k, lane) in lanes.iter_mut().enumerate() {
        if let Some(&(_, z)) = restarted.next_if(|(r, _)| *r == k) {
            batch.set_state(k, z);
            out.reward[k] = 0.0;
            out.terminated[k] = false;
            out.truncated[k] = false;
            out.info.set(k, code::NONE, &lane.trial, false);
            continue;
        }
        let step = rules.trial.step(batch, k, &mut lane.trial);
        lane.trial.augm = step.outcome.augm;
        let obs = observation(rules, lane, batch.state(k));
        out.reward[k] = step.reward;
        out.terminated[k] = step.outcome.terminated;
        out.truncated[k] = step.outcome.truncated;
        let event = batch.event[k];
        let ends = step.outcome.ends_trial();
        match rules.autoreset {
            Autoreset::SameStep => {
                let row = k * OBS..(k + 1) * OBS;
                out.final_mask[k] = ends;
                if ends {
                    out.final_obs[row.clone()].copy_from_slice(&obs);
                    out.final_info.set(k, event, &lane.trial, step.outcome.success);
                    let obs = start(rules, lane, batch, k)?;
                    out.obs[row].copy_from_slice(&obs);
                    out.info.set(k, code::NONE, &lane.trial, false);
                } else {
                    out.final_obs[row].fill(0.0);
                    out.obs[k * OBS..(k + 1) * OBS].copy_from_slice(&obs);
                    out.info.set(k, event, &lane.trial, false);
                }
            }
            _ => {
                out.obs[k * OBS..(k + 1) * OBS].copy_from_slice(&obs);
                out.info.set(k, event, &lane.trial, step.outcome.success);
                if ends {
                    lane.status = Status::Finished;
                }
            }
        }
    }
    Ok(())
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
    pub final_obs: Vec<f32>,
    pub final_mask: Vec<bool>,
    pub final_event: Vec<u8>,
    pub final_stage: Vec<u8>,
    pub final_task: Vec<u8>,
    pub final_success: Vec<bool>,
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
            final_obs: vec![0.0; n * OBS],
            final_mask: vec![false; n],
            final_event: vec![0; n],
            final_stage: vec![0; n],
            final_task: vec![0; n],
            final_success: vec![false; n],
        }
    }

    pub fn out(&mut self) -> Out<'_> {
        Out {
            obs: &mut self.obs,
            reward: &mut self.reward,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            info: Info { event: &mut self.event, stage: &mut self.stage, task: &mut self.task, success: &mut self.success },
            final_obs: &mut self.final_obs,
            final_mask: &mut self.final_mask,
            final_info: Info {
                event: &mut self.final_event,
                stage: &mut self.final_stage,
                task: &mut self.final_task,
                success: &mut self.final_success,
            },
        }
    }

    /// Lane i's observation row.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.obs[i * OBS..(i + 1) * OBS]
    }
}
