//! `inspect`: what is in a file: meshes, primitives, triangles, materials, hulls and width.

use crate::asset::document::{BakeRecord, Document, Role, mark_of, role_of};
use crate::error::Result;
use gltf::mesh::Mode;
use serde_json::{Value, json};
use std::fmt::Write as _;

/// Count the triangles a primitive draws.
fn triangles(prim: &gltf::Primitive) -> usize {
    let n = prim
        .indices()
        .map(|a| a.count())
        .or_else(|| prim.get(&gltf::Semantic::Positions).map(|a| a.count()))
        .unwrap_or(0);
    match prim.mode() {
        Mode::Triangles => n / 3,
        Mode::TriangleStrip | Mode::TriangleFan => n.saturating_sub(2),
        _ => 0,
    }
}

/// A summary of `doc` as JSON (the `--json` output).
pub fn inspect(doc: &Document) -> Result<Value> {
    let typed = doc.typed()?;
    let bake = BakeRecord::of(&doc.json);
    let mut meshes = Vec::new();
    let mut totals = Totals::default();
    for mesh in typed.meshes() {
        meshes.push(mesh_summary(doc, bake.as_ref(), &mesh, &mut totals));
    }
    let materials: Vec<Value> = typed
        .materials()
        .map(|m| {
            json!({
                "index": m.index(),
                "name": m.name(),
                "outline": role_of(&doc.array("materials")[m.index().unwrap_or(0)]) == Some(Role::Outline),
                "alpha_mode": format!("{:?}", m.alpha_mode()),
                "double_sided": m.double_sided(),
            })
        })
        .collect();
    let outline_materials = materials.iter().filter(|m| m["outline"] == true).count();
    Ok(json!({
        "file": doc.path.display().to_string(),
        "meshes": meshes,
        "materials": materials,
        "nodes": typed.nodes().len(),
        "scenes": typed.scenes().len(),
        "skins": typed.skins().len(),
        "animations": typed.animations().len(),
        "totals": {
            "meshes": typed.meshes().len(),
            "primitives": totals.prims,
            "triangles": totals.tris,
            "hulls": totals.hulls,
            "hull_triangles": totals.hull_tris,
            // Hull triangles per body triangle: what the outline adds to what a viewer draws.
            "hull_over_body": (totals.tris > 0).then(|| totals.hull_tris as f64 / totals.tris as f64),
            "materials": materials.len(),
            "outline_materials": outline_materials,
        },
        "width": bake.as_ref().map(|b| b.width),
        "baked_by": bake.as_ref().map(|b| b.version.clone()),
        "vrm": vrm_summary(doc),
    }))
}

/// The primitive and triangle counts of a file, body and hull apart.
#[derive(Default)]
struct Totals {
    /// Primitives.
    prims: usize,
    /// Body triangles.
    tris: usize,
    /// Hull primitives.
    hulls: usize,
    /// Hull triangles.
    hull_tris: usize,
}

/// The summary of one mesh and its primitives, counted into `totals`; `bake` says why a body
/// primitive got no hull.
fn mesh_summary(
    doc: &Document,
    bake: Option<&BakeRecord>,
    mesh: &gltf::Mesh,
    totals: &mut Totals,
) -> Value {
    let skipped = |mesh: usize, primitive: usize| {
        bake.and_then(|b| {
            b.skipped
                .iter()
                .find(|s| s.mesh == mesh && s.primitive == primitive)
        })
        .map(|s| s.why.as_str())
    };
    let json_mesh = &doc.array("meshes")[mesh.index()];
    let mut prims = Vec::new();
    for prim in mesh.primitives() {
        let json_prim = &json_mesh["primitives"][prim.index()];
        let is_hull =
            role_of(json_prim) == Some(Role::Hull) || role_of(json_mesh) == Some(Role::Hull);
        let t = triangles(&prim);
        let vertices = prim
            .get(&gltf::Semantic::Positions)
            .map_or(0, |a| a.count());
        totals.prims += 1;
        if is_hull {
            totals.hulls += 1;
            totals.hull_tris += t;
        } else {
            totals.tris += t;
        }
        let mark = mark_of(json_prim);
        let cutout_of = prim
            .material()
            .index()
            .and_then(|m| doc.array("materials").get(m))
            .and_then(mark_of)
            .and_then(|m| m.get("cutoutOf"))
            .cloned();
        let mut entry = json!({
            "mode": format!("{:?}", prim.mode()),
            "triangles": t,
            "vertices": vertices,
            "material": prim.material().index(),
            "hull": is_hull,
            // a hull: the body primitive it outlines (in this mesh, or in the mesh of the
            // node's parent for a hull mesh); a body: why it got no hull, if it got none
            "body": if is_hull { mark.and_then(|m| m.get("body")).cloned() } else { None },
            "no_hull": if is_hull { None } else { skipped(mesh.index(), prim.index()) },
            "width": mark.and_then(|m| m.get("width")).cloned(),
            "width_range": mark.and_then(|m| m.get("widthRange")).cloned(),
            "cutout_of": cutout_of,
            "targets": prim.morph_targets().len(),
            "skinned": prim.get(&gltf::Semantic::Joints(0)).is_some(),
        });
        // Only where there is one, so that other files' summaries stay as they were.
        if let Some(share) = mark.and_then(|m| m.get("screenWidth")) {
            entry["screen_width"] = share.clone();
        }
        let offsets = crate::hull::emit::OFFSET_ATTRIBUTE;
        if is_hull && prim.attributes().any(|(s, _)| s.to_string() == offsets) {
            entry["offset_attribute"] = json!(true);
        }
        prims.push(entry);
    }
    json!({
        "index": mesh.index(),
        "name": mesh.name(),
        "hull_mesh": role_of(json_mesh) == Some(Role::Hull),
        "primitives": prims,
    })
}

/// For a VRM avatar: its version and the materials that draw their own MToon outline.
fn vrm_summary(doc: &Document) -> Value {
    let version = match doc.json.get("extensions") {
        Some(e) if e.get("VRMC_vrm").is_some() => "1.0",
        Some(e) if e.get("VRM").is_some() => "0.x",
        _ => return Value::Null,
    };
    let own: Vec<Value> = (0..doc.array("materials").len())
        .filter(|&m| crate::asset::vrm::own_outline(doc, m).is_some())
        .map(|m| json!(m))
        .collect();
    json!({"version": version, "mtoon_outline_materials": own})
}

/// The same summary as readable text.
pub fn to_text(summary: &Value) -> String {
    let mut out = String::new();
    write_header(&mut out, summary);
    for mesh in summary["meshes"].as_array().into_iter().flatten() {
        let name = mesh["name"]
            .as_str()
            .map(|n| format!(" {n:?}"))
            .unwrap_or_default();
        let _ = writeln!(
            out,
            "  mesh {}{name}{}",
            mesh["index"],
            if mesh["hull_mesh"] == true {
                " (hull mesh)"
            } else {
                ""
            }
        );
        for (i, p) in mesh["primitives"]
            .as_array()
            .into_iter()
            .flatten()
            .enumerate()
        {
            let extra = primitive_extra(p);
            let material = match p["material"].as_u64() {
                Some(m) => format!("material {m}"),
                None => "default material".into(),
            };
            let _ = writeln!(
                out,
                "    primitive {i}: {} {} triangles, {} vertices, {material}{extra}",
                p["mode"].as_str().unwrap_or(""),
                p["triangles"],
                p["vertices"]
            );
        }
    }
    out
}

/// The text summary's first lines: the file, its totals, its hulls and (for VRM) its own
/// outlines.
fn write_header(out: &mut String, summary: &Value) {
    let t = &summary["totals"];
    let _ = writeln!(out, "{}", summary["file"].as_str().unwrap_or(""));
    let _ = writeln!(
        out,
        "  {} meshes, {} primitives, {} triangles; {} materials ({} outline); {} nodes, {} skins, {} animations",
        t["meshes"],
        t["primitives"],
        t["triangles"],
        t["materials"],
        t["outline_materials"],
        summary["nodes"],
        summary["skins"],
        summary["animations"]
    );
    match summary["width"].as_f64() {
        Some(w) => {
            let _ = writeln!(
                out,
                "  hulls: {} ({} triangles, {:.2}x the body's), width {w:.6} (celhull {})",
                t["hulls"],
                t["hull_triangles"],
                t["hull_over_body"].as_f64().unwrap_or(0.0),
                summary["baked_by"].as_str().unwrap_or("?")
            );
        }
        None => {
            let _ = writeln!(out, "  hulls: {}", t["hulls"]);
        }
    }
    if let Some(version) = summary["vrm"]["version"].as_str() {
        let own = &summary["vrm"]["mtoon_outline_materials"];
        let _ = writeln!(
            out,
            "  VRM {version} avatar; materials with their own MToon outline (no hull unless --vrm-outline bake or follow): {}",
            if own.as_array().is_some_and(|a| !a.is_empty()) {
                own.to_string()
            } else {
                "none".into()
            }
        );
    }
}

/// What a primitive's text line says after its material: hull, width, cutout, why it got no
/// hull, targets, skin.
fn primitive_extra(p: &Value) -> String {
    let mut extra = String::new();
    if p["hull"] == true {
        extra.push_str(" HULL");
        if let Some(w) = p["width"].as_f64() {
            let _ = write!(extra, " width {w:.6}");
        }
        if let (Some(lo), Some(hi)) = (p["width_range"][0].as_f64(), p["width_range"][1].as_f64()) {
            let _ = write!(
                extra,
                " (from {lo:.6} to {hi:.6}: small parts or width factors)"
            );
        }
        if let Some(f) = p["screen_width"].as_f64() {
            let _ = write!(
                extra,
                " ({f} of the screen height, MToon screenCoordinates)"
            );
        }
        if p["offset_attribute"] == true {
            extra.push_str(" _OUTLINE_OFFSET");
        }
        if let Some(m) = p["cutout_of"].as_u64() {
            let _ = write!(extra, "; follows the alpha cutout of material {m}");
        }
    }
    if let Some(why) = p["no_hull"].as_str() {
        let _ = write!(extra, " (no hull: {why})");
    }
    if p["targets"].as_u64().unwrap_or(0) > 0 {
        let _ = write!(extra, " {} targets", p["targets"]);
    }
    if p["skinned"] == true {
        extra.push_str(" skinned");
    }
    extra
}
