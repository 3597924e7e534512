//! The learner's scalar twins, kept for the tests as `arm::reference` is for the physics: one
//! arm's action draw written plainly, which the batched draw of the engine
//! ([`ActionDraws`](super::ActionDraws), eight arms side by side) must equal bit for bit
//! (`tests/it/learner.rs`). Nothing in training calls it.

use rand_core::Rng;

use super::{draw, softmax_each, Cells, Learner};
use crate::cmac::table::JOINTS;
use crate::cmac::ACTIONS;

/// a_j drawn from P(a) ∝ exp(β q_{module, j}(x, a)) for each joint (Eq. 2), for one arm: both
/// joints' distributions side by side, then the draws in joint order.
pub fn draw_actions<R: Rng>(learner: &Learner, module: usize, x: &Cells, beta: f32, rng: &mut R) -> [usize; JOINTS] {
    let mut q = [[0.0; ACTIONS]; JOINTS];
    let mut rows: [&[f32]; JOINTS] = [&[]; JOINTS];
    for (j, (q, row)) in q.iter_mut().zip(&mut rows).enumerate() {
        *q = learner.q.q_all(module, j, x);
        *row = q;
    }
    let p = softmax_each::<JOINTS, ACTIONS>(rows, beta);
    let mut a = [0; JOINTS];
    for (a, p) in a.iter_mut().zip(&p) {
        *a = draw(p, rng);
    }
    a
}
