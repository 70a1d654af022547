//! Turns serde_json's line and column into a [`Place`]: which node, object,
//! animation, track, keyframe and field the parser was in when it stopped.
//!
//! serde_json reports only a position; scanning the text up to it with a
//! tiny tokenizer (strings, brackets, commas) recovers the path of keys and
//! indices. The text before a parse error is a valid JSON prefix, so the
//! scan is exact there; on anything else it still never panics.

use super::error::Place;
use serde_json::Value;

/// Where an object of the format sits.
#[derive(Clone, Copy, PartialEq)]
enum Ctx {
    Top,
    Node,
    Animation,
    Track,
    Keyframe,
    /// A channel object of a track (`"translation": {...}`).
    Channel,
    /// A marker object of an animation.
    Marker,
    /// An object of a node's `objects`.
    Object,
    /// The `bounds` object of an object.
    Bounds,
    /// The `auto_track` object of a node.
    AutoTrack,
}

/// Whether `key` of an object in `ctx` holds an object of the format (not
/// an array): a track's channels, a node's initial state and auto-tracking,
/// an object's box.
fn holds_object(ctx: Ctx, key: &str) -> bool {
    matches!(
        (ctx, key),
        (Ctx::Track, "translation" | "rotation" | "scale")
            | (Ctx::Node, "initial" | "auto_track")
            | (Ctx::Object, "bounds")
    )
}

/// The object of the format under `key` of an object in `ctx`, if it is
/// one whose keys are named after it (`translation.times`,
/// `objects.bounds.min`, `auto_track.target`).
fn inner_ctx(ctx: Ctx, key: &str) -> Option<Ctx> {
    match (ctx, key) {
        (Ctx::Track, "translation" | "rotation" | "scale") => Some(Ctx::Channel),
        (Ctx::Object, "bounds") => Some(Ctx::Bounds),
        (Ctx::Node, "auto_track") => Some(Ctx::AutoTrack),
        _ => None,
    }
}

/// The objects in the list under `key` of an object in `ctx`, if that is
/// one of the format's lists.
fn child_ctx(ctx: Ctx, key: &str) -> Option<Ctx> {
    match (ctx, key) {
        (Ctx::Top, "nodes") => Some(Ctx::Node),
        (Ctx::Top, "animations") => Some(Ctx::Animation),
        (Ctx::Animation, "tracks") => Some(Ctx::Track),
        (Ctx::Track, "keyframes") => Some(Ctx::Keyframe),
        (Ctx::Animation, "markers") => Some(Ctx::Marker),
        (Ctx::Node, "objects") => Some(Ctx::Object),
        _ => None,
    }
}

/// One open container at the cut point.
enum Frame {
    Object {
        /// Which object of the format it is (`None`: a value of a field).
        ctx: Option<Ctx>,
        /// The key whose value is being read, once read.
        key: Option<String>,
        /// Whether the next string is a key.
        want_key: bool,
        /// The string value of its `"name"` or `"node"` key, if already met.
        label: Option<String>,
    },
    Array {
        /// Which objects it lists (`None`: a value such as a translation).
        elements: Option<Ctx>,
        /// The element being read.
        index: usize,
        /// The label of that element once it has been closed (an error
        /// at its closing brace, such as a missing field, still names it).
        label: Option<String>,
    },
}

/// The byte offset serde_json means by `line` (1-based) and `column` (the
/// bytes of that line it has read or peeked).
fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let bytes = text.as_bytes();
    let mut start = 0;
    for _ in 1..line {
        match bytes[start..].iter().position(|&b| b == b'\n') {
            Some(n) => start += n + 1,
            None => break,
        }
    }
    start.saturating_add(column).min(bytes.len())
}

/// serde_json's line and column of the byte at `offset`.
fn line_column_of(text: &str, offset: usize) -> (usize, usize) {
    let before = &text.as_bytes()[..offset.min(text.len())];
    let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
    let start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |n| n + 1);
    (line, offset + 1 - start)
}

/// Decodes a JSON string token (quotes included, maybe cut short).
fn decode(token: &[u8]) -> String {
    let inner = token.strip_prefix(b"\"").unwrap_or(token);
    let inner = inner.strip_suffix(b"\"").unwrap_or(inner);
    if inner.contains(&b'\\')
        && let Ok(s) = serde_json::from_slice::<String>(token)
    {
        return s;
    }
    String::from_utf8_lossy(inner).into_owned()
}

/// What a scan found.
struct Scan {
    /// The containers still open at the end.
    frames: Vec<Frame>,
    /// The offset of the first container of a kind serde accepts but the
    /// format does not have, and what the format has there: an array for
    /// an object (serde reads a struct from its fields in order) or an
    /// object for an enum name (serde reads `{"linear": null}`).
    misplaced: Option<(usize, &'static str)>,
}

/// Scans `bytes` (a JSON text or a prefix of one).
fn scan(bytes: &[u8]) -> Scan {
    let mut stack: Vec<Frame> = Vec::new();
    let mut misplaced = None;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'{' => {
                let ctx = match stack.last() {
                    None => Some(Ctx::Top),
                    Some(Frame::Array { elements, .. }) => *elements,
                    Some(Frame::Object { ctx, key, .. }) => {
                        let enum_field = matches!(
                            key.as_deref(),
                            Some(
                                "interpolation"
                                    | "rotation_interpolation"
                                    | "mode"
                                    | "after_last_key"
                            )
                        );
                        let in_enum_holder =
                            matches!(ctx, Some(Ctx::Animation | Ctx::Track | Ctx::Channel));
                        if in_enum_holder && enum_field {
                            misplaced.get_or_insert((i, "invalid type: object, expected a string"));
                        }
                        ctx.zip(key.as_deref()).and_then(|(c, k)| inner_ctx(c, k))
                    }
                };
                stack.push(Frame::Object {
                    ctx,
                    key: None,
                    want_key: true,
                    label: None,
                });
            }
            b'[' => {
                let elements = match stack.last() {
                    None
                    | Some(Frame::Array {
                        elements: Some(_), ..
                    }) => {
                        misplaced.get_or_insert((i, "invalid type: array, expected an object"));
                        None
                    }
                    Some(Frame::Array { elements: None, .. }) => None,
                    Some(Frame::Object { ctx, key, .. }) => {
                        let pair = ctx.zip(key.as_deref());
                        if pair.is_some_and(|(c, k)| holds_object(c, k)) {
                            misplaced.get_or_insert((i, "invalid type: array, expected an object"));
                        }
                        pair.and_then(|(c, k)| child_ctx(c, k))
                    }
                };
                stack.push(Frame::Array {
                    elements,
                    index: 0,
                    label: None,
                });
            }
            b'}' | b']' => {
                let closed = stack.pop();
                if let (Some(Frame::Object { label, .. }), Some(Frame::Array { label: slot, .. })) =
                    (closed, stack.last_mut())
                {
                    *slot = label;
                }
            }
            b',' => match stack.last_mut() {
                Some(Frame::Object { key, want_key, .. }) => {
                    *key = None;
                    *want_key = true;
                }
                Some(Frame::Array { index, label, .. }) => {
                    *index += 1;
                    *label = None;
                }
                None => {}
            },
            b'"' => {
                let start = i;
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                let end = (i + 1).min(bytes.len());
                if let Some(Frame::Object {
                    key,
                    want_key,
                    label,
                    ..
                }) = stack.last_mut()
                {
                    if *want_key {
                        *key = Some(decode(&bytes[start..end]));
                        *want_key = false;
                    } else if matches!(key.as_deref(), Some("name" | "node")) {
                        *label = Some(decode(&bytes[start..end]));
                    }
                }
            }
            _ => {}
        }
        i += 1;
    }
    Scan {
        frames: stack,
        misplaced,
    }
}

/// The place of the open containers `frames`.
fn place_of(frames: &[Frame]) -> Place {
    let mut place = Place::default();
    for (k, frame) in frames.iter().enumerate() {
        match frame {
            Frame::Array {
                elements: Some(ctx),
                index,
                label: closed,
            } => {
                let label = match frames.get(k + 1) {
                    Some(Frame::Object { label, .. }) => label.clone(),
                    _ => closed.clone(),
                };
                match ctx {
                    Ctx::Node => place.node = Some((*index, label)),
                    Ctx::Object => place.object = Some((*index, label)),
                    Ctx::Animation => place.animation = Some((*index, label)),
                    Ctx::Track => place.track = Some((*index, label)),
                    Ctx::Keyframe => place.keyframe = Some(*index),
                    // `Place` has no marker part: name the list.
                    Ctx::Marker => {
                        place.field = Some("markers".to_owned());
                        break;
                    }
                    Ctx::Top | Ctx::Channel | Ctx::Bounds | Ctx::AutoTrack => {}
                }
            }
            Frame::Object {
                ctx: Some(ctx),
                key: Some(key),
                ..
            } => {
                let is_list = matches!(
                    frames.get(k + 1),
                    Some(Frame::Array {
                        elements: Some(_),
                        ..
                    })
                );
                // A key inside a channel, box or auto-tracking object is
                // named after it: `translation.times`, `auto_track.target`.
                let inner = match frames.get(k + 1) {
                    Some(Frame::Object {
                        ctx: Some(Ctx::Channel | Ctx::Bounds | Ctx::AutoTrack),
                        key: Some(inner),
                        ..
                    }) => Some(inner),
                    _ => None,
                };
                // An object's fields are a path below the node.
                let prefix = if *ctx == Ctx::Object { "objects." } else { "" };
                if !is_list {
                    place.field = Some(match inner {
                        Some(inner) => format!("{prefix}{key}.{inner}"),
                        None => format!("{prefix}{key}"),
                    });
                    break;
                }
            }
            _ => break,
        }
    }
    place
}

/// The place of the parser at `line`, `column` of `text` (without the
/// line and column themselves).
pub(super) fn place_at(text: &str, line: usize, column: usize) -> Place {
    let cut = offset_of(text, line, column);
    place_of(&scan(&text.as_bytes()[..cut]).frames)
}

/// The place (with line and column) of the first value of a type serde
/// accepts where the format does not: an array for an object (a node, an
/// attached object or its box, an auto-tracking, an animation, track,
/// keyframe or the whole file), or an object for an enum name; and serde's
/// style of message for it.
pub(super) fn misplaced_container(text: &str) -> Option<(Place, &'static str)> {
    let (offset, message) = scan(text.as_bytes()).misplaced?;
    let mut place = place_of(&scan(&text.as_bytes()[..=offset]).frames);
    place.line_column = Some(line_column_of(text, offset));
    Some((place, message))
}

/// Fills in the names the scan had not met yet (a `"name"` after the
/// error), from the parsed document.
pub(super) fn fill_names(place: &mut Place, doc: &Value) {
    if let Some((i, name)) = &mut place.node {
        let node = &doc["nodes"][*i];
        if name.is_none() {
            *name = node["name"].as_str().map(str::to_owned);
        }
        if let Some((k, object @ None)) = &mut place.object {
            *object = node["objects"][*k]["name"].as_str().map(str::to_owned);
        }
    }
    let Some((a, name)) = &mut place.animation else {
        return;
    };
    let animation = &doc["animations"][*a];
    if name.is_none() {
        *name = animation["name"].as_str().map(str::to_owned);
    }
    if let Some((t, node @ None)) = &mut place.track {
        *node = animation["tracks"][*t]["node"].as_str().map(str::to_owned);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(text: &str, marker: &str) -> Place {
        let offset = text.find(marker).unwrap() + marker.len();
        let line = text[..offset].matches('\n').count() + 1;
        let column = offset - text[..offset].rfind('\n').map_or(0, |n| n + 1);
        place_at(text, line, column)
    }

    #[test]
    fn scan_finds_node_animation_track_keyframe_and_field() {
        let text = "{\"nodes\": [{\"name\": \"a\"}, {\"name\": \"b\", \"scale\": [1, 2,\n 3]}],\n \"animations\": [{\"name\": \"w\", \"tracks\": [{\"node\": \"a\", \"keyframes\": [{\"time\": 0}, {\"time\": 1, \"rotation\": [0, 0";
        let p = at(text, "[1, 2");
        assert_eq!(p.node, Some((1, Some("b".into()))));
        assert_eq!(p.field.as_deref(), Some("scale"));
        let p = at(text, "\"rotation\": [0, 0");
        assert_eq!(p.animation, Some((0, Some("w".into()))));
        assert_eq!(p.track, Some((0, Some("a".into()))));
        assert_eq!(p.keyframe, Some(1));
        assert_eq!(p.field.as_deref(), Some("rotation"));
        assert_eq!(p.node, None);
    }
}
