//! VRM avatars (a GLB with the `VRM` extension, 0.x, or `VRMC_vrm`, 1.0): what celhull needs
//! to know of them. Their extensions are kept as JSON like any other (and renumbered by
//! `refs` if `strip` ever moves an object they point at); the one thing that changes a bake is
//! MToon's own outline, which VRM viewers draw for the materials that turn it on.

use crate::asset::document::Document;
use serde_json::Value;

/// Whether the document is a VRM avatar (0.x or 1.0).
pub fn is_vrm(doc: &Document) -> bool {
    doc.json
        .get("extensions")
        .is_some_and(|e| e.get("VRMC_vrm").is_some() || e.get("VRM").is_some())
}

/// If material `m` has MToon's own outline on, which setting says so (for `-v`): VRM 1.0's
/// `VRMC_materials_mtoon.outlineWidthMode` other than `none`, or VRM 0.x's
/// `_OutlineWidthMode` other than 0 in the material's `materialProperties` entry (matched by
/// name, as UniVRM does, else by index).
pub fn own_outline(doc: &Document, m: usize) -> Option<String> {
    let material = doc.array("materials").get(m)?;
    if let Some(mode) = material
        .pointer("/extensions/VRMC_materials_mtoon/outlineWidthMode")
        .and_then(Value::as_str)
        && mode != "none"
    {
        return Some(format!("VRMC_materials_mtoon outlineWidthMode {mode:?}"));
    }
    let properties = doc
        .json
        .get("extensions")?
        .pointer("/VRM/materialProperties")?
        .as_array()?;
    let name = material.get("name").and_then(Value::as_str);
    let entry = properties
        .iter()
        .find(|p| name.is_some() && p.get("name").and_then(Value::as_str) == name)
        .or_else(|| properties.get(m))?;
    let mode = entry
        .pointer("/floatProperties/_OutlineWidthMode")
        .and_then(Value::as_f64)?;
    (mode != 0.0).then(|| format!("VRM materialProperties _OutlineWidthMode {mode}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;
    use std::path::Path;

    fn doc(json: Value) -> Document {
        let mut d = Document::new(Path::new("a.vrm"), "test");
        if let Value::Object(map) = json {
            d.json.extend(map);
        }
        d
    }

    #[test]
    fn mtoon_outlines_of_both_versions() {
        let d = doc(json!({
            "materials": [
                {"name": "Skin", "extensions": {"VRMC_materials_mtoon": {"outlineWidthMode": "worldCoordinates"}}},
                {"name": "Eye", "extensions": {"VRMC_materials_mtoon": {"outlineWidthMode": "none"}}},
                {"name": "Hair"},
                {"name": "Cloth"}
            ],
            "extensions": {"VRM": {"materialProperties": [
                {"name": "Cloth", "floatProperties": {"_OutlineWidthMode": 1}},
                {"name": "Hair", "floatProperties": {"_OutlineWidthMode": 0}}
            ]}}
        }));
        assert!(is_vrm(&d));
        assert!(own_outline(&d, 0).unwrap().contains("worldCoordinates"));
        assert_eq!(own_outline(&d, 1), None);
        assert_eq!(own_outline(&d, 2), None, "matched by name, not by index");
        assert!(own_outline(&d, 3).unwrap().contains("_OutlineWidthMode 1"));
    }
}
