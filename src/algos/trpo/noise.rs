//! TRPO's noise identity: each episode's own action-noise stream, and what the record
//! states about it and about the forward kernel (replay is exact only where they match).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

use crate::policy::gaussian_mlp::SAMPLER_MIN_ROWS;
use crate::policy::{batched_kernel, single_step_kernel};

/// The action-noise stream of episode `episode` of iteration `iteration`.
pub fn action_noise(seed: u32, iteration: u64, episode: u64) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(b"trpo-act");
    key[8..12].copy_from_slice(&seed.to_le_bytes());
    key[12..20].copy_from_slice(&iteration.to_le_bytes());
    key[20..28].copy_from_slice(&episode.to_le_bytes());
    ChaCha8Rng::from_seed(key)
}

/// The record's `noise`: the identity of the action-noise streams and of the init.
pub fn noise_json() -> Value {
    json!({
        "kind": "trpo-action-noise",
        "generator": "ChaCha8Rng (rand_chacha 0.10)",
        "key": "b\"trpo-act\" ++ seed u32 LE ++ iteration u64 LE ++ episode u64 LE ++ 4 zero bytes",
        "normal": "rand_distr 0.6 StandardNormal (f64), act_dim draws per step",
        "init": "ChaCha8Rng key b\"trpo-ini\" ++ seed u32 LE ++ zeros; Glorot-uniform, zero biases, log-std 0",
    })
}

/// The record's `forward_kernel`: every policy pass is f32 through the crate's kernels
/// (the single-row kernel for products with a side of 5 or less, sgemm otherwise, whose
/// SIMD path follows the CPU); the sampler pads its row groups to at least
/// `SAMPLER_MIN_ROWS` rows, so replay (one episode alone) gives the sampled bits on the
/// same machine.
pub fn forward_kernel() -> String {
    format!(
        "single={} batched={} sampler=lockstep-f32-min-rows-{}",
        single_step_kernel(),
        batched_kernel(),
        SAMPLER_MIN_ROWS
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;
    use rand_chacha::ChaCha8Rng;

    fn first_draws(mut r: ChaCha8Rng) -> [u64; 4] {
        [r.random(), r.random(), r.random(), r.random()]
    }

    #[test]
    fn each_episode_has_its_own_reproducible_noise_stream() {
        let base = first_draws(action_noise(3, 10, 4));
        assert_eq!(base, first_draws(action_noise(3, 10, 4)));
        for other in [action_noise(4, 10, 4), action_noise(3, 11, 4), action_noise(3, 10, 5)] {
            assert_ne!(base, first_draws(other));
        }
    }
}
