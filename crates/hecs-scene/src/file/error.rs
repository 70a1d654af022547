use hecs::Entity;
use hecs_scene_animation::{ClipError, ClipId};
use std::fmt;

/// The file name [`save_scene`](super::save_scene) errors carry (saving
/// reads a `World`, not a file).
///
/// # Examples
///
/// ```
/// use hecs_scene::file::{SAVE_SOURCE, save_scene};
/// use hecs_scene::prelude::*;
///
/// let mut world = hecs::World::new();
/// let unnamed = world.spawn_node(LocalTransform::IDENTITY);
/// let err = save_scene(&world, &[unnamed], &ClipLibrary::new(), &[]).unwrap_err();
/// assert_eq!(err.file(), SAVE_SOURCE);
/// ```
pub const SAVE_SOURCE: &str = "(save)";

/// Where in a scene file a problem is. Every part is optional; the
/// [`Display`](fmt::Display) form lists those present, e.g.
/// `animation "walk", track 0 (node "hips"), keyframe 2, field "time"` or
/// `node "shelf", object 1 "crate", field "objects.bounds"`.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::SceneFile;
///
/// let err = SceneFile::from_json(r#"{ "nodes": [{ "name": "a", "scale": "big" }] }"#, "a.json").unwrap_err();
/// let place = err.place();
/// assert_eq!(place.node.as_ref().map(|n| n.0), Some(0));
/// assert_eq!(place.field.as_deref(), Some("scale"));
/// assert!(place.line_column.is_some());
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct Place {
    /// The node: its index in the file (or in the saved list) and its name
    /// when known.
    pub node: Option<(usize, Option<String>)>,
    /// The object of the node: its index in the node's `objects` (or in
    /// its attached objects, when saving) and its name when known.
    pub object: Option<(usize, Option<String>)>,
    /// The animation: index and name when known.
    pub animation: Option<(usize, Option<String>)>,
    /// The track within the animation: index and the name of its node when
    /// known.
    pub track: Option<(usize, Option<String>)>,
    /// The keyframe index within the track.
    pub keyframe: Option<usize>,
    /// The JSON field (`"time"`, `"parent"`, …), as a path below the node
    /// for the fields of its objects and auto-tracking
    /// (`"objects.bounds.min"`, `"auto_track.target"`), or for a saved clip
    /// the channel (`"rotation"`).
    pub field: Option<String>,
    /// serde_json's line and column (1-based line) of a parse error.
    pub line_column: Option<(usize, usize)>,
}

impl Place {
    /// Whether no part is known (a problem with the whole file).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::SceneFile;
    ///
    /// let whole = SceneFile::from_json("{", "cut.json").unwrap_err();
    /// assert!(!whole.place().is_empty()); // a syntax error has its line and column
    /// let ok = SceneFile::from_json(r#"{ "nodes": [{ "name": "a", "parent": "b" }] }"#, "a.json")?;
    /// let err = ok.validate("a.json").unwrap_err();
    /// assert!(!err.place().is_empty());
    /// assert!(hecs_scene::file::Place::default().is_empty());
    /// # Ok::<(), hecs_scene::file::SceneFileError>(())
    /// ```
    #[must_use]
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

    pub(super) fn node(index: usize, name: &str) -> Self {
        Self {
            node: Some((index, Some(name.to_owned()))),
            ..Self::default()
        }
    }

    pub(super) fn animation(index: usize, name: Option<&str>) -> Self {
        Self {
            animation: Some((index, name.map(str::to_owned))),
            ..Self::default()
        }
    }

    pub(super) fn object(mut self, index: usize, name: Option<&str>) -> Self {
        self.object = Some((index, name.map(str::to_owned)));
        self
    }

    pub(super) fn track(mut self, index: usize, node: &str) -> Self {
        self.track = Some((index, Some(node.to_owned())));
        self
    }

    pub(super) fn keyframe(mut self, index: usize) -> Self {
        self.keyframe = Some(index);
        self
    }

    pub(super) fn field(mut self, field: &str) -> Self {
        self.field = Some(field.to_owned());
        self
    }
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts: Vec<String> = Vec::new();
        let named = |what: &str, (i, name): &(usize, Option<String>)| match name {
            Some(name) => format!("{what} {name:?}"),
            None => format!("{what} {i}"),
        };
        if let Some(n) = &self.node {
            parts.push(named("node", n));
        }
        if let Some((i, name)) = &self.object {
            parts.push(match name {
                Some(name) => format!("object {i} {name:?}"),
                None => format!("object {i}"),
            });
        }
        if let Some(a) = &self.animation {
            parts.push(named("animation", a));
        }
        if let Some((i, node)) = &self.track {
            parts.push(match node {
                Some(node) => format!("track {i} (node {node:?})"),
                None => format!("track {i}"),
            });
        }
        if let Some(k) = self.keyframe {
            parts.push(format!("keyframe {k}"));
        }
        if let Some(field) = &self.field {
            parts.push(format!("field {field:?}"));
        }
        let structural = parts.join(", ");
        match (self.line_column, structural.is_empty()) {
            (None, _) => f.write_str(&structural),
            (Some((l, c)), true) => write!(f, "line {l}, column {c}"),
            (Some((l, c)), false) => write!(f, "{structural} (line {l}, column {c})"),
        }
    }
}

/// What is wrong (the problem part of a [`SceneFileError`]).
///
/// # Examples
///
/// ```
/// use hecs_scene::file::{Problem, load_scene_file};
///
/// let err = load_scene_file(std::path::Path::new("no/such/file.json"), &mut hecs::World::new(), &mut Default::default())
///     .unwrap_err();
/// assert!(matches!(err.problem(), Problem::Io { kind: std::io::ErrorKind::NotFound, .. }), "{err}");
/// ```
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Problem {
    /// The file could not be read.
    Io {
        /// The I/O error's kind.
        kind: std::io::ErrorKind,
        /// Its message.
        message: String,
    },
    /// The file could not be written (nothing was replaced).
    Write {
        /// The I/O error's kind.
        kind: std::io::ErrorKind,
        /// Its message.
        message: String,
    },
    /// The text is not JSON, or is cut short (serde_json's message).
    Syntax(String),
    /// JSON, but not a scene file: an unknown field (typo), a wrong type, a
    /// missing field, an unknown enum name (serde's message).
    Schema(String),
    /// A node earlier in the file (or in the saved list) has this name.
    DuplicateName {
        /// The index of the first node with it.
        first: usize,
    },
    /// An animation earlier in the file (or in the saved list) has this
    /// name.
    DuplicateAnimation {
        /// The index of the first animation with it.
        first: usize,
    },
    /// `parent` names no node of the file.
    UnknownParent(String),
    /// The parents form a cycle; the names along it, the first repeated
    /// at the end (each is the child of the next).
    ParentCycle(Vec<String>),
    /// A number is NaN or infinite (in JSON: too large for an `f32`).
    NonFinite {
        /// The component of an array, if the field is one.
        component: Option<usize>,
        /// The value read.
        value: f32,
    },
    /// A rotation is a zero quaternion, which has no direction to normalise.
    ZeroRotation,
    /// An animation's length is negative.
    NegativeLength(f32),
    /// A track has no keyframes.
    NoKeyframes,
    /// A keyframe time lies outside `[0, length]`.
    TimeOutOfRange {
        /// The time.
        time: f32,
        /// The animation length.
        length: f32,
    },
    /// A keyframe time is smaller than the one before.
    UnsortedTimes {
        /// The previous keyframe's time.
        previous: f32,
        /// This keyframe's time.
        time: f32,
    },
    /// Two keyframes have the same time.
    DuplicateTime(f32),
    /// A track names no node of the file (or, when saving, none of the
    /// saved nodes).
    UnknownNode(String),
    /// Another track of the animation drives the same node.
    DuplicateTrack {
        /// The index of the first track for the node.
        first: usize,
    },
    /// The clip built from an animation was refused (a check this module
    /// does not repeat).
    Clip(Box<ClipError>),
    /// Saving: the entity is dead or not a scene node.
    NotANode(Entity),
    /// Saving: the node has no [`Name`](crate::Name), and a scene file
    /// refers to nodes by name.
    Unnamed,
    /// Saving: the node's parent is not among the nodes being saved.
    ParentNotSaved(Entity),
    /// Saving: the clip is not in the library.
    UnknownClip(ClipId),
    /// A fixed yaw axis or an auto-tracking `local_direction` of zero
    /// length.
    ZeroAxis,
    /// A track in the keyframes form in a `cubic` animation: cubic keys
    /// need tangents, which only the channels form has.
    CubicKeyframes,
    /// A track with both keyframes and channels.
    TrackForms,
    /// A `cubic` channel whose in- and out-tangent lists differ in length.
    TangentCounts {
        /// In-tangents given.
        in_tangents: usize,
        /// Out-tangents given.
        out_tangents: usize,
    },
    /// An object earlier in the file (or in the saved list) has this name:
    /// object names are unique in a file (a node and an object may share
    /// one).
    DuplicateObject {
        /// The index of the node of the first object with it.
        node: usize,
        /// The index of that object among the node's objects.
        object: usize,
    },
    /// An object's box has `min` above `max` on an axis.
    InvertedBounds {
        /// The axis: 0, 1, 2 for x, y, z.
        axis: usize,
        /// `min` on that axis.
        min: f32,
        /// `max` on that axis.
        max: f32,
    },
    /// An auto-tracking `target` names no node of the file.
    UnknownTarget(String),
    /// A node's auto-tracking `target` is the node itself.
    TracksItself,
    /// Saving: an object attached to the node has no
    /// [`Name`](crate::Name), and every object of a scene file has one.
    UnnamedObject(Entity),
    /// Saving: the node's auto-tracking target is not among the nodes
    /// being saved.
    TargetNotSaved(Entity),
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { message, .. } => write!(f, "cannot read the file: {message}"),
            Self::Write { message, .. } => {
                write!(
                    f,
                    "cannot write the file (it was left as it was): {message}"
                )
            }
            Self::Syntax(m) => write!(f, "invalid JSON: {m}"),
            Self::Schema(m) => f.write_str(m),
            Self::DuplicateName { first } => write!(f, "node {first} has the same name"),
            Self::DuplicateAnimation { first } => {
                write!(f, "animation {first} has the same name")
            }
            Self::UnknownParent(p) => write!(f, "unknown parent {p:?}"),
            Self::ParentCycle(chain) => {
                let chain: Vec<String> = chain.iter().map(|n| format!("{n:?}")).collect();
                write!(f, "parents form a cycle: {}", chain.join(" -> "))
            }
            Self::NonFinite {
                component: Some(c),
                value,
            } => write!(f, "component {c} is {value:?}, not a finite f32"),
            Self::NonFinite {
                component: None,
                value,
            } => write!(f, "{value:?} is not a finite f32"),
            Self::ZeroRotation => write!(f, "a zero quaternion cannot be normalised"),
            Self::NegativeLength(l) => write!(f, "length {l:?} is negative"),
            Self::NoKeyframes => write!(f, "the track has no keyframes and no channels"),
            Self::TimeOutOfRange { time, length } => {
                write!(f, "time {time:?} is outside [0, {length:?}]")
            }
            Self::UnsortedTimes { previous, time } => {
                write!(f, "times are not increasing ({time:?} after {previous:?})")
            }
            Self::DuplicateTime(t) => write!(f, "two keyframes at time {t:?}"),
            Self::UnknownNode(n) => write!(f, "no node is named {n:?}"),
            Self::DuplicateTrack { first } => {
                write!(f, "track {first} already drives this node")
            }
            Self::Clip(e) => write!(f, "{e}"),
            Self::NotANode(e) => write!(f, "entity {e:?} is dead or not a scene node"),
            Self::Unnamed => write!(
                f,
                "the node has no Name component (a scene file refers to nodes by name)"
            ),
            Self::ParentNotSaved(p) => {
                write!(f, "its parent {p:?} is not among the nodes being saved")
            }
            Self::UnknownClip(id) => write!(f, "clip {id:?} is not in the library"),
            Self::ZeroAxis => write!(f, "a zero vector has no direction"),
            Self::CubicKeyframes => write!(
                f,
                "cubic keys need tangents: give this track as channels (`translation`, `rotation`, `scale`), not keyframes"
            ),
            Self::TrackForms => write!(f, "a track has keyframes or channels, not both"),
            Self::TangentCounts {
                in_tangents,
                out_tangents,
            } => write!(
                f,
                "{in_tangents} in-tangents but {out_tangents} out-tangents"
            ),
            Self::DuplicateObject { node, object } => {
                write!(f, "object {object} of node {node} has the same name")
            }
            Self::InvertedBounds { axis, min, max } => write!(
                f,
                "min {min:?} exceeds max {max:?} on the {} axis",
                ["x", "y", "z"].get(*axis).unwrap_or(&"?")
            ),
            Self::UnknownTarget(t) => write!(f, "unknown target {t:?}"),
            Self::TracksItself => write!(f, "a node cannot track itself"),
            Self::UnnamedObject(o) => write!(
                f,
                "object {o:?} has no Name component (every object of a scene file is named)"
            ),
            Self::TargetNotSaved(t) => {
                write!(f, "its target {t:?} is not among the nodes being saved")
            }
        }
    }
}

/// A scene file that could not be parsed, loaded or saved: which file,
/// where in it, and what is wrong.
///
/// Displayed as `FILE: PLACE: PROBLEM`, e.g.
/// `walk.json: animation "walk", track 0 (node "hips"), keyframe 2, field "time": times are not increasing (0.5 after 1.0)`
/// (`FILE: PROBLEM` when the place is the whole file).
///
/// # Examples
///
/// ```
/// use hecs_scene::file::load_scene;
///
/// let json = r#"{ "nodes": [{ "name": "a", "parent": "b" }] }"#;
/// let err = load_scene(json, "a.json", &mut hecs::World::new(), &mut Default::default()).unwrap_err();
/// assert_eq!(err.to_string(), r#"a.json: node "a", field "parent": unknown parent "b""#);
/// let _: &dyn std::error::Error = &err;
/// ```
#[derive(Clone, PartialEq)]
pub struct SceneFileError {
    // Boxed: a `Result` carrying it stays small.
    inner: Box<Inner>,
}

#[derive(Clone, Debug, PartialEq)]
struct Inner {
    file: String,
    place: Place,
    problem: Problem,
}

impl SceneFileError {
    pub(super) fn new(file: &str, place: Place, problem: Problem) -> Self {
        Self {
            inner: Box::new(Inner {
                file: file.to_owned(),
                place,
                problem,
            }),
        }
    }

    /// The file: the `source` given to the loader, the path, or
    /// [`SAVE_SOURCE`].
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::SceneFile;
    ///
    /// let err = SceneFile::from_json("[1, 2", "broken.json").unwrap_err();
    /// assert_eq!(err.file(), "broken.json");
    /// ```
    #[must_use]
    pub fn file(&self) -> &str {
        &self.inner.file
    }

    /// Where the problem is.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::SceneFile;
    ///
    /// let err = SceneFile::from_json(r#"{ "nodes": [{ "name": "a" }, { "name": "b", "translation": [1, 2] }] }"#, "ab.json")
    ///     .unwrap_err();
    /// assert_eq!(err.place().node, Some((1, Some("b".to_owned()))));
    /// assert_eq!(err.place().field.as_deref(), Some("translation"));
    /// ```
    #[must_use]
    pub fn place(&self) -> &Place {
        &self.inner.place
    }

    /// What the problem is.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::{Problem, SceneFile};
    ///
    /// let err = SceneFile::from_json("{ nodes", "broken.json").unwrap_err();
    /// assert!(matches!(err.problem(), Problem::Syntax(_)), "{err}");
    /// ```
    #[must_use]
    pub fn problem(&self) -> &Problem {
        &self.inner.problem
    }
}

impl fmt::Debug for SceneFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SceneFileError")
            .field("file", &self.inner.file)
            .field("place", &self.inner.place)
            .field("problem", &self.inner.problem)
            .finish()
    }
}

impl fmt::Display for SceneFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Inner {
            file,
            place,
            problem,
        } = &*self.inner;
        if place.is_empty() {
            write!(f, "{file}: {problem}")
        } else {
            write!(f, "{file}: {place}: {problem}")
        }
    }
}

impl std::error::Error for SceneFileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.inner.problem {
            Problem::Clip(e) => Some(&**e),
            _ => None,
        }
    }
}
