//! `Env::step` (and `reset`) of the MuJoCo tasks allocate nothing (design.md §4): a
//! counting global allocator watches this thread while the tasks run.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use mctspo::envs::EnvConfig;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static WATCHING: Cell<bool> = const { Cell::new(false) };
}

// SAFETY: forwards every call to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if WATCHING.with(|w| w.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: the caller's contract is passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if WATCHING.with(|w| w.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        WATCHING.with(|w| w.set(true));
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
        WATCHING.with(|w| w.set(false));
        let n = ALLOCATIONS.load(Ordering::Relaxed) - before;
        assert_eq!(n, 0, "{name}: {n} allocations in {steps} steps");
    }
}
