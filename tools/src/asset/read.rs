//! Reading a file whole: the options for reading an input, the size limit, and a path's
//! extension. The readers of every format (`load`, `obj`) and the images of a document use it.

use crate::error::{Context, Error, Result};
use std::path::Path;

/// Options for reading an input.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Allow buffer and image URIs that leave the input's folder (absolute paths, `..`).
    pub allow_external: bool,
}

/// Inputs larger than this are refused before reading (GLB's own limit is 4 GiB).
pub const MAX_FILE_SIZE: u64 = 4 << 30;

/// The lower-case extension of `path` ("" if none).
pub fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// Read a whole file, refusing sizes no glTF can have.
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    check_size(path)?;
    std::fs::read(path).input_err(path, "cannot read")
}

/// The length of the file at `path`, refused where no glTF can have it (a folder, over 4 GiB).
fn check_size(path: &Path) -> Result<u64> {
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
    Ok(meta.len())
}

/// Something that sees a file's bytes as they are read (a hash of the input that costs no
/// second read): its length first, then every byte once, in order, in pieces.
pub trait Observer {
    /// The file's length, before any byte.
    fn length(&mut self, length: u64);
    /// The next bytes of the file.
    fn bytes(&mut self, bytes: &[u8]);
}

/// How much of a file [`read_file_observed`] reads at a time: large enough that a hash of each
/// piece can be spread over threads, small enough to be still in cache when it is hashed.
const PIECE: usize = 1 << 20;

/// [`read_file`], handing `observer` the file's length and then its bytes as they are read.
/// A file whose length changes while it is read is refused.
pub fn read_file_observed(path: &Path, observer: &mut dyn Observer) -> Result<Vec<u8>> {
    use std::io::Read;
    let length = check_size(path)?;
    let mut file = std::fs::File::open(path).input_err(path, "cannot read")?;
    observer.length(length);
    let mut bytes = vec![0u8; length as usize];
    for piece in bytes.chunks_mut(PIECE) {
        match file.read_exact(piece) {
            Ok(()) => observer.bytes(piece),
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
                return Err(Error::input(path, "the file changed while it was read"));
            }
            Err(e) => return Err(Error::input(path, format!("cannot read: {e}"))),
        }
    }
    let mut probe = [0u8; 1];
    if file.read(&mut probe).input_err(path, "cannot read")? != 0 {
        return Err(Error::input(path, "the file changed while it was read"));
    }
    Ok(bytes)
}
