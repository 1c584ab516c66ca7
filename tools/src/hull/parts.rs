//! Parts: the connected components of a welded surface, and the local feature size of its
//! solids. An artist thins the line on thin features (a window frame, a railing, a hose, a
//! rope, a handle's neck); celhull limits the line at every vertex to a share of the local size
//! there (`--max-width-frac-of-part`, see `bake::widths`).
//!
//! The local size of a solid at a vertex is its *shape diameter* (Shapiro's shape diameter
//! function): the median length of a cone of rays cast inward, against the vertex normal, to
//! the far side of the part (a rail's depth, a rope's diameter, a wall's thickness). Where
//! that is thin, the narrowest chord through the part in the surface's plane, from the middle
//! of that span, counts too, and the size is the larger of the two: a feature is thin where it
//! is thin in two directions (rails, ropes, straps, necks) or in all three (knobs), not where
//! only its wall is (a cup, a bowl, a shell seen from outside, whose line is drawn against
//! what lies beyond it, not across the wall). Rays only look as far as the size that could
//! still limit the line (the vertex's reach), so a thick part costs one short ray a sample.
//!
//! Samples: one vertex per cell of a grid half a reach wide (and per part) is measured, and
//! every vertex of the cell takes its size; the line is then tapered along the surface (see
//! `bake::widths`), so the cells do not show.
//!
//! Most samples are not thin, and a sample whose nearby faces all face its way (within 87
//! degrees of its normal) cannot be: a ray only leaves through a face turned along it. Those
//! are told from the boxes of their cells' normals, without a ray.

use super::rays::{SurfaceRays, straight_in};
use super::samples::{Faces, Samples};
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

/// The half-angle of the cone of rays of the shape diameter, in degrees.
pub const CONE_DEGREES: f32 = 25.0;

/// The local size of every welded vertex of the solid parts of a surface (`positions` in
/// world units, `triangles`, `parts`), measured up to `reach[v]` (a vertex that far from any
/// far side, or with a reach of 0, gets `f32::INFINITY`: not limited). `skip[v]` leaves
/// vertices out (cards, measured in their own plane by [`cards`](super::cards)); rays only
/// meet their own part's triangles, and none of the skipped ones. `mirrored`: the positions
/// are mirrored from the winding's space (a node with a negative determinant).
///
/// Cost: one pass over the triangles (a hash of their cells, skipped where a face shares its
/// predecessor's), then per sample a look at the normals of the cells its straight-in rays
/// span. Only where that cannot show the sample thick: the BVH's boxes and build (a box per
/// 8 triangles, 8 bytes a triangle), and one or two short rays per sample (six more and six
/// chords where it is thin), in parallel: O(T + samples log T), deterministic for any thread
/// count. A part thicker everywhere than its reach (the 1M knot) casts no ray at all.
pub fn solid_sizes(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    parts: &Components,
    reach: &[f32],
    skip: &[bool],
    mirrored: bool,
) -> Vec<f32> {
    // Allocated only where returned: at the end, after the BVH is let go.
    let unlimited = || vec![f32::INFINITY; positions.len()];
    let measured = |v: usize| reach[v] > 0.0 && !skip.get(v).copied().unwrap_or(false);
    let widest = (0..positions.len())
        .filter(|&v| measured(v))
        .map(|v| reach[v])
        .fold(0.0f32, f32::max);
    if widest.is_nan() || widest <= 0.0 {
        return unlimited();
    }
    let faces = Faces {
        positions,
        triangles,
        part_of: &parts.of,
        reach,
        measured: &measured,
        mirrored,
    };
    let mut samples = Samples::new(&faces, widest);
    if samples.triangle.is_empty() {
        return unlimited();
    }
    let sign = if mirrored { -1.0 } else { 1.0 };
    // Where the faces about a sample all face its way, its straight-in rays meet no far side
    // (see `Samples::clear`): the sample is not thin, and no ray is cast. On a thick part
    // that is every sample, and the BVH is not even built.
    let clear: Vec<bool> = (0..samples.triangle.len())
        .into_par_iter()
        .map(|k| {
            let t = triangles[samples.triangle[k] as usize];
            samples.clear(k, positions, t, parts.of[t[0] as usize], sign)
        })
        .collect();
    if clear.iter().all(|&c| c) {
        return unlimited();
    }
    // The BVH takes only the faces that the other samples' rays could meet (the same answers
    // as over every face: a ray's answer is the nearest face it meets).
    let mut near = vec![false; samples.triangle.len()];
    let reached: Vec<Option<Vec<u32>>> = (0..samples.triangle.len())
        .into_par_iter()
        .filter(|&k| !clear[k])
        .map(|k| {
            let t = triangles[samples.triangle[k] as usize];
            samples.reached(k, positions, t, parts.of[t[0] as usize])
        })
        .collect();
    let every = samples.unplaced || reached.iter().any(Option::is_none);
    for list in reached.iter().flatten() {
        for &o in list {
            near[o as usize] = true;
        }
    }
    drop(reached);
    if !every {
        let rayed: Vec<u32> = (0..samples.triangle.len() as u32)
            .filter(|&k| !clear[k as usize])
            .collect();
        samples.narrow_wide(&rayed, positions, triangles, &parts.of);
    }
    samples.free_cells();
    let rays = SurfaceRays::new(
        positions,
        triangles,
        &parts.of,
        |t| {
            let k = samples.of[t];
            measured(triangles[t][0] as usize)
                && (every || k == u32::MAX || near[k as usize] || samples.wide_face(t))
        },
        mirrored,
    );
    let measured_sizes: Vec<f32> = (0..samples.triangle.len())
        .into_par_iter()
        .map(|k| {
            if clear[k] {
                return f32::INFINITY;
            }
            let t = triangles[samples.triangle[k] as usize];
            let [a, b, c] = t.map(|v| positions[v as usize]);
            let inward = -((b - a).cross(c - a) * sign).normalize_or_zero();
            if inward == Vec3::ZERO {
                return f32::INFINITY;
            }
            let centre = (a + b + c) / 3.0;
            shape_diameter(
                &rays,
                centre,
                inward,
                samples.reach[k],
                parts.of[t[0] as usize],
            )
        })
        .collect();
    drop(rays);
    let mut sizes = unlimited();
    // Each vertex takes the least size of the faces around it: at a neck's or a rail's edge
    // (a vertex whose normal leans between two faces), the thin feature's.
    for (t, &k) in triangles.iter().zip(&samples.of) {
        if k != u32::MAX {
            for &v in t {
                let s = &mut sizes[v as usize];
                *s = s.min(measured_sizes[k as usize]);
            }
        }
    }
    sizes
}

/// The local size of a solid at a point on its surface (`inward`: against its normal, unit),
/// measured up to `reach` (`f32::INFINITY` beyond): the median of a cone of rays to the part's
/// far side (the shape diameter), and where that is thin, the larger of it and the narrowest
/// chord through the part in the surface's plane, from the middle of the span (see the
/// module doc).
pub fn shape_diameter(rays: &SurfaceRays, p: Vec3, inward: Vec3, reach: f32, part: u32) -> f32 {
    let tmin = reach * 1e-3;
    let (sin, cos) = CONE_DEGREES.to_radians().sin_cos();
    // The cone's rays are at most 1 / cos longer than the centre's across a slab.
    let far = reach / cos;
    let t1 = inward.any_orthonormal_vector();
    let t2 = inward.cross(t1);
    // The ray straight in must meet the far side within the reach: at the rim of a thin wall
    // the cone's tilted rays meet the wall's faces close by, but the part is not thin there. A
    // ray that runs exactly into an edge of the far side can slip between its two faces: one
    // half a degree off stands in for it.
    let [straight, off] = straight_in(inward);
    let Some(centre) = rays
        .exit(p, straight, tmin, reach, part)
        .or_else(|| rays.exit(p, off, tmin, reach, part))
    else {
        return f32::INFINITY;
    };
    let mut lengths = [f32::INFINITY; 7];
    lengths[0] = centre;
    for (k, l) in lengths[1..].iter_mut().enumerate() {
        let (s, c) = (k as f32 * std::f32::consts::FRAC_PI_3).sin_cos();
        let d = (inward * cos + (t1 * c + t2 * s) * sin).normalize();
        *l = rays.exit(p, d, tmin, far, part).unwrap_or(f32::INFINITY);
    }
    lengths.sort_by(f32::total_cmp);
    let diameter = lengths[3];
    if diameter >= reach {
        return f32::INFINITY;
    }
    // The narrowest of six chords 30 degrees apart, through the middle of the span (at most
    // 1 / cos 15 degrees, 3.5%, longer than the narrowest of all).
    let mid = p + inward * (centre / 2.0);
    let chord = (0..6)
        .map(|k| {
            let (s, c) = (k as f32 * std::f32::consts::FRAC_PI_6).sin_cos();
            let d = t1 * c + t2 * s;
            let there = rays.exit(mid, d, 0.0, reach, part).unwrap_or(reach);
            let back = rays.exit(mid, -d, 0.0, reach, part).unwrap_or(reach);
            there + back
        })
        .fold(f32::INFINITY, f32::min);
    let size = diameter.max(chord);
    if size >= reach { f32::INFINITY } else { size }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box of half sizes `h` centred at `c` (8 vertices, 12 triangles, outward).
    fn cuboid(h: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p: Vec<Vec3> = crate::hull::test_shapes::cube_corners()
            .into_iter()
            .map(|v| h * v)
            .collect();
        (p, crate::hull::test_shapes::CUBE_TRIANGLES.to_vec())
    }

    /// A closed cylinder of radius `r` along x, `length` long, `n` sides and `rings` rings, its
    /// ends capped by fans to a centre vertex.
    pub(crate) fn cylinder(r: f32, length: f32, n: u32, rings: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        for i in 0..=rings {
            let x = length * (i as f32 / rings as f32 - 0.5);
            for j in 0..n {
                let a = std::f32::consts::TAU * j as f32 / n as f32;
                p.push(Vec3::new(x, r * a.cos(), r * a.sin()));
            }
        }
        let mut t = Vec::new();
        for i in 0..rings {
            for j in 0..n {
                let (a, b) = (i * n + j, i * n + (j + 1) % n);
                t.push([a, b, b + n]);
                t.push([a, b + n, a + n]);
            }
        }
        let (left, right) = (p.len() as u32, p.len() as u32 + 1);
        p.push(Vec3::new(-length / 2.0, 0.0, 0.0));
        p.push(Vec3::new(length / 2.0, 0.0, 0.0));
        for j in 0..n {
            let (a, b) = (j, (j + 1) % n);
            t.push([left, b, a]);
            t.push([right, rings * n + a, rings * n + b]);
        }
        (p, t)
    }

    fn sizes_of(p: &[Vec3], t: &[[u32; 3]], reach: f32) -> Vec<f32> {
        let parts = components(p.len(), t);
        solid_sizes(p, t, &parts, &vec![reach; p.len()], &[], false)
    }

    #[test]
    fn a_cylinder_of_radius_r_is_2r_across() {
        let (p, t) = cylinder(0.1, 4.0, 32, 40);
        let sizes = sizes_of(&p, &t, 1.0);
        // Every vertex of its side, away from the ends, measures its diameter.
        for (v, s) in sizes.iter().enumerate() {
            if p[v].x.abs() < 1.6 && glam::Vec2::new(p[v].y, p[v].z).length() > 0.09 {
                assert!((s - 0.2).abs() < 0.02, "vertex {v} at {}: {s}", p[v]);
            }
        }
        // Measured only up to its reach: a reach below the diameter sees nothing thin.
        assert!(sizes_of(&p, &t, 0.15).iter().all(|s| s.is_infinite()));
    }

    #[test]
    fn a_wall_is_not_thin() {
        // A slab 4 x 4 across and 0.1 deep: thin through, but wide across (a wall, a cup).
        let (p, t) = cuboid(Vec3::new(2.0, 2.0, 0.05));
        assert!(sizes_of(&p, &t, 1.0).iter().all(|s| s.is_infinite()));
    }

    /// A sphere of radius `r`, `rings` rings of `2 rings` sides, outward (the poles not
    /// welded: their rings of one point have faces of no area).
    fn sphere(r: f32, rings: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let sides = 2 * rings;
        let mut p = Vec::new();
        for i in 0..=rings {
            let (st, ct) = (std::f32::consts::PI * i as f32 / rings as f32).sin_cos();
            for j in 0..sides {
                let (sp, cp) = (std::f32::consts::TAU * j as f32 / sides as f32).sin_cos();
                p.push(Vec3::new(st * cp, st * sp, ct) * r);
            }
        }
        let mut t = Vec::new();
        for i in 0..rings {
            for j in 0..sides {
                let (a, b) = (i * sides + j, i * sides + (j + 1) % sides);
                t.push([a, a + sides, b + sides]);
                t.push([a, b + sides, b]);
            }
        }
        (p, t)
    }

    /// The share of the samples of (`p`, `t`) that [`Samples::clear`] shows not thin, and the
    /// sizes [`solid_sizes`] finds, at `reach`.
    fn clear_share(p: &[Vec3], t: &[[u32; 3]], reach: f32) -> (f32, Vec<f32>) {
        let parts = components(p.len(), t);
        let reaches = vec![reach; p.len()];
        let faces = Faces {
            positions: p,
            triangles: t,
            part_of: &parts.of,
            reach: &reaches,
            measured: &|_| true,
            mirrored: false,
        };
        let s = Samples::new(&faces, reach);
        let clear = (0..s.triangle.len())
            .filter(|&k| {
                let f = t[s.triangle[k] as usize];
                s.clear(k, p, f, parts.of[f[0] as usize], 1.0)
            })
            .count();
        (
            clear as f32 / s.triangle.len() as f32,
            sizes_of(p, t, reach),
        )
    }

    #[test]
    fn thick_parts_cast_no_ray_and_thin_ones_do() {
        // Radius 1 against a reach of 0.1: the faces near a sample face its way (but for a
        // few among the poles' slivers).
        let (p, t) = sphere(1.0, 128);
        let (share, sizes) = clear_share(&p, &t, 0.1);
        assert!(share > 0.99, "{share}");
        assert!(sizes.iter().all(|s| s.is_infinite()));
        // A cylinder of radius 0.1 against a reach of 1: the far side is near everywhere.
        let (p, t) = cylinder(0.1, 4.0, 32, 40);
        assert_eq!(clear_share(&p, &t, 1.0).0, 0.0);
        // A box whose faces are each one cell or more (large faces), 0.5 thick against a
        // reach of 1: thin, and not cleared; 4 thick against 0.1, cleared but at its edges.
        let (p, t) = cuboid(Vec3::new(0.25, 0.25, 2.0));
        assert_eq!(clear_share(&p, &t, 1.0).0, 0.0);
        let (p, t) = cuboid(Vec3::splat(2.0));
        let (share, sizes) = clear_share(&p, &t, 0.1);
        assert!(share > 0.0, "{share}");
        assert!(sizes.iter().all(|s| s.is_infinite()));
    }

    #[test]
    fn components_are_numbered_by_their_lowest_vertex() {
        let c = components(6, &[[3, 4, 5], [0, 1, 2]]);
        assert_eq!(c.of, vec![0, 0, 0, 1, 1, 1]);
        assert_eq!(c.count, 2);
    }
}
