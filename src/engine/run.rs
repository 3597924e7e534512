//! A learner's run: its learner, its streams and its place in the schedule (the cycles, the
//! trials of the current one, β), its metrics at each cycle's end, and its state at a
//! boundary for checkpoints (SPEC §4.2, §5).

use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::floats;
use super::metrics::CycleMetrics;
use super::EngineError;
use crate::cmac::QTable;
use crate::experiment::Experiment;
use crate::learner::{Learner, Phase, DIVERGENCE_BOUND};
use crate::rng::{stream, uniform};
use crate::tasks::AUGM_STATES;

/// Stream ids under a learner's seed.
const TASK_ORDER: u64 = 1;
const ARM: u64 = 2;
const WEIGHTS: u64 = 3;

/// The stream that draws learner `seed`'s initial Q weights (a checkpoint stores only the
/// weights that have changed since).
pub fn weight_stream(seed: u64) -> Xoshiro256PlusPlus {
    stream(seed, &[WEIGHTS])
}

/// One learner's training: its learner, its arms' streams and its place in the schedule.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    pub seed: u64,
    pub learner: Learner,
    order_rng: Xoshiro256PlusPlus,
    /// Each arm's stream: start states, sensor noise, module and action draws.
    pub(super) arm_rngs: Vec<Xoshiro256PlusPlus>,
    /// Cycles completed.
    pub cycles_done: u32,
    /// Agent steps over all cycles.
    pub agent_steps: u64,
    /// The cycle at whose end the Q weights were found diverged (beyond
    /// `learner::DIVERGENCE_BOUND` or not finite): training stopped there.
    pub stopped_at: Option<u32>,
    /// The current cycle's tasks, in order, and how many have started.
    pub(super) queue: Vec<u8>,
    pub(super) started: usize,
    pub(super) counts: CycleMetrics,
    /// The cycle's arrivals so far per (task, augm), `task * AUGM_STATES + augm`.
    pub(super) arrivals: Vec<u32>,
}

impl Run {
    /// A learner at the start of training: random Q weights from its seed's weight stream.
    pub fn new(exp: &Experiment, seed: u64) -> Self {
        let learner = Learner::new(exp.learner.clone(), &exp.tasks(), &mut weight_stream(seed));
        Self {
            seed,
            learner,
            order_rng: stream(seed, &[TASK_ORDER]),
            arm_rngs: (0..exp.schedule.arms).map(|a| stream(seed, &[ARM, a as u64])).collect(),
            cycles_done: 0,
            agent_steps: 0,
            stopped_at: None,
            queue: Vec::new(),
            started: 0,
            counts: CycleMetrics::default(),
            arrivals: vec![0; exp.tasks().len() * AUGM_STATES],
        }
    }

    /// β for a trial started now: geometric from β_start to β_end over phase 1's trials,
    /// β_end in phase 2.
    pub fn beta(&self, exp: &Experiment) -> f32 {
        let s = &exp.schedule;
        let c = &exp.learner;
        if s.phase(self.cycles_done) == Phase::Two || s.cycles_elemental == 0 {
            return c.beta_end;
        }
        let total = (s.cycles_elemental as f64) * s.trials_per_cycle as f64;
        let done = (self.cycles_done as f64) * s.trials_per_cycle as f64 + self.started as f64;
        (c.beta_start as f64 * (c.beta_end as f64 / c.beta_start as f64).powf(done / total)) as f32
    }

    /// Lays out the next cycle: its tasks in random order, each equally often (±1).
    pub(super) fn begin_cycle(&mut self, exp: &Experiment) {
        let phase = exp.schedule.phase(self.cycles_done);
        let tasks: Vec<usize> = exp.tasks_in(phase).collect();
        let n = exp.schedule.trials_per_cycle as usize;
        debug_assert!(n > 0, "a validated schedule has trials in every cycle");
        let mut queue: Vec<u8> = (0..n).map(|k| tasks[k % tasks.len()] as u8).collect();
        // Fisher–Yates.
        for i in (1..n).rev() {
            let j = ((uniform(&mut self.order_rng) * (i + 1) as f64) as usize).min(i);
            queue.swap(i, j);
        }
        self.queue = queue;
        self.started = 0;
        let ntasks = exp.tasks().len();
        self.counts = CycleMetrics {
            cycle: self.cycles_done + 1,
            phase: if phase == Phase::One { 1 } else { 2 },
            task_trials: vec![0; ntasks],
            task_successes: vec![0; ntasks],
            ..CycleMetrics::default()
        };
    }

    pub(super) fn end_cycle(&mut self, exp: &Experiment) -> CycleMetrics {
        self.queue.clear();
        self.started = 0;
        let mut m = std::mem::take(&mut self.counts);
        m.max_abs_weight = self.learner.q.max_abs();
        // In the metrics' column order (`metrics::gating_columns`, `bias_columns`,
        // `arrival_columns`): the gating rows.
        let tasks = exp.tasks();
        for (ti, _, u) in exp.gating_rows() {
            let arrivals = &mut self.arrivals[ti * AUGM_STATES + u as usize];
            m.arrivals.push(std::mem::take(arrivals));
            m.gating.extend_from_slice(self.learner.gating_outputs(ti, u));
            if tasks[ti].is_composite() && self.learner.gated() {
                m.bias.extend_from_slice(&self.learner.bias(ti, u));
            }
        }
        self.cycles_done += 1;
        // Diverged weights only grow: the learner stops here, the others go on.
        if !(m.max_abs_weight as f64).is_finite() || m.max_abs_weight as f64 > DIVERGENCE_BOUND {
            self.stopped_at = Some(m.cycle);
        }
        m
    }

    /// Whether the run is over: every cycle done, or stopped by divergence.
    pub fn finished(&self, exp: &Experiment) -> bool {
        self.cycles_done >= exp.schedule.cycles() || self.stopped_at.is_some()
    }

    /// Whether a cycle has begun and not yet ended.
    pub(super) fn in_cycle(&self) -> bool {
        !self.queue.is_empty()
    }

    /// Whether every trial of the current cycle has started (the cycle ends when the last
    /// one does).
    pub(super) fn cycle_over(&self) -> bool {
        self.started >= self.queue.len()
    }

    /// Whether the current cycle is over, with `active` of its arms still in a trial.
    pub(super) fn cycle_ended(&self, active: u32) -> bool {
        self.in_cycle() && self.cycle_over() && active == 0
    }
}

/// Everything of a [`Run`] at a cycle boundary except its Q weights (checkpoints).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    pub seed: u64,
    pub cycles_done: u32,
    pub agent_steps: u64,
    #[serde(with = "floats::vec")]
    pub gating: Vec<f32>,
    #[serde(with = "floats::pairs")]
    pub bias: Vec<[f32; 2]>,
    order_rng: Xoshiro256PlusPlus,
    arm_rngs: Vec<Xoshiro256PlusPlus>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped_at: Option<u32>,
}

impl Run {
    /// The state to checkpoint; only meaningful between cycles (no trial in progress).
    pub fn state(&self) -> RunState {
        RunState {
            seed: self.seed,
            cycles_done: self.cycles_done,
            agent_steps: self.agent_steps,
            gating: self.learner.gating.clone(),
            bias: self.learner.bias.clone(),
            order_rng: self.order_rng.clone(),
            arm_rngs: self.arm_rngs.clone(),
            stopped_at: self.stopped_at,
        }
    }

    /// A run continued from a checkpoint's state and Q weights.
    pub fn restore(exp: &Experiment, state: RunState, q: QTable) -> Result<Run, EngineError> {
        if q.modules() != exp.modules() {
            return Err(EngineError::Mismatch(format!("{} modules, the experiment has {}", q.modules(), exp.modules())));
        }
        let mut learner = Learner::with_table(exp.learner.clone(), &exp.tasks(), q);
        for (what, got, want) in [
            ("gating entries", state.gating.len(), learner.gating.len()),
            ("bias entries", state.bias.len(), learner.bias.len()),
            ("arms", state.arm_rngs.len(), exp.schedule.arms),
        ] {
            if got != want {
                return Err(EngineError::Mismatch(format!("{got} {what}, the experiment has {want}")));
            }
        }
        if state.cycles_done > exp.schedule.cycles() {
            return Err(EngineError::Mismatch(format!("{} cycles done of {}", state.cycles_done, exp.schedule.cycles())));
        }
        learner.gating = state.gating;
        learner.bias = state.bias;
        Ok(Run {
            seed: state.seed,
            learner,
            order_rng: state.order_rng,
            arm_rngs: state.arm_rngs,
            cycles_done: state.cycles_done,
            agent_steps: state.agent_steps,
            stopped_at: state.stopped_at,
            queue: Vec::new(),
            started: 0,
            counts: CycleMetrics::default(),
            arrivals: vec![0; exp.tasks().len() * AUGM_STATES],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Scale;

    #[test]
    fn beta_rises_geometrically_over_phase_one_and_holds_in_phase_two() {
        let exp = Experiment::baseline(Scale::Quick);
        let mut run = Run::new(&exp, 0);
        assert_eq!(run.beta(&exp), exp.learner.beta_start);
        run.cycles_done = exp.schedule.cycles_elemental / 2;
        let mid = (exp.learner.beta_start * exp.learner.beta_end).sqrt();
        assert!((run.beta(&exp) - mid).abs() < 1e-3 * mid);
        run.cycles_done = exp.schedule.cycles_elemental;
        assert_eq!(run.beta(&exp), exp.learner.beta_end);
    }

    #[test]
    fn a_cycle_presents_each_phase_task_equally_often() {
        let exp = Experiment::baseline(Scale::Quick);
        let mut run = Run::new(&exp, 0);
        run.begin_cycle(&exp);
        let counts: Vec<usize> = (0..6).map(|t| run.queue.iter().filter(|&&q| q as usize == t).count()).collect();
        assert_eq!(counts, vec![334, 333, 333, 0, 0, 0]);
        run.cycles_done = exp.schedule.cycles_elemental;
        run.begin_cycle(&exp);
        let counts: Vec<usize> = (0..6).map(|t| run.queue.iter().filter(|&&q| q as usize == t).count()).collect();
        assert!(counts.iter().all(|&c| c == 166 || c == 167), "{counts:?}");
    }
}
