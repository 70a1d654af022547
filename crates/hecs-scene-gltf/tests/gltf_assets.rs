//! The shipped sample assets (`assets/gltf`, see its ATTRIBUTION.md):
//! structure, rest poses, and sampled values against values computed here
//! from the raw accessor bytes.

mod support;

use glam::{Quat, Vec3};
use gltf::json::Value;
use hecs_scene_animation::{
    ClipEnd, Interpolation, RotationMode, SampleScratch, advance_players, sample_animations,
    sample_track,
};
use hecs_scene_gltf::NotImported;
use hecs_scene_graph::{Children, InitialTransform, LocalTransform, Name, Parent};
use support::*;

/// Every channel of every animation, sampled by the library at the key
/// times, between them and outside them, against lerp / slerp computed
/// from the raw accessor data.
fn check_all_channels(imported: &Imported, json: &Value, buffers: &[Vec<u8>]) -> usize {
    let mut checked = 0;
    for (a, animation) in json["animations"].as_array().unwrap().iter().enumerate() {
        let clip = &imported.scene.clips[a];
        let built = imported.library.get(clip.id).unwrap();
        for channel in animation["channels"].as_array().unwrap() {
            let node = channel["target"]["node"].as_u64().unwrap() as usize;
            let path = channel["target"]["path"].as_str().unwrap();
            let sampler = &animation["samplers"][channel["sampler"].as_u64().unwrap() as usize];
            assert_eq!(
                sampler["interpolation"].as_str().unwrap_or("LINEAR"),
                "LINEAR"
            );
            let times: Vec<f32> =
                read_accessor(json, buffers, sampler["input"].as_u64().unwrap() as usize)
                    .into_iter()
                    .map(|v| v[0])
                    .collect();
            let values = read_accessor(json, buffers, sampler["output"].as_u64().unwrap() as usize);
            let track = clip.target_nodes.iter().position(|&n| n == node).unwrap();
            let track = &built.tracks()[track];
            assert_eq!(track.rotation_mode(), RotationMode::Slerp);

            let mut probes = vec![times[0] - 1.0, *times.last().unwrap() + 1.0];
            for w in times.windows(2) {
                probes.extend([w[0], w[0] + 0.25 * (w[1] - w[0]), 0.5 * (w[0] + w[1])]);
            }
            probes.push(*times.last().unwrap());
            for &t in &probes {
                let sample = sample_track(track, t, ClipEnd::HOLD, &mut [0; 3]);
                let (k, u) = locate_ref(&times, t);
                let next = (k + 1).min(values.len() - 1);
                let what = format!("animation {a}, node {node}, {path}, t = {t}");
                match path {
                    "translation" | "scale" => {
                        let expected = lerp_ref(&values[k], &values[next], u);
                        let got = if path == "scale" {
                            sample.scale
                        } else {
                            sample.translation
                        };
                        assert_vec3(
                            got.unwrap(),
                            expected,
                            1e-4 * expected.length().max(1.0),
                            &what,
                        );
                    }
                    "rotation" => {
                        let expected = slerp_ref(&values[k], &values[next], u);
                        assert_same_rotation(sample.rotation.unwrap(), expected, 2e-5, &what);
                    }
                    other => panic!("unexpected path {other}"),
                }
                checked += 1;
            }
        }
    }
    checked
}

#[test]
fn fox_imports_26_nodes_with_names_and_hierarchy() {
    let bytes = std::fs::read(asset("Fox.glb")).unwrap();
    let (json, _) = split_glb(&bytes);
    let fox = import_path(&asset("Fox.glb")).unwrap();
    let scene = &fox.scene;

    assert_eq!(scene.scene, Some(0));
    assert_eq!(scene.nodes.len(), 26);
    assert!(scene.nodes.iter().all(Option::is_some));
    assert_eq!(fox.world.len(), 26);
    assert_eq!(
        scene.roots,
        vec![scene.node(0).unwrap(), scene.node(1).unwrap()]
    );

    for (i, node) in json["nodes"].as_array().unwrap().iter().enumerate() {
        let e = scene.node(i).unwrap();
        assert_eq!(
            fox.world.get::<&Name>(e).unwrap().as_str(),
            node["name"].as_str().unwrap(),
            "node {i}"
        );
        let children: Vec<_> = node["children"]
            .as_array()
            .map(|c| {
                c.iter()
                    .map(|c| scene.node(c.as_u64().unwrap() as usize).unwrap())
                    .collect()
            })
            .unwrap_or_default();
        assert_eq!(
            fox.world.get::<&Children>(e).unwrap().as_slice(),
            &children[..],
            "children of node {i}"
        );
    }
    // root → _rootJoint → b_Root_00 → b_Hip_01 → spine, tail, two legs.
    let parent = |i: usize| {
        fox.world
            .get::<&Parent>(scene.node(i).unwrap())
            .ok()
            .map(|p| p.get())
    };
    assert_eq!(parent(0), None);
    assert_eq!(parent(1), None);
    assert_eq!(parent(2), scene.node(0));
    assert_eq!(parent(3), scene.node(2));
    assert_eq!(parent(4), scene.node(3));
    let hip_children: Vec<_> = [5, 15, 18, 22].map(|i| scene.node(i).unwrap()).to_vec();
    assert_eq!(
        fox.world
            .get::<&Children>(scene.node(4).unwrap())
            .unwrap()
            .as_slice(),
        &hip_children[..]
    );

    // The 24 joints of the skin are all imported nodes; the skin itself is reported.
    let joints = json["skins"][0]["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 24);
    assert!(
        joints
            .iter()
            .all(|j| scene.node(j.as_u64().unwrap() as usize).is_some())
    );
    assert_eq!(scene.not_imported, vec![NotImported::Skin { skin: 0 }]);
    assert!(scene.non_uniform_scale_parents.is_empty());
}

#[test]
fn fox_rest_pose_is_the_gltf_trs() {
    let bytes = std::fs::read(asset("Fox.glb")).unwrap();
    let (json, _) = split_glb(&bytes);
    let fox = import_path(&asset("Fox.glb")).unwrap();
    for (i, node) in json["nodes"].as_array().unwrap().iter().enumerate() {
        let e = fox.scene.node(i).unwrap();
        let local = *fox.world.get::<&LocalTransform>(e).unwrap();
        let initial = fox.world.get::<&InitialTransform>(e).unwrap().0;
        assert_eq!(local, initial, "node {i}");
        let f = |v: &Value| v.as_f64().unwrap() as f32;
        let t = node["translation"]
            .as_array()
            .map_or(Vec3::ZERO, |a| Vec3::new(f(&a[0]), f(&a[1]), f(&a[2])));
        let r: Vec<f32> = node["rotation"]
            .as_array()
            .map_or(vec![0.0, 0.0, 0.0, 1.0], |a| a.iter().map(f).collect());
        assert_eq!(local.translation, t, "node {i}");
        assert_eq!(local.scale, Vec3::ONE, "node {i}");
        assert_same_rotation(local.rotation, unit_ref(&r), 1e-6, &format!("node {i}"));
        assert!((local.rotation.length() - 1.0).abs() < 1e-6);
    }
}

#[test]
fn fox_has_three_clips_of_21_linear_channels() {
    let fox = import_path(&asset("Fox.glb")).unwrap();
    let names: Vec<&str> = fox.scene.clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["Survey", "Walk", "Run"]);
    assert_eq!(fox.library.len(), 3);
    let lengths = [3.416_666_7_f32, 0.708_333_3, 1.158_333_3];
    for (clip, length) in fox.scene.clips.iter().zip(lengths) {
        let built = fox.library.get(clip.id).unwrap();
        assert_eq!(built.name(), clip.name);
        assert!(
            (built.length() - length).abs() < 1e-6,
            "{}: {}",
            clip.name,
            built.length()
        );
        // 21 channels on 20 nodes: 20 rotations and one translation (the hips).
        assert_eq!(built.tracks().len(), 20);
        assert_eq!(clip.targets.len(), 20);
        assert_eq!(clip.target_nodes.len(), 20);
        let rotations = built
            .tracks()
            .iter()
            .filter(|t| t.rotation().is_some())
            .count();
        let translations: Vec<&str> = built
            .tracks()
            .iter()
            .filter(|t| t.translation().is_some())
            .map(|t| t.target())
            .collect();
        let scales = built
            .tracks()
            .iter()
            .filter(|t| t.scale().is_some())
            .count();
        assert_eq!((rotations, translations.len(), scales), (20, 1, 0));
        assert_eq!(translations, ["b_Hip_01"]);
        for track in built.tracks() {
            for i in [
                track.translation().map(|c| c.interpolation()),
                track.rotation().map(|c| c.interpolation()),
            ]
            .into_iter()
            .flatten()
            {
                assert_eq!(i, Interpolation::Linear);
            }
        }
        // Names are unique in the Fox, so tracks are named after the nodes.
        for (track, &e) in built.tracks().iter().zip(&clip.targets) {
            assert_eq!(fox.world.get::<&Name>(e).unwrap().as_str(), track.target());
        }
    }
}

#[test]
fn fox_samples_match_lerp_and_slerp_of_the_raw_keys() {
    let bytes = std::fs::read(asset("Fox.glb")).unwrap();
    let (json, bin) = split_glb(&bytes);
    let fox = import_path(&asset("Fox.glb")).unwrap();
    let checked = check_all_channels(&fox, &json, &[bin]);
    assert!(checked > 1000, "{checked}");
}

#[test]
fn fox_walk_played_in_absolute_mode_poses_the_nodes() {
    let bytes = std::fs::read(asset("Fox.glb")).unwrap();
    let (json, bin) = split_glb(&bytes);
    let mut fox = import_path(&asset("Fox.glb")).unwrap();
    let walk = fox.scene.clip_index("Walk").unwrap();
    let player = fox.world.spawn(());
    fox.scene
        .play(&mut fox.world, &fox.library, player, walk)
        .unwrap();
    let t = 0.3;
    advance_players(&mut fox.world, &fox.library, t, &mut Vec::new());
    sample_animations(&mut fox.world, &fox.library, &mut SampleScratch::new());

    let animation = &json["animations"][walk];
    for channel in animation["channels"].as_array().unwrap() {
        let node = channel["target"]["node"].as_u64().unwrap() as usize;
        let sampler = &animation["samplers"][channel["sampler"].as_u64().unwrap() as usize];
        let times: Vec<f32> = read_accessor(
            &json,
            std::slice::from_ref(&bin),
            sampler["input"].as_u64().unwrap() as usize,
        )
        .into_iter()
        .map(|v| v[0])
        .collect();
        let values = read_accessor(
            &json,
            std::slice::from_ref(&bin),
            sampler["output"].as_u64().unwrap() as usize,
        );
        let (k, u) = locate_ref(&times, t);
        let local = *fox
            .world
            .get::<&LocalTransform>(fox.scene.node(node).unwrap())
            .unwrap();
        match channel["target"]["path"].as_str().unwrap() {
            "rotation" => assert_same_rotation(
                local.rotation,
                slerp_ref(&values[k], &values[k + 1], u),
                2e-5,
                "rotation",
            ),
            _ => assert_vec3(
                local.translation,
                lerp_ref(&values[k], &values[k + 1], u),
                1e-3,
                "translation",
            ),
        }
    }
    // Nodes the walk does not drive keep their rest pose.
    let head_root = fox.scene.node(2).unwrap();
    assert_eq!(
        *fox.world.get::<&LocalTransform>(head_root).unwrap(),
        fox.world.get::<&InitialTransform>(head_root).unwrap().0
    );
}

fn shipped_gltf(name: &str) -> (Value, Vec<Vec<u8>>) {
    let json: Value =
        gltf::json::deserialize::from_slice(&std::fs::read(asset(name)).unwrap()).unwrap();
    let buffers = json["buffers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| decode_data_uri(b["uri"].as_str().unwrap()))
        .collect();
    (json, buffers)
}

#[test]
fn box_animated_has_a_three_level_hierarchy() {
    let boxes = import_path(&asset("BoxAnimated.gltf")).unwrap();
    let s = &boxes.scene;
    assert_eq!(s.nodes.len(), 4);
    assert_eq!(s.roots, vec![s.node(3).unwrap(), s.node(0).unwrap()]);
    let parent = |i: usize| {
        boxes
            .world
            .get::<&Parent>(s.node(i).unwrap())
            .ok()
            .map(|p| p.get())
    };
    assert_eq!(parent(1), s.node(0));
    assert_eq!(parent(2), s.node(1));
    assert_eq!(parent(3), None);
    // No names in the file: no `Name`, tracks named by node index.
    assert!(
        s.nodes
            .iter()
            .flatten()
            .all(|&e| boxes.world.get::<&Name>(e).is_err())
    );
    assert_eq!(s.clips.len(), 1);
    assert_eq!(s.clips[0].name, "animation 0");
    let clip = boxes.library.get(s.clips[0].id).unwrap();
    let targets: Vec<&str> = clip.tracks().iter().map(|t| t.target()).collect();
    assert_eq!(targets, ["#2", "#0"]);
    assert_eq!(s.clips[0].target_nodes, [2, 0]);
    assert_eq!(s.clips[0].targets, [s.node(2).unwrap(), s.node(0).unwrap()]);
    assert!((clip.length() - 3.708_33).abs() < 1e-5);
    assert!(s.not_imported.is_empty());
    // The rest rotation [-0, -0, -0, -1] is the identity rotation.
    let rest = boxes
        .world
        .get::<&LocalTransform>(s.node(0).unwrap())
        .unwrap()
        .rotation;
    assert_same_rotation(rest, Quat::IDENTITY, 0.0, "rest");
}

#[test]
fn box_animated_translation_and_rotation_keep_their_own_key_times() {
    let (json, buffers) = shipped_gltf("BoxAnimated.gltf");
    let boxes = import_path(&asset("BoxAnimated.gltf")).unwrap();
    let clip = boxes.library.get(boxes.scene.clips[0].id).unwrap();
    let rotation = clip.tracks()[0].rotation().unwrap();
    let translation = clip.tracks()[1].translation().unwrap();
    assert_eq!(rotation.times(), [1.25, 2.5]);
    assert_eq!(translation.times(), [0.0, 1.25, 2.5, 3.708_33]);
    assert!(clip.tracks()[0].translation().is_none() && clip.tracks()[1].rotation().is_none());

    // By hand: the rotation goes from [0,0,0,-1] to [1,0,0,~0]; their dot is
    // slightly negative, so the shortest path negates the second key.
    let track = &clip.tracks()[0];
    let half = sample_track(track, 1.875, ClipEnd::HOLD, &mut [0; 3])
        .rotation
        .unwrap();
    let s = std::f32::consts::FRAC_1_SQRT_2;
    assert_same_rotation(half, Quat::from_xyzw(-s, 0.0, 0.0, -s), 1e-6, "half way");
    assert_same_rotation(
        sample_track(track, 0.5, ClipEnd::HOLD, &mut [0; 3])
            .rotation
            .unwrap(),
        Quat::IDENTITY,
        0.0,
        "before",
    );
    assert_same_rotation(
        sample_track(track, 3.0, ClipEnd::HOLD, &mut [0; 3])
            .rotation
            .unwrap(),
        Quat::from_xyzw(1.0, 0.0, 0.0, 0.0),
        1e-6,
        "after",
    );
    let t = sample_track(&clip.tracks()[1], 0.625, ClipEnd::HOLD, &mut [0; 3])
        .translation
        .unwrap();
    assert_vec3(
        t,
        Vec3::new(0.0, 1.26, 0.0),
        1e-6,
        "translation half way up",
    );

    assert!(check_all_channels(&boxes, &json, &buffers) > 10);
}

#[test]
fn animated_triangle_rotation_keys_are_normalised() {
    let (json, buffers) = shipped_gltf("AnimatedTriangle.gltf");
    let tri = import_path(&asset("AnimatedTriangle.gltf")).unwrap();
    let clip = tri.library.get(tri.scene.clips[0].id).unwrap();
    assert_eq!(tri.scene.clips[0].name, "animation 0");
    assert_eq!(clip.length(), 1.0);
    let rotation = clip.tracks()[0].rotation().unwrap();
    let raw = read_accessor(&json, &buffers, 3);
    assert!(
        (Quat::from_slice(&raw[1]).length() - 1.0).abs() > 1e-4,
        "the file's keys are not unit"
    );
    for (key, raw) in rotation.values().iter().zip(&raw) {
        assert!((key.length() - 1.0).abs() < 1e-6);
        assert_same_rotation(*key, unit_ref(raw), 1e-6, "key");
    }
    // 45° about Z at t = 0.125; the last segment takes the short way.
    let track = &clip.tracks()[0];
    let q = sample_track(track, 0.125, ClipEnd::HOLD, &mut [0; 3])
        .rotation
        .unwrap();
    assert_same_rotation(
        q,
        Quat::from_rotation_z(std::f32::consts::FRAC_PI_4),
        1e-5,
        "t = 0.125",
    );
    let q = sample_track(track, 0.875, ClipEnd::HOLD, &mut [0; 3])
        .rotation
        .unwrap();
    assert_same_rotation(
        q,
        Quat::from_rotation_z(-std::f32::consts::FRAC_PI_4),
        1e-5,
        "t = 0.875",
    );
    assert!(check_all_channels(&tri, &json, &buffers) > 10);
}

#[test]
fn each_asset_imports_into_one_world_side_by_side() {
    let mut world = hecs::World::new();
    let mut library = hecs_scene_animation::ClipLibrary::new();
    let options = hecs_scene_gltf::ImportOptions::default();
    let mut players = Vec::new();
    for name in ["Fox.glb", "BoxAnimated.gltf", "AnimatedTriangle.gltf"] {
        let scene =
            hecs_scene_gltf::import_file(&asset(name), &mut world, &mut library, &options).unwrap();
        let player = world.spawn(());
        scene.play(&mut world, &library, player, 0).unwrap();
        players.push(player);
    }
    assert_eq!(world.len(), 26 + 4 + 1 + 3);
    assert_eq!(library.len(), 5);
}
