//! cqlarm: Compositional Q-Learning (Tham & Prager) on a batched two-link manipulator.
//!
//! The data flow is one way: configuration ([`experiment::Experiment`], a preset or a plan
//! file's variant) → engine (arms and learners in lanes, [`engine`]) → run directory
//! ([`rundir`]) → report ([`report`]). Modules are layered: a module imports only from the
//! layers below it (`tests/it/layers.rs` checks the `use crate::` lines against this order).
//! "SPEC §n" throughout the code is section n of `docs/spec.md`, the contract.
//!
//! 0. [`simd`], [`rng`], [`stats`], [`memory`], [`threads`]: the lane abstraction, the random
//!    streams every draw comes from, statistics across seeds, allocations a caller sizes, the
//!    thread pools a caller sizes;
//! 1. [`arm`]: the two-link arm (SPEC §1) — parameters and world as data, the scalar f64
//!    reference, the batched f32 kernel, the sampler and the world's analysis;
//! 2. [`cmac`]: the CMAC coding, the weight tables and the Q-evaluation interface (SPEC §3);
//!    [`render`]: frames of an arm in its world, and animated GIFs of them;
//! 3. `gpu` (feature `gpu`): the WGSL implementation of that interface (SPEC §8);
//! 4. [`tasks`]: tasks, augmenting bits, rewards (SPEC §2);
//! 5. [`learner`]: the CQ-L update (SPEC §4);
//! 6. [`experiment`]: what a run is, presets, variants and plan files;
//! 7. [`engine`]: learners × arms in lockstep, the rollout loop, greedy evaluation;
//! 8. [`measures`]: the timing measures of a learner from its per-cycle metrics;
//! 9. [`summary`]: the summary of a learner's run;
//! 10. [`rundir`]: the run directory's files, written atomically;
//! 11. [`train`], [`sweep`], [`simulate`], [`replay`]: the commands' logic; [`env`](mod@env): the arm and its tasks
//!     as a batched environment for outside learners (the Python face);
//! 12. [`agent`]: a trained learner as a policy for a loop outside cqlarm (the Python face's
//!     `Learner`);
//! 13. [`report`]: tables, statistics, claims and figures from run and sweep directories;
//! 14. [`error`]: the crate-level error the command line prints.

pub mod agent;
pub mod arm;
pub mod cmac;
pub mod engine;
pub mod env;
pub mod error;
pub mod experiment;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod learner;
pub mod measures;
pub mod memory;
pub mod render;
pub mod replay;
pub mod report;
pub mod rng;
pub mod rundir;
pub mod simd;
pub mod simulate;
pub mod stats;
pub mod summary;
pub mod sweep;
pub mod tasks;
pub mod threads;
pub mod train;

pub use error::Error;
