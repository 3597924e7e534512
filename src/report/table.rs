//! The per-seed table: one value per (variant, seed, measure), the whole of what the claims
//! are judged from ([`super::claims`]). A report writes it into `data/` (`per_seed.csv`, the
//! variants' schedules in `variants.csv`, phase 1's curve in `tidy.csv`); `report --judge`
//! reads it back and judges the claims again with no run directory, so that a committed
//! verdict can be regenerated, and checked, from committed data.
//!
//! Measures, per seed: `greedy_<task>`, `decomposed_<composite>` (0/1, none for
//! `monolithic`), `divergence_<elemental task>` and `divergence_<composite>/<augm>` (cycles),
//! `decomposed_at_<composite>`, `recovery`, `success_at_<cycle>`, `diverged_at`,
//! `modules_used`, `drop_ratio`, `phase1_dip`, `agent_steps`; an empty cell is NaN (never, or
//! not applicable). Their names are [`crate::summary::column`]'s.

use std::fmt::Write as _;
use std::path::Path;

use super::evidence::{deepest_dip, Group, PerSeed};
use crate::rundir::{shown_path, write_atomic, OutputError};
use crate::summary::column;

/// One variant's per-seed table.
#[derive(Clone, Debug, PartialEq)]
pub struct SeedTable {
    pub variant: String,
    /// The preset the variant was built from: the claims find their variants by it.
    pub preset: String,
    /// Its learner's architecture (`Architecture::name`; empty in a report written before
    /// `variants.csv` had the column).
    pub architecture: String,
    pub cycles_elemental: u32,
    pub cycles_composite: u32,
    pub seeds: Vec<u64>,
    /// (measure, one value per seed), in the order written.
    pub measures: Vec<(String, Vec<f64>)>,
    /// Per seed, the success rate (successes / trials) of every phase-1 cycle.
    pub phase1_rates: Vec<Vec<f64>>,
}

fn cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

fn cycle(c: Option<u32>) -> f64 {
    c.map_or(f64::NAN, f64::from)
}

impl SeedTable {
    /// The table of a group's finished seeds.
    pub fn of(group: &Group, p: &PerSeed) -> SeedTable {
        let mut t = SeedTable {
            variant: group.name.clone(),
            preset: group.preset().to_string(),
            architecture: group.exp.learner.architecture.name().to_string(),
            cycles_elemental: group.exp.schedule.cycles_elemental,
            cycles_composite: group.exp.schedule.cycles_composite,
            seeds: p.seeds.clone(),
            measures: Vec::new(),
            phase1_rates: p.phase1_rates.clone(),
        };
        for (i, _) in p.seeds.iter().enumerate() {
            let mut row: Vec<(String, f64)> = Vec::new();
            for (k, task) in p.tasks.iter().enumerate() {
                row.push((column::of(column::GREEDY, task), p.greedy[[i, k]]));
            }
            for (k, c) in p.composites.iter().enumerate() {
                row.push((column::of(column::DECOMPOSED, c), p.decomposed[[i, k]]));
            }
            let timing = &p.timing[i];
            for (task, c) in &timing.divergence {
                row.push((column::of(column::DIVERGENCE, task), cycle(*c)));
            }
            for (r, c) in &timing.stage_divergence {
                row.push((column::of(column::DIVERGENCE, r), cycle(*c)));
            }
            for (task, c) in &timing.decomposed_at {
                row.push((column::of(column::DECOMPOSED_AT, task), cycle(*c)));
            }
            row.push((column::RECOVERY.into(), cycle(timing.recovery)));
            for (k, v) in &timing.success_at {
                row.push((column::of(column::SUCCESS_AT, k), *v));
            }
            row.push((column::DIVERGED_AT.into(), cycle(timing.diverged_at)));
            row.push((column::MODULES_USED.into(), p.modules_used[i]));
            row.push((column::DROP_RATIO.into(), p.drop_ratio[i]));
            row.push((column::PHASE1_DIP.into(), deepest_dip(&p.phase1_rates[i]).0));
            row.push((column::AGENT_STEPS.into(), p.agent_steps[i]));
            for (name, v) in row {
                t.push(i, &name, v);
            }
        }
        t
    }

    /// Sets seed `i`'s value of `measure` (a new measure is NaN for the other seeds).
    fn push(&mut self, i: usize, measure: &str, value: f64) {
        let n = self.seeds.len();
        let k = match self.measures.iter().position(|(m, _)| m == measure) {
            Some(k) => k,
            None => {
                self.measures.push((measure.to_string(), vec![f64::NAN; n]));
                self.measures.len() - 1
            }
        };
        self.measures[k].1[i] = value;
    }

    /// The values of `measure`, one per seed (NaN for every seed when the table lacks it).
    pub fn get(&self, measure: &str) -> Vec<f64> {
        self.measures.iter().find(|(m, _)| m == measure).map_or_else(|| vec![f64::NAN; self.seeds.len()], |(_, v)| v.clone())
    }

    /// Whether the table has `measure`.
    pub fn has(&self, measure: &str) -> bool {
        self.measures.iter().any(|(m, _)| m == measure)
    }

    /// The measures named `<prefix><rest>`, as (rest, values).
    pub fn with_prefix<'a>(&'a self, prefix: &'a str) -> impl Iterator<Item = (&'a str, &'a [f64])> + 'a {
        self.measures.iter().filter_map(move |(m, v)| m.strip_prefix(prefix).map(|rest| (rest, v.as_slice())))
    }

    /// Per seed, the mean greedy success over the tasks `names` (empty when the table has
    /// none of them).
    pub fn mean_greedy(&self, names: &[&str]) -> Vec<f64> {
        let cols: Vec<Vec<f64>> =
            names.iter().filter(|n| self.has(&column::of(column::GREEDY, n))).map(|n| self.get(&column::of(column::GREEDY, n))).collect();
        if cols.is_empty() {
            return Vec::new();
        }
        (0..self.seeds.len()).map(|i| cols.iter().map(|c| c[i]).sum::<f64>() / cols.len() as f64).collect()
    }

    /// Per seed, whether every one of the variant's composites is decomposed at the end (0/1;
    /// empty for a variant with no gating to decompose with).
    pub fn all_decomposed(&self) -> Vec<f64> {
        let cols: Vec<&[f64]> =
            self.measures.iter().filter(|(m, _)| column::decomposed_composite(m).is_some()).map(|(_, v)| v.as_slice()).collect();
        if cols.is_empty() {
            return Vec::new();
        }
        (0..self.seeds.len()).map(|i| cols.iter().all(|c| c[i] == 1.0) as u8 as f64).collect()
    }

    /// Per seed, whether the composites `names` are all decomposed at the end.
    pub fn decomposed(&self, names: &[&str]) -> Vec<bool> {
        let cols: Vec<Vec<f64>> = names.iter().map(|n| self.get(&column::of(column::DECOMPOSED, n))).collect();
        (0..self.seeds.len()).map(|i| cols.iter().all(|c| c[i] == 1.0)).collect()
    }

    /// The median across seeds of phase 1's success rate, cycle by cycle (the cycles every
    /// seed has).
    pub fn median_phase1(&self) -> Vec<f64> {
        let n = self.phase1_rates.iter().map(Vec::len).min().unwrap_or(0);
        (0..n)
            .map(|c| crate::stats::median(&super::evidence::finite(&self.phase1_rates.iter().map(|r| r[c]).collect::<Vec<_>>())))
            .collect()
    }
}

/// `per_seed.csv`'s text: `variant,seed,measure,value`, a seed's measures together.
pub fn per_seed_csv(tables: &[SeedTable]) -> String {
    let mut out = String::from("variant,seed,measure,value\n");
    for t in tables {
        for (i, seed) in t.seeds.iter().enumerate() {
            for (m, v) in &t.measures {
                let _ = writeln!(out, "{},{seed},{m},{}", t.variant, cell(v[i]));
            }
        }
    }
    out
}

/// `variants.csv`'s text: each variant's preset, schedule and architecture.
pub fn variants_csv(tables: &[SeedTable]) -> String {
    let mut out = String::from("variant,preset,cycles_elemental,cycles_composite,architecture\n");
    for t in tables {
        let _ = writeln!(out, "{},{},{},{},{}", t.variant, t.preset, t.cycles_elemental, t.cycles_composite, t.architecture);
    }
    out
}

/// Writes `per_seed.csv` and `variants.csv` into `dir`.
pub fn write(dir: &Path, tables: &[SeedTable]) -> Result<Vec<std::path::PathBuf>, OutputError> {
    let mut written = Vec::new();
    for (name, text) in [("per_seed.csv", per_seed_csv(tables)), ("variants.csv", variants_csv(tables))] {
        let path = dir.join(name);
        write_atomic(&path, text.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

/// Why a report's data could not be read back.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct TableError {
    pub path: String,
    pub message: String,
}

fn records(dir: &Path, name: &str) -> Result<(String, Vec<csv::StringRecord>, csv::StringRecord), TableError> {
    let path = dir.join(name);
    let shown = shown_path(&path);
    let text = std::fs::read_to_string(&path).map_err(|e| TableError { path: shown.clone(), message: format!("cannot be read ({e})") })?;
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header = r.headers().map_err(|e| TableError { path: shown.clone(), message: e.to_string() })?.clone();
    let rows = r.records().collect::<Result<Vec<_>, _>>().map_err(|e| TableError { path: shown.clone(), message: e.to_string() })?;
    Ok((shown, rows, header))
}

/// The columns `names` of a CSV header, in order, or an error naming the first missing one.
fn columns(shown: &str, header: &csv::StringRecord, names: &[&str]) -> Result<Vec<usize>, TableError> {
    names
        .iter()
        .map(|n| {
            header.iter().position(|h| h == *n).ok_or_else(|| TableError { path: shown.into(), message: format!("has no `{n}` column") })
        })
        .collect()
}

/// The per-seed tables of a report's `data/` directory: `variants.csv`, `per_seed.csv` and
/// phase 1's rates from `tidy.csv`.
pub fn read(dir: &Path) -> Result<Vec<SeedTable>, TableError> {
    let (shown, rows, header) = records(dir, "variants.csv")?;
    let c = columns(&shown, &header, &["variant", "preset", "cycles_elemental", "cycles_composite"])?;
    // (Optional: reports written before it had the column stay readable.)
    let architecture = header.iter().position(|h| h == "architecture");
    let number = |shown: &str, line: usize, v: &str| -> Result<u64, TableError> {
        v.parse().map_err(|_| TableError { path: shown.into(), message: format!("line {}: `{v}` is not a whole number", line + 2) })
    };
    let mut tables = Vec::new();
    for (line, r) in rows.iter().enumerate() {
        tables.push(SeedTable {
            variant: r[c[0]].to_string(),
            preset: r[c[1]].to_string(),
            architecture: architecture.map_or_else(String::new, |a| r[a].to_string()),
            cycles_elemental: number(&shown, line, &r[c[2]])? as u32,
            cycles_composite: number(&shown, line, &r[c[3]])? as u32,
            seeds: Vec::new(),
            measures: Vec::new(),
            phase1_rates: Vec::new(),
        });
    }
    let find = |tables: &[SeedTable], shown: &str, line: usize, v: &str| {
        tables
            .iter()
            .position(|t| t.variant == v)
            .ok_or_else(|| TableError { path: shown.into(), message: format!("line {}: variant `{v}` is not in variants.csv", line + 2) })
    };
    let (shown, rows, header) = records(dir, "per_seed.csv")?;
    let c = columns(&shown, &header, &["variant", "seed", "measure", "value"])?;
    for (line, r) in rows.iter().enumerate() {
        let k = find(&tables, &shown, line, &r[c[0]])?;
        let seed = number(&shown, line, &r[c[1]])?;
        let t = &mut tables[k];
        let i = match t.seeds.iter().position(|&s| s == seed) {
            Some(i) => i,
            None => {
                t.seeds.push(seed);
                for (_, v) in &mut t.measures {
                    v.push(f64::NAN);
                }
                t.phase1_rates.push(Vec::new());
                t.seeds.len() - 1
            }
        };
        let value = &r[c[3]];
        let v = if value.is_empty() {
            f64::NAN
        } else {
            value
                .parse()
                .map_err(|_| TableError { path: shown.clone(), message: format!("line {}: `{value}` is not a number", line + 2) })?
        };
        t.push(i, &r[c[2]], v);
    }
    // Phase 1's success rates, from the curves of the finished seeds.
    let (shown, rows, header) = records(dir, "tidy.csv")?;
    let c = columns(&shown, &header, &["variant", "seed", "cycle", "phase", "trials", "successes"])?;
    for (line, r) in rows.iter().enumerate() {
        let k = find(&tables, &shown, line, &r[c[0]])?;
        let seed = number(&shown, line, &r[c[1]])?;
        let t = &mut tables[k];
        let Some(i) = t.seeds.iter().position(|&s| s == seed) else { continue };
        // Phase 1's cycles, each once (a second run of a seed, left out of the evidence,
        // repeats them).
        if &r[c[3]] != "1" || r[c[2]].parse::<usize>().ok() != Some(t.phase1_rates[i].len() + 1) {
            continue;
        }
        let num = |v: &str| v.parse::<f64>().unwrap_or(f64::NAN);
        let (trials, successes) = (num(&r[c[4]]), num(&r[c[5]]));
        // (A cycle's rate, as the evidence computes it from metrics.csv.)
        t.phase1_rates[i].push(successes / trials);
    }
    Ok(tables)
}
