//! Where each kind of object is referred to by index: the core spec's places, and those of the
//! extensions celhull knows. Used to renumber references when objects are removed or merged.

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
/// celhull knows to refer to these arrays).
pub fn visit(json: &mut Map<String, Value>, kind: Kind, f: &mut dyn FnMut(&mut Value)) {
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

/// Renumber every reference of `kind` by `remap` (old index -> new index; `None` leaves it).
pub fn renumber(json: &mut Map<String, Value>, kind: Kind, remap: &dyn Fn(usize) -> Option<usize>) {
    visit(json, kind, &mut |v| {
        if let Some(new) = v.as_u64().and_then(|i| remap(i as usize)) {
            *v = Value::from(new);
        }
    });
}
