//! What the golden tests share: the oracle folder, its JSON, and the
//! comparison rules (values within `tol · max(1, |expected|)` per
//! component; quaternions up to sign, once normalised).

#![allow(dead_code)] // Each test binary uses a part.

use serde_json::Value;
use std::path::{Path, PathBuf};

/// `tests/oracle/` of the repository.
pub(crate) fn oracle_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/oracle")
}

/// The JSON document at `path`; panics naming the file when it cannot.
pub(crate) fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The numbers of a JSON array (`None` if it is not an array of numbers).
pub(crate) fn floats(v: &Value) -> Option<Vec<f64>> {
    v.as_array()?.iter().map(Value::as_f64).collect()
}

/// Same length, and each component within `tol · max(1, |expected|)`.
pub(crate) fn close(actual: &[f64], expected: &[f64], tol: f64) -> bool {
    actual.len() == expected.len()
        && actual
            .iter()
            .zip(expected)
            .all(|(x, y)| (x - y).abs() <= tol * y.abs().max(1.0))
}

/// Quaternions equal up to sign, once normalised (three.js keeps glTF keys
/// that are not exactly unit, AnimatedTriangle's; hecs-scene normalises).
pub(crate) fn close_rotation(actual: &[f64], expected: &[f64], tol: f64) -> bool {
    if actual.len() != 4 || expected.len() != 4 {
        return false;
    }
    let unit = |q: &[f64]| {
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        q.iter().map(|x| x / n).collect::<Vec<f64>>()
    };
    let (a, b) = (unit(actual), unit(expected));
    let neg: Vec<f64> = b.iter().map(|x| -x).collect();
    close(&a, &b, tol) || close(&a, &neg, tol)
}
