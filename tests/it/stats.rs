//! Known-answer and property tests of `cqlarm::stats` (SPEC §7).
//!
//! Reference numbers come from `experiments/stats_reference/reference.py` (Python 3.11.7,
//! numpy 2.4.6, SciPy 1.17.1, statsmodels 0.15.0); each test cites the call that produced
//! them. Tolerances are relative unless said otherwise: 1e-12 to 1e-15 where both sides do the
//! same arithmetic up to summation order or evaluate a special function to full precision
//! (the t survival function via statrs' incomplete beta, the normal quantile), 1e-9 for the
//! normal-approximation Mann–Whitney p-values: statrs 0.19's erfc is accurate only to ~1e-10
//! relative for arguments above 0.5 (measured against mpmath: up to 9e-11).

use cqlarm::stats::{
    bootstrap_ci, fisher_exact, hedges_g, holm, iqm, mann_whitney, mean, median, quantile, rank_biserial, std_dev, welch, wilson, Interval,
    MwuMethod,
};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// `|actual − expected| ≤ tol·|expected|` (absolute `tol` when `expected` is 0).
#[track_caller]
fn assert_rel(actual: f64, expected: f64, tol: f64) {
    let scale = if expected == 0.0 { 1.0 } else { expected.abs() };
    assert!((actual - expected).abs() <= tol * scale, "actual {actual:e} vs expected {expected:e} (rel tol {tol:e})");
}

#[track_caller]
fn assert_interval(actual: Interval, lo: f64, hi: f64, tol: f64) {
    assert_rel(actual.lo, lo, tol);
    assert_rel(actual.hi, hi, tol);
}

const ODD: [f64; 7] = [3.1, -0.4, 2.7, 8.9, 1.5, 0.0, 4.2];
const EVEN: [f64; 10] = [0.12, 0.95, 0.33, 0.71, 0.5, 0.88, 0.05, 0.64, 0.27, 0.99];

// ---------------------------------------------------------------------------------------
// mean, median, IQM, std_dev, quantile

/// n = 7: the median is the 4th order statistic and the IQM drops ⌊7/4⌋ = 1 value each end.
#[test]
fn descriptive_match_numpy_and_scipy_for_odd_n() {
    // np.mean(ODD), np.median(ODD), scipy.stats.trim_mean(ODD, 0.25), np.std(ODD, ddof=1)
    //   -> 2.857142857142857, 2.7, 2.3, 3.136270153572628
    assert_rel(mean(&ODD), 2.857142857142857, 1e-14);
    assert_eq!(median(&ODD), 2.7);
    assert_rel(iqm(&ODD), 2.3, 1e-14);
    assert_rel(std_dev(&ODD), 3.136270153572628, 1e-14);
}

/// n = 10: the median averages the 5th and 6th order statistics; the IQM drops 2 each end.
#[test]
fn descriptive_match_numpy_and_scipy_for_even_n() {
    // np.mean(EVEN), np.median(EVEN), scipy.stats.trim_mean(EVEN, 0.25), np.std(EVEN, ddof=1)
    //   -> 0.5439999999999999, 0.5700000000000001, 0.555, 0.3431941465442297
    assert_rel(mean(&EVEN), 0.5439999999999999, 1e-14);
    assert_rel(median(&EVEN), 0.5700000000000001, 1e-15);
    assert_rel(iqm(&EVEN), 0.555, 1e-14);
    assert_rel(std_dev(&EVEN), 0.3431941465442297, 1e-14);
}

/// The trimming count is ⌊n/4⌋ per end: none for n = 3, one for n = 4 and n = 5, so an
/// outlier counts in the n = 3 IQM and is trimmed from the others.
#[test]
fn iqm_trims_floor_of_a_quarter_from_each_end() {
    // scipy.stats.trim_mean([1, 2, 3], 0.25) -> 2.0
    assert_eq!(iqm(&[1.0, 2.0, 3.0]), 2.0);
    // scipy.stats.trim_mean([1, 2, 3, 100], 0.25) -> 2.5
    assert_eq!(iqm(&[1.0, 2.0, 3.0, 100.0]), 2.5);
    // scipy.stats.trim_mean([5, 1, 2, 3, 100], 0.25) -> 3.3333333333333335
    assert_rel(iqm(&[5.0, 1.0, 2.0, 3.0, 100.0]), 3.3333333333333335, 1e-15);
    // a 3-value sample with an outlier: no trimming, so the IQM is the mean
    assert_eq!(iqm(&[1.0, 2.0, 300.0]), mean(&[1.0, 2.0, 300.0]));
}

/// `quantile` is numpy's default (method="linear", Hyndman–Fan 7), the definition the
/// bootstrap uses for its interval ends.
#[test]
fn quantile_matches_numpy_linear_method() {
    let qs = [0.0, 0.025, 0.25, 0.5, 0.9, 0.975, 1.0];
    // np.quantile(ODD, [0, .025, .25, .5, .9, .975, 1])
    let odd = [-0.4, -0.34, 0.75, 2.7, 6.080000000000002, 8.194999999999999, 8.9];
    // np.quantile(EVEN, [0, .025, .25, .5, .9, .975, 1])
    let even = [0.05, 0.06575, 0.28500000000000003, 0.5700000000000001, 0.954, 0.981, 0.99];
    for (i, &q) in qs.iter().enumerate() {
        assert_rel(quantile(&ODD, q), odd[i], 1e-15);
        assert_rel(quantile(&EVEN, q), even[i], 1e-15);
    }
}

/// Empty → NaN; n = 1 → the value (std: NaN); a constant sample has mean equal to the
/// constant and standard deviation exactly 0 (0.1 is not a dyadic rational, so a naive
/// Σx/n mean would leave a rounding residue); q outside [0, 1] → NaN.
#[test]
fn descriptive_degenerate_inputs_give_documented_values() {
    for f in [mean, median, iqm, std_dev] {
        assert!(f(&[]).is_nan());
    }
    assert!(quantile(&[], 0.5).is_nan());
    for f in [mean, median, iqm] {
        assert_eq!(f(&[0.25]), 0.25);
    }
    assert_eq!(quantile(&[0.25], 0.9), 0.25);
    assert!(std_dev(&[0.25]).is_nan());
    let constant = [0.1; 7];
    assert_eq!(mean(&constant), 0.1);
    assert_eq!(std_dev(&constant), 0.0);
    assert_eq!(median(&constant), 0.1);
    assert_eq!(iqm(&constant), 0.1);
    assert!(quantile(&ODD, 1.5).is_nan());
    assert!(quantile(&ODD, -0.1).is_nan());
}

// ---------------------------------------------------------------------------------------
// Wilson

#[test]
fn wilson_matches_statsmodels_proportion_confint() {
    // statsmodels 0.15.0: proportion_confint(k, n, alpha, method="wilson") -> (lo, hi)
    let cases: [(usize, usize, f64, f64, f64); 7] = [
        (0, 10, 0.05, 0.0, 0.27753279986288926),
        (3, 10, 0.05, 0.10779126740630104, 0.6032218525388546),
        (10, 10, 0.05, 0.7224672001371106, 1.0),
        (1, 32, 0.05, 0.005537860164003122, 0.1574426382001256),
        (17, 32, 0.05, 0.3644951711897464, 0.6913061289193116),
        (32, 32, 0.05, 0.8928208017449293, 1.0),
        (5, 7, 0.10, 0.40866754551119744, 0.900434156437713),
    ];
    for (k, n, alpha, lo, hi) in cases {
        let ci = wilson(k, n, 1.0 - alpha);
        assert_interval(ci, lo, hi, 1e-13);
        assert_eq!(ci.level, 1.0 - alpha);
    }
    // The endpoints at k = 0 and k = n are exact, not merely close.
    assert_eq!(wilson(0, 10, 0.95).lo, 0.0);
    assert_eq!(wilson(32, 32, 0.95).hi, 1.0);
}

/// n = 0 → [0, 1]; k > n and a level outside (0, 1) → NaN ends, no panic.
#[test]
fn wilson_degenerate_inputs_give_documented_values() {
    let none = wilson(0, 0, 0.95);
    assert_eq!((none.lo, none.hi), (0.0, 1.0));
    let bad = wilson(5, 4, 0.95);
    assert!(bad.lo.is_nan() && bad.hi.is_nan());
    for level in [0.0, 1.0, 1.5, f64::NAN] {
        let ci = wilson(3, 10, level);
        assert!(ci.lo.is_nan() && ci.hi.is_nan(), "level {level}");
    }
}

// ---------------------------------------------------------------------------------------
// Welch

const WA: [f64; 8] = [0.82, 0.91, 0.77, 0.95, 0.88, 0.69, 0.93, 0.85];
const WB: [f64; 13] = [0.61, 0.95, 0.42, 0.88, 0.73, 0.30, 0.99, 0.55, 0.67, 0.81, 0.49, 0.90, 0.58];

/// Unequal sizes (8 vs 13, 5 vs 11) and variances; p moderate (0.024) and small (7e-5).
#[test]
fn welch_matches_scipy_ttest_ind_unequal_var() {
    // scipy 1.17.1: r = scipy.stats.ttest_ind(WA, WB, equal_var=False); r.statistic, r.df, r.pvalue
    //   -> 2.4803201241691983, 17.194663931380344, 0.02375669764044326
    let r = welch(&WA, &WB);
    assert_rel(r.t, 2.4803201241691983, 1e-12);
    assert_rel(r.df, 17.194663931380344, 1e-12);
    assert_rel(r.p, 0.02375669764044326, 1e-12);

    let wc = [10.2, 11.9, 10.8, 12.4, 11.1];
    let wd = [7.1, 6.4, 8.0, 7.7, 6.9, 7.3, 6.1, 7.9, 6.6, 7.5, 8.2];
    // scipy.stats.ttest_ind([10.2, 11.9, 10.8, 12.4, 11.1], [7.1, 6.4, 8.0, 7.7, 6.9, 7.3, 6.1, 7.9, 6.6, 7.5, 8.2], equal_var=False)
    //   -> t=9.09598124595252, df=6.375883063091445, p=6.973254856690858e-05
    let r = welch(&wc, &wd);
    assert_rel(r.t, 9.09598124595252, 1e-12);
    assert_rel(r.df, 6.375883063091445, 1e-12);
    assert_rel(r.p, 6.973254856690858e-05, 1e-12);
}

/// A constant sample is not degenerate when the other varies: df is the other's n − 1.
#[test]
fn welch_with_one_constant_sample_matches_scipy() {
    // scipy.stats.ttest_ind([1, 1, 1, 1], WB, equal_var=False)
    //   -> t=5.305356276234029, df=12.0, p=0.0001867025222878875
    let r = welch(&[1.0; 4], &WB);
    assert_rel(r.t, 5.305356276234029, 1e-12);
    assert_eq!(r.df, 12.0);
    assert_rel(r.p, 0.0001867025222878875, 1e-12);
}

/// Swapping the samples negates t and leaves df and p unchanged.
#[test]
fn welch_is_antisymmetric_in_its_samples() {
    let (ab, ba) = (welch(&WA, &WB), welch(&WB, &WA));
    assert_eq!(ab.t, -ba.t);
    assert_eq!(ab.df, ba.df);
    assert_eq!(ab.p, ba.p);
}

/// n < 2 → all NaN; two constant samples → t = ±∞ and p = 0 if the means differ, t = p = NaN
/// if they agree, df NaN (SciPy: `ttest_ind([1,1,1], [2,2,2], equal_var=False)` -> t=-inf,
/// p=0.0; `ttest_ind([1,1,1], [1,1,1], ...)` -> nan, nan).
#[test]
fn welch_degenerate_inputs_give_documented_values() {
    for (a, b) in [(&[][..], &WB[..]), (&[0.5][..], &WB[..]), (&WA[..], &[0.5][..])] {
        let r = welch(a, b);
        assert!(r.t.is_nan() && r.df.is_nan() && r.p.is_nan());
    }
    let r = welch(&[1.0; 3], &[2.0; 3]);
    assert_eq!((r.t, r.p), (f64::NEG_INFINITY, 0.0));
    assert!(r.df.is_nan());
    let r = welch(&[1.0; 3], &[1.0; 3]);
    assert!(r.t.is_nan() && r.df.is_nan() && r.p.is_nan());
}

// ---------------------------------------------------------------------------------------
// Mann–Whitney

/// Exact method (no ties, min(n) ≤ 8), two-sided, against SciPy 1.17.1
/// `scipy.stats.mannwhitneyu(a, b, alternative="two-sided")` (method="auto" → exact).
#[test]
fn mann_whitney_exact_matches_scipy_small_and_large_p() {
    // mannwhitneyu([1.2, 3.4, 0.5, 2.2, 5.1], [4.4, 6.3, 7.0, 5.5, 8.1, 6.9]) -> U1=1.0, p=0.008658008658008658 (= 4/462)
    let r = mann_whitney(&[1.2, 3.4, 0.5, 2.2, 5.1], &[4.4, 6.3, 7.0, 5.5, 8.1, 6.9]);
    assert_eq!(r.method, MwuMethod::Exact);
    assert_eq!(r.u, 1.0);
    assert_rel(r.p, 0.008658008658008658, 1e-13);
    // mannwhitneyu([0.31, 0.77, 0.12, 0.58, 0.93, 0.45], [0.64, 0.22, 0.81, 0.39, 0.05, 0.70, 0.51]) -> U1=23.0, p=0.8356643356643356
    let r = mann_whitney(&[0.31, 0.77, 0.12, 0.58, 0.93, 0.45], &[0.64, 0.22, 0.81, 0.39, 0.05, 0.70, 0.51]);
    assert_eq!(r.method, MwuMethod::Exact);
    assert_eq!(r.u, 23.0);
    assert_rel(r.p, 0.8356643356643356, 1e-13);
}

/// The exact rule is min(n_a, n_b) ≤ 8, not both: 8 against 20 is still exact, and an
/// extreme split gives the smallest possible p, 2/C(28, 8).
#[test]
fn mann_whitney_exact_matches_scipy_for_unbalanced_sizes() {
    let me = [2.5, 9.75, 4.0, 7.25, 11.5, 0.75, 6.0, 3.25];
    let mf = [1.0, 1.5, 2.0, 3.0, 3.5, 4.5, 5.0, 5.5, 6.5, 7.0, 8.0, 8.5, 9.0, 10.0, 10.5, 11.0, 12.0, 12.5, 13.0, 14.0];
    // mannwhitneyu(ME, MF) with the arrays above -> U1=59.0, p=0.30393246045419964 (asymptotic would be 0.2972)
    let r = mann_whitney(&me, &mf);
    assert_eq!(r.method, MwuMethod::Exact);
    assert_eq!(r.u, 59.0);
    assert_rel(r.p, 0.30393246045419964, 1e-13);
    // mannwhitneyu(range(8), range(8, 28)) -> U1=0.0, p = 2/math.comb(28, 8) = 6.434834472150876e-07
    let low: Vec<f64> = (0..8).map(f64::from).collect();
    let high: Vec<f64> = (8..28).map(f64::from).collect();
    let r = mann_whitney(&low, &high);
    assert_eq!((r.u, r.method), (0.0, MwuMethod::Exact));
    assert_rel(r.p, 2.0 / 3_108_105.0, 1e-15);
    // and the mirror image: U1 = n_a·n_b, same p
    let r = mann_whitney(&high, &low);
    assert_eq!(r.u, 160.0);
    assert_rel(r.p, 2.0 / 3_108_105.0, 1e-15);
}

/// The exact count stops at n_a·n_b = 10⁶ (documented addition to SciPy's rule). At the limit,
/// one value against 10⁶ is still exact, and for n_a = 1 the null U is uniform on 0..=n_b,
/// so `p = 2·(n_b − U + 1)/(n_b + 1)` for `U = max(U₁, U₂)` (closed form, no SciPy needed);
/// one more value switches to the normal approximation.
#[test]
fn mann_whitney_exact_count_is_limited_to_a_million_pairs() {
    let b: Vec<f64> = (1..=1_000_000).map(f64::from).collect();
    let r = mann_whitney(&[250_000.5], &b);
    assert_eq!((r.u, r.method), (250_000.0, MwuMethod::Exact));
    assert_rel(r.p, 2.0 * 250_001.0 / 1_000_001.0, 1e-15);
    let b: Vec<f64> = (1..=1_000_001).map(f64::from).collect();
    assert_eq!(mann_whitney(&[250_000.5], &b).method, MwuMethod::Normal);
}

/// Ties force the normal approximation (tie-corrected variance, continuity correction), even
/// for small samples; SciPy `method="auto"` does the same.
#[test]
fn mann_whitney_normal_matches_scipy_with_ties() {
    let mg = [0.9, 1.0, 1.0, 0.8, 1.0, 0.7, 1.0, 0.9, 1.0, 0.6];
    let mh = [0.5, 0.7, 0.6, 0.9, 0.4, 0.7, 0.8, 0.5, 1.0, 0.6, 0.3, 0.7];
    // mannwhitneyu(MG, MH, alternative="two-sided") -> U1=100.5, p=0.00737417821660708
    let r = mann_whitney(&mg, &mh);
    assert_eq!(r.method, MwuMethod::Normal);
    assert_eq!(r.u, 100.5);
    assert_rel(r.p, 0.00737417821660708, 1e-9);
    // mannwhitneyu([3, 1, 2, 2, 5], [4, 6, 5, 7, 6, 8]) -> U1=1.5, p=0.01685688277987659
    //   (method="exact" would give 0.017316017316017316)
    let r = mann_whitney(&[3.0, 1.0, 2.0, 2.0, 5.0], &[4.0, 6.0, 5.0, 7.0, 6.0, 8.0]);
    assert_eq!(r.method, MwuMethod::Normal);
    assert_eq!(r.u, 1.5);
    assert_rel(r.p, 0.01685688277987659, 1e-9);
}

/// Both samples larger than 8 and no ties → normal approximation (continuity-corrected).
#[test]
fn mann_whitney_normal_matches_scipy_for_large_samples_without_ties() {
    // numpy default_rng(20240517): normal(0, 1, 30) and normal(0.6, 1, 25), rounded to 6 digits
    let mk = [
        -1.109781, -1.128522, -0.604639, 0.312302, -1.708182, -0.200626, 0.93237, 0.726718, -1.374696, 0.730411, 0.039839, 1.030725,
        -0.158496, 0.696276, -0.537024, 0.230443, 1.059772, 0.200922, 0.713522, 0.059116, 0.003506, 1.754398, 0.644338, 0.720433, 1.20868,
        -1.513604, 0.625702, 1.569635, 0.085067, -1.182533,
    ];
    let ml = [
        0.384979, 1.276513, -0.386972, 2.357901, 0.243706, -1.107226, -0.433886, 0.026167, 0.371311, -0.073534, 0.090982, 1.335869,
        -1.004777, -0.129672, 1.490618, 2.133781, 1.219161, 1.090366, 0.369507, -0.183567, -0.08784, 0.28879, 0.677516, 0.460644,
        -0.561335,
    ];
    // mannwhitneyu(MK, ML, alternative="two-sided") -> U1=333.0, p=0.48300473986525083
    let r = mann_whitney(&mk, &ml);
    assert_eq!(r.method, MwuMethod::Normal);
    assert_eq!(r.u, 333.0);
    assert_rel(r.p, 0.48300473986525083, 1e-9);
}

/// Swapping the samples gives U₁' = n_a·n_b − U₁ and the same two-sided p.
#[test]
fn mann_whitney_swap_gives_complementary_u_and_equal_p() {
    let a = [0.9, 1.0, 1.0, 0.8, 1.0, 0.7, 1.0, 0.9, 1.0, 0.6];
    let b = [0.5, 0.7, 0.6, 0.9, 0.4, 0.7, 0.8, 0.5, 1.0, 0.6, 0.3, 0.7];
    let (ab, ba) = (mann_whitney(&a, &b), mann_whitney(&b, &a));
    assert_eq!(ab.u + ba.u, 120.0);
    assert_eq!(ab.p, ba.p);
}

/// U = n_a·n_b/2 gives p = 1 (clipped, exact); all values tied gives p = 1 (normal, σ = 0);
/// an empty sample gives NaN (as SciPy: mannwhitneyu([], [1, 2]) -> nan, nan).
#[test]
fn mann_whitney_degenerate_inputs_give_documented_values() {
    // mannwhitneyu([1, 2, 3], [1.5, 2.5]) -> U1=3.0, p=1.0
    let r = mann_whitney(&[1.0, 2.0, 3.0], &[1.5, 2.5]);
    assert_eq!((r.u, r.p, r.method), (3.0, 1.0, MwuMethod::Exact));
    // mannwhitneyu([0.5]*5, [0.5]*4) -> U1=10.0, p=1.0
    let r = mann_whitney(&[0.5; 5], &[0.5; 4]);
    assert_eq!((r.u, r.p, r.method), (10.0, 1.0, MwuMethod::Normal));
    for (a, b) in [(&[][..], &[1.0, 2.0][..]), (&[1.0, 2.0][..], &[][..]), (&[][..], &[][..])] {
        let r = mann_whitney(a, b);
        assert!(r.u.is_nan() && r.p.is_nan());
    }
    // n = 1 each: U ∈ {0, 1}, and p = 1 either way (2·P(U ≥ 1) = 1)
    let r = mann_whitney(&[1.0], &[2.0]);
    assert_eq!((r.u, r.p), (0.0, 1.0));
}

// ---------------------------------------------------------------------------------------
// effect sizes

/// a = [2, 4, 6] (mean 4, SS 8), b = [1, 2, 3, 4, 5] (mean 3, SS 10): s_p = √(18/6) = √3,
/// d = 1/√3, J = 1 − 3/(4·8 − 9) = 20/23, so g = 20/(23√3) = 0.5020437123388051.
/// U₁ = 1.5 + 3.5 + 5 = 10 (SciPy: mannwhitneyu([2,4,6], [1,2,3,4,5]).statistic -> 10.0), so
/// r = 2·10/15 − 1 = 1/3.
#[test]
fn hedges_g_and_rank_biserial_match_hand_example() {
    let (a, b) = ([2.0, 4.0, 6.0], [1.0, 2.0, 3.0, 4.0, 5.0]);
    assert_rel(hedges_g(&a, &b), 20.0 / (23.0 * 3.0_f64.sqrt()), 1e-14);
    assert_rel(rank_biserial(&a, &b), 1.0 / 3.0, 1e-15);
    assert_eq!(mann_whitney(&a, &b).u, 10.0);
}

/// Sign conventions (positive when `a` is larger; swapping negates) and the degenerate
/// cases: complete separation gives r = ±1, all tied r = 0, constant samples g = ±∞ or NaN,
/// an empty sample or n_a + n_b ≤ 3 gives NaN.
#[test]
fn effect_sizes_have_documented_signs_and_degenerate_values() {
    assert_eq!(hedges_g(&WA, &WB), -hedges_g(&WB, &WA));
    assert!(hedges_g(&WA, &WB) > 0.0);
    assert_eq!(rank_biserial(&WA, &WB), -rank_biserial(&WB, &WA));
    assert!(rank_biserial(&WA, &WB) > 0.0);
    assert_eq!(rank_biserial(&[5.0, 6.0], &[1.0, 2.0, 3.0]), 1.0);
    assert_eq!(rank_biserial(&[1.0, 2.0, 3.0], &[5.0, 6.0]), -1.0);
    assert_eq!(rank_biserial(&[0.5; 4], &[0.5; 3]), 0.0);
    assert!(rank_biserial(&[], &WB).is_nan());
    assert_eq!(hedges_g(&[1.0; 3], &[0.0; 3]), f64::INFINITY);
    assert!(hedges_g(&[1.0; 3], &[1.0; 3]).is_nan());
    assert!(hedges_g(&[], &WB).is_nan());
    assert!(hedges_g(&[1.0], &[2.0, 3.0]).is_nan());
    assert!(hedges_g(&[1.0], &[2.0, 3.0, 5.0]).is_finite());
}

// ---------------------------------------------------------------------------------------
// Holm

/// Against statsmodels 0.15.0 `multipletests(p, method="holm")[1]`: the running maximum
/// lifts 0.04·2 = 0.08 to 0.09, products above 1 are capped, NaN stays NaN but still counts
/// as a hypothesis, and tied raw p-values get equal adjusted values.
#[test]
fn holm_matches_statsmodels_multipletests() {
    // multipletests([0.01, 0.04, 0.03, 0.005, 0.20], method="holm")[1] -> [0.04, 0.09, 0.09, 0.025, 0.2]
    let adj = holm(&[0.01, 0.04, 0.03, 0.005, 0.20]);
    for (x, e) in adj.iter().zip([0.04, 0.09, 0.09, 0.025, 0.2]) {
        assert_rel(*x, e, 1e-15);
    }
    // multipletests([0.3, 0.5, 0.6], method="holm")[1] -> [0.8999999999999999, 1.0, 1.0]
    assert_eq!(holm(&[0.3, 0.5, 0.6]), vec![0.8999999999999999, 1.0, 1.0]);
    // multipletests([0.01, nan, 0.04, 0.03], method="holm")[1] -> [0.04, nan, 0.09, 0.09]
    let adj = holm(&[0.01, f64::NAN, 0.04, 0.03]);
    assert!(adj[1].is_nan());
    for (x, e) in [adj[0], adj[2], adj[3]].iter().zip([0.04, 0.09, 0.09]) {
        assert_rel(*x, e, 1e-15);
    }
    // a NaN with the sign bit set (what x86 produces for 0/0) is handled the same way
    let adj = holm(&[0.01, -f64::NAN, 0.04, 0.03]);
    assert!(adj[1].is_nan());
    assert_rel(adj[0], 0.04, 1e-15);
    // multipletests([0.02, 0.02, 0.5], method="holm")[1] -> [0.06, 0.06, 0.5]
    let adj = holm(&[0.02, 0.02, 0.5]);
    assert_eq!(adj[0], adj[1]);
    assert_rel(adj[0], 0.06, 1e-15);
    assert_eq!(adj[2], 0.5);
}

/// Adjusted p-values are never below the raw ones, never above 1, and ordered like the raw
/// ones; empty input gives empty output.
#[test]
fn holm_is_monotone_bounded_and_total() {
    assert!(holm(&[]).is_empty());
    assert_eq!(holm(&[0.03]), vec![0.03]);
    let p = [0.2, 0.001, 0.04, 0.9, 0.011, 0.04, 0.5, 0.0];
    let adj = holm(&p);
    for i in 0..p.len() {
        assert!(adj[i] >= p[i] && adj[i] <= 1.0);
        for j in 0..p.len() {
            if p[i] <= p[j] {
                assert!(adj[i] <= adj[j], "{i} {j}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// bootstrap

const BOOT: [f64; 15] = [0.62, 0.71, 0.55, 0.93, 0.48, 0.80, 0.67, 0.74, 0.59, 0.88, 0.51, 0.77, 0.69, 0.95, 0.40];

/// Same inputs and seed → the same interval bit for bit; another seed → another interval.
#[test]
fn bootstrap_is_deterministic_per_seed_and_seed_sensitive() {
    let a = bootstrap_ci(&BOOT, mean, 1000, 0.95, 11);
    let b = bootstrap_ci(&BOOT, mean, 1000, 0.95, 11);
    assert_eq!((a.lo.to_bits(), a.hi.to_bits()), (b.lo.to_bits(), b.hi.to_bits()));
    assert_eq!(a.level, 0.95);
    let c = bootstrap_ci(&BOOT, mean, 1000, 0.95, 12);
    assert!(c.lo != a.lo || c.hi != a.hi);
    assert!(a.lo < mean(&BOOT) && mean(&BOOT) < a.hi);
}

/// The interval equals an independent Python re-implementation of the documented algorithm
/// (SplitMix64-seeded Xoshiro256++, Lemire indices, numpy linear quantile), so the stream is
/// what the doc comment says and any change to it — which would change every published
/// interval — fails here.
#[test]
fn bootstrap_matches_independent_reimplementation_of_documented_stream() {
    // reference.py: Xoshiro256PlusPlus(42).next_u64() x3 -> 0xd0764d4f4476689f, 0x519e4174576f3791, 0xfbe07cfb0c24ed8c
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    assert_eq!([rng.next_u64(), rng.next_u64(), rng.next_u64()], [0xd0764d4f4476689f, 0x519e4174576f3791, 0xfbe07cfb0c24ed8c]);
    // reference.py: bootstrap_ci(BOOT, np.median, 2000, 0.95, seed=7) -> 0.55, 0.77
    let ci = bootstrap_ci(&BOOT, median, 2000, 0.95, 7);
    assert_eq!((ci.lo, ci.hi), (0.55, 0.77));
    // reference.py: bootstrap_ci(BOOT, np.mean, 999, 0.90, seed=7) -> 0.6159999999999999, 0.7560666666666666
    // (numpy's pairwise sum and this module's shifted sum differ in the last bits of a mean)
    assert_interval(bootstrap_ci(&BOOT, mean, 999, 0.90, 7), 0.6159999999999999, 0.7560666666666666, 1e-13);
}

/// Empty sample, zero resamples, a level outside (0, 1), or a NaN statistic → NaN ends;
/// n = 1 and a constant sample → the point interval [s, s].
#[test]
fn bootstrap_degenerate_inputs_give_documented_values() {
    let undefined = |ci: Interval| ci.lo.is_nan() && ci.hi.is_nan();
    assert!(undefined(bootstrap_ci(&[], mean, 100, 0.95, 1)));
    assert!(undefined(bootstrap_ci(&BOOT, mean, 0, 0.95, 1)));
    for level in [0.0, 1.0, -0.5, f64::NAN] {
        assert!(undefined(bootstrap_ci(&BOOT, mean, 100, level, 1)));
    }
    assert!(undefined(bootstrap_ci(&BOOT, |_| f64::NAN, 100, 0.95, 1)));
    let one = bootstrap_ci(&[0.3], mean, 100, 0.95, 1);
    assert_eq!((one.lo, one.hi), (0.3, 0.3));
    let constant = bootstrap_ci(&[0.1; 9], iqm, 100, 0.95, 1);
    assert_eq!((constant.lo, constant.hi), (0.1, 0.1));
    assert!(constant.contains(0.1) && !constant.contains(0.2));
}

/// A sample of n standard normals by Box–Muller, the uniforms in (0, 1) from the top 53 bits.
fn normal_sample(rng: &mut Xoshiro256PlusPlus, n: usize, mu: f64, sigma: f64) -> Vec<f64> {
    (0..n)
        .map(|_| {
            let u1 = ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
            let u2 = ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
            mu + sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        })
        .collect()
}

/// Fractions of repetitions with `true_mean` inside / below / above the 95 % interval.
fn coverage(samples: impl Iterator<Item = Vec<f64>>, true_mean: f64) -> (f64, f64, f64) {
    let (mut inside, mut lo_above, mut hi_below, mut reps) = (0, 0, 0, 0);
    for (rep, x) in samples.enumerate() {
        let ci = bootstrap_ci(&x, mean, 2000, 0.95, 1_000 + rep as u64);
        if ci.contains(true_mean) {
            inside += 1;
        } else if true_mean < ci.lo {
            lo_above += 1;
        } else {
            hi_below += 1;
        }
        reps += 1;
    }
    let r = reps as f64;
    (inside as f64 / r, lo_above as f64 / r, hi_below as f64 / r)
}

/// Coverage of the 95 % percentile bootstrap interval of the mean, n = 30 normal values
/// (μ = 0.7, σ = 0.2), 1000 independent samples × 2000 resamples, fixed seeds.
///
/// Property: the coverage lies in [0.91, 0.96]. The percentile bootstrap under-covers
/// slightly at small n, since it uses the plug-in σ̂ (divisor n) and normal rather than t
/// quantiles: theory gives ≈ P(|T₂₉| < 1.96·√(29/30)) ≈ 0.936, a numpy simulation with 4000
/// repetitions gave 0.933. With 1000 repetitions the binomial SE is ≈ 0.008, so the band is
/// about ±3 SE; an interval of the wrong level (90 % covers ≈ 0.88) or of the wrong scale
/// (e.g. σ instead of σ/√n, ≈ 1.0) fails it. Runs in well under a second in release mode.
#[test]
fn bootstrap_percentile_interval_covers_normal_mean_near_nominal() {
    let mut data_rng = Xoshiro256PlusPlus::seed_from_u64(20_240_517);
    let samples = (0..1000).map(|_| normal_sample(&mut data_rng, 30, 0.7, 0.2));
    let (inside, below, above) = coverage(samples, 0.7);
    assert!((0.91..=0.96).contains(&inside), "coverage {inside} (misses: lo above μ {below}, hi below μ {above})");
}

/// Coverage of the same interval for a right-skewed distribution, n = 30 exponential values
/// with mean 1, 1000 samples × 2000 resamples, fixed seeds.
///
/// Property: coverage in [0.88, 0.95] (numpy simulation with 4000 repetitions: 0.919), and the
/// misses are lopsided — the interval falls short of μ (hi < μ) more than twice as often
/// as it overshoots (lo > μ; simulation: 0.066 vs 0.015) — because the percentile interval
/// inherits the right skew of the sample mean without correcting for it (BCa would).
#[test]
fn bootstrap_percentile_interval_under_covers_skewed_mean_on_the_short_side() {
    let mut data_rng = Xoshiro256PlusPlus::seed_from_u64(7_777);
    let samples = (0..1000).map(|_| {
        (0..30)
            .map(|_| {
                let u = ((data_rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
                -u.ln()
            })
            .collect::<Vec<f64>>()
    });
    let (inside, lo_above, hi_below) = coverage(samples, 1.0);
    assert!((0.88..=0.95).contains(&inside), "coverage {inside}");
    assert!(hi_below > 2.0 * lo_above, "misses: hi below μ {hi_below}, lo above μ {lo_above}");
}

/// Fisher's exact test, two-sided, against R's `fisher.test` on two textbook tables (the
/// tea-tasting 3/4 vs 1/4: 0.4857; 1/10 vs 11/14: 0.002759) and exact sums of the
/// hypergeometric law in integers (Python's `math.comb`) for tables of seeds: 6/16 vs 32/32
/// and 3/8 vs 8/8. Symmetric in the two samples and in success/failure; degenerate tables.
#[test]
fn fishers_exact_test_matches_the_hypergeometric_sum() {
    assert_rel(fisher_exact(3, 4, 1, 4), 0.485_714_285_714_285_7, 1e-12);
    assert_rel(fisher_exact(1, 10, 11, 14), 0.002_759_456_185_220_083, 1e-10);
    assert_rel(fisher_exact(6, 16, 32, 32), 1.224_330_811_386_766_2e-6, 1e-9);
    assert_rel(fisher_exact(3, 8, 8, 8), 0.025_641_025_641_025_64, 1e-10);
    assert_rel(fisher_exact(32, 32, 6, 16), fisher_exact(6, 16, 32, 32), 1e-12);
    assert_rel(fisher_exact(10, 16, 0, 32), fisher_exact(6, 16, 32, 32), 1e-12);
    assert_eq!(fisher_exact(0, 5, 0, 7), 1.0);
    assert_eq!(fisher_exact(5, 5, 7, 7), 1.0);
    assert!(fisher_exact(4, 3, 1, 2).is_nan() && fisher_exact(0, 0, 1, 2).is_nan());
}

/// The suite aggregates against rliable 1.2.0 (`experiments/stats_reference/aggregate.py`,
/// its output committed as `aggregate.json`): on a 16-run and a 12-run learner over 12 tasks
/// (success rates k/500, with ties, one task equal across learners and one at 1.0 on every
/// run), the IQM of each, the probability of improvement both ways (summing to 1), and the
/// 95 % stratified bootstrap intervals of the IQM and of the probability of improvement,
/// computed from the same 100 resamples that rliable drew (its draws written out by the
/// script, which checks that they give rliable's intervals): |Δ| ≤ 1e-12 everywhere. Our own
/// draws (Xoshiro, seeded) give a different, reproducible interval that contains the point.
#[test]
fn suite_aggregates_equal_rliables_on_its_own_draws() {
    use cqlarm::stats::aggregate::{aggregate_iqm, probability_of_improvement, stratified_bootstrap_ci, stratified_ci_of_draws};
    use ndarray::Array2;
    let r: serde_json::Value = serde_json::from_str(include_str!("../../experiments/stats_reference/aggregate.json")).unwrap();
    let matrix = |v: &serde_json::Value| {
        let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap();
        Array2::from_shape_fn((rows.len(), rows[0].len()), |(i, j)| rows[i][j])
    };
    let draws = |v: &serde_json::Value| {
        let rows: Vec<Vec<usize>> = serde_json::from_value(v.clone()).unwrap();
        Array2::from_shape_fn((rows.len(), rows[0].len()), |(i, j)| rows[i][j])
    };
    let num = |k: &str| r[k].as_f64().unwrap();
    let near = |a: f64, b: f64, what: &str| assert!((a - b).abs() <= 1e-12, "{what}: {a} vs rliable's {b}");
    let (x, y) = (matrix(&r["x"]), matrix(&r["y"]));
    assert_eq!((x.dim(), y.dim()), ((16, 12), (12, 12)));
    near(aggregate_iqm(x.view()), num("iqm_x"), "IQM of x");
    near(aggregate_iqm(y.view()), num("iqm_y"), "IQM of y");
    near(probability_of_improvement(x.view(), y.view()), num("poi_xy"), "P(x > y)");
    near(probability_of_improvement(y.view(), x.view()), num("poi_yx"), "P(y > x)");
    near(probability_of_improvement(x.view(), y.view()) + probability_of_improvement(y.view(), x.view()), 1.0, "P(x > y) + P(y > x)");

    let level = num("level");
    let iqm_draws = r["iqm_draws"].as_array().unwrap().iter().map(|d| vec![draws(d)]);
    let ci = stratified_ci_of_draws(&[x.view()], |m| aggregate_iqm(m[0].view()), iqm_draws, level);
    near(ci.lo, r["iqm_x_ci"][0].as_f64().unwrap(), "IQM interval, low");
    near(ci.hi, r["iqm_x_ci"][1].as_f64().unwrap(), "IQM interval, high");
    let poi_draws = r["poi_draws"].as_array().unwrap().iter().map(|d| vec![draws(&d[0]), draws(&d[1])]);
    let poi = |m: &[Array2<f64>]| probability_of_improvement(m[0].view(), m[1].view());
    let ci = stratified_ci_of_draws(&[x.view(), y.view()], poi, poi_draws, level);
    near(ci.lo, r["poi_xy_ci"][0].as_f64().unwrap(), "improvement interval, low");
    near(ci.hi, r["poi_xy_ci"][1].as_f64().unwrap(), "improvement interval, high");

    let ours = stratified_bootstrap_ci(&[x.view()], |m| aggregate_iqm(m[0].view()), 2000, 0.95, 3);
    assert_eq!(ours, stratified_bootstrap_ci(&[x.view()], |m| aggregate_iqm(m[0].view()), 2000, 0.95, 3), "reproducible");
    assert!(ours.contains(num("iqm_x")) && ours.lo < ours.hi, "{ours:?}");
    assert_ne!(ours, stratified_bootstrap_ci(&[x.view()], |m| aggregate_iqm(m[0].view()), 2000, 0.95, 4), "seed-sensitive");
    // A column resampled within itself: a task whose every run scores 1.0 stays at 1.0.
    let only = x.column(1).to_owned().insert_axis(ndarray::Axis(1));
    let one = stratified_bootstrap_ci(&[only.view()], |m| aggregate_iqm(m[0].view()), 100, 0.95, 1);
    assert_eq!((one.lo, one.hi), (1.0, 1.0));
}
