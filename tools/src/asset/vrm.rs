//! VRM avatars (a GLB with the `VRM` extension, 0.x, or `VRMC_vrm`, 1.0): what celhull needs
//! to know of them. Their extensions are kept as JSON like any other (and renumbered by
//! `refs` if `strip` ever moves an object they point at); the one thing that changes a bake is
//! MToon's own outline, which VRM viewers draw for the materials that turn it on, and which
//! [`mtoon_outline`] reads as authored (VRM 1.0's `VRMC_materials_mtoon`, VRM 0.x's
//! `materialProperties`) for `--vrm-outline follow`.

use crate::asset::document::Document;
use serde_json::Value;

/// Whether the document is a VRM avatar (0.x or 1.0).
pub fn is_vrm(doc: &Document) -> bool {
    doc.json
        .get("extensions")
        .is_some_and(|e| e.get("VRMC_vrm").is_some() || e.get("VRM").is_some())
}

/// If material `m` has MToon's own outline on, which setting says so (for `-v`): VRM 1.0's
/// `VRMC_materials_mtoon.outlineWidthMode` other than `none`, or VRM 0.x's
/// `_OutlineWidthMode` other than 0 in the material's `materialProperties` entry (matched by
/// name, as UniVRM does, else by index).
pub fn own_outline(doc: &Document, m: usize) -> Option<String> {
    let material = doc.array("materials").get(m)?;
    if let Some(mode) = material
        .pointer("/extensions/VRMC_materials_mtoon/outlineWidthMode")
        .and_then(Value::as_str)
        && mode != "none"
    {
        return Some(format!("VRMC_materials_mtoon outlineWidthMode {mode:?}"));
    }
    let entry = vrm0_properties(doc, m)?;
    let mode = entry
        .pointer("/floatProperties/_OutlineWidthMode")
        .and_then(Value::as_f64)?;
    (mode != 0.0).then(|| format!("VRM materialProperties _OutlineWidthMode {mode}"))
}

/// VRM 0.x's `materialProperties` entry of material `m`: matched by name, as UniVRM does,
/// else by index.
fn vrm0_properties(doc: &Document, m: usize) -> Option<&Value> {
    let material = doc.array("materials").get(m)?;
    let properties = doc
        .json
        .get("extensions")?
        .pointer("/VRM/materialProperties")?
        .as_array()?;
    let name = material.get("name").and_then(Value::as_str);
    properties
        .iter()
        .find(|p| name.is_some() && p.get("name").and_then(Value::as_str) == name)
        .or_else(|| properties.get(m))
}

/// How MToon sizes a material's outline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutlineWidthMode {
    /// No outline.
    None,
    /// A width in metres, in world space.
    World,
    /// A share of the screen height, at every distance.
    Screen,
}

/// A texture a material reads, as its textureInfo gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureRef {
    /// Index into `textures`.
    pub texture: usize,
    /// Which TEXCOORD_n it reads.
    pub tex_coord: u32,
    /// Which channel holds the value (0 = R, 1 = G).
    pub channel: usize,
    /// Rows of the 2x3 transform applied to the texture coordinates first (KHR_texture_transform
    /// in VRM 1.0, `_MainTex`'s tiling and offset in VRM 0.x).
    pub transform: [[f32; 3]; 2],
}

/// A material's MToon outline as the file authors it, in VRM 1.0's terms (VRM 0.x's values
/// converted).
#[derive(Debug, Clone, PartialEq)]
pub struct MtoonOutline {
    /// The width mode.
    pub mode: OutlineWidthMode,
    /// The width: metres ([`OutlineWidthMode::World`]) or a share of the screen height
    /// ([`OutlineWidthMode::Screen`]).
    pub width: f32,
    /// The outline colour, RGB in 0..=1 (linear, or sRGB-encoded where `color_srgb` says so).
    pub color: [f32; 3],
    /// Whether `color` is sRGB-encoded (VRM 0.x) rather than linear (VRM 1.0).
    pub color_srgb: bool,
    /// How much of the surface's lit colour multiplies the outline colour (0: none, 1: all).
    pub lighting_mix: f32,
    /// The texture whose channel multiplies the width.
    pub width_texture: Option<TextureRef>,
    /// Which setting it comes from, for `-v`.
    pub source: &'static str,
}

/// What VRM 0.x's `_OutlineWidth` is in VRM 1.0's units: UniVRM's MToon offsets a vertex by
/// `0.01 * _OutlineWidth` metres in world mode (centimetres), and in screen mode by `0.01 *
/// _OutlineWidth` in clip space times w, which is half that share of the screen height (the
/// height spans 2 in normalized device coordinates).
pub const VRM0_WORLD_METRES_PER_UNIT: f32 = 0.01;
/// See [`VRM0_WORLD_METRES_PER_UNIT`].
pub const VRM0_SCREEN_HEIGHT_PER_UNIT: f32 = 0.005;

/// Material `m`'s MToon outline as authored: VRM 1.0's `VRMC_materials_mtoon`
/// (`outlineWidthMode`, `outlineWidthFactor`, `outlineColorFactor` in linear RGB,
/// `outlineLightingMixFactor`, `outlineWidthMultiplyTexture`'s G channel), or VRM 0.x's
/// `materialProperties` entry of shader `VRM/MToon` (`_OutlineWidthMode` 0/1/2,
/// `_OutlineWidth` converted, `_OutlineColor` in sRGB, `_OutlineColorMode` 1 with
/// `_OutlineLightingMix`, `_OutlineWidthTexture`'s R channel at `_MainTex`'s tiling and
/// offset). `None` when the material is not an MToon material. The spec's defaults fill
/// what is missing.
pub fn mtoon_outline(doc: &Document, m: usize) -> Option<MtoonOutline> {
    let material = doc.array("materials").get(m)?;
    if let Some(ext) = material.pointer("/extensions/VRMC_materials_mtoon") {
        return Some(vrm1_outline(ext));
    }
    let entry = vrm0_properties(doc, m)?;
    let shader = entry.get("shader").and_then(Value::as_str);
    if shader.is_some_and(|s| s != "VRM/MToon") {
        return None;
    }
    Some(vrm0_outline(entry))
}

/// A number of a JSON object, or `default`.
fn number(v: Option<&Value>, default: f32) -> f32 {
    v.and_then(Value::as_f64)
        .map(|x| x as f32)
        .filter(|x| x.is_finite())
        .unwrap_or(default)
}

/// Three numbers of a JSON array (the first three), each in 0..=1, or `default`.
fn rgb(v: Option<&Value>, default: [f32; 3]) -> [f32; 3] {
    let Some(list) = v.and_then(Value::as_array) else {
        return default;
    };
    let mut out = default;
    for (o, x) in out.iter_mut().zip(list) {
        *o = number(Some(x), 0.0).clamp(0.0, 1.0);
    }
    out
}

fn vrm1_outline(ext: &Value) -> MtoonOutline {
    let mode = match ext.get("outlineWidthMode").and_then(Value::as_str) {
        Some("worldCoordinates") => OutlineWidthMode::World,
        Some("screenCoordinates") => OutlineWidthMode::Screen,
        _ => OutlineWidthMode::None,
    };
    let width_texture = ext.get("outlineWidthMultiplyTexture").and_then(|info| {
        let texture = info.get("index")?.as_u64()? as usize;
        let transform = info.pointer("/extensions/KHR_texture_transform");
        let tex_coord = transform
            .and_then(|t| t.get("texCoord"))
            .or_else(|| info.get("texCoord"))
            .and_then(Value::as_u64)
            .unwrap_or(0) as u32;
        Some(TextureRef {
            texture,
            tex_coord,
            channel: 1,
            transform: transform.map_or(IDENTITY, texture_transform),
        })
    });
    MtoonOutline {
        mode,
        width: number(ext.get("outlineWidthFactor"), 0.0).max(0.0),
        color: rgb(ext.get("outlineColorFactor"), [0.0; 3]),
        color_srgb: false,
        lighting_mix: number(ext.get("outlineLightingMixFactor"), 1.0).clamp(0.0, 1.0),
        width_texture,
        source: "VRMC_materials_mtoon",
    }
}

fn vrm0_outline(entry: &Value) -> MtoonOutline {
    let float = |k: &str, d: f32| number(entry.pointer(&format!("/floatProperties/{k}")), d);
    let vector = |k: &str| entry.pointer(&format!("/vectorProperties/{k}"));
    let (mode, unit) = match float("_OutlineWidthMode", 0.0).round() as i64 {
        1 => (OutlineWidthMode::World, VRM0_WORLD_METRES_PER_UNIT),
        2 => (OutlineWidthMode::Screen, VRM0_SCREEN_HEIGHT_PER_UNIT),
        _ => (OutlineWidthMode::None, 0.0),
    };
    // UniVRM's default colour is black; `_OutlineColorMode` 0 is a fixed colour.
    let color = rgb(vector("_OutlineColor"), [0.0; 3]);
    let mixed = float("_OutlineColorMode", 0.0).round() as i64 == 1;
    let lighting_mix = if mixed {
        float("_OutlineLightingMix", 1.0).clamp(0.0, 1.0)
    } else {
        0.0
    };
    // `_MainTex`'s tiling (x, y) and offset (z, w) place every texture of the material.
    let st = vector("_MainTex")
        .and_then(Value::as_array)
        .map(|v| [0, 1, 2, 3].map(|i| number(v.get(i), if i < 2 { 1.0 } else { 0.0 })))
        .unwrap_or([1.0, 1.0, 0.0, 0.0]);
    let width_texture = entry
        .pointer("/textureProperties/_OutlineWidthTexture")
        .and_then(Value::as_u64)
        .map(|t| TextureRef {
            texture: t as usize,
            tex_coord: 0,
            channel: 0,
            transform: [[st[0], 0.0, st[2]], [0.0, st[1], st[3]]],
        });
    MtoonOutline {
        mode,
        width: float("_OutlineWidth", 0.0).max(0.0) * unit,
        color,
        color_srgb: true,
        lighting_mix,
        width_texture,
        source: "VRM materialProperties",
    }
}

const IDENTITY: [[f32; 3]; 2] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

/// KHR_texture_transform's offset, rotation and scale as the rows of a 2x3 matrix
/// (translation times rotation times scale, as the extension defines it).
fn texture_transform(t: &Value) -> [[f32; 3]; 2] {
    let pair = |k: &str, d: f32| {
        let v = t.get(k).and_then(Value::as_array);
        [0, 1].map(|i| number(v.and_then(|v| v.get(i)), d))
    };
    let [ox, oy] = pair("offset", 0.0);
    let [sx, sy] = pair("scale", 1.0);
    let r = number(t.get("rotation"), 0.0);
    let (sin, cos) = r.sin_cos();
    [[cos * sx, sin * sy, ox], [-sin * sx, cos * sy, oy]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;
    use std::path::Path;

    fn doc(json: Value) -> Document {
        let mut d = Document::new(Path::new("a.vrm"), "test");
        if let Value::Object(map) = json {
            d.json.extend(map);
        }
        d
    }

    #[test]
    fn mtoon_outlines_of_both_versions() {
        let d = doc(json!({
            "materials": [
                {"name": "Skin", "extensions": {"VRMC_materials_mtoon": {"outlineWidthMode": "worldCoordinates"}}},
                {"name": "Eye", "extensions": {"VRMC_materials_mtoon": {"outlineWidthMode": "none"}}},
                {"name": "Hair"},
                {"name": "Cloth"}
            ],
            "extensions": {"VRM": {"materialProperties": [
                {"name": "Cloth", "floatProperties": {"_OutlineWidthMode": 1}},
                {"name": "Hair", "floatProperties": {"_OutlineWidthMode": 0}}
            ]}}
        }));
        assert!(is_vrm(&d));
        assert!(own_outline(&d, 0).unwrap().contains("worldCoordinates"));
        assert_eq!(own_outline(&d, 1), None);
        assert_eq!(own_outline(&d, 2), None, "matched by name, not by index");
        assert!(own_outline(&d, 3).unwrap().contains("_OutlineWidthMode 1"));
    }

    #[test]
    fn mtoon_outlines_as_authored() {
        let d = doc(json!({
            "materials": [
                {"name": "A", "extensions": {"VRMC_materials_mtoon": {
                    "outlineWidthMode": "screenCoordinates", "outlineWidthFactor": 0.01,
                    "outlineColorFactor": [0.5, 0.25, 0.0], "outlineLightingMixFactor": 0.5,
                    "outlineWidthMultiplyTexture": {"index": 2, "extensions": {"KHR_texture_transform": {
                        "texCoord": 1, "scale": [2.0, 3.0], "offset": [0.5, 0.0]}}}}}},
                {"name": "B", "extensions": {"VRMC_materials_mtoon": {"specVersion": "1.0"}}},
                {"name": "C"},
                {"name": "D"},
                {"name": "E"}
            ],
            "extensions": {"VRM": {"materialProperties": [
                {"name": "C", "shader": "VRM/MToon",
                 "floatProperties": {"_OutlineWidthMode": 1, "_OutlineWidth": 0.3, "_OutlineColorMode": 1, "_OutlineLightingMix": 0.75},
                 "vectorProperties": {"_OutlineColor": [1.0, 0.5, 0.0, 1.0], "_MainTex": [2.0, 2.0, 0.1, 0.2]},
                 "textureProperties": {"_OutlineWidthTexture": 4}},
                {"name": "D", "shader": "VRM/MToon", "floatProperties": {"_OutlineWidthMode": 2, "_OutlineWidth": 1.0}},
                {"name": "E", "shader": "VRM/UnlitTexture"}
            ]}}
        }));
        let a = mtoon_outline(&d, 0).unwrap();
        assert_eq!(a.mode, OutlineWidthMode::Screen);
        assert_eq!(
            (a.width, a.color, a.lighting_mix),
            (0.01, [0.5, 0.25, 0.0], 0.5)
        );
        let t = a.width_texture.unwrap();
        assert_eq!((t.texture, t.tex_coord, t.channel), (2, 1, 1));
        assert_eq!(t.transform, [[2.0, 0.0, 0.5], [0.0, 3.0, 0.0]]);
        // The spec's defaults: no outline, width 0, black, lighting mix 1.
        let b = mtoon_outline(&d, 1).unwrap();
        assert_eq!(
            (b.mode, b.width, b.color, b.lighting_mix),
            (OutlineWidthMode::None, 0.0, [0.0; 3], 1.0)
        );
        // VRM 0.x: centimetres, sRGB, the mixed colour mode, the R channel at _MainTex's place.
        let c = mtoon_outline(&d, 2).unwrap();
        assert_eq!(c.mode, OutlineWidthMode::World);
        assert!((c.width - 0.003).abs() < 1e-7);
        assert_eq!(
            (c.color, c.color_srgb),
            ([1.0, 0.5, 0.0], true),
            "sRGB, as written"
        );
        assert_eq!(c.lighting_mix, 0.75);
        let t = c.width_texture.unwrap();
        assert_eq!((t.texture, t.channel), (4, 0));
        assert_eq!(t.transform, [[2.0, 0.0, 0.1], [0.0, 2.0, 0.2]]);
        // Screen mode: half of 0.01 of the height per unit (clip space spans 2).
        let dd = mtoon_outline(&d, 3).unwrap();
        assert_eq!(
            (dd.mode, dd.width, dd.lighting_mix),
            (OutlineWidthMode::Screen, 0.005, 0.0)
        );
        assert_eq!(mtoon_outline(&d, 4), None, "not an MToon shader");
    }
}
