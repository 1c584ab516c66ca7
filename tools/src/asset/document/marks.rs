//! How celhull marks what it adds: `"extras": {"celhull": {"role": ...}}` on every object, and the
//! bake record in the root `extras`. `strip` removes exactly what carries a mark.

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};
use std::collections::BTreeMap;

/// The key under which celhull marks what it added (in `extras`).
pub const MARK: &str = "celhull";

/// What an object celhull added is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Role {
    /// A hull primitive (in a body mesh) or a hull mesh (`--hull-as mesh`).
    Hull,
    /// An outline material.
    Outline,
    /// An accessor or buffer view holding hull data.
    HullData,
    /// A node that shows a hull mesh (`--hull-as mesh`).
    HullNode,
    /// An animation channel copied for a hull node.
    HullChannel,
    /// A texture over a derived cutout image.
    CutoutTexture,
    /// A derived cutout image: a body's alpha (grown for cards), in white.
    CutoutImage,
    /// The bake record in the root `extras`.
    Bake,
}

impl Role {
    /// The role's name as written in the file.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Hull => "hull",
            Role::Outline => "outline",
            Role::HullData => "hull-data",
            Role::HullNode => "hull-node",
            Role::HullChannel => "hull-channel",
            Role::CutoutTexture => "cutout-texture",
            Role::CutoutImage => "cutout-image",
            Role::Bake => "bake",
        }
    }
}

/// The celhull marker inside an object's `extras`, if any.
pub fn mark_of(object: &Value) -> Option<&Map<String, Value>> {
    object.get("extras")?.get(MARK)?.as_object()
}

/// The role celhull gave an object it added, if any (`None` also for roles this version does
/// not know).
pub fn role_of(object: &Value) -> Option<Role> {
    Role::deserialize(mark_of(object)?.get("role")?).ok()
}

/// `extras` that mark an object as added by celhull, with its role first and then `fields`.
pub fn mark(role: Role, fields: Map<String, Value>) -> Value {
    // The role first, so that a reader of the JSON sees what the object is at once.
    let mut ordered = Map::new();
    ordered.insert("role".into(), json!(role.as_str()));
    ordered.extend(fields.into_iter().filter(|(k, _)| k != "role"));
    json!({ MARK: Value::Object(ordered) })
}

/// The bake record: what a bake changed outside the objects it marked, so that `strip` can
/// give back the original JSON (in the root `extras`, under [`MARK`], with role `bake`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub struct BakeRecord {
    /// The celhull version that baked the file.
    pub version: String,
    /// The world-space width used.
    pub width: f64,
    /// Extensions the bake added to `extensionsUsed`.
    pub added_extensions_used: Vec<String>,
    /// The length of each buffer before the bake (by buffer index): everything after it is
    /// hull data.
    pub buffer_byte_lengths: BTreeMap<usize, u64>,
    /// Buffers the bake created.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub created_buffers: Vec<usize>,
    /// Whether the bake created the root `extras` (removed again by `strip` when empty).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub created_extras: bool,
    /// Root properties the bake created (`materials`, `bufferViews`, ...), removed by `strip`
    /// when empty again.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub created_properties: Vec<String>,
    /// The digest of the effective options (see [`BakeOptions::digest`](crate::BakeOptions::digest)).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub options_digest: Option<String>,
    /// The cache key: a hash of the input's bytes and of the files it refers to, the options
    /// digest and the celhull version (see [`batch::cache_key`](crate::frontend::batch::cache_key)). A
    /// batch skips an output whose key matches.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cache_key: Option<String>,
    /// The body primitives that got no hull, and why (in mesh and primitive order).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub skipped: Vec<Skipped>,
    /// Where some hull's width is a share of the screen height (MToon's screenCoordinates,
    /// `screenWidth` on the hull): the framing at which it was converted into a world width.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub screen_reference: Option<ScreenReference>,
}

/// The reference framing of screen-space widths: a perspective camera with this vertical
/// field of view, at the distance where the screen height spans `height` scene units at the
/// default scene's centre. A hull whose `screenWidth` is `f` has a world `width` of `f *
/// height`; an engine that draws it `f` of its screen height tall at every distance (as
/// celhull-player does) reproduces the material.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub struct ScreenReference {
    /// Vertical field of view, degrees.
    pub fov_y_degrees: f64,
    /// Scene units the screen height spans at the scene's centre.
    pub height: f64,
}

/// A body primitive a bake gave no hull, and why: what `inspect` and the conformance suite
/// read (`-v` says the same in words).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Skipped {
    /// Its mesh.
    pub mesh: usize,
    /// Its index in the mesh.
    pub primitive: usize,
    /// Why it has no hull.
    pub why: SkipReason,
}

/// Why a body primitive got no hull.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SkipReason {
    /// Its material is alphaMode BLEND (see-through).
    Transparent,
    /// Its material is glass (`KHR_materials_transmission`, `_volume`, `_diffuse_transmission`).
    Glass,
    /// Its material draws its own MToon outline in VRM viewers.
    VrmOutline,
    /// Its material or mesh was excluded (`--exclude-material`, `--exclude-mesh`, a rule).
    Excluded,
    /// Points or lines: no surface.
    Mode,
    /// A MASK material that cuts every texel away: nothing of it is visible.
    Invisible,
    /// No POSITION, no triangles, or every triangle's width factor is 0.
    Empty,
}

impl SkipReason {
    /// The reason's name as written in the file.
    pub fn as_str(self) -> &'static str {
        match self {
            SkipReason::Transparent => "transparent",
            SkipReason::Glass => "glass",
            SkipReason::VrmOutline => "vrm-outline",
            SkipReason::Excluded => "excluded",
            SkipReason::Mode => "mode",
            SkipReason::Invisible => "invisible",
            SkipReason::Empty => "empty",
        }
    }
}

/// Write `cache_key` and `options_digest` into the bake record of `json`, creating a record
/// (that `strip` removes like any) when the bake added nothing.
pub fn stamp(json: &mut Map<String, Value>, cache_key: &str, options_digest: &str) {
    let created_extras = !json.contains_key("extras");
    let extras = json.entry("extras").or_insert_with(|| json!({}));
    let Value::Object(extras) = extras else {
        return; // a non-object `extras` cannot hold a record (the bake warned)
    };
    if !matches!(extras.get(MARK), Some(Value::Object(_))) {
        let record = BakeRecord {
            version: env!("CARGO_PKG_VERSION").into(),
            created_extras,
            ..Default::default()
        };
        if let Some(m) = record.to_mark().get(MARK) {
            extras.insert(MARK.into(), m.clone());
        }
    }
    if let Some(Value::Object(record)) = extras.get_mut(MARK) {
        record.insert("optionsDigest".into(), json!(options_digest));
        record.insert("cacheKey".into(), json!(cache_key));
    }
}

impl BakeRecord {
    /// The record in `json`'s root `extras`, if the file was baked (a malformed record reads
    /// as an empty one: `strip` then falls back to what the marks say).
    pub fn of(json: &Map<String, Value>) -> Option<BakeRecord> {
        let mark = json.get("extras")?.get(MARK)?;
        Some(BakeRecord::deserialize(mark).unwrap_or_default())
    }

    /// The record as the marker stored in the root `extras`.
    pub fn to_mark(&self) -> Value {
        let fields = match serde_json::to_value(self) {
            Ok(Value::Object(fields)) => fields,
            _ => Map::new(),
        };
        mark(Role::Bake, fields)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_record_reads_back_what_it_wrote() {
        let record = BakeRecord {
            version: "1.2.3".into(),
            width: 0.25,
            added_extensions_used: vec!["KHR_materials_unlit".into()],
            buffer_byte_lengths: [(0, 120), (2, 64)].into_iter().collect(),
            created_buffers: vec![3],
            created_extras: true,
            created_properties: vec!["materials".into()],
            options_digest: Some("0123".into()),
            cache_key: Some("abcd".into()),
            skipped: vec![Skipped {
                mesh: 1,
                primitive: 2,
                why: SkipReason::Glass,
            }],
            screen_reference: Some(ScreenReference {
                fov_y_degrees: 40.0,
                height: 2.5,
            }),
        };
        let json: Map<String, Value> = [("extras".to_string(), record.to_mark())]
            .into_iter()
            .collect();
        assert_eq!(BakeRecord::of(&json), Some(record));
        let keys: Vec<&String> = json["extras"][MARK].as_object().unwrap().keys().collect();
        assert_eq!(keys[0], "role");
        assert_eq!(json["extras"][MARK]["bufferByteLengths"]["2"], 64);
        assert_eq!(
            json["extras"][MARK]["skipped"],
            json!([{"mesh": 1, "primitive": 2, "why": "glass"}])
        );
    }

    #[test]
    fn roles_round_trip_and_unknown_roles_are_none() {
        for role in [
            Role::Hull,
            Role::Outline,
            Role::HullData,
            Role::HullNode,
            Role::HullChannel,
            Role::CutoutTexture,
            Role::CutoutImage,
            Role::Bake,
        ] {
            assert_eq!(
                role_of(&json!({"extras": mark(role, Map::new())})),
                Some(role)
            );
        }
        assert_eq!(
            role_of(&json!({"extras": {"celhull": {"role": "later"}}})),
            None
        );
        assert!(mark_of(&json!({"extras": {"celhull": {"role": "later"}}})).is_some());
    }
}
