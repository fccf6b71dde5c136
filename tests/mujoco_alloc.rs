//! `Env::step` (and `reset`) of the MuJoCo tasks allocate nothing (design.md §4): a
//! counting global allocator watches this thread while the tasks run.

use std::alloc::System;

use mctspo::envs::EnvConfig;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

#[test]
fn mujoco_steps_and_resets_allocate_nothing() {
    for name in ["hopper", "half-cheetah", "ant"] {
        let mut env = EnvConfig::new(name, &[], None).unwrap().build().unwrap();
        let mut obs = vec![0.0; env.obs_dim()];
        let actions: Vec<Vec<f64>> = (0..2000)
            .map(|t| {
                (0..env.act_dim()).map(|i| ((t * 13 + i * 7) as f64 * 0.37).sin() * 1.3).collect()
            })
            .collect();
        env.reset(&mut obs);
        let region = Region::new(GLOBAL);
        let (mut t, mut steps) = (0, 0);
        for a in &actions {
            let s = env.step(a, &mut obs).expect("clean step");
            steps += 1;
            t += 1;
            if s.done || t == 500 {
                env.reset(&mut obs);
                t = 0;
            }
        }
        let change = region.change();
        let n = change.allocations + change.reallocations;
        assert_eq!(n, 0, "{name}: {n} allocations in {steps} steps");
    }
}
