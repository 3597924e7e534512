//! Family-wise error control when a report tests several ablations against one baseline.

/// Holm–Bonferroni adjusted p-values (Holm 1979), in the order of the input.
///
/// With the m p-values sorted ascending, `p₍₁₎ ≤ … ≤ p₍ₘ₎`, the adjusted values are the
/// step-down `p̃₍ᵢ₎ = min(1, max_{j ≤ i} (m − j + 1)·p₍ⱼ₎)`: the running maximum keeps them
/// monotone in the raw p-values, and rejecting the hypotheses with `p̃ ≤ α` controls the
/// family-wise error rate at α under any dependence. This is
/// `statsmodels.stats.multitest.multipletests(p, method="holm")[1]`; tied raw p-values get
/// equal adjusted values, so their order does not matter.
///
/// Input: p-values in [0, 1]. A NaN p-value (e.g. from a test on an empty sample) still
/// counts as one of the m hypotheses, sorts after every number, and its adjusted value is
/// NaN, as in statsmodels (the others are unaffected). Empty input → empty output.
pub fn holm(p_values: &[f64]) -> Vec<f64> {
    debug_assert!(p_values.iter().all(|p| p.is_nan() || (0.0..=1.0).contains(p)), "holm: p-values must lie in [0, 1]");
    let m = p_values.len();
    let mut order: Vec<usize> = (0..m).collect();
    // NaN last whatever its sign bit (x86 produces negative NaN, which total_cmp sorts first).
    order.sort_by(|&i, &j| {
        let (x, y) = (p_values[i], p_values[j]);
        x.is_nan().cmp(&y.is_nan()).then(x.total_cmp(&y))
    });
    let mut adjusted = vec![f64::NAN; m];
    let mut running_max = 0.0_f64;
    for (rank, &i) in order.iter().enumerate() {
        let p = p_values[i];
        if p.is_nan() {
            break; // this and all later ones (also NaN) stay NaN
        }
        running_max = running_max.max((m - rank) as f64 * p);
        adjusted[i] = running_max.min(1.0);
    }
    adjusted
}
