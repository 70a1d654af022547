//! World bounds of nodes and objects (OGRE's `SceneNode::_updateBounds`),
//! kept in a flat depth-first order that the queries walk
//! (docs/SEMANTICS.md §7).

use crate::aabb::{Bounds, PackedBounds};
use crate::components::Link;
use crate::propagate::{heap, index_by_id, refill, set_index};
use crate::{
    Aabb, AttachedTo, Children, LocalBounds, NO_PARENT, Objects, QueryMask, TransformCache,
    Visible, WorldTransformA,
};
use hecs::{Entity, World};

/// Which nodes a bounds pass takes as moved.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Moved {
    All,
    /// Those the propagation pass recomputed.
    Changed,
    None,
}

/// What one [`update_bounds`] pass did.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::*;
///
/// let mut world = hecs::World::new();
/// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
/// let root = world.spawn_node(LocalTransform::IDENTITY);
/// let arm = world.spawn_child(root, LocalTransform::IDENTITY)?;
/// let mesh = world.spawn((LocalBounds(Aabb::new(Vec3::ZERO, Vec3::ONE)?),));
/// world.attach_object(arm, mesh)?;
/// propagate_transforms(&mut world, &mut cache);
/// let first = update_bounds(&world, &cache, &mut bounds);
/// assert_eq!((first.nodes, first.objects, first.rebuilt), (2, 1, true));
/// world.node_mut(arm)?.translate(Vec3::X, TransformSpace::Parent)?;
/// propagate_transforms(&mut world, &mut cache);
/// let moved = update_bounds(&world, &cache, &mut bounds);
/// assert_eq!((moved.objects_updated, moved.nodes_updated, moved.rebuilt), (1, 2, false));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct BoundsStats {
    /// Nodes in the depth-first order.
    pub nodes: usize,
    /// Attached objects (with or without a box).
    pub objects: usize,
    /// Object world boxes recomputed.
    pub objects_updated: usize,
    /// Node world boxes recomputed.
    pub nodes_updated: usize,
    /// Whether the depth-first order was rebuilt (first pass, or the
    /// hierarchy or the attachments changed).
    pub rebuilt: bool,
}

/// The world boxes of every node and attached object, and the flat
/// depth-first order of the hierarchy that queries walk. Kept across frames
/// by [`update_bounds`]; read with [`node_bounds`](Self::node_bounds),
/// [`object_bounds`](Self::object_bounds) and the query methods.
///
/// Nodes are kept in depth-first pre-order: roots in the order of their
/// entity ids (spawn order in a world where nothing was despawned), then
/// each node's children in [`Children`] order; each node's objects in
/// [`Objects`] order. `skip[i]` is the position after node `i`'s subtree,
/// so a query that finds a node's box out of reach jumps over its whole
/// subtree.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::*;
///
/// let mut world = hecs::World::new();
/// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
/// let root = world.spawn_node(LocalTransform::IDENTITY);
/// let arm = world.spawn_child(root, LocalTransform::from_translation(Vec3::new(5.0, 0.0, 0.0)))?;
/// let hand = world.spawn((LocalBounds(Aabb::new(Vec3::ZERO, Vec3::ONE)?),));
/// world.attach_object(arm, hand)?;
/// propagate_transforms(&mut world, &mut cache);
/// update_bounds(&world, &cache, &mut bounds);
/// // A node's box holds its children's.
/// let expected = Aabb::new(Vec3::new(5.0, 0.0, 0.0), Vec3::new(6.0, 1.0, 1.0))?;
/// assert_eq!(bounds.node_bounds(root), Some(expected));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Default)]
pub struct BoundsCache {
    /// Per node, in pre-order, then one end record whose `first_object`
    /// closes the last node's object range. One record per node, so that a
    /// dirty node costs one cache line, not one per array.
    pub(crate) nodes: Vec<NodeRecord>,
    pub(crate) entity: Vec<Entity>,
    /// Propagation slot → pre-order position.
    pos_of_slot: Vec<u32>,
    /// Every node's slot is its position (the propagation order is the
    /// pre-order, as in a scene spawned depth first).
    slot_is_position: bool,
    /// Why a node must be visited this pass ([`QUEUED_BOX`],
    /// [`QUEUED_OBJECTS`]; 0: it need not be).
    queued: Vec<u8>,
    // Per object, in pre-order.
    pub(crate) objects: Vec<ObjectRecord>,
    pub(crate) object: Vec<Entity>,
    pub(crate) object_node: Vec<u32>,
    pub(crate) visible: Vec<bool>,
    pub(crate) mask: Vec<u32>,
    /// The objects' rows in `hecs` storage order: id, attachment stamp
    /// (unique to one `AttachedTo` value, so it stands for the node too)
    /// and pre-order index (`NO_PARENT`: attached to a node the order does
    /// not have).
    stored_id: Vec<u32>,
    stored_link: Vec<Link>,
    stored_j: Vec<u32>,
    /// Each row's `LocalBounds`, `Visible` and `QueryMask` as last read.
    stored_local: Vec<[u32; 6]>,
    stored_visible: Vec<Visible>,
    stored_mask: Vec<QueryMask>,
    /// Entity id → pre-order position of the node / index of the object.
    pos_of_id: Vec<u32>,
    object_of_id: Vec<u32>,
    /// The propagation rebuild and pass the order and boxes are for.
    pub(crate) built_for: Option<u64>,
    /// The propagation cache's node set (`TransformCache::node_set`) the
    /// object lists were read for.
    built_nodes: Option<u64>,
    pub(crate) pass_seen: Option<u64>,
    scratch: OrderScratch,
}

/// The buffers [`BoundsCache`] orders the nodes with, kept between
/// rebuilds.
#[derive(Debug, Default)]
struct OrderScratch {
    /// Node `k`'s children are `kids[first[k] .. first[k + 1]]`.
    first: Vec<u32>,
    kids: Vec<u32>,
    fill: Vec<u32>,
    rank: Vec<u32>,
    roots: Vec<u32>,
    /// (slot, parent position) still to visit.
    stack: Vec<(u32, u32)>,
    /// (node position, id, object) of the objects their node does not list.
    unlisted: Vec<(u32, u32, Entity)>,
    /// Node slot `s`'s `Objects` list is `listed[listed_at[s] .. listed_at[s + 1]]`.
    listed_at: Vec<u32>,
    listed: Vec<Entity>,
    /// By object id: the object and the node its `AttachedTo` names.
    attached: Vec<Option<(Entity, Entity)>>,
    /// What a re-layout moves from (`BoundsCache::reorder`).
    old_nodes: Vec<NodeRecord>,
    old_pos_of_slot: Vec<u32>,
    old_objects: Vec<ObjectRecord>,
    old_object: Vec<Entity>,
    old_visible: Vec<bool>,
    old_mask: Vec<u32>,
    /// Old object index → new one.
    moved_to: Vec<u32>,
}

/// A node of the pre-order: its world box and its links.
#[derive(Clone, Copy, Debug)]
pub(crate) struct NodeRecord {
    /// Lane-aligned: children write it and the node reads it right after,
    /// which a packed box's split loads and stores would stall on.
    pub(crate) bounds: Bounds,
    /// The position after the node's subtree.
    pub(crate) skip: u32,
    /// The parent's position, or [`NO_PARENT`]; [`LAST_CHILD`] set when
    /// the node is its parent's last child.
    parent: u32,
    /// The node's objects are `first_object .. ` the next record's.
    pub(crate) first_object: u32,
    /// The node's slot in the propagation cache.
    pub(crate) slot: u32,
}

/// An attached object: its local box and its world box, side by side (one
/// cache line), as the pass reads one and writes the other.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ObjectRecord {
    local: PackedBounds,
    pub(crate) bounds: PackedBounds,
}

/// The flag of [`NodeRecord::parent`] that marks a parent's last child (the
/// first of its children in reverse pre-order).
const LAST_CHILD: u32 = 1 << 31;

/// A child's box changed: the node's box must be recomputed.
const QUEUED_BOX: u8 = 1;
/// The node moved, or an object's local box changed: its objects' world
/// boxes must be recomputed.
const QUEUED_OBJECTS: u8 = 2;

/// Computes the world box of every attached object (its [`LocalBounds`]
/// transformed by its node's world matrix) and of every node (the union of
/// its objects' and its children's boxes; OGRE's `_updateBounds`, which
/// ignores visibility), children before parents, recomputing only what
/// changed: a node whose world transform changed in the last propagation
/// (or auto-tracking), whose objects or their local boxes changed, or one
/// of whose children's box changed. A node with neither objects with boxes
/// nor such children has no box (docs/SEMANTICS.md §7).
///
/// Reads the objects' [`AttachedTo`], [`LocalBounds`], [`Visible`] and
/// [`QueryMask`], the nodes' [`Children`] and [`Objects`], and what the last
/// pass of `transforms` computed; writes only `bounds`.
///
/// # Ordering
///
/// After [`propagate_transforms`](crate::propagate_transforms) and
/// [`track_targets`](crate::track_targets) with the same `transforms`, once
/// per pass: it reads which nodes that pass recomputed (if a pass was
/// missed, every node is checked instead).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::*;
///
/// let mut world = hecs::World::new();
/// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
/// let node = world.spawn_node(LocalTransform::from_scale(Vec3::splat(2.0)));
/// let mesh = world.spawn((LocalBounds(Aabb::new(Vec3::ZERO, Vec3::ONE)?),));
/// world.attach_object(node, mesh)?;
/// propagate_transforms(&mut world, &mut cache);
/// let stats = update_bounds(&world, &cache, &mut bounds);
/// assert_eq!(stats.objects_updated, 1);
/// assert_eq!(bounds.node_bounds(node), Some(Aabb::new(Vec3::ZERO, Vec3::splat(2.0))?));
/// // Nothing moved since: nothing is recomputed.
/// propagate_transforms(&mut world, &mut cache);
/// assert_eq!(update_bounds(&world, &cache, &mut bounds).objects_updated, 0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn update_bounds(
    world: &World,
    transforms: &TransformCache,
    bounds: &mut BoundsCache,
) -> BoundsStats {
    let stale = bounds.built_for != Some(transforms.rebuilds);
    let rebuilt =
        if stale && bounds.built_nodes == Some(transforms.node_set) && bounds.same_objects(world) {
            // A relink (the same nodes, other parents) of the same objects:
            // they are laid out again in the new order, not read again.
            bounds.reorder(world, transforms);
            true
        } else if stale || !bounds.same_objects(world) {
            bounds.rebuild(world, transforms);
            true
        } else {
            false
        };
    // Which nodes moved: those the pass after the last one seen recomputed;
    // none for the same pass again; every node when a pass was missed.
    let moved = match bounds.pass_seen {
        _ if rebuilt => Moved::All,
        Some(p) if p == transforms.passes => Moved::None,
        Some(p) if p + 1 == transforms.passes => Moved::Changed,
        _ => Moved::All,
    };
    bounds.pass_seen = Some(transforms.passes);
    // Without objects every box is null, as the rebuild left them: a scene
    // with no objects pays for a bounds pass a look at its columns.
    let (objects_updated, nodes_updated) = if bounds.object.is_empty() {
        (0, 0)
    } else {
        bounds.recompute(transforms, moved)
    };
    BoundsStats {
        nodes: bounds.entity.len(),
        objects: bounds.object.len(),
        objects_updated,
        nodes_updated,
        rebuilt,
    }
}

impl BoundsCache {
    /// An empty cache: the first [`update_bounds`] builds everything.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::BoundsCache;
    ///
    /// let bounds = BoundsCache::new();
    /// assert!(bounds.nodes().is_empty());
    /// assert_eq!(bounds.heap_bytes(), 0);
    /// ```
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The world box of `node` after the last [`update_bounds`] (`None`:
    /// no box, or not a node the pass saw).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::*;
    ///
    /// let mut world = hecs::World::new();
    /// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    /// let node = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// let empty = world.spawn_node(LocalTransform::IDENTITY);
    /// let mesh = world.spawn((LocalBounds(Aabb::new(Vec3::ZERO, Vec3::ONE)?),));
    /// world.attach_object(node, mesh)?;
    /// propagate_transforms(&mut world, &mut cache);
    /// update_bounds(&world, &cache, &mut bounds);
    /// assert_eq!(bounds.node_bounds(node), Some(Aabb::new(Vec3::X, Vec3::new(2.0, 1.0, 1.0))?));
    /// assert_eq!(bounds.node_bounds(empty), None); // no objects, no children
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn node_bounds(&self, node: Entity) -> Option<Aabb> {
        let i = self.position(node)? as usize;
        self.nodes[i].bounds.get()
    }

    /// The world box of the attached `object` after the last
    /// [`update_bounds`] (`None`: no [`LocalBounds`], or not attached to a
    /// node the pass saw).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::*;
    ///
    /// let mut world = hecs::World::new();
    /// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    /// let node = world.spawn_node(LocalTransform::from_translation(Vec3::Y));
    /// let mesh = world.spawn((LocalBounds(Aabb::new(Vec3::ZERO, Vec3::ONE)?),));
    /// let marker = world.spawn(()); // no LocalBounds
    /// world.attach_object(node, mesh)?;
    /// world.attach_object(node, marker)?;
    /// propagate_transforms(&mut world, &mut cache);
    /// update_bounds(&world, &cache, &mut bounds);
    /// assert_eq!(bounds.object_bounds(mesh), Some(Aabb::new(Vec3::Y, Vec3::new(1.0, 2.0, 1.0))?));
    /// assert_eq!(bounds.object_bounds(marker), None);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn object_bounds(&self, object: Entity) -> Option<Aabb> {
        let j = *self.object_of_id.get(object.id() as usize)? as usize;
        (self.object.get(j) == Some(&object))
            .then(|| self.objects[j].bounds.get())
            .flatten()
    }

    /// The heap memory the cache holds (the capacities of its buffers), in
    /// bytes.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::*;
    ///
    /// let mut world = hecs::World::new();
    /// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    /// assert_eq!(bounds.heap_bytes(), 0);
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mesh = world.spawn((LocalBounds(Aabb::new(Vec3::ZERO, Vec3::ONE)?),));
    /// world.attach_object(node, mesh)?;
    /// propagate_transforms(&mut world, &mut cache);
    /// update_bounds(&world, &cache, &mut bounds);
    /// assert!(bounds.heap_bytes() > 0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        let o = &self.scratch;
        [
            heap(&self.nodes),
            heap(&self.entity),
            heap(&self.pos_of_slot),
            heap(&self.queued),
            heap(&self.objects),
            heap(&self.object),
            heap(&self.object_node),
            heap(&self.visible),
            heap(&self.mask),
            heap(&self.stored_id),
            heap(&self.stored_link),
            heap(&self.stored_j),
            heap(&self.stored_local),
            heap(&self.stored_visible),
            heap(&self.stored_mask),
            heap(&self.pos_of_id),
            heap(&self.object_of_id),
            heap(&o.first),
            heap(&o.kids),
            heap(&o.fill),
            heap(&o.rank),
            heap(&o.roots),
            heap(&o.stack),
            heap(&o.unlisted),
            heap(&o.listed_at),
            heap(&o.listed),
            heap(&o.attached),
            heap(&o.old_nodes),
            heap(&o.old_pos_of_slot),
            heap(&o.old_objects),
            heap(&o.old_object),
            heap(&o.old_visible),
            heap(&o.old_mask),
            heap(&o.moved_to),
        ]
        .iter()
        .sum()
    }

    /// The nodes in the order queries report them: depth-first, roots by
    /// entity id, children in [`Children`] order.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::*;
    ///
    /// let mut world = hecs::World::new();
    /// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    /// let root = world.spawn_node(LocalTransform::IDENTITY);
    /// let a = world.spawn_child(root, LocalTransform::IDENTITY)?;
    /// let b = world.spawn_child(root, LocalTransform::IDENTITY)?;
    /// let a1 = world.spawn_child(a, LocalTransform::IDENTITY)?;
    /// propagate_transforms(&mut world, &mut cache);
    /// update_bounds(&world, &cache, &mut bounds);
    /// assert_eq!(bounds.nodes(), &[root, a, a1, b]); // depth first
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn nodes(&self) -> &[Entity] {
        &self.entity
    }

    /// Walks the objects' rows in storage order: whether they are the
    /// objects (and nodes) of the order, comparing entity ids and
    /// attachments (by link stamp: a re-attachment, which may reorder a
    /// node's objects or put a new object at a despawned one's id and row,
    /// has a new one) column by column; updates their local boxes,
    /// flags and masks on the way, marking changed boxes.
    fn same_objects(&mut self, world: &World) -> bool {
        let mut k = 0;
        for a in world.archetypes() {
            let Some(at) = a.get::<&AttachedTo>() else {
                continue;
            };
            let ids = a.ids();
            let end = k + ids.len();
            let (Some(stored_ids), Some(links)) =
                (self.stored_id.get(k..end), self.stored_link.get(k..end))
            else {
                return false;
            };
            if ids != stored_ids || !same_by(&at, links, |at| at.1) {
                return false;
            }
            // Whole columns against their copies: the usual frame changes
            // nothing here, and a slice compare streams.
            let local = a.get::<&LocalBounds>();
            let visible = a.get::<&Visible>();
            let mask = a.get::<&QueryMask>();
            // A missing column reads as the defaults (no box, visible,
            // every bit), which the copy must then hold too.
            let (l, v, m) = (
                &self.stored_local[k..end],
                &self.stored_visible[k..end],
                &self.stored_mask[k..end],
            );
            let same = match local.as_deref() {
                Some(c) => same_boxes(c, l),
                None => l.iter().all(|b| *b == NO_BOX),
            } && match visible.as_deref() {
                Some(c) => same_by(c, v, |x| *x),
                None => v.iter().all(|x| *x == Visible::default()),
            } && match mask.as_deref() {
                Some(c) => same_by(c, m, |x| *x),
                None => m.iter().all(|x| *x == QueryMask::default()),
            };
            if !same {
                for row in 0..ids.len() {
                    let (l, v, m) = (
                        local.as_ref().map(|c| &c[row]),
                        visible.as_ref().map(|c| &c[row]),
                        mask.as_ref().map(|c| &c[row]),
                    );
                    self.store_row(k + row, l, v, m);
                }
            }
            k = end;
        }
        k == self.stored_id.len()
    }

    /// Copies row `k`'s values into the storage-order copies and gives them
    /// to its object.
    fn store_row(
        &mut self,
        k: usize,
        local: Option<&LocalBounds>,
        visible: Option<&Visible>,
        mask: Option<&QueryMask>,
    ) {
        // Rows of an archetype without the column keep the default copy,
        // never compared.
        self.stored_local[k] = local.map_or(NO_BOX, box_bits);
        self.stored_visible[k] = visible.copied().unwrap_or_default();
        self.stored_mask[k] = mask.copied().unwrap_or_default();
        let j = self.stored_j[k];
        if j != NO_PARENT {
            self.take_object(j as usize, local, visible, mask);
        }
    }

    /// Records object `j`'s current values.
    #[inline(always)]
    fn take_object(
        &mut self,
        j: usize,
        local: Option<&LocalBounds>,
        visible: Option<&Visible>,
        mask: Option<&QueryMask>,
    ) {
        let local = Bounds::of(local.map(|l| &l.0));
        if !local.same(&self.objects[j].local.load()) {
            self.objects[j].local = PackedBounds::store(&local);
            self.queued[self.object_node[j] as usize] |= QUEUED_OBJECTS;
        }
        self.visible[j] = visible.is_none_or(|v| v.0);
        self.mask[j] = mask.map_or(u32::MAX, |m| m.0);
    }

    /// Recomputes object and node boxes, children before parents (reverse
    /// pre-order), for the nodes taken as `moved`, the nodes with a changed
    /// local box, and (when a box changes) their ancestors: the moved nodes
    /// are flagged in `queued` (which already holds the nodes with a
    /// changed local box), then one reverse pass visits the flagged nodes,
    /// a clean node costing a read of its flag. (Transforming the moved
    /// nodes' objects in the flagging loop, for more reads in flight, was
    /// slower: the reverse pass then reads the same records again.) When
    /// every node moved, [`recompute_all`](Self::recompute_all) does the
    /// same work faster.
    fn recompute(&mut self, transforms: &TransformCache, moved: Moved) -> (usize, usize) {
        if moved == Moved::All || (moved == Moved::Changed && transforms.all_changed()) {
            return self.recompute_all(transforms);
        }
        if moved == Moved::Changed && self.slot_is_position {
            for (q, &c) in self.queued.iter_mut().zip(&transforms.changed) {
                *q |= u8::from(c) * QUEUED_OBJECTS;
            }
        } else if moved == Moved::Changed {
            for (slot, _) in transforms.changed.iter().enumerate().filter(|(_, c)| **c) {
                self.queued[self.pos_of_slot[slot] as usize] |= QUEUED_OBJECTS;
            }
        }
        let mut counts = (0, 0);
        for i in (0..self.entity.len()).rev() {
            let queued = std::mem::take(&mut self.queued[i]);
            if queued != 0 {
                let objects = if queued & QUEUED_OBJECTS != 0 {
                    counts.0 += self.object_count(i);
                    // In the usual order (pre-order = propagation order) the
                    // world is found without waiting for the record's slot.
                    let slot = if self.slot_is_position {
                        i
                    } else {
                        self.nodes[i].slot as usize
                    };
                    self.transform_objects(i, &transforms.worlds[slot])
                } else {
                    self.objects_union(i)
                };
                counts.1 += 1;
                self.update_node(i, objects);
            }
        }
        counts
    }

    /// Node `i`'s objects' world boxes under its world transform `world`;
    /// returns their union.
    #[inline(always)]
    fn transform_objects(&mut self, i: usize, world: &WorldTransformA) -> Bounds {
        let range = self.nodes[i].first_object as usize..self.nodes[i + 1].first_object as usize;
        let mut union = Bounds::NULL;
        for o in &mut self.objects[range] {
            let b = o.local.load().transformed(world);
            o.bounds = PackedBounds::store(&b);
            union = union.union(&b);
        }
        union
    }

    /// How many objects node `i` has.
    #[inline(always)]
    fn object_count(&self, i: usize) -> usize {
        (self.nodes[i + 1].first_object - self.nodes[i].first_object) as usize
    }

    /// The union of node `i`'s objects' world boxes as they are.
    #[inline(always)]
    fn objects_union(&self, i: usize) -> Bounds {
        let range = self.nodes[i].first_object as usize..self.nodes[i + 1].first_object as usize;
        self.objects[range]
            .iter()
            .fold(Bounds::NULL, |b, o| b.union(&o.bounds.load()))
    }

    /// Every node moved: each node's box is its objects' and the union its
    /// children pushed up (the last child, which comes first in reverse
    /// pre-order, sets its parent's; the others widen it), so no node looks
    /// at its children again. Unions are exact (min and max), so the boxes
    /// are those [`update_node`](Self::update_node) gives.
    fn recompute_all(&mut self, transforms: &TransformCache) -> (usize, usize) {
        let n = self.entity.len();
        for i in (0..n).rev() {
            let NodeRecord {
                skip, parent, slot, ..
            } = self.nodes[i];
            let w = &transforms.worlds[slot as usize];
            let b = if skip as usize > i + 1 {
                self.nodes[i].bounds
            } else {
                Bounds::NULL
            };
            let b = b.union(&self.transform_objects(i, w));
            self.nodes[i].bounds = b;
            if parent != NO_PARENT {
                // The last child sets its parent's box, without reading the
                // parent; its siblings widen it.
                let p = &mut self.nodes[(parent & !LAST_CHILD) as usize].bounds;
                *p = if parent & LAST_CHILD != 0 {
                    b
                } else {
                    p.union(&b)
                };
            }
        }
        self.queued.fill(0);
        (self.object.len(), n)
    }

    /// The per-node step of the bounds pass: node `i`'s box from its
    /// objects' (their union `objects`) and its children's world boxes; a
    /// changed box queues the parent.
    #[inline(always)]
    fn update_node(&mut self, i: usize, objects: Bounds) {
        let NodeRecord { skip, parent, .. } = self.nodes[i];
        let mut b = objects;
        let mut c = i + 1;
        while c < skip as usize {
            b = b.union(&self.nodes[c].bounds);
            c = self.nodes[c].skip as usize;
        }
        if !b.same(&self.nodes[i].bounds) {
            self.nodes[i].bounds = b;
            if parent != NO_PARENT {
                self.queued[(parent & !LAST_CHILD) as usize] |= QUEUED_BOX;
            }
        }
    }

    /// Builds the depth-first order and the object lists afresh.
    fn rebuild(&mut self, world: &World, transforms: &TransformCache) {
        self.built_for = Some(transforms.rebuilds);
        self.built_nodes = Some(transforms.node_set);
        self.order_nodes(world, transforms);
        self.list_objects(world, transforms);
        let (n, m) = (self.entity.len(), self.object.len());
        refill(&mut self.queued, n, 0);
        let none = ObjectRecord {
            local: PackedBounds::NULL,
            bounds: PackedBounds::NULL,
        };
        refill(&mut self.objects, m, none);
        refill(&mut self.visible, m, true);
        refill(&mut self.mask, m, u32::MAX);
        self.store_objects(world);
    }

    /// After a relink of the same nodes, with the same objects (checked by
    /// `same_objects`, which took their values): the pre-order derived
    /// again, and each node's objects, records and flags moved, in their
    /// order, to the node's new place. What a [`rebuild`](Self::rebuild)
    /// would give, without reading the objects' columns again: a node's
    /// objects do not depend on where the node is.
    fn reorder(&mut self, world: &World, transforms: &TransformCache) {
        self.built_for = Some(transforms.rebuilds);
        let o = &mut self.scratch;
        std::mem::swap(&mut self.nodes, &mut o.old_nodes);
        std::mem::swap(&mut self.pos_of_slot, &mut o.old_pos_of_slot);
        std::mem::swap(&mut self.objects, &mut o.old_objects);
        std::mem::swap(&mut self.object, &mut o.old_object);
        std::mem::swap(&mut self.visible, &mut o.old_visible);
        std::mem::swap(&mut self.mask, &mut o.old_mask);
        self.order_nodes(world, transforms);
        self.move_objects();
        self.close_object_ranges();
        index_by_id(&mut self.object_of_id, &self.object);
        refill(&mut self.queued, self.entity.len(), 0);
    }

    /// The objects of each node of the new pre-order, taken in their order
    /// from the node's old place (`scratch.old_*`); the storage rows' object
    /// indices follow them.
    fn move_objects(&mut self) {
        let o = &mut self.scratch;
        refill(&mut o.moved_to, o.old_object.len(), NO_PARENT);
        self.objects.clear();
        self.object.clear();
        self.visible.clear();
        self.mask.clear();
        self.object_node.clear();
        for i in 0..self.entity.len() {
            self.nodes[i].first_object = self.object.len() as u32;
            let was = o.old_pos_of_slot[self.nodes[i].slot as usize] as usize;
            let range =
                o.old_nodes[was].first_object as usize..o.old_nodes[was + 1].first_object as usize;
            for j in range {
                o.moved_to[j] = self.object.len() as u32;
                self.objects.push(o.old_objects[j]);
                self.object.push(o.old_object[j]);
                self.visible.push(o.old_visible[j]);
                self.mask.push(o.old_mask[j]);
                self.object_node.push(i as u32);
            }
        }
        for j in &mut self.stored_j {
            if *j != NO_PARENT {
                *j = o.moved_to[*j as usize];
            }
        }
    }

    /// Pushes the end record, whose `first_object` closes the last node's
    /// object range.
    fn close_object_ranges(&mut self) {
        self.nodes.push(NodeRecord {
            bounds: Bounds::NULL,
            skip: 0,
            parent: NO_PARENT,
            first_object: self.object.len() as u32,
            slot: NO_PARENT,
        });
    }

    /// The nodes in pre-order from `transforms`' view of the hierarchy
    /// (its parents, loops cut and orphans as roots), children in
    /// [`Children`] order where listed.
    fn order_nodes(&mut self, world: &World, transforms: &TransformCache) {
        let parents = transforms.topology.parents();
        let entities = &transforms.entities;
        let n = entities.len();
        // Children grouped per parent (slot order within a group), then
        // each group put in its parent's `Children` order: `rank[s]` is
        // slot `s`'s place in its parent's list (unlisted ones last, in
        // slot order). The buffers are kept: a rebuild allocates nothing
        // once they have grown.
        let OrderScratch {
            first,
            kids,
            fill,
            rank,
            roots,
            stack,
            ..
        } = &mut self.scratch;
        refill(first, n + 1, 0);
        roots.clear();
        for (k, &p) in parents.iter().enumerate() {
            match p {
                NO_PARENT => roots.push(k as u32),
                p => first[p as usize + 1] += 1,
            }
        }
        for k in 0..n {
            first[k + 1] += first[k];
        }
        refill(kids, first[n] as usize, 0);
        fill.clear();
        fill.extend_from_slice(first);
        for (k, &p) in parents.iter().enumerate().filter(|&(_, &p)| p != NO_PARENT) {
            kids[fill[p as usize] as usize] = k as u32;
            fill[p as usize] += 1;
        }
        refill(rank, n, u32::MAX);
        // One pass over the `Children` column (a group without a list
        // stays in slot order, as its unlisted children would sort).
        for (e, children) in world.query::<(Entity, &Children)>().iter() {
            let Some(k) = transforms.slot(e) else {
                continue;
            };
            let group = &mut kids[first[k] as usize..first[k + 1] as usize];
            if group.len() < 2 {
                continue;
            }
            // Only this parent's list counts (a hand edit may list a child
            // under another node too).
            for &s in group.iter() {
                rank[s as usize] = u32::MAX;
            }
            for (r, &c) in children.iter().enumerate() {
                if let Some(s) = transforms.slot(c) {
                    rank[s] = r as u32;
                }
            }
            // Unstable (it allocates nothing), the slot breaking ties.
            group.sort_unstable_by_key(|&s| (rank[s as usize], s));
        }
        roots.sort_unstable_by_key(|&k| entities[k as usize].id());
        // Positions keep their top bit for `LAST_CHILD` (2^31 nodes would
        // take hundreds of gigabytes).
        assert!(
            n < LAST_CHILD as usize,
            "too many nodes for the bounds order"
        );
        self.nodes.clear();
        stack.clear();
        stack.extend(roots.iter().rev().map(|&r| (r, NO_PARENT)));
        while let Some((k, parent)) = stack.pop() {
            let here = self.nodes.len() as u32;
            self.nodes.push(NodeRecord {
                bounds: Bounds::NULL,
                skip: 1,
                parent,
                first_object: 0,
                slot: k,
            });
            let group = &kids[first[k as usize] as usize..first[k as usize + 1] as usize];
            stack.extend(group.iter().rev().map(|&c| (c, here)));
        }
        self.entity.clear();
        self.entity
            .extend(self.nodes.iter().map(|r| entities[r.slot as usize]));
        refill(&mut self.pos_of_slot, n, NO_PARENT);
        for (i, r) in self.nodes.iter().enumerate() {
            self.pos_of_slot[r.slot as usize] = i as u32;
        }
        self.slot_is_position = self
            .nodes
            .iter()
            .enumerate()
            .all(|(i, r)| r.slot as usize == i);

        // Subtree sizes, children (later in pre-order) before parents, then
        // the positions after each subtree.
        for i in (0..self.nodes.len()).rev() {
            let (p, size) = (self.nodes[i].parent, self.nodes[i].skip);
            if p != NO_PARENT {
                self.nodes[p as usize].skip += size;
            }
        }
        for (i, r) in self.nodes.iter_mut().enumerate() {
            r.skip += i as u32;
        }
        for i in 0..self.nodes.len() {
            let p = self.nodes[i].parent;
            if p != NO_PARENT && self.nodes[i].skip == self.nodes[p as usize].skip {
                self.nodes[i].parent |= LAST_CHILD;
            }
        }
        index_by_id(&mut self.pos_of_id, &self.entity);
    }

    /// Each node's objects: those whose [`AttachedTo`] names it (the
    /// object's side decides, as [`Parent`](crate::Parent) does for
    /// children), in the node's [`Objects`] order, then any the node does
    /// not list (left by edits behind the API's back) by entity id.
    fn list_objects(&mut self, world: &World, transforms: &TransformCache) {
        self.object.clear();
        self.object_node.clear();
        self.object_of_id.clear();
        self.gather_lists(world, transforms);
        let OrderScratch {
            listed_at,
            listed,
            attached,
            ..
        } = &self.scratch;
        for (i, &node) in self.entity.iter().enumerate() {
            self.nodes[i].first_object = self.object.len() as u32;
            let s = self.nodes[i].slot as usize;
            for &o in &listed[listed_at[s] as usize..listed_at[s + 1] as usize] {
                // An object names one node; a list may hold it twice (an
                // `AttachedTo` removed by hand, then the object attached
                // again), and it counts once.
                let ours = attached.get(o.id() as usize) == Some(&Some((o, node)));
                if ours && !self.is_listed(o) {
                    set_index(&mut self.object_of_id, o, self.object.len());
                    self.object.push(o);
                    self.object_node.push(i as u32);
                }
            }
        }
        self.close_object_ranges();
        self.add_unlisted();
    }

    /// Reads the `Objects` of every node (grouped by node slot) and the
    /// `AttachedTo` of every object into the scratch buffers, a pass over
    /// each column instead of a `World` lookup per node and per object.
    fn gather_lists(&mut self, world: &World, transforms: &TransformCache) {
        let OrderScratch {
            listed_at,
            listed,
            attached,
            ..
        } = &mut self.scratch;
        let n = transforms.entities.len();
        refill(listed_at, n + 1, 0);
        let mut lists = world.query::<(Entity, &Objects)>();
        for (e, objects) in lists.iter() {
            if let Some(s) = transforms.slot(e) {
                listed_at[s + 1] += objects.len() as u32;
            }
        }
        for s in 0..n {
            listed_at[s + 1] += listed_at[s];
        }
        refill(listed, listed_at[n] as usize, Entity::DANGLING);
        for (e, objects) in lists.iter() {
            if let Some(s) = transforms.slot(e) {
                let at = listed_at[s] as usize;
                listed[at..at + objects.len()].copy_from_slice(objects.as_slice());
            }
        }
        attached.clear();
        for (o, at) in world.query::<(Entity, &AttachedTo)>().iter() {
            let id = o.id() as usize;
            if id >= attached.len() {
                attached.resize(id + 1, None);
            }
            attached[id] = Some((o, at.0));
        }
    }

    /// Puts the objects that name a node of the order but are missing
    /// from its [`Objects`] after the listed ones, by entity id, from the
    /// attachments [`gather_lists`](Self::gather_lists) read (no second
    /// pass over the `AttachedTo` column).
    fn add_unlisted(&mut self) {
        let mut unlisted = std::mem::take(&mut self.scratch.unlisted);
        unlisted.clear();
        // Every object and its node, as `gather_lists` read them.
        for &(o, node) in self.scratch.attached.iter().flatten() {
            match self.position(node) {
                Some(i) if !self.is_listed(o) => unlisted.push((i, o.id(), o)),
                _ => {}
            }
        }
        if !unlisted.is_empty() {
            unlisted.sort_unstable_by_key(|&(i, id, _)| (i, id));
            self.merge_unlisted(&unlisted);
        }
        self.scratch.unlisted = unlisted;
    }

    /// Rebuilds the object ranges with `unlisted` (sorted by node position)
    /// after each node's listed objects.
    fn merge_unlisted(&mut self, unlisted: &[(u32, u32, Entity)]) {
        let listed = std::mem::take(&mut self.object);
        self.object_node.clear();
        let mut extra = unlisted.iter().peekable();
        for i in 0..self.entity.len() {
            let range =
                self.nodes[i].first_object as usize..self.nodes[i + 1].first_object as usize;
            self.nodes[i].first_object = self.object.len() as u32;
            self.object.extend_from_slice(&listed[range]);
            while let Some(&(_, _, o)) = extra.next_if(|&&(n, _, _)| n as usize == i) {
                self.object.push(o);
            }
            let count = self.object.len() - self.object_node.len();
            self.object_node
                .extend(std::iter::repeat_n(i as u32, count));
        }
        let end = self.entity.len();
        self.nodes[end].first_object = self.object.len() as u32;
        index_by_id(&mut self.object_of_id, &self.object);
    }

    /// Whether `object` has a place among the objects.
    fn is_listed(&self, object: Entity) -> bool {
        matches!(self.object_of_id.get(object.id() as usize),
            Some(&j) if self.object.get(j as usize) == Some(&object))
    }

    /// The pre-order position of `node`, if the order has it.
    fn position(&self, node: Entity) -> Option<u32> {
        let i = *self.pos_of_id.get(node.id() as usize)?;
        (self.entity.get(i as usize) == Some(&node)).then_some(i)
    }

    /// The objects' rows in storage order, and their values.
    fn store_objects(&mut self, world: &World) {
        self.stored_id.clear();
        self.stored_link.clear();
        self.stored_j.clear();
        self.stored_local.clear();
        self.stored_visible.clear();
        self.stored_mask.clear();
        let mut query = world.query::<(
            Entity,
            &AttachedTo,
            Option<&LocalBounds>,
            Option<&Visible>,
            Option<&QueryMask>,
        )>();
        for (e, at, local, visible, mask) in query.iter() {
            let j = match self.object_of_id.get(e.id() as usize) {
                Some(&j) if self.object.get(j as usize) == Some(&e) => j,
                _ => NO_PARENT,
            };
            self.stored_id.push(e.id());
            self.stored_link.push(at.1);
            self.stored_j.push(j);
            self.stored_local.push(NO_BOX);
            self.stored_visible.push(Visible::default());
            self.stored_mask.push(QueryMask::default());
            self.store_row(self.stored_j.len() - 1, local, visible, mask);
        }
    }
}

/// A box's bits, as the column copy keeps them.
#[inline(always)]
fn box_bits(l: &LocalBounds) -> [u32; 6] {
    let (min, max) = (l.0.min(), l.0.max());
    [min.x, min.y, min.z, max.x, max.y, max.z].map(f32::to_bits)
}

/// Whether a column holds the boxes of its copy bit for bit: one
/// branch-free pass (the compiler vectorises it), as the usual frame
/// changes nothing.
fn same_boxes(column: &[LocalBounds], copy: &[[u32; 6]]) -> bool {
    column.len() == copy.len()
        && column.iter().zip(copy).fold(0, |acc, (x, y)| {
            let x = box_bits(x);
            acc | (x[0] ^ y[0])
                | (x[1] ^ y[1])
                | (x[2] ^ y[2])
                | (x[3] ^ y[3])
                | (x[4] ^ y[4])
                | (x[5] ^ y[5])
        }) == 0
}

/// Whether a column agrees with its copy on `key`, in one branch-free
/// pass.
fn same_by<T, K: Bits>(column: &[T], copy: &[K], key: impl Fn(&T) -> K) -> bool {
    column.len() == copy.len()
        && column
            .iter()
            .zip(copy)
            .fold(0, |acc, (x, y)| acc | (key(x).bits() ^ y.bits()))
            == 0
}

/// What [`same_by`] compares, as bits.
trait Bits: Copy {
    fn bits(self) -> u64;
}

impl Bits for Link {
    #[inline(always)]
    fn bits(self) -> u64 {
        self.get()
    }
}

impl Bits for Visible {
    #[inline(always)]
    fn bits(self) -> u64 {
        u64::from(self.0)
    }
}

impl Bits for QueryMask {
    #[inline(always)]
    fn bits(self) -> u64 {
        u64::from(self.0)
    }
}

/// The copy kept for rows without a `LocalBounds` column: NaN bits, which
/// no box (finite by construction) has, so a box that appears there
/// always differs.
const NO_BOX: [u32; 6] = [u32::MAX; 6];
