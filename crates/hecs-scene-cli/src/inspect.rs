//! `hecs-scene inspect`: the hierarchy and the clips of a file.

use crate::Failure;
use crate::load::{Loaded, load};
use crate::pose::{Playback, Pose};
use hecs::Entity;
use hecs_scene::animation::{Channel, Interpolation, RotationMode};
use hecs_scene::{
    Aabb, AutoTrack, Inherit, LocalBounds, LocalTransform, QueryMask, SceneGraphExt, Visible,
};
use std::collections::HashMap;
use std::path::Path;

fn interp(i: Interpolation) -> &'static str {
    match i {
        Interpolation::Step => "step",
        Interpolation::Linear => "linear",
        Interpolation::Spline => "spline",
        Interpolation::Cubic => "cubic",
    }
}

fn channel<T: Copy>(name: &str, c: Option<&Channel<T>>, extra: &str) -> Option<String> {
    c.map(|c| {
        format!(
            "{name} {}{extra} ({} keys)",
            interp(c.interpolation()),
            c.len()
        )
    })
}

fn v3(v: glam::Vec3) -> String {
    format!("({}, {}, {})", g(v.x), g(v.y), g(v.z))
}

fn g(x: f32) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}

fn aabb(b: Option<Aabb>) -> String {
    b.map_or_else(
        || "none".to_owned(),
        |b| format!("{}..{}", v3(b.min()), v3(b.max())),
    )
}

/// The children of each file index (in file order) and the roots.
fn tree(loaded: &Loaded) -> (Vec<Vec<usize>>, Vec<usize>) {
    let parents = loaded.parent_indices();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); loaded.nodes.len()];
    let mut roots = Vec::new();
    for (i, p) in parents.iter().enumerate() {
        if loaded.nodes[i].is_none() {
            continue;
        }
        match p {
            Some(p) => children[*p].push(i),
            None => roots.push(i),
        }
    }
    (children, roots)
}

/// A node's attached objects, in attach order.
fn objects_of(loaded: &Loaded, node: Entity) -> Vec<Entity> {
    loaded
        .world
        .node(node)
        .map(|n| n.objects())
        .unwrap_or_default()
}

/// Name, visible flag, query mask and local box of an object.
fn object_info(
    loaded: &Loaded,
    index_of: &HashMap<Entity, usize>,
    o: Entity,
) -> (String, bool, u32, Option<Aabb>) {
    let w = &loaded.world;
    (
        index_of
            .get(&o)
            .map_or_else(|| format!("{o:?}"), |&j| loaded.object_label(j)),
        w.get::<&Visible>(o).map_or(true, |v| v.0),
        w.get::<&QueryMask>(o).map_or(u32::MAX, |m| m.0),
        w.get::<&LocalBounds>(o).ok().map(|b| b.0),
    )
}

/// Levels of the listing that are indented (two spaces each); deeper nodes
/// are indented as deep as this and say their depth, so that a chain of
/// 100,000 nodes prints lines of a bounded length.
const MAX_INDENTED_DEPTH: usize = 40;

/// The indentation of a node at `depth`, and the depth label of a node
/// deeper than [`MAX_INDENTED_DEPTH`] (empty otherwise).
fn indentation(depth: usize) -> (usize, String) {
    let label = if depth > MAX_INDENTED_DEPTH {
        format!("(depth {depth}) ")
    } else {
        String::new()
    };
    (2 * depth.min(MAX_INDENTED_DEPTH), label)
}

pub(crate) fn run(file: &Path, dot: bool) -> Result<(), Failure> {
    let mut loaded = load(file)?;
    if dot {
        return print_dot(&loaded, file);
    }
    let count = loaded.nodes.iter().flatten().count();
    outln!(
        "{}: {count} nodes, {} animations",
        file.display(),
        loaded.animations.len()
    );
    // The local transforms as loaded (auto-tracking below turns trackers).
    let locals: Vec<LocalTransform> = loaded
        .nodes
        .iter()
        .map(|e| {
            e.and_then(|e| loaded.world.get::<&LocalTransform>(e).ok().map(|l| *l))
                .unwrap_or(LocalTransform::IDENTITY)
        })
        .collect();
    // World boxes at the rest pose, after propagation and auto-tracking.
    let mut pose = Pose::new(&mut loaded, None, file)?;
    pose.at(&mut loaded, Playback::at(0.0), file)?;
    let bounds = pose.bounds();
    let node_index = loaded.node_indices();
    let object_index = loaded.object_indices();
    let trackers = loaded
        .nodes
        .iter()
        .flatten()
        .filter(|&&e| loaded.world.get::<&AutoTrack>(e).is_ok())
        .count();
    let has_objects = !loaded.objects.is_empty();
    if has_objects || trackers > 0 {
        outln!(
            "{} objects, {trackers} auto-tracking nodes; world boxes at the rest pose, after auto-tracking",
            loaded.objects.len()
        );
    }
    let (children, roots) = tree(&loaded);
    let mut stack: Vec<(usize, usize)> = roots.iter().rev().map(|&r| (r, 0)).collect();
    while let Some((i, depth)) = stack.pop() {
        let Some(e) = loaded.nodes[i] else { continue };
        let l = locals[i];
        let inherit = loaded.world.get::<&Inherit>(e).map_or(Inherit::ALL, |i| *i);
        let q = l.rotation;
        let mut flags = String::new();
        if !inherit.orientation {
            flags.push_str(" no-inherit-orientation");
        }
        if !inherit.scale {
            flags.push_str(" no-inherit-scale");
        }
        let (indent, deep) = indentation(depth);
        outln!(
            "{:indent$}{deep}[{i}] {}  t={} r=({}, {}, {}, {}) s={}{flags}",
            "",
            loaded.name(i).unwrap_or_else(|| "(unnamed)".to_owned()),
            v3(l.translation),
            g(q.x),
            g(q.y),
            g(q.z),
            g(q.w),
            v3(l.scale),
        );
        let pad = indent + deep.len() + 4;
        for o in objects_of(&loaded, e) {
            let (name, visible, mask, local) = object_info(&loaded, &object_index, o);
            outln!(
                "{:pad$}object {name}  visible={visible} mask={mask:#010x} box={}",
                "",
                aabb(local)
            );
        }
        if has_objects {
            outln!("{:pad$}world box={}", "", aabb(bounds.node_bounds(e)));
        }
        if let Ok(t) = loaded.world.get::<&AutoTrack>(e) {
            let target = node_index
                .get(&t.target())
                .map_or_else(|| format!("{:?}", t.target()), |&j| loaded.node_label(j));
            outln!(
                "{:pad$}tracks {target}  direction={} offset={}",
                "",
                v3(t.local_direction()),
                v3(t.offset())
            );
        }
        for &c in children[i].iter().rev() {
            stack.push((c, depth + 1));
        }
    }
    for (k, a) in loaded.animations.iter().enumerate() {
        let Some(clip) = loaded.library.get(a.id) else {
            continue;
        };
        outln!(
            "animation [{k}] {}: length {} s, {} tracks, {} mode",
            a.name,
            g(clip.length()),
            clip.tracks().len(),
            match a.mode {
                hecs_scene::animation::ApplyMode::Relative => "relative",
                hecs_scene::animation::ApplyMode::Absolute => "absolute",
            }
        );
        for m in clip.markers() {
            outln!("  marker {} at {} s", m.name, g(m.time));
        }
        for t in clip.tracks() {
            let mode = match t.rotation_mode() {
                RotationMode::Nlerp => "/nlerp",
                RotationMode::Slerp => "/slerp",
            };
            let parts: Vec<String> = [
                channel("translation", t.translation(), ""),
                channel("rotation", t.rotation(), mode),
                channel("scale", t.scale(), ""),
            ]
            .into_iter()
            .flatten()
            .collect();
            outln!("  {}: {}", t.target(), parts.join(", "));
        }
    }
    for note in &loaded.notes {
        outln!("note: {note}");
    }
    Ok(())
}

/// A Graphviz string literal.
fn quoted(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// The hierarchy as a Graphviz digraph: nodes `n<index>` (ellipses,
/// labelled by name), their objects `o<index>` (boxes; hidden ones grey),
/// parent → child and node → object edges, and a dashed edge from each
/// auto-tracking node to its target.
fn print_dot(loaded: &Loaded, file: &Path) -> Result<(), Failure> {
    let node_index = loaded.node_indices();
    let object_index = loaded.object_indices();
    let (children, roots) = tree(loaded);
    let file_name = file.file_name().and_then(|f| f.to_str()).unwrap_or("scene");
    outln!("digraph {} {{", quoted(file_name));
    outln!("  rankdir=TB;");
    outln!("  node [shape=ellipse];");
    // Depth first, in the order of the text listing.
    let mut order = Vec::new();
    let mut stack: Vec<usize> = roots.iter().rev().copied().collect();
    while let Some(i) = stack.pop() {
        order.push(i);
        stack.extend(children[i].iter().rev());
    }
    let mut tracking = Vec::new();
    for &i in &order {
        let Some(e) = loaded.nodes[i] else { continue };
        outln!("  n{i} [label={}];", quoted(&loaded.node_label(i)));
        for o in objects_of(loaded, e) {
            let (name, visible, mask, _) = object_info(loaded, &object_index, o);
            let id = object_index
                .get(&o)
                .map_or_else(|| format!("{}", o.id()), |j| j.to_string());
            let style = if visible {
                String::new()
            } else {
                ", color=gray55, fontcolor=gray55".to_owned()
            };
            let mut notes = Vec::new();
            if !visible {
                notes.push("hidden".to_owned());
            }
            if mask != u32::MAX {
                notes.push(format!("mask {mask:#x}"));
            }
            let label = if notes.is_empty() {
                name
            } else {
                format!("{name} ({})", notes.join(", "))
            };
            outln!("  o{id} [label={}, shape=box{style}];", quoted(&label));
            outln!("  n{i} -> o{id} [arrowhead=none];");
        }
        for &c in &children[i] {
            outln!("  n{i} -> n{c};");
        }
        if let Ok(t) = loaded.world.get::<&AutoTrack>(e)
            && let Some(&target) = node_index.get(&t.target())
        {
            tracking.push((i, target));
        }
    }
    for (i, target) in tracking {
        outln!(
            "  n{i} -> n{target} [style=dashed, color=blue, constraint=false, label=\"tracks\"];"
        );
    }
    for note in &loaded.notes {
        outln!("  // note: {}", note.replace('\n', " "));
    }
    outln!("}}");
    Ok(())
}
