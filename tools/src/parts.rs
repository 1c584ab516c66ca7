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
/// Cost: per part, a grid of its triangles, about a cell per triangle and none narrower than
/// `limit[c]` (two passes over the triangles; 4 bytes per cell and per triangle and cell it
/// touches), then up to [`THICKNESS_SAMPLES`] rays
/// along the normal and, for the samples thinner than the limit, six more in the surface's
/// plane, each no longer than the limit, so that each tests only the triangles of the few
/// cells its segment touches: O(triangles) in all, parallel over parts.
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

/// Cells per axis at most (a part's grid uses coarser cells beyond: rays then test more
/// triangles per cell, never fewer than they need).
const MAX_CELLS_PER_AXIS: usize = 256;
/// A triangle that spans more cells than this goes to a list every ray tests.
const MAX_CELLS_PER_TRIANGLE: usize = 27;

/// A part's triangles binned in a dense uniform grid (cell lists in one array, no hashing):
/// about one cell per triangle and no cell narrower than a ray is long, so that building it
/// is two cheap passes over the triangles and a ray tests the few triangles of the cells its
/// segment's box touches.
struct Grid<'a> {
    corner: &'a dyn Fn(usize) -> [Vec3; 3],
    origin: Vec3,
    cell: f32,
    dims: [usize; 3],
    /// `start[c]..start[c + 1]` indexes cell c's triangles in `entries`.
    start: Vec<u32>,
    entries: Vec<u32>,
    big: Vec<u32>,
}

impl<'a> Grid<'a> {
    fn new(
        corner: &'a dyn Fn(usize) -> [Vec3; 3],
        count: usize,
        lo: Vec3,
        hi: Vec3,
        reach: f32,
    ) -> Self {
        let extent = hi - lo;
        let longest = extent.max_element().max(f32::MIN_POSITIVE);
        // The cell whose volume is the box's share per triangle (a flat part's box is thickened
        // to a 256th of its size, so that a sheet does not ask for tiny cells).
        let floor = longest / MAX_CELLS_PER_AXIS as f32;
        let volume = extent.max(Vec3::splat(floor));
        let per_triangle = (volume.x * volume.y * volume.z / count.max(1) as f32).cbrt();
        let cell = reach.max(per_triangle).max(floor);
        let dims = (extent / cell)
            .floor()
            .to_array()
            .map(|d| (d as usize + 1).min(MAX_CELLS_PER_AXIS + 1));
        let mut grid = Grid {
            corner,
            origin: lo,
            cell,
            dims,
            start: Vec::new(),
            entries: Vec::new(),
            big: Vec::new(),
        };
        // Two passes: count each cell's triangles, then fill the lists in triangle order (the
        // cell range of a triangle is worked out again rather than kept: 48 bytes a triangle).
        let cells = dims[0] * dims[1] * dims[2];
        let range = |grid: &Grid, i: usize| -> Option<([usize; 3], [usize; 3])> {
            let t = corner(i);
            let (a, b) = (
                grid.key(t[0].min(t[1]).min(t[2])),
                grid.key(t[0].max(t[1]).max(t[2])),
            );
            let span: usize = (0..3).map(|k| b[k] - a[k] + 1).product();
            (span <= MAX_CELLS_PER_TRIANGLE).then_some((a, b))
        };
        let mut start = vec![0u32; cells + 1];
        let mut big = Vec::new();
        for i in 0..count {
            match range(&grid, i) {
                Some((a, b)) => grid.each_cell(a, b, |c| start[c + 1] += 1),
                None => big.push(i as u32),
            }
        }
        for c in 0..cells {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut entries = vec![0u32; start[cells] as usize];
        for i in 0..count {
            if let Some((a, b)) = range(&grid, i) {
                grid.each_cell(a, b, |c| {
                    entries[fill[c] as usize] = i as u32;
                    fill[c] += 1;
                });
            }
        }
        grid.big = big;
        grid.start = start;
        grid.entries = entries;
        grid
    }

    /// The cell of `p`, clamped to the grid.
    fn key(&self, p: Vec3) -> [usize; 3] {
        let k = ((p - self.origin) / self.cell).floor().to_array();
        [0, 1, 2].map(|a| (k[a].max(0.0) as usize).min(self.dims[a] - 1))
    }

    fn each_cell(&self, a: [usize; 3], b: [usize; 3], mut f: impl FnMut(usize)) {
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                for x in a[0]..=b[0] {
                    f((z * self.dims[1] + y) * self.dims[0] + x);
                }
            }
        }
    }

    /// The nearest hit along `dir` from `origin` within `reach` (ignoring triangle `skip`),
    /// or `reach` when there is none that near.
    fn cast(&self, origin: Vec3, dir: Vec3, reach: f32, skip: usize, eps: f32) -> f32 {
        let mut best = reach;
        let mut test = |i: u32| {
            if i as usize != skip
                && let Some(d) = hit(origin, dir, (self.corner)(i as usize), eps)
                && d < best
            {
                best = d;
            }
        };
        self.big.iter().copied().for_each(&mut test);
        let end = origin + dir * reach;
        let (a, b) = (self.key(origin.min(end)), self.key(origin.max(end)));
        self.each_cell(a, b, |c| {
            let range = self.start[c] as usize..self.start[c + 1] as usize;
            self.entries[range].iter().copied().for_each(&mut test);
        });
        best
    }
}

/// The size of one part (`count` triangles, `corner(i)` the world positions of triangle i),
/// measured up to `cap`; see the module doc.
fn part_size(corner: &dyn Fn(usize) -> [Vec3; 3], count: usize, cap: f32) -> Option<Size> {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for i in 0..count {
        for p in corner(i) {
            lo = lo.min(p);
            hi = hi.max(p);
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
    let grid = Grid::new(corner, count, lo, hi, cap);
    let step = count.div_ceil(THICKNESS_SAMPLES).max(1);
    // (normal thickness, thickness across, weight) per sampled triangle; `cap` = not thinner.
    let mut samples: Vec<(f32, f32, f32)> = Vec::with_capacity(THICKNESS_SAMPLES);
    for i in (0..count).step_by(step) {
        let t = corner(i);
        let n = (t[1] - t[0]).cross(t[2] - t[0]);
        let area = n.length();
        if !(area > 0.0 && area.is_finite()) {
            continue;
        }
        let inward = -n / area;
        let origin = (t[0] + t[1] + t[2]) / 3.0;
        let through = grid.cast(origin, inward, cap, i, eps);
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
                    (grid.cast(mid, d, cap, usize::MAX, eps)
                        + grid.cast(mid, -d, cap, usize::MAX, eps))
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
        let p: Vec<Vec3> = (0..8)
            .map(|i| {
                c + h * Vec3::new(
                    if i & 1 == 0 { -1.0 } else { 1.0 },
                    if i & 2 == 0 { -1.0 } else { 1.0 },
                    if i & 4 == 0 { -1.0 } else { 1.0 },
                )
            })
            .collect();
        let t = [
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        t.iter().map(|t| t.map(|i| p[i])).collect()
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
