//! One episode of a policy on an env.
