//! Pass 1 (after load), surface: decode what the hull needs from the body primitives of each
//! mesh (positions, triangles, skin weights, morph deltas, width factors), concatenated per mesh.

use crate::asset::accessor;
use crate::asset::document::{Document, SkipReason, Skipped};
use crate::error::Result;
use crate::hull::cutout::{Cutout, Cutouts, Verdict};
use crate::hull::mtoon;
use crate::settings::options::{BakeOptions, MeshOptions, OutlineColor, PartOptions, VrmOutline};
use glam::Vec3;
use gltf::mesh::Mode;
use rayon::prelude::*;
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
    /// The line's width as a share of the screen height, when it follows an MToon outline in
    /// screenCoordinates (`--vrm-outline follow`).
    pub screen_width: Option<f32>,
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

/// What the materials of a file do to their hulls: the alpha cutouts they follow and, under
/// `--vrm-outline follow`, their MToon outlines.
pub struct MaterialLines<'a> {
    /// The alpha cutouts.
    pub cutouts: &'a Cutouts,
    /// The MToon outlines.
    pub mtoon: &'a mtoon::Outlines,
}

/// Decode the selected primitives of `mesh`. Returns `None` when the mesh is excluded or has no
/// triangle primitive to outline (with the reason in `notes`). Every body primitive left
/// without a hull is added to `skipped`.
pub fn collect(
    doc: &Document,
    mesh: &gltf::Mesh,
    options: &BakeOptions,
    materials: &MaterialLines,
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
        let Some(selected) = select(
            doc, mesh, &prim, json_prim, options, materials, &label, notes, &mut skip,
        )?
        else {
            continue;
        };
        decode_primitive(doc, &prim, &label, selected, &mut surface, notes, &mut skip)?;
    }
    if surface.parts.is_empty() {
        return Ok(None);
    }
    Ok(Some(surface))
}

/// What [`select`] keeps of a primitive it outlines: its settings, its cutout and its POSITION.
struct Selected<'a> {
    /// The settings that apply to the primitive.
    options: PartOptions,
    /// The alpha cutout its hull follows, if any.
    cutout: Option<Arc<Cutout>>,
    /// Its POSITION accessor.
    position: gltf::Accessor<'a>,
    /// The MToon width texture it follows, and its line's share of the screen height.
    mtoon: Followed,
}

/// Decide whether `prim` is outlined: an earlier hull, a mode without a surface, an excluded,
/// transparent or glass material, an own MToon outline, an invisible cutout or no POSITION
/// leave it without a hull (the reason in `notes` and `skip`); a Draco primitive is an error.
#[allow(clippy::too_many_arguments)]
fn select<'a>(
    doc: &Document,
    mesh: &gltf::Mesh,
    prim: &gltf::Primitive<'a>,
    json_prim: &serde_json::Value,
    options: &BakeOptions,
    materials: &MaterialLines,
    label: &str,
    notes: &mut Vec<String>,
    skip: &mut impl FnMut(usize, SkipReason),
) -> Result<Option<Selected<'a>>> {
    let cutouts = materials.cutouts;
    if crate::asset::document::mark_of(json_prim).is_some() {
        return Ok(None); // a hull of an earlier bake (strip removes these first)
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
            return Ok(None);
        }
    }
    let material = prim.material();
    let mut part_options = options.for_part(mesh.name(), material.name());
    if let Some((note, why)) = material_skip(doc, &material, &part_options, label) {
        notes.push(note);
        skip(prim.index(), why);
        return Ok(None);
    }
    let mtoon = match follow_mtoon(&material, &mut part_options, materials.mtoon, label, notes) {
        Ok(m) => m,
        Err(why) => {
            skip(prim.index(), why);
            return Ok(None);
        }
    };
    let cutout = match (part_options.alpha_cutout, cutouts.of(material.index())) {
        (crate::settings::options::AlphaCutout::Ignore, _) | (_, Verdict::Opaque(None)) => None,
        (_, Verdict::Opaque(Some(why))) => {
            notes.push(format!("{label}: {why}"));
            None
        }
        (_, Verdict::Invisible(why)) => {
            notes.push(format!("{label}: {why}"));
            skip(prim.index(), SkipReason::Invisible);
            return Ok(None);
        }
        (_, Verdict::Cut(c)) => Some(c.clone()),
    };
    let Some(position) = prim.get(&gltf::Semantic::Positions) else {
        notes.push(format!("{label}: no POSITION, no hull"));
        skip(prim.index(), SkipReason::Empty);
        return Ok(None);
    };
    Ok(Some(Selected {
        options: part_options,
        cutout,
        position,
        mtoon,
    }))
}

/// The MToon width texture a primitive follows, and its line's share of the screen height.
type Followed = Option<(Option<mtoon::WidthTexture>, Option<f32>)>;

/// Under `--vrm-outline follow`, what `material`'s MToon outline makes of its primitive's hull
/// (`label`): its width and colour set in `options`, and its width texture and share of the
/// screen; `Err` when its MToon outline is off (no hull, as authored). `Ok(None)` when it does
/// not follow (not asked, or not an MToon material).
fn follow_mtoon(
    material: &gltf::Material,
    options: &mut PartOptions,
    outlines: &mtoon::Outlines,
    label: &str,
    notes: &mut Vec<String>,
) -> std::result::Result<Followed, SkipReason> {
    if options.vrm_outline != VrmOutline::Follow {
        return Ok(None);
    }
    let name = name_or_index(material.name(), "", material.index().unwrap_or(0));
    match outlines.of(material.index()) {
        mtoon::Verdict::NotMtoon => Ok(None),
        mtoon::Verdict::Off(why) => {
            notes.push(format!(
                "{label}: material {} draws no MToon outline ({why}): no hull, as authored (--vrm-outline bake to add one)",
                name.trim()
            ));
            Err(SkipReason::VrmOutline)
        }
        mtoon::Verdict::On(o) => {
            notes.push(format!(
                "{label}: material {} follows {}",
                name.trim(),
                o.note
            ));
            options.width = o.width;
            options.color = OutlineColor::Fixed(o.color);
            Ok(Some((o.texture.clone(), o.screen)))
        }
    }
}

/// Why `material` leaves its primitive (`label`) without a hull under `options`, if it does,
/// with the note that says so: excluded, transparent (BLEND), its own MToon outline, or glass.
fn material_skip(
    doc: &Document,
    material: &gltf::Material,
    options: &PartOptions,
    label: &str,
) -> Option<(String, SkipReason)> {
    if let Some(why) = &options.excluded {
        return Some((
            format!(
                "{label}: material {} {why}",
                name_or_index(material.name(), "", material.index().unwrap_or(0)).trim()
            ),
            SkipReason::Excluded,
        ));
    }
    let material_label = name_or_index(material.name(), "", material.index().unwrap_or(0));
    let material_label = material_label.trim();
    if material.alpha_mode() == gltf::material::AlphaMode::Blend && !options.include_transparent {
        return Some((
            format!(
                "{label}: material {material_label} is transparent (BLEND), no hull (--include-transparent to add one)"
            ),
            SkipReason::Transparent,
        ));
    }
    if options.vrm_outline == VrmOutline::Skip
        && let Some(why) = material
            .index()
            .and_then(|m| crate::asset::vrm::own_outline(doc, m))
    {
        return Some((
            format!(
                "{label}: material {} has its own MToon outline ({why}), which VRM viewers draw: no hull (--vrm-outline bake or follow to add one)",
                name_or_index(material.name(), "", material.index().unwrap_or(0)).trim()
            ),
            SkipReason::VrmOutline,
        ));
    }
    if let Some(glass) = crate::hull::cutout::glass_of(doc, material.index())
        && !options.include_transparent
    {
        return Some((
            format!(
                "{label}: material {material_label} is see-through glass ({glass}), no hull (--include-transparent to add one)"
            ),
            SkipReason::Glass,
        ));
    }
    None
}

/// Decode one selected primitive (positions, triangles, width factors, skins, morph deltas,
/// UVs) onto the end of `surface` as a new part; one without triangles is skipped instead.
// Long because each attribute is read straight into the surface's arrays in the order the
// part's ranges are recorded; each read is a few lines and says what it reads.
fn decode_primitive(
    doc: &Document,
    prim: &gltf::Primitive,
    label: &str,
    selected: Selected,
    surface: &mut Surface,
    notes: &mut Vec<String>,
    skip: &mut impl FnMut(usize, SkipReason),
) -> Result<()> {
    let positions = accessor::read_vec3(doc, &selected.position, &format!("{label} POSITION"))?;
    let count = positions.len();
    let base = surface.positions.len() as u32;
    let first_triangle = surface.triangles.len();
    let before = surface.triangles.len();
    let trailing = match triangle_list(doc, prim, label, count)? {
        Some((triangles, trailing)) => {
            append_triangles(&mut surface.triangles, triangles, base);
            trailing
        }
        None => {
            let indices = read_indices(doc, prim, label, count)?;
            push_triangles(&mut surface.triangles, &indices, prim.mode(), base);
            match prim.mode() {
                Mode::Triangles => indices.len() % 3,
                _ => 0,
            }
        }
    };
    if trailing != 0 {
        notes.push(format!(
            "{label}: {trailing} trailing indices ignored (count not a multiple of 3)"
        ));
    }
    if surface.triangles.len() == before {
        notes.push(format!("{label}: no triangles"));
        skip(prim.index(), SkipReason::Empty);
        return Ok(());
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
    if let Some((Some(texture), _)) = &selected.mtoon {
        append_texture_factors(doc, prim, label, count, base, texture, surface, notes)?;
    }
    let skin_types = append_skins(doc, prim, label, count, surface)?;
    append_targets(doc, prim, label, count, surface)?;
    let cutout = match selected.cutout {
        Some(c) => append_uvs(doc, prim, label, count, c, surface, notes)?,
        None => None,
    };
    if surface.positions.is_empty() {
        surface.positions = positions; // the first part: no copy
    } else {
        surface.positions.extend(positions);
    }
    pad_to_positions(surface);
    let material = prim.material();
    surface.parts.push(Part {
        primitive: prim.index(),
        material: material.index(),
        double_sided: material.double_sided(),
        vertices: base as usize..surface.positions.len(),
        triangles: first_triangle..surface.triangles.len(),
        skin_types,
        options: selected.options,
        cutout,
        screen_width: selected.mtoon.and_then(|m| m.1),
    });
    Ok(())
}

/// Multiply the width factors of the primitive's `count` vertices (from `base` on) by MToon's
/// width texture, sampled at each vertex's texture coordinates (as MToon's vertex shader
/// does); a primitive without that TEXCOORD_n keeps its factors, with a note.
#[allow(clippy::too_many_arguments)]
fn append_texture_factors(
    doc: &Document,
    prim: &gltf::Primitive,
    label: &str,
    count: usize,
    base: u32,
    texture: &mtoon::WidthTexture,
    surface: &mut Surface,
    notes: &mut Vec<String>,
) -> Result<()> {
    let set = texture.tex_coord;
    let Some(acc) = prim.get(&gltf::Semantic::TexCoords(set)) else {
        notes.push(format!(
            "{label}: its MToon width texture reads TEXCOORD_{set}, which the primitive lacks: the width without it"
        ));
        return Ok(());
    };
    let uv = accessor::read_vec2(doc, &acc, &format!("{label} TEXCOORD_{set}"))?;
    if uv.len() != count {
        return Err(doc.error(format!(
            "{label}: TEXCOORD_{set} count differs from POSITION"
        )));
    }
    let factors = surface
        .width_factor
        .get_or_insert_with(|| vec![1.0; base as usize]);
    // The width channel (if any) has already given this primitive's vertices their factors.
    factors.resize(base as usize + count, 1.0);
    for (f, uv) in factors[base as usize..].iter_mut().zip(uv) {
        *f *= texture.at(uv);
    }
    Ok(())
}

/// The primitive's indices, checked against its `count` vertices (0..count when it has none).
fn read_indices(
    doc: &Document,
    prim: &gltf::Primitive,
    label: &str,
    count: usize,
) -> Result<Vec<u32>> {
    Ok(match prim.indices() {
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
    })
}

/// An indexed triangle list read straight into triangles (see
/// [`accessor::read_triangles`]), checked against its `count` vertices, with how many indices
/// were left after its whole triangles; `None` for other modes and storage.
fn triangle_list(
    doc: &Document,
    prim: &gltf::Primitive,
    label: &str,
    count: usize,
) -> Result<Option<(Vec<[u32; 3]>, usize)>> {
    let Some(acc) = prim.indices().filter(|_| prim.mode() == Mode::Triangles) else {
        return Ok(None);
    };
    let what = format!("{label} indices");
    let Some((triangles, trailing)) = accessor::read_triangles(doc, &acc, &what)? else {
        return Ok(None);
    };
    // The first index out of range, in order, as `read_indices` reports it: the largest
    // index first (in parallel, in pieces that vectorize), the first bad one only if any.
    let indices = triangles.as_flattened();
    let largest = (indices.par_chunks(1 << 16))
        .map(|piece| piece.iter().copied().max().unwrap_or(0))
        .max()
        .unwrap_or(0);
    let bad = (largest as usize >= count)
        .then(|| indices.iter().find(|&&i| i as usize >= count))
        .flatten()
        .or_else(|| trailing.iter().find(|&&i| i as usize >= count));
    if let Some(bad) = bad {
        return Err(doc.error(format!(
            "{label}: index {bad} is beyond its {count} vertices (accessors[{}])",
            acc.index()
        )));
    }
    Ok(Some((triangles, trailing.len())))
}

/// Append a part's `triangles` to the surface's, their indices offset by `base` (the first
/// part's are taken as they are).
fn append_triangles(out: &mut Vec<[u32; 3]>, triangles: Vec<[u32; 3]>, base: u32) {
    if out.is_empty() && base == 0 {
        *out = triangles;
    } else {
        out.extend(triangles.into_iter().map(|t| t.map(|i| i + base)));
    }
}

/// Append the primitive's JOINTS_n / WEIGHTS_n sets to the surface's and return their types.
fn append_skins(
    doc: &Document,
    prim: &gltf::Primitive,
    label: &str,
    count: usize,
    surface: &mut Surface,
) -> Result<Vec<SkinTypes>> {
    let base = surface.positions.len();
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
            surface.joints.push(vec![[0; 4]; base]);
            surface.weights.push(vec![[0.0; 4]; base]);
        }
        surface.joints[set].extend(joints);
        surface.weights[set].extend(weights);
        skin_types.push(SkinTypes {
            joints: j.data_type().as_gl_enum() as u64,
            weights: w.data_type().as_gl_enum() as u64,
            normalized: w.normalized(),
        });
    }
    Ok(skin_types)
}

/// Append the primitive's morph target POSITION deltas (zero for a target without them).
fn append_targets(
    doc: &Document,
    prim: &gltf::Primitive,
    label: &str,
    count: usize,
    surface: &mut Surface,
) -> Result<()> {
    let base = surface.positions.len();
    for (t, target) in prim.morph_targets().enumerate() {
        let deltas = match target.positions() {
            Some(acc) => {
                let d = accessor::read_vec3(doc, &acc, &format!("{label} target {t} POSITION"))?;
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
        slot.resize(base, Vec3::ZERO);
        slot.extend(deltas);
    }
    Ok(())
}

/// Append the TEXCOORD_n sets that `cutout` reads and return it, or note that the primitive
/// lacks one and return `None` (an opaque hull).
fn append_uvs(
    doc: &Document,
    prim: &gltf::Primitive,
    label: &str,
    count: usize,
    cutout: Arc<Cutout>,
    surface: &mut Surface,
    notes: &mut Vec<String>,
) -> Result<Option<Arc<Cutout>>> {
    let base = surface.positions.len();
    let mut sets = Vec::with_capacity(cutout.sets);
    for set in 0..cutout.sets as u32 {
        match prim.get(&gltf::Semantic::TexCoords(set)) {
            Some(acc) => {
                let uv = accessor::read_vec2(doc, &acc, &format!("{label} TEXCOORD_{set}"))?;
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
    if sets.len() < cutout.sets {
        notes.push(format!(
            "{label}: its MASK texture reads TEXCOORD_{}, which the primitive lacks: an opaque hull",
            cutout.sets - 1
        ));
        return Ok(None);
    }
    while surface.uvs.len() < sets.len() {
        surface.uvs.push(vec![[0.0; 2]; base]);
    }
    for (list, uv) in surface.uvs.iter_mut().zip(sets) {
        list.resize(base, [0.0; 2]);
        list.extend(uv);
    }
    Ok(Some(cutout))
}

/// Pad every per-vertex list of the surface to its positions' length with its neutral value.
fn pad_to_positions(surface: &mut Surface) {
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
