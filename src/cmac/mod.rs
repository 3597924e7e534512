//! Albus CMAC (SPEC §3): the coarse coding of the state (θ1, θ̇1, θ2, θ̇2) into K = 4
//! overlapping tilings, and the weight tables of the Q-networks.
//!
//! - [`index`]: which cell of each tiling an input falls in (f64 reference and f32 lanes);
//! - [`table`]: the weights of M modules × 2 joints × 11 actions, laid out so that the 11
//!   action weights of one cell are one cache line.

pub mod index;
pub mod table;

pub use index::{Encoder, TILINGS};
pub use table::{QTable, ACTIONS};

/// Position resolution Δp, rad.
pub const DELTA_POSITION: f64 = 0.125;
/// Velocity resolution Δv, rad/s.
pub const DELTA_VELOCITY: f64 = 1.0;
/// Cells of one tiling over a position input (Albus' Qp).
pub const QP: usize = 12;
/// Cells of one tiling over a velocity input (Albus' Qv).
pub const QV: usize = 6;
/// Cells of one tiling: Qp · Qv · Qp · Qv = 5,184.
pub const CELLS: usize = QP * QV * QP * QV;
/// Weights of one CMAC: K · 5,184 = 20,736 (the paper's number).
pub const WEIGHTS_PER_CMAC: usize = TILINGS * CELLS;
/// Velocities are clamped to ±this before coding, rad/s.
pub const VELOCITY_LIMIT: f64 = 10.0;

/// Floats per (state, module, joint) in [`q_values_batch`]'s output: 11 Q-values, 5 zeros.
pub const OUT_STRIDE: usize = table::STRIDE;

/// The Q-values of every state for every module, joint and action, laid out
/// `[state][module][joint][16]` — the CPU side of the Q-evaluation interface whose GPU side
/// is `gpu::GpuQ` (the same numbers, bit for bit).
pub fn q_values_batch(encoder: &index::LaneEncoder, table: &QTable, states: &[[f32; 4]]) -> Vec<f32> {
    let m = table.modules();
    let mut cells = vec![[0u32; TILINGS]; states.len()];
    encoder.cells_batch(states, &mut cells);
    let mut out = vec![0.0f32; states.len() * m * 2 * OUT_STRIDE];
    for (s, c) in cells.iter().enumerate() {
        for module in 0..m {
            for joint in 0..2 {
                let (lo, hi) = table.q_lanes(module, joint, c);
                let o = ((s * m + module) * 2 + joint) * OUT_STRIDE;
                out[o..o + 8].copy_from_slice(&lo.0);
                out[o + 8..o + 16].copy_from_slice(&hi.0);
            }
        }
    }
    out
}
