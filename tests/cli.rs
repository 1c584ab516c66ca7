//! The command line as a user meets it: help, verbosity, inspect, in-place, output formats,
//! and every bake option doing what it says.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

fn robot() -> PathBuf {
    root().join("assets/robot.glb")
}

fn hulls(g: &Gltf) -> Vec<(usize, usize)> {
    (0..g.json["meshes"].as_array().map_or(0, |m| m.len()))
        .flat_map(|m| hull_pairs(&g.json, m).into_iter().map(move |(_, h)| (m, h)))
        .collect()
}

fn hull_positions(g: &Gltf, m: usize, h: usize) -> Vec<Vec3> {
    let acc = g.json["meshes"][m]["primitives"][h]["attributes"]["POSITION"]
        .as_u64()
        .unwrap() as usize;
    g.vec3(acc).into_iter().map(Vec3::from_array).collect()
}

/// A 1x1 PNG.
const PNG: &[u8] = &[
    0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A, 0x00, 0x00, 0x00, 0x0D, 0x49, 0x48, 0x44, 0x52,
    0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x06, 0x00, 0x00, 0x00, 0x1F, 0x15, 0xC4,
    0x89, 0x00, 0x00, 0x00, 0x0D, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9C, 0x63, 0xF8, 0xCF, 0xC0, 0xF0,
    0x1F, 0x00, 0x05, 0x00, 0x01, 0xFF, 0x89, 0x99, 0x3D, 0x1D, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45,
    0x4E, 0x44, 0xAE, 0x42, 0x60, 0x82,
];

#[test]
fn help_has_examples_and_exit_codes() {
    let out = celhull(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "Examples:",
        "celhull bake model.glb -o model.outlined.glb",
        "Exit status",
        "strip",
        "inspect",
        "bench",
    ] {
        assert!(text.contains(needle), "--help lacks {needle:?}:\n{text}");
    }
    let bake_help = String::from_utf8_lossy(&celhull(&["bake", "--help"]).stdout).into_owned();
    for flag in [
        "--width",
        "--width-frac",
        "--width-channel",
        "--color",
        "--hull-as",
        "--weld-epsilon",
        "--exclude-material",
        "--exclude-mesh",
        "--include-transparent",
        "--in-place",
        "--allow-external",
        "--stretch-edges",
    ] {
        assert!(bake_help.contains(flag), "bake --help lacks {flag}");
    }
}

#[test]
fn default_quiet_and_verbose_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.glb");
    let (_, stderr) = bake(&robot(), &out, &[]);
    assert!(stderr.contains("4 hulls on 2 meshes"), "{stderr}");
    let (_, quiet) = bake(&robot(), &out, &["-q"]);
    assert!(quiet.is_empty(), "-q printed: {quiet}");
    let (_, verbose) = bake(&robot(), &out, &["-v", "--exclude-material", "eye*"]);
    assert!(
        verbose.contains("note:") && verbose.contains("excluded by --exclude-material"),
        "{verbose}"
    );
    // Baking the baked file says that it replaced the old hulls.
    let again = dir.path().join("again.glb");
    let (_, replaced) = bake(&out, &again, &["-v"]);
    assert!(replaced.contains("replaced"), "{replaced}");
}

#[test]
fn inspect_reports_hulls_and_width() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.glb");
    bake(&robot(), &out, &["--width", "0.02"]);
    let text =
        String::from_utf8_lossy(&celhull(&["inspect", out.to_str().unwrap()]).stdout).into_owned();
    assert!(
        text.contains("HULL")
            && text.contains("hulls: 4 (104 triangles, 0.96x the body's)")
            && text.contains("width 0.020000"),
        "{text}"
    );
    let json_out = celhull(&["inspect", out.to_str().unwrap(), "--json"]);
    let summary: Value = serde_json::from_slice(&json_out.stdout).unwrap();
    assert_eq!(summary["totals"]["hulls"], 4);
    assert_eq!(summary["totals"]["outline_materials"], 1);
    assert_eq!(summary["totals"]["triangles"], 108);
    // 4 of them are internal walls (the robot's parts touch face to face): no hull there
    assert_eq!(summary["totals"]["hull_triangles"], 104);
    let ratio = summary["totals"]["hull_over_body"].as_f64().unwrap();
    let body = summary["totals"]["triangles"].as_f64().unwrap();
    assert!((ratio - 104.0 / body).abs() < 1e-9, "{ratio}");
    assert!((summary["width"].as_f64().unwrap() - 0.02).abs() < 1e-9);
    let plain: Value =
        serde_json::from_slice(&celhull(&["inspect", robot().to_str().unwrap(), "--json"]).stdout)
            .unwrap();
    assert_eq!(plain["totals"]["hulls"], 0);
}

#[test]
fn in_place_replaces_the_file_atomically_and_only_it() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("robot.glb");
    std::fs::copy(robot(), &file).unwrap();
    for _ in 0..2 {
        celhull_ok(&["bake", file.to_str().unwrap(), "--in-place", "-q"]);
        let g = read_gltf(&file);
        assert_eq!(hulls(&g).len(), 4, "hulls replaced, not added");
    }
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["robot.glb".to_string()]);
    celhull_ok(&["strip", file.to_str().unwrap(), "--in-place", "-q"]);
    assert_eq!(
        normalized(&read_gltf(&file)),
        normalized(&read_gltf(&robot()))
    );
}

fn textured_model(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir.join("tex")).unwrap();
    std::fs::write(dir.join("tex/dot.png"), PNG).unwrap();
    let mut b = Builder::new();
    let (p, i) = octahedron();
    let pos = b.floats(&p, 3);
    let uv: Vec<f32> = (0..6).flat_map(|k| [k as f32 / 6.0, 0.5]).collect();
    let uv = b.floats(&uv, 2);
    let idx = b.indices(&i);
    b.json["images"] = json!([{"uri": "tex/dot.png"}]);
    b.json["textures"] = json!([{"source": 0}]);
    let mat = b.material(
        json!({"name": "dotted", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}),
    );
    let mesh = b.mesh("gem", vec![json!({"attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "indices": idx, "material": mat})]);
    let node = b.node(json!({"mesh": mesh}));
    b.write(&dir.join("gem.gltf"), &[node])
}

#[test]
fn gltf_output_has_its_bin_and_images_beside_it_and_glb_embeds_them() {
    let dir = tempfile::tempdir().unwrap();
    let input = textured_model(&dir.path().join("in"));
    let out = dir.path().join("out/deeper/gem.outlined.gltf");
    let (g, _) = bake(&input, &out, &["-q"]);
    let folder = out.parent().unwrap();
    assert!(
        folder.join("gem.outlined.bin").is_file(),
        "no .bin beside the .gltf"
    );
    assert_eq!(
        std::fs::read(folder.join("tex/dot.png")).unwrap(),
        PNG,
        "image not copied beside the .gltf"
    );
    assert_eq!(g.json["buffers"][0]["uri"], "gem.outlined.bin");
    assert_eq!(g.json["images"][0]["uri"], "tex/dot.png");
    let glb = dir.path().join("gem.glb");
    let (g2, _) = bake(&input, &glb, &["-q"]);
    let image = &g2.json["images"][0];
    assert!(image.get("uri").is_none() && image["mimeType"] == "image/png");
    assert_eq!(g2.view(image["bufferView"].as_u64().unwrap() as usize), PNG);
    let reports = validate(&[out.clone(), glb.clone()]);
    for r in reports {
        assert!(r.problem_codes().is_empty(), "{}: {:?}", r.file, r.messages);
    }
    let before = normalized(&read_gltf(&input));
    assert!(lost(&before, &normalized(&g)).is_empty());
    assert!(lost(&before, &normalized(&g2)).is_empty());
}

#[test]
fn hull_as_mesh_puts_the_outline_on_child_nodes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.glb");
    let (g, _) = bake(&robot(), &out, &["--hull-as", "mesh", "-q"]);
    let meshes = g.json["meshes"].as_array().unwrap();
    assert_eq!(meshes.len(), 4);
    assert!(
        meshes[..2].iter().all(|m| m["primitives"]
            .as_array()
            .unwrap()
            .iter()
            .all(|p| role(p).is_none())),
        "body meshes untouched"
    );
    let nodes = g.json["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), 6);
    for (i, body) in nodes[..3].iter().enumerate() {
        let child = body["children"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_u64().unwrap() as usize)
            .find(|&c| role(&nodes[c]) == Some("hull-node"));
        let child = child.unwrap_or_else(|| panic!("nodes[{i}] has no hull child"));
        let hull_mesh = nodes[child]["mesh"].as_u64().unwrap() as usize;
        assert_eq!(role(&meshes[hull_mesh]), Some("hull"));
        assert!(nodes[child].get("translation").is_none() && nodes[child].get("scale").is_none());
    }
    let reports = validate(std::slice::from_ref(&out));
    assert!(
        reports[0].problem_codes().is_empty(),
        "{:?}",
        reports[0].messages
    );
    let stripped = dir.path().join("s.glb");
    celhull_ok(&[
        "strip",
        out.to_str().unwrap(),
        "-o",
        stripped.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(
        normalized(&read_gltf(&stripped)),
        normalized(&read_gltf(&robot()))
    );
}

/// An octahedron shown by nodes with `transforms`, baked with `width`; returns the baked file.
fn scaled_octahedra(dir: &Path, transforms: &[Value], extra: &[&str]) -> (Gltf, String) {
    let mut b = Builder::new();
    let (p, i) = octahedron();
    let pos = b.floats(&p, 3);
    let idx = b.indices(&i);
    let mesh = b.mesh(
        "oct",
        vec![json!({"attributes": {"POSITION": pos}, "indices": idx})],
    );
    let mut roots = Vec::new();
    for t in transforms {
        let mut n = t.clone();
        n["mesh"] = json!(mesh);
        roots.push(b.node(n));
    }
    let input = b.write(&dir.join("oct.gltf"), &roots);
    bake(&input, &dir.join("oct.glb"), extra)
}

#[test]
fn width_is_in_world_space_whatever_the_node_scale() {
    for t in [
        json!({"scale": [2.0, 2.0, 2.0]}),
        json!({"scale": [1.0, 3.0, 0.5], "rotation": [0.0, 0.3826834, 0.0, 0.9238795]}),
        json!({"scale": [-2.0, 2.0, 2.0]}),
        json!({"matrix": [1.0, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]}),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let (g, _) = scaled_octahedra(
            dir.path(),
            std::slice::from_ref(&t),
            &["--width", "0.1", "-q"],
        );
        let m: Mat4 = local_matrix(&g.json["nodes"][0]);
        let body: Vec<Vec3> = g
            .vec3(0)
            .into_iter()
            .map(|p| m.transform_point3(Vec3::from_array(p)))
            .collect();
        let hull = hull_positions(&g, 0, 1);
        assert_eq!(hull.len(), 6);
        for h in hull {
            let hw = m.transform_point3(h);
            let d = body
                .iter()
                .map(|b| (hw - *b).length())
                .fold(f32::INFINITY, f32::min);
            assert!(
                (d - 0.1).abs() < 1e-3,
                "{t}: hull vertex {h} is {d} from the body in world space"
            );
            // And outward: further from the centre than the body vertex it came from.
            let nearest = body
                .iter()
                .min_by(|a, b| (hw - **a).length().total_cmp(&(hw - **b).length()))
                .unwrap();
            assert!(
                hw.length() > nearest.length(),
                "{t}: hull vertex goes inward"
            );
        }
    }
}

#[test]
fn a_mesh_shown_at_two_scales_warns_and_names_the_other_node() {
    let dir = tempfile::tempdir().unwrap();
    let (_, stderr) = scaled_octahedra(
        dir.path(),
        &[
            json!({"name": "small"}),
            json!({"name": "big", "scale": [3.0, 3.0, 3.0]}),
        ],
        &["--width", "0.1"],
    );
    assert!(
        stderr.contains("warning")
            && stderr.contains("nodes[1] \"big\"")
            && stderr.contains("nodes[0] \"small\""),
        "{stderr}"
    );
    let dir = tempfile::tempdir().unwrap();
    let (_, quiet) = scaled_octahedra(
        dir.path(),
        &[
            json!({}),
            json!({"translation": [3.0, 0.0, 0.0], "rotation": [0.0, 0.0, std::f32::consts::FRAC_1_SQRT_2, std::f32::consts::FRAC_1_SQRT_2]}),
        ],
        &["--width", "0.1"],
    );
    assert!(
        !quiet.contains("warning"),
        "same scale, no warning: {quiet}"
    );
}

#[test]
fn width_fraction_is_of_the_scene_diagonal() {
    let dir = tempfile::tempdir().unwrap();
    // Octahedron diagonal: from (-1,-1,-1) to (1,1,1) = 2*sqrt(3); scaled by 2 in the scene.
    let (g, _) = scaled_octahedra(
        dir.path(),
        &[json!({"scale": [2.0, 2.0, 2.0]})],
        &["--width-frac", "0.01", "-q"],
    );
    let width = g
        .json
        .pointer("/extras/celhull/width")
        .unwrap()
        .as_f64()
        .unwrap();
    assert!((width - 0.01 * 4.0 * 3f64.sqrt()).abs() < 1e-6, "{width}");
    let (g, _) = scaled_octahedra(dir.path(), &[json!({})], &["-q"]);
    let default = g
        .json
        .pointer("/extras/celhull/width")
        .unwrap()
        .as_f64()
        .unwrap();
    assert!(
        (default - 0.005 * 2.0 * 3f64.sqrt()).abs() < 1e-6,
        "default width {default}"
    );
}

#[test]
fn width_channel_scales_the_line_per_vertex() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::new();
    let (p, i) = octahedron();
    let pos = b.floats(&p, 3);
    // Alpha 0 at +X (no line there), 0.5 at -X, 1 elsewhere; red 1 everywhere.
    let colors: Vec<f32> = (0..6)
        .flat_map(|k| [1.0, 0.0, 0.0, [0.0, 0.5, 1.0, 1.0, 1.0, 1.0][k]])
        .collect();
    let col = b.floats(&colors, 4);
    let idx = b.indices(&i);
    let mesh = b.mesh(
        "oct",
        vec![json!({"attributes": {"POSITION": pos, "COLOR_0": col}, "indices": idx})],
    );
    let node = b.node(json!({"mesh": mesh}));
    let input = b.write(&dir.path().join("c.gltf"), &[node]);
    let (g, _) = bake(
        &input,
        &dir.path().join("a.glb"),
        &["--width", "0.2", "--width-channel", "a", "-q"],
    );
    let h = hull_positions(&g, 0, 1);
    let at = |target: Vec3| {
        h.iter()
            .map(|x| (*x - target).length())
            .fold(f32::INFINITY, f32::min)
    };
    assert!(at(Vec3::X) < 1e-6, "alpha 0: the hull stays on the surface");
    assert!((at(-Vec3::X) - 0.1).abs() < 1e-4, "alpha 0.5: half width");
    assert!((at(Vec3::Y) - 0.2).abs() < 1e-4, "alpha 1: full width");
    let (g, _) = bake(
        &input,
        &dir.path().join("r.glb"),
        &["--width", "0.2", "--width-channel", "r", "-q"],
    );
    assert!(
        (hull_positions(&g, 0, 1)
            .iter()
            .map(|x| (*x - Vec3::X).length())
            .fold(f32::INFINITY, f32::min)
            - 0.2)
            .abs()
            < 1e-4
    );
    // Green is 0 everywhere: no line anywhere, so no hull at all.
    let (g, stderr) = bake(
        &input,
        &dir.path().join("g.glb"),
        &["--width", "0.2", "--width-channel", "g"],
    );
    assert!(
        hulls(&g).is_empty() && stderr.contains("no hull"),
        "{stderr}"
    );
}

#[test]
fn outline_material_is_unlit_single_sided_and_coloured() {
    let dir = tempfile::tempdir().unwrap();
    let (g, _) = bake(
        &robot(),
        &dir.path().join("r.glb"),
        &["--color", "#FF0000", "-q"],
    );
    let (m, h) = hulls(&g)[0];
    let material = &g.json["materials"][g.json["meshes"][m]["primitives"][h]["material"]
        .as_u64()
        .unwrap() as usize];
    assert_eq!(role(material), Some("outline"));
    assert_eq!(material["doubleSided"], false);
    assert!(material.get("alphaMode").is_none_or(|a| a == "OPAQUE"));
    assert!(
        material
            .pointer("/extensions/KHR_materials_unlit")
            .is_some()
    );
    assert_eq!(
        material
            .pointer("/pbrMetallicRoughness/baseColorFactor")
            .unwrap(),
        &json!([1.0, 0.0, 0.0, 1.0])
    );
    assert_eq!(
        material
            .pointer("/pbrMetallicRoughness/metallicFactor")
            .unwrap(),
        0.0
    );
    assert_eq!(
        material
            .pointer("/pbrMetallicRoughness/roughnessFactor")
            .unwrap(),
        1.0
    );
    assert!(
        g.json["extensionsUsed"]
            .as_array()
            .unwrap()
            .contains(&json!("KHR_materials_unlit"))
    );
    assert!(
        g.json.get("extensionsRequired").is_none(),
        "unlit must not be required"
    );
    // One material per distinct colour: black by default, shared by all hulls.
    let (g, _) = bake(&robot(), &dir.path().join("b.glb"), &["-q"]);
    let outlines: Vec<&Value> = g.json["materials"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| role(m) == Some("outline"))
        .collect();
    assert_eq!(outlines.len(), 1);
    assert_eq!(
        outlines[0]
            .pointer("/pbrMetallicRoughness/baseColorFactor")
            .unwrap(),
        &json!([0.0, 0.0, 0.0, 1.0])
    );
    // auto: each body material's colour, darkened.
    let (g, _) = bake(
        &robot(),
        &dir.path().join("a.glb"),
        &["--color", "auto", "-q"],
    );
    let outlines: Vec<&Value> = g.json["materials"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| role(m) == Some("outline"))
        .collect();
    assert_eq!(
        outlines.len(),
        3,
        "steel, paint and eyes give three outline colours"
    );
    for (m, h) in hulls(&g) {
        let hp = &g.json["meshes"][m]["primitives"][h];
        let body = &g.json["meshes"][m]["primitives"][hp
            .pointer("/extras/celhull/body")
            .unwrap()
            .as_u64()
            .unwrap() as usize];
        let base = g.json["materials"][body["material"].as_u64().unwrap() as usize]
            .pointer("/pbrMetallicRoughness/baseColorFactor")
            .unwrap()
            .clone();
        let outline = g.json["materials"][hp["material"].as_u64().unwrap() as usize]
            .pointer("/pbrMetallicRoughness/baseColorFactor")
            .unwrap()
            .clone();
        for k in 0..3 {
            let (b, o) = (base[k].as_f64().unwrap(), outline[k].as_f64().unwrap());
            assert!(o < b && o > 0.0, "auto colour {o} is not a darkened {b}");
        }
    }
}

#[test]
fn exclusions_and_transparency() {
    let dir = tempfile::tempdir().unwrap();
    let (g, _) = bake(
        &robot(),
        &dir.path().join("a.glb"),
        &["--exclude-material", "eye?", "-q"],
    );
    assert_eq!(hulls(&g).len(), 3);
    let (g, _) = bake(
        &robot(),
        &dir.path().join("b.glb"),
        &["--exclude-mesh", "robot a*", "-q"],
    );
    assert_eq!(hulls(&g).iter().filter(|(m, _)| *m == 1).count(), 0);
    assert_eq!(hulls(&g).len(), 3);
    // A BLEND material: no hull unless asked for.
    let mut b = Builder::new();
    let (p, i) = octahedron();
    let pos = b.floats(&p, 3);
    let idx = b.indices(&i);
    let glass = b.material(json!({"name": "glass", "alphaMode": "BLEND", "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.3]}}));
    let mesh = b.mesh(
        "oct",
        vec![json!({"attributes": {"POSITION": pos}, "indices": idx, "material": glass})],
    );
    let node = b.node(json!({"mesh": mesh}));
    let input = b.write(&dir.path().join("glass.gltf"), &[node]);
    let (g, stderr) = bake(&input, &dir.path().join("g.glb"), &["-v", "--width", "0.1"]);
    assert!(
        hulls(&g).is_empty() && stderr.contains("transparent"),
        "{stderr}"
    );
    let (g, _) = bake(
        &input,
        &dir.path().join("t.glb"),
        &["--include-transparent", "--width", "0.1", "-q"],
    );
    assert_eq!(hulls(&g).len(), 1);
}

#[test]
fn strips_fans_points_and_lines() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::new();
    // A quad as a strip (0,1,2,3) and, beside it, as a fan (0,1,2,3), counter-clockwise,
    // facing +z. Both are single-sided cards, which get a rim along their open edges.
    let strip = b.floats(
        &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0],
        3,
    );
    let fan = b.floats(
        &[2.0, 0.0, 0.0, 3.0, 0.0, 0.0, 3.0, 1.0, 0.0, 2.0, 1.0, 0.0],
        3,
    );
    let mesh = b.mesh(
        "modes",
        vec![
            json!({"attributes": {"POSITION": strip}, "mode": 5}),
            json!({"attributes": {"POSITION": fan}, "mode": 6}),
            json!({"attributes": {"POSITION": fan}, "mode": 1}),
            json!({"attributes": {"POSITION": fan}, "mode": 0}),
        ],
    );
    let node = b.node(json!({"mesh": mesh}));
    let input = b.write(&dir.path().join("modes.gltf"), &[node]);
    let (g, stderr) = bake(&input, &dir.path().join("m.glb"), &["-v", "--width", "0.1"]);
    assert!(
        stderr.contains("primitive 2: mode Lines has no surface")
            && stderr.contains("primitive 3: mode Points"),
        "{stderr}"
    );
    let pairs = hull_pairs(&g.json, 0);
    assert_eq!(pairs.iter().map(|p| p.0).collect::<Vec<_>>(), vec![0, 1]);
    for (_, h) in pairs {
        let hp = &g.json["meshes"][0]["primitives"][h];
        assert!(
            hp.get("mode").is_none_or(|m| m == 4),
            "hulls are triangle lists"
        );
        let pos = hull_positions(&g, 0, h);
        let tris = g.triangles(0, h);
        assert_eq!(
            tris.len(),
            10,
            "the quad behind, and a rim quad on each of its four open edges"
        );
        for t in tris {
            let [a, b2, c] = t.map(|i| pos[i as usize]);
            assert!(
                (b2 - a).cross(c - a).z > 0.0,
                "a card's hull and rim face like the card, that is like a correctly converted strip or fan"
            );
        }
        assert!(
            pos.iter()
                .all(|p| p.z.abs() < 1e-6 || (p.z + 0.1).abs() < 1e-6),
            "the rim lies in the card's plane, the rest behind it"
        );
    }
}

/// How far the outer edge of a two-sided card's flat rim band sits off the card's plane towards
/// the side it faces, at `--width 0.1` (celhull's RIM_SIDE_GAP of the distance behind): so that
/// a ray tracer meets the band facing it first, where the two sides' bands share the plane.
const RIM_LIFT: f32 = 0.001;

/// A one-triangle card in the z = 0 plane facing +z, baked with `args`.
fn card(dir: &Path, name: &str, double_sided: bool, args: &[&str]) -> Gltf {
    let mut b = Builder::new();
    let pos = b.floats(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], 3);
    let mat = b.material(json!({"name": "leaf", "doubleSided": double_sided}));
    let mesh = b.mesh(
        "card",
        vec![json!({"attributes": {"POSITION": pos}, "material": mat})],
    );
    let node = b.node(json!({"mesh": mesh}));
    let input = b.write(&dir.join(format!("{name}.gltf")), &[node]);
    bake(&input, &dir.join(format!("{name}.glb")), args).0
}

fn facing_z(g: &Gltf, h: usize) -> Vec<f32> {
    let pos = hull_positions(g, 0, h);
    g.triangles(0, h)
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| pos[i as usize]);
            (b - a).cross(c - a).z.signum()
        })
        .collect()
}

#[test]
fn cards_get_a_hull_behind_them_and_a_rim_in_their_plane() {
    // Seen from behind, a single-sided card shows nothing: an inverted hull there would be a
    // black card. A card's hull goes behind it instead, winding kept (hidden by the card from the
    // front, culled from behind), plus a rim: a quad on each open edge reaching the width out in
    // the card's plane, facing like the card, so the outline shows from the front at any angle.
    let dir = tempfile::tempdir().unwrap();
    for stretch in ["1", "3"] {
        let g = card(
            dir.path(),
            &format!("one{stretch}"),
            false,
            &["--width", "0.1", "--stretch-edges", stretch, "-q"],
        );
        let p = hull_positions(&g, 0, 1);
        assert_eq!(
            p.len(),
            9,
            "three corners behind, on and beyond the card: {p:?}"
        );
        assert_eq!(
            p.iter().filter(|q| (q.z + 0.1).abs() < 1e-6).count(),
            3,
            "behind: {p:?}"
        );
        assert_eq!(
            p.iter().filter(|q| q.z == 0.0).count(),
            6,
            "the rim, exactly in the plane (out of it, it would face a viewer behind): {p:?}"
        );
        assert!(
            p.iter().any(|q| q.truncate().length() < 1e-6),
            "the rim starts on the card's corner"
        );
        let out = p
            .iter()
            .find(|q| q.x < 0.0 && q.y < 0.0 && q.z == 0.0)
            .expect("a vertex beyond the corner");
        assert!(
            (out.truncate() - glam::Vec2::splat(-0.1)).length() < 1e-4,
            "mitered at the right-angled corner, so that the band along each edge is the width: {out}"
        );
        let facing = facing_z(&g, 1);
        assert_eq!(
            facing.len(),
            7,
            "the card behind, and two triangles on each of its three edges"
        );
        assert!(
            facing.iter().all(|&f| f > 0.0),
            "everything faces like the card: {facing:?}"
        );
    }
    // `--stretch-edges 0`: no lines at open edges, so a card keeps only its hull behind it.
    let plain = card(
        dir.path(),
        "plain",
        false,
        &["--width", "0.1", "--stretch-edges", "0", "-q"],
    );
    let p = hull_positions(&plain, 0, 1);
    assert!(
        p.len() == 3 && p.iter().all(|q| (q.z + 0.1).abs() < 1e-6),
        "{p:?}"
    );
    // A double-sided card is seen from both sides: a hull behind each side, a rim facing both
    // ways, each with a second band folded out of the plane towards the side it faces.
    let both = card(dir.path(), "both", true, &["--width", "0.1", "-q"]);
    let p = hull_positions(&both, 0, 1);
    // 3 + 3 behind the two sides, 3 + 3 + 3 for each side's rim (inner edge, flat band's outer
    // edge, folded band's outer edge): the two rims of an edge have vertices of their own, since
    // Blender's importer keeps only one of two faces on the same vertices.
    assert_eq!(p.len(), 24);
    let at = |z: f32| p.iter().filter(|q| (q.z - z).abs() < 1e-5).count();
    let fold = 0.1 * std::f32::consts::FRAC_1_SQRT_2;
    assert_eq!(at(-0.1), 3, "behind the front side: {p:?}");
    assert_eq!(
        (at(0.0), at(RIM_LIFT), at(-RIM_LIFT)),
        (6, 3, 3),
        "both rims' inner edges on the card, their flat bands' outer edges a hair towards the side each faces: {p:?}"
    );
    assert_eq!(
        (at(fold), at(-fold)),
        (3 + 3, 3),
        "behind the back side (tilted out at the open edges), and the two folds: {p:?}"
    );
    let facing = facing_z(&both, 1);
    assert_eq!(facing.len(), 26);
    assert_eq!(facing.iter().filter(|&&f| f > 0.0).count(), 13);
    let mut faces: Vec<[u32; 3]> = both
        .triangles(0, 1)
        .iter()
        .map(|t| {
            let mut t = *t;
            t.sort_unstable();
            t
        })
        .collect();
    faces.sort_unstable();
    let before = faces.len();
    faces.dedup();
    assert_eq!(faces.len(), before, "no two triangles on the same vertices");
}

/// The hull triangles (world = mesh space here) of mesh 0's hull primitive.
fn hull_triangles(g: &Gltf) -> Vec<[Vec3; 3]> {
    let pos = hull_positions(g, 0, 1);
    g.triangles(0, 1)
        .iter()
        .map(|t| t.map(|i| pos[i as usize]))
        .collect()
}

/// How wide, on screen, the line is beyond a card's edge at `at` (a point on the edge, `out`
/// the outward direction in the card's plane), seen from far away along `eye` (unit, from the
/// card towards the viewer): the longest stretch out from the edge, perpendicular to it on
/// screen, over which every ray meets a hull triangle that faces the viewer.
fn line_width_on_screen(hull: &[[Vec3; 3]], at: Vec3, out: Vec3, eye: Vec3, width: f32) -> f32 {
    let across = (out - eye * out.dot(eye)).normalize();
    let hits = |origin: Vec3| {
        hull.iter().any(|&[a, b, c]| {
            let n = (b - a).cross(c - a);
            if n.dot(eye) <= 0.0 {
                return false; // culled
            }
            // Moller-Trumbore, ray origin + t * -eye.
            let dir = -eye;
            let (e1, e2) = (b - a, c - a);
            let p = dir.cross(e2);
            let det = e1.dot(p);
            let s = origin - a;
            let u = s.dot(p) / det;
            let q = s.cross(e1);
            let v = dir.dot(q) / det;
            u >= 0.0 && v >= 0.0 && u + v <= 1.0 && e2.dot(q) / det > 0.0
        })
    };
    let steps = 200;
    let mut covered = 0.0;
    for k in 1..=steps {
        let d = 2.0 * width * k as f32 / steps as f32;
        if !hits(at + across * d + eye * 10.0) {
            break;
        }
        covered = d;
    }
    covered
}

#[test]
fn a_two_sided_cards_rim_keeps_its_width_at_a_grazing_angle() {
    // A unit quad card facing +z, seen from the +x side: its edge at x = 0 is the far edge.
    // Its flat rim band is foreshortened there to cos(angle) of the width (a sixth at 80
    // degrees, under a pixel for a 3-pixel line); a two-sided card's rim has a second band
    // folded out of the plane that keeps it near the width.
    let dir = tempfile::tempdir().unwrap();
    let quad = |name: &str, double_sided: bool| {
        let mut b = Builder::new();
        let pos = b.floats(
            &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0],
            3,
        );
        let idx = b.indices(&[0, 1, 2, 0, 2, 3]);
        let mat = b.material(json!({"name": "sign", "doubleSided": double_sided}));
        let mesh = b.mesh(
            "card",
            vec![json!({"attributes": {"POSITION": pos}, "indices": idx, "material": mat})],
        );
        let node = b.node(json!({"mesh": mesh}));
        let input = b.write(&dir.path().join(format!("{name}.gltf")), &[node]);
        let g = bake(
            &input,
            &dir.path().join(format!("{name}.glb")),
            &["--width", "0.1", "-q"],
        )
        .0;
        hull_triangles(&g)
    };
    let w = 0.1;
    let eye = |deg: f32| {
        let a = deg.to_radians();
        Vec3::new(a.sin(), 0.0, a.cos())
    };
    let (far, far_out) = (Vec3::new(0.0, 0.5, 0.0), Vec3::NEG_X);
    let (near, near_out) = (Vec3::new(1.0, 0.5, 0.0), Vec3::X);
    let corner = Vec3::new(0.0, 0.02, 0.0);
    for (name, two_sided) in [("one", false), ("two", true)] {
        let hull = quad(name, two_sided);
        // Seen straight on, the full width along every edge, up to the corners (the rim is
        // mitered there: without it, a quad's rim was 0.71 of the width all along).
        for (at, out) in [(far, far_out), (near, near_out), (corner, far_out)] {
            let seen = line_width_on_screen(&hull, at, out, Vec3::Z, w);
            assert!(seen >= 0.98 * w, "{name}: {seen} straight on at {at}");
        }
        // At 80 degrees off the normal, the near edge keeps its line from the layer behind.
        let seen = line_width_on_screen(&hull, near, near_out, eye(80.0), w);
        assert!(seen >= 0.9 * w, "{name}: near edge {seen}");
        let far_seen = line_width_on_screen(&hull, far, far_out, eye(80.0), w);
        if two_sided {
            // Folded 45 degrees: cos(35) = 0.82 of the width at 80 degrees, and no less than
            // 0.71 at any angle.
            assert!(far_seen >= 0.75 * w, "two-sided far edge at 80: {far_seen}");
            for deg in [30.0, 45.0, 60.0, 70.0, 85.0, 89.0] {
                let seen = line_width_on_screen(&hull, far, far_out, eye(deg), w);
                assert!(seen >= 0.69 * w, "two-sided far edge at {deg}: {seen}");
            }
        } else {
            // A single-sided card keeps the flat band (cos 80 = 0.17 of the width): the whole
            // hull faces +z exactly, so that no viewer behind the card sees any of it.
            assert!(
                (far_seen - w * 80f32.to_radians().cos()).abs() < 0.02 * w,
                "single-sided far edge at 80: {far_seen}"
            );
            for [a, b, c] in &hull {
                let n = (*b - *a).cross(*c - *a).normalize();
                assert!(
                    n.z > 0.9999,
                    "a hull triangle facing {n} would show from behind"
                );
            }
        }
    }
}

#[test]
fn near_welding_closes_small_gaps() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::new();
    // Two triangles of a quad whose shared edge is 1e-5 apart.
    let pos = b.floats(
        &[
            0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.00001, 0.0, 0.0, 1.0, 1.00001, 0.0, 0.0,
            1.0, 0.0,
        ],
        3,
    );
    let idx = b.indices(&[0, 1, 2, 3, 4, 5]);
    let mesh = b.mesh(
        "quad",
        vec![json!({"attributes": {"POSITION": pos}, "indices": idx})],
    );
    let node = b.node(json!({"mesh": mesh}));
    let input = b.write(&dir.path().join("q.gltf"), &[node]);
    // The quad is a card: its hull lies behind it, with a rim along its open edges: three
    // vertices per corner. Apart, the two triangles have six corners and six open edges; welded,
    // four and four (the diagonal is shared and gets no rim).
    let (exact, _) = bake(&input, &dir.path().join("e.glb"), &["--width", "0.1", "-q"]);
    assert_eq!(
        (
            hull_positions(&exact, 0, 1).len(),
            exact.triangles(0, 1).len()
        ),
        (18, 14)
    );
    let (near, _) = bake(
        &input,
        &dir.path().join("n.glb"),
        &["--width", "0.1", "--weld-epsilon", "0.0001", "-q"],
    );
    assert_eq!(
        (
            hull_positions(&near, 0, 1).len(),
            near.triangles(0, 1).len()
        ),
        (12, 10)
    );
}

#[test]
fn weld_epsilon_is_in_scene_units() {
    // The same quad in millimetre mesh units under a node that scales by 1000: the gap is
    // 1e-5 mesh units = 0.01 scene units, so an epsilon of 0.02 scene units closes it and one of
    // 0.005 does not, whatever the mesh's own units are.
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::new();
    let pos = b.floats(
        &[
            0.0, 0.0, 0.0, 0.001, 0.0, 0.0, 0.001, 0.001, 0.0, 0.00001, 0.0, 0.0, 0.001, 0.00101,
            0.0, 0.0, 0.001, 0.0,
        ],
        3,
    );
    let idx = b.indices(&[0, 1, 2, 3, 4, 5]);
    let mesh = b.mesh(
        "quad",
        vec![json!({"attributes": {"POSITION": pos}, "indices": idx})],
    );
    let node = b.node(json!({"mesh": mesh, "scale": [1000.0, 1000.0, 1000.0]}));
    let input = b.write(&dir.path().join("q.gltf"), &[node]);
    let (near, _) = bake(
        &input,
        &dir.path().join("n.glb"),
        &["--width", "0.1", "--weld-epsilon", "0.02", "-q"],
    );
    assert_eq!(hull_positions(&near, 0, 1).len(), 12);
    let (apart, _) = bake(
        &input,
        &dir.path().join("a.glb"),
        &["--width", "0.1", "--weld-epsilon", "0.005", "-q"],
    );
    assert_eq!(hull_positions(&apart, 0, 1).len(), 18);
}

#[test]
fn obj_groups_materials_textures_and_ngons() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("dot.png"), PNG).unwrap();
    std::fs::write(
        dir.path().join("house.mtl"),
        "newmtl wall\nKd 0.8 0.2 0.1\nmap_Kd .\\dot.png\nnewmtl glass\nKd 0.5 0.5 1\nd 0.4\n",
    )
    .unwrap();
    // A pentagonal prism: two pentagon caps (n-gons) and five quads, as two groups.
    let mut obj = String::from("mtllib house.mtl\n");
    for z in [0.0f32, 1.0] {
        for k in 0..5 {
            let a = k as f32 * std::f32::consts::TAU / 5.0;
            obj.push_str(&format!("v {} {} {z}\n", a.cos(), a.sin()));
        }
    }
    obj.push_str("vt 0 0\nvt 1 0\nvt 1 1\ng walls\nusemtl wall\n");
    for k in 0..5 {
        let (a, b) = (k + 1, (k + 1) % 5 + 1);
        obj.push_str(&format!("f {a}/1 {b}/2 {}/3 {}/3\n", b + 5, a + 5));
    }
    obj.push_str("g caps\nusemtl glass\nf 5 4 3 2 1\nf 6 7 8 9 10\n");
    let input = dir.path().join("house.obj");
    std::fs::write(&input, obj).unwrap();
    let out = dir.path().join("house.glb");
    let (g, stderr) = bake(&input, &out, &["-v"]);
    let json = &g.json;
    let materials = json["materials"].as_array().unwrap();
    let wall = materials.iter().find(|m| m["name"] == "wall").unwrap();
    assert!(
        wall.pointer("/pbrMetallicRoughness/baseColorTexture")
            .is_some(),
        "map_Kd became a texture"
    );
    let glass = materials.iter().find(|m| m["name"] == "glass").unwrap();
    assert_eq!(glass["alphaMode"], "BLEND");
    assert!(
        stderr.contains("transparent"),
        "the glass gets no hull: {stderr}"
    );
    let prims = json["meshes"][0]["primitives"].as_array().unwrap();
    let body: Vec<&Value> = prims.iter().filter(|p| role(p).is_none()).collect();
    assert_eq!(body.len(), 2, "one primitive per group");
    assert_eq!(
        g.triangles(0, 0).len(),
        10,
        "five quads, two triangles each"
    );
    assert_eq!(
        g.triangles(0, 1).len(),
        6,
        "two pentagons, three triangles each"
    );
    assert_eq!(body[0]["extras"]["name"], "walls");
    let image = &json["images"][0];
    assert_eq!(
        g.view(image["bufferView"].as_u64().unwrap() as usize),
        PNG,
        "the texture is embedded"
    );
    let reports = validate(std::slice::from_ref(&out));
    assert!(
        reports[0].problem_codes().is_empty(),
        "{:?}",
        reports[0].messages
    );
}

#[test]
fn bench_cutout_bakes_a_generated_mask_quad_both_ways() {
    let out = celhull(&["bench", "--cutout", "128", "--runs", "1"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // | MASK quad | input | output | follow | ignore | ratio |: the output holds the grown
    // mask the cut-out hull reads, so it is larger than the input.
    let row = text
        .lines()
        .find(|l| l.starts_with("| 128x128 texels"))
        .unwrap_or_else(|| panic!("no row:\n{text}"));
    let cells: Vec<f64> = row
        .split('|')
        .filter_map(|c| {
            c.split_whitespace()
                .next()?
                .trim_end_matches('x')
                .parse()
                .ok()
        })
        .collect();
    assert_eq!(cells.len(), 5, "{row}");
    assert!(
        cells[1] > cells[0],
        "output {} KiB, input {} KiB",
        cells[1],
        cells[0]
    );
    for bad in [["--cutout", "0"], ["--cutout", "9000"]] {
        assert_eq!(celhull(&["bench", bad[0], bad[1]]).status.code(), Some(2));
    }
}
