//! AFL++ target: the scene-file loader.
fn main() {
    afl::fuzz!(|bytes: &[u8]| hecs_scene_fuzz::run(hecs_scene_fuzz::Loader::SceneFile, bytes));
}
