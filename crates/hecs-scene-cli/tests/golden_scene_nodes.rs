//! Golden tests: the scene-node outputs of `sample` (world boxes, objects,
//! auto-tracking) and `query` (box, sphere, ray, frustum) against an
//! independent reference.
//!
//! The expected values in `tests/oracle/expected/scene_nodes/` were written
//! by `tests/oracle/scene_nodes_reference.py` (plain double-precision Python
//! written from docs/SEMANTICS.md §7, cross-checked against OGRE 1.12.10 by
//! `tests/oracle/ogre/scene_nodes_reference_check.py`); the cases are listed
//! in `tests/oracle/scene_nodes_cases.json` (see tests/oracle/README.md,
//! "Scene nodes"). CI runs neither script: only the committed JSON.
//!
//! Rules: query hits equal in order, object and node names exactly, with a
//! `distance` exactly when the reference has one, within
//! `1e-4 · max(1, |d|)`; sample values (local and world translation,
//! rotation up to sign, scale, world matrix, node and object world boxes)
//! within `1e-4 · max(1, |expected|)` per component, `null` boxes equal,
//! object names and visibility equal.

mod support;

use serde_json::Value;
use std::process::Command;
use support::{floats, oracle_dir, read_json};

const TOL: f64 = 1e-4;

fn close(a: &[f64], b: &[f64]) -> bool {
    support::close(a, b, TOL)
}

fn close_rotation(a: &[f64], b: &[f64]) -> bool {
    support::close_rotation(a, b, TOL)
}

/// Collects failures, each naming the case and the field.
struct Report {
    failures: Vec<String>,
    compared: usize,
}

impl Report {
    fn fail(&mut self, msg: String) {
        self.failures.push(msg);
    }

    /// A vector field (`rotation`: up to sign).
    fn vector(
        &mut self,
        place: &str,
        field: &str,
        actual: &Value,
        expected: &Value,
        rotation: bool,
    ) {
        self.compared += 1;
        let Some(e) = floats(expected) else {
            self.fail(format!(
                "{place} {field}: the expected file has no numbers here"
            ));
            return;
        };
        let Some(a) = floats(actual) else {
            self.fail(format!(
                "{place} {field}: missing or not a number list (got {actual}), expected {e:?}"
            ));
            return;
        };
        let ok = if rotation {
            close_rotation(&a, &e)
        } else {
            close(&a, &e)
        };
        if !ok {
            self.fail(format!("{place} {field}: {a:?}, expected {e:?}"));
        }
    }

    /// A `{min, max}` box or `null`.
    fn bounds(&mut self, place: &str, actual: Option<&Value>, expected: &Value) {
        self.compared += 1;
        let Some(actual) = actual else {
            self.fail(format!(
                "{place} world_bounds: missing, expected {expected}"
            ));
            return;
        };
        match (actual.is_null(), expected.is_null()) {
            (true, true) => {}
            (false, true) => self.fail(format!("{place} world_bounds: {actual}, expected null")),
            (true, false) => self.fail(format!("{place} world_bounds: null, expected {expected}")),
            (false, false) => {
                for corner in ["min", "max"] {
                    self.vector(
                        place,
                        &format!("world_bounds.{corner}"),
                        &actual[corner],
                        &expected[corner],
                        false,
                    );
                }
            }
        }
    }
}

fn compare_sample(r: &mut Report, name: &str, actual: &Value, expected: &Value) {
    let a_samples = actual["samples"].as_array().cloned().unwrap_or_default();
    let e_samples = expected["samples"].as_array().cloned().unwrap_or_default();
    if a_samples.len() != e_samples.len() {
        r.fail(format!(
            "{name}: {} samples, expected {}",
            a_samples.len(),
            e_samples.len()
        ));
        return;
    }
    for (a, e) in a_samples.iter().zip(&e_samples) {
        let time = e["time"].as_f64().unwrap_or(f64::NAN);
        let a_nodes = a["nodes"].as_array().cloned().unwrap_or_default();
        let e_nodes = e["nodes"].as_array().cloned().unwrap_or_default();
        if a_nodes.len() != e_nodes.len() {
            r.fail(format!(
                "{name} t={time}: {} nodes, expected {}",
                a_nodes.len(),
                e_nodes.len()
            ));
        }
        for en in &e_nodes {
            let index = en["index"].as_u64();
            let node_name = en["name"].as_str().unwrap_or("?");
            let index_text = index.map_or_else(|| "?".to_owned(), |i| i.to_string());
            let place = format!("{name} t={time} node {index_text} \"{node_name}\"");
            let Some(an) = a_nodes.iter().find(|n| n["index"].as_u64() == index) else {
                r.fail(format!("{place}: missing"));
                continue;
            };
            if an["name"] != en["name"] {
                r.fail(format!(
                    "{place} name: {}, expected {}",
                    an["name"], en["name"]
                ));
            }
            for part in ["local", "world"] {
                for field in ["translation", "rotation", "scale"] {
                    r.vector(
                        &place,
                        &format!("{part}.{field}"),
                        &an[part][field],
                        &en[part][field],
                        field == "rotation",
                    );
                }
            }
            r.vector(
                &place,
                "world.matrix",
                &an["world"]["matrix"],
                &en["world"]["matrix"],
                false,
            );
            r.bounds(&place, an.get("world_bounds"), &en["world_bounds"]);
            let e_objects = en["objects"].as_array().cloned().unwrap_or_default();
            let Some(a_objects) = an["objects"].as_array() else {
                r.fail(format!(
                    "{place} objects: missing or not a list (got {})",
                    an["objects"]
                ));
                continue;
            };
            if a_objects.len() != e_objects.len() {
                r.fail(format!(
                    "{place} objects: {} objects {:?}, expected {} {:?}",
                    a_objects.len(),
                    a_objects
                        .iter()
                        .map(|o| o["name"].clone())
                        .collect::<Vec<_>>(),
                    e_objects.len(),
                    e_objects
                        .iter()
                        .map(|o| o["name"].clone())
                        .collect::<Vec<_>>()
                ));
                continue;
            }
            for (k, (ao, eo)) in a_objects.iter().zip(&e_objects).enumerate() {
                let object_place = format!("{place} objects[{k}] {}", eo["name"]);
                if ao["name"] != eo["name"] {
                    r.fail(format!(
                        "{object_place} name: {}, expected {}",
                        ao["name"], eo["name"]
                    ));
                    continue;
                }
                r.compared += 1;
                if ao["visible"] != eo["visible"] {
                    r.fail(format!(
                        "{object_place} visible: {}, expected {}",
                        ao["visible"], eo["visible"]
                    ));
                }
                r.bounds(&object_place, ao.get("world_bounds"), &eo["world_bounds"]);
            }
        }
    }
}

fn compare_query(r: &mut Report, name: &str, actual: &Value, expected: &Value) {
    let Some(a_hits) = actual["hits"].as_array() else {
        r.fail(format!(
            "{name} hits: missing or not a list (output {actual})"
        ));
        return;
    };
    let e_hits = expected["hits"].as_array().cloned().unwrap_or_default();
    let label = |h: &Value| {
        format!(
            "{}@{}",
            h["object"].as_str().unwrap_or("?"),
            h["node"].as_str().unwrap_or("?")
        )
    };
    let a_labels: Vec<String> = a_hits.iter().map(label).collect();
    let e_labels: Vec<String> = e_hits.iter().map(label).collect();
    r.compared += 1;
    if a_labels != e_labels {
        r.fail(format!(
            "{name} hits (object@node, in order): {a_labels:?}, expected {e_labels:?}"
        ));
        return;
    }
    for (k, (a, e)) in a_hits.iter().zip(&e_hits).enumerate() {
        let place = format!("{name} hits[{k}] {}", e_labels[k]);
        match (a.get("distance"), e.get("distance").and_then(Value::as_f64)) {
            (None, None) => {}
            (Some(d), None) => r.fail(format!(
                "{place} distance: {d}, expected none (not a ray query)"
            )),
            (None, Some(d)) => r.fail(format!("{place} distance: missing, expected {d}")),
            (Some(a), Some(e)) => {
                r.compared += 1;
                match a.as_f64() {
                    Some(a) if (a - e).abs() <= TOL * e.abs().max(1.0) => {}
                    _ => r.fail(format!("{place} distance: {a}, expected {e}")),
                }
            }
        }
    }
}

#[test]
fn scene_node_outputs_match_the_reference_on_every_golden_case() {
    let dir = oracle_dir();
    let cases = read_json(&dir.join("scene_nodes_cases.json"));
    let cases = cases["cases"]
        .as_array()
        .expect("scene_nodes_cases.json has a `cases` list");
    assert!(
        cases.len() >= 40,
        "expected the full scene-node golden set, found {} cases",
        cases.len()
    );
    let mut r = Report {
        failures: Vec::new(),
        compared: 0,
    };
    for case in cases {
        let name = case["name"].as_str().expect("name");
        let command = case["command"].as_str().expect("command");
        let file = dir.join(case["file"].as_str().expect("file"));
        let args: Vec<&str> = case["args"]
            .as_array()
            .expect("args")
            .iter()
            .filter_map(Value::as_str)
            .collect();
        let out = Command::new(env!("CARGO_BIN_EXE_hecs-scene"))
            .arg(command)
            .arg(&file)
            .args(&args)
            .output()
            .expect("run hecs-scene");
        if !out.status.success() {
            r.fail(format!(
                "{name}: `hecs-scene {command} {} {}` exited with {:?}: {}",
                file.display(),
                args.join(" "),
                out.status.code(),
                String::from_utf8_lossy(&out.stderr).trim()
            ));
            continue;
        }
        let actual: Value = match serde_json::from_slice(&out.stdout) {
            Ok(v) => v,
            Err(e) => {
                r.fail(format!("{name}: output is not JSON: {e}"));
                continue;
            }
        };
        let expected = read_json(
            &dir.join("expected/scene_nodes")
                .join(format!("{name}.json")),
        );
        match command {
            "sample" => compare_sample(&mut r, name, &actual, &expected),
            "query" => compare_query(&mut r, name, &actual, &expected),
            other => r.fail(format!(
                "{name}: unknown command `{other}` in scene_nodes_cases.json"
            )),
        }
    }
    assert!(
        r.failures.is_empty(),
        "{} failures over {} cases ({} values compared):\n{}",
        r.failures.len(),
        cases.len(),
        r.compared,
        r.failures
            .iter()
            .take(60)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert!(r.compared > 1000, "only {} values compared", r.compared);
}
