//! Pass 3, directions: the outline direction of every welded vertex, the normalized sum of the
//! face normals around it, weighted by the angle (default) or area of each face at the vertex.
//! Split NORMALs are never used: they tear the hull apart at hard edges.

use glam::Vec3;
use rayon::prelude::*;

pub use crate::settings::options::Weighting;

/// A setting per welded vertex: one value for all, or one each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PerVertex<'a> {
    /// The same value for every vertex.
    All(f32),
    /// One value per welded vertex.
    Each(&'a [f32]),
}

impl PerVertex<'_> {
    /// The value at vertex `v`.
    pub fn at(&self, v: usize) -> f32 {
        match self {
            PerVertex::All(x) => *x,
            PerVertex::Each(xs) => xs[v],
        }
    }
}

/// Options of the directions pass.
#[derive(Debug, Clone, Copy)]
pub struct DirectionOptions<'a> {
    /// Face weighting.
    pub weighting: Weighting,
    /// Tilt directions outward at open boundaries (holes, cards) by this much, 0 for none
    /// (1 gives 45 degrees), so that the hull pokes out past the edge and draws a line there.
    pub stretch_edges: PerVertex<'a>,
}

impl Default for DirectionOptions<'_> {
    fn default() -> Self {
        DirectionOptions {
            weighting: Weighting::Angle,
            stretch_edges: PerVertex::All(0.0),
        }
    }
}

/// Directions plus what the pass noticed.
#[derive(Debug, Clone, Default)]
pub struct Directions {
    /// Unit direction per welded vertex; zero where no face defines one.
    pub directions: Vec<Vec3>,
    /// Vertices whose faces cancel or are all degenerate (they get no offset).
    pub zero: usize,
    /// The vertices on an open boundary, in order.
    pub open: Vec<u32>,
    /// Per vertex, how much longer than the width the offset must be for the hull to stay the
    /// width away from the faces around the vertex (1 on flat and convex surface; up to
    /// [`MAX_MITER`] in folds and concave corners).
    pub lengths: Vec<f32>,
    /// For the vertices asked for in `back_for`: the same as `lengths`, for the surface seen
    /// from behind (a card's back hull); empty when none was asked for.
    pub back_lengths: Vec<f32>,
    /// For each vertex in `open`: the unit direction in the surface's tangent plane that points
    /// away from the surface across its boundary edges (where a card's rim goes).
    pub outward: Vec<Vec3>,
    /// For each vertex in `open`: how much longer than the width a card's rim goes out along
    /// `outward`, so that the band along each boundary edge at a corner is the full width
    /// (1 along a straight boundary, up to [`MAX_MITER`]).
    pub rim_miters: Vec<f32>,
    /// The surface normal of each vertex whose direction was tilted at a boundary (for every
    /// other vertex it equals the direction), sorted by vertex.
    pub untilted: Vec<(u32, Vec3)>,
}

impl Directions {
    /// The direction across the boundary at vertex `v`, if it is on one, and its rim's miter
    /// (see `rim_miters`).
    pub fn across(&self, v: usize) -> Option<(Vec3, f32)> {
        self.open
            .binary_search(&(v as u32))
            .ok()
            .map(|i| (self.outward[i], self.rim_miters[i]))
    }

    /// The surface normal at vertex `v` (the direction before any boundary tilt).
    pub fn normal(&self, v: usize) -> Vec3 {
        match self.untilted.binary_search_by_key(&(v as u32), |e| e.0) {
            Ok(i) => self.untilted[i].1,
            Err(_) => self.directions[v],
        }
    }
}

/// A boundary vertex's outward directions along its boundary edges (two on a simple boundary;
/// more only where the boundary touches itself, and four are enough for the miter).
type SmallSides = [Vec3; 4];

/// At a boundary vertex: the sum of its boundary edges' outward directions, the first four of
/// them, and how many of those there are.
type BoundarySides = (Vec3, SmallSides, usize);

/// The most an offset is lengthened in a concave fold (beyond, the hull would poke out far).
pub const MAX_MITER: f32 = 2.0;

/// Vertex -> incident (triangle, corner) lists in compressed-row form, in triangle order.
struct Incidence {
    offsets: Vec<u32>,
    corners: Vec<u32>,
}

fn incidence(vertex_count: usize, triangles: &[[u32; 3]]) -> Incidence {
    let mut offsets = vec![0u32; vertex_count + 1];
    for t in triangles {
        for &v in t {
            offsets[v as usize + 1] += 1;
        }
    }
    for i in 0..vertex_count {
        offsets[i + 1] += offsets[i];
    }
    // Each vertex's slot runs from its offset on; filled, offsets[v] is where v's corners end,
    // which is where v + 1's begin: shifted back, the offsets are the starts again.
    let mut corners = vec![0u32; triangles.len() * 3];
    for (ti, t) in triangles.iter().enumerate() {
        for (corner, &v) in t.iter().enumerate() {
            let slot = &mut offsets[v as usize];
            corners[*slot as usize] = ti as u32 * 3 + corner as u32;
            *slot += 1;
        }
    }
    offsets.copy_within(..vertex_count, 1);
    offsets[0] = 0;
    Incidence { offsets, corners }
}

/// acos, to 7e-5 radians (Abramowitz and Stegun 4.4.45): the weights need no more, and the
/// libm call is a third of the pass's time on big meshes.
fn fast_acos(x: f32) -> f32 {
    let a = x.abs().min(1.0);
    let r =
        (1.0 - a).sqrt() * (1.570_728_8 + a * (-0.212_114_4 + a * (0.074_261 - 0.018_729_3 * a)));
    if x < 0.0 { std::f32::consts::PI - r } else { r }
}

/// What a vertex's fold length is found from, corner by corner (see [`Miter::add`]): the
/// nearest the pushed vertex comes to a face it leans over, as a share of the push, and the
/// largest cos^2 of the angle to an outward edge.
#[derive(Clone, Copy)]
struct Miter {
    c: f32,
    along2: f32,
}

impl Miter {
    /// No corner yet.
    const START: Miter = Miter {
        c: 1.0,
        along2: 0.0,
    };

    /// Take in a corner of the vertex's fan, its edges `e1` (to the next vertex of the face)
    /// and `e2` (to the previous), for the vertex pushed along `dir`.
    ///
    /// Pushed along `dir` by t, a vertex ends up t * c from the faces around it, where c is
    /// the smallest of: 1 (the vertex itself is nearest, as at a convex corner); cos(dir, n)
    /// for each face the point projects into (dir leans over it, as in a fold or concave
    /// corner); sin(dir, e) for each edge that points outward (e . dir > 0).
    fn add(&mut self, dir: Vec3, e1: Vec3, e2: Vec3) {
        let (d1, d2) = (dir.dot(e1), dir.dot(e2));
        // An edge pointing outward (e . dir > 0) comes within t sin(dir, e) of the point;
        // track the largest cos^2 without a square root per edge.
        for (d, e) in [(d1, e1), (d2, e2)] {
            if d > 0.0 {
                self.along2 = self.along2.max(d * d / e.length_squared());
            }
        }
        // The point projects into this face only if dir leans towards one of its edges
        // (dir's projection on the face is a non-negative mix of e1 and e2): most vertices
        // of convex surface never get past here.
        if d1 <= 0.0 && d2 <= 0.0 {
            return;
        }
        let n = e1.cross(e2).normalize_or_zero();
        let cos = dir.dot(n);
        if n == Vec3::ZERO || cos >= self.c {
            return;
        }
        let lean = dir - n * cos;
        if e1.cross(lean).dot(n) >= 0.0 && lean.cross(e2).dot(n) >= 0.0 {
            self.c = cos;
        }
    }

    /// How much longer than the width the offset must be: 1 / c, so that the hull stays the
    /// full width from the surface (at most [`MAX_MITER`]).
    fn length(self) -> f32 {
        let mut c = self.c;
        if self.along2 > 0.0 {
            c = c.min((1.0 - self.along2.min(1.0)).sqrt());
        }
        if c >= 1.0 {
            1.0
        } else {
            1.0 / c.max(1.0 / MAX_MITER)
        }
    }
}

/// A face's share of the direction at its corner with edges `e1` and `e2`: its normal (of the
/// length of the cross product for area weighting, of the corner's angle for angle
/// weighting), or `None` for a degenerate face (no direction, no NaN).
fn face_weight(e1: Vec3, e2: Vec3, weighting: Weighting) -> Option<Vec3> {
    let n = e1.cross(e2);
    let len = n.length();
    if !len.is_finite() || len <= f32::MIN_POSITIVE {
        return None;
    }
    Some(match weighting {
        Weighting::Area => n,
        Weighting::Angle => {
            let denom = (e1.length_squared() * e2.length_squared()).sqrt();
            n * (fast_acos((e1.dot(e2) / denom).clamp(-1.0, 1.0)) / len)
        }
    })
}

/// The corner `k` of triangle `t`: its vertex, the next and the previous vertex of the face.
fn corner_of(t: [u32; 3], k: usize) -> (u32, u32, u32) {
    (t[k], t[(k + 1) % 3], t[(k + 2) % 3])
}

/// Hand `each` the corners of the vertices from `first` on (as many as `count`), in triangle
/// order: the vertex's index from `first`, the next and the previous vertex of the face.
/// (Generic, not a `dyn` callback: the sweeps' work is inlined into the loop.)
fn corners_of_run(
    triangles: &[[u32; 3]],
    first: usize,
    count: usize,
    mut each: impl FnMut(usize, u32, u32),
) {
    for &t in triangles {
        for k in 0..3 {
            let (v, next, prev) = corner_of(t, k);
            let local = (v as usize).wrapping_sub(first);
            if local < count {
                each(local, next, prev);
            }
        }
    }
}

/// Pass 1, every vertex: the face sum's direction and its fold length, and whether its fan of
/// faces is open (then the length is negative, so that the pass needs 16 bytes a vertex).
///
/// Two sweeps over the triangles, each cut into runs of vertices, one per thread: a thread
/// takes the corners of its own vertices only, so every vertex takes in its corners in
/// triangle order (its sum is the same whatever the thread count), and no list of each
/// vertex's corners is built (a million-triangle mesh's would take 14 MB).
fn fronts(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    weighting: Weighting,
) -> (Vec<Vec3>, Vec<f32>) {
    let run = positions
        .len()
        .div_ceil(rayon::current_num_threads().max(1))
        .max(1 << 12);
    // Sweep 1: the face sums, and whether each fan is closed: around an interior vertex
    // every neighbour follows it in one face and precedes it in another, so the sums and
    // xors of "next" and "prev" ids agree (told without sorting).
    let mut dirs = vec![Vec3::ZERO; positions.len()];
    let mut open = vec![false; positions.len()];
    dirs.par_chunks_mut(run)
        .zip(open.par_chunks_mut(run))
        .enumerate()
        .for_each(|(i, (sums, open))| {
            let first = i * run;
            // (Two arrays, not one of pairs: 12 bytes a vertex, not 16 with the padding.)
            let mut turn_sums = vec![0u64; sums.len()];
            let mut turn_xors = vec![0u32; sums.len()];
            corners_of_run(triangles, first, sums.len(), |local, next, prev| {
                let sum = &mut turn_sums[local];
                *sum = sum
                    .wrapping_add(u64::from(next))
                    .wrapping_sub(u64::from(prev));
                turn_xors[local] ^= next ^ prev;
                let p = positions[first + local];
                let e1 = positions[next as usize] - p;
                let e2 = positions[prev as usize] - p;
                if let Some(w) = face_weight(e1, e2, weighting) {
                    sums[local] += w;
                }
            });
            for (k, (sum, open)) in sums.iter_mut().zip(open.iter_mut()).enumerate() {
                *sum = sum.normalize_or_zero();
                *open = turn_sums[k] != 0 || turn_xors[k] != 0;
            }
        });
    // Sweep 2: the fold lengths along those directions.
    let mut lengths = vec![0.0f32; positions.len()];
    lengths
        .par_chunks_mut(run)
        .enumerate()
        .for_each(|(i, lengths)| {
            let first = i * run;
            let mut miters = vec![Miter::START; lengths.len()];
            corners_of_run(triangles, first, lengths.len(), |local, next, prev| {
                let p = positions[first + local];
                let e1 = positions[next as usize] - p;
                let e2 = positions[prev as usize] - p;
                miters[local].add(dirs[first + local], e1, e2);
            });
            for (k, (length, miter)) in lengths.iter_mut().zip(&miters).enumerate() {
                let l = miter.length();
                *length = if open[first + k] { -l } else { l };
            }
        });
    (dirs, lengths)
}

/// The welded surface and its vertex -> corner incidence, which every step of the pass reads.
struct Fans<'a> {
    positions: &'a [Vec3],
    triangles: &'a [[u32; 3]],
    inc: Incidence,
}

impl Fans<'_> {
    /// The corners around vertex `v`, as triangle * 3 + corner, in triangle order.
    fn corners(&self, v: usize) -> &[u32] {
        &self.inc.corners[self.inc.offsets[v] as usize..self.inc.offsets[v + 1] as usize]
    }

    /// How much longer than the width the offset of vertex `v` along `dir` must be (see
    /// [`Miter`]). `flipped`: for the surface seen from behind (faces turned over), as a
    /// card's back hull is.
    fn miter(&self, v: usize, dir: Vec3, flipped: bool) -> f32 {
        let (positions, triangles) = (self.positions, self.triangles);
        let mut miter = Miter::START;
        for &code in self.corners(v) {
            let (a, next, prev) = corner_of(triangles[code as usize / 3], code as usize % 3);
            let p = positions[a as usize];
            let mut e1 = positions[next as usize] - p;
            let mut e2 = positions[prev as usize] - p;
            if flipped {
                std::mem::swap(&mut e1, &mut e2);
            }
            miter.add(dir, e1, e2);
        }
        miter.length()
    }

    /// Pass 2, an open fan's vertex `v`: its boundary edges' outward directions, or `None`
    /// when no edge around it is on the boundary.
    fn boundary(&self, v: usize, scratch: &mut Vec<(u32, u32)>) -> Option<BoundarySides> {
        let (positions, triangles) = (self.positions, self.triangles);
        scratch.clear();
        for &code in self.corners(v) {
            let t = triangles[code as usize / 3];
            let corner = code as usize % 3;
            scratch.push((t[(corner + 1) % 3], code));
            scratch.push((t[(corner + 2) % 3], code));
        }
        // An edge to neighbour w is on the boundary when only one face around v uses it.
        scratch.sort_unstable_by_key(|&(w, _)| w);
        let mut outward = Vec3::ZERO;
        // The boundary edges' own outward directions, for the rim's miter at a corner.
        let mut sides: SmallSides = [Vec3::ZERO; 4];
        let mut side_count = 0usize;
        let mut on_boundary = false;
        let mut i = 0;
        while i < scratch.len() {
            let mut j = i + 1;
            while j < scratch.len() && scratch[j].0 == scratch[i].0 {
                j += 1;
            }
            if j - i == 1 {
                on_boundary = true;
                let (w, code) = scratch[i];
                let t = triangles[code as usize / 3];
                let third = t
                    .into_iter()
                    .find(|&x| x != v as u32 && x != w)
                    .unwrap_or(w);
                let p = positions[v];
                let edge = (positions[w as usize] - p).normalize_or_zero();
                let away = p - positions[third as usize];
                let side = (away - edge * away.dot(edge)).normalize_or_zero();
                outward += side;
                if side_count < sides.len() {
                    sides[side_count] = side;
                }
                side_count += 1;
            }
            i = j;
        }
        on_boundary.then_some((outward, sides, side_count.min(4)))
    }
}

/// What the boundary step finds: the open vertices with their outward tilt and rim miter, and
/// the normals of the vertices it tilted.
#[derive(Default)]
struct Boundary {
    open: Vec<u32>,
    across: Vec<Vec3>,
    miters: Vec<f32>,
    untilted: Vec<(u32, Vec3)>,
}

/// Compute the outline direction of every vertex of the welded surface (`positions`,
/// `triangles`), in the space the positions are in, and offset lengths for the front and (for
/// the vertices in `back_for`) the back of the surface.
///
/// Cost: O(triangles) time (two sweeps of the triangles, parallel over runs of vertices) and
/// 12 bytes a vertex of scratch; where the surface is open or a back is asked for, a vertex ->
/// corner incidence (16 bytes a triangle). Deterministic: each vertex sums its faces in
/// triangle order, whatever the thread count.
pub fn directions(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    options: &DirectionOptions,
    back_for: &[bool],
) -> Directions {
    let (mut dirs, mut lengths) = fronts(positions, triangles, options.weighting);
    // The boundary and back steps walk single fans: a vertex -> corner incidence, built only
    // for them (a closed surface without cards needs neither).
    let open = lengths.iter().any(|&l| l < 0.0);
    let wants_back = back_for.iter().any(|&b| b);
    let fans = (open || wants_back).then(|| Fans {
        positions,
        triangles,
        inc: incidence(positions.len(), triangles),
    });
    let boundary = match &fans {
        Some(fans) => tilt_boundaries(fans, options, &mut dirs, &mut lengths),
        None => Boundary::default(),
    };
    let back_lengths = match &fans {
        Some(fans) => back_lengths(fans, &dirs, &boundary.untilted, back_for),
        None => Vec::new(),
    };
    let zero = dirs.iter().filter(|d| **d == Vec3::ZERO).count();
    Directions {
        directions: dirs,
        zero,
        open: boundary.open,
        lengths,
        back_lengths,
        outward: boundary.across,
        rim_miters: boundary.miters,
        untilted: boundary.untilted,
    }
}

/// Pass 2, open fans only (few): which edges are on the boundary, and the outward tilt. Turns
/// the negative lengths of pass 1 positive and tilts the directions by `stretch_edges`.
fn tilt_boundaries(
    fans: &Fans,
    options: &DirectionOptions,
    dirs: &mut [Vec3],
    lengths: &mut [f32],
) -> Boundary {
    let candidates: Vec<u32> = (0..lengths.len() as u32)
        .filter(|&v| lengths[v as usize] < 0.0)
        .collect();
    let found: Vec<(u32, Option<BoundarySides>)> = candidates
        .par_iter()
        .map_init(Vec::new, |scratch, &v| {
            (v, fans.boundary(v as usize, scratch))
        })
        .collect();
    let mut open = Vec::new();
    let mut across = Vec::new();
    let mut miters = Vec::new();
    let mut untilted = Vec::new();
    for (v, outward) in found {
        let v_ = v as usize;
        lengths[v_] = -lengths[v_];
        let Some((outward, sides, side_count)) = outward else {
            continue;
        };
        open.push(v);
        let dir = dirs[v_];
        let tilt = (outward - dir * outward.dot(dir)).normalize_or_zero();
        across.push(tilt);
        // At a corner of the boundary the rim goes out along the bisector: lengthened so that
        // the band along each of the two edges is the full width (a quad's rim was 0.71 of it).
        let nearest = sides[..side_count]
            .iter()
            .map(|s| tilt.dot(*s))
            .fold(1.0f32, f32::min);
        miters.push(1.0 / nearest.max(1.0 / MAX_MITER));
        let stretch = options.stretch_edges.at(v_);
        if stretch > 0.0 {
            untilted.push((v, dir));
            dirs[v_] = (dir + tilt * stretch).normalize_or_zero();
            lengths[v_] = 1.0;
        }
    }
    Boundary {
        open,
        across,
        miters,
        untilted,
    }
}

/// The fold lengths of the surface seen from behind, for the vertices in `back_for` (1 for the
/// others; empty when none is asked for), along the untilted normals.
fn back_lengths(
    fans: &Fans,
    dirs: &[Vec3],
    untilted: &[(u32, Vec3)],
    back_for: &[bool],
) -> Vec<f32> {
    if back_for.iter().any(|&b| b) {
        (0..dirs.len())
            .into_par_iter()
            .with_min_len(4096)
            .map(|v| {
                let normal = match untilted.binary_search_by_key(&(v as u32), |e| e.0) {
                    Ok(i) => untilted[i].1,
                    Err(_) => dirs[v],
                };
                if back_for[v] {
                    fans.miter(v, -normal, true)
                } else {
                    1.0
                }
            })
            .collect()
    } else {
        Vec::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cube [-1, 1]³, welded (8 vertices), each face split along a different diagonal.
    fn cube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        (
            crate::hull::test_shapes::cube_corners(),
            crate::hull::test_shapes::CUBE_TRIANGLES.to_vec(),
        )
    }

    #[test]
    fn angle_weighting_points_cube_corners_along_diagonals() {
        let (p, t) = cube();
        let d = directions(&p, &t, &DirectionOptions::default(), &[]);
        for (v, dir) in p.iter().zip(&d.directions) {
            assert!((*dir - v.normalize()).length() < 1e-3, "{v} -> {dir}");
        }
        assert_eq!((d.zero, d.open.len()), (0, 0));
    }

    #[test]
    fn folds_lengthen_the_offset_and_ridges_do_not() {
        // A strip of four triangles folded along x = 0: a valley (z = |x|) and a ridge (z = -|x|).
        for (sign, expected) in [(1.0f32, 2f32.sqrt()), (-1.0, 1.0)] {
            let p = vec![
                Vec3::new(-1.0, -1.0, sign),
                Vec3::new(0.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, sign),
                Vec3::new(-1.0, 1.0, sign),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(1.0, 1.0, sign),
            ];
            let t = [[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]];
            let d = directions(&p, &t, &DirectionOptions::default(), &[]);
            // Vertex 1 and 4 lie on the fold line; the direction there is straight up.
            for v in [1, 4] {
                assert!(
                    (d.directions[v] - Vec3::Z).length() < 1e-4,
                    "{}",
                    d.directions[v]
                );
                assert!(
                    (d.lengths[v] - expected).abs() < 1e-4,
                    "sign {sign}: length {}",
                    d.lengths[v]
                );
            }
        }
    }

    #[test]
    fn degenerate_faces_give_zero_not_nan() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0];
        let d = directions(&p, &[[0, 1, 2]], &DirectionOptions::default(), &[]);
        assert!(d.directions.iter().all(|x| *x == Vec3::ZERO));
        assert_eq!(d.zero, 3);
    }

    #[test]
    fn boundary_vertices_tilt_outward() {
        // A single triangle in the z=0 plane facing +z.
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let t = [[0, 1, 2]];
        let flat = directions(&p, &t, &DirectionOptions::default(), &[]);
        assert!(
            flat.directions
                .iter()
                .all(|d| (*d - Vec3::Z).length() < 1e-6)
        );
        let tilted = directions(
            &p,
            &t,
            &DirectionOptions {
                stretch_edges: PerVertex::All(1.0),
                ..Default::default()
            },
            &[],
        );
        assert_eq!(tilted.open.len(), 3);
        let d0 = tilted.directions[0];
        assert!(d0.z > 0.5 && d0.x < 0.0 && d0.y < 0.0, "{d0}");
        assert!((d0.length() - 1.0).abs() < 1e-5);
    }
}
