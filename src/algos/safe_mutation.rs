//! Safe mutation (docs/algorithms.md §3): the step
//! along a random direction that keeps the policy's outputs on the parent's own episode
//! within a divergence bound.
//!
//! On the parent's T stored steps (observations `o_t`, recorded actions `a_t`):
//! - divergence `D(theta') = (1/T) sum_t sum_dims (mu_theta'(o_t) - a_t)^2`;
//! - curvature along the direction `d` (the Gauss-Newton form of D's Hessian, exact at
//!   the parent where the residuals vanish): `dT U d = (2/T) sum_t |J_t d|^2 + 1e-5 |d|^2`,
//!   from one batched forward-mode JVP;
//! - first step `v = sqrt(2 Dmax / (dT U d + 1e-8))`, or 1 if that is NaN;
//! - backtracking: for j = 0..15, `theta_try = theta + m_j d` with `m_j = -0.8^j v`; the
//!   first j with `D(theta_try) <= Dmax` is kept. If none passes, the last try is kept
//!   anyway (as the authors do) and the outcome says `failed`.
//!
//! The magnitude is rounded to f32 before the try is built, and the try is built with the
//! policy fold's arithmetic, so the child `apply_mutation(parent, (seed, m))` is exactly
//! the parameters whose divergence was measured. All candidates of one call are computed
//! at the parent's parameters and share its primal pass (the authors' code moved the
//! point between candidates; docs/design.md §2 calls that a bug).

use serde::Serialize;

use crate::policy::simd::wide_fn;
use crate::policy::{
    Jvp, JvpTangents, MlpShape, Mutation, PolicyError, SMALL_PRODUCT_SIDE, Workspace, direction,
    forward_batched, mutate_into,
};
use crate::rollout::Episode;

/// Backtracking ratio.
pub const BACKTRACK_RATIO: f64 = 0.8;
/// Divergence evaluations before the search gives up.
pub const MAX_TRIES: u32 = 15;
/// Damping added to the curvature: `1e-5 |d|^2`.
pub const DAMPING: f64 = 1e-5;
/// Guard added to the curvature in the first step's denominator.
pub(crate) const CURVATURE_EPS: f64 = 1e-8;

/// The parent's stored steps: `steps` rows of observations and of the actions it took.
#[derive(Clone, Copy, Debug)]
pub struct ParentBatch<'a> {
    pub(crate) obs: &'a [f32],
    pub(crate) actions: &'a [f32],
    pub(crate) steps: usize,
}

impl<'a> ParentBatch<'a> {
    /// The batch of `steps` steps whose observations and actions are `obs` and `actions`.
    pub fn new(obs: &'a [f32], actions: &'a [f32], steps: usize) -> Self {
        ParentBatch { obs, actions, steps }
    }
    /// The batch of an episode's steps.
    pub fn from_episode(ep: &'a Episode) -> Self {
        ParentBatch { obs: &ep.obs, actions: &ep.actions, steps: ep.len() }
    }
}

/// One candidate's result.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SafeMutationOutcome {
    /// The mutation direction's seed.
    pub seed: u32,
    /// `m = -0.8^j v` (f32): the child is `parent + m d(seed)`.
    pub magnitude: f32,
    /// `D` of the kept try.
    pub divergence: f64,
    /// Divergence evaluations made, 1..=15.
    pub tries: u32,
    /// No try met `D <= Dmax`; the last one was kept.
    pub failed: bool,
    /// `dT U d`.
    pub curvature: f64,
    /// `v`.
    pub initial_step: f64,
}

impl SafeMutationOutcome {
    /// The seed-chain entry of the child.
    pub fn mutation(&self) -> Mutation {
        Mutation::new(self.seed, self.magnitude)
    }
}

/// Reusable buffers of [`safe_mutation_magnitudes`]; they only grow.
#[derive(Clone, Debug, Default)]
pub struct SafeMutationWorkspace {
    parent: PreparedParent,
    scratch: CandidateScratch,
}

impl SafeMutationWorkspace {
    /// Empty buffers, sized on first use.
    pub fn new() -> Self {
        Self::default()
    }
}

/// The parent's primal pass over its batch, computed once and read by every candidate
/// (from any thread).
#[derive(Clone, Debug, Default)]
pub struct PreparedParent {
    jvp: Jvp,
}

impl PreparedParent {
    /// Empty buffers, sized on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Runs the parent's pass over its batch.
    pub fn prepare(
        &mut self,
        shape: &MlpShape,
        parent: &[f32],
        batch: &ParentBatch,
    ) -> Result<(), PolicyError> {
        check_batch(shape, parent, batch)?;
        self.jvp.prepare(shape, parent, batch.obs, batch.steps)
    }
}

/// One thread's buffers for candidates' curvature and line search.
#[derive(Clone, Debug, Default)]
pub struct CandidateScratch {
    ws: Workspace,
    tangents: JvpTangents,
    dirs: Vec<&'static [f32]>,
    jd: Vec<f32>,
    theta_try: Vec<f32>,
    y_try: Vec<f32>,
}

impl CandidateScratch {
    /// Empty buffers, sized on first use.
    pub fn new() -> Self {
        Self::default()
    }
}

fn check_dmax(dmax: f64) -> Result<(), PolicyError> {
    if dmax.is_finite() && dmax > 0.0 { Ok(()) } else { Err(PolicyError::BadDmax(dmax)) }
}

fn check_batch(shape: &MlpShape, parent: &[f32], batch: &ParentBatch) -> Result<(), PolicyError> {
    let len = |what, got, expected| {
        if got == expected { Ok(()) } else { Err(PolicyError::Length { what, got, expected }) }
    };
    len("parameter vector", parent.len(), shape.num_params())?;
    if batch.steps == 0 {
        return Err(PolicyError::EmptyBatch(0));
    }
    len("observation rows", batch.obs.len(), batch.steps * shape.obs_dim())?;
    len("action rows", batch.actions.len(), batch.steps * shape.act_dim())
}

/// `(1/T) sum_t sum_dims (y_t - a_t)^2`, summed in f64 in row order.
pub(crate) fn mean_squared_gap(y: &[f32], actions: &[f32], steps: usize) -> f64 {
    let s: f64 = y
        .iter()
        .zip(actions)
        .map(|(&p, &a)| {
            let e = f64::from(p) - f64::from(a);
            e * e
        })
        .sum();
    s / steps as f64
}

/// `D(params)` on the parent's batch: one batched forward pass.
pub fn divergence(
    shape: &MlpShape,
    params: &[f32],
    batch: &ParentBatch,
    ws: &mut Workspace,
    y: &mut Vec<f32>,
) -> Result<f64, PolicyError> {
    check_batch(shape, params, batch)?;
    let n = batch.steps * shape.act_dim();
    if y.len() < n {
        y.resize(n, 0.0);
    }
    forward_batched(shape, params, batch.obs, batch.steps, &mut y[..n], ws)?;
    Ok(mean_squared_gap(&y[..n], batch.actions, batch.steps))
}

/// `dT U d = (2/T) sum_t |J_t d|^2 + 1e-5 |d|^2` from tangents `jd` (`T x act_dim`).
pub fn curvature_from_tangents(jd: &[f32], dir: &[f32], steps: usize) -> f64 {
    2.0 * sum_of_squares(jd) / steps as f64 + DAMPING * sum_of_squares(dir)
}

wide_fn! {
    /// `sum x^2` in f64, in eight interleaved partial sums added in a fixed order (one
    /// serial chain over 14k parameters would cost more than the JVP's products).
    pub fn sum_of_squares(xs: &[f32]) -> f64 {
        let mut acc = [0.0f64; 8];
        let chunks = xs.chunks_exact(8);
        let tail = chunks.remainder();
        for c in chunks {
            for k in 0..8 {
                let x = f64::from(c[k]);
                acc[k] += x * x;
            }
        }
        for (k, &x) in tail.iter().enumerate() {
            acc[k] += f64::from(x) * f64::from(x);
        }
        ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))
    }
}

/// `v = sqrt(2 Dmax / (dT U d + 1e-8))`, 1 if NaN.
pub fn initial_step(dmax: f64, curvature: f64) -> f64 {
    let v = (2.0 * dmax / (curvature + CURVATURE_EPS)).sqrt();
    if v.is_nan() { 1.0 } else { v }
}

/// Directions whose JVPs share one stacked pass.
const JVP_GROUP: usize = 8;

/// The backtracking search along `seed`'s direction from the first step `v`.
#[allow(clippy::too_many_arguments)]
fn line_search(
    shape: &MlpShape,
    parent: &[f32],
    batch: &ParentBatch,
    seed: u32,
    dmax: f64,
    curvature: f64,
    v: f64,
    ws: &mut CandidateScratch,
) -> SafeMutationOutcome {
    let (t, p) = (batch.steps, shape.num_params());
    let n_out = t * shape.act_dim();
    let mut outcome = SafeMutationOutcome {
        seed,
        magnitude: 0.0,
        divergence: f64::NAN,
        tries: 0,
        failed: true,
        curvature,
        initial_step: v,
    };
    let mut scale = 1.0f64;
    for j in 0..MAX_TRIES {
        let m = (-(scale * v)) as f32;
        let theta = &mut ws.theta_try[..p];
        mutate_into(shape, parent, Mutation::new(seed, m), theta)
            .expect("sizes checked by the caller");
        let y = &mut ws.y_try[..n_out];
        forward_batched(shape, theta, batch.obs, t, y, &mut ws.ws)
            .expect("sizes checked by the caller");
        let d = mean_squared_gap(y, batch.actions, t);
        outcome.magnitude = m;
        outcome.divergence = d;
        outcome.tries = j + 1;
        if d <= dmax {
            outcome.failed = false;
            break;
        }
        scale *= BACKTRACK_RATIO;
    }
    outcome
}

/// Safe-mutation magnitudes of `seeds` (one outcome each, in order) for the parent
/// `parent` on its batch, with bound `dmax`.
pub fn safe_mutation_magnitudes(
    shape: &MlpShape,
    parent: &[f32],
    batch: &ParentBatch,
    seeds: &[u32],
    dmax: f64,
    ws: &mut SafeMutationWorkspace,
) -> Result<Vec<SafeMutationOutcome>, PolicyError> {
    let mut out = Vec::with_capacity(seeds.len());
    safe_mutation_magnitudes_into(shape, parent, batch, seeds, dmax, ws, &mut out)?;
    Ok(out)
}

/// As [`safe_mutation_magnitudes`], appending to `out` (no allocation once the
/// workspace and `out` have grown).
pub fn safe_mutation_magnitudes_into(
    shape: &MlpShape,
    parent: &[f32],
    batch: &ParentBatch,
    seeds: &[u32],
    dmax: f64,
    ws: &mut SafeMutationWorkspace,
    out: &mut Vec<SafeMutationOutcome>,
) -> Result<(), PolicyError> {
    check_dmax(dmax)?;
    ws.parent.prepare(shape, parent, batch)?;
    candidate_magnitudes_into(shape, parent, batch, &ws.parent, seeds, dmax, &mut ws.scratch, out)
}

/// The candidates of a parent whose pass is `prepared` (by [`PreparedParent::prepare`] on
/// the same parameters and batch): what [`safe_mutation_magnitudes_into`] does after its
/// preparation, the same floats for each seed whichever seeds share the call.
#[allow(clippy::too_many_arguments)]
pub fn candidate_magnitudes_into(
    shape: &MlpShape,
    parent: &[f32],
    batch: &ParentBatch,
    prepared: &PreparedParent,
    seeds: &[u32],
    dmax: f64,
    ws: &mut CandidateScratch,
    out: &mut Vec<SafeMutationOutcome>,
) -> Result<(), PolicyError> {
    check_dmax(dmax)?;
    check_batch(shape, parent, batch)?;
    let (t, p) = (batch.steps, shape.num_params());
    let n_out = t * shape.act_dim();
    let group = seeds.len().clamp(1, JVP_GROUP);
    if ws.jd.len() < group * n_out {
        ws.jd.resize(group * n_out, 0.0);
    }
    if ws.y_try.len() < n_out {
        ws.y_try.resize(n_out, 0.0);
    }
    if ws.theta_try.len() < p {
        ws.theta_try.resize(p, 0.0);
    }
    for chunk in seeds.chunks(JVP_GROUP) {
        ws.dirs.clear();
        ws.dirs.extend(chunk.iter().map(|&s| direction(p, s)));
        let jd = &mut ws.jd[..chunk.len() * n_out];
        prepared.jvp.apply_many_shared(shape, parent, batch.obs, &ws.dirs, jd, &mut ws.tangents)?;
        for (i, &seed) in chunk.iter().enumerate() {
            let dir = ws.dirs[i];
            let curvature = curvature_from_tangents(&ws.jd[i * n_out..(i + 1) * n_out], dir, t);
            let v = initial_step(dmax, curvature);
            out.push(line_search(shape, parent, batch, seed, dmax, curvature, v, ws));
        }
    }
    Ok(())
}

/// How many directions shared the JVP of the `index`-th of `count` seeds in
/// [`safe_mutation_magnitudes_into`] (it takes them in groups of `JVP_GROUP`).
pub fn jvp_group_of(index: usize, count: usize) -> usize {
    assert!(index < count, "seed {index} of {count}");
    JVP_GROUP.min(count - index / JVP_GROUP * JVP_GROUP)
}

/// The outcome of `seed` as the `index`-th of `count` seeds in one call of
/// [`safe_mutation_magnitudes_into`] computes it, computed alone (the other seeds do not
/// matter, only how many shared its JVP). A direction's tangents do not depend on its
/// company except through the method of the stacked `dA W` product: on an episode of
/// more than [`SMALL_PRODUCT_SIDE`] rows it is sgemm at any height, on a shorter one its
/// height decides, so there the direction is stacked as often as its group was.
#[allow(clippy::too_many_arguments)]
pub fn safe_mutation_magnitude_alone(
    shape: &MlpShape,
    parent: &[f32],
    batch: &ParentBatch,
    seed: u32,
    index: usize,
    count: usize,
    dmax: f64,
    ws: &mut SafeMutationWorkspace,
) -> Result<SafeMutationOutcome, PolicyError> {
    check_dmax(dmax)?;
    ws.parent.prepare(shape, parent, batch)?;
    let (t, p) = (batch.steps, shape.num_params());
    let n_out = t * shape.act_dim();
    let stack = if t > SMALL_PRODUCT_SIDE { 1 } else { jvp_group_of(index, count) };
    let sc = &mut ws.scratch;
    if sc.jd.len() < stack * n_out {
        sc.jd.resize(stack * n_out, 0.0);
    }
    if sc.y_try.len() < n_out {
        sc.y_try.resize(n_out, 0.0);
    }
    if sc.theta_try.len() < p {
        sc.theta_try.resize(p, 0.0);
    }
    let dir = direction(p, seed);
    sc.dirs.clear();
    sc.dirs.extend(std::iter::repeat_n(dir, stack));
    let jd = &mut sc.jd[..stack * n_out];
    ws.parent.jvp.apply_many_shared(shape, parent, batch.obs, &sc.dirs, jd, &mut sc.tangents)?;
    let curvature = curvature_from_tangents(&sc.jd[..n_out], dir, t);
    let v = initial_step(dmax, curvature);
    Ok(line_search(shape, parent, batch, seed, dmax, curvature, v, sc))
}
