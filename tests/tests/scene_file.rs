//! Behaviour tests of the scene-file format (`hecs_scene::file`): loading,
//! its errors, binding a loaded animation, saving and the round trip.
//!
//! First one test that lists every invalid input with its error (file,
//! place and problem) and checks that a refused file changed neither the
//! `World` nor the `ClipLibrary`; then the happy path (defaults, forward
//! parent references, normalised rotations, initial state, inherit flags),
//! the keyframe fills of both modes, the interpolation names, a sampled
//! pose after binding, the errors of saving, the round trip, and last that
//! no input makes the loader panic.

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::animation::{
    AfterLastKey, ApplyMode, BindError, Clip, ClipLibrary, Interpolation, RawChannel, RawClip,
    RawTrack, RotationMode, SampleScratch, advance_players, sample_animations, sample_track,
};
use hecs_scene::file::{
    ApplyModeDesc, InterpolationDesc, LoadedFile, NodeDesc, Problem, RotationInterpolationDesc,
    SAVE_SOURCE, SceneFile, SceneFileError, TrsDesc, load_scene, load_scene_file, save_scene,
};
use hecs_scene::{
    Inherit, InitialTransform, LocalTransform, Name, SceneGraphExt, TransformCache, WorldTransform,
    parent_of, propagate_transforms,
};
use hecs_scene_tests::{EntityState, assert_quat_near, assert_vec3_near, raw_children, snapshot};
use proptest::prelude::*;

// ---------------------------------------------------------------------------
// Fixtures
// ---------------------------------------------------------------------------

/// A world that already holds a node (named like a file node, which is
/// fine: names are unique per file) and a library that already holds a
/// clip, so that "unchanged" means something.
struct Target {
    world: World,
    library: ClipLibrary,
}

impl Target {
    fn new() -> Self {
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
        Self { world, library }
    }

    fn state(&self) -> (Vec<EntityState>, usize) {
        (snapshot(&self.world), self.library.len())
    }

    fn load(&mut self, json: &str) -> Result<LoadedFile, SceneFileError> {
        load_scene(json, "bad.json", &mut self.world, &mut self.library)
    }
}

/// Loads `json`, which must be refused, checks that nothing changed, and
/// returns the error.
#[track_caller]
fn reject(json: &str) -> SceneFileError {
    let mut target = Target::new();
    let before = target.state();
    let err = match target.load(json) {
        Ok(_) => panic!("accepted an invalid file:\n{json}"),
        Err(e) => e,
    };
    assert_eq!(
        target.state(),
        before,
        "a refused file changed the world or library:\n{json}"
    );
    assert_eq!(err.file(), "bad.json");
    err
}

/// A file with nodes `hips` and `spine` and one animation `walk` of length
/// 2 whose body (after `"length": 2.0,`) is `rest`.
fn with_animation(rest: &str) -> String {
    format!(
        r#"{{
  "nodes": [ {{ "name": "hips" }}, {{ "name": "spine", "parent": "hips" }} ],
  "animations": [ {{ "name": "walk", "length": 2.0, {rest} }} ]
}}"#
    )
}

/// A file whose single animation has one track on `hips` with `keyframes`.
fn with_keyframes(keyframes: &str) -> String {
    with_animation(&format!(
        r#""tracks": [ {{ "node": "hips", "keyframes": [ {keyframes} ] }} ]"#
    ))
}

fn load_ok(json: &str) -> (World, ClipLibrary, LoadedFile) {
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    let scene = load_scene(json, "ok.json", &mut world, &mut library)
        .unwrap_or_else(|e| panic!("refused a valid file: {e}"));
    (world, library, scene)
}

fn local(world: &World, e: Entity) -> LocalTransform {
    *world.get::<&LocalTransform>(e).unwrap()
}

fn initial(world: &World, e: Entity) -> LocalTransform {
    world.get::<&InitialTransform>(e).unwrap().0
}

fn inherit(world: &World, e: Entity) -> Inherit {
    *world.get::<&Inherit>(e).unwrap()
}

/// A rich valid file: forward parent references, every default, inherit
/// flags, non-unit rotations, a relative linear and an absolute spline
/// animation with fields left out, and a step one.
const RICH: &str = r#"{
  "nodes": [
    { "name": "hand", "parent": "arm", "translation": [0, -0.5, 0.25], "inherit_scale": false },
    { "name": "arm", "parent": "body", "translation": [1, 0, 0], "rotation": [0, 0, 2, 2] },
    { "name": "body", "translation": [0, 1, 0], "scale": [2, 2, 2] },
    { "name": "head", "parent": "body", "rotation": [0.1, 0.2, 0.3, 0.9], "inherit_orientation": false },
    { "name": "tail" }
  ],
  "animations": [
    { "name": "wave", "length": 2.0,
      "tracks": [
        { "node": "arm", "keyframes": [
          { "time": 0.0 },
          { "time": 1.0, "rotation": [0, 0, 0.7071068, 0.7071068], "translation": [0, 0.5, 0] },
          { "time": 2.0, "scale": [1, 1.5, 1] } ] },
        { "node": "hand", "keyframes": [ { "time": 0.5, "translation": [0.1, 0.2, 0.3] } ] } ] },
    { "name": "nod", "length": 3.0, "interpolation": "spline",
      "rotation_interpolation": "spherical", "mode": "absolute",
      "tracks": [
        { "node": "head", "keyframes": [
          { "time": 0.0, "rotation": [0, 0, 0, 1] },
          { "time": 1.0, "rotation": [0.3, 0, 0, 1] },
          { "time": 2.0, "rotation": [0, 0.3, 0, 1], "translation": [0, 0.1, 0] },
          { "time": 3.0, "rotation": [0, 0, 0, 1] } ] },
        { "node": "tail", "keyframes": [
          { "time": 0.0, "translation": [0, 0, 0] },
          { "time": 1.5, "translation": [1, 2, 3] },
          { "time": 3.0, "translation": [0, 0, 0] } ] } ] },
    { "name": "blink", "length": 0.0, "interpolation": "step",
      "tracks": [ { "node": "body", "keyframes": [ { "time": 0.0, "scale": [1, 0.1, 1] } ] } ] }
  ]
}"#;

// ---------------------------------------------------------------------------
// Every invalid input and its error
// ---------------------------------------------------------------------------

#[test]
fn every_invalid_file_is_refused_with_its_place_and_nothing_changes() {
    // -- Not JSON, or cut short: serde's message with line and column.
    let e = reject("");
    assert!(matches!(e.problem(), Problem::Syntax(_)));
    assert_eq!(e.place().line_column, Some((1, 0)));
    assert_eq!(
        e.to_string(),
        "bad.json: line 1, column 0: invalid JSON: EOF while parsing a value"
    );

    let e = reject("scene: []");
    assert_eq!(
        e.to_string(),
        "bad.json: line 1, column 1: invalid JSON: expected value"
    );

    let e = reject("{\n  \"nodes\": [\n    { \"name\": \"hips\", \"translation\": [0, 1,");
    assert_eq!(
        e.to_string(),
        "bad.json: node \"hips\", field \"translation\" (line 3, column 43): invalid JSON: EOF while parsing a value"
    );
    let e = reject(
        "{ \"nodes\": [ { \"name\": \"hips\" } ], \"animations\": [ { \"name\": \"walk\", \"length\": 1, \"tracks\": [ { \"node\": \"hips\", \"keyframes\": [ { \"time\": 0 }, { \"ti",
    );
    assert!(matches!(e.problem(), Problem::Syntax(_)));
    assert_eq!(e.place().animation, Some((0, Some("walk".into()))));
    assert_eq!(e.place().track, Some((0, Some("hips".into()))));
    assert_eq!(e.place().keyframe, Some(1));
    let e = reject(r#"{ "nodes": [ { "name": "hips" } ] } trailing"#);
    assert_eq!(
        e.to_string(),
        "bad.json: line 1, column 37: invalid JSON: trailing characters"
    );
    let e = reject(r#"{ "nodes": [ { "name": "hips", } ] }"#);
    assert!(matches!(e.problem(), Problem::Syntax(_)), "{e}");
    assert_eq!(e.place().node, Some((0, Some("hips".into()))));

    // -- JSON, but not a scene file: unknown fields (typos), wrong types,
    //    missing fields, unknown names.
    let e = reject(r#"{ "nodes": [ { "name": "hips", "tranlation": [0, 1, 0] } ] }"#);
    assert!(matches!(e.problem(), Problem::Schema(_)));
    assert_eq!(
        e.to_string(),
        "bad.json: node \"hips\", field \"tranlation\" (line 1, column 43): unknown field `tranlation`, expected one of `name`, `parent`, `translation`, `rotation`, `scale`, `inherit_orientation`, `inherit_scale`, `initial`, `fixed_yaw_axis`, `objects`, `auto_track`"
    );
    let e = reject(r#"{ "node": [] }"#);
    assert_eq!(
        e.to_string(),
        "bad.json: field \"node\" (line 1, column 8): unknown field `node`, expected `nodes` or `animations`"
    );
    let e = reject(&with_keyframes(r#"{ "time": 0, "rot": [0, 0, 0, 1] }"#));
    assert_eq!(e.place().animation, Some((0, Some("walk".into()))));
    assert_eq!(e.place().track, Some((0, Some("hips".into()))));
    assert_eq!(e.place().keyframe, Some(0));
    assert_eq!(e.place().field.as_deref(), Some("rot"));
    assert!(matches!(e.problem(), Problem::Schema(m) if m.starts_with("unknown field `rot`")));
    let e = reject(&with_animation(r#""speed": 2, "tracks": []"#));
    assert_eq!(e.place().field.as_deref(), Some("speed"));
    let e = reject(&with_animation(
        r#""tracks": [ { "node": "hips", "keyframes": [], "loop": true } ]"#,
    ));
    assert_eq!(e.place().track, Some((0, Some("hips".into()))));
    assert_eq!(e.place().field.as_deref(), Some("loop"));

    let e = reject(r#"{ "nodes": [ { "name": "hips", "translation": [0, "1", 0] } ] }"#);
    assert_eq!(
        e.to_string(),
        "bad.json: node \"hips\", field \"translation\" (line 1, column 53): invalid type: string \"1\", expected f32"
    );
    let e = reject(r#"{ "nodes": [ { "name": "hips", "rotation": [0, 0, 1] } ] }"#);
    assert_eq!(
        e.to_string(),
        "bad.json: node \"hips\", field \"rotation\" (line 1, column 52): invalid length 3, expected an array of length 4"
    );
    let e = reject(r#"{ "nodes": [ { "name": "hips", "scale": [1, 1, 1, 1] } ] }"#);
    assert_eq!(
        e.problem(),
        &Problem::Schema("expected an array of 3 numbers, found more".into())
    );
    assert_eq!(e.place().field.as_deref(), Some("scale"));
    let e = reject(r#"{ "nodes": [ { "name": "hips", "inherit_scale": "no" } ] }"#);
    assert_eq!(e.place().field.as_deref(), Some("inherit_scale"));
    assert!(matches!(e.problem(), Problem::Schema(m) if m.contains("expected a boolean")));
    let e = reject(r#"{ "nodes": [ { "name": 7 } ] }"#);
    assert_eq!(e.place().node, Some((0, None)));
    assert_eq!(e.place().field.as_deref(), Some("name"));
    let e = reject(r#"{ "nodes": { "name": "hips" } }"#);
    assert_eq!(e.place().field.as_deref(), Some("nodes"));
    assert!(matches!(e.problem(), Problem::Schema(m) if m.starts_with("invalid type: map")));
    // serde would read a struct from an array of its fields in order.
    let e = reject("[]");
    assert_eq!(
        e.to_string(),
        "bad.json: line 1, column 1: invalid type: array, expected an object"
    );
    let e = reject(r#"{ "nodes": [ { "name": "hips" }, ["spine", "hips"] ] }"#);
    assert_eq!(
        e.to_string(),
        "bad.json: node 1 (line 1, column 34): invalid type: array, expected an object"
    );
    let e = reject(&with_keyframes(r#"{ "time": 0 }, [1, [0, 0, 0]]"#));
    assert_eq!(e.place().keyframe, Some(1));
    assert_eq!(e.place().track, Some((0, Some("hips".into()))));

    let e = reject(r#"{ "nodes": [ { "name": "hips" }, { "parent": "hips" } ] }"#);
    assert_eq!(
        e.to_string(),
        "bad.json: node 1 (line 1, column 53): missing field `name`"
    );
    let e = reject(r#"{ "animations": [ { "name": "walk", "tracks": [] } ] }"#);
    assert_eq!(e.place().animation, Some((0, Some("walk".into()))));
    assert!(matches!(e.problem(), Problem::Schema(m) if m == "missing field `length`"));
    let e = reject(&with_animation(r#""tracks": [ { "node": "hips" } ]"#));
    assert_eq!(e.place().track, Some((0, Some("hips".into()))));
    // Neither keyframes nor channels.
    assert_eq!(e.problem(), &Problem::NoKeyframes);
    assert_eq!(e.place().field.as_deref(), Some("keyframes"));
    let e = reject(&with_keyframes(r#"{ "translation": [0, 0, 0] }"#));
    assert_eq!(e.place().keyframe, Some(0));
    assert!(matches!(e.problem(), Problem::Schema(m) if m == "missing field `time`"));

    let e = reject(&with_animation(
        r#""interpolation": "quadratic", "tracks": []"#,
    ));
    assert_eq!(e.place().field.as_deref(), Some("interpolation"));
    assert!(matches!(e.problem(), Problem::Schema(m)
        if m == "unknown variant `quadratic`, expected one of `step`, `linear`, `spline`, `cubic`"));
    let e = reject(&with_animation(
        r#""rotation_interpolation": "slerp", "tracks": []"#,
    ));
    assert_eq!(e.place().field.as_deref(), Some("rotation_interpolation"));
    assert!(matches!(e.problem(), Problem::Schema(m)
        if m == "unknown variant `slerp`, expected `linear` or `spherical`"));
    let e = reject(&with_animation(
        r#""mode": { "relative": null }, "tracks": []"#,
    ));
    assert_eq!(e.place().field.as_deref(), Some("mode"));
    assert_eq!(
        e.problem(),
        &Problem::Schema("invalid type: object, expected a string".into())
    );
    let e = reject(&with_animation(r#""mode": "Relative", "tracks": []"#));
    assert_eq!(e.place().field.as_deref(), Some("mode"));
    assert!(matches!(e.problem(), Problem::Schema(m)
        if m == "unknown variant `Relative`, expected `relative` or `absolute`"));

    // -- Nodes: duplicate names, unknown parents, cycles, numbers.
    let e =
        reject(r#"{ "nodes": [ { "name": "hips" }, { "name": "spine" }, { "name": "hips" } ] }"#);
    assert_eq!(e.problem(), &Problem::DuplicateName { first: 0 });
    assert_eq!(e.place().node, Some((2, Some("hips".into()))));
    assert_eq!(
        e.to_string(),
        "bad.json: node \"hips\", field \"name\": node 0 has the same name"
    );

    let e = reject(r#"{ "nodes": [ { "name": "hips" }, { "name": "spine", "parent": "hip" } ] }"#);
    assert_eq!(e.problem(), &Problem::UnknownParent("hip".into()));
    assert_eq!(
        e.to_string(),
        "bad.json: node \"spine\", field \"parent\": unknown parent \"hip\""
    );

    let e = reject(
        r#"{ "nodes": [ { "name": "root" }, { "name": "a", "parent": "c" }, { "name": "b", "parent": "a" }, { "name": "c", "parent": "b" } ] }"#,
    );
    assert_eq!(
        e.to_string(),
        "bad.json: node \"a\", field \"parent\": parents form a cycle: \"a\" -> \"c\" -> \"b\" -> \"a\""
    );
    assert_eq!(
        e.problem(),
        &Problem::ParentCycle(vec!["a".into(), "c".into(), "b".into(), "a".into()])
    );
    let e = reject(r#"{ "nodes": [ { "name": "self", "parent": "self" } ] }"#);
    assert_eq!(
        e.problem(),
        &Problem::ParentCycle(vec!["self".into(), "self".into()])
    );

    // JSON has no NaN or infinity; a number past the f32 range becomes one.
    let e = reject(r#"{ "nodes": [ { "name": "hips", "translation": [0, 1e39, 0] } ] }"#);
    assert_eq!(
        e.problem(),
        &Problem::NonFinite {
            component: Some(1),
            value: f32::INFINITY
        }
    );
    assert_eq!(
        e.to_string(),
        "bad.json: node \"hips\", field \"translation\": component 1 is inf, not a finite f32"
    );
    let e = reject(r#"{ "nodes": [ { "name": "hips", "scale": [-1e39, 1, 1] } ] }"#);
    assert_eq!(e.place().field.as_deref(), Some("scale"));
    assert!(matches!(
        e.problem(),
        Problem::NonFinite {
            component: Some(0),
            ..
        }
    ));
    let e = reject(r#"{ "nodes": [ { "name": "hips", "rotation": [0, 0, 0, 1e39] } ] }"#);
    assert_eq!(e.place().field.as_deref(), Some("rotation"));
    assert!(matches!(
        e.problem(),
        Problem::NonFinite {
            component: Some(3),
            ..
        }
    ));
    let e = reject(r#"{ "nodes": [ { "name": "hips", "translation": [1e400, 0, 0] } ] }"#);
    assert_eq!(e.place().field.as_deref(), Some("translation"));
    assert!(e.place().line_column.is_some());

    let e = reject(r#"{ "nodes": [ { "name": "hips", "rotation": [0, 0, 0, 0] } ] }"#);
    assert_eq!(e.problem(), &Problem::ZeroRotation);
    assert_eq!(
        e.to_string(),
        "bad.json: node \"hips\", field \"rotation\": a zero quaternion cannot be normalised"
    );

    // -- Animations: names, lengths.
    let e = reject(
        r#"{ "nodes": [], "animations": [ { "name": "walk", "length": 1 }, { "name": "walk", "length": 2 } ] }"#,
    );
    assert_eq!(e.problem(), &Problem::DuplicateAnimation { first: 0 });
    assert_eq!(e.place().animation, Some((1, Some("walk".into()))));
    assert_eq!(e.place().field.as_deref(), Some("name"));
    let e = reject(r#"{ "animations": [ { "name": "walk", "length": -1.5 } ] }"#);
    assert_eq!(e.problem(), &Problem::NegativeLength(-1.5));
    assert_eq!(
        e.to_string(),
        "bad.json: animation \"walk\", field \"length\": length -1.5 is negative"
    );
    let e = reject(r#"{ "animations": [ { "name": "walk", "length": 1e39 } ] }"#);
    assert_eq!(
        e.problem(),
        &Problem::NonFinite {
            component: None,
            value: f32::INFINITY
        }
    );
    assert_eq!(e.place().field.as_deref(), Some("length"));

    // -- Tracks: unknown node, two tracks for one node, no keyframes.
    let e = reject(&with_animation(
        r#""tracks": [ { "node": "hips", "keyframes": [ { "time": 0 } ] }, { "node": "neck", "keyframes": [ { "time": 0 } ] } ]"#,
    ));
    assert_eq!(e.problem(), &Problem::UnknownNode("neck".into()));
    assert_eq!(
        e.to_string(),
        "bad.json: animation \"walk\", track 1 (node \"neck\"), field \"node\": no node is named \"neck\""
    );
    let e = reject(&with_animation(
        r#""tracks": [ { "node": "hips", "keyframes": [ { "time": 0 } ] }, { "node": "spine", "keyframes": [ { "time": 0 } ] }, { "node": "hips", "keyframes": [ { "time": 1 } ] } ]"#,
    ));
    assert_eq!(e.problem(), &Problem::DuplicateTrack { first: 0 });
    assert_eq!(e.place().track, Some((2, Some("hips".into()))));
    assert_eq!(
        e.to_string(),
        "bad.json: animation \"walk\", track 2 (node \"hips\"), field \"node\": track 0 already drives this node"
    );
    let e = reject(&with_keyframes(""));
    assert_eq!(e.problem(), &Problem::NoKeyframes);
    assert_eq!(e.place().field.as_deref(), Some("keyframes"));

    // -- Keyframes: times (order, duplicates, range, finiteness) and values.
    let e = reject(&with_keyframes(
        r#"{ "time": 0.0 }, { "time": 1.0 }, { "time": 0.5 }"#,
    ));
    assert_eq!(
        e.problem(),
        &Problem::UnsortedTimes {
            previous: 1.0,
            time: 0.5
        }
    );
    assert_eq!(
        e.to_string(),
        "bad.json: animation \"walk\", track 0 (node \"hips\"), keyframe 2, field \"time\": times are not increasing (0.5 after 1.0)"
    );
    let e = reject(&with_keyframes(r#"{ "time": 0.5 }, { "time": 0.5 }"#));
    assert_eq!(e.problem(), &Problem::DuplicateTime(0.5));
    assert_eq!(e.place().keyframe, Some(1));
    assert_eq!(e.place().field.as_deref(), Some("time"));
    let e = reject(&with_keyframes(r#"{ "time": 0.0 }, { "time": 2.5 }"#));
    assert_eq!(
        e.problem(),
        &Problem::TimeOutOfRange {
            time: 2.5,
            length: 2.0
        }
    );
    assert_eq!(
        e.to_string(),
        "bad.json: animation \"walk\", track 0 (node \"hips\"), keyframe 1, field \"time\": time 2.5 is outside [0, 2.0]"
    );
    let e = reject(&with_keyframes(r#"{ "time": -0.25 }"#));
    assert!(matches!(e.problem(), Problem::TimeOutOfRange { time, .. } if *time == -0.25));
    let e = reject(&with_keyframes(r#"{ "time": 0 }, { "time": 1e39 }"#));
    assert!(matches!(
        e.problem(),
        Problem::NonFinite {
            component: None,
            ..
        }
    ));
    assert_eq!(e.place().keyframe, Some(1));

    let e = reject(&with_keyframes(
        r#"{ "time": 0 }, { "time": 1, "rotation": [0, 0, 0, 0] }"#,
    ));
    assert_eq!(e.problem(), &Problem::ZeroRotation);
    assert_eq!(e.place().keyframe, Some(1));
    assert_eq!(e.place().field.as_deref(), Some("rotation"));
    let e = reject(&with_keyframes(
        r#"{ "time": 0, "translation": [1e39, 0, 0] }"#,
    ));
    assert_eq!(e.place().field.as_deref(), Some("translation"));
    assert!(matches!(
        e.problem(),
        Problem::NonFinite {
            component: Some(0),
            ..
        }
    ));
    let e = reject(&with_keyframes(r#"{ "time": 0, "scale": [1, 1, -1e39] }"#));
    assert_eq!(e.place().field.as_deref(), Some("scale"));
    assert!(matches!(
        e.problem(),
        Problem::NonFinite {
            component: Some(2),
            ..
        }
    ));

    // -- The file is checked whole: a bad last animation keeps the valid
    //    nodes and animations before it out of the world and library.
    let e = reject(&format!(
        "{}{}",
        RICH.trim_end()
            .trim_end_matches('}')
            .trim_end()
            .trim_end_matches(']'),
        r#", { "name": "late", "length": 1, "tracks": [ { "node": "ghost", "keyframes": [ { "time": 0 } ] } ] } ] }"#
    ));
    assert_eq!(e.problem(), &Problem::UnknownNode("ghost".into()));
    assert_eq!(e.place().animation, Some((3, Some("late".into()))));

    // -- I/O: the error names the path.
    let mut target = Target::new();
    let before = target.state();
    let path = std::env::temp_dir().join("hecs-scene-tests-no-such-dir/missing.json");
    let e = load_scene_file(&path, &mut target.world, &mut target.library).unwrap_err();
    assert_eq!(e.file(), path.display().to_string());
    assert!(matches!(
        e.problem(),
        Problem::Io {
            kind: std::io::ErrorKind::NotFound,
            ..
        }
    ));
    assert!(
        e.to_string()
            .starts_with(&format!("{}: cannot read the file: ", path.display()))
    );
    assert_eq!(target.state(), before);
}

// ---------------------------------------------------------------------------
// Happy path
// ---------------------------------------------------------------------------

#[test]
fn nodes_get_defaults_forward_parents_normalised_rotations_and_initial_state() {
    let (world, library, scene) = load_ok(RICH);
    assert_eq!(scene.names, ["hand", "arm", "body", "head", "tail"]);
    assert_eq!(scene.nodes.len(), 5);
    assert_eq!(world.len(), 5);
    assert_eq!(library.len(), 3);
    let [hand, arm, body, head, tail] = scene.nodes[..] else {
        unreachable!()
    };
    for (i, &e) in scene.nodes.iter().enumerate() {
        assert_eq!(world.get::<&Name>(e).unwrap().as_str(), scene.names[i]);
        assert_eq!(scene.node(&scene.names[i]), Some(e));
        // The initial state is the TRS in the file.
        assert_eq!(initial(&world, e), local(&world, e), "node {i}");
        assert_eq!(*world.get::<&WorldTransform>(e).unwrap(), {
            // Not propagated yet: spawned with the local transform.
            WorldTransform::from(local(&world, e))
        });
    }
    assert_eq!(scene.node("nobody"), None);

    // Parents named before they appear in the file.
    assert_eq!(parent_of(&world, hand), Some(arm));
    assert_eq!(parent_of(&world, arm), Some(body));
    assert_eq!(parent_of(&world, head), Some(body));
    assert_eq!(parent_of(&world, body), None);
    assert_eq!(parent_of(&world, tail), None);
    // Children in file order.
    assert_eq!(raw_children(&world, body), [arm, head]);
    assert_eq!(raw_children(&world, arm), [hand]);

    // Defaults and given values.
    assert_eq!(
        local(&world, tail),
        LocalTransform::IDENTITY,
        "every field left out"
    );
    assert_eq!(local(&world, hand).translation, Vec3::new(0.0, -0.5, 0.25));
    assert_eq!(local(&world, body).scale, Vec3::splat(2.0));
    // Rotations are normalised.
    assert_quat_near(
        local(&world, arm).rotation,
        Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
        1e-6,
        "arm rotation",
    );
    assert!(local(&world, arm).rotation.is_normalized());
    let q = Quat::from_xyzw(0.1, 0.2, 0.3, 0.9);
    assert_quat_near(local(&world, head).rotation, q.normalize(), 1e-6, "head");

    // Inherit flags.
    assert_eq!(
        inherit(&world, hand),
        Inherit {
            orientation: true,
            scale: false
        }
    );
    assert_eq!(
        inherit(&world, head),
        Inherit {
            orientation: false,
            scale: true
        }
    );
    assert_eq!(inherit(&world, tail), Inherit::ALL);

    // Animations, in file order, with their targets and modes.
    let names: Vec<&str> = scene.animations.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["wave", "nod", "blink"]);
    assert_eq!(scene.animations[0].targets, [arm, hand]);
    assert_eq!(scene.animations[1].targets, [head, tail]);
    assert_eq!(scene.animations[2].targets, [body]);
    assert_eq!(scene.animations[0].mode, ApplyMode::Relative);
    assert_eq!(scene.animations[1].mode, ApplyMode::Absolute);
    for a in &scene.animations {
        let clip = library.get(a.id).unwrap();
        assert_eq!(clip.name(), a.name);
        for (track, &node) in clip.tracks().iter().zip(&a.targets) {
            assert_eq!(track.target(), world.get::<&Name>(node).unwrap().as_str());
        }
    }
}

#[test]
fn an_empty_file_is_an_empty_scene() {
    for json in ["{}", r#"{ "nodes": [], "animations": [] }"#] {
        let (world, library, scene) = load_ok(json);
        assert!(scene.nodes.is_empty() && scene.names.is_empty() && scene.animations.is_empty());
        assert_eq!((world.len(), library.len()), (0, 0));
    }
    // An animation without tracks is a valid (empty) clip.
    let (_, library, scene) = load_ok(r#"{ "animations": [ { "name": "idle", "length": 0 } ] }"#);
    assert_eq!(
        library.get(scene.animations[0].id).unwrap().tracks().len(),
        0
    );
}

#[test]
fn relative_mode_keyframe_fields_left_out_are_the_identity() {
    let json = r#"{
      "nodes": [ { "name": "hips", "translation": [5, 6, 7], "rotation": [0, 1, 0, 0], "scale": [2, 3, 4] } ],
      "animations": [ { "name": "walk", "length": 2.0, "tracks": [ { "node": "hips", "keyframes": [
        { "time": 0.0 },
        { "time": 1.0, "translation": [1, 2, 3] },
        { "time": 1.5, "rotation": [0, 0, 0, 3] },
        { "time": 2.0, "scale": [0.5, 0.5, 0.5] } ] } ] } ]
    }"#;
    let (_, library, scene) = load_ok(json);
    let clip = library.get(scene.animations[0].id).unwrap();
    let track = &clip.tracks()[0];
    let (t, r, s) = (
        track.translation().unwrap(),
        track.rotation().unwrap(),
        track.scale().unwrap(),
    );
    // Every keyframe sets all three channels, at the keyframe times.
    for c in [t.times(), r.times(), s.times()] {
        assert_eq!(c, [0.0, 1.0, 1.5, 2.0]);
    }
    assert_eq!(
        t.values(),
        [Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0), Vec3::ZERO, Vec3::ZERO]
    );
    assert_eq!(
        r.values(),
        [Quat::IDENTITY; 4],
        "[0, 0, 0, 3] is normalised"
    );
    assert_eq!(
        s.values(),
        [Vec3::ONE, Vec3::ONE, Vec3::ONE, Vec3::splat(0.5)]
    );
}

#[test]
fn absolute_mode_keyframe_fields_left_out_are_the_rest_value() {
    let json = r#"{
      "nodes": [ { "name": "hips", "translation": [5, 6, 7], "rotation": [0, 2, 0, 0], "scale": [2, 3, 4] } ],
      "animations": [ { "name": "walk", "length": 2.0, "mode": "absolute", "tracks": [ { "node": "hips", "keyframes": [
        { "time": 0.0 },
        { "time": 1.0, "translation": [1, 2, 3] },
        { "time": 2.0, "rotation": [0, 0, 0, 1], "scale": [0.5, 0.5, 0.5] } ] } ] } ]
    }"#;
    let (_, library, scene) = load_ok(json);
    let clip = library.get(scene.animations[0].id).unwrap();
    let track = &clip.tracks()[0];
    let rest_t = Vec3::new(5.0, 6.0, 7.0);
    let rest_r = Quat::from_xyzw(0.0, 1.0, 0.0, 0.0);
    let rest_s = Vec3::new(2.0, 3.0, 4.0);
    assert_eq!(
        track.translation().unwrap().values(),
        [rest_t, Vec3::new(1.0, 2.0, 3.0), rest_t]
    );
    assert_eq!(
        track.rotation().unwrap().values(),
        [rest_r, rest_r, Quat::IDENTITY]
    );
    assert_eq!(
        track.scale().unwrap().values(),
        [rest_s, rest_s, Vec3::splat(0.5)]
    );
}

#[test]
fn interpolation_names_map_to_the_clip_modes() {
    let cases = [
        (
            "",
            Interpolation::Linear,
            RotationMode::Nlerp,
            ApplyMode::Relative,
        ),
        (
            r#""interpolation": "step", "rotation_interpolation": "spherical", "mode": "absolute","#,
            Interpolation::Step,
            RotationMode::Slerp,
            ApplyMode::Absolute,
        ),
        (
            r#""interpolation": "linear", "rotation_interpolation": "linear", "mode": "relative","#,
            Interpolation::Linear,
            RotationMode::Nlerp,
            ApplyMode::Relative,
        ),
        (
            r#""interpolation": "spline","#,
            Interpolation::Spline,
            RotationMode::Nlerp,
            ApplyMode::Relative,
        ),
    ];
    for (fields, interpolation, rotation_mode, mode) in cases {
        let json = with_animation(&format!(
            r#"{fields} "tracks": [ {{ "node": "hips", "keyframes": [ {{ "time": 0 }}, {{ "time": 2, "translation": [0, 1, 0] }} ] }},
                {{ "node": "spine", "keyframes": [ {{ "time": 1 }} ] }} ]"#
        ));
        let (_, library, scene) = load_ok(&json);
        assert_eq!(scene.animations[0].mode, mode, "{fields}");
        let clip = library.get(scene.animations[0].id).unwrap();
        for track in clip.tracks() {
            assert_eq!(track.rotation_mode(), rotation_mode, "{fields}");
            assert_eq!(track.translation().unwrap().interpolation(), interpolation);
            assert_eq!(track.rotation().unwrap().interpolation(), interpolation);
            assert_eq!(track.scale().unwrap().interpolation(), interpolation);
        }
    }
    // The serde names, both ways.
    let file = SceneFile::from_json(
        &with_animation(r#""interpolation": "spline", "rotation_interpolation": "spherical", "mode": "absolute""#),
        "x",
    )
    .unwrap();
    let a = &file.animations[0];
    assert_eq!(
        (a.interpolation, a.rotation_interpolation, a.mode),
        (
            InterpolationDesc::Spline,
            RotationInterpolationDesc::Spherical,
            ApplyModeDesc::Absolute
        )
    );
    let json = file.to_json_pretty();
    for word in [r#""spline""#, r#""spherical""#, r#""absolute""#] {
        assert!(json.contains(word), "{json}");
    }
}

#[test]
fn a_bound_animation_samples_the_file_pose() {
    let (mut world, library, scene) = load_ok(RICH);
    let [hand, arm, body, _head, tail] = scene.nodes[..] else {
        unreachable!()
    };
    let player = world.spawn(());
    let wave = scene.find_animation("wave").unwrap();
    let nod = scene.find_animation("1").unwrap();
    assert_eq!(scene.find_animation("2"), Some(2));
    assert_eq!(scene.find_animation("3"), None);
    assert_eq!(scene.find_animation("run"), None);
    scene.play(&mut world, &library, player, wave).unwrap();
    scene.play(&mut world, &library, player, nod).unwrap();

    let other = world.spawn(());
    assert_eq!(
        scene.play(&mut world, &library, other, wave),
        Err(BindError::AlreadyAnimated {
            node: arm,
            by: player
        })
    );
    assert_eq!(
        scene.play(&mut world, &library, other, 9),
        Err(BindError::NoSuchClipIndex {
            index: 9,
            clips: scene.animations.len()
        })
    );

    // The frame order of `Scene::update`: advance → sample → propagate.
    let mut events = Vec::new();
    let mut scratch = SampleScratch::new();
    let mut cache = TransformCache::new();
    advance_players(&mut world, &library, 0.5, &mut events);
    sample_animations(&mut world, &library, &mut scratch);
    propagate_transforms(&mut world, &mut cache);

    // "wave" (relative) at 0.5 on arm: halfway from the identity to
    // (translation (0, 0.5, 0), rotation 90° about Z), on the initial state.
    let arm_initial = initial(&world, arm);
    let arm_local = local(&world, arm);
    let expected_delta = Quat::IDENTITY
        .lerp(Quat::from_rotation_z(std::f32::consts::FRAC_PI_2), 0.5)
        .normalize();
    assert_vec3_near(
        arm_local.translation,
        arm_initial.translation + Vec3::new(0.0, 0.25, 0.0),
        1e-6,
        "arm translation",
    );
    assert_quat_near(
        arm_local.rotation,
        arm_initial.rotation * expected_delta,
        1e-6,
        "arm rotation",
    );
    assert_vec3_near(arm_local.scale, Vec3::ONE, 1e-6, "arm scale");
    // A single keyframe is constant: the hand's delta at any time.
    assert_vec3_near(
        local(&world, hand).translation,
        Vec3::new(0.1, -0.3, 0.55),
        1e-6,
        "hand",
    );
    // "nod" (absolute, spline) at 0.5 on tail: the sampled value itself.
    let clip = library.get(scene.animations[nod].id).unwrap();
    let sample = sample_track(
        &clip.tracks()[1],
        0.5,
        clip.end(ApplyMode::Absolute),
        &mut [0; 3],
    );
    assert_eq!(local(&world, tail).translation, sample.translation.unwrap());
    assert_eq!(local(&world, body), initial(&world, body), "not animated");

    // The world transform follows the sampled pose in the same frame.
    let arm_world = world.get::<&WorldTransform>(arm).unwrap().translation;
    let body_local = local(&world, body);
    assert_vec3_near(
        arm_world,
        body_local.translation + body_local.rotation * (body_local.scale * arm_local.translation),
        1e-5,
        "arm world",
    );
}

// ---------------------------------------------------------------------------
// Saving
// ---------------------------------------------------------------------------

/// A world with two named nodes, `root` and its `child`.
fn root_and_child() -> (World, Entity, Entity) {
    let mut world = World::new();
    let root = world.spawn_node(LocalTransform::IDENTITY);
    world.insert_one(root, Name::from("root")).unwrap();
    let child = world.spawn_child(root, LocalTransform::IDENTITY).unwrap();
    world.insert_one(child, Name::from("child")).unwrap();
    (world, root, child)
}

#[test]
fn save_refuses_what_a_scene_file_cannot_hold_or_load_back() {
    let (mut world, root, child) = root_and_child();
    let mut library = ClipLibrary::new();
    let unnamed = world.spawn_node(LocalTransform::IDENTITY);
    let not_a_node = world.spawn((Name::from("thing"),));

    let err = |r: Result<SceneFile, SceneFileError>| {
        let e = r.expect_err("saved what a file cannot hold");
        assert_eq!(e.file(), SAVE_SOURCE);
        e
    };
    let e = err(save_scene(&world, &[root, unnamed], &library, &[]));
    assert_eq!(e.problem(), &Problem::Unnamed);
    assert_eq!(e.place().node, Some((1, None)));
    let e = err(save_scene(&world, &[not_a_node], &library, &[]));
    assert_eq!(e.problem(), &Problem::NotANode(not_a_node));
    let e = err(save_scene(&world, &[child], &library, &[]));
    assert_eq!(e.problem(), &Problem::ParentNotSaved(root));
    assert_eq!(
        e.to_string(),
        format!(
            "(save): node \"child\", field \"parent\": its parent {root:?} is not among the nodes being saved"
        )
    );
    let e = err(save_scene(&world, &[root, root], &library, &[]));
    assert_eq!(e.problem(), &Problem::DuplicateName { first: 0 });
    world.despawn(unnamed).unwrap();
    let e = err(save_scene(&world, &[unnamed], &library, &[]));
    assert_eq!(e.problem(), &Problem::NotANode(unnamed));

    world
        .insert_one(
            child,
            LocalTransform::from_translation(Vec3::new(0.0, f32::NAN, 0.0)),
        )
        .unwrap();
    let e = err(save_scene(&world, &[root, child], &library, &[]));
    assert_eq!(e.place().field.as_deref(), Some("translation"));
    assert!(matches!(
        e.problem(),
        Problem::NonFinite {
            component: Some(1),
            ..
        }
    ));
    world
        .insert_one(
            child,
            LocalTransform::from_rotation(Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)),
        )
        .unwrap();
    let e = err(save_scene(&world, &[root, child], &library, &[]));
    assert_eq!(e.problem(), &Problem::ZeroRotation);
    world.insert_one(child, LocalTransform::IDENTITY).unwrap();

    let nodes = [root, child];
    let mut save_clip = |clip: Clip, mode: ApplyMode| {
        let id = library.add(clip);
        let r = save_scene(&world, &nodes, &library, &[(id, mode)]);
        library.remove(id);
        r
    };
    let keys = [(0.0, Vec3::ZERO), (1.0, Vec3::ONE)];
    let partial = || {
        Clip::builder("partial", 1.0)
            .translation("root", Interpolation::Linear, keys)
            .build()
            .unwrap()
    };
    let stranger = Clip::builder("stranger", 1.0)
        .translation("ghost", Interpolation::Linear, keys)
        .build()
        .unwrap();
    let e = err(save_clip(stranger, ApplyMode::Relative));
    assert_eq!(e.problem(), &Problem::UnknownNode("ghost".into()));

    let id = library.add(partial());
    let e = err(save_scene(
        &world,
        &nodes,
        &library,
        &[(id, ApplyMode::Relative), (id, ApplyMode::Relative)],
    ));
    assert_eq!(e.problem(), &Problem::DuplicateAnimation { first: 0 });
    library.remove(id);
    let e = err(save_scene(
        &world,
        &nodes,
        &library,
        &[(id, ApplyMode::Relative)],
    ));
    assert_eq!(e.problem(), &Problem::UnknownClip(id));
}

/// Saves `clip` in `mode` on a two-node world (`root` and its `child`),
/// writes the text, loads it back and returns the text and the loaded clip.
fn save_and_reload(clip: Clip, mode: ApplyMode) -> (String, Clip, ApplyMode) {
    let (world, root, child) = root_and_child();
    let mut library = ClipLibrary::new();
    let id = library.add(clip);
    let saved = save_scene(&world, &[root, child], &library, &[(id, mode)]).unwrap();
    let text = saved.to_json_pretty();
    let (_, library2, scene) = load_ok(&text);
    let loaded = &scene.animations[0];
    (text, library2.get(loaded.id).unwrap().clone(), loaded.mode)
}

#[test]
fn save_writes_every_clip_the_library_can_hold_and_it_loads_back_the_same() {
    let keys = [(0.0, Vec3::ZERO), (1.0, Vec3::ONE)];
    let rotations = [(0.0, Quat::IDENTITY), (1.0, Quat::from_rotation_x(1.0))];
    let cubic = Clip::new(RawClip {
        name: "cubic".into(),
        length: 1.5,
        tracks: vec![RawTrack {
            target: "root".into(),
            translation: Some(RawChannel::cubic([
                (0.0, Vec3::ZERO, Vec3::ZERO, Vec3::new(1.0, 0.5, 0.0)),
                (1.0, Vec3::new(0.0, -2.0, 0.0), Vec3::ONE, Vec3::Z),
            ])),
            rotation: Some(RawChannel::cubic([
                (
                    0.0,
                    Quat::from_xyzw(0.1, 0.0, 0.0, 0.0),
                    Quat::IDENTITY,
                    Quat::from_xyzw(0.0, 0.2, 0.0, 0.0),
                ),
                // Not unit: its tangents are scaled with it when built.
                (
                    0.5,
                    Quat::from_xyzw(0.0, 0.0, 0.3, 0.0),
                    Quat::from_xyzw(0.0, 0.0, 2.0, 2.0),
                    Quat::from_xyzw(0.0, 0.0, 0.0, 0.1),
                ),
            ])),
            rotation_mode: RotationMode::Slerp,
            ..RawTrack::default()
        }],
        markers: vec![
            ("kick".into(), 0.25),
            ("land".into(), 1.5),
            ("kick".into(), 0.75),
        ],
        after_last_key: Some(AfterLastKey::Wrap),
    })
    .unwrap();
    let mixed = Clip::builder("mixed", 1.0)
        .translation("root", Interpolation::Linear, keys)
        .scale("child", Interpolation::Step, keys)
        .build()
        .unwrap();
    let modes = Clip::builder("modes", 1.0)
        .rotation(
            "root",
            Interpolation::Linear,
            RotationMode::Nlerp,
            rotations,
        )
        .rotation(
            "child",
            Interpolation::Spline,
            RotationMode::Slerp,
            rotations,
        )
        .build()
        .unwrap();
    let times = Clip::builder("times", 1.0)
        .translation("root", Interpolation::Linear, keys)
        .scale(
            "root",
            Interpolation::Linear,
            [(0.0, Vec3::ONE), (0.5, Vec3::ONE)],
        )
        .after_last_key(AfterLastKey::Hold)
        .build()
        .unwrap();
    let partial = Clip::builder("partial", 1.0)
        .translation("root", Interpolation::Linear, keys)
        .marker("mid", 0.5)
        .build()
        .unwrap();
    for (clip, mode) in [
        (cubic, ApplyMode::Relative),
        (mixed, ApplyMode::Relative),
        (modes, ApplyMode::Absolute),
        (times, ApplyMode::Relative),
        (partial.clone(), ApplyMode::Absolute),
        (partial, ApplyMode::Relative),
    ] {
        let (text, loaded, loaded_mode) = save_and_reload(clip.clone(), mode);
        // The same clip, bit for bit: channels, interpolations, key times,
        // values, tangents, rotation modes, markers, after-last-key rule.
        assert_eq!(loaded, clip, "{}: {text}", clip.name());
        assert_eq!(loaded_mode, mode, "{}", clip.name());
        // Partial tracks are channels: keyframes would add the others.
        assert!(!text.contains("\"keyframes\""), "{text}");
    }
}

#[test]
fn a_track_whose_channels_share_times_and_interpolation_is_saved_as_keyframes() {
    let clip = Clip::builder("walk", 1.0)
        .translation(
            "root",
            Interpolation::Spline,
            [(0.0, Vec3::ZERO), (1.0, Vec3::ONE)],
        )
        .rotation(
            "root",
            Interpolation::Spline,
            RotationMode::Slerp,
            [(0.0, Quat::IDENTITY), (1.0, Quat::from_rotation_y(1.0))],
        )
        .scale(
            "root",
            Interpolation::Spline,
            [(0.0, Vec3::ONE), (1.0, Vec3::splat(2.0))],
        )
        .build()
        .unwrap();
    let (text, loaded, _) = save_and_reload(clip.clone(), ApplyMode::Relative);
    assert_eq!(loaded, clip);
    let file = SceneFile::from_json(&text, "walk.json").unwrap();
    let animation = &file.animations[0];
    assert_eq!(animation.interpolation, InterpolationDesc::Spline);
    assert_eq!(
        animation.rotation_interpolation,
        RotationInterpolationDesc::Spherical
    );
    assert_eq!(animation.tracks[0].keyframes.len(), 2);
    assert!(!animation.tracks[0].has_channels());
}

/// Every sampled channel of `a` and `b` at every key time of either (and
/// half-way between), within `tol`.
fn assert_same_clip(a: &Clip, b: &Clip, tol: f32) {
    assert_eq!(a.name(), b.name());
    assert_eq!(a.length(), b.length());
    assert_eq!(a.tracks().len(), b.tracks().len());
    for (ta, tb) in a.tracks().iter().zip(b.tracks()) {
        assert_eq!(ta.target(), tb.target());
        assert_eq!(ta.rotation_mode(), tb.rotation_mode());
        let times = ta.translation().unwrap().times();
        assert_eq!(times, tb.translation().unwrap().times());
        let mut at: Vec<f32> = times.to_vec();
        at.extend(times.windows(2).map(|w| 0.5 * (w[0] + w[1])));
        for t in at {
            let (sa, sb) = (
                sample_track(ta, t, a.end(ApplyMode::Relative), &mut [0; 3]),
                sample_track(tb, t, b.end(ApplyMode::Relative), &mut [0; 3]),
            );
            let what = format!("clip {} track {} t={t}", a.name(), ta.target());
            assert_vec3_near(sa.translation.unwrap(), sb.translation.unwrap(), tol, &what);
            assert_quat_near(sa.rotation.unwrap(), sb.rotation.unwrap(), tol, &what);
            assert_vec3_near(sa.scale.unwrap(), sb.scale.unwrap(), tol, &what);
        }
    }
}

#[test]
fn load_save_load_round_trips_nodes_and_clips() {
    let (world, library, first) = load_ok(RICH);
    let saved = save_scene(&world, &first.nodes, &library, &first.clips()).unwrap();
    let text = saved.to_json_pretty();
    assert!(
        text.contains("\"translation\": [0.0, -0.5, 0.25]"),
        "{text}"
    );
    assert_eq!(SceneFile::from_json(&text, "saved.json").unwrap(), saved);

    // Through a file on disk.
    let path =
        std::env::temp_dir().join(format!("hecs-scene-round-trip-{}.json", std::process::id()));
    std::fs::write(&path, &text).unwrap();
    let mut world2 = World::new();
    let mut library2 = ClipLibrary::new();
    let second = load_scene_file(&path, &mut world2, &mut library2).unwrap();
    std::fs::remove_file(&path).unwrap();

    assert_eq!(first.names, second.names);
    for (&a, &b) in first.nodes.iter().zip(&second.nodes) {
        let name = |w: &World, e| w.get::<&Name>(e).unwrap().0.clone();
        assert_eq!(name(&world, a), name(&world2, b));
        let parent_name = |w: &World, e| parent_of(w, e).map(|p| name(w, p));
        assert_eq!(parent_name(&world, a), parent_name(&world2, b));
        // Bit for bit: a rotation that is already unit is kept as written.
        assert_eq!(local(&world, a), local(&world2, b));
        assert_eq!(initial(&world, a), initial(&world2, b));
        assert_eq!(inherit(&world, a), inherit(&world2, b));
    }
    let children = |w: &World, scene: &LoadedFile| -> Vec<Vec<String>> {
        let name = |e| w.get::<&Name>(e).unwrap().0.clone();
        scene
            .nodes
            .iter()
            .map(|&n| raw_children(w, n).into_iter().map(name).collect())
            .collect()
    };
    assert_eq!(children(&world, &first), children(&world2, &second));
    assert_eq!(first.animations.len(), second.animations.len());
    for (a, b) in first.animations.iter().zip(&second.animations) {
        assert_eq!((&a.name, a.mode), (&b.name, b.mode));
        let (ca, cb) = (library.get(a.id).unwrap(), library2.get(b.id).unwrap());
        // Bit for bit (no NaN can be in a clip): every key, every tangent.
        assert_eq!(ca, cb);
        assert_same_clip(ca, cb, 0.0);
    }

    // Saving again gives the same description, so the same text.
    let again = save_scene(&world2, &second.nodes, &library2, &second.clips()).unwrap();
    assert_eq!(again, saved);
    assert_eq!(again.to_json_pretty(), text);
}

#[test]
fn save_writes_the_current_local_transform_the_initial_state_and_the_fixed_yaw_axis() {
    let mut world = World::new();
    let node = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    world.insert_one(node, Name::from("n")).unwrap();
    let mut n = world.node_mut(node).unwrap();
    n.set_initial_state();
    n.set_position(Vec3::new(0.0, 0.0, 4.0)).unwrap();
    n.set_inherit_scale(false);
    n.set_fixed_yaw_axis(Some(Vec3::new(0.0, 3.0, 4.0)))
        .unwrap();
    let saved = save_scene(&world, &[node], &ClipLibrary::new(), &[]).unwrap();
    assert_eq!(
        saved.nodes,
        [NodeDesc {
            translation: [0.0, 0.0, 4.0],
            inherit_scale: false,
            initial: Some(TrsDesc {
                translation: [1.0, 0.0, 0.0],
                rotation: [0.0, 0.0, 0.0, 1.0],
                scale: [1.0, 1.0, 1.0],
            }),
            fixed_yaw_axis: Some([0.0, 0.6, 0.8]),
            ..NodeDesc::new("n")
        }]
    );
    let (world2, _, scene) = load_ok(&saved.to_json_pretty());
    let loaded = scene.nodes[0];
    assert_eq!(local(&world2, loaded).translation, Vec3::new(0.0, 0.0, 4.0));
    assert_eq!(initial(&world2, loaded).translation, Vec3::X);
    assert_eq!(
        world2.node(loaded).unwrap().fixed_yaw_axis(),
        Some(Vec3::new(0.0, 0.6, 0.8))
    );
    // Without `initial`, the initial state is the node's TRS.
    world.node_mut(node).unwrap().set_initial_state();
    let saved = save_scene(&world, &[node], &ClipLibrary::new(), &[]).unwrap();
    assert_eq!(saved.nodes[0].initial, None);
}

// ---------------------------------------------------------------------------
// No input panics
// ---------------------------------------------------------------------------

/// Loads `json` into a fresh target; a refused file must change nothing.
fn load_never_panics(json: &str) -> bool {
    let mut target = Target::new();
    let before = target.state();
    match target.load(json) {
        Ok(scene) => {
            assert_eq!(target.world.len() as usize, 1 + scene.nodes.len());
            true
        }
        Err(e) => {
            assert_eq!(target.state(), before, "{e}");
            let _ = e.to_string();
            false
        }
    }
}

#[test]
fn every_truncation_of_a_valid_file_is_refused_cleanly() {
    let cuts: Vec<usize> = (0..RICH.len())
        .filter(|&i| RICH.is_char_boundary(i))
        .collect();
    for &cut in &cuts {
        let json = &RICH[..cut];
        assert!(
            !load_never_panics(json),
            "a truncated file loaded: {json:?}"
        );
        let e = reject(json);
        assert!(e.place().line_column.is_some(), "{e}");
    }
    assert!(load_never_panics(RICH));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn no_edit_of_a_valid_file_makes_loading_panic(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..3, any::<u8>()), 1..6)
    ) {
        const ALPHABET: &[u8] = b"{}[],:\"0123456789.-e nul truefalse\\hipsnode";
        let mut bytes = RICH.as_bytes().to_vec();
        for (at, op, c) in edits {
            let i = at.index(bytes.len() + 1);
            let c = ALPHABET[c as usize % ALPHABET.len()];
            match op {
                0 if i < bytes.len() => { bytes.remove(i); }
                1 if i < bytes.len() => bytes[i] = c,
                _ => bytes.insert(i, c),
            }
        }
        let json = String::from_utf8_lossy(&bytes);
        load_never_panics(&json);
    }

    #[test]
    fn random_text_never_makes_loading_panic(text in "[{}\\[\\],:\"0-9a-z. \n\\\\-]{0,80}") {
        load_never_panics(&text);
        let _ = SceneFile::from_json(&text, "random");
    }
}

/// Hostile shapes a small file can take (docs/RELIABILITY.md): nesting far
/// deeper than any scene needs, numbers out of `f32` range, a name of a
/// megabyte, keys that hold what they claim. Each ends in a clear error,
/// or loads; none panics, overflows the stack or allocates beyond the
/// file's own size.
#[test]
fn hostile_shapes_of_a_scene_file_end_in_an_error_or_load() {
    // 100,000 nested arrays where a node list is expected: the parser's
    // recursion limit refuses it, naming a place in the file.
    let deep = format!(
        "{{\"nodes\": {}{}}}",
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    let err = reject(&deep);
    assert!(err.to_string().contains("bad.json"), "{err}");
    // The same depth inside a node's field.
    let deep_field = format!(
        "{{\"nodes\": [{{\"name\": \"a\", \"translation\": {}{}}}]}}",
        "[".repeat(50_000),
        "]".repeat(50_000)
    );
    reject(&deep_field);
    // A translation beyond f32: refused as not finite, not rounded to inf.
    let err = reject(r#"{"nodes": [{"name": "a", "translation": [1e39, 0, 0]}]}"#);
    assert!(err.to_string().contains("translation"), "{err}");
    // A name of a megabyte is a name.
    let long = "n".repeat(1 << 20);
    let (world, _, loaded) = load_ok(&format!(r#"{{"nodes": [{{"name": "{long}"}}]}}"#));
    assert_eq!(loaded.nodes.len(), 1);
    assert_eq!(world.len(), 1);
    // Unclosed input of every kind ends in an error at its end.
    for cut in [
        r#"{"nodes": [{"name": "a""#,
        r#"{"nodes": ["#,
        r#"{"nod"#,
        "{",
    ] {
        reject(cut);
    }
}
