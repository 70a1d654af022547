//! Loads a glTF file, plays each of its clips in turn and writes a few
//! frames of each as pictures: SVG files with the bones (a line from each
//! node to its parent) seen from the side, the root nodes marked.
//!
//! `cargo run -p hecs-scene --example gltf_frames -- [FILE] [--out DIR] [--frames N]`
//! (`FILE`: `assets/gltf/Fox.glb` by default; `DIR`: `target/gltf_frames`;
//! `N`: frames per clip, 4 by default, spread over the clip).

use glam::Vec3;
use hecs::{Entity, World};
use hecs_scene::gltf::{ImportOptions, import_file};
use hecs_scene::prelude::*;
use hecs_scene::{animation::remove_player, parent_of};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

struct Args {
    file: PathBuf,
    out: PathBuf,
    frames: usize,
}

fn args() -> Result<Args, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut a = Args {
        file: root.join("assets/gltf/Fox.glb"),
        out: root.join("target/gltf_frames"),
        frames: 4,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--out" => a.out = it.next().ok_or("--out needs a folder")?.into(),
            "--frames" => {
                let v = it.next().ok_or("--frames needs a number")?;
                a.frames = v
                    .parse()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or(format!("--frames: `{v}` is not a positive number"))?;
            }
            flag if flag.starts_with("--") => {
                return Err(format!(
                    "unknown option `{flag}` (expected --out or --frames)"
                ));
            }
            file => a.file = file.into(),
        }
    }
    Ok(a)
}

/// A pose's bones as SVG lines seen from the side where the model is
/// widest (x or z to the right, y up), scaled so that `(lo, hi)`, the box
/// every picture shares, fits a 400 × 400 picture.
fn svg_of(pose: &[(Vec3, Option<Vec3>)], (lo, hi): (Vec3, Vec3), title: &str) -> String {
    let size = (hi - lo).max_element().max(1e-6);
    let along_z = hi.z - lo.z > hi.x - lo.x;
    let to_px = |p: Vec3| {
        let q = (p - lo) / size;
        let across = if along_z { q.z } else { q.x };
        (20.0 + 360.0 * across, 380.0 - 360.0 * q.y)
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="400" height="400" viewBox="0 0 400 400">"#
    );
    let _ = writeln!(out, r#"<rect width="400" height="400" fill="white"/>"#);
    let _ = writeln!(
        out,
        r#"<text x="10" y="16" font-family="sans-serif" font-size="13">{title}</text>"#
    );
    for &(at, parent) in pose {
        let (x, y) = to_px(at);
        match parent {
            Some(parent) => {
                let (px, py) = to_px(parent);
                let _ = writeln!(
                    out,
                    r#"<line x1="{px:.1}" y1="{py:.1}" x2="{x:.1}" y2="{y:.1}" stroke="black" stroke-width="2"/>"#
                );
            }
            None => {
                let _ = writeln!(out, r#"<circle cx="{x:.1}" cy="{y:.1}" r="4" fill="red"/>"#);
            }
        }
    }
    out.push_str("</svg>\n");
    out
}

/// The box around every node's position.
fn extent(world: &World, nodes: &[Entity]) -> (Vec3, Vec3) {
    nodes
        .iter()
        .filter_map(|&n| world.node(n).ok().map(|r| r.world_position()))
        .fold(
            (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
            |(lo, hi), p| (lo.min(p), hi.max(p)),
        )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = args()?;
    let mut world = World::new();
    let mut scene = Scene::new();
    let gltf = import_file(
        &args.file,
        &mut world,
        &mut scene.clips,
        &ImportOptions::default(),
    )?;
    let nodes: Vec<Entity> = gltf.nodes.iter().flatten().copied().collect();
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    // One scale for all pictures: the rest pose's extent, widened below.
    scene.update(&mut world, 0.0);
    let mut bounds = extent(&world, &nodes);
    let mut written = Vec::new();
    for clip in &gltf.clips {
        let player = world.spawn(());
        let state = clip.play(&mut world, &scene.clips, player)?;
        let length = scene.clips.get(clip.id).map_or(0.0, |c| c.length());
        let step = length / args.frames as f32;
        let mut pictures = Vec::new();
        for k in 0..args.frames {
            // The first frame at time 0, then one step of the clip each.
            scene.update(&mut world, if k == 0 { 0.0 } else { step });
            let e = extent(&world, &nodes);
            bounds = (bounds.0.min(e.0), bounds.1.max(e.1));
            let time = world
                .get::<&AnimationPlayer>(player)?
                .state(state)
                .map_or(0.0, |s| s.playback.time());
            pictures.push((k, time, nodes_at(&world, &nodes)));
        }
        for (k, time, poses) in pictures {
            // Drawn once every frame is known, at one scale for all.
            let title = format!("{} at {time:.2} s", clip.name);
            let picture = svg_of(&poses, bounds, &title);
            let path = args.out.join(format!("{}_{k}.svg", clip.name));
            std::fs::write(&path, picture)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            written.push(path);
        }
        remove_player(&mut world, player);
        let _ = world.despawn(player);
    }
    println!(
        "{}: {} clips, {} pictures in {}",
        args.file.display(),
        gltf.clips.len(),
        written.len(),
        args.out.display()
    );
    Ok(())
}

/// Each node's world position and its parent's, at this frame.
fn nodes_at(world: &World, nodes: &[Entity]) -> Vec<(Vec3, Option<Vec3>)> {
    nodes
        .iter()
        .filter_map(|&n| {
            let node = world.node(n).ok()?;
            let parent = parent_of(world, n)
                .and_then(|p| world.node(p).ok())
                .map(|p| p.world_position());
            Some((node.world_position(), parent))
        })
        .collect()
}
