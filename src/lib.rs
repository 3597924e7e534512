//! cqlarm: Compositional Q-Learning (Tham & Prager) on a batched two-link manipulator.
//!
//! The data flow is one way: configuration ([`experiment::Experiment`]) → engine (arms and
//! learners in lanes, [`engine`]) → run directory ([`output`]) → report ([`report`]).
//!
//! - [`arm`]: the two-link arm (SPEC §1) — parameters and world as data, the scalar f64
//!   reference and the batched f32 structure-of-arrays kernel;
//! - [`cmac`], [`learner`], [`tasks`]: the CMAC Q-modules, the CQ-L update (SPEC §3–§4) and
//!   the tasks and rewards (SPEC §2);
//! - [`engine`]: learners × arms in lockstep, greedy evaluation and decomposition;
//! - [`train`]: one learner's run directory; [`simulate`]: physics-only JSON cases;
//! - [`simd`], [`rng`]: the lane abstraction and the random streams every draw comes from.

pub mod arm;
pub mod cmac;
pub mod engine;
pub mod experiment;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod learner;
pub mod output;
pub mod report;
pub mod rng;
pub mod simd;
pub mod simulate;
pub mod sweep;
pub mod tasks;
pub mod train;
