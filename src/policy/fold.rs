//! The policy fold of docs/design.md §2: every policy is built from its seed chain by ONE
//! f32 function.
//!
//! `theta_1 = init(seed_1)`, `theta_i = theta_(i-1) + m_i * d(seed_i)`, elementwise in f32
//! (a multiply, then an add: Rust never fuses them). [`build_policy`] replays a whole chain
//! through [`apply_mutation`], so a child built incrementally from a cached parent and the
//! same child rebuilt from the root are bit-identical. (The authors summed the chain in
//! f64 and cast once; the two agree up to f32 rounding.)

use serde::{Deserialize, Serialize};

use super::MlpShape;
use super::error::{PolicyError, check_len};
use super::init::glorot_init;
use super::noise::direction;
use super::simd::wide_fn;

/// One step of a seed chain. For the first element, `seed` picks the initialisation and
/// `magnitude` is ignored; afterwards `seed` picks the direction and `magnitude` scales it
/// (safe mutation makes it negative: `-0.8^j * v`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mutation {
    pub(crate) seed: u32,
    /// The step along the direction.
    pub magnitude: f32,
}

impl Mutation {
    /// The mutation along direction `seed` of size `magnitude`.
    pub fn new(seed: u32, magnitude: f32) -> Self {
        Mutation { seed, magnitude }
    }
}

/// Builds the parameters of `chain` into `out` (length `shape.num_params()`). An empty
/// chain is the zero network (MCTSPO's root).
pub fn build_policy(
    shape: &MlpShape,
    chain: &[Mutation],
    out: &mut [f32],
) -> Result<(), PolicyError> {
    check_len("parameter vector", out.len(), shape.num_params())?;
    match chain.split_first() {
        None => out.fill(0.0),
        Some((first, rest)) => {
            glorot_init(shape, first.seed, out)?;
            for &m in rest {
                apply_mutation(shape, out, m)?;
            }
        }
    }
    Ok(())
}

/// The index of the first link of `chain` after which the fold's parameters are not all
/// finite (an overflowing magnitude, say), or `None` when the whole chain folds to finite
/// parameters. The fold is [`build_policy`]'s, link by link.
pub fn first_non_finite_link(
    shape: &MlpShape,
    chain: &[Mutation],
) -> Result<Option<usize>, PolicyError> {
    let mut theta = vec![0.0f32; shape.num_params()];
    for (i, &m) in chain.iter().enumerate() {
        if i == 0 {
            build_policy(shape, &chain[..1], &mut theta)?;
        } else {
            apply_mutation(shape, &mut theta, m)?;
        }
        if !theta.iter().all(|v| v.is_finite()) {
            return Ok(Some(i));
        }
    }
    Ok(None)
}

/// `theta += m.magnitude * d(m.seed)`, in place: the one mutation step of the fold.
pub fn apply_mutation(shape: &MlpShape, theta: &mut [f32], m: Mutation) -> Result<(), PolicyError> {
    check_len("parameter vector", theta.len(), shape.num_params())?;
    add_scaled(theta, m.magnitude, direction(theta.len(), m.seed));
    Ok(())
}

/// Writes `parent + m.magnitude * d(m.seed)` into `child` without touching the parent:
/// the same arithmetic as [`apply_mutation`], so the bytes agree.
pub fn mutate_into(
    shape: &MlpShape,
    parent: &[f32],
    m: Mutation,
    child: &mut [f32],
) -> Result<(), PolicyError> {
    check_len("parent parameter vector", parent.len(), shape.num_params())?;
    check_len("child parameter vector", child.len(), shape.num_params())?;
    add_scaled_into(child, parent, m.magnitude, direction(parent.len(), m.seed));
    Ok(())
}

wide_fn! {
    /// The fold's arithmetic: `theta[i] = theta[i] + s * d[i]`.
    fn add_scaled(theta: &mut [f32], s: f32, d: &[f32]) {
        for (t, &di) in theta.iter_mut().zip(d) {
            *t += s * di;
        }
    }
}

wide_fn! {
    /// The same arithmetic into another vector: `child[i] = parent[i] + s * d[i]`.
    fn add_scaled_into(child: &mut [f32], parent: &[f32], s: f32, d: &[f32]) {
        for ((c, &p), &di) in child.iter_mut().zip(parent).zip(d) {
            *c = p + s * di;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::Activation;

    #[test]
    fn the_first_link_that_overflows_is_named() {
        let shape = MlpShape::paper(6, 1, Activation::Relu).unwrap();
        let fine = [Mutation::new(1, 0.0), Mutation::new(2, 0.5), Mutation::new(3, -0.25)];
        assert_eq!(first_non_finite_link(&shape, &fine).unwrap(), None);
        // The first link's magnitude is ignored (it is an initialisation).
        let huge_root = [Mutation::new(1, f32::INFINITY), Mutation::new(2, 0.5)];
        assert_eq!(first_non_finite_link(&shape, &huge_root).unwrap(), None);
        let inf = [Mutation::new(1, 0.0), Mutation::new(2, 0.5), Mutation::new(3, f32::INFINITY)];
        assert_eq!(first_non_finite_link(&shape, &inf).unwrap(), Some(2));
        // Finite magnitudes whose sum overflows f32.
        let big = f32::MAX / 4.0;
        let sum = [Mutation::new(1, 0.0), Mutation::new(2, big), Mutation::new(2, big)];
        let sum_more: Vec<Mutation> =
            sum.iter().copied().chain((0..40).map(|_| Mutation::new(2, big))).collect();
        assert!(first_non_finite_link(&shape, &sum_more).unwrap().is_some());
        let nan = [Mutation::new(1, 0.0), Mutation::new(2, f32::NAN)];
        assert_eq!(first_non_finite_link(&shape, &nan).unwrap(), Some(1));
    }
}
