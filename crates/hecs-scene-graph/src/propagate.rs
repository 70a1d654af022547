use crate::components::Link;
use crate::node::{derived, live_parent};
use crate::{Children, Inherit, LocalTransform, Parent, WorldTransform, WorldTransformA};
use glam::Vec4;
use hecs::{ArchetypeColumnMut, Entity, With, World};
use smallvec::SmallVec;
use std::sync::{Arc, Weak};

#[cfg(feature = "parallel")]
#[path = "propagate_parallel.rs"]
mod parallel;
#[path = "propagate_tracked.rs"]
mod tracked;

pub use tracked::DEFAULT_VERIFY_INTERVAL;

/// Marks a root in [`Topology::parents`].
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{Topology, NO_PARENT};
///
/// let topology = Topology::from_parents(&[NO_PARENT, 0, 0]);
/// assert_eq!(topology.parents(), &[NO_PARENT, 0, 0]);
/// assert_eq!(topology.parents().iter().filter(|&&p| p == NO_PARENT).count(), 1);
/// ```
pub const NO_PARENT: u32 = u32::MAX;

/// A hierarchy flattened for propagation: node `i` of some slices has
/// parent `parents[i]` (or [`NO_PARENT`]), and `order` lists every node once,
/// each parent before its children, as close to index order as that allows.
///
/// Built once per hierarchy change by [`Topology::from_parents`], which
/// checks its input, so a `Topology` is always valid.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{Topology, NO_PARENT};
///
/// // Node 0 hangs from node 1, which comes later: it waits for its parent.
/// let topology = Topology::from_parents(&[1, NO_PARENT, NO_PARENT]);
/// assert_eq!(topology.order(), &[1, 0, 2]);
/// assert_eq!(topology.cycles_broken(), 0);
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Topology {
    order: Vec<u32>,
    parents: Vec<u32>,
    /// One `(node, its parent in the input)` per parent loop cut.
    cuts: Vec<(u32, u32)>,
    /// `order` is `0..n`.
    identity: bool,
}

impl Topology {
    /// Builds the topology of `parents.len()` nodes. An entry that is
    /// [`NO_PARENT`] or out of range makes a root. Nodes whose parent links
    /// loop are made into a tree by turning the first node of each loop
    /// (by index) into a root; [`cycles_broken`](Self::cycles_broken)
    /// counts them.
    ///
    /// # Panics
    ///
    /// If there are `u32::MAX` nodes or more.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{Topology, NO_PARENT};
    ///
    /// // Entry 9 is out of range: node 1 becomes a root.
    /// let topology = Topology::from_parents(&[NO_PARENT, 9, 0]);
    /// assert_eq!(topology.len(), 3);
    /// assert_eq!(topology.parents(), &[NO_PARENT, NO_PARENT, 0]);
    /// assert_eq!(topology.order(), &[0, 1, 2]);
    /// ```
    #[must_use]
    pub fn from_parents(parents: &[u32]) -> Self {
        let mut t = Self::default();
        t.rebuild(parents, &mut TopologyScratch::default());
        t
    }

    /// Rebuilds in place, reusing the allocations.
    ///
    /// The order is the index order wherever that is already parents-first:
    /// a node whose parent comes later waits and is emitted, with its
    /// waiting subtree, right after its parent (waiting siblings in index
    /// order; `tests/tests/graph_propagation.rs` checks this against a
    /// second implementation). Scenes spawned parents-first
    /// therefore get the identity order and a purely sequential pass.
    pub(crate) fn rebuild(&mut self, parents: &[u32], scratch: &mut TopologyScratch) {
        let n = parents.len();
        assert!(n < NO_PARENT as usize, "too many nodes for u32 indices");
        self.parents.clear();
        self.parents.extend(
            parents
                .iter()
                .map(|&p| if (p as usize) < n { p } else { NO_PARENT }),
        );
        self.order.clear();
        self.order.reserve(n);
        self.cuts.clear();
        let TopologyScratch {
            emitted,
            first_waiting,
            next_waiting,
            stack,
            stamp,
        } = scratch;
        refill(emitted, n, false);
        // Children waiting for their parent, as linked lists (an entry of
        // `next_waiting` is read only once its node is linked in).
        refill(first_waiting, n, NO_PARENT);
        next_waiting.resize(n, NO_PARENT);
        stack.clear();
        // Cut to `n`, so that the loop's bound covers the indexing below.
        let (parents, emitted, first, next) = (
            &self.parents[..n],
            &mut emitted[..n],
            &mut first_waiting[..n],
            &mut next_waiting[..n],
        );
        // No node has waited yet: the order so far is the index order.
        let mut waited = false;
        for k in 0..n {
            let p = parents[k];
            if p != NO_PARENT && !emitted[p as usize] {
                next[k] = first[p as usize];
                first[p as usize] = k as u32;
                waited = true;
            } else if first[k] == NO_PARENT {
                // The usual case, without the stack: nothing waits below.
                emitted[k] = true;
                self.order.push(k as u32);
            } else {
                emit_waiting(k as u32, &mut self.order, emitted, stack, first, next);
            }
        }
        // Whatever is left hangs off a loop of parent links: walk up from it
        // to the first node met twice, which lies on the loop, and cut there.
        // (Every node on a loop waited.)
        if waited {
            refill(stamp, n, NO_PARENT);
        }
        for i in (0..n).take_while(|_| waited) {
            if !emitted[i] {
                let mut j = i;
                while stamp[j] != i as u32 {
                    stamp[j] = i as u32;
                    j = self.parents[j] as usize;
                }
                // `j` is on the loop; cut it at its smallest index.
                let mut cut = j;
                let mut k = self.parents[j] as usize;
                while k != j {
                    cut = cut.min(k);
                    k = self.parents[k] as usize;
                }
                let j = cut;
                self.cuts.push((j as u32, self.parents[j]));
                self.parents[j] = NO_PARENT;
                emit_waiting(j as u32, &mut self.order, emitted, stack, first, next);
            }
        }
        // With no node waiting the order is the index order; when one
        // waited it is not, except perhaps after a loop was cut: the flag
        // then says no, which only costs the kernel its fastest loop.
        self.identity = !waited;
    }

    /// Number of nodes.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{Topology, NO_PARENT};
    ///
    /// assert_eq!(Topology::from_parents(&[NO_PARENT, 0, 1]).len(), 3);
    /// assert_eq!(Topology::default().len(), 0);
    /// ```
    #[must_use]
    pub fn len(&self) -> usize {
        self.parents.len()
    }

    /// Whether there are no nodes.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{Topology, NO_PARENT};
    ///
    /// assert!(Topology::from_parents(&[]).is_empty());
    /// assert!(!Topology::from_parents(&[NO_PARENT]).is_empty());
    /// ```
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// The nodes, parents before children.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{Topology, NO_PARENT};
    ///
    /// // 0 → 2 → 1: node 2 is emitted before its child 1.
    /// let topology = Topology::from_parents(&[NO_PARENT, 2, 0]);
    /// assert_eq!(topology.order(), &[0, 2, 1]);
    /// ```
    #[must_use]
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// The parent of each node ([`NO_PARENT`] for roots, including the
    /// nodes made roots to break a cycle).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{Topology, NO_PARENT};
    ///
    /// // 0 and 1 are each other's parent: the loop is cut at 0.
    /// let topology = Topology::from_parents(&[1, 0]);
    /// assert_eq!(topology.parents(), &[NO_PARENT, 0]);
    /// ```
    #[must_use]
    pub fn parents(&self) -> &[u32] {
        &self.parents
    }

    /// How many parent loops were cut.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{Topology, NO_PARENT};
    ///
    /// // Two loops: 0 ↔ 1 and 2 → 2.
    /// let topology = Topology::from_parents(&[1, 0, 2, NO_PARENT]);
    /// assert_eq!(topology.cycles_broken(), 2);
    /// assert_eq!(Topology::from_parents(&[NO_PARENT, 0]).cycles_broken(), 0);
    /// ```
    #[must_use]
    pub fn cycles_broken(&self) -> usize {
        self.cuts.len()
    }

    /// The nodes made roots to cut a parent loop, one per loop: the
    /// smallest index on the loop, in the order the loops were found.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{Topology, NO_PARENT};
    ///
    /// // 0 is a root; 1 → 3 → 2 → 1 is a loop, cut at its smallest index.
    /// let topology = Topology::from_parents(&[NO_PARENT, 3, 1, 2]);
    /// assert_eq!(topology.cuts().collect::<Vec<_>>(), vec![1]);
    /// assert_eq!(topology.parents()[1], NO_PARENT);
    /// ```
    pub fn cuts(&self) -> impl ExactSizeIterator<Item = u32> + '_ {
        self.cuts.iter().map(|&(node, _)| node)
    }

    /// Every parent loop that was cut, each listed from its cut node (its
    /// smallest index) along the parent links, each node the parent of the
    /// one before, up to the node whose parent is the cut node. This is the
    /// one loop detector of the project: the loaders and
    /// [`validate`](crate::validate) report what it finds.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{Topology, NO_PARENT};
    ///
    /// // 0 is a root; 1 → 3 → 2 → 1 is a loop; 4 hangs off it.
    /// let topology = Topology::from_parents(&[NO_PARENT, 3, 1, 2, 2]);
    /// assert_eq!(topology.cut_loops(), vec![vec![1, 3, 2]]);
    /// ```
    #[must_use]
    pub fn cut_loops(&self) -> Vec<Vec<u32>> {
        self.cuts
            .iter()
            .map(|&(node, mut next)| {
                let mut nodes = vec![node];
                // The other nodes of the loop keep their parent links.
                while next != node && nodes.len() <= self.parents.len() {
                    nodes.push(next);
                    next = self.parents[next as usize];
                }
                nodes
            })
            .collect()
    }
}

/// Buffers [`Topology::rebuild`] reuses, so that a rebuild every frame (a
/// hierarchy edited every frame) allocates nothing once warm.
#[derive(Debug, Default)]
pub(crate) struct TopologyScratch {
    emitted: Vec<bool>,
    first_waiting: Vec<u32>,
    next_waiting: Vec<u32>,
    stack: Vec<u32>,
    stamp: Vec<u32>,
}

/// Emits `node` and, depth first, everything waiting below it (the lists
/// of [`Topology::rebuild`]): a node's waiting children in list order, the
/// last one taken next without the stack, so that a waiting chain costs no
/// stack traffic. A node met again (on a parent loop just cut) is skipped.
fn emit_waiting(
    node: u32,
    order: &mut Vec<u32>,
    emitted: &mut [bool],
    stack: &mut Vec<u32>,
    first: &[u32],
    next: &[u32],
) {
    let mut i = node;
    loop {
        if !emitted[i as usize] {
            emitted[i as usize] = true;
            order.push(i);
            let mut c = first[i as usize];
            if c != NO_PARENT {
                while next[c as usize] != NO_PARENT {
                    stack.push(c);
                    c = next[c as usize];
                }
                i = c;
                continue;
            }
        }
        match stack.pop() {
            Some(j) => i = j,
            None => return,
        }
    }
}

/// The heap bytes `v` holds.
pub(crate) fn heap<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

/// Sets `v` to `n` copies of `value`, keeping its allocation.
pub(crate) fn refill<T: Copy>(v: &mut Vec<T>, n: usize, value: T) {
    // `fill` over the kept part compiles to a memset where `resize` writes
    // element by element.
    v.truncate(n);
    v.fill(value);
    v.resize(n, value);
}

/// `index[e.id()] = i` for every `(i, e)` of `entities`; [`NO_PARENT`]
/// elsewhere. Keeps the allocation.
pub(crate) fn index_by_id(index: &mut Vec<u32>, entities: &[Entity]) {
    index.clear();
    for (i, &e) in entities.iter().enumerate() {
        set_index(index, e, i);
    }
}

/// `index[e.id()] = i`, growing `index` with [`NO_PARENT`] as needed.
pub(crate) fn set_index(index: &mut Vec<u32>, e: Entity, i: usize) {
    let id = e.id() as usize;
    if id >= index.len() {
        index.resize(id + 1, NO_PARENT);
    }
    index[id] = i as u32;
}

/// Slice lengths given to [`propagate_slices`] that do not match the
/// topology.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{propagate_slices, Inherit, LengthMismatch, LocalTransform, Topology, WorldTransformA, NO_PARENT};
///
/// let topology = Topology::from_parents(&[NO_PARENT, 0]);
/// let mut worlds = [WorldTransformA::IDENTITY; 2];
/// let result = propagate_slices(&topology, &[LocalTransform::IDENTITY; 2], &[Inherit::ALL], &[true; 2], &mut worlds, &mut [false; 2]);
/// assert_eq!(result, Err(LengthMismatch { nodes: 2, slice: "inherit", len: 1 }));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LengthMismatch {
    /// Nodes in the topology.
    pub nodes: usize,
    /// Which slice is off.
    pub slice: &'static str,
    /// Its length.
    pub len: usize,
}

impl std::fmt::Display for LengthMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "slice `{}` has {} elements but the topology has {} nodes",
            self.slice, self.len, self.nodes
        )
    }
}

impl std::error::Error for LengthMismatch {}

/// The propagation kernel: plain slices, no `World`.
///
/// Walks `topology.order()` and, for every node that is `dirty` or whose
/// parent changed in this pass, sets `worlds[i]` to its derived transform
/// (docs/SEMANTICS.md §2) and `changed[i] = true`; every other node gets
/// `changed[i] = false` and keeps its world transform. Returns the number
/// of nodes recomputed. With every node dirty this is the plain full pass.
///
/// # Errors
///
/// [`LengthMismatch`] when a slice does not have one element per node;
/// nothing is written then.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{propagate_slices, Inherit, LocalTransform, Topology, WorldTransformA, NO_PARENT};
///
/// let topology = Topology::from_parents(&[NO_PARENT, 0]);
/// let locals = [LocalTransform::from_translation(Vec3::X); 2];
/// let mut worlds = [WorldTransformA::IDENTITY; 2];
/// let mut changed = [false; 2];
/// let n = propagate_slices(&topology, &locals, &[Inherit::ALL; 2], &[true, false], &mut worlds, &mut changed)?;
/// assert_eq!(n, 2);
/// assert_eq!(Vec3::from(worlds[1].translation), Vec3::new(2.0, 0.0, 0.0));
/// # Ok::<(), hecs_scene_graph::LengthMismatch>(())
/// ```
pub fn propagate_slices(
    topology: &Topology,
    locals: &[LocalTransform],
    inherit: &[Inherit],
    dirty: &[bool],
    worlds: &mut [WorldTransformA],
    changed: &mut [bool],
) -> Result<usize, LengthMismatch> {
    let nodes = topology.len();
    for (slice, len) in [
        ("locals", locals.len()),
        ("inherit", inherit.len()),
        ("dirty", dirty.len()),
        ("worlds", worlds.len()),
        ("changed", changed.len()),
    ] {
        if len != nodes {
            return Err(LengthMismatch { nodes, slice, len });
        }
    }
    Ok(run_kernel(
        topology, locals, inherit, dirty, worlds, changed,
    ))
}

/// Where the kernel writes world transforms: a flat slice, or the `World`'s
/// own archetype columns.
///
/// `get` returns a reference: returning the 48-byte value made the compiler
/// copy it through the stack in pieces and stall on store forwarding
/// (measured: the kernel ran at half speed).
trait WorldSink {
    fn get(&self, i: usize) -> &WorldTransformA;
    fn set(&mut self, i: usize, w: WorldTransformA);
}

impl WorldSink for [WorldTransformA] {
    #[inline(always)]
    fn get(&self, i: usize) -> &WorldTransformA {
        &self[i]
    }
    #[inline(always)]
    fn set(&mut self, i: usize, w: WorldTransformA) {
        self[i] = w;
    }
}

/// The kernel proper; the lengths are checked by the callers.
#[inline(always)]
fn run_kernel<S: WorldSink + ?Sized>(
    topology: &Topology,
    locals: &[LocalTransform],
    inherit: &[Inherit],
    dirty: &[bool],
    worlds: &mut S,
    changed: &mut [bool],
) -> usize {
    // Cut to the node count (every caller passes that many: the cache's
    // arrays, or slices `propagate_slices` checked), so that the order's
    // bound covers every index below.
    let n = topology.len();
    let (parents, locals, inherit, dirty) =
        (topology.parents(), &locals[..n], &inherit[..n], &dirty[..n]);
    let changed = &mut changed[..n];
    let mut updated = 0;
    // Two copies of one loop body: a closure called per node was measured
    // to run slower than the plain loop (it was not inlined).
    macro_rules! step {
        ($i:expr) => {{
            let i = $i;
            let p = parents[i];
            let parent =
                (p != NO_PARENT).then_some((|| changed[p as usize], || worlds.get(p as usize)));
            let recomputed = node_step(dirty[i], parent, &locals[i], inherit[i]);
            changed[i] = recomputed.is_some();
            if let Some(w) = recomputed {
                updated += 1;
                worlds.set(i, w);
            }
        }};
    }
    if topology.identity {
        for i in 0..topology.len() {
            step!(i);
        }
    } else {
        for &i in topology.order() {
            step!(i as usize);
        }
    }
    updated
}

/// How the fused walk ended.
enum Fused {
    /// Every node was checked and the pass is complete.
    Done(usize),
    /// The structure differs from the cache (the nodes before the
    /// difference were handled correctly; the relink or the rebuild that
    /// follows recomputes what the walk did not reach).
    Mismatch,
    /// The storage order is not parents-first, or the cache is empty.
    NotApplicable,
}

/// What the gather found.
enum Gather {
    /// The same structure as the cache.
    Same,
    /// Only parent links changed; they were patched in and the order
    /// re-derived.
    Relinked,
    /// The nodes changed: a full rebuild is needed.
    Rebuild,
}

/// What one [`propagate_transforms`] pass did and found.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache};
///
/// let mut world = hecs::World::new();
/// let mut cache = TransformCache::new();
/// let root = world.spawn_node(LocalTransform::IDENTITY);
/// world.spawn_child(root, LocalTransform::IDENTITY)?;
/// let first = propagate_transforms(&mut world, &mut cache);
/// assert_eq!((first.nodes, first.updated, first.rebuilt), (2, 2, true));
/// let second = propagate_transforms(&mut world, &mut cache);
/// assert_eq!((second.nodes, second.updated, second.rebuilt), (2, 0, false));
/// assert_eq!((second.orphans, second.cycles_broken, second.non_finite), (0, 0, 0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct PropagationStats {
    /// Nodes seen (entities with `LocalTransform` and `WorldTransform`).
    pub nodes: usize,
    /// Nodes whose world transform was recomputed and written.
    pub updated: usize,
    /// Whether the flat order was rebuilt in this pass (first pass, or the
    /// hierarchy or the set of node entities changed).
    pub rebuilt: bool,
    /// Nodes whose `Parent` names a dead entity or a non-node; they were
    /// treated as roots.
    pub orphans: usize,
    /// Parent loops (made behind the API's back) that were cut by treating
    /// one of their nodes as a root.
    pub cycles_broken: usize,
    /// Nodes this pass wrote with a world transform that is not finite: a
    /// NaN or an infinity written into their `LocalTransform` or an
    /// ancestor's (by a plain query), or an overflow. It stays in that
    /// subtree (no other node reads it), and the objects there have no
    /// world box, so they are never hits and do not spread it to their
    /// ancestors' boxes. A NaN is recomputed, and counted, every pass until
    /// it is fixed (it never equals the cached copy); an infinity only in
    /// the pass that wrote it. [`TransformCache::non_finite_nodes`] names
    /// every node whose world transform is not finite.
    pub non_finite: usize,
    /// In tracked mode ([`TransformCache::track_changes`]), on a
    /// verification pass: nodes whose `LocalTransform` or `Inherit` had
    /// changed without a mark ([`TransformCache::unmarked_nodes`] names
    /// them). The pass recomputed them.
    pub unmarked: usize,
    /// Nodes this pass wrote whose world rotation is not a unit quaternion
    /// (`|q|²` more than [`UNIT_TOLERANCE`](crate::UNIT_TOLERANCE) from 1):
    /// a rotation written by hand into a `LocalTransform` without
    /// normalising it, in the node or an ancestor. It is used as it is:
    /// the offsets below such a node come out scaled by `|q|²`, the same
    /// every pass (nothing grows from frame to frame), and
    /// [`TransformCache::non_unit_nodes`] names the nodes. The node
    /// operations and the animation system normalise what they write.
    pub non_unit: usize,
    /// [`ChildOf`](crate::ChildOf) requests this pass turned into links
    /// before propagating.
    pub child_requests: usize,
    /// [`ChildOf`](crate::ChildOf) requests it refused (a dead parent, a
    /// non-node, a cycle); [`TransformCache::refused_requests`] says which
    /// and why.
    pub refused_requests: usize,
}

/// State [`propagate_transforms`] keeps across frames: the flat,
/// topologically sorted view of the hierarchy and the last propagated local
/// transforms and flags. Use one cache per `World`: sharing one gives right
/// results, but every switch recomputes everything.
///
/// Its arrays are indexed by the position of the node in the `hecs` query
/// over nodes, so the gather walks the `World`'s storage in order; the
/// kernel then writes each `WorldTransform` straight into its archetype
/// column.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache};
///
/// let mut world = hecs::World::new();
/// let mut cache = TransformCache::new(); // one per World, kept across frames
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 1);
/// assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 0);
/// world.node_mut(node)?.translate(Vec3::X, hecs_scene_graph::TransformSpace::World)?;
/// assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Default)]
pub struct TransformCache {
    pub(crate) entities: Vec<Entity>,
    /// Each node's `Parent` link stamp (unique per link, so it stands for
    /// the parent too).
    parent_links: Vec<Option<Link>>,
    /// The parents read by a rebuild, reused.
    rebuild_parents: Vec<Option<Entity>>,
    locals: Vec<LocalTransform>,
    inherit: Vec<Inherit>,
    dirty: Vec<bool>,
    pub(crate) changed: Vec<bool>,
    /// (node archetype number, row) of each node.
    location: Vec<(u32, u32)>,
    /// The world transform of each node as of the last pass, in the
    /// kernel's layout; parents are read from here.
    pub(crate) worlds: Vec<WorldTransformA>,
    pub(crate) topology: Topology,
    orphans: usize,
    /// Entity id → query position, reused across rebuilds.
    slot_of_id: Vec<u32>,
    parent_index: Vec<u32>,
    /// Some node is dirty (else the kernel has nothing to do).
    any_dirty: bool,
    /// Compare every world transform with the one the cache wrote (see
    /// `trust_world_transforms`; off by default: trusting).
    verify_worlds: bool,
    /// This pass skips it: `trust_worlds`, and the sentinel is as the
    /// cache left it (`watch_for_clear`).
    trust_pass: bool,
    /// Buffers of the topology rebuild.
    topology_scratch: TopologyScratch,
    /// Length of each node archetype at the last rebuild: with the entity
    /// sequence, this pins down `location`.
    archetype_lens: Vec<u32>,
    /// Nodes whose parent comes later in storage, or is such a node, in
    /// parents-first order: the fused walk leaves them to a second, short
    /// pass (`run_deferred`).
    deferred: Vec<u32>,
    /// Per node: whether it is in `deferred`.
    is_deferred: Vec<bool>,
    /// The fused walk applies: few enough nodes are deferred.
    fusable: bool,
    /// (position, new parent) of the nodes whose `Parent` the gather found
    /// changed, reused.
    relinks: Vec<(u32, Option<(Entity, Link)>)>,
    /// Nodes made roots to cut a loop, around a relink, reused.
    cuts: Vec<u32>,
    /// A stamp of the last rebuild, unique in the process (0: none yet),
    /// so that the parallel plan and the bounds know which rebuild of
    /// which cache they were made for.
    pub(crate) rebuilds: u64,
    /// A stamp of the last full rebuild, which a relink keeps: under one
    /// stamp the nodes and their positions are the same (the bounds pass
    /// then re-lays out what it has instead of reading it all again).
    pub(crate) node_set: u64,
    /// The last pass did not rebuild.
    stable: bool,
    /// Tasks the last pass was split into (1: it ran on the calling thread).
    tasks: usize,
    /// See [`set_min_parallel_nodes`](Self::set_min_parallel_nodes).
    min_parallel_nodes: MinParallelNodes,
    /// How the parallel pass deals out the trees.
    #[cfg(feature = "parallel")]
    par: parallel::ParPlan,
    /// The walk of `refresh_subtree`, reused.
    refresh_stack: Vec<(Entity, Option<WorldTransformA>)>,
    /// The trackers of the last `track_targets` pass, by depth, reused.
    pub(crate) trackers: Vec<(u32, Entity, crate::AutoTrack)>,
    /// Passes so far: the bounds pass tells from it whether it saw every
    /// pass's `changed`.
    pub(crate) passes: u64,
    /// Nodes the last pass recomputed.
    last_updated: usize,
    /// The sum of the finite probes of the world transforms the current
    /// pass wrote (see `WorldTransformA::finite_probe`): not finite when
    /// one of them is not.
    poison: Vec4,
    /// While world transforms are trusted: the entity this cache keeps in
    /// the world, and its stamp, to see `World::clear` (which removes it).
    sentinel: Option<(Entity, u64)>,
    /// Alive as long as the cache: a sentinel whose owner is gone is taken
    /// over by the next cache that needs one, so caches made for one pass
    /// leave at most one entity behind, not one each.
    owner: Arc<()>,
    /// This pass found the sentinel as the cache left it.
    sentinel_held: bool,
    /// Tracked mode's state (`None`: off).
    tracked: Option<Box<tracked::Tracked>>,
    /// The `ChildOf` requests of a pass, reused.
    requests: Vec<(Entity, Entity)>,
    /// The requests the last pass refused.
    refused: Vec<crate::RefusedRequest>,
}

/// The component of a trusting cache's sentinel entity
/// ([`TransformCache::trust_world_transforms`]): the cache's stamp for it,
/// and its owner.
#[derive(Debug)]
struct ClearSentinel {
    stamp: u64,
    owner: Weak<()>,
}

/// The fused walk applies while at most one node in this many has to be
/// deferred (its parent comes later in storage); beyond that the gather and
/// the kernel over the flat order are as fast.
const MAX_DEFERRED_FRACTION: usize = 8;

/// Below this many nodes [`propagate_transforms`] stays on the calling
/// thread: splitting costs more than it saves. The animation crate's
/// sampling uses the same threshold (over the nodes its players bind).
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{TransformCache, DEFAULT_MIN_PARALLEL_NODES};
///
/// let cache = TransformCache::new();
/// assert_eq!(cache.min_parallel_nodes(), DEFAULT_MIN_PARALLEL_NODES);
/// assert_eq!(DEFAULT_MIN_PARALLEL_NODES, 8192);
/// ```
pub const DEFAULT_MIN_PARALLEL_NODES: usize = 8192;

/// [`TransformCache::set_min_parallel_nodes`]'s value, defaulting to
/// [`DEFAULT_MIN_PARALLEL_NODES`].
#[derive(Clone, Copy, Debug)]
struct MinParallelNodes(usize);

impl Default for MinParallelNodes {
    fn default() -> Self {
        Self(DEFAULT_MIN_PARALLEL_NODES)
    }
}

/// The change test of the gather and the fused walk, in one place: whether
/// a node must be recomputed, given the cache's copy (local, inherit, last
/// world written) and the `World`'s values; updates the cached local and
/// inherit when they changed. Values are compared, not writers, which is
/// what makes the detection sound whatever path a write took.
#[inline(always)]
fn refresh(
    cached: (&mut LocalTransform, &mut Inherit, &WorldTransformA),
    now: (&LocalTransform, Inherit, &WorldTransform),
    trust_worlds: bool,
) -> bool {
    let (old_local, old_inherit, old_world) = cached;
    let (local, inherit, world) = now;
    let changed = *old_local != *local
        || *old_inherit != inherit
        || (!trust_worlds && WorldTransform::from(*old_world) != *world);
    if changed {
        *old_local = *local;
        *old_inherit = inherit;
    }
    changed
}

/// The cache's per-node arrays a fused walk updates (all of them, or one
/// task's piece of each).
pub(crate) struct Flat<'a> {
    pub(crate) locals: &'a mut [LocalTransform],
    pub(crate) inherit: &'a mut [Inherit],
    pub(crate) worlds: &'a mut [WorldTransformA],
    pub(crate) changed: &'a mut [bool],
    pub(crate) trust_worlds: bool,
    /// The sum of the written world transforms' finite probes.
    pub(crate) poison: Vec4,
}

/// Where a fused walk finds a node's parent.
#[derive(Clone, Copy)]
pub(crate) enum ParentAt<'p> {
    /// None: a root.
    Root,
    /// At this index of the walk's own arrays (computed before the node).
    Here(u32),
    /// Outside them: whether it was recomputed this pass, and its world
    /// transform (another task's piece, or a node walked before the tasks).
    #[cfg_attr(not(feature = "parallel"), allow(dead_code))]
    There(bool, &'p WorldTransformA),
}

impl ParentAt<'_> {
    /// The parent at index `p` of the walk's arrays, or a root.
    pub(crate) fn index(p: u32) -> Self {
        if p == NO_PARENT {
            Self::Root
        } else {
            Self::Here(p)
        }
    }
}

impl Flat<'_> {
    /// One node `k` of a fused walk, on one thread or many: the change
    /// test, then, if it or its parent changed, the world transform from
    /// the parent's flat copy, written to `out` and the copy. Returns
    /// whether it was recomputed.
    #[inline(always)]
    pub(crate) fn step(
        &mut self,
        k: usize,
        parent: ParentAt<'_>,
        local: &LocalTransform,
        inherit: Inherit,
        out: &mut WorldTransform,
    ) -> bool {
        let dirty = refresh(
            (&mut self.locals[k], &mut self.inherit[k], &self.worlds[k]),
            (local, inherit, out),
            self.trust_worlds,
        );
        let (changed, worlds) = (&*self.changed, &*self.worlds);
        // Read by reference (see `WorldSink`), lazily (see `node_step`).
        let recomputed = match parent {
            ParentAt::Root => {
                let none = None::<(fn() -> bool, fn() -> &'static WorldTransformA)>;
                node_step(dirty, none, local, inherit)
            }
            ParentAt::Here(p) => {
                let p = p as usize;
                node_step(dirty, Some((|| changed[p], || &worlds[p])), local, inherit)
            }
            ParentAt::There(c, w) => node_step(dirty, Some((move || c, move || w)), local, inherit),
        };
        self.changed[k] = recomputed.is_some();
        if let Some(w) = recomputed {
            self.poison += w.finite_probe();
            *out = w.into();
            self.worlds[k] = w;
        }
        recomputed.is_some()
    }
}

/// The per-node step of every pass (the kernel, the fused walks on one
/// thread or many): a node whose own values changed (`dirty`) or whose
/// parent was recomputed this pass gets its world transform from its
/// parent's, else keeps the one it has (`None`). `parent` (`None` for a
/// root) reads whether the parent was recomputed (asked only for a clean
/// node) and its world transform (asked only when recomputing): lazily, so
/// that the usual frame, where a node is dirty or its parent is clean,
/// reads no more than it needs.
#[inline(always)]
pub(crate) fn node_step<'w, C, W>(
    dirty: bool,
    parent: Option<(C, W)>,
    local: &LocalTransform,
    inherit: Inherit,
) -> Option<WorldTransformA>
where
    C: FnOnce() -> bool,
    W: FnOnce() -> &'w WorldTransformA,
{
    match parent {
        None => dirty.then(|| WorldTransformA::from(*local)),
        Some((changed, world)) => (dirty || changed()).then(|| world().compose(local, inherit)),
    }
}

/// What a walk knows of a storage row's entity.
#[derive(Clone, Copy)]
pub(crate) enum Row<'w> {
    /// The whole entity (a query yields it).
    Entity(Entity),
    /// Its id in the archetype, and the world to ask whether an entity is
    /// alive.
    Id(u32, &'w World),
}

/// The structure check of every fused walk: the storage row holds the
/// node the cache has at this position (`cached`, alive), linked to the
/// parent it was (`now_link`, `cached_link`: the `Parent` stamps).
#[inline(always)]
pub(crate) fn same_node(
    row: Row<'_>,
    cached: Entity,
    now_link: Option<Link>,
    cached_link: Option<Link>,
) -> bool {
    let alive = match row {
        Row::Entity(entity) => entity == cached,
        // One live entity per id: same id and `cached` alive is the same
        // entity.
        Row::Id(id, world) => id == cached.id() && world.contains(cached),
    };
    alive && now_link == cached_link
}

/// Drops from every [`Children`] the entities that are gone (despawned
/// with plain `hecs`, say by a `CommandBuffer`): the API keeps the lists in
/// step, and this keeps them so after a plain despawn too. Runs with every
/// rebuild and relink of the flat order (every pass that reports
/// `rebuilt`), which a despawn of a node the cache knew always causes.
/// `known` names entities the caller knows are alive (asked first: it is
/// cheaper than asking the `World`).
fn prune_children(world: &World, known: impl Fn(Entity) -> bool) {
    let alive = |c: Entity| known(c) || world.contains(c);
    for children in world.query::<&mut Children>().iter() {
        if !children.0.iter().all(|&c| alive(c)) {
            children.0.retain(|c| alive(*c));
        }
    }
}

/// Whether an archetype holds nodes (the set `hecs` queries over nodes
/// visit, in the same order).
fn holds_nodes(archetype: &hecs::Archetype) -> bool {
    archetype.has::<LocalTransform>() && archetype.has::<WorldTransform>()
}

/// The columns of every node archetype a fused walk reads and writes, in
/// node-archetype order (the order of `location`), borrowed for one pass.
struct NodeColumns<'w> {
    archetypes: SmallVec<[&'w hecs::Archetype; 8]>,
    outs: SmallVec<[ArchetypeColumnMut<'w, WorldTransform>; 8]>,
    locals: SmallVec<[hecs::ArchetypeColumn<'w, LocalTransform>; 8]>,
    parents: SmallVec<[Option<hecs::ArchetypeColumn<'w, Parent>>; 8]>,
    inherit: SmallVec<[Option<hecs::ArchetypeColumn<'w, Inherit>>; 8]>,
}

impl<'w> NodeColumns<'w> {
    /// The local transform and inherit flags at storage place `(a, row)`
    /// (`Inherit` defaults where the archetype has none).
    fn values(&self, (a, row): (u32, u32)) -> (&LocalTransform, Inherit) {
        let (a, row) = (a as usize, row as usize);
        let inherit = self.inherit[a]
            .as_ref()
            .map_or_else(Inherit::default, |c| c[row]);
        (&self.locals[a][row], inherit)
    }

    /// Borrows the columns (`None` if one is already borrowed, which a
    /// pass never leaves behind).
    fn borrow(world: &'w World) -> Option<Self> {
        let mut columns = Self {
            archetypes: world.archetypes().filter(|a| holds_nodes(a)).collect(),
            outs: SmallVec::new(),
            locals: SmallVec::new(),
            parents: SmallVec::new(),
            inherit: SmallVec::new(),
        };
        for a in &columns.archetypes {
            columns.outs.push(a.get::<&mut WorldTransform>()?);
            columns.locals.push(a.get::<&LocalTransform>()?);
            columns.parents.push(a.get::<&Parent>());
            columns.inherit.push(a.get::<&Inherit>());
        }
        Some(columns)
    }
}

/// The `World`'s `WorldTransform` columns, addressed by node position,
/// written through; parents are read from the flat copy in the kernel's
/// layout (see [`WorldTransformA`] for why).
struct Columns<'a, 'c> {
    columns: &'c mut [&'a mut [WorldTransform]],
    location: &'c [(u32, u32)],
    flat: &'c mut [WorldTransformA],
    /// The sum of the written world transforms' finite probes.
    poison: Vec4,
}

impl WorldSink for Columns<'_, '_> {
    #[inline(always)]
    fn get(&self, i: usize) -> &WorldTransformA {
        &self.flat[i]
    }
    #[inline(always)]
    fn set(&mut self, i: usize, w: WorldTransformA) {
        self.poison += w.finite_probe();
        let (a, r) = self.location[i];
        self.columns[a as usize][r as usize] = w.into();
        self.flat[i] = w;
    }
}

impl TransformCache {
    /// An empty cache; the first pass fills it.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::TransformCache;
    ///
    /// let cache = TransformCache::new();
    /// assert!(cache.topology().is_empty());
    /// assert_eq!(cache.last_pass_tasks(), 0);
    /// assert_eq!(cache.sentinel(), None);
    /// ```
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets everything: the next pass rebuilds and recomputes every node.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// world.spawn_node(LocalTransform::IDENTITY);
    /// world.spawn_node(LocalTransform::IDENTITY);
    /// propagate_transforms(&mut world, &mut cache);
    /// cache.clear();
    /// let stats = propagate_transforms(&mut world, &mut cache);
    /// assert_eq!((stats.rebuilt, stats.updated), (true, 2));
    /// ```
    pub fn clear(&mut self) {
        self.entities.clear();
        self.slot_of_id.clear();
        self.archetype_lens.clear();
    }

    /// Skips (`true`, the default) or makes (`false`) a compare of every
    /// node's `WorldTransform` with the one this cache last wrote.
    ///
    /// Changes to `LocalTransform`, `Inherit` and the hierarchy are seen
    /// either way, whatever wrote them. A trusting cache sees `World::clear`
    /// and a switch to another world in O(1): it keeps one entity of its own
    /// in the world (a private component, so no query of yours sees it
    /// unless it asks for every entity), which `World::clear` removes, and
    /// a pass that does not find it recomputes everything once.
    ///
    /// What only the compare catches: a `WorldTransform` written by hand
    /// (it is derived data: the next change above it overwrites it), and a
    /// node despawned and spawned again at the same handle with
    /// `World::spawn_at` between two passes with the same local transform
    /// (call [`clear`](Self::clear) after such a `spawn_at`, or keep the
    /// compare). It costs one more read per node per pass, about a third
    /// of a frame where nothing moved (see `docs/PERFORMANCE.md`). A cache
    /// that does not trust takes its entity out of the world at its next
    /// pass.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache, WorldTransform};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// cache.trust_world_transforms(false);
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// propagate_transforms(&mut world, &mut cache);
    /// world.get::<&mut WorldTransform>(node)?.translation = Vec3::X; // a hand write
    /// assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 1);
    /// assert_eq!(world.get::<&WorldTransform>(node)?.translation, Vec3::ZERO);
    /// assert_eq!(cache.sentinel(), None); // no entity of its own in the world
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn trust_world_transforms(&mut self, trust: bool) {
        self.verify_worlds = !trust;
    }

    /// Sets how many nodes a pass needs before it splits its work over
    /// rayon's current thread pool (default [`DEFAULT_MIN_PARALLEL_NODES`];
    /// `0` splits whenever the pool has more than one thread). Has no
    /// effect without the `parallel` feature. The results are the same
    /// either way, to the bit.
    ///
    /// The split is by trees: it applies when the storage order is
    /// parents-first, or nearly (a few nodes stored before their parents,
    /// as despawns leave it), and tree after tree in each archetype (what
    /// spawning one tree after another gives). It does not apply in the
    /// pass that rebuilds the flat order or the pass after it. Other
    /// layouts, and a single tree, are walked on the calling thread.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache, WorldTransform};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// cache.set_min_parallel_nodes(0); // split whenever the pool has threads
    /// assert_eq!(cache.min_parallel_nodes(), 0);
    /// let root = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// let leaf = world.spawn_child(root, LocalTransform::from_translation(Vec3::X))?;
    /// propagate_transforms(&mut world, &mut cache);
    /// assert_eq!(world.get::<&WorldTransform>(leaf)?.translation, Vec3::new(2.0, 0.0, 0.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_min_parallel_nodes(&mut self, nodes: usize) {
        self.min_parallel_nodes = MinParallelNodes(nodes);
    }

    /// The value [`set_min_parallel_nodes`](Self::set_min_parallel_nodes)
    /// set.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{TransformCache, DEFAULT_MIN_PARALLEL_NODES};
    ///
    /// let mut cache = TransformCache::new();
    /// assert_eq!(cache.min_parallel_nodes(), DEFAULT_MIN_PARALLEL_NODES);
    /// cache.set_min_parallel_nodes(100);
    /// assert_eq!(cache.min_parallel_nodes(), 100);
    /// ```
    #[must_use]
    pub fn min_parallel_nodes(&self) -> usize {
        self.min_parallel_nodes.0
    }

    /// How many tasks the last pass was split into: 1 when it ran on the
    /// calling thread, as every pass that rebuilds the flat order does (0
    /// before the first pass). For diagnostics and tests.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// assert_eq!(cache.last_pass_tasks(), 0);
    /// world.spawn_node(LocalTransform::IDENTITY);
    /// propagate_transforms(&mut world, &mut cache);
    /// assert_eq!(cache.last_pass_tasks(), 1); // a rebuild runs on the calling thread
    /// ```
    #[must_use]
    pub fn last_pass_tasks(&self) -> usize {
        self.tasks
    }

    /// The flat topology of the last pass.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache, NO_PARENT};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// let root = world.spawn_node(LocalTransform::IDENTITY);
    /// world.spawn_child(root, LocalTransform::IDENTITY)?;
    /// propagate_transforms(&mut world, &mut cache);
    /// assert_eq!(cache.topology().len(), 2);
    /// assert_eq!(cache.topology().parents(), &[NO_PARENT, 0]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// Whether the node archetypes still have the lengths `location` was
    /// built from. An entity that moved between archetypes can keep its
    /// position in the query while its (archetype, row) changes; this
    /// catches it.
    fn same_archetypes(&self, world: &World) -> bool {
        let mut lens = world
            .archetypes()
            .filter(|a| holds_nodes(a))
            .map(|a| a.len());
        self.archetype_lens.iter().all(|&l| lens.next() == Some(l)) && lens.all(|l| l == 0)
    }

    /// Gathers from the world: compares every node with the cache and marks
    /// the changed ones dirty. Parent links that changed (with the same
    /// nodes in the same places) are patched in and the flat order is
    /// re-derived ([`Gather::Relinked`]); any other structural difference
    /// (a node appeared, disappeared or moved in storage) needs the full
    /// [`rebuild`](Self::rebuild).
    fn gather(&mut self, world: &mut World) -> Gather {
        if !self.same_archetypes(world) {
            return Gather::Rebuild;
        }
        let n = self.entities.len();
        self.any_dirty = false;
        self.relinks.clear();
        let mut k = 0;
        let mut cached = self
            .entities
            .iter()
            .zip(&self.parent_links)
            .zip(self.locals.iter_mut().zip(&mut self.inherit))
            .zip(self.dirty.iter_mut().zip(&self.worlds));
        for (entity, local, parent, inherit, world_now) in world.query_mut::<(
            Entity,
            &LocalTransform,
            Option<&Parent>,
            Option<&Inherit>,
            &WorldTransform,
        )>() {
            let Some((((&e, &p), (old_local, old_inherit)), (dirty, old_world))) = cached.next()
            else {
                return Gather::Rebuild;
            };
            if e != entity {
                return Gather::Rebuild;
            }
            // Stamps are unique per link: equal stamps, same parent.
            let relinked = p != parent.map(|p| p.1);
            if relinked {
                self.relinks.push((k as u32, parent.map(Parent::key)));
            }
            // Relinked to the parent it had (detached and attached again,
            // perhaps at another place among its siblings): its world
            // transform does not change.
            let new_parent = relinked && {
                let old = self.parent_index.get(k).copied().unwrap_or(NO_PARENT);
                let old = (old != NO_PARENT).then(|| self.entities[old as usize]);
                parent.map(|p| p.0) != old
            };
            let inherit = inherit.copied().unwrap_or_default();
            let changed = refresh(
                (old_local, old_inherit, old_world),
                (local, inherit, world_now),
                self.trust_pass,
            ) || new_parent;
            *dirty = changed;
            self.any_dirty |= changed;
            k += 1;
        }
        if k != n {
            return Gather::Rebuild;
        }
        if self.relinks.is_empty() {
            return Gather::Same;
        }
        // The walk above found every node of the cache where it was, so
        // alive.
        prune_children(world, |c| self.slot(c).is_some());
        self.relink();
        Gather::Relinked
    }

    /// Patches the parent links the gather found changed into the flat
    /// arrays and re-derives the order (the nodes and their places are
    /// unchanged, so the rest of the cache stays valid); the nodes where a
    /// parent loop is cut or no longer cut are marked dirty (the gather
    /// marked the relinked nodes whose parent is another node).
    fn relink(&mut self) {
        self.rebuilds = Link::stamp();
        // Nodes made roots to cut a parent loop have another parent in the
        // order than in `parent_index`; a relink can close or open a loop
        // elsewhere than at a relinked node, so the cut nodes, before and
        // after, are recomputed too.
        let mut cuts = std::mem::take(&mut self.cuts);
        cuts.clear();
        cuts.extend(self.topology.cuts());
        for &(k, parent) in &self.relinks {
            let k = k as usize;
            self.parent_links[k] = parent.map(|l| l.1);
            self.parent_index[k] = self.index_of(parent.map(|l| l.0));
        }
        self.count_orphans();
        self.topology
            .rebuild(&self.parent_index, &mut self.topology_scratch);
        cuts.extend(self.topology.cuts());
        for &k in &cuts {
            self.dirty[k as usize] = true;
        }
        self.cuts = cuts;
        self.defer();
    }

    /// Counts the nodes whose `Parent` does not resolve to a node.
    fn count_orphans(&mut self) {
        self.orphans = self
            .parent_links
            .iter()
            .zip(&self.parent_index)
            .filter(|&(p, &i)| p.is_some() && i == NO_PARENT)
            .count();
    }

    /// Recomputes the world transform of `root` and of its descendants
    /// from `root`'s parent (as the pass would, with the same per-node
    /// step), writes them to the `World` and to the cache's copies, and
    /// marks them recomputed; returns how many. For edits made after a
    /// pass that must show in the same frame (auto-tracking).
    pub(crate) fn refresh_subtree(&mut self, world: &mut World, root: Entity) -> usize {
        let parent = live_parent(world, root).map(|p| match self.slot(p) {
            Some(k) => self.worlds[k],
            None => WorldTransformA::from(derived(world, p)),
        });
        let mut stack = std::mem::take(&mut self.refresh_stack);
        stack.clear();
        stack.push((root, parent));
        let mut count = 0;
        while let Some((e, parent)) = stack.pop() {
            let Ok(r) = world.entity(e) else { continue };
            let (Some(local), Some(mut out)) =
                (r.get::<&LocalTransform>(), r.get::<&mut WorldTransform>())
            else {
                continue;
            };
            let inherit = r.get::<&Inherit>().map(|i| *i).unwrap_or_default();
            let w = match parent {
                None => WorldTransformA::from(*local),
                Some(pw) => pw.compose(&local, inherit),
            };
            *out = w.into();
            if let Some(k) = self.slot(e) {
                self.worlds[k] = w;
                self.locals[k] = *local;
                self.inherit[k] = inherit;
                self.changed[k] = true;
                self.note_refreshed(k);
            }
            count += 1;
            if let Some(children) = r.get::<&Children>() {
                // Only links both sides agree on.
                let ours = |c: &&Entity| world.get::<&Parent>(**c).is_ok_and(|p| p.0 == e);
                stack.extend(children.iter().filter(ours).map(|&c| (c, Some(w))));
            }
        }
        self.refresh_stack = stack;
        count
    }

    /// The statistics of a pass that did `updated` nodes.
    fn stats(&self, rebuilt: bool, updated: usize) -> PropagationStats {
        let (non_finite, non_unit) = self.count_off();
        PropagationStats {
            nodes: self.entities.len(),
            updated,
            rebuilt,
            orphans: self.orphans,
            cycles_broken: self.topology.cycles_broken(),
            non_finite,
            non_unit,
            unmarked: 0,
            child_requests: 0,
            refused_requests: 0,
        }
    }

    /// The [`ChildOf`](crate::ChildOf) requests the last pass refused, each
    /// with the error the hierarchy API gave.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{propagate_transforms, ChildOf, HierarchyError, TransformCache};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// let gone = world.spawn(());
    /// world.despawn(gone)?;
    /// let entity = world.spawn((ChildOf(gone),));
    /// assert_eq!(propagate_transforms(&mut world, &mut cache).refused_requests, 1);
    /// let refused = &cache.refused_requests()[0];
    /// assert_eq!((refused.entity, refused.parent), (entity, gone));
    /// assert_eq!(refused.error, HierarchyError::NoSuchEntity(gone));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn refused_requests(&self) -> &[crate::RefusedRequest] {
        &self.refused
    }

    /// The heap memory the cache holds (the capacities of its buffers), in
    /// bytes: with the nodes' components, what propagation costs in memory
    /// (docs/PERFORMANCE.md lists it per standard scene).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// assert_eq!(cache.heap_bytes(), 0);
    /// for _ in 0..100 {
    ///     world.spawn_node(LocalTransform::IDENTITY);
    /// }
    /// propagate_transforms(&mut world, &mut cache);
    /// assert!(cache.heap_bytes() >= 100 * std::mem::size_of::<LocalTransform>());
    /// ```
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        let t = &self.topology;
        let s = &self.topology_scratch;
        let own = [
            heap(&self.entities),
            heap(&self.parent_links),
            heap(&self.rebuild_parents),
            heap(&self.locals),
            heap(&self.inherit),
            heap(&self.dirty),
            heap(&self.changed),
            heap(&self.location),
            heap(&self.worlds),
            heap(&self.slot_of_id),
            heap(&self.parent_index),
            heap(&self.archetype_lens),
            heap(&self.deferred),
            heap(&self.is_deferred),
            heap(&self.relinks),
            heap(&self.cuts),
            heap(&self.refresh_stack),
            heap(&self.trackers),
            heap(&t.order),
            heap(&t.parents),
            heap(&t.cuts),
            heap(&s.emitted),
            heap(&s.first_waiting),
            heap(&s.next_waiting),
            heap(&s.stack),
            heap(&s.stamp),
        ];
        #[cfg(feature = "parallel")]
        let par = self.par.heap_bytes();
        #[cfg(not(feature = "parallel"))]
        let par = 0;
        own.iter().sum::<usize>() + par
    }

    /// A trusting cache's guard against `World::clear` and against another
    /// world (`trust_world_transforms`): its sentinel entity must still be
    /// there with its stamp, else this pass compares every world transform
    /// (which catches what a clear or another world left) and a new
    /// sentinel goes in. A cache that does not trust takes its sentinel
    /// out.
    fn watch_for_clear(&mut self, world: &mut World) {
        let ours = |(e, stamp): (Entity, u64)| {
            world
                .get::<&ClearSentinel>(e)
                .is_ok_and(|s| s.stamp == stamp)
        };
        self.sentinel_held = false;
        let wanted = !self.verify_worlds || self.tracked.is_some();
        match (wanted, self.sentinel) {
            (true, Some(s)) if ours(s) => self.sentinel_held = true,
            (true, _) => {
                // A first trusting pass cannot know what happened before
                // it either: it compares too.
                self.sentinel = Some(self.place_sentinel(world));
            }
            (false, Some(s)) => {
                if ours(s) {
                    let _ = world.despawn(s.0);
                }
                self.sentinel = None;
            }
            (false, None) => {}
        }
        self.trust_pass = self.sentinel_held && !self.verify_worlds;
    }

    /// Puts a sentinel with a new stamp in `world`: one this cache or a
    /// dropped cache left there if there is one, else a new entity.
    fn place_sentinel(&self, world: &mut World) -> (Entity, u64) {
        let stamp = Link::stamp();
        let owner = Arc::downgrade(&self.owner);
        let sentinels = world.query_mut::<(Entity, &mut ClearSentinel)>();
        let free = sentinels
            .into_iter()
            .find(|(_, s)| s.owner.strong_count() == 0 || s.owner.ptr_eq(&owner));
        let entity = match free {
            Some((e, s)) => {
                *s = ClearSentinel { stamp, owner };
                e
            }
            None => world.spawn((ClearSentinel { stamp, owner },)),
        };
        (entity, stamp)
    }

    /// The entity a trusting cache keeps in the world to see
    /// `World::clear` (see [`trust_world_transforms`](Self::trust_world_transforms)),
    /// once a pass has put it there: leave it out when you count or save
    /// your entities.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// world.spawn_node(LocalTransform::IDENTITY);
    /// assert_eq!(cache.sentinel(), None);
    /// propagate_transforms(&mut world, &mut cache);
    /// let sentinel = cache.sentinel().expect("a trusting cache keeps one");
    /// assert!(world.contains(sentinel));
    /// assert_eq!(world.len(), 2); // the node and the sentinel
    /// ```
    #[must_use]
    pub fn sentinel(&self) -> Option<Entity> {
        self.sentinel.map(|(e, _)| e)
    }

    /// The nodes this pass wrote with a world transform that is not
    /// finite, and the finite ones with a rotation off unit: zero at the
    /// cost of one check unless the probes' sum is not finite, then one
    /// scan for both.
    fn count_off(&self) -> (usize, usize) {
        if self.poison.is_finite() {
            return (0, 0);
        }
        let written = self.changed.iter().zip(&self.worlds).filter(|&(&c, _)| c);
        written.fold((0, 0), |(bad, off), (_, w)| {
            let finite = w.is_finite();
            (
                bad + usize::from(!finite),
                off + usize::from(finite && !w.has_unit_rotation()),
            )
        })
    }

    /// The nodes whose world rotation, as the last pass left it, is finite
    /// but not a unit quaternion (see [`PropagationStats::non_unit`]): a
    /// scan of the cache's copies, for reporting them by entity.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Quat;
    /// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// world.spawn_node(LocalTransform::IDENTITY);
    /// let bad = world.spawn_node(LocalTransform::IDENTITY);
    /// // A hand write that skips normalising.
    /// world.get::<&mut LocalTransform>(bad)?.rotation = Quat::from_xyzw(0.0, 0.0, 0.0, 2.0);
    /// assert_eq!(propagate_transforms(&mut world, &mut cache).non_unit, 1);
    /// assert_eq!(cache.non_unit_nodes().collect::<Vec<_>>(), vec![bad]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn non_unit_nodes(&self) -> impl Iterator<Item = Entity> + '_ {
        self.entities
            .iter()
            .zip(&self.worlds)
            .filter(|(_, w)| w.is_finite() && !w.has_unit_rotation())
            .map(|(&e, _)| e)
    }

    /// The nodes whose world transform, as the last pass left it, is not
    /// finite (see [`PropagationStats::non_finite`]): a scan of the cache's
    /// copies, for reporting them by entity.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache};
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// let root = world.spawn_node(LocalTransform::IDENTITY);
    /// let bad = world.spawn_child(root, LocalTransform::IDENTITY)?;
    /// world.get::<&mut LocalTransform>(bad)?.translation = Vec3::NAN;
    /// assert_eq!(propagate_transforms(&mut world, &mut cache).non_finite, 1);
    /// assert_eq!(cache.non_finite_nodes().collect::<Vec<_>>(), vec![bad]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn non_finite_nodes(&self) -> impl Iterator<Item = Entity> + '_ {
        self.entities
            .iter()
            .zip(&self.worlds)
            .filter(|(_, w)| !w.is_finite())
            .map(|(&e, _)| e)
    }

    /// Whether the last pass recomputed every node (auto-tracking only
    /// adds to what it recomputed).
    pub(crate) fn all_changed(&self) -> bool {
        self.last_updated == self.entities.len()
    }

    pub(crate) fn slot(&self, e: Entity) -> Option<usize> {
        let k = self.index_of(Some(e));
        (k != NO_PARENT).then_some(k as usize)
    }

    /// The position of node `parent` ([`NO_PARENT`] for none, a dead
    /// entity or a non-node).
    fn index_of(&self, parent: Option<Entity>) -> u32 {
        match parent {
            None => NO_PARENT,
            Some(p) => match self.slot_of_id.get(p.id() as usize) {
                Some(&k) if self.entities.get(k as usize) == Some(&p) => k,
                _ => NO_PARENT,
            },
        }
    }

    /// Reads every node afresh and rebuilds the topology; every node is
    /// dirty afterwards.
    fn rebuild(&mut self, world: &mut World) {
        prune_children(world, |_| false);
        self.rebuilds = Link::stamp();
        self.node_set = self.rebuilds;
        self.entities.clear();
        self.parent_links.clear();
        self.rebuild_parents.clear();
        self.locals.clear();
        self.inherit.clear();
        for (entity, local, parent, inherit) in world.query_mut::<With<
            (Entity, &LocalTransform, Option<&Parent>, Option<&Inherit>),
            &WorldTransform,
        >>() {
            self.entities.push(entity);
            self.parent_links.push(parent.map(|p| p.1));
            self.rebuild_parents.push(parent.map(|p| p.0));
            self.locals.push(*local);
            self.inherit.push(inherit.copied().unwrap_or_default());
        }
        let n = self.entities.len();
        self.location.clear();
        self.archetype_lens.clear();
        for (a, archetype) in world.archetypes().filter(|a| holds_nodes(a)).enumerate() {
            self.archetype_lens.push(archetype.len());
            self.location
                .extend((0..archetype.len()).map(|row| (a as u32, row)));
        }
        debug_assert_eq!(self.location.len(), n);
        index_by_id(&mut self.slot_of_id, &self.entities);
        self.parent_index.clear();
        for k in 0..n {
            let index = self.index_of(self.rebuild_parents[k]);
            self.parent_index.push(index);
        }
        self.count_orphans();
        self.topology
            .rebuild(&self.parent_index, &mut self.topology_scratch);
        self.dirty.clear();
        self.dirty.resize(n, true);
        self.any_dirty = true;
        self.changed.clear();
        self.changed.resize(n, false);
        self.worlds.clear();
        self.worlds.resize(n, WorldTransformA::IDENTITY);
        self.defer();
    }

    /// Finds the nodes a walk in storage order cannot compute when it meets
    /// them (their parent comes later, or is one of them), and whether the
    /// fused walk applies: at most one node in [`MAX_DEFERRED_FRACTION`] is
    /// deferred.
    fn defer(&mut self) {
        let n = self.entities.len();
        refill(&mut self.is_deferred, n, false);
        self.deferred.clear();
        let parents = self.topology.parents();
        for &k in self.topology.order() {
            let k = k as usize;
            let p = parents[k];
            if p != NO_PARENT && (p as usize > k || self.is_deferred[p as usize]) {
                self.is_deferred[k] = true;
                self.deferred.push(k as u32);
            }
        }
        self.fusable = n > 0 && self.deferred.len() <= n / MAX_DEFERRED_FRACTION;
    }

    /// After a walk stopped at position `k`: clears `changed` from `k` on
    /// and for every deferred node (none of them was walked), so that
    /// `changed` names exactly the nodes this pass recomputed (see the
    /// relink in [`propagate_transforms`]).
    fn forget_from(&mut self, k: usize) {
        if let Some(rest) = self.changed.get_mut(k..) {
            rest.fill(false);
        }
        self.forget_deferred();
    }

    /// Clears `changed` for every deferred node (the second pass did not
    /// run).
    fn forget_deferred(&mut self) {
        for &d in &self.deferred {
            self.changed[d as usize] = false;
        }
    }

    /// The second pass of the fused walks: checks, compares and recomputes
    /// the deferred nodes (see [`walk_positions`](Self::walk_positions)).
    /// `None` at a structural difference from the cache, with `changed`
    /// cleared from there on.
    fn run_deferred(&mut self, world: &World) -> Option<usize> {
        if self.deferred.is_empty() {
            return Some(0);
        }
        let deferred = std::mem::take(&mut self.deferred);
        let walked = self.walk_positions(world, &deferred);
        if let Err(m) = walked {
            for &rest in &deferred[m..] {
                self.changed[rest as usize] = false;
            }
        }
        self.deferred = deferred;
        walked.ok()
    }

    /// Checks, compares and recomputes the nodes at `positions`, in that
    /// (parents-first) order, reading and writing the archetype columns at
    /// their recorded places: the deferred nodes of a fused walk, and the
    /// tops of big trees before a parallel walk. Returns how many were
    /// recomputed, or the index in `positions` of the first node whose row
    /// holds something else than the cache has there.
    fn walk_positions(&mut self, world: &World, positions: &[u32]) -> Result<usize, usize> {
        let Some(NodeColumns {
            archetypes,
            mut outs,
            locals,
            parents: parent_columns,
            inherit: inherit_columns,
        }) = NodeColumns::borrow(world)
        else {
            return Err(0);
        };
        let parents = self.topology.parents();
        let mut flat = Flat {
            locals: &mut self.locals,
            inherit: &mut self.inherit,
            worlds: &mut self.worlds,
            changed: &mut self.changed,
            trust_worlds: self.trust_pass,
            poison: Vec4::ZERO,
        };
        let mut updated = 0;
        for (m, &d) in positions.iter().enumerate() {
            let d = d as usize;
            let (a, row) = self.location[d];
            let (a, row) = (a as usize, row as usize);
            let entity = self.entities[d];
            let parent = parent_columns[a].as_ref().map(|c| c[row].1);
            let same = archetypes[a].ids().get(row).is_some_and(|&id| {
                same_node(Row::Id(id, world), entity, parent, self.parent_links[d])
            });
            if !same {
                self.poison += flat.poison;
                return Err(m);
            }
            let inherit = inherit_columns[a]
                .as_ref()
                .map_or_else(Inherit::default, |c| c[row]);
            if flat.step(
                d,
                ParentAt::index(parents[d]),
                &locals[a][row],
                inherit,
                &mut outs[a][row],
            ) {
                updated += 1;
            }
        }
        self.poison += flat.poison;
        Ok(updated)
    }

    /// The fused pass, for the common case where storage order is
    /// parents-first, or nearly (hecs moves the last row of an archetype
    /// into a despawned one): one walk over the node query that checks,
    /// compares, recomputes and writes, leaving the few nodes whose parent
    /// comes later to [`run_deferred`](Self::run_deferred). Stops at the
    /// first structural difference from the cache ([`Fused::Mismatch`]),
    /// having written only correct values, for the nodes before it.
    fn fused(&mut self, world: &mut World) -> Fused {
        let n = self.entities.len();
        if !self.fusable || !self.same_archetypes(world) {
            return Fused::NotApplicable;
        }
        // Every array cut to `n` entries, so that one `k < n` check covers
        // every index below (they all have `n` entries; a cache that did
        // not would take the other path).
        let (Some(entities), Some(links), Some(is_deferred), Some(parents)) = (
            self.entities.get(..n),
            self.parent_links.get(..n),
            self.is_deferred.get(..n),
            self.topology.parents.get(..n),
        ) else {
            return Fused::NotApplicable;
        };
        let (Some(locals), Some(inherit), Some(worlds), Some(changed)) = (
            self.locals.get_mut(..n),
            self.inherit.get_mut(..n),
            self.worlds.get_mut(..n),
            self.changed.get_mut(..n),
        ) else {
            return Fused::NotApplicable;
        };
        let mut flat = Flat {
            locals,
            inherit,
            worlds,
            changed,
            trust_worlds: self.trust_pass,
            poison: Vec4::ZERO,
        };
        let mut updated = 0;
        let mut k = 0;
        for (entity, local, parent, inherit, out) in world.query_mut::<(
            Entity,
            &LocalTransform,
            Option<&Parent>,
            Option<&Inherit>,
            &mut WorldTransform,
        )>() {
            let same = k < n
                && same_node(
                    Row::Entity(entity),
                    entities[k],
                    parent.map(|p| p.1),
                    links[k],
                );
            if !same {
                self.forget_from(k);
                return Fused::Mismatch;
            }
            // A deferred node's parent is not computed yet: the second
            // pass does it. A world transform that is not what this cache
            // last wrote (a hand write, or another world whose entity
            // handles happen to match, e.g. after `World::clear`) is
            // recomputed too (`refresh`).
            if !is_deferred[k]
                && flat.step(
                    k,
                    ParentAt::index(parents[k]),
                    local,
                    inherit.copied().unwrap_or_default(),
                    out,
                )
            {
                updated += 1;
            }
            k += 1;
        }
        self.poison += flat.poison;
        if k != n {
            self.forget_from(k);
            return Fused::Mismatch;
        }
        match self.run_deferred(world) {
            Some(more) => Fused::Done(updated + more),
            None => Fused::Mismatch,
        }
    }

    fn run(&mut self, world: &World) -> usize {
        if !self.any_dirty {
            // Nothing to do, so nothing was recomputed (the bounds pass
            // reads `changed` after the pass).
            self.changed.fill(false);
            return 0;
        }
        let mut guards: SmallVec<[ArchetypeColumnMut<'_, WorldTransform>; 8]> = world
            .archetypes()
            .filter(|a| holds_nodes(a))
            .filter_map(|a| a.get::<&mut WorldTransform>())
            .collect();
        let mut columns: SmallVec<[&mut [WorldTransform]; 8]> =
            guards.iter_mut().map(|g| &mut **g).collect();
        let mut sink = Columns {
            columns: &mut columns,
            location: &self.location,
            flat: &mut self.worlds,
            poison: Vec4::ZERO,
        };
        let updated = run_kernel(
            &self.topology,
            &self.locals,
            &self.inherit,
            &self.dirty,
            &mut sink,
            &mut self.changed,
        );
        self.poison += sink.poison;
        updated
    }
}

/// Writes every node's [`WorldTransform`] from the local transforms, in one
/// flat pass over the hierarchy in parents-first order.
///
/// A node is an entity with [`LocalTransform`] and [`WorldTransform`]; its
/// parent is its [`Parent`] component. Only nodes whose local transform or
/// [`Inherit`] flags changed since the last pass, and their descendants, are
/// recomputed and written, so static subtrees cost a read and a compare.
///
/// # Change detection
///
/// The cache holds a copy of each node's local transform, flags and world
/// transform as of the last pass; the gather compares the `World`'s values
/// against it. This is sound whatever path a write took (a
/// [`NodeMut`](crate::NodeMut) operation, a plain `hecs` query, a component
/// replacement), because it looks at values, not at who wrote them. A world
/// transform that is not the one the cache wrote (written by hand, or an
/// entity respawned at a reused handle after `World::clear` or `spawn_at`)
/// makes the node dirty too. The hierarchy is checked in the
/// same walk: if any node entity appeared, disappeared or moved in storage
/// (a component added or removed), the flat order is rebuilt and every node
/// is recomputed; if nodes only have another `Parent`, the links are patched
/// and the order re-derived, and the moved subtrees are recomputed
/// ([`PropagationStats::rebuilt`] is set either way).
///
/// A node whose `Parent` names a dead entity or a non-node is treated as a
/// root and counted in [`PropagationStats::orphans`]; parent loops made by
/// hand are cut and counted in [`PropagationStats::cycles_broken`]. Use
/// [`validate`](crate::validate) to list such problems.
///
/// # Reads and writes
///
/// Reads `LocalTransform`, `Parent`, `Inherit`; writes `WorldTransform`.
///
/// # Ordering
///
/// Run after everything that writes `LocalTransform` in the frame (game
/// logic, animation sampling) and before anything that reads
/// `WorldTransform` (rendering, physics sync).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache, WorldTransform};
///
/// let mut world = hecs::World::new();
/// let root = world.spawn_node(LocalTransform::from_translation(Vec3::X));
/// let leaf = world.spawn_child(root, LocalTransform::from_translation(Vec3::Y))?;
/// let mut cache = TransformCache::new();
///
/// let stats = propagate_transforms(&mut world, &mut cache);
/// assert_eq!((stats.nodes, stats.updated), (2, 2));
/// assert_eq!(world.get::<&WorldTransform>(leaf)?.translation, Vec3::new(1.0, 1.0, 0.0));
///
/// // A write through a plain query is seen by the next pass.
/// for local in world.query_mut::<&mut LocalTransform>() {
///     local.translation.z = 2.0;
/// }
/// let stats = propagate_transforms(&mut world, &mut cache);
/// assert_eq!(stats.updated, 2);
/// assert_eq!(world.get::<&WorldTransform>(leaf)?.translation, Vec3::new(1.0, 1.0, 4.0));
///
/// // Nothing changed: nothing is recomputed.
/// assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn propagate_transforms(world: &mut World, cache: &mut TransformCache) -> PropagationStats {
    let child_requests =
        crate::requests::apply_requests(world, &mut cache.requests, &mut cache.refused);
    let stats = propagate_pass(world, cache);
    PropagationStats {
        child_requests,
        refused_requests: cache.refused.len(),
        ..stats
    }
}

/// [`propagate_transforms`] after the requests.
fn propagate_pass(world: &mut World, cache: &mut TransformCache) -> PropagationStats {
    cache.tasks = 1;
    cache.passes += 1;
    cache.poison = Vec4::ZERO;
    cache.watch_for_clear(world);
    if let Some(stats) = cache.tracked_pass(world) {
        return stats;
    }
    #[cfg(feature = "parallel")]
    let fused = match cache.fused_parallel(world) {
        Some(fused) => fused,
        None => cache.fused(world),
    };
    #[cfg(not(feature = "parallel"))]
    let fused = cache.fused(world);
    let (rebuilt, updated) = match fused {
        Fused::Done(updated) => (false, updated),
        Fused::Mismatch => {
            // The walk stopped at a difference, having written some nodes
            // (their cached copies are current now, so the gather will not
            // see them as changed): recompute those again, so that their
            // descendants past the stop follow. `changed` names exactly
            // those (the walk cleared what it did not reach).
            // (A walk that stopped although the gather finds nothing
            // changed would be a bug here: the full rebuild is the safe
            // answer.) What it wrote is written again, and probed again.
            cache.poison = Vec4::ZERO;
            match cache.gather(world) {
                Gather::Rebuild | Gather::Same => cache.rebuild(world),
                Gather::Relinked => {
                    for (dirty, &changed) in cache.dirty.iter_mut().zip(&cache.changed) {
                        *dirty |= changed;
                    }
                    cache.any_dirty = true;
                }
            }
            (true, cache.run(world))
        }
        Fused::NotApplicable => {
            let rebuilt = match cache.gather(world) {
                Gather::Same => false,
                Gather::Relinked => true,
                Gather::Rebuild => {
                    cache.rebuild(world);
                    true
                }
            };
            (rebuilt, cache.run(world))
        }
    };
    cache.stable = !rebuilt;
    cache.last_updated = updated;
    let unmarked = cache.end_full_pass(world);
    PropagationStats {
        unmarked,
        ..cache.stats(rebuilt, updated)
    }
}
