//! Tasks, augmenting bits and rewards (SPEC §2; the paper's §3.1, §6.1–§6.2, Table 1).
//!
//! An elemental task T_i reaches destination i; a composite task is an ordered sequence of
//! distinct elemental tasks. The augmenting bits u (bit i for T_i: T1 → 001, T2 → 010,
//! T3 → 100) start at 0; reaching the current subtask's destination switches its bit on and
//! the next subtask begins; reaching any other destination does nothing.

use serde::{Deserialize, Serialize};

use crate::arm::world::DESTINATIONS;

/// Cost per step c.
pub const STEP_COST: f32 = 0.025;
/// Joint speed above which a step is penalised, rad/s.
pub const SPEED_LIMIT: f32 = 10.0;
/// The over-speed penalty.
pub const OVERSPEED_PENALTY: f32 = -0.05;
/// Collision penalty per rad/s of the link involved, and its cap.
pub const COLLISION_RATE: f32 = -0.025;
pub const COLLISION_CAP: f32 = -0.30;
/// Values of the augmenting bits (2ⁿ for n = 3 elemental tasks).
pub const AUGM_STATES: usize = 1 << DESTINATIONS;

/// A task: the destinations of its subtasks, in order (0-based: T1 is destination 0).
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Task {
    /// Name used in files: T1–T3, C1–C3 for the paper's composites, else the sequence ("T2T1").
    pub name: String,
    pub stages: Vec<u8>,
}

impl Task {
    /// The task of a sequence of elemental tasks (0-based), named as in the paper.
    pub fn of(stages: &[u8]) -> Task {
        let seq: String = stages.iter().map(|s| format!("T{}", s + 1)).collect();
        let name = match stages {
            [0, 2] => "C1".to_string(),
            [1, 2] => "C2".to_string(),
            [0, 1, 2] => "C3".to_string(),
            _ => seq,
        };
        Task { name, stages: stages.to_vec() }
    }

    pub fn is_composite(&self) -> bool {
        self.stages.len() > 1
    }

    /// Step limit of a trial: 100 for an elemental task, 250 for two subtasks, 400 for three.
    pub fn step_limit(&self) -> u32 {
        match self.stages.len() {
            1 => 100,
            2 => 250,
            _ => 400,
        }
    }

    /// The stage in progress under bits `augm` (the number of subtasks done).
    pub fn stage(&self, augm: u8) -> usize {
        augm.count_ones() as usize
    }

    /// The destination of the subtask in progress (`None` once all are done).
    pub fn current(&self, augm: u8) -> Option<u8> {
        self.stages.get(self.stage(augm)).copied()
    }

    /// The bits at the start of each stage: 0, then one more subtask's bit each stage.
    pub fn stage_augms(&self) -> Vec<u8> {
        let mut u = 0u8;
        self.stages
            .iter()
            .map(|&s| {
                let at = u;
                u |= 1 << s;
                at
            })
            .collect()
    }

    /// The bits once every subtask is done (Table 1's "augm at end").
    pub fn final_augm(&self) -> u8 {
        self.stages.iter().fold(0, |u, &s| u | (1 << s))
    }
}

/// The three elemental tasks T1, T2, T3.
pub fn elemental() -> Vec<Task> {
    (0..DESTINATIONS as u8).map(|i| Task::of(&[i])).collect()
}

/// The paper's composite tasks C1 = T1T3, C2 = T2T3, C3 = T1T2T3 (Table 1).
pub fn paper_composites() -> Vec<Task> {
    vec![Task::of(&[0, 2]), Task::of(&[1, 2]), Task::of(&[0, 1, 2])]
}

/// All 12 sequences of two or three distinct elemental tasks, the paper's three first.
pub fn all_composites() -> Vec<Task> {
    let mut out = paper_composites();
    let n = DESTINATIONS as u8;
    let mut rest = Vec::new();
    for a in 0..n {
        for b in (0..n).filter(|&b| b != a) {
            rest.push(vec![a, b]);
            for c in (0..n).filter(|&c| c != a && c != b) {
                rest.push(vec![a, b, c]);
            }
        }
    }
    rest.sort_by_key(|s| (s.len(), s.clone()));
    out.extend(rest.iter().map(|s| Task::of(s)).filter(|t| !t.name.starts_with('C')));
    out
}

/// `augm` as the paper writes it, T3's bit first: T1 done is "001".
pub fn augm_name(augm: u8) -> String {
    format!("{:0width$b}", augm, width = DESTINATIONS)
}

/// What one control step ended in, for the reward and the update rules.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepEnd {
    /// Nothing happened; the trial goes on (or times out: see [`Outcome::truncated`]).
    Moving,
    /// The current subtask's destination was reached.
    Arrived,
    /// A link collided (a joint left its range, or the state stopped being finite).
    Collided { link1: bool, link2: bool },
}

/// The payoff R = r_g + r_a − c of a step ending with joint speeds `speeds` (SPEC §2).
pub fn payoff(end: StepEnd, speeds: [f32; 2]) -> f32 {
    let [v1, v2] = speeds.map(f32::abs);
    let goal = match end {
        StepEnd::Arrived => 0.5 + 0.5 * crate::simd::exp(-(v1 + v2)),
        _ => 0.0,
    };
    let penalty = match end {
        StepEnd::Collided { link1, link2 } => {
            // Both links involved: the larger speed (the larger penalty magnitude).
            let v = match (link1, link2) {
                (true, true) => v1.max(v2),
                (true, false) => v1,
                _ => v2,
            };
            (COLLISION_RATE * v).max(COLLISION_CAP)
        }
        _ if v1 > SPEED_LIMIT || v2 > SPEED_LIMIT => OVERSPEED_PENALTY,
        _ => 0.0,
    };
    goal + penalty - STEP_COST
}

/// How a step leaves the trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// Bits after the step (u').
    pub augm: u8,
    /// Terminal: a collision or the last subtask's arrival; the update does not bootstrap.
    pub terminated: bool,
    /// The step limit was reached without termination; the update still bootstraps.
    pub truncated: bool,
    /// The trial succeeded (the last subtask's destination reached).
    pub success: bool,
}

/// The trial's bookkeeping after a step that ended in `end`, with `steps` steps taken so far
/// including this one.
pub fn advance(task: &Task, augm: u8, end: StepEnd, steps: u32) -> Outcome {
    let (augm, terminated, success) = match end {
        StepEnd::Arrived => {
            let dest = task.current(augm).expect("a trial in progress has a current subtask");
            let next = augm | (1 << dest);
            let done = task.current(next).is_none();
            (next, done, done)
        }
        StepEnd::Collided { .. } => (augm, true, false),
        StepEnd::Moving => (augm, false, false),
    };
    Outcome { augm, terminated, truncated: !terminated && steps >= task.step_limit(), success }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_1_bits_and_names() {
        let names: Vec<_> = elemental().iter().chain(&paper_composites()).map(|t| (t.name.clone(), augm_name(t.final_augm()))).collect();
        let expect = [("T1", "001"), ("T2", "010"), ("T3", "100"), ("C1", "101"), ("C2", "110"), ("C3", "111")];
        assert_eq!(names, expect.map(|(a, b)| (a.to_string(), b.to_string())));
        assert_eq!(Task::of(&[0, 1, 2]).stage_augms(), vec![0b000, 0b001, 0b011]);
    }

    #[test]
    fn twelve_distinct_composites() {
        let all = all_composites();
        assert_eq!(all.len(), 12);
        let mut seqs: Vec<_> = all.iter().map(|t| t.stages.clone()).collect();
        seqs.dedup();
        assert_eq!(seqs.len(), 12);
        assert!(all.iter().all(|t| t.stages.len() >= 2));
        assert_eq!(all.iter().filter(|t| t.stages.len() == 3).count(), 6);
        assert_eq!(&all[..3], &paper_composites()[..]);
    }

    #[test]
    fn step_limits() {
        assert_eq!(Task::of(&[1]).step_limit(), 100);
        assert_eq!(Task::of(&[1, 0]).step_limit(), 250);
        assert_eq!(Task::of(&[2, 0, 1]).step_limit(), 400);
    }

    #[test]
    fn arrival_reward_follows_the_speeds() {
        let r = payoff(StepEnd::Arrived, [0.0, 0.0]);
        assert!((r - (1.0 - 0.025)).abs() < 1e-6);
        let r = payoff(StepEnd::Arrived, [-1.0, 0.5]);
        assert!((r - (0.5 + 0.5 * (-1.5f32).exp() - 0.025)).abs() < 1e-6);
    }

    #[test]
    fn collision_penalty_uses_the_link_involved_and_is_capped() {
        let c = |l1, l2, v: [f32; 2]| payoff(StepEnd::Collided { link1: l1, link2: l2 }, v) + STEP_COST;
        assert!((c(true, false, [4.0, 9.0]) - -0.1).abs() < 1e-7);
        assert!((c(false, true, [4.0, -9.0]) - -0.225).abs() < 1e-7);
        assert!((c(true, true, [4.0, -9.0]) - -0.225).abs() < 1e-7);
        assert!((c(true, false, [30.0, 0.0]) - -0.30).abs() < 1e-7);
        // A collision replaces the over-speed penalty.
        assert!((c(false, true, [11.0, 2.0]) - -0.05).abs() < 1e-7);
    }

    #[test]
    fn overspeed_penalty_and_cost() {
        assert!((payoff(StepEnd::Moving, [0.0, 0.0]) - -0.025).abs() < 1e-7);
        assert!((payoff(StepEnd::Moving, [10.0, -10.0]) - -0.025).abs() < 1e-7);
        assert!((payoff(StepEnd::Moving, [0.0, -10.5]) - -0.075).abs() < 1e-7);
        assert!((payoff(StepEnd::Moving, [10.5, 0.0]) - -0.075).abs() < 1e-7);
    }

    #[test]
    fn subtasks_advance_in_order_and_the_last_arrival_terminates() {
        let c3 = Task::of(&[0, 1, 2]);
        let o = advance(&c3, 0, StepEnd::Arrived, 5);
        assert_eq!(o, Outcome { augm: 0b001, terminated: false, truncated: false, success: false });
        let o = advance(&c3, 0b011, StepEnd::Arrived, 9);
        assert_eq!(o, Outcome { augm: 0b111, terminated: true, truncated: false, success: true });
        let o = advance(&c3, 0b001, StepEnd::Collided { link1: true, link2: false }, 9);
        assert!(o.terminated && !o.success && o.augm == 0b001);
    }

    #[test]
    fn timeouts_truncate_but_do_not_terminate() {
        let t = Task::of(&[1]);
        assert_eq!(advance(&t, 0, StepEnd::Moving, 99), Outcome { augm: 0, terminated: false, truncated: false, success: false });
        assert_eq!(advance(&t, 0, StepEnd::Moving, 100), Outcome { augm: 0, terminated: false, truncated: true, success: false });
        // Arrival on the last allowed step is a success, not a timeout.
        let o = advance(&t, 0, StepEnd::Arrived, 100);
        assert!(o.success && o.terminated && !o.truncated);
    }
}
