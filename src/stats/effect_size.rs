//! Effect sizes for two arms of an ablation, to report next to the p-values: how large the
//! difference is, not only whether it is detectable with this many seeds.

use super::debug_assert_finite;
use super::descriptive::{mean, sum_sq_dev};
use super::hypothesis::RankSum;

/// Hedges' g: Cohen's d with the pooled standard deviation, times Hedges' small-sample
/// bias correction.
///
/// `d = (x̄_a − x̄_b) / s_p`, `s_p² = (Σ(aᵢ − x̄_a)² + Σ(b_j − x̄_b)²) / (n_a + n_b − 2)`, and
/// `g = J·d` with the usual approximation `J = 1 − 3 / (4(n_a + n_b) − 9)`, i.e.
/// `1 − 3/(4·df − 1)` for `df = n_a + n_b − 2` (Hedges 1981; relative to the exact
/// `Γ(df/2) / (√(df/2)·Γ((df − 1)/2))` it is 0.3 % high at df = 4 and 10⁻⁵ at 32 + 32 seeds).
/// Positive when `a` has the larger mean.
///
/// Degenerate input, never a panic: an empty sample, or `n_a + n_b ≤ 3` (df ≤ 1, where
/// `J = 0`, exactly as well as approximately, and g says nothing) → NaN; zero pooled
/// variance (both samples constant) → `±∞` if the means differ, NaN if they are equal (the
/// IEEE quotient; a report should print the raw difference instead).
pub fn hedges_g(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_finite(a);
    debug_assert_finite(b);
    let (na, nb) = (a.len(), b.len());
    if na == 0 || nb == 0 || na + nb <= 3 {
        return f64::NAN;
    }
    let n = (na + nb) as f64;
    let pooled_sd = ((sum_sq_dev(a) + sum_sq_dev(b)) / (n - 2.0)).sqrt();
    let d = (mean(a) - mean(b)) / pooled_sd;
    let j = 1.0 - 3.0 / (4.0 * n - 9.0);
    j * d
}

/// Rank-biserial correlation (Glass 1965; Kerby 2014) from the Mann–Whitney statistic of
/// `a`: `r = 2·U₁/(n_a·n_b) − 1 = P(a > b) − P(a < b)` for a random pair of one seed from
/// each arm, ties counting ½ to each side ([`super::mann_whitney`]'s `u`).
///
/// Sign convention: positive when values of `a` tend to be larger; `r = 1` when every `a`
/// exceeds every `b`, `−1` for the reverse, 0 for complete overlap (including all values
/// tied).
///
/// Degenerate input, never a panic: an empty sample → NaN.
pub fn rank_biserial(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_finite(a);
    debug_assert_finite(b);
    if a.is_empty() || b.is_empty() {
        return f64::NAN;
    }
    // (U₁ − U₂)/(n_a n_b) with U₂ = n_a n_b − U₁: the numerator is exact (a multiple of ½),
    // so r has one rounding and swapping a and b negates it exactly.
    let pairs = (a.len() * b.len()) as f64;
    (2.0 * RankSum::of(a, b).u1 - pairs) / pairs
}
