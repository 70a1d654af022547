//! AFL++ target: the glTF importer.
fn main() {
    afl::fuzz!(|bytes: &[u8]| hecs_scene_fuzz::run(hecs_scene_fuzz::Loader::Gltf, bytes));
}
