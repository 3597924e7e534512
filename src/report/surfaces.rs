//! Figure 7 (Q-value surfaces) and Figure 8 (greedy trajectories) of one learner, from its
//! checkpoint.
//!
//! Figure 7 is the paper's: for each Q-module, joint 2's Q-value of the action Δθ2 = −0.025
//! rad over (θ1, θ2) at θ̇1 = θ̇2 = 0.5 rad/s, drawn as a heat map with every destination's
//! collision-free inverse-kinematic solutions marked, so that "two peaks for two IK
//! solutions" can be checked by eye. The values come through the Q-evaluation interface
//! (`--backend gpu` computes them on the GPU). Figure 8: greedy trajectories of every task
//! from its first held-out start states, drawn over the world.

use ndarray::{Array3, Array4};
use plotters::prelude::*;

use super::figures::Canvas;
use super::load::RunData;
use super::world::{scene, DESTINATION_COLOURS};
use super::ReportError;
use crate::arm::world::forward_kinematics;
use crate::engine::eval::{evaluate_task_cpu, Evaluator};
use crate::learner::Learner;
use crate::rundir::RunDir;

/// The paper's Figure 7 action: Δθ2 = −0.025 rad.
pub const ACTION: f32 = -0.025;
/// The fixed velocities of Figure 7, rad/s.
pub const VELOCITY: f32 = 0.5;

/// A learner read from its run directory's checkpoint.
pub fn learner_of(run: &RunData) -> Result<Learner, ReportError> {
    let (state, _) = RunDir::open(&run.dir).read_checkpoint(&run.manifest.experiment)?;
    Ok(state.learner)
}

/// Figure 7's data.
pub struct Surface {
    /// Per panel: the module (0-based) and its label.
    pub modules: Vec<(usize, String)>,
    pub theta1: Vec<f64>,
    pub theta2: Vec<f64>,
    /// `[panel, θ1 index, θ2 index]`.
    pub values: Array3<f64>,
    /// The action index used and its position change.
    pub action: (usize, f32),
}

/// Joint 2's Q-values of the action closest to −0.025 rad over an n × n grid of the joint
/// ranges, for every module of `learner`, the panels ordered as in Figure 5.
pub fn surface(run: &RunData, learner: &Learner, evaluator: &mut Evaluator, n: usize) -> Result<Surface, ReportError> {
    let exp = &run.manifest.experiment;
    let action = (0..exp.actions.len())
        .min_by(|&a, &b| (exp.actions[a] - ACTION).abs().total_cmp(&(exp.actions[b] - ACTION).abs()))
        .expect("11 actions");
    let [lo1, hi1] = exp.world.theta1_range;
    let [lo2, hi2] = exp.world.theta2_range;
    let theta1: Vec<f64> = (0..n).map(|i| lo1 + (hi1 - lo1) * (i as f64 + 0.5) / n as f64).collect();
    let theta2: Vec<f64> = (0..n).map(|j| lo2 + (hi2 - lo2) * (j as f64 + 0.5) / n as f64).collect();
    let states: Vec<[f32; 4]> =
        theta1.iter().flat_map(|&a| theta2.iter().map(move |&b| [a as f32, VELOCITY, b as f32, VELOCITY])).collect();
    let q = evaluator.q_values(exp, learner, &states)?;
    let m = learner.q.modules();
    let modules: Vec<(usize, String)> = if learner.monolithic() {
        (0..m).map(|k| (k, format!("module {}", k + 1))).collect()
    } else if !learner.gated() {
        (0..m).map(|k| (k, format!("reach D{} (module {})", k + 1, k + 1))).collect()
    } else {
        run.module_order()
            .into_iter()
            .map(|(k, label)| (k - 1, if label.starts_with("module ") { label } else { format!("{label} (module {k})") }))
            .collect()
    };
    let values =
        Array3::from_shape_fn((modules.len(), n, n), |(p, i, j)| crate::cmac::q_row(&q, m, i * n + j, modules[p].0, 1)[action] as f64);
    Ok(Surface { modules, theta1, theta2, values, action: (action, exp.actions[action]) })
}

/// A perceptual colour map (viridis, by its five key colours, linear between them).
fn colour(t: f64) -> RGBColor {
    const KEYS: [(f64, f64, f64); 5] =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 } * 4.0;
    let k = (t.floor() as usize).min(3);
    let f = t - k as f64;
    let (a, b) = (KEYS[k], KEYS[k + 1]);
    RGBColor((a.0 + f * (b.0 - a.0)) as u8, (a.1 + f * (b.1 - a.1)) as u8, (a.2 + f * (b.2 - a.2)) as u8)
}

/// Draws Figure 7: one heat map per module on a shared colour scale, the inverse-kinematic
/// solutions of D1–D3 marked.
pub fn figure_7(root: Canvas, run: &RunData, s: &Surface, title: &str) -> Result<(), String> {
    let e = |err: DrawingAreaErrorKind<_>| format!("{err:?}");
    root.fill(&WHITE).map_err(e)?;
    let (top, body) = root.split_vertically(50);
    top.draw(&Text::new(title.to_string(), (20, 15), ("sans-serif", 20))).map_err(e)?;
    let finite: Vec<f64> = s.values.iter().copied().filter(|v| v.is_finite()).collect();
    let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo { hi - lo } else { 1.0 };
    let (maps, bar) = body.split_horizontally(body.dim_in_pixel().0 as i32 - 110);
    let cols = s.modules.len().clamp(1, 4);
    let rows = s.modules.len().div_ceil(cols);
    let panels = maps.split_evenly((rows, cols));
    let exp = &run.manifest.experiment;
    let (n1, n2) = (s.theta1.len(), s.theta2.len());
    let (d1, d2) = ((s.theta1[1] - s.theta1[0]) / 2.0, (s.theta2[1] - s.theta2[0]) / 2.0);
    for (p, (area, (_, label))) in panels.iter().zip(&s.modules).enumerate() {
        let mut chart = ChartBuilder::on(area)
            .caption(label, ("sans-serif", 15))
            .margin(6)
            .x_label_area_size(28)
            .y_label_area_size(36)
            .build_cartesian_2d(exp.world.theta1_range[0]..exp.world.theta1_range[1], exp.world.theta2_range[0]..exp.world.theta2_range[1])
            .map_err(e)?;
        chart.configure_mesh().x_desc("θ1 (rad)").y_desc("θ2 (rad)").disable_mesh().draw().map_err(e)?;
        chart
            .draw_series((0..n1).flat_map(|i| (0..n2).map(move |j| (i, j))).map(|(i, j)| {
                let (a, b) = (s.theta1[i], s.theta2[j]);
                Rectangle::new([(a - d1, b - d2), (a + d1, b + d2)], colour((s.values[[p, i, j]] - lo) / span).filled())
            }))
            .map_err(e)?;
        for (k, &d) in exp.world.destinations.iter().enumerate() {
            for [a, b] in exp.world.free_ik_solutions(&exp.arm, d) {
                let c = DESTINATION_COLOURS[k];
                chart.draw_series(std::iter::once(Cross::new((a, b), 7, WHITE.stroke_width(4)))).map_err(e)?;
                chart.draw_series(std::iter::once(Cross::new((a, b), 6, c.stroke_width(2)))).map_err(e)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("D{}", k + 1),
                        (a + 0.08, b + 0.08),
                        ("sans-serif", 13).into_font().color(&WHITE),
                    )))
                    .map_err(e)?;
            }
        }
    }
    // The colour bar.
    let mut c = ChartBuilder::on(&bar)
        .margin(10)
        .margin_top(40)
        .margin_bottom(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, lo..lo + span)
        .map_err(e)?;
    c.configure_mesh()
        .disable_x_axis()
        .disable_x_mesh()
        .disable_y_mesh()
        .y_labels(8)
        .y_label_formatter(&|v| format!("{v:.2}"))
        .y_label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .y_desc("Q")
        .draw()
        .map_err(e)?;
    c.draw_series((0..100).map(|k| {
        let a = lo + span * k as f64 / 100.0;
        Rectangle::new([(0.0, a), (1.0, a + span / 100.0)], colour(k as f64 / 100.0).filled())
    }))
    .map_err(e)?;
    root.present().map_err(e)
}

/// Figure 8's data: per task, the states of its greedy trials from the first held-out starts.
pub struct Trajectories {
    pub tasks: Vec<String>,
    /// `[task][start]` → states from the start to the last step.
    pub states: Vec<Vec<Vec<[f32; 4]>>>,
    /// Per task: the recorded trials that succeeded.
    pub successes: Vec<usize>,
}

/// Greedy trajectories of every task of the run's experiment from its first `starts`
/// held-out start states (on the CPU).
pub fn trajectories(run: &RunData, learner: &Learner, starts: usize) -> Result<Trajectories, ReportError> {
    let mut exp = run.manifest.experiment.clone();
    exp.eval_starts = starts.max(1);
    let mut out = Trajectories { tasks: Vec::new(), states: Vec::new(), successes: Vec::new() };
    let tasks = exp.tasks();
    for (ti, task) in tasks.iter().enumerate() {
        let r = evaluate_task_cpu(&exp, learner, ti, starts).map_err(|e| ReportError::Engine(e.into()))?;
        out.tasks.push(task.name.clone());
        out.successes.push(r.successes);
        out.states.push(r.trajectories);
    }
    Ok(out)
}

impl Trajectories {
    /// `[task, start, step, component]`, padded with NaN after a trial's last step.
    pub fn array(&self) -> Array4<f32> {
        let starts = self.states.iter().map(Vec::len).max().unwrap_or(0);
        let steps = self.states.iter().flatten().map(Vec::len).max().unwrap_or(0);
        Array4::from_shape_fn((self.tasks.len(), starts, steps, 4), |(t, s, k, c)| {
            self.states[t].get(s).and_then(|v| v.get(k)).map_or(f32::NAN, |z| z[c])
        })
    }
}

/// Draws Figure 8: one panel per task, over the world, the arm outline every few steps and
/// the end-effector's path of every recorded trial.
pub fn figure_8(root: Canvas, run: &RunData, t: &Trajectories, title: &str) -> Result<(), String> {
    let e = |err: DrawingAreaErrorKind<_>| format!("{err:?}");
    root.fill(&WHITE).map_err(e)?;
    let (top, body) = root.split_vertically(50);
    top.draw(&Text::new(title.to_string(), (20, 15), ("sans-serif", 20))).map_err(e)?;
    let exp = &run.manifest.experiment;
    let arm = &exp.arm;
    let cols = 3;
    let rows = t.tasks.len().div_ceil(cols);
    let panels = body.split_evenly((rows, cols));
    let reach = (arm.l1 + arm.l2) * 1.1;
    let trail = [RGBColor(230, 85, 13), RGBColor(49, 130, 189), RGBColor(117, 107, 177), RGBColor(49, 163, 84)];
    for (k, area) in panels.iter().enumerate().take(t.tasks.len()) {
        let caption = format!("({}) {}: {} of {} reached", (b'a' + k as u8) as char, t.tasks[k], t.successes[k], t.states[k].len());
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 16))
            .margin(6)
            .build_cartesian_2d(-reach..reach, -reach..reach)
            .map_err(e)?;
        scene(&mut chart, arm, &exp.world, false)?;
        for (s, states) in t.states[k].iter().enumerate() {
            let c = trail[s % trail.len()];
            let ends: Vec<(f64, f64)> = states
                .iter()
                .map(|z| {
                    let (_, p2) = forward_kinematics(arm, z[0] as f64, z[2] as f64);
                    (p2[0], p2[1])
                })
                .collect();
            let every = (states.len() / 8).max(2);
            for (i, z) in states.iter().enumerate().filter(|(i, _)| i % every == 0 || *i == 0) {
                let (p1, p2) = forward_kinematics(arm, z[0] as f64, z[2] as f64);
                let alpha = if i == 0 { 0.9 } else { 0.35 };
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(0.0, 0.0), (p1[0], p1[1]), (p2[0], p2[1])],
                        c.mix(alpha).stroke_width(if i == 0 { 3 } else { 1 }),
                    )))
                    .map_err(e)?;
            }
            chart.draw_series(std::iter::once(PathElement::new(ends, c.stroke_width(2)))).map_err(e)?;
        }
    }
    root.present().map_err(e)
}
