use crate::accessor::{self, Layout};
use crate::error::{GltfError, GltfErrorKind};
use crate::load::{self, Budget, Buffers};
use crate::outcome::{GltfImport, ImportOptions, NotImported};
use glam::{Mat4, Quat, Vec3};
use gltf::json::{
    self,
    animation::{Interpolation as GltfInterpolation, Property},
    validation::Checked,
};
use hecs::{Entity, World};
use hecs_scene_animation::{
    AfterLastKey, ApplyMode, Clip, ClipLibrary, Interpolation, LoadedClip, RawChannel, RawClip,
    RawTrack, RotationMode,
};
use hecs_scene_graph::{LocalTransform, NO_PARENT, NewNode, NodeBatch, Topology};
use std::collections::HashMap;
use std::path::Path;

/// Imports a `.gltf` or `.glb` file: spawns the nodes of one scene into
/// `world` and adds one clip per animation to `library`.
///
/// External buffers are resolved against the file's directory. Whether the
/// data is binary or JSON glTF is told by its content, not the extension.
/// Only the buffers that imported animation data lies in are read (mesh and
/// image data are not this importer's business).
///
/// # Examples
///
/// ```
/// use hecs_scene_gltf::{import_file, ImportOptions};
/// use hecs_scene_graph::Name;
///
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/gltf/Fox.glb");
/// let mut world = hecs::World::new();
/// let mut library = hecs_scene_animation::ClipLibrary::new();
/// let fox = import_file(&path, &mut world, &mut library, &ImportOptions::default())?;
///
/// assert_eq!(fox.nodes.len(), 26);
/// let hips = fox.node(4).unwrap();
/// assert_eq!(world.get::<&Name>(hips)?.as_str(), "b_Hip_01");
/// let names: Vec<&str> = fox.clips.iter().map(|c| c.name.as_str()).collect();
/// assert_eq!(names, ["Survey", "Walk", "Run"]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
///
/// A [`GltfError`] naming the file (its path as given) and the problem; see
/// [`GltfErrorKind`]. Nothing is spawned and no clip is added then.
pub fn import_file(
    path: &Path,
    world: &mut World,
    library: &mut ClipLibrary,
    options: &ImportOptions,
) -> Result<GltfImport, GltfError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| GltfError::new(&file, GltfErrorKind::Io(e)))?;
    let base = match path.parent() {
        Some(p) if p.as_os_str().is_empty() => Some(Path::new(".")),
        other => other,
    };
    import_slice(&bytes, base, &file, world, library, options)
}

/// Imports `.glb` or `.gltf` bytes, like [`import_file`].
///
/// External buffers (relative URIs) are resolved against `base_dir`; with
/// `None`, a document that needs one fails with
/// [`GltfErrorKind::MissingBuffer`]. `name_for_errors` is what
/// [`GltfError::file`] will say.
///
/// The nodes of the scene chosen by `options` are spawned depth-first,
/// parents before children, children in glTF order, each with its glTF
/// transform as both [`LocalTransform`] and initial state (the rest pose
/// that absolute-mode blending starts from) and its glTF name as [`Name`](hecs_scene_graph::Name).
/// A node `matrix` (other than the identity) is decomposed into translation,
/// rotation and scale and wins over `translation`/`rotation`/`scale`;
/// rotations are normalised.
///
/// Each animation becomes one clip (length: its largest key time), with
/// one track per target node and `STEP`/`LINEAR`/`CUBICSPLINE` mapped to
/// [`Interpolation::Step`]/[`Interpolation::Linear`]/[`Interpolation::Cubic`];
/// rotations use [`RotationMode::Slerp`]. Animations whose channels all go
/// unimported still get a clip (without tracks), so that
/// [`GltfImport::clips`] stays indexed by glTF animation index.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_gltf::{import_slice, ImportOptions};
/// use hecs_scene_graph::LocalTransform;
///
/// let gltf = br#"{
///   "asset": {"version": "2.0"},
///   "nodes": [{"name": "a", "matrix": [2,0,0,0, 0,2,0,0, 0,0,2,0, 1,2,3,1]}]
/// }"#;
/// let mut world = hecs::World::new();
/// let mut library = hecs_scene_animation::ClipLibrary::new();
/// let scene = import_slice(gltf, None, "inline.gltf", &mut world, &mut library, &ImportOptions::default())?;
/// let local = *world.get::<&LocalTransform>(scene.roots[0])?;
/// assert_eq!(local.translation, Vec3::new(1.0, 2.0, 3.0));
/// assert_eq!(local.scale, Vec3::splat(2.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
///
/// As [`import_file`]; nothing is spawned and no clip is added then.
pub fn import_slice(
    bytes: &[u8],
    base_dir: Option<&Path>,
    name_for_errors: &str,
    world: &mut World,
    library: &mut ClipLibrary,
    options: &ImportOptions,
) -> Result<GltfImport, GltfError> {
    let error = |kind| GltfError::new(name_for_errors, kind);
    let plan = Plan::new(bytes, base_dir, options).map_err(error)?;
    Ok(plan.apply(world, library))
}

/// Everything an import will do, checked before the world is touched.
struct Plan {
    scene: Option<usize>,
    /// The number of glTF nodes.
    node_count: usize,
    /// The scene's nodes, depth-first, parents first, children in glTF
    /// order: the glTF index of each node of `batch`.
    order: Vec<usize>,
    batch: NodeBatch,
    /// Per glTF node: the name its tracks go by.
    labels: Vec<String>,
    roots: Vec<usize>,
    /// Built clips and the glTF node of each of their tracks.
    clips: Vec<(Clip, Vec<usize>)>,
    not_imported: Vec<NotImported>,
    non_uniform_scale_parents: Vec<usize>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum TrsPath {
    Translation,
    Rotation,
    Scale,
}

impl TrsPath {
    fn name(self) -> &'static str {
        match self {
            Self::Translation => "translation",
            Self::Rotation => "rotation",
            Self::Scale => "scale",
        }
    }
}

/// The most key components (key times plus value components, over all
/// imported channels of all animations) one import reads: 2²⁷, 512 MiB of
/// `f32` (a ten-minute, 30 fps take of 100 joints with TRS keys has about
/// 23 million). Beyond it the import fails with [`GltfErrorKind::TooLarge`]
/// rather than exhausting memory.
///
/// # Examples
///
/// ```
/// use hecs_scene_gltf::MAX_KEY_COMPONENTS;
///
/// // 512 MiB of f32 key data at most, whatever the budget.
/// assert_eq!(MAX_KEY_COMPONENTS * 4, 512 << 20);
/// ```
pub const MAX_KEY_COMPONENTS: u64 = 1 << 27;

/// The default decoding budget ([`ImportOptions::max_decoded_bytes`]) per
/// byte read: accessor data decodes to at most 4 bytes per byte it is
/// stored in (normalised bytes to `f32`), so 16 leaves room for accessors
/// that share a buffer view.
///
/// # Examples
///
/// ```
/// use hecs_scene_gltf::{DEFAULT_DECODED_BYTES_PER_INPUT_BYTE, MIN_DEFAULT_DECODED_BYTES};
///
/// // A 10 MB file may decode 160 MB of key data by default.
/// let budget = (10_000_000 * DEFAULT_DECODED_BYTES_PER_INPUT_BYTE).max(MIN_DEFAULT_DECODED_BYTES);
/// assert_eq!(budget, 160_000_000);
/// ```
pub const DEFAULT_DECODED_BYTES_PER_INPUT_BYTE: u64 = 16;

/// The smallest default decoding budget (16 MiB, four million keyed
/// vectors), for small files.
///
/// # Examples
///
/// ```
/// use hecs_scene_gltf::{GltfErrorKind, ImportOptions, MIN_DEFAULT_DECODED_BYTES, import_file};
///
/// assert_eq!(MIN_DEFAULT_DECODED_BYTES, 16 * 1024 * 1024);
/// // The fox (160 KB) fits the default budget, not one of 1 KiB.
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/gltf/Fox.glb");
/// let (mut world, mut library) = (hecs::World::new(), Default::default());
/// assert!(import_file(&path, &mut world, &mut library, &ImportOptions::default()).is_ok());
/// let tight = ImportOptions { max_decoded_bytes: Some(1024), ..ImportOptions::default() };
/// let err = import_file(&path, &mut hecs::World::new(), &mut library, &tight).unwrap_err();
/// assert!(matches!(err.kind, GltfErrorKind::OverBudget { .. }), "{err}");
/// ```
pub const MIN_DEFAULT_DECODED_BYTES: u64 = 16 << 20;

const IDENTITY_MATRIX: [f32; 16] = [
    1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
];

/// Whether the three components differ (signed: a mirror is non-uniform).
fn is_non_uniform(s: Vec3) -> bool {
    let spread = s.max_element() - s.min_element();
    spread > 1e-6 * s.abs().max_element()
}

/// Whether `q` turns by more than about 2·10⁻⁶ rad.
fn is_rotated(q: Quat) -> bool {
    Vec3::new(q.x, q.y, q.z).length() > 1e-6
}

/// A node's rest transform, and whether its matrix had to be approximated.
fn node_transform(
    index: usize,
    node: &json::Node,
) -> Result<(LocalTransform, bool), GltfErrorKind> {
    let bad = |reason: &str| GltfErrorKind::BadNodeTransform {
        node: index,
        reason: reason.to_owned(),
    };
    if let Some(m) = node.matrix.filter(|m| *m != IDENTITY_MATRIX) {
        if !m.iter().all(|v| v.is_finite()) {
            return Err(bad("the matrix has a non-finite element"));
        }
        let matrix = Mat4::from_cols_array(&m);
        let (scale, rotation, translation) = matrix.to_scale_rotation_translation();
        let len = rotation.length();
        if !(len.is_finite() && len > 0.0 && scale.is_finite() && translation.is_finite()) {
            return Err(bad(
                "the matrix does not decompose into translation, rotation and scale (an axis of zero scale?)",
            ));
        }
        let rotation = rotation / len;
        // Shear shows in the upper 3×3 (compared relative to its size, so a
        // large translation does not hide it), projection in the last row.
        let back = Mat4::from_scale_rotation_translation(scale, rotation, translation);
        let linear = |m: &Mat4| {
            [
                m.x_axis.truncate(),
                m.y_axis.truncate(),
                m.z_axis.truncate(),
            ]
        };
        let size = linear(&matrix)
            .iter()
            .fold(0.0f32, |a, c| a.max(c.abs().max_element()));
        let sheared = linear(&matrix)
            .iter()
            .zip(linear(&back))
            .any(|(a, b)| !a.abs_diff_eq(b, 1e-4 * size));
        let projective = !matrix.row(3).abs_diff_eq(glam::Vec4::W, 1e-6);
        let non_trs = sheared || projective;
        return Ok((LocalTransform::new(translation, rotation, scale), non_trs));
    }
    let translation = Vec3::from(node.translation.unwrap_or([0.0; 3]));
    let rotation = node
        .rotation
        .map_or(Quat::IDENTITY, |r| Quat::from_array(r.0));
    let scale = Vec3::from(node.scale.unwrap_or([1.0; 3]));
    if !translation.is_finite() {
        return Err(bad("the translation is not finite"));
    }
    if !scale.is_finite() {
        return Err(bad("the scale is not finite"));
    }
    let len = rotation.length();
    if !(len.is_finite() && len > 0.0) {
        return Err(bad("the rotation is not finite or has zero length"));
    }
    Ok((
        LocalTransform::new(translation, rotation / len, scale),
        false,
    ))
}

/// `#<digits>`: the form of the fallback track names.
fn is_index_label(name: &str) -> bool {
    name.strip_prefix('#')
        .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
}

fn raw_channel<T: Copy>(
    interpolation: GltfInterpolation,
    times: &[f32],
    values: Vec<T>,
) -> RawChannel<T> {
    match interpolation {
        GltfInterpolation::CubicSpline => RawChannel::cubic(
            times
                .iter()
                .zip(values.chunks_exact(3))
                .map(|(&t, k)| (t, k[0], k[1], k[2])),
        ),
        GltfInterpolation::Linear => {
            RawChannel::new(Interpolation::Linear, times.iter().copied().zip(values))
        }
        GltfInterpolation::Step => {
            RawChannel::new(Interpolation::Step, times.iter().copied().zip(values))
        }
    }
}

fn to_usize(v: u64) -> usize {
    usize::try_from(v).unwrap_or(usize::MAX)
}

/// Parent and children of every node.
type Hierarchy = (Vec<Option<usize>>, Vec<Vec<usize>>);

/// The hierarchy, checked: indices in range, at most one parent per node,
/// no cycles.
fn hierarchy(root: &json::Root) -> Result<Hierarchy, GltfErrorKind> {
    let n = root.nodes.len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, node) in root.nodes.iter().enumerate() {
        for c in node.children.iter().flatten() {
            let c = c.value();
            if c >= n {
                return Err(GltfErrorKind::IndexOutOfRange {
                    what: format!("node {i}: child node"),
                    index: c,
                    len: n,
                });
            }
            let reason = match parent[c] {
                _ if c == i => Some("is its own child".to_owned()),
                Some(p) if p == i => {
                    Some(format!("is listed twice among the children of node {i}"))
                }
                Some(p) => Some(format!("is a child of both node {p} and node {i}")),
                None => None,
            };
            if let Some(reason) = reason {
                return Err(GltfErrorKind::Hierarchy { node: c, reason });
            }
            parent[c] = Some(i);
            children[i].push(c);
        }
    }
    // The one loop detector of the project (docs/ARCHITECTURE.md).
    if n >= NO_PARENT as usize {
        return Err(GltfErrorKind::IndexOutOfRange {
            what: "node count".to_owned(),
            index: n,
            len: NO_PARENT as usize,
        });
    }
    let links: Vec<u32> = (parent.iter())
        .map(|p| p.map_or(NO_PARENT, |p| p as u32))
        .collect();
    if let Some(cycle) = Topology::from_parents(&links).cut_loops().first() {
        return Err(GltfErrorKind::Hierarchy {
            node: cycle[0] as usize,
            reason: "is its own ancestor (the children form a cycle)".to_owned(),
        });
    }
    Ok((parent, children))
}

/// The scene to import and its root nodes.
fn scene_roots(
    root: &json::Root,
    options: &ImportOptions,
    parent: &[Option<usize>],
) -> Result<(Option<usize>, Vec<usize>), GltfErrorKind> {
    let n = root.nodes.len();
    let scenes = root.scenes.len();
    let scene = match (options.scene, root.scene) {
        (Some(s), _) if s >= scenes => {
            return Err(GltfErrorKind::IndexOutOfRange {
                what: "scene (ImportOptions::scene)".to_owned(),
                index: s,
                len: scenes,
            });
        }
        (Some(s), _) => Some(s),
        (None, Some(s)) if s.value() >= scenes => {
            return Err(GltfErrorKind::IndexOutOfRange {
                what: "default scene".to_owned(),
                index: s.value(),
                len: scenes,
            });
        }
        (None, Some(s)) => Some(s.value()),
        (None, None) => (scenes > 0).then_some(0),
    };
    let Some((s, listed_roots)) = scene.and_then(|s| root.scenes.get(s).map(|sc| (s, &sc.nodes)))
    else {
        return Ok((None, (0..n).filter(|&i| parent[i].is_none()).collect()));
    };
    let mut listed = vec![false; n];
    let mut roots = Vec::with_capacity(listed_roots.len());
    for r in listed_roots {
        let r = r.value();
        if r >= n {
            return Err(GltfErrorKind::IndexOutOfRange {
                what: format!("scene {s}: node"),
                index: r,
                len: n,
            });
        }
        if let Some(p) = parent[r] {
            return Err(GltfErrorKind::Hierarchy {
                node: r,
                reason: format!("is a root of scene {s} but a child of node {p}"),
            });
        }
        if std::mem::replace(&mut listed[r], true) {
            return Err(GltfErrorKind::Hierarchy {
                node: r,
                reason: format!("is listed twice in scene {s}"),
            });
        }
        roots.push(r);
    }
    Ok((Some(s), roots))
}

/// Track target names: the glTF name where it is unique in the document
/// (and not itself of the `#<digits>` form), else `#<node index>`.
fn target_names(root: &json::Root) -> Vec<String> {
    let mut count: HashMap<&str, usize> = HashMap::new();
    for name in root.nodes.iter().filter_map(|n| n.name.as_deref()) {
        *count.entry(name).or_default() += 1;
    }
    root.nodes
        .iter()
        .enumerate()
        .map(|(i, node)| match node.name.as_deref() {
            Some(name)
                if !name.is_empty() && count.get(name) == Some(&1) && !is_index_label(name) =>
            {
                name.to_owned()
            }
            _ => format!("#{i}"),
        })
        .collect()
}

/// The scene's nodes as a batch in `order` (depth-first, so children keep
/// their glTF order): rest pose as local transform and initial state, the
/// glTF name.
fn node_batch(
    order: &[usize],
    parent: &[Option<usize>],
    locals: &[LocalTransform],
    root: &json::Root,
) -> Result<NodeBatch, GltfErrorKind> {
    let mut position = vec![usize::MAX; parent.len()];
    for (b, &i) in order.iter().enumerate() {
        position[i] = b;
    }
    let nodes = order.iter().map(|&i| NewNode {
        // A scene node's parent is in the scene and comes before it.
        parent: parent[i].map(|p| position[p]),
        name: root.nodes[i].name.clone(),
        ..NewNode::new(locals[i])
    });
    NodeBatch::new(nodes.collect()).map_err(|e| GltfErrorKind::Hierarchy {
        node: order.first().copied().unwrap_or(0),
        reason: e.to_string(),
    })
}

/// Turns animations into clips, collecting what is not imported and which
/// nodes the keys scale non-uniformly or rotate.
struct Animations<'d, 'b> {
    root: &'d json::Root,
    buffers: Buffers<'b>,
    in_scene: Vec<bool>,
    target_names: Vec<String>,
    not_imported: Vec<NotImported>,
    /// Per node: one of its scale keys is non-uniform.
    non_uniform_keys: Vec<bool>,
    /// Per node: one of its rotation keys is not the identity.
    rotated_keys: Vec<bool>,
    /// Key components (times and value components) read so far.
    components: u64,
}

/// A channel to import: its node, property, and sampler with its index.
type Target<'a> = (usize, TrsPath, (usize, &'a json::animation::Sampler));

impl Animations<'_, '_> {
    /// The clip of animation `a` and the glTF node of each of its tracks.
    fn clip(
        &mut self,
        a: usize,
        animation: &json::Animation,
    ) -> Result<(Clip, Vec<usize>), GltfErrorKind> {
        let mut tracks: Vec<RawTrack> = Vec::new();
        let mut track_nodes: Vec<usize> = Vec::new();
        // Node → its track, so each channel finds it without a search.
        let mut track_of: Vec<Option<usize>> = vec![None; self.target_names.len()];
        let mut seen: HashMap<(usize, TrsPath), usize> = HashMap::new();
        let mut length = 0.0f32;
        for (c, channel) in animation.channels.iter().enumerate() {
            let Some((node, path, sampler)) = self.channel_target(a, c, animation, channel)? else {
                continue;
            };
            if let Some(&first) = seen.get(&(node, path)) {
                return Err(GltfErrorKind::DuplicateChannel {
                    animation: a,
                    channel: c,
                    first,
                    node,
                    path: path.name(),
                });
            }
            seen.insert((node, path), c);
            let track = match track_of[node] {
                Some(t) => t,
                None => {
                    track_nodes.push(node);
                    tracks.push(RawTrack {
                        target: self.target_names[node].clone(),
                        rotation_mode: RotationMode::Slerp,
                        ..RawTrack::default()
                    });
                    track_of[node] = Some(tracks.len() - 1);
                    tracks.len() - 1
                }
            };
            let last = self.read_channel((a, c), node, path, sampler, &mut tracks[track])?;
            length = length.max(last);
        }
        let name = match &animation.name {
            Some(name) if !name.is_empty() => name.clone(),
            _ => format!("animation {a}"),
        };
        let clip = Clip::new(RawClip {
            name,
            length,
            tracks,
            markers: Vec::new(),
            // glTF's rule whatever mode the clip is played in
            // (docs/SEMANTICS.md §6).
            after_last_key: Some(AfterLastKey::Hold),
        })
        .map_err(|error| GltfErrorKind::Clip {
            animation: a,
            error: Box::new(error),
        })?;
        Ok((clip, track_nodes))
    }

    /// The target of channel `c` of animation `a` if it is imported; `None`,
    /// with a report, if it is not.
    fn channel_target<'a>(
        &mut self,
        a: usize,
        c: usize,
        animation: &'a json::Animation,
        channel: &json::animation::Channel,
    ) -> Result<Option<Target<'a>>, GltfErrorKind> {
        let n = self.root.nodes.len();
        let node = channel.target.node.value();
        if node >= n {
            return Err(GltfErrorKind::IndexOutOfRange {
                what: format!("animation {a}, channel {c}: target node"),
                index: node,
                len: n,
            });
        }
        let s = channel.sampler.value();
        let Some(sampler) = animation.samplers.get(s) else {
            return Err(GltfErrorKind::IndexOutOfRange {
                what: format!("animation {a}, channel {c}: sampler"),
                index: s,
                len: animation.samplers.len(),
            });
        };
        let path = match channel.target.path {
            Checked::Valid(Property::Translation) => TrsPath::Translation,
            Checked::Valid(Property::Rotation) => TrsPath::Rotation,
            Checked::Valid(Property::Scale) => TrsPath::Scale,
            Checked::Valid(Property::MorphTargetWeights) => {
                self.not_imported.push(NotImported::MorphWeights {
                    animation: a,
                    channel: c,
                    node,
                });
                return Ok(None);
            }
            Checked::Invalid => {
                return Err(GltfErrorKind::Invalid(format!(
                    "animation {a}, channel {c}: the target path is none of translation, rotation, scale, weights"
                )));
            }
        };
        if !self.in_scene[node] {
            self.not_imported.push(NotImported::ChannelOutsideScene {
                animation: a,
                channel: c,
                node,
            });
            return Ok(None);
        }
        Ok(Some((node, path, (s, sampler))))
    }

    /// Reads one channel's keys into `track`; returns its largest finite
    /// key time (0 if it has none).
    fn read_channel(
        &mut self,
        (a, c): (usize, usize),
        node: usize,
        path: TrsPath,
        (s, sampler): (usize, &json::animation::Sampler),
        track: &mut RawTrack,
    ) -> Result<f32, GltfErrorKind> {
        let root = self.root;
        let Checked::Valid(interpolation) = sampler.interpolation else {
            return Err(GltfErrorKind::Invalid(format!(
                "animation {a}, sampler {s}: the interpolation is none of LINEAR, STEP, CUBICSPLINE"
            )));
        };
        let (input, output) = (sampler.input.value(), sampler.output.value());
        let (n_in, n_out) = (
            accessor::count(root, input)?,
            accessor::count(root, output)?,
        );
        let cubic = interpolation == GltfInterpolation::CubicSpline;
        let expected = if cubic {
            n_in.checked_mul(3)
        } else {
            Some(n_in)
        };
        if expected != Some(n_out) {
            return Err(GltfErrorKind::KeyCountMismatch {
                animation: a,
                channel: c,
                sampler: s,
                input: to_usize(n_in),
                output: to_usize(n_out),
                expected: expected.map_or(usize::MAX, to_usize),
            });
        }
        let per_value = if path == TrsPath::Rotation { 4 } else { 3 };
        self.components = n_out
            .checked_mul(per_value)
            .and_then(|v| v.checked_add(n_in))
            .and_then(|v| v.checked_add(self.components))
            .unwrap_or(u64::MAX);
        if self.components > MAX_KEY_COMPONENTS {
            return Err(GltfErrorKind::TooLarge {
                animation: a,
                channel: c,
            });
        }
        let times = accessor::read(root, &mut self.buffers, input, Layout::Times)?;
        let last = times
            .iter()
            .filter(|t| t.is_finite())
            .fold(0.0f32, |l, &t| l.max(t));
        let layout = match path {
            TrsPath::Rotation => Layout::Rotation,
            _ => Layout::Vec3,
        };
        let values = accessor::read(root, &mut self.buffers, output, layout)?;
        // The value of each key: every element, or the middle one of each
        // (in-tangent, value, out-tangent) triple.
        let key_values = |stride: usize| {
            let (skip, step) = if cubic { (1, 3) } else { (0, 1) };
            values.chunks_exact(stride).skip(skip).step_by(step)
        };
        match path {
            TrsPath::Translation => {
                let v = values.chunks_exact(3).map(Vec3::from_slice).collect();
                track.translation = Some(raw_channel(interpolation, &times, v));
            }
            TrsPath::Scale => {
                if key_values(3).any(|s| is_non_uniform(Vec3::from_slice(s))) {
                    self.non_uniform_keys[node] = true;
                }
                let v = values.chunks_exact(3).map(Vec3::from_slice).collect();
                track.scale = Some(raw_channel(interpolation, &times, v));
            }
            TrsPath::Rotation => {
                if key_values(4).any(|q| is_rotated(Quat::from_slice(q))) {
                    self.rotated_keys[node] = true;
                }
                let v = values.chunks_exact(4).map(Quat::from_slice).collect();
                track.rotation = Some(raw_channel(interpolation, &times, v));
            }
        }
        Ok(last)
    }
}

/// The imported nodes whose scale may be non-uniform (in the rest pose,
/// inherited scale included, or by a scale key of theirs or an ancestor's)
/// and that have a child rotated in the rest pose or by a key.
fn non_uniform_scale_parents(
    order: &[usize],
    parent: &[Option<usize>],
    children: &[Vec<usize>],
    locals: &[LocalTransform],
    animations: &Animations<'_, '_>,
) -> Vec<usize> {
    let n = parent.len();
    let mut derived_scale = vec![Vec3::ONE; n];
    let mut keyed = vec![false; n];
    for &i in order {
        let (ps, pk) = parent[i].map_or((Vec3::ONE, false), |p| (derived_scale[p], keyed[p]));
        derived_scale[i] = ps * locals[i].scale;
        keyed[i] = pk || animations.non_uniform_keys[i];
    }
    let mut found: Vec<usize> = order
        .iter()
        .copied()
        .filter(|&i| {
            (is_non_uniform(derived_scale[i]) || keyed[i])
                && children[i]
                    .iter()
                    .any(|&c| is_rotated(locals[c].rotation) || animations.rotated_keys[c])
        })
        .collect();
    found.sort_unstable();
    found
}

impl Plan {
    fn new(
        bytes: &[u8],
        base_dir: Option<&Path>,
        options: &ImportOptions,
    ) -> Result<Self, GltfErrorKind> {
        let document = load::parse(bytes)?;
        let root = &document.root;
        let n = root.nodes.len();
        let (parent, children) = hierarchy(root)?;
        let (scene, roots) = scene_roots(root, options, &parent)?;

        // Depth-first, parents first, children in glTF order. With single
        // parents, no cycles and parentless roots, each node is met once.
        let mut order = Vec::new();
        let mut in_scene = vec![false; n];
        let mut stack: Vec<usize> = roots.iter().rev().copied().collect();
        while let Some(i) = stack.pop() {
            in_scene[i] = true;
            order.push(i);
            stack.extend(children[i].iter().rev().copied());
        }

        let mut not_imported = Vec::new();
        let mut locals = vec![LocalTransform::IDENTITY; n];
        for &i in &order {
            let (local, non_trs) = node_transform(i, &root.nodes[i])?;
            locals[i] = local;
            if non_trs {
                not_imported.push(NotImported::NonTrsMatrix { node: i });
            }
        }

        let labels = target_names(root);
        let mut animations = Animations {
            root,
            buffers: Buffers::new(
                root,
                document.glb_bin,
                base_dir,
                options.allowed_root.as_deref(),
                Budget::new(options.max_decoded_bytes, bytes.len()),
            ),
            in_scene,
            target_names: labels.clone(),
            not_imported,
            non_uniform_keys: vec![false; n],
            rotated_keys: vec![false; n],
            components: 0,
        };
        let clips = root
            .animations
            .iter()
            .enumerate()
            .map(|(a, animation)| animations.clip(a, animation))
            .collect::<Result<Vec<_>, _>>()?;
        let non_uniform_scale_parents =
            non_uniform_scale_parents(&order, &parent, &children, &locals, &animations);
        let mut not_imported = animations.not_imported;
        not_imported.extend((0..root.skins.len()).map(|skin| NotImported::Skin { skin }));

        let batch = node_batch(&order, &parent, &locals, root)?;
        Ok(Self {
            scene,
            node_count: n,
            order,
            batch,
            labels,
            roots,
            clips,
            not_imported,
            non_uniform_scale_parents,
        })
    }

    fn apply(self, world: &mut World, library: &mut ClipLibrary) -> GltfImport {
        let mut nodes: Vec<Option<Entity>> = vec![None; self.node_count];
        for (&i, e) in self.order.iter().zip(self.batch.spawn(world)) {
            nodes[i] = Some(e);
        }
        let clips = self
            .clips
            .into_iter()
            .map(|(clip, target_nodes)| LoadedClip {
                name: clip.name().to_owned(),
                id: library.add(clip),
                mode: ApplyMode::Absolute,
                targets: target_nodes.iter().filter_map(|&i| nodes[i]).collect(),
                target_nodes,
            })
            .collect();
        GltfImport {
            scene: self.scene,
            roots: self.roots.iter().filter_map(|&r| nodes[r]).collect(),
            nodes,
            labels: self.labels,
            clips,
            not_imported: self.not_imported,
            non_uniform_scale_parents: self.non_uniform_scale_parents,
        }
    }
}
