//! `summary.csv`: one row per learner of a sweep — variant, seed, greedy success per task, the
//! module of each elemental task, decomposed per composite, diverged, agent steps, and the
//! timing measures (gating divergence per elemental task, decomposed-at per composite, the
//! phase-2 recovery, success at fixed cycles, the cycle divergence began; empty: never).

use std::path::Path;

use super::plan::Plan;
use crate::rundir::{write_atomic, OutputError};
use crate::summary::{column, Summary};

/// Writes `summary.csv` for `summaries` (in plan order) at `path`.
pub fn write_csv(path: &Path, plan: &Plan, summaries: &[Summary]) -> Result<(), OutputError> {
    write_atomic(path, csv(plan, summaries).as_bytes())
}

/// `summary.csv`'s text for `summaries` (in plan order).
pub fn csv(plan: &Plan, summaries: &[Summary]) -> String {
    let mut tasks: Vec<String> = Vec::new();
    let mut composites: Vec<String> = Vec::new();
    for e in &plan.experiments {
        for t in e.tasks() {
            if !tasks.contains(&t.name) {
                tasks.push(t.name.clone());
            }
            if t.is_composite() && !composites.contains(&t.name) {
                composites.push(t.name.clone());
            }
        }
    }
    let elemental: Vec<String> = plan.experiments[0].elemental.iter().map(|t| t.name.clone()).collect();
    let mut header = vec!["variant".to_string(), "seed".to_string()];
    header.extend(tasks.iter().map(|t| column::of(column::GREEDY, t)));
    header.extend(elemental.iter().map(|t| column::of(column::MODULE_OF, t)));
    header.extend(composites.iter().map(|t| column::of(column::DECOMPOSED, t)));
    header.extend([column::ALL_DECOMPOSED, column::DIVERGED].map(String::from));
    let mut checkpoints: Vec<u32> = summaries.iter().flat_map(|s| s.timing.success_at.keys().copied()).collect();
    checkpoints.sort_unstable();
    checkpoints.dedup();
    header.extend(elemental.iter().map(|t| column::of(column::DIVERGENCE, t)));
    header.extend(composites.iter().map(|t| column::of(column::DECOMPOSED_AT, t)));
    header.push(column::RECOVERY.into());
    header.extend(checkpoints.iter().map(|k| column::of(column::SUCCESS_AT, k)));
    header.extend([column::DIVERGED_AT, column::AGENT_STEPS, column::SECONDS].map(String::from));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&header).expect("in memory");
    for s in summaries {
        let mut row = vec![s.variant.clone(), s.seed.to_string()];
        let cell = |v: Option<&serde_json::Value>| v.map(|v| v.to_string()).unwrap_or_default();
        row.extend(tasks.iter().map(|t| cell(s.greedy_success.get(t))));
        row.extend(elemental.iter().map(|t| cell(s.module_of.get(t))));
        row.extend(composites.iter().map(|t| cell(s.decomposed.get(t))));
        row.push(s.all_decomposed().map(|d| d.to_string()).unwrap_or_default());
        row.push(s.diverged.to_string());
        let cycle = |c: Option<&Option<u32>>| c.copied().flatten().map(|c| c.to_string()).unwrap_or_default();
        let t = &s.timing;
        row.extend(elemental.iter().map(|e| cycle(t.divergence.get(e))));
        row.extend(composites.iter().map(|c| cycle(t.decomposed_at.get(c))));
        row.push(cycle(Some(&t.recovery)));
        row.extend(checkpoints.iter().map(|k| t.success_at.get(k).map(|v| format!("{v:.4}")).unwrap_or_default()));
        row.push(cycle(Some(&t.diverged_at)));
        row.push(s.agent_steps.to_string());
        row.push(format!("{:.1}", s.seconds));
        w.write_record(&row).expect("in memory");
    }
    String::from_utf8(w.into_inner().expect("in memory")).expect("CSV of UTF-8 names and numbers")
}
