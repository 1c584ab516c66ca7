//! What draws a hull's line at a width in pixels: each hull vertex's offset from the body
//! position it was pushed out from, and the width the hull was baked with. Read from
//! `_OUTLINE_OFFSET` when the bake wrote it (`celhull bake --offset-attribute`: exact, rims,
//! folds and per-vertex widths included); otherwise recovered from the hull's own shape, as
//! its smoothed outward direction times its baked width (exact for a solid of one width,
//! approximate for folds, thinned parts and width factors; a card's rim is recovered along
//! the card's normal, not in its plane).

use std::collections::HashMap;

use celhull::Document;
use celhull::asset::accessor;
use glam::{Mat3, Mat4, Vec3};
use serde_json::Value;

use super::{HullLine, MorphTarget};
use crate::error::Result;

/// The attribute celhull writes each hull vertex's offset into.
pub const OFFSET_ATTRIBUTE: &str = celhull::hull::emit::OFFSET_ATTRIBUTE;

/// The hull line of a hull primitive: its baked width and screen share (from its `extras`),
/// and its offsets (`_OUTLINE_OFFSET` and its morph targets' deltas when present, into
/// `targets[t].offsets`). `None` when the file has no offsets and `recover` is not asked for.
pub(super) fn read(
    doc: &Document,
    p: &gltf::Primitive,
    json: Option<&Value>,
    at: &str,
    vcount: usize,
    targets: &mut [MorphTarget],
) -> Result<Option<HullLine>> {
    let mark = json.and_then(|j| j.pointer("/extras/celhull"));
    let number = |k: &str| mark.and_then(|m| m.get(k)).and_then(Value::as_f64);
    let width = number("width").unwrap_or(0.0) as f32;
    let screen_width = number("screenWidth")
        .map(|f| f as f32)
        .filter(|f| f.is_finite() && *f > 0.0);
    let semantic = gltf::Semantic::Extras(OFFSET_ATTRIBUTE[1..].to_string());
    let Some(acc) = p.get(&semantic) else {
        return Ok(Some(HullLine {
            width: if width.is_finite() {
                width.max(0.0)
            } else {
                0.0
            },
            screen_width,
            offsets: Vec::new(),
            from_attribute: false,
        }));
    };
    let offsets = vec3s(doc, &acc, &format!("{at} {OFFSET_ATTRIBUTE}"), vcount)?;
    // The gltf crate's morph targets know only POSITION, NORMAL and TANGENT: read the
    // attribute's accessor from the JSON.
    let listed = json
        .and_then(|j| j.get("targets"))
        .and_then(Value::as_array);
    for (t, target) in targets.iter_mut().enumerate() {
        let index = listed
            .and_then(|l| l.get(t))
            .and_then(|t| t.get(OFFSET_ATTRIBUTE))
            .and_then(Value::as_u64);
        let Some(index) = index else { continue };
        let typed = doc.typed()?;
        let acc = typed.accessors().nth(index as usize).ok_or_else(|| {
            doc.error(format!(
                "{at} targets[{t}].{OFFSET_ATTRIBUTE}: no accessor {index}"
            ))
        })?;
        let name = format!("{at} targets[{t}].{OFFSET_ATTRIBUTE}");
        target.offsets = Some(vec3s(doc, &acc, &name, vcount)?);
    }
    Ok(Some(HullLine {
        width: if width.is_finite() {
            width.max(0.0)
        } else {
            0.0
        },
        screen_width,
        offsets,
        from_attribute: true,
    }))
}

/// A VEC3 accessor of `vcount` elements.
fn vec3s(doc: &Document, acc: &gltf::Accessor, name: &str, vcount: usize) -> Result<Vec<[f32; 3]>> {
    let v: Vec<[f32; 3]> = accessor::read_vec3(doc, acc, name)?
        .into_iter()
        .map(|v| v.to_array())
        .collect();
    if v.len() != vcount {
        return Err(doc
            .error(format!(
                "{name} has {} elements, POSITION has {vcount}",
                v.len()
            ))
            .into());
    }
    Ok(v)
}

/// Recover a hull's offsets from its own shape when the file has none: at each vertex the
/// hull's outward direction (the angle-weighted normals of its faces around the vertex's
/// position, turned round: an inverted hull faces inward) times `width`, found in world space
/// with `matrix(v)` (the vertex's rest-pose world or skin matrix, so that a node's scale does
/// not change the width) and mapped back into the mesh's space; and for each morph target the
/// change of that offset on the hull morphed to weight 1, as the bake does it. Cost: one pass
/// over the triangles per target, plus the rest.
pub(super) fn recover(
    positions: &[[f32; 3]],
    indices: &[u32],
    targets: &mut [MorphTarget],
    width: f32,
    matrix: &dyn Fn(usize) -> Mat4,
) -> Vec<[f32; 3]> {
    let matrices: Vec<Mat4> = (0..positions.len()).map(matrix).collect();
    let base = directed(positions, indices, width, &matrices);
    for t in targets.iter_mut() {
        let Some(deltas) = &t.positions else { continue };
        let morphed: Vec<[f32; 3]> = positions
            .iter()
            .zip(deltas)
            .map(|(p, d)| (Vec3::from(*p) + Vec3::from(*d)).to_array())
            .collect();
        let now = directed(&morphed, indices, width, &matrices);
        let change: Vec<[f32; 3]> = now
            .iter()
            .zip(&base)
            .map(|(a, b)| (Vec3::from(*a) - Vec3::from(*b)).to_array())
            .collect();
        t.offsets = change.iter().any(|c| *c != [0.0; 3]).then_some(change);
    }
    base
}

/// Each vertex's offset: `width` along the outward direction of the hull around its position
/// in world space, in the mesh's space.
fn directed(
    positions: &[[f32; 3]],
    indices: &[u32],
    width: f32,
    matrices: &[Mat4],
) -> Vec<[f32; 3]> {
    let world: Vec<Vec3> = positions
        .iter()
        .zip(matrices)
        .map(|(p, m)| m.transform_point3(Vec3::from(*p)))
        .collect();
    // One sum per distinct position: hull vertices split by UVs share one direction.
    let mut slot: HashMap<[u32; 3], usize> = HashMap::new();
    let of: Vec<usize> = positions
        .iter()
        .map(|p| {
            let n = slot.len();
            *slot.entry(p.map(|c| (c + 0.0).to_bits())).or_insert(n)
        })
        .collect();
    let mut sums = vec![Vec3::ZERO; slot.len()];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
        if a.max(b).max(c) >= world.len() {
            continue;
        }
        let (pa, pb, pc) = (world[a], world[b], world[c]);
        let n = (pb - pa).cross(pc - pa).normalize_or_zero();
        for (v, p, q, r) in [(a, pa, pb, pc), (b, pb, pc, pa), (c, pc, pa, pb)] {
            let angle = (q - p).angle_between(r - p);
            if angle.is_finite() {
                sums[of[v]] += n * angle;
            }
        }
    }
    (0..positions.len())
        .map(|v| {
            let outward = -sums[of[v]].normalize_or_zero();
            let m = Mat3::from_mat4(matrices[v]);
            let back = if m.determinant().abs() > f32::MIN_POSITIVE {
                m.inverse() * (outward * width)
            } else {
                Vec3::ZERO
            };
            if back.is_finite() {
                back.to_array()
            } else {
                [0.0; 3]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sphere_s_offsets_come_back_from_its_hull() {
        // A unit sphere's hull at width 0.1, as celhull makes it (winding reversed), under a
        // node scaled by 2: the world width is 0.1, so 0.05 in the mesh's space.
        let s = crate::synth::uv_sphere(1.0, 24, 12);
        let hull: Vec<[f32; 3]> = s
            .positions
            .iter()
            .map(|p| (Vec3::from(*p) * 1.05).to_array())
            .collect();
        let mut idx = s.indices.clone();
        for t in idx.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
        let scale = Mat4::from_scale(Vec3::splat(2.0));
        let offsets = recover(&hull, &idx, &mut [], 0.1, &|_| scale);
        let used: std::collections::HashSet<u32> = idx.iter().copied().collect();
        for (v, (p, o)) in hull.iter().zip(&offsets).enumerate() {
            if !used.contains(&(v as u32)) {
                continue; // a pole vertex of the UV sphere that no triangle uses
            }
            let (p, o) = (Vec3::from(*p), Vec3::from(*o));
            assert!((o.length() - 0.05).abs() < 1e-4, "{o}");
            // Angle-weighted normals of a UV sphere's split quads lean a few degrees off the
            // radius (as the bake's own directions do).
            let cos = o.normalize().dot(p.normalize());
            assert!(cos > 0.99, "outward: {p} {o} {cos}");
        }
    }
}
