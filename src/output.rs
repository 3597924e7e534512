//! The run directory (SPEC §7): `manifest.json`, `metrics.csv`, `summary.json` and
//! `checkpoint.bin`, every file written atomically (a temporary file in the same directory,
//! then a rename), so a crash never leaves a half-written file.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::cmac::{QTable, WEIGHTS_PER_CMAC};
use crate::cmac::table::JOINTS;
use crate::engine::{bias_columns, gating_columns, CycleMetrics, Run, RunState};
use crate::experiment::Experiment;

/// The build's version and git commit.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
pub const GIT_COMMIT: &str = env!("CQLARM_GIT_COMMIT");

/// A file that could not be read or written: names it.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("cannot write {path}: {source}")]
    Write { path: String, source: std::io::Error },
    #[error("cannot read {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let fail = |source| OutputError::Write { path: path.display().to_string(), source };
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(fail)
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
}

/// One learner's run directory.
#[derive(Clone, Debug)]
pub struct RunDir {
    pub path: PathBuf,
}

const CHECKPOINT_MAGIC: &[u8] = b"CQLARM-CHECKPOINT-1\n";

/// The checkpoint's header: the run's state and the metrics so far.
#[derive(Serialize, Deserialize)]
struct CheckpointHeader {
    modules: usize,
    state: RunState,
    metrics: Vec<CycleMetrics>,
}

impl RunDir {
    /// Creates the directory (and its parents) for a new run; refuses one that already holds
    /// a run, so nothing is overwritten.
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        let dir = RunDir { path: path.to_path_buf() };
        if dir.file("manifest.json").exists() {
            return Err(OutputError::Invalid {
                path: path.display().to_string(),
                message: "already holds a run (manifest.json); choose another --out".into(),
            });
        }
        std::fs::create_dir_all(path).map_err(|source| OutputError::Write { path: path.display().to_string(), source })?;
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

    pub fn read_manifest(&self) -> Result<Manifest, OutputError> {
        let path = self.file("manifest.json");
        let text = std::fs::read_to_string(&path).map_err(|source| OutputError::Read { path: path.display().to_string(), source })?;
        serde_json::from_str(&text).map_err(|e| OutputError::Invalid { path: path.display().to_string(), message: e.to_string() })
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

    /// After a cycle: `metrics.csv` rewritten, and the checkpoint every `every` cycles and at
    /// the run's end (what `train` and `sweep` both do).
    pub fn record_cycle(&self, exp: &Experiment, run: &Run, rows: &[CycleMetrics], every: u32) -> Result<(), OutputError> {
        self.write_metrics(exp, rows)?;
        if run.cycles_done % every.max(1) == 0 || run.finished(exp) {
            self.write_checkpoint(run, rows)?;
        }
        Ok(())
    }

    /// `checkpoint.bin`: a magic line, a JSON header line (run state, metrics so far), then
    /// the Q weights (11 little-endian f32 per cell, in layout order).
    pub fn write_checkpoint(&self, run: &Run, metrics: &[CycleMetrics]) -> Result<(), OutputError> {
        let header = CheckpointHeader { modules: run.learner.q.modules(), state: run.state(), metrics: metrics.to_vec() };
        let mut bytes = CHECKPOINT_MAGIC.to_vec();
        bytes.extend(serde_json::to_vec(&header).expect("serialisable"));
        bytes.push(b'\n');
        bytes.extend(run.learner.q.to_bytes());
        write_atomic(&self.file("checkpoint.bin"), &bytes)
    }

    /// The run and its metrics from `checkpoint.bin`.
    pub fn read_checkpoint(&self, exp: &Experiment) -> Result<(Run, Vec<CycleMetrics>), OutputError> {
        let path = self.file("checkpoint.bin");
        let shown = path.display().to_string();
        let invalid = |message: String| OutputError::Invalid { path: shown.clone(), message };
        let bytes = std::fs::read(&path).map_err(|source| OutputError::Read { path: shown.clone(), source })?;
        let rest = bytes.strip_prefix(CHECKPOINT_MAGIC).ok_or_else(|| invalid("not a cqlarm checkpoint".into()))?;
        let end = rest.iter().position(|&b| b == b'\n').ok_or_else(|| invalid("truncated header".into()))?;
        let header: CheckpointHeader = serde_json::from_slice(&rest[..end]).map_err(|e| invalid(format!("header: {e}")))?;
        let q = QTable::from_bytes(header.modules, &rest[end + 1..]).ok_or_else(|| invalid("weights truncated or of the wrong size".into()))?;
        if header.modules != exp.learner.modules {
            return Err(invalid(format!("{} modules, the manifest says {}", header.modules, exp.learner.modules)));
        }
        let run = Run::restore(exp, header.state, q).map_err(invalid)?;
        Ok((run, header.metrics))
    }
}
