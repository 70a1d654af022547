//! Structure-aware random mutation of the loaders' inputs
//! (docs/RELIABILITY.md, "Fuzzing"): the shipped scene files and glTF
//! files, parsed as JSON, get one to four mutations each (a value replaced
//! by one of another type or an extreme, a key or element removed or
//! doubled, elements swapped, a name pointed at another, a number scaled,
//! a deep nest put in), are written back, sometimes cut short or with a
//! byte flipped, and loaded. Every input must end in `Ok` (and then a few
//! frames of playback, propagation, tracking and bounds) or in an error;
//! a panic is a failure, which proptest shrinks to a small case.
//!
//! The CI slice runs a fixed sequence of 256 cases. The long run is
//! ignored: `FUZZ_CASES=1000000 FUZZ_SEED=1 cargo test --release -p
//! hecs-scene-tests --test fuzz_loaders -- --ignored --nocapture` prints
//! what it did (`FUZZ_SEED`, 0 to 255, picks another sequence).

use hecs::World;
use hecs_scene::Scene;
use hecs_scene::file::load_scene;
use hecs_scene::gltf::{ImportOptions, import_slice};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use serde_json::Value;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A shipped input: its file name, whether it is a scene file (else
/// glTF), and its bytes.
struct Input {
    name: String,
    scene_file: bool,
    bytes: Vec<u8>,
}

/// The corpus: every scene file and glTF file the repository ships.
fn corpus() -> Vec<Input> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut inputs = Vec::new();
    for dir in ["tests/oracle/cases", "assets/gltf"] {
        let mut paths: Vec<_> = std::fs::read_dir(root.join(dir))
            .expect("corpus directory")
            .map(|e| e.expect("entry").path())
            .collect();
        paths.sort();
        for path in paths {
            let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
            if !matches!(ext, "json" | "gltf" | "glb") {
                continue;
            }
            inputs.push(Input {
                name: path.file_name().unwrap().to_string_lossy().into_owned(),
                scene_file: ext == "json",
                bytes: std::fs::read(&path).expect("corpus file"),
            });
        }
    }
    assert!(inputs.len() >= 12, "corpus: {} files", inputs.len());
    inputs
}

/// One mutation: which value of the document (by its index in a walk),
/// what to do, and a number that picks among the choices.
#[derive(Clone, Copy, Debug)]
struct Mutation {
    at: u32,
    kind: u8,
    pick: u32,
}

/// A case: which input, its mutations, and what is done to the bytes
/// after (0: nothing, 1: cut at `cut` per mille, 2: flip a byte there).
#[derive(Clone, Debug)]
struct Case {
    input: usize,
    mutations: Vec<Mutation>,
    bytes: u8,
    cut: u16,
}

fn case(inputs: usize) -> impl Strategy<Value = Case> {
    let mutation = (any::<u32>(), 0u8..8, any::<u32>()).prop_map(|(at, kind, pick)| Mutation {
        at,
        kind,
        pick,
    });
    (
        0..inputs,
        prop::collection::vec(mutation, 1..5),
        prop_oneof![6 => Just(0u8), 1 => Just(1u8), 1 => Just(2u8)],
        0u16..1000,
    )
        .prop_map(|(input, mutations, bytes, cut)| Case {
            input,
            mutations,
            bytes,
            cut,
        })
}

/// Values a mutation puts in: other types, extremes, names.
fn replacement(pick: u32, names: &[String]) -> Value {
    let extremes = [
        Value::Null,
        Value::Bool(true),
        serde_json::json!(-1),
        serde_json::json!(0),
        serde_json::json!(1e38),
        serde_json::json!(-1e38),
        serde_json::json!(4_294_967_296u64),
        serde_json::json!(1e-45),
        serde_json::json!(""),
        serde_json::json!([]),
        serde_json::json!({}),
        serde_json::json!([0, 0, 0]),
        serde_json::json!([0, 0, 0, 0]),
        serde_json::json!([1, 2, 3, 4, 5]),
        serde_json::json!("x".repeat(300)),
        serde_json::json!(u64::MAX),
    ];
    match pick as usize % (extremes.len() + 1) {
        i if i < extremes.len() => extremes[i].clone(),
        _ if names.is_empty() => Value::Null,
        _ => Value::String(names[pick as usize % names.len()].clone()),
    }
}

/// Every string of the document (node names, parents, targets…).
fn strings(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::String(s) => out.push(s.clone()),
        Value::Array(a) => a.iter().for_each(|x| strings(x, out)),
        Value::Object(o) => o.values().for_each(|x| strings(x, out)),
        _ => {}
    }
}

/// The number of values in the document.
fn count(v: &Value) -> usize {
    1 + match v {
        Value::Array(a) => a.iter().map(count).sum(),
        Value::Object(o) => o.values().map(count).sum(),
        _ => 0,
    }
}

/// The `at`-th value of a pre-order walk (0 is the document).
fn nth(v: &mut Value, at: usize) -> Option<&mut Value> {
    if at == 0 {
        return Some(v);
    }
    let mut rest = at - 1;
    let children: Vec<&mut Value> = match v {
        Value::Array(a) => a.iter_mut().collect(),
        Value::Object(o) => o.values_mut().collect(),
        _ => return None,
    };
    for child in children {
        let n = count(child);
        if rest < n {
            return nth(child, rest);
        }
        rest -= n;
    }
    None
}

/// Applies `m` to the document.
fn mutate(doc: &mut Value, m: Mutation, names: &[String]) {
    let at = m.at as usize % count(doc);
    let Some(v) = nth(doc, at) else { return };
    let pick = m.pick as usize;
    match (m.kind, v) {
        (0 | 1, v) => *v = replacement(m.pick, names),
        (2, Value::Array(a)) if !a.is_empty() => drop(a.remove(pick % a.len())),
        (2, Value::Object(o)) if !o.is_empty() => {
            let key = o.keys().nth(pick % o.len()).cloned().unwrap_or_default();
            o.remove(&key);
        }
        (3, Value::Array(a)) if !a.is_empty() => {
            let x = a[pick % a.len()].clone();
            a.insert(pick % (a.len() + 1), x);
        }
        (4, Value::Array(a)) if a.len() >= 2 => {
            let (i, j) = (pick % a.len(), (pick / 7) % a.len());
            a.swap(i, j);
        }
        (5, Value::Number(n)) => {
            let x = n.as_f64().unwrap_or(0.0);
            let scaled = [-x, x * 1e10, x * 1e-10, x + 1.0, x.trunc()][pick % 5];
            *n = serde_json::Number::from_f64(scaled).unwrap_or_else(|| 0.into());
        }
        (5, Value::String(s)) if !names.is_empty() => {
            *s = names[pick % names.len()].clone();
        }
        (6, v) => {
            // A nest deeper than any scene needs (the parser stops at 128).
            let depth = [3, 64, 200][pick % 3];
            let mut deep = Value::Null;
            for _ in 0..depth {
                deep = Value::Array(vec![deep]);
            }
            *v = deep;
        }
        (7, Value::Object(o)) => {
            // A key the object does not have, or one it has, again.
            let keys = ["parent", "name", "nodes", "tracks", "keyframes", "extras"];
            o.insert(
                keys[pick % keys.len()].to_owned(),
                replacement(m.pick / 3, names),
            );
        }
        _ => {}
    }
}

/// The case's bytes: the input mutated as JSON (a `.glb` is left as it
/// is: its JSON is inside a binary container), then cut or flipped.
fn bytes_of(c: &Case, input: &Input) -> Vec<u8> {
    let mut bytes = match serde_json::from_slice::<Value>(&input.bytes) {
        Ok(mut doc) => {
            let mut names = Vec::new();
            strings(&doc, &mut names);
            for &m in &c.mutations {
                mutate(&mut doc, m, &names);
            }
            serde_json::to_vec(&doc).expect("a Value serialises")
        }
        Err(_) => input.bytes.clone(),
    };
    let at = bytes.len() * usize::from(c.cut) / 1000;
    match c.bytes {
        1 => bytes.truncate(at),
        2 if at < bytes.len() => bytes[at] ^= 1 << (c.cut % 8),
        _ => {}
    }
    bytes
}

/// How the cases ended.
#[derive(Default)]
struct Tally {
    ok: AtomicUsize,
    err: AtomicUsize,
}

/// Loads one case; on success plays every animation for a few frames.
fn load(input: &Input, bytes: &[u8], tally: &Tally) {
    let mut world = World::new();
    let mut scene = Scene::new();
    let played = if input.scene_file {
        let Ok(text) = std::str::from_utf8(bytes) else {
            tally.err.fetch_add(1, Ordering::Relaxed);
            return;
        };
        load_scene(text, &input.name, &mut world, &mut scene.clips)
            .map(|loaded| {
                for i in 0..loaded.animations.len() {
                    let player = world.spawn(());
                    let _ = loaded.play(&mut world, &scene.clips, player, i);
                }
            })
            .map_err(drop)
    } else {
        let options = ImportOptions::default();
        import_slice(
            bytes,
            None,
            &input.name,
            &mut world,
            &mut scene.clips,
            &options,
        )
        .map(|imported| {
            for i in 0..imported.clips.len() {
                let player = world.spawn(());
                let _ = imported.play(&mut world, &scene.clips, player, i);
            }
        })
        .map_err(drop)
    };
    match played {
        Ok(()) => {
            for dt in [0.0, 0.4, 1e6] {
                scene.update(&mut world, dt);
            }
            tally.ok.fetch_add(1, Ordering::Relaxed);
        }
        Err(()) => {
            tally.err.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// Runs `cases` cases from the seed `seed`; returns (ok, err).
fn fuzz(cases: u32, seed: u8) -> (usize, usize) {
    let inputs = corpus();
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let tally = Tally::default();
    let result = runner.run(&case(inputs.len()), |c| {
        let input = &inputs[c.input];
        load(input, &bytes_of(&c, input), &tally);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    (
        tally.ok.load(Ordering::Relaxed),
        tally.err.load(Ordering::Relaxed),
    )
}

#[test]
fn mutated_inputs_load_or_fail_cleanly() {
    let (ok, err) = fuzz(256, 7);
    assert_eq!(ok + err, 256);
    // The mutations leave some files valid and break others.
    assert!(ok > 0 && err > 0, "ok {ok}, err {err}");
}

#[test]
#[ignore = "long run: FUZZ_CASES cases (default 100,000); see the module docs"]
fn mutated_inputs_load_or_fail_cleanly_long_run() {
    let cases = std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let seed = std::env::var("FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let start = std::time::Instant::now();
    let (ok, err) = fuzz(cases, seed);
    println!(
        "{cases} cases (seed {seed}): {ok} loaded and played, {err} refused, no panic, in {:.1} s",
        start.elapsed().as_secs_f64()
    );
}
