//! What a subnormal result costs this CPU: the 8-lane exponential of `simd::F32s::exp`
//! (Cephes expf: a polynomial times 2ⁿ, n clamped at −126) on arguments where the clamp
//! makes `p · 2⁻¹²⁶` subnormal (x = −100) and where it does not, with the lanes computed on
//! x as given (`clamp=false`, the code before 2026-12-15's third pass) or on max(x, −87.33)
//! (`clamp=true`, the code since). A standalone program, not part of the product:
//!
//!     rustc -O -C target-feature=+avx2,+fma experiments/speed/subnormal.rs -o /tmp/subnormal && /tmp/subnormal
// Cephes' coefficients as the library writes them, digits beyond f32 included.
#![allow(clippy::excessive_precision)]

use std::hint::black_box;
use std::time::Instant;

const N: usize = 8;

#[inline(always)]
fn exp8(x: [f32; N], clamp: bool) -> [f32; N] {
    const MAGIC: f32 = 12_582_912.0;
    let mut out = [0.0f32; N];
    for i in 0..N {
        let x0 = x[i];
        let x = if clamp { x0.max(-87.33) } else { x0 };
        let t = x * std::f32::consts::LOG2_E + MAGIC;
        let n = t - MAGIC;
        let r = (x - n * 0.693_359_4) - n * -2.121_944_4e-4;
        let p = (((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r + 1.666_666_5e-1) * r
            + 5.000_000_1e-1)
            * (r * r)
            + r
            + 1.0;
        let n = (t.to_bits() as i32 - MAGIC.to_bits() as i32).clamp(-126, 127);
        let y = p * f32::from_bits(((n + 127) as u32) << 23);
        let y = if x0 > 88.72 { f32::INFINITY } else { y };
        out[i] = if x0 < -87.33 { 0.0 } else { y };
    }
    out
}

/// Nanoseconds per 8-lane exponential of lanes all equal to `v` (the best of 5 rounds).
fn time(v: f32, clamp: bool) -> f64 {
    let iters = 2_000_000;
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let mut x = [v; N];
        let mut acc = 0.0f32;
        let t = Instant::now();
        for k in 0..iters {
            x[k % N] = black_box(v);
            let y = exp8(black_box(x), clamp);
            acc += y[0] + y[7];
        }
        black_box(acc);
        best = best.min(t.elapsed().as_nanos() as f64 / iters as f64);
    }
    best
}

fn main() {
    for clamp in [false, true] {
        for v in [-1.0f32, -50.0, -100.0, f32::NEG_INFINITY] {
            println!("clamp={clamp} x={v}: {:.1} ns per 8-lane exp", time(v, clamp));
        }
    }
}
