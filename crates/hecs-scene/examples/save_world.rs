//! Saving a game's world with hecs's own row serializer and restoring it
//! (the `serde` feature): a turret rig plays a clip, the game keeps a
//! component of its own beside hecs-scene's, the world and the clip
//! library are written as JSON, read back into a new `World` and a new
//! `Scene`, and both play on with the same world transforms, bit for bit.
//!
//! `cargo run -p hecs-scene --features serde --example save_world -- --frames 120`
//! (`--frames`: frames played before and after the save, 60 by default).

use glam::{Quat, Vec3};
use hecs::serialize::row::{self, DeserializeContext, SerializeContext};
use hecs::{EntityBuilder, EntityRef, World};
use hecs_scene::animation::{ApplyMode, Binding, ClipLibrary, Interpolation, RotationMode};
use hecs_scene::persist::{self, SceneComponent};
use hecs_scene::prelude::*;
use serde::de::MapAccess;
use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize};

mod common;

/// A component of the game's own, saved beside hecs-scene's.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct Health(u32);

/// The ids the save file uses: hecs-scene's, then the game's.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Id {
    Scene(SceneComponent),
    Game(GameComponent),
}

#[derive(Serialize, Deserialize)]
enum GameComponent {
    Health,
}

/// The game's context: hecs-scene's components through `persist`, its own
/// by hand.
struct Save;

impl SerializeContext for Save {
    fn serialize_entity<S: SerializeMap>(
        &mut self,
        entity: EntityRef<'_>,
        mut map: S,
    ) -> Result<S::Ok, S::Error> {
        persist::serialize_row(&entity, &mut map)?;
        row::try_serialize::<Health, _, _>(&entity, &GameComponent::Health, &mut map)?;
        map.end()
    }
}

impl DeserializeContext for Save {
    fn deserialize_entity<'de, M: MapAccess<'de>>(
        &mut self,
        mut map: M,
        entity: &mut EntityBuilder,
    ) -> Result<(), M::Error> {
        while let Some(id) = map.next_key::<Id>()? {
            match id {
                Id::Scene(id) => persist::deserialize_row_value(id, &mut map, entity)?,
                Id::Game(GameComponent::Health) => {
                    entity.add(map.next_value::<Health>()?);
                }
            }
        }
        Ok(())
    }
}

/// A turret (base, head, barrel) whose head turns and whose barrel
/// recoils, played by one player.
fn build(world: &mut World, clips: &mut ClipLibrary) -> Result<(), Box<dyn std::error::Error>> {
    let base = world.spawn_node(LocalTransform::IDENTITY);
    world.insert_one(base, Health(100))?;
    let head = world.spawn_child(base, LocalTransform::from_translation(Vec3::Y))?;
    let barrel = world.spawn_child(head, LocalTransform::from_translation(Vec3::NEG_Z))?;
    let turn = (0..=4).map(|k| (k as f32 * 0.5, Quat::from_rotation_y(k as f32 * 1.5)));
    let recoil = [
        (0.0, Vec3::NEG_Z),
        (0.2, Vec3::new(0.0, 0.0, -0.6)),
        (2.0, Vec3::NEG_Z),
    ];
    let clip = Clip::builder("patrol", 2.0)
        .rotation("head", Interpolation::Spline, RotationMode::Slerp, turn)
        .translation("barrel", Interpolation::Linear, recoil)
        .build()?;
    let clip = clips.add(clip);
    let player = world.spawn(());
    let targets = Binding::Entities(vec![head, barrel]);
    bind_clip(world, player, clips, clip, &targets, ApplyMode::Absolute)?;
    Ok(())
}

fn world_bits(world: &World) -> Vec<(u64, [u32; 7])> {
    let mut bits: Vec<(u64, [u32; 7])> = world
        .query::<(hecs::Entity, &WorldTransform)>()
        .iter()
        .map(|(e, w)| {
            let [x, y, z] = w.translation.to_array().map(f32::to_bits);
            let [a, b, c, d] = w.rotation.to_array().map(f32::to_bits);
            (e.to_bits().get(), [x, y, z, a, b, c, d])
        })
        .collect();
    bits.sort_unstable();
    bits
}

fn nodes(world: &World) -> usize {
    world.query::<&LocalTransform>().iter().count()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let frames = common::frames_from_args(60)?;
    let mut world = World::new();
    let mut scene = Scene::new();
    build(&mut world, &mut scene.clips)?;
    for _ in 0..frames {
        scene.update(&mut world, 1.0 / 60.0);
    }

    // Save: the world with hecs's row format, the clips with serde.
    let mut saved = Vec::new();
    row::serialize(
        &world,
        &mut Save,
        &mut serde_json::Serializer::new(&mut saved),
    )?;
    let clips = serde_json::to_vec(&scene.clips)?;
    println!(
        "saved {} nodes in {} bytes, {} clip in {} bytes",
        nodes(&world),
        saved.len(),
        scene.clips.len(),
        clips.len()
    );

    // Restore into a new world and a new scene.
    let mut restored =
        row::deserialize(&mut Save, &mut serde_json::Deserializer::from_slice(&saved))?;
    let mut again = Scene::new();
    again.clips = serde_json::from_slice(&clips)?;
    again.update(&mut restored, 0.0);
    scene.update(&mut world, 0.0);
    let health = restored.query::<&Health>().iter().map(|h| h.0).sum::<u32>();
    println!("restored {} nodes; health {health}", nodes(&restored));

    for frame in 0..frames {
        scene.update(&mut world, 1.0 / 60.0);
        again.update(&mut restored, 1.0 / 60.0);
        if world_bits(&world) != world_bits(&restored) {
            return Err(format!("frame {frame}: the restored world differs").into());
        }
    }
    println!("{frames} more frames: the restored world matches bit for bit");
    Ok(())
}
