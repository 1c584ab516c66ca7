//! Parts: the connected components of a welded surface, and how big each is. An artist thins
//! the line on small parts (a window frame, a railing, a hose); celhull limits the line on
//! every part to a fraction of the part's thickness (`--max-width-frac-of-part`).
//!
//! Thickness is measured where it can be, from a sample of the part's triangles: the distance
//! through the part along the inward face normal to the first face of the same part behind
//! (a rail's depth, a hose's diameter, a wall's thickness), and, from the middle of that
//! span, the narrowest chord through the part within the surface's plane (a rail's width, the
//! hose's diameter again, but a long way through a bowl's or a plate's wall). A part's
//! thickness at a sample is the larger of the two: a part is thin where it is thin in two
//! directions (rails, frames, hoses, trims) or in all three (knobs, bolts), not where only its
//! wall is (a cup, a bowl, a shell). Where most normal rays leave the part without meeting it
//! (an open sheet, a dome), its size is the middle extent of its bounding box (a leaf's width).

use glam::Vec3;
use rayon::prelude::*;

/// The connected components of a welded surface (vertices joined by triangles).
#[derive(Debug, Clone)]
pub struct Components {
    /// Per welded vertex, its component (numbered 0.. in order of their lowest vertex).
    pub of: Vec<u32>,
    /// How many components there are.
    pub count: usize,
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let up = parent[parent[x as usize] as usize];
        parent[x as usize] = up;
        x = up;
    }
    x
}

/// The components of `triangles` over `vertex_count` welded vertices.
///
/// Cost: one union-find pass over the triangles (near-linear), one over the vertices.
pub fn components(vertex_count: usize, triangles: &[[u32; 3]]) -> Components {
    let mut parent: Vec<u32> = (0..vertex_count as u32).collect();
    for t in triangles {
        for &other in &t[1..] {
            let (a, b) = (find(&mut parent, t[0]), find(&mut parent, other));
            if a != b {
                // The lower root wins: the result does not depend on the order of unions.
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                parent[hi as usize] = lo;
            }
        }
    }
    let mut dense = vec![u32::MAX; vertex_count];
    let mut count = 0u32;
    let mut of = vec![0u32; vertex_count];
    for (v, slot) in of.iter_mut().enumerate() {
        let root = find(&mut parent, v as u32) as usize;
        if dense[root] == u32::MAX {
            dense[root] = count;
            count += 1;
        }
        *slot = dense[root];
    }
    Components {
        of,
        count: count as usize,
    }
}

/// Triangles sampled per part for its thickness (a part with fewer uses all of them).
pub const THICKNESS_SAMPLES: usize = 32;

/// How a part's size was measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Size {
    /// The area-weighted median distance through the part along its inward normals.
    Thickness(f32),
    /// The middle extent of its bounding box (most rays left the part: a sheet, a dome).
    Extent(f32),
}

impl Size {
    /// The size, however measured.
    pub fn value(self) -> f32 {
        match self {
            Size::Thickness(t) | Size::Extent(t) => t,
        }
    }
}

/// The distance along `dir` from `origin` to triangle (a, b, c), either side (Möller and
/// Trumbore), if it is hit beyond `min_t`.
fn hit(origin: Vec3, dir: Vec3, [a, b, c]: [Vec3; 3], min_t: f32) -> Option<f32> {
    let (e1, e2) = (b - a, c - a);
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() <= f32::MIN_POSITIVE {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > min_t).then_some(t)
}

/// The size of every component of the surface `positions` / `triangles` (world-space
/// positions, so that sizes are in world units), measured up to `limit[c]` (a part at least
/// that thick reads as that thick: only thinner ones matter); `None` for components with no
/// area, and for those whose limit is not positive.
///
/// Cost: per part, one pass over its triangles (against its samples' boxes, sorted), then up
/// to [`THICKNESS_SAMPLES`] rays along the normal and, for the samples thinner than the
/// limit, six more in the surface's plane, each testing only the triangles near its sample:
/// O(triangles) in all, parallel over parts.
pub fn sizes(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    parts: &Components,
    limit: &[f32],
) -> Vec<Option<Size>> {
    // Triangles by part, in triangle order.
    let mut start = vec![0usize; parts.count + 1];
    for t in triangles {
        start[parts.of[t[0] as usize] as usize + 1] += 1;
    }
    for i in 0..parts.count {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut order = vec![0u32; triangles.len()];
    for (i, t) in triangles.iter().enumerate() {
        let slot = &mut fill[parts.of[t[0] as usize] as usize];
        order[*slot] = i as u32;
        *slot += 1;
    }
    (0..parts.count)
        .into_par_iter()
        .map(|c| {
            let cap = limit.get(c).copied().unwrap_or(0.0);
            if cap.is_nan() || cap <= 0.0 {
                return None;
            }
            let ids = &order[start[c]..start[c + 1]];
            let corner = |i: usize| triangles[ids[i] as usize].map(|v| positions[v as usize]);
            part_size(&corner, ids.len(), cap)
        })
        .collect()
}

/// The nearest hit along `dir` from `origin` within `reach` among `candidates` (ignoring
/// triangle `skip`), or `reach` when there is none that near.
fn cast(
    corner: &dyn Fn(usize) -> [Vec3; 3],
    candidates: &[u32],
    (origin, dir, reach): (Vec3, Vec3, f32),
    skip: usize,
    eps: f32,
) -> f32 {
    let mut best = reach;
    for &i in candidates {
        if i as usize != skip
            && let Some(d) = hit(origin, dir, corner(i as usize), eps)
            && d < best
        {
            best = d;
        }
    }
    best
}

/// The size of one part (`count` triangles, `corner(i)` the world positions of triangle i),
/// measured up to `cap`; see the module doc.
///
/// Every ray of a sample stays within 1.5 `cap` of the sample's centre (the normal ray is at
/// most `cap` long; the chords start at most `cap / 2` in and are at most `cap` long), so one
/// pass over the triangles, against the samples' boxes sorted by x, finds each sample's
/// candidates; the rays then test only those.
fn part_size(corner: &dyn Fn(usize) -> [Vec3; 3], count: usize, cap: f32) -> Option<Size> {
    let step = count.div_ceil(THICKNESS_SAMPLES).max(1);
    // The sampled triangles: index, centre, inward normal, area.
    let picked: Vec<(usize, Vec3, Vec3, f32)> = (0..count)
        .step_by(step)
        .filter_map(|i| {
            let t = corner(i);
            let n = (t[1] - t[0]).cross(t[2] - t[0]);
            let area = n.length();
            (area > 0.0 && area.is_finite())
                .then(|| (i, (t[0] + t[1] + t[2]) / 3.0, -n / area, area))
        })
        .collect();
    let half = 1.5 * cap;
    let mut regions: Vec<(Vec3, usize)> = picked
        .iter()
        .enumerate()
        .map(|(k, p)| (p.1 - Vec3::splat(half), k))
        .collect();
    regions.sort_by(|a, b| a.0.x.total_cmp(&b.0.x));
    let mut candidates: Vec<Vec<u32>> = vec![Vec::new(); picked.len()];
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for i in 0..count {
        let t = corner(i);
        let (tl, th) = (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]));
        lo = lo.min(tl);
        hi = hi.max(th);
        // Regions are 2 * half wide: those starting in [tl.x - 2 half, th.x] overlap in x.
        let from = regions.partition_point(|r| r.0.x < tl.x - 2.0 * half);
        for &(rl, k) in &regions[from..] {
            if rl.x > th.x {
                break;
            }
            let rh = rl + Vec3::splat(2.0 * half);
            if rl.y <= th.y && rh.y >= tl.y && rl.z <= th.z && rh.z >= tl.z {
                candidates[k].push(i as u32);
            }
        }
    }
    let extent = hi - lo;
    if !extent.is_finite() {
        return None;
    }
    let mut axes = extent.to_array();
    axes.sort_by(f32::total_cmp);
    let middle = axes[1];
    let eps = extent.length() * 1e-5;
    // (normal thickness, thickness across, weight) per sampled triangle; `cap` = not thinner.
    let mut samples: Vec<(f32, f32, f32)> = Vec::with_capacity(picked.len());
    for (k, &(i, origin, inward, area)) in picked.iter().enumerate() {
        let near = &candidates[k];
        let through = cast(corner, near, (origin, inward, cap), i, eps);
        let across = if through < cap {
            // From the middle of the span, the narrowest of three chords in the plane.
            let mid = origin + inward * (through / 2.0);
            let t1 = inward.any_orthonormal_vector();
            let t2 = inward.cross(t1);
            [0.0f32, 60.0, 120.0]
                .iter()
                .map(|deg| {
                    let (s, c) = deg.to_radians().sin_cos();
                    let d = t1 * c + t2 * s;
                    (cast(corner, near, (mid, d, cap), usize::MAX, eps)
                        + cast(corner, near, (mid, -d, cap), usize::MAX, eps))
                    .min(cap)
                })
                .fold(cap, f32::min)
        } else {
            cap
        };
        samples.push((through, through.max(across), area));
    }
    let total: f32 = samples.iter().map(|s| s.2).sum();
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    let median = |key: fn(&(f32, f32, f32)) -> f32, samples: &mut Vec<(f32, f32, f32)>| {
        samples.sort_by(|a, b| key(a).total_cmp(&key(b)));
        let mut acc = 0.0;
        samples
            .iter()
            .find(|s| {
                acc += s.2;
                acc >= total / 2.0
            })
            .map_or(cap, key)
    };
    if median(|s| s.0, &mut samples) >= cap {
        // Most rays leave the part (or it is thick): measured by its box.
        return Some(Size::Extent(middle));
    }
    Some(Size::Thickness(median(|s| s.1, &mut samples)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box of half sizes `h` centred at `c` (8 vertices, 12 triangles, outward).
    fn cuboid(c: Vec3, h: Vec3) -> Vec<[Vec3; 3]> {
        let p: Vec<Vec3> = crate::hull::test_shapes::cube_corners()
            .into_iter()
            .map(|v| c + h * v)
            .collect();
        crate::hull::test_shapes::CUBE_TRIANGLES
            .iter()
            .map(|t| t.map(|i| p[i as usize]))
            .collect()
    }

    #[test]
    fn a_rail_is_as_thick_as_its_section() {
        // 10 long, 0.2 by 0.1 across: the long faces hold nearly all the area.
        let rail = cuboid(Vec3::ZERO, Vec3::new(5.0, 0.1, 0.05));
        match part_size(&|i| rail[i], rail.len(), 1.0) {
            Some(Size::Thickness(t)) => assert!((t - 0.2).abs() < 1e-3, "{t}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_thin_wall_is_not_a_thin_part() {
        // A slab 4 x 4 across and 0.1 deep: thin through, but wide across.
        let slab = cuboid(Vec3::ZERO, Vec3::new(2.0, 2.0, 0.05));
        assert_eq!(
            part_size(&|i| slab[i], slab.len(), 1.0),
            Some(Size::Thickness(1.0))
        );
    }

    #[test]
    fn a_sheet_is_measured_by_its_box() {
        let quad = [
            [Vec3::ZERO, Vec3::X * 4.0, Vec3::new(4.0, 1.0, 0.0)],
            [Vec3::ZERO, Vec3::new(4.0, 1.0, 0.0), Vec3::Y],
        ];
        assert_eq!(
            part_size(&|i| quad[i], quad.len(), 2.0),
            Some(Size::Extent(1.0))
        );
    }

    #[test]
    fn components_are_numbered_by_their_lowest_vertex() {
        let c = components(6, &[[3, 4, 5], [0, 1, 2]]);
        assert_eq!(c.of, vec![0, 0, 0, 1, 1, 1]);
        assert_eq!(c.count, 2);
        let p: Vec<Vec3> = (0..6).map(|i| Vec3::splat(i as f32)).collect();
        assert_eq!(sizes(&p, &[[3, 4, 5]], &c, &[1.0, 0.0]), vec![None, None]);
    }
}
