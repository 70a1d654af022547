//! Saving a world with hecs's own serializers (the `serde` feature;
//! docs/GUIDE.md, "Saving a world with serde"): an animated crowd with
//! boxed objects, a tracker, a spline and a cubic clip is played, written
//! with `serialize::row` or `serialize::column` and its clip library with
//! serde, restored into a new `World` and a new `Scene`; the restored world
//! has the same world transforms bit for bit, and keeps them frame after
//! frame while both play on. Bad saved values are refused with an error
//! naming them.

use glam::{Quat, Vec3};
use hecs::World;
use hecs::serialize::{column, row};
use hecs_scene::animation::{
    AnimatedBy, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, RawChannel,
    RotationMode, bind_clip,
};
use hecs_scene::fixtures::{FlatHierarchy, humanoid_parents, setup_animated, setup_crowd};
use hecs_scene::persist::SceneContext;
use hecs_scene::{
    AutoTrack, Inherit, LocalTransform, Name, Scene, SceneGraphExt, propagate_transforms,
};
use hecs_scene_tests::world_transform_bits;

const DT: f32 = 1.0 / 60.0;

/// A played scene: 3 rigs playing the `animated` clip, a box on every
/// joint, a node with its own spline and cubic clip, a named tracker that
/// inherits no scale, and a fixed yaw axis.
fn played() -> (World, Scene) {
    let mut world = World::new();
    let mut scene = Scene::new();
    let mut plan = FlatHierarchy::from_parents(humanoid_parents(3));
    let joints = plan.spawn(&mut world);
    setup_animated(&mut world, &mut scene.clips, &joints).expect("binds");
    setup_crowd(&mut world, &joints, &mut plan);

    let curve = world.spawn_node(LocalTransform::from_translation(Vec3::new(3.0, 0.0, 0.0)));
    let cubic = RawChannel::cubic([
        (0.0, Vec3::ZERO, Vec3::ZERO, Vec3::X),
        (0.7, Vec3::Y, Vec3::new(1.0, 2.0, 0.5), Vec3::Z),
        (1.3, Vec3::X, Vec3::new(-1.0, 0.0, 2.0), Vec3::ZERO),
    ]);
    let clip = Clip::builder("curve", 1.3)
        .translation_channel("curve", cubic)
        .rotation(
            "curve",
            Interpolation::Spline,
            RotationMode::Slerp,
            (0..5).map(|k| (0.3 * k as f32, Quat::from_rotation_y(0.7 * k as f32 + 0.1))),
        )
        .marker("half", 0.65)
        .build()
        .expect("a valid clip");
    let clip = scene.clips.add(clip);
    let player = world.spawn(());
    bind_clip(
        &mut world,
        player,
        &scene.clips,
        clip,
        &Binding::Entities(vec![curve]),
        ApplyMode::Absolute,
    )
    .expect("binds");

    let tracker = world
        .spawn_child(joints[0], LocalTransform::from_translation(Vec3::Y))
        .expect("a live parent");
    world.insert_one(tracker, Name("eye".into())).expect("live");
    let mut node = world.node_mut(tracker).expect("a node");
    node.set_inherit(Inherit {
        orientation: true,
        scale: false,
    });
    node.set_fixed_yaw_axis(Some(Vec3::Y)).expect("a unit axis");
    node.set_auto_tracking(Some(curve), Vec3::NEG_Z, Vec3::new(0.0, 0.5, 0.0))
        .expect("a live target");
    node.set_initial_state();

    for _ in 0..17 {
        scene.update(&mut world, DT);
    }
    (world, scene)
}

/// Everything a frame shows: world transforms, node boxes, claims.
fn shown(world: &World, scene: &Scene) -> (Vec<(hecs::Entity, [u32; 10])>, Vec<String>) {
    let mut rest: Vec<String> = world
        .query::<(hecs::Entity, &AnimatedBy)>()
        .iter()
        .map(|(n, by)| format!("{n:?} by {:?}", by.get()))
        .collect();
    for (e, _) in world_transform_bits(world) {
        if let Some(b) = scene.bounds().node_bounds(e) {
            let bits = [b.min().to_array(), b.max().to_array()].map(|v| v.map(f32::to_bits));
            rest.push(format!("{e:?} box {bits:?}"));
        }
    }
    rest.sort();
    (world_transform_bits(world), rest)
}

/// Asserts `got == want`, naming the first entry that differs.
fn assert_same<T: PartialEq + std::fmt::Debug>(got: &[T], want: &[T], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: entry count");
    if let Some((g, w)) = got.iter().zip(want).find(|(g, w)| g != w) {
        panic!("{what}: restored {g:?}, original {w:?}");
    }
}

fn save_row(world: &World) -> Vec<u8> {
    let mut out = Vec::new();
    let mut s = serde_json::Serializer::new(&mut out);
    row::serialize(world, &mut SceneContext::default(), &mut s).expect("serializes");
    out
}

fn load_row(json: &[u8]) -> Result<World, serde_json::Error> {
    let mut d = serde_json::Deserializer::from_slice(json);
    row::deserialize(&mut SceneContext::default(), &mut d)
}

fn save_column(world: &World) -> Vec<u8> {
    let mut out = Vec::new();
    let mut s = serde_json::Serializer::new(&mut out);
    column::serialize(world, &mut SceneContext::default(), &mut s).expect("serializes");
    out
}

fn load_column(json: &[u8]) -> Result<World, serde_json::Error> {
    let mut d = serde_json::Deserializer::from_slice(json);
    column::deserialize(&mut SceneContext::default(), &mut d)
}

/// Restores `world` and the clips of `scene` through `save` / `load`, then
/// checks the restored world against the original, now and while both
/// play on.
fn round_trip(save: fn(&World) -> Vec<u8>, load: fn(&[u8]) -> Result<World, serde_json::Error>) {
    let (mut world, mut scene) = played();
    let saved = save(&world);
    let clips = serde_json::to_string(&scene.clips).expect("serializes");

    let mut restored = load(&saved).expect("deserializes");
    let mut again = Scene::new();
    again.clips = serde_json::from_str::<ClipLibrary>(&clips).expect("deserializes");
    assert_eq!(again.clips.len(), scene.clips.len(), "every clip restored");

    // Propagation alone derives the same bits from the restored locals.
    propagate_transforms(&mut restored, &mut hecs_scene::TransformCache::new());
    let original = world_transform_bits(&world);
    assert_same(&world_transform_bits(&restored), &original, "propagated");
    // A frame of no time samples the restored players where they were.
    again.update(&mut restored, 0.0);
    assert_same(&shown(&restored, &again).0, &original, "sampled at dt 0");
    scene.update(&mut world, 0.0);
    for frame in 0..40 {
        let dt = if frame % 7 == 3 { 0.25 } else { DT };
        scene.update(&mut world, dt);
        again.update(&mut restored, dt);
        let (got, want) = (shown(&restored, &again), shown(&world, &scene));
        assert_same(&got.0, &want.0, &format!("frame {frame}"));
        assert_same(&got.1, &want.1, &format!("frame {frame}"));
    }
    assert!(hecs_scene::validate(&restored).is_empty());
    let players = restored.query::<&AnimationPlayer>().iter().count();
    assert_eq!(players, 4, "every player restored");
}

#[test]
fn a_world_saved_with_rows_plays_on_bit_for_bit() {
    round_trip(save_row, load_row);
}

#[test]
fn a_world_saved_with_columns_plays_on_bit_for_bit() {
    round_trip(save_column, load_column);
}

#[test]
fn saved_values_a_component_refuses_are_errors_naming_them() {
    let mut world = World::new();
    let root = world.spawn_node(LocalTransform::IDENTITY);
    let object = world.spawn(());
    world.attach_object(root, object).expect("attaches");
    let text = String::from_utf8(save_row(&world)).expect("json");
    assert!(load_row(text.as_bytes()).is_ok(), "the original loads");

    // A box whose min is above its max.
    let boxed = text.replacen(
        "\"AttachedTo\"",
        "\"LocalBounds\":{\"min\":[1.0,0.0,0.0],\"max\":[0.0,1.0,1.0]},\"AttachedTo\"",
        1,
    );
    assert_ne!(boxed, text, "the edit applies");
    let Err(e) = load_row(boxed.as_bytes()) else {
        panic!("a box with min > max loaded")
    };
    assert!(e.to_string().contains("min"), "{e}");

    // A clip whose keys are out of order.
    let clip = Clip::builder("walk", 1.0)
        .translation(
            "hips",
            Interpolation::Linear,
            [(0.0, Vec3::ZERO), (1.0, Vec3::X)],
        )
        .build()
        .expect("valid");
    let mut library = ClipLibrary::new();
    library.add(clip);
    let text = serde_json::to_string(&library).expect("serializes");
    let swapped = text.replacen("[0.0,1.0]", "[1.0,0.0]", 1);
    assert_ne!(swapped, text, "the edit applies");
    let e = serde_json::from_str::<ClipLibrary>(&swapped).expect_err("unsorted keys");
    assert!(e.to_string().contains("walk"), "{e}");

    // An auto-tracking with a zero direction.
    let eye = world.spawn_node(LocalTransform::IDENTITY);
    let mut node = world.node_mut(eye).expect("a node");
    node.set_auto_tracking(Some(root), Vec3::NEG_Z, Vec3::ZERO)
        .expect("a live target");
    let track = *world.get::<&AutoTrack>(eye).expect("tracking");
    let text = serde_json::to_string(&track).expect("serializes");
    assert_eq!(serde_json::from_str::<AutoTrack>(&text).ok(), Some(track));
    let zero = text.replacen("[0.0,0.0,-1.0]", "[0.0,0.0,0.0]", 1);
    assert_ne!(zero, text, "the edit applies");
    let e = serde_json::from_str::<AutoTrack>(&zero).expect_err("zero direction");
    assert!(e.to_string().contains("local_direction"), "{e}");
}

#[test]
fn a_saved_player_outside_its_clip_is_refused_and_its_ids_stay_unique() {
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    let node = world.spawn_node(LocalTransform::IDENTITY);
    let clip = Clip::builder("walk", 1.0)
        .translation(
            "hips",
            Interpolation::Linear,
            [(0.0, Vec3::ZERO), (1.0, Vec3::X)],
        )
        .build()
        .expect("valid");
    let clip = library.add(clip);
    let player = world.spawn(());
    let binding = Binding::Entities(vec![node]);
    bind_clip(
        &mut world,
        player,
        &library,
        clip,
        &binding,
        ApplyMode::Absolute,
    )
    .expect("binds");
    let p = world.get::<&AnimationPlayer>(player).expect("a player");
    let text = serde_json::to_string(&*p).expect("serializes");
    assert!(serde_json::from_str::<AnimationPlayer>(&text).is_ok());
    let late = text.replacen("\"time\":0.0", "\"time\":7.5", 1);
    assert_ne!(late, text, "the edit applies");
    let e = serde_json::from_str::<AnimationPlayer>(&late).expect_err("outside");
    assert!(e.to_string().contains("7.5"), "{e}");
    drop(p);

    // A counter edited back to 0 does not hand out the saved state's id.
    let reset = text.replacen("\"next_id\":1", "\"next_id\":0", 1);
    assert_ne!(reset, text, "the edit applies");
    let restored: AnimationPlayer = serde_json::from_str(&reset).expect("loads");
    let first = restored.states()[0].id();
    let other = world.spawn_node(LocalTransform::IDENTITY);
    let again = world.spawn((restored,));
    let binding = Binding::Entities(vec![other]);
    let second = bind_clip(
        &mut world,
        again,
        &library,
        clip,
        &binding,
        ApplyMode::Absolute,
    )
    .expect("binds");
    assert_ne!(second, first, "a fresh state id");

    // A state id that leaves no id to give is refused, naming the counter.
    let full = text.replacen("\"id\":0", &format!("\"id\":{}", u32::MAX), 1);
    assert_ne!(full, text, "the edit applies");
    let e = serde_json::from_str::<AnimationPlayer>(&full).expect_err("exhausted");
    assert!(e.to_string().contains("counters exhausted"), "{e}");
}
