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
    let rgba = img.to_rgba8();
    Ok(Some(AlphaMap {
        width: w,
        height: h,
        alpha: rgba.pixels().map(|p| p.0[3]).collect(),
    }))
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
    let alpha = match alpha {
        Ok(None) => {
            return Verdict::Opaque(Some(format!(
                "{name} is MASK but its texture has no alpha channel: it cuts nothing, an opaque hull"
            )));
        }
        Ok(Some(a)) => {
            let lowest = a.alpha.iter().copied().min().unwrap_or(255);
            if f32::from(lowest) / 255.0 * factor_alpha >= cutoff {
                return Verdict::Opaque(Some(format!(
                    "{name} is MASK but no texel is below the cutoff: it cuts nothing, an opaque hull"
                )));
            }
            Some(a)
        }
        Err(why) => {
            warnings.push(format!(
                "{name}: the cutout's image cannot be decoded ({why}); its hull follows the cutout with the body's own texture, so a card's line does not follow its alpha contour and a coloured outline is tinted by the texture"
            ));
            None
        }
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

/// Texels sampled at most when measuring one part's visible shape (a larger part is sampled
/// on a coarser grid).
pub const MAX_SHAPE_SAMPLES: u64 = 1 << 20;

/// The visible thickness of a cut-out part, in world units: twice the area of what its
/// triangles show of the cutout (texels at or above the threshold) over that shape's
/// perimeter, the alpha contour. That is the width of a strip (a hair strand, a grass blade, a
/// chain-link wire), the radius of a disc, half the side of a square: the size of what the
/// line is drawn around, as a part's thickness is for the part-size limit.
///
/// `triangles` are the part's triangles in texture coordinates (before the texture
/// transform); `texel_world` is the world size of one texel along x and y. `None` when the
/// part shows no contour (nothing cut inside it, or nothing kept).
///
/// Cost: one test per texel its triangles cover (at most [`MAX_SHAPE_SAMPLES`], on a coarser
/// grid beyond), four neighbour reads per kept texel; `seen` (one slot per texel, reused
/// across parts with a new `stamp`) keeps overlapping triangles from counting twice.
pub fn visible_thickness(
    cutout: &Cutout,
    triangles: &[[[f32; 2]; 3]],
    texel_world: [f64; 2],
    seen: &mut Vec<u32>,
    stamp: u32,
) -> Option<f32> {
    let alpha = cutout.alpha.as_ref()?;
    let (w, h) = (alpha.width as i64, alpha.height as i64);
    if w == 0 || h == 0 || !(texel_world[0] > 0.0 && texel_world[1] > 0.0) {
        return None;
    }
    seen.resize((w * h) as usize, 0);
    let threshold = cutout.threshold();
    let wrap = |c: i64, n: i64, repeat: bool| -> Option<i64> {
        if repeat {
            Some(c.rem_euclid(n))
        } else {
            (0..n).contains(&c).then_some(c)
        }
    };
    let at = |x: i64, y: i64| -> Option<usize> {
        Some((wrap(y, h, cutout.repeat[1])? * w + wrap(x, w, cutout.repeat[0])?) as usize)
    };
    let kept = |i: usize| alpha.alpha[i] >= threshold;
    let tris: Vec<[[f64; 2]; 3]> = triangles
        .iter()
        .map(|t| t.map(|uv| cutout.texel_of(uv, [alpha.width, alpha.height])))
        .filter(|t| t.iter().flatten().all(|c| c.is_finite() && c.abs() < 1e7))
        .collect();
    // The grid step: one texel, or coarser for parts covering more than the samples allowed.
    let covered: f64 = tris
        .iter()
        .map(|[a, b, c]| {
            ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])).abs() / 2.0
        })
        .sum();
    let step = ((covered / MAX_SHAPE_SAMPLES as f64).sqrt().ceil() as i64).max(1);
    let (mut area, mut perimeter) = (0.0f64, 0.0f64);
    for [a, b, c] in &tris {
        let d = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        if d.abs() < 1e-12 {
            continue;
        }
        let lo = |k: usize| ((a[k].min(b[k]).min(c[k]) / step as f64).floor() as i64) * step;
        let hi = |k: usize| a[k].max(b[k]).max(c[k]).ceil() as i64;
        let mut y = lo(1);
        while y < hi(1) {
            let mut x = lo(0);
            while x < hi(0) {
                let p = [x as f64 + 0.5, y as f64 + 0.5];
                let edge = |q: &[f64; 2], r: &[f64; 2]| {
                    ((r[0] - q[0]) * (p[1] - q[1]) - (p[0] - q[0]) * (r[1] - q[1])) * d.signum()
                };
                if edge(a, b) >= 0.0
                    && edge(b, c) >= 0.0
                    && edge(c, a) >= 0.0
                    && let Some(i) = at(x, y).filter(|&i| seen[i] != stamp)
                {
                    seen[i] = stamp;
                    if kept(i) {
                        area += texel_world[0] * texel_world[1];
                        // An edge to a cut-away neighbour is the alpha contour (one
                        // beyond a clamped image's border is not).
                        for (dx, dy, length) in [
                            (1, 0, texel_world[1]),
                            (-1, 0, texel_world[1]),
                            (0, 1, texel_world[0]),
                            (0, -1, texel_world[0]),
                        ] {
                            if at(x + dx, y + dy).is_some_and(|j| !kept(j)) {
                                perimeter += length;
                            }
                        }
                    }
                }
                x += step;
            }
            y += step;
        }
    }
    (area > 0.0 && perimeter > 0.0).then(|| (2.0 * area / perimeter) as f32)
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

/// Squared Euclidean distance transform in one dimension (Felzenszwalb and Huttenlocher,
/// the lower envelope of parabolas): on return, `f[q]` is the least of `f[p]` plus the squared
/// distance from p to q (with `f` 0 at seeds and [`FAR`] elsewhere, the squared distance to
/// the nearest seed; it is exact for any values). `v`, `z` and `out` are scratch (`z` one
/// longer).
///
/// Distances along the line are scaled by `scale` (texels of an axis stretched to a common
/// unit), so that two passes give an elliptical distance.
fn edt_1d(f: &mut [f64], v: &mut [usize], z: &mut [f64], out: &mut [f64], scale: f64) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let s2 = scale * scale;
    let meet = |f: &[f64], q: usize, p: usize| {
        ((f[q] + s2 * (q * q) as f64) - (f[p] + s2 * (p * p) as f64))
            / (2.0 * s2 * (q as f64 - p as f64))
    };
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let mut s = meet(f, q, v[k]);
        while s <= z[k] {
            k -= 1;
            s = meet(f, q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let d = q as f64 - v[k] as f64;
        *o = s2 * d * d + f[v[k]];
    }
    f.copy_from_slice(out);
}

/// "No seed here" for [`edt_1d`]: far beyond any squared distance in an image, and small
/// enough that differences of such values stay exact next to squared texel indices.
const FAR: f64 = 1e18;

/// The mask of the texels whose alpha is at least `threshold` (0..=255), grown by `radius`
/// texels along x and y (an ellipse: texels need not be square on the surface): 255 inside,
/// 0 outside. Tiles wrap around where `repeat` says so, and clamp to the edge otherwise.
///
/// Cost: an exact distance transform, O(texels) time, over the image padded by `radius`.
pub fn grow(map: &AlphaMap, threshold: u8, radius: [f32; 2], repeat: [bool; 2]) -> Vec<u8> {
    let seeds: Vec<bool> = map.alpha.iter().map(|&a| a >= threshold).collect();
    grown(map.width, map.height, &seeds, radius, repeat)
        .into_iter()
        .map(|g| if g { 255 } else { 0 })
        .collect()
}

/// A line at most this many texels wide (along x) is not limited by the local thickness:
/// it is at the mask's own resolution, where a feature's texels are its detail (bilinear
/// filtering and mipmaps blur them anyway). A low-resolution mask (a hair card's strands,
/// one texel wide for their last few rows) keeps its line to the tips.
pub const UNLIMITED_TEXELS: f64 = 4.0;

/// Like [`grow`], but each feature of the cutout (a strand, a wire, a frame one texel wide,
/// the stem of a sign) is grown by at most `frac` times its own local thickness, so that thin
/// features get a thin line, as small parts do, also where they are joined to a big shape
/// (which keeps its full line). The local thickness at a texel is the diameter of the largest
/// disc inside the kept texels that covers it (a strip's width, a disc's diameter), measured
/// with texels `radius[1] / radius[0]` as tall as they are wide, as on the surface.
///
/// Growth radii are quantised to levels: `radius` divided by powers of sqrt(2), down to the
/// nearest texel's distance (a feature that allows less is not grown). For each level g, the kept
/// texels that survive an opening (an erosion, then a dilation) by a disc of diameter g /
/// `frac` are grown by g; the result is the union of the levels and the kept texels. So a
/// texel's line is at most `frac` times its local thickness, and at most 29% less (one level)
/// than that where it is below `radius`; but never less than the widest level of at most
/// [`UNLIMITED_TEXELS`]. `frac` 0 grows every texel by `radius`.
///
/// Cost: exact distance transforms, O(texels) each: one of the cut texels, one per level in
/// use (at most about 2 log2 of the radius in texels, fewer where no feature has that
/// thickness) for its opening, and one for the growth of all levels at once (a distance
/// transform that starts each kept texel at minus its line squared): O(texels x levels) in
/// all, 8 bytes a texel.
pub fn grow_by_local_thickness(
    map: &AlphaMap,
    threshold: u8,
    radius: [f32; 2],
    repeat: [bool; 2],
    frac: f32,
) -> Vec<u8> {
    if frac.is_nan() || frac <= 0.0 {
        return grow(map, threshold, radius, repeat);
    }
    let (w, h) = (map.width as usize, map.height as usize);
    let kept: Vec<bool> = map.alpha.iter().map(|&a| a >= threshold).collect();
    let mut out: Vec<u8> = kept.iter().map(|&k| if k { 255 } else { 0 }).collect();
    let rx = f64::from(radius[0]);
    if w == 0 || h == 0 || rx.is_nan() || rx <= 0.0 || radius[1].is_nan() || radius[1] <= 0.0 {
        return out;
    }
    // Distances are measured in texels along x; a texel is `sy` of those tall.
    let sy = rx / f64::from(radius[1]);
    // Texel centres meet a disc one texel wider than the shape it fits in (the centres of
    // a strip W texels wide lie within (W + 1) / 2 of a cut texel's centre): an opening by
    // a disc of diameter D keeps the features at least D - 1 texels thick; its radius is
    // widened by half a texel (along the coarser axis, so that no feature grows more).
    let half = 0.5 * sy.max(1.0);
    let levels: Vec<(f64, f64)> = (0..)
        .map(|k| rx * std::f64::consts::FRAC_1_SQRT_2.powi(k))
        // A line shorter than the nearest texel grows nothing.
        .take_while(|&g| g >= sy.min(1.0))
        .take(64)
        .map(|g| (g, g / (2.0 * f64::from(frac)) + half))
        .collect();
    let Some(&(_, widest)) = levels.first() else {
        return out;
    };
    if rx <= UNLIMITED_TEXELS {
        return grow(map, threshold, radius, repeat);
    }
    // The squared distance of every texel to the nearest cut one, up to the widest disc.
    let cut: Vec<bool> = kept.iter().map(|&k| !k).collect();
    let reach = widest + 1.0;
    let to_cut = squared_distances(
        map.width,
        map.height,
        &cut.iter()
            .map(|&c| if c { 0.0 } else { FAR })
            .collect::<Vec<_>>(),
        [1.0, sy],
        [reach, reach / sy],
        repeat,
    );
    // Per kept texel, the line it allows: the radius of the widest level whose opening
    // covers it, and at least the widest level of at most UNLIMITED_TEXELS.
    let floor = levels
        .iter()
        .map(|l| l.0)
        .find(|&g| g <= UNLIMITED_TEXELS * (1.0 + 1e-9))
        .unwrap_or(0.0);
    let mut growth = vec![floor; w * h];
    let mut previous: Option<Vec<bool>> = None;
    for (g, disc) in levels.into_iter().filter(|l| l.0 > floor) {
        // The centres of the discs that fit (a cut texel's centre lies further than the
        // disc's radius) ...
        let centres: Vec<bool> = to_cut.iter().map(|&d| d > disc * disc).collect();
        if !centres.contains(&true) || previous.as_ref() == Some(&centres) {
            // Nothing fits, or the same as at the level above, which allows more.
            previous = Some(centres);
            continue;
        }
        // ... and the texels they cover (the opening).
        let opened = grown(
            map.width,
            map.height,
            &centres,
            [disc as f32, (disc / sy) as f32],
            repeat,
        );
        for (t, o) in growth.iter_mut().zip(opened) {
            if o && *t < g {
                *t = g;
            }
        }
        previous = Some(centres);
    }
    // Every texel within its line of a kept texel: the least of |x - c|^2 - growth(c)^2 over
    // kept texels c is at most 0, one distance transform for all levels (it takes any
    // values at the seeds).
    let start: Vec<f64> = kept
        .iter()
        .zip(&growth)
        .map(|(&k, &g)| if k { -g * g } else { FAR })
        .collect();
    let power = squared_distances(
        map.width,
        map.height,
        &start,
        [1.0, sy],
        [rx, rx / sy],
        repeat,
    );
    let tolerance = 1e-9 * rx * rx; // texels exactly a line away are inside
    for (o, d) in out.iter_mut().zip(power) {
        if d <= tolerance {
            *o = 255;
        }
    }
    out
}

/// The texels within `radius` (an ellipse, in texels along x and y) of a seed.
fn grown(
    width: u32,
    height: u32,
    seeds: &[bool],
    radius: [f32; 2],
    repeat: [bool; 2],
) -> Vec<bool> {
    let [rx, ry] = radius.map(|r| f64::from(r.max(1e-3)));
    // Distances are in units of the radius: inside the ellipse is within 1.
    let r2 = 1.0 + 1e-9; // texels exactly a radius away are inside
    let start: Vec<f64> = seeds.iter().map(|&s| if s { 0.0 } else { FAR }).collect();
    squared_distances(
        width,
        height,
        &start,
        [1.0 / rx, 1.0 / ry],
        [rx, ry],
        repeat,
    )
    .into_iter()
    .map(|d| d <= r2)
    .collect()
}

/// The least, over texels c, of `start[c]` plus the squared distance to c, with one texel
/// `unit[0]` long along x and `unit[1]` along y: with `start` 0 at seeds and [`FAR`]
/// elsewhere, the squared distance to the nearest seed. Exact up to `reach` texels along x
/// and y. The image is padded by `reach` on every side (wrapped where `repeat`
/// says so, its edge texels repeated otherwise), so that distances cross the edges as the
/// sampler does; a reach beyond the image size adds nothing more.
///
/// Cost: two passes of [`edt_1d`], O(texels) time, over the padded image.
fn squared_distances(
    width: u32,
    height: u32,
    start: &[f64],
    unit: [f64; 2],
    reach: [f64; 2],
    repeat: [bool; 2],
) -> Vec<f64> {
    let (w, h) = (width as usize, height as usize);
    let pad = |r: f64, n: usize| {
        if r.is_finite() && r > 0.0 {
            (r.ceil() as usize).min(n)
        } else {
            0
        }
    };
    let (px, py) = (pad(reach[0], w), pad(reach[1], h));
    let (pw, ph) = (w + 2 * px, h + 2 * py);
    let src = |x: isize, y: isize| -> f64 {
        let pick = |c: isize, n: usize, wrap: bool| -> usize {
            if wrap {
                c.rem_euclid(n as isize) as usize
            } else {
                c.clamp(0, n as isize - 1) as usize
            }
        };
        let xs = pick(x, w, repeat[0]);
        let ys = pick(y, h, repeat[1]);
        start[ys * w + xs]
    };
    let mut grid = vec![FAR; pw * ph];
    for y in 0..ph {
        for x in 0..pw {
            grid[y * pw + x] = src(x as isize - px as isize, y as isize - py as isize);
        }
    }
    let n = pw.max(ph);
    let (mut f, mut v, mut z, mut out) = (
        vec![0.0f64; n],
        vec![0usize; n],
        vec![0.0f64; n + 1],
        vec![0.0f64; n],
    );
    for x in 0..pw {
        for y in 0..ph {
            f[y] = grid[y * pw + x];
        }
        edt_1d(
            &mut f[..ph],
            &mut v[..ph],
            &mut z[..=ph],
            &mut out[..ph],
            unit[1],
        );
        for y in 0..ph {
            grid[y * pw + x] = f[y];
        }
    }
    for y in 0..ph {
        let row = &mut grid[y * pw..(y + 1) * pw];
        f[..pw].copy_from_slice(row);
        edt_1d(
            &mut f[..pw],
            &mut v[..pw],
            &mut z[..=pw],
            &mut out[..pw],
            unit[0],
        );
        row.copy_from_slice(&f[..pw]);
    }
    let mut cropped = Vec::with_capacity(w * h);
    for y in 0..h {
        cropped.extend_from_slice(&grid[(y + py) * pw + px..(y + py) * pw + px + w]);
    }
    cropped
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

    fn disk_map(size: u32, r: f32) -> AlphaMap {
        let c = size as f32 / 2.0;
        let alpha = (0..size * size)
            .map(|i| {
                let (x, y) = ((i % size) as f32 + 0.5, (i / size) as f32 + 0.5);
                if (x - c).hypot(y - c) <= r { 255 } else { 0 }
            })
            .collect();
        AlphaMap {
            width: size,
            height: size,
            alpha,
        }
    }

    #[test]
    fn growing_a_disk_gives_a_bigger_disk() {
        let map = disk_map(64, 10.0);
        let grown = grow(&map, 128, [5.0; 2], [false; 2]);
        let area = grown.iter().filter(|&&a| a == 255).count() as f32;
        let expected = std::f32::consts::PI * 15.0 * 15.0;
        assert!(
            (area - expected).abs() / expected < 0.06,
            "{area} vs {expected}"
        );
        // Everything of the original is kept.
        for (g, a) in grown.iter().zip(&map.alpha) {
            assert!(*a == 0 || *g == 255);
        }
    }

    #[test]
    fn growth_is_elliptical_for_stretched_texels() {
        let mut map = AlphaMap {
            width: 32,
            height: 32,
            alpha: vec![0; 1024],
        };
        map.alpha[16 * 32 + 16] = 255;
        let grown = grow(&map, 128, [6.0, 2.0], [false; 2]);
        assert_eq!(grown[16 * 32 + 22], 255, "6 along x");
        assert_eq!(grown[16 * 32 + 23], 0);
        assert_eq!(grown[18 * 32 + 16], 255, "2 along y");
        assert_eq!(grown[19 * 32 + 16], 0);
    }

    #[test]
    fn growth_wraps_on_repeating_textures_only() {
        let mut map = AlphaMap {
            width: 16,
            height: 16,
            alpha: vec![0; 256],
        };
        map.alpha[8 * 16] = 255; // x = 0, y = 8
        let wrapped = grow(&map, 128, [2.0; 2], [true, true]);
        let clamped = grow(&map, 128, [2.0; 2], [false, false]);
        assert_eq!(wrapped[8 * 16 + 15], 255, "wraps to the right edge");
        assert_eq!(clamped[8 * 16 + 15], 0);
        assert_eq!(clamped[8 * 16 + 2], 255);
    }

    #[test]
    fn thin_shapes_grow_less_than_thick_ones() {
        // A disc of radius 10 and a wire one texel wide, 14 texels from it.
        let mut map = disk_map(64, 10.0);
        for y in 4..60 {
            map.alpha[y * 64 + 56] = 255;
        }
        let plain = grow(&map, 128, [7.0; 2], [false; 2]);
        let shaped = grow_by_local_thickness(&map, 128, [7.0; 2], [false; 2], 0.5);
        // The disc (20 across) keeps the full radius of 7 ...
        assert_eq!(shaped[32 * 64 + 32 + 16], 255);
        assert_eq!(plain[32 * 64 + 32 + 16], 255);
        assert_eq!(shaped[32 * 64 + 32 + 17], 0);
        // ... the wire (1 thick) grows by the least level, 3.5 (7 / sqrt(2)^2, the widest
        // of at most UNLIMITED_TEXELS), where the plain growth adds 7.
        assert_eq!(plain[30 * 64 + 50], 255);
        assert_eq!(shaped[30 * 64 + 50], 0);
        assert_eq!(shaped[30 * 64 + 53], 255);
        // frac 0: every shape by the radius; and a line of at most UNLIMITED_TEXELS is the
        // mask's own resolution, not limited.
        assert_eq!(
            grow_by_local_thickness(&map, 128, [7.0; 2], [false; 2], 0.0),
            plain
        );
        assert_eq!(
            grow_by_local_thickness(&map, 128, [3.5; 2], [false; 2], 0.5),
            grow(&map, 128, [3.5; 2], [false; 2])
        );
    }

    /// The kept texels of `grown` in row `y` (as x ranges).
    fn row(grown: &[u8], size: usize, y: usize) -> Vec<usize> {
        (0..size).filter(|&x| grown[y * size + x] == 255).collect()
    }

    #[test]
    fn a_wire_joined_to_a_square_grows_by_its_own_thickness() {
        // A square 48 texels across (x and y 8..56) with a wire one texel wide from its
        // right side to x = 120 along row 30, and a stem 14 texels wide hanging below it
        // (x 24..38, down to y = 120).
        let size = 128usize;
        let mut alpha = vec![0u8; size * size];
        for y in 8..56 {
            for x in 8..56 {
                alpha[y * size + x] = 255;
            }
        }
        for x in 56..120 {
            alpha[30 * size + x] = 255;
        }
        for y in 56..120 {
            for x in 24..38 {
                alpha[y * size + x] = 255;
            }
        }
        let map = AlphaMap {
            width: size as u32,
            height: size as u32,
            alpha,
        };
        let radius = 16.0;
        let shaped = grow_by_local_thickness(&map, 128, [radius; 2], [false; 2], 0.5);
        let plain = grow(&map, 128, [radius; 2], [false; 2]);
        // The square grows by the full radius, as in the plain growth: along row 36 (away
        // from the wire and from the corners, which the opening rounds) from the image's
        // edge to x = 71.
        assert_eq!(row(&shaped, size, 36), (0..72).collect::<Vec<_>>());
        assert!((0..72).all(|x| plain[36 * size + x] == 255));
        // The wire grows by far less than the radius: by the least level, 4 (16 / sqrt(2)^4),
        // away from the square (at x = 100, rows 26..35 only), where the plain growth adds 16.
        let column = |g: &[u8], x: usize| -> Vec<usize> {
            (0..size).filter(|&y| g[y * size + x] == 255).collect()
        };
        assert_eq!(column(&shaped, 100), (26..35).collect::<Vec<_>>());
        assert_eq!(column(&plain, 100), (14..47).collect::<Vec<_>>());
        // The stem (14 thick) by at most half its thickness, 7: its level is 5.66, where the
        // plain growth adds 16.
        assert_eq!(row(&shaped, size, 100), (19..43).collect::<Vec<_>>());
        assert_eq!(row(&plain, size, 100), (8..54).collect::<Vec<_>>());
    }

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
}
