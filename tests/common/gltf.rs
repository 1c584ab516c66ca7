//! An independent glTF reader (no celhull code: it is the oracle the tests compare with): a
//! file's JSON and buffers, accessor decoding, node matrices.

use serde_json::Value;
use std::path::{Path, PathBuf};

/// A glTF file read independently of celhull: its JSON and its buffers.
pub struct Gltf {
    /// Root JSON.
    pub json: Value,
    /// Bytes of each buffer (empty where none).
    pub buffers: Vec<Vec<u8>>,
    /// Folder of the file.
    pub dir: PathBuf,
}

fn u32_at(b: &[u8], at: usize) -> usize {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]) as usize
}

fn base64_decode(text: &str) -> Vec<u8> {
    let mut table = [255u8; 256];
    for (i, c) in b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/"
        .iter()
        .enumerate()
    {
        table[*c as usize] = i as u8;
    }
    let mut out = Vec::new();
    let mut acc = 0u32;
    let mut bits = 0;
    for &c in text.as_bytes() {
        let v = table[c as usize];
        if v == 255 {
            continue;
        }
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    out
}

/// Bytes behind a URI relative to `dir` (data: or file).
pub fn uri_bytes(uri: &str, dir: &Path) -> Vec<u8> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let comma = rest.find(',').expect("data URI comma");
        return base64_decode(&rest[comma + 1..]);
    }
    let decoded = uri.replace("%20", " ");
    std::fs::read(dir.join(&decoded)).unwrap_or_else(|e| panic!("read {decoded}: {e}"))
}

/// Read a .gltf or .glb file without celhull.
pub fn read_gltf(path: &Path) -> Gltf {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let (json_bytes, bin) = if bytes.starts_with(b"glTF") {
        let json_len = u32_at(&bytes, 12);
        let json = bytes[20..20 + json_len].to_vec();
        let bin = (bytes.len() > 20 + json_len + 8).then(|| {
            let at = 20 + json_len;
            let len = u32_at(&bytes, at);
            bytes[at + 8..at + 8 + len].to_vec()
        });
        (json, bin)
    } else {
        (bytes, None)
    };
    let json: Value = serde_json::from_slice(&json_bytes).expect("JSON");
    let mut buffers = Vec::new();
    for (i, b) in json["buffers"].as_array().into_iter().flatten().enumerate() {
        let data = match b["uri"].as_str() {
            Some(uri) => uri_bytes(uri, &dir),
            None if i == 0 => bin.clone().unwrap_or_default(),
            None => Vec::new(),
        };
        buffers.push(data);
    }
    Gltf { json, buffers, dir }
}

impl Gltf {
    /// Bytes of buffer view `i`.
    pub fn view(&self, i: usize) -> &[u8] {
        let v = &self.json["bufferViews"][i];
        let b = v["buffer"].as_u64().unwrap() as usize;
        let off = v["byteOffset"].as_u64().unwrap_or(0) as usize;
        let len = v["byteLength"].as_u64().unwrap() as usize;
        &self.buffers[b][off..off + len]
    }

    /// Decode float VEC3 accessor `i` (non-sparse, float or normalized/int components).
    pub fn vec3(&self, i: usize) -> Vec<[f32; 3]> {
        self.floats(i, 3)
            .chunks(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect()
    }

    /// Decode accessor `i` as `n` floats per element (float, or integer with normalization).
    pub fn floats(&self, i: usize, n: usize) -> Vec<f32> {
        let a = &self.json["accessors"][i];
        let count = a["count"].as_u64().unwrap() as usize;
        let ct = a["componentType"].as_u64().unwrap();
        let normalized = a["normalized"].as_bool().unwrap_or(false);
        let size = match ct {
            5120 | 5121 => 1,
            5122 | 5123 => 2,
            _ => 4,
        };
        let mut out = vec![0f32; count * n];
        if let Some(view) = a["bufferView"].as_u64() {
            let data = self.view(view as usize);
            let stride = self.json["bufferViews"][view as usize]["byteStride"]
                .as_u64()
                .map_or(size * n, |s| s as usize);
            let off = a["byteOffset"].as_u64().unwrap_or(0) as usize;
            for e in 0..count {
                for c in 0..n {
                    let at = off + e * stride + c * size;
                    let b = &data[at..at + size];
                    out[e * n + c] = match (ct, normalized) {
                        (5126, _) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                        (5120, true) => (b[0] as i8 as f32 / 127.0).max(-1.0),
                        (5120, false) => b[0] as i8 as f32,
                        (5121, true) => b[0] as f32 / 255.0,
                        (5121, false) => b[0] as f32,
                        (5122, true) => {
                            (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0)
                        }
                        (5122, false) => i16::from_le_bytes([b[0], b[1]]) as f32,
                        (5123, true) => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
                        (5123, false) => u16::from_le_bytes([b[0], b[1]]) as f32,
                        _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
                    };
                }
            }
        }
        if let Some(sparse) = a.get("sparse") {
            let k = sparse["count"].as_u64().unwrap() as usize;
            let iv = &sparse["indices"];
            let idx_ct = iv["componentType"].as_u64().unwrap();
            let idata = &self.view(iv["bufferView"].as_u64().unwrap() as usize)
                [iv["byteOffset"].as_u64().unwrap_or(0) as usize..];
            let vv = &sparse["values"];
            let vdata = &self.view(vv["bufferView"].as_u64().unwrap() as usize)
                [vv["byteOffset"].as_u64().unwrap_or(0) as usize..];
            for s in 0..k {
                let target = match idx_ct {
                    5121 => idata[s] as usize,
                    5123 => u16::from_le_bytes([idata[2 * s], idata[2 * s + 1]]) as usize,
                    _ => u32_at(idata, 4 * s),
                };
                for c in 0..n {
                    let at = (s * n + c) * 4;
                    out[target * n + c] = f32::from_le_bytes([
                        vdata[at],
                        vdata[at + 1],
                        vdata[at + 2],
                        vdata[at + 3],
                    ]);
                }
            }
        }
        out
    }

    /// Decode an index accessor (or None for `None`).
    pub fn indices(&self, i: usize) -> Vec<u32> {
        self.floats(i, 1).into_iter().map(|f| f as u32).collect()
    }

    /// Triangles of primitive `p` of mesh `m` as index triples (lists only, or implicit).
    pub fn triangles(&self, m: usize, p: usize) -> Vec<[u32; 3]> {
        let prim = &self.json["meshes"][m]["primitives"][p];
        let idx = match prim["indices"].as_u64() {
            Some(i) => self.indices(i as usize),
            None => (0..prim["attributes"]["POSITION"].as_u64().map_or(0, |a| {
                self.json["accessors"][a as usize]["count"]
                    .as_u64()
                    .unwrap()
            }) as u32)
                .collect(),
        };
        idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect()
    }
}

/// A TRS property of node `i` that overrides the file's (an animation sample), if any.
pub type Override<'a> = &'a dyn Fn(usize, &str) -> Option<Vec<f32>>;

/// Local matrix of node `i` (matrix, or TRS with `pose` overriding the file's values).
pub fn local_matrix_posed(node: &Value, i: usize, pose: Override) -> glam::Mat4 {
    if let Some(m) = node["matrix"].as_array() {
        let v: Vec<f32> = m.iter().map(|x| x.as_f64().unwrap() as f32).collect();
        return glam::Mat4::from_cols_slice(&v);
    }
    let get = |k: &str, d: Vec<f32>| {
        pose(i, k)
            .or_else(|| {
                node[k]
                    .as_array()
                    .map(|a| a.iter().map(|x| x.as_f64().unwrap() as f32).collect())
            })
            .unwrap_or(d)
    };
    let t = get("translation", vec![0.0; 3]);
    let r = get("rotation", vec![0.0, 0.0, 0.0, 1.0]);
    let s = get("scale", vec![1.0; 3]);
    glam::Mat4::from_scale_rotation_translation(
        glam::Vec3::from_slice(&s),
        glam::Quat::from_slice(&r).normalize(),
        glam::Vec3::from_slice(&t),
    )
}

/// Local matrix of a node (matrix or TRS) as the file has it.
pub fn local_matrix(node: &Value) -> glam::Mat4 {
    local_matrix_posed(node, 0, &|_, _| None)
}

/// World matrix of every node, with `pose` overriding TRS values.
pub fn world_matrices_posed(json: &Value, pose: Override) -> Vec<glam::Mat4> {
    let nodes = json["nodes"].as_array().cloned().unwrap_or_default();
    let mut parent = vec![None; nodes.len()];
    for (i, n) in nodes.iter().enumerate() {
        for c in n["children"].as_array().into_iter().flatten() {
            parent[c.as_u64().unwrap() as usize] = Some(i);
        }
    }
    (0..nodes.len())
        .map(|mut i| {
            let mut m = local_matrix_posed(&nodes[i], i, pose);
            while let Some(p) = parent[i] {
                m = local_matrix_posed(&nodes[p], p, pose) * m;
                i = p;
            }
            m
        })
        .collect()
}

/// World matrix of every node, as the file has them.
pub fn world_matrices(json: &Value) -> Vec<glam::Mat4> {
    world_matrices_posed(json, &|_, _| None)
}
