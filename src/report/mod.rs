//! Figures and reports (SPEC §7): `cqlarm report DIR` reads every run directory at or below
//! DIR and writes `report.md` with the paper's figures — the world (Figure 2), outcomes per
//! cycle (Figure 4), gating outputs (Figure 5), steps per trial (Figure 6) — and the greedy
//! success of every run. Several seeds of an ablation are drawn with their spread.

pub mod curves;
pub mod world;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use curves::{by_ablation, figure_4, figure_5, figure_6, load_runs};
use world::DrawError;

use crate::output::write_atomic;

/// Writes `report.md` and its figures into `out`; returns the files written.
pub fn report(dir: &Path, out: &Path) -> Result<Vec<PathBuf>, DrawError> {
    let runs = load_runs(dir)?;
    std::fs::create_dir_all(out).map_err(|e| DrawError { path: out.display().to_string(), message: e.to_string() })?;
    let groups = by_ablation(&runs);
    let mut written = Vec::new();
    let mut figure = |name: &str, size: (u32, u32), draw: &dyn Fn(plotters::drawing::DrawingArea<plotters::prelude::BitMapBackend, plotters::coord::Shift>) -> Result<(), String>| -> Result<String, DrawError> {
        let path = out.join(name);
        let tmp = out.join(format!(".{name}.tmp-{}.png", std::process::id()));
        curves::save(&tmp, size, |root| draw(root))?;
        std::fs::rename(&tmp, &path).map_err(|e| DrawError { path: path.display().to_string(), message: e.to_string() })?;
        written.push(path);
        Ok(name.to_string())
    };

    let first = &runs[0].manifest.experiment;
    let tmp = out.join(format!(".fig2_world.tmp-{}.png", std::process::id()));
    world::draw_world(&first.arm, &first.world, &tmp)?;
    std::fs::rename(&tmp, out.join("fig2_world.png")).map_err(|e| DrawError { path: out.display().to_string(), message: e.to_string() })?;
    let fig4 = figure("fig4_outcomes.png", (1400, 420 * groups.len() as u32), &|root| figure_4(root, &groups))?;
    let fig6 = figure("fig6_steps.png", (1400, 500), &|root| figure_6(root, &groups))?;
    let mut fig5 = Vec::new();
    for (name, group) in &groups {
        let stages: usize = group[0].manifest.experiment.tasks().iter().map(|t| t.stages.len()).sum();
        let rows = stages.div_ceil(3) as u32;
        fig5.push((name.clone(), figure(&format!("fig5_gating_{name}.png"), (1500, 300 * rows), &|root| figure_5(root, name, group))?));
    }

    let mut md = String::new();
    let _ = writeln!(md, "# cqlarm report\n");
    let _ = writeln!(md, "Source: `{}` — {} run(s).\n", dir.display(), runs.len());
    let _ = writeln!(md, "## Greedy success on held-out start states\n");
    for (name, group) in &groups {
        let tasks: Vec<String> = group[0].manifest.experiment.tasks().iter().map(|t| t.name.clone()).collect();
        let _ = writeln!(md, "### {name}\n");
        let _ = writeln!(md, "| seed | cycles | {} | decomposed | agent steps | s |", tasks.join(" | "));
        let _ = writeln!(md, "|---:|---:|{}---|---:|---:|", "---:|".repeat(tasks.len()));
        let mut per_task: Vec<Vec<f64>> = vec![Vec::new(); tasks.len()];
        for r in group {
            let Some(s) = &r.summary else {
                let _ = writeln!(md, "| {} | (running: no summary.json yet) |", r.manifest.seed);
                continue;
            };
            let values: Vec<f64> = tasks.iter().map(|t| s.greedy_success.get(t).and_then(|v| v.as_f64()).unwrap_or(f64::NAN)).collect();
            for (acc, v) in per_task.iter_mut().zip(&values) {
                acc.push(*v);
            }
            let decomposed = s.decomposed.values().filter(|v| v.as_bool() == Some(true)).count();
            let _ = writeln!(
                md,
                "| {} | {} | {} | {}/{}{} | {} | {:.0} |",
                s.seed,
                s.cycles,
                values.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>().join(" | "),
                decomposed,
                s.decomposed.len(),
                if s.diverged { " (diverged)" } else { "" },
                s.agent_steps,
                s.seconds
            );
        }
        if per_task[0].len() > 1 {
            let cells: Vec<String> = per_task
                .iter()
                .map(|v| {
                    let mean = v.iter().sum::<f64>() / v.len() as f64;
                    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    format!("{mean:.3} [{lo:.3}, {hi:.3}]")
                })
                .collect();
            let _ = writeln!(md, "| mean [min, max] | | {} | | | |", cells.join(" | "));
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(md, "## Figures\n");
    let _ = writeln!(md, "Figure 2 — the world: obstacles, destinations, pedestal, reachable workspace, inverse-kinematic poses.\n\n![Figure 2](fig2_world.png)\n");
    let _ = writeln!(md, "Figure 4 — trials per cycle ending in success, collision or timeout; the vertical line is the start of phase 2 (composite tasks).\n\n![Figure 4]({fig4})\n");
    for (name, f) in &fig5 {
        let _ = writeln!(md, "Figure 5 ({name}) — gating outputs s per (task, augm); modules labelled by the elemental task they serve.\n\n![Figure 5 {name}]({f})\n");
    }
    let _ = writeln!(md, "Figure 6 — average number of steps per trial.\n\n![Figure 6]({fig6})");
    let path = out.join("report.md");
    write_atomic(&path, md.as_bytes()).map_err(|e| DrawError { path: path.display().to_string(), message: e.to_string() })?;
    written.push(out.join("fig2_world.png"));
    written.push(path);
    Ok(written)
}
