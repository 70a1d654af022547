//! Soak (docs/RELIABILITY.md, "Soak"): a 10,000-node animated scene
//! under random edits every frame, through `Scene::update`, for many
//! frames. Checked every `CHECK_EVERY` frames and at the end: the heap in
//! use stays flat after the warm-up, the nodes rotated every frame through
//! the node API keep unit quaternions, `validate` finds nothing, and at the
//! end the world transforms equal a fresh cache's recomputation to the bit.
//!
//! CI runs a short slice (`a_short_soak_stays_sound`); the long run is
//! `SOAK_FRAMES=1000000 cargo test --release -p hecs-scene-tests --test
//! soak -- --ignored --nocapture`, on the default and the tracked cache
//! (`SOAK_TRACKED=1`).

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::animation::AnimationPlayer;
use hecs_scene::fixtures::{FlatHierarchy, humanoid_parents, setup_animated};
use hecs_scene::{
    Aabb, HierarchyError, LocalBounds, LocalTransform, Scene, SceneGraphExt, TransformCache,
    TransformSpace, mark_changed, propagate_transforms, validate,
};
use hecs_scene_tests::{Rng, world_transform_bits};
use stats_alloc::{INSTRUMENTED_SYSTEM, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Rigs of 68 joints: 9,996 nodes, with the turrets 10,016.
const RIGS: usize = 147;
/// Nodes that are not animated, rotated every frame through `NodeMut`.
const TURRETS: usize = 20;
/// Projectiles alive at most (spawned as children of turrets, each with a
/// boxed object).
const MAX_PROJECTILES: usize = 50;
const CHECK_EVERY: usize = 5_000;
/// Joints the tag is moved on and off.
const TAGGED: usize = 32;
/// Frames after which the heap is taken as warm.
const WARM: usize = 1_000;

/// An unrelated component, moved on and off joints.
struct Tag;

/// Bytes allocated and not freed, process-wide (`stats_alloc` counts a
/// reallocation's growth as allocated and its shrinking as freed).
fn live_heap() -> isize {
    let s = GLOBAL.stats();
    s.bytes_allocated as isize - s.bytes_deallocated as isize
}

struct Soak {
    world: World,
    scene: Scene,
    joints: Vec<Entity>,
    turrets: Vec<Entity>,
    players: Vec<Entity>,
    projectiles: std::collections::VecDeque<Entity>,
    rng: Rng,
    tracked: bool,
}

impl Soak {
    fn new(tracked: bool) -> Self {
        let mut world = World::new();
        let plan = FlatHierarchy::from_parents(humanoid_parents(RIGS));
        let joints = plan.spawn(&mut world);
        let mut scene = Scene::new();
        scene.track_changes(tracked);
        let players = setup_animated(&mut world, &mut scene.clips, &joints).expect("binds");
        let turrets = (0..TURRETS)
            .map(|i| world.spawn_node(LocalTransform::from_translation(Vec3::X * i as f32)))
            .collect();
        Self {
            world,
            scene,
            joints,
            turrets,
            players,
            projectiles: std::collections::VecDeque::new(),
            rng: Rng::new(0x50a4),
            tracked,
        }
    }

    /// One frame: the edits, then `Scene::update`.
    fn frame(&mut self, frame: usize) {
        let spaces = [
            TransformSpace::Local,
            TransformSpace::Parent,
            TransformSpace::World,
        ];
        for (i, &t) in self.turrets.iter().enumerate() {
            let space = spaces[(frame + i) % 3];
            let mut node = self.world.node_mut(t).expect("a turret is a node");
            node.yaw(0.013, space).expect("finite");
            node.pitch(-0.007, space).expect("finite");
            node.roll(0.003, space).expect("finite");
        }
        // A game system's plain write (marked, for a tracked cache).
        let t = self.turrets[self.rng.below(TURRETS)];
        if let Ok(mut local) = self.world.get::<&mut LocalTransform>(t) {
            local.translation.y = self.rng.range(-1.0, 1.0);
        }
        if self.tracked {
            mark_changed(&mut self.world, t);
        }
        if frame.is_multiple_of(7) {
            self.fire();
        }
        if frame.is_multiple_of(13) {
            self.reparent_turret();
        }
        if frame.is_multiple_of(101) {
            // Among a few joints, so that the tagged archetype's storage
            // stops growing (hecs keeps a column's capacity).
            let j = self.joints[self.rng.below(TAGGED) * 301];
            if self.world.get::<&Tag>(j).is_ok() {
                self.world.remove_one::<Tag>(j).expect("tagged");
            } else {
                self.world.insert_one(j, Tag).expect("alive");
            }
        }
        if frame.is_multiple_of(997) {
            self.toggle_player();
        }
        let dt = if frame.is_multiple_of(50) {
            0.0
        } else {
            1.0 / 60.0
        };
        let report = self.scene.update(&mut self.world, dt);
        if report.propagation.non_finite > 0 {
            let bad: Vec<_> = self
                .scene
                .propagate_cache()
                .non_finite_nodes()
                .map(|e| {
                    let local = *self.world.get::<&LocalTransform>(e).expect("a node");
                    (e, hecs_scene::parent_of(&self.world, e), local)
                })
                .collect();
            panic!("frame {frame}: non-finite world transforms: {bad:?}");
        }
        assert_eq!(report.propagation.unmarked, 0, "frame {frame}");
    }

    /// Spawns a projectile with a boxed object under a random turret, and
    /// despawns the oldest past the cap.
    fn fire(&mut self) {
        let t = self.turrets[self.rng.below(TURRETS)];
        let p = self
            .world
            .spawn_child(t, LocalTransform::from_translation(Vec3::Z))
            .expect("a turret is a node");
        let aabb = Aabb::from_center(Vec3::ZERO, Vec3::splat(0.1)).expect("a box");
        let object = self.world.spawn((LocalBounds(aabb),));
        self.world.attach_object(p, object).expect("attaches");
        self.projectiles.push_back(p);
        if self.projectiles.len() > MAX_PROJECTILES {
            let old = self.projectiles.pop_front().expect("not empty");
            // A leaf with one object, wherever its turret went since.
            assert_eq!(self.world.despawn_recursive_with_objects(old), Ok(2));
        }
    }

    /// Moves a random turret under a random joint or another turret
    /// (refused when it would make a cycle), keeping its world transform
    /// or its local one.
    ///
    /// Keeping the world transform, the turret is then put back near its
    /// new parent: turrets rotated every frame and re-parented under each
    /// other with their world kept drift apart geometrically (a rotating
    /// parent swings its subtree, which widens the distance to every other
    /// turret, which the next re-parenting takes as an offset), and reach
    /// `f32::MAX` within 200,000 frames. The first long run found that: 5
    /// nodes' world transforms overflowed, which `PropagationStats::non_finite`
    /// reported, as it should.
    fn reparent_turret(&mut self) {
        let t = self.turrets[self.rng.below(TURRETS)];
        let parent = if self.rng.chance(0.5) {
            self.joints[self.rng.below(self.joints.len())]
        } else {
            self.turrets[self.rng.below(TURRETS)]
        };
        let keep_world = self.rng.chance(0.5);
        let result = if keep_world {
            self.world.set_parent_keep_world(t, parent)
        } else {
            self.world.set_parent(t, parent)
        };
        match result {
            Ok(()) if keep_world => {
                let near = Vec3::new(self.rng.range(-2.0, 2.0), 0.0, self.rng.range(-2.0, 2.0));
                let mut node = self.world.node_mut(t).expect("a turret is a node");
                node.set_position(near).expect("finite");
            }
            Ok(()) | Err(HierarchyError::Cycle { .. }) => {}
            Err(e) => panic!("re-parenting {t:?} under {parent:?}: {e}"),
        }
    }

    fn toggle_player(&mut self) {
        let p = self.players[self.rng.below(self.players.len())];
        let mut player = self.world.get::<&mut AnimationPlayer>(p).expect("a player");
        let states: Vec<_> = player
            .states()
            .iter()
            .map(|s| (s.id(), s.is_enabled()))
            .collect();
        for (id, enabled) in states {
            player.set_enabled(id, !enabled);
        }
    }

    fn check(&self, frame: usize) {
        assert_eq!(validate(&self.world), vec![], "frame {frame}");
        for &t in &self.turrets {
            let q: Quat = self
                .world
                .get::<&LocalTransform>(t)
                .expect("alive")
                .rotation;
            assert!(
                (q.length() - 1.0).abs() <= 1e-5,
                "frame {frame}: turret {t:?} rotation norm {}",
                q.length()
            );
        }
    }
}

/// Runs `frames` frames; returns the live heap after the warm-up and at
/// the end, and at every check.
fn soak(frames: usize, tracked: bool) -> (isize, isize, Vec<(usize, isize)>) {
    let mut s = Soak::new(tracked);
    let mut warm = live_heap();
    let mut heap = Vec::new();
    for frame in 1..=frames {
        s.frame(frame);
        if frame == WARM.min(frames) {
            warm = live_heap();
        }
        if frame % CHECK_EVERY == 0 {
            s.check(frame);
            heap.push((frame, live_heap()));
        }
    }
    s.check(frames);
    let end = live_heap();
    // The end state, recomputed from scratch by a fresh cache.
    let kept = world_transform_bits(&s.world);
    propagate_transforms(&mut s.world, &mut TransformCache::new());
    assert_eq!(
        world_transform_bits(&s.world),
        kept,
        "a fresh recomputation"
    );
    (warm, end, heap)
}

#[test]
fn a_short_soak_stays_sound() {
    for tracked in [false, true] {
        let (warm, end, _) = soak(300, tracked);
        assert!(end - warm < 1 << 20, "heap grew by {} bytes", end - warm);
    }
}

#[test]
#[ignore = "minutes: run by hand, see the module's docs"]
fn a_long_soak_stays_sound_and_flat() {
    let frames = std::env::var("SOAK_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000);
    let tracked = std::env::var("SOAK_TRACKED").is_ok_and(|v| v == "1");
    let start = std::time::Instant::now();
    let (warm, end, heap) = soak(frames, tracked);
    println!("live heap at the checks (frame, bytes): {heap:?}");
    println!(
        "soak: {frames} frames (tracked: {tracked}) in {:.1} s; live heap after {WARM} frames {warm} bytes, at the end {end} bytes",
        start.elapsed().as_secs_f64()
    );
    assert!(end - warm < 1 << 20, "heap grew by {} bytes", end - warm);
}
