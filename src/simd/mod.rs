//! A small lane abstraction for the f32 hot loops, and runtime selection of the
//! instruction set.
//!
//! [`F32s<N>`] holds N f32 lanes (8 unless said otherwise) and reads like scalar arithmetic;
//! every operation is a fixed-length loop that LLVM turns into vector instructions. The same
//! source is compiled several times (plain x86-64, AVX2, AVX-512; 8 and 16 lanes) and a
//! [`Choice`] of instruction set and lane width, measured at start-up
//! (`arm::choice::chosen`), picks one at run time (stable Rust has no `std::simd`). No
//! operation is fused (Rust never contracts `a * b + c` into an FMA) and every lane function
//! used here is exactly rounded IEEE arithmetic, so every choice gives bit-identical results
//! — tested in `tests/it/physics.rs`, `tests/it/learner.rs` and `tests/it/training.rs`.
//!
//! `lanes` holds the lane types, `dispatch` the choice and the
//! `multiversion!` macro (`use crate::simd::multiversion`), `zmm` the AVX-512 register type.

mod dispatch;
mod lanes;
#[cfg(target_arch = "x86_64")]
pub(crate) mod zmm;

pub(crate) use dispatch::multiversion;
pub use dispatch::{Available, Choice, Isa, CHOICE_VAR, LANE_WIDTHS};
pub use lanes::*;

/// What the lane tests share: a xorshift stream (this module sits below `rng`) and the
/// special values every lane operation is checked on.
#[cfg(test)]
pub(crate) mod testing {
    /// The xorshift64 stream from `state` (not 0).
    pub fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        }
    }

    /// NaN, ±∞, ±0, ± a subnormal, the largest finite values.
    pub const SPECIALS: [f32; 9] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0, 1e-40, -1e-40, f32::MAX, f32::MIN];
}
