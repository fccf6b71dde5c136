//! TRPO's objective on one batch: the surrogate loss
//! L(theta) = -(1/N) sum_n exp(log pi_theta(a_n|s_n) - log pi_old(a_n|s_n)) A_n, its
//! gradient at theta_old, the mean KL(old || new), and the analytic Fisher-vector product
//! F v = [(1/N) sum_n J_n^T (sigma^-2 . J_n v_net); 2 v_rho] + damping v of the diagonal
//! Gaussian (the exact Hessian of the mean KL at theta_old), J_n being the Jacobian of the
//! mean at step n.
//!
//! Every product is a batched f32 matrix product (matrixmultiply's sgemm). The mean's
//! backpropagated sensitivities at theta_old, delta_l^(i) = d mu_i / d z_l (z_l the
//! pre-activation of layer l) for every step and action dim, are computed once per batch;
//! then with H_l the activations at theta_old and V_l, vb_l the blocks of v:
//! - J v, row n, dim i: sum_l `delta_l^(i)[n] . (H_(l-1) V_l + vb_l)[n]`, one product per layer;
//! - J^T u: the W_l block is H_(l-1)^T M_l, the b_l block the column sums of M_l, with
//!   `M_l[n] = sum_i u[n, i] delta_l^(i)[n]`, one product per layer.
//!
//! A Fisher-vector product thus costs two forward passes' multiply-adds whatever the
//! action dimension.
//!
//! The batch is cut into fixed chunks of [`CHUNK_ROWS`] steps in index order. Chunks are
//! processed in parallel (each into its own buffers) and their partial sums are added in
//! f64 in chunk order, so every result is independent of the thread count.

use std::ops::Range;

use rayon::prelude::*;

use crate::policy::batched::{Strided, dense_batch, gemm_into};
use crate::policy::gaussian_mlp::{GaussianMlp, effective_log_std, log_std_is_live};
use crate::policy::simd::wide_fn;
use crate::policy::{MlpShape, Workspace, forward_batched};

/// Steps per chunk (fixed, so sums never depend on the thread count).
pub const CHUNK_ROWS: usize = 256;

/// rllab's 1e-8 in the KL's denominator 2 sigma_new^2 + 1e-8.
pub(crate) const KL_EPS: f64 = 1e-8;

const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// The log-likelihood of `a` under N(mu, diag(std^2)) with `rho` = ln std.
pub(crate) fn log_likelihood(a: &[f32], mu: &[f32], rho: &[f64], std: &[f64]) -> f64 {
    let mut s = 0.0;
    for i in 0..a.len() {
        let z = (f64::from(a[i]) - f64::from(mu[i])) / std[i];
        s += -rho[i] - 0.5 * z * z;
    }
    s - a.len() as f64 * HALF_LN_2PI
}

/// rllab's KL(old || new) of two diagonal Gaussians, summed over action dims.
pub(crate) fn kl_diag(
    mu_old: &[f32],
    rho_old: &[f64],
    std_old: &[f64],
    mu_new: &[f32],
    rho_new: &[f64],
    std_new: &[f64],
) -> f64 {
    let mut k = 0.0;
    for i in 0..mu_old.len() {
        let d = f64::from(mu_old[i]) - f64::from(mu_new[i]);
        let (so, sn) = (std_old[i], std_new[i]);
        k += (d * d + so * so - sn * sn) / (2.0 * sn * sn + KL_EPS) + rho_new[i] - rho_old[i];
    }
    k
}

/// The effective log-std and the std of (f32) parameters `theta`.
fn log_std_parts(net: &GaussianMlp, theta: &[f32]) -> (Vec<f64>, Vec<f64>) {
    let rho: Vec<f64> =
        net.log_std(theta).iter().map(|&r| effective_log_std(f64::from(r))).collect();
    let std = rho.iter().map(|r| r.exp()).collect();
    (rho, std)
}

fn narrow(p: &[f64]) -> Vec<f32> {
    p.iter().map(|&v| v as f32).collect()
}

struct Chunk {
    m: usize,
    /// `m x obs_dim`, row-major.
    obs: Vec<f32>,
    /// `m x act_dim`.
    actions: Vec<f32>,
    adv: Vec<f64>,
    old_logp: Vec<f64>,
    /// Activations at theta_old, `m x out_l` per layer.
    acts: Vec<Vec<f32>>,
    /// `delta[i][l]`: d mu_i / d z_l at theta_old, `m x out_l`.
    delta: Vec<Vec<Vec<f32>>>,
    /// Per-layer `m x out_l` scratch: H V + vb in J v, M in J^T u.
    work: Vec<Vec<f32>>,
    /// `m x act_dim`: J v, then u.
    u: Vec<f32>,
    /// A candidate's means, `m x act_dim`.
    mean: Vec<f32>,
    ws: Workspace,
    /// This chunk's part of a gradient or Fisher-vector product.
    grad: Vec<f32>,
    /// This chunk's part of the log-std gradient.
    rho_grad: Vec<f64>,
    sums: (f64, f64),
}

/// Multiply-adds of a batch's matrix products, by pass (`bench --what trpo` sets them
/// against the batched GEMM rate: the floor of the update's time).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct PassMacs {
    /// The forward pass at theta_old and the mean's sensitivities.
    pub(crate) build: u64,
    /// J^T u of the loss gradient.
    pub(crate) gradient: u64,
    /// The Fisher-vector products (J v and J^T u each).
    pub(crate) fisher: u64,
    /// The line search's forward passes (the chunks a rejection proof left out excluded).
    pub(crate) line_search: u64,
}

impl PassMacs {
    pub(crate) fn total(&self) -> u64 {
        self.build + self.gradient + self.fisher + self.line_search
    }
}

impl std::ops::AddAssign for PassMacs {
    fn add_assign(&mut self, o: Self) {
        self.build += o.build;
        self.gradient += o.gradient;
        self.fisher += o.fisher;
        self.line_search += o.line_search;
    }
}

/// One batch of (observation, action, advantage) with the policy that sampled it.
pub struct SurrogateBatch {
    net: GaussianMlp,
    shape: MlpShape,
    theta_old: Vec<f64>,
    old_rho: Vec<f64>,
    old_std: Vec<f64>,
    live: Vec<bool>,
    chunks: Vec<Chunk>,
    n: usize,
    macs: PassMacs,
}

impl SurrogateBatch {
    /// `obs` (N x obs_dim) and `actions` (N x act_dim) are row-major, one row per step, as
    /// [`crate::rollout::Episode`] stores them; `adv` has N entries; `theta_old` are the
    /// parameters that sampled the actions (used at f32, the policy's precision).
    pub fn new(
        net: &GaussianMlp,
        theta_old: &[f64],
        obs: &[f32],
        actions: &[f32],
        adv: &[f64],
    ) -> Self {
        let (od, ad) = (net.obs_dim(), net.act_dim());
        let n = adv.len();
        assert_eq!(theta_old.len(), net.n_params(), "theta_old has the policy's length");
        assert_eq!(obs.len(), n * od, "one observation per advantage");
        assert_eq!(actions.len(), n * ad, "one action per advantage");
        assert!(n > 0, "a batch has at least one step");
        let theta32 = narrow(theta_old);
        let (old_rho, old_std) = log_std_parts(net, &theta32);
        let live = net.log_std(&theta32).iter().map(|&r| log_std_is_live(f64::from(r))).collect();
        let layers = net.n_layers();
        let mut chunks: Vec<Chunk> = (0..n)
            .step_by(CHUNK_ROWS)
            .map(|start| {
                let end = (start + CHUNK_ROWS).min(n);
                let m = end - start;
                Chunk {
                    m,
                    obs: obs[start * od..end * od].to_vec(),
                    actions: actions[start * ad..end * ad].to_vec(),
                    adv: adv[start..end].to_vec(),
                    old_logp: vec![0.0; m],
                    acts: vec![Vec::new(); layers],
                    delta: Vec::new(),
                    work: (0..layers).map(|l| vec![0.0; m * net.layer_dims(l).1]).collect(),
                    u: vec![0.0; m * ad],
                    mean: vec![0.0; m * ad],
                    ws: Workspace::new(),
                    grad: vec![0.0; net.log_std_offset()],
                    rho_grad: vec![0.0; ad],
                    sums: (0.0, 0.0),
                }
            })
            .collect();
        chunks.par_iter_mut().for_each(|c| prepare_chunk(net, &theta32, &old_rho, &old_std, c));
        // The forward pass at theta_old, then per action dim the backward products of
        // every layer but the first and the last (whose sensitivities are elementwise).
        let forward = net.macs_per_row() as u64 * n as u64;
        let back: u64 = (1..layers - 1)
            .map(|l| {
                let (nin, nout) = net.layer_dims(l);
                (nin * nout) as u64
            })
            .sum();
        SurrogateBatch {
            shape: net.mean_shape(),
            net: net.clone(),
            theta_old: theta_old.to_vec(),
            old_rho,
            old_std,
            live,
            chunks,
            n,
            macs: PassMacs { build: forward + back * ad as u64 * n as u64, ..PassMacs::default() },
        }
    }

    /// Number of steps N.
    pub fn len(&self) -> usize {
        self.n
    }
    /// Whether the batch has no step.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// The Gaussian MLP the batch was built for.
    pub fn net(&self) -> &GaussianMlp {
        &self.net
    }
    pub(crate) fn theta_old(&self) -> &[f64] {
        &self.theta_old
    }
    /// Multiply-adds of the matrix products taken so far (construction included).
    pub(crate) fn macs(&self) -> u64 {
        self.macs.total()
    }
    /// The same, by pass.
    pub(crate) fn pass_macs(&self) -> PassMacs {
        self.macs
    }

    /// The surrogate loss and the mean KL(old || new) at `theta` (rounded to f32).
    pub fn loss_kl(&mut self, theta: &[f64]) -> (f64, f64) {
        let theta32 = narrow(theta);
        let (rho, std) = log_std_parts(&self.net, &theta32);
        self.evaluate_chunks(&theta32, &rho, &std, 0..self.chunks.len());
        self.mean_sums()
    }

    /// The forward pass and the loss and KL sums at `theta32` of the chunks in `range`.
    fn evaluate_chunks(&mut self, theta32: &[f32], rho: &[f64], std: &[f64], range: Range<usize>) {
        let (shape, old_rho, old_std) = (&self.shape, &self.old_rho, &self.old_std);
        let net_params = &theta32[..self.net.log_std_offset()];
        let last = self.net.n_layers() - 1;
        let chunks = &mut self.chunks[range];
        chunks.par_iter_mut().for_each(|c| {
            forward_batched(shape, net_params, &c.obs, c.m, &mut c.mean, &mut c.ws)
                .expect("chunk buffers have the policy's sizes");
            c.sums = loss_kl_sums(c, &c.mean, &c.acts[last], rho, std, old_rho, old_std);
        });
        let rows: u64 = chunks.iter().map(|c| c.m as u64).sum();
        self.macs.line_search += self.net.macs_per_row() as u64 * rows;
    }

    /// [`SurrogateBatch::loss_kl`] for a line-search candidate that passes only with a mean
    /// KL of at most `max_kl`: `None` once the chunks done so far prove the mean KL above
    /// `max_kl`, else exactly `loss_kl(theta)`.
    ///
    /// The proof is exact, not a tolerance. The policy's std does not depend on the state,
    /// so each row's KL is the same expression in the row's squared mean gap d^2 >= 0, and
    /// every rounded operation in it (and in the sums after it) is nondecreasing in d^2.
    /// A row not computed yet is therefore at least the row with d = 0, and the mean KL is
    /// at least the same sums taken with those rows in place of the missing ones. Chunks
    /// run in waves of the pool's thread count, in chunk order; a candidate that passes is
    /// computed whole, by the same code and sums as `loss_kl`, so the bits never depend on
    /// where the rejection came.
    pub fn loss_kl_within(&mut self, theta: &[f64], max_kl: f64) -> Option<(f64, f64)> {
        let theta32 = narrow(theta);
        let (rho, std) = log_std_parts(&self.net, &theta32);
        let zero_gap = vec![0.0f32; rho.len()];
        let row_floor = kl_diag(&zero_gap, &self.old_rho, &self.old_std, &zero_gap, &rho, &std);
        let floors: Vec<f64> =
            self.chunks.iter().map(|c| (0..c.m).fold(0.0, |s, _| s + row_floor)).collect();
        let wave = rayon::current_num_threads().max(1);
        let n = self.n as f64;
        // `kl_done`: the chunk-order sum of the computed chunks' KL, the prefix of the sum
        // `mean_sums` takes; the floor goes on from it over the chunks still to do.
        let (mut done, mut kl_done) = (0, 0.0);
        while done < self.chunks.len() {
            let end = (done + wave).min(self.chunks.len());
            self.evaluate_chunks(&theta32, &rho, &std, done..end);
            kl_done = self.chunks[done..end].iter().fold(kl_done, |k, c| k + c.sums.1);
            done = end;
            let kl_floor = floors[done..].iter().fold(kl_done, |k, x| k + x);
            if done < self.chunks.len() && kl_floor / n > max_kl {
                return None;
            }
        }
        Some(self.mean_sums())
    }

    /// The surrogate loss at theta_old (from the activations kept there; the same value
    /// `loss_kl(theta_old)` gives, without a forward pass).
    pub(crate) fn loss_old(&mut self) -> f64 {
        let (old_rho, old_std) = (&self.old_rho, &self.old_std);
        let last = self.net.n_layers() - 1;
        self.chunks.par_iter_mut().for_each(|c| {
            let mu = &c.acts[last];
            c.sums = loss_kl_sums(c, mu, mu, old_rho, old_std, old_rho, old_std);
        });
        self.mean_sums().0
    }

    /// (-sum of the chunks' first sums, sum of their second sums), both over N.
    fn mean_sums(&self) -> (f64, f64) {
        let (mut l, mut k) = (0.0, 0.0);
        for c in &self.chunks {
            l += c.sums.0;
            k += c.sums.1;
        }
        let n = self.n as f64;
        (-l / n, k / n)
    }

    /// `out[..log_std_offset()]` = the chunks' parts of J^T u, summed in chunk order.
    fn sum_network_grads(&self, out: &mut [f64]) {
        let off = self.net.log_std_offset();
        out[..off].fill(0.0);
        for c in &self.chunks {
            for (o, x) in out[..off].iter_mut().zip(&c.grad[..off]) {
                *o += f64::from(*x);
            }
        }
    }

    /// Multiply-adds of one pass over the batch.
    fn pass(&self) -> u64 {
        self.net.macs_per_row() as u64 * self.n as u64
    }

    /// The gradient of the surrogate loss at theta_old into `grad`; returns the loss there.
    pub fn loss_grad(&mut self, grad: &mut [f64]) -> f64 {
        let (net, old_std) = (&self.net, &self.old_std);
        let off = net.log_std_offset();
        let inv_n = 1.0 / self.n as f64;
        self.chunks.par_iter_mut().for_each(|c| gradient_chunk(net, old_std, inv_n, c));
        self.sum_network_grads(grad);
        self.macs.gradient += self.pass();
        grad[off..].fill(0.0);
        let mut adv_sum = 0.0;
        for c in &self.chunks {
            for (g, x) in grad[off..].iter_mut().zip(&c.rho_grad) {
                *g += x;
            }
            adv_sum += c.sums.0;
        }
        for (g, &live) in grad[off..].iter_mut().zip(&self.live) {
            if !live {
                *g = 0.0;
            }
        }
        -adv_sum * inv_n
    }

    /// `out = (F + damping I) v` with F the Fisher matrix (the mean KL's Hessian) at
    /// theta_old.
    pub fn fvp(&mut self, v: &[f64], damping: f64, out: &mut [f64]) {
        let net = &self.net;
        let off = net.log_std_offset();
        let inv_n = 1.0 / self.n as f64;
        let scale: Vec<f32> = self.old_std.iter().map(|s| (inv_n / (s * s)) as f32).collect();
        let v32 = narrow(&v[..off]);
        self.chunks.par_iter_mut().for_each(|c| fvp_chunk(net, &v32, &scale, c));
        self.sum_network_grads(out);
        self.macs.fisher += 2 * self.pass();
        for ((o, vi), &live) in out[off..].iter_mut().zip(&v[off..]).zip(&self.live) {
            *o = if live { 2.0 * vi } else { 0.0 };
        }
        for (o, vi) in out.iter_mut().zip(v) {
            *o += damping * vi;
        }
    }
}

wide_fn! {
    /// A chunk's state at theta_old: activations, log-likelihoods and sensitivities.
    fn prepare_chunk(net: &GaussianMlp, theta: &[f32], rho: &[f64], std: &[f64], c: &mut Chunk) {
        net.forward_rows(theta, &c.obs, c.m, &mut c.acts);
        let (ad, last) = (net.act_dim(), net.n_layers() - 1);
        let mu = c.acts[last].chunks_exact(ad);
        for ((lp, a), m) in c.old_logp.iter_mut().zip(c.actions.chunks_exact(ad)).zip(mu) {
            *lp = log_likelihood(a, m, rho, std);
        }
        c.delta = sensitivities(net, theta, c.m, &c.acts);
    }
}

wide_fn! {
    /// A chunk's part of the loss gradient: `c.u` = d loss / d mu, `c.rho_grad` the
    /// log-std part, `c.grad` = J^T u, and the chunk's advantage sum in `c.sums.0`.
    fn gradient_chunk(net: &GaussianMlp, old_std: &[f64], inv_n: f64, c: &mut Chunk) {
        let ad = net.act_dim();
        let last = net.n_layers() - 1;
        c.rho_grad.fill(0.0);
        let mut adv_sum = 0.0;
        let u = c.u.chunks_exact_mut(ad);
        let rows = c.actions.chunks_exact(ad);
        let mus = c.acts[last].chunks_exact(ad);
        for (s, ((u, a), mu)) in u.zip(rows).zip(mus).enumerate() {
            let adv = c.adv[s];
            adv_sum += adv;
            for i in 0..ad {
                let z = (f64::from(a[i]) - f64::from(mu[i])) / old_std[i];
                u[i] = (-adv * z / old_std[i] * inv_n) as f32;
                c.rho_grad[i] += -adv * (z * z - 1.0) * inv_n;
            }
        }
        c.sums = (adv_sum, 0.0);
        transpose_product(net, c);
    }
}

wide_fn! {
    /// A chunk's part of a Fisher-vector product: J v scaled by `scale` (1 / (N sigma^2)
    /// per action dim), then J^T of it into `c.grad`, while the chunk is in cache.
    fn fvp_chunk(net: &GaussianMlp, v: &[f32], scale: &[f32], c: &mut Chunk) {
        jacobian_product(net, v, c);
        for u in c.u.chunks_exact_mut(scale.len()) {
            for (ui, si) in u.iter_mut().zip(scale) {
                *ui *= si;
            }
        }
        transpose_product(net, c);
    }
}

/// A chunk's sum of ratio x advantage and of KL(old || new) for the means `new_mu`.
fn loss_kl_sums(
    c: &Chunk,
    new_mu: &[f32],
    old_mu: &[f32],
    rho: &[f64],
    std: &[f64],
    old_rho: &[f64],
    old_std: &[f64],
) -> (f64, f64) {
    let ad = rho.len();
    let (mut ls, mut ks) = (0.0, 0.0);
    let rows = c.actions.chunks_exact(ad);
    for (s, ((a, mn), mo)) in
        rows.zip(new_mu.chunks_exact(ad)).zip(old_mu.chunks_exact(ad)).enumerate()
    {
        let lp = log_likelihood(a, mn, rho, std);
        ls += (lp - c.old_logp[s]).exp() * c.adv[s];
        ks += kl_diag(mo, old_rho, old_std, mn, rho, std);
    }
    (ls, ks)
}

/// `delta[i][l]` = d mu_i / d z_l at the point whose activations are `acts`, for the `m`
/// rows: the output layer's is (1 - mu_i^2) e_i, and
/// delta_(l-1) = (delta_l W_l^T) . f'(H_(l-1)), f' the hidden activation's derivative
/// (1 - H^2 for tanh).
#[inline(always)]
fn sensitivities(net: &GaussianMlp, p: &[f32], m: usize, acts: &[Vec<f32>]) -> Vec<Vec<Vec<f32>>> {
    let layers = net.n_layers();
    let last = layers - 1;
    let ad = net.act_dim();
    let mu = &acts[last];
    let f = net.hidden_activation();
    (0..ad)
        .map(|i| {
            let mut d: Vec<Vec<f32>> =
                (0..layers).map(|l| vec![0.0; m * net.layer_dims(l).1]).collect();
            for (row, mrow) in d[last].chunks_exact_mut(ad).zip(mu.chunks_exact(ad)) {
                row[i] = 1.0 - mrow[i] * mrow[i];
            }
            if layers >= 2 {
                // Layer last-1's sensitivity: the output's, through column i of W_last.
                let (nin, _) = net.layer_dims(last);
                let w = net.weights(p, last);
                let (lo, hi) = d.split_at_mut(last);
                let below = &mut lo[last - 1];
                for ((drow, top), hrow) in below
                    .chunks_exact_mut(nin)
                    .zip(hi[0].chunks_exact(ad))
                    .zip(acts[last - 1].chunks_exact(nin))
                {
                    for j in 0..nin {
                        drow[j] = top[i] * w[j * ad + i] * f.derivative_at(hrow[j]);
                    }
                }
            }
            for l in (1..last).rev() {
                let (nin, nout) = net.layer_dims(l);
                let (lo, hi) = d.split_at_mut(l);
                let a = Strided::row_major(&hi[0], m, nout);
                let wt = Strided::row_major_t(net.weights(p, l), nin, nout);
                gemm_into(a, wt, 0.0, &mut lo[l - 1]);
                for (dv, hv) in lo[l - 1].iter_mut().zip(&acts[l - 1]) {
                    *dv *= f.derivative_at(*hv);
                }
            }
            d
        })
        .collect()
}

/// `c.u` = J v (`m x act_dim`) for the network block `v` of a direction.
#[inline(always)]
fn jacobian_product(net: &GaussianMlp, v: &[f32], c: &mut Chunk) {
    let ad = net.act_dim();
    for l in 0..net.n_layers() {
        let (nin, _) = net.layer_dims(l);
        let input: &[f32] = if l == 0 { &c.obs } else { &c.acts[l - 1] };
        dense_batch(&input[..c.m * nin], c.m, net.weights(v, l), net.bias(v, l), &mut c.work[l]);
    }
    for (n, u) in c.u.chunks_exact_mut(ad).enumerate() {
        for (i, ui) in u.iter_mut().enumerate() {
            let mut s = 0.0f32;
            for (l, p) in c.work.iter().enumerate() {
                let nout = net.layer_dims(l).1;
                let (p, d) =
                    (&p[n * nout..(n + 1) * nout], &c.delta[i][l][n * nout..(n + 1) * nout]);
                for (a, b) in p.iter().zip(d) {
                    s += a * b;
                }
            }
            *ui = s;
        }
    }
}

/// `c.grad` = J^T u for the chunk's `c.u`: M_l = sum_i u_i delta_l^(i), then the W_l block
/// H_(l-1)^T M_l and the b_l block the column sums of M_l.
#[inline(always)]
fn transpose_product(net: &GaussianMlp, c: &mut Chunk) {
    let ad = net.act_dim();
    let m = c.m;
    for l in 0..net.n_layers() {
        let (nin, nout) = net.layer_dims(l);
        let (w_off, b_off) = net.layer_offsets(l);
        let mm = &mut c.work[l];
        mm.fill(0.0);
        for i in 0..ad {
            let d = &c.delta[i][l];
            for ((mrow, drow), u) in
                mm.chunks_exact_mut(nout).zip(d.chunks_exact(nout)).zip(c.u.chunks_exact(ad))
            {
                let ui = u[i];
                for (x, y) in mrow.iter_mut().zip(drow) {
                    *x += ui * y;
                }
            }
        }
        let input: &[f32] = if l == 0 { &c.obs } else { &c.acts[l - 1] };
        let ht = Strided::row_major_t(&input[..m * nin], m, nin);
        let mmat = Strided::row_major(mm, m, nout);
        gemm_into(ht, mmat, 0.0, &mut c.grad[w_off..w_off + nin * nout]);
        let gb = &mut c.grad[b_off..b_off + nout];
        gb.fill(0.0);
        for row in mm.chunks_exact(nout) {
            for (g, x) in gb.iter_mut().zip(row) {
                *g += x;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_likelihood_is_the_gaussian_log_density() {
        let (a, mu, sd) = ([0.3f32, -1.2], [0.1f32, 0.4], [0.5f64, 2.0f64]);
        let rho = [sd[0].ln(), sd[1].ln()];
        let density: f64 = (0..2)
            .map(|i| {
                let z = (f64::from(a[i]) - f64::from(mu[i])) / sd[i];
                (-0.5 * z * z).exp() / (sd[i] * (2.0 * std::f64::consts::PI).sqrt())
            })
            .product();
        assert!((log_likelihood(&a, &mu, &rho, &sd) - density.ln()).abs() < 1e-12);
    }

    #[test]
    fn kl_matches_the_closed_form() {
        // KL(N(m0, s0^2) || N(m1, s1^2)) = ln(s1/s0) + (s0^2 + (m0 - m1)^2) / (2 s1^2) - 1/2.
        let (m0, s0, m1, s1) = (0.25f32, 0.7f64, -0.5f32, 1.3f64);
        let (m0d, m1d) = (f64::from(m0), f64::from(m1));
        let exact = (s1 / s0).ln() + (s0 * s0 + (m0d - m1d) * (m0d - m1d)) / (2.0 * s1 * s1) - 0.5;
        let k = kl_diag(&[m0], &[s0.ln()], &[s0], &[m1], &[s1.ln()], &[s1]);
        assert!((k - exact).abs() < 1e-8, "{k} vs {exact}");
        assert_eq!(kl_diag(&[m0], &[s0.ln()], &[s0], &[m0], &[s0.ln()], &[s0]), 0.0);
    }

    /// A batch of `n` rows for `net` at `theta`: observations in [-2, 2], actions from
    /// the Gaussian, advantages favouring the first dim's noise.
    fn relu_batch(net: &GaussianMlp, theta: &[f64], n: usize) -> (Vec<f32>, Vec<f32>, Vec<f64>) {
        use rand::{RngExt, SeedableRng};
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (od, ad) = (net.obs_dim(), net.act_dim());
        let obs: Vec<f32> = (0..n * od).map(|_| rng.random_range(-2.0f32..2.0)).collect();
        let mut acts = vec![Vec::new(); net.n_layers()];
        net.forward_rows(&narrow(theta), &obs, n, &mut acts);
        let (mut actions, mut adv) = (Vec::new(), Vec::new());
        for mu in acts[net.n_layers() - 1].chunks_exact(ad) {
            let e: Vec<f64> = (0..ad).map(|_| StandardNormal.sample(&mut rng)).collect();
            actions.extend(mu.iter().zip(&e).map(|(m, e)| (f64::from(*m) + e) as f32));
            adv.push(e[0] + 0.3 * rng.random_range(-1.0..1.0));
        }
        (obs, actions, adv)
    }

    /// Which ReLU units are on, over every row and hidden layer.
    fn relu_pattern(net: &GaussianMlp, theta: &[f64], obs: &[f32], n: usize) -> Vec<bool> {
        let mut acts = vec![Vec::new(); net.n_layers()];
        net.forward_rows(&narrow(theta), obs, n, &mut acts);
        acts[..net.n_layers() - 1].iter().flatten().map(|&a| a > 0.0).collect()
    }

    /// MCTSPO's gradient rollout differentiates a mean network of ReLU hidden layers
    /// (docs/algorithms.md §2.9). A central difference across a ReLU kink is not the
    /// derivative, so probes whose nudge switches a unit are skipped (and counted).
    #[test]
    fn relu_gradient_matches_central_differences_where_no_unit_switches() {
        use crate::policy::Activation;
        let net = GaussianMlp::new(3, &[16, 8], 2).with_hidden_activation(Activation::Relu);
        let mut theta: Vec<f64> = net.init(11).iter().map(|&v| f64::from(v)).collect();
        for (i, t) in theta.iter_mut().enumerate().take(net.log_std_offset()) {
            *t += 0.01 * ((i % 7) as f64 - 3.0);
            *t = f64::from(*t as f32);
        }
        let n = 60;
        let (obs, actions, adv) = relu_batch(&net, &theta, n);
        let mut batch = SurrogateBatch::new(&net, &theta, &obs, &actions, &adv);
        let mut g = vec![0.0; net.n_params()];
        batch.loss_grad(&mut g);
        let base = relu_pattern(&net, &theta, &obs, n);
        let h = 1e-3;
        let (mut checked, mut skipped) = (0, 0);
        for i in (0..net.n_params()).step_by(3) {
            let (mut tp, mut tm) = (theta.clone(), theta.clone());
            tp[i] = f64::from((theta[i] + h) as f32);
            tm[i] = f64::from((theta[i] - h) as f32);
            if relu_pattern(&net, &tp, &obs, n) != base || relu_pattern(&net, &tm, &obs, n) != base
            {
                skipped += 1;
                continue;
            }
            let fd = (batch.loss_kl(&tp).0 - batch.loss_kl(&tm).0) / (tp[i] - tm[i]);
            assert!(
                (fd - g[i]).abs() < 2e-6 + 2e-3 * fd.abs(),
                "param {i}: analytic {} vs finite difference {fd}",
                g[i]
            );
            checked += 1;
        }
        assert!(checked > 5 * skipped.max(1), "checked {checked}, skipped {skipped}");
        // The gradient is not trivially zero.
        assert!(g.iter().any(|&x| x != 0.0));
    }
}
