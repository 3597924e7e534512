//! What a training run is: the arm, the world, the learner's parameters, the rewards, the
//! tasks and the schedule (SPEC §4.1–§4.2), as one serialisable value. A variant of the
//! experiment (an ablation, a comparison) is a different value, never a different code
//! path: a built-in preset ([`presets`]) or a plan file's variant ([`variant`]) is the
//! baseline with overrides, applied by their paths in `manifest.json` (`--set`).

pub mod presets;
pub mod variant;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::arm::{ArmParams, World};
use crate::cmac::{Resolution, ACTIONS};
use crate::learner::{LearnerConfig, Phase};
use crate::tasks::{self, Rewards, StepLimits, Task};

pub use variant::{PlanFile, Variant};

/// Which tasks phase 1 presents.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PhaseTasks {
    /// The elemental tasks only (the paper's schedule).
    #[default]
    Elemental,
    /// Every task, composites included, from the first cycle (the `all-tasks` preset).
    All,
}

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
    /// The tasks of phase 1. Default `elemental`; phase 2 always presents every task.
    #[serde(default)]
    pub phase1_tasks: PhaseTasks,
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

/// `"paper"` or `"quick"`, as [`Scale::name`] writes them.
impl std::str::FromStr for Scale {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        [Scale::Paper, Scale::Quick].into_iter().find(|k| k.name() == s).ok_or_else(|| format!("scale {s:?}: paper or quick"))
    }
}

impl Scale {
    pub fn name(self) -> &'static str {
        match self {
            Scale::Paper => "paper",
            Scale::Quick => "quick",
        }
    }

    /// The learner's parameters at this scale: one set shared by every preset (SPEC §4.2),
    /// chosen on calibration seeds (1000 and up), never the reported ones. σ = 0.3 everywhere;
    /// the rates are per scale because their time constants are counted in trials and the
    /// quick schedule has 17× fewer in phase 1:
    ///
    /// - paper: α_Q = 0.027 (α_Q/σ² = 0.3), α_g = 0.0035, α_b = 0.0014 (α_b/α_g = 0.4), the
    ///   per-step switch, picked on selection seeds 1004–1019 with claim 8 among the
    ///   constraints (`experiments/calibration/candidates/ratio-0.4/confirmation/` is those
    ///   seeds' table, not an independent check) and pre-registered for the fresh report
    ///   (`experiments/records/PREREGISTRATION.md`); the search and the sets that failed are
    ///   in `experiments/calibration/`. α_g 0.03,
    ///   α_b 0.005 diverges at cycle 15, where the paper says 50–75
    ///   (`experiments/archive/records-0.03/`);
    /// - quick: α_Q = 0.063 (α_Q/σ² = 0.7), α_g = 0.05, α_b = 0.02 (`experiments/calibration/
    ///   rounds/`): its gating diverges at cycles 22–25 of 60 (37–42 % of phase 1; the
    ///   paper's window is 25–38 %); the paper scale's rates do not diverge within 60 cycles
    ///   of 1,000 trials (`experiments/calibration/probes/quick-scale.toml`).
    ///
    /// A bias rate well below the gating rate is what lets six modules decompose: with
    /// α_b ≥ α_g the last stage's bias absorbs the reward while that stage's gating is still
    /// undecided, and the gating then turns away from the right module.
    pub fn learner(self) -> LearnerConfig {
        match self {
            Scale::Paper => LearnerConfig::default(),
            Scale::Quick => LearnerConfig { alpha_q: 0.063, gating_rate: 0.05, bias_rate: 0.02, ..LearnerConfig::default() },
        }
    }

    pub fn schedule(self) -> Schedule {
        let (trials_per_cycle, cycles_elemental, cycles_composite) = match self {
            Scale::Paper => (5000, 200, 100),
            Scale::Quick => (1000, 60, 20),
        };
        Schedule { trials_per_cycle, cycles_elemental, cycles_composite, arms: 1, phase1_tasks: PhaseTasks::Elemental }
    }
}

/// The paper's action set A: 11 position changes, rad (SPEC §1.3).
pub const PAPER_ACTIONS: [f32; ACTIONS] = [-0.4, -0.2, -0.1, -0.05, -0.025, 0.0, 0.025, 0.05, 0.1, 0.2, 0.4];

fn paper_actions() -> [f32; ACTIONS] {
    PAPER_ACTIONS
}

/// Everything that defines a learner's training, except its seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// The variant's name: a preset's, or the one a plan file gives. It names the variant's
    /// run directories and its rows in `summary.csv`.
    #[serde(alias = "ablation")]
    pub variant: String,
    /// The built-in preset the variant starts from (its name, for a preset itself).
    #[serde(default)]
    pub preset: String,
    pub arm: ArmParams,
    pub world: World,
    pub learner: LearnerConfig,
    /// The CMAC's resolution (SPEC §3). Default: the paper's Δp = 0.125 rad, Δv = 1 rad/s.
    #[serde(default)]
    pub cmac: Resolution,
    /// Rewards and the cost per step (SPEC §2). Default: the paper's.
    #[serde(default)]
    pub rewards: Rewards,
    /// Step limits per trial (SPEC §2). Default: 100, 250, 400.
    #[serde(default)]
    pub step_limits: StepLimits,
    /// The action set A of each joint, rad. Default: the paper's 11 position changes.
    #[serde(default = "paper_actions")]
    pub actions: [f32; ACTIONS],
    pub schedule: Schedule,
    /// The elemental tasks (T1–T3: one per destination).
    pub elemental: Vec<Task>,
    /// The composites added in phase 2.
    pub composite: Vec<Task>,
    /// Held-out start states per task for the greedy success rate (the same for every seed
    /// and variant).
    pub eval_starts: usize,
}

/// Largest sizes accepted, checked before anything is allocated.
pub mod limits {
    /// Trials per cycle.
    pub const TRIALS_PER_CYCLE: u32 = 10_000_000;
    /// Cycles of both phases together.
    pub const CYCLES: u32 = 100_000;
    /// Arms per learner.
    pub const ARMS: usize = 4096;
    /// Held-out start states per task.
    pub const EVAL_STARTS: usize = 1_000_000;
    /// Composite tasks (there are 12 sequences of two or three distinct elemental tasks).
    pub const COMPOSITES: usize = 12;
}

/// An experiment that cannot run, or an override that cannot be applied: names the field.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Arm(#[from] crate::arm::ParamError),
    #[error(transparent)]
    World(#[from] crate::arm::world::WorldError),
    #[error(transparent)]
    Learner(#[from] crate::learner::ConfigError),
    #[error(transparent)]
    Resolution(#[from] crate::cmac::index::ResolutionError),
    #[error(transparent)]
    WorldProblem(#[from] crate::arm::analysis::WorldProblem),
    #[error("{field} {message}")]
    Invalid { field: String, message: String },
    #[error("set {key}: no such parameter (see manifest.json's \"experiment\" for the names)")]
    NoSuchParameter { key: String },
    #[error("set {key}={value}: {message}")]
    BadValue { key: String, value: String, message: String },
    #[error("set {0}: expected KEY=VALUE")]
    NotKeyValue(String),
    #[error("unknown preset {name:?}; the presets are {known}")]
    UnknownPreset { name: String, known: String },
    #[error("plan file {path}: {message}")]
    Plan { path: String, message: String },
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> ExperimentError {
    ExperimentError::Invalid { field: field.into(), message: message.into() }
}

/// A value as shown in a message: on one line (a control character escaped, `\n`), and cut
/// when long.
pub(crate) fn shown(text: &str) -> String {
    const MAX: usize = 80;
    let text = crate::arm::world::one_line(text);
    if text.chars().count() <= MAX {
        text
    } else {
        format!("{}… ({} characters)", text.chars().take(MAX).collect::<String>(), text.chars().count())
    }
}

impl Experiment {
    /// The baseline at a scale, with the SPEC's arm and world.
    pub fn baseline(scale: Scale) -> Self {
        let learner = scale.learner();
        Experiment {
            variant: "baseline".into(),
            preset: "baseline".into(),
            arm: ArmParams::default(),
            world: World::default(),
            learner,
            cmac: Resolution::default(),
            rewards: Rewards::default(),
            step_limits: StepLimits::default(),
            actions: PAPER_ACTIONS,
            schedule: scale.schedule(),
            elemental: tasks::elemental(),
            composite: tasks::paper_composites(),
            eval_starts: 500,
        }
    }

    /// The built-in preset `name` at a scale: the baseline with the preset's overrides.
    pub fn preset(name: &str, scale: Scale) -> Result<Self, ExperimentError> {
        let preset = presets::find(name)?;
        let mut e = Self::baseline(scale);
        for (key, value) in &preset.set {
            e.set_value(key, value.clone())?;
        }
        e.variant = preset.name.clone();
        e.preset = preset.name.clone();
        Ok(e)
    }

    /// A plan file's variant at a scale: its preset with its own overrides.
    pub fn of_variant(v: &Variant, scale: Scale) -> Result<Self, ExperimentError> {
        let mut e = Self::preset(&v.preset, scale)?;
        for (key, value) in &v.set {
            e.set_value(key, value.clone())?;
        }
        e.variant = v.name.clone();
        Ok(e)
    }

    /// Every task, elemental first: the learner's task indices.
    pub fn tasks(&self) -> Vec<Task> {
        self.elemental.iter().chain(&self.composite).cloned().collect()
    }

    /// The gating rows, in the order of every per-row column of `metrics.csv`: each task's
    /// (index, name, augm) for every stage it passes through, tasks in learner order.
    pub fn gating_rows(&self) -> Vec<(usize, String, u8)> {
        self.tasks().iter().enumerate().flat_map(|(i, t)| t.stage_augms().into_iter().map(move |u| (i, t.name.clone(), u))).collect()
    }

    /// The indices of the tasks presented in `phase`.
    pub fn tasks_in(&self, phase: Phase) -> std::ops::Range<usize> {
        match (phase, self.schedule.phase1_tasks) {
            (Phase::One, PhaseTasks::Elemental) => 0..self.elemental.len(),
            _ => 0..self.elemental.len() + self.composite.len(),
        }
    }

    /// The Q-modules of a learner of this experiment (M, or one per (task, stage) for the
    /// `monolithic` architecture).
    pub fn modules(&self) -> usize {
        crate::learner::module_count(&self.learner, &self.tasks())
    }

    /// The index among the elemental tasks of the one that reaches destination `dest`.
    pub fn elemental_index(&self, dest: u8) -> Option<usize> {
        self.elemental.iter().position(|t| t.stages == [dest])
    }

    /// Checks everything a run needs, before any work or allocation: the arm, the world, the
    /// learner, the CMAC, the rewards, the tasks, the schedule and every size.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        self.arm.validate()?;
        self.world.validate()?;
        self.learner.validate()?;
        self.cmac.validate(self.world.theta1_range, self.world.theta2_range)?;
        self.validate_rewards()?;
        self.validate_tasks()?;
        let used = self.tasks().iter().flat_map(|t| t.stages.clone()).fold(0u8, |m, d| m | (1 << d));
        crate::arm::analysis::check_for_training(&self.arm, &self.world, used)?;
        let s = &self.schedule;
        for (name, v, max) in [
            ("schedule.trials_per_cycle", s.trials_per_cycle as u64, limits::TRIALS_PER_CYCLE as u64),
            ("schedule.arms", s.arms as u64, limits::ARMS as u64),
            ("eval_starts", self.eval_starts as u64, limits::EVAL_STARTS as u64),
        ] {
            if v == 0 {
                return Err(invalid(name, "must be at least 1"));
            }
            if v > max {
                return Err(invalid(name, format!("is {v}, more than the limit of {max}")));
            }
        }
        let cycles = s.cycles_elemental as u64 + s.cycles_composite as u64;
        if cycles == 0 {
            return Err(invalid("schedule.cycles_elemental + schedule.cycles_composite", "must be at least 1"));
        }
        if cycles > limits::CYCLES as u64 {
            return Err(invalid(
                "schedule.cycles_elemental + schedule.cycles_composite",
                format!("is {cycles}, more than the limit of {}", limits::CYCLES),
            ));
        }
        Ok(())
    }

    fn validate_rewards(&self) -> Result<(), ExperimentError> {
        let r = &self.rewards;
        for (field, v) in [
            ("arrival_base", r.arrival_base),
            ("arrival_bonus", r.arrival_bonus),
            ("collision_rate", r.collision_rate),
            ("collision_cap", r.collision_cap),
            ("speed_limit", r.speed_limit),
            ("overspeed_penalty", r.overspeed_penalty),
            ("step_cost", r.step_cost),
        ] {
            if !v.is_finite() || v.abs() > 1e3 {
                return Err(invalid(format!("rewards.{field}"), format!("must be finite and at most 1000 in magnitude, got {v}")));
            }
        }
        if r.speed_limit <= 0.0 {
            return Err(invalid("rewards.speed_limit", format!("must be positive, got {}", r.speed_limit)));
        }
        for (k, a) in self.actions.iter().enumerate() {
            if !a.is_finite() || a.abs() > std::f32::consts::PI {
                return Err(invalid(format!("actions[{k}]"), format!("must be a finite position change of at most π rad, got {a}")));
            }
        }
        let l = &self.step_limits;
        for (field, v) in [("one", l.one), ("two", l.two), ("three", l.three)] {
            if v == 0 || v > 1_000_000 {
                return Err(invalid(format!("step_limits.{field}"), format!("must be between 1 and 1000000, got {v}")));
            }
        }
        Ok(())
    }

    fn validate_tasks(&self) -> Result<(), ExperimentError> {
        if self.elemental.is_empty() {
            return Err(invalid("elemental", "must list at least one elemental task"));
        }
        for (k, t) in self.elemental.iter().enumerate() {
            if t.is_composite() {
                return Err(invalid(format!("elemental[{k}]"), format!("{} is a composite task", t.name)));
            }
        }
        if self.composite.len() > limits::COMPOSITES {
            return Err(invalid(
                "composite",
                format!("lists {} tasks; there are only {} composites", self.composite.len(), limits::COMPOSITES),
            ));
        }
        for (k, t) in self.composite.iter().enumerate() {
            if !t.is_composite() {
                return Err(invalid(format!("composite[{k}]"), format!("{} is an elemental task", t.name)));
            }
            if let Some(&d) = t.stages.iter().find(|&&d| self.elemental_index(d).is_none()) {
                return Err(invalid(
                    format!("composite[{k}]"),
                    format!("{} has subtask T{} which is not among the elemental tasks", t.name, d + 1),
                ));
            }
        }
        let all = self.tasks();
        for (k, t) in all.iter().enumerate() {
            if all[..k].contains(t) {
                return Err(invalid("elemental/composite", format!("{} is listed twice", t.name)));
            }
        }
        if self.modules() > crate::learner::MAX_MONOLITHIC_MODULES {
            return Err(invalid(
                "learner.architecture",
                format!(
                    "monolithic with these tasks needs {} Q-modules, more than {}",
                    self.modules(),
                    crate::learner::MAX_MONOLITHIC_MODULES
                ),
            ));
        }
        Ok(())
    }

    /// Sets one field by its dotted path (`learner.alpha_q`, `schedule.arms`, `world.tolerance`)
    /// to a JSON value written as text (a bare word is taken as a string). The result is
    /// validated; on error nothing changes.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), ExperimentError> {
        let parsed = serde_json::from_str(value).unwrap_or_else(|_| serde_json::Value::String(value.into()));
        self.set_value(key, parsed).map_err(|e| match e {
            ExperimentError::BadValue { key, message, .. } => ExperimentError::BadValue { key, value: shown(value), message },
            other => other,
        })
    }

    /// Sets one field by its dotted path to `value`; validated, nothing changes on error.
    pub fn set_value(&mut self, key: &str, value: serde_json::Value) -> Result<(), ExperimentError> {
        let mut tree = serde_json::to_value(&*self).expect("an experiment serialises");
        let mut at = &mut tree;
        for part in key.split('.') {
            at = match at {
                serde_json::Value::Object(map) => map.get_mut(part),
                serde_json::Value::Array(list) => part.parse::<usize>().ok().and_then(|i| list.get_mut(i)),
                _ => None,
            }
            .ok_or_else(|| ExperimentError::NoSuchParameter { key: shown(key) })?;
        }
        let text = value.to_string();
        *at = value;
        let bad = |message: String| ExperimentError::BadValue { key: shown(key), value: shown(&text), message };
        let updated: Experiment = serde_json::from_value(tree).map_err(|e| bad(e.to_string()))?;
        updated.validate().map_err(|e| bad(e.to_string()))?;
        *self = updated;
        Ok(())
    }

    /// The fields in which this experiment differs from `other`, as (path, other's value,
    /// this one's value), leaves only, in document order; the names are left out.
    pub fn differences(&self, other: &Experiment) -> Vec<(String, String, String)> {
        let strip = |e: &Experiment| {
            // Through text, so that f32 fields read back as the short decimals files show.
            let text = serde_json::to_string(e).expect("an experiment serialises");
            let mut v: serde_json::Value = serde_json::from_str(&text).expect("it parses back");
            let map = v.as_object_mut().expect("an object");
            map.remove("variant");
            map.remove("preset");
            v
        };
        value_differences(&strip(other), &strip(self))
    }
}

/// The leaves in which JSON value `a` differs from `b`, as (path, a's value, b's value), in
/// document order (a key one side lacks is "(absent)" there).
pub fn value_differences(a: &serde_json::Value, b: &serde_json::Value) -> Vec<(String, String, String)> {
    fn walk(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<(String, String, String)>) {
        use serde_json::Value::Object;
        match (a, b) {
            (Object(x), Object(y)) => {
                let join = |k: &str| if path.is_empty() { k.to_string() } else { format!("{path}.{k}") };
                for (k, va) in x {
                    match y.get(k) {
                        Some(vb) => walk(&join(k), va, vb, out),
                        None => out.push((join(k), va.to_string(), "(absent)".into())),
                    }
                }
                for (k, vb) in y.iter().filter(|(k, _)| !x.contains_key(*k)) {
                    out.push((join(k), "(absent)".into(), vb.to_string()));
                }
            }
            _ if a != b => out.push((path.to_string(), a.to_string(), b.to_string())),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk("", a, b, &mut out);
    out
}

/// What a command line changes in every variant it trains: the schedule's sizes, the held-out
/// starts, the world and `--set` overrides (applied in that order, after the variant's own).
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub trials_per_cycle: Option<u32>,
    pub cycles_elemental: Option<u32>,
    pub cycles_composite: Option<u32>,
    pub arms: Option<usize>,
    pub eval_starts: Option<usize>,
    /// A world file (TOML).
    pub world: Option<PathBuf>,
    /// `KEY=VALUE` overrides by path.
    pub sets: Vec<String>,
}

impl Overrides {
    /// Applies the overrides to `exp` and validates the result.
    pub fn apply(&self, exp: &mut Experiment) -> Result<(), ExperimentError> {
        let s = &mut exp.schedule;
        s.trials_per_cycle = self.trials_per_cycle.unwrap_or(s.trials_per_cycle);
        s.cycles_elemental = self.cycles_elemental.unwrap_or(s.cycles_elemental);
        s.cycles_composite = self.cycles_composite.unwrap_or(s.cycles_composite);
        s.arms = self.arms.unwrap_or(s.arms);
        exp.eval_starts = self.eval_starts.unwrap_or(exp.eval_starts);
        if let Some(path) = &self.world {
            exp.world = World::load(path)?;
        }
        for kv in &self.sets {
            let (key, value) = kv.split_once('=').ok_or_else(|| ExperimentError::NotKeyValue(shown(kv)))?;
            exp.set(key, value)?;
        }
        exp.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_changes_a_field_and_names_bad_ones() {
        let mut e = Experiment::baseline(Scale::Quick);
        e.set("learner.alpha_q", "0.5").unwrap();
        assert_eq!(e.learner.alpha_q, 0.5);
        e.set("schedule.arms", "4").unwrap();
        assert_eq!(e.schedule.arms, 4);
        let msg = |r: Result<(), ExperimentError>| r.unwrap_err().to_string();
        assert!(msg(e.set("learner.qrate", "0.5")).contains("no such parameter"));
        assert!(msg(e.set("learner.sigma", "-1")).contains("learner.sigma"));
        assert!(msg(e.set("schedule.trials_per_cycle", "0")).contains("trials_per_cycle"));
        assert!(msg(e.set("learner.modules", "x")).contains("learner.modules=x"));
        assert!(msg(e.set("elemental", "[]")).contains("at least one elemental task"));
        assert!(msg(e.set("composite.0", "\"T1T4\"")).contains("T1T4"));
        assert!(msg(e.set("elemental", "[\"T1\", \"T2\"]")).contains("T3 which is not among the elemental tasks"));
        assert!(msg(e.set("eval_starts", "1000000000000")).contains("limit"));
        assert_eq!(e.learner.alpha_q, 0.5, "a failed --set changes nothing");
    }

    #[test]
    fn differences_name_the_changed_leaves() {
        let base = Experiment::baseline(Scale::Quick);
        let mut e = base.clone();
        e.set("learner.sensor_noise", "0.05").unwrap();
        e.set("world.tolerance", "0.05").unwrap();
        e.variant = "other".into();
        let d: Vec<String> = e.differences(&base).into_iter().map(|(p, _, _)| p).collect();
        assert_eq!(d, vec!["world.tolerance", "learner.sensor_noise"]);
    }

    #[test]
    fn old_manifests_with_ablation_and_task_objects_still_read() {
        let mut v = serde_json::to_value(Experiment::baseline(Scale::Quick)).unwrap();
        let map = v.as_object_mut().unwrap();
        map.remove("variant");
        map.remove("preset");
        map.remove("rewards");
        map.remove("cmac");
        map.insert("ablation".into(), "baseline".into());
        map.insert(
            "elemental".into(),
            serde_json::json!([{"name": "T1", "stages": [0]}, {"name": "T2", "stages": [1]}, {"name": "T3", "stages": [2]}]),
        );
        let e: Experiment = serde_json::from_value(v).unwrap();
        assert_eq!(e.variant, "baseline");
        assert_eq!(e.elemental, tasks::elemental());
        assert_eq!(e.rewards, Rewards::default());
    }
}
