//! Policies: the deterministic MLP, seeded init, mutation directions and the policy fold.

mod activation;

pub use activation::Activation;
