//! Where each kind of object is referred to by index: the core spec's places, those of the
//! extensions celhull knows (VRM 0.x and 1.0, spring bones, node constraints, materials
//! variants, GPU instancing, meshopt, Draco), and `KHR_animation_pointer`'s JSON pointers.
//! Used to renumber references when objects are removed or merged.

use serde_json::{Map, Value};

/// Kinds of object that are referred to by index.
#[derive(Clone, Copy, PartialEq)]
pub enum Kind {
    /// `nodes`
    Node,
    /// `meshes`
    Mesh,
    /// `materials`
    Material,
    /// `accessors`
    Accessor,
    /// `bufferViews`
    BufferView,
    /// `buffers`
    Buffer,
    /// `textures`
    Texture,
    /// `images`
    Image,
}

fn index_slot(value: &mut Value, f: &mut dyn FnMut(&mut Value)) {
    if value.is_u64() {
        f(value);
    }
}

/// The objects of the root array `name`.
pub fn each_object<'a>(
    json: &'a mut Map<String, Value>,
    name: &str,
) -> impl Iterator<Item = &'a mut Map<String, Value>> {
    json.get_mut(name)
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
        .filter_map(Value::as_object_mut)
}

fn field<'a>(object: &'a mut Map<String, Value>, path: &[&str]) -> Option<&'a mut Value> {
    let (first, rest) = path.split_first()?;
    let mut v = object.get_mut(*first)?;
    for key in rest {
        v = v.get_mut(*key)?;
    }
    Some(v)
}

fn each_in_array(value: Option<&mut Value>, f: &mut dyn FnMut(&mut Value)) {
    if let Some(items) = value.and_then(Value::as_array_mut) {
        for item in items {
            index_slot(item, f);
        }
    }
}

fn each_in_map(value: Option<&mut Value>, f: &mut dyn FnMut(&mut Value)) {
    if let Some(items) = value.and_then(Value::as_object_mut) {
        for item in items.values_mut() {
            index_slot(item, f);
        }
    }
}

/// Extension properties that hold an index: the kind, and the path from the root (`*` is
/// every element of an array or every value of an object).
const EXTENSION_REFS: &[(Kind, &[&str])] = &[
    // VRM 1.0
    (
        Kind::Node,
        &[
            "extensions",
            "VRMC_vrm",
            "humanoid",
            "humanBones",
            "*",
            "node",
        ],
    ),
    (
        Kind::Node,
        &[
            "extensions",
            "VRMC_vrm",
            "firstPerson",
            "meshAnnotations",
            "*",
            "node",
        ],
    ),
    (
        Kind::Node,
        &[
            "extensions",
            "VRMC_vrm",
            "expressions",
            "*",
            "*",
            "morphTargetBinds",
            "*",
            "node",
        ],
    ),
    (
        Kind::Material,
        &[
            "extensions",
            "VRMC_vrm",
            "expressions",
            "*",
            "*",
            "materialColorBinds",
            "*",
            "material",
        ],
    ),
    (
        Kind::Material,
        &[
            "extensions",
            "VRMC_vrm",
            "expressions",
            "*",
            "*",
            "textureTransformBinds",
            "*",
            "material",
        ],
    ),
    (
        Kind::Node,
        &["extensions", "VRMC_springBone", "colliders", "*", "node"],
    ),
    (
        Kind::Node,
        &[
            "extensions",
            "VRMC_springBone",
            "springs",
            "*",
            "joints",
            "*",
            "node",
        ],
    ),
    (
        Kind::Node,
        &["extensions", "VRMC_springBone", "springs", "*", "center"],
    ),
    (
        Kind::Node,
        &[
            "nodes",
            "*",
            "extensions",
            "VRMC_node_constraint",
            "constraint",
            "*",
            "source",
        ],
    ),
    // VRM 0.x
    (
        Kind::Node,
        &["extensions", "VRM", "humanoid", "humanBones", "*", "node"],
    ),
    (
        Kind::Node,
        &["extensions", "VRM", "firstPerson", "firstPersonBone"],
    ),
    (
        Kind::Mesh,
        &[
            "extensions",
            "VRM",
            "firstPerson",
            "meshAnnotations",
            "*",
            "mesh",
        ],
    ),
    (
        Kind::Mesh,
        &[
            "extensions",
            "VRM",
            "blendShapeMaster",
            "blendShapeGroups",
            "*",
            "binds",
            "*",
            "mesh",
        ],
    ),
    (
        Kind::Node,
        &[
            "extensions",
            "VRM",
            "secondaryAnimation",
            "boneGroups",
            "*",
            "bones",
            "*",
        ],
    ),
    (
        Kind::Node,
        &[
            "extensions",
            "VRM",
            "secondaryAnimation",
            "boneGroups",
            "*",
            "center",
        ],
    ),
    (
        Kind::Node,
        &[
            "extensions",
            "VRM",
            "secondaryAnimation",
            "colliderGroups",
            "*",
            "node",
        ],
    ),
];

/// Call `f` on every value at `path` below `value` (see [`EXTENSION_REFS`]).
fn at_path(value: &mut Value, path: &[&str], f: &mut dyn FnMut(&mut Value)) {
    let Some((first, rest)) = path.split_first() else {
        return index_slot(value, f);
    };
    match (*first, value) {
        ("*", Value::Array(items)) => items.iter_mut().for_each(|v| at_path(v, rest, f)),
        ("*", Value::Object(items)) => items.values_mut().for_each(|v| at_path(v, rest, f)),
        (key, Value::Object(items)) => {
            if let Some(v) = items.get_mut(key) {
                at_path(v, rest, f);
            }
        }
        _ => {}
    }
}

/// The root array a `KHR_animation_pointer` pointer's first step names, for `kind`.
fn pointer_array(kind: Kind) -> Option<&'static str> {
    match kind {
        Kind::Node => Some("nodes"),
        Kind::Mesh => Some("meshes"),
        Kind::Material => Some("materials"),
        _ => None,
    }
}

/// Renumber the `KHR_animation_pointer` pointers (`/nodes/3/translation`, ...) into `kind`.
fn renumber_pointers(
    json: &mut Map<String, Value>,
    kind: Kind,
    remap: &dyn Fn(usize) -> Option<usize>,
) {
    let Some(array) = pointer_array(kind) else {
        return;
    };
    for animation in each_object(json, "animations") {
        for channel in each_object(animation, "channels") {
            let Some(Value::String(pointer)) = field(
                channel,
                &["target", "extensions", "KHR_animation_pointer", "pointer"],
            ) else {
                continue;
            };
            let mut steps = pointer.splitn(4, '/');
            let (Some(""), Some(name), Some(index)) = (steps.next(), steps.next(), steps.next())
            else {
                continue;
            };
            if name != array {
                continue;
            }
            if let Some(new) = index.parse::<usize>().ok().and_then(remap) {
                let tail = steps.next().map(|t| format!("/{t}")).unwrap_or_default();
                *pointer = format!("/{name}/{new}{tail}");
            }
        }
    }
}

/// Texture references inside a material (or an extension of one): the `index` of every
/// object under a key ending in `Texture` (baseColorTexture, normalTexture, the KHR_materials_*
/// textures, MToon's), at any depth.
fn texture_infos(value: &mut Value, f: &mut dyn FnMut(&mut Value)) {
    match value {
        Value::Object(o) => {
            for (k, v) in o.iter_mut() {
                if k.ends_with("Texture")
                    && let Some(i) = v.get_mut("index")
                {
                    index_slot(i, f);
                }
                texture_infos(v, f);
            }
        }
        Value::Array(items) => {
            for v in items {
                texture_infos(v, f);
            }
        }
        _ => {}
    }
}

/// Call `f` on every JSON value that holds an index of `kind` (core spec and the extensions
/// celhull knows to refer to these arrays; pointers are strings, see [`renumber`]).
///
/// Long because it is one match over every kind of glTF reference, each arm a list of the
/// places in the JSON that hold one; split up, the list would be harder to check against the spec.
pub fn visit(json: &mut Map<String, Value>, kind: Kind, f: &mut dyn FnMut(&mut Value)) {
    for (k, path) in EXTENSION_REFS {
        if *k == kind
            && let Some((first, rest)) = path.split_first()
            && let Some(v) = json.get_mut(*first)
        {
            at_path(v, rest, f);
        }
    }
    match kind {
        Kind::Node => {
            for node in each_object(json, "nodes") {
                each_in_array(node.get_mut("children"), f);
            }
            for scene in each_object(json, "scenes") {
                each_in_array(scene.get_mut("nodes"), f);
            }
            for skin in each_object(json, "skins") {
                each_in_array(skin.get_mut("joints"), f);
                if let Some(v) = skin.get_mut("skeleton") {
                    index_slot(v, f);
                }
            }
            for animation in each_object(json, "animations") {
                for channel in each_object(animation, "channels") {
                    if let Some(v) = field(channel, &["target", "node"]) {
                        index_slot(v, f);
                    }
                }
            }
        }
        Kind::Mesh => {
            for node in each_object(json, "nodes") {
                if let Some(v) = node.get_mut("mesh") {
                    index_slot(v, f);
                }
            }
        }
        Kind::Material | Kind::Accessor => {
            for mesh in each_object(json, "meshes") {
                for prim in each_object(mesh, "primitives") {
                    if kind == Kind::Material {
                        if let Some(v) = prim.get_mut("material") {
                            index_slot(v, f);
                        }
                        if let Some(mappings) =
                            field(prim, &["extensions", "KHR_materials_variants", "mappings"])
                                .and_then(Value::as_array_mut)
                        {
                            for m in mappings.iter_mut().filter_map(Value::as_object_mut) {
                                if let Some(v) = m.get_mut("material") {
                                    index_slot(v, f);
                                }
                            }
                        }
                    } else {
                        each_in_map(prim.get_mut("attributes"), f);
                        if let Some(v) = prim.get_mut("indices") {
                            index_slot(v, f);
                        }
                        if let Some(targets) = prim.get_mut("targets").and_then(Value::as_array_mut)
                        {
                            for t in targets {
                                each_in_map(Some(t), f);
                            }
                        }
                    }
                }
            }
            if kind == Kind::Accessor {
                for skin in each_object(json, "skins") {
                    if let Some(v) = skin.get_mut("inverseBindMatrices") {
                        index_slot(v, f);
                    }
                }
                for animation in each_object(json, "animations") {
                    for sampler in each_object(animation, "samplers") {
                        for key in ["input", "output"] {
                            if let Some(v) = sampler.get_mut(key) {
                                index_slot(v, f);
                            }
                        }
                    }
                }
                for node in each_object(json, "nodes") {
                    each_in_map(
                        field(
                            node,
                            &["extensions", "EXT_mesh_gpu_instancing", "attributes"],
                        ),
                        f,
                    );
                }
            }
        }
        Kind::BufferView => {
            for acc in each_object(json, "accessors") {
                for path in [
                    &["bufferView"][..],
                    &["sparse", "indices", "bufferView"],
                    &["sparse", "values", "bufferView"],
                ] {
                    if let Some(v) = field(acc, path) {
                        index_slot(v, f);
                    }
                }
            }
            for image in each_object(json, "images") {
                if let Some(v) = image.get_mut("bufferView") {
                    index_slot(v, f);
                }
            }
            for mesh in each_object(json, "meshes") {
                for prim in each_object(mesh, "primitives") {
                    if let Some(v) = field(
                        prim,
                        &["extensions", "KHR_draco_mesh_compression", "bufferView"],
                    ) {
                        index_slot(v, f);
                    }
                }
            }
        }
        Kind::Texture => {
            for material in json
                .get_mut("materials")
                .and_then(Value::as_array_mut)
                .into_iter()
                .flatten()
            {
                texture_infos(material, f);
            }
        }
        Kind::Image => {
            for texture in each_object(json, "textures") {
                if let Some(v) = texture.get_mut("source") {
                    index_slot(v, f);
                }
                if let Some(Value::Object(ext)) = texture.get_mut("extensions") {
                    for e in ext.values_mut() {
                        if let Some(v) = e.get_mut("source") {
                            index_slot(v, f);
                        }
                    }
                }
            }
        }
        Kind::Buffer => {
            for view in each_object(json, "bufferViews") {
                if let Some(v) = view.get_mut("buffer") {
                    index_slot(v, f);
                }
                if let Some(v) = field(view, &["extensions", "EXT_meshopt_compression", "buffer"]) {
                    index_slot(v, f);
                }
            }
        }
    }
}

/// The root array that holds objects of `kind`.
pub fn array_name(kind: Kind) -> &'static str {
    match kind {
        Kind::Node => "nodes",
        Kind::Mesh => "meshes",
        Kind::Material => "materials",
        Kind::Accessor => "accessors",
        Kind::BufferView => "bufferViews",
        Kind::Buffer => "buffers",
        Kind::Texture => "textures",
        Kind::Image => "images",
    }
}

/// Renumber every reference of `kind` by `remap` (old index -> new index; `None` leaves it),
/// `KHR_animation_pointer` pointers included.
pub fn renumber(json: &mut Map<String, Value>, kind: Kind, remap: &dyn Fn(usize) -> Option<usize>) {
    visit(json, kind, &mut |v| {
        if let Some(new) = v.as_u64().and_then(|i| remap(i as usize)) {
            *v = Value::from(new);
        }
    });
    renumber_pointers(json, kind, remap);
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn vrm_and_pointer_references_are_renumbered() {
        let Value::Object(mut json) = json!({
            "nodes": [{}, {}, {}, {"extensions": {"VRMC_node_constraint": {"constraint": {"roll": {"source": 2}}}}}],
            "extensions": {
                "VRMC_vrm": {
                    "humanoid": {"humanBones": {"hips": {"node": 2}, "head": {"node": 0}}},
                    "expressions": {"preset": {"aa": {
                        "morphTargetBinds": [{"node": 3, "index": 0, "weight": 1.0}],
                        "materialColorBinds": [{"material": 1, "type": "color"}]
                    }}}
                },
                "VRMC_springBone": {"springs": [{"joints": [{"node": 2}, {"node": 3}], "center": 2}]},
                "VRM": {
                    "humanoid": {"humanBones": [{"bone": "hips", "node": 2}]},
                    "blendShapeMaster": {"blendShapeGroups": [{"binds": [{"mesh": 1, "index": 0}]}]},
                    "secondaryAnimation": {"boneGroups": [{"bones": [2, 3], "center": -1}]}
                }
            },
            "animations": [{"channels": [
                {"target": {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": "/nodes/3/translation"}}}},
                {"target": {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": "/materials/1/alphaCutoff"}}}}
            ]}]
        }) else {
            unreachable!()
        };
        // Node 1 removed: 2 -> 1, 3 -> 2.
        let nodes = |i: usize| match i {
            0 => Some(0),
            2 => Some(1),
            3 => Some(2),
            _ => None,
        };
        renumber(&mut json, Kind::Node, &nodes);
        renumber(&mut json, Kind::Mesh, &|i| Some(i + 10));
        let v = Value::Object(json);
        let vrm = &v["extensions"]["VRMC_vrm"];
        assert_eq!(vrm["humanoid"]["humanBones"]["hips"]["node"], 1);
        assert_eq!(vrm["humanoid"]["humanBones"]["head"]["node"], 0);
        assert_eq!(
            vrm["expressions"]["preset"]["aa"]["morphTargetBinds"][0]["node"],
            2
        );
        assert_eq!(
            vrm["expressions"]["preset"]["aa"]["materialColorBinds"][0]["material"],
            1
        );
        assert_eq!(
            v["extensions"]["VRMC_springBone"]["springs"][0]["joints"][1]["node"],
            2
        );
        assert_eq!(
            v["extensions"]["VRMC_springBone"]["springs"][0]["center"],
            1
        );
        assert_eq!(
            v["nodes"][3]["extensions"]["VRMC_node_constraint"]["constraint"]["roll"]["source"],
            1
        );
        let old = &v["extensions"]["VRM"];
        assert_eq!(old["humanoid"]["humanBones"][0]["node"], 1);
        assert_eq!(
            old["secondaryAnimation"]["boneGroups"][0]["bones"],
            json!([1, 2])
        );
        assert_eq!(old["secondaryAnimation"]["boneGroups"][0]["center"], -1);
        assert_eq!(
            old["blendShapeMaster"]["blendShapeGroups"][0]["binds"][0]["mesh"],
            11
        );
        let pointer = |c: usize| {
            v["animations"][0]["channels"][c]["target"]["extensions"]["KHR_animation_pointer"]["pointer"].clone()
        };
        assert_eq!(pointer(0), "/nodes/2/translation");
        assert_eq!(pointer(1), "/materials/1/alphaCutoff");
    }
}
