//! Helpers for celhull's end-to-end tests: running the binary, finding the corpus, an
//! independent glTF reader, the Khronos validator and the lossless-JSON comparison.
#![allow(dead_code)]

use serde_json::{Map, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod corpus;
pub mod gltf;
pub mod pose;

pub use corpus::corpus;

pub use self::gltf::*;

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Run the celhull binary with `args`.
pub fn celhull(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_celhull"))
        .args(args)
        .output()
        .expect("the celhull binary runs")
}

/// Run celhull and require success; returns stderr.
pub fn celhull_ok(args: &[&str]) -> String {
    let out = celhull(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        out.status.success(),
        "celhull {args:?} failed ({:?}): {stderr}",
        out.status
    );
    stderr
}

/// Bake `input` to `out` with `extra` arguments (requiring success); returns the baked file,
/// read back by the test-side reader, and stderr.
pub fn bake(input: &Path, out: &Path, extra: &[&str]) -> (Gltf, String) {
    let mut args = vec!["bake", input.to_str().unwrap(), "-o", out.to_str().unwrap()];
    args.extend(extra);
    let stderr = celhull_ok(&args);
    (read_gltf(out), stderr)
}

/// Every .gltf, .glb, .vrm and .obj under `dir`, sorted.
pub fn models_in(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = entry.path();
            if p.is_dir() {
                stack.push(p);
            } else if matches!(ext(&p).as_str(), "gltf" | "glb" | "vrm" | "obj") {
                found.push(p);
            }
        }
    }
    found.sort();
    found
}

/// Every model of the corpus and of assets/.
pub fn all_models() -> Vec<PathBuf> {
    let mut models = models_in(&root().join("assets"));
    if let Some(c) = corpus() {
        models.extend(models_in(&c));
    }
    models
}

/// Lower-case extension.
pub fn ext(p: &Path) -> String {
    p.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// A short name for a model file (its folder and stem).
pub fn label(p: &Path) -> String {
    let parent = p
        .parent()
        .and_then(|d| d.file_name())
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = p
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    format!("{parent}_{stem}")
}

/// One validator result.
#[derive(Debug)]
pub struct Validation {
    /// File validated.
    pub file: String,
    /// Number of errors.
    pub errors: u64,
    /// Code -> (severity, count).
    pub codes: Map<String, Value>,
    /// First messages.
    pub messages: Vec<String>,
}

impl Validation {
    /// Codes of errors and warnings.
    pub fn problem_codes(&self) -> Vec<String> {
        self.codes
            .iter()
            .filter(|(_, v)| matches!(v["severity"].as_str(), Some("error" | "warning")))
            .map(|(k, _)| k.clone())
            .collect()
    }
}

/// Run the Khronos glTF-Validator (npm gltf-validator, pinned in tests/validator) on `files`,
/// installing it first when missing.
pub fn validate(files: &[PathBuf]) -> Vec<Validation> {
    let dir = root().join("tests/validator");
    static INSTALL: std::sync::Mutex<()> = std::sync::Mutex::new(());
    {
        let _guard = INSTALL.lock().unwrap_or_else(|e| e.into_inner());
        if !dir.join("node_modules/gltf-validator").is_dir() {
            let status = Command::new("npm")
                .args(["ci", "--no-audit", "--no-fund"])
                .current_dir(&dir)
                .status()
                .expect("npm runs (install Node.js: apt-get install -y nodejs npm)");
            assert!(status.success(), "npm ci in tests/validator failed");
        }
    }
    let out = Command::new("node")
        .arg(dir.join("validate.mjs"))
        .args(files)
        .output()
        .expect("node runs");
    assert!(
        out.status.success(),
        "validator failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).expect("validator JSON");
            Validation {
                file: v["file"].as_str().unwrap_or("").into(),
                errors: v["errors"].as_u64().unwrap_or(0),
                codes: v["codes"].as_object().cloned().unwrap_or_default(),
                messages: v["messages"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|m| m.as_str().map(String::from))
                    .collect(),
            }
        })
        .collect()
}

fn hash(bytes: &[u8]) -> String {
    // FNV-1a: enough to tell byte strings apart in a comparison.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}:{}", bytes.len())
}

/// The JSON of `g` with the storage layout taken out: `buffers` removed; every buffer view's
/// `buffer`/`byteOffset` replaced by a hash of its bytes; views that only store images
/// replaced by a placeholder; images' `uri`/`bufferView`/`mimeType` replaced by a hash of
/// their bytes. What remains must survive a bake unchanged.
pub fn normalized(g: &Gltf) -> Value {
    let mut json = g.json.clone();
    let root = json.as_object_mut().unwrap();
    root.remove("buffers");
    let image_views: std::collections::BTreeSet<u64> = root
        .get("images")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .filter_map(|i| i["bufferView"].as_u64())
        .collect();
    let accessor_views: std::collections::BTreeSet<u64> = root
        .get("accessors")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .flat_map(|a| {
            [
                a["bufferView"].as_u64(),
                a.pointer("/sparse/indices/bufferView")
                    .and_then(Value::as_u64),
                a.pointer("/sparse/values/bufferView")
                    .and_then(Value::as_u64),
            ]
        })
        .flatten()
        .collect();
    if let Some(Value::Array(images)) = root.get_mut("images") {
        for image in images.iter_mut() {
            let bytes = if let Some(v) = image["bufferView"].as_u64() {
                g.view(v as usize).to_vec()
            } else if let Some(u) = image["uri"].as_str() {
                uri_bytes(u, &g.dir)
            } else {
                Vec::new()
            };
            let o = image.as_object_mut().unwrap();
            o.remove("uri");
            o.remove("bufferView");
            o.remove("mimeType");
            o.insert("bytes".into(), Value::String(hash(&bytes)));
        }
    }
    if let Some(Value::Array(views)) = root.get_mut("bufferViews") {
        for (i, view) in views.iter_mut().enumerate() {
            let bytes = hash(g.view(i));
            let o = view.as_object_mut().unwrap();
            o.remove("buffer");
            o.remove("byteOffset");
            o.insert("bytes".into(), Value::String(bytes));
            if let Some(Value::Object(ext)) = o
                .get_mut("extensions")
                .and_then(|e| e.get_mut("EXT_meshopt_compression"))
            {
                ext.remove("buffer");
                ext.remove("byteOffset");
            }
        }
    }
    // Views that only store images are storage, not content (a GLB embeds images, a .gltf
    // may not): drop them and renumber the accessors' references.
    let storage: Vec<u64> = image_views.difference(&accessor_views).copied().collect();
    if !storage.is_empty() {
        let renumber = |v: &mut Value| {
            if let Some(i) = v.as_u64() {
                *v = Value::from(i - storage.iter().filter(|&&s| s < i).count() as u64);
            }
        };
        if let Some(Value::Array(views)) = root.get_mut("bufferViews") {
            let mut i = 0u64;
            views.retain(|_| {
                i += 1;
                !storage.contains(&(i - 1))
            });
        }
        for acc in root
            .get_mut("accessors")
            .and_then(Value::as_array_mut)
            .into_iter()
            .flatten()
        {
            for ptr in [
                "/bufferView",
                "/sparse/indices/bufferView",
                "/sparse/values/bufferView",
            ] {
                if let Some(v) = acc.pointer_mut(ptr) {
                    renumber(v);
                }
            }
        }
    }
    json
}

fn is_celhull(v: &Value) -> bool {
    v.get("extras").and_then(|e| e.get("celhull")).is_some()
}

/// Differences by which `output` fails to keep `input` (both [`normalized`]): every key of
/// every input object with an equal value, every input array element in place. Additions are
/// allowed only where celhull makes them: marked objects appended to the arrays it appends
/// to (derived cutout textures and images among them), `KHR_materials_unlit` in
/// `extensionsUsed`, `extras.celhull` at the root, child links
/// to hull nodes, and image-storage views.
pub fn lost(input: &Value, output: &Value) -> Vec<String> {
    let mut errors = Vec::new();
    compare(input, output, "", output, &mut errors);
    errors
}

fn generic(path: &str) -> String {
    path.split('/')
        .map(|s| if s.parse::<usize>().is_ok() { "*" } else { s })
        .collect::<Vec<_>>()
        .join("/")
}

fn compare(input: &Value, output: &Value, path: &str, root: &Value, errors: &mut Vec<String>) {
    if errors.len() > 20 {
        return;
    }
    match (input, output) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in a {
                match b.get(k) {
                    Some(w) => compare(v, w, &format!("{path}/{k}"), root, errors),
                    None => errors.push(format!("{path}/{k} is gone")),
                }
            }
            for (k, w) in b {
                if a.contains_key(k) {
                    continue;
                }
                let p = format!("{path}/{k}");
                let ok = match generic(&p).as_str() {
                    "/extras" => w
                        .as_object()
                        .is_some_and(|o| o.keys().all(|k| k == "celhull")),
                    "/extras/celhull" | "/extensionsUsed" => true,
                    "/nodes/*/children" => w.as_array().into_iter().flatten().all(|c| {
                        c.as_u64()
                            .is_some_and(|c| is_celhull(&root["nodes"][c as usize]))
                    }),
                    "/accessors" | "/bufferViews" | "/materials" | "/textures" | "/images" => true,
                    _ => false,
                };
                if !ok {
                    errors.push(format!("{p} was added: {w}"));
                }
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if b.len() < a.len() {
                errors.push(format!("{path} shrank from {} to {}", a.len(), b.len()));
                return;
            }
            for (i, (v, w)) in a.iter().zip(b).enumerate() {
                compare(v, w, &format!("{path}/{i}"), root, errors);
            }
            for (i, w) in b.iter().enumerate().skip(a.len()) {
                let g = generic(path);
                let ok = match g.as_str() {
                    "/extensionsUsed" => w == "KHR_materials_unlit",
                    "/bufferViews" => is_celhull(w),
                    "/nodes/*/children" => w
                        .as_u64()
                        .is_some_and(|c| is_celhull(&root["nodes"][c as usize])),
                    "/meshes/*/primitives"
                    | "/materials"
                    | "/textures"
                    | "/images"
                    | "/accessors"
                    | "/meshes"
                    | "/nodes"
                    | "/animations/*/channels" => is_celhull(w),
                    _ => false,
                };
                if !ok {
                    errors.push(format!("{path}/{i} was added: {w}"));
                }
            }
        }
        (a, b) if a == b => {}
        (Value::Number(a), Value::Number(b)) if a.as_f64() == b.as_f64() => {}
        (a, b) => errors.push(format!("{path} changed from {a} to {b}")),
    }
}

/// The celhull-marked role of a JSON object.
pub fn role(v: &Value) -> Option<&str> {
    v.pointer("/extras/celhull/role").and_then(Value::as_str)
}

/// The first node (in node order) that shows mesh `m`.
pub fn first_node_of(json: &Value, m: usize) -> Option<usize> {
    json["nodes"]
        .as_array()?
        .iter()
        .position(|n| n["mesh"].as_u64() == Some(m as u64))
}

/// (body primitive index, hull primitive index) pairs of mesh `m` of a baked file.
pub fn hull_pairs(json: &Value, m: usize) -> Vec<(usize, usize)> {
    let prims = json["meshes"][m]["primitives"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    prims
        .iter()
        .enumerate()
        .filter(|(_, p)| role(p) == Some("hull"))
        .map(|(h, p)| {
            (
                p.pointer("/extras/celhull/body")
                    .and_then(Value::as_u64)
                    .unwrap() as usize,
                h,
            )
        })
        .collect()
}

/// `bytes` as a base64 data: URI (written here, not with celhull's encoder, which is under test).
pub fn data_uri(bytes: &[u8]) -> String {
    const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::from("data:application/octet-stream;base64,");
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            s.push(if k <= chunk.len() {
                T[(n >> (18 - 6 * k) & 63) as usize] as char
            } else {
                '='
            });
        }
    }
    s
}

/// A small glTF built in code: accessors over one inline buffer.
#[derive(Default)]
pub struct Builder {
    /// The JSON being built.
    pub json: Value,
    bin: Vec<u8>,
}

impl Builder {
    /// An empty asset.
    pub fn new() -> Builder {
        Builder {
            json: serde_json::json!({"asset": {"version": "2.0"}}),
            bin: Vec::new(),
        }
    }

    fn push(&mut self, key: &str, v: Value) -> usize {
        let arr = self
            .json
            .as_object_mut()
            .unwrap()
            .entry(key)
            .or_insert_with(|| Value::Array(vec![]));
        let a = arr.as_array_mut().unwrap();
        a.push(v);
        a.len() - 1
    }

    fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let off = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.push(
            "bufferViews",
            serde_json::json!({"buffer": 0, "byteOffset": off, "byteLength": bytes.len()}),
        )
    }

    /// A float accessor of `n` components per element ("VEC3" etc. from n).
    pub fn floats(&mut self, data: &[f32], n: usize) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes);
        let kind = ["", "SCALAR", "VEC2", "VEC3", "VEC4"][n];
        let mut a = serde_json::json!({"bufferView": view, "componentType": 5126, "count": data.len() / n, "type": kind});
        if n == 3 {
            let mut lo = [f32::INFINITY; 3];
            let mut hi = [f32::NEG_INFINITY; 3];
            for c in data.chunks(3) {
                for k in 0..3 {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            a["min"] = serde_json::json!(lo);
            a["max"] = serde_json::json!(hi);
        }
        self.push("accessors", a)
    }

    /// A u16 index accessor.
    pub fn indices(&mut self, idx: &[u16]) -> usize {
        let bytes: Vec<u8> = idx.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.push("accessors", serde_json::json!({"bufferView": view, "componentType": 5123, "count": idx.len(), "type": "SCALAR"}))
    }

    /// A mesh from primitive JSONs.
    pub fn mesh(&mut self, name: &str, primitives: Vec<Value>) -> usize {
        self.push(
            "meshes",
            serde_json::json!({"name": name, "primitives": primitives}),
        )
    }

    /// A material.
    pub fn material(&mut self, m: Value) -> usize {
        self.push("materials", m)
    }

    /// A node.
    pub fn node(&mut self, n: Value) -> usize {
        self.push("nodes", n)
    }

    /// Finish with a scene of `roots` and write a .gltf with the buffer inline.
    pub fn write(mut self, path: &Path, roots: &[usize]) -> PathBuf {
        self.json["scenes"] = serde_json::json!([{"nodes": roots}]);
        self.json["scene"] = serde_json::json!(0);
        let s = data_uri(&self.bin);
        self.json["buffers"] = serde_json::json!([{"byteLength": self.bin.len(), "uri": s}]);
        std::fs::write(path, serde_json::to_vec_pretty(&self.json).unwrap()).unwrap();
        path.to_path_buf()
    }
}

/// An octahedron (6 vertices at the unit axes, 8 faces facing out).
pub fn octahedron() -> (Vec<f32>, Vec<u16>) {
    let p = vec![
        1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0,
    ];
    let i = vec![
        0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5,
    ];
    (p, i)
}

/// The point of triangle abc nearest to p (the library's, which decals use too).
pub fn closest_on_triangle(
    p: glam::Vec3,
    a: glam::Vec3,
    b: glam::Vec3,
    c: glam::Vec3,
) -> glam::Vec3 {
    celhull::hull::decals::closest_on_triangle(p, [a, b, c])
}
