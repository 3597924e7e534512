//! The floor under a sweep's wall time. No schedule finishes before the work is shared out
//! over the threads, nor before its longest learner's steps are done at the speed of a chunk
//! that serves that learner alone: the wall is at least
//! max(CPU work ÷ threads, the longest learner's lone time). A sweep states both, and its
//! wall against them, at its end and in `sessions.jsonl`.

use serde::{Deserialize, Serialize};

use crate::engine::Timing;

/// One process's floor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Floor {
    /// The learner that ran the most agent steps in this process (its directory).
    pub longest: String,
    pub steps: u64,
    /// How many of them it ran as the only learner inside a cycle in its group, and in how
    /// long.
    pub alone_steps: u64,
    pub alone_seconds: f64,
    /// Its steps at the speed alone: its own, or, if it never ran alone, that of its
    /// variant's learners pooled; none when no learner of its variant ran alone.
    pub lone_seconds: Option<f64>,
    /// The worker threads' CPU seconds, summed, and how many workers shared them.
    pub cpu_seconds: f64,
    /// The workers' busy wall seconds, summed (above the CPU seconds when the cores were
    /// shared with other work).
    #[serde(default)]
    pub busy_seconds: f64,
    pub threads: usize,
    /// max(cpu_seconds ÷ threads, lone_seconds).
    pub bound_seconds: f64,
    /// The training's wall time (the greedy evaluation after it not included).
    pub wall_seconds: f64,
}

impl Floor {
    /// The floor of a process whose learners (per engine, as in its `runs`) are named
    /// `names` and ran `steps` agent steps in it, in `wall` seconds with `timing`. None
    /// when no learner ran a step.
    pub fn of(names: &[Vec<String>], steps: &[Vec<u64>], timing: &Timing, wall: f64) -> Option<Floor> {
        let (e, i) = (0..steps.len())
            .flat_map(|e| (0..steps[e].len()).map(move |i| (e, i)))
            .max_by_key(|&(e, i)| (steps[e][i], std::cmp::Reverse((e, i))))?;
        if steps[e][i] == 0 {
            return None;
        }
        let own = timing.alone[e][i];
        let rate = |a: crate::engine::Alone| (a.steps > 0 && a.seconds > 0.0).then(|| a.steps as f64 / a.seconds);
        let pooled = timing.alone[e].iter().fold(crate::engine::Alone::default(), |acc, a| crate::engine::Alone {
            seconds: acc.seconds + a.seconds,
            steps: acc.steps + a.steps,
        });
        let lone_seconds = rate(own).or_else(|| rate(pooled)).map(|r| steps[e][i] as f64 / r);
        let threads = timing.threads.max(1);
        let shared = timing.cpu_seconds / threads as f64;
        Some(Floor {
            longest: names[e][i].clone(),
            steps: steps[e][i],
            alone_steps: own.steps,
            alone_seconds: own.seconds,
            lone_seconds,
            cpu_seconds: timing.cpu_seconds,
            busy_seconds: timing.busy_seconds,
            threads,
            bound_seconds: lone_seconds.map_or(shared, |l| l.max(shared)),
            wall_seconds: wall,
        })
    }

    /// The wall over the bound: 1 is a schedule that no other could beat.
    pub fn ratio(&self) -> f64 {
        self.wall_seconds / self.bound_seconds.max(1e-9)
    }

    /// The sentence a sweep prints at its end.
    pub fn line(&self) -> String {
        let lone = match self.lone_seconds {
            Some(l) => format!("{} at the speed it ran alone", secs(l)),
            None => "its speed alone unknown (no learner of its variant ran alone)".into(),
        };
        let speed =
            if self.alone_seconds > 0.0 { format!(", {:.0} steps/s", self.alone_steps as f64 / self.alone_seconds) } else { String::new() };
        format!(
            "floor: the longest learner, {}, ran {} steps ({} alone in its group in {}{speed}): {lone}; \
             the work, {} CPU ({} busy wall) over {} threads, {}; \
             the wall, {}, is {:.2}× the larger",
            self.longest,
            count(self.steps),
            count(self.alone_steps),
            secs(self.alone_seconds),
            secs(self.cpu_seconds),
            secs(self.busy_seconds),
            self.threads,
            secs(self.cpu_seconds / self.threads as f64),
            secs(self.wall_seconds),
            self.ratio(),
        )
    }
}

fn secs(s: f64) -> String {
    if s >= 10.0 {
        format!("{s:.0} s")
    } else {
        format!("{s:.2} s")
    }
}

fn count(n: u64) -> String {
    if n >= 1_000_000 {
        format!("{:.2} M", n as f64 / 1e6)
    } else {
        n.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Alone;

    fn timing(alone: Vec<Vec<Alone>>, cpu: f64, threads: usize) -> Timing {
        Timing { alone, busy_seconds: cpu, cpu_seconds: cpu, threads }
    }

    #[test]
    fn the_bound_is_the_larger_of_shared_work_and_lone_time() {
        let names = vec![vec!["a/seed-0".to_string(), "a/seed-1".to_string()]];
        // seed-1 ran 1,000 steps, 400 of them alone in 2 s: 200 steps/s, so 5 s alone.
        let steps = vec![vec![600, 1000]];
        let t = timing(vec![vec![Alone::default(), Alone { seconds: 2.0, steps: 400 }]], 6.0, 2);
        let f = Floor::of(&names, &steps, &t, 8.0).unwrap();
        assert_eq!(f.longest, "a/seed-1");
        assert_eq!(f.lone_seconds, Some(5.0));
        assert_eq!(f.bound_seconds, 5.0);
        assert_eq!(f.ratio(), 1.6);
        // More work than the lone time: the shared work is the bound.
        let f = Floor::of(&names, &steps, &timing(t.alone.clone(), 20.0, 2), 12.0).unwrap();
        assert_eq!(f.bound_seconds, 10.0);
    }

    #[test]
    fn a_learner_never_alone_takes_its_variants_pooled_speed() {
        let names = vec![vec!["a/seed-0".to_string(), "a/seed-1".to_string()], vec!["b/seed-0".to_string()]];
        let steps = vec![vec![100, 50], vec![10]];
        let alone = vec![vec![Alone::default(), Alone { seconds: 1.0, steps: 50 }], vec![Alone { seconds: 1.0, steps: 1000 }]];
        let f = Floor::of(&names, &steps, &timing(alone, 1.0, 1), 3.0).unwrap();
        // Variant a's pooled speed (50 steps/s), not variant b's.
        assert_eq!(f.lone_seconds, Some(2.0));
        let none = vec![vec![Alone::default(); 2], vec![Alone { seconds: 1.0, steps: 1000 }]];
        let f = Floor::of(&names, &steps, &timing(none, 1.0, 1), 3.0).unwrap();
        assert_eq!(f.lone_seconds, None);
        assert_eq!(f.bound_seconds, 1.0);
        assert!(f.line().contains("unknown"));
        assert!(Floor::of(&names, &[vec![0, 0], vec![0]], &timing(vec![vec![Alone::default(); 2], vec![Alone::default()]], 0.0, 1), 1.0)
            .is_none());
    }
}
