//! Cards: open connected parts of a surface that are not the outside of a solid: sheets whose
//! faces mostly face one way (leaves, walls, single quads), and cavities whose faces face
//! inward (a room). Seen from behind they show nothing, so an inverted hull (which is seen
//! exactly from behind) would draw black walls there. A card's hull goes behind it instead,
//! winding kept (hidden by the card from the front, culled from behind), with a rim along its
//! open edges in its own plane, facing like it, which shows from the front at any angle.

use crate::hull::parts::Components;
use glam::{DMat3, DVec3, Vec3};

/// A component is a card only when the length of its summed vector area (the mean cosine of
/// its face normals to their mean) is more than this share of its area (a closed solid sums
/// to 0, a flat card to 1, a box without a lid to 0.2).
pub const CARD_RATIO: f32 = 0.5;

/// ... and when its normals spread less than this around their mean in every direction: the
/// smaller eigenvalue of the area-weighted mean of (n . t)^2 over tangent directions t of the
/// mean normal (0 for a flat or singly curved sheet, such as a quad, a leaf folded along its
/// vein or a bent hair card; 1/3 for a hemisphere; 0.16 for a spherical cap 50 degrees
/// across). A doubly curved open shell (a dome, a lid with its knob) is the outside of a
/// solid, not a card. 0.1 is an RMS spread of about 18 degrees in the flatter direction.
pub const CARD_SPREAD: f64 = 0.1;

/// The smaller spread of area-weighted unit normals around their mean direction: the smaller
/// eigenvalue of the 2x2 block of `second` (the sum of a n n^T) in the plane normal to `mean`,
/// divided by `area`.
fn spread(mean: DVec3, second: DMat3, area: f64) -> f64 {
    let n = mean.normalize_or_zero();
    if n == DVec3::ZERO || area.is_nan() || area <= 0.0 {
        return 0.0;
    }
    let t1 = n.any_orthonormal_vector();
    let t2 = n.cross(t1);
    let q = |a: DVec3, b: DVec3| a.dot(second * b) / area;
    let (a, b, c) = (q(t1, t1), q(t1, t2), q(t2, t2));
    let half = (a + c) / 2.0;
    half - (((a - c) / 2.0).powi(2) + b * b).sqrt()
}

/// For each welded vertex, whether it belongs to a card component of `triangles`. Only
/// components with a vertex in `open` (vertices on a boundary) can be cards. An open component
/// is a card when it is a nearly flat sheet (its summed vector area is long and its normals
/// spread little in at least one direction, see [`CARD_RATIO`] and [`CARD_SPREAD`]), or when
/// it encloses negative volume (faces turned inward, a room), measured from the centre of its
/// boundary, where the surface that would close it lies.
///
/// Cost: one pass over the triangles, one over the vertices.
pub fn card_vertices(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    open: &[u32],
    parts: &Components,
) -> Vec<bool> {
    let n = parts.count;
    // The centre of each component's boundary (f64: sums of many positions).
    let mut centre = vec![(DVec3::ZERO, 0u32); n];
    for &v in open {
        let c = parts.of[v as usize] as usize;
        centre[c].0 += positions[v as usize].as_dvec3();
        centre[c].1 += 1;
    }
    let mut vector_area = vec![DVec3::ZERO; n];
    let mut second = vec![DMat3::ZERO; n];
    let mut area = vec![0.0f64; n];
    let mut volume = vec![0.0f64; n];
    for t in triangles {
        let c = parts.of[t[0] as usize] as usize;
        if centre[c].1 == 0 {
            continue; // closed: a solid
        }
        let origin = centre[c].0 / centre[c].1 as f64;
        let [a, b, cc] = t.map(|i| positions[i as usize].as_dvec3() - origin);
        let cross = (b - a).cross(cc - a);
        let len = cross.length();
        if cross.is_finite() && len > 0.0 {
            vector_area[c] += cross;
            area[c] += len;
            let unit = cross / len;
            second[c] += DMat3::from_cols(unit * unit.x, unit * unit.y, unit * unit.z) * len;
            volume[c] += a.dot(b.cross(cc));
        }
    }
    let card: Vec<bool> = (0..n)
        .map(|c| {
            area[c] > 0.0
                && (volume[c] < 0.0
                    || (vector_area[c].length() > f64::from(CARD_RATIO) * area[c]
                        && spread(vector_area[c], second[c], area[c]) < CARD_SPREAD))
        })
        .collect();
    parts.of.iter().map(|&c| card[c as usize]).collect()
}

/// A double-sided part is turned round when the volume it encloses is below this share of its
/// area to the power 1.5 (a hemisphere wound inward: -0.13; a flat sheet: about 0).
pub const TURN_VOLUME: f64 = -0.01;

/// Orient double-sided parts outward by their geometry: turn over the triangles of every
/// component whose triangles are all `double_sided` and that encloses negative volume,
/// measured from its area-weighted centre (a lid or a bowl whose exporter wound it inward). A
/// double-sided material is seen from both sides, so its winding says nothing about which
/// side is outside; a single-sided part's does (a room's walls face in), and is kept. Returns,
/// per triangle, whether it was turned, and how many components were.
///
/// Cost: two passes over the triangles.
pub fn orient_double_sided(
    positions: &[Vec3],
    triangles: &mut [[u32; 3]],
    parts: &Components,
    double_sided: impl Fn(usize) -> bool,
) -> (Vec<bool>, usize) {
    let n = parts.count;
    let mut all_double = vec![true; n];
    let mut centre = vec![(DVec3::ZERO, 0.0f64); n];
    for (i, t) in triangles.iter().enumerate() {
        let c = parts.of[t[0] as usize] as usize;
        all_double[c] &= double_sided(i);
        let [a, b, cc] = t.map(|v| positions[v as usize].as_dvec3());
        let area = (b - a).cross(cc - a).length();
        if area.is_finite() {
            centre[c].0 += (a + b + cc) / 3.0 * area;
            centre[c].1 += area;
        }
    }
    let mut volume = vec![0.0f64; n];
    for t in triangles.iter() {
        let c = parts.of[t[0] as usize] as usize;
        if !all_double[c] || centre[c].1 <= 0.0 {
            continue;
        }
        let o = centre[c].0 / centre[c].1;
        let [a, b, cc] = t.map(|v| positions[v as usize].as_dvec3() - o);
        let v = a.dot(b.cross(cc));
        if v.is_finite() {
            volume[c] += v / 6.0;
        }
    }
    // Half the summed cross products is the area.
    let turn: Vec<bool> = (0..n)
        .map(|c| {
            all_double[c]
                && centre[c].1 > 0.0
                && volume[c] < TURN_VOLUME * (centre[c].1 / 2.0).powf(1.5)
        })
        .collect();
    let mut turned = vec![false; triangles.len()];
    for (i, t) in triangles.iter_mut().enumerate() {
        if turn[parts.of[t[0] as usize] as usize] {
            t.swap(1, 2);
            turned[i] = true;
        }
    }
    (turned, turn.iter().filter(|&&t| t).count())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube's faces without its top (+z), facing `outward` or inward.
    fn lidless_box(outward: bool) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        use crate::hull::test_shapes::{CUBE_TRIANGLES, cube_corners};
        let p = cube_corners()
            .into_iter()
            .map(|v| (v + 1.0) * 0.5)
            .collect();
        let t = CUBE_TRIANGLES
            .iter()
            // The top face's triangles have all three corners at z = +1 (bit 2).
            .filter(|t| t.iter().any(|&i| i & 4 == 0))
            .map(|&[a, b, c]| if outward { [a, b, c] } else { [a, c, b] })
            .collect();
        (p, t)
    }

    #[test]
    fn double_sided_parts_wound_inward_are_turned_outward_and_single_sided_ones_kept() {
        let orient = |p: &[Vec3], t: &mut Vec<[u32; 3]>, double: &dyn Fn(usize) -> bool| {
            let parts = crate::hull::parts::components(p.len(), t);
            orient_double_sided(p, t, &parts, double)
        };
        // Wound inward and double-sided: every triangle turned, one part.
        let (p, mut t) = lidless_box(false);
        let before = t.clone();
        let (turned, count) = orient(&p, &mut t, &|_| true);
        assert_eq!(count, 1);
        assert!(turned.iter().all(|&x| x));
        assert_eq!(t, lidless_box(true).1, "now wound outward");
        // Single-sided (a room): its winding says which side is out, and is kept.
        let mut t = before.clone();
        let (_, count) = orient(&p, &mut t, &|_| false);
        assert_eq!((count, &t), (0, &before));
        // One single-sided triangle in the part is enough to keep it.
        let mut t = before.clone();
        let (_, count) = orient(&p, &mut t, &|i| i != 3);
        assert_eq!(count, 0);
        // Wound outward already, or flat (a quad encloses no volume): kept.
        let (p, mut t) = lidless_box(true);
        assert_eq!(orient(&p, &mut t, &|_| true).1, 0);
        let quad = [Vec3::ZERO, Vec3::X, Vec3::ONE.with_z(0.0), Vec3::Y];
        let mut t = vec![[0, 1, 2], [0, 2, 3]];
        for flip in [false, true] {
            if flip {
                t.iter_mut().for_each(|t| t.swap(1, 2));
            }
            let before = t.clone();
            let (_, count) = orient(&quad, &mut t, &|_| true);
            assert_eq!((count, &t), (0, &before));
        }
    }

    #[test]
    fn a_lidless_box_is_a_solid_and_a_room_is_a_card() {
        let open = [4, 5, 6, 7];
        let (p, t) = lidless_box(true);
        assert!(
            card_vertices(&p, &t, &open, &crate::hull::parts::components(p.len(), &t))
                .iter()
                .all(|c| !c),
            "box seen from outside"
        );
        let (p, t) = lidless_box(false);
        assert!(
            card_vertices(&p, &t, &open, &crate::hull::parts::components(p.len(), &t))
                .iter()
                .all(|&c| c),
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
        let cards = card_vertices(
            &p,
            &t,
            &[0, 1, 2, 3],
            &crate::hull::parts::components(8, &t),
        );
        assert_eq!(
            cards,
            vec![true, true, true, true, false, false, false, false]
        );
    }

    /// An open lathe surface about +z from `profile` (radius, height), `n` segments round.
    fn lathe(profile: &[(f32, f32)], n: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        for &(r, z) in profile {
            for j in 0..n {
                let a = std::f32::consts::TAU * j as f32 / n as f32;
                p.push(Vec3::new(r * a.cos(), r * a.sin(), z));
            }
        }
        let mut t = Vec::new();
        for i in 0..profile.len() as u32 - 1 {
            for j in 0..n as u32 {
                let (a, b) = (i * n as u32 + j, i * n as u32 + (j + 1) % n as u32);
                // Outward (counter-clockwise seen from outside) for a profile going up.
                t.push([a, b, b + n as u32]);
                t.push([a, b + n as u32, a + n as u32]);
            }
        }
        (p, t)
    }

    fn is_card(p: &[Vec3], t: &[[u32; 3]]) -> bool {
        let parts = crate::hull::parts::components(p.len(), t);
        let d = crate::hull::directions::directions(p, t, &Default::default(), &[]);
        card_vertices(p, t, &d.open, &parts).iter().all(|&c| c)
    }

    #[test]
    fn a_lid_with_a_knob_is_a_solid() {
        // A dome 50 degrees across, open at its rim, with a knob on top (from the rim up).
        let mut profile: Vec<(f32, f32)> = (0..=10)
            .map(|k| {
                let a = 50f32.to_radians() * (1.0 - k as f32 / 10.0) + 0.05;
                (a.sin(), a.cos())
            })
            .collect();
        profile.extend([(0.09, 1.02), (0.1, 1.08), (0.06, 1.12), (0.0, 1.13)]);
        let (p, t) = lathe(&profile, 24);
        assert!(!is_card(&p, &t));
        // The same lid without its knob but shallower (20 degrees across) is nearly flat: a
        // card (the criterion's known limit, see CARD_SPREAD).
        let shallow: Vec<(f32, f32)> = (0..=10)
            .map(|k| {
                let a = 20f32.to_radians() * (1.0 - k as f32 / 10.0) + 0.01;
                (a.sin(), a.cos())
            })
            .collect();
        let (p, t) = lathe(&shallow, 24);
        assert!(is_card(&p, &t));
    }

    #[test]
    fn a_bent_strip_and_a_folded_leaf_are_cards() {
        // A strip 0.3 wide bent through 90 degrees along its length.
        let mut p = Vec::new();
        for i in 0..=8 {
            let a = std::f32::consts::FRAC_PI_2 * i as f32 / 8.0;
            for x in [-0.15, 0.15] {
                p.push(Vec3::new(x, a.sin(), 1.0 - a.cos()));
            }
        }
        let t: Vec<[u32; 3]> = (0..8u32)
            .flat_map(|i| [[2 * i, 2 * i + 1, 2 * i + 3], [2 * i, 2 * i + 3, 2 * i + 2]])
            .collect();
        assert!(is_card(&p, &t));
        // A leaf folded 30 degrees up on each side of its vein.
        let (s, c) = 30f32.to_radians().sin_cos();
        let p = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.3 * c, 0.5, 0.3 * s),
            Vec3::new(-0.3 * c, 0.5, 0.3 * s),
        ];
        let t = [[0, 2, 1], [0, 1, 3]];
        assert!(is_card(&p, &t));
    }
}
