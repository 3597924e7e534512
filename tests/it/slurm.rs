//! Scale-out on a real single-node Slurm cluster (SPEC §9; `.ci/slurm.sh` starts one from
//! Debian's slurm-wlm and munge): `sweep --slurm --submit` as a 4-task job array, one task
//! requeued (`scontrol requeue`) while it runs, ends byte-identical to a single-process sweep
//! of the same plan, and `report` merges the shards. Without a cluster (no `SLURM_CONF`) the
//! test says so and passes, unless `CQLARM_REQUIRE_SLURM=1` (as `.ci/run` sets).

use std::process::Command;
use std::time::{Duration, Instant};

use crate::common::{cqlarm, ok, read};

fn slurm_available() -> bool {
    std::env::var_os("SLURM_CONF").is_some() && Command::new("sinfo").arg("-h").output().is_ok_and(|o| o.status.success())
}

fn squeue(job: &str) -> String {
    let o = Command::new("squeue").args(["-h", "-j", job, "-o", "%i %T"]).output().expect("squeue runs");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Property: a sweep run as a Slurm job array of 4 tasks — task 1 requeued while it runs,
/// so that it is stopped by SIGTERM and restarted — gives every learner's checkpoint and
/// metrics byte for byte as one process does, and task 1's log of sessions shows that it
/// resumed (ran fewer learner-cycles than its shard holds).
#[test]
fn a_job_array_with_a_requeued_task_equals_one_process() {
    if !slurm_available() {
        assert_ne!(
            std::env::var("CQLARM_REQUIRE_SLURM").as_deref(),
            Ok("1"),
            "CQLARM_REQUIRE_SLURM=1 but no Slurm cluster answers (start one with .ci/slurm.sh)"
        );
        eprintln!("SKIPPED: no Slurm cluster (SLURM_CONF unset or sinfo fails); .ci/slurm.sh starts one");
        return;
    }
    let dir = crate::common::scratch("slurm", "array");
    let plan = [
        "--seeds",
        "4",
        "--ablation",
        "baseline",
        "--ablation",
        "noise",
        "--scale",
        "quick",
        "--trials-per-cycle",
        "400",
        "--cycles-elemental",
        "10",
        "--cycles-composite",
        "3",
        "--eval-starts",
        "30",
        "--checkpoint-every",
        "2",
    ];
    let single = dir.join("single");
    let mut args = vec!["sweep", "--quiet", "--out", single.to_str().unwrap()];
    args.extend(plan);
    ok(&cqlarm(&args));

    let array = dir.join("array");
    let mut args = vec!["sweep", "--out", array.to_str().unwrap(), "--slurm", "--array-size", "4", "--cpus-per-task", "1", "--submit"];
    args.extend(plan);
    let o = cqlarm(&args);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    let job = text.split_whitespace().last().expect("a job id").to_string();
    assert!(array.join("sweep.sbatch").is_file());

    // Requeue task 1 once it runs and has written a checkpoint.
    let task = format!("{job}_1");
    let shard1 = array.join("shard-1");
    let start = Instant::now();
    loop {
        let running = squeue(&task).contains("RUNNING");
        let checkpointed = std::fs::read_dir(&shard1)
            .map(|d| {
                d.flatten().any(|v| {
                    v.path().is_dir()
                        && std::fs::read_dir(v.path())
                            .map(|s| s.flatten().any(|l| l.path().join("checkpoint.bin").is_file()))
                            .unwrap_or(false)
                })
            })
            .unwrap_or(false);
        if running && checkpointed {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(300), "task 1 never ran: {}", squeue(&job));
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(Command::new("scontrol").args(["requeue", &task]).status().unwrap().success());
    // Wait for the whole array to finish.
    let start = Instant::now();
    while !squeue(&job).trim().is_empty() {
        assert!(start.elapsed() < Duration::from_secs(600), "the array did not finish: {}", squeue(&job));
        std::thread::sleep(Duration::from_millis(500));
    }
    // Every learner, byte for byte.
    let mut found = 0;
    for k in 0..4 {
        for variant in ["baseline", "noise"] {
            for seed in 0..4 {
                let learner = array.join(format!("shard-{k}/{variant}/seed-{seed}"));
                if !learner.exists() {
                    continue;
                }
                found += 1;
                for f in ["checkpoint.bin", "metrics.csv"] {
                    let want = single.join(format!("{variant}/seed-{seed}/{f}"));
                    assert!(read(&learner.join(f)) == read(&want), "{} differs from the single process's", learner.join(f).display());
                }
            }
        }
        assert!(array.join(format!("shard-{k}/summary.csv")).is_file(), "shard {k} did not finish");
    }
    assert_eq!(found, 8, "every learner in exactly one shard");
    // Task 1 was stopped and resumed: its last session ran only what its checkpoints lacked.
    let sessions = String::from_utf8(read(&shard1.join("sessions.jsonl"))).unwrap();
    let last: serde_json::Value = serde_json::from_str(sessions.lines().last().unwrap()).unwrap();
    assert_eq!(last["resumed"], true, "{sessions}");
    assert!(last["learner_cycles_before"].as_u64().unwrap() > 0, "{sessions}");
    // status sees the four shards finished.
    let st = cqlarm(&["status", array.to_str().unwrap()]);
    ok(&st);
    let text = String::from_utf8_lossy(&st.stdout);
    assert_eq!(text.matches(": finished;").count(), 4, "{text}");
    assert!(text.contains("all: learner-cycles 104/104 (100.0 %)"), "{text}");
    // report merges the shards.
    ok(&cqlarm(&["report", array.to_str().unwrap(), "--out", dir.join("report").to_str().unwrap()]));
    let md = String::from_utf8(read(&dir.join("report/report.md"))).unwrap();
    assert!(md.contains("| baseline | baseline | 4 |") && md.contains("| noise | noise | 4 |"), "{md}");
}
