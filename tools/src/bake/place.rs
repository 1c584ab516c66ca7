//! Where each mesh is in the world: the node (or skin) that places it, for world-space widths,
//! and the default scene's bounds, for widths given as a fraction of its diagonal.

use crate::asset::document::{Document, mark_of};
use crate::asset::scene::{Bounds, Scene};
use crate::error::Result;
use crate::hull::offset::{self, Placement};
use crate::hull::surface::{self, Surface};
use glam::{Mat4, Vec3};
use std::collections::BTreeMap;

/// How the first node that shows `mesh` places it in the world; warns about other instances
/// whose scale differs (the width is right for the first only).
pub(super) fn placement(
    doc: &Document,
    typed: &gltf::Document,
    scene: &Scene,
    mesh: usize,
    warnings: &mut Vec<String>,
) -> Result<Placement> {
    let nodes = &scene.instances[mesh];
    let Some(&first) = nodes.first() else {
        return Ok(Placement::Rigid(Mat4::IDENTITY));
    };
    let node_label = |i: usize| node_label(typed, i);
    let place = |i: usize| place_by(doc, typed, scene, i);
    let chosen = place(first)?;
    let mesh_label = match typed
        .meshes()
        .nth(mesh)
        .and_then(|m| m.name().map(str::to_string))
    {
        Some(name) => format!("mesh {name:?}"),
        None => format!("mesh {mesh}"),
    };
    let mut others = Vec::new();
    for &other in &nodes[1..] {
        let differs = match (&chosen, place(other)?) {
            (Placement::Rigid(a), Placement::Rigid(b)) => {
                (offset::scale_ratio(a, &b) - 1.0).abs() > 1e-3
            }
            (Placement::Skinned(a), Placement::Skinned(b)) => a != &b,
            _ => true,
        };
        if differs {
            others.push(node_label(other));
        }
    }
    if !others.is_empty() {
        // One line per mesh, however many instances it has.
        let shown = others.len().min(3);
        let more = match others.len() - shown {
            0 => String::new(),
            n => format!(" and {n} more"),
        };
        warnings.push(format!(
            "{mesh_label} is also shown by {}{more} at another scale or pose; its outline width is right for {} only",
            others[..shown].join(", "),
            node_label(first)
        ));
    }
    Ok(chosen)
}

/// `nodes[i]`, with its name if it has one.
fn node_label(typed: &gltf::Document, i: usize) -> String {
    match typed
        .nodes()
        .nth(i)
        .and_then(|n| n.name().map(str::to_string))
    {
        Some(name) => format!("nodes[{i}] {name:?}"),
        None => format!("nodes[{i}]"),
    }
}

/// How node `i` places its mesh: its world matrix, or its skin's joint matrices in the bind
/// pose.
fn place_by(doc: &Document, typed: &gltf::Document, scene: &Scene, i: usize) -> Result<Placement> {
    let skin_of = |i: usize| typed.nodes().nth(i).and_then(|n| n.skin());
    match skin_of(i) {
        Some(skin) => {
            let ibm = match skin.inverse_bind_matrices() {
                Some(acc) => crate::asset::accessor::read_mat4(
                    doc,
                    &acc,
                    &format!("skins[{}] inverseBindMatrices", skin.index()),
                )?,
                None => vec![Mat4::IDENTITY; skin.joints().len()],
            };
            if ibm.len() < skin.joints().len() {
                return Err(doc.error(format!(
                    "skins[{}] has fewer inverse bind matrices than joints",
                    skin.index()
                )));
            }
            Ok(Placement::Skinned(
                skin.joints()
                    .zip(ibm)
                    .map(|(j, m)| scene.world[j.index()] * m)
                    .collect(),
            ))
        }
        None => Ok(Placement::Rigid(scene.world[i])),
    }
}

/// `positions` in world space as `placement` puts them: through the node's matrix, or in the
/// bind pose of a skin (the joint matrices blended by each vertex's weights; `joints` and
/// `weights` per set, per vertex).
pub(super) fn world_positions(
    placement: &Placement,
    positions: &[Vec3],
    joints: &[Vec<[u16; 4]>],
    weights: &[Vec<[f32; 4]>],
) -> Vec<Vec3> {
    match placement {
        Placement::Rigid(m) => positions.iter().map(|p| m.transform_point3(*p)).collect(),
        Placement::Skinned(matrices) => positions
            .iter()
            .enumerate()
            .map(|(v, pos)| {
                let mut m = Mat4::ZERO;
                for (j, w) in joints.iter().zip(weights) {
                    let (Some(j), Some(w)) = (j.get(v), w.get(v)) else {
                        continue;
                    };
                    for k in 0..4 {
                        if let Some(joint) = matrices.get(j[k] as usize) {
                            m += *joint * w[k];
                        }
                    }
                }
                m.transform_point3(*pos)
            })
            .collect(),
    }
}

/// [`world_positions`], borrowed where they are `positions` themselves, bit for bit: a node
/// with the identity matrix and finite positions without negative zeros (welded ones have
/// none; `1 x + 0 y + 0 z + 0` is then `x`). A big mesh placed at the origin keeps no copy of
/// its positions while the feature-size limit runs, where its bake peaks.
pub(super) fn world_or_own<'a>(
    placement: &Placement,
    positions: &'a [Vec3],
    joints: &[Vec<[u16; 4]>],
    weights: &[Vec<[f32; 4]>],
) -> std::borrow::Cow<'a, [Vec3]> {
    let exact = |p: &Vec3| p.is_finite() && !p.to_array().iter().any(|c| c.to_bits() == 1 << 31);
    match placement {
        Placement::Rigid(m) if *m == Mat4::IDENTITY && positions.iter().all(exact) => {
            std::borrow::Cow::Borrowed(positions)
        }
        _ => world_positions(placement, positions, joints, weights).into(),
    }
}

/// World bounds of everything the default scene shows.
pub(super) fn scene_bounds(
    doc: &Document,
    typed: &gltf::Document,
    scene: &Scene,
    surfaces: &[Surface],
    placements: &[Placement],
) -> Result<Bounds> {
    let mut local: Vec<Option<Bounds>> = vec![None; typed.meshes().len()];
    let mut skinned: BTreeMap<usize, Bounds> = BTreeMap::new();
    for (s, p) in surfaces.iter().zip(placements) {
        if let Placement::Skinned(_) = p {
            let mut b = Bounds::EMPTY;
            for pos in world_positions(p, &s.positions, &s.joints, &s.weights) {
                b.add(pos);
            }
            skinned.insert(s.mesh, b);
        }
    }
    let mut total = Bounds::EMPTY;
    for &node in &scene.shown {
        let Some(mesh) = typed.nodes().nth(node).and_then(|n| n.mesh()) else {
            continue;
        };
        if let Some(b) = skinned.get(&mesh.index()) {
            total = total.union(b);
            continue;
        }
        let slot = &mut local[mesh.index()];
        if slot.is_none() {
            // Decoded positions of the selected primitives are at hand; decode only the rest.
            let selected = surfaces.iter().find(|s| s.mesh == mesh.index());
            let skip: Vec<usize> = selected
                .map(|s| s.parts.iter().map(|p| p.primitive).collect())
                .unwrap_or_default();
            let known = selected.map_or(Bounds::EMPTY, |s| Bounds::of(&s.positions));
            *slot = Some(known.union(&mesh_bounds(doc, &mesh, &skip)?));
        }
        if let Some(b) = slot {
            total = total.union(&b.transformed(&scene.world[node]));
        }
    }
    Ok(total)
}

/// World bounds of every primitive the default scene shows, skins in their bind pose: the
/// framing a viewer gives the whole model, at which widths on screen are converted. Unlike
/// [`scene_bounds`] (whose skinned meshes count only the primitives that get a hull, as
/// `--width-frac` always has), the skinned primitives left without a hull count too.
pub(super) fn reference_bounds(
    doc: &Document,
    typed: &gltf::Document,
    scene: &Scene,
    surfaces: &[Surface],
    placements: &[Placement],
) -> Result<Bounds> {
    let mut total = scene_bounds(doc, typed, scene, surfaces, placements)?;
    for mesh in typed.meshes() {
        if scene.instances[mesh.index()].is_empty() {
            continue;
        }
        let selected = surfaces.iter().position(|s| s.mesh == mesh.index());
        let owned;
        let placed = match selected {
            Some(i) => &placements[i],
            None => {
                owned = placement(doc, typed, scene, mesh.index(), &mut Vec::new())?;
                &owned
            }
        };
        if !matches!(placed, Placement::Skinned(_)) {
            continue;
        }
        let skip: Vec<usize> = selected.map_or_else(Vec::new, |i| {
            surfaces[i].parts.iter().map(|p| p.primitive).collect()
        });
        for prim in mesh.primitives().filter(|p| !skip.contains(&p.index())) {
            let json_prim = &doc.array("meshes")[mesh.index()]["primitives"][prim.index()];
            if mark_of(json_prim).is_some() || surface::is_draco(json_prim) {
                continue;
            }
            let Some(acc) = prim.get(&gltf::Semantic::Positions) else {
                continue;
            };
            let positions = crate::asset::accessor::read_vec3(doc, &acc, "POSITION")?;
            let (mut joints, mut weights) = (Vec::new(), Vec::new());
            for set in 0.. {
                let (Some(j), Some(w)) = (
                    prim.get(&gltf::Semantic::Joints(set)),
                    prim.get(&gltf::Semantic::Weights(set)),
                ) else {
                    break;
                };
                joints.push(crate::asset::accessor::read_joints(doc, &j, "JOINTS")?);
                weights.push(crate::asset::accessor::read_vec4(doc, &w, "WEIGHTS")?);
            }
            for p in world_positions(placed, &positions, &joints, &weights) {
                total.add(p);
            }
        }
    }
    Ok(total)
}

/// Local bounds of the primitives of a mesh but `skip` (decoded: accessor min/max may be absent
/// or wrong).
fn mesh_bounds(doc: &Document, mesh: &gltf::Mesh, skip: &[usize]) -> Result<Bounds> {
    let mut b = Bounds::EMPTY;
    for prim in mesh.primitives().filter(|p| !skip.contains(&p.index())) {
        let json_prim = &doc.array("meshes")[mesh.index()]["primitives"][prim.index()];
        if mark_of(json_prim).is_some() || surface::is_draco(json_prim) {
            continue;
        }
        if let Some(acc) = prim.get(&gltf::Semantic::Positions) {
            b = b.union(&Bounds::of(&crate::asset::accessor::read_vec3(
                doc, &acc, "POSITION",
            )?));
        }
    }
    Ok(b)
}
