//! A trained learner as a policy for a loop outside cqlarm (`cqlarm.Learner` in Python): a run
//! directory's learner, read with `cqlarm eval`'s validation, choosing the joint actions and
//! the Q-module for a batch of the environment's observation rows ([`env::OBS`] values).
//!
//! Its greedy choice is greedy evaluation's own ([`greedy_choice`] on Q-values from
//! [`CpuQ`]), so a loop that resets [`env::VecEnv`] lanes to the held-out starts
//! ([`env::VecEnv::reset_held_out`]) and steps them with these actions runs `cqlarm eval`'s
//! trials, step for step, and finds its successes.

use std::path::Path;

use rand_xoshiro::Xoshiro256PlusPlus;

use crate::cmac::{q_row, CpuQ, QSource, ACTIONS};
use crate::engine::encoder_of;
use crate::engine::eval::greedy_choice;
use crate::env::{self, OBS, TASKS};
use crate::experiment::Experiment;
use crate::learner::{draw, softmax_each, Learner};
use crate::rng::stream;
use crate::rundir::{OutputError, RunDir};

/// The stream id of a learner's exploration draws under the seed it is loaded with.
const EXPLORE: u64 = 0x0061_6374;

/// The rows [`Agent::act`] evaluates at a time.
const ACT_BLOCK: usize = 4096;

/// What `act` or `load` refuses: one line naming the problem.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("{0}")]
    Observation(String),
    #[error("observation row {row}: task {task} — the learner was trained on {known}")]
    Task { row: usize, task: String, known: String },
}

/// How `act` chooses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choice {
    /// The gating's argmax module and its argmax actions (greedy evaluation's policy).
    Greedy,
    /// The module drawn from the gating's soft-max g(task, u) and each joint's action from
    /// P(a) ∝ exp(β q(x, a)) (Eq. 2) at the checkpoint's β — training's draws, made afresh
    /// each call (a module is not held through a stage, as the selection rule holds it).
    SoftMax,
}

/// A run's learner at its checkpoint, ready to act.
pub struct Agent {
    experiment: Experiment,
    learner: Learner,
    cycles_done: u32,
    seed: u64,
    beta: f32,
    /// Per task of [`env::task_list`], its index among the learner's tasks.
    tasks: [Option<usize>; TASKS],
    source: CpuQ,
    rng: Xoshiro256PlusPlus,
    states: Vec<[f32; 4]>,
    q: Vec<f32>,
}

impl Agent {
    /// The learner of run directory `dir` at its checkpoint; `explore_seed` seeds the
    /// soft-max draws.
    pub fn load(dir: &Path, explore_seed: u64) -> Result<Agent, AgentError> {
        let run_dir = RunDir::open(dir);
        let manifest = run_dir.read_manifest()?;
        let experiment = manifest.experiment;
        let (run, _) = run_dir.read_checkpoint(&experiment)?;
        let beta = run.beta(&experiment);
        let known = experiment.tasks();
        let mut tasks = [None; TASKS];
        for (slot, task) in tasks.iter_mut().zip(env::task_list()) {
            *slot = known.iter().position(|t| t.stages == task.stages);
        }
        Ok(Agent {
            source: CpuQ::new(encoder_of(&experiment)),
            experiment,
            cycles_done: run.cycles_done,
            seed: manifest.seed,
            beta,
            learner: run.learner,
            tasks,
            rng: stream(explore_seed, &[EXPLORE]),
            states: Vec::new(),
            q: Vec::new(),
        })
    }

    /// The experiment the learner was trained in: an environment built from it runs the
    /// learner's arm, world, rewards, limits and noise.
    pub fn experiment(&self) -> &Experiment {
        &self.experiment
    }

    pub fn cycles_done(&self) -> u32 {
        self.cycles_done
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// β of the soft-max actions: the schedule's at the checkpoint.
    pub fn beta(&self) -> f32 {
        self.beta
    }

    /// The joint actions (`actions[2i]`, `actions[2i + 1]`) and the module (0-based) for each
    /// observation row of `obs` (rows of [`OBS`] values, as the environment writes them).
    pub fn act(&mut self, obs: &[f32], choice: Choice, actions: &mut [i64], modules: &mut [i64]) -> Result<(), AgentError> {
        if !obs.len().is_multiple_of(OBS) {
            return Err(AgentError::Observation(format!("{} observation values: not rows of {OBS}", obs.len())));
        }
        let n = obs.len() / OBS;
        assert!(actions.len() == 2 * n && modules.len() == n, "outputs for {n} rows");
        // Every row is checked before any is acted on: a refused batch draws nothing.
        for (i, row) in obs.chunks_exact(OBS).enumerate() {
            self.task_and_bits(i, row)?;
        }
        // In blocks of rows, so that the Q-values a call holds (a few MiB) do not grow with
        // the batch; each row's choice is the same in any block (its draws in row order).
        for (block, rows) in obs.chunks(ACT_BLOCK * OBS).enumerate() {
            let first = block * ACT_BLOCK;
            self.states.clear();
            self.states.extend(rows.chunks_exact(OBS).map(|row| [row[0], row[1], row[2], row[3]]));
            let Ok(()) = self.source.q_values(&self.learner.q, &self.states, &mut self.q);
            for (i, row) in rows.chunks_exact(OBS).enumerate() {
                let (task, augm) = self.task_and_bits(first + i, row)?;
                let (module, a) = match choice {
                    Choice::Greedy => greedy_choice(&self.learner, &self.q, i, task, augm),
                    Choice::SoftMax => {
                        let module = self.learner.draw_module(task, augm, &mut self.rng);
                        let m = self.learner.q.modules();
                        let p = softmax_each::<2, ACTIONS>([0, 1].map(|j| q_row(&self.q, m, i, module, j)), self.beta);
                        (module, [draw(&p[0], &mut self.rng), draw(&p[1], &mut self.rng)])
                    }
                };
                modules[first + i] = module as i64;
                actions[2 * (first + i)] = a[0] as i64;
                actions[2 * (first + i) + 1] = a[1] as i64;
            }
        }
        Ok(())
    }

    /// The learner's task index and the bits u of observation row `i`.
    fn task_and_bits(&self, i: usize, row: &[f32]) -> Result<(usize, u8), AgentError> {
        let (t, augm) = env::row_task_and_bits(row).map_err(|what| AgentError::Observation(format!("observation row {i}: {what}")))?;
        let task = self.tasks[t].ok_or_else(|| AgentError::Task {
            row: i,
            task: env::task_list()[t].name.clone(),
            known: self.experiment.tasks().iter().map(|t| t.name.as_str()).collect::<Vec<_>>().join(", "),
        })?;
        Ok((task, augm))
    }
}
