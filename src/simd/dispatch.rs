//! Run-time choice of the instruction set: the [`Isa`]s this CPU runs, a [`Choice`] of one and
//! a lane width (`CQLARM_SIMD`, or measured at start-up by `arm::choice`), and
//! [`multiversion!`], which compiles an `#[inline(always)]` body for each instruction set and
//! dispatches to it.

use std::sync::OnceLock;

use super::{W, W16};

/// An instruction set the hot loops are compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Isa {
    /// Plain x86-64 (SSE2) or whatever the target's baseline is: the scalar fallback.
    Generic,
    /// AVX2 + FMA (x86-64-v3).
    Avx2,
    /// AVX-512 F/VL/DQ/BW (x86-64-v4).
    Avx512,
}

impl Isa {
    /// Every instruction set this CPU can run, worst first.
    pub fn available() -> Vec<Isa> {
        let mut isas = vec![Isa::Generic];
        #[cfg(target_arch = "x86_64")]
        {
            if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
                isas.push(Isa::Avx2);
            }
            if is_x86_feature_detected!("avx512f")
                && is_x86_feature_detected!("avx512vl")
                && is_x86_feature_detected!("avx512dq")
                && is_x86_feature_detected!("avx512bw")
            {
                isas.push(Isa::Avx512);
            }
        }
        isas
    }

    fn name(self) -> &'static str {
        match self {
            Isa::Generic => "generic",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }
}

/// How the hot loops run on this machine: the instruction set they are compiled for and the
/// lanes of the physics kernel's chunks (and so of a group of arms in the engine). Every
/// choice gives bit-identical results; only speed differs. Written `avx512x16`, `avx2x8`,
/// `genericx8`, …
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Choice {
    pub isa: Isa,
    /// 8 or 16 ([`LANE_WIDTHS`]).
    pub lanes: usize,
}

/// The lane widths the kernels are compiled for.
pub const LANE_WIDTHS: [usize; 2] = [W, W16];

/// The environment variable that overrides the measured [`Choice`].
pub const CHOICE_VAR: &str = "CQLARM_SIMD";

impl std::fmt::Display for Choice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.isa.name(), self.lanes)
    }
}

impl std::str::FromStr for Choice {
    type Err = String;

    /// `<isa>x<lanes>`: isa generic, avx2 or avx512; lanes 8 or 16. A choice this CPU cannot
    /// run is refused, naming those it can.
    fn from_str(s: &str) -> Result<Choice, String> {
        let known = || Choice::available().iter().map(Choice::to_string).collect::<Vec<_>>().join(", ");
        let (isa, lanes) = s.rsplit_once('x').ok_or_else(|| format!("{s:?} is not <isa>x<lanes> (this CPU: {})", known()))?;
        let isa = [Isa::Generic, Isa::Avx2, Isa::Avx512]
            .into_iter()
            .find(|i| i.name() == isa)
            .ok_or_else(|| format!("{isa:?} is not generic, avx2 or avx512"))?;
        let lanes: usize =
            lanes.parse().ok().filter(|l| LANE_WIDTHS.contains(l)).ok_or_else(|| format!("{lanes:?} lanes: the kernels have 8 or 16"))?;
        let choice = Choice { isa, lanes };
        if !Isa::available().contains(&isa) {
            return Err(format!("{choice}: this CPU lacks {} (it can run {})", isa.name(), known()));
        }
        Ok(choice)
    }
}

impl Choice {
    /// Every choice this CPU can run: each available instruction set at each lane width.
    pub fn available() -> Vec<Choice> {
        Isa::available().into_iter().flat_map(|isa| LANE_WIDTHS.map(|lanes| Choice { isa, lanes })).collect()
    }

    /// The choice named by `CQLARM_SIMD`, if it is set (an error for a value that is not a
    /// choice this CPU can run).
    pub fn from_env() -> Option<Result<Choice, String>> {
        let v = std::env::var(CHOICE_VAR).ok()?;
        Some(v.parse().map_err(|e| format!("{CHOICE_VAR}={v}: {e}")))
    }
}

/// Defines `$name(isa, args…) -> ret` that runs the `#[inline(always)]` function `$body`
/// compiled for the chosen [`Isa`]; an ISA the CPU lacks falls back to `Generic`.
///
/// Only what is inlined into `$body` is compiled for the ISA. A callee that is not (a
/// function without `#[inline(always)]`, a closure LLVM keeps out of line) runs plain
/// x86-64 code, its 8-lane vectors spilled to the stack: a hot loop puts its whole period
/// behind one entry (the physics' `period_x8`, the learner's `group_periods`), with every
/// helper it calls `#[inline(always)]` (`experiments/speed/README.md` measures the cost).
macro_rules! multiversion {
    ($(#[$meta:meta])* $vis:vis fn $name:ident$(<$($lt:lifetime),+>)?($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? => $body:path) => {
        $(#[$meta])*
        $vis fn $name$(<$($lt),+>)?(isa: $crate::simd::Isa, $($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma")]
            fn avx2$(<$($lt),+>)?($($arg: $ty),*) $(-> $ret)? { $body($($arg),*) }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,fma")]
            fn avx512$(<$($lt),+>)?($($arg: $ty),*) $(-> $ret)? { $body($($arg),*) }
            let available = $crate::simd::Isa::available_cached();
            match isa {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: the CPU was checked to have these features.
                $crate::simd::Isa::Avx512 if available.avx512 => unsafe { avx512($($arg),*) },
                #[cfg(target_arch = "x86_64")]
                // SAFETY: as above.
                $crate::simd::Isa::Avx2 | $crate::simd::Isa::Avx512 if available.avx2 => unsafe { avx2($($arg),*) },
                _ => $body($($arg),*),
            }
        }
    };
}

pub(crate) use multiversion;

/// Feature flags looked up once, for the dispatchers made by [`multiversion!`].
#[doc(hidden)]
pub struct Available {
    pub avx2: bool,
    pub avx512: bool,
}

impl Isa {
    #[doc(hidden)]
    pub fn available_cached() -> &'static Available {
        static AVAILABLE: OnceLock<Available> = OnceLock::new();
        AVAILABLE.get_or_init(|| {
            let isas = Isa::available();
            Available { avx2: isas.contains(&Isa::Avx2), avx512: isas.contains(&Isa::Avx512) }
        })
    }
}
