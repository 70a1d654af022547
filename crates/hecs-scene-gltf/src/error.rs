use hecs_scene_animation::ClipError;
use std::fmt;

/// Why an import failed: the file (or the name given to
/// [`import_slice`](crate::import_slice)) and what is wrong with it.
///
/// A failed import spawns nothing and adds no clip.
///
/// # Examples
///
/// ```
/// use hecs_scene_gltf::{import_slice, GltfErrorKind, ImportOptions};
///
/// let mut world = hecs::World::new();
/// let mut library = hecs_scene_animation::ClipLibrary::new();
/// let err = import_slice(b"glTF\x02\0\0\0\x40\0\0\0", None, "cut.glb", &mut world, &mut library, &ImportOptions::default())
///     .unwrap_err();
/// assert_eq!(err.file, "cut.glb");
/// assert!(matches!(err.kind, GltfErrorKind::TruncatedGlb { .. }));
/// assert_eq!(err.to_string(), "`cut.glb`: truncated .glb: its header declares 64 bytes but the data has 12");
/// assert_eq!(world.len(), 0);
/// ```
#[derive(Debug)]
pub struct GltfError {
    /// The file's path, or the name given to [`import_slice`](crate::import_slice).
    pub file: String,
    /// What is wrong.
    pub kind: GltfErrorKind,
}

impl GltfError {
    pub(crate) fn new(file: &str, kind: GltfErrorKind) -> Self {
        Self {
            file: file.to_owned(),
            kind,
        }
    }
}

impl fmt::Display for GltfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}", self.file, self.kind)
    }
}

impl std::error::Error for GltfError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.kind.source()
    }
}

/// What is wrong with a glTF file. Indices are glTF indices (into the
/// document's `nodes`, `animations`, `accessors`, … arrays).
///
/// # Examples
///
/// ```
/// use hecs_scene_gltf::{GltfErrorKind, ImportOptions, import_slice};
///
/// let (mut world, mut library) = (hecs::World::new(), Default::default());
/// let err = import_slice(b"not a model", None, "x.gltf", &mut world, &mut library, &ImportOptions::default())
///     .unwrap_err();
/// assert_eq!(err.file, "x.gltf");
/// assert!(!matches!(err.kind, GltfErrorKind::Io(_)), "{err}");
/// assert_eq!(world.len(), 0);
/// ```
#[derive(Debug)]
#[non_exhaustive]
pub enum GltfErrorKind {
    /// The file could not be read.
    Io(std::io::Error),
    /// The data is neither binary glTF (starting with `glTF`) nor JSON glTF
    /// (starting with `{`).
    BadMagic {
        /// The first (up to four) bytes.
        found: Vec<u8>,
    },
    /// A `.glb` whose container version is not 2.
    UnsupportedGlbVersion(u32),
    /// A `.glb` that ends before what its headers announce.
    TruncatedGlb {
        /// The part that is cut: `"file"` (shorter than the length its
        /// header declares), `"header"`, `"chunk header"`, `"JSON chunk"`,
        /// `"BIN chunk"` or `"chunk"` (of an unknown type).
        part: &'static str,
        /// Where the part ends, in bytes from the start of the data.
        needed: u64,
        /// Bytes that are there.
        available: u64,
    },
    /// A `.glb` whose chunks are not laid out as the specification asks.
    InvalidGlb(String),
    /// The JSON does not parse, or does not have glTF's shape.
    Json(String),
    /// The document fails glTF validation (the `gltf` crate's checks and
    /// this importer's own).
    Invalid(String),
    /// An index that points past the end of its array.
    IndexOutOfRange {
        /// What the index names, with where it was found.
        what: String,
        /// The index.
        index: usize,
        /// The length of the array.
        len: usize,
    },
    /// The nodes do not form disjoint trees (a node with two parents, a
    /// cycle, a scene root that is a child, a root listed twice).
    Hierarchy {
        /// The node at fault.
        node: usize,
        /// What is wrong.
        reason: String,
    },
    /// A node's transform cannot be used (non-finite values, a zero
    /// rotation, a matrix that does not decompose).
    BadNodeTransform {
        /// The node.
        node: usize,
        /// What is wrong.
        reason: String,
    },
    /// A buffer's data cannot be found: no URI and no `.glb` BIN chunk, an
    /// external file that cannot be read, or an external file in an import
    /// without a base directory.
    MissingBuffer {
        /// The buffer.
        buffer: usize,
        /// What is missing.
        reason: String,
    },
    /// A buffer URI that cannot be decoded (bad base64 or percent-encoding,
    /// an unsupported scheme).
    BadUri {
        /// The buffer.
        buffer: usize,
        /// What is wrong.
        reason: String,
    },
    /// An external buffer's path leaves the folder buffers may be read
    /// from ([`ImportOptions::allowed_root`](crate::ImportOptions::allowed_root)).
    OutsideRoot {
        /// The buffer.
        buffer: usize,
        /// Its path, resolved.
        path: String,
        /// The folder it had to be in, resolved.
        root: String,
    },
    /// A buffer holds fewer bytes than its `byteLength`.
    BufferTooShort {
        /// The buffer.
        buffer: usize,
        /// Its `byteLength`.
        declared: u64,
        /// The bytes found.
        actual: u64,
    },
    /// An accessor that cannot be read as the animation data it is used
    /// for: wrong type or component type, data outside its buffer view or
    /// buffer, a bad sparse section.
    BadAccessor {
        /// The accessor.
        accessor: usize,
        /// What is wrong.
        reason: String,
    },
    /// Decoding an accessor would pass the import's budget
    /// ([`ImportOptions::max_decoded_bytes`](crate::ImportOptions::max_decoded_bytes)):
    /// the file declares far more data than it holds, or more than the
    /// caller allows.
    OverBudget {
        /// The accessor.
        accessor: usize,
        /// The bytes it would decode to.
        bytes: u64,
        /// The bytes earlier accessors of the import decoded to.
        used: u64,
        /// The budget.
        budget: u64,
    },
    /// A sampler whose output accessor has another count than its input
    /// accessor asks for (the input count, three times that for
    /// `CUBICSPLINE`).
    KeyCountMismatch {
        /// The animation.
        animation: usize,
        /// The channel.
        channel: usize,
        /// The sampler.
        sampler: usize,
        /// Input (key time) count.
        input: usize,
        /// Output count.
        output: usize,
        /// The output count expected.
        expected: usize,
    },
    /// Two channels of one animation animate the same property of the
    /// same node.
    DuplicateChannel {
        /// The animation.
        animation: usize,
        /// The second channel.
        channel: usize,
        /// The first channel.
        first: usize,
        /// The node.
        node: usize,
        /// `"translation"`, `"rotation"` or `"scale"`.
        path: &'static str,
    },
    /// The animations hold more key data than the importer accepts (see
    /// [`MAX_KEY_COMPONENTS`](crate::MAX_KEY_COMPONENTS)); a file of a few
    /// kilobytes can otherwise ask for gigabytes (channels sharing one
    /// accessor, sparse accessors without a buffer view).
    TooLarge {
        /// The animation.
        animation: usize,
        /// The channel that went over.
        channel: usize,
    },
    /// An animation's keys fail clip validation (unsorted or duplicate
    /// times, negative times, non-finite values, zero quaternions, no keys).
    Clip {
        /// The animation.
        animation: usize,
        /// The clip error, naming track, channel and key.
        error: Box<ClipError>,
    },
}

impl fmt::Display for GltfErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(e) => write!(f, "cannot read the file: {e}"),
            Self::BadMagic { found } if found.is_empty() => f.write_str("the data is empty"),
            Self::BadMagic { found } => write!(
                f,
                "neither binary glTF (magic `glTF`) nor JSON glTF (`{{`): the data starts with {found:02x?}"
            ),
            Self::UnsupportedGlbVersion(v) => {
                write!(f, "unsupported .glb container version {v} (only 2 is)")
            }
            Self::TruncatedGlb {
                part: "file",
                needed,
                available,
            } => write!(
                f,
                "truncated .glb: its header declares {needed} bytes but the data has {available}"
            ),
            Self::TruncatedGlb {
                part,
                needed,
                available,
            } => write!(
                f,
                "truncated .glb: the {part} ends at byte {needed} but the data has {available}"
            ),
            Self::InvalidGlb(reason) => write!(f, "invalid .glb: {reason}"),
            Self::Json(e) => write!(f, "bad glTF JSON: {e}"),
            Self::Invalid(reason) => write!(f, "invalid glTF: {reason}"),
            Self::IndexOutOfRange { what, index, len } => {
                write!(f, "{what} {index} is out of range (there are {len})")
            }
            Self::Hierarchy { node, reason } => write!(f, "node {node}: {reason}"),
            Self::BadNodeTransform { node, reason } => {
                write!(f, "node {node}: unusable transform: {reason}")
            }
            Self::MissingBuffer { buffer, reason } => {
                write!(f, "buffer {buffer}: data missing: {reason}")
            }
            Self::BadUri { buffer, reason } => write!(f, "buffer {buffer}: bad URI: {reason}"),
            Self::OutsideRoot { buffer, path, root } => write!(
                f,
                "buffer {buffer}: `{path}` is outside `{root}`, the folder external buffers may be read from (approve a wider one with ImportOptions::allowed_root, or --allow-root in the CLI)"
            ),
            Self::BufferTooShort {
                buffer,
                declared,
                actual,
            } => write!(
                f,
                "buffer {buffer}: byteLength is {declared} but only {actual} bytes were found"
            ),
            Self::BadAccessor { accessor, reason } => write!(f, "accessor {accessor}: {reason}"),
            Self::OverBudget {
                accessor,
                bytes,
                used,
                budget,
            } => write!(
                f,
                "accessor {accessor}: decoding it takes {bytes} bytes, past the import's budget of {budget} bytes ({used} already used; ImportOptions::max_decoded_bytes sets it)"
            ),
            Self::KeyCountMismatch {
                animation,
                channel,
                sampler,
                input,
                output,
                expected,
            } => write!(
                f,
                "animation {animation}, channel {channel} (sampler {sampler}): {input} key times need {expected} output values, the output accessor has {output}"
            ),
            Self::DuplicateChannel {
                animation,
                channel,
                first,
                node,
                path,
            } => write!(
                f,
                "animation {animation}: channels {first} and {channel} both animate the {path} of node {node}"
            ),
            Self::TooLarge { animation, channel } => write!(
                f,
                "animation {animation}, channel {channel}: the animations hold more than {} key components, the importer's limit",
                crate::MAX_KEY_COMPONENTS
            ),
            Self::Clip { animation, error } => write!(f, "animation {animation}: {error}"),
        }
    }
}

impl std::error::Error for GltfErrorKind {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io(e) => Some(e),
            Self::Clip { error, .. } => Some(error.as_ref()),
            _ => None,
        }
    }
}
