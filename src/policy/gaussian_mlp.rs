//! TRPO's stochastic policy: a Gaussian MLP with tanh hidden layers, a tanh mean and a
//! state-independent log-std (docs/design.md §2 "Policies", docs/algorithms.md §5.3).
//!
//! The mean network maps obs -> 128 -> 64 -> 32 -> act with tanh after every layer (the
//! output tanh is the paper's "tanh mean"); the log-std rho is a free vector that starts
//! at 0, and the standard deviation is `exp(max(rho, ln 1e-6))` (rllab's hard floor).
//!
//! Parameters are one flat vector W0,b0,W1,b1,W2,b2,W3,b3 followed by the act-dim
//! log-std. Each W has shape (in, out) and is stored row-major, as in the authors' flat
//! parameter order: element (i, j) at `i * out + j`. Read column-major as an `out x in`
//! matrix that is exactly the W of z = W h + b, which the batched passes use directly.
//!
//! Parameters are f32 (what the side file holds), and so are the network's products:
//! every pass goes through the crate's batched forward (matrixmultiply's sgemm). This
//! type holds the shape only; parameters are passed as slices, so the same shape serves
//! the current, the old and every line-search candidate.
//!
//! Passes:
//! - [`MeanRows`]: the sampler's means for a group of observations (the episodes of a
//!   batch stepped in lockstep, or one episode alone in `replay`: the same bits);
//! - `GaussianMlp::forward_rows`: every layer's activations over a batch (TRPO's
//!   update, which differentiates through them).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::batched::{dense_batch, forward_batched_unchecked};
use super::simd::wide_fn;
use super::{Activation, MlpShape, Workspace};
use crate::rollout::Actor;

/// TRPO's hidden sizes (docs/algorithms.md §5.3).
pub(crate) const TRPO_HIDDEN: [usize; 3] = [128, 64, 32];

/// rllab's `min_std`: the log-std is floored at ln(1e-6) (zero gradient below it).
pub(crate) const MIN_STD: f64 = 1e-6;

/// The log-std actually used for a stored value `rho`.
pub(crate) fn effective_log_std(rho: f64) -> f64 {
    rho.max(MIN_STD.ln())
}

/// Whether `rho` is above the floor (so it has a gradient).
pub(crate) fn log_std_is_live(rho: f64) -> bool {
    rho > MIN_STD.ln()
}

/// The shape and parameter layout of a Gaussian MLP, and its passes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GaussianMlp {
    /// `[obs_dim, hidden..., act_dim]`.
    sizes: Vec<usize>,
    w_off: Vec<usize>,
    b_off: Vec<usize>,
    log_std_off: usize,
    n_params: usize,
    /// The hidden layers' activation: tanh for TRPO; MCTSPO's gradient rollout
    /// (docs/algorithms.md §2.9) takes its deterministic MLP's, so the leaf's parameters
    /// are the mean network as they are.
    hidden: Activation,
}

impl GaussianMlp {
    /// A network obs_dim -> hidden... -> act_dim (tests use small hidden sizes).
    pub fn new(obs_dim: usize, hidden: &[usize], act_dim: usize) -> Self {
        assert!(obs_dim > 0 && act_dim > 0, "a policy needs at least one input and output");
        let mut sizes = Vec::with_capacity(hidden.len() + 2);
        sizes.push(obs_dim);
        sizes.extend_from_slice(hidden);
        sizes.push(act_dim);
        let (mut w_off, mut b_off) = (Vec::new(), Vec::new());
        let mut off = 0;
        for l in 0..sizes.len() - 1 {
            w_off.push(off);
            off += sizes[l] * sizes[l + 1];
            b_off.push(off);
            off += sizes[l + 1];
        }
        GaussianMlp {
            sizes,
            w_off,
            b_off,
            log_std_off: off,
            n_params: off + act_dim,
            hidden: Activation::Tanh,
        }
    }

    /// The same network with `hidden` after each hidden layer (the output stays tanh).
    pub fn with_hidden_activation(mut self, hidden: Activation) -> Self {
        self.hidden = hidden;
        self
    }

    /// The hidden layers' activation.
    pub fn hidden_activation(&self) -> Activation {
        self.hidden
    }

    /// TRPO's network: obs -> 128 -> 64 -> 32 -> act.
    pub fn trpo(obs_dim: usize, act_dim: usize) -> Self {
        Self::new(obs_dim, &TRPO_HIDDEN, act_dim)
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.sizes[0]
    }
    /// Action length.
    pub fn act_dim(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }
    /// Layer sizes, input to output.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }
    /// Number of affine layers (hidden layers + the output layer).
    pub fn n_layers(&self) -> usize {
        self.sizes.len() - 1
    }
    /// All parameters: the network's, then the log-std.
    pub fn n_params(&self) -> usize {
        self.n_params
    }
    /// The network's parameters (W, b of every layer); the log-std starts here.
    pub fn log_std_offset(&self) -> usize {
        self.log_std_off
    }
    /// `(in, out)` of layer `l`.
    pub fn layer_dims(&self, l: usize) -> (usize, usize) {
        (self.sizes[l], self.sizes[l + 1])
    }
    /// Where W_l and b_l start in the flat vector.
    pub fn layer_offsets(&self, l: usize) -> (usize, usize) {
        (self.w_off[l], self.b_off[l])
    }

    /// W_l, row-major `(in, out)`.
    pub(crate) fn weights<'a, T>(&self, p: &'a [T], l: usize) -> &'a [T] {
        let (nin, nout) = self.layer_dims(l);
        &p[self.w_off[l]..self.w_off[l] + nin * nout]
    }

    pub(crate) fn bias<'a, T>(&self, p: &'a [T], l: usize) -> &'a [T] {
        &p[self.b_off[l]..self.b_off[l] + self.sizes[l + 1]]
    }

    /// The log standard deviations within parameters `p`.
    pub fn log_std<'a, T>(&self, p: &'a [T]) -> &'a [T] {
        &p[self.log_std_off..self.n_params]
    }

    /// Glorot-uniform weights, zero biases, log-std 0, from `seed`. As the authors' init,
    /// one uniform u in [0, 1) is drawn for every network position in order (bias
    /// positions drawn and discarded) and a weight is (2u - 1) sqrt(6 / (fan_in + fan_out)).
    pub fn init(&self, seed: u32) -> Vec<f32> {
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(b"trpo-ini");
        key[8..12].copy_from_slice(&seed.to_le_bytes());
        let mut rng = ChaCha8Rng::from_seed(key);
        let mut p = vec![0.0f32; self.n_params];
        for l in 0..self.n_layers() {
            let (nin, nout) = self.layer_dims(l);
            let limit = (6.0 / (nin + nout) as f64).sqrt();
            for w in &mut p[self.w_off[l]..self.w_off[l] + nin * nout] {
                let u: f64 = rng.random();
                *w = ((2.0 * u - 1.0) * limit) as f32;
            }
            for _ in 0..nout {
                let _discarded: f64 = rng.random();
            }
        }
        p
    }

    /// The mean network as the crate's deterministic MLP shape: the same flat layout, the
    /// hidden activation and tanh output, so the log-std block is all that is left over.
    pub(crate) fn mean_shape(&self) -> MlpShape {
        MlpShape::new(&self.sizes, self.hidden).expect("a Gaussian MLP's sizes are valid")
    }

    /// Multiply-adds of one row's mean (the matrix products only).
    pub fn macs_per_row(&self) -> usize {
        self.sizes.windows(2).map(|w| w[0] * w[1]).sum()
    }

    /// Every layer's activations for `rows` row-major observations: `acts[l]` becomes the
    /// `rows x out_l` output of layer l (the last is the mean). The same products and
    /// tanh as [`crate::policy::forward_batched`], so the mean is bit-identical to it.
    pub(crate) fn forward_rows(&self, p: &[f32], obs: &[f32], rows: usize, acts: &mut [Vec<f32>]) {
        forward_rows_wide(self, p, obs, rows, acts);
    }
}

wide_fn! {
    /// [`GaussianMlp::forward_rows`], at the CPU's widest SIMD width.
    fn forward_rows_wide(
        net: &GaussianMlp,
        p: &[f32],
        obs: &[f32],
        rows: usize,
        acts: &mut [Vec<f32>],
    ) {
        for l in 0..net.n_layers() {
            let (nin, nout) = net.layer_dims(l);
            let (done, rest) = acts.split_at_mut(l);
            let input: &[f32] =
                if l == 0 { &obs[..rows * nin] } else { &done[l - 1][..rows * nin] };
            let y = &mut rest[0];
            y.resize(rows * nout, 0.0);
            dense_batch(input, rows, net.weights(p, l), net.bias(p, l), y);
            let f = if l + 1 == net.n_layers() { Activation::Tanh } else { net.hidden };
            f.apply(y);
        }
    }
}

/// Rows below this are padded up to it before a sampling forward pass, so that every
/// product with sides above 5 goes through sgemm whatever the number of rows, and each
/// row's mean is the same bits alone or in any group (replay runs one episode alone).
pub(crate) const SAMPLER_MIN_ROWS: usize = 6;

/// The sampler's forward pass: the means of `rows` observations computed together.
#[derive(Clone, Debug)]
pub struct MeanRows {
    shape: MlpShape,
    obs: Vec<f32>,
    out: Vec<f32>,
    ws: Workspace,
}

impl MeanRows {
    /// Buffers for the mean network of `net`.
    pub fn new(net: &GaussianMlp) -> Self {
        MeanRows { shape: net.mean_shape(), obs: Vec::new(), out: Vec::new(), ws: Workspace::new() }
    }

    /// The means (row-major, `rows x act_dim`) of the row-major observations `obs`, with
    /// `params` the policy's parameters (the log-std block is ignored).
    pub fn compute(&mut self, params: &[f32], obs: &[f32], rows: usize) -> &[f32] {
        let (od, ad) = (self.shape.obs_dim(), self.shape.act_dim());
        let padded = rows.max(SAMPLER_MIN_ROWS);
        self.obs.clear();
        self.obs.extend_from_slice(&obs[..rows * od]);
        self.obs.resize(padded * od, 0.0);
        self.out.resize(padded * ad, 0.0);
        let net = &params[..self.shape.num_params()];
        forward_batched_unchecked(&self.shape, net, &self.obs, padded, &mut self.out, &mut self.ws);
        &self.out[..rows * ad]
    }
}

/// The sampling standard deviations exp(max(rho, ln 1e-6)) of parameters `params`.
pub(crate) fn sampling_std(net: &GaussianMlp, params: &[f32]) -> Vec<f64> {
    net.log_std(params).iter().map(|&r| effective_log_std(f64::from(r)).exp()).collect()
}

/// One sampled action: mean + std * N(0, 1) per dim in order (or the mean alone), as f32.
pub(crate) fn sample_action(
    mu: &[f32],
    std: &[f64],
    noise: Option<&mut ChaCha8Rng>,
    action: &mut [f32],
) {
    match noise {
        Some(rng) => {
            for ((a, m), s) in action.iter_mut().zip(mu).zip(std) {
                let e: f64 = StandardNormal.sample(rng);
                *a = (f64::from(*m) + s * e) as f32;
            }
        }
        None => action.copy_from_slice(mu),
    }
}

/// Samples actions mean + std * N(0, 1) (or the mean alone), one observation at a time,
/// through the sampler's forward pass (the same bits as in a lockstep batch). The action
/// is unclipped, as in the authors' TRPO (the env clips).
pub struct GaussianActor<'a> {
    params: &'a [f32],
    std: Vec<f64>,
    noise: Option<ChaCha8Rng>,
    mean: MeanRows,
}

impl<'a> GaussianActor<'a> {
    /// `noise` None gives the mean (noise-free) policy.
    pub fn new(net: &GaussianMlp, params: &'a [f32], noise: Option<ChaCha8Rng>) -> Self {
        GaussianActor { params, std: sampling_std(net, params), noise, mean: MeanRows::new(net) }
    }
}

impl Actor for GaussianActor<'_> {
    fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        let mu = self.mean.compute(self.params, obs, 1);
        sample_action(mu, &self.std, self.noise.as_mut(), action);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_matches_the_authors_parameter_counts() {
        // docs/algorithms.md §1.1 (deterministic MLP) plus act_dim log-std entries.
        assert_eq!(GaussianMlp::trpo(6, 1).n_params(), 11_265 + 1);
        assert_eq!(GaussianMlp::trpo(2, 1).n_params(), 10_753 + 1);
        assert_eq!(GaussianMlp::trpo(28, 8).n_params(), 14_312 + 8);
    }

    #[test]
    fn init_is_glorot_uniform_with_zero_biases_and_log_std() {
        let net = GaussianMlp::trpo(6, 1);
        let p = net.init(7);
        assert_eq!(p, net.init(7));
        assert_ne!(p, net.init(8));
        // Acrobot ranges from docs/algorithms.md §1.1.
        for (l, limit) in [0.2116f32, 0.1768, 0.25, 0.4264].into_iter().enumerate() {
            let (nin, nout) = net.layer_dims(l);
            let (w, b) = net.layer_offsets(l);
            let ws = &p[w..w + nin * nout];
            let max = ws.iter().fold(0.0f32, |m, x| m.max(x.abs()));
            assert!(max <= limit + 1e-4 && max > 0.8 * limit, "layer {l}: max {max}");
            assert!(p[b..b + nout].iter().all(|&x| x == 0.0));
        }
        assert_eq!(net.log_std(&p), &[0.0]);
    }

    #[test]
    fn a_rows_mean_does_not_depend_on_its_group() {
        for (od, ad) in [(6, 1), (2, 1), (15, 3), (28, 8)] {
            let net = GaussianMlp::trpo(od, ad);
            let p = net.init(1);
            let n = 13;
            let obs: Vec<f32> = (0..od * n).map(|i| ((i * 37 % 11) as f32 - 5.0) * 0.3).collect();
            let mut m = MeanRows::new(&net);
            let all = m.compute(&p, &obs, n).to_vec();
            for start in [0, 3, 7, 12] {
                for len in 1..=n - start {
                    let part = m.compute(&p, &obs[start * od..], len).to_vec();
                    assert_eq!(
                        part,
                        all[start * ad..(start + len) * ad],
                        "{od}->{ad} rows {start}+{len}"
                    );
                }
            }
            // The same as the crate's batched forward over all the rows.
            let mut acts = vec![Vec::new(); net.n_layers()];
            net.forward_rows(&p, &obs, n, &mut acts);
            assert_eq!(acts[net.n_layers() - 1], all);
        }
    }
}
