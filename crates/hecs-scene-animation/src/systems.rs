use crate::clip::{Clip, RotationMode};
use crate::library::{ClipId, ClipLibrary};
use crate::playback::MarkerHit;
use crate::player::{AnimationPlayer, ApplyMode, BlendMode, StateId, release_claim, unbind_clip};
use crate::quat::weighted;
use crate::sample::{ClipEnd, Segment, TrackSample, sample_track, sample_track_at, segment};
use glam::{Quat, Vec3, Vec4};
use hecs::{Entity, World};
use hecs_scene_graph::{DEFAULT_MIN_PARALLEL_NODES, InitialTransform, LocalTransform};

/// Something playback met in [`advance_players`].
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{advance_players, bind_clip, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, AnimationEvent};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let clip = library.add(Clip::builder("walk", 2.0).translation("n", Interpolation::Step, [(0.0, Vec3::ZERO)]).marker("step", 1.0).build()?);
/// let player = world.spawn(());
/// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
/// let mut events = Vec::new();
/// advance_players(&mut world, &library, 1.5, &mut events);
/// let [AnimationEvent::Marker { player: p, state: s, hit }] = &events[..] else { panic!("{events:?}") };
/// assert_eq!((*p, *s, hit.name.as_str()), (player, state, "step"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum AnimationEvent {
    /// A marker was crossed.
    Marker {
        /// The player entity.
        player: Entity,
        /// The state whose playback crossed it.
        state: StateId,
        /// The marker.
        hit: MarkerHit,
    },
    /// More markers were crossed in one step than are listed
    /// ([`MAX_MARKER_HITS`](crate::MAX_MARKER_HITS)).
    MarkersDropped {
        /// The player entity.
        player: Entity,
        /// The state.
        state: StateId,
        /// How many were not listed.
        count: u64,
    },
    /// A `Once` state reached its end in this step.
    Ended {
        /// The player entity.
        player: Entity,
        /// The state.
        state: StateId,
    },
}

/// Advances every enabled clip state of every [`AnimationPlayer`] by `dt`
/// seconds (times its speed), steps the cross-fades, and appends the markers
/// crossed and the ends reached to `events`. Disabled states keep their
/// time.
///
/// # Reads and writes
///
/// Writes `AnimationPlayer` (playback times, fade weights); reads the clips'
/// markers from `library`.
///
/// # Ordering
///
/// First of the animation systems each frame, before
/// [`sample_animations`].
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{advance_players, bind_clip, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, AnimationEvent, AnimationPlayer, LoopMode};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
/// let player = world.spawn(());
/// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
/// world.get::<&mut AnimationPlayer>(player)?.state_mut(state).unwrap().playback.loop_mode = LoopMode::Once;
/// let mut events = Vec::new();
/// advance_players(&mut world, &library, 2.0, &mut events);
/// assert_eq!(events, [AnimationEvent::Ended { player, state }]);
/// assert_eq!(world.get::<&AnimationPlayer>(player)?.state(state).unwrap().playback.time(), 1.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn advance_players(
    world: &mut World,
    library: &ClipLibrary,
    dt: f32,
    events: &mut Vec<AnimationEvent>,
) {
    for (player, p) in world.query_mut::<(Entity, &mut AnimationPlayer)>() {
        p.step_fades(dt);
        for s in p.states.iter_mut().filter(|s| s.enabled) {
            let markers = library.get(s.clip).map_or(&[][..], Clip::markers);
            let step = s.playback.advance(dt, markers);
            let state = s.id;
            events.extend(step.markers.into_iter().map(|hit| AnimationEvent::Marker {
                player,
                state,
                hit,
            }));
            if step.markers_dropped > 0 {
                events.push(AnimationEvent::MarkersDropped {
                    player,
                    state,
                    count: step.markers_dropped,
                });
            }
            if step.ended {
                events.push(AnimationEvent::Ended { player, state });
            }
        }
    }
}

/// What [`sample_animations`] skipped, and why.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{sample_animations, bind_clip, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, AnimatedBy, SampleEvent, SampleScratch};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
/// let player = world.spawn(());
/// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
/// library.remove(clip);
/// let report = sample_animations(&mut world, &library, &mut SampleScratch::new());
/// assert_eq!(report.events, [SampleEvent::ClipRemoved { player, state, clip }]);
/// assert!(world.get::<&AnimatedBy>(node).is_err()); // its claim is released
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum SampleEvent {
    /// A bound node no longer exists (or lost its `LocalTransform`); it was
    /// unbound from the player (and its claim released), which keeps
    /// playing its other nodes.
    TargetMissing {
        /// The player entity.
        player: Entity,
        /// The node that disappeared.
        node: Entity,
    },
    /// A state's clip was removed from the library; the state was removed
    /// from the player (its claims released).
    ClipRemoved {
        /// The player entity.
        player: Entity,
        /// The removed state.
        state: StateId,
        /// The clip id that no longer resolves.
        clip: ClipId,
    },
}

/// What one [`sample_animations`] pass did.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, sample_animations, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, SampleEvent, SampleScratch};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let (a, b) = (world.spawn_node(LocalTransform::IDENTITY), world.spawn_node(LocalTransform::IDENTITY));
/// let mut library = ClipLibrary::new();
/// let keys = [(0.0, Vec3::Y)];
/// let clip = library.add(Clip::builder("up", 1.0).translation("a", Interpolation::Step, keys).translation("b", Interpolation::Step, keys).build()?);
/// let player = world.spawn(());
/// bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![a, b]), ApplyMode::Relative)?;
/// world.despawn(b)?;
/// let report = sample_animations(&mut world, &library, &mut SampleScratch::new());
/// assert_eq!((report.tracks_sampled, report.nodes_written), (2, 1));
/// assert_eq!(report.events, [SampleEvent::TargetMissing { player, node: b }]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SampleReport {
    /// Tracks sampled.
    pub tracks_sampled: usize,
    /// Nodes whose `LocalTransform` was written.
    pub nodes_written: usize,
    /// What was skipped.
    pub events: Vec<SampleEvent>,
}

/// Per-node accumulator of the multi-state path.
#[derive(Clone, Copy, Debug)]
struct Acc {
    t: Vec3,
    tw: f32,
    r: Vec4,
    rw: f32,
    s: Vec3,
    sw: f32,
    /// An absolute state has the translation, rotation, scale channel
    /// (whatever its weight: weight 0 blends to the rest pose).
    present: [bool; 3],
    /// More than one absolute rotation was added (the sum then needs
    /// normalising even at weight 1).
    blended: bool,
    relative: bool,
    dp: Vec3,
    dq: Quat,
    ds: Vec3,
    /// Weight sums for `BlendMode::Average`: absolute translation,
    /// rotation, scale, then relative translation, rotation, scale.
    sums: [f32; 6],
}

impl Default for Acc {
    fn default() -> Self {
        Self {
            t: Vec3::ZERO,
            tw: 0.0,
            r: Vec4::ZERO,
            rw: 0.0,
            s: Vec3::ZERO,
            sw: 0.0,
            present: [false; 3],
            blended: false,
            relative: false,
            dp: Vec3::ZERO,
            dq: Quat::IDENTITY,
            ds: Vec3::ONE,
            sums: [0.0; 6],
        }
    }
}

impl Acc {
    /// Adds one state's sample of a track, `w` its weight per channel
    /// (translation, rotation, scale; already divided by the channel's sum
    /// under `BlendMode::Average`): absolute states into the weighted sums
    /// (rotations sign-aligned to what is there), relative states into the
    /// delta, in the order they come.
    #[inline(always)]
    fn add(&mut self, sample: &TrackSample, mode: ApplyMode, w: [f32; 3], spherical: bool) {
        match mode {
            ApplyMode::Absolute => {
                if let Some(v) = sample.translation {
                    self.t += w[0] * v;
                    self.tw += w[0];
                    self.present[0] = true;
                }
                if let Some(v) = sample.rotation {
                    let q = Vec4::from(v);
                    let q = if self.present[1] {
                        self.blended = true;
                        align(q, self.r)
                    } else {
                        q
                    };
                    self.r += w[1] * q;
                    self.rw += w[1];
                    self.present[1] = true;
                }
                if let Some(v) = sample.scale {
                    self.s += w[2] * v;
                    self.sw += w[2];
                    self.present[2] = true;
                }
            }
            ApplyMode::Relative => {
                self.relative = true;
                let mut delta = LocalTransform {
                    translation: self.dp,
                    rotation: self.dq,
                    scale: self.ds,
                };
                add_delta(&mut delta, sample, w, spherical);
                self.dp = delta.translation;
                self.dq = delta.rotation;
                self.ds = delta.scale;
            }
        }
    }

    /// Writes the node's new local transform (docs/SEMANTICS.md §5): each
    /// absolute channel `Σ wᵢ vᵢ + (1 − Σ wᵢ) · rest`, the others as they
    /// are (or the rest pose, under a relative state), then the relative
    /// delta on top. `rest` is asked only when a weight sum is not 1 or a
    /// relative state is there (not for the usual single full-weight
    /// absolute state). Returns whether anything was written.
    #[inline(always)]
    fn apply(&self, local: &mut LocalTransform, rest: impl FnOnce() -> LocalTransform) -> bool {
        if !self.relative && !self.present.contains(&true) {
            return false;
        }
        let needs_rest = self.relative
            || (self.present[0] && self.tw != 1.0)
            || (self.present[1] && self.rw != 1.0)
            || (self.present[2] && self.sw != 1.0);
        let rest = if needs_rest { rest() } else { *local };
        let mut base = if self.relative { rest } else { *local };
        if self.present[0] {
            base.translation = if self.tw == 1.0 {
                self.t
            } else {
                self.t + (1.0 - self.tw) * rest.translation
            };
        }
        if self.present[1] {
            base.rotation = if self.rw == 1.0 && !self.blended {
                // One rotation at full weight: the sample itself.
                Quat::from_vec4(self.r)
            } else {
                let r = align(Vec4::from(rest.rotation), self.r);
                let q = self.r + (1.0 - self.rw) * r;
                Quat::from_vec4(q.normalize_or(r))
            };
        }
        if self.present[2] {
            base.scale = if self.sw == 1.0 {
                self.s
            } else {
                self.s + (1.0 - self.sw) * rest.scale
            };
        }
        if self.relative {
            base.translation += self.dp;
            base.rotation = (base.rotation * self.dq).normalize();
            base.scale *= self.ds;
        }
        *local = base;
        true
    }
}

/// Buffers [`sample_animations`] reuses across frames, and the plan of
/// its parallel path (no allocation per frame once warm on one thread; see
/// [`set_min_parallel_nodes`](Self::set_min_parallel_nodes) for threads).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{advance_players, sample_animations, bind_clip, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, SampleScratch};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let (mut world, mut library) = (hecs::World::new(), ClipLibrary::new());
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
/// let player = world.spawn(());
/// bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
/// let mut scratch = SampleScratch::new(); // kept from frame to frame
/// for _ in 0..3 {
///     advance_players(&mut world, &library, 0.25, &mut Vec::new());
///     sample_animations(&mut world, &library, &mut scratch);
/// }
/// assert_eq!(world.get::<&LocalTransform>(node)?.translation, Vec3::new(0.75, 0.0, 0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct SampleScratch {
    pub(crate) buffers: Buffers,
    pub(crate) skipped: Skipped,
    #[cfg(feature = "parallel")]
    pub(crate) plan: crate::parallel::Plan,
    pub(crate) min_parallel_nodes: usize,
    /// Tasks the last pass was split into (1: the calling thread alone).
    pub(crate) tasks: usize,
    /// The nodes to mark for tracked caches, reused.
    marks: Vec<Entity>,
}

impl Default for SampleScratch {
    fn default() -> Self {
        Self {
            buffers: Buffers::default(),
            skipped: Skipped::default(),
            #[cfg(feature = "parallel")]
            plan: crate::parallel::Plan::default(),
            min_parallel_nodes: DEFAULT_MIN_PARALLEL_NODES,
            tasks: 0,
            marks: Vec::new(),
        }
    }
}

impl SampleScratch {
    /// Empty buffers.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{SampleScratch, DEFAULT_MIN_PARALLEL_NODES};
    ///
    /// let scratch = SampleScratch::new();
    /// assert_eq!(scratch.min_parallel_nodes(), DEFAULT_MIN_PARALLEL_NODES);
    /// assert_eq!(scratch.last_pass_tasks(), 0);
    /// ```
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets how many bound nodes (summed over the players) a pass needs
    /// before it splits its work over rayon's current thread pool
    /// (default [`DEFAULT_MIN_PARALLEL_NODES`]; `0` splits whenever the
    /// pool has more than one thread). Has no effect without the
    /// `parallel` feature. The results are the same either way, to the
    /// bit.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{sample_animations, bind_clip, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, AnimationPlayer, SampleScratch};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// world.get::<&mut AnimationPlayer>(player)?.state_mut(state).unwrap().playback.set_time(0.5);
    /// let mut scratch = SampleScratch::new();
    /// scratch.set_min_parallel_nodes(0); // split whenever there are threads
    /// sample_animations(&mut world, &library, &mut scratch);
    /// assert_eq!(world.get::<&LocalTransform>(node)?.translation, Vec3::new(0.5, 0.0, 0.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_min_parallel_nodes(&mut self, nodes: usize) {
        self.min_parallel_nodes = nodes;
    }

    /// The value [`set_min_parallel_nodes`](Self::set_min_parallel_nodes)
    /// set.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::SampleScratch;
    ///
    /// let mut scratch = SampleScratch::new();
    /// scratch.set_min_parallel_nodes(100);
    /// assert_eq!(scratch.min_parallel_nodes(), 100);
    /// ```
    #[must_use]
    pub fn min_parallel_nodes(&self) -> usize {
        self.min_parallel_nodes
    }

    /// How many parallel tasks the last pass was split into: 1 when it ran
    /// on the calling thread alone (0 before the first pass). For
    /// diagnostics and tests.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{sample_animations, bind_clip, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, SampleScratch};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// let mut scratch = SampleScratch::new();
    /// assert_eq!(scratch.last_pass_tasks(), 0);
    /// sample_animations(&mut world, &library, &mut scratch);
    /// assert_eq!(scratch.last_pass_tasks(), 1); // one node: the calling thread alone
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn last_pass_tasks(&self) -> usize {
        self.tasks
    }
}

/// The per-thread buffers of the sampling of one player.
#[derive(Debug, Default)]
pub(crate) struct Buffers {
    order: Vec<usize>,
    acc: Vec<Acc>,
}

/// What [`sample_player`] could not do: (player, node) pairs whose node is
/// gone, and (player, state, clip) of states whose clip is gone.
#[derive(Debug, Default)]
pub(crate) struct Skipped {
    pub(crate) missing: Vec<(Entity, Entity)>,
    pub(crate) removed: Vec<(Entity, StateId, ClipId)>,
}

/// Counts [`sample_player`] adds to.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Counts {
    pub(crate) tracks: usize,
    pub(crate) nodes: usize,
}

/// Where [`sample_player`] finds the node bound at a player slot: the
/// `World`'s view on one thread, a piece of an archetype column on many.
pub(crate) trait NodeAccess {
    /// The node's local transform and rest pose, or `None` when it cannot
    /// be reached here.
    fn node(
        &mut self,
        slot: u32,
        node: Entity,
    ) -> Option<(&mut LocalTransform, Option<&InitialTransform>)>;
}

pub(crate) type NodeView<'w> = hecs::ViewBorrow<
    'w,
    (
        &'static mut LocalTransform,
        Option<&'static InitialTransform>,
    ),
>;

impl NodeAccess for NodeView<'_> {
    #[inline]
    fn node(
        &mut self,
        _slot: u32,
        node: Entity,
    ) -> Option<(&mut LocalTransform, Option<&InitialTransform>)> {
        self.get_mut(node)
    }
}

/// The relative-mode delta of one key applied to `local` with per-channel
/// weights `[wt, wr, ws]`: `p += w·Δp`, `q = q * wq`, `s = s ∘ lerp(1, Δs, w)`.
#[inline]
fn add_delta(local: &mut LocalTransform, sample: &TrackSample, w: [f32; 3], spherical: bool) {
    if let Some(dp) = sample.translation {
        local.translation += w[0] * dp;
    }
    if let Some(dq) = sample.rotation {
        local.rotation *= weighted(dq, w[1], spherical);
    }
    if let Some(ds) = sample.scale {
        local.scale *= Vec3::ONE + (ds - Vec3::ONE) * w[2];
    }
}

/// When every channel of `clip` shares its key times, the segment of time
/// `t`, found once with the state's first cursor (the other cursors are
/// then unused).
#[inline]
fn shared_segment(clip: &Clip, t: f32, end: ClipEnd, cursors: &mut [[u32; 3]]) -> Option<Segment> {
    let times = clip.shared_times()?;
    let cursor = cursors.first_mut()?;
    Some(segment(times, t, end, &mut cursor[0]))
}

fn align(q: Vec4, reference: Vec4) -> Vec4 {
    if q.dot(reference) < 0.0 { -q } else { q }
}

/// Samples every enabled clip state of every [`AnimationPlayer`] at its
/// current time and writes the bound nodes' [`LocalTransform`]s
/// (docs/SEMANTICS.md §5):
///
/// - `Absolute` states blend, per channel present, `Σ wᵢ vᵢ + (1 − Σ wᵢ) · rest`
///   (rotations: the same sum over sign-aligned quaternions, normalised —
///   nlerp), where the rest pose is the node's [`InitialTransform`];
///   channels no state has keep their current value.
/// - `Relative` states: the node is reset to its initial state, then each
///   state adds its weighted delta in enable order (translations add,
///   rotations post-multiply, scales multiply).
/// - A node driven by both kinds gets the absolute blend as the base and the
///   relative deltas on top.
/// - [`BlendMode::Average`] divides the weights of a node's channel by
///   their sum when it exceeds 1.
///
/// Nodes whose player has no enabled state keep their last pose. Nodes that
/// disappeared and clips removed from the library are skipped, unbound and
/// reported, never a panic.
///
/// # Reads and writes
///
/// Reads `AnimationPlayer` (and updates its key cursors and bindings),
/// `InitialTransform`; writes `LocalTransform`; removes states whose clip
/// was removed (releasing their `AnimatedBy` claims).
///
/// # Ordering
///
/// After [`advance_players`], before
/// [`propagate_transforms`](hecs_scene_graph::propagate_transforms).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, sample_animations, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, SampleScratch};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let (mut world, mut library) = (hecs::World::new(), ClipLibrary::new());
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let by = |v: Vec3| Clip::builder("by", 1.0).translation("n", Interpolation::Step, [(0.0, v)]).build();
/// let (a, b) = (library.add(by(Vec3::X)?), library.add(by(Vec3::Y)?));
/// let player = world.spawn(());
/// for clip in [a, b] { bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?; }
/// // Relative deltas add up: neither state's effect is lost.
/// let report = sample_animations(&mut world, &library, &mut SampleScratch::new());
/// assert_eq!(world.get::<&LocalTransform>(node)?.translation, Vec3::new(1.0, 1.0, 0.0));
/// assert_eq!((report.tracks_sampled, report.nodes_written), (2, 1));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn sample_animations(
    world: &mut World,
    library: &ClipLibrary,
    scratch: &mut SampleScratch,
) -> SampleReport {
    scratch.skipped.missing.clear();
    scratch.skipped.removed.clear();
    let mut counts = Counts::default();
    scratch.tasks = 1;
    #[cfg(feature = "parallel")]
    let done = crate::parallel::sample(world, library, scratch, &mut counts);
    #[cfg(not(feature = "parallel"))]
    let done = false;
    // Without players there is nothing to sample, and the view (which
    // hecs allocates) is not made.
    let any_player = || world.query::<&AnimationPlayer>().iter().next().is_some();
    if !done && any_player() {
        let world: &World = world;
        let mut nodes = world.view::<(&mut LocalTransform, Option<&InitialTransform>)>();
        let mut players = world.query::<(Entity, &mut AnimationPlayer)>();
        for (entity, player) in players.iter() {
            sample_player(
                entity,
                player,
                library,
                &mut nodes,
                &mut scratch.buffers,
                &mut scratch.skipped,
                &mut counts,
            );
        }
    }
    if hecs_scene_graph::change_marks_wanted() {
        mark_sampled(world, &mut scratch.marks);
    }
    let mut report = SampleReport {
        tracks_sampled: counts.tracks,
        nodes_written: counts.nodes,
        events: Vec::new(),
    };
    // Missing nodes come grouped by player (query order): unbind each, and
    // re-index a player after the last of its run (once per player).
    let missing = &scratch.skipped.missing;
    for (i, &(player, node)) in missing.iter().enumerate() {
        report
            .events
            .push(SampleEvent::TargetMissing { player, node });
        // The node may still exist without its LocalTransform: release it.
        release_claim(world, player, node);
        if let Ok(mut p) = world.get::<&mut AnimationPlayer>(player) {
            for s in &mut p.states {
                for t in &mut s.targets {
                    if *t == Some(node) {
                        *t = None;
                    }
                }
            }
            if missing.get(i + 1).is_none_or(|&(next, _)| next != player) {
                p.reindex();
            }
        }
    }
    for &(player, state, clip) in &scratch.skipped.removed {
        report.events.push(SampleEvent::ClipRemoved {
            player,
            state,
            clip,
        });
        unbind_clip(world, player, state);
    }
    report
}

/// Marks the nodes of every player with an enabled state for tracked
/// transform caches (`TransformCache::track_changes`).
fn mark_sampled(world: &mut World, marks: &mut Vec<Entity>) {
    marks.clear();
    for player in world.query_mut::<&AnimationPlayer>() {
        if player.states.iter().any(|s| s.enabled) {
            marks.extend_from_slice(&player.targets);
        }
    }
    hecs_scene_graph::mark_changed_all(world, marks);
}

/// Samples one player's enabled states into its nodes (see
/// [`sample_animations`]); identical arithmetic whatever `nodes` is, which
/// is what makes the parallel path give the same bits.
pub(crate) fn sample_player<A: NodeAccess>(
    entity: Entity,
    player: &mut AnimationPlayer,
    library: &ClipLibrary,
    nodes: &mut A,
    buffers: &mut Buffers,
    skipped: &mut Skipped,
    counts: &mut Counts,
) {
    buffers.order.clear();
    for (i, s) in player.states.iter().enumerate() {
        if !s.enabled {
            continue;
        }
        if library.get(s.clip).is_none() {
            skipped.removed.push((entity, s.id, s.clip));
            continue;
        }
        buffers.order.push(i);
    }
    let sink = Sink {
        entity,
        nodes,
        skipped,
        counts,
    };
    match buffers.order[..] {
        [] => {}
        [only] => sample_one_state(player, only, library, sink),
        _ => sample_states(player, library, buffers, sink),
    }
}

/// Where a player's samples go: its nodes, and what it reports.
struct Sink<'a, A> {
    entity: Entity,
    nodes: &'a mut A,
    skipped: &'a mut Skipped,
    counts: &'a mut Counts,
}

impl<A: NodeAccess> Sink<'_, A> {
    /// Sets the channels `sample` has on node `node` (slot `slot`).
    #[inline(always)]
    fn set(&mut self, slot: u32, node: Entity, sample: &TrackSample) {
        let Some((local, _)) = self.nodes.node(slot, node) else {
            self.skipped.missing.push((self.entity, node));
            return;
        };
        if let Some(v) = sample.translation {
            local.translation = v;
        }
        if let Some(v) = sample.rotation {
            local.rotation = v;
        }
        if let Some(v) = sample.scale {
            local.scale = v;
        }
        self.counts.nodes += 1;
    }

    /// Writes what `a` holds into node `node` (the player's slot `slot`).
    #[inline(always)]
    fn write(&mut self, slot: u32, node: Entity, a: &Acc) {
        let Some((local, initial)) = self.nodes.node(slot, node) else {
            self.skipped.missing.push((self.entity, node));
            return;
        };
        if a.apply(local, || initial.map_or(LocalTransform::IDENTITY, |i| i.0)) {
            self.counts.nodes += 1;
        }
    }
}

/// The sample of `track` at the state's time (`shared`: the segment all
/// its channels share, if they do).
#[inline(always)]
fn sample_at(
    track: &crate::Track,
    shared: Option<Segment>,
    t: f32,
    end: ClipEnd,
    cursors: &mut [u32; 3],
) -> TrackSample {
    match shared {
        Some(seg) => sample_track_at(track, seg),
        None => sample_track(track, t, end, cursors),
    }
}

/// One enabled state (the usual case): each node's accumulator lives only
/// while its track is written, with the arithmetic of several states and
/// no buffer.
fn sample_one_state<A: NodeAccess>(
    player: &mut AnimationPlayer,
    only: usize,
    library: &ClipLibrary,
    mut sink: Sink<'_, A>,
) {
    let average = player.blend == BlendMode::Average;
    let s = &mut player.states[only];
    let Some(clip) = library.get(s.clip) else {
        return;
    };
    let t = s.playback.time();
    // Divided by its own sum under `Average`: at most 1.
    let w = s.playback.weight;
    let w = if average && w > 1.0 { 1.0 } else { w };
    let end = clip.end(s.mode);
    let shared = shared_segment(clip, t, end, &mut s.cursors);
    let full_weight_absolute = s.mode == ApplyMode::Absolute && w == 1.0;
    let tracks = clip.tracks().iter().zip(&s.targets).zip(&s.slots);
    for (((track, target), &slot), cursors) in tracks.zip(&mut s.cursors) {
        let Some(node) = *target else { continue };
        let sample = sample_at(track, shared, t, end, cursors);
        sink.counts.tracks += 1;
        if full_weight_absolute {
            // Σ wᵢ vᵢ + (1 − Σ wᵢ) · rest with one weight of 1 is the
            // sample itself: written as it is, without the sums.
            sink.set(slot, node, &sample);
        } else {
            let mut a = Acc::default();
            let spherical = track.rotation_mode() == RotationMode::Slerp;
            a.add(&sample, s.mode, [w; 3], spherical);
            sink.write(slot, node, &a);
        }
    }
}

/// Several enabled states: accumulated per node slot in enable order,
/// then written once.
fn sample_states<A: NodeAccess>(
    player: &mut AnimationPlayer,
    library: &ClipLibrary,
    buffers: &mut Buffers,
    mut sink: Sink<'_, A>,
) {
    let order = &mut buffers.order;
    order.sort_by_key(|&i| player.states[i].enable_stamp);
    buffers.acc.clear();
    buffers.acc.resize(player.targets.len(), Acc::default());
    let acc = &mut buffers.acc;
    let average = player.blend == BlendMode::Average;
    if average {
        weight_sums(player, order, library, acc);
    }
    let norm = |sum: f32, w: f32| if average && sum > 1.0 { w / sum } else { w };
    for &i in order.iter() {
        let s = &mut player.states[i];
        let Some(clip) = library.get(s.clip) else {
            continue;
        };
        let (t, w, end) = (s.playback.time(), s.playback.weight, clip.end(s.mode));
        let shared = shared_segment(clip, t, end, &mut s.cursors);
        let tracks = clip.tracks().iter().zip(&s.slots);
        for ((track, &slot), cursors) in tracks.zip(&mut s.cursors) {
            let Some(a) = acc.get_mut(slot as usize) else {
                continue;
            };
            let sample = sample_at(track, shared, t, end, cursors);
            sink.counts.tracks += 1;
            let sums = &a.sums[sums_base(s.mode)..];
            let w = [norm(sums[0], w), norm(sums[1], w), norm(sums[2], w)];
            a.add(
                &sample,
                s.mode,
                w,
                track.rotation_mode() == RotationMode::Slerp,
            );
        }
    }
    for (slot, (a, &node)) in acc.iter().zip(&player.targets).enumerate() {
        if a.relative || a.present.contains(&true) {
            sink.write(slot as u32, node, a);
        }
    }
}

/// Where a state's mode keeps its channels' weight sums in [`Acc::sums`].
fn sums_base(mode: ApplyMode) -> usize {
    match mode {
        ApplyMode::Absolute => 0,
        ApplyMode::Relative => 3,
    }
}

/// Each node slot's weight sum per mode and channel, over the states in
/// `order` (for `BlendMode::Average`).
fn weight_sums(player: &AnimationPlayer, order: &[usize], library: &ClipLibrary, acc: &mut [Acc]) {
    for &i in order {
        let s = &player.states[i];
        let Some(clip) = library.get(s.clip) else {
            continue;
        };
        let w = s.playback.weight;
        for (track, &slot) in clip.tracks().iter().zip(&s.slots) {
            let Some(a) = acc.get_mut(slot as usize) else {
                continue;
            };
            let present = [
                track.translation().is_some(),
                track.rotation().is_some(),
                track.scale().is_some(),
            ];
            let sums = &mut a.sums[sums_base(s.mode)..];
            for (sum, present) in sums.iter_mut().zip(present) {
                if present {
                    *sum += w;
                }
            }
        }
    }
}
