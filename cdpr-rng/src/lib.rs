//! The seeded random number generator of the cdpr crates: xoshiro256++ (Blackman and
//! Vigna 2019) seeded by SplitMix64 (Steele, Lea, Flood 2014), with Box-Muller normals.
//!
//! One generator serves the simulator's sensor noise (`cdpr-sim`), the random test data
//! of every crate and the examples, so that a seed names the same stream everywhere and
//! on every platform: a simulator log must be reproducible from its seed, and a failing
//! property test from its printed inputs. It is a few lines with no dependency, kept here
//! rather than taken from a general crate so that the stream can never change under a
//! version bump.
//!
//! ```
//! use cdpr_rng::Rng;
//!
//! let mut a = Rng::new(7);
//! let mut b = Rng::new(7);
//! let x = a.range(-1.0, 2.0);
//! assert!((-1.0..2.0).contains(&x));
//! assert_eq!(x, b.range(-1.0, 2.0)); // same seed, same stream
//! # #[cfg(feature = "std")]
//! assert!(a.normal().is_finite());
//! ```
//!
//! Without the default `std` feature the crate builds for `no_std` targets, without
//! [`Rng::normal`] (it needs std's `ln`, `sqrt` and `sin_cos`; a `libm` port could round
//! differently in the last bit, and the stream must not depend on the build).
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

/// SplitMix64 (Steele, Lea, Flood 2014): expands a 64-bit seed into xoshiro's state.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xoshiro256++ (Blackman and Vigna 2019), with a cached second Box-Muller normal.
#[derive(Debug, Clone, PartialEq)]
pub struct Rng {
    s: [u64; 4],
    spare: Option<f64>,
}

impl Rng {
    /// A generator from `seed`; every seed (including 0) gives a valid state.
    pub fn new(seed: u64) -> Self {
        let mut sm = seed;
        let s =
            [splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm)];
        Rng { s, spare: None }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)` (`lo` when the interval is empty).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A uniform index in `0..n` (`n > 0`), by Lemire's multiply-shift (bias below
    /// `n / 2^64`).
    pub fn index(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }

    /// Standard normal by the Box-Muller transform.
    #[cfg(feature = "std")]
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // 1 - u lies in (0, 1], so the logarithm is finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (core::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xoshiro_matches_the_reference_implementation() {
        // Reference: xoshiro256plusplus.c with s = {1, 2, 3, 4}; the outputs below come
        // from an independent Python transcription of that C file.
        let mut r = Rng { s: [1, 2, 3, 4], spare: None };
        assert_eq!(r.next_u64(), 41_943_041);
        assert_eq!(r.next_u64(), 58_720_359);
        assert_eq!(r.next_u64(), 3_588_806_011_781_223);
        assert_eq!(r.next_u64(), 3_591_011_842_654_386);
    }

    #[test]
    fn splitmix_matches_the_reference_implementation() {
        // splitmix64.c with x = 0: first output 0xE220A8397B1DCDAF.
        let mut x = 0u64;
        assert_eq!(splitmix64(&mut x), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn ranges_and_indices_stay_in_bounds_and_cover_them() {
        let mut r = Rng::new(3);
        let mut seen = [0usize; 7];
        for _ in 0..7000 {
            let x = r.range(-2.0, 5.0);
            assert!((-2.0..5.0).contains(&x), "{x}");
            seen[r.index(7)] += 1;
        }
        // Each of 7 bins expects 1000 draws (sd 30): all within 5 sd.
        assert!(seen.iter().all(|&c| (850..1150).contains(&c)), "{seen:?}");
        assert_eq!(r.range(1.5, 1.5), 1.5);
    }

    #[cfg(feature = "std")]
    #[test]
    fn normals_have_unit_moments_and_same_seed_same_stream() {
        let mut r = Rng::new(42);
        let n = 200_000;
        let (mut s1, mut s2, mut s4) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let z = r.normal();
            s1 += z;
            s2 += z * z;
            s4 += z * z * z * z;
        }
        let (m, v, k) = (s1 / n as f64, s2 / n as f64, s4 / n as f64);
        // Standard errors: mean 1/sqrt(n) = 2.2e-3, variance sqrt(2/n) = 3.2e-3,
        // fourth moment sqrt(96/n) = 0.022; allow five of them.
        assert!(m.abs() < 0.011, "mean {m}");
        assert!((v - 1.0).abs() < 0.016, "variance {v}");
        assert!((k - 3.0).abs() < 0.11, "kurtosis {k}");
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        let mut c = Rng::new(8);
        let va: [f64; 10] = core::array::from_fn(|_| a.normal());
        let vb: [f64; 10] = core::array::from_fn(|_| b.normal());
        let vc: [f64; 10] = core::array::from_fn(|_| c.normal());
        assert_eq!(va, vb);
        assert_ne!(va, vc);
    }
}
