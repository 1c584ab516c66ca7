//! Real-art cases: alpha cutouts (MASK bodies and cards), glass, small parts, and open shells
//! that are not cards, on the generated assets and on files built here.

mod common;

use common::*;
use glam::Vec3;
use serde_json::{Value, json};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn asset(name: &str) -> PathBuf {
    root().join("assets").join(name)
}

fn hulls(g: &Gltf) -> Vec<(usize, usize)> {
    (0..g.json["meshes"].as_array().map_or(0, |m| m.len()))
        .flat_map(|m| hull_pairs(&g.json, m).into_iter().map(move |(_, h)| (m, h)))
        .collect()
}

/// An RGBA PNG of `n` x `n` texels whose alpha is a disk of radius `r` texels in the middle.
fn disk_png(n: u32, r: f32) -> Vec<u8> {
    let mut rgba = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let d = ((x as f32 + 0.5 - n as f32 / 2.0).powi(2)
                + (y as f32 + 0.5 - n as f32 / 2.0).powi(2))
            .sqrt();
            rgba.extend([40, 160, 60, if d <= r { 255 } else { 0 }]);
        }
    }
    rgba_png(&rgba, n)
}

/// An n x n RGBA image as PNG bytes.
fn rgba_png(rgba: &[u8], n: u32) -> Vec<u8> {
    let mut out = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut out),
        rgba,
        n,
        n,
        image::ExtendedColorType::Rgba8,
    )
    .unwrap();
    out
}

/// `meshes` unit quads (each its own mesh and node, side by side) with one MASK material whose
/// texture reads TEXCOORD_1 through a KHR_texture_transform.
fn mask_quads(dir: &Path, meshes: usize) -> PathBuf {
    std::fs::write(dir.join("leaf.png"), disk_png(32, 10.0)).unwrap();
    let mut b = Builder::new();
    b.json["images"] = json!([{"uri": "leaf.png"}]);
    b.json["samplers"] = json!([{"wrapS": 33071, "wrapT": 33071}]);
    b.json["textures"] = json!([{"sampler": 0, "source": 0}]);
    b.json["extensionsUsed"] = json!(["KHR_texture_transform"]);
    let mat = b.material(json!({
        "name": "leaf", "alphaMode": "MASK", "alphaCutoff": 0.3, "doubleSided": true,
        "pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 0.8], "baseColorTexture": {
            "index": 0, "texCoord": 1,
            "extensions": {"KHR_texture_transform": {"offset": [0.0, 0.0], "scale": [1.0, 1.0], "texCoord": 1}}}}
    }));
    let pos = b.floats(
        &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0],
        3,
    );
    let uv0 = b.floats(&[0.0; 8], 2);
    let uv1 = b.floats(&[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0], 2);
    let idx = b.indices(&[0, 1, 2, 0, 2, 3]);
    let nodes: Vec<usize> = (0..meshes)
        .map(|k| {
            let mesh = b.mesh(
                &format!("quad {k}"),
                vec![json!({"attributes": {"POSITION": pos, "TEXCOORD_0": uv0, "TEXCOORD_1": uv1}, "indices": idx, "material": mat})],
            );
            b.node(json!({"mesh": mesh, "translation": [2.0 * k as f32, 0.0, 0.0]}))
        })
        .collect();
    b.write(&dir.join("quads.gltf"), &nodes)
}

#[test]
fn a_cutout_hull_is_mask_with_the_bodys_texture_info_and_uv_set() {
    let dir = tempfile::tempdir().unwrap();
    let input = mask_quads(dir.path(), 1);
    let (g, _) = bake(&input, &dir.path().join("out.glb"), &["-v"]);
    let (m, h) = hulls(&g)[0];
    let prim = &g.json["meshes"][m]["primitives"][h];
    let material = &g.json["materials"][prim["material"].as_u64().unwrap() as usize];
    assert_eq!(material["alphaMode"], "MASK");
    // A card's mask is grown and binary: cut at 0.5, alpha factor 1.
    assert_eq!(material["alphaCutoff"], 0.5);
    assert_eq!(material["pbrMetallicRoughness"]["baseColorFactor"][3], 1.0);
    let info = &material["pbrMetallicRoughness"]["baseColorTexture"];
    let body = &g.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"];
    // The body's textureInfo as it is, but for the index of the derived mask.
    for key in ["texCoord", "extensions"] {
        assert_eq!(info[key], body[key], "{key}");
    }
    let texture = &g.json["textures"][info["index"].as_u64().unwrap() as usize];
    assert_eq!(role(texture), Some("cutout-texture"));
    assert_eq!(texture["sampler"], 0, "the body's sampler");
    let image = &g.json["images"][texture["source"].as_u64().unwrap() as usize];
    assert_eq!(role(image), Some("cutout-image"));
    assert_eq!(image["mimeType"], "image/png");
    // TEXCOORD_0 and _1 (contiguous sets), as many as the hull's positions.
    let count = |a: &str| {
        g.json["accessors"][prim["attributes"][a].as_u64().unwrap() as usize]["count"].clone()
    };
    assert_eq!(count("TEXCOORD_0"), count("POSITION"));
    assert_eq!(count("TEXCOORD_1"), count("POSITION"));
    // --alpha-cutout ignore: an opaque hull, no image.
    let (g, _) = bake(
        &input,
        &dir.path().join("opaque.glb"),
        &["--alpha-cutout", "ignore"],
    );
    let (m, h) = hulls(&g)[0];
    let material = &g.json["materials"][g.json["meshes"][m]["primitives"][h]["material"]
        .as_u64()
        .unwrap() as usize];
    assert!(material.get("alphaMode").is_none());
    assert_eq!(g.json["images"].as_array().unwrap().len(), 1);
}

#[test]
fn a_black_solid_keeps_the_bodys_cutoff_and_alpha_when_the_image_cannot_be_decoded() {
    // A KTX2-like image celhull cannot decode: the hull uses the body's own texture.
    let dir = tempfile::tempdir().unwrap();
    let input = mask_quads(dir.path(), 1);
    std::fs::write(
        dir.path().join("leaf.png"),
        b"\xABKTX 20\xBB\r\n\x1A\nnot really",
    )
    .unwrap();
    let (g, stderr) = bake(&input, &dir.path().join("out.glb"), &["-v"]);
    assert!(stderr.contains("cannot be decoded"), "{stderr}");
    let (m, h) = hulls(&g)[0];
    let material = &g.json["materials"][g.json["meshes"][m]["primitives"][h]["material"]
        .as_u64()
        .unwrap() as usize];
    assert_eq!(material["alphaMode"], "MASK");
    assert_eq!(material["alphaCutoff"], 0.3);
    assert_eq!(material["pbrMetallicRoughness"]["baseColorFactor"][3], 0.8);
    assert_eq!(
        material["pbrMetallicRoughness"]["baseColorTexture"],
        g.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]
    );
    assert_eq!(
        g.json["images"].as_array().unwrap().len(),
        1,
        "no image added"
    );
}

#[test]
fn derived_images_are_shared_and_strip_removes_them() {
    let dir = tempfile::tempdir().unwrap();
    let input = mask_quads(dir.path(), 3);
    let (g, _) = bake(&input, &dir.path().join("out.glb"), &["-v"]);
    assert_eq!(hulls(&g).len(), 3);
    let derived: Vec<&Value> = g.json["images"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|i| role(i) == Some("cutout-image"))
        .collect();
    assert_eq!(derived.len(), 1, "three equal cards share one grown mask");
    let out = dir.path().join("out.glb");
    let stripped = dir.path().join("stripped.gltf");
    celhull_ok(&[
        "strip",
        out.to_str().unwrap(),
        "-o",
        stripped.to_str().unwrap(),
    ]);
    let s = read_gltf(&stripped);
    assert_eq!(s.json["images"].as_array().unwrap().len(), 1);
    assert_eq!(s.json["textures"].as_array().unwrap().len(), 1);
    assert!(
        s.json["materials"]
            .as_array()
            .unwrap()
            .iter()
            .all(|m| role(m).is_none())
    );
}

/// Edges of a triangle soup by exact endpoint positions, with how many triangles use each.
fn position_edges(pos: &[Vec3], tris: &[[u32; 3]]) -> HashMap<([u32; 3], [u32; 3]), usize> {
    let key = |p: Vec3| p.to_array().map(f32::to_bits);
    let mut edges = HashMap::new();
    for t in tris {
        let [a, b, c] = t.map(|i| pos[i as usize]);
        if (b - a).cross(c - a).length() == 0.0 {
            continue;
        }
        for (p, q) in [(a, b), (b, c), (c, a)] {
            let (p, q) = (key(p), key(q));
            *edges
                .entry(if p < q { (p, q) } else { (q, p) })
                .or_insert(0) += 1;
        }
    }
    edges
}

#[test]
fn uv_splits_open_no_crack() {
    // The banded sphere's UVs split at its seam and poles; its hull carries them, so its
    // vertices split too, but every split copy of a vertex has the same offset: the hull,
    // compared by positions, is as closed as the sphere.
    let dir = tempfile::tempdir().unwrap();
    let (g, _) = bake(
        &asset("cutout-sphere.glb"),
        &dir.path().join("out.glb"),
        &[],
    );
    let (m, h) = hulls(&g)[0];
    let prim = &g.json["meshes"][m]["primitives"][h];
    let pos: Vec<Vec3> = g
        .vec3(prim["attributes"]["POSITION"].as_u64().unwrap() as usize)
        .into_iter()
        .map(Vec3::from_array)
        .collect();
    let distinct: std::collections::HashSet<[u32; 3]> =
        pos.iter().map(|p| p.to_array().map(f32::to_bits)).collect();
    assert!(
        pos.len() > distinct.len(),
        "UV seams split hull vertices ({} of {})",
        pos.len(),
        distinct.len()
    );
    let open = position_edges(&pos, &g.triangles(m, h))
        .values()
        .filter(|&&n| n % 2 == 1)
        .count();
    assert_eq!(
        open, 0,
        "hull edges used by an odd number of triangles (cracks)"
    );
}

#[test]
fn glass_gets_no_hull_unless_asked() {
    let dir = tempfile::tempdir().unwrap();
    let (g, stderr) = bake(&asset("glass-cup.glb"), &dir.path().join("a.glb"), &["-v"]);
    assert_eq!(hulls(&g).len(), 1, "the saucer only");
    assert!(
        stderr.contains("see-through glass (KHR_materials_transmission)"),
        "{stderr}"
    );
    let (g, _) = bake(
        &asset("glass-cup.glb"),
        &dir.path().join("b.glb"),
        &["--include-transparent"],
    );
    assert_eq!(hulls(&g).len(), 2);
}

#[test]
fn small_parts_get_a_thinner_line() {
    let dir = tempfile::tempdir().unwrap();
    let input = asset("small-parts.glb");
    let (g, stderr) = bake(
        &input,
        &dir.path().join("a.glb"),
        &["--width-frac", "0.015", "-v"],
    );
    assert!(stderr.contains("26 of its 28 parts are small"), "{stderr}");
    let width = g.json["extras"]["celhull"]["width"].as_f64().unwrap();
    let ranges: Vec<Option<Value>> = hulls(&g)
        .iter()
        .map(|&(m, h)| {
            g.json["meshes"][m]["primitives"][h]
                .pointer("/extras/celhull/widthRange")
                .cloned()
        })
        .collect();
    // The base keeps the width; the rails (0.06-0.1 thick) and frames get at most half of theirs
    // (measured across by three chords 60 degrees apart: up to 1.16 times a bar's width).
    assert!(ranges[0].is_none());
    for r in &ranges[1..] {
        let r = r.as_ref().expect("a thinned part has a width range");
        let hi = r[1].as_f64().unwrap();
        assert!(hi <= 0.5 * 0.1 * 1.16 && hi < width, "{r}");
    }
    // The width range is what inspect shows; 0 turns the limit off.
    let out = dir.path().join("a.glb");
    let shown = std::process::Command::new(env!("CARGO_BIN_EXE_celhull"))
        .args(["inspect", out.to_str().unwrap()])
        .output()
        .unwrap();
    let shown = String::from_utf8_lossy(&shown.stdout);
    assert!(shown.contains("small parts or width factors"), "{shown}");
    let (g, _) = bake(
        &input,
        &dir.path().join("b.glb"),
        &["--width-frac", "0.015", "--max-width-frac-of-part", "0"],
    );
    assert!(hulls(&g).iter().all(|&(m, h)| {
        g.json["meshes"][m]["primitives"][h]
            .pointer("/extras/celhull/widthRange")
            .is_none()
    }));
}

#[test]
fn an_open_lid_is_a_solid_and_a_leaf_is_a_card() {
    let dir = tempfile::tempdir().unwrap();
    let (_, stderr) = bake(
        &asset("lid-in-bowl.glb"),
        &dir.path().join("lid.glb"),
        &["-v"],
    );
    assert!(
        stderr.contains("mesh 1: 40 vertices on open boundaries"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("belong to cards"),
        "the lid is no card: {stderr}"
    );
    let (_, stderr) = bake(
        &asset("leaf-card.glb"),
        &dir.path().join("leaf.glb"),
        &["-v"],
    );
    assert!(stderr.contains("belong to cards"), "{stderr}");
    let out = dir.path().join("leaf.glb");
    let shown = std::process::Command::new(env!("CARGO_BIN_EXE_celhull"))
        .args(["inspect", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&shown.stdout).contains("follows the alpha cutout of material 0")
    );
}

/// An RGBA PNG of `n` x `n` texels, kept everywhere but for one-texel holes every third texel
/// (a perforated sheet: what it shows is 4 texels wide on average, twice its area over its
/// contour, though most of it is solid).
fn perforated_png(n: u32) -> Vec<u8> {
    let mut rgba = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let hole = x % 3 == 1 && y % 3 == 1;
            rgba.extend([230, 230, 230, if hole { 0 } else { 255 }]);
        }
    }
    rgba_png(&rgba, n)
}

#[test]
fn a_cutout_solid_keeps_its_silhouette_line_where_a_cutout_card_is_thinned_to_what_it_shows() {
    // One perforated MASK material (48 texels a unit) on a closed unit box and on a unit quad
    // (a card) beside it. The card is as thin as what it shows (4 texels, 0.083 units: half of
    // that is under the line). The box is a solid: its silhouette is the box's, and many small
    // holes must not thin it (AnimationPointerCutout's noise-cut sphere lost its line so).
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("holes.png"), perforated_png(48)).unwrap();
    let mut b = Builder::new();
    b.json["images"] = json!([{"uri": "holes.png"}]);
    b.json["samplers"] = json!([{"wrapS": 33071, "wrapT": 33071}]);
    b.json["textures"] = json!([{"sampler": 0, "source": 0}]);
    let mat = b.material(json!({
        "name": "perforated", "alphaMode": "MASK", "doubleSided": true,
        "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}
    }));
    // The box: six faces, each mapping the whole image, wound outward.
    let (mut pos, mut uv, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let n = Vec3::from_array(std::array::from_fn(|k| if k == axis { sign } else { 0.0 }));
            let u = Vec3::from_array(std::array::from_fn(|k| {
                if k == (axis + 1) % 3 { 1.0 } else { 0.0 }
            }));
            let v = n.cross(u);
            let first = (pos.len() / 3) as u16;
            for (cu, cv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                pos.extend((0.5 * (n + u * cu + v * cv)).to_array());
                uv.extend([(cu + 1.0) / 2.0, (cv + 1.0) / 2.0]);
            }
            idx.extend([0, 1, 2, 0, 2, 3].map(|k| first + k));
        }
    }
    let (pos, uv, idx) = (b.floats(&pos, 3), b.floats(&uv, 2), b.indices(&idx));
    let cube = b.mesh(
        "box",
        vec![json!({"attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "indices": idx, "material": mat})],
    );
    let pos = b.floats(
        &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0],
        3,
    );
    let uv = b.floats(&[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0], 2);
    let idx = b.indices(&[0, 1, 2, 0, 2, 3]);
    let quad = b.mesh(
        "card",
        vec![json!({"attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "indices": idx, "material": mat})],
    );
    let nodes = [
        b.node(json!({"mesh": cube})),
        b.node(json!({"mesh": quad, "translation": [2.0, -0.5, 0.0]})),
    ];
    let input = b.write(&dir.path().join("perforated.gltf"), &nodes);
    let (g, stderr) = bake(
        &input,
        &dir.path().join("out.glb"),
        &["--width-frac", "0.015", "-v"],
    );
    assert!(
        stderr.contains("mesh 1: 4 vertices belong to cards"),
        "{stderr}"
    );
    assert!(
        stderr.contains(
            "mesh 1: 1 of its 1 parts are small: their line is thinned to a fraction of their thickness (down to"
        ) && stderr.contains("1 of them by the width of what their alpha cutout shows"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("mesh 0: 1 of its 1 parts are small"),
        "{stderr}"
    );
    let width = g.json["extras"]["celhull"]["width"].as_f64().unwrap();
    let range = |m: usize| -> Vec<Option<Value>> {
        hull_pairs(&g.json, m)
            .iter()
            .map(|&(_, h)| {
                g.json["meshes"][m]["primitives"][h]
                    .pointer("/extras/celhull/widthRange")
                    .cloned()
            })
            .collect()
    };
    let (solid, card) = (range(0), range(1));
    assert!(
        !solid.is_empty() && solid.iter().all(Option::is_none),
        "{solid:?}"
    );
    assert!(!card.is_empty());
    for r in &card {
        let r = r.as_ref().expect("the card's line is thinned");
        let hi = r[1].as_f64().unwrap();
        // Half of what it shows: 4 texels of 48 a unit.
        assert!(
            (hi - 0.5 * 4.0 / 48.0).abs() < 0.002 && hi < width,
            "{r} against the width {width}"
        );
    }
}

#[test]
fn a_double_sided_lid_wound_inward_is_turned_outward() {
    // The lid's faces point into the pot; its material is double-sided. Taken by its winding it
    // enclosed negative volume (a room: a card, no line on its knob); by its geometry it is a
    // dome with a knob, a solid, and gets the inverted hull outward.
    let dir = tempfile::tempdir().unwrap();
    let (g, stderr) = bake(
        &asset("inward-lid.glb"),
        &dir.path().join("lid.glb"),
        &["-v"],
    );
    assert!(
        stderr.contains("mesh 1: 1 double-sided part is wound inward"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("belong to cards"),
        "the lid is no card: {stderr}"
    );
    // The knob's top (the highest body point, on the axis) has its hull above it.
    let (_, h) = hull_pairs(&g.json, 1)[0];
    let prim = &g.json["meshes"][1]["primitives"][h];
    let top = g
        .vec3(prim["attributes"]["POSITION"].as_u64().unwrap() as usize)
        .into_iter()
        .map(|p| p[1])
        .fold(f32::NEG_INFINITY, f32::max);
    let width = g.json["extras"]["celhull"]["width"].as_f64().unwrap() as f32;
    assert!(
        top > 1.08 + 0.3 * width,
        "the hull's top {top} against the knob's 1.08"
    );
}
