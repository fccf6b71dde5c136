//! Glorot-uniform initialisation from a seed, biases zero (docs/algorithms.md §1.1).
//!
//! As the authors' `init_policy_np`: one uniform draw per parameter over the whole flat
//! vector, in layout order, the bias positions' draws discarded. The generator is
//! `ChaCha8Rng::seed_from_u64(seed)` (recorded in [`super::noise_identity`]); each weight is
//! `(2u - 1) * sqrt(6 / (fan_in + fan_out))` in f32, so it lies in `[-limit, limit)`.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::MlpShape;
use super::error::{PolicyError, check_len};

/// The Glorot-uniform bound of a `(fan_in, fan_out)` weight matrix, in f32.
pub fn glorot_limit(fan_in: usize, fan_out: usize) -> f32 {
    (6.0f64 / (fan_in + fan_out) as f64).sqrt() as f32
}

/// Writes the initial parameters of `seed` into `out` (length `shape.num_params()`).
pub fn glorot_init(shape: &MlpShape, seed: u32, out: &mut [f32]) -> Result<(), PolicyError> {
    check_len("parameter vector", out.len(), shape.num_params())?;
    let mut rng = ChaCha8Rng::seed_from_u64(u64::from(seed));
    for layer in shape.layers() {
        let limit = glorot_limit(layer.fan_in, layer.fan_out);
        for w in &mut out[layer.weights()] {
            let u: f32 = rng.random();
            *w = (2.0 * u - 1.0) * limit;
        }
        for b in &mut out[layer.biases()] {
            let _discarded: f32 = rng.random();
            *b = 0.0;
        }
    }
    Ok(())
}
