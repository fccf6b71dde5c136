//! The batched forward pass over the rows of a stored episode.
//!
//! Each layer is one matrix product `Y = X·W + 1 b^T` over all T rows, done by
//! matrixmultiply's sgemm (through nalgebra's safe `gemm`; matrixmultiply picks its SIMD
//! kernel at run time). Row-major `X (T x in)`, `W (in x out)` and `Y (T x out)` are read
//! as the column-major `X^T`, `W^T`, `Y^T`, so `Y^T = W^T X^T` needs no copy. Products with
//! a side of 5 or less (nalgebra would fall back to a slow loop there) go row by row
//! through the single-step kernel instead.

use nalgebra::{DMatrixView, DMatrixViewMut};

use super::MlpShape;
use super::activation::OUTPUT_ACTIVATION;
use super::error::{PolicyError, check_len};
use super::forward::dense_row;
use super::simd::wide_fn;
use super::workspace::{Workspace, ensure};

/// Below this, nalgebra's gemm would not call sgemm: a product with a side this small
/// goes row by row, in another order of operations (other floats) than sgemm's.
pub const SMALL_PRODUCT_SIDE: usize = 5;
const SMALL: usize = SMALL_PRODUCT_SIDE;

/// `y += x·w` for `rows` row-major rows (sgemm with beta = 1).
pub(crate) fn matmul_acc(
    x: &[f32],
    rows: usize,
    fan_in: usize,
    w: &[f32],
    fan_out: usize,
    y: &mut [f32],
) {
    let xt = DMatrixView::from_slice(&x[..rows * fan_in], fan_in, rows);
    let wt = DMatrixView::from_slice(&w[..fan_in * fan_out], fan_out, fan_in);
    let mut yt = DMatrixViewMut::from_slice(&mut y[..rows * fan_out], fan_out, rows);
    yt.gemm(1.0, &wt, &xt, 1.0);
}

/// `Y = X·W + 1 b^T` (no activation) for `rows` rows. Inlined, so that its row loop and
/// bias copies run at the width of a [`wide_fn!`] caller.
#[inline]
pub(crate) fn dense_batch(x: &[f32], rows: usize, w: &[f32], b: &[f32], y: &mut [f32]) {
    let fan_out = b.len();
    let fan_in = w.len() / fan_out;
    if rows <= SMALL || fan_in <= SMALL || fan_out <= SMALL {
        for (xr, yr) in x.chunks_exact(fan_in).zip(y.chunks_exact_mut(fan_out)).take(rows) {
            dense_row(xr, w, b, yr);
        }
        return;
    }
    for yr in y[..rows * fan_out].chunks_exact_mut(fan_out) {
        yr.copy_from_slice(b);
    }
    matmul_acc(x, rows, fan_in, w, fan_out, y);
}

wide_fn! {
    /// Forward pass over `rows` observations (row-major in `obs`) into `out`
    /// (`rows x act`), no length checks; `ws.batch` holds the hidden activations
    /// afterwards. Activations and bias rows run at the CPU's widest SIMD width.
    pub(crate) fn forward_batched_unchecked(
        shape: &MlpShape,
        params: &[f32],
        obs: &[f32],
        rows: usize,
        out: &mut [f32],
        ws: &mut Workspace,
    ) {
        let width = shape.max_width() * rows;
        let [a, b] = &mut ws.batch;
        ensure(a, width);
        ensure(b, width);
        let last = shape.num_layers() - 1;
        let (mut cur, mut next) = (a, b);
        for (l, layer) in shape.layers().iter().enumerate() {
            let input: &[f32] = if l == 0 { obs } else { &cur[..rows * layer.fan_in] };
            let w = &params[layer.weights()];
            let bias = &params[layer.biases()];
            if l == last {
                let y = &mut out[..rows * layer.fan_out];
                dense_batch(input, rows, w, bias, y);
                OUTPUT_ACTIVATION.apply(y);
            } else {
                let y = &mut next[..rows * layer.fan_out];
                dense_batch(input, rows, w, bias, y);
                shape.hidden().apply(y);
                std::mem::swap(&mut cur, &mut next);
            }
        }
    }
}

/// The policy's actions for `rows` observations: row t of `out` is `mu_theta(obs row t)`.
pub fn forward_batched(
    shape: &MlpShape,
    params: &[f32],
    obs: &[f32],
    rows: usize,
    out: &mut [f32],
    ws: &mut Workspace,
) -> Result<(), PolicyError> {
    check_len("parameter vector", params.len(), shape.num_params())?;
    check_len("observation rows", obs.len(), rows * shape.obs_dim())?;
    check_len("action rows", out.len(), rows * shape.act_dim())?;
    forward_batched_unchecked(shape, params, obs, rows, out, ws);
    Ok(())
}

/// A read-only matrix in a slice with arbitrary row and column strides.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Strided<'a> {
    pub(crate) data: &'a [f32],
    pub(crate) rows: usize,
    pub(crate) cols: usize,
    pub(crate) rs: usize,
    pub(crate) cs: usize,
}

impl<'a> Strided<'a> {
    /// A row-major `rows x cols` matrix.
    pub(crate) fn row_major(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Strided { data: &data[..rows * cols], rows, cols, rs: cols, cs: 1 }
    }
    /// The transpose of a row-major `rows x cols` matrix (a `cols x rows` matrix).
    pub(crate) fn row_major_t(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Strided { data: &data[..rows * cols], rows: cols, cols: rows, rs: 1, cs: cols }
    }
    fn at(&self, i: usize, j: usize) -> f32 {
        self.data[i * self.rs + j * self.cs]
    }
}

/// `C = A B + beta C` with `C` row-major (`a.rows x b.cols`) and `beta` 0 or 1. Through
/// matrixmultiply's sgemm when every side exceeds 5 (where nalgebra calls it), else a
/// plain loop (nalgebra's own small-matrix loop mishandles strided views).
pub(crate) fn gemm_into(a: Strided, b: Strided, beta: f32, c: &mut [f32]) {
    let (m, k, n) = (a.rows, a.cols, b.cols);
    assert_eq!(b.rows, k, "inner dimensions agree");
    let c = &mut c[..m * n];
    if m > SMALL && k > SMALL && n > SMALL {
        // Column-major views: C^T = B^T A^T, so the strides swap roles.
        let at = DMatrixView::from_slice_with_strides(a.data, k, m, a.cs, a.rs);
        let bt = DMatrixView::from_slice_with_strides(b.data, n, k, b.cs, b.rs);
        let mut ct = DMatrixViewMut::from_slice(c, n, m);
        ct.gemm(1.0, &bt, &at, beta);
        return;
    }
    for i in 0..m {
        for j in 0..n {
            let mut s = 0.0f32;
            for l in 0..k {
                s += a.at(i, l) * b.at(l, j);
            }
            let cij = &mut c[i * n + j];
            *cij = if beta == 0.0 { s } else { beta * *cij + s };
        }
    }
}
