//! A snapshot of every lane ([`EnvState`]) and its restore, which refuses a state of other
//! rules or with counters out of range.

use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::*;
use crate::arm::{ArmParams, World};
use crate::cmac::ACTIONS;
use crate::experiment::value_differences;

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

impl VecEnv {
    /// The environment's full state (see [`EnvState`]).
    pub fn snapshot(&self) -> EnvState {
        self.try_snapshot().unwrap_or_else(|e| panic!("{e}"))
    }

    /// The full state as the JSON bytes `set_state` reads, or [`OutOfMemory`] where the
    /// state or its text does not fit (the Python face's `MemoryError`).
    pub fn state_json(&self) -> Result<Vec<u8>, OutOfMemory> {
        crate::memory::json(&format!("the state of {} envs", self.len), &self.try_snapshot()?)
    }

    /// [`VecEnv::snapshot`], its lanes reserved fallibly.
    pub fn try_snapshot(&self) -> Result<EnvState, OutOfMemory> {
        let mut lanes = Vec::new();
        lanes.try_reserve_exact(self.len).map_err(|_| OutOfMemory {
            what: format!("the state of {} envs", self.len),
            bytes: self.len as u128 * size_of::<LaneState>() as u128,
        })?;
        lanes.extend((0..self.len).map(|i| {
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
        }));
        Ok(EnvState {
            format: STATE_FORMAT,
            version: env!("CARGO_PKG_VERSION").to_string(),
            rules: self.rules(),
            autoreset: self.rules.autoreset,
            lanes,
        })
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
}
