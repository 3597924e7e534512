//! The timing measures (SPEC §4.3) on synthetic metrics with known answers: every cycle below
//! is written by hand, so the expected cycles follow from the definitions in `measures.rs`.

use cqlarm::engine::metrics::parse_csv;
use cqlarm::experiment::{Experiment, Scale};
use cqlarm::measures::{timing, Timing};

/// Baseline with only C1 = T1T3 as composite, 6 + 4 cycles.
fn experiment() -> Experiment {
    let mut e = Experiment::baseline(Scale::Quick);
    e.set("composite", r#"["C1"]"#).unwrap();
    e.schedule.cycles_elemental = 6;
    e.schedule.cycles_composite = 4;
    e
}

/// A metrics table from named series of 10 cycles.
fn table(series: &[(&str, [f64; 10])]) -> cqlarm::engine::MetricsTable {
    let mut text = String::from("cycle");
    for (name, _) in series {
        text += &format!(",{name}");
    }
    text.push('\n');
    for c in 0..10 {
        text += &(c + 1).to_string();
        for (_, v) in series {
            text += &format!(",{}", v[c]);
        }
        text.push('\n');
    }
    parse_csv(&text).unwrap()
}

const Z: [f64; 10] = [0.0; 10];

fn series(t1: [[f64; 10]; 3], t2: [[f64; 10]; 3]) -> Vec<(&'static str, [f64; 10])> {
    vec![
        ("trials", [100.0; 10]),
        ("successes", [10.0, 20.0, 40.0, 60.0, 80.0, 90.0, 45.0, 70.0, 86.0, 88.0]),
        ("max_abs_weight", [0.1, 0.2, 0.3, 0.3, 0.3, 0.4, 0.4, 150.0, 0.4, 0.4]),
        // T1: module 1 leads by ≥ 1 from cycle 3 on.
        ("s_T1_000_m1", [0.0, 0.5, 1.2, 1.5, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]),
        ("s_T1_000_m2", [0.0, 0.2, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ("s_T1_000_m3", Z),
        // T2 (the rows given): its lead grows, so the divergence depends on the margin.
        ("s_T2_000_m1", t2[0]),
        ("s_T2_000_m2", t2[1]),
        ("s_T2_000_m3", t2[2]),
        // T3: module 3 leads at cycles 2–3, loses the lead at 4, keeps it from 5.
        ("s_T3_000_m1", [0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ("s_T3_000_m2", t1[0]),
        ("s_T3_000_m3", [0.0, 1.5, 1.6, 1.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]),
        // C1's first stage prefers T1's module from cycle 7 and leads by ≥ 1 from 8; its
        // second stage prefers T3's module from cycle 9.
        ("s_C1_000_m1", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2, 1.5, 2.0, 2.0]),
        ("s_C1_000_m2", Z),
        ("s_C1_000_m3", Z),
        ("s_C1_001_m1", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.3, 0.0, 0.0]),
        ("s_C1_001_m2", Z),
        ("s_C1_001_m3", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.4, 1.2]),
    ]
}

const T2_GROWING: [[f64; 10]; 3] = [Z, [0.0, 0.6, 1.1, 2.5, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0], Z];

fn measured(t2: [[f64; 10]; 3], margin: f64) -> Timing {
    timing(&experiment(), &table(&series([Z; 3], t2)), margin)
}

#[test]
fn divergence_is_the_start_of_the_final_lead_by_the_margin() {
    let t = measured(T2_GROWING, 1.0);
    assert_eq!(t.divergence["T1"], Some(3));
    assert_eq!(t.divergence["T2"], Some(3));
    assert_eq!(t.divergence["T3"], Some(5), "a lead lost at cycle 4 restarts the count");
    assert_eq!(t.stage_divergence["C1/000"], Some(8));
    assert_eq!(t.stage_divergence["C1/001"], Some(10));
    // The margin moves T2's cycle as its lead grows: 0.6 at cycle 2, 1.1 at 3, 2.5 at 4.
    assert_eq!(measured(T2_GROWING, 0.5).divergence["T2"], Some(2));
    assert_eq!(measured(T2_GROWING, 2.0).divergence["T2"], Some(4));
    assert_eq!(measured(T2_GROWING, 5.0).divergence["T2"], None);
}

#[test]
fn decomposed_at_needs_every_stage_on_its_tasks_module_and_distinct_modules() {
    let t = measured(T2_GROWING, 1.0);
    assert_eq!(t.decomposed_at["C1"], Some(9));
    // T2 on module 3 too: the elemental modules are not distinct, so C1 is never decomposed.
    let shared = measured([Z, Z, [0.0, 0.6, 1.1, 2.5, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0]], 1.0);
    assert_eq!(shared.decomposed_at["C1"], None);
}

#[test]
fn recovery_success_at_and_divergence_watch() {
    let t = measured(T2_GROWING, 1.0);
    // Last phase-1 cycle: 0.90; 95 % of it is 0.855, first reached at cycle 9 (0.86).
    assert_eq!(t.recovery, Some(9));
    let at: Vec<(u32, f64)> = t.success_at.iter().map(|(k, v)| (*k, *v)).collect();
    assert_eq!(at, vec![(1, 0.1), (3, 0.4), (6, 0.9), (7, 0.45), (10, 0.88)]);
    assert_eq!(t.diverged_at, Some(8), "a weight of 150 is beyond the bound of 100");
}
