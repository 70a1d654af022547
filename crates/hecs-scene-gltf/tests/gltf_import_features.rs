//! Hand-written documents for what the shipped assets do not exercise:
//! matrices, CUBICSPLINE and STEP, scenes, names, sparse and normalised
//! accessors, external buffers, reports, and playing.

mod support;

use glam::{Quat, Vec3, Vec4};
use hecs_scene_animation::{
    BindError, ClipEnd, ClipLibrary, Interpolation, SampleScratch, advance_players,
    sample_animations, sample_track,
};
use hecs_scene_gltf::{GltfErrorKind, ImportOptions, NotImported, import_file, import_slice};
use hecs_scene_graph::{
    Children, InitialTransform, LocalTransform, Name, Parent, TransformCache, WorldTransform,
    propagate_transforms,
};
use std::f32::consts::FRAC_PI_2;
use support::*;

#[test]
fn matrix_is_decomposed_into_trs() {
    let mut doc = Doc::new();
    let times = doc.floats("SCALAR", &[0.0, 1.0]);
    let values = doc.floats("VEC3", &[1.0, 0.0, 0.0, 1.0, 5.0, 0.0]);
    // Column-major T(1,2,3) · R_y(90°) · S(2,3,4): R_y maps x → −z, z → x.
    let json = doc.gltf(&format!(
        r#""nodes": [
            {{"name": "m", "matrix": [0,0,-2,0, 0,3,0,0, 4,0,0,0, 1,2,3,1], "children": [1]}},
            {{"name": "c", "translation": [1, 0, 0]}},
            {{"name": "mirror", "matrix": [-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}},
            {{"name": "shear", "matrix": [1,0,0,0, 1,1,0,0, 0,0,1,0, 0,0,0,1]}},
            {{"name": "identity matrix, TRS", "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "translation": [5, 0, 0]}},
            {{"name": "projection", "matrix": [1,0,0,0.5, 0,1,0,0, 0,0,1,0, 0,0,0,1]}},
            {{"name": "small shear far away", "matrix": [0.01,0,0,0, 0.005,0.01,0,0, 0,0,0.01,0, 1000,0,0,1]}}
        ],
        {}"#,
        animation(&[(1, "translation", times, values, "LINEAR")])
    ));
    let mut imp = import_bytes(json.as_bytes()).unwrap();
    let local = |imp: &Imported, i: usize| {
        *imp.world
            .get::<&LocalTransform>(imp.scene.node(i).unwrap())
            .unwrap()
    };

    let m = local(&imp, 0);
    assert_vec3(m.translation, Vec3::new(1.0, 2.0, 3.0), 1e-6, "translation");
    assert_vec3(m.scale, Vec3::new(2.0, 3.0, 4.0), 1e-6, "scale");
    assert_same_rotation(
        m.rotation,
        Quat::from_rotation_y(FRAC_PI_2),
        1e-6,
        "rotation",
    );
    assert!((m.rotation.length() - 1.0).abs() < 1e-6);
    assert_eq!(
        imp.world
            .get::<&InitialTransform>(imp.scene.node(0).unwrap())
            .unwrap()
            .0,
        m
    );

    let mirror = local(&imp, 2);
    assert_vec3(
        mirror.scale,
        Vec3::new(-1.0, 1.0, 1.0),
        1e-6,
        "mirror scale",
    );
    assert_same_rotation(mirror.rotation, Quat::IDENTITY, 1e-6, "mirror rotation");
    assert_eq!(local(&imp, 4).translation, Vec3::new(5.0, 0.0, 0.0));
    assert_eq!(
        imp.scene.not_imported,
        [3, 5, 6].map(|node| NotImported::NonTrsMatrix { node })
    );

    // The child's world position is the matrix applied to its translation.
    propagate_transforms(&mut imp.world, &mut TransformCache::new());
    let child = imp.scene.node(1).unwrap();
    let world = imp.world.get::<&WorldTransform>(child).unwrap().translation;
    assert_vec3(
        world,
        Vec3::new(1.0, 2.0, 1.0),
        1e-5,
        "child world position",
    );
    // The animation in the data-URI buffer drives the child.
    let clip = imp.library.get(imp.scene.clips[0].id).unwrap();
    let t = sample_track(&clip.tracks()[0], 0.5, ClipEnd::HOLD, &mut [0; 3])
        .translation
        .unwrap();
    assert_vec3(t, Vec3::new(1.0, 2.5, 0.0), 1e-6, "sampled");
}

/// glTF's cubic Hermite (glTF 2.0 Appendix C), written out here.
fn hermite_ref(v0: Vec4, b0: Vec4, a1: Vec4, v1: Vec4, dt: f32, u: f32) -> Vec4 {
    let (u2, u3) = (u * u, u * u * u);
    (2.0 * u3 - 3.0 * u2 + 1.0) * v0
        + dt * (u3 - 2.0 * u2 + u) * b0
        + (-2.0 * u3 + 3.0 * u2) * v1
        + dt * (u3 - u2) * a1
}

#[test]
fn cubic_spline_keys_are_in_tangent_value_out_tangent() {
    let mut doc = Doc::new();
    let times = doc.floats("SCALAR", &[0.0, 2.0, 3.0]);
    #[rustfmt::skip]
    let translations = doc.floats("VEC3", &[
        9.0, 9.0, 9.0,  0.0, 0.0, 0.0,  1.0, 0.0, 0.0,   // key 0: in, value, out
        0.0, 1.0, 0.0,  2.0, 0.0, 0.0,  0.0, 0.0, 3.0,   // key 1
        -1.0, 0.0, 0.0, 2.0, 2.0, 2.0,  9.0, 9.0, 9.0,   // key 2
    ]);
    let r0 = Quat::IDENTITY;
    let r1 = Quat::from_rotation_z(1.0);
    let r2 = Quat::from_rotation_x(0.5);
    let t = Quat::from_xyzw(0.1, 0.0, 0.2, 0.0);
    let z = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    let rotations: Vec<f32> = [z, r0, t, t, r1, z, z, r2, z]
        .iter()
        .flat_map(|q| q.to_array())
        .collect();
    let rotations = doc.floats("VEC4", &rotations);
    let json = doc.gltf(&format!(
        r#""nodes": [{{"name": "n"}}], {}"#,
        animation(&[
            (0, "translation", times, translations, "CUBICSPLINE"),
            (0, "rotation", times, rotations, "CUBICSPLINE"),
        ])
    ));
    let imp = import_bytes(json.as_bytes()).unwrap();
    let clip = imp.library.get(imp.scene.clips[0].id).unwrap();
    assert_eq!(clip.length(), 3.0);
    let track = &clip.tracks()[0];
    assert_eq!(
        track.translation().unwrap().interpolation(),
        Interpolation::Cubic
    );
    assert_eq!(
        track.rotation().unwrap().interpolation(),
        Interpolation::Cubic
    );
    assert_eq!(
        track.translation().unwrap().values(),
        [Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0), Vec3::splat(2.0)]
    );

    let v = |x: f32, y: f32, z: f32| Vec4::new(x, y, z, 0.0);
    for (time, expected) in [
        (
            0.5,
            hermite_ref(
                v(0.0, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                v(0.0, 1.0, 0.0),
                v(2.0, 0.0, 0.0),
                2.0,
                0.25,
            ),
        ),
        (
            1.0,
            hermite_ref(
                v(0.0, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                v(0.0, 1.0, 0.0),
                v(2.0, 0.0, 0.0),
                2.0,
                0.5,
            ),
        ),
        (
            2.5,
            hermite_ref(
                v(2.0, 0.0, 0.0),
                v(0.0, 0.0, 3.0),
                v(-1.0, 0.0, 0.0),
                v(2.0, 2.0, 2.0),
                1.0,
                0.5,
            ),
        ),
        (2.0, v(2.0, 0.0, 0.0)),
        (5.0, v(2.0, 2.0, 2.0)),
    ] {
        let got = sample_track(track, time, ClipEnd::HOLD, &mut [0; 3])
            .translation
            .unwrap();
        assert_vec3(
            got,
            expected.truncate(),
            1e-5,
            &format!("translation at {time}"),
        );
    }
    // Rotations: the Hermite curve of the quaternions, normalised.
    let q = |q: Quat| Vec4::from(q);
    for (time, expected) in [
        (0.5, hermite_ref(q(r0), q(t), q(t), q(r1), 2.0, 0.25)),
        (2.5, hermite_ref(q(r1), q(z), q(z), q(r2), 1.0, 0.5)),
    ] {
        let got = sample_track(track, time, ClipEnd::HOLD, &mut [0; 3])
            .rotation
            .unwrap();
        assert!((got.length() - 1.0).abs() < 1e-6);
        assert_same_rotation(
            got,
            Quat::from_vec4(expected.normalize()),
            1e-5,
            &format!("rotation at {time}"),
        );
    }
}

#[test]
fn step_holds_the_previous_key() {
    let mut doc = Doc::new();
    let times = doc.floats("SCALAR", &[0.0, 1.0, 2.0]);
    let scales = doc.floats("VEC3", &[1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0]);
    let json = doc.gltf(&format!(
        r#""nodes": [{{}}], {}"#,
        animation(&[(0, "scale", times, scales, "STEP")])
    ));
    let imp = import_bytes(json.as_bytes()).unwrap();
    let clip = imp.library.get(imp.scene.clips[0].id).unwrap();
    let track = &clip.tracks()[0];
    assert_eq!(track.scale().unwrap().interpolation(), Interpolation::Step);
    for (t, s) in [
        (0.0, 1.0),
        (0.99, 1.0),
        (1.0, 2.0),
        (1.5, 2.0),
        (2.0, 3.0),
        (9.0, 3.0),
    ] {
        assert_eq!(
            sample_track(track, t, ClipEnd::HOLD, &mut [0; 3]).scale,
            Some(Vec3::splat(s)),
            "t = {t}"
        );
    }
}

fn two_scene_doc(default_scene: Option<usize>, scenes: bool) -> String {
    let mut doc = Doc::new();
    let times = doc.floats("SCALAR", &[0.0, 1.0]);
    let values = doc.floats("VEC3", &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    let scene = default_scene.map_or(String::new(), |s| format!(r#""scene": {s},"#));
    let scenes = if scenes {
        r#""scenes": [{"nodes": [0]}, {"nodes": [1]}],"#
    } else {
        ""
    };
    doc.gltf(&format!(
        r#"{scene} {scenes}
        "nodes": [{{"name": "zero", "children": [2]}}, {{"name": "one"}}, {{"name": "two"}}],
        {}"#,
        animation(&[
            (2, "translation", times, values, "LINEAR"),
            (1, "translation", times, values, "LINEAR"),
        ])
    ))
}

#[test]
fn the_default_scene_is_imported_and_channels_outside_it_are_reported() {
    let imp = import_bytes(two_scene_doc(Some(1), true).as_bytes()).unwrap();
    let s = &imp.scene;
    assert_eq!(s.scene, Some(1));
    assert_eq!((s.node(0), s.node(2)), (None, None));
    assert_eq!(s.roots, vec![s.node(1).unwrap()]);
    assert_eq!(imp.world.len(), 1);
    assert_eq!(
        s.not_imported,
        vec![NotImported::ChannelOutsideScene {
            animation: 0,
            channel: 0,
            node: 2
        }]
    );
    assert_eq!(s.clips[0].target_nodes, [1]);
}

#[test]
fn scene_option_picks_another_scene() {
    let options = ImportOptions {
        scene: Some(0),
        ..ImportOptions::default()
    };
    let imp = import_bytes_with(two_scene_doc(Some(1), true).as_bytes(), &options).unwrap();
    let s = &imp.scene;
    assert_eq!(s.scene, Some(0));
    assert!(s.node(0).is_some() && s.node(2).is_some() && s.node(1).is_none());
    assert_eq!(
        s.not_imported,
        vec![NotImported::ChannelOutsideScene {
            animation: 0,
            channel: 1,
            node: 1
        }]
    );
    assert_eq!(s.clips[0].target_nodes, [2]);
}

#[test]
fn without_default_scene_scene_0_is_imported_and_without_scenes_every_root() {
    let imp = import_bytes(two_scene_doc(None, true).as_bytes()).unwrap();
    assert_eq!(imp.scene.scene, Some(0));
    assert_eq!(imp.world.len(), 2);

    let imp = import_bytes(two_scene_doc(None, false).as_bytes()).unwrap();
    let s = &imp.scene;
    assert_eq!(s.scene, None);
    assert_eq!(s.roots, vec![s.node(0).unwrap(), s.node(1).unwrap()]);
    assert_eq!(imp.world.len(), 3);
    assert!(s.not_imported.is_empty());
    assert_eq!(s.clips[0].target_nodes, [2, 1]);
    assert_eq!(
        imp.world.get::<&Parent>(s.node(2).unwrap()).unwrap().get(),
        s.node(0).unwrap()
    );
}

#[test]
fn track_targets_are_unique_names_or_node_indices() {
    let mut doc = Doc::new();
    let times = doc.floats("SCALAR", &[0.0]);
    let values = doc.floats("VEC3", &[1.0, 2.0, 3.0]);
    let json = doc.gltf(&format!(
        r##""nodes": [{{"name": "a"}}, {{"name": "a"}}, {{"name": "#0"}}, {{"name": "b"}}, {{"name": ""}}, {{}}],
        {}"##,
        animation(&[
            (0, "translation", times, values, "LINEAR"),
            (1, "translation", times, values, "LINEAR"),
            (2, "translation", times, values, "LINEAR"),
            (3, "translation", times, values, "LINEAR"),
            (4, "translation", times, values, "LINEAR"),
            (5, "translation", times, values, "LINEAR"),
        ])
    ));
    let imp = import_bytes(json.as_bytes()).unwrap();
    let clip = imp.library.get(imp.scene.clips[0].id).unwrap();
    let targets: Vec<&str> = clip.tracks().iter().map(|t| t.target()).collect();
    assert_eq!(targets, ["#0", "#1", "#2", "b", "#4", "#5"]);
    // A single key: a constant clip of length 0.
    assert_eq!(clip.length(), 0.0);
    // `Name` is the glTF name, whether or not it is unique.
    let name = |i: usize| {
        imp.world
            .get::<&Name>(imp.scene.node(i).unwrap())
            .ok()
            .map(|n| n.0.clone())
    };
    assert_eq!(name(0).as_deref(), Some("a"));
    assert_eq!(name(1).as_deref(), Some("a"));
    assert_eq!(name(2).as_deref(), Some("#0"));
    assert_eq!(name(4).as_deref(), Some(""));
    assert_eq!(name(5), None);
}

#[test]
fn non_uniform_scale_parents_of_rotated_children_are_reported() {
    let mut doc = Doc::new();
    let times = doc.floats("SCALAR", &[0.0, 1.0]);
    let r = Quat::from_rotation_z(0.5);
    let rotations = doc.floats("VEC4", &[0.0, 0.0, 0.0, 1.0, r.x, r.y, r.z, r.w]);
    let scales = doc.floats("VEC3", &[1.0, 1.0, 1.0, 1.0, 2.0, 1.0]);
    let rz = format!("[0, 0, {}, {}]", r.z, r.w);
    let json = doc.gltf(&format!(
        r#""nodes": [
            {{"scale": [2, 1, 1], "children": [1]}},
            {{"rotation": {rz}}},
            {{"scale": [2, 2, 2], "children": [3]}},
            {{"rotation": {rz}}},
            {{"scale": [1, 1, 3], "children": [5]}},
            {{"translation": [1, 0, 0]}},
            {{"scale": [1, 2, 1], "children": [7]}},
            {{}},
            {{"children": [9]}},
            {{"rotation": {rz}}},
            {{"scale": [2, 1, 1], "children": [11]}},
            {{"children": [12]}},
            {{"rotation": {rz}}},
            {{"scale": [-1, -1, -1], "children": [14]}},
            {{"rotation": {rz}}}
        ],
        {}"#,
        animation(&[
            (7, "rotation", times, rotations, "LINEAR"),
            (8, "scale", times, scales, "LINEAR"),
        ])
    ));
    let imp = import_bytes(json.as_bytes()).unwrap();
    // 0: rest rotation under (2,1,1); 6: animated rotation under (1,2,1);
    // 8: animated non-uniform scale; 10 is not (its child is not rotated)
    // but 11 is (it inherits (2,1,1)). 2, 13: uniform; 4: child not rotated.
    assert_eq!(imp.scene.non_uniform_scale_parents, [0, 6, 8, 11]);
}

#[test]
fn morph_weight_channels_and_skins_are_reported() {
    let mut doc = Doc::new();
    let times = doc.floats("SCALAR", &[0.0, 1.0]);
    let weights = doc.floats("SCALAR", &[0.0, 1.0]);
    let values = doc.floats("VEC3", &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    let json = doc.gltf(&format!(
        r#""nodes": [{{"name": "face"}}, {{"name": "joint"}}],
        "skins": [{{"joints": [1]}}, {{"joints": [0, 1]}}],
        {}"#,
        animation(&[
            (0, "weights", times, weights, "LINEAR"),
            (1, "translation", times, values, "LINEAR"),
        ])
    ));
    let imp = import_bytes(json.as_bytes()).unwrap();
    assert_eq!(
        imp.scene.not_imported,
        vec![
            NotImported::MorphWeights {
                animation: 0,
                channel: 0,
                node: 0
            },
            NotImported::Skin { skin: 0 },
            NotImported::Skin { skin: 1 },
        ]
    );
    assert_eq!(imp.scene.clips[0].target_nodes, [1]);
    let text = imp.scene.not_imported[0].to_string();
    assert!(text.contains("morph-target weights of node 0"), "{text}");
}

#[test]
fn an_animation_without_imported_channels_is_an_empty_clip() {
    let mut doc = Doc::new();
    let times = doc.floats("SCALAR", &[0.0, 1.0]);
    let weights = doc.floats("SCALAR", &[0.0, 1.0]);
    let json = doc.gltf(&format!(
        r#""nodes": [{{}}], {}"#,
        animation(&[(0, "weights", times, weights, "LINEAR")])
    ));
    let mut imp = import_bytes(json.as_bytes()).unwrap();
    assert_eq!(imp.scene.clips.len(), 1);
    let clip = imp.library.get(imp.scene.clips[0].id).unwrap();
    assert!(clip.tracks().is_empty());
    assert_eq!(clip.length(), 0.0);
    let player = imp.world.spawn(());
    imp.scene
        .play(&mut imp.world, &imp.library, player, 0)
        .unwrap();
}

#[test]
fn sparse_and_normalised_integer_accessors_are_read() {
    let mut doc = Doc::new();
    // Times [0, 1, 5] with a sparse section setting element 2 to 2.
    let base = doc.view(&f32_bytes(&[0.0, 1.0, 5.0]), None);
    let idx = doc.view(&[2u8, 0, 0, 0], None);
    let val = doc.view(&f32_bytes(&[2.0]), None);
    let times = doc.accessor(format!(
        r#"{{"bufferView": {base}, "componentType": 5126, "count": 3, "type": "SCALAR",
            "sparse": {{"count": 1, "indices": {{"bufferView": {idx}, "componentType": 5121}},
                        "values": {{"bufferView": {val}}}}}}}"#
    ));
    // Translations: no buffer view (zeros) and element 1 set to (1, 2, 3).
    let idx16 = doc.view(&1u16.to_le_bytes(), None);
    let val3 = doc.view(&f32_bytes(&[1.0, 2.0, 3.0]), None);
    let translations = doc.accessor(format!(
        r#"{{"componentType": 5126, "count": 3, "type": "VEC3",
            "sparse": {{"count": 1, "indices": {{"bufferView": {idx16}, "componentType": 5123}},
                        "values": {{"bufferView": {val3}}}}}}}"#
    ));
    // Rotations as normalised SHORT, then as normalised BYTE, with a stride.
    let shorts: Vec<u8> = [0i16, 0, 0, 32767, 0, 0, 23170, 23170, 0, 0, 32767, 0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let sview = doc.view(&shorts, None);
    let rot16 = doc.accessor(format!(
        r#"{{"bufferView": {sview}, "componentType": 5122, "normalized": true, "count": 3, "type": "VEC4"}}"#
    ));
    let bytes: Vec<u8> = [[0i8, 0, 0, 127], [0, -127, 0, 0], [-128, 0, 0, 0]]
        .iter()
        .flat_map(|k| k.iter().map(|&b| b as u8).chain([0xAA; 4]))
        .collect();
    let bview = doc.view(&bytes, Some(8));
    let rot8 = doc.accessor(format!(
        r#"{{"bufferView": {bview}, "componentType": 5120, "normalized": true, "count": 3, "type": "VEC4"}}"#
    ));
    let json = doc.gltf(&format!(
        r#""nodes": [{{}}, {{}}], {}"#,
        animation(&[
            (0, "translation", times, translations, "LINEAR"),
            (0, "rotation", times, rot16, "LINEAR"),
            (1, "rotation", times, rot8, "STEP"),
        ])
    ));
    let imp = import_bytes(json.as_bytes()).unwrap();
    let clip = imp.library.get(imp.scene.clips[0].id).unwrap();
    let track = &clip.tracks()[0];
    assert_eq!(track.translation().unwrap().times(), [0.0, 1.0, 2.0]);
    assert_eq!(
        track.translation().unwrap().values(),
        [Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0), Vec3::ZERO]
    );
    let r = track.rotation().unwrap().values();
    assert_same_rotation(r[0], Quat::IDENTITY, 1e-6, "short 0");
    assert_same_rotation(r[1], Quat::from_rotation_z(FRAC_PI_2), 1e-4, "short 1");
    assert_same_rotation(r[2], Quat::from_xyzw(0.0, 0.0, 1.0, 0.0), 1e-6, "short 2");
    let r = clip.tracks()[1].rotation().unwrap().values();
    assert_same_rotation(r[0], Quat::IDENTITY, 1e-6, "byte 0");
    assert_same_rotation(r[1], Quat::from_xyzw(0.0, -1.0, 0.0, 0.0), 1e-6, "byte 1");
    // −128 clamps to −1.
    assert_same_rotation(r[2], Quat::from_xyzw(-1.0, 0.0, 0.0, 0.0), 1e-6, "byte 2");
}

#[test]
fn external_buffers_are_read_relative_to_the_file() {
    let imp = import_path(&data("external.gltf")).unwrap();
    let clip = imp.library.get(imp.scene.clips[0].id).unwrap();
    assert_eq!(clip.name(), "slide");
    let t = sample_track(&clip.tracks()[0], 0.5, ClipEnd::HOLD, &mut [0; 3])
        .translation
        .unwrap();
    assert_eq!(t, Vec3::new(0.0, 0.0, 2.5));

    // The same bytes: with the base directory they import, without it the
    // buffer is missing.
    let bytes = std::fs::read(data("external.gltf")).unwrap();
    let mut world = hecs::World::new();
    let mut library = ClipLibrary::new();
    let options = ImportOptions::default();
    let dir = data("");
    assert!(
        import_slice(
            &bytes,
            Some(&dir),
            "external.gltf",
            &mut world,
            &mut library,
            &options
        )
        .is_ok()
    );
    let err = import_slice(
        &bytes,
        None,
        "external.gltf",
        &mut world,
        &mut library,
        &options,
    )
    .unwrap_err();
    assert!(
        matches!(err.kind, GltfErrorKind::MissingBuffer { buffer: 0, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("external data.bin"), "{err}");
}

#[test]
fn a_hand_built_glb_with_an_unknown_chunk_imports() {
    let times = [0.0f32, 2.0];
    let values = [0.0f32, 0.0, 0.0, 2.0, 0.0, 0.0];
    let mut bin = f32_bytes(&times);
    bin.extend(f32_bytes(&values));
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "nodes": [{{"name": "n"}}],
        {},
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR"}},
                      {{"bufferView": 0, "byteOffset": 8, "componentType": 5126, "count": 2, "type": "VEC3"}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 32}}],
        "buffers": [{{"byteLength": 32}}]}}"#,
        animation(&[(0, "translation", 0, 1, "LINEAR")])
    );
    let mut file = glb(&json, Some(&bin));
    // An extra chunk of an unknown type must be skipped.
    file.extend_from_slice(&4u32.to_le_bytes());
    file.extend_from_slice(b"XTRA");
    file.extend_from_slice(&[1, 2, 3, 4]);
    let len = file.len() as u32;
    file[8..12].copy_from_slice(&len.to_le_bytes());
    let imp = import_bytes(&file).unwrap();
    let clip = imp.library.get(imp.scene.clips[0].id).unwrap();
    assert_eq!(clip.length(), 2.0);
    let t = sample_track(&clip.tracks()[0], 1.0, ClipEnd::HOLD, &mut [0; 3])
        .translation
        .unwrap();
    assert_eq!(t, Vec3::X);
}

#[test]
fn clip_length_is_the_largest_key_time_and_names_default() {
    let mut doc = Doc::new();
    let short = doc.floats("SCALAR", &[0.0, 1.0]);
    let long = doc.floats("SCALAR", &[0.5, 3.0]);
    let values = doc.floats("VEC3", &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    let json = doc.gltf(&format!(
        r#""nodes": [{{}}, {{}}],
        "animations": [
            {{"name": "", "channels": [{{"sampler": 0, "target": {{"node": 0, "path": "translation"}}}},
                                      {{"sampler": 1, "target": {{"node": 1, "path": "scale"}}}}],
              "samplers": [{{"input": {short}, "output": {values}}}, {{"input": {long}, "output": {values}}}]}},
            {{"name": "second", "channels": [], "samplers": []}}
        ]"#
    ));
    let imp = import_bytes(json.as_bytes()).unwrap();
    let clip = imp.library.get(imp.scene.clips[0].id).unwrap();
    assert_eq!(clip.length(), 3.0);
    assert_eq!(clip.name(), "animation 0");
    assert_eq!(imp.scene.clips[1].name, "second");
    assert_eq!(imp.scene.clip_index("second"), Some(1));
}

#[test]
fn play_binds_in_absolute_mode_and_reports_bind_errors() {
    let mut doc = Doc::new();
    let times = doc.floats("SCALAR", &[0.0, 1.0]);
    let values = doc.floats("VEC3", &[0.0, 0.0, 0.0, 0.0, 4.0, 0.0]);
    let json = doc.gltf(&format!(
        r#""nodes": [{{"name": "n", "translation": [7, 0, 0], "scale": [2, 2, 2]}}], {}"#,
        animation(&[(0, "translation", times, values, "LINEAR")])
    ));
    let mut imp = import_bytes(json.as_bytes()).unwrap();
    let player = imp.world.spawn(());
    let state = imp
        .scene
        .play(&mut imp.world, &imp.library, player, 0)
        .unwrap();
    // Half weight: absolute mode blends from the rest pose (7, 0, 0).
    imp.world
        .get::<&mut hecs_scene_animation::AnimationPlayer>(player)
        .unwrap()
        .state_mut(state)
        .unwrap()
        .playback
        .weight = 0.5;
    advance_players(&mut imp.world, &imp.library, 0.5, &mut Vec::new());
    sample_animations(&mut imp.world, &imp.library, &mut SampleScratch::new());
    let node = imp.scene.node(0).unwrap();
    let local = *imp.world.get::<&LocalTransform>(node).unwrap();
    assert_vec3(local.translation, Vec3::new(3.5, 1.0, 0.0), 1e-6, "blended");
    assert_eq!(
        local.scale,
        Vec3::splat(2.0),
        "channels the track lacks keep the rest pose"
    );

    let other = imp.world.spawn(());
    assert_eq!(
        imp.scene.play(&mut imp.world, &imp.library, other, 0),
        Err(BindError::AlreadyAnimated { node, by: player })
    );
    assert_eq!(
        imp.scene.play(&mut imp.world, &imp.library, other, 1),
        Err(BindError::NoSuchClipIndex { index: 1, clips: 1 })
    );
}

#[test]
fn a_failed_import_changes_nothing() {
    let mut doc = Doc::new();
    let good = doc.floats("SCALAR", &[0.0, 1.0]);
    let bad = doc.floats("SCALAR", &[1.0, 0.5]);
    let values = doc.floats("VEC3", &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    let json = doc.gltf(&format!(
        r#""nodes": [{{"children": [1]}}, {{}}],
        "animations": [
            {{"channels": [{{"sampler": 0, "target": {{"node": 0, "path": "translation"}}}}],
              "samplers": [{{"input": {good}, "output": {values}}}]}},
            {{"channels": [{{"sampler": 0, "target": {{"node": 1, "path": "translation"}}}}],
              "samplers": [{{"input": {bad}, "output": {values}}}]}}
        ]"#
    ));
    let mut world = hecs::World::new();
    let mut library = ClipLibrary::new();
    let before = world.spawn((1u32,));
    let err = import_slice(
        json.as_bytes(),
        None,
        "bad.gltf",
        &mut world,
        &mut library,
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(err.kind, GltfErrorKind::Clip { animation: 1, .. }),
        "{err}"
    );
    assert_eq!(world.len(), 1);
    assert!(world.contains(before));
    assert!(library.is_empty());
}

#[test]
fn an_empty_document_imports_nothing() {
    let imp = import_bytes(br#"{"asset": {"version": "2.0"}}"#).unwrap();
    assert_eq!(imp.scene.scene, None);
    assert!(imp.scene.nodes.is_empty() && imp.scene.roots.is_empty() && imp.scene.clips.is_empty());
    assert_eq!(imp.world.len(), 0);
}

#[test]
fn a_deep_chain_imports_without_recursion() {
    let n = 20_000;
    let nodes: Vec<String> = (0..n)
        .map(|i| {
            if i + 1 < n {
                format!(r#"{{"children": [{}], "translation": [1, 0, 0]}}"#, i + 1)
            } else {
                r#"{"translation": [1, 0, 0]}"#.to_owned()
            }
        })
        .collect();
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "nodes": [{}]}}"#,
        nodes.join(",")
    );
    let mut imp = import_bytes(json.as_bytes()).unwrap();
    assert_eq!(imp.world.len() as usize, n);
    assert_eq!(imp.scene.roots.len(), 1);
    propagate_transforms(&mut imp.world, &mut TransformCache::new());
    let leaf = imp.scene.node(n - 1).unwrap();
    assert_eq!(
        imp.world
            .get::<&WorldTransform>(leaf)
            .unwrap()
            .translation
            .x,
        n as f32
    );
    assert!(imp.world.get::<&Children>(leaf).unwrap().is_empty());
}

#[test]
fn import_file_names_the_file_in_errors() {
    let path = data("does-not-exist.glb");
    let mut world = hecs::World::new();
    let mut library = ClipLibrary::new();
    let err = import_file(&path, &mut world, &mut library, &ImportOptions::default()).unwrap_err();
    assert!(matches!(err.kind, GltfErrorKind::Io(_)));
    assert_eq!(err.file, path.display().to_string());
    assert!(
        err.to_string()
            .starts_with(&format!("`{}`: cannot read the file", path.display())),
        "{err}"
    );
    assert!(std::error::Error::source(&err).is_some());
}
