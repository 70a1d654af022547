//! `hecs-scene demo`: the `humanoids` scene with the `animated` workload.

use crate::raster::Canvas;
use crate::{Failure, Timing};
use glam::Vec3;
use hecs::World;
use hecs_scene::Scene;
use hecs_scene::WorldTransform;
use hecs_scene::scenes::{HUMANOID68, ScenePlan, humanoid_parents, setup_animated};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The most rigs the demo builds (6.8 million nodes).
const MAX_RIGS: usize = 100_000;

pub(crate) struct DemoArgs {
    pub(crate) rigs: usize,
    pub(crate) frames: usize,
    pub(crate) threads: usize,
    pub(crate) out: PathBuf,
}

pub(crate) fn run(args: &DemoArgs) -> Result<(), Failure> {
    if !(1..=MAX_RIGS).contains(&args.rigs) || !(1..=crate::MAX_FRAMES).contains(&args.frames) {
        return Err(Failure::usage(format!(
            "--rigs must be 1 to {MAX_RIGS} and --frames 1 to {}",
            crate::MAX_FRAMES
        )));
    }
    let plan = ScenePlan::from_parents(humanoid_parents(args.rigs));
    let mut world = World::new();
    let build = Instant::now();
    let entities = plan.spawn(&mut world);
    let mut scene = Scene::new();
    setup_animated(&mut world, &mut scene.clips, &entities)
        .map_err(|e| Failure::input(format!("demo scene: {e}")))?;
    // The first pass builds the flat order; it is not a steady-state frame.
    scene.update(&mut world, 0.0);
    let n = entities.len();
    println!(
        "hecs-scene demo: {} rigs × {} joints = {n} nodes, animated workload, {} frames at 60 Hz, {} thread{} (built in {:.0} ms)",
        args.rigs,
        HUMANOID68.len(),
        args.frames,
        args.threads,
        if args.threads == 1 { "" } else { "s" },
        build.elapsed().as_secs_f64() * 1e3
    );

    let bar = ProgressBar::new(args.frames as u64);
    if std::io::stdout().is_terminal() {
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} frames {elapsed_precise}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
    } else {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    let mut timing = Timing::new(&["advance", "sample", "propagate", "frame"]);
    for _ in 0..args.frames {
        let t0 = Instant::now();
        scene.advance(&mut world, 1.0 / 60.0);
        let t1 = Instant::now();
        scene.sample(&mut world);
        let t2 = Instant::now();
        scene.propagate(&mut world);
        let t3 = Instant::now();
        timing.push(&[t1 - t0, t2 - t1, t3 - t2, t3 - t0]);
        bar.inc(1);
    }
    bar.finish_and_clear();
    println!();
    timing.print(n);

    let positions: Vec<Vec3> = entities
        .iter()
        .map(|&e| {
            world
                .get::<&WorldTransform>(e)
                .map_or(Vec3::ZERO, |w| w.translation)
        })
        .collect();
    draw_rigs(&positions, args.rigs, &args.out)?;
    println!("\nlast frame written to {}", args.out.display());
    Ok(())
}

/// Draws every rig as a stick figure (each joint joined to its parent),
/// projected orthographically onto the x–y plane: the first few rigs large
/// in a top band, then the whole crowd, one rig per grid cell.
fn draw_rigs(positions: &[Vec3], rigs: usize, out: &Path) -> Result<(), Failure> {
    let (width, height) = (1600.0f32, 1000.0f32);
    let mut canvas = Canvas::new(width as u32, height as u32, [250, 250, 247]);
    let joints = HUMANOID68.len();
    // One scale for all rigs (the largest half-extent of any rig's
    // bounding box); each rig is centred on its own box.
    let bounds = |rig: &[Vec3]| {
        rig.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        )
    };
    let mut extent = 1e-6f32;
    for rig in positions.chunks(joints) {
        let (lo, hi) = bounds(rig);
        let d = (hi - lo) * 0.5;
        extent = extent.max(d.x).max(d.y);
    }
    let draw = |canvas: &mut Canvas, rig: &[Vec3], cx: f32, cy: f32, half: f32, alpha: f32| {
        let scale = half / extent;
        let (lo, hi) = bounds(rig);
        let centre = (lo + hi) * 0.5;
        let project = |p: Vec3| (cx + (p.x - centre.x) * scale, cy - (p.y - centre.y) * scale);
        for (j, &(_, parent)) in HUMANOID68.iter().enumerate() {
            if parent < 0 || j >= rig.len() {
                continue;
            }
            let (x0, y0) = project(rig[parent as usize]);
            let (x1, y1) = project(rig[j]);
            canvas.line(x0, y0, x1, y1, [40, 60, 120], alpha);
        }
        if half >= 12.0 {
            let (x, y) = project(rig[0]);
            canvas.disc(x, y, (half / 40.0).clamp(1.5, 4.0), [200, 60, 40]);
        }
    };
    // Top band: the first rigs, large.
    let band_top = 50.0;
    let band = 300.0;
    let featured = rigs.min(8);
    for (r, rig) in positions.chunks(joints).take(featured).enumerate() {
        let cell = width / featured as f32;
        draw(
            &mut canvas,
            rig,
            (r as f32 + 0.5) * cell,
            band_top + band * 0.5,
            0.45 * band.min(cell),
            1.0,
        );
    }
    canvas.rect(
        0,
        (band_top + band + 10.0) as i64,
        width as i64,
        1,
        [200, 200, 195],
    );
    // The crowd.
    let top = band_top + band + 30.0;
    let cols = ((rigs as f32 * width / (height - top)).sqrt().ceil() as usize).max(1);
    let rows = rigs.div_ceil(cols);
    let cell = (width / cols as f32).min((height - top) / rows as f32);
    for (r, rig) in positions.chunks(joints).enumerate() {
        draw(
            &mut canvas,
            rig,
            (r % cols) as f32 * cell + cell * 0.5,
            top + (r / cols) as f32 * cell + cell * 0.5,
            0.45 * cell,
            0.9,
        );
    }
    canvas.text(
        10,
        12,
        &format!(
            "hecs-scene demo: {rigs} rigs x {joints} joints, last frame, front view (first {featured} rigs above, all below)"
        ),
        2,
        [30, 30, 30],
    );
    canvas
        .write_png(out)
        .map_err(|e| Failure::input(format!("cannot write the picture: {e}")))
}
