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

/// The multiplier of [`Rng`]'s state (PCG-64 MCG, `rand_pcg`'s `MULTIPLIER`).
const MULTIPLIER: u128 = 0x2360_ED05_1FC6_5DA4_4385_DF64_9FCC_F645;

/// `MULTIPLIER^k` for `k` in `1..=N`.
const fn powers<const N: usize>() -> [u128; N] {
    let mut out = [0u128; N];
    let mut m = MULTIPLIER;
    let mut k = 0;
    while k < N {
        out[k] = m;
        m = m.wrapping_mul(MULTIPLIER);
        k += 1;
    }
    out
}

/// PCG's XSL RR output of a state (as `rand_pcg` computes it).
#[inline(always)]
fn output_xsl_rr(state: u128) -> u64 {
    let rot = (state >> 122) as u32;
    let xsl = ((state >> 64) as u64) ^ (state as u64);
    xsl.rotate_right(rot)
}

/// `N` draws of `rng.random::<f32>()` (uniform in `[0, 1)`), the same values as `N` calls
/// in a row, leaving `rng` where those calls would.
///
/// NOTE: the generator is a multiplicative congruential one, so the state `k` draws ahead
/// is the current state times `MULTIPLIER^k`: the `N` states are independent
/// multiplications instead of a chain of `N` dependent ones (the IR noise of a robot, 8
/// draws per tick, was a chain of 8 128-bit multiplications). The float is rand's: the top
/// 24 bits of the low 32 of the output, times 2^-24. A test compares the bits with rand's.
#[inline(always)]
pub fn uniform_f32s<const N: usize>(rng: &mut Rng) -> [f32; N] {
    let s0 = rng.state();
    let states = const { powers::<N>() }.map(|m| s0.wrapping_mul(m));
    if let Some(&last) = states.last() {
        *rng = Rng::new(last);
    }
    states.map(|s| {
        let u = output_xsl_rr(s) as u32;
        (u >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    })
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

    #[test]
    fn batched_floats_are_rands_floats() {
        for seed in 0..200 {
            let mut one = derive(seed, &[9]);
            let mut batch = one.clone();
            for round in 0..20 {
                let want: [f32; 8] = std::array::from_fn(|_| one.random::<f32>());
                let got = uniform_f32s::<8>(&mut batch);
                assert_eq!(
                    want.map(f32::to_bits),
                    got.map(f32::to_bits),
                    "{seed} {round}"
                );
                let got3 = uniform_f32s::<3>(&mut batch);
                let want3: [f32; 3] = std::array::from_fn(|_| one.random::<f32>());
                assert_eq!(want3.map(f32::to_bits), got3.map(f32::to_bits));
            }
            // Both generators are at the same place afterwards.
            assert_eq!(one.random::<u64>(), batch.random::<u64>());
        }
    }
}
