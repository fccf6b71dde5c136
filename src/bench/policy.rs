//! `mctspo bench --what policy`: the policy network's throughput on each task's network.
//!
//! Per task: the single-step forward (GFLOP/s), the batched forward over 100 rows (one
//! classic episode; GFLOP/s), one mutation `theta += m d(seed)` with a fresh random seed
//! each time (us, and as a fraction of one batched pass), and one safe mutation (the
//! per-candidate cost of a 4-candidate call on a 100-step parent batch, as a multiple of
//! one batched pass). FLOPs are 2 x the multiply-adds of the matrix products, on this
//! thread only (docs/design.md §4).

use std::hint::black_box;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use thiserror::Error;

use crate::algos::safe_mutation::{
    ParentBatch, SafeMutationWorkspace, safe_mutation_magnitudes_into,
};
use crate::envs::registry;
use crate::policy::{
    Activation, MlpShape, Mutation, Workspace, apply_mutation, batched_kernel, forward,
    forward_batched, glorot_init, single_step_kernel, warm_up,
};
pub(crate) use crate::timing::{BATCH_ROWS, time_per_call};

/// Candidates per safe-mutation call (MCTSPO's n_ca).
pub(crate) const CANDIDATES: usize = 4;

#[derive(Debug, Error)]
pub(crate) enum BenchError {
    /// A `EnvError`, passed through.
    #[error(transparent)]
    Env(#[from] crate::envs::EnvError),
    #[error("--seconds must be finite and positive, got {0}")]
    BadSeconds(f64),
    /// A `PolicyError`, passed through.
    #[error(transparent)]
    Policy(#[from] crate::policy::PolicyError),
}

/// Runs the measurements for `env` (all tasks if `None`), calling `emit` with one
/// `key=value` line per task as soon as it is measured.
pub(crate) fn run(
    env: Option<&str>,
    seconds: f64,
    emit: &mut dyn FnMut(&str),
) -> Result<(), BenchError> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(BenchError::BadSeconds(seconds));
    }
    let tasks: Vec<(&str, usize, usize)> = match env {
        None => registry::all().iter().map(|t| (t.name, t.obs_dim, t.act_dim)).collect(),
        Some(name) => {
            let t = registry::find(name)?;
            vec![(t.name, t.obs_dim, t.act_dim)]
        }
    };
    warm_up();
    for (name, obs_dim, act_dim) in tasks {
        let shape = MlpShape::paper(obs_dim, act_dim, Activation::Relu)?;
        emit(&measure(name, &shape, seconds)?);
    }
    Ok(())
}

/// The measurements of one network, as one line.
pub(crate) fn measure(name: &str, shape: &MlpShape, seconds: f64) -> Result<String, BenchError> {
    let (o, a, p) = (shape.obs_dim(), shape.act_dim(), shape.num_params());
    let mut rng = ChaCha8Rng::seed_from_u64(0x0062_656e_6368);
    let mut params = vec![0.0f32; p];
    glorot_init(shape, 1, &mut params)?;
    let obs: Vec<f32> = (0..BATCH_ROWS * o).map(|_| StandardNormal.sample(&mut rng)).collect();
    let mut ws = Workspace::new();
    let mut actions = vec![0.0f32; BATCH_ROWS * a];
    forward_batched(shape, &params, &obs, BATCH_ROWS, &mut actions, &mut ws)?;

    let mut out = vec![0.0f32; a];
    let mut row = 0;
    let t_single = time_per_call(seconds, || {
        let x = &obs[row * o..(row + 1) * o];
        forward(shape, &params, black_box(x), &mut out, &mut ws).expect("checked sizes");
        black_box(&out);
        row = (row + 1) % BATCH_ROWS;
    });

    let mut y = vec![0.0f32; BATCH_ROWS * a];
    let t_batched = time_per_call(seconds, || {
        forward_batched(shape, &params, black_box(&obs), BATCH_ROWS, &mut y, &mut ws)
            .expect("checked sizes");
        black_box(&y);
    });

    let mut theta = params.clone();
    let t_mutation = time_per_call(seconds, || {
        let seed: u32 = rng.random();
        apply_mutation(shape, &mut theta, Mutation::new(seed, 1e-3)).expect("checked sizes");
        black_box(&theta);
    });

    // The same seed every time: the window stays in cache (the arithmetic's own cost).
    let t_mutation_cached = time_per_call(seconds / 4.0, || {
        apply_mutation(shape, &mut theta, Mutation::new(17, 1e-3)).expect("checked sizes");
        black_box(&theta);
    });

    let batch = ParentBatch::new(&obs, &actions, BATCH_ROWS);
    let mut sws = SafeMutationWorkspace::new();
    let mut outcomes = Vec::with_capacity(CANDIDATES);
    let (mut tries, mut failed, mut calls) = (0u64, 0u64, 0u64);
    let t_safe = time_per_call(seconds, || {
        let seeds: [u32; CANDIDATES] = std::array::from_fn(|_| rng.random());
        outcomes.clear();
        safe_mutation_magnitudes_into(shape, &params, &batch, &seeds, 1.0, &mut sws, &mut outcomes)
            .expect("checked sizes");
        for oc in &outcomes {
            tries += u64::from(oc.tries);
            failed += u64::from(oc.failed);
        }
        calls += 1;
    }) / CANDIDATES as f64;
    let n_cand = (calls * CANDIDATES as u64) as f64;

    let flops = shape.flops_per_row() as f64;
    let sizes: Vec<String> = shape.sizes().iter().map(|n| n.to_string()).collect();
    Ok(format!(
        "bench=policy env={name} net={} params={p} forward_gflops={:.2} batched_gflops={:.2} \
         mutation_us={:.3} mutation_cached_us={:.3} mutation_over_batched={:.4} safe_mutation_over_batched={:.3} \
         forward_ns={:.0} batched_us={:.2} safe_mutation_us={:.2} safe_tries_mean={:.2} \
         safe_failed_share={:.3} single_kernel={} batched_kernel={}",
        sizes.join("-"),
        flops / t_single / 1e9,
        flops * BATCH_ROWS as f64 / t_batched / 1e9,
        t_mutation * 1e6,
        t_mutation_cached * 1e6,
        t_mutation / t_batched,
        t_safe / t_batched,
        t_single * 1e9,
        t_batched * 1e6,
        t_safe * 1e6,
        tries as f64 / n_cand,
        failed as f64 / n_cand,
        single_step_kernel(),
        batched_kernel(),
    ))
}
