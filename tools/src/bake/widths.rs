//! The width of the line at each welded vertex: the share of the file's width that the width
//! channel and each part's own width give it, the feature-size limit (the line at a vertex at
//! most a share of the local size of the feature it is on, tapered along the surface), and
//! the width in texels by which a cut-out mask grows.

use super::notes::MeshNotes;
use crate::hull::cards;
use crate::hull::cutout::Cutout;
use crate::hull::parts::{self, Components};
use crate::hull::surface::{Part, Surface};
use crate::hull::weld::Welded;
use glam::Vec3;

/// Per welded vertex, its share of the file's `width`: the width channel's factor times its
/// part's width over the file's. `None` when every vertex has the file's width.
pub(super) fn width_factors(
    s: &Surface,
    welded: &Welded,
    part_of: &[u16],
    part_widths: &[f32],
    width: f32,
) -> Option<Vec<f32>> {
    let uniform = part_widths.iter().all(|&w| w == width);
    if uniform && s.width_factor.is_none() {
        return None;
    }
    Some(
        welded
            .first_source
            .iter()
            .map(|&v| {
                let channel = s.width_factor.as_ref().map_or(1.0, |f| f[v as usize]);
                channel * part_widths[part_of[v as usize] as usize] / width
            })
            .collect(),
    )
}

/// Limit the line at every welded vertex to `--max-width-frac-of-part` of the local feature
/// size there, tapered along the surface, and say so in `notes`; returns each vertex's share of
/// its line that is left (`None`: nothing is thinned). The local size is a solid's shape
/// diameter ([`parts::solid_sizes`]), a card's width in its own plane
/// ([`cards::card_widths`]), and for an open solid at most the middle extent of its part's
/// box (a small open shell). The limited widths are then tapered: no vertex's line is more
/// than [`TAPER`] times its distance along the surface wider than a neighbour's, so a rope's
/// thin line runs into a post's full one without a step.
///
/// `world` are the welded positions in world units (skins in their bind pose), `open` the
/// vertices on open boundaries, `cards` which vertices are cards'.
#[allow(clippy::too_many_arguments)]
pub(super) fn limit_to_feature_size(
    s: &Surface,
    welded: &Welded,
    components: &Components,
    world: &[Vec3],
    mirrored: bool,
    part_of: &[u16],
    width: f32,
    factors: Option<&[f32]>,
    open: &[u32],
    cards: &[bool],
    notes: &mut MeshNotes,
) -> Option<Vec<f32>> {
    if width.is_nan() || width <= 0.0 {
        return None;
    }
    // One fraction for the whole surface (the usual case) saves two lookups a vertex.
    let first = s.parts.first().map(|p| p.options.max_width_frac_of_part);
    let uniform = first.filter(|&f| {
        s.parts
            .iter()
            .all(|p| p.options.max_width_frac_of_part.to_bits() == f.to_bits())
    });
    let frac = |w: usize| {
        uniform.unwrap_or_else(|| {
            let v = welded.first_source[w] as usize;
            s.parts[part_of[v] as usize].options.max_width_frac_of_part
        })
    };
    let line = |w: usize| width * factors.map_or(1.0, |f| f[w]);
    // How far each vertex looks: a feature at least line / frac thick keeps its line.
    let reach: Vec<f32> = (0..welded.positions.len())
        .map(|w| {
            let (f, l) = (frac(w), line(w));
            if f > 0.0 && l > 0.0 && l.is_finite() {
                l / f
            } else {
                0.0
            }
        })
        .collect();
    if reach.iter().all(|&r| r <= 0.0) {
        return None;
    }
    let mut size = parts::solid_sizes(world, &s.triangles, components, &reach, cards, mirrored);
    if cards.contains(&true) {
        let across = cards::card_widths(world, &s.triangles, cards, &reach);
        for (v, w) in across.into_iter().enumerate() {
            if cards[v] {
                size[v] = w;
            }
        }
    }
    drop(reach);
    cap_open_solids(world, components, open, cards, &mut size);
    // In place: the sizes become the limited widths, then each vertex's share of its line.
    let mut limited = size;
    for (w, l) in limited.iter_mut().enumerate() {
        *l = line(w).min(frac(w) * *l);
    }
    let seeds: Vec<u32> = (0..limited.len() as u32)
        .filter(|&w| limited[w as usize] < line(w as usize))
        .collect();
    if seeds.is_empty() {
        return None;
    }
    taper(world, &s.triangles, &seeds, &mut limited);
    let mut share = limited;
    for (w, k) in share.iter_mut().enumerate() {
        let l = line(w);
        *k = if l > 0.0 { (*k / l).min(1.0) } else { 1.0 };
    }
    note_thinned(&share, cards, notes);
    Some(share)
}

/// How much wider than a neighbour's a vertex's line may be, per unit of distance between them
/// along the surface: 0.5, so a line tapers from nothing to its full width over two widths.
pub const TAPER: f32 = 0.5;

/// A solid with an open boundary (a dome, a small shell) whose rays leave through its opening
/// measures nothing there: its size is at most the middle extent of its part's box.
fn cap_open_solids(
    world: &[Vec3],
    components: &Components,
    open: &[u32],
    cards: &[bool],
    size: &mut [f32],
) {
    let mut is_open = vec![false; components.count];
    for &v in open {
        if !cards.get(v as usize).copied().unwrap_or(false) {
            is_open[components.of[v as usize] as usize] = true;
        }
    }
    if !is_open.contains(&true) {
        return;
    }
    let mut boxes = vec![(Vec3::INFINITY, Vec3::NEG_INFINITY); components.count];
    for (v, p) in world.iter().enumerate() {
        let b = &mut boxes[components.of[v] as usize];
        *b = (b.0.min(*p), b.1.max(*p));
    }
    for (v, s) in size.iter_mut().enumerate() {
        let c = components.of[v] as usize;
        if is_open[c] && !cards.get(v).copied().unwrap_or(false) {
            let mut axes = (boxes[c].1 - boxes[c].0).to_array();
            axes.sort_by(f32::total_cmp);
            if axes[1].is_finite() {
                *s = s.min(axes[1]);
            }
        }
    }
}

/// Lower `widths` (per welded vertex) until none is more than [`TAPER`] times the length of
/// an edge wider than its neighbour's across it: a Dijkstra from the thinned vertices `seeds`
/// outward, which only ever lowers a width (a thin feature keeps its limit) and stops where
/// the full width is reached.
///
/// Cost: a pass over the vertices to find those near a seed (see [`near_seeds`]), their edges
/// in compressed rows (one pass over the triangles), then O(E log V) over the vertices it
/// lowers and their neighbours. The rows are only those of the vertices near a seed: on a
/// 1M-triangle mesh with a few thin spots, 2 MiB, not 26.
fn taper(world: &[Vec3], triangles: &[[u32; 3]], seeds: &[u32], widths: &mut [f32]) {
    let n = widths.len();
    let local = near_seeds(world, seeds, widths);
    let id = |v: u32| match &local {
        Some((ids, _)) => ids[v as usize],
        None => v,
    };
    let rows = local.as_ref().map_or(n, |(_, count)| *count);
    let proper = |t: &&[u32; 3]| t[0] != t[1] && t[1] != t[2] && t[0] != t[2];
    let mut start = vec![0u32; rows + 1];
    for t in triangles.iter().filter(proper) {
        for &v in t {
            let i = id(v);
            if i != u32::MAX {
                start[i as usize + 1] += 2;
            }
        }
    }
    for i in 0..rows {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut next = vec![0u32; start[rows] as usize];
    for t in triangles.iter().filter(proper) {
        for k in 0..3 {
            let i = id(t[k]);
            if i == u32::MAX {
                continue;
            }
            for o in [t[(k + 1) % 3], t[(k + 2) % 3]] {
                next[fill[i as usize] as usize] = o;
                fill[i as usize] += 1;
            }
        }
    }
    // Widths are non-negative, so their bits order as the numbers do.
    let mut heap: std::collections::BinaryHeap<std::cmp::Reverse<(u32, u32)>> = seeds
        .iter()
        .map(|&v| std::cmp::Reverse((widths[v as usize].max(0.0).to_bits(), v)))
        .collect();
    while let Some(std::cmp::Reverse((bits, v))) = heap.pop() {
        let w = f32::from_bits(bits);
        if w > widths[v as usize] {
            continue; // lowered since
        }
        // Every vertex lowered is near a seed (see `near_seeds`): it has its row.
        let i = id(v);
        if i == u32::MAX {
            continue;
        }
        let p = world[v as usize];
        for &o in &next[start[i as usize] as usize..start[i as usize + 1] as usize] {
            let reach = w + TAPER * (world[o as usize] - p).length();
            if reach < widths[o as usize] {
                widths[o as usize] = reach;
                heap.push(std::cmp::Reverse((reach.to_bits(), o)));
            }
        }
    }
}

/// The vertices the taper from `seeds` could lower, numbered 0.. in vertex order (the others
/// `u32::MAX`), and how many: those within the widest of `widths` over [`TAPER`] of a seed
/// (a lowered vertex's width is a seed's plus `TAPER` times a path's length, below its own, so
/// the path, and the straight distance, is shorter than that), by a grid of cells that wide
/// around the seeds. `None`: every vertex (no finite width, or most vertices are near a seed).
#[allow(clippy::type_complexity)]
fn near_seeds(world: &[Vec3], seeds: &[u32], widths: &[f32]) -> Option<(Vec<u32>, usize)> {
    let top = widths
        .iter()
        .copied()
        .filter(|w| w.is_finite())
        .fold(0.0f32, f32::max);
    // A hair over, for the rounding of the lengths along the path.
    let cell = top / TAPER * 1.01;
    if !(cell.is_finite() && cell > 0.0) || seeds.len() * 4 > world.len() {
        return None;
    }
    let key = |p: Vec3| crate::hull::samples::cell_of(p, cell);
    let mut around: std::collections::HashSet<glam::IVec3, crate::hull::samples::CellHasher> =
        std::collections::HashSet::default();
    for &v in seeds {
        let c = key(world[v as usize]);
        for x in -1..=1 {
            for y in -1..=1 {
                for z in -1..=1 {
                    around.insert(c.saturating_add(glam::IVec3::new(x, y, z)));
                }
            }
        }
    }
    let mut count = 0u32;
    let ids = world
        .iter()
        .map(|&p| {
            if around.contains(&key(p)) {
                count += 1;
                count - 1
            } else {
                u32::MAX
            }
        })
        .collect();
    (count as usize * 2 <= world.len()).then_some((ids, count as usize))
}

/// Count the thinned vertices for `-v`: how many, how many on cards, the thinnest and the
/// median share of the width they keep.
fn note_thinned(share: &[f32], cards: &[bool], notes: &mut MeshNotes) {
    let mut thinned: Vec<f32> = share.iter().copied().filter(|&s| s < 0.999).collect();
    if thinned.is_empty() {
        return;
    }
    thinned.sort_by(f32::total_cmp);
    notes.thinned = thinned.len();
    notes.thinned_on_cards = share
        .iter()
        .zip(cards.iter().chain(std::iter::repeat(&false)))
        .filter(|(s, c)| **s < 0.999 && **c)
        .count();
    notes.thinnest = thinned[0];
    notes.median_thinned = thinned[thinned.len() / 2];
    notes.vertices = share.len();
}

/// Texels of the cutout's image per world unit along the image's x and y: the median, over
/// the body triangles `corners`, of each triangle's UV-to-world map (times
/// KHR_texture_transform's scale). A median, so that a few stretched or degenerate triangles
/// do not decide. `None` without a decoded image or any usable triangle.
fn texel_density(
    s: &Surface,
    corners: &[[u32; 3]],
    cutout: &Cutout,
    scale: f32,
) -> Option<[f64; 2]> {
    let (Some(alpha), Some(uv)) = (&cutout.alpha, s.uvs.get(cutout.set)) else {
        return None;
    };
    let size = [
        f64::from(alpha.width) * f64::from(cutout.uv_scale[0]),
        f64::from(alpha.height) * f64::from(cutout.uv_scale[1]),
    ];
    let scale = f64::from(scale);
    let mut density: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for t in corners {
        let [a, b, c] = t.map(|v| s.positions[v as usize].as_dvec3() * scale);
        let [p, q, r] = t.map(|v| glam::DVec2::from(uv[v as usize].map(f64::from)));
        // World edges E = J * UV edges: J's columns are world units per unit of u and v.
        let (d1, d2) = (q - p, r - p);
        let det = d1.perp_dot(d2);
        if det.is_nan() || det.abs() <= 1e-12 {
            continue;
        }
        let (e1, e2) = (b - a, c - a);
        let du = (e1 * d2.y - e2 * d1.y) / det;
        let dv = (e2 * d1.x - e1 * d2.x) / det;
        for (k, j) in [du, dv].iter().enumerate() {
            let l = j.length();
            if l > 0.0 && l.is_finite() {
                density[k].push(size[k] / l);
            }
        }
    }
    if density.iter().any(Vec::is_empty) {
        return None;
    }
    Some(density.map(|mut d| {
        d.sort_by(f64::total_cmp);
        d[d.len() / 2]
    }))
}

/// The outline width of a cutout card in texels of its cutout's image, along the image's x and
/// y: `width` (the part's line, after the part-size limit) times [`texel_density`] over the
/// part's body triangles `corners`.
pub(super) fn grow_texels(
    s: &Surface,
    corners: &[[u32; 3]],
    cutout: &Cutout,
    scale: f32,
    width: f32,
) -> [f32; 2] {
    texel_density(s, corners, cutout, scale)
        .map_or([0.0; 2], |d| d.map(|d| (f64::from(width) * d) as f32))
}

/// The median line width over the welded vertices of `part`'s triangles.
pub(super) fn median_width(
    s: &Surface,
    part: &Part,
    factors: Option<&[f32]>,
    part_width: f32,
    file_width: f32,
) -> f32 {
    let Some(f) = factors else {
        return part_width;
    };
    let mut widths: Vec<f32> = s.triangles[part.triangles.clone()]
        .iter()
        .flatten()
        .map(|&w| f[w as usize] * file_width)
        .collect();
    if widths.is_empty() {
        return part_width;
    }
    widths.sort_by(f32::total_cmp);
    widths[widths.len() / 2]
}
