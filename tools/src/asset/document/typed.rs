//! The typed view: `gltf`'s model of the parts of the JSON that celhull reads (meshes,
//! accessors, views, buffers, nodes, scenes, skins, node animations, and the alpha and
//! base-colour fields of materials), validated. Everything else stays JSON only, so that a
//! property or extension this version of `gltf` does not know (a camera it finds odd, a
//! `KHR_animation_pointer` channel with no `node`, VRM's own objects) never blocks a bake.

use super::Document;
use crate::error::Result;
use gltf_json::validation::{Checked, Validate};
use serde_json::{Map, Value};
use std::path::Path;

/// The fields kept of each object in the root array named first (others are left out).
const KEPT: &[(&str, &[&str])] = &[
    (
        "accessors",
        &[
            "bufferView",
            "byteOffset",
            "componentType",
            "normalized",
            "count",
            "type",
            "max",
            "min",
            "sparse",
            "name",
        ],
    ),
    (
        "bufferViews",
        &[
            "buffer",
            "byteOffset",
            "byteLength",
            "byteStride",
            "target",
            "name",
        ],
    ),
    ("buffers", &["uri", "byteLength", "name"]),
    ("images", &["uri", "mimeType", "bufferView", "name"]),
    ("meshes", &["primitives", "weights", "name"]),
    (
        "nodes",
        &[
            "children",
            "skin",
            "matrix",
            "mesh",
            "rotation",
            "scale",
            "translation",
            "weights",
            "name",
        ],
    ),
    (
        "samplers",
        &["magFilter", "minFilter", "wrapS", "wrapT", "name"],
    ),
    ("scenes", &["nodes", "name"]),
    (
        "skins",
        &["inverseBindMatrices", "skeleton", "joints", "name"],
    ),
    ("textures", &["sampler", "source", "name"]),
];

/// The fields kept of each primitive.
const PRIMITIVE: &[&str] = &["attributes", "indices", "material", "mode", "targets"];

/// The node-animation paths of the core spec (others, such as `pointer`, are left out).
const NODE_PATHS: &[&str] = &["translation", "rotation", "scale", "weights"];

fn keep(object: &Value, fields: &[&str]) -> Value {
    let Value::Object(object) = object else {
        return object.clone(); // not an object: left for validation to refuse
    };
    Value::Object(
        object
            .iter()
            .filter(|(k, _)| fields.contains(&k.as_str()))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect(),
    )
}

fn keep_all(items: &Value, fields: &[&str], each: impl Fn(Value) -> Value) -> Value {
    match items {
        Value::Array(items) => Value::Array(items.iter().map(|i| each(keep(i, fields))).collect()),
        other => other.clone(),
    }
}

/// A material's alpha fields and base colour (factor, and texture with its texCoord and
/// KHR_texture_transform).
fn material(m: &Value) -> Value {
    let mut out = keep(m, &["alphaMode", "alphaCutoff", "doubleSided", "name"]);
    if let (Value::Object(out), Some(pbr)) = (&mut out, m.get("pbrMetallicRoughness")) {
        let mut pbr = keep(pbr, &["baseColorFactor", "baseColorTexture"]);
        if let Some(texture) = pbr.get_mut("baseColorTexture") {
            let mut info = keep(texture, &["index", "texCoord"]);
            if let (Value::Object(info), Some(transform)) = (
                &mut info,
                texture.pointer("/extensions/KHR_texture_transform"),
            ) {
                info.insert(
                    "extensions".into(),
                    serde_json::json!({"KHR_texture_transform": transform}),
                );
            }
            *texture = info;
        }
        out.insert("pbrMetallicRoughness".into(), pbr);
    }
    out
}

/// Node animations only: channels without a `node` or with another path are left out, and
/// every sampler is kept so that the channels' sampler indices still hold.
fn animation(a: &Value) -> Value {
    let mut out = keep(a, &["samplers", "name"]);
    if let (Value::Object(out), Some(Value::Array(channels))) = (&mut out, a.get("channels")) {
        let channels = channels
            .iter()
            .filter(|c| {
                c.pointer("/target/node").is_some()
                    && c.pointer("/target/path")
                        .and_then(Value::as_str)
                        .is_some_and(|p| NODE_PATHS.contains(&p))
            })
            .map(|c| {
                let mut c = keep(c, &["sampler", "target"]);
                if let Some(target) = c.get_mut("target") {
                    *target = keep(target, &["node", "path"]);
                }
                c
            })
            .collect();
        out.insert("channels".into(), Value::Array(channels));
    }
    out
}

/// The part of `json` that the typed view reads (see the module doc).
fn reading_view(json: &Map<String, Value>) -> Map<String, Value> {
    let mut out = Map::new();
    for key in ["asset", "scene", "extensionsUsed", "extensionsRequired"] {
        if let Some(v) = json.get(key) {
            out.insert(key.into(), v.clone());
        }
    }
    for &(name, fields) in KEPT {
        if let Some(items) = json.get(name) {
            let view = if name == "meshes" {
                keep_all(items, fields, |mut mesh| {
                    if let Some(prims) = mesh.get_mut("primitives") {
                        *prims = keep_all(prims, PRIMITIVE, |p| p);
                    }
                    mesh
                })
            } else {
                keep_all(items, fields, |v| v)
            };
            out.insert(name.into(), view);
        }
    }
    if let Some(Value::Array(materials)) = json.get("materials") {
        out.insert(
            "materials".into(),
            Value::Array(materials.iter().map(material).collect()),
        );
    }
    if let Some(Value::Array(animations)) = json.get("animations") {
        out.insert(
            "animations".into(),
            Value::Array(animations.iter().map(animation).collect()),
        );
    }
    out
}

impl Document {
    /// The typed, validated view of the parts of the current JSON that celhull reads.
    pub fn typed(&self) -> Result<gltf::Document> {
        let root = typed_root(&self.json, &self.path)?;
        Ok(gltf::Document::from_json_without_validation(root))
    }
}

/// Deserialize and validate the typed root of `json`'s reading view; errors name the JSON path.
pub(crate) fn typed_root(json: &Map<String, Value>, path: &Path) -> Result<gltf_json::Root> {
    let view = Value::Object(reading_view(json));
    let root: gltf_json::Root = serde_path_to_error::deserialize(&view).map_err(|e| {
        let at = e.path().to_string();
        let inner = e.into_inner();
        crate::error::Error::input(path, format!("not valid glTF: {at}: {inner}"))
    })?;
    validate(&root, path)?;
    Ok(root)
}

/// Run `gltf`'s validation, minus its refusal of required extensions it does not implement:
/// those only matter to renderers, and celhull handles the geometry ones itself.
fn validate(root: &gltf_json::Root, path: &Path) -> Result<()> {
    // gltf-json's primitive check indexes `accessors` with POSITION unchecked: check first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            for (semantic, index) in &prim.attributes {
                if index.value() >= root.accessors.len() {
                    let name = match semantic {
                        Checked::Valid(s) => s.to_string(),
                        Checked::Invalid => "?".into(),
                    };
                    return Err(crate::error::Error::input(
                        path,
                        format!(
                            "invalid glTF: meshes[{m}].primitives[{p}].attributes[\"{name}\"]: index out of range (accessors[{}] does not exist)",
                            index.value()
                        ),
                    ));
                }
            }
        }
    }
    let mut problems = Vec::new();
    root.validate(root, gltf_json::Path::new, &mut |where_, what| {
        let at = where_().to_string();
        // An accessor without a buffer view is valid glTF (zeros, or sparse only); `gltf`
        // calls it missing.
        let viewless = at.starts_with("accessors[")
            && at.ends_with("].bufferView")
            && what == gltf_json::validation::Error::Missing;
        if !at.starts_with("extensionsRequired") && !viewless {
            problems.push(format!("{at}: {}", describe(what)));
        }
    });
    match problems.len() {
        0 => Ok(()),
        1 => Err(crate::error::Error::input(
            path,
            format!("invalid glTF: {}", problems[0]),
        )),
        n => Err(crate::error::Error::input(
            path,
            format!("invalid glTF: {} (and {} more)", problems[0], n - 1),
        )),
    }
}

fn describe(error: gltf_json::validation::Error) -> &'static str {
    use gltf_json::validation::Error as E;
    match error {
        E::IndexOutOfBounds => "index out of range",
        E::Invalid => "invalid value",
        E::Missing => "missing required property",
        E::Oversize => "too large",
        E::Unsupported => "unsupported value",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn root(v: Value) -> Map<String, Value> {
        match v {
            Value::Object(m) => m,
            _ => unreachable!(),
        }
    }

    #[test]
    fn pointer_channels_and_unknown_parts_do_not_block() {
        let json = root(json!({
            "asset": {"version": "2.0"},
            "nodes": [{"camera": 7, "extensions": {"KHR_lights_punctual": {"light": 3}}}],
            "cameras": [{"type": "fisheye"}],
            "animations": [{
                "channels": [
                    {"sampler": 0, "target": {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": "/materials/0/alphaCutoff"}}}},
                    {"sampler": 0, "target": {"node": 0, "path": "rotation"}}
                ],
                "samplers": [{"input": 0, "output": 0}]
            }],
            "accessors": [{"componentType": 5126, "count": 1, "type": "SCALAR"}]
        }));
        let typed = gltf::Document::from_json_without_validation(
            typed_root(&json, Path::new("x.gltf")).unwrap(),
        );
        let animation = typed.animations().next().unwrap();
        assert_eq!(animation.channels().count(), 1);
        assert_eq!(animation.samplers().count(), 1);
    }

    #[test]
    fn errors_in_what_celhull_reads_name_the_path() {
        let json = root(json!({
            "asset": {"version": "2.0"},
            "meshes": [{"primitives": [{"attributes": {"POSITION": "zero"}}]}]
        }));
        let e = typed_root(&json, Path::new("x.gltf")).unwrap_err();
        assert!(
            e.message.contains("meshes[0].primitives[0].attributes"),
            "{}",
            e.message
        );
    }
}
