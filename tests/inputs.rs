//! Files as users bring them: VRM avatars (0.x and 1.0) and their references, files recognised
//! by content whatever their name, outputs that keep their container, KHR_animation_pointer,
//! and every file the Khronos validator accepts.

mod common;

use common::*;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

fn avatar() -> PathBuf {
    root().join("assets/avatar.vrm")
}

/// The GLB bytes of `json` plus `bin` (test-side writer: the oracle shares no code with celhull).
fn glb_bytes(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut text = serde_json::to_vec(json).unwrap();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + text.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

/// Every index in the VRM extensions of `json`: (where, root array, index). The keys are VRM
/// 0.x's and 1.0's, as their specifications name them.
fn vrm_references(json: &Value) -> Vec<(String, &'static str, u64)> {
    fn walk(v: &Value, at: String, out: &mut Vec<(String, &'static str, u64)>) {
        match v {
            Value::Object(map) => {
                for (k, child) in map {
                    let here = format!("{at}/{k}");
                    let array = match k.as_str() {
                        "node" | "firstPersonBone" | "source" | "center" => Some("nodes"),
                        "bones" => Some("nodes"),
                        "mesh" => Some("meshes"),
                        "material" => Some("materials"),
                        "thumbnailImage" => Some("images"),
                        _ => None,
                    };
                    match (array, child) {
                        (Some(a), Value::Number(n)) if n.as_i64().is_some_and(|i| i >= 0) => {
                            out.push((here, a, n.as_u64().unwrap_or(0)));
                        }
                        (Some(a), Value::Array(items)) if k == "bones" => {
                            for (i, item) in items.iter().enumerate() {
                                if let Some(n) = item.as_u64() {
                                    out.push((format!("{here}/{i}"), a, n));
                                }
                            }
                        }
                        _ => walk(child, here, out),
                    }
                }
            }
            Value::Array(items) => {
                for (i, child) in items.iter().enumerate() {
                    walk(child, format!("{at}/{i}"), out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    for key in ["VRMC_vrm", "VRMC_springBone", "VRM"] {
        if let Some(ext) = json["extensions"].get(key) {
            walk(ext, format!("/extensions/{key}"), &mut out);
        }
    }
    out
}

/// An object as the user made it: celhull's added children and marks left out.
fn as_made(json: &Value, array: &str, i: u64) -> Value {
    let mut v = json[array][i as usize].clone();
    if array == "nodes"
        && let Some(children) = v.get_mut("children").and_then(Value::as_array_mut)
    {
        children.retain(|c| role(&json["nodes"][c.as_u64().unwrap() as usize]).is_none());
    }
    if let Some(Value::Array(prims)) = v.get_mut("primitives") {
        prims.retain(|p| role(p).is_none());
    }
    if v.get("children").is_some_and(|c| c == &json!([])) {
        v.as_object_mut().unwrap().remove("children");
    }
    v
}

fn assert_references_hold(original: &Value, baked: &Value, what: &str) {
    let before = vrm_references(original);
    assert!(!before.is_empty(), "{what}: no VRM references found");
    assert_eq!(
        before,
        vrm_references(baked),
        "{what}: the VRM extensions changed"
    );
    for (at, array, i) in before {
        assert_eq!(
            as_made(original, array, i),
            as_made(baked, array, i),
            "{what}: {at} -> {array}[{i}] no longer points at the same object"
        );
    }
}

/// The sample avatar as VRM 0.x: the 1.0 extensions replaced by the `VRM` extension (its
/// humanoid, blend shapes on the face mesh, secondary animation, and material properties
/// that turn MToon's outline on for the skin).
fn vrm0(dir: &Path) -> PathBuf {
    let g = read_gltf(&avatar());
    let mut json = g.json.clone();
    let bones = json["extensions"]["VRMC_vrm"]["humanoid"]["humanBones"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(bone, b)| json!({"bone": bone, "node": b["node"]}))
        .collect::<Vec<_>>();
    let face_mesh = 1;
    let properties: Vec<Value> = json["materials"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            let outline = if m["name"] == "Skin" { 1 } else { 0 };
            json!({"name": m["name"], "shader": "VRM/MToon",
                   "floatProperties": {"_OutlineWidthMode": outline, "_OutlineWidth": 0.3}})
        })
        .collect();
    for m in json["materials"].as_array_mut().unwrap() {
        m.as_object_mut().unwrap().remove("extensions");
    }
    json["extensions"] = json!({"VRM": {
        "exporterVersion": "UniVRM-0.99",
        "specVersion": "0.0",
        "meta": {"title": "celhull avatar (0.x)", "version": "1", "author": "celhull"},
        "humanoid": {"humanBones": bones},
        "firstPerson": {"firstPersonBone": 4, "meshAnnotations": [{"mesh": face_mesh, "firstPersonFlag": "ThirdPersonOnly"}]},
        "blendShapeMaster": {"blendShapeGroups": [
            {"name": "A", "presetName": "a", "binds": [{"mesh": face_mesh, "index": 0, "weight": 100}], "materialValues": []},
            {"name": "Blink", "presetName": "blink", "binds": [{"mesh": face_mesh, "index": 1, "weight": 100}], "materialValues": []}
        ]},
        "secondaryAnimation": {"boneGroups": [{"bones": [17], "center": -1, "colliderGroups": [0]}],
                               "colliderGroups": [{"node": 4, "colliders": [{"offset": {"x": 0, "y": 0.1, "z": 0}, "radius": 0.12}]}]},
        "materialProperties": properties
    }});
    json["extensionsUsed"] = json!(["VRM"]);
    let path = dir.join("avatar0.vrm");
    std::fs::write(&path, glb_bytes(&json, &g.buffers[0])).unwrap();
    path
}

#[test]
fn vrm_references_point_at_the_same_objects_after_a_bake() {
    let dir = tempfile::tempdir().unwrap();
    let mut models = vec![
        avatar(),
        vrm0(dir.path()),
        root().join("assets/avatar-vrm0.vrm"),
    ];
    if let Some(c) = corpus() {
        models.push(c.join("MToonUVAnimationTest/VRMC_materials_mtoon_UV_Animation_Test.vrm"));
    }
    for model in &models {
        let original = read_gltf(model).json;
        for (k, extra) in [
            &[][..],
            &["--hull-as", "mesh"][..],
            &["--vrm-outline", "bake", "--color", "auto"][..],
            &["--vrm-outline", "follow", "--offset-attribute"][..],
        ]
        .iter()
        .enumerate()
        {
            // The corpus file's MToon materials draw no outline: followed, it gets no hull.
            let follow_nothing = k == 3 && label(model).starts_with("MToonUVAnimationTest");
            let out = dir.path().join(format!("{}.{k}.vrm", label(model)));
            let mut args = vec!["bake", model.to_str().unwrap(), "-o", out.to_str().unwrap()];
            args.extend_from_slice(extra);
            celhull_ok(&args);
            let bytes = std::fs::read(&out).unwrap();
            assert!(bytes.starts_with(b"glTF"), "-o x.vrm writes a GLB");
            let baked = read_gltf(&out).json;
            assert!(
                follow_nothing
                    || baked["meshes"].as_array().unwrap().iter().any(|m| {
                        role(m).is_some()
                            || m["primitives"]
                                .as_array()
                                .unwrap()
                                .iter()
                                .any(|p| role(p).is_some())
                    }),
                "{}: the bake added hulls",
                model.display()
            );
            assert_references_hold(&original, &baked, &format!("{} {extra:?}", model.display()));
            // A target a bind names still exists on its mesh (VRM 0.x's blend shape `binds`
            // name meshes, 1.0's `morphTargetBinds` nodes; a first-person annotation names any
            // mesh).
            for (at, array, i) in vrm_references(&baked) {
                if (array == "meshes" && at.contains("/binds/")) || at.contains("morphTargetBinds")
                {
                    let mesh = if array == "meshes" {
                        &baked["meshes"][i as usize]
                    } else {
                        &baked["meshes"]
                            [baked["nodes"][i as usize]["mesh"].as_u64().unwrap() as usize]
                    };
                    assert!(
                        mesh["primitives"][0]["targets"].is_array(),
                        "{at}: no targets"
                    );
                }
            }
        }
    }
}

#[test]
fn references_follow_objects_that_strip_moves() {
    // A tool appended a node after celhull's hull nodes, and a humanoid bone points at it: a
    // re-bake strips the hull nodes (the node moves down) and the bone must follow it.
    let dir = tempfile::tempdir().unwrap();
    let baked = dir.path().join("a.vrm");
    celhull_ok(&[
        "bake",
        avatar().to_str().unwrap(),
        "-o",
        baked.to_str().unwrap(),
        "--hull-as",
        "mesh",
    ]);
    let g = read_gltf(&baked);
    let mut json = g.json.clone();
    let n = json["nodes"].as_array().unwrap().len();
    json["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"name": "upperChest", "translation": [0.0, 0.1, 0.0]}));
    json["nodes"][2]["children"]
        .as_array_mut()
        .unwrap()
        .push(json!(n));
    json["extensions"]["VRMC_vrm"]["humanoid"]["humanBones"]["upperChest"] = json!({"node": n});
    json["animations"][0]["channels"]
        .as_array_mut()
        .unwrap()
        .push(json!({"sampler": 0, "target": {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": format!("/nodes/{n}/rotation")}}}}));
    json["extensionsUsed"]
        .as_array_mut()
        .unwrap()
        .push(json!("KHR_animation_pointer"));
    let edited = dir.path().join("edited.vrm");
    std::fs::write(&edited, glb_bytes(&json, &g.buffers[0])).unwrap();
    for (out, cmd) in [("again.vrm", "bake"), ("stripped.vrm", "strip")] {
        let out = dir.path().join(out);
        celhull_ok(&[
            cmd,
            edited.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
        ]);
        let json = read_gltf(&out).json;
        let bone = json["extensions"]["VRMC_vrm"]["humanoid"]["humanBones"]["upperChest"]["node"]
            .as_u64()
            .unwrap() as usize;
        assert_eq!(
            json["nodes"][bone]["name"], "upperChest",
            "{cmd}: the bone follows its node"
        );
        assert!(
            bone < n,
            "{cmd}: the node moved down when the hull nodes went"
        );
        let pointer = json["animations"][0]["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find_map(|c| c.pointer("/target/extensions/KHR_animation_pointer/pointer"))
            .unwrap()
            .as_str()
            .unwrap();
        assert_eq!(
            pointer,
            format!("/nodes/{bone}/rotation"),
            "{cmd}: the pointer follows"
        );
    }
}

#[test]
fn mtoon_outlines_are_left_to_vrm_viewers_unless_asked() {
    let dir = tempfile::tempdir().unwrap();
    let skin_hulls = |json: &Value| -> usize {
        // Hulls whose body primitive uses the Skin material (0).
        json["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| {
                let prims = m["primitives"].as_array().unwrap();
                prims
                    .iter()
                    .filter(|p| role(p) == Some("hull"))
                    .filter(|p| {
                        let body = p["extras"]["celhull"]["body"].as_u64().unwrap() as usize;
                        prims[body]["material"] == 0
                    })
                    .count()
            })
            .sum()
    };
    for (model, made) in [(avatar(), "1.0"), (vrm0(dir.path()), "0.x")] {
        let out = dir.path().join(format!("skip-{made}.vrm"));
        let stderr = celhull_ok(&[
            "bake",
            model.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-v",
        ]);
        assert!(
            stderr.contains("\"Skin\" has its own MToon outline")
                && stderr.contains("--vrm-outline bake"),
            "VRM {made}: -v says why the skin got no hull: {stderr}"
        );
        assert_eq!(
            skin_hulls(&read_gltf(&out).json),
            0,
            "VRM {made}: no hull on the skin"
        );
        let summary = celhull(&["inspect", model.to_str().unwrap(), "--json"]);
        let summary: Value = serde_json::from_slice(&summary.stdout).unwrap();
        // The generated 1.0 avatar's hair draws its own (screen-space) outline too; this
        // test's 0.x version turns on the skin's only.
        let own = if made == "1.0" {
            json!([0, 2])
        } else {
            json!([0])
        };
        assert_eq!(
            summary["vrm"]["mtoon_outline_materials"], own,
            "VRM {made}: inspect names the materials that draw their own outline"
        );
        let out = dir.path().join(format!("bake-{made}.vrm"));
        celhull_ok(&[
            "bake",
            model.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--vrm-outline",
            "bake",
        ]);
        assert_eq!(
            skin_hulls(&read_gltf(&out).json),
            2,
            "VRM {made}: --vrm-outline bake gives the body's and the face's skin a hull"
        );
    }
}

#[test]
fn files_are_recognised_by_content_and_outputs_keep_their_container() {
    let dir = tempfile::tempdir().unwrap();
    // A GLB under a tool's own name, and a glTF JSON file named .json.
    let own = dir.path().join("robot.asset");
    std::fs::copy(root().join("assets/robot.glb"), &own).unwrap();
    let out = dir.path().join("robot.out.asset");
    celhull_ok(&[
        "bake",
        own.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(
        std::fs::read(&out).unwrap().starts_with(b"glTF"),
        "the output keeps GLB"
    );
    let gltf = dir.path().join("robot.gltf");
    celhull_ok(&[
        "strip",
        out.to_str().unwrap(),
        "-o",
        gltf.to_str().unwrap(),
        "-q",
    ]);
    let json_named = dir.path().join("robot.json");
    std::fs::copy(&gltf, &json_named).unwrap();
    let out = dir.path().join("robot.out.json");
    celhull_ok(&[
        "bake",
        json_named.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
    ]);
    let text = std::fs::read(&out).unwrap();
    assert!(
        text.trim_ascii_start().starts_with(b"{"),
        "the output keeps glTF JSON"
    );
    // A VRM baked to .glb and back to .vrm.
    let glb = dir.path().join("avatar.glb");
    celhull_ok(&[
        "bake",
        avatar().to_str().unwrap(),
        "-o",
        glb.to_str().unwrap(),
        "-q",
    ]);
    assert!(std::fs::read(&glb).unwrap().starts_with(b"glTF"));
    // Another format's name is refused before any work, as a usage error.
    let fbx = dir.path().join("avatar.fbx");
    let result = celhull(&[
        "bake",
        avatar().to_str().unwrap(),
        "-o",
        fbx.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&result.stderr).contains(".vrm"));
    assert!(!fbx.exists());
}

#[test]
fn pointer_animations_are_kept_and_ignored() {
    let Some(c) = corpus() else { return };
    let model = c.join("AnimationPointerCutout/24_animation_pointer.gltf");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pointer.glb");
    celhull_ok(&[
        "bake",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
    ]);
    let pointers = |json: &Value| -> Vec<Value> {
        json["animations"]
            .as_array()
            .into_iter()
            .flatten()
            .flat_map(|a| a["channels"].as_array().unwrap().iter())
            .filter_map(|c| {
                c.pointer("/target/extensions/KHR_animation_pointer")
                    .cloned()
            })
            .collect()
    };
    let before = pointers(&read_gltf(&model).json);
    assert!(!before.is_empty(), "the model animates through pointers");
    assert_eq!(
        before,
        pointers(&read_gltf(&out).json),
        "every pointer channel is kept"
    );
}
