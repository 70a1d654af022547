//! Behaviour tests of the node operations (`NodeMut`, docs/SEMANTICS.md §3) in all
//! three spaces, checked against the formulas with the parent's and the
//! node's derived values taken from the recursive reference.
//!
//! First every refused argument and its error (each leaves the node
//! unchanged), then each operation, then the edges (roots, inherit flags
//! off, zero vectors).

use glam::{Mat3, Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::{Inherit, LocalTransform, NodeError, NodeMut, SceneGraphExt, TransformSpace};
use hecs_scene_tests::{
    TOLERANCE, assert_quat_near, assert_transform_near, assert_vec3_near, deg,
    reference_world_transform, snapshot, stored_local,
};

const SPACES: [TransformSpace; 3] = [
    TransformSpace::Local,
    TransformSpace::Parent,
    TransformSpace::World,
];

/// The inherit settings every operation is tried with.
const INHERITS: [Inherit; 4] = [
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
];

/// `g → p → n`, every node rotated and non-uniformly scaled; `n` gets the
/// given inherit flags.
struct Scene {
    world: World,
    g: Entity,
    p: Entity,
    n: Entity,
}

fn scene(inherit: Inherit) -> Scene {
    let mut world = World::new();
    let g = world.spawn_node(LocalTransform::new(
        Vec3::new(3.0, -1.0, 2.0),
        Quat::from_axis_angle(Vec3::new(1.0, 2.0, -1.0).normalize(), 0.9),
        Vec3::new(2.0, 0.5, 1.5),
    ));
    let p = world
        .spawn_child(
            g,
            LocalTransform::new(
                Vec3::new(-1.0, 2.0, 0.5),
                Quat::from_rotation_y(deg(70.0)),
                Vec3::new(1.0, 3.0, 0.75),
            ),
        )
        .unwrap();
    let n = world
        .spawn_child(
            p,
            LocalTransform::new(
                Vec3::new(0.5, -1.5, 2.0),
                Quat::from_axis_angle(Vec3::new(0.0, 1.0, 1.0).normalize(), -1.1),
                Vec3::new(0.5, 2.0, 1.25),
            ),
        )
        .unwrap();
    world.node_mut(n).unwrap().set_inherit(inherit);
    Scene { world, g, p, n }
}

fn reference(world: &World, e: Entity) -> hecs_scene::WorldTransform {
    reference_world_transform(world, e).unwrap()
}

fn d() -> Vec3 {
    Vec3::new(0.7, -1.3, 2.1)
}

fn r() -> Quat {
    Quat::from_axis_angle(Vec3::new(-0.4, 1.0, 0.3).normalize(), 0.8)
}

const HALF_TURN_Y: Quat = Quat::from_xyzw(0.0, 1.0, 0.0, 0.0);

/// Which `NodeError` an invalid argument must give.
#[derive(Clone, Copy, Debug)]
enum Refusal {
    NonFinite,
    ZeroLength,
}

type NodeCase<'a> = (
    &'a str,
    Box<dyn Fn(&mut NodeMut<'_>) -> Result<(), NodeError>>,
    Refusal,
);

#[test]
fn every_invalid_node_argument_is_refused_with_its_error_and_changes_nothing() {
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    let nan = Vec3::new(0.0, f32::NAN, 0.0);
    let inf = Vec3::new(f32::INFINITY, 0.0, 0.0);
    let nan_q = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
    let zero_q = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);

    let mut cases: Vec<NodeCase> = Vec::new();
    for space in SPACES {
        cases.push((
            "translate NaN",
            Box::new(move |m| m.translate(nan, space)),
            Refusal::NonFinite,
        ));
        cases.push((
            "translate infinite",
            Box::new(move |m| m.translate(inf, space)),
            Refusal::NonFinite,
        ));
        cases.push((
            "rotate NaN",
            Box::new(move |m| m.rotate(nan_q, space)),
            Refusal::NonFinite,
        ));
        cases.push((
            "rotate zero quaternion",
            Box::new(move |m| m.rotate(zero_q, space)),
            Refusal::ZeroLength,
        ));
        cases.push((
            "rotate_axis zero axis",
            Box::new(move |m| m.rotate_axis(Vec3::ZERO, 1.0, space)),
            Refusal::ZeroLength,
        ));
        cases.push((
            "rotate_axis NaN axis",
            Box::new(move |m| m.rotate_axis(nan, 1.0, space)),
            Refusal::NonFinite,
        ));
        cases.push((
            "rotate_axis NaN angle",
            Box::new(move |m| m.rotate_axis(Vec3::X, f32::NAN, space)),
            Refusal::NonFinite,
        ));
        cases.push((
            "yaw infinite angle",
            Box::new(move |m| m.yaw(f32::INFINITY, space)),
            Refusal::NonFinite,
        ));
        cases.push((
            "pitch NaN angle",
            Box::new(move |m| m.pitch(f32::NAN, space)),
            Refusal::NonFinite,
        ));
        cases.push((
            "roll NaN angle",
            Box::new(move |m| m.roll(f32::NAN, space)),
            Refusal::NonFinite,
        ));
        cases.push((
            "set_direction NaN",
            Box::new(move |m| m.set_direction(nan, space)),
            Refusal::NonFinite,
        ));
        cases.push((
            "set_direction_with zero local_dir",
            Box::new(move |m| m.set_direction_with(Vec3::X, space, Vec3::ZERO)),
            Refusal::ZeroLength,
        ));
        cases.push((
            "set_direction_with NaN local_dir",
            Box::new(move |m| m.set_direction_with(Vec3::X, space, nan)),
            Refusal::NonFinite,
        ));
        cases.push((
            "look_at NaN",
            Box::new(move |m| m.look_at(nan, space)),
            Refusal::NonFinite,
        ));
        cases.push((
            "look_at_with zero local_dir",
            Box::new(move |m| m.look_at_with(Vec3::X, space, Vec3::ZERO)),
            Refusal::ZeroLength,
        ));
    }
    cases.push((
        "scale NaN",
        Box::new(move |m| m.scale(nan)),
        Refusal::NonFinite,
    ));
    cases.push((
        "set_world_position NaN",
        Box::new(move |m| m.set_world_position(nan)),
        Refusal::NonFinite,
    ));
    cases.push((
        "set_world_rotation NaN",
        Box::new(move |m| m.set_world_rotation(nan_q)),
        Refusal::NonFinite,
    ));
    cases.push((
        "set_world_rotation zero",
        Box::new(move |m| m.set_world_rotation(zero_q)),
        Refusal::ZeroLength,
    ));
    cases.push((
        "set_local NaN translation",
        Box::new(move |m| m.set_local(LocalTransform::from_translation(nan))),
        Refusal::NonFinite,
    ));
    cases.push((
        "set_local zero rotation",
        Box::new(move |m| m.set_local(LocalTransform::from_rotation(zero_q))),
        Refusal::ZeroLength,
    ));
    cases.push((
        "set_local infinite scale",
        Box::new(move |m| m.set_local(LocalTransform::from_scale(inf))),
        Refusal::NonFinite,
    ));
    cases.push((
        "set_position NaN",
        Box::new(move |m| m.set_position(nan)),
        Refusal::NonFinite,
    ));
    cases.push((
        "set_rotation zero",
        Box::new(move |m| m.set_rotation(zero_q)),
        Refusal::ZeroLength,
    ));
    cases.push((
        "set_rotation NaN",
        Box::new(move |m| m.set_rotation(nan_q)),
        Refusal::NonFinite,
    ));
    cases.push((
        "set_scale NaN",
        Box::new(move |m| m.set_scale(nan)),
        Refusal::NonFinite,
    ));
    cases.push((
        "set_fixed_yaw_axis zero",
        Box::new(move |m| m.set_fixed_yaw_axis(Some(Vec3::ZERO))),
        Refusal::ZeroLength,
    ));
    cases.push((
        "set_fixed_yaw_axis NaN",
        Box::new(move |m| m.set_fixed_yaw_axis(Some(nan))),
        Refusal::NonFinite,
    ));

    for (what, edit, kind) in cases {
        let before = snapshot(&world);
        let err = edit(&mut world.node_mut(n).unwrap()).unwrap_err();
        match (kind, &err) {
            (Refusal::NonFinite, NodeError::NonFinite { node, .. })
            | (Refusal::ZeroLength, NodeError::ZeroLength { node, .. }) => {
                assert_eq!(*node, n, "{what}");
            }
            _ => panic!("{what}: unexpected error {err:?}"),
        }
        assert!(err.to_string().contains(&format!("{n:?}")), "{what}: {err}");
        assert_eq!(snapshot(&world), before, "{what} changed the world");
    }
}

#[test]
fn world_space_edits_under_a_zero_scaled_parent_are_refused_and_change_nothing() {
    let mut world = World::new();
    let z = world.spawn_node(LocalTransform::from_scale(Vec3::new(1.0, 0.0, 1.0)));
    let m = world
        .spawn_child(z, LocalTransform::from_translation(Vec3::X))
        .unwrap();
    let leaf = world.spawn_child(m, LocalTransform::IDENTITY).unwrap();
    let before = snapshot(&world);

    for (node, parent) in [(m, z), (leaf, m)] {
        let expected = NodeError::SingularScale { node, parent };
        let mut handle = world.node_mut(node).unwrap();
        assert_eq!(
            handle.translate(Vec3::new(1.0, 1.0, 1.0), TransformSpace::World),
            Err(expected.clone())
        );
        assert_eq!(
            handle.set_world_position(Vec3::new(1.0, 2.0, 3.0)),
            Err(expected)
        );
        assert_eq!(snapshot(&world), before);
    }
    // Parent- and local-space moves need no division.
    world
        .node_mut(m)
        .unwrap()
        .translate(Vec3::Y, TransformSpace::Parent)
        .unwrap();
    assert_eq!(
        stored_local(&world, m).translation,
        Vec3::new(1.0, 1.0, 0.0)
    );
}

#[test]
fn node_error_names_node_and_argument() {
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    let err = world
        .node_mut(n)
        .unwrap()
        .translate(Vec3::splat(f32::NAN), TransformSpace::Parent)
        .unwrap_err();
    let NodeError::NonFinite { node, argument } = err.clone() else {
        panic!("{err:?}");
    };
    assert_eq!(node, n);
    assert!(err.to_string().contains(argument), "{err}");
}

#[test]
fn translate_follows_the_formula_in_every_space() {
    for inherit in INHERITS {
        for space in SPACES {
            let Scene {
                mut world, p, n, ..
            } = scene(inherit);
            let local = stored_local(&world, n);
            let pw = reference(&world, p);
            let expected = match space {
                TransformSpace::Local => local.translation + local.rotation * d(),
                TransformSpace::Parent => local.translation + d(),
                TransformSpace::World => {
                    local.translation + (pw.rotation.inverse() * d()) / pw.scale
                }
            };
            world.node_mut(n).unwrap().translate(d(), space).unwrap();
            let after = stored_local(&world, n);
            let what = format!("translate {space:?} {inherit:?}");
            assert_vec3_near(after.translation, expected, TOLERANCE, &what);
            assert_eq!(after.rotation, local.rotation, "{what}");
            assert_eq!(after.scale, local.scale, "{what}");
        }
    }
}

#[test]
fn world_translate_moves_derived_position_exactly() {
    for inherit in INHERITS {
        let Scene { mut world, n, .. } = scene(inherit);
        let before = reference(&world, n);
        let mut node = world.node_mut(n).unwrap();
        node.translate(d(), TransformSpace::World).unwrap();
        let through_handle = node.world_transform();
        let after = reference(&world, n);
        let what = format!("{inherit:?}");
        assert_vec3_near(
            after.translation,
            before.translation + d(),
            TOLERANCE,
            &what,
        );
        assert_quat_near(after.rotation, before.rotation, TOLERANCE, &what);
        assert_vec3_near(after.scale, before.scale, TOLERANCE, &what);
        assert_transform_near(&through_handle, &after, TOLERANCE, &what);
    }
}

#[test]
fn translate_of_a_root_adds_d_in_parent_and_world_space() {
    let Scene { mut world, g, .. } = scene(Inherit::ALL);
    let local = stored_local(&world, g);
    let mut node = world.node_mut(g).unwrap();
    node.translate(d(), TransformSpace::World).unwrap();
    assert_vec3_near(
        node.local().translation,
        local.translation + d(),
        TOLERANCE,
        "world",
    );
    node.translate(d(), TransformSpace::Parent).unwrap();
    assert_vec3_near(
        node.local().translation,
        local.translation + 2.0 * d(),
        TOLERANCE,
        "parent",
    );
}

#[test]
fn rotate_follows_the_formula_in_every_space() {
    for inherit in INHERITS {
        for space in SPACES {
            let Scene { mut world, n, .. } = scene(inherit);
            let local = stored_local(&world, n);
            let dq = reference(&world, n).rotation;
            let q = local.rotation;
            let expected = match space {
                TransformSpace::Local => q * r(),
                TransformSpace::Parent => r() * q,
                TransformSpace::World => q * dq.inverse() * r() * dq,
            };
            world.node_mut(n).unwrap().rotate(r(), space).unwrap();
            let after = stored_local(&world, n);
            let what = format!("rotate {space:?} {inherit:?}");
            assert_quat_near(after.rotation, expected, TOLERANCE, &what);
            assert!(
                (after.rotation.length() - 1.0).abs() < 1e-5,
                "{what}: normalised"
            );
            assert_eq!(after.translation, local.translation, "{what}");
            assert_eq!(after.scale, local.scale, "{what}");
        }
    }
}

#[test]
fn world_rotate_makes_derived_orientation_r_times_dq() {
    for inherit in INHERITS {
        let Scene { mut world, n, .. } = scene(inherit);
        let before = reference(&world, n);
        world
            .node_mut(n)
            .unwrap()
            .rotate(r(), TransformSpace::World)
            .unwrap();
        let after = reference(&world, n);
        let what = format!("{inherit:?}");
        assert_quat_near(after.rotation, r() * before.rotation, TOLERANCE, &what);
        assert_vec3_near(after.translation, before.translation, TOLERANCE, &what);
    }
}

#[test]
fn rotate_normalises_a_non_unit_quaternion_argument() {
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    let q = stored_local(&world, n).rotation;
    world
        .node_mut(n)
        .unwrap()
        .rotate(r() * 3.0, TransformSpace::Local)
        .unwrap();
    assert_quat_near(
        stored_local(&world, n).rotation,
        q * r(),
        TOLERANCE,
        "q * r",
    );
}

#[test]
fn rotate_axis_yaw_pitch_roll_rotate_about_their_axes_in_every_space() {
    let axis = Vec3::new(2.0, -1.0, 0.5);
    let angle = 0.6;
    type Op = fn(&mut NodeMut<'_>, f32, TransformSpace) -> Result<(), NodeError>;
    let ops: [(&str, Vec3, Op); 4] = [
        ("rotate_axis", axis, |m, a, s| {
            m.rotate_axis(Vec3::new(2.0, -1.0, 0.5), a, s)
        }),
        ("yaw", Vec3::Y, |m, a, s| m.yaw(a, s)),
        ("pitch", Vec3::X, |m, a, s| m.pitch(a, s)),
        ("roll", Vec3::Z, |m, a, s| m.roll(a, s)),
    ];
    for (name, axis, op) in ops {
        for space in SPACES {
            let Scene { mut world, n, .. } = scene(Inherit::ALL);
            let q = stored_local(&world, n).rotation;
            let dq = reference(&world, n).rotation;
            let rq = Quat::from_axis_angle(axis.normalize(), angle);
            let expected = match space {
                TransformSpace::Local => q * rq,
                TransformSpace::Parent => rq * q,
                TransformSpace::World => q * dq.inverse() * rq * dq,
            };
            op(&mut world.node_mut(n).unwrap(), angle, space).unwrap();
            assert_quat_near(
                stored_local(&world, n).rotation,
                expected,
                TOLERANCE,
                &format!("{name} {space:?}"),
            );
        }
    }
}

#[test]
fn scale_multiplies_component_wise() {
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    let local = stored_local(&world, n);
    let v = Vec3::new(2.0, 0.5, -3.0);
    world.node_mut(n).unwrap().scale(v).unwrap();
    let after = stored_local(&world, n);
    assert_eq!(after.scale, local.scale * v);
    assert_eq!(after.translation, local.translation);
    assert_eq!(after.rotation, local.rotation);
}

#[test]
fn setters_replace_the_local_parts_and_normalise_rotation() {
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    let mut node = world.node_mut(n).unwrap();
    node.set_position(Vec3::new(1.0, 2.0, 3.0)).unwrap();
    node.set_rotation(Quat::from_xyzw(0.0, 0.0, 2.0, 2.0))
        .unwrap();
    node.set_scale(Vec3::new(4.0, 5.0, 6.0)).unwrap();
    let local = node.local();
    assert_eq!(local.translation, Vec3::new(1.0, 2.0, 3.0));
    assert_quat_near(
        local.rotation,
        Quat::from_rotation_z(deg(90.0)),
        TOLERANCE,
        "rotation",
    );
    assert_eq!(local.scale, Vec3::new(4.0, 5.0, 6.0));
    node.set_local(LocalTransform::new(
        Vec3::X,
        Quat::from_xyzw(0.0, 3.0, 0.0, 0.0),
        Vec3::ONE,
    ))
    .unwrap();
    let local = node.local();
    assert_quat_near(local.rotation, HALF_TURN_Y, TOLERANCE, "set_local rotation");
    assert_eq!(local.translation, Vec3::X);
}

#[test]
fn position_conversions_follow_the_formulas_and_invert_each_other() {
    for inherit in INHERITS {
        let Scene { world, n, .. } = scene(inherit);
        let dw = reference(&world, n);
        let node = world.node(n).unwrap();
        let l = Vec3::new(1.5, -0.5, 2.0);
        let w = Vec3::new(-4.0, 3.0, 0.25);
        let what = format!("{inherit:?}");
        let to_world = node.local_to_world_position(l);
        assert_vec3_near(
            to_world,
            dw.translation + dw.rotation * (dw.scale * l),
            TOLERANCE,
            &what,
        );
        let to_local = node.world_to_local_position(w);
        assert_vec3_near(
            to_local,
            (dw.rotation.inverse() * (w - dw.translation)) / dw.scale,
            TOLERANCE,
            &what,
        );
        assert_vec3_near(node.world_to_local_position(to_world), l, TOLERANCE, &what);
        assert_vec3_near(node.local_to_world_position(to_local), w, TOLERANCE, &what);
    }
}

#[test]
fn direction_conversions_follow_the_formulas_with_and_without_scale() {
    for inherit in INHERITS {
        let Scene { world, n, .. } = scene(inherit);
        let dw = reference(&world, n);
        let node = world.node(n).unwrap();
        let v = Vec3::new(0.3, -2.0, 1.0);
        let what = format!("{inherit:?}");
        assert_vec3_near(
            node.local_to_world_direction(v, false),
            dw.rotation * v,
            TOLERANCE,
            &what,
        );
        assert_vec3_near(
            node.local_to_world_direction(v, true),
            dw.rotation * (dw.scale * v),
            TOLERANCE,
            &what,
        );
        assert_vec3_near(
            node.world_to_local_direction(v, false),
            dw.rotation.inverse() * v,
            TOLERANCE,
            &what,
        );
        assert_vec3_near(
            node.world_to_local_direction(v, true),
            (dw.rotation.inverse() * v) / dw.scale,
            TOLERANCE,
            &what,
        );
        for use_scale in [false, true] {
            let there = node.local_to_world_direction(v, use_scale);
            assert_vec3_near(
                node.world_to_local_direction(there, use_scale),
                v,
                TOLERANCE,
                &what,
            );
        }
        // Directions ignore the position.
        assert_vec3_near(
            node.local_to_world_direction(Vec3::ZERO, true),
            Vec3::ZERO,
            TOLERANCE,
            &what,
        );
    }
}

#[test]
fn orientation_conversions_follow_the_formulas_and_invert_each_other() {
    for inherit in INHERITS {
        let Scene { world, n, .. } = scene(inherit);
        let dq = reference(&world, n).rotation;
        let node = world.node(n).unwrap();
        let what = format!("{inherit:?}");
        assert_quat_near(
            node.local_to_world_orientation(r()),
            dq * r(),
            TOLERANCE,
            &what,
        );
        assert_quat_near(
            node.world_to_local_orientation(r()),
            dq.inverse() * r(),
            TOLERANCE,
            &what,
        );
        let there = node.local_to_world_orientation(r());
        assert_quat_near(
            node.world_to_local_orientation(there),
            r(),
            TOLERANCE,
            &what,
        );
    }
}

#[test]
fn world_matrix_is_translation_rotation_scale_of_the_derived_values() {
    let Scene { world, n, .. } = scene(Inherit::ALL);
    let dw = reference(&world, n);
    let m = world.node(n).unwrap().world_matrix();
    let l = Vec3::new(1.0, 2.0, -1.0);
    assert_vec3_near(
        m.transform_point3(l),
        dw.translation + dw.rotation * (dw.scale * l),
        TOLERANCE,
        "matrix * point",
    );
}

#[test]
fn set_world_position_puts_the_derived_position_there() {
    let target = Vec3::new(-2.0, 5.0, 1.0);
    for inherit in INHERITS {
        let Scene {
            mut world, p, n, ..
        } = scene(inherit);
        let pw = reference(&world, p);
        world
            .node_mut(n)
            .unwrap()
            .set_world_position(target)
            .unwrap();
        let what = format!("{inherit:?}");
        assert_vec3_near(reference(&world, n).translation, target, TOLERANCE, &what);
        assert_vec3_near(
            stored_local(&world, n).translation,
            (pw.rotation.inverse() * (target - pw.translation)) / pw.scale,
            TOLERANCE,
            &what,
        );
    }
}

#[test]
fn set_world_position_on_a_root_sets_the_local_position() {
    // Differs from OGRE, which ignores the call on a root.
    let Scene { mut world, g, .. } = scene(Inherit::ALL);
    let target = Vec3::new(-2.0, 5.0, 1.0);
    world
        .node_mut(g)
        .unwrap()
        .set_world_position(target)
        .unwrap();
    assert_eq!(stored_local(&world, g).translation, target);
}

#[test]
fn set_world_rotation_sets_parent_inverse_times_r() {
    for inherit in INHERITS {
        let Scene {
            mut world, p, n, ..
        } = scene(inherit);
        let pq = reference(&world, p).rotation;
        world.node_mut(n).unwrap().set_world_rotation(r()).unwrap();
        let what = format!("{inherit:?}");
        assert_quat_near(
            stored_local(&world, n).rotation,
            pq.inverse() * r(),
            TOLERANCE,
            &what,
        );
        if inherit.orientation {
            assert_quat_near(reference(&world, n).rotation, r(), TOLERANCE, &what);
        }
    }
}

#[test]
fn set_world_rotation_on_a_root_sets_the_local_orientation() {
    let Scene { mut world, g, .. } = scene(Inherit::ALL);
    world
        .node_mut(g)
        .unwrap()
        .set_world_rotation(r() * 2.0)
        .unwrap();
    assert_quat_near(stored_local(&world, g).rotation, r(), TOLERANCE, "root");
}

/// The parent-space target of `set_direction(v, space)` on `n`.
fn parent_space_target(
    world: &World,
    p: Entity,
    n: Entity,
    v: Vec3,
    space: TransformSpace,
) -> Vec3 {
    let t = v.normalize();
    let inherit = world.node(n).unwrap().inherit();
    match space {
        TransformSpace::Local => stored_local(world, n).rotation * t,
        TransformSpace::Parent => t,
        TransformSpace::World if inherit.orientation => reference(world, p).rotation.inverse() * t,
        TransformSpace::World => t,
    }
}

#[test]
fn set_direction_turns_by_the_shortest_arc_in_every_space() {
    let v = Vec3::new(1.0, 2.0, -0.5);
    for inherit in INHERITS {
        for space in SPACES {
            let Scene {
                mut world, p, n, ..
            } = scene(inherit);
            let q = stored_local(&world, n).rotation;
            let t = parent_space_target(&world, p, n, v, space);
            let current = q * Vec3::NEG_Z;
            let expected = Quat::from_rotation_arc(current, t) * q;
            world.node_mut(n).unwrap().set_direction(v, space).unwrap();
            let after = stored_local(&world, n).rotation;
            let what = format!("{space:?} {inherit:?}");
            assert_quat_near(after, expected, TOLERANCE, &what);
            assert_vec3_near(after * Vec3::NEG_Z, t, TOLERANCE, &what);
        }
    }
}

#[test]
fn set_direction_in_world_space_points_the_derived_forward_axis_along_v() {
    let v = Vec3::new(-3.0, 1.0, 2.0);
    for inherit in INHERITS {
        let Scene { mut world, n, .. } = scene(inherit);
        world
            .node_mut(n)
            .unwrap()
            .set_direction(v, TransformSpace::World)
            .unwrap();
        let dq = reference(&world, n).rotation;
        assert_vec3_near(
            dq * Vec3::NEG_Z,
            v.normalize(),
            TOLERANCE,
            &format!("{inherit:?}"),
        );
    }
}

#[test]
fn set_direction_opposite_the_current_one_turns_half_about_local_y() {
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    let q = stored_local(&world, n).rotation;
    let back = q * Vec3::Z;
    world
        .node_mut(n)
        .unwrap()
        .set_direction(back * 4.0, TransformSpace::Parent)
        .unwrap();
    let after = stored_local(&world, n).rotation;
    assert_quat_near(after, q * HALF_TURN_Y, TOLERANCE, "half turn");
    // The node's up axis is kept.
    assert_vec3_near(after * Vec3::Y, q * Vec3::Y, TOLERANCE, "up kept");
}

#[test]
fn set_direction_with_a_zero_vector_does_nothing() {
    for space in SPACES {
        let Scene { mut world, n, .. } = scene(Inherit::ALL);
        let before = snapshot(&world);
        world
            .node_mut(n)
            .unwrap()
            .set_direction(Vec3::ZERO, space)
            .unwrap();
        let target = world.node(n).unwrap().world_position();
        world
            .node_mut(n)
            .unwrap()
            .look_at(target, TransformSpace::World)
            .unwrap();
        assert_eq!(snapshot(&world), before, "{space:?}");
    }
}

#[test]
fn set_direction_with_turns_the_given_local_axis() {
    let v = Vec3::new(0.5, -1.0, 2.0);
    let local_dir = Vec3::new(1.0, 1.0, 0.0);
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    let q = stored_local(&world, n).rotation;
    world
        .node_mut(n)
        .unwrap()
        .set_direction_with(v, TransformSpace::Parent, local_dir)
        .unwrap();
    let after = stored_local(&world, n).rotation;
    let expected = Quat::from_rotation_arc(q * local_dir.normalize(), v.normalize()) * q;
    assert_quat_near(after, expected, TOLERANCE, "arc");
    assert_vec3_near(
        after * local_dir.normalize(),
        v.normalize(),
        TOLERANCE,
        "axis",
    );
}

/// The fixed-yaw basis of docs/SEMANTICS.md §3: `X = normalise(y × t)`,
/// `Y = t × X`, `Z = t`.
fn yaw_basis(yaw: Vec3, t: Vec3) -> Quat {
    let x = yaw.cross(t).normalize();
    let y = t.cross(x);
    Quat::from_mat3(&Mat3::from_cols(x, y, t))
}

#[test]
fn set_direction_with_fixed_yaw_axis_keeps_y_in_the_yaw_plane() {
    let yaw = Vec3::new(0.0, 1.0, 0.2).normalize();
    let v = Vec3::new(1.0, 0.5, -2.0);
    for space in SPACES {
        let Scene {
            mut world, p, n, ..
        } = scene(Inherit::ALL);
        let t = parent_space_target(&world, p, n, v, space);
        let mut node = world.node_mut(n).unwrap();
        node.set_fixed_yaw_axis(Some(yaw * 3.0)).unwrap();
        assert_vec3_near(
            node.fixed_yaw_axis().unwrap(),
            yaw,
            TOLERANCE,
            "stored axis",
        );
        node.set_direction(v, space).unwrap();
        let after = node.local().rotation;
        let what = format!("{space:?}");
        assert_quat_near(after, yaw_basis(yaw, t) * HALF_TURN_Y, TOLERANCE, &what);
        assert_vec3_near(after * Vec3::NEG_Z, t, TOLERANCE, &what);
        let up = (yaw - yaw.dot(t) * t).normalize();
        assert_vec3_near(after * Vec3::Y, up, TOLERANCE, &what);
    }
}

#[test]
fn set_direction_with_fixed_yaw_axis_and_another_local_axis_uses_the_arc_to_z() {
    let yaw = Vec3::Y;
    let v = Vec3::new(1.0, 0.5, -2.0);
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    let mut node = world.node_mut(n).unwrap();
    node.set_fixed_yaw_axis(Some(yaw)).unwrap();
    node.set_direction_with(v, TransformSpace::Parent, Vec3::X)
        .unwrap();
    let t = v.normalize();
    let after = node.local().rotation;
    let expected = yaw_basis(yaw, t) * Quat::from_rotation_arc(Vec3::X, Vec3::Z);
    assert_quat_near(after, expected, TOLERANCE, "basis * arc");
    assert_vec3_near(after * Vec3::X, t, TOLERANCE, "local X on target");
}

#[test]
fn set_direction_parallel_to_the_fixed_yaw_axis_falls_back_to_the_shortest_arc() {
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    let q = stored_local(&world, n).rotation;
    let mut node = world.node_mut(n).unwrap();
    node.set_fixed_yaw_axis(Some(Vec3::Y)).unwrap();
    node.set_direction(Vec3::Y, TransformSpace::Parent).unwrap();
    let after = node.local().rotation;
    assert!(after.is_finite());
    assert_quat_near(
        after,
        Quat::from_rotation_arc(q * Vec3::NEG_Z, Vec3::Y) * q,
        TOLERANCE,
        "arc",
    );
}

#[test]
fn look_at_points_forward_at_the_target_in_every_space() {
    let target = Vec3::new(4.0, -3.0, 6.0);
    for inherit in INHERITS {
        for space in SPACES {
            let Scene {
                mut world, p, n, ..
            } = scene(inherit);
            let local = stored_local(&world, n);
            let origin = match space {
                TransformSpace::World => reference(&world, n).translation,
                TransformSpace::Parent => local.translation,
                TransformSpace::Local => Vec3::ZERO,
            };
            let t = parent_space_target(&world, p, n, target - origin, space);
            world.node_mut(n).unwrap().look_at(target, space).unwrap();
            let after = stored_local(&world, n).rotation;
            let what = format!("{space:?} {inherit:?}");
            assert_quat_near(
                after,
                Quat::from_rotation_arc(local.rotation * Vec3::NEG_Z, t) * local.rotation,
                TOLERANCE,
                &what,
            );
            if space == TransformSpace::World {
                let dw = reference(&world, n);
                assert_vec3_near(
                    dw.rotation * Vec3::NEG_Z,
                    (target - dw.translation).normalize(),
                    TOLERANCE,
                    &what,
                );
            }
        }
    }
}

#[test]
fn look_at_with_turns_the_given_local_axis_towards_the_target() {
    let target = Vec3::new(-1.0, 2.0, 3.0);
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    world
        .node_mut(n)
        .unwrap()
        .look_at_with(target, TransformSpace::World, Vec3::Y)
        .unwrap();
    let dw = reference(&world, n);
    assert_vec3_near(
        dw.rotation * Vec3::Y,
        (target - dw.translation).normalize(),
        TOLERANCE,
        "local +Y on target",
    );
}

#[test]
fn look_at_with_fixed_yaw_axis_keeps_the_node_upright() {
    let Scene { mut world, g, .. } = scene(Inherit::ALL);
    let target = Vec3::new(10.0, 4.0, -3.0);
    let mut node = world.node_mut(g).unwrap();
    node.set_fixed_yaw_axis(Some(Vec3::Y)).unwrap();
    node.look_at(target, TransformSpace::World).unwrap();
    let dw = reference(&world, g);
    let forward = (target - dw.translation).normalize();
    assert_vec3_near(dw.rotation * Vec3::NEG_Z, forward, TOLERANCE, "forward");
    // Local X stays horizontal: no roll.
    assert!((dw.rotation * Vec3::X).y.abs() < TOLERANCE);
    assert!((dw.rotation * Vec3::Y).y > 0.0);
}

/// `yaw(0.4, space)` with a fixed yaw axis on `n` of [`scene`], as OGRE
/// 1.12.10 (`SceneNode::setFixedYawAxis`, then `yaw`) printed the local
/// orientation `(x, y, z, w)`, per axis, inherit-orientation flag and space.
const OGRE_FIXED_AXIS_YAW: [([f32; 3], bool, TransformSpace, [f32; 4]); 12] = {
    use TransformSpace::{Local, Parent, World};
    [
        (
            [0.0, 1.0, 0.0],
            true,
            Local,
            [0.07342733, -0.19285792, -0.3622284, 0.90895814],
        ),
        (
            [0.0, 1.0, 0.0],
            true,
            Parent,
            [-0.07342733, -0.19285792, -0.3622284, 0.90895814],
        ),
        (
            [0.0, 1.0, 0.0],
            true,
            World,
            [-0.028974444, -0.18831587, -0.44478697, 0.87513554],
        ),
        (
            [0.0, 1.0, 0.0],
            false,
            Local,
            [0.07342733, -0.19285792, -0.3622284, 0.90895814],
        ),
        (
            [0.0, 1.0, 0.0],
            false,
            Parent,
            [-0.07342733, -0.19285792, -0.3622284, 0.90895814],
        ),
        (
            [0.0, 1.0, 0.0],
            false,
            World,
            [-0.07342733, -0.19285792, -0.3622284, 0.90895814],
        ),
        (
            [1.0, 1.0, 0.0],
            true,
            Local,
            [0.17168397, -0.29438633, -0.31030744, 0.88745177],
        ),
        (
            [1.0, 1.0, 0.0],
            true,
            Parent,
            [0.06784205, -0.19054441, -0.41414934, 0.88745177],
        ),
        (
            [1.0, 1.0, 0.0],
            true,
            World,
            [-0.036834188, -0.20181851, -0.3039678, 0.93033123],
        ),
        (
            [1.0, 1.0, 0.0],
            false,
            Local,
            [0.17168397, -0.29438633, -0.31030744, 0.88745177],
        ),
        (
            [1.0, 1.0, 0.0],
            false,
            Parent,
            [0.06784205, -0.19054441, -0.41414934, 0.88745177],
        ),
        (
            [1.0, 1.0, 0.0],
            false,
            World,
            [0.06784205, -0.19054441, -0.41414934, 0.88745177],
        ),
    ]
};

#[test]
fn yaw_with_fixed_yaw_axis_turns_about_that_axis_in_the_given_space() {
    for (axis, inherit_orientation, space, expected) in OGRE_FIXED_AXIS_YAW {
        let inherit = Inherit {
            orientation: inherit_orientation,
            scale: true,
        };
        let Scene { mut world, n, .. } = scene(inherit);
        let mut node = world.node_mut(n).unwrap();
        node.set_fixed_yaw_axis(Some(Vec3::from_array(axis)))
            .unwrap();
        node.yaw(0.4, space).unwrap();
        assert_quat_near(
            node.local().rotation,
            Quat::from_array(expected),
            1e-6,
            &format!("axis {axis:?}, inherit orientation {inherit_orientation}, {space:?}"),
        );
    }
}

#[test]
fn yaw_with_fixed_yaw_axis_in_local_space_matches_ogre_on_a_rolled_root() {
    // The issue's repro; OGRE 1.12.10 gives Rz(0.3) * Ry(0.5).
    let mut world = World::new();
    let n = world.spawn_node(LocalTransform::from_rotation(Quat::from_rotation_z(0.3)));
    let mut node = world.node_mut(n).unwrap();
    node.set_fixed_yaw_axis(Some(Vec3::Y)).unwrap();
    node.yaw(0.5, TransformSpace::Local).unwrap();
    let ogre = Quat::from_xyzw(-0.036971588, 0.24462588, 0.14479247, 0.9580326);
    assert_quat_near(node.local().rotation, ogre, 1e-6, "local yaw");
}

#[test]
fn clearing_the_fixed_yaw_axis_restores_plain_yaw() {
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    let q = stored_local(&world, n).rotation;
    let mut node = world.node_mut(n).unwrap();
    node.set_fixed_yaw_axis(Some(Vec3::Z)).unwrap();
    node.set_fixed_yaw_axis(None).unwrap();
    assert_eq!(node.fixed_yaw_axis(), None);
    node.yaw(0.4, TransformSpace::Local).unwrap();
    assert_quat_near(
        node.local().rotation,
        q * Quat::from_rotation_y(0.4),
        TOLERANCE,
        "local yaw",
    );
}

#[test]
fn reset_to_initial_state_restores_what_set_initial_state_recorded() {
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    let recorded = stored_local(&world, n);
    let mut node = world.node_mut(n).unwrap();
    assert_eq!(node.initial_state(), LocalTransform::IDENTITY);
    node.set_initial_state();
    assert_eq!(node.initial_state(), recorded);
    node.translate(d(), TransformSpace::Local).unwrap();
    node.rotate(r(), TransformSpace::World).unwrap();
    node.scale(Vec3::splat(2.0)).unwrap();
    assert_ne!(node.local(), recorded);
    node.reset_to_initial_state();
    assert_eq!(node.local(), recorded);
}

#[test]
fn reset_without_recorded_state_restores_the_identity() {
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    world.node_mut(n).unwrap().reset_to_initial_state();
    assert_eq!(stored_local(&world, n), LocalTransform::IDENTITY);
}

#[test]
fn inherit_flags_switch_off_parent_orientation_and_scale() {
    let Scene {
        mut world, p, n, ..
    } = scene(Inherit::ALL);
    let pw = reference(&world, p);
    let local = stored_local(&world, n);
    let position = reference(&world, n).translation;

    let mut node = world.node_mut(n).unwrap();
    node.set_inherit_orientation(false);
    assert_eq!(
        node.inherit(),
        Inherit {
            orientation: false,
            scale: true
        }
    );
    assert_quat_near(node.world_rotation(), local.rotation, TOLERANCE, "own q");
    assert_vec3_near(
        node.world_scale(),
        pw.scale * local.scale,
        TOLERANCE,
        "Ps ∘ s",
    );
    // The position is always transformed by the parent's full transform.
    assert_vec3_near(node.world_position(), position, TOLERANCE, "position");

    node.set_inherit_scale(false);
    assert_eq!(node.inherit(), Inherit::NONE);
    assert_vec3_near(node.world_scale(), local.scale, TOLERANCE, "own s");
    assert_vec3_near(node.world_position(), position, TOLERANCE, "position");

    node.set_inherit_orientation(true);
    assert_quat_near(
        node.world_rotation(),
        pw.rotation * local.rotation,
        TOLERANCE,
        "Pq * q",
    );
    assert_vec3_near(node.world_scale(), local.scale, TOLERANCE, "own s");
}

#[test]
fn derived_values_are_current_right_after_an_ancestor_edit() {
    let Scene { mut world, g, p, n } = scene(Inherit::ALL);
    // No propagation pass anywhere in this test.
    world
        .node_mut(g)
        .unwrap()
        .rotate(r(), TransformSpace::World)
        .unwrap();
    world
        .node_mut(p)
        .unwrap()
        .translate(d(), TransformSpace::Local)
        .unwrap();
    assert_transform_near(
        &world.node(n).unwrap().world_transform(),
        &reference(&world, n),
        TOLERANCE,
        "after node ops on ancestors",
    );

    world.get::<&mut LocalTransform>(g).unwrap().scale = Vec3::new(0.5, 4.0, 2.0);
    for local in world.query_mut::<&mut LocalTransform>() {
        local.translation.y += 1.0;
    }
    let handle = world.node_mut(n).unwrap();
    let through_handle = handle.world_transform();
    assert_transform_near(
        &through_handle,
        &reference(&world, n),
        TOLERANCE,
        "after plain writes to ancestors",
    );
}

#[test]
fn derived_values_through_the_handle_follow_its_own_edits() {
    let Scene { mut world, n, .. } = scene(Inherit::ALL);
    let mut node = world.node_mut(n).unwrap();
    node.translate(d(), TransformSpace::World).unwrap();
    node.rotate(r(), TransformSpace::Parent).unwrap();
    node.scale(Vec3::new(1.0, 2.0, 3.0)).unwrap();
    let through_handle = node.world_transform();
    assert_transform_near(&through_handle, &reference(&world, n), TOLERANCE, "handle");
}
