//! The timing measures of one learner (SPEC §4.3), computed from its per-cycle metrics alone
//! (`metrics.csv`), so that every run directory gets them without new training:
//!
//! - **divergence** of a (task, augm) row of the gating table: the first cycle from which one
//!   module's output s leads every other module's by at least a margin (default [`MARGIN`])
//!   and keeps that lead, with the same module, to the last cycle;
//! - **decomposed at** for a composite task: the first cycle from which, at every cycle to the
//!   last, each of its stages strictly prefers the module that its elemental task strictly
//!   prefers, and the elemental tasks prefer distinct modules;
//! - **recovery**: the first cycle of phase 2 whose success rate is back to 95 % of the last
//!   phase-1 cycle's (the paper: "in the next 25 cycles");
//! - **success at** a few fixed points of the schedule: a quarter, half and all of phase 1,
//!   a quarter of phase 2 and the end (for the paper's schedule: cycles 50, 100, 200, 225,
//!   300), as a fraction of the cycle's trials.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::engine::{gating_column, MetricsTable};
use crate::experiment::Experiment;
use crate::tasks::augm_name;

/// The gating lead (in units of s, so a factor e in the prior g) that counts as "diverged".
pub const MARGIN: f64 = 1.0;

/// Recovery is a return to this fraction of the last phase-1 cycle's success rate.
pub const RECOVERY: f64 = 0.95;

pub use crate::learner::DIVERGENCE_BOUND;

/// A learner's timing measures (cycles are 1-based; `None`: never, or not applicable).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// The margin used for the divergence cycles.
    pub margin: f64,
    /// Per elemental task: the cycle its gating row (augm 000) diverges.
    pub divergence: BTreeMap<String, Option<u32>>,
    /// Per composite stage, keyed `C1/001`: the cycle its gating row diverges.
    pub stage_divergence: BTreeMap<String, Option<u32>>,
    /// Per composite: the cycle from which it stays decomposed to the end.
    pub decomposed_at: BTreeMap<String, Option<u32>>,
    /// The first phase-2 cycle with success back to 95 % of the last phase-1 cycle's.
    pub recovery: Option<u32>,
    /// The success rate (successes / trials) at the cycles of [`checkpoints`], keyed by cycle.
    pub success_at: BTreeMap<u32, f64>,
    /// The first cycle whose largest |Q weight| exceeds [`DIVERGENCE_BOUND`] or is not finite.
    #[serde(default)]
    pub diverged_at: Option<u32>,
}

/// The cycles at which [`Timing::success_at`] is taken for a schedule of `e` + `c` cycles:
/// E/4, E/2, E, E + C/4, E + C (those that exist, without repeats).
pub fn checkpoints(e: u32, c: u32) -> Vec<u32> {
    let mut out: Vec<u32> = [e / 4, e / 2, e, e + c / 4, e + c].into_iter().filter(|&k| k >= 1).collect();
    out.dedup();
    out
}

/// The gating outputs of row (task, augm) per module: `columns[module][cycle]`.
fn row<'a>(table: &'a MetricsTable, task: &str, augm: u8, modules: usize) -> Vec<&'a [f64]> {
    (1..=modules).map(|m| table.column(&gating_column(task, augm, m))).collect()
}

/// The leader of a row at cycle index `c` (the first of equals) and its lead over the
/// runner-up: 0 on a tie, +∞ with a single module; `None` if a value is missing or not finite.
fn leader(row: &[&[f64]], c: usize) -> Option<(usize, f64)> {
    let values: Vec<f64> = row.iter().map(|col| col.get(c).copied().unwrap_or(f64::NAN)).collect();
    if values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let best = (0..values.len()).fold(0, |b, i| if values[i] > values[b] { i } else { b });
    let second = values.iter().enumerate().filter(|(i, _)| *i != best).map(|(_, v)| *v).fold(f64::NEG_INFINITY, f64::max);
    Some((best, values[best] - second))
}

/// The first cycle (1-based, from `cycles`) of the final run of cycles in which `holds` is
/// true at every cycle; `None` if it is false at the last.
fn final_run(cycles: &[f64], holds: impl Fn(usize) -> bool) -> Option<u32> {
    let n = cycles.len();
    if n == 0 || !holds(n - 1) {
        return None;
    }
    let mut first = n - 1;
    while first > 0 && holds(first - 1) {
        first -= 1;
    }
    Some(cycles[first] as u32)
}

/// The divergence cycle of a gating row: one module leads by ≥ `margin` with the same module
/// from that cycle to the last.
pub fn divergence(table: &MetricsTable, task: &str, augm: u8, modules: usize, margin: f64) -> Option<u32> {
    let r = row(table, task, augm, modules);
    let cycles = table.column("cycle");
    let last = leader(&r, cycles.len().checked_sub(1)?)?;
    final_run(cycles, |c| leader(&r, c).is_some_and(|(m, lead)| m == last.0 && lead >= margin))
}

/// Every timing measure of a learner of `exp` from its metrics, with gating margin `margin`.
pub fn timing(exp: &Experiment, table: &MetricsTable, margin: f64) -> Timing {
    let modules = exp.modules();
    let cycles = table.column("cycle");
    let mut t = Timing { margin, ..Timing::default() };
    for e in &exp.elemental {
        t.divergence.insert(e.name.clone(), divergence(table, &e.name, 0, modules, margin));
    }
    let elemental_rows: Vec<Vec<&[f64]>> = exp.elemental.iter().map(|e| row(table, &e.name, 0, modules)).collect();
    // The module each elemental task strictly prefers at cycle c, if they are distinct.
    let elemental_modules = |c: usize| -> Option<Vec<usize>> {
        let ms: Vec<usize> =
            elemental_rows.iter().map(|r| leader(r, c).filter(|(_, lead)| *lead > 0.0).map(|(m, _)| m)).collect::<Option<_>>()?;
        let mut sorted = ms.clone();
        sorted.sort_unstable();
        sorted.dedup();
        (sorted.len() == ms.len()).then_some(ms)
    };
    for comp in &exp.composite {
        for u in comp.stage_augms() {
            t.stage_divergence.insert(format!("{}/{}", comp.name, augm_name(u)), divergence(table, &comp.name, u, modules, margin));
        }
        let stages: Vec<(Option<usize>, Vec<&[f64]>)> = comp
            .stages
            .iter()
            .zip(comp.stage_augms())
            .map(|(&d, u)| (exp.elemental_index(d), row(table, &comp.name, u, modules)))
            .collect();
        let decomposed = |c: usize| {
            let Some(ms) = elemental_modules(c) else { return false };
            stages.iter().all(|(e, r)| e.is_some_and(|e| leader(r, c).is_some_and(|(m, lead)| lead > 0.0 && m == ms[e])))
        };
        t.decomposed_at.insert(comp.name.clone(), final_run(cycles, decomposed));
    }
    let rate = |c: usize| {
        let trials = table.column("trials").get(c).copied().unwrap_or(f64::NAN);
        table.column("successes").get(c).copied().unwrap_or(f64::NAN) / trials
    };
    let e = exp.schedule.cycles_elemental as usize;
    if e >= 1 && cycles.len() > e {
        let before = rate(e - 1);
        t.recovery = (e..cycles.len()).find(|&c| rate(c) >= RECOVERY * before).map(|c| cycles[c] as u32);
    }
    t.diverged_at = table
        .column("max_abs_weight")
        .iter()
        .zip(cycles)
        .find(|(w, _)| !w.is_finite() || w.abs() > DIVERGENCE_BOUND)
        .map(|(_, &c)| c as u32);
    for k in checkpoints(exp.schedule.cycles_elemental, exp.schedule.cycles_composite) {
        if let Some(c) = cycles.iter().position(|&x| x as u32 == k) {
            t.success_at.insert(k, rate(c));
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoints_of_the_papers_schedule() {
        assert_eq!(checkpoints(200, 100), vec![50, 100, 200, 225, 300]);
        assert_eq!(checkpoints(60, 20), vec![15, 30, 60, 65, 80]);
        assert_eq!(checkpoints(2, 0), vec![1, 2]);
    }

    #[test]
    fn final_run_finds_the_start_of_the_last_stretch() {
        let cycles: Vec<f64> = (1..=6).map(f64::from).collect();
        let v = [false, true, false, true, true, true];
        assert_eq!(final_run(&cycles, |c| v[c]), Some(4));
        assert_eq!(final_run(&cycles, |c| c < 5), None);
        assert_eq!(final_run(&cycles, |_| true), Some(1));
    }

    #[test]
    fn a_tie_is_no_leader_and_a_nan_no_measure() {
        let a = [1.0, 2.0];
        let b = [1.0, 0.5];
        let r: Vec<&[f64]> = vec![&a, &b];
        assert_eq!(leader(&r, 0), Some((0, 0.0)));
        assert_eq!(leader(&r, 1), Some((0, 1.5)));
        let n = [f64::NAN, 0.0];
        assert_eq!(leader(&[&n[..], &b[..]], 0), None);
    }
}
