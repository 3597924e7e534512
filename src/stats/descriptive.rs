//! Location and spread of one sample of per-seed values.

use super::{debug_assert_finite, sorted};

/// Arithmetic mean `x̄ = (1/n) Σ xᵢ`.
///
/// Computed as `x₁ + (1/n) Σ (xᵢ − x₁)`: algebraically the same, but exact for a constant
/// sample (a constant sample then has a [`std_dev`] of exactly 0, which the tests and effect
/// sizes rely on to detect zero variance) and less prone to cancellation when the values share
/// a large offset. Agrees with `numpy.mean` to a few ulp.
///
/// Degenerate input: empty → NaN; n = 1 → that value.
pub fn mean(sample: &[f64]) -> f64 {
    debug_assert_finite(sample);
    let Some(&x1) = sample.first() else {
        return f64::NAN;
    };
    let shifted_sum: f64 = sample.iter().map(|&x| x - x1).sum();
    x1 + shifted_sum / sample.len() as f64
}

/// Sample standard deviation with Bessel's correction, `s = √( Σ (xᵢ − x̄)² / (n − 1) )`
/// (two-pass, `numpy.std(x, ddof=1)`).
///
/// Degenerate input: n < 2 → NaN (one seed says nothing about spread); a constant sample → 0
/// exactly.
pub fn std_dev(sample: &[f64]) -> f64 {
    sample_variance(sample).sqrt()
}

/// `Σ (xᵢ − x̄)² / (n − 1)`, NaN for n < 2.
pub(super) fn sample_variance(sample: &[f64]) -> f64 {
    let n = sample.len();
    if n < 2 {
        return f64::NAN;
    }
    sum_sq_dev(sample) / (n - 1) as f64
}

/// `Σ (xᵢ − x̄)²`, 0 for an empty sample.
pub(super) fn sum_sq_dev(sample: &[f64]) -> f64 {
    if sample.is_empty() {
        return 0.0;
    }
    let m = mean(sample);
    sample.iter().map(|&x| (x - m) * (x - m)).sum()
}

/// Median: the middle order statistic for odd n, the average `(x₍ₙ/₂₎ + x₍ₙ/₂₊₁₎) / 2` of the
/// two middle order statistics for even n (`numpy.median`).
///
/// Degenerate input: empty → NaN; n = 1 → that value.
pub fn median(sample: &[f64]) -> f64 {
    debug_assert_finite(sample);
    let n = sample.len();
    if n == 0 {
        return f64::NAN;
    }
    let s = sorted(sample);
    if n % 2 == 1 {
        s[n / 2]
    } else {
        (s[n / 2 - 1] + s[n / 2]) / 2.0
    }
}

/// Interquartile mean, exactly as rliable (Agarwal et al. 2021) computes it, i.e.
/// `scipy.stats.trim_mean(x, 0.25)`: sort, drop `k = ⌊n/4⌋` values from each end, and take
/// the arithmetic mean of the remaining `n − 2k`.
///
/// Because `k` rounds down, nothing is trimmed for n ≤ 3 (the IQM is then the mean), and for
/// n = 4m the IQM is the mean of the middle 2m values. Ties are trimmed like any other values.
///
/// Degenerate input: empty → NaN; n = 1 → that value.
pub fn iqm(sample: &[f64]) -> f64 {
    debug_assert_finite(sample);
    let n = sample.len();
    if n == 0 {
        return f64::NAN;
    }
    let k = n / 4;
    mean(&sorted(sample)[k..n - k])
}

/// The `q`-quantile, 0 ≤ q ≤ 1, by linear interpolation between order statistics: with the
/// sorted values `x₀ ≤ … ≤ xₙ₋₁`, `h = (n − 1)·q`, `j = ⌊h⌋`, the result is
/// `xⱼ + (h − j)(xⱼ₊₁ − xⱼ)`. This is Hyndman & Fan's definition 7, numpy's default
/// `numpy.quantile(x, q, method="linear")`, and the quantile [`super::bootstrap_ci`] uses.
///
/// Degenerate input: empty → NaN; n = 1 → that value; q outside [0, 1] (or NaN) → NaN.
pub fn quantile(sample: &[f64], q: f64) -> f64 {
    debug_assert_finite(sample);
    if sample.is_empty() || !(0.0..=1.0).contains(&q) {
        return f64::NAN;
    }
    quantile_of_sorted(&sorted(sample), q)
}

/// [`quantile`] of an already sorted, non-empty slice, `q ∈ [0, 1]`.
pub(super) fn quantile_of_sorted(s: &[f64], q: f64) -> f64 {
    let h = (s.len() - 1) as f64 * q;
    let j = h.floor();
    let i = j as usize;
    if i + 1 >= s.len() {
        return s[s.len() - 1];
    }
    lerp(s[i], s[i + 1], h - j)
}

/// numpy's `_lerp`: interpolate from the nearer end so that t = 1 gives `b` exactly and the
/// result is monotone in t.
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    let d = b - a;
    if t >= 0.5 {
        b - d * (1.0 - t)
    } else {
        a + d * t
    }
}
