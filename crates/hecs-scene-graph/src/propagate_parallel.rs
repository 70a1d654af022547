//! The parallel fused pass of [`propagate_transforms`](super::propagate_transforms).
//!
//! Trees are independent, so a pass can walk several at once, provided each
//! thread can write its trees' nodes and no other. Safe Rust gets that from
//! disjoint pieces of the archetype columns and of the cache's arrays: a
//! [`ParPlan`] deals the trees, by root position, into chunks of about a
//! quarter of a thread's share of the nodes, and records the rows each
//! chunk covers in each node archetype. The plan applies when, in every
//! archetype, the chunks' row intervals follow each other up the column
//! without overlapping, which is what spawning tree after tree gives (roots
//! in one archetype, the other nodes in another, say). Each task then walks
//! its pieces in storage order, parents before children, with the same
//! checks, change test and arithmetic as the sequential fused walk; any
//! structural difference from the cache sends the pass to the relink or
//! the rebuild.
//!
//! The plan is built on the first parallel pass after a rebuild of the flat
//! order, and only once the order has survived a pass unchanged (a
//! hierarchy edited every frame is rebuilt every frame anyway).

use super::{
    Fused, NO_PARENT, NodeColumns, Row, TransformCache, WorldTransformA, node_step, refresh,
    same_node,
};
use crate::components::Link;
use crate::{Inherit, LocalTransform, Parent, WorldTransform};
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
    /// Root position of every node, reused.
    root: Vec<u32>,
    /// Nodes per tree (indexed by root position), then chunk per root.
    per_root: Vec<u32>,
}

impl ParPlan {
    /// The heap bytes the plan holds.
    pub(super) fn heap_bytes(&self) -> usize {
        use super::heap;
        heap(&self.pieces) + heap(&self.root) + heap(&self.per_root)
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
    fn rebuild(&mut self, cache: &Cache<'_>, threads: usize) {
        let parents = cache.parents;
        let n = parents.len();
        self.pieces.clear();
        self.usable = false;
        self.root.clear();
        self.per_root.clear();
        self.per_root.resize(n, 0);
        self.root.resize(n, NO_PARENT);
        for &k in cache.order {
            let p = parents[k as usize];
            let r = if p == NO_PARENT {
                k
            } else {
                self.root[p as usize]
            };
            self.root[k as usize] = r;
            if !cache.deferred[k as usize] {
                self.per_root[r as usize] += 1;
            }
        }
        // Deal the trees, by root position, into chunks of about `target`
        // nodes; `per_root` becomes the chunk of each root.
        let target = (n as u64).div_ceil(threads as u64 * 4).max(1);
        let (mut chunk, mut filled) = (0u32, 0u64);
        for k in 0..n {
            if self.root[k] != k as u32 {
                continue;
            }
            if filled >= target {
                chunk += 1;
                filled = 0;
            }
            filled += u64::from(self.per_root[k]);
            self.per_root[k] = chunk;
        }
        self.chunks = chunk as usize + 1;
        // Each chunk's interval in each archetype.
        let archetypes = cache.archetype_lens.len();
        let mut spans = vec![EMPTY; self.chunks * archetypes];
        for (k, &(a, row)) in cache.location.iter().enumerate() {
            if cache.deferred[k] {
                // Walked by the second pass, wherever it lies.
                continue;
            }
            let c = self.per_root[self.root[k] as usize] as usize;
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
    deferred: &'a [bool],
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
                deferred: &self.is_deferred[p0..p0 + len],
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
        let walked: Option<usize> = tasks
            .par_iter_mut()
            .map(|parts| walk(parts, world, trust))
            .reduce(|| Some(0), |a, b| Some(a? + b?));
        let task_count = tasks.len();
        let Some(updated) = walked else {
            drop((tasks, outs));
            self.forget_deferred();
            return Some(Fused::Mismatch);
        };
        drop((tasks, outs));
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
/// recomputed, so its `changed` entries are cleared.
fn stop(rest: &mut [Part<'_>], i: usize) -> Option<usize> {
    if let Some((part, later)) = rest.split_first_mut() {
        part.changed[i..].fill(false);
        for p in later {
            p.changed.fill(false);
        }
    }
    None
}

/// Walks one task's parts in storage order; `None` at the first structural
/// difference from the cache, with `changed` cleared from there on.
fn walk(parts: &mut [Part<'_>], world: &World, trust: bool) -> Option<usize> {
    let mut updated = 0;
    for current in 0..parts.len() {
        let (earlier, rest) = parts.split_at_mut(current);
        let part = &mut rest[0];
        for i in 0..part.locals.len() {
            if part.deferred[i] {
                // Another tree's node, or one whose parent comes later:
                // checked and walked by the second pass.
                continue;
            }
            let now_link = part.now_parents.map(|c| c[i].1);
            let row = Row::Id(part.ids[i], world);
            if !same_node(row, part.entities[i], now_link, part.parent_links[i]) {
                return stop(rest, i);
            }
            let local = &part.now_locals[i];
            let inherit = part.now_inherit.map_or_else(Inherit::default, |c| c[i]);
            let dirty = refresh(
                (&mut part.locals[i], &mut part.inherit[i], &part.worlds[i]),
                (local, inherit, &part.out[i]),
                trust,
            );
            let p = part.parents[i];
            // The parent is in this task: in this part (before `i`) or in
            // an earlier one (the plan makes sure of it). Read by reference
            // (see `WorldSink`).
            let earlier_part = if p == NO_PARENT || p >= part.position {
                None
            } else {
                let found = earlier
                    .iter()
                    .rposition(|e| p >= e.position && ((p - e.position) as usize) < e.worlds.len());
                if found.is_none() {
                    return stop(rest, i);
                }
                found
            };
            let parent: Option<(bool, &WorldTransformA)> = if p == NO_PARENT {
                None
            } else if let Some(e) = earlier_part {
                let e = &earlier[e];
                let j = (p - e.position) as usize;
                Some((e.changed[j], &e.worlds[j]))
            } else {
                let j = (p - part.position) as usize;
                Some((part.changed[j], &part.worlds[j]))
            };
            let parent = parent.map(|(changed, world)| (move || changed, move || world));
            let recomputed = node_step(dirty, parent, local, inherit);
            part.changed[i] = recomputed.is_some();
            if let Some(w) = recomputed {
                updated += 1;
                part.out[i] = w.into();
                part.worlds[i] = w;
            }
        }
    }
    Some(updated)
}
