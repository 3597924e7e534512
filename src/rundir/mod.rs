//! The run directory (SPEC §7): `manifest.json`, `metrics.csv`, `summary.json` and
//! `checkpoint.bin`, every file written atomically ([`atomic`]), so a crash never leaves a
//! half-written file. Reading them back is here too: the report and `eval` read what
//! `train` and `sweep` wrote.

pub mod atomic;
pub mod checkpoint;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::cmac::table::JOINTS;
use crate::cmac::WEIGHTS_PER_CMAC;
use crate::engine::{bias_columns, gating_columns, CycleMetrics, Run};
use crate::experiment::Experiment;
use crate::summary::Summary;

pub use atomic::write_atomic;

/// The build's version and git commit.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
pub const GIT_COMMIT: &str = env!("CQLARM_GIT_COMMIT");

/// A file that could not be read or written: names it.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("cannot write {path}: {message}")]
    Write { path: String, message: String },
    #[error("cannot read {path}: {message}")]
    Read { path: String, message: String },
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
}

/// A path as shown in a message: long ones are cut.
pub(crate) fn shown_path(path: &Path) -> String {
    crate::experiment::shown(&path.display().to_string())
}

/// The size of the learning architecture (the paper's Figure 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Architecture {
    pub modules: usize,
    pub cmacs: usize,
    pub weights_per_cmac: usize,
    pub weights_total: usize,
}

impl Architecture {
    pub fn of(exp: &Experiment) -> Self {
        let cmacs = exp.learner.modules * JOINTS * crate::cmac::ACTIONS;
        Self { modules: exp.learner.modules, cmacs, weights_per_cmac: WEIGHTS_PER_CMAC, weights_total: cmacs * WEIGHTS_PER_CMAC }
    }
}

/// `manifest.json` of one learner's run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub cqlarm_version: String,
    pub git_commit: String,
    pub seed: u64,
    pub architecture: Architecture,
    pub experiment: Experiment,
}

impl Manifest {
    pub fn new(exp: &Experiment, seed: u64) -> Self {
        Self { cqlarm_version: VERSION.into(), git_commit: GIT_COMMIT.into(), seed, architecture: Architecture::of(exp), experiment: exp.clone() }
    }

    /// A manifest from its JSON text, older layouts included (a variant once called
    /// `ablation`, tasks once written as objects, fields added since defaulted).
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut m: Manifest = serde_json::from_str(text).map_err(|e| e.to_string())?;
        if m.experiment.preset.is_empty() {
            m.experiment.preset = m.experiment.variant.clone();
        }
        Ok(m)
    }
}

/// `metrics.csv` read back: every column by name, one value per cycle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MetricsTable {
    pub columns: BTreeMap<String, Vec<f64>>,
    /// Rows (cycles) read.
    pub rows: usize,
}

impl MetricsTable {
    /// The column `name` (empty if absent).
    pub fn column(&self, name: &str) -> &[f64] {
        self.columns.get(name).map(Vec::as_slice).unwrap_or(&[])
    }
}

/// One learner's run directory.
#[derive(Clone, Debug)]
pub struct RunDir {
    pub path: PathBuf,
}

impl RunDir {
    /// Creates the directory (and its parents) for a new run; refuses one that already holds
    /// a run, so nothing is overwritten.
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        let dir = RunDir { path: path.to_path_buf() };
        if dir.file("manifest.json").exists() {
            return Err(OutputError::Invalid { path: shown_path(path), message: "already holds a run (manifest.json); choose another --out".into() });
        }
        std::fs::create_dir_all(path).map_err(|e| OutputError::Write { path: shown_path(path), message: e.to_string() })?;
        Ok(dir)
    }

    /// An existing run directory.
    pub fn open(path: &Path) -> Self {
        RunDir { path: path.to_path_buf() }
    }

    pub fn file(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    pub fn write_json<T: Serialize>(&self, name: &str, value: &T) -> Result<(), OutputError> {
        let mut text = serde_json::to_string_pretty(value).expect("serialisable");
        text.push('\n');
        write_atomic(&self.file(name), text.as_bytes())
    }

    fn read_text(&self, name: &str) -> Result<String, OutputError> {
        let path = self.file(name);
        std::fs::read_to_string(&path).map_err(|e| OutputError::Read { path: shown_path(&path), message: e.to_string() })
    }

    pub fn read_manifest(&self) -> Result<Manifest, OutputError> {
        let text = self.read_text("manifest.json")?;
        Manifest::parse(&text).map_err(|message| OutputError::Invalid { path: shown_path(&self.file("manifest.json")), message })
    }

    /// `summary.json`, if the run has one that reads.
    pub fn read_summary(&self) -> Option<Summary> {
        self.read_text("summary.json").ok().and_then(|t| serde_json::from_str(&t).ok())
    }

    /// `metrics.csv`: one row per cycle, rewritten whole (it is small) after every cycle.
    pub fn write_metrics(&self, exp: &Experiment, rows: &[CycleMetrics]) -> Result<(), OutputError> {
        let names: Vec<String> = exp.tasks().iter().map(|t| t.name.clone()).collect();
        let mut header: Vec<String> =
            ["cycle", "phase", "trials", "successes", "collisions", "timeouts", "mean_steps", "max_abs_weight"].map(String::from).to_vec();
        header.extend(names.iter().map(|n| format!("trials_{n}")));
        header.extend(names.iter().map(|n| format!("successes_{n}")));
        header.extend(gating_columns(exp));
        header.extend(bias_columns(exp));
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&header).expect("in memory");
        for m in rows {
            let mut r: Vec<String> = vec![
                m.cycle.to_string(),
                m.phase.to_string(),
                m.trials.to_string(),
                m.successes.to_string(),
                m.collisions.to_string(),
                m.timeouts.to_string(),
                format!("{:.3}", m.steps as f64 / m.trials.max(1) as f64),
                m.max_abs_weight.to_string(),
            ];
            r.extend(m.task_trials.iter().map(u32::to_string));
            r.extend(m.task_successes.iter().map(u32::to_string));
            r.extend(m.gating.iter().chain(&m.bias).map(|v| v.to_string()));
            w.write_record(&r).expect("in memory");
        }
        write_atomic(&self.file("metrics.csv"), &w.into_inner().expect("in memory"))
    }

    /// `metrics.csv` as columns. A value that is not a number reads as NaN; a row of the
    /// wrong length is an error naming its line.
    pub fn read_metrics(&self) -> Result<MetricsTable, OutputError> {
        let path = self.file("metrics.csv");
        let invalid = |message: String| OutputError::Invalid { path: shown_path(&path), message };
        let text = self.read_text("metrics.csv")?;
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let headers: Vec<String> = reader.headers().map_err(|e| invalid(e.to_string()))?.iter().map(String::from).collect();
        let mut columns: BTreeMap<String, Vec<f64>> = headers.iter().map(|h| (h.clone(), Vec::new())).collect();
        let mut rows = 0;
        for record in reader.records() {
            let record = record.map_err(|e| invalid(e.to_string()))?;
            for (h, v) in headers.iter().zip(record.iter()) {
                columns.get_mut(h).expect("a header").push(v.trim().parse().unwrap_or(f64::NAN));
            }
            rows += 1;
        }
        Ok(MetricsTable { columns, rows })
    }

    /// After a cycle: `metrics.csv` rewritten, and the checkpoint every `every` cycles and at
    /// the run's end (what `train` and `sweep` both do).
    pub fn record_cycle(&self, exp: &Experiment, run: &Run, rows: &[CycleMetrics], every: u32) -> Result<(), OutputError> {
        self.write_metrics(exp, rows)?;
        if run.cycles_done.is_multiple_of(every.max(1)) || run.finished(exp) {
            self.write_checkpoint(run, rows)?;
        }
        Ok(())
    }

    /// Removes temporary files a killed writer left here; returns how many.
    pub fn remove_stale_temporaries(&self) -> usize {
        atomic::remove_stale(&self.path)
    }
}
