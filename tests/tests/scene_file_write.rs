//! Writing a scene file is atomic (docs/RELIABILITY.md, "No data lost"):
//! the file holds the old text or all of the new, a failed write changes
//! nothing and leaves no temporary file behind.

use hecs::World;
use hecs_scene::animation::ClipLibrary;
use hecs_scene::file::{Problem, load_scene, load_scene_file, save_scene, write_atomically};
use std::path::PathBuf;

/// A fresh folder for one test.
fn folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hecs-scene-write-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A two-node scene, saved.
fn saved() -> hecs_scene::file::SceneFile {
    let json =
        r#"{"nodes": [{"name": "a"}, {"name": "b", "parent": "a", "translation": [1, 2, 3]}]}"#;
    let (mut world, mut library) = (World::new(), ClipLibrary::new());
    let loaded = load_scene(json, "two.json", &mut world, &mut library).unwrap();
    save_scene(&world, &loaded.nodes, &library, &[]).unwrap()
}

#[test]
fn a_written_file_loads_back_and_replaces_the_old_one_whole() {
    let dir = folder("replace");
    let path = dir.join("scene.json");
    std::fs::write(&path, "old text").unwrap();
    let file = saved();
    file.write_file(&path).unwrap();
    let (mut world, mut library) = (World::new(), ClipLibrary::new());
    let back = load_scene_file(&path, &mut world, &mut library).unwrap();
    assert_eq!(back.names, ["a", "b"]);
    // Nothing else is left in the folder.
    assert_eq!(entries(&dir), ["scene.json"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_write_changes_nothing_and_leaves_no_temporary_file() {
    let dir = folder("fail");
    // The target is a folder with a file in it: the rename fails after the
    // data was written to the temporary file.
    let target = dir.join("scene.json");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep"), "kept").unwrap();
    let err = saved().write_file(&target).unwrap_err();
    assert!(matches!(err.problem(), Problem::Write { .. }), "{err}");
    assert!(err.to_string().contains("scene.json"), "{err}");
    assert!(err.to_string().contains("left as it was"), "{err}");
    assert_eq!(entries(&dir), ["scene.json"]);
    assert_eq!(
        std::fs::read_to_string(target.join("keep")).unwrap(),
        "kept"
    );
    // A folder that does not exist: the temporary file cannot be made.
    let err = write_atomically(&dir.join("no/such/folder.json"), b"x").unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::NotFound);
    assert_eq!(entries(&dir), ["scene.json"]);
    let _ = std::fs::remove_dir_all(&dir);
}
