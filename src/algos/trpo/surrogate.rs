//! TRPO's objective on one batch (algorithms.md §3.4-3.5): the surrogate loss
//! L(theta) = -(1/N) sum_n exp(log pi_theta(a_n|s_n) - log pi_old(a_n|s_n)) A_n, its
//! gradient at theta_old, the mean KL(old || new), and the analytic Fisher-vector product
//! F v = [(1/N) sum_n J_n^T (sigma^-2 . J_n v_net); 2 v_rho] + damping v of the diagonal
//! Gaussian (exact Hessian of the mean KL at theta_old).
//!
//! The batch is cut into fixed chunks of [`CHUNK_ROWS`] steps in index order. Chunks are
//! processed in parallel (each into its own buffers) and their partial sums are added in
//! chunk order, so every result is independent of the thread count (design.md §2).
//! Activations at theta_old are computed once and reused by the gradient and every
//! Fisher-vector product.

use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::policy::gaussian_mlp::{GaussianMlp, effective_log_std, log_std_is_live};

/// Steps per chunk (fixed, so sums never depend on the thread count).
pub const CHUNK_ROWS: usize = 256;

/// rllab's 1e-8 in the KL's denominator 2 sigma_new^2 + 1e-8.
pub const KL_EPS: f64 = 1e-8;

const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// The log-likelihood of `a` under N(mu, diag(std^2)) with `rho` = ln std.
pub fn log_likelihood(a: &[f64], mu: &[f64], rho: &[f64], std: &[f64]) -> f64 {
    let mut s = 0.0;
    for i in 0..a.len() {
        let z = (a[i] - mu[i]) / std[i];
        s += -rho[i] - 0.5 * z * z;
    }
    s - a.len() as f64 * HALF_LN_2PI
}

/// rllab's KL(old || new) of two diagonal Gaussians, summed over action dims.
pub fn kl_diag(
    mu_old: &[f64],
    rho_old: &[f64],
    std_old: &[f64],
    mu_new: &[f64],
    rho_new: &[f64],
    std_new: &[f64],
) -> f64 {
    let mut k = 0.0;
    for i in 0..mu_old.len() {
        let d = mu_old[i] - mu_new[i];
        let (so, sn) = (std_old[i], std_new[i]);
        k += (d * d + so * so - sn * sn) / (2.0 * sn * sn + KL_EPS) + rho_new[i] - rho_old[i];
    }
    k
}

/// The effective log-std and the std of parameters `theta`.
fn log_std_parts(net: &GaussianMlp, theta: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let rho: Vec<f64> = net.log_std(theta).iter().map(|&r| effective_log_std(r)).collect();
    let std = rho.iter().map(|r| r.exp()).collect();
    (rho, std)
}

struct Chunk {
    /// `obs_dim x m`, one column per step.
    obs: DMatrix<f64>,
    /// `act_dim x m`.
    actions: DMatrix<f64>,
    adv: Vec<f64>,
    old_logp: Vec<f64>,
    /// Activations at theta_old.
    acts: Vec<DMatrix<f64>>,
    /// Every layer's input at theta_old, transposed (for the reverse pass).
    inputs_t: Vec<DMatrix<f64>>,
    /// Tangents, deltas or a candidate's activations.
    work: Vec<DMatrix<f64>>,
    /// This chunk's part of a gradient or Fisher-vector product.
    grad: Vec<f64>,
    sums: (f64, f64),
}

/// One batch of (observation, action, advantage) with the policy that sampled it.
pub struct SurrogateBatch {
    net: GaussianMlp,
    theta_old: Vec<f64>,
    /// theta_old's weights transposed (for the reverse pass).
    wt: Vec<DMatrix<f64>>,
    old_rho: Vec<f64>,
    old_std: Vec<f64>,
    live: Vec<bool>,
    chunks: Vec<Chunk>,
    n: usize,
}

impl SurrogateBatch {
    /// `obs` (N x obs_dim) and `actions` (N x act_dim) are row-major, one row per step, as
    /// [`crate::rollout::Episode`] stores them; `adv` has N entries; `theta_old` are the
    /// parameters that sampled the actions.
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
        let (old_rho, old_std) = log_std_parts(net, theta_old);
        let live = net.log_std(theta_old).iter().map(|&r| log_std_is_live(r)).collect();
        let widen = |s: &[f32]| s.iter().map(|&v| f64::from(v)).collect::<Vec<f64>>();
        let mut chunks: Vec<Chunk> = (0..n)
            .step_by(CHUNK_ROWS)
            .map(|start| {
                let end = (start + CHUNK_ROWS).min(n);
                let m = end - start;
                Chunk {
                    obs: DMatrix::from_vec(od, m, widen(&obs[start * od..end * od])),
                    actions: DMatrix::from_vec(ad, m, widen(&actions[start * ad..end * ad])),
                    adv: adv[start..end].to_vec(),
                    old_logp: vec![0.0; m],
                    acts: net.batch_buffers(m),
                    inputs_t: Vec::new(),
                    work: net.batch_buffers(m),
                    grad: vec![0.0; net.n_params()],
                    sums: (0.0, 0.0),
                }
            })
            .collect();
        let last = net.n_layers() - 1;
        chunks.par_iter_mut().for_each(|c| {
            net.forward_batch(theta_old, &c.obs, &mut c.acts);
            c.inputs_t = net.transposed_inputs(&c.obs, &c.acts);
            let mu = c.acts[last].as_slice().chunks_exact(ad);
            for ((lp, a), m) in
                c.old_logp.iter_mut().zip(c.actions.as_slice().chunks_exact(ad)).zip(mu)
            {
                *lp = log_likelihood(a, m, &old_rho, &old_std);
            }
        });
        SurrogateBatch {
            net: net.clone(),
            theta_old: theta_old.to_vec(),
            wt: net.transposed_weights(theta_old),
            old_rho,
            old_std,
            live,
            chunks,
            n,
        }
    }

    /// Number of steps N.
    pub fn len(&self) -> usize {
        self.n
    }
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    pub fn net(&self) -> &GaussianMlp {
        &self.net
    }
    pub fn theta_old(&self) -> &[f64] {
        &self.theta_old
    }

    /// The surrogate loss and the mean KL(old || new) at `theta`.
    pub fn loss_kl(&mut self, theta: &[f64]) -> (f64, f64) {
        let (rho, std) = log_std_parts(&self.net, theta);
        let (net, old_rho, old_std) = (&self.net, &self.old_rho, &self.old_std);
        let ad = net.act_dim();
        let last = net.n_layers() - 1;
        self.chunks.par_iter_mut().for_each(|c| {
            net.forward_batch(theta, &c.obs, &mut c.work);
            let (mut ls, mut ks) = (0.0, 0.0);
            let rows = c.actions.as_slice().chunks_exact(ad);
            let new_mu = c.work[last].as_slice().chunks_exact(ad);
            let old_mu = c.acts[last].as_slice().chunks_exact(ad);
            for (s, ((a, mn), mo)) in rows.zip(new_mu).zip(old_mu).enumerate() {
                let lp = log_likelihood(a, mn, &rho, &std);
                ls += (lp - c.old_logp[s]).exp() * c.adv[s];
                ks += kl_diag(mo, old_rho, old_std, mn, &rho, &std);
            }
            c.sums = (ls, ks);
        });
        let (mut l, mut k) = (0.0, 0.0);
        for c in &self.chunks {
            l += c.sums.0;
            k += c.sums.1;
        }
        let n = self.n as f64;
        (-l / n, k / n)
    }

    /// The gradient of the surrogate loss at theta_old into `grad`; returns the loss there.
    pub fn loss_grad(&mut self, grad: &mut [f64]) -> f64 {
        let (net, wt, old_std) = (&self.net, &self.wt, &self.old_std);
        let (ad, off) = (net.act_dim(), net.log_std_offset());
        let last = net.n_layers() - 1;
        let inv_n = 1.0 / self.n as f64;
        self.chunks.par_iter_mut().for_each(|c| {
            let g_rho = &mut c.grad[off..];
            g_rho.fill(0.0);
            let mut adv_sum = 0.0;
            {
                let u = c.work[last].as_mut_slice().chunks_exact_mut(ad);
                let rows = c.actions.as_slice().chunks_exact(ad);
                let mus = c.acts[last].as_slice().chunks_exact(ad);
                for (s, ((u, a), mu)) in u.zip(rows).zip(mus).enumerate() {
                    let adv = c.adv[s];
                    adv_sum += adv;
                    for i in 0..ad {
                        let z = (a[i] - mu[i]) / old_std[i];
                        u[i] = -adv * z / old_std[i] * inv_n;
                        g_rho[i] += -adv * (z * z - 1.0) * inv_n;
                    }
                }
            }
            net.vjp_batch(wt, &c.inputs_t, &c.acts, &mut c.work, &mut c.grad);
            c.sums = (adv_sum, 0.0);
        });
        grad.fill(0.0);
        let mut adv_sum = 0.0;
        for c in &self.chunks {
            for (g, x) in grad.iter_mut().zip(&c.grad) {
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
        let (net, theta, wt, old_std) = (&self.net, &self.theta_old, &self.wt, &self.old_std);
        let (ad, off) = (net.act_dim(), net.log_std_offset());
        let last = net.n_layers() - 1;
        let inv_n = 1.0 / self.n as f64;
        let scale: Vec<f64> = old_std.iter().map(|s| inv_n / (s * s)).collect();
        self.chunks.par_iter_mut().for_each(|c| {
            net.jvp_batch(theta, v, &c.obs, &c.acts, &mut c.work);
            for u in c.work[last].as_mut_slice().chunks_exact_mut(ad) {
                for (ui, si) in u.iter_mut().zip(&scale) {
                    *ui *= si;
                }
            }
            net.vjp_batch(wt, &c.inputs_t, &c.acts, &mut c.work, &mut c.grad);
        });
        out[..off].fill(0.0);
        for c in &self.chunks {
            for (o, x) in out[..off].iter_mut().zip(&c.grad[..off]) {
                *o += x;
            }
        }
        for ((o, vi), &live) in out[off..].iter_mut().zip(&v[off..]).zip(&self.live) {
            *o = if live { 2.0 * vi } else { 0.0 };
        }
        for (o, vi) in out.iter_mut().zip(v) {
            *o += damping * vi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_likelihood_is_the_gaussian_log_density() {
        let (a, mu, sd) = ([0.3, -1.2], [0.1, 0.4], [0.5f64, 2.0f64]);
        let rho = [sd[0].ln(), sd[1].ln()];
        let density: f64 = (0..2)
            .map(|i| {
                let z = (a[i] - mu[i]) / sd[i];
                (-0.5 * z * z).exp() / (sd[i] * (2.0 * std::f64::consts::PI).sqrt())
            })
            .product();
        assert!((log_likelihood(&a, &mu, &rho, &sd) - density.ln()).abs() < 1e-12);
    }

    #[test]
    fn kl_matches_the_closed_form() {
        // KL(N(m0, s0^2) || N(m1, s1^2)) = ln(s1/s0) + (s0^2 + (m0 - m1)^2) / (2 s1^2) - 1/2.
        let (m0, s0, m1, s1) = (0.2f64, 0.7f64, -0.5f64, 1.3f64);
        let exact = (s1 / s0).ln() + (s0 * s0 + (m0 - m1) * (m0 - m1)) / (2.0 * s1 * s1) - 0.5;
        let k = kl_diag(&[m0], &[s0.ln()], &[s0], &[m1], &[s1.ln()], &[s1]);
        assert!((k - exact).abs() < 1e-8, "{k} vs {exact}");
        assert_eq!(kl_diag(&[m0], &[s0.ln()], &[s0], &[m0], &[s0.ln()], &[s0]), 0.0);
    }
}
