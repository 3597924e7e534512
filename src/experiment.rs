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
    /// Sensor noise σ_N = 0.125 on every observed component.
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
        match ablation {
            Ablation::Baseline => {}
            Ablation::SixModules => e.learner.modules = 6,
            Ablation::TwelveComposites => e.composite = tasks::all_composites(),
            Ablation::Noise => e.learner.sensor_noise = 0.125,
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
