//! celhull: bake inverted-hull cel outlines into glTF assets, losslessly.
//!
//! The bake is a short pipeline of passes over a lossless [`Document`]: [`load`], then per
//! mesh [`surface`] (decode), [`weld`], [`directions`], [`offset`], then [`emit`] and [`write`].
//! [`strip`] undoes it; [`inspect`] reports.

pub mod accessor;
pub mod animation;
pub mod bake;
pub mod bench;
pub mod cards;
pub mod directions;
pub mod document;
pub mod emit;
pub mod error;
pub mod glb;
pub mod inspect;
pub mod load;
pub mod meshopt_decode;
pub mod obj;
pub mod offset;
pub mod options;
pub mod refs;
pub mod samples;
pub mod scene;
pub mod strip;
pub mod surface;
pub mod uri;
pub mod vrm;
pub mod weld;
pub mod write;

pub use bake::{BakeReport, bake};
pub use document::Document;
pub use error::{Error, ErrorKind, Result};
pub use load::LoadOptions;
pub use options::{BakeOptions, HullAs, OptionSet, OutlineColor, Width};
pub use strip::{StripReport, strip};
pub use write::SaveOptions;

use std::path::Path;

impl Document {
    /// Read a .gltf, .glb or .obj file with default options.
    pub fn load(path: &Path) -> Result<Document> {
        load::load(path, &LoadOptions::default())
    }

    /// Parse .gltf JSON or .glb bytes; `path` names them and anchors relative URIs.
    pub fn from_slice(bytes: &[u8], path: &Path) -> Result<Document> {
        load::from_slice(bytes, path, &LoadOptions::default())
    }

    /// This document as self-contained GLB bytes.
    pub fn to_glb(&self) -> Result<Vec<u8>> {
        write::to_glb(self)
    }

    /// Write to `path` (.glb or .gltf), atomically; returns the files written.
    pub fn save(&self, path: &Path, options: &SaveOptions) -> Result<Vec<std::path::PathBuf>> {
        write::save(self, path, options)
    }
}
