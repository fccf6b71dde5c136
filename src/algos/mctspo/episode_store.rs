//! The episodes that candidates are computed on. A candidate's magnitude is computed on
//! its parent's own episode when widening first takes it (docs/algorithms.md §2.7), which
//! may be long after the parent's rollout, so the parent's observations and actions are
//! kept here until its candidates are used up (a refill then runs a new episode).
//!
//! The store is bounded in bytes: the least recently used episode is dropped first, and a
//! dropped one is reproduced by rolling the parent's policy out again, uncharged (a
//! task's initial state is fixed and its dynamics deterministic, so the rerun is the same
//! episode bit for bit). The store changes speed only, never a result, and a checkpoint
//! saves none of it: a resumed run reruns what it needs.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use super::tree::NodeId;
use crate::algos::safe_mutation::ParentBatch;
use crate::rollout::Episode;

/// 512 MiB of episodes: every episode of a classic run at the paper's budget (100 steps,
/// at most 11 KiB each), the last 7,000 or so of a MuJoCo one.
pub(crate) const DEFAULT_EPISODE_BYTES: usize = 512 << 20;

/// A parent's stored steps: what safe mutation reads of its episode.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct StoredEpisode {
    obs: Vec<f32>,
    actions: Vec<f32>,
    steps: usize,
}

impl StoredEpisode {
    /// A copy of `ep`'s observations and actions.
    pub(crate) fn of(ep: &Episode) -> Self {
        let mut s = StoredEpisode::default();
        s.copy_from(ep);
        s
    }

    /// Overwrites this episode with `ep`'s, reusing the buffers.
    pub(crate) fn copy_from(&mut self, ep: &Episode) {
        self.obs.clear();
        self.obs.extend_from_slice(&ep.obs);
        self.actions.clear();
        self.actions.extend_from_slice(&ep.actions);
        self.steps = ep.len();
    }

    pub(crate) fn batch(&self) -> ParentBatch<'_> {
        ParentBatch::new(&self.obs, &self.actions, self.steps)
    }

    /// Heap bytes held (capacity).
    fn bytes(&self) -> usize {
        (self.obs.capacity() + self.actions.capacity()) * std::mem::size_of::<f32>()
    }
}

/// What the store did: `bench --what mctspo` reports it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EpisodeStoreStats {
    /// Candidates computed on a stored episode.
    pub(crate) hits: u64,
    /// Candidates whose parent's episode had been dropped and was rolled out again.
    pub reruns: u64,
    /// Episodes dropped to keep the bound.
    pub(crate) evicted: u64,
    /// The most bytes held at once.
    pub(crate) peak_bytes: usize,
}

/// A stored episode is shared: the window search hands it to the worker that computes a
/// candidate on it, which may outlive the entry.
struct Entry {
    episode: Arc<StoredEpisode>,
    last_used: u64,
}

/// The episodes of evaluated nodes, kept within a byte budget (least recently used dropped first), for the safe mutation of their children.
pub struct EpisodeStore {
    max_bytes: usize,
    bytes: usize,
    entries: HashMap<NodeId, Entry>,
    /// Use time -> node, oldest first: the eviction order.
    by_use: BTreeMap<u64, NodeId>,
    clock: u64,
    /// Buffers of dropped episodes, reused by the next insertions.
    spare: Vec<StoredEpisode>,
    /// Hits, reruns and evictions so far.
    pub stats: EpisodeStoreStats,
}

/// Spare buffers kept for reuse; more would only hold memory.
const MAX_SPARE: usize = 8;

impl EpisodeStore {
    /// A store holding at most `max_bytes` of episodes (but always the newest one).
    pub fn new(max_bytes: usize) -> Self {
        EpisodeStore {
            max_bytes,
            bytes: 0,
            entries: HashMap::new(),
            by_use: BTreeMap::new(),
            clock: 0,
            spare: Vec::new(),
            stats: EpisodeStoreStats::default(),
        }
    }

    /// Episodes held.
    pub fn len(&self) -> usize {
        self.entries.len()
    }
    /// Whether no episode is held.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
    /// Bytes the held episodes take, as the budget counts them.
    pub fn bytes(&self) -> usize {
        self.bytes
    }

    /// An empty episode buffer, reused from a dropped episode when there is one.
    pub(crate) fn spare_buffer(&mut self) -> StoredEpisode {
        self.spare.pop().unwrap_or_default()
    }

    /// Takes back a shared episode a worker read: its buffer is reused if no one else
    /// holds it.
    pub(crate) fn give_back(&mut self, episode: Arc<StoredEpisode>) {
        if self.spare.len() < MAX_SPARE
            && let Ok(buffer) = Arc::try_unwrap(episode)
        {
            self.spare.push(buffer);
        }
    }

    /// Stores a copy of `ep` as `node`'s episode (replacing any older one).
    pub(crate) fn insert_copy(&mut self, node: NodeId, ep: &Episode) {
        let mut stored = self.spare_buffer();
        stored.copy_from(ep);
        self.insert(node, stored);
    }

    /// Stores `episode` as `node`'s episode (replacing any older one), then drops the
    /// least recently used others while the bound is exceeded.
    pub(crate) fn insert(&mut self, node: NodeId, episode: StoredEpisode) {
        self.remove(node);
        self.clock += 1;
        self.bytes += episode.bytes();
        self.by_use.insert(self.clock, node);
        self.entries.insert(node, Entry { episode: Arc::new(episode), last_used: self.clock });
        while self.bytes > self.max_bytes && self.entries.len() > 1 {
            let (_, oldest) = self.by_use.pop_first().expect("one entry per use time");
            let entry = self.entries.remove(&oldest).expect("listed entries are present");
            self.release(entry);
            self.stats.evicted += 1;
        }
        self.stats.peak_bytes = self.stats.peak_bytes.max(self.bytes);
    }

    /// `node`'s stored episode, marking it used.
    pub(crate) fn get(&mut self, node: NodeId) -> Option<&StoredEpisode> {
        self.get_shared(node).map(|e| &**e)
    }

    /// `node`'s stored episode as a shared handle (for a worker), marking it used.
    pub(crate) fn get_shared(&mut self, node: NodeId) -> Option<&Arc<StoredEpisode>> {
        let entry = self.entries.get_mut(&node)?;
        self.by_use.remove(&entry.last_used);
        self.clock += 1;
        entry.last_used = self.clock;
        self.by_use.insert(self.clock, node);
        Some(&entry.episode)
    }

    /// Drops `node`'s episode, if stored.
    pub(crate) fn remove(&mut self, node: NodeId) {
        if let Some(entry) = self.entries.remove(&node) {
            self.by_use.remove(&entry.last_used);
            self.release(entry);
        }
    }

    fn release(&mut self, entry: Entry) {
        self.bytes -= entry.episode.bytes();
        // A buffer a worker still reads is left to it.
        if self.spare.len() < MAX_SPARE
            && let Ok(buffer) = Arc::try_unwrap(entry.episode)
        {
            self.spare.push(buffer);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tree::{Tree, TreeAction};
    use super::*;

    fn episode(steps: usize, x: f32) -> Episode {
        let mut ep = Episode::default();
        ep.clear(2, 1);
        for t in 0..steps {
            ep.obs.extend_from_slice(&[x, t as f32]);
            ep.actions.push(-x);
            ep.rewards.push(0.0);
        }
        ep
    }

    /// Node ids are handed out by a tree only: the children 1, 2, 3 of a small one.
    fn node(i: u32) -> NodeId {
        let mut t = Tree::new(1, 0.0);
        let kids: Vec<NodeId> = (1..=3)
            .map(|seed| t.add_child(NodeId::ROOT, TreeAction { seed, magnitude: 0.0 }))
            .collect();
        kids[i as usize - 1]
    }

    #[test]
    fn a_stored_episode_reads_back_as_the_parent_batch() {
        let mut store = EpisodeStore::new(1 << 20);
        let ep = episode(3, 0.5);
        store.insert_copy(node(1), &ep);
        let b = store.get(node(1)).expect("stored").batch();
        assert_eq!((b.obs, b.actions, b.steps), (&ep.obs[..], &ep.actions[..], 3));
        assert!(store.get(node(2)).is_none());
    }

    #[test]
    fn the_least_recently_used_episode_goes_first_and_the_newest_always_stays() {
        let one = StoredEpisode::of(&episode(10, 1.0)).bytes();
        let mut store = EpisodeStore::new(2 * one);
        let (a, b, c) = (node(1), node(2), node(3));
        store.insert_copy(a, &episode(10, 1.0));
        store.insert_copy(b, &episode(10, 2.0));
        assert!(store.get(a).is_some(), "a used after b");
        store.insert_copy(c, &episode(10, 3.0));
        assert!(store.get(b).is_none(), "b was the least recently used");
        assert!(store.get(a).is_some() && store.get(c).is_some());
        assert_eq!((store.stats.evicted, store.bytes()), (1, 2 * one));
        // A bound below one episode still keeps the newest.
        let mut tiny = EpisodeStore::new(1);
        tiny.insert_copy(a, &episode(10, 1.0));
        tiny.insert_copy(b, &episode(10, 2.0));
        assert_eq!(tiny.len(), 1);
        assert!(tiny.get(b).is_some());
    }

    #[test]
    fn replacing_or_removing_an_episode_keeps_the_byte_count() {
        let mut store = EpisodeStore::new(1 << 20);
        let a = node(1);
        store.insert_copy(a, &episode(10, 1.0));
        let bytes = store.bytes();
        store.insert_copy(a, &episode(10, 2.0));
        assert_eq!((store.len(), store.bytes()), (1, bytes));
        assert_eq!(store.get(a).unwrap().batch().obs[0], 2.0);
        store.remove(a);
        assert_eq!((store.len(), store.bytes()), (0, 0));
        assert!(store.is_empty());
    }
}
