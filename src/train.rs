//! `cqlarm train` and `cqlarm eval`: one learner's training into a run directory (SPEC §4.1,
//! §7), and the greedy evaluation of a saved one.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;
use std::time::Instant;

use crate::engine::eval::{Backend, BackendError, Evaluator};
use crate::engine::{CycleMetrics, Engine, EngineError, MetricsTable};
use crate::experiment::{limits, Experiment, ExperimentError};
use crate::rundir::{Manifest, OutputError, RunDir, CHECKPOINT_EVERY};
use crate::summary::{Summary, Work};

/// Why a training or an evaluation failed.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Engine(#[from] EngineError),
    #[error(transparent)]
    Backend(#[from] BackendError),
    #[error("{path}: its manifest's experiment cannot run: {source}")]
    Manifest { path: String, source: ExperimentError },
    #[error("starts must be between 1 and {max}, got {got}")]
    Starts { got: usize, max: usize },
}

/// Progress after a cycle: the cycle's metrics and the totals so far.
pub struct Progress<'a> {
    pub metrics: &'a CycleMetrics,
    pub cycles_total: u32,
    pub agent_steps: u64,
    pub seconds: f64,
}

impl Progress<'_> {
    /// Agent steps per second so far.
    pub fn agent_steps_per_second(&self) -> f64 {
        crate::summary::per_second(self.agent_steps, self.seconds)
    }
}

/// Trains one learner into a new run directory `out`; `progress` is called after every cycle.
pub fn train(exp: &Experiment, seed: u64, out: &Path, progress: impl FnMut(&Progress) + Send) -> Result<Summary, TrainError> {
    let dir = RunDir::create(out)?;
    dir.write_json("manifest.json", &Manifest::new(exp, seed))?;
    let start = Instant::now();
    let mut engine = Engine::new(exp.clone(), &[seed]);
    let rows = Mutex::new(Vec::new());
    let progress = Mutex::new(progress);
    crate::engine::run_engines(std::slice::from_mut(&mut engine), None, &AtomicBool::new(false), |b| -> Result<(), TrainError> {
        let mut rows = rows.lock().expect("one worker");
        rows.push(b.metrics);
        dir.record_cycle(exp, b.run, &rows, CHECKPOINT_EVERY, b.last)?;
        (progress.lock().expect("one worker"))(&Progress {
            metrics: rows.last().expect("just pushed"),
            cycles_total: exp.schedule.cycles(),
            agent_steps: b.run.agent_steps,
            seconds: start.elapsed().as_secs_f64(),
        });
        Ok(())
    })?;
    let rows = rows.into_inner().expect("one worker");
    let seconds = start.elapsed().as_secs_f64();
    let run = &engine.runs[0];
    let work = Work { seed, cycles: run.cycles_done, agent_steps: run.agent_steps, seconds };
    let summary = Summary::evaluate(&mut Evaluator::new(Backend::Cpu)?, exp, &run.learner, work, &MetricsTable::of_rows(exp, &rows))?;
    dir.write_json("summary.json", &summary)?;
    Ok(summary)
}

/// Greedy evaluation of a saved run (its latest checkpoint) on `starts` held-out states per
/// task, with the Q-values on `backend`. The manifest's experiment is validated first.
pub fn evaluate_dir(path: &Path, starts: Option<usize>, backend: Backend) -> Result<Summary, TrainError> {
    let mut evaluator = Evaluator::new(backend)?;
    let dir = RunDir::open(path);
    let manifest = dir.read_manifest()?;
    let mut exp = manifest.experiment;
    if let Some(n) = starts {
        if n == 0 || n > limits::EVAL_STARTS {
            return Err(TrainError::Starts { got: n, max: limits::EVAL_STARTS });
        }
        exp.eval_starts = n;
    }
    exp.validate().map_err(|source| TrainError::Manifest { path: crate::rundir::shown_path(path), source })?;
    let (run, rows) = dir.read_checkpoint(&exp)?;
    let work = Work { seed: manifest.seed, cycles: run.cycles_done, agent_steps: run.agent_steps, seconds: 0.0 };
    Ok(Summary::evaluate(&mut evaluator, &exp, &run.learner, work, &MetricsTable::of_rows(&exp, &rows))?)
}
