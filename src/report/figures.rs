//! Per-cycle curves of one or more runs (the paper's Figures 4–6): successes and collisions
//! per cycle, gating outputs, steps per trial. Several seeds of a variant are drawn as
//! their mean with a min–max band.
//!
//! Modules are numbered arbitrarily within each learner, so gating outputs are relabelled
//! before they are averaged: the module that serves T_k (m(T_k) in `summary.json`) is drawn
//! as "module of T_k" in every seed.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::load::RunData;
use crate::rundir::atomic::write_with;
use crate::rundir::OutputError;

/// A per-cycle series across runs: (cycle, centre, low, high) per cycle.
pub type Band = Vec<(f64, f64, f64, f64)>;

/// Mean, min and max over runs of a per-cycle series, cycle by cycle (as far as every run
/// has reached).
fn band(series: &[Vec<f64>]) -> Band {
    let n = series.iter().map(Vec::len).min().unwrap_or(0);
    (0..n)
        .map(|c| {
            let v: Vec<f64> = series.iter().map(|s| s[c]).collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            ((c + 1) as f64, mean, lo, hi)
        })
        .collect()
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// One panel: named series of bands against the cycle.
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    y_label: &str,
    series: &[(String, Band)],
    phase_boundary: Option<f64>,
) -> Result<(), String> {
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    let x_max = series.iter().flat_map(|s| s.1.last().map(|p| p.0)).fold(1.0, f64::max);
    let (mut y_min, mut y_max) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, s) in series {
        for &(_, _, lo, hi) in s {
            y_min = y_min.min(lo);
            y_max = y_max.max(hi);
        }
    }
    if !y_min.is_finite() {
        (y_min, y_max) = (0.0, 1.0);
    }
    let pad = 0.05 * (y_max - y_min).max(1e-9);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..x_max, (y_min - pad)..(y_max + pad))
        .map_err(e)?;
    chart.configure_mesh().x_desc("cycle").y_desc(y_label).x_label_formatter(&|x| format!("{x:.0}")).light_line_style(WHITE.mix(0.0)).draw().map_err(e)?;
    if let Some(b) = phase_boundary {
        chart.draw_series(std::iter::once(PathElement::new(vec![(b, y_min - pad), (b, y_max + pad)], BLACK.mix(0.4).stroke_width(1)))).map_err(e)?;
    }
    for (k, (name, s)) in series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        if s.iter().any(|p| p.3 > p.2) {
            let mut outline: Vec<(f64, f64)> = s.iter().map(|p| (p.0, p.3)).collect();
            outline.extend(s.iter().rev().map(|p| (p.0, p.2)));
            chart.draw_series(std::iter::once(Polygon::new(outline, colour.mix(0.2).filled()))).map_err(e)?;
        }
        chart
            .draw_series(LineSeries::new(s.iter().map(|p| (p.0, p.1)), colour.stroke_width(2)))
            .map_err(e)?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.3))
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    Ok(())
}

fn seeds_note(runs: &[&RunData]) -> String {
    if runs.len() == 1 {
        format!("seed {}", runs[0].manifest.seed)
    } else {
        format!("{} seeds, mean and min–max", runs.len())
    }
}

fn phase_boundary(runs: &[&RunData]) -> Option<f64> {
    let c = runs.first()?.manifest.experiment.schedule.cycles_elemental as f64;
    (c > 0.0).then_some(c + 0.5)
}

/// Figure 4: successes and collisions per cycle, one panel per variant.
pub fn figure_4<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, groups: &[(String, Vec<&RunData>)]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let panels = root.split_evenly((groups.len(), 1));
    for (area, (name, runs)) in panels.iter().zip(groups) {
        let get = |col: &str| band(&runs.iter().map(|r| r.column(col).to_vec()).collect::<Vec<_>>());
        let series =
            vec![("successes".to_string(), get("successes")), ("collisions".to_string(), get("collisions")), ("timeouts".to_string(), get("timeouts"))];
        let title = format!("Figure 4 — {name}: trials ending in success, collision, timeout per cycle ({})", seeds_note(runs));
        panel(area, &title, "trials per cycle", &series, phase_boundary(runs))?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Figure 6: mean steps per trial per cycle, one line per variant.
pub fn figure_6<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, groups: &[(String, Vec<&RunData>)]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let series: Vec<(String, _)> = groups
        .iter()
        .map(|(name, runs)| (format!("{name} ({})", seeds_note(runs)), band(&runs.iter().map(|r| r.column("mean_steps").to_vec()).collect::<Vec<_>>())))
        .collect();
    let boundary = groups.first().and_then(|g| phase_boundary(&g.1));
    panel(&root, "Figure 6 — average number of steps per trial", "steps per trial", &series, boundary)?;
    root.present().map_err(|e| e.to_string())
}

/// Figure 5: gating outputs s for every (task, augm) of one variant, one panel each.
pub fn figure_5<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, name: &str, runs: &[&RunData]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let exp = &runs[0].manifest.experiment;
    let stages: Vec<(String, String)> =
        exp.tasks().iter().flat_map(|t| t.stage_augms().into_iter().map(move |u| (t.name.clone(), crate::tasks::augm_name(u)))).collect();
    let cols = 3;
    let rows = stages.len().div_ceil(cols);
    let panels = root.split_evenly((rows, cols));
    for (area, (task, augm)) in panels.iter().zip(&stages) {
        let order = runs[0].module_order();
        let series: Vec<(String, _)> = order
            .iter()
            .enumerate()
            .map(|(slot, (_, label))| {
                let per_run: Vec<Vec<f64>> = runs
                    .iter()
                    .map(|r| {
                        let m = r.module_order().get(slot).map(|o| o.0).unwrap_or(slot + 1);
                        r.column(&format!("s_{task}_{augm}_m{m}")).to_vec()
                    })
                    .collect();
                (label.clone(), band(&per_run))
            })
            .collect();
        let title = format!("{task}, augm {augm}");
        panel(area, &title, "s", &series, phase_boundary(runs))?;
    }
    let _ = name;
    root.present().map_err(|e| e.to_string())
}

/// A PNG canvas.
pub type Canvas<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Writes a PNG figure (atomically) through `draw`.
pub fn save<F>(path: &Path, size: (u32, u32), draw: F) -> Result<(), OutputError>
where
    F: FnOnce(Canvas) -> Result<(), String>,
{
    write_with(path, |tmp| draw(BitMapBackend::new(tmp, size).into_drawing_area()))
}
