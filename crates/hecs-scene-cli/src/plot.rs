//! `hecs-scene plot`: a node's channels over a clip, or the posed scene
//! from the front and the top, as PNG or SVG (and the scene over its clip
//! as an animated GIF). The pictures are drawn by [`crate::draw`].

use crate::Failure;
use crate::draw::{Anchor, Picture, Rgb, is_gif, text_width, write_gif};
use crate::load::{Loaded, load};
use crate::pose::{Playback, Pose};
use glam::Vec3;
use hecs_scene::animation::{ClipEnd, Track, TrackSample, sample_track};
use hecs_scene::{Aabb, SceneGraphExt, Visible, WorldTransform};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

pub(crate) struct PlotArgs {
    pub(crate) file: PathBuf,
    /// Required without `scene` (clap checks it).
    pub(crate) animation: Option<String>,
    /// Required without `scene` (clap checks it).
    pub(crate) node: Option<String>,
    /// Draw the scene (front and top views) instead of a node's channels.
    pub(crate) scene: bool,
    /// With `scene`: the clip time (default 0).
    pub(crate) time: Option<f32>,
    pub(crate) out: PathBuf,
    /// With `scene` and `animation`: also write the scene over the clip as
    /// an animated GIF.
    pub(crate) gif: Option<PathBuf>,
}

/// One channel's panel: title, the vertical axis's title (with its unit),
/// component names, key times, and how to read the components from a
/// sample.
struct Channel<'a> {
    title: &'static str,
    axis: &'static str,
    names: &'static [&'static str],
    keys: &'a [f32],
    read: fn(&TrackSample) -> Option<Vec<f32>>,
}

const COLOURS: [Rgb; 4] = [
    [214, 39, 40],
    [44, 160, 44],
    [31, 119, 180],
    [148, 103, 189],
];
const INK: Rgb = [40, 40, 40];
const MUTED: Rgb = [110, 110, 110];
const GRID: Rgb = [225, 225, 220];
const WHITE: Rgb = [255, 255, 255];

/// Text sizes: title, axis titles and legends, tick labels.
const TITLE: f32 = 20.0;
const LABEL: f32 = 14.0;
const TICK: f32 = 12.0;

fn label(x: f32) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.').to_owned();
    if s == "-0" { "0".to_owned() } else { s }
}

/// Round tick values between `lo` and `hi`: steps of 1, 2 or 5 times a
/// power of ten, about six of them.
fn ticks(lo: f32, hi: f32) -> Vec<f32> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return Vec::new();
    }
    let raw = span / 6.0;
    let power = 10f32.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * power)
        .find(|&s| s >= raw)
        .unwrap_or(10.0 * power);
    // A span too small for `f32` steps (a clip of 1e-45 s) or ticks too
    // many to be steps of one span: none.
    let (first, last) = ((lo / step).ceil(), (hi / step).floor());
    if !(step > 0.0 && first.is_finite() && last.is_finite() && last - first <= 100.0) {
        return Vec::new();
    }
    (first as i64..=last as i64)
        .map(|k| k as f32 * step)
        .collect()
}

/// The range a panel shows for `values`: padded, then widened to whole
/// tick steps so that the axis ends on labelled ticks.
fn value_range(values: impl Iterator<Item = f32>) -> (f32, f32) {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (0.0, 1.0);
    }
    if hi - lo < 1e-6 {
        (lo, hi) = (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    let (lo, hi) = (lo - pad, hi + pad);
    let t = ticks(lo, hi);
    let step = match t.as_slice() {
        [a, b, ..] => b - a,
        _ => return (lo, hi),
    };
    ((lo / step).floor() * step, (hi / step).ceil() * step)
}

/// A panel's place: left, top, width, height.
type Frame = (f32, f32, f32, f32);

/// One panel: the curves of a channel's components over `times`, keys
/// marked, with labelled axes and a legend above its right end.
fn panel(
    pic: &mut Picture,
    ch: &Channel<'_>,
    times: &[f32],
    values: &[Vec<f32>],
    keys: &[(f32, Vec<f32>)],
    length: f32,
    (x0, y0, w, h): Frame,
) {
    let (lo, hi) = value_range(values.iter().flatten().copied());
    let span = if length > 0.0 { length } else { 1.0 };
    let px = |t: f32| x0 + t / span * w;
    let py = |v: f32| y0 + h - (v - lo) / (hi - lo) * h;
    for v in ticks(lo, hi) {
        pic.line((x0, py(v)), (x0 + w, py(v)), GRID, 1.0);
        pic.text((x0 - 8.0, py(v) + 4.0), &label(v), TICK, INK, Anchor::End);
    }
    for t in ticks(0.0, span) {
        pic.line((px(t), y0), (px(t), y0 + h), GRID, 1.0);
        pic.line((px(t), y0 + h), (px(t), y0 + h + 5.0), INK, 1.0);
        pic.text((px(t), y0 + h + 20.0), &label(t), TICK, INK, Anchor::Middle);
    }
    pic.rect((x0, y0, w, h), INK, 1.0);
    pic.text((x0, y0 - 12.0), ch.title, LABEL + 2.0, INK, Anchor::Start);
    pic.text(
        (x0 + 0.5 * w, y0 + h + 42.0),
        "clip time (s)",
        LABEL,
        MUTED,
        Anchor::Middle,
    );
    pic.vertical_text((x0 - 62.0, y0 + 0.5 * h), ch.axis, LABEL, MUTED);
    let mut legend = x0 + w;
    for (c, name) in ch.names.iter().enumerate().rev() {
        let colour = COLOURS[c % COLOURS.len()];
        legend -= text_width(name, LABEL) + 40.0;
        pic.line((legend, y0 - 17.0), (legend + 24.0, y0 - 17.0), colour, 2.5);
        pic.text(
            (legend + 30.0, y0 - 12.0),
            name,
            LABEL,
            colour,
            Anchor::Start,
        );
    }
    for (c, series) in values.iter().enumerate() {
        let colour = COLOURS[c % COLOURS.len()];
        let points = times
            .iter()
            .zip(series)
            .map(|(&t, &v)| (px(t), py(v)))
            .collect();
        pic.polyline(points, colour, 2.0);
        for (t, v) in keys {
            pic.circle(px(*t), py(v[c]), 4.0, colour);
            pic.circle(px(*t), py(v[c]), 2.0, WHITE);
        }
    }
}

/// Whether `out` is an SVG (else a PNG); any other extension is bad usage.
fn is_svg(out: &Path) -> Result<bool, Failure> {
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("svg") => Ok(true),
        Some("png") => Ok(false),
        _ => Err(Failure::usage(format!(
            "--out {}: the picture must end in .png or .svg",
            out.display()
        ))),
    }
}

fn file_name(path: &Path) -> &str {
    path.file_name().and_then(|f| f.to_str()).unwrap_or("?")
}

pub(crate) fn run(args: &PlotArgs) -> Result<(), Failure> {
    is_svg(&args.out)?;
    if let Some(gif) = &args.gif
        && (!is_gif(gif) || !args.scene || args.animation.is_none())
    {
        return Err(Failure::usage(format!(
            "--gif {}: goes with --scene and --animation, and ends in .gif",
            gif.display()
        )));
    }
    if args.scene {
        return run_scene(args);
    }
    let (Some(animation), Some(node_key)) = (&args.animation, &args.node) else {
        return Err(Failure::usage(
            "plot needs --animation and --node (or --scene)",
        ));
    };
    if args.time.is_some() {
        return Err(Failure::usage("--time goes with --scene"));
    }
    let loaded = load(&args.file)?;
    let a = &loaded.animations[loaded.find_animation(animation, &args.file)?];
    let node = loaded.find_node(node_key, &args.file)?;
    let entity = loaded.nodes[node];
    let clip = loaded.library.get(a.id).ok_or_else(|| {
        Failure::input(format!(
            "{}: clip `{}` missing",
            args.file.display(),
            a.name
        ))
    })?;
    let track: &Track = a
        .targets
        .iter()
        .position(|&t| Some(t) == entity)
        .and_then(|i| clip.tracks().get(i))
        .ok_or_else(|| {
            Failure::input(format!(
                "{}: animation `{}` has no track for node `{node_key}`",
                args.file.display(),
                a.name,
            ))
        })?;
    let channels = channels(track);
    if channels.is_empty() {
        return Err(Failure::input(format!(
            "{}: the track for node `{node_key}` has no channel",
            args.file.display(),
        )));
    }
    let title = format!(
        "{}: animation {}, node {node_key}",
        file_name(&args.file),
        a.name
    );
    let note = format!(
        "{} s, {:?} mode; lines: the sampled channel, circles: its keys",
        label(clip.length()),
        a.mode
    );
    let pic = channel_plot(
        track,
        &channels,
        clip.length(),
        clip.end(a.mode),
        (&title, &note),
    );
    pic.write(&args.out)
        .map_err(|e| Failure::input(format!("cannot write the plot: {e}")))?;
    outln!("plot written to {}", args.out.display());
    Ok(())
}

/// The channels `track` has, in the order translation, rotation, scale.
fn channels(track: &Track) -> Vec<Channel<'_>> {
    let mut out = Vec::new();
    if let Some(c) = track.translation() {
        out.push(Channel {
            title: "translation",
            axis: "position (scene units)",
            names: &["x", "y", "z"],
            keys: c.times(),
            read: |s| s.translation.map(|v| v.to_array().to_vec()),
        });
    }
    if let Some(c) = track.rotation() {
        out.push(Channel {
            title: "rotation (unit quaternion)",
            axis: "component (no unit)",
            names: &["x", "y", "z", "w"],
            keys: c.times(),
            read: |s| s.rotation.map(|q| q.to_array().to_vec()),
        });
    }
    if let Some(c) = track.scale() {
        out.push(Channel {
            title: "scale",
            axis: "factor (no unit)",
            names: &["x", "y", "z"],
            keys: c.times(),
            read: |s| s.scale.map(|v| v.to_array().to_vec()),
        });
    }
    out
}

/// The channel plot: one panel per channel the track has, stacked.
fn channel_plot(
    track: &Track,
    channels: &[Channel<'_>],
    length: f32,
    end: ClipEnd,
    (title, note): (&str, &str),
) -> Picture {
    const STEPS: usize = 600;
    let times: Vec<f32> = (0..=STEPS)
        .map(|k| length * k as f32 / STEPS as f32)
        .collect();
    let mut cursors = [0u32; 3];
    let samples: Vec<TrackSample> = times
        .iter()
        .map(|&t| sample_track(track, t, end, &mut cursors))
        .collect();
    let (width, top, panel_h, gap) = (1200.0f32, 110.0f32, 230.0f32, 105.0f32);
    let height = top + channels.len() as f32 * (panel_h + gap) - 30.0;
    let mut pic = Picture::new(width as u32, height as u32, WHITE);
    pic.text((24.0, 36.0), title, TITLE, INK, Anchor::Start);
    pic.text((24.0, 60.0), note, LABEL, MUTED, Anchor::Start);
    for (k, ch) in channels.iter().enumerate() {
        let per_time: Vec<Vec<f32>> = samples.iter().filter_map(ch.read).collect();
        let values: Vec<Vec<f32>> = (0..ch.names.len())
            .map(|c| per_time.iter().map(|v| v[c]).collect())
            .collect();
        let keys: Vec<(f32, Vec<f32>)> = ch
            .keys
            .iter()
            .filter_map(|&t| (ch.read)(&sample_track(track, t, end, &mut [0; 3])).map(|v| (t, v)))
            .collect();
        let y = top + k as f32 * (panel_h + gap);
        panel(
            &mut pic,
            ch,
            &times,
            &values,
            &keys,
            length,
            (110.0, y, width - 150.0, panel_h),
        );
    }
    pic
}

/// Colours of the scene plot.
const BONE: Rgb = [150, 150, 150];
const NODE: Rgb = [40, 40, 40];
const SHOWN: Rgb = [31, 119, 180];
const HIDDEN: Rgb = [230, 120, 20];

/// Most nodes whose names are written beside their dots.
const MAX_LABELS: usize = 16;

/// Frames of a `--gif` over one clip.
const GIF_FRAMES: usize = 40;

/// `plot --scene`: the posed scene from the front (x right, y up) and from
/// the top (x right, z down: looking down −y), side by side at one scale:
/// nodes as dots, bones as parent–child lines, objects' world boxes as
/// rectangles (visible and hidden ones in two colours), with a legend;
/// with `--gif`, the same over the clip.
fn run_scene(args: &PlotArgs) -> Result<(), Failure> {
    let time = args.time.unwrap_or(0.0);
    if !time.is_finite() {
        return Err(Failure::usage(format!(
            "--time {time}: not a finite number"
        )));
    }
    let mut loaded = load(&args.file)?;
    let mut pose = Pose::new(&mut loaded, args.animation.as_deref(), &args.file)?;
    pose.at(&mut loaded, Playback::at(time), &args.file)?;
    let write = |e: String| Failure::input(format!("cannot write the plot: {e}"));
    scene_picture(&loaded, &pose, args, time)
        .write(&args.out)
        .map_err(write)?;
    outln!("plot written to {}", args.out.display());
    let (Some(gif), Some(animation)) = (&args.gif, &args.animation) else {
        return Ok(());
    };
    let a = &loaded.animations[loaded.find_animation(animation, &args.file)?];
    let length = loaded.library.get(a.id).map_or(0.0, |c| c.length());
    let mut frames = Vec::with_capacity(GIF_FRAMES);
    for k in 0..GIF_FRAMES {
        let t = length * k as f32 / GIF_FRAMES as f32;
        pose.at(&mut loaded, Playback::at(t), &args.file)?;
        frames.push(scene_picture(&loaded, &pose, args, t));
    }
    // Hundredths of a second a frame, so that the GIF plays in clip time.
    let delay = (100.0 * length / GIF_FRAMES as f32)
        .round()
        .clamp(2.0, 100.0) as u16;
    write_gif(&frames, delay, gif).map_err(write)?;
    outln!("animation written to {}", gif.display());
    Ok(())
}

/// What the scene plot shows: every node's position and parent (by node
/// index; `None` for a node not loaded), every object's world box with its
/// visibility, and the counts.
struct SceneContent {
    positions: Vec<Option<Vec3>>,
    parents: Vec<Option<usize>>,
    nodes: usize,
    boxes: Vec<(Aabb, bool)>,
    objects: usize,
    hidden: usize,
}

impl SceneContent {
    /// The loaded nodes: index and world position.
    fn nodes(&self) -> impl Iterator<Item = (usize, Vec3)> + '_ {
        self.positions
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.map(|p| (i, p)))
    }
}

fn scene_content(loaded: &Loaded, pose: &Pose) -> SceneContent {
    let position = |e: hecs::Entity| {
        loaded
            .world
            .get::<&WorldTransform>(e)
            .map_or(Vec3::ZERO, |w| w.translation)
    };
    let positions: Vec<Option<Vec3>> = loaded.nodes.iter().map(|e| e.map(position)).collect();
    let mut content = SceneContent {
        nodes: positions.iter().flatten().count(),
        positions,
        parents: loaded.parent_indices(),
        boxes: Vec::new(),
        objects: 0,
        hidden: 0,
    };
    for e in loaded.nodes.iter().flatten() {
        let objects = loaded
            .world
            .node(*e)
            .map(|n| n.objects())
            .unwrap_or_default();
        for o in objects {
            content.objects += 1;
            let visible = loaded.world.get::<&Visible>(o).map_or(true, |v| v.0);
            content.hidden += usize::from(!visible);
            if let Some(b) = pose.bounds().object_bounds(o) {
                content.boxes.push((b, visible));
            }
        }
    }
    content
}

/// The world box the views show: everything drawn, padded.
fn extent(content: &SceneContent) -> (Vec3, Vec3) {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    let points = content.nodes().map(|n| n.1);
    let corners = content.boxes.iter().flat_map(|(b, _)| [b.min(), b.max()]);
    for p in points.chain(corners).filter(|p| p.is_finite()) {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (Vec3::splat(-1.0), Vec3::ONE);
    }
    let pad = Vec3::splat(0.08 * (hi - lo).max_element().max(1e-3));
    (lo - pad, hi + pad)
}

/// One view: its title, the world axes it shows across and up the
/// picture, whether its vertical axis points up, and its left edge.
struct View {
    title: &'static str,
    h_axis: usize,
    v_axis: usize,
    up: bool,
    left: f32,
}

const PANEL: f32 = 600.0;
const TOP: f32 = 110.0;

fn scene_picture(loaded: &Loaded, pose: &Pose, args: &PlotArgs, time: f32) -> Picture {
    let content = scene_content(loaded, pose);
    let (lo, hi) = extent(&content);
    // One scale for both views, so that they compare; each view centred.
    let scale = PANEL / (hi - lo).max_element();
    let mut pic = Picture::new(1400, 860, WHITE);
    let title = match &args.animation {
        Some(a) => format!(
            "{}: animation {a} at t = {} s",
            file_name(&args.file),
            label(time)
        ),
        None => format!("{}: the rest pose", file_name(&args.file)),
    };
    pic.text((24.0, 36.0), &title, TITLE, INK, Anchor::Start);
    let counts = format!(
        "{} nodes, {} objects ({} hidden); world positions after auto-tracking, in scene units",
        content.nodes, content.objects, content.hidden
    );
    pic.text((24.0, 60.0), &counts, LABEL, MUTED, Anchor::Start);
    let views = [
        View {
            title: "front view (x right, y up)",
            h_axis: 0,
            v_axis: 1,
            up: true,
            left: 80.0,
        },
        View {
            title: "top view (x right, z down)",
            h_axis: 0,
            v_axis: 2,
            up: false,
            left: 80.0 + PANEL + 100.0,
        },
    ];
    let mut labels: Vec<((i64, i64), f32, f32, String)> = Vec::new();
    for view in &views {
        draw_view(
            &mut pic,
            view,
            loaded,
            &content,
            (lo, hi, scale),
            &mut labels,
        );
    }
    for (_, x, y, name) in labels {
        pic.text((x + 7.0, y - 7.0), &name, TICK, NODE, Anchor::Start);
    }
    legend(&mut pic, TOP + PANEL + 75.0);
    pic
}

/// Draws one view: its frame, ticks and axis names, the boxes, the bones
/// and the nodes; collects the node labels (nodes drawn at one place
/// share a label).
fn draw_view(
    pic: &mut Picture,
    view: &View,
    loaded: &Loaded,
    content: &SceneContent,
    (lo, hi, scale): (Vec3, Vec3, f32),
    labels: &mut Vec<((i64, i64), f32, f32, String)>,
) {
    let View {
        title,
        h_axis,
        v_axis,
        up,
        left,
    } = *view;
    let half = 0.5 * PANEL / scale;
    let (hc, vc) = (
        0.5 * (lo[h_axis] + hi[h_axis]),
        0.5 * (lo[v_axis] + hi[v_axis]),
    );
    let (h0, h1, v0, v1) = (hc - half, hc + half, vc - half, vc + half);
    let px = move |p: Vec3| left + (p[h_axis] - h0) * scale;
    let py = move |p: Vec3| {
        if up {
            TOP + (v1 - p[v_axis]) * scale
        } else {
            TOP + (p[v_axis] - v0) * scale
        }
    };
    pic.text((left, TOP - 12.0), title, LABEL + 2.0, INK, Anchor::Start);
    let mut p = Vec3::ZERO;
    for h in ticks(h0, h1) {
        p[h_axis] = h;
        let x = px(p);
        pic.line((x, TOP), (x, TOP + PANEL), GRID, 1.0);
        pic.line((x, TOP + PANEL), (x, TOP + PANEL + 5.0), INK, 1.0);
        pic.text(
            (x, TOP + PANEL + 20.0),
            &label(h),
            TICK,
            INK,
            Anchor::Middle,
        );
    }
    for v in ticks(v0, v1) {
        p[v_axis] = v;
        let y = py(p);
        pic.line((left, y), (left + PANEL, y), GRID, 1.0);
        pic.line((left - 5.0, y), (left, y), INK, 1.0);
        pic.text((left - 8.0, y + 4.0), &label(v), TICK, INK, Anchor::End);
    }
    pic.rect((left, TOP, PANEL, PANEL), INK, 1.0);
    let axis_names = ["x", "y", "z"];
    pic.text(
        (left + 0.5 * PANEL, TOP + PANEL + 42.0),
        axis_names[h_axis],
        LABEL,
        MUTED,
        Anchor::Middle,
    );
    pic.vertical_text(
        (left - 50.0, TOP + 0.5 * PANEL),
        axis_names[v_axis],
        LABEL,
        MUTED,
    );
    for (b, visible) in &content.boxes {
        let (a, c) = (b.min(), b.max());
        let (x0, x1) = (px(a), px(c));
        let (y0, y1) = (py(a).min(py(c)), py(a).max(py(c)));
        pic.rect(
            (x0, y0, x1 - x0, y1 - y0),
            if *visible { SHOWN } else { HIDDEN },
            1.5,
        );
    }
    // A bone or a dot at the pixel of one already drawn adds nothing (a
    // large scene puts thousands on one pixel): drawn once.
    let pixel = |v: f32| v.round() as i32;
    let mut drawn = HashSet::new();
    for (i, q) in content.nodes() {
        if let Some(p) = content.parents[i].and_then(|p| content.positions[p]) {
            let (a, b) = ((px(p), py(p)), (px(q), py(q)));
            if drawn.insert([pixel(a.0), pixel(a.1), pixel(b.0), pixel(b.1)]) {
                pic.line(a, b, BONE, 1.5);
            }
        }
    }
    drawn.clear();
    for (i, q) in content.nodes() {
        let (x, y) = (px(q), py(q));
        if drawn.insert([pixel(x), pixel(y), 0, 0]) {
            pic.circle(x, y, 3.5, NODE);
        }
        if content.nodes <= MAX_LABELS {
            let key = ((x / 4.0).round() as i64, (y / 4.0).round() as i64);
            let name = loaded.node_label(i);
            match labels.iter_mut().find(|l| l.0 == key) {
                Some(l) => {
                    l.3.push_str(", ");
                    l.3.push_str(&name);
                }
                None => labels.push((key, x, y, name)),
            }
        }
    }
}

/// The legend of the scene plot, on one line at `y`.
fn legend(pic: &mut Picture, y: f32) {
    let mut x = 80.0;
    pic.circle(x + 6.0, y - 5.0, 3.5, NODE);
    pic.text((x + 18.0, y), "node", LABEL, INK, Anchor::Start);
    x += 100.0;
    pic.line((x, y - 5.0), (x + 30.0, y - 5.0), BONE, 1.5);
    pic.text(
        (x + 40.0, y),
        "bone (parent to child)",
        LABEL,
        INK,
        Anchor::Start,
    );
    x += 240.0;
    pic.rect((x, y - 12.0, 24.0, 14.0), SHOWN, 1.5);
    pic.text(
        (x + 34.0, y),
        "visible object's world box",
        LABEL,
        SHOWN,
        Anchor::Start,
    );
    x += 260.0;
    pic.rect((x, y - 12.0, 24.0, 14.0), HIDDEN, 1.5);
    pic.text(
        (x + 34.0, y),
        "hidden object's world box",
        LABEL,
        HIDDEN,
        Anchor::Start,
    );
}
