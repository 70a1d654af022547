//! Keyframe node animation for hecs-scene: clips in a shared arena,
//! sampling kernels with OGRE's and glTF's interpolation, playback states,
//! and players that drive nodes exclusively.
//!
//! # Data model
//!
//! A [`Clip`] (built once from a [`RawClip`] or with [`ClipBuilder`], and
//! validated then) has tracks; a [`Track`] targets one node by name and has
//! up to three [`Channel`]s (translation, rotation, scale), each with its
//! own keys and [`Interpolation`]. Clips live in a [`ClipLibrary`] keyed by
//! [`ClipId`] and are shared by every player.
//!
//! An [`AnimationPlayer`] component holds [`ClipState`]s: a [`Playback`]
//! (time, loop mode, weight, speed), an [`ApplyMode`] and the node bound to
//! each track. [`bind_clip`] claims each target with [`AnimatedBy`]; a node
//! is driven by one player only, and binding a node another player drives
//! fails with [`BindError::AlreadyAnimated`].
//!
//! Each frame: [`advance_players`], then [`sample_animations`] (writes
//! `LocalTransform`), then the graph's `propagate_transforms`.
//!
//! # Examples
//!
//! ```
//! use glam::Vec3;
//! use hecs_scene_animation::*;
//! use hecs_scene_graph::{LocalTransform, Name, SceneGraphExt};
//!
//! let mut world = hecs::World::new();
//! let root = world.spawn_node(LocalTransform::IDENTITY);
//! world.insert_one(root, Name::from("hips"))?;
//!
//! let mut library = ClipLibrary::new();
//! let bob = library.add(
//!     Clip::builder("bob", 2.0)
//!         .translation("hips", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::Y), (2.0, Vec3::ZERO)])
//!         .build()?,
//! );
//! let player = world.spawn(());
//! bind_clip(&mut world, player, &library, bob, &Binding::Names { root }, ApplyMode::Relative)?;
//!
//! let mut events = Vec::new();
//! let mut scratch = SampleScratch::new();
//! advance_players(&mut world, &library, 0.5, &mut events);
//! sample_animations(&mut world, &library, &mut scratch);
//! assert_eq!(world.get::<&LocalTransform>(root)?.translation, Vec3::new(0.0, 0.5, 0.0));
//!
//! // A second player cannot take the node.
//! let other = world.spawn(());
//! let err = bind_clip(&mut world, other, &library, bob, &Binding::Names { root }, ApplyMode::Relative);
//! assert_eq!(err, Err(BindError::AlreadyAnimated { node: root, by: player }));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod clip;
mod library;
mod loaded;
#[cfg(feature = "parallel")]
mod parallel;
mod playback;
mod player;
pub mod quat;
mod sample;
#[cfg(feature = "serde")]
mod serde_impls;
mod systems;

pub use clip::{
    AfterLastKey, Channel, ChannelKind, Clip, ClipBuilder, ClipError, ClipErrorKind, Interpolation,
    Marker, RawChannel, RawClip, RawTrack, RotationMode, Track,
};
/// The one threshold of every parallel pass: below this many nodes (bound
/// nodes, for sampling) a pass stays on the calling thread.
///
/// # Examples
///
/// ```
/// use hecs_scene_animation::{SampleScratch, DEFAULT_MIN_PARALLEL_NODES};
///
/// assert_eq!(DEFAULT_MIN_PARALLEL_NODES, 8192);
/// assert_eq!(SampleScratch::new().min_parallel_nodes(), DEFAULT_MIN_PARALLEL_NODES);
/// ```
pub use hecs_scene_graph::DEFAULT_MIN_PARALLEL_NODES;
pub use library::{ClipId, ClipLibrary};
pub use loaded::LoadedClip;
pub use playback::{Advance, LoopMode, MAX_MARKER_HITS, MarkerHit, Playback};
pub use player::{
    AnimatedBy, AnimationPlayer, ApplyMode, BindError, Binding, BlendMode, ClipState,
    StaleClaimWatch, StateId, bind_clip, release_stale_claims, remove_player, unbind_clip,
};
pub use sample::{ClipEnd, TrackSample, locate, sample_quat, sample_track, sample_vec3};
pub use systems::{
    AnimationEvent, SampleEvent, SampleReport, SampleScratch, advance_players, sample_animations,
};
