//! Procedural scenes for tests and the bench presets, built as `celhull` documents and baked by
//! the real bake (`celhull::bake`), so they take the same path as a user's baked file.

use celhull::asset::document::component;
use celhull::{BakeOptions, Document, Width};
use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};
use std::f32::consts::{PI, TAU};
use std::path::Path;

use crate::error::Result;

/// An indexed triangle mesh with optional normals and UVs.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit normals (one per position) or empty.
    pub normals: Vec<[f32; 3]>,
    /// UVs (one per position) or empty.
    pub uvs: Vec<[f32; 2]>,
    /// Triangle list, counter-clockwise front faces.
    pub indices: Vec<u32>,
}

impl Mesh {
    /// Reverses every triangle's winding.
    pub fn flip(&mut self) {
        for t in self.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }
}

/// UV sphere: `segs` around, `rings` from pole to pole, with a UV seam.
pub fn uv_sphere(radius: f32, segs: u32, rings: u32) -> Mesh {
    let mut m = Mesh::default();
    for r in 0..=rings {
        let v = r as f32 / rings as f32;
        let theta = v * PI;
        for s in 0..=segs {
            let u = s as f32 / segs as f32;
            let phi = u * TAU;
            let n = Vec3::new(
                theta.sin() * phi.sin(),
                theta.cos(),
                theta.sin() * phi.cos(),
            );
            m.positions.push((n * radius).to_array());
            m.normals.push(n.to_array());
            m.uvs.push([u, v]);
        }
    }
    let w = segs + 1;
    for r in 0..rings {
        for s in 0..segs {
            let (a, b, c, d) = (
                r * w + s,
                r * w + s + 1,
                (r + 1) * w + s,
                (r + 1) * w + s + 1,
            );
            if r != 0 {
                m.indices.extend([a, c, b]);
            }
            if r != rings - 1 {
                m.indices.extend([b, c, d]);
            }
        }
    }
    orient_outward(&mut m);
    m
}

/// Torus with `u` segments around the ring and `v` around the tube: `2 * u * v` triangles,
/// `u * v` welded vertices.
pub fn torus(u: u32, v: u32) -> Mesh {
    let mut m = Mesh::default();
    for i in 0..u {
        for j in 0..v {
            let (s, t) = (i as f32 / u as f32, j as f32 / v as f32);
            let (a, b) = (s * TAU, t * TAU);
            let r = 1.0 + 0.4 * b.cos();
            m.positions.push([r * a.cos(), 0.4 * b.sin(), r * a.sin()]);
            m.uvs.push([s, t]);
        }
    }
    for i in 0..u {
        for j in 0..v {
            let a = i * v + j;
            let b = ((i + 1) % u) * v + j;
            let c = i * v + (j + 1) % v;
            let d = ((i + 1) % u) * v + (j + 1) % v;
            m.indices.extend([a, b, d, a, d, c]);
        }
    }
    orient_outward(&mut m);
    m.normals = smooth_normals(&m.positions, &m.indices);
    m
}

/// celhull's (2,3) torus knot tube (`celhull::frontend::samples::torus_knot`): `2 * segments * sides`
/// triangles.
pub fn torus_knot(segments: usize, sides: usize) -> Mesh {
    let k = celhull::frontend::samples::torus_knot(segments, sides);
    Mesh {
        positions: k.positions,
        normals: k.normals,
        uvs: k.uvs.as_chunks::<2>().0.to_vec(),
        indices: k.indices,
    }
}

/// Makes a closed mesh's faces point outward (positive signed volume).
fn orient_outward(m: &mut Mesh) {
    let vol: f32 = m
        .indices
        .chunks_exact(3)
        .map(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(m.positions[i as usize]));
            a.dot(b.cross(c))
        })
        .sum();
    if vol < 0.0 {
        m.flip();
    }
}

/// Area-weighted vertex normals over the given indices.
pub fn smooth_normals(pos: &[[f32; 3]], idx: &[u32]) -> Vec<[f32; 3]> {
    let mut acc = vec![Vec3::ZERO; pos.len()];
    for t in idx.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(pos[i as usize]));
        let n = (b - a).cross(c - a);
        for &i in t {
            acc[i as usize] += n;
        }
    }
    acc.iter()
        .map(|n| n.normalize_or(Vec3::Y).to_array())
        .collect()
}

/// A lit, non-metallic material of linear colour `rgba`.
pub fn lit_material(rgba: [f32; 4]) -> Value {
    json!({"pbrMetallicRoughness": {"baseColorFactor": rgba, "metallicFactor": 0.0, "roughnessFactor": 1.0}})
}

/// An empty document named `name` (which also names it in errors).
pub fn document(name: &str) -> Document {
    Document::new(
        Path::new(name),
        concat!("celhull-player synth ", env!("CARGO_PKG_VERSION")),
    )
}

/// Appends `m`'s accessors to `doc`; returns the primitive's JSON (with `material`).
pub fn primitive(doc: &mut Document, m: &Mesh, material: usize) -> Value {
    let mut attributes = serde_json::Map::new();
    attributes.insert("POSITION".into(), json!(doc.push_vec3(&m.positions, None)));
    if !m.normals.is_empty() {
        attributes.insert("NORMAL".into(), json!(doc.push_vec3(&m.normals, None)));
    }
    if !m.uvs.is_empty() {
        attributes.insert("TEXCOORD_0".into(), json!(doc.push_floats(&m.uvs, None)));
    }
    let indices = doc.push_indices(&m.indices, m.positions.len(), None);
    json!({"attributes": attributes, "indices": indices, "material": material})
}

/// Makes `roots` the nodes of the document's one (default) scene.
pub fn scene(doc: &mut Document, roots: &[usize]) {
    doc.push("scenes", json!({ "nodes": roots }));
    doc.json.insert("scene".into(), json!(0));
}

/// A document of `body` with a lit material of colour `rgba` on one node, not baked.
pub fn body(body: &Mesh, rgba: [f32; 4], name: &str) -> Document {
    let mut doc = document(name);
    let material = doc.push("materials", lit_material(rgba));
    let prim = primitive(&mut doc, body, material);
    let mesh = doc.push("meshes", json!({ "primitives": [prim] }));
    let node = doc.push("nodes", json!({ "mesh": mesh }));
    scene(&mut doc, &[node]);
    doc
}

/// Bakes `doc` with celhull at an outline `width` in scene units.
pub fn bake(doc: &mut Document, width: f32) -> Result<()> {
    celhull::bake(
        doc,
        &BakeOptions {
            width: Width::Absolute(width),
            ..Default::default()
        },
    )?;
    Ok(())
}

/// The bones of [`walker`]: name, parent, bind position (world).
const BONES: &[(&str, Option<usize>, [f32; 3])] = &[
    ("hips", None, [0.0, 1.0, 0.0]),
    ("spine", Some(0), [0.0, 1.15, 0.0]),
    ("chest", Some(1), [0.0, 1.35, 0.0]),
    ("head", Some(2), [0.0, 1.6, 0.0]),
    ("upper_arm.L", Some(2), [0.24, 1.5, 0.0]),
    ("lower_arm.L", Some(4), [0.24, 1.2, 0.0]),
    ("upper_arm.R", Some(2), [-0.24, 1.5, 0.0]),
    ("lower_arm.R", Some(6), [-0.24, 1.2, 0.0]),
    ("upper_leg.L", Some(0), [0.1, 0.95, 0.0]),
    ("lower_leg.L", Some(8), [0.1, 0.5, 0.0]),
    ("upper_leg.R", Some(0), [-0.1, 0.95, 0.0]),
    ("lower_leg.R", Some(10), [-0.1, 0.5, 0.0]),
];

/// A closed vertical tube from `top` down to `bottom` (y), radius `r(s)` at `s` in 0..1 from the
/// top, elliptic by `squash` in z, with a pole at each end; `weights(y)` gives each vertex's
/// two joints and the weight of the first. Appends to the skinned mesh `m`.
#[allow(clippy::too_many_arguments)]
fn tube(
    m: &mut SkinnedMesh,
    center: [f32; 2],
    top: f32,
    bottom: f32,
    r: impl Fn(f32) -> f32,
    squash: f32,
    (rings, sides): (u32, u32),
    weights: impl Fn(f32) -> ([u8; 2], f32),
) {
    let base = m.positions.len() as u32;
    let add = |p: Vec3, m: &mut SkinnedMesh| {
        let ([a, b], w) = weights(p.y);
        m.positions.push(p.to_array());
        m.joints.push([a as f32, b as f32, 0.0, 0.0]);
        m.weights.push([w, 1.0 - w, 0.0, 0.0]);
    };
    add(Vec3::new(center[0], top, center[1]), m);
    for i in 1..rings {
        let s = i as f32 / rings as f32;
        let y = top + (bottom - top) * s;
        let radius = r(s);
        for j in 0..sides {
            let a = TAU * j as f32 / sides as f32;
            let p = Vec3::new(
                center[0] + radius * a.cos(),
                y,
                center[1] + radius * squash * a.sin(),
            );
            add(p, m);
        }
    }
    add(Vec3::new(center[0], bottom, center[1]), m);
    let last = m.positions.len() as u32 - 1;
    let ring = |i: u32, j: u32| base + 1 + (i - 1) * sides + j % sides;
    for j in 0..sides {
        m.indices.extend([base, ring(1, j + 1), ring(1, j)]);
        m.indices
            .extend([last, ring(rings - 1, j), ring(rings - 1, j + 1)]);
    }
    for i in 1..rings - 1 {
        for j in 0..sides {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j),
                ring(i + 1, j + 1),
            );
            m.indices.extend([a, b, c, b, d, c]);
        }
    }
}

#[derive(Default)]
struct SkinnedMesh {
    positions: Vec<[f32; 3]>,
    joints: Vec<[f32; 4]>,
    weights: Vec<[f32; 4]>,
    indices: Vec<u32>,
}

/// A rounded profile: 0 at both ends, `r` in the middle.
fn capsule(r: f32) -> impl Fn(f32) -> f32 {
    move |s: f32| r * (1.0 - (2.0 * s - 1.0).powi(6)).max(0.0).sqrt()
}

/// Blends joint `a` (above `y0`) into joint `b` (below `y1`), smoothly in between.
fn blend(a: u8, b: u8, y0: f32, y1: f32) -> impl Fn(f32) -> ([u8; 2], f32) {
    move |y: f32| {
        let s = ((y0 - y) / (y0 - y1)).clamp(0.0, 1.0);
        ([a, b], 1.0 - s * s * (3.0 - 2.0 * s))
    }
}

/// A skinned character of about `triangles` triangles (a torso, a head, two arms and two legs
/// on a 12-joint skeleton, weights blended across every joint) with a one-second walk cycle
/// (animation 0, "walk": legs, knees, arms and elbows swing, the hips bob and turn), not baked.
pub fn walker(triangles: usize, name: &str) -> Document {
    let m = walker_mesh(triangles);
    let normals = smooth_normals(&m.positions, &m.indices);

    let mut doc = document(name);
    let material = doc.push("materials", lit_material([0.75, 0.55, 0.4, 1.0]));
    let position = doc.push_vec3(&m.positions, None);
    let normal = doc.push_vec3(&normals, None);
    let joints = doc.push_vec4(&m.joints, component::U8, false, None);
    let weights = doc.push_vec4(&m.weights, component::F32, false, None);
    let indices = doc.push_indices(&m.indices, m.positions.len(), None);
    doc.push(
        "meshes",
        json!({"name": "walker", "primitives": [{
            "attributes": {"POSITION": position, "NORMAL": normal, "JOINTS_0": joints, "WEIGHTS_0": weights},
            "indices": indices, "material": material}]}),
    );
    // Joints: nodes 0..12 (bind pose: translations only), then the mesh node.
    walker_skeleton(&mut doc);
    let mesh_node = doc.push("nodes", json!({"name": "walker", "mesh": 0, "skin": 0}));
    scene(&mut doc, &[0, mesh_node]);
    walk_cycle(&mut doc);
    doc
}

/// The walker's body (torso, head, arms and legs as skinned tubes) in about `triangles`
/// triangles.
fn walker_mesh(triangles: usize) -> SkinnedMesh {
    // Long because it is a table: one tube per body part, with its profile and joint blend.
    // Share the triangles by each part's surface: sides and rings with rings ~ 2 x sides.
    let scale = (triangles as f32 / 120_000.0).sqrt();
    let res = |sides: f32, rings: f32| {
        (
            ((rings * scale).round() as u32).max(4),
            ((sides * scale).round() as u32).max(6),
        )
    };
    let mut m = SkinnedMesh::default();
    // Torso: hips, spine and chest, from the crotch to the neck.
    tube(
        &mut m,
        [0.0, 0.0],
        1.62,
        0.86,
        capsule(0.19),
        0.62,
        res(120.0, 150.0),
        |y| {
            if y > 1.3 {
                blend(2, 1, 1.4, 1.3)(y)
            } else if y > 1.1 {
                blend(1, 0, 1.2, 1.1)(y)
            } else {
                ([0, 0], 1.0)
            }
        },
    );
    // Head, on a short neck into the chest.
    tube(
        &mut m,
        [0.0, 0.02],
        1.95,
        1.55,
        capsule(0.12),
        1.0,
        res(90.0, 80.0),
        blend(3, 2, 1.64, 1.58),
    );
    for (side, x) in [(0u8, 0.26f32), (2, -0.26)] {
        // Arms: upper into lower at the elbow; the shoulder into the chest.
        let (upper, lower) = (4 + side, 5 + side);
        tube(
            &mut m,
            [x, 0.0],
            1.56,
            0.86,
            capsule(0.055),
            1.0,
            res(60.0, 120.0),
            move |y| {
                if y > 1.35 {
                    blend(2, upper, 1.55, 1.45)(y)
                } else {
                    blend(upper, lower, 1.25, 1.15)(y)
                }
            },
        );
    }
    for (side, x) in [(0u8, 0.1f32), (2, -0.1)] {
        // Legs: upper into lower at the knee; the top into the hips.
        let (upper, lower) = (8 + side, 9 + side);
        tube(
            &mut m,
            [x, 0.01],
            1.0,
            0.02,
            capsule(0.075),
            1.0,
            res(70.0, 150.0),
            move |y| {
                if y > 0.75 {
                    blend(0, upper, 1.0, 0.88)(y)
                } else {
                    blend(upper, lower, 0.55, 0.45)(y)
                }
            },
        );
    }
    m
}

/// The walker's joints, nodes 0..12 (bind pose: translations only), and its skin.
fn walker_skeleton(doc: &mut Document) {
    for (i, (bone, parent, at)) in BONES.iter().enumerate() {
        let local = match parent {
            Some(p) => Vec3::from(*at) - Vec3::from(BONES[*p].2),
            None => Vec3::from(*at),
        };
        let children: Vec<usize> = (0..BONES.len())
            .filter(|&c| BONES[c].1 == Some(i))
            .collect();
        let mut node = json!({"name": bone, "translation": local.to_array()});
        if !children.is_empty() {
            node["children"] = json!(children);
        }
        doc.push("nodes", node);
    }
    let inverse_bind: Vec<[f32; 16]> = BONES
        .iter()
        .map(|(_, _, at)| {
            Mat4::from_translation(Vec3::from(*at))
                .inverse()
                .to_cols_array()
        })
        .collect();
    let ibm = doc.push_mat4(&inverse_bind, None);
    doc.push(
        "skins",
        json!({"name": "walker", "joints": (0..BONES.len()).collect::<Vec<_>>(), "inverseBindMatrices": ibm, "skeleton": 0}),
    );
}

/// The walk: 17 keyframes over one second, LINEAR (rotations slerped).
fn walk_cycle(doc: &mut Document) {
    let keys = 17;
    let times: Vec<f32> = (0..keys).map(|k| k as f32 / (keys - 1) as f32).collect();
    let input = doc.push_keyframe_times(&times);
    let deg = |d: f32| d.to_radians();
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let mut rotate = |doc: &mut Document, node: usize, f: &dyn Fn(f32) -> Quat| {
        let values: Vec<[f32; 4]> = times.iter().map(|&t| f(TAU * t).to_array()).collect();
        let output = doc.push_keyframe_values(&values);
        samplers.push(json!({"input": input, "output": output}));
        channels.push(
            json!({"sampler": samplers.len() - 1, "target": {"node": node, "path": "rotation"}}),
        );
    };
    // Thighs swing forward (negative x rotation) and back; knees bend back on the way forward.
    rotate(doc, 8, &|p| Quat::from_rotation_x(deg(-28.0) * p.sin()));
    rotate(doc, 10, &|p| Quat::from_rotation_x(deg(28.0) * p.sin()));
    rotate(doc, 9, &|p| {
        Quat::from_rotation_x(deg(45.0) * (0.5 + 0.5 * (p + 0.6).sin()).powi(2))
    });
    rotate(doc, 11, &|p| {
        Quat::from_rotation_x(deg(45.0) * (0.5 - 0.5 * (p + 0.6).sin()).powi(2))
    });
    // Arms swing against the legs, elbows bent a little more on the forward swing.
    rotate(doc, 4, &|p| Quat::from_rotation_x(deg(24.0) * p.sin()));
    rotate(doc, 6, &|p| Quat::from_rotation_x(deg(-24.0) * p.sin()));
    rotate(doc, 5, &|p| {
        Quat::from_rotation_x(deg(-15.0 - 12.0 * p.sin()))
    });
    rotate(doc, 7, &|p| {
        Quat::from_rotation_x(deg(-15.0 + 12.0 * p.sin()))
    });
    // Hips turn with the legs, the chest against them.
    rotate(doc, 0, &|p| Quat::from_rotation_y(deg(6.0) * p.sin()));
    rotate(doc, 2, &|p| Quat::from_rotation_y(deg(-9.0) * p.sin()));
    // The hips bob twice per cycle.
    let bob: Vec<[f32; 3]> = times
        .iter()
        .map(|&t| [0.0, 1.0 + 0.025 * (2.0 * TAU * t).cos(), 0.0])
        .collect();
    let output = doc.push_vec3(&bob, None);
    samplers.push(json!({"input": input, "output": output}));
    channels
        .push(json!({"sampler": samplers.len() - 1, "target": {"node": 0, "path": "translation"}}));
    doc.push(
        "animations",
        json!({"name": "walk", "samplers": samplers, "channels": channels}),
    );
}

/// A bench preset: its baked model and its render size.
pub struct Preset {
    /// Preset name.
    pub name: &'static str,
    /// Short description.
    pub about: &'static str,
    /// The document, baked by celhull.
    pub doc: Document,
    /// Render width and height.
    pub size: (u32, u32),
    /// The animation it plays while measured, if any.
    pub animation: Option<usize>,
}

/// The bench presets: the method's own setting, a 1M-triangle one and a skinned walker.
pub fn preset(name: &str) -> Option<Result<Preset>> {
    let grey = [0.8, 0.8, 0.8, 1.0];
    let make = |name, about, mut doc: Document, width, size, animation| -> Result<Preset> {
        bake(&mut doc, width)?;
        Ok(Preset {
            name,
            about,
            doc,
            size,
            animation,
        })
    };
    Some(match name {
        "method" => make(
            "method",
            "the method's setting: 1,024-triangle torus at 300x300",
            body(&torus(32, 16), grey, "method.glb"),
            0.03,
            (300, 300),
            None,
        ),
        "1m" => make(
            "1m",
            "1,000,000-triangle torus knot at 1920x1080",
            body(&torus_knot(1000, 500), grey, "1m.glb"),
            0.01,
            (1920, 1080),
            None,
        ),
        "skinned" => make(
            "skinned",
            "skinned walker, about 100,000 triangles, walking, at 1280x720",
            walker(100_000, "skinned.glb"),
            0.01,
            (1280, 720),
            Some(0),
        ),
        _ => return None,
    })
}

/// Names of all bench presets.
pub const PRESETS: &[&str] = &["method", "1m", "skinned"];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preset_counts() {
        assert_eq!(torus(32, 16).indices.len() / 3, 1024);
        assert_eq!(torus_knot(10, 5).indices.len() / 3, 100);
        assert!(!uv_sphere(1.0, 8, 4).indices.is_empty());
        // The walker lands near its triangle budget.
        let doc = walker(100_000, "w.glb");
        let typed = doc.typed().unwrap();
        let prim = typed.meshes().next().unwrap().primitives().next().unwrap();
        let tris = prim.indices().unwrap().count() / 3;
        assert!((90_000..110_000).contains(&tris), "{tris} triangles");
    }
}
