//! Rendering tests on the real adapter (lavapipe in CI): they render and check pixels.

mod common;

use celhull_player::model::Model;
use celhull_player::synth;
use celhull_player::{Bands, Settings};
use common::*;
use glam::Vec3;
use serde_json::json;

const GREY: [f32; 4] = [0.8, 0.8, 0.8, 1.0];

const S: u32 = 96;

fn plain() -> Settings {
    Settings {
        bands: Bands::Off,
        ..Settings::default()
    }
}

fn sphere() -> synth::Mesh {
    synth::uv_sphere(1.0, 32, 16)
}

/// The sphere baked by celhull (outline width 0.06); with `reverse` false its hull's winding
/// is undone after loading, which makes the hull that culling must not hide.
fn sphere_with_hull(reverse: bool) -> Model {
    let mut doc = synth::body(&sphere(), GREY, "sphere.glb");
    synth::bake(&mut doc, 0.06).expect("bake");
    let mut m = load_doc(&doc);
    if !reverse {
        unreverse_hulls(&mut m);
    }
    m
}

fn unreverse_hulls(m: &mut Model) {
    for p in m.primitives.iter_mut().filter(|p| p.hull) {
        for t in p.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }
}

#[test]
fn a_hull_gives_a_rim_and_wrong_winding_covers() {
    let Some(gpu) = gpu() else { return };
    let good = sphere_with_hull(true);
    let img = shot(&gpu, &good, S, Vec3::Z, &plain());
    let (rim, interior) = img.rim_and_interior_dark(3);
    assert!(rim > 100, "expected a dark rim, got {rim} rim pixels");
    assert_eq!(interior, 0, "dark pixels inside the silhouette");
    assert!(
        img.ring_dark_fraction() > 0.95,
        "rim not closed: {}",
        img.ring_dark_fraction()
    );
    assert_eq!(img.class(S / 2, S / 2), Class::Lit);

    // Same hull with the winding not reversed: its near side faces the viewer and hides the body.
    let bad = sphere_with_hull(false);
    let img = shot(&gpu, &bad, S, Vec3::Z, &plain());
    assert_eq!(
        img.class(S / 2, S / 2),
        Class::Dark,
        "a wrong hull must cover the model"
    );
    assert!(img.count(Class::Lit) < 20);
}

/// Checks the three-band frame against a CPU computation from the unbanded frame.
fn check_bands(a: &Img, b: &Img, t1f: f32, t2f: f32) {
    let mut lo = f32::MAX;
    let mut hi = f32::MIN;
    for y in 0..a.h {
        for x in 0..a.w {
            if a.class(x, y) == Class::Lit {
                let l = luma(a.at(x, y));
                lo = lo.min(l);
                hi = hi.max(l);
            }
        }
    }
    assert!(
        hi > lo + 0.1,
        "the sphere should be smoothly lit: {lo}..{hi}"
    );
    let t1 = lo + (hi - lo) * t1f;
    let t2 = lo + (hi - lo) * t2f;
    let levels = [(lo + t1) / 2.0, (t1 + t2) / 2.0, (t2 + hi) / 2.0];
    let mut seen = [0usize; 3];
    let mut out_lumas: Vec<f32> = Vec::new();
    for y in 0..a.h {
        for x in 0..a.w {
            let (pa, pb) = (a.at(x, y), b.at(x, y));
            if a.class(x, y) != Class::Lit {
                assert_eq!(pa, pb, "outline/background pixel ({x},{y}) changed");
                continue;
            }
            let l = luma(pa);
            // The GPU decodes sRGB with its own approximation (about 1e-3 off here), which
            // moves the measured min/max and so the thresholds a little: pixels that close to a
            // threshold may fall on either side.
            if (l - t1).abs() < 4e-3 || (l - t2).abs() < 4e-3 {
                continue;
            }
            let k = if l < t1 {
                0
            } else if l < t2 {
                1
            } else {
                2
            };
            seen[k] += 1;
            let want = pa.map(|c| srgb(lin(c) * levels[k] / l));
            for ch in 0..3 {
                assert!(
                    (want[ch] as i32 - pb[ch] as i32).abs() <= 1,
                    "pixel ({x},{y}) {pa:?} -> {pb:?}, expected {want:?} (band {k})"
                );
            }
            out_lumas.push(luma(pb));
        }
    }
    assert!(
        seen.iter().all(|&n| n > 20),
        "all three bands present: {seen:?}"
    );
    // Exactly three brightness levels among the lit pixels.
    out_lumas.sort_by(f32::total_cmp);
    let mut groups = vec![vec![out_lumas[0]]];
    for w in out_lumas.windows(2) {
        if w[1] - w[0] > 0.01 {
            groups.push(Vec::new());
        }
        groups.last_mut().unwrap().push(w[1]);
    }
    assert_eq!(groups.len(), 3, "lit pixels must take exactly three levels");
    for (g, want) in groups.iter().zip(levels) {
        let spread = g[g.len() - 1] - g[0];
        assert!(spread < 0.006, "a band is not flat: spread {spread}");
        let mean = g.iter().sum::<f32>() / g.len() as f32;
        assert!(
            (mean - want).abs() < 0.006,
            "band level {mean}, method says {want}"
        );
    }
}

#[test]
fn three_bands_match_the_cpu_computation() {
    let Some(gpu) = gpu() else { return };
    let m = sphere_with_hull(true);
    let view = Vec3::new(0.3, 0.2, 1.0);
    let a = shot(&gpu, &m, S, view, &plain());
    let b = shot(&gpu, &m, S, view, &Settings::default());
    check_bands(&a, &b, 1.0 / 3.0, 2.0 / 3.0);
    let c = shot(
        &gpu,
        &m,
        S,
        view,
        &Settings {
            t1: 0.2,
            t2: 0.5,
            ..Settings::default()
        },
    );
    check_bands(&a, &c, 0.2, 0.5);

    // The compute quantize (storage output) gives the same result as the full-screen draw.
    let cam = celhull_player::camera::Camera::framing(m.bounds, view);
    let px = celhull_player::render_model_with(&gpu, &m, (S, S), &cam, &Settings::default(), true)
        .expect("render");
    check_bands(&a, &Img { w: S, h: S, px }, 1.0 / 3.0, 2.0 / 3.0);

    // The fast mode (previous frame's min/max) matches the exact one for a still camera.
    let fast = shot(
        &gpu,
        &m,
        S,
        view,
        &Settings {
            previous_minmax: true,
            ..Settings::default()
        },
    );
    let off = fast.px.iter().zip(&b.px).filter(|(x, y)| x != y).count();
    assert_eq!(off, 0, "fast mode differs from exact in {off} bytes");
}

#[test]
fn bands_only_work_inside_the_drawn_rectangle() {
    let Some(gpu) = gpu() else { return };
    let m = sphere_with_hull(true);
    let view = Vec3::new(0.3, 0.2, 1.0);
    // A small sphere in a wide frame: the band passes only see the rectangle around it and the
    // quantize pass clears the rest to the background.
    let (w, h) = (160, 96);
    let mut cam = celhull_player::camera::Camera::framing(m.bounds, view);
    cam.distance *= 2.5;
    let r = celhull_player::render::Renderer::new(&gpu.device, &gpu.queue, &m, (w, h)).unwrap();
    let rect = r
        .scene
        .screen_rect(cam.proj(w as f32 / h as f32) * cam.view(), (w, h), true);
    assert!(
        rect.size().0 * rect.size().1 < w * h / 4,
        "the rectangle should be small here: {rect:?}"
    );
    let render = |s: &Settings, compute: bool| Img {
        w,
        h,
        px: celhull_player::render_model_with(&gpu, &m, (w, h), &cam, s, compute).expect("render"),
    };
    let a = render(&plain(), false);
    // The rectangle is conservative: nothing is drawn outside it.
    for y in 0..h {
        for x in 0..w {
            let inside = (rect.x0..rect.x1).contains(&x) && (rect.y0..rect.y1).contains(&y);
            assert!(
                inside || a.class(x, y) == Class::Background,
                "pixel ({x},{y}) drawn outside {rect:?}"
            );
        }
    }
    check_bands(
        &a,
        &render(&Settings::default(), false),
        1.0 / 3.0,
        2.0 / 3.0,
    );
    check_bands(
        &a,
        &render(&Settings::default(), true),
        1.0 / 3.0,
        2.0 / 3.0,
    );
}

#[test]
fn shading_bands_give_three_levels_on_a_grey_sphere() {
    let Some(gpu) = gpu() else { return };
    let m = sphere_with_hull(true);
    let a = shot(&gpu, &m, S, Vec3::Z, &plain());
    let b = shot(
        &gpu,
        &m,
        S,
        Vec3::Z,
        &Settings {
            bands: Bands::Shading,
            ..Settings::default()
        },
    );
    let mut levels: Vec<[u8; 3]> = Vec::new();
    for y in 0..S {
        for x in 0..S {
            if a.class(x, y) == Class::Lit {
                let p = b.at(x, y);
                if !levels.iter().any(|l| {
                    l.iter()
                        .zip(p)
                        .all(|(a, b)| (*a as i32 - b as i32).abs() <= 1)
                }) {
                    levels.push(p);
                }
            } else {
                assert_eq!(a.at(x, y), b.at(x, y));
            }
        }
    }
    assert_eq!(levels.len(), 3, "levels: {levels:?}");
}

#[test]
fn mirrored_node_culls_correctly() {
    let Some(gpu) = gpu() else { return };
    let mut doc = synth::document("mirrored.glb");
    let m = doc.push("materials", synth::lit_material(GREY));
    let p = synth::primitive(&mut doc, &sphere(), m);
    let mesh = doc.push("meshes", json!({ "primitives": [p] }));
    // A mirrored parent over a plain child: the determinant of the world transform is negative.
    let child = doc.push("nodes", json!({ "mesh": mesh }));
    let parent = doc.push(
        "nodes",
        json!({ "children": [child], "scale": [-1.0, 1.0, 1.0] }),
    );
    synth::scene(&mut doc, &[parent]);
    synth::bake(&mut doc, 0.06).expect("bake");
    let mirrored = load_doc(&doc);
    assert!(mirrored.draws.iter().all(|d| d.mirrored));
    let img = shot(&gpu, &mirrored, S, Vec3::Z, &plain());
    let (rim, interior) = img.rim_and_interior_dark(3);
    assert!(rim > 100, "mirrored: no rim ({rim})");
    assert_eq!(interior, 0, "mirrored: the hull covers the model");
    assert_eq!(img.class(S / 2, S / 2), Class::Lit);
    // The mirror image of a mirror-symmetric sphere: the same picture as the plain node.
    let reference = shot(&gpu, &sphere_with_hull(true), S, Vec3::Z, &plain());
    let differing = img.differing(&reference, 8);
    assert!(
        differing < (S * S / 50) as usize,
        "{differing} pixels differ from the plain node"
    );
}

fn png(w: u32, h: u32, px: &[[u8; 4]]) -> Vec<u8> {
    let mut out = Vec::new();
    let flat: Vec<u8> = px.iter().flatten().copied().collect();
    image::write_buffer_with_format(
        &mut std::io::Cursor::new(&mut out),
        &flat,
        w,
        h,
        image::ExtendedColorType::Rgba8,
        image::ImageFormat::Png,
    )
    .unwrap();
    out
}

fn textured_quad(transform: Option<serde_json::Value>) -> Model {
    let quad = synth::Mesh {
        positions: vec![
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
        ],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uvs: vec![[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]],
        indices: vec![0, 1, 2, 0, 2, 3],
    };
    let mut doc = synth::document("quad.glb");
    let image = png(
        2,
        2,
        &[
            [255, 0, 0, 255],
            [0, 255, 0, 255],
            [0, 0, 255, 255],
            [255, 255, 255, 255],
        ],
    );
    let view = doc.push_view(&image, None, None);
    doc.push(
        "images",
        json!({"bufferView": view, "mimeType": "image/png"}),
    );
    // Nearest filtering so that the test sees exact texels.
    doc.push("samplers", json!({"magFilter": 9728, "minFilter": 9728}));
    let tex = doc.push("textures", json!({"source": 0, "sampler": 0}));
    let mut info = json!({ "index": tex });
    if let Some(t) = transform {
        info["extensions"] = json!({ "KHR_texture_transform": t });
        doc.use_extension("KHR_texture_transform", false);
    }
    doc.use_extension("KHR_materials_unlit", false);
    let m = doc.push(
        "materials",
        json!({
            "pbrMetallicRoughness": { "baseColorTexture": info },
            "extensions": { "KHR_materials_unlit": {} }
        }),
    );
    let p = synth::primitive(&mut doc, &quad, m);
    let mesh = doc.push("meshes", json!({ "primitives": [p] }));
    let n = doc.push("nodes", json!({ "mesh": mesh }));
    synth::scene(&mut doc, &[n]);
    load_doc(&doc)
}

#[test]
fn textured_model_shows_its_texture() {
    let Some(gpu) = gpu() else { return };
    let q = S / 2;
    let probes = [
        (q - 10, q - 10),
        (q + 10, q - 10),
        (q - 10, q + 10),
        (q + 10, q + 10),
    ];
    let img = shot(&gpu, &textured_quad(None), S, Vec3::Z, &plain());
    let got: Vec<[u8; 3]> = probes.iter().map(|&(x, y)| img.at(x, y)).collect();
    assert_eq!(
        got,
        vec![[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]]
    );
    // KHR_texture_transform: shifting U by half a texture swaps the columns.
    let shifted = textured_quad(Some(json!({ "offset": [0.5, 0.0] })));
    let img = shot(&gpu, &shifted, S, Vec3::Z, &plain());
    let got: Vec<[u8; 3]> = probes.iter().map(|&(x, y)| img.at(x, y)).collect();
    assert_eq!(
        got,
        vec![[0, 255, 0], [255, 0, 0], [255, 255, 255], [0, 0, 255]]
    );
}

#[test]
fn quantized_attributes_render_like_floats() {
    let Some(gpu) = gpu() else { return };
    let body = sphere();
    let mut doc = synth::document("quantized.glb");
    let m = doc.push("materials", synth::lit_material(GREY));
    // KHR_mesh_quantization: normalized SHORT positions (scaled back by the node) and
    // normalized BYTE normals padded to 4 bytes.
    let pos: Vec<i16> = body
        .positions
        .iter()
        .flat_map(|p| p.map(|c| (c * 0.5 * 32767.0).round() as i16))
        .collect();
    let mut pos_bytes = Vec::new();
    for c in pos.chunks_exact(3) {
        for v in c {
            pos_bytes.extend_from_slice(&v.to_le_bytes());
        }
        pos_bytes.extend_from_slice(&[0, 0]);
    }
    let nrm: Vec<u8> = body
        .normals
        .iter()
        .flat_map(|n| {
            let q = n.map(|c| (c * 127.0).round() as i8 as u8);
            [q[0], q[1], q[2], 0]
        })
        .collect();
    let count = body.positions.len();
    let mut raw = |bytes: &[u8], stride: usize, fields: serde_json::Value| {
        let view = doc.push_view(bytes, Some(34962), None);
        doc.array_mut("bufferViews")[view]["byteStride"] = json!(stride);
        let mut a = fields;
        a["bufferView"] = json!(view);
        doc.push("accessors", a)
    };
    let pa = raw(
        &pos_bytes,
        8,
        json!({"componentType": 5122, "normalized": true, "count": count, "type": "VEC3",
               "min": [-16384, -16384, -16384], "max": [16384, 16384, 16384]}),
    );
    let na = raw(
        &nrm,
        4,
        json!({"componentType": 5120, "normalized": true, "count": count, "type": "VEC3"}),
    );
    let ia = doc.push_indices(&body.indices, count, None);
    let mesh = doc.push(
        "meshes",
        json!({"primitives": [{"attributes": {"POSITION": pa, "NORMAL": na}, "indices": ia, "material": m}]}),
    );
    let n = doc.push("nodes", json!({ "mesh": mesh, "scale": [2.0, 2.0, 2.0] }));
    synth::scene(&mut doc, &[n]);
    doc.use_extension("KHR_mesh_quantization", true);
    let q = load_doc(&doc);
    let f = load_doc(&synth::body(&body, GREY, "float.glb"));
    let (iq, ifl) = (
        shot(&gpu, &q, S, Vec3::Z, &plain()),
        shot(&gpu, &f, S, Vec3::Z, &plain()),
    );
    let differing = iq.differing(&ifl, 6);
    assert!(iq.count(Class::Lit) > 1000);
    assert!(
        differing < (S * S / 100) as usize,
        "{differing} pixels differ"
    );
}
