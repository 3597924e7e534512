//! `sweep --slurm`: the sweep as a Slurm job array (SPEC §9). Task k of an N-task array runs
//! the same sweep with `--shard k/N` into `<out>/shard-k`, starting it the first time and
//! resuming it from its checkpoints after a requeue or a restart. The whole plan is written
//! once beside the script (`job-plan.json`: every experiment resolved, world files
//! included), and every task runs its shard of that file, so no task re-reads a path of the
//! submitting command line from another directory or at another time; every task appends
//! to its own log. Nothing here schedules work: Slurm does.

use std::path::{Path, PathBuf};

use super::plan::JOB_PLAN;
use super::{Plan, SweepError};
use crate::rundir::{shown_path, write_atomic, OutputError};

/// What the job array asks of Slurm.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Job {
    /// Tasks in the array: the sweep's shards.
    pub tasks: usize,
    pub partition: Option<String>,
    /// Wall-time limit per task, `HH:MM:SS` (or anything sbatch's `--time` takes).
    pub time: Option<String>,
    pub cpus_per_task: usize,
}

/// A word quoted for a POSIX shell: 'it''s' style, so any byte but NUL survives.
pub fn quote(word: &str) -> String {
    if !word.is_empty() && word.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c)) {
        return word.to_string();
    }
    format!("'{}'", word.replace('\'', "'\\''"))
}

/// The batch script of `job`: task k runs `binary` on shard k of the plan in
/// `out/job-plan.json`, into `out/shard-k`.
pub fn script(binary: &Path, out: &Path, job: &Job) -> String {
    let out = out.display().to_string();
    let mut s = String::from("#!/bin/bash\n");
    s += "# Written by `cqlarm sweep --slurm`: task k runs shard k of the sweep; a requeued or\n";
    s += "# restarted task resumes from its checkpoints. Submit with: sbatch THIS_FILE\n";
    s += "#SBATCH --job-name=cqlarm-sweep\n";
    s += &format!("#SBATCH --array=0-{}\n", job.tasks - 1);
    s += "#SBATCH --requeue\n";
    s += "#SBATCH --open-mode=append\n";
    s += &format!("#SBATCH --output={}/shard-%a/slurm-%A_%a.log\n", quote(&out));
    s += &format!("#SBATCH --cpus-per-task={}\n", job.cpus_per_task);
    // SIGTERM first on preemption or requeue; each learner stops at the end of its cycle.
    s += "#SBATCH --signal=TERM@60\n";
    if let Some(p) = &job.partition {
        s += &format!("#SBATCH --partition={}\n", quote(p));
    }
    if let Some(t) = &job.time {
        s += &format!("#SBATCH --time={}\n", quote(t));
    }
    s += "set -u\n";
    s += &format!("dir={}/shard-$SLURM_ARRAY_TASK_ID\n", quote(&out));
    s += "resume=\"\"\n";
    s += "[ -f \"$dir/manifest.json\" ] && resume=--resume\n";
    s += &format!(
        "exec {} sweep --from-plan {} --shard \"$SLURM_ARRAY_TASK_ID/{}\" --out \"$dir\" \
         --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\" --quiet $resume\n",
        quote(&binary.display().to_string()),
        quote(&format!("{out}/{JOB_PLAN}")),
        job.tasks,
        job.cpus_per_task
    );
    s
}

/// Writes `<out>/job-plan.json` (the whole `plan`), `<out>/sweep.sbatch` and the shard
/// directories its logs go to; returns the script's path.
pub fn write(binary: &Path, plan: &Plan, out: &Path, job: &Job) -> Result<PathBuf, SweepError> {
    if job.tasks == 0 || job.cpus_per_task == 0 {
        return Err(SweepError::Request("--array-size and --cpus-per-task must be at least 1".into()));
    }
    if plan.shard.is_some() {
        return Err(SweepError::Request("--slurm shards the sweep itself: drop --shard".into()));
    }
    for k in 0..job.tasks {
        let d = out.join(format!("shard-{k}"));
        std::fs::create_dir_all(&d).map_err(|e| OutputError::Write { path: shown_path(&d), source: e })?;
    }
    let mut text = serde_json::to_string_pretty(plan).expect("serialisable");
    text.push('\n');
    write_atomic(&out.join(JOB_PLAN), text.as_bytes())?;
    let path = out.join("sweep.sbatch");
    write_atomic(&path, script(binary, out, job).as_bytes())?;
    Ok(path)
}

/// `cqlarm sweep --slurm`: writes the job script ([`write()`]) and, with `submit_it`, submits it
/// ([`submit()`]); returns the lines to print (what was written, and the job id or the
/// command that submits it).
pub fn prepare(binary: &Path, plan: &Plan, out: &Path, job: &Job, submit_it: bool) -> Result<Vec<String>, SweepError> {
    let script = write(binary, plan, out, job)?;
    let mut lines = vec![format!(
        "wrote {} ({} tasks: shard k of {} learners into {}/shard-k)",
        script.display(),
        job.tasks,
        plan.learners.len(),
        out.display()
    )];
    if submit_it {
        let id = submit(&script)?;
        lines.push(format!("submitted: job {id}"));
    } else {
        lines.push(format!("submit it with: sbatch {}", script.display()));
    }
    Ok(lines)
}

/// Submits `script` with `sbatch`; returns the job id it printed.
pub fn submit(script: &Path) -> Result<String, SweepError> {
    let o = std::process::Command::new("sbatch").arg("--parsable").arg(script).output().map_err(|e| {
        SweepError::Request(if e.kind() == std::io::ErrorKind::NotFound {
            "--submit: sbatch is not installed (no Slurm on this machine); submit the script elsewhere".into()
        } else {
            format!("--submit: cannot run sbatch: {e}")
        })
    })?;
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        return Err(SweepError::Request(format!(
            "--submit: sbatch refused the job: {}",
            err.split_whitespace().collect::<Vec<_>>().join(" ")
        )));
    }
    let id = String::from_utf8_lossy(&o.stdout).trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() {
        return Err(SweepError::Request("--submit: sbatch printed no job id".into()));
    }
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_are_quoted_once_for_the_shell() {
        assert_eq!(quote("--seeds"), "--seeds");
        assert_eq!(quote("learner.alpha_q=0.02"), "learner.alpha_q=0.02");
        assert_eq!(quote("a b"), "'a b'");
        assert_eq!(quote("it's"), "'it'\\''s'");
        assert_eq!(quote(""), "''");
        assert_eq!(quote("composite=[\"C1\"]"), "'composite=[\"C1\"]'");
    }

    #[test]
    fn the_script_names_every_option_once() {
        let job = Job { tasks: 4, partition: Some("short".into()), time: Some("01:00:00".into()), cpus_per_task: 2 };
        let s = script(Path::new("/opt/cqlarm"), Path::new("/runs/my x"), &job);
        for line in [
            "#SBATCH --array=0-3",
            "#SBATCH --requeue",
            "#SBATCH --open-mode=append",
            "#SBATCH --partition=short",
            "#SBATCH --time=01:00:00",
            "#SBATCH --cpus-per-task=2",
        ] {
            assert!(s.lines().any(|l| l == line), "{line} in\n{s}");
        }
        assert!(s.contains("exec /opt/cqlarm sweep --from-plan '/runs/my x/job-plan.json' --shard \"$SLURM_ARRAY_TASK_ID/4\""), "{s}");
        assert!(s.contains("dir='/runs/my x'/shard-$SLURM_ARRAY_TASK_ID"), "{s}");
    }
}
