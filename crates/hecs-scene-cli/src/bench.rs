//! `hecs-scene bench`: the standard scenes and workloads, timed per frame.

use crate::{Failure, Timing};
use hecs::World;
use hecs_scene::Scene;
use hecs_scene::scenes::{StandardScene, Workload, setup_animated};
use std::time::{Duration, Instant};

pub(crate) struct BenchArgs {
    pub(crate) scene: String,
    pub(crate) workload: String,
    pub(crate) threads: usize,
    pub(crate) frames: usize,
    pub(crate) json: bool,
}

pub(crate) fn run(args: &BenchArgs) -> Result<(), Failure> {
    let scene: StandardScene = args
        .scene
        .parse()
        .map_err(|e| Failure::usage(format!("--scene: {e}")))?;
    let animated = args.workload == "animated";
    let workload: Option<Workload> = if animated {
        if scene != StandardScene::Humanoids {
            return Err(Failure::usage(
                "--workload animated runs on --scene humanoids only",
            ));
        }
        None
    } else {
        Some(
            args.workload
                .parse()
                .map_err(|e| Failure::usage(format!("--workload: {e} or animated")))?,
        )
    };
    if !(1..=crate::MAX_FRAMES).contains(&args.frames) {
        return Err(Failure::usage(format!(
            "--frames must be 1 to {}",
            crate::MAX_FRAMES
        )));
    }
    let mut plan = scene.plan();
    let mut world = World::new();
    let entities = plan.spawn(&mut world);
    let mut state = Scene::new();
    if animated {
        setup_animated(&mut world, &mut state.clips, &entities)
            .map_err(|e| Failure::input(format!("bench scene: {e}")))?;
    }
    state.update(&mut world, 0.0);
    let n = entities.len();
    let warm_up = 5.min(args.frames);
    let mut frame_times: Vec<Duration> = Vec::with_capacity(args.frames);
    let mut timing = Timing::new(&["frame"]);
    for frame in 0..warm_up + args.frames {
        let elapsed = match workload {
            None => {
                let t = Instant::now();
                state.update(&mut world, 1.0 / 60.0);
                t.elapsed()
            }
            Some(Workload::Reparent) => {
                let t = Instant::now();
                Workload::Reparent.apply(&mut world, &entities, &mut plan, frame + 1);
                state.propagate(&mut world);
                t.elapsed()
            }
            Some(w) => {
                w.apply(&mut world, &entities, &mut plan, frame + 1);
                let t = Instant::now();
                state.propagate(&mut world);
                t.elapsed()
            }
        };
        if frame >= warm_up {
            frame_times.push(elapsed);
            timing.push(&[elapsed]);
        }
    }
    let median = Timing::percentile(&mut frame_times, 0.5);
    let ns_per_node = median.as_secs_f64() * 1e9 / n as f64;
    if args.json {
        println!(
            "{{\"scene\": \"{scene}\", \"workload\": \"{}\", \"nodes\": {n}, \"threads\": {}, \"frames\": {}, \"ns_per_node\": {ns_per_node:.3}}}",
            args.workload, args.threads, args.frames
        );
    } else {
        println!(
            "{scene}/{} — {n} nodes, {} thread, {} measured frames after {warm_up} warm-up (release build)",
            args.workload, args.threads, args.frames
        );
        timing.print(n);
    }
    Ok(())
}
