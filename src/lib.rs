//! cqlarm: Compositional Q-Learning (Tham & Prager) on a batched two-link manipulator.
//!
//! The data flow is one way: configuration → engine (arms and learners in lanes) → run
//! directory → report. This crate so far holds the arm (SPEC §1): [`arm::ArmParams`] and
//! [`arm::World`] are data; [`arm::reference`] is the scalar f64 reference and
//! [`arm::lanes`] the batched f32 structure-of-arrays kernel; [`simulate`] runs a JSON case
//! through the physics; [`report`] draws the world (the paper's Figure 2).

pub mod arm;
pub mod cmac;
pub mod engine;
pub mod experiment;
pub mod learner;
pub mod report;
pub mod rng;
pub mod simd;
pub mod simulate;
pub mod tasks;
