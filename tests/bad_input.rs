//! Bad input never panics and never leaves output: one clear line naming the file and the
//! problem, exit status 1, the input untouched. Usage errors exit with 2.

mod common;

use common::*;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// A one-triangle glTF with its buffer inline, as JSON (positions 0..3, indices 36..42).
fn triangle(positions: [[f32; 3]; 3], indices: [u16; 3]) -> Value {
    let mut bytes = Vec::new();
    for p in positions {
        for c in p {
            bytes.extend(c.to_le_bytes());
        }
    }
    for i in indices {
        bytes.extend(i.to_le_bytes());
    }
    bytes.extend([0, 0]);
    json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": bytes.len(), "uri": data_uri(&bytes)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0
    })
}

const GOOD: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

/// Run a bake of `input` into a fresh folder and check the failure contract.
fn assert_rejected(input: &Path, expect: &[&str]) {
    let before = std::fs::read(input).ok();
    let out_dir = tempfile::tempdir().unwrap();
    let out = out_dir.path().join("out.glb");
    let result = celhull(&["bake", input.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&result.stderr).into_owned();
    assert_eq!(
        result.status.code(),
        Some(1),
        "{}: expected exit 1, got {:?}: {stderr}",
        input.display(),
        result.status
    );
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "expected one line, got: {stderr}");
    let file_name = input.file_name().unwrap().to_string_lossy();
    assert!(
        lines[0].contains(&*file_name),
        "message does not name {file_name}: {stderr}"
    );
    for word in expect {
        assert!(
            lines[0].to_lowercase().contains(&word.to_lowercase()),
            "message lacks {word:?}: {stderr}"
        );
    }
    let left: Vec<PathBuf> = std::fs::read_dir(out_dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    assert!(left.is_empty(), "output left behind: {left:?}");
    assert_eq!(std::fs::read(input).ok(), before, "input changed");
}

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn gltf(dir: &Path, name: &str, json: &Value) -> PathBuf {
    write(dir, name, serde_json::to_vec(json).unwrap())
}

#[test]
fn truncated_and_malformed_glb() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read(root().join("assets/robot.glb")).unwrap();
    assert_rejected(
        &write(dir.path(), "half.glb", &good[..good.len() / 2]),
        &["truncated"],
    );
    assert_rejected(
        &write(dir.path(), "header.glb", &good[..10]),
        &["truncated"],
    );
    let mut short = good.clone();
    short[8..12].copy_from_slice(&8u32.to_le_bytes());
    assert_rejected(&write(dir.path(), "short.glb", short), &["length"]);
    let mut v3 = good.clone();
    v3[4] = 3;
    assert_rejected(&write(dir.path(), "v3.glb", v3), &["version"]);
    // A GLB whose JSON chunk claims more bytes than the file has.
    let mut chunk = good;
    chunk[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    assert_rejected(&write(dir.path(), "chunk.glb", chunk), &["truncated"]);
}

#[test]
fn bad_json_and_invalid_gltf() {
    let dir = tempfile::tempdir().unwrap();
    assert_rejected(
        &write(
            dir.path(),
            "broken.gltf",
            "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [",
        ),
        &["JSON"],
    );
    assert_rejected(
        &write(dir.path(), "array.gltf", "[1, 2]"),
        &["not an object"],
    );
    assert_rejected(&write(dir.path(), "empty.gltf", ""), &["JSON"]);
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(7);
    assert_rejected(
        &gltf(dir.path(), "index.gltf", &j),
        &["accessors", "out of range"],
    );
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["accessors"][0]["componentType"] = json!(1234);
    assert_rejected(&gltf(dir.path(), "type.gltf", &j), &["invalid"]);
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["nodes"] = json!([{"children": [1]}, {"children": [0], "mesh": 0}]);
    j["scenes"] = json!([{"nodes": []}]);
    assert_rejected(&gltf(dir.path(), "cycle.gltf", &j), &["cycle"]);
}

#[test]
fn accessors_out_of_range_and_bad_indices() {
    let dir = tempfile::tempdir().unwrap();
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["accessors"][0]["count"] = json!(4);
    assert_rejected(
        &gltf(dir.path(), "count.gltf", &j),
        &["accessors[0]", "past the end"],
    );
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["bufferViews"][1]["byteLength"] = json!(600);
    assert_rejected(
        &gltf(dir.path(), "view.gltf", &j),
        &["bufferViews[1]", "past the end"],
    );
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["buffers"][0]["byteLength"] = json!(1000);
    assert_rejected(
        &gltf(dir.path(), "buffer.gltf", &j),
        &["buffers[0]", "byteLength"],
    );
    assert_rejected(
        &gltf(dir.path(), "beyond.gltf", &triangle(GOOD, [0, 1, 5])),
        &["index 5", "beyond"],
    );
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["accessors"][0]["count"] = json!(0);
    assert_rejected(&gltf(dir.path(), "zero.gltf", &j), &["count 0"]);
}

#[test]
fn nan_positions() {
    let dir = tempfile::tempdir().unwrap();
    let nan = [[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]];
    assert_rejected(
        &gltf(dir.path(), "nan.gltf", &triangle(nan, [0, 1, 2])),
        &["not finite"],
    );
    let inf = [[0.0, 0.0, 0.0], [1.0, f32::INFINITY, 0.0], [0.0, 1.0, 0.0]];
    assert_rejected(
        &gltf(dir.path(), "inf.gltf", &triangle(inf, [0, 1, 2])),
        &["not finite"],
    );
    let obj = "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n";
    assert_rejected(&write(dir.path(), "nan.obj", obj), &["finite"]);
}

#[test]
fn counts_that_would_allocate_gigabytes() {
    let dir = tempfile::tempdir().unwrap();
    // No buffer view: zeros, as many as claimed.
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["accessors"].as_array_mut().unwrap().push(json!({"componentType": 5126, "count": 2_000_000_000u64, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0]}));
    j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(2);
    j["meshes"][0]["primitives"][0]
        .as_object_mut()
        .unwrap()
        .remove("indices");
    assert_rejected(
        &gltf(dir.path(), "huge.gltf", &j),
        &["refusing to allocate"],
    );
    // A sparse accessor claiming more values than its view holds.
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["accessors"][0]["sparse"] = json!({"count": 1_000_000_000u64, "indices": {"bufferView": 1, "componentType": 5123}, "values": {"bufferView": 0}});
    assert_rejected(&gltf(dir.path(), "sparse.gltf", &j), &["sparse"]);
}

#[test]
fn missing_files_and_uris_outside_the_folder() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nothing-here.glb");
    let out = dir.path().join("o.glb");
    let r = celhull(&[
        "bake",
        missing.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains("nothing-here.glb") && stderr.lines().count() == 1,
        "{stderr}"
    );
    assert!(!out.exists());

    let mut j = triangle(GOOD, [0, 1, 2]);
    j["buffers"][0]["uri"] = json!("gone.bin");
    assert_rejected(&gltf(dir.path(), "nobin.gltf", &j), &["gone.bin"]);
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["images"] = json!([{"uri": "gone.png"}]);
    assert_rejected(&gltf(dir.path(), "noimage.gltf", &j), &["gone.png"]);
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["buffers"][0]["uri"] = json!("../outside.bin");
    assert_rejected(
        &gltf(dir.path(), "escape.gltf", &j),
        &["leaves", "--allow-external"],
    );
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["buffers"][0]["uri"] = json!("/etc/hostname");
    assert_rejected(
        &gltf(dir.path(), "absolute.gltf", &j),
        &["absolute", "--allow-external"],
    );
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["buffers"][0]["uri"] = json!("https://example.com/a.bin");
    assert_rejected(&gltf(dir.path(), "remote.gltf", &j), &["remote"]);
    let obj = "mtllib ../elsewhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    assert_rejected(&write(dir.path(), "escape.obj", obj), &["leaves"]);
}

#[test]
fn external_files_work_with_allow_external() {
    let dir = tempfile::tempdir().unwrap();
    let inner = dir.path().join("inner");
    std::fs::create_dir(&inner).unwrap();
    let j = triangle(GOOD, [0, 1, 2]);
    let bytes = uri_bytes(j["buffers"][0]["uri"].as_str().unwrap(), dir.path());
    std::fs::write(dir.path().join("outside.bin"), &bytes).unwrap();
    let mut j = j;
    j["buffers"][0]["uri"] = json!("../outside.bin");
    let input = gltf(&inner, "escape.gltf", &j);
    let out = dir.path().join("out.glb");
    celhull_ok(&[
        "bake",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--allow-external",
        "--width",
        "0.1",
    ]);
    assert!(out.is_file());
}

#[test]
fn bad_obj() {
    let dir = tempfile::tempdir().unwrap();
    assert_rejected(
        &write(
            dir.path(),
            "beyond.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
        ),
        &["OBJ"],
    );
    assert_rejected(
        &write(dir.path(), "empty.obj", "# nothing\n"),
        &["no faces"],
    );
    assert_rejected(
        &write(
            dir.path(),
            "badline.obj",
            "v 0 0 0\nv 1 0 0\n\nv 0 1 zero\nf 1 2 3\n",
        ),
        &["line 4", "\"zero\""],
    );
}

#[test]
fn draco_gets_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut j = triangle(GOOD, [0, 1, 2]);
    j["meshes"][0]["primitives"][0]["extensions"] =
        json!({"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}});
    j["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    j["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    assert_rejected(
        &gltf(dir.path(), "draco.gltf", &j),
        &["Draco", "decompress"],
    );
}

#[test]
fn not_a_model_and_directories() {
    let dir = tempfile::tempdir().unwrap();
    assert_rejected(
        &write(dir.path(), "notes.txt", "hello"),
        &["unsupported file type"],
    );
    let sub = dir.path().join("folder.glb");
    std::fs::create_dir(&sub).unwrap();
    let out = dir.path().join("o.glb");
    let r = celhull(&["bake", sub.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(
        r.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(String::from_utf8_lossy(&r.stderr).contains("directory"));
}

#[test]
fn usage_errors_exit_2() {
    let robot = root().join("assets/robot.glb");
    let r = robot.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.glb");
    let o = out.to_str().unwrap();
    for args in [
        vec!["bake", r],
        vec!["bake", r, "-o", o, "--color", "red"],
        vec!["bake", r, "-o", o, "--width", "-1"],
        vec!["bake", r, "-o", o, "--width", "0.1", "--width-frac", "0.1"],
        vec!["bake", r, "-o", dir.path().join("o.fbx").to_str().unwrap()],
        vec!["bake", r, "-o", o, "--no-such-flag"],
        vec!["bake", r, "-o", o, "--exclude-material", "[unclosed"],
        vec!["bake", r, "-o", r],
        vec!["frobnicate"],
    ] {
        let res = celhull(&args);
        assert_eq!(
            res.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&res.stderr)
        );
        assert!(!out.exists(), "{args:?} wrote output");
    }
}
