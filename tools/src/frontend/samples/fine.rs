//! Sample models of fine detail, each a feature thinner than the line next to one that is not:
//! a rope net of thin ribbons between two posts with thin necks, a cut-out solid with wide
//! see-through bands and holes, a double-sided lid wound inward with a knob on a pot, and a
//! potted plant of cut-out cards with stems a few texels wide.

use super::MeshData;
use super::art::{finish, grid, join, lathe, material, new_doc, png, primitive, texture};
use crate::asset::document::Document;
use glam::DVec3;
use serde_json::json;
use std::f64::consts::PI;

/// `m` with every position and normal moved by `f` (a rotation, with a translation for
/// positions only when `shift` is given).
fn moved(mut m: MeshData, f: impl Fn(DVec3) -> DVec3, shift: DVec3) -> MeshData {
    for p in &mut m.positions {
        let q = f(DVec3::from_array(p.map(f64::from))) + shift;
        *p = super::art::round3(q);
    }
    for n in &mut m.normals {
        *n = f(DVec3::from_array(n.map(f64::from))).as_vec3().to_array();
    }
    m
}

/// A post (a closed solid of revolution, 0.16 thick and 1.9 tall) with a thin neck (0.06
/// across) under a knob on top: one welded part whose neck is thinner than the line.
fn post() -> MeshData {
    lathe(
        &[
            (0.0, 0.0),
            (0.08, 0.0),
            (0.08, 1.9),
            (0.03, 1.94),
            (0.03, 2.02),
            (0.06, 2.05),
            (0.065, 2.1),
            (0.045, 2.15),
            (0.0, 2.16),
        ],
        24,
    )
}

/// A flat net in the plane z = 0, facing +z: strips 0.05 wide with square holes 0.07 across
/// between them (a pitch of 0.12), `columns` by `rows` strips from (`x0`, `y0`). One welded
/// sheet: every vertex lies on the edge of a hole.
fn net(x0: f64, y0: f64, columns: usize, rows: usize) -> MeshData {
    let (strip, pitch) = (0.05, 0.12);
    let breaks = |from: f64, n: usize| -> Vec<f64> {
        (0..n)
            .flat_map(|k| [from + pitch * k as f64, from + pitch * k as f64 + strip])
            .collect()
    };
    let (xs, ys) = (breaks(x0, columns), breaks(y0, rows));
    let mut m = MeshData {
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: Vec::new(),
        indices: Vec::new(),
    };
    for &y in &ys {
        for &x in &xs {
            m.positions.push(super::art::round3(DVec3::new(x, y, 0.0)));
            m.normals.push([0.0, 0.0, 1.0]);
        }
    }
    let row = xs.len() as u32;
    // Cell (i, j) lies between breaks i and i + 1: a strip where either index is even.
    for j in 0..ys.len() as u32 - 1 {
        for i in 0..row - 1 {
            if i % 2 == 0 || j % 2 == 0 {
                let (a, b) = (j * row + i, (j + 1) * row + i);
                m.indices.extend([a, a + 1, b + 1, a, b + 1, b]);
            }
        }
    }
    m
}

/// A rope net between two posts, as ship rigging is modelled: a flat net of strips 0.05 wide
/// with holes 0.07 across (closer than two of the suite's lines: they used to fill black), a
/// top rope as a closed tube 0.05 thick, and two posts whose necks are thinner than the line.
pub fn rope_net() -> Document {
    let mut doc = new_doc("rope-net");
    let wood = material(
        &mut doc,
        json!({"name": "wood", "pbrMetallicRoughness": {"baseColorFactor": [0.55, 0.35, 0.2, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.8}}),
    );
    let rope = material(
        &mut doc,
        json!({"name": "rope", "doubleSided": true, "pbrMetallicRoughness": {"baseColorFactor": [0.85, 0.75, 0.5, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.9}}),
    );
    let net = net(-0.93, 0.25, 16, 14);
    // The top rope: a closed tube 0.05 thick along x (a lathe about +y turned onto x).
    let tube: Vec<(f64, f64)> = [(0.0, -0.95), (0.025, -0.95), (0.025, 0.95), (0.0, 0.95)].into();
    let top = moved(
        lathe(&tube, 16),
        |p| DVec3::new(p.y, -p.x, p.z),
        DVec3::new(0.0, 1.93, 0.0),
    );
    let p = primitive(&mut doc, &post(), wood);
    let n = primitive(&mut doc, &net, rope);
    let t = primitive(&mut doc, &top, rope);
    doc.push("meshes", json!({"name": "post", "primitives": [p]}));
    doc.push("meshes", json!({"name": "net", "primitives": [n, t]}));
    finish(
        &mut doc,
        vec![
            json!({"name": "post.L", "mesh": 0, "translation": [-1.0, 0.0, 0.0]}),
            json!({"name": "post.R", "mesh": 0, "translation": [1.0, 0.0, 0.0]}),
            json!({"name": "net", "mesh": 1}),
        ],
    );
    doc
}

/// The alpha of the banded solid's texture at (u, v): three wide bands cut all round, and a
/// row of round holes in each of the two stripes between them.
fn bands_and_holes(u: f64, v: f64) -> bool {
    let band = [0.25, 0.5, 0.75].iter().any(|c| (v - c).abs() < 0.055);
    // Holes about 0.24 across on a unit sphere: the v extent of a stripe's middle, the u
    // extent stretched by the circumference there.
    let hole = [0.375, 0.625].iter().any(|&c| {
        let du = ((u * 8.0).fract() - 0.5) / 8.0;
        let stretch = (PI * c).sin() * 2.0;
        (du * stretch / 0.12).powi(2) + ((v - c) / 0.038).powi(2) < 1.0
    });
    !(band || hole)
}

/// A double-sided MASK sphere whose texture cuts three wide bands all round (each wider than
/// four lines: see-through) and round holes between them: every cut edge of the near wall
/// needs a line, above and below each band.
pub fn banded_cutout() -> Document {
    let mut doc = new_doc("banded-cutout");
    let tex = png(128, 128, |u, v| {
        if bands_and_holes(u, v) {
            [200, 90, 60, 255]
        } else {
            [60, 60, 200, 0]
        }
    });
    let t = texture(
        &mut doc,
        "bands and holes",
        &tex,
        json!({"magFilter": 9729, "minFilter": 9729, "wrapS": 10497, "wrapT": 33071}),
    );
    let mat = material(
        &mut doc,
        json!({"name": "banded", "alphaMode": "MASK", "doubleSided": true, "pbrMetallicRoughness": {"baseColorTexture": {"index": t}, "metallicFactor": 0.0, "roughnessFactor": 0.6}}),
    );
    let rings = 32;
    let profile: Vec<(f64, f64)> = (0..=rings)
        .map(|i| {
            let a = PI * f64::from(i) / f64::from(rings);
            (a.sin(), a.cos())
        })
        .rev()
        .collect();
    let mut sphere = lathe(&profile, 48);
    for uv in sphere.uvs.chunks_exact_mut(2) {
        uv[1] = 1.0 - uv[1];
    }
    let p = primitive(&mut doc, &sphere, mat);
    doc.push("meshes", json!({"name": "banded", "primitives": [p]}));
    finish(&mut doc, vec![json!({"name": "banded", "mesh": 0})]);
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

/// Whether texel (x, y) of a plant card's texture (32 x 88 texels, y down) is kept: stems 4
/// texels wide curving up from the bottom, each with a leaf at its top and one halfway up.
fn plant_texel(x: f64, y: f64) -> bool {
    let h = 88.0;
    // Stems: (base x, top y, sway), in texels.
    let stems = [(16.0, 10.0, 3.0), (9.0, 34.0, -3.0), (24.0, 26.0, 3.5)];
    stems.iter().any(|&(x0, top, sway)| {
        if y < top - 9.0 || y > h {
            return false;
        }
        let centre = |at: f64| x0 + sway * (PI * at).sin();
        let s = ((h - y) / (h - top)).clamp(0.0, 1.0);
        let stem = y >= top && (x - centre(s)).abs() < 2.0;
        let leaf = |at: f64, side: f64| {
            let (lx, ly) = (centre(at) + side, h - (h - top) * at);
            ((x - lx) / 4.5).powi(2) + ((y - ly) / 9.0).powi(2) < 1.0
        };
        stem || leaf(1.0, 0.0) || leaf(0.55, if sway > 0.0 { -5.0 } else { 5.0 })
    })
}

/// A potted plant: a pot (a closed solid) and three double-sided MASK cards side by side in one
/// plane, each a quad whose texture (about a texel a pixel in the suite's renders) cuts out
/// stems 4 texels wide with leaves on them: at the suite's width the line is 3 texels, which
/// used to be too few to limit (the stems came out black).
pub fn potted_plant() -> Document {
    let mut doc = new_doc("potted-plant");
    let (w, h) = (32u32, 88u32);
    let tex = png(w, h, |u, v| {
        let (x, y) = (u * f64::from(w), v * f64::from(h));
        if plant_texel(x, y) {
            [70, 150, 50, 255]
        } else {
            [70, 150, 50, 0]
        }
    });
    let t = texture(
        &mut doc,
        "stems",
        &tex,
        json!({"magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071}),
    );
    let leaves = material(
        &mut doc,
        json!({"name": "leaves", "alphaMode": "MASK", "doubleSided": true, "pbrMetallicRoughness": {"baseColorTexture": {"index": t}, "metallicFactor": 0.0, "roughnessFactor": 0.8}}),
    );
    let clay = material(
        &mut doc,
        json!({"name": "clay", "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.35, 0.2, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.9}}),
    );
    // Cards 0.24 x 0.66 (square texels), side by side in the plane z = 0, their feet in the pot.
    let cards: Vec<MeshData> = [-0.25, 0.0, 0.25]
        .iter()
        .map(|&x| {
            grid(0.24, 0.66, 1, 1, move |u, v| {
                DVec3::new(x + u, 0.63 + v, 0.0)
            })
        })
        .collect();
    let body = pot(0.3, 0.42, 0.38, 0.35);
    let c = primitive(&mut doc, &join(cards), leaves);
    let b = primitive(&mut doc, &body, clay);
    doc.push("meshes", json!({"name": "plant", "primitives": [c]}));
    doc.push("meshes", json!({"name": "pot", "primitives": [b]}));
    finish(
        &mut doc,
        vec![
            json!({"name": "plant", "mesh": 0}),
            json!({"name": "pot", "mesh": 1}),
        ],
    );
    doc
}

/// The fine-detail samples, by file name.
pub fn all() -> Vec<(&'static str, Document)> {
    vec![
        ("rope-net.glb", rope_net()),
        ("banded-cutout.glb", banded_cutout()),
        ("inward-lid.glb", inward_lid()),
        ("potted-plant.glb", potted_plant()),
    ]
}
