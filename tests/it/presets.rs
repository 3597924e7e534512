//! The built-in presets (SPEC §4.2): each changes exactly what its name promises, every one
//! trains at the quick scale into a complete run directory, a sweep's learner of each equals
//! `train`'s, and the monolithic architecture goes through the same greedy evaluation.

use std::collections::BTreeSet;

use crate::common::{cqlarm, ok, read, TINY};
use cqlarm::engine::eval::greedy_success;
use cqlarm::engine::Engine;
use cqlarm::experiment::{presets, Experiment, Scale};

/// What each preset's name promises, as the paths it may change.
fn promised(name: &str) -> Option<&'static [&'static str]> {
    Some(match name {
        "baseline" => &[],
        "six-modules" => &["learner.modules"],
        "twelve-composites" => &["composite"],
        "noise" => &["learner.sensor_noise"],
        "singh-rules" => &[
            "learner.rules.q_skips_arrivals",
            "learner.rules.bias_only_at_arrivals",
            "learner.rules.phase2_freezes_q",
            "learner.rules.phase2_arrivals_only",
        ],
        "all-tasks" => &["schedule.phase1_tasks", "learner.rules.phase2_freezes_q", "learner.rules.phase2_arrivals_only"],
        "singh-all-tasks" => &[
            "schedule.phase1_tasks",
            "learner.rules.q_skips_arrivals",
            "learner.rules.bias_only_at_arrivals",
            "learner.rules.phase2_freezes_q",
            "learner.rules.phase2_arrivals_only",
        ],
        "monolithic" => &["learner.architecture"],
        _ => return None,
    })
}

/// Property: at both scales, every preset differs from the baseline in exactly the fields its
/// name promises — no preset carries parameters of its own (SPEC §4.2: "every ablation shares
/// the baseline's learner parameters").
#[test]
fn each_preset_changes_only_what_its_name_promises() {
    for scale in [Scale::Quick, Scale::Paper] {
        let base = Experiment::baseline(scale);
        for name in presets::names() {
            let want: BTreeSet<&str> =
                promised(name).unwrap_or_else(|| panic!("preset {name} has no promise in this test: add one")).iter().copied().collect();
            let e = Experiment::preset(name, scale).unwrap();
            let got: BTreeSet<String> = e.differences(&base).into_iter().map(|(p, _, _)| p).collect();
            let got: BTreeSet<&str> = got.iter().map(String::as_str).collect();
            assert_eq!(got, want, "{name} at the {} scale", scale.name());
        }
    }
}

fn scratch(name: &str) -> crate::common::Scratch {
    crate::common::scratch("presets", name)
}

/// Property: each of the paper's comparison presets trains into a complete run directory, and
/// its learner in a sweep (beside the others) is `train`'s byte for byte.
#[test]
fn the_comparison_presets_train_alone_and_in_a_sweep_identically() {
    let dir = scratch("sweep");
    let sweep = dir.join("sweep");
    let mut args = vec!["sweep", "--seeds", "2", "--first-seed", "4", "--quiet", "--out", sweep.to_str().unwrap()];
    args.extend(TINY);
    for p in ["singh-rules", "all-tasks", "singh-all-tasks", "monolithic"] {
        args.extend(["--ablation", p]);
    }
    ok(&cqlarm(&args));
    for p in ["singh-rules", "all-tasks", "singh-all-tasks", "monolithic"] {
        let alone = dir.join(p);
        let mut t = vec!["train", "--seed", "5", "--ablation", p, "--quiet", "--out", alone.to_str().unwrap()];
        t.extend(TINY);
        ok(&cqlarm(&t));
        for f in ["manifest.json", "metrics.csv", "checkpoint.bin", "summary.json"] {
            assert!(alone.join(f).is_file(), "{p}: {f}");
        }
        for f in ["checkpoint.bin", "metrics.csv"] {
            assert!(read(&alone.join(f)) == read(&sweep.join(format!("{p}/seed-5/{f}"))), "{p}: {f} of the sweep differs from train's");
        }
    }
    let csv = String::from_utf8(read(&sweep.join("summary.csv"))).unwrap();
    assert_eq!(csv.lines().count(), 9, "a header and eight learners");
}

/// Property: the monolithic learner is evaluated by the same greedy evaluation as CQ-L — its
/// module is its row's own — so that what it learnt in training shows in greedy success: at
/// the quick scale its elemental tasks reach ≥ 0.6 greedy success (the random policy ≈ 0.02),
/// on each of 2 fixed seeds, and its Q table has one module per (task, stage) row, 10 here.
#[test]
fn monolithic_learns_the_elemental_tasks_through_the_common_evaluation() {
    let exp = Experiment::preset("monolithic", Scale::Quick).unwrap();
    assert_eq!(exp.modules(), 3 + 2 + 2 + 3);
    for seed in [300, 301] {
        let mut engine = Engine::new(exp.clone(), &[seed]);
        while !engine.finished() {
            engine.run_cycle().unwrap();
        }
        let learner = &engine.runs[0].learner;
        assert_eq!(learner.q.modules(), 10);
        assert!(learner.gating.is_empty() && learner.bias.is_empty(), "no gating, no bias");
        let success = greedy_success(&exp, learner).unwrap();
        for (t, s) in exp.elemental.iter().zip(&success) {
            assert!(*s >= 0.6, "seed {seed}: greedy success on {} is {s}", t.name);
        }
    }
}
