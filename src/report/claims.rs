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
//!   below the baseline's, by Fisher's exact test. This counts both ways of failing (no
//!   decomposition, or one that performs badly); greedy success is bimodal across seeds, so
//!   its Mann–Whitney test stays in the row as a second statistic only;
//! - claim 9 (a monolithic architecture "is not feasible") per composite: for each of C1,
//!   C2, C3 the share of seeds with greedy success ≥ [`SOLVED`] on it against the
//!   baseline's; reproduced if lower (by [`SHARE_GAP`], Fisher) on all three, partly on one
//!   or two, and the cell names where it holds;
//! - row 8b is a *finding*, not a claim: Singh's rules in his own setting
//!   (`singh-all-tasks`: every task from the start), which §6.3 implies but does not state,
//!   beside the baseline and beside the paper's rules in that setting (`all-tasks`). Its
//!   verdict cell says in words what the two Fisher tests show; it is never counted among
//!   the reproduced claims.
//!
//! The six Fisher tests (claim 8's, claim 9's three, 8b's two) are Holm-adjusted together.
//! Every row shows its margin: how many seeds could change, each to the outcome that moves
//! the row's measure most (an extreme, or into the rule's window), before its verdict
//! changes. These rules are pre-registered (`experiments/records/PREREGISTRATION.md`
//! quotes each row's rule text, and a test holds the two equal).
//!
//! Each row also gives its numbers as data (`claims.csv`: claim, verdict, variant, measure,
//! value).

use super::evidence::{cell_seed, deepest_dip, estimate, finite, LEVEL};
use super::table::SeedTable;
use crate::stats;
use crate::summary::column;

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
    /// A row that states a finding, not a claim of the paper: never counted among them; its
    /// cell is the row's words ([`Claim::verdict_cell`]).
    Finding,
}

impl Verdict {
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Partly => "partly",
            Verdict::Not => "not reproduced",
            Verdict::Inconclusive => "inconclusive (too few seeds)",
            Verdict::NotRun => "not run",
            Verdict::Finding => "finding",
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
    /// The row's number in the table (`3b` is a row the paper's text adds, `8b` a finding beside the claims).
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
    /// A finding's verdict in words (empty for a claim).
    pub finding: String,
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
            finding: String::new(),
        }
    }

    /// The verdict as the tables print it: a claim's verdict, or a finding's words.
    pub fn verdict_cell(&self) -> String {
        match self.verdict {
            Verdict::Finding => format!("finding: {}", self.finding),
            v => v.text().to_string(),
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

/// A per-seed measure a row's verdict reads, the most extreme outcomes a seed could have
/// either way (NaN, where it is one of them, is "never": later than any cycle), and for a
/// rule with a window, a value inside it (a seed moved into a window can change a verdict
/// that no extreme changes).
struct Measure {
    values: Vec<f64>,
    low: f64,
    high: f64,
    inside: Option<f64>,
}

impl Measure {
    fn new(values: Vec<f64>, low: f64, high: f64) -> Measure {
        Measure { values, low, high, inside: None }
    }

    /// The measure of a rule with the window `window`.
    fn window(self, window: (f64, f64)) -> Measure {
        Measure { inside: Some(0.5 * (window.0 + window.1)), ..self }
    }

    /// Per-seed booleans as a measure of 0s and 1s.
    fn flags(flags: &[bool]) -> Measure {
        Measure::new(flags.iter().map(|&f| f as u8 as f64).collect(), 0.0, 1.0)
    }

    /// The values with `j` seeds moved to `to`: `up`, the lowest `j`; down, the highest `j`
    /// (a NaN counting highest).
    fn moved(&self, j: usize, up: bool, to: f64) -> Vec<f64> {
        let key = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
        let mut order: Vec<usize> = (0..self.values.len()).collect();
        order.sort_by(|&a, &b| key(self.values[a]).total_cmp(&key(self.values[b])));
        if !up {
            order.reverse();
        }
        let mut v = self.values.clone();
        for &i in order.iter().take(j) {
            v[i] = to;
        }
        v
    }
}

/// The row's margin: how many seeds could change (one measure at a time, each seed to the
/// extreme that moves the measure most, or into its window) before `judge` says other than it says of the
/// measures as they are. `None` when no change of every seed of a measure would.
fn seeds_to_spare<T: PartialEq>(measures: &[Measure], judge: impl Fn(&[Vec<f64>]) -> T) -> Option<usize> {
    let now: Vec<Vec<f64>> = measures.iter().map(|m| m.values.clone()).collect();
    let verdict = judge(&now);
    let most = measures.iter().map(|m| m.values.len()).max().unwrap_or(0);
    (1..=most)
        .find(|&j| {
            measures.iter().enumerate().any(|(k, m)| {
                j <= m.values.len()
                    && [(true, m.high), (false, m.low)].into_iter().chain(m.inside.into_iter().flat_map(|v| [(true, v), (false, v)])).any(
                        |(up, to)| {
                            let mut changed = now.clone();
                            changed[k] = m.moved(j, up, to);
                            judge(&changed) != verdict
                        },
                    )
            })
        })
        .map(|j| j - 1)
}

/// The margin as a table cell says it, and records it in the row's numbers.
fn margin_text(c: &mut Claim, variant: &str, spare: Option<usize>) -> String {
    c.value(variant, "seeds_to_spare", spare.map_or(f64::NAN, |s| s as f64));
    match spare {
        Some(1) => "1 seed to spare".to_string(),
        Some(s) => format!("{s} seeds to spare"),
        None => "no change of seeds changes it".to_string(),
    }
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
            let v = last_event(b, column::DIVERGENCE, |rest| !rest.contains('/'), 0.0);
            let judge = |m: &[Vec<f64>]| {
                let (k, median) = (finite(&m[0]).len(), stats::median(&finite(&m[0])));
                Verdict::of(k as f64 >= 0.9 * m[0].len() as f64 && (window.0..=window.1).contains(&median), k * 2 >= m[0].len())
            };
            let k = finite(&v).len();
            let m = stats::median(&finite(&v));
            c.verdict = judge(std::slice::from_ref(&v));
            let spare = margin_text(&mut c, &b.variant, seeds_to_spare(&[Measure::new(v.clone(), 0.0, f64::NAN).window(window)], judge));
            c.measured =
                format!("{}; diverged on {}; {}; {spare}", median_text(&v, "", &["claim1"]), fraction(k, v.len()), window_text(m, window));
            c.headline = format!("cycle {} on {k}/{} seeds; {spare}", median_short(&v, &["claim1"]), v.len());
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
                (0..b.seeds.len()).map(|i| PAPER3.iter().all(|c| b.get(&column::of(column::DECOMPOSED_AT, c))[i].is_finite())).collect();
            let stages = last_event(b, column::DIVERGENCE, |rest| PAPER3.iter().any(|c| rest.starts_with(&format!("{c}/"))), e);
            let v: Vec<f64> = stages.iter().zip(&decomposed).map(|(&s, &d)| if d { s } else { f64::NAN }).collect();
            let k = decomposed.iter().filter(|&&d| d).count();
            let m = stats::median(&finite(&v));
            // A seed that decomposes has every stage's divergence (the measure is NaN exactly
            // where it does not).
            let judge = |m: &[Vec<f64>]| {
                let (k, median) = (finite(&m[0]).len(), stats::median(&finite(&m[0])));
                Verdict::of(k as f64 >= 0.9 * m[0].len() as f64 && median <= limit, k * 2 >= m[0].len())
            };
            let spare = margin_text(&mut c, &b.variant, seeds_to_spare(&[Measure::new(v.clone(), 0.0, f64::NAN)], judge));
            c.verdict = judge(std::slice::from_ref(&v));
            c.measured = format!(
                "every stage's gating diverged {} after the start of phase 2; C1–C3 decomposed on {}; {}; {spare}",
                median_text(&v, " cycles", &["claim2"]),
                fraction(k, v.len()),
                window_text(m, (0.0, limit))
            );
            c.headline =
                format!("every stage {} cycles into phase 2; C1–C3 decomposed on {k}/{}; {spare}", median_short(&v, &["claim2"]), v.len());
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
            let drop = b.get(column::DROP_RATIO);
            let ratio = stats::median(&finite(&drop));
            let rec: Vec<f64> = b.get(column::RECOVERY).iter().map(|&r| r - e).collect();
            let within = rec.iter().filter(|&&r| r <= limit).count();
            let r = estimate(&drop, cell_seed(&["claim3"]));
            let judge = |m: &[Vec<f64>]| {
                let halved = (0.4..=0.6).contains(&stats::median(&finite(&m[0])));
                let recovered = m[1].iter().filter(|&&r| r <= limit).count() as f64 >= 0.9 * m[1].len() as f64;
                Verdict::of(halved && recovered, halved || recovered)
            };
            let measures = [Measure::new(drop.clone(), 0.0, 1.0).window((0.4, 0.6)), Measure::new(rec.clone(), 0.0, f64::NAN)];
            c.verdict = judge(&[drop.clone(), rec.clone()]);
            let spare = margin_text(&mut c, &b.variant, seeds_to_spare(&measures, judge));
            c.measured = format!(
                "ratio median {:.2} [{:.2}, {:.2}]; recovered within {limit:.0} cycles of phase 2 on {}; {spare}",
                r.median,
                r.ci_median.lo,
                r.ci_median.hi,
                fraction(within, rec.len())
            );
            c.headline = format!("ratio {:.2}; recovered by cycle {:.0} on {within}/{}; {spare}", r.median, e + limit, rec.len());
            c.value(&b.variant, "drop_ratio_median", ratio);
            c.value(&b.variant, "recovered_share", share(within, rec.len()));

            let never_last =
                |v: &[f64]| stats::median(&v.iter().map(|&r| if r.is_finite() { r } else { f64::INFINITY }).collect::<Vec<_>>());
            let m = never_last(&rec);
            let judge = |m: &[Vec<f64>]| Verdict::of((band.0..=band.1).contains(&never_last(&m[0])), false);
            let spare = margin_text(&mut c3b, &b.variant, seeds_to_spare(&[Measure::new(rec.clone(), 0.0, f64::NAN).window(band)], judge));
            c3b.verdict = judge(std::slice::from_ref(&rec));
            c3b.measured = format!("recovery {}; {}; {spare}", median_text(&rec, " cycles", &["claim3r"]), window_text(m, band));
            c3b.headline = format!("{} cycles, against the paper's ≈ 25; {spare}", median_short(&rec, &["claim3r"]));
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
            let used = t.get(column::MODULES_USED);
            let n = t.seeds.len();
            let three = used.iter().filter(|&&m| m == 3.0).count();
            let dist: Vec<String> = (1..=6).map(|m| format!("{m}: {}", used.iter().filter(|&&u| u == m as f64).count())).collect();
            let judge = |m: &[Vec<f64>]| {
                let k = m[0].iter().filter(|&&x| x == 1.0).count();
                Verdict::of(k as f64 >= 0.9 * m[0].len() as f64, k * 2 >= m[0].len())
            };
            let flags = Measure::flags(&used.iter().map(|&m| m == 3.0).collect::<Vec<_>>());
            c.verdict = judge(std::slice::from_ref(&flags.values));
            let spare = margin_text(&mut c, &t.variant, seeds_to_spare(&[flags], judge));
            c.measured = format!("exactly three used on {}; seeds by modules used {}; {spare}", fraction(three, n), dist.join(", "));
            c.headline = format!("{three}/{n}; {spare}");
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
            let v = last_event(t, column::DECOMPOSED_AT, |_| true, e);
            let k = v.iter().filter(|&&x| x <= limit).count();
            let judge = |m: &[Vec<f64>]| {
                let k = m[0].iter().filter(|&&x| x == 1.0).count();
                Verdict::of(k as f64 >= 0.9 * m[0].len() as f64, k * 2 >= m[0].len())
            };
            let flags = Measure::flags(&v.iter().map(|&x| x <= limit).collect::<Vec<_>>());
            c.verdict = judge(std::slice::from_ref(&flags.values));
            let spare = margin_text(&mut c, &t.variant, seeds_to_spare(&[flags], judge));
            c.measured = format!(
                "all twelve on {}; the last of them {}; {spare}",
                fraction(k, v.len()),
                median_text(&v, " cycles after phase 2 began", &["claim5"])
            );
            c.headline = format!("{k}/{}; {spare}", v.len());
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
            let at = |t: &SeedTable, k: u32| finite(&t.get(&column::of(column::SUCCESS_AT, k)));
            let (b1, n1) = (at(b, e), at(t, e));
            let (b2, n2) = (at(b, end), at(t, end));
            let t1 = stats::mann_whitney(&n1, &b1);
            let t2 = stats::mann_whitney(&n2, &b2);
            let fell = t1.p < 0.05 && stats::median(&n1) < stats::median(&b1) && t2.p < 0.05 && stats::median(&n2) < stats::median(&b2);
            let d = t.all_decomposed();
            let k = d.iter().filter(|&&x| x == 1.0).count();
            let judge = |m: &[Vec<f64>]| {
                let lower = |a: &[f64], b: &[f64]| stats::mann_whitney(a, b).p < 0.05 && stats::median(a) < stats::median(b);
                let fell = lower(&m[0], &m[1]) && lower(&m[2], &m[3]);
                let intact = m[4].iter().filter(|&&x| x == 1.0).count() as f64 >= 0.9 * m[4].len() as f64;
                if smallest_p(m[0].len(), m[1].len()) >= 0.05 && !fell {
                    Verdict::Inconclusive
                } else {
                    Verdict::of(fell && intact, fell || intact)
                }
            };
            let rates = |v: &[f64]| Measure::new(v.to_vec(), 0.0, 1.0);
            let measures = [rates(&n1), rates(&b1), rates(&n2), rates(&b2), Measure::new(d.clone(), 0.0, 1.0)];
            debug_assert!(
                fell == (t1.p < 0.05 && t2.p < 0.05 && stats::median(&n1) < stats::median(&b1) && stats::median(&n2) < stats::median(&b2))
            );
            c.verdict = judge(&measures.iter().map(|m| m.values.clone()).collect::<Vec<_>>());
            let spare = margin_text(&mut c, &t.variant, seeds_to_spare(&measures, judge));
            c.measured = format!(
                "success rate at cycle {e}: {:.3} vs {:.3} (medians, noise vs baseline; MWU p = {:.2e}, rank-biserial {:.2}); \
                    at cycle {end}: {:.3} vs {:.3} (p = {:.2e}); all decomposed on {}; {spare}",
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
                "{:.2} vs {:.2} at cycle {end} (MWU p = {}); {k}/{} decomposed; {spare}",
                stats::median(&n2),
                stats::median(&b2),
                p_short(t2.p),
                d.len()
            );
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

/// Per seed, whether it solves C1–C3: decomposed at the end with mean greedy success ≥
/// [`SOLVED`] (false for a seed without a greedy figure).
fn solved(t: &SeedTable) -> Vec<bool> {
    let g = t.mean_greedy(&PAPER3);
    t.decomposed(&PAPER3).iter().zip(g.iter().chain(std::iter::repeat(&f64::NAN))).map(|(&d, &g)| d && g >= SOLVED).collect()
}

/// Per seed, whether its greedy success on composite `c` is ≥ [`SOLVED`].
fn solves(t: &SeedTable, c: &str) -> Vec<bool> {
    t.get(&column::of(column::GREEDY, c)).iter().map(|&g| g >= SOLVED).collect()
}

/// A Fisher test of the table: `k`/`n` seeds of a variant against `k_ref`/`n_ref` of the
/// one it is compared with; `p` raw, `holm` adjusted across every test of the table.
#[derive(Clone, Copy, Debug)]
struct Shares {
    k: usize,
    n: usize,
    k_ref: usize,
    n_ref: usize,
    p: f64,
    holm: f64,
}

impl Shares {
    fn of(other: &[bool], reference: &[bool]) -> Shares {
        let count = |v: &[bool]| v.iter().filter(|&&s| s).count();
        let (k, n, k_ref, n_ref) = (count(other), other.len(), count(reference), reference.len());
        Shares { k, n, k_ref, n_ref, p: stats::fisher_exact(k, n, k_ref, n_ref), holm: f64::NAN }
    }

    /// Lower by the rule of claims 8 and 9: at least [`SHARE_GAP`] below, adjusted p < 0.05.
    fn lower(&self) -> bool {
        self.holm < 0.05 && share(self.k_ref, self.n_ref) - share(self.k, self.n) >= SHARE_GAP
    }

    /// Whether any difference could reach p < 0.05 at these counts of seeds.
    fn decidable(&self) -> bool {
        smallest_p(self.n, self.n_ref) < 0.05
    }

    fn text(&self) -> String {
        format!("{}/{} against {}/{} (Fisher p = {:.2e}, Holm {:.2e})", self.k, self.n, self.k_ref, self.n_ref, self.p, self.holm)
    }
}

/// The Fisher tests the table reports, in this order, Holm-adjusted together: claim 8's,
/// claim 9's on C1, C2 and C3, and 8b's against the baseline and against `all-tasks`.
fn fisher_family(tables: &[SeedTable], base: Option<&SeedTable>) -> [Option<Shares>; 6] {
    let (singh, mono, all, original) =
        (find(tables, "singh-rules"), find(tables, "monolithic"), find(tables, "all-tasks"), find(tables, "singh-all-tasks"));
    let pair = |a: Option<&SeedTable>, b: Option<&SeedTable>, f: &dyn Fn(&SeedTable) -> Vec<bool>| Some(Shares::of(&f(a?), &f(b?)));
    let mut family = [
        pair(singh, base, &solved),
        pair(mono, base, &|t| solves(t, "C1")),
        pair(mono, base, &|t| solves(t, "C2")),
        pair(mono, base, &|t| solves(t, "C3")),
        pair(original, base, &solved),
        pair(original, all, &solved),
    ];
    let present: Vec<usize> = (0..family.len()).filter(|&i| family[i].is_some()).collect();
    let holm = stats::holm(&present.iter().map(|&i| family[i].expect("present").p).collect::<Vec<_>>());
    for (&i, h) in present.iter().zip(holm) {
        if let Some(f) = &mut family[i] {
            f.holm = h;
        }
    }
    family
}

/// The Holm-adjusted p of every test of `family` with the raw p of test `i` replaced by `p`
/// for each `(i, p)` of `raw` (how a row's margin re-judges a changed count).
fn adjusted(family: &[Option<Shares>; 6], raw: &[(usize, f64)]) -> [f64; 6] {
    let ps: Vec<(usize, f64)> =
        (0..6).filter_map(|i| family[i].map(|f| (i, raw.iter().find(|(j, _)| *j == i).map_or(f.p, |&(_, p)| p)))).collect();
    let holm = stats::holm(&ps.iter().map(|&(_, p)| p).collect::<Vec<_>>());
    let mut out = [f64::NAN; 6];
    for (&(i, _), h) in ps.iter().zip(holm) {
        out[i] = h;
    }
    out
}

/// Counts of 1s in a flags measure, and its length.
fn count(flags: &[f64]) -> (usize, usize) {
    (flags.iter().filter(|&&x| x == 1.0).count(), flags.len())
}

/// The comparison's greedy statistics on C1–C3 against the baseline's, as text (the values
/// recorded in the row's numbers).
fn greedy_against(t: &SeedTable, b: &SeedTable, c: &mut Claim) -> String {
    let (bg, og) = (finite(&b.mean_greedy(&PAPER3)), finite(&t.mean_greedy(&PAPER3)));
    let mwu = stats::mann_whitney(&og, &bg);
    let text = format!(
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
    text
}

/// "all decomposed on k/n seeds (…)", or that the variant has no gating.
fn decomposed_text(t: &SeedTable) -> String {
    let dec = t.all_decomposed();
    if dec.is_empty() {
        "no gating to decompose with".to_string()
    } else {
        format!("all decomposed on {}", fraction(dec.iter().filter(|&&x| x == 1.0).count(), dec.len()))
    }
}

/// The comparison's agent steps against the baseline's (medians).
fn steps_ratio(t: &SeedTable, b: &SeedTable) -> f64 {
    stats::median(&finite(&t.get(column::AGENT_STEPS))) / stats::median(&finite(&b.get(column::AGENT_STEPS)))
}

/// Rows 7–9 and 8b: the paper's own comparisons — all tasks from the start (7), Singh's rules
/// (8), the monolithic architecture (9) — and a finding beside them: Singh's rules in his
/// own setting (8b).
fn claims_7_to_9(tables: &[SeedTable], base: Option<&SeedTable>) -> Vec<Claim> {
    let family = fisher_family(tables, base);
    vec![claim_7(tables, base), claim_8(tables, base, &family), finding_8b(tables, base, &family), claim_9(tables, base, &family)]
}

/// 7. All six tasks from the start fail (§6.3).
fn claim_7(tables: &[SeedTable], base: Option<&SeedTable>) -> Claim {
    let mut c = Claim::new(
        "7",
        "all six tasks from the start fail",
        "§6.3: with all six tasks presented from the start, 'we could not achieve reliable learning and task decomposition'",
        "greedy success on C1–C3 (mean per seed) against the baseline: reproduced if lower with Mann–Whitney p < 0.05 and a \
            median gap ≥ 0.2, partly if lower with p < 0.05 only",
    );
    match (base, find(tables, "all-tasks")) {
        (Some(b), Some(t)) => {
            let greedy = greedy_against(t, b, &mut c);
            let dec = t.all_decomposed();
            let dec_short = format!("; {}/{} decomposed", dec.iter().filter(|&&x| x == 1.0).count(), dec.len());
            c.measured = format!("{greedy}; {}; agent steps {:.2}× the baseline's", decomposed_text(t), steps_ratio(t, b));
            let (og, bg) = (stats::median(&finite(&t.mean_greedy(&PAPER3))), stats::median(&finite(&b.mean_greedy(&PAPER3))));
            c.headline = format!("C1–C3 greedy {og:.2} vs {bg:.2}{dec_short}");
            let judge = |m: &[Vec<f64>]| {
                let gap = stats::median(&m[1]) - stats::median(&m[0]);
                let lower = stats::mann_whitney(&m[0], &m[1]).p < 0.05 && gap > 0.0;
                if smallest_p(m[0].len(), m[1].len()) >= 0.05 {
                    Verdict::Inconclusive
                } else {
                    Verdict::of(lower && gap >= 0.2, lower)
                }
            };
            let greedy = |t: &SeedTable| Measure::new(finite(&t.mean_greedy(&PAPER3)), 0.0, 1.0);
            let measures = [greedy(t), greedy(b)];
            c.verdict = judge(&[measures[0].values.clone(), measures[1].values.clone()]);
            let spare = margin_text(&mut c, &t.variant, seeds_to_spare(&measures, judge));
            c.measured += &format!("; {spare}");
            c.headline += &format!("; {spare}");
            c
        }
        (None, _) => c.not_run("baseline"),
        _ => c.not_run("all-tasks"),
    }
}

/// Claim 8: Singh's rules fail on composites (§3.2), as a claim about reliability, the
/// share of seeds that solve C1–C3.
fn claim_8(tables: &[SeedTable], base: Option<&SeedTable>, family: &[Option<Shares>; 6]) -> Claim {
    let fisher = family[0];
    let mut c = Claim::new(
        "8",
        "Singh's rules fail on composites",
        "§3.2: Singh's rules (Eqs. 8–10 at every step for every part) were 'unsatisfactory in the case of composite tasks'; \
            the paper's changes 'facilitate more robust learning'",
        "per seed, C1–C3 solved: decomposed at the end with mean greedy success ≥ 0.8; reproduced if the share of seeds that \
            solve them is ≥ 0.3 below the baseline's with Fisher's exact test p < 0.05 (two-sided, Holm-adjusted across every \
            Fisher test of the table: claim 8's, claim 9's three and 8b's two), partly if lower with p < 0.05 only; the greedy \
            success and its Mann–Whitney test are a second statistic",
    );
    match (base, find(tables, "singh-rules"), fisher) {
        (Some(b), Some(t), Some(f)) => {
            let greedy = greedy_against(t, b, &mut c);
            let (so, sb) = (share(f.k, f.n), share(f.k_ref, f.n_ref));
            c.measured = format!(
                "C1–C3 solved (decomposed, greedy ≥ {SOLVED}) on {}/{} seeds against the baseline's {}/{} (Fisher p = {:.2e}, \
                    Holm {:.2e}); {greedy}; {}; agent steps {:.2}× the baseline's",
                f.k,
                f.n,
                f.k_ref,
                f.n_ref,
                f.p,
                f.holm,
                decomposed_text(t),
                steps_ratio(t, b)
            );
            let (og, bg) = (stats::median(&finite(&t.mean_greedy(&PAPER3))), stats::median(&finite(&b.mean_greedy(&PAPER3))));
            c.headline = format!(
                "C1–C3 solved on {}/{} vs {}/{} (Fisher p = {}); greedy {og:.2} vs {bg:.2}",
                f.k,
                f.n,
                f.k_ref,
                f.n_ref,
                p_short(f.p)
            );
            let judge = |m: &[Vec<f64>]| {
                let ((k, n), (k_ref, n_ref)) = (count(&m[0]), count(&m[1]));
                let p = stats::fisher_exact(k, n, k_ref, n_ref);
                let g = Shares { k, n, k_ref, n_ref, p, holm: adjusted(family, &[(0, p)])[0] };
                if !g.decidable() {
                    Verdict::Inconclusive
                } else {
                    Verdict::of(g.lower(), g.holm < 0.05 && share(k, n) < share(k_ref, n_ref))
                }
            };
            let measures = [Measure::flags(&solved(t)), Measure::flags(&solved(b))];
            c.verdict = judge(&[measures[0].values.clone(), measures[1].values.clone()]);
            let spare = margin_text(&mut c, &t.variant, seeds_to_spare(&measures, judge));
            c.measured += &format!("; {spare}");
            c.headline += &format!("; {spare}");
            c.value(&t.variant, "solved_share", so);
            c.value(&b.variant, "solved_share", sb);
            c.value(&t.variant, "fisher_p", f.p);
            c.value(&t.variant, "fisher_p_holm", f.holm);
            c
        }
        (None, ..) => c.not_run("baseline"),
        _ => c.not_run("singh-rules"),
    }
}

/// Row 8b, a finding, not a claim: Singh's rules in his own setting (all six tasks from the
/// start), which §6.3 implies but does not state, beside the baseline and beside the paper's
/// rules in the same setting (`all-tasks`).
fn finding_8b(tables: &[SeedTable], base: Option<&SeedTable>, family: &[Option<Shares>; 6]) -> Claim {
    let fisher = [family[4], family[5]];
    let mut c = Claim::new(
        "8b",
        "Singh's original (his rules, all tasks from the start)",
        "implied by §6.3, not stated: in Singh's setting, all six tasks from the start, 'even with the modifications described \
            in Section 3.2, we could not achieve reliable learning'; how Singh's own rules fare there the paper does not say",
        "a finding, never counted among the claims: per seed, C1–C3 solved (decomposed, mean greedy success ≥ 0.8); the share \
            of solving seeds against the baseline's and against `all-tasks`' (the paper's rules in the same setting), each by \
            Fisher's exact test (two-sided, Holm-adjusted with claims 8 and 9); the cell says in words what the two tests show",
    );
    match (base, find(tables, "singh-all-tasks"), fisher) {
        (Some(b), Some(t), [Some(vs_base), vs_all]) => {
            let against_base = if vs_base.holm < 0.05 && vs_base.k * vs_base.n_ref < vs_base.k_ref * vs_base.n {
                format!("unreliable, {}/{}", vs_base.k, vs_base.n)
            } else {
                format!("not shown less reliable than the baseline, {}/{}", vs_base.k, vs_base.n)
            };
            let against_all = match vs_all {
                None => "no `all-tasks` runs to compare with".to_string(),
                Some(a) if a.holm < 0.05 && a.k * a.n_ref > a.k_ref * a.n => {
                    format!("better than the paper's rules in this setting, {}/{}", a.k_ref, a.n_ref)
                }
                Some(a) if a.holm < 0.05 => format!("worse than the paper's rules in this setting, {}/{}", a.k_ref, a.n_ref),
                Some(a) => format!("no different from the paper's rules in this setting, {}/{}", a.k_ref, a.n_ref),
            };
            c.headline = format!(
                "C1–C3 solved on {}/{} vs the baseline's {}/{} (Holm p = {}) and `all-tasks`' {}",
                vs_base.k,
                vs_base.n,
                vs_base.k_ref,
                vs_base.n_ref,
                p_short(vs_base.holm),
                vs_all.map_or("(not run)".to_string(), |a| format!("{}/{} (Holm p = {})", a.k_ref, a.n_ref, p_short(a.holm)))
            );
            c.measured = format!(
                "C1–C3 solved (decomposed, greedy ≥ {SOLVED}): against the baseline {}; against `all-tasks` {}; {}",
                vs_base.text(),
                vs_all.map_or("not run".to_string(), |a| a.text()),
                decomposed_text(t)
            );
            c.verdict = Verdict::Finding;
            c.finding = format!("{against_base}; {against_all}");
            // The finding's margin: seeds to spare before either of its two statements changes.
            let judge = |m: &[Vec<f64>]| {
                let (o, b0, a0) = (count(&m[0]), count(&m[1]), count(&m[2]));
                let (p_base, p_all) = (stats::fisher_exact(o.0, o.1, b0.0, b0.1), stats::fisher_exact(o.0, o.1, a0.0, a0.1));
                let h = adjusted(family, &[(4, p_base), (5, p_all)]);
                let unreliable = h[4] < 0.05 && o.0 * b0.1 < b0.0 * o.1;
                let versus_all = if vs_all.is_none() || h[5] >= 0.05 {
                    0
                } else if o.0 * a0.1 > a0.0 * o.1 {
                    1
                } else {
                    -1
                };
                (unreliable, versus_all)
            };
            let all_flags = find(tables, "all-tasks").map_or_else(Vec::new, solved);
            let measures = [Measure::flags(&solved(t)), Measure::flags(&solved(b)), Measure::flags(&all_flags)];
            let spare = margin_text(&mut c, &t.variant, seeds_to_spare(&measures, judge));
            c.headline += &format!("; {spare}");
            c.measured += &format!("; {spare}");
            c.value(&t.variant, "solved_share", share(vs_base.k, vs_base.n));
            c.value(&b.variant, "solved_share", share(vs_base.k_ref, vs_base.n_ref));
            c.value(&t.variant, "fisher_p_vs_baseline", vs_base.p);
            c.value(&t.variant, "fisher_p_holm_vs_baseline", vs_base.holm);
            if let (Some(a), Some(all)) = (vs_all, find(tables, "all-tasks")) {
                c.value(&all.variant, "solved_share", share(a.k_ref, a.n_ref));
                c.value(&t.variant, "fisher_p_vs_all_tasks", a.p);
                c.value(&t.variant, "fisher_p_holm_vs_all_tasks", a.holm);
            }
            c
        }
        (None, ..) => c.not_run("baseline"),
        _ => c.not_run("singh-all-tasks"),
    }
}

/// Claim 9: a monolithic architecture is not feasible (§9), judged per composite, the
/// share of seeds that reach greedy success ≥ 0.8 on it against the baseline's.
fn claim_9(tables: &[SeedTable], base: Option<&SeedTable>, family: &[Option<Shares>; 6]) -> Claim {
    let fisher = [family[1], family[2], family[3]];
    let mut c = Claim::new(
        "9",
        "a monolithic architecture is not feasible",
        "§9: a monolithic (one-for-one) architecture 'is not feasible for tasks with a large state space and long action \
            sequences'",
        "per composite C1, C2, C3, the share of seeds whose greedy success on it is ≥ 0.8 against the baseline's share on that \
            composite (Fisher's exact test, two-sided, Holm-adjusted with claims 8 and 8b): it holds on a composite if the share \
            is ≥ 0.3 lower with adjusted p < 0.05; reproduced if it holds on all three, partly if on one or two, not reproduced \
            if on none; the cell names the composites on which it holds",
    );
    match (base, find(tables, "monolithic"), fisher) {
        (Some(b), Some(t), [Some(f1), Some(f2), Some(f3)]) => {
            let greedy = greedy_against(t, b, &mut c);
            let per = [("C1", f1), ("C2", f2), ("C3", f3)];
            let holds: Vec<&str> = per.iter().filter(|(_, f)| f.lower()).map(|(name, _)| *name).collect();
            let each: Vec<String> = per.iter().map(|(name, f)| format!("{name} {}", f.text())).collect();
            c.measured = format!(
                "seeds with greedy success ≥ {SOLVED}: {}; it holds on {}; {greedy}; agent steps {:.2}× the baseline's",
                each.join("; "),
                if holds.is_empty() { "none".to_string() } else { holds.join(", ") },
                steps_ratio(t, b)
            );
            let counts: Vec<String> = per.iter().map(|(name, f)| format!("{name} {}/{} vs {}/{}", f.k, f.n, f.k_ref, f.n_ref)).collect();
            c.headline =
                format!("{}; holds on {}", counts.join(", "), if holds.is_empty() { "none".to_string() } else { holds.join(", ") });
            let judge = |m: &[Vec<f64>]| {
                let counts: Vec<((usize, usize), (usize, usize))> = (0..3).map(|i| (count(&m[2 * i]), count(&m[2 * i + 1]))).collect();
                let raw: Vec<(usize, f64)> =
                    counts.iter().enumerate().map(|(i, &((k, n), (kr, nr)))| (1 + i, stats::fisher_exact(k, n, kr, nr))).collect();
                let h = adjusted(family, &raw);
                let holds = (0..3)
                    .filter(|&i| {
                        let ((k, n), (k_ref, n_ref)) = counts[i];
                        Shares { k, n, k_ref, n_ref, p: raw[i].1, holm: h[1 + i] }.lower()
                    })
                    .count();
                if smallest_p(counts[0].0 .1, counts[0].1 .1) >= 0.05 {
                    Verdict::Inconclusive
                } else {
                    Verdict::of(holds == 3, holds > 0)
                }
            };
            let measures: Vec<Measure> =
                PAPER3.iter().flat_map(|name| [Measure::flags(&solves(t, name)), Measure::flags(&solves(b, name))]).collect();
            c.verdict = judge(&measures.iter().map(|m| m.values.clone()).collect::<Vec<_>>());
            let spare = margin_text(&mut c, &t.variant, seeds_to_spare(&measures, judge));
            c.headline += &format!("; {spare}");
            c.measured += &format!("; {spare}");
            for (name, f) in per {
                c.value(&t.variant, &format!("solved_share_{name}"), share(f.k, f.n));
                c.value(&b.variant, &format!("solved_share_{name}"), share(f.k_ref, f.n_ref));
                c.value(&t.variant, &format!("fisher_p_{name}"), f.p);
                c.value(&t.variant, &format!("fisher_p_holm_{name}"), f.holm);
            }
            c
        }
        (None, ..) => c.not_run("baseline"),
        _ => c.not_run("monolithic"),
    }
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
            // A measure per cycle: the seeds' success rates in it (a seed's change is one bad
            // or one perfect cycle).
            let cycles = b.phase1_rates.iter().map(Vec::len).min().unwrap_or(0);
            let measures: Vec<Measure> =
                (0..cycles).map(|k| Measure::new(b.phase1_rates.iter().map(|r| r[k]).collect(), 0.0, 1.0)).collect();
            let judge = |m: &[Vec<f64>]| {
                let dip = deepest_dip(&m.iter().map(|v| stats::median(&finite(v))).collect::<Vec<_>>()).0;
                Verdict::of(dip <= DIP, dip <= 2.0 * DIP)
            };
            let spare = margin_text(&mut c, &b.variant, seeds_to_spare(&measures, judge));
            c.verdict = judge(&measures.iter().map(|m| m.values.clone()).collect::<Vec<_>>());
            c.measured = format!(
                "the median curve's deepest fall {:.0} % of its maximum (at cycle {at}); each seed's own curve: {}; {spare} (one \
                    cycle at a time)",
                100.0 * dip,
                median_text(&per_seed.iter().map(|d| 100.0 * d).collect::<Vec<_>>(), " %", &["claim10"])
            );
            c.headline = format!("the median curve falls {:.0} % of its maximum; {spare}", 100.0 * dip);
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
    use super::super::table::SeedTable;
    use super::{claims, last_of, seeds_to_spare, Measure, Verdict};

    /// A table of `preset` with, per seed, greedy success on C1, C2, C3 and whether C1–C3 are
    /// decomposed (a monolithic table has no `decomposed_*`).
    fn table(preset: &str, seeds: &[([f64; 3], bool)]) -> SeedTable {
        let mut measures: Vec<(String, Vec<f64>)> = ["C1", "C2", "C3"]
            .iter()
            .enumerate()
            .map(|(k, c)| (super::column::of(super::column::GREEDY, c), seeds.iter().map(|s| s.0[k]).collect()))
            .collect();
        if preset != "monolithic" {
            for c in ["C1", "C2", "C3"] {
                measures.push((super::column::of(super::column::DECOMPOSED, c), seeds.iter().map(|s| s.1 as u8 as f64).collect()));
            }
        }
        SeedTable {
            variant: preset.to_string(),
            preset: preset.to_string(),
            architecture: "cql".into(),
            cycles_elemental: 200,
            cycles_composite: 100,
            seeds: (0..seeds.len() as u64).collect(),
            measures,
            phase1_rates: vec![vec![0.5; 4]; seeds.len()],
        }
    }

    fn row<'a>(rows: &'a [super::Claim], id: &str) -> &'a super::Claim {
        rows.iter().find(|c| c.id == id).expect("row")
    }

    #[test]
    fn a_share_rule_has_as_many_seeds_to_spare_as_can_fail_before_it_drops_below_its_threshold() {
        // ≥ 90 % of 32: 30 hold, 29 are needed, one to spare.
        let flags: Vec<bool> = (0..32).map(|i| i >= 2).collect();
        let judge = |m: &[Vec<f64>]| m[0].iter().filter(|&&x| x == 1.0).count() * 10 >= 9 * m[0].len();
        assert_eq!(seeds_to_spare(&[Measure::flags(&flags)], judge), Some(1));
        // A rule no change of seeds moves has no margin to count.
        assert_eq!(seeds_to_spare(&[Measure::flags(&flags)], |_: &[Vec<f64>]| true), None);
    }

    #[test]
    fn a_window_rules_margin_counts_seeds_moved_into_the_window_not_only_to_the_extremes() {
        // 16 recoveries of 5 cycles, a band of 15–35: moving seeds to "never" jumps the median
        // past the band, but 8 seeds at 25 put it at (5 + 25) / 2 = 15, inside.
        let rec = vec![5.0; 16];
        let inside = |m: &[Vec<f64>]| {
            let mut v: Vec<f64> = m[0].iter().map(|&r| if r.is_finite() { r } else { f64::INFINITY }).collect();
            v.sort_by(f64::total_cmp);
            (15.0..=35.0).contains(&(0.5 * (v[7] + v[8])))
        };
        assert_eq!(seeds_to_spare(&[Measure::new(rec.clone(), 0.0, f64::NAN)], inside), None);
        assert_eq!(seeds_to_spare(&[Measure::new(rec, 0.0, f64::NAN).window((15.0, 35.0))], inside), Some(7));
    }

    #[test]
    fn claim_9_is_judged_per_composite_and_8b_is_a_finding_never_a_claim() {
        let solved = ([1.0, 1.0, 1.0], true);
        let base = table("baseline", &[solved; 16]);
        // The monolithic learner fails C1 and C2 on every seed and solves C3 on every seed.
        let mono = table("monolithic", &[([0.0, 0.1, 0.95], false); 16]);
        let mut singh_all = vec![solved; 10];
        singh_all.extend([([0.0, 0.0, 0.0], false); 6]);
        let tables = [base, mono, table("singh-all-tasks", &singh_all), table("all-tasks", &[([0.0, 0.0, 0.0], false); 16])];
        let rows = claims(&tables);
        let nine = row(&rows, "9");
        assert_eq!(nine.verdict, Verdict::Partly, "{}", nine.measured);
        assert!(nine.headline.contains("holds on C1, C2;"), "{}", nine.headline);
        let b = row(&rows, "8b");
        assert_eq!(b.verdict, Verdict::Finding);
        assert!(b.finding.starts_with("unreliable, 10/16; better than the paper's rules in this setting, 0/16"), "{}", b.finding);
        assert!(b.verdict_cell().starts_with("finding: "), "{}", b.verdict_cell());
        // The margin is in the row's numbers as well as its words.
        assert!(nine.values.iter().any(|(_, m, _)| m == "seeds_to_spare"), "{:?}", nine.values);
    }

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
