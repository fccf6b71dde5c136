//! TRPO's stochastic policy: a Gaussian MLP with tanh hidden layers, a tanh mean and a
//! state-independent log-std (design.md §2 "Policies", algorithms.md §3.3).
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
//! The canonical parameters are f32 (what the side file holds and the sampler runs); all
//! arithmetic is f64. This type holds the shape only; parameters are passed as slices, so
//! the same shape serves the current, the old and every line-search candidate.
//!
//! Passes:
//! - [`GaussianMlp::mean`]: one observation, scalar loops (the sampler; bit-reproducible
//!   on any CPU, which `replay` relies on);
//! - [`GaussianMlp::forward_batch`], [`GaussianMlp::jvp_batch`] (forward-mode tangents,
//!   J v) and [`GaussianMlp::vjp_batch`] (reverse mode, J^T u) over a batch of columns,
//!   through nalgebra's gemm (matrixmultiply's dgemm).

use nalgebra::{DMatrix, DMatrixView, DMatrixViewMut};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::rollout::Actor;

/// TRPO's hidden sizes (author-implementation.md §4).
pub const TRPO_HIDDEN: [usize; 3] = [128, 64, 32];

/// rllab's `min_std`: the log-std is floored at ln(1e-6) (zero gradient below it).
pub const MIN_STD: f64 = 1e-6;

/// The log-std actually used for a stored value `rho`.
pub fn effective_log_std(rho: f64) -> f64 {
    rho.max(MIN_STD.ln())
}

/// Whether `rho` is above the floor (so it has a gradient).
pub fn log_std_is_live(rho: f64) -> bool {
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
}

/// Per-layer buffers of the single-observation forward pass.
#[derive(Clone, Debug)]
pub struct StepScratch {
    /// `bufs[0]` is the widened input, `bufs[l + 1]` the output of layer l.
    bufs: Vec<Vec<f64>>,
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
        GaussianMlp { sizes, w_off, b_off, log_std_off: off, n_params: off + act_dim }
    }

    /// TRPO's network: obs -> 128 -> 64 -> 32 -> act.
    pub fn trpo(obs_dim: usize, act_dim: usize) -> Self {
        Self::new(obs_dim, &TRPO_HIDDEN, act_dim)
    }

    pub fn obs_dim(&self) -> usize {
        self.sizes[0]
    }
    pub fn act_dim(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }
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

    /// W_l as the `out x in` matrix of z = W h + b.
    pub fn weights<'a>(&self, p: &'a [f64], l: usize) -> DMatrixView<'a, f64> {
        let (nin, nout) = self.layer_dims(l);
        DMatrixView::from_slice(&p[self.w_off[l]..self.w_off[l] + nin * nout], nout, nin)
    }

    pub fn bias<'a, T>(&self, p: &'a [T], l: usize) -> &'a [T] {
        &p[self.b_off[l]..self.b_off[l] + self.sizes[l + 1]]
    }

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

    pub fn step_scratch(&self) -> StepScratch {
        StepScratch { bufs: self.sizes.iter().map(|&n| vec![0.0; n]).collect() }
    }

    /// The mean action for one observation (scalar loops, fixed order).
    pub fn mean<'s>(&self, p: &[f64], obs: &[f32], s: &'s mut StepScratch) -> &'s [f64] {
        for (d, o) in s.bufs[0].iter_mut().zip(obs) {
            *d = f64::from(*o);
        }
        for l in 0..self.n_layers() {
            let (nin, nout) = self.layer_dims(l);
            let (lo, hi) = s.bufs.split_at_mut(l + 1);
            let (x, y) = (&lo[l], &mut hi[0]);
            let w = &p[self.w_off[l]..self.w_off[l] + nin * nout];
            y.copy_from_slice(self.bias(p, l));
            for (xi, row) in x.iter().zip(w.chunks_exact(nout)) {
                for (yj, wij) in y.iter_mut().zip(row) {
                    *yj += xi * wij;
                }
            }
            for yj in y.iter_mut() {
                *yj = yj.tanh();
            }
        }
        &s.bufs[self.n_layers()]
    }

    /// One `out_l x n` matrix per layer, for activations, tangents or deltas.
    pub fn batch_buffers(&self, n: usize) -> Vec<DMatrix<f64>> {
        (0..self.n_layers()).map(|l| DMatrix::zeros(self.sizes[l + 1], n)).collect()
    }

    /// Activations of every layer for the columns of `x` (`obs_dim x n`); the last is the
    /// mean action.
    pub fn forward_batch(&self, p: &[f64], x: &DMatrix<f64>, acts: &mut [DMatrix<f64>]) {
        for l in 0..self.n_layers() {
            let (done, rest) = acts.split_at_mut(l);
            let input = if l == 0 { x } else { &done[l - 1] };
            let z = &mut rest[0];
            z.gemm(1.0, &self.weights(p, l), input, 0.0);
            let b = self.bias(p, l);
            for col in z.as_mut_slice().chunks_exact_mut(b.len()) {
                for (zj, bj) in col.iter_mut().zip(b) {
                    *zj = (*zj + bj).tanh();
                }
            }
        }
    }

    /// Forward-mode tangents at the point whose activations are `acts`: `tan[l]` becomes
    /// d(acts[l])/d(theta) . v; the last is J_mu v. The log-std block of `v` is unused.
    pub fn jvp_batch(
        &self,
        p: &[f64],
        v: &[f64],
        x: &DMatrix<f64>,
        acts: &[DMatrix<f64>],
        tan: &mut [DMatrix<f64>],
    ) {
        for l in 0..self.n_layers() {
            let (done, rest) = tan.split_at_mut(l);
            let t = &mut rest[0];
            let input = if l == 0 { x } else { &acts[l - 1] };
            t.gemm(1.0, &self.weights(v, l), input, 0.0);
            if l > 0 {
                t.gemm(1.0, &self.weights(p, l), &done[l - 1], 1.0);
            }
            let vb = self.bias(v, l);
            let n = vb.len();
            for (tc, hc) in
                t.as_mut_slice().chunks_exact_mut(n).zip(acts[l].as_slice().chunks_exact(n))
            {
                for ((tj, hj), bj) in tc.iter_mut().zip(hc).zip(vb) {
                    *tj = (*tj + bj) * (1.0 - hj * hj);
                }
            }
        }
    }

    /// W_l^T (`in x out`) of every layer, as contiguous matrices for the reverse pass.
    pub fn transposed_weights(&self, p: &[f64]) -> Vec<DMatrix<f64>> {
        (0..self.n_layers()).map(|l| self.weights(p, l).transpose()).collect()
    }

    /// Every layer's input transposed (`n x in`): `x^T`, then `acts[l]^T` for all but the
    /// output layer, as contiguous matrices for the reverse pass.
    pub fn transposed_inputs(&self, x: &DMatrix<f64>, acts: &[DMatrix<f64>]) -> Vec<DMatrix<f64>> {
        let mut v = Vec::with_capacity(self.n_layers());
        v.push(x.transpose());
        for a in &acts[..self.n_layers() - 1] {
            v.push(a.transpose());
        }
        v
    }

    /// Reverse mode at the point whose activations are `acts` (with the transposes of its
    /// weights `wt` and inputs `inputs_t`). On entry the last matrix of `d` holds dL/d(mu)
    /// per column; on return `grad[..log_std_offset()]` holds dL/d(theta) for the network
    /// (overwritten) and `d` has been used as scratch.
    ///
    /// Every matrix handed to nalgebra's gemm is contiguous: nalgebra 0.35's small-matrix
    /// fallback (`axcpy_uninit`) indexes a strided vector by its raw slice length and so
    /// reads and writes out of bounds with row-strided (transposed) views.
    pub fn vjp_batch(
        &self,
        wt: &[DMatrix<f64>],
        inputs_t: &[DMatrix<f64>],
        acts: &[DMatrix<f64>],
        d: &mut [DMatrix<f64>],
        grad: &mut [f64],
    ) {
        for l in (0..self.n_layers()).rev() {
            for (dv, hv) in d[l].as_mut_slice().iter_mut().zip(acts[l].as_slice()) {
                *dv *= 1.0 - hv * hv;
            }
            let (nin, nout) = self.layer_dims(l);
            {
                let gw = &mut grad[self.w_off[l]..self.w_off[l] + nin * nout];
                let mut gw = DMatrixViewMut::from_slice(gw, nout, nin);
                gw.gemm(1.0, &d[l], &inputs_t[l], 0.0);
            }
            let gb = &mut grad[self.b_off[l]..self.b_off[l] + nout];
            gb.fill(0.0);
            for col in d[l].as_slice().chunks_exact(nout) {
                for (g, v) in gb.iter_mut().zip(col) {
                    *g += v;
                }
            }
            if l > 0 {
                let (lo, hi) = d.split_at_mut(l);
                lo[l - 1].gemm(1.0, &wt[l], &hi[0], 0.0);
            }
        }
    }
}

/// Samples actions mean + std * N(0, 1) (or the mean alone), one observation at a time.
/// The action is unclipped, as in the authors' TRPO (the env clips).
pub struct GaussianActor<'a> {
    net: &'a GaussianMlp,
    params: &'a [f64],
    std: Vec<f64>,
    noise: Option<ChaCha8Rng>,
    scratch: StepScratch,
}

impl<'a> GaussianActor<'a> {
    /// `params` are the policy's (f32) parameters widened to f64; `noise` None gives the
    /// mean (noise-free) policy.
    pub fn new(net: &'a GaussianMlp, params: &'a [f64], noise: Option<ChaCha8Rng>) -> Self {
        let std = net.log_std(params).iter().map(|&r| effective_log_std(r).exp()).collect();
        GaussianActor { net, params, std, noise, scratch: net.step_scratch() }
    }
}

impl Actor for GaussianActor<'_> {
    fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        let mu = self.net.mean(self.params, obs, &mut self.scratch);
        match &mut self.noise {
            Some(rng) => {
                for ((a, m), s) in action.iter_mut().zip(mu).zip(&self.std) {
                    let e: f64 = StandardNormal.sample(rng);
                    *a = (m + s * e) as f32;
                }
            }
            None => {
                for (a, m) in action.iter_mut().zip(mu) {
                    *a = *m as f32;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn widen(p: &[f32]) -> Vec<f64> {
        p.iter().map(|&x| f64::from(x)).collect()
    }

    #[test]
    fn layout_matches_the_authors_parameter_counts() {
        // author-implementation.md §5 (deterministic MLP) plus act_dim log-std entries.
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
        // Acrobot ranges from author-implementation.md §5.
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
    fn single_and_batched_forward_agree() {
        let net = GaussianMlp::new(3, &[7, 6], 2);
        let p = widen(&net.init(1));
        let obs: Vec<f32> = (0..3 * 9).map(|i| ((i * 37 % 11) as f32 - 5.0) * 0.3).collect();
        let x = DMatrix::from_iterator(3, 9, obs.iter().map(|&o| f64::from(o)));
        let mut acts = net.batch_buffers(9);
        net.forward_batch(&p, &x, &mut acts);
        let mut s = net.step_scratch();
        for c in 0..9 {
            let mu = net.mean(&p, &obs[3 * c..3 * c + 3], &mut s).to_vec();
            for (i, m) in mu.iter().enumerate() {
                assert!((m - acts[2][(i, c)]).abs() < 1e-12);
            }
        }
    }
}
