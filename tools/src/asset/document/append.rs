//! Appending accessors: each `push_*` method writes its values into the append buffer as a new
//! buffer view (4-byte aligned) and adds an accessor over it, returning the accessor's index.

use super::{Document, component};
use serde_json::{Map, Value, json};

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

fn accessor(
    view: usize,
    component_type: u64,
    count: usize,
    kind: &str,
    extras: Option<Value>,
) -> Map<String, Value> {
    let mut a = Map::new();
    a.insert("bufferView".into(), json!(view));
    a.insert("componentType".into(), json!(component_type));
    a.insert("count".into(), json!(count));
    a.insert("type".into(), json!(kind));
    if let Some(extras) = extras {
        a.insert("extras".into(), extras);
    }
    a
}

/// Exact per-component min and max, as JSON numbers.
fn min_max<const N: usize>(values: &[[f32; N]]) -> (Value, Value) {
    let mut lo = [f32::INFINITY; N];
    let mut hi = [f32::NEG_INFINITY; N];
    for v in values {
        for k in 0..N {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    // f32 -> f64 is exact, so the JSON holds exactly the stored values.
    let list = |v: [f32; N]| Value::Array(v.iter().map(|&c| json!(f64::from(c))).collect());
    (list(lo), list(hi))
}

fn type_name(components: usize) -> &'static str {
    match components {
        2 => "VEC2",
        3 => "VEC3",
        4 => "VEC4",
        _ => "SCALAR",
    }
}

impl Document {
    /// Append a float VEC3 accessor with exact min/max (what POSITION requires).
    ///
    /// `extras` marks both the accessor and its buffer view.
    pub fn push_vec3(&mut self, values: &[[f32; 3]], extras: Option<Value>) -> usize {
        let view = self.push_view_with(
            values.len() * 12,
            Some(ARRAY_BUFFER),
            extras.clone(),
            |out| {
                for (dst, c) in out.chunks_exact_mut(4).zip(values.as_flattened()) {
                    dst.copy_from_slice(&c.to_le_bytes());
                }
            },
        );
        let mut a = accessor(view, component::F32, values.len(), "VEC3", extras);
        let (lo, hi) = min_max(values);
        a.insert("min".into(), lo);
        a.insert("max".into(), hi);
        self.push("accessors", Value::Object(a))
    }

    /// Append a float accessor of `N` components per element (SCALAR, VEC2, VEC3 or VEC4).
    pub fn push_floats<const N: usize>(
        &mut self,
        values: &[[f32; N]],
        extras: Option<Value>,
    ) -> usize {
        let view = self.push_view_with(
            values.len() * 4 * N,
            Some(ARRAY_BUFFER),
            extras.clone(),
            |out| {
                for (dst, c) in out.chunks_exact_mut(4).zip(values.as_flattened()) {
                    dst.copy_from_slice(&c.to_le_bytes());
                }
            },
        );
        let a = accessor(view, component::F32, values.len(), type_name(N), extras);
        self.push("accessors", Value::Object(a))
    }

    /// Append an index accessor: unsigned short when every index of `vertex_count` vertices
    /// fits below the restart value, else unsigned int.
    pub fn push_indices(
        &mut self,
        indices: &[u32],
        vertex_count: usize,
        extras: Option<Value>,
    ) -> usize {
        let short = vertex_count <= 65535;
        let (size, component_type) = if short {
            (2, component::U16)
        } else {
            (4, component::U32)
        };
        let view = self.push_view_with(
            indices.len() * size,
            Some(ELEMENT_ARRAY_BUFFER),
            extras.clone(),
            |out| {
                if short {
                    for (dst, &i) in out.chunks_exact_mut(2).zip(indices) {
                        dst.copy_from_slice(&(i as u16).to_le_bytes());
                    }
                } else {
                    for (dst, &i) in out.chunks_exact_mut(4).zip(indices) {
                        dst.copy_from_slice(&i.to_le_bytes());
                    }
                }
            },
        );
        let a = accessor(view, component_type, indices.len(), "SCALAR", extras);
        self.push("accessors", Value::Object(a))
    }

    /// Append a VEC4 accessor of joints or weights in `component_type` (integer weights are
    /// `normalized`: 1.0 becomes the type's maximum).
    pub fn push_vec4(
        &mut self,
        values: &[[f32; 4]],
        component_type: u64,
        normalized: bool,
        extras: Option<Value>,
    ) -> usize {
        let bytes: Vec<u8> = match component_type {
            component::U8 => values
                .iter()
                .flatten()
                .map(|&c| {
                    if normalized {
                        (c * 255.0).round() as u8
                    } else {
                        c as u8
                    }
                })
                .collect(),
            component::U16 => values
                .iter()
                .flatten()
                .flat_map(|&c| {
                    (if normalized {
                        (c * 65535.0).round() as u16
                    } else {
                        c as u16
                    })
                    .to_le_bytes()
                })
                .collect(),
            _ => values
                .iter()
                .flatten()
                .flat_map(|c| c.to_le_bytes())
                .collect(),
        };
        let view = self.push_view(&bytes, Some(ARRAY_BUFFER), extras.clone());
        let mut a = accessor(view, component_type, values.len(), "VEC4", extras);
        if normalized && component_type != component::F32 {
            a.insert("normalized".into(), json!(true));
        }
        self.push("accessors", Value::Object(a))
    }

    /// Append a float MAT4 accessor (column-major, as inverse bind matrices are stored).
    pub fn push_mat4(&mut self, values: &[[f32; 16]], extras: Option<Value>) -> usize {
        let view = self.push_view_with(values.len() * 64, None, extras.clone(), |out| {
            for (dst, c) in out.chunks_exact_mut(4).zip(values.as_flattened()) {
                dst.copy_from_slice(&c.to_le_bytes());
            }
        });
        let a = accessor(view, component::F32, values.len(), "MAT4", extras);
        self.push("accessors", Value::Object(a))
    }

    /// Append keyframe values (an animation sampler's output: translations, rotations,
    /// scales or weights): floats of `N` components in a view with no GPU target, since
    /// animation data is not vertex data.
    pub fn push_keyframe_values<const N: usize>(&mut self, values: &[[f32; N]]) -> usize {
        let view = self.push_view_with(values.len() * 4 * N, None, None, |out| {
            for (dst, c) in out.chunks_exact_mut(4).zip(values.as_flattened()) {
                dst.copy_from_slice(&c.to_le_bytes());
            }
        });
        let a = accessor(view, component::F32, values.len(), type_name(N), None);
        self.push("accessors", Value::Object(a))
    }

    /// Append keyframe times: a float SCALAR accessor with the min and max that an animation
    /// sampler's input requires.
    pub fn push_keyframe_times(&mut self, times: &[f32]) -> usize {
        let scalars: Vec<[f32; 1]> = times.iter().map(|&t| [t]).collect();
        let view = self.push_view_with(times.len() * 4, None, None, |out| {
            for (dst, c) in out.chunks_exact_mut(4).zip(times) {
                dst.copy_from_slice(&c.to_le_bytes());
            }
        });
        let mut a = accessor(view, component::F32, times.len(), "SCALAR", None);
        let (lo, hi) = min_max(&scalars);
        a.insert("min".into(), lo);
        a.insert("max".into(), hi);
        self.push("accessors", Value::Object(a))
    }
}
