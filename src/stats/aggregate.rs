//! Aggregates over a suite of tasks (Agarwal et al. 2021, "Deep RL at the edge of the
//! statistical precipice"; their library rliable 1.2.0 is the reference): scores as a
//! matrix of runs × tasks (a run is a seed), the interquartile mean of all its cells, the
//! probability of improvement of one learner over another, and stratified bootstrap
//! confidence intervals, which resample the runs of each task independently.
//!
//! The runs stay the unit: a resample draws, for every (run, task) cell, a run of the same
//! task, so that no task's weight in the aggregate changes and every value still comes from
//! one seed's learner.

use ndarray::{Array2, ArrayView2};
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::descriptive::{iqm, quantile_of_sorted};
use super::intervals::{uniform_index, Interval};

/// The interquartile mean of every cell of `scores` (runs × tasks), as rliable's
/// `aggregate_iqm` (`scipy.stats.trim_mean(scores, 0.25, axis=None)`): the cells sorted,
/// ⌊n/4⌋ dropped from each end, the rest averaged. NaN for no cells.
pub fn aggregate_iqm(scores: ArrayView2<'_, f64>) -> f64 {
    let cells: Vec<f64> = scores.iter().copied().collect();
    iqm(&cells)
}

/// The probability that learner X outperforms learner Y on a task, averaged over tasks, as
/// rliable's `probability_of_improvement`: per task, P(X > Y) over every pair of a run of
/// X and a run of Y, ties counting one half (the Mann–Whitney U of X over Y divided by
/// n_X n_Y), then the mean over tasks. `x` and `y` are runs × tasks with the same tasks
/// (columns); their numbers of runs may differ. NaN without tasks or runs.
pub fn probability_of_improvement(x: ArrayView2<'_, f64>, y: ArrayView2<'_, f64>) -> f64 {
    assert_eq!(x.ncols(), y.ncols(), "the same tasks for both learners");
    let (tasks, nx, ny) = (x.ncols(), x.nrows(), y.nrows());
    if tasks == 0 || nx == 0 || ny == 0 {
        return f64::NAN;
    }
    let mut sum = 0.0;
    for m in 0..tasks {
        let mut u = 0.0;
        for &a in x.column(m) {
            for &b in y.column(m) {
                u += if a > b {
                    1.0
                } else if a == b {
                    0.5
                } else {
                    0.0
                };
            }
        }
        sum += u / (nx * ny) as f64;
    }
    sum / tasks as f64
}

/// The percentile stratified bootstrap interval of `statistic` of the score matrices
/// `samples` (each runs × tasks), as rliable's `get_interval_estimates(…,
/// method="percentile")`: in each of `resamples` resamples every matrix is resampled on its
/// own (rliable's `StratifiedIndependentBootstrap`; for one matrix its `StratifiedBootstrap`),
/// each (run, task) cell taking the value of a uniformly drawn run of the same task; the
/// interval is the α/2 and 1 − α/2 linear quantiles (numpy's `percentile`) of the
/// statistics, α = 1 − level.
///
/// Randomness as [`super::bootstrap_ci`]'s: one Xoshiro256++ stream from `seed`, cells drawn
/// in order (matrix, then row-major), so an interval is reproducible bit for bit.
/// [`stratified_ci_of_draws`] takes the draws instead (to replay another library's).
///
/// Degenerate input (lo = hi = NaN): a matrix without runs, `resamples == 0`, `level` not
/// inside (0, 1), or a statistic that returns NaN on some resample.
pub fn stratified_bootstrap_ci(
    samples: &[ArrayView2<'_, f64>],
    statistic: impl Fn(&[Array2<f64>]) -> f64,
    resamples: usize,
    level: f64,
    seed: u64,
) -> Interval {
    if samples.iter().any(|s| s.nrows() == 0) {
        return Interval::undefined(level);
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let draws = (0..resamples)
        .map(|_| samples.iter().map(|s| Array2::from_shape_fn(s.dim(), |_| uniform_index(&mut rng, s.nrows()))).collect::<Vec<_>>());
    stratified_ci_of_draws(samples, statistic, draws, level)
}

/// [`stratified_bootstrap_ci`] with the draws given: each item of `draws` is one resample,
/// for every matrix of `samples` a matrix of its shape whose cell (n, m) is the run whose
/// task-m score fills cell (n, m) of the resample.
pub fn stratified_ci_of_draws(
    samples: &[ArrayView2<'_, f64>],
    statistic: impl Fn(&[Array2<f64>]) -> f64,
    draws: impl IntoIterator<Item = Vec<Array2<usize>>>,
    level: f64,
) -> Interval {
    if !(level > 0.0 && level < 1.0) {
        return Interval::undefined(level);
    }
    let mut stats = Vec::new();
    for draw in draws {
        assert_eq!(draw.len(), samples.len(), "one draw matrix per score matrix");
        let resample: Vec<Array2<f64>> = samples
            .iter()
            .zip(&draw)
            .map(|(s, idx)| {
                assert_eq!(idx.dim(), s.dim(), "a draw matrix has its score matrix's shape");
                Array2::from_shape_fn(s.dim(), |(n, m)| s[[idx[[n, m]], m]])
            })
            .collect();
        stats.push(statistic(&resample));
    }
    if stats.is_empty() || stats.iter().any(|s| s.is_nan()) {
        return Interval::undefined(level);
    }
    stats.sort_by(f64::total_cmp);
    let alpha = 1.0 - level;
    Interval { lo: quantile_of_sorted(&stats, alpha / 2.0), hi: quantile_of_sorted(&stats, 1.0 - alpha / 2.0), level }
}
