//! `cqlarm sweep`: seeds × ablations as learners run in lockstep (SPEC §4.2, §6, §9). Each
//! ablation is one [`Engine`]; engines (and the groups inside them) run in parallel, a cycle
//! at a time. Every learner gets a run directory as in `train`; the sweep adds its own
//! `manifest.json` and a `summary.csv` with one row per learner.
//!
//! Checkpoints are written at cycle boundaries (atomically), so a killed sweep resumes with
//! `--resume` and ends bit-identical to an uninterrupted one. `--shard i/n` runs a fixed
//! subset of the learners, so shards can run on different machines (a Slurm job array) and
//! `report` reads their directories together.

use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cmac::table::{Cell, JOINTS};
use crate::cmac::{CELLS, TILINGS};
use crate::engine::eval::Backend;
use crate::engine::{CycleMetrics, Engine, Run};
use crate::experiment::{Ablation, Experiment};
use crate::output::{write_atomic, Manifest, OutputError, RunDir, GIT_COMMIT, VERSION};
use crate::train::Summary;

/// Which part of the learners this process runs: shard `index` of `count` (0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (i, n) = s.split_once('/').ok_or_else(|| format!("--shard {s}: expected i/n, e.g. 0/4"))?;
        let index: usize = i.trim().parse().map_err(|_| format!("--shard {s}: {i} is not a shard index"))?;
        let count: usize = n.trim().parse().map_err(|_| format!("--shard {s}: {n} is not a shard count"))?;
        if count == 0 {
            return Err(format!("--shard {s}: the count must be at least 1"));
        }
        if index >= count {
            return Err(format!("--shard {s}: index {index} is out of range 0..{count} (shards are numbered from 0)"));
        }
        Ok(Shard { index, count })
    }
}

/// One learner of the sweep.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Learner {
    pub ablation: Ablation,
    pub seed: u64,
    /// Its run directory, relative to the sweep's.
    pub dir: String,
}

/// What a sweep runs: its experiments, seeds and the learners of this shard.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub seeds: Vec<u64>,
    /// One experiment per ablation, in the order given.
    pub experiments: Vec<Experiment>,
    pub shard: Option<Shard>,
    pub checkpoint_every: u32,
    /// This shard's learners, ablation-major then seed.
    pub learners: Vec<Learner>,
}

impl Plan {
    /// Learner k of all (ablation-major, then seed) belongs to shard k mod n.
    pub fn new(experiments: Vec<Experiment>, seeds: Vec<u64>, shard: Option<Shard>, checkpoint_every: u32) -> Self {
        let mut learners = Vec::new();
        let mut k = 0;
        for e in &experiments {
            for &seed in &seeds {
                if shard.is_none_or(|s| k % s.count == s.index) {
                    learners.push(Learner { ablation: e.ablation, seed, dir: format!("{}/seed-{seed}", e.ablation.name()) });
                }
                k += 1;
            }
        }
        Plan { seeds, experiments, shard, checkpoint_every: checkpoint_every.max(1), learners }
    }

    fn experiment(&self, a: Ablation) -> &Experiment {
        self.experiments.iter().find(|e| e.ablation == a).expect("every learner's ablation has an experiment")
    }

    /// Bytes of one learner's tables (Q weights in memory, gating, bias).
    pub fn learner_bytes(exp: &Experiment) -> usize {
        let cells = exp.learner.modules * JOINTS * TILINGS * CELLS;
        let tasks = exp.tasks().len() * crate::tasks::AUGM_STATES;
        cells * std::mem::size_of::<Cell>() + tasks * (exp.learner.modules + JOINTS) * 4
    }

    /// Total learner-cycles of the plan.
    pub fn learner_cycles(&self) -> u64 {
        self.learners.iter().map(|l| self.experiment(l.ablation).schedule.cycles() as u64).sum()
    }

    /// Agent steps to expect, from the steps per trial measured at the paper scale
    /// (experiments/paper: ≈ 24 in phase 1, ≈ 25 in phase 2 with the paper's composites;
    /// longer composites take more).
    pub fn estimated_agent_steps(&self) -> f64 {
        self.learners
            .iter()
            .map(|l| {
                let e = self.experiment(l.ablation);
                let s = &e.schedule;
                let stages: f64 = e.composite.iter().map(|t| t.stages.len() as f64).sum::<f64>() / e.composite.len().max(1) as f64;
                let phase2 = (e.elemental.len() as f64 * 15.0 + e.composite.len() as f64 * 14.0 * stages) / e.tasks().len() as f64;
                s.trials_per_cycle as f64 * (s.cycles_elemental as f64 * 24.0 + s.cycles_composite as f64 * phase2.max(20.0))
            })
            .sum()
    }
}

/// The sweep's own `manifest.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepManifest {
    pub cqlarm_version: String,
    pub git_commit: String,
    pub plan: Plan,
}

/// Why a sweep cannot start or continue.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("{0} already holds a sweep (manifest.json): use --resume to continue it, or another --out")]
    Exists(String),
    #[error("{0} holds a sweep of a different configuration ({1}); nothing was changed")]
    Different(String, String),
    #[error("{0} holds no sweep to resume (no manifest.json)")]
    Missing(String),
    #[error("{0}")]
    Backend(String),
}

/// Progress after a sweep cycle.
pub struct Progress {
    pub learner_cycles_done: u64,
    pub learner_cycles: u64,
    pub agent_steps: u64,
    pub seconds: f64,
}

/// Where a sweep's learners are and what they have done.
struct Slot {
    engine: usize,
    index: usize,
    dir: RunDir,
    rows: Vec<CycleMetrics>,
}

/// Runs (or, with `resume`, continues) the plan in `out`; returns the summaries in plan order.
pub fn run(plan: &Plan, out: &Path, resume: bool, backend: Backend, mut progress: impl FnMut(&Progress)) -> Result<Vec<Summary>, SweepError> {
    let manifest = SweepManifest { cqlarm_version: VERSION.into(), git_commit: GIT_COMMIT.into(), plan: plan.clone() };
    let top = RunDir::open(out);
    let shown = out.display().to_string();
    if resume {
        let text = std::fs::read_to_string(top.file("manifest.json")).map_err(|_| SweepError::Missing(shown.clone()))?;
        let old: SweepManifest = serde_json::from_str(&text)
            .map_err(|e| OutputError::Invalid { path: top.file("manifest.json").display().to_string(), message: e.to_string() })?;
        if old.plan != *plan {
            return Err(SweepError::Different(shown, first_difference(&old.plan, plan)));
        }
    } else {
        if top.file("manifest.json").exists() {
            return Err(SweepError::Exists(shown));
        }
        std::fs::create_dir_all(out).map_err(|source| OutputError::Write { path: shown.clone(), source })?;
        top.write_json("manifest.json", &manifest)?;
    }

    // Every learner: fresh, or from its latest checkpoint.
    let mut engines: Vec<Engine> = Vec::new();
    let mut slots = Vec::new();
    for exp in &plan.experiments {
        let mut runs = Vec::new();
        for l in plan.learners.iter().filter(|l| l.ablation == exp.ablation) {
            let dir = RunDir::open(&out.join(&l.dir));
            let (run, rows) = if resume && dir.file("checkpoint.bin").exists() {
                dir.read_checkpoint(exp)?
            } else {
                std::fs::create_dir_all(&dir.path).map_err(|source| OutputError::Write { path: dir.path.display().to_string(), source })?;
                dir.write_json("manifest.json", &Manifest::new(exp, l.seed))?;
                (Run::new(exp, l.seed), Vec::new())
            };
            slots.push(Slot { engine: engines.len(), index: runs.len(), dir, rows });
            runs.push(run);
        }
        if !runs.is_empty() {
            engines.push(Engine::with_runs(exp.clone(), runs));
        }
    }

    let start = Instant::now();
    let total = plan.learner_cycles();
    let steps_before: u64 = engines.iter().flat_map(|e| &e.runs).map(|r| r.agent_steps).sum();
    while !engines.iter().all(Engine::finished) {
        let metrics: Vec<Vec<(usize, CycleMetrics)>> = engines.par_iter_mut().map(|e| e.run_cycle()).collect();
        for slot in &mut slots {
            let engine = &engines[slot.engine];
            let Some((_, m)) = metrics[slot.engine].iter().find(|(r, _)| *r == slot.index) else { continue };
            slot.rows.push(m.clone());
            let run = &engine.runs[slot.index];
            slot.dir.record_cycle(&engine.exp, run, &slot.rows, plan.checkpoint_every)?;
        }
        let done: u64 = engines.iter().flat_map(|e| &e.runs).map(|r| r.cycles_done as u64).sum();
        let steps: u64 = engines.iter().flat_map(|e| &e.runs).map(|r| r.agent_steps).sum();
        progress(&Progress { learner_cycles_done: done, learner_cycles: total, agent_steps: steps - steps_before, seconds: start.elapsed().as_secs_f64() });
    }
    let seconds = start.elapsed().as_secs_f64();

    // Greedy evaluation of every learner: in parallel on the CPU, one after another on a GPU.
    let evaluate = |slot: &Slot| -> Result<Summary, SweepError> {
            let engine = &engines[slot.engine];
            let run = &engine.runs[slot.index];
            let existing = std::fs::read_to_string(slot.dir.file("summary.json")).ok().and_then(|t| serde_json::from_str::<Summary>(&t).ok());
            match existing {
                // A learner already finished before a resume keeps its summary.
                Some(s) if s.cycles == run.cycles_done && s.agent_steps == run.agent_steps => Ok(s),
                _ => {
                    let s = Summary::evaluate_on(backend, &engine.exp, &run.learner, run.seed, run.cycles_done, run.agent_steps, seconds)
                        .map_err(SweepError::Backend)?;
                    slot.dir.write_json("summary.json", &s)?;
                    Ok(s)
                }
            }
    };
    let summaries: Vec<Summary> = match backend {
        Backend::Cpu => slots.par_iter().map(evaluate).collect::<Result<_, _>>()?,
        Backend::Gpu => slots.iter().map(evaluate).collect::<Result<_, _>>()?,
    };
    write_summary_csv(&top.file("summary.csv"), plan, &summaries)?;
    Ok(summaries)
}

/// The first field in which two plans differ, for the error message.
fn first_difference(old: &Plan, new: &Plan) -> String {
    if old.seeds != new.seeds {
        return format!("seeds {:?} there, {:?} asked", old.seeds, new.seeds);
    }
    let names = |p: &Plan| p.experiments.iter().map(|e| e.ablation.name()).collect::<Vec<_>>().join(",");
    if names(old) != names(new) {
        return format!("ablations {} there, {} asked", names(old), names(new));
    }
    if old.shard != new.shard {
        return format!("shard {:?} there, {:?} asked", old.shard, new.shard);
    }
    if old.checkpoint_every != new.checkpoint_every {
        return format!("checkpoint every {} there, {} asked", old.checkpoint_every, new.checkpoint_every);
    }
    "the experiments' parameters differ (scale, schedule or --set)".into()
}

/// `summary.csv`: one row per learner — ablation, seed, greedy success per task, the module
/// of each elemental task, decomposed per composite, agent steps.
fn write_summary_csv(path: &Path, plan: &Plan, summaries: &[Summary]) -> Result<(), OutputError> {
    let mut tasks: Vec<String> = Vec::new();
    let mut composites: Vec<String> = Vec::new();
    for e in &plan.experiments {
        for t in e.tasks() {
            if !tasks.contains(&t.name) {
                tasks.push(t.name.clone());
            }
            if t.is_composite() && !composites.contains(&t.name) {
                composites.push(t.name.clone());
            }
        }
    }
    let elemental: Vec<String> = plan.experiments[0].elemental.iter().map(|t| t.name.clone()).collect();
    let mut header = vec!["ablation".to_string(), "seed".to_string()];
    header.extend(tasks.iter().map(|t| format!("greedy_{t}")));
    header.extend(elemental.iter().map(|t| format!("module_of_{t}")));
    header.extend(composites.iter().map(|t| format!("decomposed_{t}")));
    header.extend(["all_decomposed", "diverged", "agent_steps", "seconds"].map(String::from));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&header).expect("in memory");
    for s in summaries {
        let mut row = vec![s.ablation.clone(), s.seed.to_string()];
        let cell = |v: Option<&serde_json::Value>| v.map(|v| v.to_string()).unwrap_or_default();
        row.extend(tasks.iter().map(|t| cell(s.greedy_success.get(t))));
        row.extend(elemental.iter().map(|t| cell(s.module_of.get(t))));
        row.extend(composites.iter().map(|t| cell(s.decomposed.get(t))));
        row.push(s.decomposed.values().all(|v| v.as_bool() == Some(true)).to_string());
        row.push(s.diverged.to_string());
        row.push(s.agent_steps.to_string());
        row.push(format!("{:.1}", s.seconds));
        w.write_record(&row).expect("in memory");
    }
    write_atomic(path, &w.into_inner().expect("in memory"))
}
