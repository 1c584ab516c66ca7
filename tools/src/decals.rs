//! Decals: cards that lie on another surface (a label on a floor, a face plate or the eyes on
//! a head, a sticker): within about the line's width of it, nearly parallel, over their whole
//! area. A card's rim (the line along its open edges, see `cards`) lies in the card's plane:
//! on a decal it would be drawn on the surface below, where the original has no depth step,
//! so decals get none. Their layer behind them stays (hidden under the surface).

use crate::parts::{Components, hit};
use glam::Vec3;

/// A surface lies under a card only where the two are this close to parallel: the cosine of
/// the angle between their normals (20 degrees).
pub const PARALLEL_COS: f32 = 0.94;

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
    /// ground (but those `own` names, the card's own) within `reach` of it along the normal,
    /// nearly parallel to the card (see [`PARALLEL_COS`]) and facing it (a surface behind the
    /// card facing the way it faces, or one in front of it facing back).
    pub fn lies_on(&self, p: Vec3, n: Vec3, reach: f32, own: &dyn Fn(u32) -> bool) -> bool {
        if !(reach > 0.0 && p.is_finite() && n.is_finite()) {
            return false;
        }
        let (from, to) = (p - n * reach, p + n * reach);
        self.near(from.min(to), from.max(to), |i| {
            if own(i) {
                return false;
            }
            let t = self.triangles[i as usize];
            let Some(along) = hit(from, n, t, 0.0).filter(|&d| d <= 2.0 * reach) else {
                return false;
            };
            let m = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
            let cos = m.dot(n);
            // Signed distance of the surface from the card along its normal.
            let side = along - reach;
            cos.abs() >= PARALLEL_COS && side * cos <= reach * 1e-3
        })
    }
}

/// Which components of a welded surface are decals: cards (`cards`, per welded vertex) that
/// lie on the `ground` (see [`Ground::lies_on`]) at every sample, within `reach[c]` of it.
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
        let mut tested = 0;
        let all = ids.iter().step_by(step).all(|&i| {
            let [a, b, cc] = triangles[i as usize].map(|v| world[v as usize]);
            let n = (b - a).cross(cc - a);
            let len = n.length();
            if !(len > 0.0 && len.is_finite()) {
                return true; // degenerate: nothing to test
            }
            let n = n / len;
            let centre = (a + b + cc) / 3.0;
            tested += 1;
            [centre, a, b, cc]
                .iter()
                .all(|&q| ground.lies_on(q + (centre - q) * 0.05, n, r, &mine))
        });
        decal[c] = all && tested > 0;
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
        let up = Vec3::Z;
        assert!(ground.lies_on(Vec3::new(0.5, 0.5, 0.05), up, 0.1, &none));
        assert!(
            ground.lies_on(Vec3::new(0.5, 0.5, 0.0), up, 0.1, &none),
            "on it"
        );
        assert!(
            !ground.lies_on(Vec3::new(0.5, 0.5, 0.5), up, 0.1, &none),
            "too far"
        );
        assert!(
            !ground.lies_on(Vec3::new(3.0, 0.5, 0.05), up, 0.1, &none),
            "beside it"
        );
        assert!(
            !ground.lies_on(Vec3::new(0.5, 0.5, -0.05), up, 0.1, &none),
            "under it, facing away from it"
        );
        let tilted = Vec3::new(0.5, 0.0, 1.0).normalize();
        assert!(!ground.lies_on(Vec3::new(0.5, 0.5, 0.05), tilted, 0.1, &none));
        assert!(
            !ground.lies_on(Vec3::new(0.5, 0.5, 0.05), up, 0.1, &|_| true),
            "own"
        );
    }
}
