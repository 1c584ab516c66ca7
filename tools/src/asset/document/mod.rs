//! The lossless document: the glTF JSON exactly as read (unknown properties, extensions and key
//! order kept) plus the bytes of every buffer. Passes read it through a typed view of the parts
//! celhull needs ([`Document::typed`]) and change it only by appending objects (buffer views and
//! accessors through the `push_*` methods), so every existing index stays valid.

mod append;
mod images;
mod marks;
mod typed;

pub use marks::{
    BakeRecord, MARK, Role, ScreenReference, SkipReason, Skipped, mark, mark_of, role_of, stamp,
};

use crate::error::Error;
use serde_json::{Map, Value, json};
use std::path::{Path, PathBuf};

/// A glTF asset held losslessly in memory.
#[derive(Debug, Clone)]
pub struct Document {
    /// The root JSON object, as read.
    pub json: Map<String, Value>,
    /// One entry per `buffers[i]`, in order.
    pub buffers: Vec<Buffer>,
    /// One entry per `images[i]`, in order.
    pub images: Vec<ImageSource>,
    /// The file this document was read from (used in messages).
    pub path: PathBuf,
    /// The folder relative URIs resolve against.
    pub base_dir: PathBuf,
    /// The container the input came in, which an output keeps unless its name asks for
    /// another (`-o x.vrm` of a VRM writes GLB).
    pub container: Container,
    /// What reading the input noticed that the user should know (a missing MTL file, say);
    /// shown unless `-q`.
    pub warnings: Vec<String>,
}

/// The container of an input, recognised by content (see `load::sniff`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Container {
    /// Binary glTF (also VRM, and any file that starts with the GLB magic).
    Glb,
    /// glTF JSON.
    Gltf,
    /// Wavefront OBJ, imported.
    Obj,
}

/// The bytes of one buffer and where they live.
#[derive(Debug, Clone)]
pub struct Buffer {
    /// The buffer's bytes (exactly `byteLength` of them once appended to).
    pub data: Vec<u8>,
    /// Where the bytes came from, which decides how they are written back.
    pub storage: Storage,
    /// Whether bytes were appended or removed since loading.
    pub changed: bool,
}

/// Where a buffer's bytes are stored in the input.
#[derive(Debug, Clone, PartialEq)]
pub enum Storage {
    /// The BIN chunk of a GLB file.
    GlbChunk,
    /// An inline base64 data: URI.
    DataUri,
    /// A file beside the glTF; the path is resolved.
    File(PathBuf),
    /// A buffer with no bytes of its own in the file (an `EXT_meshopt_compression` fallback);
    /// `data` holds the decoded contents for reading and is never written.
    Fallback,
    /// A buffer created by celhull.
    New,
}

/// Where an image's bytes are stored in the input.
#[derive(Debug, Clone, PartialEq)]
pub enum ImageSource {
    /// In a buffer view (GLB style).
    BufferView,
    /// An inline data: URI.
    DataUri,
    /// A file beside the glTF; the path is resolved.
    File(PathBuf),
    /// No source we can read (no `uri` and no `bufferView`).
    Missing,
}

/// The glTF component types, as numbers.
pub mod component {
    /// 5120
    pub const I8: u64 = 5120;
    /// 5121
    pub const U8: u64 = 5121;
    /// 5122
    pub const I16: u64 = 5122;
    /// 5123
    pub const U16: u64 = 5123;
    /// 5125
    pub const U32: u64 = 5125;
    /// 5126
    pub const F32: u64 = 5126;
}

impl Document {
    /// An empty glTF 2.0 document, for importers.
    pub fn new(path: &Path, generator: &str) -> Document {
        let mut json = Map::new();
        json.insert(
            "asset".into(),
            json!({"version": "2.0", "generator": generator}),
        );
        Document {
            json,
            buffers: Vec::new(),
            images: Vec::new(),
            path: path.to_path_buf(),
            base_dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            container: Container::Glb,
            warnings: Vec::new(),
        }
    }

    /// The array `name` of the root (e.g. `"accessors"`), empty if absent.
    pub fn array(&self, name: &str) -> &[Value] {
        match self.json.get(name) {
            Some(Value::Array(items)) => items,
            _ => &[],
        }
    }

    /// The array `name` of the root, created if absent.
    pub fn array_mut(&mut self, name: &str) -> &mut Vec<Value> {
        let slot = self
            .json
            .entry(name.to_string())
            .or_insert_with(|| Value::Array(Vec::new()));
        if !slot.is_array() {
            *slot = Value::Array(Vec::new());
        }
        match slot {
            Value::Array(items) => items,
            _ => unreachable!("just made an array"),
        }
    }

    /// Append `value` to the root array `name` and return its index.
    pub fn push(&mut self, name: &str, value: Value) -> usize {
        let items = self.array_mut(name);
        items.push(value);
        items.len() - 1
    }

    /// The buffer that receives appended data: buffer 0 when it holds real bytes, otherwise a
    /// new buffer (created on first use).
    pub fn append_buffer(&mut self) -> usize {
        if let Some(first) = self.buffers.first()
            && first.storage != Storage::Fallback
        {
            return 0;
        }
        if let Some(i) = self.buffers.iter().position(|b| b.storage == Storage::New) {
            return i;
        }
        let index = self.push("buffers", json!({"byteLength": 0}));
        self.buffers.push(Buffer {
            data: Vec::new(),
            storage: Storage::New,
            changed: true,
        });
        index
    }

    /// Append `bytes` as a new buffer view (4-byte aligned) and return the view's index.
    ///
    /// `target` is the GPU binding hint (34962 vertices, 34963 indices); `extras` marks it.
    pub fn push_view(&mut self, bytes: &[u8], target: Option<u32>, extras: Option<Value>) -> usize {
        self.push_view_with(bytes.len(), target, extras, |out| {
            out.copy_from_slice(bytes)
        })
    }

    /// [`Document::push_view`] for `len` bytes that `fill` writes straight into the buffer.
    pub fn push_view_with(
        &mut self,
        len: usize,
        target: Option<u32>,
        extras: Option<Value>,
        fill: impl FnOnce(&mut [u8]),
    ) -> usize {
        let buffer = self.append_buffer();
        let data = &mut self.buffers[buffer].data;
        let offset = data.len().next_multiple_of(4);
        data.resize(offset + len, 0);
        fill(&mut data[offset..]);
        let length = data.len();
        self.buffers[buffer].changed = true;
        if let Some(Value::Object(b)) = self.array_mut("buffers").get_mut(buffer) {
            b.insert("byteLength".into(), json!(length));
        }
        let mut view = Map::new();
        view.insert("buffer".into(), json!(buffer));
        if offset != 0 {
            view.insert("byteOffset".into(), json!(offset));
        }
        view.insert("byteLength".into(), json!(len));
        if let Some(target) = target {
            view.insert("target".into(), json!(target));
        }
        if let Some(extras) = extras {
            view.insert("extras".into(), extras);
        }
        self.push("bufferViews", Value::Object(view))
    }

    /// The bytes of buffer view `index` (no stride applied), if in range.
    pub fn view_bytes(&self, index: usize) -> Option<&[u8]> {
        let view = self.array("bufferViews").get(index)?;
        let buffer = view.get("buffer")?.as_u64()? as usize;
        let offset = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
        let length = view.get("byteLength")?.as_u64()? as usize;
        self.buffers
            .get(buffer)?
            .data
            .get(offset..offset.checked_add(length)?)
    }

    /// Add `name` to `extensionsUsed` (and `extensionsRequired` if `required`); returns whether
    /// it was added to `extensionsUsed` (false if already listed).
    pub fn use_extension(&mut self, name: &str, required: bool) -> bool {
        let added = add_unique(self.array_mut("extensionsUsed"), name);
        if required {
            add_unique(self.array_mut("extensionsRequired"), name);
        }
        added
    }

    /// An error about this document's file.
    pub fn error(&self, message: impl Into<String>) -> Error {
        Error::input(&self.path, message)
    }
}

fn add_unique(list: &mut Vec<Value>, name: &str) -> bool {
    if list.iter().any(|v| v.as_str() == Some(name)) {
        return false;
    }
    list.push(Value::String(name.to_string()));
    true
}
