//! Sample models celhull makes itself: the bundled assets (a smooth torus knot, a hard-edged
//! low-poly robot of several materials, a quad-based OBJ) and the benchmark's big meshes.

pub mod art;
mod avatar;
mod legacy;

pub use avatar::{avatar_document, avatar_vrm0_document};
pub use legacy::legacy_obj;

use crate::asset::document::Document;
use glam::{DVec3, Vec3};
use serde_json::{Value, json};
use std::f64::consts::TAU;
use std::path::Path;

/// A (p, q) torus knot tube: `segments` around the knot, `sides` around the tube, with smooth
/// normals and UVs (so its seams split vertices, which the weld must join).
pub fn torus_knot(segments: usize, sides: usize) -> MeshData {
    let (p, q) = (2.0, 3.0);
    let (radius, tube) = (1.0, 0.28);
    let curve = |t: f64| {
        let r = radius * (2.0 + (q * t).cos()) / 3.0;
        DVec3::new(
            r * (p * t).cos(),
            r * (p * t).sin(),
            radius * (q * t).sin() / 3.0,
        )
    };
    let mut positions = Vec::with_capacity((segments + 1) * (sides + 1));
    let mut normals = Vec::with_capacity(positions.capacity());
    let mut uvs = Vec::with_capacity(positions.capacity() * 2);
    for i in 0..=segments {
        let t = TAU * i as f64 / segments as f64;
        let c = curve(t);
        let tangent = (curve(t + 1e-4) - curve(t - 1e-4)).normalize();
        let side = tangent.cross(c + curve(t + 1e-4)).normalize();
        let up = side.cross(tangent);
        for j in 0..=sides {
            let a = TAU * j as f64 / sides as f64;
            let n = side * a.cos() + up * a.sin();
            positions.push(round(c + n * tube));
            normals.push(n.as_vec3().to_array());
            uvs.extend([i as f32 / segments as f32, j as f32 / sides as f32]);
        }
    }
    let mut indices = Vec::with_capacity(segments * sides * 6);
    let row = sides as u32 + 1;
    for i in 0..segments as u32 {
        for j in 0..sides as u32 {
            let a = i * row + j;
            let b = (i + 1) * row + j;
            indices.extend([a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    MeshData {
        positions,
        normals,
        uvs,
        indices,
    }
}

/// Vertex data of a generated mesh.
pub struct MeshData {
    /// Positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit normals.
    pub normals: Vec<[f32; 3]>,
    /// Texture coordinates, two per vertex.
    pub uvs: Vec<f32>,
    /// Triangle list.
    pub indices: Vec<u32>,
}

/// Positions on a 1e-6 grid: keeps the generated files identical across libm versions.
fn round(p: DVec3) -> [f32; 3] {
    (p * 1e6).round().as_vec3().to_array().map(|c| c / 1e6)
}

/// A GLB document of a torus knot with about `triangles` triangles.
pub fn torus_knot_document(triangles: usize, name: &str) -> Document {
    let sides = ((triangles as f64 / 4.0).sqrt().round() as usize).clamp(3, 4096);
    let segments = (triangles / (2 * sides)).max(3);
    let MeshData {
        positions,
        normals,
        uvs,
        indices,
    } = torus_knot(segments, sides);
    let mut doc = Document::new(
        Path::new(&format!("{name}.glb")),
        concat!("celhull samples ", env!("CARGO_PKG_VERSION")),
    );
    let material = doc.push(
        "materials",
        json!({"name": "knot", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.35, 0.12, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.6}}),
    );
    let prim = primitive(
        &mut doc,
        &positions,
        Some(&normals),
        Some(&uvs),
        &indices,
        material,
    );
    doc.push("meshes", json!({"name": name, "primitives": [prim]}));
    doc.push("nodes", json!({"name": name, "mesh": 0}));
    doc.push("scenes", json!({"nodes": [0]}));
    doc.json.insert("scene".into(), json!(0));
    doc
}

pub(crate) fn primitive(
    doc: &mut Document,
    positions: &[[f32; 3]],
    normals: Option<&[[f32; 3]]>,
    uvs: Option<&[f32]>,
    indices: &[u32],
    material: usize,
) -> Value {
    let mut attributes = serde_json::Map::new();
    attributes.insert("POSITION".into(), json!(doc.push_vec3(positions, None)));
    if let Some(n) = normals {
        attributes.insert("NORMAL".into(), json!(doc.push_vec3(n, None)));
    }
    if let Some(uv) = uvs {
        attributes.insert(
            "TEXCOORD_0".into(),
            json!(doc.push_floats(uv.as_chunks::<2>().0, None)),
        );
    }
    let idx = doc.push_indices(indices, positions.len(), None);
    json!({"attributes": attributes, "indices": idx, "material": material})
}

/// A flat-shaded box (24 vertices: every corner split three ways) centred at `c`, half size `h`.
fn flat_box(c: Vec3, h: Vec3) -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>) {
    let mut p = Vec::new();
    let mut n = Vec::new();
    let mut idx = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut normal = Vec3::ZERO;
            normal[axis] = sign;
            let (u_axis, v_axis) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = p.len() as u32;
            for (du, dv) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut corner = normal;
                corner[u_axis] = du;
                corner[v_axis] = dv;
                p.push((c + corner * h).to_array());
                n.push(normal.to_array());
            }
            // Counter-clockwise seen from outside.
            if sign > 0.0 {
                idx.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
            } else {
                idx.extend([base, base + 2, base + 1, base, base + 3, base + 2]);
            }
        }
    }
    (p, n, idx)
}

pub(crate) fn boxes(parts: &[(Vec3, Vec3)]) -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>) {
    let (mut p, mut n, mut i) = (Vec::new(), Vec::new(), Vec::new());
    for &(c, h) in parts {
        let (bp, bn, bi) = flat_box(c, h);
        let base = p.len() as u32;
        p.extend(bp);
        n.extend(bn);
        i.extend(bi.into_iter().map(|x| x + base));
    }
    (p, n, i)
}

/// A hard-edged low-poly robot: a body mesh of three materials whose parts touch (the weld
/// must close their seams), and one arm mesh shown twice, once mirrored (negative scale).
pub fn robot_document() -> Document {
    let mut doc = Document::new(
        Path::new("robot.glb"),
        concat!("celhull samples ", env!("CARGO_PKG_VERSION")),
    );
    let mat = |doc: &mut Document, name: &str, c: [f32; 3]| {
        doc.push(
            "materials",
            json!({"name": name, "pbrMetallicRoughness": {"baseColorFactor": [c[0], c[1], c[2], 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.7}}),
        )
    };
    let steel = mat(&mut doc, "steel", [0.55, 0.6, 0.68]);
    let paint = mat(&mut doc, "paint", [0.85, 0.2, 0.15]);
    let eyes = mat(&mut doc, "eyes", [0.1, 0.9, 1.0]);
    let v = Vec3::new;
    // Torso and legs in steel; collar and head in paint. The collar's bottom corners are the
    // torso's top corners, in another primitive: only a weld across primitives closes that seam.
    let (p, n, i) = boxes(&[
        (v(0.0, 1.0, 0.0), v(0.5, 0.5, 0.3)),
        (v(-0.25, 0.25, 0.0), v(0.18, 0.25, 0.2)),
        (v(0.25, 0.25, 0.0), v(0.18, 0.25, 0.2)),
    ]);
    let torso = primitive(&mut doc, &p, Some(&n), None, &i, steel);
    let (p, n, i) = boxes(&[
        (v(0.0, 1.6, 0.0), v(0.5, 0.1, 0.3)),
        (v(0.0, 1.95, 0.0), v(0.35, 0.25, 0.3)),
    ]);
    let head = primitive(&mut doc, &p, Some(&n), None, &i, paint);
    let (p, n, i) = boxes(&[
        (v(-0.15, 2.0, 0.32), v(0.08, 0.05, 0.02)),
        (v(0.15, 2.0, 0.32), v(0.08, 0.05, 0.02)),
    ]);
    let eye = primitive(&mut doc, &p, Some(&n), None, &i, eyes);
    doc.push(
        "meshes",
        json!({"name": "robot body", "primitives": [torso, head, eye]}),
    );
    let (p, n, i) = boxes(&[
        (v(0.2, -0.35, 0.0), v(0.12, 0.35, 0.12)),
        (v(0.2, -0.8, 0.0), v(0.15, 0.1, 0.15)),
    ]);
    let arm = primitive(&mut doc, &p, Some(&n), None, &i, paint);
    doc.push("meshes", json!({"name": "robot arm", "primitives": [arm]}));
    doc.push(
        "nodes",
        json!({"name": "robot", "mesh": 0, "children": [1, 2]}),
    );
    doc.push(
        "nodes",
        json!({"name": "arm.R", "mesh": 1, "translation": [0.5, 1.45, 0.0]}),
    );
    doc.push("nodes", json!({"name": "arm.L", "mesh": 1, "translation": [-0.5, 1.45, 0.0], "scale": [-1.0, 1.0, 1.0]}));
    doc.push("scenes", json!({"name": "robot", "nodes": [0]}));
    doc.json.insert("scene".into(), json!(0));
    doc
}

/// A quad-based OBJ (and its MTL): a rounded block of quads, two materials, with normals.
pub fn quad_obj() -> (String, String) {
    let mut obj = String::from("# celhull sample: a block of quads\nmtllib block.mtl\no block\n");
    let n = 6usize;
    // A cube grid of n x n quads per face, pushed towards a sphere to round it.
    let mut faces: Vec<Vec<usize>> = Vec::new();
    let mut vertex_count = 0usize;
    let mut normals = String::new();
    for axis in 0..3 {
        for sign in [-1.0f64, 1.0] {
            let base = vertex_count;
            for a in 0..=n {
                for b in 0..=n {
                    let (u, w) = (
                        a as f64 / n as f64 * 2.0 - 1.0,
                        b as f64 / n as f64 * 2.0 - 1.0,
                    );
                    let mut c = [0.0f64; 3];
                    c[axis] = sign;
                    c[(axis + 1) % 3] = u;
                    c[(axis + 2) % 3] = w;
                    let cube = DVec3::from_array(c);
                    let p = cube.lerp(cube.normalize() * 1.2, 0.6);
                    let q = round(p);
                    obj.push_str(&format!("v {} {} {}\n", q[0], q[1], q[2]));
                    let nn = round(p.normalize());
                    normals.push_str(&format!("vn {} {} {}\n", nn[0], nn[1], nn[2]));
                    vertex_count += 1;
                }
            }
            for a in 0..n {
                for b in 0..n {
                    let i00 = base + a * (n + 1) + b + 1;
                    let (i10, i01, i11) = (i00 + n + 1, i00 + 1, i00 + n + 2);
                    // Counter-clockwise from outside.
                    faces.push(if sign > 0.0 {
                        vec![i00, i10, i11, i01]
                    } else {
                        vec![i00, i01, i11, i10]
                    });
                }
            }
        }
    }
    obj.push_str(&normals);
    let per_face = faces.len() / 6;
    for (f, face) in faces.iter().enumerate() {
        if f % per_face == 0 {
            obj.push_str(if (f / per_face).is_multiple_of(2) {
                "usemtl clay\n"
            } else {
                "usemtl trim\n"
            });
        }
        obj.push('f');
        for &v in face {
            obj.push_str(&format!(" {v}//{v}"));
        }
        obj.push('\n');
    }
    let mtl = "# celhull sample\nnewmtl clay\nKd 0.8 0.75 0.6\nnewmtl trim\nKd 0.2 0.45 0.8\n"
        .to_string();
    (obj, mtl)
}

/// Write the bundled samples into `dir`: knot.glb, robot.glb, block.obj + block.mtl,
/// avatar.vrm (a VRM 1.0 avatar) and avatar-vrm0.vrm (the same as VRM 0.x), legacy.obj + legacy.mtl (Latin-1, every face form), and the
/// real-art cases of [`art`].
pub fn write_assets(dir: &Path) -> crate::error::Result<Vec<std::path::PathBuf>> {
    let knot = torus_knot_document(6000, "knot");
    let robot = robot_document();
    let (obj, mtl) = quad_obj();
    let (legacy, legacy_mtl) = legacy_obj();
    let mut files = vec![
        (dir.join("knot.glb"), knot.to_glb()?),
        (dir.join("robot.glb"), robot.to_glb()?),
        (dir.join("block.obj"), obj.into_bytes()),
        (dir.join("block.mtl"), mtl.into_bytes()),
        (dir.join("avatar.vrm"), avatar_document().to_glb()?),
        (
            dir.join("avatar-vrm0.vrm"),
            avatar_vrm0_document().to_glb()?,
        ),
        (dir.join("legacy.obj"), legacy),
        (dir.join("legacy.mtl"), legacy_mtl),
    ];
    for (name, doc) in art::all() {
        files.push((dir.join(name), doc.to_glb()?));
    }
    let mut written = Vec::new();
    for (path, bytes) in files {
        crate::asset::write::atomic_write(&path, &bytes)?;
        written.push(path);
    }
    Ok(written)
}
