//! World bounds (docs/SEMANTICS.md §7, "Bounds"): an object's world box is
//! the box around its local box's 8 corners moved by its node's world
//! matrix; a node's box is the union of its objects' and its children's
//! boxes (hidden objects included), and null where there is nothing. Hand
//! cases, the change tracking of `update_bounds` (`BoundsStats`), and a
//! proptest of random scenes under random edits held against a recursive
//! recomputation from scratch after every frame.

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::{
    Aabb, AttachedTo, AutoTrack, BoundsCache, BoundsStats, FixedYawAxis, Inherit, LocalBounds,
    LocalTransform, Objects, QueryFilter, QueryHit, Scene, SceneGraphExt, TrackingReport,
    TransformCache, Visible, WorldTransform, propagate_transforms, track_targets, update_bounds,
};
use hecs_scene_tests::{
    Rng, is_live_node, reference_parent, reference_world_transform, rotate_vector,
};
use proptest::prelude::*;
use proptest::sample::Index;
use std::collections::HashMap;

/// The relative tolerance of every box comparison.
const REL: f32 = 1e-5;

// ---------------------------------------------------------------------------
// Reference computations

/// The box around the 8 corners of `local` moved by `matrix()` of `world`.
fn corners_by_matrix(local: &Aabb, world: &WorldTransform) -> Aabb {
    let m = world.matrix();
    let (lo, hi) = (local.min(), local.max());
    let mut min = Vec3::INFINITY;
    let mut max = Vec3::NEG_INFINITY;
    for k in 0..8 {
        let c = Vec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        );
        let p = m.transform_point3(c);
        min = min.min(p);
        max = max.max(p);
    }
    Aabb::new(min, max).unwrap()
}

/// A box as `(min, max)`, computed by the test alone.
type RefBox = (Vec3, Vec3);

/// The box around the 8 corners of `(lo, hi)` moved by `Dp + Dq * (Ds ∘ c)`,
/// with the test's own quaternion rotation.
fn corners_by_trs(lo: Vec3, hi: Vec3, w: &WorldTransform) -> RefBox {
    let mut min = Vec3::INFINITY;
    let mut max = Vec3::NEG_INFINITY;
    for k in 0..8 {
        let c = Vec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        );
        let p = w.translation + rotate_vector(w.rotation, w.scale * c);
        min = min.min(p);
        max = max.max(p);
    }
    (min, max)
}

fn union(a: Option<RefBox>, b: Option<RefBox>) -> Option<RefBox> {
    match (a, b) {
        (Some(a), Some(b)) => Some((a.0.min(b.0), a.1.max(b.1))),
        (a, None) => a,
        (None, b) => b,
    }
}

/// Every box of a world, recomputed from scratch: world transforms by the
/// recursive reference of `hecs_scene_tests`, object boxes from their 8
/// corners, node boxes by recursion over the children.
struct Reference {
    nodes: HashMap<Entity, Option<RefBox>>,
    objects: HashMap<Entity, Option<RefBox>>,
    /// The size of the scene: the largest coordinate of any world box or
    /// node position (at least 1); tolerances are relative to it.
    scale: f32,
}

/// The objects of `node` as the contract sees them: listed by its
/// `Objects`, alive and naming it back, in list order.
fn attached(world: &World, node: Entity) -> Vec<Entity> {
    let Ok(list) = world.get::<&Objects>(node) else {
        return Vec::new();
    };
    let mut out: Vec<Entity> = Vec::new();
    for &o in list.iter() {
        let ours = world.get::<&AttachedTo>(o).is_ok_and(|a| a.get() == node);
        if ours && !out.contains(&o) {
            out.push(o);
        }
    }
    out
}

fn live_nodes(world: &World) -> Vec<Entity> {
    let mut v: Vec<Entity> = world
        .iter()
        .map(|e| e.entity())
        .filter(|&e| is_live_node(world, e))
        .collect();
    v.sort_by_key(|e| e.id());
    v
}

fn reference(world: &World) -> Reference {
    let nodes = live_nodes(world);
    let worlds: HashMap<Entity, WorldTransform> = nodes
        .iter()
        .map(|&n| (n, reference_world_transform(world, n).expect("no loops")))
        .collect();
    let mut objects = HashMap::new();
    for &n in &nodes {
        for o in attached(world, n) {
            let b = world
                .get::<&LocalBounds>(o)
                .ok()
                .map(|l| corners_by_trs(l.0.min(), l.0.max(), &worlds[&n]));
            objects.insert(o, b);
        }
    }
    let mut kids: HashMap<Entity, Vec<Entity>> = HashMap::new();
    for &n in &nodes {
        if let Some(p) = reference_parent(world, n) {
            kids.entry(p).or_default().push(n);
        }
    }
    fn node_box(
        world: &World,
        n: Entity,
        kids: &HashMap<Entity, Vec<Entity>>,
        objects: &HashMap<Entity, Option<RefBox>>,
        out: &mut HashMap<Entity, Option<RefBox>>,
    ) -> Option<RefBox> {
        let mut b = None;
        for o in attached(world, n) {
            b = union(b, objects[&o]);
        }
        for &c in kids.get(&n).map(Vec::as_slice).unwrap_or(&[]) {
            b = union(b, node_box(world, c, kids, objects, out));
        }
        out.insert(n, b);
        b
    }
    let mut boxes = HashMap::new();
    for &n in &nodes {
        if reference_parent(world, n).is_none() {
            node_box(world, n, &kids, &objects, &mut boxes);
        }
    }
    let mut scale = 1.0f32;
    for b in boxes.values().flatten() {
        scale = scale
            .max(b.0.abs().max_element())
            .max(b.1.abs().max_element());
    }
    for w in worlds.values() {
        scale = scale.max(w.translation.abs().max_element());
    }
    Reference {
        nodes: boxes,
        objects,
        scale,
    }
}

fn box_near(got: Option<Aabb>, expected: Option<RefBox>, scale: f32) -> bool {
    match (got, expected) {
        (None, None) => true,
        (Some(g), Some((lo, hi))) => {
            let tol = REL * scale;
            (g.min() - lo).abs().max_element() <= tol && (g.max() - hi).abs().max_element() <= tol
        }
        _ => false,
    }
}

/// Checks every node and object box of `bounds` against the reference, and
/// that nothing else has a box.
fn check_against_reference(world: &World, bounds: &BoundsCache) -> Result<(), String> {
    let r = reference(world);
    for (&n, &expected) in &r.nodes {
        let got = bounds.node_bounds(n);
        if !box_near(got, expected, r.scale) {
            return Err(format!("node {n:?}: got {got:?}, expected {expected:?}"));
        }
    }
    for (&o, &expected) in &r.objects {
        let got = bounds.object_bounds(o);
        if !box_near(got, expected, r.scale) {
            return Err(format!("object {o:?}: got {got:?}, expected {expected:?}"));
        }
    }
    for e in world.iter().map(|e| e.entity()) {
        if !r.nodes.contains_key(&e) && bounds.node_bounds(e).is_some() {
            return Err(format!("{e:?} is not a live node but has a node box"));
        }
        if !r.objects.contains_key(&e) && bounds.object_bounds(e).is_some() {
            return Err(format!("{e:?} is not an attached object but has a box"));
        }
    }
    Ok(())
}

#[track_caller]
fn assert_matches_reference(world: &World, bounds: &BoundsCache) {
    if let Err(e) = check_against_reference(world, bounds) {
        panic!("{e}");
    }
}

// ---------------------------------------------------------------------------
// Helpers

fn aabb(min: [f32; 3], max: [f32; 3]) -> Aabb {
    Aabb::new(Vec3::from(min), Vec3::from(max)).unwrap()
}

fn object(world: &mut World, node: Entity, b: Aabb) -> Entity {
    let o = world.spawn((LocalBounds(b),));
    world.attach_object(node, o).unwrap();
    o
}

struct Frame {
    world: World,
    cache: TransformCache,
    bounds: BoundsCache,
}

impl Frame {
    fn new() -> Self {
        Self {
            world: World::new(),
            cache: TransformCache::new(),
            bounds: BoundsCache::new(),
        }
    }

    /// propagate → track → bounds.
    fn run(&mut self) -> BoundsStats {
        self.run_reporting().1
    }

    /// [`run`](Self::run), with the tracking report.
    fn run_reporting(&mut self) -> (TrackingReport, BoundsStats) {
        propagate_transforms(&mut self.world, &mut self.cache);
        let tracking = track_targets(&mut self.world, &mut self.cache);
        let stats = update_bounds(&self.world, &self.cache, &mut self.bounds);
        (tracking, stats)
    }
}

#[track_caller]
fn assert_aabb_near(got: Option<Aabb>, expected: Aabb, what: &str) {
    let g = got.unwrap_or_else(|| panic!("{what}: no box"));
    let scale = 1f32
        .max(expected.min().abs().max_element())
        .max(expected.max().abs().max_element());
    assert!(
        (g.min() - expected.min()).abs().max_element() <= REL * scale
            && (g.max() - expected.max()).abs().max_element() <= REL * scale,
        "{what}: got {g}, expected {expected}"
    );
}

// ---------------------------------------------------------------------------
// Hand cases

#[test]
fn an_object_world_box_is_the_box_around_its_eight_corners_moved_by_the_world_matrix() {
    let mut f = Frame::new();
    let mut rng = Rng::new(7);
    let mut nodes = Vec::new();
    let mut objects = Vec::new();
    for i in 0..24 {
        let local = rng.local();
        let n = match i {
            0 => f.world.spawn_node(local),
            _ => {
                let p = nodes[rng.below(nodes.len())];
                f.world.spawn_child(p, local).unwrap()
            }
        };
        if rng.chance(0.3) {
            f.world.insert_one(n, rng.inherit(0.5)).unwrap();
        }
        nodes.push(n);
        let lo = Vec3::new(
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
        );
        let size = Vec3::new(
            rng.range(0.0, 3.0),
            rng.range(0.0, 3.0),
            rng.range(0.0, 3.0),
        );
        let b = Aabb::new(lo, lo + size).unwrap();
        objects.push((object(&mut f.world, n, b), n, b));
    }
    f.run();
    for &(o, n, b) in &objects {
        let w = *f.world.get::<&WorldTransform>(n).unwrap();
        let expected = corners_by_matrix(&b, &w);
        assert_aabb_near(f.bounds.object_bounds(o), expected, "object box");
        assert_aabb_near(Some(b.transformed(&w)), expected, "Aabb::transformed");
    }
    assert_matches_reference(&f.world, &f.bounds);
}

#[test]
fn a_node_box_is_the_union_of_its_objects_and_its_childrens_boxes_hidden_objects_included() {
    let mut f = Frame::new();
    let root = f
        .world
        .spawn_node(LocalTransform::from_translation(Vec3::new(1.0, 0.0, 0.0)));
    let a = f
        .world
        .spawn_child(
            root,
            LocalTransform::from_translation(Vec3::new(10.0, 0.0, 0.0)),
        )
        .unwrap();
    let b = f
        .world
        .spawn_child(
            root,
            LocalTransform::new(
                Vec3::new(0.0, -10.0, 0.0),
                Quat::from_rotation_z(0.5),
                Vec3::new(2.0, 1.0, 3.0),
            ),
        )
        .unwrap();
    let leaf = f
        .world
        .spawn_child(
            b,
            LocalTransform::from_translation(Vec3::new(0.0, 0.0, 5.0)),
        )
        .unwrap();
    let on_root = object(&mut f.world, root, aabb([-1.0; 3], [1.0; 3]));
    let hidden = object(&mut f.world, a, aabb([0.0; 3], [1.0, 2.0, 3.0]));
    f.world.insert_one(hidden, Visible(false)).unwrap();
    let shown = object(&mut f.world, a, aabb([-3.0, 0.0, 0.0], [-2.0, 0.5, 0.5]));
    let deep = object(&mut f.world, leaf, aabb([-0.5; 3], [0.5; 3]));
    f.world.set_visible(b, false, true).unwrap();
    f.run();
    let ob = |o| f.bounds.object_bounds(o).unwrap();
    let u = |x: Aabb, y: Aabb| x.union(&y);
    assert_eq!(f.bounds.node_bounds(leaf), Some(ob(deep)));
    assert_eq!(f.bounds.node_bounds(b), Some(ob(deep)), "b has no objects");
    assert_eq!(f.bounds.node_bounds(a), Some(u(ob(hidden), ob(shown))));
    assert_eq!(
        f.bounds.node_bounds(root),
        Some(u(u(ob(on_root), u(ob(hidden), ob(shown))), ob(deep)))
    );
    assert_matches_reference(&f.world, &f.bounds);
}

#[test]
fn a_node_with_nothing_boxed_below_has_no_box_and_an_object_without_local_bounds_has_none() {
    let mut f = Frame::new();
    let root = f.world.spawn_node(LocalTransform::IDENTITY);
    let empty = f.world.spawn_child(root, LocalTransform::IDENTITY).unwrap();
    let unboxed_node = f.world.spawn_child(root, LocalTransform::IDENTITY).unwrap();
    let under_empty = f
        .world
        .spawn_child(empty, LocalTransform::IDENTITY)
        .unwrap();
    let lone = f.world.spawn_node(LocalTransform::IDENTITY);
    let unboxed = f.world.spawn(());
    f.world.attach_object(unboxed_node, unboxed).unwrap();
    let unattached = f.world.spawn((LocalBounds(aabb([0.0; 3], [1.0; 3])),));
    f.run();
    for n in [root, empty, unboxed_node, under_empty, lone] {
        assert_eq!(f.bounds.node_bounds(n), None, "node {n:?}");
    }
    assert_eq!(f.bounds.object_bounds(unboxed), None);
    assert_eq!(f.bounds.object_bounds(unattached), None, "not attached");
    // Once one box appears below, every ancestor has one; siblings do not.
    f.world
        .insert_one(unboxed, LocalBounds(aabb([0.0; 3], [0.0; 3])))
        .unwrap();
    f.run();
    let point = aabb([0.0; 3], [0.0; 3]);
    assert_eq!(f.bounds.object_bounds(unboxed), Some(point));
    assert_eq!(f.bounds.node_bounds(unboxed_node), Some(point));
    assert_eq!(f.bounds.node_bounds(root), Some(point));
    assert_eq!(f.bounds.node_bounds(empty), None);
    assert_eq!(f.bounds.node_bounds(lone), None);
    assert_matches_reference(&f.world, &f.bounds);
}

#[test]
fn point_and_flat_boxes_stay_boxes_and_negative_scales_keep_min_below_max() {
    let mut f = Frame::new();
    let n = f.world.spawn_node(LocalTransform::new(
        Vec3::new(1.0, 2.0, 3.0),
        Quat::from_axis_angle(Vec3::new(1.0, 1.0, 0.0).normalize(), 0.7),
        Vec3::new(-2.0, 0.5, -1.5),
    ));
    let point = object(&mut f.world, n, aabb([1.0, -1.0, 2.0], [1.0, -1.0, 2.0]));
    let flat = object(&mut f.world, n, aabb([-1.0, 0.0, -1.0], [1.0, 0.0, 1.0]));
    let solid = object(&mut f.world, n, aabb([-1.0, -2.0, -3.0], [3.0, 2.0, 1.0]));
    f.run();
    let w = *f.world.get::<&WorldTransform>(n).unwrap();
    let p = f.bounds.object_bounds(point).unwrap();
    assert!((p.max() - p.min()).abs().max_element() <= 1e-6, "{p}");
    assert!((p.min() - w.matrix().transform_point3(Vec3::new(1.0, -1.0, 2.0))).length() < 1e-5);
    for o in [point, flat, solid] {
        let b = f.bounds.object_bounds(o).unwrap();
        assert!(b.min().cmple(b.max()).all(), "{b}");
    }
    assert_aabb_near(
        f.bounds.object_bounds(solid),
        corners_by_matrix(&aabb([-1.0, -2.0, -3.0], [3.0, 2.0, 1.0]), &w),
        "solid",
    );
    assert_matches_reference(&f.world, &f.bounds);
}

/// A named edit of a world.
type Step = Box<dyn Fn(&mut World)>;

#[test]
fn bounds_follow_every_kind_of_edit_in_the_next_frame() {
    let mut f = Frame::new();
    let a = f
        .world
        .spawn_node(LocalTransform::from_translation(Vec3::X));
    let b = f
        .world
        .spawn_child(a, LocalTransform::from_rotation(Quat::from_rotation_y(0.3)))
        .unwrap();
    let c = f
        .world
        .spawn_child(b, LocalTransform::from_scale(Vec3::new(1.0, 2.0, 3.0)))
        .unwrap();
    let d = f
        .world
        .spawn_node(LocalTransform::from_translation(Vec3::Y * 4.0));
    let oa = object(&mut f.world, a, aabb([0.0; 3], [1.0; 3]));
    let ob = object(&mut f.world, b, aabb([-1.0; 3], [0.0; 3]));
    let oc = object(&mut f.world, c, aabb([2.0; 3], [3.0; 3]));
    let od = object(&mut f.world, d, aabb([0.0; 3], [0.5; 3]));
    f.run();
    assert_matches_reference(&f.world, &f.bounds);
    let steps: Vec<(&str, Step)> = vec![
        (
            "move a",
            Box::new(move |w| {
                w.node_mut(a)
                    .unwrap()
                    .set_position(Vec3::new(-3.0, 1.0, 2.0))
                    .unwrap();
            }),
        ),
        (
            "turn b",
            Box::new(move |w| {
                w.node_mut(b)
                    .unwrap()
                    .set_rotation(Quat::from_rotation_x(1.2))
                    .unwrap();
            }),
        ),
        (
            "scale c",
            Box::new(move |w| {
                w.node_mut(c)
                    .unwrap()
                    .set_scale(Vec3::new(0.5, -1.0, 2.0))
                    .unwrap();
            }),
        ),
        (
            "inherit",
            Box::new(move |w| {
                w.insert_one(c, Inherit::NONE).unwrap();
            }),
        ),
        (
            "new local box",
            Box::new(move |w| {
                w.insert_one(oc, LocalBounds(aabb([-5.0; 3], [-4.0; 3])))
                    .unwrap();
            }),
        ),
        (
            "local box removed",
            Box::new(move |w| {
                w.remove_one::<LocalBounds>(ob).unwrap();
            }),
        ),
        (
            "local box back",
            Box::new(move |w| {
                w.insert_one(ob, LocalBounds(aabb([0.0; 3], [9.0; 3])))
                    .unwrap();
            }),
        ),
        (
            "detach",
            Box::new(move |w| {
                w.detach_object(oa).unwrap();
            }),
        ),
        (
            "attach elsewhere",
            Box::new(move |w| {
                w.attach_object(c, oa).unwrap();
            }),
        ),
        (
            "move object between nodes",
            Box::new(move |w| {
                w.detach_object(od).unwrap();
                w.attach_object(b, od).unwrap();
            }),
        ),
        (
            "reparent keeping world",
            Box::new(move |w| {
                w.set_parent_keep_world(c, d).unwrap();
            }),
        ),
        (
            "reparent",
            Box::new(move |w| {
                w.set_parent(b, d).unwrap();
            }),
        ),
        (
            "detach node",
            Box::new(move |w| {
                w.detach(b).unwrap();
            }),
        ),
        (
            "despawn node",
            Box::new(move |w| {
                w.despawn_node(d).unwrap();
            }),
        ),
        (
            "despawn object behind the back",
            Box::new(move |w| {
                w.despawn(oc).unwrap();
            }),
        ),
        (
            "despawn recursive",
            Box::new(move |w| {
                w.despawn_recursive(b).unwrap();
            }),
        ),
    ];
    for (what, step) in steps {
        step(&mut f.world);
        f.run();
        if let Err(e) = check_against_reference(&f.world, &f.bounds) {
            panic!("after {what}: {e}");
        }
    }
}

#[test]
fn a_scene_without_objects_has_no_boxes_and_no_bounds_work_even_when_everything_moves() {
    let mut f = Frame::new();
    let root = f.world.spawn_node(LocalTransform::IDENTITY);
    let kid = f.world.spawn_child(root, LocalTransform::IDENTITY).unwrap();
    let o = object(&mut f.world, kid, aabb([0.0; 3], [1.0; 3]));
    f.run();
    assert!(f.bounds.node_bounds(root).is_some());
    // The last object goes: every box is null again, and moving every node
    // recomputes nothing.
    f.world.detach_object(o).unwrap();
    let s = f.run();
    assert!(s.rebuilt);
    for n in [root, kid] {
        assert_eq!(f.bounds.node_bounds(n), None);
    }
    for frame in 1..4 {
        for local in f.world.query_mut::<&mut LocalTransform>() {
            local.translation.x = frame as f32;
        }
        let s = f.run();
        assert_eq!((s.nodes, s.objects), (2, 0));
        assert_eq!((s.objects_updated, s.nodes_updated), (0, 0), "{s:?}");
        assert_eq!(f.bounds.node_bounds(root), None);
    }
    // An object again: boxes come back where it is.
    f.world.attach_object(root, o).unwrap();
    f.run();
    assert_aabb_near(
        f.bounds.node_bounds(root),
        aabb([3.0, 0.0, 0.0], [4.0, 1.0, 1.0]),
        "root",
    );
    assert_eq!(f.bounds.node_bounds(kid), None);
}

#[test]
fn the_first_pass_builds_everything_and_a_frame_where_nothing_changed_recomputes_nothing() {
    let mut f = Frame::new();
    let root = f.world.spawn_node(LocalTransform::IDENTITY);
    let kid = f
        .world
        .spawn_child(root, LocalTransform::from_translation(Vec3::X))
        .unwrap();
    let _free_node = f.world.spawn_node(LocalTransform::IDENTITY);
    object(&mut f.world, root, aabb([0.0; 3], [1.0; 3]));
    object(&mut f.world, kid, aabb([0.0; 3], [1.0; 3]));
    let unboxed = f.world.spawn(());
    f.world.attach_object(kid, unboxed).unwrap();
    let first = f.run();
    assert!(first.rebuilt);
    assert_eq!((first.nodes, first.objects), (3, 3));
    assert_eq!(first.objects_updated, 3);
    assert_eq!(first.nodes_updated, 3);
    for _ in 0..3 {
        let s = f.run();
        assert!(!s.rebuilt);
        assert_eq!((s.objects_updated, s.nodes_updated), (0, 0), "{s:?}");
        assert_eq!((s.nodes, s.objects), (3, 3));
    }
    // Visibility and query masks are not part of any box.
    f.world.set_visible(root, false, true).unwrap();
    f.world
        .insert_one(unboxed, hecs_scene::QueryMask(4))
        .unwrap();
    f.run();
    let s = f.run();
    assert_eq!((s.objects_updated, s.nodes_updated), (0, 0), "{s:?}");
    // Writing the same local transform again is no change either.
    f.world
        .node_mut(kid)
        .unwrap()
        .set_position(Vec3::X)
        .unwrap();
    let s = f.run();
    assert_eq!((s.objects_updated, s.nodes_updated), (0, 0), "{s:?}");
}

#[test]
fn moving_a_leaf_recomputes_its_own_objects_and_at_most_its_ancestors() {
    let mut f = Frame::new();
    let root = f.world.spawn_node(LocalTransform::IDENTITY);
    let mid = f.world.spawn_child(root, LocalTransform::IDENTITY).unwrap();
    let leaf = f.world.spawn_child(mid, LocalTransform::IDENTITY).unwrap();
    let other = f.world.spawn_child(root, LocalTransform::IDENTITY).unwrap();
    for n in [root, mid, other, other] {
        object(&mut f.world, n, aabb([0.0; 3], [1.0; 3]));
    }
    for _ in 0..3 {
        object(&mut f.world, leaf, aabb([0.0; 3], [1.0; 3]));
    }
    f.run();
    f.world
        .node_mut(leaf)
        .unwrap()
        .set_position(Vec3::new(50.0, 0.0, 0.0))
        .unwrap();
    let s = f.run();
    assert_eq!(s.objects_updated, 3, "{s:?}");
    assert!((1..=3).contains(&s.nodes_updated), "{s:?}");
    assert_matches_reference(&f.world, &f.bounds);
}

#[test]
fn a_second_bounds_pass_for_the_same_propagation_recomputes_nothing_and_a_missed_pass_loses_nothing()
 {
    let mut f = Frame::new();
    let n = f.world.spawn_node(LocalTransform::IDENTITY);
    let m = f.world.spawn_node(LocalTransform::IDENTITY);
    object(&mut f.world, n, aabb([0.0; 3], [1.0; 3]));
    object(&mut f.world, m, aabb([0.0; 3], [1.0; 3]));
    f.run();
    f.world
        .node_mut(n)
        .unwrap()
        .set_position(Vec3::splat(3.0))
        .unwrap();
    f.run();
    let again = update_bounds(&f.world, &f.cache, &mut f.bounds);
    assert_eq!((again.objects_updated, again.nodes_updated), (0, 0));
    assert_matches_reference(&f.world, &f.bounds);
    // n moves, and two propagation passes run before the next bounds pass:
    // the second pass changes nothing, yet n's move must be seen.
    f.world
        .node_mut(n)
        .unwrap()
        .set_position(Vec3::splat(-7.0))
        .unwrap();
    propagate_transforms(&mut f.world, &mut f.cache);
    propagate_transforms(&mut f.world, &mut f.cache);
    update_bounds(&f.world, &f.cache, &mut f.bounds);
    assert_matches_reference(&f.world, &f.bounds);
}

#[test]
fn bounds_of_entities_the_pass_did_not_see_are_none() {
    let mut f = Frame::new();
    let n = f.world.spawn_node(LocalTransform::IDENTITY);
    let o = object(&mut f.world, n, aabb([0.0; 3], [1.0; 3]));
    f.run();
    let stranger = f.world.spawn((LocalBounds(aabb([0.0; 3], [1.0; 3])),));
    let late = f.world.spawn_node(LocalTransform::IDENTITY);
    assert_eq!(f.bounds.object_bounds(stranger), None);
    assert_eq!(f.bounds.node_bounds(late), None);
    assert_eq!(f.bounds.node_bounds(o), None, "an object is not a node");
    assert_eq!(f.bounds.object_bounds(n), None, "a node is not an object");
    // Despawned, and its id taken by a new entity.
    f.world.despawn_recursive_with_objects(n).unwrap();
    let reborn = f.world.spawn_node(LocalTransform::IDENTITY);
    f.run();
    assert_eq!(f.bounds.node_bounds(n), None);
    assert_eq!(f.bounds.object_bounds(o), None);
    assert_eq!(f.bounds.node_bounds(reborn), None);
    assert_eq!(BoundsCache::new().node_bounds(reborn), None);
}

#[test]
fn scene_update_computes_bounds_after_tracking_so_they_belong_to_the_same_frame() {
    let mut world = World::new();
    let mut scene = Scene::new();
    let target = world.spawn_node(LocalTransform::from_translation(Vec3::new(10.0, 0.0, 0.0)));
    let holder = world.spawn_node(LocalTransform::IDENTITY);
    let tracker = world.spawn_child(holder, LocalTransform::IDENTITY).unwrap();
    let arm = world
        .spawn_child(
            tracker,
            LocalTransform::from_translation(Vec3::new(0.0, 0.0, -5.0)),
        )
        .unwrap();
    let o = object(&mut world, arm, aabb([-0.5; 3], [0.5; 3]));
    world
        .node_mut(tracker)
        .unwrap()
        .set_auto_tracking(Some(target), Vec3::NEG_Z, Vec3::ZERO)
        .unwrap();
    let report = scene.update(&mut world, 0.0);
    assert_eq!(report.tracking.tracked, 1);
    assert!(report.bounds.objects_updated >= 1);
    // The arm points at the target now: its box is around (5, 0, 0).
    let expected = aabb([4.5, -0.5, -0.5], [5.5, 0.5, 0.5]);
    assert_aabb_near(scene.bounds().object_bounds(o), expected, "arm's object");
    assert_aabb_near(
        scene.bounds().node_bounds(holder),
        expected,
        "the tracker's parent",
    );
    assert_matches_reference(&world, scene.bounds());
    // The target moves: the same frame's bounds follow.
    world
        .node_mut(target)
        .unwrap()
        .set_position(Vec3::new(0.0, 0.0, 10.0))
        .unwrap();
    scene.update(&mut world, 0.0);
    assert_aabb_near(
        scene.bounds().node_bounds(holder),
        aabb([-0.5, -0.5, 4.5], [0.5, 0.5, 5.5]),
        "after the target moved",
    );
    assert_matches_reference(&world, scene.bounds());
}

#[test]
fn an_object_that_loses_its_local_bounds_loses_its_world_box_in_the_next_frame() {
    let mut f = Frame::new();
    let n = f.world.spawn_node(LocalTransform::IDENTITY);
    let o = object(&mut f.world, n, aabb([0.0; 3], [1.0; 3]));
    f.run();
    f.world.remove_one::<LocalBounds>(o).unwrap();
    f.run();
    assert_eq!(f.bounds.object_bounds(o), None);
    assert_eq!(f.bounds.node_bounds(n), None);
}

#[test]
fn an_object_that_gains_a_point_box_at_the_origin_gets_that_world_box() {
    let mut f = Frame::new();
    let n = f.world.spawn_node(LocalTransform::IDENTITY);
    let o = f.world.spawn(());
    f.world.attach_object(n, o).unwrap();
    f.run();
    let point = aabb([0.0; 3], [0.0; 3]);
    f.world.insert_one(o, LocalBounds(point)).unwrap();
    f.run();
    assert_eq!(f.bounds.object_bounds(o), Some(point));
    assert_eq!(f.bounds.node_bounds(n), Some(point));
}

// ---------------------------------------------------------------------------
// Random scenes and edits

use hecs_scene_tests::TrsSpec as Trs;

fn scale_component() -> impl Strategy<Value = f32> {
    prop_oneof![8 => 0.3f32..2.0, 1 => -2.0f32..-0.3]
}

fn trs() -> impl Strategy<Value = Trs> {
    (
        proptest::array::uniform3(-5.0f32..5.0),
        proptest::array::uniform3(-1.0f32..1.0),
        -3.2f32..3.2,
        proptest::array::uniform3(scale_component()),
    )
        .prop_map(|(t, axis, angle, s)| Trs { t, axis, angle, s })
}

#[derive(Clone, Debug)]
struct BoxSpec {
    lo: [f32; 3],
    size: [f32; 3],
}

impl BoxSpec {
    fn aabb(&self) -> Aabb {
        let lo = Vec3::from(self.lo);
        Aabb::new(lo, lo + Vec3::from(self.size)).unwrap()
    }
}

fn box_spec() -> impl Strategy<Value = BoxSpec> {
    (
        proptest::array::uniform3(-2.0f32..2.0),
        proptest::array::uniform3(prop_oneof![1 => Just(0.0f32), 4 => 0.0f32..3.0]),
    )
        .prop_map(|(lo, size)| BoxSpec { lo, size })
}

#[derive(Clone, Debug)]
struct SceneSpec {
    /// Each node's parent among the nodes before it (`None`: a root).
    nodes: Vec<(Option<Index>, Trs)>,
    /// Each object's node (`None`: not attached) and box.
    objects: Vec<(Option<Index>, Option<BoxSpec>)>,
}

fn scene_spec() -> impl Strategy<Value = SceneSpec> {
    (
        proptest::collection::vec(
            (proptest::option::weighted(0.75, any::<Index>()), trs()),
            1..10,
        ),
        proptest::collection::vec(
            (
                proptest::option::weighted(0.85, any::<Index>()),
                proptest::option::weighted(0.8, box_spec()),
            ),
            0..14,
        ),
    )
        .prop_map(|(nodes, objects)| SceneSpec { nodes, objects })
}

#[derive(Clone, Debug)]
enum Edit {
    Move(Index, Trs),
    Reparent(Index, Option<Index>, bool),
    Inherit(Index, bool, bool),
    Attach(Index, Index),
    Detach(Index),
    SetBounds(Index, Option<BoxSpec>),
    DespawnNode(Index, u8),
    DespawnObject(Index),
    Hide(Index, bool),
    SetVisible(Index, bool, bool),
    SpawnNode(Option<Index>, Trs),
    SpawnObject(Option<Index>, Option<BoxSpec>),
    Track(Index, Option<Index>, bool),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<Index>(), trs()).prop_map(|(n, t)| Edit::Move(n, t)),
        2 => (any::<Index>(), proptest::option::of(any::<Index>()), any::<bool>())
            .prop_map(|(n, p, k)| Edit::Reparent(n, p, k)),
        1 => (any::<Index>(), any::<bool>(), any::<bool>()).prop_map(|(n, o, s)| Edit::Inherit(n, o, s)),
        2 => (any::<Index>(), any::<Index>()).prop_map(|(o, n)| Edit::Attach(o, n)),
        2 => any::<Index>().prop_map(Edit::Detach),
        2 => (any::<Index>(), proptest::option::weighted(0.8, box_spec()))
            .prop_map(|(o, b)| Edit::SetBounds(o, b)),
        1 => (any::<Index>(), 0u8..3).prop_map(|(n, m)| Edit::DespawnNode(n, m)),
        1 => any::<Index>().prop_map(Edit::DespawnObject),
        1 => (any::<Index>(), any::<bool>()).prop_map(|(o, v)| Edit::Hide(o, v)),
        1 => (any::<Index>(), any::<bool>(), any::<bool>()).prop_map(|(n, v, c)| Edit::SetVisible(n, v, c)),
        1 => (proptest::option::of(any::<Index>()), trs()).prop_map(|(p, t)| Edit::SpawnNode(p, t)),
        1 => (proptest::option::of(any::<Index>()), proptest::option::of(box_spec()))
            .prop_map(|(n, b)| Edit::SpawnObject(n, b)),
        1 => (any::<Index>(), proptest::option::weighted(0.7, any::<Index>()), any::<bool>())
            .prop_map(|(n, t, y)| Edit::Track(n, t, y)),
    ]
}

/// The objects spawned so far (alive or not).
struct Harness {
    objects: Vec<Entity>,
}

fn pick(v: &[Entity], i: &Index) -> Option<Entity> {
    (!v.is_empty()).then(|| v[i.index(v.len())])
}

impl Harness {
    fn build(world: &mut World, spec: &SceneSpec) -> Self {
        let mut nodes: Vec<Entity> = Vec::new();
        for (parent, t) in &spec.nodes {
            let n = match parent.as_ref().and_then(|p| pick(&nodes, p)) {
                Some(p) => world.spawn_child(p, t.local()).unwrap(),
                None => world.spawn_node(t.local()),
            };
            nodes.push(n);
        }
        let mut objects = Vec::new();
        for (node, b) in &spec.objects {
            let o = match b {
                Some(b) => world.spawn((LocalBounds(b.aabb()),)),
                None => world.spawn(()),
            };
            if let Some(n) = node.as_ref().and_then(|n| pick(&nodes, n)) {
                world.attach_object(n, o).unwrap();
            }
            objects.push(o);
        }
        Self { objects }
    }

    fn live_objects(&self, world: &World) -> Vec<Entity> {
        self.objects
            .iter()
            .copied()
            .filter(|&o| world.contains(o))
            .collect()
    }

    fn apply(&mut self, world: &mut World, edit: &Edit) {
        let nodes = live_nodes(world);
        let objects = self.live_objects(world);
        match edit {
            Edit::Move(n, t) => {
                if let Some(n) = pick(&nodes, n) {
                    world.node_mut(n).unwrap().set_local(t.local()).unwrap();
                }
            }
            Edit::Reparent(n, p, keep_world) => {
                let Some(n) = pick(&nodes, n) else { return };
                match (p.as_ref().and_then(|p| pick(&nodes, p)), keep_world) {
                    (Some(p), false) => drop(world.set_parent(n, p)),
                    (Some(p), true) => drop(world.set_parent_keep_world(n, p)),
                    (None, false) => world.detach(n).unwrap(),
                    (None, true) => world.detach_keep_world(n).unwrap(),
                }
            }
            Edit::Inherit(n, orientation, scale) => {
                if let Some(n) = pick(&nodes, n) {
                    world.node_mut(n).unwrap().set_inherit(Inherit {
                        orientation: *orientation,
                        scale: *scale,
                    });
                }
            }
            Edit::Attach(o, n) => {
                if let (Some(o), Some(n)) = (pick(&objects, o), pick(&nodes, n)) {
                    let _ = world.attach_object(n, o);
                }
            }
            Edit::Detach(o) => {
                if let Some(o) = pick(&objects, o) {
                    world.detach_object(o).unwrap();
                }
            }
            Edit::SetBounds(o, b) => {
                let Some(o) = pick(&objects, o) else { return };
                match b {
                    Some(b) => world.insert_one(o, LocalBounds(b.aabb())).unwrap(),
                    None => drop(world.remove_one::<LocalBounds>(o)),
                }
            }
            Edit::DespawnNode(n, mode) => {
                let Some(n) = pick(&nodes, n) else { return };
                match mode {
                    0 => world.despawn_node(n).unwrap(),
                    1 => drop(world.despawn_recursive(n).unwrap()),
                    _ => drop(world.despawn_recursive_with_objects(n).unwrap()),
                }
            }
            Edit::DespawnObject(o) => {
                // Behind the API's back: its node's list keeps the dead entry.
                if let Some(o) = pick(&objects, o) {
                    world.despawn(o).unwrap();
                }
            }
            Edit::Hide(o, v) => {
                if let Some(o) = pick(&objects, o) {
                    world.insert_one(o, Visible(*v)).unwrap();
                }
            }
            Edit::SetVisible(n, v, cascade) => {
                if let Some(n) = pick(&nodes, n) {
                    world.set_visible(n, *v, *cascade).unwrap();
                }
            }
            Edit::SpawnNode(p, t) => match p.as_ref().and_then(|p| pick(&nodes, p)) {
                Some(p) => drop(world.spawn_child(p, t.local()).unwrap()),
                None => drop(world.spawn_node(t.local())),
            },
            Edit::SpawnObject(n, b) => {
                let o = match b {
                    Some(b) => world.spawn((LocalBounds(b.aabb()),)),
                    None => world.spawn(()),
                };
                if let Some(n) = n.as_ref().and_then(|n| pick(&nodes, n)) {
                    world.attach_object(n, o).unwrap();
                }
                self.objects.push(o);
            }
            Edit::Track(n, t, fixed_yaw) => {
                let Some(n) = pick(&nodes, n) else { return };
                let target = t.as_ref().and_then(|t| pick(&nodes, t)).filter(|&t| t != n);
                let _ =
                    world
                        .node_mut(n)
                        .unwrap()
                        .set_auto_tracking(target, Vec3::NEG_Z, Vec3::ZERO);
                if *fixed_yaw {
                    world.insert_one(n, FixedYawAxis(Vec3::Y)).unwrap();
                } else {
                    let _ = world.remove_one::<FixedYawAxis>(n);
                }
            }
        }
    }
}

/// The objects in the subtrees of the trackers (what a tracking pass may
/// move without anything else changing).
fn objects_under_trackers(world: &World) -> usize {
    let trackers: Vec<Entity> = world
        .query::<(Entity, &AutoTrack)>()
        .iter()
        .map(|(e, _)| e)
        .collect();
    live_nodes(world)
        .into_iter()
        .filter(|&n| {
            trackers
                .iter()
                .any(|&t| hecs_scene_tests::is_ancestor_or_self(world, t, n))
        })
        .map(|n| attached(world, n).len())
        .sum()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// After every frame of propagate → track → bounds on a random scene
    /// under random edits, every node and object box equals the
    /// recomputation from scratch (within 1e-5 of the scene's size), and a
    /// frame right after it with no edit recomputes nothing (only what
    /// the trackers move, when there are trackers; a frame that lost a
    /// target is given one frame to settle, since switching tracking off
    /// is itself an edit).
    #[test]
    fn bounds_equal_a_recomputation_from_scratch_after_every_frame_of_random_edits(
        spec in scene_spec(),
        frames in proptest::collection::vec(proptest::collection::vec(edit(), 0..6), 1..6),
    ) {
        let mut f = Frame::new();
        let mut h = Harness::build(&mut f.world, &spec);
        f.run();
        if let Err(e) = check_against_reference(&f.world, &f.bounds) {
            return Err(TestCaseError::fail(format!("first frame: {e}")));
        }
        for (k, edits) in frames.iter().enumerate() {
            for e in edits {
                h.apply(&mut f.world, e);
            }
            let (tracking, _) = f.run_reporting();
            if let Err(e) = check_against_reference(&f.world, &f.bounds) {
                return Err(TestCaseError::fail(format!("frame {k}: {e}")));
            }
            if !tracking.lost.is_empty() {
                // Losing a target removed `AutoTrack` components, an edit
                // of its own that the next frame sees; settle it first.
                f.run();
            }
            let still = f.run();
            let tracked = objects_under_trackers(&f.world);
            if tracked == 0 && f.world.query::<&AutoTrack>().iter().count() == 0 {
                prop_assert_eq!((still.objects_updated, still.nodes_updated), (0, 0),
                    "frame {} again: {:?}", k, still);
            } else {
                prop_assert!(still.objects_updated <= tracked, "frame {} again: {:?}", k, still);
            }
            prop_assert!(!still.rebuilt);
            if let Err(e) = check_against_reference(&f.world, &f.bounds) {
                return Err(TestCaseError::fail(format!("frame {k} again: {e}")));
            }
        }
    }
}

/// The nodes with their boxes, each object's box, and a query's hits.
type BoundsView = (
    Vec<(Entity, Option<Aabb>)>,
    Vec<Option<Aabb>>,
    Vec<QueryHit>,
);

/// Everything a `BoundsCache` shows, in its order: the nodes in
/// pre-order with their boxes, each object's box, and a box query around
/// everything (objects in depth-first order).
fn bounds_view(bounds: &BoundsCache, objects: &[Entity]) -> BoundsView {
    let nodes = bounds
        .nodes()
        .iter()
        .map(|&n| (n, bounds.node_bounds(n)))
        .collect();
    let boxes = objects.iter().map(|&o| bounds.object_bounds(o)).collect();
    let mut hits = Vec::new();
    let all = aabb([-1e6; 3], [1e6; 3]);
    bounds.query_box(&all, QueryFilter::ALL, &mut hits);
    (nodes, boxes, hits)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 128,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// A frame whose only edits are reparents keeps the node set and the
    /// objects, so the bounds cache lays its objects out again in the new
    /// order instead of reading them afresh: what it shows then, and after
    /// a next frame that changes objects' boxes and flags (found through
    /// the re-laid-out places), is exactly what a cache built from scratch
    /// for the same frame shows, order included.
    #[test]
    fn a_relinked_frame_shows_what_a_fresh_bounds_cache_shows(
        spec in scene_spec(),
        frames in proptest::collection::vec(
            proptest::collection::vec(
                (any::<Index>(), proptest::option::of(any::<Index>()), any::<bool>()),
                1..4,
            ),
            1..5,
        ),
        object_edits in proptest::collection::vec(
            (any::<Index>(), proptest::option::of(box_spec()), any::<bool>()),
            1..4,
        ),
    ) {
        let mut f = Frame::new();
        let mut h = Harness::build(&mut f.world, &spec);
        f.run();
        for (k, edits) in frames.iter().enumerate() {
            for (n, p, keep) in edits {
                h.apply(&mut f.world, &Edit::Reparent(*n, *p, *keep));
            }
            let stats = f.run();
            let mut fresh = BoundsCache::new();
            update_bounds(&f.world, &f.cache, &mut fresh);
            let (got, want) = (
                bounds_view(&f.bounds, &h.objects),
                bounds_view(&fresh, &h.objects),
            );
            prop_assert_eq!(got, want, "frame {}, rebuilt {}", k, stats.rebuilt);
            for (o, b, visible) in &object_edits {
                h.apply(&mut f.world, &Edit::SetBounds(*o, b.clone()));
                h.apply(&mut f.world, &Edit::Hide(*o, *visible));
            }
            f.run();
            let mut fresh = BoundsCache::new();
            update_bounds(&f.world, &f.cache, &mut fresh);
            let (mut got, mut want) = (Vec::new(), Vec::new());
            let all = aabb([-1e6; 3], [1e6; 3]);
            f.bounds.query_box(&all, QueryFilter { mask: u32::MAX, visible_only: true }, &mut got);
            fresh.query_box(&all, QueryFilter { mask: u32::MAX, visible_only: true }, &mut want);
            prop_assert_eq!(got, want, "frame {} after the object edits", k);
            prop_assert_eq!(
                bounds_view(&f.bounds, &h.objects),
                bounds_view(&fresh, &h.objects),
                "frame {} after the object edits", k
            );
        }
    }
}
