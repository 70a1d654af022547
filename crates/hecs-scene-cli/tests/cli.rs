//! Every command of the `hecs-scene` binary, and its answers to bad input:
//! exit 2 on bad usage, exit 1 with one line on stderr naming the file and
//! the problem on bad input, and never a panic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hecs-scene"))
}

fn oracle(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/oracle")
        .join(path)
}

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/gltf")
        .join(name)
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run hecs-scene")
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

/// Exit 1 with one line on stderr that contains `needle`, and no panic.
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
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hecs-scene-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

#[test]
fn bad_usage_exits_2() {
    for args in [
        &["frobnicate"][..],
        &["sample"],
        &["bench", "--scene", "forest"],
        &["bench", "--scene", "nowhere", "--workload", "static"],
        &["bench", "--scene", "forest", "--workload", "animated"],
        &[
            "bench",
            "--scene",
            "forest",
            "--workload",
            "static",
            "--threads",
            "0",
        ],
        &["demo", "--threads", "257"],
        &["demo", "--rigs", "0"],
        &["sample", "x.json", "--times", "abc"],
        &[
            "bench",
            "--scene",
            "wide",
            "--workload",
            "static",
            "--frames",
            "18446744073709551615",
        ],
        &["demo", "--rigs", "70000000"],
        // Only the random scene has a size; and within limits.
        &[
            "bench",
            "--scene",
            "chain",
            "--workload",
            "static",
            "--nodes",
            "5000",
        ],
        &[
            "bench",
            "--scene",
            "random",
            "--workload",
            "static",
            "--nodes",
            "999",
        ],
        &[
            "bench",
            "--scene",
            "random",
            "--workload",
            "static",
            "--nodes",
            "16000001",
        ],
    ] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"));
    }
    let plot = oracle("cases/ogre_interpolation.json");
    let o = run(&[
        "plot",
        plot.to_str().unwrap(),
        "--animation",
        "linear_nlerp",
        "--node",
        "hand",
        "--out",
        "plot.gif",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn help_and_version_exit_0() {
    assert_eq!(run(&["--help"]).status.code(), Some(0));
    assert_eq!(run(&["--version"]).status.code(), Some(0));
    assert!(stdout(&run(&["--help"])).contains("sample"));
}

#[test]
fn bad_files_exit_1_naming_the_file() {
    let missing = temp("missing.json");
    assert_bad_input(&run(&["sample", missing.to_str().unwrap()]), "missing.json");

    let truncated = temp("truncated.json");
    std::fs::write(
        &truncated,
        r#"{"nodes": [{"name": "a", "translation": [1, 2"#,
    )
    .unwrap();
    assert_bad_input(
        &run(&["sample", truncated.to_str().unwrap()]),
        "truncated.json",
    );

    let typo = temp("typo.json");
    std::fs::write(
        &typo,
        r#"{"nodes": [{"name": "a", "translatoin": [1, 2, 3]}]}"#,
    )
    .unwrap();
    assert_bad_input(&run(&["inspect", typo.to_str().unwrap()]), "translatoin");

    let garbage = temp("garbage.glb");
    std::fs::write(&garbage, b"glTF\x02\x00\x00\x00\xff\xff\xff\xffnot really").unwrap();
    assert_bad_input(&run(&["sample", garbage.to_str().unwrap()]), "garbage.glb");

    let unknown = temp("scene.txt");
    std::fs::write(&unknown, "hello").unwrap();
    assert_bad_input(&run(&["inspect", unknown.to_str().unwrap()]), "scene.txt");

    // A buffer URI that is an absolute path (here a device that never ends)
    // is refused, not read.
    let device = temp("device.gltf");
    std::fs::write(
        &device,
        r#"{"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{}],
            "buffers": [{"uri": "/dev/zero", "byteLength": 16}],
            "bufferViews": [{"buffer": 0, "byteLength": 16}],
            "accessors": [
              {"bufferView": 0, "componentType": 5126, "count": 1, "type": "SCALAR", "min": [0], "max": [0]},
              {"bufferView": 0, "byteOffset": 4, "componentType": 5126, "count": 1, "type": "VEC3"}],
            "animations": [{"samplers": [{"input": 0, "output": 1}],
                            "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}]}]}"#,
    )
    .unwrap();
    assert_bad_input(
        &run(&["inspect", device.to_str().unwrap()]),
        "absolute path",
    );

    let scene = oracle("cases/ogre_interpolation.json");
    assert_bad_input(
        &run(&["sample", scene.to_str().unwrap(), "--animation", "nope"]),
        "nope",
    );
    assert_bad_input(
        &run(&[
            "plot",
            scene.to_str().unwrap(),
            "--animation",
            "linear_nlerp",
            "--node",
            "nobody",
            "--out",
            temp("p.png").to_str().unwrap(),
        ]),
        "nobody",
    );
}

#[test]
fn sample_prints_one_json_document_per_the_schema() {
    let scene = oracle("cases/ogre_interpolation.json");
    let o = run_ok(&[
        "sample",
        scene.to_str().unwrap(),
        "--animation",
        "linear_nlerp",
        "--times=0,0.5,-1",
        "--weight",
        "0.5",
    ]);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let samples = doc["samples"].as_array().expect("samples");
    assert_eq!(samples.len(), 3);
    assert_eq!(samples[1]["time"], 0.5);
    let nodes = samples[0]["nodes"].as_array().expect("nodes");
    assert_eq!(nodes.len(), 8);
    assert_eq!(nodes[0]["index"], 0);
    assert_eq!(nodes[0]["name"], "hand");
    assert_eq!(
        nodes[0]["world"]["matrix"].as_array().map(Vec::len),
        Some(16)
    );
    assert_eq!(
        nodes[0]["local"]["rotation"].as_array().map(Vec::len),
        Some(4)
    );
}

#[test]
fn sample_of_an_unnamed_gltf_node_has_a_null_name() {
    let asset = asset("AnimatedTriangle.gltf");
    let o = run_ok(&["sample", asset.to_str().unwrap()]);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let nodes = doc["samples"][0]["nodes"]
        .as_array()
        .expect("nodes")
        .clone();
    assert!(!nodes.is_empty());
    assert!(nodes.iter().any(|n| n["name"].is_null()), "{nodes:?}");
}

#[test]
fn inspect_prints_the_tree_and_the_clips() {
    let fox = asset("Fox.glb");
    let o = run_ok(&["inspect", fox.to_str().unwrap()]);
    let text = stdout(&o);
    for needle in [
        "Survey",
        "Walk",
        "Run",
        "translation linear",
        "rotation linear/slerp",
        "skin",
    ] {
        assert!(text.contains(needle), "`{needle}` missing from:\n{text}");
    }
    let scene = oracle("cases/ogre_interpolation.json");
    let text = stdout(&run(&["inspect", scene.to_str().unwrap()]));
    assert!(text.contains("spline_closed_nlerp"), "{text}");
    assert!(text.contains("  ["), "children are indented:\n{text}");
}

#[test]
fn plot_writes_png_and_svg() {
    let scene = oracle("cases/ogre_interpolation.json");
    for name in ["p.png", "p.svg"] {
        let out = temp(name);
        run_ok(&[
            "plot",
            scene.to_str().unwrap(),
            "--animation",
            "spline_closed_nlerp",
            "--node",
            "hand",
            "--out",
            out.to_str().unwrap(),
        ]);
        let bytes = std::fs::read(&out).expect("plot written");
        if name.ends_with(".png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        } else {
            let text = String::from_utf8(bytes).expect("svg is text");
            assert!(text.starts_with("<svg") && text.contains("<polyline"));
        }
    }
}

/// The width and height a PNG's header gives.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let at = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
    (at(16), at(20))
}

/// The size and the number of frames of a GIF.
fn gif_frames(path: &Path) -> (u16, u16, usize) {
    let file = std::fs::File::open(path).expect("gif written");
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options.read_info(file).expect("a GIF");
    let (w, h) = (decoder.width(), decoder.height());
    let mut frames = 0;
    while decoder.read_next_frame().expect("a frame").is_some() {
        frames += 1;
    }
    (w, h, frames)
}

#[test]
fn plot_draws_one_panel_per_channel_the_track_has_with_titled_axes() {
    let fox = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/gltf/Fox.glb");
    let fox = fox.to_str().unwrap();
    // b_Spine01_02 has rotation keys only; b_Hip_01 translation and rotation.
    let mut heights = Vec::new();
    for node in ["b_Spine01_02", "b_Hip_01"] {
        let out = temp(&format!("fox-{node}.png"));
        let args = [
            "plot",
            fox,
            "--animation",
            "Walk",
            "--node",
            node,
            "--out",
            out.to_str().unwrap(),
        ];
        run_ok(&args);
        heights.push(png_size(&std::fs::read(&out).expect("written")));
    }
    // 110 above the panels, 335 a panel (230 high, 105 below), less 30.
    assert_eq!(heights, [(1200, 415), (1200, 750)]);

    let out = temp("fox.svg");
    let args = [
        "plot",
        fox,
        "--animation",
        "Walk",
        "--node",
        "b_Hip_01",
        "--out",
        out.to_str().unwrap(),
    ];
    assert_eq!(run(&args).status.code(), Some(0));
    let text = std::fs::read_to_string(&out).expect("written");
    for needle in [
        "clip time (s)",
        "position (scene units)",
        "rotation (unit quaternion)",
        "text-anchor=\"end\"",
        "rotate(-90",
    ] {
        assert!(text.contains(needle), "`{needle}` missing");
    }
    assert!(
        !text.contains(">scale<"),
        "no panel for a channel the track lacks"
    );
}

#[test]
fn a_gif_goes_with_a_scene_and_a_clip_and_ends_in_gif() {
    let scene = oracle("cases/ogre_interpolation.json");
    let scene = scene.to_str().unwrap();
    let png = temp("g.png");
    let png = png.to_str().unwrap();
    for args in [
        vec!["plot", scene, "--scene", "--out", png, "--gif", "x.gif"],
        vec![
            "plot",
            scene,
            "--scene",
            "--animation",
            "spline_closed_nlerp",
            "--out",
            png,
            "--gif",
            "x.png",
        ],
        vec![
            "demo", "--rigs", "2", "--frames", "2", "--out", png, "--gif", "x.png",
        ],
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("--gif"), "{}", stderr(&o));
    }
    let gif = temp("scene.gif");
    let args = [
        "plot",
        scene,
        "--scene",
        "--animation",
        "spline_closed_nlerp",
        "--out",
        png,
        "--gif",
        gif.to_str().unwrap(),
    ];
    run_ok(&args);
    assert_eq!(gif_frames(&gif), (1400, 860, 40));
}

#[test]
fn a_clip_too_short_for_ticks_and_a_name_xml_cannot_hold_still_plot() {
    let file = temp("tiny.json");
    std::fs::write(
        &file,
        r#"{ "nodes": [{ "name": "a\u0001<&>" }], "animations": [{ "name": "t", "length": 1e-45,
  "tracks": [{ "node": "a\u0001<&>", "keyframes": [{ "time": 0 }, { "time": 1e-45, "translation": [1, 0, 0] }] }] }] }"#,
    )
    .expect("written");
    let file = file.to_str().unwrap();
    let png = temp("tiny.png");
    run_ok(&[
        "plot",
        file,
        "--animation",
        "t",
        "--node",
        "0",
        "--out",
        png.to_str().unwrap(),
    ]);
    let svg = temp("tiny.svg");
    run_ok(&["plot", file, "--scene", "--out", svg.to_str().unwrap()]);
    let text = std::fs::read_to_string(&svg).expect("written");
    // The control character XML cannot hold is replaced; the rest escaped.
    assert!(text.contains(">a\u{FFFD}&lt;&amp;&gt;<"), "{text}");
    assert!(!text.contains('\u{1}'));
}

#[test]
fn bench_json_prints_one_line_with_every_field() {
    let o = run_ok(&[
        "bench",
        "--scene",
        "forest",
        "--workload",
        "sparse",
        "--frames",
        "3",
        "--json",
    ]);
    let text = stdout(&o);
    assert_eq!(text.trim_end().lines().count(), 1, "{text}");
    let v: serde_json::Value = serde_json::from_str(text.trim()).expect("JSON line");
    assert_eq!(v["scene"], "forest");
    assert_eq!(v["workload"], "sparse");
    assert_eq!(v["nodes"], 63_696);
    assert_eq!(v["threads"], 1);
    assert_eq!(v["frames"], 3);
    assert!(v["ns_per_node"].as_f64().is_some_and(|x| x > 0.0));
    // A node's components are at least its local and world transforms
    // (40 bytes each); the caches hold copies of both.
    let bytes = &v["bytes_per_node"];
    assert!(
        bytes["components"].as_f64().is_some_and(|x| x >= 80.0),
        "{v}"
    );
    assert!(
        bytes["propagation_cache"]
            .as_f64()
            .is_some_and(|x| x >= 88.0),
        "{v}"
    );
    assert!(
        bytes["bounds_cache"].as_f64().is_some_and(|x| x >= 0.0),
        "{v}"
    );
}

#[test]
fn demo_prints_phase_timings_and_writes_a_png() {
    let out = temp("demo.png");
    let o = run_ok(&[
        "demo",
        "--rigs",
        "12",
        "--frames",
        "20",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = stdout(&o);
    for needle in [
        "advance",
        "sample",
        "propagate",
        "median ms",
        "p95",
        "ns/node",
    ] {
        assert!(text.contains(needle), "`{needle}` missing:\n{text}");
    }
    assert!(
        text.contains(out.to_str().unwrap()),
        "prints where the picture went"
    );
    let bytes = std::fs::read(&out).expect("picture written");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn demo_on_two_threads_draws_the_same_last_frame_as_on_one() {
    // 200 rigs = 13,600 nodes: enough for the systems to split the work.
    let mut pictures = Vec::new();
    for threads in ["1", "2"] {
        let out = temp(&format!("demo-threads-{threads}.png"));
        let gif = temp(&format!("demo-threads-{threads}.gif"));
        let o = run_ok(&[
            "demo",
            "--rigs",
            "200",
            "--frames",
            "30",
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
            "--gif",
            gif.to_str().unwrap(),
        ]);
        let text = stdout(&o);
        let expected = if threads == "1" {
            "1 thread "
        } else {
            "2 threads"
        };
        assert!(text.contains(expected), "`{expected}` missing:\n{text}");
        pictures.push(std::fs::read(&out).expect("picture written"));
        pictures.push(std::fs::read(&gif).expect("animation written"));
        assert_eq!(gif_frames(&gif), (520, 600, 30), "one GIF frame a frame");
    }
    // [png on 1 thread, gif on 1, png on 2, gif on 2]
    assert!(
        pictures[0] == pictures[2],
        "the thread count changed the last frame"
    );
    assert!(
        pictures[1] == pictures[3],
        "the thread count changed the GIF"
    );
}

#[test]
fn bench_bounds_times_the_propagation_of_the_same_frames_too() {
    let args = [
        "bench",
        "--scene",
        "humanoids",
        "--workload",
        "bounds-sparse",
        "--frames",
        "2",
    ];
    let o = run_ok(&args);
    let text = stdout(&o);
    // The table's rows: a phase name and four numbers.
    let phases: Vec<&str> = text
        .lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>())
        .filter(|w| w.len() == 5 && w[1..].iter().all(|x| x.parse::<f64>().is_ok()))
        .map(|w| w[0])
        .collect();
    assert_eq!(phases, ["bounds", "floor", "propagate"], "{text}");
    assert!(
        text.contains("floor: plain-array bounds pass; bounds-sparse / floor (medians): "),
        "{text}"
    );
    assert!(
        text.contains("bounds / propagation of the same frames (medians): "),
        "{text}"
    );
    let v = bench_json(&["--scene", "humanoids", "--workload", "bounds-sparse"]);
    assert!(v["ns_per_node"].as_f64().is_some_and(|x| x > 0.0));
    assert!(v["propagate_ns_per_node"].as_f64().is_some_and(|x| x > 0.0));
    // Other workloads time one phase and carry no propagation field.
    let v = bench_json(&["--scene", "chain", "--workload", "static"]);
    assert!(v.get("propagate_ns_per_node").is_none(), "{v}");
}

/// Every workload is timed beside its plain-array floor, and the JSON
/// line carries both and their ratio.
#[test]
fn bench_times_every_workload_beside_its_floor() {
    for (scene, workload) in [
        ("chain", "dynamic"),
        ("wide", "static"),
        ("humanoids", "animated"),
        ("humanoids", "bounds"),
        ("humanoids", "bounds-static"),
        ("humanoids", "cull"),
    ] {
        let v = bench_json(&["--scene", scene, "--workload", workload]);
        let (ours, floor, ratio) = (
            v["ns_per_node"].as_f64().unwrap_or(0.0),
            v["floor_ns_per_node"].as_f64().unwrap_or(-1.0),
            v["ratio_to_floor"].as_f64().unwrap_or(-1.0),
        );
        assert!(ours > 0.0 && floor >= 0.0, "{scene}/{workload}: {v}");
        if floor > 0.0 {
            // Both printed to three decimals.
            assert!((ratio - ours / floor).abs() <= 0.01 * ratio.max(1.0), "{v}");
        }
    }
}

/// `hecs-scene bench ARGS --frames 2 --json`, which must succeed, as JSON.
fn bench_json(args: &[&str]) -> serde_json::Value {
    let o = run(&[&["bench"], args, &["--frames", "2", "--json"]].concat());
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    serde_json::from_str(stdout(&o).trim()).expect("JSON line")
}

#[test]
fn bench_runs_the_random_scene_at_the_size_asked() {
    let v = bench_json(&[
        "--scene",
        "random",
        "--workload",
        "dynamic",
        "--nodes",
        "2500",
    ]);
    assert_eq!(v["nodes"], 2_500);
}

#[test]
fn bench_json_reports_the_thread_count_it_ran_with() {
    let v = bench_json(&[
        "--scene",
        "humanoids",
        "--workload",
        "animated",
        "--threads",
        "2",
    ]);
    assert_eq!(v["threads"], 2);
    assert_eq!(v["nodes"], 272_000);
}

/// A scene file of one chain `depth` nodes deep.
fn chain_file(name: &str, depth: usize) -> PathBuf {
    let mut nodes = vec![r#"{"name": "n0"}"#.to_owned()];
    nodes.extend((1..depth).map(|i| format!(r#"{{"name": "n{i}", "parent": "n{}"}}"#, i - 1)));
    let path = temp(name);
    std::fs::write(&path, format!(r#"{{"nodes": [{}]}}"#, nodes.join(", "))).expect("write");
    path
}

#[test]
fn a_reader_that_closes_the_pipe_ends_every_command_quietly() {
    use std::io::Read;
    use std::process::Stdio;
    let file = chain_file("closed-pipe.json", 20_000);
    let file = file.to_str().expect("utf-8 path");
    // Each prints far more than a pipe holds, so it is still writing when
    // the reader goes.
    for args in [
        &["inspect", file][..],
        &["inspect", "--dot", file],
        &["sample", file],
    ] {
        let mut child = bin()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run hecs-scene");
        let mut head = [0u8; 64];
        child
            .stdout
            .take()
            .expect("stdout")
            .read_exact(&mut head)
            .expect("the first bytes");
        // The reader drops its end here, as `head` does when it has enough.
        let o = child.wait_with_output().expect("wait");
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(
            err.is_empty(),
            "{args:?}: a closed pipe is not an error: {err}"
        );
    }
}

#[test]
fn inspect_indents_a_deep_chain_to_a_bounded_width_and_says_the_depth() {
    let file = chain_file("deep-chain.json", 3_000);
    let o = run_ok(&["inspect", file.to_str().expect("utf-8 path")]);
    let text = stdout(&o);
    let longest = text.lines().map(str::len).max().unwrap_or(0);
    assert!(longest < 200, "a line of {longest} bytes");
    // Shallow nodes are indented by depth; deep ones say it.
    assert!(text.contains("\n  [1] n1  "), "{}", &text[..200]);
    assert!(text.contains("(depth 2999) [2999] n2999  "));
    assert_eq!(text.lines().count(), 3_001);
}

/// A glTF whose buffer URI leaves its folder (`../secret.bin`) is refused
/// by every command that loads it, naming the buffer and the path;
/// `--allow-root` approves the wider folder.
#[test]
fn a_gltf_buffer_outside_its_folder_needs_allow_root() {
    let outer = temp("confined");
    let _ = std::fs::remove_dir_all(&outer);
    std::fs::create_dir_all(outer.join("assets")).unwrap();
    let here = Path::new(env!("CARGO_MANIFEST_DIR")).join("../hecs-scene-gltf/tests/data");
    std::fs::copy(here.join("external data.bin"), outer.join("secret.bin")).unwrap();
    let text = std::fs::read_to_string(here.join("external.gltf"))
        .unwrap()
        .replace("external%20data.bin", "../secret.bin");
    let gltf = outer.join("assets/scene.gltf");
    std::fs::write(&gltf, text).unwrap();
    let file = gltf.to_str().unwrap();
    for command in ["sample", "inspect"] {
        let o = run(&[command, file]);
        assert_bad_input(&o, "buffer 0");
        assert!(stderr(&o).contains("secret.bin"), "{}", stderr(&o));
        assert!(stderr(&o).contains("--allow-root"), "{}", stderr(&o));
    }
    let root = outer.to_str().unwrap();
    run_ok(&["sample", file, "--allow-root", root]);
    let _ = std::fs::remove_dir_all(&outer);
}
