//! The width of the line at each welded vertex: the share of the file's width that the width
//! channel and each part's own width give it, the part-size limit (the line on a part at most
//! a share of its thickness, or of what its alpha cutout shows), and the width in texels by
//! which a cut-out mask grows.

use super::notes::MeshNotes;
use crate::hull::cards;
use crate::hull::cutout::Cutout;
use crate::hull::offset::Placement;
use crate::hull::parts::{self, Components, Size};
use crate::hull::surface::{Part, Surface};
use crate::hull::weld::Welded;
use glam::Vec3;
use std::collections::HashMap;
use std::sync::Arc;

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

/// Limit the line on each connected part to `--max-width-frac-of-part` of its size (see
/// `parts`): scale down the factors of the vertices of parts thinner than the line allows.
#[allow(clippy::too_many_arguments)]
pub(super) fn limit_to_part_size(
    s: &Surface,
    welded: &Welded,
    components: &Components,
    placement: &Placement,
    part_of: &[u16],
    corners: Option<&[[u32; 3]]>,
    width: f32,
    factors: &mut Option<Vec<f32>>,
    notes: &mut MeshNotes,
) {
    let frac_of = |w: usize| {
        let v = welded.first_source[w] as usize;
        s.parts[part_of[v] as usize].options.max_width_frac_of_part
    };
    if s.parts
        .iter()
        .all(|p| p.options.max_width_frac_of_part <= 0.0)
        || width.is_nan()
        || width <= 0.0
    {
        return;
    }
    let world = sizing_positions(welded, placement);
    let factor = |w: usize| factors.as_ref().map_or(1.0, |f| f[w]);
    // Only parts whose widest line is more than the smallest size that could limit it.
    let mut widest = vec![0.0f32; components.count];
    let mut frac = vec![0.0f32; components.count];
    for w in 0..welded.positions.len() {
        let c = components.of[w] as usize;
        widest[c] = widest[c].max(width * factor(w));
        frac[c] = frac[c].max(frac_of(w));
    }
    // A part at least widest / frac thick keeps its line: sizes are measured up to that.
    let reach: Vec<f32> = (0..components.count)
        .map(|c| {
            if frac[c] > 0.0 {
                widest[c] / frac[c]
            } else {
                0.0
            }
        })
        .collect();
    let sizes = parts::sizes(&world, &s.triangles, components, &reach);
    // A cut-out card is as thin as what it shows: its alpha-cut shape (a hair card's strands),
    // not its quad. A cut-out solid is not: its silhouette is the solid's, and the lines round
    // its holes are limited feature by feature where its mask grows (`cutout::grow`); the mean
    // width of what it shows, which many small holes make tiny, would thin its silhouette line
    // under a pixel (a noise-perforated sphere's, to 0.24x).
    let shown = corners.map_or_else(Vec::new, |c| {
        let mut shown = visible_sizes(s, c, components, placement.mean_scale(), &reach);
        let cards = card_components(&welded.positions, &s.triangles, components);
        for (size, card) in shown.iter_mut().zip(cards) {
            if !card {
                *size = None;
            }
        }
        shown
    });
    let limits = part_limits(&sizes, &shown, &frac, &widest);
    let thinned = limits.iter().filter(|l| l.is_some()).count();
    if thinned == 0 {
        return;
    }
    notes.thinned = thinned;
    notes.thinned_by_shape = thinned_by_shape(&limits, &shown, &sizes);
    notes.thinnest = 1.0;
    let f = factors.get_or_insert_with(|| vec![1.0; welded.positions.len()]);
    for (w, factor) in f.iter_mut().enumerate() {
        let c = components.of[w] as usize;
        if let Some(limit) = limits[c] {
            let scaled = (limit / width).min(*factor);
            *factor = scaled;
            notes.thinnest = notes.thinnest.min(scaled);
        }
    }
}

/// Per component, the widest line its size allows (`frac` of the smaller of its thickness
/// and what its cutout shows), where that is less than its widest line; else `None`.
fn part_limits(
    sizes: &[Option<Size>],
    shown: &[Option<f32>],
    frac: &[f32],
    widest: &[f32],
) -> Vec<Option<f32>> {
    sizes
        .iter()
        .enumerate()
        .map(|(c, size)| {
            let shape = shown.get(c).copied().flatten();
            let size = match (size.map(Size::value), shape) {
                (Some(a), Some(b)) => a.min(b),
                (a, b) => a.or(b)?,
            };
            let limit = frac[c] * size;
            (limit < widest[c]).then_some(limit)
        })
        .collect()
}

/// The welded positions in world units, as sizes are measured: through the node (or, for
/// skins, their mean scale).
fn sizing_positions(welded: &Welded, placement: &Placement) -> Vec<Vec3> {
    match placement {
        Placement::Rigid(m) => welded
            .positions
            .iter()
            .map(|p| m.transform_point3(*p))
            .collect(),
        Placement::Skinned(_) => {
            let k = placement.mean_scale();
            welded.positions.iter().map(|p| *p * k).collect()
        }
    }
}

/// How many of the limited components were limited by what their cutout shows rather than
/// by their geometry.
fn thinned_by_shape(
    limits: &[Option<f32>],
    shown: &[Option<f32>],
    sizes: &[Option<Size>],
) -> usize {
    limits
        .iter()
        .enumerate()
        .filter(|(c, l)| {
            l.is_some()
                && shown
                    .get(*c)
                    .copied()
                    .flatten()
                    .is_some_and(|b| sizes[*c].is_none_or(|a| b < a.value()))
        })
        .count()
}

/// For each component, whether it is a card (see [`cards::card_vertices`]), its open boundary
/// found from the edges used by one triangle only (degenerate triangles, such as removed
/// internal walls, have none).
///
/// Cost: one hash-map entry per edge, then the card test (a pass over triangles and vertices).
fn card_components(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    components: &Components,
) -> Vec<bool> {
    let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
    for &[a, b, c] in triangles {
        if a == b || b == c || c == a {
            continue;
        }
        for (p, q) in [(a, b), (b, c), (c, a)] {
            *uses.entry((p.min(q), p.max(q))).or_insert(0) += 1;
        }
    }
    let mut open: Vec<u32> = uses
        .iter()
        .filter(|(_, n)| **n == 1)
        .flat_map(|(&(p, q), _)| [p, q])
        .collect();
    // Sorted: the card test sums positions, and the map's order is not deterministic.
    open.sort_unstable();
    open.dedup();
    let mut card = vec![false; components.count];
    if open.is_empty() {
        return card;
    }
    for (w, is_card) in cards::card_vertices(positions, triangles, &open, components)
        .into_iter()
        .enumerate()
    {
        if is_card {
            card[components.of[w] as usize] = true;
        }
    }
    card
}

/// The visible thickness (see [`cutout::visible_thickness`](crate::hull::cutout::visible_thickness))
/// of every component whose triangles all belong to cut-out parts with one cutout, in world
/// units; `None` for the others, and for those whose `reach` (the size that could still limit
/// their line) is not positive.
fn visible_sizes(
    s: &Surface,
    corners: &[[u32; 3]],
    components: &Components,
    scale: f32,
    reach: &[f32],
) -> Vec<Option<f32>> {
    // Per component: its triangles, and the part whose cutout they all follow (None: mixed).
    let mut tris: Vec<Vec<u32>> = vec![Vec::new(); components.count];
    let mut part_of: Vec<Option<Option<usize>>> = vec![None; components.count];
    for (p, part) in s.parts.iter().enumerate() {
        for t in part.triangles.clone() {
            let c = components.of[s.triangles[t][0] as usize] as usize;
            let mine = part.cutout.as_ref().map(|_| p);
            part_of[c] = match part_of[c] {
                None => Some(mine),
                Some(Some(q))
                    if mine.is_some_and(|m| {
                        s.parts[m].cutout.as_ref().map(Arc::as_ptr)
                            == s.parts[q].cutout.as_ref().map(Arc::as_ptr)
                    }) =>
                {
                    Some(Some(q))
                }
                Some(_) => Some(None),
            };
            tris[c].push(t as u32);
        }
    }
    let mut seen = Vec::new();
    (0..components.count)
        .map(|c| {
            let part = &s.parts[part_of[c].flatten()?];
            let cutout = part.cutout.as_ref()?;
            let r = reach.get(c).copied().unwrap_or(0.0);
            if r.is_nan() || r <= 0.0 {
                return None;
            }
            let uv = s.uvs.get(cutout.set)?;
            let body: Vec<[u32; 3]> = tris[c].iter().map(|&t| corners[t as usize]).collect();
            let density = texel_density(s, &body, cutout, scale)?;
            let uv_tris: Vec<[[f32; 2]; 3]> =
                body.iter().map(|t| t.map(|v| uv[v as usize])).collect();
            crate::hull::cutout::visible_thickness(
                cutout,
                &uv_tris,
                density.map(|d| 1.0 / d),
                &mut seen,
                c as u32 + 1,
            )
        })
        .collect()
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
