//! The tracked pass of [`propagate_transforms`](super::propagate_transforms)
//! (docs/ARCHITECTURE.md, "Tracked mode").
//!
//! A tracked cache does not compare every node: the write paths mark what
//! they wrote in the cache's [`ChangeLog`], and a pass reads the marks,
//! checks each marked node against the cache (same entity, same row, same
//! parent link), and walks down from the nodes whose values changed, over
//! a children list derived from the flat order. The structure of the
//! `World` is guarded without marks in O(archetypes): the sentinel entity
//! (`World::clear`, another world) and the length of every node archetype
//! (a node spawned, despawned, or given or stripped of a component); and
//! every row the pass writes is checked first. Any doubt sends the pass to
//! the full, comparing path, which sees everything; so does every
//! `verify_every`-th pass, which also lists the nodes that changed without
//! a mark.

use super::{
    NO_PARENT, NodeColumns, PropagationStats, Row, TransformCache, node_step, refill, same_node,
};
use crate::changes::{ChangeLog, MIN_LIMIT};
use crate::{Inherit, LocalTransform, WorldTransform};
use hecs::{Entity, With, World};
use std::num::NonZeroU32;

/// The default of [`TransformCache::set_verify_interval`]: every 64th pass
/// in debug builds, never in release builds.
///
/// # Examples
///
/// ```
/// use std::num::NonZeroU32;
/// use hecs_scene_graph::DEFAULT_VERIFY_INTERVAL;
///
/// let expected = if cfg!(debug_assertions) { NonZeroU32::new(64) } else { None };
/// assert_eq!(DEFAULT_VERIFY_INTERVAL, expected);
/// ```
pub const DEFAULT_VERIFY_INTERVAL: Option<NonZeroU32> = if cfg!(debug_assertions) {
    NonZeroU32::new(64)
} else {
    None
};

/// A tracked pass leaves the frame to the full, comparing pass when the
/// marks, or the subtrees below the changed nodes, hold more than one node
/// in this many: the full pass streams the columns in storage order, which
/// beats walking down the hierarchy for a large part of the scene.
const FULL_PASS_FRACTION: usize = 4;

/// A walk of up to this many nodes is never left to the full pass (it
/// costs next to nothing, and keeps small scenes on the tracked path).
const MIN_WALK: usize = 64;

/// What a tracked cache keeps beside the comparing cache's arrays.
#[derive(Debug)]
pub(crate) struct Tracked {
    verify_every: Option<NonZeroU32>,
    /// Passes since the last verification.
    since_verify: u32,
    /// The marks this pass took from the log (the log gets the buffer
    /// back, emptied, at the next pass).
    marks: Vec<Entity>,
    /// Positions whose values changed, then in flat order.
    dirty: Vec<u32>,
    /// The positions whose `changed` flag is set, while `listed`; a full
    /// pass sets flags of its own, and the next tracked pass clears all.
    pub(crate) changed_list: Vec<u32>,
    pub(crate) listed: bool,
    /// The children of position `k`: `children[child_start[k]..child_start[k + 1]]`.
    child_start: Vec<u32>,
    children: Vec<u32>,
    /// Each position's place in the flat order.
    rank: Vec<u32>,
    /// The number of nodes in each position's subtree, itself included.
    size: Vec<u32>,
    /// The rebuild stamp the three arrays above were derived for.
    built_for: u64,
    stack: Vec<u32>,
    /// The last verification's nodes that changed without a mark.
    unmarked: Vec<Entity>,
    /// This pass verified.
    verified: bool,
}

impl Tracked {
    fn new() -> Self {
        Self {
            verify_every: DEFAULT_VERIFY_INTERVAL,
            since_verify: 0,
            marks: Vec::new(),
            dirty: Vec::new(),
            changed_list: Vec::new(),
            listed: false,
            child_start: Vec::new(),
            children: Vec::new(),
            rank: Vec::new(),
            size: Vec::new(),
            built_for: 0,
            stack: Vec::new(),
            unmarked: Vec::new(),
            verified: false,
        }
    }

    /// Derives the children lists and the ranks from `topology`.
    fn derive(&mut self, topology: &super::Topology, stamp: u64) {
        if self.built_for == stamp {
            return;
        }
        let parents = topology.parents();
        let n = parents.len();
        refill(&mut self.child_start, n + 1, 0);
        for &p in parents.iter().filter(|&&p| p != NO_PARENT) {
            self.child_start[p as usize + 1] += 1;
        }
        for k in 0..n {
            self.child_start[k + 1] += self.child_start[k];
        }
        // `rank` serves as the fill cursor first.
        refill(&mut self.rank, n, 0);
        refill(&mut self.children, self.child_start[n] as usize, 0);
        for (k, &p) in parents.iter().enumerate().filter(|&(_, &p)| p != NO_PARENT) {
            let p = p as usize;
            let at = self.child_start[p] + self.rank[p];
            self.children[at as usize] = k as u32;
            self.rank[p] += 1;
        }
        for (r, &k) in topology.order().iter().enumerate() {
            self.rank[k as usize] = r as u32;
        }
        refill(&mut self.size, n, 1);
        for &k in topology.order().iter().rev() {
            let p = parents[k as usize];
            if p != NO_PARENT {
                self.size[p as usize] += self.size[k as usize];
            }
        }
        self.built_for = stamp;
    }

    /// At most how many nodes the dirty ones take along (a subtree below
    /// another dirty node counts twice).
    fn reach(&self) -> usize {
        self.dirty
            .iter()
            .map(|&k| self.size[k as usize] as usize)
            .sum()
    }
}

impl TransformCache {
    /// Switches tracked mode on or off (off by default).
    ///
    /// In tracked mode a pass does not compare every node with the cache:
    /// it costs O(1) plus the marked nodes plus the subtrees it recomputes.
    /// The node operations ([`NodeMut`](crate::NodeMut)), the hierarchy
    /// edits ([`SceneGraphExt`](crate::SceneGraphExt)), the animation
    /// system and the loaders mark what they write; **a `LocalTransform`
    /// or `Inherit` written through a plain `hecs` query or `World::get` is
    /// the caller's to mark** with [`mark_changed`](crate::mark_changed),
    /// else the pass does not see it until the next verification
    /// ([`set_verify_interval`](Self::set_verify_interval)), which reports
    /// it by entity ([`unmarked_nodes`](Self::unmarked_nodes)).
    ///
    /// Structural changes need no mark: `World::clear`, a switch to another
    /// world, and any spawn, despawn or component change that changes the
    /// length of a node archetype are seen in O(archetypes) and answered
    /// with a full pass, and every row the pass writes is checked first
    /// (rows hecs moved without a length change send the pass to a
    /// rebuild). What it cannot see is a node spawned by a plain
    /// `World::spawn` while a plain `World::despawn` kept its archetype's
    /// length: spawn nodes with the API, which marks, or call
    /// `mark_changed` on the new node. A hand write of a `WorldTransform`
    /// is not seen either (as with
    /// [`trust_world_transforms`](Self::trust_world_transforms)).
    ///
    /// Like a trusting cache, a tracked cache keeps one entity in the
    /// world ([`sentinel`](Self::sentinel)), which holds its log.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{mark_changed, propagate_transforms, LocalTransform, SceneGraphExt, TransformCache, WorldTransform};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// cache.track_changes(true);
    /// cache.set_verify_interval(None);
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// propagate_transforms(&mut world, &mut cache);
    /// world.get::<&mut LocalTransform>(node)?.translation = Vec3::X;
    /// propagate_transforms(&mut world, &mut cache); // not marked: not seen
    /// assert_eq!(world.get::<&WorldTransform>(node)?.translation, Vec3::ZERO);
    /// mark_changed(&mut world, node);
    /// propagate_transforms(&mut world, &mut cache);
    /// assert_eq!(world.get::<&WorldTransform>(node)?.translation, Vec3::X);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn track_changes(&mut self, on: bool) {
        match (on, self.tracked.is_some()) {
            (true, false) => self.tracked = Some(Box::new(Tracked::new())),
            (false, true) => self.tracked = None,
            _ => {}
        }
    }

    /// Whether the cache is in tracked mode ([`track_changes`](Self::track_changes)).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::TransformCache;
    ///
    /// let mut cache = TransformCache::new();
    /// assert!(!cache.tracks_changes());
    /// cache.track_changes(true);
    /// assert!(cache.tracks_changes());
    /// cache.track_changes(false);
    /// assert!(!cache.tracks_changes());
    /// ```
    #[must_use]
    pub fn tracks_changes(&self) -> bool {
        self.tracked.is_some()
    }

    /// In tracked mode, makes every `passes`-th pass a full, comparing
    /// one that also lists the nodes whose `LocalTransform` or `Inherit`
    /// changed without a mark ([`unmarked_nodes`](Self::unmarked_nodes),
    /// [`PropagationStats::unmarked`]); `None` never verifies. The default
    /// is [`DEFAULT_VERIFY_INTERVAL`]: every 64th pass in debug builds,
    /// never in release builds. Does nothing outside tracked mode.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache, WorldTransform};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// cache.track_changes(true);
    /// cache.set_verify_interval(std::num::NonZeroU32::new(1)); // every pass verifies
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// propagate_transforms(&mut world, &mut cache);
    /// world.get::<&mut LocalTransform>(node)?.translation = Vec3::X; // not marked
    /// assert_eq!(propagate_transforms(&mut world, &mut cache).unmarked, 1);
    /// assert_eq!(world.get::<&WorldTransform>(node)?.translation, Vec3::X);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_verify_interval(&mut self, passes: Option<NonZeroU32>) {
        if let Some(t) = &mut self.tracked {
            t.verify_every = passes;
        }
    }

    /// The nodes the last verification of a tracked cache found changed
    /// without a mark (empty outside tracked mode).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// cache.track_changes(true);
    /// cache.set_verify_interval(std::num::NonZeroU32::new(1));
    /// world.spawn_node(LocalTransform::IDENTITY);
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// propagate_transforms(&mut world, &mut cache);
    /// world.get::<&mut LocalTransform>(node)?.scale = Vec3::splat(2.0); // not marked
    /// propagate_transforms(&mut world, &mut cache);
    /// assert_eq!(cache.unmarked_nodes(), &[node]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn unmarked_nodes(&self) -> &[Entity] {
        self.tracked.as_ref().map_or(&[], |t| &t.unmarked)
    }

    /// Adds or removes the log on the sentinel as tracking is on or off;
    /// whether the log was there before this pass (so that its marks
    /// cover the time since the last pass).
    fn sync_log(&mut self, world: &mut World) -> bool {
        let Some((s, _)) = self.sentinel else {
            return false;
        };
        let has = world.entity(s).is_ok_and(|r| r.has::<ChangeLog>());
        match (self.tracked.is_some(), has) {
            (true, false) => {
                let _ = world.insert_one(s, ChangeLog::new());
                false
            }
            (false, true) => {
                let _ = world.remove_one::<ChangeLog>(s);
                false
            }
            (tracked, _) => tracked,
        }
    }

    /// The pass of a tracked cache, or `None` when the full pass must run
    /// (outside tracked mode, on a verification pass, and whenever the
    /// marks or the guards cannot vouch for the cache).
    pub(super) fn tracked_pass(&mut self, world: &mut World) -> Option<PropagationStats> {
        let logged = self.sync_log(world);
        let mut t = self.tracked.take()?;
        let stats = self.tracked_pass_with(&mut t, world, logged);
        self.tracked = Some(t);
        stats
    }

    fn tracked_pass_with(
        &mut self,
        t: &mut Tracked,
        world: &mut World,
        logged: bool,
    ) -> Option<PropagationStats> {
        let overflowed = !logged || self.take_marks(t, world);
        t.verified = t
            .verify_every
            .is_some_and(|n| t.since_verify + 1 >= n.get());
        if t.verified {
            t.since_verify = 0;
            t.unmarked.clear();
            // After an overflow the marks are gone: every change would
            // look unmarked. The full pass sees them all anyway.
            if !overflowed {
                self.find_unmarked(t, world);
            }
            return None;
        }
        t.since_verify += 1;
        let trusted = self.sentinel_held && self.rebuilds != 0 && self.same_archetypes(world);
        if overflowed || !trusted {
            return None;
        }
        // Marks that reach a large part of the scene are cheaper to find
        // by the comparing pass's stream than by a walk.
        let most = (self.entities.len() / FULL_PASS_FRACTION).max(MIN_WALK);
        if t.marks.len() > most {
            return None;
        }
        let world: &World = world;
        let mut columns = NodeColumns::borrow(world)?;
        self.find_dirty(t, world, &columns)?;
        t.derive(&self.topology, self.rebuilds);
        if t.reach() > most {
            return None;
        }
        self.take_values(t, &columns);
        let Some(updated) = self.walk_dirty(t, world, &mut columns) else {
            // A walked node's row holds another entity now (hecs moved
            // rows: a component added and removed, a despawn and a spawn,
            // between two passes): what was written went to the right
            // rows, but the cache no longer knows where the rest is.
            drop(columns);
            self.clear();
            return None;
        };
        self.stable = true;
        self.last_updated = updated;
        Some(self.stats(false, updated))
    }

    /// Moves the log's marks into `t.marks`; whether they cannot be
    /// trusted (the log overflowed, or is gone).
    fn take_marks(&self, t: &mut Tracked, world: &mut World) -> bool {
        t.marks.clear();
        let Some((s, _)) = self.sentinel else {
            return true;
        };
        let Ok(mut log) = world.get::<&mut ChangeLog>(s) else {
            return true;
        };
        std::mem::swap(&mut log.entities, &mut t.marks);
        log.limit = self.entities.len().max(MIN_LIMIT);
        std::mem::take(&mut log.overflowed)
    }

    /// Checks every marked entity against the cache and lists the nodes
    /// whose values changed in `t.dirty`; `None` at the first structural
    /// difference (a new node, a dead one, another row or parent link).
    /// Changes nothing.
    fn find_dirty(&self, t: &mut Tracked, world: &World, columns: &NodeColumns<'_>) -> Option<()> {
        t.dirty.clear();
        for &e in &t.marks {
            let Some(k) = self.slot(e) else {
                let node = world
                    .entity(e)
                    .is_ok_and(|r| r.has::<LocalTransform>() && r.has::<WorldTransform>());
                if node {
                    return None;
                }
                continue;
            };
            if !self.row_holds(k, world, columns) {
                return None;
            }
            let (local, inherit) = columns.values(self.location[k]);
            if *local != self.locals[k] || inherit != self.inherit[k] {
                t.dirty.push(k as u32);
            }
        }
        Some(())
    }

    /// Whether the storage row the cache has for position `k` still holds
    /// its node, alive, with the parent link it had: the structure check
    /// of every fused walk.
    #[inline]
    fn row_holds(&self, k: usize, world: &World, columns: &NodeColumns<'_>) -> bool {
        let (a, row) = self.location[k];
        let (a, row) = (a as usize, row as usize);
        let link = columns.parents[a].as_ref().map(|c| c[row].1);
        columns.archetypes[a].ids().get(row).is_some_and(|&id| {
            same_node(
                Row::Id(id, world),
                self.entities[k],
                link,
                self.parent_links[k],
            )
        })
    }

    /// Takes the dirty nodes' values into the cache.
    fn take_values(&mut self, t: &Tracked, columns: &NodeColumns<'_>) {
        for &k in &t.dirty {
            let k = k as usize;
            let (local, inherit) = columns.values(self.location[k]);
            (self.locals[k], self.inherit[k]) = (*local, inherit);
        }
    }

    /// Recomputes the dirty nodes and their descendants, parents first,
    /// walking down the children lists with the per-node step of every
    /// pass, each node's row checked before it is written; returns how
    /// many were recomputed, or `None` at a row that holds another entity.
    fn walk_dirty(
        &mut self,
        t: &mut Tracked,
        world: &World,
        columns: &mut NodeColumns<'_>,
    ) -> Option<usize> {
        if t.listed {
            for &k in &t.changed_list {
                self.changed[k as usize] = false;
            }
        } else {
            self.changed.fill(false);
        }
        t.changed_list.clear();
        t.listed = true;
        let rank = &t.rank;
        t.dirty.sort_unstable_by_key(|&k| rank[k as usize]);
        let parents = self.topology.parents();
        for &top in &t.dirty {
            if self.changed[top as usize] {
                // Recomputed below an ancestor, with its new values.
                continue;
            }
            t.stack.push(top);
            while let Some(i) = t.stack.pop() {
                let i = i as usize;
                // (`find_dirty` checked the top.)
                if i != top as usize && !self.row_holds(i, world, columns) {
                    t.stack.clear();
                    return None;
                }
                let p = parents[i];
                let parent = (p != NO_PARENT).then_some((|| true, || &self.worlds[p as usize]));
                let Some(w) = node_step(true, parent, &self.locals[i], self.inherit[i]) else {
                    continue;
                };
                self.poison += w.finite_probe();
                let (a, row) = self.location[i];
                columns.outs[a as usize][row as usize] = w.into();
                self.worlds[i] = w;
                self.changed[i] = true;
                t.changed_list.push(i as u32);
                let (from, to) = (t.child_start[i] as usize, t.child_start[i + 1] as usize);
                // Last child first on the stack, so that the walk visits
                // the children in order: a scene spawned depth first is
                // then walked up its columns, as the prefetchers like.
                t.stack.extend(t.children[from..to].iter().rev());
            }
        }
        Some(t.changed_list.len())
    }

    /// A verification: lists in `t.unmarked` the nodes whose
    /// `LocalTransform` or `Inherit` differ from the cache's copy and were
    /// not marked (when the structure is as the cache has it; otherwise
    /// the full pass rebuilds, and an unmarked edit cannot be told from a
    /// new node).
    fn find_unmarked(&self, t: &mut Tracked, world: &mut World) {
        if self.rebuilds == 0 || !self.same_archetypes(world) {
            return;
        }
        t.marks.sort_unstable();
        let nodes =
            world.query_mut::<With<(Entity, &LocalTransform, Option<&Inherit>), &WorldTransform>>();
        for (k, (e, local, inherit)) in nodes.into_iter().enumerate() {
            if self.entities.get(k) != Some(&e) {
                return;
            }
            let inherit = inherit.copied().unwrap_or_default();
            let changed = *local != self.locals[k] || inherit != self.inherit[k];
            if changed && t.marks.binary_search(&e).is_err() {
                t.unmarked.push(e);
            }
        }
    }

    /// After a full pass of a tracked cache: its `changed` flags are not
    /// listed, and the log starts afresh.
    pub(super) fn end_full_pass(&mut self, world: &mut World) -> usize {
        let Some(t) = &mut self.tracked else {
            return 0;
        };
        t.listed = false;
        if let Some((s, _)) = self.sentinel
            && let Ok(mut log) = world.get::<&mut ChangeLog>(s)
        {
            log.entities.clear();
            log.overflowed = false;
            log.limit = self.entities.len().max(MIN_LIMIT);
        }
        if t.verified { t.unmarked.len() } else { 0 }
    }

    /// Records that `refresh_subtree` set the `changed` flag of position
    /// `k`.
    pub(super) fn note_refreshed(&mut self, k: usize) {
        if let Some(t) = &mut self.tracked
            && t.listed
        {
            t.changed_list.push(k as u32);
        }
    }
}
