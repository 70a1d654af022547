use hecs::{Entity, World};
use hecs_scene_animation::{BindError, ClipLibrary, LoadedClip, StateId};
use std::fmt;

/// What to import from a glTF document.
///
/// # Examples
///
/// ```
/// use hecs_scene_gltf::{GltfErrorKind, ImportOptions, import_slice};
///
/// let gltf = br#"{ "asset": { "version": "2.0" }, "nodes": [{ "name": "a" }, { "name": "b" }],
///   "scenes": [{ "nodes": [0] }, { "nodes": [1] }] }"#;
/// let (mut world, mut library) = (hecs::World::new(), Default::default());
/// let second = ImportOptions { scene: Some(1), ..ImportOptions::default() };
/// let import = import_slice(gltf, None, "two.gltf", &mut world, &mut library, &second)?;
/// assert_eq!((import.scene, import.node(0).is_some(), import.node(1).is_some()), (Some(1), false, true));
/// let tight = ImportOptions { scene: Some(7), ..ImportOptions::default() };
/// let err = import_slice(gltf, None, "two.gltf", &mut world, &mut library, &tight).unwrap_err();
/// assert!(!matches!(err.kind, GltfErrorKind::Io(_)), "{err}");
/// # Ok::<(), hecs_scene_gltf::GltfError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ImportOptions {
    /// The scene to import (an index into the document's `scenes`). `None`:
    /// the document's default `scene`, else scene 0, else (a document
    /// without scenes) every root node.
    pub scene: Option<usize>,
    /// The most bytes the importer may decode accessor data into (every
    /// key time and value, as `f32`), so that a small file that declares
    /// millions of elements is refused instead of allocated. `None`: the
    /// default, [`DEFAULT_DECODED_BYTES_PER_INPUT_BYTE`](crate::DEFAULT_DECODED_BYTES_PER_INPUT_BYTE)
    /// times the bytes read (the file and its external buffers), and at
    /// least [`MIN_DEFAULT_DECODED_BYTES`](crate::MIN_DEFAULT_DECODED_BYTES).
    /// Past it the import fails with [`GltfErrorKind::OverBudget`](crate::GltfErrorKind::OverBudget)
    /// naming the accessor.
    pub max_decoded_bytes: Option<u64>,
    /// The folder external buffers may be read from, it and below, once
    /// `..` and symbolic links are resolved. `None`: the glTF file's own
    /// folder (the `base_dir` of the import), so that a file a user was
    /// sent cannot read other files (`../secret.bin`, a link pointing
    /// out); a URI that leaves it fails with
    /// [`GltfErrorKind::OutsideRoot`](crate::GltfErrorKind::OutsideRoot).
    /// Set a wider folder to approve buffers shared between files.
    pub allowed_root: Option<std::path::PathBuf>,
}

/// What an import made: the spawned nodes by glTF node index, the root
/// nodes, one clip per glTF animation, and everything the importer met but
/// did not import.
///
/// # Examples
///
/// ```
/// use hecs_scene_gltf::{ImportOptions, import_slice};
///
/// let gltf = br#"{ "asset": { "version": "2.0" }, "nodes": [{ "name": "root", "children": [1] }, { "name": "tip" }],
///   "scenes": [{ "nodes": [0] }] }"#;
/// let (mut world, mut library) = (hecs::World::new(), Default::default());
/// let import = import_slice(gltf, None, "tree.gltf", &mut world, &mut library, &ImportOptions::default())?;
/// assert_eq!(import.roots, [import.node(0).unwrap()]);
/// assert_eq!(import.labels, ["root", "tip"]);
/// assert!(import.clips.is_empty() && import.not_imported.is_empty());
/// # Ok::<(), hecs_scene_gltf::GltfError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct GltfImport {
    /// The scene imported (`None`: the document has no scenes and every
    /// root node was imported).
    pub scene: Option<usize>,
    /// The node spawned for each glTF node, indexed by glTF node index;
    /// `None` for nodes that are not in the imported scene.
    pub nodes: Vec<Option<Entity>>,
    /// The scene's root nodes, in the scene's order.
    pub roots: Vec<Entity>,
    /// Per glTF node (imported or not), the name its tracks go by: its
    /// glTF name where that is unique in the document (and not of the form
    /// `#<digits>`), else `#<node index>`. Unique, so a scene file can use
    /// them as node names.
    pub labels: Vec<String>,
    /// One clip per glTF animation, indexed by glTF animation index, in
    /// [`ApplyMode::Absolute`](hecs_scene_animation::ApplyMode::Absolute);
    /// [`LoadedClip::target_nodes`] are glTF node indices.
    pub clips: Vec<LoadedClip>,
    /// What the importer met and did not import, in the order found.
    pub not_imported: Vec<NotImported>,
    /// glTF indices (ascending) of the imported nodes whose scale may be
    /// non-uniform — in the rest pose (including what they inherit) or in a
    /// scale key of theirs or an ancestor's — and that have a child that is
    /// rotated in the rest pose or by a rotation key. Under such nodes the
    /// derived transform (docs/SEMANTICS.md §2: no shear) differs from the matrix
    /// product that glTF viewers compute.
    pub non_uniform_scale_parents: Vec<usize>,
}

impl GltfImport {
    /// The node spawned for glTF node `index`, if it was imported.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_gltf::{ImportOptions, import_slice};
    ///
    /// let gltf = br#"{ "asset": { "version": "2.0" }, "nodes": [{ "name": "in" }, { "name": "out" }],
    ///   "scenes": [{ "nodes": [0] }] }"#;
    /// let (mut world, mut library) = (hecs::World::new(), Default::default());
    /// let import = import_slice(gltf, None, "a.gltf", &mut world, &mut library, &ImportOptions::default())?;
    /// assert!(import.node(0).is_some());
    /// assert_eq!(import.node(1), None); // not in the imported scene
    /// assert_eq!(import.node(99), None);
    /// # Ok::<(), hecs_scene_gltf::GltfError>(())
    /// ```
    #[must_use]
    pub fn node(&self, index: usize) -> Option<Entity> {
        self.nodes.get(index).copied().flatten()
    }

    /// The index (into [`clips`](Self::clips)) of the first clip named
    /// `name`.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_gltf::{ImportOptions, import_file};
    ///
    /// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/gltf/Fox.glb");
    /// let (mut world, mut library) = (hecs::World::new(), Default::default());
    /// let fox = import_file(&path, &mut world, &mut library, &ImportOptions::default())?;
    /// let run = fox.clip_index("Run").expect("the fox runs");
    /// assert_eq!(fox.clips[run].name, "Run");
    /// assert_eq!(fox.clip_index("Fly"), None);
    /// # Ok::<(), hecs_scene_gltf::GltfError>(())
    /// ```
    #[must_use]
    pub fn clip_index(&self, name: &str) -> Option<usize> {
        self.clips.iter().position(|c| c.name == name)
    }

    /// Binds clip `clip_index` to the imported nodes on the player entity
    /// `player`, in [`ApplyMode::Absolute`](hecs_scene_animation::ApplyMode::Absolute) (glTF's model: sampled values
    /// replace the local TRS, blended from the rest pose below weight 1).
    /// The state starts enabled and looping, at time 0.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_gltf::{import_file, ImportOptions};
    /// use hecs_scene_animation::{advance_players, sample_animations, ClipLibrary, SampleScratch};
    ///
    /// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/gltf/Fox.glb");
    /// let mut world = hecs::World::new();
    /// let mut library = ClipLibrary::new();
    /// let fox = import_file(&path, &mut world, &mut library, &ImportOptions::default())?;
    ///
    /// let player = world.spawn(());
    /// let walk = fox.clip_index("Walk").unwrap();
    /// fox.play(&mut world, &library, player, walk)?;
    /// advance_players(&mut world, &library, 0.25, &mut Vec::new());
    /// sample_animations(&mut world, &library, &mut SampleScratch::new());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    ///
    /// The [`BindError`]s of [`bind_clip`](hecs_scene_animation::bind_clip): in particular
    /// [`BindError::AlreadyAnimated`] when another player drives one of the
    /// nodes, [`BindError::NotANode`] when a node was despawned,
    /// [`BindError::UnknownClip`] when the clip was removed from the
    /// library; [`BindError::NoSuchClipIndex`] for a `clip_index` past
    /// [`clips`](Self::clips).
    pub fn play(
        &self,
        world: &mut World,
        library: &ClipLibrary,
        player: Entity,
        clip_index: usize,
    ) -> Result<StateId, BindError> {
        LoadedClip::at(&self.clips, clip_index)?.play(world, library, player)
    }
}

/// Something in the document the importer did not import. Nothing is
/// dropped without one of these.
///
/// # Examples
///
/// ```
/// use hecs_scene_gltf::{ImportOptions, NotImported, import_file};
///
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/gltf/Fox.glb");
/// let (mut world, mut library) = (hecs::World::new(), Default::default());
/// let fox = import_file(&path, &mut world, &mut library, &ImportOptions::default())?;
/// // The fox's skin is listed, not silently dropped; its joints are nodes.
/// assert!(fox.not_imported.contains(&NotImported::Skin { skin: 0 }));
/// # Ok::<(), hecs_scene_gltf::GltfError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum NotImported {
    /// A morph-target `weights` channel (nodes have no morph weights here).
    MorphWeights {
        /// The animation.
        animation: usize,
        /// The channel.
        channel: usize,
        /// The target node.
        node: usize,
    },
    /// A channel whose target node is not in the imported scene.
    ChannelOutsideScene {
        /// The animation.
        animation: usize,
        /// The channel.
        channel: usize,
        /// The target node.
        node: usize,
    },
    /// A skin (joints and inverse bind matrices; the joints themselves are
    /// imported as nodes).
    Skin {
        /// The skin.
        skin: usize,
    },
    /// A node `matrix` that is not translation · rotation · scale (shear
    /// or projection); the node has its nearest TRS decomposition.
    NonTrsMatrix {
        /// The node.
        node: usize,
    },
}

impl fmt::Display for NotImported {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::MorphWeights {
                animation,
                channel,
                node,
            } => write!(
                f,
                "animation {animation}, channel {channel}: morph-target weights of node {node}"
            ),
            Self::ChannelOutsideScene {
                animation,
                channel,
                node,
            } => write!(
                f,
                "animation {animation}, channel {channel}: node {node} is not in the imported scene"
            ),
            Self::Skin { skin } => write!(f, "skin {skin} (skinning is not imported)"),
            Self::NonTrsMatrix { node } => write!(
                f,
                "node {node}: its matrix has shear or projection; imported as its nearest translation, rotation and scale"
            ),
        }
    }
}
