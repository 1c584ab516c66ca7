//! Step 3b of a bake, per mesh: cut a prepared mesh into one hull primitive per body primitive
//! (two for a cut-out one): which triangles and layers each gets, the rims along its cards'
//! open edges, the decals that get none, and the mask a cut-out hull follows.

use super::notes::MeshNotes;
use super::prepare::Prepared;
use super::widths::{grow_texels, median_width};
use crate::hull::cutout::Cutout;
use crate::hull::decals::{self, Ground};
use crate::hull::emit::{self, HullPrimitive, HullVertex, Layers, PerKind};
use crate::hull::parts::Components;
use crate::hull::simplify::{self, Simplified};
use crate::hull::surface::{Part, Surface};
use crate::hull::weld::Welded;
use crate::settings::options::OutlineColor;
use crate::settings::values::BUDGET_ERROR;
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

/// Cut a prepared mesh into hull primitives. `ground` is what a card may lie on (every
/// outlined triangle of the file, in world space) with the index of this surface's first
/// triangle in it; a card lying on it is a decal and gets no rim. `offset_attribute`: keep
/// each hull vertex's offset for `_OUTLINE_OFFSET`.
pub(super) fn finish(
    mut m: Prepared,
    ground: Option<(&Ground, u32)>,
    offset_attribute: bool,
) -> MeshHulls {
    let decals = find_decals(&m, ground);
    m.notes.decals = decals.iter().filter(|&&d| d).count();
    let card_edges = card_boundary_edges(&m.s.triangles, &m.cards, &m.components, &decals);
    let uv_classes = m.corners.as_ref().map(|_| uv_classes(&m.s, &m.welded));
    let mut whole = whole_surface_hull(&mut m);

    let s = &m.s;
    let mut parts = Vec::with_capacity(s.parts.len());
    let mut empty = Vec::new();
    let mut simplified_all = Vec::new();
    for (p, part) in s.parts.iter().enumerate() {
        let rims = part.options.stretch_edges > 0.0;
        let split = match (&m.corners, &uv_classes, &part.cutout) {
            (Some(c), Some(classes), Some(_)) => Some(UvSplit {
                corners: &c[part.triangles.clone()],
                classes,
            }),
            _ => None,
        };
        let inputs = HullInputs {
            offsets: &m.base.offsets,
            cards: &m.cards,
            card_edges: rims.then_some(&card_edges),
            factors: m.factors.as_deref(),
            joints: &m.joints,
            weights: &m.weights,
            deltas: &m.deltas,
            width: m.part_widths[p],
            file_width: m.width,
            split,
            mesh_scale: m.placement.mean_scale(),
            offset_attribute,
        };
        let hulls = part_hulls(s, part, &m.welded, &inputs, whole.take());
        let mut any = false;
        for (pass, (hull, simplified)) in hulls {
            any = true;
            simplified_all.extend(simplified);
            parts.push(PartHull {
                hull,
                body_material: part.material,
                color: part.options.color,
                cutout: part.cutout.as_ref().map(|c| part_cutout(&m, p, pass, c)),
            });
        }
        if !any {
            empty.push(part.primitive);
        }
    }
    m.notes.empty_primitives.extend(empty);
    m.notes.simplified.extend(simplified_all);
    MeshHulls {
        mesh: m.s.mesh,
        parts,
        notes: m.notes,
    }
}

/// The hull triangles of a mesh of one part without cards or cutouts whose every triangle keeps
/// a line (no internal wall, no zero width): its surface's own triangles turned over, in its
/// welded numbering, as [`emit::compact`] makes them, but in place: the surface's triangle list
/// becomes the hull's index list (a big mesh's largest array is not copied, and the bake's
/// peak memory is less by its size); the body positions and components are let go. `None`
/// (the surface untouched) for any other mesh.
fn whole_surface_hull(m: &mut Prepared) -> Option<(Vec<HullVertex>, Vec<u32>)> {
    let [part] = m.s.parts.as_slice() else {
        return None;
    };
    let factors = m.factors.as_deref();
    let keeps = |t: &[u32; 3]| {
        t[0] != t[1]
            && t[1] != t[2]
            && t[0] != t[2]
            && factors.is_none_or(|f| t.iter().any(|&w| f[w as usize] > 0.0))
    };
    if !m.cards.is_empty() || part.cutout.is_some() || !m.s.triangles.iter().all(keeps) {
        return None;
    }
    let mut triangles = std::mem::take(&mut m.s.triangles);
    // Nothing after this reads the body positions or the components of such a mesh (they
    // serve cards, cutouts and decals): 16 bytes a vertex less where the bake peaks.
    m.s.positions = Vec::new();
    m.components.of = Vec::new();
    for t in &mut triangles {
        t.swap(1, 2); // the winding reversed
    }
    let used = (0..m.welded.positions.len() as u32)
        .map(|vertex| HullVertex {
            vertex,
            kind: emit::VertexKind::Front,
            source: u32::MAX,
        })
        .collect();
    Some((used, triangles.into_flattened()))
}

/// The hull primitives of body primitive `part`, one per pass it needs, each with what
/// simplifying it did: every hull with `--simplify-hull`, else, when together they are over
/// the part's triangle budget (`--hull-budget`), each towards its share of the budget.
fn part_hulls(
    s: &Surface,
    part: &Part,
    welded: &Welded,
    inputs: &HullInputs,
    mut made: Option<(Vec<HullVertex>, Vec<u32>)>,
) -> Vec<(Pass, (HullPrimitive, Option<Simplified>))> {
    // A cut-out solid's inverted hull is a primitive of its own, with a mask grown further
    // (see SOLID_CUTOUT_GROWTH); its layer behind the surface and its cards' layers follow
    // the mask grown by the width.
    let passes: &[Pass] = if part.cutout.is_some() {
        &[Pass::CutoutSolidHull, Pass::Rest]
    } else {
        &[Pass::All]
    };
    let built: Vec<_> = passes
        .iter()
        .filter_map(|&pass| Some((pass, part_hull(s, part, welded, inputs, pass, made.take())?)))
        .collect();
    let error = part.options.simplify_hull;
    let targets = (error == 0.0).then(|| over_budget(part, &built)).flatten();
    built
        .into_iter()
        .enumerate()
        .map(|(i, (pass, (mut hull, used)))| {
            let clearance = || clearance(part, inputs, &used, inputs.mesh_scale);
            if error > 0.0 {
                let simplified = simplify::simplify(&mut hull, &clearance(), error);
                return (pass, (hull, Some(simplified)));
            }
            let Some(target) = targets.as_ref().map(|t| t[i]) else {
                return (pass, (hull, None));
            };
            // Simplified at the budget's error: a hull that nothing could be taken off (all
            // rim, every vertex locked) stays as it was built, not reordered, so the budget
            // changes only what it shrinks.
            let mut smaller = hull.clone();
            let simplified =
                simplify::simplify_to(&mut smaller, &clearance(), BUDGET_ERROR, target);
            if smaller.indices.len() < hull.indices.len() {
                (pass, (smaller, Some(simplified)))
            } else {
                (pass, (hull, None))
            }
        })
        .collect()
}

/// Which components of a prepared mesh are decals: cards lying on `ground` (with the index of
/// this surface's first triangle in it) within their own line's width. None without a ground.
fn find_decals(m: &Prepared, ground: Option<(&Ground, u32)>) -> Vec<bool> {
    let Some((ground, first)) = ground.filter(|_| m.cards.contains(&true)) else {
        return Vec::new();
    };
    let world =
        super::place::world_positions(m.placement, &m.welded.positions, &m.joints, &m.weights);
    // A decal lies within its own line's width of the surface below it.
    let mut reach = vec![0.0f32; m.components.count];
    for (w, _) in m.cards.iter().enumerate().filter(|c| *c.1) {
        let c = m.components.of[w] as usize;
        let factor = m.factors.as_ref().map_or(1.0, |f| f[w]);
        reach[c] = reach[c].max(m.width * factor);
    }
    decals::decal_components(
        &world,
        &m.s.triangles,
        &m.cards,
        &m.components,
        &reach,
        ground,
        first,
    )
}

/// How the hull of part `p` (made in `pass`) follows the part's cutout `c`: the mask grown by
/// the part's median line in texels (twice that for a cut-out solid's inverted hull).
fn part_cutout(m: &Prepared, p: usize, pass: Pass, c: &Arc<Cutout>) -> PartCutout {
    let s = &m.s;
    let part = &s.parts[p];
    let line = median_width(s, part, m.factors.as_deref(), m.part_widths[p], m.width);
    let body = m
        .corners
        .as_deref()
        .map_or(&[][..], |c| &c[part.triangles.clone()]);
    let growth = match pass {
        Pass::CutoutSolidHull => SOLID_CUTOUT_GROWTH,
        _ => 1.0,
    };
    PartCutout {
        cutout: c.clone(),
        shape_frac: part.options.max_width_frac_of_part.max(0.0),
        grow_texels: Some(grow_texels(
            s,
            body,
            c,
            m.placement.mean_scale(),
            line * growth,
        )),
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
    /// Keep each hull vertex's offset (`--offset-attribute`).
    offset_attribute: bool,
    /// World units per mesh unit (the node's scale, a skin's mean): widths are in world units,
    /// the hull in the mesh's, as for `--weld-epsilon`; simplification needs the clearance in
    /// the hull's units.
    mesh_scale: f32,
}

/// When the hulls `built` of `part` have more triangles than its budget allows (see
/// `--hull-budget`): each one's share of the allowed triangles, in proportion to its size.
fn over_budget(
    part: &Part,
    built: &[(Pass, (HullPrimitive, Vec<HullVertex>))],
) -> Option<Vec<usize>> {
    let budget = part.options.hull_budget;
    let body = part.triangles.len();
    let sizes: Vec<usize> = built
        .iter()
        .map(|(_, (h, _))| h.indices.len() / 3)
        .collect();
    let total: usize = sizes.iter().sum();
    let allowed = (f64::from(budget) * body as f64).floor() as usize;
    if budget <= 0.0 || total <= allowed {
        return None;
    }
    Some(
        sizes
            .iter()
            .map(|&n| (allowed * n / total).max(1))
            .collect(),
    )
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
/// nothing of it is left to outline), with the hull vertices it was made of; `made`: those
/// and its triangles where they were made already (see [`whole_surface_hull`]).
fn part_hull(
    s: &Surface,
    part: &Part,
    welded: &Welded,
    inputs: &HullInputs,
    pass: Pass,
    made: Option<(Vec<HullVertex>, Vec<u32>)>,
) -> Option<(HullPrimitive, Vec<HullVertex>)> {
    let (used, indices) = made.unwrap_or_else(|| hull_triangles(s, part, welded, inputs, pass));
    if indices.is_empty() {
        return None;
    }
    let depth = |u: &HullVertex| layer_depth(part, inputs, u);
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
    let positions = hull_positions(part, welded, inputs, &used);
    let (offsets, offset_targets) = if inputs.offset_attribute {
        applied_offsets(welded, inputs, &used, &positions, &depth)
    } else {
        (None, Vec::new())
    };
    let hull = HullPrimitive {
        body_primitive: part.primitive,
        positions,
        indices,
        skin: skin_sets(part, inputs, &used),
        targets,
        uvs,
        material: 0,
        width: inputs.width,
        width_range: width_range(inputs, &used),
        offsets,
        offset_targets,
        screen_width: part.screen_width,
    };
    Some((hull, used))
}

/// How far each hull vertex lies from the body by design, in mesh units, for
/// [`simplify::simplify`]: the line width there (at most its offset: none where it has no
/// direction) times its layer's depth; 0 for rims, which keep their edges.
fn clearance(part: &Part, inputs: &HullInputs, used: &[HullVertex], mesh_scale: f32) -> Vec<f32> {
    used.iter()
        .map(|u| match u.kind {
            emit::VertexKind::Front | emit::VertexKind::Back => {
                let line = inputs
                    .factors
                    .map_or(inputs.width, |f| f[u.vertex as usize] * inputs.file_width);
                let offset = inputs.offsets.at(u.kind, u.vertex).length();
                (line / mesh_scale).min(offset) * layer_depth(part, inputs, u)
            }
            _ => 0.0,
        })
        .collect()
}

/// One morph target's change of each hull vertex's offset (`None`: none changes).
type OffsetChange = Option<Vec<[f32; 3]>>;

/// What `_OUTLINE_OFFSET` holds: each hull vertex's position less the body position it was
/// pushed out from (exactly what the bake applied, rims, folds, layers and width factors
/// included), and per morph target the change of that offset (`None` where it is zero).
fn applied_offsets(
    welded: &Welded,
    inputs: &HullInputs,
    used: &[HullVertex],
    positions: &[[f32; 3]],
    depth: &dyn Fn(&HullVertex) -> f32,
) -> (Option<Vec<[f32; 3]>>, Vec<OffsetChange>) {
    let offsets = used
        .iter()
        .zip(positions)
        .map(|(u, p)| (Vec3::from(*p) - welded.positions[u.vertex as usize]).to_array())
        .collect();
    let targets = inputs
        .deltas
        .iter()
        .map(|d| {
            let d = d.as_ref()?;
            // A hull vertex moves by the body's delta plus `depth` times its offset's change
            // (see `hull_target`): the offset's part of it.
            let change: Vec<[f32; 3]> = used
                .iter()
                .map(|u| {
                    let moved = d.at(emit::VertexKind::Inner, u.vertex);
                    ((d.at(u.kind, u.vertex) - moved) * depth(u)).to_array()
                })
                .collect();
            change.iter().any(|c| *c != [0.0; 3]).then_some(change)
        })
        .collect();
    (Some(offsets), targets)
}

/// The hull vertices and triangles of `part` that `pass` makes (see [`emit::compact`]): which
/// triangles keep a line, which layers each gets, and where its cards' rims run.
fn hull_triangles(
    s: &Surface,
    part: &Part,
    welded: &Welded,
    inputs: &HullInputs,
    pass: Pass,
) -> (Vec<HullVertex>, Vec<u32>) {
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
    emit::compact(
        tris,
        welded.positions.len(),
        s.parts.len() == 1 && inputs.cards.is_empty(),
        split.as_ref(),
        keep,
        layers,
        boundary,
    )
}

/// The hull vertices' JOINTS_n and WEIGHTS_n, one set per body set, in the body's types.
fn skin_sets(part: &Part, inputs: &HullInputs, used: &[HullVertex]) -> Vec<emit::SkinSet> {
    part.skin_types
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
        .collect()
}

/// The share of its offset a hull vertex takes. A cut-out part's layers behind its surface (and
/// both layers of a cut-out card) sit just behind it: the line along its cut edges comes from
/// the grown mask, and a layer a whole width behind would slide to one side of a leaf or a
/// hole seen at an angle.
fn layer_depth(part: &Part, inputs: &HullInputs, u: &HullVertex) -> f32 {
    let card = inputs.cards.get(u.vertex as usize) == Some(&true);
    match u.kind {
        emit::VertexKind::Back if part.cutout.is_some() => CUTOUT_CARD_DEPTH,
        emit::VertexKind::Front if part.cutout.is_some() && card => CUTOUT_CARD_DEPTH,
        _ => 1.0,
    }
}

/// The hull vertices' positions: each welded position pushed out by its kind's offset.
fn hull_positions(
    part: &Part,
    welded: &Welded,
    inputs: &HullInputs,
    used: &[HullVertex],
) -> Vec<[f32; 3]> {
    used.iter()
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
            (p + inputs.offsets.at(u.kind, u.vertex) * layer_depth(part, inputs, u) + behind * side)
                .to_array()
        })
        .collect()
}

/// The least and greatest line width of the hull's vertices (rim inner edges stay on the body
/// and have none); `[0, 0]` when no vertex has one.
fn width_range(inputs: &HullInputs, used: &[HullVertex]) -> [f32; 2] {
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
    if lo <= hi { [lo, hi] } else { [0.0, 0.0] }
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
