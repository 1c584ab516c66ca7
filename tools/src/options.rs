//! Bake options: the default and the check of every setting, in one place. The command line
//! fills an [`OptionSet`] (every field optional) and merges it over [`BakeOptions::default`];
//! the bake asks [`BakeOptions::for_mesh`] and [`BakeOptions::for_part`] what applies where.

use crate::emit::Color;
use serde::{Deserialize, Deserializer, Serialize};
use std::fmt;
use std::str::FromStr;

/// Default outline width: this fraction of the scene's bounding-box diagonal.
pub const DEFAULT_WIDTH_FRACTION: f32 = 0.005;
/// Default tilt at open boundaries (1 = 45 degrees).
pub const DEFAULT_STRETCH_EDGES: f32 = 1.0;
/// How much `--color auto` darkens a base colour (linear factor; about a third in sRGB).
pub const AUTO_DARKEN: f32 = 0.1;

/// Outline width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Width {
    /// In scene units (metres), in world space.
    Absolute(f32),
    /// As a fraction of the diagonal of the default scene's bounding box.
    Fraction(f32),
}

impl Width {
    /// The width in world units for a scene whose bounding-box diagonal is `diagonal`.
    pub fn resolve(self, diagonal: f32) -> f32 {
        match self {
            Width::Absolute(w) => w,
            Width::Fraction(f) => f * diagonal,
        }
    }
}

/// Outline colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OutlineColor {
    /// One colour (linear RGB) for every hull.
    Fixed(Color),
    /// Each body material's base colour, darkened by [`AUTO_DARKEN`].
    Auto,
}

impl FromStr for OutlineColor {
    type Err = String;

    /// `#RRGGBB` (sRGB, the `#` optional) or `auto`.
    fn from_str(text: &str) -> Result<Self, String> {
        if text.eq_ignore_ascii_case("auto") {
            return Ok(OutlineColor::Auto);
        }
        let hex = text.strip_prefix('#').unwrap_or(text);
        let bad = || format!("{text:?} is not a colour: expected #RRGGBB or auto");
        if hex.len() != 6 || !hex.chars().all(|c| c.is_ascii_hexdigit()) {
            return Err(bad());
        }
        let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).map_err(|_| bad());
        let srgb = [byte(0)?, byte(2)?, byte(4)?];
        Ok(OutlineColor::Fixed(
            srgb.map(|c| crate::emit::srgb_to_linear(c as f32 / 255.0)),
        ))
    }
}

impl fmt::Display for OutlineColor {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OutlineColor::Auto => f.write_str("auto"),
            OutlineColor::Fixed(c) => f.write_str(&crate::emit::hex_color(*c)),
        }
    }
}

impl<'de> Deserialize<'de> for OutlineColor {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

/// Where hull primitives go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HullAs {
    /// Into the body's own mesh: node transforms, instancing, skins and morph weights apply
    /// to the hull exactly as to the body.
    #[default]
    Primitive,
    /// Into a mesh of its own on a new child node of every node that shows the body (Blender
    /// then shows the outline as an object of its own).
    Mesh,
}

/// How each face around a vertex counts in the vertex's outline direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Weighting {
    /// By the face's angle at the vertex: independent of how the surface is triangulated, so a
    /// cube corner points along its diagonal however its faces are split.
    #[default]
    Angle,
    /// By the face's area: cheaper, but biased towards finely split faces.
    Area,
}

/// What to do with VRM materials whose MToon outline is on (VRM viewers draw that outline).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, Serialize, Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum VrmOutline {
    /// No hull for them: two lines would show in VRM viewers.
    #[default]
    Skip,
    /// A hull for them too (for viewers that ignore MToon).
    Bake,
}

/// A channel of COLOR_0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Channel {
    /// Red.
    R,
    /// Green.
    G,
    /// Blue.
    B,
    /// Alpha.
    A,
}

impl Channel {
    /// The component index (0..=3).
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Everything `bake` can be asked to do, with its defaults (`BakeOptions::default()`).
#[derive(Debug, Clone)]
pub struct BakeOptions {
    /// Outline width.
    pub width: Width,
    /// Outline colour.
    pub color: OutlineColor,
    /// Where hull primitives go.
    pub hull_as: HullAs,
    /// Weld positions closer than this, in scene units (0: exact matches only).
    pub weld_epsilon: f32,
    /// How faces weigh in a vertex's outline direction.
    pub weighting: Weighting,
    /// Lines at open edges: the tilt of solids' directions at boundaries (1 = 45 degrees) and
    /// whether cards get a rim; 0 turns both off.
    pub stretch_edges: f32,
    /// Read this COLOR_0 channel as a per-vertex width factor (0 = no line there).
    pub width_channel: Option<Channel>,
    /// Give BLEND (transparent) materials a hull too; by default they get none, since the hull
    /// would show through them.
    pub include_transparent: bool,
    /// VRM materials with MToon's own outline on: skipped or baked.
    pub vrm_outline: VrmOutline,
    /// Skip materials whose name matches one of these.
    pub exclude_materials: Vec<glob::Pattern>,
    /// Skip meshes whose name matches one of these.
    pub exclude_meshes: Vec<glob::Pattern>,
}

impl Default for BakeOptions {
    fn default() -> Self {
        BakeOptions {
            width: Width::Fraction(DEFAULT_WIDTH_FRACTION),
            color: OutlineColor::Fixed([0.0; 3]),
            hull_as: HullAs::Primitive,
            weld_epsilon: 0.0,
            weighting: Weighting::Angle,
            stretch_edges: DEFAULT_STRETCH_EDGES,
            width_channel: None,
            include_transparent: false,
            vrm_outline: VrmOutline::Skip,
            exclude_materials: Vec::new(),
            exclude_meshes: Vec::new(),
        }
    }
}

/// Settings given one by one, any of them absent: what the command line sets. Merged over
/// [`BakeOptions`] by [`BakeOptions::apply`]; the field names are the flags' (and, in
/// kebab-case, the config keys').
#[derive(Debug, Clone, Default, PartialEq, clap::Args, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct OptionSet {
    /// Outline width in scene units (metres), in world space.
    #[arg(long, conflicts_with = "width_frac")]
    pub width: Option<f32>,
    /// Outline width as a fraction of the scene's bounding-box diagonal.
    #[arg(long)]
    pub width_frac: Option<f32>,
    /// Outline colour: #RRGGBB (sRGB), or `auto` for each body material's base colour, darkened.
    #[arg(long)]
    pub color: Option<OutlineColor>,
    /// Where hulls go: primitives of the body mesh, or a mesh of their own on a child node.
    #[arg(long, value_enum)]
    pub hull_as: Option<HullAs>,
    /// Weld positions closer than this, in scene units (world space, through the mesh's node
    /// scale); 0 welds exact matches only.
    #[arg(long)]
    pub weld_epsilon: Option<f32>,
    /// How faces weigh in a vertex's outline direction.
    #[arg(long, value_enum)]
    pub weighting: Option<Weighting>,
    /// Lines at open edges: tilt outline directions outward at the boundaries of solids (1 = 45
    /// degrees) and give cards (open sheets) a rim; 0 turns both off.
    #[arg(long)]
    pub stretch_edges: Option<f32>,
    /// Scale the width per vertex by this COLOR_0 channel (0 = no outline there).
    #[arg(long, value_enum)]
    pub width_channel: Option<Channel>,
    /// Also give a hull to transparent (BLEND) materials.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", require_equals = true)]
    pub include_transparent: Option<bool>,
    /// VRM materials whose MToon outline is on (VRM viewers draw it): `skip` gives them no
    /// hull, `bake` gives them one too.
    #[arg(long, value_enum)]
    pub vrm_outline: Option<VrmOutline>,
}

impl BakeOptions {
    /// These options with every setting `set` gives replaced.
    pub fn apply(mut self, set: &OptionSet) -> BakeOptions {
        if let Some(w) = set.width {
            self.width = Width::Absolute(w);
        } else if let Some(f) = set.width_frac {
            self.width = Width::Fraction(f);
        }
        if let Some(c) = set.color {
            self.color = c;
        }
        if let Some(h) = set.hull_as {
            self.hull_as = h;
        }
        if let Some(e) = set.weld_epsilon {
            self.weld_epsilon = e;
        }
        if let Some(w) = set.weighting {
            self.weighting = w;
        }
        if let Some(s) = set.stretch_edges {
            self.stretch_edges = s;
        }
        if let Some(c) = set.width_channel {
            self.width_channel = Some(c);
        }
        if let Some(t) = set.include_transparent {
            self.include_transparent = t;
        }
        if let Some(v) = set.vrm_outline {
            self.vrm_outline = v;
        }
        self
    }

    /// Check every setting; the message names the setting as a flag.
    pub fn check(&self) -> Result<(), String> {
        match self.width {
            Width::Absolute(w) if !(w.is_finite() && w > 0.0) => {
                return Err(format!("--width {w}: the width must be a positive number"));
            }
            Width::Fraction(f) if !(f.is_finite() && f > 0.0) => {
                return Err(format!(
                    "--width-frac {f}: the width fraction must be a positive number"
                ));
            }
            _ => {}
        }
        if !(self.weld_epsilon.is_finite() && self.weld_epsilon >= 0.0) {
            return Err(format!(
                "--weld-epsilon {}: must be 0 or more",
                self.weld_epsilon
            ));
        }
        if !(self.stretch_edges.is_finite() && self.stretch_edges >= 0.0) {
            return Err(format!(
                "--stretch-edges {}: must be 0 or more",
                self.stretch_edges
            ));
        }
        Ok(())
    }

    /// The default of each setting, as the command line spells it (for help texts).
    pub fn defaults_for_help() -> Vec<(&'static str, String)> {
        let d = BakeOptions::default();
        let width_frac = match d.width {
            Width::Fraction(f) => f.to_string(),
            Width::Absolute(_) => "none".into(),
        };
        vec![
            ("width_frac", width_frac),
            ("color", d.color.to_string()),
            ("hull_as", value_name(d.hull_as)),
            ("weld_epsilon", d.weld_epsilon.to_string()),
            ("weighting", value_name(d.weighting)),
            ("stretch_edges", d.stretch_edges.to_string()),
            ("include_transparent", d.include_transparent.to_string()),
            ("vrm_outline", value_name(d.vrm_outline)),
        ]
    }

    /// What applies to the whole of mesh `mesh` (named `name`): the weld and the directions
    /// see all of its primitives together.
    pub fn for_mesh(&self, name: Option<&str>) -> MeshOptions {
        let excluded = name.and_then(|n| {
            self.exclude_meshes
                .iter()
                .find(|p| p.matches(n))
                .map(|p| format!("excluded by --exclude-mesh {:?}", p.as_str()))
        });
        MeshOptions {
            excluded,
            weld_epsilon: self.weld_epsilon,
            weighting: self.weighting,
            width_channel: self.width_channel,
        }
    }

    /// What applies to a primitive of mesh `mesh` whose material is named `material`.
    pub fn for_part(&self, _mesh: Option<&str>, material: Option<&str>) -> PartOptions {
        let excluded = material.and_then(|n| {
            self.exclude_materials
                .iter()
                .find(|p| p.matches(n))
                .map(|p| format!("excluded by --exclude-material {:?}", p.as_str()))
        });
        PartOptions {
            excluded,
            width: self.width,
            color: self.color,
            stretch_edges: self.stretch_edges,
            include_transparent: self.include_transparent,
            vrm_outline: self.vrm_outline,
        }
    }
}

fn value_name(v: impl clap::ValueEnum) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
}

/// The settings of one mesh (see [`BakeOptions::for_mesh`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshOptions {
    /// Why the mesh gets no hull, if it gets none.
    pub excluded: Option<String>,
    /// Weld positions closer than this, in scene units.
    pub weld_epsilon: f32,
    /// Face weighting of the directions.
    pub weighting: Weighting,
    /// The COLOR_0 channel read as a width factor.
    pub width_channel: Option<Channel>,
}

/// The settings of one primitive (see [`BakeOptions::for_part`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PartOptions {
    /// Why the primitive gets no hull, if it gets none.
    pub excluded: Option<String>,
    /// Its outline width.
    pub width: Width,
    /// Its outline colour.
    pub color: OutlineColor,
    /// Lines at its open edges (0: none).
    pub stretch_edges: f32,
    /// Whether a BLEND material gets a hull.
    pub include_transparent: bool,
    /// Whether a VRM material with MToon's own outline gets a hull.
    pub vrm_outline: VrmOutline,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_parse_and_print() {
        assert_eq!("auto".parse::<OutlineColor>(), Ok(OutlineColor::Auto));
        let c: OutlineColor = "#FF8000".parse().unwrap();
        assert_eq!(c.to_string(), "#FF8000");
        assert!("#FF80".parse::<OutlineColor>().is_err());
        assert!("red".parse::<OutlineColor>().is_err());
    }

    #[test]
    fn a_set_overrides_only_what_it_names() {
        let set = OptionSet {
            width: Some(0.02),
            stretch_edges: Some(0.0),
            ..Default::default()
        };
        let o = BakeOptions::default().apply(&set);
        assert_eq!(o.width, Width::Absolute(0.02));
        assert_eq!(o.stretch_edges, 0.0);
        assert_eq!(o.color, BakeOptions::default().color);
        assert!(o.check().is_ok());
        let bad = BakeOptions::default().apply(&OptionSet {
            width_frac: Some(-1.0),
            ..Default::default()
        });
        assert!(bad.check().unwrap_err().contains("--width-frac"));
    }

    #[test]
    fn exclusions_say_which_pattern() {
        let o = BakeOptions {
            exclude_materials: vec![glob::Pattern::new("Eye*").unwrap()],
            ..Default::default()
        };
        let p = o.for_part(None, Some("EyeLeft"));
        assert!(p.excluded.unwrap().contains("Eye*"));
        assert!(o.for_part(None, Some("Skin")).excluded.is_none());
    }
}
