//! The lossless asset layer: a glTF file as a [`Document`] (its JSON as read plus the bytes of
//! its buffers) and everything that reads and writes one, with no knowledge of hulls beyond the
//! marks that say what celhull added.
//!
//! - the model: [`document`] (with its typed view and marks), [`accessor`] (bounds-checked
//!   decoding), [`refs`] (where objects are referred to, for renumbering);
//! - containers and references: [`glb`], [`uri`];
//! - reading: [`read`] (a file whole, the read options), [`load`] (glTF, GLB, VRM), [`obj`]
//!   (OBJ + MTL), [`meshopt_decode`] (EXT_meshopt_compression);
//! - writing: [`write`](mod@write) (GLB or glTF, atomically);
//! - what the JSON describes beyond meshes: [`scene`] (nodes, bounds), [`animation`] (samplers,
//!   poses), [`vrm`] (MToon outlines).
//!
//! A new input format is a module here that returns a [`Document`] (as [`obj`] does) and a
//! branch in [`load::load`]. Nothing here imports the layers above (settings, hull, bake,
//! front ends).

pub mod accessor;
pub mod animation;
pub mod document;
pub mod glb;
pub mod load;
pub mod meshopt_decode;
pub mod obj;
pub mod read;
pub mod refs;
pub mod scene;
pub mod uri;
pub mod vrm;
pub mod write;

pub use document::Document;

use crate::error::Result;
use std::path::Path;

impl Document {
    /// Read a .gltf, .glb or .obj file with default options.
    pub fn load(path: &Path) -> Result<Document> {
        load::load(path, &read::LoadOptions::default())
    }

    /// Parse .gltf JSON or .glb bytes; `path` names them and anchors relative URIs.
    pub fn from_slice(bytes: &[u8], path: &Path) -> Result<Document> {
        load::from_slice(bytes, path, &read::LoadOptions::default())
    }

    /// This document as self-contained GLB bytes.
    pub fn to_glb(&self) -> Result<Vec<u8>> {
        write::to_glb(self)
    }

    /// Write to `path` (.glb or .gltf), atomically; returns the files written.
    pub fn save(
        &self,
        path: &Path,
        options: &write::SaveOptions,
    ) -> Result<Vec<std::path::PathBuf>> {
        write::save(self, path, options)
    }
}
