//! `hecs-scene plot`: a node's channels over a clip, as PNG or SVG.

use crate::Failure;
use crate::load::load;
use crate::pose::{Playback, Pose};
use crate::raster::{Canvas, Rgb, Svg};
use glam::Vec3;
use hecs_scene::animation::{Track, TrackSample, sample_track};
use hecs_scene::{Aabb, SceneGraphExt, Visible, WorldTransform};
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
}

/// One panel's channel: title, component names, key times (if the track
/// has the channel) and how to read its components from a sample.
type ChannelPlot<'a> = (
    &'static str,
    &'static [&'static str],
    Option<&'a [f32]>,
    fn(&TrackSample) -> Option<Vec<f32>>,
);

/// Drawing primitives, rendered to either backend.
enum Prim {
    Line(f32, f32, f32, f32, Rgb),
    Poly(Vec<(f32, f32)>, Rgb),
    Dot(f32, f32, Rgb),
    /// A rectangle's outline: left, top, width, height.
    Rect(f32, f32, f32, f32, Rgb),
    /// Text at its top-left corner, pixel-font scale.
    Text(f32, f32, String, Rgb),
    /// Smaller text (labels) at its top-left corner.
    Small(f32, f32, String, Rgb),
}

const COLOURS: [Rgb; 4] = [
    [214, 39, 40],
    [44, 160, 44],
    [31, 119, 180],
    [148, 103, 189],
];
const INK: Rgb = [40, 40, 40];
const GRID: Rgb = [210, 210, 205];

fn label(x: f32) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.').to_owned();
    if s == "-0" { "0".to_owned() } else { s }
}

/// One panel: curves of `components` values over `times`, keys marked.
#[allow(clippy::too_many_arguments)]
fn panel(
    prims: &mut Vec<Prim>,
    title: &str,
    names: &[&str],
    times: &[f32],
    values: &[Vec<f32>],
    keys: &[(f32, Vec<f32>)],
    length: f32,
    (x0, y0, w, h): (f32, f32, f32, f32),
) {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for v in values.iter().flatten() {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        lo = 0.0;
        hi = 1.0;
    }
    if hi - lo < 1e-6 {
        lo -= 0.5;
        hi += 0.5;
    }
    let pad = 0.08 * (hi - lo);
    let (lo, hi) = (lo - pad, hi + pad);
    let span = if length > 0.0 { length } else { 1.0 };
    let px = |t: f32| x0 + t / span * w;
    let py = |v: f32| y0 + h - (v - lo) / (hi - lo) * h;
    for k in 0..=4 {
        let v = lo + (hi - lo) * k as f32 / 4.0;
        prims.push(Prim::Line(x0, py(v), x0 + w, py(v), GRID));
        prims.push(Prim::Text(x0 - 70.0, py(v) - 5.0, label(v), INK));
    }
    for k in 0..=5 {
        let t = span * k as f32 / 5.0;
        prims.push(Prim::Line(px(t), y0, px(t), y0 + h, GRID));
        prims.push(Prim::Text(px(t) - 12.0, y0 + h + 6.0, label(t), INK));
    }
    prims.push(Prim::Line(x0, y0, x0, y0 + h, INK));
    prims.push(Prim::Line(x0, y0 + h, x0 + w, y0 + h, INK));
    prims.push(Prim::Text(x0, y0 - 22.0, title.to_owned(), INK));
    let mut legend = x0 + w - 40.0 * names.len() as f32;
    for (c, name) in names.iter().enumerate() {
        let colour = COLOURS[c % COLOURS.len()];
        let points = times
            .iter()
            .zip(&values[c])
            .map(|(&t, &v)| (px(t), py(v)))
            .collect();
        prims.push(Prim::Poly(points, colour));
        for (t, v) in keys {
            prims.push(Prim::Dot(px(*t), py(v[c]), colour));
        }
        prims.push(Prim::Text(legend, y0 - 22.0, (*name).to_owned(), colour));
        legend += 40.0;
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

pub(crate) fn run(args: &PlotArgs) -> Result<(), Failure> {
    let svg = is_svg(&args.out)?;
    if args.scene {
        return run_scene(args, svg);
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
    let length = clip.length();
    let end = clip.end(a.mode);
    let steps = 600;
    let times: Vec<f32> = (0..=steps)
        .map(|k| length * k as f32 / steps as f32)
        .collect();
    let mut cursors = [0u32; 3];
    let samples: Vec<_> = times
        .iter()
        .map(|&t| sample_track(track, t, end, &mut cursors))
        .collect();

    let (width, height) = (1200.0f32, 960.0f32);
    let mut prims = vec![Prim::Text(
        20.0,
        14.0,
        format!(
            "{} / {} / node {}",
            args.file
                .file_name()
                .and_then(|f| f.to_str())
                .unwrap_or("?"),
            a.name,
            node_key
        ),
        INK,
    )];
    let mut y = 80.0;
    let panel_h = 210.0;
    let mut drawn = 0;
    let channels: [ChannelPlot<'_>; 3] = [
        (
            "translation",
            &["x", "y", "z"],
            track.translation().map(|c| c.times()),
            |s| s.translation.map(|v| v.to_array().to_vec()),
        ),
        (
            "rotation (quaternion)",
            &["x", "y", "z", "w"],
            track.rotation().map(|c| c.times()),
            |s| s.rotation.map(|q| q.to_array().to_vec()),
        ),
        (
            "scale",
            &["x", "y", "z"],
            track.scale().map(|c| c.times()),
            |s| s.scale.map(|v| v.to_array().to_vec()),
        ),
    ];
    for (title, names, key_times, extract) in channels {
        let Some(key_times) = key_times else { continue };
        let per_time: Vec<Vec<f32>> = samples.iter().filter_map(extract).collect();
        let values: Vec<Vec<f32>> = (0..names.len())
            .map(|c| per_time.iter().map(|v| v[c]).collect())
            .collect();
        let keys: Vec<(f32, Vec<f32>)> = key_times
            .iter()
            .filter_map(|&t| extract(&sample_track(track, t, end, &mut [0; 3])).map(|v| (t, v)))
            .collect();
        panel(
            &mut prims,
            title,
            names,
            &times,
            &values,
            &keys,
            length,
            (100.0, y, width - 140.0, panel_h),
        );
        y += panel_h + 80.0;
        drawn += 1;
    }
    if drawn == 0 {
        return Err(Failure::input(format!(
            "{}: the track for node `{node_key}` has no channel",
            args.file.display(),
        )));
    }
    render(&prims, (width, height), &args.out, svg)?;
    outln!("plot written to {}", args.out.display());
    Ok(())
}

/// Draws `prims` on a white `width × height` picture and writes it to
/// `out` as SVG or PNG.
fn render(
    prims: &[Prim],
    (width, height): (f32, f32),
    out: &Path,
    svg: bool,
) -> Result<(), Failure> {
    let write = |e: String| Failure::input(format!("cannot write the plot: {e}"));
    if svg {
        let mut doc = Svg::new(width as u32, height as u32, [255, 255, 255]);
        for p in prims {
            match p {
                Prim::Line(a, b, c, d, col) => doc.line(*a, *b, *c, *d, *col, 1.0),
                Prim::Poly(pts, col) => doc.polyline(pts, *col, 1.5),
                Prim::Dot(x, y, col) => doc.circle(*x, *y, 3.5, *col),
                Prim::Rect(x, y, w, h, col) => doc.rect(*x, *y, *w, *h, *col, 1.5),
                Prim::Text(x, y, s, col) => doc.text(*x, *y + 11.0, s, 13.0, *col),
                Prim::Small(x, y, s, col) => doc.text(*x, *y + 8.0, s, 10.0, *col),
            }
        }
        doc.write(out).map_err(write)
    } else {
        let mut canvas = Canvas::new(width as u32, height as u32, [255, 255, 255]);
        for p in prims {
            match p {
                Prim::Line(a, b, c, d, col) => canvas.line(*a, *b, *c, *d, *col, 1.0),
                Prim::Poly(pts, col) => {
                    for w in pts.windows(2) {
                        canvas.line(w[0].0, w[0].1, w[1].0, w[1].1, *col, 1.0);
                    }
                }
                Prim::Dot(x, y, col) => canvas.disc(*x, *y, 3.5, *col),
                Prim::Rect(x, y, w, h, col) => {
                    let (x1, y1) = (x + w, y + h);
                    canvas.line(*x, *y, x1, *y, *col, 1.0);
                    canvas.line(x1, *y, x1, y1, *col, 1.0);
                    canvas.line(x1, y1, *x, y1, *col, 1.0);
                    canvas.line(*x, y1, *x, *y, *col, 1.0);
                }
                Prim::Text(x, y, s, col) => canvas.text(*x as i64, *y as i64, s, 2, *col),
                Prim::Small(x, y, s, col) => canvas.text(*x as i64, *y as i64, s, 1, *col),
            }
        }
        canvas.write_png(out).map_err(write)
    }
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
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f32 * step).collect()
}

/// Colours of the scene plot.
const BONE: Rgb = [150, 150, 150];
const NODE: Rgb = [40, 40, 40];
const SHOWN: Rgb = [31, 119, 180];
const HIDDEN: Rgb = [230, 120, 20];

/// Most nodes whose names are written beside their dots.
const MAX_LABELS: usize = 16;

/// `plot --scene`: the posed scene from the front (x right, y up) and from
/// the top (x right, z down: looking down −y), side by side at one scale:
/// nodes as dots, bones as parent–child lines, objects' world boxes as
/// rectangles (visible and hidden ones in two colours), with a legend.
fn run_scene(args: &PlotArgs, svg: bool) -> Result<(), Failure> {
    let time = args.time.unwrap_or(0.0);
    if !time.is_finite() {
        return Err(Failure::usage(format!(
            "--time {time}: not a finite number"
        )));
    }
    let mut loaded = load(&args.file)?;
    let mut pose = Pose::new(&mut loaded, args.animation.as_deref(), &args.file)?;
    pose.at(&mut loaded, Playback::at(time), &args.file)?;
    let bounds = pose.bounds();
    let parents = loaded.parent_indices();
    let position = |e: hecs::Entity| {
        loaded
            .world
            .get::<&WorldTransform>(e)
            .map_or(Vec3::ZERO, |w| w.translation)
    };
    // (index, position) of every node; (box, visible) of every object with one.
    let nodes: Vec<(usize, Vec3)> = loaded
        .nodes
        .iter()
        .enumerate()
        .filter_map(|(i, e)| e.map(|e| (i, position(e))))
        .collect();
    let mut boxes: Vec<(Aabb, bool)> = Vec::new();
    let mut hidden_count = 0;
    let mut object_count = 0;
    for e in loaded.nodes.iter().flatten() {
        for o in loaded
            .world
            .node(*e)
            .map(|n| n.objects())
            .unwrap_or_default()
        {
            object_count += 1;
            let visible = loaded.world.get::<&Visible>(o).map_or(true, |v| v.0);
            if !visible {
                hidden_count += 1;
            }
            if let Some(b) = bounds.object_bounds(o) {
                boxes.push((b, visible));
            }
        }
    }
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for p in nodes
        .iter()
        .map(|n| n.1)
        .chain(boxes.iter().flat_map(|(b, _)| [b.min(), b.max()]))
    {
        if p.is_finite() {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (Vec3::splat(-1.0), Vec3::ONE);
    }
    let span = (hi - lo).max_element().max(1e-3);
    let pad = 0.08 * span;
    let (lo, hi) = (lo - Vec3::splat(pad), hi + Vec3::splat(pad));

    let (width, height) = (1400.0f32, 860.0f32);
    let (panel, top) = (600.0f32, 100.0f32);
    let lefts = [70.0f32, 70.0 + panel + 90.0];
    // One scale for both views, so that they compare; each view centred.
    let scale = panel / (hi - lo).max_element();
    let title = match &args.animation {
        Some(a) => format!(", animation {a} at t={}", label(time)),
        None => " at the rest pose".to_owned(),
    };
    let mut prims = vec![
        Prim::Text(
            20.0,
            14.0,
            format!(
                "{} / scene{title}",
                args.file
                    .file_name()
                    .and_then(|f| f.to_str())
                    .unwrap_or("?"),
            ),
            INK,
        ),
        Prim::Text(
            20.0,
            38.0,
            format!(
                "{} nodes, {object_count} objects ({hidden_count} hidden), after auto-tracking",
                nodes.len()
            ),
            INK,
        ),
    ];
    // Each view: (title, horizontal axis, vertical axis, vertical goes up).
    let views = [
        ("front view (x right, y up)", 0usize, 1usize, true),
        ("top view (x right, z down)", 0, 2, false),
    ];
    let mut labels: Vec<((i64, i64), f32, f32, String)> = Vec::new();
    for (&(view_title, h_axis, v_axis, up), &left) in views.iter().zip(&lefts) {
        // The world window the panel shows: centred on the content.
        let half = 0.5 * panel / scale;
        let (hc, vc) = (
            0.5 * (lo[h_axis] + hi[h_axis]),
            0.5 * (lo[v_axis] + hi[v_axis]),
        );
        let (h0, h1, v0, v1) = (hc - half, hc + half, vc - half, vc + half);
        let px = move |p: Vec3| left + (p[h_axis] - h0) * scale;
        let py = move |p: Vec3| {
            if up {
                top + (v1 - p[v_axis]) * scale
            } else {
                top + (p[v_axis] - v0) * scale
            }
        };
        prims.push(Prim::Text(left, top - 22.0, view_title.to_owned(), INK));
        let mut p = Vec3::ZERO;
        for h in ticks(h0, h1) {
            p[h_axis] = h;
            let x = px(p);
            prims.push(Prim::Line(x, top, x, top + panel, GRID));
            prims.push(Prim::Line(x, top + panel, x, top + panel + 5.0, INK));
            let text = label(h);
            let w = 6.0 * text.len() as f32;
            prims.push(Prim::Small(x - 0.5 * w, top + panel + 9.0, text, INK));
        }
        for v in ticks(v0, v1) {
            p[v_axis] = v;
            let y = py(p);
            prims.push(Prim::Line(left, y, left + panel, y, GRID));
            prims.push(Prim::Line(left - 5.0, y, left, y, INK));
            let text = label(v);
            let w = 6.0 * text.len() as f32;
            prims.push(Prim::Small(left - 9.0 - w, y - 3.0, text, INK));
        }
        prims.push(Prim::Rect(left, top, panel, panel, INK));
        let axis_names = ["x", "y", "z"];
        prims.push(Prim::Text(
            left + panel * 0.5 - 6.0,
            top + panel + 24.0,
            axis_names[h_axis].to_owned(),
            INK,
        ));
        prims.push(Prim::Text(
            left - 66.0,
            top + panel * 0.5 - 7.0,
            axis_names[v_axis].to_owned(),
            INK,
        ));
        for (b, visible) in &boxes {
            let (a, c) = (b.min(), b.max());
            let (x0, x1) = (px(a), px(c));
            let (y0, y1) = (py(a).min(py(c)), py(a).max(py(c)));
            let colour = if *visible { SHOWN } else { HIDDEN };
            prims.push(Prim::Rect(x0, y0, x1 - x0, y1 - y0, colour));
        }
        for &(i, p) in &nodes {
            if let Some(parent) = parents[i]
                && let Some(pe) = loaded.nodes[parent]
            {
                let q = position(pe);
                prims.push(Prim::Line(px(q), py(q), px(p), py(p), BONE));
            }
        }
        for &(i, p) in &nodes {
            let (x, y) = (px(p), py(p));
            prims.push(Prim::Dot(x, y, NODE));
            if nodes.len() <= MAX_LABELS {
                // Nodes drawn at the same place share one label.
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
    let mut labels: Vec<Prim> = labels
        .into_iter()
        .map(|(_, x, y, name)| Prim::Small(x + 6.0, y - 10.0, name, NODE))
        .collect();
    prims.append(&mut labels);
    // Legend.
    let y = top + panel + 60.0;
    let mut x = 70.0;
    prims.push(Prim::Dot(x + 6.0, y + 7.0, NODE));
    prims.push(Prim::Text(x + 18.0, y, "node".to_owned(), INK));
    x += 130.0;
    prims.push(Prim::Line(x, y + 7.0, x + 30.0, y + 7.0, BONE));
    prims.push(Prim::Text(
        x + 40.0,
        y,
        "bone (parent to child)".to_owned(),
        INK,
    ));
    x += 340.0;
    prims.push(Prim::Rect(x, y, 24.0, 14.0, SHOWN));
    prims.push(Prim::Text(
        x + 34.0,
        y,
        "visible object's world box".to_owned(),
        SHOWN,
    ));
    x += 380.0;
    prims.push(Prim::Rect(x, y, 24.0, 14.0, HIDDEN));
    prims.push(Prim::Text(
        x + 34.0,
        y,
        "hidden object's world box".to_owned(),
        HIDDEN,
    ));
    render(&prims, (width, height), &args.out, svg)?;
    outln!("plot written to {}", args.out.display());
    Ok(())
}
