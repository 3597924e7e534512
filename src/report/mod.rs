//! Figures and reports (SPEC §7). So far: the world picture, the paper's Figure 2.

pub mod world;
