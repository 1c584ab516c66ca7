//! Sample models of real-art cases: alpha cutouts (a leaf card, hair cards, a cut-out solid),
//! glass, small parts next to a big one, and an open lid seated in a bowl.

use super::MeshData;
use crate::asset::document::Document;
use glam::{DVec2, DVec3};
use serde_json::{Value, json};
use std::f64::consts::{PI, TAU};
use std::path::Path;

fn new_doc(name: &str) -> Document {
    Document::new(
        Path::new(&format!("{name}.glb")),
        concat!("celhull samples ", env!("CARGO_PKG_VERSION")),
    )
}

/// Positions on a 1e-6 grid: keeps the generated files identical across libm versions.
fn round3(p: DVec3) -> [f32; 3] {
    (p * 1e6).round().as_vec3().to_array().map(|c| c / 1e6)
}

fn round2(p: DVec2) -> [f32; 2] {
    (p * 1e6).round().as_vec2().to_array().map(|c| c / 1e6)
}

/// An RGBA8 PNG of `w` x `h` texels from `texel(u, v)` (u, v at texel centres in 0..1).
pub(super) fn png(w: u32, h: u32, texel: impl Fn(f64, f64) -> [u8; 4]) -> Vec<u8> {
    let mut rgba = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let (u, v) = ((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
            rgba.extend(texel(u, v));
        }
    }
    let mut out = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Best,
        image::codecs::png::FilterType::Adaptive,
    );
    // Encoding fixed, in-memory texels cannot fail.
    let _ = image::ImageEncoder::write_image(encoder, &rgba, w, h, image::ExtendedColorType::Rgba8);
    out
}

/// Append a texture (image in a buffer view, a sampler) and return its index.
pub(super) fn texture(doc: &mut Document, name: &str, bytes: &[u8], sampler: Value) -> usize {
    let view = doc.push_view(bytes, None, None);
    let image = doc.push(
        "images",
        json!({"name": name, "bufferView": view, "mimeType": "image/png"}),
    );
    doc.images
        .push(crate::asset::document::ImageSource::BufferView);
    let sampler = doc.push("samplers", sampler);
    doc.push(
        "textures",
        json!({"name": name, "sampler": sampler, "source": image}),
    )
}

fn primitive(doc: &mut Document, m: &MeshData, material: usize) -> Value {
    super::primitive(
        doc,
        &m.positions,
        Some(&m.normals),
        (!m.uvs.is_empty()).then_some(&m.uvs[..]),
        &m.indices,
        material,
    )
}

fn finish(doc: &mut Document, nodes: Vec<Value>) {
    let roots: Vec<usize> = nodes.into_iter().map(|n| doc.push("nodes", n)).collect();
    doc.push("scenes", json!({"nodes": roots}));
    doc.json.insert("scene".into(), json!(0));
}

/// A surface of revolution about +y: `profile` is (radius, height) from one end to the other;
/// faces point to the left of the profile's direction (outward for a profile going up the
/// outside). `segments` around; UVs: u around, v along the profile.
fn lathe(profile: &[(f64, f64)], segments: usize) -> MeshData {
    let n = profile.len();
    let mut m = MeshData {
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: Vec::new(),
        indices: Vec::new(),
    };
    // Profile normals: the averaged perpendicular of the neighbouring segments.
    let normal2 = |i: usize| -> DVec2 {
        let p = |k: usize| DVec2::new(profile[k].0, profile[k].1);
        let d = if i == 0 {
            p(1) - p(0)
        } else if i == n - 1 {
            p(n - 1) - p(n - 2)
        } else {
            (p(i + 1) - p(i)).normalize() + (p(i) - p(i - 1)).normalize()
        };
        DVec2::new(d.y, -d.x).normalize_or_zero()
    };
    for (i, &(r, y)) in profile.iter().enumerate() {
        let n2 = normal2(i);
        for j in 0..=segments {
            let a = TAU * j as f64 / segments as f64;
            let (s, c) = a.sin_cos();
            m.positions.push(round3(DVec3::new(r * c, y, -r * s)));
            let normal = DVec3::new(n2.x * c, n2.y, -n2.x * s).normalize_or_zero();
            m.normals.push(if normal == DVec3::ZERO {
                [0.0, if n2.y >= 0.0 { 1.0 } else { -1.0 }, 0.0]
            } else {
                normal.as_vec3().to_array()
            });
            m.uvs.extend(round2(DVec2::new(
                j as f64 / segments as f64,
                i as f64 / (n - 1) as f64,
            )));
        }
    }
    let row = segments as u32 + 1;
    for i in 0..n as u32 - 1 {
        for j in 0..segments as u32 {
            let a = i * row + j;
            let b = a + row;
            // Counter-clockwise seen from the side the normals point to.
            m.indices.extend([a, a + 1, b, a + 1, b + 1, b]);
        }
    }
    m
}

/// Concatenate meshes.
fn join(parts: Vec<MeshData>) -> MeshData {
    let mut out = MeshData {
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: Vec::new(),
        indices: Vec::new(),
    };
    for p in parts {
        let base = out.positions.len() as u32;
        out.positions.extend(p.positions);
        out.normals.extend(p.normals);
        out.uvs.extend(p.uvs);
        out.indices.extend(p.indices.into_iter().map(|i| i + base));
    }
    out
}

/// A flat quad grid in the xy plane facing +z, `w` x `h`, centred, `nx` x `ny` cells, UVs
/// over the whole quad (v down, as images are).
fn grid(w: f64, h: f64, nx: usize, ny: usize, bend: impl Fn(f64, f64) -> DVec3) -> MeshData {
    let mut m = MeshData {
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: Vec::new(),
        indices: Vec::new(),
    };
    for j in 0..=ny {
        for i in 0..=nx {
            let (u, v) = (i as f64 / nx as f64, j as f64 / ny as f64);
            let p = bend((u - 0.5) * w, (0.5 - v) * h);
            m.positions.push(round3(p));
            // Normals from the bend, by finite differences.
            let e = 1e-4;
            let du =
                bend((u - 0.5) * w + e, (0.5 - v) * h) - bend((u - 0.5) * w - e, (0.5 - v) * h);
            let dv =
                bend((u - 0.5) * w, (0.5 - v) * h + e) - bend((u - 0.5) * w, (0.5 - v) * h - e);
            m.normals
                .push(du.cross(dv).normalize().as_vec3().to_array());
            m.uvs.extend(round2(DVec2::new(u, v)));
        }
    }
    let row = nx as u32 + 1;
    for j in 0..ny as u32 {
        for i in 0..nx as u32 {
            let a = j * row + i;
            let b = a + row;
            m.indices.extend([b, b + 1, a + 1, b, a + 1, a]);
        }
    }
    m
}

fn material(doc: &mut Document, m: Value) -> usize {
    doc.push("materials", m)
}

/// A leaf card: one double-sided quad whose MASK texture cuts a pointed leaf out of it.
pub fn leaf_card() -> Document {
    let mut doc = new_doc("leaf-card");
    let leaf = png(128, 128, |u, v| {
        // A leaf along v: half-width sin(pi v)^0.8 * 0.42, a darker vein along u = 0.5.
        let half = (PI * v).sin().powf(0.8) * 0.42;
        let inside = (u - 0.5).abs() <= half && v > 0.04 && v < 0.98;
        let vein = (u - 0.5).abs() < 0.015;
        let shade = (110.0 + 90.0 * (1.0 - v)) as u8;
        if inside {
            if vein {
                [60, 110, 30, 255]
            } else {
                [70, shade, 40, 255]
            }
        } else {
            [70, 150, 40, 0]
        }
    });
    let t = texture(
        &mut doc,
        "leaf",
        &leaf,
        json!({"magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071}),
    );
    let mat = material(
        &mut doc,
        json!({"name": "leaf", "alphaMode": "MASK", "doubleSided": true, "pbrMetallicRoughness": {"baseColorTexture": {"index": t}, "metallicFactor": 0.0, "roughnessFactor": 0.8}}),
    );
    let quad = grid(0.6, 1.0, 1, 1, |x, y| DVec3::new(x, y, 0.0));
    let p = primitive(&mut doc, &quad, mat);
    doc.push("meshes", json!({"name": "leaf", "primitives": [p]}));
    finish(&mut doc, vec![json!({"name": "leaf", "mesh": 0})]);
    doc
}

/// A hair-card cluster: seven strips bent along their length (as hair cards hang over a
/// head), double-sided, MASK strands: three tapering clumps a card, as cel-shaded hair is
/// drawn.
pub fn hair_cards() -> Document {
    let mut doc = new_doc("hair-cards");
    let strands = png(64, 128, |u, v| {
        // Three clumps across, each tapering to a point at the tip (v = 1).
        let k = (u * 3.0).fract();
        let half = 0.42 * (1.0 - v.powf(1.5));
        let inside = (k - 0.5).abs() < half;
        let c = (120.0 + 60.0 * (k - 0.5).abs() * 2.0) as u8;
        if inside {
            [c, (c as f64 * 0.7) as u8, 40, 255]
        } else {
            [150, 100, 40, 0]
        }
    });
    let t = texture(
        &mut doc,
        "strands",
        &strands,
        json!({"magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071}),
    );
    let mat = material(
        &mut doc,
        json!({"name": "hair", "alphaMode": "MASK", "alphaCutoff": 0.4, "doubleSided": true, "pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "baseColorTexture": {"index": t}, "metallicFactor": 0.0, "roughnessFactor": 0.7}}),
    );
    let mut cards = Vec::new();
    for k in 0..7 {
        // A fan of 120 degrees, turned so that neither of the conformance suite's views sees a
        // card within 22 degrees of edge-on (a card's line lies in its plane: foreshortened
        // there, as README's Known limits say).
        let angle = (40.0 + (k as f64 - 3.0) * 20.0).to_radians();
        // Every other card a layer further out, as hair cards are layered over a head.
        let lift = 0.12 * (k % 2) as f64;
        let card = grid(0.32, 1.2, 2, 8, move |x, y| {
            // Bent along its length: an arc of radius 0.75 going down and out.
            let s = (0.6 - y) / 1.2; // 0 at the root, 1 at the tip
            let theta = s * 0.4;
            let r = 0.75;
            let out = r * (1.0 - theta.cos()) + 0.35 + lift;
            let down = r * theta.sin() * 1.2;
            let (sa, ca) = angle.sin_cos();
            DVec3::new(x * ca + out * sa, 0.6 - down, -x * sa + out * ca)
        });
        cards.push(card);
    }
    let m = join(cards);
    let p = primitive(&mut doc, &m, mat);
    doc.push("meshes", json!({"name": "hair cards", "primitives": [p]}));
    finish(&mut doc, vec![json!({"name": "hair", "mesh": 0})]);
    doc
}

/// A double-sided MASK sphere whose texture cuts horizontal bands and round windows out of it.
pub fn cutout_sphere() -> Document {
    let mut doc = new_doc("cutout-sphere");
    let tex = png(64, 64, |_u, v| {
        let band = ((v * 6.0).fract() - 0.5).abs() < 0.16 && v > 0.1 && v < 0.9;
        if band {
            [40, 90, 200, 0]
        } else {
            [220, 180, 60, 255]
        }
    });
    let t = texture(
        &mut doc,
        "bands",
        &tex,
        json!({"magFilter": 9729, "minFilter": 9729}),
    );
    let mat = material(
        &mut doc,
        json!({"name": "banded", "alphaMode": "MASK", "doubleSided": true, "pbrMetallicRoughness": {"baseColorTexture": {"index": t}, "metallicFactor": 0.0, "roughnessFactor": 0.6}}),
    );
    // A UV sphere as a lathe from the bottom pole to the top (v = 0 at the top in the image).
    let rings = 24;
    let profile: Vec<(f64, f64)> = (0..=rings)
        .map(|i| {
            let a = PI * i as f64 / rings as f64; // 0 at the top
            (a.sin(), a.cos())
        })
        .rev()
        .collect();
    let mut sphere = lathe(&profile, 36);
    // lathe's v runs bottom to top; flip it so that the image's rows run top to bottom.
    for uv in sphere.uvs.chunks_exact_mut(2) {
        uv[1] = 1.0 - uv[1];
    }
    let p = primitive(&mut doc, &sphere, mat);
    doc.push(
        "meshes",
        json!({"name": "cut-out sphere", "primitives": [p]}),
    );
    finish(&mut doc, vec![json!({"name": "sphere", "mesh": 0})]);
    doc
}

/// A glass cup (KHR_materials_transmission and _volume, a closed thick wall) on an opaque
/// saucer.
pub fn glass_cup() -> Document {
    let mut doc = new_doc("glass-cup");
    let glass = material(
        &mut doc,
        json!({"name": "glass", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.95, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.05},
               "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0}, "KHR_materials_volume": {"thicknessFactor": 0.02, "attenuationColor": [0.9, 0.95, 1.0]}}}),
    );
    let china = material(
        &mut doc,
        json!({"name": "china", "pbrMetallicRoughness": {"baseColorFactor": [0.85, 0.3, 0.25, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.4}}),
    );
    doc.use_extension("KHR_materials_transmission", false);
    doc.use_extension("KHR_materials_volume", false);
    // Cup: outside up from the foot, over the rim, inside down to the bottom.
    let cup = lathe(
        &[
            (0.0, 0.06),
            (0.28, 0.06),
            (0.34, 0.3),
            (0.4, 0.75),
            (0.4, 0.78),
            (0.37, 0.78),
            (0.37, 0.75),
            (0.31, 0.3),
            (0.25, 0.1),
            (0.0, 0.1),
        ],
        40,
    );
    let saucer = lathe(
        &[
            (0.0, 0.0),
            (0.55, 0.0),
            (0.75, 0.05),
            (0.78, 0.07),
            (0.72, 0.07),
            (0.5, 0.04),
            (0.3, 0.06),
            (0.0, 0.06),
        ],
        40,
    );
    let c = primitive(&mut doc, &cup, glass);
    let s = primitive(&mut doc, &saucer, china);
    doc.push("meshes", json!({"name": "cup", "primitives": [c]}));
    doc.push("meshes", json!({"name": "saucer", "primitives": [s]}));
    finish(
        &mut doc,
        vec![
            json!({"name": "cup", "mesh": 0}),
            json!({"name": "saucer", "mesh": 1}),
        ],
    );
    doc
}

/// Reverse a mesh's winding and normals.
fn flip(mut m: MeshData) -> MeshData {
    for t in m.indices.chunks_exact_mut(3) {
        t.swap(1, 2);
    }
    for n in &mut m.normals {
        *n = n.map(|c| -c);
    }
    m
}

/// A small-parts scene: a big base with thin rails along two sides and two window frames on
/// a wall (parts a few line widths thick next to one that is many).
pub fn small_parts() -> Document {
    let mut doc = new_doc("small-parts");
    let stone = material(
        &mut doc,
        json!({"name": "stone", "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.68, 0.6, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.9}}),
    );
    let iron = material(
        &mut doc,
        json!({"name": "iron", "pbrMetallicRoughness": {"baseColorFactor": [0.25, 0.45, 0.6, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.5}}),
    );
    let wood = material(
        &mut doc,
        json!({"name": "wood", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.55, 0.3, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.7}}),
    );
    let v = glam::Vec3::new;
    // The base: a block 4 x 0.6 x 3, and a wall on it 3 x 1.4 x 0.3.
    let (p, n, i) = super::boxes(&[
        (v(0.0, 0.3, 0.0), v(2.0, 0.3, 1.5)),
        (v(-0.2, 1.3, -1.1), v(1.5, 0.7, 0.15)),
    ]);
    let base = super::primitive(&mut doc, &p, Some(&n), None, &i, stone);
    // Rails: posts 0.1 square every 0.5 along the front and right edges and two rails 0.08
    // and 0.06 thick (separate boxes: each its own part), and two window frames on the wall's
    // front face, bars 0.1 wide and 0.06 deep with a 0.05 mullion. At the conformance suite's
    // width (0.015 of the 5.4 m diagonal, 0.08) each is thinner than two line widths.
    let mut rails = Vec::new();
    for k in 0..8 {
        let x = -1.75 + 0.5 * k as f32;
        rails.push((v(x, 0.9, 1.3), v(0.05, 0.3, 0.05)));
    }
    rails.push((v(0.0, 1.2, 1.3), v(1.85, 0.04, 0.04)));
    rails.push((v(0.0, 0.9, 1.3), v(1.8, 0.03, 0.03)));
    for k in 0..5 {
        let z = -0.7 + 0.5 * k as f32;
        rails.push((v(1.8, 0.9, z), v(0.05, 0.3, 0.05)));
    }
    rails.push((v(1.8, 1.2, 0.3), v(0.04, 0.04, 1.05)));
    let (p, n, i) = super::boxes(&rails);
    let rail = super::primitive(&mut doc, &p, Some(&n), None, &i, iron);
    let mut frames = Vec::new();
    for cx in [-0.8f32, 0.45] {
        let (w, h, t) = (0.6f32, 0.7f32, 0.05f32);
        let z = -0.92;
        frames.push((v(cx, 1.3 + h / 2.0, z), v(w / 2.0 + t, t, 0.03)));
        frames.push((v(cx, 1.3 - h / 2.0, z), v(w / 2.0 + t, t, 0.03)));
        frames.push((v(cx - w / 2.0, 1.3, z), v(t, h / 2.0 - t, 0.03)));
        frames.push((v(cx + w / 2.0, 1.3, z), v(t, h / 2.0 - t, 0.03)));
        frames.push((v(cx, 1.3, z), v(0.025, h / 2.0 - t, 0.02)));
    }
    let (p, n, i) = super::boxes(&frames);
    let frame = super::primitive(&mut doc, &p, Some(&n), None, &i, wood);
    doc.push(
        "meshes",
        json!({"name": "yard", "primitives": [base, rail, frame]}),
    );
    finish(&mut doc, vec![json!({"name": "yard", "mesh": 0})]);
    doc
}

/// An open lid (a single-layer dome with a knob, open at its rim) seated in the opening of a
/// thick bowl: a shell that is the outside of a solid, not a card.
pub fn lid_in_bowl() -> Document {
    let mut doc = new_doc("lid-in-bowl");
    let glaze = material(
        &mut doc,
        json!({"name": "glaze", "pbrMetallicRoughness": {"baseColorFactor": [0.3, 0.55, 0.75, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.4}}),
    );
    let lid_mat = material(
        &mut doc,
        json!({"name": "lid", "pbrMetallicRoughness": {"baseColorFactor": [0.85, 0.75, 0.45, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.4}}),
    );
    // Bowl: outside from the foot up to the rim, inside back down (a closed solid).
    let mut profile = vec![(0.0, 0.0), (0.35, 0.0), (0.4, 0.05)];
    for k in 0..=8 {
        let a = PI / 2.0 * k as f64 / 8.0;
        profile.push((0.4 + 0.5 * a.sin(), 0.05 + 0.55 * (1.0 - a.cos())));
    }
    profile.push((0.86, 0.6));
    for k in (0..=8).rev() {
        let a = PI / 2.0 * k as f64 / 8.0;
        profile.push((0.4 + 0.46 * a.sin() - 0.02, 0.1 + 0.5 * (1.0 - a.cos())));
    }
    profile.push((0.0, 0.1));
    let bowl = lathe(&profile, 40);
    // Lid: from the knob's top down its side to its neck, then a spherical dome 50 degrees
    // across out to its open rim (r = 0.84, resting on the bowl's inner lip at y = 0.6). One
    // open, doubly curved sheet; the profile runs outward, so its faces are flipped to face up.
    let radius = 0.84 / 50f64.to_radians().sin();
    let centre = 0.6 - radius * 50f64.to_radians().cos();
    let mut lid = vec![
        (0.0, 1.1),
        (0.06, 1.095),
        (0.09, 1.07),
        (0.095, 1.04),
        (0.07, 1.01),
    ];
    let first = (0.06 / radius).asin();
    for k in 0..=14 {
        let a = first + (50f64.to_radians() - first) * k as f64 / 14.0;
        lid.push((radius * a.sin(), centre + radius * a.cos()));
    }
    let lid = flip(lathe(&lid, 40));
    let b = primitive(&mut doc, &bowl, glaze);
    let l = primitive(&mut doc, &lid, lid_mat);
    doc.push("meshes", json!({"name": "bowl", "primitives": [b]}));
    doc.push("meshes", json!({"name": "lid", "primitives": [l]}));
    finish(
        &mut doc,
        vec![
            json!({"name": "bowl", "mesh": 0}),
            json!({"name": "lid", "mesh": 1}),
        ],
    );
    doc
}

/// A pot (a closed solid: outside up from the foot, over the rim, inside down) whose opening is
/// `opening` across at height `rim`.
fn pot(foot: f64, belly: f64, opening: f64, rim: f64) -> MeshData {
    let mut profile = vec![(0.0, 0.0), (foot, 0.0)];
    for k in 1..=8 {
        let a = PI * f64::from(k) / 8.0;
        let r = opening + (belly - opening) * a.sin() + (foot - opening) * (1.0 - a / PI) * 0.3;
        profile.push((r, rim * f64::from(k) / 8.0));
    }
    profile.push((opening - 0.03, rim));
    profile.push((opening - 0.05, rim * 0.9));
    profile.push((0.0, rim * 0.9));
    lathe(&profile, 40)
}

/// A teapot-style pot with its lid: the lid is one open sheet (a dome 50 degrees across with a
/// knob on a thin neck) whose faces are wound inward, towards the pot, with a double-sided
/// material, as some exporters write lids: its winding says nothing about which side is out.
pub fn inward_lid() -> Document {
    let mut doc = new_doc("inward-lid");
    let glaze = material(
        &mut doc,
        json!({"name": "glaze", "pbrMetallicRoughness": {"baseColorFactor": [0.25, 0.5, 0.4, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.4}}),
    );
    let lid_mat = material(
        &mut doc,
        json!({"name": "lid", "doubleSided": true, "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.8, 0.5, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.4}}),
    );
    let body = pot(0.5, 0.85, 0.55, 0.8);
    let radius = 0.54 / 50f64.to_radians().sin();
    let centre = 0.8 - radius * 50f64.to_radians().cos();
    let mut lid = vec![
        (0.0, 1.08),
        (0.06, 1.075),
        (0.085, 1.05),
        (0.08, 1.02),
        (0.03, 1.0),
        (0.03, 0.97),
    ];
    let first = (0.04 / radius).asin();
    for k in 0..=12 {
        let a = first + (50f64.to_radians() - first) * f64::from(k) / 12.0;
        lid.push((radius * a.sin(), centre + radius * a.cos()));
    }
    // The profile runs outward and down: lathe's faces then face inward (towards the axis and
    // down into the pot), which is what this sample is about; no `flip`.
    let lid = lathe(&lid, 40);
    let b = primitive(&mut doc, &body, glaze);
    let l = primitive(&mut doc, &lid, lid_mat);
    doc.push("meshes", json!({"name": "pot", "primitives": [b]}));
    doc.push("meshes", json!({"name": "lid", "primitives": [l]}));
    finish(
        &mut doc,
        vec![
            json!({"name": "pot", "mesh": 0}),
            json!({"name": "lid", "mesh": 1}),
        ],
    );
    doc
}

/// A double-sided MASK quad whose `size` x `size` texture cuts out round leaves on stems a
/// 512th of the image wide (4 texels at 2048): the cut-out bake's benchmark (`celhull bench
/// --cutout`), too large for `assets/`.
pub fn mask_quad(size: u32) -> Document {
    let mut doc = new_doc("mask-quad");
    let tex = png(size, size, |u, v| {
        // Six stems across, each with a leaf every sixth of the height, alternating sides.
        let stem = (u * 6.0).floor();
        let x = (u * 6.0).fract() - 0.5;
        let on_stem = x.abs() < 6.0 / 1024.0;
        let row = (v * 6.0).floor();
        let y = (v * 6.0).fract() - 0.5;
        let side = if (stem + row) % 2.0 == 0.0 {
            0.22
        } else {
            -0.22
        };
        let leaf = ((x - side) / 0.2).powi(2) + (y / 0.32).powi(2) < 1.0;
        if on_stem || leaf {
            [60, 140, 50, 255]
        } else {
            [60, 140, 50, 0]
        }
    });
    let t = texture(
        &mut doc,
        "leaves",
        &tex,
        json!({"magFilter": 9729, "minFilter": 9987}),
    );
    let mat = material(
        &mut doc,
        json!({"name": "leaves", "alphaMode": "MASK", "doubleSided": true, "pbrMetallicRoughness": {"baseColorTexture": {"index": t}, "metallicFactor": 0.0, "roughnessFactor": 0.8}}),
    );
    let quad = grid(1.0, 1.0, 1, 1, |x, y| DVec3::new(x, y, 0.0));
    let p = primitive(&mut doc, &quad, mat);
    doc.push("meshes", json!({"name": "leaves", "primitives": [p]}));
    finish(&mut doc, vec![json!({"name": "leaves", "mesh": 0})]);
    doc
}

/// The real-art samples, by file name.
pub fn all() -> Vec<(&'static str, Document)> {
    vec![
        ("leaf-card.glb", leaf_card()),
        ("hair-cards.glb", hair_cards()),
        ("cutout-sphere.glb", cutout_sphere()),
        ("glass-cup.glb", glass_cup()),
        ("small-parts.glb", small_parts()),
        ("lid-in-bowl.glb", lid_in_bowl()),
        ("inward-lid.glb", inward_lid()),
    ]
}
