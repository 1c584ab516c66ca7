//! Wavefront OBJ (+ MTL) import: every group becomes a primitive of one mesh (so the weld sees
//! the whole model), every MTL material a glTF material with its base colour and texture.

use crate::document::{Buffer, Document, ImageSource, Storage};
use crate::error::{Error, Result};
use crate::load::LoadOptions;
use crate::uri;
use serde_json::{Map, Value, json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Read an OBJ file (and the MTL files it names) into a glTF document.
pub fn import(path: &Path, options: &LoadOptions) -> Result<Document> {
    let bytes = crate::load::read_file(path)?;
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let load_options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let mtl_error = std::cell::RefCell::new(None::<String>);
    let (models, materials) = tobj::load_obj_buf(
        &mut std::io::Cursor::new(&bytes),
        &load_options,
        |mtl: &Path| {
            let text = mtl.to_string_lossy().replace('\\', "/");
            let result = uri::resolve(&uri::encode_path(&text), &base_dir, options.allow_external)
                .map_err(|e| format!("mtllib: {e}"))
                .and_then(|target| match target {
                    uri::Target::File(file) => {
                        std::fs::read(&file).map_err(|e| format!("mtllib {}: {e}", file.display()))
                    }
                    uri::Target::Data { bytes, .. } => Ok(bytes),
                });
            match result {
                Ok(data) => tobj::load_mtl_buf(&mut std::io::Cursor::new(data)),
                Err(e) => {
                    *mtl_error.borrow_mut() = Some(e);
                    Err(tobj::LoadError::OpenFileFailed)
                }
            }
        },
    )
    .map_err(|e| Error::input(path, format!("bad OBJ: {e}")))?;
    let materials = match materials {
        Ok(m) => m,
        Err(e) => match mtl_error.into_inner() {
            Some(message) => return Err(Error::input(path, message)),
            None => return Err(Error::input(path, format!("bad MTL: {e}"))),
        },
    };
    if models.iter().all(|m| m.mesh.indices.is_empty()) {
        return Err(Error::input(path, "OBJ has no faces"));
    }

    let mut doc = Document::new(
        path,
        concat!("celhull ", env!("CARGO_PKG_VERSION"), " (OBJ import)"),
    );
    doc.base_dir = base_dir.clone();
    doc.push("buffers", json!({"byteLength": 0}));
    doc.buffers.push(Buffer {
        data: Vec::new(),
        storage: Storage::New,
        changed: true,
    });

    let mut images: BTreeMap<PathBuf, usize> = BTreeMap::new();
    for material in &materials {
        let texture = match &material.diffuse_texture {
            Some(map) => Some(texture_for(&mut doc, &mut images, map, options)?),
            None => None,
        };
        let mut m = Map::new();
        if !material.name.is_empty() {
            m.insert("name".into(), json!(material.name));
        }
        let [r, g, b] = material.diffuse.unwrap_or([0.8, 0.8, 0.8]);
        let alpha = material.dissolve.unwrap_or(1.0).clamp(0.0, 1.0);
        let mut pbr = Map::new();
        pbr.insert("baseColorFactor".into(), json!([r, g, b, alpha]));
        if let Some(texture) = texture {
            pbr.insert("baseColorTexture".into(), json!({"index": texture}));
        }
        // OBJ materials are diffuse: no metal, fully rough.
        pbr.insert("metallicFactor".into(), json!(0.0));
        pbr.insert("roughnessFactor".into(), json!(1.0));
        m.insert("pbrMetallicRoughness".into(), Value::Object(pbr));
        if alpha < 1.0 {
            m.insert("alphaMode".into(), json!("BLEND"));
        }
        doc.push("materials", Value::Object(m));
    }

    let mut primitives = Vec::new();
    for model in &models {
        let mesh = &model.mesh;
        if mesh.indices.is_empty() {
            continue;
        }
        let vertex_count = mesh.positions.len() / 3;
        if let Some(bad) = mesh.indices.iter().find(|&&i| i as usize >= vertex_count) {
            return Err(Error::input(
                path,
                format!(
                    "group {:?}: face index {bad} is beyond its {vertex_count} vertices",
                    model.name
                ),
            ));
        }
        if let Some(bad) = mesh.positions.iter().position(|c| !c.is_finite()) {
            return Err(Error::input(
                path,
                format!(
                    "group {:?}: vertex {} has a non-finite coordinate",
                    model.name,
                    bad / 3
                ),
            ));
        }
        let positions: Vec<[f32; 3]> = mesh
            .positions
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let mut attributes = Map::new();
        attributes.insert("POSITION".into(), json!(doc.push_vec3(&positions, None)));
        if mesh.normals.len() == mesh.positions.len() {
            let normals: Vec<[f32; 3]> = mesh
                .normals
                .chunks_exact(3)
                .map(|c| {
                    let n = glam::Vec3::new(c[0], c[1], c[2]).normalize_or(glam::Vec3::Z);
                    n.to_array()
                })
                .collect();
            attributes.insert("NORMAL".into(), json!(doc.push_vec3(&normals, None)));
        }
        if mesh.texcoords.len() == vertex_count * 2 {
            // OBJ's v axis points up, glTF's down.
            let uvs: Vec<f32> = mesh
                .texcoords
                .chunks_exact(2)
                .flat_map(|c| [c[0], 1.0 - c[1]])
                .collect();
            attributes.insert(
                "TEXCOORD_0".into(),
                json!(doc.push_floats(uvs.as_chunks::<2>().0, None)),
            );
        }
        if mesh.vertex_color.len() == mesh.positions.len() {
            attributes.insert(
                "COLOR_0".into(),
                json!(doc.push_floats(mesh.vertex_color.as_chunks::<3>().0, None)),
            );
        }
        let indices = doc.push_indices(&mesh.indices, vertex_count, None);
        let mut primitive = Map::new();
        primitive.insert("attributes".into(), Value::Object(attributes));
        primitive.insert("indices".into(), json!(indices));
        if let Some(material) = mesh.material_id.filter(|&m| m < materials.len()) {
            primitive.insert("material".into(), json!(material));
        }
        if !model.name.is_empty() {
            // glTF primitives have no name; keep the OBJ group's where viewers can find it.
            primitive.insert("extras".into(), json!({"name": model.name}));
        }
        primitives.push(Value::Object(primitive));
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    doc.push("meshes", json!({"name": name, "primitives": primitives}));
    doc.push("nodes", json!({"name": name, "mesh": 0}));
    doc.push("scenes", json!({"nodes": [0]}));
    doc.json.insert("scene".into(), json!(0));
    Ok(doc)
}

fn texture_for(
    doc: &mut Document,
    images: &mut BTreeMap<PathBuf, usize>,
    map: &str,
    options: &LoadOptions,
) -> Result<usize> {
    // MTL files from Windows name textures like `.\tex.jpg`.
    let clean = map.replace('\\', "/");
    let clean = clean.trim_start_matches("./").to_string();
    let uri_text = uri::encode_path(&clean);
    let file = match uri::resolve(&uri_text, &doc.base_dir, options.allow_external)
        .map_err(|e| doc.error(format!("map_Kd: {e}")))?
    {
        uri::Target::File(file) => file,
        uri::Target::Data { .. } => return Err(doc.error("map_Kd: data URIs are not supported")),
    };
    if !file.is_file() {
        return Err(doc.error(format!("map_Kd: cannot find {}", file.display())));
    }
    if let Some(&texture) = images.get(&file) {
        return Ok(texture);
    }
    let image = doc.push("images", json!({"uri": uri_text}));
    doc.images.push(ImageSource::File(file.clone()));
    let texture = doc.push("textures", json!({"source": image}));
    images.insert(file, texture);
    Ok(texture)
}
