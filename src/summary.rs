//! The summary of one learner's run (`summary.json`, a row of `summary.csv`): greedy
//! success per task on the held-out starts, the modules chosen, the decomposition, whether
//! the learning diverged, and the work it took.

use serde::{Deserialize, Serialize};

use crate::engine::eval::{decomposition, BackendError, Evaluator};
use crate::engine::MetricsTable;
use crate::experiment::Experiment;
use crate::learner::Learner;
use crate::measures::{self, Timing};

pub mod column;

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub seed: u64,
    /// The variant's name.
    #[serde(alias = "ablation")]
    pub variant: String,
    /// Greedy success on the held-out start states, per task.
    pub greedy_success: serde_json::Map<String, serde_json::Value>,
    /// m(T_i) = argmax g(T_i, 0), 1-based.
    pub module_of: serde_json::Map<String, serde_json::Value>,
    /// Whether each composite task is decomposed (SPEC §4.3).
    pub decomposed: serde_json::Map<String, serde_json::Value>,
    pub held_out_starts: usize,
    /// Whether the learning diverged: a Q weight beyond `measures::DIVERGENCE_BOUND` in any
    /// cycle, or one not finite (the cycle is `timing.diverged_at`).
    pub diverged: bool,
    pub cycles: u32,
    pub agent_steps: u64,
    /// Wall time of the training (not the evaluation), s.
    pub seconds: f64,
    pub agent_steps_per_second: f64,
    /// The timing measures (from the metrics; recomputed by `report`).
    #[serde(default)]
    pub timing: Timing,
}

/// `count` per second of `seconds` (0 before any time has passed): the one rate formula of
/// the summaries and the progress reports.
pub fn per_second(count: u64, seconds: f64) -> f64 {
    if seconds > 0.0 {
        count as f64 / seconds
    } else {
        0.0
    }
}

/// The work behind a learner: for the summary's last fields.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Work {
    pub seed: u64,
    pub cycles: u32,
    pub agent_steps: u64,
    /// Wall time of the training, s.
    pub seconds: f64,
}

impl Summary {
    /// Evaluates a learner (greedy success on `evaluator`'s backend, the decomposition) and
    /// measures its metrics.
    pub fn evaluate(
        evaluator: &mut Evaluator,
        exp: &Experiment,
        learner: &Learner,
        work: Work,
        metrics: &MetricsTable,
    ) -> Result<Self, BackendError> {
        let success = evaluator.greedy_success(exp, learner)?;
        let d = decomposition(exp, learner);
        let timing = measures::timing(exp, metrics, measures::MARGIN);
        let greedy_success = exp.tasks().iter().zip(&success).map(|(t, s)| (t.name.clone(), serde_json::json!(s))).collect();
        let module_of = exp.elemental.iter().zip(&d.module_of).map(|(t, m)| (t.name.clone(), serde_json::json!(m))).collect();
        let decomposed = exp.composite.iter().zip(&d.decomposed).map(|(t, b)| (t.name.clone(), serde_json::json!(b))).collect();
        Ok(Summary {
            seed: work.seed,
            variant: exp.variant.clone(),
            greedy_success,
            module_of,
            decomposed,
            held_out_starts: exp.eval_starts,
            diverged: !learner.q.max_abs().is_finite() || timing.diverged_at.is_some(),
            cycles: work.cycles,
            agent_steps: work.agent_steps,
            seconds: work.seconds,
            agent_steps_per_second: per_second(work.agent_steps, work.seconds),
            timing,
        })
    }

    /// Whether every composite task is decomposed; `None` where nothing is judged (no
    /// composites, or no gating to decompose them).
    pub fn all_decomposed(&self) -> Option<bool> {
        (!self.decomposed.is_empty()).then(|| self.decomposed.values().all(|v| v.as_bool() == Some(true)))
    }
}
