use super::error::{Place, Problem, SceneFileError};
use super::locate::{fill_names, place_at};
use super::model::{NodeDesc, SceneFile};
use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene_animation::{
    ApplyMode, BindError, Binding, Clip, ClipId, ClipLibrary, Interpolation, RawChannel, RawClip,
    RawTrack, RotationMode, StateId, bind_clip,
};
use hecs_scene_graph::{Inherit, InitialTransform, LocalTransform, Name, SceneGraphExt};
use std::collections::HashMap;
use std::path::Path;

/// What [`load_scene`] spawned and added.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedScene {
    /// The node entities, in file order.
    pub nodes: Vec<Entity>,
    /// Their names, in file order.
    pub names: Vec<String>,
    /// The animations, in file order.
    pub animations: Vec<LoadedAnimation>,
}

/// One animation of a loaded file: its clip in the library and what it
/// drives.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedAnimation {
    /// The clip in the [`ClipLibrary`].
    pub id: ClipId,
    /// Its name.
    pub name: String,
    /// The mode the file asks it to be played in.
    pub mode: ApplyMode,
    /// The node of each of the clip's tracks, in track order (for
    /// [`Binding::Entities`]).
    pub targets: Vec<Entity>,
}

impl LoadedScene {
    /// The node with this name.
    #[must_use]
    pub fn node(&self, name: &str) -> Option<Entity> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.nodes[i])
    }

    /// The index of the animation named `name_or_index`, or else, if it is
    /// a number below the animation count, that index (a name wins: an
    /// animation may be called `"1"`).
    #[must_use]
    pub fn find_animation(&self, name_or_index: &str) -> Option<usize> {
        self.animations
            .iter()
            .position(|a| a.name == name_or_index)
            .or_else(|| {
                name_or_index
                    .parse::<usize>()
                    .ok()
                    .filter(|&i| i < self.animations.len())
            })
    }

    /// Binds animation `animation` to the player entity `player` with
    /// [`Binding::Entities`] (the loaded nodes) in the animation's mode; see
    /// [`bind_clip`].
    ///
    /// # Errors
    ///
    /// As [`bind_clip`] (for example [`BindError::AlreadyAnimated`]); an
    /// index past the end gives [`BindError::NoSuchClipIndex`].
    pub fn play(
        &self,
        world: &mut World,
        library: &ClipLibrary,
        player: Entity,
        animation: usize,
    ) -> Result<StateId, BindError> {
        let a = self
            .animations
            .get(animation)
            .ok_or(BindError::NoSuchClipIndex {
                index: animation,
                clips: self.animations.len(),
            })?;
        bind_clip(
            world,
            player,
            library,
            a.id,
            &Binding::Entities(a.targets.clone()),
            a.mode,
        )
    }

    /// Every animation's clip and mode, as [`save_scene`](super::save_scene)
    /// takes them.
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
/// normalised), [`InitialTransform`] = the same (its initial state),
/// [`Inherit`] from the two flags, a [`Name`], and its parent; nodes are
/// spawned parents first, siblings in file order. Each animation becomes a
/// clip whose tracks each have translation, rotation and scale channels
/// sharing the keyframe times (OGRE's `TransformKeyFrame`), with the
/// animation's interpolation and rotation interpolation; a keyframe field
/// left out is the identity (relative mode) or the node's file value
/// (absolute mode).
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
) -> Result<LoadedScene, SceneFileError> {
    SceneFile::from_json(json, source)?.spawn(source, world, library)
}

/// Reads the file at `path` and loads it with [`load_scene`]; errors name
/// the path.
///
/// # Errors
///
/// [`Problem::Io`] when the file cannot be read (or is not UTF-8), else as
/// [`load_scene`].
pub fn load_scene_file(
    path: &Path,
    world: &mut World,
    library: &mut ClipLibrary,
) -> Result<LoadedScene, SceneFileError> {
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
        Some("translation" | "scale") => Some(3),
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
    locals: Vec<LocalTransform>,
    parents: Vec<Option<usize>>,
    /// Parents first; siblings in file order.
    spawn_order: Vec<usize>,
    /// Clip, mode and node index per track.
    clips: Vec<(Clip, ApplyMode, Vec<usize>)>,
}

/// `q` normalised in `f64`, or `None` for a zero quaternion. A quaternion
/// already of unit length to `f32` rounding is kept bit for bit, so that
/// load → save → load reproduces it exactly.
pub(super) fn normalise(q: [f32; 4]) -> Option<Quat> {
    let len2: f64 = q.iter().map(|&c| f64::from(c) * f64::from(c)).sum();
    if len2 <= 0.0 || !len2.is_finite() {
        return None;
    }
    if (len2 - 1.0).abs() <= 1e-6 {
        return Some(Quat::from_array(q));
    }
    let len = len2.sqrt();
    let [x, y, z, w] = q.map(|c| (f64::from(c) / len) as f32);
    Some(Quat::from_xyzw(x, y, z, w))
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

/// Checks the whole file and turns it into clips and transforms.
pub(super) fn plan(file: &SceneFile, source: &str) -> Result<Plan, SceneFileError> {
    let fail = |place: Place, problem: Problem| Err(SceneFileError::new(source, place, problem));
    let nodes = &file.nodes;
    let mut index_of: HashMap<&str, usize> = HashMap::with_capacity(nodes.len());
    for (i, n) in nodes.iter().enumerate() {
        index_of.entry(n.name.as_str()).or_insert(i);
    }

    let mut locals = Vec::with_capacity(nodes.len());
    let mut parents = Vec::with_capacity(nodes.len());
    for (i, n) in nodes.iter().enumerate() {
        let here = || Place::node(i, &n.name);
        let first = index_of[n.name.as_str()];
        if first != i {
            return fail(here().field("name"), Problem::DuplicateName { first });
        }
        let parent = match &n.parent {
            None => None,
            Some(p) => match index_of.get(p.as_str()) {
                Some(&j) => Some(j),
                None => return fail(here().field("parent"), Problem::UnknownParent(p.clone())),
            },
        };
        parents.push(parent);
        locals.push(node_local(n).map_err(|(field, problem)| {
            SceneFileError::new(source, here().field(field), problem)
        })?);
    }
    if let Some((i, cycle)) = find_cycle(&parents) {
        let names = cycle.iter().map(|&j| nodes[j].name.clone()).collect();
        return fail(
            Place::node(i, &nodes[i].name).field("parent"),
            Problem::ParentCycle(names),
        );
    }
    let spawn_order = parents_first(&parents);

    let mut clips = Vec::with_capacity(file.animations.len());
    let mut animation_of: HashMap<&str, usize> = HashMap::new();
    for (a, anim) in file.animations.iter().enumerate() {
        let here = || Place::animation(a, Some(&anim.name));
        if let Some(&first) = animation_of.get(anim.name.as_str()) {
            return fail(here().field("name"), Problem::DuplicateAnimation { first });
        }
        animation_of.insert(&anim.name, a);
        let length = anim.length;
        if !length.is_finite() {
            let problem = Problem::NonFinite {
                component: None,
                value: length,
            };
            return fail(here().field("length"), problem);
        }
        if length < 0.0 {
            return fail(here().field("length"), Problem::NegativeLength(length));
        }
        let mode = ApplyMode::from(anim.mode);
        let interpolation = Interpolation::from(anim.interpolation);
        let rotation_mode = RotationMode::from(anim.rotation_interpolation);

        let mut track_of: HashMap<usize, usize> = HashMap::new();
        let mut raw_tracks = Vec::with_capacity(anim.tracks.len());
        let mut targets = Vec::with_capacity(anim.tracks.len());
        for (t, track) in anim.tracks.iter().enumerate() {
            let here = || here().track(t, &track.node);
            let Some(&node) = index_of.get(track.node.as_str()) else {
                return fail(
                    here().field("node"),
                    Problem::UnknownNode(track.node.clone()),
                );
            };
            if let Some(&first) = track_of.get(&node) {
                return fail(here().field("node"), Problem::DuplicateTrack { first });
            }
            track_of.insert(node, t);
            if track.keyframes.is_empty() {
                return fail(here().field("keyframes"), Problem::NoKeyframes);
            }
            let rest = match mode {
                ApplyMode::Relative => LocalTransform::IDENTITY,
                ApplyMode::Absolute => locals[node],
            };
            let n = track.keyframes.len();
            let mut times = Vec::with_capacity(n);
            let mut translations = Vec::with_capacity(n);
            let mut rotations = Vec::with_capacity(n);
            let mut scales = Vec::with_capacity(n);
            for (k, key) in track.keyframes.iter().enumerate() {
                let here = || here().keyframe(k);
                let time = key.time;
                let problem = if !time.is_finite() {
                    Some(Problem::NonFinite {
                        component: None,
                        value: time,
                    })
                } else if !(0.0..=length).contains(&time) {
                    Some(Problem::TimeOutOfRange { time, length })
                } else {
                    match times.last() {
                        Some(&previous) if time == previous => Some(Problem::DuplicateTime(time)),
                        Some(&previous) if time < previous => {
                            Some(Problem::UnsortedTimes { previous, time })
                        }
                        _ => None,
                    }
                };
                if let Some(problem) = problem {
                    return fail(here().field("time"), problem);
                }
                times.push(time);
                translations.push(match key.translation {
                    None => rest.translation,
                    Some(v) => match non_finite(&v) {
                        Some(p) => return fail(here().field("translation"), p),
                        None => Vec3::from_array(v),
                    },
                });
                rotations.push(match key.rotation {
                    None => rest.rotation,
                    Some(q) => match check_rotation(q) {
                        Ok(q) => q,
                        Err(p) => return fail(here().field("rotation"), p),
                    },
                });
                scales.push(match key.scale {
                    None => rest.scale,
                    Some(v) => match non_finite(&v) {
                        Some(p) => return fail(here().field("scale"), p),
                        None => Vec3::from_array(v),
                    },
                });
            }
            let channel = |values| RawChannel {
                interpolation,
                times: times.clone(),
                values,
                tangents: Vec::new(),
            };
            raw_tracks.push(RawTrack {
                target: track.node.clone(),
                translation: Some(channel(translations)),
                rotation: Some(RawChannel {
                    interpolation,
                    times: times.clone(),
                    values: rotations,
                    tangents: Vec::new(),
                }),
                rotation_mode,
                scale: Some(channel(scales)),
            });
            targets.push(node);
        }
        let raw = RawClip {
            name: anim.name.clone(),
            length,
            tracks: raw_tracks,
            markers: Vec::new(),
        };
        // Everything Clip::new checks was checked above; should it find
        // more, its error keeps the place.
        let clip = Clip::new(raw).map_err(|e| {
            let mut place = here();
            if let Some((t, target)) = &e.track {
                place = place.track(*t, target);
            }
            place.keyframe = e.key;
            place.field = e.channel.map(|c| c.to_string());
            SceneFileError::new(source, place, Problem::Clip(Box::new(e)))
        })?;
        clips.push((clip, mode, targets));
    }
    Ok(Plan {
        locals,
        parents,
        spawn_order,
        clips,
    })
}

/// A finite, non-zero rotation, normalised.
fn check_rotation(q: [f32; 4]) -> Result<Quat, Problem> {
    if let Some(p) = non_finite(&q) {
        return Err(p);
    }
    normalise(q).ok_or(Problem::ZeroRotation)
}

/// A node's local transform, or the field at fault and why.
fn node_local(n: &NodeDesc) -> Result<LocalTransform, (&'static str, Problem)> {
    if let Some(p) = non_finite(&n.translation) {
        return Err(("translation", p));
    }
    let rotation = check_rotation(n.rotation).map_err(|p| ("rotation", p))?;
    if let Some(p) = non_finite(&n.scale) {
        return Err(("scale", p));
    }
    Ok(LocalTransform::new(
        Vec3::from_array(n.translation),
        rotation,
        Vec3::from_array(n.scale),
    ))
}

/// The first cycle of the parent links, as the node (of the cycle) where
/// it is reported and the chain from it back to it.
fn find_cycle(parents: &[Option<usize>]) -> Option<(usize, Vec<usize>)> {
    // 0: not seen, 1: on the current walk, 2: known to reach a root.
    let mut state = vec![0u8; parents.len()];
    for start in 0..parents.len() {
        let mut walk = Vec::new();
        let mut current = Some(start);
        while let Some(i) = current {
            match state[i] {
                2 => break,
                1 => {
                    let from = walk.iter().position(|&j| j == i).unwrap_or(0);
                    let mut cycle = walk[from..].to_vec();
                    // Start the chain at the cycle's first node in file order.
                    let min = (0..cycle.len()).min_by_key(|&m| cycle[m]).unwrap_or(0);
                    cycle.rotate_left(min);
                    cycle.push(cycle[0]);
                    return Some((cycle[0], cycle));
                }
                _ => {
                    state[i] = 1;
                    walk.push(i);
                    current = parents[i];
                }
            }
        }
        for j in walk {
            state[j] = 2;
        }
    }
    None
}

/// Node indices with every parent before its children, and children of
/// one parent in file order (by depth, then index).
fn parents_first(parents: &[Option<usize>]) -> Vec<usize> {
    let mut depth: Vec<Option<usize>> = vec![None; parents.len()];
    for start in 0..parents.len() {
        let mut chain = Vec::new();
        let mut current = Some(start);
        let mut base = 0;
        while let Some(i) = current {
            if let Some(d) = depth[i] {
                base = d + 1;
                break;
            }
            // Cycles were refused before; never loop on one anyway.
            if chain.len() > parents.len() {
                break;
            }
            chain.push(i);
            current = parents[i];
        }
        for (k, &i) in chain.iter().rev().enumerate() {
            depth[i] = Some(base + k);
        }
    }
    let mut order: Vec<usize> = (0..parents.len()).collect();
    order.sort_by_key(|&i| (depth[i].unwrap_or(0), i));
    order
}

/// Spawns a checked file: cannot fail but for a broken invariant, which is
/// rolled back and reported.
pub(super) fn spawn_plan(
    file: &SceneFile,
    plan: Plan,
    source: &str,
    world: &mut World,
    library: &mut ClipLibrary,
) -> Result<LoadedScene, SceneFileError> {
    let n = file.nodes.len();
    let mut entities: Vec<Option<Entity>> = vec![None; n];
    let mut spawned = Vec::with_capacity(n);
    for &i in &plan.spawn_order {
        let desc = &file.nodes[i];
        let local = plan.locals[i];
        // Parents are spawned first; `spawn_child` links in O(1) (a
        // `set_parent` here walked up to the root and scanned the siblings
        // for every node).
        let e = match plan.parents[i].and_then(|p| entities[p]) {
            Some(parent) => match world.spawn_child(parent, local) {
                Ok(e) => e,
                Err(err) => {
                    for e in spawned {
                        let _ = world.despawn(e);
                    }
                    let place = Place::node(i, &desc.name).field("parent");
                    return Err(SceneFileError::new(source, place, Problem::Hierarchy(err)));
                }
            },
            None => world.spawn_node(local),
        };
        // Replaces the bundle's `Inherit` and `InitialTransform`, adds `Name`.
        let _ = world.insert(
            e,
            (
                Inherit {
                    orientation: desc.inherit_orientation,
                    scale: desc.inherit_scale,
                },
                InitialTransform(local),
                Name(desc.name.clone()),
            ),
        );
        spawned.push(e);
        entities[i] = Some(e);
    }
    let nodes: Vec<Entity> = entities.into_iter().flatten().collect();
    let animations = plan
        .clips
        .into_iter()
        .map(|(clip, mode, targets)| LoadedAnimation {
            name: clip.name().to_owned(),
            id: library.add(clip),
            mode,
            targets: targets.into_iter().map(|t| nodes[t]).collect(),
        })
        .collect();
    Ok(LoadedScene {
        nodes,
        names: file.nodes.iter().map(|d| d.name.clone()).collect(),
        animations,
    })
}
