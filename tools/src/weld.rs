//! Pass 2, weld: one vertex per distinct position across all primitives of a mesh, so that the
//! hull has no cracks where the body splits vertices (hard edges, UV seams, part boundaries).

use glam::Vec3;
use std::collections::HashMap;

/// The welded vertices of one surface.
#[derive(Debug, Clone, Default)]
pub struct Welded {
    /// One position per welded vertex, numbered in order of first use by the triangles.
    pub positions: Vec<Vec3>,
    /// For each welded vertex, the first body vertex (in triangle order) welded into it.
    pub first_source: Vec<u32>,
    /// Body vertex -> welded id (`u32::MAX` for vertices no triangle uses).
    pub remap: Vec<u32>,
}

/// Weld the surface `positions`/`triangles` by position, rewriting `triangles` to welded ids.
///
/// Exact (bitwise, -0 equal to +0) when `epsilon` is 0, using meshoptimizer's vertex remap (a
/// hash table, O(n)); else greedy near welding into the first position within `epsilon`, on a
/// hash grid of `epsilon`-sized cells (27 cells checked per vertex; O(n) for sane inputs).
/// `positions` has its negative zeros made positive.
pub fn weld(positions: &mut [Vec3], triangles: &mut [[u32; 3]], epsilon: f32) -> Welded {
    for p in positions.iter_mut() {
        *p += Vec3::ZERO; // -0 + 0 = +0: meshoptimizer compares bits
    }
    let indices = triangles.as_flattened();
    let (unique, remap) = if epsilon > 0.0 {
        near_remap(positions, indices, epsilon)
    } else {
        meshopt::generate_vertex_remap(positions, Some(indices))
    };
    let mut welded = vec![Vec3::ZERO; unique];
    let mut first_source = vec![u32::MAX; unique];
    for t in triangles.iter_mut() {
        for i in t.iter_mut() {
            let id = remap[*i as usize];
            if first_source[id as usize] == u32::MAX {
                first_source[id as usize] = *i;
                welded[id as usize] = positions[*i as usize];
            }
            *i = id;
        }
    }
    Welded {
        positions: welded,
        first_source,
        remap,
    }
}

fn near_remap(positions: &[Vec3], indices: &[u32], epsilon: f32) -> (usize, Vec<u32>) {
    let cell = |p: Vec3| (p / epsilon).floor().as_i64vec3().to_array();
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    let mut representative: Vec<Vec3> = Vec::new();
    let mut remap = vec![u32::MAX; positions.len()];
    let eps2 = epsilon * epsilon;
    for &v in indices {
        if remap[v as usize] != u32::MAX {
            continue;
        }
        let p = positions[v as usize];
        let [cx, cy, cz] = cell(p);
        let mut found: Option<u32> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    // Lowest id wins, so the result does not depend on hash order.
                    for &id in grid.get(&[cx + dx, cy + dy, cz + dz]).into_iter().flatten() {
                        if (p - representative[id as usize]).length_squared() <= eps2
                            && found.is_none_or(|f| id < f)
                        {
                            found = Some(id);
                        }
                    }
                }
            }
        }
        let id = found.unwrap_or_else(|| {
            let id = representative.len() as u32;
            representative.push(p);
            grid.entry([cx, cy, cz]).or_default().push(id);
            id
        });
        remap[v as usize] = id;
    }
    (representative.len(), remap)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f32, y: f32, z: f32) -> Vec3 {
        Vec3::new(x, y, z)
    }

    #[test]
    fn welds_split_vertices() {
        // A quad as two triangles that share an edge by position only (one with a -0).
        let mut p = vec![
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(1.0, 1.0, 0.0),
            v(-0.0, 0.0, 0.0),
            v(1.0, 1.0, 0.0),
            v(0.0, 1.0, 0.0),
        ];
        let mut t = vec![[0, 1, 2], [3, 4, 5]];
        let w = weld(&mut p, &mut t, 0.0);
        assert_eq!(w.positions.len(), 4);
        assert_eq!(t, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(w.first_source, vec![0, 1, 2, 5]);
        assert_eq!(w.remap, vec![0, 1, 2, 0, 2, 3]);
    }

    #[test]
    fn near_weld_merges_within_epsilon_only() {
        let p = vec![
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(0.0005, 0.0, 0.0),
            v(1.0, 0.0, 0.01),
            v(0.0, 1.0, 0.0),
        ];
        let t = vec![[0, 1, 2], [3, 4, 5]];
        assert_eq!(weld(&mut p.clone(), &mut t.clone(), 0.0).positions.len(), 5);
        let mut tn = t.clone();
        let near = weld(&mut p.clone(), &mut tn, 0.001);
        assert_eq!(near.positions.len(), 4, "{:?}", near.positions);
        assert_eq!(tn[1], [0, 3, 2]);
    }
}
