//! What a sweep runs: its variants' experiments, its seeds, and the learners of this shard —
//! built from a request and checked before any work, with its description for `--dry-run`.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::SweepError;
use crate::cmac::table::{Cell, JOINTS};
use crate::cmac::{CELLS, TILINGS};
use crate::experiment::{Experiment, Overrides, PlanFile, Scale, Variant};

/// Which part of the learners this process runs: shard `index` of `count` (0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

/// `i/n`; an error says what is wrong with it (each face names the argument and the value).
impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (i, n) = s.split_once('/').ok_or_else(|| "expected i/n, e.g. 0/4".to_string())?;
        let index: usize = i.trim().parse().map_err(|_| format!("{i} is not a shard index"))?;
        let count: usize = n.trim().parse().map_err(|_| format!("{n} is not a shard count"))?;
        if count == 0 {
            return Err("the count must be at least 1".to_string());
        }
        if index >= count {
            return Err(format!("index {index} is out of range 0..{count} (shards are numbered from 0)"));
        }
        Ok(Shard { index, count })
    }
}

/// One learner of the sweep.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlanLearner {
    /// Its variant's name.
    #[serde(alias = "ablation")]
    pub variant: String,
    pub seed: u64,
    /// Its run directory, relative to the sweep's.
    pub dir: String,
}

/// The whole plan of a `sweep --slurm` job, beside its script: what every task runs its
/// shard of ([`Plan::from_job_file`]).
pub const JOB_PLAN: &str = "job-plan.json";

/// Most learners one sweep may hold (before sharding).
pub const MAX_LEARNERS: u64 = 100_000;

/// What a sweep runs: its experiments, seeds and the learners of this shard.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The scale the variants were built at.
    #[serde(default = "paper")]
    pub scale: Scale,
    pub seeds: Vec<u64>,
    /// One experiment per variant, in the order given.
    pub experiments: Vec<Experiment>,
    pub shard: Option<Shard>,
    pub checkpoint_every: u32,
    /// This shard's learners, variant-major then seed.
    pub learners: Vec<PlanLearner>,
}

fn paper() -> Scale {
    Scale::Paper
}

/// What a face asks a sweep for. Its default is one seed (0) of the baseline at the paper's
/// scale, checkpointed every [`CHECKPOINT_EVERY`](crate::rundir::CHECKPOINT_EVERY) cycles:
/// a face sets what its caller chose and takes the rest (`..Request::default()`).
#[derive(Clone, Debug)]
pub struct Request {
    pub seeds: u64,
    pub first_seed: u64,
    /// The variants, in order (duplicates by name are dropped).
    pub variants: Vec<Variant>,
    pub scale: Scale,
    pub overrides: Overrides,
    pub shard: Option<Shard>,
    pub checkpoint_every: u32,
}

impl Default for Request {
    fn default() -> Self {
        Request {
            seeds: 1,
            first_seed: 0,
            variants: vec![Variant::preset("baseline").expect("the baseline is a preset")],
            scale: Scale::Paper,
            overrides: Overrides::default(),
            shard: None,
            checkpoint_every: crate::rundir::CHECKPOINT_EVERY,
        }
    }
}

impl Request {
    /// The variants a sweep is asked for by name and plan file, in order: the plan's, then
    /// each preset of `presets` ("all": every preset); the baseline when neither is given.
    pub fn variants(presets: &[String], plan: Option<&Path>) -> Result<Vec<Variant>, SweepError> {
        let mut variants = match plan {
            Some(path) => PlanFile::load(path)?.variants,
            None => Vec::new(),
        };
        let baseline = ["baseline".to_string()];
        let asked = if presets.is_empty() && plan.is_none() { &baseline[..] } else { presets };
        for name in asked {
            let names = if name == "all" { crate::experiment::presets::names() } else { vec![name.as_str()] };
            for n in names {
                variants.push(Variant::preset(n)?);
            }
        }
        Ok(variants)
    }

    /// The baseline with the request's command-line overrides: what every variant's
    /// difference is measured against.
    pub fn baseline(&self) -> Result<Experiment, SweepError> {
        let mut e = Experiment::baseline(self.scale);
        self.overrides.apply(&mut e)?;
        Ok(e)
    }
}

impl Plan {
    /// The plan of a request: every variant's experiment built and validated, the seeds and
    /// sizes checked against their limits.
    pub fn build(request: &Request) -> Result<Plan, SweepError> {
        if request.seeds == 0 {
            return Err(SweepError::Field { field: "seeds", message: "must be at least 1".into() });
        }
        let mut variants: Vec<&Variant> = Vec::new();
        for v in &request.variants {
            if !variants.iter().any(|o| o.name == v.name) {
                variants.push(v);
            }
        }
        if variants.is_empty() {
            return Err(SweepError::Request("the plan has no variants".into()));
        }
        let learners = request.seeds.checked_mul(variants.len() as u64).filter(|&n| n <= MAX_LEARNERS);
        if learners.is_none() {
            return Err(SweepError::Request(format!(
                "{} seeds × {} variants is more than the limit of {MAX_LEARNERS} learners",
                request.seeds,
                variants.len()
            )));
        }
        let last = request.first_seed.checked_add(request.seeds - 1).ok_or_else(|| {
            let message = format!("{} + seeds {} runs past the largest seed {}", request.first_seed, request.seeds, u64::MAX);
            SweepError::Field { field: "first_seed", message }
        })?;
        let experiments = variants
            .iter()
            .map(|v| {
                let mut e = Experiment::of_variant(v, request.scale)?;
                request.overrides.apply(&mut e)?;
                Ok(e)
            })
            .collect::<Result<Vec<_>, crate::experiment::ExperimentError>>()?;
        Ok(Plan::new(request.scale, experiments, (request.first_seed..=last).collect(), request.shard, request.checkpoint_every))
    }

    /// The plan of one task of a `sweep --slurm` job array: the whole plan that `--slurm`
    /// wrote into [`JOB_PLAN`] (its experiments resolved, world files included, so no path of
    /// the submitting command line is read again), checked, with this task's `shard`.
    pub fn from_job_file(path: &std::path::Path, shard: Option<Shard>) -> Result<Plan, SweepError> {
        let shown = crate::rundir::shown_path(path);
        let invalid = |message: String| SweepError::Output(crate::rundir::OutputError::Invalid { path: shown.clone(), message });
        let text = std::fs::read_to_string(path)
            .map_err(|e| SweepError::Output(crate::rundir::OutputError::Read { path: shown.clone(), source: e }))?;
        let whole: Plan = serde_json::from_str(&text).map_err(|e| invalid(e.to_string()))?;
        whole.check().map_err(invalid)?;
        if whole.shard.is_some() {
            return Err(invalid("holds a shard's plan, not the whole sweep's".into()));
        }
        Ok(Plan::new(whole.scale, whole.experiments, whole.seeds, shard, whole.checkpoint_every))
    }

    /// Checks a plan read back from a file (a sweep's `manifest.json`) as strictly as one
    /// built from a request: every experiment valid, at most [`MAX_LEARNERS`] learners, a
    /// shard inside its count, and the learners (and their directories) exactly those
    /// [`Plan::new`] makes of the rest — so no directory outside the sweep's is ever named.
    pub fn check(&self) -> Result<(), String> {
        for e in &self.experiments {
            e.validate().map_err(|err| format!("variant {}: {err}", crate::experiment::shown(&e.variant)))?;
        }
        let n = (self.seeds.len() as u64).saturating_mul(self.experiments.len() as u64);
        if n > MAX_LEARNERS {
            return Err(format!("{n} learners, more than the limit of {MAX_LEARNERS}"));
        }
        if let Some(s) = self.shard {
            if s.count == 0 || s.index >= s.count {
                return Err(format!("shard {}/{} is not a shard", s.index, s.count));
            }
        }
        let rebuilt = Plan::new(self.scale, self.experiments.clone(), self.seeds.clone(), self.shard, self.checkpoint_every);
        if rebuilt != *self {
            return Err(format!("its learners are not those of its variants and seeds ({})", rebuilt.first_difference(self)));
        }
        Ok(())
    }

    /// Learner k of all (variant-major, then seed) belongs to shard k mod n.
    pub fn new(scale: Scale, experiments: Vec<Experiment>, seeds: Vec<u64>, shard: Option<Shard>, checkpoint_every: u32) -> Self {
        let mut learners = Vec::new();
        let mut k = 0;
        for e in &experiments {
            for &seed in &seeds {
                if shard.is_none_or(|s| k % s.count == s.index) {
                    learners.push(PlanLearner { variant: e.variant.clone(), seed, dir: format!("{}/seed-{seed}", e.variant) });
                }
                k += 1;
            }
        }
        Plan { scale, seeds, experiments, shard, checkpoint_every: checkpoint_every.max(1), learners }
    }

    /// The experiment of variant `name`.
    pub fn experiment(&self, name: &str) -> &Experiment {
        self.experiments.iter().find(|e| e.variant == name).expect("every learner's variant has an experiment")
    }

    /// Bytes of one learner's tables (Q weights in memory, gating, bias).
    pub fn learner_bytes(exp: &Experiment) -> usize {
        let cells = exp.modules() * JOINTS * TILINGS * CELLS;
        let tasks = exp.tasks().len() * crate::tasks::AUGM_STATES;
        cells * std::mem::size_of::<Cell>() + tasks * (exp.learner.modules + JOINTS) * 4
    }

    /// Total learner-cycles of the plan.
    pub fn learner_cycles(&self) -> u64 {
        self.learners.iter().map(|l| self.experiment(&l.variant).schedule.cycles() as u64).sum()
    }

    /// Agent steps to expect, from the steps per trial measured at the paper scale
    /// (experiments/archive/paper: ≈ 24 in phase 1, ≈ 25 in phase 2 with the paper's composites;
    /// longer composites take more).
    pub fn estimated_agent_steps(&self) -> f64 {
        self.learners
            .iter()
            .map(|l| {
                let e = self.experiment(&l.variant);
                let s = &e.schedule;
                let stages: f64 = e.composite.iter().map(|t| t.stages.len() as f64).sum::<f64>() / e.composite.len().max(1) as f64;
                let phase2 = (e.elemental.len() as f64 * 15.0 + e.composite.len() as f64 * 14.0 * stages) / e.tasks().len() as f64;
                s.trials_per_cycle as f64 * (s.cycles_elemental as f64 * 24.0 + s.cycles_composite as f64 * phase2.max(20.0))
            })
            .sum()
    }

    /// The first field in which another plan differs from this one, for a refused resume.
    pub fn first_difference(&self, asked: &Plan) -> String {
        if self.scale != asked.scale {
            return format!("scale {} there, {} asked", self.scale.name(), asked.scale.name());
        }
        if self.seeds != asked.seeds {
            let range = |s: &[u64]| match (s.first(), s.last()) {
                (Some(a), Some(b)) => format!("{a}..={b}"),
                _ => "none".into(),
            };
            return format!("seeds {} there, {} asked", range(&self.seeds), range(&asked.seeds));
        }
        let names = |p: &Plan| p.experiments.iter().map(|e| e.variant.clone()).collect::<Vec<_>>().join(",");
        if names(self) != names(asked) {
            return format!("variants {} there, {} asked", names(self), names(asked));
        }
        if self.shard != asked.shard {
            return format!("shard {:?} there, {:?} asked", self.shard, asked.shard);
        }
        if self.checkpoint_every != asked.checkpoint_every {
            return format!("checkpoint every {} there, {} asked", self.checkpoint_every, asked.checkpoint_every);
        }
        for (a, b) in self.experiments.iter().zip(&asked.experiments) {
            if let Some((path, there, here)) = b.differences(a).into_iter().next() {
                return format!(
                    "{}: {path} = {} there, {} asked",
                    a.variant,
                    crate::experiment::shown(&there),
                    crate::experiment::shown(&here)
                );
            }
        }
        "the plans differ".into()
    }

    /// The plan as `--dry-run` prints it: learners, the command line's changes to every
    /// variant, each variant's difference from `base` (the baseline with those changes,
    /// [`Request::baseline`]), memory, estimated work at `rate` agent steps/s, and where the
    /// output goes.
    pub fn describe(&self, out: &std::path::Path, base: &Experiment, rate: f64, threads: usize) -> String {
        let mut lines = Vec::new();
        let exp0 = &self.experiments[0];
        let s = &exp0.schedule;
        lines.push(format!(
            "sweep plan: {} learner(s) of {} seed(s) × {} variant(s) [{}]{}",
            self.learners.len(),
            self.seeds.len(),
            self.experiments.len(),
            self.experiments.iter().map(|e| e.variant.as_str()).collect::<Vec<_>>().join(", "),
            self.shard.map(|sh| format!(", shard {}/{}", sh.index, sh.count)).unwrap_or_default()
        ));
        lines.push(format!(
            "schedule: {} trials × ({} elemental + {} composite) cycles, {} arm(s) per learner",
            s.trials_per_cycle, s.cycles_elemental, s.cycles_composite, s.arms
        ));
        let show = |diff: Vec<(String, String, String)>| -> String {
            let shown: Vec<String> = diff.iter().map(|(p, a, b)| format!("{p}: {a} → {b}")).collect();
            if shown.is_empty() {
                "the baseline".to_string()
            } else {
                shown.join("; ")
            }
        };
        let common = base.differences(&Experiment::baseline(self.scale));
        if !common.is_empty() {
            lines.push(format!("every variant (command line): {}", show(common)));
        }
        for e in &self.experiments {
            lines.push(format!("  {} (preset {}): {}", e.variant, e.preset, show(e.differences(base))));
        }
        let bytes = self.tables_bytes();
        lines.push(format!(
            "memory: {:.1} MB of learner tables ({:.1} MB per 3-module learner)",
            bytes as f64 / 1e6,
            Plan::learner_bytes(exp0) as f64 / 1e6 * 3.0 / exp0.modules() as f64
        ));
        lines.push(format!("simd: {}", crate::arm::choice::chosen()));
        let steps = self.estimated_agent_steps();
        lines.push(format!(
            "estimated agent steps: {steps:.2e}; at {:.0}k agent steps/s (measured now on {threads} thread(s)) ≈ {:.1} min",
            rate / 1e3,
            steps / rate / 60.0
        ));
        lines.push(format!(
            "output: {}/<variant>/seed-<s>/ (manifest.json, metrics.csv, checkpoint.bin, summary.json), {}/summary.csv",
            out.display(),
            out.display()
        ));
        lines.join("\n")
    }
}

/// Agent steps per second of this plan's engine on this machine now: a short probe.
impl Plan {
    /// The bytes of this shard's learner tables, together.
    pub fn tables_bytes(&self) -> usize {
        self.learners.iter().map(|l| Plan::learner_bytes(self.experiment(&l.variant))).sum()
    }

    /// What `sweep --dry-run` prints: [`Plan::describe`] at the rate measured on this
    /// machine ([`probe_rate`]) and on rayon's pool, each variant against `request`'s
    /// baseline (the scale's plain baseline for a plan read from a job file).
    pub fn dry_run(&self, out: &Path, request: Option<&Request>) -> Result<String, SweepError> {
        let rate = probe_rate(self)?;
        let baseline = match request {
            Some(r) => r.baseline()?,
            None => Experiment::baseline(self.scale),
        };
        Ok(self.describe(out, &baseline, rate, rayon::current_num_threads()))
    }
}

pub fn probe_rate(plan: &Plan) -> Result<f64, crate::engine::EngineError> {
    let mut exp = plan.experiments[0].clone();
    exp.schedule.trials_per_cycle = 300;
    exp.schedule.cycles_elemental = 1;
    exp.schedule.cycles_composite = 0;
    let learners = plan.learners.len().clamp(1, 8 * rayon::current_num_threads()) as u64;
    let seeds: Vec<u64> = (0..learners).collect();
    let mut engine = crate::engine::Engine::new(exp, &seeds);
    let start = std::time::Instant::now();
    engine.run_cycle()?;
    let steps: u64 = engine.runs.iter().map(|r| r.agent_steps).sum();
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}
