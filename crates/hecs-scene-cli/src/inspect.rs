//! `hecs-scene inspect`: the hierarchy and the clips of a file.

use crate::Failure;
use crate::load::load;
use hecs_scene::animation::{Channel, Interpolation, RotationMode};
use hecs_scene::{Inherit, LocalTransform};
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

pub(crate) fn run(file: &Path) -> Result<(), Failure> {
    let loaded = load(file)?;
    let parents = loaded.parent_indices();
    let count = loaded.nodes.iter().flatten().count();
    println!(
        "{}: {count} nodes, {} animations",
        file.display(),
        loaded.animations.len()
    );
    // Children of each index, in file order.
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
    let mut stack: Vec<(usize, usize)> = roots.iter().rev().map(|&r| (r, 0)).collect();
    while let Some((i, depth)) = stack.pop() {
        let Some(e) = loaded.nodes[i] else { continue };
        let l = loaded
            .world
            .get::<&LocalTransform>(e)
            .map_or(LocalTransform::IDENTITY, |l| *l);
        let inherit = loaded.world.get::<&Inherit>(e).map_or(Inherit::ALL, |i| *i);
        let q = l.rotation;
        let mut flags = String::new();
        if !inherit.orientation {
            flags.push_str(" no-inherit-orientation");
        }
        if !inherit.scale {
            flags.push_str(" no-inherit-scale");
        }
        println!(
            "{:indent$}[{i}] {}  t={} r=({}, {}, {}, {}) s={}{flags}",
            "",
            loaded.name(i).unwrap_or_else(|| "(unnamed)".to_owned()),
            v3(l.translation),
            g(q.x),
            g(q.y),
            g(q.z),
            g(q.w),
            v3(l.scale),
            indent = 2 * depth
        );
        for &c in children[i].iter().rev() {
            stack.push((c, depth + 1));
        }
    }
    for (k, a) in loaded.animations.iter().enumerate() {
        let Some(clip) = loaded.library.get(a.id) else {
            continue;
        };
        println!(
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
            println!("  marker {} at {} s", m.name, g(m.time));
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
            println!("  {}: {}", t.target(), parts.join(", "));
        }
    }
    for note in &loaded.notes {
        println!("note: {note}");
    }
    Ok(())
}
