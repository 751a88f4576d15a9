//! The workspace's one seeded random stream: SplitMix64 (Steele, Lea & Flood 2014, "Fast
//! splittable pseudorandom number generators", OOPSLA; Vigna's reference `splitmix64.c`),
//! as `rand_xoshiro` implements it, with the per-trial seeding of the studies, uniform draws
//! and the Box–Muller transform (Box & Muller 1958) for standard normals.
//!
//! A study's results are pinned byte for byte (the robustness study's golden output): the
//! stream below must never change. The tests pin it against the published outputs of
//! `splitmix64.c` and against the studies' seeding formula written out.
//!
//! **Invariant:** `seeded-rng` knows nothing of balls or planners; it depends on no crate
//! of the workspace.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

use rand_core::{Rng, SeedableRng};

/// SplitMix64's increment, 2⁶⁴ / φ rounded to odd (`splitmix64.c`).
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// A SplitMix64 stream: a 64-bit state advanced by the golden-ratio increment and mixed by
/// Stafford's variant-13 finaliser.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64 {
    inner: rand_xoshiro::SplitMix64,
}

/// SplitMix64's output function of a state `z`: the first output of the stream whose state
/// is one increment before `z`.
fn mix64(z: u64) -> u64 {
    SplitMix64::new(z.wrapping_sub(GOLDEN_GAMMA)).next_u64()
}

impl SplitMix64 {
    /// A generator whose state is `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            inner: rand_xoshiro::SplitMix64::seed_from_u64(seed),
        }
    }

    /// The generator of trial `trial` of a study seeded `seed`: its state is a hash of
    /// both, mix64(seed ⊕ mix64(trial + γ)), so that streams of neighbouring trials are
    /// unrelated.
    pub fn for_trial(seed: u64, trial: u64) -> Self {
        Self::new(mix64(seed ^ mix64(trial.wrapping_add(GOLDEN_GAMMA))))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.inner.next_u64()
    }

    /// A uniform draw from [0, 1): the top 53 bits times 2⁻⁵³.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform draw from (0, 1]: the top 53 bits, plus one, times 2⁻⁵³ (never 0, so its
    /// logarithm is finite).
    pub fn uniform_open0(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform draw from [lo, hi).
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A uniform index in 0..n (n > 0), by the remainder of 64 bits (its bias, below
    /// n / 2⁶⁴, is negligible for the small n of test cases).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// Two independent standard normal draws by the Box–Muller transform (Box & Muller
    /// 1958): √(−2 ln u₁) (cos 2πu₂, sin 2πu₂), u₁ from (0, 1], u₂ from (0, 1].
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let u1 = self.uniform_open0();
        let u2 = self.uniform_open0();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (core::f64::consts::TAU * u2).sin_cos();
        (r * c, r * s)
    }

    /// One standard normal draw: the first of a [`normal_pair`](Self::normal_pair) (two
    /// uniforms per draw; the second normal is not kept, so that a draw depends on no
    /// earlier call).
    pub fn normal(&mut self) -> f64 {
        self.normal_pair().0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_the_published_outputs_of_seed_0() {
        // Vigna's splitmix64.c seeded with 0 (the values xoshiro's seeding publishes).
        let mut g = SplitMix64::new(0);
        assert_eq!(g.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(g.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(g.next_u64(), 0x06C4_5D18_8009_454F);
    }

    /// `splitmix64.c` written out: the reference the stream is checked against.
    fn reference_next(state: &mut u64) -> u64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    #[test]
    fn is_splitmix64_for_any_seed() {
        for seed in [1, 2016, 0x5eed_2016, u64::MAX, 0x9E37_79B9_7F4A_7C15] {
            let (mut g, mut s) = (SplitMix64::new(seed), seed);
            for _ in 0..1000 {
                assert_eq!(g.next_u64(), reference_next(&mut s), "seed {seed}");
            }
        }
    }

    #[test]
    fn trial_streams_are_seeded_by_the_written_formula() {
        // mix64(z) is splitmix64.c's output for the state z: one step from z − γ.
        let mix = |z: u64| reference_next(&mut z.wrapping_sub(0x9E37_79B9_7F4A_7C15));
        for (seed, trial) in [(0, 0), (7, 3), (8, 3), (2016, 999), (u64::MAX, u64::MAX)] {
            let mut state = mix(seed ^ mix(trial.wrapping_add(0x9E37_79B9_7F4A_7C15)));
            let mut g = SplitMix64::for_trial(seed, trial);
            for _ in 0..10 {
                assert_eq!(g.next_u64(), reference_next(&mut state));
            }
        }
        assert_ne!(
            SplitMix64::for_trial(7, 3).next_u64(),
            SplitMix64::for_trial(8, 3).next_u64()
        );
    }

    #[test]
    fn uniforms_cover_their_intervals() {
        // The mappings of the extreme bit patterns: 0 and all ones.
        let top = ((1u64 << 53) - 1) as f64 / (1u64 << 53) as f64;
        let mut g = SplitMix64::new(2016);
        for _ in 0..10_000 {
            let (u, v) = (g.uniform(), g.uniform_open0());
            assert!((0.0..=top).contains(&u));
            assert!(v > 0.0 && v <= 1.0);
            let k = g.below(7);
            assert!(k < 7);
            let w = g.uniform_in(-2.0, 3.0);
            assert!((-2.0..3.0).contains(&w));
        }
    }

    #[test]
    fn normals_have_unit_variance() {
        // 20,000 draws: the sample mean's standard error is 1/√20000 ≈ 0.007 and the
        // variance's √(2/20000) ≈ 0.01; 5 standard errors bound them.
        let mut g = SplitMix64::new(42);
        let n = 10_000;
        let (mut sum, mut sq) = (0.0, 0.0);
        for _ in 0..n {
            let (a, b) = g.normal_pair();
            sum += a + b;
            sq += a * a + b * b;
        }
        let m = sum / (2 * n) as f64;
        let var = sq / (2 * n) as f64 - m * m;
        assert!(m.abs() < 5.0 * 0.0071, "mean {m}");
        assert!((var - 1.0).abs() < 5.0 * 0.01, "variance {var}");
    }
}
