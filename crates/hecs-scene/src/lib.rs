#![doc = include_str!("../../../README.md")]

pub mod scenes;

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
