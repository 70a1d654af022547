//! Golden tests: the `sample` command against outside oracles.
//!
//! The expected values in `tests/oracle/expected/` were produced by OGRE
//! 1.12.10 (scene files, relative mode) and three.js r187 (glTF, absolute
//! mode) with the scripts in `tests/oracle/` (see its README for versions
//! and how to re-run them). CI runs neither: only the committed JSON.

mod support;

use serde_json::Value;
use std::process::Command;
use support::{close, close_rotation, oracle_dir, read_json};

/// The numbers of a JSON array (empty if it is not one).
fn floats(v: &Value) -> Vec<f64> {
    support::floats(v).unwrap_or_default()
}

#[test]
fn sample_matches_ogre_and_threejs_on_every_golden_case() {
    let dir = oracle_dir();
    let cases = read_json(&dir.join("cases.json"));
    let cases = cases["cases"]
        .as_array()
        .expect("cases.json has a `cases` list");
    assert!(
        cases.len() >= 40,
        "expected the full golden set, found {}",
        cases.len()
    );
    let tol = 1e-4;
    let mut failures = Vec::new();
    let mut compared = 0usize;
    for case in cases {
        let name = case["name"].as_str().unwrap_or("?");
        let input = dir.join(case["input"].as_str().expect("input"));
        let args: Vec<&str> = case["args"]
            .as_array()
            .expect("args")
            .iter()
            .filter_map(Value::as_str)
            .collect();
        let out = Command::new(env!("CARGO_BIN_EXE_hecs-scene"))
            .arg("sample")
            .arg(&input)
            .args(&args)
            .output()
            .expect("run hecs-scene");
        if !out.status.success() {
            failures.push(format!(
                "{name}: exit {:?}: {}",
                out.status.code(),
                String::from_utf8_lossy(&out.stderr)
            ));
            continue;
        }
        let actual: Value = match serde_json::from_slice(&out.stdout) {
            Ok(v) => v,
            Err(e) => {
                failures.push(format!("{name}: output is not JSON: {e}"));
                continue;
            }
        };
        let expected = read_json(&dir.join(case["expected"].as_str().expect("expected")));
        let local_only = case["compare"].as_str() == Some("local");
        let (a_samples, e_samples) = (
            actual["samples"].as_array().cloned().unwrap_or_default(),
            expected["samples"].as_array().cloned().unwrap_or_default(),
        );
        if a_samples.len() != e_samples.len() {
            failures.push(format!(
                "{name}: {} samples, oracle has {}",
                a_samples.len(),
                e_samples.len()
            ));
            continue;
        }
        for (a, e) in a_samples.iter().zip(&e_samples) {
            let time = e["time"].as_f64().unwrap_or(f64::NAN);
            for en in e["nodes"].as_array().cloned().unwrap_or_default() {
                let index = en["index"].as_u64();
                let Some(an) = a["nodes"]
                    .as_array()
                    .and_then(|ns| ns.iter().find(|n| n["index"].as_u64() == index))
                else {
                    failures.push(format!("{name} t={time}: node {index:?} missing"));
                    continue;
                };
                let mut parts = vec!["local"];
                if !local_only {
                    parts.push("world");
                }
                for part in parts {
                    for field in ["translation", "rotation", "scale"] {
                        let (x, y) = (floats(&an[part][field]), floats(&en[part][field]));
                        let ok = if field == "rotation" {
                            close_rotation(&x, &y, tol)
                        } else {
                            close(&x, &y, tol)
                        };
                        compared += 1;
                        if !ok {
                            failures.push(format!(
                                "{name} t={time} node {index:?} {part}.{field}: {x:?} vs oracle {y:?}"
                            ));
                        }
                    }
                }
                if !local_only {
                    let (x, y) = (
                        floats(&an["world"]["matrix"]),
                        floats(&en["world"]["matrix"]),
                    );
                    compared += 1;
                    if !close(&x, &y, tol) {
                        failures.push(format!(
                            "{name} t={time} node {index:?} world.matrix: {x:?} vs oracle {y:?}"
                        ));
                    }
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {compared} comparisons differ from the oracles:\n{}",
        failures.len(),
        failures
            .iter()
            .take(40)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert!(compared > 1000, "only {compared} values compared");
}
