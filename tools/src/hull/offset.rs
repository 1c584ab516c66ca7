//! Pass 4, offset: push every welded vertex out along its outline direction by the outline
//! width, measured in world space, and map the result back into the mesh's own space, so that
//! node scale (uniform or not) and skin bind poses do not change the line's thickness.

use crate::hull::directions::{self, DirectionOptions, Directions};
use crate::hull::emit::{PerKind, RIM_FOLD_DEGREES};
use glam::{Mat3, Mat4, Vec3};
use rayon::prelude::*;

/// How a mesh's vertices reach world space.
#[derive(Debug, Clone)]
pub enum Placement {
    /// One matrix for all vertices: the world transform of the node that shows the mesh.
    Rigid(Mat4),
    /// Skinned in its bind pose: per joint, the joint's world matrix times its inverse bind
    /// matrix; vertices blend them by their weights.
    Skinned(Vec<Mat4>),
}

impl Placement {
    /// How many world units one mesh unit is, on average (the cube root of the determinant;
    /// for a skin, the mean over its joints): converts lengths given in scene units.
    pub fn mean_scale(&self) -> f32 {
        let scale = |m: &Mat4| Mat3::from_mat4(*m).determinant().abs().cbrt();
        let s = match self {
            Placement::Rigid(m) => scale(m),
            Placement::Skinned(joints) => {
                let scales: Vec<f32> = joints.iter().map(scale).filter(|s| *s > 0.0).collect();
                scales.iter().sum::<f32>() / scales.len().max(1) as f32
            }
        };
        if s.is_finite() && s > 0.0 { s } else { 1.0 }
    }
}

/// Skin data per welded vertex: joint indices and weights of each JOINTS_n/WEIGHTS_n set.
pub struct SkinWeights<'a> {
    /// JOINTS_n per set.
    pub joints: &'a [Vec<[u16; 4]>],
    /// WEIGHTS_n per set.
    pub weights: &'a [Vec<[f32; 4]>],
}

/// The mesh-space offset of every welded vertex, for each kind of hull vertex.
pub struct Offsets {
    /// `front`: the offset to add to each welded position (the inverted hull). `back`: for the
    /// vertices asked for in `back_for`, the offset straight behind the surface (a card's back
    /// hull); zero elsewhere, empty when none was asked for. `outer`: for the boundary vertices
    /// asked for in `back_for`, the offset across the boundary in the surface's plane (the
    /// outer edge of a card's rim); zero elsewhere, empty likewise; `fold` and `fold_other`
    /// likewise, the outer edges of the rim's band folded out of the plane towards the front
    /// and the back (see `RIM_FOLD_DEGREES`). `inner`: always empty (the inner edge of a rim
    /// stays on the body).
    pub offsets: PerKind<Vec<Vec3>>,
    /// Statistics of the directions pass (without its per-vertex directions where a mesh
    /// under a similarity has no card back: they became the front offsets in place).
    pub directions: Directions,
}

/// Whether `a` is a rotation (or mirror) times a uniform scale; returns the scale.
fn similarity_scale(a: &Mat3) -> Option<f32> {
    let g = a.transpose() * *a;
    let s2 = (g.x_axis.x + g.y_axis.y + g.z_axis.z) / 3.0;
    let tolerance = 1e-5 * s2;
    let off = [g.x_axis.y, g.x_axis.z, g.y_axis.z];
    let diag = [g.x_axis.x, g.y_axis.y, g.z_axis.z];
    let ok = s2 > 0.0
        && off.iter().all(|v| v.abs() <= tolerance)
        && diag.iter().all(|v| (v - s2).abs() <= tolerance);
    ok.then(|| s2.sqrt())
}

/// The linear map from mesh space to world space at each vertex (bind pose for skins).
fn linear_maps(placement: &Placement, count: usize, skin: Option<&SkinWeights>) -> Vec<Mat4> {
    match (placement, skin) {
        (Placement::Skinned(joints), Some(skin)) => (0..count)
            .into_par_iter()
            .with_min_len(4096)
            .map(|v| {
                let mut m = Mat4::ZERO;
                for (j, w) in skin.joints.iter().zip(skin.weights) {
                    for k in 0..4 {
                        let weight = w[v][k];
                        if weight != 0.0
                            && let Some(joint) = joints.get(j[v][k] as usize)
                        {
                            m += *joint * weight;
                        }
                    }
                }
                if m.determinant().abs() > f32::MIN_POSITIVE {
                    m
                } else {
                    Mat4::IDENTITY
                }
            })
            .collect(),
        (Placement::Rigid(m), _) => vec![*m; 1],
        (Placement::Skinned(_), None) => vec![Mat4::IDENTITY; 1],
    }
}

/// Everything the offset pass needs besides the positions (fixed for a mesh and its targets).
pub struct MeshSetup<'a> {
    /// How the mesh reaches world space.
    pub placement: &'a Placement,
    /// The welded triangles.
    pub triangles: &'a [[u32; 3]],
    /// Skin weights per welded vertex, for skinned placements.
    pub skin: Option<&'a SkinWeights<'a>>,
    /// Per-vertex width factors.
    pub factors: Option<&'a [f32]>,
    /// World-space width.
    pub width: f32,
    /// Face weighting and boundary tilt.
    pub directions: DirectionOptions<'a>,
}

/// Offsets for the welded surface `positions` (and `settings.triangles`): the width in world
/// units times the per-vertex factor, along the world-space outline direction, mapped back;
/// and, for the vertices in `back_for`, the offsets of a card's back hull and rim.
///
/// Cost: one directions pass (O(triangles)); for non-similarity transforms and skins, one more
/// copy of the positions in world space.
pub fn offsets(setup: &MeshSetup, positions: &[Vec3], back_for: &[bool]) -> Offsets {
    // A node that scales to nothing (or a matrix that is not a transform) has no inverse to
    // map world offsets back with: offset in the mesh's own units, as if it were not there.
    let singular = |m: &Mat4| {
        let d = Mat3::from_mat4(*m).determinant();
        !(d.is_finite() && d.abs() > f32::MIN_POSITIVE)
    };
    let identity = Placement::Rigid(Mat4::IDENTITY);
    let placement = match setup.placement {
        Placement::Rigid(m) if singular(m) => &identity,
        other => other,
    };
    if let Placement::Rigid(m) = placement
        && let Some(scale) = similarity_scale(&Mat3::from_mat4(*m))
    {
        return similar_offsets(setup, positions, back_for, scale);
    }
    mapped_offsets(setup, placement, positions, back_for)
}

/// [`offsets`] under a rotation and uniform `scale`, which keep angles: directions in mesh
/// space, the width divided by the scale.
fn similar_offsets(
    setup: &MeshSetup,
    positions: &[Vec3],
    back_for: &[bool],
    scale: f32,
) -> Offsets {
    let factor = |v: usize| setup.factors.map_or(1.0, |f| f[v]);
    let width = setup.width;
    let mut dirs = directions::directions(positions, setup.triangles, &setup.directions, back_for);
    let offset = |v: usize, d: Vec3| d * (width * factor(v) * dirs.lengths[v] / scale);
    let wants_back = back_for.iter().any(|&b| b);
    let offsets: Vec<Vec3> = if wants_back {
        (dirs.directions.iter().enumerate())
            .map(|(v, d)| offset(v, *d))
            .collect()
    } else {
        // Without a back to offset, nothing reads the directions after this: they become the
        // offsets in place (12 bytes a vertex less where a big mesh's bake peaks).
        let mut offsets = std::mem::take(&mut dirs.directions);
        for (v, d) in offsets.iter_mut().enumerate() {
            *d = offset(v, *d);
        }
        offsets
    };
    let card = if wants_back {
        (0..offsets.len())
            .map(|v| {
                if !back_for[v] {
                    return CardOffsets::default();
                }
                let k = width * factor(v) / scale;
                let normal = dirs.normal(v);
                CardOffsets {
                    back: -normal * (k * dirs.back_lengths[v]),
                    rim: rim_offsets(dirs.across(v), normal, k, |d| d),
                }
            })
            .collect()
    } else {
        Vec::new()
    };
    finite(Offsets {
        offsets: per_kind(offsets, card),
        directions: dirs,
    })
}

/// [`offsets`] under any other `placement` (non-uniform scale, shear, skins): directions of
/// the surface in world space, each offset mapped back through its vertex's linear map.
fn mapped_offsets(
    setup: &MeshSetup,
    placement: &Placement,
    positions: &[Vec3],
    back_for: &[bool],
) -> Offsets {
    let factor = |v: usize| setup.factors.map_or(1.0, |f| f[v]);
    let wants_back = back_for.iter().any(|&b| b);
    let mut maps = linear_maps(placement, positions.len(), setup.skin);
    // A mirroring node turns the world-space winding over, and with it every cross product and
    // fold test: mirror once more (in x) so that the world copy keeps the mesh's orientation.
    if let [only] = maps.as_mut_slice()
        && only.determinant() < 0.0
    {
        *only = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)) * *only;
    }
    let map = |v: usize| &maps[if maps.len() == 1 { 0 } else { v }];
    let world: Vec<Vec3> = positions
        .par_iter()
        .enumerate()
        .with_min_len(4096)
        .map(|(v, p)| map(v).transform_point3(*p))
        .collect();
    let dirs = directions::directions(&world, setup.triangles, &setup.directions, back_for);
    // World-space offsets of vertex v mapped back: along its direction, behind the surface and
    // across the boundary.
    let all = |v: usize| -> (Vec3, CardOffsets) {
        let a = Mat3::from_mat4(*map(v));
        // Cross products of triangles mirrored by their skin point inward: flip them back out
        // (their fold lengths are then those of the other side; mirrored skins are rare).
        let flip = if a.determinant() < 0.0 { -1.0 } else { 1.0 };
        let k = setup.width * factor(v);
        let inv = a.inverse();
        let front = inv * (dirs.directions[v] * (flip * k * dirs.lengths[v]));
        if !(wants_back && back_for[v]) {
            return (front, CardOffsets::default());
        }
        let normal = dirs.normal(v) * flip;
        let back = inv * (-normal * (k * dirs.back_lengths[v]));
        let rim = rim_offsets(dirs.across(v), normal, k, |d| inv * d);
        (front, CardOffsets { back, rim })
    };
    let (offsets, card): (Vec<Vec3>, Vec<CardOffsets>) = (0..positions.len())
        .into_par_iter()
        .with_min_len(4096)
        .map(all)
        .unzip();
    let card = if wants_back { card } else { Vec::new() };
    finite(Offsets {
        offsets: per_kind(offsets, card),
        directions: dirs,
    })
}

/// A card vertex's offsets: behind it, and its rim's outer edges.
#[derive(Clone, Copy, Default)]
struct CardOffsets {
    back: Vec3,
    /// The flat band's outer edge, the folded band's, the other side's folded band's.
    rim: [Vec3; 3],
}

/// The outer edges of a card rim's bands at a vertex on its boundary (zero elsewhere), in
/// world space before `to_mesh`: the width `k` across the boundary in the card's plane (mitered
/// at corners, so that the band is the width along each edge), and the same turned
/// [`RIM_FOLD_DEGREES`] out of the plane towards each side of the card (`normal` points to the
/// side the rim faces), so that the folded edge stays the width away from the card's edge.
fn rim_offsets(
    across: Option<(Vec3, f32)>,
    normal: Vec3,
    k: f32,
    to_mesh: impl Fn(Vec3) -> Vec3,
) -> [Vec3; 3] {
    let Some((d, miter)) = across else {
        return [Vec3::ZERO; 3];
    };
    let (sin, cos) = RIM_FOLD_DEGREES.to_radians().sin_cos();
    let d = d * miter;
    [
        to_mesh(d * k),
        to_mesh((d * cos + normal * sin) * k),
        to_mesh((d * cos - normal * sin) * k),
    ]
}

/// The offsets by kind, from the front offsets and the card offsets (empty: no cards).
fn per_kind(front: Vec<Vec3>, card: Vec<CardOffsets>) -> PerKind<Vec<Vec3>> {
    PerKind {
        front,
        back: card.iter().map(|c| c.back).collect(),
        inner: Vec::new(),
        outer: card.iter().map(|c| c.rim[0]).collect(),
        fold: card.iter().map(|c| c.rim[1]).collect(),
        fold_other: card.iter().map(|c| c.rim[2]).collect(),
    }
}

/// Offsets that overflowed (a joint matrix close to singular, extreme coordinates) become
/// zero: the vertex stays on the surface, and no NaN reaches the file.
fn finite(mut o: Offsets) -> Offsets {
    for list in [
        &mut o.offsets.front,
        &mut o.offsets.back,
        &mut o.offsets.outer,
        &mut o.offsets.fold,
        &mut o.offsets.fold_other,
    ] {
        for v in list.iter_mut().filter(|v| !v.is_finite()) {
            *v = Vec3::ZERO;
        }
    }
    o
}

/// How much an instance at `other` would scale a width baked for `first` (1 = same), taken as
/// the largest ratio of the two transforms' stretch along any axis of the first.
pub fn scale_ratio(first: &Mat4, other: &Mat4) -> f32 {
    let a = Mat3::from_mat4(*first);
    let b = Mat3::from_mat4(*other);
    let inv = a.inverse();
    let m = b * inv;
    let g = m.transpose() * m;
    // Eigenvalues of g bound the stretch; the trace/3 and the axis norms are enough to spot a
    // difference (we only warn).
    [g.x_axis.x, g.y_axis.y, g.z_axis.z]
        .iter()
        .map(|s| s.sqrt())
        .fold(1.0f32, |worst, s| {
            if (s - 1.0).abs() > (worst - 1.0).abs() {
                s
            } else {
                worst
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn octahedron() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = vec![Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
        let t = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        (p, t)
    }

    #[test]
    fn width_is_in_world_units_under_scale_and_mirror() {
        let (p, t) = octahedron();
        for m in [
            Mat4::from_scale(Vec3::splat(2.0)),
            Mat4::from_scale(Vec3::new(-2.0, 2.0, 2.0)),
            Mat4::from_scale(Vec3::new(1.0, 4.0, 0.5)),
        ] {
            let setup = MeshSetup {
                placement: &Placement::Rigid(m),
                triangles: &t,
                skin: None,
                factors: None,
                width: 0.1,
                directions: DirectionOptions::default(),
            };
            let o = offsets(&setup, &p, &[]);
            for (v, off) in o.offsets.front.iter().enumerate() {
                let base = m.transform_point3(p[v]);
                let pushed = m.transform_point3(p[v] + *off);
                let moved = pushed - base;
                assert!(
                    (moved.length() - 0.1).abs() < 1e-4,
                    "{m:?} vertex {v}: {moved}"
                );
                // Outward: away from the centre in world space.
                assert!(moved.dot(base) > 0.0, "{m:?} vertex {v} goes inward");
            }
        }
    }

    #[test]
    fn factors_scale_the_width() {
        let (p, t) = octahedron();
        let f = [0.0, 0.5, 1.0, 1.0, 1.0, 1.0];
        let setup = MeshSetup {
            placement: &Placement::Rigid(Mat4::IDENTITY),
            triangles: &t,
            skin: None,
            factors: Some(&f),
            width: 0.2,
            directions: DirectionOptions::default(),
        };
        let o = offsets(&setup, &p, &[]);
        assert_eq!(o.offsets.front[0], Vec3::ZERO);
        assert!((o.offsets.front[1].length() - 0.1).abs() < 1e-6);
    }

    #[test]
    fn scale_ratio_spots_other_scales() {
        let a = Mat4::from_scale(Vec3::splat(2.0));
        assert!((scale_ratio(&a, &(Mat4::from_rotation_y(1.0) * a)) - 1.0).abs() < 1e-5);
        assert!((scale_ratio(&a, &Mat4::from_scale(Vec3::splat(4.0))) - 2.0).abs() < 1e-5);
    }
}
