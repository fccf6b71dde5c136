//! Policies: the deterministic MLP, seeded init, mutation directions and the policy fold.

mod activation;
pub mod gaussian_mlp;

pub use activation::Activation;
