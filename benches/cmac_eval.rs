//! CMAC evaluation: the Q-values of all modules, joints and actions for a batch of states —
//! coding the state into its K active cells, then summing each CMAC's K active weights —
//! the scalar reference (f64 coding, one action at a time) against the SIMD path (f32 lane
//! coding, 16-float cells added as two 8-lane vectors). States per second, 3 and 6 modules.
//!
//!     cargo bench --bench cmac_eval

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

use cqlarm::cmac::{Encoder, QTable};
use cqlarm::rng::{stream, uniform};
use cqlarm::simd::{F32s, W};

const STATES: usize = 4096;

fn cmac_eval(c: &mut Criterion) {
    let world = cqlarm::arm::World::default();
    let encoder = Encoder::new(world.theta1_range, world.theta2_range);
    let lanes = encoder.lanes();
    let mut rng = stream(8, &[]);
    let states: Vec<[f32; 4]> = (0..STATES)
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
    for modules in [3usize, 6] {
        let table = QTable::random(modules, 0.01, &mut rng);
        let mut group = c.benchmark_group(format!("cmac_eval_{modules}_modules"));
        group.throughput(Throughput::Elements(STATES as u64));
        group.bench_function(BenchmarkId::from_parameter("scalar"), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for x in &states {
                    let cells = encoder.cells(&x.map(f64::from));
                    for m in 0..modules {
                        for j in 0..2 {
                            acc += table.q_all_scalar(m, j, &cells)[5];
                        }
                    }
                }
                black_box(acc)
            })
        });
        group.bench_function(BenchmarkId::from_parameter("simd"), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for chunk in states.chunks_exact(W) {
                    let x: [F32s; 4] = std::array::from_fn(|d| F32s(std::array::from_fn(|i| chunk[i][d])));
                    let cells = lanes.cells(x);
                    for i in 0..W {
                        let c = [cells[0][i], cells[1][i], cells[2][i], cells[3][i]];
                        for m in 0..modules {
                            for j in 0..2 {
                                acc += table.q_all(m, j, &c)[5];
                            }
                        }
                    }
                }
                black_box(acc)
            })
        });
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = cmac_eval
}
criterion_main!(benches);
