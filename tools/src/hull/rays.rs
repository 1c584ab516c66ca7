//! Rays against a welded surface, for the local feature size (see [`parts`](super::parts)): a
//! BVH from the `obvhs` crate over runs of consecutive triangles, and the nearest face a ray
//! leaves the surface's solid through.
//!
//! The BVH's leaves are runs of [`RUN`] consecutive triangles, not single triangles: meshes
//! are stored in a spatially coherent order (a DCC tool's, or meshopt's vertex cache order),
//! so a run is a small patch, and a BVH over 1M triangles is built over 125k boxes (15 ms here
//! against 1.3 s for one over every triangle). The triangle test is celhull's own (Möller and
//! Trumbore in f32), and a ray's answer is the least distance over the triangles it tests, so
//! it does not depend on the BVH's shape, nor on which thread asks.

use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::ploc::{PlocBuilder, PlocSearchDistance, SortPrecision};
use obvhs::ray::{Ray, RayHit};

/// How far outside a triangle, in barycentric terms, a ray still meets it.
const EDGE_SLACK: f32 = 1e-5;

/// Triangles per BVH leaf: a run of consecutive triangles.
pub const RUN: usize = 8;

/// The triangles of some groups of a surface (its connected parts), ready for rays.
pub struct SurfaceRays<'a> {
    /// The surface's positions and triangles, borrowed: the BVH's leaves name triangles, so
    /// that the rays cost 8 bytes a triangle beside the surface (not a copy of its corners).
    positions: &'a [Vec3],
    triangles: &'a [[u32; 3]],
    /// The triangles taken, in surface order (degenerate and non-finite ones left out).
    taken: Vec<u32>,
    /// Per vertex, the group of the triangles whose first vertex it is (borrowed, not a list
    /// per taken triangle: 4 bytes a triangle less where the feature-size limit peaks).
    group_of: &'a [u32],
    /// Over the runs of `corners`.
    bvh: Option<Bvh2>,
    /// The surface's winding is mirrored (a node with a negative determinant): its outward
    /// normals are the other way round.
    mirrored: bool,
}

impl<'a> SurfaceRays<'a> {
    /// The triangles of `triangles` (over `positions`) that `take` takes, each of the group
    /// `group_of` gives its first vertex. `mirrored`: the positions are mirrored from the
    /// winding's space.
    ///
    /// Cost: one pass over the triangles, then a PLOC build over one box per [`RUN`]
    /// triangles (a radix sort by Morton code and a linear pass per level).
    pub fn new(
        positions: &'a [Vec3],
        triangles: &'a [[u32; 3]],
        group_of: &'a [u32],
        take: impl Fn(usize) -> bool,
        mirrored: bool,
    ) -> SurfaceRays<'a> {
        let mut taken = Vec::new();
        for (i, t) in triangles.iter().enumerate() {
            if !take(i) {
                continue;
            }
            let c = t.map(|v| positions[v as usize]);
            let n = (c[1] - c[0]).cross(c[2] - c[0]);
            if n.is_finite() && n.length_squared() > 0.0 {
                taken.push(i as u32);
            }
        }
        // The capacity doubling leaves up to as much again unused while the BVH is built.
        taken.shrink_to_fit();
        let boxes: Vec<Aabb> = taken
            .chunks(RUN)
            .map(|run| {
                let mut b = Aabb::empty();
                for &t in run {
                    for v in triangles[t as usize] {
                        b.extend(Vec3A::from(positions[v as usize]));
                    }
                }
                // Padded: obvhs's slab test takes a ray along a box's face (a direction with
                // an exact 0, an axis-aligned normal) for one that misses it.
                let pad = (b.max - b.min).max_element() * 1e-4
                    + b.min.abs().max(b.max.abs()).max_element() * 1e-6;
                Aabb::new(b.min - pad, b.max + pad)
            })
            .collect();
        let bvh = (!boxes.is_empty()).then(|| {
            PlocBuilder::with_capacity(boxes.len()).build(
                PlocSearchDistance::Minimum,
                &boxes,
                (0..boxes.len() as u32).collect(),
                SortPrecision::U64,
                0,
            )
        });
        SurfaceRays {
            positions,
            triangles,
            taken,
            group_of,
            bvh,
            mirrored,
        }
    }

    /// The distance along unit `dir` from `origin`, within (`tmin`, `tmax`), to the nearest
    /// triangle of `group` that the ray leaves the solid through (its outward normal along
    /// the ray: the far side of the part, seen from inside), if any.
    pub fn exit(&self, origin: Vec3, dir: Vec3, tmin: f32, tmax: f32, group: u32) -> Option<f32> {
        let bvh = self.bvh.as_ref()?;
        if !(origin.is_finite() && dir.is_finite() && tmax > tmin) {
            return None;
        }
        let ray = Ray::new(origin.into(), dir.into(), tmin, tmax);
        let mut hit = RayHit::none();
        let found = bvh.ray_traverse(ray, &mut hit, |r, id| {
            let run = bvh.primitive_indices[id] as usize;
            let end = ((run + 1) * RUN).min(self.taken.len());
            let mut best = f32::INFINITY;
            for i in run * RUN..end {
                let t = self.triangles[self.taken[i] as usize];
                if self.group_of[t[0] as usize] != group {
                    continue;
                }
                let corners = t.map(|v| self.positions[v as usize]);
                if let Some(t) = leaving(origin, dir, corners, self.mirrored)
                    && t > r.tmin
                    && t < r.tmax
                    && t < best
                {
                    best = t;
                }
            }
            best
        });
        found.then_some(hit.t)
    }
}

/// The distance along `dir` from `origin` to triangle (a, b, c) where the ray leaves through
/// it (its outward normal, by the winding, along `dir`; `mirrored` turns that round), by
/// Möller and Trumbore.
fn leaving(origin: Vec3, dir: Vec3, [a, b, c]: [Vec3; 3], mirrored: bool) -> Option<f32> {
    let (e1, e2) = (b - a, c - a);
    let p = dir.cross(e2);
    let det = e1.dot(p);
    // det = -dir . (e1 x e2): negative where the ray goes out through the face's front.
    if det.is_nan() || det.abs() <= f32::MIN_POSITIVE || (det < 0.0) == mirrored {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - a;
    // A hair of slack at the edges: a ray aimed exactly at an edge between two faces (a box's
    // corner looks along its diagonal at the opposite edge) meets both, not neither.
    let u = s.dot(p) * inv;
    if !(-EDGE_SLACK..=1.0 + EDGE_SLACK).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < -EDGE_SLACK || u + v > 1.0 + EDGE_SLACK {
        return None;
    }
    Some(e2.dot(q) * inv)
}

/// The two rays [`shape_diameter`](super::parts::shape_diameter) casts straight in first, along unit `inward`: `inward`
/// itself, and one half a degree off it, for a ray that runs exactly into an edge of the far
/// side and slips between its two faces.
pub fn straight_in(inward: Vec3) -> [Vec3; 2] {
    let t1 = inward.any_orthonormal_vector();
    let t2 = inward.cross(t1);
    let (s, c) = 0.5f32.to_radians().sin_cos();
    [
        inward,
        (inward * c + (t1 + t2) * (s / 2f32.sqrt())).normalize(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_leaves_a_cube_through_its_far_face_only() {
        let p = crate::hull::test_shapes::cube_corners();
        let t = crate::hull::test_shapes::CUBE_TRIANGLES;
        let rays = SurfaceRays::new(&p, &t, &[0; 8], |_| true, false);
        // From the centre of the -x face inward: out through the +x face, 2 away.
        let d = rays.exit(Vec3::new(-1.0, 0.0, 0.0), Vec3::X, 1e-4, 10.0, 0);
        assert!((d.unwrap() - 2.0).abs() < 1e-5, "{d:?}");
        // Outward from the same point: the ray enters nothing it could leave.
        assert_eq!(
            rays.exit(Vec3::new(-1.0, 0.0, 0.0), -Vec3::X, 1e-4, 10.0, 0),
            None
        );
        // Not far enough, or another group.
        assert_eq!(
            rays.exit(Vec3::new(-1.0, 0.0, 0.0), Vec3::X, 1e-4, 1.5, 0),
            None
        );
        assert_eq!(
            rays.exit(Vec3::new(-1.0, 0.0, 0.0), Vec3::X, 1e-4, 10.0, 1),
            None
        );
        // Mirrored: the faces' outward sides are the other way round.
        let mirrored = SurfaceRays::new(&p, &t, &[0; 8], |_| true, true);
        assert_eq!(
            mirrored.exit(Vec3::new(-1.0, 0.0, 0.0), Vec3::X, 1e-4, 10.0, 0),
            None
        );
    }
}
