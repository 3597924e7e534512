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
    /// A batch with at most this many lanes in use runs them one at a time in the width-1
    /// build ([`LaneKernel::step_some`]): as many as one lane alone takes to cost what a whole
    /// chunk of `choice` does, measured at start-up (below the chunk's width).
    pub solo: usize,
}

impl std::fmt::Display for Chosen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({}", self.choice, self.how)?;
        if !self.measured.is_empty() {
            let all: Vec<String> = self.measured.iter().map(|(c, r)| format!("{c} {:.0}M", r / 1e6)).collect();
            write!(f, ": {} substeps/s on one core", all.join(", "))?;
        }
        write!(f, "; up to {} lanes in use run alone)", self.solo)
    }
}

impl LaneKernel {
    /// The kernel for this arm; without a world there are no events but
    /// [`code::NON_FINITE`](super::code::NON_FINITE). `arm` must be validated
    /// ([`ArmParams::validate`]). It runs this machine's [`chosen`] instruction set and lane
    /// width (defined here, beside the measurement, which runs the kernel).
    pub fn new(arm: &ArmParams, world: Option<&World>) -> Self {
        let chosen = chosen();
        Self::with_choice_of(arm, world, chosen.choice).with_solo(chosen.solo)
    }
}

/// The choice every kernel and engine of this process uses: `CQLARM_SIMD` where set to a
/// choice this CPU can run, else the fastest by [`calibrate`] (made once, ≈ 20 ms). The CLI
/// refuses an invalid `CQLARM_SIMD` before any work; here it is ignored.
pub fn chosen() -> &'static Chosen {
    static CHOSEN: OnceLock<Chosen> = OnceLock::new();
    CHOSEN.get_or_init(|| match Choice::from_env() {
        Some(Ok(choice)) => Chosen { choice, how: crate::simd::CHOICE_VAR, measured: Vec::new(), solo: calibrate_solo(choice) },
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
    Chosen { choice, how: "measured", measured, solo: calibrate_solo(choice) }
}

/// How many lanes in use `choice` runs one at a time: the whole chunk's time over one lane's
/// alone in the width-1 build (best of 7 rounds, the same start states), below the chunk's width.
pub fn calibrate_solo(choice: Choice) -> usize {
    const PERIODS: usize = 8;
    let (arm, world) = (ArmParams::default(), World::default());
    let mut rng = crate::rng::stream(0x5010, &[]);
    let n = choice.lanes;
    let mut chunk = ArmBatch::new(n);
    for i in 0..n {
        let z = super::sampler::start_state(&mut rng, &arm, &world, 0).expect("the default world has free start states");
        chunk.set_state(i, z.map(|v| v as f32));
        chunk.cmd1[i] = 0.05;
        chunk.arrival_mask[i] = 0b001;
    }
    let mut one = ArmBatch::new(1);
    one.set_state(0, chunk.state(0));
    one.cmd1[0] = 0.05;
    one.arrival_mask[0] = 0b001;
    let wide = LaneKernel::with_choice_of(&arm, Some(&world), choice);
    let alone = wide.clone().with_solo(usize::MAX);
    let time = |kernel: &LaneKernel, template: &ArmBatch| {
        let mut batch = template.clone();
        let t = Instant::now();
        for _ in 0..PERIODS {
            batch.clone_from(template);
            kernel.step(&mut batch);
        }
        t.elapsed()
    };
    let (mut t_chunk, mut t_one) = (Duration::MAX, Duration::MAX);
    for _ in 0..7 {
        t_chunk = t_chunk.min(time(&wide, &chunk));
        t_one = t_one.min(time(&alone, &one));
    }
    ((t_chunk.as_secs_f64() / t_one.as_secs_f64().max(1e-12)) as usize).min(n - 1)
}
