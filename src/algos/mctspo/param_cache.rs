//! A bounded cache of hot nodes' parameters, so no iteration replays the whole seed
//! chain from the root: the evaluator rebuilds a node from its deepest cached ancestor.
//! Least-recently-used entries are evicted; the bound is in bytes.
//!
//! The policy fold makes every route bit-identical (docs/design.md §2), so the cache changes
//! speed only, never a result.

use std::collections::HashMap;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::tree::NodeId;

/// Which nodes the cache holds, slot by slot, and their use times: all a checkpoint
/// saves of it. The parameters are rebuilt from the nodes' seed chains on resume, so the
/// resumed cache evicts and hits exactly as the saved one would have.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct CacheOrder {
    owners: Vec<NodeId>,
    last_used: Vec<u64>,
    clock: u64,
}

pub(crate) struct ParamCache {
    num_params: usize,
    capacity: usize,
    /// Slot i's parameters, shared: the window search lends an entry to the worker that
    /// walks a route from it, and takes a worker's buffer in as an entry without a copy.
    slots: Vec<Arc<Vec<f32>>>,
    owner: Vec<NodeId>,
    last_used: Vec<u64>,
    slot_of: HashMap<NodeId, usize>,
    clock: u64,
}

impl ParamCache {
    /// A cache holding at most `max_bytes` of parameters (at least one entry).
    pub(crate) fn new(num_params: usize, max_bytes: usize) -> Self {
        let capacity = (max_bytes / (num_params.max(1) * std::mem::size_of::<f32>())).max(1);
        ParamCache {
            num_params,
            capacity,
            slots: Vec::new(),
            owner: Vec::new(),
            last_used: Vec::new(),
            slot_of: HashMap::new(),
            clock: 0,
        }
    }

    /// The slots' owners and use times.
    pub(crate) fn order(&self) -> CacheOrder {
        CacheOrder {
            owners: self.owner.clone(),
            last_used: self.last_used.clone(),
            clock: self.clock,
        }
    }

    /// A cache in the state `order` describes, each slot's parameters written by `fill`.
    /// Whether a saved cache order fits a cache of `max_bytes` over a tree of `nodes`
    /// nodes: at most the capacity, one time stamp per entry, distinct nodes in range.
    pub(crate) fn check_order(
        num_params: usize,
        max_bytes: usize,
        order: &CacheOrder,
        nodes: usize,
    ) -> Result<(), String> {
        let capacity = ParamCache::new(num_params, max_bytes).capacity;
        if order.owners.len() > capacity || order.last_used.len() != order.owners.len() {
            return Err(format!(
                "a parameter cache of {} entries ({} time stamps) where {capacity} fit",
                order.owners.len(),
                order.last_used.len()
            ));
        }
        let mut seen = std::collections::HashSet::with_capacity(order.owners.len());
        for o in &order.owners {
            if o.index() >= nodes || !seen.insert(o.index()) {
                return Err(format!("cache entry for node {} of {nodes}", o.index()));
            }
        }
        if order.last_used.iter().any(|&t| t > order.clock) {
            return Err("a cache time stamp after the cache's clock".into());
        }
        Ok(())
    }

    pub(crate) fn restore<E>(
        num_params: usize,
        max_bytes: usize,
        order: &CacheOrder,
        mut fill: impl FnMut(NodeId, &mut [f32]) -> Result<(), E>,
    ) -> Result<Self, E> {
        let mut cache = ParamCache::new(num_params, max_bytes);
        for (slot, &node) in order.owners.iter().enumerate() {
            let mut params = vec![0.0; num_params];
            fill(node, &mut params)?;
            cache.slots.push(Arc::new(params));
            cache.slot_of.insert(node, slot);
        }
        cache.owner = order.owners.clone();
        cache.last_used = order.last_used.clone();
        cache.clock = order.clock;
        Ok(cache)
    }

    #[cfg(test)]
    pub(crate) fn capacity(&self) -> usize {
        self.capacity
    }
    pub(crate) fn len(&self) -> usize {
        self.owner.len()
    }

    /// The cached parameters of `node`, marking it used.
    #[cfg(test)]
    pub(crate) fn get(&mut self, node: NodeId) -> Option<&[f32]> {
        self.get_shared(node).map(|p| &p[..])
    }

    /// As [`ParamCache::get`], the entry itself (to lend to another thread).
    pub(crate) fn get_shared(&mut self, node: NodeId) -> Option<&Arc<Vec<f32>>> {
        let slot = *self.slot_of.get(&node)?;
        self.clock += 1;
        self.last_used[slot] = self.clock;
        Some(&self.slots[slot])
    }

    pub(crate) fn contains(&self, node: NodeId) -> bool {
        self.slot_of.contains_key(&node)
    }

    /// The slot `node` goes into: its own, a new one while there is room, or the least
    /// recently used one's (evicted). `None`: a new slot, to be pushed.
    fn slot_for(&mut self, node: NodeId) -> Option<usize> {
        self.clock += 1;
        if let Some(&s) = self.slot_of.get(&node) {
            return Some(s);
        }
        if self.owner.len() < self.capacity {
            self.owner.push(node);
            self.last_used.push(self.clock);
            self.slot_of.insert(node, self.owner.len() - 1);
            return None;
        }
        let (s, _) =
            self.last_used.iter().enumerate().min_by_key(|&(_, t)| *t).expect("capacity >= 1");
        self.slot_of.remove(&self.owner[s]);
        self.owner[s] = node;
        self.slot_of.insert(node, s);
        Some(s)
    }

    /// Stores a copy of `params` for `node`, evicting the least recently used entry when
    /// full.
    pub(crate) fn insert(&mut self, node: NodeId, params: &[f32]) {
        debug_assert_eq!(params.len(), self.num_params);
        match self.slot_for(node) {
            None => self.slots.push(Arc::new(params.to_vec())),
            Some(s) => {
                self.last_used[s] = self.clock;
                match Arc::get_mut(&mut self.slots[s]) {
                    Some(entry) => entry.copy_from_slice(params),
                    None => self.slots[s] = Arc::new(params.to_vec()),
                }
            }
        }
    }

    /// Stores `params` itself for `node` (as [`ParamCache::insert`], without the copy),
    /// and gives back the evicted or replaced entry's buffer when no one else holds it.
    pub(crate) fn insert_owned(&mut self, node: NodeId, params: Vec<f32>) -> Option<Vec<f32>> {
        debug_assert_eq!(params.len(), self.num_params);
        match self.slot_for(node) {
            None => {
                self.slots.push(Arc::new(params));
                None
            }
            Some(s) => {
                self.last_used[s] = self.clock;
                let old = std::mem::replace(&mut self.slots[s], Arc::new(params));
                Arc::try_unwrap(old).ok()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(tree: &mut super::super::tree::Tree, n: usize) -> Vec<NodeId> {
        (0..n)
            .map(|i| {
                tree.add_child(
                    NodeId::ROOT,
                    super::super::tree::TreeAction { seed: i as u32, magnitude: 1.0 },
                )
            })
            .collect()
    }

    #[test]
    fn evicts_the_least_recently_used() {
        let mut t = super::super::tree::Tree::new(1, 0.0);
        let ids = id(&mut t, 3);
        let mut c = ParamCache::new(2, 2 * 2 * 4);
        assert_eq!(c.capacity(), 2);
        c.insert(ids[0], &[0.0, 0.5]);
        c.insert(ids[1], &[1.0, 1.5]);
        assert_eq!(c.get(ids[0]), Some(&[0.0, 0.5][..]));
        c.insert(ids[2], &[2.0, 2.5]); // evicts ids[1], the least recently used
        assert!(c.get(ids[1]).is_none());
        assert_eq!(c.get(ids[0]), Some(&[0.0, 0.5][..]));
        assert_eq!(c.get(ids[2]), Some(&[2.0, 2.5][..]));
        c.insert(ids[2], &[3.0, 3.5]);
        assert_eq!(c.get(ids[2]), Some(&[3.0, 3.5][..]));
        assert_eq!(c.len(), 2);
    }

    #[test]
    fn an_owned_insert_evicts_as_a_copy_does_and_gives_the_buffer_back() {
        let mut t = super::super::tree::Tree::new(1, 0.0);
        let ids = id(&mut t, 4);
        let (mut copied, mut owned) = (ParamCache::new(2, 16), ParamCache::new(2, 16));
        let mut given_back = Vec::new();
        for (k, &n) in [ids[0], ids[1], ids[0], ids[2], ids[3], ids[2]].iter().enumerate() {
            let params = [k as f32, -(k as f32)];
            copied.insert(n, &params);
            given_back.extend(owned.insert_owned(n, params.to_vec()));
            let _ = (copied.get(ids[0]), owned.get(ids[0]));
        }
        assert_eq!(copied.order(), owned.order());
        for &n in &ids {
            assert_eq!(copied.get(n), owned.get(n));
        }
        // Replacing ids[0] twice and evicting twice: four buffers let go of, none held.
        assert_eq!(given_back.len(), 4);
        // An entry a worker still holds is not given back: it is its holder's now.
        let held = Arc::clone(owned.get_shared(ids[2]).unwrap());
        assert!(owned.insert_owned(ids[2], vec![9.0, 9.0]).is_none());
        assert_eq!(held[..], [5.0, -5.0]);
    }
}
