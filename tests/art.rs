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
    assert!(
        stderr.contains("vertices are on features thinner than the line allows"),
        "{stderr}"
    );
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
    // (a bar's size is the larger of its depth and its narrowest chord, measured from a cone of
    // rays at its faces: up to 1.15 times its width).
    assert!(ranges[0].is_none());
    for r in &ranges[1..] {
        let r = r.as_ref().expect("a thinned part has a width range");
        let hi = r[1].as_f64().unwrap();
        assert!(hi <= 0.5 * 0.1 * 1.15 && hi < width, "{r}");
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
fn a_perforated_cutout_keeps_its_line_where_its_holes_are_small() {
    // One perforated MASK material (48 texels a unit) on a closed unit box and on a unit quad
    // (a card) beside it. Neither is thin: the box is a solid a unit across, the card a unit
    // wide in its plane; many small holes must not thin their lines (AnimationPointerCutout's
    // noise-cut sphere lost its line so, when a part's size was the mean width of what its
    // cutout showed). The holes' lines are limited feature by feature in the grown mask.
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
    assert!(!stderr.contains("thinner than the line allows"), "{stderr}");
    for m in 0..2 {
        let pairs = hull_pairs(&g.json, m);
        assert!(!pairs.is_empty());
        for (_, h) in pairs {
            let range = g.json["meshes"][m]["primitives"][h].pointer("/extras/celhull/widthRange");
            assert!(range.is_none(), "mesh {m}: {range:?}");
        }
    }
}

/// The kept texels of a derived mask image (a grey-and-alpha PNG) of `g`, with its size.
fn derived_mask(g: &Gltf) -> (u32, u32, Vec<bool>) {
    let image = g.json["images"]
        .as_array()
        .unwrap()
        .iter()
        .find(|i| role(i) == Some("cutout-image"))
        .expect("a derived mask");
    let bytes = g.view(image["bufferView"].as_u64().unwrap() as usize);
    let img = image::load_from_memory(bytes).unwrap().to_luma_alpha8();
    let (w, h) = img.dimensions();
    (w, h, img.pixels().map(|p| p.0[1] >= 128).collect())
}

#[test]
fn a_rope_net_and_thin_necks_get_a_line_that_fits_them() {
    // The net's strips are 0.05 wide with holes 0.07 across; the suite's width is 0.045, whose
    // full line on each side filled the holes black. Each strip's line is now at most half its
    // width (its width in its own plane), the posts keep the full line but for their necks
    // (0.06 across) and the top rope (a tube 0.05 thick).
    let dir = tempfile::tempdir().unwrap();
    let (g, stderr) = bake(
        &asset("rope-net.glb"),
        &dir.path().join("net.glb"),
        &["--width-frac", "0.015", "-v"],
    );
    assert!(
        stderr.contains("on cards, by their width in their own plane"),
        "{stderr}"
    );
    let width = g.json["extras"]["celhull"]["width"].as_f64().unwrap();
    let range = |m: usize, h: usize| -> [f64; 2] {
        let r = g.json["meshes"][m]["primitives"][h]
            .pointer("/extras/celhull/widthRange")
            .unwrap_or_else(|| panic!("mesh {m} hull {h} is thinned"));
        [r[0].as_f64().unwrap(), r[1].as_f64().unwrap()]
    };
    let hulls = hull_pairs(&g.json, 1);
    let net = range(1, hulls[0].1);
    assert!(net[0] <= 0.5 * 0.05 * 1.01, "the net's line {net:?}");
    // All of the net's vertices but its four outer corners (whose walks in run along a strip;
    // the taper gives them a strip's width) are at half a strip's width or less.
    let note = stderr
        .lines()
        .find(|l| l.contains("mesh 1:") && l.contains("thinner than the line allows"))
        .unwrap();
    let counts: Vec<usize> = note
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|n| n.parse().ok())
        .collect();
    // "mesh 1: N of its M vertices ..."
    assert!(counts[1] + 4 >= counts[2], "{note}");
    // The rope's line is half its thickness along it (its end caps, tapered, a little more).
    let rope = range(1, hulls[1].1);
    assert!(
        rope[0] <= 0.5 * 0.05 * 1.1 && rope[1] < width,
        "the rope's line {rope:?}"
    );
    let post = range(0, hull_pairs(&g.json, 0)[0].1);
    assert!(post[0] <= 0.5 * 0.06 * 1.1, "the necks' line {post:?}");
    assert!(
        (post[1] - width).abs() < 1e-6,
        "the post itself keeps the width: {post:?}"
    );
    // At the default width (a third of that) nothing is thinner than two lines.
    let (_, stderr) = bake(&asset("rope-net.glb"), &dir.path().join("d.glb"), &["-v"]);
    assert!(!stderr.contains("thinner than the line allows"), "{stderr}");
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

#[test]
fn a_plants_stems_thin_with_their_own_size() {
    // Stems 4 texels wide under a line of 3 texels (the suite's width): a line of at most 4
    // texels used to be left alone, and the stems came out black (4 + 2 x 3 texels). Now each
    // stem grows by at most half its width, 2 texels a side.
    let dir = tempfile::tempdir().unwrap();
    let (g, _) = bake(
        &asset("potted-plant.glb"),
        &dir.path().join("plant.glb"),
        &["--width-frac", "0.015"],
    );
    let (w, h, kept) = derived_mask(&g);
    assert_eq!(
        (w, h),
        (32, 88),
        "a narrow line keeps the mask's own resolution"
    );
    // Row 80, near the card's foot: only the three stems cross it.
    let row: Vec<bool> = (0..w as usize).map(|x| kept[80 * w as usize + x]).collect();
    let mut runs = Vec::new();
    let mut x = 0;
    while x < row.len() {
        if row[x] {
            let from = x;
            while x < row.len() && row[x] {
                x += 1;
            }
            runs.push(x - from);
        }
        x += 1;
    }
    assert_eq!(runs.len(), 3, "{row:?}");
    assert!(
        runs.iter().all(|&r| r <= 4 + 2 * 2),
        "stems grown by at most 2 texels: {runs:?}"
    );
}

#[test]
fn a_banded_cutout_solid_has_its_line_on_every_cut_edge() {
    // A double-sided sphere whose texture cuts three bands all round (see-through: the far
    // wall is cut there too) and rows of holes. Drawn by a rasterizer of its own, the ring of
    // background around the original's silhouette (within 0.6 of the line's width), through
    // the bands included, must be the line's. Seen through a band, the far wall's inside had no
    // line along one side of each cut (its inverted hull lies a width behind that wall and,
    // seen at an angle, hides behind it): 0.81 of the ring from above, now 0.90.
    use common::raster::{Camera, render, ring_coverage};
    let dir = tempfile::tempdir().unwrap();
    let input = asset("banded-cutout.glb");
    let (g, _) = bake(
        &input,
        &dir.path().join("banded.glb"),
        &["--width-frac", "0.015"],
    );
    let original = read_gltf(&input);
    let width = g.json["extras"]["celhull"]["width"].as_f64().unwrap() as f32;
    for eye in [
        Vec3::new(0.0, 0.0, 4.0),
        Vec3::new(0.0, 1.5, 3.7),
        Vec3::new(3.0, -1.2, 2.5),
    ] {
        let camera = Camera {
            eye,
            target: Vec3::ZERO,
            fov_y: 40.0,
            size: 512,
        };
        let line = width * camera.pixels_per_unit(eye.length());
        let covered = ring_coverage(
            &render(&original, &camera),
            &render(&g, &camera),
            camera.size,
            0.6 * line,
        );
        assert!(
            covered >= 0.88,
            "from {eye}: the line covers {covered:.3} of the ring (a line of {line:.1} px)"
        );
    }
}
