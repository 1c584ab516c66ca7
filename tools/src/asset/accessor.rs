//! Accessor bounds checks and decoding.
//!
//! Every accessor is checked against its buffer view and buffer once at load, so that decoding
//! (done with `gltf`'s accessor iterators, which index slices directly) cannot go out of range,
//! and so that no count can make us allocate more than the file's own data justifies.

use crate::asset::document::Document;
use crate::error::Result;
use glam::{Mat4, Vec3};
use gltf::accessor::{DataType, Dimensions, Item};
use rayon::prelude::*;

/// Accessors with no buffer view (all zeros, or sparse only) may not claim more bytes than this.
pub const MAX_SYNTHETIC_BYTES: u64 = 256 << 20;

fn component_size(t: DataType) -> u64 {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

/// Size in bytes of one element, with the column padding the spec requires for matrices.
pub fn element_size(t: DataType, d: Dimensions) -> u64 {
    let c = component_size(t);
    let column = |rows: u64| (rows * c).next_multiple_of(4);
    match d {
        Dimensions::Scalar => c,
        Dimensions::Vec2 => 2 * c,
        Dimensions::Vec3 => 3 * c,
        Dimensions::Vec4 => 4 * c,
        Dimensions::Mat2 => 2 * column(2),
        Dimensions::Mat3 => 3 * column(3),
        Dimensions::Mat4 => 4 * column(4),
    }
}

/// Check every buffer view and accessor of `doc` against the data it points into.
pub fn check_all(doc: &Document, typed: &gltf::Document) -> Result<()> {
    for view in typed.views() {
        let len = doc.buffers[view.buffer().index()].data.len() as u64;
        let end = view.offset() as u64 + view.length() as u64;
        if end > len {
            return Err(doc.error(format!(
                "bufferViews[{}] ends at byte {end}, past the end of buffers[{}] ({len} bytes)",
                view.index(),
                view.buffer().index()
            )));
        }
    }
    for acc in typed.accessors() {
        check(doc, &acc)?;
    }
    Ok(())
}

fn check(doc: &Document, acc: &gltf::Accessor) -> Result<()> {
    let i = acc.index();
    let count = acc.count() as u64;
    if count == 0 {
        return Err(doc.error(format!("accessors[{i}] has count 0")));
    }
    let elem = element_size(acc.data_type(), acc.dimensions());
    match acc.view() {
        Some(view) => {
            let stride = view.stride().map_or(elem, |s| s as u64);
            if stride < elem {
                return Err(doc.error(format!(
                    "accessors[{i}]: byteStride {stride} is smaller than one element ({elem} bytes)"
                )));
            }
            let end = (count - 1)
                .checked_mul(stride)
                .and_then(|x| x.checked_add(elem + acc.offset() as u64));
            if end.is_none_or(|end| end > view.length() as u64) {
                return Err(doc.error(format!(
                    "accessors[{i}] (count {count}) reads past the end of bufferViews[{}] ({} bytes)",
                    view.index(),
                    view.length()
                )));
            }
        }
        None => {
            if count.saturating_mul(elem) > MAX_SYNTHETIC_BYTES {
                return Err(doc.error(format!(
                    "accessors[{i}] has no buffer view but claims {count} elements; refusing to allocate that much"
                )));
            }
        }
    }
    if let Some(sparse) = acc.sparse() {
        let n = sparse.count() as u64;
        if n == 0 || n > count {
            return Err(doc.error(format!(
                "accessors[{i}].sparse.count {n} is not in 1..={count}"
            )));
        }
        let index_size = match sparse.indices().index_type() {
            gltf::accessor::sparse::IndexType::U8 => 1,
            gltf::accessor::sparse::IndexType::U16 => 2,
            gltf::accessor::sparse::IndexType::U32 => 4,
        };
        let fits = |view: gltf::buffer::View, offset: u64, size: u64| {
            n.checked_mul(size)
                .and_then(|x| x.checked_add(offset))
                .is_some_and(|end| end <= view.length() as u64)
        };
        if !fits(
            sparse.indices().view(),
            sparse.indices().offset() as u64,
            index_size,
        ) {
            return Err(doc.error(format!(
                "accessors[{i}].sparse.indices read past their buffer view"
            )));
        }
        if !fits(
            sparse.values().view(),
            sparse.values().offset() as u64,
            elem,
        ) {
            return Err(doc.error(format!(
                "accessors[{i}].sparse.values read past their buffer view"
            )));
        }
        // The iterator assumes strictly increasing indices below count; check that here.
        let indices = sparse_indices(doc, &sparse);
        let ordered = indices.windows(2).all(|w| w[0] < w[1]);
        if !ordered || indices.last().is_some_and(|&last| last as u64 >= count) {
            return Err(doc.error(format!(
                "accessors[{i}].sparse.indices must increase strictly and stay below count {count}"
            )));
        }
    }
    Ok(())
}

fn sparse_indices(doc: &Document, sparse: &gltf::accessor::sparse::Sparse) -> Vec<u32> {
    use gltf::accessor::sparse::IndexType;
    let view = sparse.indices().view();
    let Some(bytes) = doc.view_bytes(view.index()) else {
        return Vec::new();
    };
    let bytes = &bytes[sparse.indices().offset()..];
    let n = sparse.count();
    match sparse.indices().index_type() {
        IndexType::U8 => bytes[..n].iter().map(|&b| b as u32).collect(),
        IndexType::U16 => bytes[..2 * n]
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]) as u32)
            .collect(),
        IndexType::U32 => bytes[..4 * n]
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect(),
    }
}

/// A component type that converts to f32 the way glTF says (normalized or not).
trait Component: Item + Copy {
    fn to_f32(self, normalized: bool) -> f32;
    fn to_u32(self) -> Option<u32>;
}

macro_rules! int_component {
    ($t:ty, $scale:expr, $min:expr) => {
        impl Component for $t {
            fn to_f32(self, normalized: bool) -> f32 {
                if normalized {
                    (self as f32 / $scale).max($min)
                } else {
                    self as f32
                }
            }
            fn to_u32(self) -> Option<u32> {
                u32::try_from(self).ok()
            }
        }
    };
}
int_component!(i8, 127.0, -1.0);
int_component!(u8, 255.0, 0.0);
int_component!(i16, 32767.0, -1.0);
int_component!(u16, 65535.0, 0.0);
int_component!(u32, 4294967295.0, 0.0);

impl Component for f32 {
    fn to_f32(self, _: bool) -> f32 {
        self
    }
    fn to_u32(self) -> Option<u32> {
        None
    }
}

fn items<'a, T>(doc: &'a Document, acc: &gltf::Accessor<'a>) -> Result<Vec<T>>
where
    T: Item,
{
    if acc.view().is_none() && acc.sparse().is_none() {
        // No data at all: the spec says all zeros (`check` bounded the count).
        return Ok((0..acc.count()).map(|_| T::zero()).collect());
    }
    let buffers = &doc.buffers;
    let iter = gltf::accessor::Iter::<T>::new(acc.clone(), |b: gltf::Buffer<'a>| {
        buffers.get(b.index()).map(|b| b.data.as_slice())
    })
    .ok_or_else(|| doc.error(format!("accessors[{}] cannot be read", acc.index())))?;
    Ok(iter.collect())
}

fn floats<const N: usize, T: Component>(
    doc: &Document,
    acc: &gltf::Accessor,
) -> Result<Vec<[f32; N]>>
where
    [T; N]: Item,
{
    let normalized = acc.normalized();
    Ok(items::<[T; N]>(doc, acc)?
        .into_iter()
        .map(|v| v.map(|c| c.to_f32(normalized)))
        .collect())
}

fn read_floats<const N: usize>(doc: &Document, acc: &gltf::Accessor) -> Result<Vec<[f32; N]>>
where
    [f32; N]: Item,
    [i8; N]: Item,
    [u8; N]: Item,
    [i16; N]: Item,
    [u16; N]: Item,
    [u32; N]: Item,
{
    match acc.data_type() {
        DataType::F32 => floats::<N, f32>(doc, acc),
        DataType::I8 => floats::<N, i8>(doc, acc),
        DataType::U8 => floats::<N, u8>(doc, acc),
        DataType::I16 => floats::<N, i16>(doc, acc),
        DataType::U16 => floats::<N, u16>(doc, acc),
        DataType::U32 => floats::<N, u32>(doc, acc),
    }
}

fn expect_dims(
    doc: &Document,
    acc: &gltf::Accessor,
    what: &str,
    dims: &[Dimensions],
) -> Result<()> {
    if dims.contains(&acc.dimensions()) {
        Ok(())
    } else {
        Err(doc.error(format!(
            "{what}: accessors[{}] is {:?}, expected {:?}",
            acc.index(),
            acc.dimensions(),
            dims
        )))
    }
}

/// Decode a VEC3 accessor (any component type, normalization applied), refusing NaN and
/// infinities. `what` names the accessor's role in messages.
pub fn read_vec3(doc: &Document, acc: &gltf::Accessor, what: &str) -> Result<Vec<Vec3>> {
    expect_dims(doc, acc, what, &[Dimensions::Vec3])?;
    let values: Vec<Vec3> = match plain(doc, acc) {
        // In parallel: on big meshes this is a copy of tens of megabytes.
        Some((bytes, stride)) if acc.data_type() == DataType::F32 => (0..acc.count())
            .into_par_iter()
            .with_min_len(1 << 14)
            .map(|e| {
                let b = &bytes[e * stride..e * stride + 12];
                let f = |k: usize| f32::from_le_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]);
                Vec3::new(f(0), f(4), f(8))
            })
            .collect(),
        _ => read_floats::<3>(doc, acc)?
            .into_iter()
            .map(Vec3::from_array)
            .collect(),
    };
    // Whether all are finite in parallel, in pieces (no shared "first found" to check per
    // element); which one is not only when one is not.
    let finite = (values.par_chunks(1 << 14)).all(|piece| piece.iter().all(|v| v.is_finite()));
    if let Some(bad) = (!finite)
        .then(|| values.iter().position(|v| !v.is_finite()))
        .flatten()
    {
        return Err(doc.error(format!(
            "{what}: accessors[{}] element {bad} is not finite ({})",
            acc.index(),
            values[bad]
        )));
    }
    Ok(values)
}

/// The bytes and stride of an accessor with plain storage (a buffer view, not sparse), from
/// its first element on: the fast path for the common case. `check` made every element fit.
fn plain<'a>(doc: &'a Document, acc: &gltf::Accessor) -> Option<(&'a [u8], usize)> {
    if acc.sparse().is_some() {
        return None;
    }
    let view = acc.view()?;
    let bytes = doc.view_bytes(view.index())?.get(acc.offset()..)?;
    let elem = element_size(acc.data_type(), acc.dimensions()) as usize;
    Some((bytes, view.stride().unwrap_or(elem)))
}

/// Decode a VEC2 accessor (texture coordinates; normalization applied), refusing NaN and
/// infinities.
pub fn read_vec2(doc: &Document, acc: &gltf::Accessor, what: &str) -> Result<Vec<[f32; 2]>> {
    expect_dims(doc, acc, what, &[Dimensions::Vec2])?;
    let values = read_floats::<2>(doc, acc)?;
    if let Some(bad) = values.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
        return Err(doc.error(format!(
            "{what}: accessors[{}] element {bad} is not finite",
            acc.index()
        )));
    }
    Ok(values)
}

/// Decode a VEC3 or VEC4 accessor as four floats (a missing fourth component reads as 1).
pub fn read_vec4(doc: &Document, acc: &gltf::Accessor, what: &str) -> Result<Vec<[f32; 4]>> {
    expect_dims(doc, acc, what, &[Dimensions::Vec3, Dimensions::Vec4])?;
    if acc.dimensions() == Dimensions::Vec3 {
        return Ok(read_floats::<3>(doc, acc)?
            .into_iter()
            .map(|[a, b, c]| [a, b, c, 1.0])
            .collect());
    }
    read_floats::<4>(doc, acc)
}

/// Decode an integer VEC4 accessor (JOINTS_n) without conversion.
pub fn read_joints(doc: &Document, acc: &gltf::Accessor, what: &str) -> Result<Vec<[u16; 4]>> {
    expect_dims(doc, acc, what, &[Dimensions::Vec4])?;
    let widen = |v: Vec<[u8; 4]>| v.into_iter().map(|j| j.map(u16::from)).collect();
    match acc.data_type() {
        DataType::U8 => Ok(widen(items::<[u8; 4]>(doc, acc)?)),
        DataType::U16 => items::<[u16; 4]>(doc, acc),
        other => Err(doc.error(format!(
            "{what}: accessors[{}] has component type {other:?}, expected unsigned byte or short",
            acc.index()
        ))),
    }
}

/// A triangle list's whole triangles, and the 0 to 2 indices left after them.
pub type TriangleList = (Vec<[u32; 3]>, Vec<u32>);

/// A SCALAR U16 or U32 accessor with tightly packed storage read as a triangle list, in parallel:
/// its whole triangles, and the 0 to 2 indices left after them. `None` for any other storage
/// (read it with [`read_indices`]). What a big mesh's triangles take, without the list of
/// indices in between.
pub fn read_triangles(
    doc: &Document,
    acc: &gltf::Accessor,
    what: &str,
) -> Result<Option<TriangleList>> {
    expect_dims(doc, acc, what, &[Dimensions::Scalar])?;
    let Some((bytes, stride)) = plain(doc, acc) else {
        return Ok(None);
    };
    let n = acc.count();
    let triangles = match (acc.data_type(), stride) {
        (DataType::U16, 2) => triangles_of::<2>(&bytes[..2 * n], |b| {
            u32::from(u16::from_le_bytes([b[0], b[1]]))
        }),
        (DataType::U32, 4) => triangles_of::<4>(&bytes[..4 * n], |b| {
            u32::from_le_bytes([b[0], b[1], b[2], b[3]])
        }),
        _ => return Ok(None),
    };
    let trailing = (n / 3 * 3..n)
        .map(|e| match acc.data_type() {
            DataType::U16 => u32::from(u16::from_le_bytes([bytes[2 * e], bytes[2 * e + 1]])),
            _ => u32::from_le_bytes([
                bytes[4 * e],
                bytes[4 * e + 1],
                bytes[4 * e + 2],
                bytes[4 * e + 3],
            ]),
        })
        .collect();
    Ok(Some((triangles, trailing)))
}

/// The whole triangles of tightly packed indices of `N` bytes each.
fn triangles_of<const N: usize>(bytes: &[u8], read: impl Fn(&[u8]) -> u32 + Sync) -> Vec<[u32; 3]> {
    bytes
        .par_chunks_exact(3 * N)
        .with_min_len(1 << 14)
        .map(|t| [read(&t[..N]), read(&t[N..2 * N]), read(&t[2 * N..])])
        .collect()
}

/// Decode a SCALAR integer accessor as indices.
pub fn read_indices(doc: &Document, acc: &gltf::Accessor, what: &str) -> Result<Vec<u32>> {
    expect_dims(doc, acc, what, &[Dimensions::Scalar])?;
    if let Some((bytes, stride)) = plain(doc, acc) {
        let n = acc.count();
        match acc.data_type() {
            DataType::U16 => {
                return Ok((0..n)
                    .map(|e| u16::from_le_bytes([bytes[e * stride], bytes[e * stride + 1]]) as u32)
                    .collect());
            }
            DataType::U32 if stride == 4 => {
                let b = &bytes[..4 * n];
                return Ok(b
                    .chunks_exact(4)
                    .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                    .collect());
            }
            DataType::U32 => {
                return Ok((0..n)
                    .map(|e| {
                        let b = &bytes[e * stride..e * stride + 4];
                        u32::from_le_bytes([b[0], b[1], b[2], b[3]])
                    })
                    .collect());
            }
            _ => {}
        }
    }
    let values: Option<Vec<u32>> = match acc.data_type() {
        DataType::U8 => items::<u8>(doc, acc)?
            .into_iter()
            .map(Component::to_u32)
            .collect(),
        DataType::U16 => items::<u16>(doc, acc)?
            .into_iter()
            .map(Component::to_u32)
            .collect(),
        DataType::U32 => Some(items::<u32>(doc, acc)?),
        other => {
            return Err(doc.error(format!(
                "{what}: accessors[{}] has component type {other:?}; indices must be unsigned integers",
                acc.index()
            )));
        }
    };
    values.ok_or_else(|| doc.error(format!("{what}: accessors[{}] cannot be read", acc.index())))
}

/// Decode a SCALAR accessor as floats.
pub fn read_scalars(doc: &Document, acc: &gltf::Accessor, what: &str) -> Result<Vec<f32>> {
    expect_dims(doc, acc, what, &[Dimensions::Scalar])?;
    let normalized = acc.normalized();
    match acc.data_type() {
        DataType::F32 => items::<f32>(doc, acc),
        DataType::I8 => scalar::<i8>(doc, acc, normalized),
        DataType::U8 => scalar::<u8>(doc, acc, normalized),
        DataType::I16 => scalar::<i16>(doc, acc, normalized),
        DataType::U16 => scalar::<u16>(doc, acc, normalized),
        DataType::U32 => scalar::<u32>(doc, acc, normalized),
    }
}

fn scalar<T: Component>(
    doc: &Document,
    acc: &gltf::Accessor,
    normalized: bool,
) -> Result<Vec<f32>> {
    Ok(items::<T>(doc, acc)?
        .into_iter()
        .map(|c| c.to_f32(normalized))
        .collect())
}

/// Decode a MAT4 float accessor (inverse bind matrices). Sparse matrices are refused.
pub fn read_mat4(doc: &Document, acc: &gltf::Accessor, what: &str) -> Result<Vec<Mat4>> {
    expect_dims(doc, acc, what, &[Dimensions::Mat4])?;
    if acc.data_type() != DataType::F32 {
        return Err(doc.error(format!("{what}: accessors[{}] must be float", acc.index())));
    }
    if acc.sparse().is_some() {
        return Err(doc.error(format!(
            "{what}: accessors[{}]: sparse matrices are not supported",
            acc.index()
        )));
    }
    let Some(view) = acc.view() else {
        return Ok(vec![Mat4::ZERO; acc.count()]);
    };
    let bytes = doc
        .view_bytes(view.index())
        .ok_or_else(|| doc.error(format!("{what}: accessors[{}] cannot be read", acc.index())))?;
    // `check` guaranteed that every element lies inside the view.
    let stride = view.stride().unwrap_or(64);
    let mut out = Vec::with_capacity(acc.count());
    for e in 0..acc.count() {
        let start = acc.offset() + e * stride;
        let mut m = [0f32; 16];
        for (k, value) in m.iter_mut().enumerate() {
            let at = start + 4 * k;
            *value = f32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
        }
        out.push(Mat4::from_cols_array(&m));
    }
    Ok(out)
}
