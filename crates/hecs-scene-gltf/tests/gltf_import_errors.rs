//! Every malformed input and the error it gets (ozz's `JobValidity` idea):
//! one table, each file made by hand, each error checked by kind and by
//! what its message says.

mod support;

use hecs_scene_animation::{ClipErrorKind, ClipLibrary};
use hecs_scene_gltf::{GltfError, GltfErrorKind, ImportOptions, import_file, import_slice};
use support::*;

fn import_err(bytes: &[u8]) -> GltfError {
    match import_bytes(bytes) {
        Ok(_) => panic!("imported:\n{}", String::from_utf8_lossy(bytes)),
        Err(e) => e,
    }
}

/// A document with one node and one channel on it.
fn channel_doc(path: &str, interpolation: &str, times: &[f32], ty: &str, values: &[f32]) -> String {
    let mut doc = Doc::new();
    let t = doc.floats("SCALAR", times);
    let v = doc.floats(ty, values);
    doc.gltf(&format!(
        r#""nodes": [{{"name": "n"}}], {}"#,
        animation(&[(0, path, t, v, interpolation)])
    ))
}

/// A document whose one translation channel reads the given key-time and
/// value accessors, over the given buffer views, from `bin`.
fn accessor_doc(bin: &[u8], views: &str, times: &str, values: &str) -> String {
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "nodes": [{{}}],
        {},
        "accessors": [{times}, {values}],
        "bufferViews": [{views}],
        "buffers": [{{"byteLength": {}, "uri": "{}"}}]}}"#,
        animation(&[(0, "translation", 0, 1, "LINEAR")]),
        bin.len(),
        data_uri(bin)
    )
}

/// A valid `.glb` with a JSON chunk and a 32-byte BIN chunk.
fn good_glb() -> Vec<u8> {
    let mut bin = f32_bytes(&[0.0, 1.0]);
    bin.extend(f32_bytes(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]));
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "nodes": [{{}}], {},
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR"}},
                      {{"bufferView": 0, "byteOffset": 8, "componentType": 5126, "count": 2, "type": "VEC3"}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 32}}],
        "buffers": [{{"byteLength": 32}}]}}"#,
        animation(&[(0, "translation", 0, 1, "LINEAR")])
    );
    glb(&json, Some(&bin))
}

fn with_u32(mut bytes: Vec<u8>, at: usize, value: u32) -> Vec<u8> {
    bytes[at..at + 4].copy_from_slice(&value.to_le_bytes());
    bytes
}

/// `bytes` cut to `len`, with the header's total length patched to match,
/// so the cut shows inside a chunk.
fn cut_glb(bytes: &[u8], len: usize) -> Vec<u8> {
    with_u32(bytes[..len].to_vec(), 8, len as u32)
}

type Check = fn(&GltfErrorKind) -> bool;

#[test]
fn every_malformed_file_gets_its_error() {
    let good = good_glb();
    let json_len = u32::from_le_bytes(good[12..16].try_into().unwrap()) as usize;
    let bin_start = 20 + json_len;
    let nan = f32::from_bits(0x7fc0_0000);
    let bin64 = f32_bytes(&[
        0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0,
    ]);
    let times_ok = r#"{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR"}"#;
    let values_ok = r#"{"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC3"}"#;
    let views_ok =
        r#"{"buffer": 0, "byteLength": 8}, {"buffer": 0, "byteOffset": 8, "byteLength": 24}"#;

    let cases: Vec<(&str, Vec<u8>, Check, &str)> = vec![
        // --- container
        ("not glTF at all", b"\x89PNG\r\n\x1a\n....".to_vec(),
            |k| matches!(k, GltfErrorKind::BadMagic { found } if found == b"\x89PNG"), "neither binary glTF"),
        ("empty", Vec::new(), |k| matches!(k, GltfErrorKind::BadMagic { found } if found.is_empty()), "empty"),
        ("wrong .glb magic", { let mut g = good.clone(); g[3] = b'X'; g },
            |k| matches!(k, GltfErrorKind::BadMagic { .. }), "starts with [67, 6c, 54, 58]"),
        ("three bytes of magic", b"glT".to_vec(),
            |k| matches!(k, GltfErrorKind::TruncatedGlb { part: "header", needed: 12, available: 3 }), "the header ends at byte 12 but the data has 3"),
        ("container version 1", with_u32(good.clone(), 4, 1),
            |k| matches!(k, GltfErrorKind::UnsupportedGlbVersion(1)), "version 1"),
        ("cut in half", good[..good.len() / 2].to_vec(),
            |k| matches!(k, GltfErrorKind::TruncatedGlb { part: "file", .. }), "its header declares 572 bytes but the data has 286"),
        ("cut inside the JSON chunk", cut_glb(&good, 40),
            |k| matches!(k, GltfErrorKind::TruncatedGlb { part: "JSON chunk", available: 40, .. }), "the JSON chunk ends at byte 532 but the data has 40"),
        ("cut inside the BIN chunk", cut_glb(&good, good.len() - 4),
            |k| matches!(k, GltfErrorKind::TruncatedGlb { part: "BIN chunk", .. }), "BIN chunk ends at"),
        ("cut inside a chunk header", cut_glb(&good, bin_start + 3),
            |k| matches!(k, GltfErrorKind::TruncatedGlb { part: "chunk header", .. }), "chunk header"),
        ("only a header", cut_glb(&good, 12),
            |k| matches!(k, GltfErrorKind::TruncatedGlb { part: "JSON chunk", .. }), "JSON chunk"),
        ("declared length below 12", with_u32(good.clone(), 8, 4),
            |k| matches!(k, GltfErrorKind::InvalidGlb(_)), "shorter than the header"),
        ("BIN chunk first", { let mut g = good.clone(); g[16..20].copy_from_slice(b"BIN\0"); g },
            |k| matches!(k, GltfErrorKind::InvalidGlb(_)), "not `JSON`"),
        ("second JSON chunk", { let mut g = good.clone(); g[bin_start + 4..bin_start + 8].copy_from_slice(b"JSON"); g },
            |k| matches!(k, GltfErrorKind::InvalidGlb(_)), "second `JSON` chunk"),
        // --- JSON and validation
        ("bad JSON", br#"{"asset": {"version": "2.0"}, "nodes": [ }"#.to_vec(),
            |k| matches!(k, GltfErrorKind::Json(_)), "bad glTF JSON"),
        ("not glTF's shape", br#"{"asset": {"version": "2.0"}, "nodes": 5}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::Json(_)), "invalid type"),
        ("child index out of range", br#"{"asset": {"version": "2.0"}, "nodes": [{"children": [7]}]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::Invalid(_)), "nodes[0].children[0]"),
        ("required extension", br#"{"asset": {"version": "2.0"}, "extensionsRequired": ["EXT_meshopt_compression"]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::Invalid(_)), "EXT_meshopt_compression"),
        ("unknown interpolation", channel_doc("translation", "SQUIGGLY", &[0.0], "VEC3", &[0.0; 3]).into_bytes(),
            |k| matches!(k, GltfErrorKind::Invalid(_)), "interpolation"),
        ("unknown target path", channel_doc("colour", "LINEAR", &[0.0], "VEC3", &[0.0; 3]).into_bytes(),
            |k| matches!(k, GltfErrorKind::Invalid(_)), "target path"),
        // --- indices the `gltf` crate's validation does not check (one of them it would index unchecked)
        ("mesh POSITION accessor out of range",
            br#"{"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"attributes": {"POSITION": 9}}]}]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::IndexOutOfRange { index: 9, len: 0, .. }), "attribute POSITION: accessor 9 is out of range"),
        ("channel target node out of range", channel_doc("translation", "LINEAR", &[0.0], "VEC3", &[0.0; 3]).replace(r#""node": 0"#, r#""node": 3"#).into_bytes(),
            |k| matches!(k, GltfErrorKind::IndexOutOfRange { index: 3, len: 1, .. }), "animation 0, channel 0: target node 3"),
        // --- hierarchy
        ("two parents", br#"{"asset": {"version": "2.0"}, "nodes": [{"children": [2]}, {"children": [2]}, {}]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::Hierarchy { node: 2, .. }), "child of both node 0 and node 1"),
        ("a cycle", br#"{"asset": {"version": "2.0"}, "nodes": [{"children": [1]}, {"children": [2]}, {"children": [0]}]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::Hierarchy { .. }), "cycle"),
        ("own child", br#"{"asset": {"version": "2.0"}, "nodes": [{"children": [0]}]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::Hierarchy { node: 0, .. }), "its own child"),
        ("a child twice", br#"{"asset": {"version": "2.0"}, "nodes": [{"children": [1, 1]}, {}]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::Hierarchy { node: 1, .. }), "listed twice among the children"),
        ("scene root that is a child", br#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [1]}], "nodes": [{"children": [1]}, {}]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::Hierarchy { node: 1, .. }), "root of scene 0 but a child of node 0"),
        ("scene root twice", br#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0, 0]}], "nodes": [{}]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::Hierarchy { node: 0, .. }), "listed twice in scene 0"),
        // --- node transforms
        ("zero rotation", br#"{"asset": {"version": "2.0"}, "nodes": [{"rotation": [0, 0, 0, 0]}]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::BadNodeTransform { node: 0, .. }), "zero length"),
        ("translation overflowing f32", br#"{"asset": {"version": "2.0"}, "nodes": [{}, {"translation": [1e39, 0, 0]}]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::BadNodeTransform { node: 1, .. }), "translation is not finite"),
        ("matrix with a zero axis", br#"{"asset": {"version": "2.0"}, "nodes": [{"matrix": [0,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::BadNodeTransform { node: 0, .. }), "does not decompose"),
        ("matrix overflowing f32", br#"{"asset": {"version": "2.0"}, "nodes": [{"matrix": [1e39,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]}"#.to_vec(),
            |k| matches!(k, GltfErrorKind::BadNodeTransform { node: 0, .. }), "non-finite"),
        // --- buffers
        ("buffer without URI in a .gltf", accessor_doc(&bin64, views_ok, times_ok, values_ok).replace(r#""uri": "#, r#""name": "#).into_bytes(),
            |k| matches!(k, GltfErrorKind::MissingBuffer { buffer: 0, .. }), "not a .glb"),
        ("buffer without URI in a .glb without BIN chunk", glb(std::str::from_utf8(&good[20..20 + json_len]).unwrap(), None),
            |k| matches!(k, GltfErrorKind::MissingBuffer { buffer: 0, .. }), "no BIN chunk"),
        ("second buffer without URI in a .glb",
            glb(&std::str::from_utf8(&good[20..20 + json_len]).unwrap()
                .replace(r#""buffers": [{"byteLength": 32}]"#, r#""buffers": [{"byteLength": 32}, {"byteLength": 32}]"#)
                .replace(r#""bufferViews": [{"buffer": 0"#, r#""bufferViews": [{"buffer": 1"#), Some(&bin64[..32])),
            |k| matches!(k, GltfErrorKind::MissingBuffer { buffer: 1, .. }), "only buffer 0"),
        ("external buffer without base directory", accessor_doc(&bin64, views_ok, times_ok, values_ok)
                .replace(&data_uri(&bin64), "keys.bin").into_bytes(),
            |k| matches!(k, GltfErrorKind::MissingBuffer { buffer: 0, .. }), "no base directory"),
        ("bad base64", accessor_doc(&bin64, views_ok, times_ok, values_ok).replace(";base64,AAAA", ";base64,A!AA").into_bytes(),
            |k| matches!(k, GltfErrorKind::BadUri { buffer: 0, .. }), "invalid base64 character '!'"),
        ("unsupported scheme", accessor_doc(&bin64, views_ok, times_ok, values_ok)
                .replace(&data_uri(&bin64), "https://example.invalid/keys.bin").into_bytes(),
            |k| matches!(k, GltfErrorKind::BadUri { buffer: 0, .. }), "`https:` scheme"),
        ("bad percent-encoding", accessor_doc(&bin64, views_ok, times_ok, values_ok)
                .replace(&data_uri(&bin64), "keys%zz.bin").into_bytes(),
            |k| matches!(k, GltfErrorKind::BadUri { buffer: 0, .. }), "percent-escape"),
        ("percent-encoding that is not UTF-8", accessor_doc(&bin64, views_ok, times_ok, values_ok)
                .replace(&data_uri(&bin64), "keys%ff.bin").into_bytes(),
            |k| matches!(k, GltfErrorKind::BadUri { buffer: 0, .. }), "not UTF-8"),
        ("data URI without comma", accessor_doc(&bin64, views_ok, times_ok, values_ok)
                .replace(&data_uri(&bin64), "data:application/octet-stream;base64").into_bytes(),
            |k| matches!(k, GltfErrorKind::BadUri { buffer: 0, .. }), "without a `,`"),
        ("data URI shorter than byteLength", accessor_doc(&bin64, views_ok, times_ok, values_ok)
                .replace(&data_uri(&bin64), &data_uri(&bin64[..16])).into_bytes(),
            |k| matches!(k, GltfErrorKind::BufferTooShort { buffer: 0, declared: 64, actual: 16 }), "byteLength is 64"),
        ("BIN chunk shorter than byteLength", glb(std::str::from_utf8(&good[20..20 + json_len]).unwrap(), Some(&bin64[..16])),
            |k| matches!(k, GltfErrorKind::BufferTooShort { buffer: 0, declared: 32, actual: 16 }), "only 16 bytes"),
        // --- accessors
        ("key times as VEC3", accessor_doc(&bin64, views_ok, values_ok, values_ok).into_bytes(),
            |k| matches!(k, GltfErrorKind::BadAccessor { accessor: 0, .. }), "it is VEC3, but key times must be SCALAR"),
        ("translations as VEC4", accessor_doc(&bin64, views_ok, times_ok, &values_ok.replace("VEC3", "VEC4")).into_bytes(),
            |k| matches!(k, GltfErrorKind::BadAccessor { accessor: 1, .. }), "must be VEC3"),
        ("key times as SHORT", accessor_doc(&bin64, views_ok, &times_ok.replace("5126", "5122"), values_ok).into_bytes(),
            |k| matches!(k, GltfErrorKind::BadAccessor { accessor: 0, .. }), "components are SHORT"),
        ("rotations as UNSIGNED_INT", channel_doc("rotation", "LINEAR", &[0.0], "VEC4", &[0.0, 0.0, 0.0, 1.0])
                .replace(r#""componentType": 5126, "count": 1, "type": "VEC4""#, r#""componentType": 5125, "count": 1, "type": "VEC4""#).into_bytes(),
            |k| matches!(k, GltfErrorKind::BadAccessor { accessor: 1, .. }), "UNSIGNED_INT"),
        ("rotations as BYTE, not normalized", channel_doc("rotation", "LINEAR", &[0.0], "VEC4", &[0.0, 0.0, 0.0, 1.0])
                .replace(r#""componentType": 5126, "count": 1, "type": "VEC4""#, r#""componentType": 5120, "count": 1, "type": "VEC4""#).into_bytes(),
            |k| matches!(k, GltfErrorKind::BadAccessor { accessor: 1, .. }), "are BYTE"),
        ("values past their buffer view", accessor_doc(&bin64, views_ok, times_ok, &values_ok.replace(r#""bufferView": 1"#, r#""bufferView": 1, "byteOffset": 4"#)).into_bytes(),
            |k| matches!(k, GltfErrorKind::BadAccessor { accessor: 1, .. }), "do not fit its 24-byte buffer view 1"),
        ("buffer view past its buffer", accessor_doc(&bin64, r#"{"buffer": 0, "byteLength": 8}, {"buffer": 0, "byteOffset": 48, "byteLength": 24}"#, times_ok, values_ok).into_bytes(),
            |k| matches!(k, GltfErrorKind::BadAccessor { accessor: 1, .. }), "covers bytes 48..72 of buffer 0, which has 64"),
        ("stride below the element size", accessor_doc(&bin64, r#"{"buffer": 0, "byteLength": 8}, {"buffer": 0, "byteOffset": 8, "byteLength": 24, "byteStride": 8}"#, times_ok, values_ok).into_bytes(),
            |k| matches!(k, GltfErrorKind::BadAccessor { accessor: 1, .. }), "byteStride 8"),
        ("sparse index out of range", accessor_doc(&bin64, &format!("{views_ok}, {{\"buffer\": 0, \"byteOffset\": 6, \"byteLength\": 1}}"), times_ok,
                r#"{"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC3",
                   "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5121}, "values": {"bufferView": 1}}}"#).into_bytes(),
            |k| matches!(k, GltfErrorKind::BadAccessor { accessor: 1, .. }), "sparse index 0 is 128, past its 2 elements"),
        ("sparse indices not increasing", accessor_doc(&bin64, &format!("{views_ok}, {{\"buffer\": 0, \"byteOffset\": 12, \"byteLength\": 8}}"), times_ok,
                r#"{"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC3",
                   "sparse": {"count": 2, "indices": {"bufferView": 2, "componentType": 5121}, "values": {"bufferView": 1}}}"#).into_bytes(),
            |k| matches!(k, GltfErrorKind::BadAccessor { accessor: 1, .. }), "not strictly increasing"),
        ("sparse values past their view", accessor_doc(&bin64, &format!("{views_ok}, {{\"buffer\": 0, \"byteOffset\": 0, \"byteLength\": 4}}, {{\"buffer\": 0, \"byteLength\": 8}}"), times_ok,
                r#"{"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC3",
                   "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5121}, "values": {"bufferView": 3}}}"#).into_bytes(),
            |k| matches!(k, GltfErrorKind::BadAccessor { accessor: 1, .. }), "sparse values from byte 0 do not fit"),
        ("sparse-only accessor too large", accessor_doc(&bin64, &format!("{views_ok}, {{\"buffer\": 0, \"byteOffset\": 0, \"byteLength\": 4}}"),
                r#"{"componentType": 5126, "count": 16777217, "type": "SCALAR",
                   "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5121}, "values": {"bufferView": 0}}}"#,
                &values_ok.replace(r#""count": 2"#, r#""count": 16777217"#)).into_bytes(),
            |k| matches!(k, GltfErrorKind::BadAccessor { accessor: 0, .. }), "no buffer view and 16777217 elements"),
        ("a small file whose sparse-only accessors claim 2^24 keys",
            accessor_doc(&bin64, &format!("{views_ok}, {{\"buffer\": 0, \"byteOffset\": 0, \"byteLength\": 4}}"),
                r#"{"componentType": 5126, "count": 16777216, "type": "SCALAR",
                   "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5121}, "values": {"bufferView": 0}}}"#,
                r#"{"componentType": 5126, "count": 16777216, "type": "VEC3",
                   "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5121}, "values": {"bufferView": 0}}}"#).into_bytes(),
            |k| matches!(k, GltfErrorKind::OverBudget { accessor: 0, bytes: 67_108_864, used: 0, budget: 16_777_216 }),
            "accessor 0: decoding it takes 67108864 bytes, past the import's budget of 16777216 bytes"),
        ("more key data than the limit", accessor_doc(&bin64, views_ok, &times_ok.replace(r#""count": 2"#, r#""count": 67108864"#),
                &values_ok.replace(r#""count": 2"#, r#""count": 67108864"#)).into_bytes(),
            |k| matches!(k, GltfErrorKind::TooLarge { animation: 0, channel: 0 }), "more than 134217728 key components"),
        // --- samplers and channels
        ("more values than key times", channel_doc("translation", "LINEAR", &[0.0, 1.0], "VEC3", &[0.0; 9]).into_bytes(),
            |k| matches!(k, GltfErrorKind::KeyCountMismatch { input: 2, output: 3, expected: 2, .. }), "2 key times need 2 output values, the output accessor has 3"),
        ("cubic without tangents", channel_doc("translation", "CUBICSPLINE", &[0.0, 1.0], "VEC3", &[0.0; 6]).into_bytes(),
            |k| matches!(k, GltfErrorKind::KeyCountMismatch { input: 2, output: 2, expected: 6, .. }), "need 6"),
        ("two channels on one property", {
                let mut doc = Doc::new();
                let t = doc.floats("SCALAR", &[0.0]);
                let v = doc.floats("VEC3", &[0.0; 3]);
                doc.gltf(&format!(r#""nodes": [{{}}], {}"#, animation(&[(0, "scale", t, v, "LINEAR"), (0, "scale", t, v, "STEP")]))).into_bytes()
            },
            |k| matches!(k, GltfErrorKind::DuplicateChannel { channel: 1, first: 0, node: 0, path: "scale", .. }), "channels 0 and 1 both animate the scale of node 0"),
        // --- keys that fail clip validation
        ("unsorted key times", channel_doc("translation", "LINEAR", &[1.0, 0.5], "VEC3", &[0.0; 6]).into_bytes(),
            |k| matches!(k, GltfErrorKind::Clip { animation: 0, error } if matches!(error.kind, ClipErrorKind::UnsortedTimes { .. })), "times are not increasing"),
        ("duplicate key times", channel_doc("translation", "LINEAR", &[0.5, 0.5], "VEC3", &[0.0; 6]).into_bytes(),
            |k| matches!(k, GltfErrorKind::Clip { error, .. } if matches!(error.kind, ClipErrorKind::DuplicateTime(_))), "two keys at time 0.5"),
        ("negative key time", channel_doc("translation", "LINEAR", &[-1.0, 0.5], "VEC3", &[0.0; 6]).into_bytes(),
            |k| matches!(k, GltfErrorKind::Clip { error, .. } if matches!(error.kind, ClipErrorKind::TimeOutOfRange { .. })), "outside"),
        ("NaN key time", channel_doc("translation", "LINEAR", &[0.0, nan], "VEC3", &[0.0; 6]).into_bytes(),
            |k| matches!(k, GltfErrorKind::Clip { error, .. } if matches!(error.kind, ClipErrorKind::NonFiniteTime)), "not finite"),
        ("infinite value", channel_doc("scale", "LINEAR", &[0.0], "VEC3", &[f32::INFINITY, 1.0, 1.0]).into_bytes(),
            |k| matches!(k, GltfErrorKind::Clip { error, .. } if matches!(error.kind, ClipErrorKind::NonFiniteValue)), "scale channel, key 0"),
        ("zero rotation key", channel_doc("rotation", "LINEAR", &[0.0], "VEC4", &[0.0; 4]).into_bytes(),
            |k| matches!(k, GltfErrorKind::Clip { error, .. } if matches!(error.kind, ClipErrorKind::ZeroRotation)), "zero quaternion"),
        ("no keys", channel_doc("translation", "LINEAR", &[0.0], "VEC3", &[0.0; 3]).replace(r#""count": 1"#, r#""count": 0"#).into_bytes(),
            |k| matches!(k, GltfErrorKind::Clip { error, .. } if matches!(error.kind, ClipErrorKind::NoKeys)), "channel has no key"),
    ];

    let mut failures = Vec::new();
    for (label, bytes, check, message) in &cases {
        match import_bytes(bytes) {
            Ok(_) => failures.push(format!("{label}: imported")),
            Err(e) => {
                let text = e.to_string();
                if !check(&e.kind) || !text.contains(message) || !text.starts_with("`test.gltf`: ")
                {
                    failures.push(format!("{label}: got {:?}\n    {text}", e.kind));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn the_caller_sets_the_decoding_budget() {
    // One key: 4 bytes of key times, then 12 of values.
    let doc = channel_doc("translation", "LINEAR", &[0.0], "VEC3", &[1.0, 2.0, 3.0]);
    let budget = |max| ImportOptions {
        max_decoded_bytes: Some(max),
        ..ImportOptions::default()
    };
    let err = import_bytes_with(doc.as_bytes(), &budget(15))
        .err()
        .unwrap();
    assert!(
        matches!(
            err.kind,
            GltfErrorKind::OverBudget {
                accessor: 1,
                bytes: 12,
                used: 4,
                budget: 15
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string().contains("ImportOptions::max_decoded_bytes"),
        "{err}"
    );
    assert!(import_bytes_with(doc.as_bytes(), &budget(16)).is_ok());
}

#[test]
fn scene_option_out_of_range_is_an_error() {
    let options = ImportOptions {
        scene: Some(2),
        ..ImportOptions::default()
    };
    let err = import_bytes_with(
        br#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": []}]}"#,
        &options,
    )
    .err()
    .unwrap();
    assert!(
        matches!(
            err.kind,
            GltfErrorKind::IndexOutOfRange {
                index: 2,
                len: 1,
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("scene (ImportOptions::scene) 2 is out of range (there are 1)"),
        "{err}"
    );
}

#[test]
fn a_missing_external_file_names_its_path() {
    let err = match import_path(&data("missing_buffer.gltf")) {
        Ok(_) => panic!("imported"),
        Err(e) => e,
    };
    assert!(
        matches!(err.kind, GltfErrorKind::MissingBuffer { buffer: 0, .. }),
        "{err}"
    );
    assert!(err.file.ends_with("missing_buffer.gltf"));
    let text = err.to_string();
    assert!(
        text.contains("no-such-file.bin") && text.contains("cannot read"),
        "{text}"
    );
}

#[test]
fn clip_errors_keep_their_source_and_place() {
    let err =
        import_err(channel_doc("translation", "LINEAR", &[1.0, 0.5], "VEC3", &[0.0; 6]).as_bytes());
    assert_eq!(
        err.to_string(),
        "`test.gltf`: animation 0: clip `animation 0`, track 0 (`n`), translation channel, key 1: times are not increasing (0.5 after 1)"
    );
    let source = std::error::Error::source(&err).unwrap();
    assert!(source.to_string().starts_with("clip `animation 0`"));
}

#[test]
fn errors_from_import_file_and_import_slice_agree() {
    let mut world = hecs::World::new();
    let mut library = ClipLibrary::new();
    let options = ImportOptions::default();
    let path = data("missing_buffer.gltf");
    let from_file = import_file(&path, &mut world, &mut library, &options).unwrap_err();
    let bytes = std::fs::read(&path).unwrap();
    let from_slice = import_slice(
        &bytes,
        path.parent(),
        "x",
        &mut world,
        &mut library,
        &options,
    )
    .unwrap_err();
    assert_eq!(from_file.kind.to_string(), from_slice.kind.to_string());
    assert_eq!(from_slice.file, "x");
    assert_eq!(world.len(), 0);
}
