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
    let frac = |w: usize| {
        let v = welded.first_source[w] as usize;
        s.parts[part_of[v] as usize].options.max_width_frac_of_part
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
    cap_open_solids(world, components, open, cards, &mut size);
    let mut limited: Vec<f32> = (0..size.len())
        .map(|w| line(w).min(frac(w) * size[w]))
        .collect();
    if !limited.iter().enumerate().any(|(w, &l)| l < line(w)) {
        return None;
    }
    let seeds: Vec<u32> = (0..limited.len() as u32)
        .filter(|&w| limited[w as usize] < line(w as usize))
        .collect();
    taper(world, &s.triangles, &seeds, &mut limited);
    let share: Vec<f32> = (0..limited.len())
        .map(|w| {
            let l = line(w);
            if l > 0.0 {
                (limited[w] / l).min(1.0)
            } else {
                1.0
            }
        })
        .collect();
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
/// outward,
/// which only ever lowers a width (a thin feature keeps its limit) and stops where the full
/// width is reached.
///
/// Cost: the vertices' edges in compressed rows (one pass over the triangles), then
/// O(E log V) over the vertices it lowers and their neighbours.
fn taper(world: &[Vec3], triangles: &[[u32; 3]], seeds: &[u32], widths: &mut [f32]) {
    let n = widths.len();
    let mut start = vec![0u32; n + 1];
    for t in triangles
        .iter()
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
    {
        for &v in t {
            start[v as usize + 1] += 2;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut next = vec![0u32; start[n] as usize];
    for t in triangles
        .iter()
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
    {
        for k in 0..3 {
            let v = t[k] as usize;
            for o in [t[(k + 1) % 3], t[(k + 2) % 3]] {
                next[fill[v] as usize] = o;
                fill[v] += 1;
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
        let p = world[v as usize];
        for &o in &next[start[v as usize] as usize..start[v as usize + 1] as usize] {
            let reach = w + TAPER * (world[o as usize] - p).length();
            if reach < widths[o as usize] {
                widths[o as usize] = reach;
                heap.push(std::cmp::Reverse((reach.to_bits(), o)));
            }
        }
    }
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
