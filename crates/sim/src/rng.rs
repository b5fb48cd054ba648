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

/// The stable id of a name in a seed path (FNV-1a of its bytes), e.g.
/// `derive_seed(seed, &[name_id(condition), trial])`: a condition keeps its streams when
/// others are added, removed or reordered.
pub fn name_id(name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// A generator for `path` under `root`.
pub fn derive(root: u64, path: &[u64]) -> Rng {
    let a = derive_seed(root, path);
    let b = mix64(a ^ 0xD1B5_4A32_D192_ED03);
    Rng::new(((a as u128) << 64) | b as u128)
}

/// Eight values uniform on the 65536 odd multiples of 2^-16 in (-1, 1), from two 64-bit
/// draws (16 bits each): the IR noise of one robot and tick.
///
/// NOTE: 16 bits per reading, not rand's 24-bit float per reading: four times fewer
/// generator steps (the IR noise was about a quarter of the sensing cost). 65536 levels across the
/// noise band are finer than the e-puck's own readings (a 12-bit converter over the whole
/// 0..1 range), and the odd numerators make the set symmetric about 0, so the noise has
/// mean exactly 0. Every value is exact in `f32`.
#[inline(always)]
pub fn symmetric_units_8(rng: &mut Rng) -> [f32; 8] {
    use rand::Rng as _;
    // NOTE: the two draws as one 128-bit word, its 16-bit lanes from the low end, so that
    // the conversion compiles to vector operations. `k / 2^15 - (1 - 2^-16)` is
    // `(2k - 65535) / 2^16` exactly: both terms and the difference are exact in `f32`.
    let w = u128::from(rng.next_u64()) | (u128::from(rng.next_u64()) << 64);
    let k: [u16; 8] = std::array::from_fn(|i| (w >> (16 * i)) as u16);
    k.map(|k| f32::from(k) * (1.0 / 32768.0) - (65535.0 / 65536.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng as _;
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
    fn symmetric_units_are_the_16_bit_quarters_of_two_draws() {
        let mut rng = derive(3, &[9]);
        let mut check = rng.clone();
        let got = symmetric_units_8(&mut rng);
        // Two draws, the four 16-bit quarters of each from the low end.
        let words = [check.next_u64(), check.next_u64()];
        for (i, v) in got.iter().enumerate() {
            let k = (words[i / 4] >> (16 * (i % 4))) & 0xffff;
            assert_eq!(*v, (2.0 * k as f64 - 65535.0) as f32 / 65536.0);
        }
        assert_eq!(rng.next_u64(), check.next_u64(), "two draws taken");
        // Many draws: mean near 0, every value inside (-1, 1).
        let mut sum = 0.0f64;
        for _ in 0..20000 {
            for v in symmetric_units_8(&mut rng) {
                // An odd multiple of 2^-16 inside (-1, 1): one of the 65536 symmetric levels.
                let m = f64::from(v) * 65536.0;
                assert!(m.fract() == 0.0 && (m as i64).rem_euclid(2) == 1, "{v}");
                assert!(v > -1.0 && v < 1.0);
                sum += f64::from(v);
            }
        }
        let mean = sum / 160000.0;
        // The standard error of the mean of U(-1, 1) over 160000 draws is 0.0014.
        assert!(mean.abs() < 0.006, "{mean}");
    }
}
