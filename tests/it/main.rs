//! The integration tests, one binary of modules (one link instead of sixteen). Only
//! `tests/allocations.rs` stands apart: it installs a counting global allocator.

mod agent;
mod checkpoint;
mod cli;
mod common;
mod dynamics;
mod env;
mod found;
mod fuzz;
#[cfg(feature = "gpu")]
mod gpu;
mod layers;
mod learner;
mod measures;
mod noise;
mod physics;
mod presets;
mod render;
mod slurm;
mod stats;
mod sweep;
mod training;
mod world;
