//! Tasks, augmenting bits and rewards (SPEC §2; the paper's §3.1, §6.1–§6.2, Table 1).
//!
//! An elemental task T_i reaches destination i; a composite task is an ordered sequence of
//! distinct elemental tasks. The augmenting bits u (bit i for T_i: T1 → 001, T2 → 010,
//! T3 → 100) start at 0; reaching the current subtask's destination switches its bit on and
//! the next subtask begins; reaching any other destination does nothing.
//!
//! The payoffs ([`Rewards`]) and step limits ([`StepLimits`]) are data with the paper's
//! values as defaults, so that an experiment may vary them.

use serde::{Deserialize, Serialize};

use crate::arm::world::DESTINATIONS;

/// Values of the augmenting bits (2ⁿ for n = 3 elemental tasks).
pub const AUGM_STATES: usize = 1 << DESTINATIONS;

/// The reward schedule of the paper's §6.2 and the cost per step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rewards {
    /// r_g's constant part at an arrival: r_g = arrival_base + arrival_bonus·exp(−(|θ̇1| + |θ̇2|)). Default 0.5.
    pub arrival_base: f32,
    /// r_g's speed-dependent part (the whole of it for an arrival at rest). Default 0.5.
    pub arrival_bonus: f32,
    /// Collision penalty per rad/s of the link involved. Default −0.025.
    pub collision_rate: f32,
    /// The largest collision penalty (most negative value). Default −0.30.
    pub collision_cap: f32,
    /// Joint speed above which a step is penalised, rad/s. Default 10.
    pub speed_limit: f32,
    /// The over-speed penalty. Default −0.05.
    pub overspeed_penalty: f32,
    /// Cost per step c. Default 0.025.
    pub step_cost: f32,
}

impl Default for Rewards {
    fn default() -> Self {
        Self {
            arrival_base: 0.5,
            arrival_bonus: 0.5,
            collision_rate: -0.025,
            collision_cap: -0.30,
            speed_limit: 10.0,
            overspeed_penalty: -0.05,
            step_cost: 0.025,
        }
    }
}

/// Step limits of a trial, by the number of subtasks (the paper's §6.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StepLimits {
    /// An elemental task. Default 100.
    pub one: u32,
    /// A composite of two subtasks. Default 250.
    pub two: u32,
    /// A composite of three subtasks. Default 400.
    pub three: u32,
}

impl Default for StepLimits {
    fn default() -> Self {
        Self { one: 100, two: 250, three: 400 }
    }
}

impl StepLimits {
    /// The step limit of a trial of `task`.
    pub fn of(&self, task: &Task) -> u32 {
        match task.stages.len() {
            1 => self.one,
            2 => self.two,
            _ => self.three,
        }
    }
}

/// A task: the destinations of its subtasks, in order (0-based: T1 is destination 0).
///
/// Written in files by its name: `T1`–`T3`, `C1`–`C3` for the paper's composites (Table 1),
/// otherwise the sequence of its subtasks (`T2T1`, `T3T1T2`).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Task {
    pub name: String,
    pub stages: Vec<u8>,
}

/// A task name that does not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("task {name:?}: {message} (tasks are T1, T2, T3, C1, C2, C3 or sequences such as T2T1T3)")]
pub struct TaskError {
    pub name: String,
    pub message: String,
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

    /// The task named `name`: `T1`…`T3`, `C1`…`C3`, or a sequence of one to three distinct
    /// elemental tasks (`T2T1`).
    pub fn parse(name: &str) -> Result<Task, TaskError> {
        let fail = |message: &str| TaskError { name: name.chars().take(40).collect(), message: message.into() };
        let stages: Vec<u8> = match name {
            "C1" => vec![0, 2],
            "C2" => vec![1, 2],
            "C3" => vec![0, 1, 2],
            _ => {
                let parts: Vec<&str> = name.split('T').collect();
                if parts.len() < 2 || !parts[0].is_empty() {
                    return Err(fail("not a task name"));
                }
                let mut stages = Vec::new();
                for p in &parts[1..] {
                    match p.parse::<u8>() {
                        Ok(k) if (1..=DESTINATIONS as u8).contains(&k) => stages.push(k - 1),
                        _ => return Err(fail("each subtask is T1, T2 or T3")),
                    }
                }
                stages
            }
        };
        if stages.len() > DESTINATIONS {
            return Err(fail("at most three subtasks"));
        }
        let mut seen = stages.clone();
        seen.sort_unstable();
        seen.dedup();
        if seen.len() != stages.len() {
            return Err(fail("a subtask appears twice"));
        }
        Ok(Task::of(&stages))
    }

    pub fn is_composite(&self) -> bool {
        self.stages.len() > 1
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

impl Serialize for Task {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name)
    }
}

impl<'de> Deserialize<'de> for Task {
    /// A task name, or the `{"name", "stages"}` object of manifests written before names.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Form {
            Name(String),
            Legacy { name: String, stages: Vec<u8> },
        }
        let name = match Form::deserialize(d)? {
            Form::Name(name) => name,
            Form::Legacy { name, stages } => {
                let task = Task::parse(&name).map_err(serde::de::Error::custom)?;
                if task.stages != stages {
                    return Err(serde::de::Error::custom(format!("task {name}: stages {stages:?} do not match its name")));
                }
                return Ok(task);
            }
        };
        Task::parse(&name).map_err(serde::de::Error::custom)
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

impl Rewards {
    /// The payoff R = r_g + r_a − c of a step ending with joint speeds `speeds` (SPEC §2).
    pub fn payoff(&self, end: StepEnd, speeds: [f32; 2]) -> f32 {
        let [v1, v2] = speeds.map(f32::abs);
        let goal = match end {
            StepEnd::Arrived => self.arrival(v1 + v2),
            _ => 0.0,
        };
        goal + self.penalty(end, [v1, v2]) - self.step_cost
    }

    /// The payoff of a step that would have ended on entering a destination at joint speed
    /// |θ̇1| + |θ̇2| = `entry_speed`, its penalties at the period's end speeds `speeds`: a
    /// reward machine's arrival of another module than the one in control. For the
    /// destination the step did arrive at, [`Rewards::payoff`]'s value bit for bit.
    pub fn entry(&self, entry_speed: f32, speeds: [f32; 2]) -> f32 {
        self.arrival(entry_speed) + self.penalty(StepEnd::Moving, speeds.map(f32::abs)) - self.step_cost
    }

    /// r_a: the collision penalty, or the over-speed penalty, at absolute joint speeds.
    #[inline(always)]
    fn penalty(&self, end: StepEnd, [v1, v2]: [f32; 2]) -> f32 {
        match end {
            StepEnd::Collided { link1, link2 } => {
                // Both links involved: the larger speed (the larger penalty magnitude).
                let v = match (link1, link2) {
                    (true, true) => v1.max(v2),
                    (true, false) => v1,
                    _ => v2,
                };
                (self.collision_rate * v).max(self.collision_cap)
            }
            _ if v1 > self.speed_limit || v2 > self.speed_limit => self.overspeed_penalty,
            _ => 0.0,
        }
    }
}

impl Rewards {
    /// r_g, the arrival's payoff at joint speed |θ̇1| + |θ̇2| = `speed` (without the step's
    /// cost and penalties).
    #[inline(always)]
    pub fn arrival(&self, speed: f32) -> f32 {
        self.arrival_base + self.arrival_bonus * crate::simd::exp(-speed)
    }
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

impl Outcome {
    /// Whether the trial is over (terminated or truncated).
    pub fn ends_trial(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// The trial's bookkeeping after a step that ended in `end`, with `steps` steps taken so far
/// including this one, under the step limit `limit`.
pub fn advance(task: &Task, augm: u8, end: StepEnd, steps: u32, limit: u32) -> Outcome {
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
    Outcome { augm, terminated, truncated: !terminated && steps >= limit, success }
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
    fn task_names_parse_and_round_trip() {
        for t in elemental().into_iter().chain(all_composites()) {
            assert_eq!(Task::parse(&t.name).unwrap(), t);
            let json = serde_json::to_string(&t).unwrap();
            assert_eq!(serde_json::from_str::<Task>(&json).unwrap(), t);
        }
        assert_eq!(Task::parse("T1T3").unwrap().name, "C1");
        let legacy: Task = serde_json::from_str(r#"{"name": "C2", "stages": [1, 2]}"#).unwrap();
        assert_eq!(legacy, Task::of(&[1, 2]));
        for bad in ["", "T", "T4", "T1T1", "X1", "C4", "T1T2T3T1", "1T2", "T0"] {
            assert!(Task::parse(bad).is_err(), "{bad:?} parsed");
        }
        assert!(serde_json::from_str::<Task>(r#"{"name": "C2", "stages": [0, 2]}"#).is_err());
    }

    #[test]
    fn step_limits() {
        let l = StepLimits::default();
        assert_eq!(l.of(&Task::of(&[1])), 100);
        assert_eq!(l.of(&Task::of(&[1, 0])), 250);
        assert_eq!(l.of(&Task::of(&[2, 0, 1])), 400);
    }

    fn payoff(end: StepEnd, v: [f32; 2]) -> f32 {
        Rewards::default().payoff(end, v)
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
        let c = |l1, l2, v: [f32; 2]| payoff(StepEnd::Collided { link1: l1, link2: l2 }, v) + 0.025;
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
        let o = advance(&c3, 0, StepEnd::Arrived, 5, 400);
        assert_eq!(o, Outcome { augm: 0b001, terminated: false, truncated: false, success: false });
        let o = advance(&c3, 0b011, StepEnd::Arrived, 9, 400);
        assert_eq!(o, Outcome { augm: 0b111, terminated: true, truncated: false, success: true });
        let o = advance(&c3, 0b001, StepEnd::Collided { link1: true, link2: false }, 9, 400);
        assert!(o.terminated && !o.success && o.augm == 0b001);
    }

    #[test]
    fn timeouts_truncate_but_do_not_terminate() {
        let t = Task::of(&[1]);
        assert_eq!(advance(&t, 0, StepEnd::Moving, 99, 100), Outcome { augm: 0, terminated: false, truncated: false, success: false });
        assert_eq!(advance(&t, 0, StepEnd::Moving, 100, 100), Outcome { augm: 0, terminated: false, truncated: true, success: false });
        // Arrival on the last allowed step is a success, not a timeout.
        let o = advance(&t, 0, StepEnd::Arrived, 100, 100);
        assert!(o.success && o.terminated && !o.truncated);
    }
}
