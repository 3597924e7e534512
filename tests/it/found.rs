//! What a fuzz of 848 malformed inputs found after the fuzz suite (`fuzz.rs`) passed, one test
//! each; every one of them failed before its fix. Files that `report`, `eval`, `status` and
//! `--resume` read are checked as strictly as the input of `sweep`; an error line is never
//! longer than a screenful; `simulate` refuses a state that f32 cannot hold.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::{cqlarm, ok, one_line_failure, read, scratch, TINY};

fn sweep(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sweep", "--quiet", "--seeds", "1", "--out", out.to_str().unwrap()];
    args.extend_from_slice(&TINY);
    args.extend_from_slice(extra);
    cqlarm(&args)
}

/// Runs the binary, killing it after `limit` (a hang fails the test instead of stalling it).
fn within(args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cqlarm")).args(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("cqlarm {} hung (killed after {limit:?})", args.join(" "));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn edit_json(path: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let mut v: serde_json::Value = serde_json::from_slice(&read(path)).unwrap();
    edit(&mut v);
    std::fs::write(path, serde_json::to_vec_pretty(&v).unwrap()).unwrap();
}

/// A copy of a finished learner's run directory.
fn copy_run(from: &Path, to: &Path) -> PathBuf {
    std::fs::create_dir_all(to).unwrap();
    for f in ["manifest.json", "metrics.csv", "checkpoint.bin", "summary.json"] {
        std::fs::copy(from.join(f), to.join(f)).unwrap();
    }
    to.to_path_buf()
}

#[test]
fn report_eval_and_status_refuse_a_manifest_they_cannot_trust() {
    let dir = scratch("found", "manifests");
    let s = dir.join("s");
    ok(&sweep(&s, &[]));
    let learner = s.join("baseline/seed-0");
    // Each once panicked (modules 0: an index out of bounds), hung (a substep of 0 or 1e-9)
    // or aborted on a 9 GB allocation (10^4 composites) in `report`.
    type Edit = fn(&mut serde_json::Value);
    let edits: [(&str, Edit); 4] = [
        ("modules-0", |v| v["experiment"]["learner"]["modules"] = 0.into()),
        ("substep-0", |v| v["experiment"]["arm"]["substep"] = 0.0.into()),
        ("substep-1e-9", |v| v["experiment"]["arm"]["substep"] = 1e-9.into()),
        ("composites", |v| v["experiment"]["composite"] = serde_json::json!(vec!["C1"; 10_000])),
    ];
    for (name, edit) in edits {
        let run = copy_run(&learner, &dir.join(name));
        edit_json(&run.join("manifest.json"), edit);
        let r = run.to_str().unwrap();
        let report = within(&["report", r, "--out", dir.join(format!("report-{name}")).to_str().unwrap()], Duration::from_secs(60));
        let line = one_line_failure(&report);
        assert!(line.contains("manifest.json"), "{name}: {line}");
        let eval = within(&["eval", r], Duration::from_secs(60));
        let line = one_line_failure(&eval);
        assert!(line.contains("manifest.json"), "{name}: {line}");
    }
    // `status` reads the sweep's manifest: its plan is checked too.
    let bad = dir.join("bad-sweep");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::copy(s.join("manifest.json"), bad.join("manifest.json")).unwrap();
    edit_json(&bad.join("manifest.json"), |v| v["plan"]["experiments"][0]["learner"]["modules"] = 0.into());
    let line = one_line_failure(&within(&["status", bad.to_str().unwrap()], Duration::from_secs(60)));
    assert!(line.contains("manifest.json") && line.contains("modules"), "{line}");
    // A plan whose learners name directories outside the sweep is refused, not read.
    edit_json(&bad.join("manifest.json"), |v| {
        v["plan"]["experiments"][0]["learner"]["modules"] = 3.into();
        v["plan"]["learners"][0]["dir"] = "../../elsewhere".into();
    });
    let line = one_line_failure(&within(&["status", bad.to_str().unwrap()], Duration::from_secs(60)));
    assert!(line.contains("manifest.json") && line.contains("learners"), "{line}");
}

#[test]
fn a_resume_restores_a_damaged_learner_manifest_from_the_plan() {
    let dir = scratch("found", "resume-manifest");
    let s = dir.join("s");
    ok(&sweep(&s, &[]));
    let manifest = s.join("baseline/seed-0/manifest.json");
    // The manifest without `simd`, the instruction set its writer chose at start-up: on a
    // CPU where two choices measure the same, another process may choose the other (speed
    // only, never results).
    let without_simd = |bytes: &[u8]| {
        let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
        v.as_object_mut().unwrap().remove("simd").expect("a manifest records its simd choice");
        v
    };
    let good = without_simd(&read(&manifest));
    std::fs::write(&manifest, b"{ not json").unwrap();
    // Before: exit 0 with the garbage left in place, and `report` failing on it afterwards.
    ok(&sweep(&s, &["--resume"]));
    assert_eq!(without_simd(&read(&manifest)), good, "the manifest is the plan's again");
    let sessions = String::from_utf8(read(&s.join("sessions.jsonl"))).unwrap();
    let last: serde_json::Value = serde_json::from_str(sessions.lines().last().unwrap()).unwrap();
    assert_eq!(last["restored_manifests"], serde_json::json!(["baseline/seed-0"]), "{sessions}");
    ok(&cqlarm(&["report", s.to_str().unwrap(), "--out", dir.join("report").to_str().unwrap()]));
}

#[test]
fn a_refused_resume_leaves_the_lock_file_as_it_was() {
    let dir = scratch("found", "lock");
    let s = dir.join("s");
    ok(&sweep(&s, &[]));
    std::fs::write(s.join(".lock"), b"pid 1 on elsewhere").unwrap();
    let mut args = vec!["sweep", "--quiet", "--seeds", "2", "--resume", "--out", s.to_str().unwrap()];
    args.extend_from_slice(&TINY);
    let line = one_line_failure(&cqlarm(&args));
    assert!(line.contains("nothing was changed"), "{line}");
    assert_eq!(read(&s.join(".lock")), b"pid 1 on elsewhere", "the refused resume rewrote .lock");
}

#[test]
fn an_error_quoting_a_huge_value_is_cut_to_a_readable_line() {
    let dir = scratch("found", "long");
    let plan = dir.join("plan.toml");
    let huge = "x".repeat(10_000_000);
    std::fs::write(&plan, format!("[[variant]]\nname = \"v\"\npreset = \"baseline\"\nset = {{ \"learner.sigma\" = \"{huge}\" }}\n"))
        .unwrap();
    let o = cqlarm(&["sweep", "--seeds", "1", "--plan", plan.to_str().unwrap(), "--dry-run", "--out", dir.join("s").to_str().unwrap()]);
    let line = one_line_failure(&o);
    assert!(line.len() < 2_000, "a {}-byte error line", line.len());
    assert!(line.contains("learner.sigma") && line.contains("characters cut"), "{line}");
}

#[test]
fn simulate_refuses_a_state_beyond_f32() {
    let dir = scratch("found", "simulate");
    let case = dir.join("case.json");
    std::fs::write(&case, r#"{"initial": [3.0, 1e300, 0.0, 0.0], "commands": [[0.0, 0.0]]}"#).unwrap();
    for precision in ["f64", "f32"] {
        let line = one_line_failure(&cqlarm(&["simulate", "--case", case.to_str().unwrap(), "--precision", precision]));
        assert!(line.contains("initial[1]") && line.contains("f32"), "{line}");
    }
}

/// Property: a sweep whose learner tables cannot be had under the process's address-space
/// limit is refused in one line naming their size, before it writes anything (it aborted,
/// `memory allocation of … failed`, part-way through building the learners).
#[test]
fn a_sweep_beyond_the_memory_is_refused_before_it_writes() {
    use std::os::unix::process::CommandExt;
    let dir = scratch("found", "memory");
    let out = dir.join("big");
    let mut command = Command::new(env!("CARGO_BIN_EXE_cqlarm"));
    command.args(["sweep", "--seeds", "2000", "--scale", "quick", "--quiet", "--out", out.to_str().unwrap()]);
    // SAFETY: setrlimit is async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        command.pre_exec(|| {
            let limit = libc::rlimit { rlim_cur: 3 << 30, rlim_max: 3 << 30 };
            match libc::setrlimit(libc::RLIMIT_AS, &limit) {
                0 => Ok(()),
                _ => Err(std::io::Error::last_os_error()),
            }
        });
    }
    let e = one_line_failure(&command.output().expect("cqlarm runs"));
    assert!(e.contains("cannot allocate 14.8 GiB (15927168000 bytes) for the tables of 2000 learners"), "{e}");
    assert!(!out.exists(), "nothing is written");
}
