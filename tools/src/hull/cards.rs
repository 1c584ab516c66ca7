//! Cards: open connected parts of a surface that are not the outside of a solid: sheets whose
//! faces mostly face one way (leaves, walls, single quads), and cavities whose faces face
//! inward (a room). Seen from behind they show nothing, so an inverted hull (which is seen
//! exactly from behind) would draw black walls there. A card's hull goes behind it instead,
//! winding kept (hidden by the card from the front, culled from behind), with a rim along its
//! open edges in its own plane, facing like it, which shows from the front at any angle.

use crate::hull::parts::Components;
use glam::{DMat3, DVec3, Vec3};
use std::collections::HashMap;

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

/// A walk in from an open edge measures the card's width only where it leaves through an edge
/// facing the same way as the way in, within 45 degrees: the card's other side.
const ACROSS_COS: f32 = std::f32::consts::FRAC_1_SQRT_2;

/// The most triangles a walk across a card crosses (a bound on bad input's cost).
const MAX_WALK_STEPS: usize = 512;

/// The width of every card vertex in its card's own plane, between its open edges (a ribbon's
/// width, a strap's, a grass blade's), measured up to `reach[v]` (`f32::INFINITY` beyond, and
/// for vertices that are not cards' or have no reach): at a vertex on the boundary, the
/// distance across the card from it, in from each of its open edges (the least over
/// directions up to 60 degrees off straight in);
/// elsewhere the narrowest
/// of four chords through it, 45 degrees apart. A walk across the card goes from triangle to
/// triangle over their shared edges (unfolded at folds, so a bent strip measures along its
/// surface) until it leaves through an open edge.
///
/// Cost: a hash of the cards' edges, then per card vertex five walks per open edge (eight
/// inside), each as long as
/// the triangles it crosses within the reach.
pub fn card_widths(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    cards: &[bool],
    reach: &[f32],
) -> Vec<f32> {
    let mut widths = vec![f32::INFINITY; positions.len()];
    let card = |v: u32| cards.get(v as usize).copied().unwrap_or(false);
    let tris: Vec<u32> = (0..triangles.len() as u32)
        .filter(|&t| {
            let [a, b, c] = triangles[t as usize];
            card(a) && a != b && b != c && c != a
        })
        .collect();
    if tris.is_empty() {
        return widths;
    }
    let sheet = Sheet::new(positions, triangles, &tris);
    let measured: Vec<u32> = (0..positions.len() as u32)
        .filter(|&v| card(v) && reach[v as usize] > 0.0 && !sheet.around(v).is_empty())
        .collect();
    let found: Vec<f32> = measured
        .iter()
        .map(|&v| sheet.width_at(v, reach[v as usize]))
        .collect();
    for (&v, w) in measured.iter().zip(found) {
        widths[v as usize] = w;
    }
    widths
}

/// The cards' triangles with what a walk across them needs: each triangle's neighbour across
/// each edge, and each vertex's triangles.
struct Sheet<'a> {
    positions: &'a [Vec3],
    triangles: &'a [[u32; 3]],
    /// Per triangle (surface index) and edge k (corner k to k + 1): the triangle across it,
    /// `u32::MAX` on an open edge.
    across: HashMap<u32, [u32; 3]>,
    /// Per vertex, its card triangles (compressed rows).
    start: Vec<u32>,
    fan: Vec<u32>,
}

impl<'a> Sheet<'a> {
    fn new(positions: &'a [Vec3], triangles: &'a [[u32; 3]], tris: &[u32]) -> Sheet<'a> {
        let mut edges: HashMap<(u32, u32), Vec<(u32, usize)>> = HashMap::new();
        for &t in tris {
            let tri = triangles[t as usize];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                edges.entry((a.min(b), a.max(b))).or_default().push((t, k));
            }
        }
        let mut across: HashMap<u32, [u32; 3]> = tris.iter().map(|&t| (t, [u32::MAX; 3])).collect();
        for users in edges.values() {
            // Two triangles share an ordinary edge; where more do (a non-manifold fin), each
            // goes on to the next one round the list.
            if users.len() < 2 {
                continue;
            }
            for (i, &(t, k)) in users.iter().enumerate() {
                let next = users[(i + 1) % users.len()].0;
                if let Some(a) = across.get_mut(&t) {
                    a[k] = next;
                }
            }
        }
        let mut start = vec![0u32; positions.len() + 1];
        for &t in tris {
            for &v in &triangles[t as usize] {
                start[v as usize + 1] += 1;
            }
        }
        for i in 0..positions.len() {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut fan = vec![0u32; start[positions.len()] as usize];
        for &t in tris {
            for &v in &triangles[t as usize] {
                fan[fill[v as usize] as usize] = t;
                fill[v as usize] += 1;
            }
        }
        Sheet {
            positions,
            triangles,
            across,
            start,
            fan,
        }
    }

    fn around(&self, v: u32) -> &[u32] {
        &self.fan[self.start[v as usize] as usize..self.start[v as usize + 1] as usize]
    }

    fn corners(&self, t: u32) -> [Vec3; 3] {
        self.triangles[t as usize].map(|i| self.positions[i as usize])
    }

    /// The card's width at vertex `v`, up to `reach` (see [`card_widths`]).
    fn width_at(&self, v: u32, reach: f32) -> f32 {
        let p = self.positions[v as usize];
        let mut normal = Vec3::ZERO;
        // The directions straight in from each open edge at v.
        let mut inward: Vec<Vec3> = Vec::new();
        for &t in self.around(v) {
            let tri = self.triangles[t as usize];
            let c = self.corners(t);
            normal += (c[1] - c[0]).cross(c[2] - c[0]);
            let k = tri.iter().position(|&x| x == v).unwrap_or(0);
            // The triangle's two edges at v: an open one points in towards its third corner.
            for (edge, other, third) in [
                (k, (k + 1) % 3, (k + 2) % 3),
                ((k + 2) % 3, (k + 2) % 3, (k + 1) % 3),
            ] {
                if self.across.get(&t).is_some_and(|a| a[edge] == u32::MAX) {
                    let along = (c[other] - p).normalize_or_zero();
                    let towards = c[third] - p;
                    let d = (towards - along * towards.dot(along)).normalize_or_zero();
                    if d != Vec3::ZERO {
                        inward.push(d);
                    }
                }
            }
        }
        let normal = normal.normalize_or_zero();
        if normal == Vec3::ZERO {
            return f32::INFINITY;
        }
        // On the boundary: across from each open edge, straight in and up to 60 degrees off
        // (where a strip meets another one, at a corner or a junction, straight in can run
        // along the other strip); the least. Inside: the narrowest chord.
        let width = if !inward.is_empty() {
            inward
                .iter()
                .flat_map(|&d| {
                    let e = normal.cross(d);
                    [0.0f32, 30.0, -30.0, 60.0, -60.0].map(|deg| {
                        let (s, c) = deg.to_radians().sin_cos();
                        (d, d * c + e * s)
                    })
                })
                .filter_map(|(_, d)| {
                    // Only across: a walk that leaves through an edge facing another way than
                    // in from one of v's own open edges (the end of a ribbon, from its side)
                    // measures a corner, not a width.
                    let (l, out) = self.walk(v, d, reach)?;
                    (out == Vec3::ZERO || inward.iter().any(|i| out.dot(*i) > ACROSS_COS))
                        .then_some(l)
                })
                .fold(f32::INFINITY, f32::min)
        } else {
            let t1 = normal.any_orthonormal_vector();
            let t2 = normal.cross(t1);
            (0..4)
                .map(|k| {
                    let (s, c) = (k as f32 * std::f32::consts::FRAC_PI_4).sin_cos();
                    let d = t1 * c + t2 * s;
                    let length = |d| self.walk(v, d, reach).map_or(0.0, |w| w.0);
                    length(d) + length(-d)
                })
                .fold(f32::INFINITY, f32::min)
        };
        if width >= reach { f32::INFINITY } else { width }
    }

    /// How far from vertex `v` along `dir` (projected into the card) the card goes before an
    /// open edge, up to `reach` (`None` where `dir` leaves the card at `v`), and the direction
    /// out of the card across that edge (zero when the walk reached `reach`).
    fn walk(&self, v: u32, dir: Vec3, reach: f32) -> Option<(f32, Vec3)> {
        let p = self.positions[v as usize];
        // The triangle at v whose corner holds `dir`.
        let (mut t, mut d, opposite) =
            self.around(v).iter().find_map(|&t| {
                let c = self.corners(t);
                let k = self.triangles[t as usize].iter().position(|&x| x == v)?;
                let (a, b) = (c[(k + 1) % 3] - p, c[(k + 2) % 3] - p);
                let n = a.cross(b).normalize_or_zero();
                let d = (dir - n * n.dot(dir)).normalize_or_zero();
                (d != Vec3::ZERO && n.dot(a.cross(d)) >= 0.0 && n.dot(d.cross(b)) >= 0.0)
                    .then_some((t, d, (k + 1) % 3))
            })?;
        // From a point a hair inside the first triangle, so that a walk along an open edge
        // (from a ribbon's end corner, along its side) runs inside the card, not on its edge.
        let c0 = self.corners(t);
        let at0 = p + ((c0[0] + c0[1] + c0[2]) / 3.0 - p) * 1e-4;
        let (mut at, mut from, mut only, mut total) = (at0, usize::MAX, None::<usize>, 0.0f32);
        let _ = opposite;
        for _ in 0..MAX_WALK_STEPS {
            let c = self.corners(t);
            let Some((edge, step)) = exit_edge(c, at, d, from, only.take()) else {
                return Some((total, Vec3::ZERO));
            };
            total += step;
            if total >= reach {
                return Some((reach, Vec3::ZERO));
            }
            let next = self.across.get(&t).map_or(u32::MAX, |a| a[edge]);
            if next == u32::MAX {
                let (q0, q1) = (c[edge], c[(edge + 1) % 3]);
                let along = (q1 - q0).normalize_or_zero();
                let away = q0 - c[(edge + 2) % 3];
                return Some((total, (away - along * away.dot(along)).normalize_or_zero()));
            }
            at += d * step;
            // Unfold the direction over the shared edge into the next triangle's plane.
            let (q0, q1) = (c[edge], c[(edge + 1) % 3]);
            let axis = (q1 - q0).normalize_or_zero();
            let across_part = (d - axis * axis.dot(d)).length();
            let nc = self.corners(next);
            let tri = self.triangles[next as usize];
            let e0 = self.triangles[t as usize][edge];
            let e1 = self.triangles[t as usize][(edge + 1) % 3];
            let Some(third) = (0..3).find(|&k| tri[k] != e0 && tri[k] != e1) else {
                return Some((total, Vec3::ZERO));
            };
            let into = nc[third] - q0;
            let into = (into - axis * axis.dot(into)).normalize_or_zero();
            d = (axis * axis.dot(d) + into * across_part).normalize_or_zero();
            from = (0..3)
                .find(|&k| {
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    (a == e0 && b == e1) || (a == e1 && b == e0)
                })
                .unwrap_or(usize::MAX);
            t = next;
            if d == Vec3::ZERO {
                return Some((total, Vec3::ZERO));
            }
        }
        Some((total, Vec3::ZERO))
    }
}

/// Where a walk from `at` along `d` (in the triangle's plane) leaves triangle `c`: the edge (k:
/// corner k to k + 1, never `from`; `only` that one, when given) and the distance to it.
fn exit_edge(
    c: [Vec3; 3],
    at: Vec3,
    d: Vec3,
    from: usize,
    only: Option<usize>,
) -> Option<(usize, f32)> {
    let n = (c[1] - c[0]).cross(c[2] - c[0]);
    let mut best: Option<(usize, f32)> = None;
    for k in (0..3).filter(|&k| k != from && only.is_none_or(|o| o == k)) {
        let (q0, q1) = (c[k], c[(k + 1) % 3]);
        let e = q1 - q0;
        // at + t d = q0 + s e, in the plane: cross both sides with e and with d.
        let denom = d.cross(e).dot(n);
        if denom.abs() <= f32::MIN_POSITIVE {
            continue;
        }
        let w = q0 - at;
        let t = w.cross(e).dot(n) / denom;
        let s = w.cross(d).dot(n) / denom;
        let inside = (-1e-5..=1.0 + 1e-5).contains(&s);
        if t > 1e-7 && inside && best.is_none_or(|b| t < b.1) {
            best = Some((k, t));
        }
    }
    best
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

    /// A straight ribbon `width` wide and 2 long along x, `n` quads, in the z = 0 plane, bent
    /// up by `bend` radians along its length (0: flat).
    fn ribbon(width: f32, n: u32, bend: f32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        for i in 0..=n {
            let a = bend * (i as f32 / n as f32 - 0.5);
            let (x, z) = if bend == 0.0 {
                (2.0 * (i as f32 / n as f32 - 0.5), 0.0)
            } else {
                let r = 2.0 / bend;
                (r * a.sin(), r * (1.0 - a.cos()))
            };
            p.push(Vec3::new(x, -width / 2.0, z));
            p.push(Vec3::new(x, width / 2.0, z));
        }
        let t = (0..n)
            .flat_map(|i| [[2 * i, 2 * i + 2, 2 * i + 3], [2 * i, 2 * i + 3, 2 * i + 1]])
            .collect();
        (p, t)
    }

    #[test]
    fn a_ribbon_is_as_wide_as_it_is() {
        for bend in [0.0, 1.5] {
            let (p, t) = ribbon(0.05, 20, bend);
            let w = card_widths(&p, &t, &vec![true; p.len()], &vec![1.0; p.len()]);
            for (v, w) in w.iter().enumerate() {
                assert!((w - 0.05).abs() < 1e-4, "bend {bend}, vertex {v}: {w}");
            }
        }
        // A wide card is not thin within its reach; a vertex with no reach is not measured.
        let (p, t) = ribbon(3.0, 4, 0.0);
        let w = card_widths(&p, &t, &vec![true; p.len()], &vec![1.0; p.len()]);
        assert!(w.iter().all(|w| w.is_infinite()), "{w:?}");
        let (p, t) = ribbon(0.05, 4, 0.0);
        let w = card_widths(&p, &t, &vec![true; p.len()], &vec![0.0; p.len()]);
        assert!(w.iter().all(|w| w.is_infinite()), "{w:?}");
    }
}
