//! `report.md`: the runs, the statistics across seeds, the claims table and the figures, as
//! Markdown. Every interval is a 95 % interval; every test is two-sided; the seed is the unit.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use super::claims::Claim;
use super::evidence::{cell_seed, estimate, finite, Comparison, Estimate, Group, PerSeed, RESAMPLES};
use super::load::RunData;
use crate::measures::MARGIN;
use crate::stats;

/// A figure per variant: its file and the seed it shows, or why it is missing.
pub type PerVariant = Vec<(String, Result<(String, u64), String>)>;

/// The figures written, for the report to show.
#[derive(Default)]
pub struct Figures {
    pub fig4: String,
    pub fig6: String,
    /// Per group: Figure 5.
    pub fig5: Vec<(String, String)>,
    /// Per group: Figures 7 and 8 and the seed they show (or why they are missing).
    pub fig7: PerVariant,
    /// Per group: the action Figure 7 shows, Δθ2 in rad (the one nearest the paper's
    /// −0.025 in the experiment's action set).
    pub fig7_action: Vec<(String, f32)>,
    pub fig8: PerVariant,
}

fn f3(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "n/a".into()
    }
}

fn f1(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.1}")
    } else {
        "n/a".into()
    }
}

fn p(v: f64) -> String {
    if !v.is_finite() {
        "n/a".into()
    } else if v < 1e-4 {
        format!("{v:.1e}")
    } else {
        format!("{v:.4}")
    }
}

fn interval(e: &Estimate, digits: usize) -> String {
    if e.n == 0 {
        return "n/a".into();
    }
    format!("[{:.*}, {:.*}]", digits, e.ci_mean.lo, digits, e.ci_mean.hi)
}

/// The report's text.
pub fn report_md(
    dirs: &[PathBuf],
    runs: &[RunData],
    groups: &[(String, Vec<&RunData>)],
    evidence: &[(Group, PerSeed)],
    comparisons: &[Comparison],
    claims: &[Claim],
    figures: &Figures,
) -> String {
    let mut md = String::new();
    let w = &mut md;
    let _ = writeln!(w, "# cqlarm report\n");
    let sources: Vec<String> = dirs.iter().map(|d| format!("`{}`", d.display())).collect();
    let _ = writeln!(w, "Source: {} — {} run(s) in {} variant(s).\n", sources.join(", "), runs.len(), groups.len());
    let _ = writeln!(
        w,
        "Statistics are across seeds (one value per learner). Intervals are 95 %: percentile bootstrap ({RESAMPLES} resamples, \
            seeded) for means and medians, Wilson for proportions. Tests are two-sided: Welch's t and Mann–Whitney U (exact for \
            small samples without ties); Holm's correction over all the comparisons of the table. Effect sizes: Hedges' g and \
            the rank-biserial correlation (positive: the variant is higher).\n"
    );

    // The runs: finished, partial, configuration.
    let _ = writeln!(w, "## Runs\n");
    let _ = writeln!(w, "| variant | preset | finished seeds | partial (cycles done) | diverged | schedule |");
    let _ = writeln!(w, "|---|---|---:|---|---:|---|");
    for (g, p) in evidence {
        let partial = partial_runs(&g.partial);
        let s = &g.exp.schedule;
        let _ = writeln!(
            w,
            "| {} | {} | {} | {} | {} | {} trials × ({} + {}) cycles |",
            g.name,
            g.preset(),
            p.seeds.len(),
            partial,
            p.diverged.iter().filter(|&&d| d).count(),
            s.trials_per_cycle,
            s.cycles_elemental,
            s.cycles_composite
        );
    }
    let _ = writeln!(w);
    if let Some((base, _)) = evidence.iter().find(|(g, _)| g.preset() == "baseline") {
        for (g, _) in evidence.iter().filter(|(g, _)| g.name != base.name) {
            let diff: Vec<String> = g.exp.differences(base.exp).into_iter().map(|(p, a, b)| format!("`{p}`: {a} → {b}")).collect();
            let _ = writeln!(
                w,
                "- **{}** differs from **{}** in {}",
                g.name,
                base.name,
                if diff.is_empty() { "nothing".into() } else { diff.join("; ") }
            );
        }
        let _ = writeln!(w);
    }
    for (g, _) in evidence {
        for d in &g.duplicates {
            let _ = writeln!(
                w,
                "- {} seed {} appears in more than one directory; `{}` was left out (the first one found is used)",
                g.name,
                d.manifest.seed,
                d.dir.display()
            );
        }
    }
    let odd: Vec<String> = runs
        .iter()
        .flat_map(|r| {
            r.odd_values().into_iter().map(move |(col, n, c)| {
                format!(
                    "`{}`: {n} value(s) of `{col}` not finite or beyond ±1e12 (first at cycle {c}); left out of the figures",
                    r.dir.display()
                )
            })
        })
        .collect();
    if !odd.is_empty() {
        let _ = writeln!(w, "Values left out:\n");
        for o in odd {
            let _ = writeln!(w, "- {o}");
        }
        let _ = writeln!(w);
    }

    // The claims.
    w.push_str(&claims_md(claims));
    let _ = writeln!(w);

    // Greedy success.
    let _ = writeln!(w, "## Greedy success on held-out start states\n");
    let _ = writeln!(w, "Per task, over the finished seeds: mean with its 95 % bootstrap CI, median, IQM, range.\n");
    let _ = writeln!(w, "| variant | task | seeds | mean | 95 % CI | median | IQM | min | max |");
    let _ = writeln!(w, "|---|---|---:|---:|---|---:|---:|---:|---:|");
    for (g, p) in evidence {
        for t in &p.tasks {
            let e = estimate(&p.greedy_of(t), cell_seed(&[&g.name, t, "greedy"]));
            let _ = writeln!(
                w,
                "| {} | {t} | {} | {} | {} | {} | {} | {} | {} |",
                g.name,
                e.n,
                f3(e.mean),
                interval(&e, 3),
                f3(e.median),
                f3(e.iqm),
                f3(e.min),
                f3(e.max)
            );
        }
    }
    let _ = writeln!(w);

    // Decomposition.
    let _ = writeln!(w, "## Decomposition\n");
    let _ = writeln!(
        w,
        "A composite is decomposed when every stage's gating prefers the module of its elemental task and the \
        elemental tasks prefer distinct modules (SPEC §4.3), at the last cycle.\n"
    );
    let _ = writeln!(w, "| variant | composite | decomposed | rate | Wilson 95 % CI |");
    let _ = writeln!(w, "|---|---|---:|---:|---|");
    for (g, p) in evidence {
        if p.composites.is_empty() {
            let _ = writeln!(
                w,
                "| {} | — | (no gating: {}) | | |",
                g.name,
                if g.exp.learner.architecture.gated() {
                    "no composites".to_string()
                } else {
                    format!("{} architecture", g.exp.learner.architecture.name())
                }
            );
            continue;
        }
        let mut cols: Vec<(String, Vec<f64>)> =
            p.composites.iter().enumerate().map(|(k, c)| (c.clone(), p.decomposed.column(k).to_vec())).collect();
        cols.push(("all".into(), p.all_decomposed()));
        for (c, v) in cols {
            let k = v.iter().filter(|&&x| x == 1.0).count();
            let n = v.len();
            let ci = stats::wilson(k, n, 0.95);
            let _ = writeln!(w, "| {} | {c} | {k}/{n} | {} | [{:.3}, {:.3}] |", g.name, f3(k as f64 / n.max(1) as f64), ci.lo, ci.hi);
        }
    }
    let _ = writeln!(w);

    // Timing.
    let _ = writeln!(w, "## Timing\n");
    let _ = writeln!(
        w,
        "Measured from `metrics.csv` (`cqlarm::measures`): a gating row *diverges* at the first cycle from which one module's s \
            leads every other's by ≥ {MARGIN} and keeps that lead to the end; a composite is *decomposed at* the first cycle \
            from which it stays decomposed; *recovery* is the first phase-2 cycle whose success rate is back to 95 % of the \
            last phase-1 cycle's; the *drop* is the first phase-2 cycle's success rate over the last phase-1 cycle's. Medians \
            with their 95 % bootstrap CI, over the seeds where the event happened (n of N).\n"
    );
    let _ = writeln!(w, "| variant | measure | n of N | median | 95 % CI of the median | range |");
    let _ = writeln!(w, "|---|---|---|---:|---|---|");
    for (g, p) in evidence {
        let e = g.exp.schedule.cycles_elemental as f64;
        let mut rows: Vec<(String, Vec<f64>)> = Vec::new();
        let cyc = |c: Option<u32>| c.map_or(f64::NAN, |c| c as f64);
        for t in &g.exp.elemental {
            rows.push((
                format!("gating divergence {} (cycle)", t.name),
                p.timing.iter().map(|x| cyc(x.divergence.get(&t.name).copied().flatten())).collect(),
            ));
        }
        for c in &p.composites {
            rows.push((
                format!("{c} decomposed at (cycles after phase 2 began)"),
                p.timing.iter().map(|x| cyc(x.decomposed_at.get(c).copied().flatten()) - e).collect(),
            ));
        }
        if g.exp.schedule.cycles_composite > 0 {
            rows.push(("recovery (cycles after phase 2 began)".into(), p.timing.iter().map(|x| cyc(x.recovery) - e).collect()));
            rows.push(("drop: first phase-2 / last phase-1 success rate".into(), p.drop_ratio.clone()));
        }
        if let Some(t0) = p.timing.first() {
            for k in t0.success_at.keys() {
                rows.push((format!("success rate at cycle {k}"), p.success_at(*k)));
            }
        }
        if !p.composites.is_empty() {
            rows.push(("modules leading some gating row at the end".into(), p.modules_used.clone()));
        }
        for (name, v) in rows {
            let est = estimate(&v, cell_seed(&[&g.name, &name]));
            let digits = if name.starts_with("success") || name.starts_with("drop") { f3 } else { f1 };
            let ci = if est.n > 0 { format!("[{}, {}]", digits(est.ci_median.lo), digits(est.ci_median.hi)) } else { "n/a".into() };
            let _ = writeln!(
                w,
                "| {} | {name} | {} of {} | {} | {ci} | {}–{} |",
                g.name,
                est.n,
                est.of,
                digits(est.median),
                digits(est.min),
                digits(est.max)
            );
        }
    }
    let _ = writeln!(w);
    let _ = writeln!(w, "Sensitivity of the gating divergence to the margin (median cycle over the seeds where it happened; n of N):\n");
    let _ = writeln!(w, "| variant | task | margin {} | margin {} | margin {} |", MARGIN / 2.0, MARGIN, MARGIN * 2.0);
    let _ = writeln!(w, "|---|---|---|---|---|");
    for (g, p) in evidence {
        for t in &g.exp.elemental {
            let at = |ts: &[crate::measures::Timing]| {
                let v: Vec<f64> = ts.iter().map(|x| x.divergence.get(&t.name).copied().flatten().map_or(f64::NAN, |c| c as f64)).collect();
                let f = finite(&v);
                format!("{} ({} of {})", f1(stats::median(&f)), f.len(), v.len())
            };
            let _ = writeln!(w, "| {} | {} | {} | {} | {} |", g.name, t.name, at(&p.timing_half), at(&p.timing), at(&p.timing_double));
        }
    }
    let _ = writeln!(w);

    // Comparisons.
    if !comparisons.is_empty() {
        let _ = writeln!(w, "## Each variant against the baseline\n");
        let _ = writeln!(
            w,
            "Per-seed values; Δ = variant − baseline of the means; Holm over the {} tests of this table (on the Mann–Whitney p).\n",
            comparisons.len()
        );
        let _ = writeln!(
            w,
            "| variant | measure | seeds (base, var.) | baseline mean | variant mean | Δ | Welch t (df), p | \
            Mann–Whitney U, p | Holm p | Hedges' g | rank-biserial |"
        );
        let _ = writeln!(w, "|---|---|---|---:|---:|---:|---|---|---:|---:|---:|");
        for c in comparisons {
            let (mb, mo) = (stats::mean(&c.baseline), stats::mean(&c.other));
            let _ = writeln!(
                w,
                "| {} | {} | {}, {} | {} | {} | {} | {} ({}), {} | {} ({}), {} | {} | {} | {} |",
                c.variant,
                c.measure,
                c.baseline.len(),
                c.other.len(),
                f3(mb),
                f3(mo),
                f3(mo - mb),
                f3(c.welch.t),
                f1(c.welch.df),
                p(c.welch.p),
                c.mwu.u,
                match c.mwu.method {
                    stats::MwuMethod::Exact => "exact",
                    stats::MwuMethod::Normal => "normal",
                },
                p(c.mwu.p),
                p(c.holm),
                f3(c.hedges_g),
                f3(c.rank_biserial)
            );
        }
        let _ = writeln!(w);
    }

    // Figures.
    let _ = writeln!(w, "## Figures\n");
    let _ = writeln!(
        w,
        "Figure 2 — the world: obstacles, destinations, pedestal, reachable workspace, inverse-kinematic \
            poses.\n\n![Figure 2](fig2_world.png)\n"
    );
    let _ = writeln!(
        w,
        "Figure 4 — trials per cycle ending in success, collision or timeout: the median over seeds, its 95 % bootstrap band \
            (darker) and the min–max range (lighter); the vertical line is the start of phase 2.\n\n![Figure 4]({})\n",
        figures.fig4
    );
    for (name, f) in &figures.fig5 {
        let _ = writeln!(
            w,
            "Figure 5 ({name}) — gating outputs s per (task, augm); modules labelled by the elemental task they \
                serve.\n\n![Figure 5 {name}]({f})\n"
        );
    }
    let _ = writeln!(w, "Figure 6 — average number of steps per trial.\n\n![Figure 6]({})\n", figures.fig6);
    for (name, f) in &figures.fig7 {
        match f {
            Ok((file, seed)) => {
                let action = figures.fig7_action.iter().find(|(n, _)| n == name).map_or("?".to_string(), |(_, a)| a.to_string());
                let velocity = super::surfaces::VELOCITY;
                let _ = writeln!(
                    w,
                    "Figure 7 ({name}, seed {seed}) — joint 2's Q-value of Δθ2 = {action} rad over (θ1, θ2) at θ̇1 = θ̇2 = \
                        {velocity} rad/s, per module; crosses: each destination's collision-free inverse-kinematic \
                        solutions.\n\n![Figure 7 {name}]({file})\n"
                );
            }
            Err(why) => {
                let _ = writeln!(w, "Figure 7 ({name}): not drawn — {why}.\n");
            }
        }
    }
    for (name, f) in &figures.fig8 {
        match f {
            Ok((file, seed)) => {
                let _ = writeln!(
                    w,
                    "Figure 8 ({name}, seed {seed}) — greedy trajectories of every task from its first held-out \
                    start states: the arm every few steps, the end-effector's path.\n\n![Figure 8 {name}]({file})\n"
                );
            }
            Err(why) => {
                let _ = writeln!(w, "Figure 8 ({name}): not drawn — {why}.\n");
            }
        }
    }
    let _ = writeln!(w, "## Data\n");
    let _ = writeln!(
        w,
        "`data/` holds the arrays behind the figures and tables: `tidy.csv` (one row per variant, seed and cycle), \
            `per_seed.csv` (variant, seed, measure, value), and `.npy` files — `<variant>_curves.npy` [seed, cycle, (trials, \
            successes, collisions, timeouts, mean_steps, max_abs_weight)], `<variant>_gating.npy` [seed, cycle, gating row, \
            module slot], `<variant>_greedy.npy` [seed, task], `fig7_*.npy` [module, θ1, θ2], `fig8_*.npy` [task, start, step, \
            state] (NaN-padded)."
    );
    md
}

/// The partial runs of a group, as seed ranges per progress: "seeds 0–31 (60 of 300)".
fn partial_runs(runs: &[&RunData]) -> String {
    let mut by_progress: BTreeMap<(usize, u32), Vec<u64>> = BTreeMap::new();
    for r in runs {
        by_progress.entry(r.cycles()).or_default().push(r.manifest.seed);
    }
    if by_progress.is_empty() {
        return "—".into();
    }
    let parts: Vec<String> = by_progress
        .into_iter()
        .rev()
        .map(|((done, total), mut seeds)| {
            seeds.sort_unstable();
            let noun = if seeds.len() == 1 { "seed" } else { "seeds" };
            format!("{noun} {} ({done} of {total})", seed_ranges(&seeds))
        })
        .collect();
    parts.join("; ")
}

/// Sorted seeds as ranges: [0, 1, 2, 5, 7, 8] → "0–2, 5, 7–8".
pub(super) fn seed_ranges(seeds: &[u64]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < seeds.len() {
        let mut j = i;
        while j + 1 < seeds.len() && seeds[j + 1] == seeds[j] + 1 {
            j += 1;
        }
        out.push(if j == i { seeds[i].to_string() } else { format!("{}–{}", seeds[i], seeds[j]) });
        i = j + 1;
    }
    out.join(", ")
}

/// The rule every row's verdict follows, as `claims.md` states it above the table (the
/// pre-registration quotes it).
pub const VERDICT_RULE: &str = "Verdict rule: **reproduced** when the criterion holds on ≥ 90 % of seeds and the value lies in \
    the paper's range; **partly** when the effect is there on at least half of the seeds (or one of two parts holds); **not \
    reproduced** otherwise; **not run** without runs of the variant; **inconclusive** when a row rests on a test and too few \
    seeds could reach p < 0.05 at all. Windows in the paper's cycles are scaled to the runs' schedule. Each row's margin, *N \
    seeds to spare*, is how many seeds could change (each to the outcome that moves the row's measure most: an extreme, or \
    into the rule's window) with the verdict unchanged. Row 8b is a finding beside the claims, never counted among them: its \
    cell says in words what its tests show.";

/// The claims, as `claims.md` and `report.md` give them: the short table (the README quotes
/// it between its `claims` markers), then every row in full with its rule.
pub fn claims_md(claims: &[Claim]) -> String {
    let mut w = String::new();
    let _ = writeln!(w, "## The paper's claims\n");
    let _ = writeln!(
        w,
        "{VERDICT_RULE} Judged from the per-seed table in `data/` alone (`cqlarm report --judge DIR` regenerates this file).\n"
    );
    w.push_str(&claims_short(claims));
    let _ = writeln!(w, "\n### In full\n");
    let _ = writeln!(w, "| # | the paper says | measured | verdict | rule |");
    let _ = writeln!(w, "|---:|---|---|---|---|");
    for c in claims {
        let _ = writeln!(w, "| {} | {} | {} | **{}** | {} |", c.id, c.paper, c.measured, c.verdict_cell(), c.rule);
    }
    w
}

/// The short claims table: number, claim, measured in a few words, verdict.
pub fn claims_short(claims: &[Claim]) -> String {
    let mut w = String::new();
    let _ = writeln!(w, "| # | the paper | measured | verdict |");
    let _ = writeln!(w, "|---:|---|---|---|");
    for c in claims {
        let _ = writeln!(w, "| {} | {} | {} | {} |", c.id, c.short, c.headline, c.verdict_cell());
    }
    w
}

/// `report.md`'s text with its claims section (from its heading to the next `## `) replaced
/// by [`claims_md`], or `None` when it has no such section.
pub fn with_claims(md: &str, claims: &[Claim]) -> Option<String> {
    let heading = "## The paper's claims\n";
    let start = md.find(heading)?;
    let end = md[start + heading.len()..].find("\n## ").map_or(md.len(), |e| start + heading.len() + e + 1);
    Some(format!("{}{}\n{}", &md[..start], claims_md(claims), &md[end..]))
}

#[cfg(test)]
mod tests {
    use super::seed_ranges;

    #[test]
    fn seeds_are_written_as_ranges_in_numeric_order() {
        assert_eq!(seed_ranges(&[0, 1, 2, 5, 7, 8]), "0–2, 5, 7–8");
        assert_eq!(seed_ranges(&[3]), "3");
        assert_eq!(seed_ranges(&[]), "");
        assert_eq!(seed_ranges(&[9, 10, 11, 100]), "9–11, 100");
    }
}
