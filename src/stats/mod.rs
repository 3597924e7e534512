//! Statistics across seeds, SPEC §7: mean, median, IQM, bootstrap CIs, Wilson, Welch,
//! Mann–Whitney, effect sizes, Holm, and the aggregates over a suite of tasks (IQM,
//! probability of improvement, stratified bootstrap CIs: [`aggregate`]).
//!
//! The seed is the unit of analysis: every function takes one value per seed (a seed's final
//! greedy success rate, its return, its episodes to criterion, …) and never pools episodes
//! across seeds, because episodes of one seed share a learner and are not independent.
//!
//! Conventions shared by the whole module:
//! - Inputs are plain slices of **finite** `f64`. Callers filter NaN and ±∞ before calling
//!   (a seed that diverged is a fact for the report to state, not a value to average). Debug
//!   builds assert finiteness; release builds never panic on non-finite input, but the result
//!   is then unspecified. ([`holm`] takes p-values instead and defines what a NaN one does.)
//! - A quantity that is undefined for the given input (the mean of nothing, the standard
//!   deviation of one value, a test on an empty sample) is returned as NaN rather than as an
//!   error or a panic, so that a report can print "n/a" for one cell and go on. Each function
//!   states exactly when that happens.
//! - Tests are two-sided. Reference implementations are SciPy 1.17 and statsmodels 0.15;
//!   `tests/it/stats.rs` checks the numbers against them and
//!   `experiments/stats_reference/reference.py` regenerates those numbers.
//! - The only randomness (the bootstrap) comes from a [`rand_xoshiro::Xoshiro256PlusPlus`]
//!   seeded from an explicit `u64`, so every interval in a report is reproducible bit for bit.
//!
//! The t and normal distributions come from `statrs`; the exact Mann–Whitney null
//! distribution is counted here (see [`mann_whitney`]).

pub mod aggregate;
mod descriptive;
mod effect_size;
mod hypothesis;
mod intervals;
mod multiplicity;

pub use aggregate::{aggregate_iqm, probability_of_improvement, stratified_bootstrap_ci, stratified_ci_of_draws};
pub use descriptive::{iqm, mean, median, quantile, std_dev};
pub use effect_size::{hedges_g, rank_biserial};
pub use hypothesis::{fisher_exact, mann_whitney, welch, MannWhitney, MwuMethod, TTest};
pub use intervals::{bootstrap_ci, wilson, Interval};
pub use multiplicity::holm;

/// Sorts a copy of `sample` ascending. `total_cmp` keeps this panic-free even if a NaN slips
/// through in a release build.
fn sorted(sample: &[f64]) -> Vec<f64> {
    let mut v = sample.to_vec();
    v.sort_by(f64::total_cmp);
    v
}

fn debug_assert_finite(sample: &[f64]) {
    debug_assert!(sample.iter().all(|x| x.is_finite()), "stats: sample values must be finite (filter NaN/inf first)");
}
