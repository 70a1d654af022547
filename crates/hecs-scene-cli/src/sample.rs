//! `hecs-scene sample`: a file's pose at clip times, as JSON.

use crate::Failure;
use crate::load::load;
use hecs_scene::animation::AnimationPlayer;
use hecs_scene::animation::{LoopMode, SampleScratch, sample_animations};
use hecs_scene::{LocalTransform, TransformCache, WorldTransform, propagate_transforms};
use serde::Serialize;
use std::path::PathBuf;

pub(crate) struct SampleArgs {
    pub(crate) file: PathBuf,
    pub(crate) animation: Option<String>,
    pub(crate) times: Vec<f32>,
    pub(crate) weight: f32,
    pub(crate) no_loop: bool,
}

#[derive(Serialize)]
struct Output {
    samples: Vec<Sample>,
}

#[derive(Serialize)]
struct Sample {
    time: f32,
    nodes: Vec<Node>,
}

#[derive(Serialize)]
struct Node {
    index: usize,
    name: Option<String>,
    local: Trs,
    world: World,
}

#[derive(Serialize)]
struct Trs {
    translation: [f32; 3],
    rotation: [f32; 4],
    scale: [f32; 3],
}

#[derive(Serialize)]
struct World {
    translation: [f32; 3],
    rotation: [f32; 4],
    scale: [f32; 3],
    matrix: [f32; 16],
}

pub(crate) fn run(args: &SampleArgs) -> Result<(), Failure> {
    if !args.weight.is_finite() {
        return Err(Failure::usage(format!(
            "--weight {}: not a finite number",
            args.weight
        )));
    }
    if let Some(t) = args.times.iter().find(|t| !t.is_finite()) {
        return Err(Failure::usage(format!(
            "--times: {t} is not a finite number"
        )));
    }
    let mut loaded = load(&args.file)?;
    let mut binding = None;
    if let Some(key) = &args.animation {
        let a = &loaded.animations[loaded.find_animation(key, &args.file)?];
        let player = loaded.world.spawn(());
        let state = a
            .play(&mut loaded.world, &loaded.library, player)
            .map_err(|e| Failure::input(format!("{}: {e}", args.file.display())))?;
        binding = Some((player, state));
    }
    let mut cache = TransformCache::new();
    let mut scratch = SampleScratch::new();
    let mut samples = Vec::with_capacity(args.times.len());
    for &time in &args.times {
        if let Some((player, state)) = binding {
            if let Ok(mut p) = loaded.world.get::<&mut AnimationPlayer>(player)
                && let Some(s) = p.state_mut(state)
            {
                s.playback.loop_mode = if args.no_loop {
                    LoopMode::Once
                } else {
                    LoopMode::Loop
                };
                s.playback.weight = args.weight;
                s.playback.set_time(time);
            }
            let report = sample_animations(&mut loaded.world, &loaded.library, &mut scratch);
            if let Some(event) = report.events.first() {
                return Err(Failure::input(format!(
                    "{}: {event:?}",
                    args.file.display()
                )));
            }
        }
        propagate_transforms(&mut loaded.world, &mut cache);
        let mut nodes = Vec::new();
        for (index, e) in loaded.nodes.iter().enumerate() {
            let Some(e) = *e else { continue };
            let local = loaded
                .world
                .get::<&LocalTransform>(e)
                .map_or(LocalTransform::IDENTITY, |l| *l);
            let world = loaded
                .world
                .get::<&WorldTransform>(e)
                .map_or(WorldTransform::IDENTITY, |w| *w);
            nodes.push(Node {
                index,
                name: loaded.name(index),
                local: Trs {
                    translation: local.translation.to_array(),
                    rotation: local.rotation.to_array(),
                    scale: local.scale.to_array(),
                },
                world: World {
                    translation: world.translation.to_array(),
                    rotation: world.rotation.to_array(),
                    scale: world.scale.to_array(),
                    matrix: world.to_mat4().to_cols_array(),
                },
            });
        }
        samples.push(Sample { time, nodes });
    }
    let json = serde_json::to_string_pretty(&Output { samples })
        .map_err(|e| Failure::input(format!("{}: {e}", args.file.display())))?;
    println!("{json}");
    Ok(())
}
