//! The cache key: what a baked file is a pure function of. A hash (BLAKE3) of the input's bytes,
//! of the files it refers to (buffers, images, MTL files and their textures), of the options
//! digest and of the celhull version. The bake record of every baked file holds it; an output
//! whose key matches is current.

use crate::asset::document::{BakeRecord, MARK};
use crate::asset::read::{self, LoadOptions};
use crate::asset::{glb, uri};
use crate::error::{Context, Error, Result};
use crate::settings::options::BakeOptions;
use serde::Deserialize;
use serde_json::Value;
use std::io::Read;
use std::path::{Path, PathBuf};

/// JSON chunks (or .gltf files) larger than this are not read to find a bake record.
const MAX_JSON: u64 = 256 << 20;

/// The key of one input with these options.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Key {
    /// The cache key (64 hex digits).
    pub cache_key: String,
    /// The options digest that went into it.
    pub options_digest: String,
    /// Bytes read: the input and the files it refers to.
    pub bytes_in: u64,
}

/// Hash `input` and the files it refers to with `options` and the celhull version.
///
/// Cost: one read and one BLAKE3 pass (about 1 GB/s per core) over the input and its files.
pub fn cache_key(input: &Path, options: &BakeOptions, load: &LoadOptions) -> Result<Key> {
    let mut key = KeyHasher::new(options);
    let (length, head) = hash_input(input, &mut key.hasher)?;
    (key.length, key.seen, key.head) = (length, length, head);
    Ok(key.finish(input, load))
}

/// A cache key computed from the input's bytes as a load reads them (a
/// [`read::Observer`]): the bake of a file that is not current reads it once, not once for
/// its key and once more for the bake. [`KeyHasher::finish`] adds the files it refers to.
pub struct KeyHasher {
    hasher: blake3::Hasher,
    options_digest: String,
    /// The input's length, and how much of it was seen.
    length: u64,
    seen: u64,
    /// What the scan for referenced files needs (see [`hash_input`]).
    head: Vec<u8>,
    /// How much of the input `head` keeps (`u64::MAX`: not known yet).
    head_length: u64,
}

impl KeyHasher {
    /// A key for `options`, waiting for the input's bytes.
    pub fn new(options: &BakeOptions) -> KeyHasher {
        let options_digest = options.digest();
        let mut hasher = blake3::Hasher::new();
        put(&mut hasher, b"celhull cache key 1");
        put(&mut hasher, env!("CARGO_PKG_VERSION").as_bytes());
        put(&mut hasher, options_digest.as_bytes());
        KeyHasher {
            hasher,
            options_digest,
            length: 0,
            seen: 0,
            head: Vec::new(),
            head_length: u64::MAX,
        }
    }

    /// Whether every byte of the input was seen.
    pub fn complete(&self) -> bool {
        self.seen == self.length
    }

    /// The key, with the files `input` refers to hashed in.
    pub fn finish(mut self, input: &Path, load: &LoadOptions) -> Key {
        let mut bytes_in = self.seen;
        for (name, file) in referenced_files(input, &self.head, load) {
            put(&mut self.hasher, name.as_bytes());
            match read::read_file(&file) {
                Ok(content) => {
                    bytes_in += content.len() as u64;
                    put(&mut self.hasher, &content);
                }
                // The bake will fail and say why; the key only has to differ from a present file's.
                Err(_) => put(&mut self.hasher, b"\0missing"),
            }
        }
        Key {
            cache_key: self.hasher.finalize().to_hex().to_string(),
            options_digest: self.options_digest,
            bytes_in,
        }
    }
}

impl read::Observer for KeyHasher {
    fn length(&mut self, length: u64) {
        self.length = length;
        self.hasher.update(&length.to_le_bytes());
    }

    fn bytes(&mut self, bytes: &[u8]) {
        // Pieces of a megabyte: spread over the cores (BLAKE3 is a tree hash; the key is the
        // same however the bytes are split).
        if bytes.len() >= 128 << 10 {
            self.hasher.update_rayon(bytes);
        } else {
            self.hasher.update(bytes);
        }
        // A GLB's header and JSON chunk, or any other file whole (as `hash_input` keeps).
        if self.seen == 0 && self.head_length == u64::MAX {
            self.head_length = if self.length >= 20 && bytes.len() >= 20 && glb::is_glb(bytes) {
                let json_len =
                    u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as u64;
                if 20 + json_len <= self.length && json_len <= MAX_JSON {
                    20 + json_len
                } else {
                    self.length
                }
            } else {
                self.length
            };
        }
        let keep = self
            .head_length
            .saturating_sub(self.seen)
            .min(bytes.len() as u64);
        self.head.extend_from_slice(&bytes[..keep as usize]);
        self.seen += bytes.len() as u64;
    }
}

/// Hash a part of the key: its length, then its bytes.
fn put(hasher: &mut blake3::Hasher, part: &[u8]) {
    hasher.update(&(part.len() as u64).to_le_bytes());
    hasher.update(part);
}

/// Whether `output` could be current for a key with `options_digest`: it has a complete bake
/// record of this celhull with these options. When it has not, no key of the input can match
/// its record, and the input need not be hashed before it is baked.
pub fn could_be_current(output: &Path, options_digest: &str) -> bool {
    output_record(output).is_some_and(|(record, complete)| {
        complete
            && record.version == env!("CARGO_PKG_VERSION")
            && record.options_digest.as_deref() == Some(options_digest)
    })
}

/// [`cache_key`] of a model held in memory: the key the file `input` would have if it held
/// `bytes` (the files it refers to are read from `input`'s folder).
pub fn cache_key_of_bytes(
    bytes: &[u8],
    input: &Path,
    options: &BakeOptions,
    load: &LoadOptions,
) -> Key {
    let mut key = KeyHasher::new(options);
    read::Observer::length(&mut key, bytes.len() as u64);
    read::Observer::bytes(&mut key, bytes);
    key.finish(input, load)
}

/// Hash the input's length and bytes into `hasher`, in one pass over one open file, and
/// return the length and what the scan for referenced files needs: a GLB's header and JSON
/// chunk (its binary chunk is streamed through the hash, never held), any other file whole.
fn hash_input(input: &Path, hasher: &mut blake3::Hasher) -> Result<(u64, Vec<u8>)> {
    let meta = std::fs::metadata(input).input_err(input, "cannot read")?;
    if meta.is_dir() || meta.len() > read::MAX_FILE_SIZE {
        // The same refusal as a load, in the same words.
        read::read_file(input)?;
    }
    let length = meta.len();
    hasher.update(&length.to_le_bytes());
    let mut file = std::fs::File::open(input).input_err(input, "cannot read")?;
    let mut header = [0u8; 20];
    let glb_json = if length >= 20 {
        file.read_exact(&mut header)
            .input_err(input, "cannot read")?;
        let json_len = u32::from_le_bytes([header[12], header[13], header[14], header[15]]) as u64;
        (glb::is_glb(&header) && 20 + json_len <= length && json_len <= MAX_JSON)
            .then_some(json_len)
    } else {
        None
    };
    let mut head = if length >= 20 {
        header.to_vec()
    } else {
        Vec::new()
    };
    let rest = match glb_json {
        Some(json_len) => {
            head.resize(20 + json_len as usize, 0);
            file.read_exact(&mut head[20..])
                .input_err(input, "cannot read")?;
            length - head.len() as u64
        }
        None => {
            file.read_to_end(&mut head)
                .input_err(input, "cannot read")?;
            0
        }
    };
    hasher.update(&head);
    let mut counted = Counted {
        inner: file.take(rest),
        bytes: 0,
    };
    hasher
        .update_reader(&mut counted)
        .input_err(input, "cannot read")?;
    if head.len() as u64 + counted.bytes != length {
        return Err(Error::input(input, "the file changed while it was read"));
    }
    Ok((length, head))
}

/// A reader that counts what it reads.
struct Counted<R> {
    inner: R,
    bytes: u64,
}

impl<R: Read> Read for Counted<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.bytes += n as u64;
        Ok(n)
    }
}

#[derive(Deserialize)]
struct UriOnly {
    uri: Option<String>,
}

/// The parts of a glTF's JSON that say what it refers to and how it was baked.
#[derive(Deserialize)]
struct Head {
    #[serde(default)]
    buffers: Vec<UriOnly>,
    #[serde(default)]
    images: Vec<UriOnly>,
    extras: Option<Value>,
}

fn head(json: &[u8]) -> Option<Head> {
    serde_json::from_slice(json).ok()
}

/// The JSON of a .gltf, or the JSON chunk of a GLB (whose binary chunk may be cut off).
fn json_of<'a>(bytes: &'a [u8], path: &Path) -> Option<&'a [u8]> {
    if glb::is_glb(bytes) {
        let len = u32::from_le_bytes(bytes.get(12..16)?.try_into().ok()?) as usize;
        (bytes.get(16..20)? == b"JSON").then_some(())?;
        bytes.get(20..20usize.checked_add(len)?)
    } else if read::extension(path) == "gltf" {
        Some(bytes)
    } else {
        None
    }
}

/// Files a model refers to by URI (glTF buffers and images; OBJ `mtllib` files and the `map_`
/// textures in them), by the name it uses and its path. A URI that cannot be resolved is left
/// out: the bake reports it.
pub fn referenced_files(input: &Path, bytes: &[u8], load: &LoadOptions) -> Vec<(String, PathBuf)> {
    let dir = input.parent().map(Path::to_path_buf).unwrap_or_default();
    let resolve = |name: &str, dir: &Path| match uri::resolve(name, dir, load.allow_external) {
        Ok(uri::Target::File(f)) => Some(f),
        _ => None,
    };
    let mut out = Vec::new();
    if let Some(json) = json_of(bytes, input) {
        if let Some(h) = head(json) {
            for u in h
                .buffers
                .iter()
                .chain(&h.images)
                .filter_map(|b| b.uri.as_deref())
            {
                if !uri::is_data(u)
                    && let Some(f) = resolve(u, &dir)
                {
                    out.push((u.to_string(), f));
                }
            }
        }
    } else if read::extension(input) == "obj" {
        let text = String::from_utf8_lossy(bytes);
        for name in statements(&text, "mtllib") {
            let Some(mtl) = resolve(&uri::encode_path(&name), &dir) else {
                continue;
            };
            let mtl_text = std::fs::read(&mtl).unwrap_or_default();
            let mtl_text = String::from_utf8_lossy(&mtl_text);
            out.push((name, mtl.clone()));
            for texture in statements(&mtl_text, "map_") {
                if let Some(t) = resolve(&uri::encode_path(&texture), &dir) {
                    out.push((texture, t));
                }
            }
        }
    }
    out
}

/// The last word of every line of `text` whose keyword starts with `keyword` (`\` as `/`).
fn statements(text: &str, keyword: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| {
            let l = l.trim();
            let (word, rest) = l.split_once(char::is_whitespace)?;
            (word.starts_with(keyword) && !rest.trim().is_empty()).then(|| {
                rest.split_whitespace()
                    .last()
                    .unwrap_or_default()
                    .replace('\\', "/")
            })
        })
        .collect()
}

/// The bake record of an output file, read from its JSON (a GLB's JSON chunk only), and
/// whether every file it refers to exists.
pub fn output_record(output: &Path) -> Option<(BakeRecord, bool)> {
    let mut file = std::fs::File::open(output).ok()?;
    let mut header = [0u8; 20];
    let json = if file.read_exact(&mut header).is_ok() && &header[..4] == b"glTF" {
        let len = u32::from_le_bytes([header[12], header[13], header[14], header[15]]) as u64;
        if &header[16..20] != b"JSON" || len > MAX_JSON {
            return None;
        }
        let mut json = vec![0; len as usize];
        file.read_exact(&mut json).ok()?;
        json
    } else {
        if std::fs::metadata(output).ok()?.len() > MAX_JSON {
            return None;
        }
        std::fs::read(output).ok()?
    };
    let h = head(&json)?;
    let record = h.extras.as_ref()?.get(MARK)?;
    let record = BakeRecord::deserialize(record).ok()?;
    let dir = output.parent().map(Path::to_path_buf).unwrap_or_default();
    let complete = h
        .buffers
        .iter()
        .chain(&h.images)
        .filter_map(|b| b.uri.as_deref())
        .filter(|u| !uri::is_data(u))
        .all(|u| match uri::resolve(u, &dir, true) {
            Ok(uri::Target::File(f)) => f.is_file(),
            _ => true,
        });
    Some((record, complete))
}

/// Whether `output` is current for `key`, and if not, why not.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Freshness {
    /// It exists and its cache key matches.
    Current,
    /// There is no output (or no file it refers to, or it has no bake record).
    Missing(String),
    /// It was baked from other bytes, with other options or by another celhull.
    Stale(String),
}

/// Compare `output`'s recorded key with `key`.
pub fn freshness(output: &Path, key: &Key) -> Freshness {
    if !output.exists() {
        return Freshness::Missing("no output".into());
    }
    let Some((record, complete)) = output_record(output) else {
        return Freshness::Stale("the output has no bake record".into());
    };
    if !complete {
        return Freshness::Missing("a file the output refers to is missing".into());
    }
    if record.cache_key.as_deref() == Some(key.cache_key.as_str()) {
        return Freshness::Current;
    }
    let why = if record.version != env!("CARGO_PKG_VERSION") {
        format!("baked by celhull {}", record.version)
    } else if record.options_digest.as_deref() != Some(key.options_digest.as_str()) {
        "the options changed".to_string()
    } else {
        "the input changed".to_string()
    };
    Freshness::Stale(why)
}
