//! What the options resolve to: the settings of one mesh and of one primitive, and which
//! source set each of them ([`super::options::BakeOptions`] works them out).

use super::values::{AlphaCutout, Channel, OutlineColor, VrmOutline, Weighting, Width};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt;
use std::path::PathBuf;

/// Where a setting's value came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Source {
    /// [`BakeOptions`]' own value (its default, or what code set).
    Default,
    /// The top-level settings of a config file, at this line.
    ConfigDefaults {
        /// The config file.
        file: PathBuf,
        /// Its line (1-based) of the first setting.
        line: usize,
    },
    /// The `[[rule]]` number `index` (1-based) of a config file, at this line.
    Rule {
        /// The config file.
        file: PathBuf,
        /// Which rule (1-based, in file order).
        index: usize,
        /// The line of its `[[rule]]` header.
        line: usize,
    },
    /// A command-line flag.
    CommandLine,
}

impl fmt::Display for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Source::Default => f.write_str("default"),
            Source::ConfigDefaults { file, line } => {
                write!(f, "{}:{line} (defaults)", file.display())
            }
            Source::Rule { file, index, line } => {
                write!(f, "{}:{line} (rule {index})", file.display())
            }
            Source::CommandLine => f.write_str("command line"),
        }
    }
}

/// Which source set each setting, by config key (settings not named: [`Source::Default`]).
pub type SetBy = BTreeMap<String, Source>;

/// The settings of one mesh (see [`BakeOptions::for_mesh`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub struct MeshOptions {
    /// Why the mesh gets no hull, if it gets none.
    pub excluded: Option<String>,
    /// Weld positions closer than this, in scene units.
    pub weld_epsilon: f32,
    /// Face weighting of the directions.
    pub weighting: Weighting,
    /// The COLOR_0 channel read as a width factor.
    pub width_channel: Option<Channel>,
    /// Which source set each of these settings (by config key).
    #[serde(skip)]
    pub set_by: SetBy,
}

/// The settings of one primitive (see [`BakeOptions::for_part`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub struct PartOptions {
    /// Why the primitive gets no hull, if it gets none.
    pub excluded: Option<String>,
    /// Its outline width.
    pub width: Width,
    /// Its outline colour.
    pub color: OutlineColor,
    /// Lines at its open edges (0: none).
    pub stretch_edges: f32,
    /// Whether a transparent (BLEND or glass) material gets a hull.
    pub include_transparent: bool,
    /// What its hull does with an alpha cutout.
    pub alpha_cutout: AlphaCutout,
    /// The line on each connected part is at most this fraction of the part's thickness (0:
    /// no limit).
    pub max_width_frac_of_part: f32,
    /// Whether a VRM material with MToon's own outline gets a hull.
    pub vrm_outline: VrmOutline,
    /// How far its hull's surface may move when simplified, in widths (0: not simplified).
    pub simplify_hull: f32,
    /// Its hull's triangle budget, in body triangles (0: none).
    pub hull_budget: f32,
    /// Which source set each of these settings (by config key).
    #[serde(skip)]
    pub set_by: SetBy,
}
