//! What `--dry-run -v` shows of a mesh's or a primitive's settings: each value as text and
//! the source that set it.

use super::options::{SetBy, Source};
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
