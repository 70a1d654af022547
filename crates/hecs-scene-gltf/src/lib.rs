//! glTF 2.0 import for hecs-scene: node hierarchies with their rest poses,
//! and node animations as clips.
//!
//! # Data model
//!
//! [`import_file`] (or [`import_slice`] for bytes) spawns the nodes of one
//! glTF scene as hecs-scene nodes — [`LocalTransform`] and initial state
//! from the glTF TRS (a `matrix` is decomposed), [`Name`] from the glTF
//! name, children in glTF order — and adds one [`Clip`] per glTF animation
//! to a [`ClipLibrary`]: one track per animated node, `STEP`/`LINEAR`/
//! `CUBICSPLINE` as [`Interpolation::Step`]/[`Linear`]/[`Cubic`], rotations
//! by slerp (docs/SEMANTICS.md §6). The returned [`GltfImport`] maps glTF node
//! indices to entities, lists each clip with the node of each of its tracks
//! (so [`GltfImport::play`] binds it in [`ApplyMode::Absolute`], glTF's
//! model), and reports what was not imported ([`NotImported`]: skins,
//! morph-weight channels, channels outside the scene, matrices with shear)
//! and the nodes where the no-shear rule of docs/SEMANTICS.md §2 differs from a
//! matrix-product viewer ([`GltfImport::non_uniform_scale_parents`]).
//!
//! Malformed files give a [`GltfError`] naming the file and the problem;
//! no file makes the importer panic, and a failed import changes nothing.
//!
//! [`LocalTransform`]: hecs_scene_graph::LocalTransform
//! [`Name`]: hecs_scene_graph::Name
//! [`Clip`]: hecs_scene_animation::Clip
//! [`ClipLibrary`]: hecs_scene_animation::ClipLibrary
//! [`Interpolation::Step`]: hecs_scene_animation::Interpolation::Step
//! [`Linear`]: hecs_scene_animation::Interpolation::Linear
//! [`Cubic`]: hecs_scene_animation::Interpolation::Cubic
//! [`ApplyMode::Absolute`]: hecs_scene_animation::ApplyMode::Absolute
//!
//! # Examples
//!
//! ```
//! use glam::Vec3;
//! use hecs_scene_animation::{advance_players, sample_animations, ClipLibrary, SampleScratch};
//! use hecs_scene_gltf::{import_slice, ImportOptions};
//! use hecs_scene_graph::{propagate_transforms, LocalTransform, TransformCache, WorldTransform};
//!
//! // Two nodes, `head` under `hips`; `nod` moves `hips` from 0 to +Y in 1 s.
//! let gltf = br#"{
//!   "asset": {"version": "2.0"},
//!   "scenes": [{"nodes": [0]}],
//!   "nodes": [
//!     {"name": "hips", "children": [1]},
//!     {"name": "head", "translation": [0, 2, 0]}
//!   ],
//!   "animations": [{
//!     "name": "nod",
//!     "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
//!     "samplers": [{"input": 0, "output": 1, "interpolation": "LINEAR"}]
//!   }],
//!   "accessors": [
//!     {"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR"},
//!     {"bufferView": 0, "byteOffset": 8, "componentType": 5126, "count": 2, "type": "VEC3"}
//!   ],
//!   "bufferViews": [{"buffer": 0, "byteLength": 32}],
//!   "buffers": [{"byteLength": 32,
//!     "uri": "data:application/octet-stream;base64,AAAAAAAAgD8AAAAAAAAAAAAAAAAAAAAAAACAPwAAAAA="}]
//! }"#;
//!
//! let mut world = hecs::World::new();
//! let mut library = ClipLibrary::new();
//! let scene = import_slice(gltf, None, "inline.gltf", &mut world, &mut library, &ImportOptions::default())?;
//! assert_eq!(scene.clips[0].name, "nod");
//! assert!(scene.not_imported.is_empty());
//!
//! let player = world.spawn(());
//! scene.play(&mut world, &library, player, 0)?;
//! advance_players(&mut world, &library, 0.5, &mut Vec::new());
//! sample_animations(&mut world, &library, &mut SampleScratch::new());
//! propagate_transforms(&mut world, &mut TransformCache::new());
//!
//! let hips = scene.node(0).unwrap();
//! let head = scene.node(1).unwrap();
//! assert_eq!(world.get::<&LocalTransform>(hips)?.translation, Vec3::new(0.0, 0.5, 0.0));
//! assert_eq!(world.get::<&WorldTransform>(head)?.translation, Vec3::new(0.0, 2.5, 0.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod accessor;
mod error;
mod import;
mod load;
mod outcome;

pub use error::{GltfError, GltfErrorKind};
pub use import::{
    DEFAULT_DECODED_BYTES_PER_INPUT_BYTE, MAX_KEY_COMPONENTS, MIN_DEFAULT_DECODED_BYTES,
    import_file, import_slice,
};
pub use outcome::{GltfImport, ImportOptions, NotImported};
