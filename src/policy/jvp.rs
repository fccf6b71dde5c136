//! The forward-mode Jacobian-vector product over a batch: `J_t d` for every row t, where
//! `J_t = d mu(o_t) / d theta` and `d` is a direction over all parameters.
//!
//! Forward mode carries a tangent alongside each layer: with `A_0 = X`, `dA_0 = 0`,
//!
//! ```text
//! Z_l  = A_l W_l + 1 b_l^T              A_(l+1)  = f(Z_l)
//! dZ_l = A_l dW_l + 1 db_l^T + dA_l W_l  dA_(l+1) = f'(Z_l) * dZ_l   (elementwise)
//! ```
//!
//! where `dW_l, db_l` are the direction's slices in the flat layout. The primal pass is
//! shared: [`Jvp::prepare`] runs it once at the parent and keeps every layer's output,
//! then [`Jvp::apply`] costs two sgemm products a layer (one for the first) per direction,
//! so several candidate directions of one parent share it.

use super::MlpShape;
use super::activation::OUTPUT_ACTIVATION;
use super::batched::{SMALL_PRODUCT_SIDE, dense_batch, matmul_acc};
use super::error::{PolicyError, check_len};
use super::simd::wide_fn;
use super::workspace::ensure;

/// The primal cache and tangent scratch of a batched JVP. Reusable across calls and
/// shapes; buffers only grow.
/// Scratch tangents of `Jvp::apply_many_shared` (one per thread).
#[derive(Clone, Debug, Default)]
pub struct JvpTangents([Vec<f32>; 2]);

/// Jacobian-vector products of an MLP over a batch, with the forward pass's activations kept.
#[derive(Clone, Debug, Default)]
pub struct Jvp {
    /// Every layer's output `A_1 .. A_L`, each `rows x fan_out`, one after another.
    acts: Vec<f32>,
    /// Start of `A_(l+1)` in `acts`, per layer l.
    offsets: Vec<usize>,
    rows: usize,
    act_dim: usize,
    prepared_params: usize,
    tangent: [Vec<f32>; 2],
}

impl Jvp {
    /// Empty buffers, sized on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Runs the primal pass of `params` over `rows` observations and keeps it. After
    /// this, [`Jvp::outputs`] holds `mu_theta(o_t)` row by row.
    pub fn prepare(
        &mut self,
        shape: &MlpShape,
        params: &[f32],
        obs: &[f32],
        rows: usize,
    ) -> Result<(), PolicyError> {
        check_len("parameter vector", params.len(), shape.num_params())?;
        check_len("observation rows", obs.len(), rows * shape.obs_dim())?;
        self.offsets.clear();
        let mut total = 0;
        for layer in shape.layers() {
            self.offsets.push(total);
            total += rows * layer.fan_out;
        }
        ensure(&mut self.acts, total);
        primal_pass(shape, params, obs, rows, &mut self.acts, &self.offsets);
        self.rows = rows;
        self.act_dim = shape.act_dim();
        self.prepared_params = params.len();
        Ok(())
    }

    /// Rows of the last prepared pass.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The prepared pass's outputs, `rows x act_dim`.
    pub fn outputs(&self) -> &[f32] {
        let start = *self.offsets.last().unwrap_or(&0);
        &self.acts[start..start + self.rows * self.act_dim]
    }

    /// Writes `J_t d` for every prepared row into `jd` (`rows x act_dim`). `params` and
    /// `obs` must be the ones given to [`Jvp::prepare`].
    pub fn apply(
        &mut self,
        shape: &MlpShape,
        params: &[f32],
        obs: &[f32],
        dir: &[f32],
        jd: &mut [f32],
    ) -> Result<(), PolicyError> {
        self.apply_many(shape, params, obs, &[dir], jd)
    }

    /// [`Jvp::apply`] for several directions at once: `jd` holds, direction after
    /// direction, `rows x act_dim` tangents each. The directions' `dA W` products are
    /// stacked into one taller product per layer, so each weight matrix is packed once.
    pub fn apply_many(
        &mut self,
        shape: &MlpShape,
        params: &[f32],
        obs: &[f32],
        dirs: &[&[f32]],
        jd: &mut [f32],
    ) -> Result<(), PolicyError> {
        let mut tangents = JvpTangents(std::mem::take(&mut self.tangent));
        let r = self.apply_many_shared(shape, params, obs, dirs, jd, &mut tangents);
        self.tangent = tangents.0;
        r
    }

    /// [`Jvp::apply_many`] reading the prepared pass only, with the tangent buffers
    /// supplied by the caller: several threads can share one prepared pass.
    pub(crate) fn apply_many_shared(
        &self,
        shape: &MlpShape,
        params: &[f32],
        obs: &[f32],
        dirs: &[&[f32]],
        jd: &mut [f32],
        tangents: &mut JvpTangents,
    ) -> Result<(), PolicyError> {
        let rows = self.rows;
        let k = dirs.len();
        check_len("parameter vector", params.len(), self.prepared_params)?;
        check_len("parameter vector", params.len(), shape.num_params())?;
        for dir in dirs {
            check_len("direction", dir.len(), shape.num_params())?;
        }
        check_len("observation rows", obs.len(), rows * shape.obs_dim())?;
        check_len("tangent rows", jd.len(), k * rows * shape.act_dim())?;
        if rows == 0 || k == 0 {
            return Ok(());
        }
        let width = k * rows * shape.max_width();
        let [t0, t1] = &mut tangents.0;
        ensure(t0, width);
        ensure(t1, width);
        tangent_pass(shape, params, obs, rows, &self.acts, &self.offsets, dirs, jd, t0, t1);
        Ok(())
    }
}

wide_fn! {
    /// [`Jvp::prepare`]'s layer loop: every layer's output into `acts` at `offsets`.
    fn primal_pass(
        shape: &MlpShape,
        params: &[f32],
        obs: &[f32],
        rows: usize,
        acts: &mut [f32],
        offsets: &[usize],
    ) {
        let last = shape.num_layers() - 1;
        for (l, layer) in shape.layers().iter().enumerate() {
            let (before, after) = acts.split_at_mut(offsets[l]);
            let input: &[f32] = if l == 0 {
                obs
            } else {
                &before[offsets[l - 1]..offsets[l - 1] + rows * layer.fan_in]
            };
            let y = &mut after[..rows * layer.fan_out];
            dense_batch(input, rows, &params[layer.weights()], &params[layer.biases()], y);
            if l == last {
                OUTPUT_ACTIVATION.apply(y);
            } else {
                shape.hidden().apply(y);
            }
        }
    }
}

wide_fn! {
    /// [`Jvp::apply_many_shared`]'s layer loop over the prepared pass `acts`.
    fn tangent_pass(
        shape: &MlpShape,
        params: &[f32],
        obs: &[f32],
        rows: usize,
        acts: &[f32],
        offsets: &[usize],
        dirs: &[&[f32]],
        jd: &mut [f32],
        t0: &mut Vec<f32>,
        t1: &mut Vec<f32>,
    ) {
        let k = dirs.len();
        let (mut cur, mut next) = (t0, t1);
        let last = shape.num_layers() - 1;
        for (l, layer) in shape.layers().iter().enumerate() {
            let (fi, fo) = (layer.fan_in, layer.fan_out);
            let a_in: &[f32] = if l == 0 {
                obs
            } else {
                &acts[offsets[l - 1]..offsets[l - 1] + rows * fi]
            };
            let a_out = &acts[offsets[l]..offsets[l] + rows * fo];
            let dz: &mut [f32] = if l == last { &mut *jd } else { &mut next[..k * rows * fo] };
            // dZ = A dW + 1 db^T, direction by direction ...
            for (dir, dzk) in dirs.iter().zip(dz.chunks_exact_mut(rows * fo)) {
                dense_batch(a_in, rows, &dir[layer.weights()], &dir[layer.biases()], dzk);
            }
            // ... + dA W for all directions in one product (the input has no tangent).
            if l > 0 {
                add_matmul(&cur[..k * rows * fi], k * rows, fi, &params[layer.weights()], fo, dz);
            }
            let act = if l == last { OUTPUT_ACTIVATION } else { shape.hidden() };
            for dzk in dz.chunks_exact_mut(rows * fo) {
                act.chain(a_out, dzk);
            }
            if l != last {
                std::mem::swap(&mut cur, &mut next);
            }
        }
    }
}

/// `y += x·w` over `rows` rows, by sgemm when every side is large enough, else row by row.
#[inline]
fn add_matmul(x: &[f32], rows: usize, fan_in: usize, w: &[f32], fan_out: usize, y: &mut [f32]) {
    let small = SMALL_PRODUCT_SIDE;
    if rows > small && fan_in > small && fan_out > small {
        matmul_acc(x, rows, fan_in, w, fan_out, y);
        return;
    }
    for (xr, yr) in x.chunks_exact(fan_in).zip(y.chunks_exact_mut(fan_out)).take(rows) {
        for (wr, &xi) in w.chunks_exact(fan_out).zip(xr) {
            for (yj, &wj) in yr.iter_mut().zip(wr) {
                *yj += xi * wj;
            }
        }
    }
}
