//! The weights of a learner's Q-modules: M modules × N = 2 Q-networks (joints) × 11 CMACs
//! (actions) × 20,736 weights (SPEC §3).
//!
//! Layout: `[module][joint][tiling][cell][action]`, the 11 action weights of one cell padded
//! to 16 floats, one 64-byte cache line. Evaluating the 11 Q-values of a joint reads K = 4
//! lines; the mathematics is that of 11 separate CMACs.

use rand_core::Rng;

use super::pages::Pages;
use super::{CELLS, TILINGS};
use crate::rng::uniform;
use crate::simd::{F32s, Mask};

/// Actions per joint (the paper's A has 11 position changes).
pub const ACTIONS: usize = 11;
/// Floats per cell: the 11 action weights and padding to a cache line.
pub const STRIDE: usize = 16;
/// Joints (Q-networks per module), N.
pub const JOINTS: usize = 2;

/// The 11 action weights of one cell.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct Cell(pub [f32; STRIDE]);

/// One cell of `QTable::random`: 11 weights uniform in (−init, init), padding zero.
#[inline]
fn random_cell<R: Rng>(init: f64, rng: &mut R) -> Cell {
    let mut c = [0.0f32; STRIDE];
    for w in &mut c[..ACTIONS] {
        *w = (init * (2.0 * uniform(rng) - 1.0)) as f32;
    }
    Cell(c)
}

/// Bytes of one cell as stored: its 11 weights, little-endian.
const CELL_BYTES: usize = ACTIONS * 4;

impl Cell {
    /// The stored bytes of the cell (padding left out).
    #[inline]
    fn bytes(&self) -> [u8; CELL_BYTES] {
        let mut out = [0u8; CELL_BYTES];
        for (b, w) in out.chunks_exact_mut(4).zip(&self.0[..ACTIONS]) {
            b.copy_from_slice(&w.to_le_bytes());
        }
        out
    }

    /// The cell of `bytes` (padding zero); `bytes` holds exactly `CELL_BYTES`.
    #[inline]
    fn from_bytes(bytes: &[u8]) -> Cell {
        let mut c = [0.0f32; STRIDE];
        for (w, b) in c.iter_mut().zip(bytes.chunks_exact(4)) {
            *w = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        }
        Cell(c)
    }
}

/// The Q-weights of all modules of one learner, in 2 MB pages of their own where the OS
/// allows it (`cmac::pages`).
#[derive(Clone, Debug, PartialEq)]
pub struct QTable {
    modules: usize,
    cells: Pages<Cell>,
}

impl QTable {
    /// M modules with every weight drawn uniformly from (−init, init); padding is zero.
    pub fn random<R: Rng>(modules: usize, init: f64, rng: &mut R) -> Self {
        let n = modules * JOINTS * TILINGS * CELLS;
        Self { modules, cells: Pages::from_fn(n, |_| random_cell(init, rng)) }
    }

    /// The cells that differ from those `random(modules, init, rng)` draws (bit for bit, so
    /// a NaN or a −0 counts as changed), as a bitmap in layout order (bit i%8 of byte i/8),
    /// followed by the 11 weights of each changed cell as little-endian bytes: a table that
    /// has learnt in part of its input space is stored in proportion to that part. The
    /// initial cells are drawn again one at a time, never held.
    pub fn changes_from_random<R: Rng>(&self, init: f64, rng: &mut R) -> Vec<u8> {
        let mut bitmap = vec![0u8; self.cells.len().div_ceil(8)];
        let mut weights = Vec::new();
        for (i, c) in self.cells.iter().enumerate() {
            let initial = random_cell(init, rng);
            if c.0.iter().zip(&initial.0).any(|(a, b)| a.to_bits() != b.to_bits()) {
                bitmap[i / 8] |= 1 << (i % 8);
                weights.extend_from_slice(&c.bytes());
            }
        }
        bitmap.extend(weights);
        bitmap
    }

    /// The table of `changes_from_random`: `random(modules, init, rng)` with the changed
    /// cells written over it; `None` if the bytes do not fit `modules`.
    pub fn from_changes<R: Rng>(modules: usize, init: f64, rng: &mut R, bytes: &[u8]) -> Option<Self> {
        let mut table = Self::random(modules, init, rng);
        let n = table.cells.len();
        let (bitmap, weights) = bytes.split_at_checked(n.div_ceil(8))?;
        let changed: Vec<usize> = (0..n).filter(|&i| bitmap[i / 8] >> (i % 8) & 1 == 1).collect();
        if weights.len() != changed.len() * CELL_BYTES {
            return None;
        }
        for (&i, chunk) in changed.iter().zip(weights.chunks_exact(CELL_BYTES)) {
            table.cells[i] = Cell::from_bytes(chunk);
        }
        Some(table)
    }

    /// M modules, every weight zero (for tests).
    pub fn zeros(modules: usize) -> Self {
        let n = modules * JOINTS * TILINGS * CELLS;
        Self { modules, cells: Pages::from_fn(n, |_| Cell([0.0; STRIDE])) }
    }

    pub fn modules(&self) -> usize {
        self.modules
    }

    #[inline(always)]
    fn at(&self, module: usize, joint: usize, tiling: usize, cell: u32) -> usize {
        ((module * JOINTS + joint) * TILINGS + tiling) * CELLS + cell as usize
    }

    /// All 11 Q-values q_{module, joint}(x, ·) of the input whose active cells are `cells`:
    /// each the sum of its K active weights. The 16 floats of each active cell are added as
    /// one 16-lane vector (one AVX-512 register, two AVX2 ones); the result equals
    /// [`QTable::q_all_scalar`] bit for bit (the same additions in the same order).
    #[inline(always)]
    pub fn q_all(&self, module: usize, joint: usize, cells: &[u32; TILINGS]) -> [f32; ACTIONS] {
        let q = self.q_lanes(module, joint, cells);
        let mut out = [0.0; ACTIONS];
        out.copy_from_slice(&q.0[..ACTIONS]);
        out
    }

    /// The 16 sums of `q_all` (11 Q-values and 5 padding zeros) as one lane vector.
    #[inline(always)]
    pub fn q_lanes(&self, module: usize, joint: usize, cells: &[u32; TILINGS]) -> F32s<STRIDE> {
        let mut sum = F32s::splat(0.0);
        for (k, &c) in cells.iter().enumerate() {
            sum = sum + F32s(self.cells[self.at(module, joint, k, c)].0);
        }
        sum
    }

    /// max_a q_{module, joint}(x, a): the largest of `q_all` as `f32::max` folds it.
    #[inline(always)]
    pub fn max_q(&self, module: usize, joint: usize, cells: &[u32; TILINGS]) -> f32 {
        F32s::select(Mask::first(ACTIONS), self.q_lanes(module, joint, cells), F32s::splat(f32::NEG_INFINITY)).max_lane()
    }

    /// `q_all` one action and one weight at a time: the scalar reference of the SIMD path.
    pub fn q_all_scalar(&self, module: usize, joint: usize, cells: &[u32; TILINGS]) -> [f32; ACTIONS] {
        let mut out = [0.0f32; ACTIONS];
        for (a, q) in out.iter_mut().enumerate() {
            for (k, &c) in cells.iter().enumerate() {
                *q += self.cells[self.at(module, joint, k, c)].0[a];
            }
        }
        out
    }

    /// Hints the CPU to fetch the lines of `q_all(module, joint, cells)` ahead of use.
    #[inline(always)]
    pub fn prefetch(&self, module: usize, joint: usize, cells: &[u32; TILINGS]) {
        for (k, &c) in cells.iter().enumerate() {
            let p = &self.cells[self.at(module, joint, k, c)] as *const Cell;
            #[cfg(target_arch = "x86_64")]
            // SAFETY: a prefetch of a valid address has no effect on memory or program state.
            unsafe {
                std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p as *const i8);
            }
            #[cfg(not(target_arch = "x86_64"))]
            let _ = p;
        }
    }

    /// One Q-value q_{module, joint}(x, action).
    #[inline(always)]
    pub fn q(&self, module: usize, joint: usize, cells: &[u32; TILINGS], action: usize) -> f32 {
        let mut sum = 0.0f32;
        for (k, &c) in cells.iter().enumerate() {
            sum += self.cells[self.at(module, joint, k, c)].0[action];
        }
        sum
    }

    /// A learning step of size α on one CMAC output: α/K × `error` is added to each of its
    /// K active weights, so the output moves by α × `error`.
    #[inline(always)]
    pub fn learn(&mut self, module: usize, joint: usize, cells: &[u32; TILINGS], action: usize, alpha: f32, error: f32) {
        let step = alpha / TILINGS as f32 * error;
        for (k, &c) in cells.iter().enumerate() {
            let i = self.at(module, joint, k, c);
            self.cells[i].0[action] += step;
        }
    }

    /// The largest |weight| (∞ if any weight is not finite): a cheap watch on divergence,
    /// since no true Q-value exceeds a few units.
    pub fn max_abs(&self) -> f32 {
        let mut m = F32s::<STRIDE>::splat(0.0);
        let mut finite = true;
        for c in self.cells.iter() {
            let a = F32s(c.0).abs();
            finite &= !(!a.lt(F32s::splat(f32::INFINITY))).any();
            m = m.max(a);
        }
        if finite {
            m.0.iter().copied().fold(0.0, f32::max)
        } else {
            f32::INFINITY
        }
    }

    /// Every cell, module by module (for GPU upload).
    pub fn as_slice(&self) -> &[Cell] {
        &self.cells
    }

    /// The 11 real weights of every cell in layout order, as little-endian bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.cells.len() * CELL_BYTES);
        for c in self.cells.iter() {
            out.extend_from_slice(&c.bytes());
        }
        out
    }

    /// The CRC-32 of `to_bytes()`, computed without building it.
    pub fn crc32(&self) -> u32 {
        let mut h = crc32fast::Hasher::new();
        for c in self.cells.iter() {
            h.update(&c.bytes());
        }
        h.finalize()
    }

    /// The table of `to_bytes`; `None` if the length does not fit `modules`.
    pub fn from_bytes(modules: usize, bytes: &[u8]) -> Option<Self> {
        let n = modules * JOINTS * TILINGS * CELLS;
        if bytes.len() != n * CELL_BYTES {
            return None;
        }
        let cells = Pages::from_fn(n, |i| Cell::from_bytes(&bytes[i * CELL_BYTES..(i + 1) * CELL_BYTES]));
        Some(Self { modules, cells })
    }
}
