//! glTF scenes for drawing. The `celhull` library reads the file (the document, validation,
//! accessor decoding, URIs kept inside the model's folder, the GLB container,
//! EXT_meshopt_compression, the node walk, animations); this module flattens the default scene
//! into primitives, draws, materials and images, and keeps the rig that poses them (skins,
//! morph targets, node animations).

use std::collections::HashMap;
use std::path::Path;

use celhull::Document;
use celhull::asset::accessor;
use celhull::asset::animation::{Animation, Pose, default_weights};
use celhull::asset::document::{Role, role_of};
use celhull::asset::scene::{Bounds, Scene};
use glam::{Mat4, Vec3};

use crate::error::{Error, Result};

/// Extensions the player understands when a file lists them as required.
const SUPPORTED_REQUIRED: &[&str] = &[
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    "KHR_materials_unlit",
    "EXT_meshopt_compression",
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
    /// Marked by celhull as an outline material ([`Role::Outline`]).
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

/// Per-vertex data that posing does not change (a vertex stream of its own).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct VertexAttrs {
    /// Texture coordinate of the material's UV set.
    pub uv: [f32; 2],
    /// Linear vertex colour as unorm8 (white when absent).
    pub color: [u8; 4],
}

/// JOINTS_n / WEIGHTS_n of a primitive, every set.
#[derive(Clone, Debug, PartialEq)]
pub struct Skinning {
    /// Number of sets (JOINTS_0/WEIGHTS_0, JOINTS_1/WEIGHTS_1, ...).
    pub sets: usize,
    /// Joint indices (into the skin's joints), `sets` entries per vertex, vertex-major.
    pub joints: Vec<[u32; 4]>,
    /// Weights, laid out as `joints`.
    pub weights: Vec<[f32; 4]>,
}

/// One morph target's deltas (either may be absent).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MorphTarget {
    /// POSITION deltas, one per vertex.
    pub positions: Option<Vec<[f32; 3]>>,
    /// NORMAL deltas, one per vertex.
    pub normals: Option<Vec<[f32; 3]>>,
}

/// One triangle-list primitive, always indexed.
#[derive(Clone, Debug)]
pub struct Primitive {
    /// Object-space (bind-space for skins) positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit normals; `None` gives flat shading (the face normals of the posed triangles).
    pub normals: Option<Vec<[f32; 3]>>,
    /// UVs and colours, one per position.
    pub attrs: Vec<VertexAttrs>,
    /// Triangle list indices.
    pub indices: Vec<u32>,
    /// Index into [`Model::materials`].
    pub material: usize,
    /// A celhull hull primitive (outline material or [`Role::Hull`]).
    pub hull: bool,
    /// Object-space bounds (min, max).
    pub bounds: (Vec3, Vec3),
    /// Skin influences, if the primitive has JOINTS_0 and WEIGHTS_0.
    pub skinning: Option<Skinning>,
    /// Morph targets.
    pub targets: Vec<MorphTarget>,
    /// For each joint that moves a vertex, the box of the vertices it moves: skinned vertices
    /// lie inside the convex hull of these boxes as their joints place them.
    pub joint_boxes: Vec<(u32, Bounds)>,
    /// Per target, the box of its POSITION deltas (empty box without them).
    pub target_boxes: Vec<Bounds>,
}

/// A primitive placed in the world by a node.
#[derive(Clone, Debug)]
pub struct Draw {
    /// Index into [`Model::primitives`].
    pub primitive: usize,
    /// The node that shows it.
    pub node: usize,
    /// World transform of the node in the rest pose.
    pub world: Mat4,
    /// The world transform has a negative determinant: front faces wind clockwise.
    pub mirrored: bool,
    /// The node's skin (into [`Rig::skins`]) when the primitive is skinned.
    pub skin: Option<usize>,
    /// Morph weights without animation (the node's, else the mesh's), one per target.
    pub weights: Vec<f32>,
}

impl Draw {
    /// Whether the pose pass moves its vertices.
    pub fn deforms(&self, model: &Model) -> bool {
        self.skin.is_some() || !model.primitives[self.primitive].targets.is_empty()
    }
}

/// A skin: joint nodes and their inverse bind matrices.
#[derive(Clone, Debug)]
pub struct Skin {
    /// Joint node indices.
    pub joints: Vec<usize>,
    /// One inverse bind matrix per joint.
    pub inverse_bind: Vec<Mat4>,
}

/// What poses the scene: the node hierarchy, its rest pose, skins and animations.
#[derive(Clone, Debug)]
pub struct Rig {
    /// Parents and rest world matrices.
    pub scene: Scene,
    /// Local transforms as the file has them.
    pub rest: Pose,
    /// Skins.
    pub skins: Vec<Skin>,
    /// Node animations.
    pub animations: Vec<Animation>,
}

/// The nodes at one moment: world matrices and animated morph weights.
#[derive(Clone, Debug)]
pub struct Posed {
    /// World matrix per node.
    pub world: Vec<Mat4>,
    /// Animated morph weights per node (`None`: the draw's own).
    pub weights: Vec<Option<Vec<f32>>>,
}

/// A loaded scene.
#[derive(Clone, Debug)]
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
    /// World bounds of the body in the rest pose (hull primitives excluded, so baked and plain
    /// files frame alike).
    pub bounds: (Vec3, Vec3),
    /// Skins, animations and the node hierarchy.
    pub rig: Rig,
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

    /// Vertices the pose pass moves per frame, (skinned, morphed), hulls included.
    pub fn deformed_vertices(&self) -> (usize, usize) {
        let mut n = (0, 0);
        for d in &self.draws {
            let p = &self.primitives[d.primitive];
            if d.skin.is_some() {
                n.0 += p.positions.len();
            }
            if !p.targets.is_empty() {
                n.1 += p.positions.len();
            }
        }
        n
    }

    /// The animation named `key`, or at index `key`.
    pub fn find_animation(&self, key: &str) -> Result<usize> {
        let animations = &self.rig.animations;
        if let Some(i) = animations
            .iter()
            .position(|a| a.name.as_deref() == Some(key))
        {
            return Ok(i);
        }
        if let Ok(i) = key.parse::<usize>()
            && i < animations.len()
        {
            return Ok(i);
        }
        let known: Vec<String> = animations
            .iter()
            .enumerate()
            .map(|(i, a)| match &a.name {
                Some(n) => format!("{i} {n:?}"),
                None => i.to_string(),
            })
            .collect();
        Err(Error::msg(if known.is_empty() {
            format!("no animation {key:?}: the file has no animations")
        } else {
            format!("no animation {key:?} (the file has {})", known.join(", "))
        }))
    }

    /// A display name for animation `i`.
    pub fn animation_name(&self, i: usize) -> String {
        match self.rig.animations.get(i).and_then(|a| a.name.clone()) {
            Some(n) => n,
            None => format!("animation {i}"),
        }
    }

    /// The nodes at time `t` (seconds) of `animation`, or in the rest pose for `None`.
    pub fn pose(&self, animation: Option<usize>, t: f32) -> Posed {
        let mut pose = self.rig.rest.clone();
        if let Some(a) = animation.and_then(|a| self.rig.animations.get(a)) {
            a.apply(t, &mut pose);
        }
        Posed {
            world: pose.world(&self.rig.scene),
            weights: pose.weights,
        }
    }

    /// The morph weights of draw `d` in `posed`, one per target of its primitive.
    pub fn weights(&self, d: &Draw, posed: &Posed) -> Vec<f32> {
        let n = self.primitives[d.primitive].targets.len();
        let mut w = posed.weights[d.node]
            .clone()
            .unwrap_or_else(|| d.weights.clone());
        w.resize(n, 0.0);
        w
    }

    /// The joint matrices (joint world times inverse bind) of draw `d`'s skin in `posed`.
    pub fn joint_matrices(&self, d: &Draw, posed: &Posed) -> Option<Vec<Mat4>> {
        let skin = &self.rig.skins[d.skin?];
        Some(
            skin.joints
                .iter()
                .zip(&skin.inverse_bind)
                .map(|(&j, ibm)| posed.world[j] * *ibm)
                .collect(),
        )
    }

    /// World-space points whose convex hull holds every vertex of draw `d` in `posed`: the
    /// corners of its joints' boxes as the joints place them (skins), or of its box (rigid),
    /// grown by the largest displacement its morph weights allow.
    pub fn hull_points(&self, d: &Draw, posed: &Posed) -> Vec<Vec3> {
        let p = &self.primitives[d.primitive];
        let (mut grow_lo, mut grow_hi) = (Vec3::ZERO, Vec3::ZERO);
        for (w, b) in self.weights(d, posed).iter().zip(&p.target_boxes) {
            if *w != 0.0 && !b.is_empty() {
                let (a, c) = (b.min * *w, b.max * *w);
                grow_lo += a.min(c);
                grow_hi += a.max(c);
            }
        }
        let grown = |b: &Bounds| Bounds {
            min: b.min + grow_lo,
            max: b.max + grow_hi,
        };
        let mut out = Vec::new();
        match self.joint_matrices(d, posed) {
            Some(joints) => {
                for (j, b) in &p.joint_boxes {
                    if let Some(m) = joints.get(*j as usize) {
                        out.extend(corners(&grown(b)).map(|c| m.transform_point3(c)));
                    }
                }
            }
            None => {
                let b = grown(&Bounds {
                    min: p.bounds.0,
                    max: p.bounds.1,
                });
                let m = posed.world[d.node];
                out.extend(corners(&b).map(|c| m.transform_point3(c)));
            }
        }
        out
    }

    /// The world positions of draw `d`'s vertices in `posed`, morphed and skinned on the CPU
    /// (the GPU's pose pass computes the same for drawing).
    pub fn posed_positions(&self, d: &Draw, posed: &Posed) -> Vec<Vec3> {
        let p = &self.primitives[d.primitive];
        let mut pos: Vec<Vec3> = p.positions.iter().map(|&q| Vec3::from(q)).collect();
        for (t, w) in p.targets.iter().zip(self.weights(d, posed)) {
            if let (Some(deltas), true) = (&t.positions, w != 0.0) {
                for (q, delta) in pos.iter_mut().zip(deltas) {
                    *q += Vec3::from(*delta) * w;
                }
            }
        }
        match (self.joint_matrices(d, posed), &p.skinning) {
            (Some(joints), Some(s)) => pos
                .iter()
                .enumerate()
                .map(|(v, q)| {
                    let mut m = Mat4::ZERO;
                    for k in v * s.sets..(v + 1) * s.sets {
                        for c in 0..4 {
                            let w = s.weights[k][c];
                            if w != 0.0 {
                                m += joints[s.joints[k][c] as usize] * w;
                            }
                        }
                    }
                    m.transform_point3(*q)
                })
                .collect(),
            _ => {
                let m = posed.world[d.node];
                pos.iter().map(|q| m.transform_point3(*q)).collect()
            }
        }
    }

    /// World bounds of the body in `posed` (of the hulls when there is no body): exact for
    /// deforming draws (their vertices posed on the CPU), the box's corners for rigid ones.
    pub fn bounds_in(&self, posed: &Posed) -> (Vec3, Vec3) {
        for hulls in [false, true] {
            let mut b = Bounds::EMPTY;
            for d in &self.draws {
                let p = &self.primitives[d.primitive];
                if p.hull != hulls || p.positions.is_empty() {
                    continue;
                }
                let points = if d.deforms(self) {
                    self.posed_positions(d, posed)
                } else {
                    self.hull_points(d, posed)
                };
                for c in points {
                    b.add(c);
                }
            }
            if !b.is_empty() {
                return (b.min, b.max);
            }
        }
        (Vec3::ZERO, Vec3::ZERO)
    }

    /// Bounds that hold the body through the whole of `animation` (sampled at 32 times and
    /// at its keyframe ends), for a camera that stays put while it plays; the rest pose for
    /// `None`.
    pub fn animation_bounds(&self, animation: Option<usize>) -> (Vec3, Vec3) {
        let Some(a) = animation.and_then(|a| self.rig.animations.get(a)) else {
            return self.bounds;
        };
        let mut b = Bounds {
            min: self.bounds.0,
            max: self.bounds.1,
        };
        for k in 0..=32 {
            let (lo, hi) = self.bounds_in(&self.pose(animation, a.end * k as f32 / 32.0));
            b = b.union(&Bounds { min: lo, max: hi });
        }
        (b.min, b.max)
    }
}

fn corners(b: &Bounds) -> impl Iterator<Item = Vec3> + '_ {
    (0..8).map(move |i| {
        Vec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        )
    })
}

impl From<celhull::Error> for Error {
    fn from(e: celhull::Error) -> Error {
        Error::msg(e)
    }
}

/// Loads a .gltf, .glb or .obj file.
pub fn load(path: &Path) -> Result<Model> {
    from_document(&Document::load(path)?)
}

/// Loads glTF or GLB bytes; `path` names the file in errors and anchors relative URIs.
pub fn from_slice(bytes: &[u8], path: &Path) -> Result<Model> {
    from_document(&Document::from_slice(bytes, path)?)
}

/// Flattens a document (as loaded by celhull, or built in code) for drawing.
pub fn from_document(doc: &Document) -> Result<Model> {
    for ext in doc.array("extensionsRequired") {
        let name = ext.as_str().unwrap_or_default();
        if !SUPPORTED_REQUIRED.contains(&name) {
            return Err(doc
                .error(format!("requires unsupported extension {name}"))
                .into());
        }
    }
    let typed = doc.typed()?;
    let scene = Scene::build(doc, &typed)?;
    let animations = Animation::read_all(doc, &typed)?;
    let rest = Pose::rest(&typed);
    let mut model = Model {
        primitives: Vec::new(),
        draws: Vec::new(),
        materials: Vec::new(),
        textures: Vec::new(),
        images: Vec::new(),
        bounds: (Vec3::ZERO, Vec3::ZERO),
        rig: Rig {
            scene,
            rest,
            skins: Vec::new(),
            animations,
        },
    };
    materials(doc, &typed, &mut model)?;
    for skin in typed.skins() {
        let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
        let inverse_bind = match skin.inverse_bind_matrices() {
            Some(acc) => accessor::read_mat4(
                doc,
                &acc,
                &format!("skins[{}].inverseBindMatrices", skin.index()),
            )?,
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        if inverse_bind.len() < joints.len() {
            return Err(doc
                .error(format!(
                    "skins[{}] has {} inverse bind matrices for {} joints",
                    skin.index(),
                    inverse_bind.len(),
                    joints.len()
                ))
                .into());
        }
        model.rig.skins.push(Skin {
            joints,
            inverse_bind,
        });
    }

    let default_material = model.materials.len() - 1;
    let mut built: HashMap<(usize, usize), Option<usize>> = HashMap::new();
    let mut seen = vec![false; typed.nodes().len()];
    let shown = model.rig.scene.shown.clone();
    for n in shown {
        if std::mem::replace(&mut seen[n], true) {
            continue;
        }
        let Some(node) = typed.nodes().nth(n) else {
            continue;
        };
        let Some(mesh) = node.mesh() else { continue };
        let world = model.rig.scene.world[n];
        for p in mesh.primitives() {
            let key = (mesh.index(), p.index());
            let index = match built.get(&key) {
                Some(&i) => i,
                None => {
                    let prim = primitive(doc, &mesh, &p, &model.materials, default_material)?;
                    let i = prim.map(|b| {
                        model.primitives.push(b);
                        model.primitives.len() - 1
                    });
                    built.insert(key, i);
                    i
                }
            };
            let Some(i) = index else { continue };
            let prim = &model.primitives[i];
            let skin = match (&prim.skinning, node.skin()) {
                (Some(s), Some(skin)) => {
                    let count = model.rig.skins[skin.index()].joints.len() as u32;
                    if let Some(bad) = s.joints.iter().flatten().find(|&&j| j >= count) {
                        return Err(doc
                            .error(format!(
                                "meshes[{}].primitives[{}]: JOINTS refers to joint {bad}, but skins[{}] has {count}",
                                mesh.index(),
                                p.index(),
                                skin.index()
                            ))
                            .into());
                    }
                    Some(skin.index())
                }
                _ => None,
            };
            let mut weights = default_weights(&node);
            weights.resize(prim.targets.len(), 0.0);
            model.draws.push(Draw {
                primitive: i,
                node: n,
                world,
                mirrored: world.determinant() < 0.0,
                skin,
                weights,
            });
        }
    }
    model.bounds = model.bounds_in(&model.pose(None, 0.0));
    Ok(model)
}

fn materials(doc: &Document, typed: &gltf::Document, model: &mut Model) -> Result<()> {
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

/// Builds one primitive as an indexed triangle list; `None` for points and lines.
fn primitive(
    doc: &Document,
    mesh: &gltf::Mesh,
    p: &gltf::Primitive,
    materials: &[Material],
    default_material: usize,
) -> Result<Option<Primitive>> {
    use gltf::mesh::{Mode, Semantic};
    let at = format!("meshes[{}].primitives[{}]", mesh.index(), p.index());
    let what = |s: &str| format!("{at} {s}");
    let material = p.material().index().unwrap_or(default_material);
    let mat = &materials[material];
    let pos_acc = p
        .get(&Semantic::Positions)
        .ok_or_else(|| doc.error(format!("{at} has no POSITION")))?;
    let positions: Vec<[f32; 3]> = accessor::read_vec3(doc, &pos_acc, &what("POSITION"))?
        .into_iter()
        .map(|v| v.to_array())
        .collect();
    let vcount = positions.len();
    let raw_idx = match p.indices() {
        Some(a) => accessor::read_indices(doc, &a, &what("indices"))?,
        None => (0..vcount as u32).collect(),
    };
    if let Some(&bad) = raw_idx.iter().find(|&&i| i as usize >= vcount) {
        return Err(doc
            .error(format!(
                "{at}: index {bad} is beyond the vertex count {vcount}"
            ))
            .into());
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
    let same_count = |name: String, n: usize| -> Result<()> {
        if n == vcount {
            Ok(())
        } else {
            Err(doc
                .error(format!(
                    "{at} {name} has {n} elements, POSITION has {vcount}"
                ))
                .into())
        }
    };
    let vec3s = |acc: &gltf::Accessor, name: String| -> Result<Vec<[f32; 3]>> {
        let v: Vec<[f32; 3]> = accessor::read_vec3(doc, acc, &what(&name))?
            .into_iter()
            .map(|v| v.to_array())
            .collect();
        same_count(name, v.len())?;
        Ok(v)
    };

    let normals = match p.get(&Semantic::Normals) {
        Some(a) => Some(
            vec3s(&a, "NORMAL".into())?
                .into_iter()
                .map(|n| Vec3::from(n).normalize_or(Vec3::Z).to_array())
                .collect::<Vec<_>>(),
        ),
        None => None,
    };
    let mut attrs = vec![
        VertexAttrs {
            uv: [0.0, 0.0],
            color: [255; 4],
        };
        vcount
    ];
    if let Some(a) = p.get(&Semantic::TexCoords(mat.uv_set)) {
        let name = format!("TEXCOORD_{}", mat.uv_set);
        let uvs = accessor::read_vec2(doc, &a, &what(&name))?;
        same_count(name, uvs.len())?;
        for (v, uv) in attrs.iter_mut().zip(uvs) {
            v.uv = uv;
        }
    }
    if let Some(a) = p.get(&Semantic::Colors(0)) {
        let colors = accessor::read_vec4(doc, &a, &what("COLOR_0"))?;
        same_count("COLOR_0".into(), colors.len())?;
        let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
        for (v, c) in attrs.iter_mut().zip(colors) {
            v.color = c.map(q);
        }
    }

    // Every JOINTS_n / WEIGHTS_n pair, from set 0 up to the first missing one.
    type Set = (Vec<[u16; 4]>, Vec<[f32; 4]>);
    let mut sets: Vec<Set> = Vec::new();
    loop {
        let s = sets.len() as u32;
        let (Some(j), Some(w)) = (p.get(&Semantic::Joints(s)), p.get(&Semantic::Weights(s))) else {
            break;
        };
        let joints = accessor::read_joints(doc, &j, &what(&format!("JOINTS_{s}")))?;
        let weights = accessor::read_vec4(doc, &w, &what(&format!("WEIGHTS_{s}")))?;
        same_count(format!("JOINTS_{s}"), joints.len())?;
        same_count(format!("WEIGHTS_{s}"), weights.len())?;
        sets.push((joints, weights));
    }
    let skinning = (!sets.is_empty()).then(|| {
        let mut s = Skinning {
            sets: sets.len(),
            joints: Vec::with_capacity(vcount * sets.len()),
            weights: Vec::with_capacity(vcount * sets.len()),
        };
        for v in 0..vcount {
            for (j, w) in &sets {
                s.joints.push(j[v].map(u32::from));
                s.weights.push(w[v]);
            }
        }
        s
    });

    let mut targets = Vec::new();
    for (t, target) in p.morph_targets().enumerate() {
        let positions = match target.positions() {
            Some(a) => Some(vec3s(&a, format!("targets[{t}].POSITION"))?),
            None => None,
        };
        let normals = match target.normals() {
            Some(a) => Some(vec3s(&a, format!("targets[{t}].NORMAL"))?),
            None => None,
        };
        targets.push(MorphTarget { positions, normals });
    }

    let prim_json = doc
        .array("meshes")
        .get(mesh.index())
        .and_then(|m| m.get("primitives"))
        .and_then(|ps| ps.get(p.index()));
    let hull = mat.outline || prim_json.and_then(role_of) == Some(Role::Hull);
    let body = Bounds::of(&positions.iter().map(|&p| Vec3::from(p)).collect::<Vec<_>>());
    let bounds = if body.is_empty() {
        (Vec3::ZERO, Vec3::ZERO)
    } else {
        (body.min, body.max)
    };
    let joint_boxes = match &skinning {
        Some(s) => {
            let mut boxes: HashMap<u32, Bounds> = HashMap::new();
            for (k, (j, w)) in s.joints.iter().zip(&s.weights).enumerate() {
                let pos = Vec3::from(positions[k / s.sets]);
                for c in 0..4 {
                    if w[c] != 0.0 {
                        boxes.entry(j[c]).or_insert(Bounds::EMPTY).add(pos);
                    }
                }
            }
            let mut v: Vec<(u32, Bounds)> = boxes.into_iter().collect();
            v.sort_by_key(|(j, _)| *j);
            v
        }
        None => Vec::new(),
    };
    let target_boxes = targets
        .iter()
        .map(|t| match &t.positions {
            Some(d) => Bounds::of(&d.iter().map(|&p| Vec3::from(p)).collect::<Vec<_>>()),
            None => Bounds::EMPTY,
        })
        .collect();
    Ok(Some(Primitive {
        positions,
        normals,
        attrs,
        indices,
        material,
        hull,
        bounds,
        skinning,
        targets,
        joint_boxes,
        target_boxes,
    }))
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
    let b = Bounds::of(&points.iter().map(|&p| Vec3::from(p)).collect::<Vec<_>>());
    if b.is_empty() {
        (Vec3::ZERO, Vec3::ZERO)
    } else {
        (b.min, b.max)
    }
}
