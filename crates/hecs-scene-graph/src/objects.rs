//! Objects attached to nodes (OGRE's `MovableObject`s on a `SceneNode`),
//! with their visibility flag and query mask (docs/SEMANTICS.md §7).

use crate::components::Link;
use hecs::{Entity, World};
use smallvec::SmallVec;

/// The node an object is attached to (docs/SEMANTICS.md §7).
///
/// Only [`SceneGraphExt::attach_object`](crate::SceneGraphExt::attach_object)
/// creates it and only the detaching calls remove it, which keeps the
/// node's [`Objects`] in step; the type has no public constructor and is not
/// `Clone`.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{AttachedTo, LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let lamp = world.spawn(());
/// world.attach_object(node, lamp)?;
/// assert_eq!(world.get::<&AttachedTo>(lamp)?.get(), node);
/// world.detach_object(lamp)?;
/// assert!(world.get::<&AttachedTo>(lamp).is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, PartialEq, Eq, Hash)]
pub struct AttachedTo(pub(crate) Entity, pub(crate) Link);

impl AttachedTo {
    /// The node.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{AttachedTo, LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let lamp = world.spawn(());
    /// world.attach_object(node, lamp)?;
    /// assert_eq!(world.get::<&AttachedTo>(lamp)?.get(), node);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn get(&self) -> Entity {
        self.0
    }

    /// A new attachment to `node`, with a stamp no other link has (see
    /// `Link`: the bounds pass sees re-attachments by it).
    pub(crate) fn link(node: Entity) -> Self {
        Self(node, Link::new())
    }
}

/// The objects attached to a node, in attach order.
///
/// Read-only: only the attaching calls of
/// [`SceneGraphExt`](crate::SceneGraphExt) change it. Nodes made by the API
/// always carry one, empty when nothing is attached, so attaching never
/// moves a node to another archetype (which would cost propagation its
/// parents-first storage order).
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{LocalTransform, Objects, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// assert!(world.get::<&Objects>(node)?.is_empty()); // every node has one
/// let (a, b) = (world.spawn(()), world.spawn(()));
/// world.attach_object(node, a)?;
/// world.attach_object(node, b)?;
/// assert_eq!(world.get::<&Objects>(node)?.iter().copied().collect::<Vec<_>>(), vec![a, b]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Debug, PartialEq, Eq, Default)]
pub struct Objects(pub(crate) SmallVec<[Entity; 2]>);

impl Objects {
    /// The objects as a slice, in attach order.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{LocalTransform, Objects, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let (a, b) = (world.spawn(()), world.spawn(()));
    /// world.attach_object(node, a)?;
    /// world.attach_object(node, b)?;
    /// world.detach_object(a)?;
    /// assert_eq!(world.get::<&Objects>(node)?.as_slice(), &[b]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn as_slice(&self) -> &[Entity] {
        &self.0
    }
}

impl std::ops::Deref for Objects {
    type Target = [Entity];
    fn deref(&self) -> &[Entity] {
        &self.0
    }
}

impl<'a> IntoIterator for &'a Objects {
    type Item = &'a Entity;
    type IntoIter = std::slice::Iter<'a, Entity>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

/// Whether an object is visible (default `true`): the frustum query (the
/// render list) skips hidden objects; box, sphere and ray queries return
/// them unless asked not to (docs/SEMANTICS.md §7).
///
/// Attaching an object gives it one if it has none.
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
/// assert_eq!(*world.get::<&Visible>(lamp)?, Visible(true)); // given on attach
/// world.set_visible(root, false, true)?; // cascade: the child's objects too
/// assert_eq!(*world.get::<&Visible>(bulb)?, Visible(false));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Visible(pub bool);

impl Default for Visible {
    fn default() -> Self {
        Self(true)
    }
}

/// An object's 32-bit query mask (default all ones): a query with mask `m`
/// keeps the objects with `query_mask & m != 0` (docs/SEMANTICS.md §7).
///
/// Attaching an object gives it one if it has none.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::*;
///
/// let mut world = hecs::World::new();
/// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let enemy = world.spawn((LocalBounds(Aabb::new(Vec3::ZERO, Vec3::ONE)?), QueryMask(0b10)));
/// world.attach_object(node, enemy)?;
/// propagate_transforms(&mut world, &mut cache);
/// update_bounds(&world, &cache, &mut bounds);
/// let (area, mut hits) = (Aabb::new(Vec3::splat(-5.0), Vec3::splat(5.0))?, Vec::new());
/// bounds.query_box(&area, QueryFilter::with_mask(0b01), &mut hits);
/// assert!(hits.is_empty());
/// bounds.query_box(&area, QueryFilter::with_mask(0b10), &mut hits);
/// assert_eq!(hits, vec![QueryHit { object: enemy, node }]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct QueryMask(pub u32);

impl Default for QueryMask {
    fn default() -> Self {
        Self(u32::MAX)
    }
}

/// The node `object` is attached to, if it is attached to a live node.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{attached_node, LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let lamp = world.spawn(());
/// assert_eq!(attached_node(&world, lamp), None);
/// world.attach_object(node, lamp)?;
/// assert_eq!(attached_node(&world, lamp), Some(node));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[must_use]
pub fn attached_node(world: &World, object: Entity) -> Option<Entity> {
    let node = world.get::<&AttachedTo>(object).ok()?.0;
    world.contains(node).then_some(node)
}

/// Removes `object` from the `Objects` of `node` (a missing entry, left by
/// edits behind the API's back, is fine).
pub(crate) fn unlist_object(world: &mut World, node: Entity, object: Entity) {
    if let Ok(mut objects) = world.get::<&mut Objects>(node) {
        objects.0.retain(|o| *o != object);
    }
}

/// Appends `object` to the `Objects` of `node`, giving the node the
/// component if it lacks one.
pub(crate) fn list_object(world: &mut World, node: Entity, object: Entity) {
    let pushed = match world.get::<&mut Objects>(node) {
        Ok(mut objects) => {
            objects.0.push(object);
            true
        }
        Err(_) => false,
    };
    if !pushed {
        let _ = world.insert_one(node, Objects(smallvec::smallvec![object]));
    }
}

/// The objects of `node`, copied (so that the world can be edited while
/// going through them).
pub(crate) fn objects_of(world: &World, node: Entity) -> SmallVec<[Entity; 2]> {
    world
        .get::<&Objects>(node)
        .map(|o| o.0.clone())
        .unwrap_or_default()
}
