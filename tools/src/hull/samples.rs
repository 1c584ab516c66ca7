//! The samples of the local feature size (see [`parts`](super::parts)): one face per grid
//! cell and part is measured, and what shows most samples thick without a ray.
//!
//! Most samples are not thin, and a sample whose nearby faces all face its way (within 87
//! degrees of its normal) cannot be: a ray only leaves through a face turned along it. Those
//! are told from the boxes of their cells' normals ([`Samples::clear`]).
//!
//! The faces are gathered in chunks in parallel and merged in chunk order, so the samples and
//! their numbers are the same for any thread count.

use super::rays::straight_in;
use glam::{IVec3, Vec3};
use rayon::prelude::*;
use std::collections::HashMap;

/// A cell of the grid, and the part its faces are of.
type Key = (i32, i32, i32, u32);

/// Samples are taken on a grid of cells this share of the largest reach wide.
pub const SAMPLE_SPACING: f32 = 0.5;

/// The sampled faces of a surface: one per grid cell (of their centres) and part, with the
/// largest reach of the vertices of the faces it stands for, and what [`Samples::clear`] needs
/// to show that a sample's straight-in rays meet nothing: per cell, the box of the outward
/// unit normals of the faces in it.
pub(super) struct Samples {
    /// The sampled triangle of each sample.
    pub(super) triangle: Vec<u32>,
    /// The largest reach among the vertices of the faces it stands for.
    pub(super) reach: Vec<f32>,
    /// Per triangle, its sample (`u32::MAX`: not measured).
    pub(super) of: Vec<u32>,
    /// Each (cell, part) that holds a face's centre: its sample.
    cells: HashMap<Key, u32, CellHasher>,
    /// The cells twice as wide (each of 8 cells) and their parts, with the box of the
    /// outward unit normals of their faces (the least and the greatest x, y and z; a face
    /// without one: the whole cube). A small face is in the cell of its centre; a larger one
    /// in every cell its box overlaps.
    coarse: HashMap<Key, [Vec3; 2], CellHasher>,
    /// Per triangle, one bit: a face a ray could meet that is not small (in no cell by its
    /// centre alone), which the BVH always takes.
    wide: Vec<u64>,
    /// The faces that overlap too many cells to be put in each: box, normal and part.
    large: Vec<([Vec3; 2], Vec3, u32)>,
    /// The cells' width.
    cell: f32,
    /// The greatest distance from a small face's centre to its corners.
    small: f32,
    /// A face that a ray could meet is in no cell, or too many are large: `clear` shows
    /// nothing.
    pub(super) unplaced: bool,
}

/// The least cosine between the normal of a sample's face and that of any face its
/// straight-in rays could leave through: below it, `clear` casts them. A ray leaves only
/// through a face whose outward normal is along it, so a cosine above 0.05 (87 degrees)
/// keeps both the straight ray and the one half a degree off it from leaving.
const CLEAR_COSINE: f32 = 0.05;

/// The most coarse cells `clear` looks at for one sample, and the most cells a face is put
/// in; past that the face is kept aside as large.
const CLEAR_CELLS: i64 = 64;

/// The most large faces `clear` looks at for each sample; with more it shows nothing (a mesh
/// of faces much larger than the line, where samples are few and rays cheap anyway).
const LARGE_FACES: usize = 64;

/// Faces per chunk of the parallel gathering (a multiple of 64, for the bits of `wide`).
const CHUNK: usize = 1 << 16;

/// What one chunk of faces gathers: its cells in order of their first face, and per cell
/// its first centred face, the largest reach and the box of normals.
#[derive(Default)]
struct Chunk {
    index: HashMap<Key, u32, CellHasher>,
    keys: Vec<Key>,
    first: Vec<u32>,
    reach: Vec<f32>,
    normals: Vec<[Vec3; 2]>,
    /// The cells in the order of their first centred face.
    centred: Vec<u32>,
    large: Vec<([Vec3; 2], Vec3, u32)>,
    /// The boxes of normals of the wide faces, straight by coarse cell (a wide face's fine
    /// cells serve only their coarse cells: 8 times fewer entries).
    wide_coarse: HashMap<Key, [Vec3; 2], CellHasher>,
    small: f32,
    unplaced: bool,
}

impl Chunk {
    /// The chunk's index of cell `key`, added if new.
    fn at(&mut self, key: Key) -> u32 {
        let Chunk {
            index,
            keys,
            first,
            reach,
            normals,
            ..
        } = self;
        *index.entry(key).or_insert_with(|| {
            keys.push(key);
            first.push(u32::MAX);
            reach.push(0.0);
            normals.push([Vec3::INFINITY, Vec3::NEG_INFINITY]);
            keys.len() as u32 - 1
        })
    }

    /// Widen the boxes of normals of the coarse cells of fine cells `l` to `h` (of `part`) to
    /// take `unit`, as the merge would from those fine cells (`unit` is finite: a wide face's
    /// normal is finite and not zero).
    fn widen_coarse(&mut self, l: IVec3, h: IVec3, part: u32, unit: Vec3) {
        let (l, h) = (l.div_euclid(IVec3::splat(2)), h.div_euclid(IVec3::splat(2)));
        for x in l.x..=h.x {
            for y in l.y..=h.y {
                for z in l.z..=h.z {
                    let b = self
                        .wide_coarse
                        .entry((x, y, z, part))
                        .or_insert([Vec3::INFINITY, Vec3::NEG_INFINITY]);
                    *b = [b[0].min(unit), b[1].max(unit)];
                }
            }
        }
    }

    /// Widen cell `at`'s box of normals to take `unit` (the whole cube where it is not finite).
    fn widen(&mut self, at: u32, unit: Vec3) {
        let b = &mut self.normals[at as usize];
        *b = if unit.is_finite() {
            [b[0].min(unit), b[1].max(unit)]
        } else {
            [Vec3::NEG_ONE, Vec3::ONE]
        };
    }
}

/// How [`Samples::new`] reads the surface.
pub(super) struct Faces<'a> {
    pub(super) positions: &'a [Vec3],
    pub(super) triangles: &'a [[u32; 3]],
    /// Per vertex, its part.
    pub(super) part_of: &'a [u32],
    pub(super) reach: &'a [f32],
    /// The vertices measured (a face is, if its first vertex is).
    pub(super) measured: &'a (dyn Fn(usize) -> bool + Sync),
    /// The winding is mirrored.
    pub(super) mirrored: bool,
}

impl Samples {
    /// One sample per cell (`SAMPLE_SPACING` times `widest` wide) and part, among the faces
    /// of `f` whose first vertex is measured.
    ///
    /// Cost: one pass over the faces in parallel chunks (a hash of their cells, skipped where
    /// a face shares its predecessor's), a serial merge of the chunks' cells, and a parallel
    /// pass that numbers each face's sample.
    pub(super) fn new(f: &Faces, widest: f32) -> Samples {
        let cell = widest * SAMPLE_SPACING;
        let mut of = vec![u32::MAX; f.triangles.len()];
        let mut wide = vec![0u64; f.triangles.len().div_ceil(64)];
        // Each chunk writes its faces' cells (its own numbers, until the merge) and wide bits.
        let chunks: Vec<Chunk> = of
            .par_chunks_mut(CHUNK)
            .zip(wide.par_chunks_mut(CHUNK / 64))
            .enumerate()
            .map(|(n, (of, wide))| gather(f, n * CHUNK, of, wide, cell))
            .collect();
        let mut s = Samples {
            triangle: Vec::new(),
            reach: Vec::new(),
            of,
            cells: HashMap::default(),
            coarse: HashMap::default(),
            wide,
            large: Vec::new(),
            cell,
            small: 0.0,
            unplaced: false,
        };
        // Per chunk, the sample of each of its cells: in chunk order, each chunk's new cells
        // in the order of their first centred face, as one pass over every face would number
        // them.
        let mut remaps: Vec<Vec<u32>> = Vec::with_capacity(chunks.len());
        // Each chunk let go once merged: the chunks' cells are the sampling's largest part.
        for ch in chunks {
            let mut remap = vec![u32::MAX; ch.keys.len()];
            for &c in &ch.centred {
                let key = ch.keys[c as usize];
                let k = *s.cells.entry(key).or_insert_with(|| {
                    s.triangle.push(ch.first[c as usize]);
                    s.reach.push(0.0);
                    s.triangle.len() as u32 - 1
                });
                remap[c as usize] = k;
                s.reach[k as usize] = s.reach[k as usize].max(ch.reach[c as usize]);
            }
            for (key, b) in ch.keys.iter().zip(&ch.normals) {
                let up = (
                    key.0.div_euclid(2),
                    key.1.div_euclid(2),
                    key.2.div_euclid(2),
                    key.3,
                );
                let c = s
                    .coarse
                    .entry(up)
                    .or_insert([Vec3::INFINITY, Vec3::NEG_INFINITY]);
                *c = [c[0].min(b[0]), c[1].max(b[1])];
            }
            for (up, b) in ch.wide_coarse {
                let c = s
                    .coarse
                    .entry(up)
                    .or_insert([Vec3::INFINITY, Vec3::NEG_INFINITY]);
                *c = [c[0].min(b[0]), c[1].max(b[1])];
            }
            s.small = s.small.max(ch.small);
            s.unplaced |= ch.unplaced;
            s.large.extend_from_slice(&ch.large);
            remaps.push(remap);
        }
        s.unplaced |= s.large.len() > LARGE_FACES;
        s.small = s.small.sqrt();
        s.of.par_chunks_mut(CHUNK)
            .zip(&remaps)
            .for_each(|(of, remap)| {
                for o in of.iter_mut().filter(|o| **o != u32::MAX) {
                    *o = remap[*o as usize];
                }
            });
        s
    }

    /// Whether triangle `t` is a face a ray could meet that is not small.
    pub(super) fn wide_face(&self, t: usize) -> bool {
        self.wide[t / 64] & (1 << (t % 64)) != 0
    }

    /// The samples whose cells hold the centres of the small faces that any ray of sample
    /// `k` (its face `t`, of `part`) could meet: within 1.5 reaches of its centre, where the
    /// chords through the middle of its span end. `None` where that is too many cells to look
    /// at.
    pub(super) fn reached(
        &self,
        k: usize,
        positions: &[Vec3],
        t: [u32; 3],
        part: u32,
    ) -> Option<Vec<u32>> {
        let (l, h) = self.span(k, positions, t)?;
        let mut found = Vec::new();
        for x in l.x..=h.x {
            for y in l.y..=h.y {
                for z in l.z..=h.z {
                    if let Some(&o) = self.cells.get(&(x, y, z, part)) {
                        found.push(o);
                    }
                }
            }
        }
        Some(found)
    }

    /// The cells (least and greatest) within 1.5 reaches of the centre of sample `k`'s face
    /// `t` (where its rays end), widened by a small face's size; `None` where that is more
    /// than 4096 cells.
    fn span(&self, k: usize, positions: &[Vec3], t: [u32; 3]) -> Option<(IVec3, IVec3)> {
        let p = t.map(|v| positions[v as usize]);
        let p = (p[0] + p[1] + p[2]) / 3.0;
        let r = self.reach[k] * 1.5
            + self.small * 1.01
            + (self.reach[k] + p.abs().max_element()) * 1e-5;
        let l = cell_of(p - r, self.cell);
        let h = cell_of(p + r, self.cell);
        let span = h.as_i64vec3() - l.as_i64vec3() + 1;
        (span.min_element() >= 1 && span.x * span.y * span.z <= 4096).then_some((l, h))
    }

    /// Keep as wide (see [`Samples::wide_face`]) only the wide faces whose boxes overlap the
    /// span ([`Samples::reached`]'s) of one of the samples `rayed` (those that cast rays): no
    /// ray meets another. By coarse cells (twice as wide) of the same rounding as the spans',
    /// so a face's box that overlaps a span overlaps one of its cells. A face over more than
    /// [`CLEAR_CELLS`] coarse cells stays wide.
    ///
    /// Cost: a set of the spans' coarse cells, then a look at each wide face's, in parallel.
    /// On the 1M knot (300k wide faces) the bake's peak is then 9 MiB lower.
    pub(super) fn narrow_wide(
        &mut self,
        rayed: &[u32],
        positions: &[Vec3],
        triangles: &[[u32; 3]],
        part_of: &[u32],
    ) {
        let two = IVec3::splat(2);
        let mut spans: std::collections::HashSet<Key, CellHasher> = Default::default();
        for &k in rayed {
            let t = triangles[self.triangle[k as usize] as usize];
            let part = part_of[t[0] as usize];
            let Some((l, h)) = self.span(k as usize, positions, t) else {
                return; // every wide face stays
            };
            let (l, h) = (l.div_euclid(two), h.div_euclid(two));
            for x in l.x..=h.x {
                for y in l.y..=h.y {
                    for z in l.z..=h.z {
                        spans.insert((x, y, z, part));
                    }
                }
            }
        }
        let cell = self.cell;
        let near = |t: [u32; 3]| {
            let [a, b, c] = t.map(|v| positions[v as usize]);
            let part = part_of[t[0] as usize];
            let l = cell_of(a.min(b).min(c), cell).div_euclid(two);
            let h = cell_of(a.max(b).max(c), cell).div_euclid(two);
            let span = h.as_i64vec3() - l.as_i64vec3() + 1;
            if span.min_element() < 1 || span.x * span.y * span.z > CLEAR_CELLS {
                return true;
            }
            (l.x..=h.x)
                .any(|x| (l.y..=h.y).any(|y| (l.z..=h.z).any(|z| spans.contains(&(x, y, z, part)))))
        };
        self.wide
            .par_iter_mut()
            .enumerate()
            .with_min_len(1 << 10)
            .for_each(|(w, bits)| {
                let mut left = *bits;
                while left != 0 {
                    let b = left.trailing_zeros() as usize;
                    left &= left - 1;
                    if !near(triangles[w * 64 + b]) {
                        *bits &= !(1 << b);
                    }
                }
            });
    }

    /// Let go of the cells' maps, once [`Samples::clear`] and [`Samples::reached`] are done
    /// with them: the BVH is built after, where the feature-size limit peaks.
    pub(super) fn free_cells(&mut self) {
        self.cells = HashMap::default();
        self.coarse = HashMap::default();
        self.large = Vec::new();
    }

    /// Whether sample `k` (its face `t`, of `part`; `sign` -1 where the winding is mirrored)
    /// is shown not thin without a ray: every face that its two straight-in rays could meet
    /// (along the inward normal and half a degree off it, up to the reach: see
    /// [`shape_diameter`]) faces within 87 degrees of its own normal, so neither ray can leave
    /// through it, and [`shape_diameter`] would find no far side. The faces are those of the
    /// cells that the rays' span overlaps (widened by a small face's size), by their normals'
    /// boxes, and the large faces whose boxes it overlaps.
    pub(super) fn clear(
        &self,
        k: usize,
        positions: &[Vec3],
        t: [u32; 3],
        part: u32,
        sign: f32,
    ) -> bool {
        if self.unplaced || !self.small.is_finite() {
            return false;
        }
        let [a, b, c] = t.map(|v| positions[v as usize]);
        let normal = ((b - a).cross(c - a) * sign).normalize_or_zero();
        if normal == Vec3::ZERO {
            return false;
        }
        let p = (a + b + c) / 3.0;
        let reach = self.reach[k];
        let [straight, off] = straight_in(-normal);
        let (q, r) = (p + straight * reach, p + off * reach);
        // A hair more, for the rounding of centres and of these boxes.
        let hair = (reach + p.abs().max_element()) * 1e-5;
        let (lo, hi) = (p.min(q).min(r) - hair, p.max(q).max(r) + hair);
        let facing = |[min, max]: [Vec3; 2]| {
            // The least cosine with `normal` over the box of normals (an empty box: a cell of
            // faces no ray meets).
            let least = (min * normal).min(max * normal);
            min.x > max.x || least.x + least.y + least.z >= CLEAR_COSINE
        };
        for (b, n, of) in &self.large {
            if *of == part && b[0].cmple(hi).all() && b[1].cmpge(lo).all() && !facing([*n, *n]) {
                return false;
            }
        }
        let pad = self.small * 1.01;
        // The cells of the span, then their coarse cells (by the same rounding as the faces').
        let l = cell_of(lo - pad, self.cell);
        let h = cell_of(hi + pad, self.cell);
        let (l, h) = (l.div_euclid(IVec3::splat(2)), h.div_euclid(IVec3::splat(2)));
        let span = h.as_i64vec3() - l.as_i64vec3() + 1;
        if span.min_element() < 1 || span.x * span.y * span.z > CLEAR_CELLS {
            return false;
        }
        for x in l.x..=h.x {
            for y in l.y..=h.y {
                for z in l.z..=h.z {
                    if let Some(&b) = self.coarse.get(&(x, y, z, part))
                        && !facing(b)
                    {
                        return false;
                    }
                }
            }
        }
        true
    }
}

/// Gather the faces of `f` from `start` on, as many as `of` holds, into their cells `cell`
/// wide: `of` takes each face's cell in the chunk, `wide` the bits of the wide faces.
fn gather(f: &Faces, start: usize, of: &mut [u32], wide: &mut [u64], cell: f32) -> Chunk {
    let end = start + of.len();
    let sign = if f.mirrored { -1.0 } else { 1.0 };
    // Squared distances until the end: a square root less per face.
    let small_radius = (cell * 0.5) * (cell * 0.5);
    let mut ch = Chunk::default();
    // Consecutive faces mostly share a cell: the last one's saves the hash.
    let mut last: Option<(Key, u32)> = None;
    for i in start..end {
        let t = f.triangles[i];
        let v = t[0] as usize;
        if !(f.measured)(v) || t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            continue;
        }
        let [a, b, c] = t.map(|w| f.positions[w as usize]);
        let centre = (a + b + c) / 3.0;
        let n = (b - a).cross(c - a) * sign;
        // The rays (`SurfaceRays`) take every face with a finite, non-zero normal.
        let hit = n.is_finite() && n.length_squared() > 0.0;
        if !centre.is_finite() {
            ch.unplaced |= hit;
            continue;
        }
        let part = f.part_of[v];
        let cc = cell_of(centre, cell);
        let key = (cc.x, cc.y, cc.z, part);
        let at = match last {
            Some((lk, lv)) if lk == key => lv,
            _ => {
                let at = ch.at(key);
                last = Some((key, at));
                at
            }
        };
        if ch.first[at as usize] == u32::MAX {
            ch.first[at as usize] = i as u32;
            ch.centred.push(at);
        }
        of[i - start] = at;
        let r = t
            .iter()
            .map(|&w| f.reach[w as usize])
            .fold(0.0f32, f32::max);
        ch.reach[at as usize] = ch.reach[at as usize].max(r);
        if !hit {
            continue;
        }
        let unit = n / n.length();
        let far = face_radius([a, b, c], centre);
        if far <= small_radius {
            ch.small = ch.small.max(far);
            ch.widen(at, unit);
            continue;
        }
        wide[(i - start) / 64] |= 1 << ((i - start) % 64);
        let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
        let (l, h) = (cell_of(lo, cell), cell_of(hi, cell));
        let span = h.as_i64vec3() - l.as_i64vec3() + 1;
        if span.x * span.y * span.z <= CLEAR_CELLS {
            ch.widen_coarse(l, h, part, unit);
        } else if ch.large.len() <= LARGE_FACES {
            ch.large.push(([lo, hi], unit, part));
        }
    }
    // Its cells' numbers are in `of`: the index is not needed past here, where every
    // chunk's cells are held at once.
    ch.index = HashMap::default();
    ch
}

/// The cell of `p` on a grid `cell` wide: `(p / cell).floor().as_ivec3()`, with the floor by
/// a truncation (the same numbers, saturated the same way; `floor` is a call into libm on the
/// baseline x86-64 target, a fifth of the sampling's instructions on a million faces).
pub fn cell_of(p: Vec3, cell: f32) -> IVec3 {
    let q = p / cell;
    let floor = |x: f32| {
        let t = x as i32;
        if (t as f32) > x {
            t.saturating_sub(1)
        } else {
            t
        }
    };
    IVec3::new(floor(q.x), floor(q.y), floor(q.z))
}

/// The greatest squared distance from `centre` to the corners `c` of a face.
fn face_radius(c: [Vec3; 3], centre: Vec3) -> f32 {
    (c[0] - centre)
        .length_squared()
        .max((c[1] - centre).length_squared())
        .max((c[2] - centre).length_squared())
}

/// FxHash's multiply-rotate, for the grid's cell keys (SipHash, std's default, is a third of
/// the sampling's time on a million vertices; the keys are not attacker-chosen in any way
/// that matters: a bad file costs time, bounded by its vertex count).
#[derive(Default, Clone, Copy)]
pub struct CellHash(u64);

impl std::hash::Hasher for CellHash {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u32(&mut self, x: u32) {
        self.write_u64(u64::from(x));
    }
    fn write_i32(&mut self, x: i32) {
        self.write_u64(x as u32 as u64);
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

/// A hasher for grid cells and small integer keys (see [`CellHash`]).
pub type CellHasher = std::hash::BuildHasherDefault<CellHash>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_the_floor_of_the_quotient() {
        let xs = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999,
            -2.999,
            3.0,
            -3.0,
            1e12,
            -1e12,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -1e-30,
            7.0e9,
        ];
        for &x in &xs {
            for &cell in &[1.0f32, 0.37, 3.0] {
                let p = Vec3::new(x, -x, x * 0.5);
                assert_eq!(
                    cell_of(p, cell),
                    (p / cell).floor().as_ivec3(),
                    "{x} / {cell}"
                );
            }
        }
    }
}
