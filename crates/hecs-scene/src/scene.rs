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
    pub fn track(&mut self, world: &mut World) -> TrackingReport {
        track_targets(world, &mut self.cache)
    }

    /// Step 6 of [`update`](Self::update): [`update_bounds`].
    pub fn update_bounds(&mut self, world: &World) -> BoundsStats {
        update_bounds(world, &self.cache, &mut self.bounds)
    }

    /// The world bounds of the last frame, and the queries over them (box,
    /// sphere, ray, frustum).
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
    pub fn set_min_parallel_nodes(&mut self, nodes: usize) {
        self.scratch.set_min_parallel_nodes(nodes);
        self.cache.set_min_parallel_nodes(nodes);
    }

    /// How many parallel tasks the last sampling and propagation passes
    /// were split into (1: on the calling thread). For diagnostics.
    #[must_use]
    pub fn last_pass_tasks(&self) -> (usize, usize) {
        (self.scratch.last_pass_tasks(), self.cache.last_pass_tasks())
    }

    /// Steps 1 and 2 of [`update`](Self::update): sweeps stale claims if
    /// the players changed (returns how many), then advances the players.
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
    pub fn sample(&mut self, world: &mut World) -> SampleReport {
        sample_animations(world, &self.clips, &mut self.scratch)
    }

    /// Step 4 of [`update`](Self::update): propagates world transforms.
    pub fn propagate(&mut self, world: &mut World) -> PropagationStats {
        propagate_transforms(world, &mut self.cache)
    }

    /// The markers crossed and ends reached in the last [`update`](Self::update).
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
    pub fn trust_world_transforms(&mut self, trust: bool) {
        self.cache.trust_world_transforms(trust);
    }

    /// See [`TransformCache::track_changes`]: in tracked mode (off by
    /// default) a frame's propagation costs what the marked writes reach,
    /// not a compare of every node; the node operations, hierarchy edits
    /// and this scene's animation mark what they write, and a plain-query
    /// write of `LocalTransform` must be marked with
    /// [`mark_changed`](crate::mark_changed).
    pub fn track_changes(&mut self, on: bool) {
        self.cache.track_changes(on);
    }

    /// See [`TransformCache::set_verify_interval`].
    pub fn set_verify_interval(&mut self, passes: Option<std::num::NonZeroU32>) {
        self.cache.set_verify_interval(passes);
    }

    /// Forgets the propagation cache: the next update recomputes every
    /// node.
    pub fn clear_cache(&mut self) {
        self.cache.clear();
    }

    /// The propagation cache (its flat topology, for inspection).
    #[must_use]
    pub fn propagate_cache(&self) -> &TransformCache {
        &self.cache
    }
}
