//! The one body of both fuzz targets: load the bytes as a scene file or a
//! glTF file; on success play every clip for a few frames. Every input must
//! end in `Ok` or an error, never a panic (which AFL reports as a crash).

use hecs_scene::Scene;
use hecs_scene::file::load_scene;
use hecs_scene::gltf::{ImportOptions, import_slice};

/// Which loader a target feeds.
#[derive(Clone, Copy, Debug)]
pub enum Loader {
    /// `load_scene` on the bytes as UTF-8 text.
    SceneFile,
    /// `import_slice` (`.gltf` JSON or `.glb`), no external buffers.
    Gltf,
}

/// Loads `bytes` with `loader` and, when it loads, plays every clip.
pub fn run(loader: Loader, bytes: &[u8]) {
    let mut world = hecs::World::new();
    let mut scene = Scene::new();
    let loaded = match loader {
        Loader::SceneFile => {
            let Ok(text) = std::str::from_utf8(bytes) else {
                return;
            };
            load_scene(text, "fuzz.json", &mut world, &mut scene.clips).map(|loaded| {
                for i in 0..loaded.animations.len() {
                    let player = world.spawn(());
                    let _ = loaded.play(&mut world, &scene.clips, player, i);
                }
            })
            .is_ok()
        }
        Loader::Gltf => {
            let options = ImportOptions::default();
            import_slice(bytes, None, "fuzz.glb", &mut world, &mut scene.clips, &options)
                .map(|imported| {
                    for i in 0..imported.clips.len() {
                        let player = world.spawn(());
                        let _ = imported.play(&mut world, &scene.clips, player, i);
                    }
                })
                .is_ok()
        }
    };
    if loaded {
        for dt in [0.0, 0.4, 1e6] {
            scene.update(&mut world, dt);
        }
    }
}
