//! External buffers are read from the glTF file's own folder and below,
//! and nowhere else unless the caller approves a wider folder
//! (`ImportOptions::allowed_root`): `..`, its percent-encoded form and a
//! symbolic link pointing out are refused with the buffer and the path,
//! and nothing is spawned.

mod support;

use hecs_scene_gltf::{GltfErrorKind, ImportOptions};
use std::path::{Path, PathBuf};
use support::*;

/// A fresh folder `outer/` holding `secret.bin` (the 32 bytes of the test
/// buffer) and `assets/` with a copy of them at `assets/sub/data.bin`.
struct Folders {
    outer: PathBuf,
}

impl Folders {
    fn new(name: &str) -> Self {
        let outer = std::env::temp_dir().join(format!(
            "hecs-scene-confinement-{name}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&outer);
        std::fs::create_dir_all(outer.join("assets/sub")).unwrap();
        let bin = std::fs::read(data("external data.bin")).unwrap();
        std::fs::write(outer.join("secret.bin"), &bin).unwrap();
        std::fs::write(outer.join("assets/sub/data.bin"), &bin).unwrap();
        Self { outer }
    }

    /// `assets/scene.gltf`: the test document with its buffer at `uri`.
    fn gltf(&self, uri: &str) -> PathBuf {
        let text = std::fs::read_to_string(data("external.gltf")).unwrap();
        let text = text.replace("external%20data.bin", uri);
        let path = self.outer.join("assets/scene.gltf");
        std::fs::write(&path, text).unwrap();
        path
    }
}

impl Drop for Folders {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.outer);
    }
}

#[track_caller]
fn refused_outside(path: &Path, options: &ImportOptions) -> String {
    let err = match import_path_with(path, options) {
        Ok(_) => panic!("{} imported a buffer from outside", path.display()),
        Err(e) => e,
    };
    let GltfErrorKind::OutsideRoot { buffer, path, root } = &err.kind else {
        panic!("not OutsideRoot: {err}");
    };
    assert_eq!(*buffer, 0);
    assert!(path.ends_with("secret.bin"), "{path}");
    assert!(root.ends_with("assets"), "{root}");
    err.to_string()
}

#[test]
fn a_buffer_in_the_files_folder_or_below_is_read() {
    let f = Folders::new("inside");
    let imp = import_path(&f.gltf("sub/data.bin")).unwrap();
    assert_eq!(imp.scene.clips.len(), 1);
    // `..` that stays inside is fine too.
    let imp = import_path(&f.gltf("sub/../sub/data.bin")).unwrap();
    assert_eq!(imp.scene.clips.len(), 1);
}

#[test]
fn dot_dot_out_of_the_folder_is_refused_naming_buffer_and_path() {
    let f = Folders::new("dotdot");
    let text = refused_outside(&f.gltf("../secret.bin"), &ImportOptions::default());
    assert!(
        text.contains("buffer 0") && text.contains("secret.bin"),
        "{text}"
    );
    assert!(text.contains("allowed_root"), "{text}");
    // Percent-encoded, and mixed with a folder that exists.
    refused_outside(&f.gltf("%2e%2e/secret.bin"), &ImportOptions::default());
    refused_outside(
        &f.gltf("sub/%2E%2E/../secret.bin"),
        &ImportOptions::default(),
    );
}

#[cfg(unix)]
#[test]
fn a_symbolic_link_pointing_out_is_refused() {
    let f = Folders::new("link");
    std::os::unix::fs::symlink(f.outer.join("secret.bin"), f.outer.join("assets/link.bin"))
        .unwrap();
    refused_outside(&f.gltf("link.bin"), &ImportOptions::default());
    // A link to a folder outside, then a file in it.
    std::os::unix::fs::symlink(&f.outer, f.outer.join("assets/up")).unwrap();
    refused_outside(&f.gltf("up/secret.bin"), &ImportOptions::default());
}

#[test]
fn a_wider_approved_root_lets_the_buffer_be_read() {
    let f = Folders::new("approved");
    let options = ImportOptions {
        allowed_root: Some(f.outer.clone()),
        ..ImportOptions::default()
    };
    let imp = import_path_with(&f.gltf("../secret.bin"), &options).unwrap();
    assert_eq!(imp.scene.clips.len(), 1);
    // Still not beyond it.
    let options = ImportOptions {
        allowed_root: Some(f.outer.join("assets/sub")),
        ..ImportOptions::default()
    };
    let Err(err) = import_path_with(&f.gltf("../secret.bin"), &options) else {
        panic!("read past the approved root");
    };
    assert!(
        matches!(err.kind, GltfErrorKind::OutsideRoot { .. }),
        "{err}"
    );
}

#[test]
fn a_scheme_other_than_data_is_refused() {
    let f = Folders::new("scheme");
    for uri in ["file:///etc/passwd", "http://example.com/x.bin"] {
        let Err(err) = import_path(&f.gltf(uri)) else {
            panic!("{uri} imported");
        };
        assert!(
            matches!(err.kind, GltfErrorKind::BadUri { buffer: 0, .. }),
            "{uri}: {err}"
        );
    }
}
