//! The GLB layout: a GLB carries one binary chunk, so every buffer with bytes is merged into
//! buffer 0 (other buffers would need data: URIs, which validators flag), file and data:
//! images are embedded as buffer views after the input's own bytes, and celhull's hull data
//! goes last, so that `strip` only has to cut the chunk short. Moved bytes keep their
//! alignment modulo 16. Buffers with no bytes of their own (meshopt fallbacks) stay, after the
//! BIN buffer. Four steps: [`plan_segments`], [`embed_images`], [`relocate_views`],
//! [`rewrite_buffers`]; [`glb_parts`] runs them.

use crate::asset::document::{BakeRecord, Document, ImageSource, MARK, Storage};
use crate::asset::uri;
use crate::error::{Context, Result};
use serde_json::{Map, Value, json};
use std::path::Path;

/// The BIN chunk of a GLB, as parts at byte offsets.
pub(super) struct Bin<'a> {
    parts: Vec<(usize, &'a [u8])>,
    images: Vec<(usize, Vec<u8>)>,
}

impl Bin<'_> {
    /// The chunk's bytes in order, with zero padding between parts.
    pub(super) fn slices(&self) -> Vec<&[u8]> {
        const ZEROS: [u8; 16] = [0; 16];
        let mut out: Vec<&[u8]> = Vec::new();
        let mut end = 0;
        let mut all: Vec<(usize, &[u8])> = self
            .parts
            .iter()
            .map(|(s, b)| (*s, *b))
            .chain(self.images.iter().map(|(s, b)| (*s, b.as_slice())))
            .collect();
        all.sort_by_key(|p| p.0);
        for (start, bytes) in all {
            out.push(&ZEROS[..start - end]);
            out.push(bytes);
            end = start + bytes.len();
        }
        out
    }
}

/// A run of bytes of one input buffer placed in the BIN chunk.
struct Segment {
    buffer: usize,
    start: usize,
    end: usize,
    dest: usize,
}

/// An image embedded into the chunk: its index, where its bytes go, and its media type.
struct EmbeddedImage {
    image: usize,
    start: usize,
    bytes: Vec<u8>,
    mime: Option<&'static str>,
}

/// The first position at or after `at` that is congruent to `like` modulo 16, so that data
/// moved there keeps every alignment it had.
fn place(at: usize, like: usize) -> usize {
    let aligned = at.next_multiple_of(16) + like % 16;
    if aligned >= 16 && aligned - 16 >= at {
        aligned - 16
    } else {
        aligned
    }
}

/// The GLB's JSON text and BIN chunk for `doc` (`path` names the output in errors).
pub(super) fn glb_parts<'a>(doc: &'a Document, path: &Path) -> Result<(Vec<u8>, Option<Bin<'a>>)> {
    let mut json = doc.json.clone();
    let bin = layout(doc, &mut json)?;
    let text = serde_json::to_vec(&json).output_err(path, "cannot serialize JSON")?;
    Ok((text, bin))
}

/// Lay `doc` out as one BIN chunk, rewriting `json` (a copy of the document's) to match.
fn layout<'a>(doc: &'a Document, json: &mut Map<String, Value>) -> Result<Option<Bin<'a>>> {
    let data: Vec<usize> = (0..doc.buffers.len())
        .filter(|&i| doc.buffers[i].storage != Storage::Fallback)
        .collect();
    let has_images = doc
        .images
        .iter()
        .any(|i| matches!(i, ImageSource::File(_) | ImageSource::DataUri));
    if data.is_empty() && !has_images {
        return Ok(None);
    }
    let record = BakeRecord::of(json).unwrap_or_default();
    // 1. The input's own bytes first, then (2.) the embedded images, then the hull data.
    let (mut segments, mut end) = plan_segments(doc, &record, &data, Part::Original, 0);
    let images = embed_images(doc, json, &mut end)?;
    let content_end = end;
    let (hull, end) = plan_segments(doc, &record, &data, Part::Added, end);
    segments.extend(hull);
    // 3. Every view (and meshopt's compressed source) points into the merged buffer.
    let fallbacks: Vec<usize> = (0..doc.buffers.len())
        .filter(|i| !data.contains(i))
        .collect();
    relocate_views(json, &segments, &fallbacks);
    // 4. One buffer with bytes, then the fallbacks; images read from their views.
    rewrite_buffers(json, &data, &fallbacks, end);
    point_images_at_views(json, &images);
    // The marker now describes the merged buffer: everything before the hull data is original.
    if let Some(Value::Object(m)) = json.get_mut("extras").and_then(|e| e.get_mut(MARK)) {
        m.insert("bufferByteLengths".into(), json!({"0": content_end}));
        m.remove("createdBuffers");
    }
    let parts = segments
        .iter()
        .map(|s| (s.dest, &doc.buffers[s.buffer].data[s.start..s.end]))
        .collect();
    let images = images.into_iter().map(|i| (i.start, i.bytes)).collect();
    Ok(Some(Bin { parts, images }))
}

/// Which bytes of the buffers [`plan_segments`] places.
#[derive(Clone, Copy, PartialEq)]
enum Part {
    /// What each buffer held before the bake (the bake record's lengths).
    Original,
    /// What the bake appended, and the buffers it created.
    Added,
}

/// Place `part` of every data buffer in the chunk from byte `end` on, keeping each run's
/// alignment modulo 16; returns the runs and the new end.
fn plan_segments(
    doc: &Document,
    record: &BakeRecord,
    data: &[usize],
    part: Part,
    mut end: usize,
) -> (Vec<Segment>, usize) {
    let created = &record.created_buffers;
    let original_len = |i: usize| {
        let len = doc.buffers[i].data.len();
        record
            .buffer_byte_lengths
            .get(&i)
            .map_or(len, |&l| (l as usize).min(len))
    };
    let mut segments = Vec::new();
    for &i in data {
        let len = doc.buffers[i].data.len();
        let (start, stop) = match (part, created.contains(&i)) {
            (Part::Original, false) => (0, original_len(i)),
            (Part::Added, true) => (0, len),
            (Part::Added, false) if original_len(i) < len => (original_len(i), len),
            _ => continue,
        };
        let dest = place(end, start);
        segments.push(Segment {
            buffer: i,
            start,
            end: stop,
            dest,
        });
        end = dest + (stop - start);
    }
    (segments, end)
}

/// Read every file and data: image and place it at `end` and after (4-byte aligned).
fn embed_images(
    doc: &Document,
    json: &Map<String, Value>,
    end: &mut usize,
) -> Result<Vec<EmbeddedImage>> {
    let mut out = Vec::new();
    for (i, source) in doc.images.iter().enumerate() {
        let bytes = match source {
            ImageSource::File(file) => std::fs::read(file).input_err(file, "cannot read image")?,
            ImageSource::DataUri => {
                let text = json["images"][i]["uri"].as_str().unwrap_or_default();
                uri::decode_data(text)
                    .map_err(|e| doc.error(format!("images[{i}]: {e}")))?
                    .1
            }
            _ => continue,
        };
        let start = end.next_multiple_of(4);
        *end = start + bytes.len();
        let mime = uri::sniff_image_mime(&bytes);
        out.push(EmbeddedImage {
            image: i,
            start,
            bytes,
            mime,
        });
    }
    Ok(out)
}

/// Point every buffer view (and meshopt's compressed source) at its bytes' new place: buffer
/// 0 at the moved offset, or the fallback's new index. Values are replaced in place, keeping
/// key order, and only when they change.
fn relocate_views(json: &mut Map<String, Value>, segments: &[Segment], fallbacks: &[usize]) {
    let relocate = |object: &mut Map<String, Value>| {
        let Some(old) = object
            .get("buffer")
            .and_then(Value::as_u64)
            .map(|b| b as usize)
        else {
            return;
        };
        let set = |object: &mut Map<String, Value>, key: &str, value: usize| {
            if object.get(key).and_then(Value::as_u64) != Some(value as u64) {
                object.insert(key.into(), json!(value));
            }
        };
        if let Some(f) = fallbacks.iter().position(|&f| f == old) {
            set(object, "buffer", 1 + f);
            return;
        }
        let offset = object
            .get("byteOffset")
            .and_then(Value::as_u64)
            .unwrap_or(0) as usize;
        let Some(seg) = segments
            .iter()
            .find(|s| s.buffer == old && offset >= s.start && offset < s.end.max(s.start + 1))
        else {
            return;
        };
        let moved = seg.dest + offset - seg.start;
        set(object, "buffer", 0);
        if moved != 0 || object.contains_key("byteOffset") {
            set(object, "byteOffset", moved);
        }
    };
    for view in json
        .get_mut("bufferViews")
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
        .filter_map(Value::as_object_mut)
    {
        relocate(view);
        if let Some(Value::Object(ext)) = view
            .get_mut("extensions")
            .and_then(|e| e.get_mut("EXT_meshopt_compression"))
        {
            relocate(ext);
        }
    }
}

/// The buffers of the GLB: the first data buffer's JSON, without a URI and `end` bytes long,
/// then the fallbacks as they were.
fn rewrite_buffers(json: &mut Map<String, Value>, data: &[usize], fallbacks: &[usize], end: usize) {
    let old: Vec<Value> = json
        .get("buffers")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let mut merged = data
        .first()
        .and_then(|&i| old.get(i))
        .and_then(Value::as_object)
        .cloned()
        .unwrap_or_default();
    merged.remove("uri");
    merged.insert("byteLength".into(), json!(end));
    let mut buffers = vec![Value::Object(merged)];
    buffers.extend(fallbacks.iter().filter_map(|&f| old.get(f).cloned()));
    json.insert("buffers".into(), Value::Array(buffers));
}

/// A buffer view for each embedded image, and the image read from it (its media type kept,
/// or sniffed from its bytes, or taken from its file name).
fn point_images_at_views(json: &mut Map<String, Value>, images: &[EmbeddedImage]) {
    for image in images {
        let views = json.entry("bufferViews").or_insert_with(|| json!([]));
        let Value::Array(views) = views else { continue };
        views
            .push(json!({"buffer": 0, "byteOffset": image.start, "byteLength": image.bytes.len()}));
        let view_index = views.len() - 1;
        if let Some(Value::Object(entry)) =
            json.get_mut("images").and_then(|a| a.get_mut(image.image))
        {
            let uri_text = entry.remove("uri");
            entry.insert("bufferView".into(), json!(view_index));
            if !entry.contains_key("mimeType") {
                let mime = image
                    .mime
                    .map(str::to_string)
                    .or_else(|| {
                        uri_text
                            .as_ref()
                            .and_then(Value::as_str)
                            .map(mime_from_name)
                    })
                    .unwrap_or_else(|| "image/png".into());
                entry.insert("mimeType".into(), json!(mime));
            }
        }
    }
}

fn mime_from_name(name: &str) -> String {
    let lower = name.to_ascii_lowercase();
    if lower.ends_with(".jpg") || lower.ends_with(".jpeg") {
        "image/jpeg".into()
    } else if lower.ends_with(".webp") {
        "image/webp".into()
    } else if lower.ends_with(".ktx2") {
        "image/ktx2".into()
    } else {
        "image/png".into()
    }
}
