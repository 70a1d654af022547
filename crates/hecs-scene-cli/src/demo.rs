//! `hecs-scene demo`: the `humanoids` scene with the `animated` workload,
//! spread out as the crowd (a box on every joint), culled against a moving
//! camera every frame.

use crate::draw::{Anchor, Picture, Rgb, is_gif, text_width, write_gif};
use crate::{Failure, Timing};
use glam::Vec3;
use hecs::World;
use hecs_scene::fixtures::{
    CROWD_ROW, FlatHierarchy, HUMANOID68, crowd_footprint, crowd_frustum_over, humanoid_parents,
    setup_animated, setup_crowd, standard_local,
};
use hecs_scene::{LocalTransform, RenderItem, Scene, SceneGraphExt, WorldTransform};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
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
    /// Also write the run as an animated GIF.
    pub(crate) gif: Option<PathBuf>,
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
    if let Some(gif) = args.gif.as_deref().filter(|g| !is_gif(g)) {
        return Err(Failure::usage(format!(
            "--gif {}: the animation must end in .gif",
            gif.display()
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
    let rig_of = RigOf::new(&objects, joints);
    let every = args.frames.div_ceil(GIF_FRAMES);
    let mut gif_frames = Vec::new();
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
        if args.gif.is_some() && k % every == 0 {
            let shown = rig_of.in_view(&render_list, args.rigs);
            let roots = world_positions(&world, entities.iter().step_by(joints));
            gif_frames.push(crowd_picture(&roots, &shown, centre, k));
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    outln!();
    timing.print(n)?;

    let shown = rig_of.in_view(&render_list, args.rigs);
    let visible_rigs: Vec<usize> = (0..args.rigs).filter(|&r| shown[r]).collect();
    outln!(
        "\nvisible objects: {} of {} (last frame; camera over ({:.1}, {:.1}), {} of {} rigs in view)",
        render_list.len(),
        objects.len(),
        centre.x,
        centre.z,
        visible_rigs.len(),
        args.rigs
    );
    let positions = world_positions(&world, entities.iter());
    let roots: Vec<Vec3> = positions.iter().step_by(joints).copied().collect();
    let counts = (render_list.len(), objects.len());
    demo_picture(&positions, &roots, &shown, centre, counts)
        .write(&args.out)
        .map_err(|e| Failure::input(format!("cannot write the picture: {e}")))?;
    outln!("last frame written to {}", args.out.display());
    if let Some(gif) = &args.gif {
        write_gif(&gif_frames, (every * 100 / 60).clamp(2, 100) as u16, gif)
            .map_err(|e| Failure::input(format!("cannot write the animation: {e}")))?;
        outln!(
            "animation ({} frames) written to {}",
            gif_frames.len(),
            gif.display()
        );
    }
    Ok(())
}

/// Most frames a `--gif` holds.
const GIF_FRAMES: usize = 40;

/// The rig of each object, by entity id: the render list names objects,
/// and `objects[i]` hangs from joint `i`, of rig `i / joints`.
struct RigOf(Vec<u32>);

impl RigOf {
    fn new(objects: &[hecs::Entity], joints: usize) -> Self {
        let len = objects
            .iter()
            .map(|o| o.id() as usize + 1)
            .max()
            .unwrap_or(0);
        let mut rig_of = vec![u32::MAX; len];
        for (i, o) in objects.iter().enumerate() {
            rig_of[o.id() as usize] = (i / joints) as u32;
        }
        Self(rig_of)
    }

    /// Per rig: whether one of its objects is in `render_list`.
    fn in_view(&self, render_list: &[RenderItem], rigs: usize) -> Vec<bool> {
        let mut seen = vec![false; rigs];
        for item in render_list {
            if let Some(&r) = self.0.get(item.object.id() as usize)
                && let Some(s) = seen.get_mut(r as usize)
            {
                *s = true;
            }
        }
        seen
    }
}

/// The world position of each of `entities`, in order.
fn world_positions<'a>(
    world: &World,
    entities: impl Iterator<Item = &'a hecs::Entity>,
) -> Vec<Vec3> {
    entities
        .map(|&e| {
            world
                .get::<&WorldTransform>(e)
                .map_or(Vec3::ZERO, |w| w.translation)
        })
        .collect()
}

const PAPER: Rgb = [250, 250, 247];
const INK: Rgb = [35, 35, 35];
const MUTED: Rgb = [110, 110, 110];
const IN_VIEW: Rgb = [31, 119, 180];
const CULLED: Rgb = [200, 200, 196];
const CAMERA: Rgb = [230, 120, 20];
const FIGURE: Rgb = [40, 60, 120];
const HEAD: Rgb = [200, 60, 40];

/// Rigs drawn large in the demo picture.
const FEATURED: usize = 6;

/// The demo picture of the last frame: the crowd from above on the left
/// (every rig a dot, in view or culled, and the ground the camera sees),
/// and on the right a few of the rigs in view, large, from the front.
fn demo_picture(
    positions: &[Vec3],
    roots: &[Vec3],
    shown: &[bool],
    centre: Vec3,
    (drawn, objects): (usize, usize),
) -> Picture {
    let mut pic = Picture::new(1600, 1000, PAPER);
    pic.text(
        (30.0, 44.0),
        "hecs-scene demo: the last frame",
        24.0,
        INK,
        Anchor::Start,
    );
    let in_view = shown.iter().filter(|&&s| s).count();
    let line = format!(
        "{drawn} of {objects} joint boxes in the camera's render list; {in_view} of {} rigs in view",
        roots.len()
    );
    pic.text((30.0, 72.0), &line, 16.0, MUTED, Anchor::Start);
    crowd_view(&mut pic, roots, shown, centre, (30.0, 110.0, 820.0));
    let featured: Vec<usize> = (0..shown.len())
        .filter(|&r| shown[r])
        .take(FEATURED)
        .collect();
    pic.text(
        (900.0, 118.0),
        "rigs in view, from the front",
        16.0,
        INK,
        Anchor::Start,
    );
    // The benchmark rig has the 68 joints of a humanoid but the bone
    // offsets of docs/SCENES.md, not a body's: say so under the title.
    pic.text(
        (900.0, 140.0),
        "the benchmark rig: 68 humanoid joints, synthetic bone offsets, animated",
        13.0,
        MUTED,
        Anchor::Start,
    );
    let joints = HUMANOID68.len();
    let rig = |r: usize| &positions[r * joints..((r + 1) * joints).min(positions.len())];
    let extent = featured
        .iter()
        .map(|&r| half_extent(rig(r)))
        .fold(1e-6f32, f32::max);
    for (k, &r) in featured.iter().enumerate() {
        let (cx, cy) = (
            900.0 + 110.0 + (k % 3) as f32 * 220.0,
            300.0 + (k / 3) as f32 * 380.0,
        );
        stick_figure(&mut pic, rig(r), (cx, cy), 150.0 / extent);
        pic.text(
            (cx, cy + 185.0),
            &format!("rig {r}"),
            14.0,
            MUTED,
            Anchor::Middle,
        );
    }
    pic
}

/// The largest half-extent of a rig's box across and up (front view).
fn half_extent(rig: &[Vec3]) -> f32 {
    let (lo, hi) = bounds(rig);
    let d = (hi - lo) * 0.5;
    d.x.max(d.y)
}

fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// A rig from the front (x right, y up), centred on `(cx, cy)`: each joint
/// joined to its parent, the head marked.
fn stick_figure(pic: &mut Picture, rig: &[Vec3], (cx, cy): (f32, f32), scale: f32) {
    let (lo, hi) = bounds(rig);
    let c = (lo + hi) * 0.5;
    let at = |p: Vec3| (cx + (p.x - c.x) * scale, cy - (p.y - c.y) * scale);
    for (j, &(name, parent)) in HUMANOID68.iter().enumerate() {
        if let (Ok(p), Some(&q)) = (usize::try_from(parent), rig.get(j)) {
            pic.line(at(rig[p]), at(q), FIGURE, 2.5);
        }
        if name == "head" && j < rig.len() {
            let (x, y) = at(rig[j]);
            pic.circle(x, y, 6.0, HEAD);
        }
    }
}

/// The crowd from above in the square `(left, top, side)`: x right, z
/// down, every rig a dot (in view or culled) and the camera's footprint.
fn crowd_view(
    pic: &mut Picture,
    roots: &[Vec3],
    shown: &[bool],
    centre: Vec3,
    (left, top, side): (f32, f32, f32),
) {
    let (lo, hi) = bounds(roots);
    let (foot_lo, foot_hi) = crowd_footprint(centre);
    let (lo, hi) = (lo.min(foot_lo) - Vec3::ONE, hi.max(foot_hi) + Vec3::ONE);
    let scale = side / (hi.x - lo.x).max(hi.z - lo.z);
    let at = |p: Vec3| (left + (p.x - lo.x) * scale, top + (p.z - lo.z) * scale);
    pic.rect((left, top, side, side), MUTED, 1.0);
    pic.text(
        (left, top + side + 28.0),
        "the crowd from above (x right, z down)",
        16.0,
        INK,
        Anchor::Start,
    );
    let r = (0.6 * scale).clamp(1.0, 6.0);
    for (p, &s) in roots.iter().zip(shown) {
        let (x, y) = at(*p);
        pic.circle(x, y, r, if s { IN_VIEW } else { CULLED });
    }
    let (a, b) = (at(foot_lo), at(foot_hi));
    pic.rect((a.0, a.1, b.0 - a.0, b.1 - a.1), CAMERA, 2.5);
    let (cx, cy) = at(centre);
    pic.line((cx - 8.0, cy), (cx + 8.0, cy), CAMERA, 2.0);
    pic.line((cx, cy - 8.0), (cx, cy + 8.0), CAMERA, 2.0);
    // The legend, each entry after the one before.
    let y = top + side + 56.0;
    let mut x = left;
    for (text, colour, dot) in [
        ("rig in view", IN_VIEW, true),
        ("culled", CULLED, true),
        ("ground the camera sees", CAMERA, false),
    ] {
        if dot {
            pic.circle(x + 8.0, y - 5.0, 5.0, colour);
        } else {
            pic.rect((x, y - 12.0, 18.0, 14.0), colour, 2.5);
        }
        pic.text((x + 26.0, y), text, 14.0, INK, Anchor::Start);
        x += 26.0 + text_width(text, 14.0) + 30.0;
    }
}

/// One frame of the `--gif`: the crowd from above, smaller.
fn crowd_picture(roots: &[Vec3], shown: &[bool], centre: Vec3, frame: usize) -> Picture {
    let mut pic = Picture::new(520, 600, PAPER);
    pic.text(
        (20.0, 32.0),
        &format!("hecs-scene demo, frame {frame}"),
        18.0,
        INK,
        Anchor::Start,
    );
    crowd_view(&mut pic, roots, shown, centre, (20.0, 50.0, 480.0));
    pic
}
