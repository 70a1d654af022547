//! The parallel fused pass of [`propagate_transforms`](super::propagate_transforms).
//!
//! Trees are independent, so a pass can walk several at once, provided each
//! thread can write its trees' nodes and no other; and once a node is done,
//! so are its children's subtrees. Safe Rust gets that from disjoint pieces
//! of the archetype columns and of the cache's arrays: a [`ParPlan`] pins
//! the top of every tree bigger than a chunk (each node whose subtree holds
//! more than a chunk's share: one root with 100,000 children pins the
//! root), which the calling thread walks first; the rest falls into units,
//! whole small trees and the subtrees hanging from pinned nodes, which it
//! deals, by top position, into chunks of about a quarter of a thread's
//! share of the nodes, recording the rows each chunk covers in each node
//! archetype. Tasks read a pinned parent from their own pieces when it
//! lies there, else from the values the first walk left (`pinned_values`).
//! The plan applies when, in every
//! archetype, the chunks' row intervals follow each other up the column
//! without overlapping, which is what spawning tree after tree gives (roots
//! in one archetype, the other nodes in another, say), or subtree after
//! subtree under one root; when the cut trees' units interleave, whole
//! trees are dealt instead. Each task then walks
//! its pieces in storage order, parents before children, with the same
//! checks, change test and arithmetic as the sequential fused walk; any
//! structural difference from the cache sends the pass to the relink or
//! the rebuild.
//!
//! The plan is built on the first parallel pass after a rebuild of the flat
//! order, and only once the order has survived a pass unchanged (a
//! hierarchy edited every frame is rebuilt every frame anyway).

use super::{
    Flat, Fused, NO_PARENT, NodeColumns, ParentAt, Row, TransformCache, WorldTransformA, refill,
    same_node,
};
use crate::components::Link;
use crate::{Inherit, LocalTransform, Parent, WorldTransform};
use glam::Vec4;
use hecs::{Entity, World};
use rayon::prelude::*;
use smallvec::SmallVec;

/// Marks an empty interval.
const EMPTY: (u32, u32) = (u32::MAX, 0);

/// How the trees are dealt to tasks. Lives in the [`TransformCache`].
#[derive(Debug, Default)]
pub(super) struct ParPlan {
    /// The cache's rebuild count and the thread count it was made for.
    made_for: Option<(u64, usize)>,
    /// Whether the chunks' intervals follow each other in every archetype.
    usable: bool,
    /// Number of chunks.
    chunks: usize,
    /// Every piece, in storage (position) order.
    pieces: Vec<PieceSpan>,
    /// The unit of every node: the position of the top of the piece of
    /// its tree that goes to one task whole (the tree's root, or a child of
    /// a pinned node); [`NO_PARENT`] for pinned and deferred nodes. Reused.
    unit: Vec<u32>,
    /// Nodes per unit (indexed by its top's position), then its chunk;
    /// first the size of each node's subtree. Reused.
    per_unit: Vec<u32>,
    /// The pinned nodes, in position (parents-first) order: those whose
    /// subtree holds more than a chunk's share. They are walked on the
    /// calling thread before the tasks, whose units hang below them.
    pinned: Vec<u32>,
    /// Per position: a task passes over the node (deferred or pinned).
    skip: Vec<bool>,
    /// Each pinned node's position, `changed` and world transform after
    /// this pass's walk of them, for the tasks to read. Reused.
    pinned_values: Vec<(u32, bool, WorldTransformA)>,
}

impl ParPlan {
    /// The heap bytes the plan holds.
    pub(super) fn heap_bytes(&self) -> usize {
        use super::heap;
        heap(&self.pieces)
            + heap(&self.unit)
            + heap(&self.per_unit)
            + heap(&self.pinned)
            + heap(&self.skip)
            + heap(&self.pinned_values)
    }
}

/// Rows `lo..hi` of node archetype `archetype`, walked by chunk `chunk`.
#[derive(Clone, Copy, Debug)]
struct PieceSpan {
    chunk: u32,
    archetype: u32,
    lo: u32,
    hi: u32,
    /// Position of row `lo` in the cache's arrays.
    position: u32,
}

impl ParPlan {
    /// Deals the nodes out: with big trees cut below their tops if that
    /// gives a layout the tasks can split, else whole trees.
    fn rebuild(&mut self, cache: &Cache<'_>, threads: usize) {
        self.deal(cache, threads, true);
        if !self.usable && !self.pinned.is_empty() {
            self.deal(cache, threads, false);
        }
    }

    /// Pins the tops of big trees (if `pin`), groups the other nodes into
    /// units, deals the units into chunks and records the chunks' rows.
    fn deal(&mut self, cache: &Cache<'_>, threads: usize, pin: bool) {
        let parents = cache.parents;
        let n = parents.len();
        self.pieces.clear();
        self.usable = false;
        // Subtree sizes (a deferred node's subtree is deferred, and walked
        // by the second pass: it counts for nothing).
        refill(&mut self.per_unit, n, 0);
        for &k in cache.order.iter().rev() {
            if cache.deferred[k as usize] {
                continue;
            }
            self.per_unit[k as usize] += 1;
            let p = parents[k as usize];
            if p != NO_PARENT {
                self.per_unit[p as usize] += self.per_unit[k as usize];
            }
        }
        // A node whose subtree is bigger than a chunk's share is pinned
        // (its parent then is too); each other node belongs to the unit
        // topped by its highest ancestor that is not pinned.
        let target = (n as u64).div_ceil(threads as u64 * 4).max(1);
        self.pinned.clear();
        refill(&mut self.unit, n, NO_PARENT);
        refill(&mut self.skip, n, true);
        for &k in cache.order {
            let (k, p) = (k as usize, parents[k as usize]);
            if cache.deferred[k] {
                continue;
            }
            if pin && u64::from(self.per_unit[k]) > target {
                self.pinned.push(k as u32);
                continue;
            }
            self.skip[k] = false;
            self.unit[k] = match p {
                NO_PARENT => k as u32,
                p if self.unit[p as usize] == NO_PARENT => k as u32,
                p => self.unit[p as usize],
            };
        }
        // Parents first is position order for nodes that are not deferred.
        self.pinned.sort_unstable();
        // Deal the units, by top position, into chunks of about `target`
        // nodes; `per_unit` becomes the chunk of each unit's top.
        let (mut chunk, mut filled) = (0u32, 0u64);
        for k in 0..n {
            if self.unit[k] != k as u32 {
                continue;
            }
            if filled >= target {
                chunk += 1;
                filled = 0;
            }
            filled += u64::from(self.per_unit[k]);
            self.per_unit[k] = chunk;
        }
        self.chunks = chunk as usize + 1;
        // Each chunk's interval in each archetype.
        let archetypes = cache.archetype_lens.len();
        let mut spans = vec![EMPTY; self.chunks * archetypes];
        for (k, &(a, row)) in cache.location.iter().enumerate() {
            if self.skip[k] {
                // Walked before the tasks (pinned) or after them
                // (deferred), wherever it lies.
                continue;
            }
            let c = self.per_unit[self.unit[k] as usize] as usize;
            let s = &mut spans[c * archetypes + a as usize];
            s.0 = s.0.min(row);
            s.1 = s.1.max(row + 1);
        }
        let mut position = 0u32;
        for (a, &len) in cache.archetype_lens.iter().enumerate() {
            let mut frontier = 0;
            for c in 0..self.chunks {
                let (lo, hi) = spans[c * archetypes + a];
                if (lo, hi) == EMPTY {
                    continue;
                }
                if lo < frontier {
                    // Interleaved: the sequential walk takes this layout.
                    self.pieces.clear();
                    return;
                }
                frontier = hi;
                self.pieces.push(PieceSpan {
                    chunk: c as u32,
                    archetype: a as u32,
                    lo,
                    hi,
                    position: position + lo,
                });
            }
            position += len;
        }
        self.usable = self.chunks >= 2;
    }
}

/// The parts of a [`TransformCache`] the plan is made from.
struct Cache<'a> {
    parents: &'a [u32],
    order: &'a [u32],
    deferred: &'a [bool],
    location: &'a [(u32, u32)],
    archetype_lens: &'a [u32],
}

/// One task's piece: positions `position..position + len` of the cache's
/// arrays, rows `lo..` of one archetype's columns.
struct Part<'a> {
    position: u32,
    entities: &'a [Entity],
    parent_links: &'a [Option<Link>],
    parents: &'a [u32],
    /// Nodes another pass walks (pinned or deferred).
    skip: &'a [bool],
    locals: &'a mut [LocalTransform],
    inherit: &'a mut [Inherit],
    changed: &'a mut [bool],
    worlds: &'a mut [WorldTransformA],
    ids: &'a [u32],
    now_locals: &'a [LocalTransform],
    now_parents: Option<&'a [Parent]>,
    now_inherit: Option<&'a [Inherit]>,
    out: &'a mut [WorldTransform],
}

/// Skips `skip` elements of `v`, then cuts the next `len` off and returns
/// them; `v` keeps what follows.
fn cut<'a, T>(v: &mut &'a mut [T], skip: usize, len: usize) -> &'a mut [T] {
    let rest = std::mem::take(v);
    let (_, rest) = rest.split_at_mut(skip);
    let (mine, rest) = rest.split_at_mut(len);
    *v = rest;
    mine
}

impl TransformCache {
    /// The fused pass over rayon's current pool, or `None` when it does not
    /// apply (one thread, few nodes, an order too far from storage order
    /// for the fused walk, an order just rebuilt, a layout the plan cannot
    /// split); the caller then runs the sequential walk.
    pub(super) fn fused_parallel(&mut self, world: &mut World) -> Option<Fused> {
        let threads = rayon::current_num_threads();
        let n = self.entities.len();
        if threads < 2
            || n < self.min_parallel_nodes.0.max(1)
            || !self.fusable
            || !self.stable
            || !self.same_archetypes(world)
        {
            return None;
        }
        if self.par.made_for != Some((self.rebuilds, threads)) {
            let cache = Cache {
                parents: self.topology.parents(),
                order: self.topology.order(),
                deferred: &self.is_deferred,
                location: &self.location,
                archetype_lens: &self.archetype_lens,
            };
            self.par.rebuild(&cache, threads);
            self.par.made_for = Some((self.rebuilds, threads));
        }
        if !self.par.usable {
            return None;
        }
        let world: &World = world;
        // The tops of big trees first, on this thread; the tasks read
        // their results from `pinned_values`.
        let pinned = std::mem::take(&mut self.par.pinned);
        let top = self.walk_positions(world, &pinned);
        let mut pinned_values = std::mem::take(&mut self.par.pinned_values);
        pinned_values.clear();
        let walked = top.map_or_else(|m| m, |_| pinned.len());
        pinned_values.extend(
            pinned[..walked]
                .iter()
                .map(|&k| (k, self.changed[k as usize], self.worlds[k as usize])),
        );
        self.par.pinned = pinned;
        let Ok(top_updated) = top else {
            // Only what was walked keeps its `changed`.
            self.changed.fill(false);
            for &(k, changed, _) in &pinned_values {
                self.changed[k as usize] = changed;
            }
            self.par.pinned_values = pinned_values;
            return Some(Fused::Mismatch);
        };
        let mut columns = NodeColumns::borrow(world)?;
        let NodeColumns {
            archetypes,
            outs: out_guards,
            locals: local_guards,
            parents: parent_guards,
            inherit: inherit_guards,
        } = &mut columns;
        let mut outs: SmallVec<[(&mut [WorldTransform], u32); 8]> =
            out_guards.iter_mut().map(|g| (&mut **g, 0)).collect();

        // Cut every array along the pieces, in storage order.
        let mut locals = &mut self.locals[..];
        let mut inherit = &mut self.inherit[..];
        let mut changed = &mut self.changed[..];
        let mut worlds = &mut self.worlds[..];
        let mut at = 0;
        // Inline lists: a frame allocates nothing for them while the plan
        // has at most 16 chunks of at most 2 pieces (the standard scenes
        // have one piece a chunk).
        let mut tasks: SmallVec<[SmallVec<[Part<'_>; 2]>; 16]> =
            (0..self.par.chunks).map(|_| SmallVec::new()).collect();
        for piece in &self.par.pieces {
            let a = piece.archetype as usize;
            let (p0, len) = (piece.position as usize, (piece.hi - piece.lo) as usize);
            let rows = piece.lo as usize..piece.hi as usize;
            // The cache's arrays start at position `at` now.
            let skip = (piece.position - at) as usize;
            let part = Part {
                position: piece.position,
                entities: &self.entities[p0..p0 + len],
                parent_links: &self.parent_links[p0..p0 + len],
                parents: &self.topology.parents[p0..p0 + len],
                skip: &self.par.skip[p0..p0 + len],
                locals: cut(&mut locals, skip, len),
                inherit: cut(&mut inherit, skip, len),
                changed: cut(&mut changed, skip, len),
                worlds: cut(&mut worlds, skip, len),
                ids: &archetypes[a].ids()[rows.clone()],
                now_locals: &local_guards[a][rows.clone()],
                now_parents: parent_guards[a].as_ref().map(|c| &c[rows.clone()]),
                now_inherit: inherit_guards[a].as_ref().map(|c| &c[rows.clone()]),
                out: {
                    let (column, base) = &mut outs[a];
                    let mine = cut(column, (piece.lo - *base) as usize, len);
                    *base = piece.hi;
                    mine
                },
            };
            at = piece.position + piece.hi - piece.lo;
            tasks[piece.chunk as usize].push(part);
        }
        let trust = self.trust_pass;
        // The nodes updated, or `None` at a difference in any task (the
        // caller relinks or rebuilds, on this thread); summed without a
        // list of results.
        // (updated, finite probes) summed over the tasks.
        let walked: Option<(usize, Vec4)> = tasks
            .par_iter_mut()
            .map(|parts| walk(parts, &pinned_values, world, trust))
            .reduce(
                || Some((0, Vec4::ZERO)),
                |a, b| {
                    let (a, b) = (a?, b?);
                    Some((a.0 + b.0, a.1 + b.1))
                },
            );
        let task_count = tasks.len();
        drop((tasks, outs));
        self.par.pinned_values = pinned_values;
        let Some((updated, poison)) = walked else {
            self.forget_deferred();
            return Some(Fused::Mismatch);
        };
        let updated = updated + top_updated;
        self.poison += poison;
        drop(columns);
        let more = self.run_deferred(world);
        match more {
            Some(more) => {
                self.tasks = task_count;
                Some(Fused::Done(updated + more))
            }
            None => Some(Fused::Mismatch),
        }
    }
}

/// Ends a walk at node `i` of `rest[0]`: what it did not reach was not
/// recomputed, so its `changed` entries are cleared. Not those of the
/// nodes it passes over: a pinned node was walked before the tasks (its
/// flag must survive, for the fallback to recompute its children), and the
/// deferred ones are cleared by the caller.
fn stop(rest: &mut [Part<'_>], i: usize) -> Option<(usize, Vec4)> {
    if let Some((part, later)) = rest.split_first_mut() {
        clear_unskipped(&mut part.changed[i..], &part.skip[i..]);
        for p in later {
            clear_unskipped(p.changed, p.skip);
        }
    }
    None
}

fn clear_unskipped(changed: &mut [bool], skip: &[bool]) {
    for (c, &s) in changed.iter_mut().zip(skip) {
        *c &= s;
    }
}

/// Walks one task's parts in storage order, parents that are in none of
/// them read from `pinned` (position, `changed`, world transform, by
/// position): the nodes recomputed and the sum of their finite probes; `None` at
/// the first structural difference from the cache, with `changed` cleared
/// from there on.
fn walk(
    parts: &mut [Part<'_>],
    pinned: &[(u32, bool, WorldTransformA)],
    world: &World,
    trust: bool,
) -> Option<(usize, Vec4)> {
    let (mut updated, mut poison) = (0, Vec4::ZERO);
    for current in 0..parts.len() {
        let (earlier, rest) = parts.split_at_mut(current);
        let part = &mut rest[0];
        // Every slice of the part has its length (else the walk stops, and
        // the pass takes the sequential path): bound by the loop, the
        // indexing below checks nothing.
        let len = part.locals.len();
        let lens = [
            part.entities.len(),
            part.parent_links.len(),
            part.parents.len(),
            part.skip.len(),
            part.inherit.len(),
            part.changed.len(),
            part.worlds.len(),
            part.ids.len(),
            part.now_locals.len(),
            part.out.len(),
            part.now_parents.map_or(len, <[_]>::len),
            part.now_inherit.map_or(len, <[_]>::len),
        ];
        if lens.iter().any(|&l| l != len) {
            return stop(rest, 0);
        }
        let (position, now_parents, now_inherit) =
            (part.position, part.now_parents, part.now_inherit);
        let (entities, links, parents) = (part.entities, part.parent_links, part.parents);
        let (skip, ids, now_locals) = (part.skip, part.ids, part.now_locals);
        let out = &mut part.out[..len];
        let mut flat = Flat {
            locals: &mut part.locals[..len],
            inherit: &mut part.inherit[..len],
            worlds: &mut part.worlds[..len],
            changed: &mut part.changed[..len],
            trust_worlds: trust,
            poison: Vec4::ZERO,
        };
        for i in 0..len {
            if skip[i] {
                // Another unit's node, the top of a big tree (walked
                // before), or one whose parent comes later (walked after).
                continue;
            }
            let now_link = now_parents.map(|c| c[i].1);
            let row = Row::Id(ids[i], world);
            if !same_node(row, entities[i], now_link, links[i]) {
                return stop(rest, i);
            }
            let p = parents[i];
            // The parent is in this task's pieces (in this part, before
            // `i`, or an earlier one; a pinned parent lying there was
            // written before the tasks), else pinned (the plan makes sure
            // of it).
            // (One compare for the usual case, this part: `NO_PARENT`
            // lies past every part.)
            let parent = if p.wrapping_sub(position) < len as u32 {
                ParentAt::Here(p - position)
            } else if p == NO_PARENT {
                ParentAt::Root
            } else if let Some(e) = earlier
                .iter()
                .rfind(|e| p >= e.position && ((p - e.position) as usize) < e.worlds.len())
            {
                let j = (p - e.position) as usize;
                ParentAt::There(e.changed[j], &e.worlds[j])
            } else if let Ok(j) = pinned.binary_search_by_key(&p, |v| v.0) {
                ParentAt::There(pinned[j].1, &pinned[j].2)
            } else {
                return stop(rest, i);
            };
            let inherit = now_inherit.map_or_else(Inherit::default, |c| c[i]);
            if flat.step(i, parent, &now_locals[i], inherit, &mut out[i]) {
                updated += 1;
            }
        }
        poison += flat.poison;
    }
    Some((updated, poison))
}
