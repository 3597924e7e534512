//! Where each claim holds: a grid of parameter points around the chosen set, each point's
//! claims judged by the same rules as the main table ([`super::claims`]) from its own
//! variants. A grid variant is named `<preset>_<point>` (`baseline_g0.0035-r0.4-step`;
//! `experiments/calibration/robustness/plan.py` writes such a plan), so a report that holds
//! them judges each point's tables together and draws one figure: rows are the claims, columns
//! the points, each cell the verdict with the row's measured value.

use std::fmt::Write as _;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::claims::{claims, Claim, Verdict};
use super::table::SeedTable;

/// The grid's point of a variant named `<preset>_<point>`, if it is one.
pub fn point_of(t: &SeedTable) -> Option<&str> {
    t.variant.strip_prefix(t.preset.as_str())?.strip_prefix('_').filter(|p| !p.is_empty())
}

/// The claims judged at every point of the grid.
pub struct Grid {
    /// The points, in the order of their first variant in the per-seed table (by name).
    pub points: Vec<String>,
    /// Per row of the claims (those judged at some point), its claim at every point.
    pub rows: Vec<Vec<Claim>>,
    /// Seeds per point (the fewest of its variants).
    pub seeds: usize,
}

/// The grid of the tables that are grid variants; `None` when no table is one.
pub fn grid(tables: &[SeedTable]) -> Option<Grid> {
    let mut points: Vec<String> = Vec::new();
    for t in tables {
        if let Some(p) = point_of(t) {
            if !points.iter().any(|q| q == p) {
                points.push(p.to_string());
            }
        }
    }
    if points.is_empty() {
        return None;
    }
    let per_point: Vec<Vec<Claim>> = points
        .iter()
        .map(|p| {
            let at: Vec<SeedTable> = tables.iter().filter(|t| point_of(t) == Some(p.as_str())).cloned().collect();
            claims(&at)
        })
        .collect();
    let seeds = tables.iter().filter(|t| point_of(t).is_some()).map(|t| t.seeds.len()).min().unwrap_or(0);
    let rows = (0..per_point[0].len())
        .map(|r| per_point.iter().map(|c| c[r].clone()).collect::<Vec<Claim>>())
        .filter(|row| row.iter().any(|c| c.verdict != Verdict::NotRun))
        .collect();
    Some(Grid { points, rows, seeds })
}

/// The measure a cell shows for claim `id` (the first of the row's numbers otherwise).
fn key(id: &str) -> &'static str {
    match id {
        "1" => "divergence_median",
        "2" => "stage_divergence_median",
        "3" => "drop_ratio_median",
        "3b" => "recovery_median",
        "4" => "three_share",
        "8" | "8b" => "solved_share",
        "10" => "phase1_dip",
        _ => "",
    }
}

/// A cell's value in a few characters: the row's key measure of its first variant.
fn cell_value(c: &Claim) -> String {
    let k = key(c.id);
    let v = c.values.iter().find(|(_, m, _)| if k.is_empty() { m != "seeds_to_spare" } else { m == k });
    match v {
        Some((_, _, x)) if x.is_finite() && (x.fract() == 0.0 || x.abs() >= 10.0) => format!("{x:.0}"),
        Some((_, _, x)) if x.is_finite() => format!("{x:.2}"),
        _ => "–".to_string(),
    }
}

/// A cell's verdict in one word.
fn word(v: Verdict) -> &'static str {
    match v {
        Verdict::Reproduced => "yes",
        Verdict::Partly => "partly",
        Verdict::Not => "no",
        Verdict::Inconclusive => "?",
        Verdict::NotRun => "not run",
        Verdict::Finding => "finding",
    }
}

/// `robustness.md`: the grid as a table (rows the claims, columns the points) and, per
/// claim, where it holds.
pub fn grid_md(g: &Grid) -> String {
    let mut w = String::new();
    let _ = writeln!(w, "## Where each claim holds\n");
    let _ = writeln!(
        w,
        "Each point's claims judged by the main table's rules from its own variants ({} seeds a point); a cell is the \
         verdict and the row's value (claim 1 and 2: the median cycle; 3: the halving ratio; 3b: the recovery's cycles; 4: \
         the share using three modules; 8: Singh's rules' solving share; 10: the phase-1 dip). With {} seeds a point a \
         verdict rests on one or two seeds (each cell's margin is in `data/robustness.csv`): read a row's pattern across \
         the grid, not a single cell.\n",
        g.seeds, g.seeds
    );
    let _ = writeln!(w, "| # | claim | {} |", g.points.join(" | "));
    let _ = writeln!(w, "|---:|---|{}", "---|".repeat(g.points.len()));
    for row in &g.rows {
        let cells: Vec<String> = row.iter().map(|c| format!("{} {}", word(c.verdict), cell_value(c))).collect();
        let _ = writeln!(w, "| {} | {} | {} |", row[0].id, row[0].short, cells.join(" | "));
    }
    let _ = writeln!(w);
    for row in &g.rows {
        let holds: Vec<&str> =
            g.points.iter().zip(row).filter(|(_, c)| c.verdict == Verdict::Reproduced).map(|(p, _)| p.as_str()).collect();
        let text = if holds.len() == g.points.len() {
            format!("reproduced at every one of the {} points", g.points.len())
        } else if holds.is_empty() {
            format!("reproduced at none of the {} points", g.points.len())
        } else {
            format!("reproduced at {} of {} points: {}", holds.len(), g.points.len(), holds.join(", "))
        };
        let _ = writeln!(w, "- **{}** ({}): {text}.", row[0].id, row[0].short);
    }
    w
}

/// `robustness.md`: the grid's table and summary, and its figure.
pub fn page(g: &Grid) -> String {
    format!("{}\n![Where each claim holds](robustness.png)\n", grid_md(g))
}

/// `data/robustness.csv`: `point,claim,verdict,measure,value`, every cell's numbers.
pub fn grid_csv(g: &Grid) -> String {
    let mut out = String::from("point,claim,verdict,measure,value\n");
    for row in &g.rows {
        for (p, c) in g.points.iter().zip(row) {
            for (variant, measure, value) in &c.values {
                let v = if value.is_finite() { value.to_string() } else { String::new() };
                let _ = writeln!(out, "{p},{},{},{variant}:{measure},{v}", c.id, c.verdict.text());
            }
        }
    }
    out
}

/// The figure's size for the grid `g`.
pub fn size(g: &Grid) -> (u32, u32) {
    (LEFT + CELL.0 * g.points.len() as u32 + 20, TOP + CELL.1 * g.rows.len() as u32 + 60)
}

const CELL: (u32, u32) = (92, 46);
const LEFT: u32 = 370;
const TOP: u32 = 120;

/// The grid figure: a row per claim, a column per point, each cell coloured by its verdict
/// and labelled with it and the row's value.
pub fn figure<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, g: &Grid) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let font = |size: u32| ("sans-serif", size).into_font().color(&BLACK);
    root.draw(&Text::new(format!("Where each claim holds — {} seeds a point; cell: verdict, value", g.seeds), (10, 10), font(20)))
        .map_err(err)?;
    for (j, p) in g.points.iter().enumerate() {
        // A point's name over two lines: its rates, then the rest.
        let x = (LEFT + CELL.0 * j as u32 + 4) as i32;
        let (a, b) = p.rsplit_once('-').unwrap_or((p.as_str(), ""));
        root.draw(&Text::new(a.to_string(), (x, TOP as i32 - 44), font(13))).map_err(err)?;
        root.draw(&Text::new(b.to_string(), (x, TOP as i32 - 26), font(13))).map_err(err)?;
    }
    for (i, row) in g.rows.iter().enumerate() {
        let y = (TOP + CELL.1 * i as u32) as i32;
        root.draw(&Text::new(format!("{} {}", row[0].id, row[0].short), (10, y + 14), font(14))).map_err(err)?;
        for (j, c) in row.iter().enumerate() {
            let x = (LEFT + CELL.0 * j as u32) as i32;
            let colour = match c.verdict {
                Verdict::Reproduced => RGBColor(120, 200, 120),
                Verdict::Partly => RGBColor(240, 210, 110),
                Verdict::Not => RGBColor(230, 120, 110),
                _ => RGBColor(210, 210, 210),
            };
            root.draw(&Rectangle::new([(x, y), (x + CELL.0 as i32 - 2, y + CELL.1 as i32 - 2)], colour.filled())).map_err(err)?;
            root.draw(&Text::new(word(c.verdict).to_string(), (x + 6, y + 5), font(14))).map_err(err)?;
            root.draw(&Text::new(cell_value(c), (x + 6, y + 24), font(14))).map_err(err)?;
        }
    }
    root.present().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn named(variant: &str, preset: &str) -> SeedTable {
        SeedTable {
            variant: variant.into(),
            preset: preset.into(),
            architecture: "cql".into(),
            cycles_elemental: 200,
            cycles_composite: 100,
            seeds: vec![0, 1, 2, 3],
            measures: Vec::new(),
            phase1_rates: vec![vec![0.5; 4]; 4],
        }
    }

    #[test]
    fn a_grid_variant_is_its_preset_an_underscore_and_its_point() {
        assert_eq!(point_of(&named("six-modules_g0.002-r0.2-step", "six-modules")), Some("g0.002-r0.2-step"));
        assert_eq!(point_of(&named("six-modules", "six-modules")), None);
        assert_eq!(point_of(&named("bias-5", "baseline")), None);
        assert_eq!(point_of(&named("baseline_", "baseline")), None);
        assert!(grid(&[named("baseline", "baseline")]).is_none());
    }

    #[test]
    fn each_point_is_judged_from_its_own_variants_only() {
        let tables =
            [named("baseline_a-step", "baseline"), named("singh-rules_a-step", "singh-rules"), named("baseline_b-stage", "baseline")];
        let g = grid(&tables).expect("a grid");
        assert_eq!(g.points, ["a-step", "b-stage"]);
        let eight = g.rows.iter().find(|r| r[0].id == "8").expect("row 8 is judged at point a");
        assert_ne!(eight[0].verdict, Verdict::NotRun);
        assert_eq!(eight[1].verdict, Verdict::NotRun, "point b has no singh-rules variant");
        // Rows no point can judge (no monolithic variant anywhere) are left out.
        assert!(g.rows.iter().all(|r| r[0].id != "9"));
    }
}
