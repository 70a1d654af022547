//! Auto-tracking (OGRE's `SceneNode::setAutoTracking`): nodes that turn to
//! face a target node every frame, after propagation (docs/SEMANTICS.md §7).

use crate::node::{derived, is_node};
use crate::{NodeError, Parent, SceneGraphExt, TransformCache, TransformSpace};
use glam::Vec3;
use hecs::{Entity, World};

/// Makes a node face a target node every frame: after propagation,
/// [`track_targets`] turns the node's `local_direction` towards the
/// target's derived position plus `offset` (a world-space offset, as OGRE's
/// code does), as [`NodeMut::look_at_with`](crate::NodeMut::look_at_with)
/// in world space, respecting the node's fixed yaw axis.
///
/// Set with [`NodeMut::set_auto_tracking`](crate::NodeMut::set_auto_tracking),
/// which checks the target; the fields are read-only.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{AutoTrack, LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let camera = world.spawn_node(LocalTransform::IDENTITY);
/// let ship = world.spawn_node(LocalTransform::from_translation(Vec3::X));
/// world.node_mut(camera)?.set_auto_tracking(Some(ship), Vec3::NEG_Z, Vec3::Y)?;
/// let track = *world.get::<&AutoTrack>(camera)?;
/// assert_eq!((track.target(), track.offset()), (ship, Vec3::Y));
/// world.node_mut(camera)?.set_auto_tracking(None, Vec3::NEG_Z, Vec3::ZERO)?;
/// assert!(world.get::<&AutoTrack>(camera).is_err()); // switched off
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        try_from = "crate::serde_impls::AutoTrackData",
        into = "crate::serde_impls::AutoTrackData"
    )
)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutoTrack {
    pub(crate) target: Entity,
    pub(crate) local_direction: Vec3,
    pub(crate) offset: Vec3,
}

impl AutoTrack {
    /// The tracked node.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{AutoTrack, LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let camera = world.spawn_node(LocalTransform::IDENTITY);
    /// let ship = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// world.node_mut(camera)?.set_auto_tracking(Some(ship), Vec3::NEG_Z, Vec3::ZERO)?;
    /// assert_eq!(world.get::<&AutoTrack>(camera)?.target(), ship);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn target(&self) -> Entity {
        self.target
    }

    /// The node's direction that is turned towards the target (unit;
    /// OGRE's default is `−Z`).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{AutoTrack, LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let camera = world.spawn_node(LocalTransform::IDENTITY);
    /// let ship = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// world.node_mut(camera)?.set_auto_tracking(Some(ship), Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO)?;
    /// assert_eq!(world.get::<&AutoTrack>(camera)?.local_direction(), Vec3::Z); // unit
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn local_direction(&self) -> Vec3 {
        self.local_direction
    }

    /// Added to the target's derived position (world space).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{AutoTrack, LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let camera = world.spawn_node(LocalTransform::IDENTITY);
    /// let ship = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// world.node_mut(camera)?.set_auto_tracking(Some(ship), Vec3::NEG_Z, Vec3::new(0.0, 2.0, 0.0))?;
    /// assert_eq!(world.get::<&AutoTrack>(camera)?.offset(), Vec3::new(0.0, 2.0, 0.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn offset(&self) -> Vec3 {
        self.offset
    }
}

/// What one [`track_targets`] pass did.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::*;
///
/// let mut world = hecs::World::new();
/// let mut cache = TransformCache::new();
/// let camera = world.spawn_node(LocalTransform::IDENTITY);
/// let ship = world.spawn_node(LocalTransform::from_translation(Vec3::X));
/// world.node_mut(camera)?.set_auto_tracking(Some(ship), Vec3::NEG_Z, Vec3::ZERO)?;
/// world.despawn_node(ship)?;
/// propagate_transforms(&mut world, &mut cache);
/// let report = track_targets(&mut world, &mut cache);
/// assert_eq!((report.tracked, report.lost), (0, vec![(camera, ship)]));
/// assert!(world.get::<&AutoTrack>(camera).is_err()); // tracking switched off
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct TrackingReport {
    /// Nodes that turned towards their target.
    pub tracked: usize,
    /// Nodes whose world transform was rewritten (trackers and their
    /// descendants).
    pub updated: usize,
    /// `(node, target)` for each node whose target was gone (despawned, or
    /// no longer a node, or the node itself): its tracking was switched
    /// off.
    pub lost: Vec<(Entity, Entity)>,
}

/// Turns every tracking node towards its target and rewrites the world
/// transforms of it and its descendants, so that they belong to this frame
/// (OGRE's `SceneNode::_autoTrack`; docs/SEMANTICS.md §7).
///
/// Reads [`AutoTrack`], the hierarchy and the local transforms; writes the
/// trackers' `LocalTransform` rotation and the `WorldTransform` of each
/// tracker's subtree, and keeps `cache` in step with what it wrote (so the
/// next propagation does not recompute them, and the bounds pass sees them
/// as moved). Trackers run parents first (by depth), so a tracker under
/// another follows its ancestor's new orientation. A tracker whose target
/// is gone loses its [`AutoTrack`] and is listed in
/// [`TrackingReport::lost`]. Without a fixed yaw axis a tracker keeps its
/// roll from its previous orientation (shortest arc).
///
/// # Ordering
///
/// After [`propagate_transforms`](crate::propagate_transforms) with the same
/// `cache`, before the bounds pass.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::*;
///
/// let mut world = hecs::World::new();
/// let mut cache = TransformCache::new();
/// let camera = world.spawn_node(LocalTransform::IDENTITY);
/// let lens = world.spawn_child(camera, LocalTransform::from_translation(Vec3::NEG_Z))?;
/// let ship = world.spawn_node(LocalTransform::from_translation(Vec3::new(10.0, 0.0, 0.0)));
/// world.node_mut(camera)?.set_auto_tracking(Some(ship), Vec3::NEG_Z, Vec3::ZERO)?;
/// propagate_transforms(&mut world, &mut cache);
/// let report = track_targets(&mut world, &mut cache);
/// assert_eq!((report.tracked, report.updated), (1, 2)); // the camera and its child
/// // The child's world transform already follows the turn.
/// assert!(world.get::<&WorldTransform>(lens)?.translation.abs_diff_eq(Vec3::X, 1e-5));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn track_targets(world: &mut World, cache: &mut TransformCache) -> TrackingReport {
    let mut report = TrackingReport::default();
    let mut trackers = std::mem::take(&mut cache.trackers);
    trackers.clear();
    trackers.extend(
        world
            .query_mut::<(Entity, &AutoTrack)>()
            .into_iter()
            .map(|(e, t)| (0, e, *t)),
    );
    if trackers.is_empty() {
        cache.trackers = trackers;
        return report;
    }
    for t in &mut trackers {
        t.0 = depth(world, t.1);
    }
    trackers.sort_by_key(|t| t.0);
    for &(_, node, track) in &trackers {
        if track.target == node || is_node(world, track.target).is_err() {
            let _ = world.remove_one::<AutoTrack>(node);
            report.lost.push((node, track.target));
            continue;
        }
        let aim = derived(world, track.target).translation + track.offset;
        let turned = world
            .node_mut(node)
            .and_then(|mut n| n.look_at_with(aim, TransformSpace::World, track.local_direction));
        if turned.is_ok() {
            report.tracked += 1;
            report.updated += cache.refresh_subtree(world, node);
        }
    }
    cache.trackers = trackers;
    report
}

/// The number of ancestors of `node` (bounded, so a hand-made loop ends).
fn depth(world: &World, node: Entity) -> u32 {
    let limit = world.len();
    let mut depth = 0;
    let mut current = node;
    while let Ok(p) = world.get::<&Parent>(current) {
        current = p.0;
        depth += 1;
        if depth > limit {
            break;
        }
    }
    depth
}

/// Checks an [`AutoTrack`] for `node` before it is set.
pub(crate) fn checked(
    world: &World,
    node: Entity,
    target: Entity,
    local_direction: Vec3,
    offset: Vec3,
) -> Result<AutoTrack, NodeError> {
    is_node(world, target)?;
    if target == node {
        return Err(NodeError::TracksItself(node));
    }
    vectors(target, local_direction, offset).map_err(|(argument, zero)| {
        if zero {
            NodeError::ZeroLength { node, argument }
        } else {
            NodeError::NonFinite { node, argument }
        }
    })
}

/// The checks of an [`AutoTrack`] that need no world, shared by
/// [`checked`] and a saved one read back with serde: `local_direction`
/// finite and not zero, then `offset` finite. The direction is
/// [`normalised`](crate::normalised) (a unit one kept bit for bit). An
/// error names the argument and whether it was zero (else not finite).
pub(crate) fn vectors(
    target: Entity,
    local_direction: Vec3,
    offset: Vec3,
) -> Result<AutoTrack, (&'static str, bool)> {
    if !local_direction.is_finite() {
        return Err(("local_direction", false));
    }
    let local_direction = crate::normalised(local_direction.to_array())
        .map(Vec3::from_array)
        .ok_or(("local_direction", true))?;
    if !offset.is_finite() {
        return Err(("offset", false));
    }
    Ok(AutoTrack {
        target,
        local_direction,
        offset,
    })
}
