//! Golden tests: the six OGRE 1.12 acceptance cases of the scene-node
//! operations.
//!
//! Oracle: OGRE 1.12 (`Ogre::Node` / `Ogre::SceneNode`). The expected numbers
//! below are OGRE's outputs for the same scene; quaternions are written as
//! `x, y, z, w` and compared up to sign, everything within 1e-4. Every case
//! reads the derived values twice: through the node handle right after the
//! edits (which must be current without a propagation pass) and from the
//! `WorldTransform` components after `propagate_transforms`.

// The expected values are OGRE's printed outputs, kept verbatim (0.70711,
// not `FRAC_1_SQRT_2`), so that they can be compared with the oracle's log.
#![allow(clippy::approx_constant)]

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::{
    Inherit, LocalTransform, SceneGraphExt, TransformCache, TransformSpace, propagate_transforms,
    rotation_arc,
};
use hecs_scene_tests::{
    TOLERANCE, assert_quat_near, assert_vec3_within, deg, reference_world_transform, stored_world,
};

/// OGRE's parent `P`: position (10, 0, 0), 90° about +Y, scale (2, 1, 1).
fn spawn_parent(world: &mut World) -> Entity {
    world.spawn_node(LocalTransform::new(
        Vec3::new(10.0, 0.0, 0.0),
        Quat::from_rotation_y(deg(90.0)),
        Vec3::new(2.0, 1.0, 1.0),
    ))
}

/// OGRE's child `C` of `P`: position (1, 0, 0), 90° about +Z, scale (1, 3, 1).
fn spawn_case1(world: &mut World) -> (Entity, Entity) {
    let p = spawn_parent(world);
    let c = world
        .spawn_child(
            p,
            LocalTransform::new(
                Vec3::new(1.0, 0.0, 0.0),
                Quat::from_rotation_z(deg(90.0)),
                Vec3::new(1.0, 3.0, 1.0),
            ),
        )
        .unwrap();
    (p, c)
}

fn xyzw(x: f32, y: f32, z: f32, w: f32) -> Quat {
    Quat::from_xyzw(x, y, z, w)
}

/// Checks `node`'s derived transform through the handle, then propagates and
/// checks the stored `WorldTransform` (and the reference) against the same
/// numbers.
#[track_caller]
fn assert_derived(world: &mut World, node: Entity, position: Vec3, rotation: Quat, scale: Vec3) {
    let handle = world.node(node).unwrap();
    assert_vec3_within(
        handle.world_position(),
        position,
        TOLERANCE,
        "handle position",
    );
    assert_quat_near(
        handle.world_rotation(),
        rotation,
        TOLERANCE,
        "handle orientation",
    );
    assert_vec3_within(handle.world_scale(), scale, TOLERANCE, "handle scale");

    let reference = reference_world_transform(world, node).unwrap();
    assert_vec3_within(
        reference.translation,
        position,
        TOLERANCE,
        "reference position",
    );
    assert_quat_near(
        reference.rotation,
        rotation,
        TOLERANCE,
        "reference orientation",
    );

    propagate_transforms(world, &mut TransformCache::new());
    let stored = stored_world(world, node);
    assert_vec3_within(
        stored.translation,
        position,
        TOLERANCE,
        "propagated position",
    );
    assert_quat_near(
        stored.rotation,
        rotation,
        TOLERANCE,
        "propagated orientation",
    );
    assert_vec3_within(stored.scale, scale, TOLERANCE, "propagated scale");
}

#[test]
fn case1_child_of_rotated_nonuniform_parent_matches_ogre() {
    let mut world = World::new();
    let (_, c) = spawn_case1(&mut world);

    assert_derived(
        &mut world,
        c,
        Vec3::new(10.0, 0.0, -2.0),
        xyzw(0.5, 0.5, 0.5, 0.5),
        Vec3::new(2.0, 3.0, 1.0),
    );
    let handle = world.node(c).unwrap();
    assert_vec3_within(
        handle.local_to_world_position(Vec3::new(1.0, 1.0, 0.0)),
        Vec3::new(10.0, 2.0, 1.0),
        TOLERANCE,
        "C local→world of (1, 1, 0)",
    );
    assert_vec3_within(
        handle.world_to_local_position(Vec3::ZERO),
        Vec3::new(0.0, 2.0 / 3.0, -10.0),
        TOLERANCE,
        "C world→local of the origin",
    );
}

#[test]
fn case2_world_translate_under_rotated_scaled_parent_matches_ogre() {
    let mut world = World::new();
    let (_, c) = spawn_case1(&mut world);

    world
        .node_mut(c)
        .unwrap()
        .translate(Vec3::new(0.0, 0.0, -4.0), TransformSpace::World)
        .unwrap();

    assert_vec3_within(
        world.node(c).unwrap().local().translation,
        Vec3::new(3.0, 0.0, 0.0),
        TOLERANCE,
        "C local position",
    );
    assert_derived(
        &mut world,
        c,
        Vec3::new(10.0, 0.0, -6.0),
        xyzw(0.5, 0.5, 0.5, 0.5),
        Vec3::new(2.0, 3.0, 1.0),
    );
}

#[test]
fn case3_world_rotate_of_child_matches_ogre() {
    let mut world = World::new();
    let (p, _) = spawn_case1(&mut world);
    let d = world.spawn_child(p, LocalTransform::IDENTITY).unwrap();

    world
        .node_mut(d)
        .unwrap()
        .rotate(Quat::from_rotation_x(deg(90.0)), TransformSpace::World)
        .unwrap();

    assert_quat_near(
        world.node(d).unwrap().local().rotation,
        xyzw(0.0, 0.0, 0.70711, 0.70711),
        TOLERANCE,
        "D local orientation",
    );
    assert_derived(
        &mut world,
        d,
        Vec3::new(10.0, 0.0, 0.0),
        xyzw(0.5, 0.5, 0.5, 0.5),
        Vec3::new(2.0, 1.0, 1.0),
    );
}

#[test]
fn case4_child_without_inherited_orientation_and_scale_matches_ogre() {
    let mut world = World::new();
    let (p, _) = spawn_case1(&mut world);
    let e = world
        .spawn_child(
            p,
            LocalTransform::new(
                Vec3::new(1.0, 2.0, 3.0),
                Quat::from_rotation_z(0.5),
                Vec3::splat(3.0),
            ),
        )
        .unwrap();
    world.node_mut(e).unwrap().set_inherit(Inherit::NONE);

    assert_derived(
        &mut world,
        e,
        Vec3::new(13.0, 2.0, -2.0),
        xyzw(0.0, 0.0, 0.2474, 0.96891),
        Vec3::splat(3.0),
    );
}

#[test]
fn case5_local_translate_after_yaw_matches_ogre() {
    let mut world = World::new();
    let (p, _) = spawn_case1(&mut world);
    let f = world.spawn_child(p, LocalTransform::IDENTITY).unwrap();

    let mut node = world.node_mut(f).unwrap();
    node.translate(Vec3::X, TransformSpace::Local).unwrap();
    node.yaw(deg(90.0), TransformSpace::Local).unwrap();
    node.translate(Vec3::X, TransformSpace::Local).unwrap();

    let local = node.local();
    assert_vec3_within(
        local.translation,
        Vec3::new(1.0, 0.0, -1.0),
        TOLERANCE,
        "F local position",
    );
    assert_quat_near(
        local.rotation,
        xyzw(0.0, 0.70711, 0.0, 0.70711),
        TOLERANCE,
        "F local orientation",
    );
}

#[test]
fn case6_set_direction_and_look_at_match_ogre() {
    let mut world = World::new();
    let g = world.spawn_node(LocalTransform::from_rotation(Quat::from_rotation_y(deg(
        90.0,
    ))));
    let h = world.spawn_child(g, LocalTransform::IDENTITY).unwrap();
    let mut node = world.node_mut(h).unwrap();

    node.set_direction(Vec3::X, TransformSpace::Parent).unwrap();
    assert_quat_near(
        node.local().rotation,
        xyzw(0.0, -0.70711, 0.0, 0.70711),
        TOLERANCE,
        "H after set_direction(+X, Parent)",
    );

    // The target is opposite the current direction: the half-turn branch.
    node.set_direction(Vec3::Z, TransformSpace::World).unwrap();
    assert_quat_near(
        node.local().rotation,
        xyzw(0.0, 0.70711, 0.0, 0.70711),
        TOLERANCE,
        "H after set_direction(+Z, World)",
    );
    assert_quat_near(
        node.world_rotation(),
        xyzw(0.0, 1.0, 0.0, 0.0),
        TOLERANCE,
        "H derived after set_direction(+Z, World)",
    );

    node.set_rotation(Quat::IDENTITY).unwrap();
    node.set_fixed_yaw_axis(Some(Vec3::Z)).unwrap();
    node.set_direction(Vec3::X, TransformSpace::Parent).unwrap();
    assert_quat_near(
        node.local().rotation,
        xyzw(-0.5, 0.5, 0.5, -0.5),
        TOLERANCE,
        "H after set_direction(+X, Parent) with fixed yaw axis +Z",
    );

    node.set_fixed_yaw_axis(None).unwrap();
    node.set_rotation(Quat::IDENTITY).unwrap();
    node.look_at(Vec3::new(0.0, 5.0, 0.0), TransformSpace::World)
        .unwrap();
    assert_quat_near(
        node.local().rotation,
        xyzw(0.70711, 0.0, 0.0, 0.70711),
        TOLERANCE,
        "H after look_at((0, 5, 0), World)",
    );
    assert_derived(
        &mut world,
        h,
        Vec3::ZERO,
        xyzw(0.5, 0.5, -0.5, 0.5),
        Vec3::ONE,
    );
}

/// `Vector3::getRotationTo` as OGRE 1.12.10 printed it, `(x, y, z, w)`:
/// Hocevar's form, with OGRE's half-turn axis for opposite vectors.
const OGRE_ROTATION_TO: [([f32; 3], [f32; 3], [f32; 4]); 9] = [
    ([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]),
    ([0.0, 0.0, -1.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 0.0]),
    ([0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0, 0.0]),
    (
        [1.0, 2.0, 3.0],
        [-1.0, -2.0, -3.0],
        [0.0, -0.8320503, 0.5547002, 0.0],
    ),
    (
        [3.0, 0.5, -2.0],
        [-6.0, -1.0, 4.0],
        [-0.16439898, 0.9863939, 0.0, 0.0],
    ),
    (
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 0.70710677, 0.70710677],
    ),
    (
        [2.0, -1.0, 0.5],
        [0.3, 4.0, -2.0],
        [0.0, 0.37794617, 0.75589234, 0.53458714],
    ),
    ([0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]),
    ([0.001, 0.0, -1.0], [-0.001, 0.0, 1.0], [0.0, 1.0, 0.0, 0.0]),
];

#[test]
fn rotation_arc_matches_ogre_get_rotation_to_including_half_turns() {
    for (from, to, expected) in OGRE_ROTATION_TO {
        let got = rotation_arc(Vec3::from_array(from), Vec3::from_array(to));
        let expected = Quat::from_array(expected);
        // The same quaternion, sign included: a half turn's axis is OGRE's.
        assert!(
            got.abs_diff_eq(expected, 1e-6),
            "rotation_arc({from:?}, {to:?}) = {got:?}, OGRE {expected:?}"
        );
    }
}

#[test]
fn rotation_arc_of_a_zero_vector_is_the_identity() {
    assert_eq!(rotation_arc(Vec3::ZERO, Vec3::X), Quat::IDENTITY);
    assert_eq!(rotation_arc(Vec3::Y, Vec3::ZERO), Quat::IDENTITY);
}
