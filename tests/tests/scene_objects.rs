//! Attached objects (docs/SEMANTICS.md §7, "Attached objects" and
//! "Visibility"): attaching and detaching, the errors (each of which changes
//! nothing), `Objects` and `AttachedTo` kept in step, objects by name, the
//! three despawn calls, `set_visible` / `flip_visibility` with and without
//! cascade, and `validate` after breakage made behind the API's back, with
//! the queries still answering (and skipping what is gone).

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::{
    Aabb, AttachedTo, AutoTrack, BoundsCache, HierarchyError, Inconsistency, LocalBounds,
    LocalTransform, Name, Objects, QueryFilter, QueryHit, QueryMask, SceneGraphExt, TransformCache,
    Visible, WorldTransform, attached_node, node_bundle, propagate_transforms, track_targets,
    update_bounds, validate,
};
use hecs_scene_tests::{EntityState, raw_children, snapshot};
use proptest::prelude::*;
use proptest::sample::Index;
use std::collections::HashMap;

// ---------------------------------------------------------------------------
// Helpers

/// Everything an attach, detach, despawn or visibility call may change: the
/// hierarchy and transforms ([`snapshot`]) plus, per entity, the object
/// components (compared by value).
#[derive(Clone, Debug, PartialEq)]
struct FullSnapshot {
    graph: Vec<EntityState>,
    objects: Vec<ObjectState>,
}

#[derive(Clone, Debug, PartialEq)]
struct ObjectState {
    entity: Entity,
    attached_to: Option<Entity>,
    objects: Option<Vec<Entity>>,
    visible: Option<bool>,
    mask: Option<u32>,
    name: Option<String>,
    bounds: Option<Aabb>,
    track: Option<AutoTrack>,
}

fn full_snapshot(world: &World) -> FullSnapshot {
    let mut objects: Vec<ObjectState> = world
        .iter()
        .map(|e| ObjectState {
            entity: e.entity(),
            attached_to: e.get::<&AttachedTo>().map(|a| a.get()),
            objects: e.get::<&Objects>().map(|o| o.as_slice().to_vec()),
            visible: e.get::<&Visible>().map(|v| v.0),
            mask: e.get::<&QueryMask>().map(|m| m.0),
            name: e.get::<&Name>().map(|n| n.0.clone()),
            bounds: e.get::<&LocalBounds>().map(|b| b.0),
            track: e.get::<&AutoTrack>().map(|t| *t),
        })
        .collect();
    objects.sort_by_key(|s| s.entity.to_bits());
    FullSnapshot {
        graph: snapshot(world),
        objects,
    }
}

/// Runs `edit`, which must fail with `expected`, and checks that it changed
/// nothing.
#[track_caller]
fn refused<T: std::fmt::Debug>(
    world: &mut World,
    expected: HierarchyError,
    edit: impl FnOnce(&mut World) -> Result<T, HierarchyError>,
) {
    let before = full_snapshot(world);
    let got = edit(world);
    assert_eq!(got.unwrap_err(), expected);
    assert_eq!(
        full_snapshot(world),
        before,
        "a refused call changed the world"
    );
}

fn node_at(world: &mut World, x: f32) -> Entity {
    world.spawn_node(LocalTransform::from_translation(Vec3::new(x, 0.0, 0.0)))
}

fn child_at(world: &mut World, parent: Entity, x: f32) -> Entity {
    world
        .spawn_child(
            parent,
            LocalTransform::from_translation(Vec3::new(x, 0.0, 0.0)),
        )
        .unwrap()
}

/// An object with a unit box.
fn boxed(world: &mut World) -> Entity {
    world.spawn((LocalBounds(Aabb::new(Vec3::ZERO, Vec3::ONE).unwrap()),))
}

/// A root node at the origin with one boxed object attached.
fn node_with_object(world: &mut World) -> (Entity, Entity) {
    let n = node_at(world, 0.0);
    let o = boxed(world);
    world.attach_object(n, o).unwrap();
    (n, o)
}

/// Two root nodes at `x`, each with one boxed object attached.
fn two_nodes_one_object_each(world: &mut World, x: [f32; 2]) -> ([Entity; 2], [Entity; 2]) {
    let nodes = x.map(|x| node_at(world, x));
    let objects = [boxed(world), boxed(world)];
    for (&n, &o) in nodes.iter().zip(&objects) {
        world.attach_object(n, o).unwrap();
    }
    (nodes, objects)
}

fn named(world: &mut World, name: &str) -> Entity {
    world.spawn((Name::from(name),))
}

fn objects_of(world: &World, node: Entity) -> Vec<Entity> {
    world.node(node).unwrap().objects()
}

fn visible(world: &World, object: Entity) -> bool {
    world.get::<&Visible>(object).unwrap().0
}

/// What every query sees: the objects a box over everything returns, after a
/// frame of propagation, tracking and bounds.
fn everything(
    world: &mut World,
    cache: &mut TransformCache,
    bounds: &mut BoundsCache,
) -> Vec<Entity> {
    propagate_transforms(world, cache);
    track_targets(world, cache);
    update_bounds(world, cache, bounds);
    let all = Aabb::new(Vec3::splat(-1e6), Vec3::splat(1e6)).unwrap();
    let mut out: Vec<QueryHit> = Vec::new();
    bounds.query_box(&all, QueryFilter::ALL, &mut out);
    out.iter().map(|h| h.object).collect()
}

/// The same with a bounds cache made afresh.
fn everything_fresh(world: &mut World) -> Vec<Entity> {
    everything(world, &mut TransformCache::new(), &mut BoundsCache::new())
}

/// Asserts that the two sides of every attachment agree: each node's
/// `Objects` lists exactly the objects whose `AttachedTo` names it, and
/// `validate` finds nothing.
#[track_caller]
fn assert_in_step(world: &World) {
    assert_eq!(validate(world), Vec::new());
    for (e, objects) in world.query::<(Entity, &Objects)>().iter() {
        for &o in objects.iter() {
            assert_eq!(attached_node(world, o), Some(e));
        }
    }
    for (o, at) in world.query::<(Entity, &AttachedTo)>().iter() {
        assert!(
            world
                .get::<&Objects>(at.get())
                .is_ok_and(|l| l.contains(&o)),
            "object {o:?} is not listed by its node"
        );
    }
}

// ---------------------------------------------------------------------------
// Attaching

#[test]
fn attached_objects_are_listed_in_attach_order_and_name_their_node() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let m = node_at(&mut world, 1.0);
    let (a, b, c) = (world.spawn(()), boxed(&mut world), world.spawn((7u32,)));
    world.attach_object(n, b).unwrap();
    world.attach_object(n, a).unwrap();
    world.attach_object(m, c).unwrap();
    assert_eq!(objects_of(&world, n), vec![b, a]);
    assert_eq!(world.get::<&Objects>(n).unwrap().as_slice(), &[b, a]);
    assert_eq!(objects_of(&world, m), vec![c]);
    for (o, node) in [(a, n), (b, n), (c, m)] {
        assert_eq!(attached_node(&world, o), Some(node));
        assert_eq!(world.get::<&AttachedTo>(o).unwrap().get(), node);
    }
    // The object keeps its own components.
    assert_eq!(*world.get::<&u32>(c).unwrap(), 7);
    assert_in_step(&world);
}

#[test]
fn attaching_gives_a_missing_visible_flag_and_query_mask_their_defaults_and_keeps_existing_ones() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let bare = world.spawn(());
    let hidden = world.spawn((Visible(false),));
    let masked = world.spawn((QueryMask(0b101),));
    let both = world.spawn((Visible(false), QueryMask(2)));
    for o in [bare, hidden, masked, both] {
        world.attach_object(n, o).unwrap();
    }
    let read = |o: Entity| {
        (
            world.get::<&Visible>(o).unwrap().0,
            world.get::<&QueryMask>(o).unwrap().0,
        )
    };
    assert_eq!(read(bare), (true, u32::MAX));
    assert_eq!(read(hidden), (false, u32::MAX));
    assert_eq!(read(masked), (true, 0b101));
    assert_eq!(read(both), (false, 2));
    assert_eq!(Visible::default(), Visible(true));
    assert_eq!(QueryMask::default(), QueryMask(u32::MAX));
}

#[test]
fn attaching_again_to_the_same_node_is_a_no_op_that_keeps_the_objects_place() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let (a, b) = (world.spawn(()), world.spawn(()));
    world.attach_object(n, a).unwrap();
    world.attach_object(n, b).unwrap();
    // A flag changed after the first attach is not reset by the second.
    world.insert_one(a, Visible(false)).unwrap();
    let before = full_snapshot(&world);
    world.attach_object(n, a).unwrap();
    assert_eq!(full_snapshot(&world), before);
    assert_eq!(objects_of(&world, n), vec![a, b]);
}

#[test]
fn attaching_an_object_that_hangs_elsewhere_is_refused_naming_object_and_node_and_changes_nothing()
{
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let m = child_at(&mut world, n, 1.0);
    let o = boxed(&mut world);
    world.attach_object(n, o).unwrap();
    refused(
        &mut world,
        HierarchyError::AlreadyAttached { object: o, node: n },
        |w| w.attach_object(m, o),
    );
    assert_eq!(attached_node(&world, o), Some(n));
    assert!(objects_of(&world, m).is_empty());
    // The message names both.
    let msg = HierarchyError::AlreadyAttached { object: o, node: n }.to_string();
    assert!(msg.contains(&format!("{o:?}")) && msg.contains(&format!("{n:?}")));
}

#[test]
fn attaching_to_a_dead_entity_or_to_an_entity_that_is_not_a_node_is_refused_and_changes_nothing() {
    let mut world = World::new();
    let o = world.spawn(());
    let dead = node_at(&mut world, 0.0);
    world.despawn_node(dead).unwrap();
    refused(&mut world, HierarchyError::NoSuchEntity(dead), |w| {
        w.attach_object(dead, o)
    });
    let plain = world.spawn((5u8,));
    refused(&mut world, HierarchyError::NotANode(plain), |w| {
        w.attach_object(plain, o)
    });
    // Half a node is not a node.
    let half = world.spawn((LocalTransform::IDENTITY,));
    refused(&mut world, HierarchyError::NotANode(half), |w| {
        w.attach_object(half, o)
    });
    assert_eq!(attached_node(&world, o), None);
}

#[test]
fn attaching_a_dead_object_is_refused_and_changes_nothing() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let o = world.spawn(());
    world.despawn(o).unwrap();
    refused(&mut world, HierarchyError::NoSuchEntity(o), |w| {
        w.attach_object(n, o)
    });
    // A dead object that is also given a dead node: the node is checked first.
    let dead_node = node_at(&mut world, 1.0);
    world.despawn_node(dead_node).unwrap();
    refused(&mut world, HierarchyError::NoSuchEntity(dead_node), |w| {
        w.attach_object(dead_node, o)
    });
}

#[test]
fn a_node_is_never_an_object_neither_of_another_node_nor_of_itself() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let m = child_at(&mut world, n, 1.0);
    let other_root = node_at(&mut world, 2.0);
    refused(&mut world, HierarchyError::ObjectIsANode(m), |w| {
        w.attach_object(n, m)
    });
    refused(&mut world, HierarchyError::ObjectIsANode(other_root), |w| {
        w.attach_object(n, other_root)
    });
    refused(&mut world, HierarchyError::ObjectIsANode(n), |w| {
        w.attach_object(n, n)
    });
}

#[test]
fn an_entity_with_only_one_of_the_two_node_components_can_be_an_object_and_is_not_propagated() {
    let mut world = World::new();
    let n = world.spawn_node(LocalTransform::new(
        Vec3::new(1.0, 2.0, 3.0),
        Quat::from_rotation_y(0.5),
        Vec3::new(2.0, 1.0, 0.5),
    ));
    let local_only = world.spawn((LocalTransform::from_translation(Vec3::X * 100.0),));
    let world_only = world.spawn((WorldTransform::IDENTITY,));
    world.attach_object(n, local_only).unwrap();
    world.attach_object(n, world_only).unwrap();
    let mut cache = TransformCache::new();
    let stats = propagate_transforms(&mut world, &mut cache);
    // Objects have no place in the propagation order.
    assert_eq!(stats.nodes, 1);
    assert!(world.get::<&WorldTransform>(local_only).is_err());
    assert_eq!(
        *world.get::<&WorldTransform>(world_only).unwrap(),
        WorldTransform::IDENTITY
    );
    assert_eq!(objects_of(&world, n), vec![local_only, world_only]);
}

// ---------------------------------------------------------------------------
// Detaching

#[test]
fn detaching_returns_the_node_and_keeps_the_other_objects_in_order() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let objects: Vec<Entity> = (0..5).map(|_| boxed(&mut world)).collect();
    for &o in &objects {
        world.attach_object(n, o).unwrap();
    }
    assert_eq!(world.detach_object(objects[1]), Ok(Some(n)));
    assert_eq!(world.detach_object(objects[3]), Ok(Some(n)));
    assert_eq!(
        objects_of(&world, n),
        vec![objects[0], objects[2], objects[4]]
    );
    for o in [objects[1], objects[3]] {
        assert!(world.contains(o), "detaching does not despawn");
        assert!(world.get::<&AttachedTo>(o).is_err());
        assert_eq!(attached_node(&world, o), None);
        // The flags stay.
        assert!(world.get::<&Visible>(o).is_ok());
    }
    assert_in_step(&world);
}

#[test]
fn detaching_an_unattached_object_returns_none_and_changes_nothing() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let o = world.spawn(());
    let before = full_snapshot(&world);
    assert_eq!(world.detach_object(o), Ok(None));
    assert_eq!(full_snapshot(&world), before);
    world.attach_object(n, o).unwrap();
    world.detach_object(o).unwrap();
    let before = full_snapshot(&world);
    assert_eq!(world.detach_object(o), Ok(None));
    assert_eq!(full_snapshot(&world), before);
    // A node is not attached to anything either.
    assert_eq!(world.detach_object(n), Ok(None));
}

#[test]
fn detaching_a_dead_object_is_refused_and_changes_nothing() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let o = world.spawn(());
    world.attach_object(n, o).unwrap();
    world.detach_object(o).unwrap();
    world.despawn(o).unwrap();
    refused(&mut world, HierarchyError::NoSuchEntity(o), |w| {
        w.detach_object(o)
    });
}

#[test]
fn detach_all_objects_returns_the_count_and_leaves_the_objects_alive_and_free() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let m = child_at(&mut world, n, 1.0);
    let mine: Vec<Entity> = (0..3).map(|_| boxed(&mut world)).collect();
    let theirs = boxed(&mut world);
    for &o in &mine {
        world.attach_object(n, o).unwrap();
    }
    world.attach_object(m, theirs).unwrap();
    assert_eq!(world.detach_all_objects(n), Ok(3));
    assert!(objects_of(&world, n).is_empty());
    for &o in &mine {
        assert!(world.contains(o));
        assert_eq!(attached_node(&world, o), None);
    }
    // Only the node's own objects: not its children's.
    assert_eq!(objects_of(&world, m), vec![theirs]);
    assert_eq!(world.detach_all_objects(n), Ok(0));
    assert_in_step(&world);
}

#[test]
fn detach_all_objects_refuses_dead_and_non_node_entities_and_changes_nothing() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let o = world.spawn(());
    world.attach_object(n, o).unwrap();
    let dead = node_at(&mut world, 1.0);
    world.despawn_node(dead).unwrap();
    refused(&mut world, HierarchyError::NoSuchEntity(dead), |w| {
        w.detach_all_objects(dead)
    });
    refused(&mut world, HierarchyError::NotANode(o), |w| {
        w.detach_all_objects(o)
    });
}

#[test]
fn a_detached_object_can_hang_from_another_node_and_goes_last_there() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let m = node_at(&mut world, 1.0);
    let (a, b, c) = (world.spawn(()), world.spawn(()), world.spawn(()));
    world.attach_object(n, a).unwrap();
    world.attach_object(m, b).unwrap();
    world.attach_object(m, c).unwrap();
    assert_eq!(world.detach_object(a), Ok(Some(n)));
    world.attach_object(m, a).unwrap();
    assert_eq!(objects_of(&world, m), vec![b, c, a]);
    // Back onto the node it came from: last there too.
    world.detach_object(b).unwrap();
    world.attach_object(m, b).unwrap();
    assert_eq!(objects_of(&world, m), vec![c, a, b]);
    assert!(objects_of(&world, n).is_empty());
    assert_in_step(&world);
}

// ---------------------------------------------------------------------------
// Names and the Objects component

#[test]
fn object_named_finds_the_first_attached_object_with_that_name() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let m = node_at(&mut world, 1.0);
    let anonymous = world.spawn(());
    let lamp1 = named(&mut world, "lamp");
    let mesh = named(&mut world, "mesh");
    let lamp2 = named(&mut world, "lamp");
    let elsewhere = named(&mut world, "camera");
    for o in [anonymous, lamp1, mesh, lamp2] {
        world.attach_object(n, o).unwrap();
    }
    world.attach_object(m, elsewhere).unwrap();
    let node = world.node(n).unwrap();
    assert_eq!(node.object_named("lamp"), Some(lamp1));
    assert_eq!(node.object_named("mesh"), Some(mesh));
    assert_eq!(node.object_named("camera"), None, "another node's object");
    assert_eq!(node.object_named("Lamp"), None, "names are case-sensitive");
    assert_eq!(node.object_named(""), None);
    world.detach_object(lamp1).unwrap();
    assert_eq!(world.node(n).unwrap().object_named("lamp"), Some(lamp2));
    // A node's own name is not an object's.
    world.insert_one(m, Name::from("room")).unwrap();
    assert_eq!(world.node(m).unwrap().object_named("room"), None);
}

#[test]
fn every_node_the_api_makes_carries_an_objects_list_and_a_node_without_one_gets_it_on_attach() {
    let mut world = World::new();
    let root = node_at(&mut world, 0.0);
    let child = child_at(&mut world, root, 1.0);
    let bundled = world.spawn(node_bundle(LocalTransform::IDENTITY));
    for n in [root, child, bundled] {
        assert!(
            world.get::<&Objects>(n).unwrap().is_empty(),
            "node {n:?} lacks an empty Objects"
        );
    }
    world.remove_one::<Objects>(bundled).unwrap();
    let o = world.spawn(());
    world.attach_object(bundled, o).unwrap();
    assert_eq!(world.get::<&Objects>(bundled).unwrap().as_slice(), &[o]);
    assert_in_step(&world);
}

// ---------------------------------------------------------------------------
// Despawning

#[test]
fn despawn_node_detaches_its_objects_and_makes_its_children_roots() {
    let mut world = World::new();
    let top = node_at(&mut world, 0.0);
    let n = child_at(&mut world, top, 1.0);
    let kid = child_at(&mut world, n, 2.0);
    let (a, b, k) = (boxed(&mut world), boxed(&mut world), boxed(&mut world));
    world.attach_object(n, a).unwrap();
    world.attach_object(n, b).unwrap();
    world.attach_object(kid, k).unwrap();
    world.despawn_node(n).unwrap();
    assert!(!world.contains(n));
    for o in [a, b] {
        assert!(world.contains(o), "objects survive their node");
        assert_eq!(attached_node(&world, o), None);
        assert!(world.get::<&AttachedTo>(o).is_err());
    }
    assert_eq!(world.node(kid).unwrap().parent(), None);
    assert_eq!(
        objects_of(&world, kid),
        vec![k],
        "the child keeps its objects"
    );
    assert!(raw_children(&world, top).is_empty());
    assert_in_step(&world);
}

/// `top → {n → {x → {y}}, z}`, each node with one boxed object, plus one
/// free object.
struct Tree {
    world: World,
    top: Entity,
    n: Entity,
    x: Entity,
    y: Entity,
    z: Entity,
    objects: HashMap<Entity, Entity>,
    free: Entity,
}

fn tree() -> Tree {
    let mut world = World::new();
    let top = node_at(&mut world, 0.0);
    let n = child_at(&mut world, top, 1.0);
    let x = child_at(&mut world, n, 2.0);
    let y = child_at(&mut world, x, 3.0);
    let z = child_at(&mut world, top, 4.0);
    let mut objects = HashMap::new();
    for node in [top, n, x, y, z] {
        let o = boxed(&mut world);
        world.attach_object(node, o).unwrap();
        objects.insert(node, o);
    }
    let free = boxed(&mut world);
    Tree {
        world,
        top,
        n,
        x,
        y,
        z,
        objects,
        free,
    }
}

#[test]
fn despawn_recursive_counts_the_nodes_and_detaches_every_object_below() {
    let Tree {
        mut world,
        top,
        n,
        x,
        y,
        z,
        objects,
        free,
    } = tree();
    let len = world.len();
    assert_eq!(world.despawn_recursive(n), Ok(3));
    assert_eq!(world.len(), len - 3);
    for node in [n, x, y] {
        assert!(!world.contains(node));
        let o = objects[&node];
        assert!(world.contains(o), "objects are detached, not despawned");
        assert_eq!(attached_node(&world, o), None);
    }
    assert_eq!(
        raw_children(&world, top),
        vec![z],
        "unlisted from its parent"
    );
    assert_eq!(attached_node(&world, objects[&top]), Some(top));
    assert_eq!(attached_node(&world, objects[&z]), Some(z));
    assert!(world.contains(free));
    assert_in_step(&world);
}

#[test]
fn despawn_recursive_with_objects_counts_nodes_and_objects_and_spares_everything_else() {
    let Tree {
        mut world,
        top,
        n,
        x,
        y,
        z,
        objects,
        free,
    } = tree();
    // One more object on x, and one detached from y before: it is not y's.
    let extra = boxed(&mut world);
    world.attach_object(x, extra).unwrap();
    let former = boxed(&mut world);
    world.attach_object(y, former).unwrap();
    world.detach_object(former).unwrap();
    let len = world.len();
    assert_eq!(world.despawn_recursive_with_objects(n), Ok(3 + 4));
    assert_eq!(world.len(), len - 7);
    for e in [n, x, y, objects[&n], objects[&x], objects[&y], extra] {
        assert!(!world.contains(e), "{e:?} should be gone");
    }
    for e in [top, z, objects[&top], objects[&z], free, former] {
        assert!(world.contains(e), "{e:?} should survive");
    }
    assert_eq!(raw_children(&world, top), vec![z]);
    assert_eq!(objects_of(&world, top), vec![objects[&top]]);
    assert_in_step(&world);
    // The whole tree, from its root.
    assert_eq!(world.despawn_recursive_with_objects(top), Ok(2 + 2));
    assert_eq!(world.len(), 2, "the free object and the former one remain");
}

#[test]
fn the_despawn_calls_refuse_dead_and_non_node_entities_and_change_nothing() {
    let Tree {
        mut world,
        n,
        objects,
        ..
    } = tree();
    let dead = node_at(&mut world, 9.0);
    world.despawn_node(dead).unwrap();
    let object = objects[&n];
    refused(&mut world, HierarchyError::NoSuchEntity(dead), |w| {
        w.despawn_node(dead)
    });
    refused(&mut world, HierarchyError::NoSuchEntity(dead), |w| {
        w.despawn_recursive(dead)
    });
    refused(&mut world, HierarchyError::NoSuchEntity(dead), |w| {
        w.despawn_recursive_with_objects(dead)
    });
    refused(&mut world, HierarchyError::NotANode(object), |w| {
        w.despawn_node(object)
    });
    refused(&mut world, HierarchyError::NotANode(object), |w| {
        w.despawn_recursive(object)
    });
    refused(&mut world, HierarchyError::NotANode(object), |w| {
        w.despawn_recursive_with_objects(object)
    });
}

#[test]
fn despawned_nodes_and_their_objects_drop_out_of_the_queries() {
    let Tree {
        mut world,
        top,
        n,
        x,
        y,
        z,
        objects,
        ..
    } = tree();
    let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    let all: Vec<Entity> = [top, n, x, y, z].iter().map(|k| objects[k]).collect();
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), all);
    world.despawn_recursive(x).unwrap();
    let left = vec![objects[&top], objects[&n], objects[&z]];
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), left);
    assert_eq!(bounds.object_bounds(objects[&x]), None);
    assert_eq!(bounds.node_bounds(x), None);
    world.despawn_node(n).unwrap();
    assert_eq!(
        everything(&mut world, &mut cache, &mut bounds),
        vec![objects[&top], objects[&z]]
    );
    assert_eq!(
        everything_fresh(&mut world),
        vec![objects[&top], objects[&z]]
    );
}

// ---------------------------------------------------------------------------
// Visibility

#[test]
fn set_visible_with_cascade_sets_every_object_of_the_subtree_and_nothing_else() {
    let Tree {
        mut world,
        top,
        n,
        x,
        y,
        z,
        objects,
        free,
    } = tree();
    world.set_visible(n, false, true).unwrap();
    for node in [n, x, y] {
        assert!(!visible(&world, objects[&node]));
    }
    for node in [top, z] {
        assert!(visible(&world, objects[&node]));
    }
    assert!(
        world.get::<&Visible>(free).is_err(),
        "a free object is untouched"
    );
    world.set_visible(top, true, true).unwrap();
    for node in [top, n, x, y, z] {
        assert!(visible(&world, objects[&node]));
    }
}

#[test]
fn set_visible_without_cascade_sets_only_the_node_own_objects() {
    let Tree {
        mut world,
        top,
        n,
        x,
        y,
        z,
        objects,
        ..
    } = tree();
    let second = boxed(&mut world);
    world.attach_object(n, second).unwrap();
    world.set_visible(n, false, false).unwrap();
    assert!(!visible(&world, objects[&n]));
    assert!(!visible(&world, second));
    for node in [top, x, y, z] {
        assert!(visible(&world, objects[&node]));
    }
    // Setting the value an object already has changes nothing.
    let before = full_snapshot(&world);
    world.set_visible(n, false, false).unwrap();
    assert_eq!(full_snapshot(&world), before);
}

#[test]
fn flip_visibility_inverts_each_flag_over_the_same_sets() {
    let Tree {
        mut world,
        top,
        n,
        x,
        y,
        z,
        objects,
        ..
    } = tree();
    world.insert_one(objects[&x], Visible(false)).unwrap();
    world.flip_visibility(n, true).unwrap();
    assert!(!visible(&world, objects[&n]));
    assert!(visible(&world, objects[&x]), "a hidden object is shown");
    assert!(!visible(&world, objects[&y]));
    assert!(visible(&world, objects[&top]) && visible(&world, objects[&z]));
    world.flip_visibility(n, false).unwrap();
    assert!(visible(&world, objects[&n]));
    assert!(visible(&world, objects[&x]) && !visible(&world, objects[&y]));
    // Twice over the same set is the identity.
    let before = full_snapshot(&world);
    world.flip_visibility(top, true).unwrap();
    world.flip_visibility(top, true).unwrap();
    assert_eq!(full_snapshot(&world), before);
}

#[test]
fn visibility_calls_give_an_object_without_a_flag_one_starting_from_visible() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let (a, b) = (world.spawn(()), world.spawn(()));
    world.attach_object(n, a).unwrap();
    world.attach_object(n, b).unwrap();
    world.remove_one::<Visible>(a).unwrap();
    world.remove_one::<Visible>(b).unwrap();
    world.flip_visibility(n, false).unwrap();
    assert!(!visible(&world, a) && !visible(&world, b));
    world.remove_one::<Visible>(a).unwrap();
    world.set_visible(n, false, true).unwrap();
    assert!(!visible(&world, a));
}

#[test]
fn visibility_calls_refuse_dead_and_non_node_entities_and_change_nothing() {
    let Tree {
        mut world,
        n,
        objects,
        ..
    } = tree();
    let dead = node_at(&mut world, 9.0);
    world.despawn_node(dead).unwrap();
    let object = objects[&n];
    for cascade in [false, true] {
        refused(&mut world, HierarchyError::NoSuchEntity(dead), |w| {
            w.set_visible(dead, false, cascade)
        });
        refused(&mut world, HierarchyError::NoSuchEntity(dead), |w| {
            w.flip_visibility(dead, cascade)
        });
        refused(&mut world, HierarchyError::NotANode(object), |w| {
            w.set_visible(object, false, cascade)
        });
        refused(&mut world, HierarchyError::NotANode(object), |w| {
            w.flip_visibility(object, cascade)
        });
    }
}

// ---------------------------------------------------------------------------
// Breakage behind the API's back

#[test]
fn validate_reports_a_dangling_attachment_when_the_node_is_despawned_behind_the_api() {
    let mut world = World::new();
    let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    let ([n, m], [a, b]) = two_nodes_one_object_each(&mut world, [0.0, 5.0]);
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), vec![a, b]);
    world.despawn(n).unwrap();
    assert_eq!(
        validate(&world),
        vec![Inconsistency::DanglingAttachment { object: a, node: n }]
    );
    assert_eq!(attached_node(&world, a), None);
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), vec![b]);
    assert_eq!(bounds.object_bounds(a), None);
    assert_eq!(everything_fresh(&mut world), vec![b]);
    // The stale claim does not hold the object: it can hang from m.
    world.attach_object(m, a).unwrap();
    assert_eq!(objects_of(&world, m), vec![b, a]);
    assert_in_step(&world);
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), vec![b, a]);
}

#[test]
fn validate_reports_a_stray_object_when_the_object_is_despawned_behind_the_api() {
    let mut world = World::new();
    let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    let n = node_at(&mut world, 0.0);
    let (a, b, c) = (boxed(&mut world), boxed(&mut world), boxed(&mut world));
    for o in [a, b, c] {
        world.attach_object(n, o).unwrap();
    }
    assert_eq!(
        everything(&mut world, &mut cache, &mut bounds),
        vec![a, b, c]
    );
    world.despawn(b).unwrap();
    // An entity that takes the dead object's id is a stranger.
    let newcomer = boxed(&mut world);
    assert_eq!(newcomer.id(), b.id());
    assert_eq!(attached_node(&world, newcomer), None);
    assert_eq!(
        validate(&world),
        vec![Inconsistency::StrayObject { node: n, object: b }]
    );
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), vec![a, c]);
    assert_eq!(everything_fresh(&mut world), vec![a, c]);
    // The listing still names the dead entity; the node's calls skip it.
    assert_eq!(objects_of(&world, n), vec![a, b, c]);
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), vec![a, c]);
    world.set_visible(n, false, true).unwrap();
    assert!(!visible(&world, a) && !visible(&world, c));
    assert!(world.get::<&Visible>(newcomer).is_err());
    // Detaching all counts only the live objects, and repairs the listing.
    assert_eq!(world.detach_all_objects(n), Ok(2));
    assert_eq!(validate(&world), Vec::new());
}

#[test]
fn validate_reports_stray_and_unlisted_objects_when_attached_to_or_objects_change_behind_the_api() {
    let mut world = World::new();
    let n = node_at(&mut world, 0.0);
    let m = node_at(&mut world, 1.0);
    let (a, b) = (boxed(&mut world), boxed(&mut world));
    world.attach_object(n, a).unwrap();
    world.attach_object(n, b).unwrap();
    // `AttachedTo` taken away: n still lists a.
    let claim = world.remove_one::<AttachedTo>(a).unwrap();
    assert_eq!(
        validate(&world),
        vec![Inconsistency::StrayObject { node: n, object: a }]
    );
    assert_eq!(attached_node(&world, a), None);
    world.insert_one(a, claim).unwrap();
    assert_eq!(validate(&world), Vec::new());
    // n's list moved onto m: n's objects are unlisted there, strays on m.
    let list = world.remove_one::<Objects>(n).unwrap();
    world.insert_one(m, list).unwrap();
    let found = validate(&world);
    for expected in [
        Inconsistency::UnlistedObject { node: n, object: a },
        Inconsistency::UnlistedObject { node: n, object: b },
        Inconsistency::StrayObject { node: m, object: a },
        Inconsistency::StrayObject { node: m, object: b },
    ] {
        assert!(
            found.contains(&expected),
            "{expected:?} missing from {found:?}"
        );
    }
    assert_eq!(found.len(), 4, "{found:?}");
    // The queries follow the objects' side: a and b still name n, which
    // no longer lists them (so they come after its listed objects, by id);
    // m's list claims them in vain.
    assert_eq!(everything_fresh(&mut world), vec![a, b]);
    // Detaching through the API repairs both sides.
    world.detach_object(a).unwrap();
    world.detach_object(b).unwrap();
    world.insert_one(m, Objects::default()).unwrap();
    assert_eq!(validate(&world), Vec::new());
}

/// An object whose node's `Objects` list was replaced behind the API's
/// back (here emptied) still names its node, and the object's side decides
/// (as `Parent` does for children): a warm cache and a fresh one both
/// report it, and `validate` names the disagreement.
#[test]
fn queries_after_an_objects_list_is_replaced_behind_the_api_agree_with_a_fresh_cache() {
    let mut world = World::new();
    let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    let (n, o) = node_with_object(&mut world);
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), vec![o]);
    world.insert_one(n, Objects::default()).unwrap();
    assert_eq!(
        validate(&world),
        vec![Inconsistency::UnlistedObject { node: n, object: o }]
    );
    let fresh = everything_fresh(&mut world);
    assert_eq!(fresh, vec![o]);
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), fresh);
}

/// Two nodes' lists swapped behind the API's back: membership follows the
/// objects' side in a warm cache as in a fresh one (the order within a
/// node comes from its list as of the last rebuild, docs/GUIDE.md).
#[test]
fn swapped_objects_lists_keep_each_object_on_the_node_it_names() {
    let mut world = World::new();
    let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    let ([n, _], [a, b]) = two_nodes_one_object_each(&mut world, [0.0, 100.0]);
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), vec![a, b]);
    // In place (no archetype move, so nothing else tells the caches).
    {
        let mut query = world.query::<&mut Objects>();
        let mut lists: Vec<&mut Objects> = query.iter().collect();
        let [first, second] = &mut lists[..] else {
            panic!("two lists")
        };
        std::mem::swap(*first, *second);
    }
    assert_eq!(objects_of(&world, n), vec![b]);
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), vec![a, b]);
    assert_eq!(everything_fresh(&mut world), vec![a, b]);
    // a's box is still n's (around 0), b's m's (around 100).
    let near = |e| bounds.object_bounds(e).map(|b| b.center().x);
    assert_eq!((near(a), near(b)), (Some(0.5), Some(100.5)));
}

// ---------------------------------------------------------------------------
// A model of attachments under random API edits

#[derive(Clone, Debug)]
enum Op {
    Attach(Index, Index),
    Detach(Index),
    DetachAll(Index),
    SpawnNode(Option<Index>),
    DespawnNode(Index),
    DespawnRecursive(Index),
    DespawnWithObjects(Index),
    SpawnObject,
    Reparent(Index, Index),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        4 => (any::<Index>(), any::<Index>()).prop_map(|(n, o)| Op::Attach(n, o)),
        2 => any::<Index>().prop_map(Op::Detach),
        1 => any::<Index>().prop_map(Op::DetachAll),
        2 => proptest::option::of(any::<Index>()).prop_map(Op::SpawnNode),
        1 => any::<Index>().prop_map(Op::DespawnNode),
        1 => any::<Index>().prop_map(Op::DespawnRecursive),
        1 => any::<Index>().prop_map(Op::DespawnWithObjects),
        2 => Just(Op::SpawnObject),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(c, p)| Op::Reparent(c, p)),
    ]
}

/// The model: each live node's objects in attach order, each node's parent.
#[derive(Default)]
struct Model {
    nodes: Vec<Entity>,
    objects: Vec<Entity>,
    lists: HashMap<Entity, Vec<Entity>>,
    parent: HashMap<Entity, Entity>,
}

impl Model {
    fn owner(&self, o: Entity) -> Option<Entity> {
        self.lists
            .iter()
            .find(|(_, l)| l.contains(&o))
            .map(|(&n, _)| n)
    }

    fn subtree(&self, n: Entity) -> Vec<Entity> {
        let mut out = vec![n];
        let mut k = 0;
        while k < out.len() {
            let p = out[k];
            let mut kids: Vec<Entity> = self
                .parent
                .iter()
                .filter(|&(_, &q)| q == p)
                .map(|(&c, _)| c)
                .collect();
            kids.sort_by_key(|e| e.to_bits());
            out.extend(kids);
            k += 1;
        }
        out
    }

    fn forget_node(&mut self, n: Entity) {
        self.nodes.retain(|&e| e != n);
        self.lists.remove(&n);
        self.parent.remove(&n);
        self.parent.retain(|_, p| *p != n);
    }
}

fn apply(world: &mut World, model: &mut Model, op: &Op) {
    let pick = |v: &[Entity], i: &Index| (!v.is_empty()).then(|| v[i.index(v.len())]);
    match op {
        Op::Attach(n, o) => {
            let (Some(n), Some(o)) = (pick(&model.nodes, n), pick(&model.objects, o)) else {
                return;
            };
            let got = world.attach_object(n, o);
            match model.owner(o) {
                Some(m) if m == n => assert_eq!(got, Ok(())),
                Some(m) => assert_eq!(
                    got,
                    Err(HierarchyError::AlreadyAttached { object: o, node: m })
                ),
                None => {
                    assert_eq!(got, Ok(()));
                    model.lists.entry(n).or_default().push(o);
                }
            }
        }
        Op::Detach(o) => {
            let Some(o) = pick(&model.objects, o) else {
                return;
            };
            let owner = model.owner(o);
            assert_eq!(world.detach_object(o), Ok(owner));
            if let Some(n) = owner {
                model.lists.get_mut(&n).unwrap().retain(|&x| x != o);
            }
        }
        Op::DetachAll(n) => {
            let Some(n) = pick(&model.nodes, n) else {
                return;
            };
            let count = model.lists.get(&n).map_or(0, Vec::len);
            assert_eq!(world.detach_all_objects(n), Ok(count));
            model.lists.remove(&n);
        }
        Op::SpawnNode(parent) => {
            let parent = parent.as_ref().and_then(|p| pick(&model.nodes, p));
            let e = match parent {
                Some(p) => {
                    let e = world.spawn_child(p, LocalTransform::IDENTITY).unwrap();
                    model.parent.insert(e, p);
                    e
                }
                None => world.spawn_node(LocalTransform::IDENTITY),
            };
            model.nodes.push(e);
        }
        Op::DespawnNode(n) => {
            let Some(n) = pick(&model.nodes, n) else {
                return;
            };
            world.despawn_node(n).unwrap();
            model.forget_node(n);
        }
        Op::DespawnRecursive(n) => {
            let Some(n) = pick(&model.nodes, n) else {
                return;
            };
            let doomed = model.subtree(n);
            assert_eq!(world.despawn_recursive(n), Ok(doomed.len()));
            for d in doomed {
                model.forget_node(d);
            }
        }
        Op::DespawnWithObjects(n) => {
            let Some(n) = pick(&model.nodes, n) else {
                return;
            };
            let doomed = model.subtree(n);
            let objects: Vec<Entity> = doomed
                .iter()
                .flat_map(|d| model.lists.get(d).cloned().unwrap_or_default())
                .collect();
            assert_eq!(
                world.despawn_recursive_with_objects(n),
                Ok(doomed.len() + objects.len())
            );
            for d in doomed {
                model.forget_node(d);
            }
            model.objects.retain(|o| !objects.contains(o));
        }
        Op::SpawnObject => model.objects.push(world.spawn(())),
        Op::Reparent(c, p) => {
            let (Some(c), Some(p)) = (pick(&model.nodes, c), pick(&model.nodes, p)) else {
                return;
            };
            if world.set_parent(c, p).is_ok() {
                model.parent.insert(c, p);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Under any sequence of API calls the two sides of every attachment
    /// agree, each node lists its objects in attach order (a model says
    /// which), every call returns what the model predicts, and `validate`
    /// finds nothing.
    #[test]
    fn objects_and_attached_to_stay_in_step_under_random_api_edits(
        ops in proptest::collection::vec(op(), 1..60),
    ) {
        let mut world = World::new();
        let mut model = Model::default();
        for _ in 0..3 {
            model.nodes.push(world.spawn_node(LocalTransform::IDENTITY));
            model.objects.push(world.spawn(()));
        }
        for op in &ops {
            apply(&mut world, &mut model, op);
            assert_in_step(&world);
            for &n in &model.nodes {
                let expected = model.lists.get(&n).cloned().unwrap_or_default();
                prop_assert_eq!(objects_of(&world, n), expected);
            }
            for &o in &model.objects {
                prop_assert!(world.contains(o));
                prop_assert_eq!(attached_node(&world, o), model.owner(o));
            }
        }
    }
}

/// An `AttachedTo` removed by hand, then the object attached again to the
/// same node: the node lists it twice (which `validate` reports), and it is
/// one object to the queries, warm or fresh.
#[test]
fn an_object_listed_twice_is_one_hit() {
    let mut world = World::new();
    let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    let (n, o) = node_with_object(&mut world);
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), vec![o]);
    world.remove_one::<AttachedTo>(o).unwrap();
    world.attach_object(n, o).unwrap();
    assert_eq!(objects_of(&world, n), vec![o, o]);
    assert_eq!(
        validate(&world),
        vec![Inconsistency::StrayObject { node: n, object: o }]
    );
    assert_eq!(everything(&mut world, &mut cache, &mut bounds), vec![o]);
    assert_eq!(everything_fresh(&mut world), vec![o]);
}

/// A NaN in a node's local transform (written by a plain query) gives its
/// objects no world box: they are never hits, and the NaN does not reach
/// the boxes of the nodes above (a `min`/`max` would pass it on).
#[test]
fn a_non_finite_node_has_objects_without_boxes_and_spoils_no_box_above() {
    let mut world = World::new();
    let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    let root = node_at(&mut world, 0.0);
    let a = child_at(&mut world, root, 1.0);
    let b = child_at(&mut world, root, 5.0);
    let (oa, ob) = (boxed(&mut world), boxed(&mut world));
    world.attach_object(a, oa).unwrap();
    world.attach_object(b, ob).unwrap();
    assert_eq!(
        everything(&mut world, &mut cache, &mut bounds),
        vec![oa, ob]
    );
    for poison in [f32::NAN, f32::INFINITY] {
        world.get::<&mut LocalTransform>(a).unwrap().translation.y = poison;
        assert_eq!(everything(&mut world, &mut cache, &mut bounds), vec![ob]);
        assert_eq!(bounds.object_bounds(oa), None);
        assert_eq!(bounds.node_bounds(a), None);
        let root_box = bounds.node_bounds(root).expect("b's box");
        assert_eq!(Some(root_box), bounds.object_bounds(ob));
        assert!(root_box.min().is_finite() && root_box.max().is_finite());
        world.get::<&mut LocalTransform>(a).unwrap().translation.y = 0.0;
        assert_eq!(
            everything(&mut world, &mut cache, &mut bounds),
            vec![oa, ob]
        );
    }
}
