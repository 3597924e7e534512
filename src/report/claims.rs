//! The claims table: each claim of the paper, what was measured (value, 95 % CI, seeds) and a
//! verdict by a stated rule. Windows the paper gives in cycles of its schedule (200 + 100) are
//! scaled to the schedule of the runs (a quick run's phase 1 of 60 cycles turns "cycles 50–75"
//! into 15–22.5).
//!
//! The rule, for every claim: **reproduced** when the criterion holds on at least 90 % of the
//! seeds and the measured value lies in the paper's range; **partly** when the effect is
//! there (the criterion holds on at least half of the seeds, or one of two parts holds) but
//! not to the paper's extent; **not reproduced** otherwise; **not run** when the report has
//! no runs of the variant the claim needs; **inconclusive** when a claim rests on a test and
//! there are too few seeds for any difference to reach p < 0.05.
//!
//! The paper's timings are judged in the paper's own windows, taken from its text, and each
//! timing row shows the measured median beside the window with their ratio (to the window's
//! centre): claim 1 in cycles 50–75, claim 2 in 200–225, claim 3's recovery in 15–35 cycles
//! (the paper's "in the next 25 cycles" read as *about* 25), and Figure 4's phase 1 (claim 10)
//! with no fall of the median successes curve below its running peak deeper than [`DIP`] of
//! the curve's maximum (the scale of the paper's figure).
//! Changed on 2026-12-18: claim 3's recovery was "within 25 cycles", which a recovery eight
//! times faster than the paper's passed; the paper describes 25 cycles of gating learning,
//! so a band around 25 is its claim. Claim 10 is new; later that day its fall was measured
//! against the curve's maximum instead of its running peak, which had made noise on the low
//! plateau before the divergence (a few hundred successes of 5,000) count as a deep dip.

use super::evidence::{cell_seed, deepest_dip, estimate, finite, Group, PerSeed, LEVEL};
use crate::stats;

/// The smallest two-sided p an exact Mann–Whitney test of n1 against n2 values can give
/// (2 / C(n1 + n2, n1)): with fewer seeds than about 4 per side no difference can reach 0.05.
fn smallest_p(n1: usize, n2: usize) -> f64 {
    let (n, k) = (n1 + n2, n1.min(n2));
    let binom = (0..k).fold(1.0f64, |c, i| c * (n - i) as f64 / (i + 1) as f64);
    (2.0 / binom).min(1.0)
}

/// Claim 10: the deepest fall of phase 1's median successes curve below its running peak
/// that still counts as "rising through phase 1" (a fraction of the curve's maximum).
pub const DIP: f64 = 0.10;

/// Claim 3: the recovery band, in cycles of the paper's 100-cycle phase 2, around its "in
/// the next 25 cycles".
pub const RECOVERY_BAND: (f64, f64) = (15.0, 35.0);

/// "window lo–hi; median / centre r×".
fn window_text(median: f64, window: (f64, f64)) -> String {
    let centre = (window.0 + window.1) / 2.0;
    format!("the paper's window {:.0}–{:.0}; median / its centre {:.2}×", window.0, window.1, median / centre)
}

/// A verdict of the claims table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Reproduced,
    Partly,
    Not,
    /// Too few seeds for the test to reach p < 0.05 at all.
    Inconclusive,
    NotRun,
}

impl Verdict {
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Partly => "partly",
            Verdict::Not => "not reproduced",
            Verdict::Inconclusive => "inconclusive (too few seeds)",
            Verdict::NotRun => "not run",
        }
    }

    fn of(full: bool, some: bool) -> Verdict {
        if full {
            Verdict::Reproduced
        } else if some {
            Verdict::Partly
        } else {
            Verdict::Not
        }
    }
}

/// One row of the claims table.
#[derive(Clone, Debug)]
pub struct Claim {
    /// Where the paper says it, and what.
    pub paper: String,
    pub measured: String,
    pub verdict: Verdict,
    /// How the verdict follows from the measurement.
    pub rule: String,
}

fn not_run(paper: &str, preset: &str, rule: &str) -> Claim {
    Claim { paper: paper.into(), measured: format!("no finished runs of the `{preset}` preset in this report"), verdict: Verdict::NotRun, rule: rule.into() }
}

/// "median m [lo, hi] (95 % bootstrap CI), n seeds".
fn median_text(values: &[f64], unit: &str, labels: &[&str]) -> String {
    let e = estimate(values, cell_seed(labels));
    if e.n == 0 {
        return "no seed reached it".into();
    }
    format!("median {:.1}{unit} [{:.1}, {:.1}] (95 % bootstrap CI of the median, {} seeds)", e.median, e.ci_median.lo, e.ci_median.hi, e.n)
}

fn fraction(k: usize, n: usize) -> String {
    let w = stats::wilson(k, n, LEVEL);
    format!("{k}/{n} seeds ({:.0} %, Wilson 95 % CI {:.0}–{:.0} %)", 100.0 * k as f64 / n.max(1) as f64, 100.0 * w.lo, 100.0 * w.hi)
}

/// The first group built from `preset`.
fn find<'a>(groups: &'a [(Group<'a>, PerSeed)], preset: &str) -> Option<&'a (Group<'a>, PerSeed)> {
    groups.iter().find(|(g, p)| g.preset() == preset && !p.seeds.is_empty())
}

/// The claims table over the report's groups.
pub fn claims(groups: &[(Group, PerSeed)]) -> Vec<Claim> {
    let mut out = Vec::new();
    let base = find(groups, "baseline");

    // 1. Gating divergence of the elemental tasks (§7, Figure 5).
    let paper = "§7, Fig. 5: the gating outputs of the elemental tasks diverge, a particular Q-module selected for each, between cycles 50 and 75";
    let rule = "per seed, the last of T1–T3 to diverge (one module ahead by ≥ 1 in s to the end); reproduced if ≥ 90 % of seeds diverge and the median lies in the window 50–75 (scaled to phase 1)";
    out.push(match base {
        None => not_run(paper, "baseline", rule),
        Some((g, p)) => {
            let scale = g.exp.schedule.cycles_elemental as f64 / 200.0;
            let window = (50.0 * scale, 75.0 * scale);
            let v: Vec<f64> = p.timing.iter().map(|t| last_of(t.divergence.values().map(|c| c.map(|c| c as f64)))).collect();
            let k = finite(&v).len();
            let m = stats::median(&finite(&v));
            let measured = format!("{}; diverged on {}; {}", median_text(&v, "", &["claim1"]), fraction(k, v.len()), window_text(m, window));
            let most = k as f64 >= 0.9 * v.len() as f64;
            Claim { paper: paper.into(), measured, verdict: Verdict::of(most && (window.0..=window.1).contains(&m), k * 2 >= v.len()), rule: rule.into() }
        }
    });

    // 2. Decomposition within ~25 cycles of the composites' introduction (§7).
    let paper = "§7: after the composites appear, the gating outputs of the composite tasks diverge and the decomposition is learnt within about 25 cycles (cycles 200–225)";
    let rule = "per seed that decomposes C1–C3, the cycle (after phase 2 began) by which the gating row of every stage of C1–C3 has diverged (one module ahead by ≥ 1 to the end); reproduced if ≥ 90 % of seeds decompose all and the median lies in the window 0–25 cycles into phase 2, i.e. cycles 200–225 (scaled to phase 2)";
    out.push(match base {
        None => not_run(paper, "baseline", rule),
        Some((g, p)) => {
            let e = g.exp.schedule.cycles_elemental as f64;
            let limit = 25.0 * g.exp.schedule.cycles_composite as f64 / 100.0;
            let paper3 = ["C1", "C2", "C3"];
            let v: Vec<f64> = p
                .timing
                .iter()
                .map(|t| {
                    let decomposed = paper3.iter().all(|c| t.decomposed_at.get(*c).copied().flatten().is_some());
                    let last = last_of(
                        t.stage_divergence.iter().filter(|(k, _)| paper3.iter().any(|c| k.starts_with(&format!("{c}/")))).map(|(_, c)| c.map(|c| c as f64 - e)),
                    );
                    if decomposed {
                        last
                    } else {
                        f64::NAN
                    }
                })
                .collect();
            let k = p.timing.iter().filter(|t| paper3.iter().all(|c| t.decomposed_at.get(*c).copied().flatten().is_some())).count();
            let m = stats::median(&finite(&v));
            let measured = format!(
                "every stage's gating diverged {} after the start of phase 2; C1–C3 decomposed on {}; {}",
                median_text(&v, " cycles", &["claim2"]),
                fraction(k, v.len()),
                window_text(m, (0.0, limit))
            );
            Claim { paper: paper.into(), measured, verdict: Verdict::of(k as f64 >= 0.9 * v.len() as f64 && m <= limit, k * 2 >= v.len()), rule: rule.into() }
        }
    });

    // 3. Successes halve when the composites appear, then recover (§7, Figure 4).
    let paper = "§7, Fig. 4: when the composites appear, successes per cycle fall to about half, then recover in the next 25 cycles, while the gating learns the decomposition";
    let rule = "per seed, the success rate of the first phase-2 cycle over the last phase-1 cycle's, and the cycles until it is back to 95 %; reproduced if the median ratio is in 0.4–0.6 and the median recovery lies in the band 15–35 cycles (about the paper's 25; scaled) with ≥ 90 % of seeds recovered by its end, partly if one holds (until 2026-12-18: recovered within 25 cycles, which any faster recovery passed)";
    out.push(match base {
        None => not_run(paper, "baseline", rule),
        Some((g, p)) => {
            let e = g.exp.schedule.cycles_elemental as f64;
            let scale = g.exp.schedule.cycles_composite as f64 / 100.0;
            let band = (RECOVERY_BAND.0 * scale, RECOVERY_BAND.1 * scale);
            let ratio = stats::median(&finite(&p.drop_ratio));
            let rec: Vec<f64> = p.timing.iter().map(|t| t.recovery.map_or(f64::NAN, |c| c as f64 - e)).collect();
            let within = rec.iter().filter(|&&r| r <= band.1).count();
            // A seed that never recovers counts as later than any band.
            let m = stats::median(&rec.iter().map(|&r| if r.is_finite() { r } else { f64::INFINITY }).collect::<Vec<_>>());
            let r = estimate(&p.drop_ratio, cell_seed(&["claim3"]));
            let measured = format!(
                "ratio median {:.2} [{:.2}, {:.2}]; recovery {}; {}; recovered by cycle {:.0} of phase 2 on {}",
                r.median,
                r.ci_median.lo,
                r.ci_median.hi,
                median_text(&rec, " cycles", &["claim3r"]),
                window_text(m, band),
                band.1,
                fraction(within, rec.len())
            );
            let halved = (0.4..=0.6).contains(&ratio);
            let recovered = within as f64 >= 0.9 * rec.len() as f64 && (band.0..=band.1).contains(&m);
            Claim { paper: paper.into(), measured, verdict: Verdict::of(halved && recovered, halved || recovered), rule: rule.into() }
        }
    });

    // 4. Six modules: only three used (§7, 1).
    let paper = "§7 (1): with six Q-modules the gating selects only three, one per elemental task, and suppresses the other three";
    let rule = "per seed, the distinct modules that lead any (task, augm) row of the gating at the last cycle, with the elemental tasks on distinct modules; reproduced if exactly 3 on ≥ 90 % of seeds";
    out.push(match find(groups, "six-modules") {
        None => not_run(paper, "six-modules", rule),
        Some((_, p)) => {
            let three = p.modules_used.iter().filter(|&&m| m == 3.0).count();
            let dist: Vec<String> = (1..=6).map(|m| format!("{m}: {}", p.modules_used.iter().filter(|&&u| u == m as f64).count())).collect();
            let measured = format!("exactly three used on {}; seeds by modules used {}", fraction(three, p.seeds.len()), dist.join(", "));
            Claim {
                paper: paper.into(),
                measured,
                verdict: Verdict::of(three as f64 >= 0.9 * p.seeds.len() as f64, three * 2 >= p.seeds.len()),
                rule: rule.into(),
            }
        }
    });

    // 5. Twelve composites within 100 cycles (§7, 2).
    let paper = "§7 (2): all twelve composites are decomposed within 100 cycles";
    let rule = "per seed, whether all twelve are decomposed by the end of phase 2 (100 cycles at the paper's scale); reproduced on ≥ 90 % of seeds";
    out.push(match find(groups, "twelve-composites") {
        None => not_run(paper, "twelve-composites", rule),
        Some((g, p)) => {
            let e = g.exp.schedule.cycles_elemental as f64;
            let limit = 100.0 * g.exp.schedule.cycles_composite as f64 / 100.0;
            let v: Vec<f64> = p.timing.iter().map(|t| last_of(t.decomposed_at.values().map(|c| c.map(|c| c as f64 - e)))).collect();
            let k = v.iter().filter(|&&x| x <= limit).count();
            let measured = format!("all twelve on {}; the last of them {}", fraction(k, v.len()), median_text(&v, " cycles after phase 2 began", &["claim5"]));
            Claim { paper: paper.into(), measured, verdict: Verdict::of(k as f64 >= 0.9 * v.len() as f64, k * 2 >= v.len()), rule: rule.into() }
        }
    });

    // 6. Sensor noise: fewer successes, decomposition intact (§7, 3).
    let paper = "§7 (3): with sensor noise σ_N = 0.125 the successes per cycle fall, but the gating still decomposes the tasks";
    let rule = "the success rate at the end of phase 1 and at the last cycle against the baseline (Mann–Whitney, two-sided, p < 0.05, lower), and C1–C3 decomposed on ≥ 90 % of seeds; reproduced if both parts hold, partly if one";
    out.push(match (base, find(groups, "noise")) {
        (Some((bg, bp)), Some((_, np))) => {
            let e = bg.exp.schedule.cycles_elemental;
            let end = bg.exp.schedule.cycles();
            let (b1, n1) = (finite(&bp.success_at(e)), finite(&np.success_at(e)));
            let (b2, n2) = (finite(&bp.success_at(end)), finite(&np.success_at(end)));
            let t1 = stats::mann_whitney(&n1, &b1);
            let t2 = stats::mann_whitney(&n2, &b2);
            let fell = t1.p < 0.05 && stats::median(&n1) < stats::median(&b1) && t2.p < 0.05 && stats::median(&n2) < stats::median(&b2);
            let d = np.all_decomposed();
            let k = d.iter().filter(|&&x| x == 1.0).count();
            let measured = format!(
                "success rate at cycle {e}: {:.3} vs {:.3} (medians, noise vs baseline; MWU p = {:.2e}, rank-biserial {:.2}); at cycle {end}: {:.3} vs {:.3} (p = {:.2e}); all decomposed on {}",
                stats::median(&n1),
                stats::median(&b1),
                t1.p,
                stats::rank_biserial(&n1, &b1),
                stats::median(&n2),
                stats::median(&b2),
                t2.p,
                fraction(k, d.len())
            );
            let intact = k as f64 >= 0.9 * d.len() as f64;
            let verdict = if smallest_p(n1.len(), b1.len()) >= 0.05 && !fell { Verdict::Inconclusive } else { Verdict::of(fell && intact, fell || intact) };
            Claim { paper: paper.into(), measured, verdict, rule: rule.into() }
        }
        (None, _) => not_run(paper, "baseline", rule),
        _ => not_run(paper, "noise", rule),
    });

    // 7–9. The paper's own comparisons: all tasks from the start, Singh's rules, monolithic.
    let comparisons = [
        ("all-tasks", "§6.3: with all six tasks presented from the start, 'we could not achieve reliable learning and task decomposition'"),
        ("singh-rules", "§3.2: Singh's rules (Eqs. 8–10 at every step for every part) were 'unsatisfactory in the case of composite tasks'"),
        ("monolithic", "§9: a monolithic (one-for-one) architecture 'is not feasible for tasks with a large state space and long action sequences'"),
    ];
    for (preset, paper) in comparisons {
        let rule = "greedy success on C1–C3 (mean per seed) against the baseline: reproduced if lower with Mann–Whitney p < 0.05 and a median gap ≥ 0.2, partly if lower with p < 0.05 only";
        out.push(match (base, find(groups, preset)) {
            (Some((_, bp)), Some((_, op))) => {
                let c: Vec<String> = ["C1", "C2", "C3"].map(String::from).to_vec();
                let (b, o) = (finite(&bp.mean_greedy(&c)), finite(&op.mean_greedy(&c)));
                let t = stats::mann_whitney(&o, &b);
                let gap = stats::median(&b) - stats::median(&o);
                let dec = op.all_decomposed();
                let decomposed = if dec.is_empty() {
                    "no gating to decompose with".to_string()
                } else {
                    format!("all decomposed on {}", fraction(dec.iter().filter(|&&x| x == 1.0).count(), dec.len()))
                };
                let steps = stats::median(&op.agent_steps) / stats::median(&bp.agent_steps);
                let measured = format!(
                    "C1–C3 greedy success median {:.3} vs the baseline's {:.3} (MWU p = {:.2e}, rank-biserial {:.2}, {} vs {} seeds); {decomposed}; agent steps {:.2}× the baseline's",
                    stats::median(&o),
                    stats::median(&b),
                    t.p,
                    stats::rank_biserial(&o, &b),
                    o.len(),
                    b.len(),
                    steps
                );
                let lower = t.p < 0.05 && gap > 0.0;
                let verdict = if smallest_p(o.len(), b.len()) >= 0.05 { Verdict::Inconclusive } else { Verdict::of(lower && gap >= 0.2, lower) };
                Claim { paper: paper.into(), measured, verdict, rule: rule.into() }
            }
            (None, _) => not_run(paper, "baseline", rule),
            _ => not_run(paper, preset, rule),
        });
    }
    // 10. Figure 4's phase 1: successes rise through it (§7, Fig. 4).
    let paper = "§7, Fig. 4: the successes per cycle rise through phase 1 as the Q-modules learn and the gating outputs diverge";
    let rule = "the median across seeds of the success rate of every phase-1 cycle, and its deepest fall below its running peak; reproduced if that fall is ≤ 10 % of the curve's maximum, partly if ≤ 20 % (new on 2026-12-18; measured against the maximum, not the running peak, since later that day)";
    out.push(match base {
        None => not_run(paper, "baseline", rule),
        Some((_, p)) => {
            let (dip, at) = deepest_dip(&p.median_phase1());
            let per_seed: Vec<f64> = p.phase1_rates.iter().map(|r| deepest_dip(r).0).collect();
            let measured = format!(
                "the median curve's deepest fall {:.0} % of its maximum (at cycle {at}); each seed's own curve: {}",
                100.0 * dip,
                median_text(&per_seed.iter().map(|d| 100.0 * d).collect::<Vec<_>>(), " %", &["claim10"])
            );
            Claim { paper: paper.into(), measured, verdict: Verdict::of(dip <= DIP, dip <= 2.0 * DIP), rule: rule.into() }
        }
    });
    out
}

/// The cycle of the last of several events, or NaN unless every one happened (NaN when there
/// are none). `f64::max` would drop a NaN and count a seed whose event never came.
fn last_of(events: impl Iterator<Item = Option<f64>>) -> f64 {
    let mut last = f64::NAN;
    for e in events {
        match e {
            Some(c) if last.is_nan() || c > last => last = c,
            Some(_) => {}
            None => return f64::NAN,
        }
    }
    last
}

#[cfg(test)]
mod tests {
    use super::super::evidence::deepest_dip;
    use super::last_of;

    #[test]
    fn the_deepest_dip_is_the_largest_fall_below_the_running_peak_on_the_curves_scale() {
        assert_eq!(deepest_dip(&[0.1, 0.2, 0.4, 0.8]), (0.0, 0));
        let (d, at) = deepest_dip(&[0.1, 0.74, 0.58, 0.7, 0.9, 0.85]);
        assert!((d - 0.16 / 0.9).abs() < 1e-12 && at == 3, "{d} at {at}");
        // A wiggle on a low plateau is small on the curve's scale, however large against its
        // own running peak (0.08 → 0.06 is a quarter of 0.08).
        let (d, at) = deepest_dip(&[0.05, 0.08, 0.06, 0.07, 0.5, 0.96]);
        assert!((d - 0.02 / 0.96).abs() < 1e-12 && at == 3, "{d} at {at}");
        assert_eq!(deepest_dip(&[]), (0.0, 0));
        assert_eq!(deepest_dip(&[0.0, 0.0]), (0.0, 0));
        assert_eq!(deepest_dip(&[f64::NAN, 0.5, f64::NAN, 0.25]), (0.5, 4));
    }

    #[test]
    fn the_last_event_is_nan_unless_every_event_happened() {
        assert_eq!(last_of([Some(3.0), Some(7.0), Some(5.0)].into_iter()), 7.0);
        assert!(last_of([Some(3.0), None, Some(5.0)].into_iter()).is_nan());
        assert!(last_of(std::iter::empty()).is_nan());
    }
}
