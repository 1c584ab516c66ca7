//! The line width artists ask for, on the bake's side: `--offset-attribute` writes each hull
//! vertex's offset as `_OUTLINE_OFFSET` (so that an engine can redraw the line at a constant
//! pixel width), and `--vrm-outline follow` bakes MToon's own outline as authored, for VRM 1.0
//! and 0.x. Checked with the independent reader of tests/common (no celhull code) and the
//! Khronos validator.

mod common;

use common::*;
use serde_json::{Value, json};
use std::path::PathBuf;

/// Every (hull primitive, body primitive) of `g`, as (mesh, hull, body) indices.
fn hulls(g: &Gltf) -> Vec<(usize, usize, usize)> {
    let meshes = g.json["meshes"].as_array().cloned().unwrap_or_default();
    (0..meshes.len())
        .flat_map(|m| {
            hull_pairs(&g.json, m)
                .into_iter()
                .map(move |(b, h)| (m, h, b))
        })
        .collect()
}

fn accessor_of(prim: &Value, name: &str) -> Option<usize> {
    prim["attributes"][name].as_u64().map(|a| a as usize)
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dist(a: [f32; 3], b: [f32; 3]) -> f32 {
    let d = sub(a, b);
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// For every hull vertex of `g` (baked with `--offset-attribute`), its position less its
/// `_OUTLINE_OFFSET` is a body vertex of the primitive it outlines, and for every morph target
/// its delta less the offset's delta is that body vertex's delta. Returns the hull vertices
/// checked and the largest offset length.
fn check_offsets(g: &Gltf, what: &str) -> (usize, f32) {
    let mut checked = 0;
    let mut longest = 0.0f32;
    for (m, h, b) in hulls(g) {
        let hull = &g.json["meshes"][m]["primitives"][h];
        let body = &g.json["meshes"][m]["primitives"][b];
        let offsets = accessor_of(hull, "_OUTLINE_OFFSET")
            .unwrap_or_else(|| panic!("{what}: mesh {m} hull {h} has no _OUTLINE_OFFSET"));
        let a = &g.json["accessors"][offsets];
        assert_eq!(
            (a["type"].as_str(), a["componentType"].as_u64()),
            (Some("VEC3"), Some(5126)),
            "{what}: a VEC3 float"
        );
        let p = g.vec3(accessor_of(hull, "POSITION").unwrap());
        let o = g.vec3(offsets);
        assert_eq!(p.len(), o.len(), "{what}: one offset per hull vertex");
        let q = g.vec3(accessor_of(body, "POSITION").unwrap());
        let scale = q
            .iter()
            .flatten()
            .fold(0.0f32, |s, c| s.max(c.abs()))
            .max(1e-6);
        // Each hull vertex's body vertex: the one at its position less its offset.
        let source: Vec<usize> = p
            .iter()
            .zip(&o)
            .map(|(p, o)| {
                let at = sub(*p, *o);
                let (best, d) = q
                    .iter()
                    .enumerate()
                    .map(|(i, q)| (i, dist(at, *q)))
                    .min_by(|x, y| x.1.total_cmp(&y.1))
                    .unwrap();
                assert!(
                    d <= 1e-5 * scale,
                    "{what}: mesh {m} hull {h}: position less offset is {d} from the nearest body vertex"
                );
                best
            })
            .collect();
        checked += p.len();
        longest = o.iter().map(|o| dist(*o, [0.0; 3])).fold(longest, f32::max);
        let targets = hull["targets"].as_array().cloned().unwrap_or_default();
        let body_targets = body["targets"].as_array().cloned().unwrap_or_default();
        assert_eq!(
            targets.len(),
            body_targets.len(),
            "{what}: one target per body target"
        );
        for (t, (ht, bt)) in targets.iter().zip(&body_targets).enumerate() {
            let dp = g.vec3(ht["POSITION"].as_u64().unwrap() as usize);
            let d_o = g.vec3(
                ht["_OUTLINE_OFFSET"]
                    .as_u64()
                    .unwrap_or_else(|| panic!("{what}: target {t} has no _OUTLINE_OFFSET"))
                    as usize,
            );
            let Some(body_delta) = bt["POSITION"].as_u64().map(|a| g.vec3(a as usize)) else {
                continue;
            };
            for (v, &s) in source.iter().enumerate() {
                let moved = sub(dp[v], d_o[v]);
                assert!(
                    dist(moved, body_delta[s]) <= 1e-5 * scale,
                    "{what}: mesh {m} hull {h} target {t} vertex {v}: the hull moves by {:?}, its offset by {:?}, the body by {:?}",
                    dp[v],
                    d_o[v],
                    body_delta[s]
                );
            }
        }
    }
    (checked, longest)
}

/// Models that exercise what the offset carries: a smooth solid, morph targets, a skin, cards
/// with rims (two-sided), MToon outlines with a width texture.
fn offset_models() -> Vec<PathBuf> {
    let mut models = vec![
        root().join("assets/knot.glb"),
        root().join("assets/hair-cards.glb"),
        root().join("assets/avatar.vrm"),
    ];
    if let Some(c) = corpus() {
        models.push(c.join("AnimatedMorphCube/AnimatedMorphCube.gltf"));
        models.push(c.join("Fox/Fox.glb"));
        models.push(c.join("MorphPrimitivesTest/MorphPrimitivesTest.gltf"));
    }
    models
}

#[test]
fn the_offset_attribute_is_the_offset_each_hull_vertex_got() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for model in offset_models() {
        let name = label(&model);
        let with = dir.path().join(format!("{name}.offsets.glb"));
        let plain = dir.path().join(format!("{name}.plain.glb"));
        let (g, _) = bake(&model, &with, &["--offset-attribute", "-q"]);
        let (p, _) = bake(&model, &plain, &["-q"]);
        let (checked, longest) = check_offsets(&g, &name);
        assert!(checked > 0 && longest > 0.0, "{name}: offsets checked");
        // Without the flag there is no attribute, and the hulls are the same.
        for (m, h, _) in hulls(&p) {
            let hull = &p.json["meshes"][m]["primitives"][h];
            assert!(
                accessor_of(hull, "_OUTLINE_OFFSET").is_none(),
                "{name}: no attribute unasked"
            );
            let with_hull = &g.json["meshes"][m]["primitives"][h];
            assert_eq!(
                p.vec3(accessor_of(hull, "POSITION").unwrap()),
                g.vec3(accessor_of(with_hull, "POSITION").unwrap()),
                "{name}: the attribute changes no hull position"
            );
        }
        // Stripped, both give back the same file.
        let (a, b) = (dir.path().join("a.glb"), dir.path().join("b.glb"));
        celhull_ok(&[
            "strip",
            with.to_str().unwrap(),
            "-o",
            a.to_str().unwrap(),
            "-q",
        ]);
        celhull_ok(&[
            "strip",
            plain.to_str().unwrap(),
            "-o",
            b.to_str().unwrap(),
            "-q",
        ]);
        assert_eq!(
            std::fs::read(&a).unwrap(),
            std::fs::read(&b).unwrap(),
            "{name}: strip"
        );
        // The same bytes on one thread and two.
        let one = dir.path().join(format!("{name}.one.glb"));
        bake(
            &model,
            &one,
            &["--offset-attribute", "-q", "--threads", "1"],
        );
        assert_eq!(
            std::fs::read(&one).unwrap(),
            std::fs::read(&with).unwrap(),
            "{name}: threads"
        );
        files.push((name, with, plain));
    }
    // The validator reports nothing the plain bake did not, and viewers are free to ignore it.
    let list: Vec<PathBuf> = files
        .iter()
        .flat_map(|(_, a, b)| [a.clone(), b.clone()])
        .collect();
    let results = validate(&list);
    for (i, (name, _, _)) in files.iter().enumerate() {
        let (with, plain) = (&results[2 * i], &results[2 * i + 1]);
        assert_eq!(with.errors, 0, "{name}: {:?}", with.messages);
        let codes = |v: &Validation| -> Vec<(String, Value)> {
            v.codes
                .iter()
                .map(|(k, c)| (k.clone(), c["severity"].clone()))
                .collect()
        };
        assert_eq!(
            codes(with),
            codes(plain),
            "{name}: the same validator codes"
        );
    }
}

#[test]
fn the_offset_attribute_is_a_file_setting_of_the_config_too() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("celhull.toml");
    std::fs::write(&config, "offset-attribute = true\n").unwrap();
    let out = dir.path().join("knot.glb");
    let knot = root().join("assets/knot.glb");
    celhull_ok(&[
        "bake",
        knot.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "-q",
    ]);
    let g = read_gltf(&out);
    assert!(check_offsets(&g, "config").0 > 0);
    let shown =
        String::from_utf8_lossy(&celhull(&["inspect", out.to_str().unwrap()]).stdout).into_owned();
    assert!(
        shown.contains("_OUTLINE_OFFSET"),
        "inspect says so: {shown}"
    );
    // A rule that names materials cannot set a file's setting.
    std::fs::write(
        &config,
        "[[rule]]\nmaterials = \"*\"\noffset-attribute = true\n",
    )
    .unwrap();
    let r = celhull(&[
        "bake",
        knot.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--force",
    ]);
    assert_eq!(
        r.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(String::from_utf8_lossy(&r.stderr).contains("offset-attribute"));
}

/// sRGB-free linear mix MToon's lighting mix gives: outline * mix(1, base, m).
fn mixed(outline: [f32; 3], base: [f32; 3], m: f32) -> [f32; 3] {
    [0, 1, 2].map(|i| outline[i] * (1.0 - m + m * base[i]))
}

/// The outline material's linear colour of hull `h` of mesh `m`.
fn outline_color(g: &Gltf, m: usize, h: usize) -> [f32; 3] {
    let material = g.json["meshes"][m]["primitives"][h]["material"]
        .as_u64()
        .unwrap() as usize;
    let f = &g.json["materials"][material]["pbrMetallicRoughness"]["baseColorFactor"];
    [0, 1, 2].map(|i| f[i].as_f64().unwrap() as f32)
}

/// The diagonal of the bounding box of every POSITION of `g`'s body primitives (the avatar's
/// bind pose is its rest pose, and its nodes only translate).
fn scene_diagonal(g: &Gltf) -> f32 {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for mesh in g.json["meshes"].as_array().unwrap() {
        for p in mesh["primitives"].as_array().unwrap() {
            if role(p).is_some() {
                continue;
            }
            let a = &g.json["accessors"][p["attributes"]["POSITION"].as_u64().unwrap() as usize];
            for k in 0..3 {
                lo[k] = lo[k].min(a["min"][k].as_f64().unwrap() as f32);
                hi[k] = hi[k].max(a["max"][k].as_f64().unwrap() as f32);
            }
        }
    }
    dist(hi, lo)
}

/// The sample avatar's materials (Skin 0, Cloth 1, Hair 2, Eye 3) and MToon outlines, as the
/// generator authors them (tools/src/frontend/samples/avatar.rs), in both VRM versions.
#[test]
fn follow_bakes_each_mtoon_outline_in_its_own_colour_and_width() {
    let dir = tempfile::tempdir().unwrap();
    const SPAN: f32 = 1.117_386_7; // the reference framing (README, VRM avatars)
    for (model, version) in [
        ("assets/avatar.vrm", "VRMC_materials_mtoon"),
        ("assets/avatar-vrm0.vrm", "VRM materialProperties"),
    ] {
        let input = root().join(model);
        let out = dir.path().join("follow.vrm");
        let (g, stderr) = bake(
            &input,
            &out,
            &["--vrm-outline", "follow", "--offset-attribute", "-v"],
        );
        let materials_of = |g: &Gltf| -> Vec<(usize, usize, u64)> {
            hulls(g)
                .into_iter()
                .map(|(m, h, b)| {
                    let body = g.json["meshes"][m]["primitives"][b]["material"].as_u64();
                    (m, h, body.unwrap())
                })
                .collect()
        };
        let outlined = materials_of(&g);
        let mut which: Vec<u64> = outlined.iter().map(|x| x.2).collect();
        which.sort();
        assert_eq!(
            which,
            vec![0, 0, 2],
            "{model}: the skin (body and face) and the hair get hulls, the cloth and eyes (outline none) none"
        );
        for name in ["Cloth", "Eye"] {
            assert!(
                stderr.contains(&format!("material \"{name}\" draws no MToon outline")),
                "{model}: -v says why {name} got none: {stderr}"
            );
        }
        assert!(stderr.contains(&format!("material \"Skin\" follows its {version} outline")));
        let diagonal = scene_diagonal(&g);
        for &(m, h, material) in &outlined {
            let mark = &g.json["meshes"][m]["primitives"][h]["extras"]["celhull"];
            let width = mark["width"].as_f64().unwrap() as f32;
            let color = outline_color(&g, m, h);
            let close = |a: [f32; 3], b: [f32; 3]| dist(a, b) < 2e-3;
            match material {
                0 => {
                    // worldCoordinates 0.004 m, the width texture's full and 96/255 values,
                    // colour (0.25, 0.1, 0.1) times the lit skin (1, 0.8, 0.7): mix 1.
                    assert!((width - 0.004).abs() < 1e-6, "{model}: skin width {width}");
                    let range = &mark["widthRange"];
                    let lo = range[0].as_f64().unwrap() as f32;
                    assert!(
                        (lo - 0.004 * 96.0 / 255.0).abs() < 1e-5,
                        "{model}: the width texture thins the skin's line to 96/255 of it: {range}"
                    );
                    assert!(mark.get("screenWidth").is_none());
                    let want = mixed([0.25, 0.1, 0.1], [1.0, 0.8, 0.7], 1.0);
                    assert!(
                        close(color, want),
                        "{model}: skin colour {color:?}, not {want:?}"
                    );
                }
                _ => {
                    // screenCoordinates 0.003 of the height, converted at the reference
                    // framing; colour (0.06, 0.02, 0.01) half mixed with the hair's (0.35, 0.2, 0.1).
                    assert_eq!(mark["screenWidth"].as_f64().map(|f| f as f32), Some(0.003));
                    let want_width = 0.003 * SPAN * diagonal;
                    assert!(
                        (width - want_width).abs() < 1e-3 * want_width,
                        "{model}: hair width {width}, not {want_width} (0.003 x {SPAN} x {diagonal})"
                    );
                    let want = mixed([0.06, 0.02, 0.01], [0.35, 0.2, 0.1], 0.5);
                    assert!(
                        close(color, want),
                        "{model}: hair colour {color:?}, not {want:?}"
                    );
                }
            }
        }
        // The bake record gives the reference framing of the screen width.
        let reference = &g.json["extras"]["celhull"]["screenReference"];
        assert_eq!(
            reference["fovYDegrees"],
            json!(40.0),
            "{model}: {reference}"
        );
        let height = reference["height"].as_f64().unwrap() as f32;
        assert!((height - SPAN * diagonal).abs() < 1e-3 * height);
        // The offsets follow the width texture: both the full and the thinned width.
        check_offsets(&g, model);
        let mut lengths: Vec<f32> = Vec::new();
        for &(m, h, material) in &outlined {
            if material == 0 {
                let hull = &g.json["meshes"][m]["primitives"][h];
                lengths.extend(
                    g.vec3(accessor_of(hull, "_OUTLINE_OFFSET").unwrap())
                        .into_iter()
                        .map(|o| dist(o, [0.0; 3])),
                );
            }
        }
        let near = |w: f32| lengths.iter().filter(|l| (**l - w).abs() < 2e-4).count();
        assert!(
            near(0.004) > 20 && near(0.004 * 96.0 / 255.0) > 20,
            "{model}: skin offsets of both widths: {} full, {} thinned of {}",
            near(0.004),
            near(0.004 * 96.0 / 255.0),
            lengths.len()
        );
        // `skip` (the default) still gives the MToon-outlined materials no hull, and `bake`
        // gives every material celhull's.
        let skip = dir.path().join("skip.vrm");
        let (s, _) = bake(&input, &skip, &["-q"]);
        let mut which: Vec<u64> = materials_of(&s).iter().map(|x| x.2).collect();
        which.sort();
        assert_eq!(which, vec![1, 3], "{model}: skip");
        let shown = String::from_utf8_lossy(&celhull(&["inspect", out.to_str().unwrap()]).stdout)
            .into_owned();
        assert!(
            shown.contains("0.003 of the screen height"),
            "{model}: inspect shows the screen width: {shown}"
        );
    }
}

#[test]
fn follow_on_the_corpus_mtoon_file_draws_what_its_author_drew() {
    let Some(c) = corpus() else {
        return;
    };
    // Its three MToon materials draw no outline (outlineWidthMode is absent: none).
    let input = c.join("MToonUVAnimationTest/VRMC_materials_mtoon_UV_Animation_Test.vrm");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("follow.vrm");
    let (g, stderr) = bake(&input, &out, &["--vrm-outline", "follow", "-v"]);
    assert!(
        hulls(&g).is_empty(),
        "no hull: MToon draws no outline there"
    );
    assert_eq!(
        stderr.matches("draws no MToon outline").count(),
        3,
        "-v says so for each: {stderr}"
    );
    let skipped = g.json["extras"]["celhull"]["skipped"].as_array().unwrap();
    assert!(skipped.iter().all(|s| s["why"] == "vrm-outline"));
    let (b, _) = bake(
        &input,
        &dir.path().join("bake.vrm"),
        &["--vrm-outline", "bake", "-q"],
    );
    assert_eq!(hulls(&b).len(), 3, "bake gives each celhull's line");
}

#[test]
fn follow_in_a_config_rule_follows_only_what_it_matches() {
    // A rule can follow MToon for some materials and keep celhull's line elsewhere.
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("celhull.toml");
    std::fs::write(
        &config,
        "vrm-outline = \"bake\"\n[[rule]]\nmaterials = \"Skin\"\nvrm-outline = \"follow\"\n",
    )
    .unwrap();
    let out = dir.path().join("a.vrm");
    let (g, _) = bake(
        &root().join("assets/avatar.vrm"),
        &out,
        &["--config", config.to_str().unwrap(), "-q"],
    );
    let widths: Vec<(u64, f64)> = hulls(&g)
        .into_iter()
        .map(|(m, h, b)| {
            let p = &g.json["meshes"][m]["primitives"];
            (
                p[b]["material"].as_u64().unwrap(),
                p[h]["extras"]["celhull"]["width"].as_f64().unwrap(),
            )
        })
        .collect();
    let of = |mat: u64| {
        widths
            .iter()
            .filter(|w| w.0 == mat)
            .map(|w| w.1)
            .collect::<Vec<_>>()
    };
    assert!(of(0).iter().all(|w| (w - 0.004).abs() < 1e-6), "{widths:?}");
    assert_eq!(of(2).len(), 1, "the hair: celhull's line (bake)");
    assert!((of(2)[0] - 0.004).abs() > 1e-4, "{widths:?}");
    assert_eq!(of(1).len(), 1, "the cloth: celhull's line");
}

/// A simplified hull keeps exact offsets: every vertex it keeps is one of the full hull's,
/// so its `_OUTLINE_OFFSET` still leads back to a body vertex.
#[test]
fn a_simplified_hull_keeps_its_offsets() {
    let dir = tempfile::tempdir().unwrap();
    let knot = dir.path().join("knot.glb");
    celhull::frontend::samples::torus_knot_document(20_000, "knot")
        .save(&knot, &celhull::SaveOptions::default())
        .unwrap();
    let out = dir.path().join("simplified.glb");
    let (full, _) = bake(
        &knot,
        &dir.path().join("full.glb"),
        &["--offset-attribute", "-q"],
    );
    let (g, _) = bake(
        &knot,
        &out,
        &["--offset-attribute", "--simplify-hull", "0.25", "-q"],
    );
    let triangles = |g: &Gltf| -> usize {
        hulls(g)
            .iter()
            .map(|&(m, h, _)| {
                let hull = &g.json["meshes"][m]["primitives"][h];
                g.json["accessors"][hull["indices"].as_u64().unwrap() as usize]["count"]
                    .as_u64()
                    .unwrap() as usize
                    / 3
            })
            .sum()
    };
    assert!(
        triangles(&g) * 10 <= triangles(&full) * 9,
        "simplified {} against {}",
        triangles(&g),
        triangles(&full)
    );
    let (checked, longest) = check_offsets(&g, "simplified knot");
    assert!(checked > 0 && longest > 0.0);
}
