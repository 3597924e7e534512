//! The claims table: each claim of the paper, what was measured (value, 95 % CI, seeds) and a
//! verdict by a stated rule, judged from the per-seed table alone ([`super::table`]), so that
//! `report --judge` regenerates it from a report's `data/`. Windows the paper gives in cycles
//! of its schedule (200 + 100) are scaled to the schedule of the runs (a quick run's phase 1
//! of 60 cycles turns "cycles 50–75" into 15–22.5).
//!
//! The rule, for every claim: **reproduced** when the criterion holds on at least 90 % of the
//! seeds and the measured value lies in the paper's range; **partly** when the effect is
//! there (the criterion holds on at least half of the seeds, or one of two parts holds) but
//! not to the paper's extent; **not reproduced** otherwise; **not run** when the report has
//! no runs of the variant the claim needs; **inconclusive** when a claim rests on a test and
//! there are too few seeds for any difference to reach p < 0.05.
//!
//! The claims are read as the paper words them:
//! - the timings in the paper's own windows, from its text: claim 1 in cycles 50–75, claim 2
//!   in 200–225, claim 3's recovery by cycle 225 ("in the next 25 cycles", the phrasing of
//!   "between cycles 50 and 75"), and Figure 4's phase 1 (claim 10) with no fall of the
//!   median successes curve below its running peak deeper than [`DIP`] of the curve's
//!   maximum (the scale of the paper's figure);
//! - row 3b, the recovery's duration beside the paper's ≈ 25 cycles (its one seed), in the
//!   band [`RECOVERY_BAND`]: a fact about the dynamics, kept in the table so that the gap
//!   stays visible, and no veto on claim 3;
//! - claim 8 ("unsatisfactory in the case of composite tasks", against changes that
//!   "facilitate more robust learning") as a claim about how reliably the composites are
//!   learnt: a seed *solves* C1–C3 when it decomposes them and their mean greedy success is
//!   at least [`SOLVED`]; Singh's rules solve them on a share of seeds at least [`SHARE_GAP`]
//!   below the baseline's, by Fisher's exact test (Holm across claims 8 and 8b). This counts
//!   both ways of failing (no decomposition, or one that performs badly); greedy success is
//!   bimodal across seeds, so its Mann–Whitney test stays in the row as a second statistic
//!   only. Claim 8b is the same rule in Singh's own setting (`singh-all-tasks`: every task
//!   from the start).
//!
//! Each row also gives its numbers as data (`claims.csv`: claim, verdict, variant, measure,
//! value).

use super::evidence::{cell_seed, deepest_dip, estimate, finite, LEVEL};
use super::table::SeedTable;
use crate::stats;

/// The smallest two-sided p an exact Mann–Whitney or Fisher test of n1 against n2 values can
/// give (2 / C(n1 + n2, n1)): with fewer seeds than about 4 per side no difference can reach
/// 0.05.
fn smallest_p(n1: usize, n2: usize) -> f64 {
    let (n, k) = (n1 + n2, n1.min(n2));
    let binom = (0..k).fold(1.0f64, |c, i| c * (n - i) as f64 / (i + 1) as f64);
    (2.0 / binom).min(1.0)
}

/// Claim 10: the deepest fall of phase 1's median successes curve below its running peak
/// that still counts as "rising through phase 1" (a fraction of the curve's maximum).
pub const DIP: f64 = 0.10;

/// Row 3b: the recovery band, in cycles of the paper's 100-cycle phase 2, around its "in
/// the next 25 cycles".
pub const RECOVERY_BAND: (f64, f64) = (15.0, 35.0);

/// Claims 2 and 3: the cycles of the paper's phase 2 within which the composites are
/// decomposed and the successes recover (cycles 200–225).
pub const PHASE2_WINDOW: f64 = 25.0;

/// Claim 8: the mean greedy success on C1–C3 at which a seed that decomposes them solves them.
pub const SOLVED: f64 = 0.8;

/// Claim 8: how far below the baseline's share of solving seeds Singh's rules' must lie.
pub const SHARE_GAP: f64 = 0.3;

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
    /// The row's number in the table (`3b` and `8b` are rows the paper's text adds).
    pub id: &'static str,
    /// The claim in a few words (the short table).
    pub short: &'static str,
    /// Where the paper says it, and what.
    pub paper: String,
    /// The measurement in a few words (the short table), and in full.
    pub headline: String,
    pub measured: String,
    pub verdict: Verdict,
    /// How the verdict follows from the measurement.
    pub rule: String,
    /// The row's numbers: (variant, measure, value).
    pub values: Vec<(String, String, f64)>,
}

impl Claim {
    fn new(id: &'static str, short: &'static str, paper: &str, rule: &str) -> Claim {
        Claim {
            id,
            short,
            paper: paper.into(),
            headline: String::new(),
            measured: String::new(),
            verdict: Verdict::NotRun,
            rule: rule.into(),
            values: Vec::new(),
        }
    }

    fn not_run(mut self, preset: &str) -> Claim {
        self.headline = format!("no `{preset}` runs");
        self.measured = format!("no finished runs of the `{preset}` preset in this report");
        self.verdict = Verdict::NotRun;
        self
    }

    fn value(&mut self, variant: &str, measure: &str, value: f64) {
        self.values.push((variant.into(), measure.into(), value));
    }
}

/// "median m [lo, hi] (95 % bootstrap CI), n seeds".
fn median_text(values: &[f64], unit: &str, labels: &[&str]) -> String {
    let e = estimate(values, cell_seed(labels));
    if e.n == 0 {
        return "no seed reached it".into();
    }
    format!("median {:.1}{unit} [{:.1}, {:.1}] (95 % bootstrap CI of the median, {} seeds)", e.median, e.ci_median.lo, e.ci_median.hi, e.n)
}

/// "m (CI lo–hi)", short.
fn median_short(values: &[f64], labels: &[&str]) -> String {
    let e = estimate(values, cell_seed(labels));
    if e.n == 0 {
        return "never".into();
    }
    format!("{} (CI {}–{})", short_number(e.median), short_number(e.ci_median.lo), short_number(e.ci_median.hi))
}

/// A number as a table shows it: whole numbers bare, others to one decimal.
fn short_number(x: f64) -> String {
    if x.fract() == 0.0 {
        format!("{x:.0}")
    } else {
        format!("{x:.1}")
    }
}

/// A p-value as a short table shows it: two decimals from 0.01 up, else its magnitude.
fn p_short(p: f64) -> String {
    if p >= 0.01 {
        format!("{p:.2}")
    } else {
        format!("{p:.0e}")
    }
}

fn fraction(k: usize, n: usize) -> String {
    let w = stats::wilson(k, n, LEVEL);
    format!("{k}/{n} seeds ({:.0} %, Wilson 95 % CI {:.0}–{:.0} %)", 100.0 * k as f64 / n.max(1) as f64, 100.0 * w.lo, 100.0 * w.hi)
}

/// The first table of `preset` with finished seeds.
fn find<'a>(tables: &'a [SeedTable], preset: &str) -> Option<&'a SeedTable> {
    tables.iter().find(|t| t.preset == preset && !t.seeds.is_empty())
}

/// Per seed, the cycle of the last of the measures `prefix…` that `keep` selects (NaN
/// unless all happened), less `offset`.
fn last_event(t: &SeedTable, prefix: &str, keep: impl Fn(&str) -> bool, offset: f64) -> Vec<f64> {
    let cols: Vec<&[f64]> = t.with_prefix(prefix).filter(|(rest, _)| keep(rest)).map(|(_, v)| v).collect();
    (0..t.seeds.len()).map(|i| last_of(cols.iter().map(|c| c[i]).map(|c| c.is_finite().then_some(c - offset)))).collect()
}

const PAPER3: [&str; 3] = ["C1", "C2", "C3"];

/// The claims table over the report's per-seed tables: one function per row, in the
/// table's order.
pub fn claims(tables: &[SeedTable]) -> Vec<Claim> {
    let base = find(tables, "baseline");
    let mut out = vec![claim_1(base), claim_2(base)];
    out.extend(claim_3(base));
    out.extend([claim_4(tables), claim_5(tables), claim_6(tables, base)]);
    out.extend(claims_7_to_9(tables, base));
    out.push(claim_10(base));
    out
}

/// The share `k` of `n` (0 of none).
fn share(k: usize, n: usize) -> f64 {
    k as f64 / n.max(1) as f64
}

/// 1. Gating divergence of the elemental tasks (§7, Figure 5).
fn claim_1(base: Option<&SeedTable>) -> Claim {
    let mut c = Claim::new(
        "1",
        "elemental gating diverges at cycles 50–75",
        "§7, Fig. 5: the gating outputs of the elemental tasks diverge, a particular Q-module selected for each, between cycles 50 and 75",
        "per seed, the last of T1–T3 to diverge (one module ahead by ≥ 1 in s to the end); reproduced if ≥ 90 % of seeds \
            diverge and the median lies in the window 50–75 (scaled to phase 1)",
    );
    match base {
        None => c.not_run("baseline"),
        Some(b) => {
            let scale = b.cycles_elemental as f64 / 200.0;
            let window = (50.0 * scale, 75.0 * scale);
            let v = last_event(b, "divergence_", |rest| !rest.contains('/'), 0.0);
            let k = finite(&v).len();
            let m = stats::median(&finite(&v));
            c.measured = format!("{}; diverged on {}; {}", median_text(&v, "", &["claim1"]), fraction(k, v.len()), window_text(m, window));
            c.headline = format!("cycle {} on {k}/{} seeds", median_short(&v, &["claim1"]), v.len());
            let most = k as f64 >= 0.9 * v.len() as f64;
            c.verdict = Verdict::of(most && (window.0..=window.1).contains(&m), k * 2 >= v.len());
            c.value(&b.variant, "divergence_median", m);
            c.value(&b.variant, "diverged_share", share(k, v.len()));
            c
        }
    }
}

/// 2. Decomposition within ~25 cycles of the composites' introduction (§7).
fn claim_2(base: Option<&SeedTable>) -> Claim {
    let mut c = Claim::new(
        "2",
        "composites' gating diverges within cycles 200–225",
        "§7: after the composites appear, the gating outputs of the composite tasks diverge and the decomposition is learnt \
            within about 25 cycles (cycles 200–225)",
        "per seed that decomposes C1–C3, the cycle (after phase 2 began) by which the gating row of every stage of C1–C3 has \
            diverged (one module ahead by ≥ 1 to the end); reproduced if ≥ 90 % of seeds decompose all and the median lies in \
            the window 0–25 cycles into phase 2, i.e. cycles 200–225 (scaled to phase 2)",
    );
    match base {
        None => c.not_run("baseline"),
        Some(b) => {
            let e = b.cycles_elemental as f64;
            let limit = PHASE2_WINDOW * b.cycles_composite as f64 / 100.0;
            let decomposed: Vec<bool> =
                (0..b.seeds.len()).map(|i| PAPER3.iter().all(|c| b.get(&format!("decomposed_at_{c}"))[i].is_finite())).collect();
            let stages = last_event(b, "divergence_", |rest| PAPER3.iter().any(|c| rest.starts_with(&format!("{c}/"))), e);
            let v: Vec<f64> = stages.iter().zip(&decomposed).map(|(&s, &d)| if d { s } else { f64::NAN }).collect();
            let k = decomposed.iter().filter(|&&d| d).count();
            let m = stats::median(&finite(&v));
            c.measured = format!(
                "every stage's gating diverged {} after the start of phase 2; C1–C3 decomposed on {}; {}",
                median_text(&v, " cycles", &["claim2"]),
                fraction(k, v.len()),
                window_text(m, (0.0, limit))
            );
            c.headline = format!("every stage {} cycles into phase 2; C1–C3 decomposed on {k}/{}", median_short(&v, &["claim2"]), v.len());
            c.verdict = Verdict::of(k as f64 >= 0.9 * v.len() as f64 && m <= limit, k * 2 >= v.len());
            c.value(&b.variant, "stage_divergence_median", m);
            c.value(&b.variant, "decomposed_share", share(k, v.len()));
            c
        }
    }
}

/// 3 and 3b. Successes halve when the composites appear, then recover (§7, Figure 4).
fn claim_3(base: Option<&SeedTable>) -> Vec<Claim> {
    let mut c = Claim::new(
        "3",
        "successes halve, then recover by cycle 225",
        "§7, Fig. 4: when the composites appear, successes per cycle fall to about half, then recover 'in the next 25 cycles' \
            (cycles 200–225), while the gating learns the decomposition",
        "per seed, the success rate of the first phase-2 cycle over the last phase-1 cycle's, and the cycles until it is back \
            to 95 %; reproduced if the median ratio is in 0.4–0.6 and ≥ 90 % of seeds recover within 25 cycles of phase 2 (by \
            cycle 225; scaled), partly if one holds",
    );
    let mut c3b = Claim::new(
        "3b",
        "the recovery takes about 25 cycles",
        "§7, Fig. 4: the paper's one seed recovered over about the 25 cycles after cycle 200 (how long is a fact of its \
            dynamics; claim 3 bounds it)",
        "the median across seeds of the cycles of phase 2 until the successes are back to 95 % of phase 1's last (a seed that \
            never recovers counts as later than any); reproduced if in the band 15–35 cycles (scaled), not reproduced otherwise",
    );
    match base {
        None => vec![c.not_run("baseline"), c3b.not_run("baseline")],
        Some(b) => {
            let e = b.cycles_elemental as f64;
            let scale = b.cycles_composite as f64 / 100.0;
            let (limit, band) = (PHASE2_WINDOW * scale, (RECOVERY_BAND.0 * scale, RECOVERY_BAND.1 * scale));
            let drop = b.get("drop_ratio");
            let ratio = stats::median(&finite(&drop));
            let rec: Vec<f64> = b.get("recovery").iter().map(|&r| r - e).collect();
            let within = rec.iter().filter(|&&r| r <= limit).count();
            let r = estimate(&drop, cell_seed(&["claim3"]));
            c.measured = format!(
                "ratio median {:.2} [{:.2}, {:.2}]; recovered within {limit:.0} cycles of phase 2 on {}",
                r.median,
                r.ci_median.lo,
                r.ci_median.hi,
                fraction(within, rec.len())
            );
            c.headline = format!("ratio {:.2}; recovered by cycle {:.0} on {within}/{}", r.median, e + limit, rec.len());
            let halved = (0.4..=0.6).contains(&ratio);
            let recovered = within as f64 >= 0.9 * rec.len() as f64;
            c.verdict = Verdict::of(halved && recovered, halved || recovered);
            c.value(&b.variant, "drop_ratio_median", ratio);
            c.value(&b.variant, "recovered_share", share(within, rec.len()));

            let m = stats::median(&rec.iter().map(|&r| if r.is_finite() { r } else { f64::INFINITY }).collect::<Vec<_>>());
            c3b.measured = format!("recovery {}; {}", median_text(&rec, " cycles", &["claim3r"]), window_text(m, band));
            c3b.headline = format!("{} cycles, against the paper's ≈ 25", median_short(&rec, &["claim3r"]));
            c3b.verdict = Verdict::of((band.0..=band.1).contains(&m), false);
            c3b.value(&b.variant, "recovery_median", m);
            vec![c, c3b]
        }
    }
}

/// 4. Six modules: only three used (§7, 1).
fn claim_4(tables: &[SeedTable]) -> Claim {
    let mut c = Claim::new(
        "4",
        "six modules: the gating uses three",
        "§7 (1): with six Q-modules the gating selects only three, one per elemental task, and suppresses the other three",
        "per seed, the distinct modules that lead any (task, augm) row of the gating at the last cycle, with the elemental \
            tasks on distinct modules; reproduced if exactly 3 on ≥ 90 % of seeds",
    );
    match find(tables, "six-modules") {
        None => c.not_run("six-modules"),
        Some(t) => {
            let used = t.get("modules_used");
            let n = t.seeds.len();
            let three = used.iter().filter(|&&m| m == 3.0).count();
            let dist: Vec<String> = (1..=6).map(|m| format!("{m}: {}", used.iter().filter(|&&u| u == m as f64).count())).collect();
            c.measured = format!("exactly three used on {}; seeds by modules used {}", fraction(three, n), dist.join(", "));
            c.headline = format!("{three}/{n}");
            c.verdict = Verdict::of(three as f64 >= 0.9 * n as f64, three * 2 >= n);
            c.value(&t.variant, "three_share", share(three, n));
            c
        }
    }
}

/// 5. Twelve composites within 100 cycles (§7, 2).
fn claim_5(tables: &[SeedTable]) -> Claim {
    let mut c = Claim::new(
        "5",
        "all twelve composites decomposed within 100 cycles",
        "§7 (2): all twelve composites are decomposed within 100 cycles",
        "per seed, whether all twelve are decomposed by the end of phase 2 (100 cycles at the paper's scale); reproduced on ≥ \
            90 % of seeds",
    );
    match find(tables, "twelve-composites") {
        None => c.not_run("twelve-composites"),
        Some(t) => {
            let e = t.cycles_elemental as f64;
            let limit = 100.0 * t.cycles_composite as f64 / 100.0;
            let v = last_event(t, "decomposed_at_", |_| true, e);
            let k = v.iter().filter(|&&x| x <= limit).count();
            c.measured = format!(
                "all twelve on {}; the last of them {}",
                fraction(k, v.len()),
                median_text(&v, " cycles after phase 2 began", &["claim5"])
            );
            c.headline = format!("{k}/{}", v.len());
            c.verdict = Verdict::of(k as f64 >= 0.9 * v.len() as f64, k * 2 >= v.len());
            c.value(&t.variant, "all_decomposed_share", share(k, v.len()));
            c
        }
    }
}

/// 6. Sensor noise: fewer successes, decomposition intact (§7, 3).
fn claim_6(tables: &[SeedTable], base: Option<&SeedTable>) -> Claim {
    let mut c = Claim::new(
        "6",
        "sensor noise: fewer successes, decomposition kept",
        "§7 (3): with sensor noise σ_N = 0.125 the successes per cycle fall, but the gating still decomposes the tasks",
        "the success rate at the end of phase 1 and at the last cycle against the baseline (Mann–Whitney, two-sided, p < 0.05, \
            lower), and C1–C3 decomposed on ≥ 90 % of seeds; reproduced if both parts hold, partly if one",
    );
    match (base, find(tables, "noise")) {
        (Some(b), Some(t)) => {
            let (e, end) = (b.cycles_elemental, b.cycles_elemental + b.cycles_composite);
            let at = |t: &SeedTable, k: u32| finite(&t.get(&format!("success_at_{k}")));
            let (b1, n1) = (at(b, e), at(t, e));
            let (b2, n2) = (at(b, end), at(t, end));
            let t1 = stats::mann_whitney(&n1, &b1);
            let t2 = stats::mann_whitney(&n2, &b2);
            let fell = t1.p < 0.05 && stats::median(&n1) < stats::median(&b1) && t2.p < 0.05 && stats::median(&n2) < stats::median(&b2);
            let d = t.all_decomposed();
            let k = d.iter().filter(|&&x| x == 1.0).count();
            c.measured = format!(
                "success rate at cycle {e}: {:.3} vs {:.3} (medians, noise vs baseline; MWU p = {:.2e}, rank-biserial {:.2}); \
                    at cycle {end}: {:.3} vs {:.3} (p = {:.2e}); all decomposed on {}",
                stats::median(&n1),
                stats::median(&b1),
                t1.p,
                stats::rank_biserial(&n1, &b1),
                stats::median(&n2),
                stats::median(&b2),
                t2.p,
                fraction(k, d.len())
            );
            c.headline = format!(
                "{:.2} vs {:.2} at cycle {end} (MWU p = {}); {k}/{} decomposed",
                stats::median(&n2),
                stats::median(&b2),
                p_short(t2.p),
                d.len()
            );
            let intact = k as f64 >= 0.9 * d.len() as f64;
            c.verdict = if smallest_p(n1.len(), b1.len()) >= 0.05 && !fell {
                Verdict::Inconclusive
            } else {
                Verdict::of(fell && intact, fell || intact)
            };
            c.value(&t.variant, &format!("success_at_{end}_median"), stats::median(&n2));
            c.value(&b.variant, &format!("success_at_{end}_median"), stats::median(&b2));
            c.value(&t.variant, "mwu_p", t2.p);
            c.value(&t.variant, "decomposed_share", share(k, d.len()));
            c
        }
        (None, _) => c.not_run("baseline"),
        _ => c.not_run("noise"),
    }
}

/// 7–9. The paper's own comparisons: all tasks from the start, Singh's rules (in the
fn claims_7_to_9(tables: &[SeedTable], base: Option<&SeedTable>) -> Vec<Claim> {
    // paper's schedule and in Singh's setting), monolithic.
    let greedy_rule = "greedy success on C1–C3 (mean per seed) against the baseline: reproduced if lower with Mann–Whitney p < \
        0.05 and a median gap ≥ 0.2, partly if lower with p < 0.05 only";
    let solve_rule = "per seed, C1–C3 solved: decomposed at the end with mean greedy success ≥ 0.8; reproduced if the share of \
        seeds that solve them is ≥ 0.3 below the baseline's with Fisher's exact test p < 0.05 (two-sided, Holm-adjusted across \
        rows 8 and 8b), partly if lower with p < 0.05 only; the greedy success and its Mann–Whitney test are a second statistic";
    let comparisons: [(&'static str, &'static str, &'static str, &str, &str); 4] = [
        (
            "7",
            "all-tasks",
            "all six tasks from the start fail",
            "§6.3: with all six tasks presented from the start, 'we could not achieve reliable learning and task decomposition'",
            greedy_rule,
        ),
        (
            "8",
            "singh-rules",
            "Singh's rules fail on composites",
            "§3.2: Singh's rules (Eqs. 8–10 at every step for every part) were 'unsatisfactory in the case of composite tasks'; \
             the paper's changes 'facilitate more robust learning'",
            solve_rule,
        ),
        (
            "8b",
            "singh-all-tasks",
            "Singh's rules in Singh's setting fail",
            "§6.3: in Singh's setting, all six tasks from the start, 'even with the modifications described in Section 3.2, we \
             could not achieve reliable learning' (here without them)",
            solve_rule,
        ),
        (
            "9",
            "monolithic",
            "a monolithic architecture is not feasible",
            "§9: a monolithic (one-for-one) architecture 'is not feasible for tasks with a large state space and long action \
             sequences'",
            greedy_rule,
        ),
    ];
    let solved = |t: &SeedTable| -> Vec<bool> {
        let g = t.mean_greedy(&PAPER3);
        t.decomposed(&PAPER3).iter().zip(g.iter().chain(std::iter::repeat(&f64::NAN))).map(|(&d, &g)| d && g >= SOLVED).collect()
    };
    // Fisher's p of rows 8 and 8b, Holm-adjusted together.
    let fisher: Vec<(usize, usize, usize, usize, f64)> = comparisons[1..3]
        .iter()
        .filter_map(|(_, preset, ..)| {
            let (b, t) = (base?, find(tables, preset)?);
            let (kb, ko) = (solved(b).iter().filter(|&&s| s).count(), solved(t).iter().filter(|&&s| s).count());
            Some((ko, t.seeds.len(), kb, b.seeds.len(), stats::fisher_exact(ko, t.seeds.len(), kb, b.seeds.len())))
        })
        .collect();
    let holm = stats::holm(&fisher.iter().map(|f| f.4).collect::<Vec<_>>());
    let mut fisher_at = 0;
    let mut out = Vec::new();
    for (id, preset, short, paper, rule) in comparisons {
        let mut c = Claim::new(id, short, paper, rule);
        let by_share = rule == solve_rule;
        out.push(match (base, find(tables, preset)) {
            (Some(b), Some(t)) => {
                let (bg, og) = (finite(&b.mean_greedy(&PAPER3)), finite(&t.mean_greedy(&PAPER3)));
                let mwu = stats::mann_whitney(&og, &bg);
                let gap = stats::median(&bg) - stats::median(&og);
                let dec = t.all_decomposed();
                let decomposed = if dec.is_empty() {
                    "no gating to decompose with".to_string()
                } else {
                    format!("all decomposed on {}", fraction(dec.iter().filter(|&&x| x == 1.0).count(), dec.len()))
                };
                let steps = stats::median(&finite(&t.get("agent_steps"))) / stats::median(&finite(&b.get("agent_steps")));
                let greedy = format!(
                    "C1–C3 greedy success median {:.3} vs the baseline's {:.3} (MWU p = {:.2e}, rank-biserial {:.2}, {} vs {} seeds)",
                    stats::median(&og),
                    stats::median(&bg),
                    mwu.p,
                    stats::rank_biserial(&og, &bg),
                    og.len(),
                    bg.len()
                );
                c.value(&t.variant, "greedy_C1-C3_median", stats::median(&og));
                c.value(&b.variant, "greedy_C1-C3_median", stats::median(&bg));
                c.value(&t.variant, "mwu_p", mwu.p);
                if by_share {
                    let (ko, no, kb, nb, p) = fisher[fisher_at];
                    let adjusted = holm[fisher_at];
                    fisher_at += 1;
                    let (so, sb) = (share(ko, no), share(kb, nb));
                    c.measured = format!(
                        "C1–C3 solved (decomposed, greedy ≥ {SOLVED}) on {ko}/{no} seeds against the baseline's {kb}/{nb} \
                            (Fisher p = {p:.2e}, Holm {adjusted:.2e}); {greedy}; {decomposed}; agent steps {steps:.2}× the \
                            baseline's"
                    );
                    c.headline = format!(
                        "C1–C3 solved on {ko}/{no} vs {kb}/{nb} (Fisher p = {}); greedy {:.2} vs {:.2}",
                        p_short(p),
                        stats::median(&og),
                        stats::median(&bg)
                    );
                    let lower = adjusted < 0.05 && so < sb;
                    c.verdict =
                        if smallest_p(no, nb) >= 0.05 { Verdict::Inconclusive } else { Verdict::of(lower && sb - so >= SHARE_GAP, lower) };
                    c.value(&t.variant, "solved_share", so);
                    c.value(&b.variant, "solved_share", sb);
                    c.value(&t.variant, "fisher_p", p);
                    c.value(&t.variant, "fisher_p_holm", adjusted);
                } else {
                    let dec_short = if dec.is_empty() {
                        String::new()
                    } else {
                        format!("; {}/{} decomposed", dec.iter().filter(|&&x| x == 1.0).count(), dec.len())
                    };
                    c.measured = format!("{greedy}; {decomposed}; agent steps {steps:.2}× the baseline's");
                    c.headline = format!("C1–C3 greedy {:.2} vs {:.2}{dec_short}", stats::median(&og), stats::median(&bg));
                    let lower = mwu.p < 0.05 && gap > 0.0;
                    c.verdict = if smallest_p(og.len(), bg.len()) >= 0.05 {
                        Verdict::Inconclusive
                    } else {
                        Verdict::of(lower && gap >= 0.2, lower)
                    };
                }
                c
            }
            (None, _) => c.not_run("baseline"),
            _ => c.not_run(preset),
        });
    }
    out
}

/// 10. Figure 4's phase 1: successes rise through it (§7, Fig. 4).
fn claim_10(base: Option<&SeedTable>) -> Claim {
    let mut c = Claim::new(
        "10",
        "Fig. 4: successes rise through phase 1",
        "§7, Fig. 4: the successes per cycle rise through phase 1 as the Q-modules learn and the gating outputs diverge",
        "the median across seeds of the success rate of every phase-1 cycle, and its deepest fall below its running peak; \
            reproduced if that fall is ≤ 10 % of the curve's maximum, partly if ≤ 20 %",
    );
    match base {
        None => c.not_run("baseline"),
        Some(b) => {
            let (dip, at) = deepest_dip(&b.median_phase1());
            let per_seed: Vec<f64> = b.phase1_rates.iter().map(|r| deepest_dip(r).0).collect();
            c.measured = format!(
                "the median curve's deepest fall {:.0} % of its maximum (at cycle {at}); each seed's own curve: {}",
                100.0 * dip,
                median_text(&per_seed.iter().map(|d| 100.0 * d).collect::<Vec<_>>(), " %", &["claim10"])
            );
            c.headline = format!("the median curve falls {:.0} % of its maximum", 100.0 * dip);
            c.verdict = Verdict::of(dip <= DIP, dip <= 2.0 * DIP);
            c.value(&b.variant, "phase1_dip", dip);
            c
        }
    }
}

/// `claims.csv`'s text: `claim,verdict,variant,measure,value`, every row's numbers (empty
/// for NaN) with its verdict; a row with no numbers (not run) is one line with empty cells.
pub fn claims_csv(claims: &[Claim]) -> String {
    let mut out = String::from("claim,verdict,variant,measure,value\n");
    for c in claims {
        let verdict = c.verdict.text();
        if c.values.is_empty() {
            out += &format!("{},{verdict},,,\n", c.id);
        }
        for (variant, measure, v) in &c.values {
            let v = if v.is_nan() { String::new() } else { format!("{v}") };
            out += &format!("{},{verdict},{variant},{measure},{v}\n", c.id);
        }
    }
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
