//! Figures and reports (SPEC §7): `cqlarm report DIR...` reads every run directory at or
//! below the given directories and writes `report.md` with the paper's figures — the world
//! (Figure 2), outcomes per cycle (Figure 4), gating outputs (Figure 5), steps per trial
//! (Figure 6) — and the greedy success of every run. Several seeds of a variant are drawn with
//! their spread.
//!
//! - [`load`] reads run directories and groups them by experiment;
//! - [`figures`] and [`world`] draw (plotters), every file written atomically;
//! - [`markdown`] writes `report.md`.

pub mod figures;
pub mod load;
pub mod markdown;
pub mod world;

use std::path::{Path, PathBuf};

use crate::rundir::OutputError;

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("{0}: no run directories (manifest.json and metrics.csv) at or below it")]
    NoRuns(String),
}

/// Writes `report.md` and its figures into `out` from the runs at or below `dirs`; returns
/// the files written.
pub fn report(dirs: &[PathBuf], out: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let runs = load::load_runs(dirs)?;
    std::fs::create_dir_all(out).map_err(|e| OutputError::Write { path: crate::rundir::shown_path(out), message: e.to_string() })?;
    let groups = load::by_variant(&runs);
    let mut written = Vec::new();
    let mut figure = |name: &str, size: (u32, u32), draw: &dyn Fn(figures::Canvas) -> Result<(), String>| -> Result<String, ReportError> {
        let path = out.join(name);
        figures::save(&path, size, |root| draw(root))?;
        written.push(path);
        Ok(name.to_string())
    };

    let first = &runs[0].manifest.experiment;
    world::draw_world(&first.arm, &first.world, &out.join("fig2_world.png"))?;
    let fig4 = figure("fig4_outcomes.png", (1400, 420 * groups.len() as u32), &|root| figures::figure_4(root, &groups))?;
    let fig6 = figure("fig6_steps.png", (1400, 500), &|root| figures::figure_6(root, &groups))?;
    let mut fig5 = Vec::new();
    for (name, group) in &groups {
        let stages: usize = group[0].manifest.experiment.tasks().iter().map(|t| t.stages.len()).sum();
        let rows = stages.div_ceil(3) as u32;
        fig5.push((name.clone(), figure(&format!("fig5_gating_{name}.png"), (1500, 300 * rows), &|root| figures::figure_5(root, name, group))?));
    }
    let md = markdown::report_md(dirs, &runs, &groups, &fig4, &fig5, &fig6);
    let path = out.join("report.md");
    crate::rundir::write_atomic(&path, md.as_bytes())?;
    written.push(out.join("fig2_world.png"));
    written.push(path);
    Ok(written)
}
