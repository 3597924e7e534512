//! The instruction set and lane width every hot loop of this process runs (the physics
//! kernel, the CMAC coding, a group's learning), and how it was chosen: `CQLARM_SIMD` where
//! set, else a ≈ 20 ms measurement of the physics kernel at start-up. Every choice gives the
//! same bits (`docs/design.md`); only the speed differs, and the best differs by CPU.

use std::sync::OnceLock;
use std::time::{Duration, Instant};

use super::lanes::{ArmBatch, LaneKernel};
use super::{ArmParams, World};
use crate::simd::Choice;

/// This machine's instruction set and lane width for the hot loops, and how they were chosen.
#[derive(Clone, Debug)]
pub struct Chosen {
    pub choice: Choice,
    /// `measured`, or the variable that set it (`CQLARM_SIMD`).
    pub how: &'static str,
    /// Substeps per second of every candidate in the measurement (empty when set).
    pub measured: Vec<(Choice, f64)>,
}

impl std::fmt::Display for Chosen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({}", self.choice, self.how)?;
        if !self.measured.is_empty() {
            let all: Vec<String> = self.measured.iter().map(|(c, r)| format!("{c} {:.0}M", r / 1e6)).collect();
            write!(f, ": {} substeps/s on one core", all.join(", "))?;
        }
        write!(f, ")")
    }
}

/// The choice every kernel and engine of this process uses: `CQLARM_SIMD` where set to a
/// choice this CPU can run, else the fastest by [`calibrate`] (made once, ≈ 20 ms). The CLI
/// refuses an invalid `CQLARM_SIMD` before any work; here it is ignored.
pub fn chosen() -> &'static Chosen {
    static CHOSEN: OnceLock<Chosen> = OnceLock::new();
    CHOSEN.get_or_init(|| match Choice::from_env() {
        Some(Ok(choice)) => Chosen { choice, how: crate::simd::CHOICE_VAR, measured: Vec::new() },
        _ => calibrate(),
    })
}

/// Times a period of 64 arms (the default arm and world, start states of the first
/// destination) on one thread with every choice this CPU can run, round-robin, and picks
/// the fastest by its best of 7 rounds. The physics kernel is the measure: the learner's
/// code follows the same instruction set, and its cost changes little with the lane width.
pub fn calibrate() -> Chosen {
    const ARMS: usize = 64;
    const PERIODS: usize = 4;
    let (arm, world) = (ArmParams::default(), World::default());
    let mut rng = crate::rng::stream(0xCA11B, &[]);
    let mut template = ArmBatch::new(ARMS);
    for i in 0..ARMS {
        let z = super::sampler::start_state(&mut rng, &arm, &world, 0).expect("the default world has free start states");
        template.set_state(i, z.map(|v| v as f32));
        template.cmd1[i] = if i % 2 == 0 { 0.05 } else { -0.05 };
        template.arrival_mask[i] = 0b111;
    }
    let candidates = Choice::available();
    let kernels: Vec<LaneKernel> = candidates.iter().map(|&c| LaneKernel::with_choice_of(&arm, Some(&world), c)).collect();
    let mut best = vec![Duration::MAX; kernels.len()];
    let mut batch = template.clone();
    for _ in 0..7 {
        for (k, kernel) in kernels.iter().enumerate() {
            let t = Instant::now();
            for _ in 0..PERIODS {
                batch.clone_from(&template);
                kernel.step(&mut batch);
            }
            best[k] = best[k].min(t.elapsed());
        }
    }
    let substeps = (ARMS * PERIODS) as f64 * arm.substeps() as f64;
    let measured: Vec<(Choice, f64)> = candidates.iter().zip(&best).map(|(&c, t)| (c, substeps / t.as_secs_f64().max(1e-9))).collect();
    let choice = measured.iter().max_by(|a, b| a.1.total_cmp(&b.1)).expect("Generic is always a candidate").0;
    Chosen { choice, how: "measured", measured }
}
