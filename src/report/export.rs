//! The arrays behind the report's figures and tables, for numpy and pandas: `.npy` files
//! (ndarray-npy) and two tidy CSV files, every one written atomically into `data/`.
//!
//! - `tidy.csv`: one row per (variant, seed, cycle) — phase, trials, successes, collisions,
//!   timeouts, mean steps, the largest |Q weight|;
//! - `per_seed.csv` and `variants.csv`: the per-seed table the claims are judged from
//!   ([`super::table`]);
//! - `<variant>_curves.npy`: `[seed, cycle, 6]` (trials, successes, collisions, timeouts,
//!   mean steps, max |w|), NaN after a partial run's last cycle — Figures 4 and 6;
//! - `<variant>_gating.npy`: `[seed, cycle, row, slot]`, rows in Figure 5's order and module
//!   slots relabelled by the task they serve — Figure 5;
//! - `<variant>_greedy.npy`: `[seed, task]` — the greedy-success tables;
//! - `fig7_<variant>_seed<s>.npy`: `[module, θ1, θ2]`; `fig8_<variant>_seed<s>.npy`:
//!   `[task, start, step, (θ1, θ̇1, θ2, θ̇2)]`, NaN-padded.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use ndarray::{Array3, Array4};
use ndarray_npy::WriteNpyExt;

use super::evidence::{Group, PerSeed};
use super::figures::{gating_rows, gating_series};
use super::load::RunData;
use super::table::SeedTable;
use crate::engine::gating_column;
use crate::rundir::{write_atomic, OutputError};

/// The metrics columns of `tidy.csv` and `<variant>_curves.npy`, in order.
pub const CURVE_COLUMNS: [&str; 6] = ["trials", "successes", "collisions", "timeouts", "mean_steps", "max_abs_weight"];

/// Writes `array` as `.npy` at `path`, atomically.
pub fn npy<A: WriteNpyExt>(path: &Path, array: &A) -> Result<(), OutputError> {
    let mut bytes = Vec::new();
    array
        .write_npy(&mut bytes)
        .map_err(|e| OutputError::Write { path: crate::rundir::shown_path(path), source: std::io::Error::other(e) })?;
    write_atomic(path, &bytes)
}

/// A file name for a variant (its name is already a safe directory name).
fn stem(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' }).collect()
}

/// `<variant>_curves.npy` and `<variant>_gating.npy` of one group's runs (finished and partial).
fn curves(dir: &Path, name: &str, runs: &[&RunData], written: &mut Vec<PathBuf>) -> Result<(), OutputError> {
    let cycles = runs.iter().map(|r| r.metrics.rows).max().unwrap_or(0);
    let c = Array3::from_shape_fn((runs.len(), cycles, CURVE_COLUMNS.len()), |(s, k, m)| {
        runs[s].column(CURVE_COLUMNS[m]).get(k).copied().unwrap_or(f64::NAN)
    });
    let path = dir.join(format!("{}_curves.npy", stem(name)));
    npy(&path, &c)?;
    written.push(path);
    let rows = gating_rows(runs);
    if rows.is_empty() || runs[0].column(&gating_column(&rows[0].0, rows[0].1, 1)).is_empty() {
        return Ok(());
    }
    let series: Vec<Vec<(String, Vec<Vec<f64>>)>> = rows.iter().map(|(t, u)| gating_series(runs, t, *u)).collect();
    let slots = series[0].len();
    let g = Array4::from_shape_fn((runs.len(), cycles, rows.len(), slots), |(s, k, r, m)| {
        series[r].get(m).and_then(|x| x.1[s].get(k)).copied().unwrap_or(f64::NAN)
    });
    let path = dir.join(format!("{}_gating.npy", stem(name)));
    npy(&path, &g)?;
    written.push(path);
    Ok(())
}

fn cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// Writes every array and table into `dir` (created); returns the files written.
pub fn export(dir: &Path, groups: &[(String, Vec<&RunData>)], evidence: &[(Group, PerSeed)]) -> Result<Vec<PathBuf>, OutputError> {
    std::fs::create_dir_all(dir).map_err(|e| OutputError::Write { path: crate::rundir::shown_path(dir), source: e })?;
    let mut written = Vec::new();
    let mut tidy = String::from("variant,seed,cycle,phase");
    for c in CURVE_COLUMNS {
        tidy += &format!(",{c}");
    }
    tidy.push('\n');
    for (name, runs) in groups {
        for r in runs {
            for k in 0..r.metrics.rows {
                let _ = write!(
                    tidy,
                    "{name},{},{},{}",
                    r.manifest.seed,
                    cell(r.column("cycle")[k]),
                    cell(r.column("phase").get(k).copied().unwrap_or(f64::NAN))
                );
                for c in CURVE_COLUMNS {
                    let _ = write!(tidy, ",{}", cell(r.column(c).get(k).copied().unwrap_or(f64::NAN)));
                }
                tidy.push('\n');
            }
        }
        curves(dir, name, runs, &mut written)?;
    }
    let path = dir.join("tidy.csv");
    write_atomic(&path, tidy.as_bytes())?;
    written.push(path);

    for (g, p) in evidence {
        if !p.seeds.is_empty() {
            let path = dir.join(format!("{}_greedy.npy", stem(&g.name)));
            npy(&path, &p.greedy)?;
            written.push(path);
        }
    }
    let tables: Vec<SeedTable> = evidence.iter().map(|(g, p)| SeedTable::of(g, p)).collect();
    written.extend(super::table::write(dir, &tables)?);
    Ok(written)
}
