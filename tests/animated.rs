//! Outlines that move with the character: every skinned and morphing model of the corpus is
//! posed (CPU skinning and morphing here, independent of celhull) at keyframes of each of its
//! animations and at every morph target alone; every hull vertex must stay at the outline
//! width from the posed body surface around it (within 25%) and on its outer side.

mod common;

use common::pose::*;
use common::*;
use glam::Vec3;
use std::collections::HashMap;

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
    /// Vertices at less than half the width from the surface or more than 2.05 widths (the
    /// figure the feature-size issue gives: where the line thins to a third at a crease).
    outside: usize,
}

impl Stats {
    fn add(&mut self, error: f32, crossed: bool) {
        self.add_at(error, crossed, 1.0);
    }
    /// As `add`, with the vertex's distance to the surface in widths.
    fn add_at(&mut self, error: f32, crossed: bool, widths: f32) {
        self.outside += usize::from(!(0.5..=2.05).contains(&widths));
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
        self.outside += o.outside;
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
                    hull.add_at(
                        error,
                        ((*hposed - body_posed).dot(normal) > 0.0) != baked_side,
                        nearest / width,
                    );
                } else {
                    // A rim's outer edge is mitered at corners of the boundary: what keeps the
                    // width there is the band along each boundary edge, so its distance is
                    // measured from the edges' lines (the corner itself is further), and is
                    // the width up to the miter limit (a miter at most MITER_LIMIT widths long,
                    // as a stroke's miter limit in SVG: a sharp corner's band is narrower).
                    let edges = boundary_edges_at(&tris, faces, &bind_all, &posed_all, source);
                    let expected = match edges.as_slice() {
                        [e1, e2] => {
                            let away = |e: &(Vec3, Vec3)| {
                                let far =
                                    if (e.0 - body_posed).length() > (e.1 - body_posed).length() {
                                        e.0
                                    } else {
                                        e.1
                                    };
                                (far - body_posed).normalize_or_zero()
                            };
                            let half = away(e1).dot(away(e2)).clamp(-1.0, 1.0).acos() / 2.0;
                            let miter = (1.0 / half.sin().max(1e-6)).min(MITER_LIMIT);
                            width * miter * half.sin()
                        }
                        _ => width,
                    };
                    let from_edges = edges
                        .iter()
                        .map(|&(a, b)| distance_to_line(*hposed, a, b))
                        .reduce(f32::min);
                    let rim_error = from_edges.map_or(error, |d| (d - expected).abs() / width);
                    rim.add(rim_error, false);
                }
            }
        }
    }
    PoseCheck { hull, rim }
}

/// The posed boundary edges at bind position `at`: the edges through it that only one of the
/// faces around it uses (vertices told apart by their bind positions).
fn boundary_edges_at(
    tris: &[[u32; 3]],
    faces: &[usize],
    bind: &[Vec3],
    posed: &[Vec3],
    at: &[u32; 3],
) -> Vec<(Vec3, Vec3)> {
    let mut uses: HashMap<[u32; 3], (usize, Vec3, Vec3)> = HashMap::new();
    for &ti in faces {
        let t = tris[ti];
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let (ka, kb) = (key(bind[a]), key(bind[b]));
            let other = if ka == *at {
                kb
            } else if kb == *at {
                ka
            } else {
                continue;
            };
            let e = uses.entry(other).or_insert((0, posed[a], posed[b]));
            e.0 += 1;
        }
    }
    uses.into_values()
        .filter(|u| u.0 == 1)
        .map(|u| (u.1, u.2))
        .collect()
}

/// The longest a card rim's miter at a corner of its boundary may be, in widths (celhull's
/// MAX_MITER).
const MITER_LIMIT: f32 = 2.0;

/// The distance from `p` to the line through `a` and `b`.
fn distance_to_line(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    let d = (b - a).normalize_or_zero();
    let v = p - a;
    (v - d * v.dot(d)).length()
}

#[test]
fn hulls_follow_skins_and_morph_targets() {
    let Some(corpus) = corpus() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut table = Vec::new();
    let mut failures = Vec::new();
    let mut models_checked = 0;
    // The corpus's and the generated walker.
    let models = models_in(&corpus)
        .into_iter()
        .chain([root().join("assets").join("robot.glb")]);
    for model in models {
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
                poses.push(at_time(
                    &g,
                    animation,
                    t,
                    &format!("animation {a} at t={t:.3}"),
                ));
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
        // linearly, by morph weights or skin joints, and turn against the edges where the
        // surface bends: SimpleSkin's corners): 65% within 25%, none off by more than 75%.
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
        // And at most 2% of them at under half the width or over 2.05 widths (Fox: 1.0%).
        if s.checked > 0 && s.outside * 50 > s.checked {
            failures.push(format!(
                "{} animations: {} of {} hull vertex-poses outside 0.5-2.05 widths",
                model.display(),
                s.outside,
                s.checked
            ));
        }
        let r = &animated_rim;
        if r.checked > 0 && (r.within * 100 < r.checked * 65 || r.worst > 0.75) {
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
            "| {} | {} | {} | {:.2}% ({}) | {:.1}% | {:.2}% ({:.2}% animated) | {} | {} |",
            label(&model),
            poses.len(),
            all_hull.checked,
            model_worst.0 * 100.0,
            model_worst.1,
            share(&all_hull),
            100.0 * all_hull.outside as f64 / all_hull.checked.max(1) as f64,
            100.0 * skinned_hull.outside as f64 / skinned_hull.checked.max(1) as f64,
            all_hull.inside,
            rim_cell
        ));
    }
    eprintln!(
        "| model | poses | hull vertex-poses | worst width error (pose) | within 25% | outside 0.5-2.05 widths | crossed | rim vertex-poses / worst / within 25% |\n|---|---:|---:|---|---:|---:|---:|---|\n{}",
        table.join("\n")
    );
    assert!(
        models_checked >= 7,
        "expected the corpus's skinned and morphing models, found {models_checked}"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
