//! The lockstep engine (SPEC §5): learners × arms in one structure-of-arrays batch. Each
//! control period every active arm observes, its learner chooses a module and actions, the
//! whole batch goes through the physics kernel, and each learner learns from its arms'
//! steps one arm after another, in arm order.
//!
//! A learner's results depend only on (seed, configuration): its arms' lanes are stepped
//! independently of the others', and every random draw comes from its own streams —
//! `rng::stream(seed, [TASK_ORDER])` for the order of tasks, `rng::stream(seed, [ARM, a])`
//! for arm a's start states, sensor noise, module and action draws.
//!
//! Cycles are a barrier: every learner finishes its cycle's trials (an arm whose learner has
//! no trial left idles) before the next cycle starts, so cycle boundaries are the points
//! where state is complete and checkpoints are exact.

pub mod eval;

use rand_core::Rng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::arm::lanes::{ArmBatch, LaneKernel};
use crate::arm::{sampler, Event};
use crate::cmac::index::LaneEncoder;
use crate::cmac::Encoder;
use crate::experiment::Experiment;
use crate::learner::{Cells, Learner, Phase, Transition};
use crate::rng::{stream, uniform};
use crate::tasks::{self, StepEnd, Task};

/// The 11 position changes of A, rad (SPEC §1.3), indexed by action.
pub const ACTION_VALUES: [f32; crate::cmac::ACTIONS] = [-0.4, -0.2, -0.1, -0.05, -0.025, 0.0, 0.025, 0.05, 0.1, 0.2, 0.4];

/// Stream ids under a learner's seed.
const TASK_ORDER: u64 = 1;
const ARM: u64 = 2;
const WEIGHTS: u64 = 3;

/// A trial in progress on one arm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Trial {
    task: usize,
    augm: u8,
    steps: u32,
    /// sel(t): the module acting this step.
    module: usize,
    /// Cells of the current observation x.
    cells: Cells,
    actions: [usize; 2],
    beta: f32,
}

/// One arm of a learner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Slot {
    rng: Xoshiro256PlusPlus,
    trial: Option<Trial>,
}

/// What happened in one cycle of one learner (SPEC §4.3).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CycleMetrics {
    /// 1-based cycle number.
    pub cycle: u32,
    pub phase: u8,
    pub trials: u32,
    pub successes: u32,
    pub collisions: u32,
    pub timeouts: u32,
    /// Agent steps (control periods) taken in the cycle.
    pub steps: u64,
    /// The largest |Q weight| at the cycle's end (∞ once any weight is not finite): no true
    /// Q-value exceeds a few units, so growth here means the learning is diverging.
    pub max_abs_weight: f32,
    /// Trials and successes per task (the experiment's task order).
    pub task_trials: Vec<u32>,
    pub task_successes: Vec<u32>,
    /// Gating outputs s at the cycle's end for every (task, augm) a task passes through,
    /// module by module, in [`gating_columns`] order.
    pub gating: Vec<f32>,
    /// Bias values b at the cycle's end for every (composite task, stage augm), per joint, in
    /// [`bias_columns`] order.
    pub bias: Vec<f32>,
}

/// Column names of [`CycleMetrics::gating`]: `s_<task>_<augm>_m<i>`.
pub fn gating_columns(exp: &Experiment) -> Vec<String> {
    let mut out = Vec::new();
    for t in exp.tasks() {
        for u in t.stage_augms() {
            for i in 0..exp.learner.modules {
                out.push(format!("s_{}_{}_m{}", t.name, tasks::augm_name(u), i + 1));
            }
        }
    }
    out
}

/// Column names of [`CycleMetrics::bias`]: `b_<task>_<augm>_j<joint>`.
pub fn bias_columns(exp: &Experiment) -> Vec<String> {
    let mut out = Vec::new();
    for t in exp.tasks().iter().filter(|t| t.is_composite()) {
        for u in t.stage_augms() {
            for j in 1..=2 {
                out.push(format!("b_{}_{}_j{}", t.name, tasks::augm_name(u), j));
            }
        }
    }
    out
}

/// One learner's training: its learner, its arms and its place in the schedule.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    pub seed: u64,
    pub learner: Learner,
    order_rng: Xoshiro256PlusPlus,
    slots: Vec<Slot>,
    /// Cycles completed.
    pub cycles_done: u32,
    /// Agent steps over all cycles.
    pub agent_steps: u64,
    /// The current cycle's tasks, in order, and how many have started.
    queue: Vec<u8>,
    started: usize,
    counts: CycleMetrics,
}

impl Run {
    /// A learner at the start of training: random Q weights from its seed's weight stream.
    pub fn new(exp: &Experiment, seed: u64) -> Self {
        let learner = Learner::new(exp.learner.clone(), exp.tasks().len(), &mut stream(seed, &[WEIGHTS]));
        Self {
            seed,
            learner,
            order_rng: stream(seed, &[TASK_ORDER]),
            slots: (0..exp.schedule.arms).map(|a| Slot { rng: stream(seed, &[ARM, a as u64]), trial: None }).collect(),
            cycles_done: 0,
            agent_steps: 0,
            queue: Vec::new(),
            started: 0,
            counts: CycleMetrics::default(),
        }
    }

    /// β for a trial started now: geometric from β_start to β_end over phase 1's trials,
    /// β_end in phase 2.
    fn beta(&self, exp: &Experiment) -> f32 {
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
    fn begin_cycle(&mut self, exp: &Experiment) {
        let phase = exp.schedule.phase(self.cycles_done);
        let tasks: Vec<usize> = exp.tasks_in(phase).collect();
        let n = exp.schedule.trials_per_cycle as usize;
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

    fn end_cycle(&mut self, exp: &Experiment) -> CycleMetrics {
        self.queue.clear();
        self.started = 0;
        let mut m = std::mem::take(&mut self.counts);
        m.max_abs_weight = self.learner.q.max_abs();
        for (ti, t) in exp.tasks().iter().enumerate() {
            for u in t.stage_augms() {
                m.gating.extend_from_slice(self.learner.gating_outputs(ti, u));
                if t.is_composite() {
                    m.bias.extend_from_slice(&self.learner.bias(ti, u));
                }
            }
        }
        self.cycles_done += 1;
        m
    }

    pub fn finished(&self, exp: &Experiment) -> bool {
        self.cycles_done >= exp.schedule.cycles()
    }
}

/// Everything of a [`Run`] at a cycle boundary except its Q weights (checkpoints).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    pub seed: u64,
    pub cycles_done: u32,
    pub agent_steps: u64,
    pub gating: Vec<f32>,
    pub bias: Vec<[f32; 2]>,
    order_rng: Xoshiro256PlusPlus,
    arm_rngs: Vec<Xoshiro256PlusPlus>,
}

impl Run {
    /// The state to checkpoint; only valid between cycles (no trial in progress).
    pub fn state(&self) -> RunState {
        assert!(self.slots.iter().all(|s| s.trial.is_none()), "checkpoints are taken between cycles");
        RunState {
            seed: self.seed,
            cycles_done: self.cycles_done,
            agent_steps: self.agent_steps,
            gating: self.learner.gating.clone(),
            bias: self.learner.bias.clone(),
            order_rng: self.order_rng.clone(),
            arm_rngs: self.slots.iter().map(|s| s.rng.clone()).collect(),
        }
    }

    /// A run continued from a checkpoint's state and Q weights.
    pub fn restore(exp: &Experiment, state: RunState, q: crate::cmac::QTable) -> Result<Run, String> {
        let mut learner = Learner::with_table(exp.learner.clone(), exp.tasks().len(), q);
        if state.gating.len() != learner.gating.len() || state.bias.len() != learner.bias.len() || state.arm_rngs.len() != exp.schedule.arms {
            return Err("the checkpoint's tables do not match the experiment".into());
        }
        learner.gating = state.gating;
        learner.bias = state.bias;
        Ok(Run {
            seed: state.seed,
            learner,
            order_rng: state.order_rng,
            slots: state.arm_rngs.into_iter().map(|rng| Slot { rng, trial: None }).collect(),
            cycles_done: state.cycles_done,
            agent_steps: state.agent_steps,
            queue: Vec::new(),
            started: 0,
            counts: CycleMetrics::default(),
        })
    }
}

/// The observation of true state z: z itself, or z + ε with ε ~ N(0, σ_N²) per component.
fn observe<R: Rng>(z: [f32; 4], noise: f32, rng: &mut R) -> [f32; 4] {
    if noise == 0.0 {
        return z;
    }
    z.map(|v| {
        let e: f64 = StandardNormal.sample(rng);
        v + noise * e as f32
    })
}

/// The step's end as the tasks see it. A non-finite state (never seen with sane gains) ends
/// the trial like a collision of both links.
fn step_end(code: u8) -> StepEnd {
    match Event::from_code(code) {
        None => StepEnd::Moving,
        Some(Event::Arrival { .. }) => StepEnd::Arrived,
        Some(Event::Collision(c)) => StepEnd::Collided { link1: c.link1, link2: c.link2 },
        Some(Event::NonFinite) => StepEnd::Collided { link1: true, link2: true },
    }
}

/// Lanes a group of learners fills: one SIMD chunk of the physics kernel.
const GROUP_LANES: usize = crate::simd::W;

/// Learners × arms stepped in lockstep.
///
/// The learners are split into groups of about [`GROUP_LANES`] arms; a group runs a whole
/// cycle in its own batch, period by period, and groups run in parallel on rayon's pool.
/// Groups never share state, so a learner's results do not depend on the grouping, the
/// thread count or its neighbours.
pub struct Engine {
    pub exp: Experiment,
    tasks: Vec<Task>,
    kernel: LaneKernel,
    encoder: LaneEncoder,
    pub runs: Vec<Run>,
    /// Learners per group, and each group's batch.
    group: usize,
    batches: Vec<ArmBatch>,
}

impl Engine {
    /// An engine for the learners of `seeds`, all of experiment `exp` (validated).
    pub fn new(exp: Experiment, seeds: &[u64]) -> Self {
        let runs = seeds.iter().map(|&s| Run::new(&exp, s)).collect();
        Self::with_runs(exp, runs)
    }

    /// An engine over learners already part-way through training (from checkpoints).
    pub fn with_runs(exp: Experiment, runs: Vec<Run>) -> Self {
        let kernel = LaneKernel::new(&exp.arm, Some(&exp.world));
        let encoder = Encoder::new(exp.world.theta1_range, exp.world.theta2_range).lanes();
        // A group fills one SIMD chunk, unless that would leave threads idle.
        let per_chunk = GROUP_LANES.div_ceil(exp.schedule.arms).max(1);
        let group = per_chunk.min(runs.len().div_ceil(rayon::current_num_threads()).max(1));
        let mut engine = Self { tasks: exp.tasks(), kernel, encoder, runs, group, batches: Vec::new(), exp };
        engine.set_group(group);
        engine
    }

    /// Sets the learners per group (at least 1); results do not change, only speed.
    pub fn set_group(&mut self, learners: usize) {
        self.group = learners.max(1);
        let arms = self.exp.schedule.arms;
        self.batches = self.runs.chunks(self.group).map(|g| ArmBatch::new(g.len() * arms)).collect();
    }

    /// Runs one cycle of every learner that has cycles left; returns their metrics.
    pub fn run_cycle(&mut self) -> Vec<(usize, CycleMetrics)> {
        use rayon::prelude::*;
        let (exp, tasks, kernel, encoder) = (&self.exp, &self.tasks, &self.kernel, &self.encoder);
        let done: Vec<bool> = self.runs.iter().map(|r| r.finished(exp)).collect();
        self.runs
            .par_chunks_mut(self.group)
            .zip(self.batches.par_iter_mut())
            .for_each(|(runs, batch)| cycle_group(exp, tasks, kernel, encoder, runs, batch));
        self.runs
            .iter_mut()
            .enumerate()
            .filter(|(r, _)| !done[*r])
            .map(|(r, run)| (r, run.end_cycle(exp)))
            .collect()
    }

    pub fn finished(&self) -> bool {
        self.runs.iter().all(|r| r.finished(&self.exp))
    }

    /// Runs `periods` control periods of every learner inside its current cycle (beginning
    /// one where needed) and returns the agent steps taken; for benchmarks, which need a
    /// fixed amount of work. A cycle left unfinished here is not counted or checkpointed.
    pub fn run_periods(&mut self, periods: usize) -> u64 {
        use rayon::prelude::*;
        let (exp, tasks, kernel, encoder) = (&self.exp, &self.tasks, &self.kernel, &self.encoder);
        let before: u64 = self.runs.iter().map(|r| r.agent_steps).sum();
        self.runs.par_chunks_mut(self.group).zip(self.batches.par_iter_mut()).for_each(|(runs, batch)| {
            for run in runs.iter_mut().filter(|r| r.queue.is_empty()) {
                run.begin_cycle(exp);
            }
            for _ in 0..periods {
                period(exp, tasks, kernel, encoder, runs, batch);
            }
        });
        self.runs.iter().map(|r| r.agent_steps).sum::<u64>() - before
    }
}

/// One control period of a group: every active arm acts, the batch goes through the
/// physics, and each learner learns from its arms in order. Returns whether any arm acted.
fn period(exp: &Experiment, tasks: &[Task], kernel: &LaneKernel, encoder: &LaneEncoder, runs: &mut [Run], batch: &mut ArmBatch) -> bool {
    let arms = exp.schedule.arms;
    let mut any = false;
    for (r, run) in runs.iter_mut().enumerate() {
        for a in 0..arms {
            any |= act(exp, tasks, encoder, run, a, batch, r * arms + a);
        }
    }
    if !any {
        return false;
    }
    kernel.step(batch);
    // Every active arm's next observation (its sensor noise drawn in arm order), coded into
    // CMAC cells W lanes at a time.
    let order: Vec<(usize, usize)> = (0..runs.len()).flat_map(|r| (0..arms).map(move |a| (r, a))).collect();
    let observations: Vec<[f32; 4]> = order
        .iter()
        .map(|&(r, a)| {
            let slot = &mut runs[r].slots[a];
            match slot.trial {
                Some(_) => observe(batch.state(r * arms + a), exp.learner.sensor_noise, &mut slot.rng),
                None => [0.0; 4],
            }
        })
        .collect();
    let mut cells = vec![[0u32; crate::cmac::TILINGS]; order.len()];
    encoder.cells_batch(&observations, &mut cells);
    // Learn, one arm after another, each arm's weights prefetched while the previous arm
    // updates (software pipelining; the order of every arm's draws is unchanged).
    let mut ahead = order.first().and_then(|&(r, a)| prepare(exp, tasks, &mut runs[r], a, batch, r * arms + a, cells[0]));
    for (k, &(r, a)) in order.iter().enumerate() {
        let current = ahead.take();
        if let Some(&(r2, a2)) = order.get(k + 1) {
            ahead = prepare(exp, tasks, &mut runs[r2], a2, batch, r2 * arms + a2, cells[k + 1]);
        }
        if let Some(p) = current {
            finish(exp, tasks, &mut runs[r], a, p);
        }
    }
    true
}

/// One cycle of a group of learners in their own batch: every period each active arm acts,
/// the batch goes through the physics, and each learner learns from its arms in order.
fn cycle_group(exp: &Experiment, tasks: &[Task], kernel: &LaneKernel, encoder: &LaneEncoder, runs: &mut [Run], batch: &mut ArmBatch) {
    for run in runs.iter_mut().filter(|r| !r.finished(exp)) {
        run.begin_cycle(exp);
    }
    // A finished learner has no trials queued: its arms stay parked.
    while period(exp, tasks, kernel, encoder, runs, batch) {}
}

/// Parks an idle lane where it collides at once (θ1 = 0 is inside the pedestal), so that it
/// costs one substep and never holds its chunk back.
fn park(batch: &mut ArmBatch, lane: usize) {
    batch.set_state(lane, [0.0; 4]);
    batch.cmd1[lane] = 0.0;
    batch.cmd2[lane] = 0.0;
    batch.arrival_mask[lane] = 0;
}

/// Starts a trial on arm `a` if it is idle and its learner has trials left, then chooses the
/// arm's actions and writes its commands. Returns whether the arm is active.
fn act(exp: &Experiment, tasks: &[Task], encoder: &LaneEncoder, run: &mut Run, a: usize, batch: &mut ArmBatch, lane: usize) -> bool {
    if run.slots[a].trial.is_none() && run.started < run.queue.len() {
        let task = run.queue[run.started] as usize;
        let beta = run.beta(exp);
        run.started += 1;
        let slot = &mut run.slots[a];
        let z = sampler::start_state(&mut slot.rng, &exp.arm, &exp.world, tasks[task].stages[0]);
        let z = z.map(|v| v as f32);
        batch.set_state(lane, z);
        let cells = encoder.cells_one(observe(z, exp.learner.sensor_noise, &mut slot.rng));
        let module = run.learner.draw_module(task, 0, &mut slot.rng);
        slot.trial = Some(Trial { task, augm: 0, steps: 0, module, cells, actions: [0; 2], beta });
    }
    let slot = &mut run.slots[a];
    let Some(t) = slot.trial.as_mut() else {
        park(batch, lane);
        return false;
    };
    t.actions = run.learner.draw_actions(t.module, &t.cells, t.beta, &mut slot.rng);
    batch.cmd1[lane] = ACTION_VALUES[t.actions[0]];
    batch.cmd2[lane] = ACTION_VALUES[t.actions[1]];
    // Only the current subtask's destination ends the period: reaching another does nothing.
    batch.arrival_mask[lane] = 1 << tasks[t.task].current(t.augm).expect("a trial in progress has a subtask");
    true
}

/// An arm's step after the physics, before its learner's update.
struct Pending {
    outcome: tasks::Outcome,
    reward: f32,
    /// Cells of the next observation y.
    y: Cells,
}

/// The first half of arm `a`'s learning step, given the cells y of its next observation:
/// the step's outcome and payoff, and a prefetch of the weights its update will read (every
/// module at x, the likely next module at y), so that the misses of one arm overlap the
/// update of the previous one. Draws nothing.
fn prepare(exp: &Experiment, tasks: &[Task], run: &mut Run, a: usize, batch: &ArmBatch, lane: usize, y: Cells) -> Option<Pending> {
    let slot = &mut run.slots[a];
    let t = slot.trial.as_mut()?;
    let end = step_end(batch.event[lane]);
    let z = batch.state(lane);
    t.steps += 1;
    let outcome = tasks::advance(&tasks[t.task], t.augm, end, t.steps);
    let reward = tasks::payoff(end, [z[1], z[3]]);
    let q = &run.learner.q;
    for i in 0..exp.learner.modules {
        for j in 0..2 {
            q.prefetch(i, j, &t.cells);
        }
    }
    if !outcome.terminated {
        let likely = run.learner.greedy_module(t.task, outcome.augm);
        for j in 0..2 {
            q.prefetch(likely, j, &y);
        }
    }
    Some(Pending { outcome, reward, y })
}

/// The second half: the next module drawn, the learner's update (SPEC §4 steps 4–6) and the
/// trial's bookkeeping.
fn finish(exp: &Experiment, tasks: &[Task], run: &mut Run, a: usize, p: Pending) {
    let phase = exp.schedule.phase(run.cycles_done);
    let slot = &mut run.slots[a];
    let t = slot.trial.as_mut().expect("prepared for a trial in progress");
    let task = &tasks[t.task];
    let Pending { outcome, reward, y } = p;
    run.agent_steps += 1;
    run.counts.steps += 1;
    let next_module = (!outcome.terminated).then(|| run.learner.draw_module(t.task, outcome.augm, &mut slot.rng));
    run.learner.update(
        &Transition {
            task: t.task,
            composite: task.is_composite(),
            augm: t.augm,
            next_augm: outcome.augm,
            module: t.module,
            actions: t.actions,
            x: &t.cells,
            reward,
            terminated: outcome.terminated,
            y: &y,
            next_module,
        },
        phase,
    );
    if outcome.terminated || outcome.truncated {
        let c = &mut run.counts;
        c.trials += 1;
        c.task_trials[t.task] += 1;
        if outcome.success {
            c.successes += 1;
            c.task_successes[t.task] += 1;
        } else if outcome.terminated {
            c.collisions += 1;
        } else {
            c.timeouts += 1;
        }
        slot.trial = None;
    } else {
        t.augm = outcome.augm;
        t.module = next_module.expect("drawn for a non-terminal step");
        t.cells = y;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::{Ablation, Scale};

    #[test]
    fn only_the_current_subtasks_destination_can_end_a_period() {
        // Out-of-order arrival does nothing: the kernel checks the current subtask only.
        let exp = Experiment::new(Ablation::Baseline, Scale::Quick);
        let tasks = exp.tasks();
        let encoder = Encoder::new(exp.world.theta1_range, exp.world.theta2_range).lanes();
        let mut run = Run::new(&exp, 0);
        let mut batch = ArmBatch::new(1);
        let c1 = tasks.iter().position(|t| t.name == "C1").unwrap();
        for (augm, mask) in [(0b000, 0b001), (0b001, 0b100)] {
            run.slots[0].trial = Some(Trial { task: c1, augm, steps: 0, module: 0, cells: [0; 4], actions: [0; 2], beta: 1.0 });
            assert!(act(&exp, &tasks, &encoder, &mut run, 0, &mut batch, 0));
            assert_eq!(batch.arrival_mask[0], mask);
        }
    }

    #[test]
    fn beta_rises_geometrically_over_phase_one_and_holds_in_phase_two() {
        let exp = Experiment::new(Ablation::Baseline, Scale::Quick);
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
        let exp = Experiment::new(Ablation::Baseline, Scale::Quick);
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
