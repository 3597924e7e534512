//! Every learner parameter in one place (SPEC §4: "learner parameters, not constants").

use serde::{Deserialize, Serialize};

/// The CQ-L learner's parameters. Defaults marked "calibrated" were chosen by the
/// experiment in `experiments/calibration/`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerConfig {
    /// Q-modules M. Default 3.
    pub modules: usize,
    /// α_Q / σ²: the step size of Eq. 8 on a CMAC output (times the posterior h_i).
    /// Calibrated; set per scale (`Scale::q_rate`: 0.3 at the paper's, 0.7 at the quick one).
    pub q_rate: f32,
    /// σ, the standard deviation of each module's Gaussian prediction (Eq. 4). Calibrated.
    pub sigma: f32,
    /// α_g, the gating step size (Eq. 9). Calibrated; set per scale (`Scale::gating_rate`:
    /// 0.002 at the paper's, 0.02 at the quick one).
    pub gating_rate: f32,
    /// α_b, the bias step size (Eq. 10). Calibrated.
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

impl Default for LearnerConfig {
    fn default() -> Self {
        Self {
            modules: 3,
            q_rate: 0.3,
            sigma: 0.2,
            gating_rate: 0.002,
            bias_rate: 0.1,
            beta_start: 20.0,
            beta_end: 200.0,
            init_weight: 0.01,
            sensor_noise: 0.0,
            rules: Rules::default(),
        }
    }
}

/// Largest number of Q-modules supported (fixed-size arrays in the update).
pub const MAX_MODULES: usize = 8;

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
            ("q_rate", self.q_rate),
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
