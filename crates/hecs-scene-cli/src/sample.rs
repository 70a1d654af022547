//! `hecs-scene sample`: a file's pose at clip times, as JSON.

use crate::Failure;
use crate::load::load;
use crate::pose::{BoxJson, Playback, Pose};
use hecs_scene::{LocalTransform, SceneGraphExt, Visible, WorldTransform};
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
    /// The node's world box (its objects' and its children's), or null.
    world_bounds: Option<BoxJson>,
    /// Its attached objects, in attach order.
    objects: Vec<Object>,
}

#[derive(Serialize)]
struct Object {
    name: String,
    visible: bool,
    /// Null when the object has no box.
    world_bounds: Option<BoxJson>,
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
    let mut pose = Pose::new(&mut loaded, args.animation.as_deref(), &args.file)?;
    let object_index = loaded.object_indices();
    let mut samples = Vec::with_capacity(args.times.len());
    for &time in &args.times {
        // Each time from the state as loaded: the order of the times
        // never matters (trackers start from their file orientation).
        pose.at(
            &mut loaded,
            Playback {
                time,
                weight: args.weight,
                no_loop: args.no_loop,
            },
            &args.file,
        )?;
        let bounds = pose.bounds();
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
            let objects = loaded
                .world
                .node(e)
                .map(|n| n.objects())
                .unwrap_or_default()
                .into_iter()
                .map(|o| Object {
                    name: object_index
                        .get(&o)
                        .map_or_else(|| format!("{o:?}"), |&j| loaded.object_label(j)),
                    visible: loaded.world.get::<&Visible>(o).map_or(true, |v| v.0),
                    world_bounds: bounds.object_bounds(o).map(BoxJson::from),
                })
                .collect();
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
                world_bounds: bounds.node_bounds(e).map(BoxJson::from),
                objects,
            });
        }
        samples.push(Sample { time, nodes });
    }
    crate::write_json(&Output { samples }, &args.file)
}
