//! The run directory (SPEC §7): `manifest.json`, `metrics.csv`, `summary.json` and
//! `checkpoint.bin`, every file written atomically ([`atomic`]), so a crash never leaves a
//! half-written file. Reading them back is here too: the report and `eval` read what
//! `train` and `sweep` wrote.

pub mod atomic;
pub mod checkpoint;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::cmac::table::JOINTS;
use crate::cmac::WEIGHTS_PER_CMAC;
use crate::engine::{CycleMetrics, MetricsTable, Run};
use crate::experiment::Experiment;
use crate::summary::Summary;

pub use atomic::write_atomic;

/// Checkpoints are written every this many cycles, and after the last (`train`'s interval,
/// a sweep's default).
pub const CHECKPOINT_EVERY: u32 = 10;

/// The build's version and git commit.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
pub const GIT_COMMIT: &str = env!("CQLARM_GIT_COMMIT");

/// A file that could not be read or written: names it.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Writing failed; `source` is the I/O error (or, for a file whose content could not be
    /// made, an `io::Error::other` carrying why).
    #[error("cannot write {path}: {source}")]
    Write {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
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
        let cmacs = exp.modules() * JOINTS * crate::cmac::ACTIONS;
        Self { modules: exp.modules(), cmacs, weights_per_cmac: WEIGHTS_PER_CMAC, weights_total: cmacs * WEIGHTS_PER_CMAC }
    }
}

/// `manifest.json` of one learner's run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub cqlarm_version: String,
    pub git_commit: String,
    /// The instruction set and lane width of the hot loops in the process that created the
    /// run (`avx512x16`, …; [`crate::arm::choice::chosen`]): speed only, never results.
    #[serde(default)]
    pub simd: String,
    pub seed: u64,
    pub architecture: Architecture,
    pub experiment: Experiment,
}

impl Manifest {
    pub fn new(exp: &Experiment, seed: u64) -> Self {
        Self {
            cqlarm_version: VERSION.into(),
            git_commit: GIT_COMMIT.into(),
            simd: crate::arm::choice::chosen().choice.to_string(),
            seed,
            architecture: Architecture::of(exp),
            experiment: exp.clone(),
        }
    }

    /// A manifest from its JSON text, older layouts included (a variant once called
    /// `ablation`, tasks once written as objects, α_Q once stored as α_Q/σ² (`q_rate`),
    /// fields added since defaulted).
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut value: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
        if let Some(learner) = value.pointer_mut("/experiment/learner").and_then(|l| l.as_object_mut()) {
            if let (Some(rate), None) = (learner.get("q_rate").and_then(|v| v.as_f64()), learner.get("alpha_q")) {
                let sigma = learner.get("sigma").and_then(|v| v.as_f64()).unwrap_or(0.2);
                learner.insert("alpha_q".into(), serde_json::json!((rate * sigma * sigma) as f32));
                learner.remove("q_rate");
            }
        }
        let mut m: Manifest = serde_json::from_value(value).map_err(|e| e.to_string())?;
        if m.experiment.preset.is_empty() {
            m.experiment.preset = m.experiment.variant.clone();
        }
        Ok(m)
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
            return Err(OutputError::Invalid {
                path: shown_path(path),
                message: "already holds a run (manifest.json); choose another directory".into(),
            });
        }
        std::fs::create_dir_all(path).map_err(|e| OutputError::Write { path: shown_path(path), source: e })?;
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
        std::fs::read_to_string(&path).map_err(|e| OutputError::Read { path: shown_path(&path), source: e })
    }

    /// `manifest.json`, its experiment checked as strictly as `train` and `sweep` check their
    /// input: what `report`, `eval` and `--resume` read is never trusted as written.
    pub fn read_manifest(&self) -> Result<Manifest, OutputError> {
        let text = self.read_text("manifest.json")?;
        let invalid = |message: String| OutputError::Invalid { path: shown_path(&self.file("manifest.json")), message };
        let manifest = Manifest::parse(&text).map_err(invalid)?;
        manifest.experiment.validate().map_err(|e| invalid(e.to_string()))?;
        Ok(manifest)
    }

    /// `summary.json`, if the run has one that reads.
    pub fn read_summary(&self) -> Option<Summary> {
        self.read_text("summary.json").ok().and_then(|t| serde_json::from_str(&t).ok())
    }

    /// `metrics.csv`: a header and one row per cycle, written whole (atomically).
    pub fn write_metrics(&self, exp: &Experiment, rows: &[CycleMetrics]) -> Result<(), OutputError> {
        write_atomic(&self.file("metrics.csv"), crate::engine::metrics::render_csv(exp, rows).as_bytes())
    }

    /// `metrics.csv` as columns.
    pub fn read_metrics(&self) -> Result<MetricsTable, OutputError> {
        let text = self.read_text("metrics.csv")?;
        crate::engine::metrics::parse_csv(&text)
            .map_err(|message| OutputError::Invalid { path: shown_path(&self.file("metrics.csv")), message })
    }

    /// After a cycle (what `train` and `sweep` both do): every `every` cycles, at the run's
    /// end and where training leaves it (`last`: a stop), [`RunDir::save`]. `metrics.csv`
    /// follows the checkpoints: rewritten after every cycle it would be O(cycles²) bytes,
    /// 0.47 GB for a 32-seed paper sweep.
    pub fn record_cycle(&self, exp: &Experiment, run: &Run, rows: &[CycleMetrics], every: u32, last: bool) -> Result<(), OutputError> {
        if last || run.cycles_done.is_multiple_of(every.max(1)) || run.finished(exp) {
            self.save(exp, run, rows)?;
        }
        Ok(())
    }

    /// `metrics.csv` and the checkpoint, each written whole and atomically, metrics first:
    /// the two always hold the same cycles once the checkpoint is written.
    pub fn save(&self, exp: &Experiment, run: &Run, rows: &[CycleMetrics]) -> Result<(), OutputError> {
        self.write_metrics(exp, rows)?;
        self.write_checkpoint(exp, run, rows)
    }

    /// Removes temporary files a killed writer left here; returns how many.
    pub fn remove_stale_temporaries(&self) -> usize {
        atomic::remove_stale(&self.path)
    }
}
