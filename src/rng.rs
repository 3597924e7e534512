//! Random streams (SPEC §5): every draw comes from a Xoshiro256++ stream derived from
//! (master seed, a path of ids such as learner and arm), never from a thread or a global
//! generator, so a learner's results do not depend on who else runs beside it.

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// SplitMix64's finaliser: a bijective mixer of 64-bit words.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The stream for `(master, path[0], path[1], …)`: the path is hashed into a 256-bit seed.
pub fn stream(master: u64, path: &[u64]) -> Xoshiro256PlusPlus {
    let mut h = mix(master ^ 0x9E37_79B9_7F4A_7C15);
    for &id in path {
        h = mix(h ^ mix(id.wrapping_add(0x9E37_79B9_7F4A_7C15)));
    }
    let mut seed = [0u8; 32];
    for (k, word) in seed.chunks_exact_mut(8).enumerate() {
        word.copy_from_slice(&mix(h.wrapping_add((k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))).to_le_bytes());
    }
    Xoshiro256PlusPlus::from_seed(seed)
}

/// Uniform in [0, 1) with 53 random bits (fixed here so results do not change with a
/// crate's conversion).
pub fn uniform<R: Rng>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_path_and_repeat_by_seed() {
        let a: Vec<u64> = (0..4)
            .map({
                let mut r = stream(7, &[1, 2]);
                move |_| r.next_u64()
            })
            .collect();
        let b: Vec<u64> = (0..4)
            .map({
                let mut r = stream(7, &[1, 2]);
                move |_| r.next_u64()
            })
            .collect();
        let c: Vec<u64> = (0..4)
            .map({
                let mut r = stream(7, &[2, 1]);
                move |_| r.next_u64()
            })
            .collect();
        let d: Vec<u64> = (0..4)
            .map({
                let mut r = stream(8, &[1, 2]);
                move |_| r.next_u64()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }

    #[test]
    fn uniform_is_in_unit_interval_with_mean_one_half() {
        let mut r = stream(1, &[]);
        let xs: Vec<f64> = (0..100_000).map(|_| uniform(&mut r)).collect();
        assert!(xs.iter().all(|&x| (0.0..1.0).contains(&x)));
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        assert!((mean - 0.5).abs() < 0.005, "mean {mean}");
    }
}
