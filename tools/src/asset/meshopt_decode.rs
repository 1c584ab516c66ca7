//! EXT_meshopt_compression on input: buffer views whose bytes live compressed in another
//! buffer are decoded (with the `meshopt` crate) into their fallback buffer, in memory only,
//! so that every pass can read them like plain data. The compressed bytes and the JSON are
//! kept as they are; celhull writes its own hull data uncompressed.

use crate::asset::document::{Document, Storage};
use crate::error::Result;
use serde_json::Value;

/// A fallback buffer may not claim more than this many times the compressed bytes it decodes from.
const MAX_EXPANSION: u64 = 256;

/// Decode every compressed view whose target buffer has no bytes of its own.
pub fn decode_fallbacks(doc: &mut Document) -> Result<()> {
    let views: Vec<(usize, Value, Value)> = doc
        .array("bufferViews")
        .iter()
        .enumerate()
        .filter_map(|(i, v)| {
            v.pointer("/extensions/EXT_meshopt_compression")
                .map(|e| (i, v.clone(), e.clone()))
        })
        .collect();
    let compressed_total: u64 = views
        .iter()
        .map(|(_, _, ext)| ext.get("byteLength").and_then(Value::as_u64).unwrap_or(0))
        .sum();
    for (i, view, ext) in &views {
        let target = view
            .get("buffer")
            .and_then(Value::as_u64)
            .unwrap_or(u64::MAX) as usize;
        if doc.buffers.get(target).map(|b| &b.storage) != Some(&Storage::Fallback) {
            continue; // the uncompressed bytes are in the file too: nothing to decode
        }
        let declared = doc.array("buffers")[target]
            .get("byteLength")
            .and_then(Value::as_u64)
            .unwrap_or(0);
        if declared > compressed_total.saturating_mul(MAX_EXPANSION).max(1 << 20) {
            return Err(doc.error(format!(
                "buffers[{target}] claims {declared} bytes, far more than the compressed data it comes from"
            )));
        }
        if doc.buffers[target].data.len() as u64 != declared {
            doc.buffers[target].data = vec![0; declared as usize];
        }
        let get = |k: &str| ext.get(k).and_then(Value::as_u64);
        let bad = |what: &str| {
            doc.error(format!(
                "bufferViews[{i}].extensions.EXT_meshopt_compression: {what}"
            ))
        };
        let (Some(source), Some(length), Some(stride), Some(count)) = (
            get("buffer"),
            get("byteLength"),
            get("byteStride"),
            get("count"),
        ) else {
            return Err(bad("buffer, byteLength, byteStride and count are required"));
        };
        let offset = get("byteOffset").unwrap_or(0);
        let src = doc
            .buffers
            .get(source as usize)
            .and_then(|b| b.data.get(offset as usize..(offset + length) as usize))
            .ok_or_else(|| bad("compressed range is outside its buffer"))?
            .to_vec();
        let dst_offset = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
        let dst_len = view.get("byteLength").and_then(Value::as_u64).unwrap_or(0) as usize;
        let size = count
            .checked_mul(stride)
            .ok_or_else(|| bad("count * byteStride overflows"))? as usize;
        if size > dst_len
            || dst_offset + dst_len > doc.buffers[target].data.len()
            || stride == 0
            || stride > 256
        {
            return Err(bad("decoded size does not fit the buffer view"));
        }
        let mode = ext.get("mode").and_then(Value::as_str).unwrap_or("");
        let filter = ext.get("filter").and_then(Value::as_str).unwrap_or("NONE");
        let decoded =
            decode(&src, count as usize, stride as usize, mode, filter).map_err(|e| bad(&e))?;
        doc.buffers[target].data[dst_offset..dst_offset + size].copy_from_slice(&decoded[..size]);
    }
    Ok(())
}

/// Decode one compressed stream into `count * stride` bytes.
fn decode(
    src: &[u8],
    count: usize,
    stride: usize,
    mode: &str,
    filter: &str,
) -> Result<Vec<u8>, String> {
    // u32 storage keeps the filters' 16- and 32-bit accesses aligned.
    let mut words = vec![0u32; (count * stride).div_ceil(4)];
    let dst = words.as_mut_ptr().cast::<std::ffi::c_void>();
    // SAFETY: `dst` has room for count * stride bytes; meshoptimizer's decoders validate the
    // encoded input and never write outside the destination they are given.
    let rc = unsafe {
        match mode {
            "ATTRIBUTES" => meshopt::ffi::meshopt_decodeVertexBuffer(
                dst,
                count,
                stride,
                src.as_ptr(),
                src.len(),
            ),
            "TRIANGLES" if stride == 2 || stride == 4 => {
                meshopt::ffi::meshopt_decodeIndexBuffer(dst, count, stride, src.as_ptr(), src.len())
            }
            "INDICES" if stride == 2 || stride == 4 => meshopt::ffi::meshopt_decodeIndexSequence(
                dst,
                count,
                stride,
                src.as_ptr(),
                src.len(),
            ),
            _ => {
                return Err(format!(
                    "unsupported mode {mode:?} with byteStride {stride}"
                ));
            }
        }
    };
    if rc != 0 {
        return Err(format!(
            "corrupt compressed data (meshoptimizer error {rc})"
        ));
    }
    // SAFETY: as above; each filter checks nothing but reads and writes count * stride bytes.
    unsafe {
        match (filter, stride) {
            ("NONE", _) => {}
            ("OCTAHEDRAL", 4 | 8) => meshopt::ffi::meshopt_decodeFilterOct(dst, count, stride),
            ("QUATERNION", 8) => meshopt::ffi::meshopt_decodeFilterQuat(dst, count, stride),
            ("EXPONENTIAL", s) if s % 4 == 0 => {
                meshopt::ffi::meshopt_decodeFilterExp(dst, count, stride)
            }
            ("COLOR", 4 | 8) => meshopt::ffi::meshopt_decodeFilterColor(dst, count, stride),
            _ => {
                return Err(format!(
                    "unsupported filter {filter:?} with byteStride {stride}"
                ));
            }
        }
    }
    let mut bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    bytes.truncate(count * stride);
    Ok(bytes)
}
