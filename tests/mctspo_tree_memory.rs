//! Pins what a tree node costs: the tree's own accounting of its heap
//! (`Tree::heap_bytes`) matches what a counting allocator sees, and stays under 200 bytes
//! a node after 50,000 iterations of the real search code. (One test only: the counter is
//! process-wide.)

use std::alloc::System;

use mctspo::algos::mctspo::bench::SyntheticEvaluator;
use mctspo::algos::mctspo::search::{SearchParams, SearchScratch, iterate};
use mctspo::algos::mctspo::tree::Tree;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

#[test]
fn a_node_costs_under_200_heap_bytes() {
    let mut ev = SyntheticEvaluator::new(3);
    let mut scratch = SearchScratch::default();
    let params = SearchParams { k: 0.5, alpha: 0.5, c: 1.414 };
    // Warm the scratch buffers so only the tree grows below.
    let mut warm = Tree::new(4, 0.0);
    for _ in 0..100 {
        iterate(&mut warm, &params, &mut ev, &mut scratch).unwrap();
    }
    let region = Region::new(GLOBAL);
    let mut tree = Tree::new(4, 0.0);
    for _ in 0..50_000 {
        iterate(&mut tree, &params, &mut ev, &mut scratch).unwrap();
    }
    let c = region.change();
    // stats_alloc books a realloc's growth under bytes_allocated already.
    let held = c.bytes_allocated as isize - c.bytes_deallocated as isize;
    // The search scratch may have grown a little further (a deeper path).
    let slack = 64 * 1024;
    assert!(
        (held - tree.heap_bytes() as isize).abs() < slack,
        "allocator {held}, tree {}",
        tree.heap_bytes()
    );
    let per_node = tree.heap_bytes() as f64 / tree.len() as f64;
    assert!(per_node <= 200.0, "{per_node} bytes per node");
    assert_eq!(tree.len(), 50_000);
}
