//! OBJ as exporters write it: each feature of old and new OBJ files, baked and checked as a
//! user would (names, materials, attributes, geometry, the validator).

mod common;

use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Write `files` (name, bytes) into a fresh folder, bake the first to GLB with `-v`; returns
/// the folder, the baked file and stderr.
fn bake_files(files: &[(&str, &[u8])]) -> (tempfile::TempDir, Gltf, String) {
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in files {
        std::fs::write(dir.path().join(name), bytes).unwrap();
    }
    let input = dir.path().join(files[0].0);
    let out = dir.path().join("out.glb");
    let stderr = celhull_ok(&[
        "bake",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-v",
    ]);
    let g = read_gltf(&out);
    (dir, g, stderr)
}

/// The body primitives (celhull's hulls left out).
fn bodies(g: &Gltf) -> Vec<Value> {
    g.json["meshes"][0]["primitives"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| role(p).is_none())
        .cloned()
        .collect()
}

fn assert_valid(path: &Path) {
    let report = &validate(&[path.to_path_buf()])[0];
    assert!(
        report.problem_codes().is_empty(),
        "{}: {:?}",
        path.display(),
        report.messages
    );
}

const TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

#[test]
fn latin1_names_from_an_old_exporter_are_kept_exactly() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["legacy.obj", "legacy.mtl"] {
        std::fs::copy(root().join("assets").join(name), dir.path().join(name)).unwrap();
    }
    assert!(
        std::str::from_utf8(&std::fs::read(dir.path().join("legacy.obj")).unwrap()).is_err(),
        "the sample really is Latin-1, not UTF-8"
    );
    let out = dir.path().join("legacy.glb");
    let stderr = celhull_ok(&[
        "bake",
        dir.path().join("legacy.obj").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-v",
    ]);
    let g = read_gltf(&out);
    let materials: Vec<&str> = g.json["materials"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| role(m).is_none())
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert_eq!(materials, ["Brique rouge", "Ardoise", "Fenêtre"]);
    let groups: Vec<Value> = bodies(&g)
        .iter()
        .map(|p| p["extras"]["name"].clone())
        .collect();
    assert_eq!(groups, ["Façade Étage", "Façade Étage", "Toit", "Fenêtre"]);
    assert!(
        stderr.contains("\"Fenêtre\" is transparent"),
        "Tr 0.5 made the pane BLEND: {stderr}"
    );
    assert_valid(&out);
}

#[test]
fn faces_mix_every_corner_form() {
    let obj = format!(
        "{TRIANGLE}v 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n\
         f 1/1 2//1 4/3/1\nf 1 4 3\n"
    );
    let (dir, g, _) = bake_files(&[("mixed.obj", obj.as_bytes())]);
    let p = &bodies(&g)[0];
    let attrs = &p["attributes"];
    assert!(
        attrs["NORMAL"].is_u64() && attrs["TEXCOORD_0"].is_u64(),
        "{attrs}"
    );
    // Five distinct corners: (1,1,-), (2,-,1), (4,3,1), (1,-,-), (4,-,-), (3,-,-): six.
    let count = g.json["accessors"][attrs["POSITION"].as_u64().unwrap() as usize]["count"]
        .as_u64()
        .unwrap();
    assert_eq!(count, 6, "one vertex per distinct corner");
    for n in g.vec3(attrs["NORMAL"].as_u64().unwrap() as usize) {
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!((len - 1.0).abs() < 1e-5 && n[2] > 0.99, "normal {n:?}");
    }
    assert_valid(&dir.path().join("out.glb"));
}

#[test]
fn three_component_texture_coordinates() {
    let obj = format!("{TRIANGLE}vt 0.25 0.5 0.0\nvt 1 0 0.5\nvt 0 1 1\nf 1/1 2/2 3/3\n");
    let (_dir, g, _) = bake_files(&[("uvw.obj", obj.as_bytes())]);
    let uv = bodies(&g)[0]["attributes"]["TEXCOORD_0"].as_u64().unwrap() as usize;
    assert_eq!(g.json["accessors"][uv]["type"], "VEC2");
    // glTF's v runs down: v' = 1 - v.
    assert_eq!(g.floats(uv, 2), vec![0.25, 0.5, 1.0, 1.0, 0.0, 0.0]);
}

#[test]
fn objects_and_groups_become_primitives() {
    let obj = format!("{TRIANGLE}o first\nf 1 2 3\no second\nf 3 2 1\ng third\nf 1 3 2\n");
    let (_dir, g, _) = bake_files(&[("objects.obj", obj.as_bytes())]);
    let names: Vec<Value> = bodies(&g)
        .iter()
        .map(|p| p["extras"]["name"].clone())
        .collect();
    assert_eq!(names, ["first", "second", "third"]);
}

#[test]
fn line_continuations_join_lines() {
    let obj = "v 0 0 0\nv 1 0 \\\n 0\nv 1 1 0\nv 0 1 0\nf 1 2 \\\n3 4\n";
    let (_dir, g, _) = bake_files(&[("cont.obj", obj.as_bytes())]);
    assert_eq!(g.triangles(0, 0).len(), 2, "one quad over two lines");
    let pos = bodies(&g)[0]["attributes"]["POSITION"].as_u64().unwrap() as usize;
    assert!(g.vec3(pos).contains(&[1.0, 0.0, 0.0]), "the continued v");
}

#[test]
fn mtllib_names_with_spaces_and_several_files() {
    let obj = format!(
        "mtllib my materials.mtl\nmtllib a.mtl b.mtl\n{TRIANGLE}usemtl red\nf 1 2 3\nusemtl blue\nf 3 2 1\nusemtl green\nf 1 3 2\n"
    );
    let (_dir, g, stderr) = bake_files(&[
        ("spaces.obj", obj.as_bytes()),
        ("my materials.mtl", b"newmtl red\nKd 1 0 0\n"),
        ("a.mtl", b"newmtl blue\nKd 0 0 1\n"),
        ("b.mtl", b"newmtl green\nKd 0 1 0\n"),
    ]);
    assert!(!stderr.contains("warning"), "{stderr}");
    let colours: Vec<Value> = bodies(&g)
        .iter()
        .map(|p| {
            let m = p["material"].as_u64().unwrap() as usize;
            g.json["materials"][m]["pbrMetallicRoughness"]["baseColorFactor"].clone()
        })
        .collect();
    assert_eq!(
        colours,
        [
            serde_json::json!([1.0, 0.0, 0.0, 1.0]),
            serde_json::json!([0.0, 0.0, 1.0, 1.0]),
            serde_json::json!([0.0, 1.0, 0.0, 1.0])
        ]
    );
}

#[test]
fn a_missing_mtl_is_a_warning_and_the_default_material() {
    let obj = format!("mtllib gone.mtl\n{TRIANGLE}usemtl paint\nf 1 2 3\n");
    let (_dir, g, stderr) = bake_files(&[("nomtl.obj", obj.as_bytes())]);
    assert!(
        stderr.contains("warning:")
            && stderr.contains("gone.mtl")
            && stderr.contains("default material"),
        "{stderr}"
    );
    assert!(
        bodies(&g)[0].get("material").is_none(),
        "glTF's default material"
    );
}

#[test]
fn negative_indices_mean_the_same_faces() {
    let positive = format!("{TRIANGLE}v 1 1 0\nf 1 2 4 3\n");
    let negative = format!("{TRIANGLE}v 1 1 0\nf -4 -3 -1 -2\n");
    let (_a, ga, _) = bake_files(&[("pos.obj", positive.as_bytes())]);
    let (_b, gb, _) = bake_files(&[("neg.obj", negative.as_bytes())]);
    let corners = |g: &Gltf| -> Vec<[f32; 3]> {
        let pos = g.vec3(bodies(g)[0]["attributes"]["POSITION"].as_u64().unwrap() as usize);
        g.triangles(0, 0)
            .iter()
            .flat_map(|t| t.map(|i| pos[i as usize]))
            .collect()
    };
    assert_eq!(corners(&ga), corners(&gb));
    assert_eq!(corners(&ga).len(), 6);
}

#[test]
fn zero_area_faces_bake_and_validate() {
    // A closed tetrahedron with a repeated-vertex face and a collinear one, no normals given:
    // the computed normals stay unit length, the hull skips what has no area.
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 0.5 0 0\nvn 0 0 1\n\
               f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\nf 1 2 2\nf 1 5 2\nf 1//1 2//1 4//1\n";
    let (dir, g, _) = bake_files(&[("flat.obj", obj.as_bytes())]);
    assert!(!bodies(&g).is_empty());
    assert_valid(&dir.path().join("out.glb"));
}

#[test]
fn parse_errors_name_the_file_and_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[u8], &str); 3] = [
        (
            "range.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 9\n",
            "line 5",
        ),
        (
            "latin1.obj",
            b"v 0 0 0\nv 1 0 0\ng Fa\xE7ade\nf 1 2 \xE9\n",
            "line 4",
        ),
        (
            "bad.mtl.obj",
            b"mtllib broken.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
            "broken.mtl: bad MTL: line 2",
        ),
    ];
    std::fs::write(dir.path().join("broken.mtl"), b"newmtl x\nKd 1 one 1\n").unwrap();
    for (name, bytes, expect) in cases {
        let input: PathBuf = dir.path().join(name);
        std::fs::write(&input, bytes).unwrap();
        let out = dir.path().join("out.glb");
        let result = celhull(&["bake", input.to_str().unwrap(), "-o", out.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(1), "{name}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{name}: one line: {stderr}");
        assert!(stderr.contains(expect), "{name}: {stderr}");
        assert!(!out.exists(), "{name}: no output");
    }
}
