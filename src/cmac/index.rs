//! CMAC indexing: the cell of each of the K tilings that an input falls in.
//!
//! Tiling k (0 ≤ k < K) has cells of width K·Δ offset by k·Δ (Albus' uniform offsets):
//! along input d its cell is ⌊(x_d − lo_d)/(K·Δ_d) + k/K⌋, clamped to the Q_d cells, and
//! the four per-input cells combine into one index in 0..5,184. Velocities are clamped to
//! ±10 rad/s first.
//!
//! Placement: tiling k covers [lo − kΔ, lo − kΔ + Q·K·Δ), so all K tilings together cover
//! [lo, lo + (Q·K − K + 1)Δ) — 5.625 rad for a position, 21 rad/s for a velocity. That span
//! is centred on the input's range (the joint's allowed range, or ±10 rad/s) with the centre
//! on a cell boundary: the boundaries of the K tilings then fall on a Δ grid through the
//! centre, which cuts ±10 rad/s into exactly 20 velocity states and the 3π/2 allowed range
//! into 38 position states (38 × 20 × 38 × 20 = 577,600), with a margin of 0.39–0.52 rad
//! beyond each joint limit for sensor noise.

use serde::{Deserialize, Serialize};

use super::{CELLS, QP, QV, VELOCITY_LIMIT};
use crate::simd::{Choice, F32s, W, W16};

/// Quantizing functions (tilings) per input, K.
pub const TILINGS: usize = 4;

/// The CMAC's quantizing resolution (SPEC §3): Δp for the positions, Δv for the velocities.
/// The numbers of cells are fixed (Qp = 12, Qv = 6, K = 4: the paper's 20,736 weights per
/// CMAC), so a resolution also sets the span the cells cover, K·Q·Δ − (K−1)·Δ.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Resolution {
    /// Δp, rad. Default 0.125 (the paper's).
    pub delta_position: f64,
    /// Δv, rad/s. Default 1.0 (the paper's).
    pub delta_velocity: f64,
}

impl Default for Resolution {
    fn default() -> Self {
        Self { delta_position: 0.125, delta_velocity: 1.0 }
    }
}

/// A resolution whose cells do not cover the inputs' ranges.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("cmac.{field} = {value}: {message}")]
pub struct ResolutionError {
    pub field: &'static str,
    pub value: f64,
    pub message: String,
}

impl Resolution {
    /// The span K·Q·Δ − (K−1)·Δ that every tiling covers, for Q cells of width K·Δ.
    fn coverage(delta: f64, q: usize) -> f64 {
        (q * TILINGS - (TILINGS - 1)) as f64 * delta
    }

    /// Checks that Δp covers the wider joint range and Δv the velocities ±10 rad/s.
    pub fn validate(&self, theta1_range: [f64; 2], theta2_range: [f64; 2]) -> Result<(), ResolutionError> {
        let span = (theta1_range[1] - theta1_range[0]).max(theta2_range[1] - theta2_range[0]);
        for (field, value, q, needed, what) in [
            ("delta_position", self.delta_position, QP, span, "the joint ranges"),
            ("delta_velocity", self.delta_velocity, QV, 2.0 * VELOCITY_LIMIT, "the velocities ±10 rad/s"),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ResolutionError { field, value, message: "must be positive and finite".into() });
            }
            if Self::coverage(value, q) < needed {
                let least = needed / (q * TILINGS - (TILINGS - 1)) as f64;
                return Err(ResolutionError {
                    field,
                    value,
                    message: format!("its {q} cells per tiling do not cover {what} (at least {least:.4})"),
                });
            }
        }
        Ok(())
    }
}

/// The coding of one CMAC input space: where each input's cells start and how wide they are.
#[derive(Clone, Debug, PartialEq)]
pub struct Encoder {
    /// Lower edge of cell 0 of tiling 0 for each input (θ1, θ̇1, θ2, θ̇2).
    pub lo: [f64; 4],
    /// Cell widths K·Δ of the inputs.
    pub width: [f64; 4],
}

/// Cells per input.
const CELLS_PER_INPUT: [usize; 4] = [QP, QV, QP, QV];

impl Encoder {
    /// The encoder for joint ranges θ1 ∈ `theta1_range`, θ2 ∈ `theta2_range` at the paper's
    /// resolution.
    pub fn new(theta1_range: [f64; 2], theta2_range: [f64; 2]) -> Self {
        Self::with_resolution(theta1_range, theta2_range, &Resolution::default())
    }

    /// The encoder at resolution `r`.
    pub fn with_resolution(theta1_range: [f64; 2], theta2_range: [f64; 2], r: &Resolution) -> Self {
        // lo = centre − Δ ⌊(Q K − (K − 1)) / 2⌋: the common coverage centred, the centre a boundary.
        let lo = |centre: f64, delta: f64, q: usize| centre - delta * ((q * TILINGS - (TILINGS - 1)) / 2) as f64;
        let centre = |r: [f64; 2]| 0.5 * (r[0] + r[1]);
        let (dp, dv) = (r.delta_position, r.delta_velocity);
        let k = TILINGS as f64;
        Self {
            lo: [lo(centre(theta1_range), dp, QP), lo(0.0, dv, QV), lo(centre(theta2_range), dp, QP), lo(0.0, dv, QV)],
            width: [k * dp, k * dv, k * dp, k * dv],
        }
    }

    /// The cell index (0..5,184) of input x in each tiling (the f64 reference).
    pub fn cells(&self, x: &[f64; 4]) -> [u32; TILINGS] {
        let mut out = [0u32; TILINGS];
        for (k, cell) in out.iter_mut().enumerate() {
            let mut index = 0usize;
            for d in 0..4 {
                let v = if d % 2 == 1 { x[d].clamp(-VELOCITY_LIMIT, VELOCITY_LIMIT) } else { x[d] };
                let c = ((v - self.lo[d]) / self.width[d] + k as f64 / TILINGS as f64).floor();
                let c = c.clamp(0.0, (CELLS_PER_INPUT[d] - 1) as f64) as usize;
                index = index * CELLS_PER_INPUT[d] + c;
            }
            *cell = index as u32;
        }
        debug_assert!(out.iter().all(|&c| (c as usize) < CELLS));
        out
    }

    /// The f32 constants of the lane version.
    pub fn lanes(&self) -> LaneEncoder {
        LaneEncoder { lo: self.lo.map(|v| v as f32), inv_width: self.width.map(|w| (1.0 / w) as f32) }
    }
}

/// The encoder in f32: the hot path's coding, one input at a time or W at once, with
/// bit-identical results either way.
#[derive(Clone, Debug)]
pub struct LaneEncoder {
    lo: [f32; 4],
    inv_width: [f32; 4],
}

/// The cell along one input: `u` is the scaled coordinate (x − lo)/(K Δ) of the input.
#[inline(always)]
fn cell_along(u: f32, tiling: usize, cells: usize) -> u32 {
    // u is first clamped to [−1, cells + 1] so the conversion below is exact and in range;
    // truncating (u + k/K + 1), a non-negative number, and subtracting 1 is the floor.
    let u = u.max(-1.0).min(cells as f32 + 1.0);
    let c = (u + tiling as f32 / TILINGS as f32 + 1.0) as i32 - 1;
    c.clamp(0, cells as i32 - 1) as u32
}

impl LaneEncoder {
    /// The coding's constants (lo, 1 / (K Δ)) per input, for the GPU kernel.
    pub fn constants(&self) -> ([f32; 4], [f32; 4]) {
        (self.lo, self.inv_width)
    }

    /// Scaled coordinates of an input, velocities clamped to ±10 rad/s.
    #[inline(always)]
    fn scaled(&self, d: usize, v: f32) -> f32 {
        let v = if d % 2 == 1 { v.max(-VELOCITY_LIMIT as f32).min(VELOCITY_LIMIT as f32) } else { v };
        (v - self.lo[d]) * self.inv_width[d]
    }

    /// Cells of each tiling for one input (θ1, θ̇1, θ2, θ̇2).
    #[inline(always)]
    pub fn cells_one(&self, x: [f32; 4]) -> [u32; TILINGS] {
        let u: [f32; 4] = std::array::from_fn(|d| self.scaled(d, x[d]));
        std::array::from_fn(|k| (0..4).fold(0u32, |index, d| index * CELLS_PER_INPUT[d] as u32 + cell_along(u[d], k, CELLS_PER_INPUT[d])))
    }

    /// Cells of each tiling for N inputs given as four lane vectors (θ1, θ̇1, θ2, θ̇2),
    /// computed across the lanes (the same operations as `cells_one`, so lane i equals
    /// `cells_one` of lane i's input bit for bit).
    #[inline(always)]
    pub fn cells<const N: usize>(&self, x: [F32s<N>; 4]) -> [[u32; N]; TILINGS] {
        let vlim = F32s::<N>::splat(VELOCITY_LIMIT as f32);
        let u: [F32s<N>; 4] = std::array::from_fn(|d| {
            let v = if d % 2 == 1 { x[d].max(-vlim).min(vlim) } else { x[d] };
            let u = (v - F32s::splat(self.lo[d])) * F32s::splat(self.inv_width[d]);
            u.max(F32s::splat(-1.0)).min(F32s::splat(CELLS_PER_INPUT[d] as f32 + 1.0))
        });
        let mut out = [[0u32; N]; TILINGS];
        for (k, cells) in out.iter_mut().enumerate() {
            let shift = F32s::<N>::splat(k as f32 / TILINGS as f32);
            let mut index = [0u32; N];
            for d in 0..4 {
                // (u + k/K) + 1, in the order `cell_along` adds them.
                let shifted = (u[d] + shift) + F32s::splat(1.0);
                let q = CELLS_PER_INPUT[d] as i32;
                for i in 0..N {
                    debug_assert!((0.0..q as f32 + 3.0).contains(&shifted.0[i]));
                    // SAFETY: `shifted` lies in [0, q + 2.75]: u was clamped to [−1, q + 1] by
                    // compares that let no NaN through. So the truncation is in range and `as`
                    // would give the same integer; unchecked, it is one vector conversion for
                    // all lanes, where `as`'s saturation and NaN rule cost compares and moves
                    // for each lane.
                    let t = unsafe { shifted.0[i].to_int_unchecked::<i32>() };
                    let c = (t - 1).clamp(0, q - 1) as u32;
                    index[i] = index[i] * q as u32 + c;
                }
            }
            *cells = index;
        }
        out
    }

    /// Cells of every observation `x` into `out`, compiled for this machine's chosen
    /// instruction set and lane width ([`crate::arm::choice::chosen`]).
    pub fn cells_batch(&self, x: &[[f32; 4]], out: &mut [[u32; TILINGS]]) {
        self.cells_batch_with(crate::arm::choice::chosen().choice, x, out);
    }

    /// [`LaneEncoder::cells_batch`] with instruction set and lane width `choice` (for tests:
    /// every choice gives the same cells).
    pub fn cells_batch_with(&self, choice: Choice, x: &[[f32; 4]], out: &mut [[u32; TILINGS]]) {
        match choice.lanes {
            W16 => encode_x16(choice.isa, self, x, out),
            _ => encode_x8(choice.isa, self, x, out),
        }
    }
}

crate::simd::multiversion!(fn encode_x8(encoder: &LaneEncoder, x: &[[f32; 4]], out: &mut [[u32; TILINGS]]) => encode_all8);
crate::simd::multiversion!(fn encode_x16(encoder: &LaneEncoder, x: &[[f32; 4]], out: &mut [[u32; TILINGS]]) => encode_all16);

#[inline(always)]
fn encode_all8(encoder: &LaneEncoder, x: &[[f32; 4]], out: &mut [[u32; TILINGS]]) {
    encode_all::<W>(encoder, x, out)
}

#[inline(always)]
fn encode_all16(encoder: &LaneEncoder, x: &[[f32; 4]], out: &mut [[u32; TILINGS]]) {
    encode_all::<W16>(encoder, x, out)
}

#[inline(always)]
fn encode_all<const N: usize>(encoder: &LaneEncoder, x: &[[f32; 4]], out: &mut [[u32; TILINGS]]) {
    assert_eq!(x.len(), out.len());
    for (xs, os) in x.chunks(N).zip(out.chunks_mut(N)) {
        let lanes: [F32s<N>; 4] = std::array::from_fn(|d| F32s(std::array::from_fn(|i| xs.get(i).map_or(0.0, |v| v[d]))));
        let cells = encoder.cells(lanes);
        for (i, o) in os.iter_mut().enumerate() {
            *o = std::array::from_fn(|k| cells[k][i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmac::{CELLS, WEIGHTS_PER_CMAC};
    use crate::rng::{stream, uniform};

    fn encoder() -> Encoder {
        Encoder::new([std::f64::consts::FRAC_PI_4, 7.0 * std::f64::consts::FRAC_PI_4], [-2.356194490192345, 2.356194490192345])
    }

    #[test]
    fn sizes_are_the_papers() {
        assert_eq!(CELLS, 5_184);
        assert_eq!(WEIGHTS_PER_CMAC, 20_736);
        // Distinguishable states: 38 position intervals of Δp over the allowed 4.71 rad
        // (rounded up), 20 velocity intervals of Δv over ±10 rad/s.
        let positions = (1.5 * std::f64::consts::PI / 0.125).ceil() as usize;
        assert_eq!(positions * 20 * positions * 20, 577_600);
    }

    /// Distinct cell tuples met along one input swept over [a, b] (others fixed).
    fn states_along(e: &Encoder, d: usize, a: f64, b: f64) -> usize {
        let n = 200_000;
        let mut seen = 1;
        let mut prev = None;
        for i in 0..=n {
            let mut x = [3.0, 0.0, 0.0, 0.0];
            x[d] = a + (b - a) * i as f64 / n as f64;
            let c = e.cells(&x);
            if prev.is_some_and(|p| p != c) {
                seen += 1;
            }
            prev = Some(c);
        }
        seen
    }

    #[test]
    fn the_coding_distinguishes_38_positions_and_20_velocities() {
        let e = encoder();
        let eps = 1e-9;
        assert_eq!(states_along(&e, 1, -10.0, 10.0 - eps), 20);
        assert_eq!(states_along(&e, 3, -10.0, 10.0 - eps), 20);
        let (lo1, hi1) = (std::f64::consts::FRAC_PI_4 + eps, 7.0 * std::f64::consts::FRAC_PI_4 - eps);
        assert_eq!(states_along(&e, 0, lo1, hi1), 38);
        assert_eq!(states_along(&e, 2, -2.356194490192345 + eps, 2.356194490192345 - eps), 38);
        // The coding keeps resolving Δ steps for 0.375 rad beyond each joint limit (a margin
        // for sensor noise): 3 more states on each side, nothing clamped yet.
        for (d, a, b) in [(0, lo1 - 0.375, lo1), (0, hi1, hi1 + 0.375), (2, -2.3562 - 0.375, -2.3562), (2, 2.3562, 2.3562 + 0.375)] {
            assert!(states_along(&e, d, a, b) >= 3, "input {d} over [{a}, {b}]");
        }
    }

    #[test]
    fn each_tiling_gives_one_cell_in_range() {
        let e = encoder();
        let mut rng = stream(1, &[]);
        for _ in 0..10_000 {
            let x = [
                -3.0 + 12.0 * uniform(&mut rng),
                -30.0 + 60.0 * uniform(&mut rng),
                -6.0 + 12.0 * uniform(&mut rng),
                -30.0 + 60.0 * uniform(&mut rng),
            ];
            let c = e.cells(&x);
            assert!(c.iter().all(|&c| (c as usize) < CELLS));
        }
    }

    #[test]
    fn inputs_outside_the_covered_range_are_clamped() {
        let e = encoder();
        assert_eq!(e.cells(&[100.0, 50.0, -100.0, -50.0]), e.cells(&[20.0, 10.0, -20.0, -10.0]));
        // Velocities are clamped to ±10 rad/s before coding: 10 and 15 share every cell.
        assert_eq!(e.cells(&[3.0, 15.0, 0.0, -15.0]), e.cells(&[3.0, 10.0, 0.0, -10.0]));
        assert_ne!(e.cells(&[3.0, 9.5, 0.0, 0.0]), e.cells(&[3.0, 8.5, 0.0, 0.0]));
    }

    #[test]
    fn tilings_are_offset_by_one_resolution_step() {
        // Moving θ1 by Δp = 0.125 changes the θ1 cell of exactly one tiling (Albus' uniform
        // offsets): over K steps each tiling changes once.
        let e = encoder();
        let x0 = 2.0;
        let mut changes = [0usize; TILINGS];
        let mut prev = e.cells(&[x0, 0.0, 0.0, 0.0]);
        for step in 1..=TILINGS {
            let c = e.cells(&[x0 + 0.125 * step as f64 + 1e-9, 0.0, 0.0, 0.0]);
            let changed: Vec<usize> = (0..TILINGS).filter(|&k| c[k] != prev[k]).collect();
            assert!(changed.len() <= 1, "step {step}: tilings {changed:?} changed");
            for k in changed {
                changes[k] += 1;
            }
            prev = c;
        }
        assert_eq!(changes, [1; TILINGS]);
    }

    #[test]
    fn lane_encoder_matches_the_f64_encoder_away_from_cell_edges() {
        let e = encoder();
        let lanes = e.lanes();
        let mut rng = stream(2, &[]);
        let mut differ = 0;
        for _ in 0..100_000 {
            let x = [
                0.5 + 5.2 * uniform(&mut rng),
                -12.0 + 24.0 * uniform(&mut rng),
                -2.6 + 5.2 * uniform(&mut rng),
                -12.0 + 24.0 * uniform(&mut rng),
            ];
            let xf = x.map(|v| v as f32);
            differ += (e.cells(&xf.map(f64::from)) != lanes.cells_one(xf)) as usize;
        }
        // Only inputs within f32 rounding (~1e-7 relative) of an edge may differ.
        assert!(differ <= 5, "{differ} of 100000 differ");
        let batch: [F32s; 4] = std::array::from_fn(|d| F32s(std::array::from_fn(|i| (d as f32 - 1.5) * 1.3 + i as f32 * 0.37)));
        let c = lanes.cells(batch);
        for i in 0..W {
            let one = lanes.cells_one(std::array::from_fn(|d| batch[d].0[i]));
            assert_eq!(std::array::from_fn::<u32, TILINGS, _>(|k| c[k][i]), one);
        }
    }
}
