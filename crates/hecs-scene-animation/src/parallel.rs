//! The parallel path of [`sample_animations`](crate::sample_animations).
//!
//! Players are independent when no two drive the same node (a claim
//! allows one player per node), so they can be sampled at the same time,
//! provided each thread can write its players' nodes and no other. Safe
//! Rust gets that from disjoint pieces of the archetypes' `LocalTransform`
//! columns: a [`Plan`] records, per player, the (archetype, row) of every
//! node it drives, which gives it a row interval in each archetype it
//! touches. Players are taken in storage order and dealt into chunks, one
//! task each; a chunk owns, in every archetype, the interval covering its
//! players' intervals, and the chunks' intervals follow each other up the
//! column, so one `split_at_mut` per interval hands them out. Players
//! spawned with their rigs (the usual case) get compact intervals that
//! follow each other. A player whose nodes sit below a chunk already closed
//! (storage interleaved against player order) is left to the calling
//! thread, and so is every player that shares a node with another (copies
//! of a player), so that those are sampled in query order.
//!
//! The plan is rebuilt when the players or their bindings change (see
//! `AnimationPlayer::revision`). Every frame, each player's nodes are
//! checked against it (each row still holds that live entity) before the
//! player is sampled. A player that fails the check, or that the plan left
//! to the calling thread, is sampled after the tasks, on the calling thread
//! in query order, through the `World`'s view. No such player shares a node
//! with a task's player, so the order between the two groups does not
//! matter; `sample_player` does the same arithmetic either way, so the
//! results do not depend on the thread count.

use crate::library::{ClipId, ClipLibrary};
use crate::player::{AnimationPlayer, StateId};
use crate::systems::{Buffers, Counts, NodeAccess, SampleScratch, Skipped, sample_player};
use hecs::{Entity, World};
use hecs_scene_graph::{InitialTransform, LocalTransform};
use rayon::prelude::*;
use smallvec::SmallVec;

/// Marks "no place" in [`Plan`] tables.
const NONE: u32 = u32::MAX;

/// Rows `lo..hi` of archetype number `archetype` (its position in
/// `World::archetypes`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Span {
    archetype: u32,
    lo: u32,
    hi: u32,
}

/// Where the nodes of every player are stored, and how the players are
/// dealt out to threads. Lives in [`SampleScratch`].
#[derive(Debug, Default)]
pub(crate) struct Plan {
    /// (player entity, player revision) in query order: the plan is
    /// current while these match.
    key: Vec<(Entity, u64)>,
    /// Thread count the chunks were cut for.
    threads: usize,
    /// Per player (query order): its range in `places`.
    place_ranges: Vec<(u32, u32)>,
    /// Each player slot's node, with its (archetype, row): the node is
    /// kept here (it is the player's `targets` entry while the revision
    /// holds) so that the per-frame check reads one array.
    places: Vec<(Entity, u32, u32)>,
    /// Column-ordered chunks of players, one per task.
    chunks: Vec<Chunk>,
    /// The spans of each chunk, by archetype.
    chunk_spans: Vec<Span>,
    /// Players (query indices) of each chunk, in query order within it.
    chunk_players: Vec<u32>,
    /// Players (query indices) left to the calling thread.
    sequential: Vec<u32>,
    /// Entity id → (archetype, row), reused by rebuilds.
    place_of_id: Vec<(u32, u32)>,
    /// Entity id → the first player driving it, reused by rebuilds.
    owner: Vec<u32>,
    /// Per-task buffers and results, reused.
    tasks: Vec<TaskOut>,
    /// (query index, removed state) gathered from the tasks, reused.
    removed: Vec<(u32, (Entity, StateId, ClipId))>,
    spare: Spare,
}

/// One task's share: its ranges in `chunk_spans` and `chunk_players`.
#[derive(Clone, Copy, Debug)]
struct Chunk {
    spans: (u32, u32),
    players: (u32, u32),
}

/// A task's buffers and results.
#[derive(Debug, Default)]
struct TaskOut {
    buffers: Buffers,
    skipped: Skipped,
    /// Query index of the player of each `skipped.removed` entry.
    removed_by: Vec<u32>,
    counts: Counts,
    /// Players (query indices) that failed the check: sampled afterwards.
    redo: Vec<u32>,
    /// Where the slots of the player being sampled are.
    resolved: Vec<(u32, u32)>,
    /// How many players the task was dealt this frame.
    dealt: usize,
}

/// One task's piece of one archetype's `LocalTransform` column: rows
/// `base..base + locals.len()`.
#[derive(Debug)]
struct Part<'a> {
    archetype: u32,
    base: u32,
    locals: &'a mut [LocalTransform],
    initial: Option<&'a [InitialTransform]>,
    ids: &'a [u32],
}

/// A task's parts, with where each slot of the player being sampled is in
/// them: the [`NodeAccess`] of the parallel path.
struct Piece<'p, 'a> {
    parts: &'p mut [Part<'a>],
    /// (part, index in the part) of each slot, checked by [`resolve`].
    resolved: &'p [(u32, u32)],
    /// A slot had no place (cannot happen after `resolve`; kept so that
    /// nothing is ever reported wrongly).
    failed: bool,
}

impl NodeAccess for Piece<'_, '_> {
    #[inline]
    fn node(
        &mut self,
        slot: u32,
        _node: Entity,
    ) -> Option<(&mut LocalTransform, Option<&InitialTransform>)> {
        let found = self.resolved.get(slot as usize).and_then(|&(part, i)| {
            let p = self.parts.get_mut(part as usize)?;
            let initial = p.initial.and_then(|c| c.get(p.base as usize + i as usize));
            Some((p.locals.get_mut(i as usize)?, initial))
        });
        if found.is_none() {
            self.failed = true;
        }
        found
    }
}

/// Finds each of a player's nodes (at `places`, as the plan says) in the
/// task's `parts`, into `resolved`; `false` if one is not there (the row no
/// longer holds that live entity, or lies outside the task). Run before
/// sampling, in a loop of its own: the liveness check is a call, which in
/// the sampling loop would spill its vector registers.
fn resolve(
    parts: &[Part<'_>],
    places: &[(Entity, u32, u32)],
    world: &World,
    resolved: &mut Vec<(u32, u32)>,
) -> bool {
    resolved.clear();
    let mut part = 0;
    for &(node, archetype, row) in places {
        if parts.get(part).is_none_or(|p| p.archetype != archetype) {
            match parts.iter().position(|p| p.archetype == archetype) {
                Some(k) => part = k,
                None => return false,
            }
        }
        let p = &parts[part];
        let i = row.wrapping_sub(p.base);
        let here = (i as usize) < p.locals.len()
            && p.ids.get(row as usize) == Some(&node.id())
            && world.contains(node);
        if !here {
            return false;
        }
        resolved.push((part as u32, i));
    }
    true
}

/// What is left of one archetype's columns while the parts are cut.
struct Remaining<'a> {
    locals: Option<&'a mut [LocalTransform]>,
    /// Row of the first element of `locals`.
    base: u32,
    initial: Option<&'a [InitialTransform]>,
    ids: &'a [u32],
}

/// Samples on rayon's current pool when it has several threads and there is
/// enough to do; returns `false` (having done nothing) otherwise, and the
/// caller samples on its own thread.
pub(crate) fn sample(
    world: &mut World,
    library: &ClipLibrary,
    scratch: &mut SampleScratch,
    counts: &mut Counts,
) -> bool {
    let threads = rayon::current_num_threads();
    if threads < 2 {
        return false;
    }
    let world: &World = world;
    let mut query = world.query::<(Entity, &mut AnimationPlayer)>();
    // Counted before anything is collected: below the threshold (the usual
    // case for small scenes on a multi-thread pool) nothing is allocated.
    let nodes: usize = query.iter().map(|(_, p)| p.targets.len()).sum();
    if nodes < scratch.min_parallel_nodes.max(1) {
        return false;
    }
    let mut players = recycle(std::mem::take(&mut scratch.plan.spare.players));
    players.extend(query.iter().map(Some));
    let plan = &mut scratch.plan;
    let current = plan.threads == threads
        && plan.key.len() == players.len()
        && plan
            .key
            .iter()
            .zip(players.iter().flatten())
            .all(|(&(e, r), (pe, p))| e == *pe && r == p.revision);
    if !current {
        plan.rebuild(world, &players, threads);
    }

    // Column guards, by archetype number; the parts borrow from them. On
    // the stack (hecs's guards cannot be kept between frames): a world of
    // more archetypes than `GUARDS` allocates here.
    let mut local_guards: Guards<'_, hecs::ArchetypeColumnMut<'_, LocalTransform>> = world
        .archetypes()
        .map(|a| a.get::<&mut LocalTransform>())
        .collect();
    let initial_guards: Guards<'_, hecs::ArchetypeColumn<'_, InitialTransform>> = world
        .archetypes()
        .map(|a| a.get::<&InitialTransform>())
        .collect();
    let mut remaining: SmallVec<[Remaining<'_>; GUARDS]> = local_guards
        .iter_mut()
        .zip(&initial_guards)
        .zip(world.archetypes())
        .map(|((l, i), archetype)| Remaining {
            locals: l.as_mut().map(|g| &mut **g),
            base: 0,
            initial: i.as_ref().map(|g| &**g),
            ids: archetype.ids(),
        })
        .collect();

    // Cut the parts (each archetype's spans follow each other up the
    // column, chunk after chunk), and deal the players: one run of each
    // per chunk. A span that does not fit its archetype as it is now (it
    // shrank since the plan was built) sends the whole frame to the
    // caller, before anything was written.
    let mut parts = recycle(std::mem::take(&mut plan.spare.parts));
    let mut dealt = recycle(std::mem::take(&mut plan.spare.dealt));
    for span in &plan.chunk_spans {
        let Some(part) = cut(&mut remaining, span) else {
            plan.key.clear();
            plan.spare.players = recycle(players);
            plan.spare.parts = recycle(parts);
            plan.spare.dealt = recycle(dealt);
            return false;
        };
        parts.push(part);
    }
    plan.tasks.resize_with(plan.chunks.len(), TaskOut::default);
    for (chunk, out) in plan.chunks.iter().zip(&mut plan.tasks) {
        let before = dealt.len();
        for &i in &plan.chunk_players[chunk.players.0 as usize..chunk.players.1 as usize] {
            if let Some((e, p)) = players[i as usize].take() {
                dealt.push((i, e, p));
            }
        }
        out.dealt = dealt.len() - before;
    }
    let mut tasks = recycle(std::mem::take(&mut plan.spare.tasks));
    let (mut parts_left, mut dealt_left) = (&mut parts[..], &mut dealt[..]);
    for (chunk, out) in plan.chunks.iter().zip(&plan.tasks) {
        let (mine, rest) = parts_left.split_at_mut((chunk.spans.1 - chunk.spans.0) as usize);
        let (theirs, others) = dealt_left.split_at_mut(out.dealt);
        (parts_left, dealt_left) = (rest, others);
        tasks.push((mine, theirs));
    }
    scratch.tasks = tasks.len();
    let (place_ranges, places) = (&plan.place_ranges, &plan.places);
    tasks
        .par_iter_mut()
        .zip(plan.tasks.par_iter_mut())
        .for_each(|((parts, dealt), out)| {
            out.skipped.missing.clear();
            out.skipped.removed.clear();
            out.removed_by.clear();
            out.redo.clear();
            out.counts = Counts::default();
            for (i, entity, player) in dealt.iter_mut() {
                let (from, to) = place_ranges[*i as usize];
                let places = &places[from as usize..to as usize];
                if places.len() != player.targets.len()
                    || !resolve(parts, places, world, &mut out.resolved)
                {
                    // Sampled on the calling thread, which reports it.
                    out.redo.push(*i);
                    continue;
                }
                let mut piece = Piece {
                    parts,
                    resolved: &out.resolved,
                    failed: false,
                };
                let removed_before = out.skipped.removed.len();
                let mut player_counts = Counts::default();
                sample_player(
                    *entity,
                    player,
                    library,
                    &mut piece,
                    &mut out.buffers,
                    &mut out.skipped,
                    &mut player_counts,
                );
                if piece.failed {
                    out.skipped.missing.clear();
                    out.skipped.removed.truncate(removed_before);
                    out.redo.push(*i);
                } else {
                    out.counts.tracks += player_counts.tracks;
                    out.counts.nodes += player_counts.nodes;
                    let added = out.skipped.removed.len() - removed_before;
                    out.removed_by.extend(std::iter::repeat_n(*i, added));
                }
            }
        });
    plan.spare.tasks = recycle(tasks);
    drop(remaining);
    plan.spare.parts = recycle(parts);

    // Gather; the players to redo come back from their chunks.
    let removed = &mut plan.removed;
    removed.clear();
    let mut rest = recycle(std::mem::take(&mut plan.spare.rest));
    let mut dealt_left = dealt.drain(..);
    for out in &plan.tasks {
        counts.tracks += out.counts.tracks;
        counts.nodes += out.counts.nodes;
        removed.extend(
            out.removed_by
                .iter()
                .copied()
                .zip(out.skipped.removed.iter().copied()),
        );
        let theirs = dealt_left.by_ref().take(out.dealt);
        if out.redo.is_empty() {
            theirs.for_each(drop);
        } else {
            rest.extend(theirs.filter(|(i, ..)| out.redo.contains(i)));
        }
    }
    drop(dealt_left);
    plan.spare.dealt = recycle(dealt);
    let stale = !rest.is_empty();
    for &i in &plan.sequential {
        if let Some((e, p)) = players[i as usize].take() {
            rest.push((i, e, p));
        }
    }
    plan.spare.players = recycle(players);
    drop(local_guards);
    drop(initial_guards);

    // The rest on this thread, in query order, through the view (which
    // hecs allocates: made only when there is a rest).
    if !rest.is_empty() {
        rest.sort_by_key(|&(i, ..)| i);
        let mut view = world.view::<(&mut LocalTransform, Option<&InitialTransform>)>();
        let skipped = &mut scratch.skipped;
        for (i, entity, player) in rest.drain(..) {
            let removed_before = skipped.removed.len();
            sample_player(
                entity,
                player,
                library,
                &mut view,
                &mut scratch.buffers,
                skipped,
                counts,
            );
            removed.extend(skipped.removed.drain(removed_before..).map(|r| (i, r)));
        }
    }
    plan.spare.rest = recycle(rest);
    // Report in query order, as one thread would.
    removed.sort_by_key(|&(i, _)| i);
    let skipped = &mut scratch.skipped;
    skipped.removed.extend(removed.drain(..).map(|(_, r)| r));
    if stale {
        // Something moved: find the places afresh next frame.
        plan.key.clear();
    }
    true
}

/// Cuts `span` from the front of what is left of its archetype's columns.
fn cut<'a>(remaining: &mut [Remaining<'a>], span: &Span) -> Option<Part<'a>> {
    let r = remaining.get_mut(span.archetype as usize)?;
    let rest = r.locals.take()?;
    let skip = span.lo.checked_sub(r.base)? as usize;
    let (_, rest) = rest.split_at_mut_checked(skip)?;
    let (locals, rest) = rest.split_at_mut_checked((span.hi - span.lo) as usize)?;
    r.locals = Some(rest);
    r.base = span.hi;
    Some(Part {
        archetype: span.archetype,
        base: span.lo,
        locals,
        initial: r.initial,
        ids: r.ids,
    })
}

/// Archetypes whose column guards a frame keeps on the stack.
const GUARDS: usize = 16;

/// Column guards by archetype number.
type Guards<'a, G> = SmallVec<[Option<G>; GUARDS]>;

/// A player dealt to a task (or to the calling thread): its query index.
type Dealt<'a> = (u32, Entity, &'a mut AnimationPlayer);

/// The per-frame vectors of borrowed values, empty between frames, so that
/// a frame reuses their memory instead of allocating (see [`recycle`]).
#[derive(Debug, Default)]
struct Spare {
    players: Vec<Option<(Entity, &'static mut AnimationPlayer)>>,
    parts: Vec<Part<'static>>,
    dealt: Vec<Dealt<'static>>,
    tasks: Vec<(&'static mut [Part<'static>], &'static mut [Dealt<'static>])>,
    rest: Vec<Dealt<'static>>,
}

/// `v`'s memory as an empty vector of another type of the same layout (the
/// same type with another lifetime, here): the standard library collects
/// a vector's `into_iter` in place when the layouts match, so nothing is
/// allocated or freed (the steady-state allocation test checks it).
fn recycle<T, U>(mut v: Vec<T>) -> Vec<U> {
    v.clear();
    v.into_iter().filter_map(|_| None).collect()
}

impl Plan {
    /// Records where every player's nodes are and deals the players out.
    fn rebuild(
        &mut self,
        world: &World,
        players: &[Option<(Entity, &mut AnimationPlayer)>],
        threads: usize,
    ) {
        self.threads = threads;
        self.key.clear();
        self.place_ranges.clear();
        self.places.clear();
        self.chunks.clear();
        self.chunk_spans.clear();
        self.chunk_players.clear();
        self.sequential.clear();
        self.place_of_id.clear();
        for (a, archetype) in world.archetypes().enumerate() {
            if !archetype.has::<LocalTransform>() {
                continue;
            }
            for (row, &id) in archetype.ids().iter().enumerate() {
                let id = id as usize;
                if id >= self.place_of_id.len() {
                    self.place_of_id.resize(id + 1, (NONE, NONE));
                }
                self.place_of_id[id] = (a as u32, row as u32);
            }
        }
        // Players that share a node with another (copies of a player: a
        // claim allows one) are all sampled on the calling thread, in query
        // order, so that the last of them wins as on one thread.
        self.owner.clear();
        self.owner.resize(self.place_of_id.len(), NONE);
        let mut shared = vec![false; players.len()];
        for (i, (_, player)) in players.iter().flatten().enumerate() {
            for &node in &player.targets {
                let Some(owner) = self.owner.get_mut(node.id() as usize) else {
                    continue;
                };
                if *owner == NONE {
                    *owner = i as u32;
                } else if *owner != i as u32 {
                    shared[*owner as usize] = true;
                    shared[i] = true;
                }
            }
        }
        // Each player's spans, one per archetype it touches.
        let mut spans: Vec<Span> = Vec::new();
        let mut span_ranges: Vec<(u32, u32)> = Vec::with_capacity(players.len());
        // (first place, player) of the players that can go to a task.
        let mut order: Vec<((u32, u32), u32)> = Vec::with_capacity(players.len());
        for (i, (entity, player)) in players.iter().flatten().enumerate() {
            self.key.push((*entity, player.revision));
            let from = self.places.len() as u32;
            let first_span = spans.len();
            let mut placed = !player.targets.is_empty();
            for &node in &player.targets {
                let place = self
                    .place_of_id
                    .get(node.id() as usize)
                    .copied()
                    .filter(|_| world.contains(node))
                    .unwrap_or((NONE, NONE));
                self.places.push((node, place.0, place.1));
                if place.0 == NONE {
                    placed = false;
                    continue;
                }
                let (a, row) = place;
                match spans[first_span..].iter_mut().find(|s| s.archetype == a) {
                    Some(s) => {
                        s.lo = s.lo.min(row);
                        s.hi = s.hi.max(row + 1);
                    }
                    None => spans.push(Span {
                        archetype: a,
                        lo: row,
                        hi: row + 1,
                    }),
                }
            }
            self.place_ranges.push((from, self.places.len() as u32));
            span_ranges.push((first_span as u32, spans.len() as u32));
            if placed && !shared[i] {
                let first = spans[first_span..]
                    .iter()
                    .map(|s| (s.archetype, s.lo))
                    .min()
                    .unwrap_or((NONE, NONE));
                order.push((first, i as u32));
            } else {
                self.sequential.push(i as u32);
            }
        }
        order.sort_unstable();

        // Deal the players, in storage order, into chunks of about a
        // quarter of a thread's share each. A chunk closes only between
        // players that do not overlap it; a player below a closed chunk's
        // span in some archetype goes to the calling thread.
        let total: u64 = order
            .iter()
            .map(|&(_, i)| {
                let (a, b) = span_ranges[i as usize];
                spans[a as usize..b as usize]
                    .iter()
                    .map(|s| u64::from(s.hi - s.lo))
                    .sum::<u64>()
            })
            .sum();
        let per_chunk = total.div_ceil(threads as u64 * 4).max(1);
        let mut frontier = vec![0u32; world.archetypes().len()];
        let mut current: Vec<Span> = Vec::new();
        let mut members: Vec<u32> = Vec::new();
        let mut size = 0u64;
        for &(_, i) in &order {
            let (a, b) = span_ranges[i as usize];
            let mine = &spans[a as usize..b as usize];
            let overlaps = mine.iter().any(|m| {
                current
                    .iter()
                    .any(|c| c.archetype == m.archetype && m.lo < c.hi && c.lo < m.hi)
            });
            if size >= per_chunk && !overlaps {
                self.close_chunk(&mut current, &mut members, &mut frontier);
                size = 0;
            }
            if mine.iter().any(|m| m.lo < frontier[m.archetype as usize]) {
                self.sequential.push(i);
                continue;
            }
            for m in mine {
                match current.iter_mut().find(|c| c.archetype == m.archetype) {
                    Some(c) => {
                        c.lo = c.lo.min(m.lo);
                        c.hi = c.hi.max(m.hi);
                    }
                    None => current.push(*m),
                }
                size += u64::from(m.hi - m.lo);
            }
            members.push(i);
        }
        self.close_chunk(&mut current, &mut members, &mut frontier);
        self.sequential.sort_unstable();
    }

    /// Ends the chunk being filled (if any) and moves the frontier past it.
    fn close_chunk(
        &mut self,
        current: &mut Vec<Span>,
        members: &mut Vec<u32>,
        frontier: &mut [u32],
    ) {
        if members.is_empty() {
            return;
        }
        current.sort_unstable();
        let spans = (
            self.chunk_spans.len() as u32,
            (self.chunk_spans.len() + current.len()) as u32,
        );
        for c in current.iter() {
            frontier[c.archetype as usize] = c.hi;
        }
        self.chunk_spans.append(current);
        members.sort_unstable();
        let players = (
            self.chunk_players.len() as u32,
            (self.chunk_players.len() + members.len()) as u32,
        );
        self.chunk_players.append(members);
        self.chunks.push(Chunk { spans, players });
    }
}
