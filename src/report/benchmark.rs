//! The composite tasks as a benchmark (`docs/benchmark.md`): when a report's variants hold
//! more than one learner architecture, each variant is a learner scored on the composites
//! every variant has — greedy success on eval's held-out starts, one value per (seed,
//! composite) — and the table gives, per composite, the seeds that solve it (greedy ≥
//! [`SOLVED`]) and the mean with its bootstrap interval; over the whole suite, the IQM of
//! every (seed, composite) cell with its stratified bootstrap interval, and the probability
//! that the reference learner (the first CQ-L variant) outperforms each other, with its
//! interval ([`crate::stats::aggregate`], rliable's definitions).
//!
//! It is computed from the per-seed table alone ([`super::table`]), so `report --judge`
//! writes it again from a report's `data/`.

use std::fmt::Write as _;

use ndarray::Array2;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::table::SeedTable;
use crate::stats::{self, Interval};
use crate::summary::column;
use crate::tasks::Task;

/// Greedy success at or above which a seed solves a composite (as claims 8 and 9 count).
pub const SOLVED: f64 = 0.8;
/// Bootstrap resamples of every interval (rliable's default).
pub const RESAMPLES: usize = 2000;
/// The intervals' level.
pub const LEVEL: f64 = 0.95;
/// The bootstrap's seed: every interval is reproducible bit for bit.
const SEED: u64 = 0xBE9C;

/// One learner (a variant) on the suite.
pub struct Learner {
    pub variant: String,
    pub architecture: String,
    /// Its seeds with a greedy success on every composite, in the table's order.
    pub seeds: Vec<u64>,
    /// Greedy success, seeds × composites.
    pub scores: Array2<f64>,
    /// Per composite, the seeds that solve it.
    pub solved: Vec<usize>,
    /// Per composite, the mean over seeds and its bootstrap interval.
    pub mean: Vec<(f64, Interval)>,
    /// The IQM of every (seed, composite) cell and its stratified bootstrap interval.
    pub iqm: (f64, Interval),
}

/// The benchmark table.
pub struct Benchmark {
    pub composites: Vec<String>,
    pub learners: Vec<Learner>,
    /// The learner the others are compared with: the first whose architecture is `cql`
    /// (the first learner where none is).
    pub reference: usize,
    /// P(row > column) for every ordered pair of learners, with its stratified bootstrap
    /// interval (`None` on the diagonal).
    pub improvement: Vec<Vec<Option<(f64, Interval)>>>,
}

impl Benchmark {
    /// P(reference > learner `i`) and its interval (`None` for the reference itself).
    pub fn over_reference(&self, i: usize) -> Option<(f64, Interval)> {
        self.improvement[self.reference][i]
    }
}

/// The benchmark of `tables`, or `None` unless they hold more than one architecture and
/// composites common to all (a grid's variants and tables without an architecture, from
/// reports older than the column, take no part).
pub fn benchmark(tables: &[SeedTable]) -> Option<Benchmark> {
    let tables: Vec<&SeedTable> =
        tables.iter().filter(|t| !t.architecture.is_empty() && super::robustness::point_of(t).is_none() && !t.seeds.is_empty()).collect();
    let mut architectures: Vec<&str> = tables.iter().map(|t| t.architecture.as_str()).collect();
    architectures.sort_unstable();
    architectures.dedup();
    if architectures.len() < 2 {
        return None;
    }
    let composites: Vec<String> = tables[0]
        .with_prefix(column::GREEDY)
        .map(|(task, _)| task)
        .filter(|task| Task::parse(task).is_ok_and(|t| t.is_composite()))
        .filter(|task| tables.iter().all(|t| t.has(&column::of(column::GREEDY, task))))
        .map(String::from)
        .collect();
    if composites.is_empty() {
        return None;
    }
    let learners: Vec<Learner> = tables.iter().map(|t| learner(t, &composites)).collect();
    let reference = learners.iter().position(|l| l.architecture == "cql").unwrap_or(0);
    let improvement = (0..learners.len())
        .map(|i| (0..learners.len()).map(|j| (i != j).then(|| improvement(&learners[i], &learners[j]))).collect())
        .collect();
    Some(Benchmark { composites, learners, reference, improvement })
}

/// P(x > y) over the suite and its stratified bootstrap interval (both learners' seeds
/// resampled, each on its own).
fn improvement(x: &Learner, y: &Learner) -> (f64, Interval) {
    let (x, y) = (x.scores.view(), y.scores.view());
    let p = stats::probability_of_improvement(x, y);
    let statistic = |s: &[Array2<f64>]| stats::probability_of_improvement(s[0].view(), s[1].view());
    (p, stats::stratified_bootstrap_ci(&[x, y], statistic, RESAMPLES, LEVEL, SEED))
}

fn learner(t: &SeedTable, composites: &[String]) -> Learner {
    let columns: Vec<Vec<f64>> = composites.iter().map(|c| t.get(&column::of(column::GREEDY, c))).collect();
    // A seed's row counts only whole: one value per composite.
    let rows: Vec<usize> = (0..t.seeds.len()).filter(|&i| columns.iter().all(|c| c[i].is_finite())).collect();
    let scores = Array2::from_shape_fn((rows.len(), composites.len()), |(n, m)| columns[m][rows[n]]);
    let solved = scores.columns().into_iter().map(|c| c.iter().filter(|&&v| v >= SOLVED).count()).collect();
    let mean = scores
        .columns()
        .into_iter()
        .map(|c| {
            let c = c.to_vec();
            (stats::mean(&c), stats::bootstrap_ci(&c, stats::mean, RESAMPLES, LEVEL, SEED))
        })
        .collect();
    let iqm = (
        stats::aggregate_iqm(scores.view()),
        stats::stratified_bootstrap_ci(&[scores.view()], |s| stats::aggregate_iqm(s[0].view()), RESAMPLES, LEVEL, SEED),
    );
    Learner {
        variant: t.variant.clone(),
        architecture: t.architecture.clone(),
        seeds: rows.iter().map(|&i| t.seeds[i]).collect(),
        scores,
        solved,
        mean,
        iqm,
    }
}

fn interval(i: &Interval) -> String {
    if i.lo.is_finite() {
        format!("{:.3}–{:.3}", i.lo, i.hi)
    } else {
        "n/a".into()
    }
}

/// The table in Markdown: per learner, each composite's solved seeds and mean, the IQM and
/// the probability of improvement, with the intervals.
pub fn table_md(b: &Benchmark) -> String {
    let reference = &b.learners[b.reference].variant;
    let mut out = format!(
        "| learner | architecture | seeds | {} | IQM [{:.0} % CI] | P({reference} > it) [{:.0} % CI] |\n|---|---|---:|{}---:|---:|\n",
        b.composites.join(" | "),
        LEVEL * 100.0,
        LEVEL * 100.0,
        "---:|".repeat(b.composites.len()),
    );
    for (i, l) in b.learners.iter().enumerate() {
        let n = l.seeds.len();
        let cells: Vec<String> = l.solved.iter().zip(&l.mean).map(|(s, (m, _))| format!("{s}/{n} · {m:.2}")).collect();
        let p = match b.over_reference(i) {
            Some((p, ci)) => format!("{p:.3} [{}]", interval(&ci)),
            None => "—".into(),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {n} | {} | {:.3} [{}] | {p} |",
            l.variant,
            l.architecture,
            cells.join(" | "),
            l.iqm.0,
            interval(&l.iqm.1)
        );
    }
    out
}

/// The probability of improvement of every learner (row) over every other (column).
pub fn pairs_md(b: &Benchmark) -> String {
    let names: Vec<&str> = b.learners.iter().map(|l| l.variant.as_str()).collect();
    let mut out = format!("| P(row > column) | {} |\n|---|{}\n", names.join(" | "), "---:|".repeat(names.len()));
    for (i, row) in b.improvement.iter().enumerate() {
        let cells: Vec<String> = row
            .iter()
            .map(|c| match c {
                Some((p, ci)) => format!("{p:.3} [{}]", interval(ci)),
                None => "—".into(),
            })
            .collect();
        let _ = writeln!(out, "| {} | {} |", names[i], cells.join(" | "));
    }
    out
}

/// `benchmark.md`: the table and how to read it.
pub fn page(b: &Benchmark) -> String {
    let seeds: Vec<String> = b
        .learners
        .iter()
        .map(|l| {
            let mut seeds = l.seeds.clone();
            seeds.sort_unstable();
            format!("{} {} ({})", l.variant, l.seeds.len(), super::markdown::seed_ranges(&seeds))
        })
        .collect();
    format!(
        "# The composite tasks as a benchmark\n\nEach learner's greedy success on eval's held-out starts, per composite: \
         `solved/seeds · mean` (solved: greedy ≥ {SOLVED}). IQM: the interquartile mean of every (seed, composite) \
         cell; P: the probability that {} outperforms the row's learner on a composite, averaged over the {} composites \
         (rliable's definitions). Intervals: percentile bootstrap, {RESAMPLES} resamples, stratified by composite (the \
         means' by seed alone), seed {SEED}. Seeds: {}.\n\n{}\nEvery pair, P(row > column) [{:.0} % CI] \
         (0.5: neither is better):\n\n{}\nThe per-composite means and intervals are in \
         [`data/benchmark.csv`](data/benchmark.csv), drawn in [`benchmark.png`](benchmark.png).\n",
        b.learners[b.reference].variant,
        b.composites.len(),
        seeds.join("; "),
        table_md(b),
        LEVEL * 100.0,
        pairs_md(b),
    )
}

/// `data/benchmark.csv`: one row per (learner, composite), one per learner for the aggregate
/// (`composite` = `IQM`), and one per ordered pair for the probability of improvement
/// (`composite` = `P><other>`: P(learner > other)).
pub fn csv(b: &Benchmark) -> String {
    let mut out = String::from("variant,architecture,seeds,composite,solved,value,lo,hi\n");
    let num = |v: f64| if v.is_finite() { format!("{v}") } else { String::new() };
    for (i, l) in b.learners.iter().enumerate() {
        let n = l.seeds.len();
        for (c, (s, (m, ci))) in b.composites.iter().zip(l.solved.iter().zip(&l.mean)) {
            let _ = writeln!(out, "{},{},{n},{c},{s},{},{},{}", l.variant, l.architecture, num(*m), num(ci.lo), num(ci.hi));
        }
        let _ = writeln!(out, "{},{},{n},IQM,,{},{},{}", l.variant, l.architecture, num(l.iqm.0), num(l.iqm.1.lo), num(l.iqm.1.hi));
        for (j, other) in b.learners.iter().enumerate() {
            if let Some((p, ci)) = b.improvement[i][j] {
                let _ = writeln!(out, "{},{},{n},P>{},,{},{},{}", l.variant, l.architecture, other.variant, num(p), num(ci.lo), num(ci.hi));
            }
        }
    }
    out
}

/// The figure's size in pixels.
pub fn size(b: &Benchmark) -> (u32, u32) {
    (200 + 90 * (b.composites.len() as u32 + 1), 620)
}

/// Per composite and for the IQM, each learner's bar with its interval.
pub fn figure<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, b: &Benchmark) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let groups = b.composites.len() + 1;
    let names: Vec<String> = b.composites.iter().cloned().chain(["IQM".to_string()]).collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Greedy success per composite (mean, {:.0} % CI) and the IQM over all (stratified CI)", LEVEL * 100.0),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(50)
        .build_cartesian_2d(0f64..groups as f64, 0f64..1.3f64)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(WHITE)
        .y_labels(14)
        .x_labels(groups * 2 + 1)
        .x_label_formatter(&|x| {
            let k = (*x - 0.5).round();
            if (x - 0.5 - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < names.len() {
                names[k as usize].clone()
            } else {
                String::new()
            }
        })
        .y_desc("greedy success")
        .y_label_formatter(&|y| if *y <= 1.0 + 1e-9 { format!("{y:.1}") } else { String::new() })
        .draw()
        .map_err(err)?;
    let n = b.learners.len() as f64;
    let width = 0.8 / n;
    for (j, l) in b.learners.iter().enumerate() {
        let colour = Palette99::pick(j).to_rgba();
        let values: Vec<(f64, Interval)> = l.mean.iter().copied().chain([l.iqm]).collect();
        let bars = values.iter().enumerate().map(|(g, (v, _))| {
            let x0 = g as f64 + 0.1 + width * j as f64;
            Rectangle::new([(x0, 0.0), (x0 + width * 0.9, v.max(0.0))], colour.filled())
        });
        chart
            .draw_series(bars)
            .map_err(err)?
            .label(format!("{} ({} seeds)", l.variant, l.seeds.len()))
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled()));
        let whiskers = values.iter().enumerate().filter(|(_, (_, ci))| ci.lo.is_finite()).map(|(g, (_, ci))| {
            let x = g as f64 + 0.1 + width * (j as f64 + 0.45);
            PathElement::new(vec![(x, ci.lo), (x, ci.hi)], BLACK.stroke_width(2))
        });
        chart.draw_series(whiskers).map_err(err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn learner(variant: &str, architecture: &str, scores: &[[f64; 2]]) -> SeedTable {
        let measures = ["C1", "T2T1"]
            .iter()
            .enumerate()
            .map(|(k, c)| (column::of(column::GREEDY, c), scores.iter().map(|s| s[k]).collect()))
            .chain([(column::of(column::GREEDY, "T1"), vec![1.0; scores.len()])])
            .collect();
        SeedTable {
            variant: variant.into(),
            preset: variant.into(),
            architecture: architecture.into(),
            cycles_elemental: 200,
            cycles_composite: 100,
            seeds: (0..scores.len() as u64).collect(),
            measures,
            phase1_rates: vec![Vec::new(); scores.len()],
        }
    }

    /// Property: one architecture, or none known, is no benchmark.
    #[test]
    fn a_benchmark_needs_two_architectures() {
        let a = learner("baseline", "cql", &[[1.0, 1.0]]);
        let b = learner("six-modules", "cql", &[[1.0, 0.5]]);
        assert!(benchmark(&[a.clone(), b]).is_none());
        let old = learner("monolithic", "", &[[0.0, 0.0]]);
        assert!(benchmark(&[a, old]).is_none());
    }

    /// Property: the table's numbers are the aggregates' on the composites alone (not the
    /// elemental T1), the reference is the CQ-L learner whatever its place, a seed with a
    /// missing composite is left out whole, and the intervals hold their point estimates.
    #[test]
    fn the_table_scores_the_composites_of_every_seed_against_cql() {
        let rm = learner("reward-machine", "reward-machine", &[[0.9, 0.2], [0.7, 0.1], [f64::NAN, 0.3]]);
        let cql = learner("cql", "cql", &[[1.0, 0.9], [0.85, 0.95], [0.8, 0.5], [0.9, 1.0]]);
        let b = benchmark(&[rm, cql]).unwrap();
        assert_eq!(b.composites, ["C1", "T2T1"]);
        assert_eq!(b.reference, 1);
        let (r, c) = (&b.learners[0], &b.learners[1]);
        assert_eq!(r.seeds, [0, 1]);
        assert_eq!(r.solved, [1, 0]);
        assert_eq!(c.solved, [4, 3]);
        assert!((r.mean[0].0 - 0.8).abs() < 1e-12);
        // IQM of 4 cells drops one each end: (0.2, 0.7) → 0.45.
        assert!((r.iqm.0 - 0.45).abs() < 1e-12);
        let (p, ci) = b.over_reference(0).unwrap();
        assert_eq!(p, stats::probability_of_improvement(c.scores.view(), r.scores.view()));
        assert!(ci.contains(p) && ci.lo < ci.hi, "{ci:?}");
        assert!(b.over_reference(1).is_none() && b.improvement[0][0].is_none());
        let (q, _) = b.improvement[0][1].unwrap();
        assert!((p + q - 1.0).abs() < 1e-12, "P(x > y) + P(y > x) = 1 with no ties: {p} {q}");
        for l in &b.learners {
            assert!(l.iqm.1.contains(l.iqm.0));
            assert!(l.mean.iter().all(|(m, ci)| ci.contains(*m)));
        }
        let md = table_md(&b);
        assert!(md.contains("| reward-machine | reward-machine | 2 | 1/2 · 0.80 | 0/2 · 0.15 | 0.450 ["), "{md}");
        assert_eq!(csv(&b).lines().count(), 1 + 2 * 3 + 2, "a header, (two composites, IQM) per learner, a P per ordered pair");
    }
}
