//! glTF scenes for drawing. The `celhull` library reads the file (the document, validation,
//! accessor decoding, URIs kept inside the model's folder, the GLB container,
//! EXT_meshopt_compression, the node walk, animations); this module flattens the default scene
//! into primitives, draws, materials and images, and keeps the rig that poses them (skins,
//! morph targets, node animations).
//!
//! This file holds the types and the entry points ([`load`], [`from_slice`],
//! [`from_document`]); `flatten` builds primitives and draws, `materials` reads materials and
//! images, and `rig` holds skins, animations and posing.

mod flatten;
mod materials;
mod offsets;
mod rig;

use std::path::Path;

use celhull::Document;
use celhull::asset::animation::{Animation, Pose};
use celhull::asset::scene::{Bounds, Scene};
use glam::{Mat4, Vec3};

use crate::error::{Error, Result};

pub use flatten::bounds_of;
pub use rig::{Posed, Rig, Skin};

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
    ///
    /// [`Role::Outline`]: celhull::asset::document::Role::Outline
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
    /// For a hull: the change of each vertex's offset (see [`HullLine`]).
    pub offsets: Option<Vec<[f32; 3]>>,
}

/// What draws a hull's line at a width in pixels (`--line-px`): the world width it was baked
/// with and each vertex's offset from the body position it was pushed out from.
#[derive(Clone, Debug, PartialEq)]
pub struct HullLine {
    /// The world width the hull was baked with (`extras.celhull.width`).
    pub width: f32,
    /// The share of the viewport height the line keeps at every distance, when its material
    /// asks for that (MToon's screenCoordinates, `extras.celhull.screenWidth`).
    pub screen_width: Option<f32>,
    /// Each vertex's offset, in the mesh's space (bind space for skins), one per position.
    pub offsets: Vec<[f32; 3]>,
    /// Read from `_OUTLINE_OFFSET` (exact); else recovered from the hull's own shape.
    pub from_attribute: bool,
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
    ///
    /// [`Role::Hull`]: celhull::asset::document::Role::Hull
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
    /// For a hull: what redraws its line at a width in pixels.
    pub line: Option<HullLine>,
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
    materials::materials(doc, &typed, &mut model)?;
    model.rig.skins = rig::skins(doc, &typed)?;
    flatten::draws(doc, &typed, &mut model)?;
    model.bounds = model.bounds_in(&model.pose(None, 0.0));
    Ok(model)
}
