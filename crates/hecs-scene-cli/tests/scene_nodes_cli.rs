//! The scene-node side of the `hecs-scene` binary (docs/SEMANTICS.md §7):
//! `sample`'s world boxes and objects, `query` with every shape, `inspect`'s
//! object, box and tracking lines and its `--dot` graph, `plot --scene`, and
//! their answers to bad usage (exit 2) and bad input (exit 1).
//!
//! Every expected value is worked out by hand from the small scene below.

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

/// `base` (at (1, 0, 0), scale 2) holds `deck` and the box-less `radio`, and
/// has two children: `mast` (local (0, 1, 0), so at (1, 2, 0), scale 2) with
/// the hidden `flag`, and `empty`. `eye` (at (0, 0, 10)) tracks `buoy` with
/// offset (0, 5, 0) and holds `lens`; `buoy` (at (10, -5, 10)) holds
/// `float`; `marker` has nothing. `drift` moves `buoy` (absolute keys at
/// 0, 1, 2, 4 s).
///
/// At rest the eye aims at (10, 0, 10), straight along +X: the shortest arc
/// from −Z is −90° about Y, which takes local x to world z and local z to
/// world −x, so `lens` (x ±0.5, y ±0.2, z −1..0) becomes x 0..1, y ±0.2,
/// z 9.5..10.5. World boxes: deck (−1, 0, −2)..(3, 1, 2), flag
/// (1, 2, 0)..(2, 3, 0), base (their union) (−1, 0, −2)..(3, 3, 2), float
/// (9, −6, 9)..(11, −4, 11).
const FLEET: &str = r#"{ "nodes": [
  { "name": "base", "translation": [1, 0, 0], "scale": [2, 2, 2], "objects": [
      { "name": "deck", "bounds": { "min": [-1, 0, -1], "max": [1, 0.5, 1] } },
      { "name": "radio" } ] },
  { "name": "mast", "parent": "base", "translation": [0, 1, 0], "objects": [
      { "name": "flag", "visible": false, "query_mask": 2,
        "bounds": { "min": [0, 0, 0], "max": [0.5, 0.5, 0] } } ] },
  { "name": "empty", "parent": "base" },
  { "name": "eye", "translation": [0, 0, 10],
    "auto_track": { "target": "buoy", "offset": [0, 5, 0] },
    "objects": [ { "name": "lens", "query_mask": 4,
        "bounds": { "min": [-0.5, -0.2, -1], "max": [0.5, 0.2, 0] } } ] },
  { "name": "buoy", "translation": [10, -5, 10], "objects": [
      { "name": "float", "query_mask": 8,
        "bounds": { "min": [-1, -1, -1], "max": [1, 1, 1] } } ] },
  { "name": "marker", "translation": [0, -3, 0] }
],
  "animations": [ { "name": "drift", "length": 4, "mode": "absolute", "tracks": [
    { "node": "buoy", "keyframes": [
      { "time": 0, "translation": [10, -5, 10] },
      { "time": 1, "translation": [0, 5, 10] },
      { "time": 2, "translation": [0, -5, 0] },
      { "time": 4, "translation": [10, -5, 10] } ] } ] } ]
}"#;

fn temp(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("hecs-scene-cli-scene-nodes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// The scene file, written once per test process.
fn fleet() -> String {
    let path = temp("fleet.json");
    if !path.exists() {
        let tmp = temp(&format!("fleet-{:?}.json", std::thread::current().id()));
        std::fs::write(&tmp, FLEET).expect("write scene");
        std::fs::rename(&tmp, &path).expect("move scene");
    }
    path.to_str().expect("utf-8 path").to_owned()
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hecs-scene"))
        .args(args)
        .output()
        .expect("run hecs-scene")
}

/// Runs, expecting exit 0 (the stderr shown when not).
#[track_caller]
fn run_ok(args: &[&str]) -> Output {
    let o = run(args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    o
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs and parses the one JSON document it prints (exit 0 expected).
fn json(args: &[&str]) -> Value {
    let o = run(args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).expect("one JSON document")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn assert_close(actual: &Value, expected: &[f64]) {
    let a = floats(actual);
    assert_eq!(a.len(), expected.len(), "{actual} vs {expected:?}");
    for (x, y) in a.iter().zip(expected) {
        assert!((x - y).abs() < 1e-5, "{actual} vs {expected:?}");
    }
}

/// A box `{"min", "max"}` close to `min`..`max`.
fn assert_box(b: &Value, min: [f64; 3], max: [f64; 3]) {
    assert!(b.is_object(), "expected a box, got {b}");
    assert_close(&b["min"], &min);
    assert_close(&b["max"], &max);
}

fn node<'a>(sample: &'a Value, name: &str) -> &'a Value {
    sample["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .find(|n| n["name"] == name)
        .unwrap_or_else(|| panic!("no node {name}"))
}

/// `(object, node)` of each hit, in order.
fn hits(doc: &Value) -> Vec<(String, String)> {
    doc["hits"]
        .as_array()
        .expect("hits")
        .iter()
        .map(|h| {
            (
                h["object"].as_str().expect("object").to_owned(),
                h["node"].as_str().expect("node").to_owned(),
            )
        })
        .collect()
}

fn objects(doc: &Value) -> Vec<String> {
    hits(doc).into_iter().map(|(o, _)| o).collect()
}

fn query(args: &[&str]) -> Value {
    let file = fleet();
    let mut all = vec!["query", file.as_str()];
    all.extend_from_slice(args);
    json(&all)
}

#[test]
fn sample_reports_world_boxes_and_objects_after_tracking() {
    let file = fleet();
    let doc = json(&["sample", &file]);
    let s = &doc["samples"][0];
    // The fields before stay first, in their order (in the text).
    let o = run(&["sample", &file]);
    let text = stdout(&o);
    // The first node's text: from its "index" to the next node's.
    let start = text.find("\"index\"").expect("index");
    let end = text[start + 1..]
        .find("\"index\"")
        .map_or(text.len(), |i| start + 1 + i);
    let first = &text[start..end];
    let at: Vec<usize> = [
        "\"index\"",
        "\"name\"",
        "\"local\"",
        "\"world\"",
        "\"world_bounds\"",
        "\"objects\"",
    ]
    .iter()
    .map(|k| {
        first
            .find(k)
            .unwrap_or_else(|| panic!("{k} missing: {first}"))
    })
    .collect();
    assert!(at.windows(2).all(|w| w[0] < w[1]), "field order: {first}");

    let base = node(s, "base");
    assert_box(&base["world_bounds"], [-1.0, 0.0, -2.0], [3.0, 3.0, 2.0]);
    let objs = base["objects"].as_array().expect("objects");
    assert_eq!(objs.len(), 2);
    assert_eq!(objs[0]["name"], "deck");
    assert_eq!(objs[0]["visible"], true);
    assert_box(&objs[0]["world_bounds"], [-1.0, 0.0, -2.0], [3.0, 1.0, 2.0]);
    assert_eq!(objs[1]["name"], "radio");
    assert!(objs[1]["world_bounds"].is_null(), "no box: null");

    let mast = node(s, "mast");
    assert_eq!(mast["objects"][0]["name"], "flag");
    assert_eq!(mast["objects"][0]["visible"], false);
    assert_box(
        &mast["objects"][0]["world_bounds"],
        [1.0, 2.0, 0.0],
        [2.0, 3.0, 0.0],
    );

    let empty = node(s, "empty");
    assert!(empty["world_bounds"].is_null());
    assert_eq!(empty["objects"], Value::Array(Vec::new()));
    assert!(node(s, "marker")["world_bounds"].is_null());

    // The tracker: −90° about Y, its box turned with it.
    let eye = node(s, "eye");
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert_close(&eye["world"]["rotation"], &[0.0, -h, 0.0, h]);
    assert_close(&eye["local"]["rotation"], &[0.0, -h, 0.0, h]);
    assert_box(&eye["world_bounds"], [0.0, -0.2, 9.5], [1.0, 0.2, 10.5]);
    assert_box(
        &eye["objects"][0]["world_bounds"],
        [0.0, -0.2, 9.5],
        [1.0, 0.2, 10.5],
    );
    assert_box(
        &node(s, "buoy")["world_bounds"],
        [9.0, -6.0, 9.0],
        [11.0, -4.0, 11.0],
    );
}

#[test]
fn sample_tracks_the_animated_target_at_each_time() {
    let file = fleet();
    let doc = json(&["sample", &file, "--animation", "drift", "--times", "1,2"]);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    // t = 1: the buoy at (0, 5, 10), aim (0, 10, 10): +Y, +90° about X
    // (local y → world z, local z → world −y).
    let eye = node(&doc["samples"][0], "eye");
    assert_close(&eye["world"]["rotation"], &[h, 0.0, 0.0, h]);
    assert_box(&eye["world_bounds"], [-0.5, 0.0, 9.8], [0.5, 1.0, 10.2]);
    // t = 2: the buoy at (0, −5, 0), aim the origin: −Z, no turn at all.
    let eye = node(&doc["samples"][1], "eye");
    assert_close(&eye["world"]["rotation"], &[0.0, 0.0, 0.0, 1.0]);
    assert_box(&eye["world_bounds"], [-0.5, -0.2, 9.0], [0.5, 0.2, 10.0]);
    assert_box(
        &node(&doc["samples"][1], "buoy")["world_bounds"],
        [-1.0, -6.0, -1.0],
        [1.0, -4.0, 1.0],
    );
}

#[test]
fn sample_times_in_any_order_give_the_same_output_per_time() {
    // A tracker without a fixed yaw axis keeps its roll from the previous
    // orientation: going +X → +Y from the rest pose's turn would roll the
    // eye differently from a fresh −Z → +Y. Each time starts from the file.
    let file = fleet();
    let by_time = |times: &str| {
        let doc = json(&["sample", &file, "--animation", "drift", "--times", times]);
        let mut out: Vec<(String, String)> = doc["samples"]
            .as_array()
            .expect("samples")
            .iter()
            .map(|s| (s["time"].to_string(), s["nodes"].to_string()))
            .collect();
        out.sort();
        out
    };
    let reference = by_time("0,1,2,3");
    assert_eq!(reference.len(), 4);
    for order in ["3,2,1,0", "1,0,3,2", "2,0,3,1"] {
        assert_eq!(by_time(order), reference, "order {order}");
    }
    // And each alone.
    for (t, nodes) in &reference {
        let alone = by_time(t);
        assert_eq!(&alone[0].1, nodes, "time {t} alone");
    }
}

#[test]
fn query_box_returns_objects_depth_first_with_masks_and_visibility() {
    let all = query(&["--box", "-100,-100,-100,100,100,100"]);
    // Roots in file order; each node's objects, then its children's.
    assert_eq!(
        hits(&all),
        [
            ("deck".to_owned(), "base".to_owned()),
            ("flag".to_owned(), "mast".to_owned()),
            ("lens".to_owned(), "eye".to_owned()),
            ("float".to_owned(), "buoy".to_owned()),
        ]
    );
    assert!(all["hits"][0].get("distance").is_none(), "rays only");
    assert_eq!(
        objects(&query(&[
            "--box",
            "-100,-100,-100,100,100,100",
            "--visible-only"
        ])),
        ["deck", "lens", "float"]
    );
    // deck has every bit; flag 2, lens 4, float 8.
    for (mask, expected) in [
        ("2", &["deck", "flag"][..]),
        ("0x4", &["deck", "lens"]),
        ("0XC", &["deck", "lens", "float"]),
        ("8", &["deck", "float"]),
        ("0", &[]),
    ] {
        assert_eq!(
            objects(&query(&[
                "--box",
                "-100,-100,-100,100,100,100",
                "--mask",
                mask
            ])),
            expected,
            "--mask {mask}"
        );
    }
    // Touching counts: this box meets deck's corner (3, 1, 2) only.
    assert_eq!(objects(&query(&["--box=3,1,2,4,4,4"])), ["deck"]);
    assert_eq!(
        objects(&query(&["--box", "3.01,1,2,4,4,4"])),
        Vec::<String>::new()
    );
}

#[test]
fn query_sphere_uses_the_closest_point_of_each_box() {
    assert_eq!(objects(&query(&["--sphere", "10,-5,10,0"])), ["float"]);
    // float's closest point to (5, −5, 10) is (9, −5, 10): distance 4.
    assert_eq!(objects(&query(&["--sphere", "5,-5,10,4"])), ["float"]);
    assert_eq!(
        objects(&query(&["--sphere", "5,-5,10,3.99"])),
        Vec::<String>::new()
    );
    // Hidden flag: found unless --visible-only.
    assert_eq!(objects(&query(&["--sphere", "1.5,2.5,0,0.1"])), ["flag"]);
    assert_eq!(
        objects(&query(&["--sphere", "1.5,2.5,0,0.1", "--visible-only"])),
        Vec::<String>::new()
    );
    assert_eq!(
        objects(&query(&["--sphere", "0,0,0,100", "--mask", "8"])),
        ["deck", "float"]
    );
}

#[test]
fn query_ray_sorts_by_distance_along_the_normalised_direction() {
    // Down −Z at (0.5, 0, ·): lens at 9.5 before deck (its z = 2 face) at
    // 18, though deck comes first depth-first. The direction's length
    // does not matter.
    for dir in ["0,0,-1", "0,0,-3"] {
        let doc = query(&["--ray", &format!("0.5,0,20,{dir}")]);
        assert_eq!(objects(&doc), ["lens", "deck"], "direction {dir}");
        assert_close(
            &Value::Array(vec![
                doc["hits"][0]["distance"].clone(),
                doc["hits"][1]["distance"].clone(),
            ]),
            &[9.5, 18.0],
        );
        assert_eq!(doc["hits"][0]["node"], "eye");
    }
    // From inside deck: distance 0.
    let doc = query(&["--ray", "0,0.5,0,1,0,0"]);
    assert_eq!(objects(&doc), ["deck"]);
    assert_eq!(doc["hits"][0]["distance"].as_f64(), Some(0.0));
    // Hidden flag: hit unless --visible-only.
    let doc = query(&["--ray", "1.5,2.5,20,0,0,-1"]);
    assert_eq!(objects(&doc), ["flag"]);
    assert_close(
        &Value::Array(vec![doc["hits"][0]["distance"].clone()]),
        &[20.0],
    );
    assert!(hits(&query(&["--ray", "1.5,2.5,20,0,0,-1", "--visible-only"])).is_empty());
    // lens has mask 4 only; deck every bit.
    assert_eq!(
        objects(&query(&["--ray", "0.5,0,20,0,0,-1", "--mask", "8"])),
        ["deck"]
    );
}

#[test]
fn query_camera_culls_to_the_visible_objects_in_view() {
    // From (1, 1.5, 30) towards −Z with a 20° field of view: at distance 20
    // the view is ±3.53 wide, so lens (x 0..1) is in and float (x 9..11) is
    // out; deck is at 28..32; flag is hidden.
    let cam = [
        "--camera", "1,1.5,30", "--target", "1,1.5,0", "--fov-y", "20",
    ];
    assert_eq!(objects(&query(&cam)), ["deck", "lens"]);
    let with = |extra: &[&str]| {
        let mut a = cam.to_vec();
        a.extend_from_slice(extra);
        objects(&query(&a))
    };
    assert_eq!(with(&["--mask", "8"]), ["deck"]);
    assert_eq!(with(&["--mask", "0x4"]), ["deck", "lens"]);
    assert_eq!(with(&["--mask", "0x2"]), ["deck"], "flag is hidden");
    // lens lies nearer than the near plane at 25.
    assert_eq!(with(&["--near", "25"]), ["deck"]);
    assert_eq!(with(&["--far", "15"]), Vec::<String>::new());
    assert_eq!(with(&["--visible-only"]), ["deck", "lens"]);
    // The default 60° sees float too (±11.5 at distance 20).
    assert_eq!(
        objects(&query(&["--camera", "1,1.5,30", "--target", "1,1.5,0"])),
        ["deck", "lens", "float"]
    );
    // At 40° the view is ±7.28 at distance 20: float (x 8..10 off the
    // axis, y −7.5..−5.5) is out on x only; twice as wide, it is in; turned
    // a quarter about the view axis (up +X), the wide side is y, and it is
    // out again.
    let cam40 = [
        "--camera", "1,1.5,30", "--target", "1,1.5,0", "--fov-y", "40",
    ];
    let with40 = |extra: &[&str]| {
        let mut a = cam40.to_vec();
        a.extend_from_slice(extra);
        objects(&query(&a))
    };
    assert_eq!(with40(&[]), ["deck", "lens"]);
    assert_eq!(with40(&["--aspect", "2"]), ["deck", "lens", "float"]);
    assert_eq!(
        with40(&["--aspect", "2", "--up", "1,0,0"]),
        ["deck", "lens"]
    );
    // Looking away: nothing.
    assert!(hits(&query(&["--camera", "0,0,30", "--target", "0,0,60"])).is_empty());
}

#[test]
fn query_sees_the_scene_at_the_animation_time_after_tracking() {
    // t = 2: buoy at (0, −5, 0), float (−1, −6, −1)..(1, −4, 1); the eye
    // faces −Z, lens z 9..10.
    let at = |t: &str, shape: &[&str]| {
        let mut a = vec!["--animation", "drift", "--time", t];
        a.extend_from_slice(shape);
        objects(&query(&a))
    };
    assert_eq!(at("2", &["--sphere", "0,-5,0,0.5"]), ["float"]);
    assert_eq!(at("0", &["--sphere", "0,-5,0,0.5"]), Vec::<String>::new());
    assert_eq!(at("2", &["--box", "-0.1,-0.1,9,0.1,0.1,9.05"]), ["lens"]);
    // At rest the lens spans x 0..1 at z 9.5..10.5, not z 9.
    assert_eq!(
        at("0", &["--box", "-0.1,-0.1,9,0.1,0.1,9.05"]),
        Vec::<String>::new()
    );
    assert_eq!(
        objects(&query(&["--box", "0.9,0,10.4,0.95,0.1,10.45"])),
        ["lens"]
    );
    // Without --animation --time changes nothing; a negative time loops.
    assert_eq!(
        objects(&query(&["--time", "-2", "--sphere", "10,-5,10,0"])),
        ["float"]
    );
    assert_eq!(at("-2", &["--sphere", "0,-5,0,0.5"]), ["float"]);
}

/// Exit 2, a message, no panic.
fn assert_usage(args: &[&str]) {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(!err.trim().is_empty(), "{args:?}: no message");
    assert!(!err.contains("panicked"), "{err}");
}

/// Exit 1 with one line on stderr containing `needle`.
fn assert_input(args: &[&str], needle: &str) {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "`{needle}` not in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn query_bad_usage_exits_2_with_a_message() {
    let file = fleet();
    let f = file.as_str();
    // Pictures the refused commands must not write.
    let png = temp("refused.png");
    let (png, gif) = (png.to_str().unwrap(), temp("refused.gif"));
    let gif = gif.to_str().unwrap();
    let cases: &[&[&str]] = &[
        // No shape, two shapes.
        &["query", f],
        &["query", f, "--box", "0,0,0,1,1,1", "--sphere", "0,0,0,1"],
        &[
            "query",
            f,
            "--ray",
            "0,0,0,1,0,0",
            "--camera",
            "0,0,5",
            "--target",
            "0,0,0",
        ],
        // Wrong counts, bad numbers.
        &["query", f, "--box", "0,0,0,1,1"],
        &["query", f, "--box", "0,0,0,1,1,1,1"],
        &["query", f, "--sphere", "0,0,0"],
        &["query", f, "--ray", "0,0,0,1,0"],
        &["query", f, "--box", "0,0,x,1,1,1"],
        &["query", f, "--sphere", "0,0,0,nan"],
        &["query", f, "--sphere", "0,0,0,inf"],
        &["query", f, "--box", ""],
        // min > max, negative radius, zero direction.
        &["query", f, "--box", "0,2,0,1,1,1"],
        &["query", f, "--sphere", "0,0,0,-1"],
        &["query", f, "--ray", "0,0,0,0,0,0"],
        // Masks and times.
        &["query", f, "--sphere", "0,0,0,1", "--mask", "-1"],
        &["query", f, "--sphere", "0,0,0,1", "--mask", "4294967296"],
        &["query", f, "--sphere", "0,0,0,1", "--mask", "0x1ffffffff"],
        &["query", f, "--sphere", "0,0,0,1", "--mask", "0xg"],
        &["query", f, "--sphere", "0,0,0,1", "--mask", "two"],
        &["query", f, "--sphere", "0,0,0,1", "--time", "nan"],
        &["query", f, "--sphere", "0,0,0,1", "--time", "soon"],
        // Camera.
        &["query", f, "--camera", "0,0,5"],
        &["query", f, "--target", "0,0,0", "--box", "0,0,0,1,1,1"],
        &["query", f, "--fov-y", "30", "--box", "0,0,0,1,1,1"],
        &["query", f, "--camera", "0,0,5", "--target", "0,0"],
        &["query", f, "--camera", "0,0,5", "--target", "0,0,5"],
        &[
            "query", f, "--camera", "0,0,5", "--target", "0,0,0", "--up", "0,0,1",
        ],
        &[
            "query", f, "--camera", "0,0,5", "--target", "0,0,0", "--up", "0,0,0",
        ],
        &[
            "query", f, "--camera", "0,0,5", "--target", "0,0,0", "--fov-y", "0",
        ],
        &[
            "query", f, "--camera", "0,0,5", "--target", "0,0,0", "--fov-y", "180",
        ],
        &[
            "query", f, "--camera", "0,0,5", "--target", "0,0,0", "--aspect", "0",
        ],
        &[
            "query", f, "--camera", "0,0,5", "--target", "0,0,0", "--near", "0",
        ],
        &[
            "query", f, "--camera", "0,0,5", "--target", "0,0,0", "--near", "-1",
        ],
        &[
            "query", f, "--camera", "0,0,5", "--target", "0,0,0", "--near", "2", "--far", "2",
        ],
        &[
            "query", f, "--camera", "0,0,5", "--target", "0,0,0", "--far", "inf",
        ],
        // No file.
        &["query", "--box", "0,0,0,1,1,1"],
        // plot --scene takes no --node; --time only with --scene.
        &["plot", f, "--scene", "--node", "base", "--out", png],
        &[
            "plot",
            f,
            "--animation",
            "drift",
            "--node",
            "buoy",
            "--time",
            "1",
            "--out",
            png,
        ],
        &["plot", f, "--scene", "--out", gif],
        &["plot", f, "--scene", "--time", "nan", "--out", png],
        &["plot", f, "--out", png],
    ];
    for args in cases {
        assert_usage(args);
    }
    assert!(!std::path::Path::new(png).exists(), "a refused plot wrote");
    // The library's own words for its refusals.
    let o = run(&["query", f, "--sphere", "0,0,0,-1"]);
    assert!(stderr(&o).contains("negative"), "{}", stderr(&o));
    let o = run(&["query", f, "--ray", "0,0,0,0,0,0"]);
    assert!(stderr(&o).contains("zero length"), "{}", stderr(&o));
    let o = run(&["query", f, "--box", "0,2,0,1,1,1"]);
    assert!(stderr(&o).contains("min exceeds max"), "{}", stderr(&o));
    let o = run(&["query", f, "--box", "0,0,0,1,1,1", "--sphere", "0,0,0,1"]);
    assert!(stderr(&o).contains("exactly one"), "{}", stderr(&o));
    // Usage is checked before the file is read.
    let missing = temp("missing.json");
    assert_usage(&["query", missing.to_str().unwrap(), "--box", "1,1,1,0,0,0"]);
}

#[test]
fn bad_input_exits_1_naming_the_file() {
    let file = fleet();
    let missing = temp("missing.json");
    let missing = missing.to_str().unwrap();
    assert_input(&["query", missing, "--sphere", "0,0,0,1"], "missing.json");
    assert_input(
        &["query", &file, "--sphere", "0,0,0,1", "--animation", "sail"],
        "sail",
    );
    assert_input(&["inspect", missing, "--dot"], "missing.json");
    let out = temp("never.png");
    assert_input(
        &["plot", missing, "--scene", "--out", out.to_str().unwrap()],
        "missing.json",
    );
    assert_input(
        &[
            "plot",
            &file,
            "--scene",
            "--animation",
            "nope",
            "--out",
            out.to_str().unwrap(),
        ],
        "nope",
    );
    // Bad objects and tracking in the file.
    let inverted = temp("inverted.json");
    std::fs::write(
        &inverted,
        r#"{"nodes": [{"name": "shelf", "objects": [
            {"name": "crate", "bounds": {"min": [0, 2, 0], "max": [1, 1, 1]}}]}]}"#,
    )
    .unwrap();
    let inverted = inverted.to_str().unwrap();
    assert_input(&["query", inverted, "--sphere", "0,0,0,1"], "inverted.json");
    assert_input(&["sample", inverted], "min 2");
    let lost = temp("lost.json");
    std::fs::write(
        &lost,
        r#"{"nodes": [{"name": "eye", "auto_track": {"target": "nobody"}}]}"#,
    )
    .unwrap();
    let lost = lost.to_str().unwrap();
    assert_input(&["inspect", lost], "nobody");
    assert_input(&["query", lost, "--box", "0,0,0,1,1,1"], "nobody");
    // An unwritable picture.
    let dir = temp("no-such-dir").join("scene.png");
    assert_input(
        &["plot", &file, "--scene", "--out", dir.to_str().unwrap()],
        "scene.png",
    );
}

#[test]
fn query_on_a_gltf_file_without_objects_finds_nothing() {
    let asset = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/gltf/Fox.glb");
    let doc = json(&["query", asset.to_str().unwrap(), "--sphere", "0,0,0,1000"]);
    assert_eq!(doc, serde_json::json!({ "hits": [] }));
}

#[test]
fn inspect_lists_objects_world_boxes_and_tracking() {
    let file = fleet();
    let o = run_ok(&["inspect", &file]);
    let text = stdout(&o);
    let lines: Vec<&str> = text.lines().collect();
    let find = |needle: &str| {
        lines
            .iter()
            .position(|l| l.contains(needle))
            .unwrap_or_else(|| panic!("`{needle}` missing from:\n{text}"))
    };
    // The node lines as before.
    let base = find("[0] base  t=(1, 0, 0) r=(0, 0, 0, 1) s=(2, 2, 2)");
    let mast = find("  [1] mast  t=(0, 1, 0)");
    let deck = find("object deck  visible=true mask=0xffffffff box=(-1, 0, -1)..(1, 0.5, 1)");
    let radio = find("object radio  visible=true mask=0xffffffff box=none");
    let base_box = find("world box=(-1, 0, -2)..(3, 3, 2)");
    assert!(base < deck && deck < radio && radio < base_box && base_box < mast);
    find("object flag  visible=false mask=0x00000002 box=(0, 0, 0)..(0.5, 0.5, 0)");
    let empty = find("[2] empty");
    assert!(lines[empty + 1].trim() == "world box=none", "{text}");
    // The tracker: its file rotation, then its tracking and its box.
    let eye = find("[3] eye  t=(0, 0, 10) r=(0, 0, 0, 1)");
    let lens =
        find("object lens  visible=true mask=0x00000004 box=(-0.5, -0.2, -1)..(0.5, 0.2, 0)");
    let eye_box = find("world box=(0, -0.2, 9.5)..(1, 0.2, 10.5)");
    let track = find("tracks buoy  direction=(0, 0, -1) offset=(0, 5, 0)");
    assert!(eye < lens && lens < eye_box && eye_box < track, "{text}");
    find("object float  visible=true mask=0x00000008");
    find("5 objects, 1 auto-tracking nodes");
    find("animation [0] drift: length 4 s, 1 tracks, absolute mode");
    // Objects and tracking are indented under their node.
    assert!(lines[deck].starts_with("    object"), "{text}");
    assert!(
        lines[find("object flag")].starts_with("      object"),
        "{text}"
    );
}

#[test]
fn inspect_of_a_file_without_objects_is_unchanged() {
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/oracle/cases/ogre_interpolation.json");
    let text = stdout(&run(&["inspect", scene.to_str().unwrap()]));
    assert!(!text.contains("world box"), "{text}");
    assert!(!text.contains("object "), "{text}");
    assert!(text.contains("spline_closed_nlerp"), "{text}");
}

/// One statement of the DOT output.
#[derive(Debug)]
enum Dot {
    Node {
        id: String,
        attrs: String,
    },
    Edge {
        from: String,
        to: String,
        attrs: String,
    },
}

/// The value of `key=...` in a DOT attribute list (quoted or not).
fn attr(attrs: &str, key: &str) -> Option<String> {
    let start = attrs.find(&format!("{key}="))? + key.len() + 1;
    let rest = &attrs[start..];
    if let Some(q) = rest.strip_prefix('"') {
        Some(q[..q.find('"')?].to_owned())
    } else {
        let end = rest.find([',', ']']).unwrap_or(rest.len());
        Some(rest[..end].trim().to_owned())
    }
}

/// Parses the flat DOT the tool writes: a `digraph NAME {`, statements one a
/// line ending in `;`, comments, and `}`.
fn parse_dot(text: &str) -> Vec<Dot> {
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    assert!(
        lines
            .first()
            .is_some_and(|l| l.starts_with("digraph ") && l.ends_with('{')),
        "{text}"
    );
    assert_eq!(lines.last(), Some(&"}"), "{text}");
    let mut out = Vec::new();
    for l in &lines[1..lines.len() - 1] {
        if l.starts_with("//") || l.is_empty() {
            continue;
        }
        let stmt = l.strip_suffix(';').unwrap_or_else(|| panic!("no `;`: {l}"));
        let (head, attrs) = match stmt.find('[') {
            Some(i) => (stmt[..i].trim(), stmt[i..].to_owned()),
            None => (stmt.trim(), String::new()),
        };
        if let Some((from, to)) = head.split_once("->") {
            out.push(Dot::Edge {
                from: from.trim().to_owned(),
                to: to.trim().to_owned(),
                attrs,
            });
        } else if head.contains('=') || head == "node" || head == "edge" || head == "graph" {
            continue;
        } else {
            out.push(Dot::Node {
                id: head.to_owned(),
                attrs,
            });
        }
    }
    out
}

#[test]
fn inspect_dot_prints_the_hierarchy_objects_and_tracking() {
    let file = fleet();
    let o = run_ok(&["inspect", &file, "--dot"]);
    let text = stdout(&o);
    let stmts = parse_dot(&text);
    let mut label = std::collections::HashMap::new();
    let mut boxes = Vec::new();
    for s in &stmts {
        if let Dot::Node { id, attrs } = s {
            let l = attr(attrs, "label").expect("label");
            if attr(attrs, "shape").as_deref() == Some("box") {
                boxes.push(l.clone());
            }
            assert!(label.insert(id.clone(), l).is_none(), "{id} declared twice");
        }
    }
    // Six nodes and five objects, the objects as boxes, in the order of
    // the listing.
    assert_eq!(label.len(), 11, "{text}");
    assert_eq!(
        boxes,
        [
            "deck",
            "radio",
            "flag (hidden, mask 0x2)",
            "lens (mask 0x4)",
            "float (mask 0x8)"
        ]
    );
    let mut hierarchy = Vec::new();
    let mut attached = Vec::new();
    let mut tracking = Vec::new();
    for s in &stmts {
        if let Dot::Edge { from, to, attrs } = s {
            let (f, t) = (
                label
                    .get(from)
                    .unwrap_or_else(|| panic!("undeclared {from}")),
                label.get(to).unwrap_or_else(|| panic!("undeclared {to}")),
            );
            let pair = (f.clone(), t.clone());
            if attr(attrs, "style").as_deref() == Some("dashed") {
                tracking.push(pair);
            } else if to.starts_with('o') {
                attached.push(pair);
            } else {
                hierarchy.push(pair);
            }
        }
    }
    let pairs = |v: &[(&str, &str)]| -> Vec<(String, String)> {
        v.iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    };
    assert_eq!(hierarchy, pairs(&[("base", "mast"), ("base", "empty")]));
    assert_eq!(tracking, pairs(&[("eye", "buoy")]));
    assert_eq!(
        attached,
        pairs(&[
            ("base", "deck"),
            ("base", "radio"),
            ("mast", "flag (hidden, mask 0x2)"),
            ("eye", "lens (mask 0x4)"),
            ("buoy", "float (mask 0x8)"),
        ])
    );
    // The objects are boxes; nodes keep the default ellipse.
    let shape_of = |name: &str| {
        stmts.iter().find_map(|s| match s {
            Dot::Node { attrs, .. } if attr(attrs, "label").as_deref() == Some(name) => {
                Some(attr(attrs, "shape"))
            }
            _ => None,
        })
    };
    assert_eq!(shape_of("deck"), Some(Some("box".to_owned())));
    assert_eq!(
        shape_of("flag (hidden, mask 0x2)"),
        Some(Some("box".to_owned()))
    );
    assert_eq!(shape_of("base"), Some(None));
    assert!(text.contains("node [shape=ellipse]"), "{text}");
}

#[test]
fn plot_scene_writes_a_png_and_an_svg() {
    let file = fleet();
    let png = temp("scene.png");
    let o = run_ok(&["plot", &file, "--scene", "--out", png.to_str().unwrap()]);
    assert!(stdout(&o).contains("scene.png"));
    let bytes = std::fs::read(&png).expect("png written");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // IHDR: 1400 × 860.
    assert_eq!(&bytes[12..16], b"IHDR");
    assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 1400);
    assert_eq!(u32::from_be_bytes(bytes[20..24].try_into().unwrap()), 860);

    let svg = temp("scene.svg");
    run_ok(&[
        "plot",
        &file,
        "--scene",
        "--animation",
        "drift",
        "--time",
        "1",
        "--out",
        svg.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).expect("svg written");
    assert!(text.starts_with("<svg"), "{text}");
    assert!(text.trim_end().ends_with("</svg>"));
    for needle in [
        "front view",
        "top view",
        "drift",
        "visible object",
        "hidden object",
        "<circle",
        "<polyline",
        "font-family=\"DejaVu Sans",
        "scene units",
    ] {
        assert!(text.contains(needle), "`{needle}` missing");
    }
    // Each view: three visible boxes (deck, lens, float) and one hidden
    // (flag) in two colours; one more of each in the legend.
    let shown = text.matches("fill=\"none\" stroke=\"#1f77b4\"").count();
    let hidden = text.matches("fill=\"none\" stroke=\"#e67814\"").count();
    assert_eq!((shown, hidden), (2 * 3 + 1, 2 + 1), "{text}");
    // A glTF file (no objects) draws too.
    let fox = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/gltf/Fox.glb");
    let out = temp("fox.svg");
    run_ok(&[
        "plot",
        fox.to_str().unwrap(),
        "--scene",
        "--out",
        out.to_str().unwrap(),
    ]);
}
