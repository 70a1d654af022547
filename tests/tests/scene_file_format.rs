//! Behaviour tests of the scene-file fields and forms added to
//! `hecs_scene::file`: a node's `initial` state and `fixed_yaw_axis`; an
//! animation's `after_last_key`, `markers` and the `cubic` interpolation;
//! tracks in the keyframes form and in the channels form (per-channel
//! times, interpolations and cubic tangents) and the per-track
//! `rotation_interpolation`.
//!
//! First one test that lists every new error with its exact problem and
//! place and checks that a refused file changed neither the `World` nor the
//! `ClipLibrary`; then what each field loads to, with a worked example of
//! each feature driven through playback.

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::animation::{
    AfterLastKey, AnimationEvent, AnimationPlayer, ApplyMode, ChannelKind, Clip, ClipError,
    ClipErrorKind, ClipLibrary, Interpolation, LoopMode, MarkerHit, RotationMode, SampleScratch,
    advance_players, sample_animations,
};
use hecs_scene::file::{LoadedFile, Place, Problem, SceneFileError, load_scene};
use hecs_scene::{
    FixedYawAxis, InitialTransform, LocalTransform, Name, SceneGraphExt, TransformCache,
    TransformSpace, WorldTransform, parent_of, propagate_transforms,
};
use hecs_scene_tests::{EntityState, assert_quat_near, assert_vec3_near, snapshot};

// ---------------------------------------------------------------------------
// Fixtures
// ---------------------------------------------------------------------------

/// A world that already holds a node and a library that already holds a
/// clip, so that "unchanged" means something.
fn target() -> (World, ClipLibrary) {
    let mut world = World::new();
    let existing = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    world.insert_one(existing, Name::from("hips")).unwrap();
    let mut library = ClipLibrary::new();
    library.add(
        Clip::builder("existing", 1.0)
            .translation("hips", Interpolation::Linear, [(0.0, Vec3::ZERO)])
            .build()
            .unwrap(),
    );
    (world, library)
}

/// Loads `json`, which must be refused, checks that nothing changed, and
/// returns the error.
#[track_caller]
fn reject(json: &str) -> SceneFileError {
    let (mut world, mut library) = target();
    let before: (Vec<EntityState>, usize) = (snapshot(&world), library.len());
    let Err(err) = load_scene(json, "bad.json", &mut world, &mut library) else {
        panic!("accepted an invalid file:\n{json}");
    };
    let after = (snapshot(&world), library.len());
    assert_eq!(after, before, "a refused file changed something:\n{json}");
    assert_eq!(err.file(), "bad.json");
    err
}

fn load_ok(json: &str) -> (World, ClipLibrary, LoadedFile) {
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    let scene = load_scene(json, "ok.json", &mut world, &mut library)
        .unwrap_or_else(|e| panic!("refused a valid file: {e}\n{json}"));
    (world, library, scene)
}

/// A file with the root `hips` and its child `arm` and one animation `walk`
/// of length 2 whose body (after `"length": 2.0,`) is `rest`.
fn with_animation(rest: &str) -> String {
    format!(
        r#"{{
  "nodes": [ {{ "name": "hips" }}, {{ "name": "arm", "parent": "hips" }} ],
  "animations": [ {{ "name": "walk", "length": 2.0, {rest} }} ]
}}"#
    )
}

/// A file whose animation has one track on `hips` with the fields `track`
/// (after `"node": "hips",`).
fn with_track(track: &str) -> String {
    with_animation(&format!(r#""tracks": [ {{ "node": "hips", {track} }} ]"#))
}

/// The place of animation `walk`, track 0 (`hips`).
fn walk_track() -> Place {
    let mut place = walk();
    place.track = Some((0, Some("hips".into())));
    place
}

/// The place of animation `walk`.
fn walk() -> Place {
    let mut place = Place::default();
    place.animation = Some((0, Some("walk".into())));
    place
}

/// The place `base` with `field` (and the parser's position, which the
/// structural checks do not have).
fn with_field(mut place: Place, field: &str, keyframe: Option<usize>) -> Place {
    place.field = Some(field.into());
    place.keyframe = keyframe;
    place
}

/// The `Problem::Clip` that `Clip::new` gives for a key problem in track 0
/// (`hips`) of `walk`.
fn clip_problem(channel: Option<ChannelKind>, key: Option<usize>, kind: ClipErrorKind) -> Problem {
    Problem::Clip(Box::new(ClipError {
        clip: "walk".into(),
        track: Some((0, "hips".into())),
        channel,
        key,
        kind,
    }))
}

/// Asserts a refused file's problem and its place, ignoring the parser's
/// line and column.
#[track_caller]
fn assert_refused(json: &str, problem: &Problem, place: &Place) {
    let e = reject(json);
    assert_eq!(e.problem(), problem, "{e}");
    let mut got = e.place().clone();
    got.line_column = None;
    assert_eq!(&got, place, "{e}");
}

fn clip<'a>(library: &'a ClipLibrary, scene: &LoadedFile, animation: usize) -> &'a Clip {
    library.get(scene.animations[animation].id).unwrap()
}

fn local(world: &World, e: Entity) -> LocalTransform {
    *world.get::<&LocalTransform>(e).unwrap()
}

/// Binds animation `animation` of `scene` to a new player.
fn play(world: &mut World, library: &ClipLibrary, scene: &LoadedFile, animation: usize) -> Entity {
    let player = world.spawn(());
    scene.play(world, library, player, animation).unwrap();
    player
}

/// Sets the (only) state of `player` to `time` in `loop_mode`, samples and
/// propagates.
fn pose_at(
    world: &mut World,
    library: &ClipLibrary,
    player: Entity,
    time: f32,
    loop_mode: LoopMode,
) {
    {
        let mut p = world.get::<&mut AnimationPlayer>(player).unwrap();
        let id = p.states()[0].id();
        let playback = &mut p.state_mut(id).unwrap().playback;
        playback.loop_mode = loop_mode;
        playback.set_time(time);
    }
    let report = sample_animations(world, library, &mut SampleScratch::new());
    assert!(report.events.is_empty(), "{:?}", report.events);
    propagate_transforms(world, &mut TransformCache::new());
}

/// Loads `json`, plays animation 0 at `time` in `loop_mode`, and returns the
/// local transform of node `node`.
fn sampled_local(json: &str, node: &str, time: f32, loop_mode: LoopMode) -> LocalTransform {
    let (mut world, library, scene) = load_ok(json);
    let player = play(&mut world, &library, &scene, 0);
    pose_at(&mut world, &library, player, time, loop_mode);
    local(&world, scene.node(node).unwrap())
}

/// The cubic Hermite basis at `u`: `h00, h10, h01, h11`.
fn hermite(u: f32) -> [f32; 4] {
    let (u2, u3) = (u * u, u * u * u);
    [
        2.0 * u3 - 3.0 * u2 + 1.0,
        u3 - 2.0 * u2 + u,
        -2.0 * u3 + 3.0 * u2,
        u3 - u2,
    ]
}

// ---------------------------------------------------------------------------
// Every new error and its place
// ---------------------------------------------------------------------------

#[test]
fn every_new_error_is_refused_with_its_problem_and_place_and_nothing_changes() {
    let node = |field: &str| {
        let mut place = Place::default();
        place.node = Some((1, Some("arm".into())));
        with_field(place, field, None)
    };
    let nodes = |arm: &str| {
        format!(
            r#"{{ "nodes": [ {{ "name": "hips" }}, {{ "name": "arm", "parent": "hips", {arm} }} ] }}"#
        )
    };

    // -- Nodes: a zero or non-finite fixed yaw axis, a bad initial state.
    assert_refused(
        &nodes(r#""fixed_yaw_axis": [0, 0, 0]"#),
        &Problem::ZeroAxis,
        &node("fixed_yaw_axis"),
    );
    assert_eq!(
        reject(&nodes(r#""fixed_yaw_axis": [0, -0.0, 0]"#)).to_string(),
        "bad.json: node \"arm\", field \"fixed_yaw_axis\": a zero vector has no direction"
    );
    let non_finite = |component, value| Problem::NonFinite {
        component: Some(component),
        value,
    };
    assert_refused(
        &nodes(r#""fixed_yaw_axis": [0, 1e39, 0]"#),
        &non_finite(1, f32::INFINITY),
        &node("fixed_yaw_axis"),
    );
    // Every fault of the initial state is reported at `initial`.
    assert_refused(
        &nodes(r#""initial": { "rotation": [0, 0, 0, 0] }"#),
        &Problem::ZeroRotation,
        &node("initial"),
    );
    assert_refused(
        &nodes(r#""initial": { "translation": [1, 2, -1e39] }"#),
        &non_finite(2, f32::NEG_INFINITY),
        &node("initial"),
    );
    assert_refused(
        &nodes(r#""initial": { "scale": [1e39, 1, 1] }"#),
        &non_finite(0, f32::INFINITY),
        &node("initial"),
    );
    // A fault of the node's own TRS comes first and names its field.
    assert_refused(
        &nodes(r#""rotation": [0, 0, 0, 0], "initial": { "rotation": [0, 0, 0, 0] }"#),
        &Problem::ZeroRotation,
        &node("rotation"),
    );
    let e = reject(&nodes(
        r#""initial": { "translation": [0, 1, 0], "rotaton": [0, 0, 0, 1] }"#,
    ));
    assert!(
        matches!(e.problem(), Problem::Schema(m) if m.starts_with("unknown field `rotaton`, expected one of `translation`, `rotation`, `scale`")),
        "{e}"
    );
    assert_eq!(e.place().node, Some((1, Some("arm".into()))));
    let e = reject(&nodes(r#""fixed_yaw_axis": [0, 1]"#));
    assert_eq!(e.place().field.as_deref(), Some("fixed_yaw_axis"));
    assert!(
        matches!(e.problem(), Problem::Schema(m) if m == "invalid length 2, expected an array of length 3"),
        "{e}"
    );

    // -- Tracks: both forms, neither form, keyframes in a cubic animation.
    let keys = r#""keyframes": [ { "time": 0 } ]"#;
    let channel = r#""translation": { "times": [0], "values": [[1, 2, 3]] }"#;
    assert_refused(
        &with_track(&format!("{keys}, {channel}")),
        &Problem::TrackForms,
        &with_field(walk_track(), "keyframes", None),
    );
    assert_eq!(
        reject(&with_track(&format!("{channel}, {keys}"))).to_string(),
        "bad.json: animation \"walk\", track 0 (node \"hips\"), field \"keyframes\": a track has keyframes or channels, not both"
    );
    assert_refused(
        &with_track(r#""keyframes": [], "rotation_interpolation": "spherical""#),
        &Problem::NoKeyframes,
        &with_field(walk_track(), "keyframes", None),
    );
    assert_refused(
        &with_animation(&format!(
            r#""interpolation": "cubic", "tracks": [ {{ "node": "hips", {keys} }} ]"#
        )),
        &Problem::CubicKeyframes,
        &with_field(walk_track(), "keyframes", None),
    );

    // -- Channels: tangent lists of different lengths, at the channel.
    assert_refused(
        &with_track(
            r#""scale": { "interpolation": "cubic", "times": [0, 1], "values": [[1, 1, 1], [2, 2, 2]],
                "in_tangents": [[0, 0, 0], [0, 0, 0]], "out_tangents": [[0, 0, 0]] }"#,
        ),
        &Problem::TangentCounts {
            in_tangents: 2,
            out_tangents: 1,
        },
        &with_field(walk_track(), "scale", None),
    );
    assert_eq!(
        reject(&with_track(
            r#""rotation": { "interpolation": "cubic", "times": [0], "values": [[0, 0, 0, 1]], "in_tangents": [[0, 0, 0, 0]] }"#
        ))
        .to_string(),
        "bad.json: animation \"walk\", track 0 (node \"hips\"), field \"rotation\": 1 in-tangents but 0 out-tangents"
    );

    // -- Channels: key problems, found by `Clip::new`, at track, channel
    //    (the field) and key.
    let cases: [(&str, Option<ChannelKind>, Option<usize>, ClipErrorKind); 10] = [
        (
            r#""rotation": { "times": [0, 1, 0.5], "values": [[0, 0, 0, 1], [0, 0, 0, 1], [0, 0, 0, 1]] }"#,
            Some(ChannelKind::Rotation),
            Some(2),
            ClipErrorKind::UnsortedTimes {
                previous: 1.0,
                time: 0.5,
            },
        ),
        (
            r#""translation": { "times": [0.5, 0.5], "values": [[0, 0, 0], [1, 1, 1]] }"#,
            Some(ChannelKind::Translation),
            Some(1),
            ClipErrorKind::DuplicateTime(0.5),
        ),
        (
            r#""scale": { "times": [0, 2.5], "values": [[1, 1, 1], [1, 1, 1]] }"#,
            Some(ChannelKind::Scale),
            Some(1),
            ClipErrorKind::TimeOutOfRange {
                time: 2.5,
                length: 2.0,
            },
        ),
        (
            r#""scale": { "times": [-0.5], "values": [[1, 1, 1]] }"#,
            Some(ChannelKind::Scale),
            Some(0),
            ClipErrorKind::TimeOutOfRange {
                time: -0.5,
                length: 2.0,
            },
        ),
        (
            r#""translation": { "times": [0, 1e39], "values": [[0, 0, 0], [1, 1, 1]] }"#,
            Some(ChannelKind::Translation),
            Some(1),
            ClipErrorKind::NonFiniteTime,
        ),
        (
            r#""translation": { "times": [0, 1], "values": [[0, 0, 0]] }"#,
            Some(ChannelKind::Translation),
            None,
            ClipErrorKind::KeyCountMismatch { times: 2, found: 1 },
        ),
        (
            r#""translation": { "times": [], "values": [] }"#,
            Some(ChannelKind::Translation),
            None,
            ClipErrorKind::NoKeys,
        ),
        (
            r#""rotation": { "times": [0, 1], "values": [[0, 0, 0, 1], [0, 0, 0, 0]] }"#,
            Some(ChannelKind::Rotation),
            Some(1),
            ClipErrorKind::ZeroRotation,
        ),
        (
            // Cubic needs one tangent pair per key.
            r#""translation": { "interpolation": "cubic", "times": [0, 1], "values": [[0, 0, 0], [1, 1, 1]] }"#,
            Some(ChannelKind::Translation),
            None,
            ClipErrorKind::KeyCountMismatch { times: 2, found: 0 },
        ),
        (
            // Only cubic channels have tangents.
            r#""translation": { "times": [0], "values": [[0, 0, 0]], "in_tangents": [[0, 0, 0]], "out_tangents": [[0, 0, 0]] }"#,
            Some(ChannelKind::Translation),
            None,
            ClipErrorKind::UnexpectedTangents,
        ),
    ];
    for (track, channel, key, kind) in cases {
        let field = channel.unwrap().to_string();
        assert_refused(
            &with_track(track),
            &clip_problem(channel, key, kind),
            &with_field(walk_track(), &field, key),
        );
    }
    // A tangent that is not finite.
    let e = reject(&with_track(
        r#""translation": { "interpolation": "cubic", "times": [0, 1], "values": [[0, 0, 0], [1, 1, 1]],
            "in_tangents": [[0, 0, 0], [0, 0, 0]], "out_tangents": [[0, 0, 0], [0, 1e39, 0]] }"#,
    ));
    assert_eq!(
        e.problem(),
        &clip_problem(
            Some(ChannelKind::Translation),
            Some(1),
            ClipErrorKind::NonFiniteValue
        )
    );
    assert_eq!(
        e.to_string(),
        "bad.json: animation \"walk\", track 0 (node \"hips\"), keyframe 1, field \"translation\": clip `walk`, track 0 (`hips`), translation channel, key 1: value is not finite"
    );
    // The channels form is checked in the later tracks too.
    let e = reject(&with_animation(
        r#""tracks": [ { "node": "hips", "keyframes": [ { "time": 0 } ] },
                       { "node": "arm", "scale": { "times": [1, 0], "values": [[1, 1, 1], [1, 1, 1]] } } ]"#,
    ));
    assert_eq!(e.place().track, Some((1, Some("arm".into()))));
    assert_eq!(e.place().keyframe, Some(1));
    assert_eq!(e.place().field.as_deref(), Some("scale"));

    // -- Markers outside the clip, at `markers`.
    let marker_out = |name: &str, time: f32| {
        Problem::Clip(Box::new(ClipError {
            clip: "walk".into(),
            track: None,
            channel: None,
            key: None,
            kind: ClipErrorKind::MarkerOutOfRange {
                name: name.into(),
                time,
            },
        }))
    };
    let markers_place = with_field(walk(), "markers", None);
    assert_refused(
        &with_animation(
            r#""markers": [ { "name": "kick", "time": 1 }, { "name": "late", "time": 2.5 } ]"#,
        ),
        &marker_out("late", 2.5),
        &markers_place,
    );
    assert_refused(
        &with_animation(r#""markers": [ { "name": "early", "time": -0.1 } ]"#),
        &marker_out("early", -0.1),
        &markers_place,
    );
    assert_refused(
        &with_animation(r#""markers": [ { "name": "huge", "time": 1e39 } ]"#),
        &marker_out("huge", f32::INFINITY),
        &markers_place,
    );
    let e = reject(&with_animation(r#""markers": [ { "time": 1 } ]"#));
    assert!(
        matches!(e.problem(), Problem::Schema(m) if m == "missing field `name`"),
        "{e}"
    );
    assert_eq!(e.place().animation, Some((0, Some("walk".into()))));

    // -- Schema: the new enum names, the channel fields.
    let e = reject(&with_animation(r#""after_last_key": "clamp""#));
    assert_eq!(e.place().field.as_deref(), Some("after_last_key"));
    assert!(
        matches!(e.problem(), Problem::Schema(m)
        if m == "unknown variant `clamp`, expected `hold` or `wrap`"),
        "{e}"
    );
    let e = reject(&with_animation(r#""after_last_key": { "hold": null }"#));
    assert_eq!(e.place().field.as_deref(), Some("after_last_key"));
    assert_eq!(
        e.problem(),
        &Problem::Schema("invalid type: object, expected a string".into())
    );
    let e = reject(&with_track(
        r#""translation": { "interpolation": { "cubic": null }, "times": [0], "values": [[0, 0, 0]] }"#,
    ));
    assert_eq!(
        e.problem(),
        &Problem::Schema("invalid type: object, expected a string".into())
    );
    assert_eq!(e.place().track, Some((0, Some("hips".into()))));
    let e = reject(&with_track(
        r#""rotation_interpolation": "slerp", "keyframes": [ { "time": 0 } ]"#,
    ));
    assert_eq!(e.place().track, Some((0, Some("hips".into()))));
    assert_eq!(e.place().field.as_deref(), Some("rotation_interpolation"));
    let e = reject(&with_track(r#""translation": { "times": [0] }"#));
    assert!(
        matches!(e.problem(), Problem::Schema(m) if m == "missing field `values`"),
        "{e}"
    );
    assert_eq!(e.place().track, Some((0, Some("hips".into()))));
    let e = reject(&with_track(
        r#""scale": { "times": [0], "values": [[1, 1]] }"#,
    ));
    assert!(
        matches!(e.problem(), Problem::Schema(m) if m == "invalid length 2, expected an array of length 3"),
        "{e}"
    );
    assert_eq!(e.place().field.as_deref(), Some("scale.values"));
    let e = reject(&with_track(
        r#""rotation": { "times": [0], "values": [[0, 0, 0, 1]], "tangents": [] }"#,
    ));
    assert!(
        matches!(e.problem(), Problem::Schema(m) if m.starts_with("unknown field `tangents`")),
        "{e}"
    );
    assert_eq!(e.place().field.as_deref(), Some("rotation.tangents"));
}

/// Asserts that `e` is at field `field` of track 0 (`hips`) of `walk`.
#[track_caller]
fn assert_at_track_field(e: &SceneFileError, field: &str) {
    assert_eq!(e.place().animation, Some((0, Some("walk".into()))), "{e}");
    assert_eq!(e.place().track, Some((0, Some("hips".into()))), "{e}");
    assert_eq!(e.place().field.as_deref(), Some(field), "{e}");
    assert!(e.place().line_column.is_some(), "{e}");
}

const ARRAY_FOR_OBJECT: &str = "invalid type: array, expected an object";

#[test]
fn an_array_where_an_object_belongs_is_a_schema_error_naming_its_place() {
    // Arrays serde would read as a channel (its fields in order) or as an
    // initial state.
    for (channel, value) in [
        ("translation", r#"["linear", [0], [[1, 2, 3]]]"#),
        ("rotation", "[null, [0, 1], [[0, 0, 0, 1], [0, 0, 1, 0]]]"),
        (
            "scale",
            r#"["cubic", [0], [[1, 1, 1]], [[0, 0, 0]], [[0, 0, 0]]]"#,
        ),
    ] {
        let e = reject(&with_track(&format!(r#""{channel}": {value}"#)));
        assert_eq!(
            e.problem(),
            &Problem::Schema(ARRAY_FOR_OBJECT.into()),
            "{e}"
        );
        assert_at_track_field(&e, channel);
    }
    let e = reject(
        r#"{ "nodes": [ { "name": "hips", "initial": [[0, 1, 0], [0, 0, 0, 1], [1, 1, 1]] } ] }"#,
    );
    assert_eq!(e.problem(), &Problem::Schema(ARRAY_FOR_OBJECT.into()));
    assert_eq!(e.place().node, Some((0, Some("hips".into()))));
    assert_eq!(e.place().field.as_deref(), Some("initial"));
    // A TRS array where the initial state's object belongs.
    let e = reject(r#"{ "nodes": [ { "name": "hips", "initial": [0, 1, 0] } ] }"#);
    assert!(matches!(e.problem(), Problem::Schema(_)), "{e}");
    assert_eq!(e.place().field.as_deref(), Some("initial"));
    // A value array where a channel belongs (any content) is at its place.
    for value in ["[1, 2, 3]", "[]", "[[1, 2, 3]]", r#"["x"]"#] {
        let e = reject(&with_track(&format!(r#""translation": {value}"#)));
        assert_at_track_field(&e, "translation");
    }
}

#[test]
fn a_value_array_where_a_channel_belongs_is_a_schema_error_not_invalid_json() {
    for value in ["[1, 2, 3]", "[0, 0, 0, 1]", "[[1, 2, 3]]", "[true]"] {
        let e = reject(&with_track(&format!(r#""translation": {value}"#)));
        assert_eq!(
            e.problem(),
            &Problem::Schema(ARRAY_FOR_OBJECT.into()),
            "{e}"
        );
        assert_at_track_field(&e, "translation");
    }
}

#[test]
fn a_marker_written_as_an_array_is_a_schema_error() {
    let e = reject(&with_animation(r#""markers": [ ["kick", 0.5] ]"#));
    assert_eq!(e.problem(), &Problem::Schema(ARRAY_FOR_OBJECT.into()));
    assert_eq!(e.place().animation, Some((0, Some("walk".into()))));
}

// ---------------------------------------------------------------------------
// Nodes: initial state and fixed yaw axis
// ---------------------------------------------------------------------------

#[test]
fn initial_and_fixed_yaw_axis_of_a_child_load_to_their_components() {
    let json = r#"{
      "nodes": [
        { "name": "arm", "parent": "body", "translation": [1, 0, 0], "rotation": [0, 0, 0, 2],
          "initial": { "translation": [0, 2, 0], "rotation": [0, 0, 3, 4], "scale": [1, 2, 3] },
          "fixed_yaw_axis": [0, 3, 4] },
        { "name": "body", "translation": [0, 1, 0] },
        { "name": "hand", "parent": "arm", "initial": { "scale": [2, 2, 2] },
          "fixed_yaw_axis": [0, 0, 1] }
      ]
    }"#;
    let (world, _, scene) = load_ok(json);
    let (arm, body, hand) = (
        scene.node("arm").unwrap(),
        scene.node("body").unwrap(),
        scene.node("hand").unwrap(),
    );
    assert_eq!(parent_of(&world, arm), Some(body));
    assert_eq!(parent_of(&world, hand), Some(arm));
    let initial = |e| world.get::<&InitialTransform>(e).unwrap().0;
    // The local transform is the TRS; the initial state is `initial`
    // (rotation normalised), not the TRS.
    assert_eq!(
        local(&world, arm),
        LocalTransform::from_translation(Vec3::X)
    );
    assert_eq!(
        initial(arm),
        LocalTransform::new(
            Vec3::new(0.0, 2.0, 0.0),
            Quat::from_xyzw(0.0, 0.0, 0.6, 0.8),
            Vec3::new(1.0, 2.0, 3.0)
        )
    );
    // Fields left out of `initial` take their defaults, not the TRS's.
    assert_eq!(
        initial(hand),
        LocalTransform::new(Vec3::ZERO, Quat::IDENTITY, Vec3::splat(2.0))
    );
    // Without `initial`, the initial state is the TRS.
    assert_eq!(initial(body), local(&world, body));
    // The axis is normalised; a node without one has no component.
    assert_eq!(
        world.get::<&FixedYawAxis>(arm).unwrap().0,
        Vec3::new(0.0, 0.6, 0.8)
    );
    assert_eq!(world.get::<&FixedYawAxis>(hand).unwrap().0, Vec3::Z);
    assert!(world.get::<&FixedYawAxis>(body).is_err());
    assert_eq!(
        world.node(arm).unwrap().fixed_yaw_axis(),
        Some(Vec3::new(0.0, 0.6, 0.8))
    );
}

#[test]
fn a_loaded_initial_state_is_what_reset_restores_and_relative_animation_starts_from() {
    let json = r#"{
      "nodes": [
        { "name": "body", "translation": [0, 1, 0] },
        { "name": "arm", "parent": "body", "translation": [1, 0, 0],
          "initial": { "translation": [5, 0, 0] }, "fixed_yaw_axis": [0, 0, 2] }
      ],
      "animations": [ { "name": "raise", "length": 2.0, "tracks": [
        { "node": "arm", "keyframes": [ { "time": 0 }, { "time": 2, "translation": [0, 2, 0] } ] } ] } ]
    }"#;
    let (mut world, library, scene) = load_ok(json);
    let arm = scene.node("arm").unwrap();

    // Yaw turns about the fixed axis (Z here), not about Y.
    let mut node = world.node_mut(arm).unwrap();
    node.yaw(0.5, TransformSpace::Local).unwrap();
    assert_quat_near(
        node.local().rotation,
        Quat::from_rotation_z(0.5),
        1e-6,
        "yaw about the fixed axis",
    );
    node.reset_to_initial_state();
    assert_eq!(
        node.local(),
        LocalTransform::from_translation(Vec3::new(5.0, 0.0, 0.0))
    );

    // Relative mode: the initial state (5, 0, 0) plus a quarter of (0, 2, 0),
    // under the body at (0, 1, 0) — not the TRS (1, 0, 0).
    let player = play(&mut world, &library, &scene, 0);
    pose_at(&mut world, &library, player, 0.5, LoopMode::Loop);
    assert_vec3_near(
        local(&world, arm).translation,
        Vec3::new(5.0, 0.5, 0.0),
        1e-6,
        "local",
    );
    let world_position = world.get::<&WorldTransform>(arm).unwrap().translation;
    assert_vec3_near(world_position, Vec3::new(5.0, 1.5, 0.0), 1e-6, "world");
}

// ---------------------------------------------------------------------------
// Animations: markers and after_last_key
// ---------------------------------------------------------------------------

#[test]
fn markers_load_sorted_by_time_and_playback_reports_them_in_order() {
    let (mut world, library, scene) = load_ok(&with_animation(
        r#""markers": [ { "name": "land", "time": 1.5 }, { "name": "kick", "time": 0.25 },
                        { "name": "kick", "time": 0.75 }, { "name": "start", "time": 0 } ],
           "tracks": [ { "node": "hips", "keyframes": [ { "time": 0 } ] } ]"#,
    ));
    let markers: Vec<(&str, f32)> = clip(&library, &scene, 0)
        .markers()
        .iter()
        .map(|m| (m.name.as_str(), m.time))
        .collect();
    assert_eq!(
        markers,
        [
            ("start", 0.0),
            ("kick", 0.25),
            ("kick", 0.75),
            ("land", 1.5)
        ]
    );
    // A file without markers has none.
    let (_, library2, scene2) = load_ok(&with_animation(r#""tracks": []"#));
    assert!(clip(&library2, &scene2, 0).markers().is_empty());

    let player = play(&mut world, &library, &scene, 0);
    let state = world.get::<&AnimationPlayer>(player).unwrap().states()[0].id();
    let hit = |marker: usize, name: &str, time: f32| AnimationEvent::Marker {
        player,
        state,
        hit: MarkerHit {
            marker,
            name: name.into(),
            time,
        },
    };
    let mut events = Vec::new();
    advance_players(&mut world, &library, 1.0, &mut events);
    // The marker at the start time is not reported; the others crossed are,
    // in time order, with their index among the sorted markers.
    assert_eq!(events, [hit(1, "kick", 0.25), hit(2, "kick", 0.75)]);
    events.clear();
    advance_players(&mut world, &library, 1.25, &mut events);
    // 1.0 → 2.25 wraps to 0.25: land, start (at the wrap), kick.
    assert_eq!(
        events,
        [
            hit(3, "land", 1.5),
            hit(0, "start", 0.0),
            hit(1, "kick", 0.25)
        ]
    );
}

/// The OGRE 1.12 case: keys at 0 (Δp 0) and 1 (Δp (2, 0, 0)) of a clip of
/// length 2, linear, on `hips` at (5, 0, 0); `extra` goes into the
/// animation.
fn last_key_before_the_end(extra: &str) -> String {
    format!(
        r#"{{
      "nodes": [ {{ "name": "hips", "translation": [5, 0, 0] }} ],
      "animations": [ {{ "name": "step_out", "length": 2.0, {extra} "tracks": [
        {{ "node": "hips", "keyframes": [ {{ "time": 0, "translation": [0, 0, 0] }}, {{ "time": 1.0, "translation": [2, 0, 0] }} ] }} ] }} ]
    }}"#
    )
}

#[test]
fn after_last_key_is_hold_or_wrap_and_left_out_follows_the_mode() {
    let initial = Vec3::new(5.0, 0.0, 0.0);
    // (fields, the clip's rule, at 1.5, at 2.0 played once)
    let cases = [
        // Relative left out: wrap (OGRE): half way back to the first key,
        // and the first key again at the length.
        ("", None, initial + Vec3::X, initial),
        (
            r#""after_last_key": "wrap","#,
            Some(AfterLastKey::Wrap),
            initial + Vec3::X,
            initial,
        ),
        (
            r#""after_last_key": "hold","#,
            Some(AfterLastKey::Hold),
            initial + 2.0 * Vec3::X,
            initial + 2.0 * Vec3::X,
        ),
        // Absolute left out: hold (glTF): the last key's value.
        (r#""mode": "absolute","#, None, 2.0 * Vec3::X, 2.0 * Vec3::X),
        (
            r#""mode": "absolute", "after_last_key": "hold","#,
            Some(AfterLastKey::Hold),
            2.0 * Vec3::X,
            2.0 * Vec3::X,
        ),
        (
            r#""mode": "absolute", "after_last_key": "wrap","#,
            Some(AfterLastKey::Wrap),
            Vec3::X,
            Vec3::ZERO,
        ),
    ];
    for (extra, rule, at_1_5, at_end) in cases {
        let json = last_key_before_the_end(extra);
        let (_, library, scene) = load_ok(&json);
        assert_eq!(clip(&library, &scene, 0).after_last_key(), rule, "{extra}");
        for loop_mode in [LoopMode::Loop, LoopMode::Once] {
            let t = sampled_local(&json, "hips", 1.5, loop_mode).translation;
            assert_vec3_near(t, at_1_5, 1e-6, &format!("{extra} at 1.5, {loop_mode:?}"));
        }
        let t = sampled_local(&json, "hips", 2.0, LoopMode::Once).translation;
        assert_vec3_near(t, at_end, 1e-6, &format!("{extra} at 2.0 once"));
        // Looping, 2.0 is 0.0: the first key.
        let first = if extra.contains("absolute") {
            Vec3::ZERO
        } else {
            initial
        };
        let t = sampled_local(&json, "hips", 2.0, LoopMode::Loop).translation;
        assert_vec3_near(t, first, 1e-6, &format!("{extra} at 2.0 looping"));
    }
}

// ---------------------------------------------------------------------------
// Tracks: the two forms, channels, cubic, rotation interpolation
// ---------------------------------------------------------------------------

#[test]
fn the_keyframes_form_and_the_channels_form_of_the_same_keys_load_the_same_clip() {
    let keyframes = with_animation(
        r#""interpolation": "spline", "tracks": [ { "node": "arm", "keyframes": [
          { "time": 0, "translation": [0, 0, 0], "rotation": [0, 0, 0, 1], "scale": [1, 1, 1] },
          { "time": 1, "translation": [1, 2, 3], "rotation": [0, 0, 1, 1], "scale": [2, 2, 2] },
          { "time": 2, "translation": [0, 1, 0], "rotation": [0, 1, 0, 0], "scale": [1, 3, 1] } ] } ]"#,
    );
    let channels = with_animation(
        r#""interpolation": "spline", "tracks": [ { "node": "arm",
          "translation": { "times": [0, 1, 2], "values": [[0, 0, 0], [1, 2, 3], [0, 1, 0]] },
          "rotation": { "times": [0, 1, 2], "values": [[0, 0, 0, 1], [0, 0, 1, 1], [0, 1, 0, 0]] },
          "scale": { "interpolation": "spline", "times": [0, 1, 2], "values": [[1, 1, 1], [2, 2, 2], [1, 3, 1]] } } ]"#,
    );
    let (_, library_a, scene_a) = load_ok(&keyframes);
    let (_, library_b, scene_b) = load_ok(&channels);
    let (a, b) = (clip(&library_a, &scene_a, 0), clip(&library_b, &scene_b, 0));
    assert_eq!(a, b);
    let track = &a.tracks()[0];
    assert_eq!(track.target(), "arm");
    let rotation = track.rotation().unwrap();
    assert_eq!(rotation.interpolation(), Interpolation::Spline);
    assert_quat_near(
        rotation.values()[1],
        Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
        1e-6,
        "normalised key",
    );
    assert_eq!(a.shared_times(), Some(&[0.0, 1.0, 2.0][..]));
    assert_eq!(scene_a.animations[0].target_nodes, [1]);
}

#[test]
fn channels_have_their_own_times_and_interpolations() {
    let json = with_animation(
        r#""mode": "absolute", "tracks": [ { "node": "arm",
          "translation": { "times": [0, 2], "values": [[0, 0, 0], [4, 0, 0]] },
          "rotation": { "interpolation": "step", "times": [0, 0.5, 1], "values": [[0, 0, 0, 1], [0, 0, 1, 0], [1, 0, 0, 0]] },
          "scale": { "times": [1.5], "values": [[3, 3, 3]] } },
        { "node": "hips", "rotation": { "times": [0.25], "values": [[0, 2, 0, 0]] } } ]"#,
    );
    let (_, library, scene) = load_ok(&json);
    let c = clip(&library, &scene, 0);
    let arm = &c.tracks()[0];
    let (t, r, s) = (
        arm.translation().unwrap(),
        arm.rotation().unwrap(),
        arm.scale().unwrap(),
    );
    assert_eq!(t.times(), [0.0, 2.0]);
    assert_eq!(r.times(), [0.0, 0.5, 1.0]);
    assert_eq!(s.times(), [1.5]);
    assert_eq!(t.values(), [Vec3::ZERO, Vec3::new(4.0, 0.0, 0.0)]);
    assert_eq!(
        r.values(),
        [
            Quat::IDENTITY,
            Quat::from_xyzw(0.0, 0.0, 1.0, 0.0),
            Quat::from_xyzw(1.0, 0.0, 0.0, 0.0)
        ]
    );
    assert_eq!(s.values(), [Vec3::splat(3.0)]);
    // A channel left out of `interpolation` takes the animation's.
    assert_eq!(t.interpolation(), Interpolation::Linear);
    assert_eq!(r.interpolation(), Interpolation::Step);
    assert_eq!(c.shared_times(), None);
    // Only the channels given: the second track has rotation alone.
    let hips = &c.tracks()[1];
    assert!(hips.translation().is_none() && hips.scale().is_none());
    assert_eq!(
        hips.rotation().unwrap().values(),
        [Quat::from_xyzw(0.0, 1.0, 0.0, 0.0)]
    );

    // At 0.75: translation lerped on its own keys, rotation stepped on its
    // own, scale held from its single key.
    let pose = sampled_local(&json, "arm", 0.75, LoopMode::Loop);
    assert_vec3_near(
        pose.translation,
        Vec3::new(1.5, 0.0, 0.0),
        1e-6,
        "translation",
    );
    assert_eq!(pose.rotation, Quat::from_xyzw(0.0, 0.0, 1.0, 0.0));
    assert_eq!(pose.scale, Vec3::splat(3.0));
    // The undriven channels of `hips` keep the node's own values.
    let (world, _, scene) = load_ok(&json);
    let hips_rest = local(&world, scene.node("hips").unwrap());
    let hips = sampled_local(&json, "hips", 0.75, LoopMode::Loop);
    assert_eq!(hips.translation, hips_rest.translation);
    assert_eq!(hips.scale, hips_rest.scale);
    assert_eq!(hips.rotation, Quat::from_xyzw(0.0, 1.0, 0.0, 0.0));
}

#[test]
fn a_cubic_channel_samples_the_hermite_curve_of_its_tangents() {
    // Keys at 0.5 and 1.5 (dt = 1, so the tangents count once) and 1.75
    // (dt = 0.25): m0 is key k's out-tangent, m1 key k+1's in-tangent.
    let (p0, p1, p2) = (
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(2.0, 0.0, -1.0),
        Vec3::new(1.0, 1.0, 1.0),
    );
    let (in0, out0) = (Vec3::new(9.0, 9.0, 9.0), Vec3::new(1.0, 0.0, 2.0));
    let (in1, out1) = (Vec3::new(0.0, -3.0, 1.0), Vec3::new(4.0, 0.0, 0.0));
    let (in2, out2) = (Vec3::new(-2.0, 2.0, 0.0), Vec3::new(7.0, 7.0, 7.0));
    let json = with_animation(
        r#""interpolation": "cubic", "mode": "absolute", "tracks": [ { "node": "arm",
          "translation": { "times": [0.5, 1.5, 1.75], "values": [[0, 1, 0], [2, 0, -1], [1, 1, 1]],
            "in_tangents": [[9, 9, 9], [0, -3, 1], [-2, 2, 0]], "out_tangents": [[1, 0, 2], [4, 0, 0], [7, 7, 7]] },
          "scale": { "interpolation": "linear", "times": [0], "values": [[1, 1, 1]] } } ]"#,
    );
    let (_, library, scene) = load_ok(&json);
    let track = &clip(&library, &scene, 0).tracks()[0];
    let translation = track.translation().unwrap();
    assert_eq!(translation.interpolation(), Interpolation::Cubic);
    let tangents: Vec<(Vec3, Vec3)> = translation.cubic_tangents().collect();
    assert_eq!(tangents, [(in0, out0), (in1, out1), (in2, out2)]);
    // A channel may override the cubic animation.
    let scale = track.scale().unwrap();
    assert_eq!(scale.interpolation(), Interpolation::Linear);
    assert_eq!(scale.cubic_tangents().len(), 0);

    let curve = |p0: Vec3, m0: Vec3, p1: Vec3, m1: Vec3, dt: f32, u: f32| {
        let [h00, h10, h01, h11] = hermite(u);
        h00 * p0 + h10 * dt * m0 + h01 * p1 + h11 * dt * m1
    };
    for (time, expected) in [
        (0.5, p0),
        (0.8, curve(p0, out0, p1, in1, 1.0, 0.3)),
        (1.0, curve(p0, out0, p1, in1, 1.0, 0.5)),
        (1.5, p1),
        (1.6, curve(p1, out1, p2, in2, 0.25, 0.4)),
        // Before the first key and after the last: held.
        (0.25, p0),
        (1.9, p2),
    ] {
        let got = sampled_local(&json, "arm", time, LoopMode::Loop).translation;
        assert_vec3_near(got, expected, 1e-5, &format!("cubic at {time}"));
    }
    // Not a straight line between the keys (the tangents matter).
    let mid = sampled_local(&json, "arm", 1.0, LoopMode::Loop).translation;
    assert!((mid - 0.5 * (p0 + p1)).length() > 0.1, "{mid}");
}

#[test]
fn a_cubic_rotation_channel_scales_the_tangents_of_a_key_it_normalises() {
    // The key [0, 0, 0, 2] becomes the identity; its tangents are halved.
    let json = with_track(
        r#""rotation": { "interpolation": "cubic", "times": [0, 1], "values": [[0, 0, 0, 2], [0, 0, 1, 0]],
            "in_tangents": [[0, 0, 0, 0], [0, 0, 0, 0]], "out_tangents": [[0, 0, 4, 0], [0, 0, 0, 0]] }"#,
    );
    let (_, library, scene) = load_ok(&json);
    let rotation = clip(&library, &scene, 0).tracks()[0].rotation().unwrap();
    assert_eq!(
        rotation.values(),
        [Quat::IDENTITY, Quat::from_xyzw(0.0, 0.0, 1.0, 0.0)]
    );
    let tangents: Vec<(Quat, Quat)> = rotation.cubic_tangents().collect();
    assert_eq!(tangents[0].1, Quat::from_xyzw(0.0, 0.0, 2.0, 0.0));
    assert_eq!(
        tangents[1],
        (
            Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
            Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)
        )
    );
}

#[test]
fn a_track_rotation_interpolation_overrides_the_animation() {
    let keys = r#"[ { "time": 0, "rotation": [0, 0, 0, 1] }, { "time": 1, "rotation": [0, 0, 0.84147096, 0.5403023] } ]"#;
    let json = with_animation(&format!(
        r#""rotation_interpolation": "spherical", "mode": "absolute", "tracks": [
          {{ "node": "hips", "rotation_interpolation": "linear", "keyframes": {keys} }},
          {{ "node": "arm", "keyframes": {keys} }} ]"#
    ));
    let (_, library, scene) = load_ok(&json);
    let c = clip(&library, &scene, 0);
    assert_eq!(c.tracks()[0].rotation_mode(), RotationMode::Nlerp);
    assert_eq!(c.tracks()[1].rotation_mode(), RotationMode::Slerp);
    // A quarter of the way from 0 to 2 rad about Z: slerp is at 0.5 rad,
    // nlerp (normalised lerp) is not.
    let (a, b) = (Quat::IDENTITY, Quat::from_rotation_z(2.0));
    let nlerp = (a * 0.75 + b * 0.25).normalize();
    let hips = sampled_local(&json, "hips", 0.25, LoopMode::Loop).rotation;
    let arm = sampled_local(&json, "arm", 0.25, LoopMode::Loop).rotation;
    assert_quat_near(hips, nlerp, 1e-6, "nlerp");
    assert_quat_near(arm, Quat::from_rotation_z(0.5), 1e-6, "slerp");
    assert!(!hips.abs_diff_eq(arm, 1e-3), "{hips} vs {arm}");

    // In the channels form too; left out at both levels: linear (nlerp).
    let json = with_animation(
        r#""tracks": [ { "node": "hips", "rotation_interpolation": "spherical",
            "rotation": { "times": [0], "values": [[0, 0, 0, 1]] } },
          { "node": "arm", "rotation": { "times": [0], "values": [[0, 0, 0, 1]] } } ]"#,
    );
    let (_, library, scene) = load_ok(&json);
    let c = clip(&library, &scene, 0);
    assert_eq!(c.tracks()[0].rotation_mode(), RotationMode::Slerp);
    assert_eq!(c.tracks()[1].rotation_mode(), RotationMode::Nlerp);
}

#[test]
fn cubic_and_channel_fields_load_in_relative_mode_from_the_initial_state() {
    // A relative cubic channel adds its curve to the initial state.
    let json = r#"{
      "nodes": [ { "name": "hips", "translation": [9, 9, 9], "initial": { "translation": [1, 0, 0] } } ],
      "animations": [ { "name": "sway", "length": 1.0, "interpolation": "cubic", "tracks": [
        { "node": "hips", "translation": { "times": [0, 1], "values": [[0, 0, 0], [0, 2, 0]],
          "in_tangents": [[0, 0, 0], [0, 0, 0]], "out_tangents": [[0, 0, 0], [0, 0, 0]] } } ] } ]
    }"#;
    let (_, library, scene) = load_ok(json);
    assert_eq!(
        clip(&library, &scene, 0).tracks()[0]
            .translation()
            .unwrap()
            .interpolation(),
        Interpolation::Cubic
    );
    // Zero tangents: smoothstep, 0.5 at u = 0.5 and h01(0.25) = 0.15625.
    let at = |t| sampled_local(json, "hips", t, LoopMode::Loop).translation;
    assert_vec3_near(at(0.5), Vec3::new(1.0, 1.0, 0.0), 1e-6, "at 0.5");
    assert_vec3_near(
        at(0.25),
        Vec3::new(1.0, 2.0 * 0.15625, 0.0),
        1e-6,
        "at 0.25",
    );
    assert_eq!(scene.animations[0].mode, ApplyMode::Relative);
}
