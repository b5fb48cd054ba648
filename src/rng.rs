//! Named, seedable random generators and the derivation of independent streams.
//!
//! NOTE: every random number that reaches a result comes from a [`Rng`] made here, derived
//! from the experiment seed and a path of integers (condition, trial, stream). Nothing in
//! fcmsim uses `thread_rng` or `StdRng`; results therefore do not depend on thread count,
//! sharding or machine.

/// The generator used everywhere: PCG-64 (MCG variant), small, fast and reproducible.
pub type Rng = rand_pcg::Pcg64Mcg;

/// Well-known stream ids inside one trial, so that adding randomness to one part
/// (say sensor noise) does not shift the numbers another part (say object placement) sees.
pub mod stream {
    /// Placement of objects, target and robots.
    pub const WORLD: u64 = 1;
    /// Sensor and actuator noise.
    pub const NOISE: u64 = 2;
    /// Random concepts and tie-breaking inside controllers.
    pub const CONTROLLER: u64 = 3;
    /// Per-trial generated knowledge (randomised emission tables).
    pub const KNOWLEDGE: u64 = 4;
}

/// SplitMix64 finaliser: a bijective mix of 64 bits.
#[inline]
pub const fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Derives a 64-bit seed from a root seed and a path of integers, e.g.
/// `derive_seed(seed, &[condition, trial])`. Different paths give unrelated seeds.
pub fn derive_seed(root: u64, path: &[u64]) -> u64 {
    let mut h = mix64(root);
    for &p in path {
        h = mix64(h ^ mix64(p.wrapping_add(0x5851_F42D_4C95_7F2D)));
    }
    h
}

/// A generator for `path` under `root`.
pub fn derive(root: u64, path: &[u64]) -> Rng {
    let a = derive_seed(root, path);
    let b = mix64(a ^ 0xD1B5_4A32_D192_ED03);
    Rng::new(((a as u128) << 64) | b as u128)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_differ_and_repeat() {
        let mut a = derive(7, &[0, 1, stream::WORLD]);
        let mut b = derive(7, &[0, 1, stream::WORLD]);
        let mut c = derive(7, &[0, 1, stream::NOISE]);
        let xa: u64 = a.random();
        assert_eq!(xa, b.random::<u64>());
        assert_ne!(xa, c.random::<u64>());
    }
}
