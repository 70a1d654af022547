//! The scene-file format: a node hierarchy and OGRE-style node animations
//! in JSON.
//!
//! # Format
//!
//! ```json
//! {
//!   "nodes": [
//!     { "name": "hips", "parent": null,
//!       "translation": [0, 1, 0], "rotation": [0, 0, 0, 1], "scale": [1, 1, 1],
//!       "inherit_orientation": true, "inherit_scale": true,
//!       "objects": [
//!         { "name": "pelvis", "bounds": { "min": [-1, -1, -1], "max": [1, 1, 1] },
//!           "visible": true, "query_mask": 4294967295 } ] },
//!     { "name": "head", "parent": "hips",
//!       "auto_track": { "target": "hips", "local_direction": [0, 0, -1], "offset": [0, 0, 0] } }
//!   ],
//!   "animations": [
//!     { "name": "walk", "length": 2.0,
//!       "interpolation": "linear", "rotation_interpolation": "linear", "mode": "relative",
//!       "tracks": [
//!         { "node": "hips", "keyframes": [
//!           { "time": 0.0, "translation": [0, 0, 0], "rotation": [0, 0, 0, 1], "scale": [1, 1, 1] } ] } ] }
//!   ]
//! }
//! ```
//!
//! - **Nodes** ([`NodeDesc`]): every field but `name` may be left out
//!   (no parent, translation 0, rotation identity, scale 1, both inherit
//!   flags true). Rotations are `[x, y, z, w]` and are normalised on load.
//!   `parent` names another node, which may come later in the file. Names
//!   are unique. A node's initial state ([`InitialTransform`]) is `initial`
//!   ([`TrsDesc`]), or its TRS when that is left out; `fixed_yaw_axis` is
//!   its [`FixedYawAxis`].
//! - **Objects** ([`ObjectDesc`], docs/SEMANTICS.md §7): a node's
//!   `objects` are attached to it in list order, each an entity with a
//!   [`Name`], a [`LocalBounds`] when `bounds` ([`BoundsDesc`]) is given,
//!   [`Visible`] (`visible`, default `true`) and [`QueryMask`]
//!   (`query_mask`, default `4294967295`). Object names are unique in the
//!   file; an object may have the name of a node.
//! - **Auto-tracking** ([`AutoTrackDesc`]): a node's `auto_track` is its
//!   [`AutoTrack`]: `target` names another node of the file,
//!   `local_direction` (default `[0, 0, -1]`, normalised on load) and
//!   `offset` (world space, default `[0, 0, 0]`).
//! - **Animations** ([`AnimationDesc`]): `interpolation` is `"step"`,
//!   `"linear"` (default), `"spline"` (Catmull-Rom, squad for rotations)
//!   or `"cubic"` (glTF `CUBICSPLINE`, channels form only);
//!   `rotation_interpolation` is `"linear"` (nlerp, default) or
//!   `"spherical"` (slerp); `mode` is `"relative"` (default, OGRE) or
//!   `"absolute"` (docs/SEMANTICS.md §5); `after_last_key` is `"hold"` or
//!   `"wrap"` (left out: the mode's default); `markers` are named times
//!   ([`MarkerDesc`]). Each track ([`TrackDesc`]) drives one node, at most
//!   one track per node, in one of two forms. **Keyframes**
//!   ([`KeyframeDesc`]), like OGRE's `TransformKeyFrame`: every keyframe
//!   sets all three channels, a field it leaves out being the identity
//!   (relative mode) or the node's value in the file (absolute mode).
//!   **Channels** ([`ChannelDesc`]): `translation`, `rotation` and `scale`
//!   each with its own times, values, interpolation and, for cubic, in and
//!   out tangents, as glTF has them.
//! - Unknown fields are errors (typos are caught), and so are wrong types,
//!   truncated text, duplicate names, unknown or cyclic parents, non-finite
//!   numbers, zero quaternions, axes and tracking directions, boxes with
//!   `min > max`, unknown tracking targets and nodes tracking themselves,
//!   negative lengths, key times that are unsorted, duplicated or outside
//!   `[0, length]`, and tracks with both forms or neither.
//!
//! # Loading and saving
//!
//! [`load_scene`] (or [`load_scene_file`]) checks the whole file first and
//! only then spawns the nodes and adds the clips: on any error nothing is
//! spawned and nothing is added. A [`SceneFileError`] displays as
//! `FILE: PLACE: PROBLEM`, the place naming node, object, animation, track,
//! keyframe and field (and serde's line and column for parse errors).
//! [`LoadedFile::play`] binds an animation to a player.
//!
//! [`save_scene`] writes nodes and clips back: each node's current
//! [`LocalTransform`], its initial state, flags, axis, name, attached
//! objects and auto-tracking, and every clip the library can hold. Load →
//! save → load gives the same world and the same clips bit for bit, so the
//! same samples.
//!
//! # Examples
//!
//! ```
//! use hecs_scene::file::load_scene;
//! use hecs_scene::prelude::*;
//!
//! let json = r#"{
//!   "nodes": [
//!     { "name": "arm", "parent": "body", "translation": [1, 0, 0] },
//!     { "name": "body", "translation": [0, 1, 0] }
//!   ],
//!   "animations": [
//!     { "name": "raise", "length": 2.0, "tracks": [
//!       { "node": "arm", "keyframes": [
//!         { "time": 0.0 },
//!         { "time": 2.0, "translation": [0, 2, 0] } ] } ] }
//!   ]
//! }"#;
//! let mut world = hecs::World::new();
//! let mut scene = Scene::new();
//! let loaded = load_scene(json, "arm.json", &mut world, &mut scene.clips)?;
//! let arm = loaded.node("arm").unwrap();
//!
//! let player = world.spawn(());
//! let raise = loaded.find_animation("raise").unwrap();
//! loaded.play(&mut world, &scene.clips, player, raise)?;
//! scene.update(&mut world, 0.5);
//!
//! // Relative mode: the initial state (1, 0, 0) plus a quarter of (0, 2, 0),
//! // under the body at (0, 1, 0).
//! let local = *world.get::<&LocalTransform>(arm)?;
//! assert_eq!(local.translation, glam::Vec3::new(1.0, 0.5, 0.0));
//! let world_position = world.get::<&WorldTransform>(arm)?.translation;
//! assert_eq!(world_position, glam::Vec3::new(1.0, 1.5, 0.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! [`InitialTransform`]: crate::InitialTransform
//! [`FixedYawAxis`]: crate::FixedYawAxis
//! [`LocalTransform`]: crate::LocalTransform
//! [`Name`]: crate::Name
//! [`LocalBounds`]: crate::LocalBounds
//! [`Visible`]: crate::Visible
//! [`QueryMask`]: crate::QueryMask
//! [`AutoTrack`]: crate::AutoTrack

mod error;
mod load;
mod locate;
mod model;
mod save;

pub use error::{Place, Problem, SAVE_SOURCE, SceneFileError};
pub use load::{LoadedFile, load_scene, load_scene_file};
pub use model::{
    AfterLastKeyDesc, AnimationDesc, ApplyModeDesc, AutoTrackDesc, BoundsDesc, ChannelDesc,
    InterpolationDesc, KeyframeDesc, MarkerDesc, NodeDesc, ObjectDesc, RotationInterpolationDesc,
    SceneFile, TrackDesc, TrsDesc,
};
pub use save::{save_scene, write_atomically};
