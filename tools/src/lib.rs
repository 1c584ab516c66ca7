//! celhull: bake inverted-hull cel outlines into glTF assets, losslessly.
//!
//! The bake is a short pipeline of passes over a lossless [`Document`]: [`load`], then per
//! mesh [`surface`] (decode), [`weld`], [`directions`], [`offset`], then [`emit`] and [`write`](mod@write).
//! [`strip`](mod@strip) undoes it; [`inspect`] reports.
//!
//! # From Rust: a build script, an asset processor, a game's tools
//!
//! The command line is a thin layer over this library; everything it does can be done from
//! code. Errors are [`Error`]s: one line that names the file and the problem, never a panic.
//!
//! **One file, options from code**: load, bake, save (atomically). The [`BakeReport`] says what
//! was added.
//!
//! ```
//! use celhull::{BakeOptions, Document, SaveOptions, Width};
//!
//! let dir = tempfile::tempdir()?;
//! let input = dir.path().join("robot.glb");
//! std::fs::write(&input, celhull::samples::robot_document().to_glb()?)?;
//!
//! let mut doc = Document::load(&input)?;
//! let options = BakeOptions { width: Width::Absolute(0.01), ..Default::default() };
//! let report = celhull::bake(&mut doc, &options)?;
//! assert_eq!((report.meshes, report.hulls), (2, 4));
//! doc.save(&dir.path().join("robot.outlined.glb"), &SaveOptions::default())?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! **In memory** (an engine's asset processor hands over bytes and takes bytes back):
//! [`Document::from_slice`] and [`Document::to_glb`]; relative URIs resolve against the path
//! given, which names the asset in errors.
//!
//! ```
//! # let glb = celhull::samples::robot_document().to_glb()?;
//! let mut doc = celhull::Document::from_slice(&glb, std::path::Path::new("robot.glb"))?;
//! celhull::bake(&mut doc, &celhull::BakeOptions::default())?;
//! let baked: Vec<u8> = doc.to_glb()?;
//! assert!(baked.len() > glb.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! **Many files, options from a `celhull.toml`**, each skipped when its output is current, with
//! a [`batch::Report`] returned (the same one `--report` writes). [`config::Config::find`]
//! finds the file the command line would use; [`config::Config::parse`] takes text.
//!
//! ```
//! use celhull::batch::{self, Settings, Status};
//! use celhull::config::Config;
//! use celhull::{BakeOptions, OptionSet};
//!
//! let dir = tempfile::tempdir()?;
//! let assets = dir.path().join("assets");
//! std::fs::create_dir_all(assets.join("props"))?;
//! std::fs::write(assets.join("props/robot.glb"), celhull::samples::robot_document().to_glb()?)?;
//! let config = Config::parse(
//!     "width = 0.02\n[[rule]]\nmaterials = \"eye*\"\nexclude = true\n",
//!     &dir.path().join("celhull.toml"),
//! )?;
//!
//! let out = dir.path().join("build");
//! let jobs = batch::jobs(
//!     &[assets.display().to_string()],
//!     &out,
//!     ".outlined",
//!     Some(&config),
//!     &BakeOptions::default(),
//!     &OptionSet::default(),
//! )?;
//! let report = batch::run(&jobs, &Settings::default(), &batch::Quiet);
//! assert_eq!(report.summary.baked, 1);
//! assert_eq!(report.files[0].hulls, Some(3)); // the eyes excluded
//! assert!(out.join("props/robot.outlined.glb").is_file());
//!
//! // Nothing changed: nothing is baked again.
//! let again = batch::run(&jobs, &Settings::default(), &batch::Quiet);
//! assert_eq!(again.files[0].status, Status::UpToDate);
//! println!("{}", again.to_json());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! A full build step is in `tools/examples/build_step.rs`
//! (`cargo run -p celhull --example build_step -- assets build`), and a Makefile recipe in
//! `tools/examples/pipeline/Makefile`.

pub mod accessor;
pub mod animation;
pub mod bake;
pub mod batch;
pub mod bench;
pub mod cards;
pub mod config;
pub mod cutout;
pub mod decals;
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
pub mod parts;
pub mod refs;
pub mod samples;
pub mod scene;
pub mod strip;
pub mod surface;
#[cfg(test)]
mod test_shapes;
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
