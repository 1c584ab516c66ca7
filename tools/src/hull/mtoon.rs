//! MToon's own outline as authored, for `--vrm-outline follow`: for every material whose MToon
//! outline is on, the line's width (world, or a share of the screen height converted at the
//! reference framing), its colour (the lighting mix folded in) and its width texture, decoded
//! once and sampled at each vertex by [`surface`](super::surface).

use crate::asset::document::Document;
use crate::asset::vrm::{self, OutlineWidthMode, TextureRef};
use crate::settings::color::Color;
use crate::settings::options::Width;
use serde_json::Value;
use std::collections::HashMap;
use std::sync::Arc;

/// The screen height at the reference framing, in diagonals of the default scene's bounding
/// box: a camera with a 40° vertical field of view at the distance where the scene's bounding
/// sphere fills the height with a 5% margin (celhull-player's default framing), which sees
/// `1.05 / cos 20°` diagonals from top to bottom at the scene's centre. A screenCoordinates
/// width `f` (a share of the screen height) becomes `f` times this many diagonals in world
/// units, so that the baked line is `f` of the height at that framing.
pub const SCREEN_REFERENCE_SPAN: f32 = 1.117_386_7;

/// Decoded images larger than this many texels are not sampled (the width is used as is).
const MAX_TEXELS: u64 = 1 << 26;

/// What `--vrm-outline follow` does with one material.
#[derive(Debug, Clone)]
pub enum Verdict {
    /// Not an MToon material: celhull's own line, from the options.
    NotMtoon,
    /// An MToon material that draws no outline (why, for `-v`): no hull.
    Off(String),
    /// An MToon material with an outline: a hull drawn as MToon draws it.
    On(Outline),
}

/// An MToon outline, ready to bake.
#[derive(Debug, Clone)]
pub struct Outline {
    /// The width to bake: absolute (worldCoordinates) or a fraction of the scene's diagonal
    /// (screenCoordinates at the reference framing).
    pub width: Width,
    /// The share of the screen height (screenCoordinates), recorded on the hull.
    pub screen: Option<f32>,
    /// The colour, linear RGB, the lighting mix folded in.
    pub color: Color,
    /// The width texture, sampled at each vertex.
    pub texture: Option<WidthTexture>,
    /// What `-v` says about it.
    pub note: String,
}

/// One channel of a decoded texture, with the texture coordinates and wrapping it is read with.
#[derive(Debug, Clone)]
pub struct WidthTexture {
    /// Which TEXCOORD_n.
    pub tex_coord: u32,
    transform: [[f32; 3]; 2],
    /// Repeat (true) or clamp, along u and v; mirrored repeat is `mirror`.
    repeat: [bool; 2],
    mirror: [bool; 2],
    map: Arc<Channel>,
}

/// One channel of an image, as values in 0..=1 (MToon's textures are linear).
#[derive(Debug)]
struct Channel {
    width: u32,
    height: u32,
    values: Vec<f32>,
}

/// Every material's verdict, and what could not be read.
#[derive(Debug, Default)]
pub struct Outlines {
    verdicts: Vec<Verdict>,
    /// Width textures that could not be decoded (the width is used as is).
    pub warnings: Vec<String>,
}

impl Outlines {
    /// The verdict for material `m` (no material: not MToon).
    pub fn of(&self, m: Option<usize>) -> &Verdict {
        m.and_then(|m| self.verdicts.get(m))
            .unwrap_or(&Verdict::NotMtoon)
    }
}

/// Read every material's MToon outline and decode the width textures they use (each image
/// once). Cost: one decode per distinct image; nothing for files without MToon.
pub fn analyse(doc: &Document) -> Outlines {
    let mut out = Outlines::default();
    let mut decoded: HashMap<usize, Option<Arc<Channel>>> = HashMap::new();
    for m in 0..doc.array("materials").len() {
        let verdict = match vrm::mtoon_outline(doc, m) {
            None => Verdict::NotMtoon,
            Some(o) if o.mode == OutlineWidthMode::None => {
                Verdict::Off(format!("{}: outline width mode none", o.source))
            }
            Some(o) if o.width <= 0.0 => Verdict::Off(format!("{}: outline width 0", o.source)),
            Some(o) => {
                let texture = o
                    .width_texture
                    .as_ref()
                    .and_then(|t| width_texture(doc, t, &mut decoded, &mut out.warnings, m));
                Verdict::On(outline(doc, m, &o, texture))
            }
        };
        out.verdicts.push(verdict);
    }
    out
}

/// The outline to bake for material `m`'s MToon outline `o`. The lighting mix is approximated
/// in the colour: MToon multiplies the outline colour by `mix(1, lit, lightingMix)`, where
/// `lit` is the surface's shading result; at bake time no light is known, so `lit` is the
/// material's `baseColorFactor` (its colour fully lit by a white light of intensity 1;
/// textures, shade colour and rim light left out).
fn outline(
    doc: &Document,
    m: usize,
    o: &vrm::MtoonOutline,
    texture: Option<WidthTexture>,
) -> Outline {
    let base = doc.array("materials")[m]
        .pointer("/pbrMetallicRoughness/baseColorFactor")
        .and_then(Value::as_array)
        .map(|c| {
            [0, 1, 2].map(|i| {
                c.get(i)
                    .and_then(Value::as_f64)
                    .unwrap_or(1.0)
                    .clamp(0.0, 1.0) as f32
            })
        })
        .unwrap_or([1.0; 3]);
    let mix = o.lighting_mix;
    let authored = if o.color_srgb {
        o.color.map(crate::settings::color::srgb_to_linear)
    } else {
        o.color
    };
    let color = [0, 1, 2].map(|i| authored[i] * (1.0 - mix + mix * base[i]));
    let (width, screen, what) = match o.mode {
        OutlineWidthMode::Screen => (
            Width::Fraction(o.width * SCREEN_REFERENCE_SPAN),
            Some(o.width),
            format!(
                "{} of the screen height (screenCoordinates; at the reference framing)",
                o.width
            ),
        ),
        _ => (
            Width::Absolute(o.width),
            None,
            format!("{} m (worldCoordinates)", o.width),
        ),
    };
    let tex = match (&texture, &o.width_texture) {
        (Some(t), Some(r)) => format!(
            ", times textures[{}]'s {} channel at TEXCOORD_{}",
            r.texture,
            ["R", "G"][r.channel.min(1)],
            t.tex_coord
        ),
        _ => String::new(),
    };
    Outline {
        width,
        screen,
        color,
        texture,
        note: format!(
            "its {} outline: {what}{tex}, colour {} (lighting mix {mix})",
            o.source,
            crate::settings::color::hex_color(color)
        ),
    }
}

/// The width texture `t` of material `m`, decoded (once per image); `None`, with a warning,
/// when it cannot be read.
fn width_texture(
    doc: &Document,
    t: &TextureRef,
    decoded: &mut HashMap<usize, Option<Arc<Channel>>>,
    warnings: &mut Vec<String>,
    m: usize,
) -> Option<WidthTexture> {
    let texture = doc.array("textures").get(t.texture)?;
    let Some(image) = texture.get("source").and_then(Value::as_u64) else {
        warnings.push(format!(
            "materials[{m}]: MToon's width texture textures[{}] has no image celhull can read; the width is used without it",
            t.texture
        ));
        return None;
    };
    let image = image as usize;
    let map = decoded
        .entry(image)
        .or_insert_with(|| match decode_channel(doc, image, t.channel) {
            Ok(c) => Some(Arc::new(c)),
            Err(e) => {
                warnings.push(format!(
                    "images[{image}]: MToon's width texture cannot be decoded ({e}); the width is used without it"
                ));
                None
            }
        })
        .clone()?;
    let sampler = texture
        .get("sampler")
        .and_then(Value::as_u64)
        .and_then(|s| doc.array("samplers").get(s as usize));
    let wrap = |k: &str| {
        sampler
            .and_then(|s| s.get(k))
            .and_then(Value::as_u64)
            .unwrap_or(10497)
    };
    let (s, tt) = (wrap("wrapS"), wrap("wrapT"));
    Some(WidthTexture {
        tex_coord: t.tex_coord,
        transform: t.transform,
        repeat: [s != 33071, tt != 33071],
        mirror: [s == 33648, tt == 33648],
        map,
    })
}

/// Channel `channel` of image `image` as values in 0..=1.
fn decode_channel(doc: &Document, image: usize, channel: usize) -> Result<Channel, String> {
    let bytes = doc.image_bytes(image).map_err(|e| e.to_string())?;
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_TEXELS * 4);
    reader.limits(limits);
    let img = reader.decode().map_err(|e| e.to_string())?.into_rgba8();
    let (width, height) = img.dimensions();
    Ok(Channel {
        width,
        height,
        values: img
            .pixels()
            .map(|p| f32::from(p.0[channel.min(3)]) / 255.0)
            .collect(),
    })
}

impl WidthTexture {
    /// The texture's value at texture coordinates `uv` (bilinear, wrapped as its sampler says):
    /// what MToon's vertex shader reads at mip level 0.
    pub fn at(&self, uv: [f32; 2]) -> f32 {
        let t = &self.transform;
        let u = t[0][0] * uv[0] + t[0][1] * uv[1] + t[0][2];
        let v = t[1][0] * uv[0] + t[1][1] * uv[1] + t[1][2];
        let map = &self.map;
        if map.width == 0 || map.height == 0 || !(u.is_finite() && v.is_finite()) {
            return 1.0;
        }
        // Texel centres at half-integers.
        let x = u * map.width as f32 - 0.5;
        let y = v * map.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |xi: f32, yi: f32| {
            let cx = wrap(xi, map.width, self.repeat[0], self.mirror[0]);
            let cy = wrap(yi, map.height, self.repeat[1], self.mirror[1]);
            map.values[cy * map.width as usize + cx]
        };
        let top = texel(x0, y0) * (1.0 - fx) + texel(x0 + 1.0, y0) * fx;
        let bottom = texel(x0, y0 + 1.0) * (1.0 - fx) + texel(x0 + 1.0, y0 + 1.0) * fx;
        (top * (1.0 - fy) + bottom * fy).clamp(0.0, 1.0)
    }
}

/// Texel index `i` of an axis of `n` texels, repeated, mirrored or clamped.
fn wrap(i: f32, n: u32, repeat: bool, mirror: bool) -> usize {
    let n = n as i64;
    // Far outside any texture: clamp before converting, so that huge coordinates cannot overflow.
    let i = (i.clamp(-1e9, 1e9)) as i64;
    let c = if mirror {
        let p = i.rem_euclid(2 * n);
        if p < n { p } else { 2 * n - 1 - p }
    } else if repeat {
        i.rem_euclid(n)
    } else {
        i.clamp(0, n - 1)
    };
    c as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texture(values: Vec<f32>, width: u32, repeat: bool) -> WidthTexture {
        let height = values.len() as u32 / width;
        WidthTexture {
            tex_coord: 0,
            transform: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            repeat: [repeat; 2],
            mirror: [false; 2],
            map: Arc::new(Channel {
                width,
                height,
                values,
            }),
        }
    }

    #[test]
    fn width_textures_sample_bilinear_and_wrap() {
        // Two texels across: 0 on the left, 1 on the right.
        let t = texture(vec![0.0, 1.0, 0.0, 1.0], 2, false);
        assert_eq!(t.at([0.25, 0.5]), 0.0, "a texel centre");
        assert_eq!(t.at([0.75, 0.5]), 1.0);
        assert!(
            (t.at([0.5, 0.5]) - 0.5).abs() < 1e-6,
            "halfway between centres"
        );
        assert_eq!(t.at([0.0, 0.5]), 0.0, "clamped at the edge");
        let r = texture(vec![0.0, 1.0, 0.0, 1.0], 2, true);
        assert!(
            (r.at([0.0, 0.5]) - 0.5).abs() < 1e-6,
            "repeated: the edge blends both ends"
        );
        assert_eq!(r.at([1.25, 0.5]), 0.0);
        assert!(r.at([f32::NAN, 0.0]) == 1.0 && r.at([1e30, 0.0]).is_finite());
    }

    #[test]
    fn the_reference_span_is_the_player_framing() {
        let half = 20f32.to_radians();
        assert!((SCREEN_REFERENCE_SPAN - 1.05 / half.cos()).abs() < 1e-6);
    }
}
