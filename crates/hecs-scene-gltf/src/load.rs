//! The container: `.glb` chunks, the JSON document and its buffers.
//!
//! The `gltf` crate is used for the JSON schema and its validation only;
//! the `.glb` framing, URIs and buffers are handled here, with every length
//! checked, because a file must never make the importer panic.

use crate::error::GltfErrorKind;
use gltf::json;
use std::borrow::Cow;
use std::path::Path;

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: &[u8; 4] = b"JSON";
const CHUNK_BIN: &[u8; 4] = b"BIN\0";

/// A parsed, validated document and the `.glb` BIN chunk, if any.
pub(crate) struct Document<'a> {
    pub(crate) root: json::Root,
    /// `Some` for a `.glb` (its BIN chunk, when it has one).
    pub(crate) glb_bin: Option<Option<&'a [u8]>>,
}

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits a `.glb` into its JSON chunk and optional BIN chunk.
fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), GltfErrorKind> {
    let available = bytes.len() as u64;
    let truncated = |part, needed: u64| GltfErrorKind::TruncatedGlb {
        part,
        needed,
        available,
    };
    let (Some(version), Some(length)) = (u32_at(bytes, 4), u32_at(bytes, 8)) else {
        return Err(truncated("header", 12));
    };
    if version != 2 {
        return Err(GltfErrorKind::UnsupportedGlbVersion(version));
    }
    let length = u64::from(length);
    if length < 12 {
        return Err(GltfErrorKind::InvalidGlb(format!(
            "the header declares a total length of {length} bytes, shorter than the header itself"
        )));
    }
    if length > available {
        return Err(truncated("file", length));
    }
    // `length <= bytes.len()`, so it fits a usize; bytes past it are ignored.
    let data = &bytes[..length as usize];

    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    let mut index = 0usize;
    while at < data.len() {
        let (Some(chunk_len), Some(kind)) = (u32_at(data, at), data.get(at + 4..at + 8)) else {
            return Err(truncated("chunk header", at as u64 + 8));
        };
        let start = at + 8;
        let end = start as u64 + u64::from(chunk_len);
        let part = match kind {
            k if k == CHUNK_JSON => "JSON chunk",
            k if k == CHUNK_BIN => "BIN chunk",
            _ => "chunk",
        };
        if end > data.len() as u64 {
            return Err(truncated(part, end));
        }
        let body = &data[start..end as usize];
        match (index, kind) {
            (0, k) if k == CHUNK_JSON => json = Some(body),
            (0, k) => {
                return Err(GltfErrorKind::InvalidGlb(format!(
                    "the first chunk is {k:02x?}, not `JSON`"
                )));
            }
            (1, k) if k == CHUNK_BIN => bin = Some(body),
            (_, k) if k == CHUNK_JSON || k == CHUNK_BIN => {
                return Err(GltfErrorKind::InvalidGlb(format!(
                    "chunk {index} is a second `{}` chunk (only one JSON chunk, then at most one BIN chunk, are allowed)",
                    String::from_utf8_lossy(k).trim_end_matches('\0')
                )));
            }
            // Chunks of unknown types must be ignored (glTF 2.0 §4.4.3.1).
            _ => {}
        }
        index += 1;
        // Chunks are 4-byte aligned; a last chunk without padding is accepted.
        at = usize::try_from(end.next_multiple_of(4)).unwrap_or(usize::MAX);
    }
    match json {
        Some(json) => Ok((json, bin)),
        None => Err(truncated("JSON chunk", 20)),
    }
}

/// The glTF 2.0 schema says nothing the `gltf` crate's validation would
/// index unchecked, except mesh `POSITION` accessors (its validation hook
/// indexes `accessors[i]` directly). Check those first.
fn precheck(root: &json::Root) -> Result<(), GltfErrorKind> {
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            for (semantic, index) in &primitive.attributes {
                if index.value() >= root.accessors.len() {
                    return Err(GltfErrorKind::IndexOutOfRange {
                        what: format!(
                            "mesh {m}, primitive {p}, attribute {}: accessor",
                            semantic.to_string()
                        ),
                        index: index.value(),
                        len: root.accessors.len(),
                    });
                }
            }
        }
    }
    Ok(())
}

/// Parses `.glb` or `.gltf` bytes and validates the document.
pub(crate) fn parse(bytes: &[u8]) -> Result<Document<'_>, GltfErrorKind> {
    let (json_bytes, glb_bin) = if bytes.starts_with(GLB_MAGIC) {
        let (json, bin) = split_glb(bytes)?;
        (json, Some(bin))
    } else {
        let text = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
        let first = text.iter().copied().find(|b| !b.is_ascii_whitespace());
        if first != Some(b'{') {
            if GLB_MAGIC.starts_with(bytes) && !bytes.is_empty() {
                return Err(GltfErrorKind::TruncatedGlb {
                    part: "header",
                    needed: 12,
                    available: bytes.len() as u64,
                });
            }
            return Err(GltfErrorKind::BadMagic {
                found: bytes.iter().take(4).copied().collect(),
            });
        }
        (text, None)
    };
    let root: json::Root = json::deserialize::from_slice(json_bytes)
        .map_err(|e| GltfErrorKind::Json(e.to_string()))?;
    precheck(&root)?;
    let document = gltf::Document::from_json(root).map_err(|e| match e {
        gltf::Error::Validation(errors) => {
            let list: Vec<String> = errors
                .iter()
                .take(8)
                .map(|(path, error)| format!("{path}: {error}"))
                .collect();
            let more = errors.len().saturating_sub(list.len());
            let mut reason = list.join("; ");
            if more > 0 {
                reason.push_str(&format!("; and {more} more"));
            }
            GltfErrorKind::Invalid(reason)
        }
        other => GltfErrorKind::Invalid(other.to_string()),
    })?;
    Ok(Document {
        root: document.into_json(),
        glb_bin,
    })
}

/// The document's buffers, read when first needed.
pub(crate) struct Buffers<'a> {
    base_dir: Option<&'a Path>,
    /// External buffers must resolve inside this folder (`None`: `base_dir`).
    allowed_root: Option<&'a Path>,
    glb_bin: Option<Option<&'a [u8]>>,
    data: Vec<Option<Cow<'a, [u8]>>>,
    budget: Budget,
}

/// How many bytes an import may still decode accessor data into
/// ([`ImportOptions::max_decoded_bytes`](crate::ImportOptions::max_decoded_bytes)).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Budget {
    total: u64,
    used: u64,
    /// The default budget grows with each external buffer read.
    grows: bool,
}

impl Budget {
    /// The budget `max` (`None`: the default for a file of `file_bytes`).
    pub(crate) fn new(max: Option<u64>, file_bytes: usize) -> Self {
        match max {
            Some(total) => Self {
                total,
                used: 0,
                grows: false,
            },
            None => Self {
                total: share(file_bytes).max(crate::MIN_DEFAULT_DECODED_BYTES),
                used: 0,
                grows: true,
            },
        }
    }

    /// Takes `bytes` for accessor `accessor`, or refuses past the budget.
    pub(crate) fn take(&mut self, accessor: usize, bytes: u64) -> Result<(), GltfErrorKind> {
        match self.used.checked_add(bytes) {
            Some(used) if used <= self.total => {
                self.used = used;
                Ok(())
            }
            _ => Err(GltfErrorKind::OverBudget {
                accessor,
                bytes,
                used: self.used,
                budget: self.total,
            }),
        }
    }

    /// A default budget grows by its share of an external buffer read.
    fn grow(&mut self, input_bytes: usize) {
        if self.grows {
            self.total = self.total.saturating_add(share(input_bytes));
        }
    }
}

/// The default budget's share for `input_bytes` bytes read.
fn share(input_bytes: usize) -> u64 {
    (input_bytes as u64).saturating_mul(crate::DEFAULT_DECODED_BYTES_PER_INPUT_BYTE)
}

impl<'a> Buffers<'a> {
    pub(crate) fn new(
        root: &json::Root,
        glb_bin: Option<Option<&'a [u8]>>,
        base_dir: Option<&'a Path>,
        allowed_root: Option<&'a Path>,
        budget: Budget,
    ) -> Self {
        Self {
            base_dir,
            allowed_root,
            glb_bin,
            data: vec![None; root.buffers.len()],
            budget,
        }
    }

    /// The decoding budget, which every accessor read takes from.
    pub(crate) fn budget(&mut self) -> &mut Budget {
        &mut self.budget
    }

    /// The bytes of buffer `index` (at least its `byteLength`), loading it
    /// on first use.
    pub(crate) fn get(&mut self, root: &json::Root, index: usize) -> Result<&[u8], GltfErrorKind> {
        let buffer = root
            .buffers
            .get(index)
            .ok_or_else(|| GltfErrorKind::IndexOutOfRange {
                what: "buffer".to_owned(),
                index,
                len: root.buffers.len(),
            })?;
        if self.data.get(index).is_some_and(Option::is_none) {
            let bytes = self.load(index, buffer)?;
            let declared = buffer.byte_length.0;
            if (bytes.len() as u64) < declared {
                return Err(GltfErrorKind::BufferTooShort {
                    buffer: index,
                    declared,
                    actual: bytes.len() as u64,
                });
            }
            if buffer
                .uri
                .as_deref()
                .is_some_and(|u| !u.starts_with("data:"))
            {
                // An external file: more input, more budget.
                self.budget.grow(bytes.len());
            }
            self.data[index] = Some(bytes);
        }
        Ok(self
            .data
            .get(index)
            .and_then(|d| d.as_deref())
            .unwrap_or(&[]))
    }

    fn load(&self, index: usize, buffer: &json::Buffer) -> Result<Cow<'a, [u8]>, GltfErrorKind> {
        let missing = |reason: String| GltfErrorKind::MissingBuffer {
            buffer: index,
            reason,
        };
        let bad_uri = |reason: String| GltfErrorKind::BadUri {
            buffer: index,
            reason,
        };
        let Some(uri) = &buffer.uri else {
            return match self.glb_bin {
                Some(Some(bin)) if index == 0 => Ok(Cow::Borrowed(bin)),
                Some(None) if index == 0 => Err(missing(
                    "it has no URI and the .glb has no BIN chunk".to_owned(),
                )),
                Some(_) => Err(missing(
                    "it has no URI, and only buffer 0 can be the .glb BIN chunk".to_owned(),
                )),
                None => Err(missing(
                    "it has no URI and the file is not a .glb".to_owned(),
                )),
            };
        };
        if let Some(rest) = uri.strip_prefix("data:") {
            return decode_data_uri(rest).map(Cow::Owned).map_err(bad_uri);
        }
        if let Some(scheme) = uri_scheme(uri) {
            return Err(bad_uri(format!(
                "the `{scheme}:` scheme is not supported (only `data:` URIs and relative paths are)"
            )));
        }
        let relative = percent_decode(uri.as_bytes())
            .and_then(|b| String::from_utf8(b).map_err(|_| "not UTF-8 once decoded".to_owned()))
            .map_err(|e| bad_uri(format!("`{uri}`: {e}")))?;
        let Some(base) = self.base_dir else {
            return Err(missing(format!(
                "it refers to the external file `{relative}`, and no base directory was given"
            )));
        };
        if Path::new(&relative).is_absolute() {
            return Err(bad_uri(format!(
                "`{relative}` is an absolute path; external buffers must be relative to the glTF file"
            )));
        }
        let path = self.confined(index, &base.join(&relative), base)?;
        // Read no more than the buffer declares: a URI naming a huge file,
        // a device or a pipe must not exhaust memory or hang on EOF.
        let limit = buffer.byte_length.0;
        let mut bytes = Vec::new();
        std::fs::File::open(&path)
            .and_then(|f| {
                use std::io::Read;
                f.take(limit).read_to_end(&mut bytes)
            })
            .map_err(|e| missing(format!("cannot read `{}`: {e}", path.display())))?;
        Ok(Cow::Owned(bytes))
    }
}

impl Buffers<'_> {
    /// `path` resolved (`..` and symbolic links), if it lies inside the
    /// allowed root (`base` when none was given); buffer `index`'s error
    /// otherwise.
    fn confined(
        &self,
        index: usize,
        path: &Path,
        base: &Path,
    ) -> Result<std::path::PathBuf, GltfErrorKind> {
        let unreadable = |what: &Path, e: std::io::Error| GltfErrorKind::MissingBuffer {
            buffer: index,
            reason: format!("cannot read `{}`: {e}", what.display()),
        };
        let root = self.allowed_root.unwrap_or(base);
        let real_root = root.canonicalize().map_err(|e| unreadable(root, e))?;
        let real = path.canonicalize().map_err(|e| unreadable(path, e))?;
        if real.starts_with(&real_root) {
            Ok(real)
        } else {
            Err(GltfErrorKind::OutsideRoot {
                buffer: index,
                path: real.display().to_string(),
                root: real_root.display().to_string(),
            })
        }
    }
}

/// The scheme of an absolute URI (`http` in `http://…`), `None` for a
/// relative reference (RFC 3986 §3.1, §4.2).
fn uri_scheme(uri: &str) -> Option<&str> {
    let colon = uri.find(':')?;
    let scheme = &uri[..colon];
    let mut chars = scheme.chars();
    let first = chars.next()?;
    (first.is_ascii_alphabetic()
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.')))
    .then_some(scheme)
}

/// `data:[<media type>][;base64],<data>` after the `data:`.
fn decode_data_uri(rest: &str) -> Result<Vec<u8>, String> {
    let Some((header, payload)) = rest.split_once(',') else {
        return Err("a data URI without a `,`".to_owned());
    };
    if header.ends_with(";base64") {
        decode_base64(payload.as_bytes())
    } else {
        percent_decode(payload.as_bytes())
    }
}

fn percent_decode(input: &[u8]) -> Result<Vec<u8>, String> {
    let hex = |b: u8| (b as char).to_digit(16);
    let mut out = Vec::with_capacity(input.len());
    let mut i = 0;
    while i < input.len() {
        if input[i] == b'%' {
            let pair = input
                .get(i + 1)
                .copied()
                .and_then(hex)
                .zip(input.get(i + 2).copied().and_then(hex));
            let Some((hi, lo)) = pair else {
                return Err(format!("bad percent-escape at byte {i}"));
            };
            out.push((hi * 16 + lo) as u8);
            i += 3;
        } else {
            out.push(input[i]);
            i += 1;
        }
    }
    Ok(out)
}

/// Standard base64 (RFC 4648 §4); padding optional, no whitespace.
fn decode_base64(input: &[u8]) -> Result<Vec<u8>, String> {
    let sextet = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let body = input
        .strip_suffix(b"==")
        .or_else(|| input.strip_suffix(b"="))
        .unwrap_or(input);
    if body.len() % 4 == 1 || (body.len() != input.len() && !input.len().is_multiple_of(4)) {
        return Err(format!(
            "base64 data of {} characters has a bad length",
            input.len()
        ));
    }
    let mut out = Vec::with_capacity(body.len() / 4 * 3 + 2);
    for (c, chunk) in body.chunks(4).enumerate() {
        let mut acc = 0u32;
        for (k, &b) in chunk.iter().enumerate() {
            let Some(v) = sextet(b) else {
                return Err(format!(
                    "invalid base64 character {:?} at {}",
                    b as char,
                    c * 4 + k
                ));
            };
            acc |= v << (18 - 6 * k);
        }
        let bytes = acc.to_be_bytes();
        out.extend_from_slice(&bytes[1..chunk.len()]);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_decodes_with_and_without_padding() {
        assert_eq!(decode_base64(b"TWFu").unwrap(), b"Man");
        assert_eq!(decode_base64(b"TWE=").unwrap(), b"Ma");
        assert_eq!(decode_base64(b"TWE").unwrap(), b"Ma");
        assert_eq!(decode_base64(b"TQ==").unwrap(), b"M");
        assert_eq!(decode_base64(b"").unwrap(), b"");
        assert!(decode_base64(b"T").is_err());
        assert!(decode_base64(b"TW!u").is_err());
        assert!(decode_base64(b"TQ=").is_err());
    }

    #[test]
    fn percent_decoding_and_schemes() {
        assert_eq!(percent_decode(b"a%20b.bin").unwrap(), b"a b.bin");
        assert!(percent_decode(b"a%2").is_err());
        assert!(percent_decode(b"a%zz").is_err());
        assert_eq!(uri_scheme("http://x/y.bin"), Some("http"));
        assert_eq!(uri_scheme("dir/y.bin"), None);
        assert_eq!(uri_scheme("dir/a:b.bin"), None);
    }
}
