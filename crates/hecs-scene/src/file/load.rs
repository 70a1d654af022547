use super::error::{Place, Problem, SceneFileError};
use super::locate::{fill_names, place_at};
use super::model::{
    AnimationDesc, AutoTrackDesc, ChannelDesc, NodeDesc, ObjectDesc, SceneFile, TrackDesc,
};
use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene_animation::{
    AfterLastKey, ApplyMode, BindError, Clip, ClipError, ClipErrorKind, ClipId, ClipLibrary,
    Interpolation, LoadedClip, RawChannel, RawClip, RawTrack, RotationMode, StateId,
};
use hecs_scene_graph::{
    Aabb, AabbError, BatchError, Inherit, LocalTransform, NewNode, NewTrack, NodeBatch, normalised,
};
use std::collections::HashMap;
use std::path::Path;

/// What [`load_scene`] spawned and added.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::load_scene;
///
/// let json = r#"{ "nodes": [{ "name": "arm" }, { "name": "hand", "parent": "arm" }] }"#;
/// let mut world = hecs::World::new();
/// let loaded = load_scene(json, "arm.json", &mut world, &mut Default::default())?;
/// assert_eq!(loaded.names, ["arm", "hand"]);
/// assert_eq!(loaded.nodes.len(), 2);
/// assert!(loaded.objects.is_empty() && loaded.animations.is_empty());
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedFile {
    /// The node entities, in file order.
    pub nodes: Vec<Entity>,
    /// Their names, in file order.
    pub names: Vec<String>,
    /// The attached objects, in file order: node by node, each node's in
    /// the order of its `objects`.
    pub objects: Vec<Entity>,
    /// Their names, in the same order.
    pub object_names: Vec<String>,
    /// The animations, in file order, each with the mode the file gives
    /// and the node of each track.
    pub animations: Vec<LoadedClip>,
}

impl LoadedFile {
    /// The node with this name.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::load_scene;
    ///
    /// let json = r#"{ "nodes": [{ "name": "arm" }, { "name": "hand", "parent": "arm" }] }"#;
    /// let loaded = load_scene(json, "arm.json", &mut hecs::World::new(), &mut Default::default())?;
    /// assert_eq!(loaded.node("hand"), Some(loaded.nodes[1]));
    /// assert_eq!(loaded.node("leg"), None);
    /// # Ok::<(), hecs_scene::file::SceneFileError>(())
    /// ```
    #[must_use]
    pub fn node(&self, name: &str) -> Option<Entity> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.nodes[i])
    }

    /// The object with this name (object names are unique in a file).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::load_scene;
    /// use hecs_scene::prelude::*;
    ///
    /// let json = r#"{ "nodes": [
    ///   { "name": "camera", "auto_track": { "target": "ship" } },
    ///   { "name": "ship", "translation": [10, 0, 0], "objects": [
    ///     { "name": "hull", "bounds": { "min": [-2, -1, -1], "max": [2, 1, 1] } },
    ///     { "name": "sail", "visible": false, "query_mask": 2 } ] }
    /// ] }"#;
    /// let mut world = hecs::World::new();
    /// let mut scene = Scene::new();
    /// let loaded = load_scene(json, "ship.json", &mut world, &mut scene.clips)?;
    /// let (ship, hull) = (loaded.node("ship").unwrap(), loaded.object("hull").unwrap());
    /// assert_eq!(loaded.object_names, ["hull", "sail"]);
    /// assert_eq!(world.node(ship)?.objects(), loaded.objects);
    /// assert_eq!(hecs_scene::attached_node(&world, hull), Some(ship));
    /// assert!(!world.get::<&Visible>(loaded.objects[1])?.0);
    ///
    /// // The camera turns its -Z towards the ship in the next frame.
    /// let camera = loaded.node("camera").unwrap();
    /// assert_eq!(world.get::<&AutoTrack>(camera)?.target(), ship);
    /// scene.update(&mut world, 0.0);
    /// let forward = world.get::<&WorldTransform>(camera)?.rotation * glam::Vec3::NEG_Z;
    /// assert!(forward.abs_diff_eq(glam::Vec3::X, 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn object(&self, name: &str) -> Option<Entity> {
        self.object_names
            .iter()
            .position(|n| n == name)
            .map(|i| self.objects[i])
    }

    /// The index of the animation named `name_or_index`, or else, if it is
    /// a number below the animation count, that index (a name wins: an
    /// animation may be called `"1"`); see [`LoadedClip::find`].
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::load_scene;
    ///
    /// let json = r#"{ "nodes": [{ "name": "n" }], "animations": [
    ///   { "name": "idle", "length": 1 }, { "name": "walk", "length": 1 }] }"#;
    /// let loaded = load_scene(json, "n.json", &mut hecs::World::new(), &mut Default::default())?;
    /// assert_eq!(loaded.find_animation("walk"), Some(1));
    /// assert_eq!(loaded.find_animation("0"), Some(0));
    /// assert_eq!(loaded.find_animation("run"), None);
    /// # Ok::<(), hecs_scene::file::SceneFileError>(())
    /// ```
    #[must_use]
    pub fn find_animation(&self, name_or_index: &str) -> Option<usize> {
        LoadedClip::find(&self.animations, name_or_index)
    }

    /// Binds animation `animation` to the player entity `player` on the
    /// loaded nodes in the animation's mode ([`LoadedClip::play`]).
    ///
    /// # Errors
    ///
    /// As [`bind_clip`](hecs_scene_animation::bind_clip) (for example
    /// [`BindError::AlreadyAnimated`]); an index past the end gives
    /// [`BindError::NoSuchClipIndex`].
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::file::load_scene;
    /// use hecs_scene::prelude::*;
    ///
    /// let json = r#"{ "nodes": [{ "name": "n" }], "animations": [{ "name": "up", "length": 1, "tracks": [
    ///   { "node": "n", "keyframes": [{ "time": 0 }, { "time": 1, "translation": [0, 1, 0] }] }] }] }"#;
    /// let mut world = hecs::World::new();
    /// let mut scene = Scene::new();
    /// let loaded = load_scene(json, "n.json", &mut world, &mut scene.clips)?;
    /// let player = world.spawn(());
    /// loaded.play(&mut world, &scene.clips, player, 0)?;
    /// scene.update(&mut world, 0.5);
    /// let y = world.get::<&WorldTransform>(loaded.nodes[0])?.translation.y;
    /// assert!((y - 0.5).abs() < 1e-6);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn play(
        &self,
        world: &mut World,
        library: &ClipLibrary,
        player: Entity,
        animation: usize,
    ) -> Result<StateId, BindError> {
        LoadedClip::at(&self.animations, animation)?.play(world, library, player)
    }

    /// Every animation's clip and mode, as [`save_scene`](super::save_scene)
    /// takes them.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::animation::ApplyMode;
    /// use hecs_scene::file::load_scene;
    ///
    /// let json = r#"{ "animations": [{ "name": "a", "length": 1, "mode": "absolute" }] }"#;
    /// let mut library = Default::default();
    /// let loaded = load_scene(json, "a.json", &mut hecs::World::new(), &mut library)?;
    /// let clips = loaded.clips();
    /// assert_eq!(clips.len(), 1);
    /// assert_eq!(clips[0].1, ApplyMode::Absolute);
    /// assert_eq!(library.get(clips[0].0).map(|c| c.name()), Some("a"));
    /// # Ok::<(), hecs_scene::file::SceneFileError>(())
    /// ```
    #[must_use]
    pub fn clips(&self) -> Vec<(ClipId, ApplyMode)> {
        self.animations.iter().map(|a| (a.id, a.mode)).collect()
    }
}

/// Parses, checks and loads a scene file: spawns one node per entry of
/// `nodes` into `world` and adds one clip per entry of `animations` to
/// `library`. `source` names the text in errors (usually its file name).
///
/// Each node gets [`LocalTransform`] = its TRS in the file (rotation
/// normalised), [`InitialTransform`](crate::InitialTransform) = its
/// `initial` (left out: the same TRS), [`Inherit`] from the two flags, its
/// [`FixedYawAxis`](crate::FixedYawAxis) if it has one, a
/// [`Name`](crate::Name), and its parent; nodes are spawned parents first,
/// siblings in file order ([`NodeBatch`]). Each entry of a node's `objects`
/// becomes an entity with a [`Name`](crate::Name),
/// [`LocalBounds`](crate::LocalBounds) (when it has `bounds`),
/// [`Visible`](crate::Visible) and [`QueryMask`](crate::QueryMask),
/// attached to the node in list order; a node's `auto_track` becomes its
/// [`AutoTrack`](crate::AutoTrack) (the direction normalised, a unit one
/// kept bit for bit). Each animation becomes a clip.
/// A track in the keyframes form gets translation, rotation and scale
/// channels sharing the keyframe times (OGRE's `TransformKeyFrame`), with
/// the animation's interpolation; a keyframe field left out is the identity
/// (relative mode) or the node's file value (absolute mode). A track in the
/// channels form gets exactly its channels.
///
/// # Examples
///
/// ```
/// use hecs_scene::file::load_scene;
/// use hecs_scene::animation::ClipLibrary;
///
/// let mut world = hecs::World::new();
/// let mut library = ClipLibrary::new();
/// let json = r#"{ "nodes": [ { "name": "hand", "parent": "arm" }, { "name": "arm" } ] }"#;
/// let scene = load_scene(json, "arm.json", &mut world, &mut library)?;
/// assert_eq!(hecs_scene::parent_of(&world, scene.nodes[0]), Some(scene.nodes[1]));
///
/// // Loading is atomic: a bad file spawns nothing.
/// let err = load_scene(r#"{ "nodes": [ { "name": "a", "parent": "b" } ] }"#, "bad.json", &mut world, &mut library)
///     .unwrap_err();
/// assert_eq!(err.to_string(), r#"bad.json: node "a", field "parent": unknown parent "b""#);
/// assert_eq!(world.len(), 2);
/// # Ok::<(), hecs_scene::file::SceneFileError>(())
/// ```
///
/// # Errors
///
/// A [`SceneFileError`] (see [`SceneFile::from_json`] and
/// [`SceneFile::spawn`]); nothing is spawned into `world` and nothing is
/// added to `library` then.
pub fn load_scene(
    json: &str,
    source: &str,
    world: &mut World,
    library: &mut ClipLibrary,
) -> Result<LoadedFile, SceneFileError> {
    SceneFile::from_json(json, source)?.spawn(source, world, library)
}

/// Reads the file at `path` and loads it with [`load_scene`]; errors name
/// the path.
///
/// # Errors
///
/// [`Problem::Io`] when the file cannot be read (or is not UTF-8), else as
/// [`load_scene`].
///
/// # Examples
///
/// ```
/// use hecs_scene::file::load_scene_file;
///
/// let path = std::env::temp_dir().join(format!("hecs-scene-doc-{}.json", std::process::id()));
/// std::fs::write(&path, r#"{ "nodes": [{ "name": "root" }] }"#)?;
/// let mut world = hecs::World::new();
/// let loaded = load_scene_file(&path, &mut world, &mut Default::default())?;
/// assert_eq!(loaded.names, ["root"]);
/// std::fs::remove_file(&path)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn load_scene_file(
    path: &Path,
    world: &mut World,
    library: &mut ClipLibrary,
) -> Result<LoadedFile, SceneFileError> {
    let source = path.display().to_string();
    let json = std::fs::read_to_string(path).map_err(|e| {
        SceneFileError::new(
            &source,
            Place::default(),
            Problem::Io {
                kind: e.kind(),
                message: e.to_string(),
            },
        )
    })?;
    load_scene(&json, &source, world, library)
}

/// A serde_json error as a [`SceneFileError`] with its place.
pub(super) fn json_error(json: &str, source: &str, e: &serde_json::Error) -> SceneFileError {
    let full = e.to_string();
    let (line, column) = (e.line(), e.column());
    let message = full
        .strip_suffix(&format!(" at line {line} column {column}"))
        .unwrap_or(&full)
        .to_owned();
    let mut place = Place::default();
    if line > 0 {
        place = place_at(json, line, column);
        place.line_column = Some((line, column));
    }
    let data = e.classify() == serde_json::error::Category::Data;
    if data && let Ok(doc) = serde_json::from_str::<serde_json::Value>(json) {
        fill_names(&mut place, &doc);
    }
    let fixed_length = match place.field.as_deref() {
        Some(
            "translation"
            | "scale"
            | "objects.bounds.min"
            | "objects.bounds.max"
            | "auto_track.local_direction"
            | "auto_track.offset",
        ) => Some(3),
        Some("rotation") => Some(4),
        _ => None,
    };
    let problem = match fixed_length {
        // serde_json's word for an array with too many elements.
        Some(n) if message == "trailing characters" => {
            Problem::Schema(format!("expected an array of {n} numbers, found more"))
        }
        _ if data => Problem::Schema(message),
        _ => Problem::Syntax(message),
    };
    SceneFileError::new(source, place, problem)
}

/// A checked file, ready to spawn: nothing in it can fail.
pub(super) struct Plan {
    nodes: NodeBatch,
    /// Clip, mode and node index per track.
    clips: Vec<(Clip, ApplyMode, Vec<usize>)>,
}

/// The first component that is not finite.
pub(super) fn non_finite(values: &[f32]) -> Option<Problem> {
    values
        .iter()
        .position(|v| !v.is_finite())
        .map(|c| Problem::NonFinite {
            component: Some(c),
            value: values[c],
        })
}

/// A problem and its place, before the file name is added (boxed, so that
/// the `Result`s carrying it stay small).
type Fault = Box<(Place, Problem)>;

fn fault(place: Place, problem: Problem) -> Fault {
    Box::new((place, problem))
}

/// A field's error: the field and the problem.
type FieldError = (&'static str, Problem);

/// Checks the whole file and turns it into a node batch and clips.
pub(super) fn plan(file: &SceneFile, source: &str) -> Result<Plan, SceneFileError> {
    let fail = |f: Fault| SceneFileError::new(source, f.0, f.1);
    let index_of = node_indices(&file.nodes);
    let nodes = plan_nodes(&file.nodes, &index_of).map_err(fail)?;
    let mut clips = Vec::with_capacity(file.animations.len());
    let mut animation_of: HashMap<&str, usize> = HashMap::new();
    for (a, anim) in file.animations.iter().enumerate() {
        if let Some(&first) = animation_of.get(anim.name.as_str()) {
            let place = Place::animation(a, Some(&anim.name)).field("name");
            return Err(fail(fault(place, Problem::DuplicateAnimation { first })));
        }
        animation_of.insert(&anim.name, a);
        let here = Place::animation(a, Some(&anim.name));
        clips.push(plan_animation(anim, &here, &nodes, &index_of).map_err(fail)?);
    }
    Ok(Plan { nodes, clips })
}

/// The index of the first node with each name.
fn node_indices(nodes: &[NodeDesc]) -> HashMap<&str, usize> {
    let mut index_of = HashMap::with_capacity(nodes.len());
    for (i, n) in nodes.iter().enumerate() {
        index_of.entry(n.name.as_str()).or_insert(i);
    }
    index_of
}

/// Every node checked, as a batch: unique names, known parents, no parent
/// loop, finite transforms, valid objects (names unique in the file) and
/// tracking.
fn plan_nodes(nodes: &[NodeDesc], index_of: &HashMap<&str, usize>) -> Result<NodeBatch, Fault> {
    let mut batch = Vec::with_capacity(nodes.len());
    // The node and object index of the first object with each name.
    let mut object_of: HashMap<&str, (usize, usize)> = HashMap::new();
    for (i, n) in nodes.iter().enumerate() {
        let here = || Place::node(i, &n.name);
        let first = index_of[n.name.as_str()];
        if first != i {
            return Err(fault(
                here().field("name"),
                Problem::DuplicateName { first },
            ));
        }
        let parent = match &n.parent {
            None => None,
            Some(p) => match index_of.get(p.as_str()) {
                Some(&j) => Some(j),
                None => {
                    return Err(fault(
                        here().field("parent"),
                        Problem::UnknownParent(p.clone()),
                    ));
                }
            },
        };
        let mut node = new_node(n, parent).map_err(|(field, p)| fault(here().field(field), p))?;
        for (k, o) in n.objects.iter().enumerate() {
            let at =
                |(field, p): FieldError| fault(here().object(k, Some(&o.name)).field(field), p);
            if let Some(&(node, object)) = object_of.get(o.name.as_str()) {
                return Err(at((
                    "objects.name",
                    Problem::DuplicateObject { node, object },
                )));
            }
            object_of.insert(&o.name, (i, k));
            let bounds = object_bounds(o).map_err(at)?;
            let new = node.push_object(Some(o.name.clone()));
            new.bounds = bounds;
            new.visible = o.visible;
            new.query_mask = o.query_mask;
        }
        if let Some(t) = &n.auto_track {
            let track = check_tracking(t, i, index_of)
                .map_err(|(field, p)| fault(here().field(field), p))?;
            node.auto_track = Some(track);
        }
        batch.push(node);
    }
    NodeBatch::new(batch).map_err(|e| match e {
        BatchError::Cycle { nodes: cycle } => {
            let i = cycle[0];
            let mut names: Vec<String> = cycle.iter().map(|&j| nodes[j].name.clone()).collect();
            names.push(nodes[i].name.clone());
            let place = Place::node(i, &nodes[i].name).field("parent");
            fault(place, Problem::ParentCycle(names))
        }
        // Parents and targets were resolved and checked above; only the
        // size can be off.
        other => fault(Place::default(), Problem::Schema(other.to_string())),
    })
}

/// An object's box, checked: finite corners, `min ≤ max`.
fn object_bounds(o: &ObjectDesc) -> Result<Option<Aabb>, FieldError> {
    let Some(b) = &o.bounds else {
        return Ok(None);
    };
    if let Some(p) = non_finite(&b.min) {
        return Err(("objects.bounds.min", p));
    }
    if let Some(p) = non_finite(&b.max) {
        return Err(("objects.bounds.max", p));
    }
    match Aabb::new(Vec3::from_array(b.min), Vec3::from_array(b.max)) {
        Ok(aabb) => Ok(Some(aabb)),
        Err(AabbError::Inverted { axis, .. }) => {
            let problem = Problem::InvertedBounds {
                axis,
                min: b.min[axis],
                max: b.max[axis],
            };
            Err(("objects.bounds", problem))
        }
        // The corners were found finite above.
        Err(e) => Err(("objects.bounds", Problem::Schema(e.to_string()))),
    }
}

/// Node `node`'s tracking, checked: the target's index, the direction
/// (normalised, a unit one kept bit for bit) and the offset.
fn check_tracking(
    t: &AutoTrackDesc,
    node: usize,
    index_of: &HashMap<&str, usize>,
) -> Result<NewTrack, FieldError> {
    let Some(&target) = index_of.get(t.target.as_str()) else {
        return Err((
            "auto_track.target",
            Problem::UnknownTarget(t.target.clone()),
        ));
    };
    if target == node {
        return Err(("auto_track.target", Problem::TracksItself));
    }
    if let Some(p) = non_finite(&t.local_direction) {
        return Err(("auto_track.local_direction", p));
    }
    let Some(local_direction) = normalised(t.local_direction) else {
        return Err(("auto_track.local_direction", Problem::ZeroAxis));
    };
    if let Some(p) = non_finite(&t.offset) {
        return Err(("auto_track.offset", p));
    }
    Ok(NewTrack {
        target,
        local_direction: Vec3::from_array(local_direction),
        offset: Vec3::from_array(t.offset),
    })
}

/// One node's components (without its objects), or the field at fault and
/// why.
fn new_node(n: &NodeDesc, parent: Option<usize>) -> Result<NewNode, FieldError> {
    let local = trs_local(n.translation, n.rotation, n.scale)?;
    let initial = match &n.initial {
        None => local,
        Some(i) => {
            trs_local(i.translation, i.rotation, i.scale).map_err(|(_, p)| ("initial", p))?
        }
    };
    let fixed_yaw_axis = match n.fixed_yaw_axis {
        None => None,
        Some(axis) => {
            if let Some(p) = non_finite(&axis) {
                return Err(("fixed_yaw_axis", p));
            }
            let axis = normalised(axis).ok_or(("fixed_yaw_axis", Problem::ZeroAxis))?;
            Some(Vec3::from_array(axis))
        }
    };
    Ok(NewNode {
        parent,
        local,
        initial,
        inherit: Inherit {
            orientation: n.inherit_orientation,
            scale: n.inherit_scale,
        },
        fixed_yaw_axis,
        name: Some(n.name.clone()),
        objects: Vec::with_capacity(n.objects.len()),
        auto_track: None,
    })
}

/// A finite, non-zero rotation, normalised.
fn check_rotation(q: [f32; 4]) -> Result<Quat, Problem> {
    if let Some(p) = non_finite(&q) {
        return Err(p);
    }
    normalised(q)
        .map(Quat::from_array)
        .ok_or(Problem::ZeroRotation)
}

/// A local transform from its three fields, or the field at fault and why.
fn trs_local(
    translation: [f32; 3],
    rotation: [f32; 4],
    scale: [f32; 3],
) -> Result<LocalTransform, FieldError> {
    if let Some(p) = non_finite(&translation) {
        return Err(("translation", p));
    }
    let rotation = check_rotation(rotation).map_err(|p| ("rotation", p))?;
    if let Some(p) = non_finite(&scale) {
        return Err(("scale", p));
    }
    Ok(LocalTransform::new(
        Vec3::from_array(translation),
        rotation,
        Vec3::from_array(scale),
    ))
}

/// One animation as a clip, its mode and the node index of each track.
fn plan_animation(
    anim: &AnimationDesc,
    here: &Place,
    nodes: &NodeBatch,
    index_of: &HashMap<&str, usize>,
) -> Result<(Clip, ApplyMode, Vec<usize>), Fault> {
    let length = anim.length;
    if !length.is_finite() {
        let problem = Problem::NonFinite {
            component: None,
            value: length,
        };
        return Err(fault(here.clone().field("length"), problem));
    }
    if length < 0.0 {
        return Err(fault(
            here.clone().field("length"),
            Problem::NegativeLength(length),
        ));
    }
    let mode = ApplyMode::from(anim.mode);
    let mut track_of: HashMap<usize, usize> = HashMap::new();
    let mut tracks = Vec::with_capacity(anim.tracks.len());
    let mut targets = Vec::with_capacity(anim.tracks.len());
    for (t, track) in anim.tracks.iter().enumerate() {
        let here = here.clone().track(t, &track.node);
        let Some(&node) = index_of.get(track.node.as_str()) else {
            let problem = Problem::UnknownNode(track.node.clone());
            return Err(fault(here.field("node"), problem));
        };
        if let Some(&first) = track_of.get(&node) {
            return Err(fault(here.field("node"), Problem::DuplicateTrack { first }));
        }
        track_of.insert(node, t);
        // The rest pose a keyframe's missing field takes in absolute mode.
        let rest = match mode {
            ApplyMode::Relative => LocalTransform::IDENTITY,
            ApplyMode::Absolute => nodes.nodes()[node].local,
        };
        tracks.push(plan_track(anim, track, rest, &here)?);
        targets.push(node);
    }
    let raw = RawClip {
        name: anim.name.clone(),
        length,
        tracks,
        markers: anim
            .markers
            .iter()
            .map(|m| (m.name.clone(), m.time))
            .collect(),
        after_last_key: anim.after_last_key.map(AfterLastKey::from),
    };
    let clip = Clip::new(raw).map_err(|e| clip_error_place(e, here))?;
    Ok((clip, mode, targets))
}

/// Where in the animation `here` a [`ClipError`] is, and the error.
fn clip_error_place(e: ClipError, here: &Place) -> Fault {
    let mut place = here.clone();
    if let Some((t, target)) = &e.track {
        place = place.track(*t, target);
    }
    place.keyframe = e.key;
    place.field = match (&e.kind, e.channel) {
        (ClipErrorKind::MarkerOutOfRange { .. }, _) => Some("markers".to_owned()),
        (_, channel) => channel.map(|c| c.to_string()),
    };
    fault(place, Problem::Clip(Box::new(e)))
}

/// One track as a raw track, in whichever form the file gives it.
fn plan_track(
    anim: &AnimationDesc,
    track: &TrackDesc,
    rest: LocalTransform,
    here: &Place,
) -> Result<RawTrack, Fault> {
    let rotation_mode = RotationMode::from(
        track
            .rotation_interpolation
            .unwrap_or(anim.rotation_interpolation),
    );
    let interpolation = Interpolation::from(anim.interpolation);
    match (track.keyframes.is_empty(), track.has_channels()) {
        (false, true) => Err(fault(here.clone().field("keyframes"), Problem::TrackForms)),
        (true, false) => Err(fault(here.clone().field("keyframes"), Problem::NoKeyframes)),
        (false, false) if interpolation == Interpolation::Cubic => Err(fault(
            here.clone().field("keyframes"),
            Problem::CubicKeyframes,
        )),
        (false, false) => keyframe_track(track, interpolation, anim.length, rest, here)
            .map(|t| RawTrack { rotation_mode, ..t }),
        (true, true) => {
            channel_track(track, interpolation, here).map(|t| RawTrack { rotation_mode, ..t })
        }
    }
}

/// A track of the channels form; `Clip::new` checks its keys.
fn channel_track(
    track: &TrackDesc,
    interpolation: Interpolation,
    here: &Place,
) -> Result<RawTrack, Fault> {
    fn raw<T: Copy, U>(
        c: &ChannelDesc<T>,
        default: Interpolation,
        field: &str,
        here: &Place,
        value: impl Fn(T) -> U,
    ) -> Result<RawChannel<U>, Fault> {
        if c.in_tangents.len() != c.out_tangents.len() {
            let problem = Problem::TangentCounts {
                in_tangents: c.in_tangents.len(),
                out_tangents: c.out_tangents.len(),
            };
            return Err(fault(here.clone().field(field), problem));
        }
        Ok(RawChannel {
            interpolation: c.interpolation.map_or(default, Interpolation::from),
            times: c.times.clone(),
            values: c.values.iter().map(|&v| value(v)).collect(),
            tangents: (c.in_tangents.iter().zip(&c.out_tangents))
                .map(|(&a, &b)| (value(a), value(b)))
                .collect(),
        })
    }
    let vec3 = |c: &ChannelDesc<[f32; 3]>, field| raw(c, interpolation, field, here, Vec3::from);
    Ok(RawTrack {
        target: track.node.clone(),
        translation: track
            .translation
            .as_ref()
            .map(|c| vec3(c, "translation"))
            .transpose()?,
        rotation: (track.rotation.as_ref())
            .map(|c| raw(c, interpolation, "rotation", here, Quat::from_array))
            .transpose()?,
        rotation_mode: RotationMode::default(),
        scale: track.scale.as_ref().map(|c| vec3(c, "scale")).transpose()?,
    })
}

/// A track of the keyframes form: three channels sharing the keyframe
/// times, a field left out taking its value from `rest`.
fn keyframe_track(
    track: &TrackDesc,
    interpolation: Interpolation,
    length: f32,
    rest: LocalTransform,
    here: &Place,
) -> Result<RawTrack, Fault> {
    let n = track.keyframes.len();
    let mut times = Vec::with_capacity(n);
    let mut translations = Vec::with_capacity(n);
    let mut rotations = Vec::with_capacity(n);
    let mut scales = Vec::with_capacity(n);
    for (k, key) in track.keyframes.iter().enumerate() {
        let at = |(field, problem)| fault(here.clone().keyframe(k).field(field), problem);
        check_time(key.time, times.last().copied(), length).map_err(|p| at(("time", p)))?;
        times.push(key.time);
        translations
            .push(vec3_or(key.translation, rest.translation).map_err(|p| at(("translation", p)))?);
        rotations.push(match key.rotation {
            None => rest.rotation,
            Some(q) => check_rotation(q).map_err(|p| at(("rotation", p)))?,
        });
        scales.push(vec3_or(key.scale, rest.scale).map_err(|p| at(("scale", p)))?);
    }
    let channel = |values| RawChannel {
        interpolation,
        times: times.clone(),
        values,
        tangents: Vec::new(),
    };
    Ok(RawTrack {
        target: track.node.clone(),
        translation: Some(channel(translations)),
        rotation: Some(RawChannel {
            interpolation,
            times: times.clone(),
            values: rotations,
            tangents: Vec::new(),
        }),
        rotation_mode: RotationMode::default(),
        scale: Some(channel(scales)),
    })
}

/// A keyframe time: finite, within the clip, after the previous one.
fn check_time(time: f32, previous: Option<f32>, length: f32) -> Result<(), Problem> {
    if !time.is_finite() {
        return Err(Problem::NonFinite {
            component: None,
            value: time,
        });
    }
    if !(0.0..=length).contains(&time) {
        return Err(Problem::TimeOutOfRange { time, length });
    }
    match previous {
        Some(previous) if time == previous => Err(Problem::DuplicateTime(time)),
        Some(previous) if time < previous => Err(Problem::UnsortedTimes { previous, time }),
        _ => Ok(()),
    }
}

/// A keyframe's vector field, or `rest` when it is left out.
fn vec3_or(v: Option<[f32; 3]>, rest: Vec3) -> Result<Vec3, Problem> {
    match v {
        None => Ok(rest),
        Some(v) => match non_finite(&v) {
            Some(p) => Err(p),
            None => Ok(Vec3::from_array(v)),
        },
    }
}

/// Spawns a checked file (see [`NodeBatch::spawn_all`]) and adds its clips.
pub(super) fn spawn_plan(
    file: &SceneFile,
    plan: Plan,
    world: &mut World,
    library: &mut ClipLibrary,
) -> LoadedFile {
    let spawned = plan.nodes.spawn_all(world);
    let nodes = spawned.nodes;
    let animations = plan
        .clips
        .into_iter()
        .map(|(clip, mode, target_nodes)| LoadedClip {
            name: clip.name().to_owned(),
            id: library.add(clip),
            mode,
            targets: target_nodes.iter().map(|&t| nodes[t]).collect(),
            target_nodes,
        })
        .collect();
    let object_names = (file.nodes.iter())
        .flat_map(|d| d.objects.iter().map(|o| o.name.clone()))
        .collect();
    LoadedFile {
        nodes,
        names: file.nodes.iter().map(|d| d.name.clone()).collect(),
        objects: spawned.objects,
        object_names,
        animations,
    }
}
