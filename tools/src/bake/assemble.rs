//! The last step of a bake: append the hulls of every mesh, in mesh order (`--hull-as`
//! decides where), their outline materials, and the bake record that `strip` reads.

use super::BakeReport;
use super::mesh::MeshHulls;
use crate::document::{BakeRecord, Document, MARK, Role, mark, mark_of};
use crate::emit::{self, Color};
use crate::error::Result;
use crate::options::{AUTO_DARKEN, BakeOptions, HullAs, OutlineColor};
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
    let buffers_before = doc.buffers.len();
    let lengths: BTreeMap<usize, u64> = doc
        .buffers
        .iter()
        .enumerate()
        .map(|(i, b)| (i, b.data.len() as u64))
        .collect();
    let created_extras = !doc.json.contains_key("extras");
    let keys_before: Vec<String> = doc.json.keys().cloned().collect();
    let mut materials: BTreeMap<[u32; 3], usize> = BTreeMap::new();
    for mut mesh_hulls in hulls {
        report.notes.extend(mesh_hulls.notes.lines());
        if mesh_hulls.parts.is_empty() {
            continue;
        }
        report.meshes += 1;
        let mut prims = Vec::with_capacity(mesh_hulls.parts.len());
        for part in &mut mesh_hulls.parts {
            let color = outline_color(typed, part.body_material, part.color);
            let key = color.map(f32::to_bits);
            part.hull.material = match materials.get(&key) {
                Some(&m) => m,
                None => {
                    let m = emit::outline_material(doc, color);
                    materials.insert(key, m);
                    m
                }
            };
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
    }
    report.materials = materials.len();
    if report.hulls == 0 {
        report
            .warnings
            .push("no triangle primitive to outline: output has no hull".into());
        return Ok(());
    }
    let mut record = BakeRecord {
        version: env!("CARGO_PKG_VERSION").into(),
        width: f64::from(report.width),
        buffer_byte_lengths: lengths,
        created_buffers: (buffers_before..doc.buffers.len()).collect(),
        created_extras,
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
        .filter(|k| !keys_before.contains(k) && *k != "extras")
        .cloned()
        .collect();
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
    Ok(())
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
