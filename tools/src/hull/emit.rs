//! Pass 5, emit: append the hull primitives, their accessors and the outline materials to the
//! document. Only appends: every existing index and byte stays where it was.

use crate::asset::document::{Document, Role, mark};
use crate::hull::surface::SkinTypes;
use crate::settings::color::{Color, hex_color};
use glam::Vec3;
use serde_json::{Map, Value, json};

/// `extras` for accessors and buffer views that hold hull data.
pub fn data_mark() -> Value {
    mark(Role::HullData, Map::new())
}

/// One JOINTS_n / WEIGHTS_n pair of a hull, in the body's accessor types.
#[derive(Clone)]
pub struct SkinSet {
    /// Joint indices per vertex.
    pub joints: Vec<[f32; 4]>,
    /// Weights per vertex.
    pub weights: Vec<[f32; 4]>,
    /// The body's accessor types.
    pub types: SkinTypes,
}

/// The hull of one body primitive, ready to append.
#[derive(Clone)]
pub struct HullPrimitive {
    /// The index, in its mesh, of the body primitive this is the hull of.
    pub body_primitive: usize,
    /// Hull vertex positions (mesh space).
    pub positions: Vec<[f32; 3]>,
    /// Triangles, winding already reversed.
    pub indices: Vec<u32>,
    /// JOINTS_n / WEIGHTS_n sets.
    pub skin: Vec<SkinSet>,
    /// POSITION delta per morph target (`None`: this target moves nothing here).
    pub targets: Vec<Option<Vec<[f32; 3]>>>,
    /// TEXCOORD_n per set (a cutout hull carries the body's, for its mask).
    pub uvs: Vec<Vec<[f32; 2]>>,
    /// Outline material index.
    pub material: usize,
    /// World-space width it was baked with.
    pub width: f32,
    /// The smallest and largest width its vertices got (width factors, small parts).
    pub width_range: [f32; 2],
    /// The offset each vertex was given (mesh space), written as `_OUTLINE_OFFSET` when asked
    /// for (`--offset-attribute`).
    pub offsets: Option<Vec<[f32; 3]>>,
    /// Per morph target, the change of each vertex's offset (`None`: none changes).
    pub offset_targets: Vec<Option<Vec<[f32; 3]>>>,
    /// The line's width as a share of the screen height when its material asks for a width on
    /// screen (MToon's screenCoordinates), recorded for engines that draw it so.
    pub screen_width: Option<f32>,
}

/// The name of the attribute that holds each hull vertex's offset (an application-specific
/// attribute: glTF asks for the leading underscore).
pub const OFFSET_ATTRIBUTE: &str = "_OUTLINE_OFFSET";

/// Append `hull` and return the primitive's JSON.
pub fn primitive(doc: &mut Document, hull: &HullPrimitive) -> Value {
    let extras = Some(data_mark());
    let count = hull.positions.len();
    let mut attributes = Map::new();
    attributes.insert(
        "POSITION".into(),
        json!(doc.push_vec3(&hull.positions, extras.clone())),
    );
    for (set, s) in hull.skin.iter().enumerate() {
        let joints = doc.push_vec4(&s.joints, s.types.joints, false, extras.clone());
        let weights = doc.push_vec4(
            &s.weights,
            s.types.weights,
            s.types.normalized,
            extras.clone(),
        );
        attributes.insert(format!("JOINTS_{set}"), json!(joints));
        attributes.insert(format!("WEIGHTS_{set}"), json!(weights));
    }
    for (set, uv) in hull.uvs.iter().enumerate() {
        attributes.insert(
            format!("TEXCOORD_{set}"),
            json!(doc.push_floats(uv, extras.clone())),
        );
    }
    if let Some(offsets) = &hull.offsets {
        attributes.insert(
            OFFSET_ATTRIBUTE.into(),
            json!(doc.push_vec3(offsets, extras.clone())),
        );
    }
    let indices = doc.push_indices(&hull.indices, count, extras.clone());
    let mut p = Map::new();
    p.insert("attributes".into(), Value::Object(attributes));
    p.insert("indices".into(), json!(indices));
    p.insert("material".into(), json!(hull.material));
    if !hull.targets.is_empty() {
        p.insert("targets".into(), targets_json(doc, hull, extras));
    }
    let mut fields = Map::new();
    fields.insert("width".into(), json!(f64::from(hull.width)));
    if hull.width_range != [hull.width; 2] {
        fields.insert(
            "widthRange".into(),
            json!([
                f64::from(hull.width_range[0]),
                f64::from(hull.width_range[1])
            ]),
        );
    }
    fields.insert("body".into(), json!(hull.body_primitive));
    if let Some(share) = hull.screen_width {
        // The share as the material gave it (0.003, not its f64 widening 0.0030000000260...).
        let share: f64 = share.to_string().parse().unwrap_or(f64::from(share));
        fields.insert("screenWidth".into(), json!(share));
    }
    p.insert("extras".into(), mark(Role::Hull, fields));
    Value::Object(p)
}

/// Append `hull`'s morph targets (POSITION, and `_OUTLINE_OFFSET` when it has offsets) and
/// return their JSON.
fn targets_json(doc: &mut Document, hull: &HullPrimitive, extras: Option<Value>) -> Value {
    let count = hull.positions.len();
    // Targets that move nothing here share one accessor of real zeros: readers such as
    // the `gltf` crate refuse accessors without a buffer view, though the spec allows them.
    let mut zeros = None;
    let mut deltas = |doc: &mut Document, t: Option<&Vec<[f32; 3]>>| match t {
        Some(d) => doc.push_vec3(d, extras.clone()),
        None => *zeros.get_or_insert_with(|| doc.push_vec3(&vec![[0.0; 3]; count], extras.clone())),
    };
    let targets: Vec<Value> = hull
        .targets
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let mut target = Map::new();
            target.insert("POSITION".into(), json!(deltas(doc, t.as_ref())));
            // The offset is morphed like a direction: each target carries its change.
            if hull.offsets.is_some() {
                let o = hull.offset_targets.get(i).and_then(Option::as_ref);
                target.insert(OFFSET_ATTRIBUTE.into(), json!(deltas(doc, o)));
            }
            Value::Object(target)
        })
        .collect();
    Value::Array(targets)
}

/// Append an outline material of `color` (linear RGB) and return its index. The material is
/// unlit, opaque and single-sided (that is what hides the hull's near side), with the
/// fallback values KHR_materials_unlit recommends for viewers without the extension.
pub fn outline_material(doc: &mut Document, color: Color) -> usize {
    let hex = hex_color(color);
    let material = json!({
        "name": format!("celhull outline {hex}"),
        "pbrMetallicRoughness": {
            "baseColorFactor": [f64::from(color[0]), f64::from(color[1]), f64::from(color[2]), 1.0],
            "metallicFactor": 0.0,
            "roughnessFactor": 1.0
        },
        "doubleSided": false,
        "extensions": {"KHR_materials_unlit": {}},
        "extras": mark(Role::Outline, {
            let mut m = Map::new();
            m.insert("color".into(), json!(hex));
            m
        })
    });
    doc.push("materials", material)
}

/// What a body triangle gets in the hull.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layers {
    /// The inverted hull: pushed out, winding reversed (solids).
    Front,
    /// Behind the surface, a layer with the winding kept: a cut-out solid's holes get their
    /// line from the layer behind the near wall (its inverted hull is a primitive of its own,
    /// with a mask of its own).
    Back,
    /// Cards: a hull behind the card (winding kept), a rim along its boundary edges in its
    /// plane facing like it, and, when `two_sided`, the same for the other side.
    Card {
        /// Whether the card is seen from both sides (double-sided material): then each side
        /// gets a hull and a rim, whose second band folds out of the plane towards its side.
        two_sided: bool,
    },
}

/// Which copy of a welded vertex a hull vertex is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VertexKind {
    /// Pushed out along the outline direction.
    Front,
    /// Pushed straight behind a card.
    Back,
    /// On a card's boundary, where the body is (the inner edge of its rim).
    Inner,
    /// Across a card's boundary in its plane (the outer edge of its rim).
    Outer,
    /// [`Inner`](Self::Inner) again, for the rim of a two-sided card's other side: vertices of
    /// its own, so that the two rim quads of an edge (the same corners, opposite windings)
    /// are not one face twice (Blender's importer keeps one of two faces on the same
    /// vertices, and the other side lost its rim).
    InnerOther,
    /// [`Outer`](Self::Outer) again, for the other side's rim (see `InnerOther`).
    OuterOther,
    /// The outer edge of a two-sided card rim's second band, folded out of the card's plane
    /// towards the side the rim faces (see [`RIM_FOLD_DEGREES`]): seen at a grazing angle, the
    /// flat band is foreshortened along the far edges, the folded one much less.
    Fold,
    /// [`Fold`](Self::Fold) for the other side's rim of a two-sided card, folded towards that
    /// side.
    FoldOther,
}

/// How far a two-sided card rim's second band is folded out of the card's plane, towards the
/// side the rim faces. Seen from that side at an angle `a` off the card's normal, the flat band
/// along the far edge is `cos(a)` of the width on screen (under a pixel near edge-on) and the
/// folded one `cos(a - fold)`. Single-sided cards get no fold: any face out of the card's plane
/// faces a viewer behind the card at some angle (within `fold` of edge-on), where nothing of
/// the card is drawn to hide it and the original shows nothing.
pub const RIM_FOLD_DEGREES: f32 = 45.0;

impl VertexKind {
    /// The kind whose offset this one takes (the other side's rim vertices sit where the rim's
    /// do).
    pub fn placed_as(self) -> VertexKind {
        match self {
            VertexKind::InnerOther => VertexKind::Inner,
            VertexKind::OuterOther => VertexKind::Outer,
            k => k,
        }
    }
}

/// A hull vertex: a welded vertex, and which copy of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HullVertex {
    /// Welded vertex id.
    pub vertex: u32,
    /// Which copy.
    pub kind: VertexKind,
    /// The body vertex whose texture coordinates it carries (`u32::MAX`: none).
    pub source: u32,
}

/// Hull vertices split by texture coordinates: a hull vertex is a (welded vertex, kind, UV)
/// triple, while its offset stays that of the welded vertex (so the split opens no crack).
pub struct Split<'a> {
    /// The triangles in body vertex ids, parallel to the welded triangles.
    pub corners: &'a [[u32; 3]],
    /// Per body vertex, the representative body vertex of its (welded vertex, UV) class.
    pub classes: &'a [u32],
}

/// One value for each kind of hull vertex (offsets, morph deltas).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PerKind<T> {
    /// For [`VertexKind::Front`].
    pub front: T,
    /// For [`VertexKind::Back`].
    pub back: T,
    /// For [`VertexKind::Inner`].
    pub inner: T,
    /// For [`VertexKind::Outer`].
    pub outer: T,
    /// For [`VertexKind::Fold`].
    pub fold: T,
    /// For [`VertexKind::FoldOther`].
    pub fold_other: T,
}

impl<T> PerKind<T> {
    /// The value for `kind`.
    pub fn get(&self, kind: VertexKind) -> &T {
        match kind.placed_as() {
            VertexKind::Front => &self.front,
            VertexKind::Back => &self.back,
            VertexKind::Outer => &self.outer,
            VertexKind::Fold => &self.fold,
            VertexKind::FoldOther => &self.fold_other,
            _ => &self.inner,
        }
    }
}

impl PerKind<Vec<Vec3>> {
    /// The vector of `kind` at welded vertex `v` (zero where the list is empty: no vertex of
    /// that kind needs one).
    pub fn at(&self, kind: VertexKind, v: u32) -> Vec3 {
        self.get(kind)
            .get(v as usize)
            .copied()
            .unwrap_or(Vec3::ZERO)
    }
}

/// Build a hull primitive's triangles from welded body triangles: solids get the inverted
/// hull (winding reversed); cards a hull behind them (winding kept) and a rim quad on every
/// edge `boundary` names, for each side they are seen from; vertices are
/// renumbered compactly in order of first use. Triangles with two equal vertices are dropped, as
/// are those `keep` rejects. When `triangles` are the whole surface (one part, no cards) the
/// welded numbering already is compact and is kept, unless a triangle is dropped.
#[allow(clippy::too_many_arguments)]
pub fn compact(
    triangles: &[[u32; 3]],
    welded_count: usize,
    whole_surface: bool,
    split: Option<&Split>,
    keep: impl Fn(&[u32; 3]) -> bool,
    layers: impl Fn(&[u32; 3]) -> Layers,
    boundary: impl Fn(u32, u32) -> bool,
) -> (Vec<HullVertex>, Vec<u32>) {
    let usable = |t: &[u32; 3]| t[0] != t[1] && t[1] != t[2] && t[0] != t[2] && keep(t);
    if whole_surface && split.is_none() && triangles.iter().all(usable) {
        let indices = triangles.iter().flat_map(|t| [t[0], t[2], t[1]]).collect();
        let used = (0..welded_count as u32)
            .map(|vertex| HullVertex {
                vertex,
                kind: VertexKind::Front,
                source: u32::MAX,
            })
            .collect();
        return (used, indices);
    }
    // Slots are per welded vertex, or per UV class (a body vertex id) when splitting.
    let mut numbering = Numbering::new(split.map_or(welded_count, |s| s.classes.len()));
    let mut indices = Vec::with_capacity(triangles.len() * 3);
    let mut push = |w: u32, class: u32, kind: VertexKind, indices: &mut Vec<u32>| {
        numbering.push(w, class, kind, indices)
    };
    let class_of = |i: usize, corner: usize| -> u32 {
        split.map_or(u32::MAX, |s| s.classes[s.corners[i][corner] as usize])
    };
    for (i, t) in triangles.iter().enumerate().filter(|(_, t)| usable(t)) {
        let c = [class_of(i, 0), class_of(i, 1), class_of(i, 2)];
        match layers(t) {
            Layers::Front => {
                for k in [0, 2, 1] {
                    push(t[k], c[k], VertexKind::Front, &mut indices);
                }
            }
            Layers::Back => {
                for k in [0, 1, 2] {
                    push(t[k], c[k], VertexKind::Back, &mut indices);
                }
            }
            Layers::Card { two_sided } => {
                for k in [0, 1, 2] {
                    push(t[k], c[k], VertexKind::Back, &mut indices);
                }
                if two_sided {
                    for k in [0, 2, 1] {
                        push(t[k], c[k], VertexKind::Front, &mut indices);
                    }
                }
                for (ka, kb) in [(0, 1), (1, 2), (2, 0)] {
                    let (a, b) = (t[ka], t[kb]);
                    if !boundary(a, b) || !keep(&[a, b, b]) {
                        continue;
                    }
                    // A rim carries the UVs of its edge's corners on both its edges (inner and
                    // outer): a cut-out card's rim shows where the mask at its edge does.
                    let class = |w: u32| if w == a { c[ka] } else { c[kb] };
                    for (w, kind) in rim_corners(a, b, two_sided) {
                        push(w, class(w), kind, &mut indices);
                    }
                }
            }
        }
    }
    (numbering.used, indices)
}

/// Hull vertices numbered in order of first use, one per slot (welded vertex or UV class) and
/// kind.
struct Numbering {
    /// Per kind, per slot: the hull vertex, u32::MAX while there is none (empty while the kind
    /// has none at all).
    slots: [Vec<u32>; 8],
    /// How many slots each kind has.
    slot_count: usize,
    /// The hull vertices so far.
    used: Vec<HullVertex>,
}

impl Numbering {
    /// No hull vertex yet, for `slot_count` slots.
    fn new(slot_count: usize) -> Numbering {
        let mut slots: [Vec<u32>; 8] = std::array::from_fn(|_| Vec::new());
        slots[VertexKind::Front as usize] = vec![u32::MAX; slot_count];
        Numbering {
            slots,
            slot_count,
            used: Vec::new(),
        }
    }

    /// Push onto `indices` the hull vertex of welded vertex `w` with UV class `class` (or
    /// u32::MAX when not splitting) and `kind`, numbering it when it is new.
    fn push(&mut self, w: u32, class: u32, kind: VertexKind, indices: &mut Vec<u32>) {
        let table = &mut self.slots[kind as usize];
        if table.is_empty() {
            *table = vec![u32::MAX; self.slot_count];
        }
        let key = if class == u32::MAX { w } else { class };
        let slot = &mut table[key as usize];
        if *slot == u32::MAX {
            *slot = self.used.len() as u32;
            self.used.push(HullVertex {
                vertex: w,
                kind,
                source: class,
            });
        }
        indices.push(*slot);
    }
}

/// The triangle corners of the rim on card edge (`a`, `b`): a band in the card's plane; a
/// two-sided card's rims also get a band folded out of it (see RIM_FOLD_DEGREES), for each
/// side.
fn rim_corners(a: u32, b: u32, two_sided: bool) -> Vec<(u32, VertexKind)> {
    use VertexKind::{Fold, FoldOther, Inner, InnerOther, Outer, OuterOther};
    let band = |inner, outer| {
        [
            (a, inner),
            (a, outer),
            (b, outer),
            (a, inner),
            (b, outer),
            (b, inner),
        ]
    };
    let other = |inner, outer| {
        [
            (a, inner),
            (b, outer),
            (a, outer),
            (a, inner),
            (b, inner),
            (b, outer),
        ]
    };
    let mut quad = Vec::with_capacity(24);
    quad.extend(band(Inner, Outer));
    if two_sided {
        quad.extend(band(Inner, Fold));
        quad.extend(other(InnerOther, OuterOther));
        quad.extend(other(InnerOther, FoldOther));
    }
    quad
}

/// Hull vertex positions: welded positions plus the offset of their kind.
pub fn displaced(
    used: &[HullVertex],
    positions: &[Vec3],
    offsets: &PerKind<Vec<Vec3>>,
) -> Vec<[f32; 3]> {
    used.iter()
        .map(|u| (positions[u.vertex as usize] + offsets.at(u.kind, u.vertex)).to_array())
        .collect()
}
