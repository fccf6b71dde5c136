//! The integration tests, as one test crate (one link, one binary): end-to-end runs
//! through the binary, cross-module behaviour, and regression pins, one module per
//! subject. The allocation-counting tests (`tests/mujoco_alloc.rs`, `walker_alloc.rs`,
//! `mctspo_tree_memory.rs`) stay binaries of their own: each installs a counting global
//! allocator, which would count every other test running beside it here.

mod support;

mod checkpoint_fuzz;
mod checkpoints;
mod classic_envs;
mod cli;
mod deep_ga;
mod difficulty;
mod docs;
mod env_state;
mod function_length;
mod goal_and_failure;
mod layers;
mod mctspo_gradient_rollout;
mod mctspo_parallel;
mod mctspo_search;
mod mujoco_bullet_reference;
mod mujoco_fatal;
mod mujoco_gym_bodies;
mod mujoco_layer;
mod mujoco_models;
mod mujoco_roboschool_bodies;
mod mujoco_task;
mod novelty_search;
mod openai_es;
mod parent_curves;
mod policy_fold;
mod policy_forward;
mod policy_jvp;
mod policy_layout;
mod policy_safe_mutation;
mod record_compat;
mod render;
mod report_check;
mod report_plot;
mod report_stats;
mod report_table;
mod robustness;
mod simd_width;
mod sweep;
mod sweep_estimate;
mod sweep_gym_bodies;
mod trpo_gradients;
mod trpo_lockstep;
mod trpo_training;
mod walker_end;
mod walker_reset;
mod walker_rollout;
