//! Hierarchy requests made by writing a component (docs/ARCHITECTURE.md,
//! "Deferred hierarchy"): [`ChildOf`] in a bundle, an `EntityBuilder`, a
//! `hecs::CommandBuffer` or a deserialized world, turned into real links
//! by the next [`propagate_transforms`](crate::propagate_transforms).

use crate::{HierarchyError, LocalTransform, SceneGraphExt, WorldTransform, attached_node};
use hecs::{Entity, World};

/// Asks for this entity to hang from the node it names: a node becomes its
/// child (as [`SceneGraphExt::set_parent`]), any other entity one of its
/// attached objects (as [`SceneGraphExt::attach_object`], moved from the
/// node it was attached to, if any).
///
/// [`Parent`](crate::Parent) cannot be written outside the hierarchy API,
/// so a system that spawns inside a query loop, an `EntityBuilder` or a
/// deserializer writes this instead. The next
/// [`propagate_transforms`](crate::propagate_transforms) (so every
/// `Scene::update`) removes every `ChildOf` and makes the link, in storage
/// order (the order of spawning, for entities of one archetype), before it
/// propagates; a request the hierarchy API would refuse (a dead parent, a
/// parent that is not a node, a cycle) changes nothing and is reported by
/// entity ([`PropagationStats::refused_requests`](crate::PropagationStats::refused_requests),
/// [`TransformCache::refused_requests`](crate::TransformCache::refused_requests)).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{node_bundle, parent_of, propagate_transforms, ChildOf, LocalTransform, SceneGraphExt, TransformCache};
///
/// let mut world = hecs::World::new();
/// let ship = world.spawn_node(LocalTransform::from_translation(Vec3::X));
/// let mut cmd = hecs::CommandBuffer::new();
/// for _ in world.query::<&LocalTransform>().iter() {
///     // Inside a query loop: only a command buffer can spawn.
///     let mut shot = hecs::EntityBuilder::new();
///     shot.add_bundle(node_bundle(LocalTransform::IDENTITY)).add(ChildOf(ship));
///     cmd.spawn(shot.build());
/// }
/// cmd.run_on(&mut world);
/// let mut cache = TransformCache::new();
/// let stats = propagate_transforms(&mut world, &mut cache);
/// assert_eq!((stats.child_requests, stats.refused_requests), (1, 0));
/// let shot = world.get::<&hecs_scene_graph::Children>(ship)?[0];
/// assert_eq!(parent_of(&world, shot), Some(ship));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ChildOf(pub Entity);

/// A [`ChildOf`] request that was refused: nothing changed but the
/// request's removal.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::*;
///
/// let mut world = hecs::World::new();
/// let mut cache = TransformCache::new();
/// let a = world.spawn_node(LocalTransform::IDENTITY);
/// let b = world.spawn_child(a, LocalTransform::IDENTITY)?;
/// world.insert_one(a, ChildOf(b))?; // a under its own child: refused
/// assert_eq!(propagate_transforms(&mut world, &mut cache).refused_requests, 1);
/// let refused = &cache.refused_requests()[0];
/// assert_eq!((refused.entity, refused.parent), (a, b));
/// assert_eq!(refused.error, HierarchyError::Cycle { child: a, parent: b });
/// assert!(world.get::<&ChildOf>(a).is_err()); // the request is removed
/// assert_eq!(parent_of(&world, a), None);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RefusedRequest {
    /// The entity that carried the request.
    pub entity: Entity,
    /// The node it asked for.
    pub parent: Entity,
    /// Why: what the hierarchy API answered.
    pub error: HierarchyError,
}

impl std::fmt::Display for RefusedRequest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "ChildOf({:?}) on {:?} refused: {}",
            self.parent, self.entity, self.error
        )
    }
}

impl std::error::Error for RefusedRequest {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

/// Turns every pending [`ChildOf`] into a link, in storage order; returns
/// how many were made, and puts the refused ones in `refused`. `pending`
/// is a reused buffer. O(archetypes) when there is none.
pub(crate) fn apply_requests(
    world: &mut World,
    pending: &mut Vec<(Entity, Entity)>,
    refused: &mut Vec<RefusedRequest>,
) -> usize {
    refused.clear();
    pending.clear();
    pending.extend(
        world
            .query_mut::<(Entity, &ChildOf)>()
            .into_iter()
            .map(|(e, c)| (e, c.0)),
    );
    let mut made = 0;
    for &(entity, parent) in pending.iter() {
        let _ = world.remove_one::<ChildOf>(entity);
        match grant(world, entity, parent) {
            Ok(()) => made += 1,
            Err(error) => refused.push(RefusedRequest {
                entity,
                parent,
                error,
            }),
        }
    }
    made
}

/// Makes the link one request asks for.
fn grant(world: &mut World, entity: Entity, parent: Entity) -> Result<(), HierarchyError> {
    let is_node = world
        .entity(entity)
        .is_ok_and(|r| r.has::<LocalTransform>() && r.has::<WorldTransform>());
    if is_node {
        // The parent it has already: `set_parent` changes nothing.
        return world.set_parent(entity, parent);
    }
    // An object: moved, not refused, if it hangs from another node, once
    // the new node is known to be one.
    crate::hierarchy::check_node(world, parent)?;
    if attached_node(world, entity).is_some_and(|n| n != parent) {
        world.detach_object(entity)?;
    }
    world.attach_object(parent, entity)
}
