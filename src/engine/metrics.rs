//! What one cycle of one learner did (SPEC §4.3): outcomes per task, agent steps, the
//! divergence watch, and the gating outputs and biases at the cycle's end, with the column
//! names `metrics.csv` gives them.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::experiment::Experiment;
use crate::tasks;

/// What happened in one cycle of one learner.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CycleMetrics {
    /// 1-based cycle number.
    pub cycle: u32,
    pub phase: u8,
    pub trials: u32,
    pub successes: u32,
    pub collisions: u32,
    pub timeouts: u32,
    /// Agent steps (control periods) taken in the cycle.
    pub steps: u64,
    /// The largest |Q weight| at the cycle's end (∞ once any weight is not finite): no true
    /// Q-value exceeds a few units, so growth here means the learning is diverging.
    #[serde(with = "super::floats::one")]
    pub max_abs_weight: f32,
    /// Trials and successes per task (the experiment's task order).
    pub task_trials: Vec<u32>,
    pub task_successes: Vec<u32>,
    /// Gating outputs s at the cycle's end for every (task, augm) a task passes through,
    /// module by module, in [`gating_columns`] order.
    #[serde(with = "super::floats::vec")]
    pub gating: Vec<f32>,
    /// Bias values b at the cycle's end for every (composite task, stage augm), per joint, in
    /// [`bias_columns`] order.
    #[serde(with = "super::floats::vec")]
    pub bias: Vec<f32>,
    /// Arrivals in the cycle (steps that switch a bit on, the final one included) from every
    /// (task, augm) row, in [`arrival_columns`] order: the steps that train a row's gating in
    /// phase 2. Empty where a metrics file has no arrival columns.
    #[serde(default)]
    pub arrivals: Vec<u32>,
}

/// The column of module `module`'s (1-based) gating output s in row (task, augm).
pub fn gating_column(task: &str, augm: u8, module: usize) -> String {
    format!("s_{task}_{}_m{module}", tasks::augm_name(augm))
}

/// The column of joint `joint`'s (1-based) bias b in row (task, augm).
pub fn bias_column(task: &str, augm: u8, joint: usize) -> String {
    format!("b_{task}_{}_j{joint}", tasks::augm_name(augm))
}

/// The column of row (task, augm)'s arrivals per cycle.
pub fn arrival_column(task: &str, augm: u8) -> String {
    format!("a_{task}_{}", tasks::augm_name(augm))
}

/// Column names of [`CycleMetrics::arrivals`]: `a_<task>_<augm>`, every gating row
/// ([`Experiment::gating_rows`]).
pub fn arrival_columns(exp: &Experiment) -> Vec<String> {
    exp.gating_rows().iter().map(|(_, t, u)| arrival_column(t, *u)).collect()
}

/// Column names of [`CycleMetrics::gating`]: `s_<task>_<augm>_m<i>` (none for an
/// architecture without a gating).
pub fn gating_columns(exp: &Experiment) -> Vec<String> {
    let mut out = Vec::new();
    if !exp.learner.architecture.gated() {
        return out;
    }
    for (_, t, u) in exp.gating_rows() {
        for i in 0..exp.learner.modules {
            out.push(gating_column(&t, u, i + 1));
        }
    }
    out
}

/// Column names of [`CycleMetrics::bias`]: `b_<task>_<augm>_j<joint>` (none for an
/// architecture without a gating).
pub fn bias_columns(exp: &Experiment) -> Vec<String> {
    let mut out = Vec::new();
    if !exp.learner.architecture.gated() {
        return out;
    }
    let tasks = exp.tasks();
    for (_, t, u) in exp.gating_rows().into_iter().filter(|(ti, _, _)| tasks[*ti].is_composite()) {
        for j in 1..=2 {
            out.push(bias_column(&t, u, j));
        }
    }
    out
}

/// The per-cycle metrics as a table: every column of `metrics.csv` by name, one value per
/// cycle. It is what the measures and the report read, whether from a file or from the
/// metrics of a run just finished ([`MetricsTable::of_rows`] goes through the same text, so
/// both give the same numbers to the last bit).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MetricsTable {
    pub columns: BTreeMap<String, Vec<f64>>,
    /// Rows (cycles).
    pub rows: usize,
}

impl MetricsTable {
    /// The column `name` (empty if absent).
    pub fn column(&self, name: &str) -> &[f64] {
        self.columns.get(name).map(Vec::as_slice).unwrap_or(&[])
    }

    /// The table of `rows` of an experiment, as `metrics.csv` would give it.
    pub fn of_rows(exp: &Experiment, rows: &[CycleMetrics]) -> MetricsTable {
        parse_csv(&render_csv(exp, rows)).expect("rendered metrics parse")
    }
}

/// `metrics.csv`'s text: a header, then one row per cycle — cycle, phase, trials,
/// outcomes, mean steps, the divergence watch, trials and successes per task, the gating
/// outputs ([`gating_columns`]), the biases ([`bias_columns`]) and the arrivals per row
/// ([`arrival_columns`]).
pub fn render_csv(exp: &Experiment, rows: &[CycleMetrics]) -> String {
    let names: Vec<String> = exp.tasks().iter().map(|t| t.name.clone()).collect();
    let mut header: Vec<String> =
        ["cycle", "phase", "trials", "successes", "collisions", "timeouts", "mean_steps", "max_abs_weight"].map(String::from).to_vec();
    header.extend(names.iter().map(|n| format!("trials_{n}")));
    header.extend(names.iter().map(|n| format!("successes_{n}")));
    header.extend(gating_columns(exp));
    header.extend(bias_columns(exp));
    let arrivals = arrival_columns(exp);
    header.extend(arrivals.iter().cloned());
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&header).expect("in memory");
    for m in rows {
        let mut r: Vec<String> = vec![
            m.cycle.to_string(),
            m.phase.to_string(),
            m.trials.to_string(),
            m.successes.to_string(),
            m.collisions.to_string(),
            m.timeouts.to_string(),
            format!("{:.3}", m.steps as f64 / m.trials.max(1) as f64),
            m.max_abs_weight.to_string(),
        ];
        r.extend(m.task_trials.iter().map(u32::to_string));
        r.extend(m.task_successes.iter().map(u32::to_string));
        r.extend(m.gating.iter().chain(&m.bias).map(|v| v.to_string()));
        // (A row without arrivals has empty cells: NaN when read.)
        r.extend((0..arrivals.len()).map(|i| m.arrivals.get(i).map(u32::to_string).unwrap_or_default()));
        w.write_record(&r).expect("in memory");
    }
    String::from_utf8(w.into_inner().expect("in memory")).expect("CSV of numbers is UTF-8")
}

/// Parses `metrics.csv`'s text. A value that is not a number reads as NaN; a row of another
/// length than the header is an error naming its line.
pub fn parse_csv(text: &str) -> Result<MetricsTable, String> {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let headers: Vec<String> = reader.headers().map_err(|e| e.to_string())?.iter().map(String::from).collect();
    let mut columns: BTreeMap<String, Vec<f64>> = headers.iter().map(|h| (h.clone(), Vec::new())).collect();
    let mut rows = 0;
    for record in reader.records() {
        let record = record.map_err(|e| e.to_string())?;
        for (h, v) in headers.iter().zip(record.iter()) {
            columns.get_mut(h).expect("a header").push(v.trim().parse().unwrap_or(f64::NAN));
        }
        rows += 1;
    }
    Ok(MetricsTable { columns, rows })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Scale;

    /// Property: the header of `metrics.csv` is the schema's — the fixed columns, then per
    /// task, then `gating_column` for every gating row and module, `bias_column` for every
    /// composite stage and joint, `arrival_column` for every gating row, nothing else and in
    /// that order — and each named column reads back the value written into its place, for
    /// the baseline, twelve composites, six modules and the monolithic learner (no gating).
    #[test]
    fn the_header_round_trips_through_the_column_names() {
        for preset in ["baseline", "twelve-composites", "six-modules", "monolithic", "reward-machine"] {
            let exp = Experiment::preset(preset, Scale::Quick).unwrap();
            let rows = exp.gating_rows();
            let gated = exp.learner.architecture.gated();
            let modules = if gated { exp.learner.modules } else { 0 };
            let composite_rows: Vec<(String, u8)> = exp
                .tasks()
                .iter()
                .filter(|t| t.is_composite())
                .flat_map(|t| t.stage_augms().into_iter().map(|u| (t.name.clone(), u)))
                .collect();
            let mut m = CycleMetrics { cycle: 1, phase: 2, trials: 10, steps: 100, ..Default::default() };
            m.task_trials = (0..exp.tasks().len() as u32).collect();
            m.task_successes = vec![0; exp.tasks().len()];
            m.gating = (0..rows.len() * modules).map(|i| i as f32 + 0.5).collect();
            m.bias = (0..if gated { composite_rows.len() * 2 } else { 0 }).map(|i| -(i as f32) - 0.25).collect();
            m.arrivals = (0..rows.len() as u32).map(|i| 7 * i).collect();
            let text = render_csv(&exp, std::slice::from_ref(&m));
            let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
            let mut expected: Vec<String> =
                ["cycle", "phase", "trials", "successes", "collisions", "timeouts", "mean_steps", "max_abs_weight"]
                    .map(String::from)
                    .to_vec();
            expected.extend(exp.tasks().iter().map(|t| format!("trials_{}", t.name)));
            expected.extend(exp.tasks().iter().map(|t| format!("successes_{}", t.name)));
            for (_, t, u) in &rows {
                expected.extend((1..=modules).map(|k| gating_column(t, *u, k)));
            }
            if gated {
                for (t, u) in &composite_rows {
                    expected.extend((1..=2).map(|j| bias_column(t, *u, j)));
                }
            }
            expected.extend(rows.iter().map(|(_, t, u)| arrival_column(t, *u)));
            assert_eq!(header, expected, "{preset}");
            let table = parse_csv(&text).unwrap();
            for (r, (_, t, u)) in rows.iter().enumerate() {
                for k in 1..=modules {
                    assert_eq!(table.column(&gating_column(t, *u, k)), [m.gating[r * modules + k - 1] as f64], "{preset} {t} {u} m{k}");
                }
                assert_eq!(table.column(&arrival_column(t, *u)), [m.arrivals[r] as f64]);
            }
            for (r, (t, u)) in composite_rows.iter().enumerate().filter(|_| gated) {
                for j in 1..=2 {
                    assert_eq!(table.column(&bias_column(t, *u, j)), [m.bias[r * 2 + j - 1] as f64]);
                }
            }
        }
    }
}
