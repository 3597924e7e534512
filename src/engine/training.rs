//! The training policy ([`rollout::period`] with Boltzmann actions, every step learnt, SPEC §4
//! steps 4–6), which the lockstep engine ([`super::Engine`]) runs in each group.

use crate::arm::lanes::ArmBatch;
use crate::arm::sampler;
use crate::cmac::index::LaneEncoder;
use crate::experiment::Experiment;
use crate::learner::{draw_lanes, softmax_lanes, ActionDraws, Cells, Transition, MAX_MODULES};
use crate::rng::uniform;
use crate::simd::{F32s, W};
use crate::tasks::{Task, AUGM_STATES};

use super::rollout::{Policy, Step, Trial};
use super::{observe, EngineError, Run};

/// The training policy of a group of learners: trials from each learner's queue, Boltzmann
/// actions (Eq. 2), and every step learnt (SPEC §4 steps 4–6). Lane `r·arms + a` is arm `a`
/// of the group's learner `r`.
pub(super) struct Training<'a> {
    pub(super) exp: &'a Experiment,
    pub(super) tasks: &'a [Task],
    pub(super) encoder: &'a LaneEncoder,
    pub(super) runs: &'a mut [Run],
    pub(super) cells: &'a mut [Cells],
    pub(super) beta: &'a mut [f32],
    pub(super) observations: &'a mut [[f32; 4]],
    pub(super) next_cells: &'a mut [Cells],
    /// Per learner: its arms with a trial in progress.
    pub(super) active: &'a mut [u32],
    /// Set when a learner's last trial of its cycle has ended.
    pub(super) boundary: bool,
    /// Up to this many arms with a trial (the kernel's [`LaneKernel::solo`]) are coded,
    /// drawn and learnt one at a time at width 1, not in W-lane blocks.
    pub(super) solo: usize,
}

impl Policy for Training<'_> {
    type Error = EngineError;

    #[inline(always)]
    fn start(&mut self, lane: usize, batch: &mut ArmBatch) -> Result<Option<Trial>, EngineError> {
        let exp = self.exp;
        let arms = exp.schedule.arms;
        let run = &mut self.runs[lane / arms];
        if run.started >= run.queue.len() {
            return Ok(None);
        }
        let task = run.queue[run.started] as usize;
        self.beta[lane] = run.beta(exp);
        run.started += 1;
        let rng = &mut run.arm_rngs[lane % arms];
        let z = sampler::start_state(rng, &exp.arm, &exp.world, self.tasks[task].stages[0])?.map(|v| v as f32);
        batch.set_state(lane, z);
        self.cells[lane] = self.encoder.cells_one(observe(z, exp.learner.sensor_noise, rng));
        let module = run.learner.draw_module(task, 0, rng);
        self.active[lane / arms] += 1;
        Ok(Some(Trial::new(task, module)))
    }

    #[inline(always)]
    fn choose(&mut self, trials: &mut [Option<Trial>]) -> Result<(), EngineError> {
        if self.few(trials) {
            return self.choose_each::<1>(trials);
        }
        self.choose_each::<W>(trials)
    }

    #[inline(always)]
    fn after(&mut self, trials: &mut [Option<Trial>], steps: &[Option<Step>], batch: &ArmBatch) -> Result<(), EngineError> {
        let exp = self.exp;
        let arms = exp.schedule.arms;
        let alone = self.few(trials);
        // Every active arm's next observation (its sensor noise drawn in arm order), coded
        // into CMAC cells W lanes at a time (a lane at a time when few arms are active).
        for (lane, trial) in trials.iter().enumerate() {
            self.observations[lane] = match trial {
                Some(_) => observe(batch.state(lane), exp.learner.sensor_noise, &mut self.runs[lane / arms].arm_rngs[lane % arms]),
                None => [0.0; 4],
            };
        }
        if alone {
            for (lane, trial) in trials.iter().enumerate() {
                if trial.is_some() {
                    self.next_cells[lane] = self.encoder.cells_one(self.observations[lane]);
                }
            }
        } else {
            self.encoder.cells_batch(self.observations, self.next_cells);
        }
        // The target's weights at y (of the likely next module) for every arm first, so that
        // their misses overlap each other and the updates before them.
        for (lane, (trial, step)) in trials.iter().zip(steps).enumerate() {
            if let (Some(t), Some(step)) = (trial, step) {
                self.prefetch_y(lane, t, step);
            }
        }
        if !exp.learner.architecture.gated() {
            // Learn, one arm after another.
            for (lane, (trial, step)) in trials.iter_mut().zip(steps).enumerate() {
                if let (Some(t), Some(step)) = (trial.as_mut(), step) {
                    self.learn(lane, t, step);
                }
            }
            return Ok(());
        }
        // Learn, W arms at a time, each of another learner: arm 0 of every learner, then
        // arm 1, … . A learner's arms learn in their order, and any two arms of one batch
        // read and write different tables. (Few arms: one at a time, at width 1.)
        let mut lanes = [0usize; W];
        for a in 0..arms {
            let mut n = 0;
            for lane in (a..trials.len()).step_by(arms) {
                if trials[lane].is_some() && steps[lane].is_some() {
                    lanes[n] = lane;
                    n += 1;
                }
                if n == W {
                    self.learn_arms::<W>(&lanes, trials, steps);
                    n = 0;
                }
            }
            // (With few arms in use, n ≤ their count ≤ solo: the same test covers both.)
            if n <= self.solo {
                for &lane in &lanes[..n] {
                    self.learn_arms::<1>(&[lane], trials, steps);
                }
            } else {
                self.learn_arms::<W>(&lanes[..n], trials, steps);
            }
        }
        Ok(())
    }
}

impl Training<'_> {
    /// At most `solo` arms have a trial: the step's per-arm work goes one arm at a time.
    #[inline(always)]
    fn few(&self, trials: &[Option<Trial>]) -> bool {
        trials.iter().filter(|t| t.is_some()).count() <= self.solo
    }

    /// [`Policy::choose`] with the action draws of N arms at a time, side by side (each
    /// arm's uniforms drawn from its own stream as it comes: the same draws as one arm at a
    /// time, at any N).
    #[inline(always)]
    fn choose_each<const N: usize>(&mut self, trials: &mut [Option<Trial>]) -> Result<(), EngineError> {
        let arms = self.exp.schedule.arms;
        let mut draws = ActionDraws::<N>::default();
        let mut drawn = [0usize; N];
        for lane in 0..trials.len() {
            let Some(t) = &trials[lane] else { continue };
            // The update after the physics reads every module at x: its misses are started
            // now and overlap the physics of the whole group. (Unless only an arrival can
            // make the step learn: phase 2 under the paper's rules.)
            let run = &self.runs[lane / arms];
            if run.learner.learning(self.tasks[t.task].is_composite(), false, self.exp.schedule.phase(run.cycles_done)).any() {
                self.prefetch_x(lane, t);
            }
            drawn[draws.len()] = lane;
            let run = &mut self.runs[lane / arms];
            run.learner.push_actions(&mut draws, t.module, &self.cells[lane], self.beta[lane], &mut run.arm_rngs[lane % arms]);
            if draws.is_full() {
                set_actions(trials, &drawn, &mut draws);
            }
        }
        if !draws.is_empty() {
            set_actions(trials, &drawn, &mut draws);
        }
        Ok(())
    }
}

/// The actions of the arms in `draws` (pushed from lanes `lanes`, in order) set on their
/// trials.
#[inline(always)]
fn set_actions<const N: usize>(trials: &mut [Option<Trial>], lanes: &[usize; N], draws: &mut ActionDraws<N>) {
    let n = draws.len();
    let actions = draws.draw();
    for (&lane, actions) in lanes[..n].iter().zip(actions) {
        trials[lane].as_mut().expect("an arm with a trial").actions = actions;
    }
}

impl Training<'_> {
    /// Hints the CPU to fetch the weight lines lane `lane`'s update will read at x: every
    /// module's (the posterior, or a reward machine's counterfactual update, reads them
    /// all), or the row's own for `monolithic`.
    #[inline(always)]
    fn prefetch_x(&self, lane: usize, t: &Trial) {
        let run = &self.runs[lane / self.exp.schedule.arms];
        let q = &run.learner.q;
        let modules = if run.learner.monolithic() { t.module..t.module + 1 } else { 0..q.modules() };
        for i in modules {
            for j in 0..2 {
                q.prefetch(i, j, &self.cells[lane]);
            }
        }
    }

    /// The same for the target at y: the likely next module's lines (the one held through the
    /// stage, or the greedy one).
    #[inline(always)]
    fn prefetch_y(&self, lane: usize, t: &Trial, step: &Step) {
        if step.outcome.terminated {
            return;
        }
        let run = &self.runs[lane / self.exp.schedule.arms];
        let likely = if run.learner.config.selection.holds(t.augm, step.outcome.augm) {
            t.module
        } else {
            run.learner.greedy_module(t.task, step.outcome.augm)
        };
        for j in 0..2 {
            run.learner.q.prefetch(likely, j, &self.next_cells[lane]);
        }
    }

    /// The next module drawn, the learner's update (SPEC §4 steps 4–6), the cycle's counts:
    /// one arm (the reference of [`Training::learn_arms`], and the path of `monolithic`).
    #[inline(always)]
    fn learn(&mut self, lane: usize, t: &mut Trial, step: &Step) {
        let exp = self.exp;
        let arms = exp.schedule.arms;
        let run = &mut self.runs[lane / arms];
        let phase = exp.schedule.phase(run.cycles_done);
        let outcome = step.outcome;
        let next_module = if outcome.terminated {
            None
        } else {
            Some(run.learner.next_module(t.task, t.augm, t.module, outcome.augm, &mut run.arm_rngs[lane % arms]))
        };
        // A step from which no part learns (phase 2 between arrivals, under the paper's
        // rules) skips the update: it would change nothing.
        let composite = self.tasks[t.task].is_composite();
        if run.learner.learning(composite, outcome.augm != t.augm, phase).any() {
            run.learner.update(&transition(t, step, composite, &self.cells[lane], &self.next_cells[lane], next_module), phase);
        }
        self.end_step(lane, t, step, next_module);
    }

    /// [`Training::learn`] of the arms in `lanes` (at most N, each of another learner),
    /// stage by stage for all of them, so that their chains of dependent operations run side
    /// by side: every next module drawn (the priors' softmaxes and the draws lane-wise), every
    /// update prepared, every prior and posterior normalised lane-wise, every update
    /// applied. Each arm's update is `Learner::update`'s, bit for bit, and its draw the one
    /// `draw_module` makes from its stream.
    #[inline(always)]
    fn learn_arms<const N: usize>(&mut self, lanes: &[usize], trials: &mut [Option<Trial>], steps: &[Option<Step>]) {
        let exp = self.exp;
        let (arms, m) = (exp.schedule.arms, exp.learner.modules);
        debug_assert!(lanes.len() <= N && lanes.windows(2).all(|w| w[0] / arms < w[1] / arms), "N arms at most, of different learners");
        let one = F32s::<N>::splat(1.0);
        let arm = |lane: usize| (trials[lane].as_ref().expect("an arm with a trial"), steps[lane].as_ref().expect("and a step"));
        // sel(t+1) ~ g(τ, u') of every arm whose trial goes on (and does not hold its module
        // through the stage: `Selection::Stage` draws only when the bits change).
        let selection = exp.learner.selection;
        let mut g = [F32s::splat(0.0); MAX_MODULES];
        let mut u = F32s::splat(0.0);
        for (s, &lane) in lanes.iter().enumerate() {
            let (t, step) = arm(lane);
            if !step.outcome.terminated && !selection.holds(t.augm, step.outcome.augm) {
                let run = &mut self.runs[lane / arms];
                for (g, &v) in g.iter_mut().zip(run.learner.gating_outputs(t.task, step.outcome.augm)) {
                    g.0[s] = v;
                }
                u.0[s] = uniform(&mut run.arm_rngs[lane % arms]) as f32;
            }
        }
        softmax_lanes(&mut g[..m], one);
        let drawn = draw_lanes(&g[..m], u);
        let next = |s: usize, t: &Trial, step: &Step| {
            (!step.outcome.terminated).then_some(if selection.holds(t.augm, step.outcome.augm) { t.module } else { drawn[s] })
        };
        // Each update's target and predictions, the prior's and posterior's logits
        // transposed (a step that learns nothing skips its update, as in `learn`); kept with
        // the step's kind and phase for its application.
        let mut prepared = [None; N];
        let mut logits = [[F32s::splat(0.0); MAX_MODULES]; 2];
        for (s, &lane) in lanes.iter().enumerate() {
            let (t, step) = arm(lane);
            let run = &self.runs[lane / arms];
            let (composite, phase) = (self.tasks[t.task].is_composite(), exp.schedule.phase(run.cycles_done));
            if run.learner.learning(composite, step.outcome.augm != t.augm, phase).any() {
                let p = run.learner.prepare(&transition(t, step, composite, &self.cells[lane], &self.next_cells[lane], next(s, t, step)));
                for i in 0..m {
                    logits[0][i].0[s] = p.s[i];
                    logits[1][i].0[s] = p.log_h[i];
                }
                prepared[s] = Some((p, composite, phase));
            }
        }
        for l in &mut logits {
            softmax_lanes(&mut l[..m], one);
        }
        for (s, &lane) in lanes.iter().enumerate() {
            let (t, step) = (trials[lane].as_mut().expect("an arm with a trial"), steps[lane].as_ref().expect("and a step"));
            if let Some((p, composite, phase)) = &prepared[s] {
                // (Plain loops: a closure handed to a std function is compiled apart from the
                // instruction-set dispatch.)
                let mut h = [[0.0; MAX_MODULES]; 2];
                for (h, l) in h.iter_mut().zip(&logits) {
                    for i in 0..m {
                        h[i] = l[i].0[s];
                    }
                }
                let [prior, posterior] = h;
                let tr = transition(t, step, *composite, &self.cells[lane], &self.next_cells[lane], next(s, t, step));
                self.runs[lane / arms].learner.apply(&tr, p, &prior, &posterior, *phase);
            }
            let next_module = next(s, t, step);
            self.end_step(lane, t, step, next_module);
        }
    }

    /// A learnt step's counts, and its trial ended or moved on to `next_module` at y.
    #[inline(always)]
    fn end_step(&mut self, lane: usize, t: &mut Trial, step: &Step, next_module: Option<usize>) {
        let arms = self.exp.schedule.arms;
        let r = lane / arms;
        let run = &mut self.runs[r];
        let outcome = step.outcome;
        run.agent_steps += 1;
        run.counts.steps += 1;
        if outcome.augm != t.augm {
            run.arrivals[t.task * AUGM_STATES + t.augm as usize] += 1;
        }
        if outcome.ends_trial() {
            self.active[r] -= 1;
            if run.cycle_ended(self.active[r]) {
                self.boundary = true;
            }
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
        } else {
            t.module = next_module.expect("drawn for a non-terminal step");
            self.cells[lane] = self.next_cells[lane];
        }
    }
}

/// The learner's view of step `step` of trial `t`, from cells x to y.
#[inline(always)]
fn transition<'a>(t: &Trial, step: &Step, composite: bool, x: &'a Cells, y: &'a Cells, next_module: Option<usize>) -> Transition<'a> {
    Transition {
        task: t.task,
        composite,
        augm: t.augm,
        next_augm: step.outcome.augm,
        module: t.module,
        actions: t.actions,
        x,
        reward: step.reward,
        terminated: step.outcome.terminated,
        y,
        next_module,
        counterfactual: step.counterfactual,
    }
}
