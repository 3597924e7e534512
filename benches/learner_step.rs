//! Agent steps per second of the lockstep engine against the single-learner path of
//! `cqlarm train` (an engine of one learner, one arm), at 1, 8, 32 and 128 learners on 1 and
//! 2 threads. Every measured period is one agent step for every learner (the cycles are
//! long enough that no learner runs out of trials), paper-scale parameters, baseline.
//!
//!     cargo bench --bench learner_step

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

use cqlarm::engine::Engine;
use cqlarm::experiment::{Experiment, Scale};

const PERIODS: usize = 50;

fn learner_step(c: &mut Criterion) {
    let mut exp = Experiment::baseline(Scale::Paper);
    exp.schedule.trials_per_cycle = 200_000;
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let mut group = c.benchmark_group(format!("engine_threads_{threads}"));
        for learners in [1usize, 8, 32, 128] {
            let seeds: Vec<u64> = (0..learners as u64).collect();
            // Built inside the pool: the engine sizes its groups for the pool's threads.
            let mut engine = pool.install(|| Engine::new(exp.clone(), &seeds));
            // Past the first periods' start-up (trial starts, first cache misses).
            pool.install(|| engine.run_periods(200)).unwrap();
            group.throughput(Throughput::Elements((learners * PERIODS) as u64));
            group.bench_function(BenchmarkId::from_parameter(learners), |b| {
                b.iter(|| {
                    let steps = pool.install(|| engine.run_periods(PERIODS)).unwrap();
                    assert_eq!(steps, (learners * PERIODS) as u64, "every learner takes a step each period");
                })
            });
        }
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(3));
    targets = learner_step
}
criterion_main!(benches);
