//! Reading .gltf, .glb and .obj files into a [`Document`], checking everything a later pass
//! relies on, so that bad input fails here with one clear line instead of panicking later.

use crate::asset::document::{Buffer, Container, Document, ImageSource, Storage};
use crate::asset::read::{LoadOptions, Observer, extension, read_file, read_file_observed};
use crate::asset::{accessor, glb, meshopt_decode, obj, uri};
use crate::error::{Context, Error, Result};
use serde_json::Value;
use std::path::Path;

/// Read a glTF, GLB (VRM) or OBJ file, recognised by its content (see [`container_of`]).
pub fn load(path: &Path, options: &LoadOptions) -> Result<Document> {
    from_bytes(read_file(path)?, path, options)
}

/// [`load`], handing `observer` the input file's bytes as they are read (a hash of the input,
/// such as a batch's cache key, then costs no second read). Only the file at `path` is
/// observed, not the buffers and images it refers to.
pub fn load_observed(
    path: &Path,
    options: &LoadOptions,
    observer: &mut dyn Observer,
) -> Result<Document> {
    from_bytes(read_file_observed(path, observer)?, path, options)
}

/// Read the bytes of a glTF, GLB (VRM) or OBJ model as [`load`] reads the file `path` (which
/// names it, anchors relative URIs and, for OBJ and its MTL files, must end in `.obj`).
pub fn from_bytes(bytes: Vec<u8>, path: &Path, options: &LoadOptions) -> Result<Document> {
    match container_of(&bytes, path)? {
        Container::Obj => obj::import(&bytes, path, options),
        Container::Glb | Container::Gltf => from_vec(bytes, path, options),
    }
}

/// What container `bytes` (the start of the file at `path` is enough) are: GLB when they
/// start with the GLB magic, whatever the name (`.vrm`, `.glb`, a tool's own extension);
/// glTF when they start like JSON; OBJ when the name ends in `.obj`. Anything else is
/// refused with the reason.
pub fn container_of(bytes: &[u8], path: &Path) -> Result<Container> {
    if glb::is_glb(bytes) {
        return Ok(Container::Glb);
    }
    let ext = extension(path);
    if ext == "obj" {
        return Ok(Container::Obj);
    }
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    // A .gltf is read as JSON whatever it starts with, so that its error says what is wrong.
    if ext == "gltf" || text.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{') {
        return Ok(Container::Gltf);
    }
    Err(Error::input(
        path,
        match ext.as_str() {
            "glb" | "vrm" => "not a GLB file (it does not start with the glTF magic)",
            _ => "unsupported file type: not GLB (no glTF magic), not glTF JSON and not named .obj",
        },
    ))
}

/// The container of the file at `path`, from its first bytes (see [`container_of`]).
pub fn sniff(path: &Path) -> Result<Container> {
    use std::io::Read;
    let mut head = Vec::with_capacity(256);
    std::fs::File::open(path)
        .and_then(|f| f.take(256).read_to_end(&mut head))
        .input_err(path, "cannot read")?;
    container_of(&head, path)
}

/// Parse glTF JSON or GLB bytes; `path` names the file and anchors relative URIs.
pub fn from_slice(bytes: &[u8], path: &Path, options: &LoadOptions) -> Result<Document> {
    from_vec(bytes.to_vec(), path, options)
}

/// [`from_slice`], reusing the allocation of `bytes` for a GLB's binary chunk (no copy of the
/// largest part of the file).
pub fn from_vec(mut bytes: Vec<u8>, path: &Path, options: &LoadOptions) -> Result<Document> {
    let container = if glb::is_glb(&bytes) {
        Container::Glb
    } else {
        Container::Gltf
    };
    let (json_range, bin_range) = if container == Container::Glb {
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
        container,
        warnings: Vec::new(),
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
