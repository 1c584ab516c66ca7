//! One mesh's hulls: weld its surface, find each welded vertex's offset (and which parts are
//! cards), follow its morph targets, then cut the hull into one primitive per body primitive.
//! Each step is a function; [`build`] runs them in order.

use crate::hull::cards;
use crate::hull::cutout::Cutout;
use crate::hull::decals::{self, Ground};
use crate::hull::directions::{DirectionOptions, PerVertex};
use crate::hull::emit::{self, HullPrimitive, HullVertex, Layers, PerKind};
use crate::hull::offset::{self, MeshSetup, Offsets, Placement, SkinWeights};
use crate::hull::parts::{self, Components, Size};
use crate::hull::surface::{Part, Surface};
use crate::hull::weld::{self, Welded};
use crate::settings::options::OutlineColor;
use glam::Vec3;
use std::collections::HashMap;
use std::sync::Arc;

/// One mesh's hulls, computed in parallel and appended in mesh order.
pub(super) struct MeshHulls {
    /// The mesh.
    pub mesh: usize,
    /// One hull per body primitive that has one.
    pub parts: Vec<PartHull>,
    /// What `-v` says about this mesh.
    pub notes: MeshNotes,
}

/// The hull of one body primitive, with what decides its outline material.
pub(super) struct PartHull {
    /// The hull, its material still unset.
    pub hull: HullPrimitive,
    /// The body primitive's material.
    pub body_material: Option<usize>,
    /// The outline colour asked for it.
    pub color: OutlineColor,
    /// The alpha cutout its hull follows, if any.
    pub cutout: Option<PartCutout>,
}

/// How the hull of a cutout part follows the cutout.
pub(super) struct PartCutout {
    /// The body material's cutout.
    pub cutout: Arc<Cutout>,
    /// The outline width in texels of the cutout's image along x and y: the mask is grown by
    /// it, so that the line follows the alpha contour (`None`: cut exactly as the body is).
    pub grow_texels: Option<[f32; 2]>,
    /// The line of each feature the cutout keeps is at most this share of the feature's own
    /// local thickness (`--max-width-frac-of-part`; 0: no limit; see
    /// [`grow_by_local_thickness`](crate::hull::cutout::grow_by_local_thickness)).
    pub shape_frac: f32,
}

/// What the steps noticed, counted; [`MeshNotes::lines`] says it.
#[derive(Debug, Default)]
pub(super) struct MeshNotes {
    mesh: usize,
    skin_conflicts: usize,
    card_vertices: usize,
    decals: usize,
    no_direction: usize,
    open: usize,
    lengthened: usize,
    longest: f32,
    parts: usize,
    thinned: usize,
    thinned_by_shape: usize,
    wall_triangles: usize,
    thinnest: f32,
    /// Body primitives with nothing left to outline (every triangle's width factor is 0).
    pub empty_primitives: Vec<usize>,
}

impl MeshNotes {
    /// The notes as `-v` prints them.
    pub fn lines(&self) -> Vec<String> {
        let m = self.mesh;
        let mut out = Vec::new();
        if self.skin_conflicts > 0 {
            out.push(format!(
                "mesh {m}: {} welded body vertices disagree with the first one at their position on joints or weights; the hull uses the first",
                self.skin_conflicts
            ));
        }
        if self.wall_triangles > 0 {
            out.push(format!(
                "mesh {m}: {} triangles are internal walls (faces back to back on the same vertices, where the surface goes on around them, such as the touching caps of two parts): no hull for them",
                self.wall_triangles
            ));
        }
        if self.card_vertices > 0 {
            out.push(format!(
                "mesh {m}: {} vertices belong to cards (open sheets or inward-facing parts): their hull goes behind them, with a rim along their open edges",
                self.card_vertices
            ));
        }
        if self.decals > 0 {
            out.push(format!(
                "mesh {m}: {} {} on another surface (within the line's width of it, nearly parallel, over the whole area: decals, labels, face plates): no rim, as its line would be drawn on the surface below",
                self.decals,
                if self.decals == 1 { "card lies" } else { "cards lie" }
            ));
        }
        if self.no_direction > 0 {
            out.push(format!(
                "mesh {m}: {} hull vertices have no outline direction (degenerate or cancelling faces) and stay on the surface",
                self.no_direction
            ));
        }
        if self.open > 0 {
            out.push(format!(
                "mesh {m}: {} vertices on open boundaries",
                self.open
            ));
        }
        if self.lengthened > 0 {
            out.push(format!(
                "mesh {m}: {} vertices in folds get a longer offset (up to {:.2}x) to keep the width from the faces around them",
                self.lengthened, self.longest
            ));
        }
        if self.thinned > 0 {
            out.push(format!(
                "mesh {m}: {} of its {} parts are small: their line is thinned to a fraction of their thickness (down to {:.3}x the width){}",
                self.thinned,
                self.parts,
                self.thinnest,
                if self.thinned_by_shape > 0 {
                    format!(
                        "; {} of them by the width of what their alpha cutout shows",
                        self.thinned_by_shape
                    )
                } else {
                    String::new()
                }
            ));
        }
        for p in &self.empty_primitives {
            out.push(format!("mesh {m} primitive {p}: nothing left to outline"));
        }
        out
    }
}

/// One mesh's surface welded, directed and offset, its cards found: what [`finish`] cuts
/// into hull primitives once it is known what its cards may lie on.
pub(super) struct Prepared<'a> {
    s: Surface,
    placement: &'a Placement,
    width: f32,
    notes: MeshNotes,
    corners: Option<Vec<[u32; 3]>>,
    welded: Welded,
    components: Components,
    joints: Vec<Vec<[u16; 4]>>,
    weights: Vec<Vec<[f32; 4]>>,
    part_widths: Vec<f32>,
    factors: Option<Vec<f32>>,
    base: Offsets,
    cards: Vec<bool>,
    deltas: Vec<Option<PerKind<Vec<Vec3>>>>,
}

impl Prepared<'_> {
    /// Whether some part draws rims on a card, so that whether the card is a decal matters.
    pub(super) fn has_rimmed_cards(&self) -> bool {
        self.cards.contains(&true) && self.s.parts.iter().any(|p| p.options.stretch_edges > 0.0)
    }

    /// The surface's triangles (in their order, internal walls degenerate) in world space.
    pub(super) fn world_triangles(&self) -> Vec<[Vec3; 3]> {
        let world = super::place::world_positions(
            self.placement,
            &self.welded.positions,
            &self.joints,
            &self.weights,
        );
        self.s
            .triangles
            .iter()
            .map(|t| t.map(|v| world.get(v as usize).copied().unwrap_or(Vec3::NAN)))
            .collect()
    }

    /// The number of triangles of the surface.
    pub(super) fn triangle_count(&self) -> usize {
        self.s.triangles.len()
    }

    /// Each part's line width in world units.
    pub(super) fn part_widths(&self) -> &[f32] {
        &self.part_widths
    }
}

/// Weld, direct and offset one mesh's surface and find its cards (see [`finish`]).
///
/// `width` is the file's world-space width and `diagonal` the scene's (for parts whose width is
/// a fraction of it).
pub(super) fn prepare(
    mut s: Surface,
    placement: &Placement,
    width: f32,
    diagonal: f32,
) -> Prepared<'_> {
    let mut notes = MeshNotes {
        mesh: s.mesh,
        ..Default::default()
    };
    // Cutout parts split hull vertices where the body's UVs split: keep the body's corners.
    let corners = s
        .parts
        .iter()
        .any(|p| p.cutout.is_some())
        .then(|| s.triangles.clone());
    // The epsilon is given in scene units; the weld works in the mesh's own.
    let epsilon = s.options.weld_epsilon / placement.mean_scale();
    let welded = weld::weld(&mut s.positions, &mut s.triangles, epsilon);
    // Internal walls (two parts' touching caps) get no hull: they become degenerate triangles,
    // which every later step skips, so that the body's triangle ranges stay as they are.
    let walls = weld::internal_walls(&s.triangles);
    for (t, &wall) in s.triangles.iter_mut().zip(&walls) {
        if wall {
            *t = [t[0]; 3];
            notes.wall_triangles += 1;
        }
    }
    notes.skin_conflicts = skin_conflicts(&s, &welded);
    let components = parts::components(welded.positions.len(), &s.triangles);
    notes.parts = components.count;

    // Per welded vertex: skin, width factor and boundary tilt, from its first body vertex.
    let joints: Vec<Vec<[u16; 4]>> = s.joints.iter().map(|j| gather(&welded, j)).collect();
    let weights: Vec<Vec<[f32; 4]>> = s.weights.iter().map(|w| gather(&welded, w)).collect();
    let part_widths: Vec<f32> = s
        .parts
        .iter()
        .map(|p| p.options.width.resolve(diagonal))
        .collect();
    let part_of = part_of_vertex(&s.parts, s.positions.len());
    let mut factors = width_factors(&s, &welded, &part_of, &part_widths, width);
    limit_to_part_size(
        &s,
        &welded,
        &components,
        placement,
        &part_of,
        corners.as_deref(),
        width,
        &mut factors,
        &mut notes,
    );
    let stretch = stretch_per_vertex(&s.parts, &welded, &part_of);
    let skin = (!joints.is_empty()).then(|| SkinWeights {
        joints: &joints,
        weights: &weights,
    });
    let setup = MeshSetup {
        placement,
        triangles: &s.triangles,
        skin: match placement {
            Placement::Skinned(_) => skin.as_ref(),
            Placement::Rigid(_) => None,
        },
        factors: factors.as_deref(),
        width,
        directions: DirectionOptions {
            weighting: s.options.weighting,
            stretch_edges: match &stretch {
                Some(each) => PerVertex::Each(each),
                None => PerVertex::All(s.parts.first().map_or(0.0, |p| p.options.stretch_edges)),
            },
        },
    };

    let (base, cards, behind) =
        base_offsets(&s, &setup, &welded.positions, &components, &mut notes);
    let deltas = target_deltas(&s, &welded, &setup, &base, &behind);
    Prepared {
        s,
        placement,
        width,
        notes,
        corners,
        welded,
        components,
        joints,
        weights,
        part_widths,
        factors,
        base,
        cards,
        deltas,
    }
}

/// Cut a prepared mesh into hull primitives. `ground` is what a card may lie on (every
/// outlined triangle of the file, in world space) with the index of this surface's first
/// triangle in it; a card lying on it is a decal and gets no rim.
pub(super) fn finish(m: Prepared, ground: Option<(&Ground, u32)>) -> MeshHulls {
    let Prepared {
        s,
        placement,
        width,
        mut notes,
        corners,
        welded,
        components,
        joints,
        weights,
        part_widths,
        factors,
        base,
        cards,
        deltas,
    } = m;
    let decals = match ground {
        Some((ground, first)) if cards.contains(&true) => {
            let world =
                super::place::world_positions(placement, &welded.positions, &joints, &weights);
            // A decal lies within its own line's width of the surface below it.
            let mut reach = vec![0.0f32; components.count];
            for (w, _) in cards.iter().enumerate().filter(|c| *c.1) {
                let c = components.of[w] as usize;
                let factor = factors.as_ref().map_or(1.0, |f| f[w]);
                reach[c] = reach[c].max(width * factor);
            }
            decals::decal_components(
                &world,
                &s.triangles,
                &cards,
                &components,
                &reach,
                ground,
                first,
            )
        }
        _ => Vec::new(),
    };
    notes.decals = decals.iter().filter(|&&d| d).count();
    let card_edges = card_boundary_edges(&s.triangles, &cards, &components, &decals);
    let uv_classes = corners.as_ref().map(|_| uv_classes(&s, &welded));

    let mut parts = Vec::with_capacity(s.parts.len());
    for (p, part) in s.parts.iter().enumerate() {
        let rims = part.options.stretch_edges > 0.0;
        let split = match (&corners, &uv_classes, &part.cutout) {
            (Some(c), Some(classes), Some(_)) => Some(UvSplit {
                corners: &c[part.triangles.clone()],
                classes,
            }),
            _ => None,
        };
        let inputs = HullInputs {
            offsets: &base.offsets,
            cards: &cards,
            card_edges: rims.then_some(&card_edges),
            factors: factors.as_deref(),
            joints: &joints,
            weights: &weights,
            deltas: &deltas,
            width: part_widths[p],
            file_width: width,
            split,
        };
        // A cut-out solid's inverted hull is a primitive of its own, with a mask grown further
        // (see SOLID_CUTOUT_GROWTH); its layer behind the surface and its cards' layers follow
        // the mask grown by the width.
        let passes: &[Pass] = if part.cutout.is_some() {
            &[Pass::CutoutSolidHull, Pass::Rest]
        } else {
            &[Pass::All]
        };
        let mut any = false;
        for &pass in passes {
            let Some(hull) = part_hull(&s, part, &welded, &inputs, pass) else {
                continue;
            };
            any = true;
            let cutout = part.cutout.as_ref().map(|c| PartCutout {
                cutout: c.clone(),
                shape_frac: part.options.max_width_frac_of_part.max(0.0),
                grow_texels: Some({
                    let line = median_width(&s, part, factors.as_deref(), part_widths[p], width);
                    let body = corners
                        .as_deref()
                        .map_or(&[][..], |c| &c[part.triangles.clone()]);
                    let growth = match pass {
                        Pass::CutoutSolidHull => SOLID_CUTOUT_GROWTH,
                        _ => 1.0,
                    };
                    grow_texels(&s, body, c, placement.mean_scale(), line * growth)
                }),
            });
            parts.push(PartHull {
                hull,
                body_material: part.material,
                color: part.options.color,
                cutout,
            });
        }
        if !any {
            notes.empty_primitives.push(part.primitive);
        }
    }
    MeshHulls {
        mesh: s.mesh,
        parts,
        notes,
    }
}

/// Limit the line on each connected part to `--max-width-frac-of-part` of its size (see
/// `parts`): scale down the factors of the vertices of parts thinner than the line allows.
#[allow(clippy::too_many_arguments)]
fn limit_to_part_size(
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
    // Sizes are measured in world units: positions through the node (or, for skins, their
    // mean scale).
    let world: Vec<Vec3> = match placement {
        Placement::Rigid(m) => welded
            .positions
            .iter()
            .map(|p| m.transform_point3(*p))
            .collect(),
        Placement::Skinned(_) => {
            let k = placement.mean_scale();
            welded.positions.iter().map(|p| *p * k).collect()
        }
    };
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
    let limits: Vec<Option<f32>> = sizes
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
        .collect();
    let thinned = limits.iter().filter(|l| l.is_some()).count();
    if thinned == 0 {
        return;
    }
    notes.thinned = thinned;
    notes.thinned_by_shape = limits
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
        .count();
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

/// For each body vertex, the first body vertex at the same welded position with the same
/// texture coordinates in every carried set (hull vertices of cutout parts are split by it).
fn uv_classes(s: &Surface, welded: &Welded) -> Vec<u32> {
    let mut first: HashMap<(u32, Vec<[u32; 2]>), u32> = HashMap::new();
    (0..s.positions.len() as u32)
        .map(|v| {
            let key = (
                welded.remap[v as usize],
                s.uvs
                    .iter()
                    .map(|set| set[v as usize].map(|c| (c + 0.0).to_bits()))
                    .collect::<Vec<_>>(),
            );
            *first.entry(key).or_insert(v)
        })
        .collect()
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
fn grow_texels(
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
fn median_width(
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

/// `data` (one value per body vertex) for each welded vertex, from the first body vertex
/// welded into it.
fn gather<T: Copy>(welded: &Welded, data: &[T]) -> Vec<T> {
    welded
        .first_source
        .iter()
        .map(|&v| data[v as usize])
        .collect()
}

/// For each body vertex, the index of its part.
fn part_of_vertex(parts: &[Part], count: usize) -> Vec<u16> {
    let mut out = vec![0u16; count];
    for (p, part) in parts.iter().enumerate() {
        out[part.vertices.clone()].fill(p as u16);
    }
    out
}

/// Body vertices welded into one whose first source disagrees with them on joints or weights.
fn skin_conflicts(s: &Surface, welded: &Welded) -> usize {
    if s.joints.is_empty() {
        return 0;
    }
    (0..s.positions.len())
        .filter(|&v| {
            let w = welded.remap[v];
            w != u32::MAX && {
                let first = welded.first_source[w as usize] as usize;
                first != v
                    && s.joints
                        .iter()
                        .zip(&s.weights)
                        .any(|(j, wt)| j[v] != j[first] || wt[v] != wt[first])
            }
        })
        .count()
}

/// Per welded vertex, its share of the file's `width`: the width channel's factor times its
/// part's width over the file's. `None` when every vertex has the file's width.
fn width_factors(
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

/// Per welded vertex, its part's tilt at open edges; `None` when all parts agree.
fn stretch_per_vertex(parts: &[Part], welded: &Welded, part_of: &[u16]) -> Option<Vec<f32>> {
    let first = parts.first()?.options.stretch_edges;
    if parts.iter().all(|p| p.options.stretch_edges == first) {
        return None;
    }
    Some(
        welded
            .first_source
            .iter()
            .map(|&v| parts[part_of[v as usize] as usize].options.stretch_edges)
            .collect(),
    )
}

/// The offsets of the welded surface, and which welded vertices belong to cards (open parts
/// that are not the outside of a solid: their hull goes behind them, see `cards`); also which
/// get a layer behind the surface: cards' and cut-out parts'.
fn base_offsets(
    s: &Surface,
    setup: &MeshSetup,
    positions: &[Vec3],
    components: &Components,
    notes: &mut MeshNotes,
) -> (Offsets, Vec<bool>, Vec<bool>) {
    let mut base = offset::offsets(setup, positions, &[]);
    let cards = if base.directions.open.is_empty() {
        Vec::new()
    } else {
        cards::card_vertices(
            positions,
            setup.triangles,
            &base.directions.open,
            components,
        )
    };
    notes.card_vertices = cards.iter().filter(|&&c| c).count();
    let mut behind = cards.clone();
    for part in s.parts.iter().filter(|p| p.cutout.is_some()) {
        behind.resize(positions.len(), false);
        for t in &s.triangles[part.triangles.clone()] {
            for &w in t {
                behind[w as usize] = true;
            }
        }
    }
    if behind.iter().any(|&b| b) {
        base = offset::offsets(setup, positions, &behind);
    }
    notes.no_direction = base.directions.zero;
    notes.open = base.directions.open.len();
    for &l in &base.directions.lengths {
        if l > 1.001 {
            notes.lengthened += 1;
            notes.longest = notes.longest.max(l);
        }
    }
    (base, cards, behind)
}

/// Per morph target, the POSITION delta of each kind of hull vertex at each welded vertex:
/// the body's delta plus the change of the offset, recomputed on the morphed surface at
/// weight 1 (`None`: the target moves nothing in this mesh).
fn target_deltas(
    s: &Surface,
    welded: &Welded,
    setup: &MeshSetup,
    base: &Offsets,
    behind: &[bool],
) -> Vec<Option<PerKind<Vec<Vec3>>>> {
    s.targets
        .iter()
        .map(|deltas| {
            let moved = gather(welded, deltas);
            if moved.iter().all(|d| *d == Vec3::ZERO) {
                return None;
            }
            let morphed: Vec<Vec3> = welded
                .positions
                .iter()
                .zip(&moved)
                .map(|(p, d)| *p + *d)
                .collect();
            let now = offset::offsets(setup, &morphed, behind).offsets;
            let change = |now: &[Vec3], then: &[Vec3]| -> Vec<Vec3> {
                if then.is_empty() {
                    return Vec::new(); // no vertex of this kind
                }
                moved
                    .iter()
                    .zip(now.iter().zip(then))
                    .map(|(d, (a, b))| *d + (*a - *b))
                    .collect()
            };
            Some(PerKind {
                front: change(&now.front, &base.offsets.front),
                back: change(&now.back, &base.offsets.back),
                outer: change(&now.outer, &base.offsets.outer),
                fold: change(&now.fold, &base.offsets.fold),
                fold_other: change(&now.fold_other, &base.offsets.fold_other),
                inner: moved.clone(),
            })
        })
        .collect()
}

/// The edges a card's rim runs along: each card edge with the number of card triangles that
/// use it (a boundary edge has one). Decals (per component) have none.
fn card_boundary_edges(
    triangles: &[[u32; 3]],
    cards: &[bool],
    components: &Components,
    decals: &[bool],
) -> HashMap<(u32, u32), u32> {
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    if cards.is_empty() {
        return edges;
    }
    let decal = |t: &[u32; 3]| decals.get(components.of[t[0] as usize] as usize) == Some(&true);
    for t in triangles
        .iter()
        .filter(|t| cards[t[0] as usize] && !decal(t))
    {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    edges
}

/// What [`part_hull`] reads besides the surface.
struct HullInputs<'a> {
    offsets: &'a PerKind<Vec<Vec3>>,
    cards: &'a [bool],
    /// The card edges, when this part draws rims (`--stretch-edges` above 0).
    card_edges: Option<&'a HashMap<(u32, u32), u32>>,
    factors: Option<&'a [f32]>,
    joints: &'a [Vec<[u16; 4]>],
    weights: &'a [Vec<[f32; 4]>],
    deltas: &'a [Option<PerKind<Vec<Vec3>>>],
    width: f32,
    /// The file's width (the factors are shares of it).
    file_width: f32,
    /// For a cutout part: where its hull vertices split by texture coordinates.
    split: Option<UvSplit<'a>>,
}

/// Hull vertices split by texture coordinates (a cutout part's hull carries the body's UVs).
struct UvSplit<'a> {
    /// The part's triangles in body vertex ids (before welding).
    corners: &'a [[u32; 3]],
    /// Per body vertex, the body vertex whose UVs its hull vertex takes (see `uv_classes`).
    classes: &'a [u32],
}

/// How much further than the width a cut-out solid's inverted hull grows its mask. Seen at
/// the silhouette, the rim of an inverted hull is the hull's far side, which lies up to about
/// sqrt(2 w R) along a surface curved with radius R from where the body turns away (6 widths on
/// a sphere 19 widths across): a mask grown by the width there is cut where a hole is
/// nearby, and the silhouette line breaks at every hole that reaches it. Grown by twice the
/// width (and each shape by at most its share of its own thickness, as every cutout mask),
/// holes narrower than four widths are closed in the inverted hull, so the silhouette line
/// runs across their ends; seen through both walls they show the far wall's hull, black, as
/// any gap narrower than the line fills. Wider holes keep their see-through.
pub const SOLID_CUTOUT_GROWTH: f32 = 2.0;

/// Which hull triangles of a body primitive a [`part_hull`] call makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    /// Everything (a body without a cutout).
    All,
    /// The inverted hull of a cut-out body's solids.
    CutoutSolidHull,
    /// Everything else of a cut-out body: its solids' layers behind the surface, its cards.
    Rest,
}

/// The hull primitive of one body primitive, or the part of it `pass` names (`None` when
/// nothing of it is left to outline).
fn part_hull(
    s: &Surface,
    part: &Part,
    welded: &Welded,
    inputs: &HullInputs,
    pass: Pass,
) -> Option<HullPrimitive> {
    let tris = &s.triangles[part.triangles.clone()];
    let card = |t: &[u32; 3]| inputs.cards.get(t[0] as usize) == Some(&true);
    let keep = |t: &[u32; 3]| {
        inputs
            .factors
            .is_none_or(|f| t.iter().any(|&w| f[w as usize] > 0.0))
            && (pass != Pass::CutoutSolidHull || !card(t))
    };
    let layers = |t: &[u32; 3]| match pass {
        _ if card(t) => Layers::Card {
            two_sided: part.double_sided,
        },
        Pass::Rest => Layers::Back,
        Pass::All | Pass::CutoutSolidHull => Layers::Front,
    };
    let boundary = |a: u32, b: u32| {
        inputs
            .card_edges
            .is_some_and(|e| e.get(&(a.min(b), a.max(b))) == Some(&1))
    };
    let split = inputs.split.as_ref().map(|u| emit::Split {
        corners: u.corners,
        classes: u.classes,
    });
    let (used, indices) = emit::compact(
        tris,
        welded.positions.len(),
        s.parts.len() == 1 && inputs.cards.is_empty(),
        split.as_ref(),
        keep,
        layers,
        boundary,
    );
    if indices.is_empty() {
        return None;
    }
    let skin = part
        .skin_types
        .iter()
        .enumerate()
        .map(|(set, &types)| emit::SkinSet {
            joints: used
                .iter()
                .map(|u| inputs.joints[set][u.vertex as usize].map(f32::from))
                .collect(),
            weights: used
                .iter()
                .map(|u| inputs.weights[set][u.vertex as usize])
                .collect(),
            types,
        })
        .collect();
    // A cut-out part's layers behind its surface (and both layers of a cut-out card) sit just
    // behind it: the line along its cut edges comes from the grown mask, and a layer a whole
    // width behind would slide to one side of a leaf or a hole seen at an angle.
    let depth = |u: &HullVertex| -> f32 {
        let card = inputs.cards.get(u.vertex as usize) == Some(&true);
        match u.kind {
            emit::VertexKind::Back if part.cutout.is_some() => CUTOUT_CARD_DEPTH,
            emit::VertexKind::Front if part.cutout.is_some() && card => CUTOUT_CARD_DEPTH,
            _ => 1.0,
        }
    };
    let targets = inputs
        .deltas
        .iter()
        .map(|d| d.as_ref().and_then(|d| hull_target(&used, d, &depth)))
        .collect();
    let uvs = match &part.cutout {
        Some(c) => (0..c.sets)
            .map(|set| used.iter().map(|u| s.uvs[set][u.source as usize]).collect())
            .collect(),
        None => Vec::new(),
    };
    // The widths its vertices got (rim inner edges stay on the body and have none).
    let (mut lo, mut hi) = (f32::INFINITY, 0.0f32);
    for u in used
        .iter()
        .filter(|u| u.kind.placed_as() != emit::VertexKind::Inner)
    {
        let w = inputs
            .factors
            .map_or(inputs.width, |f| f[u.vertex as usize] * inputs.file_width);
        lo = lo.min(w);
        hi = hi.max(w);
    }
    Some(HullPrimitive {
        body_primitive: part.primitive,
        positions: used
            .iter()
            .map(|u| {
                let p = welded.positions[u.vertex as usize];
                // The flat bands of a two-sided card's two rims lie in one plane: each outer
                // edge sits a hair towards the side its rim faces, so that a ray tracer
                // (Cycles) meets the one that faces it first rather than either at random. The
                // inner edges stay exactly on the card's edge (off it, a sliver of background
                // opens between the card and its line), as does a single-sided card's whole
                // rim (out of the plane, it would face a viewer just behind the card).
                let behind = inputs.offsets.at(emit::VertexKind::Back, u.vertex);
                let side = match u.kind {
                    emit::VertexKind::Outer if part.double_sided => -RIM_SIDE_GAP,
                    emit::VertexKind::OuterOther => RIM_SIDE_GAP,
                    _ => 0.0,
                };
                (p + inputs.offsets.at(u.kind, u.vertex) * depth(u) + behind * side).to_array()
            })
            .collect(),
        indices,
        skin,
        targets,
        uvs,
        material: 0,
        width: inputs.width,
        width_range: if lo <= hi { [lo, hi] } else { [0.0, 0.0] },
    })
}

/// How far towards the side it faces a two-sided card's flat rim band's outer edge sits off the
/// card's plane, as a share of the distance of the card's layer behind it.
pub const RIM_SIDE_GAP: f32 = 0.01;

/// How far behind a cutout card its hull layers sit, as a share of the width.
pub const CUTOUT_CARD_DEPTH: f32 = 0.1;

/// One target's deltas at the hull's vertices (`None` when they are all zero); `depth` scales
/// the change of a vertex's offset (see [`CUTOUT_CARD_DEPTH`]).
fn hull_target(
    used: &[HullVertex],
    deltas: &PerKind<Vec<Vec3>>,
    depth: &dyn Fn(&HullVertex) -> f32,
) -> Option<Vec<[f32; 3]>> {
    let out: Vec<[f32; 3]> = used
        .iter()
        .map(|u| {
            let d = deltas.at(u.kind, u.vertex);
            let k = depth(u);
            if k == 1.0 {
                return d.to_array();
            }
            // The body's own delta plus k times the change of the offset.
            let moved = deltas.at(emit::VertexKind::Inner, u.vertex);
            (moved + (d - moved) * k).to_array()
        })
        .collect();
    out.iter().any(|d| *d != [0.0; 3]).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::emit::VertexKind;

    #[test]
    fn notes_say_what_was_counted() {
        let notes = MeshNotes {
            mesh: 3,
            card_vertices: 4,
            lengthened: 2,
            longest: 1.5,
            empty_primitives: vec![1],
            ..Default::default()
        };
        let lines = notes.lines();
        assert_eq!(lines.len(), 3, "{lines:?}");
        assert!(lines[0].starts_with("mesh 3: 4 vertices belong to cards"));
        assert!(lines[1].contains("up to 1.50x"));
        assert!(lines[2].contains("primitive 1: nothing left"));
    }

    #[test]
    fn unused_kinds_read_as_zero() {
        let d = PerKind {
            front: vec![Vec3::X],
            back: Vec::new(),
            inner: Vec::new(),
            outer: Vec::new(),
            fold: Vec::new(),
            fold_other: Vec::new(),
        };
        let used = [
            HullVertex {
                vertex: 0,
                kind: VertexKind::Front,
                source: u32::MAX,
            },
            HullVertex {
                vertex: 0,
                kind: VertexKind::Back,
                source: u32::MAX,
            },
        ];
        assert_eq!(
            hull_target(&used, &d, &|_| 1.0),
            Some(vec![[1.0, 0.0, 0.0], [0.0; 3]])
        );
    }
}
