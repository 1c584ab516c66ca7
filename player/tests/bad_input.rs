//! Bad files give one clear error line naming the file, never a panic.

use std::path::Path;
use std::process::Command;

use celhull_player::model;
use celhull_player::synth;
use serde_json::json;

fn err_of(bytes: &[u8], name: &str) -> String {
    match model::from_slice(bytes, Path::new(name)) {
        Ok(_) => panic!("{name}: expected an error"),
        Err(e) => {
            let s = e.to_string();
            assert!(s.starts_with(name), "error must name the file: {s}");
            assert!(!s.contains('\n'), "one line: {s}");
            s
        }
    }
}

fn sphere_glb() -> Vec<u8> {
    synth::body(&synth::uv_sphere(1.0, 8, 4), [1.0; 4], "sphere.glb")
        .to_glb()
        .unwrap()
}

/// A GLB whose JSON is edited by `f`.
fn edited(f: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let glb = sphere_glb();
    let jlen = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let mut j: serde_json::Value = serde_json::from_slice(&glb[20..20 + jlen]).unwrap();
    f(&mut j);
    let mut js = serde_json::to_vec(&j).unwrap();
    while !js.len().is_multiple_of(4) {
        js.push(b' ');
    }
    let bin = &glb[20 + jlen..];
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&((12 + 8 + js.len() + bin.len()) as u32).to_le_bytes());
    out.extend_from_slice(&(js.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&js);
    out.extend_from_slice(bin);
    out
}

#[test]
fn bad_files_are_clear_errors() {
    let good = sphere_glb();
    assert!(model::from_slice(&good, Path::new("good.glb")).is_ok());
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated.glb", good[..good.len() / 2].to_vec(), ""),
        ("empty.glb", Vec::new(), ""),
        ("badjson.gltf", b"{ \"asset\": ".to_vec(), ""),
        ("notgltf.gltf", b"{\"hello\": 1}".to_vec(), ""),
        (
            "index.glb",
            edited(|j| j["accessors"][0]["count"] = json!(1)),
            "beyond",
        ),
        (
            "range.glb",
            edited(|j| j["accessors"][0]["byteOffset"] = json!(1_000_000)),
            "past",
        ),
        (
            "huge.glb",
            edited(|j| j["accessors"][0]["count"] = json!(4_000_000_000u64)),
            "",
        ),
        (
            "ref.glb",
            edited(|j| j["meshes"][0]["primitives"][0]["indices"] = json!(99)),
            "",
        ),
        (
            "ext.glb",
            edited(|j| j["extensionsRequired"] = json!(["KHR_draco_mesh_compression"])),
            "KHR_draco_mesh_compression",
        ),
        (
            "cycle.glb",
            edited(|j| j["nodes"][0]["children"] = json!([0])),
            "",
        ),
        (
            "uri.gltf",
            serde_json::to_vec(&json!({"asset": {"version": "2.0"}, "buffers": [{"uri": "missing.bin", "byteLength": 4}]})).unwrap(),
            "missing.bin",
        ),
    ];
    for (name, bytes, needle) in cases {
        let e = err_of(&bytes, name);
        assert!(e.contains(needle), "{name}: {e}");
    }
}

#[test]
fn nan_positions_are_refused() {
    let mut m = synth::uv_sphere(1.0, 8, 4);
    m.positions[3][1] = f32::NAN;
    let doc = synth::body(&m, [1.0; 4], "nan.glb");
    let e = err_of(&doc.to_glb().unwrap(), "nan.glb");
    assert!(e.contains("NaN"), "{e}");
}

#[test]
fn the_binary_exits_1_with_one_line() {
    let dir = std::env::temp_dir().join(format!("celhull-player-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("broken.glb");
    std::fs::write(&bad, b"glTF\x02\0\0\0garbage").unwrap();
    for args in [
        vec![bad.to_str().unwrap(), "--shot", "/nonexistent/x.png"],
        vec!["bench", bad.to_str().unwrap(), "--frames", "1"],
        vec![dir.join("nope.glb").to_str().unwrap(), "--shot", "x.png"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_celhull-player"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(".glb"), "names the file: {err}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_celhull-player"))
        .args(["--bogus"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).ok();
}
