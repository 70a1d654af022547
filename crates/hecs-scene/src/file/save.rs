use super::error::{Place, Problem, SAVE_SOURCE, SceneFileError};
use super::load::{non_finite, normalise};
use super::model::{
    AnimationDesc, InterpolationDesc, KeyframeDesc, NodeDesc, RotationInterpolationDesc, SceneFile,
    TrackDesc,
};
use hecs::{Entity, World};
use hecs_scene_animation::{
    ApplyMode, Channel, ChannelKind, Clip, ClipId, ClipLibrary, Interpolation, RotationMode, Track,
};
use hecs_scene_graph::{Inherit, LocalTransform, Name, WorldTransform, parent_of};
use std::collections::HashMap;

/// Describes `nodes` (in this order) and the clips `animations` (each with
/// the mode to write) as a [`SceneFile`]; [`SceneFile::to_json_pretty`]
/// then gives the text.
///
/// Each node is written with its **current** [`LocalTransform`] (not its
/// [`InitialTransform`](crate::InitialTransform)), which becomes its
/// initial state when the file is loaded again; save before animation has
/// moved the nodes (or after resetting them to their initial state) to
/// keep the rest pose. Its [`Name`], parent and [`Inherit`] flags are
/// written too. Each track is written as one keyframe per key time, with
/// the fields of the channels it has.
///
/// Load → save → load gives the same nodes and the same clips (every
/// sampled value equal at every key time, up to the rounding of
/// re-normalising a rotation).
///
/// # Examples
///
/// ```
/// use hecs_scene::file::{load_scene, save_scene, SceneFile};
/// use hecs_scene::animation::ClipLibrary;
///
/// let json = r#"{
///   "nodes": [ { "name": "hips", "translation": [0, 1, 0] } ],
///   "animations": [ { "name": "bob", "length": 1.0, "tracks": [
///     { "node": "hips", "keyframes": [ { "time": 0.0 }, { "time": 1.0, "translation": [0, 0.5, 0] } ] } ] } ]
/// }"#;
/// let (mut world, mut library) = (hecs::World::new(), ClipLibrary::new());
/// let scene = load_scene(json, "bob.json", &mut world, &mut library)?;
/// let saved = save_scene(&world, &scene.nodes, &library, &scene.clips())?;
/// assert_eq!(saved.nodes[0].translation, [0.0, 1.0, 0.0]);
///
/// let again = SceneFile::from_json(&saved.to_json_pretty(), "saved.json")?;
/// assert_eq!(again, saved);
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
///
/// # Errors
///
/// A [`SceneFileError`] whose file is [`SAVE_SOURCE`] and whose place
/// gives the index in `nodes` or `animations`, for what a scene file cannot
/// hold or could not load back: a dead entity or a non-node, a node
/// without a [`Name`], two nodes with one name, a parent that is not among
/// `nodes`, non-finite values or a zero rotation, a clip not in the
/// library, two clips with one name, a track whose node is not among
/// `nodes`, and clips the format cannot express ([`Problem::CubicInterpolation`],
/// [`Problem::MixedInterpolation`], [`Problem::MixedRotationModes`],
/// [`Problem::ChannelTimesDiffer`], [`Problem::MissingChannel`] in absolute
/// mode, [`Problem::Markers`]).
pub fn save_scene(
    world: &World,
    nodes: &[Entity],
    library: &ClipLibrary,
    animations: &[(ClipId, ApplyMode)],
) -> Result<SceneFile, SceneFileError> {
    let fail =
        |place: Place, problem: Problem| Err(SceneFileError::new(SAVE_SOURCE, place, problem));
    let unnamed = |i: usize| Place {
        node: Some((i, None)),
        ..Place::default()
    };

    let mut names: Vec<String> = Vec::with_capacity(nodes.len());
    let mut locals = Vec::with_capacity(nodes.len());
    let mut name_index: HashMap<String, usize> = HashMap::with_capacity(nodes.len());
    let mut entity_index: HashMap<Entity, usize> = HashMap::with_capacity(nodes.len());
    for (i, &e) in nodes.iter().enumerate() {
        let node = world.entity(e).ok().and_then(|r| {
            let local = *r.get::<&LocalTransform>()?;
            r.has::<WorldTransform>().then_some((r, local))
        });
        let Some((r, local)) = node else {
            return fail(unnamed(i), Problem::NotANode(e));
        };
        let Some(name) = r.get::<&Name>().map(|n| n.0.clone()) else {
            return fail(unnamed(i), Problem::Unnamed);
        };
        if let Some(&first) = name_index.get(&name) {
            return fail(
                Place::node(i, &name).field("name"),
                Problem::DuplicateName { first },
            );
        }
        name_index.insert(name.clone(), i);
        entity_index.insert(e, i);
        names.push(name);
        locals.push(local);
    }

    let mut file = SceneFile::default();
    for (i, &e) in nodes.iter().enumerate() {
        let here = || Place::node(i, &names[i]);
        let parent = match parent_of(world, e) {
            None => None,
            Some(p) => match entity_index.get(&p) {
                Some(&j) => Some(names[j].clone()),
                None => return fail(here().field("parent"), Problem::ParentNotSaved(p)),
            },
        };
        let local = locals[i];
        let translation = local.translation.to_array();
        let rotation = local.rotation.to_array();
        let scale = local.scale.to_array();
        for (field, values) in [
            ("translation", &translation[..]),
            ("rotation", &rotation[..]),
            ("scale", &scale[..]),
        ] {
            if let Some(p) = non_finite(values) {
                return fail(here().field(field), p);
            }
        }
        if normalise(rotation).is_none() {
            return fail(here().field("rotation"), Problem::ZeroRotation);
        }
        let inherit = world.get::<&Inherit>(e).map(|i| *i).unwrap_or_default();
        file.nodes.push(NodeDesc {
            name: names[i].clone(),
            parent,
            translation,
            rotation,
            scale,
            inherit_orientation: inherit.orientation,
            inherit_scale: inherit.scale,
        });
    }

    let mut animation_index: HashMap<&str, usize> = HashMap::new();
    for (a, &(id, mode)) in animations.iter().enumerate() {
        let Some(clip) = library.get(id) else {
            return fail(Place::animation(a, None), Problem::UnknownClip(id));
        };
        let here = || Place::animation(a, Some(clip.name()));
        if let Some(&first) = animation_index.get(clip.name()) {
            return fail(here().field("name"), Problem::DuplicateAnimation { first });
        }
        animation_index.insert(clip.name(), a);
        file.animations
            .push(describe_clip(clip, mode, &name_index, &here())?);
    }
    Ok(file)
}

/// A channel's kind, and its interpolation and key times if the track has it.
type ChannelInfo<'a> = (ChannelKind, Option<(Interpolation, &'a [f32])>);

/// The three channels of a track.
fn channels(track: &Track) -> [ChannelInfo<'_>; 3] {
    fn of<T: Copy>(c: Option<&Channel<T>>) -> Option<(Interpolation, &[f32])> {
        c.map(|c| (c.interpolation(), c.times()))
    }
    [
        (ChannelKind::Translation, of(track.translation())),
        (ChannelKind::Rotation, of(track.rotation())),
        (ChannelKind::Scale, of(track.scale())),
    ]
}

/// One clip as an [`AnimationDesc`], or an error at `base` (the
/// animation) naming the track and channel the format cannot express.
fn describe_clip(
    clip: &Clip,
    mode: ApplyMode,
    name_index: &HashMap<String, usize>,
    base: &Place,
) -> Result<AnimationDesc, SceneFileError> {
    let fail =
        |place: Place, problem: Problem| Err(SceneFileError::new(SAVE_SOURCE, place, problem));
    if !clip.markers().is_empty() {
        return fail(base.clone(), Problem::Markers(clip.markers().len()));
    }
    let at = |t: usize, track: &Track, kind: Option<ChannelKind>| {
        let place = base.clone().track(t, track.target());
        match kind {
            Some(kind) => place.field(&kind.to_string()),
            None => place,
        }
    };
    let mut interpolation: Option<Interpolation> = None;
    let mut rotation_mode: Option<RotationMode> = None;
    let mut tracks = Vec::with_capacity(clip.tracks().len());
    for (t, track) in clip.tracks().iter().enumerate() {
        if !name_index.contains_key(track.target()) {
            return fail(
                at(t, track, None).field("node"),
                Problem::UnknownNode(track.target().to_owned()),
            );
        }
        let present = channels(track);
        let mut times: Option<&[f32]> = None;
        for (kind, channel) in present {
            let Some((interp, channel_times)) = channel else {
                if mode == ApplyMode::Absolute {
                    return fail(at(t, track, Some(kind)), Problem::MissingChannel(kind));
                }
                continue;
            };
            if interp == Interpolation::Cubic {
                return fail(at(t, track, Some(kind)), Problem::CubicInterpolation);
            }
            match interpolation {
                Some(first) if first != interp => {
                    let problem = Problem::MixedInterpolation {
                        first,
                        other: interp,
                    };
                    return fail(at(t, track, Some(kind)), problem);
                }
                _ => interpolation = Some(interp),
            }
            match times {
                Some(times) if times != channel_times => {
                    return fail(at(t, track, Some(kind)), Problem::ChannelTimesDiffer(kind));
                }
                _ => times = Some(channel_times),
            }
        }
        if track.rotation().is_some() {
            match rotation_mode {
                Some(first) if first != track.rotation_mode() => {
                    return fail(
                        at(t, track, Some(ChannelKind::Rotation)),
                        Problem::MixedRotationModes,
                    );
                }
                _ => rotation_mode = Some(track.rotation_mode()),
            }
        }
        let times = times.unwrap_or_default();
        let keyframes = times
            .iter()
            .enumerate()
            .map(|(k, &time)| KeyframeDesc {
                time,
                translation: track.translation().map(|c| c.values()[k].to_array()),
                rotation: track.rotation().map(|c| c.values()[k].to_array()),
                scale: track.scale().map(|c| c.values()[k].to_array()),
            })
            .collect();
        tracks.push(TrackDesc {
            node: track.target().to_owned(),
            keyframes,
        });
    }
    let interpolation = interpolation.unwrap_or_default();
    Ok(AnimationDesc {
        name: clip.name().to_owned(),
        length: clip.length(),
        interpolation: match InterpolationDesc::try_from(interpolation) {
            Ok(i) => i,
            Err(_) => return fail(base.clone(), Problem::CubicInterpolation),
        },
        rotation_interpolation: RotationInterpolationDesc::from(rotation_mode.unwrap_or_default()),
        mode: mode.into(),
        tracks,
    })
}
