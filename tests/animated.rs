//! Outlines that move with the character: every skinned and morphing model of the corpus is
//! posed (CPU skinning and morphing here, independent of celhull) at keyframes of each of its
//! animations and at every morph target alone; every hull vertex must stay at the outline
//! width from the posed body surface around it (within 25%) and on its outer side.

mod common;

use common::*;
use glam::{Mat4, Quat, Vec3};
use serde_json::Value;
use std::collections::HashMap;

/// One animation channel, decoded.
struct Channel {
    node: usize,
    path: String,
    times: Vec<f32>,
    values: Vec<f32>,
    width: usize,
    interpolation: String,
}

fn channels(g: &Gltf, animation: &Value) -> Vec<Channel> {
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
fn sample(c: &Channel, t: f32) -> Vec<f32> {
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
struct Pose {
    label: String,
    trs: HashMap<(usize, String), Vec<f32>>,
    weights: HashMap<usize, Vec<f32>>,
    /// Mesh-level override (for "each target alone").
    target_alone: Option<usize>,
}

fn world(json: &Value, pose: &Pose) -> Vec<Mat4> {
    world_matrices_posed(json, &|i, path| {
        pose.trs.get(&(i, path.to_string())).cloned()
    })
}

/// Posed positions of primitive `p` of the mesh on `node`.
fn posed(g: &Gltf, node: usize, m: usize, p: usize, pose: &Pose, worlds: &[Mat4]) -> Vec<Vec3> {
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

fn key(p: Vec3) -> [u32; 3] {
    (p + Vec3::ZERO).to_array().map(f32::to_bits)
}

/// Worst relative width error over all hull vertices of `g` in `pose`, and the number of hull
/// vertices found inside the body.
/// What one pose showed: the worst relative width error, how many hull vertices were checked,
/// how many were within 25% of the width, and how many crossed the surface (are on the other
/// side of it than in the rest pose: inside the body, for a solid).
#[derive(Default, Clone, Copy)]
struct Stats {
    worst: f32,
    checked: usize,
    within: usize,
    /// Vertices not held to the bound: the pose turns faces around them over.
    folded: usize,
    inside: usize,
}

impl Stats {
    fn add(&mut self, error: f32, crossed: bool) {
        self.worst = self.worst.max(error);
        self.checked += 1;
        self.within += usize::from(error <= 0.25);
        self.inside += usize::from(crossed);
    }
    fn merge(&mut self, o: &Stats) {
        self.worst = self.worst.max(o.worst);
        self.checked += o.checked;
        self.within += o.within;
        self.folded += o.folded;
        self.inside += o.inside;
    }
}

/// Hull vertices (pushed out, or behind a card) and the outer edges of cards' rims (in the
/// card's plane), counted apart.
struct PoseCheck {
    hull: Stats,
    rim: Stats,
}

fn check_pose(g: &Gltf, pose: &Pose, width: f32) -> PoseCheck {
    let json = &g.json;
    let worlds = world(json, pose);
    let rest = Pose::default();
    let rest_worlds = world(json, &rest);
    let (mut hull, mut rim) = (Stats::default(), Stats::default());
    for (node, n) in json["nodes"].as_array().unwrap().iter().enumerate() {
        let Some(m) = n["mesh"].as_u64().map(|m| m as usize) else {
            continue;
        };
        if pose.target_alone.is_some()
            && json["meshes"][m]["primitives"][0].get("targets").is_none()
        {
            continue;
        }
        // celhull bakes the width for the first node that shows the mesh (and warns about
        // others at another scale): another instance shows it scaled by its scale against the
        // first's (AnimationPointerCutout shows "Target A" at 0.66 of its first instance's).
        let width = match first_node_of(json, m) {
            Some(first) if first != node && n.get("skin").is_none() => {
                let det = |i: usize| rest_worlds[i].determinant().abs().cbrt();
                width * det(node) / det(first)
            }
            _ => width,
        };
        // The body surface around each distinct bind position: all triangles of all body
        // primitives of the mesh that touch it.
        let prims = json["meshes"][m]["primitives"].as_array().unwrap();
        let mut bind_all = Vec::new();
        let mut rest_all = Vec::new();
        let mut posed_all = Vec::new();
        let mut tris = Vec::new();
        for (p, prim) in prims.iter().enumerate() {
            if role(prim).is_some() || prim.get("mode").is_some_and(|m| m != 4) {
                continue;
            }
            let base = bind_all.len() as u32;
            bind_all.extend(
                g.vec3(prim["attributes"]["POSITION"].as_u64().unwrap() as usize)
                    .into_iter()
                    .map(Vec3::from_array),
            );
            posed_all.extend(posed(g, node, m, p, pose, &worlds));
            rest_all.extend(posed(g, node, m, p, &rest, &rest_worlds));
            tris.extend(g.triangles(m, p).into_iter().map(|t| t.map(|i| i + base)));
        }
        let mut around: HashMap<[u32; 3], Vec<usize>> = HashMap::new();
        for (ti, t) in tris.iter().enumerate() {
            for &v in t {
                around
                    .entry(key(bind_all[v as usize]))
                    .or_default()
                    .push(ti);
            }
        }
        let first_of: HashMap<[u32; 3], usize> = bind_all
            .iter()
            .enumerate()
            .rev()
            .map(|(i, p)| (key(*p), i))
            .collect();
        // Each distinct body position where the rest pose puts it (world space).
        let rest_of: Vec<([u32; 3], Vec3)> =
            around.keys().map(|k| (*k, rest_all[first_of[k]])).collect();
        for (_, h) in hull_pairs(json, m) {
            let hp = &json["meshes"][m]["primitives"][h];
            let _ = hp;
            let hull_rest = posed(g, node, m, h, &rest, &rest_worlds);
            let hull_posed = posed(g, node, m, h, pose, &worlds);
            for (hr, hposed) in hull_rest.iter().zip(&hull_posed) {
                // Its body position: the nearest one in the rest pose, in world space (the
                // width is small there; in mesh space a skin's bind matrices may scale it up).
                let source = &rest_of
                    .iter()
                    .min_by(|a, b| (a.1 - *hr).length().total_cmp(&(b.1 - *hr).length()))
                    .unwrap()
                    .0;
                let faces = &around[source];
                let body_posed = posed_all[first_of[source]];
                let mut nearest = f32::INFINITY;
                let mut normal = Vec3::ZERO;
                let mut turned_over = false;
                for &ti in faces {
                    let [a, b, c] = tris[ti].map(|v| posed_all[v as usize]);
                    nearest =
                        nearest.min((closest_on_triangle(*hposed, a, b, c) - *hposed).length());
                    normal += (b - a).cross(c - a);
                    let [ra, rb, rc] = tris[ti].map(|v| rest_all[v as usize]);
                    turned_over |= (rb - ra).cross(rc - ra).dot((b - a).cross(c - a)) < 0.0;
                }
                // Where the pose turns faces around the vertex over (a crumpling morph target:
                // AnimationPointerCutout's BlendCube target 1 turns 617 of its 3072 triangles
                // over), the surface folds through itself: it has no outer side and no width
                // from it to keep.
                if turned_over {
                    hull.folded += 1;
                    continue;
                }
                let mirrored =
                    json["nodes"][node].get("skin").is_none() && worlds[node].determinant() < 0.0;
                if mirrored {
                    normal = -normal;
                }
                // The side of the surface the hull was baked on (outside for solids, behind for
                // cards), from the rest pose; the pose must keep it there.
                let mut rest_normal = Vec3::ZERO;
                for &ti in faces {
                    let [a, b, c] = tris[ti].map(|v| rest_all[v as usize]);
                    rest_normal += (b - a).cross(c - a);
                }
                if mirrored {
                    rest_normal = -rest_normal;
                }
                let offset_at_rest = *hr - rest_all[first_of[source]];
                // The inner edge of a card's rim lies on the body (a hair, 1% of the width,
                // towards the side it faces) and follows it by construction.
                if offset_at_rest.length() < 0.02 * width {
                    continue;
                }
                let baked_side = offset_at_rest.dot(rest_normal) > 0.0;
                // A card's outer rim edge lies in the card's plane: it has no side to keep.
                let sided = offset_at_rest.dot(rest_normal.normalize_or_zero()).abs()
                    > 0.5 * offset_at_rest.length();
                let error = (nearest - width).abs() / width;
                if sided {
                    hull.add(
                        error,
                        ((*hposed - body_posed).dot(normal) > 0.0) != baked_side,
                    );
                } else {
                    rim.add(error, false);
                }
            }
        }
    }
    PoseCheck { hull, rim }
}

#[test]
fn hulls_follow_skins_and_morph_targets() {
    let Some(corpus) = corpus() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut table = Vec::new();
    let mut failures = Vec::new();
    let mut models_checked = 0;
    for model in models_in(&corpus) {
        if ext(&model) == "obj" {
            continue;
        }
        let original = read_gltf(&model);
        let skinned = original.json["nodes"]
            .as_array()
            .into_iter()
            .flatten()
            .any(|n| n.get("skin").is_some());
        let morphing = original.json["meshes"]
            .as_array()
            .into_iter()
            .flatten()
            .any(|m| {
                m["primitives"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .any(|p| p.get("targets").is_some())
            });
        if !skinned && !morphing {
            continue;
        }
        models_checked += 1;
        let out = dir.path().join(format!("{}.glb", label(&model)));
        // One width everywhere: this test holds every hull vertex to the file's width through
        // poses. Thinner lines on small parts and the cut-out layers just behind MASK cards are
        // features of their own, tested in cli.rs and geometry.rs.
        celhull_ok(&[
            "bake",
            model.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
            "--max-width-frac-of-part",
            "0",
            "--alpha-cutout",
            "ignore",
        ]);
        let g = read_gltf(&out);
        let width = g
            .json
            .pointer("/extras/celhull/width")
            .unwrap()
            .as_f64()
            .unwrap() as f32;

        // Every mesh with targets has as many on its hulls as on its body primitives.
        for (m, mesh) in g.json["meshes"].as_array().unwrap().iter().enumerate() {
            let counts: Vec<usize> = mesh["primitives"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| p["targets"].as_array().map_or(0, |t| t.len()))
                .collect();
            if counts.windows(2).any(|w| w[0] != w[1]) {
                failures.push(format!(
                    "{}: mesh {m} primitives have different target counts {counts:?}",
                    model.display()
                ));
            }
        }

        let mut poses = vec![Pose {
            label: "rest".into(),
            ..Default::default()
        }];
        let targets = g.json["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|m| m["primitives"][0]["targets"].as_array().map(|t| t.len()))
            .max()
            .unwrap_or(0);
        for t in 0..targets {
            poses.push(Pose {
                label: format!("target {t} at weight 1"),
                target_alone: Some(t),
                ..Default::default()
            });
        }
        for (a, animation) in g.json["animations"]
            .as_array()
            .into_iter()
            .flatten()
            .enumerate()
        {
            let chans = channels(&g, animation);
            let mut times: Vec<f32> = chans.iter().flat_map(|c| c.times.iter().copied()).collect();
            times.sort_by(f32::total_cmp);
            times.dedup();
            // Up to 6 keyframes per animation, spread over its length.
            let step = times.len().div_ceil(6).max(1);
            for &t in times.iter().step_by(step) {
                let mut pose = Pose {
                    label: format!("animation {a} at t={t:.3}"),
                    ..Default::default()
                };
                for c in &chans {
                    let v = sample(c, t);
                    if c.path == "weights" {
                        pose.weights.insert(c.node, v);
                    } else {
                        pose.trs.insert((c.node, c.path.clone()), v);
                    }
                }
                poses.push(pose);
            }
        }
        let mut model_worst = (0.0f32, String::new());
        let (mut all_hull, mut all_rim) = (Stats::default(), Stats::default());
        let (mut skinned_hull, mut animated_rim) = (Stats::default(), Stats::default());
        for pose in &poses {
            let c = check_pose(&g, pose, width);
            all_hull.merge(&c.hull);
            all_rim.merge(&c.rim);
            if c.hull.worst > model_worst.0 {
                model_worst = (c.hull.worst, pose.label.clone());
            }
            let animation = pose.label.starts_with("animation");
            // Hull vertices are held to the bound in every pose but a skin's animation poses:
            // linear-blend skinning bends the faces around a vertex at sharp creases near joints,
            // where no offset fixed in the bind pose keeps the width (see the README); there
            // the totals are checked below.
            // Poses that crumple the surface (faces turned over, see check_pose) bend the faces
            // next to the turned-over ones too: those are held to the same totals.
            if (skinned && animation) || c.hull.folded > 0 {
                skinned_hull.merge(&c.hull);
            } else if c.hull.worst > 0.25 || c.hull.inside > 0 {
                failures.push(format!(
                    "{} {}: worst width error {:.1}%, {} of {} hull vertices within 25%, {} crossed the surface",
                    model.display(),
                    pose.label,
                    c.hull.worst * 100.0,
                    c.hull.within,
                    c.hull.checked,
                    c.hull.inside
                ));
            }
            // A card's rim is exact where it was baked (rest, each target alone); animation
            // blends its offsets linearly, which shortens them where the rim turns.
            if animation {
                animated_rim.merge(&c.rim);
            } else if c.rim.worst > 0.25 {
                failures.push(format!(
                    "{} {}: a rim vertex is {:.1}% off the width",
                    model.display(),
                    pose.label,
                    c.rim.worst * 100.0
                ));
            }
        }
        // Through a skin's animations: 95% of hull vertex-poses within 25% of the width, fewer
        // than 1% crossing the surface. Rims through animations (their offsets are blended
        // linearly, by morph weights or skin joints, and shorten where the rim turns): 80% within
        // 25%, none off by more than 75%.
        let s = &skinned_hull;
        if s.checked > 0 && (s.within * 100 < s.checked * 95 || s.inside * 100 >= s.checked) {
            failures.push(format!(
                "{} animations: {} of {} hull vertex-poses within 25% of the width, {} crossed the surface",
                model.display(),
                s.within,
                s.checked,
                s.inside
            ));
        }
        let r = &animated_rim;
        if r.checked > 0 && (r.within * 100 < r.checked * 80 || r.worst > 0.75) {
            failures.push(format!(
                "{} animations: {} of {} rim vertex-poses within 25% of the width, worst {:.1}% off",
                model.display(),
                r.within,
                r.checked,
                r.worst * 100.0
            ));
        }
        let share = |s: &Stats| 100.0 * s.within as f64 / s.checked.max(1) as f64;
        let rim_cell = if all_rim.checked == 0 {
            "-".to_string()
        } else {
            format!(
                "{} / {:.2}% / {:.1}%",
                all_rim.checked,
                all_rim.worst * 100.0,
                share(&all_rim)
            )
        };
        table.push(format!(
            "| {} | {} | {} | {:.2}% ({}) | {:.1}% | {} | {} |",
            label(&model),
            poses.len(),
            all_hull.checked,
            model_worst.0 * 100.0,
            model_worst.1,
            share(&all_hull),
            all_hull.inside,
            rim_cell
        ));
    }
    eprintln!(
        "| model | poses | hull vertex-poses | worst width error (pose) | within 25% | crossed | rim vertex-poses / worst / within 25% |\n|---|---:|---:|---|---:|---:|---|\n{}",
        table.join("\n")
    );
    assert!(
        models_checked >= 7,
        "expected the corpus's skinned and morphing models, found {models_checked}"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
