//! The way to a node's parameters: the parameters of its deepest cached ancestor (or none:
//! the root's zero network) and the fold steps from there down to the node. The
//! evaluator works a route out where the cache is, and any thread can walk it: the window
//! search hands its leaves' routes to the workers, so the coordinator copies no
//! parameters.

use std::sync::Arc;

use super::node_worker::policy_err;
use super::tree::TreeAction;
use crate::algos::RunError;
use crate::policy::{MlpShape, Mutation, apply_mutation, build_policy};

/// One fold step of a route: the action into a node, and whether the node is a child of
/// the root (an initialisation) rather than a mutation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FoldStep {
    pub(crate) action: TreeAction,
    pub(crate) initialisation: bool,
}

/// A start and the steps down from it.
#[derive(Clone, Debug, Default)]
pub(crate) struct Route {
    /// The deepest cached ancestor's parameters; `None` starts from the zero network.
    pub(crate) base: Option<Arc<Vec<f32>>>,
    /// Top to bottom.
    pub(crate) steps: Vec<FoldStep>,
}

impl Route {
    /// A route that starts at `params` and takes no step.
    pub(crate) fn at(params: Vec<f32>) -> Self {
        Route { base: Some(Arc::new(params)), steps: Vec::new() }
    }

    /// Walks the route into `out`: the base copied (or zeros), then each step in place,
    /// the fold's own steps, so the bytes equal any other route's to the same node.
    pub(crate) fn walk(&self, shape: &MlpShape, out: &mut [f32]) -> Result<(), RunError> {
        walk(shape, self.base.as_deref().map(|b| &b[..]), &self.steps, out)
    }
}

/// [`Route::walk`] from borrowed parts.
pub(crate) fn walk(
    shape: &MlpShape,
    base: Option<&[f32]>,
    steps: &[FoldStep],
    out: &mut [f32],
) -> Result<(), RunError> {
    match base {
        Some(b) => out.copy_from_slice(b),
        None => out.fill(0.0),
    }
    for step in steps {
        let m = Mutation::new(step.action.seed, step.action.magnitude);
        if step.initialisation {
            build_policy(shape, &[m], out).map_err(policy_err)?;
        } else {
            apply_mutation(shape, out, m).map_err(policy_err)?;
        }
    }
    Ok(())
}
