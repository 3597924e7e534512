use cqlarm::engine::Engine;
use cqlarm::experiment::{Ablation, Experiment, Scale};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut exp = Experiment::new(Ablation::Noise, Scale::Paper);
    exp.schedule.trials_per_cycle = 5000; exp.schedule.cycles_elemental = args[1].parse().unwrap(); exp.schedule.cycles_composite = 0;
    for kv in &args[2..] { let (k, v) = kv.split_once('=').unwrap(); exp.set(k, v).unwrap(); }
    let mut e = Engine::new(exp, &[0, 5]);
    while !e.finished() {
        let m = e.run_cycle();
        let w = e.runs[0].learner.q.to_bytes();
        let ws: Vec<f32> = w.chunks_exact(4).map(|b| f32::from_le_bytes([b[0],b[1],b[2],b[3]])).collect();
        let max = ws.iter().fold(0f32, |a, &b| a.max(b));
        let min = ws.iter().fold(0f32, |a, &b| a.min(b));
        let nan = ws.iter().filter(|v| !v.is_finite()).count();
        let (_, c) = &m[0];
        if c.cycle % 5 == 0 || nan > 0 { println!("cycle {} succ {} coll {} to {} steps {:.1} wmax {max:.3} wmin {min:.3} nonfinite {nan}", c.cycle, c.successes, c.collisions, c.timeouts, c.steps as f64 / c.trials as f64); }
        if nan > 0 { break; }
    }
}
