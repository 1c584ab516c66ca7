//! Procedural test and benchmark models, written as GLB so they take the same loading path as
//! user files. The hull made here follows the bake's rules (welded by position, averaged face
//! normals, reversed winding, unlit black outline material marked in `extras`); it exists so the
//! bench presets need no bake step. Tests of the real bake use `celhull` itself.

use std::collections::HashMap;

use glam::Vec3;
use serde_json::{Value, json};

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
        let theta = v * std::f32::consts::PI;
        for s in 0..=segs {
            let u = s as f32 / segs as f32;
            let phi = u * std::f32::consts::TAU;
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

/// A welded grid wrapped on both axes: `2 * u * v` triangles, `u * v` vertices.
fn wrapped_grid(u: u32, v: u32, f: impl Fn(f32, f32) -> Vec3) -> Mesh {
    let mut m = Mesh::default();
    for i in 0..u {
        for j in 0..v {
            m.positions
                .push(f(i as f32 / u as f32, j as f32 / v as f32).to_array());
            m.uvs.push([i as f32 / u as f32, j as f32 / v as f32]);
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

/// Torus with `u` segments around the ring and `v` around the tube: `2 * u * v` triangles.
pub fn torus(u: u32, v: u32) -> Mesh {
    wrapped_grid(u, v, |s, t| {
        let (a, b) = (s * std::f32::consts::TAU, t * std::f32::consts::TAU);
        let r = 1.0 + 0.4 * b.cos();
        Vec3::new(r * a.cos(), 0.4 * b.sin(), r * a.sin())
    })
}

/// (2,3) torus knot tube: `2 * u * v` triangles.
pub fn torus_knot(u: u32, v: u32) -> Mesh {
    let curve = |t: f32| {
        let (p, q) = (2.0, 3.0);
        let r = 2.0 + (q * t).cos();
        Vec3::new(r * (p * t).cos(), r * (p * t).sin(), -(q * t).sin()) * 0.4
    };
    wrapped_grid(u, v, move |s, t| {
        let a = s * std::f32::consts::TAU * 1.0;
        let p1 = curve(a);
        let p2 = curve(a + 0.01);
        let tan = p2 - p1;
        let n0 = p2 + p1;
        let bin = tan.cross(n0).normalize();
        let nrm = bin.cross(tan).normalize();
        let b = t * std::f32::consts::TAU;
        p1 + 0.16 * (b.cos() * nrm + b.sin() * bin)
    })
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

/// An inverted hull: welded by position, pushed out `width` along averaged face normals, winding
/// reversed. `reverse = false` gives the wrong-winding hull that tests use to prove culling.
pub fn hull_of(m: &Mesh, width: f32, reverse: bool) -> Mesh {
    let mut weld: HashMap<[u32; 3], u32> = HashMap::new();
    let mut pos = Vec::new();
    let mut remap = Vec::with_capacity(m.positions.len());
    for p in &m.positions {
        let key = p.map(f32::to_bits);
        let id = *weld.entry(key).or_insert_with(|| {
            pos.push(*p);
            pos.len() as u32 - 1
        });
        remap.push(id);
    }
    let idx: Vec<u32> = m.indices.iter().map(|&i| remap[i as usize]).collect();
    let nrm = smooth_normals(&pos, &idx);
    let mut hull = Mesh {
        positions: pos
            .iter()
            .zip(&nrm)
            .map(|(p, n)| (Vec3::from(*p) + Vec3::from(*n) * width).to_array())
            .collect(),
        normals: Vec::new(),
        uvs: Vec::new(),
        indices: idx,
    };
    if reverse {
        hull.flip();
    }
    hull
}

/// A minimal GLB writer: one buffer, appended views and accessors, JSON built with serde_json.
#[derive(Default)]
pub struct GlbBuilder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
    /// Materials (raw JSON).
    pub materials: Vec<Value>,
    /// Meshes (raw JSON).
    pub meshes: Vec<Value>,
    /// Nodes (raw JSON).
    pub nodes: Vec<Value>,
    images: Vec<Value>,
    textures: Vec<Value>,
    samplers: Vec<Value>,
    /// Names for `extensionsUsed`.
    pub extensions_used: Vec<String>,
}

impl GlbBuilder {
    fn push_view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut v = json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(v);
        self.views.len() - 1
    }

    /// Adds a float accessor of `n` components (`VEC2`/`VEC3`), with min/max for POSITION.
    pub fn accessor_f32(&mut self, data: &[f32], n: usize) -> usize {
        let view = self.push_view(bytemuck::cast_slice(data), Some(34962));
        let ty = ["SCALAR", "VEC2", "VEC3", "VEC4"][n - 1];
        let mut a =
            json!({"bufferView": view, "componentType": 5126, "count": data.len() / n, "type": ty});
        if n == 3 {
            let mut lo = [f32::MAX; 3];
            let mut hi = [f32::MIN; 3];
            for c in data.chunks_exact(3) {
                for k in 0..3 {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    /// Adds an accessor with explicit raw bytes and JSON fields (quantized attributes, etc.);
    /// `stride` sets the view's byteStride.
    pub fn accessor_raw(
        &mut self,
        bytes: &[u8],
        fields: Value,
        target: Option<u32>,
        stride: Option<usize>,
    ) -> usize {
        let view = self.push_view(bytes, target);
        if let Some(s) = stride {
            self.views[view]["byteStride"] = json!(s);
        }
        let mut a = fields;
        a["bufferView"] = json!(view);
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    /// Adds a u32 index accessor.
    pub fn accessor_indices(&mut self, idx: &[u32]) -> usize {
        let view = self.push_view(bytemuck::cast_slice(idx), Some(34963));
        self.accessors.push(
            json!({"bufferView": view, "componentType": 5125, "count": idx.len(), "type": "SCALAR"}),
        );
        self.accessors.len() - 1
    }

    /// A primitive JSON object for `m` with the given material.
    pub fn primitive(&mut self, m: &Mesh, material: usize) -> Value {
        let pos = self.accessor_f32(bytemuck::cast_slice(&m.positions), 3);
        let mut attrs = json!({"POSITION": pos});
        if !m.normals.is_empty() {
            attrs["NORMAL"] = json!(self.accessor_f32(bytemuck::cast_slice(&m.normals), 3));
        }
        if !m.uvs.is_empty() {
            attrs["TEXCOORD_0"] = json!(self.accessor_f32(bytemuck::cast_slice(&m.uvs), 2));
        }
        let ind = self.accessor_indices(&m.indices);
        json!({"attributes": attrs, "indices": ind, "material": material})
    }

    /// Adds a material and returns its index.
    pub fn add_material(&mut self, v: Value) -> usize {
        self.materials.push(v);
        self.materials.len() - 1
    }

    /// Adds a mesh of the given primitives.
    pub fn add_mesh(&mut self, prims: Vec<Value>) -> usize {
        self.meshes.push(json!({ "primitives": prims }));
        self.meshes.len() - 1
    }

    /// Adds a node.
    pub fn add_node(&mut self, v: Value) -> usize {
        self.nodes.push(v);
        self.nodes.len() - 1
    }

    /// Adds an embedded PNG as a texture (nearest filtering so tests see exact texels).
    pub fn add_png_texture(&mut self, png: &[u8]) -> usize {
        let view = self.push_view(png, None);
        self.images
            .push(json!({"bufferView": view, "mimeType": "image/png"}));
        self.samplers
            .push(json!({"magFilter": 9728, "minFilter": 9728}));
        self.textures
            .push(json!({"source": self.images.len() - 1, "sampler": self.samplers.len() - 1}));
        self.textures.len() - 1
    }

    /// The celhull-style outline material: unlit black, single-sided, marked in extras.
    pub fn outline_material(&mut self) -> usize {
        if !self
            .extensions_used
            .iter()
            .any(|e| e == "KHR_materials_unlit")
        {
            self.extensions_used.push("KHR_materials_unlit".into());
        }
        self.add_material(json!({
            "name": "outline",
            "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0},
            "extensions": {"KHR_materials_unlit": {}},
            "extras": {"celhull": {"role": "outline"}}
        }))
    }

    /// Writes the GLB with one scene made of `roots`; `extra` fields merge into the root JSON.
    pub fn finish(mut self, roots: &[usize], extra: Value) -> Vec<u8> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut root = json!({
            "asset": {"version": "2.0", "generator": "celhull-player synth"},
            "scene": 0,
            "scenes": [{"nodes": roots}],
            "nodes": self.nodes,
            "meshes": self.meshes,
            "materials": self.materials,
            "accessors": self.accessors,
            "bufferViews": self.views,
            "buffers": [{"byteLength": self.bin.len()}],
        });
        if !self.images.is_empty() {
            root["images"] = json!(self.images);
            root["textures"] = json!(self.textures);
            root["samplers"] = json!(self.samplers);
        }
        if !self.extensions_used.is_empty() {
            root["extensionsUsed"] = json!(self.extensions_used);
        }
        if let (Some(r), Value::Object(e)) = (root.as_object_mut(), extra) {
            for (k, v) in e {
                r.insert(k, v);
            }
        }
        let mut js = serde_json::to_vec(&root).unwrap_or_default();
        while !js.len().is_multiple_of(4) {
            js.push(b' ');
        }
        let total = 12 + 8 + js.len() + 8 + self.bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(js.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&js);
        out.extend_from_slice(&(self.bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&self.bin);
        out
    }
}

/// A lit grey material JSON.
pub fn lit_material(rgba: [f32; 4]) -> Value {
    json!({"pbrMetallicRoughness": {"baseColorFactor": rgba, "metallicFactor": 0.0, "roughnessFactor": 1.0}})
}

/// A body mesh plus (optionally) its hull as a second primitive of the same mesh, on one node.
pub fn body_with_hull(body: &Mesh, hull_width: Option<f32>, color: [f32; 4]) -> Vec<u8> {
    let mut b = GlbBuilder::default();
    let body_mat = b.add_material(lit_material(color));
    let mut prims = vec![b.primitive(body, body_mat)];
    if let Some(w) = hull_width {
        let om = b.outline_material();
        let h = hull_of(body, w, true);
        let mut p = b.primitive(&h, om);
        p["extras"] = json!({"celhull": {"role": "hull"}});
        prims.push(p);
    }
    let mesh = b.add_mesh(prims);
    let node = b.add_node(json!({ "mesh": mesh }));
    b.finish(&[node], json!({}))
}

/// A bench preset: its model as GLB and its render size.
#[derive(Clone, Debug)]
pub struct Preset {
    /// Preset name.
    pub name: &'static str,
    /// Short description.
    pub about: &'static str,
    /// GLB bytes (body + hull).
    pub glb: Vec<u8>,
    /// Render width and height.
    pub size: (u32, u32),
}

/// The bench presets: the method's own setting and a 1M-triangle one.
pub fn preset(name: &str) -> Option<Preset> {
    let grey = [0.8, 0.8, 0.8, 1.0];
    match name {
        "method" => Some(Preset {
            name: "method",
            about: "the method's setting: 1,024-triangle torus at 300x300",
            glb: body_with_hull(&torus(32, 16), Some(0.03), grey),
            size: (300, 300),
        }),
        "1m" => Some(Preset {
            name: "1m",
            about: "1,000,000-triangle torus knot at 1920x1080",
            glb: body_with_hull(&torus_knot(1000, 500), Some(0.01), grey),
            size: (1920, 1080),
        }),
        _ => None,
    }
}

/// Names of all bench presets.
pub const PRESETS: &[&str] = &["method", "1m"];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preset_counts() {
        assert_eq!(torus(32, 16).indices.len() / 3, 1024);
        assert_eq!(torus_knot(10, 5).indices.len() / 3, 100);
        let s = uv_sphere(1.0, 8, 4);
        assert!(!s.indices.is_empty());
        let h = hull_of(&s, 0.1, true);
        // the sphere's seam and poles weld: fewer hull vertices than body vertices
        assert!(h.positions.len() < s.positions.len());
    }
}
