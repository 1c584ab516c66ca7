//! The values of the bake settings: the width, the outline colour and the option enums, with
//! their defaults and how they parse and print. Plain data: [`options`](super::options) lays
//! them out in [`BakeOptions`](super::options::BakeOptions) and its layers.

use crate::settings::color::{self, Color};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// Default outline width: this fraction of the scene's bounding-box diagonal.
pub const DEFAULT_WIDTH_FRACTION: f32 = 0.005;
/// Default tilt at open boundaries (1 = 45 degrees).
pub const DEFAULT_STRETCH_EDGES: f32 = 1.0;
/// How much `--color auto` darkens a base colour (linear factor; about a third in sRGB).
pub const AUTO_DARKEN: f32 = 0.1;
/// Default limit of the line on a connected part: this fraction of the part's thickness.
pub const DEFAULT_MAX_WIDTH_FRAC_OF_PART: f32 = 0.5;
/// Default hull simplification error, in widths (0: off).
pub const DEFAULT_SIMPLIFY_HULL: f32 = 0.0;
/// Default hull triangle budget: a hull may have at most this many times its body's triangles
/// before it is simplified (0: no budget).
pub const DEFAULT_HULL_BUDGET: f32 = 1.0;
/// The simplification error, in widths, that keeps a hull within its budget (when
/// `--simplify-hull` is off): the line stays between 0.75 and 1.25 widths.
pub const BUDGET_ERROR: f32 = 0.25;

/// Outline width.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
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
            srgb.map(|c| color::srgb_to_linear(c as f32 / 255.0)),
        ))
    }
}

impl fmt::Display for OutlineColor {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OutlineColor::Auto => f.write_str("auto"),
            OutlineColor::Fixed(c) => f.write_str(&color::hex_color(*c)),
        }
    }
}

impl Serialize for OutlineColor {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VrmOutline {
    /// No hull for them: two lines would show in VRM viewers.
    #[default]
    Skip,
    /// A hull for them too (for viewers that ignore MToon).
    Bake,
    /// The outline MToon draws, baked for viewers that ignore MToon: each outlined material's
    /// hull in its own width (world, or screen converted at a reference framing), colour and
    /// width texture; MToon materials whose outline is off get none, as MToon draws none.
    Follow,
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

/// What the hull of an alpha-cutout (alphaMode MASK) material does with the cutout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AlphaCutout {
    /// The hull is cut away where the body is (a MASK outline material with the body's alpha),
    /// and a card's line follows the alpha contour (its mask grown by the width).
    #[default]
    Follow,
    /// The hull ignores the cutout and is opaque (the whole quad of a leaf card gets a line).
    Ignore,
}
