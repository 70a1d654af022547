//! `hecs-scene plot`: a node's channels over a clip, as PNG or SVG.

use crate::Failure;
use crate::load::load;
use crate::raster::{Canvas, Rgb, Svg};
use hecs_scene::animation::{Track, TrackSample, sample_track};
use std::path::PathBuf;

pub(crate) struct PlotArgs {
    pub(crate) file: PathBuf,
    pub(crate) animation: String,
    pub(crate) node: String,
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
    /// Text at its top-left corner, pixel-font scale.
    Text(f32, f32, String, Rgb),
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

pub(crate) fn run(args: &PlotArgs) -> Result<(), Failure> {
    let ext = args
        .out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let svg = match ext.as_deref() {
        Some("svg") => true,
        Some("png") => false,
        _ => {
            return Err(Failure::usage(format!(
                "--out {}: the picture must end in .png or .svg",
                args.out.display()
            )));
        }
    };
    let loaded = load(&args.file)?;
    let a = &loaded.animations[loaded.find_animation(&args.animation, &args.file)?];
    let node = loaded.find_node(&args.node, &args.file)?;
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
                "{}: animation `{}` has no track for node `{}`",
                args.file.display(),
                a.name,
                args.node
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
            args.node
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
            "{}: the track for node `{}` has no channel",
            args.file.display(),
            args.node
        )));
    }
    let write = |e: String| Failure::input(format!("cannot write the plot: {e}"));
    if svg {
        let mut doc = Svg::new(width as u32, height as u32, [255, 255, 255]);
        for p in &prims {
            match p {
                Prim::Line(a, b, c, d, col) => doc.line(*a, *b, *c, *d, *col, 1.0),
                Prim::Poly(pts, col) => doc.polyline(pts, *col, 1.5),
                Prim::Dot(x, y, col) => doc.circle(*x, *y, 3.5, *col),
                Prim::Text(x, y, s, col) => doc.text(*x, *y + 11.0, s, 13.0, *col),
            }
        }
        doc.write(&args.out).map_err(write)?;
    } else {
        let mut canvas = Canvas::new(width as u32, height as u32, [255, 255, 255]);
        for p in &prims {
            match p {
                Prim::Line(a, b, c, d, col) => canvas.line(*a, *b, *c, *d, *col, 1.0),
                Prim::Poly(pts, col) => {
                    for w in pts.windows(2) {
                        canvas.line(w[0].0, w[0].1, w[1].0, w[1].1, *col, 1.0);
                    }
                }
                Prim::Dot(x, y, col) => canvas.disc(*x, *y, 3.5, *col),
                Prim::Text(x, y, s, col) => canvas.text(*x as i64, *y as i64, s, 2, *col),
            }
        }
        canvas.write_png(&args.out).map_err(write)?;
    }
    println!("plot written to {}", args.out.display());
    Ok(())
}
