//! gym 0.10.11's seeding and the NumPy `RandomState` draws the walker's reset makes.
//!
//! `gym.utils.seeding.np_random(seed)` (gym <= 0.21, so the MCTSPO code): take the seed
//! modulo 2^64, hash its decimal string with SHA-512, read the first 8 digest bytes as a
//! little-endian integer, split that integer into 32-bit words (least significant first,
//! stopping when what is left is zero; `[0]` for zero) and seed NumPy's legacy
//! `RandomState` (MT19937) with `init_by_array(words)`.
//!
//! Draws, as NumPy's legacy generator makes them:
//! - `random_sample`: two 32-bit outputs a, b; `((a >> 5) * 2^26 + (b >> 6)) / 2^53`;
//! - `uniform(low, high)`: `low + (high - low) * random_sample()`;
//! - `randint(low, high)`: `low + v`, `v` the first 32-bit output masked by the smallest
//!   all-ones mask covering `high - low - 1` that is not above it (rejection sampling).

use sha2::{Digest, Sha512};
use thiserror::Error;

const N: usize = 624;
const M: usize = 397;
const MATRIX_A: u32 = 0x9908_b0df;
const UPPER_MASK: u32 = 0x8000_0000;
const LOWER_MASK: u32 = 0x7fff_ffff;

/// Arguments numpy's seeding would refuse.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SeedingError {
    /// `randint` with `low >= high`.
    #[error("randint({low}, {high}): expected low < high")]
    EmptyRange {
        /// The lower bound.
        low: i64,
        /// The upper bound (exclusive).
        high: i64,
    },
    /// `randint` over more than 2^32 values.
    #[error("randint({low}, {high}): ranges wider than 2^32 are not supported")]
    WideRange {
        /// The lower bound.
        low: i64,
        /// The upper bound (exclusive).
        high: i64,
    },
    /// `uniform` with a non-finite bound.
    #[error("uniform({low}, {high}): the range must be finite")]
    InfiniteRange {
        /// The lower bound.
        low: f64,
        /// The upper bound (exclusive).
        high: f64,
    },
    /// `init_by_array` with no key.
    #[error("init_by_array needs at least one key word")]
    EmptyKey,
}

/// gym's `hash_seed` followed by `_int_list_from_bigint`: the words `RandomState.seed`
/// receives for `seed` (already reduced modulo 2^64 by the `u64`).
pub fn gym_seed_words(seed: u64) -> Vec<u32> {
    let digest = Sha512::digest(seed.to_string().as_bytes());
    let mut first = [0u8; 8];
    first.copy_from_slice(&digest[..8]);
    let mut big = u64::from_le_bytes(first);
    if big == 0 {
        return vec![0];
    }
    let mut words = Vec::with_capacity(2);
    while big > 0 {
        words.push((big & 0xffff_ffff) as u32);
        big >>= 32;
    }
    words
}

/// NumPy's legacy `RandomState`: MT19937 plus the sampling routines above.
#[derive(Clone)]
pub struct RandomState {
    mt: [u32; N],
    pos: usize,
}

impl std::fmt::Debug for RandomState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RandomState").field("pos", &self.pos).finish_non_exhaustive()
    }
}

impl RandomState {
    /// MT19937 `init_genrand(s)`.
    fn init_genrand(s: u32) -> RandomState {
        let mut mt = [0u32; N];
        mt[0] = s;
        for i in 1..N {
            mt[i] =
                1_812_433_253u32.wrapping_mul(mt[i - 1] ^ (mt[i - 1] >> 30)).wrapping_add(i as u32);
        }
        RandomState { mt, pos: N }
    }

    /// MT19937 `init_by_array(key)` (what `RandomState.seed(list)` calls).
    pub(crate) fn init_by_array(key: &[u32]) -> Result<RandomState, SeedingError> {
        if key.is_empty() {
            return Err(SeedingError::EmptyKey);
        }
        let mut r = Self::init_genrand(19_650_218);
        let mt = &mut r.mt;
        let (mut i, mut j) = (1usize, 0usize);
        for _ in 0..N.max(key.len()) {
            let prev = mt[i - 1] ^ (mt[i - 1] >> 30);
            mt[i] =
                (mt[i] ^ prev.wrapping_mul(1_664_525)).wrapping_add(key[j]).wrapping_add(j as u32);
            i += 1;
            j += 1;
            if i >= N {
                mt[0] = mt[N - 1];
                i = 1;
            }
            if j >= key.len() {
                j = 0;
            }
        }
        for _ in 0..N - 1 {
            let prev = mt[i - 1] ^ (mt[i - 1] >> 30);
            mt[i] = (mt[i] ^ prev.wrapping_mul(1_566_083_941)).wrapping_sub(i as u32);
            i += 1;
            if i >= N {
                mt[0] = mt[N - 1];
                i = 1;
            }
        }
        mt[0] = 0x8000_0000;
        r.pos = N;
        Ok(r)
    }

    /// `gym.utils.seeding.np_random(seed)`.
    pub fn from_gym_seed(seed: u64) -> RandomState {
        match Self::init_by_array(&gym_seed_words(seed)) {
            Ok(r) => r,
            // gym_seed_words never returns an empty list.
            Err(_) => unreachable!("gym seed words are never empty"),
        }
    }

    fn generate(&mut self) {
        let mt = &mut self.mt;
        for k in 0..N {
            let y = (mt[k] & UPPER_MASK) | (mt[(k + 1) % N] & LOWER_MASK);
            let mag = if y & 1 == 1 { MATRIX_A } else { 0 };
            mt[k] = mt[(k + M) % N] ^ (y >> 1) ^ mag;
        }
        self.pos = 0;
    }

    /// The next tempered 32-bit MT19937 output.
    pub(crate) fn next_u32(&mut self) -> u32 {
        if self.pos >= N {
            self.generate();
        }
        let mut y = self.mt[self.pos];
        self.pos += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^= y >> 18;
        y
    }

    /// `random_sample()`: a double in [0, 1) with 53 random bits.
    pub(crate) fn random_sample(&mut self) -> f64 {
        let a = self.next_u32() >> 5;
        let b = self.next_u32() >> 6;
        (f64::from(a) * 67_108_864.0 + f64::from(b)) / 9_007_199_254_740_992.0
    }

    /// `uniform(low, high)`.
    pub fn uniform(&mut self, low: f64, high: f64) -> Result<f64, SeedingError> {
        let range = high - low;
        if !range.is_finite() {
            return Err(SeedingError::InfiniteRange { low, high });
        }
        Ok(low + range * self.random_sample())
    }

    /// `randint(low, high)`: an integer in `[low, high)`.
    pub fn randint(&mut self, low: i64, high: i64) -> Result<i64, SeedingError> {
        if low >= high {
            return Err(SeedingError::EmptyRange { low, high });
        }
        let rng = (high as i128 - low as i128 - 1) as u128;
        if rng > u128::from(u32::MAX) {
            return Err(SeedingError::WideRange { low, high });
        }
        let rng = rng as u32;
        if rng == 0 {
            return Ok(low);
        }
        let mut mask = rng;
        mask |= mask >> 1;
        mask |= mask >> 2;
        mask |= mask >> 4;
        mask |= mask >> 8;
        mask |= mask >> 16;
        loop {
            let v = self.next_u32() & mask;
            if v <= rng {
                return Ok(low + i64::from(v));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // The reference MT19937 (Matsumoto & Nishimura's mt19937ar.c) seeded with
    // init_by_array({0x123, 0x234, 0x345, 0x456}) prints these first outputs.
    #[test]
    fn mt19937_reference_outputs() {
        let mut r = RandomState::init_by_array(&[0x123, 0x234, 0x345, 0x456]).unwrap();
        let first = [1_067_595_299u32, 955_945_823, 477_289_528, 4_107_218_783, 4_228_976_476];
        for want in first {
            assert_eq!(r.next_u32(), want);
        }
    }

    // C++11's std::mt19937 default-seeded (init_genrand(5489)): the 10000th output is
    // 4123659995 (the standard's own check).
    #[test]
    fn mt19937_ten_thousandth_output() {
        let mut r = RandomState::init_genrand(5489);
        let mut last = 0;
        for _ in 0..10_000 {
            last = r.next_u32();
        }
        assert_eq!(last, 4_123_659_995);
    }

    #[test]
    fn randint_stays_in_range_and_rejects_bad_ranges() {
        let mut r = RandomState::from_gym_seed(7);
        for _ in 0..1000 {
            let v = r.randint(5, 10).unwrap();
            assert!((5..10).contains(&v));
        }
        assert_eq!(r.randint(3, 4).unwrap(), 3);
        assert!(r.randint(4, 4).is_err());
        assert!(r.randint(0, i64::MAX).is_err());
        assert!(r.uniform(0.0, f64::INFINITY).is_err());
    }

    #[test]
    fn zero_words() {
        assert!(RandomState::init_by_array(&[]).is_err());
        assert!(!gym_seed_words(0).is_empty());
    }
}
