//! Helpers shared by the glTF tests: building files by hand, reading raw
//! accessor data, and reference interpolation written independently of the
//! library.
#![allow(dead_code)]

use glam::{Quat, Vec3};
use gltf::json::Value;
use hecs_scene_animation::ClipLibrary;
use hecs_scene_gltf::{GltfError, GltfImport, ImportOptions, import_file, import_slice};
use std::path::{Path, PathBuf};

/// `crates/hecs-scene-gltf/../../assets/gltf/<name>`.
pub(crate) fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/gltf")
        .join(name)
}

/// `crates/hecs-scene-gltf/tests/data/<name>`.
pub(crate) fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

pub(crate) struct Imported {
    pub(crate) world: hecs::World,
    pub(crate) library: ClipLibrary,
    pub(crate) scene: GltfImport,
}

pub(crate) fn import_path(path: &Path) -> Result<Imported, GltfError> {
    import_path_with(path, &ImportOptions::default())
}

pub(crate) fn import_path_with(
    path: &Path,
    options: &ImportOptions,
) -> Result<Imported, GltfError> {
    let mut world = hecs::World::new();
    let mut library = ClipLibrary::new();
    let scene = import_file(path, &mut world, &mut library, options)?;
    Ok(Imported {
        world,
        library,
        scene,
    })
}

pub(crate) fn import_bytes(bytes: &[u8]) -> Result<Imported, GltfError> {
    import_bytes_with(bytes, &ImportOptions::default())
}

pub(crate) fn import_bytes_with(
    bytes: &[u8],
    options: &ImportOptions,
) -> Result<Imported, GltfError> {
    let mut world = hecs::World::new();
    let mut library = ClipLibrary::new();
    let scene = import_slice(bytes, None, "test.gltf", &mut world, &mut library, options)?;
    Ok(Imported {
        world,
        library,
        scene,
    })
}

/// Standard base64 with padding.
pub(crate) fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

pub(crate) fn data_uri(bytes: &[u8]) -> String {
    format!("data:application/octet-stream;base64,{}", base64(bytes))
}

pub(crate) fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// A `.glb` from a JSON chunk and an optional BIN chunk (both padded).
pub(crate) fn glb(json: &str, bin: Option<&[u8]>) -> Vec<u8> {
    let mut json = json.as_bytes().to_vec();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if let Some(bin) = bin {
        let mut bin = bin.to_vec();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    let len = out.len() as u32;
    out[8..12].copy_from_slice(&len.to_le_bytes());
    out
}

/// The JSON chunk and BIN chunk of a `.glb`, split by hand.
pub(crate) fn split_glb(bytes: &[u8]) -> (Value, Vec<u8>) {
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
    assert_eq!(&bytes[0..4], b"glTF");
    let json_len = u32_at(12);
    assert_eq!(&bytes[16..20], b"JSON");
    let json: Value = gltf::json::deserialize::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    let bin_len = u32_at(bin_at);
    assert_eq!(&bytes[bin_at + 4..bin_at + 8], b"BIN\0");
    (json, bytes[bin_at + 8..bin_at + 8 + bin_len].to_vec())
}

/// Decodes a base64 data URI by hand (for reading the shipped `.gltf`s).
pub(crate) fn decode_data_uri(uri: &str) -> Vec<u8> {
    let payload = uri.split_once(";base64,").unwrap().1;
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("bad base64"),
    } as u32;
    let bytes: Vec<u8> = payload.bytes().filter(|&c| c != b'=').collect();
    let mut out = Vec::new();
    for chunk in bytes.chunks(4) {
        let mut n = 0u32;
        for (k, &c) in chunk.iter().enumerate() {
            n |= value(c) << (18 - 6 * k);
        }
        let b = n.to_be_bytes();
        out.extend_from_slice(&b[1..chunk.len()]);
    }
    out
}

/// Float accessor `index` (no sparse, float components), read by hand:
/// one `Vec<f32>` per element.
pub(crate) fn read_accessor(json: &Value, buffers: &[Vec<u8>], index: usize) -> Vec<Vec<f32>> {
    let acc = &json["accessors"][index];
    assert_eq!(acc["componentType"], 5126, "float accessors only");
    let comps: usize = match acc["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC3" => 3,
        "VEC4" => 4,
        other => panic!("type {other}"),
    };
    let view = &json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
    let buffer = &buffers[view["buffer"].as_u64().unwrap() as usize];
    let stride = view["byteStride"]
        .as_u64()
        .map_or(comps * 4, |s| s as usize);
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize
        + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
    let count = acc["count"].as_u64().unwrap() as usize;
    (0..count)
        .map(|i| {
            (0..comps)
                .map(|c| {
                    let at = start + i * stride + c * 4;
                    f32::from_le_bytes(buffer[at..at + 4].try_into().unwrap())
                })
                .collect()
        })
        .collect()
}

/// Reference key lookup (docs/SEMANTICS.md §5): `(k, u)` with `u = 0` at or
/// outside the ends.
pub(crate) fn locate_ref(times: &[f32], t: f32) -> (usize, f64) {
    if t <= times[0] {
        return (0, 0.0);
    }
    let last = times.len() - 1;
    if t >= times[last] {
        return (last, 0.0);
    }
    let k = times.iter().rposition(|&x| x <= t).unwrap();
    let (t1, t2) = (f64::from(times[k]), f64::from(times[k + 1]));
    (k, (f64::from(t) - t1) / (t2 - t1))
}

pub(crate) fn lerp_ref(a: &[f32], b: &[f32], u: f64) -> Vec3 {
    let l = |i: usize| (f64::from(a[i]) * (1.0 - u) + f64::from(b[i]) * u) as f32;
    Vec3::new(l(0), l(1), l(2))
}

fn normalised(q: [f64; 4]) -> [f64; 4] {
    let len = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    q.map(|x| x / len)
}

/// Spherical interpolation along the shortest path, in f64, from the
/// textbook formula `sin((1−u)θ)/sin θ · a + sin(uθ)/sin θ · b`.
pub(crate) fn slerp_ref(a: &[f32], b: &[f32], u: f64) -> Quat {
    let a = normalised([a[0], a[1], a[2], a[3]].map(f64::from));
    let mut b = normalised([b[0], b[1], b[2], b[3]].map(f64::from));
    let mut dot: f64 = (0..4).map(|i| a[i] * b[i]).sum();
    if dot < 0.0 {
        b = b.map(|x| -x);
        dot = -dot;
    }
    let q = if dot > 1.0 - 1e-12 {
        a
    } else {
        let theta = dot.min(1.0).acos();
        let (wa, wb) = (
            ((1.0 - u) * theta).sin() / theta.sin(),
            (u * theta).sin() / theta.sin(),
        );
        normalised([0, 1, 2, 3].map(|i| wa * a[i] + wb * b[i]))
    };
    Quat::from_xyzw(q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32)
}

pub(crate) fn unit_ref(q: &[f32]) -> Quat {
    let n = normalised([q[0], q[1], q[2], q[3]].map(f64::from));
    Quat::from_xyzw(n[0] as f32, n[1] as f32, n[2] as f32, n[3] as f32)
}

/// Two rotations are equal up to the sign of the quaternion.
pub(crate) fn assert_same_rotation(actual: Quat, expected: Quat, tol: f32, what: &str) {
    let e = if actual.dot(expected) < 0.0 {
        -expected
    } else {
        expected
    };
    assert!(
        actual.abs_diff_eq(e, tol),
        "{what}: got {actual:?}, expected {expected:?}"
    );
}

pub(crate) fn assert_vec3(actual: Vec3, expected: Vec3, tol: f32, what: &str) {
    assert!(
        actual.abs_diff_eq(expected, tol),
        "{what}: got {actual:?}, expected {expected:?}"
    );
}

/// A hand-written glTF document with one data-URI buffer holding the
/// accessors added to it.
#[derive(Default)]
pub(crate) struct Doc {
    pub(crate) bin: Vec<u8>,
    pub(crate) accessors: Vec<String>,
    pub(crate) views: Vec<String>,
}

impl Doc {
    pub(crate) fn new() -> Self {
        Self::default()
    }

    /// Appends `bytes` (4-byte aligned) as a buffer view; returns its index.
    pub(crate) fn view(&mut self, bytes: &[u8], stride: Option<usize>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let stride = stride.map_or(String::new(), |s| format!(r#", "byteStride": {s}"#));
        self.views.push(format!(
            r#"{{"buffer": 0, "byteOffset": {}, "byteLength": {}{stride}}}"#,
            self.bin.len(),
            bytes.len()
        ));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    /// A float accessor of `ty` (`SCALAR`, `VEC3`, `VEC4`) over `values`.
    pub(crate) fn floats(&mut self, ty: &str, values: &[f32]) -> usize {
        let comps = match ty {
            "SCALAR" => 1,
            "VEC3" => 3,
            "VEC4" => 4,
            other => panic!("type {other}"),
        };
        let view = self.view(&f32_bytes(values), None);
        self.accessor(format!(
            r#"{{"bufferView": {view}, "componentType": 5126, "count": {}, "type": "{ty}"}}"#,
            values.len() / comps
        ))
    }

    /// An accessor given as JSON; returns its index.
    pub(crate) fn accessor(&mut self, json: String) -> usize {
        self.accessors.push(json);
        self.accessors.len() - 1
    }

    /// The document: `rest` holds the other top-level members (nodes,
    /// scenes, animations…), without a trailing comma.
    pub(crate) fn gltf(&self, rest: &str) -> String {
        let mut parts = vec![r#""asset": {"version": "2.0"}"#.to_owned()];
        if !rest.trim().is_empty() {
            parts.push(rest.to_owned());
        }
        if !self.accessors.is_empty() {
            parts.push(format!(r#""accessors": [{}]"#, self.accessors.join(", ")));
        }
        if !self.views.is_empty() {
            parts.push(format!(r#""bufferViews": [{}]"#, self.views.join(", ")));
            parts.push(format!(
                r#""buffers": [{{"byteLength": {}, "uri": "{}"}}]"#,
                self.bin.len(),
                data_uri(&self.bin)
            ));
        }
        format!("{{{}}}", parts.join(",\n"))
    }
}

/// `"animations"` with one animation of the given `(node, path, sampler
/// input, sampler output, interpolation)` channels.
pub(crate) fn animation(channels: &[(usize, &str, usize, usize, &str)]) -> String {
    let ch: Vec<String> = channels
        .iter()
        .enumerate()
        .map(|(i, (node, path, ..))| {
            format!(r#"{{"sampler": {i}, "target": {{"node": {node}, "path": "{path}"}}}}"#)
        })
        .collect();
    let samplers: Vec<String> = channels
        .iter()
        .map(|(_, _, input, output, interpolation)| {
            format!(
                r#"{{"input": {input}, "output": {output}, "interpolation": "{interpolation}"}}"#
            )
        })
        .collect();
    format!(
        r#""animations": [{{"channels": [{}], "samplers": [{}]}}]"#,
        ch.join(", "),
        samplers.join(", ")
    )
}
