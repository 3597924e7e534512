//! Every learner parameter in one place (SPEC §4: "learner parameters, not constants").

use serde::{Deserialize, Serialize};

/// The CQ-L learner's parameters. Defaults marked "calibrated" were chosen by the
/// experiment in `experiments/calibration/`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerConfig {
    /// `cql`: M Q-modules, a gating table and a bias table (the paper's); `monolithic`:
    /// Singh's one-for-one architecture, a Q-module of its own for every (task, stage) and no
    /// gating or bias (the `monolithic` preset); `reward-machine`: a Q-module per
    /// destination, told the decomposition, learnt on counterfactual experience (the
    /// `reward-machine` presets). Default `cql`.
    #[serde(default)]
    pub architecture: Architecture,
    /// Q-modules M of the `cql` architecture (`monolithic` has one per (task, stage) instead,
    /// `reward-machine` one per destination). Default 3.
    pub modules: usize,
    /// α_Q of Eq. 8: a learning step moves a CMAC output by α_Q/σ² · h_i times its error.
    /// Calibrated per scale (`Scale::learner`); the default is the paper scale's.
    pub alpha_q: f32,
    /// σ, the standard deviation of each module's Gaussian prediction (Eq. 4). Calibrated: 0.3.
    pub sigma: f32,
    /// α_g, the gating step size (Eq. 9). Calibrated per scale (`Scale::learner`); the
    /// default is the paper scale's.
    pub gating_rate: f32,
    /// α_b, the bias step size (Eq. 10). Calibrated per scale (`Scale::learner`); the default
    /// is the paper scale's.
    pub bias_rate: f32,
    /// β at the first trial of phase 1 (Eq. 2). Calibrated.
    pub beta_start: f32,
    /// β at the end of phase 1, reached geometrically over its trials, and held in phase 2.
    /// Calibrated.
    pub beta_end: f32,
    /// Initial Q weights are uniform in (−init_weight, init_weight): this breaks the symmetry
    /// between modules. Calibrated.
    pub init_weight: f32,
    /// σ_N of the sensor noise added to every observed component; 0 for none. Default 0
    /// (the `noise` ablation: 0.125).
    pub sensor_noise: f32,
    /// Which parts learn in which steps (the paper's §3.2 and §6.3 modifications of Singh's
    /// rules). Default: the paper's.
    #[serde(default)]
    pub rules: Rules,
    /// When the stochastic switch draws sel (SPEC §4, step 1): `step`, from g(τ, u) at every
    /// step; `stage`, at a trial's start and whenever the augmenting bits change, the module
    /// held through the stage otherwise. Both are literal readings of the paper, whose switch
    /// depends only on "the task command and augmenting bits". Default `step`.
    #[serde(default)]
    pub selection: Selection,
}

/// When the stochastic switch draws the module that controls the arm (SPEC §4, step 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Selection {
    /// sel(t+1) drawn from g(τ, u') at every step that does not terminate.
    #[default]
    Step,
    /// sel(t+1) = sel(t) while u' = u; drawn from g(τ, u') when the bits change (and at a
    /// trial's start, from g(τ, 0)).
    Stage,
}

impl Selection {
    /// Whether a step from bits `augm` to `next_augm` keeps its module.
    #[inline(always)]
    pub fn holds(self, augm: u8, next_augm: u8) -> bool {
        self == Selection::Stage && augm == next_augm
    }
}

/// When each part of the architecture learns. Singh (1992) applied Eqs. 8–10 at every step
/// to every module, the gating and the bias; the paper modifies that in four ways, each a
/// switch here (all on by default; all off is Singh's rules, the `singh-rules` preset).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rules {
    /// §3.2 (1): in a composite task the Q-modules do not learn in a step that changes the
    /// augmenting bits (the bias has not converged yet). Default true.
    pub q_skips_arrivals: bool,
    /// §3.2 (2): the bias learns only in steps that change the augmenting bits. Default true.
    pub bias_only_at_arrivals: bool,
    /// §6.3: in phase 2 the Q-modules are frozen. Default true.
    pub phase2_freezes_q: bool,
    /// §6.3: in phase 2 the gating and the bias learn only in steps that change the
    /// augmenting bits (an elemental task's arrival included). Default true.
    pub phase2_arrivals_only: bool,
}

impl Default for Rules {
    fn default() -> Self {
        Self { q_skips_arrivals: true, bias_only_at_arrivals: true, phase2_freezes_q: true, phase2_arrivals_only: true }
    }
}

/// How the Q-values of a (task, augm) are represented.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Architecture {
    /// Compositional Q-learning: M shared Q-modules chosen by the gating, offsets in the bias.
    #[default]
    Cql,
    /// Singh's one-for-one architecture (the paper's §9): every (task, augm) a task passes
    /// through has a Q-module of its own, learnt by one-step Q-learning over the augmented
    /// state at every step of both phases (the gating and bias rules have nothing to apply
    /// to), with the same payoffs, step size α_Q/σ² and exploration.
    Monolithic,
    /// A reward machine told the decomposition (Toro Icarte et al. 2018, 2022): its states
    /// are "reach D_k", one Q-module per destination k, and the module in control is the
    /// current subtask's destination, from the task's sequence and the augmenting bits (no
    /// gating, no bias). Counterfactual experience (CRM): every step updates every module
    /// by one-step Q-learning with that module's own payoff and termination — an entry into
    /// D_k is module k's arrival, a collision everyone's end — at the step α_Q/σ². The
    /// rules' phase-2 freeze of the Q-modules applies; nothing else of them has a part to
    /// act on.
    RewardMachine,
}

impl Architecture {
    /// Whether a gating module chooses the module in control (and a bias absorbs the
    /// offsets): `cql` only. The others are told it by the row.
    pub fn gated(self) -> bool {
        self == Architecture::Cql
    }

    /// Its name in files (`cql`, `monolithic`, `reward-machine`).
    pub fn name(self) -> &'static str {
        match self {
            Architecture::Cql => "cql",
            Architecture::Monolithic => "monolithic",
            Architecture::RewardMachine => "reward-machine",
        }
    }
}

/// The paper scale's calibrated set (`Scale::learner` gives its reasons and sources).
impl Default for LearnerConfig {
    fn default() -> Self {
        Self {
            architecture: Architecture::Cql,
            modules: 3,
            alpha_q: 0.027,
            sigma: 0.3,
            gating_rate: 0.0035,
            bias_rate: 0.0014,
            beta_start: 20.0,
            beta_end: 200.0,
            init_weight: 0.01,
            sensor_noise: 0.0,
            rules: Rules::default(),
            selection: Selection::Step,
        }
    }
}

/// Largest number of Q-modules of the `cql` architecture (fixed-size arrays in the update).
pub const MAX_MODULES: usize = 8;

/// Largest number of Q-modules of the `monolithic` architecture (one per (task, stage)).
pub const MAX_MONOLITHIC_MODULES: usize = 64;

/// A learner parameter out of range: names it and its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("learner.{field} {message}, got {value}")]
pub struct ConfigError {
    pub field: &'static str,
    pub message: &'static str,
    pub value: f64,
}

impl LearnerConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        let err = |field, message, value: f64| Err(ConfigError { field, message, value });
        if self.modules == 0 || self.modules > MAX_MODULES {
            return err("modules", "must be between 1 and 8", self.modules as f64);
        }
        let positive = [
            ("alpha_q", self.alpha_q),
            ("sigma", self.sigma),
            ("gating_rate", self.gating_rate),
            ("bias_rate", self.bias_rate),
            ("beta_start", self.beta_start),
            ("beta_end", self.beta_end),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return err(field, "must be positive and finite", v as f64);
            }
        }
        for (field, v) in [("init_weight", self.init_weight), ("sensor_noise", self.sensor_noise)] {
            if !(v.is_finite() && v >= 0.0) {
                return err(field, "must be non-negative and finite", v as f64);
            }
        }
        Ok(())
    }
}
