//! One mesh's hulls: weld its surface, find each welded vertex's offset (and which parts are
//! cards), follow its morph targets, then cut the hull into one primitive per body primitive.
//! Each step is a function; [`build`] runs them in order.

use crate::cards;
use crate::directions::{DirectionOptions, PerVertex};
use crate::emit::{self, HullPrimitive, HullVertex, Layers, PerKind};
use crate::offset::{self, MeshSetup, Offsets, Placement, SkinWeights};
use crate::options::OutlineColor;
use crate::surface::{Part, Surface};
use crate::weld::{self, Welded};
use glam::Vec3;
use std::collections::HashMap;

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
}

/// What the steps noticed, counted; [`MeshNotes::lines`] says it.
#[derive(Debug, Default)]
pub(super) struct MeshNotes {
    mesh: usize,
    skin_conflicts: usize,
    card_vertices: usize,
    no_direction: usize,
    open: usize,
    lengthened: usize,
    longest: f32,
    empty_primitives: Vec<usize>,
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
        if self.card_vertices > 0 {
            out.push(format!(
                "mesh {m}: {} vertices belong to cards (open sheets or inward-facing parts): their hull goes behind them, with a rim along their open edges",
                self.card_vertices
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
        for p in &self.empty_primitives {
            out.push(format!("mesh {m} primitive {p}: nothing left to outline"));
        }
        out
    }
}

/// Weld, direct and offset one mesh's surface, then cut it into hull primitives.
///
/// `width` is the file's world-space width and `diagonal` the scene's (for parts whose width is
/// a fraction of it).
pub(super) fn build(mut s: Surface, placement: &Placement, width: f32, diagonal: f32) -> MeshHulls {
    let mut notes = MeshNotes {
        mesh: s.mesh,
        ..Default::default()
    };
    // The epsilon is given in scene units; the weld works in the mesh's own.
    let epsilon = s.options.weld_epsilon / placement.mean_scale();
    let welded = weld::weld(&mut s.positions, &mut s.triangles, epsilon);
    notes.skin_conflicts = skin_conflicts(&s, &welded);

    // Per welded vertex: skin, width factor and boundary tilt, from its first body vertex.
    let joints: Vec<Vec<[u16; 4]>> = s.joints.iter().map(|j| gather(&welded, j)).collect();
    let weights: Vec<Vec<[f32; 4]>> = s.weights.iter().map(|w| gather(&welded, w)).collect();
    let part_widths: Vec<f32> = s
        .parts
        .iter()
        .map(|p| p.options.width.resolve(diagonal))
        .collect();
    let part_of = part_of_vertex(&s.parts, s.positions.len());
    let factors = width_factors(&s, &welded, &part_of, &part_widths, width);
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

    let (base, cards) = base_offsets(&setup, &welded.positions, &mut notes);
    let deltas = target_deltas(&s, &welded, &setup, &base, &cards);
    let card_edges = card_boundary_edges(&s.triangles, &cards);

    let mut parts = Vec::with_capacity(s.parts.len());
    for (p, part) in s.parts.iter().enumerate() {
        let rims = part.options.stretch_edges > 0.0;
        let hull = part_hull(
            &s,
            part,
            &welded,
            &HullInputs {
                offsets: &base.offsets,
                cards: &cards,
                card_edges: rims.then_some(&card_edges),
                factors: factors.as_deref(),
                joints: &joints,
                weights: &weights,
                deltas: &deltas,
                width: part_widths[p],
            },
        );
        match hull {
            Some(hull) => parts.push(PartHull {
                hull,
                body_material: part.material,
                color: part.options.color,
            }),
            None => notes.empty_primitives.push(part.primitive),
        }
    }
    MeshHulls {
        mesh: s.mesh,
        parts,
        notes,
    }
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
/// that are not the outside of a solid: their hull goes behind them, see `cards`).
fn base_offsets(
    setup: &MeshSetup,
    positions: &[Vec3],
    notes: &mut MeshNotes,
) -> (Offsets, Vec<bool>) {
    let mut base = offset::offsets(setup, positions, &[]);
    let cards = if base.directions.open.is_empty() {
        Vec::new()
    } else {
        cards::card_vertices(positions, setup.triangles, &base.directions.open)
    };
    notes.card_vertices = cards.iter().filter(|&&c| c).count();
    if notes.card_vertices > 0 {
        base = offset::offsets(setup, positions, &cards);
    }
    notes.no_direction = base.directions.zero;
    notes.open = base.directions.open.len();
    for &l in &base.directions.lengths {
        if l > 1.001 {
            notes.lengthened += 1;
            notes.longest = notes.longest.max(l);
        }
    }
    (base, cards)
}

/// Per morph target, the POSITION delta of each kind of hull vertex at each welded vertex:
/// the body's delta plus the change of the offset, recomputed on the morphed surface at
/// weight 1 (`None`: the target moves nothing in this mesh).
fn target_deltas(
    s: &Surface,
    welded: &Welded,
    setup: &MeshSetup,
    base: &Offsets,
    cards: &[bool],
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
            let now = offset::offsets(setup, &morphed, cards).offsets;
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
                inner: moved.clone(),
            })
        })
        .collect()
}

/// The edges a card's rim runs along: each card edge with the number of card triangles that
/// use it (a boundary edge has one).
fn card_boundary_edges(triangles: &[[u32; 3]], cards: &[bool]) -> HashMap<(u32, u32), u32> {
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    if cards.is_empty() {
        return edges;
    }
    for t in triangles.iter().filter(|t| cards[t[0] as usize]) {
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
}

/// The hull primitive of one body primitive (`None` when nothing of it is left to outline).
fn part_hull(
    s: &Surface,
    part: &Part,
    welded: &Welded,
    inputs: &HullInputs,
) -> Option<HullPrimitive> {
    let tris = &s.triangles[part.triangles.clone()];
    let keep = |t: &[u32; 3]| {
        inputs
            .factors
            .is_none_or(|f| t.iter().any(|&w| f[w as usize] > 0.0))
    };
    let layers = |t: &[u32; 3]| match inputs.cards.get(t[0] as usize) {
        Some(true) => Layers::Card {
            two_sided: part.double_sided,
        },
        _ => Layers::Front,
    };
    let boundary = |a: u32, b: u32| {
        inputs
            .card_edges
            .is_some_and(|e| e.get(&(a.min(b), a.max(b))) == Some(&1))
    };
    let (used, indices) = emit::compact(
        tris,
        welded.positions.len(),
        s.parts.len() == 1 && inputs.cards.is_empty(),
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
    let targets = inputs
        .deltas
        .iter()
        .map(|d| d.as_ref().and_then(|d| hull_target(&used, d)))
        .collect();
    Some(HullPrimitive {
        body_primitive: part.primitive,
        positions: emit::displaced(&used, &welded.positions, inputs.offsets),
        indices,
        skin,
        targets,
        material: 0,
        width: inputs.width,
    })
}

/// One target's deltas at the hull's vertices (`None` when they are all zero).
fn hull_target(used: &[HullVertex], deltas: &PerKind<Vec<Vec3>>) -> Option<Vec<[f32; 3]>> {
    let out: Vec<[f32; 3]> = used
        .iter()
        .map(|u| deltas.at(u.kind, u.vertex).to_array())
        .collect();
    out.iter().any(|d| *d != [0.0; 3]).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emit::VertexKind;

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
        };
        let used = [
            HullVertex {
                vertex: 0,
                kind: VertexKind::Front,
            },
            HullVertex {
                vertex: 0,
                kind: VertexKind::Back,
            },
        ];
        assert_eq!(
            hull_target(&used, &d),
            Some(vec![[1.0, 0.0, 0.0], [0.0; 3]])
        );
    }
}
