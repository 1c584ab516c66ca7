//! Decals: cards that lie on another surface (a label on a floor, a face plate or the eyes on
//! a head, a sticker): within about the line's width of it, nearly parallel, over their whole
//! area. A card's rim (the line along its open edges, see `cards`) lies in the card's plane:
//! on a decal it would be drawn on the surface below, where the original has no depth step,
//! so decals get none. Their layer behind them stays (hidden under the surface).
//!
//! What a card may lie on is every triangle the bake outlines, in world space, on a uniform
//! grid ([`Ground`]); a card is tested at a sample of its triangles, each at its centre and
//! its corners, for a nearly parallel surface within its line's width.

use crate::hull::parts::Components;
use glam::Vec3;

/// A card lies on a surface only where the two are this close to parallel, on the card's
/// area-weighted mean: the cosine of the angle between their normals (20 degrees).
pub const PARALLEL_COS: f32 = 0.94;

/// ... and nowhere further from parallel than this (60 degrees): a face plate's bevelled
/// border, which tucks its edges down to the surface, still lies on it.
pub const TILTED_COS: f32 = 0.5;

/// Triangles of a card sampled for whether it lies on a surface (a card with fewer uses all
/// of them): at each, its centre and its corners (pulled 5% towards the centre) are tested.
pub const DECAL_SAMPLES: usize = 32;

/// A triangle covering more grid cells than this is tested by every query instead.
const MAX_CELLS_PER_TRIANGLE: u64 = 4096;

/// Grid cells along the scene's longest side, at most.
const MAX_CELLS_PER_AXIS: f32 = 256.0;

/// Every triangle a bake outlines, in world space, on a uniform grid: what a card may lie on.
#[derive(Debug, Clone)]
pub struct Ground {
    triangles: Vec<[Vec3; 3]>,
    min: Vec3,
    cell: f32,
    size: [u64; 3],
    /// (cell key, triangle), sorted.
    cells: Vec<(u64, u32)>,
    /// Triangles too big for the grid (tested by every query).
    big: Vec<u32>,
}

impl Ground {
    /// A grid over `triangles` (world space) with cells about `cell` wide (at least
    /// 1/256 of the scene's longest side, so that the grid stays small).
    ///
    /// Cost: one pass over the triangles, a sort of their cell entries (a few per triangle
    /// whose size is about a cell's or less).
    pub fn new(triangles: Vec<[Vec3; 3]>, cell: f32) -> Ground {
        let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for t in triangles.iter().filter(|t| t.iter().all(|p| p.is_finite())) {
            for p in t {
                min = min.min(*p);
                max = max.max(*p);
            }
        }
        let extent = (max - min).max_element();
        let cell = if extent.is_finite() && extent > 0.0 {
            cell.max(extent / MAX_CELLS_PER_AXIS)
        } else {
            1.0
        };
        let min = if min.is_finite() { min } else { Vec3::ZERO };
        let size = if extent.is_finite() {
            ((max - min) / cell).to_array().map(|e| e as u64 + 1)
        } else {
            [1; 3]
        };
        let mut ground = Ground {
            triangles: Vec::new(),
            min,
            cell,
            size,
            cells: Vec::new(),
            big: Vec::new(),
        };
        for (i, t) in triangles.iter().enumerate() {
            if !t.iter().all(|p| p.is_finite()) {
                continue;
            }
            let (lo, hi) = (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]));
            let (a, b) = (ground.cell_of(lo), ground.cell_of(hi));
            let count: u64 = (0..3).map(|k| b[k] - a[k] + 1).product();
            if count > MAX_CELLS_PER_TRIANGLE {
                ground.big.push(i as u32);
                continue;
            }
            for z in a[2]..=b[2] {
                for y in a[1]..=b[1] {
                    for x in a[0]..=b[0] {
                        ground.cells.push((ground.key([x, y, z]), i as u32));
                    }
                }
            }
        }
        ground.cells.sort_unstable();
        ground.triangles = triangles;
        ground
    }

    fn cell_of(&self, p: Vec3) -> [u64; 3] {
        let c = ((p - self.min) / self.cell).to_array();
        [0, 1, 2].map(|k| (c[k].max(0.0) as u64).min(self.size[k] - 1))
    }

    fn key(&self, [x, y, z]: [u64; 3]) -> u64 {
        (z * self.size[1] + y) * self.size[0] + x
    }

    /// Calls `f` with every triangle whose box may meet the box `lo`..`hi` (some more than
    /// once).
    fn near(&self, lo: Vec3, hi: Vec3, mut f: impl FnMut(u32) -> bool) -> bool {
        let (a, b) = (self.cell_of(lo), self.cell_of(hi));
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                for x in a[0]..=b[0] {
                    let key = self.key([x, y, z]);
                    let from = self.cells.partition_point(|e| e.0 < key);
                    for &(k, t) in &self.cells[from..] {
                        if k != key {
                            break;
                        }
                        if f(t) {
                            return true;
                        }
                    }
                }
            }
        }
        self.big.iter().any(|&t| f(t))
    }

    /// Whether point `p` of a card with unit normal `n` lies on a surface: a triangle of the
    /// ground (but those `own` names, the card's own) within `reach` of it, with `p` on its
    /// front side, and within 60 degrees of parallel to the card (see [`TILTED_COS`]). The
    /// cosine of the angle between them (of the most parallel such triangle), if any.
    pub fn lies_on(&self, p: Vec3, n: Vec3, reach: f32, own: &dyn Fn(u32) -> bool) -> Option<f32> {
        if !(reach > 0.0 && p.is_finite() && n.is_finite()) {
            return None;
        }
        let mut best: Option<f32> = None;
        self.near(p - Vec3::splat(reach), p + Vec3::splat(reach), |i| {
            if own(i) {
                return false;
            }
            let [a, b, c] = self.triangles[i as usize];
            let m = (b - a).cross(c - a).normalize_or_zero();
            let cos = m.dot(n).abs();
            if cos < TILTED_COS || best.is_some_and(|b| b >= cos) {
                return false;
            }
            let x = closest_on_triangle(p, [a, b, c]);
            if p.distance_squared(x) <= reach * reach && (p - x).dot(m) >= -reach * 1e-3 {
                best = Some(cos);
            }
            best.is_some_and(|b| b >= 1.0 - 1e-6) // none can be more parallel
        });
        best
    }
}

/// The point of triangle (a, b, c) nearest to `p` (Ericson, Real-Time Collision Detection,
/// 5.1.5); `a` for a degenerate triangle. Cost: a few dot products.
pub fn closest_on_triangle(p: Vec3, [a, b, c]: [Vec3; 3]) -> Vec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom == 0.0 || denom.is_nan() {
        return a; // degenerate
    }
    a + ab * (vb / denom) + ac * (vc / denom)
}

/// Which components of a welded surface are decals: cards (`cards`, per welded vertex) that
/// lie on the `ground` (see [`Ground::lies_on`]) at every sample, within `reach[c]` of it,
/// and nearly parallel to it on their area-weighted mean (see [`PARALLEL_COS`]).
/// `world` are the welded positions in world space; the ground's triangles `first..first +
/// triangles.len()` are this surface's own, in the same order (a card never lies on itself).
///
/// Cost: one pass over the triangles, then per card up to [`DECAL_SAMPLES`] x 4 queries of
/// the ground's grid, each testing the triangles in a cell or two.
pub fn decal_components(
    world: &[Vec3],
    triangles: &[[u32; 3]],
    cards: &[bool],
    components: &Components,
    reach: &[f32],
    ground: &Ground,
    first: u32,
) -> Vec<bool> {
    let mut decal = vec![false; components.count];
    if cards.is_empty() {
        return decal;
    }
    let mut of: Vec<Vec<u32>> = vec![Vec::new(); components.count];
    for (i, t) in triangles.iter().enumerate() {
        if cards.get(t[0] as usize) == Some(&true) && t[0] != t[1] {
            of[components.of[t[0] as usize] as usize].push(i as u32);
        }
    }
    for (c, ids) in of.iter().enumerate() {
        let r = reach.get(c).copied().unwrap_or(0.0);
        if ids.is_empty() || r.is_nan() || r <= 0.0 {
            continue;
        }
        let mine = |i: u32| {
            i.checked_sub(first)
                .and_then(|j| triangles.get(j as usize))
                .is_some_and(|t| components.of[t[0] as usize] as usize == c)
        };
        let step = ids.len().div_ceil(DECAL_SAMPLES).max(1);
        // The area-weighted sum of the cosines to the surface, and the area.
        let (mut cos, mut area) = (0.0f64, 0.0f64);
        let all = ids.iter().step_by(step).all(|&i| {
            let [a, b, cc] = triangles[i as usize].map(|v| world[v as usize]);
            let n = (b - a).cross(cc - a);
            let len = n.length();
            if !(len > 0.0 && len.is_finite()) {
                return true; // degenerate: nothing to test
            }
            let n = n / len;
            let centre = (a + b + cc) / 3.0;
            [centre, a, b, cc].iter().all(|&q| {
                let Some(c) = ground.lies_on(q + (centre - q) * 0.05, n, r, &mine) else {
                    return false;
                };
                cos += f64::from(c * len);
                area += f64::from(len);
                true
            })
        });
        decal[c] = all && area > 0.0 && cos >= f64::from(PARALLEL_COS) * area;
    }
    decal
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad(z: f32, half: f32) -> [[Vec3; 3]; 2] {
        let p = |x: f32, y: f32| Vec3::new(x * half, y * half, z);
        [
            [p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0)],
            [p(-1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)],
        ]
    }

    #[test]
    fn a_point_lies_on_a_parallel_surface_facing_it_within_reach() {
        let ground = Ground::new(quad(0.0, 2.0).to_vec(), 0.1);
        let none = |_: u32| false;
        let on = |p: Vec3, n: Vec3| ground.lies_on(p, n, 0.1, &none);
        let up = Vec3::Z;
        assert_eq!(on(Vec3::new(0.5, 0.5, 0.05), up), Some(1.0));
        assert_eq!(on(Vec3::new(0.5, 0.5, 0.0), up), Some(1.0), "on it");
        assert_eq!(on(Vec3::new(0.5, 0.5, 0.5), up), None, "too far");
        assert_eq!(on(Vec3::new(3.0, 0.5, 0.05), up), None, "beside it");
        assert_eq!(
            on(Vec3::new(0.5, 0.5, -0.05), up),
            None,
            "under it, facing away from it"
        );
        // Tilted by 45 degrees: lies on it (the card's mean decides); by 70, not.
        let tilted = |deg: f32| Vec3::new(deg.to_radians().sin(), 0.0, deg.to_radians().cos());
        let c = on(Vec3::new(0.5, 0.5, 0.02), tilted(45.0)).unwrap();
        assert!((c - 45f32.to_radians().cos()).abs() < 1e-5, "{c}");
        assert_eq!(on(Vec3::new(0.5, 0.5, 0.02), tilted(70.0)), None);
        assert_eq!(
            ground.lies_on(Vec3::new(0.5, 0.5, 0.05), up, 0.1, &|_| true),
            None,
            "own"
        );
    }
}
