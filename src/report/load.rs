//! Reading what `train` and `sweep` wrote: every run directory at or below the report's
//! directories, grouped by experiment (everything but the seed), partial runs told apart.

use std::path::{Path, PathBuf};

use super::ReportError;
use crate::engine::MetricsTable;
use crate::rundir::{Manifest, RunDir};
use crate::summary::Summary;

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

    /// Whether the run finished: every cycle recorded and a summary written.
    pub fn finished(&self) -> bool {
        let (done, total) = self.cycles();
        self.summary.is_some() && done == total as usize
    }

    /// The module (1-based) serving elemental task k, or k+1 when unknown.
    pub fn module_of(&self, k: usize) -> usize {
        let name = &self.manifest.experiment.elemental[k].name;
        self.summary.as_ref().and_then(|s| s.module_of.get(name)).and_then(|v| v.as_u64()).map(|m| m as usize).unwrap_or(k + 1)
    }

    /// Module labels in drawing order: the modules of T1, T2, T3, then the unused ones.
    pub fn module_order(&self) -> Vec<(usize, String)> {
        let e = &self.manifest.experiment;
        let mut out: Vec<(usize, String)> = (0..e.elemental.len()).map(|k| (self.module_of(k), format!("module of {}", e.elemental[k].name))).collect();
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
/// levels deep), in path order, each read once.
pub fn load_runs(dirs: &[PathBuf]) -> Result<Vec<RunData>, ReportError> {
    let mut found = Vec::new();
    for dir in dirs {
        let before = found.len();
        collect(dir, 0, &mut found);
        if found.len() == before {
            return Err(ReportError::NoRuns(crate::rundir::shown_path(dir)));
        }
    }
    found.sort();
    found.dedup();
    found.iter().map(|d| load_run(d)).collect()
}

fn collect(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) {
    if dir.join("metrics.csv").is_file() && dir.join("manifest.json").is_file() {
        out.push(dir.to_path_buf());
        return;
    }
    if depth >= 3 {
        return;
    }
    if let Ok(entries) = std::fs::read_dir(dir) {
        let mut subdirs: Vec<PathBuf> = entries.flatten().filter(|e| e.file_type().is_ok_and(|t| t.is_dir())).map(|e| e.path()).collect();
        subdirs.sort();
        for d in subdirs {
            collect(&d, depth + 1, out);
        }
    }
}

fn load_run(dir: &Path) -> Result<RunData, ReportError> {
    let rd = RunDir::open(dir);
    let manifest = rd.read_manifest()?;
    let metrics = rd.read_metrics()?;
    Ok(RunData { dir: dir.to_path_buf(), manifest, metrics, summary: rd.read_summary() })
}

/// Runs grouped by experiment (everything but the seed), in the order first seen, each named
/// by its variant; two groups of one variant with different settings are told apart as
/// `baseline`, `baseline-2`, ….
pub fn by_variant(runs: &[RunData]) -> Vec<(String, Vec<&RunData>)> {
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
