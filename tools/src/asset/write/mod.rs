//! Pass 6, write: a document to .glb (self-contained: buffer 0 becomes the BIN chunk, images
//! are embedded) or .gltf (with its .bin and images beside it), atomically: every file is
//! written to a temporary file in its folder, synced, then renamed over the target.

mod layout;

use crate::asset::document::{Container, Document, ImageSource, Storage};
use crate::asset::{glb, read, uri};
use crate::error::{Context, Error, Result};
use layout::Bin;
use serde_json::{Map, Value, json};
use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Options for writing.
#[derive(Debug, Clone, Default)]
pub struct SaveOptions {
    /// Allow replacing the input's own files (`--in-place`).
    pub in_place: bool,
}

/// Output container.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Binary glTF.
    Glb,
    /// JSON glTF with files beside it.
    Gltf,
}

impl Format {
    /// The format of an output at `path` for the input at `input` (in `container`): what the
    /// name asks for (`.glb` and `.vrm` are GLB, `.gltf` is JSON), else, when the output has
    /// the input's own extension (a tool's own name for GLB), the input's container; `None`
    /// otherwise (`-o x.fbx` is refused, not written as a GLB under another format's name).
    pub fn for_output(path: &Path, input: &Path, container: Container) -> Option<Format> {
        let ext = read::extension(path);
        match ext.as_str() {
            "glb" | "vrm" => Some(Format::Glb),
            "gltf" => Some(Format::Gltf),
            _ if !ext.is_empty() && ext == read::extension(input) => match container {
                Container::Glb => Some(Format::Glb),
                Container::Gltf => Some(Format::Gltf),
                Container::Obj => None,
            },
            _ => None,
        }
    }
}

/// A file to write: its path and its contents.
enum Output<'a> {
    Bytes(PathBuf, Vec<u8>),
    /// A GLB streamed from the document's buffers (never assembled in memory).
    Glb {
        path: PathBuf,
        json: Vec<u8>,
        bin: Option<Bin<'a>>,
    },
    Copy {
        from: PathBuf,
        to: PathBuf,
    },
}

/// Serialize `doc` as a self-contained GLB in memory.
pub fn to_glb(doc: &Document) -> Result<Vec<u8>> {
    let (text, bin) = layout::glb_parts(doc, &doc.path)?;
    let parts = bin.as_ref().map(Bin::slices).unwrap_or_default();
    let size: usize = parts.iter().map(|p| p.len()).sum::<usize>() + text.len() + 32;
    let mut out = Vec::with_capacity(size);
    glb::write(&mut out, &text, &parts).output_err(&doc.path, "cannot write GLB")?;
    Ok(out)
}

/// Write `doc` to `path` (.glb or .gltf) and return every file written.
pub fn save(doc: &Document, path: &Path, options: &SaveOptions) -> Result<Vec<PathBuf>> {
    stage(doc, path, options)?.commit()
}

/// Files the output JSON still refers to by URI: copied beside the output when it is written
/// to another folder (relative URIs), left alone otherwise.
fn external_files(
    doc: &Document,
    json: &Map<String, Value>,
    dir: &Path,
    outputs: &mut Vec<Output>,
) -> Result<()> {
    let mut wanted: Vec<(String, PathBuf)> = Vec::new();
    for (i, b) in doc.buffers.iter().enumerate() {
        if let Storage::File(from) = &b.storage
            && !b.changed // rewritten under the output's name
            && let Some(u) = json["buffers"][i]["uri"].as_str()
            && !uri::is_data(u)
        {
            wanted.push((u.to_string(), from.clone()));
        }
    }
    for (i, source) in doc.images.iter().enumerate() {
        if let ImageSource::File(from) = source
            && let Some(u) = json["images"][i]["uri"].as_str()
            && !uri::is_data(u)
        {
            wanted.push((u.to_string(), from.clone()));
        }
    }
    for (u, from) in wanted {
        let Ok(uri::Target::File(to)) = uri::resolve(&u, dir, false) else {
            continue; // an external reference the user allowed: it keeps pointing where it did
        };
        if same_file(&from, &to) {
            continue;
        }
        outputs.push(Output::Copy { from, to });
    }
    Ok(())
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Every file the document was read from.
fn input_files(doc: &Document) -> Vec<PathBuf> {
    let mut files = vec![doc.path.clone()];
    for b in &doc.buffers {
        if let Storage::File(f) = &b.storage {
            files.push(f.clone());
        }
    }
    for i in &doc.images {
        if let ImageSource::File(f) = i {
            files.push(f.clone());
        }
    }
    files
        .into_iter()
        .filter_map(|f| f.canonicalize().ok())
        .collect()
}

/// Write `doc` to `path` like [`save`], but only into temporary files beside the targets:
/// [`Staged::commit`] syncs them and renames them into place. A batch stages a file on a worker
/// and commits it on another thread, so that the workers do not wait for the disk.
pub fn stage(doc: &Document, path: &Path, options: &SaveOptions) -> Result<Staged> {
    let outputs = plan(doc, path)?;
    prepare(doc, outputs, options)
}

fn plan<'a>(doc: &'a Document, path: &Path) -> Result<Vec<Output<'a>>> {
    let format = Format::for_output(path, &doc.path, doc.container)
        .ok_or_else(|| Error::output(path, "output must end in .glb, .vrm or .gltf"))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).output_err(&dir, "cannot create folder")?;
    let mut outputs = Vec::new();
    match format {
        Format::Glb => {
            // Everything is inside the GLB: no file beside it to copy.
            let (text, bin) = layout::glb_parts(doc, path)?;
            outputs.push(Output::Glb {
                path: path.to_path_buf(),
                json: text,
                bin,
            });
        }
        Format::Gltf => {
            let mut json = doc.json.clone();
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "model".into());
            let mut first = true;
            for (i, buffer) in doc.buffers.iter().enumerate() {
                let needs_file = matches!(buffer.storage, Storage::GlbChunk | Storage::New)
                    || (buffer.changed
                        && matches!(buffer.storage, Storage::File(_) | Storage::DataUri));
                if !needs_file {
                    continue;
                }
                let name = if first {
                    format!("{stem}.bin")
                } else {
                    format!("{stem}_{i}.bin")
                };
                first = false;
                if let Some(Value::Object(b)) = json.get_mut("buffers").and_then(|b| b.get_mut(i)) {
                    b.insert("uri".into(), json!(uri::encode_path(&name)));
                }
                outputs.push(Output::Bytes(dir.join(&name), buffer.data.clone()));
            }
            external_files(doc, &json, &dir, &mut outputs)?;
            let mut text =
                serde_json::to_vec_pretty(&json).output_err(path, "cannot serialize JSON")?;
            text.push(b'\n');
            outputs.push(Output::Bytes(path.to_path_buf(), text));
        }
    }
    Ok(outputs)
}

/// Files written to temporary files beside their targets, in order (a .gltf's `.bin` and
/// images before the .gltf itself), not yet synced or in place.
#[derive(Debug)]
pub struct Staged {
    files: Vec<(tempfile::NamedTempFile, PathBuf)>,
    written: Vec<PathBuf>,
}

impl Staged {
    /// The bytes staged.
    pub fn bytes(&self) -> u64 {
        self.files
            .iter()
            .filter_map(|(t, _)| t.as_file().metadata().ok())
            .map(|m| m.len())
            .sum()
    }

    /// Sync every file and rename it over its target, in order; returns the files written
    /// (unchanged copies included). Dropped uncommitted, the temporary files are removed.
    pub fn commit(self) -> Result<Vec<PathBuf>> {
        for (tmp, path) in self.files {
            persist(tmp, &path)?;
        }
        Ok(self.written)
    }
}

fn prepare(doc: &Document, outputs: Vec<Output>, options: &SaveOptions) -> Result<Staged> {
    let inputs: BTreeSet<PathBuf> = input_files(doc).into_iter().collect();
    let mut targets = BTreeSet::new();
    for out in &outputs {
        let to = match out {
            Output::Bytes(p, _) | Output::Glb { path: p, .. } => p,
            Output::Copy { to, .. } => to,
        };
        if !targets.insert(to.clone()) {
            return Err(Error::output(
                to,
                "two output files would have the same name",
            ));
        }
        if let Some(parent) = to.parent() {
            std::fs::create_dir_all(parent).output_err(parent, "cannot create folder")?;
        }
        let resolved = to.canonicalize().ok();
        if !options.in_place
            && resolved.as_ref().is_some_and(|r| inputs.contains(r))
            && !matches!(out, Output::Copy { .. })
        {
            return Err(Error::output(
                to,
                "would overwrite an input file; choose another output or pass --in-place",
            ));
        }
    }
    let mut staged = Staged {
        files: Vec::new(),
        written: Vec::new(),
    };
    for out in outputs {
        match out {
            Output::Bytes(path, bytes) => {
                staged
                    .files
                    .push((stage_with(&path, |w| w.write_all(&bytes))?, path.clone()));
                staged.written.push(path);
            }
            Output::Glb { path, json, bin } => {
                let parts = bin.as_ref().map(Bin::slices).unwrap_or_default();
                staged.files.push((
                    stage_with(&path, |w| glb::write(w, &json, &parts))?,
                    path.clone(),
                ));
                staged.written.push(path);
            }
            Output::Copy { from, to } => {
                let bytes = std::fs::read(&from).input_err(&from, "cannot read")?;
                if !std::fs::read(&to).is_ok_and(|old| old == bytes) {
                    staged
                        .files
                        .push((stage_with(&to, |w| w.write_all(&bytes))?, to.clone()));
                }
                staged.written.push(to);
            }
        }
    }
    Ok(staged)
}

/// Write `bytes` to `path` through a synced temporary file in the same folder and a rename, so
/// that `path` holds either its old contents or all of the new ones.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic_write_with(path, |w| w.write_all(bytes))
}

/// [`atomic_write`] with the contents produced by `fill`, through a buffered writer.
pub fn atomic_write_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    persist(stage_with(path, fill)?, path)
}

/// A temporary file in `path`'s folder holding what `fill` writes, with `path`'s permissions
/// (or the default ones for a new file).
fn stage_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<tempfile::NamedTempFile> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let tmp = tempfile::Builder::new()
        .prefix(".celhull-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .output_err(path, "cannot create temporary file")?;
    {
        // Large parts (a GLB's buffers) go straight through; the buffer only gathers small ones.
        let mut writer = std::io::BufWriter::with_capacity(64 << 10, Writeback::new(tmp.as_file()));
        fill(&mut writer).output_err(path, "cannot write")?;
        writer.flush().output_err(path, "cannot write")?;
    }
    if let Some(mode) = std::fs::metadata(path)
        .map(|m| m.permissions())
        .ok()
        .or_else(default_permissions)
    {
        tmp.as_file()
            .set_permissions(mode)
            .output_err(path, "cannot set permissions")?;
    }
    Ok(tmp)
}

/// A file writer that has the disk start on each piece as soon as it is written, so that the
/// disk works while the rest is written and the final sync waits only for the last piece (on
/// Linux; elsewhere a plain writer).
struct Writeback<'a> {
    file: &'a std::fs::File,
    /// Bytes written, and where the part the disk was not yet asked to write begins.
    written: u64,
    started: u64,
}

/// How much [`Writeback`] writes before it has the disk start on it.
const WRITEBACK_PIECE: usize = 8 << 20;

impl<'a> Writeback<'a> {
    fn new(file: &'a std::fs::File) -> Self {
        Writeback {
            file,
            written: 0,
            started: 0,
        }
    }
}

impl Write for Writeback<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = (&*self.file).write(&buf[..buf.len().min(WRITEBACK_PIECE)])?;
        self.written += n as u64;
        if self.written - self.started >= WRITEBACK_PIECE as u64 {
            #[cfg(target_os = "linux")]
            {
                use std::os::fd::AsRawFd;
                // SAFETY: a plain system call on an open file descriptor. Only a hint: any
                // error shows again in the sync that follows the write.
                unsafe {
                    libc::sync_file_range(
                        self.file.as_raw_fd(),
                        self.started as libc::off64_t,
                        (self.written - self.started) as libc::off64_t,
                        libc::SYNC_FILE_RANGE_WRITE,
                    );
                }
            }
            self.started = self.written;
        }
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Sync `tmp` and rename it over `path`.
fn persist(tmp: tempfile::NamedTempFile, path: &Path) -> Result<()> {
    tmp.as_file().sync_all().output_err(path, "cannot sync")?;
    tmp.persist(path)
        .map_err(|e| Error::output(path, format!("cannot rename into place: {}", e.error)))?;
    Ok(())
}

/// Permissions for a new file: read-write for the owner, readable by others (temporary files
/// start private).
fn default_permissions() -> Option<std::fs::Permissions> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        Some(std::fs::Permissions::from_mode(0o644))
    }
    #[cfg(not(unix))]
    {
        None
    }
}
