use hecs::World;
use hecs_scene_animation::{
    AnimationEvent, ClipLibrary, SampleReport, SampleScratch, StaleClaimWatch, advance_players,
    release_stale_claims, sample_animations,
};
use hecs_scene_graph::{
    BoundsCache, BoundsStats, Frustum, PropagationStats, QueryError, RenderItem, TrackingReport,
    TransformCache, propagate_transforms, track_targets, update_bounds,
};
use std::time::{Duration, Instant};

/// Everything the per-frame systems keep across frames for one `World`:
/// the clip library, the propagation cache, the world bounds (which the
/// queries read), sampling buffers and the events of the last frame.
///
/// # Examples
///
/// A game loop with the user's own systems around the scene's:
///
/// ```
/// use glam::Vec3;
/// use hecs_scene::prelude::*;
///
/// # fn player_input(_: &mut hecs::World) {}
/// # fn render(_: &hecs::World) {}
/// let mut world = hecs::World::new();
/// let mut scene = Scene::new();
/// let hips = world.spawn_node(LocalTransform::IDENTITY);
/// world.insert_one(hips, Name::from("hips"))?;
/// let clip = scene.clips.add(
///     Clip::builder("bob", 1.0)
///         .translation("hips", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::Y)])
///         .build()?,
/// );
/// let player = world.spawn(());
/// bind_clip(&mut world, player, &scene.clips, clip, &Binding::Names { root: hips }, ApplyMode::Absolute)?;
///
/// for _frame in 0..3 {
///     player_input(&mut world);          // your systems: write LocalTransform, edit players
///     scene.update(&mut world, 1.0 / 60.0); // advance → sample → propagate → track → bounds
///     render(&world);                    // read WorldTransform
/// }
/// let y = world.get::<&WorldTransform>(hips)?.translation.y;
/// assert!((y - 3.0 / 60.0).abs() < 1e-5);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Default)]
pub struct Scene {
    /// The clips every player plays.
    pub clips: ClipLibrary,
    cache: TransformCache,
    bounds: BoundsCache,
    scratch: SampleScratch,
    events: Vec<AnimationEvent>,
    claims: StaleClaimWatch,
}

/// What one [`Scene::update`] did.
///
/// # Examples
///
/// ```
/// use hecs_scene::prelude::*;
///
/// let mut world = hecs::World::new();
/// world.spawn_node(LocalTransform::IDENTITY);
/// let report = Scene::new().update(&mut world, 1.0 / 60.0);
/// assert_eq!(report.propagation.nodes, 1);
/// assert_eq!(report.sampling.tracks_sampled, 0);
/// assert!(report.tracking.lost.is_empty());
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct FrameReport {
    /// The sampling pass: tracks sampled, nodes written, what was skipped.
    pub sampling: SampleReport,
    /// The propagation pass.
    pub propagation: PropagationStats,
    /// Claims of despawned players released this frame.
    pub stale_claims_released: usize,
    /// The auto-tracking pass, with the nodes that lost their target.
    pub tracking: TrackingReport,
    /// The bounds pass.
    pub bounds: BoundsStats,
    /// How long each phase took.
    pub times: PhaseTimes,
}

/// The wall-clock time of each phase of one [`Scene::update`].
///
/// # Examples
///
/// ```
/// use hecs_scene::prelude::*;
///
/// let mut world = hecs::World::new();
/// world.spawn_node(LocalTransform::IDENTITY);
/// let t = Scene::new().update(&mut world, 1.0 / 60.0).times;
/// let total = t.advance + t.sample + t.propagate + t.track + t.bounds;
/// assert!(total >= t.propagate);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct PhaseTimes {
    /// The stale-claim sweep and [`advance_players`].
    pub advance: Duration,
    /// [`sample_animations`].
    pub sample: Duration,
    /// [`propagate_transforms`].
    pub propagate: Duration,
    /// [`track_targets`].
    pub track: Duration,
    /// [`update_bounds`].
    pub bounds: Duration,
}

/// Runs `f` and returns its result and how long it took.
fn timed<T>(f: impl FnOnce() -> T) -> (T, Duration) {
    let start = Instant::now();
    let out = f();
    (out, start.elapsed())
}

impl Scene {
    /// An empty scene state.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::Scene;
    ///
    /// let scene = Scene::new();
    /// assert!(scene.clips.is_empty());
    /// assert!(scene.events().is_empty());
    /// ```
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Runs one frame of the scene systems, in this order:
    ///
    /// 1. [`release_stale_claims`], only when a player appeared,
    ///    disappeared or was (re)bound since the last frame
    ///    ([`StaleClaimWatch`](hecs_scene_animation::StaleClaimWatch));
    /// 2. [`advance_players`] by `dt` (markers and ends go to
    ///    [`events`](Self::events));
    /// 3. [`sample_animations`] into `LocalTransform`;
    /// 4. [`propagate_transforms`] into `WorldTransform`;
    /// 5. [`track_targets`]: auto-tracking nodes turn to their targets, and
    ///    their subtrees are brought up to date;
    /// 6. [`update_bounds`]: the world boxes of nodes and objects, which
    ///    [`bounds`](Self::bounds) answers queries from.
    ///
    /// After it, world transforms and world bounds are those of this frame
    /// (docs/SEMANTICS.md §5, §7).
    ///
    /// # Ordering
    ///
    /// Run your systems that write `LocalTransform` or edit players before
    /// it, and those that read `WorldTransform` after it.
    ///
    /// # Threads
    ///
    /// With the `parallel` feature (on by default), sampling and
    /// propagation split their work over rayon's *current* pool when it has
    /// more than one thread and the scene is large enough (see
    /// [`set_min_parallel_nodes`](Self::set_min_parallel_nodes)): the
    /// global pool, or the pool whose
    /// [`install`](https://docs.rs/rayon/latest/rayon/struct.ThreadPool.html#method.install)
    /// the call runs in. The results are the same bits whatever the number
    /// of threads. Run it inside a one-thread pool (or build without the
    /// feature) to keep everything on the calling thread.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// let child = world.spawn_child(root, LocalTransform::from_translation(Vec3::Y))?;
    /// let mut scene = Scene::new();
    /// let report = scene.update(&mut world, 1.0 / 60.0);
    /// assert_eq!(report.propagation.nodes, 2);
    /// assert_eq!(world.get::<&WorldTransform>(child)?.translation, Vec3::new(1.0, 1.0, 0.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn update(&mut self, world: &mut World, dt: f32) -> FrameReport {
        let (stale_claims_released, advance) = timed(|| self.advance(world, dt));
        let (sampling, sample) = timed(|| self.sample(world));
        let (propagation, propagate) = timed(|| self.propagate(world));
        let (tracking, track) = timed(|| self.track(world));
        let (bounds, bounds_time) = timed(|| self.update_bounds(world));
        FrameReport {
            sampling,
            propagation,
            stale_claims_released,
            tracking,
            bounds,
            times: PhaseTimes {
                advance,
                sample,
                propagate,
                track,
                bounds: bounds_time,
            },
        }
    }

    /// Step 5 of [`update`](Self::update): [`track_targets`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let eye = world.spawn_node(LocalTransform::IDENTITY);
    /// let target = world.spawn_node(LocalTransform::from_translation(Vec3::new(0.0, 0.0, -5.0)));
    /// world.node_mut(eye)?.set_auto_tracking(Some(target), Vec3::NEG_Z, Vec3::ZERO)?;
    /// let mut scene = Scene::new();
    /// scene.propagate(&mut world);
    /// let report = scene.track(&mut world);
    /// assert_eq!(report.tracked, 1);
    /// assert!(report.lost.is_empty());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn track(&mut self, world: &mut World) -> TrackingReport {
        track_targets(world, &mut self.cache)
    }

    /// Step 6 of [`update`](Self::update): [`update_bounds`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// let object = world.spawn((LocalBounds(Aabb::new(Vec3::splat(-1.0), Vec3::ONE)?),));
    /// world.attach_object(node, object)?;
    /// let mut scene = Scene::new();
    /// scene.propagate(&mut world);
    /// let stats = scene.update_bounds(&world);
    /// assert_eq!((stats.nodes, stats.objects), (1, 1));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn update_bounds(&mut self, world: &World) -> BoundsStats {
        update_bounds(world, &self.cache, &mut self.bounds)
    }

    /// The world bounds of the last frame, and the queries over them (box,
    /// sphere, ray, frustum).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// let object = world.spawn((LocalBounds(Aabb::new(Vec3::splat(-1.0), Vec3::ONE)?),));
    /// world.attach_object(node, object)?;
    /// let mut scene = Scene::new();
    /// scene.update(&mut world, 0.0);
    /// let b = scene.bounds().node_bounds(node).expect("a box");
    /// assert_eq!((b.min(), b.max()), (Vec3::new(0.0, -1.0, -1.0), Vec3::new(2.0, 1.0, 1.0)));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn bounds(&self) -> &BoundsCache {
        &self.bounds
    }

    /// The render list of the last frame: the visible objects `frustum`
    /// sees, with their world matrices ([`BoundsCache::query_frustum`] with
    /// this scene's transform cache). `out` is cleared first.
    ///
    /// # Errors
    ///
    /// [`QueryError::Stale`] after a [`propagate`](Self::propagate) that
    /// [`update_bounds`](Self::update_bounds) has not followed.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let near = world.spawn_node(LocalTransform::from_translation(Vec3::new(0.0, 0.0, -5.0)));
    /// let behind = world.spawn_node(LocalTransform::from_translation(Vec3::new(0.0, 0.0, 5.0)));
    /// let unit = LocalBounds(Aabb::new(Vec3::splat(-0.5), Vec3::splat(0.5))?);
    /// let (a, b) = (world.spawn((unit,)), world.spawn((unit,)));
    /// world.attach_object(near, a)?;
    /// world.attach_object(behind, b)?;
    /// let mut scene = Scene::new();
    /// scene.update(&mut world, 0.0);
    /// // A camera at the origin looking down −Z.
    /// let proj = glam::camera::rh::proj::directx::perspective(1.0, 1.0, 0.1, 100.0);
    /// let view = glam::camera::rh::view::look_at_mat4(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y);
    /// let frustum = Frustum::from_view_projection(proj * view)?;
    /// let mut list = Vec::new();
    /// scene.render_list(&frustum, u32::MAX, &mut list)?;
    /// assert_eq!(list.iter().map(|i| i.object).collect::<Vec<_>>(), [a]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn render_list(
        &self,
        frustum: &Frustum,
        mask: u32,
        out: &mut Vec<RenderItem>,
    ) -> Result<(), QueryError> {
        self.bounds.query_frustum(&self.cache, frustum, mask, out)
    }

    /// Sets how many nodes sampling (bound nodes) and propagation (all
    /// nodes) need before they split their work over the current thread
    /// pool; `0` splits whenever the pool has several threads. The default
    /// is [`DEFAULT_MIN_PARALLEL_NODES`](crate::DEFAULT_MIN_PARALLEL_NODES)
    /// (8,192) for both.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// for _ in 0..4 {
    ///     world.spawn_node(LocalTransform::IDENTITY);
    /// }
    /// let mut scene = Scene::new();
    /// scene.set_min_parallel_nodes(1_000);
    /// scene.update(&mut world, 0.0);
    /// // 4 nodes are below the threshold: one task, on the calling thread.
    /// assert_eq!(scene.last_pass_tasks().1, 1);
    /// ```
    pub fn set_min_parallel_nodes(&mut self, nodes: usize) {
        self.scratch.set_min_parallel_nodes(nodes);
        self.cache.set_min_parallel_nodes(nodes);
    }

    /// How many parallel tasks the last sampling and propagation passes
    /// were split into (1: on the calling thread). For diagnostics.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// world.spawn_node(LocalTransform::IDENTITY);
    /// let mut scene = Scene::new();
    /// scene.update(&mut world, 0.0);
    /// assert_eq!(scene.last_pass_tasks(), (1, 1));
    /// ```
    #[must_use]
    pub fn last_pass_tasks(&self) -> (usize, usize) {
        (self.scratch.last_pass_tasks(), self.cache.last_pass_tasks())
    }

    /// Steps 1 and 2 of [`update`](Self::update): sweeps stale claims if
    /// the players changed (returns how many), then advances the players.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene::animation::{ApplyMode, Binding, Interpolation};
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut scene = Scene::new();
    /// let clip = Clip::builder("move", 1.0)
    ///     .translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)])
    ///     .build()?;
    /// let clip = scene.clips.add(clip);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &scene.clips, clip, &Binding::Entities(vec![node]), ApplyMode::Absolute)?;
    /// assert_eq!(scene.advance(&mut world, 0.25), 0); // no stale claims to release
    /// let time = world.get::<&AnimationPlayer>(player)?.state(state).map(|s| s.playback.time());
    /// assert_eq!(time, Some(0.25));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn advance(&mut self, world: &mut World, dt: f32) -> usize {
        let released = if self.claims.changed(world) {
            release_stale_claims(world)
        } else {
            0
        };
        self.events.clear();
        advance_players(world, &self.clips, dt, &mut self.events);
        released
    }

    /// Step 3 of [`update`](Self::update): samples into `LocalTransform`.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene::animation::{ApplyMode, Binding, Interpolation};
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut scene = Scene::new();
    /// let clip = Clip::builder("move", 1.0)
    ///     .translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)])
    ///     .build()?;
    /// let clip = scene.clips.add(clip);
    /// let player = world.spawn(());
    /// bind_clip(&mut world, player, &scene.clips, clip, &Binding::Entities(vec![node]), ApplyMode::Absolute)?;
    /// scene.advance(&mut world, 0.5);
    /// let report = scene.sample(&mut world);
    /// assert_eq!(report.nodes_written, 1);
    /// assert_eq!(world.get::<&LocalTransform>(node)?.translation, Vec3::new(0.5, 0.0, 0.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn sample(&mut self, world: &mut World) -> SampleReport {
        sample_animations(world, &self.clips, &mut self.scratch)
    }

    /// Step 4 of [`update`](Self::update): propagates world transforms.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::from_translation(Vec3::Y));
    /// let child = world.spawn_child(root, LocalTransform::from_translation(Vec3::Y))?;
    /// let mut scene = Scene::new();
    /// assert_eq!(scene.propagate(&mut world).nodes, 2);
    /// assert_eq!(world.get::<&WorldTransform>(child)?.translation, Vec3::new(0.0, 2.0, 0.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn propagate(&mut self, world: &mut World) -> PropagationStats {
        propagate_transforms(world, &mut self.cache)
    }

    /// The markers crossed and ends reached in the last [`update`](Self::update).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene::animation::{AnimationEvent, ApplyMode, Binding, Interpolation};
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut scene = Scene::new();
    /// let clip = Clip::builder("step", 1.0)
    ///     .translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)])
    ///     .marker("footstep", 0.5)
    ///     .build()?;
    /// let clip = scene.clips.add(clip);
    /// let player = world.spawn(());
    /// bind_clip(&mut world, player, &scene.clips, clip, &Binding::Entities(vec![node]), ApplyMode::Absolute)?;
    /// scene.update(&mut world, 0.75);
    /// let crossed: Vec<&str> = scene.events().iter().filter_map(|e| match e {
    ///     AnimationEvent::Marker { hit, .. } => Some(hit.name.as_str()),
    ///     _ => None,
    /// }).collect();
    /// assert_eq!(crossed, ["footstep"]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn events(&self) -> &[AnimationEvent] {
        &self.events
    }

    /// See [`TransformCache::trust_world_transforms`]: `true` (the
    /// default) skips the per-node compare of world transforms (which
    /// costs a third of a static frame; then call
    /// [`clear_cache`](Self::clear_cache) after `spawn_at` on a node's
    /// handle, `World::clear` being seen by itself); `false` keeps it, for
    /// a game that writes `WorldTransform` by hand.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// let mut scene = Scene::new();
    /// scene.trust_world_transforms(false); // a game that writes WorldTransform by hand
    /// scene.update(&mut world, 0.0);
    /// world.get::<&mut WorldTransform>(node)?.translation = Vec3::splat(9.0);
    /// scene.update(&mut world, 0.0); // the comparing pass puts it right
    /// assert_eq!(world.get::<&WorldTransform>(node)?.translation, Vec3::X);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn trust_world_transforms(&mut self, trust: bool) {
        self.cache.trust_world_transforms(trust);
    }

    /// See [`TransformCache::track_changes`]: in tracked mode (off by
    /// default) a frame's propagation costs what the marked writes reach,
    /// not a compare of every node; the node operations, hierarchy edits
    /// and this scene's animation mark what they write, and a plain-query
    /// write of `LocalTransform` must be marked with
    /// [`mark_changed`](crate::mark_changed).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut scene = Scene::new();
    /// scene.track_changes(true);
    /// scene.update(&mut world, 0.0);
    /// world.get::<&mut LocalTransform>(node)?.translation = Vec3::X; // a plain write…
    /// mark_changed(&mut world, node); // …marked
    /// scene.update(&mut world, 0.0);
    /// assert_eq!(world.get::<&WorldTransform>(node)?.translation, Vec3::X);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn track_changes(&mut self, on: bool) {
        self.cache.track_changes(on);
    }

    /// See [`TransformCache::set_verify_interval`].
    ///
    /// # Examples
    ///
    /// ```
    /// use std::num::NonZeroU32;
    /// use glam::Vec3;
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut scene = Scene::new();
    /// scene.track_changes(true);
    /// scene.set_verify_interval(NonZeroU32::new(1)); // compare every pass
    /// scene.update(&mut world, 0.0);
    /// world.get::<&mut LocalTransform>(node)?.translation = Vec3::X; // not marked
    /// let report = scene.update(&mut world, 0.0);
    /// assert_eq!(report.propagation.unmarked, 1);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_verify_interval(&mut self, passes: Option<std::num::NonZeroU32>) {
        self.cache.set_verify_interval(passes);
    }

    /// Forgets the propagation cache: the next update recomputes every
    /// node.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// world.spawn_node(LocalTransform::IDENTITY);
    /// let mut scene = Scene::new();
    /// scene.update(&mut world, 0.0);
    /// scene.clear_cache();
    /// assert!(scene.update(&mut world, 0.0).propagation.rebuilt);
    /// ```
    pub fn clear_cache(&mut self) {
        self.cache.clear();
    }

    /// The propagation cache (its flat topology, for inspection).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::prelude::*;
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::IDENTITY);
    /// world.spawn_child(root, LocalTransform::IDENTITY)?;
    /// let mut scene = Scene::new();
    /// scene.update(&mut world, 0.0);
    /// assert_eq!(scene.propagate_cache().topology().len(), 2);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn propagate_cache(&self) -> &TransformCache {
        &self.cache
    }
}
