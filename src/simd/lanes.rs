//! The lane types: [`F32s<N>`] (N f32 lanes that read like scalar arithmetic, each operation
//! a fixed-length loop that LLVM turns into vector instructions), its masks, the [`Lanes`]
//! operations the physics kernel is written over, and the exactly rounded `exp` and `sincos`
//! every build shares.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Lanes per vector where code does not choose: one AVX2 register of f32.
pub const W: usize = 8;
/// The wide lane count: one AVX-512 register of f32 (and one 64-byte cache line).
pub const W16: usize = 16;

/// N f32 lanes (8 unless a type says otherwise).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct F32s<const N: usize = W>(pub [f32; N]);

/// N lane flags, all bits set for true.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C)]
pub struct Mask<const N: usize = W>(pub [u32; N]);

macro_rules! lanewise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const N: usize> $trait for F32s<N> {
            type Output = F32s<N>;
            #[inline(always)]
            fn $method(self, o: F32s<N>) -> F32s<N> {
                let mut r = [0.0; N];
                for i in 0..N {
                    r[i] = self.0[i] $op o.0[i];
                }
                F32s(r)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl<const N: usize> Neg for F32s<N> {
    type Output = F32s<N>;
    #[inline(always)]
    fn neg(self) -> F32s<N> {
        F32s::from_bits(self.to_bits().xor(0x8000_0000))
    }
}

macro_rules! compare {
    ($name:ident, $op:tt) => {
        #[inline(always)]
        pub fn $name(self, o: F32s<N>) -> Mask<N> {
            let mut r = [0u32; N];
            for i in 0..N {
                r[i] = if self.0[i] $op o.0[i] { u32::MAX } else { 0 };
            }
            Mask(r)
        }
    };
}

/// Integer lanes, for the bit manipulation of [`F32s`]' negation, `abs` and [`Lanes::bits_eq`].
#[derive(Clone, Copy)]
pub struct U32s<const N: usize>(pub [u32; N]);

impl<const N: usize> U32s<N> {
    #[inline(always)]
    fn and(self, m: u32) -> U32s<N> {
        U32s(self.0.map(|v| v & m))
    }
    #[inline(always)]
    fn xor(self, m: u32) -> U32s<N> {
        U32s(self.0.map(|v| v ^ m))
    }
    #[inline(always)]
    fn eq(self, v: u32) -> Mask<N> {
        Mask(self.0.map(|x| if x == v { u32::MAX } else { 0 }))
    }
}

impl<const N: usize> F32s<N> {
    #[inline(always)]
    pub fn splat(v: f32) -> F32s<N> {
        F32s([v; N])
    }
    /// The first N values of `s`.
    #[inline(always)]
    pub fn load(s: &[f32]) -> F32s<N> {
        let mut r = [0.0; N];
        r.copy_from_slice(&s[..N]);
        F32s(r)
    }
    /// Up to N values of `s`, the missing lanes set to `pad`.
    #[inline(always)]
    pub fn load_padded(s: &[f32], pad: f32) -> F32s<N> {
        // Lane by lane, not `copy_from_slice`: a copy of a length known only at run time is a
        // call to `memcpy`.
        let mut r = [pad; N];
        for (i, r) in r.iter_mut().enumerate() {
            if i < s.len() {
                *r = s[i];
            }
        }
        F32s(r)
    }
    /// Writes the first `s.len().min(N)` lanes to `s`.
    #[inline(always)]
    pub fn store(self, s: &mut [f32]) {
        let n = s.len().min(N);
        s[..n].copy_from_slice(&self.0[..n]);
    }
    #[inline(always)]
    fn to_bits(self) -> U32s<N> {
        U32s(self.0.map(f32::to_bits))
    }
    #[inline(always)]
    fn from_bits(b: U32s<N>) -> F32s<N> {
        F32s(b.0.map(f32::from_bits))
    }
    #[inline(always)]
    pub fn abs(self) -> F32s<N> {
        F32s::from_bits(self.to_bits().and(0x7FFF_FFFF))
    }
    #[inline(always)]
    pub fn min(self, o: F32s<N>) -> F32s<N> {
        F32s::select(self.lt(o), self, o)
    }
    #[inline(always)]
    pub fn max(self, o: F32s<N>) -> F32s<N> {
        F32s::select(self.gt(o), self, o)
    }
    /// The largest lane as `f32::max` folds them (NaN lanes ignored, −∞ if all are NaN),
    /// taken as a tree of halves: the maximum of finite values is exact, so the order of the
    /// comparisons changes nothing (except which zero of a +0/−0 tie is returned).
    #[inline(always)]
    pub fn max_lane(self) -> f32 {
        let mut a = self.0;
        let mut half = N / 2;
        while half > 0 {
            for i in 0..half {
                a[i] = a[i].max(a[i + half]);
            }
            half /= 2;
        }
        a[0].max(f32::NEG_INFINITY)
    }
    /// Lane-wise `if m { a } else { b }`.
    #[inline(always)]
    pub fn select(m: Mask<N>, a: F32s<N>, b: F32s<N>) -> F32s<N> {
        let (a, b) = (a.to_bits(), b.to_bits());
        let mut r = [0u32; N];
        for i in 0..N {
            r[i] = (m.0[i] & a.0[i]) | (!m.0[i] & b.0[i]);
        }
        F32s::from_bits(U32s(r))
    }
    compare!(lt, <);
    compare!(le, <=);
    compare!(gt, >);
    compare!(ge, >=);
    /// True where the lane is neither infinite nor NaN.
    #[inline(always)]
    pub fn is_finite(self) -> Mask<N> {
        self.abs().lt(F32s::splat(f32::INFINITY))
    }

    /// (sin x, cos x) in each lane: [`sincos`].
    #[inline(always)]
    pub fn sincos(self) -> (F32s<N>, F32s<N>) {
        sincos::<N, F32s<N>>(self)
    }
}

/// The lane operations of the physics kernel, so that one source runs on the portable lane
/// arrays [`F32s<N>`] and, under AVX-512, on sixteen lanes held in one register
/// (`zmm::Zmm`, private to the crate). Every operation is the exactly rounded IEEE one, lane by lane, and the
/// comparisons are ordered (false where a lane is NaN, like Rust's `<`), so every
/// implementation gives the same bits.
pub trait Lanes<const N: usize>:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    type Mask: LaneMask<N>;
    fn splat(v: f32) -> Self;
    fn from_array(a: [f32; N]) -> Self;
    fn to_array(self) -> [f32; N];
    /// Lane-wise `if m { a } else { b }`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    fn lt(self, o: Self) -> Self::Mask;
    fn le(self, o: Self) -> Self::Mask;
    fn gt(self, o: Self) -> Self::Mask;
    fn ge(self, o: Self) -> Self::Mask;
    /// The sign bit cleared.
    fn abs(self) -> Self;
    /// True where the lane's bits, masked with `and`, equal `eq`.
    fn bits_eq(self, and: u32, eq: u32) -> Self::Mask;
    /// `self` with its sign bit flipped in the lanes where bit 1 of `t`'s bits plus `add`
    /// (as integers, wrapping) is set: `select(m, -self, self)` for that mask `m`, in
    /// integer instructions (add, shift, and, xor) without a compare and a blend.
    fn flip_sign_on_bit1(self, t: Self, add: u32) -> Self;

    /// `self` where it is less than `o`, else `o`.
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Self::select(self.lt(o), self, o)
    }
    /// `self` where it is greater than `o`, else `o`.
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Self::select(self.gt(o), self, o)
    }
    /// True where the lane is neither infinite nor NaN.
    #[inline(always)]
    fn is_finite(self) -> Self::Mask {
        self.abs().lt(Self::splat(f32::INFINITY))
    }
}

/// Lane flags of a [`Lanes`] type.
pub trait LaneMask<const N: usize>: Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self> {
    fn from_array(a: [bool; N]) -> Self;
    fn to_array(self) -> [bool; N];
    fn any(self) -> bool;
}

/// 1.5 · 2²³: adding it to an f32 of magnitude below 2²² rounds it to an integer, which then
/// sits in the sum's low mantissa bits (sincos's quadrant, exp's power of two).
const MAGIC: f32 = 12_582_912.0;

/// (sin x, cos x) in each lane, within 2 ulp of the exact values for |x| < 1e4.
///
/// Cody–Waite reduction by multiples of π/2 (three-part constant; the rounding uses the
/// 1.5·2²³ trick, so no rounding instruction or int conversion is needed) and the Cephes
/// minimax polynomials on [−π/4, π/4]; quadrant selection is branch-free.
#[inline(always)]
pub fn sincos<const N: usize, V: Lanes<N>>(x: V) -> (V, V) {
    const P1: f32 = 1.570_312_5;
    const P2: f32 = 4.837_513e-4;
    const P3: f32 = 7.549_79e-8;
    let sp = V::splat;
    let t = x * sp(std::f32::consts::FRAC_2_PI) + sp(MAGIC);
    // The quadrant is t's two lowest bits.
    let j = t - sp(MAGIC);
    let r = ((x - j * sp(P1)) - j * sp(P2)) - j * sp(P3);
    let z = r * r;
    let sin_r = ((sp(-1.951_529_6e-4) * z + sp(8.332_161e-3)) * z + sp(-1.666_665_5e-1)) * z * r + r;
    let cos_r = ((sp(2.443_315_7e-5) * z + sp(-1.388_731_6e-3)) * z + sp(4.166_664_6e-2)) * z * z - sp(0.5) * z + sp(1.0);
    let odd = t.bits_eq(1, 1);
    let s = V::select(odd, cos_r, sin_r);
    let c = V::select(odd, sin_r, cos_r);
    // sin is negative in quadrants 2 and 3 (bit 1 of the quadrant q set), cos in quadrants 1
    // and 2 (bit 1 of q + 1 set): the sign flips of `select(q ∈ {2, 3}, -s, s)` and
    // `select(q ∈ {1, 2}, -c, c)`, bit for bit.
    (s.flip_sign_on_bit1(t, 0), c.flip_sign_on_bit1(t, 1))
}

impl<const N: usize> Lanes<N> for F32s<N> {
    type Mask = Mask<N>;
    #[inline(always)]
    fn splat(v: f32) -> Self {
        F32s::splat(v)
    }
    #[inline(always)]
    fn from_array(a: [f32; N]) -> Self {
        F32s(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f32; N] {
        self.0
    }
    #[inline(always)]
    fn select(m: Mask<N>, a: Self, b: Self) -> Self {
        F32s::select(m, a, b)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Mask<N> {
        F32s::lt(self, o)
    }
    #[inline(always)]
    fn le(self, o: Self) -> Mask<N> {
        F32s::le(self, o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> Mask<N> {
        F32s::gt(self, o)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> Mask<N> {
        F32s::ge(self, o)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F32s::abs(self)
    }
    #[inline(always)]
    fn bits_eq(self, and: u32, eq: u32) -> Mask<N> {
        self.to_bits().and(and).eq(eq)
    }
    #[inline(always)]
    fn flip_sign_on_bit1(self, t: Self, add: u32) -> Self {
        let (v, t) = (self.to_bits(), t.to_bits());
        let mut r = [0u32; N];
        for i in 0..N {
            r[i] = v.0[i] ^ (t.0[i].wrapping_add(add) << 30 & 0x8000_0000);
        }
        F32s::from_bits(U32s(r))
    }
}

impl<const N: usize> LaneMask<N> for Mask<N> {
    #[inline(always)]
    fn from_array(a: [bool; N]) -> Self {
        let mut m = [0; N];
        for (m, &a) in m.iter_mut().zip(&a) {
            *m = if a { u32::MAX } else { 0 };
        }
        Mask(m)
    }
    #[inline(always)]
    fn to_array(self) -> [bool; N] {
        let mut a = [false; N];
        for (a, &m) in a.iter_mut().zip(&self.0) {
            *a = m != 0;
        }
        a
    }
    #[inline(always)]
    fn any(self) -> bool {
        Mask::any(self)
    }
}

impl<const N: usize> Mask<N> {
    #[inline(always)]
    pub fn splat(v: bool) -> Mask<N> {
        Mask([if v { u32::MAX } else { 0 }; N])
    }
    /// The first `n` lanes true, the rest false.
    #[inline(always)]
    pub fn first(n: usize) -> Mask<N> {
        let mut m = [0; N];
        for (i, m) in m.iter_mut().enumerate() {
            if i < n {
                *m = u32::MAX;
            }
        }
        Mask(m)
    }
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(0, |a, &b| a | b) != 0
    }
}

impl<const N: usize> BitAnd for Mask<N> {
    type Output = Mask<N>;
    #[inline(always)]
    fn bitand(self, o: Mask<N>) -> Mask<N> {
        let mut r = [0u32; N];
        for i in 0..N {
            r[i] = self.0[i] & o.0[i];
        }
        Mask(r)
    }
}

impl<const N: usize> BitOr for Mask<N> {
    type Output = Mask<N>;
    #[inline(always)]
    fn bitor(self, o: Mask<N>) -> Mask<N> {
        let mut r = [0u32; N];
        for i in 0..N {
            r[i] = self.0[i] | o.0[i];
        }
        Mask(r)
    }
}

impl<const N: usize> Not for Mask<N> {
    type Output = Mask<N>;
    #[inline(always)]
    fn not(self) -> Mask<N> {
        Mask(self.0.map(|v| !v))
    }
}

/// e^x in f32 within 2 ulp for x in [−87, 88] (0 below, +∞ above), computed with plain
/// multiplies and adds (Cephes `expf`: x = n ln 2 + r, a degree-6 polynomial in r, 2ⁿ from
/// the exponent bits), so that it is bit-identical on every machine, unlike a libm call.
// The Cephes coefficients are kept as published (they round to the same f32).
#[allow(clippy::excessive_precision)]
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    if x.is_nan() {
        return x;
    }
    if x > 88.72 {
        return f32::INFINITY;
    }
    if x < -87.33 {
        return 0.0;
    }
    let t = x * std::f32::consts::LOG2_E + MAGIC;
    let n = t - MAGIC;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let p = (((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r + 1.666_666_5e-1) * r + 5.000_000_1e-1)
        * (r * r)
        + r
        + 1.0;
    // 2^n for n in [−126, 127]; n = −127 (x near −87.3) needs two factors.
    let n = (t.to_bits() as i32 - MAGIC.to_bits() as i32).clamp(-126, 127);
    let scale = f32::from_bits(((n + 127) as u32) << 23);
    p * scale
}

impl<const N: usize> F32s<N> {
    /// [`exp`] of every lane, bit-identical to the scalar function lane by lane.
    #[inline(always)]
    #[allow(clippy::excessive_precision)]
    pub fn exp(self) -> F32s<N> {
        // A lane below −87.33 is 0 (the select at the end), and is computed on −87.33
        // instead, which keeps every intermediate normal: otherwise 2ⁿ's clamp at 2⁻¹²⁶ makes
        // `p * scale` subnormal, and a product with a subnormal result takes a microcode
        // assist of ≈ 150 cycles on Intel cores (FTZ is off; experiments/speed/subnormal.rs).
        // At β = 200 a trained learner's worse actions are such lanes. The lanes kept see x
        // itself: no bit changes.
        let x = self.max(F32s::splat(-87.33));
        let t = x * F32s::splat(std::f32::consts::LOG2_E) + F32s::splat(MAGIC);
        let n = t - F32s::splat(MAGIC);
        let r = (x - n * F32s::splat(0.693_359_4)) - n * F32s::splat(-2.121_944_4e-4);
        let c = |v: f32| F32s::splat(v);
        let p = (((((c(1.987_569_1e-4) * r + c(1.398_199_9e-3)) * r + c(8.333_452e-3)) * r + c(4.166_579_6e-2)) * r + c(1.666_666_5e-1))
            * r
            + c(5.000_000_1e-1))
            * (r * r)
            + r
            + c(1.0);
        let bits = t.to_bits();
        let mut scale = [0.0f32; N];
        for i in 0..N {
            let n = (bits.0[i] as i32 - MAGIC.to_bits() as i32).clamp(-126, 127);
            scale[i] = f32::from_bits(((n + 127) as u32) << 23);
        }
        let y = p * F32s(scale);
        let x = self;
        let y = F32s::select(x.gt(F32s::splat(88.72)), F32s::splat(f32::INFINITY), y);
        let y = F32s::select(x.lt(F32s::splat(-87.33)), F32s::splat(0.0), y);
        // NaN: x ≠ x.
        F32s::select(!x.le(x) & !x.gt(x), x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::testing::{xorshift, SPECIALS};

    #[test]
    fn max_lane_is_the_folded_maximum() {
        // Random lanes, some NaN or infinite: the tree gives the fold's value (no ±0 ties).
        let mut next = xorshift(0x9e37_79b9_7f4a_7c15);
        let mut uniform = || (next() >> 11) as f64 / (1u64 << 53) as f64;
        for case in 0..10_000 {
            let mut v = [0.0f32; 16];
            for (i, x) in v.iter_mut().enumerate() {
                let u = uniform();
                *x = match (case + i) % 13 {
                    0 => f32::NAN,
                    1 if case % 3 == 0 => f32::INFINITY,
                    2 if case % 3 == 1 => f32::NEG_INFINITY,
                    _ => (100.0 * u - 50.0) as f32 + 0.5,
                };
            }
            if case % 11 == 0 {
                v = [f32::NAN; 16];
            }
            let want = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            assert_eq!(F32s(v).max_lane().to_bits(), want.to_bits(), "{v:?}");
            let mut w = [0.0f32; 8];
            w.copy_from_slice(&v[..8]);
            let want = w.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            assert_eq!(F32s(w).max_lane().to_bits(), want.to_bits(), "{w:?}");
        }
    }

    #[test]
    fn lane_exp_equals_scalar_exp_bit_for_bit() {
        let mut specials =
            vec![f32::NAN, f32::INFINITY, -f32::INFINITY, 0.0, -0.0, 88.72, 88.73, -87.33, -87.34, 1e-30, -1e-30, -1e3, f32::MIN];
        specials.extend([(-87.33f32).next_down(), (-87.33f32).next_up(), (88.72f32).next_up()]);
        specials.extend((0..200_000).map(|k| -100.0 + 200.0 * k as f32 / 200_000.0));
        for chunk in specials.chunks(W) {
            let x = F32s::<W>::load_padded(chunk, 0.5);
            let y = x.exp();
            for i in 0..chunk.len() {
                let (a, b) = (y.0[i], exp(chunk[i]));
                assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "exp({}) = {a} vs {b}", chunk[i]);
            }
        }
    }

    #[test]
    fn exp_is_within_3e_7_relative_of_f64() {
        let mut worst = 0.0f64;
        for k in 0..400_000 {
            let x = -87.0 + 175.0 * k as f32 / 400_000.0;
            let e = (x as f64).exp();
            worst = worst.max(((exp(x) as f64) - e).abs() / e);
        }
        assert!(worst < 3e-7, "worst relative error {worst}");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-100.0), 0.0);
        assert_eq!(exp(100.0), f32::INFINITY);
        assert!(exp(f32::NAN).is_nan());
    }

    #[test]
    fn sincos_is_within_2e_7_of_f64_on_the_working_range() {
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let x0 = -50.0 + 100.0 * (k as f64) / 200_000.0;
            let x = F32s::<W>(std::array::from_fn(|i| (x0 + i as f64 * 1e-4) as f32));
            let (s, c) = x.sincos();
            for i in 0..W {
                let xe = x.0[i] as f64;
                worst = worst.max((s.0[i] as f64 - xe.sin()).abs());
                worst = worst.max((c.0[i] as f64 - xe.cos()).abs());
            }
        }
        assert!(worst < 2e-7, "worst abs error {worst}");
    }

    /// sincos's t, whose two lowest bits are the quadrant.
    fn quadrant_t<const N: usize>(x: F32s<N>) -> F32s<N> {
        x * F32s::splat(std::f32::consts::FRAC_2_PI) + F32s::splat(MAGIC)
    }

    /// The quadrant signs as compares and blends (the form before `flip_sign_on_bit1`), on
    /// the same polynomials: the sign flips must give the same bits on every input.
    fn sincos_by_selects<const N: usize>(x: F32s<N>) -> (F32s<N>, F32s<N>) {
        let (s, c) = x.sincos();
        let t = quadrant_t(x);
        // Undo the new signs (a flip is its own inverse), then apply the old selects.
        let (s, c) = (s.flip_sign_on_bit1(t, 0), c.flip_sign_on_bit1(t, 1));
        let (sin_neg, cos_neg) = (t.bits_eq(2, 2), t.bits_eq(3, 1) | t.bits_eq(3, 2));
        (F32s::select(sin_neg, -s, s), F32s::select(cos_neg, -c, c))
    }

    #[test]
    fn sincos_signs_are_the_quadrant_selects_bit_for_bit() {
        let mut next = xorshift(0x2545_f491_4f6c_dd1d);
        let same = |a: F32s<16>, b: F32s<16>| a.0.iter().zip(&b.0).all(|(x, y)| x.to_bits() == y.to_bits());
        let mut quadrants = [0usize; 4];
        for case in 0..50_000 {
            let x = F32s::<16>(std::array::from_fn(|_| {
                let r = next();
                match r % 23 {
                    0 => SPECIALS[(r >> 8) as usize % SPECIALS.len()],
                    1 => f32::from_bits((r >> 32) as u32),
                    _ => (((r >> 11) as f64 / (1u64 << 53) as f64) * 2e4 - 1e4) as f32 / if case % 2 == 0 { 1.0 } else { 1e3 },
                }
            }));
            for v in quadrant_t(x).0 {
                quadrants[(v.to_bits() & 3) as usize] += 1;
            }
            let ((s, c), (s0, c0)) = (x.sincos(), sincos_by_selects(x));
            assert!(same(s, s0) && same(c, c0), "sincos of {:?}", x.0);
        }
        assert!(quadrants.iter().all(|&q| q > 100_000), "every quadrant seen: {quadrants:?}");
    }

    #[test]
    fn sincos_propagates_nan_and_infinity_as_nan() {
        let (s, c) = F32s([f32::NAN, f32::INFINITY, -f32::INFINITY, 0.0, 1.0, 2.0, 3.0, 4.0]).sincos();
        for i in 0..3 {
            assert!(s.0[i].is_nan() && c.0[i].is_nan());
        }
        assert_eq!((s.0[3], c.0[3]), (0.0, 1.0));
    }

    #[test]
    fn is_finite_flags_nan_and_infinities() {
        let m = F32s([f32::NAN, f32::INFINITY, -f32::INFINITY, 0.0, -1.0, f32::MAX, 1e-40, 5.0]).is_finite();
        assert_eq!(m.0.map(|v| v != 0), [false, false, false, true, true, true, true, true]);
    }
}
