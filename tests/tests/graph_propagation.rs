//! Behaviour tests of `propagate_transforms`, its slice kernel
//! `propagate_slices` and `Topology::from_parents`: results against the
//! recursive reference, change detection whatever path a write takes, exact
//! statistics, and the edges (orphans, hand-made cycles, empty world).

use glam::{Quat, Vec3};
use hecs::{Entity, With, World};
use hecs_scene::{
    Inherit, LengthMismatch, LocalTransform, NO_PARENT, Parent, SceneGraphExt, Topology,
    TransformCache, TransformSpace, WorldTransform, WorldTransformA, node_bundle, propagate_slices,
    propagate_transforms,
};
use hecs_scene_tests::{
    Rng, TOLERANCE, assert_propagated_matches_reference, assert_transform_near,
    is_ancestor_or_self, reference_slices, stored_local, stored_world, subtree,
};

/// `n` nodes with random transforms and inherit flags; most hang under an
/// earlier node, and a few earlier nodes are then moved under later ones so
/// that storage order is not parents-first.
fn random_scene(world: &mut World, rng: &mut Rng, n: usize) -> Vec<Entity> {
    let mut nodes: Vec<Entity> = Vec::with_capacity(n);
    for i in 0..n {
        let local = rng.local();
        let e = if i == 0 || rng.chance(0.2) {
            world.spawn_node(local)
        } else {
            let parent = nodes[rng.below(i)];
            world.spawn_child(parent, local).unwrap()
        };
        let inherit = rng.inherit(0.25);
        world.node_mut(e).unwrap().set_inherit(inherit);
        nodes.push(e);
    }
    for _ in 0..n / 4 {
        let (a, b) = (nodes[rng.below(n)], nodes[rng.below(n)]);
        if !is_ancestor_or_self(world, a, b) {
            world.set_parent(a, b).unwrap();
        }
    }
    nodes
}

#[test]
fn first_pass_writes_every_node_equal_to_the_reference() {
    for seed in 1..=8 {
        let mut world = World::new();
        let nodes = random_scene(&mut world, &mut Rng::new(seed), 60);
        let stats = propagate_transforms(&mut world, &mut TransformCache::new());
        assert_eq!(stats.nodes, nodes.len());
        assert_eq!(stats.updated, nodes.len());
        assert!(stats.rebuilt);
        assert_eq!((stats.orphans, stats.cycles_broken), (0, 0));
        assert_propagated_matches_reference(&world, TOLERANCE);
    }
}

#[test]
fn propagated_values_equal_the_handles_derived_values() {
    let mut world = World::new();
    let nodes = random_scene(&mut world, &mut Rng::new(42), 40);
    propagate_transforms(&mut world, &mut TransformCache::new());
    for e in nodes {
        assert_transform_near(
            &stored_world(&world, e),
            &world.node(e).unwrap().world_transform(),
            TOLERANCE,
            &format!("{e:?}"),
        );
    }
}

#[test]
fn static_second_pass_updates_nothing() {
    let mut world = World::new();
    random_scene(&mut world, &mut Rng::new(7), 50);
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.nodes, 50);
    assert_eq!(stats.updated, 0);
    assert!(!stats.rebuilt);
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn edit_of_one_node_updates_exactly_that_node_and_its_descendants() {
    let mut world = World::new();
    let mut rng = Rng::new(99);
    let nodes = random_scene(&mut world, &mut rng, 50);
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    for _ in 0..20 {
        let e = nodes[rng.below(nodes.len())];
        world
            .node_mut(e)
            .unwrap()
            .translate(Vec3::new(0.5, -0.25, 1.0), TransformSpace::Local)
            .unwrap();
        let stats = propagate_transforms(&mut world, &mut cache);
        assert!(!stats.rebuilt);
        assert_eq!(stats.nodes, nodes.len());
        assert_eq!(stats.updated, subtree(&world, e).len(), "edit of {e:?}");
        assert_propagated_matches_reference(&world, TOLERANCE);
    }
}

#[test]
fn edits_of_two_nodes_update_the_union_of_their_subtrees() {
    let mut world = World::new();
    let root = world.spawn_node(LocalTransform::IDENTITY);
    let a = world.spawn_child(root, LocalTransform::IDENTITY).unwrap();
    let a1 = world.spawn_child(a, LocalTransform::IDENTITY).unwrap();
    let _a2 = world.spawn_child(a1, LocalTransform::IDENTITY).unwrap();
    let b = world.spawn_child(root, LocalTransform::IDENTITY).unwrap();
    let _b1 = world.spawn_child(b, LocalTransform::IDENTITY).unwrap();
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);

    world.node_mut(a).unwrap().scale(Vec3::splat(2.0)).unwrap();
    world
        .node_mut(a1)
        .unwrap()
        .roll(0.3, TransformSpace::Local)
        .unwrap();
    world.node_mut(b).unwrap().set_position(Vec3::X).unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    // a, a1, a2 (a1 counted once), b, b1.
    assert_eq!(stats.updated, 5);
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn write_through_query_mut_is_picked_up() {
    let mut world = World::new();
    let nodes = random_scene(&mut world, &mut Rng::new(3), 30);
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    let target = nodes[5];
    for (e, local) in world.query_mut::<(Entity, &mut LocalTransform)>() {
        if e == target {
            local.rotation = Quat::from_rotation_x(1.0) * local.rotation;
            local.scale.z *= 2.0;
        }
    }
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.updated, subtree(&world, target).len());
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn write_through_world_get_mut_is_picked_up() {
    let mut world = World::new();
    let nodes = random_scene(&mut world, &mut Rng::new(4), 30);
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    let target = nodes[0];
    world
        .get::<&mut LocalTransform>(target)
        .unwrap()
        .translation
        .x += 3.0;
    let stats = propagate_transforms(&mut world, &mut cache);
    assert!(!stats.rebuilt);
    assert_eq!(stats.updated, subtree(&world, target).len());
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn replacing_the_local_transform_component_is_picked_up() {
    let mut world = World::new();
    let nodes = random_scene(&mut world, &mut Rng::new(5), 30);
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    let target = nodes[1];
    world
        .insert_one(target, LocalTransform::from_translation(Vec3::splat(9.0)))
        .unwrap();
    propagate_transforms(&mut world, &mut cache);
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn writing_an_identical_value_updates_nothing() {
    let mut world = World::new();
    let nodes = random_scene(&mut world, &mut Rng::new(6), 20);
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    let same = stored_local(&world, nodes[2]);
    *world.get::<&mut LocalTransform>(nodes[2]).unwrap() = same;
    assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 0);
}

#[test]
fn inherit_changes_are_picked_up() {
    let mut world = World::new();
    let g = world.spawn_node(LocalTransform::new(
        Vec3::new(1.0, 2.0, 3.0),
        Quat::from_rotation_y(1.0),
        Vec3::new(2.0, 0.5, 1.0),
    ));
    let p = world
        .spawn_child(
            g,
            LocalTransform::new(
                Vec3::X,
                Quat::from_rotation_z(0.5),
                Vec3::new(1.0, 3.0, 1.0),
            ),
        )
        .unwrap();
    let c = world
        .spawn_child(p, LocalTransform::from_translation(Vec3::Y))
        .unwrap();
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);

    world.node_mut(p).unwrap().set_inherit_orientation(false);
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.updated, 2);
    assert_propagated_matches_reference(&world, TOLERANCE);
    assert_eq!(stored_world(&world, p).rotation, Quat::from_rotation_z(0.5));

    *world.get::<&mut Inherit>(p).unwrap() = Inherit::NONE;
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.updated, 2);
    assert_propagated_matches_reference(&world, TOLERANCE);
    assert_eq!(stored_world(&world, p).scale, Vec3::new(1.0, 3.0, 1.0));

    world.insert_one(c, Inherit::NONE).unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.updated, 1);
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn removing_the_inherit_component_restores_full_inheritance() {
    let mut world = World::new();
    let g = world.spawn_node(LocalTransform::new(
        Vec3::ZERO,
        Quat::from_rotation_x(0.8),
        Vec3::new(1.0, 2.0, 3.0),
    ));
    let c = world.spawn_child(g, LocalTransform::IDENTITY).unwrap();
    world.node_mut(c).unwrap().set_inherit(Inherit::NONE);
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(stored_world(&world, c).scale, Vec3::ONE);
    world.remove_one::<Inherit>(c).unwrap();
    propagate_transforms(&mut world, &mut cache);
    assert_propagated_matches_reference(&world, TOLERANCE);
    assert_eq!(stored_world(&world, c).scale, Vec3::new(1.0, 2.0, 3.0));
}

#[test]
fn rebuilt_is_reported_only_when_the_hierarchy_or_the_node_set_changes() {
    let mut world = World::new();
    let nodes = random_scene(&mut world, &mut Rng::new(11), 20);
    let mut cache = TransformCache::new();
    assert!(propagate_transforms(&mut world, &mut cache).rebuilt);

    world
        .node_mut(nodes[3])
        .unwrap()
        .translate(Vec3::X, TransformSpace::Parent)
        .unwrap();
    assert!(
        !propagate_transforms(&mut world, &mut cache).rebuilt,
        "local edit"
    );

    world.node_mut(nodes[3]).unwrap().set_inherit(Inherit::NONE);
    assert!(
        !propagate_transforms(&mut world, &mut cache).rebuilt,
        "inherit edit"
    );

    world.spawn(("not a node", 5u32));
    assert!(
        !propagate_transforms(&mut world, &mut cache).rebuilt,
        "non-node spawned"
    );

    let (a, b) = (nodes[0], nodes[19]);
    let (child, parent) = if is_ancestor_or_self(&world, a, b) {
        (b, a)
    } else {
        (a, b)
    };
    world.set_parent(child, parent).unwrap();
    let moved = subtree(&world, child).len();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert!(stats.rebuilt, "re-parented");
    assert!(
        stats.updated == moved || stats.updated == stats.nodes,
        "the moved subtree ({moved} nodes), or all after a full rebuild: {}",
        stats.updated
    );
    assert_propagated_matches_reference(&world, TOLERANCE);

    let extra = world.spawn_node(LocalTransform::IDENTITY);
    assert!(
        propagate_transforms(&mut world, &mut cache).rebuilt,
        "node spawned"
    );
    world.despawn_node(extra).unwrap();
    assert!(
        propagate_transforms(&mut world, &mut cache).rebuilt,
        "node despawned"
    );
    assert!(
        !propagate_transforms(&mut world, &mut cache).rebuilt,
        "static"
    );
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn reparenting_between_two_existing_parents_is_picked_up() {
    let mut world = World::new();
    let a = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    let b = world.spawn_node(LocalTransform::from_translation(Vec3::Y));
    let c = world
        .spawn_child(a, LocalTransform::from_translation(Vec3::Z))
        .unwrap();
    world.spawn_child(b, LocalTransform::IDENTITY).unwrap();
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(
        stored_world(&world, c).translation,
        Vec3::new(1.0, 0.0, 1.0)
    );
    world.set_parent(c, b).unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert!(stats.rebuilt);
    assert_eq!(
        stored_world(&world, c).translation,
        Vec3::new(0.0, 1.0, 1.0)
    );
}

#[test]
fn despawn_behind_the_api_makes_the_child_an_orphan_root() {
    let mut world = World::new();
    let g = world.spawn_node(LocalTransform::new(
        Vec3::new(5.0, 0.0, 0.0),
        Quat::from_rotation_z(1.0),
        Vec3::splat(2.0),
    ));
    let p = world
        .spawn_child(g, LocalTransform::from_translation(Vec3::Y))
        .unwrap();
    let c1 = world
        .spawn_child(
            p,
            LocalTransform::new(
                Vec3::X,
                Quat::from_rotation_y(0.3),
                Vec3::new(1.0, 2.0, 3.0),
            ),
        )
        .unwrap();
    let c2 = world
        .spawn_child(p, LocalTransform::from_translation(Vec3::Z))
        .unwrap();
    let leaf = world
        .spawn_child(c1, LocalTransform::from_translation(Vec3::X))
        .unwrap();
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);

    world.despawn(p).unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert!(stats.rebuilt);
    assert_eq!(stats.nodes, 4);
    assert_eq!(stats.orphans, 2);
    for orphan in [c1, c2] {
        assert_eq!(
            stored_world(&world, orphan),
            WorldTransform::from(stored_local(&world, orphan))
        );
    }
    assert_propagated_matches_reference(&world, TOLERANCE);
    // The leaf now hangs under the orphan's own transform only.
    let c1_local = stored_local(&world, c1);
    let expected = c1_local.translation + c1_local.rotation * (c1_local.scale * Vec3::X);
    assert!(
        stored_world(&world, leaf)
            .translation
            .abs_diff_eq(expected, 1e-5)
    );

    // The orphans stay orphans (and are counted) until re-parented.
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.orphans, stats.updated), (2, 0));
    world.set_parent(c1, g).unwrap();
    world.detach(c2).unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.orphans, 0);
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn parent_that_stops_being_a_node_makes_an_orphan() {
    let mut world = World::new();
    let p = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    let c = world
        .spawn_child(p, LocalTransform::from_translation(Vec3::Y))
        .unwrap();
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    world.remove_one::<WorldTransform>(p).unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.nodes, stats.orphans), (1, 1));
    assert_eq!(stored_world(&world, c).translation, Vec3::Y);
}

/// `a ↔ b` made a loop by moving `Parent` components by hand; `t` (which
/// gave up its `Parent`) is left a root. Returns `(a, b, t)`.
fn hand_made_loop(world: &mut World) -> (Entity, Entity, Entity) {
    let a = world.spawn_node(LocalTransform::new(
        Vec3::X,
        Quat::from_rotation_y(0.4),
        Vec3::new(1.0, 2.0, 1.0),
    ));
    let b = world
        .spawn_child(
            a,
            LocalTransform::new(Vec3::Y, Quat::from_rotation_x(0.7), Vec3::splat(0.5)),
        )
        .unwrap();
    let t = world
        .spawn_child(b, LocalTransform::from_translation(Vec3::Z))
        .unwrap();
    let to_b = world.remove_one::<Parent>(t).unwrap();
    world.insert_one(a, to_b).unwrap();
    (a, b, t)
}

#[test]
fn hand_made_cycle_does_not_hang_and_is_reported_broken() {
    let mut world = World::new();
    let (a, b, t) = hand_made_loop(&mut world);
    let below = world
        .spawn_child(b, LocalTransform::from_translation(Vec3::X))
        .unwrap();
    let mut cache = TransformCache::new();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.cycles_broken, 1);
    assert_eq!(stats.nodes, 4);
    assert_eq!(stats.updated, 4);

    // One loop node became a root, the other hangs below it.
    let (wa, wb) = (stored_world(&world, a), stored_world(&world, b));
    let (la, lb) = (stored_local(&world, a), stored_local(&world, b));
    let a_root = wa == WorldTransform::from(la);
    let b_root = wb == WorldTransform::from(lb);
    assert!(a_root != b_root, "exactly one of the loop becomes a root");
    let (root_w, child_l, child_w) = if a_root { (wa, lb, wb) } else { (wb, la, wa) };
    let expected = WorldTransform {
        translation: root_w.rotation * (root_w.scale * child_l.translation) + root_w.translation,
        rotation: root_w.rotation * child_l.rotation,
        scale: root_w.scale * child_l.scale,
    };
    assert_transform_near(&child_w, &expected, TOLERANCE, "child of the cut loop");
    // `below` hangs under `b`, whichever way the loop was cut.
    let wb = stored_world(&world, b);
    let expected_below = wb.translation + wb.rotation * (wb.scale * Vec3::X);
    assert!(
        stored_world(&world, below)
            .translation
            .abs_diff_eq(expected_below, 1e-4)
    );
    assert_eq!(stored_world(&world, t).translation, Vec3::Z);

    // Still reported on a static pass; gone once repaired through the API.
    assert_eq!(
        propagate_transforms(&mut world, &mut cache).cycles_broken,
        1
    );
    world.detach(a).unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.cycles_broken, 0);
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn two_hand_made_cycles_are_both_broken() {
    let mut world = World::new();
    hand_made_loop(&mut world);
    hand_made_loop(&mut world);
    let stats = propagate_transforms(&mut world, &mut TransformCache::new());
    assert_eq!(stats.cycles_broken, 2);
    for (_, w) in world.query_mut::<(Entity, &WorldTransform)>() {
        assert!(w.translation.is_finite() && w.rotation.is_finite() && w.scale.is_finite());
    }
}

#[test]
fn adding_an_unrelated_component_to_a_node_still_gives_correct_results() {
    struct Tag;
    let mut world = World::new();
    let nodes = random_scene(&mut world, &mut Rng::new(21), 40);
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    for (i, &e) in nodes.iter().enumerate().step_by(3) {
        world.insert_one(e, Tag).unwrap();
        world.get::<&mut LocalTransform>(e).unwrap().translation.y += i as f32;
        propagate_transforms(&mut world, &mut cache);
        assert_propagated_matches_reference(&world, TOLERANCE);
    }
    // Edits after the moves, without further structural change.
    for &e in nodes.iter().step_by(5) {
        world
            .node_mut(e)
            .unwrap()
            .rotate(Quat::from_rotation_x(0.2), TransformSpace::World)
            .unwrap();
    }
    let stats = propagate_transforms(&mut world, &mut cache);
    assert!(!stats.rebuilt);
    assert_propagated_matches_reference(&world, TOLERANCE);
    for &e in nodes.iter().step_by(6) {
        world.remove_one::<Tag>(e).ok();
    }
    propagate_transforms(&mut world, &mut cache);
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn adding_an_unrelated_component_to_the_last_node_of_its_archetype_still_gives_correct_results() {
    struct Tag;
    let mut world = World::new();
    let p = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    let c = world
        .spawn_child(p, LocalTransform::from_translation(Vec3::Y))
        .unwrap();
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    // `c` moves to a new archetype; the query still visits `p`, then `c`.
    world.insert_one(c, Tag).unwrap();
    world.get::<&mut LocalTransform>(c).unwrap().translation.z = 2.0;
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(
        stored_world(&world, c).translation,
        Vec3::new(1.0, 1.0, 2.0)
    );
    world.remove_one::<Tag>(c).unwrap();
    world.get::<&mut LocalTransform>(p).unwrap().translation.x = 3.0;
    propagate_transforms(&mut world, &mut cache);
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn look_at_with_a_new_fixed_yaw_axis_is_propagated() {
    let mut world = World::new();
    let p = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    let c = world
        .spawn_child(p, LocalTransform::from_translation(Vec3::Y))
        .unwrap();
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    // `set_fixed_yaw_axis` adds a `FixedYawAxis` component to `c`.
    let mut node = world.node_mut(c).unwrap();
    node.set_fixed_yaw_axis(Some(Vec3::Y)).unwrap();
    node.look_at(Vec3::new(5.0, 1.0, 0.0), TransformSpace::World)
        .unwrap();
    propagate_transforms(&mut world, &mut cache);
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn moving_a_node_into_an_earlier_archetype_writes_only_its_own_world_transform() {
    struct Tag;
    let mut world = World::new();
    // An archetype of tagged nodes that comes before the plain one, left empty.
    let mut builder = hecs::EntityBuilder::new();
    builder
        .add_bundle(hecs_scene::node_bundle(LocalTransform::IDENTITY))
        .add(Tag);
    let t = world.spawn(builder.build());
    let a = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    let b = world.spawn_node(LocalTransform::from_translation(Vec3::Y));
    world.despawn(t).unwrap();
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);

    // `a` moves to the tagged archetype: the query still visits `a`, then `b`.
    world.insert_one(a, Tag).unwrap();
    world.get::<&mut LocalTransform>(a).unwrap().translation = Vec3::Z;
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(
        stored_world(&world, b).translation,
        Vec3::Y,
        "b was overwritten"
    );
    assert_eq!(
        stored_world(&world, a).translation,
        Vec3::Z,
        "a was not written"
    );
}

#[test]
fn nodes_without_an_inherit_component_inherit_everything() {
    let mut world = World::new();
    let p = world.spawn_node(LocalTransform::new(
        Vec3::ONE,
        Quat::from_rotation_z(0.9),
        Vec3::new(2.0, 3.0, 4.0),
    ));
    let local = LocalTransform::new(Vec3::X, Quat::from_rotation_x(0.5), Vec3::splat(0.5));
    let c = world.spawn((local, WorldTransform::IDENTITY));
    world.set_parent(c, p).unwrap();
    propagate_transforms(&mut world, &mut TransformCache::new());
    assert_propagated_matches_reference(&world, TOLERANCE);
    let pw = stored_world(&world, p);
    assert!(
        stored_world(&world, c)
            .scale
            .abs_diff_eq(pw.scale * 0.5, 1e-5)
    );
}

#[test]
fn hand_written_world_transform_is_replaced_once_the_node_changes() {
    let mut world = World::new();
    let p = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    let c = world
        .spawn_child(p, LocalTransform::from_translation(Vec3::Y))
        .unwrap();
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    *world.get::<&mut WorldTransform>(c).unwrap() = WorldTransform::IDENTITY;
    world
        .node_mut(p)
        .unwrap()
        .translate(Vec3::Z, TransformSpace::Parent)
        .unwrap();
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(
        stored_world(&world, c).translation,
        Vec3::new(1.0, 1.0, 1.0)
    );
}

#[test]
fn cleared_cache_rebuilds_and_recomputes_every_node() {
    let mut world = World::new();
    random_scene(&mut world, &mut Rng::new(13), 25);
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    for (_, w) in world.query_mut::<(Entity, &mut WorldTransform)>() {
        *w = WorldTransform::IDENTITY;
    }
    cache.clear();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert!(stats.rebuilt);
    assert_eq!(stats.updated, 25);
    assert_propagated_matches_reference(&world, TOLERANCE);
    assert_eq!(cache.topology().len(), 25);
}

#[test]
fn empty_world_propagates_nothing() {
    let mut world = World::new();
    let mut cache = TransformCache::new();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(
        (
            stats.nodes,
            stats.updated,
            stats.orphans,
            stats.cycles_broken
        ),
        (0, 0, 0, 0)
    );
    assert!(cache.topology().is_empty());

    world.spawn(("only non-nodes",));
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.nodes, stats.updated), (0, 0));

    let n = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.nodes, stats.updated), (1, 1));
    assert!(stats.rebuilt);
    assert_eq!(stored_world(&world, n).translation, Vec3::X);

    world.despawn_node(n).unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.nodes, stats.updated), (0, 0));
    assert!(stats.rebuilt);
}

#[test]
fn single_root_world_transform_is_its_local_transform() {
    let mut world = World::new();
    let local = LocalTransform::new(
        Vec3::new(1.0, -2.0, 3.0),
        Quat::from_rotation_y(2.0),
        Vec3::new(0.5, 1.0, 7.0),
    );
    let n = world.spawn_node(local);
    *world.get::<&mut WorldTransform>(n).unwrap() = WorldTransform::IDENTITY;
    propagate_transforms(&mut world, &mut TransformCache::new());
    assert_eq!(stored_world(&world, n), WorldTransform::from(local));
}

// ---- the slice kernel and the topology ------------------------------------

/// Random parents for `n` nodes: mostly earlier or later indices (no loops:
/// a random permutation decides who may be whose parent), some roots, some
/// out-of-range entries.
fn random_parents(rng: &mut Rng, n: usize) -> Vec<u32> {
    let mut rank: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        rank.swap(i, rng.below(i + 1));
    }
    // rank[k] is the node at position k; parents come earlier in rank order.
    let mut parents = vec![NO_PARENT; n];
    for k in 1..n {
        let node = rank[k];
        parents[node] = match rng.below(10) {
            0 => NO_PARENT,
            1 => (n + rng.below(5)) as u32,
            _ => rank[rng.below(k)] as u32,
        };
    }
    parents
}

fn assert_parents_first(topology: &Topology) {
    let n = topology.len();
    let order = topology.order();
    assert_eq!(order.len(), n);
    let mut position = vec![usize::MAX; n];
    for (k, &i) in order.iter().enumerate() {
        assert_eq!(position[i as usize], usize::MAX, "node {i} listed twice");
        position[i as usize] = k;
    }
    for (i, &p) in topology.parents().iter().enumerate() {
        if p != NO_PARENT {
            assert!(
                position[p as usize] < position[i],
                "{p} after its child {i}"
            );
        }
    }
}

#[test]
fn topology_order_lists_every_node_once_parents_first() {
    let mut rng = Rng::new(5);
    for n in [0, 1, 2, 3, 10, 57, 200] {
        let parents = random_parents(&mut rng, n);
        let topology = Topology::from_parents(&parents);
        assert_eq!(topology.len(), n);
        assert_eq!(topology.is_empty(), n == 0);
        assert_eq!(topology.cycles_broken(), 0);
        assert_parents_first(&topology);
        for (i, &p) in parents.iter().enumerate() {
            let expected = if (p as usize) < n { p } else { NO_PARENT };
            assert_eq!(topology.parents()[i], expected);
        }
    }
}

#[test]
fn topology_keeps_index_order_for_parents_first_input() {
    let parents = [NO_PARENT, 0, 1, 0, NO_PARENT, 4];
    let topology = Topology::from_parents(&parents);
    assert_parents_first(&topology);
    assert_eq!(topology.parents(), &parents);
}

#[test]
fn topology_treats_out_of_range_parents_as_roots() {
    let topology = Topology::from_parents(&[7, 0, NO_PARENT, 4]);
    assert_eq!(topology.parents(), &[NO_PARENT, 0, NO_PARENT, NO_PARENT]);
    assert_parents_first(&topology);
    assert_eq!(topology.cycles_broken(), 0);
}

#[test]
fn topology_breaks_parent_loops_and_counts_them() {
    let cases: [(&[u32], usize); 5] = [
        (&[0], 1),
        (&[1, 0], 1),
        (&[1, 2, 0, 2], 1),
        (&[1, 0, 3, 2, NO_PARENT, 4], 2),
        (&[2, 2, 1, 0, 3], 1),
    ];
    for (parents, loops) in cases {
        let topology = Topology::from_parents(parents);
        assert_eq!(topology.cycles_broken(), loops, "{parents:?}");
        assert_parents_first(&topology);
        // Exactly one parent link per loop was cut; the rest are kept.
        let cut = parents
            .iter()
            .zip(topology.parents())
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(cut, loops, "{parents:?}");
        for (&before, &after) in parents.iter().zip(topology.parents()) {
            assert!(after == before || after == NO_PARENT);
        }
    }
}

/// The order `Topology` documents, written another way (recursion over
/// sorted child lists): nodes in index order, except that a node whose
/// parent is not out yet waits, and comes right after its parent with the
/// other waiting children in index order, each followed by its own waiting
/// subtree; then each parent loop left over is cut at its smallest index
/// (found from the smallest node not out, walking up), the cut node
/// emitted the same way.
fn reference_order(parents: &[u32]) -> (Vec<u32>, Vec<u32>) {
    fn emit(i: usize, waiting: &[Vec<usize>], out: &mut Vec<bool>, order: &mut Vec<u32>) {
        if out[i] {
            return;
        }
        out[i] = true;
        order.push(i as u32);
        for &c in &waiting[i] {
            emit(c, waiting, out, order);
        }
    }
    let n = parents.len();
    let mut parents: Vec<u32> = parents
        .iter()
        .map(|&p| if (p as usize) < n { p } else { NO_PARENT })
        .collect();
    let (mut out, mut order) = (vec![false; n], Vec::new());
    let mut waiting: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (k, &p) in parents.iter().enumerate() {
        if p == NO_PARENT || out[p as usize] {
            emit(k, &waiting, &mut out, &mut order);
        } else {
            waiting[p as usize].push(k);
        }
    }
    for i in 0..n {
        if out[i] {
            continue;
        }
        let mut seen = vec![false; n];
        let mut j = i;
        while !seen[j] {
            seen[j] = true;
            j = parents[j] as usize;
        }
        let mut on_loop = vec![j];
        let mut k = parents[j] as usize;
        while k != j {
            on_loop.push(k);
            k = parents[k] as usize;
        }
        let cut = *on_loop.iter().min().unwrap();
        parents[cut] = NO_PARENT;
        emit(cut, &waiting, &mut out, &mut order);
    }
    (order, parents)
}

#[test]
fn topology_order_is_the_documented_one_on_random_parents_with_loops() {
    let mut rng = Rng::new(41);
    for case in 0..400 {
        let n = 1 + rng.below(40);
        // Any parent at all: later ones wait, and loops are common.
        let parents: Vec<u32> = (0..n)
            .map(|_| match rng.below(6) {
                0 => NO_PARENT,
                1 => (n + rng.below(3)) as u32,
                _ => rng.below(n) as u32,
            })
            .collect();
        let topology = Topology::from_parents(&parents);
        let (order, cut_parents) = reference_order(&parents);
        assert_eq!(topology.order(), &order[..], "case {case}: {parents:?}");
        assert_eq!(
            topology.parents(),
            &cut_parents[..],
            "case {case}: {parents:?}"
        );
        assert_parents_first(&topology);
    }
}

#[test]
fn topology_cuts_each_loop_at_its_first_node_by_index() {
    // Node 0 hangs off the loop 1 ↔ 2: the documented cut is at node 1.
    let topology = Topology::from_parents(&[2, 2, 1]);
    assert_eq!(topology.cycles_broken(), 1);
    assert_eq!(topology.parents(), &[2, NO_PARENT, 1]);
}

fn slice_fixture(rng: &mut Rng, n: usize) -> (Vec<u32>, Vec<LocalTransform>, Vec<Inherit>) {
    let parents = random_parents(rng, n);
    let locals = (0..n).map(|_| rng.local()).collect();
    let inherit = (0..n).map(|_| rng.inherit(0.3)).collect();
    (parents, locals, inherit)
}

#[test]
fn propagate_slices_with_every_node_dirty_equals_the_reference() {
    let mut rng = Rng::new(17);
    for n in [1, 5, 40, 150] {
        let (parents, locals, inherit) = slice_fixture(&mut rng, n);
        let topology = Topology::from_parents(&parents);
        let mut worlds = vec![WorldTransformA::IDENTITY; n];
        let mut changed = vec![false; n];
        let updated = propagate_slices(
            &topology,
            &locals,
            &inherit,
            &vec![true; n],
            &mut worlds,
            &mut changed,
        )
        .unwrap();
        assert_eq!(updated, n);
        assert!(changed.iter().all(|&c| c));
        let expected = reference_slices(&parents, &locals, &inherit);
        for i in 0..n {
            assert_transform_near(
                &WorldTransform::from(worlds[i]),
                &expected[i].unwrap(),
                TOLERANCE,
                &format!("node {i} of {n}"),
            );
        }
    }
}

#[test]
fn propagate_slices_recomputes_only_dirty_nodes_and_their_descendants() {
    let mut rng = Rng::new(23);
    let n = 60;
    let (parents, mut locals, inherit) = slice_fixture(&mut rng, n);
    let topology = Topology::from_parents(&parents);
    let mut worlds = vec![WorldTransformA::IDENTITY; n];
    let mut changed = vec![false; n];
    propagate_slices(
        &topology,
        &locals,
        &inherit,
        &vec![true; n],
        &mut worlds,
        &mut changed,
    )
    .unwrap();

    for _ in 0..10 {
        let edited = rng.below(n);
        locals[edited].translation += Vec3::new(1.0, 2.0, 3.0);
        let mut dirty = vec![false; n];
        dirty[edited] = true;
        let before = worlds.clone();
        let updated = propagate_slices(
            &topology,
            &locals,
            &inherit,
            &dirty,
            &mut worlds,
            &mut changed,
        )
        .unwrap();
        let in_subtree = |mut i: usize| loop {
            if i == edited {
                return true;
            }
            match topology.parents()[i] {
                NO_PARENT => return false,
                p => i = p as usize,
            }
        };
        let expected_changed: Vec<bool> = (0..n).map(in_subtree).collect();
        assert_eq!(changed, expected_changed, "edit of {edited}");
        assert_eq!(updated, expected_changed.iter().filter(|&&c| c).count());
        for i in 0..n {
            if !expected_changed[i] {
                assert_eq!(worlds[i], before[i], "untouched node {i} rewritten");
            }
        }
        let expected = reference_slices(&parents, &locals, &inherit);
        for i in 0..n {
            assert_transform_near(
                &WorldTransform::from(worlds[i]),
                &expected[i].unwrap(),
                TOLERANCE,
                "after edit",
            );
        }
    }
}

#[test]
fn propagate_slices_with_nothing_dirty_changes_nothing() {
    let mut rng = Rng::new(29);
    let (parents, locals, inherit) = slice_fixture(&mut rng, 20);
    let topology = Topology::from_parents(&parents);
    let sentinel = WorldTransformA::from(LocalTransform::from_translation(Vec3::splat(-7.0)));
    let mut worlds = vec![sentinel; 20];
    let mut changed = vec![true; 20];
    let updated = propagate_slices(
        &topology,
        &locals,
        &inherit,
        &[false; 20],
        &mut worlds,
        &mut changed,
    )
    .unwrap();
    assert_eq!(updated, 0);
    assert!(worlds.iter().all(|w| *w == sentinel));
    assert!(changed.iter().all(|&c| !c));
}

#[test]
fn propagate_slices_refuses_mismatched_lengths_and_writes_nothing() {
    let topology = Topology::from_parents(&[NO_PARENT, 0, 1]);
    let locals = [LocalTransform::from_translation(Vec3::X); 3];
    let inherit = [Inherit::ALL; 3];
    let dirty = [true; 3];
    let sentinel = WorldTransformA::from(LocalTransform::from_translation(Vec3::splat(5.0)));

    let mismatch = |slice: &'static str, len: usize| LengthMismatch {
        nodes: 3,
        slice,
        len,
    };
    let mut worlds = [sentinel; 3];
    let mut changed = [false; 3];
    assert_eq!(
        propagate_slices(
            &topology,
            &locals[..2],
            &inherit,
            &dirty,
            &mut worlds,
            &mut changed
        ),
        Err(mismatch("locals", 2))
    );
    assert_eq!(
        propagate_slices(
            &topology,
            &locals,
            &inherit[..1],
            &dirty,
            &mut worlds,
            &mut changed
        ),
        Err(mismatch("inherit", 1))
    );
    assert_eq!(
        propagate_slices(
            &topology,
            &locals,
            &inherit,
            &[true; 4],
            &mut worlds,
            &mut changed
        ),
        Err(mismatch("dirty", 4))
    );
    assert_eq!(
        propagate_slices(
            &topology,
            &locals,
            &inherit,
            &dirty,
            &mut worlds[..2],
            &mut changed
        ),
        Err(mismatch("worlds", 2))
    );
    assert_eq!(
        propagate_slices(
            &topology,
            &locals,
            &inherit,
            &dirty,
            &mut worlds,
            &mut [false; 5]
        ),
        Err(mismatch("changed", 5))
    );
    assert_eq!(worlds, [sentinel; 3]);
    assert_eq!(changed, [false; 3]);
    let message = mismatch("worlds", 2).to_string();
    assert!(message.contains("worlds") && message.contains('2') && message.contains('3'));

    propagate_slices(
        &topology,
        &locals,
        &inherit,
        &dirty,
        &mut worlds,
        &mut changed,
    )
    .unwrap();
    assert_eq!(Vec3::from(worlds[2].translation), Vec3::new(3.0, 0.0, 0.0));
}

#[test]
fn propagate_slices_on_an_empty_topology_does_nothing() {
    let topology = Topology::from_parents(&[]);
    assert_eq!(
        propagate_slices(&topology, &[], &[], &[], &mut [], &mut []),
        Ok(0)
    );
}

#[test]
fn propagate_slices_after_a_broken_cycle_treats_the_cut_node_as_root() {
    let parents = [1, 0, 1];
    let topology = Topology::from_parents(&parents);
    let locals = [
        LocalTransform::from_translation(Vec3::X),
        LocalTransform::from_translation(Vec3::Y),
        LocalTransform::from_translation(Vec3::Z),
    ];
    let mut worlds = [WorldTransformA::IDENTITY; 3];
    let mut changed = [false; 3];
    propagate_slices(
        &topology,
        &locals,
        &[Inherit::ALL; 3],
        &[true; 3],
        &mut worlds,
        &mut changed,
    )
    .unwrap();
    let expected = reference_slices(topology.parents(), &locals, &[Inherit::ALL; 3]);
    for i in 0..3 {
        assert_transform_near(
            &WorldTransform::from(worlds[i]),
            &expected[i].unwrap(),
            TOLERANCE,
            "cut loop",
        );
    }
}

#[test]
fn cache_topology_describes_the_live_hierarchy() {
    let mut world = World::new();
    random_scene(&mut world, &mut Rng::new(31), 30);
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    let topology = cache.topology();
    assert_eq!(topology.len(), 30);
    assert_parents_first(topology);
    let roots = topology
        .parents()
        .iter()
        .filter(|&&p| p == NO_PARENT)
        .count();
    // Nodes only (the world holds the cache's sentinel too).
    let world_roots = world
        .query::<With<Entity, &LocalTransform>>()
        .iter()
        .filter(|&e| hecs_scene_tests::reference_parent(&world, e).is_none())
        .count();
    assert_eq!(roots, world_roots);
}

/// A root at +X with a child one unit up, through the API.
fn two_level(world: &mut World) -> (Entity, Entity) {
    let root = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    let child = world
        .spawn_child(root, LocalTransform::from_translation(Vec3::Y))
        .unwrap();
    (root, child)
}

fn world_translation(world: &World, e: Entity) -> Vec3 {
    world.get::<&WorldTransform>(e).unwrap().translation
}

#[test]
fn clearing_and_rebuilding_the_world_is_propagated_although_handles_repeat() {
    let mut world = World::new();
    let mut cache = TransformCache::new();
    let (_, child) = two_level(&mut world);
    propagate_transforms(&mut world, &mut cache);
    // `World::clear` resets generations: the reload gets the same handles,
    // the same storage positions and the same local transforms.
    world.clear();
    let (_, again) = two_level(&mut world);
    assert_eq!(again, child);
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(world_translation(&world, again), Vec3::new(1.0, 1.0, 0.0));
}

/// Despawns `child` and spawns a node at its handle again, with the same
/// local transform and under the same parent (`two_level`'s).
fn respawn_at_its_handle(world: &mut World, root: Entity, child: Entity) {
    world.despawn(child).unwrap();
    world.spawn_at(
        child,
        node_bundle(LocalTransform::from_translation(Vec3::Y)),
    );
    world.set_parent(child, root).unwrap();
}

/// `spawn_at` on a despawned node's handle, with the same local transform
/// and in the same storage row: a cache that verifies world transforms
/// sees it by itself.
#[test]
fn a_node_respawned_at_its_old_handle_is_propagated_by_a_verifying_cache() {
    let mut world = World::new();
    let mut cache = TransformCache::new();
    cache.trust_world_transforms(false);
    let (root, child) = two_level(&mut world);
    propagate_transforms(&mut world, &mut cache);
    respawn_at_its_handle(&mut world, root, child);
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(world_translation(&world, child), Vec3::new(1.0, 1.0, 0.0));
}

/// The same with the default (trusting) cache, told with `clear`.
#[test]
fn a_node_respawned_at_its_old_handle_is_propagated_after_clear() {
    let mut world = World::new();
    let mut cache = TransformCache::new();
    let (root, child) = two_level(&mut world);
    propagate_transforms(&mut world, &mut cache);
    respawn_at_its_handle(&mut world, root, child);
    cache.clear();
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(world_translation(&world, child), Vec3::new(1.0, 1.0, 0.0));
}

#[test]
fn a_hand_written_world_transform_is_replaced_by_the_next_pass_of_a_verifying_cache() {
    let mut world = World::new();
    let mut cache = TransformCache::new();
    cache.trust_world_transforms(false);
    let (_, child) = two_level(&mut world);
    propagate_transforms(&mut world, &mut cache);
    world.get::<&mut WorldTransform>(child).unwrap().translation = Vec3::splat(9.0);
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.updated, 1);
    assert_eq!(world_translation(&world, child), Vec3::new(1.0, 1.0, 0.0));
}

#[test]
fn two_worlds_sharing_one_cache_both_get_their_own_transforms() {
    // Identical scenes: same handles, same storage, same locals. Only the
    // first has been propagated when the second is.
    let (mut a, mut b) = (World::new(), World::new());
    let mut cache = TransformCache::new();
    let (_, child_a) = two_level(&mut a);
    propagate_transforms(&mut a, &mut cache);
    let (_, child_b) = two_level(&mut b);
    assert_eq!(child_a, child_b);
    propagate_transforms(&mut b, &mut cache);
    assert_eq!(world_translation(&b, child_b), Vec3::new(1.0, 1.0, 0.0));
    b.node_mut(child_b).unwrap().set_position(Vec3::Z).unwrap();
    propagate_transforms(&mut b, &mut cache);
    propagate_transforms(&mut a, &mut cache);
    assert_eq!(world_translation(&a, child_a), Vec3::new(1.0, 1.0, 0.0));
    assert_eq!(world_translation(&b, child_b), Vec3::new(1.0, 0.0, 1.0));
}

/// The default.
#[test]
fn trusting_world_transforms_skips_the_compare_until_the_cache_is_cleared() {
    let mut world = World::new();
    let mut cache = TransformCache::new();
    let (_, child) = two_level(&mut world);
    propagate_transforms(&mut world, &mut cache);
    world.get::<&mut WorldTransform>(child).unwrap().translation = Vec3::splat(9.0);
    // Trusted: the hand write is not looked at...
    assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 0);
    assert_eq!(world_translation(&world, child), Vec3::splat(9.0));
    // ...but local edits still are,
    world
        .node_mut(child)
        .unwrap()
        .set_position(Vec3::Z)
        .unwrap();
    assert_eq!(propagate_transforms(&mut world, &mut cache).updated, 1);
    assert_eq!(world_translation(&world, child), Vec3::new(1.0, 0.0, 1.0));
    // and `clear` recomputes everything.
    cache.clear();
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(world_translation(&world, child), Vec3::new(1.0, 0.0, 1.0));
}

#[test]
fn a_trusting_cache_sees_world_clear_and_another_world_by_its_sentinel() {
    let mut world = World::new();
    let mut cache = TransformCache::new();
    let (_, child) = two_level(&mut world);
    world
        .node_mut(child)
        .unwrap()
        .set_position(Vec3::Z)
        .unwrap();
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(world_translation(&world, child), Vec3::new(1.0, 0.0, 1.0));
    // The cache keeps one entity of its own in the world while it trusts.
    assert_eq!(world.len(), 3);
    // `World::clear` resets generations: the reload gets the same handles,
    // storage positions and parent-less roots, and its world transforms
    // are fresh components the trusted pass would not look at. The
    // sentinel went with the clear, so the pass starts over, unasked.
    world.clear();
    let (_, again) = two_level(&mut world);
    assert_eq!(again, child);
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(world_translation(&world, again), Vec3::new(1.0, 1.0, 0.0));
    assert_eq!(world.len(), 3);
    // Another world with the same handles is seen too.
    let mut other = World::new();
    let (_, there) = two_level(&mut other);
    assert_eq!(there, child);
    other
        .node_mut(there)
        .unwrap()
        .set_position(Vec3::new(0.0, 5.0, 0.0))
        .unwrap();
    propagate_transforms(&mut other, &mut cache);
    assert_eq!(world_translation(&other, there), Vec3::new(1.0, 5.0, 0.0));
    // No longer trusting: the next pass takes the sentinel out.
    cache.trust_world_transforms(false);
    propagate_transforms(&mut other, &mut cache);
    assert_eq!(other.len(), 2);
    assert_eq!(world_translation(&other, there), Vec3::new(1.0, 5.0, 0.0));
}

/// Caches made for one pass each leave one sentinel between them: a new
/// cache takes over the entity of one that was dropped.
#[test]
fn one_pass_caches_share_one_sentinel() {
    let mut world = World::new();
    two_level(&mut world);
    for _ in 0..5 {
        propagate_transforms(&mut world, &mut TransformCache::new());
    }
    assert_eq!(world.len(), 3);
    // A live cache keeps its own: a second one alongside adds one.
    let mut kept = TransformCache::new();
    propagate_transforms(&mut world, &mut kept);
    propagate_transforms(&mut world, &mut TransformCache::new());
    assert_eq!(world.len(), 4);
    assert!(kept.sentinel().is_some_and(|s| world.contains(s)));
}

/// Trees of `size` nodes spawned one after another (parents first in
/// storage), as a game spawns rigs.
fn tree_after_tree(world: &mut World, rng: &mut Rng, trees: usize, size: usize) -> Vec<Entity> {
    let mut nodes = Vec::with_capacity(trees * size);
    for _ in 0..trees {
        let root = world.spawn_node(rng.local());
        let mut tree = vec![root];
        for _ in 1..size {
            let parent = tree[rng.below(tree.len())];
            tree.push(world.spawn_child(parent, rng.local()).unwrap());
        }
        nodes.extend(tree);
    }
    nodes
}

#[test]
fn despawns_that_leave_storage_nearly_parents_first_give_the_reference_frame_after_frame() {
    // hecs fills a despawned row with the archetype's last entity, so after
    // these despawns some nodes sit before their parents: the pass defers
    // them to a second walk. Every frame must still equal the reference,
    // and frames without structural edits must not rebuild.
    let mut rng = Rng::new(41);
    let mut world = World::new();
    let mut nodes = tree_after_tree(&mut world, &mut rng, 20, 30);
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    for round in 0..6 {
        // Despawn a leaf or a whole subtree somewhere.
        let victim = nodes[rng.below(nodes.len())];
        world.despawn_recursive(victim).unwrap();
        nodes.retain(|&e| world.contains(e));
        let stats = propagate_transforms(&mut world, &mut cache);
        assert!(stats.rebuilt, "round {round}: the node set changed");
        assert_propagated_matches_reference(&world, TOLERANCE);
        for frame in 0..3 {
            // Edit a few nodes, including ones that were moved into a hole.
            for _ in 0..5 {
                let e = nodes[rng.below(nodes.len())];
                world
                    .node_mut(e)
                    .unwrap()
                    .translate(Vec3::new(0.5, -0.25, 1.0), TransformSpace::Parent)
                    .unwrap();
            }
            let stats = propagate_transforms(&mut world, &mut cache);
            assert!(
                !stats.rebuilt,
                "round {round} frame {frame}: no structural edit"
            );
            assert!(stats.updated > 0);
            assert_propagated_matches_reference(&world, TOLERANCE);
        }
        assert!(
            !cache
                .topology()
                .order()
                .iter()
                .enumerate()
                .all(|(i, &o)| i == o as usize),
            "round {round}: the despawns were meant to break the identity order"
        );
    }
}

#[test]
fn re_parenting_in_place_recomputes_only_the_moved_subtrees() {
    // Nodes that already had a parent get another one: the nodes and their
    // places in storage are unchanged, so the pass patches the links and
    // re-derives the order instead of rebuilding everything.
    let mut rng = Rng::new(43);
    let mut world = World::new();
    let nodes = tree_after_tree(&mut world, &mut rng, 10, 40);
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    propagate_transforms(&mut world, &mut cache);
    for round in 0..8 {
        // Two non-root nodes move under nodes of other trees, keeping their
        // world transform (as the `reparent` workload does).
        let mut moved = std::collections::HashSet::new();
        for _ in 0..2 {
            let child = loop {
                let c = nodes[rng.below(nodes.len())];
                if world.get::<&Parent>(c).is_ok() {
                    break c;
                }
            };
            let parent = nodes[rng.below(nodes.len())];
            if is_ancestor_or_self(&world, child, parent) {
                continue;
            }
            world.set_parent_keep_world(child, parent).unwrap();
            moved.extend(subtree(&world, child));
        }
        let stats = propagate_transforms(&mut world, &mut cache);
        assert!(stats.rebuilt, "round {round}: the links changed");
        assert_eq!(
            stats.updated,
            moved.len(),
            "round {round}: only the moved subtrees"
        );
        assert_propagated_matches_reference(&world, TOLERANCE);
        let stats = propagate_transforms(&mut world, &mut cache);
        assert_eq!(
            (stats.rebuilt, stats.updated),
            (false, 0),
            "round {round}: quiet"
        );
    }
}

/// Every node's world transform as bits, by entity.
fn world_bits(world: &World) -> Vec<(Entity, [u32; 10])> {
    let mut v: Vec<(Entity, [u32; 10])> = world
        .query::<(Entity, &WorldTransform)>()
        .with::<&LocalTransform>()
        .iter()
        .map(|(e, w)| {
            let (t, r, s) = (
                w.translation.to_array(),
                w.rotation.to_array(),
                w.scale.to_array(),
            );
            let b = [t[0], t[1], t[2], r[0], r[1], r[2], r[3], s[0], s[1], s[2]];
            (e, b.map(f32::to_bits))
        })
        .collect();
    v.sort_by_key(|(e, _)| e.to_bits());
    v
}

#[test]
fn a_loop_closed_by_hand_in_place_is_cut_and_the_cut_node_recomputed() {
    // Found in review: swapping two `Parent` values by hand closes a loop
    // a -> b -> a; the pass relinks (same nodes, same places) and the order
    // cuts the loop at b, whose own Parent did not change. b must still be
    // recomputed as the root it now is, like a fresh cache does.
    let mut world = World::new();
    let g = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    // b is stored before a; then b goes under a, and x under b.
    let b = world
        .spawn_child(g, LocalTransform::from_translation(Vec3::Y))
        .unwrap();
    let a = world
        .spawn_child(g, LocalTransform::from_translation(Vec3::Z))
        .unwrap();
    world.set_parent(b, a).unwrap();
    let x = world
        .spawn_child(b, LocalTransform::from_translation(Vec3::ONE))
        .unwrap();
    let mut cache = TransformCache::new();
    propagate_transforms(&mut world, &mut cache);
    propagate_transforms(&mut world, &mut cache);
    // In place: a takes x's Parent (b), x takes a's (g).
    let [Ok(pa), Ok(px)] = world.query_disjoint_mut::<&mut Parent, 2>([a, x]) else {
        panic!("both have a Parent");
    };
    std::mem::swap(pa, px);
    let stats = propagate_transforms(&mut world, &mut cache);
    assert!(stats.rebuilt);
    assert_eq!(stats.cycles_broken, 1);
    let incremental = world_bits(&world);
    let fresh = propagate_transforms(&mut world, &mut TransformCache::new());
    assert_eq!(fresh.cycles_broken, 1);
    assert_eq!(
        incremental,
        world_bits(&world),
        "as a fresh cache computes it"
    );
    assert_eq!(
        world.get::<&WorldTransform>(b).unwrap().translation,
        Vec3::Y,
        "b, cut to a root, is its own local transform"
    );
    // And opening the loop again (x back under b, a under g) recomputes b
    // under a once more.
    let [Ok(pa), Ok(px)] = world.query_disjoint_mut::<&mut Parent, 2>([a, x]) else {
        panic!("both have a Parent");
    };
    std::mem::swap(pa, px);
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.cycles_broken, 0);
    assert_propagated_matches_reference(&world, TOLERANCE);
}

/// A NaN or an infinity written into one node's local transform through a
/// plain query stays in that node's subtree, is reported by the pass (and
/// by entity), every other node stays exact, and fixing the value heals
/// the subtree.
#[test]
fn a_non_finite_local_stays_in_its_subtree_and_is_reported() {
    let mut world = World::new();
    let mut cache = TransformCache::new();
    let at = |t: Vec3| LocalTransform::from_translation(t);
    let root = world.spawn_node(at(Vec3::X));
    let [a, b] = [Vec3::Y, Vec3::Z].map(|t| world.spawn_child(root, at(t)).unwrap());
    let c = world.spawn_child(a, at(Vec3::Z)).unwrap();
    assert_eq!(propagate_transforms(&mut world, &mut cache).non_finite, 0);
    for poison in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        world.get::<&mut LocalTransform>(a).unwrap().translation.x = poison;
        for pass in 0..2 {
            // Written and counted by the pass after the write, and by every
            // pass while a NaN is there (a NaN never equals the cached copy;
            // an infinity does, and is not recomputed).
            let stats = propagate_transforms(&mut world, &mut cache);
            let written = if pass == 0 || poison.is_nan() { 2 } else { 0 };
            assert_eq!(stats.non_finite, written, "{poison}, pass {pass}");
            assert_eq!(stats.updated, written, "{poison}, pass {pass}");
            let mut named: Vec<Entity> = cache.non_finite_nodes().collect();
            named.sort();
            let mut expected = vec![a, c];
            expected.sort();
            assert_eq!(named, expected);
            assert_eq!(world_translation(&world, root), Vec3::X);
            assert_eq!(world_translation(&world, b), Vec3::new(1.0, 0.0, 1.0));
            assert!(!world_translation(&world, c).is_finite());
        }
        world.get::<&mut LocalTransform>(a).unwrap().translation.x = 0.0;
        let stats = propagate_transforms(&mut world, &mut cache);
        assert_eq!(stats.non_finite, 0);
        assert_eq!(cache.non_finite_nodes().count(), 0);
        assert_eq!(world_translation(&world, c), Vec3::new(1.0, 1.0, 1.0));
    }
}

#[test]
fn a_non_unit_rotation_written_by_hand_is_reported_and_never_grows() {
    let mut world = World::new();
    let mut cache = TransformCache::new();
    let root = world.spawn_node(LocalTransform::IDENTITY);
    let a = world.spawn_child(root, LocalTransform::IDENTITY).unwrap();
    let b = world
        .spawn_child(a, LocalTransform::from_translation(Vec3::X))
        .unwrap();
    let c = world.spawn_node(LocalTransform::IDENTITY);
    assert_eq!(propagate_transforms(&mut world, &mut cache).non_unit, 0);
    // |q|² = 4: a plain write, not normalised.
    world.get::<&mut LocalTransform>(a).unwrap().rotation = Quat::from_xyzw(0.0, 0.0, 0.0, 2.0);
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.non_unit, stats.non_finite), (2, 0));
    let mut named: Vec<Entity> = cache.non_unit_nodes().collect();
    named.sort();
    assert_eq!(named, vec![a, b]);
    // Used as it is: the offset below comes out scaled by |q|², and stays
    // so, pass after pass.
    assert_eq!(
        world.get::<&WorldTransform>(b).unwrap().translation,
        Vec3::X * 4.0
    );
    for _ in 0..3 {
        let stats = propagate_transforms(&mut world, &mut cache);
        assert_eq!((stats.updated, stats.non_unit), (0, 0));
        assert_eq!(
            world.get::<&WorldTransform>(b).unwrap().translation,
            Vec3::X * 4.0
        );
    }
    assert_eq!(
        world.get::<&WorldTransform>(c).unwrap().rotation,
        Quat::IDENTITY
    );
    // The node operations normalise.
    world
        .node_mut(a)
        .unwrap()
        .rotate(Quat::IDENTITY, TransformSpace::Local)
        .unwrap();
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!(stats.non_unit, 0);
    assert_eq!(cache.non_unit_nodes().count(), 0);
    assert_eq!(
        world.get::<&WorldTransform>(b).unwrap().translation,
        Vec3::X
    );
}
