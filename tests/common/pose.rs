//! CPU posing, independent of celhull and of the player: animation channels sampled as the glTF
//! spec says, node matrices, morph targets and linear-blend skinning of a primitive's vertices.

use super::gltf::{Gltf, world_matrices_posed};
use glam::{Mat4, Quat, Vec3};
use serde_json::Value;
use std::collections::HashMap;

/// One animation channel, decoded.
pub struct Channel {
    pub node: usize,
    pub path: String,
    pub times: Vec<f32>,
    pub values: Vec<f32>,
    pub width: usize,
    pub interpolation: String,
}

pub fn channels(g: &Gltf, animation: &Value) -> Vec<Channel> {
    let samplers = animation["samplers"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    animation["channels"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|c| {
            let node = c.pointer("/target/node")?.as_u64()? as usize;
            let path = c.pointer("/target/path")?.as_str()?.to_string();
            let s = &samplers[c["sampler"].as_u64()? as usize];
            let times = g.floats(s["input"].as_u64()? as usize, 1);
            let out = s["output"].as_u64()? as usize;
            let n = match g.json["accessors"][out]["type"].as_str()? {
                "VEC3" => 3,
                "VEC4" => 4,
                _ => 1,
            };
            let values = g.floats(out, n);
            let interpolation = s["interpolation"].as_str().unwrap_or("LINEAR").to_string();
            let keys = if interpolation == "CUBICSPLINE" {
                3 * times.len()
            } else {
                times.len()
            };
            let width = values.len() / keys.max(1);
            Some(Channel {
                node,
                path,
                times,
                values,
                width,
                interpolation,
            })
        })
        .collect()
}

/// The channel's value at time `t`.
pub fn sample(c: &Channel, t: f32) -> Vec<f32> {
    let w = c.width;
    let key = |i: usize| -> &[f32] {
        if c.interpolation == "CUBICSPLINE" {
            &c.values[(3 * i + 1) * w..(3 * i + 2) * w]
        } else {
            &c.values[i * w..(i + 1) * w]
        }
    };
    let n = c.times.len();
    if t <= c.times[0] || n == 1 {
        return key(0).to_vec();
    }
    if t >= c.times[n - 1] {
        return key(n - 1).to_vec();
    }
    let i = c.times.partition_point(|&x| x <= t) - 1;
    let (t0, t1) = (c.times[i], c.times[i + 1]);
    let u = (t - t0) / (t1 - t0);
    match c.interpolation.as_str() {
        "STEP" => key(i).to_vec(),
        "CUBICSPLINE" => {
            let d = t1 - t0;
            let (a, b) = (key(i), key(i + 1));
            let out_tangent = &c.values[(3 * i + 2) * w..(3 * i + 3) * w];
            let in_tangent = &c.values[(3 * (i + 1)) * w..(3 * (i + 1) + 1) * w];
            let (u2, u3) = (u * u, u * u * u);
            let v: Vec<f32> = (0..w)
                .map(|k| {
                    (2.0 * u3 - 3.0 * u2 + 1.0) * a[k]
                        + (u3 - 2.0 * u2 + u) * d * out_tangent[k]
                        + (-2.0 * u3 + 3.0 * u2) * b[k]
                        + (u3 - u2) * d * in_tangent[k]
                })
                .collect();
            if c.path == "rotation" {
                Quat::from_slice(&v).normalize().to_array().to_vec()
            } else {
                v
            }
        }
        _ if c.path == "rotation" => Quat::from_slice(key(i))
            .slerp(Quat::from_slice(key(i + 1)), u)
            .to_array()
            .to_vec(),
        _ => key(i)
            .iter()
            .zip(key(i + 1))
            .map(|(a, b)| a + (b - a) * u)
            .collect(),
    }
}

/// A pose: per node TRS overrides and morph weights.
#[derive(Clone, Default)]
pub struct Pose {
    pub label: String,
    pub trs: HashMap<(usize, String), Vec<f32>>,
    pub weights: HashMap<usize, Vec<f32>>,
    /// Mesh-level override (for "each target alone").
    pub target_alone: Option<usize>,
}

pub fn world(json: &Value, pose: &Pose) -> Vec<Mat4> {
    world_matrices_posed(json, &|i, path| {
        pose.trs.get(&(i, path.to_string())).cloned()
    })
}

/// Posed positions of primitive `p` of the mesh on `node`.
pub fn posed(g: &Gltf, node: usize, m: usize, p: usize, pose: &Pose, worlds: &[Mat4]) -> Vec<Vec3> {
    let json = &g.json;
    let prim = &json["meshes"][m]["primitives"][p];
    let mut pos: Vec<Vec3> = g
        .vec3(prim["attributes"]["POSITION"].as_u64().unwrap() as usize)
        .into_iter()
        .map(Vec3::from_array)
        .collect();
    let targets = prim["targets"].as_array().cloned().unwrap_or_default();
    let weights: Vec<f32> = match pose.target_alone {
        Some(t) => (0..targets.len())
            .map(|k| if k == t { 1.0 } else { 0.0 })
            .collect(),
        None => pose
            .weights
            .get(&node)
            .cloned()
            .or_else(|| {
                json["nodes"][node]["weights"]
                    .as_array()
                    .or(json["meshes"][m]["weights"].as_array())
                    .map(|w| w.iter().map(|x| x.as_f64().unwrap() as f32).collect())
            })
            .unwrap_or_else(|| vec![0.0; targets.len()]),
    };
    for (t, target) in targets.iter().enumerate() {
        let w = weights.get(t).copied().unwrap_or(0.0);
        if w == 0.0 {
            continue;
        }
        if let Some(acc) = target["POSITION"].as_u64() {
            for (p, d) in pos.iter_mut().zip(g.vec3(acc as usize)) {
                *p += Vec3::from_array(d) * w;
            }
        }
    }
    if let Some(skin) = json["nodes"][node]["skin"].as_u64() {
        let skin = &json["skins"][skin as usize];
        let joints: Vec<usize> = skin["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_u64().unwrap() as usize)
            .collect();
        let ibm: Vec<Mat4> = match skin["inverseBindMatrices"].as_u64() {
            Some(a) => g
                .floats(a as usize, 16)
                .chunks(16)
                .map(Mat4::from_cols_slice)
                .collect(),
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        let jm: Vec<Mat4> = joints
            .iter()
            .zip(&ibm)
            .map(|(j, b)| worlds[*j] * *b)
            .collect();
        let mut sets = Vec::new();
        for set in 0.. {
            let (Some(j), Some(w)) = (
                prim["attributes"][format!("JOINTS_{set}")].as_u64(),
                prim["attributes"][format!("WEIGHTS_{set}")].as_u64(),
            ) else {
                break;
            };
            sets.push((g.floats(j as usize, 4), g.floats(w as usize, 4)));
        }
        pos.iter()
            .enumerate()
            .map(|(v, p)| {
                let mut m = Mat4::ZERO;
                for (j, w) in &sets {
                    for k in 0..4 {
                        m += jm[j[4 * v + k] as usize] * w[4 * v + k];
                    }
                }
                m.transform_point3(*p)
            })
            .collect()
    } else {
        pos.iter()
            .map(|p| worlds[node].transform_point3(*p))
            .collect()
    }
}

/// The pose of `animation` (its JSON) at time `t`: every channel sampled.
pub fn at_time(g: &Gltf, animation: &Value, t: f32, label: &str) -> Pose {
    let mut pose = Pose {
        label: label.to_string(),
        ..Default::default()
    };
    for c in &channels(g, animation) {
        let v = sample(c, t);
        if c.path == "weights" {
            pose.weights.insert(c.node, v);
        } else {
            pose.trs.insert((c.node, c.path.clone()), v);
        }
    }
    pose
}
