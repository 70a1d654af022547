#![doc = include_str!("../../../README.md")]

pub mod scenes;

/// The user guide (`docs/GUIDE.md`), here so that its examples are compiled
/// and run as doctests.
#[doc = include_str!("../../../docs/GUIDE.md")]
pub mod guide {}

pub use hecs;
pub use hecs_scene_graph as graph;
pub use hecs_scene_graph::*;

/// The names a game needs, in one `use`.
pub mod prelude {
    pub use hecs_scene_graph::{
        Children, Inherit, InitialTransform, LocalTransform, NodeMut, NodeRef, Parent,
        SceneGraphExt, TransformCache, TransformSpace, WorldTransform, propagate_transforms,
    };
}
