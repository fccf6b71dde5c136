//! The single-step forward pass used inside rollouts.
//!
//! Each layer is `y = f(x·W + b)` with `W` row-major `(fan_in, fan_out)`. The kernel keeps
//! a block of 32 outputs in registers and streams the matching slice of each weight row
//! through it (`acc += x_i * W[i][j0..j0+32]`), so the accumulators never go to memory and
//! SIMD covers the block: the pass is a [`super::simd::wide_fn!`], run at the widest width
//! the CPU has (AVX-512, AVX2, else the baseline SSE2 or NEON). No `target-cpu` flag and
//! no unsafe code are needed. The summation order is fixed (bias, then inputs in order),
//! so the result depends neither on the machine nor on the width.

use super::MlpShape;
use super::activation::OUTPUT_ACTIVATION;
use super::error::{PolicyError, check_len};
use super::simd::wide_fn;
use super::workspace::{Workspace, ensure};

/// Outputs kept in registers per block.
const BLOCK: usize = 32;

/// The name of the single-step kernel, for run records (`forward_kernel`): the blocked
/// kernel and the vector width it runs at (the bits are the same at every width).
pub fn single_step_kernel() -> String {
    format!("blocked32-{}", super::simd::width_name())
}

/// What the batched passes run: matrixmultiply's sgemm (through nalgebra), whose kernel
/// matrixmultiply picks at run time from the CPU's features.
pub fn batched_kernel() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return "matrixmultiply-sgemm-avx512";
        }
        if std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx2")
        {
            return "matrixmultiply-sgemm-fma-avx2";
        }
        if std::arch::is_x86_feature_detected!("avx") {
            return "matrixmultiply-sgemm-avx";
        }
        "matrixmultiply-sgemm-sse2"
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        "matrixmultiply-sgemm"
    }
}

/// The `forward_kernel` string of a run record: single-step and batched kernels.
pub fn forward_kernel() -> String {
    format!("single={} batched={}", single_step_kernel(), batched_kernel())
}

/// One block of `B` outputs starting at `j0`.
#[inline(always)]
fn block<const B: usize>(
    x: &[f32],
    w: &[f32],
    fan_out: usize,
    j0: usize,
    b: &[f32],
    y: &mut [f32],
) {
    let mut acc = [0.0f32; B];
    acc.copy_from_slice(&b[j0..j0 + B]);
    for (row, &xi) in w.chunks_exact(fan_out).zip(x) {
        let r: &[f32; B] = row[j0..j0 + B].try_into().expect("block inside row");
        for k in 0..B {
            acc[k] += xi * r[k];
        }
    }
    y[j0..j0 + B].copy_from_slice(&acc);
}

/// `y = x·W + b` for one row (no activation).
#[inline(always)]
pub(crate) fn dense_row(x: &[f32], w: &[f32], b: &[f32], y: &mut [f32]) {
    let fan_out = b.len();
    debug_assert_eq!(w.len(), x.len() * fan_out);
    let mut j = 0;
    while j + BLOCK <= fan_out {
        block::<BLOCK>(x, w, fan_out, j, b, y);
        j += BLOCK;
    }
    while j + 8 <= fan_out {
        block::<8>(x, w, fan_out, j, b, y);
        j += 8;
    }
    while j < fan_out {
        block::<1>(x, w, fan_out, j, b, y);
        j += 1;
    }
}

wide_fn! {
    /// Forward pass for one observation into `out` (length `act_dim`), no length checks,
    /// at the CPU's widest SIMD width.
    pub(crate) fn forward_unchecked(
        shape: &MlpShape,
        params: &[f32],
        obs: &[f32],
        out: &mut [f32],
        ws: &mut Workspace,
    ) {
        let width = shape.max_width();
        let [a, b] = &mut ws.single;
        ensure(a, width);
        ensure(b, width);
        let last = shape.num_layers() - 1;
        let (mut cur, mut next) = (a, b);
        for (l, layer) in shape.layers().iter().enumerate() {
            let input: &[f32] = if l == 0 { obs } else { &cur[..layer.fan_in] };
            let w = &params[layer.weights()];
            let bias = &params[layer.biases()];
            if l == last {
                dense_row(input, w, bias, out);
                OUTPUT_ACTIVATION.apply(out);
            } else {
                let y = &mut next[..layer.fan_out];
                dense_row(input, w, bias, y);
                shape.hidden().apply(y);
                std::mem::swap(&mut cur, &mut next);
            }
        }
    }
}

/// The policy's action for one observation: `out = mu_theta(obs)`.
pub fn forward(
    shape: &MlpShape,
    params: &[f32],
    obs: &[f32],
    out: &mut [f32],
    ws: &mut Workspace,
) -> Result<(), PolicyError> {
    check_len("parameter vector", params.len(), shape.num_params())?;
    check_len("observation", obs.len(), shape.obs_dim())?;
    check_len("action", out.len(), shape.act_dim())?;
    forward_unchecked(shape, params, obs, out, ws);
    Ok(())
}
