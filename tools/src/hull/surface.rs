//! Pass 1 (after load), surface: decode what the hull needs from the body primitives of each
//! mesh (positions, triangles, skin weights, morph deltas, width factors), concatenated per mesh.

use crate::asset::accessor;
use crate::asset::document::{Document, SkipReason, Skipped};
use crate::error::Result;
use crate::hull::cutout::{Cutout, Cutouts, Verdict};
use crate::settings::options::{BakeOptions, MeshOptions, PartOptions, VrmOutline};
use glam::Vec3;
use gltf::mesh::Mode;
use std::ops::Range;
use std::sync::Arc;

/// The accessor types of one JOINTS_n / WEIGHTS_n set, which the hull's copy keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SkinTypes {
    /// Component type of JOINTS_n.
    pub joints: u64,
    /// Component type of WEIGHTS_n.
    pub weights: u64,
    /// Whether WEIGHTS_n is normalized.
    pub normalized: bool,
}

/// One body primitive inside a [`Surface`].
#[derive(Debug, Clone)]
pub struct Part {
    /// Index of the primitive in its mesh.
    pub primitive: usize,
    /// Its material.
    pub material: Option<usize>,
    /// Its vertices in the surface's arrays.
    pub vertices: Range<usize>,
    /// Its triangles in the surface's arrays.
    pub triangles: Range<usize>,
    /// Whether its material is double-sided.
    pub double_sided: bool,
    /// Accessor types of its JOINTS_n / WEIGHTS_n sets.
    pub skin_types: Vec<SkinTypes>,
    /// The settings that apply to it.
    pub options: PartOptions,
    /// The alpha cutout its hull follows (a MASK material that cuts something), if any.
    pub cutout: Option<Arc<Cutout>>,
}

/// The hull-relevant geometry of one mesh: all selected primitives, concatenated.
#[derive(Debug, Clone)]
pub struct Surface {
    /// Mesh index.
    pub mesh: usize,
    /// The settings that apply to the whole mesh.
    pub options: MeshOptions,
    /// Selected primitives.
    pub parts: Vec<Part>,
    /// Body vertex positions (all parts).
    pub positions: Vec<Vec3>,
    /// Triangles in surface vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// Per-vertex width factor from the chosen colour channel.
    pub width_factor: Option<Vec<f32>>,
    /// JOINTS_n per set, per vertex (empty when the mesh is not skinned).
    pub joints: Vec<Vec<[u16; 4]>>,
    /// WEIGHTS_n per set, per vertex.
    pub weights: Vec<Vec<[f32; 4]>>,
    /// POSITION deltas per morph target, per vertex (zero where a target moves nothing).
    pub targets: Vec<Vec<Vec3>>,
    /// TEXCOORD_n per set, per vertex, for the sets that cutout parts' hulls carry (zero in
    /// other parts; empty when no part has a cutout).
    pub uvs: Vec<Vec<[f32; 2]>>,
}

fn name_or_index(name: Option<&str>, kind: &str, index: usize) -> String {
    match name {
        Some(n) if !n.is_empty() => format!("{kind} {n:?}"),
        _ => format!("{kind} {index}"),
    }
}

/// Decode the selected primitives of `mesh`. Returns `None` when the mesh is excluded or has no
/// triangle primitive to outline (with the reason in `notes`). Every body primitive left
/// without a hull is added to `skipped`.
pub fn collect(
    doc: &Document,
    mesh: &gltf::Mesh,
    options: &BakeOptions,
    cutouts: &Cutouts,
    notes: &mut Vec<String>,
    skipped: &mut Vec<Skipped>,
) -> Result<Option<Surface>> {
    let mesh_label = name_or_index(mesh.name(), "mesh", mesh.index());
    let mesh_options = options.for_mesh(mesh.name());
    let json_mesh = &doc.array("meshes")[mesh.index()];
    let mut skip = |primitive: usize, why: SkipReason| {
        skipped.push(Skipped {
            mesh: mesh.index(),
            primitive,
            why,
        })
    };
    if let Some(why) = &mesh_options.excluded {
        notes.push(format!("{mesh_label}: {why}"));
        for prim in mesh.primitives() {
            if crate::asset::document::mark_of(&json_mesh["primitives"][prim.index()]).is_none() {
                skip(prim.index(), SkipReason::Excluded);
            }
        }
        return Ok(None);
    }
    let mut surface = Surface {
        mesh: mesh.index(),
        options: mesh_options,
        parts: Vec::new(),
        positions: Vec::new(),
        triangles: Vec::new(),
        width_factor: None,
        joints: Vec::new(),
        weights: Vec::new(),
        targets: Vec::new(),
        uvs: Vec::new(),
    };
    let target_count = mesh
        .primitives()
        .map(|p| p.morph_targets().len())
        .max()
        .unwrap_or(0);
    surface.targets = vec![Vec::new(); target_count];
    for prim in mesh.primitives() {
        let label = format!("{mesh_label} primitive {}", prim.index());
        let json_prim = &json_mesh["primitives"][prim.index()];
        if crate::asset::document::mark_of(json_prim).is_some() {
            continue; // a hull of an earlier bake (strip removes these first)
        }
        if is_draco(json_prim) {
            return Err(doc.error(format!(
                "{label} is Draco-compressed (KHR_draco_mesh_compression), which celhull cannot decode; \
                 decompress it first, e.g. `npx @gltf-transform/cli copy in.glb plain.glb` \
                 (glTF-Transform decodes Draco on read and writes it uncompressed unless asked to encode)"
            )));
        }
        match prim.mode() {
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => {}
            other => {
                notes.push(format!("{label}: mode {other:?} has no surface, no hull"));
                skip(prim.index(), SkipReason::Mode);
                continue;
            }
        }
        let material = prim.material();
        let part_options = options.for_part(mesh.name(), material.name());
        if let Some(why) = &part_options.excluded {
            notes.push(format!(
                "{label}: material {} {why}",
                name_or_index(material.name(), "", material.index().unwrap_or(0)).trim()
            ));
            skip(prim.index(), SkipReason::Excluded);
            continue;
        }
        let material_label = name_or_index(material.name(), "", material.index().unwrap_or(0));
        let material_label = material_label.trim();
        if material.alpha_mode() == gltf::material::AlphaMode::Blend
            && !part_options.include_transparent
        {
            notes.push(format!(
                "{label}: material {material_label} is transparent (BLEND), no hull (--include-transparent to add one)"
            ));
            skip(prim.index(), SkipReason::Transparent);
            continue;
        }
        if part_options.vrm_outline == VrmOutline::Skip
            && let Some(why) = material
                .index()
                .and_then(|m| crate::asset::vrm::own_outline(doc, m))
        {
            notes.push(format!(
                "{label}: material {} has its own MToon outline ({why}), which VRM viewers draw: no hull (--vrm-outline bake to add one)",
                name_or_index(material.name(), "", material.index().unwrap_or(0)).trim()
            ));
            skip(prim.index(), SkipReason::VrmOutline);
            continue;
        }
        if let Some(glass) = crate::hull::cutout::glass_of(doc, material.index())
            && !part_options.include_transparent
        {
            notes.push(format!(
                "{label}: material {material_label} is see-through glass ({glass}), no hull (--include-transparent to add one)"
            ));
            skip(prim.index(), SkipReason::Glass);
            continue;
        }
        let cutout = match (part_options.alpha_cutout, cutouts.of(material.index())) {
            (crate::settings::options::AlphaCutout::Ignore, _) | (_, Verdict::Opaque(None)) => None,
            (_, Verdict::Opaque(Some(why))) => {
                notes.push(format!("{label}: {why}"));
                None
            }
            (_, Verdict::Invisible(why)) => {
                notes.push(format!("{label}: {why}"));
                skip(prim.index(), SkipReason::Invisible);
                continue;
            }
            (_, Verdict::Cut(c)) => Some(c.clone()),
        };
        let Some(position) = prim.get(&gltf::Semantic::Positions) else {
            notes.push(format!("{label}: no POSITION, no hull"));
            skip(prim.index(), SkipReason::Empty);
            continue;
        };
        let positions = accessor::read_vec3(doc, &position, &format!("{label} POSITION"))?;
        let count = positions.len();
        let indices = match prim.indices() {
            Some(acc) => {
                let indices = accessor::read_indices(doc, &acc, &format!("{label} indices"))?;
                if let Some(bad) = indices.iter().find(|&&i| i as usize >= count) {
                    return Err(doc.error(format!(
                        "{label}: index {bad} is beyond its {count} vertices (accessors[{}])",
                        acc.index()
                    )));
                }
                indices
            }
            None => (0..count as u32).collect(),
        };
        let base = surface.positions.len() as u32;
        let first_triangle = surface.triangles.len();
        let before = surface.triangles.len();
        push_triangles(&mut surface.triangles, &indices, prim.mode(), base);
        if prim.mode() == Mode::Triangles && indices.len() % 3 != 0 {
            notes.push(format!(
                "{label}: {} trailing indices ignored (count not a multiple of 3)",
                indices.len() % 3
            ));
        }
        if surface.triangles.len() == before {
            notes.push(format!("{label}: no triangles"));
            skip(prim.index(), SkipReason::Empty);
            continue;
        }
        // Width factors, skins and morph deltas, aligned with the positions.
        if let Some(channel) = surface.options.width_channel {
            let factors = match prim.get(&gltf::Semantic::Colors(0)) {
                Some(acc) => accessor::read_vec4(doc, &acc, &format!("{label} COLOR_0"))?
                    .into_iter()
                    .map(|c| c[channel.index()].clamp(0.0, 1.0))
                    .collect(),
                None => {
                    notes.push(format!("{label}: no COLOR_0, full width everywhere"));
                    vec![1.0; count]
                }
            };
            surface
                .width_factor
                .get_or_insert_with(|| vec![1.0; base as usize])
                .extend(factors);
        }
        let mut skin_types = Vec::new();
        for set in 0.. {
            let (Some(j), Some(w)) = (
                prim.get(&gltf::Semantic::Joints(set)),
                prim.get(&gltf::Semantic::Weights(set)),
            ) else {
                break;
            };
            let joints = accessor::read_joints(doc, &j, &format!("{label} JOINTS_{set}"))?;
            let weights = accessor::read_vec4(doc, &w, &format!("{label} WEIGHTS_{set}"))?;
            if joints.len() != count || weights.len() != count {
                return Err(doc.error(format!(
                    "{label}: JOINTS_{set}/WEIGHTS_{set} count differs from POSITION"
                )));
            }
            let set = set as usize;
            if surface.joints.len() <= set {
                surface.joints.push(vec![[0; 4]; base as usize]);
                surface.weights.push(vec![[0.0; 4]; base as usize]);
            }
            surface.joints[set].extend(joints);
            surface.weights[set].extend(weights);
            skin_types.push(SkinTypes {
                joints: j.data_type().as_gl_enum() as u64,
                weights: w.data_type().as_gl_enum() as u64,
                normalized: w.normalized(),
            });
        }
        for (t, target) in prim.morph_targets().enumerate() {
            let deltas = match target.positions() {
                Some(acc) => {
                    let d =
                        accessor::read_vec3(doc, &acc, &format!("{label} target {t} POSITION"))?;
                    if d.len() != count {
                        return Err(doc.error(format!(
                            "{label}: morph target {t} count differs from POSITION"
                        )));
                    }
                    d
                }
                None => vec![Vec3::ZERO; count],
            };
            let slot = &mut surface.targets[t];
            slot.resize(base as usize, Vec3::ZERO);
            slot.extend(deltas);
        }
        let mut cutout = cutout;
        if let Some(c) = &cutout {
            let mut sets = Vec::with_capacity(c.sets);
            for set in 0..c.sets as u32 {
                match prim.get(&gltf::Semantic::TexCoords(set)) {
                    Some(acc) => {
                        let uv =
                            accessor::read_vec2(doc, &acc, &format!("{label} TEXCOORD_{set}"))?;
                        if uv.len() != count {
                            return Err(doc.error(format!(
                                "{label}: TEXCOORD_{set} count differs from POSITION"
                            )));
                        }
                        sets.push(uv);
                    }
                    None => break,
                }
            }
            if sets.len() < c.sets {
                notes.push(format!(
                    "{label}: its MASK texture reads TEXCOORD_{}, which the primitive lacks: an opaque hull",
                    c.sets - 1
                ));
                cutout = None;
            } else {
                while surface.uvs.len() < sets.len() {
                    surface.uvs.push(vec![[0.0; 2]; base as usize]);
                }
                for (list, uv) in surface.uvs.iter_mut().zip(sets) {
                    list.resize(base as usize, [0.0; 2]);
                    list.extend(uv);
                }
            }
        }
        surface.positions.extend(positions);
        let end = surface.positions.len();
        for list in surface.uvs.iter_mut() {
            list.resize(end, [0.0; 2]);
        }
        for list in surface.joints.iter_mut() {
            list.resize(end, [0; 4]);
        }
        for list in surface.weights.iter_mut() {
            list.resize(end, [0.0; 4]);
        }
        for list in surface.targets.iter_mut() {
            list.resize(end, Vec3::ZERO);
        }
        if let Some(f) = surface.width_factor.as_mut() {
            f.resize(end, 1.0);
        }
        surface.parts.push(Part {
            primitive: prim.index(),
            material: material.index(),
            double_sided: material.double_sided(),
            vertices: base as usize..end,
            triangles: first_triangle..surface.triangles.len(),
            skin_types,
            options: part_options,
            cutout,
        });
    }
    if surface.parts.is_empty() {
        return Ok(None);
    }
    Ok(Some(surface))
}

/// Append the triangles of an index list in `mode`, offset by `base`, as a triangle list.
fn push_triangles(out: &mut Vec<[u32; 3]>, idx: &[u32], mode: Mode, base: u32) {
    match mode {
        Mode::Triangles => out.extend(
            idx.chunks_exact(3)
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        ),
        // glTF: triangle i of a strip is (i, i+1, i+2) for even i and (i, i+2, i+1) for odd i.
        Mode::TriangleStrip => out.extend((0..idx.len().saturating_sub(2)).map(|i| {
            if i % 2 == 0 {
                [idx[i] + base, idx[i + 1] + base, idx[i + 2] + base]
            } else {
                [idx[i] + base, idx[i + 2] + base, idx[i + 1] + base]
            }
        })),
        // glTF: triangle i of a fan is (i+1, i+2, 0).
        Mode::TriangleFan => out.extend(
            (0..idx.len().saturating_sub(2))
                .map(|i| [idx[i + 1] + base, idx[i + 2] + base, idx[0] + base]),
        ),
        _ => {}
    }
}

/// Whether a primitive's geometry is Draco-compressed.
pub fn is_draco(json_prim: &serde_json::Value) -> bool {
    json_prim
        .pointer("/extensions/KHR_draco_mesh_compression")
        .is_some()
}
