//! Frames of the lanes: the arm in its world, the trial's destination, task and stage, and the
//! end effector's trail.

use super::*;
use crate::memory::{filled, OutOfMemory};
use crate::render::{Painter, Style, StyleError, TrailPoint, View};

/// What [`Frames::new`] refuses: a style out of range, or trails the machine cannot hold.
#[derive(Debug, thiserror::Error)]
pub enum FramesError {
    #[error(transparent)]
    Style(#[from] StyleError),
    #[error(transparent)]
    Memory(#[from] OutOfMemory),
}

/// Frames of the lanes (`render_mode="rgb_array"`): the arm, the world, the trial's current
/// destination ringed, its task and stage, and the end effector's trail over the frames
/// rendered since the trial began (a learner outside cqlarm has no module to colour).
pub struct Frames {
    painter: Painter,
    /// Per lane: the trial (its count) the trail belongs to, and the trail.
    trails: Vec<(u64, Vec<TrailPoint>)>,
}

impl Frames {
    pub fn new(env: &VecEnv, style: Style) -> Result<Frames, FramesError> {
        let trails = filled(&format!("the frame trails of {} envs", env.len()), env.len(), (0, Vec::new()))?;
        Ok(Frames { painter: Painter::new(&env.rules.arm, &env.rules.world, style)?, trails })
    }

    /// The frames' width and height, pixels.
    pub fn size(&self) -> [u32; 2] {
        self.painter.style().size
    }

    /// Lane `i`'s frame now, as `height × width × 3` RGB bytes written into `out`; the
    /// end effector joins lane i's trail.
    pub fn rgb(&mut self, env: &VecEnv, i: usize, out: &mut [u8]) {
        let lane = env.lane(i);
        let z = env.state(i);
        let task = &env.rules.trial.tasks[lane.trial.task];
        let (count, trail) = &mut self.trails[i];
        if *count != lane.trials {
            *count = lane.trials;
            trail.clear();
        }
        let hand = crate::arm::world::forward_kinematics(&env.rules.arm, z[0] as f64, z[2] as f64).1;
        if trail.last().is_none_or(|p| p.0 != hand) {
            trail.push((hand, None));
        }
        let lines = match lane.status {
            Status::New => vec!["not reset".to_string()],
            _ => vec![
                format!("{}  stage {}/{}", task.name, task.stage(lane.trial.augm).min(task.stages.len() - 1) + 1, task.stages.len()),
                format!("step {}", lane.trial.steps),
            ],
        };
        let footer = [format!("env {i}")];
        let target = if lane.status == Status::Running { task.current(lane.trial.augm).map(usize::from) } else { None };
        let view = View { state: z, target, module: None, trail, lines: &lines, footer: &footer };
        let mut frame = self.painter.blank();
        self.painter.draw(&view, &mut frame);
        frame.write_rgb(out);
    }
}
