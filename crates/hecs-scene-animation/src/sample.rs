use crate::clip::{AfterLastKey, Channel, Interpolation, RotationMode, Track};
use crate::quat::{nlerp, slerp, squad};
use glam::{Quat, Vec3, Vec4};

/// A clip's end as a key lookup sees it: the clip's length and its
/// [`AfterLastKey`] rule, which say what a channel reads after its last key
/// (docs/SEMANTICS.md §5). Made by [`Clip::end`](crate::Clip::end) for the
/// mode a clip is played in.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{AfterLastKey, ApplyMode, Clip, Interpolation};
///
/// let clip = Clip::builder("reach", 2.0)
///     .translation("hand", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)])
///     .build()?;
/// let end = clip.end(ApplyMode::Relative);
/// assert_eq!((end.length(), end.rule()), (2.0, AfterLastKey::Wrap));
/// assert_eq!(clip.end(ApplyMode::Absolute).rule(), AfterLastKey::Hold);
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipEnd {
    length: f32,
    rule: AfterLastKey,
}

impl ClipEnd {
    /// Every channel holds its last key (what a track sampled without its
    /// clip reads: glTF's and three.js's rule).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{sample_vec3, AfterLastKey, Clip, ClipEnd, Interpolation};
    ///
    /// let clip = Clip::builder("reach", 2.0)
    ///     .translation("hand", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)])
    ///     .build()?;
    /// let channel = clip.tracks()[0].translation().unwrap();
    /// assert_eq!(sample_vec3(channel, 1.5, ClipEnd::HOLD, &mut 0), Vec3::X);
    /// assert_eq!(ClipEnd::HOLD.rule(), AfterLastKey::Hold);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    pub const HOLD: Self = Self {
        length: 0.0,
        rule: AfterLastKey::Hold,
    };

    /// The end of a clip of `length` seconds under `rule`. An end before
    /// a channel's last key (a `length` shorter than its keys span, or
    /// NaN) holds that key: there is no segment back to the first one.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{sample_vec3, AfterLastKey, Clip, ClipEnd, Interpolation};
    ///
    /// let clip = Clip::builder("reach", 2.0)
    ///     .translation("hand", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)])
    ///     .build()?;
    /// let end = ClipEnd::new(2.0, AfterLastKey::Wrap);
    /// let at = sample_vec3(clip.tracks()[0].translation().unwrap(), 1.5, end, &mut 0);
    /// assert_eq!(at, Vec3::new(0.5, 0.0, 0.0)); // half way back to the first key
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn new(length: f32, rule: AfterLastKey) -> Self {
        Self { length, rule }
    }

    /// The clip's length.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{AfterLastKey, ApplyMode, Clip, ClipEnd};
    ///
    /// assert_eq!(ClipEnd::new(2.0, AfterLastKey::Hold).length(), 2.0);
    /// let clip = Clip::builder("walk", 1.5).build()?;
    /// assert_eq!(clip.end(ApplyMode::Relative).length(), 1.5);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn length(&self) -> f32 {
        self.length
    }

    /// The after-last-key rule.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{AfterLastKey, ApplyMode, Clip, ClipEnd};
    ///
    /// assert_eq!(ClipEnd::new(2.0, AfterLastKey::Wrap).rule(), AfterLastKey::Wrap);
    /// // A clip's own rule wins over the mode's default.
    /// let clip = Clip::builder("walk", 1.5).after_last_key(AfterLastKey::Hold).build()?;
    /// assert_eq!(clip.end(ApplyMode::Relative).rule(), AfterLastKey::Hold);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn rule(&self) -> AfterLastKey {
        self.rule
    }
}

/// Where a time falls among a channel's keys: key `k` and the fraction `u`
/// towards the key after it (`u = 0` means exactly key `k`'s value).
///
/// After the last key `k` is the last key; `u` is 0 under
/// [`AfterLastKey::Hold`], and under [`AfterLastKey::Wrap`] the fraction
/// towards the first key as if it came again at `length + first`, at most
/// 1 (docs/SEMANTICS.md §5). The sampling functions then read the first key
/// as the next one (linear) or hold (step, spline, cubic). A single key is
/// always `(0, 0.0)`.
///
/// `cursor` is the `k` of the previous lookup on this channel: forward
/// playback finds the next segment in a step or two (amortised O(1)); a jump
/// or a wrap falls back to a binary search. Any cursor value gives the same
/// answer as a fresh search; only the speed differs.
///
/// # Examples
///
/// ```
/// use hecs_scene_animation::{locate, AfterLastKey, ClipEnd};
///
/// let times = [0.0, 1.0, 3.0];
/// let mut cursor = 0;
/// assert_eq!(locate(&times, 2.0, ClipEnd::HOLD, &mut cursor), (1, 0.5));
/// assert_eq!(cursor, 1);
/// assert_eq!(locate(&times, -1.0, ClipEnd::HOLD, &mut cursor), (0, 0.0)); // before the first key
/// assert_eq!(locate(&times, 3.5, ClipEnd::HOLD, &mut cursor), (2, 0.0)); // held
/// // Wrap: towards the first key, as if it came again at 4 + 0.
/// assert_eq!(locate(&times, 3.5, ClipEnd::new(4.0, AfterLastKey::Wrap), &mut cursor), (2, 0.5));
/// // Any cursor gives the same answer.
/// assert_eq!(locate(&times, 2.0, ClipEnd::HOLD, &mut 7), (1, 0.5));
/// ```
#[must_use]
#[inline(always)]
pub fn locate(times: &[f32], t: f32, end: ClipEnd, cursor: &mut u32) -> (usize, f32) {
    let s = segment(times, t, end, cursor);
    (s.k, s.u)
}

/// What [`locate`] finds, with the index of the key `u` goes towards:
/// `k + 1`, or the first key after the last one under wrap (so linear
/// sampling needs no test of its own for the wrap).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Segment {
    pub(crate) k: usize,
    pub(crate) next: usize,
    pub(crate) u: f32,
}

impl Segment {
    const FIRST: Self = Self {
        k: 0,
        next: 0,
        u: 0.0,
    };
}

/// [`locate`], with the next key's index.
#[inline(always)]
pub(crate) fn segment(times: &[f32], t: f32, end: ClipEnd, cursor: &mut u32) -> Segment {
    let n = times.len();
    let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
        return Segment::FIRST;
    };
    if t <= first || t.is_nan() {
        // A NaN time reads the first key.
        *cursor = 0;
        return Segment::FIRST;
    }
    if t >= last {
        *cursor = (n - 1) as u32;
        let u = if n > 1 {
            past_last(t, first, last, end)
        } else {
            0.0
        };
        return Segment {
            k: n - 1,
            next: 0,
            u,
        };
    }
    // Here n ≥ 2 and times[0] < t < times[n-1].
    let mut k = (*cursor as usize).min(n - 2);
    if times[k] <= t {
        let mut steps = 0;
        while times[k + 1] <= t {
            k += 1;
            steps += 1;
            if steps == 4 {
                k += times[k..].partition_point(|&x| x <= t) - 1;
                break;
            }
        }
    } else {
        k = times[..k].partition_point(|&x| x <= t) - 1;
    }
    *cursor = k as u32;
    let (t1, t2) = (times[k], times[k + 1]);
    Segment {
        k,
        next: k + 1,
        u: (t - t1) / (t2 - t1),
    }
}

/// The fraction past the last key (`t ≥ last`, `first < t`): 0 under hold
/// or at the last key itself; under wrap, `(t − last) / (length + first −
/// last)`, at most 1 (a time past the clip's end reads the first key).
#[cold]
fn past_last(t: f32, first: f32, last: f32, end: ClipEnd) -> f32 {
    if end.rule == AfterLastKey::Hold || t <= last {
        return 0.0;
    }
    // Positive over a non-negative span: +inf (then 1) when the span is 0.
    // A hand-made end before the last key (a negative span) or a NaN
    // length holds the last key (0).
    let u = (t - last) / (end.length + first - last);
    if u > 0.0 { u.min(1.0) } else { 0.0 }
}

/// The Hermite basis `(h00, h10, h01, h11)` at `u`.
#[inline]
fn hermite(u: f32) -> (f32, f32, f32, f32) {
    let u2 = u * u;
    let u3 = u2 * u;
    (
        2.0 * u3 - 3.0 * u2 + 1.0,
        u3 - 2.0 * u2 + u,
        -2.0 * u3 + 3.0 * u2,
        u3 - u2,
    )
}

/// Samples a translation or scale channel at clip time `t`.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{sample_vec3, ApplyMode, Clip, Interpolation};
///
/// let keys = [(0.0, Vec3::ZERO), (1.0, Vec3::X), (2.0, Vec3::ZERO)];
/// let clip = Clip::builder("slide", 2.0).translation("box", Interpolation::Linear, keys).build()?;
/// let channel = clip.tracks()[0].translation().unwrap();
/// let end = clip.end(ApplyMode::Absolute);
/// let mut cursor = 0;
/// assert_eq!(sample_vec3(channel, 0.5, end, &mut cursor), Vec3::new(0.5, 0.0, 0.0));
/// assert_eq!(sample_vec3(channel, 1.5, end, &mut cursor), Vec3::new(0.5, 0.0, 0.0));
/// assert_eq!(cursor, 1); // the key the last lookup found
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[must_use]
#[inline(always)]
pub fn sample_vec3(channel: &Channel<Vec3>, t: f32, end: ClipEnd, cursor: &mut u32) -> Vec3 {
    sample_vec3_at(channel, segment(&channel.times, t, end, cursor))
}

/// Samples a translation or scale channel in a segment of its times.
#[must_use]
#[inline(always)]
pub(crate) fn sample_vec3_at(channel: &Channel<Vec3>, s: Segment) -> Vec3 {
    let Segment { k, next, u } = s;
    let v = &channel.values;
    if u == 0.0 {
        return v[k];
    }
    match channel.interpolation {
        Interpolation::Step => v[k],
        // After the last key under wrap, `next` is the first key.
        Interpolation::Linear => v[k].lerp(v[next], u),
        // Curves hold after their last key.
        Interpolation::Spline | Interpolation::Cubic if next != k + 1 => v[k],
        Interpolation::Spline => {
            let tg = &channel.tangents;
            let (h00, h10, h01, h11) = hermite(u);
            h00 * v[k] + h10 * tg[k] + h01 * v[k + 1] + h11 * tg[k + 1]
        }
        Interpolation::Cubic => {
            let tg = &channel.tangents;
            let dt = channel.times[k + 1] - channel.times[k];
            let (h00, h10, h01, h11) = hermite(u);
            h00 * v[k] + h10 * dt * tg[2 * k + 1] + h01 * v[k + 1] + h11 * dt * tg[2 * k + 2]
        }
    }
}

/// Samples a rotation channel at clip time `t`; the result is a unit
/// quaternion.
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_animation::{sample_quat, ApplyMode, Clip, Interpolation, RotationMode};
///
/// let keys = [(0.0, Quat::IDENTITY), (1.0, Quat::from_rotation_y(1.0))];
/// let clip = Clip::builder("turn", 1.0).rotation("head", Interpolation::Linear, RotationMode::Slerp, keys).build()?;
/// let track = &clip.tracks()[0];
/// let q = sample_quat(track.rotation().unwrap(), track.rotation_mode(), 0.5, clip.end(ApplyMode::Absolute), &mut 0);
/// assert!(q.is_normalized());
/// assert!(q.abs_diff_eq(Quat::from_rotation_y(0.5), 1e-5));
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[must_use]
#[inline(always)]
pub fn sample_quat(
    channel: &Channel<Quat>,
    mode: RotationMode,
    t: f32,
    end: ClipEnd,
    cursor: &mut u32,
) -> Quat {
    sample_quat_at(channel, mode, segment(&channel.times, t, end, cursor))
}

/// Samples a rotation channel in a segment of its times.
#[must_use]
#[inline(always)]
pub(crate) fn sample_quat_at(channel: &Channel<Quat>, mode: RotationMode, s: Segment) -> Quat {
    let Segment { k, next, u } = s;
    let v = &channel.values;
    if u == 0.0 {
        return v[k];
    }
    match channel.interpolation {
        Interpolation::Step => v[k],
        // After the last key under wrap, `next` is the first key.
        Interpolation::Linear => linear_quat(mode, u, v[k], v[next]),
        // Curves hold after their last key.
        Interpolation::Spline | Interpolation::Cubic if next != k + 1 => v[k],
        Interpolation::Spline => {
            let tg = &channel.tangents;
            // OGRE's squad drifts from unit length by ~1e-4 near opposite
            // inputs; normalising keeps the promise of a unit result.
            squad(u, v[k], tg[k], tg[k + 1], v[k + 1]).normalize()
        }
        Interpolation::Cubic => {
            let tg = &channel.tangents;
            let dt = channel.times[k + 1] - channel.times[k];
            let (h00, h10, h01, h11) = hermite(u);
            let q = h00 * Vec4::from(v[k])
                + h10 * dt * Vec4::from(tg[2 * k + 1])
                + h01 * Vec4::from(v[k + 1])
                + h11 * dt * Vec4::from(tg[2 * k + 2]);
            Quat::from_vec4(q.normalize_or(Vec4::from(v[k])))
        }
    }
}

/// Linear rotation interpolation along the shortest path.
#[inline(always)]
fn linear_quat(mode: RotationMode, u: f32, a: Quat, b: Quat) -> Quat {
    match mode {
        RotationMode::Nlerp => nlerp(u, a, b, true),
        RotationMode::Slerp => slerp(u, a, b, true),
    }
}

/// A track sampled at one time: the channels the track has.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{sample_track, Clip, ClipEnd, Interpolation, TrackSample};
///
/// let clip = Clip::builder("lift", 1.0).translation("box", Interpolation::Step, [(0.0, Vec3::Y)]).build()?;
/// let sample = sample_track(&clip.tracks()[0], 0.5, ClipEnd::HOLD, &mut [0; 3]);
/// // Only the channels the track has.
/// assert_eq!(sample, TrackSample { translation: Some(Vec3::Y), rotation: None, scale: None });
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackSample {
    /// Sampled translation, if the track has the channel.
    pub translation: Option<Vec3>,
    /// Sampled rotation (unit), if the track has the channel.
    pub rotation: Option<Quat>,
    /// Sampled scale, if the track has the channel.
    pub scale: Option<Vec3>,
}

/// Samples every channel of `track` at clip time `t`, with one cursor per
/// channel (translation, rotation, scale); `end` is the end of the track's
/// clip ([`Clip::end`](crate::Clip::end)).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{sample_track, ApplyMode, Clip, Interpolation};
///
/// let clip = Clip::builder("grow", 1.0)
///     .translation("box", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::Y)])
///     .scale("box", Interpolation::Step, [(0.0, Vec3::ONE), (0.5, Vec3::splat(2.0))])
///     .build()?;
/// let mut cursors = [0; 3];
/// let sample = sample_track(&clip.tracks()[0], 0.75, clip.end(ApplyMode::Absolute), &mut cursors);
/// assert_eq!(sample.translation, Some(Vec3::new(0.0, 0.75, 0.0)));
/// assert_eq!(sample.scale, Some(Vec3::splat(2.0)));
/// assert_eq!(sample.rotation, None);
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[must_use]
#[inline(always)]
pub fn sample_track(track: &Track, t: f32, end: ClipEnd, cursors: &mut [u32; 3]) -> TrackSample {
    let [ct, cr, cs] = cursors;
    TrackSample {
        translation: track
            .translation
            .as_ref()
            .map(|c| sample_vec3(c, t, end, ct)),
        rotation: track
            .rotation
            .as_ref()
            .map(|c| sample_quat(c, track.rotation_mode, t, end, cr)),
        scale: track.scale.as_ref().map(|c| sample_vec3(c, t, end, cs)),
    }
}

/// Samples every channel of `track` in a segment of key times shared by
/// all its channels ([`Clip::shared_times`](crate::Clip::shared_times)).
#[must_use]
#[inline(always)]
pub(crate) fn sample_track_at(track: &Track, s: Segment) -> TrackSample {
    TrackSample {
        translation: track.translation.as_ref().map(|c| sample_vec3_at(c, s)),
        rotation: track
            .rotation
            .as_ref()
            .map(|c| sample_quat_at(c, track.rotation_mode, s)),
        scale: track.scale.as_ref().map(|c| sample_vec3_at(c, s)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locate_with_any_cursor_equals_fresh_search() {
        let times = [0.0, 0.5, 1.0, 1.5, 2.0, 4.0, 8.0];
        for &t in &[-1.0, 0.0, 0.1, 0.5, 0.7, 1.0, 1.9, 3.0, 7.9, 8.0, 9.0] {
            let mut fresh = 0;
            let expected = locate(&times, t, ClipEnd::HOLD, &mut fresh);
            for c in 0..10 {
                let mut cursor = c;
                let got = locate(&times, t, ClipEnd::HOLD, &mut cursor);
                assert_eq!(got, expected, "t={t} cursor={c}");
            }
        }
    }
}
