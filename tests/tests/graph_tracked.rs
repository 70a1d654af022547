//! Tracked mode of `TransformCache` (docs/ARCHITECTURE.md, "Tracked
//! mode"): marked writes and API edits are seen, structural changes are
//! seen without marks, an unmarked plain write is reported by the next
//! verification, and a tracked scene gives the same bits as a comparing
//! one. The model test (`graph_model.rs`) runs its random edit sequences in
//! tracked mode too.

use glam::Vec3;
use hecs::{Entity, World};
use hecs_scene::animation::AnimationPlayer;
use hecs_scene::fixtures::{FlatHierarchy, humanoid_parents, setup_animated, setup_crowd};
use hecs_scene::{
    LocalTransform, Scene, SceneGraphExt, TransformCache, TransformSpace, WorldTransform,
    mark_changed, mark_changed_all, propagate_transforms,
};
use hecs_scene_tests::{assert_propagated_matches_reference, stored_world, world_transform_bits};
use std::num::NonZeroU32;

/// A tracked cache that never verifies (so that a pass that is not
/// tracked is visible as one), after its first pass over `world`.
fn tracked(world: &mut World) -> TransformCache {
    let mut cache = TransformCache::new();
    cache.track_changes(true);
    cache.set_verify_interval(None);
    propagate_transforms(world, &mut cache);
    cache
}

/// root → a → b, and a lone root c.
fn small() -> (World, [Entity; 4]) {
    let mut world = World::new();
    let root = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    let a = world
        .spawn_child(root, LocalTransform::from_translation(Vec3::Y))
        .unwrap();
    let b = world
        .spawn_child(a, LocalTransform::from_translation(Vec3::Z))
        .unwrap();
    let c = world.spawn_node(LocalTransform::IDENTITY);
    (world, [root, a, b, c])
}

#[test]
fn a_marked_plain_write_recomputes_its_subtree_only() {
    let (mut world, [root, a, b, c]) = small();
    let mut cache = tracked(&mut world);
    assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 0);
    world.get::<&mut LocalTransform>(a).unwrap().translation = Vec3::new(0.0, 5.0, 0.0);
    mark_changed(&mut world, a);
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.updated, stats.rebuilt), (2, false));
    assert_eq!(
        stored_world(&world, b).translation,
        Vec3::new(1.0, 5.0, 1.0)
    );
    assert_eq!(stored_world(&world, root).translation, Vec3::X);
    assert_eq!(stored_world(&world, c).translation, Vec3::ZERO);
    assert_propagated_matches_reference(&world, 1e-6);
}

#[test]
fn marks_of_a_node_and_its_ancestor_recompute_the_subtree_once() {
    let (mut world, [root, _, b, _]) = small();
    let mut cache = tracked(&mut world);
    world.get::<&mut LocalTransform>(b).unwrap().scale = Vec3::splat(2.0);
    world.get::<&mut LocalTransform>(root).unwrap().translation = Vec3::ZERO;
    mark_changed_all(&mut world, &[b, root, b]);
    assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 3);
    assert_propagated_matches_reference(&world, 1e-6);
}

#[test]
fn an_unmarked_plain_write_waits_for_the_verification_which_names_it() {
    let (mut world, [_, a, b, _]) = small();
    let mut cache = TransformCache::new();
    cache.track_changes(true);
    cache.set_verify_interval(NonZeroU32::new(4));
    propagate_transforms(&mut world, &mut cache);
    world.get::<&mut LocalTransform>(b).unwrap().translation = Vec3::splat(9.0);
    // A marked write elsewhere is no excuse.
    world
        .node_mut(a)
        .unwrap()
        .translate(Vec3::X, TransformSpace::Local)
        .unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.updated, stats.unmarked), (2, 0));
    let before = stored_world(&world, b);
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.updated, 0, "the unmarked write is not seen");
    assert_eq!(stored_world(&world, b), before);
    // The fourth pass verifies: it finds, reports and fixes the write.
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.updated, stats.unmarked), (1, 1));
    assert_eq!(cache.unmarked_nodes(), &[b]);
    assert_propagated_matches_reference(&world, 1e-6);
}

#[test]
fn api_edits_are_seen_without_marks_by_the_caller() {
    let (mut world, [root, a, b, c]) = small();
    let mut cache = tracked(&mut world);
    world
        .node_mut(c)
        .unwrap()
        .yaw(0.5, TransformSpace::World)
        .unwrap();
    world.node_mut(root).unwrap().set_inherit_scale(false);
    assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 4);
    // A parent link replaced in place (same archetype): the stamp differs.
    world.set_parent(b, c).unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert!(stats.rebuilt);
    assert_propagated_matches_reference(&world, 1e-6);
    world.set_parent_keep_world(a, c).unwrap();
    propagate_transforms(&mut world, &mut cache);
    assert_propagated_matches_reference(&world, 1e-6);
    let d = world
        .spawn_child(a, LocalTransform::from_translation(Vec3::X))
        .unwrap();
    assert_eq!(world.despawn_recursive(b), Ok(1));
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.nodes, 4);
    assert_eq!(
        stored_world(&world, d).translation,
        world.node(d).unwrap().world_position()
    );
    assert_propagated_matches_reference(&world, 1e-6);
}

#[test]
fn plain_spawns_despawns_and_component_changes_are_seen_without_marks() {
    let (mut world, [root, a, _, c]) = small();
    let mut cache = tracked(&mut world);
    // A node spawned by a plain `World::spawn`, at a stale world transform.
    let plain = world.spawn((
        LocalTransform::from_translation(Vec3::splat(3.0)),
        WorldTransform::default(),
    ));
    let stats = propagate_transforms(&mut world, &mut cache);
    assert!(stats.rebuilt);
    assert_eq!(stored_world(&world, plain).translation, Vec3::splat(3.0));
    // hecs's own despawn, leaving the child an orphan root.
    world.despawn(root).unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.nodes, stats.orphans), (4, 1));
    assert_eq!(stored_world(&world, a).translation, Vec3::Y);
    // A component added moves the node to another archetype.
    world.insert_one(c, 7u32).unwrap();
    world.get::<&mut LocalTransform>(c).unwrap().translation = Vec3::NEG_X;
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(stored_world(&world, c).translation, Vec3::NEG_X);
    assert_propagated_matches_reference(&world, 1e-6);
}

/// An unrelated component.
struct Tag;

#[test]
fn rows_moved_by_a_component_added_and_removed_are_not_written_blindly() {
    let (mut world, [root, a, b, _]) = small();
    let mut cache = tracked(&mut world);
    // `a` leaves its archetype (`b` takes its row) and comes back last:
    // the lengths are as they were, the rows are not.
    world.insert_one(a, Tag).unwrap();
    world.remove_one::<Tag>(a).unwrap();
    world
        .node_mut(root)
        .unwrap()
        .set_position(Vec3::ZERO)
        .unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert!(stats.rebuilt, "the walk met a moved row and rebuilt");
    assert_eq!(stored_world(&world, a).translation, Vec3::Y);
    assert_eq!(
        stored_world(&world, b).translation,
        Vec3::new(0.0, 1.0, 1.0)
    );
    assert_propagated_matches_reference(&world, 1e-6);
    // And a marked node at a moved row.
    world.insert_one(b, Tag).unwrap();
    world.remove_one::<Tag>(b).unwrap();
    world.insert_one(a, Tag).unwrap();
    world.remove_one::<Tag>(a).unwrap();
    world.get::<&mut LocalTransform>(a).unwrap().translation = Vec3::ZERO;
    mark_changed(&mut world, a);
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(stored_world(&world, b).translation, Vec3::Z);
    assert_propagated_matches_reference(&world, 1e-6);
}

#[test]
fn world_clear_and_respawned_handles_are_recomputed() {
    let (mut world, [root, ..]) = small();
    let mut cache = tracked(&mut world);
    world.clear();
    let again = world.spawn_node(LocalTransform::from_translation(Vec3::Z));
    assert_eq!(again.id(), root.id());
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.nodes, stats.updated), (1, 1));
    assert_eq!(stored_world(&world, again).translation, Vec3::Z);
}

#[test]
fn more_marks_than_the_log_holds_fall_back_to_a_full_pass() {
    let (mut world, [_, a, b, c]) = small();
    let mut cache = tracked(&mut world);
    world.get::<&mut LocalTransform>(b).unwrap().translation = Vec3::splat(4.0);
    // (A node marked twice in a row is one mark.)
    for _ in 0..2500 {
        mark_changed(&mut world, a);
        mark_changed(&mut world, c);
    }
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.updated, 1, "the full pass compares and finds b");
    assert_propagated_matches_reference(&world, 1e-6);
}

#[test]
fn a_cleared_cache_and_tracking_switched_off_and_on_stay_correct() {
    let (mut world, [root, _, b, _]) = small();
    let mut cache = tracked(&mut world);
    cache.clear();
    mark_changed(&mut world, b);
    assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 4);
    cache.track_changes(false);
    assert!(!cache.tracks_changes());
    world.get::<&mut LocalTransform>(root).unwrap().translation = Vec3::ZERO;
    assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 3);
    cache.track_changes(true);
    // The first tracked pass has no log behind it yet: it compares.
    world.get::<&mut LocalTransform>(b).unwrap().translation = Vec3::ONE;
    assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 1);
    world.node_mut(b).unwrap().set_position(Vec3::ZERO).unwrap();
    assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 1);
    assert_propagated_matches_reference(&world, 1e-6);
}

/// A crowd of `rigs` humanoids with a box on every joint, every rig's
/// player bound, and only the players `playing` selects enabled.
fn crowd(rigs: usize, playing: impl Fn(usize) -> bool) -> (World, Scene, Vec<Entity>) {
    let mut world = World::new();
    let mut plan = FlatHierarchy::from_parents(humanoid_parents(rigs));
    let entities = plan.spawn(&mut world);
    setup_crowd(&mut world, &entities, &mut plan);
    let mut scene = Scene::new();
    let players = setup_animated(&mut world, &mut scene.clips, &entities).unwrap();
    for (r, &p) in players.iter().enumerate() {
        let mut player = world.get::<&mut AnimationPlayer>(p).unwrap();
        let ids: Vec<_> = player.states().iter().map(|s| s.id()).collect();
        for id in ids {
            player.set_enabled(id, playing(r));
        }
    }
    (world, scene, entities)
}

#[test]
fn a_tracked_animated_crowd_matches_a_comparing_one_to_the_bit() {
    // Every rig playing: the marks reach the whole scene, and the tracked
    // cache leaves each frame to the full pass. One rig in forty: the
    // tracked passes walk.
    for (rigs, every) in [(6, 1), (40, 40)] {
        check_against_comparing(|| crowd(rigs, |r| r % every == 0));
    }
}

fn check_against_comparing(build: impl Fn() -> (World, Scene, Vec<Entity>)) {
    let (mut plain_world, mut plain, _) = build();
    let (mut world, mut scene, entities) = build();
    scene.track_changes(true);
    scene.set_verify_interval(NonZeroU32::new(7));
    for frame in 0..40 {
        // A game system's plain write, marked as the contract asks.
        for w in [&mut world, &mut plain_world] {
            let e = entities[frame * 5 % entities.len()];
            w.get::<&mut LocalTransform>(e).unwrap().scale = Vec3::splat(1.01);
            mark_changed(w, e);
        }
        let a = plain.update(&mut plain_world, 1.0 / 60.0);
        let b = scene.update(&mut world, 1.0 / 60.0);
        assert_eq!(b.propagation.unmarked, 0, "frame {frame}");
        assert_eq!(
            a.propagation.updated, b.propagation.updated,
            "frame {frame}"
        );
        assert_eq!(
            world_transform_bits(&world),
            world_transform_bits(&plain_world),
            "frame {frame}"
        );
        assert_eq!(a.bounds, b.bounds, "frame {frame}");
    }
}
