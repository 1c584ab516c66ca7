//! Cards: open connected parts of a surface that are not the outside of a solid: sheets whose
//! faces mostly face one way (leaves, walls, single quads), and cavities whose faces face
//! inward (a room). Seen from behind they show nothing, so an inverted hull (which is seen
//! exactly from behind) would draw black walls there. A card's hull goes behind it instead,
//! winding kept (hidden by the card from the front, culled from behind), with a rim along its
//! open edges in its own plane, facing like it, which shows from the front at any angle.

use glam::Vec3;

/// A component is a card when the length of its summed vector area is more than this share
/// of its area (a closed solid sums to 0, a flat card to 1, a box without a lid to 0.2).
pub const CARD_RATIO: f32 = 0.5;

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let up = parent[parent[x as usize] as usize];
        parent[x as usize] = up;
        x = up;
    }
    x
}

/// For each welded vertex, whether it belongs to a card component of `triangles`. Only
/// components with a vertex in `open` (vertices on a boundary) can be cards. An open component
/// is a card when its summed vector area is long (a sheet), or when it encloses negative
/// volume (faces turned inward), measured from the centre of its boundary, where the surface
/// that would close it lies.
///
/// Cost: one union-find pass over the triangles (near-linear), one over the vertices.
pub fn card_vertices(positions: &[Vec3], triangles: &[[u32; 3]], open: &[u32]) -> Vec<bool> {
    let n = positions.len();
    let mut parent: Vec<u32> = (0..n as u32).collect();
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
    // The centre of each component's boundary (f64: sums of many positions).
    let mut centre = vec![(glam::DVec3::ZERO, 0u32); n];
    for &v in open {
        let root = find(&mut parent, v) as usize;
        centre[root].0 += positions[v as usize].as_dvec3();
        centre[root].1 += 1;
    }
    let mut vector_area = vec![Vec3::ZERO; n];
    let mut area = vec![0.0f32; n];
    let mut volume = vec![0.0f64; n];
    for t in triangles {
        let root = find(&mut parent, t[0]) as usize;
        if centre[root].1 == 0 {
            continue; // closed: a solid
        }
        let origin = centre[root].0 / centre[root].1 as f64;
        let [a, b, c] = t.map(|i| positions[i as usize].as_dvec3() - origin);
        let cross = (b - a).cross(c - a).as_vec3();
        if cross.is_finite() {
            vector_area[root] += cross;
            area[root] += cross.length();
            volume[root] += a.dot(b.cross(c));
        }
    }
    (0..n as u32)
        .map(|v| {
            let root = find(&mut parent, v) as usize;
            area[root] > 0.0
                && (vector_area[root].length() > CARD_RATIO * area[root] || volume[root] < 0.0)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube's faces without its top (+z), facing `outward` or inward.
    fn lidless_box(outward: bool) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
            .collect();
        let mut t = vec![
            [0, 2, 1],
            [1, 2, 3],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        if !outward {
            for tri in &mut t {
                tri.swap(1, 2);
            }
        }
        (p, t)
    }

    #[test]
    fn a_lidless_box_is_a_solid_and_a_room_is_a_card() {
        let open = [4, 5, 6, 7];
        let (p, t) = lidless_box(true);
        assert!(
            card_vertices(&p, &t, &open).iter().all(|c| !c),
            "box seen from outside"
        );
        let (p, t) = lidless_box(false);
        assert!(
            card_vertices(&p, &t, &open).iter().all(|&c| c),
            "room seen from inside"
        );
    }

    #[test]
    fn quads_are_cards_and_solids_are_not() {
        // A quad (4 vertices) and, apart from it, a closed tetrahedron (4 more).
        let p = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::Y,
            Vec3::new(5.0, 0.0, 0.0),
            Vec3::new(6.0, 0.0, 0.0),
            Vec3::new(5.0, 1.0, 0.0),
            Vec3::new(5.0, 0.0, 1.0),
        ];
        let t = [
            [0, 1, 2],
            [0, 2, 3],
            [4, 6, 5],
            [4, 5, 7],
            [5, 6, 7],
            [4, 7, 6],
        ];
        let cards = card_vertices(&p, &t, &[0, 1, 2, 3]);
        assert_eq!(
            cards,
            vec![true, true, true, true, false, false, false, false]
        );
    }
}
