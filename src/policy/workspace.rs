//! Scratch buffers for the forward passes, reused from call to call.
//!
//! A workspace is not tied to one shape: each pass grows the buffers it needs (never
//! shrinks them), so a worker's steady state allocates nothing.

/// Scratch for [`super::forward`], [`super::forward_batched`] and [`super::Jvp`].
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    pub(crate) single: [Vec<f32>; 2],
    pub(crate) batch: [Vec<f32>; 2],
}

impl Workspace {
    /// Empty buffers, sized on first use.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Grows `v` to at least `n` entries (new entries are zero), never shrinking it.
#[inline]
pub(crate) fn ensure(v: &mut Vec<f32>, n: usize) {
    if v.len() < n {
        v.resize(n, 0.0);
    }
}
