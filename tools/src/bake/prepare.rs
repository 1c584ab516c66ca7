//! Step 3a of a bake, per mesh: weld its surface, remove internal walls, gather each welded
//! vertex's skin and width, then find its offsets, its cards and its morph targets' deltas.
//! What [`finish`](super::finish) then cuts into hull primitives.

use super::notes::MeshNotes;
use super::widths::{limit_to_part_size, width_factors};
use crate::hull::cards;
use crate::hull::directions::{DirectionOptions, PerVertex};
use crate::hull::emit::PerKind;
use crate::hull::offset::{self, MeshSetup, Offsets, Placement, SkinWeights};
use crate::hull::parts::{self, Components};
use crate::hull::surface::{Part, Surface};
use crate::hull::weld::{self, Welded};
use glam::Vec3;

/// One mesh's surface welded, directed and offset, its cards found: what [`finish`](super::finish::finish) cuts
/// into hull primitives once it is known what its cards may lie on.
pub(super) struct Prepared<'a> {
    pub(super) s: Surface,
    pub(super) placement: &'a Placement,
    pub(super) width: f32,
    pub(super) notes: MeshNotes,
    pub(super) corners: Option<Vec<[u32; 3]>>,
    pub(super) welded: Welded,
    pub(super) components: Components,
    pub(super) joints: Vec<Vec<[u16; 4]>>,
    pub(super) weights: Vec<Vec<[f32; 4]>>,
    pub(super) part_widths: Vec<f32>,
    pub(super) factors: Option<Vec<f32>>,
    pub(super) base: Offsets,
    pub(super) cards: Vec<bool>,
    pub(super) deltas: Vec<Option<PerKind<Vec<Vec3>>>>,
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

/// Weld, direct and offset one mesh's surface and find its cards (see [`finish`](super::finish::finish)).
///
/// Long because it is the list of steps itself: each statement is one named step, whose
/// results the later ones borrow.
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
    let mut corners = s
        .parts
        .iter()
        .any(|p| p.cutout.is_some())
        .then(|| s.triangles.clone());
    let welded = weld_surface(&mut s, placement, &mut notes);
    let components = parts::components(welded.positions.len(), &s.triangles);
    notes.parts = components.count;
    orient(
        &mut s,
        &welded,
        &components,
        corners.as_deref_mut(),
        &mut notes,
    );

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

/// Weld the surface (in place: its positions become the welded ones, its triangles index them)
/// and make its internal walls (two parts' touching caps) degenerate: they get no hull, every
/// later step skips them, and the body's triangle ranges stay as they are.
fn weld_surface(s: &mut Surface, placement: &Placement, notes: &mut MeshNotes) -> Welded {
    // The epsilon is given in scene units; the weld works in the mesh's own.
    let epsilon = s.options.weld_epsilon / placement.mean_scale();
    let welded = weld::weld(&mut s.positions, &mut s.triangles, epsilon);
    let walls = weld::internal_walls(&s.triangles);
    for (t, &wall) in s.triangles.iter_mut().zip(&walls) {
        if wall {
            *t = [t[0]; 3];
            notes.wall_triangles += 1;
        }
    }
    notes.skin_conflicts = skin_conflicts(s, &welded);
    welded
}

/// Turn round the double-sided parts that are wound inward (see
/// [`cards::orient_double_sided`]), and the body corners of their triangles with them.
fn orient(
    s: &mut Surface,
    welded: &Welded,
    components: &Components,
    corners: Option<&mut [[u32; 3]]>,
    notes: &mut MeshNotes,
) {
    if !s.parts.iter().any(|p| p.double_sided) {
        return;
    }
    let mut double = vec![false; s.triangles.len()];
    for part in s.parts.iter().filter(|p| p.double_sided) {
        double[part.triangles.clone()].fill(true);
    }
    let (turned, count) =
        cards::orient_double_sided(&welded.positions, &mut s.triangles, components, |t| {
            double[t]
        });
    notes.turned = count;
    if let Some(corners) = corners {
        for (c, _) in corners.iter_mut().zip(&turned).filter(|(_, t)| **t) {
            c.swap(1, 2);
        }
    }
}

/// `data` (one value per body vertex) for each welded vertex, from the first body vertex
/// welded into it.
pub(super) fn gather<T: Copy>(welded: &Welded, data: &[T]) -> Vec<T> {
    welded
        .first_source
        .iter()
        .map(|&v| data[v as usize])
        .collect()
}

/// For each body vertex, the index of its part.
pub(super) fn part_of_vertex(parts: &[Part], count: usize) -> Vec<u16> {
    let mut out = vec![0u16; count];
    for (p, part) in parts.iter().enumerate() {
        out[part.vertices.clone()].fill(p as u16);
    }
    out
}

/// Body vertices welded into one whose first source disagrees with them on joints or weights.
pub(super) fn skin_conflicts(s: &Surface, welded: &Welded) -> usize {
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

/// Per welded vertex, its part's tilt at open edges; `None` when all parts agree.
pub(super) fn stretch_per_vertex(
    parts: &[Part],
    welded: &Welded,
    part_of: &[u16],
) -> Option<Vec<f32>> {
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
pub(super) fn base_offsets(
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
    // No later step reads the directions (the offsets hold what the hull needs): 12 bytes a
    // vertex less while the hull is built, where a big mesh's bake peaks.
    base.directions = Default::default();
    (base, cards, behind)
}

/// Per morph target, the POSITION delta of each kind of hull vertex at each welded vertex:
/// the body's delta plus the change of the offset, recomputed on the morphed surface at
/// weight 1 (`None`: the target moves nothing in this mesh).
pub(super) fn target_deltas(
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
