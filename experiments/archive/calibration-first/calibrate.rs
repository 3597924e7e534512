//! Calibration driver: trains learners for a grid of parameter settings × seeds (in
//! parallel over both cores) and prints one JSON line per (setting, seed) with the greedy
//! success per task, the decomposition and per-cycle successes.
//!
//!     cargo run --release --example calibrate -- --trials 1000 --elemental 60 --composite 20 \
//!         --seeds 0,1,2 --grid learner.alpha_q=0.01,0.02 --grid learner.sigma=0.1,0.3

use std::time::Instant;

use rayon::prelude::*;

use cqlarm::engine::eval::{decomposition, greedy_success};
use cqlarm::engine::Engine;
use cqlarm::experiment::{Experiment, Scale};

fn set(exp: &mut Experiment, key: &str, value: &str) {
    exp.set(key, value).unwrap_or_else(|e| panic!("{e}"));
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut base = Experiment::baseline(Scale::Quick);
    let mut seeds = vec![0u64];
    let mut grid: Vec<(String, Vec<String>)> = Vec::new();
    let mut curve = false;
    let mut i = 0;
    while i < args.len() {
        let v = args.get(i + 1).cloned().unwrap_or_default();
        match args[i].as_str() {
            "--ablation" => {
                base = {
                    let mut e = Experiment::preset(&v, Scale::Quick).unwrap();
                    e.schedule = base.schedule.clone();
                    e
                }
            }
            "--trials" => base.schedule.trials_per_cycle = v.parse().unwrap(),
            "--elemental" => base.schedule.cycles_elemental = v.parse().unwrap(),
            "--composite" => base.schedule.cycles_composite = v.parse().unwrap(),
            "--arms" => base.schedule.arms = v.parse().unwrap(),
            "--seeds" => seeds = v.split(',').map(|s| s.parse().unwrap()).collect(),
            "--set" => {
                let (k, val) = v.split_once('=').unwrap();
                set(&mut base, k, val);
            }
            "--grid" => {
                let (k, vals) = v.split_once('=').unwrap();
                grid.push((k.into(), vals.split(',').map(String::from).collect()));
            }
            "--curve" => {
                curve = true;
                i -= 1;
            }
            other => panic!("unknown argument {other}"),
        }
        i += 2;
    }
    // Every combination of the grid.
    let mut settings: Vec<Vec<(String, String)>> = vec![vec![]];
    for (k, vals) in &grid {
        settings = settings
            .iter()
            .flat_map(|s| {
                vals.iter().map(move |v| {
                    let mut s = s.clone();
                    s.push((k.clone(), v.clone()));
                    s
                })
            })
            .collect();
    }
    let jobs: Vec<(Vec<(String, String)>, u64)> = settings.iter().flat_map(|s| seeds.iter().map(move |&seed| (s.clone(), seed))).collect();
    jobs.par_iter().for_each(|(setting, seed)| {
        let mut exp = base.clone();
        for (k, v) in setting {
            set(&mut exp, k, v);
        }
        exp.validate().unwrap();
        let start = Instant::now();
        let mut engine = Engine::new(exp.clone(), &[*seed]);
        let mut per_cycle = Vec::new();
        while !engine.finished() {
            for (_, m) in engine.run_cycle().unwrap() {
                per_cycle.push(format!("{:.2}", m.successes as f64 / m.trials as f64));
            }
        }
        let learner = &engine.runs[0].learner;
        let success = greedy_success(&exp, learner).unwrap();
        let d = decomposition(&exp, learner);
        let names: Vec<String> = exp.tasks().iter().map(|t| t.name.clone()).collect();
        let greedy: serde_json::Map<String, serde_json::Value> =
            names.iter().zip(&success).map(|(n, s)| (n.clone(), serde_json::json!((s * 1000.0).round() / 1000.0))).collect();
        let mut line = serde_json::json!({
            "setting": setting.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(" "),
            "seed": seed,
            "greedy": greedy,
            "module_of": d.module_of,
            "decomposed": d.decomposed,
            "agent_steps": engine.runs[0].agent_steps,
            "seconds": (start.elapsed().as_secs_f64() * 10.0).round() / 10.0,
        });
        if curve {
            line["train_success_per_cycle"] = serde_json::json!(per_cycle.join(" "));
        }
        println!("{line}");
    });
}
