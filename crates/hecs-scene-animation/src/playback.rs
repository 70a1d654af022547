use crate::clip::Marker;

/// What happens at the ends of a clip.
///
/// # Examples
///
/// ```
/// use hecs_scene_animation::{LoopMode, Playback};
///
/// let mut p = Playback::new(2.0);
/// assert_eq!(p.loop_mode, LoopMode::Loop);
/// p.set_time(2.5);
/// assert_eq!(p.time(), 0.5); // wrapped
/// p.loop_mode = LoopMode::Once;
/// p.set_time(2.5);
/// assert_eq!(p.time(), 2.0); // clamped
/// p.loop_mode = LoopMode::PingPong;
/// p.set_time(2.5);
/// assert_eq!(p.time(), 1.5); // on the way back
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LoopMode {
    /// Wrap around: `set_time(x)` takes `x mod L` (the default, OGRE's
    /// `setLoop(true)`).
    #[default]
    Loop,
    /// Play once: the time is clamped to `[0, L]`.
    Once,
    /// Go back and forth: the time runs `0 → L → 0` with period `2L`.
    PingPong,
}

/// A marker crossed by [`Playback::advance`].
///
/// # Examples
///
/// ```
/// use hecs_scene_animation::{Clip, MarkerHit, Playback};
///
/// let clip = Clip::builder("walk", 2.0).marker("left", 0.5).marker("right", 1.5).build()?;
/// let mut p = Playback::new(clip.length());
/// let step = p.advance(1.0, clip.markers());
/// assert_eq!(step.markers, [MarkerHit { marker: 0, name: "left".into(), time: 0.5 }]);
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerHit {
    /// Index into [`Clip::markers`](crate::Clip::markers).
    pub marker: usize,
    /// The marker's name.
    pub name: String,
    /// The marker's time on the clip.
    pub time: f32,
}

/// At most this many markers are reported by one `advance`; the rest are
/// counted in [`Advance::markers_dropped`].
///
/// # Examples
///
/// ```
/// use hecs_scene_animation::{Marker, Playback, MAX_MARKER_HITS};
///
/// let markers = [Marker { name: "tick".into(), time: 0.5 }];
/// let mut p = Playback::new(1.0);
/// // 5,000 laps of the clip in one step: 5,000 crossings.
/// let step = p.advance(5000.0, &markers);
/// assert_eq!(step.markers.len(), MAX_MARKER_HITS);
/// assert_eq!(step.markers_dropped, 5000 - MAX_MARKER_HITS as u64);
/// ```
pub const MAX_MARKER_HITS: usize = 4096;

/// What one [`Playback::advance`] did.
///
/// # Examples
///
/// ```
/// use hecs_scene_animation::{LoopMode, Marker, Playback};
///
/// let markers = [Marker { name: "hit".into(), time: 1.0 }];
/// let mut p = Playback::new(1.0);
/// p.loop_mode = LoopMode::Once;
/// let step = p.advance(1.5, &markers);
/// assert_eq!((step.markers.len(), step.markers_dropped), (1, 0)); // moving onto a marker crosses it
/// assert!(step.ended);
/// assert!(!p.advance(1.0, &markers).ended, "a clip ends once");
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Advance {
    /// Markers crossed, in the order playback met them.
    pub markers: Vec<MarkerHit>,
    /// Markers crossed beyond [`MAX_MARKER_HITS`] (a huge step over a short
    /// clip), counted, not listed.
    pub markers_dropped: u64,
    /// Whether this step ended a `Once` clip.
    pub ended: bool,
}

/// The playback state of one clip instance (OGRE's `AnimationState`):
/// time, length, loop mode, weight, speed (docs/SEMANTICS.md §5). The enabled flag
/// of a played clip lives in its [`ClipState`](crate::ClipState) and is set
/// with [`AnimationPlayer::set_enabled`](crate::AnimationPlayer::set_enabled),
/// which also records the enable order.
///
/// # Examples
///
/// ```
/// use hecs_scene_animation::Playback;
///
/// let mut p = Playback::new(2.0);
/// assert_eq!((p.weight, p.speed), (1.0, 1.0));
/// p.speed = -1.0; // backwards
/// p.advance(0.5, &[]);
/// assert_eq!(p.time(), 1.5);
/// ```
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "crate::serde_impls::PlaybackData")
)]
#[derive(Clone, Debug, PartialEq)]
pub struct Playback {
    pub(crate) time: f32,
    /// Ping-pong phase in `[0, 2L)`; equals `time` for the other modes.
    pub(crate) phase: f32,
    pub(crate) length: f32,
    /// What happens at the ends.
    pub loop_mode: LoopMode,
    /// Blend weight, default 1.
    pub weight: f32,
    /// Time scale for [`advance`](Self::advance), default 1; negative plays
    /// backwards.
    pub speed: f32,
}

impl Playback {
    /// A state at time 0 for a clip of `length` seconds (a non-finite or
    /// negative length is taken as 0): looping, weight 1, speed 1.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::Playback;
    ///
    /// let p = Playback::new(3.0);
    /// assert_eq!((p.time(), p.length()), (0.0, 3.0));
    /// assert!(p.is_looping());
    /// assert_eq!(Playback::new(-1.0).length(), 0.0);
    /// assert_eq!(Playback::new(f32::NAN).length(), 0.0);
    /// ```
    #[must_use]
    pub fn new(length: f32) -> Self {
        let length = if length.is_finite() && length > 0.0 {
            length
        } else {
            0.0
        };
        Self {
            time: 0.0,
            phase: 0.0,
            length,
            loop_mode: LoopMode::Loop,
            weight: 1.0,
            speed: 1.0,
        }
    }

    /// The current clip time, in `[0, L)` when looping, `[0, L]` otherwise.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::Playback;
    ///
    /// let mut p = Playback::new(2.0);
    /// p.advance(0.25, &[]);
    /// assert_eq!(p.time(), 0.25);
    /// ```
    #[must_use]
    pub fn time(&self) -> f32 {
        self.time
    }

    /// The clip length.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::Playback;
    ///
    /// let mut p = Playback::new(2.0);
    /// p.set_time(5.0);
    /// assert_eq!((p.length(), p.time()), (2.0, 1.0));
    /// ```
    #[must_use]
    pub fn length(&self) -> f32 {
        self.length
    }

    /// Whether the loop mode is [`LoopMode::Loop`].
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{LoopMode, Playback};
    ///
    /// let mut p = Playback::new(2.0);
    /// assert!(p.is_looping());
    /// p.loop_mode = LoopMode::PingPong;
    /// assert!(!p.is_looping());
    /// ```
    #[must_use]
    pub fn is_looping(&self) -> bool {
        self.loop_mode == LoopMode::Loop
    }

    /// `Loop` → `x mod L`, plus `L` when negative (so `x = L` gives 0);
    /// `Once` → `x` clamped to `[0, L]`; `PingPong` → `x mod 2L` folded back
    /// into `[0, L]`. With `L = 0` the time is always 0; a NaN `x` is
    /// ignored.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{LoopMode, Playback};
    ///
    /// let mut p = Playback::new(2.0);
    /// p.set_time(2.0);
    /// assert_eq!(p.time(), 0.0); // x = L wraps to 0
    /// p.set_time(-0.5);
    /// assert_eq!(p.time(), 1.5);
    /// p.set_time(f32::NAN);
    /// assert_eq!(p.time(), 1.5); // ignored
    /// p.loop_mode = LoopMode::Once;
    /// p.set_time(-0.5);
    /// assert_eq!(p.time(), 0.0);
    /// ```
    pub fn set_time(&mut self, x: f32) {
        if x.is_nan() {
            return;
        }
        let l = self.length;
        if l == 0.0 {
            self.time = 0.0;
            self.phase = 0.0;
            return;
        }
        match self.loop_mode {
            LoopMode::Loop => {
                self.time = wrap(x, l);
                self.phase = self.time;
            }
            LoopMode::Once => {
                self.time = x.clamp(0.0, l);
                self.phase = self.time;
            }
            LoopMode::PingPong => {
                self.phase = wrap(x, 2.0 * l);
                self.time = if self.phase > l {
                    2.0 * l - self.phase
                } else {
                    self.phase
                };
            }
        }
    }

    /// `!looping && t ≥ L` (a ping-pong clip never ends).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{LoopMode, Playback};
    ///
    /// let mut p = Playback::new(2.0);
    /// p.set_time(3.0);
    /// assert!(!p.has_ended()); // looping clips never end
    /// p.loop_mode = LoopMode::Once;
    /// p.set_time(3.0);
    /// assert!(p.has_ended());
    /// ```
    #[must_use]
    pub fn has_ended(&self) -> bool {
        self.loop_mode == LoopMode::Once && self.time >= self.length
    }

    /// `set_time(t + speed · dt)`, reporting the `markers` crossed on the
    /// way, in order, in both directions and across any number of wraps.
    /// A marker is crossed when playback moves onto or past it (a marker at
    /// the start time is not re-reported).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{Marker, Playback};
    ///
    /// let markers = [Marker { name: "left".into(), time: 0.5 }, Marker { name: "right".into(), time: 1.5 }];
    /// let mut p = Playback::new(2.0);
    /// p.set_time(1.0);
    /// let step = p.advance(2.0, &markers); // 1.0 → 3.0, wrapping at 2.0
    /// let names: Vec<_> = step.markers.iter().map(|h| h.name.as_str()).collect();
    /// assert_eq!(names, ["right", "left"]);
    /// assert_eq!(p.time(), 1.0);
    /// ```
    pub fn advance(&mut self, dt: f32, markers: &[Marker]) -> Advance {
        let mut out = Advance::default();
        let d = self.speed * dt;
        if !d.is_finite() {
            return out;
        }
        if d == 0.0 {
            // Still `set_time(t)`: a loop mode switched since the last call
            // takes effect (a clamped time L wraps to 0 when looping).
            let from = if self.loop_mode == LoopMode::PingPong {
                self.phase
            } else {
                self.time
            };
            self.set_time(from);
            return out;
        }
        let was_ended = self.has_ended();
        let l = self.length;
        // Where the time moves from: the ping-pong phase, or the time (the
        // two differ after a switch away from ping-pong on its way back;
        // markers are found along the same path the time takes).
        let from = if self.loop_mode == LoopMode::PingPong {
            self.phase
        } else {
            self.time
        };
        if l > 0.0 && !markers.is_empty() {
            match self.loop_mode {
                LoopMode::Loop => crossings(from, d, l, &plain(markers), false, &mut out),
                LoopMode::Once => {
                    let end = (from + d).clamp(0.0, l);
                    crossings(from, end - from, l, &plain(markers), true, &mut out);
                }
                LoopMode::PingPong => ping_pong_crossings(from, d, l, markers, &mut out),
            }
        }
        self.set_time(from + d);
        out.ended = !was_ended && self.has_ended();
        out
    }
}

/// `x mod m` in `[0, m)`.
fn wrap(x: f32, m: f32) -> f32 {
    let mut r = x % m;
    if r < 0.0 {
        r += m;
    }
    // Rounding can land exactly on `m` (e.g. a tiny negative x).
    if r >= m { 0.0 } else { r }
}

fn hit(out: &mut Advance, markers: &[Marker], i: usize) {
    out.markers.push(MarkerHit {
        marker: i,
        name: markers[i].name.clone(),
        time: markers[i].time,
    });
}

/// The points [`crossings`] looks for on one lap: `(marker, time) =
/// point(j)` for `j < n`, in time order; meeting one reports its marker.
struct Points<'a, F: Fn(usize) -> (usize, f32)> {
    n: usize,
    point: F,
    markers: &'a [Marker],
}

/// The markers as they are: point `i` is marker `i`.
fn plain(markers: &[Marker]) -> Points<'_, impl Fn(usize) -> (usize, f32) + '_> {
    Points {
        n: markers.len(),
        point: move |i| (i, markers[i].time),
        markers,
    }
}

/// Markers met moving from `start` by `d` on a line where each of the
/// `points` sits at its time `+ k·l` for every integer `k` (or only `k = 0`
/// when `once`). Forward: `start < x ≤ start + d`; backward:
/// `start + d ≤ x < start`.
fn crossings<F: Fn(usize) -> (usize, f32)>(
    start: f32,
    d: f32,
    l: f32,
    points: &Points<'_, F>,
    once: bool,
    out: &mut Advance,
) {
    let n = points.n;
    let forward = d > 0.0;
    let (lo, hi) = if forward {
        (f64::from(start), f64::from(start) + f64::from(d))
    } else {
        (f64::from(start) + f64::from(d), f64::from(start))
    };
    let inside = |x: f64| {
        if forward {
            x > lo && x <= hi
        } else {
            x >= lo && x < hi
        }
    };
    let time = |j: usize| f64::from((points.point)(j).1);
    let before = out.markers.len();
    if once {
        lap(0.0, 0.0, points, forward, &inside, out);
        let total = (0..n).filter(|&j| inside(time(j))).count();
        out.markers_dropped += (total - (out.markers.len() - before)) as u64;
        return;
    }
    let l = f64::from(l);
    // Exact number of crossings, so that what is not listed is counted.
    let total: f64 = (0..n)
        .map(|j| {
            let m = time(j);
            if forward {
                ((hi - m) / l).floor() - ((lo - m) / l).floor()
            } else {
                ((hi - m) / l).ceil() - ((lo - m) / l).ceil()
            }
        })
        .sum();
    let (mut k, end, step) = if forward {
        ((lo / l).floor() - 1.0, (hi / l).floor() + 1.0, 1.0)
    } else {
        ((hi / l).floor() + 1.0, (lo / l).floor() - 1.0, -1.0)
    };
    // Every lap inside the span holds each marker in `[0, L)` once, so
    // `MAX_MARKER_HITS + 2` laps list all that can be listed; the bound
    // also ends a playback whose length is not its clip's (markers past
    // `L`, which no lap near the span holds) and a `k` too large to step.
    let mut laps = 0;
    while out.markers.len() < MAX_MARKER_HITS
        && (k - end) * step <= 0.0
        && laps <= MAX_MARKER_HITS + 2
    {
        lap(k, l, points, forward, &inside, out);
        k += step;
        laps += 1;
    }
    let listed = (out.markers.len() - before) as f64;
    out.markers_dropped += (total - listed).max(0.0) as u64;
}

fn lap<F: Fn(usize) -> (usize, f32)>(
    k: f64,
    l: f64,
    points: &Points<'_, F>,
    forward: bool,
    inside: &impl Fn(f64) -> bool,
    out: &mut Advance,
) {
    let mut visit = |j: usize| {
        let (i, t) = (points.point)(j);
        if out.markers.len() < MAX_MARKER_HITS && inside(f64::from(t) + k * l) {
            hit(out, points.markers, i);
        }
    };
    if forward {
        (0..points.n).for_each(&mut visit);
    } else {
        (0..points.n).rev().for_each(&mut visit);
    }
}

/// Ping-pong: in phase space `[0, 2L)` marker `m` sits at `m` and `2L − m`,
/// repeating every `2L`.
fn ping_pong_crossings(start: f32, d: f32, l: f32, markers: &[Marker], out: &mut Advance) {
    let mut mirrored: Vec<(usize, f32)> = Vec::with_capacity(markers.len() * 2);
    for (i, m) in markers.iter().enumerate() {
        mirrored.push((i, m.time));
        let back = 2.0 * l - m.time;
        if back != m.time && back < 2.0 * l {
            mirrored.push((i, back));
        }
    }
    mirrored.sort_by(|a, b| a.1.total_cmp(&b.1));
    let points = Points {
        n: mirrored.len(),
        point: |j: usize| mirrored[j],
        markers,
    };
    crossings(start, d, 2.0 * l, &points, false, out);
}
