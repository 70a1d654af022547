use super::error::{Problem, SceneFileError};
use super::load::{LoadedFile, json_error, plan, spawn_plan};
use super::locate::misplaced_container;
use hecs::World;
use hecs_scene_animation::{AfterLastKey, ApplyMode, ClipLibrary, Interpolation, RotationMode};
use serde::{Deserialize, Serialize};

/// A whole scene file: nodes, then animations. Both lists may be left out
/// (an empty scene).
///
/// This is the serde model: [`from_json`](Self::from_json) only parses
/// (types, unknown fields, syntax); [`validate`](Self::validate) and
/// [`spawn`](Self::spawn) check the meaning (names, parents, numbers, key
/// times). [`save_scene`](super::save_scene) produces one from a `World`.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::SceneFile;
///
/// let file = SceneFile::from_json(r#"{ "nodes": [{ "name": "a" }, { "name": "b", "parent": "a" }] }"#, "ab.json")?;
/// assert_eq!(file.nodes.len(), 2);
/// assert!(file.animations.is_empty());
/// let mut world = hecs::World::new();
/// let loaded = file.spawn("ab.json", &mut world, &mut hecs_scene::animation::ClipLibrary::new())?;
/// assert_eq!(hecs_scene::parent_of(&world, loaded.nodes[1]), Some(loaded.nodes[0]));
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// The nodes, in file order. A parent may come after its children.
    #[serde(default)]
    pub nodes: Vec<NodeDesc>,
    /// The animations, in file order.
    #[serde(default)]
    pub animations: Vec<AnimationDesc>,
}

impl SceneFile {
    /// Parses a scene file without checking its meaning. `source` names the
    /// text in errors (usually the file name).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::{Problem, SceneFile};
    ///
    /// let file = SceneFile::from_json(r#"{ "nodes": [{ "name": "hips" }] }"#, "a.json")?;
    /// assert_eq!(file.nodes[0].scale, [1.0, 1.0, 1.0]);
    ///
    /// // A typo is an unknown field, reported with its place.
    /// let err = SceneFile::from_json(r#"{ "nodes": [{ "name": "hips", "scael": [2, 2, 2] }] }"#, "a.json")
    ///     .unwrap_err();
    /// assert_eq!(err.place().field.as_deref(), Some("scael"));
    /// assert!(matches!(err.problem(), Problem::Schema(_)));
    /// # Ok::<(), hecs_scene::file::SceneFileError>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`Problem::Syntax`](super::Problem::Syntax) for text that is not
    /// JSON or is cut short, [`Problem::Schema`](super::Problem::Schema)
    /// for unknown fields, wrong types, missing fields and unknown enum
    /// names; both carry serde's line and column and, where it can be told,
    /// the node, animation, track, keyframe and field.
    pub fn from_json(json: &str, source: &str) -> Result<Self, SceneFileError> {
        // serde also reads a struct from an array of its fields in order,
        // and an enum name from a one-key object; the format has neither.
        // Such a container is the error whenever it comes first, also when
        // serde then fails on what it read from it.
        let misplaced = misplaced_container(json).map(|(place, message)| {
            SceneFileError::new(source, place, Problem::Schema(message.to_owned()))
        });
        match serde_json::from_str(json) {
            Ok(file) => misplaced.map_or(Ok(file), Err),
            Err(e) => {
                let first = misplaced.filter(|m| {
                    m.place().line_column <= Some((e.line(), e.column())) || e.line() == 0
                });
                Err(first.unwrap_or_else(|| json_error(json, source, &e)))
            }
        }
    }

    /// The file as indented JSON, arrays of numbers on one line.
    ///
    /// A value that is not finite (possible only in a hand-built
    /// `SceneFile`; [`save_scene`](super::save_scene) refuses them) is
    /// written as `null`, which loading rejects.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::{NodeDesc, SceneFile};
    ///
    /// let file = SceneFile { nodes: vec![NodeDesc::new("hips")], ..SceneFile::default() };
    /// let text = file.to_json_pretty();
    /// assert!(text.contains("\"name\": \"hips\""));
    /// assert_eq!(SceneFile::from_json(&text, "hips.json")?, file);
    /// # Ok::<(), hecs_scene::file::SceneFileError>(())
    /// ```
    #[must_use]
    pub fn to_json_pretty(&self) -> String {
        // Serialising plain structs, strings, numbers and bools into a
        // `String` has no way to fail.
        let pretty = serde_json::to_string_pretty(self).expect("plain data always serialises");
        compact_number_arrays(&pretty)
    }

    /// Checks everything [`spawn`](Self::spawn) checks, without a `World`.
    ///
    /// # Errors
    ///
    /// As [`spawn`](Self::spawn).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::{NodeDesc, Problem, SceneFile};
    ///
    /// let mut file = SceneFile { nodes: vec![NodeDesc::new("a"), NodeDesc::new("a")], ..SceneFile::default() };
    /// let err = file.validate("twins.json").unwrap_err();
    /// assert!(matches!(err.problem(), Problem::DuplicateName { .. }), "{err}");
    /// file.nodes[1].name = "b".into();
    /// assert!(file.validate("twins.json").is_ok());
    /// ```
    pub fn validate(&self, source: &str) -> Result<(), SceneFileError> {
        plan(self, source).map(|_| ())
    }

    /// Checks the file and, only if all of it is valid, spawns its nodes
    /// into `world` and adds its animations to `library` (see
    /// [`load_scene`](super::load_scene) for what is spawned).
    ///
    /// # Errors
    ///
    /// A [`SceneFileError`] naming `source`, the place and the problem:
    /// duplicate or unknown names, parent cycles, non-finite numbers, zero
    /// quaternions, negative lengths, key times that are unsorted,
    /// duplicated or outside the length, tracks without keyframes, two
    /// tracks for one node. Nothing is spawned or added then.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::{NodeDesc, SceneFile};
    /// use hecs_scene::prelude::*;
    ///
    /// let mut hand = NodeDesc::new("hand");
    /// hand.parent = Some("arm".into());
    /// hand.translation = [0.0, 2.0, 0.0];
    /// let file = SceneFile { nodes: vec![hand, NodeDesc::new("arm")], ..SceneFile::default() };
    /// let mut world = hecs::World::new();
    /// let loaded = file.spawn("arm.json", &mut world, &mut ClipLibrary::new())?;
    /// let hand = loaded.node("hand").expect("loaded");
    /// assert_eq!(world.get::<&LocalTransform>(hand)?.translation, glam::Vec3::new(0.0, 2.0, 0.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn spawn(
        &self,
        source: &str,
        world: &mut World,
        library: &mut ClipLibrary,
    ) -> Result<LoadedFile, SceneFileError> {
        let plan = plan(self, source)?;
        Ok(spawn_plan(self, plan, world, library))
    }
}

/// One scene node. Everything but `name` may be left out.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::SceneFile;
///
/// let file = SceneFile::from_json(r#"{ "nodes": [{ "name": "n", "scale": [2, 2, 2], "inherit_scale": false }] }"#, "n.json")?;
/// let n = &file.nodes[0];
/// assert_eq!((n.scale, n.inherit_scale, n.inherit_orientation), ([2.0; 3], false, true));
/// assert_eq!(n.rotation, [0.0, 0.0, 0.0, 1.0]); // left out: the identity
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeDesc {
    /// The node's name, unique in the file; becomes its [`Name`](crate::Name).
    pub name: String,
    /// The name of the parent node (which may come later in the file), or
    /// `null` / left out for a root.
    #[serde(default)]
    pub parent: Option<String>,
    /// Local translation; default `[0, 0, 0]`.
    #[serde(default = "zero3")]
    pub translation: [f32; 3],
    /// Local rotation as `[x, y, z, w]`, normalised on load; default
    /// `[0, 0, 0, 1]`.
    #[serde(default = "identity4")]
    pub rotation: [f32; 4],
    /// Local scale; default `[1, 1, 1]`.
    #[serde(default = "one3")]
    pub scale: [f32; 3],
    /// Whether the node inherits its parent's orientation; default `true`.
    #[serde(default = "yes")]
    pub inherit_orientation: bool,
    /// Whether the node inherits its parent's scale; default `true`.
    #[serde(default = "yes")]
    pub inherit_scale: bool,
    /// The node's initial state (what relative animation starts from and
    /// `reset_to_initial_state` restores); left out: the node's TRS above.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<TrsDesc>,
    /// The fixed yaw axis in parent space (normalised on load); left out:
    /// none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fixed_yaw_axis: Option<[f32; 3]>,
    /// The objects attached to the node, in attach order ([`ObjectDesc`]);
    /// left out: none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub objects: Vec<ObjectDesc>,
    /// The node's auto-tracking ([`AutoTrackDesc`]); left out: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub auto_track: Option<AutoTrackDesc>,
}

/// An object attached to a node (docs/SEMANTICS.md §7): an entity with a
/// [`Name`](crate::Name), a [`LocalBounds`](crate::LocalBounds) when
/// `bounds` is given, [`Visible`](crate::Visible) and
/// [`QueryMask`](crate::QueryMask). Everything but `name` may be left out.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::SceneFile;
///
/// let json = r#"{ "nodes": [{ "name": "n", "objects": [{ "name": "flag", "visible": false }] }] }"#;
/// let object = &SceneFile::from_json(json, "n.json")?.nodes[0].objects[0];
/// assert_eq!((object.name.as_str(), object.visible, object.query_mask), ("flag", false, u32::MAX));
/// assert!(object.bounds.is_none());
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    /// The object's name. No two objects of a file share one; an object
    /// may have the name of a node.
    pub name: String,
    /// Its box in the node's space; left out: none (never a query hit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<BoundsDesc>,
    /// Whether it is visible; default `true`.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub visible: bool,
    /// Its query mask; default `4294967295` (every bit).
    #[serde(default = "all_bits", skip_serializing_if = "is_all_bits")]
    pub query_mask: u32,
}

impl ObjectDesc {
    /// A visible object named `name`, without a box, with every query bit.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::ObjectDesc;
    ///
    /// let object = ObjectDesc::new("crate");
    /// assert_eq!((object.visible, object.query_mask), (true, u32::MAX));
    /// assert!(object.bounds.is_none());
    /// ```
    #[must_use]
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            bounds: None,
            visible: true,
            query_mask: all_bits(),
        }
    }
}

/// An axis-aligned box: finite corners, `min ≤ max` on every axis.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::{BoundsDesc, SceneFile};
///
/// let json = r#"{ "nodes": [{ "name": "n", "objects": [{ "name": "box", "bounds": { "min": [-1, 0, -1], "max": [1, 2, 1] } }] }] }"#;
/// let bounds = SceneFile::from_json(json, "n.json")?.nodes[0].objects[0].bounds;
/// assert_eq!(bounds, Some(BoundsDesc { min: [-1.0, 0.0, -1.0], max: [1.0, 2.0, 1.0] }));
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsDesc {
    /// The minimum corner.
    pub min: [f32; 3],
    /// The maximum corner.
    pub max: [f32; 3],
}

/// A node's auto-tracking ([`AutoTrack`](crate::AutoTrack)): every frame,
/// after propagation, the node turns `local_direction` towards the derived
/// position of `target` plus `offset` (docs/SEMANTICS.md §7).
///
/// # Examples
///
/// ```
/// use hecs_scene::file::SceneFile;
///
/// let json = r#"{ "nodes": [{ "name": "eye", "auto_track": { "target": "ship" } }, { "name": "ship" }] }"#;
/// let track = SceneFile::from_json(json, "eye.json")?.nodes[0].auto_track.clone().expect("given");
/// assert_eq!(track.target, "ship");
/// assert_eq!((track.local_direction, track.offset), ([0.0, 0.0, -1.0], [0.0; 3]));
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AutoTrackDesc {
    /// The name of the tracked node (not the node itself; it may come later
    /// in the file).
    pub target: String,
    /// The node's direction that faces the target, normalised on load;
    /// default `[0, 0, -1]`.
    #[serde(default = "neg_z")]
    pub local_direction: [f32; 3],
    /// Added to the target's derived position, in world space; default
    /// `[0, 0, 0]`.
    #[serde(default = "zero3")]
    pub offset: [f32; 3],
}

impl AutoTrackDesc {
    /// Tracking `target` with the default direction (`-Z`) and no offset.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::AutoTrackDesc;
    ///
    /// let track = AutoTrackDesc::new("ship");
    /// assert_eq!(track.target, "ship");
    /// assert_eq!((track.local_direction, track.offset), ([0.0, 0.0, -1.0], [0.0; 3]));
    /// ```
    #[must_use]
    pub fn new(target: impl Into<String>) -> Self {
        Self {
            target: target.into(),
            local_direction: neg_z(),
            offset: zero3(),
        }
    }
}

/// A translation, rotation and scale; every field may be left out.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::SceneFile;
///
/// let json = r#"{ "nodes": [{ "name": "n", "translation": [1, 0, 0], "initial": { "translation": [0, 0, 0] } }] }"#;
/// let initial = SceneFile::from_json(json, "n.json")?.nodes[0].initial.expect("given");
/// assert_eq!((initial.translation, initial.scale), ([0.0; 3], [1.0; 3]));
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrsDesc {
    /// Translation; default `[0, 0, 0]`.
    #[serde(default = "zero3")]
    pub translation: [f32; 3],
    /// Rotation `[x, y, z, w]`, normalised on load; default `[0, 0, 0, 1]`.
    #[serde(default = "identity4")]
    pub rotation: [f32; 4],
    /// Scale; default `[1, 1, 1]`.
    #[serde(default = "one3")]
    pub scale: [f32; 3],
}

impl NodeDesc {
    /// A root node at the origin with every default.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::NodeDesc;
    ///
    /// let node = NodeDesc::new("hips");
    /// assert_eq!((node.translation, node.rotation, node.scale), ([0.0; 3], [0.0, 0.0, 0.0, 1.0], [1.0; 3]));
    /// assert!(node.parent.is_none() && node.objects.is_empty());
    /// ```
    #[must_use]
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            parent: None,
            translation: zero3(),
            rotation: identity4(),
            scale: one3(),
            inherit_orientation: true,
            inherit_scale: true,
            initial: None,
            fixed_yaw_axis: None,
            objects: Vec::new(),
            auto_track: None,
        }
    }
}

/// One animation: a clip and the mode it is played in.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::{ApplyModeDesc, InterpolationDesc, SceneFile};
///
/// let json = r#"{ "nodes": [{ "name": "n" }], "animations": [{ "name": "bob", "length": 2,
///   "tracks": [{ "node": "n", "keyframes": [{ "time": 0 }, { "time": 2, "translation": [0, 1, 0] }] }] }] }"#;
/// let a = &SceneFile::from_json(json, "bob.json")?.animations[0];
/// assert_eq!((a.name.as_str(), a.length), ("bob", 2.0));
/// assert_eq!((a.interpolation, a.mode), (InterpolationDesc::Linear, ApplyModeDesc::Relative));
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnimationDesc {
    /// The clip's name, unique among the file's animations.
    pub name: String,
    /// Length in seconds, `≥ 0`.
    pub length: f32,
    /// How every channel interpolates; default `linear`.
    #[serde(default)]
    pub interpolation: InterpolationDesc,
    /// How rotations interpolate under `linear` (and are weighted in
    /// relative mode); default `linear` (nlerp).
    #[serde(default)]
    pub rotation_interpolation: RotationInterpolationDesc,
    /// How samples reach the nodes; default `relative`.
    #[serde(default)]
    pub mode: ApplyModeDesc,
    /// What channels read after their last key (docs/SEMANTICS.md §5);
    /// left out: `wrap` in relative mode, `hold` in absolute mode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub after_last_key: Option<AfterLastKeyDesc>,
    /// Named times, reported when playback crosses them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub markers: Vec<MarkerDesc>,
    /// At most one track per node.
    #[serde(default)]
    pub tracks: Vec<TrackDesc>,
}

/// A named time of an animation.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::{MarkerDesc, SceneFile};
///
/// let json = r#"{ "animations": [{ "name": "walk", "length": 1, "markers": [{ "name": "step", "time": 0.5 }] }] }"#;
/// let markers = &SceneFile::from_json(json, "walk.json")?.animations[0].markers;
/// assert_eq!(markers, &[MarkerDesc { name: "step".into(), time: 0.5 }]);
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerDesc {
    /// Its name (several markers may share one).
    pub name: String,
    /// Its time in `[0, length]`.
    pub time: f32,
}

/// The keys of one node, in one of two forms: `keyframes` (OGRE's
/// `TransformKeyFrame`: every keyframe sets all three channels, with the
/// animation's interpolation), or channels (`translation`, `rotation`,
/// `scale`, each with its own times, values and interpolation, as glTF
/// has them). A track has one form or the other, not both.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::SceneFile;
///
/// let json = r#"{ "nodes": [{ "name": "n" }], "animations": [{ "name": "a", "length": 1, "tracks": [
///   { "node": "n", "translation": { "times": [0, 1], "values": [[0, 0, 0], [1, 0, 0]] } }] }] }"#;
/// let track = &SceneFile::from_json(json, "a.json")?.animations[0].tracks[0];
/// assert_eq!(track.node, "n");
/// assert!(track.keyframes.is_empty() && track.translation.is_some() && track.rotation.is_none());
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackDesc {
    /// The name of the node it drives.
    pub node: String,
    /// Keyframes with strictly increasing times in `[0, length]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub keyframes: Vec<KeyframeDesc>,
    /// How this track's rotations interpolate under `linear` (and are
    /// weighted in relative mode); left out: the animation's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_interpolation: Option<RotationInterpolationDesc>,
    /// Translation channel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translation: Option<ChannelDesc<[f32; 3]>>,
    /// Rotation channel, values `[x, y, z, w]` (normalised on load).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<ChannelDesc<[f32; 4]>>,
    /// Scale channel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<ChannelDesc<[f32; 3]>>,
}

impl TrackDesc {
    /// A track of `node` in the keyframes form.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::{KeyframeDesc, TrackDesc};
    ///
    /// let key = |time| KeyframeDesc { time, translation: None, rotation: None, scale: None };
    /// let track = TrackDesc::keyframes("hips", vec![key(0.0), key(1.0)]);
    /// assert_eq!((track.node.as_str(), track.keyframes.len()), ("hips", 2));
    /// assert!(!track.has_channels());
    /// ```
    #[must_use]
    pub fn keyframes(node: impl Into<String>, keyframes: Vec<KeyframeDesc>) -> Self {
        Self {
            node: node.into(),
            keyframes,
            rotation_interpolation: None,
            translation: None,
            rotation: None,
            scale: None,
        }
    }

    /// Whether the track has any channel (the channels form).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::SceneFile;
    ///
    /// let json = r#"{ "nodes": [{ "name": "n" }], "animations": [{ "name": "a", "length": 1, "tracks": [
    ///   { "node": "n", "scale": { "times": [0], "values": [[2, 2, 2]] } },
    ///   { "node": "n", "keyframes": [{ "time": 0 }] }] }] }"#;
    /// let tracks = &SceneFile::from_json(json, "a.json")?.animations[0].tracks;
    /// assert!(tracks[0].has_channels());
    /// assert!(!tracks[1].has_channels());
    /// # Ok::<(), hecs_scene::file::SceneFileError>(())
    /// ```
    #[must_use]
    pub fn has_channels(&self) -> bool {
        self.translation.is_some() || self.rotation.is_some() || self.scale.is_some()
    }
}

/// One channel of a track in the channels form: key times and one value
/// per time; `cubic` channels also have one in and one out tangent per
/// key (glTF `CUBICSPLINE`).
///
/// # Examples
///
/// ```
/// use hecs_scene::file::{InterpolationDesc, SceneFile};
///
/// let json = r#"{ "nodes": [{ "name": "n" }], "animations": [{ "name": "a", "length": 1, "tracks": [
///   { "node": "n", "translation": { "interpolation": "step", "times": [0, 1], "values": [[0, 0, 0], [1, 0, 0]] } }] }] }"#;
/// let file = SceneFile::from_json(json, "a.json")?;
/// let channel = file.animations[0].tracks[0].translation.as_ref().expect("given");
/// assert_eq!(channel.interpolation, Some(InterpolationDesc::Step));
/// assert_eq!((channel.times.len(), channel.values[1]), (2, [1.0, 0.0, 0.0]));
/// assert!(channel.in_tangents.is_empty());
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelDesc<T> {
    /// How the channel interpolates; left out: the animation's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interpolation: Option<InterpolationDesc>,
    /// Key times, strictly increasing, in `[0, length]`.
    pub times: Vec<f32>,
    /// One value per key.
    pub values: Vec<T>,
    /// `cubic` only: one in-tangent per key.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub in_tangents: Vec<T>,
    /// `cubic` only: one out-tangent per key.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub out_tangents: Vec<T>,
}

/// One keyframe (OGRE's `TransformKeyFrame`): it sets all three channels
/// at its time. A field left out (or `null`) is the identity in relative
/// mode and the node's value in the file in absolute mode (docs/SEMANTICS.md §5).
///
/// # Examples
///
/// ```
/// use hecs_scene::file::SceneFile;
///
/// let json = r#"{ "nodes": [{ "name": "n" }], "animations": [{ "name": "a", "length": 1, "tracks": [
///   { "node": "n", "keyframes": [{ "time": 0.5, "scale": [2, 2, 2] }] }] }] }"#;
/// let key = &SceneFile::from_json(json, "a.json")?.animations[0].tracks[0].keyframes[0];
/// assert_eq!((key.time, key.scale, key.translation), (0.5, Some([2.0; 3]), None));
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyframeDesc {
    /// Time in seconds.
    pub time: f32,
    /// Translation at this time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translation: Option<[f32; 3]>,
    /// Rotation `[x, y, z, w]` at this time (normalised on load).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<[f32; 4]>,
    /// Scale at this time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<[f32; 3]>,
}

/// The `interpolation` of an animation.
///
/// # Examples
///
/// ```
/// use hecs_scene::animation::Interpolation;
/// use hecs_scene::file::InterpolationDesc;
///
/// let spline: InterpolationDesc = serde_json::from_str("\"spline\"")?;
/// assert_eq!(spline, InterpolationDesc::Spline);
/// assert_eq!(Interpolation::from(spline), Interpolation::Spline);
/// # Ok::<(), serde_json::Error>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InterpolationDesc {
    /// `"step"`: [`Interpolation::Step`].
    Step,
    /// `"linear"`: [`Interpolation::Linear`].
    #[default]
    Linear,
    /// `"spline"`: [`Interpolation::Spline`] (Catmull-Rom, squad for
    /// rotations).
    Spline,
    /// `"cubic"`: [`Interpolation::Cubic`] (glTF `CUBICSPLINE`; channels
    /// form only, with tangents).
    Cubic,
}

impl From<InterpolationDesc> for Interpolation {
    fn from(i: InterpolationDesc) -> Self {
        match i {
            InterpolationDesc::Step => Self::Step,
            InterpolationDesc::Linear => Self::Linear,
            InterpolationDesc::Spline => Self::Spline,
            InterpolationDesc::Cubic => Self::Cubic,
        }
    }
}

impl From<Interpolation> for InterpolationDesc {
    fn from(i: Interpolation) -> Self {
        match i {
            Interpolation::Step => Self::Step,
            Interpolation::Linear => Self::Linear,
            Interpolation::Spline => Self::Spline,
            Interpolation::Cubic => Self::Cubic,
        }
    }
}

/// The `after_last_key` of an animation (docs/SEMANTICS.md §5).
///
/// # Examples
///
/// ```
/// use hecs_scene::file::AfterLastKeyDesc;
///
/// assert_eq!(serde_json::from_str::<AfterLastKeyDesc>("\"wrap\"")?, AfterLastKeyDesc::Wrap);
/// assert!(serde_json::from_str::<AfterLastKeyDesc>("\"loop\"").is_err());
/// # Ok::<(), serde_json::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AfterLastKeyDesc {
    /// `"hold"`: [`AfterLastKey::Hold`].
    Hold,
    /// `"wrap"`: [`AfterLastKey::Wrap`].
    Wrap,
}

impl From<AfterLastKeyDesc> for AfterLastKey {
    fn from(a: AfterLastKeyDesc) -> Self {
        match a {
            AfterLastKeyDesc::Hold => Self::Hold,
            AfterLastKeyDesc::Wrap => Self::Wrap,
        }
    }
}

impl From<AfterLastKey> for AfterLastKeyDesc {
    fn from(a: AfterLastKey) -> Self {
        match a {
            AfterLastKey::Hold => Self::Hold,
            AfterLastKey::Wrap => Self::Wrap,
        }
    }
}

/// The `rotation_interpolation` of an animation.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::RotationInterpolationDesc;
///
/// assert_eq!(RotationInterpolationDesc::default(), RotationInterpolationDesc::Linear);
/// assert_eq!(serde_json::to_string(&RotationInterpolationDesc::Spherical)?, "\"spherical\"");
/// # Ok::<(), serde_json::Error>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RotationInterpolationDesc {
    /// `"linear"`: nlerp, [`RotationMode::Nlerp`] (OGRE `RIM_LINEAR`).
    #[default]
    Linear,
    /// `"spherical"`: slerp, [`RotationMode::Slerp`] (OGRE `RIM_SPHERICAL`).
    Spherical,
}

impl From<RotationInterpolationDesc> for RotationMode {
    fn from(r: RotationInterpolationDesc) -> Self {
        match r {
            RotationInterpolationDesc::Linear => Self::Nlerp,
            RotationInterpolationDesc::Spherical => Self::Slerp,
        }
    }
}

impl From<RotationMode> for RotationInterpolationDesc {
    fn from(r: RotationMode) -> Self {
        match r {
            RotationMode::Nlerp => Self::Linear,
            RotationMode::Slerp => Self::Spherical,
        }
    }
}

/// The `mode` of an animation.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::ApplyModeDesc;
///
/// assert_eq!(ApplyModeDesc::default(), ApplyModeDesc::Relative);
/// assert_eq!(serde_json::from_str::<ApplyModeDesc>("\"absolute\"")?, ApplyModeDesc::Absolute);
/// # Ok::<(), serde_json::Error>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ApplyModeDesc {
    /// `"relative"`: [`ApplyMode::Relative`] (OGRE).
    #[default]
    Relative,
    /// `"absolute"`: [`ApplyMode::Absolute`] (glTF).
    Absolute,
}

impl From<ApplyModeDesc> for ApplyMode {
    fn from(m: ApplyModeDesc) -> Self {
        match m {
            ApplyModeDesc::Relative => Self::Relative,
            ApplyModeDesc::Absolute => Self::Absolute,
        }
    }
}

impl From<ApplyMode> for ApplyModeDesc {
    fn from(m: ApplyMode) -> Self {
        match m {
            ApplyMode::Relative => Self::Relative,
            ApplyMode::Absolute => Self::Absolute,
        }
    }
}

fn zero3() -> [f32; 3] {
    [0.0; 3]
}

fn one3() -> [f32; 3] {
    [1.0; 3]
}

fn identity4() -> [f32; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

fn neg_z() -> [f32; 3] {
    [0.0, 0.0, -1.0]
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

fn all_bits() -> u32 {
    u32::MAX
}

fn is_all_bits(mask: &u32) -> bool {
    *mask == u32::MAX
}

/// Puts every array that holds only numbers (or `null`) on one line:
/// `[0.0, 1.0, 0.0]` instead of five lines. Strings are never touched
/// (the scan stops at a quote).
fn compact_number_arrays(pretty: &str) -> String {
    let bytes = pretty.as_bytes();
    let mut out = String::with_capacity(pretty.len());
    let mut in_string = false;
    let mut escaped = false;
    let mut copied = 0;
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        if in_string {
            match b {
                _ if escaped => escaped = false,
                b'\\' => escaped = true,
                b'"' => in_string = false,
                _ => {}
            }
            i += 1;
            continue;
        }
        match b {
            b'"' => in_string = true,
            b'[' => {
                let body = bytes[i + 1..]
                    .iter()
                    .position(|&c| !(c.is_ascii_digit() || b"-+.eE,nul \n\r\t".contains(&c)))
                    .map(|n| i + 1 + n);
                if let Some(end) = body.filter(|&end| bytes[end] == b']') {
                    out.push_str(&pretty[copied..i]);
                    let items: Vec<&str> = pretty[i + 1..end]
                        .split(',')
                        .map(str::trim)
                        .filter(|s| !s.is_empty())
                        .collect();
                    out.push('[');
                    out.push_str(&items.join(", "));
                    out.push(']');
                    copied = end + 1;
                    i = end + 1;
                    continue;
                }
            }
            _ => {}
        }
        i += 1;
    }
    out.push_str(&pretty[copied..]);
    out
}

#[cfg(test)]
mod tests {
    use super::compact_number_arrays;

    #[test]
    fn number_arrays_go_on_one_line_and_strings_stay() {
        let pretty = "{\n  \"a\": [\n    1.0,\n    -2e-7\n  ],\n  \"s\": \"[\\\"x\\\" 1]\",\n  \"o\": [\n    {}\n  ],\n  \"e\": []\n}";
        assert_eq!(
            compact_number_arrays(pretty),
            "{\n  \"a\": [1.0, -2e-7],\n  \"s\": \"[\\\"x\\\" 1]\",\n  \"o\": [\n    {}\n  ],\n  \"e\": []\n}"
        );
    }
}
