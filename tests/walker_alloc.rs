//! `Env::step` of the walker makes no (Rust) heap allocation. Box2D's own C++ allocations
//! go through its block allocator and are not seen here. The counter sees every thread,
//! and the test harness's own threads may allocate meanwhile on a loaded machine; the
//! steps' own count is the same on every pass, so the least of three passes is theirs.

use std::alloc::System;

use mctspo::envs::Env;
use mctspo::envs::bipedal_walker::{BipedalWalker, WalkerOptions};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

#[test]
fn step_does_not_allocate() {
    let mut env = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let mut obs = [0.0; 24];
    let (mut least, mut steps) = (usize::MAX, 0);
    for _pass in 0..3 {
        steps = 0;
        let mut during = 0;
        for episode in 0..3 {
            env.reset(&mut obs);
            for t in 0..100 {
                let x = (t + 37 * episode) as f64;
                let a = [
                    (0.3 * x).sin() * 1.3,
                    (0.7 * x).cos(),
                    -(0.2 * x).sin(),
                    0.9 * (1.1 * x).cos(),
                ];
                let region = Region::new(GLOBAL);
                let s = env.step(&a, &mut obs).unwrap();
                let change = region.change();
                during += change.allocations + change.reallocations;
                steps += 1;
                if s.done {
                    break;
                }
            }
        }
        least = least.min(during);
    }
    assert!(steps > 50);
    assert_eq!(least, 0, "{least} allocations in {steps} steps");
    // The counter does see allocations (a reset builds a world).
    let region = Region::new(GLOBAL);
    env.reset(&mut obs);
    assert!(region.change().allocations > 0);
}
