//! The per-seed columns, named in one place: `summary.csv` (`sweep::summary`) writes them,
//! the report's per-seed table (`report::table`) holds them and the claims read them. A
//! column is a measure alone (`recovery`) or a prefix with a task's or a cycle's name
//! (`greedy_C1`, `success_at_300`, `divergence_C1/1` for a stage's gating row).

/// Greedy success on a task, on eval's held-out starts.
pub const GREEDY: &str = "greedy_";
/// The module an elemental task's gating chose at the end.
pub const MODULE_OF: &str = "module_of_";
/// Whether a composite is decomposed at the end (0/1).
pub const DECOMPOSED: &str = "decomposed_";
/// The cycle by which a task's gating (or a stage's row, `<composite>/<stage>`) diverged.
pub const DIVERGENCE: &str = "divergence_";
/// The cycle by which every stage of a composite had diverged.
pub const DECOMPOSED_AT: &str = "decomposed_at_";
/// The success rate at a fixed cycle.
pub const SUCCESS_AT: &str = "success_at_";

pub const ALL_DECOMPOSED: &str = "all_decomposed";
pub const DIVERGED: &str = "diverged";
/// The cycle by which phase 2's successes are back to 95 % of phase 1's last.
pub const RECOVERY: &str = "recovery";
pub const DIVERGED_AT: &str = "diverged_at";
pub const AGENT_STEPS: &str = "agent_steps";
pub const SECONDS: &str = "seconds";
/// The modules the gating uses across the elemental tasks.
pub const MODULES_USED: &str = "modules_used";
/// The first phase-2 cycle's success rate over the last phase-1 cycle's.
pub const DROP_RATIO: &str = "drop_ratio";
/// The deepest fall of phase 1's success curve below its running peak.
pub const PHASE1_DIP: &str = "phase1_dip";

/// The column `prefix` + `name`.
pub fn of(prefix: &str, name: impl std::fmt::Display) -> String {
    format!("{prefix}{name}")
}

/// The rest of a `decomposed_*` column that is a composite's end state, not its
/// `decomposed_at_*` cycle.
pub fn decomposed_composite(column: &str) -> Option<&str> {
    column.strip_prefix(DECOMPOSED).filter(|rest| column.strip_prefix(DECOMPOSED_AT).is_none() && !rest.is_empty())
}
