//! The evidence across seeds (SPEC §7): per-seed values of every finished run of a variant,
//! their estimates with confidence intervals, and the tests of every variant against the
//! baseline. The seed is the unit of analysis: one value per learner, never per trial.

use ndarray::Array2;

use super::load::RunData;
use crate::engine::gating_column;
use crate::experiment::Experiment;
use crate::measures::{self, Timing};
use crate::stats::{self, Interval, MannWhitney, TTest};

/// Resamples of every bootstrap interval in the tables.
pub const RESAMPLES: usize = 4000;
/// Confidence level of every interval.
pub const LEVEL: f64 = 0.95;

/// A variant's runs: the finished ones enter the statistics; partial ones are listed apart.
pub struct Group<'a> {
    pub name: String,
    pub exp: &'a Experiment,
    pub finished: Vec<&'a RunData>,
    pub partial: Vec<&'a RunData>,
    /// Runs of a seed already in the group (the same learner in two directories): left out.
    pub duplicates: Vec<&'a RunData>,
}

impl<'a> Group<'a> {
    pub fn of(name: &str, runs: &[&'a RunData]) -> Self {
        let mut seen = Vec::new();
        let mut duplicates = Vec::new();
        let mut unique = Vec::new();
        for r in runs {
            if seen.contains(&r.manifest.seed) {
                duplicates.push(*r);
            } else {
                seen.push(r.manifest.seed);
                unique.push(*r);
            }
        }
        let (finished, partial) = unique.iter().partition(|r| r.finished());
        Group { name: name.to_string(), exp: &runs[0].manifest.experiment, finished, partial, duplicates }
    }

    pub fn preset(&self) -> &str {
        &self.exp.preset
    }
}

/// One value per finished seed of a group.
pub struct PerSeed {
    pub seeds: Vec<u64>,
    /// Task names, and greedy success `[seed, task]` (NaN where a summary lacks the task).
    pub tasks: Vec<String>,
    pub greedy: Array2<f64>,
    /// Composite names, and decomposed `[seed, composite]` as 0 or 1 (empty for
    /// `monolithic`, which has no gating to decompose with).
    pub composites: Vec<String>,
    pub decomposed: Array2<f64>,
    /// The timing measures, recomputed from the metrics, at margins ½, 1 and 2 × `MARGIN`.
    pub timing: Vec<Timing>,
    pub timing_half: Vec<Timing>,
    pub timing_double: Vec<Timing>,
    /// Distinct modules that win any (task, augm) row of the gating table at the last cycle.
    pub modules_used: Vec<f64>,
    /// Success rate of the first phase-2 cycle over that of the last phase-1 cycle.
    pub drop_ratio: Vec<f64>,
    pub agent_steps: Vec<f64>,
    pub diverged: Vec<bool>,
    /// Per seed, the success rate of every phase-1 cycle (Figure 4's phase 1).
    pub phase1_rates: Vec<Vec<f64>>,
}

/// The distinct modules that lead some gating row at the last cycle.
fn modules_used(exp: &Experiment, run: &RunData) -> f64 {
    let modules = exp.modules();
    let mut used = vec![false; modules];
    for (_, t, u) in exp.gating_rows() {
        let last: Vec<f64> = (1..=modules).map(|m| run.column(&gating_column(&t, u, m)).last().copied().unwrap_or(f64::NAN)).collect();
        if last.iter().all(|v| v.is_finite()) {
            let best = (0..modules).fold(0, |b, i| if last[i] > last[b] { i } else { b });
            used[best] = true;
        }
    }
    used.iter().filter(|&&u| u).count() as f64
}

impl PerSeed {
    pub fn of(group: &Group) -> Self {
        let exp = group.exp;
        let runs = &group.finished;
        let tasks: Vec<String> = exp.tasks().iter().map(|t| t.name.clone()).collect();
        let composites: Vec<String> =
            if !exp.learner.architecture.gated() { Vec::new() } else { exp.composite.iter().map(|t| t.name.clone()).collect() };
        let mut greedy = Array2::from_elem((runs.len(), tasks.len()), f64::NAN);
        let mut decomposed = Array2::from_elem((runs.len(), composites.len()), f64::NAN);
        let e = exp.schedule.cycles_elemental as usize;
        let mut out = PerSeed {
            seeds: Vec::new(),
            tasks: tasks.clone(),
            greedy: Array2::zeros((0, 0)),
            composites: composites.clone(),
            decomposed: Array2::zeros((0, 0)),
            timing: Vec::new(),
            timing_half: Vec::new(),
            timing_double: Vec::new(),
            modules_used: Vec::new(),
            drop_ratio: Vec::new(),
            agent_steps: Vec::new(),
            diverged: Vec::new(),
            phase1_rates: Vec::new(),
        };
        for (i, r) in runs.iter().enumerate() {
            let s = r.summary.as_ref().expect("a finished run has a summary");
            out.seeds.push(r.manifest.seed);
            for (k, t) in tasks.iter().enumerate() {
                greedy[[i, k]] = s.greedy_success.get(t).and_then(|v| v.as_f64()).unwrap_or(f64::NAN);
            }
            for (k, c) in composites.iter().enumerate() {
                decomposed[[i, k]] = s.decomposed.get(c).and_then(|v| v.as_bool()).map_or(f64::NAN, |d| d as u8 as f64);
            }
            out.timing.push(measures::timing(exp, &r.metrics, measures::MARGIN));
            out.timing_half.push(measures::timing(exp, &r.metrics, measures::MARGIN / 2.0));
            out.timing_double.push(measures::timing(exp, &r.metrics, measures::MARGIN * 2.0));
            out.modules_used.push(if !exp.learner.architecture.gated() { f64::NAN } else { modules_used(exp, r) });
            let rate = |c: usize| {
                r.column("successes").get(c).copied().unwrap_or(f64::NAN) / r.column("trials").get(c).copied().unwrap_or(f64::NAN)
            };
            out.drop_ratio.push(if e >= 1 && r.metrics.rows > e { rate(e) / rate(e - 1) } else { f64::NAN });
            out.agent_steps.push(s.agent_steps as f64);
            out.diverged.push(s.diverged);
            out.phase1_rates.push((0..e.min(r.metrics.rows)).map(rate).collect());
        }
        out.greedy = greedy;
        out.decomposed = decomposed;
        out
    }

    /// Greedy success of task `name` per seed.
    pub fn greedy_of(&self, name: &str) -> Vec<f64> {
        self.tasks.iter().position(|t| t == name).map(|k| self.greedy.column(k).to_vec()).unwrap_or_default()
    }

    /// Per seed, the mean greedy success over the tasks `names` (those the group has).
    pub fn mean_greedy(&self, names: &[String]) -> Vec<f64> {
        let cols: Vec<usize> = names.iter().filter_map(|n| self.tasks.iter().position(|t| t == n)).collect();
        if cols.is_empty() {
            return Vec::new();
        }
        (0..self.seeds.len()).map(|i| cols.iter().map(|&k| self.greedy[[i, k]]).sum::<f64>() / cols.len() as f64).collect()
    }

    /// Per seed, whether every composite is decomposed (0/1).
    pub fn all_decomposed(&self) -> Vec<f64> {
        if self.composites.is_empty() {
            return Vec::new();
        }
        self.decomposed.rows().into_iter().map(|r| r.iter().all(|&d| d == 1.0) as u8 as f64).collect()
    }

    /// Per seed, the success rate at cycle `k`.
    pub fn success_at(&self, k: u32) -> Vec<f64> {
        self.timing.iter().map(|t| t.success_at.get(&k).copied().unwrap_or(f64::NAN)).collect()
    }
}

/// The deepest fall of a curve below its running peak, as a fraction of the curve's maximum
/// (the scale Figure 4 is drawn on), and the cycle (1-based) where it is deepest: Figure 4's
/// "successes rise through phase 1" is a small value. 0 for a curve that never falls.
///
/// Measured against the running peak instead, a wiggle on the low plateau before the gating
/// diverges (390 → 290 successes of 5,000 trials) would count as a 26 % dip, where on the
/// figure's axis it is 2 %.
pub fn deepest_dip(curve: &[f64]) -> (f64, usize) {
    let top = curve.iter().copied().filter(|v| v.is_finite()).fold(0.0f64, f64::max);
    if top <= 0.0 {
        return (0.0, 0);
    }
    let (mut peak, mut deepest, mut at) = (0.0f64, 0.0f64, 0);
    for (c, &v) in curve.iter().enumerate().filter(|(_, v)| v.is_finite()) {
        peak = peak.max(v);
        if (peak - v) / top > deepest {
            deepest = (peak - v) / top;
            at = c + 1;
        }
    }
    (deepest, at)
}

/// Only the finite values.
pub fn finite(v: &[f64]) -> Vec<f64> {
    v.iter().copied().filter(|x| x.is_finite()).collect()
}

/// An estimate across seeds: mean, median and IQM, with bootstrap intervals of the mean and
/// the median.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// Seeds with a finite value, of all.
    pub n: usize,
    pub of: usize,
    pub mean: f64,
    pub median: f64,
    pub iqm: f64,
    pub ci_mean: Interval,
    pub ci_median: Interval,
    pub min: f64,
    pub max: f64,
}

/// A stable seed for a table cell's bootstrap, from its labels.
pub fn cell_seed(labels: &[&str]) -> u64 {
    labels.iter().flat_map(|l| l.bytes().chain([0])).fold(0xCB_F29C_E484_2222_u64, |h, b| (h ^ b as u64).wrapping_mul(0x100_0000_01B3))
}

pub fn estimate(values: &[f64], seed: u64) -> Estimate {
    let v = finite(values);
    Estimate {
        n: v.len(),
        of: values.len(),
        mean: stats::mean(&v),
        median: stats::median(&v),
        iqm: stats::iqm(&v),
        ci_mean: stats::bootstrap_ci(&v, stats::mean, RESAMPLES, LEVEL, seed),
        ci_median: stats::bootstrap_ci(&v, stats::median, RESAMPLES, LEVEL, seed ^ 1),
        min: v.iter().copied().fold(f64::NAN, f64::min),
        max: v.iter().copied().fold(f64::NAN, f64::max),
    }
}

/// A variant against the baseline on one per-seed measure.
#[derive(Clone, Debug)]
pub struct Comparison {
    pub variant: String,
    pub measure: String,
    pub baseline: Vec<f64>,
    pub other: Vec<f64>,
    pub welch: TTest,
    pub mwu: MannWhitney,
    /// Holm-adjusted Mann–Whitney p over the family of every comparison in the report.
    pub holm: f64,
    pub hedges_g: f64,
    pub rank_biserial: f64,
}

impl Comparison {
    /// `other` against `baseline` (finite values only); `holm` is filled in by [`family`].
    pub fn new(variant: &str, measure: &str, baseline: &[f64], other: &[f64]) -> Self {
        let (a, b) = (finite(other), finite(baseline));
        Comparison {
            variant: variant.into(),
            measure: measure.into(),
            welch: stats::welch(&a, &b),
            mwu: stats::mann_whitney(&a, &b),
            holm: f64::NAN,
            hedges_g: stats::hedges_g(&a, &b),
            rank_biserial: stats::rank_biserial(&a, &b),
            baseline: b,
            other: a,
        }
    }
}

/// Holm's correction of the Mann–Whitney p-values over the whole family.
pub fn family(comparisons: &mut [Comparison]) {
    let adjusted = stats::holm(&comparisons.iter().map(|c| c.mwu.p).collect::<Vec<_>>());
    for (c, p) in comparisons.iter_mut().zip(adjusted) {
        c.holm = p;
    }
}

/// The measures compared between each variant and the baseline, per seed: the mean greedy
/// success over the elemental tasks and over the paper's composites C1–C3, and the success
/// rate at the end of phase 1 and at the last cycle.
pub fn comparisons(base: &Group, base_seeds: &PerSeed, others: &[(&Group, &PerSeed)]) -> Vec<Comparison> {
    let elemental: Vec<String> = base.exp.elemental.iter().map(|t| t.name.clone()).collect();
    let composites: Vec<String> = ["C1", "C2", "C3"].map(String::from).to_vec();
    let e = base.exp.schedule.cycles_elemental;
    let end = base.exp.schedule.cycles();
    let mut out = Vec::new();
    for (g, p) in others {
        let same_schedule = g.exp.schedule.cycles_elemental == e && g.exp.schedule.cycles() == end;
        out.push(Comparison::new(&g.name, "greedy success T1–T3 (mean)", &base_seeds.mean_greedy(&elemental), &p.mean_greedy(&elemental)));
        out.push(Comparison::new(
            &g.name,
            "greedy success C1–C3 (mean)",
            &base_seeds.mean_greedy(&composites),
            &p.mean_greedy(&composites),
        ));
        if same_schedule {
            out.push(Comparison::new(&g.name, &format!("success rate at cycle {e}"), &base_seeds.success_at(e), &p.success_at(e)));
            out.push(Comparison::new(&g.name, &format!("success rate at cycle {end}"), &base_seeds.success_at(end), &p.success_at(end)));
        }
    }
    family(&mut out);
    out
}
