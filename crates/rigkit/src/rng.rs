//! SplitMix64 (Steele, Lea and Flood 2014): a seeded generator giving the same numbers on every
//! platform, for the built-in scenarios, the benchmark workloads and the tests. Not for
//! anything that must be unpredictable.

/// SplitMix64: small, fast, the same numbers on every platform; the state is the field.
#[derive(Clone, Debug)]
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` (24 bits).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in `[0, 1)` (53 bits).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next_f32()
    }

    /// Uniform in `[-1, 1)`.
    pub fn symmetric(&mut self) -> f32 {
        self.next_f32() * 2.0 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::Rng;

    /// The published SplitMix64 sequence for seed 0 (as in Java's `SplittableRandom` and
    /// Vigna's reference C code), and draws inside their ranges.
    #[test]
    fn matches_the_reference_sequence() {
        let mut r = Rng(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(r.next_u64(), 0x06C4_5D18_8009_454F);
        let mut r = Rng(42);
        for _ in 0..10_000 {
            let (a, b, c) = (r.next_f32(), r.next_f64(), r.symmetric());
            assert!((0.0..1.0).contains(&a) && (0.0..1.0).contains(&b) && (-1.0..1.0).contains(&c));
            assert!((2.0..3.0).contains(&r.range(2.0, 3.0)));
        }
    }
}
