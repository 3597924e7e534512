//! `report.md`: the tables and the figures' captions, as Markdown text.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::load::RunData;

/// The report's text.
pub fn report_md(dirs: &[PathBuf], runs: &[RunData], groups: &[(String, Vec<&RunData>)], fig4: &str, fig5: &[(String, String)], fig6: &str) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# cqlarm report\n");
    let sources: Vec<String> = dirs.iter().map(|d| format!("`{}`", d.display())).collect();
    let _ = writeln!(md, "Source: {} — {} run(s).\n", sources.join(", "), runs.len());
    let _ = writeln!(md, "## Greedy success on held-out start states\n");
    for (name, group) in groups {
        let tasks: Vec<String> = group[0].manifest.experiment.tasks().iter().map(|t| t.name.clone()).collect();
        let _ = writeln!(md, "### {name}\n");
        let _ = writeln!(md, "| seed | cycles | {} | decomposed | agent steps | s |", tasks.join(" | "));
        let _ = writeln!(md, "|---:|---:|{}---|---:|---:|", "---:|".repeat(tasks.len()));
        let mut per_task: Vec<Vec<f64>> = vec![Vec::new(); tasks.len()];
        for r in group {
            let Some(s) = &r.summary else {
                let (done, total) = r.cycles();
                let _ = writeln!(md, "| {} | {done} of {total} (partial: no summary.json yet) |", r.manifest.seed);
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
    let _ =
        writeln!(md, "Figure 2 — the world: obstacles, destinations, pedestal, reachable workspace, inverse-kinematic poses.\n\n![Figure 2](fig2_world.png)\n");
    let _ = writeln!(md, "Figure 4 — trials per cycle ending in success, collision or timeout; the vertical line is the start of phase 2 (composite tasks).\n\n![Figure 4]({fig4})\n");
    for (name, f) in fig5 {
        let _ = writeln!(
            md,
            "Figure 5 ({name}) — gating outputs s per (task, augm); modules labelled by the elemental task they serve.\n\n![Figure 5 {name}]({f})\n"
        );
    }
    let _ = writeln!(md, "Figure 6 — average number of steps per trial.\n\n![Figure 6]({fig6})");
    md
}
