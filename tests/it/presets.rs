//! The built-in presets (SPEC §4.2): each changes exactly what its name promises, every one
//! trains at the quick scale into a complete run directory, a sweep's learner of each equals
//! `train`'s, and the monolithic architecture goes through the same greedy evaluation.

use std::collections::BTreeSet;

use crate::common::{cqlarm, ok, read, TINY};
use cqlarm::engine::eval::greedy_success;
use cqlarm::engine::rollout::{Trial, TrialRules};
use cqlarm::engine::Engine;
use cqlarm::experiment::{presets, Experiment, Scale};
use cqlarm::learner::Counterfactual;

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
        // The reward machine's own α_Q at every scale: at the baseline's its counterfactual
        // updates diverge (a finding, in the preset's text; chosen by a committed rule).
        "reward-machine" => &["learner.architecture", "learner.alpha_q"],
        "reward-machine-all-tasks" => &[
            "learner.architecture",
            "learner.alpha_q",
            "schedule.phase1_tasks",
            "learner.rules.phase2_freezes_q",
            "learner.rules.phase2_arrivals_only",
        ],
        _ => return None,
    })
}

/// Property: at both scales, every preset differs from the baseline in exactly the fields its
/// name promises — no preset carries parameters of its own (SPEC §4.2: "every ablation shares
/// the baseline's learner parameters"), but the reward machine's α_Q.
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
/// its learner in a sweep (beside the others) is `train`'s byte for byte; summary.csv leaves
/// `all_decomposed` empty for the learners without a gating (nothing to decompose).
#[test]
fn the_comparison_presets_train_alone_and_in_a_sweep_identically() {
    let dir = scratch("sweep");
    let sweep = dir.join("sweep");
    let mut args = vec!["sweep", "--seeds", "2", "--first-seed", "4", "--quiet", "--out", sweep.to_str().unwrap()];
    args.extend(TINY);
    const COMPARISONS: [&str; 6] =
        ["singh-rules", "all-tasks", "singh-all-tasks", "monolithic", "reward-machine", "reward-machine-all-tasks"];
    for p in COMPARISONS {
        args.extend(["--ablation", p]);
    }
    ok(&cqlarm(&args));
    for p in COMPARISONS {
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
    assert_eq!(csv.lines().count(), 13, "a header and twelve learners");
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let all = header.iter().position(|&c| c == "all_decomposed").unwrap();
    for line in csv.lines().skip(1) {
        let row: Vec<&str> = line.split(',').collect();
        let gated = !row[0].starts_with("monolithic") && !row[0].starts_with("reward-machine");
        assert_eq!(row[all].is_empty(), !gated, "{}: all_decomposed is judged only where a gating decomposes", row[0]);
    }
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

/// Property: the reward machine, told the decomposition and learning on counterfactual
/// experience, learns the elemental tasks and performs the composites through the common
/// greedy evaluation: at the quick scale (its α_Q 0.01, the preset's), greedy success ≥ 0.6 on
/// each of T1–T3 and C1–C3 on each of 2 fixed seeds (the random policy's ≈ 0.02; its records
/// at 4 seeds, 0–3: 0.61–0.90 on T1–T3, 0.38–0.88 on C1–C3), with one module per destination and no gating or bias. A
/// learner is the same bit for bit alone, among others, and with 1 or 2 threads.
#[test]
fn reward_machine_learns_the_elements_and_performs_the_composites() {
    let exp = Experiment::preset("reward-machine", Scale::Quick).unwrap();
    assert_eq!(exp.modules(), 3);
    let train = |seeds: &[u64], threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut engine = Engine::new(exp.clone(), seeds);
            while !engine.finished() {
                engine.run_cycle().unwrap();
            }
            engine
        })
    };
    let engine = train(&[310, 311], 2);
    for run in &engine.runs {
        let learner = &run.learner;
        assert!(learner.gating.is_empty() && learner.bias.is_empty(), "no gating, no bias");
        let success = greedy_success(&exp, learner).unwrap();
        for (t, s) in exp.tasks().iter().zip(&success) {
            assert!(*s >= 0.6, "seed {}: greedy success on {} is {s}", run.seed, t.name);
        }
    }
    let alone = train(&[311], 1);
    assert!(alone.runs[0] == engine.runs[1], "a reward machine alone and beside another, on 1 and 2 threads");
}

/// Property: a reward machine's events are the destinations the hand enters; the module of
/// the destination a step arrived at sees the step's own payoff, bit for bit, and a
/// collision is every module's end. Random T1 trials with random actions, until 50 arrivals.
#[test]
fn the_current_destinations_counterfactual_payoff_is_the_steps_own() {
    let exp = Experiment::preset("reward-machine", Scale::Quick).unwrap();
    let rules = TrialRules::new(&exp);
    let kernel = cqlarm::arm::lanes::LaneKernel::new(&exp.arm, Some(&exp.world));
    let mut rng = cqlarm::rng::stream(17, &[]);
    let mut batch = cqlarm::arm::lanes::ArmBatch::new(1);
    let (mut arrivals, mut collisions, mut passes) = (0, 0, 0);
    while arrivals < 50 {
        let z = cqlarm::arm::sampler::start_state(&mut rng, &exp.arm, &exp.world, 0).unwrap();
        batch.set_state(0, z.map(|v| v as f32));
        let mut trial = Trial::new(0, 0);
        loop {
            trial.actions = [(cqlarm::rng::uniform(&mut rng) * 11.0) as usize, (cqlarm::rng::uniform(&mut rng) * 11.0) as usize];
            rules.command(&mut batch, 0, &trial);
            assert_eq!(batch.label_mask[0], 0b111, "a reward machine's trials label every destination");
            kernel.step(&mut batch);
            let step = rules.step(&batch, 0, &mut trial);
            let cf: Counterfactual = step.counterfactual.expect("a reward machine's step carries its events");
            assert_eq!(cf.labels, step.labels);
            match step.end {
                cqlarm::tasks::StepEnd::Arrived => {
                    arrivals += 1;
                    assert!(cf.labels & 1 != 0, "the arrival's destination is among the labels");
                    assert_eq!(cf.of(0, step.reward).0.to_bits(), step.reward.to_bits(), "the payoff of D1's module is R");
                    assert!(cf.of(0, step.reward).1);
                }
                cqlarm::tasks::StepEnd::Collided { .. } => {
                    collisions += 1;
                    assert!((0..3).all(|k| cf.of(k, step.reward) == (step.reward, true)));
                }
                cqlarm::tasks::StepEnd::Moving => {
                    passes += usize::from(cf.labels != 0);
                    assert_eq!(cf.of(0, step.reward), (step.reward, false), "no arrival: module 0 sees R, going on");
                }
            }
            if step.outcome.ends_trial() {
                break;
            }
        }
    }
    assert!(collisions > 0 && passes > 0, "collisions {collisions}, passes through D2 or D3 {passes}");
}
