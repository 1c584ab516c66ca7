//! Alpha cutouts (alphaMode MASK): which materials really cut anything, and the alpha the
//! hull follows. A hull of a MASK body is MASK too, cut where the body is cut; a card's hull
//! follows the alpha contour with the body's mask grown by the outline width (see `grow`).
//! Images are decoded once per file (PNG, JPEG, WebP through the `image` crate); an image
//! that cannot be decoded (KTX2/basisu) is still followed with the body's own texture.

use crate::asset::document::{Document, ImageSource};
use crate::asset::uri;
use serde_json::Value;
use std::collections::BTreeMap;
use std::sync::Arc;

mod grow;
mod shape;

pub use grow::{
    COARSE_ERROR, UNLIMITED_TEXELS, grow, grow_at_line_resolution, grow_by_local_thickness,
};
pub use shape::{MAX_SHAPE_SAMPLES, visible_thickness};

/// The most texels an image may have to be decoded (larger ones are followed undecoded).
pub const MAX_DECODED_TEXELS: u64 = 64 << 20;

/// A decoded alpha channel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AlphaMap {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// One alpha value per texel, rows top first.
    pub alpha: Vec<u8>,
}

/// What a material's alpha does to its hull.
#[derive(Debug, Clone)]
pub enum Verdict {
    /// Not MASK, or MASK that cuts nothing (no alpha below the cutoff): an ordinary hull.
    Opaque(Option<String>),
    /// MASK whose every texel is cut: the body is invisible, so it gets no hull.
    Invisible(String),
    /// A real cutout: the hull follows it.
    Cut(Arc<Cutout>),
}

/// A MASK material whose hull follows its cutout.
#[derive(Debug, Clone)]
pub struct Cutout {
    /// The body material.
    pub material: usize,
    /// The body's `alphaCutoff` (0.5 when absent).
    pub cutoff: f32,
    /// The alpha of its `baseColorFactor`.
    pub factor_alpha: f32,
    /// Its `baseColorTexture`, exactly as in the file (texCoord, extensions and all).
    pub texture_info: Value,
    /// The texture's image, if any.
    pub image: Option<usize>,
    /// The texture's sampler (copied to derived textures).
    pub sampler: Option<usize>,
    /// Whether the sampler repeats (so that growing the mask wraps around the edges).
    pub repeat: [bool; 2],
    /// Texture coordinate sets the hull must carry (TEXCOORD_0 up to the one the texture
    /// reads, so that the sets stay contiguous).
    pub sets: usize,
    /// The set the texture reads (KHR_texture_transform's `texCoord` wins over the
    /// textureInfo's).
    pub set: usize,
    /// KHR_texture_transform's scale (texels per UV unit are multiplied by it).
    pub uv_scale: [f32; 2],
    /// KHR_texture_transform's offset and rotation (radians), with the scale above: where a
    /// UV lands in the image.
    pub uv_offset: [f32; 2],
    /// See `uv_offset`.
    pub uv_rotation: f32,
    /// The decoded alpha, when the image could be decoded.
    pub alpha: Option<Arc<AlphaMap>>,
}

/// Every material's verdict, and warnings about images that could not be decoded.
#[derive(Debug, Clone, Default)]
pub struct Cutouts {
    /// Per material index.
    pub materials: Vec<Verdict>,
    /// Things the user should know.
    pub warnings: Vec<String>,
}

impl Cutouts {
    /// The verdict for material `m` (`None`: the default material, opaque).
    pub fn of(&self, m: Option<usize>) -> &Verdict {
        static OPAQUE: Verdict = Verdict::Opaque(None);
        m.and_then(|m| self.materials.get(m)).unwrap_or(&OPAQUE)
    }
}

fn number(v: Option<&Value>, default: f64) -> f32 {
    v.and_then(Value::as_f64).unwrap_or(default) as f32
}

/// The texture's image: `source`, or EXT_texture_webp's / KHR_texture_basisu's / MSFT's.
fn image_of(texture: &Value) -> Option<usize> {
    if let Some(s) = texture.get("source").and_then(Value::as_u64) {
        return Some(s as usize);
    }
    let ext = texture.get("extensions")?.as_object()?;
    ["EXT_texture_webp", "EXT_texture_avif", "KHR_texture_basisu"]
        .iter()
        .find_map(|k| ext.get(*k)?.get("source")?.as_u64())
        .map(|s| s as usize)
}

/// The bytes of image `i`, if they can be read.
pub fn image_bytes(doc: &Document, i: usize) -> Option<Vec<u8>> {
    let json = doc.array("images").get(i)?;
    match doc.images.get(i)? {
        ImageSource::BufferView => {
            let view = json.get("bufferView")?.as_u64()? as usize;
            doc.view_bytes(view).map(<[u8]>::to_vec)
        }
        ImageSource::DataUri => uri::decode_data(json.get("uri")?.as_str()?)
            .ok()
            .map(|d| d.1),
        ImageSource::File(path) => std::fs::read(path).ok(),
        ImageSource::Missing => None,
    }
}

/// Decode the alpha of `bytes` (PNG, JPEG or WebP). `Ok(None)`: the image has no alpha
/// channel; `Err`: it cannot be decoded here.
pub fn decode_alpha(bytes: &[u8]) -> Result<Option<AlphaMap>, String> {
    if let Some(decoded) = png_alpha(bytes) {
        return decoded;
    }
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    if reader.format().is_none() {
        return Err("not a PNG, JPEG or WebP image".into());
    }
    let mut reader = reader;
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_DECODED_TEXELS * 4);
    reader.limits(limits);
    let (w, h) = reader.into_dimensions().map_err(|e| e.to_string())?;
    if u64::from(w) * u64::from(h) > MAX_DECODED_TEXELS {
        return Err(format!("{w}x{h} texels is more than celhull decodes"));
    }
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_DECODED_TEXELS * 16);
    reader.limits(limits);
    let img = reader.decode().map_err(|e| e.to_string())?;
    if !img.color().has_alpha() {
        return Ok(None);
    }
    // `into_rgba8` keeps an RGBA8 image's buffer instead of copying it.
    let rgba = img.into_rgba8();
    Ok(Some(AlphaMap {
        width: w,
        height: h,
        alpha: rgba.as_raw().chunks_exact(4).map(|p| p[3]).collect(),
    }))
}

/// The alpha of an 8-bit (or less), non-interlaced PNG, read a row at a time so that the
/// colour channels are never held whole (a 2k RGBA image is 16 MiB of them). `None`: another
/// kind of image (JPEG, WebP, a 16-bit or interlaced PNG), for `image` to decode.
fn png_alpha(bytes: &[u8]) -> Option<Result<Option<AlphaMap>, String>> {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    decoder.set_limits(png::Limits {
        bytes: (MAX_DECODED_TEXELS * 4) as usize,
    });
    let mut reader = decoder.read_info().ok()?;
    let info = reader.info();
    let (w, h) = (info.width, info.height);
    if info.interlaced || info.bit_depth == png::BitDepth::Sixteen {
        return None;
    }
    if u64::from(w) * u64::from(h) > MAX_DECODED_TEXELS {
        return Some(Err(format!("{w}x{h} texels is more than celhull decodes")));
    }
    let channels = match reader.output_color_type() {
        (png::ColorType::Rgba, png::BitDepth::Eight) => 4,
        (png::ColorType::GrayscaleAlpha, png::BitDepth::Eight) => 2,
        (png::ColorType::Rgba | png::ColorType::GrayscaleAlpha, _) => return None,
        _ => return Some(Ok(None)),
    };
    let texels = w as usize * h as usize;
    let mut alpha = Vec::with_capacity(texels);
    while alpha.len() < texels {
        match reader.next_row() {
            Ok(Some(row)) => {
                let pixels = row.data().chunks_exact(channels).take(w as usize);
                alpha.extend(pixels.map(|p| p[channels - 1]));
            }
            Ok(None) => return Some(Err("the PNG ends before its last row".into())),
            Err(e) => return Some(Err(e.to_string())),
        }
    }
    Some(Ok(Some(AlphaMap {
        width: w,
        height: h,
        alpha,
    })))
}

/// Decide, for every material of `doc`, what its alpha does to its hull.
///
/// Cost: each image a MASK material uses is decoded once.
pub fn analyse(doc: &Document) -> Cutouts {
    let mut out = Cutouts::default();
    let mut decoded: BTreeMap<usize, Result<Option<Arc<AlphaMap>>, String>> = BTreeMap::new();
    for (m, material) in doc.array("materials").iter().enumerate() {
        let verdict = verdict(doc, m, material, &mut decoded, &mut out.warnings);
        out.materials.push(verdict);
    }
    out
}

/// What material `m`'s alpha does to its hull (see [`Verdict`]), its image decoded into
/// `decoded` once per file.
///
/// Long because it reads every field of the material, its texture, sampler and texture
/// transform that the cutout depends on, in the order the verdicts need them.
fn verdict(
    doc: &Document,
    m: usize,
    material: &Value,
    decoded: &mut BTreeMap<usize, Result<Option<Arc<AlphaMap>>, String>>,
    warnings: &mut Vec<String>,
) -> Verdict {
    if material.get("alphaMode").and_then(Value::as_str) != Some("MASK") {
        return Verdict::Opaque(None);
    }
    let name = match material.get("name").and_then(Value::as_str) {
        Some(n) => format!("material {n:?}"),
        None => format!("material {m}"),
    };
    let cutoff = number(material.get("alphaCutoff"), 0.5);
    let pbr = material.get("pbrMetallicRoughness");
    let factor_alpha = pbr
        .and_then(|p| p.get("baseColorFactor"))
        .and_then(|f| f.get(3))
        .and_then(Value::as_f64)
        .unwrap_or(1.0) as f32;
    let Some(info) = pbr.and_then(|p| p.get("baseColorTexture")) else {
        return if factor_alpha >= cutoff {
            Verdict::Opaque(Some(format!(
                "{name} is MASK without a texture and its alpha is above the cutoff: it cuts nothing, an opaque hull"
            )))
        } else {
            Verdict::Invisible(format!(
                "{name} is MASK and its alpha is below the cutoff everywhere: the body is invisible, no hull"
            ))
        };
    };
    let texture = info
        .get("index")
        .and_then(Value::as_u64)
        .and_then(|t| doc.array("textures").get(t as usize));
    let image = texture.and_then(image_of);
    let sampler = texture
        .and_then(|t| t.get("sampler"))
        .and_then(Value::as_u64)
        .map(|s| s as usize);
    let wrap = |key: &str| {
        // REPEAT (10497, the default) and MIRRORED_REPEAT (33648) both tile.
        sampler
            .and_then(|s| doc.array("samplers").get(s))
            .and_then(|s| s.get(key))
            .and_then(Value::as_u64)
            .is_none_or(|w| w != 33071)
    };
    let transform = info.pointer("/extensions/KHR_texture_transform");
    let set = transform
        .and_then(|t| t.get("texCoord"))
        .or_else(|| info.get("texCoord"))
        .and_then(Value::as_u64)
        .unwrap_or(0);
    let base_set = info.get("texCoord").and_then(Value::as_u64).unwrap_or(0);
    let scale = transform.and_then(|t| t.get("scale"));
    let uv_scale = [0, 1].map(|k| number(scale.and_then(|s| s.get(k)), 1.0).abs());
    let offset = transform.and_then(|t| t.get("offset"));
    let uv_offset = [0, 1].map(|k| number(offset.and_then(|o| o.get(k)), 0.0));
    let uv_rotation = number(transform.and_then(|t| t.get("rotation")), 0.0);
    let alpha = match image {
        Some(i) => decoded
            .entry(i)
            .or_insert_with(|| match image_bytes(doc, i) {
                Some(bytes) => decode_alpha(&bytes).map(|a| a.map(Arc::new)),
                None => Err("its bytes cannot be read".into()),
            })
            .clone(),
        None => Err("the texture has no image celhull can read".into()),
    };
    let alpha = match cut_alpha(&name, alpha, factor_alpha, cutoff, warnings) {
        Ok(alpha) => alpha,
        Err(opaque) => return opaque,
    };
    Verdict::Cut(Arc::new(Cutout {
        material: m,
        cutoff,
        factor_alpha,
        texture_info: info.clone(),
        image,
        sampler,
        repeat: [wrap("wrapS"), wrap("wrapT")],
        sets: set.max(base_set) as usize + 1,
        set: set as usize,
        uv_scale,
        uv_offset,
        uv_rotation,
        alpha,
    }))
}

/// The decoded alpha a MASK material `name` cuts with: `Err` with its opaque verdict where the
/// image has no alpha channel or no texel below the cutoff; `Ok(None)` (and a warning) where it
/// cannot be decoded, so that the hull follows the body's own texture.
fn cut_alpha(
    name: &str,
    alpha: Result<Option<Arc<AlphaMap>>, String>,
    factor_alpha: f32,
    cutoff: f32,
    warnings: &mut Vec<String>,
) -> Result<Option<Arc<AlphaMap>>, Verdict> {
    match alpha {
        Ok(None) => Err(Verdict::Opaque(Some(format!(
            "{name} is MASK but its texture has no alpha channel: it cuts nothing, an opaque hull"
        )))),
        Ok(Some(a)) => {
            let lowest = a.alpha.iter().copied().min().unwrap_or(255);
            if f32::from(lowest) / 255.0 * factor_alpha >= cutoff {
                return Err(Verdict::Opaque(Some(format!(
                    "{name} is MASK but no texel is below the cutoff: it cuts nothing, an opaque hull"
                ))));
            }
            Ok(Some(a))
        }
        Err(why) => {
            warnings.push(format!(
                "{name}: the cutout's image cannot be decoded ({why}); its hull follows the cutout with the body's own texture, so a card's line does not follow its alpha contour and a coloured outline is tinted by the texture"
            ));
            Ok(None)
        }
    }
}

impl Cutout {
    /// Where texture coordinates `uv` land in the cutout's image, in texels (x right, y down),
    /// through KHR_texture_transform (offset, rotation, scale), before any wrapping.
    pub fn texel_of(&self, uv: [f32; 2], size: [u32; 2]) -> [f64; 2] {
        let [u, v] = uv.map(f64::from);
        let [su, sv] = self.uv_scale.map(f64::from);
        let (sin, cos) = f64::from(self.uv_rotation).sin_cos();
        let x = cos * su * u + sin * sv * v + f64::from(self.uv_offset[0]);
        let y = -sin * su * u + cos * sv * v + f64::from(self.uv_offset[1]);
        [x * f64::from(size[0]), y * f64::from(size[1])]
    }

    /// The alpha threshold of the body, as a texel value: texels at or above it are kept.
    pub fn threshold(&self) -> u8 {
        if self.factor_alpha <= 0.0 {
            return 255;
        }
        (self.cutoff / self.factor_alpha * 255.0)
            .ceil()
            .clamp(0.0, 255.0) as u8
    }
}

/// The glass extensions: a material with one of these is see-through without being BLEND.
pub const GLASS: &[&str] = &[
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_diffuse_transmission",
];

/// The glass extension material `m` of `doc` uses, if any.
pub fn glass_of(doc: &Document, m: Option<usize>) -> Option<&'static str> {
    let ext = doc.array("materials").get(m?)?.get("extensions")?;
    GLASS.iter().copied().find(|k| ext.get(*k).is_some())
}

/// A grey-and-alpha PNG of white texels with `alpha`: a derived cutout image (white, so that
/// any outline colour in the material's factor shows as it is).
pub fn white_png(width: u32, height: u32, alpha: &[u8]) -> Result<Vec<u8>, String> {
    let mut la = Vec::with_capacity(alpha.len() * 2);
    for &a in alpha {
        la.extend([255u8, a]);
    }
    let mut out = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Best,
        image::codecs::png::FilterType::Adaptive,
    );
    image::ImageEncoder::write_image(encoder, &la, width, height, image::ExtendedColorType::La8)
        .map_err(|e| e.to_string())?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_decodes_and_opaque_images_have_none() {
        let png = white_png(2, 1, &[0, 200]).unwrap();
        let a = decode_alpha(&png).unwrap().unwrap();
        assert_eq!((a.width, a.height, a.alpha.clone()), (2, 1, vec![0, 200]));
        let mut rgb = Vec::new();
        image::ImageEncoder::write_image(
            image::codecs::png::PngEncoder::new(&mut rgb),
            &[1, 2, 3],
            1,
            1,
            image::ExtendedColorType::Rgb8,
        )
        .unwrap();
        assert_eq!(decode_alpha(&rgb).unwrap(), None);
        assert!(decode_alpha(b"\xABKTX 20\xBB\r\n\x1A\n rest").is_err());
    }

    /// A PNG of `w` x `h` texels in `color` at `depth`, optionally with a palette and tRNS.
    fn encoded(
        (w, h): (u32, u32),
        color: png::ColorType,
        depth: png::BitDepth,
        data: &[u8],
        palette: Option<(&[u8], &[u8])>,
    ) -> Vec<u8> {
        let mut out = Vec::new();
        let mut e = png::Encoder::new(&mut out, w, h);
        e.set_color(color);
        e.set_depth(depth);
        if let Some((plte, trns)) = palette {
            e.set_palette(plte.to_vec());
            e.set_trns(trns.to_vec());
        }
        let mut writer = e.write_header().unwrap();
        writer.write_image_data(data).unwrap();
        writer.finish().unwrap();
        out
    }

    /// The alpha the `image` crate reads (what the row-by-row reader must agree with).
    fn image_alpha(bytes: &[u8]) -> Vec<u8> {
        let img = image::load_from_memory(bytes).unwrap();
        img.to_rgba8().pixels().map(|p| p.0[3]).collect()
    }

    #[test]
    fn png_alpha_read_by_rows_is_the_alpha_image_reads() {
        use png::{BitDepth::*, ColorType::*};
        let (w, h) = (5u32, 3u32);
        let rgba: Vec<u8> = (0..w * h * 4).map(|i| (i * 37 % 256) as u8).collect();
        let ga: Vec<u8> = (0..w * h * 2).map(|i| (i * 53 % 256) as u8).collect();
        let indices: Vec<u8> = (0..w * h).map(|i| (i % 3) as u8).collect();
        let plte = [255u8, 0, 0, 0, 255, 0, 0, 0, 255];
        let rgba16: Vec<u8> = (0..w * h * 8).map(|i| (i * 29 % 256) as u8).collect();
        let cases = [
            ("RGBA8", encoded((w, h), Rgba, Eight, &rgba, None), true),
            (
                "GA8",
                encoded((w, h), GrayscaleAlpha, Eight, &ga, None),
                true,
            ),
            (
                "indexed with tRNS",
                encoded((w, h), Indexed, Eight, &indices, Some((&plte, &[0, 128]))),
                true,
            ),
            // Left to `image` (as interlaced images are): 16 bits.
            (
                "RGBA16",
                encoded((w, h), Rgba, Sixteen, &rgba16, None),
                false,
            ),
        ];
        for (name, bytes, by_rows) in cases {
            assert_eq!(png_alpha(&bytes).is_some(), by_rows, "{name}");
            let a = decode_alpha(&bytes).unwrap().unwrap();
            assert_eq!((a.width, a.height), (w, h), "{name}");
            assert_eq!(a.alpha, image_alpha(&bytes), "{name}");
        }
        // No alpha: none, by rows too.
        let rgb = encoded((1, 1), Rgb, Eight, &[1, 2, 3], None);
        assert_eq!(png_alpha(&rgb).map(Result::unwrap), Some(None));
        // A PNG cut short says so rather than giving a short mask.
        let noise: Vec<u8> = (0..64u32 * 64 * 4).map(|i| (i * i % 251) as u8).collect();
        let cut = &encoded((64, 64), Rgba, Eight, &noise, None);
        assert!(png_alpha(cut).is_some_and(|a| a.is_ok()));
        assert!(decode_alpha(&cut[..cut.len() / 2]).is_err());
    }
}
