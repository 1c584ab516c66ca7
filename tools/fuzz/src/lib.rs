//! One fuzz input through everything celhull does with a file: load (GLB, glTF JSON or OBJ +
//! MTL bytes), bake with the default options, write the result as GLB, strip it and inspect
//! it. Errors are fine; a panic, a hang or an error message of more than one line is a bug.

use celhull::{BakeOptions, Document, LoadOptions};
use std::path::{Path, PathBuf};

/// The formats a target feeds in.
#[derive(Clone, Copy)]
pub enum Format {
    /// GLB (and VRM) bytes.
    Glb,
    /// glTF JSON bytes (data: URIs only: the folder is empty).
    Gltf,
    /// OBJ bytes, then a NUL byte, then MTL bytes.
    Obj,
}

/// An empty folder the input "lives in", so that file URIs resolve to nothing.
fn folder() -> PathBuf {
    let dir = std::env::temp_dir().join("celhull-fuzz-empty");
    let _ = std::fs::create_dir_all(&dir);
    dir
}

/// Run one input.
pub fn run(format: Format, data: &[u8]) {
    let dir = folder();
    let result = match format {
        Format::Glb => Document::from_slice(data, &dir.join("input.glb")),
        Format::Gltf => Document::from_slice(data, &dir.join("input.gltf")),
        Format::Obj => {
            let split = data.iter().position(|&b| b == 0).unwrap_or(data.len());
            let (obj, mtl) = (&data[..split], data.get(split + 1..).unwrap_or(&[]));
            celhull::asset::obj::import_with_mtl(obj, mtl, &dir.join("input.obj"), &LoadOptions::default())
        }
    };
    let mut doc = match result {
        Ok(doc) => doc,
        Err(e) => return check_message(&e),
    };
    if let Err(e) = celhull::bake(&mut doc, &BakeOptions::default()) {
        return check_message(&e);
    }
    let bytes = match doc.to_glb() {
        Ok(b) => b,
        Err(e) => return check_message(&e),
    };
    // What celhull wrote it must read back, strip and describe.
    let mut again = match Document::from_slice(&bytes, Path::new("baked.glb")) {
        Ok(d) => d,
        Err(e) => panic!("celhull cannot read its own output: {e}"),
    };
    if let Err(e) = celhull::strip(&mut again) {
        panic!("celhull cannot strip its own output: {e}");
    }
    if let Err(e) = celhull::frontend::inspect::inspect(&again) {
        panic!("celhull cannot inspect its own output: {e}");
    }
}

fn check_message(e: &celhull::Error) {
    let line = e.to_string();
    assert!(!line.contains('\n'), "a multi-line error: {line:?}");
    assert!(!e.message.is_empty(), "an empty error message");
}
