//! Change marks for tracked caches (docs/ARCHITECTURE.md, "Tracked mode").
//!
//! A [`TransformCache`](crate::TransformCache) in tracked mode keeps a
//! [`ChangeLog`] on its sentinel entity. Every write path of this workspace
//! (the node operations, the hierarchy edits, the animation system) and
//! [`mark_changed`] push the entity they wrote into every log of the
//! `World`; the cache's next pass reads the log instead of comparing every
//! node. While no tracked cache exists in the process, marking costs one
//! atomic load.

use std::sync::atomic::{AtomicUsize, Ordering};

use hecs::{Entity, World};

/// Change logs alive in the process: marking skips the search for one
/// while there is none.
static LOGS: AtomicUsize = AtomicUsize::new(0);

/// The marks a tracked cache has not read yet (a private component of the
/// cache's sentinel entity).
#[derive(Debug)]
pub(crate) struct ChangeLog {
    pub(crate) entities: Vec<Entity>,
    /// More marks came than `limit`: the marks were dropped and the next
    /// pass compares every node.
    pub(crate) overflowed: bool,
    /// The most marks kept between two passes (the cache sets it from its
    /// node count, so that a forgotten pass cannot grow the log without
    /// bound).
    pub(crate) limit: usize,
}

impl ChangeLog {
    pub(crate) fn new() -> Self {
        LOGS.fetch_add(1, Ordering::Relaxed);
        Self {
            entities: Vec::new(),
            overflowed: false,
            limit: MIN_LIMIT,
        }
    }

    fn push(&mut self, entity: Entity) {
        // A node edited several times in a row (`yaw`, then `pitch`) is
        // one mark.
        if self.entities.last() == Some(&entity) {
            return;
        }
        if self.entities.len() < self.limit {
            self.entities.push(entity);
        } else if !self.overflowed {
            self.overflowed = true;
            self.entities = Vec::new();
        }
    }
}

impl Drop for ChangeLog {
    fn drop(&mut self) {
        LOGS.fetch_sub(1, Ordering::Relaxed);
    }
}

/// The smallest log limit, whatever the node count.
pub(crate) const MIN_LIMIT: usize = 1024;

/// Whether some [`TransformCache`](crate::TransformCache) in this process
/// is in tracked mode, so that writes need marking. Code that gathers the
/// entities it wrote only to mark them can skip that work when this is
/// `false`.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{change_marks_wanted, propagate_transforms, LocalTransform, SceneGraphExt, TransformCache};
///
/// let mut world = hecs::World::new();
/// world.spawn_node(LocalTransform::IDENTITY);
/// let mut cache = TransformCache::new();
/// cache.track_changes(true);
/// propagate_transforms(&mut world, &mut cache);
/// // While this tracked cache lives, writes must be marked.
/// assert!(change_marks_wanted());
/// ```
#[must_use]
pub fn change_marks_wanted() -> bool {
    LOGS.load(Ordering::Relaxed) != 0
}

/// Records that `entity`'s `LocalTransform`, `Inherit` or place in the
/// hierarchy changed, for every tracked
/// [`TransformCache`](crate::TransformCache) of `world`
/// ([`TransformCache::track_changes`](crate::TransformCache::track_changes)).
///
/// The node operations, the hierarchy edits and the animation system mark
/// what they write; call this after writing a `LocalTransform` or an
/// `Inherit` through a plain `hecs` query or `World::get`. Without a
/// tracked cache it costs one atomic load. Marking an entity that did not
/// change, or that is not a node, is harmless.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{mark_changed, propagate_transforms, LocalTransform, SceneGraphExt, TransformCache};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let mut cache = TransformCache::new();
/// cache.track_changes(true);
/// propagate_transforms(&mut world, &mut cache);
///
/// world.get::<&mut LocalTransform>(node)?.translation = Vec3::X;
/// mark_changed(&mut world, node);
/// assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn mark_changed(world: &mut World, entity: Entity) {
    mark_changed_all(world, &[entity]);
}

/// [`mark_changed`] for each of `entities`.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{mark_changed_all, propagate_transforms, LocalTransform, SceneGraphExt, TransformCache};
///
/// let mut world = hecs::World::new();
/// let nodes = [world.spawn_node(LocalTransform::IDENTITY), world.spawn_node(LocalTransform::IDENTITY)];
/// let mut cache = TransformCache::new();
/// cache.track_changes(true);
/// propagate_transforms(&mut world, &mut cache);
/// for local in world.query_mut::<&mut LocalTransform>() {
///     local.translation = Vec3::X;
/// }
/// mark_changed_all(&mut world, &nodes);
/// assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 2);
/// ```
pub fn mark_changed_all(world: &mut World, entities: &[Entity]) {
    if change_marks_wanted() {
        for log in world.query_mut::<&mut ChangeLog>() {
            for &e in entities {
                log.push(e);
            }
        }
    }
}
