//! Pictures: a list of shapes, drawn anti-aliased by tiny-skia into a PNG
//! or the frames of a GIF, or written as SVG. Text is set in DejaVu Sans,
//! shipped in `assets/fonts` with its licence and built into the binary
//! (no system font is read): ab_glyph gives each glyph's outline, which
//! tiny-skia fills like any other path, so text is anti-aliased, kerned
//! and can turn (vertical axis titles).

use ab_glyph::{Font, FontRef, GlyphId, OutlineCurve, PxScale, ScaleFont};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::OnceLock;
use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform,
};

/// An RGB colour.
pub(crate) type Rgb = [u8; 3];

/// The font's bytes (assets/fonts/DejaVuSans.ttf, Bitstream Vera licence:
/// assets/fonts/DejaVuSans-LICENSE.txt).
const FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// The font family SVG output names (the same font, when installed).
const SVG_FONT: &str = "DejaVu Sans, Verdana, sans-serif";

fn font() -> Result<&'static FontRef<'static>, String> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
        .ok_or_else(|| "the built-in font (DejaVu Sans) cannot be read".to_owned())
}

/// Where a text's anchor point is: at its start, middle or end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Anchor {
    Start,
    Middle,
    End,
}

#[derive(Clone, Debug)]
enum Shape {
    Polyline {
        points: Vec<(f32, f32)>,
        colour: Rgb,
        width: f32,
    },
    Circle {
        x: f32,
        y: f32,
        r: f32,
        colour: Rgb,
    },
    Rect {
        x: f32,
        y: f32,
        w: f32,
        h: f32,
        colour: Rgb,
        /// The outline's width.
        width: f32,
    },
    /// Text on its baseline at `(x, y)`; `vertical` turns it a quarter
    /// turn anticlockwise about that point (read bottom to top).
    Text {
        x: f32,
        y: f32,
        text: String,
        size: f32,
        colour: Rgb,
        anchor: Anchor,
        vertical: bool,
    },
}

/// A picture: its size, background and shapes, in drawing order.
#[derive(Clone, Debug)]
pub(crate) struct Picture {
    pub(crate) width: u32,
    pub(crate) height: u32,
    background: Rgb,
    shapes: Vec<Shape>,
}

/// Lays out `text` at `size` pixels: calls `glyph` with each glyph and
/// its pen position (kerning included) and returns the advance of the
/// whole text.
fn layout(
    font: &FontRef<'static>,
    text: &str,
    size: f32,
    mut glyph: impl FnMut(GlyphId, f32),
) -> f32 {
    let scaled = font.as_scaled(PxScale::from(size));
    let mut pen = 0.0;
    let mut previous = None;
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = previous {
            pen += scaled.kern(p, id);
        }
        glyph(id, pen);
        pen += scaled.h_advance(id);
        previous = Some(id);
    }
    pen
}

/// The width of `text` set at `size` pixels (0 if the font cannot be
/// read; drawing then reports that).
pub(crate) fn text_width(text: &str, size: f32) -> f32 {
    font().map_or(0.0, |font| layout(font, text, size, |_, _| {}))
}

impl Picture {
    pub(crate) fn new(width: u32, height: u32, background: Rgb) -> Self {
        Self {
            width,
            height,
            background,
            shapes: Vec::new(),
        }
    }

    pub(crate) fn line(&mut self, a: (f32, f32), b: (f32, f32), colour: Rgb, width: f32) {
        self.polyline(vec![a, b], colour, width);
    }

    pub(crate) fn polyline(&mut self, points: Vec<(f32, f32)>, colour: Rgb, width: f32) {
        let finite = points.iter().all(|p| p.0.is_finite() && p.1.is_finite());
        if finite && points.len() >= 2 {
            self.shapes.push(Shape::Polyline {
                points,
                colour,
                width,
            });
        }
    }

    pub(crate) fn circle(&mut self, x: f32, y: f32, r: f32, colour: Rgb) {
        if x.is_finite() && y.is_finite() && r > 0.0 {
            self.shapes.push(Shape::Circle { x, y, r, colour });
        }
    }

    /// A rectangle's outline, `width` wide.
    pub(crate) fn rect(&mut self, (x, y, w, h): (f32, f32, f32, f32), colour: Rgb, width: f32) {
        if [x, y, w, h].iter().all(|v| v.is_finite()) && w >= 0.0 && h >= 0.0 {
            self.shapes.push(Shape::Rect {
                x,
                y,
                w,
                h,
                colour,
                width,
            });
        }
    }

    /// Text on its baseline at `(x, y)`.
    pub(crate) fn text(
        &mut self,
        (x, y): (f32, f32),
        text: &str,
        size: f32,
        colour: Rgb,
        anchor: Anchor,
    ) {
        self.push_text((x, y), text, size, colour, anchor, false);
    }

    /// Text read bottom to top, its baseline through `(x, y)`.
    pub(crate) fn vertical_text(&mut self, (x, y): (f32, f32), text: &str, size: f32, colour: Rgb) {
        self.push_text((x, y), text, size, colour, Anchor::Middle, true);
    }

    fn push_text(
        &mut self,
        (x, y): (f32, f32),
        text: &str,
        size: f32,
        colour: Rgb,
        anchor: Anchor,
        vertical: bool,
    ) {
        if x.is_finite() && y.is_finite() && !text.is_empty() {
            self.shapes.push(Shape::Text {
                x,
                y,
                text: text.to_owned(),
                size,
                colour,
                anchor,
                vertical,
            });
        }
    }

    /// Writes the picture to `path`, atomically, as SVG or PNG by its
    /// extension (the callers check it).
    pub(crate) fn write(&self, path: &Path) -> Result<(), String> {
        let svg = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
        let bytes = if svg {
            self.svg().into_bytes()
        } else {
            self.png()?
        };
        hecs_scene::file::write_atomically(path, &bytes)
            .map_err(|e| format!("{}: cannot write: {e}", path.display()))
    }

    pub(crate) fn png(&self) -> Result<Vec<u8>, String> {
        self.pixmap()?
            .encode_png()
            .map_err(|e| format!("cannot encode the PNG: {e}"))
    }

    /// The picture drawn.
    pub(crate) fn pixmap(&self) -> Result<Pixmap, String> {
        let mut pixmap = Pixmap::new(self.width, self.height)
            .ok_or_else(|| format!("a {}×{} picture cannot be made", self.width, self.height))?;
        let [r, g, b] = self.background;
        pixmap.fill(Color::from_rgba8(r, g, b, 255));
        for shape in &self.shapes {
            draw(&mut pixmap, shape)?;
        }
        Ok(pixmap)
    }

    /// The picture as an SVG document.
    pub(crate) fn svg(&self) -> String {
        let (w, h) = (self.width, self.height);
        let mut out = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n\
             <rect width=\"100%\" height=\"100%\" fill=\"{}\"/>\n",
            hex(self.background)
        );
        for shape in &self.shapes {
            svg_shape(&mut out, shape);
        }
        out.push_str("</svg>\n");
        out
    }
}

fn paint(colour: Rgb) -> Paint<'static> {
    let mut paint = Paint::default();
    let [r, g, b] = colour;
    paint.set_color_rgba8(r, g, b, 255);
    paint.anti_alias = true;
    paint
}

fn stroke(width: f32) -> Stroke {
    Stroke {
        width,
        line_cap: LineCap::Round,
        line_join: LineJoin::Round,
        ..Stroke::default()
    }
}

fn draw(pixmap: &mut Pixmap, shape: &Shape) -> Result<(), String> {
    let id = Transform::identity();
    match shape {
        Shape::Polyline {
            points,
            colour,
            width,
        } => {
            let mut pb = PathBuilder::new();
            pb.move_to(points[0].0, points[0].1);
            for p in &points[1..] {
                pb.line_to(p.0, p.1);
            }
            if let Some(path) = pb.finish() {
                pixmap.stroke_path(&path, &paint(*colour), &stroke(*width), id, None);
            }
        }
        Shape::Circle { x, y, r, colour } => {
            if let Some(path) = PathBuilder::from_circle(*x, *y, *r) {
                pixmap.fill_path(&path, &paint(*colour), FillRule::Winding, id, None);
            }
        }
        Shape::Rect {
            x,
            y,
            w,
            h,
            colour,
            width,
        } => {
            if let Some(rect) = Rect::from_xywh(*x, *y, w.max(0.01), h.max(0.01)) {
                let path = PathBuilder::from_rect(rect);
                pixmap.stroke_path(&path, &paint(*colour), &stroke(*width), id, None);
            }
        }
        Shape::Text {
            x,
            y,
            text,
            size,
            colour,
            anchor,
            vertical,
        } => {
            let start = match anchor {
                Anchor::Start => 0.0,
                Anchor::Middle => -0.5 * text_width(text, *size),
                Anchor::End => -text_width(text, *size),
            };
            if let Some(path) = text_path(text, *size, start)? {
                let mut at = Transform::from_translate(*x, *y);
                if *vertical {
                    at = at.pre_rotate(-90.0);
                }
                pixmap.fill_path(&path, &paint(*colour), FillRule::Winding, at, None);
            }
        }
    }
    Ok(())
}

/// The outlines of `text` set at `size` pixels, its baseline on `y = 0`
/// from `x = start`.
fn text_path(text: &str, size: f32, start: f32) -> Result<Option<tiny_skia::Path>, String> {
    let font = font()?;
    let scaled = font.as_scaled(PxScale::from(size));
    let (sx, sy) = (scaled.h_scale_factor(), scaled.v_scale_factor());
    let mut pb = PathBuilder::new();
    layout(font, text, size, |id, pen| {
        if let Some(outline) = font.outline(id) {
            let at = |p: ab_glyph::Point| (start + pen + p.x * sx, -p.y * sy);
            outline_to_path(&mut pb, &outline.curves, at);
        }
    });
    Ok(pb.finish())
}

/// Appends a glyph's outline curves to `pb`, each contour closed, with
/// `at` placing the font's points.
fn outline_to_path(
    pb: &mut PathBuilder,
    curves: &[OutlineCurve],
    at: impl Fn(ab_glyph::Point) -> (f32, f32),
) {
    let mut last: Option<(f32, f32)> = None;
    for curve in curves {
        let (first, end) = match *curve {
            OutlineCurve::Line(a, b)
            | OutlineCurve::Quad(a, _, b)
            | OutlineCurve::Cubic(a, _, _, b) => (at(a), at(b)),
        };
        if last != Some(first) {
            if last.is_some() {
                pb.close();
            }
            pb.move_to(first.0, first.1);
        }
        match *curve {
            OutlineCurve::Line(..) => pb.line_to(end.0, end.1),
            OutlineCurve::Quad(_, b, _) => {
                let b = at(b);
                pb.quad_to(b.0, b.1, end.0, end.1);
            }
            OutlineCurve::Cubic(_, b, c, _) => {
                let (b, c) = (at(b), at(c));
                pb.cubic_to(b.0, b.1, c.0, c.1, end.0, end.1);
            }
        }
        last = Some(end);
    }
    if last.is_some() {
        pb.close();
    }
}

fn hex([r, g, b]: Rgb) -> String {
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// `text` as SVG text content: `&`, `<` and `>` escaped, and what XML 1.0
/// cannot hold (control characters but tab, line feed and carriage return;
/// U+FFFE, U+FFFF) shown as U+FFFD.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if c < ' ' || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

fn svg_shape(out: &mut String, shape: &Shape) {
    // Writing to a String cannot fail.
    let _ = match shape {
        Shape::Polyline {
            points,
            colour,
            width,
        } => {
            let mut pts = String::new();
            for (x, y) in points {
                let _ = write!(pts, "{x:.1},{y:.1} ");
            }
            writeln!(
                out,
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{width}\" stroke-linecap=\"round\" stroke-linejoin=\"round\"/>",
                pts.trim_end(),
                hex(*colour)
            )
        }
        Shape::Circle { x, y, r, colour } => writeln!(
            out,
            "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{r}\" fill=\"{}\"/>",
            hex(*colour)
        ),
        Shape::Rect {
            x,
            y,
            w,
            h,
            colour,
            width,
        } => writeln!(
            out,
            "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{w:.1}\" height=\"{h:.1}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{width}\"/>",
            hex(*colour)
        ),
        Shape::Text {
            x,
            y,
            text,
            size,
            colour,
            anchor,
            vertical,
        } => {
            let anchor = match anchor {
                Anchor::Start => "start",
                Anchor::Middle => "middle",
                Anchor::End => "end",
            };
            let turn = if *vertical {
                format!(" transform=\"rotate(-90 {x:.1} {y:.1})\"")
            } else {
                String::new()
            };
            writeln!(
                out,
                "<text x=\"{x:.1}\" y=\"{y:.1}\" font-family=\"{SVG_FONT}\" font-size=\"{size}\" text-anchor=\"{anchor}\" fill=\"{}\"{turn}>{}</text>",
                hex(*colour),
                escape(text)
            )
        }
    };
}

/// Whether `path` names a GIF (the extension `--gif` asks for).
pub(crate) fn is_gif(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"))
}

/// Writes `frames` (all of one size) as a looping GIF, `delay` hundredths
/// of a second each, atomically.
pub(crate) fn write_gif(frames: &[Picture], delay: u16, path: &Path) -> Result<(), String> {
    let Some(first) = frames.first() else {
        return Err("a GIF needs at least one frame".to_owned());
    };
    let size =
        |v: u32| u16::try_from(v).map_err(|_| format!("a GIF cannot be {v} pixels wide or high"));
    let (w, h) = (size(first.width)?, size(first.height)?);
    if frames
        .iter()
        .any(|f| (f.width, f.height) != (first.width, first.height))
    {
        return Err("the frames of a GIF must have one size".to_owned());
    }
    let mut bytes = Vec::new();
    {
        let gif_error = |e: gif::EncodingError| format!("cannot encode the GIF: {e}");
        let mut encoder = gif::Encoder::new(&mut bytes, w, h, &[]).map_err(gif_error)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(gif_error)?;
        for picture in frames {
            let mut rgba = picture.pixmap()?.take();
            let mut frame = gif::Frame::from_rgba_speed(w, h, &mut rgba, 10);
            frame.delay = delay;
            encoder.write_frame(&frame).map_err(gif_error)?;
        }
    }
    hecs_scene::file::write_atomically(path, &bytes)
        .map_err(|e| format!("{}: cannot write: {e}", path.display()))
}
