//! `checkpoint.bin`: everything needed to continue a run at a cycle boundary — the run's
//! state (counters, gating, bias, random streams), the metrics so far, and the Q weights.
//!
//! Layout: a magic line, a JSON header line, then the Q weights (11 little-endian f32 per
//! cell, in the table's layout order).

use super::{shown_path, OutputError, RunDir};
use crate::cmac::QTable;
use crate::engine::{CycleMetrics, Run, RunState};
use crate::experiment::Experiment;

const MAGIC: &[u8] = b"CQLARM-CHECKPOINT-1\n";

/// The checkpoint's header: the run's state and the metrics so far.
#[derive(serde::Serialize, serde::Deserialize)]
struct Header {
    modules: usize,
    state: RunState,
    metrics: Vec<CycleMetrics>,
}

impl RunDir {
    pub fn write_checkpoint(&self, run: &Run, metrics: &[CycleMetrics]) -> Result<(), OutputError> {
        let header = Header { modules: run.learner.q.modules(), state: run.state(), metrics: metrics.to_vec() };
        let mut bytes = MAGIC.to_vec();
        bytes.extend(serde_json::to_vec(&header).expect("serialisable"));
        bytes.push(b'\n');
        bytes.extend(run.learner.q.to_bytes());
        super::write_atomic(&self.file("checkpoint.bin"), &bytes)
    }

    /// The run and its metrics from `checkpoint.bin`.
    pub fn read_checkpoint(&self, exp: &Experiment) -> Result<(Run, Vec<CycleMetrics>), OutputError> {
        let path = self.file("checkpoint.bin");
        let invalid = |message: String| OutputError::Invalid { path: shown_path(&path), message };
        let bytes = std::fs::read(&path).map_err(|e| OutputError::Read { path: shown_path(&path), message: e.to_string() })?;
        let rest = bytes.strip_prefix(MAGIC).ok_or_else(|| invalid("not a cqlarm checkpoint".into()))?;
        let end = rest.iter().position(|&b| b == b'\n').ok_or_else(|| invalid("truncated header".into()))?;
        let header: Header = serde_json::from_slice(&rest[..end]).map_err(|e| invalid(format!("header: {e}")))?;
        if header.modules != exp.modules() {
            return Err(invalid(format!("{} modules, the manifest says {}", header.modules, exp.modules())));
        }
        let q = QTable::from_bytes(header.modules, &rest[end + 1..]).ok_or_else(|| invalid("weights truncated or of the wrong size".into()))?;
        let run = Run::restore(exp, header.state, q).map_err(|e| invalid(e.to_string()))?;
        Ok((run, header.metrics))
    }
}
