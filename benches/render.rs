//! Rendering: one 256 × 256 frame of the arm in the paper's world (the scene copied, a
//! 60-point trail, both links, the joints and two lines of text), and the same frame
//! expanded to RGB (what `render_mode="rgb_array"` returns). Frames per second on one core.
//!
//!     cargo bench --bench render

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use cqlarm::arm::{ArmParams, World};
use cqlarm::render::{Painter, Style, TrailPoint, View};

fn render(c: &mut Criterion) {
    let painter = Painter::new(&ArmParams::default(), &World::default(), Style::default()).unwrap();
    let trail: Vec<TrailPoint> = (0..60).map(|k| ([-0.5 + 0.01 * k as f64, 0.2 + 0.004 * k as f64], Some(k / 20))).collect();
    let lines = vec!["C3  stage 2/3".to_string(), "Q-module 1".to_string()];
    let footer = vec!["baseline seed 0 cycle 300, start 0".to_string()];
    let mut frame = painter.blank();
    let mut rgb = vec![0u8; frame.pixels.len() * 3];
    let mut group = c.benchmark_group("render_256");
    group.throughput(Throughput::Elements(1));
    let mut k = 0u32;
    group.bench_function("frame", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let view = View {
                state: [2.0 + 0.001 * (k % 100) as f32, 0.0, 0.7, 0.0],
                target: Some(1),
                module: Some(0),
                trail: &trail,
                lines: &lines,
                footer: &footer,
            };
            painter.draw(black_box(&view), &mut frame);
            black_box(&frame);
        })
    });
    group.bench_function("frame_rgb", |b| {
        b.iter(|| {
            let view =
                View { state: [2.0, 0.0, 0.7, 0.0], target: Some(1), module: Some(0), trail: &trail, lines: &lines, footer: &footer };
            painter.draw(black_box(&view), &mut frame);
            frame.write_rgb(&mut rgb);
            black_box(&rgb);
        })
    });
    group.finish();
}

criterion_group!(benches, render);
criterion_main!(benches);
