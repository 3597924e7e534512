//! Reports (SPEC §7): `cqlarm report DIR...` reads every run directory at or below the given
//! directories (sweeps, shards of one sweep, train runs, in any mix) and writes `report.md`:
//! the runs (finished and partial), the statistics across seeds, each variant against the
//! baseline, the claims table, and the paper's figures — the world (Figure 2), outcomes per
//! cycle (Figure 4), gating outputs (Figure 5), steps per trial (Figure 6), Q-value surfaces
//! (Figure 7) and greedy trajectories (Figure 8) — with the arrays behind them in `data/`.
//!
//! - [`load`] reads run directories and groups them by experiment;
//! - [`evidence`] computes the per-seed values, estimates and tests; [`table`] keeps the
//!   per-seed table in `data/`, and [`claims`] judges the claims from it alone (`claims.md`,
//!   `data/claims.csv`; [`judge`] does it again from a report's `data/`); [`robustness`]
//!   judges them at every point of a grid of parameter sets (`robustness.md`, its figure);
//!   [`benchmark`] scores each variant as a learner on the composites when the runs hold
//!   more than one architecture (`benchmark.md`, its figure);
//! - [`figures`], [`world`] and [`surfaces`] draw (plotters), every file written atomically;
//! - [`export`] writes the arrays; [`markdown`] writes `report.md`.

pub mod benchmark;
pub mod claims;
pub mod evidence;
pub mod export;
pub mod figures;
pub mod load;
pub mod markdown;
pub mod robustness;
pub mod surfaces;
pub mod table;
pub mod world;

use std::path::{Path, PathBuf};

use crate::engine::eval::{Backend, Evaluator};
use crate::rundir::OutputError;

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("{0}: no run directories (manifest.json and metrics.csv) at or below it")]
    NoRuns(String),
    #[error("{a} and {b} are shards of different sweeps ({difference}); report them separately")]
    ShardsDiffer { a: String, b: String, difference: String },
    #[error(transparent)]
    Engine(#[from] crate::engine::EngineError),
    #[error(transparent)]
    Backend(#[from] crate::engine::eval::BackendError),
    #[error(transparent)]
    Table(#[from] table::TableError),
}

/// What a report draws beyond the curves.
#[derive(Clone, Debug)]
pub struct Options {
    /// The seed whose checkpoint Figures 7 and 8 show (default: each variant's first
    /// finished seed with a checkpoint).
    pub seed: Option<u64>,
    /// Where Figure 7's Q-values are computed.
    pub backend: Backend,
    /// Grid points per joint of Figure 7.
    pub grid: usize,
    /// Held-out starts per task drawn in Figure 8.
    pub starts: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options { seed: None, backend: Backend::Cpu, grid: 96, starts: 3 }
    }
}

/// What judging a per-seed table gives ([`judge`], and [`report`] as it ends).
pub struct Judged {
    /// The main table's claims.
    pub claims: Vec<claims::Claim>,
    /// The benchmark table (Markdown, as `cqlarm` prints it) where the runs hold more than
    /// one architecture.
    pub benchmark: Option<String>,
    /// The files written.
    pub written: Vec<PathBuf>,
}

/// Writes `report.md`, its figures and `data/` into `out` from the runs at or below `dirs`;
/// returns the claims, the benchmark table and every file written.
pub fn report(dirs: &[PathBuf], out: &Path, options: &Options) -> Result<Judged, ReportError> {
    let runs = load::load_runs(dirs)?;
    std::fs::create_dir_all(out).map_err(|e| OutputError::Write { path: crate::rundir::shown_path(out), source: e })?;
    let groups = load::by_variant(&runs);
    let evidence: Vec<(evidence::Group, evidence::PerSeed)> = groups
        .iter()
        .map(|(name, rs)| {
            let g = evidence::Group::of(name, rs);
            let p = evidence::PerSeed::of(&g);
            (g, p)
        })
        .collect();
    let comparisons = match evidence.iter().find(|(g, p)| g.preset() == "baseline" && !p.seeds.is_empty()) {
        Some((bg, bp)) => {
            let others: Vec<(&evidence::Group, &evidence::PerSeed)> =
                evidence.iter().filter(|(g, p)| g.name != bg.name && !p.seeds.is_empty()).map(|(g, p)| (g, p)).collect();
            evidence::comparisons(bg, bp, &others)
        }
        None => Vec::new(),
    };

    let mut written = Vec::new();
    let mut figure = |name: &str, size: (u32, u32), draw: &dyn Fn(figures::Canvas) -> Result<(), String>| -> Result<String, ReportError> {
        let path = out.join(name);
        figures::save(&path, size, |root| draw(root))?;
        written.push(path);
        Ok(name.to_string())
    };
    let first = &runs[0].manifest.experiment;
    world::draw_world(&first.arm, &first.world, &out.join("fig2_world.png"))?;
    // The curves of each variant: its finished seeds (its partial ones where none finished).
    let plotted: Vec<(String, Vec<&load::RunData>)> = evidence
        .iter()
        .map(|(g, _)| (g.name.clone(), if g.finished.is_empty() { g.partial.clone() } else { g.finished.clone() }))
        .filter(|(_, r)| !r.is_empty())
        .collect();
    let mut figs = markdown::Figures {
        fig4: figure("fig4_outcomes.png", (1400, 420 * plotted.len() as u32), &|root| figures::figure_4(root, &plotted))?,
        fig6: figure("fig6_steps.png", (1400, 500), &|root| figures::figure_6(root, &plotted))?,
        ..Default::default()
    };
    for (name, group) in &plotted {
        if figures::gating_rows(group).is_empty() || !group[0].manifest.experiment.learner.architecture.gated() {
            continue;
        }
        let rows = figures::gating_rows(group).len().div_ceil(3) as u32;
        figs.fig5
            .push((name.clone(), figure(&format!("fig5_gating_{name}.png"), (1500, 300 * rows), &|root| figures::figure_5(root, group))?));
    }

    // Figures 7 and 8 from each variant's chosen checkpoint.
    let data = out.join("data");
    let mut arrays = export::export(&data, &groups, &evidence)?;
    // The claims from the per-seed table as written, as `judge` reads it back.
    let judged = write_claims(out, &table::read(&data)?)?;
    arrays.extend(judged.written);
    let mut evaluator = Evaluator::new(options.backend)?;
    for (g, _) in &evidence {
        let chosen =
            g.finished.iter().find(|r| options.seed.is_none_or(|s| r.manifest.seed == s) && r.dir.join("checkpoint.bin").is_file());
        let Some(run) = chosen else {
            let why = match options.seed {
                Some(s) => format!("no finished run of seed {s} with a checkpoint"),
                None => "no finished run with a checkpoint (records keep metrics, not the 5 MB checkpoints)".to_string(),
            };
            figs.fig7.push((g.name.clone(), Err(why.clone())));
            figs.fig8.push((g.name.clone(), Err(why)));
            continue;
        };
        let seed = run.manifest.seed;
        let learner = surfaces::learner_of(run)?;
        let s = surfaces::surface(run, &learner, &mut evaluator, options.grid)?;
        let cols = s.modules.len().min(4) as u32;
        let rows = s.modules.len().div_ceil(4) as u32;
        let title = format!(
            "Figure 7 — {}, seed {seed}: Q-network of joint 2, action Δθ2 = {} rad, at dθ1/dt = dθ2/dt = {} rad/s",
            g.name,
            s.action.1,
            surfaces::VELOCITY
        );
        let f7 = figure(&format!("fig7_q_{}_seed{seed}.png", g.name), (420 * cols + 110, 400 * rows + 50), &|root| {
            surfaces::figure_7(root, run, &s, &title)
        })?;
        let path = data.join(format!("fig7_{}_seed{seed}.npy", g.name));
        export::npy(&path, &s.values)?;
        arrays.push(path);
        figs.fig7.push((g.name.clone(), Ok((f7, seed))));
        figs.fig7_action.push((g.name.clone(), s.action.1));
        let t = surfaces::trajectories(run, &learner, options.starts)?;
        let title = format!(
            "Figure 8 — {}, seed {seed}: greedy trajectories from the first {} held-out starts of each task",
            g.name, options.starts
        );
        let rows = t.tasks.len().div_ceil(3) as u32;
        let f8 = figure(&format!("fig8_trajectories_{}_seed{seed}.png", g.name), (1500, 500 * rows + 50), &|root| {
            surfaces::figure_8(root, run, &t, &title)
        })?;
        let path = data.join(format!("fig8_{}_seed{seed}.npy", g.name));
        export::npy(&path, &t.array())?;
        arrays.push(path);
        figs.fig8.push((g.name.clone(), Ok((f8, seed))));
    }

    let mut md = markdown::report_md(dirs, &runs, &groups, &evidence, &comparisons, &judged.claims, &figs);
    if arrays.iter().any(|p| p.ends_with("robustness.md")) {
        md.push_str(
            "\n## Where each claim holds\n\nThe runs are a grid of parameter points (variants `<preset>_<point>`): each \
             point's claims, judged by the same rules, are in [`robustness.md`](robustness.md), drawn in \
             [`robustness.png`](robustness.png).\n",
        );
    }
    if judged.benchmark.is_some() {
        md.push_str(
            "\n## The composite tasks as a benchmark\n\nThe runs hold more than one learner architecture: each variant's \
             score on the composites, the IQM and the probability of improvement, with their intervals, are in \
             [`benchmark.md`](benchmark.md), drawn in [`benchmark.png`](benchmark.png).\n",
        );
    }
    let path = out.join("report.md");
    crate::rundir::write_atomic(&path, md.as_bytes())?;
    written.push(out.join("fig2_world.png"));
    written.extend(arrays);
    written.push(path);
    Ok(Judged { claims: judged.claims, benchmark: judged.benchmark, written })
}

/// Judges the claims of `tables` and writes `claims.md` (the claims tables) into `out` and
/// `data/claims.csv` (each row's numbers); a grid's variants (`<preset>_<point>`) are judged
/// per point instead, into `robustness.md`, `robustness.png` and `data/robustness.csv`; the
/// benchmark, where the tables hold more than one architecture, into `benchmark.md`,
/// `benchmark.png` and `data/benchmark.csv`.
fn write_claims(out: &Path, tables: &[table::SeedTable]) -> Result<Judged, ReportError> {
    let main: Vec<table::SeedTable> = tables.iter().filter(|t| robustness::point_of(t).is_none()).cloned().collect();
    let claims = claims::claims(&main);
    let md = out.join("claims.md");
    crate::rundir::write_atomic(&md, markdown::claims_md(&claims).as_bytes())?;
    let csv = out.join("data").join("claims.csv");
    crate::rundir::write_atomic(&csv, claims::claims_csv(&claims).as_bytes())?;
    let mut written = vec![md, csv];
    if let Some(g) = robustness::grid(tables) {
        let md = out.join("robustness.md");
        let text = robustness::page(&g);
        crate::rundir::write_atomic(&md, text.as_bytes())?;
        let csv = out.join("data").join("robustness.csv");
        crate::rundir::write_atomic(&csv, robustness::grid_csv(&g).as_bytes())?;
        let png = out.join("robustness.png");
        figures::save(&png, robustness::size(&g), |root| robustness::figure(root, &g))?;
        written.extend([md, csv, png]);
    }
    let bench = benchmark::benchmark(tables);
    if let Some(b) = &bench {
        let md = out.join("benchmark.md");
        crate::rundir::write_atomic(&md, benchmark::page(b).as_bytes())?;
        let csv = out.join("data").join("benchmark.csv");
        crate::rundir::write_atomic(&csv, benchmark::csv(b).as_bytes())?;
        let png = out.join("benchmark.png");
        figures::save(&png, benchmark::size(b), |root| benchmark::figure(root, b))?;
        written.extend([md, csv, png]);
    }
    Ok(Judged { claims, benchmark: bench.map(|b| benchmark::table_md(&b)), written })
}

/// The claims judged again from the per-seed table of the report in `dir` (its `data/`),
/// with no run directory: rewrites `dir/claims.md`, `dir/data/claims.csv` and the claims
/// section of `dir/report.md`, and a grid's and a benchmark's files.
pub fn judge(dir: &Path) -> Result<Judged, ReportError> {
    let mut judged = write_claims(dir, &table::read(&dir.join("data"))?)?;
    // report.md's claims section too, where the report has one.
    let path = dir.join("report.md");
    if let Ok(md) = std::fs::read_to_string(&path) {
        if let Some(md) = markdown::with_claims(&md, &judged.claims) {
            crate::rundir::write_atomic(&path, md.as_bytes())?;
            judged.written.push(path);
        }
    }
    Ok(judged)
}

/// The claims judged from the per-seed table of the report in `dir` (its `data/`), writing
/// nothing.
pub fn judged(dir: &Path) -> Result<Vec<claims::Claim>, ReportError> {
    let tables = table::read(&dir.join("data"))?;
    Ok(claims::claims(&tables.into_iter().filter(|t| robustness::point_of(t).is_none()).collect::<Vec<_>>()))
}
