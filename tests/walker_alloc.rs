//! `Env::step` of the walker makes no (Rust) heap allocation. Box2D's own C++ allocations
//! go through its block allocator and are not seen here.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mctspo::envs::Env;
use mctspo::envs::bipedal_walker::{BipedalWalker, WalkerOptions};

struct Counting;

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator unchanged; the counter is a const-initialised
// thread-local Cell, which needs no allocation.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as our caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as our caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as our caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocs() -> u64 {
    ALLOCS.with(Cell::get)
}

#[test]
fn step_does_not_allocate() {
    let mut env = BipedalWalker::new(WalkerOptions::default()).unwrap();
    let mut obs = [0.0; 24];
    let mut steps = 0;
    let mut during = 0;
    for episode in 0..3 {
        env.reset(&mut obs);
        for t in 0..100 {
            let x = (t + 37 * episode) as f64;
            let a =
                [(0.3 * x).sin() * 1.3, (0.7 * x).cos(), -(0.2 * x).sin(), 0.9 * (1.1 * x).cos()];
            let before = allocs();
            let s = env.step(&a, &mut obs).unwrap();
            during += allocs() - before;
            steps += 1;
            if s.done {
                break;
            }
        }
    }
    assert!(steps > 50);
    assert_eq!(during, 0, "{during} allocations in {steps} steps");
    // The counter does see allocations (a reset builds a world).
    let before = allocs();
    env.reset(&mut obs);
    assert!(allocs() > before);
}
