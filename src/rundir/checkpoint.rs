//! `checkpoint.bin`: everything needed to continue a run at a cycle boundary — the run's
//! state (counters, gating, bias, random streams), the metrics so far, and the Q weights.
//!
//! Layout (format 3): the magic line `CQLARM-CHECKPOINT-3`, a JSON header line, the Q weights
//! as their changes from the initial ones ([`QTable::changes_from_random`]: a bitmap of the
//! changed cells, then their 11 little-endian f32 each), then the CRC-32 of all the bytes
//! before it (4 bytes, little-endian). The initial weights are drawn again from the run's
//! seed on reading; the header's `q_crc`, the CRC-32 of the whole table, proves the rebuilt
//! table is the one written. A learner that has visited a quarter of its cells is stored in
//! about a quarter of the bytes. Reading checks the file's checksum first, so a flipped byte
//! or an edited field anywhere is refused, naming the file; non-finite values (a diverged
//! learner) round-trip. Format-2 files (every weight) and format-1 files (no checksum) are
//! still read.

use super::{shown_path, OutputError, RunDir};
use crate::cmac::QTable;
use crate::engine::{bias_columns, gating_columns, weight_stream, CycleMetrics, Run, RunState};
use crate::experiment::Experiment;

const MAGIC: &[u8] = b"CQLARM-CHECKPOINT-3\n";
const MAGIC_V2: &[u8] = b"CQLARM-CHECKPOINT-2\n";
const MAGIC_V1: &[u8] = b"CQLARM-CHECKPOINT-1\n";

/// The checkpoint's header: the run's state and the metrics so far.
#[derive(serde::Serialize, serde::Deserialize)]
struct Header {
    modules: usize,
    /// Format 3: the CRC-32 of the whole Q table ([`QTable::crc32`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    q_crc: Option<u32>,
    state: RunState,
    metrics: Vec<CycleMetrics>,
}

/// The bytes of a checkpoint of `run` after `metrics`, for experiment `exp` (whose initial
/// weight bound drew the run's first weights).
pub fn encode(run: &Run, metrics: &[CycleMetrics], exp: &Experiment) -> Vec<u8> {
    let q = &run.learner.q;
    let header = Header { modules: q.modules(), q_crc: Some(q.crc32()), state: run.state(), metrics: metrics.to_vec() };
    let mut bytes = MAGIC.to_vec();
    bytes.extend(serde_json::to_vec(&header).expect("serialisable: non-finite floats are written as strings"));
    bytes.push(b'\n');
    bytes.extend(q.changes_from_random(exp.learner.init_weight as f64, &mut weight_stream(run.seed)));
    let crc = crc32fast::hash(&bytes);
    bytes.extend(crc.to_le_bytes());
    bytes
}

/// The run and its metrics from a checkpoint's bytes, for experiment `exp`.
pub fn decode(bytes: &[u8], exp: &Experiment) -> Result<(Run, Vec<CycleMetrics>), String> {
    let checked = |magic: &[u8]| -> Result<&[u8], String> {
        let body = &bytes[magic.len()..];
        let (data, crc) = body.split_at_checked(body.len().saturating_sub(4)).filter(|(_, c)| c.len() == 4).ok_or("truncated")?;
        let stored = u32::from_le_bytes(crc.try_into().expect("4 bytes"));
        if crc32fast::hash(&bytes[..magic.len() + data.len()]) != stored {
            return Err("checksum mismatch: the file is damaged (truncated, flipped or edited bytes); it cannot be resumed from".into());
        }
        Ok(data)
    };
    let (format, rest) = if bytes.starts_with(MAGIC) {
        (3, checked(MAGIC)?)
    } else if bytes.starts_with(MAGIC_V2) {
        (2, checked(MAGIC_V2)?)
    } else if let Some(body) = bytes.strip_prefix(MAGIC_V1) {
        (1, body)
    } else {
        return Err("not a cqlarm checkpoint".into());
    };
    let end = rest.iter().position(|&b| b == b'\n').ok_or("truncated header")?;
    let header: Header = serde_json::from_slice(&rest[..end]).map_err(|e| format!("header: {e}"))?;
    if header.modules != exp.modules() {
        return Err(format!("{} modules, the manifest says {}", header.modules, exp.modules()));
    }
    if header.metrics.len() as u32 != header.state.cycles_done {
        return Err(format!("{} rows of metrics for {} cycles done", header.metrics.len(), header.state.cycles_done));
    }
    let (tasks, gating, bias, rows) = (exp.tasks().len(), gating_columns(exp).len(), bias_columns(exp).len(), exp.gating_rows().len());
    // (Metrics without arrival columns have none to check.)
    let columns = |m: &CycleMetrics| {
        m.task_trials.len() == tasks
            && m.task_successes.len() == tasks
            && m.gating.len() == gating
            && m.bias.len() == bias
            && [0, rows].contains(&m.arrivals.len())
    };
    if let Some(m) = header.metrics.iter().find(|m| !columns(m)) {
        return Err(format!("the metrics of cycle {} do not have the experiment's columns", m.cycle));
    }
    let weights = &rest[end + 1..];
    let q = if format == 3 {
        let q = QTable::from_changes(header.modules, exp.learner.init_weight as f64, &mut weight_stream(header.state.seed), weights)
            .ok_or("weights truncated or of the wrong size")?;
        if Some(q.crc32()) != header.q_crc {
            return Err(
                "the weights do not rebuild from the seed's initial ones: the checkpoint is of another seed or initial weight range".into(),
            );
        }
        q
    } else {
        QTable::from_bytes(header.modules, weights).ok_or("weights truncated or of the wrong size")?
    };
    let run = Run::restore(exp, header.state, q).map_err(|e| e.to_string())?;
    Ok((run, header.metrics))
}

impl RunDir {
    pub fn write_checkpoint(&self, exp: &Experiment, run: &Run, metrics: &[CycleMetrics]) -> Result<(), OutputError> {
        super::write_atomic(&self.file("checkpoint.bin"), &encode(run, metrics, exp))
    }

    /// The run and its metrics from `checkpoint.bin`.
    pub fn read_checkpoint(&self, exp: &Experiment) -> Result<(Run, Vec<CycleMetrics>), OutputError> {
        let path = self.file("checkpoint.bin");
        let bytes = std::fs::read(&path).map_err(|e| OutputError::Read { path: shown_path(&path), source: e })?;
        decode(&bytes, exp).map_err(|message| OutputError::Invalid { path: shown_path(&path), message })
    }
}
