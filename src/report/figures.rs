//! Per-cycle curves of one or more runs (the paper's Figures 4–6): successes and collisions
//! per cycle, gating outputs, steps per trial. Several seeds of a variant are drawn as their
//! median across seeds, a 95 % bootstrap band of that median, and a lighter min–max band.
//!
//! Modules are numbered arbitrarily within each learner, so gating outputs are relabelled
//! before they are summarised: the module that serves T_k (m(T_k) in `summary.json`) is drawn
//! as "module of T_k" in every seed.
//!
//! Values that are not finite, or beyond ±1e12, are left out of the bands and the axes (the
//! report lists where they were).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::load::{RunData, PLOTTABLE};
use crate::engine::gating_column;
use crate::rundir::atomic::write_with;
use crate::rundir::OutputError;
use crate::stats;

/// Bootstrap resamples of a band, per cycle.
const BAND_RESAMPLES: usize = 1000;

/// One cycle of a series across runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandPoint {
    pub cycle: f64,
    pub median: f64,
    /// The 95 % bootstrap interval of the median.
    pub lo: f64,
    pub hi: f64,
    pub min: f64,
    pub max: f64,
}

/// A per-cycle series across runs.
pub type Band = Vec<BandPoint>;

/// Median, its bootstrap band and the range over runs of a per-cycle series, cycle by cycle
/// (as far as every run has reached); a cycle with no plottable value is left out.
pub fn band(series: &[Vec<f64>]) -> Band {
    let n = series.iter().map(Vec::len).min().unwrap_or(0);
    (0..n)
        .filter_map(|c| {
            let v: Vec<f64> = series.iter().map(|s| s[c]).filter(|x| x.is_finite() && x.abs() <= PLOTTABLE).collect();
            if v.is_empty() {
                return None;
            }
            let median = stats::median(&v);
            let ci = if v.len() > 1 {
                stats::bootstrap_ci(&v, stats::median, BAND_RESAMPLES, 0.95, c as u64)
            } else {
                stats::Interval { lo: median, hi: median, level: 0.95 }
            };
            let min = v.iter().copied().fold(f64::INFINITY, f64::min);
            let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            Some(BandPoint { cycle: (c + 1) as f64, median, lo: ci.lo, hi: ci.hi, min, max })
        })
        .collect()
}

pub const PALETTE: [RGBColor; 8] = [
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
    let x_max = series.iter().flat_map(|s| s.1.last().map(|p| p.cycle)).fold(1.0, f64::max);
    let (mut y_min, mut y_max) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, s) in series {
        for p in s {
            y_min = y_min.min(p.min);
            y_max = y_max.max(p.max);
        }
    }
    if !(y_min.is_finite() && y_max.is_finite()) {
        (y_min, y_max) = (0.0, 1.0);
    }
    let pad = 0.05 * (y_max - y_min).max(1e-9 * y_max.abs().max(1.0));
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..x_max, (y_min - pad)..(y_max + pad))
        .map_err(e)?;
    // Tick labels with as many decimals as the range needs: counts as integers, fractions as 0.25.
    let range = y_max - y_min;
    let decimals = usize::from(range < 20.0) + usize::from(range < 2.0);
    chart
        .configure_mesh()
        .x_desc("cycle")
        .y_desc(y_label)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.decimals$}"))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(e)?;
    if let Some(b) = phase_boundary {
        chart
            .draw_series(std::iter::once(PathElement::new(vec![(b, y_min - pad), (b, y_max + pad)], BLACK.mix(0.4).stroke_width(1))))
            .map_err(e)?;
    }
    for (k, (name, s)) in series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let area_of = |lo: fn(&BandPoint) -> f64, hi: fn(&BandPoint) -> f64| -> Vec<(f64, f64)> {
            let mut outline: Vec<(f64, f64)> = s.iter().map(|p| (p.cycle, hi(p))).collect();
            outline.extend(s.iter().rev().map(|p| (p.cycle, lo(p))));
            outline
        };
        if s.iter().any(|p| p.max > p.min) {
            chart.draw_series(std::iter::once(Polygon::new(area_of(|p| p.min, |p| p.max), colour.mix(0.10).filled()))).map_err(e)?;
            chart.draw_series(std::iter::once(Polygon::new(area_of(|p| p.lo, |p| p.hi), colour.mix(0.30).filled()))).map_err(e)?;
        }
        chart
            .draw_series(LineSeries::new(s.iter().map(|p| (p.cycle, p.median)), colour.stroke_width(2)))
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
        format!("{} seeds: median, 95 % bootstrap band, min–max", runs.len())
    }
}

fn phase_boundary(runs: &[&RunData]) -> Option<f64> {
    let c = runs.first()?.manifest.experiment.schedule.cycles_elemental as f64;
    (c > 0.0).then_some(c + 0.5)
}

/// The band of column `col` over `runs`.
pub fn column_band(runs: &[&RunData], col: &str) -> Band {
    band(&runs.iter().map(|r| r.column(col).to_vec()).collect::<Vec<_>>())
}

/// Figure 4: successes, collisions and timeouts per cycle, one panel per variant.
pub fn figure_4<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, groups: &[(String, Vec<&RunData>)]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let panels = root.split_evenly((groups.len(), 1));
    for (area, (name, runs)) in panels.iter().zip(groups) {
        let series: Vec<(String, Band)> =
            ["successes", "collisions", "timeouts"].iter().map(|c| (c.to_string(), column_band(runs, c))).collect();
        let title = format!("Figure 4 — {name}: trials ending in success, collision, timeout per cycle ({})", seeds_note(runs));
        panel(area, &title, "trials per cycle", &series, phase_boundary(runs))?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Figure 6: mean steps per trial per cycle, one line per variant.
pub fn figure_6<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, groups: &[(String, Vec<&RunData>)]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let series: Vec<(String, Band)> =
        groups.iter().map(|(name, runs)| (format!("{name} ({})", seeds_note(runs)), column_band(runs, "mean_steps"))).collect();
    let boundary = groups.first().and_then(|g| phase_boundary(&g.1));
    panel(&root, "Figure 6 — average number of steps per trial", "steps per trial", &series, boundary)?;
    root.present().map_err(|e| e.to_string())
}

/// The (task, augm) rows of a variant's gating table ([`Experiment::gating_rows`]).
///
/// [`Experiment::gating_rows`]: crate::experiment::Experiment::gating_rows
pub fn gating_rows(runs: &[&RunData]) -> Vec<(String, u8)> {
    runs[0].manifest.experiment.gating_rows().into_iter().map(|(_, t, u)| (t, u)).collect()
}

/// The relabelled gating series of row (task, augm): per module slot, per run.
pub fn gating_series(runs: &[&RunData], task: &str, augm: u8) -> Vec<(String, Vec<Vec<f64>>)> {
    let order = runs[0].module_order();
    order
        .iter()
        .enumerate()
        .map(|(slot, (_, label))| {
            let per_run: Vec<Vec<f64>> = runs
                .iter()
                .map(|r| {
                    let m = r.module_order().get(slot).map(|o| o.0).unwrap_or(slot + 1);
                    r.column(&gating_column(task, augm, m)).to_vec()
                })
                .collect();
            (label.clone(), per_run)
        })
        .collect()
}

/// Figure 5: gating outputs s for every (task, augm) of one variant, one panel each.
pub fn figure_5<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, runs: &[&RunData]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let stages = gating_rows(runs);
    let cols = 3;
    let rows = stages.len().div_ceil(cols);
    let panels = root.split_evenly((rows, cols));
    for (area, (task, augm)) in panels.iter().zip(&stages) {
        let series: Vec<(String, Band)> =
            gating_series(runs, task, *augm).into_iter().map(|(label, per_run)| (label, band(&per_run))).collect();
        panel(area, &format!("{task}, augm {}", crate::tasks::augm_name(*augm)), "s", &series, phase_boundary(runs))?;
    }
    root.present().map_err(|e| e.to_string())
}

/// A PNG canvas.
pub type Canvas<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Writes a PNG figure (atomically) through `draw`.
pub fn save<F>(path: &Path, size: (u32, u32), draw: F) -> Result<(), OutputError>
where
    F: FnOnce(Canvas) -> Result<(), String>,
{
    register_font();
    write_with(path, |tmp| draw(BitMapBackend::new(tmp, size).into_drawing_area()))
}

/// Registers the figures' one face, "sans-serif", as the embedded DejaVu Sans (once a process):
/// plotters' ab_glyph text knows only the fonts registered with it.
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| unreachable!("the embedded DejaVu Sans is a valid TrueType font"))
    });
}
