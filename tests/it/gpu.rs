//! The GPU path (feature `gpu`) against the CPU: Q-values of random states (clamped edges
//! included) and random weights for 3 and 6 modules, the output poisoned with NaN before
//! every run so that an unwritten element fails; incremental weight updates; the error
//! without an adapter. Runs on whatever adapter wgpu finds (in CI: Mesa's lavapipe); where
//! there is none it says so and passes, unless CQLARM_REQUIRE_GPU=1 (as .ci/run sets).
#![cfg(feature = "gpu")]

use cqlarm::arm::World;
use cqlarm::cmac::{q_values_batch as cpu_q_values, Encoder, QTable};
use cqlarm::gpu::{GpuError, GpuQ, OUT_STRIDE};
use cqlarm::rng::{stream, uniform};

fn open(table: &QTable) -> Option<GpuQ> {
    let w = World::default();
    match GpuQ::new(&Encoder::new(w.theta1_range, w.theta2_range).lanes(), table) {
        Ok(g) => Some(g),
        Err(e) if std::env::var("CQLARM_REQUIRE_GPU").as_deref() != Ok("1") => {
            eprintln!("SKIPPED: no GPU adapter ({e}); set CQLARM_REQUIRE_GPU=1 to fail instead (CI does)");
            None
        }
        Err(e) => panic!("CQLARM_REQUIRE_GPU=1 but {e}"),
    }
}

/// Random states over and beyond the coded ranges: positions 1 rad past the joint limits,
/// speeds past ±10 rad/s (clamped), and exact edges.
fn states(n: usize, seed: u64) -> Vec<[f32; 4]> {
    let mut rng = stream(seed, &[]);
    let mut out: Vec<[f32; 4]> = (0..n)
        .map(|_| {
            [
                -0.3 + 6.9 * uniform(&mut rng),
                -14.0 + 28.0 * uniform(&mut rng),
                -3.4 + 6.8 * uniform(&mut rng),
                -14.0 + 28.0 * uniform(&mut rng),
            ]
            .map(|v| v as f32)
        })
        .collect();
    // Exact edges: the joint limits (π/4, 7π/4; ±3π/4) and the velocity clamp.
    use std::f32::consts::FRAC_PI_4;
    out.extend([
        [FRAC_PI_4, 10.0, -3.0 * FRAC_PI_4, -10.0],
        [7.0 * FRAC_PI_4, -10.0, 3.0 * FRAC_PI_4, 10.0],
        [100.0, 1e6, -100.0, -1e6],
        [0.0; 4],
    ]);
    out
}

/// The contract (SPEC §8): every value within 1e-5 relative of the CPU's. On a software
/// adapter (Mesa's llvmpipe / lavapipe, wgpu's device type `Cpu`), which runs the kernel's
/// f32 additions in the order written, the values are the CPU's bit for bit, and that is
/// asserted too; a hardware GPU may reorder or fuse them.
fn assert_agree(gpu: &[f32], cpu: &[f32], adapter: &str, what: &str) {
    assert_eq!(gpu.len(), cpu.len());
    let software = adapter.contains("Cpu");
    let mut worst = 0.0f64;
    for (i, (&g, &c)) in gpu.iter().zip(cpu).enumerate() {
        assert!(g.is_finite(), "{what}: element {i} not written (poison survived) or not finite: {g}");
        let rel = (g as f64 - c as f64).abs() / (c.abs() as f64).max(1e-3);
        worst = worst.max(rel);
        assert!(rel <= 1e-5, "{what}: element {i}: GPU {g} vs CPU {c}");
        assert!(
            !software || g.to_bits() == c.to_bits(),
            "{what} on the software adapter {adapter}: element {i}: GPU {g:e} vs CPU {c:e}, not bit for bit"
        );
    }
    eprintln!(
        "{what} on {adapter}: {} values, worst relative difference {worst:e}{}",
        gpu.len(),
        if software { ", every one bit for bit" } else { "" }
    );
}

#[test]
fn gpu_q_values_agree_with_the_cpu_for_3_and_6_modules() {
    let w = World::default();
    let encoder = Encoder::new(w.theta1_range, w.theta2_range).lanes();
    for modules in [3, 6] {
        let mut table = QTable::random(modules, 0.5, &mut stream(modules as u64, &[]));
        let Some(mut gpu) = open(&table) else { return };
        gpu.poison = true;
        eprintln!("adapter: {}", gpu.adapter());
        let xs = states(20_000, 40 + modules as u64);
        let cpu = cpu_q_values(&encoder, &table, &xs);
        assert_agree(&gpu.q_values(&xs).unwrap(), &cpu, gpu.adapter(), &format!("{modules} modules"));
        // The padding of every (state, module, joint) is zero.
        assert!(cpu.chunks(OUT_STRIDE).all(|c| c[11..].iter().all(|&v| v == 0.0)));
        // Learning changes some cells; uploading just those keeps the two in step.
        let cells = {
            let mut c = [0u32; 4];
            encoder.cells_batch(&xs[..1], std::slice::from_mut(&mut c));
            c
        };
        table.learn(modules - 1, 1, &cells, 7, 1.0, 3.0);
        // Before the upload the GPU still holds the old weights: the two disagree.
        let stale = gpu.q_values(&xs[..1]).unwrap();
        assert_ne!(stale, cpu_q_values(&encoder, &table, &xs[..1]), "the learning step changed the first state's Q-values");
        // Upload only the K = 4 cells the step touched, each as its own one-cell range
        // (layout [module][joint][tiling][cell]): the GPU then agrees everywhere.
        for (k, &c) in cells.iter().enumerate() {
            let i = (((modules - 1) * 2 + 1) * 4 + k) * cqlarm::cmac::CELLS + c as usize;
            gpu.update(&table, i..i + 1);
        }
        assert_agree(
            &gpu.q_values(&xs[..500]).unwrap(),
            &cpu_q_values(&encoder, &table, &xs[..500]),
            gpu.adapter(),
            "after a partial upload",
        );
    }
}

#[test]
fn a_batch_larger_than_one_dispatch_is_split_and_complete() {
    let table = QTable::random(6, 0.5, &mut stream(9, &[]));
    let Some(mut gpu) = open(&table) else { return };
    gpu.poison = true;
    let w = World::default();
    let encoder = Encoder::new(w.theta1_range, w.theta2_range).lanes();
    // 6 modules × 2 joints × 64 bytes = 768 bytes per state: 100,000 states need two dispatches.
    let xs = states(100_000, 77);
    assert_agree(&gpu.q_values(&xs).unwrap(), &cpu_q_values(&encoder, &table, &xs), gpu.adapter(), "100k states");
}

#[test]
fn without_a_matching_adapter_the_error_is_one_line_naming_those_tried() {
    let table = QTable::zeros(1);
    let w = World::default();
    let encoder = Encoder::new(w.theta1_range, w.theta2_range).lanes();
    let err = GpuQ::with_adapter(&encoder, &table, Some("no-such-adapter-xyz")).err().expect("no adapter matches");
    assert!(matches!(err, GpuError::NoAdapter { .. }));
    let text = err.to_string();
    assert!(!text.contains('\n') && text.contains("no-such-adapter-xyz") && text.contains("tried"), "{text}");
}

#[test]
fn eval_and_sweep_give_the_same_numbers_on_cpu_and_gpu() {
    let table = QTable::zeros(1);
    if open(&table).is_none() {
        return;
    }
    let cqlarm = |args: &[&str]| std::process::Command::new(env!("CARGO_BIN_EXE_cqlarm")).args(args).output().unwrap();
    let dir = crate::common::scratch("gpu", "backends");
    let tiny = [
        "--scale",
        "quick",
        "--trials-per-cycle",
        "100",
        "--cycles-elemental",
        "3",
        "--cycles-composite",
        "1",
        "--eval-starts",
        "60",
        "--quiet",
    ];
    let mut results = Vec::new();
    for backend in ["cpu", "gpu"] {
        let out = dir.join(backend);
        let mut args = vec![
            "sweep",
            "--seeds",
            "2",
            "--ablation",
            "baseline",
            "--ablation",
            "six-modules",
            "--backend",
            backend,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(&tiny);
        let o = cqlarm(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let summary: Vec<String> =
            std::fs::read_to_string(out.join("summary.csv")).unwrap().lines().map(|l| l.rsplit_once(',').unwrap().0.to_string()).collect();
        let e = cqlarm(&["eval", out.join("six-modules/seed-1").to_str().unwrap(), "--backend", backend]);
        assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
        let eval: serde_json::Value = serde_json::from_slice(&e.stdout).unwrap();
        results.push((summary, eval["greedy_success"].clone()));
    }
    assert_eq!(results[0], results[1]);
}
