//! Divergence probe for the noise ablation: trains two learners (seeds 0 and 5) at the paper's
//! trials per cycle for N elemental cycles and prints, every 5 cycles, learner 0's outcomes
//! and its largest and smallest Q weight (and stops once a weight is not finite).
//!
//!     cargo run --release --example noise_probe -- 80 [KEY=VALUE ...]     # e.g. learner.alpha_q=0.028
use cqlarm::engine::Engine;
use cqlarm::experiment::{Experiment, Scale};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut exp = Experiment::preset("noise", Scale::Paper).unwrap();
    exp.schedule.cycles_elemental = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(80);
    exp.schedule.cycles_composite = 0;
    for kv in &args[2..] {
        let (k, v) = kv.split_once('=').expect("KEY=VALUE");
        exp.set(k, v).unwrap();
    }
    let mut e = Engine::new(exp, &[0, 5]);
    while !e.finished() {
        let m = e.run_cycle().unwrap();
        let w = e.runs[0].learner.q.to_bytes();
        let ws: Vec<f32> = w.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
        let max = ws.iter().fold(0f32, |a, &b| a.max(b));
        let min = ws.iter().fold(0f32, |a, &b| a.min(b));
        let nonfinite = ws.iter().filter(|v| !v.is_finite()).count();
        let c = &m[0].1;
        if c.cycle.is_multiple_of(5) || nonfinite > 0 {
            println!(
                "cycle {} succ {} coll {} to {} steps {:.1} wmax {max:.3} wmin {min:.3} nonfinite {nonfinite}",
                c.cycle,
                c.successes,
                c.collisions,
                c.timeouts,
                c.steps as f64 / c.trials as f64
            );
        }
        if nonfinite > 0 {
            break;
        }
    }
}
