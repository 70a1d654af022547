//! `hecs-scene bench`: the standard scenes and workloads, timed per frame.

use crate::{Failure, Timing};
use hecs::World;
use hecs_scene::Scene;
use hecs_scene::scenes::{
    StandardScene, Workload, crowd_frustum, random_plan, setup_animated, setup_crowd,
};
use std::time::{Duration, Instant};

/// The bytes of the library's components in `world`'s columns (a
/// `Children` list past 4 children and a `Name` keep more on the heap,
/// which this leaves out; so are `hecs`'s own per-entity records).
fn component_bytes(world: &World) -> usize {
    use hecs_scene::animation::AnimatedBy;
    use hecs_scene::{
        AttachedTo, Children, Inherit, InitialTransform, LocalBounds, LocalTransform, Name,
        Objects, Parent, QueryMask, Visible, WorldTransform,
    };
    fn column<T: hecs::Component>(a: &hecs::Archetype) -> usize {
        if a.has::<T>() {
            std::mem::size_of::<T>() * a.len() as usize
        } else {
            0
        }
    }
    world
        .archetypes()
        .map(|a| {
            column::<LocalTransform>(a)
                + column::<WorldTransform>(a)
                + column::<Parent>(a)
                + column::<Children>(a)
                + column::<Inherit>(a)
                + column::<InitialTransform>(a)
                + column::<Name>(a)
                + column::<Objects>(a)
                + column::<AttachedTo>(a)
                + column::<LocalBounds>(a)
                + column::<Visible>(a)
                + column::<QueryMask>(a)
                + column::<AnimatedBy>(a)
        })
        .sum()
}

pub(crate) struct BenchArgs {
    pub(crate) scene: String,
    pub(crate) workload: String,
    pub(crate) threads: usize,
    pub(crate) frames: usize,
    pub(crate) nodes: Option<u32>,
    pub(crate) json: bool,
}

/// The sizes `--nodes` accepts.
const NODES: std::ops::RangeInclusive<u32> = 1_000..=16_000_000;

/// What a bench run measures each frame.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Measure {
    /// The propagation pass after the workload's edit (`reparent`: the
    /// edits too).
    Propagate(Workload),
    /// A whole `Scene::update` of the animated crowd.
    Animated,
    /// The bounds pass of the crowd after the edit and a propagation.
    Bounds(Workload),
    /// The render-list query of the crowd camera.
    Cull,
}

const WORKLOADS: &str =
    "dynamic, sparse, static, reparent, animated, bounds, bounds-sparse, bounds-static or cull";

fn measure(scene: StandardScene, workload: &str) -> Result<Measure, Failure> {
    let m = match workload {
        "animated" => Measure::Animated,
        "bounds" => Measure::Bounds(Workload::Dynamic),
        "bounds-sparse" => Measure::Bounds(Workload::Sparse),
        "bounds-static" => Measure::Bounds(Workload::Static),
        "cull" => Measure::Cull,
        w => Measure::Propagate(w.parse().map_err(|_| {
            Failure::usage(format!(
                "--workload: unknown name `{w}` (expected one of: {WORKLOADS})"
            ))
        })?),
    };
    let humanoids_only = !matches!(m, Measure::Propagate(_));
    if humanoids_only && scene != StandardScene::Humanoids {
        return Err(Failure::usage(format!(
            "--workload {workload} runs on --scene humanoids only"
        )));
    }
    Ok(m)
}

pub(crate) fn run(args: &BenchArgs) -> Result<(), Failure> {
    let scene: StandardScene = args
        .scene
        .parse()
        .map_err(|e| Failure::usage(format!("--scene: {e}")))?;
    let measure = measure(scene, &args.workload)?;
    if !(1..=crate::MAX_FRAMES).contains(&args.frames) {
        return Err(Failure::usage(format!(
            "--frames must be 1 to {}",
            crate::MAX_FRAMES
        )));
    }
    let mut plan = match (args.nodes, scene) {
        (None, _) => scene.plan(),
        (Some(n), StandardScene::Random) if NODES.contains(&n) => random_plan(n),
        (Some(n), StandardScene::Random) => {
            return Err(Failure::usage(format!(
                "--nodes {n}: must be {} to {}",
                NODES.start(),
                NODES.end()
            )));
        }
        (Some(_), _) => {
            return Err(Failure::usage(format!(
                "--nodes: only the random scene has a size to choose, not {scene}"
            )));
        }
    };
    let mut world = World::new();
    let entities = plan.spawn(&mut world);
    let mut state = Scene::new();
    match measure {
        Measure::Animated => {
            setup_animated(&mut world, &mut state.clips, &entities)
                .map_err(|e| Failure::input(format!("bench scene: {e}")))?;
        }
        Measure::Bounds(_) | Measure::Cull => {
            setup_crowd(&mut world, &entities, &mut plan);
        }
        Measure::Propagate(_) => {}
    }
    state.update(&mut world, 0.0);
    let frustum = crowd_frustum();
    let mut render_list = Vec::new();
    let n = entities.len();
    let warm_up = 5.min(args.frames);
    let mut frame_times: Vec<Duration> = Vec::with_capacity(args.frames);
    // The bounds workloads also time the propagation pass of the same
    // frames, so that one run gives their ratio.
    let bounds = matches!(measure, Measure::Bounds(_));
    let mut timing = Timing::new(if bounds {
        &["bounds", "propagate"]
    } else {
        &["frame"]
    });
    let mut propagate_times: Vec<Duration> = Vec::with_capacity(args.frames);
    for frame in 0..warm_up + args.frames {
        let mut propagated = Duration::ZERO;
        let elapsed = match measure {
            Measure::Animated => {
                let t = Instant::now();
                state.update(&mut world, 1.0 / 60.0);
                t.elapsed()
            }
            Measure::Propagate(Workload::Reparent) => {
                let t = Instant::now();
                Workload::Reparent.apply(&mut world, &entities, &mut plan, frame + 1);
                state.propagate(&mut world);
                t.elapsed()
            }
            Measure::Propagate(w) => {
                w.apply(&mut world, &entities, &mut plan, frame + 1);
                let t = Instant::now();
                state.propagate(&mut world);
                t.elapsed()
            }
            Measure::Bounds(w) => {
                w.apply(&mut world, &entities, &mut plan, frame + 1);
                let t = Instant::now();
                state.propagate(&mut world);
                propagated = t.elapsed();
                let t = Instant::now();
                state.update_bounds(&world);
                t.elapsed()
            }
            Measure::Cull => {
                let t = Instant::now();
                state
                    .render_list(&frustum, u32::MAX, &mut render_list)
                    .map_err(|e| Failure::input(format!("render list: {e}")))?;
                t.elapsed()
            }
        };
        if frame >= warm_up {
            frame_times.push(elapsed);
            propagate_times.push(propagated);
            timing.push(&[elapsed, propagated]);
        }
    }
    let median = Timing::percentile(&mut frame_times, 0.5);
    let ns_per_node = median.as_secs_f64() * 1e9 / n as f64;
    let propagate_median = Timing::percentile(&mut propagate_times, 0.5);
    let per_node = |bytes: usize| bytes as f64 / n as f64;
    let memory = (
        per_node(component_bytes(&world)),
        per_node(state.propagate_cache().heap_bytes()),
        per_node(state.bounds().heap_bytes()),
    );
    if args.json {
        let propagate = if bounds {
            format!(
                ", \"propagate_ns_per_node\": {:.3}",
                propagate_median.as_secs_f64() * 1e9 / n as f64
            )
        } else {
            String::new()
        };
        outln!(
            "{{\"scene\": \"{scene}\", \"workload\": \"{}\", \"nodes\": {n}, \"threads\": {}, \"frames\": {}, \"ns_per_node\": {ns_per_node:.3}{propagate}, \"bytes_per_node\": {{\"components\": {:.1}, \"propagation_cache\": {:.1}, \"bounds_cache\": {:.1}}}}}",
            args.workload,
            args.threads,
            args.frames,
            memory.0,
            memory.1,
            memory.2
        );
    } else {
        let build = if cfg!(debug_assertions) {
            "debug build: times are not representative"
        } else {
            "release build"
        };
        outln!(
            "{scene}/{} — {n} nodes, {} thread, {} measured frames after {warm_up} warm-up ({build})",
            args.workload,
            args.threads,
            args.frames
        );
        if measure == Measure::Cull {
            outln!("render list: {} of {n} objects", render_list.len());
        }
        timing.print(n)?;
        outln!(
            "memory a node: components {:.1} B, propagation cache {:.1} B, bounds cache {:.1} B",
            memory.0,
            memory.1,
            memory.2
        );
        if bounds {
            outln!(
                "bounds / propagation of the same frames (medians): {:.2}",
                median.as_secs_f64() / propagate_median.as_secs_f64().max(f64::MIN_POSITIVE)
            );
        }
    }
    Ok(())
}
