//! Training as a whole: the quick schedule learns and decomposes (a statistical test with
//! fixed seeds), the determinism contract (SPEC §5), checkpoints that resume exactly.

use rayon::prelude::*;

use cqlarm::engine::eval::{decomposition, greedy_success, random_success};
use cqlarm::engine::{Engine, Run};
use cqlarm::experiment::{presets, Experiment, Scale};
use cqlarm::learner::Selection;
use cqlarm::rundir::RunDir;

/// A small schedule for the exactness tests: 2 + 1 cycles of 150 trials.
fn tiny(preset: &str) -> Experiment {
    let mut e = Experiment::preset(preset, Scale::Quick).unwrap();
    e.schedule.trials_per_cycle = 150;
    e.schedule.cycles_elemental = 2;
    e.schedule.cycles_composite = 1;
    e.eval_starts = 50;
    e
}

fn train(exp: &Experiment, seeds: &[u64]) -> (Engine, Vec<Vec<cqlarm::engine::CycleMetrics>>) {
    let mut engine = Engine::new(exp.clone(), seeds);
    let mut rows = vec![Vec::new(); seeds.len()];
    while !engine.finished() {
        for (r, m) in engine.run_cycle().unwrap() {
            rows[r].push(m);
        }
    }
    (engine, rows)
}

/// Property (the statistical test): at the quick scale (1,000 trials × (60 + 20) cycles),
/// on 8 fixed seeds (100–107, not used to calibrate the defaults, seeds 1000–1007 were):
/// - every seed reaches greedy success ≥ 0.7 on each elemental task, and ≥ 7 of the 8 reach
///   ≥ 0.5 on every composite and decompose all three;
/// - on every seed the mean greedy success over the six tasks beats the random policy's on
///   the same held-out starts by ≥ 0.5, and across seeds an exact two-sided Mann–Whitney test
///   of learnt against random gives p < 0.001 (8 against 8: the smallest attainable is 1.6e-4);
/// - an untrained learner (its initial weights) scores like the random policy: both below
///   0.1 averaged over the tasks, within 0.05 of each other, on every seed.
#[test]
fn quick_schedule_learns_and_decomposes_on_seven_of_eight_seeds() {
    let exp = Experiment::baseline(Scale::Quick);
    let seeds: Vec<u64> = (100..108).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let results: Vec<(u64, Vec<f64>, bool, f64, f64)> = seeds
        .par_iter()
        .map(|&seed| {
            let untrained = mean(&greedy_success(&exp, &Run::new(&exp, seed).learner).unwrap());
            let random = mean(&random_success(&exp, seed).unwrap());
            let (engine, _) = train(&exp, &[seed]);
            let learner = &engine.runs[0].learner;
            let success = greedy_success(&exp, learner).unwrap();
            let decomposed = decomposition(&exp, learner).decomposed.iter().all(|&d| d);
            (seed, success, decomposed, random, untrained)
        })
        .collect();
    let n = exp.elemental.len();
    for (seed, success, _, random, untrained) in &results {
        for (task, s) in exp.elemental.iter().zip(success) {
            assert!(*s >= 0.7, "seed {seed}: greedy success on {} is {s}", task.name);
        }
        assert!(mean(success) >= random + 0.5, "seed {seed}: {} against the random policy's {random}", mean(success));
        assert!(
            *random < 0.1 && *untrained < 0.1 && (random - untrained).abs() < 0.05,
            "seed {seed}: random {random}, untrained {untrained}"
        );
    }
    let composites_learnt = results.iter().filter(|r| r.1[n..].iter().all(|&s| s >= 0.5)).count();
    assert!(composites_learnt >= 7, "greedy success ≥ 0.5 on every composite on {composites_learnt} of 8: {results:?}");
    let decomposed = results.iter().filter(|r| r.2).count();
    assert!(decomposed >= 7, "decomposed on {decomposed} of 8: {results:?}");
    let learnt: Vec<f64> = results.iter().map(|r| mean(&r.1)).collect();
    let random: Vec<f64> = results.iter().map(|r| r.3).collect();
    let test = cqlarm::stats::mann_whitney(&learnt, &random);
    assert!(test.p < 0.001, "Mann–Whitney p = {} ({test:?})", test.p);
}

/// Property (the ablations at a scale that shows them): at the quick scale on 4 fixed seeds
/// (100–103; the quick grid calibrated on 1000–1003, where both ablations decomposed 4/4):
/// - `six-modules`: no learner diverges; on every seed the elemental tasks' greedy success
///   beats the random policy's by ≥ 0.3 (mean over T1–T3); on ≥ 3 of 4 seeds the elemental
///   tasks lead three distinct modules of the six and C1–C3 are decomposed;
/// - `twelve-composites`: no learner diverges; on ≥ 3 of 4 seeds all twelve composites are
///   decomposed, and the mean greedy success over them is ≥ 0.5.
///
/// With the bias rate that kept six modules from decomposing (α_b 0.1 at this scale) the
/// first part fails: 0 of 4 here, as in the quick grid.
#[test]
fn six_modules_and_twelve_composites_decompose_at_the_quick_scale() {
    let seeds: Vec<u64> = (100..104).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    for preset in ["six-modules", "twelve-composites"] {
        let exp = Experiment::preset(preset, Scale::Quick).unwrap();
        let n = exp.elemental.len();
        let (engine, rows) = train(&exp, &seeds);
        let mut good = 0;
        for (k, run) in engine.runs.iter().enumerate() {
            let seed = seeds[k];
            assert!(
                rows[k].iter().all(|m| m.max_abs_weight.is_finite() && (m.max_abs_weight as f64) < 100.0),
                "{preset} seed {seed} diverged"
            );
            let success = greedy_success(&exp, &run.learner).unwrap();
            let d = decomposition(&exp, &run.learner);
            if preset == "six-modules" {
                let random = mean(&random_success(&exp, seed).unwrap()[..n]);
                assert!(mean(&success[..n]) >= random + 0.3, "{preset} seed {seed}: T1–T3 {:?} against random {random}", &success[..n]);
                good += usize::from(d.distinct && d.decomposed.iter().all(|&x| x));
            } else {
                good += usize::from(d.decomposed.iter().all(|&x| x) && mean(&success[n..]) >= 0.5);
            }
            eprintln!("{preset} seed {seed}: success {success:?}, modules {:?}, decomposed {:?}", d.module_of, d.decomposed);
        }
        assert!(good >= 3, "{preset}: the property holds on {good} of 4 seeds");
    }
}

/// Property (the study's candidate keeps claim 1's timing): the baseline at the
/// paper's schedule with study `fidelity-2`'s best feasible set (α_g 0.0035, α_b 0.0007; the
/// rest `Scale::Paper.learner()`'s), its first 80 cycles of 5,000 trials, on 4 fixed test
/// seeds (100–103: the set was searched on seeds 1000+ and its records are on 0–31). On
/// every seed, by cycle 80 each elemental task's gating has diverged (a lead ≥
/// `measures::MARGIN` kept to cycle 80) onto three distinct modules, and the last of the
/// three diverged at cycle 40 or later.
///
/// Its records diverge at cycles 51–63 (32 seeds; the paper's window is 50–75); the default
/// set of before (α_g 0.03, α_b 0.005) diverged at 13–19 on 31 of 32 and fails this test. It guards
/// the timing the study found against changes to the learner, whichever set is the default
/// (`experiments/archive/candidates/fidelity-2-2/`). The quick scale cannot carry it: at
/// 1,000 trials a cycle a gating rate of 0.0035 does not diverge within 60 cycles
/// (`experiments/calibration/probes/quick-scale.toml`).
#[test]
fn the_studys_set_diverges_in_the_papers_window_not_before_cycle_40() {
    const CYCLES: usize = 80;
    let mut exp = Experiment::baseline(Scale::Paper);
    exp.learner.gating_rate = 0.0035;
    exp.learner.bias_rate = 0.0007;
    let seeds: Vec<u64> = (100..104).collect();
    // One engine per seed, side by side (a learner is bit-identical alone and among others).
    let runs: Vec<(u64, Vec<cqlarm::engine::CycleMetrics>, Engine)> = seeds
        .par_iter()
        .map(|&seed| {
            let mut engine = Engine::new(exp.clone(), &[seed]);
            let rows = (0..CYCLES).map(|_| engine.run_cycle().unwrap().remove(0).1).collect();
            (seed, rows, engine)
        })
        .collect();
    for (seed, rows, engine) in &runs {
        let table = cqlarm::engine::MetricsTable::of_rows(&exp, rows);
        let timing = cqlarm::measures::timing(&exp, &table, cqlarm::measures::MARGIN);
        let d = decomposition(&exp, &engine.runs[0].learner);
        let cycles: Vec<Option<u32>> = timing.divergence.values().copied().collect();
        assert!(cycles.iter().all(Option::is_some) && d.distinct, "seed {seed}: divergence {cycles:?}, modules {:?}", d.module_of);
        let last = cycles.iter().flatten().max().copied().unwrap();
        eprintln!("seed {seed}: divergence {cycles:?}, modules {:?}", d.module_of);
        assert!(last >= 40, "seed {seed}: the elemental gating diverged by cycle {last} ({cycles:?})");
    }
}

#[test]
fn a_learner_is_bitwise_identical_alone_and_among_others() {
    let exp = tiny("baseline");
    let (alone, alone_rows) = train(&exp, &[9]);
    let (crowd, crowd_rows) = train(&exp, &[4, 9, 13]);
    assert_eq!(crowd.runs[1], alone.runs[0]);
    assert_eq!(crowd_rows[1], alone_rows[0]);
    assert_ne!(crowd.runs[0].learner, alone.runs[0].learner, "another seed learns differently");
    let (again, _) = train(&exp, &[9]);
    assert_eq!(again.runs[0], alone.runs[0]);
}

#[test]
fn several_arms_per_learner_share_its_trials() {
    let mut exp = tiny("baseline");
    exp.schedule.arms = 4;
    let (engine, rows) = train(&exp, &[2]);
    assert!(rows[0].iter().all(|m| m.trials == 150));
    let (again, _) = train(&exp, &[2]);
    assert_eq!(again.runs[0], engine.runs[0]);
}

#[test]
fn a_checkpoint_resumes_bit_identically() {
    let exp = tiny("noise");
    let (whole, whole_rows) = train(&exp, &[21]);
    // Two cycles, a checkpoint written and read back, then the rest.
    let mut engine = Engine::new(exp.clone(), &[21]);
    let mut rows = Vec::new();
    for _ in 0..2 {
        rows.extend(engine.run_cycle().unwrap().into_iter().map(|(_, m)| m));
    }
    let dir = crate::common::scratch("training", "ckpt");
    let rd = RunDir::create(&dir).unwrap();
    rd.write_checkpoint(&exp, &engine.runs[0], &rows).unwrap();
    let (run, read_rows): (Run, _) = rd.read_checkpoint(&exp).unwrap();
    assert_eq!(read_rows, rows);
    let mut resumed = Engine::with_runs(exp.clone(), vec![run]);
    while !resumed.finished() {
        rows.extend(resumed.run_cycle().unwrap().into_iter().map(|(_, m)| m));
    }
    assert_eq!(resumed.runs[0], whole.runs[0]);
    assert_eq!(rows, whole_rows[0]);
}

#[test]
fn every_ablation_trains_with_its_own_architecture() {
    for ablation in presets::names() {
        let exp = tiny(ablation);
        let (engine, rows) = train(&exp, &[1]);
        let run = &engine.runs[0];
        assert_eq!(run.learner.q.modules(), exp.modules());
        assert_eq!(rows[0].len(), 3);
        // Phase 2 presents every task, the composites included.
        let last = &rows[0][2];
        assert_eq!(last.phase, 2);
        assert!(last.task_trials.iter().all(|&n| n > 0), "{ablation}: {:?}", last.task_trials);
        assert_eq!(last.trials, last.successes + last.collisions + last.timeouts);
        assert_eq!(last.gating.len(), cqlarm::engine::gating_columns(&exp).len());
        // Arrivals per gating row: a task's last stage arrives exactly on its successes, and
        // no stage arrives more often than the one before it.
        assert_eq!(last.arrivals.len(), cqlarm::engine::arrival_columns(&exp).len());
        let rows = exp.gating_rows();
        for (ti, task) in exp.tasks().iter().enumerate() {
            let of: Vec<u32> = rows.iter().zip(&last.arrivals).filter(|((i, _, _), _)| *i == ti).map(|(_, &a)| a).collect();
            assert_eq!(of.len(), task.stages.len());
            assert_eq!(*of.last().unwrap(), last.task_successes[ti], "{ablation} {}: {of:?}", task.name);
            assert!(of.windows(2).all(|w| w[0] >= w[1]), "{ablation} {}: {of:?}", task.name);
        }
    }
}

#[test]
fn grouping_of_learners_does_not_change_results() {
    let exp = tiny("six-modules");
    let seeds = [3, 1, 4, 1, 5];
    let (reference, _) = train(&exp, &seeds);
    for group in [1, 2, 5] {
        let mut engine = Engine::new(exp.clone(), &seeds);
        engine.set_group(group);
        while !engine.finished() {
            engine.run_cycle().unwrap();
        }
        assert_eq!(engine.runs, reference.runs, "groups of {group}");
    }
}

/// Property (SPEC §5): every instruction set and lane width this CPU can run
/// (`genericx8` … `avx512x16`) trains bit-identical learners — weights, gating, bias, random
/// streams and every cycle's metrics — on 5 seeds (one repeated) of the six-module
/// variant and the noisy one, of the baseline and six modules under the stage-held
/// switch, and of the reward machine, with 2 threads; the choice changes speed only. So does the width-1 path for arms
/// alone: every period at width 1, or never, or from the start-up bound, the same learners.
#[test]
fn every_instruction_set_and_lane_width_trains_bit_identical_learners() {
    let choices = cqlarm::simd::Choice::available();
    assert!(choices.len() >= 2, "at least generic at 8 and 16 lanes");
    for (preset, selection) in [
        ("six-modules", Selection::Step),
        ("noise", Selection::Step),
        ("baseline", Selection::Stage),
        ("six-modules", Selection::Stage),
        ("reward-machine", Selection::Step),
    ] {
        let mut exp = tiny(preset);
        exp.learner.selection = selection;
        let preset = format!("{preset} ({selection:?} selection)");
        let seeds = [3, 1, 4, 1, 5];
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let run_solo = |choice, solo: Option<usize>| {
            pool.install(|| {
                let mut engine = Engine::with_choice(exp.clone(), &seeds, choice);
                if let Some(solo) = solo {
                    engine.set_solo(solo);
                }
                let mut rows = Vec::new();
                while !engine.finished() {
                    rows.extend(engine.run_cycle().unwrap());
                }
                (engine.runs, rows)
            })
        };
        let run = |choice| run_solo(choice, None);
        let reference = run(choices[0]);
        assert!(reference.0.iter().all(|r| r.agent_steps > 0));
        for &choice in &choices[1..] {
            assert!(run(choice) == reference, "{preset}: {choice} differs from {}", choices[0]);
        }
        for &choice in &choices {
            for solo in [0, usize::MAX] {
                assert!(run_solo(choice, Some(solo)) == reference, "{preset}: {choice} with solo {solo} differs from {}", choices[0]);
            }
        }
    }
}

/// Property: `metrics.csv` is written with each checkpoint (every 2 cycles here, and at the
/// end), whole, and equals the rendering of the checkpoint's rows byte for byte; between
/// checkpoints it keeps the last checkpoint's rows, so the two always agree.
#[test]
fn metrics_are_written_with_each_checkpoint_and_agree_with_it() {
    use cqlarm::engine::metrics::render_csv;
    let mut exp = tiny("baseline");
    exp.schedule.cycles_elemental = 4;
    let mut engine = Engine::new(exp.clone(), &[6]);
    let dir = crate::common::scratch("training", "metrics");
    let rd = RunDir::create(&dir).unwrap();
    let mut rows = Vec::new();
    while !engine.finished() {
        rows.extend(engine.run_cycle().unwrap().into_iter().map(|(_, m)| m));
        rd.record_cycle(&exp, &engine.runs[0], &rows, 2, false).unwrap();
        let saved = if rows.len() == 5 { 5 } else { rows.len() / 2 * 2 };
        let text = std::fs::read_to_string(rd.file("metrics.csv")).unwrap_or_default();
        if saved == 0 {
            assert!(text.is_empty(), "nothing before the first checkpoint");
            continue;
        }
        assert_eq!(text, render_csv(&exp, &rows[..saved]), "after cycle {}", rows.len());
        let (_, ckpt_rows): (Run, _) = rd.read_checkpoint(&exp).unwrap();
        assert_eq!(ckpt_rows, rows[..saved]);
    }
    assert_eq!(rows.len(), 5);
}

/// Every learner's boundaries as `engine::run_engines` hands them over: per (engine, learner),
/// its cycles' metrics and whether each was its last in the call.
type Boundaries = std::collections::BTreeMap<(usize, usize), Vec<(cqlarm::engine::CycleMetrics, bool)>>;

fn train_without_barrier(engines: &mut [Engine], stop_after: Option<usize>) -> Boundaries {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let stop = AtomicBool::new(false);
    let seen = AtomicUsize::new(0);
    let out = std::sync::Mutex::new(Boundaries::new());
    cqlarm::engine::run_engines(engines, None, &stop, |b| {
        assert_eq!(b.run.cycles_done, b.metrics.cycle, "a boundary is at the end of the cycle its metrics count");
        out.lock().unwrap().entry((b.engine, b.index)).or_default().push((b.metrics, b.last));
        if stop_after.is_some_and(|n| seen.fetch_add(1, Ordering::SeqCst) + 1 >= n) {
            stop.store(true, Ordering::SeqCst);
        }
        Ok::<(), cqlarm::engine::EngineError>(())
    })
    .unwrap();
    out.into_inner().unwrap()
}

/// Property (SPEC §5): training without a barrier — two engines (the noisy variant and one
/// with 2 arms a learner) whose learners run from cycle to cycle without waiting for each
/// other, groups of 2 learners, 2 threads — gives every learner bit for bit what it gets
/// trained alone, one cycle at a time (where there is no other learner to wait for): weights,
/// gating, bias, streams, every cycle's metrics in order; and marks only its final boundary
/// as its last.
#[test]
fn learners_that_do_not_wait_for_each_other_train_as_cycle_by_cycle() {
    let mut arms = tiny("baseline");
    arms.schedule.arms = 2;
    let exps = [tiny("noise"), arms];
    let seeds = [3, 1, 4, 1, 5];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let mut engines: Vec<Engine> = exps.iter().map(|e| Engine::new(e.clone(), &seeds)).collect();
    engines.iter_mut().for_each(|e| e.set_group(2));
    let seen = pool.install(|| train_without_barrier(&mut engines, None));
    for (e, exp) in exps.iter().enumerate() {
        for (r, &seed) in seeds.iter().enumerate() {
            let (alone, rows) = train(exp, &[seed]);
            assert_eq!(engines[e].runs[r], alone.runs[0], "engine {e}, learner {r}");
            let got: Vec<_> = seen[&(e, r)].iter().map(|(m, _)| m.clone()).collect();
            assert_eq!(got, rows[0], "engine {e}, learner {r}: metrics");
            let lasts: Vec<bool> = seen[&(e, r)].iter().map(|(_, l)| *l).collect();
            assert_eq!(lasts.iter().filter(|&&l| l).count(), 1, "engine {e}, learner {r}: {lasts:?}");
            assert!(lasts[lasts.len() - 1]);
        }
    }
}

/// Property: a stop asked for part-way (after 4 boundaries of 5 learners × 3 cycles) leaves
/// every learner at a boundary of its own, its last one marked `last` (where a sweep
/// checkpoints it), and not every learner finished; training them on from there (their
/// states through a checkpoint's `RunState` and weights) ends bit-identical to training
/// without the stop.
#[test]
fn a_stop_leaves_each_learner_at_its_own_boundary_and_training_goes_on_from_there() {
    let exp = tiny("six-modules");
    let seeds = [7, 8, 9, 10, 11];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let (reference, rows) = train(&exp, &seeds);
    let mut engine = Engine::new(exp.clone(), &seeds);
    engine.set_group(2);
    let first = pool.install(|| train_without_barrier(std::slice::from_mut(&mut engine), Some(4)));
    assert!(!engine.finished(), "the stop came too late to leave anything to do");
    for (r, run) in engine.runs.iter().enumerate() {
        let seen = first.get(&(0, r)).map_or(&[][..], |v| &v[..]);
        assert_eq!(run.cycles_done as usize, seen.len(), "learner {r} is at the boundary it reported last");
        assert!(seen.last().is_none_or(|(_, last)| *last), "learner {r}: its last boundary is marked");
    }
    let runs: Vec<Run> = engine.runs.iter().map(|r| Run::restore(&exp, r.state(), r.learner.q.clone()).unwrap()).collect();
    let mut resumed = Engine::with_runs(exp.clone(), runs);
    let second = pool.install(|| train_without_barrier(std::slice::from_mut(&mut resumed), None));
    assert_eq!(resumed.runs, reference.runs);
    for (r, rows) in rows.iter().enumerate() {
        let got: Vec<_> = first.get(&(0, r)).into_iter().chain(second.get(&(0, r))).flatten().map(|(m, _)| m.clone()).collect();
        assert_eq!(&got, rows, "learner {r}: metrics before and after the stop");
    }
}

#[derive(Debug)]
enum Refused {
    Engine(#[allow(dead_code)] cqlarm::engine::EngineError),
    Write,
}

impl From<cqlarm::engine::EngineError> for Refused {
    fn from(e: cqlarm::engine::EngineError) -> Self {
        Refused::Engine(e)
    }
}

/// Property: when recording a boundary fails (learner 2's second cycle here, as a full disk
/// would), `engine::run_engines` returns that error, and only after every other learner has
/// reached a boundary of its own, marked `last` (where a sweep checkpoints it): no learner
/// is left inside a cycle, none begins one after the failure, and each is at the cycle it
/// reported last.
#[test]
fn a_failed_boundary_is_returned_after_every_other_learner_reaches_its_own() {
    use std::sync::atomic::AtomicBool;
    let exp = tiny("baseline");
    let seeds = [20, 21, 22, 23, 24];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let mut engine = Engine::new(exp.clone(), &seeds);
    engine.set_group(2);
    let seen = std::sync::Mutex::new(Boundaries::new());
    let result = pool.install(|| {
        cqlarm::engine::run_engines(std::slice::from_mut(&mut engine), None, &AtomicBool::new(false), |b| {
            seen.lock().unwrap().entry((b.engine, b.index)).or_default().push((b.metrics, b.last));
            if b.index == 2 && b.run.cycles_done == 2 {
                return Err(Refused::Write);
            }
            Ok(())
        })
    });
    assert!(matches!(result, Err(Refused::Write)), "{result:?}");
    let seen = seen.into_inner().unwrap();
    assert_eq!(engine.runs[2].cycles_done, 2, "the failing learner begins no cycle after its failed boundary");
    for (r, run) in engine.runs.iter().enumerate().filter(|(r, _)| *r != 2) {
        let mine = &seen[&(0, r)];
        assert_eq!(run.cycles_done as usize, mine.len(), "learner {r} is at the boundary it reported last");
        assert!(mine.last().unwrap().1, "learner {r}: its last boundary is marked, so a sweep saves it");
    }
}

/// Property: the `step` selection rule (the default) trains the learners it trained before
/// the rule became a choice — bit for bit. `tests/data/step-learners.json` holds, for three
/// presets (the paper's rules, Singh's, the monolithic architecture), the checkpoint header
/// (the Q table's CRC-32, the gating, the bias, every random stream, every cycle's metrics)
/// and the greedy success that the binary of commit 336476c wrote for a small paper-scale
/// run at that binary's paper-scale rates (α_g 0.03, α_b 0.005, given here with `--set`);
/// the current binary must write the same, columns it adds since (the arrivals) aside.
/// A change that is meant to change learning regenerates the file with its command.
#[test]
fn the_step_rule_trains_the_learners_of_before_the_rule_bit_for_bit() {
    let golden: serde_json::Value = serde_json::from_str(include_str!("../data/step-learners.json")).unwrap();
    let dir = crate::common::scratch("training", "step-golden");
    for (preset, want) in golden["learners"].as_object().unwrap() {
        let out = dir.join(preset);
        let o = crate::common::cqlarm(&[
            "train",
            "--seed",
            "7",
            "--ablation",
            preset,
            "--scale",
            "paper",
            "--trials-per-cycle",
            "300",
            "--cycles-elemental",
            "2",
            "--cycles-composite",
            "2",
            "--eval-starts",
            "20",
            "--set",
            "learner.gating_rate=0.03",
            "--set",
            "learner.bias_rate=0.005",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        crate::common::ok(&o);
        let bytes = std::fs::read(out.join("checkpoint.bin")).unwrap();
        let start = bytes.iter().position(|&b| b == b'{').unwrap();
        let end = start + bytes[start..].iter().position(|&b| b == b'\n').unwrap();
        let mut header: serde_json::Value = serde_json::from_slice(&bytes[start..end]).unwrap();
        for row in header["metrics"].as_array_mut().unwrap() {
            row.as_object_mut().unwrap().remove("arrivals");
        }
        assert!(header == want["checkpoint_header"], "{preset}: the checkpoint differs from commit 336476c's");
        let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["greedy_success"], want["greedy_success"], "{preset}");
    }
}
