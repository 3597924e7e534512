//! Q-value evaluation of a batch of states — every module (3), joint and action — on the
//! GPU (wgpu, `kernels/q_values.wgsl`, readback included) against the CPU SIMD path
//! (`cmac::q_values_batch`, one thread), at batches of 1e3 … 1e6 states. States per second.
//! Needs `--features gpu` and an adapter (here: Mesa's llvmpipe/lavapipe, a CPU).
//!
//!     cargo bench --features gpu --bench gpu_q

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

use cqlarm::arm::World;
use cqlarm::cmac::{q_values_batch, Encoder, QTable};
use cqlarm::gpu::GpuQ;
use cqlarm::rng::{stream, uniform};

fn gpu_q(c: &mut Criterion) {
    let w = World::default();
    let encoder = Encoder::new(w.theta1_range, w.theta2_range).lanes();
    let table = QTable::random(3, 0.1, &mut stream(3, &[]));
    let mut gpu = match GpuQ::new(&encoder, &table) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("gpu_q: skipped: {e}");
            return;
        }
    };
    eprintln!("gpu_q: adapter {}", gpu.adapter());
    let mut rng = stream(4, &[]);
    let all: Vec<[f32; 4]> = (0..1_000_000)
        .map(|_| {
            [
                0.8 + 4.7 * uniform(&mut rng),
                -8.0 + 16.0 * uniform(&mut rng),
                -2.3 + 4.6 * uniform(&mut rng),
                -8.0 + 16.0 * uniform(&mut rng),
            ]
            .map(|v| v as f32)
        })
        .collect();
    let sizes: Vec<usize> = std::env::var("CQLARM_GPU_Q_SIZES")
        .map(|s| s.split(',').map(|v| v.parse().unwrap()).collect())
        .unwrap_or(vec![1_000, 10_000, 100_000, 1_000_000]);
    let mut group = c.benchmark_group("gpu_q_3_modules");
    for &n in &sizes {
        let states = &all[..n];
        group.throughput(Throughput::Elements(n as u64));
        group
            .bench_function(BenchmarkId::new("cpu_simd", n), |b| b.iter(|| black_box(q_values_batch(&encoder, &table, black_box(states)))));
        group.bench_function(BenchmarkId::new("gpu", n), |b| b.iter(|| black_box(gpu.q_values(black_box(states)).unwrap())));
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(3));
    targets = gpu_q
}
criterion_main!(benches);
