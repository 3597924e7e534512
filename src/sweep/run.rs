//! Running a plan: one [`Engine`] per variant, the groups of every engine on the worker
//! threads together ([`crate::engine::run_engines`]: no learner waits for another's cycle); every
//! K cycles of a learner, at its end and where a stop leaves it, its metrics and checkpoint
//! are written; at the end every learner is evaluated and `summary.csv` written. With
//! `resume`, every learner continues from its checkpoint.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::floor::Floor;
use super::plan::Plan;
use super::{lock, summary, SweepError};
use crate::engine::eval::{Backend, Evaluator};
use crate::engine::{CycleMetrics, Engine, MetricsTable, Run};
use crate::rundir::{Manifest, OutputError, RunDir, GIT_COMMIT, VERSION};
use crate::summary::{Summary, Work};

/// The sweep's own `manifest.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepManifest {
    pub cqlarm_version: String,
    pub git_commit: String,
    /// The hot loops' instruction set and lane width in the process that created the sweep
    /// (each process's own is in `sessions.jsonl`).
    #[serde(default)]
    pub simd: String,
    pub plan: Plan,
}

impl SweepManifest {
    /// The sweep manifest of `dir`, if it holds one that reads (a run directory's manifest,
    /// a missing or damaged file: none) — for the readers that look for sweeps among
    /// directories (`status`, `report`); `--resume` reads its own strictly.
    pub fn find(dir: &Path) -> Option<SweepManifest> {
        std::fs::read_to_string(dir.join("manifest.json")).ok().and_then(|t| serde_json::from_str(&t).ok())
    }
}

/// How a sweep ended.
#[derive(Debug)]
pub enum Finish {
    /// Every learner finished: the summaries in plan order (`summary.csv` written), and the
    /// floor under this process's wall time (none if it ran no step).
    Done { summaries: Vec<Summary>, floor: Option<Floor> },
    /// A stop was requested: every learner's checkpoint is at the end of the cycle it was in.
    Stopped { learner_cycles_done: u64, learner_cycles: u64 },
}

/// Progress, reported after every learner's every cycle (on the worker thread that ended
/// it, one report at a time, counts never going back): the learner-cycles done (a resumed
/// sweep's earlier ones included), and the learner-cycles and agent steps ended in this
/// process, in its `seconds`.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    pub learner_cycles_done: u64,
    pub learner_cycles: u64,
    pub cycles_ended: u64,
    pub agent_steps: u64,
    pub seconds: f64,
}

impl Progress {
    /// Agent steps per second of this process.
    pub fn agent_steps_per_second(&self) -> f64 {
        crate::summary::per_second(self.agent_steps, self.seconds)
    }

    /// Learner-cycles per second of this process.
    pub fn learner_cycles_per_second(&self) -> f64 {
        crate::summary::per_second(self.cycles_ended, self.seconds)
    }
}

/// Where a sweep's learners are and what they have done.
struct Slot {
    engine: usize,
    index: usize,
    dir: RunDir,
    rows: Vec<CycleMetrics>,
}

/// The sweep directory's manifest, checked against `plan` (resume) or written (a new sweep).
fn open_sweep(plan: &Plan, out: &Path, resume: bool) -> Result<RunDir, SweepError> {
    let top = RunDir::open(out);
    let shown = crate::rundir::shown_path(out);
    if resume {
        let text = std::fs::read_to_string(top.file("manifest.json")).map_err(|_| SweepError::Missing(shown.clone()))?;
        let old: SweepManifest = serde_json::from_str(&text)
            .map_err(|e| OutputError::Invalid { path: crate::rundir::shown_path(&top.file("manifest.json")), message: e.to_string() })?;
        if old.plan != *plan {
            return Err(SweepError::Different(shown, old.plan.first_difference(plan)));
        }
    } else {
        if top.file("manifest.json").exists() {
            return Err(SweepError::Exists(shown));
        }
        std::fs::create_dir_all(out).map_err(|e| OutputError::Write { path: shown.clone(), source: e })?;
        top.write_json(
            "manifest.json",
            &SweepManifest {
                cqlarm_version: VERSION.into(),
                git_commit: GIT_COMMIT.into(),
                simd: crate::arm::choice::chosen().choice.to_string(),
                plan: plan.clone(),
            },
        )?;
    }
    Ok(top)
}

/// Appends this process's line to `sessions.jsonl`: whether it resumed, the learner-cycles
/// that were done before it and those it ran — so a resumed sweep shows that it ran only the
/// missing cycles — its training seconds, and `io_seconds`: the seconds the worker threads
/// spent recording boundaries (metrics, checkpoints), summed over the threads; they overlap
/// the other threads' training.
/// `restored` lists the learners whose manifest a resume wrote again from the plan; `floor`
/// is the bound under its wall time.
#[allow(clippy::too_many_arguments)]
fn log_session(
    top: &RunDir,
    resumed: bool,
    before: u64,
    ran: u64,
    seconds: f64,
    io_seconds: f64,
    restored: &[String],
    floor: Option<&Floor>,
) -> Result<(), SweepError> {
    let path = top.file("sessions.jsonl");
    let mut text = std::fs::read_to_string(&path).unwrap_or_default();
    let chosen = crate::arm::choice::chosen();
    let mut line = serde_json::json!({
        "pid": std::process::id(),
        "simd": chosen.choice.to_string(),
        "solo": chosen.solo,
        "narrow": chosen.narrow.map(|(c, _)| c.to_string()),
        "resumed": resumed,
        "learner_cycles_before": before,
        "learner_cycles_run": ran,
        "seconds": seconds,
        "io_seconds": io_seconds
    });
    if !restored.is_empty() {
        line["restored_manifests"] = serde_json::json!(restored);
    }
    if let Some(f) = floor {
        line["floor"] = serde_json::to_value(f).expect("serialisable");
    }
    text.push_str(&line.to_string());
    text.push('\n');
    Ok(crate::rundir::write_atomic(&path, text.as_bytes())?)
}

/// Runs (or, with `resume`, continues) the plan in `out`. When `stop` becomes true, each
/// learner stops at the end of the cycle it is in, checkpointed there (a learner that had
/// not begun a cycle keeps the checkpoint it had, or none), and the sweep ends.
pub fn run(
    plan: &Plan,
    out: &Path,
    resume: bool,
    backend: Backend,
    stop: &AtomicBool,
    progress: impl FnMut(&Progress) + Send,
) -> Result<Finish, SweepError> {
    let mut evaluator = Evaluator::new(backend)?;
    // The learners' tables are allocated one by one below: a limit they would meet is an
    // error now, before any file is touched.
    crate::memory::probe(&format!("the tables of {} learners", plan.learners.len()), plan.tables_bytes() as u128)?;
    // A resume takes the lock before it reads anything, so that a live holder is named.
    let early = if resume && out.is_dir() { Some(lock::acquire(out)?) } else { None };
    let top = open_sweep(plan, out, resume)?;
    let mut lock = match early {
        Some(l) => l,
        None => lock::acquire(out)?,
    };
    lock.claim()?;

    // Every learner: fresh, or from its latest checkpoint.
    let mut engines: Vec<Engine> = Vec::new();
    let mut slots = Vec::new();
    let mut restored = Vec::new();
    let mut names: Vec<Vec<String>> = Vec::new();
    for exp in &plan.experiments {
        let mut runs = Vec::new();
        let mut named = Vec::new();
        for l in plan.learners.iter().filter(|l| l.variant == exp.variant) {
            let dir = RunDir::open(&out.join(&l.dir));
            let (run, rows) = if resume && dir.file("checkpoint.bin").exists() {
                dir.remove_stale_temporaries();
                let checkpoint = dir.read_checkpoint(exp)?;
                // The learner's manifest is restored from the sweep's plan (which the
                // checkpoint agrees with) when it is missing, damaged or of another learner,
                // so that `report` and `eval` read what was trained.
                if !matches!(dir.read_manifest(), Ok(m) if m.seed == l.seed && m.experiment == *exp) {
                    dir.write_json("manifest.json", &Manifest::new(exp, l.seed))?;
                    restored.push(l.dir.clone());
                }
                checkpoint
            } else {
                std::fs::create_dir_all(&dir.path)
                    .map_err(|e| OutputError::Write { path: crate::rundir::shown_path(&dir.path), source: e })?;
                dir.write_json("manifest.json", &Manifest::new(exp, l.seed))?;
                (Run::new(exp, l.seed), Vec::new())
            };
            slots.push(Slot { engine: engines.len(), index: runs.len(), dir, rows });
            runs.push(run);
            named.push(l.dir.clone());
        }
        if !runs.is_empty() {
            engines.push(Engine::with_runs(exp.clone(), runs));
            names.push(named);
        }
    }

    let start = Instant::now();
    let total = plan.learner_cycles();
    let cycles_before: u64 = engines.iter().flat_map(|e| &e.runs).map(|r| r.cycles_done as u64).sum();
    let steps_before: Vec<Vec<u64>> = engines.iter().map(|e| e.runs.iter().map(|r| r.agent_steps).collect()).collect();
    // Each learner's boundary is recorded by the worker thread that reached it; the time
    // spent writing is summed over the workers.
    let offsets: Vec<usize> = engines.iter().scan(0, |n, e| Some(std::mem::replace(n, *n + e.runs.len()))).collect();
    let slots: Vec<Mutex<Slot>> = slots.into_iter().map(Mutex::new).collect();
    let io_nanos = AtomicU64::new(0);
    // The counts and the report under one lock, so that the reports come in order.
    let progress = Mutex::new((cycles_before, 0u64, progress));
    let timing = crate::engine::run_engines(&mut engines, None, stop, |b| -> Result<(), SweepError> {
        let io_start = Instant::now();
        let cycle_steps = b.metrics.steps;
        let mut slot = slots[offsets[b.engine] + b.index].lock().expect("no worker panics holding it");
        slot.rows.push(b.metrics);
        slot.dir.record_cycle(b.exp, b.run, &slot.rows, plan.checkpoint_every, b.last)?;
        drop(slot);
        io_nanos.fetch_add(io_start.elapsed().as_nanos() as u64, Ordering::Relaxed);
        let mut p = progress.lock().expect("no worker panics holding it");
        let (done, steps, report) = &mut *p;
        (*done, *steps) = (*done + 1, *steps + cycle_steps);
        report(&Progress {
            learner_cycles_done: *done,
            learner_cycles: total,
            cycles_ended: *done - cycles_before,
            agent_steps: *steps,
            seconds: start.elapsed().as_secs_f64(),
        });
        Ok(())
    })?;
    let slots: Vec<Slot> = slots.into_iter().map(|s| s.into_inner().expect("no worker panicked holding it")).collect();
    let io = std::time::Duration::from_nanos(io_nanos.into_inner());
    let seconds = start.elapsed().as_secs_f64();
    let steps: Vec<Vec<u64>> =
        engines.iter().zip(&steps_before).map(|(e, before)| e.runs.iter().zip(before).map(|(r, b)| r.agent_steps - b).collect()).collect();
    let floor = Floor::of(&names, &steps, &timing, seconds);
    if !engines.iter().all(Engine::finished) {
        // Stopped: every learner that has not finished was checkpointed at its boundary.
        let done: u64 = engines.iter().flat_map(|e| &e.runs).map(|r| r.cycles_done as u64).sum();
        log_session(&top, resume, cycles_before, done - cycles_before, seconds, io.as_secs_f64(), &restored, floor.as_ref())?;
        return Ok(Finish::Stopped { learner_cycles_done: done, learner_cycles: total });
    }

    // Greedy evaluation of every learner: in parallel on the CPU, one after another on a GPU.
    let evaluate = |slot: &Slot, evaluator: &mut Evaluator| -> Result<Summary, SweepError> {
        let engine = &engines[slot.engine];
        let run = &engine.runs[slot.index];
        match slot.dir.read_summary() {
            // A learner already finished before a resume keeps its summary.
            Some(s) if s.cycles == run.cycles_done && s.agent_steps == run.agent_steps => Ok(s),
            _ => {
                let work = Work { seed: run.seed, cycles: run.cycles_done, agent_steps: run.agent_steps, seconds };
                let s = Summary::evaluate(evaluator, &engine.exp, &run.learner, work, &MetricsTable::of_rows(&engine.exp, &slot.rows))?;
                slot.dir.write_json("summary.json", &s)?;
                Ok(s)
            }
        }
    };
    let summaries: Vec<Summary> = match backend {
        Backend::Cpu => slots.par_iter().map(|s| evaluate(s, &mut Evaluator::new(Backend::Cpu)?)).collect::<Result<_, _>>()?,
        Backend::Gpu => slots.iter().map(|s| evaluate(s, &mut evaluator)).collect::<Result<_, _>>()?,
    };
    summary::write_csv(&top.file("summary.csv"), plan, &summaries)?;
    let cycles_after: u64 = engines.iter().flat_map(|e| &e.runs).map(|r| r.cycles_done as u64).sum();
    log_session(&top, resume, cycles_before, cycles_after - cycles_before, seconds, io.as_secs_f64(), &restored, floor.as_ref())?;
    Ok(Finish::Done { summaries, floor })
}
