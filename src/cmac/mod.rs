//! Albus CMAC (SPEC §3): the coarse coding of the state (θ1, θ̇1, θ2, θ̇2) into K = 4
//! overlapping tilings, the weight tables of the Q-networks, and the interface that
//! evaluates Q-values for a batch of states.
//!
//! - [`index`]: which cell of each tiling an input falls in (f64 reference and f32 lanes);
//! - [`table`]: the weights of M modules × 2 joints × 11 actions, laid out so that the 11
//!   action weights of one cell are one cache line;
//! - `pages`: the 2 MB-aligned memory a table lives in, backed by huge pages where Linux
//!   allows it;
//! - [`source`]: [`QSource`], the Q-evaluation interface, and its CPU implementation (the
//!   GPU one is `gpu::GpuQ`).

pub mod index;
mod pages;
pub mod source;
pub mod table;

pub use index::{Encoder, Resolution, TILINGS};
pub use source::{q_row, q_values_batch, CpuQ, QSource, OUT_STRIDE};
pub use table::{QTable, ACTIONS};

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
