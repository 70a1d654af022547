//! `hecs-scene convert IN OUT.json`: any file the CLI loads (scene file or
//! glTF), written as a scene file.
//!
//! The promise tested here is that the conversion changes nothing the
//! `sample` command can see: for every shipped asset and oracle case, every
//! animation and the rest pose, looping or not, at full and half weight,
//! `sample IN` and `sample OUT.json` print the same numbers, bit for bit,
//! for the same node indices. Only names may differ, where a glTF node has
//! no name (or shares it with another node): OUT names it `#<index>`.
//! Converting OUT again gives the same text. And the usual answers to bad
//! input: exit 2 on bad usage, exit 1 with one stderr line naming the file,
//! nothing written either way.

use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hecs-scene"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run hecs-scene")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

/// A fresh, empty directory for one test.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "hecs-scene-convert-test-{}-{test}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Every loadable file of `assets/gltf/` and `tests/oracle/cases/`.
fn inputs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut out = Vec::new();
    for dir in ["assets/gltf", "tests/oracle/cases"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
            .unwrap_or_else(|e| panic!("{dir}: {e}"))
            .map(|e| e.unwrap().path())
            .filter(|p| {
                p.extension()
                    .and_then(|e| e.to_str())
                    .is_some_and(|e| ["gltf", "glb", "json"].contains(&e))
            })
            .collect();
        files.sort();
        out.extend(files);
    }
    out
}

/// Runs `convert input output`, expecting success.
#[track_caller]
fn convert_ok(input: &Path, output: &Path) -> Output {
    let o = run(&["convert", s(input), s(output)]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "convert {}: {}",
        input.display(),
        stderr(&o)
    );
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    o
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Runs `sample file args…`, expecting success, and parses its JSON.
#[track_caller]
fn sample(file: &Path, args: &[String]) -> Value {
    let mut all = vec!["sample".to_owned(), s(file).to_owned()];
    all.extend(args.iter().cloned());
    let refs: Vec<&str> = all.iter().map(String::as_str).collect();
    let o = run(&refs);
    assert_eq!(o.status.code(), Some(0), "{all:?}: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{all:?}: {e}"))
}

/// The clip times to sample animation `animation` of a converted file at:
/// before the start, fractions of the length up to twice it (past the end,
/// where looping and clamping differ), and the key times with the points
/// between them (at most about 48 of those).
fn times_for(animation: &Value) -> Vec<f32> {
    let length = animation["length"].as_f64().expect("length") as f32;
    let mut times = vec![-0.25f32, 0.0];
    for f in [0.1, 0.25, 0.5, 0.75, 0.9, 0.999, 1.0, 1.1, 1.5, 2.0] {
        times.push(f * length);
    }
    let mut keys: Vec<f32> = Vec::new();
    for track in animation["tracks"].as_array().expect("tracks") {
        for channel in ["translation", "rotation", "scale"] {
            if let Some(t) = track[channel]["times"].as_array() {
                keys.extend(t.iter().map(|x| x.as_f64().unwrap() as f32));
            }
        }
        if let Some(keyframes) = track["keyframes"].as_array() {
            keys.extend(
                keyframes
                    .iter()
                    .filter_map(|k| k["time"].as_f64())
                    .map(|t| t as f32),
            );
        }
    }
    keys.sort_by(f32::total_cmp);
    keys.dedup();
    let stride = keys.len().div_ceil(24).max(1);
    let picked: Vec<f32> = keys.iter().copied().step_by(stride).collect();
    for w in picked.windows(2) {
        times.push(w[0]);
        times.push(0.5 * (w[0] + w[1]));
    }
    if let Some(&last) = keys.last() {
        times.push(last);
        times.push(0.5 * (last + length));
    }
    times
}

fn times_arg(times: &[f32]) -> String {
    let list: Vec<String> = times.iter().map(f32::to_string).collect();
    format!("--times={}", list.join(","))
}

/// The names the glTF or scene file gives its nodes, by index, as
/// `sample` reports them at rest.
fn names(doc: &Value) -> Vec<Option<String>> {
    doc["samples"][0]["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .map(|n| n["name"].as_str().map(str::to_owned))
        .collect()
}

/// Asserts that two `sample` outputs print the same numbers for the same
/// node indices; a name may differ only where the input has none (or one
/// the importer does not use as a label), and then OUT's is `#<index>`.
#[track_caller]
fn assert_same_samples(input: &Value, output: &Value, what: &str) {
    let a = input["samples"].as_array().expect("samples");
    let b = output["samples"].as_array().expect("samples");
    assert_eq!(a.len(), b.len(), "{what}");
    let in_names = names(input);
    let mut count: HashMap<&str, usize> = HashMap::new();
    for n in in_names.iter().flatten() {
        *count.entry(n.as_str()).or_default() += 1;
    }
    for (sa, sb) in a.iter().zip(b) {
        let time = &sa["time"];
        assert_eq!(time.to_string(), sb["time"].to_string(), "{what}");
        let na = sa["nodes"].as_array().expect("nodes");
        let nb = sb["nodes"].as_array().expect("nodes");
        assert_eq!(na.len(), nb.len(), "{what} t={time}: node count");
        for (x, y) in na.iter().zip(nb) {
            let index = x["index"].as_u64().expect("index");
            assert_eq!(x["index"], y["index"], "{what} t={time}");
            // Printed text compared, so that −0 and 0 differ too.
            for part in ["local", "world"] {
                assert_eq!(
                    x[part].to_string(),
                    y[part].to_string(),
                    "{what} t={time} node {index} {part}"
                );
            }
            let name_in = x["name"].as_str();
            let name_out = y["name"].as_str();
            // The importer's labels: no name, an empty or repeated one, or
            // one that looks like an index label itself.
            let unnamed_or_repeated = name_in.is_none_or(|n| {
                n.is_empty()
                    || count[n] > 1
                    || n.strip_prefix('#')
                        .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
            });
            if unnamed_or_repeated {
                assert_eq!(name_out, Some(format!("#{index}").as_str()), "{what}");
            } else {
                assert_eq!(name_out, name_in, "{what} t={time} node {index}");
            }
        }
    }
}

/// The sampling argument sets of one clip (or the rest pose): looping at
/// full weight, `--no-loop`, `--weight 0.5`, and both.
fn variants(animation: Option<usize>, times: &[f32]) -> Vec<Vec<String>> {
    let base: Vec<String> = match animation {
        Some(i) => vec!["--animation".to_owned(), i.to_string(), times_arg(times)],
        None => vec![times_arg(times)],
    };
    let with = |extra: &[&str]| {
        let mut v = base.clone();
        v.extend(extra.iter().map(|&e| e.to_owned()));
        v
    };
    vec![
        with(&[]),
        with(&["--no-loop"]),
        with(&["--weight", "0.5"]),
        with(&["--no-loop", "--weight", "0.5"]),
    ]
}

// ---------------------------------------------------------------------------
// Conversion keeps what sampling sees
// ---------------------------------------------------------------------------

#[test]
fn every_asset_and_oracle_case_samples_the_same_after_conversion() {
    let dir = temp_dir("same-samples");
    let files = inputs();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for expected in [
        "BoxAnimated.gltf",
        "Fox.glb",
        "AnimatedTriangle.gltf",
        "gltf_channels.gltf",
        "ogre_interpolation.json",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} in {names:?}"
        );
    }
    for (k, input) in files.iter().enumerate() {
        let out = dir.join(format!("{k}-{}.json", names[k]));
        let o = convert_ok(input, &out);
        let scene = read_json(&out);
        let animations = scene["animations"].as_array().cloned().unwrap_or_default();
        let node_count = scene["nodes"].as_array().expect("nodes").len();
        assert_eq!(
            stdout(&o).trim_end(),
            format!(
                "{}: {node_count} nodes, {} animations",
                out.display(),
                animations.len()
            ),
            "{}",
            input.display()
        );

        // The rest pose.
        let rest_times = [-1.0, 0.0, 0.5, 3.0];
        for args in variants(None, &rest_times) {
            let what = format!("{} rest {args:?}", names[k]);
            let a = sample(input, &args);
            let b = sample(&out, &args);
            assert_eq!(
                a["samples"][0]["nodes"].as_array().unwrap().len(),
                node_count,
                "{what}"
            );
            assert_same_samples(&a, &b, &what);
        }
        // Every animation, by index.
        for (i, animation) in animations.iter().enumerate() {
            let times = times_for(animation);
            for args in variants(Some(i), &times) {
                let what = format!("{} animation {i} {args:?}", names[k]);
                assert_same_samples(&sample(input, &args), &sample(&out, &args), &what);
            }
        }
        // The input has no more animations than were written.
        let past = animations.len().to_string();
        for file in [input, &out] {
            let o = run(&["sample", s(file), "--animation", &past]);
            assert_eq!(
                o.status.code(),
                Some(1),
                "{}: {}",
                file.display(),
                stderr(&o)
            );
        }
    }
}

#[test]
fn converting_the_output_again_gives_the_same_text() {
    let dir = temp_dir("round-trip");
    for (k, input) in inputs().iter().enumerate() {
        let once = dir.join(format!("{k}-once.json"));
        let twice = dir.join(format!("{k}-twice.json"));
        let thrice = dir.join(format!("{k}-thrice.json"));
        convert_ok(input, &once);
        convert_ok(&once, &twice);
        convert_ok(&twice, &thrice);
        let (a, b, c) = (
            std::fs::read(&once).unwrap(),
            std::fs::read(&twice).unwrap(),
            std::fs::read(&thrice).unwrap(),
        );
        assert!(
            a == b,
            "{}: converting the output changed it",
            input.display()
        );
        assert!(b == c, "{}", input.display());
        assert!(a.ends_with(b"\n"), "{}", input.display());
    }
}

#[test]
fn a_scene_file_converts_to_the_same_scene() {
    // A scene file in, a scene file out: the same nodes, names and clips.
    let dir = temp_dir("scene-to-scene");
    for input in inputs().iter().filter(|p| p.extension().unwrap() == "json") {
        let out = dir.join(input.file_name().unwrap());
        convert_ok(input, &out);
        let (a, b) = (read_json(input), read_json(&out));
        let node_names = |v: &Value| -> Vec<Value> {
            v["nodes"]
                .as_array()
                .unwrap()
                .iter()
                .map(|n| n["name"].clone())
                .collect()
        };
        assert_eq!(node_names(&a), node_names(&b), "{}", input.display());
        let clip_names = |v: &Value| -> Vec<Value> {
            v["animations"]
                .as_array()
                .cloned()
                .unwrap_or_default()
                .iter()
                .map(|n| n["name"].clone())
                .collect()
        };
        assert_eq!(clip_names(&a), clip_names(&b), "{}", input.display());
    }
}

// ---------------------------------------------------------------------------
// Bad usage and bad input
// ---------------------------------------------------------------------------

/// Exit 1 with exactly one line on stderr containing `needle`, nothing on
/// stdout, no panic.
#[track_caller]
fn assert_bad_input(o: &Output, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    assert!(err.contains(needle), "`{needle}` not in: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(stdout(o), "", "nothing on stdout");
}

/// The files in `dir`.
fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

fn any_input() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/oracle/cases/ogre_interpolation.json")
}

#[test]
fn an_output_not_ending_in_json_is_bad_usage_and_nothing_is_written() {
    let dir = temp_dir("not-json");
    let input = any_input();
    for name in ["out.txt", "out", "out.json.bak", "out.gltf", "json"] {
        let out = dir.join(name);
        let o = run(&["convert", s(&input), s(&out)]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(".json"), "{name}: {err}");
        assert!(err.contains(name), "{name}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "{name} was written");
    }
    // Even when the input is bad too, the usage error comes first.
    let o = run(&[
        "convert",
        s(&dir.join("missing.json")),
        s(&dir.join("o.txt")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(listing(&dir).is_empty(), "{:?}", listing(&dir));
    // Any case of the extension is a scene file.
    let upper = dir.join("OUT.JSON");
    convert_ok(&input, &upper);
    assert!(upper.exists());
}

#[test]
fn missing_arguments_are_bad_usage() {
    let dir = temp_dir("missing-args");
    let input = any_input();
    for args in [&["convert"][..], &["convert", s(&input)]] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"));
    }
    let out = dir.join("o.json");
    let o = run(&["convert", s(&input), s(&out), "extra"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn an_unreadable_or_invalid_input_exits_1_naming_it_and_writes_nothing() {
    let dir = temp_dir("bad-input");
    let missing = dir.join("missing.json");
    let missing_gltf = dir.join("missing.gltf");
    let truncated = dir.join("truncated.json");
    std::fs::write(
        &truncated,
        r#"{"nodes": [{"name": "a", "translation": [1, 2"#,
    )
    .unwrap();
    let typo = dir.join("typo.json");
    std::fs::write(
        &typo,
        r#"{"nodes": [{"name": "a", "translatoin": [1, 2, 3]}]}"#,
    )
    .unwrap();
    let garbage = dir.join("garbage.glb");
    std::fs::write(&garbage, b"glTF\x02\x00\x00\x00\xff\xff\xff\xffnot really").unwrap();
    let not_gltf = dir.join("broken.gltf");
    std::fs::write(&not_gltf, "{\"asset\": ").unwrap();
    let unknown = dir.join("scene.txt");
    std::fs::write(&unknown, "hello").unwrap();
    let directory = dir.join("folder.json");
    std::fs::create_dir_all(&directory).unwrap();

    let out = dir.join("out.json");
    for (input, needle) in [
        (&missing, "missing.json"),
        (&missing_gltf, "missing.gltf"),
        (&truncated, "truncated.json"),
        (&typo, "translatoin"),
        (&typo, "typo.json"),
        (&garbage, "garbage.glb"),
        (&not_gltf, "broken.gltf"),
        (&unknown, "scene.txt"),
        (&directory, "folder.json"),
    ] {
        let o = run(&["convert", s(input), s(&out)]);
        assert_bad_input(&o, needle);
        assert!(!out.exists(), "{} wrote the output", input.display());
    }

    // An output that already exists is left as it was.
    std::fs::write(&out, "keep me").unwrap();
    let o = run(&["convert", s(&truncated), s(&out)]);
    assert_bad_input(&o, "truncated.json");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
}

#[test]
fn an_unwritable_output_exits_1_naming_it() {
    let dir = temp_dir("bad-output");
    let input = any_input();
    let nowhere = dir.join("no such dir").join("out.json");
    assert_bad_input(&run(&["convert", s(&input), s(&nowhere)]), "out.json");
    assert!(!nowhere.exists());
    assert!(!nowhere.parent().unwrap().exists());

    let folder = dir.join("folder.json");
    std::fs::create_dir_all(&folder).unwrap();
    assert_bad_input(&run(&["convert", s(&input), s(&folder)]), "folder.json");
    assert!(folder.is_dir());
    assert_eq!(listing(&folder), Vec::<PathBuf>::new());
}

// ---------------------------------------------------------------------------
// glTF animations sharing a name
// ---------------------------------------------------------------------------

/// A two-node glTF (`hips` with child `head`) whose animations move `hips`
/// (even index) or `head` (odd index) from 0 to +Y in one second, named
/// as given (`None`: unnamed).
fn gltf_with_animations(names: &[Option<&str>]) -> String {
    let animations: Vec<String> = names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let name = name.map_or(String::new(), |n| format!(r#""name": "{n}", "#));
            format!(
                r#"{{{name}"channels": [{{"sampler": 0, "target": {{"node": {}, "path": "translation"}}}}],
                  "samplers": [{{"input": 0, "output": 1, "interpolation": "LINEAR"}}]}}"#,
                i % 2
            )
        })
        .collect();
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scenes": [{{"nodes": [0]}}],
  "nodes": [
    {{"name": "hips", "children": [1]}},
    {{"name": "head", "translation": [0, 2, 0]}}
  ],
  "animations": [{}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR"}},
    {{"bufferView": 0, "byteOffset": 8, "componentType": 5126, "count": 2, "type": "VEC3"}}
  ],
  "bufferViews": [{{"buffer": 0, "byteLength": 32}}],
  "buffers": [{{"byteLength": 32,
    "uri": "data:application/octet-stream;base64,AAAAAAAAgD8AAAAAAAAAAAAAAAAAAAAAAACAPwAAAAA="}}]
}}"#,
        animations.join(", ")
    )
}

fn animation_names(scene: &Value) -> Vec<String> {
    scene["animations"]
        .as_array()
        .expect("animations")
        .iter()
        .map(|a| a["name"].as_str().expect("name").to_owned())
        .collect()
}

#[test]
fn a_repeated_gltf_animation_name_is_renamed_with_a_note() {
    let dir = temp_dir("repeated-name");
    let input = dir.join("twice.gltf");
    std::fs::write(&input, gltf_with_animations(&[Some("nod"), Some("nod")])).unwrap();
    let out = dir.join("twice.json");
    let o = convert_ok(&input, &out);
    let scene = read_json(&out);
    assert_eq!(animation_names(&scene), ["nod", "nod (animation 1)"]);
    // One note on stderr, naming the file, the animation and its new name.
    let err = stderr(&o);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("twice.gltf"), "{err}");
    assert!(err.contains("animation 1"), "{err}");
    assert!(err.contains("`nod (animation 1)`"), "{err}");
    assert!(
        !stdout(&o).contains("(animation 1)"),
        "the note is not on stdout"
    );

    // Each animation still samples as the glTF one of the same index, and
    // the renamed one is found by its new name.
    let times = [0.0, 0.25, 0.5, 1.0, 1.5];
    for i in 0..2 {
        for args in variants(Some(i), &times) {
            let what = format!("animation {i} {args:?}");
            assert_same_samples(&sample(&input, &args), &sample(&out, &args), &what);
        }
    }
    let by_name = vec![
        "--animation".to_owned(),
        "nod (animation 1)".to_owned(),
        times_arg(&times),
    ];
    let by_index = vec!["--animation".to_owned(), "1".to_owned(), times_arg(&times)];
    assert_same_samples(
        &sample(&input, &by_index),
        &sample(&out, &by_name),
        "by name",
    );
    // The first keeps its name and is the one `nod` finds.
    let nod = vec![
        "--animation".to_owned(),
        "nod".to_owned(),
        times_arg(&times),
    ];
    let first = vec!["--animation".to_owned(), "0".to_owned(), times_arg(&times)];
    assert_same_samples(&sample(&input, &first), &sample(&out, &nod), "nod");

    // The converted file has unique names: it converts again silently.
    let again = dir.join("again.json");
    let o = convert_ok(&out, &again);
    assert_eq!(stderr(&o), "");
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
}

#[test]
fn renamed_animations_never_collide_with_later_names() {
    let dir = temp_dir("rename-collisions");
    for (k, names) in [
        &[Some("nod"), Some("nod"), Some("nod (animation 1)")][..],
        &[Some("a"), Some("a"), Some("a"), Some("a")],
        &[None, None],
    ]
    .iter()
    .enumerate()
    {
        let input = dir.join(format!("{k}.gltf"));
        std::fs::write(&input, gltf_with_animations(names)).unwrap();
        let out = dir.join(format!("{k}.json"));
        let o = convert_ok(&input, &out);
        let written = animation_names(&read_json(&out));
        assert_eq!(written.len(), names.len(), "{names:?}");
        let mut unique = written.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), written.len(), "{names:?}: {written:?}");
        // A name that no animation before it had (as given or as renamed)
        // is kept.
        for (i, n) in names.iter().enumerate() {
            if let Some(n) = n
                && !names[..i].contains(&Some(n))
                && !written[..i].iter().any(|w| w == n)
            {
                assert_eq!(&written[i], n, "{names:?}: {written:?}");
            }
        }
        // One note per renamed animation.
        let renamed = written
            .iter()
            .zip(names.iter())
            .filter(|(w, n)| n.is_some_and(|n| n != w.as_str()))
            .count();
        assert_eq!(stderr(&o).lines().count(), renamed, "{}", stderr(&o));
        for i in 0..names.len() {
            let args = vec![
                "--animation".to_owned(),
                i.to_string(),
                times_arg(&[0.0, 0.5, 1.0]),
            ];
            assert_same_samples(
                &sample(&input, &args),
                &sample(&out, &args),
                &format!("{names:?} animation {i}"),
            );
        }
    }
    assert_eq!(
        animation_names(&read_json(&dir.join("0.json"))),
        // The third keeps its own name; the repeat takes the next free one.
        ["nod", "nod (animation 1) (2)", "nod (animation 1)"]
    );
}

#[test]
fn a_renamed_animation_never_takes_a_name_an_earlier_animation_has() {
    let dir = temp_dir("rename-taken");
    let names = [Some("nod"), Some("nod (animation 2)"), Some("nod")];
    let input = dir.join("taken.gltf");
    std::fs::write(&input, gltf_with_animations(&names)).unwrap();
    let out = dir.join("taken.json");
    let o = convert_ok(&input, &out);
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    let written = animation_names(&read_json(&out));
    assert_eq!(&written[..2], ["nod", "nod (animation 2)"]);
    assert!(!written[..2].contains(&written[2]), "{written:?}");
    for i in 0..names.len() {
        let args = vec![
            "--animation".to_owned(),
            i.to_string(),
            times_arg(&[0.0, 0.5, 1.0]),
        ];
        assert_same_samples(
            &sample(&input, &args),
            &sample(&out, &args),
            &format!("animation {i}"),
        );
    }
}
