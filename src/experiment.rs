//! What a training run is: the arm, the world, the learner's parameters, the tasks and the
//! schedule (SPEC §4.1–§4.2), as one serialisable value. An ablation is a different value,
//! not a different code path.

use serde::{Deserialize, Serialize};

use crate::arm::{ArmParams, World};
use crate::learner::{LearnerConfig, Phase};
use crate::tasks::{self, Task};

/// The training schedule: cycles of trials, phase 1 elemental tasks only, phase 2 all tasks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    /// Trials per cycle (the paper: 5,000).
    pub trials_per_cycle: u32,
    /// Cycles of phase 1 (the paper: 200).
    pub cycles_elemental: u32,
    /// Cycles of phase 2 (the paper: 100).
    pub cycles_composite: u32,
    /// Arms per learner: 1 is the paper's sequential algorithm; with more, a learner's trials
    /// are spread over its arms and its updates applied one arm after another.
    pub arms: usize,
}

impl Schedule {
    pub fn cycles(&self) -> u32 {
        self.cycles_elemental + self.cycles_composite
    }

    /// The phase of cycle `c` (0-based).
    pub fn phase(&self, c: u32) -> Phase {
        if c < self.cycles_elemental {
            Phase::One
        } else {
            Phase::Two
        }
    }
}

/// A named schedule size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Scale {
    /// The paper's: 5,000 trials × (200 + 100) cycles.
    Paper,
    /// A reduced schedule that still learns and decomposes: 1,000 trials × (60 + 20) cycles.
    Quick,
}

impl Scale {
    /// α_g at this scale. The gating's time constant is counted in trials, so the shorter
    /// schedule needs a larger rate: 0.002 decomposes within ~10 of the paper's cycles and
    /// lets the gating diverge with the success curve as in the paper's Figures 4–5; at the
    /// quick scale (25× fewer phase-2 trials) it is too slow and 0.02 is used
    /// (experiments/calibration, experiments/paper).
    pub fn gating_rate(self) -> f32 {
        match self {
            Scale::Paper => 0.002,
            Scale::Quick => 0.02,
        }
    }

    /// α_Q/σ² at this scale: 0.3 at the paper's (greedy success 0.99 on every task against
    /// 0.92–0.99 with 0.7, and it is stable under sensor noise, where 0.7 diverges), 0.7 at
    /// the quick scale, which needs the larger step to learn in 60,000 trials
    /// (experiments/calibration, experiments/noise).
    pub fn q_rate(self) -> f32 {
        match self {
            Scale::Paper => 0.3,
            Scale::Quick => 0.7,
        }
    }

    pub fn schedule(self) -> Schedule {
        match self {
            Scale::Paper => Schedule { trials_per_cycle: 5000, cycles_elemental: 200, cycles_composite: 100, arms: 1 },
            Scale::Quick => Schedule { trials_per_cycle: 1000, cycles_elemental: 60, cycles_composite: 20, arms: 1 },
        }
    }
}

/// The paper's §7 experiments, as changes to the baseline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Ablation {
    /// The main experiment: 3 modules, C1–C3, no noise.
    Baseline,
    /// Six Q-modules; the gating must select only three.
    SixModules,
    /// Phase 2 presents all 12 composites.
    TwelveComposites,
    /// Sensor noise σ_N = 0.125 on every observed component (with σ = 0.3 and α_g ≥ 0.01,
    /// calibrated for it).
    Noise,
}

impl Ablation {
    pub const ALL: [Ablation; 4] = [Ablation::Baseline, Ablation::SixModules, Ablation::TwelveComposites, Ablation::Noise];

    pub fn name(self) -> &'static str {
        match self {
            Ablation::Baseline => "baseline",
            Ablation::SixModules => "six-modules",
            Ablation::TwelveComposites => "twelve-composites",
            Ablation::Noise => "noise",
        }
    }
}

/// Everything that defines a learner's training, except its seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    pub ablation: Ablation,
    pub arm: ArmParams,
    pub world: World,
    pub learner: LearnerConfig,
    pub schedule: Schedule,
    /// Phase 1's tasks (T1–T3).
    pub elemental: Vec<Task>,
    /// The composites added in phase 2.
    pub composite: Vec<Task>,
    /// Held-out start states per task for the greedy success rate (the same for every seed
    /// and ablation).
    pub eval_starts: usize,
}

/// An experiment that cannot run: names the field.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Arm(#[from] crate::arm::ParamError),
    #[error(transparent)]
    World(#[from] crate::arm::world::WorldError),
    #[error(transparent)]
    Learner(#[from] crate::learner::ConfigError),
    #[error("schedule.{0} must be at least 1")]
    Zero(&'static str),
}

impl Experiment {
    /// The experiment of an ablation at a scale, with the SPEC's arm and world.
    pub fn new(ablation: Ablation, scale: Scale) -> Self {
        let mut e = Experiment {
            ablation,
            arm: ArmParams::default(),
            world: World::default(),
            learner: LearnerConfig::default(),
            schedule: scale.schedule(),
            elemental: tasks::elemental(),
            composite: tasks::paper_composites(),
            eval_starts: 500,
        };
        e.learner.gating_rate = scale.gating_rate();
        e.learner.q_rate = scale.q_rate();
        match ablation {
            Ablation::Baseline => {}
            Ablation::SixModules => e.learner.modules = 6,
            Ablation::TwelveComposites => e.composite = tasks::all_composites(),
            Ablation::Noise => {
                e.learner.sensor_noise = 0.125;
                // Calibrated for noisy sensing (experiments/noise): with the baseline's σ = 0.2
                // and α_g = 0.002 two elemental tasks settle on one module on most seeds (3 of
                // 32 decomposed); a softer posterior and faster gating decompose 8 of 8.
                e.learner.sigma = 0.3;
                e.learner.gating_rate = e.learner.gating_rate.max(0.01);
            }
        }
        e
    }

    /// Every task, elemental first: the learner's task indices.
    pub fn tasks(&self) -> Vec<Task> {
        self.elemental.iter().chain(&self.composite).cloned().collect()
    }

    /// The indices of the tasks presented in `phase`.
    pub fn tasks_in(&self, phase: Phase) -> std::ops::Range<usize> {
        match phase {
            Phase::One => 0..self.elemental.len(),
            Phase::Two => 0..self.elemental.len() + self.composite.len(),
        }
    }

    pub fn validate(&self) -> Result<(), ExperimentError> {
        self.arm.validate()?;
        self.world.validate()?;
        self.learner.validate()?;
        let s = &self.schedule;
        for (name, v) in [("trials_per_cycle", s.trials_per_cycle as usize), ("arms", s.arms)] {
            if v == 0 {
                return Err(ExperimentError::Zero(name));
            }
        }
        if s.cycles() == 0 {
            return Err(ExperimentError::Zero("cycles_elemental + cycles_composite"));
        }
        if self.eval_starts == 0 {
            return Err(ExperimentError::Zero("eval_starts"));
        }
        Ok(())
    }
}

impl Experiment {
    /// Sets one field by its dotted path (`learner.q_rate`, `schedule.arms`, `world.tolerance`)
    /// to a JSON value (a bare word is taken as a string). The result is validated.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), String> {
        let mut tree = serde_json::to_value(&*self).expect("an experiment serialises");
        let mut at = &mut tree;
        for part in key.split('.') {
            at = match at {
                serde_json::Value::Object(map) => map.get_mut(part),
                serde_json::Value::Array(list) => part.parse::<usize>().ok().and_then(|i| list.get_mut(i)),
                _ => None,
            }
            .ok_or_else(|| format!("--set {key}: no such parameter (see manifest.json's \"experiment\" for the names)"))?;
        }
        *at = serde_json::from_str(value).unwrap_or_else(|_| serde_json::Value::String(value.into()));
        let updated: Experiment = serde_json::from_value(tree).map_err(|e| format!("--set {key}={value}: {e}"))?;
        updated.validate().map_err(|e| format!("--set {key}={value}: {e}"))?;
        *self = updated;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ablations_change_only_what_they_name() {
        let base = Experiment::new(Ablation::Baseline, Scale::Quick);
        assert_eq!(Experiment::new(Ablation::SixModules, Scale::Quick).learner.modules, 6);
        assert_eq!(Experiment::new(Ablation::TwelveComposites, Scale::Quick).composite.len(), 12);
        let noise = Experiment::new(Ablation::Noise, Scale::Quick);
        assert_eq!((noise.learner.sensor_noise, noise.learner.sigma), (0.125, 0.3));
        assert_eq!(Experiment::new(Ablation::Noise, Scale::Paper).learner.gating_rate, 0.01);
        assert_eq!(Experiment { ablation: Ablation::Baseline, learner: base.learner.clone(), ..noise }, base);
        let paper = Scale::Paper.schedule();
        assert_eq!((paper.trials_per_cycle, paper.cycles_elemental, paper.cycles_composite), (5000, 200, 100));
    }

    #[test]
    fn set_changes_a_field_and_names_bad_ones() {
        let mut e = Experiment::new(Ablation::Baseline, Scale::Quick);
        e.set("learner.q_rate", "0.5").unwrap();
        assert_eq!(e.learner.q_rate, 0.5);
        e.set("schedule.arms", "4").unwrap();
        assert_eq!(e.schedule.arms, 4);
        assert!(e.set("learner.qrate", "0.5").unwrap_err().contains("no such parameter"));
        assert!(e.set("learner.sigma", "-1").unwrap_err().contains("learner.sigma"));
        assert!(e.set("schedule.trials_per_cycle", "0").unwrap_err().contains("trials_per_cycle"));
        assert!(e.set("learner.modules", "x").unwrap_err().contains("learner.modules=x"));
    }
}
