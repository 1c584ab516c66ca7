//! celhull: bake inverted-hull cel outlines into glTF assets, losslessly.
//!
//! The bake is a short pipeline of passes over a lossless [`Document`]: load, then per mesh
//! surface (decode), weld, directions, offset, then emit and write. `strip` undoes it;
//! `inspect` reports. The crate's folders are its layers, and every arrow points down:
//!
//! | layer | what it holds |
//! |---|---|
//! | [`frontend`] | what a user runs: [`batch`](frontend::batch), [`bench`](frontend::bench), [`inspect`](frontend::inspect), [`samples`](frontend::samples) |
//! | [`bake`](mod@bake) | the pipeline ([`bake()`]) and its named steps; [`strip`](mod@bake::strip), its inverse |
//! | [`hull`] | the geometry passes: [`surface`](hull::surface), [`weld`](hull::weld), [`directions`](hull::directions), [`offset`](hull::offset), [`emit`](hull::emit), and parts, cards, decals, cutouts |
//! | [`asset`] | the lossless document and its I/O: [`load`](asset::load), [`write`](mod@asset::write), [`obj`](asset::obj), GLB, URIs, accessors, scenes, animations, VRM |
//! | [`settings`] | the bake options, the `celhull.toml` config, outline colours |
//! | [`error`] | one error type: a file and one line |
//!
//! `hull` reads `asset` and `settings`; `asset` and `settings` know nothing of each other or of
//! anything above them. The README's "Architecture" section says where a new pass, input format
//! or front end goes.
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
//! std::fs::write(&input, celhull::frontend::samples::robot_document().to_glb()?)?;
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
//! # let glb = celhull::frontend::samples::robot_document().to_glb()?;
//! let mut doc = celhull::Document::from_slice(&glb, std::path::Path::new("robot.glb"))?;
//! celhull::bake(&mut doc, &celhull::BakeOptions::default())?;
//! let baked: Vec<u8> = doc.to_glb()?;
//! assert!(baked.len() > glb.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! **Many files, options from a `celhull.toml`**, each skipped when its output is current, with
//! a [`Report`](frontend::batch::Report) returned (the same one `--report` writes). [`Config::find`](settings::config::Config::find)
//! finds the file the command line would use; [`Config::parse`](settings::config::Config::parse) takes text.
//!
//! ```
//! use celhull::frontend::batch::{self, Settings, Status};
//! use celhull::settings::config::Config;
//! use celhull::{BakeOptions, OptionSet};
//!
//! let dir = tempfile::tempdir()?;
//! let assets = dir.path().join("assets");
//! std::fs::create_dir_all(assets.join("props"))?;
//! std::fs::write(assets.join("props/robot.glb"), celhull::frontend::samples::robot_document().to_glb()?)?;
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

pub mod asset;
pub mod bake;
pub mod error;
pub mod frontend;
pub mod hull;
pub mod settings;

pub use asset::document::Document;
pub use asset::read::LoadOptions;
pub use asset::write::SaveOptions;
pub use bake::strip::{StripReport, strip};
pub use bake::{BakeReport, bake};
pub use error::{Error, ErrorKind, Result};
pub use settings::options::{BakeOptions, HullAs, OptionSet, OutlineColor, Width};
