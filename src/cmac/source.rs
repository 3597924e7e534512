//! The Q-evaluation interface: the Q-values of a batch of states for every module, joint
//! and action, laid out `[state][module][joint][16]` (11 Q-values, 5 zeros). Greedy
//! evaluation and the report's Q-value surfaces run through it; [`CpuQ`] is the SIMD CPU
//! implementation and `gpu::GpuQ` (feature `gpu`) the WGSL one: equal to 1e-5 relative
//! (SPEC §8), and bit for bit on a software adapter (`tests/it/gpu.rs` asserts both).

use std::convert::Infallible;

use super::index::LaneEncoder;
use super::{QTable, TILINGS};

/// Floats per (state, module, joint) in the output: 11 Q-values, 5 zeros.
pub const OUT_STRIDE: usize = super::table::STRIDE;

/// A source of Q-values for batches of states.
pub trait QSource {
    /// Why an evaluation can fail ([`Infallible`] on the CPU).
    type Error: std::error::Error + Send + Sync + 'static;

    /// Makes `table` the weights evaluated from now on (a GPU uploads them).
    fn load(&mut self, table: &QTable) -> Result<(), Self::Error>;

    /// The Q-values of `states` under the loaded weights, into `out` (resized), laid out
    /// `[state][module][joint][OUT_STRIDE]`.
    fn q_values(&mut self, table: &QTable, states: &[[f32; 4]], out: &mut Vec<f32>) -> Result<(), Self::Error>;
}

/// The CPU source: lane coding and 8-lane sums.
pub struct CpuQ {
    encoder: LaneEncoder,
    cells: Vec<[u32; TILINGS]>,
}

impl CpuQ {
    pub fn new(encoder: LaneEncoder) -> Self {
        CpuQ { encoder, cells: Vec::new() }
    }
}

impl QSource for CpuQ {
    type Error = Infallible;

    fn load(&mut self, _: &QTable) -> Result<(), Infallible> {
        Ok(())
    }

    fn q_values(&mut self, table: &QTable, states: &[[f32; 4]], out: &mut Vec<f32>) -> Result<(), Infallible> {
        fill(&self.encoder, table, states, &mut self.cells, out);
        Ok(())
    }
}

/// The `ACTIONS` Q-values of `joint` under `module` for state `state` in a batch `q` laid out
/// as [`QSource::q_values`] writes it, for a table of `modules` modules.
#[inline]
pub fn q_row(q: &[f32], modules: usize, state: usize, module: usize, joint: usize) -> &[f32] {
    let at = ((state * modules + module) * 2 + joint) * OUT_STRIDE;
    &q[at..at + super::ACTIONS]
}

/// The Q-values of every state for every module, joint and action (a fresh vector); the
/// CPU side of the interface whose GPU side is `gpu::GpuQ`.
pub fn q_values_batch(encoder: &LaneEncoder, table: &QTable, states: &[[f32; 4]]) -> Vec<f32> {
    let mut out = Vec::new();
    fill(encoder, table, states, &mut Vec::new(), &mut out);
    out
}

fn fill(encoder: &LaneEncoder, table: &QTable, states: &[[f32; 4]], cells: &mut Vec<[u32; TILINGS]>, out: &mut Vec<f32>) {
    let m = table.modules();
    cells.clear();
    cells.resize(states.len(), [0; TILINGS]);
    encoder.cells_batch(states, cells);
    out.clear();
    out.resize(states.len() * m * 2 * OUT_STRIDE, 0.0);
    for (s, c) in cells.iter().enumerate() {
        for module in 0..m {
            for joint in 0..2 {
                let q = table.q_lanes(module, joint, c);
                let o = ((s * m + module) * 2 + joint) * OUT_STRIDE;
                out[o..o + OUT_STRIDE].copy_from_slice(&q.0);
            }
        }
    }
}
