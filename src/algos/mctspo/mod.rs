//! MCTSPO: Monte-Carlo tree search in policy space (the paper's Algorithms 1-3, with the
//! authors' semantics of docs/algorithms.md §2).
//!
//! A tree node is a policy: the root is the zero network, its children are fresh
//! Glorot initialisations, and deeper nodes are safe mutations of their parent. Each
//! iteration descends with progressive widening and UCB, evaluates exactly one new leaf
//! with a no-mutation rollout, and backs the value up with MaxUCT.
//!
//! Where each concept lives:
//! - [`tree`]: the arena of nodes and edges addressed by typed ids, candidate seed buffers;
//! - `widening`: progressive widening `|A(s)| < k N(s)^alpha`;
//! - `ucb`: UCB selection, ties to the oldest edge;
//! - `backup`: the MaxUCT backup that returns the updated Q, along a whole path;
//! - [`descent`]: one descent step (count the visit, widen or pick by UCB, refill an empty
//!   candidate buffer), the part both search loops share;
//! - [`search`]: the paper's sequential loop, one iteration (selection, expansion,
//!   evaluation, backup) over any [`search::Evaluator`];
//! - [`parallel_leaves`]: the window loop over the same parts, B leaves in flight with
//!   virtual visits (B = 1 gives the sequential search's bytes);
//! - [`policy_evaluator`]: the real evaluator: rebuilds parameters along the path (with a
//!   bounded cache of hot nodes), `policy_evaluator::evaluate_node`, the rollout and
//!   candidate seeds both loops evaluate and refill with, and
//!   `policy_evaluator::EvaluationState::candidate_action`, the safe mutation of a
//!   candidate computed when widening first takes it;
//! - `route`: the way to a node's parameters (a cached ancestor and the fold steps
//!   below it), which the window search's workers walk;
//! - [`episode_store`]: the parents' episodes those candidates are computed on, bounded in
//!   bytes (a dropped one is rolled out again, uncharged);
//! - [`runner`]: a whole run (recorder, best policy, JSON) and `replay`;
//! - `gradient_rollout`: `--rollout gradient`, TRPO iterations in a new leaf's rollout
//!   (docs/algorithms.md §2.9), its best policy and replay;
//! - `config`: its settings; [`bench`](mod@bench): `bench --what mctspo`.

pub(crate) mod backup;
pub mod bench;
pub(crate) mod config;
pub mod descent;
pub mod episode_store;
pub(crate) mod gradient_rollout;
pub mod node_worker;
pub mod parallel_leaves;
pub(crate) mod param_cache;
pub mod policy_evaluator;
pub(crate) mod route;
pub mod runner;
pub mod search;
pub mod tree;
pub(crate) mod ucb;
pub(crate) mod widening;
