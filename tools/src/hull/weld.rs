//! Pass 2, weld: one vertex per distinct position across all primitives of a mesh, so that the
//! hull has no cracks where the body splits vertices (hard edges, UV seams, part boundaries).

use glam::Vec3;
use rayon::prelude::*;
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
/// Exact (bitwise, -0 equal to +0) when `epsilon` is 0: vertices with equal positions are
/// found on hash tables, one per shard of the positions' hashes, the shards in parallel (what
/// meshoptimizer's vertex remap does on one table; it took a tenth of a million-triangle
/// bake, on one core); else greedy near welding into the first position within `epsilon`, on
/// a hash grid of `epsilon`-sized cells (27 cells checked per vertex; O(n) for sane inputs).
/// Either way welded ids are numbered in order of first use by the triangles.
/// `positions` has its negative zeros made positive.
pub fn weld(positions: &mut [Vec3], triangles: &mut [[u32; 3]], epsilon: f32) -> Welded {
    positions
        .par_iter_mut()
        .with_min_len(1 << 14)
        .for_each(|p| *p += Vec3::ZERO); // -0 + 0 = +0: equal positions have equal bits
    // Per body vertex, a representative of its class: the vertices welded together.
    let class: Vec<u32> = if epsilon > 0.0 {
        near_remap(positions, triangles.as_flattened(), epsilon).1
    } else {
        equal_positions(positions)
    };
    let mut id_of = vec![u32::MAX; positions.len()];
    let mut remap = vec![u32::MAX; positions.len()];
    // At most one welded vertex per body vertex (capacity no vertex uses is never touched).
    let mut welded = Vec::with_capacity(positions.len());
    let mut first_source = Vec::with_capacity(positions.len());
    for t in triangles.iter_mut() {
        for i in t.iter_mut() {
            let c = class[*i as usize] as usize;
            let mut id = id_of[c];
            if id == u32::MAX {
                id = welded.len() as u32;
                id_of[c] = id;
                first_source.push(*i);
                welded.push(positions[*i as usize]);
            }
            remap[*i as usize] = id;
            *i = id;
        }
    }
    welded.shrink_to_fit();
    first_source.shrink_to_fit();
    Welded {
        positions: welded,
        first_source,
        remap,
    }
}

/// Per vertex, the first vertex with the same position bits (itself when it is the first).
///
/// Cost: one hash per vertex per shard (a shard per thread) and one table insert per vertex;
/// the shards in parallel. The result does not depend on the number of shards: each shard
/// scans the vertices in order, so the first of a position is its representative.
fn equal_positions(positions: &[Vec3]) -> Vec<u32> {
    let bits = |v: usize| positions[v].to_array().map(f32::to_bits);
    let hash = |b: [u32; 3]| {
        let h = b[0].wrapping_mul(0x9E37_79B1)
            ^ b[1].wrapping_mul(0x85EB_CA77)
            ^ b[2].wrapping_mul(0xC2B2_AE3D);
        h ^ (h >> 15)
    };
    let shards = rayon::current_num_threads().clamp(1, 64) as u32;
    let duplicates: Vec<(u32, u32)> = (0..shards)
        .into_par_iter()
        .flat_map_iter(|shard| {
            // Open addressing: a vertex id per slot, at most half full.
            let capacity = (2 * positions.len() / shards as usize + 16).next_power_of_two();
            let mut table = vec![u32::MAX; capacity];
            let mut filled = 0usize;
            let mut found = Vec::new();
            for v in 0..positions.len() {
                let b = bits(v);
                let h = hash(b);
                if h % shards != shard {
                    continue;
                }
                if 2 * (filled + 1) > table.len() {
                    table = grown(&table, |u| hash(bits(u as usize)) / shards);
                }
                let mask = table.len() - 1;
                let mut slot = (h / shards) as usize & mask;
                loop {
                    let u = table[slot];
                    if u == u32::MAX {
                        table[slot] = v as u32;
                        filled += 1;
                        break;
                    }
                    if bits(u as usize) == b {
                        found.push((v as u32, u));
                        break;
                    }
                    slot = (slot + 1) & mask;
                }
            }
            found
        })
        .collect();
    let mut first: Vec<u32> = (0..positions.len() as u32).collect();
    for (v, u) in duplicates {
        first[v as usize] = u;
    }
    first
}

/// `table` (open addressing, vertex ids, `u32::MAX` empty) rehashed into twice the slots, by
/// each id's `slot_hash`.
fn grown(table: &[u32], slot_hash: impl Fn(u32) -> u32) -> Vec<u32> {
    let mut bigger = vec![u32::MAX; table.len() * 2];
    let mask = bigger.len() - 1;
    for &u in table.iter().filter(|&&u| u != u32::MAX) {
        let mut slot = slot_hash(u) as usize & mask;
        while bigger[slot] != u32::MAX {
            slot = (slot + 1) & mask;
        }
        bigger[slot] = u;
    }
    bigger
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

/// Internal double walls of a welded surface: the pairs of triangles on the same three welded
/// vertices with opposite windings (two parts whose touching caps coincide, like the segments
/// of a limb or a trunk modelled as separate closed tubes), where the surface goes on past the
/// pair's outline on both sides. Such a wall is inside the solid: its hull would be a flat
/// brim around the seam (the two caps' directions cancel at their centre, their rims follow
/// the sides), so it is left out of the hull. A two-sided card made of a face and its copy
/// turned over is not one: its outline is open.
///
/// Cost: a counting sort of the triangles by their lowest vertex (O(triangles + vertices));
/// where some set repeats, hash maps of edge uses.
pub fn internal_walls(triangles: &[[u32; 3]]) -> Vec<bool> {
    let (mut paired, any) = opposite_pairs(triangles);
    if any {
        keep_closed_walls(triangles, &mut paired);
    }
    paired
}

/// Per triangle, whether it is one of a pair on the same three vertices with opposite
/// windings; and whether there is any such pair.
///
/// Triangles on one vertex set share their lowest vertex, so they are bucketed by it (a
/// counting sort, in index order) and only the few triangles of each bucket are compared: two
/// passes over the triangles and one over the vertices, where a sort of all the triangles
/// took a quarter of a million-triangle bake.
fn opposite_pairs(triangles: &[[u32; 3]]) -> (Vec<bool>, bool) {
    let usable = |t: &[u32; 3]| t[0] != t[1] && t[1] != t[2] && t[0] != t[2];
    let lowest = |t: &[u32; 3]| t[0].min(t[1]).min(t[2]) as usize;
    let mut paired = vec![false; triangles.len()];
    let Some(top) = triangles.iter().filter(|t| usable(t)).map(lowest).max() else {
        return (paired, false);
    };
    // ends[v]: after the scatter, where the bucket of lowest vertex v ends (it starts where
    // the bucket of v - 1 ends).
    let mut ends = vec![0u32; top + 2];
    for t in triangles.iter().filter(|t| usable(t)) {
        ends[lowest(t) + 1] += 1;
    }
    for v in 1..ends.len() {
        ends[v] += ends[v - 1];
    }
    let mut order = vec![0u32; ends[top + 1] as usize];
    for (i, t) in triangles.iter().enumerate().filter(|(_, t)| usable(t)) {
        let slot = &mut ends[lowest(t)];
        order[*slot as usize] = i as u32;
        *slot += 1;
    }
    // Buckets in parallel, in runs of lowest vertices; the pairs (few) are marked after.
    let starts = |v: usize| if v == 0 { 0 } else { ends[v - 1] as usize };
    let pairs: Vec<u32> = (0..top + 1)
        .into_par_iter()
        .with_min_len(1 << 14)
        .fold(
            || (Vec::new(), Vec::new()),
            |(mut pairs, mut scratch), v| {
                let members = &order[starts(v)..ends[v] as usize];
                if members.len() > 1 {
                    pair_in_bucket(triangles, v as u32, members, &mut scratch, &mut pairs);
                }
                (pairs, scratch)
            },
        )
        .map(|(pairs, _)| pairs)
        .reduce(Vec::new, |mut a, b| {
            a.extend(b);
            a
        });
    for &i in &pairs {
        paired[i as usize] = true;
    }
    (paired, !pairs.is_empty())
}

/// The opposite pairs among the triangles `members` (in index order) whose lowest vertex is
/// `v`, pushed onto `pairs`.
fn pair_in_bucket(
    triangles: &[[u32; 3]],
    v: u32,
    members: &[u32],
    scratch: &mut Vec<([u32; 2], bool, u32)>,
    pairs: &mut Vec<u32>,
) {
    // Each triangle's other two vertices in winding order after v: its vertex set is v and
    // them sorted, its winding whether they come sorted.
    scratch.clear();
    scratch.extend(members.iter().map(|&i| {
        let t = triangles[i as usize];
        let (b, c) = if t[0] == v {
            (t[1], t[2])
        } else if t[1] == v {
            (t[2], t[0])
        } else {
            (t[0], t[1])
        };
        ([b.min(c), b.max(c)], b < c, i)
    }));
    // Most buckets are small and hold no vertex set twice: say so without sorting.
    let repeats = scratch.len() > 16
        || scratch
            .iter()
            .enumerate()
            .any(|(k, a)| scratch[k + 1..].iter().any(|b| b.0 == a.0));
    if !repeats {
        return;
    }
    // Sorted by vertex set, then winding, then index: each run of one set holds its
    // triangles of one winding, then of the other, each in index order.
    scratch.sort_unstable();
    for run in scratch.chunk_by(|a, b| a.0 == b.0).filter(|r| r.len() > 1) {
        // `false` sorts first: the down-wound triangles, then the up-wound ones, paired in
        // index order.
        let split = run.partition_point(|k| !k.1);
        let (down, up) = run.split_at(split);
        for (a, b) in up.iter().zip(down) {
            pairs.extend([a.2, b.2]);
        }
    }
}

/// Keep marked only the pairs of `paired` that make up a wall whose outline carries the
/// surface on both sides.
fn keep_closed_walls(triangles: &[[u32; 3]], paired: &mut [bool]) {
    // Edge uses by the other (unpaired) triangles: a pair's edge that no such triangle uses
    // on both sides is an open edge of a flipped copy, not the seam of a wall.
    let edge = |a: u32, b: u32| (a.min(b), a.max(b));
    let mut others: HashMap<(u32, u32), u32> = HashMap::new();
    let mut pair_edges: HashMap<(u32, u32), u32> = HashMap::new();
    for (i, t) in triangles.iter().enumerate() {
        let map = if paired[i] {
            &mut pair_edges
        } else {
            &mut others
        };
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            *map.entry(edge(a, b)).or_default() += 1;
        }
    }
    // A wall's outline: its edges that no other pair shares (each pair uses an edge twice).
    // Every such edge must carry the surface on both sides (two other triangles), or the
    // pairs are kept. Walls are decided as a whole, joined by the edges their pairs share.
    let mut parent: Vec<u32> = (0..triangles.len() as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    let mut first_on: HashMap<(u32, u32), u32> = HashMap::new();
    for (i, t) in triangles.iter().enumerate().filter(|(i, _)| paired[*i]) {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            match first_on.get(&edge(a, b)) {
                Some(&j) => {
                    let (x, y) = (find(&mut parent, i as u32), find(&mut parent, j));
                    parent[x.max(y) as usize] = x.min(y);
                }
                None => {
                    first_on.insert(edge(a, b), i as u32);
                }
            }
        }
    }
    let mut closed: HashMap<u32, bool> = HashMap::new();
    for (i, t) in triangles.iter().enumerate().filter(|(i, _)| paired[*i]) {
        let root = find(&mut parent, i as u32);
        let ok = closed.entry(root).or_insert(true);
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            let e = edge(a, b);
            if pair_edges.get(&e) == Some(&2) && others.get(&e).copied().unwrap_or(0) < 2 {
                *ok = false;
            }
        }
    }
    for (i, p) in paired.iter_mut().enumerate() {
        if *p {
            let root = find(&mut parent, i as u32);
            *p = closed.get(&root).copied().unwrap_or(false);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touching_caps_are_internal_walls_and_flipped_cards_are_not() {
        // Two square tubes (no ends) stacked, joined by two caps on the same four vertices
        // (0..4 the shared ring), back to back: a wall.
        let ring = |base: u32| [base, base + 1, base + 2, base + 3];
        let (lo, mid, hi) = (ring(4), ring(0), ring(8));
        let mut tris = Vec::new();
        for (a, b) in [(lo, mid), (mid, hi)] {
            for k in 0..4 {
                let (p, q) = (a[k], a[(k + 1) % 4]);
                let (r, t) = (b[k], b[(k + 1) % 4]);
                tris.extend([[p, q, t], [p, t, r]]);
            }
        }
        let caps = tris.len();
        tris.extend([[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]]);
        let walls = internal_walls(&tris);
        assert_eq!(walls.iter().filter(|&&w| w).count(), 4);
        assert!(walls[caps..].iter().all(|&w| w));
        // A quad and its copy turned over, alone: a two-sided card, kept.
        let card = [[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]];
        assert!(internal_walls(&card).iter().all(|&w| !w));
    }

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
