//! The deterministic MLP as a rollout [`Actor`].

use super::MlpShape;
use super::error::{PolicyError, check_len};
use super::fold::{Mutation, build_policy};
use super::forward::forward_unchecked;
use super::workspace::Workspace;
use crate::rollout::Actor;

/// A shape, its parameters and a single-step workspace: `act` is `mu_theta(obs)`.
#[derive(Clone, Debug)]
pub struct MlpActor {
    shape: MlpShape,
    params: Vec<f32>,
    ws: Workspace,
}

impl MlpActor {
    /// The zero network of `shape`.
    pub fn zeros(shape: MlpShape) -> Self {
        let params = vec![0.0; shape.num_params()];
        MlpActor { shape, params, ws: Workspace::new() }
    }

    /// An actor with the given parameters (length `shape.num_params()`).
    pub fn new(shape: MlpShape, params: Vec<f32>) -> Result<Self, PolicyError> {
        check_len("parameter vector", params.len(), shape.num_params())?;
        Ok(MlpActor { shape, params, ws: Workspace::new() })
    }

    /// The policy of a seed chain (through [`build_policy`]).
    pub fn from_chain(shape: MlpShape, chain: &[Mutation]) -> Self {
        let mut a = Self::zeros(shape);
        build_policy(&a.shape, chain, &mut a.params).expect("length matches the shape");
        a
    }

    /// The policy's shape.
    pub fn shape(&self) -> &MlpShape {
        &self.shape
    }
    /// The policy's parameters.
    pub fn params(&self) -> &[f32] {
        &self.params
    }
    /// The parameters, to overwrite in place (the length is fixed).
    pub(crate) fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }
    /// Copies `params` in (length `shape.num_params()`).
    pub(crate) fn set_params(&mut self, params: &[f32]) -> Result<(), PolicyError> {
        check_len("parameter vector", params.len(), self.shape.num_params())?;
        self.params.copy_from_slice(params);
        Ok(())
    }
}

impl Actor for MlpActor {
    /// `obs` must have `obs_dim` entries and `action` `act_dim` (the rollout's buffers do).
    fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        assert_eq!(obs.len(), self.shape.obs_dim(), "observation length");
        assert_eq!(action.len(), self.shape.act_dim(), "action length");
        forward_unchecked(&self.shape, &self.params, obs, action, &mut self.ws);
    }
}
