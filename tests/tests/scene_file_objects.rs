//! Behaviour and round-trip tests of a scene-file node's attached
//! `objects` and its `auto_track` (`hecs_scene::file`, docs/SEMANTICS.md
//! §7).
//!
//! First what each field loads to (names, boxes, visibility, query masks,
//! attach order, tracking target, direction and offset, the defaults) and a
//! frame of a loaded scene (tracking, world boxes, queries); then every new
//! error with its exact problem and place, checking that a refused file
//! changed nothing; then what saving writes and refuses; last a property
//! test that load → save → load keeps objects and tracking bit for bit,
//! also after edits through the API.

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::animation::{Clip, ClipLibrary, Interpolation};
use hecs_scene::file::{
    AutoTrackDesc, BoundsDesc, LoadedFile, NodeDesc, ObjectDesc, Place, Problem, SAVE_SOURCE,
    SceneFile, SceneFileError, load_scene, save_scene,
};
use hecs_scene::{
    Aabb, AttachedTo, AutoTrack, LocalBounds, LocalTransform, Name, NodeRef, Objects, QueryFilter,
    QueryMask, Scene, SceneGraphExt, TransformCache, Visible, WorldTransform, attached_node,
    propagate_transforms, track_targets,
};
use hecs_scene_tests::{EntityState, snapshot};
use proptest::prelude::*;
use proptest::sample::Index;
use std::collections::HashMap;

// ---------------------------------------------------------------------------
// Fixtures
// ---------------------------------------------------------------------------

/// What a refused load must not change beyond [`snapshot`]: every entity's
/// name, box, flags, attachment, attached objects and tracking.
type ObjectState = (
    u64,
    Option<String>,
    Option<LocalBounds>,
    Option<Visible>,
    Option<QueryMask>,
    Option<Entity>,
    Option<Vec<Entity>>,
    Option<AutoTrack>,
);

fn object_state(world: &World) -> Vec<ObjectState> {
    let mut out: Vec<ObjectState> = world
        .iter()
        .map(|e| {
            (
                e.entity().to_bits().get(),
                e.get::<&Name>().map(|n| n.0.clone()),
                e.get::<&LocalBounds>().map(|b| *b),
                e.get::<&Visible>().map(|v| *v),
                e.get::<&QueryMask>().map(|m| *m),
                e.get::<&AttachedTo>().map(|a| a.get()),
                e.get::<&Objects>().map(|o| o.as_slice().to_vec()),
                e.get::<&AutoTrack>().map(|t| *t),
            )
        })
        .collect();
    out.sort_by_key(|s| s.0);
    out
}

/// A world that already holds two nodes, one tracking the other, with an
/// object named `crate`, and a library that already holds a clip, so that
/// "unchanged" means something.
fn target() -> (World, ClipLibrary) {
    let mut world = World::new();
    let hips = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    world.insert_one(hips, Name::from("hips")).unwrap();
    let camera = world.spawn_node(LocalTransform::IDENTITY);
    world
        .node_mut(camera)
        .unwrap()
        .set_auto_tracking(Some(hips), Vec3::NEG_Z, Vec3::ZERO)
        .unwrap();
    let object = world.spawn((
        Name::from("crate"),
        LocalBounds(Aabb::new(-Vec3::ONE, Vec3::ONE).unwrap()),
    ));
    world.attach_object(hips, object).unwrap();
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
    type State = (Vec<EntityState>, Vec<ObjectState>, usize);
    let state = |w: &World, l: &ClipLibrary| -> State { (snapshot(w), object_state(w), l.len()) };
    let before = state(&world, &library);
    let Err(err) = load_scene(json, "bad.json", &mut world, &mut library) else {
        panic!("accepted an invalid file:\n{json}");
    };
    assert_eq!(
        state(&world, &library),
        before,
        "a refused file changed something:\n{json}"
    );
    assert_eq!(err.file(), "bad.json");
    err
}

fn load_ok(json: &str) -> (World, LoadedFile) {
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    let scene = load_scene(json, "ok.json", &mut world, &mut library)
        .unwrap_or_else(|e| panic!("refused a valid file: {e}\n{json}"));
    (world, scene)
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

/// Asserts a refused file's schema problem (its message starts with
/// `message`) and its place; the parser's line and column must be known.
#[track_caller]
fn assert_schema(json: &str, message: &str, place: &Place) {
    let e = reject(json);
    assert!(
        matches!(e.problem(), Problem::Schema(m) if m.starts_with(message)),
        "{e}"
    );
    assert!(e.place().line_column.is_some(), "{e}");
    let mut got = e.place().clone();
    got.line_column = None;
    assert_eq!(&got, place, "{e}");
}

/// A file with the root `hips` (object `pelvis`) and its child `arm`
/// whose fields after `"parent": "hips",` are `arm`.
fn with_arm(arm: &str) -> String {
    format!(
        r#"{{ "nodes": [
  {{ "name": "hips", "objects": [ {{ "name": "pelvis" }} ] }},
  {{ "name": "arm", "parent": "hips", {arm} }}
] }}"#
    )
}

/// The place of node `arm` (node 1), at `field`.
fn arm(field: Option<&str>) -> Place {
    let mut place = Place::default();
    place.node = Some((1, Some("arm".into())));
    place.field = field.map(str::to_owned);
    place
}

/// The place of object `k` (`name`) of node `arm`, at `field`.
fn arm_object(k: usize, name: Option<&str>, field: Option<&str>) -> Place {
    let mut place = arm(field);
    place.object = Some((k, name.map(str::to_owned)));
    place
}

fn non_finite(component: usize, value: f32) -> Problem {
    Problem::NonFinite {
        component: Some(component),
        value,
    }
}

fn bits<const N: usize>(v: [f32; N]) -> [u32; N] {
    v.map(f32::to_bits)
}

fn vbits(v: Vec3) -> [u32; 3] {
    bits(v.to_array())
}

fn node_ref(world: &World, e: Entity) -> NodeRef<'_> {
    world.node(e).unwrap()
}

// ---------------------------------------------------------------------------
// What the fields load to
// ---------------------------------------------------------------------------

const SHELF: &str = r#"{ "nodes": [
  { "name": "shelf", "objects": [
    { "name": "crate", "bounds": { "min": [-1, -2, -3], "max": [1, 2, 3] }, "visible": false, "query_mask": 4 },
    { "name": "lamp" },
    { "name": "shelf", "bounds": { "min": [0.5, 0.5, 0.5], "max": [0.5, 0.5, 0.5] } } ] },
  { "name": "wall" },
  { "name": "door", "parent": "wall", "objects": [ { "name": "handle", "query_mask": 0 } ] }
] }"#;

#[test]
fn objects_load_as_attached_entities_in_list_order_with_their_fields() {
    let (world, scene) = load_ok(SHELF);
    let [shelf, wall, door] = [0, 1, 2].map(|i| scene.nodes[i]);
    // File order: node by node, each node's objects in list order.
    assert_eq!(scene.object_names, ["crate", "lamp", "shelf", "handle"]);
    assert_eq!(scene.objects.len(), 4);
    let [krate, lamp, shelf_object, handle] = [0, 1, 2, 3].map(|k| scene.objects[k]);
    assert_eq!(
        node_ref(&world, shelf).objects(),
        [krate, lamp, shelf_object]
    );
    assert_eq!(node_ref(&world, wall).objects(), Vec::<Entity>::new());
    assert_eq!(node_ref(&world, door).objects(), [handle]);
    for (&o, node) in scene.objects.iter().zip([shelf, shelf, shelf, door]) {
        assert_eq!(attached_node(&world, o), Some(node));
        // Objects are not nodes.
        assert!(world.get::<&LocalTransform>(o).is_err());
        assert!(world.get::<&WorldTransform>(o).is_err());
    }
    for (name, &o) in scene.object_names.iter().zip(&scene.objects) {
        assert_eq!(world.get::<&Name>(o).unwrap().as_str(), name);
        assert_eq!(scene.object(name), Some(o));
    }
    assert_eq!(scene.object("wall"), None);
    // An object may have the name of a node; the node keeps its name.
    assert_eq!(scene.node("shelf"), Some(shelf));
    assert_eq!(
        node_ref(&world, shelf).object_named("shelf"),
        Some(shelf_object)
    );

    let bounds = |o: Entity| world.get::<&LocalBounds>(o).ok().map(|b| b.0);
    let flags = |o: Entity| {
        (
            world.get::<&Visible>(o).unwrap().0,
            world.get::<&QueryMask>(o).unwrap().0,
        )
    };
    assert_eq!(
        bounds(krate),
        Some(Aabb::new(Vec3::new(-1.0, -2.0, -3.0), Vec3::new(1.0, 2.0, 3.0)).unwrap())
    );
    assert_eq!(flags(krate), (false, 4));
    // Defaults: no box, visible, every query bit.
    assert_eq!(bounds(lamp), None);
    assert_eq!(flags(lamp), (true, u32::MAX));
    // A point is a box.
    assert_eq!(bounds(shelf_object).unwrap().min(), Vec3::splat(0.5));
    assert_eq!(flags(handle), (true, 0));
}

const TRACKING: &str = r#"{ "nodes": [
  { "name": "camera", "translation": [0, 0, 5],
    "auto_track": { "target": "ship", "local_direction": [0, 0, -2], "offset": [0, 1, 0] } },
  { "name": "spot", "auto_track": { "target": "ship" } },
  { "name": "eye", "auto_track": { "target": "camera", "local_direction": [0.6, 0.8, 0] } },
  { "name": "ship", "translation": [10, 0, 0] }
] }"#;

#[test]
fn auto_track_loads_to_its_target_direction_and_offset_with_defaults() {
    let (world, scene) = load_ok(TRACKING);
    let node = |name| scene.node(name).unwrap();
    let track = |name| *world.get::<&AutoTrack>(node(name)).unwrap();
    // A target later in the file; the direction normalised.
    let camera = track("camera");
    assert_eq!(camera.target(), node("ship"));
    assert_eq!(camera.local_direction(), Vec3::NEG_Z);
    assert_eq!(camera.offset(), Vec3::Y);
    // Left out: −Z and no offset.
    let spot = track("spot");
    assert_eq!(spot.target(), node("ship"));
    assert_eq!(vbits(spot.local_direction()), vbits(Vec3::NEG_Z));
    assert_eq!(vbits(spot.offset()), vbits(Vec3::ZERO));
    // A unit direction is kept bit for bit.
    let eye = track("eye");
    assert_eq!(eye.target(), node("camera"));
    assert_eq!(
        vbits(eye.local_direction()),
        bits([0.6f32, 0.8, 0.0]),
        "{:?}",
        eye.local_direction()
    );
    assert!(world.get::<&AutoTrack>(node("ship")).is_err());
    // Nothing turned yet: tracking runs with the frame.
    assert_eq!(
        world
            .get::<&LocalTransform>(node("camera"))
            .unwrap()
            .rotation,
        Quat::IDENTITY
    );
}

#[test]
fn a_loaded_scene_tracks_bounds_and_answers_queries_in_its_first_frame() {
    let json = r#"{ "nodes": [
      { "name": "camera", "auto_track": { "target": "ship" },
        "objects": [ { "name": "lens", "bounds": { "min": [-0.1, -0.1, -0.5], "max": [0.1, 0.1, 0] } } ] },
      { "name": "ship", "translation": [10, 0, 0], "objects": [
        { "name": "hull", "bounds": { "min": [-2, -1, -1], "max": [2, 1, 1] }, "query_mask": 1 },
        { "name": "sail", "bounds": { "min": [-1, 1, -0.1], "max": [1, 4, 0.1] }, "visible": false, "query_mask": 2 },
        { "name": "flag" } ] }
    ] }"#;
    let mut world = World::new();
    let mut scene = Scene::new();
    let loaded = load_scene(json, "ship.json", &mut world, &mut scene.clips).unwrap();
    let report = scene.update(&mut world, 0.0);
    assert_eq!(report.tracking.tracked, 1);
    let camera = loaded.node("camera").unwrap();
    let forward = world.get::<&WorldTransform>(camera).unwrap().rotation * Vec3::NEG_Z;
    assert!(forward.abs_diff_eq(Vec3::X, 1e-6), "{forward}");
    // The lens turned with the camera in the same frame: it now lies along +X.
    let lens = scene
        .bounds()
        .object_bounds(loaded.object("lens").unwrap())
        .unwrap();
    assert!(lens.max().x > 0.4 && lens.min().x > -0.01, "{lens}");
    let hull = scene
        .bounds()
        .object_bounds(loaded.object("hull").unwrap())
        .unwrap();
    assert!(
        hull.min().abs_diff_eq(Vec3::new(8.0, -1.0, -1.0), 1e-6),
        "{hull}"
    );
    // The flag has no box: never a hit.
    assert_eq!(
        scene.bounds().object_bounds(loaded.object("flag").unwrap()),
        None
    );

    let around_ship = Aabb::new(Vec3::new(5.0, -5.0, -5.0), Vec3::new(15.0, 5.0, 5.0)).unwrap();
    let hits = |filter| {
        let mut out = Vec::new();
        scene.bounds().query_box(&around_ship, filter, &mut out);
        out.iter().map(|h| h.object).collect::<Vec<_>>()
    };
    let [hull, sail] = ["hull", "sail"].map(|n| loaded.object(n).unwrap());
    assert_eq!(hits(QueryFilter::ALL), [hull, sail]);
    assert_eq!(hits(QueryFilter::with_mask(2)), [sail]);
    let visible = QueryFilter {
        visible_only: true,
        ..QueryFilter::ALL
    };
    assert_eq!(hits(visible), [hull]);
}

#[test]
fn null_objects_fields_and_tracking_are_left_out_and_files_without_them_load_as_before() {
    let (world, scene) = load_ok(
        r#"{ "nodes": [ { "name": "a", "auto_track": null, "objects": [ { "name": "o", "bounds": null } ] } ] }"#,
    );
    assert!(world.get::<&AutoTrack>(scene.nodes[0]).is_err());
    assert!(world.get::<&LocalBounds>(scene.objects[0]).is_err());
    let (world, scene) = load_ok(r#"{ "nodes": [ { "name": "a" }, { "name": "b" } ] }"#);
    assert!(scene.objects.is_empty() && scene.object_names.is_empty());
    assert_eq!(world.len(), 2);
    assert_eq!(
        node_ref(&world, scene.nodes[0]).objects(),
        Vec::<Entity>::new()
    );
}

// ---------------------------------------------------------------------------
// Every new error and its place
// ---------------------------------------------------------------------------

#[test]
fn every_object_error_is_refused_with_its_problem_and_place_and_nothing_changes() {
    // Two objects of one node with one name: the second is at fault.
    assert_refused(
        &with_arm(r#""objects": [ { "name": "a" }, { "name": "a" } ]"#),
        &Problem::DuplicateObject { node: 1, object: 0 },
        &arm_object(1, Some("a"), Some("objects.name")),
    );
    // Object names are unique in the whole file.
    assert_refused(
        &with_arm(r#""objects": [ { "name": "b" }, { "name": "pelvis" } ]"#),
        &Problem::DuplicateObject { node: 0, object: 0 },
        &arm_object(1, Some("pelvis"), Some("objects.name")),
    );
    assert_eq!(
        reject(&with_arm(r#""objects": [ { "name": "pelvis" } ]"#)).to_string(),
        r#"bad.json: node "arm", object 0 "pelvis", field "objects.name": object 0 of node 0 has the same name"#
    );
    // min > max on an axis.
    let inverted = r#""objects": [ { "name": "a" }, { "name": "b", "bounds": { "min": [0, 2, 0], "max": [1, 1, 1] } } ]"#;
    assert_refused(
        &with_arm(inverted),
        &Problem::InvertedBounds {
            axis: 1,
            min: 2.0,
            max: 1.0,
        },
        &arm_object(1, Some("b"), Some("objects.bounds")),
    );
    assert_eq!(
        reject(&with_arm(inverted)).to_string(),
        r#"bad.json: node "arm", object 1 "b", field "objects.bounds": min 2.0 exceeds max 1.0 on the y axis"#
    );
    assert_refused(
        &with_arm(
            r#""objects": [ { "name": "a", "bounds": { "min": [0, 0, 1], "max": [0, 0, -0.0] } } ]"#,
        ),
        &Problem::InvertedBounds {
            axis: 2,
            min: 1.0,
            max: -0.0,
        },
        &arm_object(0, Some("a"), Some("objects.bounds")),
    );
    // Non-finite corners (JSON numbers too large for an f32).
    assert_refused(
        &with_arm(
            r#""objects": [ { "name": "a", "bounds": { "min": [0, 1e39, 0], "max": [1, 1, 1] } } ]"#,
        ),
        &non_finite(1, f32::INFINITY),
        &arm_object(0, Some("a"), Some("objects.bounds.min")),
    );
    assert_refused(
        &with_arm(
            r#""objects": [ { "name": "a", "bounds": { "min": [0, 0, 0], "max": [1, 1, -1e39] } } ]"#,
        ),
        &non_finite(2, f32::NEG_INFINITY),
        &arm_object(0, Some("a"), Some("objects.bounds.max")),
    );
    // A fault of the node's own fields comes first.
    assert_refused(
        &with_arm(r#""rotation": [0, 0, 0, 0], "objects": [ { "name": "pelvis" } ]"#),
        &Problem::ZeroRotation,
        &arm(Some("rotation")),
    );
    // An earlier node's object before a later node's fault.
    assert_refused(
        r#"{ "nodes": [ { "name": "a", "objects": [ { "name": "x", "bounds": { "min": [1, 0, 0], "max": [0, 0, 0] } } ] },
                        { "name": "b", "rotation": [0, 0, 0, 0] } ] }"#,
        &Problem::InvertedBounds {
            axis: 0,
            min: 1.0,
            max: 0.0,
        },
        &{
            let mut place = Place::default();
            place.node = Some((0, Some("a".into())));
            place.object = Some((0, Some("x".into())));
            place.field = Some("objects.bounds".into());
            place
        },
    );
}

#[test]
fn every_tracking_error_is_refused_with_its_problem_and_place_and_nothing_changes() {
    assert_refused(
        &with_arm(r#""auto_track": { "target": "nobody" }"#),
        &Problem::UnknownTarget("nobody".into()),
        &arm(Some("auto_track.target")),
    );
    assert_eq!(
        reject(&with_arm(r#""auto_track": { "target": "nobody" }"#)).to_string(),
        r#"bad.json: node "arm", field "auto_track.target": unknown target "nobody""#
    );
    // An object's name is not a node's.
    assert_refused(
        &with_arm(r#""auto_track": { "target": "pelvis" }"#),
        &Problem::UnknownTarget("pelvis".into()),
        &arm(Some("auto_track.target")),
    );
    assert_refused(
        &with_arm(r#""auto_track": { "target": "arm" }"#),
        &Problem::TracksItself,
        &arm(Some("auto_track.target")),
    );
    assert_eq!(
        reject(&with_arm(r#""auto_track": { "target": "arm" }"#)).to_string(),
        r#"bad.json: node "arm", field "auto_track.target": a node cannot track itself"#
    );
    for zero in ["[0, 0, 0]", "[0, -0.0, 0]"] {
        assert_refused(
            &with_arm(&format!(
                r#""auto_track": {{ "target": "hips", "local_direction": {zero} }}"#
            )),
            &Problem::ZeroAxis,
            &arm(Some("auto_track.local_direction")),
        );
    }
    assert_refused(
        &with_arm(r#""auto_track": { "target": "hips", "local_direction": [1e39, 0, 0] }"#),
        &non_finite(0, f32::INFINITY),
        &arm(Some("auto_track.local_direction")),
    );
    assert_refused(
        &with_arm(r#""auto_track": { "target": "hips", "offset": [0, 0, -1e39] }"#),
        &non_finite(2, f32::NEG_INFINITY),
        &arm(Some("auto_track.offset")),
    );
    // The target first, then the direction, then the offset.
    assert_refused(
        &with_arm(
            r#""auto_track": { "target": "arm", "local_direction": [0, 0, 0], "offset": [1e39, 0, 0] }"#,
        ),
        &Problem::TracksItself,
        &arm(Some("auto_track.target")),
    );
    // The node's objects come before its tracking.
    assert_refused(
        &with_arm(r#""objects": [ { "name": "pelvis" } ], "auto_track": { "target": "x" }"#),
        &Problem::DuplicateObject { node: 0, object: 0 },
        &arm_object(0, Some("pelvis"), Some("objects.name")),
    );
}

const ARRAY_FOR_OBJECT: &str = "invalid type: array, expected an object";

#[test]
fn unknown_fields_wrong_types_and_misplaced_containers_are_schema_errors_at_their_place() {
    // Typos are unknown fields, in an object, its box and a tracking.
    assert_schema(
        &with_arm(r#""objects": [ { "name": "a", "visble": false } ]"#),
        "unknown field `visble`, expected one of `name`, `bounds`, `visible`, `query_mask`",
        &arm_object(0, Some("a"), Some("objects.visble")),
    );
    // The name after the typo is still found.
    assert_schema(
        &with_arm(r#""objects": [ { "name": "a" }, { "colour": 1, "name": "b" } ]"#),
        "unknown field `colour`",
        &arm_object(1, Some("b"), Some("objects.colour")),
    );
    assert_schema(
        &with_arm(
            r#""objects": [ { "name": "a", "bounds": { "min": [0, 0, 0], "mx": [1, 1, 1] } } ]"#,
        ),
        "unknown field `mx`, expected `min` or `max`",
        &arm_object(0, Some("a"), Some("objects.bounds.mx")),
    );
    assert_schema(
        &with_arm(r#""auto_track": { "target": "hips", "offest": [0, 0, 0] }"#),
        "unknown field `offest`, expected one of `target`, `local_direction`, `offset`",
        &arm(Some("auto_track.offest")),
    );
    assert_schema(
        &with_arm(r#""objcts": []"#),
        "unknown field `objcts`",
        &arm(Some("objcts")),
    );
    // Missing fields.
    assert_schema(
        &with_arm(r#""objects": [ { "visible": false } ]"#),
        "missing field `name`",
        &arm_object(0, None, None),
    );
    assert_schema(
        &with_arm(r#""objects": [ { "name": "a", "bounds": { "min": [0, 0, 0] } } ]"#),
        "missing field `max`",
        &arm_object(0, Some("a"), Some("objects.bounds")),
    );
    assert_schema(
        &with_arm(r#""auto_track": { "offset": [0, 0, 0] }"#),
        "missing field `target`",
        &arm(Some("auto_track")),
    );
    // Wrong types and values.
    for (mask, message) in [
        ("-1", "invalid value: integer `-1`, expected u32"),
        (
            "4294967296",
            "invalid value: integer `4294967296`, expected u32",
        ),
        ("1.5", "invalid type: floating point `1.5`, expected u32"),
        (r#""all""#, r#"invalid type: string "all", expected u32"#),
    ] {
        assert_schema(
            &with_arm(&format!(
                r#""objects": [ {{ "name": "a", "query_mask": {mask} }} ]"#
            )),
            message,
            &arm_object(0, Some("a"), Some("objects.query_mask")),
        );
    }
    assert_schema(
        &with_arm(r#""objects": [ { "name": "a", "visible": "yes" } ]"#),
        r#"invalid type: string "yes", expected a boolean"#,
        &arm_object(0, Some("a"), Some("objects.visible")),
    );
    assert_schema(
        &with_arm(r#""auto_track": { "target": 3 }"#),
        "invalid type: integer `3`, expected a string",
        &arm(Some("auto_track.target")),
    );
    assert_schema(
        &with_arm(r#""auto_track": "hips""#),
        r#"invalid type: string "hips", expected struct AutoTrackDesc"#,
        &arm(Some("auto_track")),
    );
    assert_schema(
        &with_arm(r#""objects": { "name": "a" }"#),
        "invalid type: map, expected a sequence",
        &arm(Some("objects")),
    );
    // Arrays of the wrong length.
    assert_schema(
        &with_arm(
            r#""objects": [ { "name": "a", "bounds": { "min": [0, 0, 0, 0], "max": [1, 1, 1] } } ]"#,
        ),
        "expected an array of 3 numbers, found more",
        &arm_object(0, Some("a"), Some("objects.bounds.min")),
    );
    assert_schema(
        &with_arm(r#""auto_track": { "target": "hips", "local_direction": [0, 0, -1, 0] }"#),
        "expected an array of 3 numbers, found more",
        &arm(Some("auto_track.local_direction")),
    );
    assert_schema(
        &with_arm(r#""auto_track": { "target": "hips", "offset": [0, 0] }"#),
        "invalid length 2, expected an array of length 3",
        &arm(Some("auto_track.offset")),
    );
    // An array where an object belongs (serde would read a struct from
    // its fields in order) is refused at its place, whatever follows.
    assert_schema(
        &with_arm(r#""objects": [ ["a", null, true, 1] ]"#),
        ARRAY_FOR_OBJECT,
        &arm_object(0, None, None),
    );
    assert_schema(
        &with_arm(r#""objects": [ { "name": "a" }, ["b"] ]"#),
        ARRAY_FOR_OBJECT,
        &arm_object(1, None, None),
    );
    for bounds in [
        "[[0, 0, 0], [1, 1, 1]]",
        "[[1, 0, 0], [0, 0, 0]]",
        "[]",
        "[1, 2]",
    ] {
        assert_schema(
            &with_arm(&format!(
                r#""objects": [ {{ "name": "a", "bounds": {bounds} }} ]"#
            )),
            ARRAY_FOR_OBJECT,
            &arm_object(0, Some("a"), Some("objects.bounds")),
        );
    }
    for track in [r#"["hips", [0, 0, -1], [0, 0, 0]]"#, r#"["nobody"]"#, "[]"] {
        assert_schema(
            &with_arm(&format!(r#""auto_track": {track}"#)),
            ARRAY_FOR_OBJECT,
            &arm(Some("auto_track")),
        );
    }
}

// ---------------------------------------------------------------------------
// Saving
// ---------------------------------------------------------------------------

/// Saves `nodes` of `world` (no clips).
fn save(world: &World, nodes: &[Entity]) -> Result<SceneFile, SceneFileError> {
    save_scene(world, nodes, &ClipLibrary::new(), &[])
}

/// Asserts that saving `nodes` is refused with `problem` at `place`.
#[track_caller]
fn assert_save_refused(world: &World, nodes: &[Entity], problem: &Problem, place: &Place) {
    let e = save(world, nodes).unwrap_err();
    assert_eq!(e.file(), SAVE_SOURCE);
    assert_eq!(e.problem(), problem, "{e}");
    assert_eq!(e.place(), place, "{e}");
}

fn named_node(world: &mut World, name: &str, at: Vec3) -> Entity {
    let n = world.spawn_node(LocalTransform::from_translation(at));
    world.insert_one(n, Name::from(name)).unwrap();
    n
}

#[test]
fn save_writes_objects_and_tracking_leaving_out_default_flags() {
    let mut world = World::new();
    let a = named_node(&mut world, "a", Vec3::ZERO);
    let b = named_node(&mut world, "b", Vec3::X);
    let boxed = world.spawn((
        Name::from("boxed"),
        LocalBounds(Aabb::new(Vec3::new(-0.0, -1.0, 0.25), Vec3::new(0.0, 1.0, 0.5)).unwrap()),
    ));
    let hidden = world.spawn((Name::from("hidden"), Visible(false), QueryMask(6)));
    // No Visible or QueryMask yet: attaching gives the defaults.
    let plain = world.spawn((Name::from("a"),));
    for o in [boxed, hidden, plain] {
        world.attach_object(a, o).unwrap();
    }
    let direction = Vec3::new(1.0, 2.0, -2.0);
    world
        .node_mut(a)
        .unwrap()
        .set_auto_tracking(Some(b), direction, Vec3::new(0.0, -0.0, 3.5))
        .unwrap();
    let stored = world.get::<&AutoTrack>(a).unwrap().local_direction();

    let saved = save(&world, &[a, b]).unwrap();
    let mut expected = NodeDesc::new("a");
    expected.objects = vec![
        ObjectDesc {
            bounds: Some(BoundsDesc {
                min: [-0.0, -1.0, 0.25],
                max: [0.0, 1.0, 0.5],
            }),
            ..ObjectDesc::new("boxed")
        },
        ObjectDesc {
            visible: false,
            query_mask: 6,
            ..ObjectDesc::new("hidden")
        },
        ObjectDesc::new("a"),
    ];
    expected.auto_track = Some(AutoTrackDesc {
        local_direction: stored.to_array(),
        offset: [0.0, -0.0, 3.5],
        ..AutoTrackDesc::new("b")
    });
    assert_eq!(saved.nodes[0], expected);
    assert_eq!(saved.nodes[1].objects, []);
    assert_eq!(saved.nodes[1].auto_track, None);
    let text = saved.to_json_pretty();
    assert_eq!(text.matches("\"visible\"").count(), 1, "{text}");
    assert_eq!(text.matches("\"query_mask\"").count(), 1, "{text}");
    assert!(text.contains(r#""min": [-0.0, -1.0, 0.25]"#), "{text}");
    assert!(text.contains(r#""target": "b""#), "{text}");
    // No objects, no tracking: nothing is written for them.
    let only_b = SceneFile {
        nodes: vec![saved.nodes[1].clone()],
        animations: Vec::new(),
    }
    .to_json_pretty();
    assert!(
        !only_b.contains("objects") && !only_b.contains("auto_track"),
        "{only_b}"
    );

    // And it loads back to the same components, bit for bit.
    let (world2, scene) = load_ok(&text);
    let a2 = scene.nodes[0];
    let objects = node_ref(&world2, a2).objects();
    assert_eq!(objects, scene.objects);
    assert_eq!(scene.object_names, ["boxed", "hidden", "a"]);
    let b1 = world.get::<&LocalBounds>(boxed).unwrap().0;
    let b2 = world2.get::<&LocalBounds>(objects[0]).unwrap().0;
    assert_eq!(
        (vbits(b1.min()), vbits(b1.max())),
        (vbits(b2.min()), vbits(b2.max()))
    );
    assert!(!world2.get::<&Visible>(objects[1]).unwrap().0);
    assert_eq!(world2.get::<&QueryMask>(objects[1]).unwrap().0, 6);
    let t = *world2.get::<&AutoTrack>(a2).unwrap();
    assert_eq!(t.target(), scene.nodes[1]);
    assert_eq!(vbits(t.local_direction()), vbits(stored));
    assert_eq!(vbits(t.offset()), bits([0.0, -0.0, 3.5]));
}

#[test]
fn save_writes_only_the_objects_still_attached_to_the_node() {
    let mut world = World::new();
    let a = named_node(&mut world, "a", Vec3::ZERO);
    let [gone, detached, kept] =
        ["gone", "detached", "kept"].map(|n| world.spawn((Name::from(n),)));
    for o in [gone, detached, kept] {
        world.attach_object(a, o).unwrap();
    }
    // Despawned behind the graph's back: a stale entry of `Objects`.
    world.despawn(gone).unwrap();
    world.detach_object(detached).unwrap();
    let saved = save(&world, &[a]).unwrap();
    assert_eq!(saved.nodes[0].objects, [ObjectDesc::new("kept")]);
    // An object of a node that is not saved is not written, and is no error.
    let b = named_node(&mut world, "b", Vec3::ZERO);
    let other = world.spawn((Name::from("other"),));
    world.attach_object(b, other).unwrap();
    let saved = save(&world, &[a]).unwrap();
    assert_eq!(saved.nodes.len(), 1);
}

#[test]
fn save_refuses_objects_and_tracking_a_scene_file_cannot_hold() {
    let mut world = World::new();
    let a = named_node(&mut world, "a", Vec3::ZERO);
    let b = named_node(&mut world, "b", Vec3::X);
    let place = |i: usize, node: &str, object: Option<(usize, Option<&str>)>, field: &str| {
        let mut place = Place::default();
        place.node = Some((i, Some(node.into())));
        place.object = object.map(|(k, n)| (k, n.map(str::to_owned)));
        place.field = Some(field.into());
        place
    };

    // An object without a name.
    let named = world.spawn((Name::from("lamp"),));
    let unnamed = world.spawn((Visible(false),));
    world.attach_object(b, named).unwrap();
    world.attach_object(b, unnamed).unwrap();
    assert_save_refused(
        &world,
        &[a, b],
        &Problem::UnnamedObject(unnamed),
        &place(1, "b", Some((1, None)), "objects.name"),
    );
    let e = save(&world, &[a, b]).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "(save): node \"b\", object 1, field \"objects.name\": object {unnamed:?} has no Name component (every object of a scene file is named)"
        )
    );
    world.insert_one(unnamed, Name::from("glow")).unwrap();
    assert!(save(&world, &[a, b]).is_ok());

    // Two objects with one name, on two nodes.
    let twin = world.spawn((Name::from("glow"),));
    world.attach_object(a, twin).unwrap();
    assert_save_refused(
        &world,
        &[a, b],
        &Problem::DuplicateObject { node: 0, object: 0 },
        &place(1, "b", Some((1, Some("glow"))), "objects.name"),
    );
    // Saving only one of them is fine.
    assert!(save(&world, &[b]).is_ok());
    world.detach_object(twin).unwrap();

    // A target that is not saved, or is gone.
    world
        .node_mut(a)
        .unwrap()
        .set_auto_tracking(Some(b), Vec3::NEG_Z, Vec3::ZERO)
        .unwrap();
    assert!(save(&world, &[a, b]).is_ok());
    assert_save_refused(
        &world,
        &[a],
        &Problem::TargetNotSaved(b),
        &place(0, "a", None, "auto_track.target"),
    );
    assert_eq!(
        save(&world, &[a]).unwrap_err().to_string(),
        format!(
            "(save): node \"a\", field \"auto_track.target\": its target {b:?} is not among the nodes being saved"
        )
    );
    let c = named_node(&mut world, "c", Vec3::Y);
    world
        .node_mut(c)
        .unwrap()
        .set_auto_tracking(Some(b), Vec3::NEG_Z, Vec3::ZERO)
        .unwrap();
    world.despawn_node(b).unwrap();
    assert_save_refused(
        &world,
        &[a, c],
        &Problem::TargetNotSaved(b),
        &place(0, "a", None, "auto_track.target"),
    );

    // A tracking copied onto its own target tracks itself.
    let mut world = World::new();
    let a = named_node(&mut world, "a", Vec3::ZERO);
    let b = named_node(&mut world, "b", Vec3::X);
    world
        .node_mut(a)
        .unwrap()
        .set_auto_tracking(Some(b), Vec3::NEG_Z, Vec3::ZERO)
        .unwrap();
    let copied = *world.get::<&AutoTrack>(a).unwrap();
    world.insert_one(b, copied).unwrap();
    assert_save_refused(
        &world,
        &[a, b],
        &Problem::TracksItself,
        &place(1, "b", None, "auto_track.target"),
    );
}

// ---------------------------------------------------------------------------
// The round trip
// ---------------------------------------------------------------------------

/// One object as the round trip keeps it: name, box bits, visible, mask.
type ObjectBits = (Option<String>, Option<([u32; 3], [u32; 3])>, bool, u32);

/// A node's tracking as the round trip keeps it: target (index in the
/// node list), direction and offset bits.
type TrackBits = (Option<usize>, [u32; 3], [u32; 3]);

/// Per node (in list order): its attached objects in attach order and its
/// tracking; every object must name its node back.
fn describe(world: &World, nodes: &[Entity]) -> Vec<(Vec<ObjectBits>, Option<TrackBits>)> {
    let index: HashMap<Entity, usize> = nodes.iter().enumerate().map(|(i, &e)| (e, i)).collect();
    nodes
        .iter()
        .map(|&n| {
            let objects = node_ref(world, n)
                .objects()
                .into_iter()
                .map(|o| {
                    assert_eq!(attached_node(world, o), Some(n));
                    (
                        world.get::<&Name>(o).ok().map(|x| x.0.clone()),
                        (world.get::<&LocalBounds>(o).ok())
                            .map(|b| (vbits(b.0.min()), vbits(b.0.max()))),
                        world.get::<&Visible>(o).unwrap().0,
                        world.get::<&QueryMask>(o).unwrap().0,
                    )
                })
                .collect();
            let track = world.get::<&AutoTrack>(n).ok().map(|t| {
                (
                    index.get(&t.target()).copied(),
                    vbits(t.local_direction()),
                    vbits(t.offset()),
                )
            });
            (objects, track)
        })
        .collect()
}

/// A finite number: mostly moderate, sometimes zero, negative zero, tiny,
/// subnormal or large.
fn number() -> impl Strategy<Value = f32> + Clone {
    prop_oneof![
        8 => -100.0f32..100.0,
        1 => Just(0.0f32),
        1 => Just(-0.0f32),
        1 => prop::sample::select(vec![
            1e-7f32, -3.5e-38, 1e-40, 1e-45, 0.1, 1.0 / 3.0, 123_456.79, -1e20, f32::MAX, f32::MIN,
        ]),
    ]
}

fn vec3() -> impl Strategy<Value = [f32; 3]> + Clone {
    [number(), number(), number()]
}

/// A non-zero direction: a unit one (normalised as glam does), a raw one,
/// or tiny or huge.
fn direction() -> impl Strategy<Value = [f32; 3]> + Clone {
    prop_oneof![
        [-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0]
            .prop_map(|v| { (Vec3::from_array(v).try_normalize().unwrap_or(Vec3::Y)).to_array() }),
        vec3().prop_map(|v| if v.iter().all(|c| c.abs() < 1e-3) {
            [0.0, -3.0, 4.0]
        } else {
            v
        }),
        Just([1e-30f32, 0.0, -1e-30]),
        Just([f32::MAX, f32::MAX, 0.0]),
    ]
}

/// A box: two random corners, sorted per axis (`-0.0` before `0.0`), or a
/// point.
fn bounds() -> impl Strategy<Value = BoundsDesc> {
    (vec3(), vec3(), any::<bool>()).prop_map(|(a, b, point)| {
        let b = if point { a } else { b };
        let lo = |x: f32, y: f32| if x <= y { x } else { y };
        let hi = |x: f32, y: f32| if x <= y { y } else { x };
        BoundsDesc {
            min: [0, 1, 2].map(|i| lo(a[i], b[i])),
            max: [0, 1, 2].map(|i| hi(a[i], b[i])),
        }
    })
}

fn mask() -> impl Strategy<Value = u32> {
    prop_oneof![Just(u32::MAX), Just(0u32), any::<u32>()]
}

#[derive(Clone, Debug)]
struct ObjectSpec {
    bounds: Option<BoundsDesc>,
    visible: bool,
    query_mask: u32,
}

fn object_spec() -> impl Strategy<Value = ObjectSpec> {
    (proptest::option::of(bounds()), any::<bool>(), mask()).prop_map(
        |(bounds, visible, query_mask)| ObjectSpec {
            bounds,
            visible,
            query_mask,
        },
    )
}

#[derive(Clone, Debug)]
struct TrackSpec {
    target: Index,
    /// `None`: left out (the default).
    local_direction: Option<[f32; 3]>,
    offset: Option<[f32; 3]>,
}

#[derive(Clone, Debug)]
struct NodeSpec {
    /// The parent among the nodes before it.
    parent: Option<Index>,
    /// The first object takes the node's name.
    named_like_node: bool,
    objects: Vec<ObjectSpec>,
    track: Option<TrackSpec>,
}

fn node_spec() -> impl Strategy<Value = NodeSpec> {
    let track = (
        any::<Index>(),
        proptest::option::of(direction()),
        proptest::option::of(vec3()),
    )
        .prop_map(|(target, local_direction, offset)| TrackSpec {
            target,
            local_direction,
            offset,
        });
    (
        proptest::option::weighted(0.6, any::<Index>()),
        any::<bool>(),
        prop::collection::vec(object_spec(), 0..4),
        proptest::option::weighted(0.5, track),
    )
        .prop_map(|(parent, named_like_node, objects, track)| NodeSpec {
            parent,
            named_like_node,
            objects,
            track,
        })
}

/// Edits through the API after the first load: a node re-targeted with a
/// raw direction (normalised by `set_auto_tracking`), an object attached
/// to a node.
#[derive(Clone, Debug)]
struct EditSpec {
    retrack: Option<(Index, Index, [f32; 3], [f32; 3])>,
    attach: Option<(Index, ObjectSpec)>,
}

fn edit_spec() -> impl Strategy<Value = EditSpec> {
    (
        proptest::option::of((any::<Index>(), any::<Index>(), direction(), vec3())),
        proptest::option::of((any::<Index>(), object_spec())),
    )
        .prop_map(|(retrack, attach)| EditSpec { retrack, attach })
}

/// The scene file of `specs`: node `k` is `n{k}` (listed in reverse when
/// `reversed`, so that parents and targets come later), its objects are
/// `o{k}_{j}` (or the node's name for the first).
fn scene_file(specs: &[NodeSpec], reversed: bool) -> SceneFile {
    let n = specs.len();
    let mut order: Vec<usize> = (0..n).collect();
    if reversed {
        order.reverse();
    }
    let mut file = SceneFile::default();
    for &k in &order {
        let spec = &specs[k];
        let mut node = NodeDesc::new(format!("n{k}"));
        node.parent = spec
            .parent
            .filter(|_| k > 0)
            .map(|p| format!("n{}", p.index(k)));
        node.translation = [k as f32, 0.5, -(k as f32)];
        node.objects = (spec.objects.iter().enumerate())
            .map(|(j, o)| ObjectDesc {
                name: match j == 0 && spec.named_like_node {
                    true => format!("n{k}"),
                    false => format!("o{k}_{j}"),
                },
                bounds: o.bounds,
                visible: o.visible,
                query_mask: o.query_mask,
            })
            .collect();
        node.auto_track = spec.track.as_ref().filter(|_| n > 1).map(|t| {
            // Any other node.
            let target = (k + 1 + t.target.index(n - 1)) % n;
            let mut desc = AutoTrackDesc::new(format!("n{target}"));
            if let Some(d) = t.local_direction {
                desc.local_direction = d;
            }
            if let Some(o) = t.offset {
                desc.offset = o;
            }
            desc
        });
        file.nodes.push(node);
    }
    file
}

/// Loads `json`: the world, the scene and its nodes in list order.
fn load(json: &str) -> Result<(World, LoadedFile), TestCaseError> {
    let mut world = World::new();
    let scene = load_scene(json, "random.json", &mut world, &mut ClipLibrary::new())
        .map_err(|e| TestCaseError::fail(format!("{e}\n{json}")))?;
    Ok((world, scene))
}

fn apply_edits(world: &mut World, nodes: &[Entity], edits: &EditSpec) -> Result<(), TestCaseError> {
    let n = nodes.len();
    if let Some((node, target, direction, offset)) = &edits.retrack
        && n > 1
    {
        let node = node.index(n);
        let target = (node + 1 + target.index(n - 1)) % n;
        let direction = Vec3::from_array(*direction);
        // glam cannot normalise every direction the file can (tiny or huge
        // ones); those are left as they are.
        if direction.try_normalize().is_some() {
            world
                .node_mut(nodes[node])
                .and_then(|mut m| {
                    m.set_auto_tracking(Some(nodes[target]), direction, Vec3::from_array(*offset))
                })
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
        }
    }
    if let Some((node, spec)) = &edits.attach {
        let object = world.spawn((
            Name::from("attached through the API"),
            Visible(spec.visible),
            QueryMask(spec.query_mask),
        ));
        if let Some(b) = spec.bounds {
            let aabb = Aabb::new(Vec3::from_array(b.min), Vec3::from_array(b.max)).unwrap();
            world.insert_one(object, LocalBounds(aabb)).unwrap();
        }
        world
            .attach_object(nodes[node.index(n)], object)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn load_save_load_keeps_objects_and_tracking_bit_for_bit(
        specs in prop::collection::vec(node_spec(), 1..8),
        reversed in any::<bool>(),
        edits in edit_spec(),
    ) {
        let file = scene_file(&specs, reversed);
        let json = file.to_json_pretty();
        let (mut world1, scene1) = load(&json)?;

        // The first load holds what the file says: boxes bit for bit,
        // directions normalised (unit ones kept bit for bit).
        let loaded = describe(&world1, &scene1.nodes);
        for (desc, (objects, track)) in file.nodes.iter().zip(&loaded) {
            let expected: Vec<ObjectBits> = (desc.objects.iter())
                .map(|o| {
                    let b = o.bounds.map(|b| (bits(b.min), bits(b.max)));
                    (Some(o.name.clone()), b, o.visible, o.query_mask)
                })
                .collect();
            prop_assert_eq!(objects, &expected, "{}", json);
            prop_assert_eq!(desc.auto_track.is_some(), track.is_some());
            if let (Some(t), Some((target, direction, offset))) = (&desc.auto_track, track) {
                prop_assert_eq!(Some(&t.target), target.map(|i| &scene1.names[i]));
                prop_assert_eq!(offset, &bits(t.offset));
                let d = Vec3::from_array(direction.map(f32::from_bits));
                prop_assert!((d.length() - 1.0).abs() < 1e-6, "{d}");
                let raw = Vec3::from_array(t.local_direction);
                prop_assert!(d.abs_diff_eq(raw.as_dvec3().normalize().as_vec3(), 1e-6), "{d} {raw}");
            }
        }
        let flat: Vec<String> = file.nodes.iter().flat_map(|d| d.objects.iter().map(|o| o.name.clone())).collect();
        prop_assert_eq!(&scene1.object_names, &flat);
        let listed: Vec<Entity> = scene1.nodes.iter().flat_map(|&n| node_ref(&world1, n).objects()).collect();
        prop_assert_eq!(&scene1.objects, &listed);

        apply_edits(&mut world1, &scene1.nodes, &edits)?;
        let first = describe(&world1, &scene1.nodes);

        let saved = save(&world1, &scene1.nodes).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let text = saved.to_json_pretty();
        let parsed = SceneFile::from_json(&text, "saved.json").map_err(|e| e.to_string());
        prop_assert_eq!(parsed.as_ref(), Ok(&saved), "{}", text);
        let (world2, scene2) = load(&text)?;
        prop_assert_eq!(&first, &describe(&world2, &scene2.nodes), "{}", text);
        let listed: Vec<Entity> = scene2.nodes.iter().flat_map(|&n| node_ref(&world2, n).objects()).collect();
        prop_assert_eq!(&scene2.objects, &listed);

        // And once more: the same text.
        let again = save(&world2, &scene2.nodes).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(again.to_json_pretty(), text);
    }
}

#[test]
fn a_direction_set_through_the_api_survives_many_round_trips() {
    // glam's normalisation is not idempotent in the last bit; loading keeps
    // a unit direction as it is, so a saved direction never drifts.
    let directions = [
        Vec3::new(0.3, -7.0, 0.1),
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(-2.5, 0.7, 3.3),
        Vec3::new(0.1, 0.2, 0.3),
        Vec3::new(5.0, -1.0, 0.25),
    ];
    let drifts = |v: Vec3| {
        let once = v.normalize();
        vbits(once.normalize()) != vbits(once)
    };
    assert!(
        directions.iter().any(|&v| drifts(v)),
        "no direction shows the drift"
    );
    for direction in directions {
        let mut world = World::new();
        let a = named_node(&mut world, "a", Vec3::ZERO);
        let b = named_node(&mut world, "b", Vec3::X);
        let mut nodes = vec![a, b];
        world
            .node_mut(a)
            .unwrap()
            .set_auto_tracking(Some(b), direction, Vec3::ZERO)
            .unwrap();
        let first = vbits(world.get::<&AutoTrack>(a).unwrap().local_direction());
        for _ in 0..3 {
            let text = save(&world, &nodes).unwrap().to_json_pretty();
            let (w, scene) = load_ok(&text);
            (world, nodes) = (w, scene.nodes);
            let t = *world.get::<&AutoTrack>(nodes[0]).unwrap();
            assert_eq!(vbits(t.local_direction()), first, "{direction}");
        }
        // Tracking a loaded scene works as tracking a built one.
        let mut cache = TransformCache::new();
        propagate_transforms(&mut world, &mut cache);
        let report = track_targets(&mut world, &mut cache);
        assert_eq!(report.tracked, 1);
    }
}
