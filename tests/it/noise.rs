//! Sensor noise (SPEC §1.5): the observation is the true state plus N(0, σ_N²) on each of the
//! four components, independently; training and greedy evaluation both see it.

use cqlarm::engine::eval::greedy_success;
use cqlarm::engine::{observe, Engine};
use cqlarm::experiment::{Experiment, Scale};
use cqlarm::rng::stream;

/// Property: over 200,000 observations of a fixed state with σ_N = 0.125, each component's
/// noise has mean 0 (|mean| < 4 standard errors = 0.0011), variance σ_N² (within 1.5 %: its
/// standard error is 0.32 %), and no correlation between components (|r| < 0.01, 4.5 standard
/// errors); with σ_N = 0 the observation is the state itself.
#[test]
fn observations_are_the_state_plus_independent_gaussian_noise() {
    let z = [2.5f32, -1.25, 0.75, 3.0];
    let sigma = 0.125f32;
    let n = 200_000;
    let mut rng = stream(5, &[]);
    let e: Vec<[f64; 4]> = (0..n).map(|_| std::array::from_fn(|d| (observe(z, sigma, &mut rng)[d] - z[d]) as f64)).collect();
    for d in 0..4 {
        let mean = e.iter().map(|x| x[d]).sum::<f64>() / n as f64;
        let var = e.iter().map(|x| (x[d] - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!(mean.abs() < 4.0 * sigma as f64 / (n as f64).sqrt(), "component {d}: mean {mean}");
        assert!((var / (sigma as f64).powi(2) - 1.0).abs() < 0.015, "component {d}: variance {var}");
        for d2 in d + 1..4 {
            let cov = e.iter().map(|x| x[d] * x[d2]).sum::<f64>() / n as f64;
            let r = cov / (sigma as f64).powi(2);
            assert!(r.abs() < 0.01, "components {d} and {d2}: correlation {r}");
        }
    }
    assert_eq!(observe(z, 0.0, &mut rng), z);
}

/// Property: noise reaches both paths — a learner trained for a cycle with σ_N = 0.125 differs
/// from the same seed without it, and greedy evaluation of one learner gives other success
/// rates with the noise than without (on 300 starts per task). (With the noise not added,
/// both would be equal.)
#[test]
fn training_and_greedy_evaluation_both_see_the_noise() {
    let mut exp = Experiment::baseline(Scale::Quick);
    exp.schedule.trials_per_cycle = 300;
    exp.schedule.cycles_elemental = 12;
    exp.schedule.cycles_composite = 0;
    exp.eval_starts = 300;
    let mut noisy = exp.clone();
    noisy.learner.sensor_noise = 0.125;
    let train = |e: &Experiment| {
        let mut engine = Engine::new(e.clone(), &[8]);
        let first = engine.run_cycle().unwrap();
        while !engine.finished() {
            engine.run_cycle().unwrap();
        }
        (first[0].1.clone(), engine.runs.remove(0))
    };
    let (clean_cycle, clean) = train(&exp);
    let (noisy_cycle, _) = train(&noisy);
    assert_ne!(clean_cycle, noisy_cycle, "one cycle of training with noise equals one without");
    let without = greedy_success(&exp, &clean.learner).unwrap();
    let with = greedy_success(&noisy, &clean.learner).unwrap();
    assert_ne!(without, with, "greedy success is the same with and without noise: {without:?}");
}
