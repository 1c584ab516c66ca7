//! What [`super::simplify`] weighs besides positions (meshopt's attribute channels) and what
//! it keeps exact (columns every face must agree on).

use crate::hull::emit::HullPrimitive;

/// The most attribute channels meshopt's simplifier weighs (meshoptimizer's `kMaxAttributes`).
pub const MAX_ATTRIBUTES: usize = 32;

/// The attribute channels meshopt weighs (interleaved, one row per vertex) and the columns kept
/// exact.
pub(super) struct Channels {
    /// `weights.len()` values per vertex.
    pub(super) values: Vec<f32>,
    /// One weight per channel: the attribute's length in the simplifier's units (positions
    /// scaled to a unit extent).
    pub(super) weights: Vec<f32>,
    /// Columns (one value per vertex, as bits) that must agree across every face.
    pub(super) exact: Vec<Vec<u32>>,
    /// UV sets in `exact` because the channels ran out.
    pub(super) exact_groups: usize,
}

impl Channels {
    /// The channels of `hull`, whose positions span `extent` (meshopt's simplify scale): its
    /// UV sets, weighed while channels last. The skin and morph targets are always kept
    /// exact. A skinned point is a blend of its joints' transforms by its weights, so a face
    /// is posed as a flat piece of the original only where its weights are one set. meshopt
    /// weighs an attribute by how far it strays from linear along a collapse, in units of the
    /// collapse's length: right for texture coordinates (a mask stretched by a share of its
    /// size), not for a target's deltas, which move the surface by their own length however
    /// short the collapse (weighed, a dense sphere's bumps strayed by half a width).
    pub(super) fn new(hull: &HullPrimitive, extent: f32) -> Channels {
        let n = hull.positions.len();
        let mut columns: Vec<(f32, Vec<f32>)> = Vec::new();
        let mut exact: Vec<Vec<u32>> = Vec::new();
        let mut exact_groups = 0;
        for uv in &hull.uvs {
            if MAX_ATTRIBUTES - columns.len() >= 2 {
                let weight = uv_length(hull, uv) / extent;
                columns.push((weight, uv.iter().map(|c| c[0]).collect()));
                columns.push((weight, uv.iter().map(|c| c[1]).collect()));
            } else {
                exact.extend(bit_columns(uv));
                exact_groups += 1;
            }
        }
        for s in &hull.skin {
            exact.extend(bit_columns(&s.joints));
            exact.extend(bit_columns(&s.weights));
        }
        for d in hull.targets.iter().flatten() {
            exact.extend(bit_columns(d));
        }
        // Channels with nothing to weigh (a UV set without extent) are left out.
        columns.retain(|(w, _)| w.is_finite() && *w > 0.0);
        let weights: Vec<f32> = columns.iter().map(|c| c.0).collect();
        let mut values = Vec::with_capacity(n * weights.len());
        for v in 0..n {
            values.extend(columns.iter().map(|c| c.1[v]));
        }
        Channels {
            values,
            weights,
            exact,
            exact_groups,
        }
    }
}

/// One column per component of `data`, as bits (-0 as 0), for comparing vertices.
fn bit_columns<const N: usize>(data: &[[f32; N]]) -> Vec<Vec<u32>> {
    (0..N)
        .map(|k| data.iter().map(|e| (e[k] + 0.0).to_bits()).collect())
        .collect()
}

/// The mesh length of one unit of texture coordinate `uv` over the hull's triangles: the
/// square root of their area in space over their area in UV.
fn uv_length(hull: &HullPrimitive, uv: &[[f32; 2]]) -> f32 {
    let (mut space, mut flat) = (0.0f64, 0.0f64);
    for t in hull.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|v| glam::Vec3::from(hull.positions[v as usize]));
        space += f64::from((b - a).cross(c - a).length());
        let [p, q, r] = [t[0], t[1], t[2]].map(|v| glam::Vec2::from(uv[v as usize]));
        flat += f64::from((q - p).perp_dot(r - p).abs());
    }
    if flat > 0.0 {
        (space / flat).sqrt() as f32
    } else {
        0.0
    }
}
