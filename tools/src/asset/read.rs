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
