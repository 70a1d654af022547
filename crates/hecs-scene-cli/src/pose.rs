//! A loaded file brought to a clip time, the way `sample`, `query`,
//! `inspect` and `plot --scene` see it: sample (with an animation), then
//! propagate → auto-track → bounds (docs/SEMANTICS.md §7), every time from
//! the state as loaded.

use crate::Failure;
use crate::load::Loaded;
use hecs::Entity;
use hecs_scene::animation::{AnimationPlayer, LoopMode, SampleScratch, StateId, sample_animations};
use hecs_scene::{
    Aabb, BoundsCache, LocalTransform, TransformCache, propagate_transforms, track_targets,
    update_bounds,
};
use serde::Serialize;
use std::path::Path;

/// How a clip is played (as `sample` plays it).
#[derive(Clone, Copy)]
pub(crate) struct Playback {
    pub(crate) time: f32,
    pub(crate) weight: f32,
    pub(crate) no_loop: bool,
}

impl Playback {
    /// Time `time`, weight 1, looping.
    pub(crate) fn at(time: f32) -> Self {
        Self {
            time,
            weight: 1.0,
            no_loop: false,
        }
    }
}

/// A loaded file's pose at clip times.
pub(crate) struct Pose {
    /// The player and clip state of `--animation`.
    binding: Option<(Entity, StateId)>,
    /// Every node's local transform as loaded, restored before each time
    /// (auto-tracking rewrites trackers' rotations; a tracker without a
    /// fixed yaw axis depends on its previous orientation).
    initial: Vec<(Entity, LocalTransform)>,
    scratch: SampleScratch,
    cache: TransformCache,
    bounds: BoundsCache,
}

impl Pose {
    /// Snapshots the loaded state and binds animation `animation` (a name
    /// or an index), if given.
    pub(crate) fn new(
        loaded: &mut Loaded,
        animation: Option<&str>,
        file: &Path,
    ) -> Result<Self, Failure> {
        let initial = loaded
            .world
            .query_mut::<(Entity, &LocalTransform)>()
            .into_iter()
            .map(|(e, l)| (e, *l))
            .collect();
        let mut binding = None;
        if let Some(key) = animation {
            let a = &loaded.animations[loaded.find_animation(key, file)?];
            let player = loaded.world.spawn(());
            let state = a
                .play(&mut loaded.world, &loaded.library, player)
                .map_err(|e| Failure::input(format!("{}: {e}", file.display())))?;
            binding = Some((player, state));
        }
        Ok(Self {
            binding,
            initial,
            scratch: SampleScratch::new(),
            cache: TransformCache::new(),
            bounds: BoundsCache::new(),
        })
    }

    /// Brings the world to `playback` from the state as loaded: restores
    /// every local transform, samples the clip (if one is bound), then runs
    /// propagate → track → bounds on fresh caches. World transforms and
    /// [`bounds`](Self::bounds) are then those of that time, whatever the
    /// times before.
    pub(crate) fn at(
        &mut self,
        loaded: &mut Loaded,
        playback: Playback,
        file: &Path,
    ) -> Result<(), Failure> {
        for (e, l) in &self.initial {
            if let Ok(mut local) = loaded.world.get::<&mut LocalTransform>(*e) {
                *local = *l;
            }
        }
        if let Some((player, state)) = self.binding {
            if let Ok(mut p) = loaded.world.get::<&mut AnimationPlayer>(player)
                && let Some(s) = p.state_mut(state)
            {
                s.playback.loop_mode = if playback.no_loop {
                    LoopMode::Once
                } else {
                    LoopMode::Loop
                };
                s.playback.weight = playback.weight;
                s.playback.set_time(playback.time);
            }
            let report = sample_animations(&mut loaded.world, &loaded.library, &mut self.scratch);
            if let Some(event) = report.events.first() {
                return Err(Failure::input(format!("{}: {event:?}", file.display())));
            }
        }
        // Fresh caches: each time is computed from the loaded state alone.
        self.cache = TransformCache::new();
        let cache = &mut self.cache;
        propagate_transforms(&mut loaded.world, cache);
        let tracking = track_targets(&mut loaded.world, cache);
        if let Some((node, _)) = tracking.lost.first() {
            // A loaded file's targets are checked nodes: this cannot happen.
            let index = loaded.node_indices().get(node).copied();
            return Err(Failure::input(format!(
                "{}: node {} lost its tracking target",
                file.display(),
                index.map_or_else(|| "?".to_owned(), |i| loaded.node_label(i))
            )));
        }
        self.bounds = BoundsCache::new();
        update_bounds(&loaded.world, cache, &mut self.bounds);
        Ok(())
    }

    /// The world bounds of the last [`at`](Self::at).
    pub(crate) fn bounds(&self) -> &BoundsCache {
        &self.bounds
    }

    /// The transforms of the last [`at`](Self::at), which the bounds are
    /// for.
    pub(crate) fn transforms(&self) -> &TransformCache {
        &self.cache
    }
}

/// A box as JSON: `{"min": [x, y, z], "max": [x, y, z]}`.
#[derive(Serialize)]
pub(crate) struct BoxJson {
    min: [f32; 3],
    max: [f32; 3],
}

impl From<Aabb> for BoxJson {
    fn from(b: Aabb) -> Self {
        Self {
            min: b.min().to_array(),
            max: b.max().to_array(),
        }
    }
}
