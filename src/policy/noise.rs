//! The shared noise table that every mutation direction is a window of.
//!
//! One f32 array of [`NOISE_LEN`] standard normals, built once per process (on first use)
//! from a fixed seed, shared read-only by every thread. The direction of seed `s` for a
//! network of `P` parameters is the contiguous window `table[start .. start + P]` with
//! `start = (splitmix64(s) * (NOISE_LEN - P + 1)) >> 64`, as Deep GA and ES share theirs
//! (docs/algorithms.md §1.2). A direction then costs no generation at all: a mutation is one
//! pass of multiply-adds over the parent's parameters.
//!
//! The table is filled in chunks of [`NOISE_CHUNK`] entries; chunk `k` comes from
//! `ChaCha8Rng::seed_from_u64(NOISE_SEED)` on stream `k`, so the bytes do not depend on
//! how many threads build it. [`noise_identity`] describes all of this, plus a fingerprint
//! of the contents, for the run records (`replay` refuses a mismatch).

use std::sync::OnceLock;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde_json::{Value, json};
use sha2::{Digest, Sha256};

/// Entries in the table: 2^22 f32 (16 MiB, about 4.2 million distinct windows; the
/// authors' code had 65,536 seeds). Small enough to stay in a server's last-level cache:
/// a mutation then costs its arithmetic, about 1 us for 14k parameters, where a 64 MiB
/// table (2^24) makes every fresh window a cache miss and doubles it.
pub const NOISE_LEN: usize = 1 << 22;
/// The table's fixed generator seed.
pub const NOISE_SEED: u64 = 0x4d43_5453_504f_2019;
/// Entries per independently seeded chunk (one ChaCha stream each).
pub const NOISE_CHUNK: usize = 1 << 16;
/// The fingerprint hashes every `FINGERPRINT_STRIDE`-th entry.
const FINGERPRINT_STRIDE: usize = 4096;

struct NoiseTable {
    data: Vec<f32>,
    fingerprint: String,
}

static TABLE: OnceLock<NoiseTable> = OnceLock::new();

fn fill_chunk(k: usize, chunk: &mut [f32]) {
    let mut rng = ChaCha8Rng::seed_from_u64(NOISE_SEED);
    rng.set_stream(k as u64);
    for x in chunk.iter_mut() {
        *x = StandardNormal.sample(&mut rng);
    }
}

fn build() -> NoiseTable {
    let mut data = vec![0.0f32; NOISE_LEN];
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1).clamp(1, 16);
    // Plain scoped threads rather than rayon: the table may first be wanted from inside
    // a rayon worker, and a nested parallel build there could wait on blocked workers.
    let chunks: Vec<(usize, &mut [f32])> = data.chunks_mut(NOISE_CHUNK).enumerate().collect();
    let mut per_thread: Vec<Vec<(usize, &mut [f32])>> = (0..threads).map(|_| Vec::new()).collect();
    for (i, c) in chunks.into_iter().enumerate() {
        per_thread[i % threads].push(c);
    }
    std::thread::scope(|s| {
        for work in per_thread {
            s.spawn(move || {
                for (k, chunk) in work {
                    fill_chunk(k, chunk);
                }
            });
        }
    });
    let mut h = Sha256::new();
    for x in data.iter().step_by(FINGERPRINT_STRIDE) {
        h.update(x.to_le_bytes());
    }
    let digest = h.finalize();
    let fingerprint = digest.iter().map(|b| format!("{b:02x}")).collect();
    NoiseTable { data, fingerprint }
}

fn table() -> &'static NoiseTable {
    TABLE.get_or_init(build)
}

/// The whole table (built on first use).
pub fn noise_table() -> &'static [f32] {
    &table().data
}

/// Builds the table now, so its cost is paid before any timed work.
pub fn warm_up() {
    let _ = table();
}

/// SplitMix64's output function (Steele, Lea and Flood 2014) on one input.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// First table index of seed `seed`'s direction over `num_params` parameters.
///
/// `num_params` must not exceed [`NOISE_LEN`] (an [`super::MlpShape`] guarantees it).
pub fn window_start(num_params: usize, seed: u32) -> usize {
    assert!(num_params <= NOISE_LEN, "{num_params} parameters exceed the noise table");
    let windows = (NOISE_LEN - num_params + 1) as u128;
    ((u128::from(splitmix64(u64::from(seed))) * windows) >> 64) as usize
}

/// The standard-normal direction of `seed` over `num_params` parameters: a window of the
/// shared table, never copied.
pub fn direction(num_params: usize, seed: u32) -> &'static [f32] {
    let start = window_start(num_params, seed);
    &noise_table()[start..start + num_params]
}

/// What every run records as `noise`: the direction source and the init generator.
pub fn noise_identity() -> Value {
    json!({
        "kind": "shared-table",
        "len": NOISE_LEN,
        "dtype": "f32",
        "seed": NOISE_SEED,
        "generator": "rand_chacha 0.10 ChaCha8Rng::seed_from_u64(seed), stream k for chunk k",
        "chunk": NOISE_CHUNK,
        "distribution": "rand_distr 0.6 StandardNormal (f64 ziggurat) cast to f32",
        "window": "start = (splitmix64(seed) * (len - P + 1)) >> 64; d = table[start..start+P]",
        "fingerprint": format!("sha256 of every {FINGERPRINT_STRIDE}th entry (f32 LE): {}", table().fingerprint),
        "init": "Glorot uniform: ChaCha8Rng::seed_from_u64(seed), one StandardUniform f32 per parameter in layout order (bias draws discarded), w = (2u-1)*sqrt(6/(fan_in+fan_out)), biases 0",
        "fold": "f32 elementwise theta[i] = theta[i] + m * d[i] (separate multiply and add, no FMA)",
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_moments_are_standard_normal() {
        let t = noise_table();
        let n = t.len() as f64;
        let mean = t.iter().map(|&x| f64::from(x)).sum::<f64>() / n;
        let var = t.iter().map(|&x| (f64::from(x) - mean).powi(2)).sum::<f64>() / n;
        // Standard errors over 2^22 draws: mean 4.9e-4, variance 6.9e-4.
        assert!(mean.abs() < 2e-3, "mean {mean}");
        assert!((var - 1.0).abs() < 3e-3, "var {var}");
    }

    #[test]
    fn chunks_are_independent_of_the_build() {
        // Rebuilding chunk 3 alone gives the same bytes as the threaded build.
        let mut c = vec![0.0f32; NOISE_CHUNK];
        fill_chunk(3, &mut c);
        assert_eq!(&noise_table()[3 * NOISE_CHUNK..4 * NOISE_CHUNK], &c[..]);
    }

    #[test]
    fn windows_stay_inside_and_spread() {
        for p in [1, 11_265, NOISE_LEN] {
            for s in [0u32, 1, 2, u32::MAX] {
                let st = window_start(p, s);
                assert!(st + p <= NOISE_LEN);
            }
        }
        assert_ne!(window_start(11_265, 1), window_start(11_265, 2));
        assert_eq!(window_start(NOISE_LEN, 7), 0);
    }
}
