//! Hull simplification: fewer hull triangles for the same line. meshopt's edge-collapse
//! simplifier (quadric error metric, with attribute error and vertex locks) removes hull
//! triangles wherever the hull's surface moves by at most a given share of the line width, and
//! the result's vertex cache and fetch order are optimized.
//!
//! The line a viewer draws is the hull's rim past the body's silhouette, one width wide: a hull
//! whose surface stays within `error` widths of where it was draws a line between `1 - error`
//! and `1 + error` widths. Within that, what must not change does not:
//!
//! - **Locked** (never moved, never merged): rims and vertices without an offset (their
//!   clearance is 0), the hull's open borders (cards' layers, holes, where the hull of one body
//!   primitive meets another's), vertices that share a position with another (the UV seams of
//!   a cut-out hull, whose mask follows its UVs), and every vertex of a triangle whose vertices
//!   lie in different clearance bands (the edge of a zero width factor, a thinned part) or
//!   disagree on a value kept exact (below).
//! - **Weighed** in the error (meshopt's attribute metric, at most [`MAX_ATTRIBUTES`]
//!   channels): texture coordinates (a cut-out hull's mask follows them).
//! - **Kept exact**: the skin (joints and weights), morph target deltas, and UV sets past the
//!   channels. A vertex of a triangle whose vertices disagree on one is locked, so only regions
//!   where it is constant simplify: no face the simplifier makes joins vertices that differ on
//!   it, and a posed or morphed face is the pose of an original flat piece (see
//!   [`channels::Channels::new`] for why these are not weighed).

mod channels;

use crate::hull::emit::HullPrimitive;
use channels::Channels;
pub use channels::MAX_ATTRIBUTES;
use meshopt::{SimplifyOptions, VertexDataAdapter};
use std::collections::HashMap;

/// The share of the error handed to meshopt as its target. meshopt's error is an area-weighted
/// mean of distances from the planes of the faces a collapse takes over, measured at the
/// vertices kept, not the largest distance of the new faces from the old surface: the middle
/// of a long new edge on a curved hull lies further in. On dense spheres of widths from 0.5% to
/// 20% of their radius, this share (with meshopt's light regularization, which keeps new faces
/// from growing long and thin) keeps every point of the simplified hull within the error of
/// the original (see the tests).
const METRIC_SHARE: f32 = 0.7;

/// Clearance bands: one simplifier pass per band of vertices whose clearance lies within this
/// factor of the band's widest, at the error of its narrowest.
const BAND: f32 = std::f32::consts::SQRT_2;

/// Bands below the widest clearance that are simplified (down to 1/16 of it); thinner vertices
/// stay as they are.
const BANDS: i32 = 8;

/// What [`simplify`] did to one hull primitive.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Simplified {
    /// Hull triangles before.
    pub triangles_before: usize,
    /// Hull triangles after.
    pub triangles_after: usize,
    /// UV sets kept exact by locks because meshopt's channels ran out.
    pub kept_exact: usize,
}

/// Simplify `hull` so that its surface moves by at most `error` times each vertex's
/// clearance, then optimize its vertex cache and fetch order (see the module doc for what is
/// locked and weighed).
///
/// - `clearance[v]`: how far hull vertex `v` lies from the body by design, in the hull's own
///   (mesh) units: the line width there times its layer's depth. 0 locks the vertex.
/// - `error`: the share of the clearance the surface may move (0 < error < 1; anything else
///   leaves the hull as it is, as does a hull whose arrays disagree in length).
/// - Vertices are never moved, only merged into neighbours (meshopt's collapse onto an
///   existing vertex), so every hull vertex keeps its position, skin, deltas and UVs exactly.
///   The error is meshopt's (see [`METRIC_SHARE`]).
/// - Triangles are reordered for the vertex cache (meshopt's `optimizeVertexCache`), and
///   vertices renumbered in order of first use (what `optimizeVertexFetch` does); vertices no
///   triangle uses are dropped from every per-vertex array.
///
/// Cost: one meshopt pass per clearance band in use (one where the width is uniform), each
/// O(triangles) with a few internal rounds, plus O(vertices) for the locks and O(triangles)
/// for the vertex cache. Memory: meshopt's quadrics, about 60 bytes per vertex plus 4 per
/// weighed channel.
pub fn simplify(hull: &mut HullPrimitive, clearance: &[f32], error: f32) -> Simplified {
    simplify_to(hull, clearance, error, 0)
}

/// [`simplify`], stopping once the hull has at most `target_triangles` triangles (0: go on
/// until the error is reached). The error still bounds every collapse, so a hull may stay
/// above its target; stopping early also saves the collapse rounds after it.
// Long because the checks, the locks per clearance band and meshopt's two calls share the
// hull's arrays and the index buffer they pass along; each step says what it is for.
pub fn simplify_to(
    hull: &mut HullPrimitive,
    clearance: &[f32],
    error: f32,
    target_triangles: usize,
) -> Simplified {
    let target_indices = target_triangles.saturating_mul(3);
    let n = hull.positions.len();
    let before = hull.indices.len() / 3;
    let mut out = Simplified {
        triangles_before: before,
        triangles_after: before,
        kept_exact: 0,
    };
    let consistent = clearance.len() == n
        && n > 0
        && n < u32::MAX as usize
        && hull.indices.len().is_multiple_of(3)
        && hull.indices.iter().all(|&i| (i as usize) < n)
        && hull
            .skin
            .iter()
            .all(|s| s.joints.len() == n && s.weights.len() == n)
        && hull.targets.iter().flatten().all(|d| d.len() == n)
        && hull.uvs.iter().all(|uv| uv.len() == n)
        && hull.offsets.as_ref().is_none_or(|o| o.len() == n)
        && hull.offset_targets.iter().flatten().all(|d| d.len() == n);
    if !(error > 0.0 && error < 1.0 && consistent) {
        return out;
    }
    let Ok(adapter) = VertexDataAdapter::new(meshopt::typed_to_bytes(&hull.positions), 12, 0)
    else {
        return out;
    };
    let extent = meshopt::simplify_scale(&adapter);
    if !(extent.is_finite() && extent > 0.0) {
        return out;
    }
    let channels = Channels::new(hull, extent);
    out.kept_exact = channels.exact_groups;
    let (band, least) = bands(clearance);
    let seams = if hull.uvs.is_empty() {
        Vec::new()
    } else {
        shared_positions(&hull.positions)
    };
    let mixed = mixed_vertices(&hull.indices, &band, &channels.exact);
    let options = SimplifyOptions::LockBorder
        | SimplifyOptions::ErrorAbsolute
        | SimplifyOptions::RegularizeLight;
    let mut indices = std::mem::take(&mut hull.indices);
    for (level, least) in least.iter().enumerate() {
        let Some(least) = least else { continue };
        if target_indices > 0 && indices.len() <= target_indices {
            break;
        }
        let lock: Vec<bool> = (0..n)
            .map(|v| band[v] != level as i8 || mixed[v] || seams.get(v) == Some(&true))
            .collect();
        if lock.iter().all(|&l| l) {
            continue;
        }
        // With ErrorAbsolute the error is in the positions' own units.
        let target = error * least * METRIC_SHARE;
        indices = if channels.weights.is_empty() {
            meshopt::simplify_with_locks(
                &indices,
                &adapter,
                &lock,
                target_indices,
                target,
                options,
                None,
            )
        } else {
            meshopt::simplify_with_attributes_and_locks(
                &indices,
                &adapter,
                &channels.values,
                &channels.weights,
                channels.weights.len() * 4,
                &lock,
                target_indices,
                target,
                options,
                None,
            )
        };
    }
    meshopt::optimize_vertex_cache_in_place(&mut indices, n);
    hull.indices = indices;
    compact(hull);
    out.triangles_after = hull.indices.len() / 3;
    out
}

/// Each vertex's clearance band (0: within [`BAND`] of the widest; -1: locked, for a clearance
/// of 0 or one thinner than the last band) and each band's least clearance (`None`: no vertex).
fn bands(clearance: &[f32]) -> (Vec<i8>, Vec<Option<f32>>) {
    let usable = |c: f32| c.is_finite() && c > 0.0;
    let widest = clearance
        .iter()
        .copied()
        .filter(|&c| usable(c))
        .fold(0.0f32, f32::max);
    let mut least = vec![None::<f32>; BANDS as usize];
    let band = clearance
        .iter()
        .map(|&c| {
            if !usable(c) {
                return -1;
            }
            let level = ((widest / c).ln() / BAND.ln()).floor() as i32;
            if !(0..BANDS).contains(&level) {
                return -1;
            }
            let l = &mut least[level as usize];
            *l = Some(l.map_or(c, |x| x.min(c)));
            level as i8
        })
        .collect();
    (band, least)
}

/// Vertices of a triangle whose vertices differ in band or in a value kept exact (`exact`: per
/// column, one value per vertex). Locking them keeps every face the simplifier makes inside
/// one band and one value: a vertex that is not locked only ever has neighbours that agree
/// with it, and a collapse only joins such neighbours.
fn mixed_vertices(indices: &[u32], band: &[i8], exact: &[Vec<u32>]) -> Vec<bool> {
    let mut mixed = vec![false; band.len()];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|v| v as usize);
        let differ = |x: usize, y: usize| band[x] != band[y] || exact.iter().any(|e| e[x] != e[y]);
        if differ(a, b) || differ(b, c) || differ(a, c) {
            mixed[a] = true;
            mixed[b] = true;
            mixed[c] = true;
        }
    }
    mixed
}

/// Vertices whose position another vertex shares (a cut-out hull's UV seams).
fn shared_positions(positions: &[[f32; 3]]) -> Vec<bool> {
    let mut first: HashMap<[u32; 3], usize> = HashMap::with_capacity(positions.len());
    let mut shared = vec![false; positions.len()];
    for (v, p) in positions.iter().enumerate() {
        let key = p.map(|c| (c + 0.0).to_bits());
        if let Some(&other) = first.get(&key) {
            shared[other] = true;
            shared[v] = true;
        } else {
            first.insert(key, v);
        }
    }
    shared
}

/// Drop the vertices no triangle uses and number the rest in order of first use (meshopt's
/// vertex fetch order: the crate's `optimize_vertex_fetch_remap` cuts its table to the new
/// count, which loses the entries of unused vertices, so the remap is made here), in every
/// per-vertex array of the hull.
fn compact(hull: &mut HullPrimitive) {
    let HullPrimitive {
        body_primitive: _,
        positions,
        indices,
        skin,
        targets,
        uvs,
        material: _,
        width: _,
        width_range: _,
        offsets,
        offset_targets,
        screen_width: _,
    } = hull;
    let mut remap = vec![u32::MAX; positions.len()];
    let mut order = Vec::new();
    for i in indices.iter_mut() {
        let r = &mut remap[*i as usize];
        if *r == u32::MAX {
            *r = order.len() as u32;
            order.push(*i);
        }
        *i = *r;
    }
    fn pick<T: Copy>(data: &[T], order: &[u32]) -> Vec<T> {
        order.iter().map(|&v| data[v as usize]).collect()
    }
    *positions = pick(positions, &order);
    for s in skin.iter_mut() {
        s.joints = pick(&s.joints, &order);
        s.weights = pick(&s.weights, &order);
    }
    for t in targets.iter_mut() {
        if let Some(d) = t {
            *d = pick(d, &order);
            if d.iter().all(|x| *x == [0.0; 3]) {
                *t = None;
            }
        }
    }
    for uv in uvs.iter_mut() {
        *uv = pick(uv, &order);
    }
    if let Some(o) = offsets {
        *o = pick(o, &order);
    }
    for t in offset_targets.iter_mut() {
        if let Some(d) = t {
            *d = pick(d, &order);
            if d.iter().all(|x| *x == [0.0; 3]) {
                *t = None;
            }
        }
    }
}

#[cfg(test)]
mod tests;
