//! The scene-file round trip (`hecs_scene::file`): load → save → load gives
//! the same world (local and initial transforms, inherit flags, fixed yaw
//! axes, names, parents and children order, bit for bit) and equal clips,
//! so the same sampled poses bit for bit.
//!
//! First a property test over random scenes (forests listed in any order,
//! random transforms, initial states, axes and clips in both track forms),
//! then every shipped asset: the glTF files converted as the CLI converts
//! them, and the oracle's scene files.

use hecs::{Entity, World};
use hecs_scene::animation::{
    AnimationPlayer, ClipLibrary, LoadedClip, LoopMode, SampleScratch, remove_player,
    sample_animations,
};
use hecs_scene::file::{
    AfterLastKeyDesc, AnimationDesc, ApplyModeDesc, ChannelDesc, InterpolationDesc, KeyframeDesc,
    LoadedFile, MarkerDesc, NodeDesc, RotationInterpolationDesc, SceneFile, TrackDesc, TrsDesc,
    load_scene, save_scene,
};
use hecs_scene::gltf::{ImportOptions, import_file};
use hecs_scene::{
    FixedYawAxis, Inherit, InitialTransform, LocalTransform, Name, TransformCache, WorldTransform,
    propagate_transforms,
};
use hecs_scene_tests::raw_children;
use proptest::prelude::*;
use proptest::sample::Index;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------------------
// Worlds and samples as bits
// ---------------------------------------------------------------------------

fn bits<const N: usize>(v: [f32; N]) -> [u32; N] {
    v.map(f32::to_bits)
}

/// A translation, rotation and scale as bits.
type TrsBits = ([u32; 3], [u32; 4], [u32; 3]);

fn trs_bits(l: LocalTransform) -> TrsBits {
    (
        bits(l.translation.to_array()),
        bits(l.rotation.to_array()),
        bits(l.scale.to_array()),
    )
}

fn world_bits(w: WorldTransform) -> TrsBits {
    trs_bits(LocalTransform::new(w.translation, w.rotation, w.scale))
}

/// Everything the round trip keeps of one node, as raw components, bit for
/// bit; parent and children as indices into the node list.
#[derive(Debug, PartialEq)]
struct NodeBits {
    name: Option<String>,
    local: Option<TrsBits>,
    initial: Option<TrsBits>,
    inherit: Option<Inherit>,
    fixed_yaw_axis: Option<[u32; 3]>,
    /// `Some(None)`: a parent outside the list.
    parent: Option<Option<usize>>,
    children: Vec<Option<usize>>,
}

fn describe(world: &World, nodes: &[Entity]) -> Vec<NodeBits> {
    let index: HashMap<Entity, usize> = nodes.iter().enumerate().map(|(i, &e)| (e, i)).collect();
    nodes
        .iter()
        .map(|&e| {
            let r = world.entity(e).expect("a live node");
            NodeBits {
                name: r.get::<&Name>().map(|n| n.0.clone()),
                local: r.get::<&LocalTransform>().map(|l| trs_bits(*l)),
                initial: r.get::<&InitialTransform>().map(|i| trs_bits(i.0)),
                inherit: r.get::<&Inherit>().map(|i| *i),
                fixed_yaw_axis: r.get::<&FixedYawAxis>().map(|a| bits(a.0.to_array())),
                parent: hecs_scene::parent_of(world, e).map(|p| index.get(&p).copied()),
                children: raw_children(world, e)
                    .iter()
                    .map(|c| index.get(c).copied())
                    .collect(),
            }
        })
        .collect()
}

/// How a clip is played for one sample: loop mode and weight.
type Setting = (LoopMode, f32);

/// The local and world transforms of `nodes`, bit for bit, after playing
/// `clip` alone at each of `times` under each of `settings` (the way
/// `hecs-scene sample` drives it); the player is removed after.
fn samples(
    world: &mut World,
    library: &ClipLibrary,
    nodes: &[Entity],
    clip: &LoadedClip,
    times: &[f32],
    settings: &[Setting],
) -> Vec<(TrsBits, TrsBits)> {
    let player = world.spawn(());
    let state = clip.play(world, library, player).expect("binds");
    let (mut cache, mut scratch) = (TransformCache::new(), SampleScratch::new());
    let mut out = Vec::new();
    for &(loop_mode, weight) in settings {
        for &t in times {
            {
                let mut p = world.get::<&mut AnimationPlayer>(player).unwrap();
                let s = p.state_mut(state).unwrap();
                s.playback.loop_mode = loop_mode;
                s.playback.weight = weight;
                s.playback.set_time(t);
            }
            let report = sample_animations(world, library, &mut scratch);
            assert!(report.events.is_empty(), "{:?}", report.events);
            propagate_transforms(world, &mut cache);
            out.extend(nodes.iter().map(|&e| {
                let local = *world.get::<&LocalTransform>(e).unwrap();
                let derived = *world.get::<&WorldTransform>(e).unwrap();
                (trs_bits(local), world_bits(derived))
            }));
        }
    }
    remove_player(world, player);
    out
}

/// A loaded scene: its world, library, node list (the saved order) and
/// clips.
struct Loaded {
    world: World,
    library: ClipLibrary,
    nodes: Vec<Entity>,
    clips: Vec<LoadedClip>,
}

impl Loaded {
    fn from_json(json: &str, source: &str) -> Result<Self, String> {
        let mut world = World::new();
        let mut library = ClipLibrary::new();
        let LoadedFile {
            nodes, animations, ..
        } = load_scene(json, source, &mut world, &mut library)
            .map_err(|e| format!("{e}\n{json}"))?;
        Ok(Self {
            world,
            library,
            nodes,
            clips: animations,
        })
    }

    fn save(&self) -> Result<SceneFile, String> {
        let clips: Vec<_> = self.clips.iter().map(|c| (c.id, c.mode)).collect();
        save_scene(&self.world, &self.nodes, &self.library, &clips).map_err(|e| e.to_string())
    }
}

/// Saves `first`, checks the text parses back to the same description,
/// loads it, and checks that the second load has the same nodes and clips
/// as `first` and saves to the same text. Returns the second load.
fn round_trip(first: &Loaded, source: &str) -> Result<Loaded, TestCaseError> {
    let saved = first.save().map_err(TestCaseError::fail)?;
    let text = saved.to_json_pretty();
    let parsed = SceneFile::from_json(&text, source).map_err(|e| e.to_string());
    prop_assert_eq!(parsed.as_ref(), Ok(&saved), "{}", text);
    let second = Loaded::from_json(&text, source).map_err(TestCaseError::fail)?;
    prop_assert_eq!(
        describe(&first.world, &first.nodes),
        describe(&second.world, &second.nodes),
        "{}",
        text
    );
    prop_assert_eq!(first.clips.len(), second.clips.len());
    for (a, b) in first.clips.iter().zip(&second.clips) {
        prop_assert_eq!((&a.name, a.mode), (&b.name, b.mode));
        let index = |c: &LoadedClip, nodes: &[Entity]| -> Vec<Option<usize>> {
            let at = |e| nodes.iter().position(|&n| n == e);
            c.targets.iter().map(|&e| at(e)).collect()
        };
        prop_assert_eq!(index(a, &first.nodes), index(b, &second.nodes));
        prop_assert_eq!(
            first.library.get(a.id),
            second.library.get(b.id),
            "clip {}: {}",
            a.name,
            text
        );
    }
    let again = second.save().map_err(TestCaseError::fail)?;
    prop_assert_eq!(again.to_json_pretty(), text);
    Ok(second)
}

/// Asserts that every clip of `a` and `b` (their `i`-th clips are the same
/// clip) samples the same bits at the times `times(clip length, key
/// times)` under each of `settings`.
fn same_samples(
    a: &mut Loaded,
    b: &mut Loaded,
    times: impl Fn(f32, &[f32]) -> Vec<f32>,
    settings: &[Setting],
) -> Result<(), TestCaseError> {
    // The rest pose first (no clip played).
    for l in [&mut *a, &mut *b] {
        propagate_transforms(&mut l.world, &mut TransformCache::new());
    }
    let rest = |l: &Loaded| -> Vec<TrsBits> {
        let world = |&e| world_bits(*l.world.get::<&WorldTransform>(e).unwrap());
        l.nodes.iter().map(world).collect()
    };
    prop_assert_eq!(rest(a), rest(b), "rest pose");
    for i in 0..a.clips.len() {
        let clip = a.library.get(a.clips[i].id).unwrap();
        let at = times(clip.length(), &key_times(clip));
        let sa = samples(
            &mut a.world,
            &a.library,
            &a.nodes,
            &a.clips[i],
            &at,
            settings,
        );
        let sb = samples(
            &mut b.world,
            &b.library,
            &b.nodes,
            &b.clips[i],
            &at,
            settings,
        );
        let n = a.nodes.len().max(1);
        for (k, (x, y)) in sa.iter().zip(&sb).enumerate() {
            let (sample, node) = (k / n, k % n);
            let (setting, t) = (sample / at.len(), at[sample % at.len()]);
            prop_assert_eq!(
                x,
                y,
                "clip {} at t = {} under {:?}: node {}",
                a.clips[i].name,
                t,
                settings[setting],
                node
            );
        }
        prop_assert_eq!(sa.len(), sb.len());
    }
    Ok(())
}

/// Every key time of every channel of `clip`, sorted, without repeats.
fn key_times(clip: &hecs_scene::animation::Clip) -> Vec<f32> {
    let mut times: Vec<f32> = clip
        .tracks()
        .iter()
        .flat_map(|t| {
            let tr = t.translation().map(|c| c.times());
            let r = t.rotation().map(|c| c.times());
            let s = t.scale().map(|c| c.times());
            [tr, r, s].into_iter().flatten().flatten().copied()
        })
        .collect();
    times.sort_by(f32::total_cmp);
    times.dedup();
    times
}

/// Before the first key, on every key, between keys, after the last key,
/// at the length and past it.
fn probe_times(length: f32, keys: &[f32]) -> Vec<f32> {
    let mut at = vec![0.0, length, 1.5 * length];
    if let (Some(&first), Some(&last)) = (keys.first(), keys.last()) {
        at.push(0.5 * first);
        at.push(0.5 * (last + length));
    }
    at.extend(keys);
    at.extend(keys.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    at.extend(keys.windows(2).map(|w| w[0] + 0.25 * (w[1] - w[0])));
    at
}

// ---------------------------------------------------------------------------
// Random scenes
// ---------------------------------------------------------------------------

type V3 = [f32; 3];
type Q = [f32; 4];

/// A finite number: mostly moderate, sometimes zero, negative zero, tiny,
/// subnormal or large.
fn number() -> impl Strategy<Value = f32> + Clone {
    prop_oneof![
        8 => -100.0f32..100.0,
        1 => Just(0.0f32),
        1 => Just(-0.0f32),
        1 => prop::sample::select(vec![
            1e-7f32, -3.5e-38, 1e-40, 1e-45, 0.1, 1.0 / 3.0, 123_456.79, -1e20, f32::MAX, f32::MIN_POSITIVE,
        ]),
    ]
}

fn vec3() -> impl Strategy<Value = V3> + Clone {
    [number(), number(), number()]
}

/// A non-zero vector: a unit one from a random direction, or a raw one.
fn axis() -> impl Strategy<Value = V3> + Clone {
    prop_oneof![
        [-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0].prop_map(|v| {
            let v = glam::Vec3::from_array(v)
                .try_normalize()
                .unwrap_or(glam::Vec3::Y);
            v.to_array()
        }),
        vec3().prop_map(|v| if v.iter().all(|c| c.abs() < 1e-3) {
            [0.0, 3.0, 4.0]
        } else {
            v
        }),
    ]
}

/// A unit quaternion from a random axis and angle, or a raw non-zero one.
fn quat() -> impl Strategy<Value = Q> + Clone {
    prop_oneof![
        3 => (axis(), -7.0f32..7.0).prop_map(|(axis, angle)| {
            let axis = glam::Vec3::from_array(axis).normalize();
            glam::Quat::from_axis_angle(axis, angle).to_array()
        }),
        1 => [-3.0f32..3.0, -3.0f32..3.0, -3.0f32..3.0, -3.0f32..3.0].prop_map(|q| {
            if q.iter().all(|c| c.abs() < 1e-3) { [0.0, 0.0, 0.0, -2.0] } else { q }
        }),
    ]
}

fn trs() -> impl Strategy<Value = TrsDesc> {
    (vec3(), quat(), vec3()).prop_map(|(translation, rotation, scale)| TrsDesc {
        translation,
        rotation,
        scale,
    })
}

#[derive(Clone, Debug)]
enum InitialSpec {
    LeftOut,
    /// Written, equal to the node's TRS.
    SameAsTrs,
    Other(TrsDesc),
}

#[derive(Clone, Debug)]
struct NodeSpec {
    /// The parent among the nodes before it (in the generated forest's
    /// order, not the file's).
    parent: Option<Index>,
    /// Where it goes in the file.
    order: u8,
    trs: TrsDesc,
    inherit: (bool, bool),
    initial: InitialSpec,
    fixed_yaw_axis: Option<V3>,
}

fn node_spec() -> impl Strategy<Value = NodeSpec> {
    let initial = prop_oneof![
        Just(InitialSpec::LeftOut),
        Just(InitialSpec::SameAsTrs),
        trs().prop_map(InitialSpec::Other),
    ];
    (
        proptest::option::weighted(0.7, any::<Index>()),
        any::<u8>(),
        trs(),
        any::<(bool, bool)>(),
        initial,
        proptest::option::of(axis()),
    )
        .prop_map(
            |(parent, order, trs, inherit, initial, fixed_yaw_axis)| NodeSpec {
                parent,
                order,
                trs,
                inherit,
                initial,
                fixed_yaw_axis,
            },
        )
}

fn interpolation() -> impl Strategy<Value = InterpolationDesc> {
    prop::sample::select(vec![
        InterpolationDesc::Step,
        InterpolationDesc::Linear,
        InterpolationDesc::Spline,
        InterpolationDesc::Cubic,
    ])
}

fn rotation_interpolation() -> impl Strategy<Value = RotationInterpolationDesc> {
    prop::sample::select(vec![
        RotationInterpolationDesc::Linear,
        RotationInterpolationDesc::Spherical,
    ])
}

/// A key time as a fraction of the clip's length: often an end.
fn fraction() -> impl Strategy<Value = f32> {
    prop_oneof![Just(0.0f32), Just(-0.0f32), Just(1.0f32), 0.0f32..=1.0]
}

/// Keys of one channel (fraction, value, in-tangent, out-tangent), its
/// interpolation (`None`: the animation's).
type ChannelSpec<T> = (Option<InterpolationDesc>, Vec<(f32, T, T, T)>);

fn channel_spec<T: std::fmt::Debug + Clone>(
    value: impl Strategy<Value = T> + Clone,
    tangent: impl Strategy<Value = T> + Clone,
) -> impl Strategy<Value = ChannelSpec<T>> {
    (
        proptest::option::of(interpolation()),
        prop::collection::vec((fraction(), value, tangent.clone(), tangent), 1..5),
    )
}

/// A keyframe: its time as a fraction of the length and the fields given.
type KeySpec = (f32, Option<V3>, Option<Q>, Option<V3>);

#[derive(Clone, Debug)]
struct TrackSpec {
    node: Index,
    /// The keyframes form (unless the animation is cubic).
    keyframes: bool,
    rotation_interpolation: Option<RotationInterpolationDesc>,
    keys: Vec<KeySpec>,
    translation: Option<ChannelSpec<V3>>,
    rotation: Option<ChannelSpec<Q>>,
    scale: Option<ChannelSpec<V3>>,
}

fn track_spec() -> impl Strategy<Value = TrackSpec> {
    let key = (
        fraction(),
        proptest::option::of(vec3()),
        proptest::option::of(quat()),
        proptest::option::of(vec3()),
    );
    // A rotation key's tangents are scaled with it when it is normalised;
    // near f32::MAX they overflow (see
    // `a_cubic_rotation_tangent_that_overflows_when_scaled_does_not_load_into_an_unsaveable_clip`).
    let tangent = number().prop_filter("overflows when scaled", |x| x.abs() < 1e30);
    let tangent4 = [tangent.clone(), tangent.clone(), tangent.clone(), tangent];
    (
        any::<Index>(),
        any::<bool>(),
        proptest::option::of(rotation_interpolation()),
        prop::collection::vec(key, 1..5),
        proptest::option::of(channel_spec(vec3(), vec3())),
        proptest::option::of(channel_spec(quat(), tangent4)),
        proptest::option::of(channel_spec(vec3(), vec3())),
    )
        .prop_map(
            |(node, keyframes, rotation_interpolation, keys, translation, rotation, scale)| {
                TrackSpec {
                    node,
                    keyframes,
                    rotation_interpolation,
                    keys,
                    translation,
                    rotation,
                    scale,
                }
            },
        )
}

#[derive(Clone, Debug)]
struct AnimationSpec {
    length: f32,
    mode: ApplyModeDesc,
    after_last_key: Option<AfterLastKeyDesc>,
    interpolation: InterpolationDesc,
    rotation_interpolation: RotationInterpolationDesc,
    markers: Vec<(u8, f32)>,
    tracks: Vec<TrackSpec>,
}

fn animation_spec() -> impl Strategy<Value = AnimationSpec> {
    let after = proptest::option::of(prop::sample::select(vec![
        AfterLastKeyDesc::Hold,
        AfterLastKeyDesc::Wrap,
    ]));
    (
        prop_oneof![1 => Just(0.0f32), 1 => Just(1.0f32), 4 => 0.05f32..5.0],
        prop::sample::select(vec![ApplyModeDesc::Relative, ApplyModeDesc::Absolute]),
        after,
        interpolation(),
        rotation_interpolation(),
        prop::collection::vec((any::<u8>(), fraction()), 0..4),
        prop::collection::vec(track_spec(), 0..4),
    )
        .prop_map(
            |(
                length,
                mode,
                after_last_key,
                interpolation,
                rotation_interpolation,
                markers,
                tracks,
            )| {
                AnimationSpec {
                    length,
                    mode,
                    after_last_key,
                    interpolation,
                    rotation_interpolation,
                    markers,
                    tracks,
                }
            },
        )
}

/// Names that need escaping or look like glTF labels.
const PREFIXES: [&str; 5] = ["n", "#", "q\"\\", "🦊 ", ""];

/// Fractions of `length` as strictly increasing key times in `[0, length]`,
/// each kept with its payload.
fn times_of<T: Clone>(length: f32, keys: &[(f32, T)]) -> Vec<(f32, T)> {
    let mut keys: Vec<(f32, T)> = keys
        .iter()
        .map(|(f, v)| ((f * length).min(length), v.clone()))
        .collect();
    keys.sort_by(|a, b| a.0.total_cmp(&b.0));
    keys.dedup_by(|a, b| a.0 == b.0);
    keys
}

fn channel<T: Copy>(
    spec: &ChannelSpec<T>,
    length: f32,
    animation: InterpolationDesc,
) -> ChannelDesc<T> {
    let (interpolation, keys) = spec;
    let keys: Vec<(f32, (T, T, T))> = keys.iter().map(|&(f, v, a, b)| (f, (v, a, b))).collect();
    let keys = times_of(length, &keys);
    let cubic = interpolation.unwrap_or(animation) == InterpolationDesc::Cubic;
    let tangents = |pick: fn(&(T, T, T)) -> T| match cubic {
        true => keys.iter().map(|(_, k)| pick(k)).collect(),
        false => Vec::new(),
    };
    ChannelDesc {
        interpolation: *interpolation,
        times: keys.iter().map(|k| k.0).collect(),
        values: keys.iter().map(|(_, k)| k.0).collect(),
        in_tangents: tangents(|k| k.1),
        out_tangents: tangents(|k| k.2),
    }
}

fn track(spec: &TrackSpec, node: String, anim: &AnimationSpec) -> TrackDesc {
    let length = anim.length;
    let mut desc = TrackDesc::keyframes(node, Vec::new());
    desc.rotation_interpolation = spec.rotation_interpolation;
    let no_channel = spec.translation.is_none() && spec.rotation.is_none() && spec.scale.is_none();
    if (spec.keyframes || no_channel) && anim.interpolation != InterpolationDesc::Cubic {
        let keys: Vec<_> = spec
            .keys
            .iter()
            .map(|&(f, t, r, s)| (f, (t, r, s)))
            .collect();
        desc.keyframes = times_of(length, &keys)
            .into_iter()
            .map(|(time, (translation, rotation, scale))| KeyframeDesc {
                time,
                translation,
                rotation,
                scale,
            })
            .collect();
        return desc;
    }
    let i = anim.interpolation;
    desc.translation = spec.translation.as_ref().map(|c| channel(c, length, i));
    desc.rotation = spec.rotation.as_ref().map(|c| channel(c, length, i));
    desc.scale = spec.scale.as_ref().map(|c| channel(c, length, i));
    if no_channel {
        let key = (0.0, [1.0; 3], [0.0; 3], [0.0; 3]);
        desc.scale = Some(channel(&(None, vec![key]), length, i));
    }
    desc
}

/// The scene file of the generated nodes (a forest, written in the order
/// their `order` gives) and animations.
fn scene_file(nodes: &[NodeSpec], animations: &[AnimationSpec]) -> SceneFile {
    let name = |k: usize| format!("{}{k}", PREFIXES[k % PREFIXES.len()]);
    let mut order: Vec<usize> = (0..nodes.len()).collect();
    order.sort_by_key(|&k| (nodes[k].order, k));
    let mut file = SceneFile::default();
    for &k in &order {
        let spec = &nodes[k];
        let parent = spec.parent.filter(|_| k > 0).map(|p| name(p.index(k)));
        let initial = match &spec.initial {
            InitialSpec::LeftOut => None,
            InitialSpec::SameAsTrs => Some(spec.trs),
            InitialSpec::Other(t) => Some(*t),
        };
        file.nodes.push(NodeDesc {
            parent,
            translation: spec.trs.translation,
            rotation: spec.trs.rotation,
            scale: spec.trs.scale,
            inherit_orientation: spec.inherit.0,
            inherit_scale: spec.inherit.1,
            initial,
            fixed_yaw_axis: spec.fixed_yaw_axis,
            ..NodeDesc::new(name(k))
        });
    }
    for (a, anim) in animations.iter().enumerate() {
        let mut used = Vec::new();
        let mut tracks = Vec::new();
        for t in &anim.tracks {
            let node = t.node.index(nodes.len());
            if !used.contains(&node) {
                used.push(node);
                tracks.push(track(t, name(node), anim));
            }
        }
        // A track without rotation keeps the mode `save_scene` gives it
        // (that of the first track with rotation): see
        // `a_track_without_rotation_keeps_its_rotation_mode`.
        let has_rotation = |t: &TrackDesc| !t.keyframes.is_empty() || t.rotation.is_some();
        let mode = |t: &TrackDesc| {
            t.rotation_interpolation
                .unwrap_or(anim.rotation_interpolation)
        };
        let first = tracks
            .iter()
            .find(|t| has_rotation(t))
            .map_or(RotationInterpolationDesc::Linear, mode);
        for t in tracks.iter_mut().filter(|t| !has_rotation(t)) {
            t.rotation_interpolation = (first != anim.rotation_interpolation).then_some(first);
        }
        let markers = anim.markers.iter().map(|&(n, f)| MarkerDesc {
            name: ["kick", "land", "", "kick \"2\""][n as usize % 4].to_owned(),
            time: (f * anim.length).min(anim.length),
        });
        file.animations.push(AnimationDesc {
            name: format!("{}clip{a}", PREFIXES[a % PREFIXES.len()]),
            length: anim.length,
            interpolation: anim.interpolation,
            rotation_interpolation: anim.rotation_interpolation,
            mode: anim.mode,
            after_last_key: anim.after_last_key,
            markers: markers.collect(),
            tracks,
        });
    }
    file
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn load_save_load_of_a_random_scene_gives_the_same_world_clips_and_samples(
        nodes in prop::collection::vec(node_spec(), 1..8),
        animations in prop::collection::vec(animation_spec(), 0..4),
    ) {
        let file = scene_file(&nodes, &animations);
        let json = file.to_json_pretty();
        let mut first = Loaded::from_json(&json, "random.json").map_err(TestCaseError::fail)?;
        prop_assert_eq!(first.nodes.len(), nodes.len());
        let mut second = round_trip(&first, "saved.json")?;
        same_samples(
            &mut first,
            &mut second,
            probe_times,
            &[(LoopMode::Once, 1.0), (LoopMode::Loop, 0.5)],
        )?;
    }
}

/// Round-trips `json` (which must load), panicking with the difference.
fn assert_round_trips(json: &str) {
    let first = Loaded::from_json(json, "a.json").unwrap();
    if let Err(e) = round_trip(&first, "saved.json") {
        panic!("{e}");
    }
}

/// What `save_scene` writes for `json` (which must load).
fn saved(json: &str) -> SceneFile {
    Loaded::from_json(json, "a.json").unwrap().save().unwrap()
}

#[test]
fn initial_is_written_only_when_it_differs_bit_for_bit_from_the_local_transform() {
    let json = r#"{ "nodes": [
        { "name": "a", "translation": [1, 0, 0] },
        { "name": "b", "translation": [1, 0, 0], "initial": { "translation": [1, 0, 0] } },
        { "name": "c", "initial": { "translation": [-0.0, 0, 0] } },
        { "name": "d", "rotation": [0, 0, 0, 2], "initial": { "rotation": [0, 0, 0, 1] } },
        { "name": "e", "parent": "d", "initial": { "scale": [2, 2, 2] }, "fixed_yaw_axis": [0, 2, 0] } ] }"#;
    let file = saved(json);
    let initial: Vec<Option<TrsDesc>> = file.nodes.iter().map(|n| n.initial).collect();
    // Left out, or equal (after normalising): not written.
    assert_eq!(initial[..2], [None, None]);
    assert_eq!(initial[3], None);
    // -0.0 is not 0.0.
    let c = initial[2].expect("written");
    assert_eq!(bits(c.translation), bits([-0.0, 0.0, 0.0]));
    assert_eq!(initial[4].map(|i| i.scale), Some([2.0; 3]));
    assert_eq!(file.nodes[4].fixed_yaw_axis, Some([0.0, 1.0, 0.0]));
    assert!(file.nodes[..4].iter().all(|n| n.fixed_yaw_axis.is_none()));
    assert_round_trips(json);
}

#[test]
fn save_writes_keyframes_only_for_three_channels_with_the_same_times_and_the_animation_interpolation()
 {
    let channels = |rotation_times: &str, scale_interpolation: &str| {
        format!(
            r#""translation": {{ "times": [0, 1], "values": [[0, 0, 0], [1, 0, 0]] }},
               "rotation": {{ "times": {rotation_times}, "values": [[0, 0, 0, 1], [0, 1, 0, 1]] }},
               "scale": {{ {scale_interpolation} "times": [0, 1], "values": [[1, 1, 1], [2, 2, 2]] }}"#
        )
    };
    let cubic = r#"{ "interpolation": "cubic", "times": [0], "values": [[1, 1, 1]], "in_tangents": [[0, 0, 0]], "out_tangents": [[1, 0, 0]] }"#;
    let json = format!(
        r#"{{ "nodes": [ {{ "name": "a" }}, {{ "name": "b" }}, {{ "name": "c" }}, {{ "name": "d" }}, {{ "name": "e" }} ],
        "animations": [ {{ "name": "forms", "length": 1, "interpolation": "spline", "tracks": [
          {{ "node": "a", "keyframes": [ {{ "time": 0 }}, {{ "time": 1, "translation": [1, 0, 0] }} ] }},
          {{ "node": "b", {} }},
          {{ "node": "c", {} }},
          {{ "node": "d", {} }},
          {{ "node": "e", "translation": {{ "times": [0], "values": [[0, 0, 0]] }}, "scale": {{ "times": [0], "values": [[1, 1, 1]] }} }} ] }},
        {{ "name": "cubic", "length": 1, "interpolation": "cubic", "tracks": [
          {{ "node": "a", "translation": {cubic}, "rotation": {{ "interpolation": "cubic", "times": [0], "values": [[0, 0, 0, 1]], "in_tangents": [[0, 0, 0, 0]], "out_tangents": [[0, 0, 0, 0]] }}, "scale": {cubic} }} ] }} ] }}"#,
        channels("[0, 1]", ""),
        // -0.0 is not the 0.0 of the other channels.
        channels("[-0.0, 1]", ""),
        channels("[0, 1]", r#""interpolation": "linear","#),
    );
    let file = saved(&json);
    let keyframes = |a: usize| -> Vec<bool> {
        let tracks = &file.animations[a].tracks;
        tracks.iter().map(|t| !t.keyframes.is_empty()).collect()
    };
    assert_eq!(keyframes(0), [true, true, false, false, false]);
    assert_eq!(keyframes(1), [false]);
    assert!(
        file.animations
            .iter()
            .flat_map(|a| &a.tracks)
            .all(|t| t.keyframes.is_empty() == t.has_channels())
    );
    assert_eq!(file.animations[1].interpolation, InterpolationDesc::Cubic);
    assert_round_trips(&json);
}

#[test]
fn a_track_without_rotation_keeps_its_rotation_mode() {
    // The track's mode is Slerp (the animation's); saved, the animation
    // says `linear` (it has no rotation track) and the track says nothing.
    assert_round_trips(
        r#"{ "nodes": [ { "name": "a" } ], "animations": [ { "name": "move", "length": 1,
             "rotation_interpolation": "spherical", "tracks": [
               { "node": "a", "translation": { "times": [0], "values": [[1, 2, 3]] } } ] } ] }"#,
    );
}

#[test]
fn a_track_without_rotation_whose_mode_is_the_default_round_trips() {
    // The case above with the default mode, and with a rotation track that
    // sets the animation's mode.
    assert_round_trips(
        r#"{ "nodes": [ { "name": "a" } ], "animations": [ { "name": "move", "length": 1, "tracks": [
               { "node": "a", "translation": { "times": [0], "values": [[1, 2, 3]] } } ] } ] }"#,
    );
    assert_round_trips(
        r#"{ "nodes": [ { "name": "a" }, { "name": "b" } ], "animations": [ { "name": "move", "length": 1,
             "rotation_interpolation": "spherical", "tracks": [
               { "node": "b", "keyframes": [ { "time": 0 } ] },
               { "node": "a", "scale": { "times": [0], "values": [[1, 2, 3]] } } ] } ] }"#,
    );
}

#[test]
fn a_cubic_rotation_tangent_that_overflows_when_scaled_does_not_load_into_an_unsaveable_clip() {
    // The key [0, 0, 0, 0.5] is normalised to the identity, so its tangents
    // are doubled: 3e38 · 2 is not an f32.
    let json = r#"{ "nodes": [ { "name": "a" } ], "animations": [ { "name": "spin", "length": 1, "tracks": [
        { "node": "a", "rotation": { "interpolation": "cubic", "times": [0], "values": [[0, 0, 0, 0.5]],
          "in_tangents": [[0, 0, 0, 0]], "out_tangents": [[0, 3e38, 0, 0]] } } ] } ] }"#;
    // Refused, or else it round-trips.
    if Loaded::from_json(json, "a.json").is_ok() {
        assert_round_trips(json);
    }
}

// ---------------------------------------------------------------------------
// Shipped assets
// ---------------------------------------------------------------------------

/// The files of `dir` (relative to the tests package) with one of
/// `extensions`, sorted.
fn files(dir: &str, extensions: &[&str]) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut out: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.unwrap().path())
        .filter(|p| {
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or_default();
            extensions.contains(&ext.to_ascii_lowercase().as_str())
        })
        .collect();
    out.sort();
    out
}

/// Imports a glTF file and names its nodes by their labels, as
/// `hecs-scene convert` does.
fn import_gltf(path: &Path) -> Loaded {
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    let gltf = import_file(path, &mut world, &mut library, &ImportOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    for (e, label) in gltf.nodes.iter().zip(&gltf.labels) {
        if let Some(e) = *e {
            world.insert_one(e, Name(label.clone())).unwrap();
        }
    }
    Loaded {
        world,
        library,
        nodes: gltf.nodes.iter().flatten().copied().collect(),
        clips: gltf.clips,
    }
}

/// 0, 0.3 L, 0.77 L, L and 1.5 L.
fn asset_times(length: f32, _keys: &[f32]) -> Vec<f32> {
    [0.0, 0.3, 0.77, 1.0, 1.5].map(|f| f * length).to_vec()
}

const ASSET_SETTINGS: [Setting; 4] = [
    (LoopMode::Loop, 1.0),
    (LoopMode::Loop, 0.5),
    (LoopMode::Once, 1.0),
    (LoopMode::Once, 0.5),
];

/// Round-trips `first` and compares every clip's samples.
fn assert_asset_round_trips(mut first: Loaded, path: &Path) {
    let source = path.display().to_string();
    let result = round_trip(&first, &source)
        .and_then(|mut second| same_samples(&mut first, &mut second, asset_times, &ASSET_SETTINGS));
    if let Err(e) = result {
        panic!("{source}: {e}");
    }
}

#[test]
fn every_shipped_gltf_converted_like_the_cli_loads_back_the_same_world_and_samples() {
    let mut paths = files("../assets/gltf", &["gltf", "glb"]);
    paths.extend(files("oracle/cases", &["gltf", "glb"]));
    assert!(paths.len() >= 4, "{paths:?}");
    for path in &paths {
        let first = import_gltf(path);
        assert!(!first.nodes.is_empty(), "{}", path.display());
        // Every node is named by its label (the glTF name where unique).
        assert!(
            describe(&first.world, &first.nodes)
                .iter()
                .all(|n| n.name.is_some())
        );
        assert_asset_round_trips(first, path);
    }
}

#[test]
fn every_oracle_scene_file_loads_saves_and_loads_back_the_same_world_and_samples() {
    let paths = files("oracle/cases", &["json"]);
    assert!(paths.len() >= 5, "{paths:?}");
    let mut animated = 0;
    for path in &paths {
        let json = std::fs::read_to_string(path).unwrap();
        let first = Loaded::from_json(&json, &path.display().to_string()).unwrap();
        // The scene-node cases are static; the OGRE cases animate.
        animated += usize::from(!first.clips.is_empty());
        assert_asset_round_trips(first, path);
    }
    assert!(animated >= 5, "{animated} animated files of {paths:?}");
}
