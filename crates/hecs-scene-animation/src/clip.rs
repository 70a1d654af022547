use crate::player::ApplyMode;
use crate::quat::squad_tangents;
use crate::sample::ClipEnd;
use glam::{Quat, Vec3};
use std::fmt;

/// How a channel interpolates between keys (docs/SEMANTICS.md §5).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{sample_vec3, Clip, ClipEnd, Interpolation};
///
/// let keys = [(0.0, Vec3::ZERO), (1.0, Vec3::X)];
/// let clip = Clip::builder("slide", 1.0)
///     .translation("a", Interpolation::Step, keys)
///     .translation("b", Interpolation::Linear, keys)
///     .build()?;
/// let at = |i: usize| sample_vec3(clip.tracks()[i].translation().unwrap(), 0.25, ClipEnd::HOLD, &mut 0);
/// assert_eq!(at(0), Vec3::ZERO); // step: the key before
/// assert_eq!(at(1), Vec3::new(0.25, 0.0, 0.0)); // linear: a quarter of the way
/// assert_eq!(Interpolation::default(), Interpolation::Linear);
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Interpolation {
    /// The value of the last key at or before the time.
    Step,
    /// Linear: lerp for vectors; nlerp or slerp for rotations (see
    /// [`RotationMode`]).
    #[default]
    Linear,
    /// OGRE's `IM_SPLINE`: Catmull-Rom by key index (key spacing ignored),
    /// squad for rotations; a curve whose first and last values are equal
    /// is closed.
    Spline,
    /// glTF `CUBICSPLINE`: Hermite with per-key in/out tangents scaled by
    /// the key spacing; rotations are normalised after.
    Cubic,
}

/// How a rotation channel interpolates linearly, and how a relative-mode
/// clip weights its rotation (OGRE's `RotationInterpolationMode`).
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_animation::{sample_quat, Clip, ClipEnd, Interpolation, RotationMode};
///
/// let keys = [(0.0, Quat::IDENTITY), (1.0, Quat::from_rotation_z(2.0))];
/// let clip = Clip::builder("turn", 1.0)
///     .rotation("head", Interpolation::Linear, RotationMode::Slerp, keys)
///     .build()?;
/// let channel = clip.tracks()[0].rotation().unwrap();
/// let at = |mode| sample_quat(channel, mode, 0.25, ClipEnd::HOLD, &mut 0);
/// // Slerp turns at a constant rate: a quarter of the time, a quarter of the angle.
/// assert!(at(RotationMode::Slerp).abs_diff_eq(Quat::from_rotation_z(0.5), 1e-5));
/// // Nlerp does not.
/// assert!(!at(RotationMode::Nlerp).abs_diff_eq(Quat::from_rotation_z(0.5), 1e-3));
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum RotationMode {
    /// Normalised lerp along the shortest path (OGRE `RIM_LINEAR`).
    #[default]
    Nlerp,
    /// Spherical lerp along the shortest path (OGRE `RIM_SPHERICAL`; glTF).
    Slerp,
}

/// What a clip's channels read after their last key, when that key comes
/// before the clip's end (docs/SEMANTICS.md §5).
///
/// A clip that does not choose gets [`AfterLastKey::default_for`] the mode
/// it is played in: `Wrap` in [`ApplyMode::Relative`] (OGRE's model),
/// `Hold` in [`ApplyMode::Absolute`] (glTF's).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{sample_vec3, AfterLastKey, Clip, ClipEnd, Interpolation};
///
/// // The last key (1 s) comes before the end (2 s).
/// let clip = Clip::builder("reach", 2.0)
///     .translation("hand", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)])
///     .build()?;
/// let channel = clip.tracks()[0].translation().unwrap();
/// let at = |rule| sample_vec3(channel, 1.5, ClipEnd::new(2.0, rule), &mut 0);
/// assert_eq!(at(AfterLastKey::Hold), Vec3::X);
/// assert_eq!(at(AfterLastKey::Wrap), Vec3::new(0.5, 0.0, 0.0)); // half way back to the first key
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AfterLastKey {
    /// The last key's value (glTF, three.js).
    Hold,
    /// OGRE 1.12's `AnimationTrack::getKeyFramesAtTime`: a linear channel
    /// interpolates from its last key towards its first key, as if the
    /// first key came again at `length + first`; step, spline and cubic
    /// channels hold the last key.
    Wrap,
}

impl AfterLastKey {
    /// The rule for a clip played in `mode` that did not choose one:
    /// `Wrap` for [`ApplyMode::Relative`], `Hold` for [`ApplyMode::Absolute`].
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{AfterLastKey, ApplyMode};
    ///
    /// assert_eq!(AfterLastKey::default_for(ApplyMode::Relative), AfterLastKey::Wrap);
    /// assert_eq!(AfterLastKey::default_for(ApplyMode::Absolute), AfterLastKey::Hold);
    /// ```
    #[must_use]
    pub fn default_for(mode: ApplyMode) -> Self {
        match mode {
            ApplyMode::Relative => Self::Wrap,
            ApplyMode::Absolute => Self::Hold,
        }
    }
}

/// One of a track's three channels.
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_animation::{ChannelKind, Clip, Interpolation, RotationMode};
///
/// let zero = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
/// let err = Clip::builder("spin", 1.0)
///     .rotation("wheel", Interpolation::Linear, RotationMode::Nlerp, [(0.0, zero)])
///     .build()
///     .unwrap_err();
/// assert_eq!(err.channel, Some(ChannelKind::Rotation));
/// assert_eq!(ChannelKind::Rotation.to_string(), "rotation");
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ChannelKind {
    /// Translation.
    Translation,
    /// Rotation.
    Rotation,
    /// Scale.
    Scale,
}

impl fmt::Display for ChannelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Translation => "translation",
            Self::Rotation => "rotation",
            Self::Scale => "scale",
        })
    }
}

/// Unvalidated keys of one channel, the input of [`Clip::new`].
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{Clip, ClipErrorKind, Interpolation, RawChannel};
///
/// let channel = RawChannel {
///     interpolation: Interpolation::Step,
///     times: vec![0.0, 1.0],
///     values: vec![Vec3::ZERO, Vec3::Y],
///     tangents: vec![(Vec3::ZERO, Vec3::ZERO); 2],
/// };
/// // Only cubic channels take tangents.
/// let err = Clip::builder("lift", 1.0).translation_channel("box", channel).build().unwrap_err();
/// assert_eq!(err.kind, ClipErrorKind::UnexpectedTangents);
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawChannel<T> {
    /// Interpolation between the keys.
    pub interpolation: Interpolation,
    /// Key times, strictly increasing, in `[0, length]`.
    pub times: Vec<f32>,
    /// One value per key.
    pub values: Vec<T>,
    /// `Cubic` only: one `(in, out)` tangent pair per key; empty otherwise.
    pub tangents: Vec<(T, T)>,
}

impl<T> RawChannel<T> {
    /// A channel from `(time, value)` keys.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Interpolation, RawChannel};
    ///
    /// let c = RawChannel::new(Interpolation::Linear, [(0.0, Vec3::ZERO), (0.5, Vec3::X)]);
    /// assert_eq!(c.times, [0.0, 0.5]);
    /// assert_eq!(c.values, [Vec3::ZERO, Vec3::X]);
    /// assert!(c.tangents.is_empty());
    /// ```
    pub fn new(interpolation: Interpolation, keys: impl IntoIterator<Item = (f32, T)>) -> Self {
        let (times, values) = keys.into_iter().unzip();
        Self {
            interpolation,
            times,
            values,
            tangents: Vec::new(),
        }
    }

    /// A `Cubic` channel from `(time, in_tangent, value, out_tangent)` keys.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Interpolation, RawChannel};
    ///
    /// // (time, in-tangent, value, out-tangent)
    /// let c = RawChannel::cubic([(0.0, Vec3::ZERO, Vec3::ZERO, Vec3::X), (1.0, Vec3::X, Vec3::ONE, Vec3::ZERO)]);
    /// assert_eq!(c.interpolation, Interpolation::Cubic);
    /// assert_eq!(c.times, [0.0, 1.0]);
    /// assert_eq!(c.values, [Vec3::ZERO, Vec3::ONE]);
    /// assert_eq!(c.tangents, [(Vec3::ZERO, Vec3::X), (Vec3::X, Vec3::ZERO)]);
    /// ```
    pub fn cubic(keys: impl IntoIterator<Item = (f32, T, T, T)>) -> Self {
        let mut c = Self {
            interpolation: Interpolation::Cubic,
            times: Vec::new(),
            values: Vec::new(),
            tangents: Vec::new(),
        };
        for (t, a, v, b) in keys {
            c.times.push(t);
            c.values.push(v);
            c.tangents.push((a, b));
        }
        c
    }
}

/// Unvalidated track: the channels that drive one target node.
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_animation::{Clip, ClipErrorKind, Interpolation, RawChannel, RawClip, RawTrack, RotationMode};
///
/// let arm = RawTrack {
///     target: "arm".into(),
///     rotation: Some(RawChannel::new(Interpolation::Linear, [(0.0, Quat::IDENTITY), (1.0, Quat::from_rotation_x(1.0))])),
///     rotation_mode: RotationMode::Slerp,
///     ..RawTrack::default()
/// };
/// let leg = RawTrack { target: "leg".into(), ..RawTrack::default() };
/// let raw = RawClip { name: "lift".into(), length: 1.0, tracks: vec![arm, leg], ..RawClip::default() };
/// // A track needs at least one channel.
/// let err = Clip::new(raw).unwrap_err();
/// assert_eq!((err.track, err.kind), (Some((1, "leg".to_string())), ClipErrorKind::NoChannels));
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawTrack {
    /// The target node's name (matched against `Name` when binding by name).
    pub target: String,
    /// Translation keys.
    pub translation: Option<RawChannel<Vec3>>,
    /// Rotation keys (need not be normalised; zero quaternions are refused).
    pub rotation: Option<RawChannel<Quat>>,
    /// How rotations interpolate linearly and are weighted.
    pub rotation_mode: RotationMode,
    /// Scale keys.
    pub scale: Option<RawChannel<Vec3>>,
}

/// Unvalidated clip, the input of [`Clip::new`] (ozz's `RawAnimation`).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{Clip, Interpolation, RawChannel, RawClip, RawTrack};
///
/// let body = RawTrack {
///     target: "body".into(),
///     translation: Some(RawChannel::new(Interpolation::Linear, [(0.0, Vec3::ZERO), (0.5, Vec3::Y)])),
///     ..RawTrack::default()
/// };
/// let markers = vec![("land".to_string(), 1.0), ("jump".to_string(), 0.0)];
/// let raw = RawClip { name: "hop".into(), length: 1.0, tracks: vec![body], markers, after_last_key: None };
/// let clip = Clip::new(raw)?;
/// assert_eq!((clip.name(), clip.length()), ("hop", 1.0));
/// assert_eq!(clip.markers()[0].name, "jump"); // sorted by time
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawClip {
    /// The clip's name, used in error messages and lookups.
    pub name: String,
    /// Length in seconds, `≥ 0`.
    pub length: f32,
    /// At most one track per target.
    pub tracks: Vec<RawTrack>,
    /// Named times in `[0, length]`, reported when playback crosses them.
    pub markers: Vec<(String, f32)>,
    /// What the channels read after their last key; `None`: the default of
    /// the mode the clip is played in ([`AfterLastKey::default_for`]).
    pub after_last_key: Option<AfterLastKey>,
}

/// What is wrong with a [`RawClip`].
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{Clip, ClipErrorKind, Interpolation};
///
/// let err = Clip::builder("late", 1.0)
///     .scale("box", Interpolation::Linear, [(0.0, Vec3::ONE), (1.5, Vec3::ONE)])
///     .build()
///     .unwrap_err();
/// assert_eq!(err.kind, ClipErrorKind::TimeOutOfRange { time: 1.5, length: 1.0 });
/// assert_eq!(err.key, Some(1));
/// ```
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ClipErrorKind {
    /// The length is negative.
    NegativeLength(f32),
    /// The length is NaN or infinite.
    NonFiniteLength,
    /// The track has no channel.
    NoChannels,
    /// The channel has no key.
    NoKeys,
    /// `values` (or `tangents` of a cubic channel) has another length than
    /// `times`.
    KeyCountMismatch {
        /// Number of times.
        times: usize,
        /// Number of values or tangent pairs.
        found: usize,
    },
    /// A non-cubic channel has tangents.
    UnexpectedTangents,
    /// A key time is NaN or infinite.
    NonFiniteTime,
    /// A key time is not greater than the one before.
    UnsortedTimes {
        /// The previous key's time.
        previous: f32,
        /// This key's time.
        time: f32,
    },
    /// Two keys have the same time.
    DuplicateTime(f32),
    /// A key time lies outside `[0, length]`.
    TimeOutOfRange {
        /// The time.
        time: f32,
        /// The clip length.
        length: f32,
    },
    /// A value or tangent has a NaN or infinite component.
    NonFiniteValue,
    /// A rotation key is a zero quaternion.
    ZeroRotation,
    /// Another track already targets this node.
    DuplicateTarget {
        /// Index of the first track with this target.
        first: usize,
    },
    /// The builder was given this channel twice.
    DuplicateChannel,
    /// A marker time is not finite or outside `[0, length]`.
    MarkerOutOfRange {
        /// The marker's name.
        name: String,
        /// Its time.
        time: f32,
    },
}

/// A clip that failed validation, with where: clip, track, channel, key.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{ChannelKind, Clip, ClipErrorKind, Interpolation};
///
/// let err = Clip::builder("twice", 1.0)
///     .translation("hand", Interpolation::Linear, [(0.0, Vec3::ZERO), (0.0, Vec3::X)])
///     .build()
///     .unwrap_err();
/// assert_eq!(err.clip, "twice");
/// assert_eq!(err.track, Some((0, "hand".to_string())));
/// assert_eq!((err.channel, err.key), (Some(ChannelKind::Translation), Some(1)));
/// assert_eq!(err.kind, ClipErrorKind::DuplicateTime(0.0));
/// assert_eq!(err.to_string(), "clip `twice`, track 0 (`hand`), translation channel, key 1: two keys at time 0");
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ClipError {
    /// The clip's name.
    pub clip: String,
    /// Index and target of the track, when the problem is in one.
    pub track: Option<(usize, String)>,
    /// The channel, when the problem is in one.
    pub channel: Option<ChannelKind>,
    /// The key index, when the problem is in one.
    pub key: Option<usize>,
    /// The problem.
    pub kind: ClipErrorKind,
}

impl fmt::Display for ClipError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "clip `{}`", self.clip)?;
        if let Some((i, target)) = &self.track {
            write!(f, ", track {i} (`{target}`)")?;
        }
        if let Some(c) = self.channel {
            write!(f, ", {c} channel")?;
        }
        if let Some(k) = self.key {
            write!(f, ", key {k}")?;
        }
        f.write_str(": ")?;
        match &self.kind {
            ClipErrorKind::NegativeLength(l) => write!(f, "length {l} is negative"),
            ClipErrorKind::NonFiniteLength => write!(f, "length is not finite"),
            ClipErrorKind::NoChannels => write!(f, "track has no channel"),
            ClipErrorKind::NoKeys => write!(f, "channel has no key"),
            ClipErrorKind::KeyCountMismatch { times, found } => {
                write!(f, "{times} key times but {found} values or tangent pairs")
            }
            ClipErrorKind::UnexpectedTangents => {
                write!(f, "tangents are only allowed on cubic channels")
            }
            ClipErrorKind::NonFiniteTime => write!(f, "time is not finite"),
            ClipErrorKind::UnsortedTimes { previous, time } => {
                write!(f, "times are not increasing ({time} after {previous})")
            }
            ClipErrorKind::DuplicateTime(t) => write!(f, "two keys at time {t}"),
            ClipErrorKind::TimeOutOfRange { time, length } => {
                write!(f, "time {time} is outside [0, {length}]")
            }
            ClipErrorKind::NonFiniteValue => write!(f, "value is not finite"),
            ClipErrorKind::ZeroRotation => write!(f, "rotation is a zero quaternion"),
            ClipErrorKind::DuplicateTarget { first } => {
                write!(f, "track {first} already targets this node")
            }
            ClipErrorKind::DuplicateChannel => write!(f, "channel given twice"),
            ClipErrorKind::MarkerOutOfRange { name, time } => {
                write!(f, "marker `{name}` at {time} is outside the clip")
            }
        }
    }
}

impl std::error::Error for ClipError {}

/// A validated channel: keys with strictly increasing times, finite values,
/// unit rotations, and precomputed spline tangents.
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_animation::{Clip, Interpolation, RotationMode};
///
/// // Rotation keys are stored normalised.
/// let clip = Clip::builder("nod", 1.0)
///     .rotation("head", Interpolation::Step, RotationMode::Nlerp, [(0.0, Quat::from_xyzw(0.0, 0.0, 0.0, 2.0))])
///     .build()?;
/// let channel = clip.tracks()[0].rotation().unwrap();
/// assert_eq!(channel.times(), [0.0]);
/// assert_eq!(channel.values(), [Quat::IDENTITY]);
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Channel<T> {
    pub(crate) interpolation: Interpolation,
    pub(crate) times: Box<[f32]>,
    pub(crate) values: Box<[T]>,
    /// `Spline`: one tangent per key (Catmull-Rom, or squad's `aᵢ`);
    /// `Cubic`: `in, out` per key, interleaved; empty otherwise.
    pub(crate) tangents: Box<[T]>,
}

impl<T: Copy> Channel<T> {
    /// The interpolation mode.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let clip = Clip::builder("blink", 1.0).scale("lid", Interpolation::Step, [(0.0, Vec3::ONE)]).build()?;
    /// assert_eq!(clip.tracks()[0].scale().unwrap().interpolation(), Interpolation::Step);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// The key times.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let keys = [(0.0, Vec3::ZERO), (0.25, Vec3::X), (1.0, Vec3::ZERO)];
    /// let clip = Clip::builder("tap", 1.0).translation("key", Interpolation::Linear, keys).build()?;
    /// assert_eq!(clip.tracks()[0].translation().unwrap().times(), [0.0, 0.25, 1.0]);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn times(&self) -> &[f32] {
        &self.times
    }

    /// The key values (rotations normalised).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let keys = [(0.0, Vec3::ONE), (1.0, Vec3::splat(2.0))];
    /// let clip = Clip::builder("grow", 1.0).scale("box", Interpolation::Linear, keys).build()?;
    /// assert_eq!(clip.tracks()[0].scale().unwrap().values(), [Vec3::ONE, Vec3::splat(2.0)]);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn values(&self) -> &[T] {
        &self.values
    }

    /// `Cubic` channels: each key's `(in, out)` tangents (a rotation key's
    /// tangents scaled with it to unit length); none for the other
    /// interpolations.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation, RawChannel};
    ///
    /// let keys = [(0.0, Vec3::ZERO, Vec3::ZERO, Vec3::X), (1.0, Vec3::Y, Vec3::ONE, Vec3::ZERO)];
    /// let clip = Clip::builder("arc", 1.0)
    ///     .translation_channel("ball", RawChannel::cubic(keys))
    ///     .scale("ball", Interpolation::Linear, [(0.0, Vec3::ONE)])
    ///     .build()?;
    /// let track = &clip.tracks()[0];
    /// let tangents: Vec<_> = track.translation().unwrap().cubic_tangents().collect();
    /// assert_eq!(tangents, [(Vec3::ZERO, Vec3::X), (Vec3::Y, Vec3::ZERO)]);
    /// assert_eq!(track.scale().unwrap().cubic_tangents().len(), 0); // not cubic
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    pub fn cubic_tangents(&self) -> impl ExactSizeIterator<Item = (T, T)> + '_ {
        let tangents: &[T] = match self.interpolation {
            Interpolation::Cubic => &self.tangents,
            _ => &[],
        };
        tangents.chunks_exact(2).map(|p| (p[0], p[1]))
    }

    /// Number of keys.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let keys = [(0.0, Vec3::ZERO), (0.5, Vec3::X), (1.0, Vec3::ZERO)];
    /// let clip = Clip::builder("tap", 1.0).translation("key", Interpolation::Linear, keys).build()?;
    /// assert_eq!(clip.tracks()[0].translation().unwrap().len(), 3);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether there is no key (never true for a built clip).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let clip = Clip::builder("still", 1.0).translation("key", Interpolation::Step, [(0.0, Vec3::ZERO)]).build()?;
    /// assert!(!clip.tracks()[0].translation().unwrap().is_empty());
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
}

/// A validated track.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{Clip, Interpolation};
///
/// let clip = Clip::builder("pulse", 1.0)
///     .translation("heart", Interpolation::Linear, [(0.0, Vec3::ZERO)])
///     .scale("heart", Interpolation::Linear, [(0.0, Vec3::ONE), (0.5, Vec3::splat(1.2))])
///     .build()?;
/// // Both channels of one target make one track.
/// let [track] = clip.tracks() else { panic!("one track") };
/// assert_eq!(track.target(), "heart");
/// assert!(track.translation().is_some() && track.rotation().is_none() && track.scale().is_some());
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    pub(crate) target: String,
    pub(crate) translation: Option<Channel<Vec3>>,
    pub(crate) rotation: Option<Channel<Quat>>,
    pub(crate) rotation_mode: RotationMode,
    pub(crate) scale: Option<Channel<Vec3>>,
}

impl Track {
    /// The target node's name.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let clip = Clip::builder("wave", 1.0).translation("hand", Interpolation::Step, [(0.0, Vec3::Y)]).build()?;
    /// assert_eq!(clip.tracks()[0].target(), "hand");
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn target(&self) -> &str {
        &self.target
    }

    /// The translation channel.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let clip = Clip::builder("wave", 1.0).translation("hand", Interpolation::Step, [(0.5, Vec3::Y)]).build()?;
    /// let channel = clip.tracks()[0].translation().unwrap();
    /// assert_eq!((channel.times(), channel.values()), (&[0.5][..], &[Vec3::Y][..]));
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn translation(&self) -> Option<&Channel<Vec3>> {
        self.translation.as_ref()
    }

    /// The rotation channel.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_animation::{Clip, Interpolation, RotationMode};
    ///
    /// let turn = Quat::from_rotation_y(1.0);
    /// let clip = Clip::builder("look", 1.0)
    ///     .rotation("head", Interpolation::Linear, RotationMode::Nlerp, [(0.0, Quat::IDENTITY), (1.0, turn)])
    ///     .scale("hand", Interpolation::Step, [(0.0, Vec3::ONE)])
    ///     .build()?;
    /// assert_eq!(clip.tracks()[0].rotation().unwrap().values(), [Quat::IDENTITY, turn]);
    /// assert!(clip.tracks()[1].rotation().is_none());
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn rotation(&self) -> Option<&Channel<Quat>> {
        self.rotation.as_ref()
    }

    /// How rotations interpolate linearly and are weighted.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Quat;
    /// use hecs_scene_animation::{Clip, Interpolation, RotationMode};
    ///
    /// let clip = Clip::builder("look", 1.0)
    ///     .rotation("head", Interpolation::Linear, RotationMode::Slerp, [(0.0, Quat::IDENTITY)])
    ///     .build()?;
    /// assert_eq!(clip.tracks()[0].rotation_mode(), RotationMode::Slerp);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn rotation_mode(&self) -> RotationMode {
        self.rotation_mode
    }

    /// The scale channel.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let clip = Clip::builder("grow", 1.0).scale("box", Interpolation::Step, [(0.0, Vec3::splat(2.0))]).build()?;
    /// assert_eq!(clip.tracks()[0].scale().unwrap().values(), [Vec3::splat(2.0)]);
    /// assert!(clip.tracks()[0].translation().is_none());
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn scale(&self) -> Option<&Channel<Vec3>> {
        self.scale.as_ref()
    }
}

/// A named time on a clip.
///
/// # Examples
///
/// ```
/// use hecs_scene_animation::{Clip, Marker};
///
/// let clip = Clip::builder("walk", 2.0).marker("step", 1.0).build()?;
/// assert_eq!(clip.markers(), [Marker { name: "step".into(), time: 1.0 }]);
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// Its name.
    pub name: String,
    /// Its time in `[0, length]`.
    pub time: f32,
}

/// A validated keyframe clip: a name, a length and tracks, each driving one
/// node. Built once with [`Clip::new`] or [`ClipBuilder`]; sampling a built
/// clip cannot fail.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{sample_track, ApplyMode, Clip, Interpolation};
///
/// let clip = Clip::builder("bob", 2.0)
///     .translation("hips", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::Y), (2.0, Vec3::ZERO)])
///     .build()?;
/// let track = &clip.tracks()[clip.track_index("hips").unwrap()];
/// let sample = sample_track(track, 1.5, clip.end(ApplyMode::Absolute), &mut [0; 3]);
/// assert_eq!(sample.translation, Some(Vec3::new(0.0, 0.5, 0.0)));
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    pub(crate) name: String,
    pub(crate) length: f32,
    pub(crate) tracks: Vec<Track>,
    pub(crate) markers: Vec<Marker>,
    pub(crate) after_last_key: Option<AfterLastKey>,
    /// The key times, when every channel of every track has exactly these
    /// (scene files, and clips like the `animated` workload's): the sampler
    /// then finds the segment once per clip instead of once per channel.
    pub(crate) shared_times: Option<Box<[f32]>>,
}

impl Clip {
    /// Validates `raw` and builds the clip: rotations are normalised,
    /// spline tangents precomputed, markers sorted by time.
    ///
    /// # Errors
    ///
    /// A [`ClipError`] naming clip, track, channel and key for: a negative
    /// or non-finite length; a track without channels or a channel without
    /// keys; unsorted or duplicate times; times outside `[0, length]`;
    /// non-finite values; zero quaternions; value or tangent counts that do
    /// not match the times; two tracks for one target; markers outside the
    /// clip.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, ClipErrorKind, Interpolation, RawClip};
    ///
    /// let raw = Clip::builder("hop", 1.0).translation("body", Interpolation::Linear, [(0.0, Vec3::ZERO)]).into_raw();
    /// let clip = Clip::new(raw)?;
    /// assert_eq!(clip.tracks()[0].target(), "body");
    ///
    /// let err = Clip::new(RawClip { name: "back".into(), length: -1.0, ..RawClip::default() }).unwrap_err();
    /// assert_eq!(err.kind, ClipErrorKind::NegativeLength(-1.0));
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    pub fn new(raw: RawClip) -> Result<Self, ClipError> {
        let err = |track: Option<(usize, String)>,
                   channel: Option<ChannelKind>,
                   key: Option<usize>,
                   kind: ClipErrorKind| ClipError {
            clip: raw.name.clone(),
            track,
            channel,
            key,
            kind,
        };
        let length = raw.length;
        if !length.is_finite() {
            return Err(err(None, None, None, ClipErrorKind::NonFiniteLength));
        }
        if length < 0.0 {
            return Err(err(None, None, None, ClipErrorKind::NegativeLength(length)));
        }
        let mut markers = Vec::with_capacity(raw.markers.len());
        for (name, time) in &raw.markers {
            if !(time.is_finite() && (0.0..=length).contains(time)) {
                return Err(err(
                    None,
                    None,
                    None,
                    ClipErrorKind::MarkerOutOfRange {
                        name: name.clone(),
                        time: *time,
                    },
                ));
            }
            markers.push(Marker {
                name: name.clone(),
                time: *time,
            });
        }
        markers.sort_by(|a, b| a.time.total_cmp(&b.time));

        let mut tracks = Vec::with_capacity(raw.tracks.len());
        for (i, t) in raw.tracks.iter().enumerate() {
            let here = || Some((i, t.target.clone()));
            if let Some(first) = raw.tracks[..i].iter().position(|o| o.target == t.target) {
                return Err(err(
                    here(),
                    None,
                    None,
                    ClipErrorKind::DuplicateTarget { first },
                ));
            }
            if t.translation.is_none() && t.rotation.is_none() && t.scale.is_none() {
                return Err(err(here(), None, None, ClipErrorKind::NoChannels));
            }
            let vec_channel = |c: &RawChannel<Vec3>, kind: ChannelKind| {
                check_channel(c, length, |v| v.is_finite(), |_| true)
                    .map(|()| build_vec3(c))
                    .map_err(|(key, e)| err(here(), Some(kind), key, e))
            };
            let translation = t
                .translation
                .as_ref()
                .map(|c| vec_channel(c, ChannelKind::Translation))
                .transpose()?;
            let scale = t
                .scale
                .as_ref()
                .map(|c| vec_channel(c, ChannelKind::Scale))
                .transpose()?;
            let rotation = t
                .rotation
                .as_ref()
                .map(|c| {
                    check_channel(c, length, |q| q.is_finite(), |q| unit(*q).is_some())
                        .and_then(|()| build_quat(c))
                        .map_err(|(key, e)| err(here(), Some(ChannelKind::Rotation), key, e))
                })
                .transpose()?;
            tracks.push(Track {
                target: t.target.clone(),
                translation,
                rotation,
                rotation_mode: t.rotation_mode,
                scale,
            });
        }
        let shared_times = shared_times(&tracks);
        Ok(Self {
            name: raw.name,
            length,
            tracks,
            markers,
            after_last_key: raw.after_last_key,
            shared_times,
        })
    }

    /// The key times every channel shares, if they all have the same ones.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let keys = [(0.0, Vec3::ZERO), (1.0, Vec3::X)];
    /// let same = Clip::builder("a", 1.0)
    ///     .translation("hand", Interpolation::Linear, keys)
    ///     .scale("foot", Interpolation::Linear, keys)
    ///     .build()?;
    /// assert_eq!(same.shared_times(), Some(&[0.0, 1.0][..]));
    /// let other = Clip::builder("b", 1.0)
    ///     .translation("hand", Interpolation::Linear, keys)
    ///     .scale("foot", Interpolation::Linear, [(0.5, Vec3::ONE)])
    ///     .build()?;
    /// assert_eq!(other.shared_times(), None);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn shared_times(&self) -> Option<&[f32]> {
        self.shared_times.as_deref()
    }

    /// A builder for a clip of `length` seconds.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::Clip;
    ///
    /// let clip = Clip::builder("idle", 3.0).marker("breathe", 1.5).build()?;
    /// assert_eq!((clip.name(), clip.length()), ("idle", 3.0));
    /// assert_eq!(clip.markers()[0].time, 1.5);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn builder(name: impl Into<String>, length: f32) -> ClipBuilder {
        ClipBuilder::new(name, length)
    }

    /// The name.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::Clip;
    ///
    /// let clip = Clip::builder("idle", 1.0).build()?;
    /// assert_eq!(clip.name(), "idle");
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The same clip under another name.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::Clip;
    ///
    /// let walk = Clip::builder("walk", 2.0).marker("step", 1.0).build()?;
    /// let run = walk.clone().renamed("run");
    /// assert_eq!(run.name(), "run");
    /// assert_eq!((run.length(), run.markers()), (walk.length(), walk.markers()));
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn renamed(self, name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            ..self
        }
    }

    /// The length in seconds.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::Clip;
    ///
    /// let clip = Clip::builder("walk", 2.5).build()?;
    /// assert_eq!(clip.length(), 2.5);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn length(&self) -> f32 {
        self.length
    }

    /// The tracks.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let clip = Clip::builder("clap", 1.0)
    ///     .translation("left", Interpolation::Linear, [(0.0, Vec3::X)])
    ///     .translation("right", Interpolation::Linear, [(0.0, Vec3::NEG_X)])
    ///     .build()?;
    /// let targets: Vec<_> = clip.tracks().iter().map(|t| t.target()).collect();
    /// assert_eq!(targets, ["left", "right"]);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// The index of the track that targets `name`.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let clip = Clip::builder("clap", 1.0)
    ///     .translation("left", Interpolation::Linear, [(0.0, Vec3::X)])
    ///     .translation("right", Interpolation::Linear, [(0.0, Vec3::NEG_X)])
    ///     .build()?;
    /// assert_eq!(clip.track_index("right"), Some(1));
    /// assert_eq!(clip.track_index("head"), None);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn track_index(&self, name: &str) -> Option<usize> {
        self.tracks.iter().position(|t| t.target == name)
    }

    /// The markers, sorted by time.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::Clip;
    ///
    /// let clip = Clip::builder("walk", 2.0).marker("right", 1.5).marker("left", 0.5).build()?;
    /// let names: Vec<_> = clip.markers().iter().map(|m| m.name.as_str()).collect();
    /// assert_eq!(names, ["left", "right"]);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn markers(&self) -> &[Marker] {
        &self.markers
    }

    /// The after-last-key rule the clip chose (`None`: the default of the
    /// mode it is played in).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{AfterLastKey, Clip};
    ///
    /// assert_eq!(Clip::builder("a", 1.0).build()?.after_last_key(), None);
    /// let held = Clip::builder("b", 1.0).after_last_key(AfterLastKey::Hold).build()?;
    /// assert_eq!(held.after_last_key(), Some(AfterLastKey::Hold));
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn after_last_key(&self) -> Option<AfterLastKey> {
        self.after_last_key
    }

    /// The clip's end as sampling sees it when played in `mode`: its length
    /// and its after-last-key rule (the clip's own, else
    /// [`AfterLastKey::default_for`] `mode`).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{sample_track, ApplyMode, Clip, Interpolation};
    ///
    /// // OGRE's worked case: the last key (1 s) comes before the end (2 s).
    /// let clip = Clip::builder("step_out", 2.0)
    ///     .translation("hips", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::new(2.0, 0.0, 0.0))])
    ///     .build()?;
    /// let track = &clip.tracks()[0];
    /// // Relative clips wrap: half way from the last key back to the first.
    /// let wrap = sample_track(track, 1.5, clip.end(ApplyMode::Relative), &mut [0; 3]);
    /// assert_eq!(wrap.translation, Some(Vec3::new(1.0, 0.0, 0.0)));
    /// // Absolute clips hold the last key.
    /// let hold = sample_track(track, 1.5, clip.end(ApplyMode::Absolute), &mut [0; 3]);
    /// assert_eq!(hold.translation, Some(Vec3::new(2.0, 0.0, 0.0)));
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn end(&self, mode: ApplyMode) -> ClipEnd {
        let rule = self
            .after_last_key
            .unwrap_or(AfterLastKey::default_for(mode));
        ClipEnd::new(self.length, rule)
    }
}

/// The key times of the first channel, if every channel of every track has
/// the same times, bit for bit.
fn shared_times(tracks: &[Track]) -> Option<Box<[f32]>> {
    let mut times = tracks.iter().flat_map(|t| {
        [
            t.translation.as_ref().map(|c| &c.times),
            t.rotation.as_ref().map(|c| &c.times),
            t.scale.as_ref().map(|c| &c.times),
        ]
        .into_iter()
        .flatten()
    });
    let first = times.next()?;
    let same = |a: &[f32], b: &[f32]| {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    };
    times.all(|t| same(first, t)).then(|| first.clone())
}

/// Checks one raw channel; the error carries the key index.
fn check_channel<T: Copy>(
    c: &RawChannel<T>,
    length: f32,
    finite: impl Fn(&T) -> bool,
    nonzero: impl Fn(&T) -> bool,
) -> Result<(), (Option<usize>, ClipErrorKind)> {
    let n = c.times.len();
    if n == 0 {
        return Err((None, ClipErrorKind::NoKeys));
    }
    if c.values.len() != n {
        return Err((
            None,
            ClipErrorKind::KeyCountMismatch {
                times: n,
                found: c.values.len(),
            },
        ));
    }
    match c.interpolation {
        Interpolation::Cubic if c.tangents.len() != n => {
            return Err((
                None,
                ClipErrorKind::KeyCountMismatch {
                    times: n,
                    found: c.tangents.len(),
                },
            ));
        }
        Interpolation::Cubic => {}
        _ if !c.tangents.is_empty() => return Err((None, ClipErrorKind::UnexpectedTangents)),
        _ => {}
    }
    for (k, (&time, value)) in c.times.iter().zip(&c.values).enumerate() {
        if !time.is_finite() {
            return Err((Some(k), ClipErrorKind::NonFiniteTime));
        }
        if !(0.0..=length).contains(&time) {
            return Err((Some(k), ClipErrorKind::TimeOutOfRange { time, length }));
        }
        if k > 0 {
            let previous = c.times[k - 1];
            if time == previous {
                return Err((Some(k), ClipErrorKind::DuplicateTime(time)));
            }
            if time < previous {
                return Err((Some(k), ClipErrorKind::UnsortedTimes { previous, time }));
            }
        }
        if !finite(value) {
            return Err((Some(k), ClipErrorKind::NonFiniteValue));
        }
        if !nonzero(value) {
            return Err((Some(k), ClipErrorKind::ZeroRotation));
        }
        if let Some((a, b)) = c.tangents.get(k)
            && (!finite(a) || !finite(b))
        {
            return Err((Some(k), ClipErrorKind::NonFiniteValue));
        }
    }
    Ok(())
}

fn cubic_tangents<T: Copy>(c: &RawChannel<T>) -> Box<[T]> {
    c.tangents.iter().flat_map(|&(a, b)| [a, b]).collect()
}

fn build_vec3(c: &RawChannel<Vec3>) -> Channel<Vec3> {
    let tangents = match c.interpolation {
        Interpolation::Spline => catmull_rom_tangents(&c.values).into(),
        Interpolation::Cubic => cubic_tangents(c),
        _ => Box::default(),
    };
    Channel {
        interpolation: c.interpolation,
        times: c.times.clone().into(),
        values: c.values.clone().into(),
        tangents,
    }
}

/// `q` normalised ([`normalised`](hecs_scene_graph::normalised): a key
/// already unit to rounding is kept bit for bit, so normalising is
/// idempotent), or `None` for a zero or non-finite quaternion.
pub(crate) fn unit(q: Quat) -> Option<Quat> {
    hecs_scene_graph::normalised(q.to_array()).map(Quat::from_array)
}

/// A checked rotation channel, built: keys normalised, tangents made. A
/// cubic key's tangents are scaled with it to unit length, which can
/// overflow: that is refused at the key.
fn build_quat(c: &RawChannel<Quat>) -> Result<Channel<Quat>, (Option<usize>, ClipErrorKind)> {
    let values: Vec<Quat> = c
        .values
        .iter()
        .map(|&q| unit(q).unwrap_or(Quat::IDENTITY))
        .collect();
    let tangents = match c.interpolation {
        Interpolation::Spline => squad_tangents(&values).into(),
        // A key is scaled to unit length; its tangents get the same factor,
        // so the Hermite curve keeps its shape (only its scale changes).
        Interpolation::Cubic => {
            let mut tangents = Vec::with_capacity(2 * values.len());
            for (k, ((raw, unit), &(a, b))) in
                c.values.iter().zip(&values).zip(&c.tangents).enumerate()
            {
                let f = if raw == unit {
                    1.0
                } else {
                    (f64::from(unit.length()) / f64::from(raw.length())) as f32
                };
                let (a, b) = (a * f, b * f);
                if !(a.is_finite() && b.is_finite()) {
                    return Err((Some(k), ClipErrorKind::NonFiniteValue));
                }
                tangents.extend([a, b]);
            }
            tangents.into()
        }
        _ => Box::default(),
    };
    Ok(Channel {
        interpolation: c.interpolation,
        times: c.times.clone().into(),
        values: values.into(),
        tangents,
    })
}

/// OGRE's `SimpleSpline::recalcTangents`: `Tᵢ = ½(pᵢ₊₁ − pᵢ₋₁)`, ends
/// `T₀ = ½(p₁ − p₀)`, `T_N = ½(p_N − p_{N−1})`; closed (`p_N == p₀`):
/// `T₀ = T_N = ½(p₁ − p_{N−1})`.
fn catmull_rom_tangents(p: &[Vec3]) -> Vec<Vec3> {
    let n = p.len();
    if n < 2 {
        return vec![Vec3::ZERO; n];
    }
    let closed = p[0] == p[n - 1];
    let mut t: Vec<Vec3> = (0..n)
        .map(|i| {
            if i == 0 {
                if closed {
                    0.5 * (p[1] - p[n - 2])
                } else {
                    0.5 * (p[1] - p[0])
                }
            } else if i == n - 1 {
                0.5 * (p[i] - p[i - 1])
            } else {
                0.5 * (p[i + 1] - p[i - 1])
            }
        })
        .collect();
    if closed {
        t[n - 1] = t[0];
    }
    t
}

impl Clip {
    /// The clip as a [`RawClip`] that [`Clip::new`] builds back into an
    /// equal clip: values as stored (rotations unit), `Cubic` tangents as
    /// pairs, `Spline` tangents left to be recomputed, markers by time.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let keys = [(0.0, Vec3::ZERO), (1.0, Vec3::Y), (2.0, Vec3::ZERO)];
    /// let clip = Clip::builder("bob", 2.0).translation("hips", Interpolation::Spline, keys).marker("top", 1.0).build()?;
    /// let raw = clip.to_raw();
    /// assert_eq!(raw.tracks[0].translation.as_ref().unwrap().times, [0.0, 1.0, 2.0]);
    /// assert_eq!(Clip::new(raw)?, clip);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn to_raw(&self) -> RawClip {
        RawClip {
            name: self.name.clone(),
            length: self.length,
            tracks: self.tracks.iter().map(Track::to_raw).collect(),
            markers: self
                .markers
                .iter()
                .map(|m| (m.name.clone(), m.time))
                .collect(),
            after_last_key: self.after_last_key,
        }
    }
}

impl Track {
    fn to_raw(&self) -> RawTrack {
        RawTrack {
            target: self.target.clone(),
            translation: self.translation.as_ref().map(Channel::to_raw),
            rotation: self.rotation.as_ref().map(Channel::to_raw),
            rotation_mode: self.rotation_mode,
            scale: self.scale.as_ref().map(Channel::to_raw),
        }
    }
}

impl<T: Copy> Channel<T> {
    fn to_raw(&self) -> RawChannel<T> {
        let tangents = match self.interpolation {
            Interpolation::Cubic => self
                .tangents
                .chunks_exact(2)
                .map(|p| (p[0], p[1]))
                .collect(),
            _ => Vec::new(),
        };
        RawChannel {
            interpolation: self.interpolation,
            times: self.times.to_vec(),
            values: self.values.to_vec(),
            tangents,
        }
    }
}

/// Builds a [`Clip`] channel by channel.
///
/// # Examples
///
/// ```
/// use glam::{Quat, Vec3};
/// use hecs_scene_animation::{Clip, Interpolation, RotationMode};
///
/// let clip = Clip::builder("wave", 1.0)
///     .translation("hand", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::Y)])
///     .rotation("hand", Interpolation::Linear, RotationMode::Slerp,
///         [(0.0, Quat::IDENTITY), (1.0, Quat::from_rotation_z(1.0))])
///     .marker("peak", 0.5)
///     .build()?;
/// assert_eq!(clip.tracks().len(), 1);
///
/// // Every problem is found at build time, with its place.
/// let err = Clip::builder("bad", 1.0)
///     .scale("hand", Interpolation::Linear, [(0.5, Vec3::ONE), (0.25, Vec3::ONE)])
///     .build()
///     .unwrap_err();
/// assert_eq!(err.to_string(), "clip `bad`, track 0 (`hand`), scale channel, key 1: times are not increasing (0.25 after 0.5)");
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[derive(Clone, Debug)]
pub struct ClipBuilder {
    raw: RawClip,
    duplicate: Option<(usize, ChannelKind)>,
}

impl ClipBuilder {
    /// A builder for a clip of `length` seconds.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::ClipBuilder;
    ///
    /// let clip = ClipBuilder::new("idle", 3.0).build()?;
    /// assert_eq!((clip.name(), clip.length()), ("idle", 3.0));
    /// assert!(clip.tracks().is_empty());
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn new(name: impl Into<String>, length: f32) -> Self {
        Self {
            raw: RawClip {
                name: name.into(),
                length,
                ..RawClip::default()
            },
            duplicate: None,
        }
    }

    fn track(&mut self, target: &str) -> (usize, &mut RawTrack) {
        let i = match self.raw.tracks.iter().position(|t| t.target == target) {
            Some(i) => i,
            None => {
                self.raw.tracks.push(RawTrack {
                    target: target.to_owned(),
                    ..RawTrack::default()
                });
                self.raw.tracks.len() - 1
            }
        };
        (i, &mut self.raw.tracks[i])
    }

    fn set<T>(
        mut self,
        target: &str,
        kind: ChannelKind,
        pick: impl FnOnce(&mut RawTrack) -> &mut Option<RawChannel<T>>,
        channel: RawChannel<T>,
    ) -> Self {
        let (i, track) = self.track(target);
        let slot = pick(track);
        let twice = slot.is_some();
        *slot = Some(channel);
        if twice && self.duplicate.is_none() {
            self.duplicate = Some((i, kind));
        }
        self
    }

    /// Sets the translation keys of `target`.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{sample_track, ClipEnd, Clip, Interpolation};
    ///
    /// let clip = Clip::builder("slide", 1.0)
    ///     .translation("box", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::new(0.0, 0.0, 4.0))])
    ///     .build()?;
    /// let sample = sample_track(&clip.tracks()[0], 0.25, ClipEnd::HOLD, &mut [0; 3]);
    /// assert_eq!(sample.translation, Some(Vec3::new(0.0, 0.0, 1.0)));
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn translation(
        self,
        target: &str,
        interpolation: Interpolation,
        keys: impl IntoIterator<Item = (f32, Vec3)>,
    ) -> Self {
        self.translation_channel(target, RawChannel::new(interpolation, keys))
    }

    /// Sets the translation channel of `target`.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{sample_vec3, Clip, ClipEnd, RawChannel};
    ///
    /// // Cubic keys with flat tangents: the motion eases in.
    /// let keys = [(0.0, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO), (1.0, Vec3::ZERO, Vec3::X, Vec3::ZERO)];
    /// let clip = Clip::builder("ease", 1.0).translation_channel("box", RawChannel::cubic(keys)).build()?;
    /// let at = sample_vec3(clip.tracks()[0].translation().unwrap(), 0.25, ClipEnd::HOLD, &mut 0);
    /// assert!(at.abs_diff_eq(Vec3::new(0.15625, 0.0, 0.0), 1e-5)); // linear would be 0.25
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn translation_channel(self, target: &str, channel: RawChannel<Vec3>) -> Self {
        self.set(
            target,
            ChannelKind::Translation,
            |t| &mut t.translation,
            channel,
        )
    }

    /// Sets the rotation keys of `target` and its rotation mode.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Quat;
    /// use hecs_scene_animation::{sample_track, Clip, ClipEnd, Interpolation, RotationMode};
    ///
    /// let clip = Clip::builder("turn", 1.0)
    ///     .rotation("head", Interpolation::Linear, RotationMode::Slerp, [(0.0, Quat::IDENTITY), (1.0, Quat::from_rotation_y(1.0))])
    ///     .build()?;
    /// assert_eq!(clip.tracks()[0].rotation_mode(), RotationMode::Slerp);
    /// let sample = sample_track(&clip.tracks()[0], 0.5, ClipEnd::HOLD, &mut [0; 3]);
    /// assert!(sample.rotation.unwrap().abs_diff_eq(Quat::from_rotation_y(0.5), 1e-5));
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn rotation(
        self,
        target: &str,
        interpolation: Interpolation,
        mode: RotationMode,
        keys: impl IntoIterator<Item = (f32, Quat)>,
    ) -> Self {
        self.rotation_channel(target, mode, RawChannel::new(interpolation, keys))
    }

    /// Sets the rotation channel of `target` and its rotation mode.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Quat;
    /// use hecs_scene_animation::{Clip, Interpolation, RawChannel, RotationMode};
    ///
    /// let keys = [(0.0, Quat::IDENTITY), (1.0, Quat::from_rotation_x(1.0))];
    /// let clip = Clip::builder("nod", 1.0)
    ///     .rotation_channel("head", RotationMode::Slerp, RawChannel::new(Interpolation::Step, keys))
    ///     .build()?;
    /// let track = &clip.tracks()[0];
    /// assert_eq!((track.rotation_mode(), track.rotation().unwrap().len()), (RotationMode::Slerp, 2));
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn rotation_channel(
        mut self,
        target: &str,
        mode: RotationMode,
        channel: RawChannel<Quat>,
    ) -> Self {
        self.track(target).1.rotation_mode = mode;
        self.set(target, ChannelKind::Rotation, |t| &mut t.rotation, channel)
    }

    /// Sets the scale keys of `target`.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{sample_track, Clip, ClipEnd, Interpolation};
    ///
    /// let clip = Clip::builder("grow", 1.0)
    ///     .scale("box", Interpolation::Linear, [(0.0, Vec3::ONE), (1.0, Vec3::splat(3.0))])
    ///     .build()?;
    /// let sample = sample_track(&clip.tracks()[0], 0.5, ClipEnd::HOLD, &mut [0; 3]);
    /// assert_eq!(sample.scale, Some(Vec3::splat(2.0)));
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn scale(
        self,
        target: &str,
        interpolation: Interpolation,
        keys: impl IntoIterator<Item = (f32, Vec3)>,
    ) -> Self {
        self.scale_channel(target, RawChannel::new(interpolation, keys))
    }

    /// Sets the scale channel of `target`.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation, RawChannel};
    ///
    /// let channel = RawChannel::new(Interpolation::Step, [(0.0, Vec3::ONE), (0.5, Vec3::splat(2.0))]);
    /// let clip = Clip::builder("pop", 1.0).scale_channel("box", channel).build()?;
    /// assert_eq!(clip.tracks()[0].scale().unwrap().interpolation(), Interpolation::Step);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn scale_channel(self, target: &str, channel: RawChannel<Vec3>) -> Self {
        self.set(target, ChannelKind::Scale, |t| &mut t.scale, channel)
    }

    /// Adds a marker.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{Clip, ClipErrorKind};
    ///
    /// let clip = Clip::builder("walk", 2.0).marker("step", 1.0).build()?;
    /// assert_eq!(clip.markers()[0].name, "step");
    /// // Markers must lie on the clip.
    /// let err = Clip::builder("walk", 2.0).marker("late", 3.0).build().unwrap_err();
    /// assert_eq!(err.kind, ClipErrorKind::MarkerOutOfRange { name: "late".into(), time: 3.0 });
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn marker(mut self, name: impl Into<String>, time: f32) -> Self {
        self.raw.markers.push((name.into(), time));
        self
    }

    /// Chooses what the channels read after their last key (without it,
    /// the default of the mode the clip is played in:
    /// [`AfterLastKey::default_for`]).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{sample_track, AfterLastKey, ApplyMode, Clip, Interpolation};
    ///
    /// let clip = Clip::builder("reach", 2.0)
    ///     .translation("hand", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)])
    ///     .after_last_key(AfterLastKey::Hold)
    ///     .build()?;
    /// // Relative clips wrap by default; this one holds its last key.
    /// let sample = sample_track(&clip.tracks()[0], 1.5, clip.end(ApplyMode::Relative), &mut [0; 3]);
    /// assert_eq!(sample.translation, Some(Vec3::X));
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn after_last_key(mut self, rule: AfterLastKey) -> Self {
        self.raw.after_last_key = Some(rule);
        self
    }

    /// The raw clip built so far.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, Interpolation};
    ///
    /// let raw = Clip::builder("hop", 1.0).translation("body", Interpolation::Linear, [(0.0, Vec3::Y)]).into_raw();
    /// assert_eq!((raw.name.as_str(), raw.length), ("hop", 1.0));
    /// assert_eq!(raw.tracks[0].target, "body");
    /// assert_eq!(raw.tracks[0].translation.as_ref().unwrap().values, [Vec3::Y]);
    /// ```
    #[must_use]
    pub fn into_raw(self) -> RawClip {
        self.raw
    }

    /// Validates and builds the clip.
    ///
    /// # Errors
    ///
    /// As [`Clip::new`], plus [`ClipErrorKind::DuplicateChannel`] when one
    /// channel of one target was set twice.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{Clip, ClipErrorKind, Interpolation};
    ///
    /// let clip = Clip::builder("hop", 1.0).translation("body", Interpolation::Linear, [(0.0, Vec3::Y)]).build()?;
    /// assert_eq!(clip.tracks().len(), 1);
    /// let err = Clip::builder("hop", 1.0)
    ///     .translation("body", Interpolation::Linear, [(0.0, Vec3::Y)])
    ///     .translation("body", Interpolation::Linear, [(0.0, Vec3::X)])
    ///     .build()
    ///     .unwrap_err();
    /// assert_eq!(err.kind, ClipErrorKind::DuplicateChannel);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    pub fn build(self) -> Result<Clip, ClipError> {
        if let Some((i, kind)) = self.duplicate {
            return Err(ClipError {
                clip: self.raw.name.clone(),
                track: Some((i, self.raw.tracks[i].target.clone())),
                channel: Some(kind),
                key: None,
                kind: ClipErrorKind::DuplicateChannel,
            });
        }
        Clip::new(self.raw)
    }
}
