//! A small game loop around hecs-scene: a fixed 60 Hz simulation step with
//! an accumulator under a variable render rate, user systems that move
//! nodes through plain hecs queries, turrets that fire projectiles as
//! children through a `hecs::CommandBuffer` when their animation crosses a
//! `fire` marker, projectiles despawned when their time is up, and the
//! render list of a camera printed every few rendered frames.
//!
//! `cargo run -p hecs-scene --example game_loop -- --frames 600`
//! (`--frames`: rendered frames, 300 by default).

use glam::Vec3;
use hecs::{CommandBuffer, Entity, EntityBuilder, World};
use hecs_scene::animation::AnimationEvent;
use hecs_scene::prelude::*;
use hecs_scene::{DepthRange, RenderItem, validate};

mod common;

/// Simulation step.
const STEP: f32 = 1.0 / 60.0;

/// A turret: turns every step, fires on its clip's `fire` marker.
struct Turret {
    turn_rate: f32,
}

/// A projectile: flies along its local −Z, despawned (with its box) when
/// `left` runs out.
struct Projectile {
    left: f32,
}

/// Rotating turret bases on a ring, each with a barrel that recoils (its
/// clip, with a `fire` marker at the recoil's start).
fn build(world: &mut World, scene: &mut Scene) -> Result<Vec<Entity>, Box<dyn std::error::Error>> {
    let recoil = Clip::builder("recoil", 1.0)
        .translation(
            "barrel",
            Interpolation::Linear,
            [
                (0.0, Vec3::new(0.0, 0.5, 0.0)),
                (0.1, Vec3::new(0.0, 0.5, 0.3)),
                (1.0, Vec3::new(0.0, 0.5, 0.0)),
            ],
        )
        .marker("fire", 0.0)
        .build()?;
    let recoil = scene.clips.add(recoil);
    let mut turrets = Vec::new();
    for i in 0..8 {
        let angle = i as f32 * std::f32::consts::TAU / 8.0;
        let at = Vec3::new(angle.cos(), 0.0, angle.sin()) * 10.0;
        let base = world.spawn_node(LocalTransform::from_translation(at));
        world.insert_one(
            base,
            Turret {
                turn_rate: 0.5 + 0.1 * i as f32,
            },
        )?;
        let barrel = world.spawn_child(base, LocalTransform::from_translation(Vec3::Y * 0.5))?;
        world.insert_one(barrel, Name::from("barrel"))?;
        let aabb = Aabb::from_center(Vec3::ZERO, Vec3::new(0.2, 0.2, 0.8))?;
        let model = world.spawn((LocalBounds(aabb),));
        world.attach_object(barrel, model)?;
        // The player sits on the base and drives its barrel, at its own
        // phase, so the turrets fire in turn.
        let state = bind_clip(
            world,
            base,
            &scene.clips,
            recoil,
            &Binding::Names { root: base },
            ApplyMode::Absolute,
        )?;
        if let Some(s) = world.get::<&mut AnimationPlayer>(base)?.state_mut(state) {
            s.playback.set_time(i as f32 / 8.0);
        }
        turrets.push(base);
    }
    Ok(turrets)
}

/// User system: turn every turret about Y, a plain query write.
fn turn_turrets(world: &mut World, dt: f32) {
    for (local, turret) in world.query_mut::<(&mut LocalTransform, &Turret)>() {
        local.rotation =
            (glam::Quat::from_rotation_y(turret.turn_rate * dt) * local.rotation).normalize();
    }
}

/// User system: fly the projectiles, and queue the despawn of those whose
/// time is up.
fn fly_projectiles(world: &mut World, dt: f32, cmd: &mut CommandBuffer) {
    let shots = world.query_mut::<(Entity, &mut LocalTransform, &mut Projectile, &Objects)>();
    for (e, local, p, objects) in shots {
        local.translation.z -= 20.0 * dt;
        p.left -= dt;
        if p.left <= 0.0 {
            cmd.despawn(e);
            for &o in objects.as_slice() {
                cmd.despawn(o);
            }
        }
    }
}

/// Game logic on the animation events: a `fire` marker spawns a projectile
/// under the barrel of the player's turret (a `ChildOf` request, which the
/// next update links).
fn fire_on_markers(world: &World, events: &[AnimationEvent], cmd: &mut CommandBuffer) -> usize {
    let mut fired = 0;
    for event in events {
        let AnimationEvent::Marker { player, hit, .. } = event else {
            continue;
        };
        if hit.name != "fire" {
            continue;
        }
        let barrel = world
            .get::<&Children>(*player)
            .ok()
            .and_then(|c| c.first().copied());
        if let Some(barrel) = barrel {
            // A handle reserved now (the world is only borrowed), so that
            // the shot's box can name it in its own request.
            let shot = world.reserve_entity();
            let mut components = EntityBuilder::new();
            components
                .add_bundle(node_bundle(LocalTransform::from_translation(
                    Vec3::Z * -1.0,
                )))
                .add(Projectile { left: 1.5 })
                .add(ChildOf(barrel));
            cmd.insert(shot, components.build());
            if let Ok(aabb) = Aabb::from_center(Vec3::ZERO, Vec3::splat(0.1)) {
                cmd.spawn((LocalBounds(aabb), ChildOf(shot)));
            }
            fired += 1;
        }
    }
    fired
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let frames = common::frames_from_args(300)?;
    let mut world = World::new();
    let mut scene = Scene::new();
    let turrets = build(&mut world, &mut scene)?;
    let view =
        glam::camera::rh::view::look_at_mat4(Vec3::new(0.0, 25.0, 25.0), Vec3::ZERO, Vec3::Y);
    let proj =
        glam::camera::rh::proj::directx::perspective(60f32.to_radians(), 16.0 / 9.0, 0.1, 200.0);
    let camera = Frustum::new(proj * view, DepthRange::ZeroToOne)?;
    let mut render_list: Vec<RenderItem> = Vec::new();
    let (mut accumulator, mut steps, mut fired) = (0.0f32, 0usize, 0usize);
    for frame in 0..frames {
        // A render rate that wanders between 45 and 144 frames a second.
        let render_dt = [1.0 / 45.0, 1.0 / 144.0, 1.0 / 60.0, 1.0 / 90.0][frame % 4];
        accumulator += render_dt;
        while accumulator >= STEP {
            let mut cmd = CommandBuffer::new();
            turn_turrets(&mut world, STEP);
            fly_projectiles(&mut world, STEP, &mut cmd);
            cmd.run_on(&mut world);
            scene.update(&mut world, STEP);
            let mut cmd = CommandBuffer::new();
            fired += fire_on_markers(&world, scene.events(), &mut cmd);
            cmd.run_on(&mut world);
            accumulator -= STEP;
            steps += 1;
        }
        // Render: what the camera sees, with its world matrices.
        scene.render_list(&camera, u32::MAX, &mut render_list)?;
        if frame % 60 == 0 {
            let projectiles = world.query::<&Projectile>().iter().count();
            println!(
                "frame {frame:4}: {steps:4} steps, {fired:3} shots fired, {projectiles:2} in flight, {} objects in view",
                render_list.len()
            );
        }
    }
    let projectiles = world.query::<&Projectile>().iter().count();
    println!(
        "{frames} frames, {steps} steps of {STEP:.4} s, {} turrets, {fired} shots fired, {projectiles} in flight",
        turrets.len()
    );
    let problems = validate(&world);
    if !problems.is_empty() {
        return Err(format!("the hierarchy is inconsistent: {problems:?}").into());
    }
    Ok(())
}
