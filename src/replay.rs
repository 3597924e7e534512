//! A learner's greedy episodes as an animation (`cqlarm render`): the run directory's
//! learner (its checkpoint, read with `eval`'s validation) or the same learner before
//! training, run greedily from the held-out starts that `eval` uses, one frame per control
//! period, the links and the trail in the colour of the Q-module the gating chose.
//!
//! The episodes are `eval`'s own trials (`engine::eval::evaluate_task`, which records who
//! was in control of every step), so an episode shown as reaching its destination is one
//! that `eval` counts as a success.

use std::path::{Path, PathBuf};

use crate::arm::world::forward_kinematics;
use crate::engine::eval::{evaluate_task_cpu, TaskEval};
use crate::engine::Run;
use crate::experiment::Experiment;
use crate::learner::Learner;
use crate::render::{Frame, Painter, Style, StyleError, TrailPoint, View};
use crate::rundir::{atomic::write_with, OutputError, RunDir};

/// Which learner an animation shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The run's checkpoint: the learner at its last completed cycle.
    End,
    /// The same seed's learner at cycle 0, before any training.
    Untrained,
    /// Cycle 0 on the left and the checkpoint on the right, the same starts side by side.
    Both,
}

/// What to animate.
#[derive(Clone, Debug)]
pub struct Request {
    pub run_dir: PathBuf,
    /// The task's name (`C1`, `T2`, …); default the experiment's first composite, else its
    /// first task.
    pub task: Option<String>,
    /// Episodes, one after another.
    pub episodes: usize,
    /// The first held-out start: episode i runs start `start + i` (`eval`'s trial of that
    /// index).
    pub start: usize,
    pub stage: Stage,
    pub style: Style,
}

/// One episode of an animation.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    pub start: usize,
    pub steps: usize,
    /// Whether the trial reached its task's last destination (eval's success).
    pub success: bool,
    /// The Q-module in control at each stage's first step (1-based, as the report counts).
    pub modules: Vec<usize>,
}

impl Stage {
    /// What a GIF's default name adds for this stage: `render-C1{suffix}.gif`.
    pub fn suffix(self) -> &'static str {
        match self {
            Stage::End => "",
            Stage::Untrained => "-untrained",
            Stage::Both => "-compare",
        }
    }
}

/// An animation's frames and what they show.
pub struct Film {
    pub task: String,
    pub stage: Stage,
    pub frames: Vec<Frame>,
    /// Per learner shown (one, or the untrained and the trained one), its episodes.
    pub episodes: Vec<Vec<Episode>>,
    /// Hundredths of a second per frame: the control period (the arm's real time).
    pub delay_cs: u16,
}

#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Style(#[from] StyleError),
    #[error("{run}: the learner was trained on {known}; it never saw task {task}")]
    Task { run: String, task: String, known: String },
    #[error("episodes must be 1 to {max}, not {got}")]
    Episodes { got: usize, max: usize },
    #[error("{0}")]
    Engine(String),
}

/// The most episodes one animation holds.
pub const MAX_EPISODES: usize = 100;

/// Frames the last state of an episode is held for (a second at 20 Hz).
const HOLD: usize = 20;

/// Runs the request's episodes and draws them.
pub fn film(req: &Request) -> Result<Film, ReplayError> {
    if req.episodes == 0 || req.episodes > MAX_EPISODES {
        return Err(ReplayError::Episodes { got: req.episodes, max: MAX_EPISODES });
    }
    let dir = RunDir::open(&req.run_dir);
    let manifest = dir.read_manifest()?;
    let mut exp = manifest.experiment.clone();
    exp.eval_starts = req.start + req.episodes;
    exp.validate().map_err(|e| ReplayError::Engine(e.to_string()))?;
    let tasks = exp.tasks();
    let ti = match &req.task {
        Some(name) => tasks.iter().position(|t| &t.name == name).ok_or_else(|| ReplayError::Task {
            run: crate::rundir::shown_path(&req.run_dir),
            task: name.clone(),
            known: tasks.iter().map(|t| t.name.as_str()).collect::<Vec<_>>().join(", "),
        })?,
        None => tasks.iter().position(|t| t.is_composite()).unwrap_or(0),
    };
    let trained = || -> Result<(Learner, u32), ReplayError> {
        let (run, _) = dir.read_checkpoint(&exp)?;
        Ok((run.learner, run.cycles_done))
    };
    let untrained = || (Run::new(&exp, manifest.seed).learner, 0u32);
    let learners = match req.stage {
        Stage::End => vec![trained()?],
        Stage::Untrained => vec![untrained()],
        Stage::Both => vec![untrained(), trained()?],
    };
    let painter = Painter::new(&exp.arm, &exp.world, req.style.clone())?;
    let mut sides = Vec::new();
    let mut episodes = Vec::new();
    for (learner, cycle) in &learners {
        let label = format!("{} seed {} cycle {}", manifest.experiment.variant, manifest.seed, cycle);
        let eval = evaluate_task_cpu(&exp, learner, ti, req.start + req.episodes).map_err(|e| ReplayError::Engine(e.to_string()))?;
        let (frames, eps) = draw(&painter, &exp, ti, &eval, req.start, &label);
        sides.push(frames);
        episodes.push(eps);
    }
    let frames = if sides.len() == 1 { sides.remove(0) } else { beside(&sides) };
    let delay_cs = (exp.arm.control_period * 100.0).round().clamp(1.0, u16::MAX as f64) as u16;
    Ok(Film { task: tasks[ti].name.clone(), stage: req.stage, frames, episodes, delay_cs })
}

/// Writes the film as an animated GIF, atomically.
pub fn write_gif(film: &Film, path: &Path) -> Result<(), OutputError> {
    write_with(path, |tmp| {
        let file = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        let mut out = std::io::BufWriter::new(file);
        crate::render::gif::write(&mut out, &film.frames, film.delay_cs).map_err(|e| e.to_string())?;
        std::io::Write::flush(&mut out).map_err(|e| e.to_string())
    })
}

impl Film {
    /// What `cqlarm render` prints once the GIF is at `out`: its frames and size, then per
    /// episode its learner, start, outcome and the Q-modules in control stage by stage.
    pub fn lines(&self, out: &Path) -> Vec<String> {
        let bytes = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
        let (w, h) = self.frames.first().map(|f| (f.width, f.height)).unwrap_or((0, 0));
        let mut lines = vec![format!("wrote {} ({} frames of {w}×{h}, {:.0} kB)", out.display(), self.frames.len(), bytes as f64 / 1e3)];
        let who: &[&str] = match self.stage {
            Stage::Both => &["untrained", "trained"],
            Stage::Untrained => &["untrained"],
            Stage::End => &["trained"],
        };
        for (name, eps) in who.iter().zip(&self.episodes) {
            for e in eps {
                let modules = e.modules.iter().map(usize::to_string).collect::<Vec<_>>().join(" → ");
                let verdict = if e.success { "reached" } else { "not reached" };
                lines.push(format!("{name} {}, start {}: {verdict} in {} steps, Q-modules {modules}", self.task, e.start, e.steps));
            }
        }
        lines
    }
}

/// The frames of the recorded trials from `start` on, each trial's last state held.
fn draw(painter: &Painter, exp: &Experiment, ti: usize, eval: &TaskEval, start: usize, label: &str) -> (Vec<Frame>, Vec<Episode>) {
    let task = &exp.tasks()[ti];
    let mut frames = Vec::new();
    let mut episodes = Vec::new();
    for (k, (states, controls)) in eval.trajectories.iter().zip(&eval.controls).enumerate().skip(start) {
        let end = |z: &[f32; 4]| forward_kinematics(&exp.arm, z[0] as f64, z[2] as f64).1;
        let success = eval.succeeded[k];
        let mut trail: Vec<TrailPoint> = vec![(end(&states[0]), None)];
        let mut modules = Vec::new();
        for (i, z) in states.iter().enumerate() {
            // Frame i shows the state after step i − 1 and who takes step i (the last frame:
            // who took the last step).
            let control = controls.get(i).or(controls.last());
            if i > 0 {
                trail.push((end(z), controls.get(i - 1).map(|c| c.module)));
            }
            if let Some(c) = controls.get(i) {
                if i == 0 || controls[i - 1].augm != c.augm {
                    modules.push(c.module + 1);
                }
            }
            let stage = control.map_or(0, |c| task.stage(c.augm));
            let target = control.and_then(|c| task.current(c.augm)).map(usize::from);
            let ending = i + 1 == states.len();
            let lines = [
                format!("{}  stage {}/{}", task.name, stage + 1, task.stages.len()),
                match (ending, control) {
                    (true, _) => (if success { "reached" } else { "not reached" }).to_string(),
                    (false, Some(c)) => format!("Q-module {}", c.module + 1),
                    (false, None) => String::new(),
                },
            ];
            let footer = [format!("{label}, start {k}")];
            let view = View { state: *z, target, module: control.map(|c| c.module), trail: &trail, lines: &lines, footer: &footer };
            let mut frame = painter.blank();
            painter.draw(&view, &mut frame);
            let hold = if ending { HOLD } else { 1 };
            for _ in 0..hold {
                frames.push(frame.clone());
            }
        }
        episodes.push(Episode { start: k, steps: controls.len(), success, modules });
    }
    (frames, episodes)
}

/// Frames of equal size side by side, left to right; a shorter film holds its last frame.
fn beside(sides: &[Vec<Frame>]) -> Vec<Frame> {
    let n = sides.iter().map(Vec::len).max().unwrap_or(0);
    let (w, h) = (sides[0][0].width, sides[0][0].height);
    let gap = 2;
    let width = w * sides.len() as u32 + gap * (sides.len() as u32 - 1);
    (0..n)
        .map(|k| {
            let mut pixels = vec![crate::render::SEPARATOR; (width * h) as usize];
            for (s, side) in sides.iter().enumerate() {
                let f = &side[k.min(side.len() - 1)];
                let x0 = s as u32 * (w + gap);
                for y in 0..h {
                    let (from, to) = ((y * w) as usize, (y * width + x0) as usize);
                    pixels[to..to + w as usize].copy_from_slice(&f.pixels[from..from + w as usize]);
                }
            }
            Frame { width, height: h, pixels, palette: sides[0][0].palette.clone() }
        })
        .collect()
}
