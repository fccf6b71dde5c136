//! `Env::step` (and `reset`) of the MuJoCo tasks allocate nothing: a counting global
//! allocator watches the process while the tasks run. It counts every thread, and the
//! test harness's own threads may allocate meanwhile (seen on a loaded machine); the
//! steps' own count is the same on every pass, so the least of three passes is theirs.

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
        let mut least = usize::MAX;
        let mut steps = 0;
        for _pass in 0..3 {
            env.reset(&mut obs);
            let region = Region::new(GLOBAL);
            let mut t = 0;
            steps = 0;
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
            least = least.min(change.allocations + change.reallocations);
        }
        assert_eq!(least, 0, "{name}: {least} allocations in {steps} steps");
    }
}
