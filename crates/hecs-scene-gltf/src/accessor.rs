//! Reading animation accessors, with every offset, stride and count checked
//! against the buffer view and buffer it lies in.

use crate::error::GltfErrorKind;
use crate::load::Buffers;
use gltf::json::{
    self,
    accessor::{ComponentType, Type, sparse::Sparse},
    validation::Checked,
};

/// Accessors without a buffer view (all-zero data with a sparse section)
/// hold at most this many elements; one with more is refused rather than
/// allocated.
pub(crate) const MAX_SPARSE_ONLY_COUNT: u64 = 1 << 24;

/// What an accessor is read as (glTF 2.0 §5.8, animation sampler data).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Layout {
    /// Key times: `SCALAR` float.
    Times,
    /// Translation or scale values: `VEC3` float.
    Vec3,
    /// Rotation values: `VEC4` float, or normalised (unsigned) byte or short.
    Rotation,
}

impl Layout {
    fn ty(self) -> Type {
        match self {
            Self::Times => Type::Scalar,
            Self::Vec3 => Type::Vec3,
            Self::Rotation => Type::Vec4,
        }
    }

    fn what(self) -> &'static str {
        match self {
            Self::Times => "key times",
            Self::Vec3 => "translation or scale values",
            Self::Rotation => "rotation values",
        }
    }

    fn check(self, ct: ComponentType, normalized: bool) -> Result<(), String> {
        let ok = match (self, ct) {
            (_, ComponentType::F32) => true,
            (Self::Rotation, ComponentType::I8 | ComponentType::U8)
            | (Self::Rotation, ComponentType::I16 | ComponentType::U16) => normalized,
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            let norm = if normalized { "normalized " } else { "" };
            Err(format!(
                "its components are {norm}{}, which {} cannot be",
                component_name(ct),
                self.what()
            ))
        }
    }
}

fn component_name(ct: ComponentType) -> &'static str {
    match ct {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    }
}

fn type_name(ty: Type) -> &'static str {
    match ty {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

/// One component at the start of `b` (which holds at least its size),
/// normalised as glTF 2.0 §3.11 asks for the integer types.
fn decode(ct: ComponentType, b: &[u8]) -> f32 {
    let byte = |i: usize| b.get(i).copied().unwrap_or(0);
    match ct {
        ComponentType::F32 => f32::from_le_bytes([byte(0), byte(1), byte(2), byte(3)]),
        ComponentType::I8 => (f32::from(byte(0) as i8) / 127.0).max(-1.0),
        ComponentType::U8 => f32::from(byte(0)) / 255.0,
        ComponentType::I16 => {
            (f32::from(i16::from_le_bytes([byte(0), byte(1)])) / 32767.0).max(-1.0)
        }
        ComponentType::U16 => f32::from(u16::from_le_bytes([byte(0), byte(1)])) / 65535.0,
        ComponentType::U32 => u32::from_le_bytes([byte(0), byte(1), byte(2), byte(3)]) as f32,
    }
}

fn out_of_range(what: String, index: usize, len: usize) -> GltfErrorKind {
    GltfErrorKind::IndexOutOfRange { what, index, len }
}

/// The accessor's element count.
pub(crate) fn count(root: &json::Root, index: usize) -> Result<u64, GltfErrorKind> {
    root.accessors
        .get(index)
        .map(|a| a.count.0)
        .ok_or_else(|| out_of_range("accessor".to_owned(), index, root.accessors.len()))
}

/// The bytes of buffer view `view` and its stride, checked to lie inside
/// its buffer.
fn view_bytes<'b>(
    root: &json::Root,
    buffers: &'b mut Buffers<'_>,
    view: usize,
    accessor: usize,
) -> Result<(&'b [u8], Option<usize>), GltfErrorKind> {
    let v = root.buffer_views.get(view).ok_or_else(|| {
        out_of_range(
            format!("accessor {accessor}: bufferView"),
            view,
            root.buffer_views.len(),
        )
    })?;
    let buffer = v.buffer.value();
    let declared = root.buffers.get(buffer).map_or(0, |b| b.byte_length.0);
    let data = buffers.get(root, buffer)?;
    let start = v.byte_offset.map_or(0, |o| o.0);
    let end = start.checked_add(v.byte_length.0);
    match end {
        Some(end) if end <= declared && end <= data.len() as u64 => Ok((
            &data[start as usize..end as usize],
            v.byte_stride.map(|s| s.0),
        )),
        _ => Err(GltfErrorKind::BadAccessor {
            accessor,
            reason: format!(
                "its buffer view {view} covers bytes {start}..{} of buffer {buffer}, which has {declared}",
                end.map_or_else(|| "overflow".to_owned(), |e| e.to_string())
            ),
        }),
    }
}

/// Reads accessor `index` as `layout`: `count × components` floats.
pub(crate) fn read(
    root: &json::Root,
    buffers: &mut Buffers<'_>,
    index: usize,
    layout: Layout,
) -> Result<Vec<f32>, GltfErrorKind> {
    let bad = |reason: String| GltfErrorKind::BadAccessor {
        accessor: index,
        reason,
    };
    let acc = root
        .accessors
        .get(index)
        .ok_or_else(|| out_of_range("accessor".to_owned(), index, root.accessors.len()))?;
    let Checked::Valid(ty) = acc.type_ else {
        return Err(bad("its type is invalid".to_owned()));
    };
    if ty != layout.ty() {
        return Err(bad(format!(
            "it is {}, but {} must be {}",
            type_name(ty),
            layout.what(),
            type_name(layout.ty())
        )));
    }
    let Checked::Valid(ct) = acc.component_type else {
        return Err(bad("its componentType is invalid".to_owned()));
    };
    let ct = ct.0;
    layout.check(ct, acc.normalized).map_err(bad)?;
    let comps = match layout {
        Layout::Times => 1,
        Layout::Vec3 => 3,
        Layout::Rotation => 4,
    };
    let size = ct.size();
    let elem = comps * size;
    let count = acc.count.0;
    // What the floats will take, taken from the budget before they are
    // allocated.
    let decoded = count.saturating_mul(comps as u64 * 4);

    let mut values = match acc.buffer_view {
        Some(view) => {
            let offset = acc.byte_offset.map_or(0, |o| o.0);
            let (bytes, stride) = view_bytes(root, buffers, view.value(), index)?;
            let stride = stride.unwrap_or(elem);
            if stride < elem {
                return Err(bad(format!(
                    "its buffer view's byteStride {stride} is smaller than its {elem}-byte elements"
                )));
            }
            let end = match count {
                0 => Some(offset),
                n => (n - 1)
                    .checked_mul(stride as u64)
                    .and_then(|x| x.checked_add(offset))
                    .and_then(|x| x.checked_add(elem as u64)),
            };
            if end.is_none_or(|e| e > bytes.len() as u64) {
                return Err(bad(format!(
                    "{count} elements of {elem} bytes (stride {stride}) from byte {offset} do not fit its {}-byte buffer view {}",
                    bytes.len(),
                    view.value()
                )));
            }
            // Charged once the data is known to be there (the view is
            // looked up again: the budget is the same borrow).
            buffers.budget().take(index, decoded)?;
            let (bytes, _) = view_bytes(root, buffers, view.value(), index)?;
            // `end` fits in `bytes`, so every index below does.
            let (count, offset) = (count as usize, offset as usize);
            let mut out = Vec::with_capacity(count * comps);
            for i in 0..count {
                let at = offset + i * stride;
                for c in 0..comps {
                    let from = at + c * size;
                    out.push(decode(ct, bytes.get(from..from + size).unwrap_or(&[])));
                }
            }
            out
        }
        None => {
            if count > MAX_SPARSE_ONLY_COUNT {
                return Err(bad(format!(
                    "it has no buffer view and {count} elements (at most {MAX_SPARSE_ONLY_COUNT} are accepted)"
                )));
            }
            buffers.budget().take(index, decoded)?;
            vec![0.0; count as usize * comps]
        }
    };
    if let Some(sparse) = &acc.sparse {
        apply_sparse(
            root,
            buffers,
            index,
            sparse,
            count,
            (ct, comps),
            &mut values,
        )?;
    }
    Ok(values)
}

fn apply_sparse(
    root: &json::Root,
    buffers: &mut Buffers<'_>,
    index: usize,
    sparse: &Sparse,
    count: u64,
    (ct, comps): (ComponentType, usize),
    values: &mut [f32],
) -> Result<(), GltfErrorKind> {
    let bad = |reason: String| GltfErrorKind::BadAccessor {
        accessor: index,
        reason,
    };
    let n = sparse.count.0;
    if n > count {
        return Err(bad(format!(
            "its sparse section replaces {n} of only {count} elements"
        )));
    }
    let Checked::Valid(ict) = sparse.indices.component_type else {
        return Err(bad(
            "its sparse indices' componentType is invalid".to_owned()
        ));
    };
    let ict = ict.0;
    let isize = ict.size();
    let indices: Vec<u64> = {
        let (bytes, _) = view_bytes(root, buffers, sparse.indices.buffer_view.value(), index)?;
        let off = sparse.indices.byte_offset.0;
        let fits = n
            .checked_mul(isize as u64)
            .and_then(|x| x.checked_add(off))
            .is_some_and(|end| end <= bytes.len() as u64);
        if !fits {
            return Err(bad(format!(
                "its {n} sparse indices from byte {off} do not fit their buffer view"
            )));
        }
        (0..n as usize)
            .map(|k| {
                let from = off as usize + k * isize;
                let b = bytes.get(from..from + isize).unwrap_or(&[]);
                let byte = |i: usize| b.get(i).copied().unwrap_or(0);
                match ict {
                    ComponentType::U8 => u64::from(byte(0)),
                    ComponentType::U16 => u64::from(u16::from_le_bytes([byte(0), byte(1)])),
                    _ => u64::from(u32::from_le_bytes([byte(0), byte(1), byte(2), byte(3)])),
                }
            })
            .collect()
    };
    for (k, &i) in indices.iter().enumerate() {
        if i >= count {
            return Err(bad(format!(
                "sparse index {k} is {i}, past its {count} elements"
            )));
        }
        if k > 0 && i <= indices[k - 1] {
            return Err(bad(format!(
                "sparse indices are not strictly increasing ({i} after {})",
                indices[k - 1]
            )));
        }
    }
    let (bytes, _) = view_bytes(root, buffers, sparse.values.buffer_view.value(), index)?;
    let size = ct.size();
    let elem = comps * size;
    let off = sparse.values.byte_offset.0;
    let fits = n
        .checked_mul(elem as u64)
        .and_then(|x| x.checked_add(off))
        .is_some_and(|end| end <= bytes.len() as u64);
    if !fits {
        return Err(bad(format!(
            "its {n} sparse values from byte {off} do not fit their buffer view"
        )));
    }
    for (k, &i) in indices.iter().enumerate() {
        for c in 0..comps {
            let from = off as usize + k * elem + c * size;
            let v = decode(ct, bytes.get(from..from + size).unwrap_or(&[]));
            if let Some(slot) = values.get_mut(i as usize * comps + c) {
                *slot = v;
            }
        }
    }
    Ok(())
}
