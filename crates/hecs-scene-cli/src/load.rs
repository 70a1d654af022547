//! Loading a scene file or a glTF file into a fresh `World`.

use crate::Failure;
use hecs::{Entity, World};
use hecs_scene::animation::{ClipLibrary, LoadedClip};
use hecs_scene::{Name, Parent};
use std::collections::HashMap;
use std::path::Path;

/// What a file loaded into.
pub(crate) struct Loaded {
    pub(crate) world: World,
    pub(crate) library: ClipLibrary,
    /// The node entity of each file index (`None`: not in the scene).
    pub(crate) nodes: Vec<Option<Entity>>,
    pub(crate) animations: Vec<LoadedClip>,
    /// What the importer did not import (glTF).
    pub(crate) notes: Vec<String>,
    /// glTF: the unique name each node's tracks go by, per node index.
    pub(crate) labels: Option<Vec<String>>,
    /// The attached objects in file order (node by node, each node's in
    /// list order); glTF files have none.
    pub(crate) objects: Vec<Entity>,
}

impl Loaded {
    /// The name of node `index`, if it has one.
    pub(crate) fn name(&self, index: usize) -> Option<String> {
        let e = self.nodes.get(index).copied().flatten()?;
        self.world.get::<&Name>(e).ok().map(|n| n.0.clone())
    }

    /// How node `index` is reported where a name is needed: its glTF label
    /// (its name where unique, else `#<index>`), its name, or `#<index>`.
    pub(crate) fn node_label(&self, index: usize) -> String {
        if let Some(label) = self.labels.as_ref().and_then(|l| l.get(index)) {
            return label.clone();
        }
        self.name(index).unwrap_or_else(|| format!("#{index}"))
    }

    /// How object `index` (of [`objects`](Self::objects)) is reported: its
    /// name, or `#<index>`.
    pub(crate) fn object_label(&self, index: usize) -> String {
        self.objects
            .get(index)
            .and_then(|&e| self.world.get::<&Name>(e).ok().map(|n| n.0.clone()))
            .unwrap_or_else(|| format!("#{index}"))
    }

    /// Node entity → file index.
    pub(crate) fn node_indices(&self) -> HashMap<Entity, usize> {
        self.nodes
            .iter()
            .enumerate()
            .filter_map(|(i, e)| e.map(|e| (e, i)))
            .collect()
    }

    /// Object entity → index in [`objects`](Self::objects).
    pub(crate) fn object_indices(&self) -> HashMap<Entity, usize> {
        self.objects
            .iter()
            .enumerate()
            .map(|(i, &e)| (e, i))
            .collect()
    }

    /// The file index of every node's parent.
    pub(crate) fn parent_indices(&self) -> Vec<Option<usize>> {
        let index_of = self.node_indices();
        self.nodes
            .iter()
            .map(|e| {
                let e = (*e)?;
                let p = self.world.get::<&Parent>(e).ok()?.get();
                index_of.get(&p).copied()
            })
            .collect()
    }

    /// The animation named `key`, or with index `key`.
    pub(crate) fn find_animation(&self, key: &str, file: &Path) -> Result<usize, Failure> {
        match LoadedClip::find(&self.animations, key) {
            Some(i) => Ok(i),
            None => Err(Failure::input(format!(
                "{}: no animation `{key}` (the file has {}: {})",
                file.display(),
                self.animations.len(),
                self.animations
                    .iter()
                    .enumerate()
                    .map(|(i, a)| format!("{i} `{}`", a.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        }
    }

    /// The node named `key`, or with index `key`.
    pub(crate) fn find_node(&self, key: &str, file: &Path) -> Result<usize, Failure> {
        if let Some(i) = (0..self.nodes.len()).find(|&i| self.name(i).as_deref() == Some(key)) {
            return Ok(i);
        }
        match key.parse::<usize>() {
            Ok(i) if i < self.nodes.len() && self.nodes[i].is_some() => Ok(i),
            _ => Err(Failure::input(format!(
                "{}: no node `{key}`",
                file.display()
            ))),
        }
    }
}

/// The folder `--allow-root` approves for glTF external buffers.
static ALLOWED_ROOT: std::sync::OnceLock<Option<std::path::PathBuf>> = std::sync::OnceLock::new();

/// Sets the folder glTF external buffers may be read from (`None`: each
/// file's own folder); once, before any command runs.
pub(crate) fn allow_root(root: Option<std::path::PathBuf>) {
    let _ = ALLOWED_ROOT.set(root);
}

/// Loads `path` by its extension: `.json` scene file, `.gltf` or `.glb`.
pub(crate) fn load(path: &Path) -> Result<Loaded, Failure> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    match ext.as_deref() {
        Some("json") => {
            let scene = hecs_scene::file::load_scene_file(path, &mut world, &mut library)
                .map_err(|e| Failure::input(e.to_string()))?;
            Ok(Loaded {
                nodes: scene.nodes.iter().map(|&e| Some(e)).collect(),
                world,
                library,
                animations: scene.animations,
                notes: Vec::new(),
                labels: None,
                objects: scene.objects,
            })
        }
        Some("gltf" | "glb") => {
            let scene = hecs_scene::gltf::import_file(
                path,
                &mut world,
                &mut library,
                &hecs_scene::gltf::ImportOptions {
                    allowed_root: ALLOWED_ROOT.get().cloned().flatten(),
                    ..hecs_scene::gltf::ImportOptions::default()
                },
            )
            .map_err(|e| Failure::input(e.to_string()))?;
            let mut notes: Vec<String> = scene.not_imported.iter().map(|n| n.to_string()).collect();
            if !scene.non_uniform_scale_parents.is_empty() {
                notes.push(format!(
                    "nodes {:?} have a non-uniform scale and rotated children: their world transforms follow hecs-scene's rule (no shear), not a matrix product",
                    scene.non_uniform_scale_parents
                ));
            }
            Ok(Loaded {
                nodes: scene.nodes,
                world,
                library,
                animations: scene.clips,
                notes,
                labels: Some(scene.labels),
                objects: Vec::new(),
            })
        }
        _ => Err(Failure::input(format!(
            "{}: unknown file type (expected .json, .gltf or .glb)",
            path.display()
        ))),
    }
}
