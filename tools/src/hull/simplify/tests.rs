//! Tests of hull simplification on shapes with known answers.

use super::*;
use crate::hull::decals::closest_on_triangle;
use crate::hull::emit::SkinSet;
use crate::hull::surface::SkinTypes;
use glam::{Quat, Vec3};
use shapes::{cylinder, icosphere};

mod shapes;

fn hull_of(positions: &[Vec3], triangles: &[[u32; 3]], push: f32) -> HullPrimitive {
    HullPrimitive {
        body_primitive: 0,
        positions: positions
            .iter()
            .map(|p| (*p + p.normalize_or_zero() * push).to_array())
            .collect(),
        indices: triangles.iter().flatten().copied().collect(),
        skin: Vec::new(),
        targets: Vec::new(),
        uvs: Vec::new(),
        material: 0,
        width: push,
        width_range: [push; 2],
        offsets: None,
        offset_targets: Vec::new(),
        screen_width: None,
    }
}

fn triangles_of(h: &HullPrimitive) -> Vec<[Vec3; 3]> {
    h.indices
        .chunks_exact(3)
        .map(|t| [0, 1, 2].map(|k| Vec3::from(h.positions[t[k] as usize])))
        .collect()
}

/// Points on each triangle: its corners, edge midpoints and centroid.
fn samples(t: &[Vec3; 3]) -> [Vec3; 7] {
    let [a, b, c] = *t;
    [
        a,
        b,
        c,
        (a + b) / 2.0,
        (b + c) / 2.0,
        (c + a) / 2.0,
        (a + b + c) / 3.0,
    ]
}

/// Triangles sorted along x by their centroids, for nearest-point queries that look only at
/// triangles whose x range can still beat the best distance found (brute force over every
/// triangle made these tests take minutes in a debug build).
struct Reference {
    /// The triangles, by centroid x.
    tris: Vec<[Vec3; 3]>,
    /// Each triangle's centroid x.
    xs: Vec<f32>,
    /// The largest distance from a centroid to its triangle's corners.
    reach: f32,
}

impl Reference {
    fn new(mut tris: Vec<[Vec3; 3]>) -> Self {
        let centre = |t: &[Vec3; 3]| (t[0] + t[1] + t[2]) / 3.0;
        tris.sort_by(|a, b| centre(a).x.total_cmp(&centre(b).x));
        let xs = tris.iter().map(|t| centre(t).x).collect();
        let reach = tris
            .iter()
            .map(|t| {
                t.iter()
                    .map(|c| (*c - centre(t)).length())
                    .fold(0.0, f32::max)
            })
            .fold(0.0, f32::max);
        Reference { tris, xs, reach }
    }

    /// The distance from `p` to the nearest triangle.
    fn distance(&self, p: Vec3) -> f32 {
        let start = self.xs.partition_point(|&x| x < p.x);
        let mut best = f32::INFINITY;
        let look = |i: usize, best: &mut f32| {
            if (self.xs[i] - p.x).abs() - self.reach > *best {
                return false;
            }
            *best = best.min((closest_on_triangle(p, self.tris[i]) - p).length());
            true
        };
        for i in start..self.tris.len() {
            if !look(i, &mut best) {
                break;
            }
        }
        for i in (0..start).rev() {
            if !look(i, &mut best) {
                break;
            }
        }
        best
    }
}

/// The worst distance of the samples of `simplified` (its vertices posed by `pose`, each
/// triangle's points interpolated from them, as a GPU does) from `original` posed the same
/// way, relative to `tolerance`.
fn worst_deviation(
    original: &HullPrimitive,
    simplified: &HullPrimitive,
    pose: impl Fn(&HullPrimitive, usize) -> Vec3,
) -> f32 {
    let posed = |h: &HullPrimitive| -> Vec<[Vec3; 3]> {
        h.indices
            .chunks_exact(3)
            .map(|t| [0, 1, 2].map(|k| pose(h, t[k] as usize)))
            .collect()
    };
    let reference = Reference::new(posed(original));
    posed(simplified)
        .iter()
        .flat_map(samples)
        .map(|p| reference.distance(p))
        .fold(0.0, f32::max)
}

#[test]
fn a_dense_sphere_halves_and_keeps_the_line_within_the_error() {
    let (p, f) = icosphere(5);
    let width = 0.05;
    let mut hull = hull_of(&p, &f, width);
    let error = 0.25;
    let s = simplify(&mut hull, &vec![width; p.len()], error);
    assert_eq!(s.triangles_before, 20480);
    assert_eq!(s.triangles_after, hull.indices.len() / 3);
    assert!(
        s.triangles_after * 2 <= s.triangles_before,
        "{} of {} triangles left",
        s.triangles_after,
        s.triangles_before
    );
    // Every point of the simplified hull is between (1 - E) and (1 + E) widths from the
    // unit sphere (the body).
    let (lo, hi) = (f32::INFINITY, 0.0f32);
    let (lo, hi) = triangles_of(&hull)
        .iter()
        .flat_map(samples)
        .map(|q| q.length() - 1.0)
        .fold((lo, hi), |(l, h), d| (l.min(d), h.max(d)));
    assert!(
        lo >= (1.0 - error) * width && hi <= (1.0 + error) * width * 1.0001,
        "the line ranges from {:.3} to {:.3} widths",
        lo / width,
        hi / width
    );
    // A tenth of the error leaves far more.
    let mut fine = hull_of(&p, &f, width);
    let f2 = simplify(&mut fine, &vec![width; p.len()], 0.025);
    assert!(f2.triangles_after > 2 * s.triangles_after);
    // Compact: every vertex is used, numbered in order of first use.
    let mut seen = 0;
    for &i in &hull.indices {
        assert!(i <= seen);
        seen = seen.max(i + 1);
    }
    assert_eq!(seen as usize, hull.positions.len());
}

#[test]
fn open_borders_and_vertices_without_clearance_stay() {
    // A dense hemisphere: its rim is an open border.
    let (p, f) = icosphere(4);
    let f: Vec<[u32; 3]> = f
        .into_iter()
        .filter(|t| t.iter().all(|&v| p[v as usize].z >= -1e-6))
        .collect();
    let width = 0.05;
    let mut clearance = vec![width; p.len()];
    // A cap without clearance (a zero width factor): locked, as are its neighbours.
    for (v, q) in p.iter().enumerate() {
        if q.y > 0.8 {
            clearance[v] = 0.0;
        }
    }
    let original = hull_of(&p, &f, width);
    let mut hull = hull_of(&p, &f, width);
    let s = simplify(&mut hull, &clearance, 0.25);
    assert!(s.triangles_after * 10 < s.triangles_before * 7, "{s:?}");
    let key = |t: [Vec3; 3]| {
        let mut k = t.map(|v| v.to_array().map(f32::to_bits));
        k.sort();
        k
    };
    let kept: std::collections::HashSet<_> = triangles_of(&hull).into_iter().map(key).collect();
    let mut edges: HashMap<(u32, u32), usize> = HashMap::new();
    for t in &f {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let border: std::collections::HashSet<u32> = edges
        .iter()
        .filter(|e| *e.1 == 1)
        .flat_map(|e| [e.0.0, e.0.1])
        .collect();
    assert!(border.len() > 50);
    let out: std::collections::HashSet<[u32; 3]> =
        hull.positions.iter().map(|q| q.map(f32::to_bits)).collect();
    for v in &border {
        assert!(
            out.contains(&original.positions[*v as usize].map(f32::to_bits)),
            "border vertex {v} was merged away"
        );
    }
    // Every triangle at a vertex without clearance is exactly as it was.
    for (t, tri) in f.iter().zip(triangles_of(&original)) {
        if t.iter().any(|&v| clearance[v as usize] == 0.0) {
            assert!(kept.contains(&key(tri)), "triangle {t:?} changed");
        }
    }
}

fn skin_types() -> SkinTypes {
    SkinTypes {
        joints: 5123,
        weights: 5126,
        normalized: false,
    }
}

/// Linear-blend skinning with joint 0 at rest and every other joint `j` rotated by
/// `angle(j)` about z through (0, y_j, 0).
fn skinned(
    h: &HullPrimitive,
    v: usize,
    pivot: &dyn Fn(usize) -> f32,
    angle: &dyn Fn(usize) -> f32,
) -> Vec3 {
    let p = Vec3::from(h.positions[v]);
    let mut out = Vec3::ZERO;
    for s in &h.skin {
        for k in 0..4 {
            let (j, w) = (s.joints[v][k] as usize, s.weights[v][k]);
            let c = Vec3::new(0.0, pivot(j), 0.0);
            out += (Quat::from_rotation_z(angle(j)) * (p - c) + c) * w;
        }
    }
    out
}

/// Long because one simplified hull is checked four ways: the blend kept, each vertex's
/// weights kept, posed against the original, and against a hull simplified without its skin.
#[test]
fn a_skinned_hull_follows_its_skin_when_posed() {
    let (p, f) = cylinder(48, 64);
    let width = 0.05;
    let mut hull = hull_of(&p, &f, width);
    // Two joints: the lower half on joint 0, the upper on joint 1, blended over a band.
    let blend = |y: f32| ((y + 0.4) / 0.8).clamp(0.0, 1.0);
    hull.skin = vec![SkinSet {
        joints: p.iter().map(|_| [0.0, 1.0, 0.0, 0.0]).collect(),
        weights: p
            .iter()
            .map(|q| [1.0 - blend(q.y), blend(q.y), 0.0, 0.0])
            .collect(),
        types: skin_types(),
    }];
    let original = hull_of(&p, &f, width);
    let original = HullPrimitive {
        skin: vec![SkinSet {
            joints: hull.skin[0].joints.clone(),
            weights: hull.skin[0].weights.clone(),
            types: skin_types(),
        }],
        ..original
    };
    let error = 0.25;
    let mut plain = hull_of(&p, &f, width);
    let s = simplify(&mut hull, &vec![width; p.len()], error);
    // The blend band (a fifth of the height) stays; the rigid halves simplify.
    assert!(s.triangles_after * 10 <= s.triangles_before * 7, "{s:?}");
    // Every vertex keeps its own weights: each (position, weights) was in the original.
    let pairs: std::collections::HashSet<([u32; 3], [u32; 4])> = (0..p.len())
        .map(|v| {
            (
                original.positions[v].map(f32::to_bits),
                original.skin[0].weights[v].map(f32::to_bits),
            )
        })
        .collect();
    for v in 0..hull.positions.len() {
        let pair = (
            hull.positions[v].map(f32::to_bits),
            hull.skin[0].weights[v].map(f32::to_bits),
        );
        assert!(pairs.contains(&pair), "vertex {v} lost its weights");
    }
    // The blend is kept exact: every triangle whose vertices differ in weight is still there.
    let key = |t: [Vec3; 3]| {
        let mut k = t.map(|v| v.to_array().map(f32::to_bits));
        k.sort();
        k
    };
    let kept: std::collections::HashSet<_> = triangles_of(&hull).into_iter().map(key).collect();
    let mut blended = 0;
    for (t, tri) in f.iter().zip(triangles_of(&original)) {
        let w = t.map(|v| original.skin[0].weights[v as usize][0].to_bits());
        if w[0] != w[1] || w[1] != w[2] {
            blended += 1;
            assert!(kept.contains(&key(tri)), "blended triangle {t:?} changed");
        }
    }
    assert!(blended > 100);
    let pivot = |_: usize| 0.0;
    for degrees in [30.0f32, 60.0, 90.0] {
        let angle = |j: usize| if j == 1 { degrees.to_radians() } else { 0.0 };
        let pose = |h: &HullPrimitive, v: usize| skinned(h, v, &pivot, &angle);
        let worst = worst_deviation(&original, &hull, pose);
        assert!(
            worst <= error * width * 1.1,
            "bent {degrees}°: {:.3} widths off",
            worst / width
        );
    }
    // Simplified without the skin as an attribute, collapses run across the blend and the
    // bent hull leaves the original by more than the error: the check above can fail.
    simplify(&mut plain, &vec![width; p.len()], error);
    let weight_at: HashMap<[u32; 3], [f32; 4]> = (0..p.len())
        .map(|v| {
            (
                original.positions[v].map(f32::to_bits),
                original.skin[0].weights[v],
            )
        })
        .collect();
    plain.skin = vec![SkinSet {
        joints: plain
            .positions
            .iter()
            .map(|_| [0.0, 1.0, 0.0, 0.0])
            .collect(),
        weights: plain
            .positions
            .iter()
            .map(|q| weight_at[&q.map(f32::to_bits)])
            .collect(),
        types: skin_types(),
    }];
    let angle = |j: usize| if j == 1 { 90f32.to_radians() } else { 0.0 };
    let pose = |h: &HullPrimitive, v: usize| skinned(h, v, &pivot, &angle);
    assert!(worst_deviation(&original, &plain, pose) > error * width * 1.5);
}

#[test]
fn a_skin_of_many_joints_is_followed_in_a_wave() {
    // 40 joints along a long cylinder, each ring blended between two neighbouring joints:
    // more joints than meshopt has channels, and weights that change from ring to ring.
    let (p, f) = cylinder(24, 160);
    let width = 0.02;
    let joints = 40usize;
    let at = |y: f32| (y + 2.0) / 4.0 * (joints - 1) as f32;
    let mut hull = hull_of(&p, &f, width);
    hull.skin = vec![SkinSet {
        joints: p
            .iter()
            .map(|q| {
                let j = at(q.y).floor().min((joints - 2) as f32);
                [j, j + 1.0, 0.0, 0.0]
            })
            .collect(),
        weights: p
            .iter()
            .map(|q| {
                let j = at(q.y).floor().min((joints - 2) as f32);
                let t = at(q.y) - j;
                [1.0 - t, t, 0.0, 0.0]
            })
            .collect(),
        types: skin_types(),
    }];
    let original = HullPrimitive {
        skin: vec![SkinSet {
            joints: hull.skin[0].joints.clone(),
            weights: hull.skin[0].weights.clone(),
            types: skin_types(),
        }],
        ..hull_of(&p, &f, width)
    };
    let s = simplify(&mut hull, &vec![width; p.len()], 0.25);
    assert_eq!(s.kept_exact, 0);
    assert!(s.triangles_after <= s.triangles_before);
    // Joint j pivots at its own height: a wave along the cylinder.
    let pivot = |j: usize| -2.0 + 4.0 * j as f32 / (joints - 1) as f32;
    let angle = |j: usize| (j as f32 * 0.7).sin() * 0.3;
    let pose = |h: &HullPrimitive, v: usize| skinned(h, v, &pivot, &angle);
    let worst = worst_deviation(&original, &hull, pose);
    assert!(
        worst <= 0.25 * width * 1.1,
        "{:.3} widths off",
        worst / width
    );
}

/// A bump on the sphere: the delta of a target pushing out within 0.5 of `centre` (0 beyond).
fn bump(p: &[Vec3], centre: Vec3, height: f32) -> Vec<[f32; 3]> {
    p.iter()
        .map(|q| {
            let d = (*q - centre).length_squared();
            let fall = (1.0 - d / 0.25).max(0.0);
            (q.normalize() * height * fall * fall).to_array()
        })
        .collect()
}

fn morphed(h: &HullPrimitive, v: usize, weights: &[f32]) -> Vec3 {
    let mut q = Vec3::from(h.positions[v]);
    for (t, w) in h.targets.iter().zip(weights) {
        if let Some(d) = t {
            q += Vec3::from(d[v]) * *w;
        }
    }
    q
}

#[test]
fn a_morphing_hull_follows_its_targets_at_any_weight() {
    let (p, f) = icosphere(4);
    let width = 0.05;
    let target = bump(&p, Vec3::X, 0.4);
    let mut hull = hull_of(&p, &f, width);
    hull.targets = vec![Some(target.clone()), None];
    let original = HullPrimitive {
        targets: hull.targets.clone(),
        ..hull_of(&p, &f, width)
    };
    let mut plain = hull_of(&p, &f, width);
    let s = simplify(&mut hull, &vec![width; p.len()], 0.25);
    // The bump (a cap within 0.5 of +x) is kept as it is; the rest of the sphere simplifies.
    assert!(s.triangles_after * 10 <= s.triangles_before * 7, "{s:?}");
    assert_eq!(hull.targets.len(), 2);
    assert!(hull.targets[1].is_none());
    for w in [0.0, 0.5, 1.0] {
        let worst = worst_deviation(&original, &hull, |h, v| morphed(h, v, &[w, 0.0]));
        assert!(
            worst <= 0.25 * width * 1.1,
            "at weight {w}: {:.3} widths off",
            worst / width
        );
    }
    // Without the deltas kept exact the bump is lost: the check can fail.
    simplify(&mut plain, &vec![width; p.len()], 0.25);
    let delta_at: HashMap<[u32; 3], [f32; 3]> = (0..p.len())
        .map(|v| (original.positions[v].map(f32::to_bits), target[v]))
        .collect();
    plain.targets = vec![Some(
        plain
            .positions
            .iter()
            .map(|q| delta_at[&q.map(f32::to_bits)])
            .collect(),
    )];
    let worst = worst_deviation(&original, &plain, |h, v| morphed(h, v, &[1.0]));
    assert!(worst > 0.25 * width * 1.5, "{:.3}", worst / width);
}

#[test]
fn many_targets_each_held_where_it_moves() {
    let (p, f) = icosphere(4);
    let width = 0.05;
    // 12 targets (more than meshopt's channels would hold as 3 each), each a bump of its own.
    let centres: Vec<Vec3> = (0..12)
        .map(|i| {
            let a = i as f32 * 0.52;
            Vec3::new(a.cos(), (i as f32 * 0.3).sin(), a.sin()).normalize()
        })
        .collect();
    let targets: Vec<Option<Vec<[f32; 3]>>> =
        centres.iter().map(|c| Some(bump(&p, *c, 0.3))).collect();
    let mut hull = hull_of(&p, &f, width);
    hull.targets = targets.clone();
    let original = HullPrimitive {
        targets,
        ..hull_of(&p, &f, width)
    };
    let s = simplify(&mut hull, &vec![width; p.len()], 0.25);
    assert_eq!(s.kept_exact, 0);
    assert!(s.triangles_after < s.triangles_before, "{s:?}");
    for t in [0, 5, 11] {
        let mut w = vec![0.0; 12];
        w[t] = 1.0;
        let worst = worst_deviation(&original, &hull, |h, v| morphed(h, v, &w));
        assert!(
            worst <= 0.25 * width * 1.1,
            "target {t}: {:.3} widths off",
            worst / width
        );
    }
}

#[test]
fn uv_seams_of_a_cutout_hull_stay_and_uvs_stay_close() {
    // A dense sphere cut along a meridian into a UV seam: the vertices at x < 0, z = 0
    // (the seam) get a second copy with u + 1.
    let (p, f) = icosphere(4);
    let width = 0.05;
    let u = |q: Vec3| q.z.atan2(q.x) / std::f32::consts::TAU + 0.5;
    let mut positions = p.clone();
    let mut uvs: Vec<[f32; 2]> = p.iter().map(|q| [u(*q), q.y.acos()]).collect();
    let on_seam = |q: Vec3| q.z.abs() < 1e-6 && q.x < 0.0;
    let mut copy: HashMap<u32, u32> = HashMap::new();
    let mut tris = f.clone();
    for t in tris.iter_mut() {
        // Triangles just below the seam (z < 0) use the copies, with u near 1.
        let below = t.iter().map(|&v| p[v as usize].z).sum::<f32>() < 0.0;
        for v in t.iter_mut() {
            let q = p[*v as usize];
            if below && on_seam(q) {
                *v = *copy.entry(*v).or_insert_with(|| {
                    positions.push(q);
                    uvs.push([uvs[*v as usize][0] + 1.0, uvs[*v as usize][1]]);
                    positions.len() as u32 - 1
                });
            }
        }
    }
    assert!(copy.len() > 10);
    let mut hull = hull_of(&positions, &tris, width);
    hull.uvs = vec![uvs.clone()];
    let original = HullPrimitive {
        uvs: vec![uvs],
        ..hull_of(&positions, &tris, width)
    };
    let s = simplify(&mut hull, &vec![width; positions.len()], 0.25);
    assert!(s.triangles_after < s.triangles_before, "{s:?}");
    // Both copies of every seam vertex are still there, each with its own UV.
    let pairs: std::collections::HashSet<([u32; 3], [u32; 2])> = (0..hull.positions.len())
        .map(|v| {
            (
                hull.positions[v].map(f32::to_bits),
                hull.uvs[0][v].map(f32::to_bits),
            )
        })
        .collect();
    for (&a, &b) in &copy {
        for v in [a, b] {
            let pair = (
                original.positions[v as usize].map(f32::to_bits),
                original.uvs[0][v as usize].map(f32::to_bits),
            );
            assert!(pairs.contains(&pair), "seam vertex {v} merged away");
        }
    }
    // Every hull vertex keeps its own UV (vertices are merged, never moved).
    let all: std::collections::HashSet<([u32; 3], [u32; 2])> = (0..positions.len())
        .map(|v| {
            (
                original.positions[v].map(f32::to_bits),
                original.uvs[0][v].map(f32::to_bits),
            )
        })
        .collect();
    assert!(pairs.iter().all(|p| all.contains(p)));
}

#[test]
fn bad_requests_leave_the_hull_as_it_is() {
    let (p, f) = icosphere(2);
    let before = hull_of(&p, &f, 0.05);
    for (error, clearance) in [
        (0.0, p.len()),
        (1.0, p.len()),
        (f32::NAN, p.len()),
        (0.25, p.len() - 1),
    ] {
        let mut h = hull_of(&p, &f, 0.05);
        let s = simplify(&mut h, &vec![0.05; clearance], error);
        assert_eq!(s.triangles_after, s.triangles_before);
        assert_eq!(
            (h.indices, h.positions),
            (before.indices.clone(), before.positions.clone())
        );
    }
    // Widths of 0 everywhere: nothing to simplify, only reordered.
    let mut h = hull_of(&p, &f, 0.05);
    let s = simplify(&mut h, &vec![0.0; p.len()], 0.25);
    assert_eq!(s.triangles_after, s.triangles_before);
}

#[test]
fn clearance_bands_hold_each_vertex_to_its_own_width() {
    let (band, least) = bands(&[1.0, 0.9, 0.7, 0.5, 0.0, 1.0 / 32.0]);
    assert_eq!(band, vec![0, 0, 1, 2, -1, -1]);
    assert_eq!(&least[..3], &[Some(0.9), Some(0.7), Some(0.5)]);
    // A sphere whose upper half has a quarter of the width: there the surface moves by at
    // most a quarter as much.
    let (p, f) = icosphere(5);
    let widths: Vec<f32> = p
        .iter()
        .map(|q| if q.y > 0.0 { 0.0125 } else { 0.05 })
        .collect();
    let mut hull = hull_of(&p, &f, 0.0);
    hull.positions = p
        .iter()
        .zip(&widths)
        .map(|(q, w)| (*q * (1.0 + w)).to_array())
        .collect();
    simplify(&mut hull, &widths, 0.25);
    for t in triangles_of(&hull) {
        let w = if t.iter().all(|q| q.y > 0.0) {
            0.0125
        } else {
            0.05
        };
        for q in samples(&t) {
            let d = q.length() - 1.0;
            if t.iter().all(|q| q.y > 0.0) || t.iter().all(|q| q.y <= 0.0) {
                assert!(d >= 0.75 * w && d <= 1.25 * w * 1.0001, "{d} against {w}");
            }
        }
    }
}
