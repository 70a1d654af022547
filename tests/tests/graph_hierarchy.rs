//! Behaviour tests of the hierarchy API (`SceneGraphExt`) and of `validate`
//! (docs/SEMANTICS.md §4).
//!
//! First every invalid input and its error (each refused edit must change
//! nothing), then the happy paths, then the hand-made inconsistencies that
//! `validate` has to find.

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::{
    HierarchyError, Inconsistency, Inherit, InitialTransform, LocalTransform, NodeError, Parent,
    SceneGraphExt, WorldTransform, node_bundle, parent_of, validate,
};
use hecs_scene_tests::{
    TOLERANCE, assert_transform_near, raw_children, raw_parent, reference_world_transform,
    snapshot, stored_local,
};

/// A root `g` and a chain `g → p → c`, all rotated and non-uniformly scaled.
struct Chain {
    g: Entity,
    p: Entity,
    c: Entity,
}

fn chain(world: &mut World) -> Chain {
    let g = world.spawn_node(LocalTransform::new(
        Vec3::new(1.0, 2.0, 3.0),
        Quat::from_axis_angle(Vec3::new(1.0, 1.0, 0.0).normalize(), 0.7),
        Vec3::new(2.0, 1.0, 0.5),
    ));
    let p = world
        .spawn_child(
            g,
            LocalTransform::new(
                Vec3::new(-1.0, 0.5, 2.0),
                Quat::from_rotation_y(0.5),
                Vec3::new(1.0, 3.0, 1.0),
            ),
        )
        .unwrap();
    let c = world
        .spawn_child(
            p,
            LocalTransform::new(
                Vec3::new(0.5, -1.0, 1.0),
                Quat::from_rotation_x(1.2),
                Vec3::new(0.5, 2.0, 1.5),
            ),
        )
        .unwrap();
    Chain { g, p, c }
}

/// Another root, rotated and non-uniformly scaled, to re-parent under.
fn other_root(world: &mut World) -> Entity {
    world.spawn_node(LocalTransform::new(
        Vec3::new(4.0, -2.0, 1.0),
        Quat::from_rotation_z(1.9),
        Vec3::new(3.0, 0.5, 2.0),
    ))
}

/// Makes `a ↔ b` a parent loop by moving `Parent` components by hand:
/// `a` root, `b` child of `a`, `t` child of `b`; `t`'s `Parent(b)` is moved
/// onto `a`. Returns `(a, b, t)`.
fn hand_made_loop(world: &mut World) -> (Entity, Entity, Entity) {
    let a = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    let b = world
        .spawn_child(a, LocalTransform::from_translation(Vec3::Y))
        .unwrap();
    let t = world
        .spawn_child(b, LocalTransform::from_translation(Vec3::Z))
        .unwrap();
    let to_b = world.remove_one::<Parent>(t).unwrap();
    world.insert_one(a, to_b).unwrap();
    (a, b, t)
}

type HierarchyCase<'a> = (
    &'a str,
    Box<dyn Fn(&mut World) -> Result<(), HierarchyError>>,
    HierarchyError,
);

#[test]
fn every_invalid_hierarchy_input_is_refused_with_its_error_and_changes_nothing() {
    let mut world = World::new();
    let Chain { g, p, c } = chain(&mut world);
    let zero = world.spawn_node(LocalTransform::from_scale(Vec3::new(1.0, 0.0, 1.0)));
    let under_zero = world
        .spawn_child(zero, LocalTransform::from_translation(Vec3::X))
        .unwrap();
    let plain = world.spawn((7u32,));
    let half = world.spawn((LocalTransform::IDENTITY,));
    let dead = world.spawn_node(LocalTransform::IDENTITY);
    world.despawn(dead).unwrap();
    let (looped, _, _) = hand_made_loop(&mut world);

    let cases: Vec<HierarchyCase> = vec![
        (
            "spawn_child under a dead entity",
            Box::new(move |w| w.spawn_child(dead, LocalTransform::IDENTITY).map(drop)),
            HierarchyError::NoSuchEntity(dead),
        ),
        (
            "spawn_child under a non-node",
            Box::new(move |w| w.spawn_child(plain, LocalTransform::IDENTITY).map(drop)),
            HierarchyError::NotANode(plain),
        ),
        (
            "spawn_child under an entity with LocalTransform only",
            Box::new(move |w| w.spawn_child(half, LocalTransform::IDENTITY).map(drop)),
            HierarchyError::NotANode(half),
        ),
        (
            "set_parent of a dead child",
            Box::new(move |w| w.set_parent(dead, g)),
            HierarchyError::NoSuchEntity(dead),
        ),
        (
            "set_parent under a dead parent",
            Box::new(move |w| w.set_parent(c, dead)),
            HierarchyError::NoSuchEntity(dead),
        ),
        (
            "set_parent of a non-node child",
            Box::new(move |w| w.set_parent(plain, g)),
            HierarchyError::NotANode(plain),
        ),
        (
            "set_parent under a non-node parent",
            Box::new(move |w| w.set_parent(c, half)),
            HierarchyError::NotANode(half),
        ),
        (
            "set_parent to itself",
            Box::new(move |w| w.set_parent(p, p)),
            HierarchyError::Cycle {
                child: p,
                parent: p,
            },
        ),
        (
            "set_parent under its child",
            Box::new(move |w| w.set_parent(p, c)),
            HierarchyError::Cycle {
                child: p,
                parent: c,
            },
        ),
        (
            "set_parent under its grandchild",
            Box::new(move |w| w.set_parent(g, c)),
            HierarchyError::Cycle {
                child: g,
                parent: c,
            },
        ),
        (
            "set_parent under a node whose ancestors loop",
            Box::new(move |w| w.set_parent(c, looped)),
            HierarchyError::CorruptHierarchy { node: looped },
        ),
        (
            "set_parent_keep_world of a dead child",
            Box::new(move |w| w.set_parent_keep_world(dead, g)),
            HierarchyError::NoSuchEntity(dead),
        ),
        (
            "set_parent_keep_world under a non-node parent",
            Box::new(move |w| w.set_parent_keep_world(c, plain)),
            HierarchyError::NotANode(plain),
        ),
        (
            "set_parent_keep_world to itself",
            Box::new(move |w| w.set_parent_keep_world(c, c)),
            HierarchyError::Cycle {
                child: c,
                parent: c,
            },
        ),
        (
            "set_parent_keep_world under its grandchild",
            Box::new(move |w| w.set_parent_keep_world(g, c)),
            HierarchyError::Cycle {
                child: g,
                parent: c,
            },
        ),
        (
            "set_parent_keep_world under a node whose ancestors loop",
            Box::new(move |w| w.set_parent_keep_world(c, looped)),
            HierarchyError::CorruptHierarchy { node: looped },
        ),
        (
            "set_parent_keep_world under a zero-scaled parent",
            Box::new(move |w| w.set_parent_keep_world(c, zero)),
            HierarchyError::SingularScale {
                child: c,
                parent: zero,
            },
        ),
        (
            "set_parent_keep_world under a child of a zero-scaled node",
            Box::new(move |w| w.set_parent_keep_world(c, under_zero)),
            HierarchyError::SingularScale {
                child: c,
                parent: under_zero,
            },
        ),
        (
            "detach a dead entity",
            Box::new(move |w| w.detach(dead)),
            HierarchyError::NoSuchEntity(dead),
        ),
        (
            "detach a non-node",
            Box::new(move |w| w.detach(half)),
            HierarchyError::NotANode(half),
        ),
        (
            "detach_keep_world a dead entity",
            Box::new(move |w| w.detach_keep_world(dead)),
            HierarchyError::NoSuchEntity(dead),
        ),
        (
            "detach_keep_world a non-node",
            Box::new(move |w| w.detach_keep_world(plain)),
            HierarchyError::NotANode(plain),
        ),
        (
            "despawn_node a dead entity",
            Box::new(move |w| w.despawn_node(dead)),
            HierarchyError::NoSuchEntity(dead),
        ),
        (
            "despawn_node a non-node",
            Box::new(move |w| w.despawn_node(plain)),
            HierarchyError::NotANode(plain),
        ),
        (
            "despawn_recursive a dead entity",
            Box::new(move |w| w.despawn_recursive(dead).map(drop)),
            HierarchyError::NoSuchEntity(dead),
        ),
        (
            "despawn_recursive a non-node",
            Box::new(move |w| w.despawn_recursive(half).map(drop)),
            HierarchyError::NotANode(half),
        ),
    ];

    for (what, edit, expected) in cases {
        let before = snapshot(&world);
        assert_eq!(edit(&mut world), Err(expected), "{what}");
        assert_eq!(snapshot(&world), before, "{what} changed the world");
    }

    let node_cases: [(&str, Entity, NodeError); 3] = [
        ("a dead entity", dead, NodeError::NoSuchEntity(dead)),
        ("a non-node", plain, NodeError::NotANode(plain)),
        (
            "a LocalTransform-only entity",
            half,
            NodeError::NotANode(half),
        ),
    ];
    for (what, entity, expected) in node_cases {
        assert_eq!(
            world.node(entity).err(),
            Some(expected.clone()),
            "node of {what}"
        );
        assert_eq!(
            world.node_mut(entity).err(),
            Some(expected),
            "node_mut of {what}"
        );
    }
}

#[test]
fn hierarchy_errors_name_the_entities_in_their_message() {
    let mut world = World::new();
    let Chain { g, c, .. } = chain(&mut world);
    let message = world.set_parent(g, c).unwrap_err().to_string();
    assert!(message.contains(&format!("{g:?}")), "{message}");
    assert!(message.contains(&format!("{c:?}")), "{message}");
    let message = world.set_parent(c, c).unwrap_err().to_string();
    assert!(message.contains(&format!("{c:?}")), "{message}");
}

#[test]
fn spawn_child_refused_spawns_nothing() {
    let mut world = World::new();
    let plain = world.spawn(("not a node",));
    let count = world.len();
    assert_eq!(
        world.spawn_child(plain, LocalTransform::IDENTITY),
        Err(HierarchyError::NotANode(plain))
    );
    assert_eq!(world.len(), count);
}

#[test]
fn spawn_node_creates_root_with_the_node_bundle() {
    let mut world = World::new();
    let local = LocalTransform::new(
        Vec3::new(1.0, 2.0, 3.0),
        Quat::from_rotation_x(0.3),
        Vec3::new(2.0, 1.0, 1.0),
    );
    let n = world.spawn_node(local);
    assert_eq!(raw_parent(&world, n), None);
    // Every node carries a (possibly empty) `Children` list.
    assert!(world.get::<&hecs_scene::Children>(n).unwrap().is_empty());
    assert_eq!(stored_local(&world, n), local);
    assert_eq!(
        *world.get::<&WorldTransform>(n).unwrap(),
        WorldTransform::from(local)
    );
    assert_eq!(*world.get::<&Inherit>(n).unwrap(), Inherit::ALL);
    assert_eq!(
        world.get::<&InitialTransform>(n).unwrap().0,
        LocalTransform::IDENTITY
    );
    let node = world.node(n).unwrap();
    assert_eq!(node.parent(), None);
    assert!(node.children().is_empty());
}

#[test]
fn node_bundle_with_extra_components_becomes_a_child_through_set_parent() {
    struct Lamp(u8);
    let mut world = World::new();
    let room = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    let mut builder = hecs::EntityBuilder::new();
    builder
        .add_bundle(node_bundle(LocalTransform::from_translation(Vec3::Y)))
        .add(Lamp(3));
    let lamp = world.spawn(builder.build());
    world.set_parent(lamp, room).unwrap();
    assert_eq!(world.node(lamp).unwrap().parent(), Some(room));
    assert_eq!(raw_children(&world, room), vec![lamp]);
    assert_eq!(world.get::<&Lamp>(lamp).unwrap().0, 3);
    assert_eq!(
        world.node(lamp).unwrap().world_position(),
        Vec3::new(1.0, 1.0, 0.0)
    );
    assert!(validate(&world).is_empty());
}

#[test]
fn spawn_child_appends_children_in_insertion_order() {
    let mut world = World::new();
    let root = world.spawn_node(LocalTransform::IDENTITY);
    let kids: Vec<Entity> = (0..6)
        .map(|i| {
            world
                .spawn_child(root, LocalTransform::from_translation(Vec3::X * i as f32))
                .unwrap()
        })
        .collect();
    assert_eq!(raw_children(&world, root), kids);
    assert_eq!(world.node(root).unwrap().children(), kids);
    for &k in &kids {
        assert_eq!(raw_parent(&world, k), Some(root));
    }
    assert!(validate(&world).is_empty());
}

#[test]
fn set_parent_removes_from_old_parent_keeping_sibling_order() {
    let mut world = World::new();
    let a = world.spawn_node(LocalTransform::IDENTITY);
    let b = world.spawn_node(LocalTransform::IDENTITY);
    let kids: Vec<Entity> = (0..4)
        .map(|_| world.spawn_child(a, LocalTransform::IDENTITY).unwrap())
        .collect();
    let u = world.spawn_child(b, LocalTransform::IDENTITY).unwrap();

    world.set_parent(kids[1], b).unwrap();

    // Not OGRE's swap-with-last removal: the remaining order is kept.
    assert_eq!(raw_children(&world, a), vec![kids[0], kids[2], kids[3]]);
    assert_eq!(raw_children(&world, b), vec![u, kids[1]]);
    assert_eq!(raw_parent(&world, kids[1]), Some(b));
    assert!(validate(&world).is_empty());
}

#[test]
fn set_parent_to_the_current_parent_keeps_the_place_among_siblings() {
    let mut world = World::new();
    let a = world.spawn_node(LocalTransform::IDENTITY);
    let kids: Vec<Entity> = (0..3)
        .map(|_| world.spawn_child(a, LocalTransform::IDENTITY).unwrap())
        .collect();
    let before = snapshot(&world);
    world.set_parent(kids[0], a).unwrap();
    assert_eq!(snapshot(&world), before);
    world.set_parent_keep_world(kids[0], a).unwrap();
    assert_eq!(raw_children(&world, a), kids);
}

#[test]
fn set_parent_of_a_root_makes_it_the_last_child() {
    let mut world = World::new();
    let a = world.spawn_node(LocalTransform::IDENTITY);
    let first = world.spawn_child(a, LocalTransform::IDENTITY).unwrap();
    let r = world.spawn_node(LocalTransform::IDENTITY);
    world.set_parent(r, a).unwrap();
    assert_eq!(raw_children(&world, a), vec![first, r]);
    assert_eq!(world.node(r).unwrap().parent(), Some(a));
    assert!(validate(&world).is_empty());
}

#[test]
fn set_parent_keeps_the_local_transform_so_the_world_transform_follows() {
    let mut world = World::new();
    let Chain { c, .. } = chain(&mut world);
    let q = other_root(&mut world);
    let local = stored_local(&world, c);

    world.set_parent(c, q).unwrap();

    assert_eq!(stored_local(&world, c), local);
    let expected = reference_world_transform(&world, c).unwrap();
    let q_world = WorldTransform::from(stored_local(&world, q));
    // Dp = Pq * (Ps ∘ p) + Pp under the new parent.
    let p = q_world.rotation * (q_world.scale * local.translation) + q_world.translation;
    assert!(expected.translation.abs_diff_eq(p, 1e-4));
    assert_transform_near(
        &world.node(c).unwrap().world_transform(),
        &expected,
        TOLERANCE,
        "handle after set_parent",
    );
}

#[test]
fn set_parent_rejects_self_as_parent_and_changes_nothing() {
    let mut world = World::new();
    let Chain { p, .. } = chain(&mut world);
    let before = snapshot(&world);
    assert_eq!(
        world.set_parent(p, p),
        Err(HierarchyError::Cycle {
            child: p,
            parent: p
        })
    );
    assert_eq!(snapshot(&world), before);
}

#[test]
fn set_parent_rejects_cycle_through_a_descendant_and_changes_nothing() {
    let mut world = World::new();
    let Chain { g, p, c } = chain(&mut world);
    let q = other_root(&mut world);
    world.set_parent(q, c).unwrap();
    let before = snapshot(&world);
    for (child, parent) in [(g, p), (g, c), (g, q), (p, q), (c, q)] {
        assert_eq!(
            world.set_parent(child, parent),
            Err(HierarchyError::Cycle { child, parent })
        );
        assert_eq!(
            world.set_parent_keep_world(child, parent),
            Err(HierarchyError::Cycle { child, parent })
        );
        assert_eq!(snapshot(&world), before, "{child:?} under {parent:?}");
    }
    assert!(validate(&world).is_empty());
}

#[test]
fn set_parent_keep_world_keeps_the_derived_transform() {
    for inherit in [
        Inherit::ALL,
        Inherit::NONE,
        Inherit {
            orientation: false,
            scale: true,
        },
        Inherit {
            orientation: true,
            scale: false,
        },
    ] {
        let mut world = World::new();
        let Chain { p, c, .. } = chain(&mut world);
        let q = other_root(&mut world);
        let q_child = world
            .spawn_child(
                q,
                LocalTransform::new(
                    Vec3::new(0.3, 0.2, -1.0),
                    Quat::from_rotation_x(-0.8),
                    Vec3::new(1.0, 0.25, 4.0),
                ),
            )
            .unwrap();
        world.node_mut(c).unwrap().set_inherit(inherit);
        let before = reference_world_transform(&world, c).unwrap();

        world.set_parent_keep_world(c, q_child).unwrap();
        assert_eq!(raw_parent(&world, c), Some(q_child));
        assert_eq!(raw_children(&world, q_child), vec![c]);
        assert!(raw_children(&world, p).is_empty());
        let after = reference_world_transform(&world, c).unwrap();
        assert_transform_near(&after, &before, TOLERANCE, &format!("{inherit:?} moved"));
        assert_transform_near(
            &world.node(c).unwrap().world_transform(),
            &before,
            TOLERANCE,
            &format!("{inherit:?} handle"),
        );

        // And back to a root.
        world.detach_keep_world(c).unwrap();
        assert_eq!(raw_parent(&world, c), None);
        let root = reference_world_transform(&world, c).unwrap();
        assert_transform_near(&root, &before, TOLERANCE, &format!("{inherit:?} detached"));
        assert!(validate(&world).is_empty());
    }
}

#[test]
fn set_parent_keep_world_refuses_a_zero_scaled_parent_and_changes_nothing() {
    let mut world = World::new();
    let Chain { c, .. } = chain(&mut world);
    let zero = world.spawn_node(LocalTransform::from_scale(Vec3::new(2.0, 2.0, 0.0)));
    let before = snapshot(&world);
    assert_eq!(
        world.set_parent_keep_world(c, zero),
        Err(HierarchyError::SingularScale {
            child: c,
            parent: zero
        })
    );
    assert_eq!(snapshot(&world), before);
    // Keeping the local transform needs no division, so that is allowed.
    world.set_parent(c, zero).unwrap();
    assert_eq!(raw_parent(&world, c), Some(zero));
}

#[test]
fn detach_makes_a_root_that_keeps_its_local_transform() {
    let mut world = World::new();
    let Chain { p, c, .. } = chain(&mut world);
    let local = stored_local(&world, p);
    world.detach(p).unwrap();
    assert_eq!(raw_parent(&world, p), None);
    assert_eq!(stored_local(&world, p), local);
    assert_eq!(raw_children(&world, p), vec![c]);
    assert_eq!(
        world.node(p).unwrap().world_transform(),
        WorldTransform::from(local)
    );
    assert!(validate(&world).is_empty());
}

#[test]
fn detach_leaves_an_empty_children_list_on_a_parent_left_childless() {
    let mut world = World::new();
    let Chain { g, p, .. } = chain(&mut world);
    world.detach(p).unwrap();
    assert!(world.get::<&hecs_scene::Children>(g).unwrap().is_empty());
    assert!(validate(&world).is_empty());
}

#[test]
fn detach_of_a_root_changes_nothing() {
    let mut world = World::new();
    let Chain { g, .. } = chain(&mut world);
    let before = snapshot(&world);
    world.detach(g).unwrap();
    world.detach_keep_world(g).unwrap();
    assert_eq!(snapshot(&world), before);
}

#[test]
fn detach_keep_world_sets_the_local_transform_to_the_derived_one() {
    let mut world = World::new();
    let Chain { c, .. } = chain(&mut world);
    world.node_mut(c).unwrap().set_inherit_scale(false);
    let derived = reference_world_transform(&world, c).unwrap();
    world.detach_keep_world(c).unwrap();
    let local = WorldTransform::from(stored_local(&world, c));
    assert_transform_near(&local, &derived, TOLERANCE, "local after detach_keep_world");
    assert_eq!(raw_parent(&world, c), None);
}

#[test]
fn despawn_node_makes_its_children_roots_keeping_their_local_transforms() {
    let mut world = World::new();
    let Chain { g, p, c } = chain(&mut world);
    let sibling = world.spawn_child(g, LocalTransform::IDENTITY).unwrap();
    let c2 = world
        .spawn_child(p, LocalTransform::from_translation(Vec3::Z))
        .unwrap();
    let grandchild = world.spawn_child(c, LocalTransform::IDENTITY).unwrap();
    let (local_c, local_c2) = (stored_local(&world, c), stored_local(&world, c2));

    world.despawn_node(p).unwrap();

    assert!(!world.contains(p));
    assert_eq!(raw_children(&world, g), vec![sibling]);
    for (kid, local) in [(c, local_c), (c2, local_c2)] {
        assert_eq!(raw_parent(&world, kid), None);
        assert_eq!(stored_local(&world, kid), local);
        assert_eq!(
            world.node(kid).unwrap().world_transform(),
            WorldTransform::from(local)
        );
    }
    assert_eq!(raw_parent(&world, grandchild), Some(c));
    assert_eq!(raw_children(&world, c), vec![grandchild]);
    assert!(validate(&world).is_empty());
}

#[test]
fn despawn_recursive_removes_the_subtree_and_returns_its_size() {
    let mut world = World::new();
    let Chain { g, p, c } = chain(&mut world);
    let sibling = world.spawn_child(g, LocalTransform::IDENTITY).unwrap();
    let c2 = world.spawn_child(p, LocalTransform::IDENTITY).unwrap();
    let grandchild = world.spawn_child(c, LocalTransform::IDENTITY).unwrap();
    let bystander = world.spawn_node(LocalTransform::IDENTITY);

    assert_eq!(world.despawn_recursive(p), Ok(4));

    for e in [p, c, c2, grandchild] {
        assert!(!world.contains(e), "{e:?} survived");
    }
    assert!(world.contains(bystander));
    assert_eq!(raw_children(&world, g), vec![sibling]);
    assert_eq!(world.len(), 3);
    assert!(validate(&world).is_empty());
}

#[test]
fn despawn_recursive_of_a_leaf_despawns_one_entity() {
    let mut world = World::new();
    let Chain { p, c, .. } = chain(&mut world);
    assert_eq!(world.despawn_recursive(c), Ok(1));
    assert!(world.get::<&hecs_scene::Children>(p).unwrap().is_empty());
    assert!(validate(&world).is_empty());
}

#[test]
fn node_handles_report_parent_and_children() {
    let mut world = World::new();
    let Chain { g, p, c } = chain(&mut world);
    let node = world.node(p).unwrap();
    assert_eq!(node.entity(), p);
    assert_eq!(node.parent(), Some(g));
    assert_eq!(node.children(), vec![c]);
    assert_eq!(world.node_mut(c).unwrap().parent(), Some(p));
    assert_eq!(parent_of(&world, c), Some(p));
    assert_eq!(parent_of(&world, g), None);
}

#[test]
fn orphan_of_a_despawned_parent_reports_no_parent() {
    let mut world = World::new();
    let Chain { p, c, .. } = chain(&mut world);
    world.despawn(p).unwrap();
    assert_eq!(raw_parent(&world, c), Some(p));
    assert_eq!(parent_of(&world, c), None);
    assert_eq!(world.node(c).unwrap().parent(), None);
    assert_eq!(
        world.node(c).unwrap().world_transform(),
        WorldTransform::from(stored_local(&world, c))
    );
}

#[test]
fn validate_finds_nothing_after_api_edits() {
    let mut world = World::new();
    let Chain { g, p, c } = chain(&mut world);
    let q = other_root(&mut world);
    assert!(validate(&world).is_empty());
    let extra: Vec<Entity> = (0..3)
        .map(|_| world.spawn_child(c, LocalTransform::IDENTITY).unwrap())
        .collect();
    world.set_parent(extra[1], q).unwrap();
    world.set_parent_keep_world(p, q).unwrap();
    world.detach(extra[0]).unwrap();
    world.detach_keep_world(c).unwrap();
    world.set_parent(g, extra[2]).unwrap();
    world.despawn_node(c).unwrap();
    assert!(matches!(
        world.set_parent(q, p),
        Err(HierarchyError::Cycle { .. })
    ));
    world.despawn_recursive(q).unwrap();
    assert!(validate(&world).is_empty(), "{:?}", validate(&world));
}

#[test]
fn validate_reports_dangling_parent_after_despawn_behind_the_api() {
    let mut world = World::new();
    let Chain { p, c, .. } = chain(&mut world);
    world.despawn(p).unwrap();
    // `g` still lists the dead `p` as a child, too.
    let found = validate(&world);
    assert!(
        found.contains(&Inconsistency::DanglingParent { node: c, parent: p }),
        "{found:?}"
    );
}

#[test]
fn validate_reports_exactly_dangling_parent_when_a_root_is_despawned_by_hand() {
    let mut world = World::new();
    let a = world.spawn_node(LocalTransform::IDENTITY);
    let b = world.spawn_child(a, LocalTransform::IDENTITY).unwrap();
    world.despawn(a).unwrap();
    assert_eq!(
        validate(&world),
        vec![Inconsistency::DanglingParent { node: b, parent: a }]
    );
}

#[test]
fn validate_reports_missing_child_when_children_is_removed_by_hand() {
    let mut world = World::new();
    let a = world.spawn_node(LocalTransform::IDENTITY);
    let b = world.spawn_child(a, LocalTransform::IDENTITY).unwrap();
    let children = world.remove_one::<hecs_scene::Children>(a).unwrap();
    assert_eq!(children.as_slice(), &[b]);
    assert_eq!(
        validate(&world),
        vec![Inconsistency::MissingChild { parent: a, node: b }]
    );
}

#[test]
fn validate_reports_stray_child_when_parent_is_removed_by_hand() {
    let mut world = World::new();
    let a = world.spawn_node(LocalTransform::IDENTITY);
    let b = world.spawn_child(a, LocalTransform::IDENTITY).unwrap();
    world.remove_one::<Parent>(b).unwrap();
    assert_eq!(
        validate(&world),
        vec![Inconsistency::StrayChild {
            parent: a,
            child: b
        }]
    );
}

#[test]
fn validate_reports_stray_and_missing_children_when_children_is_moved_by_hand() {
    let mut world = World::new();
    let a = world.spawn_node(LocalTransform::IDENTITY);
    let b = world.spawn_child(a, LocalTransform::IDENTITY).unwrap();
    let other = world.spawn_node(LocalTransform::IDENTITY);
    let children = world.remove_one::<hecs_scene::Children>(a).unwrap();
    world.insert_one(other, children).unwrap();
    let found = validate(&world);
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found.contains(&Inconsistency::MissingChild { parent: a, node: b }));
    assert!(found.contains(&Inconsistency::StrayChild {
        parent: other,
        child: b
    }));
}

#[test]
fn reattaching_after_a_hand_removed_parent_lists_the_child_once() {
    // With `b`'s `Parent` removed by hand, `a`'s `Children` still lists it;
    // re-attaching it through the API must not list it a second time.
    let mut world = World::new();
    let a = world.spawn_node(LocalTransform::IDENTITY);
    let b = world.spawn_child(a, LocalTransform::IDENTITY).unwrap();
    world.remove_one::<Parent>(b).unwrap();
    assert_eq!(
        validate(&world),
        vec![Inconsistency::StrayChild {
            parent: a,
            child: b
        }]
    );
    world.set_parent(b, a).unwrap();
    assert_eq!(raw_children(&world, a), vec![b]);
    assert!(validate(&world).is_empty());
}

#[test]
fn validate_reports_cycle_made_by_moving_parent_components() {
    let mut world = World::new();
    let (a, b, t) = hand_made_loop(&mut world);
    let found = validate(&world);
    let cycles: Vec<&Vec<Entity>> = found
        .iter()
        .filter_map(|i| match i {
            Inconsistency::Cycle { nodes } => Some(nodes),
            _ => None,
        })
        .collect();
    assert_eq!(cycles.len(), 1, "{found:?}");
    let mut nodes = cycles[0].clone();
    // Each node's parent is the next one.
    for (i, &n) in nodes.iter().enumerate() {
        assert_eq!(raw_parent(&world, n), Some(nodes[(i + 1) % nodes.len()]));
    }
    nodes.sort_by_key(|e| e.to_bits());
    let mut expected = vec![a, b];
    expected.sort_by_key(|e| e.to_bits());
    assert_eq!(nodes, expected);
    // `t` lost its `Parent` but `b` still lists it; `a` is not in `b`'s list.
    assert!(found.contains(&Inconsistency::StrayChild {
        parent: b,
        child: t
    }));
    assert!(found.contains(&Inconsistency::MissingChild { parent: b, node: a }));
}

#[test]
fn validate_reports_hierarchy_components_on_a_non_node() {
    let mut world = World::new();
    let a = world.spawn_node(LocalTransform::IDENTITY);
    let b = world.spawn_child(a, LocalTransform::IDENTITY).unwrap();
    world.remove_one::<WorldTransform>(b).unwrap();
    let found = validate(&world);
    assert!(
        found.contains(&Inconsistency::NotANode { entity: b }),
        "{found:?}"
    );
    assert!(found.contains(&Inconsistency::StrayChild {
        parent: a,
        child: b
    }));
}

#[test]
fn validate_changes_nothing() {
    let mut world = World::new();
    let (a, _, _) = hand_made_loop(&mut world);
    let Chain { p, .. } = chain(&mut world);
    world.despawn(p).unwrap();
    let before = snapshot(&world);
    let first = validate(&world);
    assert!(!first.is_empty());
    assert_eq!(snapshot(&world), before);
    assert_eq!(validate(&world), first);
    assert!(world.contains(a));
}

#[test]
fn a_child_listed_twice_is_reported_and_a_reparent_drops_every_copy() {
    // A list names a child twice after edits behind the API's back (a
    // `Parent` moved by hand from one node to another, then `set_parent`),
    // or when a saved one is read back: made here through serde.
    let mut world = World::new();
    let (a, b) = (
        world.spawn_node(LocalTransform::IDENTITY),
        world.spawn_node(LocalTransform::IDENTITY),
    );
    let c = world.spawn_child(a, LocalTransform::IDENTITY).unwrap();
    let saved = serde_json::to_string(&*world.get::<&hecs_scene::Children>(a).unwrap()).unwrap();
    let twice = format!("[{0},{0}]", saved.trim_matches(['[', ']']));
    let children: hecs_scene::Children = serde_json::from_str(&twice).unwrap();
    world.insert_one(a, children).unwrap();
    assert_eq!(raw_children(&world, a), vec![c, c]);
    assert!(
        validate(&world).contains(&Inconsistency::DuplicateChild {
            parent: a,
            child: c
        }),
        "{:?}",
        validate(&world)
    );

    world.set_parent(c, b).unwrap();
    assert_eq!(raw_children(&world, a), Vec::<Entity>::new());
    assert_eq!(raw_children(&world, b), vec![c]);
    assert_eq!(validate(&world), vec![]);
}

#[test]
fn reparenting_out_of_a_long_list_keeps_the_siblings_in_order() {
    // Twenty children: the search goes eight entries at a time, so these
    // are the first, a block's last and next, and the last of the tail.
    let mut world = World::new();
    let (root, other) = (
        world.spawn_node(LocalTransform::IDENTITY),
        world.spawn_node(LocalTransform::IDENTITY),
    );
    let mut kids: Vec<Entity> = (0..20)
        .map(|_| world.spawn_child(root, LocalTransform::IDENTITY).unwrap())
        .collect();
    for i in [19, 15, 8, 7, 0] {
        world.set_parent(kids[i], other).unwrap();
        let moved = kids.remove(i);
        assert_eq!(raw_children(&world, root), kids, "after moving child {i}");
        assert_eq!(raw_children(&world, other).last(), Some(&moved));
    }
    assert_eq!(validate(&world), vec![]);
}
