//! Reading what `train` and `sweep` wrote: every run directory at or below the report's
//! directories, grouped by experiment (everything but the seed), partial runs told apart.

use std::path::{Path, PathBuf};

use super::ReportError;
use crate::engine::MetricsTable;
use crate::rundir::{Manifest, RunDir};
use crate::summary::Summary;

/// Values beyond this magnitude are treated as missing: flagged when loaded, left out of
/// figures.
pub const PLOTTABLE: f64 = 1e12;

/// One run directory's data.
#[derive(Clone, Debug)]
pub struct RunData {
    pub dir: PathBuf,
    pub manifest: Manifest,
    pub metrics: MetricsTable,
    /// `None` while the run is unfinished (no `summary.json` yet).
    pub summary: Option<Summary>,
}

impl RunData {
    pub fn variant(&self) -> &str {
        &self.manifest.experiment.variant
    }

    pub fn column(&self, name: &str) -> &[f64] {
        self.metrics.column(name)
    }

    /// Cycles recorded in `metrics.csv`, and the schedule's total.
    pub fn cycles(&self) -> (usize, u32) {
        (self.metrics.rows, self.manifest.experiment.schedule.cycles())
    }

    /// Whether the run finished: a summary written for every cycle recorded, all of the
    /// schedule's or the ones before its learning diverged and stopped.
    pub fn finished(&self) -> bool {
        let (done, total) = self.cycles();
        self.summary.as_ref().is_some_and(|s| s.cycles as usize == done && (done == total as usize || s.diverged))
    }

    /// Values of `metrics.csv` that are not finite or beyond ±[`PLOTTABLE`]: per column,
    /// how many and the first cycle.
    pub fn odd_values(&self) -> Vec<(String, usize, f64)> {
        let cycles = self.column("cycle");
        self.metrics
            .columns
            .iter()
            .filter_map(|(name, v)| {
                let odd: Vec<usize> = (0..v.len()).filter(|&k| !(v[k].is_finite() && v[k].abs() <= PLOTTABLE)).collect();
                (!odd.is_empty()).then(|| (name.clone(), odd.len(), cycles.get(odd[0]).copied().unwrap_or(f64::NAN)))
            })
            .collect()
    }

    /// The module (1-based) serving elemental task k, or k+1 when unknown.
    pub fn module_of(&self, k: usize) -> usize {
        let name = &self.manifest.experiment.elemental[k].name;
        self.summary.as_ref().and_then(|s| s.module_of.get(name)).and_then(|v| v.as_u64()).map(|m| m as usize).unwrap_or(k + 1)
    }

    /// Module labels in drawing order: the modules of T1, T2, T3, then the unused ones.
    pub fn module_order(&self) -> Vec<(usize, String)> {
        let e = &self.manifest.experiment;
        let mut out: Vec<(usize, String)> =
            (0..e.elemental.len()).map(|k| (self.module_of(k), format!("module of {}", e.elemental[k].name))).collect();
        let used: Vec<usize> = out.iter().map(|o| o.0).collect();
        if (1..=e.learner.modules).filter(|m| used.contains(m)).count() != used.len() {
            // Not a one-to-one assignment: keep the learner's own numbering.
            return (1..=e.learner.modules).map(|m| (m, format!("module {m}"))).collect();
        }
        out.extend((1..=e.learner.modules).filter(|m| !used.contains(m)).map(|m| (m, format!("unused module {m}"))));
        out
    }
}

/// Every run directory at or below each of `dirs` (a run, or a folder of runs up to 3
/// levels deep), in path order, each read once. Sweep directories met on the way (shards of
/// one sweep included) must be of one configuration: shards of different ones are refused,
/// naming the difference.
pub fn load_runs(dirs: &[PathBuf]) -> Result<Vec<RunData>, ReportError> {
    let mut found = Vec::new();
    let mut sweeps = Vec::new();
    for dir in dirs {
        let before = found.len();
        collect(dir, 0, &mut found, &mut sweeps);
        if found.len() == before {
            return Err(ReportError::NoRuns(crate::rundir::shown_path(dir)));
        }
    }
    check_shards(&sweeps)?;
    found.sort();
    found.dedup();
    found.iter().map(|d| load_run(d)).collect()
}

/// Sweeps whose plans (the shard aside) differ cannot be merged.
fn check_shards(sweeps: &[(PathBuf, crate::sweep::Plan)]) -> Result<(), ReportError> {
    let Some((first_dir, first)) = sweeps.first() else { return Ok(()) };
    let strip = |p: &crate::sweep::Plan| crate::sweep::Plan { shard: None, learners: Vec::new(), ..p.clone() };
    for (dir, plan) in &sweeps[1..] {
        if plan.shard.is_some() && first.shard.is_some() && strip(plan) != strip(first) {
            return Err(ReportError::ShardsDiffer {
                a: crate::rundir::shown_path(first_dir),
                b: crate::rundir::shown_path(dir),
                difference: strip(first).first_difference(&strip(plan)),
            });
        }
    }
    Ok(())
}

fn collect(dir: &Path, depth: usize, out: &mut Vec<PathBuf>, sweeps: &mut Vec<(PathBuf, crate::sweep::Plan)>) {
    if dir.join("metrics.csv").is_file() && dir.join("manifest.json").is_file() {
        out.push(dir.to_path_buf());
        return;
    }
    if let Some(m) = crate::sweep::SweepManifest::find(dir) {
        sweeps.push((dir.to_path_buf(), m.plan));
    }
    if depth >= 3 {
        return;
    }
    if let Ok(entries) = std::fs::read_dir(dir) {
        let mut subdirs: Vec<PathBuf> = entries.flatten().filter(|e| e.file_type().is_ok_and(|t| t.is_dir())).map(|e| e.path()).collect();
        subdirs.sort();
        for d in subdirs {
            collect(&d, depth + 1, out, sweeps);
        }
    }
}

fn load_run(dir: &Path) -> Result<RunData, ReportError> {
    let rd = RunDir::open(dir);
    let manifest = rd.read_manifest()?;
    let metrics = rd.read_metrics()?;
    Ok(RunData { dir: dir.to_path_buf(), manifest, metrics, summary: rd.read_summary() })
}

/// Runs grouped by experiment (everything but the seed), each named by its variant; two
/// groups of one variant with different settings are told apart as `baseline`,
/// `baseline-2`, …. The groups come in the presets' order (the baseline first), then by name;
/// each group's runs in the order of their seeds.
pub fn by_variant(runs: &[RunData]) -> Vec<(String, Vec<&RunData>)> {
    let mut groups = group(runs);
    let presets = crate::experiment::presets::names();
    let rank = |g: &(String, Vec<&RunData>)| presets.iter().position(|p| *p == g.1[0].manifest.experiment.preset).unwrap_or(presets.len());
    groups.sort_by(|a, b| rank(a).cmp(&rank(b)).then_with(|| a.0.cmp(&b.0)));
    // Within a group, seeds in numeric order (directories sort seed-10 before seed-2).
    for (_, runs) in &mut groups {
        runs.sort_by_key(|r| r.manifest.seed);
    }
    groups
}

fn group(runs: &[RunData]) -> Vec<(String, Vec<&RunData>)> {
    let mut groups: Vec<(String, Vec<&RunData>)> = Vec::new();
    for r in runs {
        match groups.iter_mut().find(|g| g.1[0].manifest.experiment == r.manifest.experiment) {
            Some(g) => g.1.push(r),
            None => {
                let same = groups.iter().filter(|g| g.1[0].variant() == r.variant()).count();
                let name = if same == 0 { r.variant().to_string() } else { format!("{}-{}", r.variant(), same + 1) };
                groups.push((name, vec![r]));
            }
        }
    }
    groups
}
