//! A small, fast, seedable random number generator with a stable stream.
//!
//! We keep our own (xoshiro256++, seeded through SplitMix64, both by Blackman and
//! Vigna) rather than `rand`'s, because shipped experts, demonstration pools and
//! evaluation runs are named by their seed: the same seed must give the same
//! episodes on every machine and with every future version of our dependencies,
//! which `rand` does not promise across releases.

/// xoshiro256++: 256 bits of state, passes BigCrush, ~1 ns per draw.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Rng {
    /// A generator seeded from one 64-bit seed.
    pub fn new(seed: u64) -> Self {
        let mut sm = seed;
        Self {
            s: [
                splitmix64(&mut sm),
                splitmix64(&mut sm),
                splitmix64(&mut sm),
                splitmix64(&mut sm),
            ],
        }
    }

    /// The generator for one numbered stream of a seed (an episode, a worker),
    /// independent of how many other streams exist or how far they have run.
    pub fn stream(seed: u64, stream: u64) -> Self {
        let mut sm = seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03);
        Self::new(splitmix64(&mut sm) ^ stream)
    }

    /// The generator's state, to save it.
    pub fn state(&self) -> [u64; 4] {
        self.s
    }

    /// A generator continuing from a saved [`Rng::state`].
    pub fn from_state(s: [u64; 4]) -> Self {
        Self { s }
    }

    /// The next 64 random bits.
    #[inline]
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

    /// A uniform integer in `0..n` (Lemire's nearly divisionless method); `n > 0`.
    #[inline]
    pub fn below(&mut self, n: u32) -> u32 {
        debug_assert!(n > 0);
        let n = u64::from(n.max(1));
        loop {
            let m = (self.next_u64() >> 32) * n;
            let low = m & 0xFFFF_FFFF;
            if low >= n || low >= (0x1_0000_0000 - n) % n {
                return (m >> 32) as u32;
            }
        }
    }

    /// A uniform float in `[0, 1)` with 24 random bits.
    #[inline]
    pub fn unit_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// A uniform float in `[0, 1)` with 53 random bits.
    #[inline]
    pub fn unit_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream() {
        let (mut a, mut b) = (Rng::new(7), Rng::new(7));
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        assert_ne!(Rng::stream(7, 0).next_u64(), Rng::stream(7, 1).next_u64());
    }

    #[test]
    fn below_is_in_range_and_covers_it() {
        let mut rng = Rng::new(1);
        let mut seen = [0u32; 5];
        for _ in 0..10_000 {
            seen[rng.below(5) as usize] += 1;
        }
        for count in seen {
            assert!((1_800..2_200).contains(&count), "{seen:?}");
        }
    }

    #[test]
    fn units_are_in_range() {
        let mut rng = Rng::new(3);
        for _ in 0..10_000 {
            let (a, b) = (rng.unit_f32(), rng.unit_f64());
            assert!((0.0..1.0).contains(&a) && (0.0..1.0).contains(&b));
        }
    }

    /// The stream is part of our on-disk contract (seeds name episodes): pin it.
    #[test]
    fn stream_is_stable() {
        let mut rng = Rng::new(0);
        assert_eq!(rng.next_u64(), 0x53175D61490B23DF);
    }
}
