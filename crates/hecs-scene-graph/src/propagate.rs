use crate::{Inherit, LocalTransform, Parent, WorldTransform};
use hecs::{Entity, With, World};

/// Marks a root in [`Topology::parents`].
pub const NO_PARENT: u32 = u32::MAX;

/// A hierarchy flattened for propagation: node `i` of some slices has
/// parent `parents[i]` (or [`NO_PARENT`]), and `order` lists every node once,
/// each parent before its children (depth first, so a subtree is
/// contiguous in `order`).
///
/// Built once per hierarchy change by [`Topology::from_parents`], which
/// checks its input, so a `Topology` is always valid.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Topology {
    order: Vec<u32>,
    parents: Vec<u32>,
    cycles_broken: usize,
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
    #[must_use]
    pub fn from_parents(parents: &[u32]) -> Self {
        let mut t = Self::default();
        t.rebuild(parents);
        t
    }

    /// Rebuilds in place, reusing the allocations.
    pub(crate) fn rebuild(&mut self, parents: &[u32]) {
        let n = parents.len();
        assert!(n < NO_PARENT as usize, "too many nodes for u32 indices");
        self.parents.clear();
        self.parents.extend(
            parents
                .iter()
                .map(|&p| if (p as usize) < n { p } else { NO_PARENT }),
        );
        // Children in CSR form, in index order.
        let mut start = vec![0u32; n + 1];
        for &p in &self.parents {
            if p != NO_PARENT {
                start[p as usize + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut kids = vec![0u32; start[n] as usize];
        for (i, &p) in self.parents.iter().enumerate() {
            if p != NO_PARENT {
                kids[fill[p as usize] as usize] = i as u32;
                fill[p as usize] += 1;
            }
        }
        let mut visited = vec![false; n];
        self.order.clear();
        self.order.reserve(n);
        self.cycles_broken = 0;
        let mut stack: Vec<u32> = Vec::new();
        let mut walk = |root: u32, order: &mut Vec<u32>, visited: &mut [bool]| {
            stack.push(root);
            visited[root as usize] = true;
            while let Some(i) = stack.pop() {
                order.push(i);
                let (a, b) = (start[i as usize] as usize, start[i as usize + 1] as usize);
                for &c in kids[a..b].iter().rev() {
                    if !visited[c as usize] {
                        visited[c as usize] = true;
                        stack.push(c);
                    }
                }
            }
        };
        for i in 0..n {
            if self.parents[i] == NO_PARENT {
                walk(i as u32, &mut self.order, &mut visited);
            }
        }
        // Whatever is left hangs off a loop of parent links: walk up from it
        // to the first node met twice, which lies on the loop, and cut there.
        let mut stamp = vec![NO_PARENT; n];
        for i in 0..n {
            if !visited[i] {
                let mut j = i;
                while stamp[j] != i as u32 {
                    stamp[j] = i as u32;
                    j = self.parents[j] as usize;
                }
                self.parents[j] = NO_PARENT;
                self.cycles_broken += 1;
                walk(j as u32, &mut self.order, &mut visited);
            }
        }
    }

    /// Number of nodes.
    #[must_use]
    pub fn len(&self) -> usize {
        self.parents.len()
    }

    /// Whether there are no nodes.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// The nodes, parents before children.
    #[must_use]
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// The parent of each node ([`NO_PARENT`] for roots, including the
    /// nodes made roots to break a cycle).
    #[must_use]
    pub fn parents(&self) -> &[u32] {
        &self.parents
    }

    /// How many parent loops were cut.
    #[must_use]
    pub fn cycles_broken(&self) -> usize {
        self.cycles_broken
    }
}

/// Slice lengths given to [`propagate_slices`] that do not match the
/// topology.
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
/// (SEMANTICS §2) and `changed[i] = true`; every other node gets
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
/// use hecs_scene_graph::{propagate_slices, Inherit, LocalTransform, Topology, WorldTransform, NO_PARENT};
///
/// let topology = Topology::from_parents(&[NO_PARENT, 0]);
/// let locals = [LocalTransform::from_translation(Vec3::X); 2];
/// let mut worlds = [WorldTransform::IDENTITY; 2];
/// let mut changed = [false; 2];
/// let n = propagate_slices(&topology, &locals, &[Inherit::ALL; 2], &[true, false], &mut worlds, &mut changed)?;
/// assert_eq!(n, 2);
/// assert_eq!(worlds[1].translation, Vec3::new(2.0, 0.0, 0.0));
/// # Ok::<(), hecs_scene_graph::LengthMismatch>(())
/// ```
pub fn propagate_slices(
    topology: &Topology,
    locals: &[LocalTransform],
    inherit: &[Inherit],
    dirty: &[bool],
    worlds: &mut [WorldTransform],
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
    let parents = topology.parents();
    let mut updated = 0;
    for &i in topology.order() {
        let i = i as usize;
        let p = parents[i];
        let recompute = dirty[i] || (p != NO_PARENT && changed[p as usize]);
        changed[i] = recompute;
        if recompute {
            updated += 1;
            worlds[i] = if p == NO_PARENT {
                WorldTransform::from(locals[i])
            } else {
                worlds[p as usize].compose(&locals[i], inherit[i])
            };
        }
    }
    Ok(updated)
}

/// What one [`propagate_transforms`] pass did and found.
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
}

/// State [`propagate_transforms`] keeps across frames: the flat,
/// topologically sorted view of the hierarchy and the last propagated local
/// and world transforms. Use one cache per `World`.
///
/// Every array is indexed by the position of the node in the `hecs` query
/// over nodes, so gathering and scattering walk the `World`'s storage in
/// order; the topology gives the parents-first order for the kernel.
#[derive(Debug, Default)]
pub struct TransformCache {
    entities: Vec<Entity>,
    parent_entities: Vec<Option<Entity>>,
    locals: Vec<LocalTransform>,
    inherit: Vec<Inherit>,
    dirty: Vec<bool>,
    changed: Vec<bool>,
    worlds: Vec<WorldTransform>,
    topology: Topology,
    orphans: usize,
    /// Entity id → query position, reused across rebuilds.
    slot_of_id: Vec<u32>,
    parent_index: Vec<u32>,
}

impl TransformCache {
    /// An empty cache; the first pass fills it.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets everything: the next pass rebuilds and recomputes every node.
    pub fn clear(&mut self) {
        self.entities.clear();
    }

    /// The flat topology of the last pass.
    #[must_use]
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// Gathers from the world; returns `false` when the set of nodes, their
    /// order in storage or a parent link differs from the cache.
    fn gather(&mut self, world: &mut World) -> bool {
        let n = self.entities.len();
        let mut k = 0;
        for (entity, local, parent, inherit) in world.query_mut::<With<
            (Entity, &LocalTransform, Option<&Parent>, Option<&Inherit>),
            &WorldTransform,
        >>() {
            if k >= n
                || self.entities[k] != entity
                || self.parent_entities[k] != parent.map(|p| p.0)
            {
                return false;
            }
            let inherit = inherit.copied().unwrap_or_default();
            let dirty = self.locals[k] != *local || self.inherit[k] != inherit;
            if dirty {
                self.locals[k] = *local;
                self.inherit[k] = inherit;
            }
            self.dirty[k] = dirty;
            k += 1;
        }
        k == n
    }

    /// Reads every node afresh and rebuilds the topology; every node is
    /// dirty afterwards.
    fn rebuild(&mut self, world: &mut World) {
        self.entities.clear();
        self.parent_entities.clear();
        self.locals.clear();
        self.inherit.clear();
        for (entity, local, parent, inherit) in world.query_mut::<With<
            (Entity, &LocalTransform, Option<&Parent>, Option<&Inherit>),
            &WorldTransform,
        >>() {
            self.entities.push(entity);
            self.parent_entities.push(parent.map(|p| p.0));
            self.locals.push(*local);
            self.inherit.push(inherit.copied().unwrap_or_default());
        }
        let n = self.entities.len();
        self.slot_of_id.clear();
        for (k, e) in self.entities.iter().enumerate() {
            let id = e.id() as usize;
            if id >= self.slot_of_id.len() {
                self.slot_of_id.resize(id + 1, NO_PARENT);
            }
            self.slot_of_id[id] = k as u32;
        }
        self.orphans = 0;
        self.parent_index.clear();
        for p in &self.parent_entities {
            let index = match p {
                None => NO_PARENT,
                Some(p) => match self.slot_of_id.get(p.id() as usize) {
                    Some(&k) if k != NO_PARENT && self.entities[k as usize] == *p => k,
                    _ => {
                        self.orphans += 1;
                        NO_PARENT
                    }
                },
            };
            self.parent_index.push(index);
        }
        self.topology.rebuild(&self.parent_index);
        self.dirty.clear();
        self.dirty.resize(n, true);
        self.changed.clear();
        self.changed.resize(n, false);
        self.worlds.clear();
        self.worlds.resize(n, WorldTransform::IDENTITY);
    }

    fn scatter(&self, world: &mut World) {
        let rows = world.query_mut::<With<&mut WorldTransform, &LocalTransform>>();
        for ((out, &changed), w) in rows.into_iter().zip(&self.changed).zip(&self.worlds) {
            if changed {
                *out = *w;
            }
        }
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
/// The cache holds a copy of each node's local transform and flags as of
/// the last pass; the gather compares the `World`'s values against it. This
/// is sound whatever path a write took (a [`NodeMut`](crate::NodeMut)
/// operation, a plain `hecs` query, a component replacement), because it
/// looks at values, not at who wrote them. The hierarchy is checked in the
/// same walk: if any node entity appeared, disappeared, moved in storage
/// (a component added or removed) or has another `Parent`, the flat order is
/// rebuilt and every node is recomputed.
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
    let rebuilt = !cache.gather(world);
    if rebuilt {
        cache.rebuild(world);
    }
    let updated = propagate_slices(
        &cache.topology,
        &cache.locals,
        &cache.inherit,
        &cache.dirty,
        &mut cache.worlds,
        &mut cache.changed,
    )
    .unwrap_or(0);
    cache.scatter(world);
    PropagationStats {
        nodes: cache.entities.len(),
        updated,
        rebuilt,
        orphans: cache.orphans,
        cycles_broken: cache.topology.cycles_broken(),
    }
}
