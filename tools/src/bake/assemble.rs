//! The last step of a bake: append the hulls of every mesh, in mesh order (`--hull-as`
//! decides where), their outline materials, and the bake record that `strip` reads.

use super::BakeReport;
use super::finish::{MeshHulls, PartCutout, PartHull};
use crate::asset::document::{
    BakeRecord, Document, ImageSource, MARK, Role, ScreenReference, SkipReason, Skipped, mark,
    mark_of,
};
use crate::error::Result;
use crate::hull::cutout;
use crate::hull::emit;
use crate::settings::color::Color;
use crate::settings::options::{AUTO_DARKEN, BakeOptions, HullAs, OutlineColor};
use serde_json::{Map, Value, json};
use std::collections::BTreeMap;

fn outline_color(typed: &gltf::Document, body: Option<usize>, color: OutlineColor) -> Color {
    match color {
        OutlineColor::Fixed(c) => c,
        OutlineColor::Auto => {
            let base = body
                .and_then(|m| typed.materials().nth(m))
                .map(|m| m.pbr_metallic_roughness().base_color_factor())
                .unwrap_or([1.0; 4]);
            [
                base[0] * AUTO_DARKEN,
                base[1] * AUTO_DARKEN,
                base[2] * AUTO_DARKEN,
            ]
        }
    }
}

/// Append every mesh's hull primitives (in mesh order), one outline material per distinct
/// colour, and the bake record.
pub(super) fn append(
    doc: &mut Document,
    typed: &gltf::Document,
    hulls: Vec<MeshHulls>,
    options: &BakeOptions,
    report: &mut BakeReport,
) -> Result<()> {
    let before = Before::of(doc);
    let mut materials: BTreeMap<MaterialKey, usize> = BTreeMap::new();
    let mut derived = DerivedImages::default();
    for mesh_hulls in hulls {
        append_mesh(
            doc,
            typed,
            mesh_hulls,
            options,
            &mut materials,
            &mut derived,
            report,
        )?;
    }
    report.materials = materials.len();
    report.derived_images = derived.count;
    report.skipped.sort_by_key(|s| (s.mesh, s.primitive));
    record(doc, before, report);
    Ok(())
}

/// What the document held before the hulls were appended, which the bake record lists.
struct Before {
    /// How many buffers there were.
    buffers: usize,
    /// Each buffer's byte length.
    lengths: BTreeMap<usize, u64>,
    /// Whether the root had no `extras`.
    created_extras: bool,
    /// The root's keys.
    keys: Vec<String>,
}

impl Before {
    /// What `doc` holds now.
    fn of(doc: &Document) -> Before {
        Before {
            buffers: doc.buffers.len(),
            lengths: doc
                .buffers
                .iter()
                .enumerate()
                .map(|(i, b)| (i, b.data.len() as u64))
                .collect(),
            created_extras: !doc.json.contains_key("extras"),
            keys: doc.json.keys().cloned().collect(),
        }
    }
}

/// Append one mesh's hull primitives (`--hull-as` decides where), each with its outline
/// material, and count them and the mesh's notes in `report`.
fn append_mesh(
    doc: &mut Document,
    typed: &gltf::Document,
    mut mesh_hulls: MeshHulls,
    options: &BakeOptions,
    materials: &mut BTreeMap<MaterialKey, usize>,
    derived: &mut DerivedImages,
    report: &mut BakeReport,
) -> Result<()> {
    report.notes.extend(mesh_hulls.notes.lines());
    report
        .skipped
        .extend(mesh_hulls.notes.empty_primitives.iter().map(|&p| Skipped {
            mesh: mesh_hulls.mesh,
            primitive: p,
            why: SkipReason::Empty,
        }));
    if mesh_hulls.parts.is_empty() {
        return Ok(());
    }
    report.meshes += 1;
    let mut prims = Vec::with_capacity(mesh_hulls.parts.len());
    for part in &mut mesh_hulls.parts {
        // Coordinates near the f32 limit can overflow when pushed out: refuse them rather
        // than write a position glTF cannot hold.
        let finite = |list: &[[f32; 3]]| list.iter().flatten().all(|c| c.is_finite());
        if !finite(&part.hull.positions) || !part.hull.targets.iter().flatten().all(|t| finite(t)) {
            return Err(doc.error(format!(
                "mesh {} primitive {}: the outline's positions overflow (coordinates too close to the 32-bit float limit)",
                mesh_hulls.mesh, part.hull.body_primitive
            )));
        }
        part.hull.material =
            outline_material_of(doc, typed, part, materials, derived, &mut report.warnings);
        if part.cutout.is_some() {
            report.cutout_hulls += 1;
        }
        report.hulls += 1;
        report.hull_triangles += part.hull.indices.len() / 3;
        report.hull_vertices += part.hull.positions.len();
        prims.push(emit::primitive(doc, &part.hull));
    }
    match options.hull_as {
        HullAs::Primitive => {
            if let Some(Value::Array(list)) =
                doc.array_mut("meshes")[mesh_hulls.mesh].get_mut("primitives")
            {
                list.extend(prims);
            }
        }
        HullAs::Mesh => {
            add_hull_mesh(doc, mesh_hulls.mesh, prims);
        }
    }
    Ok(())
}

/// The outline material of `part`'s hull: the one already made for its colour and mask, or a
/// new one.
fn outline_material_of(
    doc: &mut Document,
    typed: &gltf::Document,
    part: &PartHull,
    materials: &mut BTreeMap<MaterialKey, usize>,
    derived: &mut DerivedImages,
    warnings: &mut Vec<String>,
) -> usize {
    let color = outline_color(typed, part.body_material, part.color);
    let mask = part
        .cutout
        .as_ref()
        .map(|c| derived.mask_for(doc, c, color, warnings));
    let key = MaterialKey {
        color: color.map(f32::to_bits),
        mask: mask.as_ref().map(|m| (m.body, m.texture)),
    };
    match materials.get(&key) {
        Some(&m) => m,
        None => {
            let m = match &mask {
                Some(mask) => cutout_material(doc, color, mask),
                None => emit::outline_material(doc, color),
            };
            materials.insert(key, m);
            m
        }
    }
}

/// Write the bake record into the root `extras`; when nothing got a hull, warn, and record only
/// what was skipped (if anything was).
fn record(doc: &mut Document, before: Before, report: &mut BakeReport) {
    if report.hulls == 0 {
        report
            .warnings
            .push("no triangle primitive to outline: output has no hull".into());
        if !report.skipped.is_empty() {
            // What was skipped is recorded even when nothing got a hull (the record `stamp`
            // would write otherwise, plus the list).
            write_record(
                doc,
                &BakeRecord {
                    version: env!("CARGO_PKG_VERSION").into(),
                    created_extras: before.created_extras,
                    skipped: report.skipped.clone(),
                    ..Default::default()
                },
                report,
            );
        }
        return;
    }
    let mut record = BakeRecord {
        version: env!("CARGO_PKG_VERSION").into(),
        width: f64::from(report.width),
        buffer_byte_lengths: before.lengths,
        created_buffers: (before.buffers..doc.buffers.len()).collect(),
        created_extras: before.created_extras,
        skipped: report.skipped.clone(),
        screen_reference: report.screen_diagonal.map(|d| ScreenReference {
            fov_y_degrees: 40.0,
            height: f64::from(d * crate::hull::mtoon::SCREEN_REFERENCE_SPAN),
        }),
        ..Default::default()
    };
    if doc.use_extension("KHR_materials_unlit", false) {
        record
            .added_extensions_used
            .push("KHR_materials_unlit".into());
    }
    record.created_properties = doc
        .json
        .keys()
        .filter(|k| !before.keys.contains(k) && *k != "extras")
        .cloned()
        .collect();
    write_record(doc, &record, report);
}

/// Put the bake record into the root `extras`.
fn write_record(doc: &mut Document, record: &BakeRecord, report: &mut BakeReport) {
    let marker = record.to_mark();
    match doc.json.entry("extras").or_insert_with(|| json!({})) {
        Value::Object(extras) => {
            if let Some(m) = marker.get(MARK) {
                extras.insert(MARK.into(), m.clone());
            }
        }
        _ => report
            .warnings
            .push("the root `extras` is not an object; `strip` will not know which extensions celhull listed".into()),
    }
}

/// `--hull-as mesh`: a hull mesh, and a child node showing it under every node that shows the
/// body (same skin and morph weights; weight animations copied).
fn add_hull_mesh(doc: &mut Document, body: usize, prims: Vec<Value>) {
    let body_mesh = doc.array("meshes")[body].clone();
    let name = body_mesh
        .get("name")
        .and_then(Value::as_str)
        .unwrap_or("mesh");
    let mut mesh = Map::new();
    mesh.insert("name".into(), json!(format!("{name} outline")));
    mesh.insert("primitives".into(), Value::Array(prims));
    if let Some(w) = body_mesh.get("weights") {
        mesh.insert("weights".into(), w.clone());
    }
    mesh.insert("extras".into(), mark(Role::Hull, Map::new()));
    let hull_mesh = doc.push("meshes", Value::Object(mesh));
    let users: Vec<usize> = doc
        .array("nodes")
        .iter()
        .enumerate()
        .filter(|(_, n)| {
            n.get("mesh").and_then(Value::as_u64) == Some(body as u64) && mark_of(n).is_none()
        })
        .map(|(i, _)| i)
        .collect();
    for parent in users {
        let parent_node = doc.array("nodes")[parent].clone();
        let mut node = Map::new();
        let node_name = parent_node
            .get("name")
            .and_then(Value::as_str)
            .unwrap_or(name);
        node.insert("name".into(), json!(format!("{node_name} outline")));
        node.insert("mesh".into(), json!(hull_mesh));
        for key in ["skin", "weights"] {
            if let Some(v) = parent_node.get(key) {
                node.insert(key.into(), v.clone());
            }
        }
        node.insert("extras".into(), mark(Role::HullNode, Map::new()));
        let child = doc.push("nodes", Value::Object(node));
        if let Value::Object(p) = &mut doc.array_mut("nodes")[parent] {
            match p.entry("children").or_insert_with(|| json!([])) {
                Value::Array(c) => c.push(json!(child)),
                other => *other = json!([child]),
            }
        }
        // The hull must morph like the body: copy the animation channels of its weights.
        // (Without creating an `animations` array where there is none: an empty one is invalid.)
        let animations = doc.json.get_mut("animations").and_then(Value::as_array_mut);
        for animation in animations
            .into_iter()
            .flatten()
            .filter_map(Value::as_object_mut)
        {
            let Some(Value::Array(channels)) = animation.get_mut("channels") else {
                continue;
            };
            let copies: Vec<Value> = channels
                .iter()
                .filter(|c| {
                    c.pointer("/target/node").and_then(Value::as_u64) == Some(parent as u64)
                        && c.pointer("/target/path").and_then(Value::as_str) == Some("weights")
                })
                .map(|c| {
                    let mut copy = c.clone();
                    if let Some(t) = copy.pointer_mut("/target/node") {
                        *t = json!(child);
                    }
                    if let Value::Object(o) = &mut copy {
                        o.insert("extras".into(), mark(Role::HullChannel, Map::new()));
                    }
                    copy
                })
                .collect();
            channels.extend(copies);
        }
    }
}

/// What tells outline materials apart: their colour and, for cutouts, the body material and
/// the derived texture (if any) they take their mask from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct MaterialKey {
    color: [u32; 3],
    mask: Option<(usize, Option<usize>)>,
}

/// The mask an outline material of a cutout takes.
struct Mask {
    /// The body material (its alphaCutoff, alpha factor and baseColorTexture).
    body: usize,
    /// A derived texture replacing the body's texture index (`None`: the body's own).
    texture: Option<usize>,
    /// Whether the derived texture is a grown, binary mask (cutoff 0.5, alpha factor 1).
    grown: bool,
}

/// What tells derived images apart: source image, growth (half texels, x and y), threshold,
/// wrapping, sampler and the part-size fraction its shapes' lines are limited to.
type DerivedKey = (usize, [u32; 2], u8, [bool; 2], Option<usize>, u32);

/// The derived images of a bake, one per source image, growth and threshold (white, so one
/// serves every outline colour).
#[derive(Default)]
struct DerivedImages {
    textures: BTreeMap<DerivedKey, usize>,
    count: usize,
}

impl DerivedImages {
    /// The mask for a hull of `part`'s cutout in `color`: the body's own texture for a black
    /// solid; a white copy with the body's alpha for a coloured one; for a card, a white mask
    /// grown by the width in texels. Falls back to the body's texture where the image cannot
    /// be decoded.
    fn mask_for(
        &mut self,
        doc: &mut Document,
        part: &PartCutout,
        color: Color,
        warnings: &mut Vec<String>,
    ) -> Mask {
        let c = &part.cutout;
        let body = Mask {
            body: c.material,
            texture: None,
            grown: false,
        };
        let (Some(alpha), Some(image)) = (&c.alpha, c.image) else {
            return body;
        };
        let (radius, threshold) = match part.grow_texels {
            // Binarized at the body's own cutoff (alpha times factor against the cutoff).
            Some(r) => {
                // Half-texel steps, so that nearly equal cards share one image.
                (r.map(|r| (r * 2.0).round().max(0.0) as u32), c.threshold())
            }
            None if color == [0.0; 3] => return body,
            None => ([0, 0], 0),
        };
        let grown = part.grow_texels.is_some();
        let key = (
            image,
            radius,
            threshold,
            c.repeat,
            c.sampler,
            part.shape_frac.to_bits(),
        );
        if let Some(&t) = self.textures.get(&key) {
            return Mask {
                body: c.material,
                texture: Some(t),
                grown,
            };
        }
        let (size, values) = if grown {
            let mask = cutout::grow_at_line_resolution(
                alpha,
                threshold.max(1),
                radius.map(|r| r as f32 / 2.0),
                c.repeat,
                part.shape_frac,
            );
            ([mask.width, mask.height], mask.alpha)
        } else {
            ([alpha.width, alpha.height], alpha.alpha.clone())
        };
        let png = match cutout::white_png(size[0], size[1], &values) {
            Ok(png) => png,
            Err(e) => {
                warnings.push(format!(
                    "images[{image}]: the derived cutout image could not be encoded ({e}); the body's texture is used"
                ));
                return body;
            }
        };
        let t = push_derived_texture(doc, &png, image, c.sampler, grown.then_some(radius));
        self.textures.insert(key, t);
        self.count += 1;
        Mask {
            body: c.material,
            texture: Some(t),
            grown,
        }
    }
}

/// Add the derived image `png` of `images[image]` (grown by `grown` half texels, if it is) and
/// a texture showing it with `sampler`; returns the texture's index.
fn push_derived_texture(
    doc: &mut Document,
    png: &[u8],
    image: usize,
    sampler: Option<usize>,
    grown: Option<[u32; 2]>,
) -> usize {
    let view = doc.push_view(png, None, Some(emit::data_mark()));
    let name = match grown {
        Some(radius) => format!(
            "celhull cutout of images[{image}], grown {}x{} texels",
            radius[0] as f32 / 2.0,
            radius[1] as f32 / 2.0
        ),
        None => format!("celhull cutout of images[{image}]"),
    };
    let mut fields = Map::new();
    fields.insert("source".into(), json!(image));
    if let Some(radius) = grown {
        fields.insert(
            "grownTexels".into(),
            json!(radius.map(|r| f64::from(r) / 2.0)),
        );
    }
    let image_index = doc.push(
        "images",
        json!({"name": name, "bufferView": view, "mimeType": "image/png", "extras": mark(Role::CutoutImage, fields)}),
    );
    doc.images.push(ImageSource::BufferView);
    let mut texture = Map::new();
    if let Some(sampler) = sampler {
        texture.insert("sampler".into(), json!(sampler));
    }
    texture.insert("source".into(), json!(image_index));
    texture.insert("extras".into(), mark(Role::CutoutTexture, Map::new()));
    doc.push("textures", Value::Object(texture))
}

/// An outline material that is cut out as the body is: MASK, with the body's
/// `baseColorTexture` (its JSON as it is, texCoord and KHR_texture_transform included; the
/// texture index replaced by a derived one where there is one), alpha factor and cutoff.
fn cutout_material(doc: &mut Document, color: Color, mask: &Mask) -> usize {
    let m = emit::outline_material(doc, color);
    let body = doc.array("materials")[mask.body].clone();
    let mut info = body
        .pointer("/pbrMetallicRoughness/baseColorTexture")
        .cloned()
        .unwrap_or(Value::Null);
    if let (Some(t), Value::Object(o)) = (mask.texture, &mut info) {
        o.insert("index".into(), json!(t));
    }
    let factor_alpha = body
        .pointer("/pbrMetallicRoughness/baseColorFactor/3")
        .cloned()
        .unwrap_or(json!(1.0));
    if let Some(Value::Object(material)) = doc.array_mut("materials").get_mut(m) {
        if let Some(Value::Object(pbr)) = material.get_mut("pbrMetallicRoughness") {
            if let Some(Value::Array(f)) = pbr.get_mut("baseColorFactor") {
                f[3] = if mask.grown { json!(1.0) } else { factor_alpha };
            }
            pbr.insert("baseColorTexture".into(), info);
        }
        material.insert("alphaMode".into(), json!("MASK"));
        if mask.grown {
            material.insert("alphaCutoff".into(), json!(0.5));
        } else if let Some(cutoff) = body.get("alphaCutoff") {
            material.insert("alphaCutoff".into(), cutoff.clone());
        }
        if let Some(name) = material.get("name").and_then(Value::as_str) {
            let name = format!("{name} cutout of materials[{}]", mask.body);
            material.insert("name".into(), json!(name));
        }
        if let Some(Value::Object(mark)) = material.get_mut("extras").and_then(|e| e.get_mut(MARK))
        {
            mark.insert("cutoutOf".into(), json!(mask.body));
            if mask.grown {
                mark.insert("grown".into(), json!(true));
            }
        }
    }
    m
}
