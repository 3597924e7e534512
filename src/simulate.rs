//! `cqlarm simulate`: physics only. Reads a JSON case (arm parameters, an initial state,
//! per-period commands, an optional world) and yields one line per control period with the
//! state after it; period 0 is the initial state.
//!
//! Case format (every `arm` field optional, defaulting to the SPEC's values):
//! `{"arm": {"l1", "l2", "m1", "m2", "lc1", "lc2", "i1", "i2", "g", "k1": [j1, j2],
//! "k2": [j1, j2], "control_period", "substep"}, "initial": [θ1, θ̇1, θ2, θ̇2],
//! "commands": [[Δθ1, Δθ2], ...], "world": false | true | "path.toml"}`.
//! Without a world (`false`, the default) there are no obstacles, joint ranges or events.
//! With one (`true` is the built-in default world), collisions and arrival at any of the
//! three destinations are checked after every substep, and the first event ends the run.
//! A relative world path is looked up beside the case file, then in the current directory.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::arm::lanes::{ArmBatch, LaneKernel};
use crate::arm::world::WorldError;
use crate::arm::{reference, ArmParams, Event, ParamError, World};

/// A physics case, as read from JSON.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    #[serde(default)]
    pub arm: ArmParams,
    /// [θ1, θ̇1, θ2, θ̇2]; lengths are checked after parsing for a clearer message.
    pub initial: Vec<f64>,
    /// [Δθ1, Δθ2] per period.
    pub commands: Vec<Vec<f64>>,
    #[serde(default)]
    pub world: WorldChoice,
}

/// `"world": false | true | "path.toml"`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum WorldChoice {
    Enabled(bool),
    File(PathBuf),
}

impl Default for WorldChoice {
    fn default() -> Self {
        WorldChoice::Enabled(false)
    }
}

/// Which implementation steps the case.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Precision {
    /// The scalar f64 reference (default).
    F64,
    /// The batched f32 kernel with a batch of one.
    F32,
}

/// What is wrong with a case: one line naming the problem.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    #[error("cannot read case file {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("case file {path}: {message}")]
    Json { path: String, message: String },
    #[error("case file {path}: {source}")]
    Param { path: String, source: ParamError },
    #[error("case file {path}: {field} must be finite and within f32's range (±3.4e38, what the lane kernel holds), got {value}")]
    NotFinite { path: String, field: String, value: f64 },
    #[error("case file {path}: {field} has {got} values, expected {expected} ({what})")]
    Length { path: String, field: String, got: usize, expected: usize, what: &'static str },
    #[error(transparent)]
    World(#[from] WorldError),
}

/// A case ready to run: validated parameters and the world, if any.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub arm: ArmParams,
    pub initial: [f64; 4],
    pub commands: Vec<[f64; 2]>,
    pub world: Option<World>,
}

/// Reads and validates a case file (`-` reads standard input).
pub fn load(path: &Path) -> Result<Loaded, CaseError> {
    let shown = crate::experiment::shown(&path.display().to_string());
    let text = if path == Path::new("-") { std::io::read_to_string(std::io::stdin()) } else { std::fs::read_to_string(path) }
        .map_err(|source| CaseError::Read { path: shown.clone(), source })?;
    let base = path.parent().filter(|_| path != Path::new("-"));
    parse(&text, &shown, base)
}

/// Parses and validates a case; `base` is where a relative world path is looked up first.
pub fn parse(text: &str, shown: &str, base: Option<&Path>) -> Result<Loaded, CaseError> {
    let case: Case = serde_json::from_str(text).map_err(|e| CaseError::Json { path: shown.into(), message: e.to_string() })?;
    case.arm.validate().map_err(|source| CaseError::Param { path: shown.into(), source })?;
    let checked = |field: String, values: &[f64], what: &'static str| -> Result<(), CaseError> {
        let expected = if what.starts_with('[') { what.matches(',').count() + 1 } else { 0 };
        if values.len() != expected {
            return Err(CaseError::Length { path: shown.into(), field, got: values.len(), expected, what });
        }
        match values.iter().enumerate().find(|(_, v)| !(v.is_finite() && v.abs() <= f32::MAX as f64)) {
            Some((k, v)) => Err(CaseError::NotFinite { path: shown.into(), field: format!("{field}[{k}]"), value: *v }),
            None => Ok(()),
        }
    };
    checked("initial".into(), &case.initial, "[θ1, θ̇1, θ2, θ̇2]")?;
    for (p, c) in case.commands.iter().enumerate() {
        checked(format!("commands[{p}]"), c, "[Δθ1, Δθ2]")?;
    }
    let world = match &case.world {
        WorldChoice::Enabled(false) => None,
        WorldChoice::Enabled(true) => Some(World::default()),
        WorldChoice::File(file) => {
            let beside = base.map(|b| b.join(file)).filter(|p| file.is_relative() && p.exists());
            Some(World::load(beside.as_deref().unwrap_or(file))?)
        }
    };
    Ok(Loaded {
        arm: case.arm,
        initial: [case.initial[0], case.initial[1], case.initial[2], case.initial[3]],
        commands: case.commands.iter().map(|c| [c[0], c[1]]).collect(),
        world,
    })
}

/// One output line: `{"period": k, "state": [...], "event": null | {...}}`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Line {
    pub period: usize,
    pub state: [f64; 4],
    pub event: Option<EventLine>,
}

/// An event as printed; links and destinations are numbered from 1 as in the paper.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventLine {
    /// The link involved (1 when both links collide at the same substep).
    Collision {
        link: u8,
    },
    Arrival {
        destination: u8,
    },
    NonFinite,
}

impl From<Event> for EventLine {
    fn from(e: Event) -> Self {
        match e {
            Event::Collision(c) => EventLine::Collision { link: if c.link1 { 1 } else { 2 } },
            Event::Arrival { destination } => EventLine::Arrival { destination: destination + 1 },
            Event::NonFinite => EventLine::NonFinite,
        }
    }
}

/// Every destination ends a simulated run.
const ALL_DESTINATIONS: u8 = 0b111;

/// Runs the case, handing each line to `emit` as soon as it is known. The run stops after
/// the first event.
pub fn run(case: &Loaded, precision: Precision, mut emit: impl FnMut(&Line)) {
    let mut state = case.initial;
    emit(&Line { period: 0, state, event: None });
    let world = case.world.as_ref();
    let mask = if world.is_some() { ALL_DESTINATIONS } else { 0 };
    let kernel = LaneKernel::new(&case.arm, world);
    let mut batch = ArmBatch::new(1);
    for (k, command) in case.commands.iter().enumerate() {
        let event = match precision {
            Precision::F64 => {
                let period = reference::control_period(&case.arm, world, &state, *command, mask);
                state = period.state;
                period.event
            }
            Precision::F32 => {
                batch.set_state(0, state.map(|v| v as f32));
                batch.cmd1[0] = command[0] as f32;
                batch.cmd2[0] = command[1] as f32;
                batch.arrival_mask[0] = mask;
                kernel.step(&mut batch);
                state = batch.state(0).map(f64::from);
                Event::from_code(batch.event[0])
            }
        };
        emit(&Line { period: k + 1, state, event: event.map(EventLine::from) });
        if event.is_some() {
            return;
        }
    }
}
