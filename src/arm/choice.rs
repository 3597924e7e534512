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
    /// What a group of at most 8 arms runs instead of a 16-lane `choice`: the same instruction
    /// set at 8 lanes, with its own `solo`. Set only where `choice` was measured and its 8-lane
    /// build at more than half its rate, since 8 arms in a 16-lane chunk pay for 16 (a
    /// 16-learner sweep on 2 threads has groups of 8); `CQLARM_SIMD` is taken as it is.
    pub narrow: Option<(Choice, usize)>,
}

impl Chosen {
    /// The choice and `solo` that a group of `arms` arms runs: [`Chosen::narrow`] where it
    /// fits in it, else `choice`. Every choice trains the same bits; only the speed differs.
    pub fn for_arms(&self, arms: usize) -> (Choice, usize) {
        match self.narrow {
            Some((narrow, solo)) if arms <= narrow.lanes => (narrow, solo),
            _ => (self.choice, self.solo),
        }
    }

    /// [`Chosen::narrow`] for a measured `choice`: its 8-lane twin where that ran at more than
    /// half its rate.
    fn narrowed(choice: Choice, measured: &[(Choice, f64)]) -> Option<(Choice, usize)> {
        let rate = |c: Choice| measured.iter().find(|(m, _)| *m == c).map(|m| m.1);
        let narrow = Choice { isa: choice.isa, lanes: crate::simd::LANE_WIDTHS[0] };
        (narrow.lanes < choice.lanes && rate(narrow)? > rate(choice)? / 2.0).then(|| (narrow, calibrate_solo(narrow)))
    }
}

impl std::fmt::Display for Chosen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({}", self.choice, self.how)?;
        if !self.measured.is_empty() {
            let all: Vec<String> = self.measured.iter().map(|(c, r)| format!("{c} {:.0}M", r / 1e6)).collect();
            write!(f, ": {} substeps/s on one core", all.join(", "))?;
        }
        write!(f, "; up to {} lanes in use run alone", self.solo)?;
        if let Some((narrow, solo)) = self.narrow {
            write!(f, "; a group of up to {} arms runs {narrow}, up to {solo} alone", narrow.lanes)?;
        }
        write!(f, ")")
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
        Some(Ok(choice)) => {
            Chosen { choice, how: crate::simd::CHOICE_VAR, measured: Vec::new(), solo: calibrate_solo(choice), narrow: None }
        }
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
    let narrow = Chosen::narrowed(choice, &measured);
    Chosen { choice, how: "measured", solo: calibrate_solo(choice), narrow, measured }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Isa;

    #[test]
    fn a_group_that_fits_in_8_lanes_runs_the_8_lane_twin_only_where_it_was_measured_faster() {
        let (x8, x16) = (Choice { isa: Isa::Generic, lanes: 8 }, Choice { isa: Isa::Generic, lanes: 16 });
        // 8 arms cost a 16-lane chunk 16/10 and an 8-lane one 8/6: the twin is faster.
        let narrow = Chosen::narrowed(x16, &[(x8, 6.0), (x16, 10.0)]);
        assert_eq!(narrow.map(|n| n.0), Some(x8));
        let chosen = Chosen { choice: x16, how: "measured", measured: vec![(x8, 6.0), (x16, 10.0)], solo: 1, narrow };
        assert_eq!(chosen.for_arms(8).0, x8);
        assert_eq!(chosen.for_arms(1).0, x8);
        assert_eq!(chosen.for_arms(9), (x16, 1));
        // At under half the rate, 8 lanes of 8 cost more than 16 lanes of 16.
        assert_eq!(Chosen::narrowed(x16, &[(x8, 4.0), (x16, 10.0)]), None);
        // Nothing narrower than 8; nothing unmeasured.
        assert_eq!(Chosen::narrowed(x8, &[(x8, 6.0), (x16, 10.0)]), None);
        assert_eq!(Chosen::narrowed(x16, &[(x16, 10.0)]), None);
    }
}
