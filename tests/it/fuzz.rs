//! The project's own fuzz suite: every input either works or is refused with one line — never
//! a panic, an abort or a hang. Property-based tests (proptest) mutate valid documents of
//! every input format (a case, a world, a plan, `--set`, a manifest, a checkpoint) and check
//! that parsing returns; whatever is accepted is then run at a tiny size. A generated
//! command-line campaign runs the binary itself, each command under a timeout.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;

use cqlarm::engine::eval::greedy_success;
use cqlarm::engine::Engine;
use cqlarm::experiment::{Experiment, PlanFile, Scale};
use cqlarm::rng::{stream, uniform};

/// Replacements that stress parsers and validators: extremes, non-numbers, wrong types.
const TOKENS: &[&str] = &[
    "0",
    "-0",
    "1e308",
    "-1e308",
    "1e-320",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "18446744073709551616",
    "-1",
    "3",
    "0.5",
    "true",
    "\"x\"",
    "[]",
    "[1]",
    "[1, 2, 3]",
    "{}",
    "null",
    ",",
    "]",
    "[[",
    "\"",
    "=",
    "\n",
    "T1T1",
    "T4",
    "\"C1\"",
    "[\"T2T1\"]",
    "99999999999",
];

/// Applies `edits` to `text`: (position fraction, what) — a token inserted, a span deleted, or
/// a token replacing a span.
fn mutate(text: &str, edits: &[(f64, u8, usize)]) -> String {
    let mut s: Vec<char> = text.chars().collect();
    for &(at, kind, k) in edits {
        let i = ((at * s.len() as f64) as usize).min(s.len());
        let token: Vec<char> = TOKENS[k % TOKENS.len()].chars().collect();
        match kind % 3 {
            0 => {
                s.splice(i..i, token);
            }
            1 => {
                let end = (i + 1 + k % 7).min(s.len());
                s.drain(i..end);
            }
            _ => {
                let end = (i + 1 + k % 5).min(s.len());
                s.splice(i..end, token);
            }
        }
    }
    s.into_iter().collect()
}

fn edits() -> impl Strategy<Value = Vec<(f64, u8, usize)>> {
    proptest::collection::vec((0.0..1.0f64, any::<u8>(), any::<usize>()), 1..5)
}

/// Runs an accepted experiment at a tiny size: a cycle of a few trials and a greedy
/// evaluation from a few starts — the work the run would do, on a scale that always ends.
fn smoke(mut e: Experiment) {
    e.schedule.trials_per_cycle = e.schedule.trials_per_cycle.min(12);
    e.schedule.cycles_elemental = e.schedule.cycles_elemental.min(1);
    e.schedule.cycles_composite = e.schedule.cycles_composite.min(1);
    e.schedule.arms = e.schedule.arms.min(3);
    e.eval_starts = e.eval_starts.min(4);
    if e.schedule.cycles() == 0 {
        e.schedule.cycles_composite = 1;
    }
    e.validate().expect("shrinking sizes keeps an experiment valid");
    let mut engine = Engine::new(e.clone(), &[1]);
    while !engine.finished() {
        engine.run_cycle().expect("a validated world has free starts");
    }
    greedy_success(&e, &engine.runs[0].learner).expect("a validated world has free starts");
}

const WORLD: &str = include_str!("../../cases/world.toml");
const CASE: &str =
    r#"{"arm": {"l1": 0.5, "k1": [80, 15]}, "initial": [3.0, 0.0, 1.5, 0.0], "commands": [[0.4, 0.2], [0.0, -0.1]], "world": true}"#;
const PLAN: &str =
    "[[variant]]\nname = \"a\"\npreset = \"six-modules\"\nset = { \"learner.sensor_noise\" = 0.05, \"world.tolerance\" = 0.07 }\n";

/// Keys of `--set` worth hitting: every kind of field.
const KEYS: &[&str] = &[
    "learner.modules",
    "learner.alpha_q",
    "learner.sigma",
    "learner.gating_rate",
    "learner.sensor_noise",
    "learner.architecture",
    "learner.rules.q_skips_arrivals",
    "schedule.trials_per_cycle",
    "schedule.cycles_elemental",
    "schedule.cycles_composite",
    "schedule.arms",
    "schedule.phase1_tasks",
    "elemental",
    "composite",
    "composite.0",
    "eval_starts",
    "world.tolerance",
    "world.theta1_range",
    "world.destinations.0",
    "world.circles",
    "world.link_radius",
    "arm.l1",
    "arm.substep",
    "arm.k1.1",
    "arm.control_period",
    "cmac.delta_position",
    "rewards.step_cost",
    "rewards.speed_limit",
    "step_limits.one",
    "actions.3",
    "actions",
    "variant",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// Property: a mutated world file parses or is refused; an accepted one is a world that
    /// training can run in (or is refused by the training checks), never a hang.
    #[test]
    fn world_files_parse_or_are_refused(e in edits()) {
        let text = mutate(WORLD, &e);
        if let Ok(world) = cqlarm::arm::World::from_toml(&text) {
            let mut exp = Experiment::baseline(Scale::Quick);
            exp.world = world;
            if exp.validate().is_ok() {
                smoke(exp);
            }
        }
    }

    /// Property: a mutated case parses or is refused; an accepted case runs to its end.
    #[test]
    fn cases_parse_or_are_refused(e in edits()) {
        let text = mutate(CASE, &e);
        if let Ok(case) = cqlarm::simulate::parse(&text, "case", None) {
            let mut lines = 0;
            cqlarm::simulate::run(&case, cqlarm::simulate::Precision::F32, |_| lines += 1);
            prop_assert!(lines >= 1);
        }
    }

    /// Property: a mutated plan file parses or is refused; its accepted variants build or are
    /// refused, and the built ones run.
    #[test]
    fn plan_files_parse_or_are_refused(e in edits()) {
        if let Ok(plan) = PlanFile::parse(&mutate(PLAN, &e)) {
            for v in &plan.variants {
                if let Ok(exp) = Experiment::of_variant(v, Scale::Quick) {
                    smoke(exp);
                }
            }
        }
    }

    /// Property: `--set KEY=VALUE` with any key and value either changes a valid experiment
    /// that then runs, or is refused and changes nothing.
    #[test]
    fn set_overrides_work_or_are_refused(k in 0..KEYS.len(), v in 0..TOKENS.len(), base in 0..3usize) {
        let presets = ["baseline", "six-modules", "monolithic"];
        let mut exp = Experiment::preset(presets[base], Scale::Quick).unwrap();
        let before = exp.clone();
        match exp.set(KEYS[k], TOKENS[v]) {
            Ok(()) => smoke(exp),
            Err(_) => prop_assert_eq!(exp, before),
        }
    }

    /// Property: a mutated manifest parses or is refused; an accepted one's experiment
    /// validates or is refused (as `eval` and `--resume` do), and a valid one runs.
    #[test]
    fn manifests_parse_or_are_refused(e in edits()) {
        let text = serde_json::to_string_pretty(&cqlarm::rundir::Manifest::new(&Experiment::baseline(Scale::Quick), 3)).unwrap();
        if let Ok(m) = cqlarm::rundir::Manifest::parse(&mutate(&text, &e)) {
            if m.experiment.validate().is_ok() {
                smoke(m.experiment);
            }
        }
    }

    /// Property: a checkpoint with random bytes overwritten, removed or appended is refused.
    #[test]
    fn damaged_checkpoints_are_refused(edits in proptest::collection::vec((0.0..1.0f64, any::<u8>(), 0..3u8), 1..4)) {
        let mut exp = Experiment::baseline(Scale::Quick);
        exp.schedule.trials_per_cycle = 12;
        let mut engine = Engine::new(exp.clone(), &[2]);
        let rows: Vec<_> = engine.run_cycle().unwrap().into_iter().map(|(_, m)| m).collect();
        let mut bytes = cqlarm::rundir::checkpoint::encode(&engine.runs[0], &rows, &exp);
        let original = bytes.clone();
        for (at, b, kind) in edits {
            let i = ((at * bytes.len() as f64) as usize).min(bytes.len() - 1);
            match kind {
                0 => bytes[i] = bytes[i].wrapping_add(b.max(1)),
                1 => { bytes.remove(i); }
                _ => bytes.insert(i, b),
            }
        }
        prop_assume!(bytes != original);
        prop_assert!(cqlarm::rundir::checkpoint::decode(&bytes, &exp).is_err());
    }
}

/// Runs `args` with a timeout; returns (exit code, stderr).
fn run_with_timeout(args: &[String], dir: &Path, limit: Duration) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cqlarm"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
            return (status.code(), err);
        }
        if start.elapsed() > limit {
            child.kill().unwrap();
            panic!("cqlarm {} did not finish within {limit:?}", args.join(" "));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Property: 240 generated command lines — every subcommand, valid and invalid options and
/// values, files that exist, do not exist or hold garbage — each either succeeds or exits 1
/// (bad input) or 2 (a malformed command line) with exactly one line on stderr; none panics
/// (exit 101), aborts (a signal) or runs past 30 s.
#[test]
fn generated_command_lines_work_or_fail_with_one_line() {
    let dir = crate::common::scratch("fuzz", "cli");
    std::fs::write(dir.join("world.toml"), WORLD).unwrap();
    std::fs::write(dir.join("garbage.toml"), "destinations = [[1e400, 0], \"x\"]").unwrap();
    std::fs::write(dir.join("case.json"), CASE).unwrap();
    std::fs::write(dir.join("plan.toml"), PLAN).unwrap();
    std::fs::write(dir.join("empty"), "").unwrap();
    let tiny = [
        "--scale",
        "quick",
        "--trials-per-cycle",
        "12",
        "--cycles-elemental",
        "1",
        "--cycles-composite",
        "1",
        "--eval-starts",
        "4",
        "--quiet",
    ];
    let values = [
        "0",
        "1",
        "2",
        "-1",
        "1e9",
        "18446744073709551615",
        "x",
        "",
        "0/2",
        "2/2",
        "world.toml",
        "garbage.toml",
        "missing.toml",
        "case.json",
        "empty",
        "plan.toml",
        "-",
    ];
    let mut rng = stream(2026, &[]);
    let mut pick = |n: usize| ((uniform(&mut rng) * n as f64) as usize).min(n - 1);
    let mut codes = [0usize; 3];
    for k in 0..240 {
        let sub = ["simulate", "world", "train", "sweep", "eval", "report", "status", "bogus"][pick(8)];
        let mut args: Vec<String> = vec![sub.to_string()];
        let out = format!("out{k}");
        match sub {
            "train" | "sweep" => {
                args.extend(tiny.iter().map(|s| s.to_string()));
                args.extend(["--out".to_string(), out.clone()]);
                if sub == "sweep" {
                    args.extend(["--seeds".to_string(), ["1", "2", "0", "99999999999"][pick(4)].to_string()]);
                }
            }
            "simulate" => args.extend(["--case".to_string(), ["case.json", "empty", "missing.json", "world.toml"][pick(4)].to_string()]),
            "eval" | "report" | "status" => args.push([".", "out1", "missing", "case.json"][pick(4)].to_string()),
            _ => {}
        }
        // A few options, mostly ones the subcommand has, with random values.
        let all = [
            "--seed",
            "--first-seed",
            "--ablation",
            "--set",
            "--world",
            "--arms",
            "--starts",
            "--shard",
            "--threads",
            "--precision",
            "--backend",
            "--plan",
            "--resume",
            "--dry-run",
            "--png",
            "--checkpoint-every",
        ];
        let own: &[&str] = match sub {
            "train" => &["--seed", "--ablation", "--set", "--set", "--world", "--arms"],
            "sweep" => &[
                "--first-seed",
                "--ablation",
                "--set",
                "--set",
                "--world",
                "--shard",
                "--threads",
                "--plan",
                "--resume",
                "--dry-run",
                "--checkpoint-every",
            ],
            "simulate" => &["--precision"],
            "world" => &["--world", "--png"],
            "eval" => &["--starts", "--backend"],
            "report" => &["--seed", "--backend"],
            _ => &all,
        };
        for _ in 0..pick(4) {
            let option = if pick(5) == 0 { all[pick(all.len())] } else { own[pick(own.len())] };
            args.push(option.to_string());
            let value = match option {
                "--set" => format!("{}={}", KEYS[pick(KEYS.len())], TOKENS[pick(TOKENS.len())]),
                "--ablation" => ["baseline", "monolithic", "all", "gravity"][pick(4)].to_string(),
                "--resume" | "--dry-run" => continue,
                _ => values[pick(values.len())].to_string(),
            };
            args.push(value);
        }
        let (code, err) = run_with_timeout(&args, &dir, Duration::from_secs(30));
        let shown = args.join(" ");
        assert!(!err.contains("panicked"), "cqlarm {shown} panicked: {err}");
        match code {
            Some(0) => {}
            Some(1) | Some(2) => assert_eq!(err.trim_end().lines().count(), 1, "cqlarm {shown}: {err}"),
            other => panic!("cqlarm {shown} exited with {other:?}: {err}"),
        }
        codes[code.unwrap_or(0) as usize] += 1;
    }
    // The campaign reaches past the argument parser: runs that work and bad input refused.
    eprintln!("exit 0: {}, exit 1: {}, exit 2: {}", codes[0], codes[1], codes[2]);
    assert!(codes.iter().all(|&n| n >= 15), "too little variety: {codes:?}");
}
