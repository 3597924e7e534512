//! `cqlarm train`: one learner's training into a run directory (SPEC §4.1, §7), and the
//! summary that `train` and `eval` report.

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::engine::eval::{decomposition, greedy_success_with, source, Backend};
use crate::engine::{CycleMetrics, Engine};
use crate::experiment::Experiment;
use crate::learner::Learner;
use crate::output::{Manifest, OutputError, RunDir};

/// Checkpoints are written every this many cycles, and after the last.
pub const CHECKPOINT_EVERY: u32 = 10;

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub seed: u64,
    pub ablation: String,
    /// Greedy success on the held-out start states, per task.
    pub greedy_success: serde_json::Map<String, serde_json::Value>,
    /// m(T_i) = argmax g(T_i, 0), 1-based.
    pub module_of: serde_json::Map<String, serde_json::Value>,
    /// Whether each composite task is decomposed (SPEC §4.3).
    pub decomposed: serde_json::Map<String, serde_json::Value>,
    pub held_out_starts: usize,
    /// Whether the learning diverged: a Q weight became infinite or NaN.
    pub diverged: bool,
    pub cycles: u32,
    pub agent_steps: u64,
    /// Wall time of the training (not the evaluation), s.
    pub seconds: f64,
    pub agent_steps_per_second: f64,
}

impl Summary {
    /// Evaluates a learner (greedy success, decomposition) into a summary, on the CPU.
    pub fn evaluate(exp: &Experiment, learner: &Learner, seed: u64, cycles: u32, agent_steps: u64, seconds: f64) -> Self {
        Self::evaluate_on(Backend::Cpu, exp, learner, seed, cycles, agent_steps, seconds).expect("the CPU path does not fail")
    }

    /// The same with the Q-values of greedy evaluation computed on `backend`.
    pub fn evaluate_on(
        backend: Backend,
        exp: &Experiment,
        learner: &Learner,
        seed: u64,
        cycles: u32,
        agent_steps: u64,
        seconds: f64,
    ) -> Result<Self, String> {
        let tasks = exp.tasks();
        let success = greedy_success_with(exp, learner, source(backend, exp, learner)?.as_mut())?;
        let d = decomposition(exp, learner);
        let greedy_success = tasks.iter().zip(&success).map(|(t, s)| (t.name.clone(), serde_json::json!(s))).collect();
        let module_of = exp.elemental.iter().zip(&d.module_of).map(|(t, m)| (t.name.clone(), serde_json::json!(m))).collect();
        let decomposed = exp.composite.iter().zip(&d.decomposed).map(|(t, b)| (t.name.clone(), serde_json::json!(b))).collect();
        Ok(Summary {
            seed,
            ablation: exp.ablation.name().into(),
            greedy_success,
            module_of,
            decomposed,
            held_out_starts: exp.eval_starts,
            diverged: !learner.q.max_abs().is_finite(),
            cycles,
            agent_steps,
            seconds,
            agent_steps_per_second: if seconds > 0.0 { agent_steps as f64 / seconds } else { 0.0 },
        })
    }
}

/// Progress after a cycle: the cycle's metrics and the totals so far.
pub struct Progress<'a> {
    pub metrics: &'a CycleMetrics,
    pub cycles_total: u32,
    pub agent_steps: u64,
    pub seconds: f64,
}

/// Trains one learner into a new run directory `out`; `progress` is called after every cycle.
pub fn train(exp: &Experiment, seed: u64, out: &Path, mut progress: impl FnMut(&Progress)) -> Result<Summary, OutputError> {
    let dir = RunDir::create(out)?;
    dir.write_json("manifest.json", &Manifest::new(exp, seed))?;
    let start = Instant::now();
    let mut engine = Engine::new(exp.clone(), &[seed]);
    let mut rows = Vec::new();
    while !engine.finished() {
        for (_, m) in engine.run_cycle() {
            rows.push(m);
        }
        let run = &engine.runs[0];
        dir.record_cycle(exp, run, &rows, CHECKPOINT_EVERY)?;
        progress(&Progress {
            metrics: rows.last().expect("a cycle ran"),
            cycles_total: exp.schedule.cycles(),
            agent_steps: run.agent_steps,
            seconds: start.elapsed().as_secs_f64(),
        });
    }
    let seconds = start.elapsed().as_secs_f64();
    let run = &engine.runs[0];
    let summary = Summary::evaluate(exp, &run.learner, seed, run.cycles_done, run.agent_steps, seconds);
    dir.write_json("summary.json", &summary)?;
    Ok(summary)
}

/// Greedy evaluation of a saved run (its latest checkpoint) on `starts` held-out states per
/// task, with the Q-values on `backend`.
pub fn evaluate_dir(path: &Path, starts: Option<usize>, backend: Backend) -> Result<Summary, String> {
    let dir = RunDir::open(path);
    let manifest = dir.read_manifest().map_err(|e| e.to_string())?;
    let mut exp = manifest.experiment;
    if let Some(n) = starts {
        exp.eval_starts = n;
    }
    let (run, _) = dir.read_checkpoint(&exp).map_err(|e| e.to_string())?;
    Summary::evaluate_on(backend, &exp, &run.learner, manifest.seed, run.cycles_done, run.agent_steps, 0.0)
}
