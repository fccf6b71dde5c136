//! One TRPO update (rllab's `ConjugateGradientOptimizer`):
//! g = grad L at theta_old; x = CG(F + 1e-5 I, g) in `cg_iters` iterations;
//! beta = sqrt(2 delta / (x^T (F + 1e-5 I) x + 1e-8)) (1 if NaN); then theta_old - 0.8^j
//! beta x for j = 0..14, accepting the first candidate whose loss is below the loss at
//! theta_old and whose mean KL is <= delta, else keeping theta_old.
//!
//! Candidates are rounded to f32 (the policy's canonical parameters) before they are
//! evaluated, so the accepted policy is exactly the one whose loss and KL were checked.
//!
//! A non-finite loss, KL or candidate is rejected as rllab's line search rejects a NaN
//! loss or constraint ("Line search condition violated"), so the policy stays finite. A
//! batch whose loss or gradient at theta_old is already non-finite (a sampled action
//! beyond f32, say, once the log-std has drifted near 88) can accept no candidate: it is
//! rejected before CG, with the same outcome as searching, and flagged `non_finite`.

use std::time::Instant;

use super::conjugate_gradient::{RESIDUAL_TOL, conjugate_gradient, dot};
use super::surrogate::{PassMacs, SurrogateBatch};

/// rllab's `reg_coeff` (damping of the Fisher matrix).
pub const DAMPING: f64 = 1e-5;
pub(crate) const BACKTRACK_RATIO: f64 = 0.8;
pub(crate) const MAX_BACKTRACKS: usize = 15;

/// What one update did.
#[derive(Clone, Debug, PartialEq)]
pub struct StepOutcome {
    /// The surrogate loss at the old parameters.
    pub loss_before: f64,
    /// The loss of the kept parameters (the accepted candidate's, else `loss_before`).
    pub loss_after: f64,
    /// Mean KL(old || kept): the accepted candidate's, else 0.
    pub kl: f64,
    /// Whether a candidate passed the line search.
    pub accepted: bool,
    /// Candidates tried (1 = the full step was accepted).
    pub tries: usize,
    /// beta = sqrt(2 delta / x^T A x).
    pub step_size: f64,
    pub(crate) cg_products: usize,
    /// Seconds in the gradient, CG and step size.
    pub(crate) cg_s: f64,
    /// Seconds in the line search (the loss at theta_old included).
    pub(crate) linesearch_s: f64,
    /// Multiply-adds of the batch's matrix products (its construction included).
    pub(crate) policy_macs: u64,
    /// The same, by pass.
    pub(crate) pass_macs: PassMacs,
    /// Rejected because the batch's loss or gradient at theta_old is not finite.
    pub non_finite: bool,
}

/// Updates `theta` (the parameters that sampled `batch`) in place.
pub fn trpo_step(
    batch: &mut SurrogateBatch,
    theta: &mut [f32],
    max_kl: f64,
    cg_iters: usize,
) -> StepOutcome {
    let t0 = Instant::now();
    let n = theta.len();
    let theta_old: Vec<f64> = theta.iter().map(|&v| f64::from(v)).collect();
    debug_assert_eq!(theta_old.as_slice(), batch.theta_old());
    let mut g = vec![0.0; n];
    batch.loss_grad(&mut g);
    if !g.iter().all(|v| v.is_finite()) {
        return rejected_non_finite(batch, t0);
    }
    let mut x = vec![0.0; n];
    let cg_products =
        conjugate_gradient(|v, out| batch.fvp(v, DAMPING, out), &g, cg_iters, RESIDUAL_TOL, &mut x);
    let mut ax = vec![0.0; n];
    batch.fvp(&x, DAMPING, &mut ax);
    let mut step_size = (2.0 * max_kl / (dot(&x, &ax) + 1e-8)).sqrt();
    if step_size.is_nan() {
        step_size = 1.0;
    }
    let cg_s = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let loss_before = batch.loss_old();
    if !loss_before.is_finite() {
        return rejected_non_finite(batch, t0);
    }
    let mut cand32 = vec![0.0f32; n];
    let mut cand = vec![0.0f64; n];
    let mut outcome = StepOutcome {
        loss_before,
        loss_after: loss_before,
        kl: 0.0,
        accepted: false,
        tries: 0,
        step_size,
        cg_products,
        cg_s,
        linesearch_s: 0.0,
        policy_macs: 0,
        pass_macs: PassMacs::default(),
        non_finite: false,
    };
    for j in 0..MAX_BACKTRACKS {
        let ratio = BACKTRACK_RATIO.powi(j as i32) * step_size;
        for ((c32, c), (old, xi)) in
            cand32.iter_mut().zip(cand.iter_mut()).zip(theta_old.iter().zip(&x))
        {
            *c32 = (old - ratio * xi) as f32;
            *c = f64::from(*c32);
        }
        outcome.tries = j + 1;
        if !cand32.iter().all(|v| v.is_finite()) {
            continue;
        }
        // `None`: the candidate's mean KL is proved above max_kl from part of the batch.
        let Some((loss, kl)) = batch.loss_kl_within(&cand, max_kl) else { continue };
        if loss < loss_before && kl <= max_kl && loss.is_finite() {
            theta.copy_from_slice(&cand32);
            outcome.accepted = true;
            outcome.loss_after = loss;
            outcome.kl = kl;
            break;
        }
    }
    outcome.linesearch_s = t1.elapsed().as_secs_f64();
    outcome.policy_macs = batch.macs();
    outcome.pass_macs = batch.pass_macs();
    outcome
}

/// The outcome of a batch that can accept no step: theta is kept.
fn rejected_non_finite(batch: &SurrogateBatch, t0: Instant) -> StepOutcome {
    StepOutcome {
        loss_before: f64::NAN,
        loss_after: f64::NAN,
        kl: 0.0,
        accepted: false,
        tries: 0,
        step_size: f64::NAN,
        cg_products: 0,
        cg_s: t0.elapsed().as_secs_f64(),
        linesearch_s: 0.0,
        policy_macs: batch.macs(),
        pass_macs: batch.pass_macs(),
        non_finite: true,
    }
}
