//! `hecs-scene demo`: the `humanoids` scene with the `animated` workload,
//! spread out as the crowd (a box on every joint), culled against a moving
//! camera every frame.

use crate::raster::Canvas;
use crate::{Failure, Timing};
use glam::Vec3;
use hecs::World;
use hecs_scene::fixtures::{
    CROWD_ROW, FlatHierarchy, HUMANOID68, crowd_frustum_over, humanoid_parents, setup_animated,
    setup_crowd, standard_local,
};
use hecs_scene::{LocalTransform, RenderItem, Scene, SceneGraphExt, WorldTransform};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The most rigs the demo builds (6.8 million nodes).
const MAX_RIGS: usize = 100_000;

/// Frames `hecs-scene` runs by default (3 s at 60 Hz, a few seconds of
/// wall time in a release build).
pub(crate) const DEFAULT_FRAMES: usize = 180;

pub(crate) struct DemoArgs {
    pub(crate) rigs: usize,
    pub(crate) frames: usize,
    pub(crate) threads: usize,
    pub(crate) out: PathBuf,
}

/// Where the camera looks at frame `k` of `frames`: once round an ellipse
/// over the crowd of `rigs` (rig `r` stands at `(2 (r mod 64), 2 (r div
/// 64))`), at 0.35 of its extent from its centre, so that it sees part of
/// a large crowd at every frame.
fn camera_centre(k: usize, frames: usize, rigs: usize) -> Vec3 {
    let cols = rigs.min(CROWD_ROW) as f32;
    let rows = rigs.div_ceil(CROWD_ROW) as f32;
    let centre = Vec3::new(cols - 1.0, 0.0, rows - 1.0);
    let angle = std::f32::consts::TAU * k as f32 / frames as f32;
    centre + Vec3::new(angle.cos() * centre.x, 0.0, angle.sin() * centre.z) * 0.7
}

pub(crate) fn run(args: &DemoArgs) -> Result<(), Failure> {
    if !(1..=MAX_RIGS).contains(&args.rigs) || !(1..=crate::MAX_FRAMES).contains(&args.frames) {
        return Err(Failure::usage(format!(
            "--rigs must be 1 to {MAX_RIGS} and --frames 1 to {}",
            crate::MAX_FRAMES
        )));
    }
    let joints = HUMANOID68.len();
    let mut plan = FlatHierarchy::from_parents(humanoid_parents(args.rigs));
    let mut world = World::new();
    let build = Instant::now();
    let entities = plan.spawn(&mut world);
    // A box on every joint; rig roots spread over the crowd's grid.
    let objects = setup_crowd(&mut world, &entities, &mut plan);
    // The animated clip sets every joint in absolute mode, the rig roots'
    // translations included, which would pull every rig back to the same
    // place: so each rig hangs from a placement node at its place in the
    // crowd, and its root gets back its rest translation.
    let rest = standard_local(0).translation;
    for &root in entities.iter().step_by(joints) {
        let at = world
            .get::<&LocalTransform>(root)
            .map_or(rest, |l| l.translation);
        let placement = world.spawn_node(LocalTransform::from_translation(at - rest));
        world
            .set_parent(root, placement)
            .map_err(|e| Failure::input(format!("demo scene: {e}")))?;
        if let Ok(mut local) = world.get::<&mut LocalTransform>(root) {
            local.translation = rest;
        }
    }
    let mut scene = Scene::new();
    setup_animated(&mut world, &mut scene.clips, &entities)
        .map_err(|e| Failure::input(format!("demo scene: {e}")))?;
    // The first pass builds the flat orders; it is not a steady-state frame.
    scene.update(&mut world, 0.0);
    let n = entities.len();
    outln!(
        "hecs-scene demo: {} rigs × {joints} joints = {n} nodes (+ {} placement nodes), {} boxes, animated workload, {} frames at 60 Hz, {} thread{} (built in {:.0} ms)",
        args.rigs,
        args.rigs,
        objects.len(),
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
    let mut timing = Timing::new(&[
        "advance",
        "sample",
        "propagate",
        "track",
        "bounds",
        "cull",
        "frame",
    ]);
    let mut render_list: Vec<RenderItem> = Vec::new();
    let mut centre = Vec3::ZERO;
    for k in 0..args.frames {
        let start = Instant::now();
        let report = scene.update(&mut world, 1.0 / 60.0);
        centre = camera_centre(k, args.frames, args.rigs);
        let frustum = crowd_frustum_over(centre);
        let cull = Instant::now();
        scene
            .render_list(&frustum, u32::MAX, &mut render_list)
            .map_err(|e| Failure::input(format!("render list: {e}")))?;
        let end = Instant::now();
        let t = report.times;
        timing.push(&[
            t.advance,
            t.sample,
            t.propagate,
            t.track,
            t.bounds,
            end - cull,
            end - start,
        ]);
        bar.inc(1);
    }
    bar.finish_and_clear();
    outln!();
    timing.print(n)?;

    // The rigs the camera sees: those with an object in the render list
    // (objects[i] hangs from entities[i], rig i / 68).
    let mut rig_of = vec![
        u32::MAX;
        objects
            .iter()
            .map(|o| o.id() as usize + 1)
            .max()
            .unwrap_or(0)
    ];
    for (i, o) in objects.iter().enumerate() {
        rig_of[o.id() as usize] = (i / joints) as u32;
    }
    let mut seen = vec![false; args.rigs];
    for item in &render_list {
        if let Some(&r) = rig_of.get(item.object.id() as usize)
            && let Some(s) = seen.get_mut(r as usize)
        {
            *s = true;
        }
    }
    let visible_rigs: Vec<usize> = (0..args.rigs).filter(|&r| seen[r]).collect();
    outln!(
        "\nvisible objects: {} of {} (last frame; camera over ({:.1}, {:.1}), {} of {} rigs in view)",
        render_list.len(),
        objects.len(),
        centre.x,
        centre.z,
        visible_rigs.len(),
        args.rigs
    );

    let positions: Vec<Vec3> = entities
        .iter()
        .map(|&e| {
            world
                .get::<&WorldTransform>(e)
                .map_or(Vec3::ZERO, |w| w.translation)
        })
        .collect();
    draw_rigs(&positions, &visible_rigs, args.rigs, &args.out)?;
    outln!("last frame written to {}", args.out.display());
    Ok(())
}

/// Draws the rigs the camera sees (`visible`, rig indices in order) as
/// stick figures (each joint joined to its parent), projected
/// orthographically onto the x–y plane (front view): the first few large in
/// a top band, then every one of them at its place in the crowd's grid
/// (column `r mod 64` to the right, row `r div 64` down, as the camera sees
/// the crowd from above), the grid cropped to the rigs in view.
fn draw_rigs(
    positions: &[Vec3],
    visible: &[usize],
    rigs: usize,
    out: &Path,
) -> Result<(), Failure> {
    let (width, height) = (1600.0f32, 1000.0f32);
    let mut canvas = Canvas::new(width as u32, height as u32, [250, 250, 247]);
    let joints = HUMANOID68.len();
    let rig = |r: usize| &positions[r * joints..((r + 1) * joints).min(positions.len())];
    // One scale for all rigs (the largest half-extent of any rig's
    // bounding box); each rig is centred on its own box.
    let bounds = |rig: &[Vec3]| {
        rig.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        )
    };
    let mut extent = 1e-6f32;
    for &r in visible {
        let (lo, hi) = bounds(rig(r));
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
    // Top band: the first rigs in view, large.
    let band_top = 50.0;
    let band = 300.0;
    let featured = visible.len().min(8);
    for (k, &r) in visible.iter().take(featured).enumerate() {
        let cell = width / featured as f32;
        draw(
            &mut canvas,
            rig(r),
            (k as f32 + 0.5) * cell,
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
    // The rigs in view at their places in the crowd.
    let top = band_top + band + 30.0;
    let (mut c0, mut c1, mut r0, mut r1) = (usize::MAX, 0, usize::MAX, 0);
    for &r in visible {
        let (c, row) = (r % CROWD_ROW, r / CROWD_ROW);
        (c0, c1, r0, r1) = (c0.min(c), c1.max(c), r0.min(row), r1.max(row));
    }
    if !visible.is_empty() {
        let (cols, rows) = (c1 - c0 + 1, r1 - r0 + 1);
        let cell = (width / cols as f32).min((height - top) / rows as f32);
        let left = 0.5 * (width - cell * cols as f32);
        for &r in visible {
            let (c, row) = (r % CROWD_ROW - c0, r / CROWD_ROW - r0);
            draw(
                &mut canvas,
                rig(r),
                left + c as f32 * cell + cell * 0.5,
                top + row as f32 * cell + cell * 0.5,
                0.45 * cell,
                0.9,
            );
        }
    }
    canvas.text(
        10,
        12,
        &format!(
            "hecs-scene demo: last frame, the {} of {rigs} rigs in view, front view (first {featured} above, below in crowd order)",
            visible.len()
        ),
        2,
        [30, 30, 30],
    );
    canvas
        .write_png(out)
        .map_err(|e| Failure::input(format!("cannot write the picture: {e}")))
}
