//! Sixteen f32 lanes held in one AVX-512 register, for the physics kernel's AVX-512 build.
//!
//! The portable lane arrays ([`F32s<16>`](super::F32s)) leave the registers to LLVM's
//! vectoriser, which at 16 lanes keeps most values in memory: the kernel's chain of RK4
//! stages then waits on loads and stores. A [`Zmm`] is an `__m512` from start to end, so one
//! chunk of 16 arms takes the instructions and the latency of one chunk of 8.
//!
//! A `Zmm` may only be made and used where the CPU has AVX-512 F: every method runs AVX-512
//! instructions. The proof is an [`Avx512`] token, which only [`Avx512::detect`] makes: the
//! engine's `arm::lanes::period_zmm`, the one place that computes on `Zmm`, takes one, and
//! the tests get one before they start. The module is private to the crate, and the
//! constructors check it again in debug builds.

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use super::{LaneMask, Lanes};

/// Sixteen f32 lanes in one register.
#[derive(Clone, Copy, Debug)]
pub struct Zmm(__m512);

/// Sixteen lane flags in one mask register.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ZmmMask(__mmask16);

/// Whether this CPU runs [`Zmm`].
fn available() -> bool {
    super::Isa::available_cached().avx512
}

/// Proof that this CPU has what a [`Zmm`] and the AVX-512 build need (AVX-512 F, VL, DQ and BW,
/// with AVX2 and FMA: [`Isa::Avx512`](super::Isa::Avx512)): only [`Avx512::detect`] makes one.
#[derive(Clone, Copy, Debug)]
pub struct Avx512(());

impl Avx512 {
    /// The token, where this CPU has the features.
    pub fn detect() -> Option<Avx512> {
        available().then_some(Avx512(()))
    }
}

macro_rules! binary {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for Zmm {
            type Output = Zmm;
            #[inline(always)]
            fn $method(self, o: Zmm) -> Zmm {
                // SAFETY: a Zmm exists only where the CPU has AVX-512 F (module doc).
                Zmm(unsafe { $intrinsic(self.0, o.0) })
            }
        }
    };
}
binary!(Add, add, _mm512_add_ps);
binary!(Sub, sub, _mm512_sub_ps);
binary!(Mul, mul, _mm512_mul_ps);
binary!(Div, div, _mm512_div_ps);

macro_rules! compare {
    ($name:ident, $predicate:ident) => {
        #[inline(always)]
        fn $name(self, o: Zmm) -> ZmmMask {
            // SAFETY: a Zmm exists only where the CPU has AVX-512 F (module doc).
            ZmmMask(unsafe { _mm512_cmp_ps_mask::<$predicate>(self.0, o.0) })
        }
    };
}

impl Zmm {
    /// The lanes' bits with `op` applied to them and the splatted `m`.
    #[inline(always)]
    fn bits_op(self, m: u32, op: unsafe fn(__m512i, __m512i) -> __m512i) -> Zmm {
        // SAFETY: as above.
        unsafe { Zmm(_mm512_castsi512_ps(op(_mm512_castps_si512(self.0), _mm512_set1_epi32(m as i32)))) }
    }
}

impl Neg for Zmm {
    type Output = Zmm;
    /// The sign bit flipped (as [`F32s`](super::F32s)' negation: −0 for +0, NaN kept NaN).
    #[inline(always)]
    fn neg(self) -> Zmm {
        self.bits_op(0x8000_0000, _mm512_xor_si512)
    }
}

impl Lanes<16> for Zmm {
    type Mask = ZmmMask;
    #[inline(always)]
    fn splat(v: f32) -> Zmm {
        debug_assert!(available());
        // SAFETY: as above (checked in debug builds).
        Zmm(unsafe { _mm512_set1_ps(v) })
    }
    #[inline(always)]
    fn from_array(a: [f32; 16]) -> Zmm {
        debug_assert!(available());
        // SAFETY: as above; the load reads the 16 floats of `a`.
        Zmm(unsafe { _mm512_loadu_ps(a.as_ptr()) })
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 16] {
        let mut a = [0.0; 16];
        // SAFETY: as above; the store writes the 16 floats of `a`.
        unsafe { _mm512_storeu_ps(a.as_mut_ptr(), self.0) };
        a
    }
    #[inline(always)]
    fn select(m: ZmmMask, a: Zmm, b: Zmm) -> Zmm {
        // SAFETY: as above. The blend takes its second operand where the mask bit is set.
        Zmm(unsafe { _mm512_mask_blend_ps(m.0, b.0, a.0) })
    }
    // Ordered and quiet: false where a lane is NaN, like `<` on f32.
    compare!(lt, _CMP_LT_OQ);
    compare!(le, _CMP_LE_OQ);
    compare!(gt, _CMP_GT_OQ);
    compare!(ge, _CMP_GE_OQ);
    /// One `vminps`, whose result is its first operand where that is less than the second
    /// and the second otherwise (NaN and ±0 ties included): the trait's select, bit for bit.
    #[inline(always)]
    fn min(self, o: Zmm) -> Zmm {
        // SAFETY: as above.
        Zmm(unsafe { _mm512_min_ps(self.0, o.0) })
    }
    /// One `vmaxps`: as [`Zmm::min`], the first operand where it is greater.
    #[inline(always)]
    fn max(self, o: Zmm) -> Zmm {
        // SAFETY: as above.
        Zmm(unsafe { _mm512_max_ps(self.0, o.0) })
    }
    /// One `vfpclassps` for NaN (quiet and signalling) and ±∞, negated.
    #[inline(always)]
    fn is_finite(self) -> ZmmMask {
        // SAFETY: as above (AVX-512 DQ is part of the check).
        ZmmMask(!unsafe { _mm512_fpclass_ps_mask::<0x99>(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> Zmm {
        self.bits_op(0x7FFF_FFFF, _mm512_and_si512)
    }
    #[inline(always)]
    fn bits_eq(self, and: u32, eq: u32) -> ZmmMask {
        let masked = self.bits_op(and, _mm512_and_si512);
        // SAFETY: as above.
        ZmmMask(unsafe { _mm512_cmpeq_epi32_mask(_mm512_castps_si512(masked.0), _mm512_set1_epi32(eq as i32)) })
    }
    #[inline(always)]
    fn flip_sign_on_bit1(self, t: Zmm, add: u32) -> Zmm {
        // SAFETY: as above.
        unsafe {
            let bits = _mm512_add_epi32(_mm512_castps_si512(t.0), _mm512_set1_epi32(add as i32));
            let sign = _mm512_and_si512(_mm512_slli_epi32::<30>(bits), _mm512_set1_epi32(i32::MIN));
            Zmm(_mm512_castsi512_ps(_mm512_xor_si512(_mm512_castps_si512(self.0), sign)))
        }
    }
}

impl BitAnd for ZmmMask {
    type Output = ZmmMask;
    #[inline(always)]
    fn bitand(self, o: ZmmMask) -> ZmmMask {
        ZmmMask(self.0 & o.0)
    }
}

impl BitOr for ZmmMask {
    type Output = ZmmMask;
    #[inline(always)]
    fn bitor(self, o: ZmmMask) -> ZmmMask {
        ZmmMask(self.0 | o.0)
    }
}

impl Not for ZmmMask {
    type Output = ZmmMask;
    #[inline(always)]
    fn not(self) -> ZmmMask {
        ZmmMask(!self.0)
    }
}

impl LaneMask<16> for ZmmMask {
    #[inline(always)]
    fn from_array(a: [bool; 16]) -> ZmmMask {
        let mut m = 0u16;
        for (i, &a) in a.iter().enumerate() {
            m |= (a as u16) << i;
        }
        ZmmMask(m)
    }
    #[inline(always)]
    fn to_array(self) -> [bool; 16] {
        let mut a = [false; 16];
        for (i, a) in a.iter_mut().enumerate() {
            *a = self.0 >> i & 1 != 0;
        }
        a
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0 != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The token is made exactly where the start-up detection finds AVX-512 (the choice
    /// `avx512x16` is offered), and nowhere else.
    #[test]
    fn the_token_is_made_where_the_cpu_has_avx512() {
        assert_eq!(Avx512::detect().is_some(), crate::simd::Isa::available().contains(&crate::simd::Isa::Avx512));
    }

    use crate::simd::testing::{xorshift, SPECIALS};
    use crate::simd::F32s;

    /// Every operation of the kernel on random and special lanes: the same bits as the lane
    /// arrays.
    #[test]
    fn zmm_gives_the_bits_of_the_lane_arrays() {
        let Some(_cpu) = Avx512::detect() else { return };
        let mut next = xorshift(0x2545_f491_4f6c_dd1d);
        let same = |a: [f32; 16], b: [f32; 16]| a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits());
        for case in 0..20_000 {
            let mut lanes = [[0.0f32; 16]; 2];
            for l in lanes.iter_mut().flatten() {
                let r = next();
                *l = if r.is_multiple_of(17) {
                    SPECIALS[(r >> 8) as usize % SPECIALS.len()]
                } else {
                    (((r >> 11) as f64 / (1u64 << 53) as f64) * 200.0 - 100.0) as f32
                };
            }
            if case % 5 == 0 {
                lanes[1] = lanes[0];
            }
            let (a, b) = (F32s(lanes[0]), F32s(lanes[1]));
            let (za, zb) = (Zmm::from_array(lanes[0]), Zmm::from_array(lanes[1]));
            assert!(same((a + b).0, (za + zb).to_array()));
            assert!(same((a - b).0, (za - zb).to_array()));
            assert!(same((a * b).0, (za * zb).to_array()));
            assert!(same((a / b).0, (za / zb).to_array()));
            assert!(same((-a).0, (-za).to_array()));
            assert!(same(Lanes::min(a, b).0, za.min(zb).to_array()));
            assert!(same(Lanes::max(a, b).0, za.max(zb).to_array()));
            assert!(same(Lanes::abs(a).0, za.abs().to_array()));
            assert_eq!(Lanes::lt(a, b).to_array(), za.lt(zb).to_array());
            assert_eq!(Lanes::le(a, b).to_array(), za.le(zb).to_array());
            assert_eq!(Lanes::gt(a, b).to_array(), za.gt(zb).to_array());
            assert_eq!(Lanes::ge(a, b).to_array(), za.ge(zb).to_array());
            assert_eq!(Lanes::is_finite(a).to_array(), za.is_finite().to_array());
            let m = Lanes::lt(a, b);
            assert!(same(<F32s<16> as Lanes<16>>::select(m, a, b).0, Zmm::select(za.lt(zb), za, zb).to_array()));
            for add in [0, 1] {
                assert!(same(a.flip_sign_on_bit1(b, add).0, za.flip_sign_on_bit1(zb, add).to_array()));
            }
            let (s, c) = a.sincos();
            let (zs, zc) = crate::simd::sincos(za);
            assert!(same(s.0, zs.to_array()) && same(c.0, zc.to_array()), "sincos of {:?}", a.0);
        }
    }
}
