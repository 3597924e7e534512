//! RK4 substeps per second: the scalar f64 reference (one arm, one thread) and the batched
//! f32 lane kernel at B = 1, 64, 1024, 16384 arms on 1 and 2 threads, collision checks on
//! (the default world: joint ranges, two circles, arrival at all three destinations).
//!
//! Every measured period is a full 25 substeps for every arm: the batch is reset before
//! each period to start states that have no event within one period.
//!
//!     cargo bench --bench arm_step

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

use cqlarm::arm::choice::chosen;
use cqlarm::arm::lanes::{ArmBatch, LaneKernel};
use cqlarm::arm::{reference, sampler, ArmParams, World};
use cqlarm::rng::{stream, uniform};
use cqlarm::simd::Choice;

const ACTIONS: [f64; 5] = [-0.1, -0.05, 0.0, 0.05, 0.1];

/// `n` (state, command) pairs whose period has no event.
fn event_free(n: usize, arm: &ArmParams, world: &World) -> Vec<([f64; 4], [f64; 2])> {
    let mut rng = stream(2024, &[]);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let z = sampler::start_state(&mut rng, arm, world, 0).unwrap();
        let cmd = [ACTIONS[(uniform(&mut rng) * 5.0) as usize], ACTIONS[(uniform(&mut rng) * 5.0) as usize]];
        if reference::control_period(arm, Some(world), &z, cmd, 0b111).event.is_none() {
            out.push((z, cmd));
        }
    }
    out
}

fn arm_step(c: &mut Criterion) {
    let arm = ArmParams::default();
    let world = World::default();
    let substeps = arm.substeps() as u64;

    let mut group = c.benchmark_group("reference_f64");
    let cases = event_free(256, &arm, &world);
    group.throughput(Throughput::Elements(substeps));
    group.bench_function("one_arm", |b| {
        let mut k = 0;
        b.iter(|| {
            let (z, cmd) = &cases[k % cases.len()];
            k += 1;
            black_box(reference::control_period(&arm, Some(&world), black_box(z), *cmd, 0b111))
        })
    });
    group.finish();

    // The machine's chosen instruction set and lane width; every one it can run with
    // CQLARM_BENCH_ALL_ISAS=1 (groups lanes_f32_<choice>).
    // A lone arm (issue 29): the width-1 build against the chosen chunk with one lane in use,
    // and the f64 reference above, side by side in one run.
    let mut group = c.benchmark_group("lone_arm");
    group.throughput(Throughput::Elements(substeps));
    for (name, solo) in [("width_1", usize::MAX), ("chunk", 0)] {
        let kernel = LaneKernel::new(&arm, Some(&world)).with_solo(solo);
        let mut batch = ArmBatch::new(1);
        group.bench_function(name, |b| {
            let mut k = 0;
            b.iter(|| {
                let (z, cmd) = &cases[k % cases.len()];
                k += 1;
                batch.set_state(0, z.map(|v| v as f32));
                batch.cmd1[0] = cmd[0] as f32;
                batch.cmd2[0] = cmd[1] as f32;
                batch.arrival_mask[0] = 0b111;
                kernel.step(black_box(&mut batch));
            })
        });
    }
    group.finish();

    let all = std::env::var("CQLARM_BENCH_ALL_ISAS").is_ok();
    eprintln!("chosen: {}", chosen());
    for choice in Choice::available().into_iter().filter(|&c| all || c == chosen().choice) {
        let kernel = LaneKernel::new(&arm, Some(&world)).with_choice(choice);
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let name = if all { format!("lanes_f32_{choice}/threads_{threads}") } else { format!("lanes_f32/threads_{threads}") };
            let mut group = c.benchmark_group(name);
            for size in [1usize, 64, 1024, 16384] {
                let cases = event_free(size, &arm, &world);
                let mut template = ArmBatch::new(size);
                for (i, (z, cmd)) in cases.iter().enumerate() {
                    template.set_state(i, z.map(|v| v as f32));
                    template.cmd1[i] = cmd[0] as f32;
                    template.cmd2[i] = cmd[1] as f32;
                    template.arrival_mask[i] = 0b111;
                }
                let mut batch = template.clone();
                group.throughput(Throughput::Elements(substeps * size as u64));
                group.bench_function(BenchmarkId::from_parameter(size), |b| {
                    pool.install(|| {
                        b.iter(|| {
                            batch.th1.copy_from_slice(&template.th1);
                            batch.thd1.copy_from_slice(&template.thd1);
                            batch.th2.copy_from_slice(&template.th2);
                            batch.thd2.copy_from_slice(&template.thd2);
                            kernel.step_par(black_box(&mut batch));
                        })
                    })
                });
                assert!(batch.event.iter().all(|&e| e == 0), "a benchmark period had an event");
            }
            group.finish();
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = arm_step
}
criterion_main!(benches);
