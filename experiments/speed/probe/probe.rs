//! Where a control step's time goes, phase by phase (TSC cycles per agent step), for the
//! engine instrumented by `phases.patch`. Not part of the product: see README.md here.
//!
//!     git apply experiments/speed/probe/phases.patch
//!     cp experiments/speed/probe/probe.rs examples/
//!     cargo build --release --example probe && target/release/examples/probe 32 3000
//!     git checkout src/engine && rm examples/probe.rs

use std::sync::atomic::Ordering;

use cqlarm::engine::rollout::PROBE;
use cqlarm::engine::Engine;
use cqlarm::experiment::{Experiment, Scale};

fn main() {
    let arg = |i: usize, default: usize| std::env::args().nth(i).map(|s| s.parse().expect("a count")).unwrap_or(default);
    let (learners, periods) = (arg(1, 32), arg(2, 3000));
    let mut exp = Experiment::baseline(Scale::Paper);
    exp.schedule.trials_per_cycle = 20_000;
    let seeds: Vec<u64> = (0..learners as u64).collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut engine = pool.install(|| Engine::new(exp.clone(), &seeds));
    pool.install(|| engine.run_periods(200)).unwrap();
    for p in &PROBE {
        p.store(0, Ordering::Relaxed);
    }
    let t = std::time::Instant::now();
    let steps = pool.install(|| engine.run_periods(periods)).unwrap();
    let s = t.elapsed().as_secs_f64();
    let names = [
        "start", "choose", "command", "physics", "rules.step", "after", "end", "after: prefetch_y", "choose: prefetch_x", "after: observe",
        "after: encode", "learn: draw_module", "learn: update", "choose: draw_actions", "choose: draw_actions again (hot)",
    ];
    for (n, p) in names.iter().zip(&PROBE) {
        eprintln!("{n:>34}: {:7.0} cycles/step", p.load(Ordering::Relaxed) as f64 / steps as f64);
    }
    eprintln!("{steps} steps {s:.3} s {:.0} steps/s", steps as f64 / s);
}
