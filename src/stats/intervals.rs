//! Confidence intervals: the percentile bootstrap for any statistic of the per-seed values,
//! and the Wilson score interval for a proportion of seeds.

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use statrs::distribution::{ContinuousCDF, Normal};

use super::debug_assert_finite;
use super::descriptive::quantile_of_sorted;

/// A two-sided confidence interval `[lo, hi]` at confidence `level` (e.g. 0.95).
///
/// An interval that could not be computed (see each constructor) has `lo` and `hi` NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
    pub level: f64,
}

impl Interval {
    pub(super) fn undefined(level: f64) -> Interval {
        Interval { lo: f64::NAN, hi: f64::NAN, level }
    }

    /// `lo ≤ x ≤ hi` (closed). False for an undefined interval.
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
}

/// Percentile bootstrap confidence interval for `statistic` of `sample` (Efron & Tibshirani
/// 1993, §13.3).
///
/// Draws `resamples` bootstrap samples, each of `n = sample.len()` values drawn uniformly with
/// replacement from `sample`, evaluates `statistic` on each, and returns the `α/2` and
/// `1 − α/2` quantiles of those `resamples` values, `α = 1 − level`, by linear interpolation
/// ([`super::quantile`], numpy's default `"linear"`). It is two-sided and equal-tailed; it
/// makes no bias or skewness correction (not BCa), so at small n it under-covers slightly
/// (≈ 93–94 % nominal 95 % for the mean of 30 normal values).
///
/// Randomness: one [`Xoshiro256PlusPlus`] stream from `SeedableRng::seed_from_u64(seed)`;
/// each index is drawn with Lemire's multiply-and-reject method (Lemire 2019, "Fast random
/// integer generation in an interval"), which is exactly uniform on `0..n` — no modulo bias.
/// Resamples are drawn in order, indices in order within a resample, so the same
/// `(sample, statistic, resamples, level, seed)` gives the same interval bit for bit (for a
/// deterministic `statistic`; Rust does not reorder or fuse float operations), and a
/// different seed gives a different, independent one.
///
/// `statistic` receives each resample as a slice of length n and should return a finite
/// value (e.g. [`super::mean`], [`super::iqm`], [`super::median`]).
///
/// Degenerate input (returns `lo = hi = NaN`, never panics): empty sample; `resamples == 0`;
/// `level` not strictly inside (0, 1); `statistic` returned NaN on some resample. n = 1 (or a
/// constant sample) gives the degenerate interval `[s, s]` with `s` the statistic of the sample.
pub fn bootstrap_ci(sample: &[f64], statistic: impl Fn(&[f64]) -> f64, resamples: usize, level: f64, seed: u64) -> Interval {
    debug_assert_finite(sample);
    let n = sample.len();
    if n == 0 || resamples == 0 || !(level > 0.0 && level < 1.0) {
        return Interval::undefined(level);
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut resample = vec![0.0; n];
    let mut stats = Vec::with_capacity(resamples);
    for _ in 0..resamples {
        for slot in resample.iter_mut() {
            *slot = sample[uniform_index(&mut rng, n)];
        }
        stats.push(statistic(&resample));
    }
    if stats.iter().any(|s| s.is_nan()) {
        return Interval::undefined(level);
    }
    stats.sort_by(f64::total_cmp);
    let alpha = 1.0 - level;
    Interval { lo: quantile_of_sorted(&stats, alpha / 2.0), hi: quantile_of_sorted(&stats, 1.0 - alpha / 2.0), level }
}

/// A uniform integer in `0..n` (n ≥ 1) by Lemire's method: the high word of `x·n` for a
/// uniform 64-bit `x` is uniform on `0..n` once the `2⁶⁴ mod n` low words that would
/// over-represent some outputs are rejected.
pub(super) fn uniform_index(rng: &mut Xoshiro256PlusPlus, n: usize) -> usize {
    let n = n as u64;
    let mut m = u128::from(rng.next_u64()) * u128::from(n);
    if (m as u64) < n {
        let threshold = n.wrapping_neg() % n;
        while (m as u64) < threshold {
            m = u128::from(rng.next_u64()) * u128::from(n);
        }
    }
    (m >> 64) as usize
}

/// Wilson score interval for a binomial proportion (Wilson 1927), without continuity
/// correction: with `p̂ = k/n` and `z = Φ⁻¹(1 − α/2)`, `α = 1 − level`,
///
/// `(p̂ + z²/(2n)) / (1 + z²/n)  ±  z/(1 + z²/n) · √( p̂(1 − p̂)/n + z²/(4n²) )`,
///
/// clipped to [0, 1], with `lo = 0` exactly for k = 0 and `hi = 1` exactly for k = n (where
/// the formula gives those values up to rounding). It is statsmodels'
/// `proportion_confint(k, n, alpha=1-level, method="wilson")`. Used for "k of n seeds
/// decomposed the task", where the normal (Wald) interval collapses at k = 0 and k = n.
///
/// Degenerate input: n = 0 → `[0, 1]` (no seed says nothing); `k > n` or `level` not
/// strictly inside (0, 1) → `lo = hi = NaN`.
pub fn wilson(k: usize, n: usize, level: f64) -> Interval {
    if k > n || !(level > 0.0 && level < 1.0) {
        return Interval::undefined(level);
    }
    if n == 0 {
        return Interval { lo: 0.0, hi: 1.0, level };
    }
    let z = standard_normal().inverse_cdf(1.0 - (1.0 - level) / 2.0);
    let (nf, p) = (n as f64, k as f64 / n as f64);
    let z2 = z * z;
    let denom = 1.0 + z2 / nf;
    let center = (p + z2 / (2.0 * nf)) / denom;
    let half = z * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt() / denom;
    let lo = if k == 0 { 0.0 } else { (center - half).clamp(0.0, 1.0) };
    let hi = if k == n { 1.0 } else { (center + half).clamp(0.0, 1.0) };
    Interval { lo, hi, level }
}

pub(super) fn standard_normal() -> Normal {
    Normal::standard()
}

#[cfg(test)]
mod unit {
    use super::uniform_index;
    use rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Every index in `0..n` is drawn, none outside, each within 3 % of n/draws (the binomial
    /// SE at 10⁵ draws per bucket is 0.3 %), including n = 1 and a non-power of two.
    #[test]
    fn uniform_index_covers_the_range_evenly() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        for n in [1usize, 3, 7, 30] {
            let draws = 100_000 * n;
            let mut counts = vec![0usize; n];
            for _ in 0..draws {
                counts[uniform_index(&mut rng, n)] += 1;
            }
            for (i, &c) in counts.iter().enumerate() {
                let rel = (c as f64 - 100_000.0).abs() / 100_000.0;
                assert!(rel < 0.03, "n = {n}, index {i}: {c} draws");
            }
        }
    }
}
