#![doc = include_str!("../../../README.md")]
//!
//! # Scene files
//!
//! [`file`](mod@file) reads and writes the JSON scene-file format: named
//! nodes with parents, TRS and inherit flags, and keyframe animations
//! (OGRE's `TransformKeyFrame` tracks); loading is atomic and every error
//! names the file, the place and the problem.

pub mod file;
pub mod fixtures;
#[cfg(feature = "serde")]
pub mod persist;
mod scene;

/// The user guide (`docs/GUIDE.md`), here so that its examples are compiled
/// and run as doctests.
#[doc = include_str!("../../../docs/GUIDE.md")]
pub mod guide {}

pub use hecs;
pub use hecs_scene_animation as animation;
#[cfg(feature = "gltf")]
pub use hecs_scene_gltf as gltf;
pub use hecs_scene_graph as graph;
pub use hecs_scene_graph::*;
/// The rayon whose thread pools the systems split their work over (see
/// [`Scene::update`]).
#[cfg(feature = "parallel")]
pub use rayon;
pub use scene::{FrameReport, PhaseTimes, Scene};

/// The names a game needs, in one `use`.
///
/// # Examples
///
/// ```
/// use hecs_scene::prelude::*;
///
/// let mut world = hecs::World::new();
/// let root = world.spawn_node(LocalTransform::from_translation(glam::Vec3::X));
/// let child = world.spawn((ChildOf(root),)); // granted by the next update
/// world.insert(child, node_bundle(LocalTransform::IDENTITY))?;
/// Scene::new().update(&mut world, 0.0);
/// assert_eq!(world.get::<&WorldTransform>(child)?.translation, glam::Vec3::X);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub mod prelude {
    pub use crate::{FrameReport, Scene};
    pub use hecs_scene_animation::{
        AfterLastKey, AnimatedBy, AnimationPlayer, ApplyMode, Binding, BlendMode, Clip, ClipId,
        ClipLibrary, Interpolation, LoopMode, RotationMode, StateId, bind_clip, unbind_clip,
    };
    pub use hecs_scene_graph::{
        Aabb, AttachedTo, AutoTrack, BoundsCache, ChildOf, Children, Frustum, Inherit,
        InitialTransform, LocalBounds, LocalTransform, Name, NodeMut, NodeRef, Objects, Parent,
        QueryFilter, QueryMask, SceneGraphExt, TransformCache, TransformSpace, Visible,
        WorldTransform, mark_changed, node_bundle, propagate_transforms,
    };
}
