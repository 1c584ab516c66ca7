//! Materials and images: the glTF materials reduced to what the player draws, their base
//! colour textures with sampler settings, and the decoded images.

use std::collections::HashMap;

use celhull::Document;
use celhull::asset::document::{Role, role_of};

use super::{AlphaMode, Image, Material, Model, SamplerDesc, Texture, TextureRef, Wrap};
use crate::error::Result;

/// Pushes every material of `typed` into `model` (then the glTF default material), decoding the
/// base colour images they use.
pub(super) fn materials(doc: &Document, typed: &gltf::Document, model: &mut Model) -> Result<()> {
    // Only base colour images are decoded: the player draws nothing else.
    let mut image_map: HashMap<usize, usize> = HashMap::new();
    let mut texture_map: HashMap<usize, usize> = HashMap::new();
    let json = doc.array("materials");
    for m in typed.materials() {
        let raw = m.index().and_then(|i| json.get(i));
        let pbr = m.pbr_metallic_roughness();
        let mut mat = Material {
            base_color: pbr.base_color_factor(),
            // The typed view keeps no material extensions: read the JSON.
            unlit: raw.is_some_and(|r| r.pointer("/extensions/KHR_materials_unlit").is_some()),
            double_sided: m.double_sided(),
            alpha_mode: match m.alpha_mode() {
                gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
                gltf::material::AlphaMode::Mask => AlphaMode::Mask,
                gltf::material::AlphaMode::Blend => AlphaMode::Blend,
            },
            alpha_cutoff: m.alpha_cutoff().unwrap_or(0.5),
            outline: raw.and_then(role_of) == Some(Role::Outline),
            ..Material::default()
        };
        if let Some(info) = pbr.base_color_texture() {
            let tex = info.texture();
            let ti = match texture_map.get(&tex.index()) {
                Some(&t) => t,
                None => {
                    let img = tex.source().ok_or_else(|| {
                        doc.error(format!(
                            "textures[{}] has no image source the player can read (KTX2 or WebP through an extension)",
                            tex.index()
                        ))
                    })?;
                    let ii = match image_map.get(&img.index()) {
                        Some(&i) => i,
                        None => {
                            model.images.push(decode_image(doc, img.index())?);
                            image_map.insert(img.index(), model.images.len() - 1);
                            model.images.len() - 1
                        }
                    };
                    model.textures.push(Texture {
                        image: ii,
                        sampler: sampler_desc(&tex.sampler()),
                    });
                    texture_map.insert(tex.index(), model.textures.len() - 1);
                    model.textures.len() - 1
                }
            };
            let mut transform = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
            mat.uv_set = info.tex_coord();
            if let Some(tt) = info.texture_transform() {
                let [ox, oy] = tt.offset();
                let [sx, sy] = tt.scale();
                let (s, c) = tt.rotation().sin_cos();
                // T * R * S from the KHR_texture_transform spec, as two rows.
                transform = [[c * sx, s * sy, ox], [-s * sx, c * sy, oy]];
                if let Some(set) = tt.tex_coord() {
                    mat.uv_set = set;
                }
            }
            mat.base_texture = Some(TextureRef {
                texture: ti,
                transform,
            });
        }
        model.materials.push(mat);
    }
    model.materials.push(Material::default());
    Ok(())
}

fn decode_image(doc: &Document, index: usize) -> Result<Image> {
    let bytes = doc.image_bytes(index)?;
    let decoded = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| doc.error(format!("images[{index}]: {e}")))?
        .decode()
        .map_err(|e| doc.error(format!("images[{index}] cannot be decoded: {e}")))?
        .to_rgba8();
    Ok(Image {
        width: decoded.width(),
        height: decoded.height(),
        rgba: decoded.into_raw(),
    })
}

fn sampler_desc(s: &gltf::texture::Sampler) -> SamplerDesc {
    use gltf::texture::{MagFilter, MinFilter, WrappingMode};
    let wrap = |w| match w {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::MirroredRepeat => Wrap::Mirror,
        WrappingMode::ClampToEdge => Wrap::Clamp,
    };
    SamplerDesc {
        mag_linear: !matches!(s.mag_filter(), Some(MagFilter::Nearest)),
        min_linear: !matches!(
            s.min_filter(),
            Some(
                MinFilter::Nearest
                    | MinFilter::NearestMipmapNearest
                    | MinFilter::NearestMipmapLinear
            )
        ),
        wrap_u: wrap(s.wrap_s()),
        wrap_v: wrap(s.wrap_t()),
    }
}
