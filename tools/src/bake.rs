//! `bake`: the pipeline (surface, weld, directions, offset, emit) that adds an outline hull to
//! every triangle primitive of a document.

use crate::directions::DirectionOptions;
use crate::document::{BakeRecord, Document, MARK, Role, mark, mark_of};
use crate::emit::{self, Color, HullPrimitive};
use crate::error::{Error, Result};
use crate::offset::{self, Placement, SkinWeights};
use crate::scene::{Bounds, Scene};
use crate::strip::{self, StripReport};
use crate::surface::{self, Selection, Surface};
use crate::{cards, weld};
use glam::{Mat4, Vec3};
use rayon::prelude::*;
use serde_json::{Map, Value, json};
use std::collections::{BTreeMap, HashMap};

/// Outline width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Width {
    /// In scene units (metres), in world space.
    Absolute(f32),
    /// As a fraction of the diagonal of the default scene's bounding box.
    Fraction(f32),
}

/// Outline colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OutlineColor {
    /// One colour (linear RGB) for every hull.
    Fixed(Color),
    /// Each body material's base colour, darkened.
    Auto,
}

/// Where hull primitives go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HullAs {
    /// Into the body's own mesh: node transforms, instancing, skins and morph weights apply
    /// to the hull exactly as to the body.
    #[default]
    Primitive,
    /// Into a mesh of its own on a new child node of every node that shows the body (Blender
    /// then shows the outline as an object of its own).
    Mesh,
}

/// Everything `bake` can be asked to do.
#[derive(Debug, Clone)]
pub struct BakeOptions {
    /// Outline width.
    pub width: Width,
    /// Outline colour.
    pub color: OutlineColor,
    /// Where hull primitives go.
    pub hull_as: HullAs,
    /// Weld positions closer than this, in scene units (0: exact matches only).
    pub weld_epsilon: f32,
    /// Face weighting and boundary tilt.
    pub directions: DirectionOptions,
    /// Which primitives get a hull, and per-vertex width.
    pub selection: Selection,
}

/// Default outline width: this fraction of the scene's bounding-box diagonal.
pub const DEFAULT_WIDTH_FRACTION: f32 = 0.005;
/// Default tilt at open boundaries (1 = 45 degrees).
pub const DEFAULT_STRETCH_EDGES: f32 = 1.0;
/// How much `--color auto` darkens a base colour (linear factor; about a third in sRGB).
pub const AUTO_DARKEN: f32 = 0.1;

impl Default for BakeOptions {
    fn default() -> Self {
        BakeOptions {
            width: Width::Fraction(DEFAULT_WIDTH_FRACTION),
            color: OutlineColor::Fixed([0.0; 3]),
            hull_as: HullAs::Primitive,
            weld_epsilon: 0.0,
            directions: DirectionOptions {
                stretch_edges: DEFAULT_STRETCH_EDGES,
                ..Default::default()
            },
            selection: Selection::default(),
        }
    }
}

/// What `bake` did.
#[derive(Debug, Clone, Default)]
pub struct BakeReport {
    /// The world-space width used.
    pub width: f32,
    /// Hull primitives added.
    pub hulls: usize,
    /// Triangles in them.
    pub hull_triangles: usize,
    /// Hull vertices in them.
    pub hull_vertices: usize,
    /// Meshes that got a hull.
    pub meshes: usize,
    /// Outline materials added.
    pub materials: usize,
    /// What an earlier bake had added and this one replaced.
    pub replaced: StripReport,
    /// Details shown with -v.
    pub notes: Vec<String>,
    /// Things the user should know (shown unless -q).
    pub warnings: Vec<String>,
}

/// One morph target's POSITION deltas per welded vertex, for each kind of hull vertex.
struct TargetDeltas {
    /// Pushed-out vertices: the body's delta plus the change of the offset.
    front: Vec<Vec3>,
    /// Back-hull vertices of cards: the body's delta plus the change of the back offset.
    back: Vec<Vec3>,
    /// Outer rim vertices of cards: the body's delta plus the change of the rim offset.
    rim: Vec<Vec3>,
    /// Inner rim vertices: the body's own delta.
    body: Vec<Vec3>,
}

/// One mesh's hulls, computed in parallel and emitted in order.
struct MeshHulls {
    mesh: usize,
    parts: Vec<HullPrimitive>,
    body_materials: Vec<Option<usize>>,
    notes: Vec<String>,
}

fn check_options(doc: &Document, options: &BakeOptions) -> Result<()> {
    let bad = |what: String| Err(Error::input(&doc.path, what));
    match options.width {
        Width::Absolute(w) if !(w.is_finite() && w > 0.0) => {
            return bad(format!("width {w} must be a positive number"));
        }
        Width::Fraction(f) if !(f.is_finite() && f > 0.0) => {
            return bad(format!("width fraction {f} must be a positive number"));
        }
        _ => {}
    }
    if !(options.weld_epsilon.is_finite() && options.weld_epsilon >= 0.0) {
        return bad(format!(
            "weld epsilon {} must be 0 or more",
            options.weld_epsilon
        ));
    }
    Ok(())
}

/// Add an outline hull to every selected triangle primitive of `doc` (replacing earlier hulls).
pub fn bake(doc: &mut Document, options: &BakeOptions) -> Result<BakeReport> {
    check_options(doc, options)?;
    let replaced = strip::strip(doc)?;
    let typed = doc.typed()?;
    let scene = Scene::build(doc, &typed)?;
    let mut report = BakeReport {
        replaced,
        ..Default::default()
    };

    let mut surfaces = Vec::new();
    for mesh in typed.meshes() {
        if let Some(s) = surface::collect(doc, &mesh, &options.selection, &mut report.notes)? {
            surfaces.push(s);
        }
    }
    let placements: Vec<Placement> = surfaces
        .iter()
        .map(|s| placement(doc, &typed, &scene, s.mesh, &mut report.warnings))
        .collect::<Result<_>>()?;
    report.width = match options.width {
        Width::Absolute(w) => w,
        Width::Fraction(f) => {
            let diagonal = scene_bounds(doc, &typed, &scene, &surfaces, &placements)?.diagonal();
            if !(diagonal > 0.0 && diagonal.is_finite()) {
                return Err(
                    doc.error("the scene has no extent to take a width fraction of; pass --width")
                );
            }
            f * diagonal
        }
    };

    let width = report.width;
    let hulls: Vec<MeshHulls> = surfaces
        .into_par_iter()
        .zip(placements.into_par_iter())
        .map(|(s, p)| build(s, &p, width, options))
        .collect();

    emit_all(doc, &typed, hulls, options, &mut report)?;
    Ok(report)
}

/// How the first node that shows `mesh` places it in the world; warns about other instances
/// whose scale differs (the width is right for the first only).
fn placement(
    doc: &Document,
    typed: &gltf::Document,
    scene: &Scene,
    mesh: usize,
    warnings: &mut Vec<String>,
) -> Result<Placement> {
    let nodes = &scene.instances[mesh];
    let Some(&first) = nodes.first() else {
        return Ok(Placement::Rigid(Mat4::IDENTITY));
    };
    let node_label = |i: usize| match typed
        .nodes()
        .nth(i)
        .and_then(|n| n.name().map(str::to_string))
    {
        Some(name) => format!("nodes[{i}] {name:?}"),
        None => format!("nodes[{i}]"),
    };
    let skin_of = |i: usize| typed.nodes().nth(i).and_then(|n| n.skin());
    let place = |i: usize| -> Result<Placement> {
        match skin_of(i) {
            Some(skin) => {
                let ibm = match skin.inverse_bind_matrices() {
                    Some(acc) => crate::accessor::read_mat4(
                        doc,
                        &acc,
                        &format!("skins[{}] inverseBindMatrices", skin.index()),
                    )?,
                    None => vec![Mat4::IDENTITY; skin.joints().len()],
                };
                if ibm.len() < skin.joints().len() {
                    return Err(doc.error(format!(
                        "skins[{}] has fewer inverse bind matrices than joints",
                        skin.index()
                    )));
                }
                Ok(Placement::Skinned(
                    skin.joints()
                        .zip(ibm)
                        .map(|(j, m)| scene.world[j.index()] * m)
                        .collect(),
                ))
            }
            None => Ok(Placement::Rigid(scene.world[i])),
        }
    };
    let chosen = place(first)?;
    let mesh_label = match typed
        .meshes()
        .nth(mesh)
        .and_then(|m| m.name().map(str::to_string))
    {
        Some(name) => format!("mesh {name:?}"),
        None => format!("mesh {mesh}"),
    };
    let mut others = Vec::new();
    for &other in &nodes[1..] {
        let differs = match (&chosen, place(other)?) {
            (Placement::Rigid(a), Placement::Rigid(b)) => {
                (offset::scale_ratio(a, &b) - 1.0).abs() > 1e-3
            }
            (Placement::Skinned(a), Placement::Skinned(b)) => a != &b,
            _ => true,
        };
        if differs {
            others.push(node_label(other));
        }
    }
    if !others.is_empty() {
        // One line per mesh, however many instances it has.
        let shown = others.len().min(3);
        let more = match others.len() - shown {
            0 => String::new(),
            n => format!(" and {n} more"),
        };
        warnings.push(format!(
            "{mesh_label} is also shown by {}{more} at another scale or pose; its outline width is right for {} only",
            others[..shown].join(", "),
            node_label(first)
        ));
    }
    Ok(chosen)
}

/// World bounds of everything the default scene shows.
fn scene_bounds(
    doc: &Document,
    typed: &gltf::Document,
    scene: &Scene,
    surfaces: &[Surface],
    placements: &[Placement],
) -> Result<Bounds> {
    let mut local: Vec<Option<Bounds>> = vec![None; typed.meshes().len()];
    let mut skinned: BTreeMap<usize, Bounds> = BTreeMap::new();
    for (s, p) in surfaces.iter().zip(placements) {
        if let Placement::Skinned(joints) = p {
            // Bind-pose positions: blend the joint matrices by each vertex's weights.
            let mut b = Bounds::EMPTY;
            for (v, pos) in s.positions.iter().enumerate() {
                let mut m = Mat4::ZERO;
                for (j, w) in s.joints.iter().zip(&s.weights) {
                    for k in 0..4 {
                        if let Some(joint) = joints.get(j[v][k] as usize) {
                            m += *joint * w[v][k];
                        }
                    }
                }
                b.add(m.transform_point3(*pos));
            }
            skinned.insert(s.mesh, b);
        }
    }
    let mut total = Bounds::EMPTY;
    for &node in &scene.shown {
        let Some(mesh) = typed.nodes().nth(node).and_then(|n| n.mesh()) else {
            continue;
        };
        if let Some(b) = skinned.get(&mesh.index()) {
            total = total.union(b);
            continue;
        }
        let slot = &mut local[mesh.index()];
        if slot.is_none() {
            // Decoded positions of the selected primitives are at hand; decode only the rest.
            let selected = surfaces.iter().find(|s| s.mesh == mesh.index());
            let skip: Vec<usize> = selected
                .map(|s| s.parts.iter().map(|p| p.primitive).collect())
                .unwrap_or_default();
            let known = selected.map_or(Bounds::EMPTY, |s| Bounds::of(&s.positions));
            *slot = Some(known.union(&mesh_bounds(doc, &mesh, &skip)?));
        }
        if let Some(b) = slot {
            total = total.union(&b.transformed(&scene.world[node]));
        }
    }
    Ok(total)
}

/// Local bounds of the primitives of a mesh but `skip` (decoded: accessor min/max may be absent
/// or wrong).
fn mesh_bounds(doc: &Document, mesh: &gltf::Mesh, skip: &[usize]) -> Result<Bounds> {
    let mut b = Bounds::EMPTY;
    for prim in mesh.primitives().filter(|p| !skip.contains(&p.index())) {
        let json_prim = &doc.array("meshes")[mesh.index()]["primitives"][prim.index()];
        if mark_of(json_prim).is_some() || surface::is_draco(json_prim) {
            continue;
        }
        if let Some(acc) = prim.get(&gltf::Semantic::Positions) {
            b = b.union(&Bounds::of(&crate::accessor::read_vec3(
                doc, &acc, "POSITION",
            )?));
        }
    }
    Ok(b)
}

/// Weld, direct and offset one mesh's surface, then cut it into hull primitives.
fn build(mut s: Surface, placement: &Placement, width: f32, options: &BakeOptions) -> MeshHulls {
    let mut notes = Vec::new();
    // The epsilon is given in scene units; the weld works in the mesh's own.
    let epsilon = options.weld_epsilon / placement.mean_scale();
    let welded = weld::weld(&mut s.positions, &mut s.triangles, epsilon);
    let n = welded.positions.len();
    let from_first = |data: &[[u16; 4]]| {
        welded
            .first_source
            .iter()
            .map(|&v| data[v as usize])
            .collect::<Vec<_>>()
    };
    let joints: Vec<Vec<[u16; 4]>> = s.joints.iter().map(|j| from_first(j)).collect();
    let weights: Vec<Vec<[f32; 4]>> = s
        .weights
        .iter()
        .map(|w| welded.first_source.iter().map(|&v| w[v as usize]).collect())
        .collect();
    let factors: Option<Vec<f32>> = s
        .width_factor
        .as_ref()
        .map(|f| welded.first_source.iter().map(|&v| f[v as usize]).collect());
    let skin = (!joints.is_empty()).then(|| SkinWeights {
        joints: &joints,
        weights: &weights,
    });
    let skin_for_offsets = match placement {
        Placement::Skinned(_) => skin.as_ref(),
        Placement::Rigid(_) => None,
    };

    if !s.joints.is_empty() {
        let conflicts = (0..s.positions.len())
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
            .count();
        if conflicts > 0 {
            notes.push(format!(
                "mesh {}: {conflicts} welded body vertices disagree with the first one at their position on joints or weights; the hull uses the first",
                s.mesh
            ));
        }
    }

    let settings = offset::Settings {
        placement,
        triangles: &s.triangles,
        skin: skin_for_offsets,
        factors: factors.as_deref(),
        width,
        directions: &options.directions,
    };
    let offsets_of =
        |positions: &[Vec3], back_for: &[bool]| offset::offsets(&settings, positions, back_for);
    let mut base = offsets_of(&welded.positions, &[]);
    // Open surfaces may hold cards, whose hull goes behind them (see `cards`).
    let cards = if !base.directions.open.is_empty() {
        cards::card_vertices(&welded.positions, &s.triangles, &base.directions.open)
    } else {
        Vec::new()
    };
    if cards.iter().any(|&c| c) {
        base = offsets_of(&welded.positions, &cards);
        notes.push(format!(
            "mesh {}: {} vertices belong to cards (open sheets or inward-facing parts): their hull goes behind them, with a rim along their open edges",
            s.mesh,
            cards.iter().filter(|&&c| c).count()
        ));
    }
    if base.directions.zero > 0 {
        notes.push(format!(
            "mesh {}: {} hull vertices have no outline direction (degenerate or cancelling faces) and stay on the surface",
            s.mesh, base.directions.zero
        ));
    }
    if !base.directions.open.is_empty() {
        notes.push(format!(
            "mesh {}: {} vertices on open boundaries",
            s.mesh,
            base.directions.open.len()
        ));
    }
    let lengthened: Vec<f32> = base
        .directions
        .lengths
        .iter()
        .copied()
        .filter(|&l| l > 1.001)
        .collect();
    if !lengthened.is_empty() {
        notes.push(format!(
            "mesh {}: {} vertices in folds get a longer offset (up to {:.2}x) to keep the width from the faces around them",
            s.mesh,
            lengthened.len(),
            lengthened.iter().fold(1.0f32, |a, &b| a.max(b))
        ));
    }

    // Morph targets: the body's delta plus the change of the offset on the morphed surface,
    // for the front (and, on cards, the back) hull layer.
    let hull_deltas: Vec<Option<TargetDeltas>> = s
        .targets
        .iter()
        .map(|deltas| {
            let moved: Vec<Vec3> = welded
                .first_source
                .iter()
                .map(|&v| deltas[v as usize])
                .collect();
            if moved.iter().all(|d| *d == Vec3::ZERO) {
                return None;
            }
            let morphed: Vec<Vec3> = welded
                .positions
                .iter()
                .zip(&moved)
                .map(|(p, d)| *p + *d)
                .collect();
            let o = offsets_of(&morphed, &cards);
            let change = |now: &[Vec3], then: &[Vec3]| -> Vec<Vec3> {
                moved
                    .iter()
                    .zip(now.iter().zip(then))
                    .map(|(d, (a, b))| *d + (*a - *b))
                    .collect()
            };
            let (back, rim) = if cards.is_empty() {
                (Vec::new(), Vec::new())
            } else {
                (change(&o.back, &base.back), change(&o.rim, &base.rim))
            };
            Some(TargetDeltas {
                front: change(&o.offsets, &base.offsets),
                back,
                rim,
                body: moved,
            })
        })
        .collect();
    // A card's rim runs along its boundary edges: those only one card triangle uses.
    let mut card_edges: HashMap<(u32, u32), u32> = HashMap::new();
    if !cards.is_empty() {
        for t in s.triangles.iter().filter(|t| cards[t[0] as usize]) {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *card_edges.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
    }
    // `--stretch-edges 0` turns the lines at open edges off: no tilt on solids, no rim on cards.
    let rims = options.directions.stretch_edges > 0.0;
    let boundary = |a: u32, b: u32| rims && card_edges.get(&(a.min(b), a.max(b))) == Some(&1);

    let mut parts = Vec::with_capacity(s.parts.len());
    let mut body_materials = Vec::with_capacity(s.parts.len());
    for part in &s.parts {
        let tris = &s.triangles[part.triangles.clone()];
        let keep = |t: &[u32; 3]| {
            factors
                .as_ref()
                .is_none_or(|f| t.iter().any(|&w| f[w as usize] > 0.0))
        };
        let layers = |t: &[u32; 3]| -> emit::Layers {
            match cards.get(t[0] as usize) {
                Some(true) => emit::Layers::Card {
                    two_sided: part.double_sided,
                },
                _ => emit::Layers::Front,
            }
        };
        let (used, indices) = emit::compact(
            tris,
            n,
            s.parts.len() == 1 && cards.is_empty(),
            keep,
            layers,
            boundary,
        );
        if indices.is_empty() {
            notes.push(format!(
                "mesh {} primitive {}: nothing left to outline",
                s.mesh, part.primitive
            ));
            continue;
        }
        let skin_sets = part
            .skin_types
            .iter()
            .enumerate()
            .map(
                |(set, &(joints_type, weights_type, normalized))| emit::SkinSet {
                    joints: used
                        .iter()
                        .map(|u| joints[set][u.vertex as usize].map(f32::from))
                        .collect(),
                    weights: used
                        .iter()
                        .map(|u| weights[set][u.vertex as usize])
                        .collect(),
                    joints_type,
                    weights_type,
                    normalized,
                },
            )
            .collect();
        let targets = hull_deltas
            .iter()
            .map(|d| {
                d.as_ref().map(|d| {
                    used.iter()
                        .map(|u| {
                            let w = u.vertex as usize;
                            match u.kind {
                                emit::Kind::Front => d.front[w],
                                emit::Kind::Back => d.back[w],
                                emit::Kind::Inner => d.body[w],
                                emit::Kind::Outer => d.rim[w],
                            }
                            .to_array()
                        })
                        .collect::<Vec<_>>()
                })
            })
            .map(|d| d.filter(|d: &Vec<[f32; 3]>| d.iter().any(|x| *x != [0.0; 3])))
            .collect();
        parts.push(HullPrimitive {
            body_primitive: part.primitive,
            positions: emit::displaced(
                &used,
                &welded.positions,
                &base.offsets,
                &base.back,
                &base.rim,
            ),
            indices,
            skin: skin_sets,
            targets,
            material: 0,
            width,
        });
        body_materials.push(part.material);
    }
    MeshHulls {
        mesh: s.mesh,
        parts,
        body_materials,
        notes,
    }
}

fn outline_color(typed: &gltf::Document, body: Option<usize>, color: OutlineColor) -> Color {
    match color {
        OutlineColor::Fixed(c) => c,
        OutlineColor::Auto => {
            let base = body
                .and_then(|m| typed.materials().nth(m))
                .map(|m| m.pbr_metallic_roughness().base_color_factor())
                .unwrap_or([1.0; 4]);
            [
                base[0] * AUTO_DARKEN,
                base[1] * AUTO_DARKEN,
                base[2] * AUTO_DARKEN,
            ]
        }
    }
}

fn emit_all(
    doc: &mut Document,
    typed: &gltf::Document,
    hulls: Vec<MeshHulls>,
    options: &BakeOptions,
    report: &mut BakeReport,
) -> Result<()> {
    let buffers_before = doc.buffers.len();
    let lengths: BTreeMap<usize, u64> = doc
        .buffers
        .iter()
        .enumerate()
        .map(|(i, b)| (i, b.data.len() as u64))
        .collect();
    let created_extras = !doc.json.contains_key("extras");
    let keys_before: Vec<String> = doc.json.keys().cloned().collect();
    let mut materials: BTreeMap<[u32; 3], usize> = BTreeMap::new();
    for mut mesh_hulls in hulls {
        report.notes.append(&mut mesh_hulls.notes);
        if mesh_hulls.parts.is_empty() {
            continue;
        }
        report.meshes += 1;
        let mut prims = Vec::with_capacity(mesh_hulls.parts.len());
        for (part, body_material) in mesh_hulls.parts.iter_mut().zip(&mesh_hulls.body_materials) {
            let color = outline_color(typed, *body_material, options.color);
            let key = color.map(f32::to_bits);
            part.material = match materials.get(&key) {
                Some(&m) => m,
                None => {
                    let m = emit::outline_material(doc, color);
                    materials.insert(key, m);
                    m
                }
            };
            report.hulls += 1;
            report.hull_triangles += part.indices.len() / 3;
            report.hull_vertices += part.positions.len();
            prims.push(emit::primitive(doc, part));
        }
        match options.hull_as {
            HullAs::Primitive => {
                if let Some(Value::Array(list)) =
                    doc.array_mut("meshes")[mesh_hulls.mesh].get_mut("primitives")
                {
                    list.extend(prims);
                }
            }
            HullAs::Mesh => {
                add_hull_mesh(doc, mesh_hulls.mesh, prims);
            }
        }
    }
    report.materials = materials.len();
    if report.hulls == 0 {
        report
            .warnings
            .push("no triangle primitive to outline: output has no hull".into());
        return Ok(());
    }
    let mut record = BakeRecord {
        version: env!("CARGO_PKG_VERSION").into(),
        width: f64::from(report.width),
        buffer_byte_lengths: lengths,
        created_buffers: (buffers_before..doc.buffers.len()).collect(),
        created_extras,
        ..Default::default()
    };
    if doc.use_extension("KHR_materials_unlit", false) {
        record
            .added_extensions_used
            .push("KHR_materials_unlit".into());
    }
    record.created_properties = doc
        .json
        .keys()
        .filter(|k| !keys_before.contains(k) && *k != "extras")
        .cloned()
        .collect();
    let marker = record.to_mark();
    match doc.json.entry("extras").or_insert_with(|| json!({})) {
        Value::Object(extras) => {
            if let Some(m) = marker.get(MARK) {
                extras.insert(MARK.into(), m.clone());
            }
        }
        _ => report
            .warnings
            .push("the root `extras` is not an object; `strip` will not know which extensions celhull listed".into()),
    }
    Ok(())
}

/// `--hull-as mesh`: a hull mesh, and a child node showing it under every node that shows the
/// body (same skin and morph weights; weight animations copied).
fn add_hull_mesh(doc: &mut Document, body: usize, prims: Vec<Value>) {
    let body_mesh = doc.array("meshes")[body].clone();
    let name = body_mesh
        .get("name")
        .and_then(Value::as_str)
        .unwrap_or("mesh");
    let mut mesh = Map::new();
    mesh.insert("name".into(), json!(format!("{name} outline")));
    mesh.insert("primitives".into(), Value::Array(prims));
    if let Some(w) = body_mesh.get("weights") {
        mesh.insert("weights".into(), w.clone());
    }
    mesh.insert("extras".into(), mark(Role::Hull, Map::new()));
    let hull_mesh = doc.push("meshes", Value::Object(mesh));
    let users: Vec<usize> = doc
        .array("nodes")
        .iter()
        .enumerate()
        .filter(|(_, n)| {
            n.get("mesh").and_then(Value::as_u64) == Some(body as u64) && mark_of(n).is_none()
        })
        .map(|(i, _)| i)
        .collect();
    for parent in users {
        let parent_node = doc.array("nodes")[parent].clone();
        let mut node = Map::new();
        let node_name = parent_node
            .get("name")
            .and_then(Value::as_str)
            .unwrap_or(name);
        node.insert("name".into(), json!(format!("{node_name} outline")));
        node.insert("mesh".into(), json!(hull_mesh));
        for key in ["skin", "weights"] {
            if let Some(v) = parent_node.get(key) {
                node.insert(key.into(), v.clone());
            }
        }
        node.insert("extras".into(), mark(Role::HullNode, Map::new()));
        let child = doc.push("nodes", Value::Object(node));
        if let Value::Object(p) = &mut doc.array_mut("nodes")[parent] {
            match p.entry("children").or_insert_with(|| json!([])) {
                Value::Array(c) => c.push(json!(child)),
                other => *other = json!([child]),
            }
        }
        // The hull must morph like the body: copy the animation channels of its weights.
        // (Without creating an `animations` array where there is none: an empty one is invalid.)
        let animations = doc.json.get_mut("animations").and_then(Value::as_array_mut);
        for animation in animations
            .into_iter()
            .flatten()
            .filter_map(Value::as_object_mut)
        {
            let Some(Value::Array(channels)) = animation.get_mut("channels") else {
                continue;
            };
            let copies: Vec<Value> = channels
                .iter()
                .filter(|c| {
                    c.pointer("/target/node").and_then(Value::as_u64) == Some(parent as u64)
                        && c.pointer("/target/path").and_then(Value::as_str) == Some("weights")
                })
                .map(|c| {
                    let mut copy = c.clone();
                    if let Some(t) = copy.pointer_mut("/target/node") {
                        *t = json!(child);
                    }
                    if let Value::Object(o) = &mut copy {
                        o.insert("extras".into(), mark(Role::HullChannel, Map::new()));
                    }
                    copy
                })
                .collect();
            channels.extend(copies);
        }
    }
}
