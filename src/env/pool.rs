//! The lanes in shards over rayon's pool: building them, resetting them and stepping them.

use rayon::prelude::*;

use super::rules::{begin, start, step_shard, write_start};
use super::*;
use crate::arm::lanes::{ArmBatch, LaneKernel};
use crate::cmac::ACTIONS;
use crate::engine::eval;
use crate::memory::{filled, OutOfMemory};
use crate::rng::stream;
use crate::simd::W16;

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
        let trial = TrialRules::new(&exp).labelled(true);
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

    pub(super) fn lane(&self, i: usize) -> &Lane {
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
