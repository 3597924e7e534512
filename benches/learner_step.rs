//! Agent steps per second of the lockstep engine against the single-learner path of
//! `cqlarm train` (an engine of one learner, one arm), at 1, 8, 32 and 128 learners on 1 and
//! 2 threads. Every measured period is one agent step for every learner (the cycles are
//! long enough that no learner runs out of trials), paper-scale parameters, baseline.
//!
//! Three groups:
//! - `engine_threads_T`: phase 1 (elemental tasks, every part learning) from the random
//!   initial tables at β_start = 20, as at the start of training;
//! - `engine_phase2_threads_T`: phase 2 (all six tasks, the schedule's elemental cycles set
//!   to none; Q frozen, gating and bias learning at arrivals only), from the same tables,
//!   whose arms arrive more rarely than a trained learner's;
//! - `engine_spread_threads_T`: phase 1 at β = 200 with initial weights of ±0.25 (Q-values
//!   within ±1), a stand-in for a trained learner's spread of action values: most of its
//!   Boltzmann exponents β (q_a − max) are below −87, where exp is 0 in f32.
//!
//! Every group, or the 32-learner, 2-thread size of each:
//!
//! ```text
//! cargo bench --bench learner_step
//! cargo bench --bench learner_step -- 'threads_2/32$'
//! ```

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

use cqlarm::engine::Engine;
use cqlarm::experiment::{Experiment, Scale};

const PERIODS: usize = 50;

fn learner_step(c: &mut Criterion) {
    for name in ["engine", "engine_phase2", "engine_spread"] {
        let mut exp = Experiment::baseline(Scale::Paper);
        exp.schedule.trials_per_cycle = 200_000;
        match name {
            "engine_phase2" => exp.schedule.cycles_elemental = 0,
            "engine_spread" => {
                exp.learner.beta_start = 200.0;
                exp.learner.beta_end = 200.0;
                exp.learner.init_weight = 0.25;
            }
            _ => {}
        }
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut group = c.benchmark_group(format!("{name}_threads_{threads}"));
            for learners in [1usize, 8, 32, 128] {
                // Built on the first call, so that a filtered-out size builds nothing; inside
                // the pool, as the engine sizes its groups for the pool's threads.
                let mut engine: Option<Engine> = None;
                group.throughput(Throughput::Elements((learners * PERIODS) as u64));
                group.bench_function(BenchmarkId::from_parameter(learners), |b| {
                    let engine = engine.get_or_insert_with(|| {
                        let seeds: Vec<u64> = (0..learners as u64).collect();
                        let mut engine = pool.install(|| Engine::new(exp.clone(), &seeds));
                        // Past the first periods' start-up (trial starts, first cache misses).
                        pool.install(|| engine.run_periods(200)).unwrap();
                        engine
                    });
                    b.iter(|| {
                        let steps = pool.install(|| engine.run_periods(PERIODS)).unwrap();
                        assert_eq!(steps, (learners * PERIODS) as u64, "every learner takes a step each period");
                    })
                });
            }
            group.finish();
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(3));
    targets = learner_step
}
criterion_main!(benches);
