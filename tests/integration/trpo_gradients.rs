//! TRPO's maths against independent facts: the surrogate gradient and the Fisher-vector
//! product against finite differences of the loss and the mean KL, conjugate gradient
//! against a direct solve, and the KL bound after an accepted step.

use mctspo::algos::trpo::conjugate_gradient::{RESIDUAL_TOL, conjugate_gradient, dot};
use mctspo::algos::trpo::surrogate::{CHUNK_ROWS, SurrogateBatch};
use mctspo::algos::trpo::trpo_step::{DAMPING, trpo_step};
use mctspo::policy::gaussian_mlp::{GaussianMlp, MeanRows};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// A batch of `n` random observations with actions drawn from the policy at `theta` and
/// advantages that favour actions above the mean in the first dim.
fn batch_data(
    net: &GaussianMlp,
    theta: &[f64],
    n: usize,
    seed: u64,
) -> (Vec<f32>, Vec<f32>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (od, ad) = (net.obs_dim(), net.act_dim());
    let obs: Vec<f32> = (0..n * od).map(|_| rng.random_range(-2.0f32..2.0)).collect();
    let theta32: Vec<f32> = theta.iter().map(|&v| v as f32).collect();
    let mut means = MeanRows::new(net);
    let std: Vec<f64> = net.log_std(theta).iter().map(|r| r.exp()).collect();
    let mut actions = Vec::with_capacity(n * ad);
    let mut adv = Vec::with_capacity(n);
    for t in 0..n {
        let mu = means.compute(&theta32, &obs[t * od..(t + 1) * od], 1).to_vec();
        let mut first = 0.0;
        for (i, m) in mu.iter().enumerate() {
            let e: f64 = StandardNormal.sample(&mut rng);
            actions.push((f64::from(*m) + std[i] * e) as f32);
            if i == 0 {
                first = e;
            }
        }
        adv.push(first + 0.3 * rng.random_range(-1.0..1.0));
    }
    (obs, actions, adv)
}

fn theta_with_log_std(net: &GaussianMlp, seed: u32, log_std: &[f64]) -> Vec<f64> {
    let mut p: Vec<f64> = net.init(seed).iter().map(|&v| f64::from(v)).collect();
    // Non-zero biases, so their gradients are tested at a generic point.
    for l in 0..net.n_layers() {
        let (_, b) = net.layer_offsets(l);
        let (_, nout) = net.layer_dims(l);
        for j in 0..nout {
            p[b + j] = 0.05 * ((j * 7 + l) % 5) as f64 - 0.1;
        }
    }
    let off = net.log_std_offset();
    p[off..].copy_from_slice(log_std);
    // The policy runs at f32: keep the point exactly representable.
    p.iter().map(|&v| f64::from(v as f32)).collect()
}

/// `theta` with coordinate `i` moved by about `h`, exactly representable in f32 (the
/// precision the policy runs at); returns the point and the move actually made.
fn nudged(theta: &[f64], i: usize, h: f64) -> (Vec<f64>, f64) {
    let mut t = theta.to_vec();
    t[i] = f64::from((theta[i] + h) as f32);
    let moved = t[i] - theta[i];
    (t, moved)
}

/// Coordinates to probe: a few in every W and b of every layer, and every log-std.
fn probe_indices(net: &GaussianMlp) -> Vec<usize> {
    let mut idx = Vec::new();
    for l in 0..net.n_layers() {
        let (nin, nout) = net.layer_dims(l);
        let (w, b) = net.layer_offsets(l);
        for k in [0, nin * nout / 3, nin * nout - 1] {
            idx.push(w + k);
        }
        for k in [0, nout - 1] {
            idx.push(b + k);
        }
    }
    idx.extend(net.log_std_offset()..net.n_params());
    idx
}

#[test]
fn surrogate_gradient_matches_central_differences() {
    let net = GaussianMlp::trpo(3, 2);
    let theta = theta_with_log_std(&net, 11, &[-0.3, 0.2]);
    // More steps than one chunk, so the chunked sums are exercised.
    let n = 2 * CHUNK_ROWS + 37;
    let (obs, actions, adv) = batch_data(&net, &theta, n, 5);
    let mut batch = SurrogateBatch::new(&net, &theta, &obs, &actions, &adv);
    let mut g = vec![0.0; net.n_params()];
    let loss = batch.loss_grad(&mut g);
    let (loss0, kl0) = batch.loss_kl(&theta);
    assert!((loss - loss0).abs() < 1e-12, "loss at theta_old: {loss} vs {loss0}");
    assert!(kl0.abs() < 1e-12, "KL(old || old) = {kl0}");
    // f32 products: a step large enough that rounding noise in the loss (about 1e-8)
    // stays well below the difference, small enough that the curvature term is too.
    let h = 1e-3;
    let mut worst = 0.0f64;
    for i in probe_indices(&net) {
        let (tp, up) = nudged(&theta, i, h);
        let (tm, down) = nudged(&theta, i, -h);
        let fd = (batch.loss_kl(&tp).0 - batch.loss_kl(&tm).0) / (up - down);
        let tol = 2e-6 + 2e-3 * fd.abs();
        worst = worst.max((fd - g[i]).abs() / (2e-6 + 2e-3 * fd.abs()));
        assert!((fd - g[i]).abs() < tol, "param {i}: analytic {} vs finite difference {fd}", g[i]);
    }
    println!("worst error / tolerance {worst}");
    // The gradient is not trivially zero.
    assert!(dot(&g, &g) > 1e-6);
}

#[test]
fn fisher_vector_product_matches_the_kl_curvature() {
    // KL(theta_old || theta_old + e w) = (e^2 / 2) w^T H w + O(e^3) with H the Fisher
    // matrix at theta_old; by polarisation u^T H v = (q(u + v) - q(u - v)) / 4 with q the
    // symmetrised second difference of the KL.
    let net = GaussianMlp::trpo(3, 2);
    let theta = theta_with_log_std(&net, 3, &[0.4, -0.5]);
    let n = CHUNK_ROWS + 100;
    let (obs, actions, adv) = batch_data(&net, &theta, n, 9);
    let mut batch = SurrogateBatch::new(&net, &theta, &obs, &actions, &adv);
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let np = net.n_params();
    // f32 means: the KL of a move e w is about e^2 and its rounding noise about 1e-7 e, so
    // e is larger than an f64 test would take (the third-order term is then ~1e-4).
    let e = 3e-4;
    let q = |batch: &mut SurrogateBatch, w: &[f64]| {
        let plus: Vec<f64> = theta.iter().zip(w).map(|(t, d)| t + e * d).collect();
        let minus: Vec<f64> = theta.iter().zip(w).map(|(t, d)| t - e * d).collect();
        (batch.loss_kl(&plus).1 + batch.loss_kl(&minus).1) / (e * e)
    };
    for trial in 0..4 {
        let u: Vec<f64> = (0..np).map(|_| StandardNormal.sample(&mut rng)).collect();
        let v: Vec<f64> = (0..np).map(|_| StandardNormal.sample(&mut rng)).collect();
        let mut fv = vec![0.0; np];
        batch.fvp(&v, 0.0, &mut fv);
        let analytic = dot(&u, &fv);
        let sum: Vec<f64> = u.iter().zip(&v).map(|(a, b)| a + b).collect();
        let diff: Vec<f64> = u.iter().zip(&v).map(|(a, b)| a - b).collect();
        let fd = (q(&mut batch, &sum) - q(&mut batch, &diff)) / 4.0;
        assert!(
            (analytic - fd).abs() < 5e-4 * (1.0 + fd.abs()),
            "trial {trial}: u^T F v = {analytic}, finite differences {fd}"
        );
        // Damping adds damping * v.
        let mut fvd = vec![0.0; np];
        batch.fvp(&v, DAMPING, &mut fvd);
        for k in [0, np / 2, np - 1] {
            assert!((fvd[k] - fv[k] - DAMPING * v[k]).abs() < 1e-12);
        }
    }
    // The log-std block is 2 I (docs/algorithms.md §5.5).
    let mut e_rho = vec![0.0; np];
    e_rho[net.log_std_offset() + 1] = 1.0;
    let mut out = vec![0.0; np];
    batch.fvp(&e_rho, 0.0, &mut out);
    assert_eq!(out[net.log_std_offset() + 1], 2.0);
    assert!(out[..net.log_std_offset()].iter().all(|&x| x == 0.0));
}

#[test]
fn fisher_vector_product_is_symmetric_positive_semidefinite() {
    let net = GaussianMlp::new(2, &[5, 4], 1);
    let theta = theta_with_log_std(&net, 1, &[0.1]);
    let (obs, actions, adv) = batch_data(&net, &theta, 40, 2);
    let mut batch = SurrogateBatch::new(&net, &theta, &obs, &actions, &adv);
    let np = net.n_params();
    // The dense matrix, one column per unit vector.
    let mut f = DMatrix::<f64>::zeros(np, np);
    let mut col = vec![0.0; np];
    for j in 0..np {
        let mut ej = vec![0.0; np];
        ej[j] = 1.0;
        batch.fvp(&ej, 0.0, &mut col);
        f.column_mut(j).copy_from_slice(&col);
    }
    // f32 products: symmetric and positive semidefinite to f32 rounding.
    let scale = f.abs().max();
    let asym = (&f - f.transpose()).abs().max();
    assert!(asym < 1e-6 * (1.0 + scale), "asymmetry {asym}");
    let eig = f.symmetric_eigen().eigenvalues;
    assert!(eig.min() > -1e-6 * scale, "smallest eigenvalue {}", eig.min());
}

#[test]
fn conjugate_gradient_matches_a_direct_solve() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let n = 12;
    let b_mat = DMatrix::<f64>::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
    let a = b_mat.transpose() * &b_mat + DMatrix::<f64>::identity(n, n) * 0.5;
    let rhs = DVector::<f64>::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
    let direct = a.clone().cholesky().unwrap().solve(&rhs);
    let mut x = vec![0.0; n];
    let products = conjugate_gradient(
        |v, out| {
            let y = &a * DVector::from_column_slice(v);
            out.copy_from_slice(y.as_slice());
        },
        rhs.as_slice(),
        50,
        1e-20,
        &mut x,
    );
    assert!(products <= 50);
    for i in 0..n {
        assert!((x[i] - direct[i]).abs() < 1e-8 * (1.0 + direct[i].abs()), "x[{i}]");
    }
    // Fewer iterations than the dimension: only an approximation, but the residual falls.
    let mut x3 = vec![0.0; n];
    conjugate_gradient(
        |v, out| out.copy_from_slice((&a * DVector::from_column_slice(v)).as_slice()),
        rhs.as_slice(),
        3,
        RESIDUAL_TOL,
        &mut x3,
    );
    let r3 = &rhs - &a * DVector::from_column_slice(&x3);
    assert!(r3.norm() < rhs.norm());
    // A zero right-hand side gives x = 0 without taking a product.
    let mut z = vec![1.0; n];
    let k =
        conjugate_gradient(|_, _| panic!("no product needed"), &vec![0.0; n], 10, 1e-10, &mut z);
    assert_eq!(k, 0);
    assert!(z.iter().all(|&v| v == 0.0));
}

#[test]
fn an_accepted_step_keeps_the_kl_within_the_bound_and_lowers_the_loss() {
    let net = GaussianMlp::trpo(4, 2);
    for (seed, max_kl) in [(1u32, 0.1), (2, 0.01), (3, 1.0)] {
        let theta32 = net.init(seed);
        let theta: Vec<f64> = theta32.iter().map(|&v| f64::from(v)).collect();
        let (obs, actions, adv) = batch_data(&net, &theta, 600, u64::from(seed));
        let mut batch = SurrogateBatch::new(&net, &theta, &obs, &actions, &adv);
        let mut new32 = theta32.clone();
        let out = trpo_step(&mut batch, &mut new32, max_kl, 10);
        assert!(out.accepted, "max_kl {max_kl}: {out:?}");
        assert_ne!(new32, theta32);
        // Recompute loss and KL of the kept (f32) parameters independently.
        let new: Vec<f64> = new32.iter().map(|&v| f64::from(v)).collect();
        let mut fresh = SurrogateBatch::new(&net, &theta, &obs, &actions, &adv);
        let (loss, kl) = fresh.loss_kl(&new);
        assert_eq!((loss, kl), (out.loss_after, out.kl));
        assert!(kl <= max_kl, "KL {kl} > {max_kl}");
        assert!(kl > 0.0);
        assert!(loss < out.loss_before);
    }
}

#[test]
fn a_step_that_cannot_improve_keeps_the_old_parameters() {
    // Zero advantages: the surrogate is flat, no candidate lowers it.
    let net = GaussianMlp::trpo(2, 1);
    let theta32 = net.init(9);
    let theta: Vec<f64> = theta32.iter().map(|&v| f64::from(v)).collect();
    let (obs, actions, _) = batch_data(&net, &theta, 100, 3);
    let adv = vec![0.0; 100];
    let mut batch = SurrogateBatch::new(&net, &theta, &obs, &actions, &adv);
    let mut new32 = theta32.clone();
    let out = trpo_step(&mut batch, &mut new32, 0.1, 10);
    assert!(!out.accepted);
    assert_eq!(new32, theta32);
    assert_eq!(out.kl, 0.0);
}

#[test]
fn the_line_search_rejects_early_only_what_the_whole_batch_rejects() {
    // Candidates along a random direction (log-std included, so the std changes too), from
    // tiny to huge steps, against several KL bounds, in pools of 1 and 2 threads (waves of
    // 1 and 2 chunks): a `None` must be a candidate whose whole-batch mean KL exceeds the
    // bound, and a `Some` must be loss_kl's value to the bit.
    let net = GaussianMlp::trpo(3, 2);
    let theta = theta_with_log_std(&net, 4, &[-0.5, 0.1]);
    let n = 4 * CHUNK_ROWS + 19;
    let (obs, actions, adv) = batch_data(&net, &theta, n, 8);
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let dir: Vec<f64> = (0..net.n_params()).map(|_| StandardNormal.sample(&mut rng)).collect();
    let (mut early, mut whole) = (0, 0);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut batch = SurrogateBatch::new(&net, &theta, &obs, &actions, &adv);
            for j in 0..24 {
                let step = 0.8f64.powi(j) * 0.5;
                let cand: Vec<f64> =
                    theta.iter().zip(&dir).map(|(t, d)| f64::from((t - step * d) as f32)).collect();
                let exact = batch.loss_kl(&cand);
                for max_kl in [1e-4, 0.01, 0.1, 1.0] {
                    match batch.loss_kl_within(&cand, max_kl) {
                        None => {
                            assert!(exact.1 > max_kl, "step {step}: rejected at KL {}", exact.1);
                            early += 1;
                        }
                        Some(v) => {
                            assert_eq!(v.0.to_bits(), exact.0.to_bits(), "step {step}");
                            assert_eq!(v.1.to_bits(), exact.1.to_bits(), "step {step}");
                            whole += 1;
                        }
                    }
                }
            }
        });
    }
    assert!(early > 10 && whole > 10, "both paths taken: {early} early, {whole} whole");
}
