use crate::node::{derived, is_node, live_parent};
use crate::objects::{list_object, objects_of, unlist_object};
use crate::{
    AttachedTo, Children, HierarchyError, Inherit, InitialTransform, LocalTransform, NodeError,
    NodeMut, NodeRef, Objects, Parent, QueryMask, Visible, WorldTransform,
};
use glam::Vec3;
use hecs::{Entity, World};
use smallvec::smallvec;
use std::collections::HashSet;

/// The components every node is spawned with: its local transform, a
/// world transform (equal to it until the first propagation), both inherit
/// flags on, an identity initial state and empty [`Children`] and
/// [`Objects`] lists.
///
/// Every node carries `Children` and `Objects`, even empty ones, so that
/// gaining or losing children or objects never moves an entity between
/// archetypes: nodes spawned parents-first then stay parents-first in
/// storage and propagation walks them in storage order.
///
/// Use it to spawn a node with components of your own, then link it with
/// [`SceneGraphExt::set_parent`]:
///
/// ```
/// use hecs_scene_graph::{node_bundle, LocalTransform, SceneGraphExt};
///
/// struct Lamp;
/// let mut world = hecs::World::new();
/// let room = world.spawn_node(LocalTransform::IDENTITY);
/// let mut builder = hecs::EntityBuilder::new();
/// builder.add_bundle(node_bundle(LocalTransform::IDENTITY)).add(Lamp);
/// let lamp = world.spawn(builder.build());
/// world.set_parent(lamp, room)?;
/// # Ok::<(), hecs_scene_graph::HierarchyError>(())
/// ```
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{node_bundle, Inherit, InitialTransform, LocalTransform, WorldTransform};
///
/// let local = LocalTransform::from_translation(Vec3::X);
/// let (l, w, inherit, initial, children, objects) = node_bundle(local);
/// assert_eq!((l, w), (local, WorldTransform::from(local)));
/// assert_eq!(inherit, Inherit::ALL);
/// assert_eq!(initial, InitialTransform(LocalTransform::IDENTITY)); // not the spawn transform
/// assert!(children.is_empty() && objects.is_empty());
/// ```
#[must_use]
pub fn node_bundle(
    local: LocalTransform,
) -> (
    LocalTransform,
    WorldTransform,
    Inherit,
    InitialTransform,
    Children,
    Objects,
) {
    (
        local,
        WorldTransform::from(local),
        Inherit::ALL,
        InitialTransform::default(),
        Children::default(),
        Objects::default(),
    )
}

pub(crate) fn check_node(world: &World, entity: Entity) -> Result<(), HierarchyError> {
    is_node(world, entity).map_err(|e| match e {
        NodeError::NotANode(e) => HierarchyError::NotANode(e),
        _ => HierarchyError::NoSuchEntity(entity),
    })
}

/// Refuses `parent` if it is `child` or one of `child`'s descendants.
fn check_not_descendant(
    world: &World,
    child: Entity,
    parent: Entity,
) -> Result<(), HierarchyError> {
    let limit = world.len() as usize + 1;
    let mut current = Some(parent);
    let mut steps = 0;
    while let Some(e) = current {
        if e == child {
            return Err(HierarchyError::Cycle { child, parent });
        }
        steps += 1;
        if steps > limit {
            return Err(HierarchyError::CorruptHierarchy { node: parent });
        }
        current = world.get::<&Parent>(e).ok().map(|p| p.0);
    }
    Ok(())
}

/// Removes `child` from the `Children` of `parent` (the component stays,
/// possibly empty). A missing entry (a hand-edited hierarchy) is fine.
fn unlink_child(world: &mut World, parent: Entity, child: Entity) {
    let Ok(mut children) = world.get::<&mut Children>(parent) else {
        return;
    };
    // Over the slice: a long list (one root with 100,000 children) is
    // scanned once, and its tail moved in one block.
    let list = &mut children.0;
    let Some(i) = find(list, child) else {
        return;
    };
    list.remove(i);
    // A hand-made list may name it twice: every copy goes.
    if find(&list[i..], child).is_some() {
        list.retain(|c| *c != child);
    }
}

/// The first index of `e` in `list`: the ids of eight entries at a time
/// compared without a branch (vector compares), then the block that holds
/// it searched for the whole handle.
fn find(list: &[Entity], e: Entity) -> Option<usize> {
    const BLOCK: usize = 8;
    let id = e.id();
    let blocks = list.chunks_exact(BLOCK);
    let tail = blocks.remainder();
    let at = |block: &[Entity]| block.iter().position(|c| *c == e);
    for (b, block) in blocks.enumerate() {
        let ids: [u32; BLOCK] = std::array::from_fn(|j| block[j].id());
        let hits = ids.iter().fold(0u32, |n, &x| n + u32::from(x == id));
        if hits != 0
            && let Some(j) = at(block)
        {
            return Some(b * BLOCK + j);
        }
    }
    at(tail).map(|j| list.len() - tail.len() + j)
}

pub(crate) fn link_child(world: &mut World, parent: Entity, child: Entity) {
    let pushed = match world.get::<&mut Children>(parent) {
        Ok(mut children) => {
            children.0.push(child);
            true
        }
        Err(_) => false,
    };
    if !pushed {
        let _ = world.insert_one(parent, Children(smallvec![child]));
    }
}

/// Makes `child` a root, keeping its local transform.
fn unparent(world: &mut World, child: Entity) {
    if let Ok(old) = world.remove_one::<Parent>(child) {
        unlink_child(world, old.0, child);
        crate::mark_changed(world, child);
    }
}

/// The local transform that keeps `child`'s current derived transform
/// under a parent whose derived transform is `pw` (`None`: a root).
fn local_keeping_world(
    world: &World,
    child: Entity,
    parent: Option<(Entity, WorldTransform)>,
) -> Result<LocalTransform, HierarchyError> {
    let w = derived(world, child);
    let Some((parent, pw)) = parent else {
        return Ok(w.into());
    };
    let inherit = world.get::<&Inherit>(child).map(|i| *i).unwrap_or_default();
    if pw.scale.cmpeq(Vec3::ZERO).any() {
        return Err(HierarchyError::SingularScale { child, parent });
    }
    let inv = pw.rotation.inverse();
    let local = LocalTransform {
        translation: pw.inverse_transform_point(w.translation),
        rotation: if inherit.orientation {
            (inv * w.rotation).normalize()
        } else {
            w.rotation
        },
        scale: if inherit.scale {
            w.scale / pw.scale
        } else {
            w.scale
        },
    };
    if local.is_finite() {
        Ok(local)
    } else {
        Err(HierarchyError::SingularScale { child, parent })
    }
}

/// Scene-graph operations on a [`hecs::World`]: spawning nodes, editing the
/// hierarchy, and node handles.
///
/// Every edit checks its arguments first and changes nothing when it
/// returns an error. The hierarchy lives in [`Parent`] and [`Children`]
/// components; these methods keep the two in step.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt, HierarchyError};
///
/// let mut world = hecs::World::new();
/// let a = world.spawn_node(LocalTransform::from_translation(Vec3::X));
/// let b = world.spawn_child(a, LocalTransform::from_translation(Vec3::Y))?;
/// assert_eq!(world.node(b)?.parent(), Some(a));
/// // `a` cannot go under its own child.
/// assert_eq!(world.set_parent(a, b), Err(HierarchyError::Cycle { child: a, parent: b }));
/// // Re-parenting can keep the world transform instead of the local one.
/// world.detach_keep_world(b)?;
/// assert_eq!(world.node(b)?.local().translation, Vec3::new(1.0, 1.0, 0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub trait SceneGraphExt {
    /// Spawns a root node with the components of [`node_bundle`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{Children, LocalTransform, Objects, SceneGraphExt, WorldTransform};
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// // The world transform equals the local one until the first propagation.
    /// assert_eq!(world.get::<&WorldTransform>(root)?.translation, Vec3::X);
    /// assert!(world.get::<&Children>(root)?.is_empty());
    /// assert!(world.get::<&Objects>(root)?.is_empty());
    /// assert_eq!(world.node(root)?.parent(), None);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn spawn_node(&mut self, local: LocalTransform) -> Entity;

    /// Spawns a node as the last child of `parent`.
    ///
    /// # Errors
    ///
    /// [`HierarchyError::NoSuchEntity`] or [`HierarchyError::NotANode`] for
    /// `parent`; nothing is spawned then.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{HierarchyError, LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// let child = world.spawn_child(root, LocalTransform::from_translation(Vec3::Y))?;
    /// assert_eq!(world.node(root)?.children(), vec![child]);
    /// assert!(world.node(child)?.world_position().abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-6));
    /// let plain = world.spawn(());
    /// assert_eq!(world.spawn_child(plain, LocalTransform::IDENTITY), Err(HierarchyError::NotANode(plain)));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn spawn_child(
        &mut self,
        parent: Entity,
        local: LocalTransform,
    ) -> Result<Entity, HierarchyError>;

    /// Moves `child` under `parent` (as its last child), keeping the local
    /// transform, so the world transform follows the new parent. Setting the
    /// parent a node already has does nothing (its place among its siblings
    /// is kept).
    ///
    /// # Errors
    ///
    /// [`HierarchyError::Cycle`] when `parent` is `child` or one of its
    /// descendants; [`HierarchyError::NoSuchEntity`] /
    /// [`HierarchyError::NotANode`] for either entity;
    /// [`HierarchyError::CorruptHierarchy`] when `parent`'s ancestors loop.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let ship = world.spawn_node(LocalTransform::from_translation(Vec3::new(10.0, 0.0, 0.0)));
    /// let gun = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// world.set_parent(gun, ship)?;
    /// // The local transform is kept, so the gun moves with the ship.
    /// assert_eq!(world.node(gun)?.local().translation, Vec3::X);
    /// assert!(world.node(gun)?.world_position().abs_diff_eq(Vec3::new(11.0, 0.0, 0.0), 1e-6));
    /// assert!(world.set_parent(ship, gun).is_err()); // never a cycle
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn set_parent(&mut self, child: Entity, parent: Entity) -> Result<(), HierarchyError>;

    /// Like [`set_parent`](Self::set_parent), but rewrites the local
    /// transform so that the derived (world) transform stays what it was.
    ///
    /// # Errors
    ///
    /// As [`set_parent`](Self::set_parent), plus
    /// [`HierarchyError::SingularScale`] when the new parent's derived scale
    /// has a zero component.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let parent = world.spawn_node(LocalTransform::new(Vec3::new(10.0, 0.0, 0.0), Quat::IDENTITY, Vec3::splat(2.0)));
    /// let node = world.spawn_node(LocalTransform::from_translation(Vec3::new(12.0, 0.0, 0.0)));
    /// world.set_parent_keep_world(node, parent)?;
    /// assert!(world.node(node)?.local().translation.abs_diff_eq(Vec3::X, 1e-6));
    /// assert!(world.node(node)?.local().scale.abs_diff_eq(Vec3::splat(0.5), 1e-6));
    /// assert!(world.node(node)?.world_position().abs_diff_eq(Vec3::new(12.0, 0.0, 0.0), 1e-5));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn set_parent_keep_world(
        &mut self,
        child: Entity,
        parent: Entity,
    ) -> Result<(), HierarchyError>;

    /// Makes `child` a root, keeping its local transform. A root stays a
    /// root.
    ///
    /// # Errors
    ///
    /// [`HierarchyError::NoSuchEntity`] or [`HierarchyError::NotANode`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::from_translation(Vec3::new(10.0, 0.0, 0.0)));
    /// let child = world.spawn_child(root, LocalTransform::from_translation(Vec3::X))?;
    /// world.detach(child)?;
    /// assert_eq!(world.node(child)?.parent(), None);
    /// assert!(world.node(root)?.children().is_empty());
    /// assert_eq!(world.node(child)?.world_position(), Vec3::X); // the local transform is kept
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn detach(&mut self, child: Entity) -> Result<(), HierarchyError>;

    /// Makes `child` a root whose local transform is its current world
    /// transform.
    ///
    /// # Errors
    ///
    /// [`HierarchyError::NoSuchEntity`] or [`HierarchyError::NotANode`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::from_translation(Vec3::new(10.0, 0.0, 0.0)));
    /// let child = world.spawn_child(root, LocalTransform::from_translation(Vec3::X))?;
    /// world.detach_keep_world(child)?;
    /// assert_eq!(world.node(child)?.parent(), None);
    /// assert!(world.node(child)?.local().translation.abs_diff_eq(Vec3::new(11.0, 0.0, 0.0), 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn detach_keep_world(&mut self, child: Entity) -> Result<(), HierarchyError>;

    /// Despawns `node`; its children become roots keeping their local
    /// transforms (OGRE's behaviour when a parent is destroyed) and its
    /// objects are detached (OGRE's `destroySceneNode`).
    ///
    /// # Errors
    ///
    /// [`HierarchyError::NoSuchEntity`] or [`HierarchyError::NotANode`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{attached_node, LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::from_translation(Vec3::new(10.0, 0.0, 0.0)));
    /// let child = world.spawn_child(root, LocalTransform::from_translation(Vec3::X))?;
    /// let lamp = world.spawn(());
    /// world.attach_object(root, lamp)?;
    /// world.despawn_node(root)?;
    /// assert!(!world.contains(root));
    /// assert_eq!(world.node(child)?.parent(), None); // a root now
    /// assert_eq!(world.node(child)?.world_position(), Vec3::X); // with its local transform
    /// assert!(world.contains(lamp) && attached_node(&world, lamp).is_none()); // detached
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn despawn_node(&mut self, node: Entity) -> Result<(), HierarchyError>;

    /// Despawns `node` and all its descendants; returns how many entities
    /// were despawned. Their objects are detached, not despawned (see
    /// [`despawn_recursive_with_objects`](Self::despawn_recursive_with_objects)).
    ///
    /// # Errors
    ///
    /// [`HierarchyError::NoSuchEntity`] or [`HierarchyError::NotANode`].
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{attached_node, LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::IDENTITY);
    /// let arm = world.spawn_child(root, LocalTransform::IDENTITY)?;
    /// let hand = world.spawn_child(arm, LocalTransform::IDENTITY)?;
    /// let ring = world.spawn(());
    /// world.attach_object(hand, ring)?;
    /// assert_eq!(world.despawn_recursive(arm)?, 2); // arm and hand
    /// assert!(world.node(root)?.children().is_empty());
    /// assert!(world.contains(ring) && attached_node(&world, ring).is_none());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn despawn_recursive(&mut self, node: Entity) -> Result<usize, HierarchyError>;

    /// Despawns `node`, all its descendants and every object attached to
    /// them; returns how many entities were despawned.
    ///
    /// # Errors
    ///
    /// [`HierarchyError::NoSuchEntity`] or [`HierarchyError::NotANode`].
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::IDENTITY);
    /// let hand = world.spawn_child(root, LocalTransform::IDENTITY)?;
    /// let ring = world.spawn(());
    /// world.attach_object(hand, ring)?;
    /// assert_eq!(world.despawn_recursive_with_objects(root)?, 3); // two nodes, one object
    /// assert!(!world.contains(ring));
    /// assert!(world.is_empty());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn despawn_recursive_with_objects(&mut self, node: Entity) -> Result<usize, HierarchyError>;

    /// Attaches `object` (any entity that is not a node) to `node`, after
    /// its other objects (OGRE's `SceneNode::attachObject`;
    /// docs/SEMANTICS.md §7). Attaching it again to the same node does
    /// nothing. The object gets a [`Visible`] and a [`QueryMask`] with their
    /// defaults if it has none.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{attached_node, HierarchyError, LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let (a, b) = (world.spawn_node(LocalTransform::IDENTITY), world.spawn_node(LocalTransform::IDENTITY));
    /// let lamp = world.spawn(());
    /// world.attach_object(a, lamp)?;
    /// assert_eq!(attached_node(&world, lamp), Some(a));
    /// assert_eq!(world.node(a)?.objects(), vec![lamp]);
    /// // One node at a time, as in OGRE.
    /// assert_eq!(world.attach_object(b, lamp), Err(HierarchyError::AlreadyAttached { object: lamp, node: a }));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`HierarchyError::NoSuchEntity`] or [`HierarchyError::NotANode`] for
    /// `node`; [`HierarchyError::NoSuchEntity`] for `object`;
    /// [`HierarchyError::ObjectIsANode`] when `object` is a node;
    /// [`HierarchyError::AlreadyAttached`] when it is attached to another
    /// node. Nothing changes then.
    fn attach_object(&mut self, node: Entity, object: Entity) -> Result<(), HierarchyError>;

    /// Detaches `object` from its node; returns that node (`None`: it was
    /// not attached).
    ///
    /// # Errors
    ///
    /// [`HierarchyError::NoSuchEntity`] for `object`.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let lamp = world.spawn(());
    /// world.attach_object(node, lamp)?;
    /// assert_eq!(world.detach_object(lamp)?, Some(node));
    /// assert_eq!(world.detach_object(lamp)?, None); // no longer attached
    /// assert!(world.node(node)?.objects().is_empty());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn detach_object(&mut self, object: Entity) -> Result<Option<Entity>, HierarchyError>;

    /// Detaches every object of `node`; returns how many there were.
    ///
    /// # Errors
    ///
    /// [`HierarchyError::NoSuchEntity`] or [`HierarchyError::NotANode`].
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{attached_node, LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let (mesh, light) = (world.spawn(()), world.spawn(()));
    /// world.attach_object(node, mesh)?;
    /// world.attach_object(node, light)?;
    /// assert_eq!(world.detach_all_objects(node)?, 2);
    /// assert!(world.node(node)?.objects().is_empty());
    /// assert_eq!(attached_node(&world, light), None);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn detach_all_objects(&mut self, node: Entity) -> Result<usize, HierarchyError>;

    /// Sets the [`Visible`] flag of every object of `node` and, with
    /// `cascade`, of every object below it (OGRE's `SceneNode::setVisible`).
    ///
    /// # Errors
    ///
    /// [`HierarchyError::NoSuchEntity`] or [`HierarchyError::NotANode`].
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt, Visible};
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::IDENTITY);
    /// let child = world.spawn_child(root, LocalTransform::IDENTITY)?;
    /// let (lamp, bulb) = (world.spawn(()), world.spawn(()));
    /// world.attach_object(root, lamp)?;
    /// world.attach_object(child, bulb)?;
    /// world.set_visible(root, false, false)?; // without cascade: the root's objects only
    /// assert_eq!(*world.get::<&Visible>(lamp)?, Visible(false));
    /// assert_eq!(*world.get::<&Visible>(bulb)?, Visible(true));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn set_visible(
        &mut self,
        node: Entity,
        visible: bool,
        cascade: bool,
    ) -> Result<(), HierarchyError>;

    /// Inverts the [`Visible`] flag of every object of `node` and, with
    /// `cascade`, of every object below it (OGRE's
    /// `SceneNode::flipVisibility`).
    ///
    /// # Errors
    ///
    /// [`HierarchyError::NoSuchEntity`] or [`HierarchyError::NotANode`].
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt, Visible};
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::IDENTITY);
    /// let child = world.spawn_child(root, LocalTransform::IDENTITY)?;
    /// let (lamp, bulb) = (world.spawn(()), world.spawn((Visible(false),)));
    /// world.attach_object(root, lamp)?;
    /// world.attach_object(child, bulb)?;
    /// world.flip_visibility(root, true)?; // each flag is inverted
    /// assert_eq!(*world.get::<&Visible>(lamp)?, Visible(false));
    /// assert_eq!(*world.get::<&Visible>(bulb)?, Visible(true));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn flip_visibility(&mut self, node: Entity, cascade: bool) -> Result<(), HierarchyError>;

    /// A read handle to a node.
    ///
    /// # Errors
    ///
    /// [`NodeError::NoSuchEntity`] or [`NodeError::NotANode`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, NodeError, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// assert_eq!(world.node(e)?.world_position(), Vec3::X);
    /// let plain = world.spawn(());
    /// assert_eq!(world.node(plain).unwrap_err(), NodeError::NotANode(plain));
    /// world.despawn(e)?;
    /// assert_eq!(world.node(e).unwrap_err(), NodeError::NoSuchEntity(e));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn node(&self, node: Entity) -> Result<NodeRef<'_>, NodeError>;

    /// An edit handle to a node, with OGRE's operations.
    ///
    /// # Errors
    ///
    /// [`NodeError::NoSuchEntity`] or [`NodeError::NotANode`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt, TransformSpace};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::IDENTITY);
    /// world.node_mut(e)?.translate(Vec3::Y, TransformSpace::World)?;
    /// assert_eq!(world.node(e)?.local().translation, Vec3::Y);
    /// let plain = world.spawn(());
    /// assert!(world.node_mut(plain).is_err()); // not a node
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn node_mut(&mut self, node: Entity) -> Result<NodeMut<'_>, NodeError>;
}

impl SceneGraphExt for World {
    fn spawn_node(&mut self, local: LocalTransform) -> Entity {
        let node = self.spawn(node_bundle(local));
        crate::mark_changed(self, node);
        node
    }

    fn spawn_child(
        &mut self,
        parent: Entity,
        local: LocalTransform,
    ) -> Result<Entity, HierarchyError> {
        check_node(self, parent)?;
        let mut builder = hecs::EntityBuilder::new();
        builder
            .add_bundle(node_bundle(local))
            .add(Parent::link(parent));
        let child = self.spawn(builder.build());
        link_child(self, parent, child);
        crate::mark_changed(self, child);
        Ok(child)
    }

    fn set_parent(&mut self, child: Entity, parent: Entity) -> Result<(), HierarchyError> {
        check_node(self, child)?;
        check_node(self, parent)?;
        check_not_descendant(self, child, parent)?;
        attach(self, child, parent);
        Ok(())
    }

    fn set_parent_keep_world(
        &mut self,
        child: Entity,
        parent: Entity,
    ) -> Result<(), HierarchyError> {
        check_node(self, child)?;
        check_node(self, parent)?;
        check_not_descendant(self, child, parent)?;
        let local = local_keeping_world(self, child, Some((parent, derived(self, parent))))?;
        attach(self, child, parent);
        if let Ok(mut l) = self.get::<&mut LocalTransform>(child) {
            *l = local;
        }
        Ok(())
    }

    fn detach(&mut self, child: Entity) -> Result<(), HierarchyError> {
        check_node(self, child)?;
        unparent(self, child);
        Ok(())
    }

    fn detach_keep_world(&mut self, child: Entity) -> Result<(), HierarchyError> {
        check_node(self, child)?;
        let local = local_keeping_world(self, child, None)?;
        unparent(self, child);
        if let Ok(mut l) = self.get::<&mut LocalTransform>(child) {
            *l = local;
        }
        Ok(())
    }

    fn despawn_node(&mut self, node: Entity) -> Result<(), HierarchyError> {
        check_node(self, node)?;
        let children = self
            .get::<&Children>(node)
            .map(|c| c.0.clone())
            .unwrap_or_default();
        for child in children {
            let ours = self.get::<&Parent>(child).is_ok_and(|p| p.0 == node);
            if ours {
                let _ = self.remove_one::<Parent>(child);
                crate::mark_changed(self, child);
            }
        }
        release_objects(self, node);
        unparent(self, node);
        let _ = self.despawn(node);
        crate::mark_changed(self, node);
        Ok(())
    }

    fn despawn_recursive(&mut self, node: Entity) -> Result<usize, HierarchyError> {
        check_node(self, node)?;
        let doomed = subtree(self, node);
        for &e in &doomed {
            release_objects(self, e);
        }
        unparent(self, node);
        for e in &doomed {
            let _ = self.despawn(*e);
        }
        crate::mark_changed_all(self, &doomed);
        Ok(doomed.len())
    }

    fn despawn_recursive_with_objects(&mut self, node: Entity) -> Result<usize, HierarchyError> {
        check_node(self, node)?;
        let mut doomed = subtree(self, node);
        let nodes = doomed.len();
        for k in 0..nodes {
            let n = doomed[k];
            // Only objects that name this node (a hand edit may differ).
            let objects = objects_of(self, n)
                .into_iter()
                .filter(|&o| self.get::<&AttachedTo>(o).is_ok_and(|a| a.0 == n));
            doomed.extend(objects.collect::<Vec<_>>());
        }
        unparent(self, node);
        let mut count = 0;
        for &e in &doomed {
            count += usize::from(self.despawn(e).is_ok());
        }
        crate::mark_changed_all(self, &doomed[..nodes]);
        Ok(count)
    }

    fn attach_object(&mut self, node: Entity, object: Entity) -> Result<(), HierarchyError> {
        check_node(self, node)?;
        let o = self
            .entity(object)
            .map_err(|_| HierarchyError::NoSuchEntity(object))?;
        if o.has::<LocalTransform>() && o.has::<WorldTransform>() {
            return Err(HierarchyError::ObjectIsANode(object));
        }
        let current = o.get::<&AttachedTo>().map(|a| a.0);
        let (visible, mask) = (o.has::<Visible>(), o.has::<QueryMask>());
        match current {
            Some(n) if n == node => return Ok(()),
            Some(n) if self.contains(n) => {
                return Err(HierarchyError::AlreadyAttached { object, node: n });
            }
            // A dead node's claim is stale: the object is free.
            Some(n) => unlist_object(self, n, object),
            None => {}
        }
        let _ = self.insert_one(object, AttachedTo::link(node));
        match (visible, mask) {
            (false, false) => drop(self.insert(object, (Visible::default(), QueryMask::default()))),
            (false, true) => drop(self.insert_one(object, Visible::default())),
            (true, false) => drop(self.insert_one(object, QueryMask::default())),
            (true, true) => {}
        }
        list_object(self, node, object);
        Ok(())
    }

    fn detach_object(&mut self, object: Entity) -> Result<Option<Entity>, HierarchyError> {
        if !self.contains(object) {
            return Err(HierarchyError::NoSuchEntity(object));
        }
        let Ok(AttachedTo(node, _)) = self.remove_one::<AttachedTo>(object) else {
            return Ok(None);
        };
        unlist_object(self, node, object);
        Ok(Some(node))
    }

    fn detach_all_objects(&mut self, node: Entity) -> Result<usize, HierarchyError> {
        check_node(self, node)?;
        Ok(release_objects(self, node))
    }

    fn set_visible(
        &mut self,
        node: Entity,
        visible: bool,
        cascade: bool,
    ) -> Result<(), HierarchyError> {
        edit_visibility(self, node, cascade, |_| visible)
    }

    fn flip_visibility(&mut self, node: Entity, cascade: bool) -> Result<(), HierarchyError> {
        edit_visibility(self, node, cascade, |v| !v)
    }

    fn node(&self, node: Entity) -> Result<NodeRef<'_>, NodeError> {
        NodeRef::new(self, node)
    }

    fn node_mut(&mut self, node: Entity) -> Result<NodeMut<'_>, NodeError> {
        NodeMut::new(self, node)
    }
}

/// `node` and its descendants, breadth first. Only links that both sides
/// agree on are followed, so a hand-edited `Children` list cannot take
/// strangers, and each node is listed once.
fn subtree(world: &World, node: Entity) -> Vec<Entity> {
    let mut seen = HashSet::from([node]);
    let mut nodes = vec![node];
    let mut next = 0;
    while let Some(&e) = nodes.get(next) {
        next += 1;
        if let Ok(children) = world.get::<&Children>(e) {
            for &c in children.iter() {
                let ours = world.get::<&Parent>(c).is_ok_and(|p| p.0 == e);
                if ours && seen.insert(c) {
                    nodes.push(c);
                }
            }
        }
    }
    nodes
}

/// Detaches every object of `node` that names it; returns how many.
fn release_objects(world: &mut World, node: Entity) -> usize {
    let objects = objects_of(world, node);
    let mut count = 0;
    for o in objects {
        if world.get::<&AttachedTo>(o).is_ok_and(|a| a.0 == node) {
            let _ = world.remove_one::<AttachedTo>(o);
            count += 1;
        }
    }
    if let Ok(mut list) = world.get::<&mut Objects>(node) {
        list.0.clear();
    }
    count
}

/// Sets the [`Visible`] flag of the objects of `node` (and below it, with
/// `cascade`) to `f(current)`.
fn edit_visibility(
    world: &mut World,
    node: Entity,
    cascade: bool,
    f: impl Fn(bool) -> bool,
) -> Result<(), HierarchyError> {
    check_node(world, node)?;
    let nodes = if cascade {
        subtree(world, node)
    } else {
        vec![node]
    };
    for n in nodes {
        for o in objects_of(world, n) {
            let current = world.get::<&Visible>(o).map_or(true, |v| v.0);
            let new = Visible(f(current));
            if let Ok(mut v) = world.get::<&mut Visible>(o) {
                *v = new;
            } else if world.contains(o) {
                let _ = world.insert_one(o, new);
            }
        }
    }
    Ok(())
}

/// Links `child` under `parent`; the checks are done.
fn attach(world: &mut World, child: Entity, parent: Entity) {
    crate::mark_changed(world, child);
    let old = world.get::<&Parent>(child).ok().map(|p| p.0);
    match old {
        Some(old) if old == parent => {
            // Already there; repair a hand-removed `Children` entry.
            let listed = world
                .get::<&Children>(parent)
                .is_ok_and(|c| c.contains(&child));
            if !listed {
                link_child(world, parent, child);
            }
        }
        Some(old) => {
            unlink_child(world, old, child);
            if let Ok(mut p) = world.get::<&mut Parent>(child) {
                *p = Parent::link(parent);
            }
            link_child(world, parent, child);
        }
        None => {
            let _ = world.insert_one(child, Parent::link(parent));
            // A `Parent` removed by hand may have left the entry behind.
            let listed = world
                .get::<&Children>(parent)
                .is_ok_and(|c| c.contains(&child));
            if !listed {
                link_child(world, parent, child);
            }
        }
    }
}

/// The parent of `node` as propagation sees it (`None` for roots and for
/// orphans whose `Parent` names a dead entity or a non-node).
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{parent_of, LocalTransform, Parent, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let root = world.spawn_node(LocalTransform::IDENTITY);
/// let child = world.spawn_child(root, LocalTransform::IDENTITY)?;
/// assert_eq!(parent_of(&world, child), Some(root));
/// world.despawn(root)?; // behind the API's back: the child is an orphan
/// assert!(world.get::<&Parent>(child).is_ok());
/// assert_eq!(parent_of(&world, child), None);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[must_use]
pub fn parent_of(world: &World, node: Entity) -> Option<Entity> {
    live_parent(world, node)
}
