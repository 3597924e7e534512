//! The batched environment of the Python face (`cqlarm::env`): one `VecEnv::step` of random
//! actions (16 sets, cycled) under NEXT_STEP autoreset, the paper's six tasks drawn at every
//! reset, at 1, 1,024 and 16,384 envs on 1 and 2 threads, beside `arm_step`'s kernel alone.
//! Throughput is in RK4 substeps (25 per env step), as arm_step's; the Python loop over the
//! same step is experiments/peers/bench_cqlarm.py.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

use cqlarm::env::{Autoreset, Buffers, TaskChoice, VecEnv};
use cqlarm::experiment::{Experiment, Scale};
use cqlarm::rng::stream;
use rand_core::Rng;

fn env_step(c: &mut Criterion) {
    let exp = Experiment::baseline(Scale::Paper);
    let substeps = exp.arm.substeps() as u64;
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let mut group = c.benchmark_group(format!("env_step/threads_{threads}"));
        for size in [1usize, 1024, 16384] {
            // The paper's six tasks, drawn at every reset (as bench_cqlarm.py's Python loop).
            let six = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
            let mut env = VecEnv::new(&exp, size, TaskChoice::sampled(&six).unwrap(), Autoreset::NextStep, threads).unwrap();
            let mut out = Buffers::new(size);
            env.reset(Some(&(0..size as u64).collect::<Vec<_>>()), None, out.out()).unwrap();
            let mut rng = stream(7, &[]);
            let actions: Vec<Vec<i64>> = (0..16).map(|_| (0..2 * size).map(|_| (rng.next_u64() % 11) as i64).collect()).collect();
            let mut k = 0;
            group.throughput(Throughput::Elements(substeps * size as u64));
            group.bench_function(BenchmarkId::from_parameter(size), |b| {
                pool.install(|| {
                    b.iter(|| {
                        k += 1;
                        env.step(black_box(&actions[k % actions.len()]), out.out()).unwrap();
                    })
                })
            });
        }
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = env_step
}
criterion_main!(benches);
