//! `--simplify-hull` on real files: the sample knot, a dense generated knot and a skinned and a
//! morphing model of the corpus, each baked with and without it. The simplified bake is valid
//! glTF (the Khronos validator), the same bytes for any thread count, has no more hull
//! triangles (the dense knot: at most half its body's), and its hull stays where the line
//! needs it: every point of it (corners, edge midpoints, centroids) within the error of the
//! full hull, and on the knots between 0.75 and 1.25 widths from the body.

mod common;

use common::*;
use glam::Vec3;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

const ERROR: f32 = 0.25;

/// The triangles of every shown mesh of `g` in world space, body primitives (`hull` false) or
/// hull primitives (true). Skinned nodes are left out (their bind pose is not their rest).
fn world_triangles(g: &Gltf, hull: bool) -> Vec<[Vec3; 3]> {
    let worlds = world_matrices(&g.json);
    let mut out = Vec::new();
    for (node, n) in g.json["nodes"].as_array().unwrap().iter().enumerate() {
        let Some(m) = n["mesh"].as_u64().map(|m| m as usize) else {
            continue;
        };
        if n.get("skin").is_some() {
            continue;
        }
        let prims = g.json["meshes"][m]["primitives"].as_array().unwrap();
        for (p, prim) in prims.iter().enumerate() {
            if (role(prim) == Some("hull")) != hull || prim.get("mode").is_some_and(|m| m != 4) {
                continue;
            }
            let positions = g.vec3(prim["attributes"]["POSITION"].as_u64().unwrap() as usize);
            let at = |i: u32| worlds[node].transform_point3(Vec3::from(positions[i as usize]));
            out.extend(g.triangles(m, p).into_iter().map(|t| t.map(at)));
        }
    }
    out
}

/// Triangles binned by the grid cells their bounds touch, for distances up to a cell.
struct Near {
    cell: f32,
    bins: HashMap<[i32; 3], Vec<usize>>,
    tris: Vec<[Vec3; 3]>,
}

impl Near {
    fn new(tris: Vec<[Vec3; 3]>, cell: f32) -> Near {
        let mut bins: HashMap<[i32; 3], Vec<usize>> = HashMap::new();
        let key = |p: Vec3| (p / cell).floor().as_ivec3().to_array();
        for (i, t) in tris.iter().enumerate() {
            let (lo, hi) = (key(t[0].min(t[1]).min(t[2])), key(t[0].max(t[1]).max(t[2])));
            for x in lo[0]..=hi[0] {
                for y in lo[1]..=hi[1] {
                    for z in lo[2]..=hi[2] {
                        bins.entry([x, y, z]).or_default().push(i);
                    }
                }
            }
        }
        Near { cell, bins, tris }
    }

    /// The nearest point to `p` on the triangles, when one is within a cell.
    fn closest(&self, p: Vec3) -> Option<Vec3> {
        let k = (p / self.cell).floor().as_ivec3();
        let mut best = (f32::INFINITY, p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let c = [k.x + dx, k.y + dy, k.z + dz];
                    for &i in self.bins.get(&c).into_iter().flatten() {
                        let [a, b, t] = self.tris[i];
                        let q = closest_on_triangle(p, a, b, t);
                        if (q - p).length() < best.0 {
                            best = ((q - p).length(), q);
                        }
                    }
                }
            }
        }
        (best.0 <= self.cell).then_some(best.1)
    }

    /// The distance from `p` to the nearest triangle, when one is within a cell.
    fn distance(&self, p: Vec3) -> Option<f32> {
        self.closest(p).map(|q| (q - p).length())
    }
}

/// Corners, edge midpoints and centroid of a triangle.
fn samples(t: &[Vec3; 3]) -> [Vec3; 7] {
    let [a, b, c] = *t;
    [
        a,
        b,
        c,
        (a + b) / 2.0,
        (b + c) / 2.0,
        (c + a) / 2.0,
        (a + b + c) / 3.0,
    ]
}

/// Hull triangles of every mesh of a baked file, from its JSON.
fn hull_triangle_count(g: &Gltf) -> usize {
    let mut n = 0;
    for (m, _) in g.json["meshes"].as_array().unwrap().iter().enumerate() {
        for (_, h) in hull_pairs(&g.json, m) {
            n += g.triangles(m, h).len();
        }
    }
    n
}

/// Hull vertex positions of every mesh (as bits), to check that simplification only merges.
fn hull_positions(g: &Gltf) -> HashSet<[u32; 3]> {
    let mut out = HashSet::new();
    for (m, mesh) in g.json["meshes"].as_array().unwrap().iter().enumerate() {
        for (_, h) in hull_pairs(&g.json, m) {
            let a = mesh["primitives"][h]["attributes"]["POSITION"]
                .as_u64()
                .unwrap();
            out.extend(g.vec3(a as usize).into_iter().map(|p| p.map(f32::to_bits)));
        }
    }
    out
}

struct Baked {
    /// Hull triangles without and with simplification.
    triangles: (usize, usize),
    full: Gltf,
    simplified: Gltf,
    width: f32,
}

/// Bake `model` without and with `--simplify-hull` (the latter at 1 and 2 threads: the same
/// bytes), validate both and check what holds for any model; returns both for more checks.
fn bake_both(model: &Path, dir: &Path, extra: &[&str]) -> Baked {
    let name = label(model);
    let out = |tag: &str| dir.join(format!("{name}.{tag}.glb"));
    let (full, _) = bake(model, &out("full"), &[&["-q"], extra].concat());
    let mut simplified = Vec::new();
    for threads in ["1", "2"] {
        let flags = [
            &["-q", "--simplify-hull", "0.25", "--threads", threads],
            extra,
        ]
        .concat();
        bake(model, &out(threads), &flags);
        simplified.push(std::fs::read(out(threads)).unwrap());
    }
    assert!(
        simplified[0] == simplified[1],
        "{name}: --simplify-hull output differs between 1 and 2 threads"
    );
    let files: Vec<PathBuf> = vec![out("full"), out("1")];
    for v in validate(&files) {
        assert_eq!(v.errors, 0, "{}: validator errors {:?}", v.file, v.messages);
    }
    let simplified = read_gltf(&out("1"));
    compared(&name, full, simplified)
}

/// Two bakes of one model, without and with simplification, checked for what holds for any:
/// no hull triangles added, and vertices merged, never moved (every simplified hull position
/// is a full hull's).
fn compared(name: &str, full: Gltf, simplified: Gltf) -> Baked {
    let (before, after) = (hull_triangle_count(&full), hull_triangle_count(&simplified));
    assert!(
        after <= before,
        "{name}: {after} hull triangles simplified, {before} without"
    );
    eprintln!("{name}: {before} -> {after} hull triangles");
    let all = hull_positions(&full);
    assert!(
        hull_positions(&simplified).is_subset(&all),
        "{name}: a simplified hull vertex is not one of the full hull's"
    );
    let width = full
        .json
        .pointer("/extras/celhull/width")
        .and_then(serde_json::Value::as_f64)
        .unwrap() as f32;
    Baked {
        triangles: (before, after),
        full,
        simplified,
        width,
    }
}

/// The worst distance (in widths) of the simplified hull's points from the full hull.
fn worst_from_full(b: &Baked) -> f32 {
    let near = Near::new(world_triangles(&b.full, true), 2.0 * ERROR * b.width);
    let mut worst = 0.0f32;
    for t in world_triangles(&b.simplified, true) {
        for p in samples(&t) {
            let d = near.distance(p).unwrap_or(f32::INFINITY);
            worst = worst.max(d / b.width);
        }
    }
    worst
}

/// Bake `knot` both ways with one width everywhere (the band is then the same for every point)
/// and check the simplified line against the full hull and the body.
fn check_knot(knot: &Path, dir: &Path) -> Baked {
    let b = bake_both(knot, dir, &["--max-width-frac-of-part", "0"]);
    let worst = worst_from_full(&b);
    // meshopt's error, scaled, against the hull's own float noise: a hair over the error.
    assert!(
        worst <= ERROR * 1.05,
        "{}: the simplified hull strays {worst:.3} widths from the full one",
        knot.display()
    );
    // Where strands of the knot pass close to each other, the full hull itself is nearer the
    // other strand's body than one width: the band is checked where the full line is one
    // width (the nearest point of the full hull is), and that must be nearly everywhere.
    let body = Near::new(world_triangles(&b.full, false), 2.0 * b.width);
    let full = Near::new(world_triangles(&b.full, true), 2.0 * ERROR * b.width);
    let widths = |p: Vec3| body.distance(p).unwrap_or(f32::INFINITY) / b.width;
    let (mut lo, mut hi, mut checked, mut all) = (f32::INFINITY, 0.0f32, 0, 0);
    for t in world_triangles(&b.simplified, true) {
        for p in samples(&t) {
            all += 1;
            let Some(q) = full.closest(p) else { continue };
            if (widths(q) - 1.0).abs() > 0.05 {
                continue;
            }
            checked += 1;
            let d = widths(p);
            (lo, hi) = (lo.min(d), hi.max(d));
        }
    }
    assert!(
        checked * 10 >= all * 9,
        "{}: {checked} of {all} points checked",
        knot.display()
    );
    assert!(
        lo >= 1.0 - ERROR && hi <= 1.0 + ERROR,
        "{}: the simplified line runs from {lo:.3} to {hi:.3} widths",
        knot.display()
    );
    b
}

#[test]
fn the_sample_knot_keeps_its_line_in_the_band() {
    // 5,928 triangles around a tube of 38 sides: no two faces merge within a quarter width,
    // so it keeps (nearly) all of them; the checks still hold.
    let dir = tempfile::tempdir().unwrap();
    check_knot(&root().join("assets/knot.glb"), dir.path());
}

#[test]
fn a_dense_knot_halves_its_hull_and_keeps_its_line_in_the_band() {
    let dir = tempfile::tempdir().unwrap();
    let knot = dir.path().join("dense-knot.glb");
    let doc = celhull::frontend::samples::torus_knot_document(200_000, "knot");
    doc.save(&knot, &celhull::SaveOptions::default()).unwrap();
    let b = check_knot(&knot, dir.path());
    let body = world_triangles(&b.full, false).len();
    assert!(
        b.triangles.1 * 2 <= body,
        "{} hull triangles for {body} body triangles",
        b.triangles.1
    );
}

/// A skinned and a morphing model of the corpus. Both are low-poly, skinned or morphed nearly
/// everywhere (kept exact): they keep their hulls; what is checked is that nothing breaks.
#[test]
fn a_skinned_and_a_morphing_model_simplify_within_the_error() {
    let Some(corpus) = corpus() else { return };
    let dir = tempfile::tempdir().unwrap();
    for (model, skinned) in [
        (corpus.join("Fox/Fox.glb"), true),
        (
            corpus.join("MorphPrimitivesTest/MorphPrimitivesTest.gltf"),
            false,
        ),
    ] {
        assert!(model.is_file(), "{} is missing", model.display());
        let b = bake_both(&model, dir.path(), &["--alpha-cutout", "ignore"]);
        // The skin's rest is not its bind pose: checked on the morphing model, where the node
        // transforms place both hulls the same way.
        if !skinned {
            let worst = worst_from_full(&b);
            assert!(
                worst <= ERROR * 1.05,
                "{}: the simplified hull strays {worst:.3} widths from the full one",
                model.display()
            );
        }
    }
}

/// Body triangles of every mesh of a baked file (the primitives that are not hulls).
fn body_triangle_count(g: &Gltf) -> usize {
    let mut n = 0;
    for (m, _) in g.json["meshes"].as_array().unwrap().iter().enumerate() {
        for (b, _) in hull_pairs(&g.json, m) {
            n += g.triangles(m, b).len();
        }
    }
    n
}

/// By default a hull is no bigger than its body (`--hull-budget 1`): a palm scene whose
/// double-sided ground gets two layers and a rim, and a window whose frame's cards get rims,
/// come down to their bodies' triangles, at the budget's error, by merging vertices only;
/// `--hull-budget 0` gives the full hulls back.
#[test]
fn by_default_a_hull_is_no_bigger_than_its_body() {
    let Some(corpus) = corpus() else { return };
    let dir = tempfile::tempdir().unwrap();
    for model in [
        corpus.join("PalmTree/PalmTree.gltf"),
        corpus.join("GlassBrokenWindow/GlassBrokenWindow.glb"),
    ] {
        assert!(model.is_file(), "{} is missing", model.display());
        let name = label(&model);
        let (full_out, budget_out) = (
            dir.path().join(format!("{name}.full.glb")),
            dir.path().join(format!("{name}.budget.glb")),
        );
        let (full, _) = bake(&model, &full_out, &["-q", "--hull-budget", "0"]);
        let (budget, _) = bake(&model, &budget_out, &["-q"]);
        for v in validate(&[full_out.clone(), budget_out.clone()]) {
            assert_eq!(v.errors, 0, "{}: validator errors {:?}", v.file, v.messages);
        }
        let body = body_triangle_count(&budget);
        let (before, after) = (hull_triangle_count(&full), hull_triangle_count(&budget));
        eprintln!("{name}: body {body}, hull {before} without the budget, {after} with it");
        assert!(
            before > body,
            "{name}: its full hull ({before}) is bigger than its body ({body})"
        );
        // Per body primitive, its hulls together are within its triangles, or (a tiny card
        // whose hull is all rim, every vertex locked) exactly what they were without a budget.
        let per_body = |g: &Gltf| {
            let mut out = std::collections::BTreeMap::new();
            for (m, _) in g.json["meshes"].as_array().unwrap().iter().enumerate() {
                for (b, h) in hull_pairs(&g.json, m) {
                    let e = out.entry((m, b)).or_insert((g.triangles(m, b).len(), 0));
                    e.1 += g.triangles(m, h).len();
                }
            }
            out
        };
        let (full_pairs, budget_pairs) = (per_body(&full), per_body(&budget));
        for (key, &(body, hull)) in &budget_pairs {
            assert!(
                hull <= body || full_pairs.get(key) == Some(&(body, hull)),
                "{name}: mesh {} primitive {}: hull {hull} triangles, body {body}",
                key.0,
                key.1
            );
        }
        assert!(after < before, "{name}: the budget took no triangles off");
        let b = compared(&name, full, budget);
        let worst = worst_from_full(&b);
        assert!(
            worst <= ERROR * 1.05,
            "{name}: the budgeted hull strays {worst:.3} widths from the full one"
        );
    }
}
