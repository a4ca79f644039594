//! The seeded pseudo-random generator of the harness.
//!
//! SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number generators", OOPSLA
//! 2014; the constants are those of Vigna's reference `splitmix64.c`). It is written out here
//! rather than taken from a crate so that a given seed gives the same stream for as long as this
//! file is unchanged, whatever a dependency does in a new release: the bit-for-bit
//! reproducibility of a run rests on it. It is not cryptographic and need not be.

/// A SplitMix64 generator. `Clone` gives an independent copy of the stream at its position.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator seeded with `seed` (every seed, zero included, is fine).
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// A generator for the named sub-stream `stream` of `seed`, so that two links seeded from one
    /// run seed do not draw the same numbers.
    pub fn substream(seed: u64, stream: u64) -> Self {
        let mut g = Self::new(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        // Discard one output so that nearby seeds decorrelate.
        let _ = g.next_u64();
        g
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform draw in [0, 1) with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform integer in `0..=max` (Lemire's multiply-shift; the bias is below 2⁻⁶⁴·max and
    /// irrelevant for jitter draws).
    pub fn next_below_inclusive(&mut self, max: u64) -> u64 {
        if max == u64::MAX {
            return self.next_u64();
        }
        ((u128::from(self.next_u64()) * (u128::from(max) + 1)) >> 64) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// First outputs for seed 1234567 from Vigna's reference `splitmix64.c`.
    #[test]
    fn matches_reference_implementation() {
        let mut g = SplitMix64::new(1_234_567);
        let expected = [
            6_457_827_717_110_365_317u64,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        for e in expected {
            assert_eq!(g.next_u64(), e);
        }
    }

    #[test]
    fn uniform_draws_stay_in_range_and_cover_it() {
        let mut g = SplitMix64::new(7);
        let mut seen = [false; 11];
        for _ in 0..10_000 {
            let x = g.next_f64();
            assert!((0.0..1.0).contains(&x));
            let k = g.next_below_inclusive(10);
            assert!(k <= 10);
            seen[k as usize] = true;
        }
        assert!(seen.iter().all(|&s| s), "{seen:?}");
    }
}
