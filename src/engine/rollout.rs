//! The one rollout loop that training and greedy evaluation share, and the rules of a trial
//! (SPEC §2): commanding an arm, the event its period ends in, advancing the augmenting
//! bits, the payoff, termination against truncation, and parking an idle lane.
//!
//! [`period`] is one control period of a batch of lanes: idle lanes start trials, every
//! trial's actions are chosen, the physics runs, every trial advances, the policy sees the
//! steps, and finished trials end. What differs between training and evaluation — where
//! trials come from, how module and actions are chosen (Boltzmann or greedy), what is done
//! with a step (learn, or count) — is the [`Policy`].

use crate::arm::lanes::{ArmBatch, LaneKernel};
use crate::arm::sampler::NoFreeStart;
use crate::arm::world::DESTINATIONS;
use crate::arm::Event;
use crate::cmac::ACTIONS;
use crate::experiment::Experiment;
use crate::learner::{Architecture, Counterfactual};
use crate::tasks::{self, Outcome, Rewards, StepEnd, StepLimits, Task};

/// The label mask of every destination.
const ALL_DESTINATIONS: u8 = (1 << DESTINATIONS) - 1;

/// A trial in progress on one lane.
#[derive(Clone, Debug, PartialEq)]
pub struct Trial {
    /// The task's index in the experiment's task list.
    pub task: usize,
    /// The augmenting bits u.
    pub augm: u8,
    /// Steps taken so far.
    pub steps: u32,
    /// sel(t): the module that chooses this step's actions.
    pub module: usize,
    /// a_j, the action index of each joint this step.
    pub actions: [usize; 2],
}

impl Trial {
    pub fn new(task: usize, module: usize) -> Self {
        Trial { task, augm: 0, steps: 0, module, actions: [0; 2] }
    }
}

/// What one step of a trial came to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    pub end: StepEnd,
    /// The bits after the step and whether it terminated or truncated the trial.
    pub outcome: Outcome,
    /// The payoff R.
    pub reward: f32,
    /// The destinations the hand entered (bit k for D_k; [`TrialRules::labelled`] only,
    /// else just the arrival's).
    pub labels: u8,
    /// The step as each module of a reward machine sees it ([`TrialRules::labelled`] only).
    pub counterfactual: Option<Counterfactual>,
}

/// The rules of an experiment's trials: its tasks, step limits, rewards and action set.
pub struct TrialRules {
    pub tasks: Vec<Task>,
    limits: StepLimits,
    rewards: Rewards,
    actions: [f32; ACTIONS],
    /// Whether every destination's entry is recorded (the events of a reward machine).
    labelled: bool,
}

impl TrialRules {
    /// The rules of `exp`'s trials, the entries of every destination recorded where its
    /// learner is a reward machine.
    pub fn new(exp: &Experiment) -> Self {
        TrialRules {
            tasks: exp.tasks(),
            limits: exp.step_limits.clone(),
            rewards: exp.rewards.clone(),
            actions: exp.actions,
            labelled: exp.learner.architecture == Architecture::RewardMachine,
        }
    }

    /// The same rules with every destination's entry recorded (or not): the physics and
    /// payoffs are unchanged, a labelled destination never ends a period.
    pub fn labelled(mut self, labelled: bool) -> Self {
        self.labelled = labelled;
        self
    }

    /// The action set of each joint (rad).
    pub fn actions(&self) -> [f32; ACTIONS] {
        self.actions
    }

    /// Writes `trial`'s commands into lane `lane`: the position changes of its actions, and
    /// an arrival mask with only the current subtask's destination (reaching another does
    /// nothing).
    #[inline]
    pub fn command(&self, batch: &mut ArmBatch, lane: usize, trial: &Trial) {
        batch.cmd1[lane] = self.actions[trial.actions[0]];
        batch.cmd2[lane] = self.actions[trial.actions[1]];
        batch.arrival_mask[lane] = 1 << self.tasks[trial.task].current(trial.augm).expect("a trial in progress has a subtask");
        batch.label_mask[lane] = if self.labelled { ALL_DESTINATIONS } else { 0 };
    }

    /// After the physics: the step's end (from the lane's event), the trial's outcome under
    /// its step limit (`trial.steps` counts this step), and the payoff at the state reached.
    /// The bits in `trial` are left as they were (the update needs u; [`period`] sets u').
    #[inline]
    pub fn step(&self, batch: &ArmBatch, lane: usize, trial: &mut Trial) -> Step {
        let end = step_end(batch.event[lane]);
        trial.steps += 1;
        let task = &self.tasks[trial.task];
        let outcome = tasks::advance(task, trial.augm, end, trial.steps, self.limits.of(task));
        let speeds = [batch.thd1[lane], batch.thd2[lane]];
        let reward = self.rewards.payoff(end, speeds);
        let labels = batch.labels[lane];
        let counterfactual = self.labelled.then(|| Counterfactual {
            collided: matches!(end, StepEnd::Collided { .. }),
            labels,
            entry: self.rewards.entry(batch.label_speed[lane], speeds),
            moving: self.rewards.payoff(StepEnd::Moving, speeds),
        });
        Step { end, outcome, reward, labels, counterfactual }
    }
}

/// The step's end as the tasks see it. A non-finite state (never seen with sane gains) ends
/// the trial like a collision of both links.
pub fn step_end(code: u8) -> StepEnd {
    match Event::from_code(code) {
        None => StepEnd::Moving,
        Some(Event::Arrival { .. }) => StepEnd::Arrived,
        Some(Event::Collision(c)) => StepEnd::Collided { link1: c.link1, link2: c.link2 },
        Some(Event::NonFinite) => StepEnd::Collided { link1: true, link2: true },
    }
}

/// Parks an idle lane where it collides at once (θ1 = 0 is inside the pedestal), so that it
/// costs one substep and never holds its chunk back.
#[inline]
pub fn park(batch: &mut ArmBatch, lane: usize) {
    batch.set_state(lane, [0.0; 4]);
    batch.cmd1[lane] = 0.0;
    batch.cmd2[lane] = 0.0;
    batch.arrival_mask[lane] = 0;
    batch.label_mask[lane] = 0;
}

/// What differs between training and greedy evaluation.
pub trait Policy {
    type Error: From<NoFreeStart>;

    /// A new trial for idle lane `lane`, its start state written into `batch`, or `None`
    /// when the lane has nothing left to do.
    fn start(&mut self, lane: usize, batch: &mut ArmBatch) -> Result<Option<Trial>, Self::Error>;

    /// Sets the actions (and the module, where the policy chooses it now) of every lane
    /// with a trial.
    fn choose(&mut self, trials: &mut [Option<Trial>]) -> Result<(), Self::Error>;

    /// Sees the steps just taken: `steps[lane]` is set for every lane with a trial, whose
    /// `augm` is still u (the bits before the step). A policy that chooses the next module
    /// now sets `trial.module`.
    fn after(&mut self, trials: &mut [Option<Trial>], steps: &[Option<Step>], batch: &ArmBatch) -> Result<(), Self::Error>;
}

/// The trials of a batch's lanes and their last steps (allocated once per batch).
#[derive(Clone, Debug, Default)]
pub struct Lanes {
    pub trials: Vec<Option<Trial>>,
    steps: Vec<Option<Step>>,
}

impl Lanes {
    pub fn new(len: usize) -> Self {
        Lanes { trials: vec![None; len], steps: vec![None; len] }
    }

    pub fn len(&self) -> usize {
        self.trials.len()
    }

    pub fn is_empty(&self) -> bool {
        self.trials.is_empty()
    }
}

/// One control period of `batch` (SPEC §5): idle lanes start trials, every lane with a trial
/// is commanded and the others parked, the physics runs, every trial advances, `policy`
/// sees the steps, and trials that terminated or truncated end. Returns whether any lane
/// had a trial.
#[inline(always)]
pub fn period<P: Policy>(
    rules: &TrialRules,
    kernel: &LaneKernel,
    batch: &mut ArmBatch,
    lanes: &mut Lanes,
    policy: &mut P,
) -> Result<bool, P::Error> {
    let mut any = false;
    for (lane, trial) in lanes.trials.iter_mut().enumerate() {
        if trial.is_none() {
            *trial = policy.start(lane, batch)?;
        }
        any |= trial.is_some();
    }
    if !any {
        return Ok(false);
    }
    policy.choose(&mut lanes.trials)?;
    for (lane, trial) in lanes.trials.iter().enumerate() {
        match trial {
            Some(t) => rules.command(batch, lane, t),
            None => park(batch, lane),
        }
    }
    // Idle lanes are parked; with few trials left only theirs run (the width-1 path).
    kernel.step_some(batch, |lane| lanes.trials[lane].is_some());
    for (lane, (trial, step)) in lanes.trials.iter_mut().zip(&mut lanes.steps).enumerate() {
        *step = trial.as_mut().map(|t| rules.step(batch, lane, t));
    }
    policy.after(&mut lanes.trials, &lanes.steps, batch)?;
    for (trial, step) in lanes.trials.iter_mut().zip(&lanes.steps) {
        if let (Some(t), Some(s)) = (trial.as_mut(), step) {
            if s.outcome.ends_trial() {
                *trial = None;
            } else {
                t.augm = s.outcome.augm;
            }
        }
    }
    Ok(true)
}
