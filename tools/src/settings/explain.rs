//! What `--dry-run -v` shows of a mesh's or a primitive's settings: each value as text and
//! the source that set it.

use super::options::{BakeOptions, SetBy, Source};
use serde::Serialize;
use serde_json::Value;

/// Each setting of `options` (a [`MeshOptions`](super::options::MeshOptions) or
/// [`PartOptions`](super::options::PartOptions)) with its value as text and
/// the source that set it, for `--dry-run -v`.
pub fn explain(options: &impl Serialize, set_by: &SetBy) -> Vec<(String, String, String)> {
    // Through text, so that an f32 prints as written (0.004, not its f64 widening).
    let text = serde_json::to_string(options).unwrap_or_default();
    let Ok(Value::Object(map)) = serde_json::from_str(&text) else {
        return Vec::new();
    };
    map.into_iter()
        .filter(|(k, _)| k != "excluded")
        .map(|(k, v)| {
            let text = match &v {
                Value::Null => "none".to_string(),
                Value::String(s) => s.clone(),
                Value::Object(o) if o.len() == 1 => {
                    o.iter().map(|(kind, x)| format!("{x} ({kind})")).collect()
                }
                other => other.to_string(),
            };
            let source = set_by.get(&k).cloned().unwrap_or(Source::Default);
            (k, text, source.to_string())
        })
        .collect()
}

/// The effective options of a file, its meshes and their materials, each with what set it
/// (what `--dry-run -v` prints per file).
pub fn explain_file(options: &BakeOptions, typed: &gltf::Document) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let settings = |out: &mut String, indent: &str, list: Vec<(String, String, String)>| {
        for (key, value, source) in list {
            let _ = writeln!(out, "{indent}{key} = {value}  [{source}]");
        }
    };
    let file = options.for_file();
    let file_keys: Vec<&str> = super::options::FILE_KEYS
        .iter()
        .copied()
        .chain(["width"])
        .collect();
    let all = explain(&file, &options.file_set_by());
    let _ = writeln!(out, "  file");
    settings(
        &mut out,
        "    ",
        all.into_iter()
            .filter(|(k, _, _)| file_keys.contains(&k.as_str()))
            .collect(),
    );
    let quoted = |name: Option<&str>, index: usize| match name {
        Some(n) => format!("{n:?}"),
        None => format!("#{index} (no name)"),
    };
    for mesh in typed.meshes() {
        let m = options.for_mesh(mesh.name());
        let _ = writeln!(out, "  mesh {}", quoted(mesh.name(), mesh.index()));
        if let Some(why) = &m.excluded {
            let _ = writeln!(out, "    no hull: {why}");
            continue;
        }
        settings(&mut out, "    ", explain(&m, &m.set_by));
        let mut seen = std::collections::BTreeSet::new();
        for prim in mesh.primitives() {
            let material = prim.material();
            if !seen.insert(material.index()) {
                continue;
            }
            let label = match material.index() {
                Some(i) => quoted(material.name(), i),
                None => "(default material)".to_string(),
            };
            let p = options.for_part(mesh.name(), material.name());
            let _ = writeln!(out, "    material {label}");
            match &p.excluded {
                Some(why) => {
                    let _ = writeln!(out, "      no hull: {why}");
                }
                None => settings(&mut out, "      ", explain(&p, &p.set_by)),
            }
        }
    }
    out
}
