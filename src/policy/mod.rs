//! Policies: the deterministic MLP, seeded init and mutation directions, and the policy
//! fold.
//!
//! - [`MlpShape`]: layer sizes, hidden activation (output tanh) and the flat layout
//!   `W0, b0, W1, b1, ...` with each `W` row-major `(fan_in, fan_out)`;
//! - [`glorot_init`]: Glorot-uniform weights from a u32 seed, zero biases;
//! - [`direction`]: the standard-normal direction of a u32 seed, a window of the shared
//!   noise table whose identity [`noise_identity`] gives every run record;
//! - [`build_policy`] / [`apply_mutation`]: THE fold that builds every policy from its
//!   seed chain, bit-identical incrementally and from the root;
//! - [`forward`] (one step, rollouts), [`forward_batched`] (an episode's rows, sgemm) and
//!   [`Jvp`] (forward-mode `J_t d` over a batch, for safe mutation's curvature);
//! - [`MlpActor`]: the network as a rollout actor.

mod activation;
mod actor;
pub(crate) mod batched;
mod error;
mod fold;
mod forward;
pub mod gaussian_mlp;
mod init;
mod jvp;
mod noise;
mod shape;
pub(crate) mod simd;
mod workspace;

pub use activation::{Activation, OUTPUT_ACTIVATION, tanh};
pub use actor::MlpActor;
pub use batched::{SMALL_PRODUCT_SIDE, forward_batched};
pub use error::PolicyError;
pub use fold::{Mutation, apply_mutation, build_policy, first_non_finite_link, mutate_into};
pub use forward::{batched_kernel, forward, forward_kernel, single_step_kernel};
pub use init::{glorot_init, glorot_limit};
pub use jvp::{Jvp, JvpTangents};
pub use noise::{
    NOISE_CHUNK, NOISE_LEN, NOISE_SEED, direction, noise_identity, noise_table, splitmix64,
    warm_up, window_start,
};
pub use shape::{LayerSpec, MlpShape, PAPER_HIDDEN};
pub use workspace::Workspace;
