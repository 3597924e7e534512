//! Two-sample tests between two arms of an ablation (one value per seed in each): Welch's t
//! test and the Mann–Whitney U test, both two-sided.

use statrs::distribution::{ContinuousCDF, StudentsT};

use super::debug_assert_finite;
use super::descriptive::{mean, sample_variance};
use super::intervals::standard_normal;

/// Result of [`welch`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TTest {
    /// `(x̄_a − x̄_b) / √(s_a²/n_a + s_b²/n_b)`: positive when `a` has the larger mean.
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub df: f64,
    /// Two-sided p-value `P(|T_df| ≥ |t|)`.
    pub p: f64,
}

/// Welch's unequal-variance t-test (Welch 1947), two-sided.
///
/// With sample variances `s²` (n − 1 denominator) and `vₐ = s_a²/n_a`, `v_b = s_b²/n_b`:
/// `t = (x̄_a − x̄_b) / √(vₐ + v_b)`, Welch–Satterthwaite
/// `df = (vₐ + v_b)² / (vₐ²/(n_a − 1) + v_b²/(n_b − 1))`, and `p = 2·P(T_df > |t|)` from
/// `statrs`' Student t survival function (no Normal shortcut at large df). This is
/// `scipy.stats.ttest_ind(a, b, equal_var=False)` (df as SciPy's `result.df`). The df is
/// evaluated as `1 / (wₐ²/(n_a − 1) + w_b²/(n_b − 1))` with `w = v/(vₐ + v_b)`, the same
/// number without the underflow of squaring tiny variances.
///
/// Degenerate input, never a panic:
/// - `n_a < 2` or `n_b < 2` (a variance is undefined): `t`, `df`, `p` all NaN (as SciPy);
/// - both samples constant (`vₐ + v_b = 0`): `df` NaN (SciPy reports a placeholder 1.0); if
///   the means differ, `t = ±∞` and `p = 0` (as SciPy: two noiseless arms that differ), and
///   if they are equal, `t = p = NaN` (as SciPy);
/// - exactly one sample constant is not degenerate: `df = n − 1` of the other sample.
pub fn welch(a: &[f64], b: &[f64]) -> TTest {
    debug_assert_finite(a);
    debug_assert_finite(b);
    let (na, nb) = (a.len(), b.len());
    if na < 2 || nb < 2 {
        return TTest { t: f64::NAN, df: f64::NAN, p: f64::NAN };
    }
    let va = sample_variance(a) / na as f64;
    let vb = sample_variance(b) / nb as f64;
    let diff = mean(a) - mean(b);
    let se2 = va + vb;
    if se2 == 0.0 {
        let (t, p) = if diff == 0.0 { (f64::NAN, f64::NAN) } else { (diff / 0.0, 0.0) };
        return TTest { t, df: f64::NAN, p };
    }
    let (wa, wb) = (va / se2, vb / se2);
    let df = 1.0 / (wa * wa / (na - 1) as f64 + wb * wb / (nb - 1) as f64);
    let t = diff / se2.sqrt();
    // df ≥ min(n_a, n_b) − 1 ≥ 1 here, so the distribution always exists.
    let p = match StudentsT::new(0.0, 1.0, df) {
        Ok(dist) => 2.0 * dist.sf(t.abs()),
        Err(_) => f64::NAN,
    };
    TTest { t, df, p }
}

/// How [`mann_whitney`] obtained its p-value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MwuMethod {
    /// Exact permutation distribution of U (no ties).
    Exact,
    /// Normal approximation with tie and continuity corrections.
    Normal,
}

/// Result of [`mann_whitney`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MannWhitney {
    /// `U₁`, the statistic of sample `a`: the number of pairs `(aᵢ, b_j)` with `aᵢ > b_j`,
    /// ties counting ½ (SciPy's returned statistic). `U₁ + U₂ = n_a·n_b`.
    pub u: f64,
    /// Two-sided p-value.
    pub p: f64,
    pub method: MwuMethod,
}

/// Mann–Whitney U test (Wilcoxon rank-sum test) of `a` against `b`, two-sided; it equals
/// `scipy.stats.mannwhitneyu(a, b, alternative="two-sided")` (defaults `method="auto"`,
/// `use_continuity=True`) of SciPy 1.17.
///
/// Ranks are average ranks of the pooled sample (1-based); `U₁ = R₁ − n_a(n_a + 1)/2` with
/// `R₁` the rank sum of `a`, and the p-value is computed from `U = max(U₁, n_a·n_b − U₁)`.
///
/// Method choice, SciPy's `"auto"` rule: [`MwuMethod::Exact`] when there are **no ties** in
/// the pooled sample and `min(n_a, n_b) ≤ 8`; [`MwuMethod::Normal`] otherwise. One addition:
/// the exact count is also limited to `n_a·n_b ≤ 10⁶` (≤ 8 MB and ~4·10⁶ additions), so a
/// design with 8 seeds in one arm and more than 125 000 in the other gets the normal
/// approximation where SciPy would still count; `method` says which was used.
/// - Exact: `p = min(1, 2·P₀(U' ≥ U))`, where `P₀` is the null distribution of U (all
///   `C(n_a + n_b, n_a)` assignments of the pooled ranks to `a` equally likely). The counts
///   are the coefficients of the Gaussian binomial `∏ᵢ₌₁ᵐ (1 − q^{n+i}) / (1 − q^i)`
///   (`m = min`, `n = max` of the sizes), expanded exactly in 128-bit integers up to the
///   needed power, so the p-value is a ratio of exact integers with a single rounding.
/// - Normal: `z = (U − n_a n_b/2 − ½) / σ` with the tie-corrected
///   `σ² = n_a n_b / 12 · ((N + 1) − Σ(tⱼ³ − tⱼ) / (N(N − 1)))`, `N = n_a + n_b`, `tⱼ` the
///   sizes of the tie groups; `p = min(1, 2·(1 − Φ(z)))`. The −½ is the continuity
///   correction; since `U ≥ n_a n_b/2` it always lowers z and so raises p (at
///   `U = n_a n_b/2` the raw value exceeds 1 and is clipped).
///
/// Degenerate input, never a panic: an empty sample → `u = p = NaN` (as SciPy), `method` as
/// the rule says (`Exact`); all pooled values tied (`σ = 0`) → `u = n_a n_b/2`, `p = 1`
/// (as SciPy), `Normal`.
pub fn mann_whitney(a: &[f64], b: &[f64]) -> MannWhitney {
    debug_assert_finite(a);
    debug_assert_finite(b);
    let (na, nb) = (a.len(), b.len());
    let ranks = RankSum::of(a, b);
    let exact_wanted = !ranks.has_ties && na.min(nb) <= 8 && na * nb <= EXACT_MAX_PAIRS;
    if na == 0 || nb == 0 {
        let method = if exact_wanted { MwuMethod::Exact } else { MwuMethod::Normal };
        return MannWhitney { u: f64::NAN, p: f64::NAN, method };
    }
    let u1 = ranks.u1;
    let u = u1.max((na * nb) as f64 - u1);
    if exact_wanted {
        // Without ties U₁ is an integer (a count of pairs), so the cast is exact.
        if let Some(p) = exact_two_sided_p(u as usize, na, nb) {
            return MannWhitney { u: u1, p, method: MwuMethod::Exact };
        }
    }
    let (n1, n2, n) = (na as f64, nb as f64, (na + nb) as f64);
    let var = n1 * n2 / 12.0 * ((n + 1.0) - ranks.tie_term / (n * (n - 1.0)));
    let p = if var > 0.0 {
        let z = (u - n1 * n2 / 2.0 - 0.5) / var.sqrt();
        (2.0 * standard_normal().sf(z)).min(1.0)
    } else {
        1.0
    };
    MannWhitney { u: u1, p, method: MwuMethod::Normal }
}

/// Largest `n_a·n_b` for which [`mann_whitney`] counts the exact null distribution.
const EXACT_MAX_PAIRS: usize = 1_000_000;

/// Average ranks of the pooled sample `a ++ b`, reduced to what the U test needs.
pub(super) struct RankSum {
    /// `R₁ − n_a(n_a + 1)/2`; 0 when `a` is empty.
    pub u1: f64,
    /// Some value occurs more than once in the pooled sample.
    pub has_ties: bool,
    /// `Σ (t³ − t)` over tie groups of size t.
    pub tie_term: f64,
}

impl RankSum {
    pub(super) fn of(a: &[f64], b: &[f64]) -> RankSum {
        let mut pooled: Vec<(f64, bool)> = a.iter().map(|&x| (x, true)).chain(b.iter().map(|&x| (x, false))).collect();
        pooled.sort_by(|x, y| x.0.total_cmp(&y.0));
        let (mut rank_sum_a, mut has_ties, mut tie_term) = (0.0, false, 0.0);
        let mut start = 0;
        while start < pooled.len() {
            // The group pooled[start..end] shares one value and so 1-based ranks start+1..=end.
            let mut end = start + 1;
            while end < pooled.len() && pooled[end].0 == pooled[start].0 {
                end += 1;
            }
            let average_rank = (start + 1 + end) as f64 / 2.0;
            let in_a = pooled[start..end].iter().filter(|p| p.1).count();
            rank_sum_a += average_rank * in_a as f64;
            let t = (end - start) as f64;
            if end - start > 1 {
                has_ties = true;
                tie_term += t * t * t - t;
            }
            start = end;
        }
        let na = a.len() as f64;
        RankSum { u1: rank_sum_a - na * (na + 1.0) / 2.0, has_ties, tie_term }
    }
}

/// `min(1, 2·P₀(U' ≥ u))` under the exact null distribution of U for sample sizes `n1`, `n2`
/// (both ≥ 1), for `u ≥ n1·n2/2`; `None` if the counts would overflow `i128` (which cannot
/// happen for `min(n1, n2) ≤ 8` and `n1·n2 ≤ 10⁶`: every count and product then stays below
/// 10³⁸ < 2¹²⁷).
fn exact_two_sided_p(u: usize, n1: usize, n2: usize) -> Option<f64> {
    let (m, n) = (n1.min(n2), n1.max(n2));
    // total = C(n + m, m), built as C(n+i, i) = C(n+i−1, i−1)·(n+i)/i (each division exact).
    // Every intermediate count below is bounded in magnitude by `total`, and 2·total must fit.
    let mut total: i128 = 1;
    for i in 1..=m {
        total = total.checked_mul((n + i) as i128)? / i as i128;
    }
    total.checked_mul(2)?;
    // U ↦ mn − U is a symmetry of the null distribution, so P(U' ≥ u) = P(U' ≤ mn − u), and
    // mn − u ≤ mn/2 keeps the expansion short.
    let last = m * n - u;
    // Coefficients of q⁰..q^last of the Gaussian binomial [n+i choose i]_q, i = 0..=m; each
    // factor is a lower-triangular operation on the series, so truncating at `last` is exact.
    let mut counts = vec![0i128; last + 1];
    counts[0] = 1;
    for i in 1..=m {
        let d = n + i;
        for v in (d..=last).rev() {
            counts[v] -= counts[v - d];
        }
        for v in i..=last {
            counts[v] += counts[v - i];
        }
    }
    let tail: i128 = counts.iter().sum();
    let twice = 2 * tail;
    Some(if twice >= total { 1.0 } else { twice as f64 / total as f64 })
}

/// Fisher's exact test of two proportions, `k_a` of `n_a` against `k_b` of `n_b` (the 2 × 2
/// table of seeds that did and did not), two-sided: the probability, under the
/// hypergeometric law of the table with its margins fixed, of every table no more likely
/// than the one observed (with a relative tolerance of 1e-7 for ties, as R's
/// `fisher.test` and SciPy's `fisher_exact`). The table probabilities are computed from
/// `statrs`' log binomial coefficients.
///
/// Degenerate input, never a panic: `k > n` or an empty sample gives NaN; a table whose
/// margins admit one table only (no seed did, or every seed did) gives p = 1.
pub fn fisher_exact(k_a: usize, n_a: usize, k_b: usize, n_b: usize) -> f64 {
    if k_a > n_a || k_b > n_b || n_a == 0 || n_b == 0 {
        return f64::NAN;
    }
    let (n, k) = (n_a + n_b, k_a + k_b);
    let ln_c = |n: usize, k: usize| statrs::function::factorial::ln_binomial(n as u64, k as u64);
    // P(X = x) for X the successes of sample a: C(n_a, x) C(n_b, k − x) / C(n, k).
    let ln_p = |x: usize| ln_c(n_a, x) + ln_c(n_b, k - x) - ln_c(n, k);
    let (lo, hi) = (k.saturating_sub(n_b), k.min(n_a));
    let observed = ln_p(k_a);
    let p: f64 = (lo..=hi).map(ln_p).filter(|&l| l <= observed + 1e-7_f64.ln_1p()).map(f64::exp).sum();
    p.min(1.0)
}

#[cfg(test)]
mod unit {
    use super::exact_two_sided_p;

    /// The counts of the exact null distribution of U for sizes 3 and 4 (all C(7,3) = 35
    /// assignments) by brute-force enumeration, against the Gaussian-binomial expansion.
    #[test]
    fn exact_distribution_matches_enumeration() {
        let (m, n) = (3usize, 4usize);
        let mut counts = vec![0u32; m * n + 1];
        for mask in 0u32..(1 << (m + n)) {
            if mask.count_ones() as usize != m {
                continue;
            }
            // positions (0-based) of sample-a members in the pooled order; U = Σ pos − m(m−1)/2
            let u: usize = (0..m + n).filter(|&i| mask & (1 << i) != 0).sum::<usize>() - m * (m - 1) / 2;
            counts[u] += 1;
        }
        for u in (m * n).div_ceil(2)..=m * n {
            let tail: u32 = counts[u..].iter().sum();
            let expected = (2.0 * f64::from(tail) / 35.0).min(1.0);
            assert_eq!(exact_two_sided_p(u, m, n), Some(expected), "u = {u}");
        }
    }
}
