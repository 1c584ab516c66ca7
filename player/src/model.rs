//! glTF loading: the default scene flattened into primitives, draws and materials on the CPU.
//!
//! Buffers and images are decoded here (not by gltf's `import` feature) so that every read is
//! bounds-checked and bad files give a one-line error instead of a panic.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use gltf::json::validation::Validate;

use crate::error::{Error, Result};

/// Upper bound on decoded elements per accessor, so a hostile count cannot allocate gigabytes.
pub const MAX_ELEMENTS: usize = 1 << 28;

/// Extensions the player understands when a file lists them as required.
const SUPPORTED_REQUIRED: &[&str] = &[
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    "KHR_materials_unlit",
];

/// glTF alpha mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AlphaMode {
    /// Alpha ignored.
    Opaque,
    /// Alpha tested against the cutoff.
    Mask,
    /// Alpha blended.
    Blend,
}

/// A reference from a material to a texture, with its KHR_texture_transform as a 2x3 matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`Model::textures`].
    pub texture: usize,
    /// Rows of the 2x3 UV transform (identity without KHR_texture_transform).
    pub transform: [[f32; 3]; 2],
}

/// A material, reduced to what the player draws.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Linear RGBA base colour factor.
    pub base_color: [f32; 4],
    /// Base colour texture, if any.
    pub base_texture: Option<TextureRef>,
    /// Which TEXCOORD_n the base colour texture reads.
    pub uv_set: u32,
    /// KHR_materials_unlit: flat colour, no lighting.
    pub unlit: bool,
    /// glTF doubleSided: no back-face culling.
    pub double_sided: bool,
    /// Alpha mode.
    pub alpha_mode: AlphaMode,
    /// Cutoff for [`AlphaMode::Mask`].
    pub alpha_cutoff: f32,
    /// Marked by celhull as an outline material (`extras.celhull.role == "outline"`).
    pub outline: bool,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            base_color: [1.0; 4],
            base_texture: None,
            uv_set: 0,
            unlit: false,
            double_sided: false,
            alpha_mode: AlphaMode::Opaque,
            alpha_cutoff: 0.5,
            outline: false,
        }
    }
}

/// Texture wrap mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Wrap {
    /// REPEAT.
    Repeat,
    /// MIRRORED_REPEAT.
    Mirror,
    /// CLAMP_TO_EDGE.
    Clamp,
}

/// Sampler settings taken from the glTF sampler.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SamplerDesc {
    /// Magnification filter is linear (else nearest).
    pub mag_linear: bool,
    /// Minification filter is linear (else nearest).
    pub min_linear: bool,
    /// Wrap along U.
    pub wrap_u: Wrap,
    /// Wrap along V.
    pub wrap_v: Wrap,
}

/// A texture: an image plus sampler settings.
#[derive(Clone, Debug)]
pub struct Texture {
    /// Index into [`Model::images`].
    pub image: usize,
    /// Sampler settings.
    pub sampler: SamplerDesc,
}

/// A decoded RGBA8 image (sRGB encoded, as glTF base colour textures are).
#[derive(Clone, Debug)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major RGBA8 pixels.
    pub rgba: Vec<u8>,
}

/// Per-vertex data besides the position (kept in a second stream so position-only draws stay lean).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct VertexAttrs {
    /// Unit normal.
    pub normal: [f32; 3],
    /// Texture coordinate of the material's UV set.
    pub uv: [f32; 2],
    /// Linear vertex colour as unorm8 (white when absent).
    pub color: [u8; 4],
}

/// One triangle-list primitive, always indexed.
#[derive(Clone, Debug)]
pub struct Primitive {
    /// Object-space positions.
    pub positions: Vec<[f32; 3]>,
    /// Normals, UVs, colours, one per position.
    pub attrs: Vec<VertexAttrs>,
    /// Triangle list indices.
    pub indices: Vec<u32>,
    /// Index into [`Model::materials`].
    pub material: usize,
    /// A celhull hull primitive (outline material or `extras.celhull.role == "hull"`).
    pub hull: bool,
    /// Object-space bounds (min, max).
    pub bounds: (Vec3, Vec3),
}

/// A primitive placed in the world by a node.
#[derive(Clone, Debug)]
pub struct Draw {
    /// Index into [`Model::primitives`].
    pub primitive: usize,
    /// World transform of the node.
    pub world: Mat4,
    /// The world transform has a negative determinant: front faces wind clockwise.
    pub mirrored: bool,
}

/// A loaded scene.
#[derive(Clone, Debug, Default)]
pub struct Model {
    /// Geometry, shared by draws.
    pub primitives: Vec<Primitive>,
    /// What to draw and where.
    pub draws: Vec<Draw>,
    /// Materials; the last one is the glTF default material.
    pub materials: Vec<Material>,
    /// Textures.
    pub textures: Vec<Texture>,
    /// Decoded images.
    pub images: Vec<Image>,
    /// World bounds of the body (hull primitives excluded, so baked and plain files frame alike).
    pub bounds: (Vec3, Vec3),
}

impl Model {
    /// Triangles and vertices drawn, split into (body, hull).
    pub fn counts(&self) -> ((usize, usize), (usize, usize)) {
        let mut body = (0, 0);
        let mut hull = (0, 0);
        for d in &self.draws {
            let p = &self.primitives[d.primitive];
            let c = if p.hull { &mut hull } else { &mut body };
            c.0 += p.indices.len() / 3;
            c.1 += p.positions.len();
        }
        (body, hull)
    }
}

/// Loads a .gltf or .glb file.
pub fn load(path: &Path) -> Result<Model> {
    let bytes = std::fs::read(path).map_err(|e| Error::file(path, format!("cannot read: {e}")))?;
    from_slice(&bytes, path)
}

/// Loads glTF or GLB bytes; `path` names the file in errors and anchors relative URIs.
pub fn from_slice(bytes: &[u8], path: &Path) -> Result<Model> {
    let fail = |m: String| Error::file(path, m);
    let gltf = gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| fail(format!("not a valid glTF or GLB file: {e}")))?;
    let root = gltf.document.as_json();
    for ext in &root.extensions_required {
        if !SUPPORTED_REQUIRED.contains(&ext.as_str()) {
            return Err(fail(format!("requires unsupported extension {ext}")));
        }
    }
    // gltf's own check refuses required extensions it does not know (KHR_mesh_quantization);
    // run it ourselves and keep every other finding, which guards all the index lookups below.
    let mut problems = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |p, e| {
        let p = p();
        if !p.as_str().starts_with("extensionsRequired") {
            problems.push(format!("{}: {e}", p.as_str()));
        }
    });
    if let Some(first) = problems.first() {
        return Err(fail(format!("invalid glTF: {first}")));
    }
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut loader = Loader {
        path,
        json: raw_json(bytes),
        base,
        buffers: Vec::new(),
    };
    loader.load_buffers(&gltf.document, gltf.blob.as_deref())?;
    loader.build(&gltf.document)
}

struct Loader<'p> {
    path: &'p Path,
    json: serde_json::Value,
    base: PathBuf,
    buffers: Vec<Vec<u8>>,
}

impl Loader<'_> {
    fn err(&self, m: impl std::fmt::Display) -> Error {
        Error::file(self.path, m)
    }

    fn load_buffers(&mut self, doc: &gltf::Document, blob: Option<&[u8]>) -> Result<()> {
        for b in doc.buffers() {
            let data = match b.source() {
                gltf::buffer::Source::Bin => blob
                    .ok_or_else(|| self.err(format!("buffer {} has no GLB BIN chunk", b.index())))?
                    .to_vec(),
                gltf::buffer::Source::Uri(uri) => self.read_uri(uri)?,
            };
            if data.len() < b.length() {
                return Err(self.err(format!(
                    "buffer {} holds {} bytes but byteLength is {}",
                    b.index(),
                    data.len(),
                    b.length()
                )));
            }
            self.buffers.push(data);
        }
        Ok(())
    }

    fn read_uri(&self, uri: &str) -> Result<Vec<u8>> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let (meta, data) = rest
                .split_once(',')
                .ok_or_else(|| self.err("malformed data: URI"))?;
            if !meta.ends_with(";base64") {
                return Err(self.err("data: URI is not base64"));
            }
            return base64_decode(data).ok_or_else(|| self.err("bad base64 in data: URI"));
        }
        let file = self.base.join(percent_decode(uri));
        std::fs::read(&file).map_err(|e| self.err(format!("cannot read {}: {e}", file.display())))
    }

    /// Bytes of a buffer view, bounds-checked.
    fn view_bytes(&self, view: &gltf::buffer::View) -> Result<&[u8]> {
        let buf = &self.buffers[view.buffer().index()];
        let end = view.offset().checked_add(view.length());
        match end {
            Some(end) if end <= buf.len() => Ok(&buf[view.offset()..end]),
            _ => Err(self.err(format!(
                "bufferView {} runs past the end of its buffer",
                view.index()
            ))),
        }
    }

    /// Decodes a float accessor (with normalized integers mapped to [0,1]/[-1,1]).
    /// Returns the flat data and the number of components.
    fn read_floats(&self, acc: &gltf::Accessor) -> Result<(Vec<f32>, usize)> {
        use gltf::accessor::{DataType, Dimensions};
        let n = match acc.dimensions() {
            Dimensions::Scalar => 1,
            Dimensions::Vec2 => 2,
            Dimensions::Vec3 => 3,
            Dimensions::Vec4 => 4,
            _ => return Err(self.err(format!("accessor {} is a matrix", acc.index()))),
        };
        let dt = acc.data_type();
        let norm = acc.normalized();
        let conv = move |b: &[u8]| -> f32 {
            match dt {
                DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                DataType::U8 if norm => b[0] as f32 / 255.0,
                DataType::U8 => b[0] as f32,
                DataType::I8 if norm => (b[0] as i8 as f32 / 127.0).max(-1.0),
                DataType::I8 => b[0] as i8 as f32,
                DataType::U16 if norm => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
                DataType::U16 => u16::from_le_bytes([b[0], b[1]]) as f32,
                DataType::I16 if norm => {
                    (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0)
                }
                DataType::I16 => i16::from_le_bytes([b[0], b[1]]) as f32,
                DataType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
            }
        };
        let raw = self.read_raw(acc, n, dt.size())?;
        let cs = dt.size();
        let out = raw.chunks_exact(cs).map(conv).collect();
        Ok((out, n))
    }

    /// Decodes an index accessor.
    fn read_indices(&self, acc: &gltf::Accessor) -> Result<Vec<u32>> {
        use gltf::accessor::{DataType, Dimensions};
        if acc.dimensions() != Dimensions::Scalar {
            return Err(self.err(format!("index accessor {} is not scalar", acc.index())));
        }
        let dt = acc.data_type();
        let raw = self.read_raw(acc, 1, dt.size())?;
        Ok(match dt {
            DataType::U8 => raw.iter().map(|&b| b as u32).collect(),
            DataType::U16 => raw
                .chunks_exact(2)
                .map(|b| u16::from_le_bytes([b[0], b[1]]) as u32)
                .collect(),
            DataType::U32 => raw
                .chunks_exact(4)
                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect(),
            _ => {
                return Err(self.err(format!(
                    "index accessor {} has a non-integer type",
                    acc.index()
                )));
            }
        })
    }

    /// Tightly packed little-endian bytes of an accessor (stride removed, sparse applied).
    fn read_raw(&self, acc: &gltf::Accessor, n: usize, cs: usize) -> Result<Vec<u8>> {
        let count = acc.count();
        let elem = n * cs;
        if count.saturating_mul(n) > MAX_ELEMENTS {
            return Err(self.err(format!(
                "accessor {} count {count} is too large",
                acc.index()
            )));
        }
        let mut out = vec![0u8; count * elem];
        let range_err = || {
            self.err(format!(
                "accessor {} reads past the end of its bufferView",
                acc.index()
            ))
        };
        if let Some(view) = acc.view() {
            let bytes = self.view_bytes(&view)?;
            let stride = view.stride().unwrap_or(elem);
            if stride < elem {
                return Err(self.err(format!(
                    "accessor {} has byteStride smaller than its element",
                    acc.index()
                )));
            }
            if count > 0 {
                let need = acc
                    .offset()
                    .checked_add(stride.saturating_mul(count - 1))
                    .and_then(|v| v.checked_add(elem));
                if need.is_none_or(|need| need > bytes.len()) {
                    return Err(range_err());
                }
            }
            for i in 0..count {
                let s = acc.offset() + i * stride;
                out[i * elem..(i + 1) * elem].copy_from_slice(&bytes[s..s + elem]);
            }
        }
        if let Some(sparse) = acc.sparse() {
            let k = sparse.count();
            let iv = sparse.indices();
            let ibytes = self.view_bytes(&iv.view())?;
            let isz = match iv.index_type() {
                gltf::accessor::sparse::IndexType::U8 => 1,
                gltf::accessor::sparse::IndexType::U16 => 2,
                gltf::accessor::sparse::IndexType::U32 => 4,
            };
            let vv = sparse.values();
            let vbytes = self.view_bytes(&vv.view())?;
            let ineed = iv.offset().checked_add(k.saturating_mul(isz));
            let vneed = vv.offset().checked_add(k.saturating_mul(elem));
            if ineed.is_none_or(|x| x > ibytes.len()) || vneed.is_none_or(|x| x > vbytes.len()) {
                return Err(self.err(format!(
                    "sparse accessor {} reads past its bufferViews",
                    acc.index()
                )));
            }
            for j in 0..k {
                let o = iv.offset() + j * isz;
                let b = &ibytes[o..o + isz];
                let idx = match isz {
                    1 => b[0] as usize,
                    2 => u16::from_le_bytes([b[0], b[1]]) as usize,
                    _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
                };
                if idx >= count {
                    return Err(self.err(format!(
                        "sparse accessor {} index {idx} is beyond its count {count}",
                        acc.index()
                    )));
                }
                let vo = vv.offset() + j * elem;
                out[idx * elem..(idx + 1) * elem].copy_from_slice(&vbytes[vo..vo + elem]);
            }
        }
        Ok(out)
    }

    fn build(&self, doc: &gltf::Document) -> Result<Model> {
        let mut model = Model::default();
        // Only base colour images are decoded: the player draws nothing else.
        let mut image_map: HashMap<usize, usize> = HashMap::new();
        let mut texture_map: HashMap<usize, usize> = HashMap::new();
        for m in doc.materials() {
            let pbr = m.pbr_metallic_roughness();
            let mut mat = Material {
                base_color: pbr.base_color_factor(),
                unlit: m.unlit(),
                double_sided: m.double_sided(),
                alpha_mode: match m.alpha_mode() {
                    gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
                    gltf::material::AlphaMode::Mask => AlphaMode::Mask,
                    gltf::material::AlphaMode::Blend => AlphaMode::Blend,
                },
                alpha_cutoff: m.alpha_cutoff().unwrap_or(0.5),
                outline: m.index().is_some_and(|i| {
                    celhull_role(self.json["materials"].get(i)) == Some("outline")
                }),
                ..Material::default()
            };
            if let Some(info) = pbr.base_color_texture() {
                let tex = info.texture();
                let ti = match texture_map.get(&tex.index()) {
                    Some(&t) => t,
                    None => {
                        let img = tex.source().ok_or_else(|| {
                            Error::file(
                                self.path,
                                format!(
                                    "textures[{}] has no image source the player can read (KTX2 or WebP through an extension)",
                                    tex.index()
                                ),
                            )
                        })?;
                        let ii = match image_map.get(&img.index()) {
                            Some(&i) => i,
                            None => {
                                model.images.push(self.load_image(&img)?);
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
        let default_material = model.materials.len();
        model.materials.push(Material::default());

        let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
            Some(s) => s.nodes().collect(),
            None => {
                let mut is_child = vec![false; doc.nodes().len()];
                for n in doc.nodes() {
                    for c in n.children() {
                        is_child[c.index()] = true;
                    }
                }
                doc.nodes().filter(|n| !is_child[n.index()]).collect()
            }
        };
        let mut prim_map: HashMap<(usize, usize), Option<usize>> = HashMap::new();
        let mut on_path = vec![false; doc.nodes().len()];
        let mut stack: Vec<(gltf::Node, Mat4, bool)> = roots
            .into_iter()
            .map(|n| (n, Mat4::IDENTITY, true))
            .collect();
        // Iterative walk; `false` entries pop a node off the current path (cycle guard).
        while let Some((node, parent, enter)) = stack.pop() {
            if !enter {
                on_path[node.index()] = false;
                continue;
            }
            if on_path[node.index()] {
                return Err(self.err(format!("node {} is its own ancestor", node.index())));
            }
            on_path[node.index()] = true;
            let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
            if !world.is_finite() {
                return Err(self.err(format!("node {} has a non-finite transform", node.index())));
            }
            if let Some(mesh) = node.mesh() {
                for p in mesh.primitives() {
                    let key = (mesh.index(), p.index());
                    let idx = match prim_map.get(&key) {
                        Some(&i) => i,
                        None => {
                            let built = self.primitive(
                                mesh.index(),
                                &p,
                                &model.materials,
                                default_material,
                            )?;
                            let i = built.map(|b| {
                                model.primitives.push(b);
                                model.primitives.len() - 1
                            });
                            prim_map.insert(key, i);
                            i
                        }
                    };
                    if let Some(i) = idx {
                        model.draws.push(Draw {
                            primitive: i,
                            world,
                            mirrored: world.determinant() < 0.0,
                        });
                    }
                }
            }
            stack.push((node.clone(), parent, false));
            for c in node.children() {
                stack.push((c, world, true));
            }
        }
        model.bounds = world_bounds(&model);
        Ok(model)
    }

    fn load_image(&self, img: &gltf::Image) -> Result<Image> {
        let bytes = match img.source() {
            gltf::image::Source::View { view, .. } => self.view_bytes(&view)?.to_vec(),
            gltf::image::Source::Uri { uri, .. } => self.read_uri(uri)?,
        };
        let decoded = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| self.err(format!("image {}: {e}", img.index())))?
            .decode()
            .map_err(|e| self.err(format!("image {} cannot be decoded: {e}", img.index())))?
            .to_rgba8();
        Ok(Image {
            width: decoded.width(),
            height: decoded.height(),
            rgba: decoded.into_raw(),
        })
    }

    /// Builds one primitive as an indexed triangle list; `None` for points and lines.
    fn primitive(
        &self,
        mesh_index: usize,
        p: &gltf::Primitive,
        materials: &[Material],
        default_material: usize,
    ) -> Result<Option<Primitive>> {
        use gltf::mesh::{Mode, Semantic};
        let material = p.material().index().unwrap_or(default_material);
        let mat = &materials[material];
        let pos_acc = p
            .get(&Semantic::Positions)
            .ok_or_else(|| self.err("a mesh primitive has no POSITION"))?;
        let (pos, n) = self.read_floats(&pos_acc)?;
        if n != 3 {
            return Err(self.err("POSITION is not a VEC3"));
        }
        if pos.iter().any(|v| !v.is_finite()) {
            return Err(self.err(format!(
                "POSITION accessor {} has NaN or infinity",
                pos_acc.index()
            )));
        }
        let positions: Vec<[f32; 3]> = pos.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let vcount = positions.len();
        let raw_idx = match p.indices() {
            Some(a) => self.read_indices(&a)?,
            None => (0..vcount as u32).collect(),
        };
        if let Some(&bad) = raw_idx.iter().find(|&&i| i as usize >= vcount) {
            return Err(self.err(format!("index {bad} is beyond the vertex count {vcount}")));
        }
        let indices: Vec<u32> = match p.mode() {
            Mode::Triangles => raw_idx[..raw_idx.len() / 3 * 3].to_vec(),
            Mode::TriangleStrip => (0..raw_idx.len().saturating_sub(2))
                .flat_map(|i| {
                    if i % 2 == 0 {
                        [raw_idx[i], raw_idx[i + 1], raw_idx[i + 2]]
                    } else {
                        [raw_idx[i + 1], raw_idx[i], raw_idx[i + 2]]
                    }
                })
                .collect(),
            Mode::TriangleFan => (1..raw_idx.len().saturating_sub(1))
                .flat_map(|i| [raw_idx[0], raw_idx[i], raw_idx[i + 1]])
                .collect(),
            _ => return Ok(None),
        };

        let attr = |sem: Semantic, want: &[usize]| -> Result<Option<(Vec<f32>, usize)>> {
            match p.get(&sem) {
                None => Ok(None),
                Some(a) => {
                    let (d, n) = self.read_floats(&a)?;
                    if !want.contains(&n) || d.len() / n != vcount {
                        return Err(self.err(format!(
                            "attribute {sem:?} (accessor {}) has the wrong type or count",
                            a.index()
                        )));
                    }
                    Ok(Some((d, n)))
                }
            }
        };
        let normals = attr(Semantic::Normals, &[3])?;
        let uvs = attr(Semantic::TexCoords(mat.uv_set), &[2])?;
        let colors = attr(Semantic::Colors(0), &[3, 4])?;
        let mut attrs = vec![
            VertexAttrs {
                normal: [0.0, 0.0, 1.0],
                uv: [0.0, 0.0],
                color: [255; 4],
            };
            vcount
        ];
        for (i, a) in attrs.iter_mut().enumerate() {
            if let Some((d, _)) = &normals {
                let v = Vec3::new(d[i * 3], d[i * 3 + 1], d[i * 3 + 2]).normalize_or(Vec3::Z);
                a.normal = v.to_array();
            }
            if let Some((d, _)) = &uvs {
                a.uv = [d[i * 2], d[i * 2 + 1]];
            }
            if let Some((d, n)) = &colors {
                let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
                a.color = [
                    q(d[i * n]),
                    q(d[i * n + 1]),
                    q(d[i * n + 2]),
                    if *n == 4 { q(d[i * n + 3]) } else { 255 },
                ];
            }
        }
        let mesh_json = self.json["meshes"].get(mesh_index);
        let prim_json = mesh_json.and_then(|m| m["primitives"].get(p.index()));
        let hull = mat.outline || celhull_role(prim_json) == Some("hull");
        let (mut positions, mut attrs, mut indices) = (positions, attrs, indices);
        if normals.is_none() && !hull {
            // glTF: without NORMAL, render flat; unweld so each face gets its own normal.
            let mut np = Vec::with_capacity(indices.len());
            let mut na = Vec::with_capacity(indices.len());
            for t in indices.chunks_exact(3) {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(positions[i as usize]));
                let fnrm = (b - a).cross(c - a).normalize_or(Vec3::Z).to_array();
                for &i in t {
                    np.push(positions[i as usize]);
                    let mut v = attrs[i as usize];
                    v.normal = fnrm;
                    na.push(v);
                }
            }
            indices = (0..np.len() as u32).collect();
            positions = np;
            attrs = na;
        }
        let bounds = bounds_of(&positions);
        Ok(Some(Primitive {
            positions,
            attrs,
            indices,
            material,
            hull,
            bounds,
        }))
    }
}

/// `extras.celhull.role` of a JSON object, if present.
fn celhull_role(obj: Option<&serde_json::Value>) -> Option<&str> {
    obj?.get("extras")?.get("celhull")?.get("role")?.as_str()
}

/// The document's raw JSON (for `extras`, which the typed model here does not keep).
fn raw_json(bytes: &[u8]) -> serde_json::Value {
    let json: &[u8] = if bytes.starts_with(b"glTF") {
        match gltf::binary::Glb::from_slice(bytes) {
            Ok(g) => return serde_json::from_slice(&g.json).unwrap_or_default(),
            Err(_) => &[],
        }
    } else {
        bytes
    };
    serde_json::from_slice(json).unwrap_or_default()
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

/// Min and max of a point set (a zero box at the origin when empty).
pub fn bounds_of(points: &[[f32; 3]]) -> (Vec3, Vec3) {
    if points.is_empty() {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    points.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), p| {
        (lo.min(Vec3::from(*p)), hi.max(Vec3::from(*p)))
    })
}

fn world_bounds(model: &Model) -> (Vec3, Vec3) {
    let mut lo = Vec3::MAX;
    let mut hi = Vec3::MIN;
    let mut any = false;
    for pass_hull in [false, true] {
        for d in &model.draws {
            let p = &model.primitives[d.primitive];
            // Hull primitives only count when there is nothing else (a hull-only file).
            if p.hull != pass_hull || p.positions.is_empty() {
                continue;
            }
            let (a, b) = p.bounds;
            for i in 0..8 {
                let c = Vec3::new(
                    if i & 1 == 0 { a.x } else { b.x },
                    if i & 2 == 0 { a.y } else { b.y },
                    if i & 4 == 0 { a.z } else { b.z },
                );
                let w = d.world.transform_point3(c);
                lo = lo.min(w);
                hi = hi.max(w);
                any = true;
            }
        }
        if any {
            return (lo, hi);
        }
    }
    (Vec3::ZERO, Vec3::ZERO)
}

fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%'
            && i + 2 < b.len()
            && s.is_char_boundary(i + 3)
            && let Ok(v) = u8::from_str_radix(&s[i + 1..i + 3], 16)
        {
            out.push(v);
            i += 3;
            continue;
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Standard base64 (padding optional); `None` on a bad character.
pub fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    let mut acc = 0u32;
    let mut bits = 0;
    for c in s.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' | b'\n' | b'\r' | b' ' => continue,
            _ => return None,
        } as u32;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_roundtrip_known() {
        assert_eq!(base64_decode("aGVsbG8=").unwrap(), b"hello");
        assert_eq!(base64_decode("aGk").unwrap(), b"hi");
        assert!(base64_decode("a*b").is_none());
    }

    #[test]
    fn percent() {
        assert_eq!(percent_decode("a%20b.bin"), "a b.bin");
        assert_eq!(percent_decode("100%"), "100%");
    }
}
