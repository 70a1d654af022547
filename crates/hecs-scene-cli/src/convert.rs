//! `hecs-scene convert IN OUT.json`: any file the CLI loads, written as a
//! scene file.

use crate::Failure;
use crate::load::{Loaded, load};
use hecs_scene::Name;
use hecs_scene::file::save_scene;
use std::path::Path;

/// Loads `input` (scene file or glTF) and writes it to `output` as a scene
/// file: the same nodes in the same order (glTF node indices are kept when
/// every node is in the imported scene), the same clips and modes. glTF
/// nodes are named by their unique labels (`#<index>` when unnamed or
/// named like another node), the names their tracks use.
pub(crate) fn run(input: &Path, output: &Path) -> Result<(), Failure> {
    let is_json = output
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if !is_json {
        return Err(Failure::usage(format!(
            "{}: the output is a scene file and must end in .json",
            output.display()
        )));
    }
    let mut loaded = load(input)?;
    if let Some(labels) = &loaded.labels {
        for (e, label) in loaded.nodes.iter().zip(labels) {
            if let Some(e) = *e {
                let _ = loaded.world.insert_one(e, Name(label.clone()));
            }
        }
    }
    let left_out: Vec<usize> = (0..loaded.nodes.len())
        .filter(|&i| loaded.nodes[i].is_none())
        .collect();
    if !left_out.is_empty() {
        eprintln!(
            "hecs-scene: {}: nodes {left_out:?} are not in the imported scene and are not written; the nodes after them move up in the index order",
            input.display()
        );
    }
    rename_repeated_clips(&mut loaded, input);
    let nodes: Vec<_> = loaded.nodes.iter().flatten().copied().collect();
    let clips: Vec<_> = loaded.animations.iter().map(|a| (a.id, a.mode)).collect();
    let file = save_scene(&loaded.world, &nodes, &loaded.library, &clips)
        .map_err(|e| Failure::input(format!("{}: {e}", input.display())))?;
    // Atomically: a failed write leaves the old file as it was.
    file.write_file(output)
        .map_err(|e| Failure::input(e.to_string()))?;
    outln!(
        "{}: {} nodes, {} animations",
        output.display(),
        file.nodes.len(),
        file.animations.len()
    );
    Ok(())
}

/// Gives a clip whose name an earlier clip has (glTF allows that, a scene
/// file does not) the name `NAME (animation I)` (with `(2)`, `(3)`, … added
/// while that is taken too), and says so on stderr.
fn rename_repeated_clips(loaded: &mut Loaded, input: &Path) {
    let mut taken: std::collections::HashSet<String> =
        loaded.animations.iter().map(|a| a.name.clone()).collect();
    let mut seen = std::collections::HashSet::new();
    for i in 0..loaded.animations.len() {
        let a = &mut loaded.animations[i];
        if seen.insert(a.name.clone()) {
            continue;
        }
        let base = format!("{} (animation {i})", a.name);
        let name = (1..)
            .map(|k| match k {
                1 => base.clone(),
                k => format!("{base} ({k})"),
            })
            .find(|n| !taken.contains(n))
            .unwrap_or(base);
        let Some(clip) = loaded.library.remove(a.id) else {
            continue;
        };
        eprintln!(
            "hecs-scene: {}: animation {i} is also named `{}`: written as `{name}`",
            input.display(),
            a.name
        );
        a.id = loaded.library.add(clip.renamed(name.clone()));
        taken.insert(name.clone());
        seen.insert(name.clone());
        a.name = name;
    }
}
