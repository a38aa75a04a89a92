//! The two seedable generators, ours rather than a crate's so their streams
//! never change between crate versions. [`Rng`] (xoshiro256**) draws the
//! scenes' random fills; its state is four integers, so it can be saved.
//! [`SplitMix64`] is the light one for synthetic data and resampling (tests,
//! benchmarks, bootstrap intervals); it also seeds [`Rng`].

/// SplitMix64 (Steele, Lea and Flood 2014): one 64-bit counter.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        unit(self.next_u64())
    }
    /// Uniform in [-1, 1).
    pub fn signed(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }
}

/// The top 53 bits as a double in [0, 1) (exact: a power-of-two scale).
fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 / (1u64 << 53) as f64
}

/// xoshiro256** (Blackman and Vigna 2018) state.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// Seeded generator: the state is four SplitMix64 outputs of the seed.
    pub fn new(seed: u64) -> Self {
        let mut z = SplitMix64::new(seed);
        Rng {
            s: [z.next_u64(), z.next_u64(), z.next_u64(), z.next_u64()],
        }
    }

    /// Restore from a saved state.
    pub fn from_state(s: [u64; 4]) -> Self {
        Rng { s }
    }

    /// The state, for checkpoints.
    pub fn state(&self) -> [u64; 4] {
        self.s
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        unit(self.next_u64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn uniform_mean_and_range() {
        let mut r = Rng::new(42);
        let n = 100_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let x = r.uniform();
            assert!((0.0..1.0).contains(&x));
            sum += x;
        }
        let mean = sum / n as f64;
        // Standard error 1/sqrt(12 n) = 9e-4; 5 sigma.
        assert!((mean - 0.5).abs() < 4.6e-3, "mean {mean}");
        let mut a = Rng::new(7);
        let mut b = Rng::from_state(a.state());
        assert_eq!(a.next_u64(), b.next_u64());
    }

    #[test]
    fn streams_are_pinned() {
        // SplitMix64's published first output for seed 0, and xoshiro256**'s
        // first two outputs for seed 1 (computed independently in Python from
        // the reference algorithms): the scenes' random fills depend on them.
        assert_eq!(SplitMix64::new(0).next_u64(), 0xE220_A839_7B1D_CDAF);
        let mut r = Rng::new(1);
        let first = [r.next_u64(), r.next_u64()];
        assert_eq!(first, [0xB3F2_AF6D_0FC7_10C5, 0x853B_5596_4736_4CEA]);
    }
}
