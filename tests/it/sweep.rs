//! `cqlarm sweep`: its learners equal `train`'s, at any thread count; a killed sweep resumes
//! to the same result; shards partition the learners; bad input is refused.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::{cqlarm, ok, one_line_failure, read, TINY};

fn scratch(name: &str) -> crate::common::Scratch {
    crate::common::scratch("sweep", name)
}

/// A longer schedule for the kill-and-resume test: 8 + 2 cycles, a checkpoint every 2.
const LONG: [&str; 12] = [
    "--scale",
    "quick",
    "--trials-per-cycle",
    "120",
    "--cycles-elemental",
    "8",
    "--cycles-composite",
    "2",
    "--eval-starts",
    "40",
    "--checkpoint-every",
    "2",
];

fn sweep_args<'a>(out: &'a Path, schedule: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["sweep", "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(schedule);
    args.extend_from_slice(extra);
    args
}

fn sweep(out: &Path, extra: &[&str]) -> Output {
    cqlarm(&sweep_args(out, &TINY, extra))
}

/// summary.csv without its timing column (the last).
fn summary_without_seconds(dir: &Path) -> Vec<String> {
    String::from_utf8(read(&dir.join("summary.csv"))).unwrap().lines().map(|l| l.rsplit_once(',').unwrap().0.to_string()).collect()
}

/// The learner state files that must match bit for bit.
fn same_learner(a: &Path, b: &Path) {
    for f in ["checkpoint.bin", "metrics.csv"] {
        assert!(read(&a.join(f)) == read(&b.join(f)), "{} differs from {}", a.join(f).display(), b.join(f).display());
    }
}

#[test]
fn a_sweep_learner_equals_train_at_any_thread_count() {
    let dir = scratch("equal");
    let trained = dir.join("train");
    let mut args = vec!["train", "--seed", "2", "--quiet", "--out", trained.to_str().unwrap()];
    args.extend_from_slice(&TINY);
    ok(&cqlarm(&args));
    for threads in ["1", "2"] {
        let out = dir.join(format!("sweep{threads}"));
        ok(&sweep(&out, &["--seeds", "5", "--threads", threads]));
        same_learner(&out.join("baseline/seed-2"), &trained);
        let summary: serde_json::Value = serde_json::from_slice(&read(&out.join("baseline/seed-2/summary.json"))).unwrap();
        let single: serde_json::Value = serde_json::from_slice(&read(&trained.join("summary.json"))).unwrap();
        assert_eq!(summary["greedy_success"], single["greedy_success"]);
        assert_eq!(summary["agent_steps"], single["agent_steps"]);
    }
    assert_eq!(summary_without_seconds(&dir.join("sweep1")), summary_without_seconds(&dir.join("sweep2")));
    let rows = summary_without_seconds(&dir.join("sweep1"));
    assert_eq!(rows.len(), 6, "a header and one row per learner");
    assert!(rows[0].starts_with("variant,seed,greedy_T1"));
}

/// Property: the floor a sweep states holds for its own run. Its longest learner is
/// the one with the most steps (summary.json), it ran no more of them alone than it ran, the
/// work shared over the threads fits in the wall, and the bound is the larger of the two
/// parts. A lone learner runs every step alone, within the wall.
#[test]
fn a_sweep_states_the_floor_under_its_wall() {
    let dir = scratch("floor");
    let floor = |out: &Path| -> serde_json::Value {
        let sessions = String::from_utf8(read(&out.join("sessions.jsonl"))).unwrap();
        let last: serde_json::Value = serde_json::from_str(sessions.lines().last().unwrap()).unwrap();
        last["floor"].clone()
    };
    let many = dir.join("many");
    let out = sweep(&many, &["--seeds", "5", "--threads", "2"]);
    ok(&out);
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("floor: the longest learner"),
        "no floor line: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let f = floor(&many);
    let steps: Vec<(String, u64)> = (0..5)
        .map(|s| {
            let v: serde_json::Value = serde_json::from_slice(&read(&many.join(format!("baseline/seed-{s}/summary.json")))).unwrap();
            (format!("baseline/seed-{s}"), v["agent_steps"].as_u64().unwrap())
        })
        .collect();
    let most = steps.iter().map(|s| s.1).max().unwrap();
    assert_eq!(f["steps"].as_u64().unwrap(), most, "{f}");
    assert!(steps.iter().any(|(name, n)| *n == most && f["longest"] == name.as_str()), "{f}");
    let x = |k: &str| f[k].as_f64().unwrap_or_else(|| panic!("no {k} in {f}"));
    assert!(x("alone_steps") <= x("steps"), "{f}");
    assert!(x("cpu_seconds") / x("threads") <= x("wall_seconds"), "{f}");
    assert!(
        x("bound_seconds") >= x("cpu_seconds") / x("threads") && f["lone_seconds"].as_f64().is_none_or(|l| x("bound_seconds") >= l),
        "{f}"
    );

    let one = dir.join("one");
    ok(&sweep(&one, &["--seeds", "1", "--threads", "1"]));
    let f = floor(&one);
    assert_eq!(f["alone_steps"], f["steps"], "a lone learner runs every step alone: {f}");
    let x = |k: &str| f[k].as_f64().unwrap_or_else(|| panic!("no {k} in {f}"));
    assert!(x("alone_seconds") <= x("wall_seconds") && x("lone_seconds") <= x("wall_seconds"), "{f}");
}

/// Property: the floor's work is the sweep's own CPU time. Beside busy loops on every core
/// (twice as many spinning threads as cores), the workers' CPU seconds stay well below their
/// busy wall seconds (under 0.8 of them: a fair share is about a third), where wall time
/// counted as CPU would make the two equal.
#[test]
fn a_sweep_sharing_its_cores_reports_its_own_cpu_time() {
    use std::sync::atomic::{AtomicBool, Ordering};
    let dir = scratch("floor-busy");
    let out = dir.join("s");
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let spinners: Vec<_> = (0..2 * cores)
        .map(|_| {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let mut x = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
            })
        })
        .collect();
    let o = sweep(&out, &["--seeds", "4", "--threads", "2"]);
    stop.store(true, Ordering::Relaxed);
    for s in spinners {
        s.join().unwrap();
    }
    ok(&o);
    let sessions = String::from_utf8(read(&out.join("sessions.jsonl"))).unwrap();
    let last: serde_json::Value = serde_json::from_str(sessions.lines().last().unwrap()).unwrap();
    let f = &last["floor"];
    let x = |k: &str| f[k].as_f64().unwrap_or_else(|| panic!("no {k} in {f}"));
    assert!(x("cpu_seconds") > 0.0 && x("cpu_seconds") < 0.8 * x("busy_seconds"), "{f}");
}

#[test]
fn a_killed_sweep_resumes_to_the_uninterrupted_result() {
    let dir = scratch("resume");
    let learners = ["--seeds", "3", "--preset", "baseline", "--ablation", "noise"];
    let whole = dir.join("whole");
    ok(&cqlarm(&sweep_args(&whole, &LONG, &learners)));
    // The same sweep, killed once a checkpoint exists, then resumed.
    let killed = dir.join("killed");
    let args = sweep_args(&killed, &LONG, &learners);
    let mut child = Command::new(env!("CARGO_BIN_EXE_cqlarm")).args(&args).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    let first = killed.join("noise/seed-2/checkpoint.bin");
    let start = Instant::now();
    while !first.exists() && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(first.exists(), "no checkpoint was written");
    let finished_before_kill = killed.join("summary.csv").exists();
    let names = ["baseline/seed-0", "baseline/seed-1", "baseline/seed-2", "noise/seed-0", "noise/seed-1", "noise/seed-2"];
    // The learner-cycles the checkpoints hold: what a resume must not run again.
    let checkpointed: u64 = names
        .iter()
        .map(|l| {
            let rd = cqlarm::rundir::RunDir::open(&killed.join(l));
            match rd.read_manifest() {
                Ok(m) if rd.file("checkpoint.bin").exists() => rd.read_checkpoint(&m.experiment).unwrap().0.cycles_done as u64,
                _ => 0,
            }
        })
        .sum();
    // A temporary file left by a write the kill interrupted is removed by the resume.
    let stale = killed.join("noise/seed-2/.checkpoint.tmp-999999.bin");
    std::fs::write(&stale, b"half a checkpoint").unwrap();
    let mut resume = args.clone();
    resume.push("--resume");
    ok(&cqlarm(&resume));
    for learner in names {
        same_learner(&killed.join(learner), &whole.join(learner));
    }
    assert_eq!(summary_without_seconds(&killed), summary_without_seconds(&whole));
    assert!(!finished_before_kill, "the sweep finished before it was killed: make it longer");
    assert!(!stale.exists(), "the stale temporary file was not removed");
    // Resuming is not retraining: the resumed process ran only the cycles after the checkpoints.
    let sessions = String::from_utf8(read(&killed.join("sessions.jsonl"))).unwrap();
    let last: serde_json::Value = serde_json::from_str(sessions.lines().last().unwrap()).unwrap();
    let total = 6 * 10;
    assert!(checkpointed > 0, "nothing was checkpointed before the kill");
    assert_eq!(last["resumed"], true);
    assert_eq!(last["learner_cycles_before"], checkpointed, "{sessions}");
    assert_eq!(last["learner_cycles_run"], total - checkpointed, "{sessions}");
}

/// Property: a learner whose weights diverge stops alone. In a sweep of a steady
/// variant and one with an absurd α_Q, every wild learner is marked `diverged` with the cycle
/// it stopped at (its metrics end there), and every steady learner finishes bit-identical to a
/// sweep without the wild ones.
#[test]
fn a_diverging_learner_stops_alone_and_the_others_are_unchanged() {
    let dir = scratch("diverge");
    let steady = "[[variant]]\nname = \"steady\"\npreset = \"baseline\"\n";
    let wild = "[[variant]]\nname = \"wild\"\npreset = \"baseline\"\nset = { \"learner.alpha_q\" = 1000.0 }\n";
    let (both_plan, alone_plan) = (dir.join("both.toml"), dir.join("alone.toml"));
    std::fs::write(&both_plan, format!("{wild}\n{steady}")).unwrap();
    std::fs::write(&alone_plan, steady).unwrap();
    let (both, alone) = (dir.join("both"), dir.join("alone"));
    ok(&sweep(&both, &["--plan", both_plan.to_str().unwrap(), "--seeds", "3"]));
    ok(&sweep(&alone, &["--plan", alone_plan.to_str().unwrap(), "--seeds", "3"]));

    let summary = String::from_utf8(read(&both.join("summary.csv"))).unwrap();
    let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    let (variant, diverged, diverged_at) = (col("variant"), col("diverged"), col("diverged_at"));
    let rows: Vec<Vec<&str>> = summary.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6);
    for (seed, r) in rows.iter().filter(|r| r[variant] == "wild").enumerate() {
        assert_eq!(r[diverged], "true", "wild learner {seed} did not diverge: {r:?}");
        let at: usize = r[diverged_at].parse().unwrap_or_else(|_| panic!("no diverged_at: {r:?}"));
        assert!((1..=5).contains(&at), "diverged_at {at}");
        let metrics = String::from_utf8(read(&both.join(format!("wild/seed-{seed}/metrics.csv")))).unwrap();
        assert_eq!(metrics.lines().count() - 1, at, "a diverged learner stops at the cycle it diverged");
    }
    for r in rows.iter().filter(|r| r[variant] == "steady") {
        assert_eq!(r[diverged], "false", "{r:?}");
    }
    for seed in 0..3 {
        same_learner(&both.join(format!("steady/seed-{seed}")), &alone.join(format!("steady/seed-{seed}")));
    }
}

#[test]
fn shards_partition_the_learners() {
    let dir = scratch("shards");
    let all = dir.join("all");
    ok(&sweep(&all, &["--seeds", "3", "--ablation", "baseline", "--ablation", "six-modules"]));
    let mut seen = Vec::new();
    for i in 0..2 {
        let out = dir.join(format!("shard{i}"));
        ok(&sweep(&out, &["--seeds", "3", "--ablation", "baseline", "--ablation", "six-modules", "--shard", &format!("{i}/2")]));
        for a in ["baseline", "six-modules"] {
            for s in 0..3 {
                let learner = format!("{a}/seed-{s}");
                if out.join(&learner).exists() {
                    same_learner(&out.join(&learner), &all.join(&learner));
                    seen.push(learner);
                }
            }
        }
    }
    seen.sort();
    assert_eq!(seen.len(), 6, "every learner in exactly one shard: {seen:?}");
    seen.dedup();
    assert_eq!(seen.len(), 6);
    // report reads the shards' directories together: 3 seeds of each variant.
    let o = cqlarm(&[
        "report",
        dir.join("shard0").to_str().unwrap(),
        dir.join("shard1").to_str().unwrap(),
        "--out",
        dir.join("report").to_str().unwrap(),
    ]);
    ok(&o);
    let md = String::from_utf8(read(&dir.join("report/report.md"))).unwrap();
    assert!(md.contains("| baseline | baseline | 3 |") && md.contains("| six-modules | six-modules | 3 |"), "{md}");
    // The same learners twice (the whole sweep beside its shards): each seed counted once.
    ok(&cqlarm(&["report", dir.to_str().unwrap(), "--out", dir.join("report2").to_str().unwrap()]));
    let md = String::from_utf8(read(&dir.join("report2/report.md"))).unwrap();
    assert!(md.contains("| baseline | baseline | 3 |") && md.contains("appears in more than one directory"), "{md}");
}

#[test]
fn sweep_rejects_bad_input_and_overwrites_nothing() {
    let dir = scratch("bad");
    let out = dir.join("s");
    let e = one_line_failure(&sweep(&out, &["--seeds", "2", "--ablation", "gravity"]));
    assert!(e.contains("gravity") && e.contains("singh-all-tasks, monolithic, reward-machine, reward-machine-all-tasks, all"), "{e}");
    let e = one_line_failure(&sweep(&out, &["--seeds", "0"]));
    assert!(e.contains("--seeds must be at least 1"), "{e}");
    let e = one_line_failure(&sweep(&out, &["--seeds", "2", "--shard", "2/2"]));
    assert!(e.contains("out of range"), "{e}");
    let e = one_line_failure(&sweep(&out, &["--seeds", "2", "--shard", "x"]));
    assert!(e.contains("i/n"), "{e}");
    let e = one_line_failure(&sweep(&out, &["--seeds", "2", "--resume"]));
    assert!(e.contains("no sweep to resume"), "{e}");
    assert!(!out.exists(), "nothing is created by a refused sweep");
    // A finished sweep: neither a second sweep nor a resume of another configuration
    // changes it.
    ok(&sweep(&out, &["--seeds", "2"]));
    let before = read(&out.join("baseline/seed-1/checkpoint.bin"));
    let e = one_line_failure(&sweep(&out, &["--seeds", "2"]));
    assert!(e.contains("already holds a sweep"), "{e}");
    let e = one_line_failure(&sweep(&out, &["--seeds", "3", "--resume"]));
    assert!(e.contains("different configuration") && e.contains("seeds"), "{e}");
    let e = one_line_failure(&sweep(&out, &["--seeds", "2", "--resume", "--set", "learner.alpha_q=0.01"]));
    assert!(e.contains("different configuration"), "{e}");
    assert_eq!(read(&out.join("baseline/seed-1/checkpoint.bin")), before);
    // Resuming a finished sweep changes nothing either.
    ok(&sweep(&out, &["--seeds", "2", "--resume"]));
    assert_eq!(read(&out.join("baseline/seed-1/checkpoint.bin")), before);
}

#[test]
fn dry_run_prints_the_plan_and_writes_nothing() {
    let dir = scratch("dry");
    let out = dir.join("s");
    let o = sweep(&out, &["--seeds", "4", "--ablation", "all", "--dry-run"]);
    ok(&o);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("40 learner(s) of 4 seed(s) × 10 variant(s)"), "{text}");
    // Each variant's difference from the baseline, and nothing else.
    assert!(text.contains("baseline (preset baseline): the baseline"), "{text}");
    assert!(text.contains("six-modules (preset six-modules): learner.modules: 3 → 6\n"), "{text}");
    assert!(text.contains("memory:") && text.contains("estimated agent steps:") && text.contains("min"), "{text}");
    assert!(!out.exists());
}

/// Sends SIGTERM to `pid`.
fn terminate(pid: u32) {
    assert!(Command::new("kill").args(["-TERM", &pid.to_string()]).status().unwrap().success());
}

/// Waits until `path` exists (or 60 s pass).
fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Property: a sweep sent SIGTERM stops at the next cycle boundary with every learner
/// checkpointed there and exit status 143 (128 + SIGTERM); resumed, it ends byte-identical
/// to an uninterrupted sweep. Tried at three moments (after 1, 3 and 6 cycles' metrics).
#[test]
fn a_terminated_sweep_stops_cleanly_and_resumes_to_the_same_result() {
    let dir = scratch("sigterm");
    let learners = ["--seeds", "3", "--ablation", "baseline", "--ablation", "noise", "--checkpoint-every", "5"];
    let schedule = &LONG[..10];
    let whole = dir.join("whole");
    ok(&cqlarm(&sweep_args(&whole, schedule, &learners)));
    let mut stopped = 0;
    for (k, after) in [1usize, 3, 6].into_iter().enumerate() {
        let out = dir.join(format!("term{k}"));
        let args = sweep_args(&out, schedule, &learners);
        let child = Command::new(env!("CARGO_BIN_EXE_cqlarm")).args(&args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
        // Wait for the metrics of cycle `after` of the last learner, then ask it to stop.
        let metrics = out.join("noise/seed-2/metrics.csv");
        let start = Instant::now();
        while std::fs::read_to_string(&metrics).map(|t| t.lines().count()).unwrap_or(0) < after + 1
            && start.elapsed() < Duration::from_secs(60)
        {
            std::thread::sleep(Duration::from_millis(2));
        }
        terminate(child.id());
        let o = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        if out.join("summary.csv").exists() {
            continue; // It finished before the signal arrived: nothing to resume.
        }
        assert_eq!(o.status.code(), Some(143), "{stderr}");
        assert!(stderr.contains("--resume"), "{stderr}");
        stopped += 1;
        // Every learner's checkpoint is at the cycle its metrics reached.
        for l in ["baseline/seed-0", "noise/seed-2"] {
            let rd = cqlarm::rundir::RunDir::open(&out.join(l));
            let m = rd.read_manifest().unwrap();
            let (run, rows) = rd.read_checkpoint(&m.experiment).unwrap();
            let recorded = std::fs::read_to_string(rd.file("metrics.csv")).unwrap().lines().count() - 1;
            assert_eq!((run.cycles_done as usize, rows.len()), (recorded, recorded), "{l}: checkpointed at the boundary");
        }
        let mut resume = args.clone();
        resume.push("--resume");
        ok(&cqlarm(&resume));
        for l in ["baseline/seed-0", "baseline/seed-1", "baseline/seed-2", "noise/seed-0", "noise/seed-1", "noise/seed-2"] {
            same_learner(&out.join(l), &whole.join(l));
        }
        assert_eq!(summary_without_seconds(&out), summary_without_seconds(&whole));
    }
    assert!(stopped >= 2, "only {stopped} of 3 sweeps were still running when signalled: make them longer");
}

/// Property: while a sweep runs, a second process on its directory is refused with one line
/// naming the holder (pid and host); once the holder is killed (SIGKILL: no chance to
/// clean up), the kernel has released the lock and a resume takes the directory over.
#[test]
fn a_directory_in_use_is_refused_and_a_dead_holders_is_taken_over() {
    let dir = scratch("lock");
    let out = dir.join("s");
    // Long enough (≈ 2 s on 2 cores alone) that the holder is still running when the second
    // process and `status` look: `LONG` (≈ 0.2 s) finished first on an idle machine.
    let schedule = [
        "--scale",
        "quick",
        "--trials-per-cycle",
        "2500",
        "--cycles-elemental",
        "8",
        "--cycles-composite",
        "2",
        "--eval-starts",
        "20",
        "--checkpoint-every",
        "2",
    ];
    let args = sweep_args(&out, &schedule, &["--seeds", "2"]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_cqlarm")).args(&args).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    wait_for(&out.join("baseline/seed-1/metrics.csv"));
    let mut resume = args.clone();
    resume.push("--resume");
    let e = one_line_failure(&cqlarm(&resume));
    assert!(e.contains("in use by") && e.contains(&format!("pid {}", child.id())), "{e}");
    let status = cqlarm(&["status", out.to_str().unwrap()]);
    ok(&status);
    let text = String::from_utf8_lossy(&status.stdout);
    assert!(text.contains("running (pid") && text.contains("learners 0/2 finished"), "{text}");
    child.kill().unwrap();
    child.wait().unwrap();
    ok(&cqlarm(&resume));
    let text = String::from_utf8(cqlarm(&["status", out.to_str().unwrap()]).stdout).unwrap();
    assert!(text.contains("finished; learners 2/2 finished; learner-cycles 20/20 (100.0 %)"), "{text}");
}

/// Property: `--slurm` writes a job-array script that repeats the sweep's options exactly once
/// and names the shard, and writes no sweep; `--submit` where there is no `sbatch` fails with
/// one line and exit 1.
#[test]
fn slurm_writes_the_job_array_and_submit_needs_sbatch() {
    let dir = scratch("slurm");
    let out = dir.join("s");
    let o = cqlarm(&[
        "sweep",
        "--seeds",
        "6",
        "--ablation",
        "noise",
        "--set",
        "world.tolerance=0.05",
        "--scale",
        "quick",
        "--out",
        out.to_str().unwrap(),
        "--slurm",
        "--array-size",
        "3",
        "--time",
        "00:30:00",
    ]);
    ok(&o);
    let script = String::from_utf8(read(&out.join("sweep.sbatch"))).unwrap();
    for line in ["#SBATCH --array=0-2", "#SBATCH --requeue", "#SBATCH --open-mode=append", "#SBATCH --time=00:30:00"] {
        assert!(script.lines().any(|l| l == line), "{line}:\n{script}");
    }
    // Every task runs its shard of the whole plan written beside the script, not the
    // submitting command line again.
    let exec = script.lines().find(|l| l.starts_with("exec ")).unwrap();
    assert!(exec.contains(&format!("--from-plan {}/job-plan.json", out.display())), "{exec}");
    assert!(
        exec.contains("--shard \"$SLURM_ARRAY_TASK_ID/3\"")
            && !exec.contains("--slurm")
            && !exec.contains("--time")
            && !exec.contains("--seeds"),
        "{exec}"
    );
    let job: serde_json::Value = serde_json::from_slice(&read(&out.join("job-plan.json"))).unwrap();
    assert_eq!(job["seeds"].as_array().unwrap().len(), 6);
    assert_eq!(job["experiments"][0]["world"]["tolerance"], 0.05);
    assert!(job["shard"].is_null());
    assert!(!out.join("manifest.json").exists(), "--slurm writes the script, not a sweep");
    let o = Command::new(env!("CARGO_BIN_EXE_cqlarm"))
        .args(["sweep", "--seeds", "1", "--scale", "quick", "--out", dir.join("t").to_str().unwrap(), "--slurm", "--submit"])
        .env("PATH", dir.join("no-bin"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let e = one_line_failure(&o);
    assert!(e.contains("sbatch is not installed"), "{e}");
}

/// A job array's task runs from wherever Slurm starts it: a sweep submitted with relative
/// `--plan` and `--world` paths still runs, because the task reads the plan `--slurm` wrote
/// (every experiment resolved), not those paths again.
#[test]
fn a_slurm_task_runs_from_another_directory_with_relative_paths() {
    let dir = scratch("slurm-cwd");
    std::fs::create_dir_all(dir.join("rel")).unwrap();
    std::fs::copy(concat!(env!("CARGO_MANIFEST_DIR"), "/cases/world.toml"), dir.join("rel/w.toml")).unwrap();
    std::fs::write(dir.join("rel/plan.toml"), "[[variant]]\nname = \"b\"\npreset = \"baseline\"\n").unwrap();
    let mut args =
        vec!["sweep", "--seeds", "2", "--plan", "rel/plan.toml", "--world", "rel/w.toml", "--out", "out", "--slurm", "--array-size", "2"];
    args.extend_from_slice(&TINY);
    ok(&Command::new(env!("CARGO_BIN_EXE_cqlarm")).args(&args).current_dir(&*dir).output().unwrap());
    let elsewhere = scratch("slurm-cwd-elsewhere");
    let task = Command::new("bash")
        .arg(dir.join("out/sweep.sbatch"))
        .current_dir(&*elsewhere)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_CPUS_PER_TASK", "1")
        .output()
        .unwrap();
    ok(&task);
    assert!(dir.join("out/shard-1/b/seed-1/summary.json").is_file(), "shard 1 holds seed 1");
    assert!(!dir.join("out/shard-1/b/seed-0").exists(), "seed 0 is shard 0's");
}

/// A sweep of grid variants (`<preset>_<point>`) reports where each claim holds: one column
/// per point, each point judged from its own variants, and `report --judge` writes the same
/// grid again from `data/` alone; the main claims table leaves the grid's variants out.
#[test]
fn a_grid_sweep_reports_each_points_claims_and_judge_writes_them_again() {
    let dir = scratch("grid");
    let plan = dir.join("grid.toml");
    let mut text = String::new();
    for (point, rate) in [("g0.05-step", 0.05), ("g0.02-stage", 0.02)] {
        let selection = point.rsplit('-').next().unwrap();
        for preset in ["baseline", "singh-rules"] {
            text += &format!(
                "[[variant]]\nname = \"{preset}_{point}\"\npreset = \"{preset}\"\nset = {{ \"learner.gating_rate\" = {rate}, \"learner.selection\" = \"{selection}\" }}\n\n"
            );
        }
    }
    std::fs::write(&plan, text).unwrap();
    let runs = dir.join("runs");
    ok(&sweep(&runs, &["--plan", plan.to_str().unwrap(), "--seeds", "2"]));
    let out = dir.join("report");
    ok(&cqlarm(&["report", runs.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let grid = String::from_utf8(read(&out.join("robustness.md"))).unwrap();
    let header = grid.lines().find(|l| l.starts_with("| # | claim |")).unwrap_or_else(|| panic!("{grid}"));
    assert_eq!(header, "| # | claim | g0.02-stage | g0.05-step |", "the points in the per-seed table's order (by name)");
    for row in ["| 1 |", "| 3 |", "| 8 |", "| 10 |"] {
        assert!(grid.lines().any(|l| l.starts_with(row)), "no row {row}:\n{grid}");
    }
    assert!(!grid.lines().any(|l| l.starts_with("| 9 |")), "row 9 has no monolithic variant at any point:\n{grid}");
    assert!(out.join("robustness.png").is_file() && out.join("data/robustness.csv").is_file());
    let claims = String::from_utf8(read(&out.join("claims.md"))).unwrap();
    assert!(claims.contains("no `baseline` runs"), "the main table judged grid variants:\n{claims}");
    std::fs::remove_file(out.join("robustness.md")).unwrap();
    ok(&cqlarm(&["report", "--judge", out.to_str().unwrap()]));
    assert_eq!(String::from_utf8(read(&out.join("robustness.md"))).unwrap(), grid);
}

/// Runs of more than one learner architecture are a benchmark: `report` prints the table and
/// writes `benchmark.md`, its figure and `data/benchmark.csv` (a learner per variant, scored
/// on the composites, the CQ-L variant the reference), and `report --judge` writes the same
/// table again from `data/` alone; runs of one architecture are none.
#[test]
fn a_sweep_of_several_architectures_reports_the_benchmark_table() {
    let dir = scratch("benchmark");
    let runs = dir.join("runs");
    ok(&sweep(&runs, &["--preset", "baseline", "--preset", "monolithic", "--preset", "reward-machine", "--seeds", "2"]));
    let out = dir.join("report");
    let printed = stdout(&cqlarm(&["report", runs.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let page = String::from_utf8(read(&out.join("benchmark.md"))).unwrap();
    let header = "| learner | architecture | seeds | C1 | C2 | C3 | IQM [95 % CI] | P(baseline > it) [95 % CI] |";
    assert!(printed.lines().any(|l| l == header), "the table is not printed:\n{printed}");
    assert!(page.lines().any(|l| l == header), "{page}");
    for (learner, architecture) in [("baseline", "cql"), ("monolithic", "monolithic"), ("reward-machine", "reward-machine")] {
        let row = page.lines().find(|l| l.starts_with(&format!("| {learner} | {architecture} | 2 |"))).unwrap_or_else(|| panic!("{page}"));
        assert_eq!(row.ends_with("| — |"), learner == "baseline", "only the reference has no P: {row}");
    }
    assert!(out.join("benchmark.png").is_file());
    let csv = String::from_utf8(read(&out.join("data/benchmark.csv"))).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 4 + 6, "a header, (C1-C3, IQM) per learner, P per ordered pair");
    std::fs::remove_file(out.join("benchmark.md")).unwrap();
    let judged = stdout(&cqlarm(&["report", "--judge", out.to_str().unwrap()]));
    assert!(judged.lines().any(|l| l == header), "{judged}");
    assert_eq!(String::from_utf8(read(&out.join("benchmark.md"))).unwrap(), page);

    let one = dir.join("one");
    ok(&sweep(&one, &["--preset", "baseline", "--preset", "six-modules", "--seeds", "1"]));
    let printed = stdout(&cqlarm(&["report", one.to_str().unwrap()]));
    assert!(!printed.contains("| learner |") && !one.join("report/benchmark.md").exists(), "one architecture is no benchmark");
}

/// A command's standard output, once it has succeeded.
fn stdout(o: &Output) -> String {
    ok(o);
    String::from_utf8(o.stdout.clone()).unwrap()
}
