//! An independent f64 reference of the MLP for the policy tests: a naive loop over the
//! garage layout (y = f(x·W + b), W row-major (fan_in, fan_out), flat W0,b0,W1,b1,...),
//! written without the crate's kernels.
#![allow(dead_code)]

use mctspo::policy::{Activation, MlpShape};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// The six tasks' (name, obs, act) and parameter counts of docs/algorithms.md §1.1.
pub const TASKS: [(&str, usize, usize, usize); 6] = [
    ("acrobot", 6, 1, 11_265),
    ("mountain-car", 2, 1, 10_753),
    ("bipedal-walker", 24, 4, 13_668),
    ("hopper", 15, 3, 12_483),
    ("half-cheetah", 26, 6, 13_990),
    ("ant", 28, 8, 14_312),
];

pub fn reference_forward(
    sizes: &[usize],
    hidden: Activation,
    params: &[f64],
    obs: &[f64],
) -> Vec<f64> {
    let mut x = obs.to_vec();
    let mut off = 0;
    let layers = sizes.len() - 1;
    for l in 0..layers {
        let (n_in, n_out) = (sizes[l], sizes[l + 1]);
        let w = &params[off..off + n_in * n_out];
        let b = &params[off + n_in * n_out..off + n_in * n_out + n_out];
        off += n_in * n_out + n_out;
        let mut y = vec![0.0; n_out];
        for j in 0..n_out {
            let mut z = b[j];
            for i in 0..n_in {
                z += x[i] * w[i * n_out + j];
            }
            y[j] =
                if l + 1 == layers || hidden == Activation::Tanh { z.tanh() } else { z.max(0.0) };
        }
        x = y;
    }
    x
}

/// Reference outputs for every row of `obs` at `params + s * dir`.
pub fn reference_rows(
    shape: &MlpShape,
    params: &[f32],
    dir: &[f32],
    s: f64,
    obs: &[f32],
) -> Vec<f64> {
    let theta: Vec<f64> =
        params.iter().zip(dir).map(|(&p, &d)| f64::from(p) + s * f64::from(d)).collect();
    obs.chunks(shape.obs_dim())
        .flat_map(|row| {
            let x: Vec<f64> = row.iter().map(|&v| f64::from(v)).collect();
            reference_forward(shape.sizes(), shape.hidden(), &theta, &x)
        })
        .collect()
}

pub fn normal_rows(rows: usize, dim: usize, seed: u64, scale: f32) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..rows * dim)
        .map(|_| scale * <StandardNormal as Distribution<f32>>::sample(&StandardNormal, &mut rng))
        .collect()
}
