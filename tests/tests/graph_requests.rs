//! Hierarchy requests (`ChildOf`): spawning, re-parenting and attaching
//! through a `hecs::CommandBuffer` from inside a query loop and through a
//! plain `World::spawn` of a bundle, refused requests reported by entity,
//! and plain despawns dropped from `Children` (docs/ARCHITECTURE.md,
//! "Deferred hierarchy").

use glam::Vec3;
use hecs::{CommandBuffer, Entity, EntityBuilder, World};
use hecs_scene::{
    Aabb, ChildOf, Children, HierarchyError, LocalBounds, LocalTransform, RefusedRequest, Scene,
    SceneGraphExt, TransformCache, attached_node, node_bundle, parent_of, propagate_transforms,
    validate,
};
use hecs_scene_tests::{assert_propagated_matches_reference, stored_world};

/// A marker for the ships of the test's game.
struct Ship;

/// A node's bundle with a request to hang from `parent`, as a tuple.
fn requested(local: LocalTransform, parent: Entity) -> impl hecs::DynamicBundle {
    let (l, w, i, initial, c, o) = node_bundle(local);
    (l, w, i, initial, c, o, ChildOf(parent))
}

fn children(world: &World, e: Entity) -> Vec<Entity> {
    world
        .get::<&Children>(e)
        .map(|c| c.to_vec())
        .unwrap_or_default()
}

#[test]
fn a_command_buffer_spawns_reparents_and_despawns_from_inside_a_query_loop() {
    let mut world = World::new();
    let mut cache = TransformCache::new();
    let ships: Vec<Entity> = (0..3)
        .map(|i| {
            let mut b = EntityBuilder::new();
            b.add_bundle(node_bundle(LocalTransform::from_translation(
                Vec3::X * i as f32,
            )))
            .add(Ship);
            world.spawn(b.build())
        })
        .collect();
    propagate_transforms(&mut world, &mut cache);

    // Frame 1: every ship fires two shots.
    let mut cmd = CommandBuffer::new();
    for (ship, _) in world.query::<(Entity, &Ship)>().iter() {
        for k in 0..2 {
            let mut shot = EntityBuilder::new();
            shot.add_bundle(node_bundle(LocalTransform::from_translation(
                Vec3::Z * (k + 1) as f32,
            )))
            .add(ChildOf(ship));
            cmd.spawn(shot.build());
        }
    }
    cmd.run_on(&mut world);
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.child_requests, stats.refused_requests), (6, 0));
    assert_eq!(
        world.query::<&ChildOf>().iter().count(),
        0,
        "requests are consumed"
    );
    for &s in &ships {
        let shots = children(&world, s);
        assert_eq!(shots.len(), 2);
        // In spawn order.
        assert_eq!(stored_world(&world, shots[0]).translation.z, 1.0);
        assert_eq!(stored_world(&world, shots[1]).translation.z, 2.0);
    }
    assert_propagated_matches_reference(&world, 1e-6);
    assert_eq!(validate(&world), vec![]);

    // Frame 2: the first ship's shots move to the last ship, the middle
    // ship's first shot is despawned.
    let first_shots = children(&world, ships[0]);
    let doomed = children(&world, ships[1])[0];
    let mut cmd = CommandBuffer::new();
    for (ship, _) in world.query::<(Entity, &Ship)>().iter() {
        if ship == ships[0] {
            for &s in &first_shots {
                cmd.insert_one(s, ChildOf(ships[2]));
            }
        }
        if ship == ships[1] {
            cmd.despawn(doomed);
        }
    }
    cmd.run_on(&mut world);
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.child_requests, stats.refused_requests), (2, 0));
    assert!(children(&world, ships[0]).is_empty());
    assert_eq!(children(&world, ships[2])[2..], first_shots[..]);
    assert_eq!(
        children(&world, ships[1]).len(),
        1,
        "the despawned shot is dropped"
    );
    assert_eq!(validate(&world), vec![]);
    assert_propagated_matches_reference(&world, 1e-6);
    assert_eq!(
        stored_world(&world, first_shots[1]).translation,
        Vec3::new(2.0, 0.0, 2.0)
    );
}

#[test]
fn a_plain_spawn_of_a_bundle_with_child_of_is_linked_by_the_next_pass() {
    let mut world = World::new();
    let root = world.spawn_node(LocalTransform::from_translation(Vec3::Y));
    let child = world.spawn(requested(LocalTransform::from_translation(Vec3::X), root));
    let mut scene = Scene::new();
    let report = scene.update(&mut world, 0.0);
    assert_eq!(report.propagation.child_requests, 1);
    assert_eq!(parent_of(&world, child), Some(root));
    assert_eq!(
        stored_world(&world, child).translation,
        Vec3::new(1.0, 1.0, 0.0)
    );
    assert_eq!(validate(&world), vec![]);
}

#[test]
fn refused_requests_are_reported_by_entity_and_change_nothing_else() {
    let mut world = World::new();
    let mut cache = TransformCache::new();
    let root = world.spawn_node(LocalTransform::IDENTITY);
    let child = world.spawn_child(root, LocalTransform::IDENTITY).unwrap();
    let gone = world.spawn(());
    world.despawn(gone).unwrap();
    let plain = world.spawn((7u32,));
    propagate_transforms(&mut world, &mut cache);
    // A cycle, a dead parent, a parent that is not a node.
    world.insert_one(root, ChildOf(child)).unwrap();
    let orphan = world.spawn(requested(LocalTransform::IDENTITY, gone));
    let stray = world.spawn(requested(LocalTransform::IDENTITY, plain));
    let stats = propagate_transforms(&mut world, &mut cache);
    assert_eq!((stats.child_requests, stats.refused_requests), (0, 3));
    let mut refused = cache.refused_requests().to_vec();
    refused.sort_by_key(|r| r.entity);
    let mut expected = vec![
        RefusedRequest {
            entity: root,
            parent: child,
            error: HierarchyError::Cycle {
                child: root,
                parent: child,
            },
        },
        RefusedRequest {
            entity: orphan,
            parent: gone,
            error: HierarchyError::NoSuchEntity(gone),
        },
        RefusedRequest {
            entity: stray,
            parent: plain,
            error: HierarchyError::NotANode(plain),
        },
    ];
    expected.sort_by_key(|r| r.entity);
    assert_eq!(refused, expected);
    assert!(refused[0].to_string().contains("refused"), "{}", refused[0]);
    assert_eq!(parent_of(&world, root), None);
    assert_eq!(parent_of(&world, child), Some(root));
    assert_eq!(
        (parent_of(&world, orphan), parent_of(&world, stray)),
        (None, None)
    );
    assert_eq!(world.query::<&ChildOf>().iter().count(), 0);
    assert_eq!(validate(&world), vec![]);
    // The next pass has nothing to report.
    assert_eq!(
        propagate_transforms(&mut world, &mut cache).refused_requests,
        0
    );
    assert!(cache.refused_requests().is_empty());
}

#[test]
fn child_of_on_an_object_attaches_it_and_moves_it_from_another_node() {
    let mut world = World::new();
    let mut scene = Scene::new();
    let a = world.spawn_node(LocalTransform::IDENTITY);
    let b = world.spawn_node(LocalTransform::from_translation(Vec3::X * 10.0));
    let aabb = Aabb::from_center(Vec3::ZERO, Vec3::ONE).unwrap();
    let crate_box = world.spawn((LocalBounds(aabb), ChildOf(a)));
    scene.update(&mut world, 0.0);
    assert_eq!(attached_node(&world, crate_box), Some(a));
    world.insert_one(crate_box, ChildOf(b)).unwrap();
    let report = scene.update(&mut world, 0.0);
    assert_eq!(report.propagation.child_requests, 1);
    assert_eq!(attached_node(&world, crate_box), Some(b));
    let bounds = scene.bounds().object_bounds(crate_box).unwrap();
    assert_eq!(bounds.min(), Vec3::new(9.0, -1.0, -1.0));
    assert_eq!(validate(&world), vec![]);
}

/// A child spawned and despawned by plain hecs between two passes is never
/// seen by the cache; the next pass that relinks another node (the same
/// nodes in the same places, so a relink and not a rebuild) still drops it
/// from its parent's `Children`.
#[test]
fn a_relink_drops_a_child_the_cache_never_saw() {
    use hecs_scene::{
        Children, LocalTransform, SceneGraphExt, TransformCache, propagate_transforms, validate,
    };

    let mut world = hecs::World::new();
    let mut cache = TransformCache::new();
    let (a, b) = (
        world.spawn_node(LocalTransform::IDENTITY),
        world.spawn_node(LocalTransform::IDENTITY),
    );
    let moved = world
        .spawn_child(a, LocalTransform::IDENTITY)
        .expect("a live parent");
    propagate_transforms(&mut world, &mut cache);
    let ghost = world
        .spawn_child(a, LocalTransform::IDENTITY)
        .expect("a live parent");
    world.despawn(ghost).expect("live"); // behind the API's back
    world.set_parent(moved, b).expect("no cycle");
    let stats = propagate_transforms(&mut world, &mut cache);
    assert!(stats.rebuilt);
    assert!(world.get::<&Children>(a).map_or(true, |c| c.is_empty()));
    assert_eq!(validate(&world), vec![]);
}
