use super::error::{Place, Problem, SAVE_SOURCE, SceneFileError};
use super::load::non_finite;
use super::model::{
    AnimationDesc, AutoTrackDesc, BoundsDesc, ChannelDesc, InterpolationDesc, KeyframeDesc,
    MarkerDesc, NodeDesc, ObjectDesc, RotationInterpolationDesc, SceneFile, TrackDesc, TrsDesc,
};
use hecs::{Entity, EntityRef, World};
use hecs_scene_animation::{
    ApplyMode, Channel, Clip, ClipId, ClipLibrary, Interpolation, RotationMode, Track,
};
use hecs_scene_graph::{
    AutoTrack, FixedYawAxis, Inherit, InitialTransform, LocalBounds, LocalTransform, Name, Objects,
    QueryMask, Visible, WorldTransform, attached_node, normalised, parent_of,
};
use std::collections::HashMap;
use std::path::Path;

/// Describes `nodes` (in this order) and the clips `animations` (each with
/// the mode to write) as a [`SceneFile`]; [`SceneFile::to_json_pretty`]
/// then gives the text.
///
/// Each node is written with its current [`LocalTransform`], its
/// [`InitialTransform`] (as `initial`, when it differs from the local
/// transform), its [`Name`], parent, [`Inherit`] flags and
/// [`FixedYawAxis`], its attached objects and its [`AutoTrack`]. The
/// objects are those of its [`Objects`] that are attached to it (stale
/// entries of despawned objects are left out), in attach order, each with
/// its [`Name`], [`LocalBounds`] (as `bounds`), [`Visible`] and
/// [`QueryMask`] (left out when they are the defaults). Each clip is
/// written with its length, markers and after-last-key rule; a track whose
/// three channels share their key times and the animation's interpolation
/// (what the keyframes form loads) is written as keyframes, any other track
/// as channels, with cubic tangents.
///
/// Load → save → load gives the same world (the same components, bit for
/// bit) and the same clips, so the same samples bit for bit.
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
/// `nodes`, non-finite values or a zero rotation or axis, an object without
/// a [`Name`] ([`Problem::UnnamedObject`], at the node and the object's
/// index) or two objects with one name, an auto-tracking target that is not
/// among `nodes` ([`Problem::TargetNotSaved`]) or is the node itself, a
/// clip not in the library, two clips with one name, a track whose node is
/// not among `nodes`.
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
    // The node and object index of the first object with each name.
    let mut object_index: HashMap<String, (usize, usize)> = HashMap::new();
    for (i, &e) in nodes.iter().enumerate() {
        let here = || Place::node(i, &names[i]);
        let parent = match parent_of(world, e) {
            None => None,
            Some(p) => match entity_index.get(&p) {
                Some(&j) => Some(names[j].clone()),
                None => return fail(here().field("parent"), Problem::ParentNotSaved(p)),
            },
        };
        let Ok(r) = world.entity(e) else {
            return fail(unnamed(i), Problem::NotANode(e));
        };
        let mut desc = describe_node(names[i].clone(), parent, locals[i], r)
            .map_err(|(field, p)| SceneFileError::new(SAVE_SOURCE, here().field(field), p))?;
        desc.objects = describe_objects(world, e, i, &names[i], &mut object_index)?;
        if let Some(track) = r.get::<&AutoTrack>().map(|t| *t) {
            let target = track.target();
            let problem = match entity_index.get(&target) {
                Some(_) if target == e => Some(Problem::TracksItself),
                Some(_) => None,
                None => Some(Problem::TargetNotSaved(target)),
            };
            if let Some(problem) = problem {
                return fail(here().field("auto_track.target"), problem);
            }
            desc.auto_track = Some(AutoTrackDesc {
                target: names[entity_index[&target]].clone(),
                local_direction: track.local_direction().to_array(),
                offset: track.offset().to_array(),
            });
        }
        file.nodes.push(desc);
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

/// The objects attached to node `e` (node `i` of the saved list, named
/// `name`), in attach order; each name must be new to `object_index`,
/// which records it.
fn describe_objects(
    world: &World,
    e: Entity,
    i: usize,
    name: &str,
    object_index: &mut HashMap<String, (usize, usize)>,
) -> Result<Vec<ObjectDesc>, SceneFileError> {
    let listed: Vec<Entity> = world
        .get::<&Objects>(e)
        .map(|o| o.as_slice().to_vec())
        .unwrap_or_default();
    // Live objects that name the node back (a despawned object leaves a
    // stale entry behind).
    let attached = (listed.into_iter())
        .filter(|&o| attached_node(world, o) == Some(e))
        .filter_map(|o| Some((o, world.entity(o).ok()?)));
    let mut objects = Vec::new();
    for (k, (o, r)) in attached.enumerate() {
        let Some(object_name) = r.get::<&Name>().map(|n| n.0.clone()) else {
            let place = Place::node(i, name).object(k, None).field("objects.name");
            return Err(SceneFileError::new(
                SAVE_SOURCE,
                place,
                Problem::UnnamedObject(o),
            ));
        };
        if let Some(&(node, object)) = object_index.get(&object_name) {
            let place = (Place::node(i, name).object(k, Some(&object_name))).field("objects.name");
            let problem = Problem::DuplicateObject { node, object };
            return Err(SceneFileError::new(SAVE_SOURCE, place, problem));
        }
        object_index.insert(object_name.clone(), (i, k));
        objects.push(ObjectDesc {
            name: object_name,
            // An `Aabb` is finite with `min ≤ max`: it loads back.
            bounds: r.get::<&LocalBounds>().map(|b| BoundsDesc {
                min: b.0.min().to_array(),
                max: b.0.max().to_array(),
            }),
            visible: r.get::<&Visible>().map_or(Visible::default(), |v| *v).0,
            query_mask: r.get::<&QueryMask>().map_or(QueryMask::default(), |m| *m).0,
        });
    }
    Ok(objects)
}

/// One node as a [`NodeDesc`], or the field at fault and why.
fn describe_node(
    name: String,
    parent: Option<String>,
    local: LocalTransform,
    r: EntityRef<'_>,
) -> Result<NodeDesc, (&'static str, Problem)> {
    let trs = trs_desc(local)?;
    let initial = r
        .get::<&InitialTransform>()
        .map_or(LocalTransform::IDENTITY, |i| i.0);
    let initial = match same_bits(initial, local) {
        true => None,
        false => Some(trs_desc(initial).map_err(|(_, p)| ("initial", p))?),
    };
    let fixed_yaw_axis = match r.get::<&FixedYawAxis>() {
        None => None,
        Some(axis) => {
            let axis = axis.0.to_array();
            if let Some(p) = non_finite(&axis) {
                return Err(("fixed_yaw_axis", p));
            }
            normalised(axis).ok_or(("fixed_yaw_axis", Problem::ZeroAxis))?;
            Some(axis)
        }
    };
    let inherit = r.get::<&Inherit>().map(|i| *i).unwrap_or_default();
    Ok(NodeDesc {
        name,
        parent,
        translation: trs.translation,
        rotation: trs.rotation,
        scale: trs.scale,
        inherit_orientation: inherit.orientation,
        inherit_scale: inherit.scale,
        initial,
        fixed_yaw_axis,
        objects: Vec::new(),
        auto_track: None,
    })
}

/// A local transform's fields, checked as loading will check them.
fn trs_desc(local: LocalTransform) -> Result<TrsDesc, (&'static str, Problem)> {
    let desc = TrsDesc {
        translation: local.translation.to_array(),
        rotation: local.rotation.to_array(),
        scale: local.scale.to_array(),
    };
    for (field, values) in [
        ("translation", &desc.translation[..]),
        ("rotation", &desc.rotation[..]),
        ("scale", &desc.scale[..]),
    ] {
        if let Some(p) = non_finite(values) {
            return Err((field, p));
        }
    }
    if normalised(desc.rotation).is_none() {
        return Err(("rotation", Problem::ZeroRotation));
    }
    Ok(desc)
}

/// Whether two transforms are equal bit for bit (`-0.0` is not `0.0`).
fn same_bits(a: LocalTransform, b: LocalTransform) -> bool {
    let bits = |l: LocalTransform| {
        let (t, r, s) = (l.translation, l.rotation, l.scale);
        [t.x, t.y, t.z, r.x, r.y, r.z, r.w, s.x, s.y, s.z].map(f32::to_bits)
    };
    bits(a) == bits(b)
}

/// One clip as an [`AnimationDesc`]; the track targets must be among the
/// saved names, else an error at `base` (the animation) names the track.
fn describe_clip(
    clip: &Clip,
    mode: ApplyMode,
    name_index: &HashMap<String, usize>,
    base: &Place,
) -> Result<AnimationDesc, SceneFileError> {
    // The animation's defaults: the first channel's interpolation, the
    // first rotation channel's mode (else the first track's).
    let interpolation = clip
        .tracks()
        .iter()
        .flat_map(interpolations)
        .next()
        .unwrap_or_default();
    let rotation_mode = (clip.tracks().iter())
        .find(|t| t.rotation().is_some())
        .or(clip.tracks().first())
        .map_or(RotationMode::default(), Track::rotation_mode);
    let mut tracks = Vec::with_capacity(clip.tracks().len());
    for (t, track) in clip.tracks().iter().enumerate() {
        if !name_index.contains_key(track.target()) {
            let place = base.clone().track(t, track.target()).field("node");
            let problem = Problem::UnknownNode(track.target().to_owned());
            return Err(SceneFileError::new(SAVE_SOURCE, place, problem));
        }
        let mut desc = match keyframes(track, interpolation) {
            Some(keyframes) => TrackDesc::keyframes(track.target(), keyframes),
            None => channels(track, interpolation),
        };
        // Written for tracks without rotations too: the mode also weights
        // relative rotations, and the clip must load back equal.
        if track.rotation_mode() != rotation_mode {
            desc.rotation_interpolation = Some(track.rotation_mode().into());
        }
        tracks.push(desc);
    }
    Ok(AnimationDesc {
        name: clip.name().to_owned(),
        length: clip.length(),
        interpolation: interpolation.into(),
        rotation_interpolation: RotationInterpolationDesc::from(rotation_mode),
        mode: mode.into(),
        after_last_key: clip.after_last_key().map(Into::into),
        markers: (clip.markers().iter())
            .map(|m| MarkerDesc {
                name: m.name.clone(),
                time: m.time,
            })
            .collect(),
        tracks,
    })
}

/// The interpolations of a track's channels, in channel order.
fn interpolations(track: &Track) -> impl Iterator<Item = Interpolation> + '_ {
    let t = track.translation().map(Channel::interpolation);
    let r = track.rotation().map(Channel::interpolation);
    let s = track.scale().map(Channel::interpolation);
    [t, r, s].into_iter().flatten()
}

/// The track as keyframes, if that form loads back to the same channels:
/// all three channels, the same key times bit for bit, the animation's
/// interpolation, not cubic.
fn keyframes(track: &Track, interpolation: Interpolation) -> Option<Vec<KeyframeDesc>> {
    let (t, r, s) = (track.translation()?, track.rotation()?, track.scale()?);
    let bits = |c: &[f32]| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let same_times = bits(t.times()) == bits(r.times()) && bits(t.times()) == bits(s.times());
    let same_interpolation = interpolations(track).all(|i| i == interpolation);
    if !same_times || !same_interpolation || interpolation == Interpolation::Cubic {
        return None;
    }
    let keys = (t.times().iter().enumerate()).map(|(k, &time)| KeyframeDesc {
        time,
        translation: Some(t.values()[k].to_array()),
        rotation: Some(r.values()[k].to_array()),
        scale: Some(s.values()[k].to_array()),
    });
    Some(keys.collect())
}

/// The track as channels.
fn channels(track: &Track, interpolation: Interpolation) -> TrackDesc {
    fn channel<T: Copy, U>(
        c: &Channel<T>,
        default: Interpolation,
        value: impl Fn(T) -> U,
    ) -> ChannelDesc<U> {
        let (in_tangents, out_tangents) = c
            .cubic_tangents()
            .map(|(a, b)| (value(a), value(b)))
            .unzip();
        ChannelDesc {
            interpolation: (c.interpolation() != default)
                .then(|| InterpolationDesc::from(c.interpolation())),
            times: c.times().to_vec(),
            values: c.values().iter().map(|&v| value(v)).collect(),
            in_tangents,
            out_tangents,
        }
    }
    let mut desc = TrackDesc::keyframes(track.target(), Vec::new());
    desc.translation = (track.translation()).map(|c| channel(c, interpolation, |v| v.to_array()));
    desc.rotation = (track.rotation()).map(|c| channel(c, interpolation, |q| q.to_array()));
    desc.scale = (track.scale()).map(|c| channel(c, interpolation, |v| v.to_array()));
    desc
}

impl SceneFile {
    /// Writes the file to `path` atomically ([`write_atomically`]): a
    /// crash, a full disk or an error leaves the old file (or none) there,
    /// never half of the new one.
    ///
    /// # Errors
    ///
    /// [`Problem::Write`] naming `path`, with nothing replaced.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::{NodeDesc, SceneFile, load_scene_file};
    ///
    /// let path = std::env::temp_dir().join(format!("hecs-scene-doc-write-{}.json", std::process::id()));
    /// let file = SceneFile { nodes: vec![NodeDesc::new("root")], ..SceneFile::default() };
    /// file.write_file(&path)?;
    /// let loaded = load_scene_file(&path, &mut hecs::World::new(), &mut Default::default())?;
    /// assert_eq!(loaded.names, ["root"]);
    /// std::fs::remove_file(&path)?;
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn write_file(&self, path: &Path) -> Result<(), SceneFileError> {
        write_atomically(path, (self.to_json_pretty() + "\n").as_bytes()).map_err(|e| {
            SceneFileError::new(
                &path.display().to_string(),
                Place::default(),
                Problem::Write {
                    kind: e.kind(),
                    message: e.to_string(),
                },
            )
        })
    }
}

/// Writes `bytes` to `path` so that `path` holds either what it held before
/// or all of `bytes`: they go to a temporary file in the same folder (so
/// the rename cannot cross file systems), which is flushed to the disk and
/// then renamed over `path`. On an error the temporary file is removed and
/// `path` is untouched.
///
/// # Errors
///
/// The I/O error of creating, writing, flushing or renaming.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::write_atomically;
///
/// let path = std::env::temp_dir().join(format!("hecs-scene-doc-atomic-{}.txt", std::process::id()));
/// write_atomically(&path, b"first")?;
/// write_atomically(&path, b"second")?; // replaces it whole
/// assert_eq!(std::fs::read(&path)?, b"second");
/// // A folder that does not exist: an error, and nothing written.
/// assert!(write_atomically(&path.join("no/such/dir/x"), b"x").is_err());
/// std::fs::remove_file(&path)?;
/// # Ok::<(), std::io::Error>(())
/// ```
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(std::io::ErrorKind::InvalidInput, "the path names no file")
    })?;
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut temp_name = std::ffi::OsString::from(".");
    temp_name.push(name);
    temp_name.push(format!(".{}.{n}.tmp", std::process::id()));
    let temp = path.with_file_name(temp_name);
    let written = std::fs::File::create_new(&temp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    let result = written.and_then(|()| std::fs::rename(&temp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    result
}
