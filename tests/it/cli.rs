//! The `cqlarm` command line: `simulate`, `world`, `train`, `eval`, `report` — their output,
//! their files and their errors.

use std::process::Output;

use crate::common::{cqlarm, ok, one_line_failure};
use cqlarm::arm::{reference, ArmParams};

fn scratch(name: &str) -> crate::common::Scratch {
    crate::common::scratch("cli", name)
}

fn write_case(dir: &std::path::Path, name: &str, json: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, json).unwrap();
    path.display().to_string()
}

fn lines(out: &Output) -> Vec<serde_json::Value> {
    String::from_utf8(out.stdout.clone()).unwrap().lines().map(|l| serde_json::from_str(l).expect("each line is JSON")).collect()
}

fn state(line: &serde_json::Value) -> [f64; 4] {
    let s = line["state"].as_array().unwrap();
    std::array::from_fn(|i| s[i].as_f64().unwrap())
}

#[test]
fn simulate_prints_the_reference_trajectory_to_the_last_digit() {
    let dir = scratch("pure");
    let case = write_case(
        &dir,
        "case.json",
        r#"{"arm": {"m2": 1.5, "k1": [60, 10]}, "initial": [2.0, 0.5, -0.3, 1.0],
            "commands": [[0.1, -0.2], [0.4, 0.0], [-0.05, 0.025]]}"#,
    );
    let out = cqlarm(&["simulate", "--case", &case]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let got = lines(&out);
    assert_eq!(got.len(), 4);
    // The case's arm: m2 = 1.5, so the default I2 follows it (m2 l2² / 12).
    let arm = ArmParams { m2: 1.5, i2: 1.5 * 0.25 / 12.0, k1: [60.0, 10.0], ..ArmParams::default() };
    let mut z = [2.0, 0.5, -0.3, 1.0];
    for (k, line) in got.iter().enumerate() {
        assert_eq!(line["period"], k);
        assert!(line["event"].is_null());
        assert_eq!(state(line), z, "period {k}");
        if k < 3 {
            let cmd = [[0.1, -0.2], [0.4, 0.0], [-0.05, 0.025]][k];
            z = reference::control_period(&arm, None, &z, cmd, 0).state;
        }
    }
}

#[test]
fn simulate_with_a_world_stops_at_the_first_event() {
    let dir = scratch("world");
    // Start just clear of joint 1's lower limit, moving towards it: a collision of link 1.
    let case = write_case(
        &dir,
        "case.json",
        r#"{"initial": [0.85, -4.0, 0.0, 0.0], "commands": [[0, 0], [0, 0], [0, 0], [0, 0]], "world": true}"#,
    );
    for precision in ["f64", "f32"] {
        let got = lines(&cqlarm(&["simulate", "--case", &case, "--precision", precision]));
        assert!(got.len() >= 2 && got.len() < 5, "{precision}: {} lines", got.len());
        let last = got.last().unwrap();
        assert_eq!(last["event"], serde_json::json!({"kind": "collision", "link": 1}), "{precision}");
        assert!(state(last)[0] <= std::f64::consts::FRAC_PI_4);
        assert!(got[..got.len() - 1].iter().all(|l| l["event"].is_null()));
    }
}

#[test]
fn simulate_finds_a_world_file_beside_the_case() {
    let dir = scratch("worldfile");
    // A world whose D1 sits where the resting arm's end-effector is: immediate arrival.
    std::fs::write(dir.join("w.toml"), "theta1_range = [-3.0, 3.0]\ndestinations = [[0.0, -1.0], [0.5, 0.5], [-0.5, 0.5]]\n").unwrap();
    let case = write_case(&dir, "case.json", r#"{"initial": [0, 0, 0, 0], "commands": [[0, 0]], "world": "w.toml"}"#);
    let got = lines(&cqlarm(&["simulate", "--case", &case]));
    assert_eq!(got[1]["event"], serde_json::json!({"kind": "arrival", "destination": 1}));
}

/// Runs `simulate` on a bad case and returns its stderr, checking the failure contract.
fn rejected(json: &str, name: &str) -> String {
    let dir = scratch(name);
    let case = write_case(&dir, "case.json", json);
    let out = cqlarm(&["simulate", "--case", &case]);
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(!out.status.success(), "{name}: accepted");
    assert!(out.stdout.is_empty(), "{name}: printed output before failing");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{name}: not one line: {stderr}");
    stderr
}

#[test]
fn simulate_rejects_bad_cases_with_one_line_naming_the_problem() {
    let ok_tail = r#""commands": [[0, 0]]"#;
    let e = rejected(r#"{"initial": [0, 0, 0, 0], "commands": [[0, 0]"#, "malformed");
    assert!(e.contains("EOF") || e.contains("line"), "{e}");
    let e = rejected(&format!(r#"{{"initial": [0, 0, 0], {ok_tail}}}"#), "short");
    assert!(e.contains("initial has 3 values, expected 4"), "{e}");
    let e = rejected(r#"{"initial": [0, 0, 0, 0], "commands": [[0, 0, 1]]}"#, "long");
    assert!(e.contains("commands[0] has 3 values, expected 2"), "{e}");
    let e = rejected(&format!(r#"{{"initial": [NaN, 0, 0, 0], {ok_tail}}}"#), "nan");
    assert!(e.contains("expected value"), "{e}");
    let e = rejected(&format!(r#"{{"initial": [1e999, 0, 0, 0], {ok_tail}}}"#), "overflow");
    assert!(e.contains("number out of range"), "{e}");
    let e = rejected(&format!(r#"{{"arm": {{"m1": -1}}, "initial": [0, 0, 0, 0], {ok_tail}}}"#), "mass");
    assert!(e.contains("arm.m1 must be positive, got -1"), "{e}");
    let e = rejected(&format!(r#"{{"arm": {{"substep": 0.003}}, "initial": [0, 0, 0, 0], {ok_tail}}}"#), "substep");
    assert!(e.contains("whole number"), "{e}");
    let e = rejected(&format!(r#"{{"arm": {{"mass": 1}}, "initial": [0, 0, 0, 0], {ok_tail}}}"#), "unknown-arm");
    assert!(e.contains("unknown field `mass`"), "{e}");
    let e = rejected(&format!(r#"{{"initial": [0, 0, 0, 0], {ok_tail}, "seed": 3}}"#), "unknown-top");
    assert!(e.contains("unknown field `seed`"), "{e}");
    let e = rejected(&format!(r#"{{"initial": [0, 0, 0, 0], {ok_tail}, "world": "nowhere.toml"}}"#), "noworld");
    assert!(e.contains("cannot read world file nowhere.toml"), "{e}");
    let e = rejected(&format!(r#"{{"initial": [0, 0, 0, 0], {ok_tail}, "world": 3}}"#), "worldtype");
    assert!(e.contains("world") || e.contains("variant"), "{e}");
    let out = cqlarm(&["simulate", "--case", "/nonexistent/case.json"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read case file /nonexistent/case.json"));
}

#[test]
fn simulate_reports_a_state_that_stops_being_finite() {
    let dir = scratch("nonfinite");
    let case = write_case(
        &dir,
        "case.json",
        r#"{"arm": {"k1": [1e9, 1e9]}, "initial": [2, 0, 0.5, 0], "commands": [[0.4, 0.4], [0.4, 0.4], [0.4, 0.4]]}"#,
    );
    let out = cqlarm(&["simulate", "--case", &case]);
    assert!(!out.status.success());
    let got = lines(&out);
    assert_eq!(got.last().unwrap()["event"], serde_json::json!({"kind": "non_finite"}));
    assert!(state(got.last().unwrap()).iter().all(|v| v.is_finite()));
    assert!(String::from_utf8_lossy(&out.stderr).contains("stopped being finite"));
}

#[test]
fn world_checks_and_draws_the_default_world() {
    let dir = scratch("draw");
    let png = dir.join("world.png");
    let svg = dir.join("world.svg");
    let out = cqlarm(&["world", "--png", png.to_str().unwrap(), "--svg", svg.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.matches("2 collision-free inverse-kinematic solution(s)").count(), 3, "{text}");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(bytes.len() > 20_000, "a real picture, not an empty canvas");
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    // An unwritable target is a one-line error.
    let out = cqlarm(&["world", "--png", "/nonexistent/dir/w.png"]);
    assert!(!out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stderr).trim_end().lines().count(), 1);
}

#[test]
fn every_subcommand_has_help() {
    for sub in [
        &["--help"][..],
        &["simulate", "--help"],
        &["world", "--help"],
        &["train", "--help"],
        &["sweep", "--help"],
        &["eval", "--help"],
        &["report", "--help"],
        &["status", "--help"],
        &["render", "--help"],
    ] {
        let out = cqlarm(sub);
        assert!(out.status.success());
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"));
    }
    // The command list gives each command its own line: `world` once had none, its text
    // sitting at the head of `render`'s.
    let list = String::from_utf8_lossy(&cqlarm(&["--help"]).stdout).into_owned();
    for (command, about) in [("world", "Check the world"), ("render", "An animated GIF"), ("report", "Write report.md")] {
        let line = list.lines().find(|l| l.trim_start().starts_with(&format!("{command} "))).unwrap_or_else(|| panic!("{list}"));
        assert!(line.contains(about), "{command}: {line}");
    }
}

/// `train` with a tiny schedule: 2 + 1 cycles of 60 trials.
fn tiny_train(out: &std::path::Path, extra: &[&str]) -> Output {
    let seed = if extra.contains(&"--seed") { vec![] } else { vec!["--seed", "5"] };
    let mut args = vec!["train"];
    args.extend(seed);
    args.extend([
        "--scale",
        "quick",
        "--trials-per-cycle",
        "60",
        "--cycles-elemental",
        "2",
        "--cycles-composite",
        "1",
        "--eval-starts",
        "40",
        "--quiet",
        "--out",
    ]);
    args.push(out.to_str().unwrap());
    args.extend_from_slice(extra);
    cqlarm(&args)
}

#[test]
fn train_writes_a_complete_run_directory_and_eval_reads_it() {
    let dir = scratch("train");
    let out = dir.join("run");
    let o = tiny_train(&out, &["--set", "learner.alpha_q=0.06"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(
        manifest["architecture"],
        serde_json::json!({"modules": 3, "cmacs": 66, "weights_per_cmac": 20736, "weights_total": 1368576})
    );
    assert_eq!(manifest["seed"], 5);
    assert_eq!(manifest["experiment"]["learner"]["alpha_q"], 0.06);
    assert_eq!(manifest["experiment"]["schedule"]["trials_per_cycle"], 60);
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 4, "a header and one row per cycle");
    for col in [
        "cycle",
        "phase",
        "trials",
        "successes",
        "collisions",
        "timeouts",
        "mean_steps",
        "successes_T1",
        "successes_C3",
        "s_C3_011_m3",
        "b_C1_001_j2",
    ] {
        assert!(rows[0].split(',').any(|c| c == col), "column {col}");
    }
    assert!(rows[3].starts_with("3,2,60,"));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let on_disk: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary, on_disk);
    for key in ["T1", "T2", "T3", "C1", "C2", "C3"] {
        let s = summary["greedy_success"][key].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&s));
    }
    assert!(summary["module_of"]["T2"].as_u64().unwrap() >= 1);
    assert!(summary["decomposed"]["C1"].is_boolean());
    assert!(summary["agent_steps"].as_u64().unwrap() > 180);
    assert!(summary["seconds"].as_f64().unwrap() > 0.0);
    // eval: the same greedy success from the checkpoint.
    let e = cqlarm(&["eval", out.to_str().unwrap()]);
    assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
    let evaluated: serde_json::Value = serde_json::from_slice(&e.stdout).unwrap();
    assert_eq!(evaluated["greedy_success"], summary["greedy_success"]);
    assert_eq!(evaluated["decomposed"], summary["decomposed"]);
}

#[test]
fn train_rejects_bad_input_with_one_line() {
    let dir = scratch("train-bad");
    let e = one_line_failure(&cqlarm(&["train", "--ablation", "gravity", "--quiet"]));
    assert!(e.contains("gravity") && e.contains("six-modules") && e.contains("twelve-composites"), "{e}");
    let a = dir.join("a");
    let e = one_line_failure(&cqlarm(&["train", "--trials-per-cycle", "0", "--quiet", "--out", a.to_str().unwrap()]));
    assert!(e.contains("trials_per_cycle must be at least 1"), "{e}");
    let e = one_line_failure(&tiny_train(&dir.join("b"), &["--set", "learner.sigma=0"]));
    assert!(e.contains("learner.sigma"), "{e}");
    let e = one_line_failure(&tiny_train(&dir.join("c"), &["--set", "learner.colour=3"]));
    assert!(e.contains("no such parameter"), "{e}");
    let blocker = dir.join("file");
    std::fs::write(&blocker, "not a directory").unwrap();
    let e = one_line_failure(&tiny_train(&blocker.join("run"), &[]));
    assert!(e.contains("cannot write"), "{e}");
    // A directory that already holds a run is refused and left as it was.
    let out = dir.join("done");
    assert!(tiny_train(&out, &[]).status.success());
    let before = std::fs::read(out.join("summary.json")).unwrap();
    let e = one_line_failure(&tiny_train(&out, &[]));
    assert!(e.contains("already holds a run"), "{e}");
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
    let e = one_line_failure(&cqlarm(&["eval", dir.join("nothing").to_str().unwrap()]));
    assert!(e.contains("cannot read") && e.contains("manifest.json"), "{e}");
}

#[test]
fn report_draws_figures_for_a_folder_of_runs() {
    let dir = scratch("report");
    for seed in ["1", "2"] {
        let out = dir.join("runs").join(format!("seed{seed}"));
        let o = tiny_train(&out, &["--seed", seed]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let out = dir.join("report");
    let o = cqlarm(&["report", dir.join("runs").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["fig2_world.png", "fig4_outcomes.png", "fig5_gating_baseline.png", "fig6_steps.png"] {
        let bytes = std::fs::read(out.join(f)).unwrap();
        assert_eq!(&bytes[..4], b"\x89PNG", "{f}");
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("2 run(s)") && md.contains("| baseline | baseline | 2 |"), "{md}");
    // The timing claims show the paper's windows beside the measured medians (claims 1-3),
    // and Figure 4's phase 1 is a claim of its own (10).
    assert_eq!(md.matches("the paper's window").count(), 3, "{md}");
    assert!(md.contains("rise through phase 1") && md.contains("deepest fall"), "{md}");
    // The report's numbers are those of the files they come from. The greedy table's mean of
    // T1 is the mean of the two summaries' values.
    let summary = |seed: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(format!("runs/seed{seed}/summary.json"))).unwrap()).unwrap()
    };
    let (s1, s2) = (summary("1"), summary("2"));
    let t1 = (s1["greedy_success"]["T1"].as_f64().unwrap() + s2["greedy_success"]["T1"].as_f64().unwrap()) / 2.0;
    assert!(md.contains(&format!("| baseline | T1 | 2 | {t1:.3} |")), "T1 mean {t1:.3} not in {md}");
    // tidy.csv repeats metrics.csv, cycle by cycle.
    let tidy = std::fs::read_to_string(out.join("data/tidy.csv")).unwrap();
    let metrics = std::fs::read_to_string(dir.join("runs/seed2/metrics.csv")).unwrap();
    let numbers = |s: &str| -> Vec<f64> { s.split(',').map(|v| v.parse().unwrap()).collect() };
    for row in metrics.lines().skip(1) {
        let want = numbers(&row.split(',').take(8).collect::<Vec<_>>().join(","));
        let line = tidy
            .lines()
            .find(|l| l.starts_with(&format!("baseline,2,{},", want[0])))
            .unwrap_or_else(|| panic!("cycle {} of seed 2 not in tidy.csv", want[0]));
        assert_eq!(numbers(line.split_once(',').unwrap().1.split_once(',').unwrap().1), want, "{line}");
    }
    // The gating array is relabelled: slot k of seed s is the module that serves T(k+1).
    let gating: ndarray::Array4<f64> = ndarray_npy::read_npy(out.join("data/baseline_gating.npy")).unwrap();
    assert_eq!(gating.shape()[..2], [2, 3]);
    let csv = std::fs::read_to_string(dir.join("runs/seed1/metrics.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let last: Vec<f64> = csv.lines().last().unwrap().split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect();
    // (When the three tasks do not have three distinct modules the learner's own numbering
    // is kept: slot k is module k+1.)
    let of: Vec<u64> = ["T1", "T2", "T3"].iter().map(|t| s1["module_of"][t].as_u64().unwrap()).collect();
    let distinct = of[0] != of[1] && of[1] != of[2] && of[0] != of[2];
    for (slot, task) in ["T1", "T2", "T3"].iter().enumerate() {
        let m = if distinct { of[slot] } else { slot as u64 + 1 };
        let col = header.iter().position(|h| *h == format!("s_T1_000_m{m}")).unwrap();
        assert_eq!(gating[[0, 2, 0, slot]], last[col], "row T1/000, the slot of {task}'s module {m}");
    }
    let e = one_line_failure(&cqlarm(&["report", dir.join("nothing").to_str().unwrap()]));
    assert!(e.contains("no run directories"), "{e}");
    // The claims judged again from data/ alone are the report's, byte for byte.
    let (claims_md, claims_csv) = (std::fs::read(out.join("claims.md")).unwrap(), std::fs::read(out.join("data/claims.csv")).unwrap());
    assert!(md.contains(std::str::from_utf8(&claims_md).unwrap()), "report.md holds claims.md");
    std::fs::remove_dir_all(dir.join("runs")).unwrap();
    let o = cqlarm(&["report", "--judge", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("| 1 | elemental gating diverges"), "the short table is printed");
    assert_eq!(std::fs::read(out.join("claims.md")).unwrap(), claims_md);
    assert_eq!(std::fs::read(out.join("data/claims.csv")).unwrap(), claims_csv);
    std::fs::remove_file(out.join("data/variants.csv")).unwrap();
    let e = one_line_failure(&cqlarm(&["report", "--judge", out.to_str().unwrap()]));
    assert!(e.contains("variants.csv") && e.contains("cannot be read"), "{e}");
}

/// Property: every committed report's claims table (`claims.md`: the records, the candidate
/// sets and their confirmations) is what the current binary judges from that report's committed per-seed
/// table, and the README's verdict table is the records' short table, quoted.
#[test]
fn the_committed_claims_tables_are_what_their_data_judges() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut reports = vec![root.join("experiments/records/fresh/report"), root.join("experiments/records/development/report")];
    for d in std::fs::read_dir(root.join("experiments/calibration/candidates")).unwrap() {
        let d = d.unwrap().path();
        reports.push(d.join("report"));
        // A candidate's confirmation on the calibration seeds, where it has one.
        if d.join("confirmation/claims.md").is_file() {
            reports.push(d.join("confirmation"));
        }
    }
    for dir in reports {
        let claims = cqlarm::report::judged(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let committed = std::fs::read_to_string(dir.join("claims.md")).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        assert!(
            committed == cqlarm::report::markdown::claims_md(&claims),
            "{}/claims.md is not what its data judges: run `cqlarm report --judge {}`",
            dir.display(),
            dir.display()
        );
    }
    // The README quotes the fresh, pre-registered report.
    let records = cqlarm::report::judged(&root.join("experiments/records/fresh/report")).unwrap();
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let quoted =
        readme.split("<!-- claims -->\n").nth(1).and_then(|r| r.split("<!-- /claims -->").next()).expect("README has a claims block");
    assert_eq!(quoted, cqlarm::report::markdown::claims_short(&records), "the README's claims table is not the fresh records' (claims.md)");
}

/// The pre-registration quotes, verbatim, the verdict rule and every row's rule as the code
/// prints them: a rule changed in the code fails here until `PREREGISTRATION.md` changes too.
#[test]
fn the_preregistration_quotes_every_rule_the_report_prints() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let prereg = std::fs::read_to_string(root.join("experiments/records/PREREGISTRATION.md")).unwrap();
    let prereg = prereg.replace("\n> ", " ");
    assert!(prereg.contains(cqlarm::report::markdown::VERDICT_RULE), "PREREGISTRATION.md lacks the verdict rule as claims.md prints it");
    let rows = cqlarm::report::claims::claims(&[]);
    assert_eq!(rows.len(), 12, "rows 1–10, 3b and 8b");
    for c in rows {
        let quoted = format!("- **{}** — {}: {}", c.id, c.short, c.rule);
        assert!(prereg.contains(&quoted), "PREREGISTRATION.md does not quote row {}'s rule as the code prints it:\n{quoted}", c.id);
    }
}

/// Figure 7 shows the action of the run's set nearest the paper's −0.025 rad, and its caption
/// says which.
#[test]
fn figure_7_names_the_action_it_shows() {
    let dir = scratch("fig7-action");
    let run = dir.join("runs/seed1");
    let set = "actions=[-0.4,-0.2,-0.1,-0.05,-0.03,0,0.025,0.05,0.1,0.2,0.4]";
    ok(&tiny_train(&run, &["--seed", "1", "--set", set]));
    let out = dir.join("report");
    ok(&cqlarm(&["report", dir.join("runs").to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("joint 2's Q-value of Δθ2 = -0.03 rad"), "{md}");
    assert!(!md.contains("Δθ2 = -0.025") && !md.contains("Δθ2 = −0.025"), "{md}");
}

#[cfg(not(feature = "gpu"))]
#[test]
fn backend_gpu_without_the_feature_is_one_line() {
    let dir = scratch("nogpu");
    let out = dir.join("run");
    assert!(tiny_train(&out, &[]).status.success());
    let e = one_line_failure(&cqlarm(&["eval", out.to_str().unwrap(), "--backend", "gpu"]));
    assert!(e.contains("built without the gpu feature"), "{e}");
}

/// Property: the options not covered above do what they say, and the exit codes keep their
/// contract — 2 for a malformed command line, 1 for bad input: `simulate --case -` reads
/// standard input; `world --world FILE` and `train --world FILE` use that file (its
/// tolerance shows in the output and the manifest); `eval --starts N` evaluates on N
/// held-out starts; `sweep --first-seed S` names the learners S, S+1, ….
#[test]
fn remaining_options_and_the_exit_code_contract() {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let dir = scratch("options");
    // Exit codes.
    assert_eq!(cqlarm(&["train", "--no-such-flag"]).status.code(), Some(2));
    assert_eq!(cqlarm(&["sweep", "--seeds", "x"]).status.code(), Some(2));
    assert_eq!(cqlarm(&["simulate", "--case", dir.join("missing.json").to_str().unwrap()]).status.code(), Some(1));
    assert_eq!(cqlarm(&["train", "--set", "learner.sigma=-1", "--quiet"]).status.code(), Some(1));
    // simulate --case - reads standard input, to the same lines as the file.
    let case = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/cases/reach.json")).unwrap().replace("\"world.toml\"", "true");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cqlarm"))
        .args(["simulate", "--case", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(case.as_bytes()).unwrap();
    let piped = child.wait_with_output().unwrap();
    assert!(piped.status.success());
    let file = write_case(&dir, "reach.json", &case);
    assert_eq!(piped.stdout, cqlarm(&["simulate", "--case", &file]).stdout);
    // A world file: a larger tolerance.
    let world = dir.join("wide.toml");
    std::fs::write(
        &world,
        "tolerance = 0.08\ndestinations = [[-0.55, 0.35], [0.0, 0.75], [0.6, 0.25]]\n[[circles]]\ncenter = [-0.35, 0.75]\nradius = 0.12\n",
    )
    .unwrap();
    let o = cqlarm(&["world", "--world", world.to_str().unwrap()]);
    assert!(o.status.success() && String::from_utf8_lossy(&o.stdout).contains("wide.toml"));
    let run = dir.join("run");
    assert!(tiny_train(&run, &["--world", world.to_str().unwrap()]).status.success());
    let manifest: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(run.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(
        (manifest["experiment"]["world"]["tolerance"].as_f64(), manifest["experiment"]["world"]["circles"].as_array().map(Vec::len)),
        (Some(0.08), Some(1))
    );
    // eval --starts: rates on 7 starts are multiples of 1/7.
    let e = cqlarm(&["eval", run.to_str().unwrap(), "--starts", "7"]);
    assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
    let s: serde_json::Value = serde_json::from_slice(&e.stdout).unwrap();
    assert_eq!(s["held_out_starts"], 7);
    for v in s["greedy_success"].as_object().unwrap().values() {
        let k = v.as_f64().unwrap() * 7.0;
        assert!((k - k.round()).abs() < 1e-9, "{v} is not k/7");
    }
    assert!(one_line_failure(&cqlarm(&["eval", run.to_str().unwrap(), "--starts", "0"])).contains("--starts"));
    // sweep --first-seed.
    let sweep = dir.join("sweep");
    let o = cqlarm(&[
        "sweep",
        "--seeds",
        "2",
        "--first-seed",
        "41",
        "--scale",
        "quick",
        "--trials-per-cycle",
        "30",
        "--cycles-elemental",
        "1",
        "--cycles-composite",
        "1",
        "--eval-starts",
        "5",
        "--quiet",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        sweep.join("baseline/seed-41/summary.json").is_file()
            && sweep.join("baseline/seed-42/summary.json").is_file()
            && !sweep.join("baseline/seed-0").exists()
    );
    let e = one_line_failure(&cqlarm(&[
        "sweep",
        "--seeds",
        "2",
        "--first-seed",
        "18446744073709551615",
        "--quiet",
        "--out",
        dir.join("s2").to_str().unwrap(),
    ]));
    assert!(e.contains("first-seed"), "{e}");
}

/// Property: `CQLARM_SIMD` picks the instruction set and lane width — `sweep --dry-run`
/// prints the one set and says it came from the variable, and writes nothing — while a value
/// that is not a choice, or one this CPU cannot run, is refused with one line naming the
/// variable before any work. Without it, the dry run prints the measured choice and every
/// candidate's speed.
#[test]
fn cqlarm_simd_sets_the_choice_and_a_bad_value_is_refused_in_one_line() {
    let out = scratch("simd");
    let run = |value: Option<&str>| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_cqlarm"));
        c.args(["sweep", "--seeds", "1", "--dry-run", "--out", out.join("sweep").to_str().unwrap()]);
        match value {
            Some(v) => c.env("CQLARM_SIMD", v),
            None => c.env_remove("CQLARM_SIMD"),
        };
        c.output().unwrap()
    };
    let set = run(Some("genericx16"));
    assert!(set.status.success(), "{}", String::from_utf8_lossy(&set.stderr));
    let text = String::from_utf8(set.stdout).unwrap();
    // The choice as set, and the width-1 bound measured for it.
    assert!(
        text.lines().any(|l| l.starts_with("simd: genericx16 (CQLARM_SIMD; up to ") && l.ends_with(" lanes in use run alone)")),
        "{text}"
    );
    assert!(!out.join("sweep").exists(), "a dry run writes nothing");
    let measured = String::from_utf8(run(None).stdout).unwrap();
    let line = measured.lines().find(|l| l.starts_with("simd: ")).expect("a simd line");
    assert!(line.contains("(measured: genericx8 ") && line.contains("genericx16 "), "{line}");
    for (bad, says) in [("avx9x8", "is not generic, avx2 or avx512"), ("avx2x12", "8 or 16"), ("fast", "is not <isa>x<lanes>")] {
        let e = one_line_failure(&run(Some(bad)));
        assert!(e.contains(&format!("CQLARM_SIMD={bad}")) && e.contains(says), "{bad}: {e}");
    }
}

/// Property: the records are the default's. Every learner of the committed records' sweeps
/// (development and fresh) ran its preset at the paper scale exactly as the current binary builds it
/// (`Experiment::preset(preset, Scale::Paper)`: the parameter set of `Scale::learner` plus
/// the preset's overrides), so the README's verdict is the default set's.
#[test]
fn the_records_ran_the_default_parameter_set() {
    use cqlarm::experiment::{Experiment, Scale};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for sweep in ["development/paper", "development/comparisons", "fresh/paper", "fresh/comparisons"] {
        let path = root.join("experiments/records").join(sweep).join("manifest.json");
        let manifest: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        let experiments = manifest["plan"]["experiments"].as_array().expect("a sweep manifest's plan");
        assert!(!experiments.is_empty());
        for e in experiments {
            let got: Experiment = serde_json::from_value(e.clone()).unwrap_or_else(|err| panic!("{}: {err}", path.display()));
            let want = Experiment::preset(&got.preset, Scale::Paper).unwrap();
            assert_eq!(got.learner, want.learner, "{}: {} ran another learner set than the default", path.display(), got.variant);
            assert_eq!(got.schedule, want.schedule, "{}: {} ran another schedule", path.display(), got.variant);
        }
    }
}

/// Property: the committed robustness grid (`experiments/calibration/robustness/report/`:
/// both halves, 18 points) is what the current binary judges from its committed per-seed
/// table — its `robustness.md` and `data/robustness.csv` byte for byte.
#[test]
fn the_committed_robustness_grid_is_what_its_data_judges() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/calibration/robustness/report");
    let tables = cqlarm::report::table::read(&dir.join("data")).unwrap();
    let grid = cqlarm::report::robustness::grid(&tables).expect("the report holds a grid");
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    assert!(read("robustness.md") == cqlarm::report::robustness::page(&grid), "robustness.md is not what its data judges");
    assert!(read("data/robustness.csv") == cqlarm::report::robustness::grid_csv(&grid), "robustness.csv is not what its data judges");
    assert_eq!(read("robustness.md").lines().filter(|l| l.starts_with("| 1 |")).count(), 1);
    assert!(read("robustness.md").contains("g0.0035-r0.4-step") && read("robustness.md").contains("g0.0035-r0.4-stage"), "both halves");
}

/// Property: the committed benchmark table (`experiments/benchmark/report/`: four learners on
/// the twelve composites, seeds 4100–4115) is what the current binary computes from its
/// committed per-seed table — `benchmark.md` and `data/benchmark.csv` byte for byte — and the
/// README quotes its table.
#[test]
fn the_committed_benchmark_is_what_its_data_scores() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("experiments/benchmark/report");
    let tables = cqlarm::report::table::read(&dir.join("data")).unwrap();
    let b = cqlarm::report::benchmark::benchmark(&tables).expect("the report holds several architectures");
    let read = |f: &std::path::Path| std::fs::read_to_string(f).unwrap();
    assert!(read(&dir.join("benchmark.md")) == cqlarm::report::benchmark::page(&b), "benchmark.md is not what its data scores");
    assert!(read(&dir.join("data/benchmark.csv")) == cqlarm::report::benchmark::csv(&b), "benchmark.csv is not what its data scores");
    assert_eq!((b.learners.len(), b.composites.len()), (4, 12));
    assert!(b.learners.iter().all(|l| l.seeds == (4100..4116).collect::<Vec<u64>>()), "the benchmark's seeds");
    let table = cqlarm::report::benchmark::table_md(&b);
    assert!(
        read(&root.join("experiments/benchmark/README.md")).contains(&table),
        "experiments/benchmark/README.md does not quote the table"
    );
}
