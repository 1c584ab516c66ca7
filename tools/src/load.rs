//! Reading .gltf, .glb and .obj files into a [`Document`], checking everything a later pass
//! relies on, so that bad input fails here with one clear line instead of panicking later.

use crate::document::{Buffer, Document, ImageSource, Storage};
use crate::error::{Context, Error, Result};
use crate::{accessor, glb, meshopt_decode, obj, uri};
use serde_json::Value;
use std::path::Path;

/// Options for reading an input.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Allow buffer and image URIs that leave the input's folder (absolute paths, `..`).
    pub allow_external: bool,
}

/// Inputs larger than this are refused before reading (GLB's own limit is 4 GiB).
pub const MAX_FILE_SIZE: u64 = 4 << 30;

/// Read a .gltf, .glb or .obj file.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Document> {
    let ext = extension(path);
    if ext == "obj" {
        return obj::import(path, options);
    }
    if ext != "gltf" && ext != "glb" {
        return Err(Error::input(
            path,
            "unsupported file type (expected .gltf, .glb or .obj)",
        ));
    }
    let bytes = read_file(path)?;
    from_vec(bytes, path, options)
}

/// The lower-case extension of `path` ("" if none).
pub fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// Read a whole file, refusing sizes no glTF can have.
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).input_err(path, "cannot read")?;
    if meta.is_dir() {
        return Err(Error::input(path, "is a directory, not a file"));
    }
    if meta.len() > MAX_FILE_SIZE {
        return Err(Error::input(
            path,
            format!("file is {} bytes, over the 4 GiB limit", meta.len()),
        ));
    }
    std::fs::read(path).input_err(path, "cannot read")
}

/// Parse glTF JSON or GLB bytes; `path` names the file and anchors relative URIs.
pub fn from_slice(bytes: &[u8], path: &Path, options: &LoadOptions) -> Result<Document> {
    from_vec(bytes.to_vec(), path, options)
}

/// [`from_slice`], reusing the allocation of `bytes` for a GLB's binary chunk (no copy of the
/// largest part of the file).
pub fn from_vec(mut bytes: Vec<u8>, path: &Path, options: &LoadOptions) -> Result<Document> {
    let (json_range, bin_range) = if glb::is_glb(&bytes) {
        let chunks = glb::parse(&bytes).map_err(|e| Error::input(path, e))?;
        let at = |s: &[u8]| s.as_ptr() as usize - bytes.as_ptr() as usize;
        let json = at(chunks.json)..at(chunks.json) + chunks.json.len();
        (json, chunks.bin.map(|b| at(b)..at(b) + b.len()))
    } else {
        (0..bytes.len(), None)
    };
    let json_bytes = &bytes[json_range];
    let value: Value = serde_json::from_slice(json_bytes).input_err(path, "bad JSON")?;
    let Value::Object(json) = value else {
        return Err(Error::input(path, "the glTF JSON is not an object"));
    };
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut doc = Document {
        json,
        buffers: Vec::new(),
        images: Vec::new(),
        path: path.to_path_buf(),
        base_dir,
    };
    let typed = doc.typed()?;
    let bin = bin_range.map(|r| {
        bytes.truncate(r.end);
        bytes.drain(..r.start);
        bytes
    });
    load_buffers(&mut doc, bin, options)?;
    load_images(&mut doc, options)?;
    meshopt_decode::decode_fallbacks(&mut doc)?;
    accessor::check_all(&doc, &typed)?;
    Ok(doc)
}

fn load_buffers(doc: &mut Document, mut bin: Option<Vec<u8>>, options: &LoadOptions) -> Result<()> {
    let entries: Vec<Value> = doc.array("buffers").to_vec();
    for (i, entry) in entries.iter().enumerate() {
        let declared = entry.get("byteLength").and_then(Value::as_u64).unwrap_or(0);
        let is_fallback = entry
            .pointer("/extensions/EXT_meshopt_compression/fallback")
            .and_then(Value::as_bool)
            == Some(true);
        let uri = entry.get("uri").and_then(Value::as_str);
        let (mut data, storage) = match uri {
            None if i == 0 && bin.is_some() => (bin.take().unwrap_or_default(), Storage::GlbChunk),
            None if is_fallback => (Vec::new(), Storage::Fallback),
            None => {
                return Err(doc.error(format!(
                    "buffers[{i}] has no uri and is not the GLB binary chunk"
                )));
            }
            Some(uri) => match uri::resolve(uri, &doc.base_dir, options.allow_external)
                .map_err(|e| doc.error(format!("buffers[{i}]: {e}")))?
            {
                uri::Target::Data { bytes, .. } => (bytes, Storage::DataUri),
                uri::Target::File(file) => {
                    let bytes = read_file(&file).map_err(|e| {
                        doc.error(format!("buffers[{i}]: {}: {}", file.display(), e.message))
                    })?;
                    (bytes, Storage::File(file))
                }
            },
        };
        if storage != Storage::Fallback {
            if (data.len() as u64) < declared {
                return Err(doc.error(format!(
                    "buffers[{i}] declares byteLength {declared} but has only {} bytes (truncated?)",
                    data.len()
                )));
            }
            // Bytes past byteLength (GLB chunk padding) are not part of the buffer.
            data.truncate(declared as usize);
        }
        doc.buffers.push(Buffer {
            data,
            storage,
            changed: false,
        });
    }
    Ok(())
}

fn load_images(doc: &mut Document, options: &LoadOptions) -> Result<()> {
    let entries: Vec<Value> = doc.array("images").to_vec();
    for (i, entry) in entries.iter().enumerate() {
        let source = if entry.get("bufferView").is_some() {
            ImageSource::BufferView
        } else if let Some(uri) = entry.get("uri").and_then(Value::as_str) {
            match uri::resolve(uri, &doc.base_dir, options.allow_external)
                .map_err(|e| doc.error(format!("images[{i}]: {e}")))?
            {
                uri::Target::Data { .. } => ImageSource::DataUri,
                uri::Target::File(file) => {
                    if !file.is_file() {
                        return Err(
                            doc.error(format!("images[{i}]: cannot find {}", file.display()))
                        );
                    }
                    ImageSource::File(file)
                }
            }
        } else {
            ImageSource::Missing
        };
        doc.images.push(source);
    }
    Ok(())
}
