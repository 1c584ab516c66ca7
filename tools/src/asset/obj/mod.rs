//! Wavefront OBJ (+ MTL) import: every group (an `o`/`g` name with one material) becomes a
//! primitive of one mesh, so that the weld sees the whole model; every MTL material a glTF
//! material with its base colour, opacity and texture. Names are kept exactly, as UTF-8.

mod mtl;
mod parse;
mod text;

use crate::asset::document::{Buffer, Container, Document, ImageSource, Storage};
use crate::asset::read::LoadOptions;
use crate::asset::uri;
use crate::error::{Error, Result};
use glam::Vec3;
use parse::Corner;
use serde_json::{Map, Value, json};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// Where an import finds its materials.
enum Materials<'a> {
    /// The files its `mtllib` statements name, beside the OBJ.
    Files,
    /// These MTL bytes, whatever the OBJ names.
    Given(&'a [u8]),
}

/// Import OBJ `bytes` read from `path` (its MTL files and textures are read beside it).
pub fn import(bytes: &[u8], path: &Path, options: &LoadOptions) -> Result<Document> {
    import_with(bytes, path, options, Materials::Files)
}

/// Import OBJ `bytes` with its materials from `mtl` (bytes held in memory, as an asset
/// processor or a fuzzer has them); textures are still read beside `path`.
pub fn import_with_mtl(
    bytes: &[u8],
    mtl: &[u8],
    path: &Path,
    options: &LoadOptions,
) -> Result<Document> {
    import_with(bytes, path, options, Materials::Given(mtl))
}

/// Import OBJ `bytes` (named `path`) with its materials from `materials`.
fn import_with(
    bytes: &[u8],
    path: &Path,
    options: &LoadOptions,
    materials: Materials,
) -> Result<Document> {
    let obj = parse::parse(bytes).map_err(|e| Error::input(path, format!("bad OBJ: {e}")))?;
    if obj.groups.is_empty() {
        return Err(Error::input(path, "OBJ has no faces"));
    }
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut doc = Document::new(
        path,
        concat!("celhull ", env!("CARGO_PKG_VERSION"), " (OBJ import)"),
    );
    doc.base_dir = base_dir;
    doc.container = Container::Obj;
    doc.push("buffers", json!({"byteLength": 0}));
    doc.buffers.push(Buffer {
        data: Vec::new(),
        storage: Storage::New,
        changed: true,
    });

    let materials = match materials {
        Materials::Files => read_materials(&mut doc, &obj.mtllibs, options)?,
        Materials::Given(mtl) => {
            mtl::parse(mtl).map_err(|e| Error::input(path, format!("bad MTL: {e}")))?
        }
    };
    let mut images: BTreeMap<PathBuf, usize> = BTreeMap::new();
    for material in &materials {
        push_material(&mut doc, &mut images, material, options)?;
    }
    let primitives = push_primitives(&mut doc, &obj, &materials);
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

/// Add the glTF material of an MTL material (with its diffuse texture, if it has one).
fn push_material(
    doc: &mut Document,
    images: &mut BTreeMap<PathBuf, usize>,
    material: &mtl::Material,
    options: &LoadOptions,
) -> Result<()> {
    let texture = match &material.diffuse_map {
        Some(map) => texture_for(doc, images, map, options)?,
        None => None,
    };
    let mut m = Map::new();
    if !material.name.is_empty() {
        m.insert("name".into(), json!(material.name));
    }
    let [r, g, b] = material
        .diffuse
        .unwrap_or([0.8, 0.8, 0.8])
        .map(|c| c.clamp(0.0, 1.0));
    let alpha = material.opacity.unwrap_or(1.0).clamp(0.0, 1.0);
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
    Ok(())
}

/// Add the accessors of every face group and return the groups' primitives, with their materials; warns
/// once about the `usemtl` names no MTL file defines.
fn push_primitives(
    doc: &mut Document,
    obj: &parse::Obj,
    materials: &[mtl::Material],
) -> Vec<Value> {
    let mut unknown_materials: Vec<&str> = Vec::new();
    let mut primitives = Vec::new();
    for group in &obj.groups {
        let material = group.material.as_deref().and_then(|name| {
            let found = materials.iter().position(|m| m.name == name);
            if found.is_none() && !unknown_materials.contains(&name) {
                unknown_materials.push(name);
            }
            found
        });
        primitives.push(primitive(doc, obj, group, material));
    }
    if !unknown_materials.is_empty() {
        let names: Vec<String> = unknown_materials.iter().map(|n| format!("{n:?}")).collect();
        doc.warnings.push(format!(
            "usemtl {}: no such material in the MTL files; glTF's default material is used",
            names.join(", ")
        ));
    }
    primitives
}

/// The materials of every `mtllib`, in order. A missing MTL file is a warning (its materials
/// get glTF's default material); one that would leave the folder is refused, as URIs are.
fn read_materials(
    doc: &mut Document,
    mtllibs: &[String],
    options: &LoadOptions,
) -> Result<Vec<mtl::Material>> {
    let mut out = Vec::new();
    for lib in mtllibs {
        // `mtllib` may list several files, or name one with spaces in it: the whole line first.
        let whole = resolve_beside(doc, lib, options, "mtllib")?;
        let files: Vec<(String, PathBuf)> = if whole.is_file() {
            vec![(lib.clone(), whole)]
        } else {
            lib.split_whitespace()
                .map(|name| {
                    Ok((
                        name.to_string(),
                        resolve_beside(doc, name, options, "mtllib")?,
                    ))
                })
                .collect::<Result<_>>()?
        };
        for (name, file) in files {
            if !file.is_file() {
                doc.warnings.push(format!(
                    "mtllib {name}: cannot find {}; its materials get glTF's default material",
                    file.display()
                ));
                continue;
            }
            let bytes = crate::asset::read::read_file(&file)?;
            out.extend(
                mtl::parse(&bytes).map_err(|e| Error::input(&file, format!("bad MTL: {e}")))?,
            );
        }
    }
    Ok(out)
}

/// A file named in the OBJ or its MTL, resolved beside the OBJ (Windows `\` separators and a
/// leading `./` accepted), under the same folder rules as glTF URIs.
fn resolve_beside(
    doc: &Document,
    name: &str,
    options: &LoadOptions,
    what: &str,
) -> Result<PathBuf> {
    let clean = name.replace('\\', "/");
    let clean = clean.trim_start_matches("./");
    match uri::resolve(
        &uri::encode_path(clean),
        &doc.base_dir,
        options.allow_external,
    )
    .map_err(|e| doc.error(format!("{what} {name}: {e}")))?
    {
        uri::Target::File(file) => Ok(file),
        uri::Target::Data { .. } => {
            Err(doc.error(format!("{what} {name}: data URIs are not supported")))
        }
    }
}

/// One group as a glTF primitive: a vertex per distinct (v, vt, vn) corner, in order of first
/// use. A group whose corners mix forms gets every attribute any corner has: missing texture
/// coordinates read as (0, 0), missing normals are the vertex's smoothed face normal.
fn primitive(
    doc: &mut Document,
    obj: &parse::Obj,
    group: &parse::Group,
    material: Option<usize>,
) -> Value {
    let mut ids: HashMap<Corner, u32> = HashMap::new();
    let mut corners: Vec<Corner> = Vec::new();
    let mut indices = Vec::with_capacity(group.triangles.len() * 3);
    for tri in &group.triangles {
        for c in tri {
            let id = *ids.entry(*c).or_insert_with(|| {
                corners.push(*c);
                corners.len() as u32 - 1
            });
            indices.push(id);
        }
    }
    let positions: Vec<[f32; 3]> = corners
        .iter()
        .map(|c| obj.positions[c.v as usize])
        .collect();
    let mut attributes = Map::new();
    attributes.insert("POSITION".into(), json!(doc.push_vec3(&positions, None)));
    if corners.iter().any(|c| c.vn.is_some()) {
        let normals = normals(obj, &corners, &positions, &indices);
        attributes.insert("NORMAL".into(), json!(doc.push_vec3(&normals, None)));
    }
    if corners.iter().any(|c| c.vt.is_some()) {
        // OBJ's v axis points up, glTF's down.
        let uvs: Vec<[f32; 2]> = corners
            .iter()
            .map(|c| {
                c.vt.map_or([0.0, 0.0], |t| {
                    let [u, v] = obj.texcoords[t as usize];
                    [u, 1.0 - v]
                })
            })
            .collect();
        attributes.insert("TEXCOORD_0".into(), json!(doc.push_floats(&uvs, None)));
    }
    if !obj.colors.is_empty() {
        let colors: Vec<[f32; 3]> = corners.iter().map(|c| obj.colors[c.v as usize]).collect();
        attributes.insert("COLOR_0".into(), json!(doc.push_floats(&colors, None)));
    }
    let index_accessor = doc.push_indices(&indices, corners.len(), None);
    let mut primitive = Map::new();
    primitive.insert("attributes".into(), Value::Object(attributes));
    primitive.insert("indices".into(), json!(index_accessor));
    if let Some(material) = material {
        primitive.insert("material".into(), json!(material));
    }
    if !group.name.is_empty() {
        // glTF primitives have no name; keep the OBJ group's where viewers can find it.
        primitive.insert("extras".into(), json!({"name": group.name}));
    }
    Value::Object(primitive)
}

/// Unit normals per vertex: the OBJ's own where the corner has one, else the area-weighted
/// sum of the vertex's face normals (zero-area faces add nothing; +Z when nothing is left).
fn normals(
    obj: &parse::Obj,
    corners: &[Corner],
    positions: &[[f32; 3]],
    indices: &[u32],
) -> Vec<[f32; 3]> {
    let mut sums = vec![Vec3::ZERO; corners.len()];
    if corners.iter().any(|c| c.vn.is_none()) {
        for t in indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from_array(positions[i as usize]));
            let n = (b - a).cross(c - a);
            if n.is_finite() {
                for &i in t {
                    sums[i as usize] += n;
                }
            }
        }
    }
    corners
        .iter()
        .zip(sums)
        .map(|(c, sum)| {
            let n = match c.vn {
                Some(vn) => Vec3::from_array(obj.normals[vn as usize]),
                None => sum,
            };
            n.normalize_or(Vec3::Z).to_array()
        })
        .collect()
}

/// The texture for a `map_Kd` file (one per file). A missing file is a warning: the material
/// keeps its colour, without the texture.
fn texture_for(
    doc: &mut Document,
    images: &mut BTreeMap<PathBuf, usize>,
    map: &str,
    options: &LoadOptions,
) -> Result<Option<usize>> {
    let file = resolve_beside(doc, map, options, "map_Kd")?;
    if !file.is_file() {
        doc.warnings.push(format!(
            "map_Kd {map}: cannot find {}; the material has no texture",
            file.display()
        ));
        return Ok(None);
    }
    if let Some(&texture) = images.get(&file) {
        return Ok(Some(texture));
    }
    // The URI of the file as found, relative to the OBJ's folder.
    let relative = file
        .strip_prefix(&doc.base_dir)
        .map(|p| p.to_string_lossy().replace('\\', "/"))
        .unwrap_or_else(|_| file.to_string_lossy().into_owned());
    let image = doc.push("images", json!({"uri": uri::encode_path(&relative)}));
    doc.images.push(ImageSource::File(file.clone()));
    let texture = doc.push("textures", json!({"source": image}));
    images.insert(file, texture);
    Ok(Some(texture))
}
