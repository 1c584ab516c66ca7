//! `strip`: remove everything celhull added (hull primitives, hull meshes and nodes, outline
//! materials, their accessors, views and bytes, and the extensions it listed), giving back the
//! original JSON. Also the first step of every bake, so that baking twice never stacks hulls.

use crate::asset::document::{BakeRecord, Document, MARK, Role, mark_of, role_of};
use crate::asset::refs::{Kind, array_name, each_object, renumber, visit};
use crate::error::Result;
use serde_json::{Map, Value};
use std::collections::BTreeSet;

/// What `strip` removed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StripReport {
    /// Hull primitives removed from meshes.
    pub primitives: usize,
    /// Hull meshes and hull nodes removed.
    pub meshes: usize,
    /// Hull nodes removed.
    pub nodes: usize,
    /// Outline materials removed.
    pub materials: usize,
    /// Accessors removed.
    pub accessors: usize,
    /// Derived cutout images (and their textures) removed.
    pub images: usize,
    /// Bytes of buffer data removed.
    pub bytes: usize,
}

impl StripReport {
    /// Whether nothing was removed.
    pub fn is_empty(&self) -> bool {
        *self == StripReport::default()
    }
}

fn referenced(json: &mut Map<String, Value>, kind: Kind) -> BTreeSet<usize> {
    let mut used = BTreeSet::new();
    visit(json, kind, &mut |v| {
        if let Some(i) = v.as_u64() {
            used.insert(i as usize);
        }
    });
    used
}

/// Remove the objects of `kind` in `remove` and renumber every reference to the rest.
fn remove(doc: &mut Document, kind: Kind, remove: &BTreeSet<usize>) {
    if remove.is_empty() {
        return;
    }
    let items = doc.array_mut(array_name(kind));
    let mut remap = Vec::with_capacity(items.len());
    let mut next = 0usize;
    for i in 0..items.len() {
        if remove.contains(&i) {
            remap.push(None);
        } else {
            remap.push(Some(next));
            next += 1;
        }
    }
    let mut i = 0;
    items.retain(|_| {
        let keep = !remove.contains(&i);
        i += 1;
        keep
    });
    renumber(&mut doc.json, kind, &|i| remap.get(i).copied().flatten());
    if kind == Kind::Buffer {
        let mut i = 0;
        doc.buffers.retain(|_| {
            let keep = !remove.contains(&i);
            i += 1;
            keep
        });
    }
    if kind == Kind::Image {
        let mut i = 0;
        doc.images.retain(|_| {
            let keep = !remove.contains(&i);
            i += 1;
            keep
        });
    }
}

/// Remove everything celhull added to `doc`.
pub fn strip(doc: &mut Document) -> Result<StripReport> {
    let mut report = StripReport::default();
    let record = BakeRecord::of(&doc.json).unwrap_or_default();
    remove_hull_primitives(doc, &mut report);
    remove_hull_nodes(doc, &mut report);
    remove_unused_additions(doc, &record, &mut report);
    unlist_extensions(doc, &record);
    remove_created_root(doc, &record);
    Ok(report)
}

/// Remove the hull primitives inside body meshes, and the copied animation channels.
fn remove_hull_primitives(doc: &mut Document, report: &mut StripReport) {
    for mesh in each_object(&mut doc.json, "meshes") {
        if let Some(prims) = mesh.get_mut("primitives").and_then(Value::as_array_mut) {
            let before = prims.len();
            prims.retain(|p| role_of(p) != Some(Role::Hull));
            report.primitives += before - prims.len();
        }
    }
    for animation in each_object(&mut doc.json, "animations") {
        if let Some(channels) = animation.get_mut("channels").and_then(Value::as_array_mut) {
            channels.retain(|c| mark_of(c).is_none());
        }
    }
}

/// Remove the hull nodes, and the `children` arrays that exist only because of them.
fn remove_hull_nodes(doc: &mut Document, report: &mut StripReport) {
    let hull_nodes: BTreeSet<usize> = doc
        .array("nodes")
        .iter()
        .enumerate()
        .filter(|(_, n)| role_of(n) == Some(Role::HullNode))
        .map(|(i, _)| i)
        .collect();
    if !hull_nodes.is_empty() {
        for node in each_object(&mut doc.json, "nodes") {
            if let Some(children) = node.get_mut("children").and_then(Value::as_array_mut) {
                let had = children.len();
                children.retain(|c| {
                    c.as_u64()
                        .is_none_or(|i| !hull_nodes.contains(&(i as usize)))
                });
                if had > 0 && children.is_empty() {
                    node.remove("children");
                }
            }
        }
        report.nodes = hull_nodes.len();
        remove(doc, Kind::Node, &hull_nodes);
    }
}

/// Then remove each kind of added object that nothing kept still refers to: meshes, materials,
/// textures, images, accessors, views (and their bytes) and the buffers celhull created.
fn remove_unused_additions(doc: &mut Document, record: &BakeRecord, report: &mut StripReport) {
    let mut textures = 0;
    for (kind, role, count) in [
        (Kind::Mesh, Role::Hull, &mut report.meshes as &mut usize),
        (Kind::Material, Role::Outline, &mut report.materials),
        (Kind::Texture, Role::CutoutTexture, &mut textures),
        (Kind::Image, Role::CutoutImage, &mut report.images),
        (Kind::Accessor, Role::HullData, &mut report.accessors),
    ] {
        let used = referenced(&mut doc.json, kind);
        let drop: BTreeSet<usize> = doc
            .array(array_name(kind))
            .iter()
            .enumerate()
            .filter(|(i, v)| role_of(v) == Some(role) && !used.contains(i))
            .map(|(i, _)| i)
            .collect();
        *count = drop.len();
        remove(doc, kind, &drop);
    }
    let used = referenced(&mut doc.json, Kind::BufferView);
    let dropped_views: BTreeSet<usize> = doc
        .array("bufferViews")
        .iter()
        .enumerate()
        .filter(|(i, v)| role_of(v) == Some(Role::HullData) && !used.contains(i))
        .map(|(i, _)| i)
        .collect();
    report.bytes = compact_buffers(doc, &dropped_views, record);
    remove(doc, Kind::BufferView, &dropped_views);

    // Buffers celhull created that hold nothing any more.
    let used = referenced(&mut doc.json, Kind::Buffer);
    let drop: BTreeSet<usize> = record
        .created_buffers
        .iter()
        .copied()
        .filter(|i| !used.contains(i) && *i < doc.buffers.len())
        .collect();
    remove(doc, Kind::Buffer, &drop);
}

/// Root arrays the bake created ("materials", "bufferViews", ...) go when empty again; the bake
/// record goes, and so does an `extras` the bake created once it is empty.
fn remove_created_root(doc: &mut Document, record: &BakeRecord) {
    for key in &record.created_properties {
        if doc
            .json
            .get(key)
            .is_some_and(|v| v.as_array().is_some_and(Vec::is_empty))
        {
            doc.json.remove(key);
        }
    }
    if let Some(Value::Object(extras)) = doc.json.get_mut("extras") {
        extras.remove(MARK);
        if extras.is_empty() && record.created_extras {
            doc.json.remove("extras");
        }
    }
}

/// Drop the bytes of removed views: the original part of each buffer (as recorded at bake
/// time) stays untouched; views after it are packed down, keeping their offset modulo 4.
fn compact_buffers(doc: &mut Document, dropped: &BTreeSet<usize>, record: &BakeRecord) -> usize {
    let original_len = |b: usize| record.buffer_byte_lengths.get(&b).map(|&n| n as usize);
    let views: Vec<(usize, usize, usize, usize)> = doc
        .array("bufferViews")
        .iter()
        .enumerate()
        .filter_map(|(i, v)| {
            let buffer = v.get("buffer")?.as_u64()? as usize;
            let offset = v.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
            let length = v.get("byteLength")?.as_u64()? as usize;
            Some((i, buffer, offset, length))
        })
        .collect();
    let mut removed_bytes = 0;
    for b in 0..doc.buffers.len() {
        let dropped_here: Vec<_> = views
            .iter()
            .filter(|v| v.1 == b && dropped.contains(&v.0))
            .collect();
        if dropped_here.is_empty() {
            continue;
        }
        let first_dropped = dropped_here.iter().map(|v| v.2).min().unwrap_or(0);
        let keep_prefix = original_len(b)
            .unwrap_or(first_dropped)
            .min(doc.buffers[b].data.len());
        let mut moved: Vec<_> = views
            .iter()
            .filter(|v| v.1 == b && !dropped.contains(&v.0) && v.2 >= keep_prefix)
            .copied()
            .collect();
        moved.sort_by_key(|v| v.2);
        let old = std::mem::take(&mut doc.buffers[b].data);
        let mut data = old[..keep_prefix].to_vec();
        let mut new_offsets = Vec::new();
        for &(i, _, offset, length) in &moved {
            let at = data.len().next_multiple_of(4) + offset % 4;
            data.resize(at, 0);
            data.extend_from_slice(&old[offset..offset + length]);
            new_offsets.push((i, at));
        }
        removed_bytes += old.len().saturating_sub(data.len());
        let length = data.len();
        doc.buffers[b].data = data;
        doc.buffers[b].changed = true;
        let items = doc.array_mut("bufferViews");
        for (i, at) in new_offsets {
            if let Some(Value::Object(view)) = items.get_mut(i) {
                if at == 0 {
                    view.remove("byteOffset");
                } else {
                    view.insert("byteOffset".into(), Value::from(at));
                }
            }
        }
        if let Some(Value::Object(buffer)) = doc.array_mut("buffers").get_mut(b) {
            buffer.insert("byteLength".into(), Value::from(length));
        }
    }
    removed_bytes
}

fn unlist_extensions(doc: &mut Document, record: &BakeRecord) {
    for name in &record.added_extensions_used {
        // Keep it if something that stays still uses it (a user's own unlit material).
        let still_used = doc
            .array("materials")
            .iter()
            .any(|m| m.get("extensions").and_then(|e| e.get(name)).is_some());
        if still_used {
            continue;
        }
        for key in ["extensionsUsed", "extensionsRequired"] {
            if let Some(Value::Array(list)) = doc.json.get_mut(key) {
                list.retain(|v| v.as_str() != Some(name.as_str()));
                if list.is_empty() {
                    doc.json.remove(key);
                }
            }
        }
    }
}
