//! The lockstep engine's body: learners × arms in groups ([`Engine`], [`Group`]), each group's
//! batch stepped period by period under the training policy ([`group_periods`]), compiled for
//! the chosen instruction set.

use crate::arm::lanes::{ArmBatch, LaneKernel};
use crate::cmac::index::LaneEncoder;
use crate::experiment::Experiment;
use crate::learner::Cells;
use crate::tasks::Task;

use super::rollout::{self, Lanes, TrialRules};
use super::training::Training;
use super::{encoder_of, run_engines, CycleMetrics, EngineError, Run};

/// A group's lanes and the scratch of its periods, allocated once.
pub(super) struct Group {
    pub(super) batch: ArmBatch,
    pub(super) lanes: Lanes,
    /// Per lane: cells of the current observation x, the trial's β.
    pub(super) cells: Vec<Cells>,
    pub(super) beta: Vec<f32>,
    /// Per lane: the next observation y and its cells.
    pub(super) observations: Vec<[f32; 4]>,
    pub(super) next_cells: Vec<Cells>,
    /// Per learner: its arms with a trial in progress.
    pub(super) active: Vec<u32>,
}

impl Group {
    fn new(learners: usize, arms: usize) -> Self {
        let lanes = learners * arms;
        Group {
            batch: ArmBatch::new(lanes),
            lanes: Lanes::new(lanes),
            cells: vec![[0; crate::cmac::TILINGS]; lanes],
            beta: vec![0.0; lanes],
            observations: vec![[0.0; 4]; lanes],
            next_cells: vec![[0; crate::cmac::TILINGS]; lanes],
            active: vec![0; learners],
        }
    }

    /// The group's batch and lanes, and the training policy of its learners `runs` over its
    /// scratch.
    pub(super) fn training<'a>(
        &'a mut self,
        exp: &'a Experiment,
        tasks: &'a [Task],
        encoder: &'a LaneEncoder,
        runs: &'a mut [Run],
        solo: usize,
    ) -> (&'a mut ArmBatch, &'a mut Lanes, Training<'a>) {
        let policy = Training {
            exp,
            tasks,
            encoder,
            runs,
            cells: &mut self.cells,
            beta: &mut self.beta,
            observations: &mut self.observations,
            next_cells: &mut self.next_cells,
            active: &mut self.active,
            boundary: false,
            solo,
        };
        (&mut self.batch, &mut self.lanes, policy)
    }
}

/// Learners per group for `runs` learners of `arms` arms each at `choice`: a group fills one
/// SIMD chunk, unless that would leave threads idle. A group that fits in 8 lanes at 16 gets
/// the same size at 8, so narrowing it ([`Engine::with_runs`]) keeps the grouping.
fn group_size(choice: crate::simd::Choice, arms: usize, runs: usize) -> usize {
    let per_chunk = choice.lanes.div_ceil(arms).max(1);
    per_chunk.min(runs.div_ceil(rayon::current_num_threads()).max(1))
}

/// Learners × arms stepped in lockstep.
///
/// The learners are split into groups of about one physics chunk of arms (8 or 16 lanes,
/// the kernel's [`Choice`](crate::simd::Choice)); a group runs its learners' cycles in its
/// own batch, period by period, its learning compiled for the chosen instruction set, each
/// learner going from the end of one cycle into the next without waiting for the others, and
/// the groups of every engine trained together share rayon's threads ([`run_engines`]).
/// Groups never share state, so a learner's results do not depend on the grouping, the
/// thread count or its neighbours.
pub struct Engine {
    pub exp: Experiment,
    pub(super) rules: TrialRules,
    pub(super) kernel: LaneKernel,
    pub(super) encoder: LaneEncoder,
    pub runs: Vec<Run>,
    /// Learners per group, and each group's lanes.
    pub(super) group: usize,
    pub(super) groups: Vec<Group>,
}

impl Engine {
    /// An engine for the learners of `seeds`, all of experiment `exp` (validated).
    pub fn new(exp: Experiment, seeds: &[u64]) -> Self {
        let runs = seeds.iter().map(|&s| Run::new(&exp, s)).collect();
        Self::with_runs(exp, runs)
    }

    /// An engine over learners already part-way through training (from checkpoints). It runs
    /// this machine's choice, or its 8-lane twin where a group fills no more than 8 lanes
    /// ([`Chosen::for_arms`](crate::arm::choice::Chosen::for_arms)).
    pub fn with_runs(exp: Experiment, runs: Vec<Run>) -> Self {
        let chosen = crate::arm::choice::chosen();
        let arms = exp.schedule.arms;
        let (choice, solo) = chosen.for_arms(group_size(chosen.choice, arms, runs.len()) * arms);
        let mut engine = Self::with_runs_and_choice(exp, runs, choice);
        engine.set_solo(solo);
        engine
    }

    /// An engine whose hot loops run instruction set and lane width `choice` (for tests and
    /// benchmarks: every choice gives bit-identical learners).
    pub fn with_choice(exp: Experiment, seeds: &[u64], choice: crate::simd::Choice) -> Self {
        let runs = seeds.iter().map(|&s| Run::new(&exp, s)).collect();
        Self::with_runs_and_choice(exp, runs, choice)
    }

    fn with_runs_and_choice(exp: Experiment, runs: Vec<Run>, choice: crate::simd::Choice) -> Self {
        let kernel = LaneKernel::new(&exp.arm, Some(&exp.world)).with_choice(choice);
        let encoder = encoder_of(&exp);
        let group = group_size(choice, exp.schedule.arms, runs.len());
        let mut engine = Self { rules: TrialRules::new(&exp), kernel, encoder, runs, group, groups: Vec::new(), exp };
        engine.set_group(group);
        engine
    }

    /// Sets how many arms with a trial a group runs alone, one at a time at width 1 (the
    /// physics, the coding, the draws, the updates); by default the start-up measurement's
    /// [`LaneKernel::solo`]. For tests and benchmarks: results do not change, only speed.
    pub fn set_solo(&mut self, solo: usize) {
        self.kernel = self.kernel.clone().with_solo(solo);
    }

    /// Sets the learners per group (at least 1), between cycles; results do not change, only
    /// speed.
    pub fn set_group(&mut self, learners: usize) {
        self.group = learners.max(1);
        let arms = self.exp.schedule.arms;
        self.groups = self.runs.chunks(self.group).map(|g| Group::new(g.len(), arms)).collect();
    }

    /// Runs one cycle of every learner that has cycles left; returns their metrics, in the
    /// order of `runs`.
    pub fn run_cycle(&mut self) -> Result<Vec<(usize, CycleMetrics)>, EngineError> {
        let ended = std::sync::Mutex::new(Vec::new());
        run_engines(std::slice::from_mut(self), Some(1), &std::sync::atomic::AtomicBool::new(false), |b| {
            ended.lock().expect("no worker panics holding it").push((b.index, b.metrics));
            Ok::<(), EngineError>(())
        })?;
        let mut ended = ended.into_inner().expect("no worker panicked holding it");
        ended.sort_by_key(|(r, _)| *r);
        Ok(ended)
    }

    pub fn finished(&self) -> bool {
        self.runs.iter().all(|r| r.finished(&self.exp))
    }

    /// Runs `periods` control periods of every learner inside its current cycle (beginning
    /// one where needed) and returns the agent steps taken; for benchmarks, which need a
    /// fixed amount of work. A cycle left unfinished here is not counted or checkpointed.
    pub fn run_periods(&mut self, periods: usize) -> Result<u64, EngineError> {
        use rayon::prelude::*;
        let (exp, rules, kernel, encoder) = (&self.exp, &self.rules, &self.kernel, &self.encoder);
        let before: u64 = self.runs.iter().map(|r| r.agent_steps).sum();
        self.runs.par_chunks_mut(self.group).zip(self.groups.par_iter_mut()).try_for_each(|(runs, group)| -> Result<(), EngineError> {
            for run in runs.iter_mut().filter(|r| !r.in_cycle()) {
                run.begin_cycle(exp);
            }
            let (batch, lanes, mut policy) = group.training(exp, &rules.tasks, encoder, runs, kernel.solo());
            // A learner whose cycle is over idles from there on (its cycle is not ended).
            let mut done = 0;
            while done < periods {
                policy.boundary = false;
                done += group_periods(kernel.choice().isa, rules, kernel, batch, lanes, &mut policy, periods - done)?;
                if !policy.boundary {
                    break;
                }
            }
            Ok(())
        })?;
        Ok(self.runs.iter().map(|r| r.agent_steps).sum::<u64>() - before)
    }
}

crate::simd::multiversion!(
    /// Up to `periods` control periods of a group, fewer when a learner's cycle is over (its
    /// last trial ended: `policy.boundary`) or when no lane has a trial; returns how many ran.
    /// Compiled with everything it inlines — the policy, the learner's rule, the Q gathers and
    /// softmaxes — for instruction set `isa`.
    pub(super) fn group_periods(
        rules: &TrialRules,
        kernel: &LaneKernel,
        batch: &mut ArmBatch,
        lanes: &mut Lanes,
        policy: &mut Training<'_>,
        periods: usize,
    ) -> Result<usize, EngineError> => group_periods_body
);

#[inline(always)]
fn group_periods_body(
    rules: &TrialRules,
    kernel: &LaneKernel,
    batch: &mut ArmBatch,
    lanes: &mut Lanes,
    policy: &mut Training<'_>,
    periods: usize,
) -> Result<usize, EngineError> {
    let mut done = 0;
    while done < periods && !policy.boundary && rollout::period(rules, kernel, batch, lanes, policy)? {
        done += 1;
    }
    Ok(done)
}
