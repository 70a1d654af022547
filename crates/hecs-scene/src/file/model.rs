use super::error::{Problem, SceneFileError};
use super::load::{LoadedScene, json_error, plan, spawn_plan};
use super::locate::misplaced_container;
use hecs::World;
use hecs_scene_animation::{ApplyMode, ClipLibrary, Interpolation, RotationMode};
use serde::{Deserialize, Serialize};

/// A whole scene file: nodes, then animations. Both lists may be left out
/// (an empty scene).
///
/// This is the serde model: [`from_json`](Self::from_json) only parses
/// (types, unknown fields, syntax); [`validate`](Self::validate) and
/// [`spawn`](Self::spawn) check the meaning (names, parents, numbers, key
/// times). [`save_scene`](super::save_scene) produces one from a `World`.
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
        let file = serde_json::from_str(json).map_err(|e| json_error(json, source, &e))?;
        // serde also reads a struct from an array of its fields in order,
        // and an enum name from a one-key object; the format has neither.
        match misplaced_container(json) {
            None => Ok(file),
            Some((place, message)) => Err(SceneFileError::new(
                source,
                place,
                Problem::Schema(message.to_owned()),
            )),
        }
    }

    /// The file as indented JSON, arrays of numbers on one line.
    ///
    /// A value that is not finite (possible only in a hand-built
    /// `SceneFile`; [`save_scene`](super::save_scene) refuses them) is
    /// written as `null`, which loading rejects.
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
    pub fn spawn(
        &self,
        source: &str,
        world: &mut World,
        library: &mut ClipLibrary,
    ) -> Result<LoadedScene, SceneFileError> {
        let plan = plan(self, source)?;
        spawn_plan(self, plan, source, world, library)
    }
}

/// One scene node. Everything but `name` may be left out.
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
}

impl NodeDesc {
    /// A root node at the origin with every default.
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
        }
    }
}

/// One animation: a clip and the mode it is played in.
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
    /// At most one track per node.
    #[serde(default)]
    pub tracks: Vec<TrackDesc>,
}

/// The keyframes of one node.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackDesc {
    /// The name of the node it drives.
    pub node: String,
    /// At least one keyframe, with strictly increasing times in
    /// `[0, length]`.
    pub keyframes: Vec<KeyframeDesc>,
}

/// One keyframe (OGRE's `TransformKeyFrame`): it sets all three channels
/// at its time. A field left out (or `null`) is the identity in relative
/// mode and the node's value in the file in absolute mode (SEMANTICS §5).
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
}

impl From<InterpolationDesc> for Interpolation {
    fn from(i: InterpolationDesc) -> Self {
        match i {
            InterpolationDesc::Step => Self::Step,
            InterpolationDesc::Linear => Self::Linear,
            InterpolationDesc::Spline => Self::Spline,
        }
    }
}

impl TryFrom<Interpolation> for InterpolationDesc {
    /// [`Interpolation::Cubic`], which a scene file cannot express.
    type Error = Interpolation;

    fn try_from(i: Interpolation) -> Result<Self, Interpolation> {
        match i {
            Interpolation::Step => Ok(Self::Step),
            Interpolation::Linear => Ok(Self::Linear),
            Interpolation::Spline => Ok(Self::Spline),
            other => Err(other),
        }
    }
}

/// The `rotation_interpolation` of an animation.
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

fn yes() -> bool {
    true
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
