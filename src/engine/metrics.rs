//! What one cycle of one learner did (SPEC §4.3): outcomes per task, agent steps, the
//! divergence watch, and the gating outputs and biases at the cycle's end, with the column
//! names `metrics.csv` gives them.

use serde::{Deserialize, Serialize};

use crate::experiment::Experiment;
use crate::tasks;

/// What happened in one cycle of one learner.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CycleMetrics {
    /// 1-based cycle number.
    pub cycle: u32,
    pub phase: u8,
    pub trials: u32,
    pub successes: u32,
    pub collisions: u32,
    pub timeouts: u32,
    /// Agent steps (control periods) taken in the cycle.
    pub steps: u64,
    /// The largest |Q weight| at the cycle's end (∞ once any weight is not finite): no true
    /// Q-value exceeds a few units, so growth here means the learning is diverging.
    pub max_abs_weight: f32,
    /// Trials and successes per task (the experiment's task order).
    pub task_trials: Vec<u32>,
    pub task_successes: Vec<u32>,
    /// Gating outputs s at the cycle's end for every (task, augm) a task passes through,
    /// module by module, in [`gating_columns`] order.
    pub gating: Vec<f32>,
    /// Bias values b at the cycle's end for every (composite task, stage augm), per joint, in
    /// [`bias_columns`] order.
    pub bias: Vec<f32>,
}

/// Column names of [`CycleMetrics::gating`]: `s_<task>_<augm>_m<i>`.
pub fn gating_columns(exp: &Experiment) -> Vec<String> {
    let mut out = Vec::new();
    for t in exp.tasks() {
        for u in t.stage_augms() {
            for i in 0..exp.learner.modules {
                out.push(format!("s_{}_{}_m{}", t.name, tasks::augm_name(u), i + 1));
            }
        }
    }
    out
}

/// Column names of [`CycleMetrics::bias`]: `b_<task>_<augm>_j<joint>`.
pub fn bias_columns(exp: &Experiment) -> Vec<String> {
    let mut out = Vec::new();
    for t in exp.tasks().iter().filter(|t| t.is_composite()) {
        for u in t.stage_augms() {
            for j in 1..=2 {
                out.push(format!("b_{}_{}_j{}", t.name, tasks::augm_name(u), j));
            }
        }
    }
    out
}
