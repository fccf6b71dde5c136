//! Parallel work that never changes a result (docs/design.md §2): per-thread workers for a
//! run's rayon pool, and the rule for how many of the next items are certain to run
//! under a step cap, so no item is started speculatively.

use std::sync::Mutex;

/// One worker state per thread of the current rayon pool (an env, a policy, buffers).
pub struct Workers<W> {
    slots: Vec<Mutex<W>>,
}

impl<W: Send> Workers<W> {
    /// One worker per thread of the pool this is called in.
    pub fn for_current_pool<E>(make: impl Fn() -> Result<W, E>) -> Result<Self, E> {
        let n = rayon::current_num_threads().max(1);
        let slots = (0..n).map(|_| make().map(Mutex::new)).collect::<Result<_, E>>()?;
        Ok(Workers { slots })
    }

    /// Runs `f` with the calling thread's worker. Each pool thread has its own slot, so
    /// the lock is never contended.
    pub(crate) fn with<R>(&self, f: impl FnOnce(&mut W) -> R) -> R {
        let i = rayon::current_thread_index().unwrap_or(0) % self.slots.len();
        let mut guard = self.slots[i].lock().unwrap_or_else(|e| e.into_inner());
        f(&mut guard)
    }

    /// The workers, for their accumulated statistics.
    pub(crate) fn into_inner(self) -> Vec<W> {
        self.slots.into_iter().map(|m| m.into_inner().unwrap_or_else(|e| e.into_inner())).collect()
    }
}

/// How many of the next `available` items are certain to run when `remaining` steps are
/// left under the cap and each item takes at most `max_steps_per_item`: item j runs iff
/// the steps counted before it are below `remaining`, which is certain while
/// j * max_steps_per_item < remaining.
pub(crate) fn items_certain_to_run(
    remaining: u64,
    max_steps_per_item: u64,
    available: usize,
) -> usize {
    if remaining == 0 {
        return 0;
    }
    let n = remaining.div_ceil(max_steps_per_item.max(1));
    usize::try_from(n).unwrap_or(usize::MAX).min(available)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn certain_items_follow_the_cap_rule() {
        // 250 steps left, items of at most 100 steps: items 0, 1, 2 start below the cap.
        assert_eq!(items_certain_to_run(250, 100, 10), 3);
        assert_eq!(items_certain_to_run(200, 100, 10), 2);
        assert_eq!(items_certain_to_run(1, 100, 10), 1);
        assert_eq!(items_certain_to_run(0, 100, 10), 0);
        assert_eq!(items_certain_to_run(10_000, 100, 10), 10);
    }
}
