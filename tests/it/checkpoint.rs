//! Checkpoints (SPEC §7): a damaged file is always refused, a diverged learner's checkpoint
//! reads back, a checkpoint stores only the weights that changed and rebuilds the rest from
//! the seed (or refuses), older formats still read, and a run continued from a checkpoint
//! ends where the uninterrupted run does.

use cqlarm::engine::{CycleMetrics, Engine, Run};
use cqlarm::experiment::{Experiment, Scale};
use cqlarm::rng::{stream, uniform};
use cqlarm::rundir::checkpoint::{decode, encode};

fn tiny() -> Experiment {
    let mut e = Experiment::baseline(Scale::Quick);
    e.schedule.trials_per_cycle = 60;
    e.schedule.cycles_elemental = 2;
    e.schedule.cycles_composite = 1;
    e
}

fn trained(exp: &Experiment, cycles: usize) -> (Run, Vec<CycleMetrics>) {
    let mut engine = Engine::new(exp.clone(), &[7]);
    let mut rows = Vec::new();
    for _ in 0..cycles {
        rows.extend(engine.run_cycle().unwrap().into_iter().map(|(_, m)| m));
    }
    (engine.runs.remove(0), rows)
}

/// Property: flipping any one byte of a checkpoint — 300 offsets drawn uniformly over the
/// file, header and weights alike — is detected on reading, every time; and so are a
/// truncated file, an appended byte and another magic.
#[test]
fn a_flipped_byte_anywhere_is_always_detected() {
    let exp = tiny();
    let (run, rows) = trained(&exp, 2);
    let bytes = encode(&run, &rows, &exp);
    let (back, back_rows) = decode(&bytes, &exp).unwrap();
    assert_eq!((back, back_rows), (run.clone(), rows.clone()));
    let mut rng = stream(99, &[]);
    for _ in 0..300 {
        let mut damaged = bytes.clone();
        let at = ((uniform(&mut rng) * bytes.len() as f64) as usize).min(bytes.len() - 1);
        let bit = 1u8 << ((uniform(&mut rng) * 8.0) as u32).min(7);
        damaged[at] ^= bit;
        assert!(decode(&damaged, &exp).is_err(), "a flip of bit {bit} at byte {at} of {} was not noticed", bytes.len());
    }
    assert!(decode(&bytes[..bytes.len() - 1], &exp).unwrap_err().contains("checksum"));
    assert!(decode(&bytes[..bytes.len() / 2], &exp).is_err());
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(decode(&longer, &exp).is_err());
    assert!(decode(b"PNG", &exp).unwrap_err().contains("not a cqlarm checkpoint"));
}

/// Property: a checkpoint of another experiment (six modules) is refused with a reason.
#[test]
fn a_checkpoint_of_another_experiment_is_refused() {
    let exp = tiny();
    let (run, rows) = trained(&exp, 1);
    let mut six = exp.clone();
    six.learner.modules = 6;
    assert!(decode(&encode(&run, &rows, &exp), &six).unwrap_err().contains("modules"));
}

/// Property: a learner whose weights and gating are not finite (diverged) writes a checkpoint
/// that reads back bit for bit, so `eval` and `--resume` can say it diverged.
#[test]
fn a_diverged_learners_checkpoint_round_trips() {
    let exp = tiny();
    let (mut run, mut rows) = trained(&exp, 1);
    run.learner.gating[0] = f32::NAN;
    run.learner.bias[0][1] = f32::INFINITY;
    rows[0].max_abs_weight = f32::INFINITY;
    rows[0].gating[1] = f32::NEG_INFINITY;
    let mut q = run.learner.q.to_bytes();
    q[0..4].copy_from_slice(&f32::NAN.to_le_bytes());
    run.learner.q = cqlarm::cmac::QTable::from_bytes(run.learner.q.modules(), &q).unwrap();
    let bytes = encode(&run, &rows, &exp);
    let (back, back_rows) = decode(&bytes, &exp).unwrap();
    assert!(back.learner.gating[0].is_nan() && back.learner.bias[0][1] == f32::INFINITY);
    assert!(back_rows[0].max_abs_weight == f32::INFINITY && back_rows[0].gating[1] == f32::NEG_INFINITY);
    assert!(!back.learner.q.max_abs().is_finite());
    assert_eq!(encode(&back, &back_rows, &exp), bytes, "the same bytes again");
}

/// Property: a checkpoint stores the weights that changed since the seed drew them, so a
/// learner that has seen 2 cycles of 60 trials (a small part of its input space) takes under
/// a tenth of the bytes of all its weights (format 2: 11 f32 per cell), and the table it
/// rebuilds is the one written, bit for bit.
#[test]
fn a_checkpoint_stores_only_the_changed_weights_and_rebuilds_the_rest() {
    let exp = tiny();
    let (run, rows) = trained(&exp, 2);
    let bytes = encode(&run, &rows, &exp);
    let all = run.learner.q.to_bytes().len();
    assert!(bytes.len() * 10 < all, "{} bytes for {all} bytes of weights", bytes.len());
    let (back, _) = decode(&bytes, &exp).unwrap();
    assert_eq!(back.learner.q.to_bytes(), run.learner.q.to_bytes());
    // The untrained table is stored as its bitmap alone.
    let fresh = Engine::new(exp.clone(), &[7]).runs.remove(0);
    let cells = run.learner.q.to_bytes().len() / 44;
    assert!(encode(&fresh, &[], &exp).len() < cells / 8 + 4096);
}

/// Property: a checkpoint whose initial weights cannot be drawn again the same way — read
/// for an experiment with another initial weight range — is refused with a reason, not
/// resumed from with different weights.
#[test]
fn a_checkpoint_read_with_another_initial_weight_range_is_refused() {
    let exp = tiny();
    let (run, rows) = trained(&exp, 1);
    let mut other = exp.clone();
    other.learner.init_weight *= 2.0;
    let e = decode(&encode(&run, &rows, &exp), &other).unwrap_err();
    assert!(e.contains("do not rebuild"), "{e}");
}

/// Property: a format-2 checkpoint (every weight stored, not only the changed ones) is read,
/// to the same run.
#[test]
fn a_format_2_checkpoint_still_reads() {
    let exp = tiny();
    let (run, rows) = trained(&exp, 2);
    let header = serde_json::json!({"modules": run.learner.q.modules(), "state": run.state(), "metrics": rows});
    let mut bytes = b"CQLARM-CHECKPOINT-2\n".to_vec();
    bytes.extend(serde_json::to_vec(&header).unwrap());
    bytes.push(b'\n');
    bytes.extend(run.learner.q.to_bytes());
    let crc = crc32fast::hash(&bytes);
    bytes.extend(crc.to_le_bytes());
    let (back, back_rows) = decode(&bytes, &exp).unwrap();
    assert_eq!((back, back_rows), (run, rows));
}
