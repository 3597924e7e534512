//! Greedy evaluation and the decomposition measure (SPEC §4.3).
//!
//! The greedy success rate of a task runs the argmax module of g(task, augm) and the argmax
//! actions from a fixed set of held-out start states — the same for every seed and variant
//! (stream `EVAL_SEED`) — with sensor noise if the experiment has it. It runs through the
//! same rollout loop as training ([`rollout::period`]) with a greedy policy, and gets its
//! Q-values through the Q-evaluation interface ([`QSource`]) in one batch per period.

use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::rollout::{self, Lanes, Policy, Step, Trial, TrialRules};
use super::{encoder_of, observe};
use crate::arm::lanes::{ArmBatch, LaneKernel};
use crate::arm::sampler::{self, NoFreeStart};
use crate::cmac::{q_row, CpuQ, QSource, ACTIONS};
use crate::experiment::Experiment;
use crate::learner::{argmax, Learner};
use crate::rng::stream;
use crate::tasks::Task;

/// Master seed of the held-out start states and the evaluation's sensor noise.
pub const EVAL_SEED: u64 = 0x5EED_E7A1_0000_0001;

/// A stable id of a task's stage sequence, for evaluation streams.
fn task_code(task: &Task) -> u64 {
    task.stages.iter().fold(1u64, |c, &s| c * 4 + s as u64)
}

/// Held-out start state k of trials whose first destination is `first`.
pub fn held_out_start(exp: &Experiment, first: u8, k: usize) -> Result<[f64; 4], NoFreeStart> {
    sampler::start_state(&mut stream(EVAL_SEED, &[first as u64, k as u64]), &exp.arm, &exp.world, first)
}

/// The sensor-noise stream of held-out trial k of `task`.
pub fn held_out_noise(task: &Task, k: usize) -> Xoshiro256PlusPlus {
    stream(EVAL_SEED, &[1000 + task_code(task), k as u64])
}

/// The greedy choice of row `row` of a batch of Q-values (laid out as
/// [`QSource::q_values`] writes them) in a trial of task `task` at bits `augm`: the gating's
/// argmax module, and that module's argmax action per joint.
#[inline]
pub fn greedy_choice(learner: &Learner, q: &[f32], row: usize, task: usize, augm: u8) -> (usize, [usize; 2]) {
    let module = learner.greedy_module(task, augm);
    let m = learner.q.modules();
    (module, [0, 1].map(|j| argmax(q_row(q, m, row, module, j))))
}

/// Why a greedy evaluation failed: no start state, or the Q-value source.
#[derive(Debug, thiserror::Error)]
pub enum EvalError<E: std::error::Error + 'static> {
    #[error(transparent)]
    NoFreeStart(#[from] NoFreeStart),
    #[error(transparent)]
    Source(E),
}

/// What a greedy evaluation of one task found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TaskEval {
    pub successes: usize,
    pub trials: usize,
    /// The states of each recorded trial, from its start to its last step (see
    /// [`evaluate_task`]'s `record`).
    pub trajectories: Vec<Vec<[f32; 4]>>,
    /// Per recorded trial and step, the bits and the module that chose its actions: step k
    /// moved the arm from `trajectories[i][k]` to `trajectories[i][k + 1]`.
    pub controls: Vec<Vec<Control>>,
    /// Per recorded trial, whether it succeeded.
    pub succeeded: Vec<bool>,
}

/// Who was in control of one step of a greedy trial.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Control {
    /// The augmenting bits u before the step (the stage: `Task::stage(augm)`).
    pub augm: u8,
    /// The Q-module that chose the step's actions (the gating's argmax for (task, u)).
    pub module: usize,
}

impl TaskEval {
    pub fn rate(&self) -> f64 {
        self.successes as f64 / self.trials.max(1) as f64
    }
}

/// The greedy policy over one task's held-out starts: lane k runs start k once.
struct Greedy<'a, S: QSource> {
    exp: &'a Experiment,
    learner: &'a Learner,
    source: &'a mut S,
    task: usize,
    first: u8,
    noise: Vec<Xoshiro256PlusPlus>,
    started: Vec<bool>,
    /// Each lane's current observation.
    observations: Vec<[f32; 4]>,
    /// The observations of the lanes with a trial, in lane order, and their Q-values.
    batch_observations: Vec<[f32; 4]>,
    q: Vec<f32>,
    successes: usize,
    /// Lanes below this are recorded.
    record: usize,
    trajectories: Vec<Vec<[f32; 4]>>,
    controls: Vec<Vec<Control>>,
    succeeded: Vec<bool>,
}

impl<S: QSource> Policy for Greedy<'_, S> {
    type Error = EvalError<S::Error>;

    fn start(&mut self, lane: usize, batch: &mut ArmBatch) -> Result<Option<Trial>, Self::Error> {
        if self.started[lane] {
            return Ok(None);
        }
        self.started[lane] = true;
        let z = held_out_start(self.exp, self.first, lane)?.map(|v| v as f32);
        batch.set_state(lane, z);
        if lane < self.record {
            self.trajectories[lane].push(z);
        }
        self.observations[lane] = observe(z, self.exp.learner.sensor_noise, &mut self.noise[lane]);
        Ok(Some(Trial::new(self.task, 0)))
    }

    fn choose(&mut self, trials: &mut [Option<Trial>]) -> Result<(), Self::Error> {
        self.batch_observations.clear();
        self.batch_observations.extend(trials.iter().zip(&self.observations).filter(|(t, _)| t.is_some()).map(|(_, o)| *o));
        self.source.q_values(&self.learner.q, &self.batch_observations, &mut self.q).map_err(EvalError::Source)?;
        for (i, t) in trials.iter_mut().flatten().enumerate() {
            (t.module, t.actions) = greedy_choice(self.learner, &self.q, i, t.task, t.augm);
        }
        Ok(())
    }

    fn after(&mut self, trials: &mut [Option<Trial>], steps: &[Option<Step>], batch: &ArmBatch) -> Result<(), Self::Error> {
        for (lane, step) in steps.iter().enumerate().take(trials.len()) {
            let Some(step) = step else { continue };
            if lane < self.record {
                self.trajectories[lane].push(batch.state(lane));
                if let Some(t) = &trials[lane] {
                    self.controls[lane].push(Control { augm: t.augm, module: t.module });
                }
            }
            if step.outcome.ends_trial() {
                self.successes += step.outcome.success as usize;
                if lane < self.record {
                    self.succeeded[lane] = step.outcome.success;
                }
            } else {
                self.observations[lane] = observe(batch.state(lane), self.exp.learner.sensor_noise, &mut self.noise[lane]);
            }
        }
        Ok(())
    }
}

/// Greedy evaluation of task `ti` of the experiment from its `exp.eval_starts` held-out
/// starts, with Q-values from `source` (already loaded with `learner`'s weights); the states
/// of the trials from the first `record` starts are kept.
pub fn evaluate_task<S: QSource>(
    exp: &Experiment,
    learner: &Learner,
    source: &mut S,
    ti: usize,
    record: usize,
) -> Result<TaskEval, EvalError<S::Error>> {
    // Evaluation needs no events but the arrivals (a reward machine's are for learning).
    let rules = TrialRules::new(exp).labelled(false);
    let kernel = LaneKernel::new(&exp.arm, Some(&exp.world));
    let n = exp.eval_starts;
    let task = &rules.tasks[ti];
    let record = record.min(n);
    let mut policy = Greedy {
        exp,
        learner,
        source,
        task: ti,
        first: task.stages[0],
        noise: (0..n).map(|k| held_out_noise(task, k)).collect(),
        started: vec![false; n],
        observations: vec![[0.0; 4]; n],
        batch_observations: Vec::with_capacity(n),
        q: Vec::new(),
        successes: 0,
        record,
        trajectories: vec![Vec::new(); record],
        controls: vec![Vec::new(); record],
        succeeded: vec![false; record],
    };
    let mut batch = ArmBatch::new(n);
    let mut lanes = Lanes::new(n);
    while rollout::period(&rules, &kernel, &mut batch, &mut lanes, &mut policy)? {}
    Ok(TaskEval {
        successes: policy.successes,
        trials: n,
        trajectories: policy.trajectories,
        controls: policy.controls,
        succeeded: policy.succeeded,
    })
}

/// The random policy over one task's held-out starts: uniform actions from a stream of its
/// own, the same starts and noise-free bookkeeping as the greedy evaluation.
struct Random {
    exp: Experiment,
    task: usize,
    first: u8,
    rng: Xoshiro256PlusPlus,
    started: Vec<bool>,
    successes: usize,
}

impl Policy for Random {
    type Error = NoFreeStart;

    fn start(&mut self, lane: usize, batch: &mut ArmBatch) -> Result<Option<Trial>, NoFreeStart> {
        if self.started[lane] {
            return Ok(None);
        }
        self.started[lane] = true;
        batch.set_state(lane, held_out_start(&self.exp, self.first, lane)?.map(|v| v as f32));
        Ok(Some(Trial::new(self.task, 0)))
    }

    fn choose(&mut self, trials: &mut [Option<Trial>]) -> Result<(), NoFreeStart> {
        for t in trials.iter_mut().flatten() {
            t.actions = [0, 1].map(|_| ((crate::rng::uniform(&mut self.rng) * ACTIONS as f64) as usize).min(ACTIONS - 1));
        }
        Ok(())
    }

    fn after(&mut self, _: &mut [Option<Trial>], steps: &[Option<Step>], _: &ArmBatch) -> Result<(), NoFreeStart> {
        self.successes += steps.iter().flatten().filter(|s| s.outcome.success).count();
        Ok(())
    }
}

/// The success rate of the uniformly random policy on each task from the held-out starts
/// (the floor a learnt policy is measured against), with actions from stream `seed`.
pub fn random_success(exp: &Experiment, seed: u64) -> Result<Vec<f64>, NoFreeStart> {
    // Evaluation needs no events but the arrivals (a reward machine's are for learning).
    let rules = TrialRules::new(exp).labelled(false);
    let kernel = LaneKernel::new(&exp.arm, Some(&exp.world));
    let n = exp.eval_starts;
    (0..rules.tasks.len())
        .map(|ti| {
            let mut policy = Random {
                exp: exp.clone(),
                task: ti,
                first: rules.tasks[ti].stages[0],
                rng: stream(seed, &[ti as u64]),
                started: vec![false; n],
                successes: 0,
            };
            let mut batch = ArmBatch::new(n);
            let mut lanes = Lanes::new(n);
            while rollout::period(&rules, &kernel, &mut batch, &mut lanes, &mut policy)? {}
            Ok(policy.successes as f64 / n as f64)
        })
        .collect()
}

/// [`evaluate_task`] with Q-values from the CPU.
pub fn evaluate_task_cpu(exp: &Experiment, learner: &Learner, ti: usize, record: usize) -> Result<TaskEval, NoFreeStart> {
    evaluate_task(exp, learner, &mut CpuQ::new(encoder_of(exp)), ti, record).map_err(on_cpu)
}

/// An evaluation error on the CPU, whose source cannot fail: no free start.
fn on_cpu(e: EvalError<std::convert::Infallible>) -> NoFreeStart {
    match e {
        EvalError::NoFreeStart(e) => e,
        EvalError::Source(never) => match never {},
    }
}

/// Greedy success rate of each task of the experiment, with Q-values from `source`.
pub fn greedy_success_with<S: QSource>(exp: &Experiment, learner: &Learner, source: &mut S) -> Result<Vec<f64>, EvalError<S::Error>> {
    source.load(&learner.q).map_err(EvalError::Source)?;
    (0..exp.tasks().len()).map(|ti| evaluate_task(exp, learner, source, ti, 0).map(|e| e.rate())).collect()
}

/// Greedy success rate of each task, with Q-values from the CPU.
pub fn greedy_success(exp: &Experiment, learner: &Learner) -> Result<Vec<f64>, NoFreeStart> {
    greedy_success_with(exp, learner, &mut CpuQ::new(encoder_of(exp))).map_err(on_cpu)
}

/// Which device computes the Q-values of greedy evaluation and of the report's surfaces.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The SIMD CPU path (the default).
    #[default]
    Cpu,
    /// The WGSL kernel through wgpu (a build with `--features gpu` and an adapter).
    Gpu,
}

/// Why an evaluation on a backend failed.
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    #[error("backend gpu: this cqlarm was built without the gpu feature (cargo build --release --features gpu)")]
    NotBuilt,
    #[error(transparent)]
    NoFreeStart(#[from] NoFreeStart),
    #[cfg(feature = "gpu")]
    #[error(transparent)]
    Gpu(#[from] crate::gpu::GpuError),
}

impl Backend {
    /// Whether this build can run the backend (gpu needs the `gpu` feature), so that a
    /// command can refuse `--backend gpu` before any work rather than after.
    pub fn check(self) -> Result<(), BackendError> {
        match self {
            Backend::Gpu if !cfg!(feature = "gpu") => Err(BackendError::NotBuilt),
            _ => Ok(()),
        }
    }
}

/// Q-values on a backend, for one learner after another: the GPU device and kernel are built
/// once and the weights uploaded per learner (rebuilt only for another module count or
/// CMAC coding).
pub struct Evaluator {
    backend: Backend,
    #[cfg(feature = "gpu")]
    gpu: Option<(usize, [f32; 4], [f32; 4], crate::gpu::GpuQ)>,
}

impl Evaluator {
    pub fn new(backend: Backend) -> Result<Self, BackendError> {
        backend.check()?;
        Ok(Evaluator {
            backend,
            #[cfg(feature = "gpu")]
            gpu: None,
        })
    }

    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// The GPU source for `learner` of `exp`, with its weights loaded.
    #[cfg(feature = "gpu")]
    fn gpu(&mut self, exp: &Experiment, learner: &Learner) -> Result<&mut crate::gpu::GpuQ, BackendError> {
        let encoder = encoder_of(exp);
        let (lo, inv) = encoder.constants();
        let m = learner.q.modules();
        let reuse = matches!(&self.gpu, Some((gm, glo, ginv, _)) if *gm == m && *glo == lo && *ginv == inv);
        if !reuse {
            self.gpu = Some((m, lo, inv, crate::gpu::GpuQ::new(&encoder, &learner.q)?));
        }
        let gpu = &mut self.gpu.as_mut().expect("just made").3;
        QSource::load(gpu, &learner.q)?;
        Ok(gpu)
    }

    /// Greedy success rate of each task of `exp` for `learner`.
    pub fn greedy_success(&mut self, exp: &Experiment, learner: &Learner) -> Result<Vec<f64>, BackendError> {
        match self.backend {
            Backend::Cpu => Ok(greedy_success(exp, learner)?),
            #[cfg(feature = "gpu")]
            Backend::Gpu => {
                let gpu = self.gpu(exp, learner)?;
                (0..exp.tasks().len())
                    .map(|ti| {
                        evaluate_task(exp, learner, gpu, ti, 0).map(|e| e.rate()).map_err(|e| match e {
                            EvalError::NoFreeStart(e) => BackendError::NoFreeStart(e),
                            EvalError::Source(e) => BackendError::Gpu(e),
                        })
                    })
                    .collect()
            }
            #[cfg(not(feature = "gpu"))]
            Backend::Gpu => Err(BackendError::NotBuilt),
        }
    }

    /// The Q-values of `states` for every module, joint and action of `learner`, laid out
    /// `[state][module][joint][OUT_STRIDE]`.
    pub fn q_values(&mut self, exp: &Experiment, learner: &Learner, states: &[[f32; 4]]) -> Result<Vec<f32>, BackendError> {
        let mut out = Vec::new();
        match self.backend {
            Backend::Cpu => {
                let Ok(()) = CpuQ::new(encoder_of(exp)).q_values(&learner.q, states, &mut out);
            }
            #[cfg(feature = "gpu")]
            Backend::Gpu => QSource::q_values(self.gpu(exp, learner)?, &learner.q, states, &mut out)?,
            #[cfg(not(feature = "gpu"))]
            Backend::Gpu => return Err(BackendError::NotBuilt),
        }
        Ok(out)
    }
}

/// The decomposition a learner has found (SPEC §4.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decomposition {
    /// m(T_i) = argmax g(T_i, 0), 1-based, per elemental task.
    pub module_of: Vec<usize>,
    /// Whether the m(T_i) are distinct.
    pub distinct: bool,
    /// Per composite task: argmax g(C, u_k) equals m(T of stage k) at every stage, and the
    /// m(T_i) are distinct.
    pub decomposed: Vec<bool>,
}

/// The decomposition of SPEC §4.3; for an architecture without a gating to decompose with
/// (`monolithic`, or `reward-machine`, which is told it), `decomposed` is empty.
pub fn decomposition(exp: &Experiment, learner: &Learner) -> Decomposition {
    let module_of: Vec<usize> = (0..exp.elemental.len()).map(|i| learner.greedy_module(i, 0)).collect();
    let mut sorted = module_of.clone();
    sorted.sort_unstable();
    sorted.dedup();
    let distinct = sorted.len() == module_of.len();
    let decomposed = if !learner.gated() { &[][..] } else { &exp.composite[..] }
        .iter()
        .enumerate()
        .map(|(ci, task)| {
            let ti = exp.elemental.len() + ci;
            distinct
                && task
                    .stages
                    .iter()
                    .zip(task.stage_augms())
                    .all(|(&dest, u)| exp.elemental_index(dest).is_some_and(|e| learner.greedy_module(ti, u) == module_of[e]))
        })
        .collect();
    Decomposition { module_of: module_of.iter().map(|m| m + 1).collect(), distinct, decomposed }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Scale;

    /// The floor the learnt policy is measured against is the uniform policy: each joint's
    /// 11 actions drawn equally often and independently of the other joint's (a policy that
    /// holds still, or one that favours an action, would make a weaker floor).
    #[test]
    fn the_random_policy_draws_every_action_uniformly_and_independently() {
        let exp = Experiment::preset("baseline", Scale::Quick).unwrap();
        let mut policy = Random { exp, task: 0, first: 0, rng: stream(7, &[0]), started: vec![], successes: 0 };
        let mut trials = vec![Some(Trial::new(0, 0)); 8];
        let mut counts = [[0usize; ACTIONS]; 2];
        let mut pairs = [[0usize; ACTIONS]; ACTIONS];
        let draws = 2_750; // × 8 trials = 22,000 per joint: 2,000 per action expected
        for _ in 0..draws {
            policy.choose(&mut trials).unwrap();
            for t in trials.iter().flatten() {
                counts[0][t.actions[0]] += 1;
                counts[1][t.actions[1]] += 1;
                pairs[t.actions[0]][t.actions[1]] += 1;
            }
        }
        // Pearson's χ² against uniform, 10 degrees of freedom: 29.6 is its 0.999 quantile.
        let expected = (draws * 8) as f64 / ACTIONS as f64;
        for joint in counts {
            let chi2: f64 = joint.iter().map(|&c| (c as f64 - expected).powi(2) / expected).sum();
            assert!(chi2 < 29.6, "joint's actions not uniform: χ² = {chi2:.1}, counts {joint:?}");
        }
        // Independence of the two joints: χ² over the 121 pairs, 100 degrees of freedom
        // (149.4 is its 0.999 quantile).
        let expected_pair = (draws * 8) as f64 / (ACTIONS * ACTIONS) as f64;
        let chi2: f64 = pairs.iter().flatten().map(|&c| (c as f64 - expected_pair).powi(2) / expected_pair).sum();
        assert!(chi2 < 149.4, "the joints' actions are not independent: χ² = {chi2:.1}");
    }
}
