//! `cqlarm status DIR`: the progress of a sweep, or of a folder of its shards, read from the
//! files while it runs — learners and learner-cycles done of the total, and per directory
//! whether it is finished, running (its lock held; the age of its newest checkpoint),
//! stopped (to be resumed) or missing.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use super::{lock, Plan, SweepError, SweepManifest};
use crate::rundir::shown_path;

/// Where one sweep directory stands.
#[derive(Clone, Debug, PartialEq)]
pub enum State {
    /// Every learner evaluated and `summary.csv` written.
    Finished,
    /// A live process holds the directory's lock.
    Running { holder: String },
    /// No process holds it and it is not finished: `--resume` continues it.
    Stopped,
}

/// One sweep (or shard) directory's progress.
#[derive(Clone, Debug)]
pub struct DirStatus {
    pub dir: PathBuf,
    pub shard: Option<super::Shard>,
    pub state: State,
    pub learners: usize,
    pub learners_finished: usize,
    pub learner_cycles_done: u64,
    pub learner_cycles: u64,
    /// Seconds since the newest checkpoint of the directory was written.
    pub checkpoint_age: Option<f64>,
}

/// `cqlarm status`'s lines for `dir` ([`status`]): one per sweep directory, the total when
/// there are several, and the shards that are missing.
pub fn lines(dir: &Path) -> Result<Vec<String>, SweepError> {
    let (dirs, missing) = status(dir)?;
    let mut lines: Vec<String> = dirs.iter().map(DirStatus::line).collect();
    let (done, total): (u64, u64) = dirs.iter().fold((0, 0), |(a, b), d| (a + d.learner_cycles_done, b + d.learner_cycles));
    if dirs.len() > 1 {
        lines.push(format!("all: learner-cycles {done}/{total} ({:.1} %)", 100.0 * done as f64 / total.max(1) as f64));
    }
    lines.extend(missing.iter().map(|m| format!("missing: {m} (no directory holds it yet)")));
    Ok(lines)
}

/// The status of `dir`: a sweep directory, or a folder whose sub-directories are sweeps
/// (shards); shards of a sharded plan that are absent are listed as missing.
pub fn status(dir: &Path) -> Result<(Vec<DirStatus>, Vec<String>), SweepError> {
    // A sweep manifest that reads is checked as strictly as `sweep` checks its input.
    let read = |d: &Path| -> Result<Option<Plan>, SweepError> {
        match SweepManifest::find(d) {
            None => Ok(None),
            Some(m) => match m.plan.check() {
                Ok(()) => Ok(Some(m.plan)),
                Err(message) => {
                    Err(SweepError::Output(crate::rundir::OutputError::Invalid { path: shown_path(&d.join("manifest.json")), message }))
                }
            },
        }
    };
    let mut dirs: Vec<(PathBuf, Plan)> = Vec::new();
    if let Some(plan) = read(dir)? {
        dirs.push((dir.to_path_buf(), plan));
    } else if let Ok(entries) = std::fs::read_dir(dir) {
        let mut subs: Vec<PathBuf> = entries.flatten().map(|e| e.path()).filter(|p| p.is_dir()).collect();
        subs.sort();
        for d in subs {
            if let Some(p) = read(&d)? {
                dirs.push((d, p));
            }
        }
    }
    if dirs.is_empty() {
        return Err(SweepError::Missing(shown_path(dir)));
    }
    let out: Vec<DirStatus> = dirs.iter().map(|(d, plan)| one(d, plan)).collect();
    // Shards of an n-way plan that no directory holds.
    let mut missing = Vec::new();
    if let Some(count) = out.iter().find_map(|s| s.shard.map(|s| s.count)) {
        for i in 0..count {
            if !out.iter().any(|s| s.shard.is_some_and(|s| s.index == i)) {
                missing.push(format!("shard {i}/{count}"));
            }
        }
    }
    Ok((out, missing))
}

fn one(dir: &Path, plan: &Plan) -> DirStatus {
    let mut s = DirStatus {
        dir: dir.to_path_buf(),
        shard: plan.shard,
        state: State::Stopped,
        learners: plan.learners.len(),
        learners_finished: 0,
        learner_cycles_done: 0,
        learner_cycles: plan.learner_cycles(),
        checkpoint_age: None,
    };
    let mut newest: Option<SystemTime> = None;
    for l in &plan.learners {
        let d = dir.join(&l.dir);
        let rows = std::fs::read_to_string(d.join("metrics.csv")).map(|t| t.lines().count().saturating_sub(1)).unwrap_or(0);
        s.learner_cycles_done += rows as u64;
        s.learners_finished += d.join("summary.json").is_file() as usize;
        if let Ok(t) = std::fs::metadata(d.join("checkpoint.bin")).and_then(|m| m.modified()) {
            newest = Some(newest.map_or(t, |n| n.max(t)));
        }
    }
    s.checkpoint_age = newest.and_then(|t| t.elapsed().ok()).map(|e| e.as_secs_f64());
    s.state = match lock::holder(dir) {
        Some(holder) => State::Running { holder },
        None if dir.join("summary.csv").is_file() && s.learners_finished == s.learners => State::Finished,
        None => State::Stopped,
    };
    s
}

impl DirStatus {
    /// One line of `cqlarm status`.
    pub fn line(&self) -> String {
        let shard = self.shard.map(|s| format!(" (shard {}/{})", s.index, s.count)).unwrap_or_default();
        let state = match &self.state {
            State::Finished => "finished".to_string(),
            State::Running { holder } => {
                format!("running ({holder}{})", self.checkpoint_age.map(|a| format!(", last checkpoint {a:.0} s ago")).unwrap_or_default())
            }
            State::Stopped => "stopped: continue it with --resume".to_string(),
        };
        let pct = 100.0 * self.learner_cycles_done as f64 / self.learner_cycles.max(1) as f64;
        format!(
            "{}{shard}: {state}; learners {}/{} finished; learner-cycles {}/{} ({pct:.1} %)",
            self.dir.display(),
            self.learners_finished,
            self.learners,
            self.learner_cycles_done,
            self.learner_cycles
        )
    }
}
