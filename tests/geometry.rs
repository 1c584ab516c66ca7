//! The hull's geometry: welded (no cracks at hard edges), pushed out by the width in world
//! space, winding reversed.

mod common;

use common::*;
use glam::Vec3;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

fn key(p: [f32; 3]) -> [u32; 3] {
    (Vec3::from_array(p) + Vec3::ZERO)
        .to_array()
        .map(f32::to_bits)
}

/// A triangle by its corners' positions: the set, and the winding relative to sorted order.
type Facet = ([[u32; 3]; 3], bool);

fn facet(k: [[u32; 3]; 3]) -> Facet {
    let m = (0..3).min_by_key(|&i| k[i]).unwrap();
    let (a, b, c) = (k[m], k[(m + 1) % 3], k[(m + 2) % 3]);
    ([a, b.min(c), b.max(c)], b < c)
}

/// Check every hull of `baked` (baked from `model`): one hull vertex per distinct body
/// position, all hull positions distinct, each `width` away in world space (within 3%) from
/// the body surface around its body position, and as many triangles as the body (less
/// degenerate ones, and internal walls: triangles whose turned-over twin is in the mesh too).
fn check_welded(model: &Path, baked: &Gltf, check_width: bool) -> Vec<String> {
    let mut problems = Vec::new();
    let json = &baked.json;
    let world = world_matrices(json);
    let width = json
        .pointer("/extras/celhull/width")
        .and_then(|w| w.as_f64())
        .unwrap() as f32;
    for m in 0..json["meshes"].as_array().map_or(0, |a| a.len()) {
        let Some(node) = first_node_of(json, m) else {
            continue;
        };
        let to_world = world[node];
        // Every body triangle of the mesh, by its corners' positions.
        let mut facets: HashSet<Facet> = HashSet::new();
        for (body, _) in hull_pairs(json, m) {
            let bp = &json["meshes"][m]["primitives"][body];
            let positions = baked.vec3(bp["attributes"]["POSITION"].as_u64().unwrap() as usize);
            for t in baked.triangles(m, body) {
                facets.insert(facet(t.map(|i| key(positions[i as usize]))));
            }
        }
        for (body, hull) in hull_pairs(json, m) {
            let bp = &json["meshes"][m]["primitives"][body];
            let hp = &json["meshes"][m]["primitives"][hull];
            let positions = baked.vec3(bp["attributes"]["POSITION"].as_u64().unwrap() as usize);
            let tris = baked.triangles(m, body);
            let used: HashSet<[u32; 3]> = tris
                .iter()
                .flatten()
                .map(|&i| key(positions[i as usize]))
                .collect();
            let hull_positions =
                baked.vec3(hp["attributes"]["POSITION"].as_u64().unwrap() as usize);
            let distinct: HashSet<[u32; 3]> = hull_positions.iter().map(|p| key(*p)).collect();
            let label = format!("{} mesh {m} primitive {body}", model.display());
            if distinct.len() != hull_positions.len() {
                problems.push(format!(
                    "{label}: {} hull vertices share positions",
                    hull_positions.len() - distinct.len()
                ));
            }
            // A hull vertex on the body itself is the inner edge of a card's rim; a primitive with
            // cards has rims, whose vertex and triangle counts follow its open edges instead.
            let has_rim = hull_positions.iter().any(|h| used.contains(&key(*h)));
            if !has_rim && hull_positions.len() != used.len() {
                problems.push(format!(
                    "{label}: {} hull vertices for {} distinct body positions (a crack)",
                    hull_positions.len(),
                    used.len()
                ));
            }
            let nondegenerate = tris
                .iter()
                .filter(|t| {
                    let k = t.map(|i| key(positions[i as usize]));
                    let (set, up) = facet(k);
                    k[0] != k[1] && k[1] != k[2] && k[0] != k[2] && !facets.contains(&(set, !up))
                })
                .count();
            let hull_tris = baked.triangles(m, hull).len();
            if !has_rim && hull_tris != nondegenerate {
                problems.push(format!(
                    "{label}: hull has {hull_tris} triangles, body {nondegenerate}"
                ));
            }
            let body_world: Vec<Vec3> = positions
                .iter()
                .map(|p| to_world.transform_point3(Vec3::from_array(*p)))
                .collect();
            for h in hull_positions.iter().filter(|h| !used.contains(&key(**h))) {
                let hw = to_world.transform_point3(Vec3::from_array(*h));
                // Its body position: the nearest one; the faces around it are its surface.
                let source = (0..body_world.len())
                    .min_by(|&a, &b| {
                        (body_world[a] - hw)
                            .length()
                            .total_cmp(&(body_world[b] - hw).length())
                    })
                    .unwrap();
                let at = key(positions[source]);
                let nearest = tris
                    .iter()
                    .filter(|t| t.iter().any(|&i| key(positions[i as usize]) == at))
                    .map(|t| {
                        let [a, b, c] = t.map(|i| body_world[i as usize]);
                        (closest_on_triangle(hw, a, b, c) - hw).length()
                    })
                    .fold(f32::INFINITY, f32::min);
                if check_width && (nearest - width).abs() > 0.03 * width {
                    problems.push(format!("{label}: hull vertex {h:?} is {nearest} from the body surface in world space, width {width}"));
                    break;
                }
            }
        }
    }
    problems
}

fn bake_to(model: &Path, dir: &Path, extra: &[&str]) -> Gltf {
    let out = dir.join(format!("{}.glb", label(model)));
    let mut args = vec![
        "bake",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
    ];
    args.extend(extra);
    celhull_ok(&args);
    read_gltf(&out)
}

#[test]
fn hard_edged_models_get_hulls_without_cracks() {
    let mut models: Vec<PathBuf> = vec![
        root().join("assets/robot.glb"),
        root().join("assets/block.obj"),
    ];
    if let Some(c) = corpus() {
        for m in [
            "Box/Box.gltf",
            "BoxTextured/BoxTextured.gltf",
            "KenneyAlien/alien.glb",
            "obj_CornellBox/cornell_box.obj",
            "AnimatedMorphCube/AnimatedMorphCube.gltf",
        ] {
            models.push(c.join(m));
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let mut problems = Vec::new();
    for model in &models {
        // Stretch-free so that every vertex moves by exactly the width (boundaries tilt otherwise).
        let baked = bake_to(model, dir.path(), &["--stretch-edges", "0"]);
        // KenneyAlien has spikes and notches where no offset keeps the width from every face
        // around (the fold length is capped): only its welding is checked.
        let check_width = !model.ends_with("alien.glb");
        problems.extend(check_welded(model, &baked, check_width));
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn split_normals_are_not_what_the_hull_follows() {
    // The robot's boxes have 24 vertices each (3 normals per corner): a hull that followed
    // NORMAL would have 24 vertices per box; a welded one has 8.
    let dir = tempfile::tempdir().unwrap();
    let baked = bake_to(&root().join("assets/robot.glb"), dir.path(), &[]);
    let pairs = hull_pairs(&baked.json, 1);
    let hp = &baked.json["meshes"][1]["primitives"][pairs[0].1];
    let count =
        baked.json["accessors"][hp["attributes"]["POSITION"].as_u64().unwrap() as usize]["count"]
            .as_u64()
            .unwrap();
    assert_eq!(count, 16, "the arm is two boxes: 16 welded corners");
}

#[test]
fn the_collar_seam_is_welded_across_primitives() {
    // The robot's torso (primitive 0) and collar (primitive 1) share four corners. Welded across
    // primitives, each of those corners gets the same hull position in both hull primitives.
    let dir = tempfile::tempdir().unwrap();
    let baked = bake_to(&root().join("assets/robot.glb"), dir.path(), &[]);
    let pairs = hull_pairs(&baked.json, 0);
    let hull_positions = |body: usize| {
        let h = pairs.iter().find(|p| p.0 == body).unwrap().1;
        let hp = &baked.json["meshes"][0]["primitives"][h];
        baked
            .vec3(hp["attributes"]["POSITION"].as_u64().unwrap() as usize)
            .into_iter()
            .map(key)
            .collect::<HashSet<_>>()
    };
    let shared = hull_positions(0).intersection(&hull_positions(1)).count();
    assert_eq!(
        shared, 4,
        "torso and collar hulls must meet at the 4 shared corners"
    );
}

#[test]
fn hull_winding_is_reversed() {
    // A convex box: every body triangle faces away from the centre, every hull triangle towards it.
    let dir = tempfile::tempdir().unwrap();
    let baked = bake_to(&root().join("assets/robot.glb"), dir.path(), &[]);
    let json = &baked.json;
    // The arm's hand box is convex: check the arm mesh's triangles against their own box centre.
    let (body, hull) = hull_pairs(json, 1)[0];
    for (prim, inward) in [(body, false), (hull, true)] {
        let p = &json["meshes"][1]["primitives"][prim];
        let pos = baked.vec3(p["attributes"]["POSITION"].as_u64().unwrap() as usize);
        let tris = baked.triangles(1, prim);
        let mut facing_in = 0;
        assert_eq!(tris.len(), 24);
        for (k, t) in tris.iter().enumerate() {
            let [a, b, c] = t.map(|i| Vec3::from_array(pos[i as usize]));
            // The first 12 triangles are the upper arm, the next 12 the hand (in both).
            let centre_of_box = if k < 12 {
                Vec3::new(0.2, -0.35, 0.0)
            } else {
                Vec3::new(0.2, -0.8, 0.0)
            };
            let n = (b - a).cross(c - a);
            if n.dot((a + b + c) / 3.0 - centre_of_box) < 0.0 {
                facing_in += 1;
            }
        }
        let expected = if inward { tris.len() } else { 0 };
        assert_eq!(
            facing_in,
            expected,
            "primitive {prim}: {facing_in} of {} triangles face inward",
            tris.len()
        );
    }
}

/// A closed box 2 x 2 x 1 (its top face at z = 1) and, in a mesh of its own placed by its
/// node, a single-sided quad 1 x 1 facing up at z = 1 + `above`: a decal when `above` is
/// small.
fn box_with_decal(path: &Path, above: f32) -> PathBuf {
    let mut b = Builder::new();
    let mut pos = Vec::new();
    for i in 0..8 {
        pos.extend([
            if i & 1 == 0 { -1.0 } else { 1.0 },
            if i & 2 == 0 { -1.0 } else { 1.0 },
            if i & 4 == 0 { 0.0 } else { 1.0 },
        ]);
    }
    let faces: Vec<u16> = vec![
        0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6,
        1, 3, 5, 3, 7, 5,
    ];
    let (p, i) = (b.floats(&pos, 3), b.indices(&faces));
    let cube = b.mesh(
        "Box",
        vec![serde_json::json!({"attributes": {"POSITION": p}, "indices": i})],
    );
    let quad = [
        -0.5f32, -0.5, 0.0, 0.5, -0.5, 0.0, 0.5, 0.5, 0.0, -0.5, 0.5, 0.0,
    ];
    let (p, i) = (b.floats(&quad, 3), b.indices(&[0, 1, 2, 0, 2, 3]));
    let decal = b.mesh(
        "Label",
        vec![serde_json::json!({"attributes": {"POSITION": p}, "indices": i})],
    );
    let n0 = b.node(serde_json::json!({"mesh": cube}));
    let n1 = b.node(serde_json::json!({"mesh": decal, "translation": [0.0, 0.0, 1.0 + above]}));
    b.write(path, &[n0, n1])
}

#[test]
fn a_card_lying_on_a_surface_gets_no_rim() {
    let dir = tempfile::tempdir().unwrap();
    let width = 0.05f32;
    // The decal's hull vertices in its own plane (z = 0 in its mesh) beyond the quad: its
    // rim, drawn on the box's top face.
    let rim = |g: &Gltf| -> usize {
        let (_, h) = hull_pairs(&g.json, 1)[0];
        let prim = &g.json["meshes"][1]["primitives"][h];
        g.vec3(prim["attributes"]["POSITION"].as_u64().unwrap() as usize)
            .iter()
            .filter(|p| p[2].abs() < 0.05 * width && (p[0].abs() > 0.5 + width / 2.0))
            .count()
    };
    for (above, decal) in [(0.1 * width, true), (5.0 * width, false)] {
        let model = box_with_decal(&dir.path().join(format!("decal-{above}.gltf")), above);
        let out = dir.path().join(format!("decal-{above}.glb"));
        let (g, stderr) = bake(&model, &out, &["--width", &width.to_string(), "-v"]);
        let noted = stderr.contains("mesh 1: 1 card lies on another surface");
        assert_eq!(noted, decal, "{above} above the box: {stderr}");
        assert_eq!(rim(&g) == 0, decal, "{above} above the box: rim vertices");
        // The box keeps its hull, and the decal its layer behind it.
        assert_eq!(hull_pairs(&g.json, 0).len(), 1);
        assert!(!g.triangles(1, hull_pairs(&g.json, 1)[0].1).is_empty());
    }
}
