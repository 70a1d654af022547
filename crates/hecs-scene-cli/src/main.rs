//! The `hecs-scene` command-line tool.
//!
//! With no arguments it runs the built-in demo: a small scene (an orrery
//! and a turret that tracks a moon) is built, moved by OGRE-style node
//! operations for some frames, and the world transforms and per-frame
//! timings are printed. It then times propagation on the standard
//! `humanoids` scene.

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::prelude::*;
use hecs_scene::scenes::{StandardScene, Workload};
use std::process::ExitCode;
use std::time::{Duration, Instant};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None | Some("demo") => match demo() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("hecs-scene: {e}");
                ExitCode::FAILURE
            }
        },
        Some("-h" | "--help" | "help") => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        Some(other) => {
            eprintln!("hecs-scene: unknown command `{other}`\n{USAGE}");
            ExitCode::from(2)
        }
    }
}

const USAGE: &str = "usage: hecs-scene [demo]\n\n  demo    build a small scene, move it with node operations, print world transforms and timings (default)";

/// The nodes of the demo scene.
struct Orrery {
    sun: Entity,
    earth_orbit: Entity,
    earth: Entity,
    moon: Entity,
    turret: Entity,
    barrel: Entity,
}

fn build_orrery(world: &mut World) -> Result<Orrery, Box<dyn std::error::Error>> {
    let sun = world.spawn_node(LocalTransform::from_scale(Vec3::splat(2.0)));
    let earth_orbit = world.spawn_child(sun, LocalTransform::IDENTITY)?;
    let earth = world.spawn_child(
        earth_orbit,
        LocalTransform::new(Vec3::new(5.0, 0.0, 0.0), Quat::IDENTITY, Vec3::splat(0.5)),
    )?;
    let moon = world.spawn_child(
        earth,
        LocalTransform::from_translation(Vec3::new(3.0, 0.0, 0.0)),
    )?;
    let turret = world.spawn_node(LocalTransform::from_translation(Vec3::new(0.0, 0.0, 20.0)));
    let barrel = world.spawn_child(
        turret,
        LocalTransform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
    )?;
    // The barrel keeps its up axis: OGRE's fixed yaw axis.
    world.node_mut(barrel)?.set_fixed_yaw_axis(Some(Vec3::Y))?;
    Ok(Orrery {
        sun,
        earth_orbit,
        earth,
        moon,
        turret,
        barrel,
    })
}

fn step_orrery(world: &mut World, o: &Orrery, dt: f32) -> Result<(), Box<dyn std::error::Error>> {
    world
        .node_mut(o.earth_orbit)?
        .yaw(0.8 * dt, TransformSpace::Local)?;
    world
        .node_mut(o.earth)?
        .yaw(3.0 * dt, TransformSpace::Local)?;
    world
        .node_mut(o.sun)?
        .roll(0.05 * dt, TransformSpace::World)?;
    // The turret drifts sideways in world space and its barrel tracks the moon.
    world
        .node_mut(o.turret)?
        .translate(Vec3::new(0.5 * dt, 0.0, 0.0), TransformSpace::World)?;
    let target = world.node(o.moon)?.world_position();
    world
        .node_mut(o.barrel)?
        .look_at(target, TransformSpace::World)?;
    Ok(())
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v.get(v.len() / 2).copied().unwrap_or_default()
}

fn demo() -> Result<(), Box<dyn std::error::Error>> {
    let mut world = World::new();
    let mut cache = TransformCache::new();
    let orrery = build_orrery(&mut world)?;
    let names = [
        ("sun", orrery.sun),
        ("earth", orrery.earth),
        ("moon", orrery.moon),
        ("turret", orrery.turret),
        ("barrel", orrery.barrel),
    ];
    let frames = 240;
    let dt = 1.0 / 60.0;
    let mut op_times = Vec::with_capacity(frames);
    let mut prop_times = Vec::with_capacity(frames);
    println!("hecs-scene demo: an orrery and a turret, {frames} frames at 60 Hz\n");
    println!(
        "{:>5}  {:<7} {:>28}  {:>36}",
        "frame", "node", "world position", "world rotation (x, y, z, w)"
    );
    for frame in 0..frames {
        let t0 = Instant::now();
        step_orrery(&mut world, &orrery, dt)?;
        let t1 = Instant::now();
        propagate_transforms(&mut world, &mut cache);
        prop_times.push(t1.elapsed());
        op_times.push(t1 - t0);
        if frame % 60 == 59 {
            for (name, e) in names {
                let w = world.get::<&WorldTransform>(e)?;
                let (p, q) = (w.translation, w.rotation);
                println!(
                    "{:>5}  {:<7} ({:>8.3}, {:>8.3}, {:>8.3})  ({:>7.4}, {:>7.4}, {:>7.4}, {:>7.4})",
                    frame + 1,
                    name,
                    p.x,
                    p.y,
                    p.z,
                    q.x,
                    q.y,
                    q.z,
                    q.w
                );
            }
        }
    }
    println!(
        "\nper frame (median of {frames}): node operations {:.2} µs, propagation {:.2} µs",
        median(op_times).as_secs_f64() * 1e6,
        median(prop_times).as_secs_f64() * 1e6
    );

    // The same pass on a standard scene.
    let scene = StandardScene::Humanoids;
    let mut plan = scene.plan();
    let mut world = World::new();
    let entities = plan.spawn(&mut world);
    let mut cache = TransformCache::new();
    let t = Instant::now();
    propagate_transforms(&mut world, &mut cache);
    let first = t.elapsed();
    println!(
        "\nstandard scene `{scene}`: {} nodes; first pass (builds the flat order) {:.2} ms",
        entities.len(),
        first.as_secs_f64() * 1e3
    );
    for workload in [Workload::Dynamic, Workload::Sparse, Workload::Static] {
        let mut times = Vec::new();
        for frame in 0..30 {
            workload.apply(&mut world, &entities, &mut plan, frame);
            let t = Instant::now();
            propagate_transforms(&mut world, &mut cache);
            times.push(t.elapsed());
        }
        let m = median(times);
        println!(
            "  {workload:<8} median pass {:>7.3} ms  ({:.2} ns per node, 1 thread)",
            m.as_secs_f64() * 1e3,
            m.as_secs_f64() * 1e9 / entities.len() as f64
        );
    }
    Ok(())
}
