//! Scene-graph hierarchy, OGRE-style node operations and flat transform
//! propagation for the [`hecs`] ECS.
//!
//! # Data model
//!
//! A *node* is any entity with a [`LocalTransform`] and a [`WorldTransform`].
//! The hierarchy is two components kept in step by [`SceneGraphExt`]: a
//! child has [`Parent`], a parent has [`Children`] (in insertion order).
//! [`Inherit`] switches off inheriting the parent's orientation or scale,
//! [`InitialTransform`] holds OGRE's initial state and [`FixedYawAxis`]
//! OGRE's fixed yaw axis. The derived transform follows docs/SEMANTICS.md §2:
//! no shear ever appears under non-uniformly scaled parents.
//!
//! [`NodeMut`] gives OGRE's node operations (translate / rotate / scale in
//! local, parent and world space, look-at, conversions); its derived values
//! are always current. [`propagate_transforms`] writes every
//! `WorldTransform` in one flat, parents-first pass and skips what did not
//! change; its maths is the slice kernel [`propagate_slices`].
//!
//! # Examples
//!
//! ```
//! use glam::{Quat, Vec3};
//! use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache, TransformSpace, WorldTransform};
//!
//! let mut world = hecs::World::new();
//! let mut cache = TransformCache::new();
//! let parent = world.spawn_node(LocalTransform::new(
//!     Vec3::new(10.0, 0.0, 0.0),
//!     Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
//!     Vec3::new(2.0, 1.0, 1.0),
//! ));
//! let child = world.spawn_child(parent, LocalTransform::from_translation(Vec3::X))?;
//!
//! world.node_mut(child)?.translate(Vec3::new(0.0, 0.0, -4.0), TransformSpace::World)?;
//! propagate_transforms(&mut world, &mut cache);
//!
//! let derived = world.get::<&WorldTransform>(child)?.translation;
//! assert!(derived.abs_diff_eq(Vec3::new(10.0, 0.0, -6.0), 1e-5));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod aabb;
mod batch;
mod bounds;
mod changes;
mod components;
mod error;
mod frustum;
mod hierarchy;
mod node;
mod objects;
mod propagate;
mod query;
mod requests;
#[cfg(feature = "serde")]
mod serde_impls;
mod track;
mod validate;

pub use aabb::{Aabb, AabbError, LocalBounds};
pub use batch::{NewNode, NewObject, NewTrack, NodeBatch, SpawnedBatch};
pub use bounds::{BoundsCache, BoundsStats, update_bounds};
pub use changes::{change_marks_wanted, mark_changed, mark_changed_all};
pub use components::{
    Children, FixedYawAxis, Inherit, InitialTransform, LocalTransform, Name, Parent,
    TransformSpace, UNIT_TOLERANCE, WorldTransform, WorldTransformA, normalised,
};
pub use error::{BatchError, HierarchyError, NodeError};
pub use frustum::{DepthRange, Frustum, FrustumError};
pub use hierarchy::{SceneGraphExt, node_bundle, parent_of};
pub use node::{NodeMut, NodeRef, rotation_arc};
pub use objects::{AttachedTo, Objects, QueryMask, Visible, attached_node};
pub use propagate::{
    DEFAULT_MIN_PARALLEL_NODES, DEFAULT_VERIFY_INTERVAL, LengthMismatch, NO_PARENT,
    PropagationStats, Topology, TransformCache, propagate_slices, propagate_transforms,
};
pub use query::{QueryError, QueryFilter, QueryHit, RayHit, RenderItem};
pub use requests::{ChildOf, RefusedRequest};
pub use track::{AutoTrack, TrackingReport, track_targets};
pub use validate::{Inconsistency, validate};
